//! # row-hal
//!
//! Device traits for a row-following robot, in the style of embedded-hal, and
//! the [`Navigator`] that runs a [`row_core::Follower`] (or any
//! [`row_core::Pilot`], such as the field layer) on any devices that
//! implement them and owns the safety rules.
//!
//! - [`Lidar`]: fills a [`row_core::Scan`] when one is ready (non-blocking).
//! - [`Gyro`]: yaw rate in rad/s.
//! - [`WheelOdometry`]: forward speed in m/s.
//! - [`Drive`]: takes a [`row_core::DriveCommand`]; [`PwmDrive`] implements it
//!   over two embedded-hal 1.0 [`SetDutyCycle`](embedded_hal::pwm::SetDutyCycle)
//!   channels (VESC PPM) behind the [`SkidSteerMixer`].
//!
//! Every trait has an associated `Error` whose [`Error::kind`] gives a
//! [`ErrorKind`]; `&mut T` implements each trait that `T` does. Units are
//! fixed: metres, radians, seconds, and row-core's microsecond
//! [`Instant`](row_core::Instant). Nothing here reads a clock.
//!
//! ## For HAL authors
//!
//! Stamp every sample in the clock whose `now` you pass to
//! [`Navigator::poll`] (the time of arrival is a good choice on Linux). Return
//! `Ok(None)`/`Ok(false)` when nothing new is ready; never block.
#![no_std]
#![cfg_attr(
    not(test),
    deny(
        clippy::unwrap_used,
        clippy::expect_used,
        clippy::indexing_slicing,
        clippy::panic
    )
)]

#[cfg(test)]
extern crate std;

mod absent;
mod drive;
mod error;
pub mod freshness;
mod gyro;
mod lidar;
mod mixer;
mod navigator;
mod odometry;
mod ppm;
mod sample;
pub mod scan_rate;
pub mod sensor_clock;

pub use absent::{NoGyro, NoOdometry};
pub use drive::{Drive, DriveError, PwmDrive};
pub use error::{Error, ErrorKind, ErrorType};
pub use freshness::{ScanFreshness, Staleness};
pub use gyro::Gyro;
pub use lidar::Lidar;
pub use mixer::{SkidSteerMixer, WheelSpeeds};
pub use navigator::{
    Navigator, NavigatorConfig, NavigatorError, Sensor, StopReason, Tick,
    DEFAULT_HEADLAND_TIMEOUT_US, DEFAULT_IDENTICAL_SCANS_LIMIT, DEFAULT_MIN_SCAN_RATE_PERCENT,
    MAX_SAMPLES_PER_POLL, MOVING_SPEED,
};
pub use odometry::WheelOdometry;
pub use ppm::{PpmError, PpmMapping, PpmSettings};
pub use sample::Sample;
pub use scan_rate::ScanRate;
pub use sensor_clock::SensorClock;
