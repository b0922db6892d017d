//! `row-follow trial`: many runs (scenario × pipeline × seed) on every core.

use std::path::PathBuf;
use std::time::Instant;

use indicatif::{ProgressBar, ProgressStyle};
use row_core::PipelineName;
use row_sim::trial::{
    cores, run_plan, thread_limit, workers, Plan, PlanError, MAX_RUNS, MAX_THREADS,
    THREADS_PER_CORE, TRIAL_FIELD_BYTES,
};
use row_sim::{
    field_suite, format_table, paper_suite, run_with, summarize, Field, FieldSpec, RunOptions,
    RunResult,
};

use super::{field_arg, results_json, CliError};

/// Arguments of `trial`.
#[derive(clap::Args, Debug)]
pub struct TrialArgs {
    /// A built-in suite: `paper` (the default when no --field is given) or
    /// `field` (whole fields with headland turns).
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
}

/// Runs `trial`.
pub fn run(args: &TrialArgs) -> Result<(), CliError> {
    let mut specs: Vec<FieldSpec> = Vec::new();
    match args.suite.as_deref() {
        Some("paper") => specs.extend(paper_suite()),
        Some("field") => specs.extend(field_suite()),
        Some(other) => {
            return Err(CliError::BadInput(format!(
                "unknown suite {other:?} (known: paper, field)"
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
    // Checked before anything is planned: a plan makes its runs one at a
    // time, but the results of a million runs are all the memory wanted.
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
    let threads = workers(&specs, plan.len(), args.threads);
    let asked = if args.threads == 0 {
        cores().min(plan.len())
    } else {
        args.threads.min(plan.len())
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
    let bar = ProgressBar::new(plan.len() as u64);
    bar.set_style(
        ProgressStyle::with_template("{elapsed_precise} [{bar:40}] {pos}/{len} runs {msg}")
            .unwrap_or_else(|_| ProgressStyle::default_bar())
            .progress_chars("=> "),
    );
    let wall = Instant::now();
    let outcomes = run_plan(&plan, threads, |p| {
        bar.set_position(p.done as u64);
        if let Some(r) = p.result {
            bar.set_message(format!("{} {} seed {}", r.scenario, r.pipeline, r.seed));
        }
    });
    bar.finish_and_clear();
    let outcomes = outcomes.map_err(|e| CliError::Runtime(format!("{e}; try fewer --threads")))?;
    let wall_s = wall.elapsed().as_secs_f64();
    let mut results: Vec<RunResult> = Vec::with_capacity(outcomes.len());
    for (job, outcome) in plan.iter().zip(outcomes) {
        match outcome {
            Ok(r) => results.push(r),
            Err(e) => {
                return Err(CliError::BadInput(format!("field {}: {e}", job.spec.name)));
            }
        }
    }
    let mut out = results_json::human_output(args.json.as_deref());
    out.text(&format_table(&summarize(&results)))?;
    let sim_s: f64 = results.iter().map(|r| r.sim_seconds).sum();
    let run_wall_s: f64 = results.iter().map(|r| r.wall_seconds).sum();
    out.line(format_args!(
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
    ))?;
    out.flush()?;
    if let Some(path) = &args.json {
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
