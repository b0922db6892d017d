//! Speed measurement (not a test): simulated seconds per wall second on one
//! core, for a standard scenario (`lane-a`, both pipelines, seeds 0..3 by
//! default), and the cost of one simulated scan.
//!
//! `cargo run --release -p row-sim --example speed -- [SCENARIO] [SEEDS]`
//!
//! Everything runs on the calling thread, so the figure is per core. On a
//! loaded machine the wall-clock figure drops; the CPU-time figure (this
//! thread's time on a CPU, from `/proc/thread-self/schedstat`, where the
//! kernel provides it) is less sensitive to other processes. The aim is at
//! least 500× real time per core.

use rand::SeedableRng;
use row_core::Instant;
use row_sim::lidar::SensorPose;
use row_sim::{run, Field, PipelineName, RunOptions, SimLidar};

/// This thread's CPU time, seconds, if the kernel reports it.
fn thread_cpu_seconds() -> Option<f64> {
    let s = std::fs::read_to_string("/proc/thread-self/schedstat").ok()?;
    let ns: f64 = s.split_whitespace().next()?.parse().ok()?;
    Some(ns * 1e-9)
}

fn load_average() -> String {
    std::fs::read_to_string("/proc/loadavg")
        .map(|s| s.split_whitespace().take(3).collect::<Vec<_>>().join(" "))
        .unwrap_or_else(|_| "unknown".into())
}

fn main() {
    let mut args = std::env::args().skip(1);
    let name = args.next().unwrap_or_else(|| "lane-a".into());
    let seeds: u64 = args.next().and_then(|s| s.parse().ok()).unwrap_or(3);
    let Some(spec) = row_sim::scenario(&name) else {
        eprintln!("no scenario {name}; one of {:?}", row_sim::SCENARIOS);
        std::process::exit(2);
    };
    println!("load average before: {}", load_average());

    // One scan: ray casting, noise and dropouts, down the lane centre.
    let field = Field::generate(&spec, 0);
    let mut lidar = SimLidar::new(
        &spec.lidar,
        spec.lidar.rate,
        spec.ground_hits_prob,
        rand_chacha::ChaCha8Rng::seed_from_u64(1),
    );
    let n = 4000u32;
    let t = std::time::Instant::now();
    for k in 0..n {
        let s = 5.0 + (k as f32 * 0.0175) % (spec.length - 10.0).max(1.0);
        let c = field.layout.centre(s);
        let pose = SensorPose {
            x: c.x,
            y: c.y,
            yaw: c.theta + 0.02,
        };
        lidar.capture(field.scan_scene(), pose, Instant::from_millis(u64::from(k)));
    }
    let per_scan = t.elapsed().as_secs_f64() / f64::from(n);
    println!(
        "one scan: {:.1} µs ({:.0}x real time at {} Hz for the LiDAR alone)",
        per_scan * 1e6,
        1.0 / (per_scan * f64::from(spec.lidar.rate)),
        spec.lidar.rate
    );

    // Whole closed-loop runs.
    let (mut sim, mut wall) = (0.0f64, 0.0f64);
    let cpu0 = thread_cpu_seconds();
    for &p in PipelineName::ALL {
        for seed in 0..seeds {
            let r = match run(&spec, &RunOptions::new(p, seed)) {
                Ok(r) => r,
                Err(e) => {
                    eprintln!("{e}");
                    std::process::exit(1);
                }
            };
            println!(
                "{name} {p} seed {seed}: {:.0} sim s in {:.2} s = {:.0}x",
                r.sim_seconds,
                r.wall_seconds,
                r.sim_seconds / r.wall_seconds
            );
            sim += r.sim_seconds;
            wall += r.wall_seconds;
        }
    }
    let cpu = match (cpu0, thread_cpu_seconds()) {
        (Some(a), Some(b)) if b > a => Some(b - a),
        _ => None,
    };
    println!(
        "speed: {:.0} simulated seconds per wall second per core ({:.0} sim s in {:.2} s)",
        sim / wall,
        sim,
        wall
    );
    if let Some(cpu) = cpu {
        println!(
            "       {:.0} simulated seconds per CPU second ({cpu:.2} s on a CPU)",
            sim / cpu
        );
    }
    println!("load average after: {}", load_average());
}
