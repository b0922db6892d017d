//! Many runs (scenario × pipeline × seed) on every core, results in the order
//! of the jobs whatever the scheduling.
//!
//! A [`Plan`] names the runs without making them: job `k` is computed from
//! `k` when a worker takes it, so planning costs the same for 5 seeds or for
//! [`MAX_RUNS`]; only finished runs' results take memory.

use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;
use std::thread;

use row_core::PipelineName;

use crate::field_file::FieldSpec;
use crate::rig::{untuned, Tuning};
use crate::run::run_tuned;
use crate::run_data::{RunOptions, RunResult, SimError};

/// Most runs one trial may plan. Each run simulates minutes of driving (a
/// second or more of computing) and keeps its result for the table, so a
/// million is already weeks of work on a few cores.
pub const MAX_RUNS: u64 = 1_000_000;

/// Most worker threads a trial may ask for per core: more only adds thread
/// stacks and switching, never speed.
pub const THREADS_PER_CORE: usize = 4;

/// Most worker threads a trial may ask for on any machine.
pub const MAX_THREADS: usize = 256;

/// Most memory the fields of the runs in progress may take together, bytes
/// (estimated from their keys, see
/// [`FieldSpec::object_estimate`](crate::FieldSpec::object_estimate)):
/// every worker builds the field of its own run (each seed draws another
/// field), so fewer workers run at once when the fields are big.
pub const TRIAL_FIELD_BYTES: f64 = 2.0e9;

/// The cores of this machine (1 if it cannot tell).
pub fn cores() -> usize {
    thread::available_parallelism().map_or(1, |n| n.get())
}

/// Most worker threads `--threads` may ask for on this machine:
/// [`THREADS_PER_CORE`] per core, at most [`MAX_THREADS`].
pub fn thread_limit() -> usize {
    cores()
        .saturating_mul(THREADS_PER_CORE)
        .clamp(1, MAX_THREADS)
}

/// Workers a trial of `specs` runs on when asked for `requested` (0: one
/// per core): no more than there are runs (`runs`) and no more than
/// [`TRIAL_FIELD_BYTES`] holds fields of the biggest spec, at least one.
pub fn workers(specs: &[FieldSpec], runs: usize, requested: usize) -> usize {
    let wanted = if requested == 0 { cores() } else { requested };
    let biggest = specs
        .iter()
        .map(|s| s.object_estimate().bytes())
        .fold(0.0f64, f64::max);
    let fit = if biggest > 0.0 {
        // Positive and finite: the cast saturates at usize::MAX at worst.
        (TRIAL_FIELD_BYTES / biggest).floor() as usize
    } else {
        usize::MAX
    };
    wanted.min(fit).min(runs).max(1)
}

/// `threads` as asked, or when 0 as many as [`workers`] picks for `runs`
/// runs of `specs`.
fn threads_for(specs: &[FieldSpec], runs: usize, threads: usize) -> usize {
    if threads == 0 {
        workers(specs, runs, 0)
    } else {
        threads
    }
}

/// A worker thread the operating system would not start (out of memory or
/// of threads); the workers already started finish their current run and
/// stop.
#[derive(Debug)]
pub struct SpawnError {
    /// Workers started before the failure.
    pub started: usize,
    /// Workers asked for.
    pub wanted: usize,
    /// The operating system's reason.
    pub error: std::io::Error,
}

impl core::fmt::Display for SpawnError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        write!(
            f,
            "cannot start worker thread {} of {}: {}",
            self.started + 1,
            self.wanted,
            self.error
        )
    }
}

impl std::error::Error for SpawnError {}

/// One run to make.
#[derive(Clone, Debug)]
pub struct Job {
    /// The field.
    pub spec: FieldSpec,
    /// How to run it.
    pub options: RunOptions,
}

/// Jobs for every spec × pipeline × seed `0..seeds`, in that nesting order.
/// This materialises every job; [`Plan`] does not.
pub fn jobs(specs: &[FieldSpec], pipelines: &[PipelineName], seeds: u64) -> Vec<Job> {
    let mut out = Vec::new();
    for spec in specs {
        for &pipeline in pipelines {
            for seed in 0..seeds {
                out.push(Job {
                    spec: spec.clone(),
                    options: RunOptions::new(pipeline, seed),
                });
            }
        }
    }
    out
}

/// Why a [`Plan`] cannot be made.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PlanError {
    /// No spec, no pipeline or no seed: nothing to run.
    NoRuns,
    /// More than [`MAX_RUNS`] runs (the count, which may exceed `u64`).
    TooManyRuns {
        /// specs × pipelines × seeds.
        runs: u128,
    },
}

impl core::fmt::Display for PlanError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            PlanError::NoRuns => f.write_str("the trial has no runs"),
            PlanError::TooManyRuns { runs } => write!(
                f,
                "the trial has {runs} runs, more than the {MAX_RUNS} one trial may make"
            ),
        }
    }
}

impl std::error::Error for PlanError {}

/// One run of a [`Plan`], borrowed from it.
#[derive(Clone, Copy, Debug)]
pub struct PlannedRun<'a> {
    /// The field.
    pub spec: &'a FieldSpec,
    /// How to run it.
    pub options: RunOptions,
}

/// The runs spec × pipeline × seed `first_seed..first_seed + seeds` (in that
/// nesting order), made on demand: its size does not depend on how many runs
/// it names.
#[derive(Clone, Copy, Debug)]
pub struct Plan<'a> {
    specs: &'a [FieldSpec],
    pipelines: &'a [PipelineName],
    seeds: u64,
    first_seed: u64,
    len: usize,
}

impl<'a> Plan<'a> {
    /// A plan of at least one and at most [`MAX_RUNS`] runs.
    pub fn new(
        specs: &'a [FieldSpec],
        pipelines: &'a [PipelineName],
        seeds: u64,
    ) -> Result<Plan<'a>, PlanError> {
        let runs = specs.len() as u128 * pipelines.len() as u128 * u128::from(seeds);
        if runs == 0 {
            return Err(PlanError::NoRuns);
        }
        if runs > u128::from(MAX_RUNS) {
            return Err(PlanError::TooManyRuns { runs });
        }
        let len = usize::try_from(runs).map_err(|_| PlanError::TooManyRuns { runs })?;
        Ok(Plan {
            specs,
            pipelines,
            seeds,
            first_seed: 0,
            len,
        })
    }

    /// The same plan with seeds counted from `first` (results reported on
    /// seeds never tuned on, say 100..120). The seeds saturate at `u64::MAX`.
    pub fn starting_at(self, first: u64) -> Plan<'a> {
        Plan {
            first_seed: first,
            ..self
        }
    }

    /// The fields, in plan order.
    pub fn specs(&self) -> &'a [FieldSpec] {
        self.specs
    }

    /// The pipelines, in plan order.
    pub fn pipelines(&self) -> &'a [PipelineName] {
        self.pipelines
    }

    /// Seeds per field and pipeline.
    pub fn seeds(&self) -> u64 {
        self.seeds
    }

    /// The first seed.
    pub fn first_seed(&self) -> u64 {
        self.first_seed
    }

    /// Runs of each field (pipelines × seeds): run `k` is of field
    /// `k / runs_per_spec()`.
    pub fn runs_per_spec(&self) -> usize {
        self.len / self.specs.len().max(1)
    }

    /// Runs in the plan.
    pub fn len(&self) -> usize {
        self.len
    }

    /// Never true for a plan made by [`Plan::new`].
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// Run `k` (`None` past the end).
    pub fn get(&self, k: usize) -> Option<PlannedRun<'a>> {
        if k >= self.len {
            return None;
        }
        let k = k as u64;
        let per_spec = self.pipelines.len() as u64 * self.seeds;
        let spec = self.specs.get(usize::try_from(k / per_spec).ok()?)?;
        let pipeline = *self
            .pipelines
            .get(usize::try_from((k / self.seeds) % self.pipelines.len() as u64).ok()?)?;
        Some(PlannedRun {
            spec,
            options: RunOptions::new(pipeline, self.first_seed.saturating_add(k % self.seeds)),
        })
    }

    /// Every run, in order.
    pub fn iter(&self) -> impl Iterator<Item = PlannedRun<'a>> + '_ {
        (0..self.len).filter_map(|k| self.get(k))
    }
}

/// Progress of a trial, given to the callback after each finished run.
#[derive(Clone, Copy, Debug)]
pub struct Progress<'a> {
    /// Runs finished so far.
    pub done: usize,
    /// Runs in the trial.
    pub total: usize,
    /// The run that just finished.
    pub result: Option<&'a RunResult>,
}

/// Runs `jobs` on `threads` threads (0: all cores) and returns their results
/// in job order. `progress` is called from the worker threads after each run.
/// If a worker thread cannot be started, every run reports that as its error.
pub fn run_trial<F>(jobs: &[Job], threads: usize, progress: F) -> Vec<Result<RunResult, SimError>>
where
    F: Fn(Progress<'_>) + Sync,
{
    run_trial_tuned(jobs, threads, &untuned, progress)
}

/// [`run_trial`] with `tune` applied to the `robust` pipeline's
/// configuration in every run (see [`Tuning`]).
pub fn run_trial_tuned<F>(
    jobs: &[Job],
    threads: usize,
    tune: Tuning<'_>,
    progress: F,
) -> Vec<Result<RunResult, SimError>>
where
    F: Fn(Progress<'_>) + Sync,
{
    let threads = if threads == 0 { cores() } else { threads };
    run_indexed(
        jobs.len(),
        |k| jobs.get(k).map(|j| (&j.spec, j.options)),
        threads,
        tune,
        progress,
    )
    .unwrap_or_else(|e| {
        let message = e.to_string();
        jobs.iter()
            .map(|_| Err(SimError::Option(message.clone())))
            .collect()
    })
}

/// Runs every run of `plan` on `threads` threads (0: as [`workers`] picks)
/// and returns their results in plan order; memory grows with the runs
/// finished only. `progress` is called from the worker threads after each
/// run. A worker thread that cannot be started stops the trial.
pub fn run_plan<F>(
    plan: &Plan<'_>,
    threads: usize,
    progress: F,
) -> Result<Vec<Result<RunResult, SimError>>, SpawnError>
where
    F: Fn(Progress<'_>) + Sync,
{
    let threads = threads_for(plan.specs, plan.len(), threads);
    run_indexed(
        plan.len(),
        |k| plan.get(k).map(|r| (r.spec, r.options)),
        threads,
        &untuned,
        progress,
    )
}

/// Runs the runs `selected` (indices into `plan`) on `threads` threads (0:
/// as [`workers`] picks) and hands each result with its index to `each` as
/// it finishes, from the worker threads, in no particular order. Nothing is
/// kept: memory does not grow with the runs. A worker thread that cannot be
/// started stops the trial (the runs under way finish and are handed on).
pub fn run_streamed<F>(
    plan: &Plan<'_>,
    selected: &[usize],
    threads: usize,
    each: F,
) -> Result<(), SpawnError>
where
    F: Fn(usize, Result<RunResult, SimError>) + Sync,
{
    let threads = threads_for(plan.specs, selected.len(), threads);
    run_each(
        selected.len(),
        |i| {
            let k = *selected.get(i)?;
            plan.get(k).map(|r| (k, r.spec, r.options))
        },
        threads,
        &untuned,
        each,
    )
}

/// Runs `total` runs on `threads` workers (at least one, at most `total`)
/// and returns their results in order.
fn run_indexed<'s, G, F>(
    total: usize,
    get: G,
    threads: usize,
    tune: Tuning<'_>,
    progress: F,
) -> Result<Vec<Result<RunResult, SimError>>, SpawnError>
where
    G: Fn(usize) -> Option<(&'s FieldSpec, RunOptions)> + Sync,
    F: Fn(Progress<'_>) + Sync,
{
    let done = AtomicUsize::new(0);
    // Filled as runs finish (not sized up front), sorted at the end.
    let finished: Mutex<Vec<(usize, Result<RunResult, SimError>)>> = Mutex::new(Vec::new());
    run_each(
        total,
        |k| get(k).map(|(spec, options)| (k, spec, options)),
        threads,
        tune,
        |k, result| {
            let n = done.fetch_add(1, Ordering::Relaxed) + 1;
            progress(Progress {
                done: n,
                total,
                result: result.as_ref().ok(),
            });
            if let Ok(mut f) = finished.lock() {
                f.push((k, result));
            }
        },
    )?;
    let mut finished = finished.into_inner().unwrap_or_default();
    finished.sort_by_key(|(k, _)| *k);
    let mut out = Vec::with_capacity(total);
    let mut runs = finished.into_iter().peekable();
    for k in 0..total {
        match runs.next_if(|(j, _)| *j == k) {
            Some((_, r)) => out.push(r),
            None => out.push(Err(SimError::Option("a run did not finish".into()))),
        }
    }
    Ok(out)
}

/// Runs `get(0..total)` on `threads` workers (at least one, at most
/// `total`); `get(i)` names the run and the index `each` receives with its
/// result.
fn run_each<'s, G, F>(
    total: usize,
    get: G,
    threads: usize,
    tune: Tuning<'_>,
    each: F,
) -> Result<(), SpawnError>
where
    G: Fn(usize) -> Option<(usize, &'s FieldSpec, RunOptions)> + Sync,
    F: Fn(usize, Result<RunResult, SimError>) + Sync,
{
    let threads = threads.clamp(1, total.max(1));
    let next = AtomicUsize::new(0);
    let worker = || loop {
        let i = next.fetch_add(1, Ordering::Relaxed);
        let Some((k, spec, options)) = get(i) else {
            break;
        };
        each(k, run_tuned(spec, &options, tune));
    };
    thread::scope(|scope| {
        for started in 0..threads {
            if let Err(error) = thread::Builder::new().spawn_scoped(scope, worker) {
                // No run is taken after this; the started ones end theirs.
                next.store(total, Ordering::Relaxed);
                return Err(SpawnError {
                    started,
                    wanted: threads,
                    error,
                });
            }
        }
        Ok(())
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_plan_names_the_same_runs_as_the_jobs() {
        let specs = [
            crate::suite::lane_a(),
            crate::suite::lane_b(),
            crate::suite::es1(),
        ];
        let pipelines = PipelineName::ALL;
        let js = jobs(&specs, pipelines, 3);
        let plan = Plan::new(&specs, pipelines, 3).unwrap();
        assert_eq!(plan.len(), js.len());
        let planned: Vec<(String, RunOptions)> = plan
            .iter()
            .map(|r| (r.spec.name.clone(), r.options))
            .collect();
        let listed: Vec<(String, RunOptions)> = js
            .iter()
            .map(|j| (j.spec.name.clone(), j.options))
            .collect();
        assert_eq!(planned, listed);
        assert!(plan.get(plan.len()).is_none());
    }

    #[test]
    fn a_plan_can_start_at_any_seed() {
        let specs = [crate::suite::lane_a()];
        let p = [PipelineName::Pl, PipelineName::PlEkf];
        let plan = Plan::new(&specs, &p, 20).unwrap().starting_at(100);
        let seeds: Vec<(PipelineName, u64)> = plan
            .iter()
            .map(|r| (r.options.pipeline, r.options.seed))
            .collect();
        assert_eq!(seeds.len(), 40);
        assert_eq!(seeds[0], (PipelineName::Pl, 100));
        assert_eq!(seeds[19], (PipelineName::Pl, 119));
        assert_eq!(seeds[20], (PipelineName::PlEkf, 100));
        let top = Plan::new(&specs, &p, 2).unwrap().starting_at(u64::MAX);
        assert!(top.iter().all(|r| r.options.seed == u64::MAX));
    }

    #[test]
    fn big_fields_run_on_fewer_workers() {
        let small = [crate::suite::lane_a()];
        assert_eq!(workers(&small, 100, 8), 8);
        assert_eq!(workers(&small, 3, 8), 3);
        assert_eq!(workers(&small, 100, 0), cores().min(100));
        // About 0.9 GB a field: two fit in the trial's 2 GB.
        let big = FieldSpec {
            length: 1000.0,
            rows: 5,
            plant_spacing: 0.02,
            leaves_per_plant: 20.0,
            ..FieldSpec::default()
        };
        let bytes = big.object_estimate().bytes();
        assert!(bytes > 0.8e9 && bytes < 1.0e9, "{bytes}");
        assert_eq!(workers(&[small[0].clone(), big], 100, 8), 2);
        assert!(thread_limit() >= 1 && thread_limit() <= MAX_THREADS);
    }

    #[test]
    fn absurd_plans_are_refused_without_allocating() {
        let specs = [crate::suite::lane_a()];
        let p = [PipelineName::Pl];
        assert_eq!(Plan::new(&specs, &p, 0).unwrap_err(), PlanError::NoRuns);
        assert_eq!(Plan::new(&[], &p, 5).unwrap_err(), PlanError::NoRuns);
        assert_eq!(
            Plan::new(&specs, &p, u64::MAX).unwrap_err(),
            PlanError::TooManyRuns {
                runs: u128::from(u64::MAX)
            }
        );
        assert!(Plan::new(&specs, &p, MAX_RUNS).is_ok());
        let big = Plan::new(&specs, &p, MAX_RUNS).unwrap();
        let last = big.get(big.len() - 1).unwrap();
        assert_eq!(last.options.seed, MAX_RUNS - 1);
        assert!(Plan::new(&specs, &p, MAX_RUNS + 1).is_err());
    }
}
