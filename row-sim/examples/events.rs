//! Prints, for each intervention of a run, the trace just before it (true
//! and estimated cross-track error, heading, lane width, how many of the
//! last 40 scans had both rows): `events SCENARIO PIPELINE SEED...`, with
//! `--features ablation` for robust's `OFF=` / `SET=` switches as in
//! `robust_eval`.
use row_sim::{run, PipelineName, RunOptions};

#[cfg(feature = "ablation")]
#[path = "support/ablation_env.rs"]
mod ablation_env;

fn main() {
    let a: Vec<String> = std::env::args().collect();
    let spec = row_sim::scenario(&a[1]).unwrap();
    let p = PipelineName::parse(&a[2]).unwrap();
    #[cfg(feature = "ablation")]
    ablation_env::apply();
    for seed in a[3..].iter().map(|s| s.parse::<u64>().unwrap()) {
        let r = run(
            &spec,
            &RunOptions {
                record_trace: true,
                ..RunOptions::new(p, seed)
            },
        )
        .unwrap();
        let trace = r.trace.unwrap();

        for e in &r.events {
            let before: Vec<_> = trace
                .iter()
                .filter(|t| t.t <= e.time_s && t.t > e.time_s - 1.0)
                .collect();
            let last = before.last().unwrap();
            let max_err = before
                .iter()
                .map(|t| (t.cte_true - t.cte_estimate).abs())
                .fold(0.0f32, f32::max);
            let valid = before
                .iter()
                .filter(|t| t.valid_left && t.valid_right)
                .count();
            println!(
                "seed {seed} s={:6.1} {:?}/{:?} cteT{:+.3} cteE{:+.3} hT{:+.1} hE{:+.1} lwT{:.2} lwE{:.2} maxerr1s {:.3} both-valid {}/{}",
                e.s, e.trigger, e.cause, last.cte_true, last.cte_estimate,
                last.heading_true.to_degrees(), last.heading_estimate.to_degrees(),
                last.lane_width_true, last.lane_width_estimate, max_err, valid, before.len()
            );
        }
    }
}
