//! The streamed results file of `trial --out FILE.jsonl`: a header line
//! naming the build and the trial (fields, pipelines, seeds, shard), then
//! one line per finished run, each flushed as it is written, so a killed
//! trial keeps every run it finished. `trial --resume` and `trial merge`
//! read it back (plain or gzip).

use std::fs::File;
use std::io::{BufRead, BufReader, Read, Seek, SeekFrom, Write};
use std::path::{Path, PathBuf};

use row_sim::shard::Shard;
use row_sim::{FieldSpec, RunResult};
use serde::{Deserialize, Serialize};

use super::CliError;

/// What the header's `format` key holds.
pub const FORMAT: &str = "rowfollow-trial-results/1";

/// The build writing a file: results of different builds are never mixed.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Build {
    /// rowfollow's version.
    pub version: String,
    /// The git revision it was built from (`unknown` outside a git checkout).
    pub revision: String,
}

impl Build {
    /// This binary's build.
    pub fn this() -> Build {
        Build {
            version: env!("CARGO_PKG_VERSION").to_string(),
            revision: option_env!("ROWFOLLOW_GIT_REVISION")
                .unwrap_or("unknown")
                .to_string(),
        }
    }
}

impl core::fmt::Display for Build {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        write!(
            f,
            "rowfollow {} at revision {}",
            self.version, self.revision
        )
    }
}

/// The trial a file belongs to: every shard of one trial has the same.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TrialSpec {
    /// `--suite`, if one was given or taken by default.
    pub suite: Option<String>,
    /// The `--field` arguments, as given.
    pub fields: Vec<String>,
    /// Every field, in run order (the suite's, then the `--field`s).
    pub specs: Vec<FieldSpec>,
    /// Pipeline names, in run order.
    pub pipelines: Vec<String>,
    /// Seeds per field and pipeline.
    pub seeds: u64,
    /// The first seed.
    pub seed_start: u64,
    /// Runs of the whole trial (fields × pipelines × seeds).
    pub runs: u64,
}

/// The first line of a results file.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Header {
    /// [`FORMAT`].
    pub format: String,
    /// Who wrote it.
    #[serde(flatten)]
    pub build: Build,
    /// Which trial.
    #[serde(flatten)]
    pub trial: TrialSpec,
    /// Which slice of it.
    pub shard: Shard,
    /// Runs of that slice.
    pub shard_runs: u64,
}

/// One run's line: its index in the trial's run list and its result.
#[derive(Serialize)]
struct LineOut<'a> {
    run: usize,
    #[serde(flatten)]
    result: &'a RunResult,
}

/// One run's line as read back.
#[derive(Deserialize)]
pub struct LineIn {
    /// The run's index in the trial's run list.
    pub run: usize,
    /// Its result.
    #[serde(flatten)]
    pub result: RunResult,
}

/// The text of one run's line, newline included (no per-scan trace).
pub fn run_line(run: usize, result: &RunResult) -> Result<String, CliError> {
    let lean;
    let result = if result.trace.is_some() {
        lean = RunResult {
            trace: None,
            ..result.clone()
        };
        &lean
    } else {
        result
    };
    let mut text = serde_json::to_string(&LineOut { run, result })
        .map_err(|e| CliError::Runtime(format!("cannot encode a run's results: {e}")))?;
    text.push('\n');
    Ok(text)
}

/// A results file being written: every line is flushed to the file as it
/// is written.
pub struct Writer {
    file: File,
    path: PathBuf,
}

impl Writer {
    /// Creates (or empties) `path` and writes `header`.
    pub fn create(path: &Path, header: &Header) -> Result<Writer, CliError> {
        let file = File::create(path)
            .map_err(|e| CliError::BadInput(format!("cannot create {}: {e}", path.display())))?;
        let mut w = Writer {
            file,
            path: path.to_path_buf(),
        };
        let mut text = serde_json::to_string(header)
            .map_err(|e| CliError::Runtime(format!("cannot encode the header: {e}")))?;
        text.push('\n');
        w.write(&text)?;
        Ok(w)
    }

    /// Continues `path` after its first `keep` bytes (the header and the
    /// whole lines [`read_results`] found; a line cut short by a kill is
    /// dropped, to be written again).
    pub fn append(path: &Path, keep: u64) -> Result<Writer, CliError> {
        if is_gzip(path) {
            // `keep` counts the unpacked bytes: cutting the packed file
            // there and appending plain lines would ruin it.
            return Err(CliError::BadInput(format!(
                "{} is gzip-compressed: --resume continues only a plain results file (gunzip it first)",
                path.display()
            )));
        }
        let mut file = std::fs::OpenOptions::new()
            .write(true)
            .open(path)
            .map_err(|e| CliError::BadInput(format!("cannot open {}: {e}", path.display())))?;
        let io = |e: std::io::Error| {
            CliError::Runtime(format!("cannot continue {}: {e}", path.display()))
        };
        file.set_len(keep).map_err(io)?;
        file.seek(SeekFrom::End(0)).map_err(io)?;
        Ok(Writer {
            file,
            path: path.to_path_buf(),
        })
    }

    /// Writes `text` (whole lines) and flushes it to the file.
    pub fn write(&mut self, text: &str) -> Result<(), CliError> {
        self.file
            .write_all(text.as_bytes())
            .and_then(|()| self.file.flush())
            .map_err(|e| CliError::Runtime(format!("cannot write {}: {e}", self.path.display())))
    }
}

/// gzip's magic bytes, which start every gzip file.
const GZIP_MAGIC: [u8; 2] = [0x1f, 0x8b];

/// Whether `path` starts with gzip's magic bytes (false when it cannot be
/// read).
fn is_gzip(path: &Path) -> bool {
    let mut magic = [0u8; 2];
    File::open(path)
        .and_then(|mut f| f.read_exact(&mut magic))
        .is_ok_and(|()| magic == GZIP_MAGIC)
}

/// Opens a results file, gunzipping it when it starts with gzip's magic
/// bytes.
pub fn open(path: &Path) -> Result<Box<dyn BufRead>, CliError> {
    let mut file = File::open(path)
        .map_err(|e| CliError::BadInput(format!("cannot open {}: {e}", path.display())))?;
    let mut magic = [0u8; 2];
    let n = file.read(&mut magic).unwrap_or(0);
    file.seek(SeekFrom::Start(0))
        .map_err(|e| CliError::BadInput(format!("cannot read {}: {e}", path.display())))?;
    if n == 2 && magic == GZIP_MAGIC {
        Ok(Box::new(BufReader::new(flate2::read::MultiGzDecoder::new(
            file,
        ))))
    } else {
        Ok(Box::new(BufReader::new(file)))
    }
}

/// What [`read_results`] found.
pub struct Contents {
    /// The header, `None` for an empty file (or one whose header line was
    /// cut short).
    pub header: Option<Header>,
    /// Bytes of the header and of every whole run line.
    pub whole_bytes: u64,
    /// A last line without its newline was left out.
    pub cut_short: bool,
}

/// Reads a results file: the header, then every run line, handed to `each`
/// with its line number. A last line without a newline (a trial killed while
/// writing it) is left out; any other line that is not a run's is an error
/// naming the file and line.
pub fn read_results<F>(path: &Path, mut each: F) -> Result<Contents, CliError>
where
    F: FnMut(usize, LineIn) -> Result<(), CliError>,
{
    let mut reader = open(path)?;
    let mut buf = Vec::new();
    let mut number = 0usize;
    let mut contents = Contents {
        header: None,
        whole_bytes: 0,
        cut_short: false,
    };
    loop {
        buf.clear();
        let n = reader
            .read_until(b'\n', &mut buf)
            .map_err(|e| CliError::BadInput(format!("cannot read {}: {e}", path.display())))?;
        if n == 0 {
            return Ok(contents);
        }
        number += 1;
        if buf.last() != Some(&b'\n') {
            contents.cut_short = true;
            return Ok(contents);
        }
        let text = std::str::from_utf8(&buf).map_err(|_| {
            CliError::BadInput(format!(
                "{} line {number} is not UTF-8 text: not a trial results file",
                path.display()
            ))
        })?;
        if contents.header.is_none() {
            let header: Header = serde_json::from_str(text)
                .ok()
                .filter(|h: &Header| h.format == FORMAT)
                .ok_or_else(|| {
                    CliError::BadInput(format!(
                        "{} is not a trial results file: its first line is not the header `trial --out` writes",
                        path.display()
                    ))
                })?;
            contents.header = Some(header);
        } else {
            let line: LineIn = serde_json::from_str(text).map_err(|e| {
                CliError::BadInput(format!(
                    "{} line {number} is not a run's results: {e}",
                    path.display()
                ))
            })?;
            each(number, line)?;
        }
        contents.whole_bytes += n as u64;
    }
}

/// Reads only the header of a results file (`None`: empty, or its header
/// line cut short).
pub fn read_header(path: &Path) -> Result<Option<Header>, CliError> {
    let mut header = None;
    let mut reader = open(path)?;
    let mut buf = Vec::new();
    reader
        .read_until(b'\n', &mut buf)
        .map_err(|e| CliError::BadInput(format!("cannot read {}: {e}", path.display())))?;
    if buf.last() == Some(&b'\n') {
        header = Some(
            serde_json::from_slice::<Header>(&buf)
                .ok()
                .filter(|h| h.format == FORMAT)
                .ok_or_else(|| {
                    CliError::BadInput(format!(
                        "{} is not a trial results file: its first line is not the header `trial --out` writes",
                        path.display()
                    ))
                })?,
        );
    }
    Ok(header)
}

/// Field specs compared as a results file holds them: a plant map's plants
/// are not written there (its path and what it set are), so a live spec
/// with its map loaded equals the same spec read back.
fn same_specs(a: &[FieldSpec], b: &[FieldSpec]) -> bool {
    let written = |s: &FieldSpec| FieldSpec {
        map: None,
        ..s.clone()
    };
    a.len() == b.len() && a.iter().zip(b).all(|(a, b)| written(a) == written(b))
}

/// How `theirs` differs from `ours`, as the end of a sentence about the file
/// holding `theirs`; `None` when they are of one build, trial and shard.
pub fn difference(ours: &Header, theirs: &Header, compare_shard: bool) -> Option<String> {
    let (a, b) = (&ours.trial, &theirs.trial);
    if ours.build != theirs.build {
        return Some(format!(
            "was written by {}, not by {}",
            theirs.build, ours.build
        ));
    }
    if a.pipelines != b.pipelines {
        return Some(format!(
            "is of pipelines {}, not {}",
            b.pipelines.join(","),
            a.pipelines.join(",")
        ));
    }
    if (a.seeds, a.seed_start) != (b.seeds, b.seed_start) {
        return Some(format!(
            "is of {} seeds from {}, not {} from {}",
            b.seeds, b.seed_start, a.seeds, a.seed_start
        ));
    }
    if a.suite != b.suite
        || a.fields != b.fields
        || !same_specs(&a.specs, &b.specs)
        || a.runs != b.runs
    {
        return Some("is of other fields (suite, --field or a field's keys differ)".into());
    }
    if compare_shard && ours.shard != theirs.shard {
        return Some(format!("is shard {}, not {}", theirs.shard, ours.shard));
    }
    if ours.shard.count != theirs.shard.count {
        return Some(format!(
            "is a shard of {}, not of {} (parts of one split only)",
            theirs.shard.count, ours.shard.count
        ));
    }
    None
}

/// Why `result` is not run `k` of `plan` (`None` when it is).
pub fn not_planned(
    plan: &row_sim::trial::Plan<'_>,
    k: usize,
    result: &RunResult,
) -> Option<String> {
    let Some(run) = plan.get(k) else {
        return Some(format!(
            "names run {k}, and the trial has {} runs",
            plan.len()
        ));
    };
    let (scenario, pipeline, seed) = (
        run.spec.name.as_str(),
        run.options.pipeline.as_str(),
        run.options.seed,
    );
    if result.scenario != scenario || result.pipeline != pipeline || result.seed != seed {
        return Some(format!(
            "has run {k} as {} {} seed {}, but run {k} of the trial is {scenario} {pipeline} seed {seed}",
            result.scenario, result.pipeline, result.seed
        ));
    }
    None
}
