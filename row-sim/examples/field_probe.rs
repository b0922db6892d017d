//! Runs the field suite (or the named fields of it) on a few seeds and
//! prints one line per run: lanes, turns, turn times, overshoot,
//! interventions.
//! `cargo run --release -p row-sim --example field_probe -- [FIRST_SEED] [SEEDS] [NAME...]`

use row_sim::{field_suite, run, PipelineName, RunOptions};

fn main() {
    let mut args = std::env::args().skip(1);
    let first: u64 = args.next().and_then(|s| s.parse().ok()).unwrap_or(100);
    let seeds: u64 = args.next().and_then(|s| s.parse().ok()).unwrap_or(1);
    let only: Vec<String> = args.collect();
    for spec in field_suite() {
        if !(only.is_empty() || only.contains(&spec.name)) {
            continue;
        }
        for seed in first..first + seeds {
            let t = std::time::Instant::now();
            match run(&spec, &RunOptions::new(PipelineName::PlEkf, seed)) {
                Ok(r) => {
                    let mean_turn = if r.turn_seconds.is_empty() {
                        f64::NAN
                    } else {
                        r.turn_seconds.iter().sum::<f64>() / r.turn_seconds.len() as f64
                    };
                    println!(
                        "{} seed {seed}: lanes {}/{} turns {} done {} failed, {:.1} s/turn, overshoot max {:?} early {} | interventions {:?} | {:.0} s sim, {:.1} s wall",
                        spec.name,
                        r.lanes_completed,
                        spec.lanes,
                        r.turns.done,
                        r.turns.failed,
                        mean_turn,
                        r.end_of_row_overshoot_m.max,
                        r.row_ends_early,
                        r.interventions,
                        r.sim_seconds,
                        t.elapsed().as_secs_f64()
                    );
                    println!("    overshoots {:?}", r.end_of_row_overshoot_m.lanes);
                    for e in &r.events {
                        println!(
                            "    {:?} {:?} at s {:.2} t {:.1}",
                            e.cause, e.trigger, e.s, e.time_s
                        );
                    }
                }
                Err(e) => println!("{} seed {seed}: {e}", spec.name),
            }
        }
    }
}
