//! The reference paper's EKF on `[d_left, d_right, heading]`.
//!
//! Prediction (forward Euler, inputs wheel speed `v` and gyro yaw rate `ω`):
//! `d_left -= v sin φ dt`, `d_right += v sin φ dt`, `φ += ω dt`, with Jacobian
//! `F = [[1, 0, -v cos φ dt], [0, 1, v cos φ dt], [0, 0, 1]]`.
//! Measurement: the row finder's `[d_left, d_right, φ]` directly (`H = I`).
//! The update uses a Cholesky solve and the Joseph form, then symmetrises; a
//! step that would break the covariance is refused and leaves the filter as it was.

use nalgebra::{Matrix3, Vector3};

use super::{checked_step, has_time_to_predict, Estimator, EstimatorError, RowEstimate, RowState};
use crate::angle::wrap;
use crate::config_error::{check, positive, ConfigError};
use crate::rows::RowMeasurement;

/// Parameters of [`Ekf`].
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(default, deny_unknown_fields))]
pub struct EkfConfig {
    /// Process noise per step of `q_period` seconds: diagonal of `Q`
    /// (m², m², rad²). The paper's `Q = diag(0.001, 0.001, 0.01)`. The paper
    /// prints a fourth entry (0.01) for its three-state filter; it is dropped.
    pub q: [f32; 3],
    /// Measurement noise: diagonal of `R` (m², m², rad²). The paper's
    /// `R = diag(0.05, 0.05, 0.5)`; its fourth printed entry (0.5) is dropped.
    pub r: [f32; 3],
    /// Step length the paper's `Q` refers to, seconds: one 40 Hz scan period. The
    /// filter adds `Q · dt / q_period` per prediction of `dt` seconds, so the
    /// uncertainty grows at the same rate whatever the sample rate.
    pub q_period: f32,
    /// Initial covariance diagonal after a start or reset (m², m², rad²): about
    /// a quarter of a lane width and 15° of standard deviation.
    pub initial_variance: [f32; 3],
}

impl Default for EkfConfig {
    fn default() -> Self {
        EkfConfig {
            q: [0.001, 0.001, 0.01],
            r: [0.05, 0.05, 0.5],
            q_period: 0.025,
            initial_variance: [0.04, 0.04, 0.07],
        }
    }
}

impl EkfConfig {
    /// Checks that every noise value is finite and positive.
    pub fn validate(&self) -> Result<(), ConfigError> {
        check(self.q.iter().all(|v| positive(*v)), "q")?;
        check(self.r.iter().all(|v| positive(*v)), "r")?;
        check(positive(self.q_period), "q_period")?;
        check(
            self.initial_variance.iter().all(|v| positive(*v)),
            "initial_variance",
        )?;
        Ok(())
    }
}

/// The paper's extended Kalman filter.
#[derive(Clone, Debug)]
pub struct Ekf {
    config: EkfConfig,
    x: Vector3<f32>,
    p: Matrix3<f32>,
}

impl Ekf {
    /// A filter at `initial` with the configured initial uncertainty.
    pub fn new(config: EkfConfig, initial: RowState) -> Result<Self, ConfigError> {
        config.validate()?;
        let mut ekf = Ekf {
            config,
            x: Vector3::zeros(),
            p: Matrix3::identity(),
        };
        ekf.reset(initial);
        Ok(ekf)
    }

    /// The configuration in use.
    pub fn config(&self) -> &EkfConfig {
        &self.config
    }
}

/// Symmetric, finite and with a Cholesky factor (positive definite).
fn diag(v: [f32; 3]) -> Matrix3<f32> {
    Matrix3::from_diagonal(&Vector3::new(v[0], v[1], v[2]))
}

impl Estimator for Ekf {
    fn predict(&mut self, speed: f32, yaw_rate: f32, dt: f32) -> Result<(), EstimatorError> {
        if !has_time_to_predict(speed, yaw_rate, dt)? {
            return Ok(());
        }
        let phi = self.x.z;
        let (s, c) = (libm::sinf(phi), libm::cosf(phi));
        let x = Vector3::new(
            self.x.x - speed * s * dt,
            self.x.y + speed * s * dt,
            wrap(phi + yaw_rate * dt),
        );
        let mut f = Matrix3::identity();
        f.m13 = -speed * c * dt;
        f.m23 = speed * c * dt;
        let q = diag(self.config.q) * (dt / self.config.q_period);
        let p = f * self.p * f.transpose() + q;
        (self.x, self.p) = checked_step(x, p)?;
        Ok(())
    }

    fn update(&mut self, m: &RowMeasurement) -> Result<(), EstimatorError> {
        let z = Vector3::new(m.d_left, m.d_right, m.heading);
        if !z.iter().all(|v| v.is_finite()) {
            return Err(EstimatorError::NonFiniteInput);
        }
        let r = diag(self.config.r);
        let mut innovation = z - self.x;
        innovation.z = wrap(innovation.z);
        let s = self.p + r;
        let chol = s.cholesky().ok_or(EstimatorError::SingularInnovation)?;
        // K = P S⁻¹; with P and S symmetric, Kᵀ = S⁻¹ P.
        let k = chol.solve(&self.p).transpose();
        let mut x = self.x + k * innovation;
        x.z = wrap(x.z);
        let i_k = Matrix3::identity() - k;
        let p = i_k * self.p * i_k.transpose() + k * r * k.transpose();
        (self.x, self.p) = checked_step(x, p)?;
        Ok(())
    }

    fn estimate(&self) -> RowEstimate {
        let p = &self.p;
        RowEstimate {
            state: RowState {
                d_left: self.x.x,
                d_right: self.x.y,
                heading: self.x.z,
            },
            // Row-major: the arrays of a matrix are its columns.
            covariance: p.transpose().into(),
        }
    }

    fn reset(&mut self, initial: RowState) {
        self.x = Vector3::new(initial.d_left, initial.d_right, wrap(initial.heading));
        if !self.x.iter().all(|v| v.is_finite()) {
            self.x = Vector3::new(0.375, 0.375, 0.0);
        }
        self.p = diag(self.config.initial_variance);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rows::{RowMeasurement, SideFit};

    fn measurement(d_left: f32, d_right: f32, heading: f32) -> RowMeasurement {
        RowMeasurement {
            d_left,
            d_right,
            heading,
            valid_left: true,
            valid_right: true,
            valid_heading: true,
            left: SideFit::NONE,
            right: SideFit::NONE,
        }
    }

    /// `e` agrees with `x` and `p` to a relative 1e-6: each state component
    /// relative to the state's size, each covariance entry relative to
    /// `√(P_ii P_jj)`.
    fn assert_close(e: &RowEstimate, x: [f64; 3], p: [[f64; 3]; 3]) {
        let got = [e.state.d_left, e.state.d_right, e.state.heading];
        let size = libm::sqrt(x.iter().map(|v| v * v).sum::<f64>());
        for i in 0..3 {
            let err = (f64::from(got[i]) - x[i]).abs();
            assert!(err <= 1e-6 * size, "x[{i}]: {} vs {} ({e:?})", got[i], x[i]);
            for j in 0..3 {
                let scale = libm::sqrt(p[i][i] * p[j][j]);
                let err = (f64::from(e.covariance[i][j]) - p[i][j]).abs();
                assert!(err <= 1e-6 * scale, "P[{i}][{j}]: {e:?} vs {}", p[i][j]);
            }
        }
    }

    /// One predict + update, against the exact result.
    ///
    /// x = (0.4, 0.35, 0.1), P = diag(0.04, 0.04, 0.07), v = 0.7, ω = 0.2,
    /// dt = 0.025 (so Q is added once):
    /// x⁻ = (0.4 − 0.7·sin 0.1·0.025, 0.35 + …, 0.105), F₁₃ = −0.7·cos 0.1·0.025
    /// = −F₂₃, P⁻ = F P Fᵀ + Q. Then z = (0.42, 0.33, 0.0) with
    /// R = diag(0.05, 0.05, 0.5): S = P⁻ + R, K = P⁻ S⁻¹, x⁺ = x⁻ + K (z − x⁻),
    /// P⁺ = (I − K) P⁻ (I − K)ᵀ + K R Kᵀ. The figures below are those
    /// equations evaluated in f64 from the same (f32) inputs, as
    /// `tests/ekf_exact.rs` does; the cross terms of P⁻ make the heading gain
    /// differ from the scalar P⁻₃₃ / (P⁻₃₃ + R₃₃) (which would give 0.0905).
    #[test]
    fn hand_computed_predict_and_update() {
        let mut ekf = Ekf::new(
            EkfConfig::default(),
            RowState {
                d_left: 0.4,
                d_right: 0.35,
                heading: 0.1,
            },
        )
        .unwrap();
        ekf.predict(0.7, 0.2, 0.025).unwrap();
        assert_close(
            &ekf.estimate(),
            [0.398_252_921_1, 0.351_747_078_9, 0.105_000_001_6],
            [
                [0.041_021_223_0, -0.000_021_223_839, -0.001_218_880_10],
                [-0.000_021_223_839, 0.041_021_223_0, 0.001_218_880_10],
                [-0.001_218_880_10, 0.001_218_880_10, 0.080_000_000_1],
            ],
        );

        ekf.update(&measurement(0.42, 0.33, 0.0)).unwrap();
        assert_close(
            &ekf.estimate(),
            [0.408_177_140_1, 0.341_822_859_9, 0.090_020_324_4],
            [
                [0.022_533_104_2, -0.000_005_631_774_5, -0.000_577_103_255],
                [-0.000_005_631_774_5, 0.022_533_104_2, 0.000_577_103_255],
                [-0.000_577_103_255, 0.000_577_103_255, 0.068_941_261_4],
            ],
        );
    }

    #[test]
    fn refuses_non_finite_inputs_and_keeps_state() {
        let mut ekf = Ekf::new(EkfConfig::default(), RowState::centred(0.75)).unwrap();
        let before = ekf.estimate();
        assert_eq!(
            ekf.predict(f32::NAN, 0.0, 0.025),
            Err(EstimatorError::NonFiniteInput)
        );
        assert_eq!(
            ekf.predict(0.7, 0.0, -1.0),
            Err(EstimatorError::NonFiniteInput)
        );
        assert_eq!(
            ekf.update(&measurement(f32::INFINITY, 0.3, 0.0)),
            Err(EstimatorError::NonFiniteInput)
        );
        assert_eq!(ekf.estimate(), before);
    }

    #[test]
    fn heading_innovation_wraps() {
        let mut ekf = Ekf::new(
            EkfConfig::default(),
            RowState {
                d_left: 0.4,
                d_right: 0.4,
                heading: 3.1,
            },
        )
        .unwrap();
        ekf.update(&measurement(0.4, 0.4, -3.1)).unwrap();
        // The short way round is through ±π, not through 0.
        assert!(ekf.estimate().state.heading.abs() > 3.0);
    }

    #[test]
    fn bad_config_is_named() {
        let cfg = EkfConfig {
            r: [0.05, 0.0, 0.5],
            ..Default::default()
        };
        assert_eq!(
            Ekf::new(cfg, RowState::centred(0.75)).err(),
            Some(ConfigError { field: "r" })
        );
    }
}
