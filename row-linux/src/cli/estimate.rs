//! `row-follow estimate --scans FILE [--pipeline P] [--lane-width W]`: a
//! pipeline's perception and estimator on recorded scans (by default `pl`:
//! the row finder alone), configured for rows `W` metres apart (default
//! 0.75 m).
//!
//! FILE holds one scan per line: 1081 comma-separated ranges in metres, where an
//! empty field, `nan` or `0` means no return. Scans are taken 25 ms apart
//! (40 Hz) with the robot standing (no motion samples); the estimate after one
//! line is the prior of the next, as on the robot. For `pl` the estimate is
//! the finder's measurement itself, its heading carried from scan to scan.
//!
//! The file is read a line at a time, so memory does not grow with its length
//! (a line may hold at most [`MAX_LINE_BYTES`]). A regular file is checked in
//! a first pass before anything is printed, so a bad line never leaves half an
//! output; a pipe (`--scans -` for stdin, or a FIFO) cannot be read twice, so
//! each line is estimated and printed as it arrives and a bad line stops the
//! output there (exit 2, as for a file).

use std::fs::File;
use std::io::{BufRead, BufReader, Read};
use std::path::{Path, PathBuf};

use row_core::row_finder::{MAX_LANE_WIDTH, MIN_LANE_WIDTH};
use row_core::{
    BeamGeometry, Follower, FollowerConfig, Instant, PipelineName, Scan, UST10LX_BEAMS,
};
use serde::Serialize;

use super::output::Out;
use super::CliError;
use crate::excerpt::excerpt;

/// Longest line of a scan file, bytes: 1081 ranges of up to 60 characters
/// each. A longer line is refused before more of it is read.
pub const MAX_LINE_BYTES: usize = 64 * 1024;

/// Arguments of `estimate`.
#[derive(clap::Args, Debug)]
pub struct EstimateArgs {
    /// Scan file: one scan per line, 1081 comma-separated ranges in metres
    /// (`-` for stdin, estimated line by line as it arrives).
    #[arg(long, value_name = "FILE")]
    pub scans: PathBuf,
    /// Pipeline whose row finder and estimator run on the scans.
    #[arg(long, default_value = "pl", value_parser = super::parse_pipeline)]
    pub pipeline: PipelineName,
    /// Nominal row spacing of the field, metres (0.2 to 3): the pipeline's
    /// starting lane, its search box and its plausibility limits follow it.
    #[arg(long, value_name = "W", default_value_t = DEFAULT_LANE_WIDTH, value_parser = parse_lane_width)]
    pub lane_width: f32,
}

/// Nominal lane width `estimate` assumes without `--lane-width`, metres (the
/// reference paper's rows).
pub const DEFAULT_LANE_WIDTH: f32 = 0.75;

/// Parses `--lane-width`: a number of metres from 0.2 to 3.
pub fn parse_lane_width(s: &str) -> Result<f32, String> {
    let w: f32 = s
        .trim()
        .parse()
        .map_err(|_| format!("{:?} is not a lane width in metres", excerpt(s)))?;
    if !(MIN_LANE_WIDTH..=MAX_LANE_WIDTH).contains(&w) {
        return Err(format!(
            "{} m is not a lane width this follower handles ({MIN_LANE_WIDTH} to {MAX_LANE_WIDTH} m)",
            excerpt(s.trim())
        ));
    }
    Ok(w)
}

/// One output line.
#[derive(Serialize, Debug, Clone, Copy, PartialEq)]
pub struct EstimateLine {
    /// Distance to the left row, metres.
    pub d_left: f32,
    /// Distance to the right row, metres.
    pub d_right: f32,
    /// Heading relative to the rows, radians.
    pub heading: f32,
    /// The left distance was measured in this scan.
    pub valid_left: bool,
    /// The right distance was measured in this scan.
    pub valid_right: bool,
}

/// Parses one line of ranges into `out` (metres; no return as NaN). `Err` says
/// what is wrong, for the caller to prefix with file and line.
pub fn parse_ranges(line: &str, out: &mut [f32; UST10LX_BEAMS]) -> Result<(), String> {
    let mut count = 0usize;
    for (i, field) in line.split(',').enumerate() {
        let field = field.trim();
        let value = if field.is_empty() || field.eq_ignore_ascii_case("nan") {
            f32::NAN
        } else {
            field
                .parse::<f32>()
                .map_err(|_| format!("value {} ({:?}) is not a number", i + 1, excerpt(field)))?
        };
        if value.is_infinite() || value < 0.0 {
            return Err(format!(
                "value {} ({}) is not a range in metres",
                i + 1,
                excerpt(field)
            ));
        }
        if let Some(slot) = out.get_mut(i) {
            *slot = if value == 0.0 { f32::NAN } else { value };
        }
        count += 1;
    }
    if count != UST10LX_BEAMS {
        return Err(format!("expected {UST10LX_BEAMS} ranges, found {count}"));
    }
    Ok(())
}

/// The scans of a reader, one line at a time, with a reused line buffer.
pub struct ScanLines<R> {
    reader: R,
    name: String,
    line: Vec<u8>,
    number: usize,
}

impl<R: BufRead> ScanLines<R> {
    /// Reads `reader`, called `name` in messages.
    pub fn new(reader: R, name: impl Into<String>) -> Self {
        ScanLines {
            reader,
            name: name.into(),
            line: Vec::new(),
            number: 0,
        }
    }

    /// The next scan into `ranges`: `Ok(false)` at the end; blank lines are
    /// skipped. Errors name the file and the line.
    pub fn next_scan(&mut self, ranges: &mut [f32; UST10LX_BEAMS]) -> Result<bool, CliError> {
        loop {
            self.line.clear();
            self.number += 1;
            let limit = MAX_LINE_BYTES as u64 + 1;
            let n = (&mut self.reader)
                .take(limit)
                .read_until(b'\n', &mut self.line)
                .map_err(|e| {
                    CliError::Runtime(format!(
                        "cannot read scan file {} (line {}): {e}",
                        self.name, self.number
                    ))
                })?;
            if n == 0 {
                return Ok(false);
            }
            if self.line.len() > MAX_LINE_BYTES && !self.line.ends_with(b"\n") {
                return Err(self.bad(format!(
                    "the line is longer than {MAX_LINE_BYTES} bytes (1081 ranges need far fewer)"
                )));
            }
            let text = std::str::from_utf8(&self.line)
                .map_err(|_| self.bad("the line is not text".into()))?;
            if text.trim().is_empty() {
                continue;
            }
            let text = text.trim_end_matches(['\n', '\r']);
            parse_ranges(text, ranges).map_err(|m| self.bad(m))?;
            return Ok(true);
        }
    }

    fn bad(&self, m: String) -> CliError {
        CliError::BadInput(format!("{} line {}: {m}", self.name, self.number))
    }
}

/// Reads and checks every scan of `path` into memory (small files only;
/// `estimate` itself streams).
pub fn read_scans(path: &Path) -> Result<Vec<[f32; UST10LX_BEAMS]>, CliError> {
    let file = open(path)?;
    let mut lines = ScanLines::new(BufReader::new(file), path.display().to_string());
    let mut scans = Vec::new();
    let mut ranges = [f32::NAN; UST10LX_BEAMS];
    while lines.next_scan(&mut ranges)? {
        scans.push(ranges);
    }
    if scans.is_empty() {
        return Err(no_scans(&path.display().to_string()));
    }
    Ok(scans)
}

fn open(path: &Path) -> Result<File, CliError> {
    let file = File::open(path).map_err(|e| {
        CliError::BadInput(format!("cannot read scan file {}: {e}", path.display()))
    })?;
    if file.metadata().is_ok_and(|m| m.is_dir()) {
        return Err(CliError::BadInput(format!(
            "cannot read scan file {}: it is a directory, not a file of scan lines",
            path.display()
        )));
    }
    Ok(file)
}

fn no_scans(name: &str) -> CliError {
    CliError::BadInput(format!("{name} holds no scans"))
}

/// A pipeline's follower on scans 25 ms apart (40 Hz), the robot standing.
pub struct Estimator {
    follower: Follower<UST10LX_BEAMS>,
    scans: u64,
}

impl Estimator {
    /// The follower of `pipeline` with the default configuration for rows
    /// `lane_width` metres apart.
    pub fn new(pipeline: PipelineName, lane_width: f32) -> Result<Self, CliError> {
        let config = FollowerConfig::for_lane_width(lane_width);
        let follower = Follower::for_pipeline(pipeline, &config)
            .map_err(|e| CliError::BadInput(format!("--lane-width {lane_width}: {e}")))?;
        Ok(Estimator { follower, scans: 0 })
    }

    /// The estimate after the next scan.
    pub fn feed(&mut self, ranges: &[f32; UST10LX_BEAMS]) -> EstimateLine {
        let stamp = Instant::from_micros(25_000u64.saturating_mul(self.scans));
        self.scans += 1;
        let scan = Scan::new(*ranges, stamp, BeamGeometry::UST10LX);
        match self.follower.on_scan(&scan) {
            Ok(step) => {
                let e = step.report.estimate.state;
                let m = step.report.measurement;
                EstimateLine {
                    d_left: e.d_left,
                    d_right: e.d_right,
                    heading: e.heading,
                    valid_left: m.valid_left,
                    valid_right: m.valid_right,
                }
            }
            // Stamps always advance, so a refusal cannot happen; report the
            // estimate unchanged with nothing measured if it ever did.
            Err(_) => {
                let e = self.follower.estimate().state;
                EstimateLine {
                    d_left: e.d_left,
                    d_right: e.d_right,
                    heading: e.heading,
                    valid_left: false,
                    valid_right: false,
                }
            }
        }
    }
}

/// The estimates of `pipeline`, for rows `lane_width` metres apart, for a
/// sequence of scans, 25 ms apart (40 Hz).
pub fn estimate(
    scans: &[[f32; UST10LX_BEAMS]],
    pipeline: PipelineName,
    lane_width: f32,
) -> Result<Vec<EstimateLine>, CliError> {
    let mut estimator = Estimator::new(pipeline, lane_width)?;
    Ok(scans.iter().map(|r| estimator.feed(r)).collect())
}

/// Estimates every scan of `lines` and prints it; stops early if stdout's
/// reader goes away. `flush_each` pushes every line out at once (for input
/// that arrives over time). Returns how many scans were read.
fn estimate_all<R: BufRead>(
    lines: &mut ScanLines<R>,
    out: &mut Out<impl std::io::Write>,
    flush_each: bool,
    args: &EstimateArgs,
) -> Result<u64, CliError> {
    let mut estimator = Estimator::new(args.pipeline, args.lane_width)?;
    let mut ranges = [f32::NAN; UST10LX_BEAMS];
    let mut n = 0u64;
    while lines.next_scan(&mut ranges)? {
        n += 1;
        let line = estimator.feed(&ranges);
        let json = serde_json::to_string(&line).map_err(|e| CliError::Runtime(e.to_string()))?;
        out.line(json)?;
        if flush_each {
            out.flush()?;
        }
        if out.is_closed() {
            // The reader went away (e.g. `| head`): stop quietly.
            break;
        }
    }
    out.flush()?;
    Ok(n)
}

/// Runs `estimate`.
pub fn run(args: &EstimateArgs) -> Result<(), CliError> {
    let mut out = Out::stdout();
    if args.scans.as_os_str() == "-" {
        let stdin = std::io::stdin();
        let mut lines = ScanLines::new(stdin.lock(), "stdin");
        if estimate_all(&mut lines, &mut out, true, args)? == 0 {
            return Err(no_scans("stdin"));
        }
        return Ok(());
    }
    let path = &args.scans;
    let name = path.display().to_string();
    let file = open(path)?;
    let regular = file.metadata().is_ok_and(|m| m.is_file());
    if !regular {
        // A FIFO or a device: one pass, as it arrives.
        let mut lines = ScanLines::new(BufReader::new(file), name.clone());
        if estimate_all(&mut lines, &mut out, true, args)? == 0 {
            return Err(no_scans(&name));
        }
        return Ok(());
    }
    // First pass: every line checked, nothing kept.
    let mut lines = ScanLines::new(BufReader::new(file), name.clone());
    let mut ranges = [f32::NAN; UST10LX_BEAMS];
    let mut scans = 0u64;
    while lines.next_scan(&mut ranges)? {
        scans += 1;
    }
    if scans == 0 {
        return Err(no_scans(&name));
    }
    // Second pass: estimate and print.
    let mut lines = ScanLines::new(BufReader::new(open(path)?), name);
    estimate_all(&mut lines, &mut out, false, args)?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn line_of(values: &[&str]) -> String {
        values.join(",")
    }

    #[test]
    fn no_return_spellings() {
        let mut fields = vec!["1.5"; UST10LX_BEAMS];
        fields[0] = "";
        fields[1] = "nan";
        fields[2] = "0";
        fields[3] = "NaN";
        let mut out = [0.0; UST10LX_BEAMS];
        parse_ranges(&line_of(&fields), &mut out).unwrap();
        assert!(out[..4].iter().all(|v| v.is_nan()));
        assert_eq!(out[4], 1.5);
    }

    #[test]
    fn lines_are_read_one_at_a_time() {
        let good = line_of(&vec!["1.5"; UST10LX_BEAMS]);
        let text = format!("{good}\r\n\n  \n{good}\n{}\n", line_of(&["1"; 3]));
        let mut lines = ScanLines::new(text.as_bytes(), "f.csv");
        let mut out = [0.0; UST10LX_BEAMS];
        assert_eq!(lines.next_scan(&mut out), Ok(true));
        assert_eq!(out[1080], 1.5);
        assert_eq!(lines.next_scan(&mut out), Ok(true));
        assert_eq!(
            lines.next_scan(&mut out),
            Err(CliError::BadInput(
                "f.csv line 5: expected 1081 ranges, found 3".into()
            ))
        );
        let long = "1,".repeat(MAX_LINE_BYTES);
        let mut lines = ScanLines::new(long.as_bytes(), "g.csv");
        let e = lines.next_scan(&mut out).unwrap_err().to_string();
        assert!(
            e.starts_with("g.csv line 1: the line is longer than"),
            "{e}"
        );
        let mut lines = ScanLines::new(&b""[..], "h.csv");
        assert_eq!(lines.next_scan(&mut out), Ok(false));
    }

    #[test]
    fn long_bad_values_are_quoted_short() {
        let mut fields = vec!["1.0".to_string(); UST10LX_BEAMS];
        fields[2] = "y".repeat(50_000);
        let mut out = [0.0; UST10LX_BEAMS];
        let e = parse_ranges(&fields.join(","), &mut out).unwrap_err();
        assert_eq!(
            e,
            format!("value 3 (\"{}…\") is not a number", "y".repeat(40))
        );
    }

    #[test]
    fn lane_widths_are_checked() {
        assert_eq!(parse_lane_width("0.9"), Ok(0.9));
        assert_eq!(parse_lane_width(" 0.6 "), Ok(0.6));
        assert_eq!(
            parse_lane_width("wide"),
            Err("\"wide\" is not a lane width in metres".into())
        );
        assert_eq!(
            parse_lane_width("5"),
            Err("5 m is not a lane width this follower handles (0.2 to 3 m)".into())
        );
        assert!(parse_lane_width("NaN").is_err());
        assert!(parse_lane_width("0.1").is_err());
    }

    #[test]
    fn bad_lines_are_named() {
        let mut out = [0.0; UST10LX_BEAMS];
        let short = line_of(&vec!["1.0"; 1000]);
        assert_eq!(
            parse_ranges(&short, &mut out),
            Err("expected 1081 ranges, found 1000".into())
        );
        let mut fields = vec!["1.0"; UST10LX_BEAMS];
        fields[6] = "abc";
        assert_eq!(
            parse_ranges(&line_of(&fields), &mut out),
            Err("value 7 (\"abc\") is not a number".into())
        );
        fields[6] = "-2";
        assert_eq!(
            parse_ranges(&line_of(&fields), &mut out),
            Err("value 7 (-2) is not a range in metres".into())
        );
        fields[6] = "inf";
        assert!(parse_ranges(&line_of(&fields), &mut out).is_err());
    }
}
