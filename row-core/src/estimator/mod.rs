//! State estimators: the paper's EKF, the no-filter baseline and the lane
//! filter of the `robust` pipeline.

mod any;
mod ekf;
mod lane_filter;
mod passthrough;

pub use any::AnyEstimator;
pub use ekf::{Ekf, EkfConfig};
pub use lane_filter::{LaneFilter, LaneFilterConfig};
pub use passthrough::Passthrough;

use nalgebra::{SMatrix, SVector};

use crate::rows::RowMeasurement;
pub use crate::rows::RowState;

/// Checks a prediction's inputs (speed m/s, yaw rate rad/s, `dt` s): all
/// finite and `dt` not negative, else [`EstimatorError::NonFiniteInput`].
/// `Ok(false)` for `dt = 0`, where there is nothing to predict.
fn has_time_to_predict(speed: f32, yaw_rate: f32, dt: f32) -> Result<bool, EstimatorError> {
    if !(speed.is_finite() && yaw_rate.is_finite() && dt.is_finite() && dt >= 0.0) {
        return Err(EstimatorError::NonFiniteInput);
    }
    Ok(dt > 0.0)
}

/// A filter's new state `x` and covariance `p` after a step, with `p`
/// symmetrised: refused as [`EstimatorError::CovarianceBroken`] unless `x`
/// is finite and `p` finite and positive definite, so that a refused step
/// leaves the filter as it was.
fn checked_step<const D: usize>(
    x: SVector<f32, D>,
    p: SMatrix<f32, D, D>,
) -> Result<(SVector<f32, D>, SMatrix<f32, D, D>), EstimatorError> {
    let p = 0.5 * (p + p.transpose());
    let finite = x.iter().chain(p.iter()).all(|v| v.is_finite());
    if finite && p.cholesky().is_some() {
        Ok((x, p))
    } else {
        Err(EstimatorError::CovarianceBroken)
    }
}

/// An estimate: the state and its covariance (order `d_left`, `d_right`,
/// `heading`; m², m·rad, rad²).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RowEstimate {
    /// The estimated state.
    pub state: RowState,
    /// Row-major 3×3 covariance.
    pub covariance: [[f32; 3]; 3],
}

/// Why an estimator refused a step. The estimator's state is unchanged.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub enum EstimatorError {
    /// An input (speed, yaw rate, time step, measurement) is not finite, or the
    /// time step is negative.
    NonFiniteInput,
    /// The innovation covariance could not be factorised.
    SingularInnovation,
    /// The step would have made the covariance non-finite or not positive definite.
    CovarianceBroken,
}

impl core::fmt::Display for EstimatorError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.write_str(match self {
            EstimatorError::NonFiniteInput => "input is not finite",
            EstimatorError::SingularInnovation => "innovation covariance is singular",
            EstimatorError::CovarianceBroken => "covariance would lose positive definiteness",
        })
    }
}

/// A state estimator fed by motion (wheel speed, gyro) and by row measurements.
///
/// For implementers: on an error leave the state as it was; never let the state
/// or covariance become non-finite.
pub trait Estimator {
    /// Advances the state by `dt` seconds with forward speed `speed` (m/s) and yaw
    /// rate `yaw_rate` (rad/s, positive left).
    fn predict(&mut self, speed: f32, yaw_rate: f32, dt: f32) -> Result<(), EstimatorError>;

    /// Corrects the state with a row measurement.
    fn update(&mut self, measurement: &RowMeasurement) -> Result<(), EstimatorError>;

    /// The current estimate.
    fn estimate(&self) -> RowEstimate;

    /// Restarts from `initial` with the estimator's initial uncertainty.
    fn reset(&mut self, initial: RowState);

    /// Curvature of the rows for the controller to feed forward, 1/m, positive
    /// when they bend left (the follower adds `v · κ` to its yaw rate). An
    /// estimator that does not track it keeps the default, 0, and the command
    /// is left exactly as the controller gave it.
    fn curvature(&self) -> f32 {
        0.0
    }

    /// Fraction of the commanded speed to drive at, in `(0, 1]`: below 1 while
    /// the estimator is unsure of the lane. The default, 1, keeps the speed.
    fn speed_factor(&self) -> f32 {
        1.0
    }

    /// The rows ahead start a new section (past an alley across the rows):
    /// where they lie owes nothing to the section behind, so an estimator
    /// that carries the lane's offset and width lets the next measurements
    /// set them. The default does nothing.
    fn begin_section(&mut self) {}
}

impl<T: Estimator + ?Sized> Estimator for &mut T {
    fn predict(&mut self, speed: f32, yaw_rate: f32, dt: f32) -> Result<(), EstimatorError> {
        T::predict(self, speed, yaw_rate, dt)
    }
    fn update(&mut self, measurement: &RowMeasurement) -> Result<(), EstimatorError> {
        T::update(self, measurement)
    }
    fn estimate(&self) -> RowEstimate {
        T::estimate(self)
    }
    fn reset(&mut self, initial: RowState) {
        T::reset(self, initial)
    }
    fn curvature(&self) -> f32 {
        T::curvature(self)
    }
    fn speed_factor(&self) -> f32 {
        T::speed_factor(self)
    }
    fn begin_section(&mut self) {
        T::begin_section(self)
    }
}
