//! The yaw-rate gyro.

use crate::error::ErrorType;
use crate::sample::Sample;

/// A gyro (or IMU) giving the robot's yaw rate.
///
/// For driver authors: the value is in rad/s, counter-clockwise (turning left)
/// positive, bias-corrected if you can. Return `Ok(None)` when no new sample is
/// ready; do not block.
pub trait Gyro: ErrorType {
    /// The next yaw-rate sample, if any.
    fn poll_yaw_rate(&mut self) -> Result<Option<Sample>, Self::Error>;

    /// False for a placeholder standing in for a gyro the robot does not have.
    fn is_present(&self) -> bool {
        true
    }
}

impl<T: Gyro + ?Sized> Gyro for &mut T {
    fn poll_yaw_rate(&mut self) -> Result<Option<Sample>, Self::Error> {
        T::poll_yaw_rate(self)
    }
    fn is_present(&self) -> bool {
        T::is_present(self)
    }
}
