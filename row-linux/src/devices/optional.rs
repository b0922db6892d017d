//! A gyro or wheel odometry the robot may not have (`imu = "none"`,
//! `encoders = "none"` in the drive config). Absent, it never yields a sample
//! and says so, so the navigator does not wait for it.

use row_hal::{ErrorType, Gyro, Sample, WheelOdometry};

/// A device that is there or not.
pub enum Optional<T> {
    /// The device.
    Present(T),
    /// No such device on this robot.
    Absent,
}

impl<T> Optional<T> {
    /// The device, if present.
    pub fn as_mut(&mut self) -> Option<&mut T> {
        match self {
            Optional::Present(t) => Some(t),
            Optional::Absent => None,
        }
    }
}

impl<T: ErrorType> ErrorType for Optional<T> {
    type Error = T::Error;
}

impl<T: Gyro> Gyro for Optional<T> {
    fn poll_yaw_rate(&mut self) -> Result<Option<Sample>, Self::Error> {
        match self {
            Optional::Present(g) => g.poll_yaw_rate(),
            Optional::Absent => Ok(None),
        }
    }
    fn is_present(&self) -> bool {
        matches!(self, Optional::Present(g) if g.is_present())
    }
}

impl<T: WheelOdometry> WheelOdometry for Optional<T> {
    fn poll_speed(&mut self) -> Result<Option<Sample>, Self::Error> {
        match self {
            Optional::Present(o) => o.poll_speed(),
            Optional::Absent => Ok(None),
        }
    }
    fn is_present(&self) -> bool {
        matches!(self, Optional::Present(o) if o.is_present())
    }
}
