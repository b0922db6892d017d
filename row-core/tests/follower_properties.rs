//! The Follower on arbitrary input: any `f32` ranges (NaN, ±inf, negative,
//! huge) and any motion samples never panic and give a finite, bounded ω.
//! The same holds on simulated lanes (ray-cast two-row scans) corrupted the
//! ways real scans go wrong: runs of dropouts, spikes, NaN, ±inf, negative
//! and zero ranges, clutter in the lane. On clean lanes the estimate
//! converges to the truth.

mod support;

use proptest::prelude::*;
use row_core::{BeamGeometry, Follower, FollowerConfig, Instant, PipelineName, Scan, Step};
use support::hostile::{event, feed};
use support::{deterministic_runner, Lane, World};

proptest! {
    #![proptest_config(ProptestConfig { cases: 48, ..ProptestConfig::default() })]

    #[test]
    fn never_panics_and_commands_stay_bounded(events in proptest::collection::vec(event(), 1..40), ekf in any::<bool>()) {
        let name = if ekf { PipelineName::PlEkf } else { PipelineName::Pl };
        let config = FollowerConfig::default();
        let mut follower: Follower = Follower::for_pipeline(name, &config).unwrap();
        feed(&mut follower, events, |step| {
            let w = step.command.yaw_rate;
            prop_assert!(w.is_finite() && w.abs() <= config.pid.output_limit, "ω = {}", w);
            prop_assert!(step.command.speed.is_finite());
            let est = step.report.estimate;
            prop_assert!(est.state.is_finite(), "{:?}", est);
            prop_assert!(est.covariance.iter().flatten().all(|v| v.is_finite()));
            let m = step.report.measurement;
            prop_assert!(m.d_left.is_finite() && m.d_right.is_finite() && m.heading.is_finite());
            Ok(())
        })?;
    }
}

/// One way a scan goes wrong, at beam `at`.
#[derive(Clone, Debug)]
enum Corruption {
    /// `len` beams return nothing (NaN).
    Dropout { at: usize, len: usize },
    /// One beam far off: a multipath spike or a reflection.
    Spike { at: usize, range: f32 },
    /// One beam is a special value (NaN, ±inf, negative, zero, huge).
    Special { at: usize, value: f32 },
    /// `len` neighbouring beams hit something in the lane at `range`: a weed,
    /// a leaf, a hand.
    Clutter { at: usize, len: usize, range: f32 },
}

fn corruption() -> impl Strategy<Value = Corruption> {
    let beam = 0usize..1081;
    prop_oneof![
        (beam.clone(), 1usize..200).prop_map(|(at, len)| Corruption::Dropout { at, len }),
        (beam.clone(), 0.0f32..30.0).prop_map(|(at, range)| Corruption::Spike { at, range }),
        (
            beam.clone(),
            prop_oneof![
                Just(f32::NAN),
                Just(f32::INFINITY),
                Just(f32::NEG_INFINITY),
                Just(0.0f32),
                Just(-0.0f32),
                -100.0f32..0.0,
                Just(f32::MAX),
                Just(f32::MIN_POSITIVE),
            ]
        )
            .prop_map(|(at, value)| Corruption::Special { at, value }),
        (beam, 1usize..40, 0.05f32..1.5).prop_map(|(at, len, range)| Corruption::Clutter {
            at,
            len,
            range
        }),
    ]
}

fn corrupt(ranges: &mut [f32], corruptions: &[Corruption]) {
    let n = ranges.len();
    for c in corruptions {
        match *c {
            Corruption::Dropout { at, len } => {
                for r in ranges.iter_mut().skip(at).take(len) {
                    *r = f32::NAN;
                }
            }
            Corruption::Spike { at, range } => ranges[at % n] = range,
            Corruption::Special { at, value } => ranges[at % n] = value,
            Corruption::Clutter { at, len, range } => {
                for (k, r) in ranges.iter_mut().skip(at).take(len).enumerate() {
                    // A small object: nearly the same range across its beams.
                    *r = range + 0.002 * k as f32;
                }
            }
        }
    }
}

fn lane() -> impl Strategy<Value = Lane> {
    (0.55f32..1.05, -0.4f32..0.4, -15.0f32..15.0, 0usize..4).prop_map(
        |(width, frac, heading_deg, leaves)| Lane {
            width,
            offset: frac * 0.5 * width,
            heading: heading_deg.to_radians(),
            leaves,
        },
    )
}

/// Checks the invariants of one step; the message says which failed.
fn bounded(step: &Step, limit: f32) -> Result<(), String> {
    let w = step.command.yaw_rate;
    if !(w.is_finite() && w.abs() <= limit) {
        return Err(format!("ω = {w} (limit {limit})"));
    }
    if !step.command.speed.is_finite() {
        return Err(format!("speed = {}", step.command.speed));
    }
    let est = step.report.estimate;
    if !(est.state.is_finite() && est.covariance.iter().flatten().all(|v| v.is_finite())) {
        return Err(format!("estimate {est:?}"));
    }
    let m = step.report.measurement;
    if !(m.d_left.is_finite() && m.d_right.is_finite() && m.heading.is_finite()) {
        return Err(format!("measurement {m:?}"));
    }
    if !step.report.reference_heading.is_finite() {
        return Err(format!(
            "reference heading {}",
            step.report.reference_heading
        ));
    }
    Ok(())
}

/// Feeds `scans` scans of `lane`, 25 ms apart with a gyro and a wheel sample
/// (standing still) before each, corrupting scan `k` with `corruptions[k]`;
/// calls `check` with each step.
fn drive_lane(
    follower: &mut Follower,
    lane: &Lane,
    seed: u64,
    scans: usize,
    corruptions: &[Vec<Corruption>],
    mut check: impl FnMut(usize, &Step) -> Result<(), String>,
) -> Result<(), String> {
    let world = World::generate(lane, seed);
    for k in 0..scans {
        let now = Instant::from_millis(25 * (k as u64 + 1));
        follower
            .on_yaw_rate(now, 0.0)
            .map_err(|e| format!("gyro refused: {e:?}"))?;
        follower
            .on_speed(now, 0.0)
            .map_err(|e| format!("speed refused: {e:?}"))?;
        let clean = world.scan(lane, seed.wrapping_add(k as u64), now);
        let mut ranges = clean.raw().to_vec();
        if let Some(c) = corruptions.get(k) {
            corrupt(&mut ranges, c);
        }
        let mut scan: Scan = Scan::empty(BeamGeometry::UST10LX);
        scan.fill_from(&ranges, now)
            .map_err(|e| format!("scan refused: {e:?}"))?;
        let step = follower
            .on_scan(&scan)
            .map_err(|e| format!("scan {k} refused: {e:?}"))?;
        check(k, &step)?;
    }
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 48, ..ProptestConfig::default() })]

    #[test]
    fn corrupted_lanes_never_panic_and_commands_stay_bounded(
        lane in lane(),
        seed in any::<u64>(),
        corruptions in proptest::collection::vec(proptest::collection::vec(corruption(), 0..30), 30),
        ekf in any::<bool>(),
    ) {
        let name = if ekf { PipelineName::PlEkf } else { PipelineName::Pl };
        let config = FollowerConfig::default();
        let mut follower: Follower = Follower::for_pipeline(name, &config).unwrap();
        let limit = config.pid.output_limit;
        let r = drive_lane(&mut follower, &lane, seed, corruptions.len(), &corruptions, |k, step| {
            bounded(step, limit).map_err(|m| format!("scan {k}: {m}"))
        });
        prop_assert!(r.is_ok(), "{:?} with {}: {}", lane, name, r.unwrap_err());
    }
}

/// Clean lanes (no leaves, no corruption) from a deterministic generator:
/// standing still, both pipelines settle within 3 cm and 2° of the truth in
/// 40 scans and stay there.
#[test]
fn on_clean_lanes_the_estimate_converges() {
    let mut runner = deterministic_runner(64);
    let clean = (lane(), any::<u64>()).prop_map(|(lane, seed)| (Lane { leaves: 0, ..lane }, seed));
    runner
        .run(&clean, |(lane, seed)| {
            for name in [PipelineName::Pl, PipelineName::PlEkf] {
                let config = FollowerConfig::default();
                let mut follower: Follower = Follower::for_pipeline(name, &config).unwrap();
                let limit = config.pid.output_limit;
                let r = drive_lane(&mut follower, &lane, seed, 50, &[], |k, step| {
                    bounded(step, limit)?;
                    let s = step.report.estimate.state;
                    let errors = (
                        (s.d_left - lane.d_left()).abs(),
                        (s.d_right - lane.d_right()).abs(),
                        (s.heading - lane.heading).abs().to_degrees(),
                    );
                    if k >= 40 && !(errors.0 <= 0.03 && errors.1 <= 0.03 && errors.2 <= 2.0) {
                        return Err(format!("scan {k}: errors {errors:?}, estimate {s:?}"));
                    }
                    Ok(())
                });
                prop_assert!(r.is_ok(), "{:?} with {}: {}", lane, name, r.unwrap_err());
            }
            Ok(())
        })
        .unwrap();
}
