//! The Bosch BNO055 as a [`row_hal::Gyro`], through the `bno055` crate over
//! I2C (linux-embedded-hal's [`I2cdev`] on the Pi).
//!
//! # Units and sign
//!
//! The `bno055` crate never writes `UNIT_SEL`, so after its soft reset the
//! gyro registers hold 1/16 °/s per LSB (`gyro_data_fixed`). The datasheet's
//! "900 LSB per rad/s" applies only after switching `UNIT_SEL` to rad/s, which
//! this driver does not do: it converts 16 LSB/°/s with π/180 (916.7 LSB per
//! rad/s). With the default axis map the chip's z axis points out of its top
//! face (right-handed), so for a board mounted flat, face up, a positive z rate
//! is a counter-clockwise turn seen from above: turning left, as row-hal wants.
//! A board mounted upside down sets [`Bno055Config::inverted`].
//!
//! # Start-up
//!
//! [`Bno055Gyro::start`] resets the chip, loads a saved calibration profile if
//! the file exists, enters IMU mode (accelerometer + gyro fusion, 100 Hz) and
//! estimates the gyro's zero-rate offset from samples taken while the robot
//! stands still, refusing to start if the spread shows motion (see
//! [`BiasEstimator`]). The bias is subtracted from every sample afterwards.
//!
//! # Raspberry Pi
//!
//! The Pi's hardware I2C mishandles the clock stretching the BNO055 uses:
//! lower the bus clock (`dtparam=i2c_arm_baudrate=10000` in `config.txt`) or
//! use the bit-banged bus (`dtoverlay=i2c-gpio,i2c_gpio_sda=2,i2c_gpio_scl=3`,
//! giving `/dev/i2c-3` or similar). A Pi 3 may only reach ~50 reads a second.
//!
//! # Time
//!
//! The chip gives no sample time stamps: a sample is stamped with the
//! [`Clock`] when it is read (at most one fusion period, 10 ms, late).
//! [`poll_yaw_rate`](row_hal::Gyro::poll_yaw_rate) reads at most once per
//! [`Bno055Config::sample_period_us`] and returns `Ok(None)` in between; one
//! read is a short blocking I2C transfer (under 1 ms at 100 kHz).

use std::fmt;
use std::path::{Path, PathBuf};

use bno055::{BNO055Calibration, BNO055CalibrationStatus, BNO055OperationMode, Bno055};
use embedded_hal::delay::DelayNs;
use embedded_hal::i2c::{Error as I2cError, ErrorKind as I2cErrorKind, I2c};
use linux_embedded_hal::I2cdev;
use row_core::Instant;
use row_hal::{ErrorKind, ErrorType, Gyro, Sample};

use super::clock::Clock;

/// The BNO055's I2C address with COM3 low (Adafruit boards).
pub const BNO055_ADDRESS_LOW: u8 = 0x28;
/// The BNO055's I2C address with COM3 high (the chip's default).
pub const BNO055_ADDRESS_HIGH: u8 = 0x29;
/// Gyro register scale with the default `UNIT_SEL`: LSB per °/s.
pub const GYRO_LSB_PER_DEG_S: f32 = 16.0;
/// Bytes of a calibration profile (registers 0x55..=0x6A).
pub const CALIBRATION_SIZE: usize = bno055::BNO055_CALIB_SIZE;

/// How to find and run the BNO055.
#[derive(Clone, Debug, PartialEq)]
pub struct Bno055Config {
    /// The I2C bus device, e.g. `/dev/i2c-1`.
    pub bus: PathBuf,
    /// The chip's address: [`BNO055_ADDRESS_LOW`] (0x28) or
    /// [`BNO055_ADDRESS_HIGH`] (0x29).
    pub address: u8,
    /// The board is mounted upside down (or z down): negate the rate.
    pub inverted: bool,
    /// Shortest interval between two reads, microseconds (10 000: the fusion
    /// output rate of 100 Hz).
    pub sample_period_us: u64,
    /// The calibration profile file loaded at start-up if it exists (and
    /// written by [`Bno055Gyro::save_calibration_profile`]).
    pub calibration_file: Option<PathBuf>,
    /// Start-up bias estimation.
    pub bias: BiasConfig,
}

impl Default for Bno055Config {
    fn default() -> Self {
        Bno055Config {
            bus: PathBuf::from("/dev/i2c-1"),
            address: BNO055_ADDRESS_LOW,
            inverted: false,
            sample_period_us: 10_000,
            calibration_file: None,
            bias: BiasConfig::default(),
        }
    }
}

/// Limits of the start-up bias estimate. The BNO055's gyro noise is about
/// 0.014 °/s/√Hz (≈0.1 °/s RMS over its bandwidth) and its register step is
/// 1/16 °/s; its zero-rate offset is about ±1 °/s. A robot being pushed or
/// bumped shows several °/s.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BiasConfig {
    /// Samples averaged (200 at 100 Hz: 2 s standing still).
    pub samples: u32,
    /// Largest standard deviation of the samples, rad/s (0.5 °/s).
    pub max_sd: f32,
    /// Largest distance of any sample from the mean, rad/s (2 °/s).
    pub max_deviation: f32,
    /// Largest believable bias, rad/s (5 °/s): more means the robot turned
    /// steadily while "standing still".
    pub max_bias: f32,
}

impl Default for BiasConfig {
    fn default() -> Self {
        BiasConfig {
            samples: 200,
            max_sd: 0.5_f32.to_radians(),
            max_deviation: 2.0_f32.to_radians(),
            max_bias: 5.0_f32.to_radians(),
        }
    }
}

/// A bias estimate that passed the checks.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct GyroBias {
    /// Mean yaw rate standing still, rad/s (robot frame, sign applied).
    pub bias: f32,
    /// Standard deviation of the samples, rad/s.
    pub sd: f32,
    /// Samples averaged.
    pub samples: u32,
}

/// Why a bias estimate was refused.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum BiasError {
    /// Fewer samples than configured.
    TooFewSamples {
        /// Samples seen.
        got: u32,
        /// Samples needed.
        needed: u32,
    },
    /// The samples spread too much: the robot moved.
    Moving {
        /// Standard deviation, rad/s.
        sd: f32,
        /// Largest distance from the mean, rad/s.
        deviation: f32,
    },
    /// The mean is beyond any plausible zero-rate offset.
    Implausible {
        /// The mean, rad/s.
        bias: f32,
    },
    /// A sample was NaN or infinite.
    NonFinite,
}

impl fmt::Display for BiasError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            BiasError::TooFewSamples { got, needed } => {
                write!(f, "only {got} of {needed} gyro samples for the bias estimate")
            }
            BiasError::Moving { sd, deviation } => write!(
                f,
                "the robot moved during gyro bias estimation (spread {:.2} °/s, peak {:.2} °/s): keep it still at start-up",
                sd.to_degrees(),
                deviation.to_degrees()
            ),
            BiasError::Implausible { bias } => write!(
                f,
                "gyro bias {:.2} °/s is implausible: the robot was turning at start-up",
                bias.to_degrees()
            ),
            BiasError::NonFinite => f.write_str("a gyro sample was not finite"),
        }
    }
}

impl std::error::Error for BiasError {}

/// Averages yaw-rate samples taken standing still and checks that they show
/// no motion. Pure: feed it rates, ask for the result.
#[derive(Clone, Debug)]
pub struct BiasEstimator {
    config: BiasConfig,
    n: u32,
    sum: f64,
    sum_sq: f64,
    min: f32,
    max: f32,
    non_finite: bool,
}

impl BiasEstimator {
    /// An empty estimator.
    pub fn new(config: BiasConfig) -> Self {
        BiasEstimator {
            config,
            n: 0,
            sum: 0.0,
            sum_sq: 0.0,
            min: f32::INFINITY,
            max: f32::NEG_INFINITY,
            non_finite: false,
        }
    }

    /// Adds a yaw rate, rad/s.
    pub fn push(&mut self, rate: f32) {
        if !rate.is_finite() {
            self.non_finite = true;
            return;
        }
        self.n = self.n.saturating_add(1);
        self.sum += f64::from(rate);
        self.sum_sq += f64::from(rate) * f64::from(rate);
        self.min = self.min.min(rate);
        self.max = self.max.max(rate);
    }

    /// True once the configured number of samples is in.
    pub fn is_complete(&self) -> bool {
        self.n >= self.config.samples
    }

    /// The estimate, or why it is refused.
    pub fn finish(&self) -> Result<GyroBias, BiasError> {
        if self.non_finite {
            return Err(BiasError::NonFinite);
        }
        let needed = self.config.samples.max(1);
        if self.n < needed {
            return Err(BiasError::TooFewSamples {
                got: self.n,
                needed,
            });
        }
        let n = f64::from(self.n);
        let mean = self.sum / n;
        let variance = (self.sum_sq / n - mean * mean).max(0.0);
        let mean = mean as f32;
        let sd = variance.sqrt() as f32;
        let deviation = (self.max - mean).max(mean - self.min);
        if !(sd <= self.config.max_sd && deviation <= self.config.max_deviation) {
            return Err(BiasError::Moving { sd, deviation });
        }
        if mean.abs() > self.config.max_bias {
            return Err(BiasError::Implausible { bias: mean });
        }
        Ok(GyroBias {
            bias: mean,
            sd,
            samples: self.n,
        })
    }
}

/// Raw gyro z register → bias-corrected yaw rate in the robot frame. Pure.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct YawRateConversion {
    /// Negate the chip's z rate (board mounted upside down).
    pub inverted: bool,
    /// Subtracted after the sign, rad/s.
    pub bias: f32,
}

impl YawRateConversion {
    /// The chip's z rate in rad/s for a raw register value (1/16 °/s per LSB).
    pub fn raw_to_rad_s(raw: i16) -> f32 {
        (f32::from(raw) / GYRO_LSB_PER_DEG_S).to_radians()
    }

    /// Yaw rate in the robot frame (counter-clockwise positive), rad/s, before
    /// bias correction.
    pub fn uncorrected(&self, raw: i16) -> f32 {
        let rate = Self::raw_to_rad_s(raw);
        if self.inverted {
            -rate
        } else {
            rate
        }
    }

    /// Bias-corrected yaw rate, rad/s, counter-clockwise positive.
    pub fn yaw_rate(&self, raw: i16) -> f32 {
        self.uncorrected(raw) - self.bias
    }
}

/// A calibration profile file could not be used.
#[derive(Debug)]
pub enum CalibrationFileError {
    /// Reading or writing failed.
    Io {
        /// The file.
        path: PathBuf,
        /// The operating system's error.
        source: std::io::Error,
    },
    /// The file does not hold a profile.
    Malformed {
        /// The file.
        path: PathBuf,
        /// What is wrong.
        reason: String,
    },
}

impl fmt::Display for CalibrationFileError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            CalibrationFileError::Io { path, source } => {
                write!(f, "BNO055 calibration file {}: {source}", path.display())
            }
            CalibrationFileError::Malformed { path, reason } => write!(
                f,
                "BNO055 calibration file {} is malformed: {reason}",
                path.display()
            ),
        }
    }
}

impl std::error::Error for CalibrationFileError {}

/// A calibration profile as file text: a comment line, then the 22 register
/// bytes (0x55..=0x6A: accelerometer, magnetometer and gyro offsets, radii)
/// in hex.
pub fn format_calibration(profile: &BNO055Calibration) -> String {
    let bytes: Vec<String> = profile
        .as_bytes()
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect();
    format!(
        "# BNO055 calibration profile, registers 0x55..0x6A\n{}\n",
        bytes.join(" ")
    )
}

/// Parses [`format_calibration`]'s text (`#` lines are comments; 22 hex bytes
/// separated by white space). The error is the reason, without a file name.
pub fn parse_calibration(text: &str) -> Result<BNO055Calibration, String> {
    let mut bytes = [0u8; CALIBRATION_SIZE];
    let mut n = 0usize;
    for word in text
        .lines()
        .filter(|l| !l.trim_start().starts_with('#'))
        .flat_map(str::split_whitespace)
    {
        let byte =
            u8::from_str_radix(word, 16).map_err(|_| format!("`{word}` is not a hex byte"))?;
        let slot = bytes
            .get_mut(n)
            .ok_or_else(|| format!("more than {CALIBRATION_SIZE} bytes"))?;
        *slot = byte;
        n += 1;
    }
    if n != CALIBRATION_SIZE {
        return Err(format!("{n} bytes instead of {CALIBRATION_SIZE}"));
    }
    Ok(BNO055Calibration::from_buf(&bytes))
}

/// Reads a profile file.
pub fn load_calibration(path: &Path) -> Result<BNO055Calibration, CalibrationFileError> {
    let text = std::fs::read_to_string(path).map_err(|source| CalibrationFileError::Io {
        path: path.to_path_buf(),
        source,
    })?;
    parse_calibration(&text).map_err(|reason| CalibrationFileError::Malformed {
        path: path.to_path_buf(),
        reason,
    })
}

/// Writes a profile file.
pub fn save_calibration(
    path: &Path,
    profile: &BNO055Calibration,
) -> Result<(), CalibrationFileError> {
    std::fs::write(path, format_calibration(profile)).map_err(|source| CalibrationFileError::Io {
        path: path.to_path_buf(),
        source,
    })
}

/// A BNO055 failure, generic over the bus error `E`.
#[derive(Debug)]
#[non_exhaustive]
pub enum Bno055Error<E> {
    /// The I2C bus device could not be opened.
    Open {
        /// The bus device.
        path: PathBuf,
        /// Why.
        source: linux_embedded_hal::i2cdev::linux::LinuxI2CError,
    },
    /// The address is neither 0x28 nor 0x29.
    BadAddress(u8),
    /// An I2C transfer failed.
    I2c(E),
    /// The chip at the address is not a BNO055.
    InvalidChipId(u8),
    /// The chip is in a mode without the gyro.
    InvalidMode,
    /// The start-up bias estimate was refused.
    Bias(BiasError),
    /// The calibration profile file could not be used.
    CalibrationFile(CalibrationFileError),
}

impl<E: fmt::Debug> fmt::Display for Bno055Error<E> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Bno055Error::Open { path, source } => {
                write!(f, "cannot open I2C bus {}: {source}", path.display())
            }
            Bno055Error::BadAddress(a) => {
                write!(f, "BNO055 address {a:#04x} is neither 0x28 nor 0x29")
            }
            Bno055Error::I2c(e) => write!(f, "BNO055 I2C transfer failed: {e:?}"),
            Bno055Error::InvalidChipId(id) => {
                write!(f, "the chip answers with id {id:#04x}, not a BNO055 (0xa0)")
            }
            Bno055Error::InvalidMode => f.write_str("the BNO055 is not in a gyro mode"),
            Bno055Error::Bias(e) => write!(f, "{e}"),
            Bno055Error::CalibrationFile(e) => write!(f, "{e}"),
        }
    }
}

impl<E: fmt::Debug> std::error::Error for Bno055Error<E> {}

impl<E: I2cError> row_hal::Error for Bno055Error<E> {
    fn kind(&self) -> ErrorKind {
        match self {
            Bno055Error::Open { .. } => ErrorKind::Disconnected,
            Bno055Error::I2c(e) => match e.kind() {
                I2cErrorKind::NoAcknowledge(_) => ErrorKind::Disconnected,
                I2cErrorKind::Bus | I2cErrorKind::ArbitrationLoss | I2cErrorKind::Overrun => {
                    ErrorKind::Corrupt
                }
                _ => ErrorKind::Other,
            },
            Bno055Error::InvalidChipId(_) | Bno055Error::InvalidMode => ErrorKind::DeviceFault,
            _ => ErrorKind::Other,
        }
    }
}

impl<E> From<bno055::Error<E>> for Bno055Error<E> {
    fn from(e: bno055::Error<E>) -> Self {
        match e {
            bno055::Error::I2c(e) => Bno055Error::I2c(e),
            bno055::Error::InvalidChipId(id) => Bno055Error::InvalidChipId(id),
            // Only produced by accelerometer configuration, which this driver
            // never touches.
            bno055::Error::InvalidMode | bno055::Error::AccConfig(_) => Bno055Error::InvalidMode,
        }
    }
}

/// The BNO055 as a yaw-rate gyro.
pub struct Bno055Gyro<I, C> {
    imu: Bno055<I>,
    clock: C,
    conversion: YawRateConversion,
    config: Bno055Config,
    bias: GyroBias,
    calibration_loaded: bool,
    last_read: Option<Instant>,
}

impl<C: Clock> Bno055Gyro<I2cdev, C> {
    /// Opens `config.bus` and runs [`start`](Self::start) on it with a
    /// sleeping delay.
    pub fn open(
        config: &Bno055Config,
        clock: C,
    ) -> Result<Self, Bno055Error<linux_embedded_hal::I2CError>> {
        let i2c = I2cdev::new(&config.bus).map_err(|source| Bno055Error::Open {
            path: config.bus.clone(),
            source,
        })?;
        Self::start(i2c, config, clock, &mut linux_embedded_hal::Delay)
    }
}

impl<I, E, C> Bno055Gyro<I, C>
where
    I: I2c<Error = E>,
    C: Clock,
{
    /// The driver on `i2c`, touching nothing yet (use [`start`](Self::start)
    /// unless you sequence the steps yourself).
    pub fn new(i2c: I, config: &Bno055Config, clock: C) -> Result<Self, Bno055Error<E>> {
        let imu = match config.address {
            BNO055_ADDRESS_HIGH => Bno055::new(i2c),
            BNO055_ADDRESS_LOW => Bno055::new(i2c).with_alternative_address(),
            other => return Err(Bno055Error::BadAddress(other)),
        };
        Ok(Bno055Gyro {
            imu,
            clock,
            conversion: YawRateConversion {
                inverted: config.inverted,
                bias: 0.0,
            },
            config: config.clone(),
            bias: GyroBias::default(),
            calibration_loaded: false,
            last_read: None,
        })
    }

    /// Resets the chip, loads the calibration profile if its file exists,
    /// enters IMU mode and estimates the gyro bias. The robot must stand still
    /// for `bias.samples × sample_period_us` (2 s by default).
    pub fn start(
        i2c: I,
        config: &Bno055Config,
        clock: C,
        delay: &mut impl DelayNs,
    ) -> Result<Self, Bno055Error<E>> {
        let mut gyro = Self::new(i2c, config, clock)?;
        gyro.imu.init(delay)?;
        if let Some(path) = config.calibration_file.as_deref() {
            if path.exists() {
                let profile = load_calibration(path).map_err(Bno055Error::CalibrationFile)?;
                gyro.imu.set_calibration_profile(profile, delay)?;
                gyro.calibration_loaded = true;
            }
        }
        gyro.imu.set_mode(BNO055OperationMode::IMU, delay)?;
        gyro.estimate_bias(delay)?;
        Ok(gyro)
    }

    /// Reads `bias.samples` samples one sample period apart and, if they show
    /// no motion, uses their mean as the bias from now on.
    pub fn estimate_bias(&mut self, delay: &mut impl DelayNs) -> Result<GyroBias, Bno055Error<E>> {
        let uncorrected = YawRateConversion {
            bias: 0.0,
            ..self.conversion
        };
        let mut estimator = BiasEstimator::new(self.config.bias);
        let period_us = u32::try_from(self.config.sample_period_us).unwrap_or(u32::MAX);
        while !estimator.is_complete() {
            let raw = self.read_raw_z()?;
            estimator.push(uncorrected.uncorrected(raw));
            delay.delay_us(period_us);
        }
        let bias = estimator.finish().map_err(Bno055Error::Bias)?;
        self.bias = bias;
        self.conversion.bias = bias.bias;
        Ok(bias)
    }

    /// The raw gyro z register (1/16 °/s per LSB, chip frame).
    pub fn read_raw_z(&mut self) -> Result<i16, Bno055Error<E>> {
        Ok(self.imu.gyro_data_fixed()?.z)
    }

    /// The bias in use.
    pub fn bias(&self) -> GyroBias {
        self.bias
    }

    /// The raw-to-yaw-rate conversion in use.
    pub fn conversion(&self) -> YawRateConversion {
        self.conversion
    }

    /// True if a calibration profile was loaded at start-up.
    pub fn calibration_loaded(&self) -> bool {
        self.calibration_loaded
    }

    /// The chip's own calibration status (0..=3 per sensor; 3 is calibrated).
    pub fn calibration_status(&mut self) -> Result<BNO055CalibrationStatus, Bno055Error<E>> {
        Ok(self.imu.get_calibration_status()?)
    }

    /// Reads the chip's calibration profile (briefly leaving IMU mode).
    pub fn calibration_profile(
        &mut self,
        delay: &mut impl DelayNs,
    ) -> Result<BNO055Calibration, Bno055Error<E>> {
        Ok(self.imu.calibration_profile(delay)?)
    }

    /// Writes a calibration profile to the chip (briefly leaving IMU mode).
    pub fn set_calibration_profile(
        &mut self,
        profile: BNO055Calibration,
        delay: &mut impl DelayNs,
    ) -> Result<(), Bno055Error<E>> {
        Ok(self.imu.set_calibration_profile(profile, delay)?)
    }

    /// Reads the chip's profile and writes it to `path` (or the configured
    /// file), for the next start-up. Do it once the chip reports itself
    /// calibrated ([`calibration_status`](Self::calibration_status)).
    pub fn save_calibration_profile(
        &mut self,
        path: Option<&Path>,
        delay: &mut impl DelayNs,
    ) -> Result<PathBuf, Bno055Error<E>> {
        let path = match path.or(self.config.calibration_file.as_deref()) {
            Some(p) => p.to_path_buf(),
            None => {
                return Err(Bno055Error::CalibrationFile(
                    CalibrationFileError::Malformed {
                        path: PathBuf::new(),
                        reason: "no calibration file configured".into(),
                    },
                ))
            }
        };
        let profile = self.calibration_profile(delay)?;
        save_calibration(&path, &profile).map_err(Bno055Error::CalibrationFile)?;
        Ok(path)
    }

    /// The driver and the bus back.
    pub fn release(self) -> I {
        self.imu.destroy()
    }
}

impl<I: I2c<Error = E>, E: I2cError, C> ErrorType for Bno055Gyro<I, C> {
    type Error = Bno055Error<E>;
}

impl<I, E, C> Gyro for Bno055Gyro<I, C>
where
    I: I2c<Error = E>,
    E: I2cError,
    C: Clock,
{
    fn poll_yaw_rate(&mut self) -> Result<Option<Sample>, Self::Error> {
        let now = self.clock.now();
        if let Some(last) = self.last_read {
            // A clock that went backwards reads anyway rather than going silent.
            if now
                .micros_since(last)
                .is_some_and(|age| age < self.config.sample_period_us)
            {
                return Ok(None);
            }
        }
        self.last_read = Some(now);
        let raw = self.read_raw_z()?;
        Ok(Some(Sample {
            stamp: now,
            value: self.conversion.yaw_rate(raw),
        }))
    }
}

impl<I, C> fmt::Debug for Bno055Gyro<I, C> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("Bno055Gyro")
            .field("config", &self.config)
            .field("bias", &self.bias)
            .field("calibration_loaded", &self.calibration_loaded)
            .finish_non_exhaustive()
    }
}
