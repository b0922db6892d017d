//! `row-follow trial`: many runs (scenario × pipeline × seed) on every core.

use std::io::Write;
use std::path::PathBuf;
use std::time::Instant;

use indicatif::{ProgressBar, ProgressStyle};
use row_core::PipelineName;
use row_sim::{format_table, jobs, paper_suite, run_trial, summarize, FieldSpec, RunResult};

use super::{field_arg, results_json, CliError};

/// Arguments of `trial`.
#[derive(clap::Args, Debug)]
pub struct TrialArgs {
    /// A built-in suite: `paper` (the default when no --field is given).
    #[arg(long, value_name = "NAME")]
    pub suite: Option<String>,
    /// A field file or built-in scenario to add (repeatable).
    #[arg(long, value_name = "FILE")]
    pub field: Vec<String>,
    /// Pipelines, comma-separated.
    #[arg(long, default_value = "pl,pl-ekf", value_delimiter = ',', value_parser = super::sim::parse_pipeline)]
    pub pipelines: Vec<PipelineName>,
    /// Seeds per scenario and pipeline (0..N).
    #[arg(long, default_value_t = 5)]
    pub seeds: u64,
    /// Worker threads (0: every core).
    #[arg(long, default_value_t = 0)]
    pub threads: usize,
    /// Write every run's results as JSON (`-` for stdout).
    #[arg(long, value_name = "FILE")]
    pub json: Option<PathBuf>,
}

/// Runs `trial`.
pub fn run(args: &TrialArgs) -> Result<(), CliError> {
    let mut specs: Vec<FieldSpec> = Vec::new();
    match args.suite.as_deref() {
        Some("paper") => specs.extend(paper_suite()),
        Some(other) => {
            return Err(CliError::BadInput(format!(
                "unknown suite {other:?} (known: paper)"
            )));
        }
        None if args.field.is_empty() => specs.extend(paper_suite()),
        None => {}
    }
    for f in &args.field {
        specs.push(field_arg::resolve(f)?);
    }
    if args.seeds == 0 {
        return Err(CliError::BadInput("--seeds must be at least 1".into()));
    }
    if args.pipelines.is_empty() {
        return Err(CliError::BadInput("--pipelines names no pipeline".into()));
    }
    let jobs = jobs(&specs, &args.pipelines, args.seeds);
    let bar = ProgressBar::new(jobs.len() as u64);
    bar.set_style(
        ProgressStyle::with_template("{elapsed_precise} [{bar:40}] {pos}/{len} runs {msg}")
            .unwrap_or_else(|_| ProgressStyle::default_bar())
            .progress_chars("=> "),
    );
    let wall = Instant::now();
    let outcomes = run_trial(&jobs, args.threads, |p| {
        bar.set_position(p.done as u64);
        if let Some(r) = p.result {
            bar.set_message(format!("{} {} seed {}", r.scenario, r.pipeline, r.seed));
        }
    });
    bar.finish_and_clear();
    let wall_s = wall.elapsed().as_secs_f64();
    let mut results: Vec<RunResult> = Vec::with_capacity(outcomes.len());
    for (job, outcome) in jobs.iter().zip(outcomes) {
        match outcome {
            Ok(r) => results.push(r),
            Err(e) => {
                return Err(CliError::BadInput(format!("field {}: {e}", job.spec.name)));
            }
        }
    }
    let mut out = results_json::human_output(args.json.as_deref());
    let _ = write!(out, "{}", format_table(&summarize(&results)));
    let sim_s: f64 = results.iter().map(|r| r.sim_seconds).sum();
    let run_wall_s: f64 = results.iter().map(|r| r.wall_seconds).sum();
    let _ = writeln!(
        out,
        "{} runs, {:.0} simulated s in {:.1} wall s: {:.0}× real time per core, {:.0}× overall",
        results.len(),
        sim_s,
        wall_s,
        if run_wall_s > 0.0 {
            sim_s / run_wall_s
        } else {
            0.0
        },
        if wall_s > 0.0 { sim_s / wall_s } else { 0.0 },
    );
    if let Some(path) = &args.json {
        results_json::write(path, &results)?;
    }
    Ok(())
}
