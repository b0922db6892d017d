//! Arbitrary ranges and odometry sequences through every named pipeline,
//! alone and inside the field layer (three lanes, a turn pattern, row ends
//! allowed after half a metre): no panic, finite outputs, finite covariance,
//! bounded speed and yaw rate in every field state.
//!
//! Input: 4 bytes of lane width (f32 LE), then frames, each a tag byte and a
//! 2-byte time step (µs, LE) followed by:
//! - tag 0: a scan as 1081 u16 LE ranges in millimetres (0 = no return), the
//!   form of the seed corpus made from simulated scans;
//! - tag 1: a scan as 1081 raw f32 LE ranges (NaN, ±inf, negative, huge…);
//! - tag 2: a wheel speed (f32 LE, m/s);
//! - tag 3: a yaw rate (f32 LE, rad/s).
//!
//! A short frame ends the input.
#![no_main]

use libfuzzer_sys::fuzz_target;
use row_core::{
    BeamGeometry, DriveCommand, FieldConfig, FieldFollower, Follower, FollowerConfig, Instant,
    Pilot, PipelineName, Scan, TurnPattern, UST10LX_BEAMS,
};

fn f32_at(b: &[u8]) -> f32 {
    f32::from_le_bytes([b[0], b[1], b[2], b[3]])
}

fuzz_target!(|data: &[u8]| {
    if data.len() < 4 {
        return;
    }
    let lane_width = f32_at(data);
    let config = if lane_width.is_finite() && (0.3..=2.0).contains(&lane_width) {
        FollowerConfig::for_lane_width(lane_width)
    } else {
        FollowerConfig::default()
    };
    let field = FieldConfig {
        lane_width: config.finder.nominal_lane_width,
        lanes: 3,
        pattern: TurnPattern::parse(["1L", "2R"]).expect("valid pattern"),
        min_row_travel: 0.5,
        ..FieldConfig::default()
    };
    let max_speed = config.speed.max(field.turn_speed);
    let max_yaw_rate = config.pid.output_limit.max(field.max_yaw_rate);
    let bounded = |c: DriveCommand| {
        assert!(c.speed.is_finite() && c.speed.abs() <= max_speed, "speed {c:?}");
        assert!(c.yaw_rate.is_finite() && c.yaw_rate.abs() <= max_yaw_rate, "yaw rate {c:?}");
    };
    for &name in PipelineName::ALL {
        let follower: Follower = Follower::for_pipeline(name, &config).expect("valid config");
        let layer = FieldFollower::new(follower.clone(), field).expect("valid field config");
        run(follower, data, &config, &bounded);
        run(layer, data, &config, &bounded);
    }
});

fn run<P: Pilot<UST10LX_BEAMS>>(
    mut follower: P,
    data: &[u8],
    config: &FollowerConfig,
    bounded: &dyn Fn(DriveCommand),
) {
    {
        let mut now = Instant::ZERO;
        let mut scan: Scan = Scan::empty(BeamGeometry::UST10LX);
        let mut rest = &data[4..];
        while rest.len() >= 3 {
            let tag = rest[0] % 4;
            let dt = u64::from(u16::from_le_bytes([rest[1], rest[2]]));
            rest = &rest[3..];
            now = now.plus_micros(dt);
            let need = match tag {
                0 => 2 * UST10LX_BEAMS,
                1 => 4 * UST10LX_BEAMS,
                _ => 4,
            };
            if rest.len() < need {
                break;
            }
            let (body, tail) = rest.split_at(need);
            rest = tail;
            match tag {
                0 | 1 => {
                    for (i, r) in scan.raw_mut().iter_mut().enumerate() {
                        *r = if tag == 0 {
                            let mm = u16::from_le_bytes([body[2 * i], body[2 * i + 1]]);
                            if mm == 0 { f32::NAN } else { f32::from(mm) * 1e-3 }
                        } else {
                            f32_at(&body[4 * i..])
                        };
                    }
                    scan.stamp = now;
                    if let Ok(p) = follower.on_scan(&scan) {
                        bounded(p.command);
                        let Some(step) = p.step else { continue };
                        let w = step.command.yaw_rate;
                        assert!(w.is_finite() && w.abs() <= config.pid.output_limit, "yaw rate {w}");
                        let est = step.report.estimate;
                        assert!(est.state.is_finite(), "{est:?}");
                        assert!(est.covariance.iter().flatten().all(|v| v.is_finite()), "{est:?}");
                        let m = step.report.measurement;
                        assert!(m.d_left.is_finite() && m.d_right.is_finite() && m.heading.is_finite());
                    }
                }
                2 => {
                    if let Ok(Some(c)) = follower.on_speed(now, f32_at(body)) {
                        bounded(c);
                    }
                }
                _ => {
                    if let Ok(Some(c)) = follower.on_yaw_rate(now, f32_at(body)) {
                        bounded(c);
                    }
                }
            }
        }
        // The state is always one of the documented ones and prints.
        let _ = format!("{}", follower.state());
    }
}
