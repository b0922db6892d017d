//! The EKF's predict and update against the textbook equations, written out
//! in f64 here without any shortcut:
//!
//! - predict: `x⁻ = f(x, v, ω, dt)`, `P⁻ = F P Fᵀ + Q·dt/q_period`;
//! - update: `S = H P Hᵀ + R`, `K = P Hᵀ S⁻¹` (S inverted by its adjugate),
//!   `x⁺ = x + K (z − h(x))`, `P⁺ = (I − K H) P (I − K H)ᵀ + K R Kᵀ` (Joseph
//!   form), with `h(x) = x` and `H = I`.
//!
//! Every step of the f32 filter must agree with the f64 result to a relative
//! 1e-6: each state component relative to the state's size, each covariance
//! entry relative to `√(P_ii P_jj)` (the scale of that entry).

// Matrix algebra reads best with the indices of the formulas.
#![allow(clippy::needless_range_loop)]

mod support;

use proptest::prelude::*;
use row_core::{Ekf, EkfConfig, Estimator, RowEstimate, RowState};
use support::{deterministic_runner, filter_step, measurement, FilterStep as Step};

type V3 = [f64; 3];
type M3 = [[f64; 3]; 3];

const I3: M3 = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];

fn mul(a: &M3, b: &M3) -> M3 {
    let mut c = [[0.0; 3]; 3];
    for i in 0..3 {
        for j in 0..3 {
            c[i][j] = (0..3).map(|k| a[i][k] * b[k][j]).sum();
        }
    }
    c
}

fn mul_v(a: &M3, v: &V3) -> V3 {
    let mut out = [0.0; 3];
    for i in 0..3 {
        out[i] = (0..3).map(|k| a[i][k] * v[k]).sum();
    }
    out
}

fn transpose(a: &M3) -> M3 {
    let mut t = [[0.0; 3]; 3];
    for i in 0..3 {
        for j in 0..3 {
            t[i][j] = a[j][i];
        }
    }
    t
}

fn add(a: &M3, b: &M3) -> M3 {
    let mut c = *a;
    for i in 0..3 {
        for j in 0..3 {
            c[i][j] += b[i][j];
        }
    }
    c
}

fn sub(a: &M3, b: &M3) -> M3 {
    let mut c = *a;
    for i in 0..3 {
        for j in 0..3 {
            c[i][j] -= b[i][j];
        }
    }
    c
}

fn diag(d: [f32; 3]) -> M3 {
    let mut m = [[0.0; 3]; 3];
    for i in 0..3 {
        m[i][i] = f64::from(d[i]);
    }
    m
}

/// The inverse by cofactors: `A⁻¹ = adj(A) / det(A)`.
fn inverse(a: &M3) -> M3 {
    let c = |i: usize, j: usize| {
        let (r0, r1) = ((i + 1) % 3, (i + 2) % 3);
        let (c0, c1) = ((j + 1) % 3, (j + 2) % 3);
        a[r0][c0] * a[r1][c1] - a[r0][c1] * a[r1][c0]
    };
    let det = a[0][0] * c(0, 0) + a[0][1] * c(0, 1) + a[0][2] * c(0, 2);
    assert!(det.abs() > 1e-300, "singular S: {a:?}");
    let mut inv = [[0.0; 3]; 3];
    for i in 0..3 {
        for j in 0..3 {
            // adj(A)[i][j] is the cofactor of A[j][i].
            inv[i][j] = c(j, i) / det;
        }
    }
    inv
}

/// Into `[-π, π)`, as the filter wraps headings and heading innovations.
fn wrap(a: f64) -> f64 {
    use std::f64::consts::PI;
    a - 2.0 * PI * ((a + PI) / (2.0 * PI)).floor()
}

/// The filter's state and covariance, widened to f64.
fn widen(e: &RowEstimate) -> (V3, M3) {
    let x = [
        f64::from(e.state.d_left),
        f64::from(e.state.d_right),
        f64::from(e.state.heading),
    ];
    let mut p = [[0.0; 3]; 3];
    for i in 0..3 {
        for j in 0..3 {
            p[i][j] = f64::from(e.covariance[i][j]);
        }
    }
    (x, p)
}

fn predict(x: &V3, p: &M3, c: &EkfConfig, v: f32, w: f32, dt: f32) -> (V3, M3) {
    let (v, w, dt) = (f64::from(v), f64::from(w), f64::from(dt));
    let phi = x[2];
    let xp = [
        x[0] - v * phi.sin() * dt,
        x[1] + v * phi.sin() * dt,
        wrap(phi + w * dt),
    ];
    let mut f = I3;
    f[0][2] = -v * phi.cos() * dt;
    f[1][2] = v * phi.cos() * dt;
    let mut q = diag(c.q);
    let scale = dt / f64::from(c.q_period);
    for row in &mut q {
        for v in row.iter_mut() {
            *v *= scale;
        }
    }
    let pp = add(&mul(&mul(&f, p), &transpose(&f)), &q);
    (xp, pp)
}

fn update(x: &V3, p: &M3, c: &EkfConfig, z: V3) -> (V3, M3) {
    let h = I3;
    let r = diag(c.r);
    let s = add(&mul(&mul(&h, p), &transpose(&h)), &r);
    let k = mul(&mul(p, &transpose(&h)), &inverse(&s));
    let hx = mul_v(&h, x);
    let mut y = [z[0] - hx[0], z[1] - hx[1], z[2] - hx[2]];
    y[2] = wrap(y[2]);
    let ky = mul_v(&k, &y);
    let xu = [x[0] + ky[0], x[1] + ky[1], wrap(x[2] + ky[2])];
    let i_kh = sub(&I3, &mul(&k, &h));
    let pu = add(
        &mul(&mul(&i_kh, p), &transpose(&i_kh)),
        &mul(&mul(&k, &r), &transpose(&k)),
    );
    (xu, pu)
}

const TOLERANCE: f64 = 1e-6;

/// The f32 filter against the f64 result; the message names the worst entry.
fn agree(what: &str, e: &RowEstimate, x: &V3, p: &M3) -> Result<(), String> {
    let (fx, fp) = widen(e);
    let size = x.iter().map(|v| v * v).sum::<f64>().sqrt().max(1e-3);
    for i in 0..3 {
        let err = (fx[i] - x[i]).abs();
        if err > TOLERANCE * size.max(x[i].abs()) {
            return Err(format!(
                "{what}: x[{i}] = {} , exact {} (error {err:e}, size {size})",
                fx[i], x[i]
            ));
        }
    }
    for i in 0..3 {
        for j in 0..3 {
            let scale = (p[i][i] * p[j][j]).sqrt();
            let err = (fp[i][j] - p[i][j]).abs();
            if err > TOLERANCE * scale {
                return Err(format!(
                    "{what}: P[{i}][{j}] = {}, exact {} (error {err:e}, scale {scale:e})",
                    fp[i][j], p[i][j]
                ));
            }
        }
    }
    Ok(())
}

fn widen_z(z: (f32, f32, f32)) -> V3 {
    [f64::from(z.0), f64::from(z.1), f64::from(z.2)]
}

/// The worked case of the filter's own unit test: x = (0.4, 0.35, 0.1),
/// P = diag(0.04, 0.04, 0.07), v = 0.7 m/s, ω = 0.2 rad/s, dt = 25 ms, then
/// z = (0.42, 0.33, 0.0).
#[test]
fn one_predict_and_update_match_the_exact_equations() {
    let config = EkfConfig::default();
    let start = RowState {
        d_left: 0.4,
        d_right: 0.35,
        heading: 0.1,
    };
    let mut ekf = Ekf::new(config, start).unwrap();
    let (x0, p0) = widen(&ekf.estimate());
    assert_eq!(p0, diag(config.initial_variance));

    ekf.predict(0.7, 0.2, 0.025).unwrap();
    let (x1, p1) = predict(&x0, &p0, &config, 0.7, 0.2, 0.025);
    agree("predict", &ekf.estimate(), &x1, &p1).unwrap();
    println!("x⁻ = {x1:?}\nP⁻ = {p1:?}");

    let z = (0.42, 0.33, 0.0);
    ekf.update(&measurement(z)).unwrap();
    let (x2, p2) = update(&x1, &p1, &config, widen_z(z));
    agree("update", &ekf.estimate(), &x2, &p2).unwrap();
    println!("x⁺ = {x2:?}\nP⁺ = {p2:?}");

    // The cross terms of P⁻ matter: the gain is not the per-axis scalar
    // P⁻_ii / (P⁻_ii + R_ii). Its heading update differs from the scalar one
    // by far more than the tolerance.
    let scalar_heading = x1[2] + p1[2][2] / (p1[2][2] + 0.5) * (0.0 - x1[2]);
    assert!((scalar_heading - x2[2]).abs() > 100.0 * TOLERANCE * x2[2].abs());
}

#[test]
fn a_heading_innovation_across_pi_matches_the_exact_equations() {
    let config = EkfConfig::default();
    let mut ekf = Ekf::new(
        config,
        RowState {
            d_left: 0.4,
            d_right: 0.4,
            heading: 3.1,
        },
    )
    .unwrap();
    let (x0, p0) = widen(&ekf.estimate());
    let z = (0.38, 0.41, -3.1);
    ekf.update(&measurement(z)).unwrap();
    let (x1, p1) = update(&x0, &p0, &config, widen_z(z));
    agree("update across ±π", &ekf.estimate(), &x1, &p1).unwrap();
}

fn step() -> impl Strategy<Value = Step> {
    filter_step(
        (-2.0..2.0, -2.0..2.0, 0.001..0.2),
        (0.0..1.2, 0.0..1.2, -1.0..1.0),
    )
}

/// Random sequences of steps from random starts: each step, from the filter's
/// own state at that moment, must match the exact equations.
#[test]
fn every_step_of_random_sequences_matches_the_exact_equations() {
    let mut runner = deterministic_runner(256);
    let start = (0.1f32..1.0, 0.1f32..1.0, -0.8f32..0.8);
    runner
        .run(
            &(start, proptest::collection::vec(step(), 1..60)),
            |(start, steps)| {
                let cfg = EkfConfig::default();
                let mut ekf = Ekf::new(
                    cfg,
                    RowState {
                        d_left: start.0,
                        d_right: start.1,
                        heading: start.2,
                    },
                )
                .unwrap();
                for (k, s) in steps.iter().enumerate() {
                    let (x, p) = widen(&ekf.estimate());
                    let (xe, pe) = match *s {
                        Step::Predict { v, w, dt } => {
                            ekf.predict(v, w, dt).unwrap();
                            predict(&x, &p, &cfg, v, w, dt)
                        }
                        Step::Update { z } => {
                            ekf.update(&measurement(z)).unwrap();
                            update(&x, &p, &cfg, widen_z(z))
                        }
                    };
                    agree(&format!("step {k} ({s:?})"), &ekf.estimate(), &xe, &pe)
                        .map_err(TestCaseError::fail)?;
                }
                Ok(())
            },
        )
        .unwrap();
}
