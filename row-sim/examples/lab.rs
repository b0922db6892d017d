//! Measure what a part of the `robust` pipeline contributes: run a suite
//! with named fields of its public configuration changed, next to the
//! defaults.
//!
//! Every setting of the `robust` pipeline is a field of
//! [`row_core::RobustConfig`]: its row finder (`finder.*`,
//! `ParallelFinderConfig`), the finder's obstacle tracker (`clearance.*`,
//! `ClearanceConfig`), its lane filter (`filter.*`, `LaneFilterConfig`) and
//! the guidance's `lateral_gain`. `--set NAME=VALUE` changes one for every
//! run (before each run's follower is built, over the defaults for that
//! field's lane width), through [`row_sim::run_trial_tuned`]; `--compare`
//! runs the defaults as well and prints both tables. Other pipelines named
//! with `--pipelines` run unchanged, as a reference.
//!
//! ```text
//! cargo run --release -p row-sim --example lab -- --seeds 20 --first-seed 100 \
//!     --set finder.alley_cut=false --compare
//! cargo run --release -p row-sim --example lab -- --suite field --set clearance.enabled=false
//! cargo run --release -p row-sim --example lab -- --list
//! ```
//!
//! A value the configuration refuses ends the study with the field's name.

use clap::{Parser, ValueEnum};
use row_core::{FollowerConfig, RobustConfig};
use row_sim::{
    field_suite, format_table, paper_suite, run_trial_tuned, summarize, FieldSpec, Job,
    PipelineName, RunOptions, RunResult,
};

/// Runs a suite with fields of the robust pipeline's configuration changed.
#[derive(Parser, Debug)]
#[command(name = "lab")]
struct Args {
    /// The scenarios: the paper suite, or the field suite (whole fields).
    #[arg(long, value_enum, default_value_t = Suite::Paper)]
    suite: Suite,
    /// Only these scenarios of the suite (NAME or NAME@RATE), comma separated.
    #[arg(long, value_delimiter = ',')]
    only: Vec<String>,
    /// Pipelines to run, comma separated.
    #[arg(long, value_delimiter = ',', default_value = "robust")]
    pipelines: Vec<String>,
    /// Seeds per scenario and pipeline.
    #[arg(long, default_value_t = 5)]
    seeds: u64,
    /// The first seed.
    #[arg(long, default_value_t = 0)]
    first_seed: u64,
    /// A change to the robust configuration, NAME=VALUE (repeatable).
    #[arg(long = "set", value_name = "NAME=VALUE")]
    sets: Vec<String>,
    /// Also run the defaults and print their table first.
    #[arg(long)]
    compare: bool,
    /// Worker threads (0: one per core).
    #[arg(long, default_value_t = 0)]
    threads: usize,
    /// List the names `--set` takes with their defaults, and exit.
    #[arg(long)]
    list: bool,
}

#[derive(Clone, Copy, Debug, ValueEnum)]
enum Suite {
    Paper,
    Field,
}

/// One settable field: its name and how to read and write it.
struct Setting {
    name: &'static str,
    get: fn(&RobustConfig) -> String,
    set: fn(&mut RobustConfig, &str) -> Result<(), String>,
}

/// The settable fields of [`RobustConfig`], each as `"name" => path`.
macro_rules! settings {
    ($($name:literal => $first:ident $(. $more:ident)* $([$index:literal])?;)*) => {
        &[$(Setting {
            name: $name,
            get: |c| format!("{:?}", c.$first $(.$more)* $([$index])?),
            set: |c, v| {
                c.$first $(.$more)* $([$index])? = v
                    .parse()
                    .map_err(|_| format!("{} cannot be {v}", $name))?;
                Ok(())
            },
        }),*]
    };
}

const SETTINGS: &[Setting] = settings! {
    "lateral_gain" => lateral_gain;
    "finder.box_x_min" => finder.box_x_min;
    "finder.box_x_max" => finder.box_x_max;
    "finder.box_half_width" => finder.box_half_width;
    "finder.gate" => finder.gate;
    "finder.gate_growth" => finder.gate_growth;
    "finder.max_gate" => finder.max_gate;
    "finder.tukey_scale" => finder.tukey_scale;
    "finder.iterations" => finder.iterations;
    "finder.offset_prior" => finder.offset_prior;
    "finder.slope_prior" => finder.slope_prior;
    "finder.min_points" => finder.min_points;
    "finder.min_line_length" => finder.min_line_length;
    "finder.min_paired_length" => finder.min_paired_length;
    "finder.max_residual_sd" => finder.max_residual_sd;
    "finder.max_curvature_term" => finder.max_curvature_term;
    "finder.alley_min" => finder.alley_min;
    "finder.alley_far_min" => finder.alley_far_min;
    "finder.alley_cut" => finder.alley_cut;
    "finder.section_min_gap" => finder.section_min_gap;
    "finder.alley_hold" => finder.alley_hold;
    "finder.section_quiet" => finder.section_quiet;
    "finder.object_size" => finder.object_size;
    "finder.object_max" => finder.object_max;
    "finder.object_link" => finder.object_link;
    "finder.refine_heading" => finder.refine_heading;
    "finder.stalk_radius" => finder.stalk_radius;
    "clearance.enabled" => finder.clearance.enabled;
    "clearance.look_ahead" => finder.clearance.look_ahead;
    "clearance.row_margin" => finder.clearance.row_margin;
    "clearance.hold" => finder.clearance.hold;
    "clearance.min_width" => finder.clearance.min_width;
    "clearance.min_extent" => finder.clearance.min_extent;
    "clearance.solid_span" => finder.clearance.solid_span;
    "clearance.solid_ratio" => finder.clearance.solid_ratio;
    "clearance.solid_slope" => finder.clearance.solid_slope;
    "filter.q_e" => filter.q[0];
    "filter.q_phi" => filter.q[1];
    "filter.q_w" => filter.q[2];
    "filter.q_k" => filter.q[3];
    "filter.q_period" => filter.q_period;
    "filter.r_distance" => filter.r_distance;
    "filter.r_heading" => filter.r_heading;
    "filter.full_length" => filter.full_length;
    "filter.gate" => filter.gate;
    "filter.reacquire_after" => filter.reacquire_after;
    "filter.max_curvature" => filter.max_curvature;
    "filter.slow_down" => filter.slow_down;
    "filter.slow_from" => filter.slow_from;
    "filter.slow_at" => filter.slow_at;
    "filter.min_speed_factor" => filter.min_speed_factor;
    "filter.shift_agreement" => filter.shift_agreement;
    "filter.section_scans" => filter.section_scans;
};

fn main() {
    let args = Args::parse();
    let defaults = RobustConfig::for_follower(&FollowerConfig::default());
    if args.list {
        for s in SETTINGS {
            println!("{} = {}", s.name, (s.get)(&defaults));
        }
        return;
    }
    // Check every change once on the defaults, so that a bad name or value
    // stops the study before it runs.
    let mut changes = Vec::new();
    for kv in &args.sets {
        let Some((name, value)) = kv.split_once('=') else {
            fail(&format!("--set takes NAME=VALUE, not {kv}"))
        };
        let Some(setting) = SETTINGS.iter().find(|s| s.name == name) else {
            fail(&format!("--set: unknown name {name} (see --list)"))
        };
        let mut probe = defaults;
        (setting.set)(&mut probe, value).unwrap_or_else(|e| fail(&format!("--set: {e}")));
        changes.push((setting, value.to_string()));
    }
    let pipelines: Vec<PipelineName> = args
        .pipelines
        .iter()
        .map(|p| PipelineName::parse(p).unwrap_or_else(|e| fail(&format!("--pipelines: {e}"))))
        .collect();
    let suite = match args.suite {
        Suite::Paper => paper_suite(),
        Suite::Field => field_suite(),
    };
    let chosen = |s: &FieldSpec| {
        args.only.is_empty()
            || args
                .only
                .iter()
                .any(|o| *o == s.name || *o == format!("{}@{}", s.name, s.lidar.rate))
    };
    let mut jobs = Vec::new();
    for spec in suite.into_iter().filter(chosen) {
        for &p in &pipelines {
            for seed in args.first_seed..args.first_seed.saturating_add(args.seeds) {
                jobs.push(Job {
                    spec: spec.clone(),
                    options: RunOptions::new(p, seed),
                });
            }
        }
    }
    if jobs.is_empty() {
        fail("nothing to run (check --only, --pipelines and --seeds)");
    }

    if args.compare {
        println!("defaults:");
        print!("{}", table(&study(&jobs, args.threads, &|_| {})));
        println!();
    }
    let tune = |c: &mut RobustConfig| {
        for (setting, value) in &changes {
            // Checked above: the same value parses again.
            let _ = (setting.set)(c, value);
        }
    };
    if !changes.is_empty() {
        let named: Vec<String> = changes
            .iter()
            .map(|(s, v)| format!("{}={v}", s.name))
            .collect();
        println!("with {}:", named.join(", "));
    }
    print!("{}", table(&study(&jobs, args.threads, &tune)));
}

/// The runs of `jobs` with `tune`, ended with the first error.
fn study(
    jobs: &[Job],
    threads: usize,
    tune: &(dyn Fn(&mut RobustConfig) + Sync),
) -> Vec<RunResult> {
    let results = run_trial_tuned(jobs, threads, tune, |p| {
        eprint!("\r{}/{} runs ", p.done, p.total);
    });
    eprintln!();
    results
        .into_iter()
        .map(|r| r.unwrap_or_else(|e| fail(&e.to_string())))
        .collect()
}

fn table(results: &[RunResult]) -> String {
    format_table(&summarize(results))
}

/// Prints `message` and exits with status 2 (bad input).
fn fail(message: &str) -> ! {
    eprintln!("lab: {message}");
    std::process::exit(2)
}
