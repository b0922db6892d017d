//! Scores the field suite (or the named fields of it) against the field
//! layer's goals: fields driven without any intervention, share of turns
//! done, longest turn, share of lane ends with at most 1 m of overshoot and
//! row ends declared early. With `-v` every run with trouble is listed.
//! `cargo run --release -p row-sim --example field_eval -- PIPELINE FIRST_SEED SEEDS [-v] [NAME...]`
//! (with `--features ablation` for `OFF=` / `SET=`)

use row_sim::{field_suite, run_trial, Job, PipelineName, RunOptions};

#[cfg(feature = "ablation")]
#[path = "support/ablation_env.rs"]
mod ablation_env;

fn main() {
    #[cfg(feature = "ablation")]
    ablation_env::apply();
    let mut args = std::env::args().skip(1);
    let pipeline = args
        .next()
        .and_then(|s| s.parse::<PipelineName>().ok())
        .unwrap_or(PipelineName::PlEkf);
    let first: u64 = args.next().and_then(|s| s.parse().ok()).unwrap_or(0);
    let seeds: u64 = args.next().and_then(|s| s.parse().ok()).unwrap_or(20);
    let mut verbose = false;
    let mut only = Vec::new();
    for a in args {
        if a == "-v" {
            verbose = true;
        } else {
            only.push(a);
        }
    }
    let specs: Vec<_> = field_suite()
        .into_iter()
        .filter(|s| only.is_empty() || only.contains(&s.name))
        .collect();
    let mut jobs = Vec::new();
    for spec in &specs {
        for seed in first..first + seeds {
            jobs.push(Job {
                spec: spec.clone(),
                options: RunOptions::new(pipeline, seed),
            });
        }
    }
    let results = run_trial(&jobs, 2, |_| {});
    println!(
        "{:<18} {:>7} {:>9} {:>8} {:>8} {:>7} {:>6} {:>7}",
        "field", "clean", "turns", "max s", "ov<=1m", "ov max", "early", "interv"
    );
    for spec in &specs {
        let (mut clean, mut runs, mut done, mut failed, mut max_s) = (0, 0, 0u32, 0u32, 0f64);
        let (mut ends, mut ok_ends, mut ov_max, mut early, mut interv) = (0, 0, f32::MIN, 0, 0);
        for (job, r) in jobs.iter().zip(&results) {
            if job.spec.name != spec.name {
                continue;
            }
            let Ok(r) = r else {
                println!("{} seed {}: error", spec.name, job.options.seed);
                continue;
            };
            runs += 1;
            if r.interventions.total == 0 {
                clean += 1;
            }
            interv += r.interventions.total;
            done += r.turns.done;
            failed += r.turns.failed;
            for t in &r.turn_seconds {
                max_s = max_s.max(*t);
            }
            for o in &r.end_of_row_overshoot_m.lanes {
                ends += 1;
                if *o <= 1.0 {
                    ok_ends += 1;
                }
                ov_max = ov_max.max(*o);
            }
            early += r.row_ends_early;
            let trouble = r.interventions.total > 0
                || r.row_ends_early > 0
                || r.end_of_row_overshoot_m.lanes.iter().any(|o| *o > 1.0);
            if verbose && trouble {
                let ov: Vec<String> = r
                    .end_of_row_overshoot_m
                    .lanes
                    .iter()
                    .map(|o| format!("{o:.1}"))
                    .collect();
                println!(
                    "  {} seed {}: turns {}/{} early {} overshoot [{}]",
                    spec.name,
                    r.seed,
                    r.turns.done,
                    r.turns.done + r.turns.failed,
                    r.row_ends_early,
                    ov.join(" ")
                );
                for e in &r.events {
                    println!(
                        "      {:?} {:?} at s {:.2} ({:.2}, {:.2}) t {:.1}",
                        e.cause, e.trigger, e.s, e.x, e.y, e.time_s
                    );
                }
            }
        }
        let turns = done + failed;
        println!(
            "{:<18} {:>3}/{:<3} {:>5.1} % {:>8.1} {:>6.1} % {:>7.2} {:>6} {:>7}",
            spec.name,
            clean,
            runs,
            if turns > 0 {
                100.0 * f64::from(done) / f64::from(turns)
            } else {
                100.0
            },
            max_s,
            if ends > 0 {
                100.0 * ok_ends as f64 / ends as f64
            } else {
                100.0
            },
            ov_max,
            early,
            interv
        );
    }
}
