//! The `robust` pipeline's stages on arbitrary input: the parallel-rows
//! finder and the follower never panic and stay finite and bounded, the lane
//! filter's covariance stays symmetric positive definite, and consistent rows
//! are converged to.

mod support;

use proptest::prelude::*;
use row_core::{
    BeamGeometry, Estimator, Follower, FollowerConfig, Instant, LaneFilter, LaneFilterConfig,
    ParallelFinderConfig, ParallelRowFinder, PipelineName, RowFinder, RowMeasurement, RowState,
    Scan, SideFit,
};
use support::hostile::{any_f32, event, feed};

fn measured(z: (f32, f32, f32), valid: (bool, bool), length: f32) -> RowMeasurement {
    let side = SideFit {
        length,
        ..SideFit::NONE
    };
    RowMeasurement {
        d_left: z.0,
        d_right: z.1,
        heading: z.2,
        valid_left: valid.0,
        valid_right: valid.1,
        valid_heading: valid.0 || valid.1,
        left: side,
        right: side,
    }
}

/// Symmetric, finite and positive definite (Cholesky by hand succeeds).
#[allow(clippy::needless_range_loop)]
fn healthy(p: &[[f32; 4]; 4]) -> Result<(), String> {
    for i in 0..4 {
        for j in 0..4 {
            if !p[i][j].is_finite() {
                return Err(format!("P[{i}][{j}] = {}", p[i][j]));
            }
            if (p[i][j] - p[j][i]).abs() > 1e-6 * (1.0 + p[i][j].abs()) {
                return Err(format!("asymmetric P[{i}][{j}]"));
            }
        }
    }
    let mut l = [[0.0f64; 4]; 4];
    for i in 0..4 {
        for j in 0..=i {
            let mut s = p[i][j] as f64;
            for k in 0..j {
                s -= l[i][k] * l[j][k];
            }
            if i == j {
                if s <= 0.0 {
                    return Err(format!("not positive definite at {i}: {s}"));
                }
                l[i][i] = s.sqrt();
            } else {
                l[i][j] = s / l[j][j];
            }
        }
    }
    Ok(())
}

#[derive(Clone, Debug)]
enum Input {
    Predict {
        v: f32,
        w: f32,
        dt: f32,
    },
    Update {
        z: (f32, f32, f32),
        valid: (bool, bool),
        length: f32,
    },
}

fn input() -> impl Strategy<Value = Input> {
    prop_oneof![
        (-3.0f32..3.0, -5.0f32..5.0, 0.0f32..0.2).prop_map(|(v, w, dt)| Input::Predict {
            v,
            w,
            dt
        }),
        (
            (-5.0f32..5.0, -5.0f32..5.0, -4.0f32..4.0),
            (any::<bool>(), any::<bool>()),
            0.0f32..3.0
        )
            .prop_map(|(z, valid, length)| Input::Update { z, valid, length }),
    ]
}

/// Two straight rows at `d_left` and `-d_right` (row frame) seen at `phi`.
fn walls(d_left: f32, d_right: f32, phi: f32) -> Scan {
    let g = BeamGeometry::UST10LX;
    let mut scan: Scan = Scan::empty(g);
    for (i, r) in scan.raw_mut().iter_mut().enumerate() {
        let a = g.angle(i) + phi;
        let (s, c) = (a.sin(), a.cos());
        for wall in [d_left, -d_right] {
            if s * wall > 0.0 {
                let t = wall / s;
                if t * c > 0.15 && t * c < 2.5 {
                    *r = t;
                }
            }
        }
    }
    scan
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 48, ..ProptestConfig::default() })]

    #[test]
    fn finder_never_panics_and_stays_finite(
        ranges in proptest::collection::vec(any_f32(), 1081),
        prior in (any_f32(), any_f32(), any_f32()),
    ) {
        let mut finder: ParallelRowFinder<1081> =
            ParallelRowFinder::new(ParallelFinderConfig::for_lane_width(0.76)).unwrap();
        let mut scan: Scan = Scan::empty(BeamGeometry::UST10LX);
        scan.fill_from(&ranges, Instant::ZERO).unwrap();
        let prior = RowState { d_left: prior.0, d_right: prior.1, heading: prior.2 };
        for _ in 0..3 {
            let m = finder.find_with_prior(&scan, &prior);
            prop_assert!(m.d_left.is_finite() && m.d_right.is_finite() && m.heading.is_finite(), "{:?}", m);
            prop_assert!(!m.valid_heading || m.valid_left || m.valid_right);
        }
    }

    #[test]
    fn robust_follower_never_panics_and_commands_stay_bounded(
        events in proptest::collection::vec(event(), 1..40),
    ) {
        let config = FollowerConfig::default();
        let limit = config.pid.output_limit;
        let mut follower: Follower = Follower::for_pipeline(PipelineName::Robust, &config).unwrap();
        feed(&mut follower, events, |step| {
            let w = step.command.yaw_rate;
            prop_assert!(w.is_finite() && w.abs() <= limit + 1e-5, "ω = {}", w);
            let v = step.command.speed;
            prop_assert!(v.is_finite() && v >= 0.0 && v <= config.speed, "v = {}", v);
            let est = step.report.estimate;
            prop_assert!(est.state.is_finite(), "{:?}", est);
            prop_assert!(est.covariance.iter().flatten().all(|v| v.is_finite()));
            Ok(())
        })?;
    }

    #[test]
    fn lane_covariance_stays_healthy_for_1000_steps(inputs in proptest::collection::vec(input(), 1000)) {
        let mut f = LaneFilter::new(LaneFilterConfig::default(), RowState::centred(0.75)).unwrap();
        for (k, i) in inputs.iter().enumerate() {
            let r = match *i {
                Input::Predict { v, w, dt } => f.predict(v, w, dt),
                Input::Update { z, valid, length } => f.update(&measured(z, valid, length)),
            };
            prop_assert!(r.is_ok(), "step {}: {:?} refused: {:?}", k, i, r);
            prop_assert!(f.estimate().state.is_finite());
            if let Err(msg) = healthy(&f.lane_covariance()) {
                return Err(TestCaseError::fail(format!("step {k}: {msg}")));
            }
        }
    }

    #[test]
    fn lane_filter_converges_on_consistent_rows(
        start in (-0.2f32..0.2, -0.3f32..0.3),
        z in (0.2f32..0.5, 0.2f32..0.5, -0.3f32..0.3),
    ) {
        let initial = RowState { d_left: 0.375 - start.0, d_right: 0.375 + start.0, heading: start.1 };
        let mut f = LaneFilter::new(LaneFilterConfig::default(), initial).unwrap();
        for _ in 0..600 {
            f.predict(0.0, 0.0, 0.025).unwrap();
            f.update(&measured(z, (true, true), 1.5)).unwrap();
        }
        let s = f.estimate().state;
        prop_assert!((s.d_left - z.0).abs() < 5e-3, "{:?} vs {:?}", s, z);
        prop_assert!((s.d_right - z.1).abs() < 5e-3, "{:?} vs {:?}", s, z);
        prop_assert!((s.heading - z.2).abs() < 5e-3, "{:?} vs {:?}", s, z);
    }

    #[test]
    fn finder_and_filter_converge_on_straight_rows(
        d_left in 0.3f32..0.45, d_right in 0.3f32..0.45, phi in -0.1f32..0.1,
    ) {
        let scan = walls(d_left, d_right, phi);
        // Walls of points have no stalk radius to add.
        let config = ParallelFinderConfig {
            stalk_radius: 0.0,
            ..ParallelFinderConfig::for_lane_width(0.75)
        };
        let mut finder: ParallelRowFinder<1081> = ParallelRowFinder::new(config).unwrap();
        let mut f = LaneFilter::new(LaneFilterConfig::default(), RowState::centred(0.75)).unwrap();
        for _ in 0..200 {
            f.predict(0.0, 0.0, 0.025).unwrap();
            let prior = f.estimate().state;
            let m = finder.find_with_prior(&scan, &prior);
            f.update(&m).unwrap();
        }
        let s = f.estimate().state;
        prop_assert!((s.d_left - d_left).abs() < 0.01, "{:?}", s);
        prop_assert!((s.d_right - d_right).abs() < 0.01, "{:?}", s);
        prop_assert!((s.heading - phi).abs() < 0.01, "{:?}", s);
    }
}
