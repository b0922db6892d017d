//! Checks that a change to the simulator left results bit-identical: prints,
//! per run, a hash of its full JSON (with the per-scan trace) and its JSON
//! without the trace. Run before and after and diff:
//! `cargo run --release -p row-sim --example fingerprint -- [SEEDS] [SCENARIO[@RATE]...]`.

use std::hash::{DefaultHasher, Hasher};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;

use row_sim::{paper_suite, run, PipelineName, RunOptions};

fn main() {
    let mut args = std::env::args().skip(1);
    let seeds: u64 = args.next().and_then(|s| s.parse().ok()).unwrap_or(2);
    let only: Vec<String> = args.collect();
    let mut jobs = Vec::new();
    for spec in paper_suite() {
        let tag = format!("{}@{}", spec.name, spec.lidar.rate);
        if !(only.is_empty() || only.contains(&spec.name) || only.contains(&tag)) {
            continue;
        }
        for &pipeline in PipelineName::ALL {
            for seed in 0..seeds {
                jobs.push((spec.clone(), pipeline, seed));
            }
        }
    }
    let next = AtomicUsize::new(0);
    let out = Mutex::new(vec![String::new(); jobs.len()]);
    let threads = std::thread::available_parallelism().map_or(1, |n| n.get());
    std::thread::scope(|scope| {
        for _ in 0..threads {
            scope.spawn(|| loop {
                let k = next.fetch_add(1, Ordering::Relaxed);
                let Some((spec, pipeline, seed)) = jobs.get(k) else {
                    break;
                };
                let options = RunOptions {
                    record_trace: true,
                    ..RunOptions::new(*pipeline, *seed)
                };
                let mut r = run(spec, &options).expect("run");
                let full = serde_json::to_string(&r).expect("json");
                let mut h = DefaultHasher::new();
                h.write(full.as_bytes());
                r.trace = None;
                let line = format!(
                    "{:016x} {}",
                    h.finish(),
                    serde_json::to_string(&r).expect("json")
                );
                if let Ok(mut o) = out.lock() {
                    o[k] = line;
                }
            });
        }
    });
    for line in out.into_inner().unwrap_or_default() {
        println!("{line}");
    }
}
