//! Wheel odometry.

use crate::error::ErrorType;
use crate::sample::Sample;

/// Wheel encoders giving the robot's forward speed.
///
/// For driver authors: the value is in m/s, forward positive (the mean of the
/// wheels). Return `Ok(None)` when no new sample is ready; do not block.
pub trait WheelOdometry: ErrorType {
    /// The next forward-speed sample, if any.
    fn poll_speed(&mut self) -> Result<Option<Sample>, Self::Error>;

    /// False for a placeholder standing in for encoders the robot does not have.
    fn is_present(&self) -> bool {
        true
    }
}

impl<T: WheelOdometry + ?Sized> WheelOdometry for &mut T {
    fn poll_speed(&mut self) -> Result<Option<Sample>, Self::Error> {
        T::poll_speed(self)
    }
    fn is_present(&self) -> bool {
        T::is_present(self)
    }
}
