//! Suite table for a seed range: `robust_eval FIRST COUNT PIPELINES [SCENARIO[@RATE]...]`.
#[path = "support/ablation_env.rs"]
mod ablation_env;

use row_sim::{format_table, paper_suite, run_trial, summarize, Job, PipelineName, RunOptions};

fn main() {
    let mut args = std::env::args().skip(1);
    let first: u64 = args.next().and_then(|s| s.parse().ok()).unwrap_or(0);
    let count: u64 = args.next().and_then(|s| s.parse().ok()).unwrap_or(5);
    let pipelines: Vec<PipelineName> = args
        .next()
        .unwrap_or_else(|| "pl-ekf,robust".into())
        .split(',')
        .map(|p| PipelineName::parse(p).expect("pipeline"))
        .collect();
    let only: Vec<String> = args.collect();
    ablation_env::apply();
    let mut jobs = Vec::new();
    for spec in paper_suite() {
        let tag = format!("{}@{}", spec.name, spec.lidar.rate);
        if !(only.is_empty() || only.contains(&spec.name) || only.contains(&tag)) {
            continue;
        }
        for &p in &pipelines {
            for seed in first..first + count {
                jobs.push(Job {
                    spec: spec.clone(),
                    options: RunOptions::new(p, seed),
                });
            }
        }
    }
    let results = run_trial(&jobs, 0, |_| {});
    let ok: Vec<_> = results.into_iter().filter_map(Result::ok).collect();
    if std::env::var("EVENTS").is_ok() {
        for r in &ok {
            for e in &r.events {
                println!(
                    "{} {} {} s={:.1} {:?} {:?} {:?}",
                    r.scenario,
                    r.pipeline,
                    r.seed,
                    e.s,
                    e.trigger,
                    e.cause,
                    e.estimate_error.map(|e| (e.cte, e.heading.to_degrees()))
                );
            }
        }
    }
    print!("{}", format_table(&summarize(&ok)));
}
