//! EKF invariants: any finite bounded inputs keep the covariance symmetric,
//! positive definite and finite; consistent measurements are converged to.

mod support;

use proptest::prelude::*;
use row_core::{Ekf, EkfConfig, Estimator, RowState};
use support::{filter_step, measurement, FilterStep as Input};

/// Symmetric, finite, and positive definite (all leading principal minors > 0).
fn healthy(p: &[[f32; 3]; 3]) -> Result<(), String> {
    for (i, row) in p.iter().enumerate() {
        for (j, v) in row.iter().enumerate() {
            if !v.is_finite() {
                return Err(format!("P[{i}][{j}] = {v}"));
            }
            let d = (v - p[j][i]).abs();
            if d > 1e-6 * (1.0 + v.abs()) {
                return Err(format!("asymmetric P[{i}][{j}]"));
            }
        }
    }
    let m1 = p[0][0];
    let m2 = p[0][0] * p[1][1] - p[0][1] * p[1][0];
    let m3 = p[0][0] * (p[1][1] * p[2][2] - p[1][2] * p[2][1])
        - p[0][1] * (p[1][0] * p[2][2] - p[1][2] * p[2][0])
        + p[0][2] * (p[1][0] * p[2][1] - p[1][1] * p[2][0]);
    if m1 > 0.0 && m2 > 0.0 && m3 > 0.0 {
        Ok(())
    } else {
        Err(format!("not positive definite: minors {m1} {m2} {m3}"))
    }
}

fn input() -> impl Strategy<Value = Input> {
    filter_step(
        (-3.0..3.0, -5.0..5.0, 0.0..0.2),
        (-5.0..5.0, -5.0..5.0, -4.0..4.0),
    )
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 64, ..ProptestConfig::default() })]

    #[test]
    fn covariance_stays_healthy_for_1000_steps(inputs in proptest::collection::vec(input(), 1000)) {
        let mut ekf = Ekf::new(EkfConfig::default(), RowState::centred(0.75)).unwrap();
        for (k, i) in inputs.iter().enumerate() {
            let r = match *i {
                Input::Predict { v, w, dt } => ekf.predict(v, w, dt),
                Input::Update { z } => ekf.update(&measurement(z)),
            };
            prop_assert!(r.is_ok(), "step {}: {:?} refused: {:?}", k, i, r);
            let e = ekf.estimate();
            prop_assert!(e.state.is_finite(), "step {}: state {:?}", k, e.state);
            if let Err(msg) = healthy(&e.covariance) {
                return Err(TestCaseError::fail(format!("step {k}: {msg}")));
            }
        }
    }

    #[test]
    fn converges_to_consistent_measurements(
        start in (0.1f32..1.0, 0.1f32..1.0, -0.5f32..0.5),
        z in (0.1f32..1.0, 0.1f32..1.0, -0.5f32..0.5),
    ) {
        let mut ekf = Ekf::new(EkfConfig::default(), RowState { d_left: start.0, d_right: start.1, heading: start.2 }).unwrap();
        for _ in 0..400 {
            // Standing still: the measurement is consistent with the motion model.
            ekf.predict(0.0, 0.0, 0.025).unwrap();
            ekf.update(&measurement(z)).unwrap();
        }
        let s = ekf.estimate().state;
        prop_assert!((s.d_left - z.0).abs() < 1e-3, "{:?} vs {:?}", s, z);
        prop_assert!((s.d_right - z.1).abs() < 1e-3);
        prop_assert!((s.heading - z.2).abs() < 1e-3);
    }

    #[test]
    fn tracks_a_robot_driving_at_an_angle(heading in -0.3f32..0.3, v in 0.2f32..1.0) {
        // Truth: straight lane, robot crossing it at `heading`; measurements exact.
        let mut truth = RowState { d_left: 0.38, d_right: 0.38, heading };
        let mut ekf = Ekf::new(EkfConfig::default(), RowState::centred(0.76)).unwrap();
        for _ in 0..200 {
            let dt = 0.025;
            truth.d_left -= v * heading.sin() * dt;
            truth.d_right += v * heading.sin() * dt;
            ekf.predict(v, 0.0, dt).unwrap();
            ekf.update(&measurement((truth.d_left, truth.d_right, truth.heading))).unwrap();
        }
        let s = ekf.estimate().state;
        prop_assert!((s.heading - heading).abs() < 0.01, "{:?} vs {:?}", s, truth);
        prop_assert!((s.d_left - truth.d_left).abs() < 0.01);
    }
}
