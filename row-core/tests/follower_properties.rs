//! The Follower on arbitrary input: any `f32` ranges (NaN, ±inf, negative,
//! huge) and any motion samples never panic and give a finite, bounded ω.

use proptest::prelude::*;
use row_core::{BeamGeometry, Follower, FollowerConfig, Instant, PipelineName, Scan};

fn any_f32() -> impl Strategy<Value = f32> {
    prop_oneof![
        4 => 0.0f32..5.0,
        1 => any::<f32>(),
        1 => Just(f32::NAN),
        1 => Just(f32::INFINITY),
        1 => Just(f32::NEG_INFINITY),
        1 => -1e30f32..1e30,
    ]
}

#[derive(Clone, Debug)]
enum Event {
    Scan { ranges: Vec<f32>, dt_us: u64 },
    Speed { v: f32, dt_us: u64 },
    YawRate { w: f32, dt_us: u64 },
}

fn event() -> impl Strategy<Value = Event> {
    prop_oneof![
        (proptest::collection::vec(any_f32(), 1081), 0u64..200_000)
            .prop_map(|(ranges, dt_us)| Event::Scan { ranges, dt_us }),
        (any_f32(), 0u64..50_000).prop_map(|(v, dt_us)| Event::Speed { v, dt_us }),
        (any_f32(), 0u64..50_000).prop_map(|(w, dt_us)| Event::YawRate { w, dt_us }),
    ]
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 48, ..ProptestConfig::default() })]

    #[test]
    fn never_panics_and_commands_stay_bounded(events in proptest::collection::vec(event(), 1..40), ekf in any::<bool>()) {
        let name = if ekf { PipelineName::PlEkf } else { PipelineName::Pl };
        let config = FollowerConfig::default();
        let mut follower: Follower = Follower::for_pipeline(name, &config).unwrap();
        let mut now = Instant::ZERO;
        for e in events {
            match e {
                Event::Scan { ranges, dt_us } => {
                    now = now.plus_micros(dt_us);
                    let mut scan: Scan = Scan::empty(BeamGeometry::UST10LX);
                    scan.fill_from(&ranges, now).unwrap();
                    if let Ok(step) = follower.on_scan(&scan) {
                        let w = step.command.yaw_rate;
                        prop_assert!(w.is_finite() && w.abs() <= config.pid.output_limit, "ω = {}", w);
                        prop_assert!(step.command.speed.is_finite());
                        let est = step.report.estimate;
                        prop_assert!(est.state.is_finite(), "{:?}", est);
                        prop_assert!(est.covariance.iter().flatten().all(|v| v.is_finite()));
                        let m = step.report.measurement;
                        prop_assert!(m.d_left.is_finite() && m.d_right.is_finite() && m.heading.is_finite());
                    } else {
                        prop_assert_eq!(dt_us, 0, "only a scan at the same time is refused");
                    }
                }
                Event::Speed { v, dt_us } => {
                    now = now.plus_micros(dt_us);
                    let r = follower.on_speed(now, v);
                    prop_assert_eq!(r.is_ok(), v.is_finite());
                }
                Event::YawRate { w, dt_us } => {
                    now = now.plus_micros(dt_us);
                    let r = follower.on_yaw_rate(now, w);
                    prop_assert_eq!(r.is_ok(), w.is_finite());
                }
            }
        }
    }
}
