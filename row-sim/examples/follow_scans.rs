//! Build a row-core `Follower` and feed it scans yourself.
//!
//! This is what a robot's own loop does without row-hal's `Navigator`: make
//! a follower for a named pipeline from a `FollowerConfig`, then hand it
//! each LiDAR scan as a `Scan` (ranges in metres, NaN for no return, the
//! capture time and the beam geometry) and each gyro and odometry sample as
//! it arrives. Every scan returns a `Step`: the drive command and a report
//! of what the row finder measured and what the estimator believes.
//!
//! The scans here are row-sim's leaf benchmark ([`row_sim::leaf_scans`]):
//! a robot standing between two straight rows, six scans of each geometry,
//! leaves crossing the scan plane on about one plant in twelve. A geometry
//! counts as recovered when the sixth estimate is within 3 cm of the truth
//! on both row distances and within 2° on the heading. The example prints
//! the share recovered and the first scan's report of the first geometry.
//!
//! ```text
//! cargo run --release -p row-sim --example follow_scans -- [SEED] [COUNT] [PIPELINE] [clean]
//! ```
//!
//! Defaults: seed 1, 200 geometries, `robust`, with leaves.

use row_core::{BeamGeometry, Follower, FollowerConfig, Instant, PipelineName, Scan};
use row_sim::leaf_scans::{geometry, SCAN_PERIOD_US};

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let number = |k: usize, default: u64| -> u64 {
        args.get(k).map_or(default, |a| {
            a.parse()
                .unwrap_or_else(|_| fail(&format!("{a} is not a whole number")))
        })
    };
    let seed = number(0, 1);
    let count = usize::try_from(number(1, 200)).unwrap_or(usize::MAX);
    let pipeline = args.get(2).map_or(PipelineName::Robust, |p| {
        PipelineName::parse(p).unwrap_or_else(|e| fail(&e.to_string()))
    });
    let leaves = args.get(3).map_or(true, |a| a != "clean");

    let config = FollowerConfig::default();
    let mut recovered = 0usize;
    for k in 0..count {
        let g = geometry(seed, k, leaves);
        // A fresh follower per geometry: each is a robot put down anew.
        let mut follower = Follower::<1081>::for_pipeline(pipeline, &config)
            .unwrap_or_else(|e| fail(&format!("the configuration was refused: {e}")));
        let mut estimate = None;
        for (n, ranges) in g.scans.iter().enumerate() {
            let stamp = Instant::from_micros(SCAN_PERIOD_US * n as u64);
            // Standing still: the odometry says 0 m/s, the gyro 0 rad/s.
            follower
                .on_speed(stamp, 0.0)
                .and_then(|()| follower.on_yaw_rate(stamp, 0.0))
                .unwrap_or_else(|e| fail(&format!("a motion sample was refused: {e}")));
            let scan = Scan::new(*ranges, stamp, BeamGeometry::UST10LX);
            let step = follower
                .on_scan(&scan)
                .unwrap_or_else(|e| fail(&format!("a scan was refused: {e}")));
            if k == 0 && n == 0 {
                let m = step.report.measurement;
                println!(
                    "first scan: left row {:.3} m ({:?}), right row {:.3} m ({:?}), heading {:+.2}°; command {:.2} m/s, {:+.3} rad/s",
                    m.d_left,
                    m.left.verdict,
                    m.d_right,
                    m.right.verdict,
                    m.heading.to_degrees(),
                    step.command.speed,
                    step.command.yaw_rate
                );
            }
            estimate = Some(step.report.estimate.state);
        }
        let Some(e) = estimate else { continue };
        let close = (e.d_left - g.truth.d_left).abs() <= 0.03
            && (e.d_right - g.truth.d_right).abs() <= 0.03
            && (e.heading - g.truth.heading).to_degrees().abs() <= 2.0;
        recovered += usize::from(close);
    }
    println!(
        "{pipeline}, seed {seed}, {}: {recovered} of {count} geometries recovered ({:.1} %)",
        if leaves { "with leaves" } else { "clean" },
        100.0 * recovered as f64 / count.max(1) as f64
    );
}

/// Prints `message` and exits with status 2 (bad input).
fn fail(message: &str) -> ! {
    eprintln!("follow_scans: {message}");
    std::process::exit(2)
}
