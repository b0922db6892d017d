//! Many runs (scenario × pipeline × seed) on every core, results in the order
//! of the jobs whatever the scheduling.

use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;

use row_core::PipelineName;

use crate::field_file::FieldSpec;
use crate::run::{run, RunOptions, RunResult, SimError};

/// One run to make.
#[derive(Clone, Debug)]
pub struct Job {
    /// The field.
    pub spec: FieldSpec,
    /// How to run it.
    pub options: RunOptions,
}

/// Jobs for every spec × pipeline × seed `0..seeds`, in that nesting order.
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
pub fn run_trial<F>(jobs: &[Job], threads: usize, progress: F) -> Vec<Result<RunResult, SimError>>
where
    F: Fn(Progress<'_>) + Sync,
{
    let threads = if threads == 0 {
        std::thread::available_parallelism().map_or(1, |n| n.get())
    } else {
        threads
    }
    .min(jobs.len().max(1));
    let next = AtomicUsize::new(0);
    let done = AtomicUsize::new(0);
    let slots: Mutex<Vec<Option<Result<RunResult, SimError>>>> =
        Mutex::new((0..jobs.len()).map(|_| None).collect());
    std::thread::scope(|scope| {
        for _ in 0..threads {
            scope.spawn(|| loop {
                let k = next.fetch_add(1, Ordering::Relaxed);
                let Some(job) = jobs.get(k) else { break };
                let result = run(&job.spec, &job.options);
                let finished = done.fetch_add(1, Ordering::Relaxed) + 1;
                progress(Progress {
                    done: finished,
                    total: jobs.len(),
                    result: result.as_ref().ok(),
                });
                if let Ok(mut s) = slots.lock() {
                    s[k] = Some(result);
                }
            });
        }
    });
    slots
        .into_inner()
        .unwrap_or_default()
        .into_iter()
        .map(|r| r.unwrap_or_else(|| Err(SimError::Option("a run did not finish".into()))))
        .collect()
}
