//! `row-follow trial`: many runs (scenario × pipeline × seed) on every core,
//! or one shard of them (`--shard`), streamed to a results file (`--out`),
//! and `trial merge` of the shards' files.

use std::path::PathBuf;
use std::sync::Mutex;
use std::time::Instant;

use indicatif::{ProgressBar, ProgressStyle};
use row_core::PipelineName;
use row_sim::shard::{shard_runs, Shard};
use row_sim::trial::{
    cores, run_streamed, thread_limit, workers, Plan, PlanError, MAX_RUNS, MAX_THREADS,
    THREADS_PER_CORE, TRIAL_FIELD_BYTES,
};
use row_sim::{
    field_suite, format_table, paper_suite, run_with, Field, FieldSpec, RunOptions, RunResult,
    SimError, Summary,
};

use super::trial_file::{self, Build, Header, TrialSpec, Writer, FORMAT};
use super::{field_arg, results_json, trial_merge, trial_shard, CliError};

/// Arguments of `trial`.
#[derive(clap::Args, Debug)]
#[command(args_conflicts_with_subcommands = true)]
pub struct TrialArgs {
    /// `trial merge PART...`: the shards' results as one trial.
    #[command(subcommand)]
    pub command: Option<TrialCommand>,
    /// A built-in suite: `paper` (the default when no --field is given),
    /// `field` (whole fields with headland turns) or `fre` (Field Robot
    /// Event navigation tasks, a field drawn per seed).
    #[arg(long, value_name = "NAME")]
    pub suite: Option<String>,
    /// A field file or built-in scenario to add (repeatable).
    #[arg(long, value_name = "FILE")]
    pub field: Vec<String>,
    /// Pipelines, comma-separated.
    #[arg(long, default_value = "pl,pl-ekf", value_delimiter = ',', value_parser = super::parse_pipeline)]
    pub pipelines: Vec<PipelineName>,
    /// Seeds per scenario and pipeline (0..N); a trial makes at most
    /// 1000000 runs (scenarios × pipelines × seeds).
    #[arg(long, default_value_t = 5)]
    pub seeds: u64,
    /// First seed: the runs use seeds FIRST..FIRST+N (report on seeds you
    /// never tuned on).
    #[arg(long, value_name = "FIRST", default_value_t = 0)]
    pub seed_start: u64,
    /// Worker threads (0: every core); at most 4 per core and 256, fewer
    /// when the fields are big.
    #[arg(long, default_value_t = 0)]
    pub threads: usize,
    /// Write every run's results as JSON (`-` for stdout).
    #[arg(long, value_name = "FILE")]
    pub json: Option<PathBuf>,
    /// Draw the first seed's run of every field of several lanes and every
    /// pipeline as SVG into DIR (`FIELD-PIPELINE-seedN.svg`), the run
    /// simulated again with its path kept.
    #[arg(long, value_name = "DIR")]
    pub svg: Option<PathBuf>,
    /// Run only shard K of N (0 <= K < N): a fixed slice of the runs, the N
    /// slices balanced by expected simulated time. `auto`: K and N from a
    /// Slurm array job or a Kubernetes Indexed Job (with --shards N).
    #[arg(long, value_name = "K/N|auto")]
    pub shard: Option<String>,
    /// The number of shards, for `--shard auto` in a Kubernetes Indexed Job
    /// (its `completions`).
    #[arg(long, value_name = "N")]
    pub shards: Option<u64>,
    /// Stream the results to FILE: a header line (build, fields, pipelines,
    /// seeds, shard), then one JSON line per run as it finishes, flushed.
    #[arg(long, value_name = "FILE.jsonl")]
    pub out: Option<PathBuf>,
    /// Continue the --out file of a trial that was stopped: the runs it
    /// holds are not run again (a last line cut short is written again).
    #[arg(long, requires = "out")]
    pub resume: bool,
}

/// Subcommands of `trial`.
#[derive(clap::Subcommand, Debug)]
pub enum TrialCommand {
    /// Merge the --out files of a trial's shards (plain or gzip): checks that
    /// they are of one build and trial, overlap nowhere and miss no run, and
    /// prints the table the whole trial prints.
    Merge(trial_merge::MergeArgs),
}

/// The fields of a trial, as the arguments name them.
fn trial_specs(args: &TrialArgs) -> Result<(Option<String>, Vec<FieldSpec>), CliError> {
    let mut specs: Vec<FieldSpec> = Vec::new();
    let suite = match args.suite.as_deref() {
        Some("paper") => {
            specs.extend(paper_suite());
            Some("paper")
        }
        Some("field") => {
            specs.extend(field_suite());
            Some("field")
        }
        Some("fre") => {
            specs.extend(row_sim::fre_suite());
            Some("fre")
        }
        Some(other) => {
            return Err(CliError::BadInput(format!(
                "unknown suite {other:?} (known: paper, field, fre)"
            )));
        }
        None if args.field.is_empty() => {
            specs.extend(paper_suite());
            Some("paper")
        }
        None => None,
    };
    for f in &args.field {
        specs.push(field_arg::resolve(f)?);
    }
    Ok((suite.map(str::to_string), specs))
}

/// The progress bar of a trial (or shard): runs done of its total, the
/// time left, the run that just finished.
fn progress_bar(total: usize, done: usize, shard: Shard) -> ProgressBar {
    let bar = ProgressBar::new(total as u64);
    let prefix = if shard == Shard::WHOLE {
        String::new()
    } else {
        format!("shard {shard} ")
    };
    bar.set_style(
        ProgressStyle::with_template(&format!(
            "{prefix}{{elapsed_precise}} [{{bar:40}}] {{pos}}/{{len}} runs, ETA {{eta}} {{msg}}"
        ))
        .unwrap_or_else(|_| ProgressStyle::default_bar())
        .progress_chars("=> "),
    );
    bar.set_position(done as u64);
    bar.reset_eta();
    bar
}

/// What the runs of this process add up to, beside the table.
#[derive(Default)]
struct Made {
    runs: usize,
    sim_seconds: f64,
    wall_seconds: f64,
    /// The first run (in run order) that failed, and why.
    failed: Option<(usize, SimError)>,
    /// The first write to --out that failed.
    write_error: Option<CliError>,
}

/// Runs `trial`.
pub fn run(args: &TrialArgs) -> Result<(), CliError> {
    if let Some(TrialCommand::Merge(merge)) = &args.command {
        return trial_merge::run(merge);
    }
    let (suite, specs) = trial_specs(args)?;
    if args.seeds == 0 {
        return Err(CliError::BadInput("--seeds must be at least 1".into()));
    }
    if args.pipelines.is_empty() {
        return Err(CliError::BadInput("--pipelines names no pipeline".into()));
    }
    // Checked before anything is planned: a plan makes its runs one at a
    // time, and only their table (and --json's document) takes memory.
    let plan = Plan::new(&specs, &args.pipelines, args.seeds).map_err(|e| match e {
        PlanError::NoRuns => CliError::BadInput("the trial has no runs".into()),
        PlanError::TooManyRuns { runs } => CliError::BadInput(format!(
            "--seeds {} makes {runs} runs ({} scenarios × {} pipelines × {} seeds), more than the {MAX_RUNS} a trial may make",
            args.seeds,
            specs.len(),
            args.pipelines.len(),
            args.seeds
        )),
    })?
    .starting_at(args.seed_start);
    let limit = thread_limit();
    if args.threads > limit {
        return Err(CliError::BadInput(format!(
            "--threads {} is more than the {limit} this machine allows ({THREADS_PER_CORE} per core on its {} cores, at most {MAX_THREADS})",
            args.threads,
            cores()
        )));
    }
    let shard = trial_shard::resolve(args.shard.as_deref(), args.shards, |name| {
        std::env::var(name).ok()
    })?;
    let selected = shard_runs(&plan, shard);
    let header = Header {
        format: FORMAT.into(),
        build: Build::this(),
        trial: TrialSpec {
            suite,
            fields: args.field.clone(),
            specs: specs.clone(),
            pipelines: args
                .pipelines
                .iter()
                .map(|p| p.as_str().to_string())
                .collect(),
            seeds: args.seeds,
            seed_start: args.seed_start,
            runs: plan.len() as u64,
        },
        shard,
        shard_runs: selected.len() as u64,
    };

    let summary = Mutex::new(Summary::new());
    // Only --json keeps the runs: its document is written at the end.
    let kept: Mutex<Vec<(usize, RunResult)>> = Mutex::new(Vec::new());
    let keep = |k: usize, r: &RunResult| {
        if args.json.is_some() {
            if let Ok(mut kept) = kept.lock() {
                kept.push((
                    k,
                    RunResult {
                        trace: None,
                        ..r.clone()
                    },
                ));
            }
        }
    };
    let mut done = vec![false; plan.len()];
    let mut resumed = 0usize;
    let writer = match &args.out {
        None => None,
        Some(path) => Some(Mutex::new(if args.resume && path.exists() {
            let mut add = |number: usize, line: trial_file::LineIn| -> Result<(), CliError> {
                let k = line.run;
                let at = |why: String| {
                    CliError::BadInput(format!("{} line {number} {why}", path.display()))
                };
                if let Some(why) = trial_file::not_planned(&plan, k, &line.result) {
                    return Err(at(why));
                }
                if selected.binary_search(&k).is_err() {
                    return Err(at(format!("has run {k}, which is not in shard {shard}")));
                }
                if let Some(seen) = done.get_mut(k) {
                    if *seen {
                        return Err(at(format!("has run {k} a second time")));
                    }
                    *seen = true;
                }
                resumed += 1;
                if let Ok(mut s) = summary.lock() {
                    s.add(k, &line.result);
                }
                keep(k, &line.result);
                Ok(())
            };
            match trial_file::read_header(path)? {
                None => Writer::create(path, &header)?,
                Some(theirs) => {
                    if let Some(why) = trial_file::difference(&header, &theirs, true) {
                        return Err(CliError::BadInput(format!(
                            "cannot resume {}: it {why}; give another --out or remove it",
                            path.display()
                        )));
                    }
                    let contents = trial_file::read_results(path, &mut add)?;
                    Writer::append(path, contents.whole_bytes)?
                }
            }
        } else {
            Writer::create(path, &header)?
        })),
    };
    let todo: Vec<usize> = selected
        .iter()
        .copied()
        .filter(|&k| !done.get(k).copied().unwrap_or(false))
        .collect();
    drop(done);

    let threads = workers(&specs, todo.len(), args.threads);
    let asked = if args.threads == 0 {
        cores().min(todo.len())
    } else {
        args.threads.min(todo.len())
    };
    if threads < asked {
        eprintln!(
            "row-follow: running {threads} of {asked} threads: the biggest field needs about {:.0} MB, and the fields built at once are kept within {:.0} GB",
            specs
                .iter()
                .map(|s| s.object_estimate().bytes())
                .fold(0.0f64, f64::max)
                / 1e6,
            TRIAL_FIELD_BYTES / 1e9
        );
    }
    let bar = progress_bar(selected.len(), resumed, shard);
    let made = Mutex::new(Made::default());
    let wall = Instant::now();
    let outcome = run_streamed(&plan, &todo, threads, |k, result| match result {
        Ok(r) => {
            let written = match &writer {
                None => Ok(()),
                Some(w) => trial_file::run_line(k, &r).and_then(|line| match w.lock() {
                    Ok(mut w) => w.write(&line),
                    Err(_) => Err(CliError::Runtime("a worker thread failed".into())),
                }),
            };
            if let Ok(mut s) = summary.lock() {
                s.add(k, &r);
            }
            keep(k, &r);
            if let Ok(mut m) = made.lock() {
                m.runs += 1;
                m.sim_seconds += r.sim_seconds;
                m.wall_seconds += r.wall_seconds;
                if let Err(e) = written {
                    m.write_error.get_or_insert(e);
                }
            }
            bar.inc(1);
            bar.set_message(format!("{} {} seed {}", r.scenario, r.pipeline, r.seed));
        }
        Err(e) => {
            if let Ok(mut m) = made.lock() {
                let earlier = match &m.failed {
                    Some((j, _)) => k < *j,
                    None => true,
                };
                if earlier {
                    m.failed = Some((k, e));
                }
            }
            bar.inc(1);
        }
    });
    bar.finish_and_clear();
    outcome.map_err(|e| CliError::Runtime(format!("{e}; try fewer --threads")))?;
    let wall_s = wall.elapsed().as_secs_f64();
    let made = made.into_inner().unwrap_or_default();
    if let Some((k, e)) = made.failed {
        let name = plan.get(k).map_or("?", |r| r.spec.name.as_str());
        return Err(CliError::BadInput(format!("field {name}: {e}")));
    }
    if let Some(e) = made.write_error {
        return Err(e);
    }
    let mut summary = summary.into_inner().unwrap_or_default();
    let mut out = results_json::human_output(args.json.as_deref());
    out.text(&format_table(&summary.rows()))?;
    let sim_s = made.sim_seconds;
    let run_wall_s = made.wall_seconds;
    let from_file = match (&args.out, resumed) {
        (Some(path), n) if n > 0 => format!(" (and {n} earlier runs from {})", path.display()),
        _ => String::new(),
    };
    out.line(format_args!(
        "{} runs, {:.0} simulated s in {:.1} wall s: {:.0}× real time per core, {:.0}× overall{from_file}",
        made.runs,
        sim_s,
        wall_s,
        if run_wall_s > 0.0 {
            sim_s / run_wall_s
        } else {
            0.0
        },
        if wall_s > 0.0 { sim_s / wall_s } else { 0.0 },
    ))?;
    out.flush()?;
    if let Some(path) = &args.json {
        let mut kept = kept.into_inner().unwrap_or_default();
        kept.sort_by_key(|(k, _)| *k);
        let results: Vec<RunResult> = kept.into_iter().map(|(_, r)| r).collect();
        results_json::write(path, &results)?;
    }
    if let Some(dir) = &args.svg {
        draw_fields(dir, &specs, &args.pipelines, args.seed_start)?;
    }
    Ok(())
}

/// `--svg DIR`: the first seed's run of every multi-lane field and pipeline,
/// simulated again (runs are deterministic) with a path recorder, drawn.
fn draw_fields(
    dir: &std::path::Path,
    specs: &[FieldSpec],
    pipelines: &[PipelineName],
    seed: u64,
) -> Result<(), CliError> {
    std::fs::create_dir_all(dir)
        .map_err(|e| CliError::Runtime(format!("cannot create {}: {e}", dir.display())))?;
    for spec in specs.iter().filter(|s| s.lanes > 1) {
        for &pipeline in pipelines {
            // The trial's options for this job.
            let options = RunOptions::new(pipeline, seed);
            let field = Field::generate(spec, seed);
            let mut path = super::svg::PathRecorder::default();
            let result = run_with(&field, &options, &mut path)
                .map_err(|e| CliError::BadInput(format!("field {}: {e}", spec.name)))?;
            let file = dir.join(format!(
                "{}-{}-seed{seed}.svg",
                spec.name,
                pipeline.as_str()
            ));
            super::svg::write_field(&file, spec, &options, &result, &path.samples)?;
        }
    }
    Ok(())
}
