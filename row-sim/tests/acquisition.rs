//! Every pipeline acquires the lane from a standing start at a bad pose:
//! within ±15° of the rows and ±40 % of the half-lane off centre, in a lane
//! up to 20 % narrower or wider than the nominal width (0.6–1.0 m) it is
//! configured for, 20 scans 25 ms apart (0.5 s at 40 Hz), the robot
//! standing.
//!
//! On clean rows `robust` is then within 3 cm of both planting lines and 2°
//! of the rows; `pl` and `pl-ekf` are off the truth by at most 3 cm and 2°
//! more than when they are started from the truth itself (their finders, the
//! reference paper's, misplace a row by a few centimetres at some poses even
//! from a perfect start: the pose they were put down in must no longer add
//! to that, which is what acquisition is for). With leaves
//! reaching into the lane, the share of poses within 3 cm / 2° of the truth
//! after 20 scans is asserted over a fixed set, above floors and above the
//! same pipelines without the acquisition search.

use proptest::prelude::*;
use proptest::test_runner::RngSeed;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use row_core::angle::wrap;
use row_core::{PipelineName, RowState};
use row_sim::acquisition::{estimates_from, within, Start, LOCK_DISTANCE, LOCK_HEADING};
use row_sim::leaf_scans::{still_scans, Geometry, StillPose};

const SCANS: usize = 20;

/// `e` is off the truth of `g` by at most the tolerance more than `t` is,
/// in each row distance and in heading.
fn no_worse(e: &RowState, t: &RowState, g: &Geometry) -> bool {
    let truth = &g.truth;
    let off = |s: &RowState| {
        (
            (s.d_left - truth.d_left).abs(),
            (s.d_right - truth.d_right).abs(),
            wrap(s.heading - truth.heading).abs(),
        )
    };
    let (e, t) = (off(e), off(t));
    e.0 <= t.0 + LOCK_DISTANCE && e.1 <= t.1 + LOCK_DISTANCE && e.2 <= t.2 + LOCK_HEADING
}

fn pose(
    nominal: f32,
    width_factor: f32,
    offset_fraction: f32,
    heading_deg: f32,
    leaves: bool,
    seeds: (u64, u64),
) -> StillPose {
    let lane_width = nominal * width_factor;
    StillPose {
        lane_width,
        offset: offset_fraction * 0.5 * lane_width,
        heading: heading_deg.to_radians(),
        leaves,
        field_seed: seeds.0,
        lidar_seed: seeds.1,
    }
}

fn last(p: PipelineName, nominal: f32, g: &Geometry, start: Start) -> Option<RowState> {
    estimates_from(p, nominal, g, start).last().copied()
}

proptest! {
    #![proptest_config(ProptestConfig {
        cases: 24,
        rng_seed: RngSeed::Fixed(20),
        failure_persistence: None,
        ..ProptestConfig::default()
    })]

    #[test]
    fn every_pipeline_acquires_clean_rows_within_20_scans(
        nominal in 0.6f32..1.0,
        width_factor in 0.8f32..1.2,
        offset_fraction in -0.4f32..0.4,
        heading_deg in -15.0f32..15.0,
        seeds in any::<(u64, u64)>(),
    ) {
        let g = still_scans(&pose(nominal, width_factor, offset_fraction, heading_deg, false, seeds), SCANS);
        for &p in PipelineName::ALL {
            let e = last(p, nominal, &g, Start::Searching);
            if p == PipelineName::Robust {
                prop_assert!(
                    e.is_some_and(|e| within(&e, &g)),
                    "{p} (nominal {nominal:.3} m): {e:?}, truth {:?}", g.truth
                );
            } else {
                let at_truth = last(p, nominal, &g, Start::AtTruth);
                prop_assert!(
                    e.zip(at_truth).is_some_and(|(e, t)| no_worse(&e, &t, &g)),
                    "{p} (nominal {nominal:.3} m): {e:?}, from the truth {at_truth:?}, truth {:?}",
                    g.truth
                );
            }
        }
    }
}

/// The corners and edge midpoints of the pose box on clean rows, for both
/// ends of the nominal widths: `robust` within 3 cm / 2° of the truth after
/// 20 scans at every one, the others no worse than from the truth by more
/// than that.
#[test]
fn every_pipeline_acquires_clean_rows_at_the_corners_of_the_pose_box() {
    let mut failures = Vec::new();
    for nominal in [0.6f32, 1.0] {
        for width_factor in [0.8f32, 1.0, 1.2] {
            for offset_fraction in [-0.4f32, 0.0, 0.4] {
                for heading_deg in [-15.0f32, 0.0, 15.0] {
                    let p = pose(
                        nominal,
                        width_factor,
                        offset_fraction,
                        heading_deg,
                        false,
                        (7, 8),
                    );
                    let g = still_scans(&p, SCANS);
                    for &pipeline in PipelineName::ALL {
                        let e = last(pipeline, nominal, &g, Start::Searching);
                        let ok = if pipeline == PipelineName::Robust {
                            e.is_some_and(|e| within(&e, &g))
                        } else {
                            let t = last(pipeline, nominal, &g, Start::AtTruth);
                            e.zip(t).is_some_and(|(e, t)| no_worse(&e, &t, &g))
                        };
                        if !ok {
                            failures.push(format!(
                                "{pipeline} nominal {nominal} x{width_factor} off {offset_fraction} {heading_deg}°: {e:?}, truth {:?}",
                                g.truth
                            ));
                        }
                    }
                }
            }
        }
    }
    assert!(failures.is_empty(), "{failures:#?}");
}

/// Shares of 60 leafy poses (seed 1) within 3 cm / 2° of the truth after
/// 20 scans, with and without the acquisition search.
#[test]
fn leafy_rows_are_acquired_more_often_than_without_the_search() {
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    let geometries: Vec<(f32, Geometry)> = (0..60)
        .map(|_| {
            let nominal = rng.random_range(0.6..1.0f32);
            let p = pose(
                nominal,
                rng.random_range(0.8..1.2),
                rng.random_range(-0.4..0.4),
                rng.random_range(-15.0..15.0),
                true,
                (rng.random(), rng.random()),
            );
            (nominal, still_scans(&p, SCANS))
        })
        .collect();
    let share = |p: PipelineName, start: Start| {
        let n = geometries
            .iter()
            .filter(|(nominal, g)| last(p, *nominal, g, start).is_some_and(|e| within(&e, g)))
            .count();
        100.0 * n as f64 / geometries.len() as f64
    };
    for (p, floor) in [
        (PipelineName::Pl, 70.0),
        (PipelineName::PlEkf, 70.0),
        (PipelineName::Robust, 90.0),
    ] {
        let (searching, blind) = (share(p, Start::Searching), share(p, Start::Blind));
        println!("{p}: {searching:.1} % of leafy poses after {SCANS} scans ({blind:.1} % without the search)");
        assert!(searching >= floor, "{p}: {searching} % < {floor} %");
        assert!(
            searching > blind,
            "{p}: {searching} % with the search, {blind} % without"
        );
    }
}
