//! The TOML schema of `row-follow drive --config FILE`, as written: every
//! table refuses unknown keys, and every key with a default is optional.
//! The follower's tables are row-core's own config structs (their defaults
//! and their checks); the device tables are resolved and checked by
//! [`super::drive`], whose types use other units (microseconds, paths).

use std::fmt;
use std::marker::PhantomData;
use std::path::PathBuf;

use row_core::{
    EkfConfig, FollowerConfig, PidConfig, RowEndConfig, RowFinderConfig, VectorFieldConfig,
};
use serde::de::{self, Deserializer, MapAccess, Visitor};
use serde::Deserialize;

/// A device table, or the string `"none"` for a robot without that device.
#[derive(Clone, Debug, PartialEq)]
pub enum Device<T> {
    /// `key = "none"`.
    None,
    /// `[key]` table.
    Some(T),
}

impl<'de, T: Deserialize<'de>> Deserialize<'de> for Device<T> {
    fn deserialize<D: Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        struct DeviceVisitor<T>(PhantomData<T>);
        impl<'de, T: Deserialize<'de>> Visitor<'de> for DeviceVisitor<T> {
            type Value = Device<T>;
            fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
                f.write_str("a table or the string \"none\"")
            }
            fn visit_str<E: de::Error>(self, s: &str) -> Result<Self::Value, E> {
                if s == "none" {
                    Ok(Device::None)
                } else {
                    Err(E::invalid_value(de::Unexpected::Str(s), &self))
                }
            }
            fn visit_map<A: MapAccess<'de>>(self, map: A) -> Result<Self::Value, A::Error> {
                T::deserialize(de::value::MapAccessDeserializer::new(map)).map(Device::Some)
            }
        }
        deserializer.deserialize_any(DeviceVisitor(PhantomData))
    }
}

/// The whole file.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawDriveConfig {
    /// `pl` or `pl-ekf` (default `pl-ekf`).
    pub pipeline: Option<String>,
    /// Forward speed, m/s.
    #[serde(default = "default_speed")]
    pub speed: f32,
    /// Seconds between info lines.
    #[serde(default = "default_info_interval")]
    pub info_interval: f32,
    /// The LiDAR.
    pub lidar: RawLidar,
    /// The BNO055, or `"none"`.
    pub imu: Device<RawImu>,
    /// The hall encoders, or `"none"`.
    pub encoders: Device<RawEncoders>,
    /// The motor outputs.
    pub motors: RawMotors,
    /// Robot geometry.
    #[serde(default)]
    pub geometry: RawGeometry,
    /// Row finder; `box_half_width` follows `lane_width` unless given (see
    /// [`super::parse`]).
    #[serde(default)]
    pub finder: RowFinderConfig,
    /// EKF noise.
    #[serde(default)]
    pub ekf: EkfConfig,
    /// Guidance vector field.
    #[serde(default)]
    pub guidance: VectorFieldConfig,
    /// Heading PID.
    #[serde(default)]
    pub pid: PidConfig,
    /// Motion integration between samples.
    #[serde(default)]
    pub prediction: RawPrediction,
    /// Safety timeouts.
    #[serde(default)]
    pub timeouts: RawTimeouts,
    /// Whole-field mode: without this table `drive` follows one lane.
    pub field: Option<RawField>,
    /// The live view (`--live`).
    #[serde(default)]
    pub live: RawLive,
}

/// `[live]`: the live view served with `--live`.
#[derive(Clone, Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawLive {
    /// Most clients connected at once.
    pub clients: Option<i64>,
}

/// `[field]`: drive a whole field, lane after lane. Every key is optional;
/// the defaults are row-core's `FieldConfig` defaults.
#[derive(Clone, Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawField {
    /// Lanes to drive in all, the first included (0: one per pattern step
    /// plus one).
    pub lanes: Option<u16>,
    /// Turns after each lane (`"1L"`, `"2R"`); absent or empty: a serpentine.
    pub pattern: Option<Vec<String>>,
    /// Side of a serpentine's first turn: `left` or `right`.
    pub first_turn: Option<String>,
    /// Depth of the headland past the row ends, m.
    pub headland: Option<f32>,
    /// Forward speed in the headland, m/s.
    pub turn_speed: Option<f32>,
    /// Largest arc radius of a turn, m.
    pub max_turn_radius: Option<f32>,
    /// Largest yaw rate in the headland, rad/s.
    pub max_yaw_rate: Option<f32>,
    /// Robot length, m.
    pub robot_length: Option<f32>,
    /// Robot width, m.
    pub robot_width: Option<f32>,
    /// Body centre to LiDAR, forward, m.
    pub lidar_ahead: Option<f32>,
    /// Room kept from the row ends and the headland's edge, m.
    pub clearance: Option<f32>,
    /// Travel in a lane before its end may be found, m.
    pub min_row_travel: Option<f32>,
    /// Scans with both rows valid that hand a new lane to the follower.
    pub entry_scans: Option<u32>,
    /// The follower takes over at the latest this far into a lane, m.
    pub entry_depth: Option<f32>,
    /// Longest headland phase, s.
    pub phase_timeout: Option<f32>,
    /// Farthest the robot backs up to a turn's start after a row end found
    /// late, m (0: never reverses).
    pub max_back_up: Option<f32>,
    /// End-of-row detection: row-core's own struct, its defaults and its
    /// keys.
    pub row_end: Option<RowEndConfig>,
}

/// `[lidar]`.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawLidar {
    /// IP address of the sensor or emulator.
    pub address: Option<String>,
    /// TCP port.
    pub port: Option<u16>,
    /// Scan rate, Hz.
    pub rate: Option<f32>,
    /// Connect timeout, s.
    pub connect_timeout: Option<f32>,
}

/// `[imu]`.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawImu {
    /// I2C bus device.
    pub bus: Option<PathBuf>,
    /// 0x28 or 0x29.
    pub address: Option<u8>,
    /// Board mounted upside down.
    pub inverted: Option<bool>,
    /// Shortest interval between reads, s.
    pub sample_period: Option<f32>,
    /// Calibration profile file.
    pub calibration_file: Option<PathBuf>,
    /// Samples averaged for the bias.
    pub bias_samples: Option<u32>,
    /// Largest sd of the bias samples, rad/s.
    pub bias_max_sd: Option<f32>,
    /// Largest distance of a bias sample from the mean, rad/s.
    pub bias_max_deviation: Option<f32>,
    /// Largest plausible bias, rad/s.
    pub bias_max: Option<f32>,
}

/// `[encoders]`.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawEncoders {
    /// GPIO character device.
    pub chip: Option<PathBuf>,
    /// Left wheels' line offsets.
    pub left_lines: Option<Vec<u32>>,
    /// Right wheels' line offsets.
    pub right_lines: Option<Vec<u32>>,
    /// `rising`, `falling` or `both`.
    pub edge: Option<String>,
    /// Enable the pull-up.
    pub pull_up: Option<bool>,
    /// Kernel debounce, s.
    pub debounce: Option<f32>,
    /// Ticks closer than this are bounces, s.
    pub min_interval: Option<f32>,
    /// No tick for this long → 0 m/s, s.
    pub timeout: Option<f32>,
    /// Ticks averaged.
    pub window: Option<usize>,
    /// Interval between samples, s.
    pub sample_period: Option<f32>,
}

/// `[motors]`.
#[derive(Clone, Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawMotors {
    /// Sysfs PWM root.
    pub root: Option<PathBuf>,
    /// `pwmchipN`.
    pub chip: Option<u32>,
    /// Left channel.
    pub left_channel: Option<u32>,
    /// Right channel.
    pub right_channel: Option<u32>,
    /// Left motor mounted mirrored.
    pub left_reversed: Option<bool>,
    /// Right motor mounted mirrored.
    pub right_reversed: Option<bool>,
    /// Frame period, µs.
    pub period_us: Option<f32>,
    /// Neutral pulse, µs.
    pub neutral_us: Option<f32>,
    /// Pulse change from neutral to full speed, µs.
    pub full_scale_us: Option<f32>,
    /// Shortest pulse, µs.
    pub min_us: Option<f32>,
    /// Longest pulse, µs.
    pub max_us: Option<f32>,
    /// Wheel speed at full scale, m/s.
    pub full_speed: Option<f32>,
    /// Seconds to wait for an exported channel.
    pub export_timeout: Option<f32>,
}

/// `[geometry]`.
#[derive(Clone, Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawGeometry {
    /// Between wheel centres, m.
    pub track_width: Option<f32>,
    /// Effective / geometric track width on soil.
    pub track_width_factor: Option<f32>,
    /// Fastest wheel speed, m/s.
    pub max_wheel_speed: Option<f32>,
    /// Wheel radius, m.
    pub wheel_radius: Option<f32>,
    /// Encoder ticks per wheel revolution.
    pub ticks_per_rev: Option<u32>,
}

/// `[prediction]`: how the follower integrates motion between samples.
#[derive(Clone, Debug, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct RawPrediction {
    /// Longest single prediction step, s.
    pub max_step: f32,
    /// Longest interval integrated, s.
    pub max_motion_gap: f32,
}

impl Default for RawPrediction {
    fn default() -> Self {
        let d = FollowerConfig::default();
        RawPrediction {
            max_step: d.max_prediction_step,
            max_motion_gap: d.max_motion_gap,
        }
    }
}

fn default_speed() -> f32 {
    FollowerConfig::default().speed
}

fn default_info_interval() -> f32 {
    1.0
}

/// `[timeouts]`, seconds.
#[derive(Clone, Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawTimeouts {
    /// Newest scan older than this → stop.
    pub scan: Option<f32>,
    /// A scan whose data were older than this when it arrived → stop.
    pub scan_age: Option<f32>,
    /// New scans arriving at less than this fraction of `lidar.rate` → stop
    /// (0: never).
    pub min_scan_rate: Option<f32>,
    /// Gyro or encoders silent this long → stop.
    pub motion: Option<f32>,
    /// No valid row this long → stop.
    pub row_loss: Option<f32>,
    /// In the headland (a field turn) this long → stop until restarted.
    pub headland: Option<f32>,
}
