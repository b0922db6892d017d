//! Placeholders for a robot without a gyro or without wheel encoders. With
//! either absent, the EKF has no motion input: run `pl`.

use crate::error::ErrorType;
use crate::gyro::Gyro;
use crate::odometry::WheelOdometry;
use crate::sample::Sample;

/// No gyro: never yields a sample; the navigator does not wait for one.
#[derive(Clone, Copy, Debug, Default)]
pub struct NoGyro;

/// No wheel encoders: never yields a sample; the navigator does not wait for one.
#[derive(Clone, Copy, Debug, Default)]
pub struct NoOdometry;

impl ErrorType for NoGyro {
    type Error = core::convert::Infallible;
}

impl ErrorType for NoOdometry {
    type Error = core::convert::Infallible;
}

impl Gyro for NoGyro {
    fn poll_yaw_rate(&mut self) -> Result<Option<Sample>, Self::Error> {
        Ok(None)
    }
    fn is_present(&self) -> bool {
        false
    }
}

impl WheelOdometry for NoOdometry {
    fn poll_speed(&mut self) -> Result<Option<Sample>, Self::Error> {
        Ok(None)
    }
    fn is_present(&self) -> bool {
        false
    }
}
