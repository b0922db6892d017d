//! Run-time choice between the estimators (for the named pipelines).

use super::{Ekf, Estimator, EstimatorError, LaneFilter, Passthrough, RowEstimate, RowState};
use crate::rows::RowMeasurement;

/// One of the built-in estimators, chosen at run time.
#[derive(Clone, Debug)]
#[allow(clippy::large_enum_variant)]
pub enum AnyEstimator {
    /// No filter (`pl`).
    Passthrough(Passthrough),
    /// The paper's EKF (`pl-ekf`).
    Ekf(Ekf),
    /// The lane filter (`robust`).
    Lane(LaneFilter),
}

impl Estimator for AnyEstimator {
    fn predict(&mut self, speed: f32, yaw_rate: f32, dt: f32) -> Result<(), EstimatorError> {
        match self {
            AnyEstimator::Passthrough(e) => e.predict(speed, yaw_rate, dt),
            AnyEstimator::Ekf(e) => e.predict(speed, yaw_rate, dt),
            AnyEstimator::Lane(e) => e.predict(speed, yaw_rate, dt),
        }
    }
    fn update(&mut self, m: &RowMeasurement) -> Result<(), EstimatorError> {
        match self {
            AnyEstimator::Passthrough(e) => e.update(m),
            AnyEstimator::Ekf(e) => e.update(m),
            AnyEstimator::Lane(e) => e.update(m),
        }
    }
    fn estimate(&self) -> RowEstimate {
        match self {
            AnyEstimator::Passthrough(e) => e.estimate(),
            AnyEstimator::Ekf(e) => e.estimate(),
            AnyEstimator::Lane(e) => e.estimate(),
        }
    }
    fn reset(&mut self, initial: RowState) {
        match self {
            AnyEstimator::Passthrough(e) => e.reset(initial),
            AnyEstimator::Ekf(e) => e.reset(initial),
            AnyEstimator::Lane(e) => e.reset(initial),
        }
    }
    fn curvature(&self) -> f32 {
        match self {
            AnyEstimator::Passthrough(e) => e.curvature(),
            AnyEstimator::Ekf(e) => e.curvature(),
            AnyEstimator::Lane(e) => e.curvature(),
        }
    }
    fn speed_factor(&self) -> f32 {
        match self {
            AnyEstimator::Passthrough(e) => e.speed_factor(),
            AnyEstimator::Ekf(e) => e.speed_factor(),
            AnyEstimator::Lane(e) => e.speed_factor(),
        }
    }
    fn begin_section(&mut self) {
        match self {
            AnyEstimator::Passthrough(e) => e.begin_section(),
            AnyEstimator::Ekf(e) => e.begin_section(),
            AnyEstimator::Lane(e) => e.begin_section(),
        }
    }
}
