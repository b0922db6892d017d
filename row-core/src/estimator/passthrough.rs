//! The no-filter baseline (the paper's "PL"): the estimate is the measurement.

use super::{has_time_to_predict, Estimator, EstimatorError, RowEstimate, RowState};
use crate::rows::RowMeasurement;

/// Passes measurements through unchanged and ignores motion. Its covariance is
/// the measurement noise it was given, so that reports stay comparable.
#[derive(Clone, Copy, Debug)]
pub struct Passthrough {
    state: RowState,
    variance: [f32; 3],
}

impl Passthrough {
    /// Starts at `initial`; reports `variance` (m², m², rad²) as its covariance.
    pub fn new(initial: RowState, variance: [f32; 3]) -> Self {
        Passthrough {
            state: initial,
            variance,
        }
    }
}

impl Estimator for Passthrough {
    fn predict(&mut self, speed: f32, yaw_rate: f32, dt: f32) -> Result<(), EstimatorError> {
        has_time_to_predict(speed, yaw_rate, dt).map(|_| ())
    }

    fn update(&mut self, m: &RowMeasurement) -> Result<(), EstimatorError> {
        let next = m.state();
        if !next.is_finite() {
            return Err(EstimatorError::NonFiniteInput);
        }
        self.state = next;
        Ok(())
    }

    fn estimate(&self) -> RowEstimate {
        let [a, b, c] = self.variance;
        RowEstimate {
            state: self.state,
            covariance: [[a, 0.0, 0.0], [0.0, b, 0.0], [0.0, 0.0, c]],
        }
    }

    fn reset(&mut self, initial: RowState) {
        self.state = initial;
    }
}
