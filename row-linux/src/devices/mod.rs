//! The robot's devices on a Raspberry Pi, behind the row-hal traits.
//!
//! - [`SysfsPwm`]: embedded-hal 1.0 `SetDutyCycle` over Linux sysfs PWM, for
//!   the VESC PPM inputs (wrap two in a [`row_hal::PwmDrive`]).
//! - [`Bno055Gyro`]: the BNO055's yaw rate as a [`row_hal::Gyro`], bias
//!   estimated at start-up.
//! - [`HallEncoders`]: hall-effect wheel sensors as a
//!   [`row_hal::WheelOdometry`].
//! - [`NetworkLidar`]: the UST-10LX over SCIP 2.0 as a non-blocking
//!   [`row_hal::Lidar`], stamped with the host clock.
//! - [`Optional`]: a gyro or odometry the robot may not have.
//! - [`Clock`]/[`MonotonicClock`]: the time base every sample is stamped in;
//!   pass the same clock's `now` to [`row_hal::Navigator::poll`].
//!
//! The hardware-free parts (bias estimation, raw-to-rate conversion,
//! tick-to-speed) are separate types, tested without a Pi.

pub mod bno055_gyro;
pub mod clock;
pub mod hall_encoders;
pub mod network_lidar;
pub mod optional;
pub mod sysfs_pwm;

pub use bno055_gyro::{
    BiasConfig, BiasError, BiasEstimator, Bno055Config, Bno055Error, Bno055Gyro, GyroBias,
    YawRateConversion,
};
pub use clock::{Clock, ManualClock, MonotonicClock};
pub use hall_encoders::{
    HallEncoderConfig, HallEncoderError, HallEncoders, Side, TickConfig, TickEdge, TickOdometry,
    TickSpeed,
};
pub use network_lidar::{LidarLost, NetworkLidar};
pub use optional::Optional;
pub use sysfs_pwm::{SysfsPwm, SysfsPwmConfig, SysfsPwmError};
