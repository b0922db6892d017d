//! Arbitrary ranges and odometry sequences through every named pipeline: no
//! panic, finite outputs, finite covariance, bounded yaw rate.
#![no_main]

use arbitrary::Arbitrary;
use libfuzzer_sys::fuzz_target;
use row_core::{BeamGeometry, Follower, FollowerConfig, Instant, PipelineName, Scan, UST10LX_BEAMS};

#[derive(Arbitrary, Debug)]
enum Event {
    /// A scan: a few range values repeated over the beams (so small inputs
    /// still reach every beam), and the time since the previous event.
    Scan { pattern: Vec<f32>, dt_us: u32 },
    Speed { v: f32, dt_us: u16 },
    YawRate { w: f32, dt_us: u16 },
}

#[derive(Arbitrary, Debug)]
struct Input {
    lane_width: f32,
    events: Vec<Event>,
}

fuzz_target!(|input: Input| {
    let mut config = FollowerConfig::default();
    if input.lane_width.is_finite() && (0.3..=2.0).contains(&input.lane_width) {
        config = FollowerConfig::for_lane_width(input.lane_width);
    }
    for name in PipelineName::ALL {
        let mut follower: Follower = Follower::for_pipeline(name, &config).expect("valid config");
        let mut now = Instant::ZERO;
        let mut scan: Scan = Scan::empty(BeamGeometry::UST10LX);
        for e in &input.events {
            match e {
                Event::Scan { pattern, dt_us } => {
                    now = now.plus_micros(u64::from(*dt_us));
                    let ranges = scan.raw_mut();
                    for (i, r) in ranges.iter_mut().enumerate().take(UST10LX_BEAMS) {
                        *r = if pattern.is_empty() { f32::NAN } else { pattern[i % pattern.len()] };
                    }
                    scan.stamp = now;
                    if let Ok(step) = follower.on_scan(&scan) {
                        let w = step.command.yaw_rate;
                        assert!(w.is_finite() && w.abs() <= config.pid.output_limit, "yaw rate {w}");
                        let est = step.report.estimate;
                        assert!(est.state.is_finite(), "{est:?}");
                        assert!(est.covariance.iter().flatten().all(|v| v.is_finite()), "{est:?}");
                        let m = step.report.measurement;
                        assert!(m.d_left.is_finite() && m.d_right.is_finite() && m.heading.is_finite());
                    }
                }
                Event::Speed { v, dt_us } => {
                    now = now.plus_micros(u64::from(*dt_us));
                    let _ = follower.on_speed(now, *v);
                }
                Event::YawRate { w, dt_us } => {
                    now = now.plus_micros(u64::from(*dt_us));
                    let _ = follower.on_yaw_rate(now, *w);
                }
            }
        }
    }
});
