//! Speed check (not a test): sim seconds per wall second for one run, and
//! the cost of one scan. `cargo run --release -p row-sim --example speed`.
use rand::SeedableRng;
use row_core::Instant;
use row_sim::lidar::SensorPose;
use row_sim::{run, Field, PipelineName, RunOptions, SimLidar};

fn main() {
    let name = std::env::args().nth(1).unwrap_or("lane-a".into());
    let spec = row_sim::scenario(&name).unwrap();
    let t = std::time::Instant::now();
    let field = Field::generate(&spec, 0);
    println!("generate: {:.3} s", t.elapsed().as_secs_f64());
    let mut lidar = SimLidar::new(
        &spec.lidar,
        40.0,
        0.0,
        rand_chacha::ChaCha8Rng::seed_from_u64(1),
    );
    let t = std::time::Instant::now();
    let n = 2000;
    for k in 0..n {
        let s = 10.0 + k as f32 * 0.0175;
        let (x, y) = field.layout.point(s, 0.0);
        lidar.capture(
            field.scan_scene(),
            SensorPose { x, y, yaw: 0.02 },
            Instant::from_millis(k),
        );
    }
    let per_scan = t.elapsed().as_secs_f64() / n as f64;
    println!(
        "scan: {:.1} µs ({:.0}x real time at 40 Hz for ray casting alone)",
        per_scan * 1e6,
        1.0 / (per_scan * 40.0)
    );
    for p in PipelineName::ALL {
        let r = run(&spec, &RunOptions::new(p, 0)).unwrap();
        println!(
            "{p}: {:.0} sim s in {:.2} s = {:.0}x",
            r.sim_seconds,
            r.wall_seconds,
            r.sim_seconds / r.wall_seconds
        );
    }
}
