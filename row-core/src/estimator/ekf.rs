//! The reference paper's EKF on `[d_left, d_right, heading]`.
//!
//! Prediction (forward Euler, inputs wheel speed `v` and gyro yaw rate `ω`):
//! `d_left -= v sin φ dt`, `d_right += v sin φ dt`, `φ += ω dt`, with Jacobian
//! `F = [[1, 0, -v cos φ dt], [0, 1, v cos φ dt], [0, 0, 1]]`.
//! Measurement: the row finder's `[d_left, d_right, φ]` directly (`H = I`).
//! The update uses a Cholesky solve and the Joseph form, then symmetrises; a
//! step that would break the covariance is refused and leaves the filter as it was.

use nalgebra::{Matrix3, Vector3};

use super::{Estimator, EstimatorError, RowEstimate, RowState};
use crate::angle::wrap;
use crate::config_error::{check, positive, ConfigError};
use crate::row_finder::RowMeasurement;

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
fn is_healthy(p: &Matrix3<f32>) -> bool {
    p.iter().all(|v| v.is_finite()) && p.cholesky().is_some()
}

fn diag(v: [f32; 3]) -> Matrix3<f32> {
    Matrix3::from_diagonal(&Vector3::new(v[0], v[1], v[2]))
}

impl Estimator for Ekf {
    fn predict(&mut self, speed: f32, yaw_rate: f32, dt: f32) -> Result<(), EstimatorError> {
        if !(speed.is_finite() && yaw_rate.is_finite() && dt.is_finite() && dt >= 0.0) {
            return Err(EstimatorError::NonFiniteInput);
        }
        if dt == 0.0 {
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
        let p = 0.5 * (p + p.transpose());
        if !(x.iter().all(|v| v.is_finite()) && is_healthy(&p)) {
            return Err(EstimatorError::CovarianceBroken);
        }
        self.x = x;
        self.p = p;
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
        let p = 0.5 * (p + p.transpose());
        if !(x.iter().all(|v| v.is_finite()) && is_healthy(&p)) {
            return Err(EstimatorError::CovarianceBroken);
        }
        self.x = x;
        self.p = p;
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
            covariance: [
                [p.m11, p.m12, p.m13],
                [p.m21, p.m22, p.m23],
                [p.m31, p.m32, p.m33],
            ],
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
    use crate::row_finder::{RowMeasurement, SideFit};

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

    /// One predict + update by hand.
    ///
    /// x = (0.4, 0.35, 0.1), P = diag(0.04, 0.04, 0.07), v = 0.7, ω = 0.2,
    /// dt = 0.025 (so Q is added once):
    /// sin 0.1 = 0.0998334, cos 0.1 = 0.9950042;
    /// x⁻ = (0.4 - 0.0017471, 0.35 + 0.0017471, 0.105) = (0.3982529, 0.3517471, 0.105);
    /// F₁₃ = -0.0174126, F₂₃ = +0.0174126;
    /// P⁻₁₁ = 0.04 + 0.07·0.0174126² + 0.001 = 0.0410212, P⁻₁₂ = -0.0000212,
    /// P⁻₁₃ = -0.0012189, P⁻₃₃ = 0.08.
    /// Update with z = (0.42, 0.33, 0.0), R = diag(0.05, 0.05, 0.5): the heading
    /// gain is P⁻₃₃/(P⁻₃₃+0.5) ≈ 0.1379 (the small cross terms change it by < 1e-3),
    /// so φ⁺ ≈ 0.105 - 0.1379·0.105 ≈ 0.0905; the d gains ≈ 0.0410/0.0910 ≈ 0.4507.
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
        let e = ekf.estimate();
        assert!((e.state.d_left - 0.398_252_9).abs() < 1e-6, "{e:?}");
        assert!((e.state.d_right - 0.351_747_1).abs() < 1e-6);
        assert!((e.state.heading - 0.105).abs() < 1e-6);
        assert!((e.covariance[0][0] - 0.041_021_2).abs() < 1e-6);
        assert!((e.covariance[0][1] + 0.000_021_2).abs() < 1e-6);
        assert!((e.covariance[0][2] + 0.001_218_9).abs() < 1e-6);
        assert!((e.covariance[2][2] - 0.08).abs() < 1e-6);

        ekf.update(&measurement(0.42, 0.33, 0.0)).unwrap();
        let e = ekf.estimate();
        assert!((e.state.heading - 0.0905).abs() < 1e-3, "{e:?}");
        let gain = 0.041_021_2 / (0.041_021_2 + 0.05);
        let expect_left = 0.398_252_9 + gain * (0.42 - 0.398_252_9);
        assert!((e.state.d_left - expect_left).abs() < 2e-3, "{e:?}");
        // Variance shrinks after a measurement.
        assert!(e.covariance[0][0] < 0.041 && e.covariance[2][2] < 0.08);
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
