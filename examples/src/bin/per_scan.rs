//! `per-scan N [PIPELINE]`: runs N scans of a full pipeline (`pl-ekf` unless
//! named: row finder, estimator predict and update, guidance, PID) on fixed
//! simulated scans (straight, cluttered, gap; seed 0) and prints the time per
//! scan and its share of the 25 ms period of a 40 Hz LiDAR, and the sizes of
//! the follower and of the `robust` pipeline's stages.
//!
//! Instructions per scan, by the difference of two runs:
//! ```sh
//! cargo build --release -p rowfollow-examples --bin per-scan
//! valgrind --tool=callgrind --callgrind-out-file=/dev/null target/release/per-scan 1000
//! valgrind --tool=callgrind --callgrind-out-file=/dev/null target/release/per-scan 2000
//! ```
//! (append `robust` to both runs for that pipeline)
//! (the difference of the two `Collected` totals / 1000).

use std::hint::black_box;
use std::time::Instant as WallClock;

use row_core::{
    BeamGeometry, Ekf, Follower, FollowerConfig, HistogramRowFinder, Instant, LaneFilter,
    ParallelRowFinder, PipelineName, Scan, UST10LX_BEAMS,
};
use rowfollow_examples::{simulated_scans, SceneKind};

fn main() {
    let n: u64 = match std::env::args().nth(1).map(|a| a.parse()) {
        None => 10_000,
        Some(Ok(n)) => n,
        Some(Err(_)) => {
            eprintln!("per-scan: the argument must be a number of scans");
            std::process::exit(2);
        }
    };
    let pipeline = match std::env::args().nth(2).map(|a| PipelineName::parse(&a)) {
        None => PipelineName::PlEkf,
        Some(Ok(p)) => p,
        Some(Err(e)) => {
            eprintln!("per-scan: {e}");
            std::process::exit(2);
        }
    };
    // 200 scans of each kind: straight, cluttered, into a gap.
    let scans: Vec<_> = SceneKind::ALL
        .iter()
        .flat_map(|k| simulated_scans(*k, 200))
        .collect();
    let mut follower: Follower =
        match Follower::for_pipeline(pipeline, &FollowerConfig::for_lane_width(0.76)) {
            Ok(f) => f,
            Err(e) => {
                eprintln!("per-scan: {e}");
                std::process::exit(1);
            }
        };
    let mut scan: Scan<UST10LX_BEAMS> = Scan::empty(BeamGeometry::UST10LX);
    let start = WallClock::now();
    let mut sum = 0.0f32;
    for k in 0..n {
        let t = Instant::from_micros(25_000 * (k + 1));
        let _ = follower.on_speed(t, 0.7);
        let _ = follower.on_yaw_rate(t, 0.0);
        *scan.raw_mut() = scans[(k as usize) % scans.len()];
        scan.stamp = t;
        if let Ok(step) = follower.on_scan(black_box(&scan)) {
            sum += step.command.yaw_rate;
        }
    }
    let elapsed = start.elapsed();
    black_box(sum);
    let ns = elapsed.as_nanos() as f64 / n.max(1) as f64;
    println!(
        "{n} scans of {pipeline}: {ns:.0} ns/scan, {:.3} % of the 25 ms period at 40 Hz",
        ns / 25e6 * 100.0
    );
    println!(
        "size_of Follower (any pipeline, 1081 beams): {} bytes; size_of Scan: {} bytes",
        std::mem::size_of::<Follower>(),
        std::mem::size_of::<Scan<UST10LX_BEAMS>>()
    );
    println!(
        "robust stages: ParallelRowFinder {} bytes, LaneFilter {} bytes (pl-ekf: HistogramRowFinder {} bytes, Ekf {} bytes)",
        std::mem::size_of::<ParallelRowFinder<UST10LX_BEAMS>>(),
        std::mem::size_of::<LaneFilter>(),
        std::mem::size_of::<HistogramRowFinder<UST10LX_BEAMS>>(),
        std::mem::size_of::<Ekf>()
    );
}
