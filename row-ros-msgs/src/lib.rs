//! # row-ros-msgs
//!
//! The ROS 2 messages rowfollow exchanges over DDS (the `row-ros2` node and
//! simulated world) and records to MCAP (the `row-linux` recorder), as serde
//! structs in the exact field order of their `.msg` definitions. CDR is the
//! fields in order with no type information, so a field out of place is
//! caught only by a peer of another implementation, which the tests run.
//!
//! This crate has no DDS: the robot's binary records these messages without
//! linking a DDS stack.
//!
//! Each type knows its ROS name ([`RosType`]); the DDS type name is derived
//! from it (`sensor_msgs::msg::dds_::LaserScan_`). Units: seconds and
//! nanoseconds for times, metres, radians, m/s and rad/s elsewhere.

use row_core::Instant;
use serde::{Deserialize, Serialize};
use serde_big_array::BigArray;

/// A message type with its ROS 2 package and name.
pub trait RosType {
    /// The package, e.g. `sensor_msgs`.
    const PACKAGE: &'static str;
    /// The type in the package, e.g. `LaserScan`.
    const NAME: &'static str;
}

macro_rules! ros_type {
    ($t:ty, $pkg:literal, $name:literal) => {
        impl RosType for $t {
            const PACKAGE: &'static str = $pkg;
            const NAME: &'static str = $name;
        }
    };
}

/// The DDS type name of `T` (`pkg::msg::dds_::Name_`).
pub fn dds_type_name<T: RosType>() -> String {
    format!("{}::msg::dds_::{}_", T::PACKAGE, T::NAME)
}

/// `builtin_interfaces/msg/Time`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct Time {
    /// Seconds.
    pub sec: i32,
    /// Nanoseconds, `0..1_000_000_000`.
    pub nanosec: u32,
}

impl Time {
    /// The time of an [`Instant`] (microseconds since the clock's epoch);
    /// saturates past `i32::MAX` seconds.
    pub fn from_instant(t: Instant) -> Self {
        let us = t.as_micros();
        Time {
            sec: i32::try_from(us / 1_000_000).unwrap_or(i32::MAX),
            nanosec: (us % 1_000_000) as u32 * 1000,
        }
    }

    /// The [`Instant`] of this time (whole microseconds); `None` for a
    /// negative time or nanoseconds out of range.
    pub fn to_instant(self) -> Option<Instant> {
        let sec = u64::try_from(self.sec).ok()?;
        if self.nanosec >= 1_000_000_000 {
            return None;
        }
        Some(Instant::from_micros(
            sec * 1_000_000 + u64::from(self.nanosec / 1000),
        ))
    }

    /// Nanoseconds since the epoch (0 for negative times).
    pub fn as_nanos(self) -> u64 {
        u64::try_from(self.sec).unwrap_or(0) * 1_000_000_000 + u64::from(self.nanosec)
    }
}

/// `std_msgs/msg/Header`.
#[derive(Clone, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct Header {
    /// When the data were measured.
    pub stamp: Time,
    /// The frame they are expressed in.
    pub frame_id: String,
}

impl Header {
    /// A header at `stamp` in `frame_id`.
    pub fn new(stamp: Instant, frame_id: &str) -> Self {
        Header {
            stamp: Time::from_instant(stamp),
            frame_id: frame_id.to_owned(),
        }
    }
}

/// `sensor_msgs/msg/LaserScan` (angles in radians, ranges in metres; +inf
/// no return, −inf too close, NaN an invalid measurement).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct LaserScan {
    /// Stamp of the first beam and the sensor's frame.
    pub header: Header,
    /// Angle of the first beam, rad.
    pub angle_min: f32,
    /// Angle of the last beam, rad.
    pub angle_max: f32,
    /// Angle between beams, rad.
    pub angle_increment: f32,
    /// Time between beams, s.
    pub time_increment: f32,
    /// Time between scans, s.
    pub scan_time: f32,
    /// Shortest valid range, m.
    pub range_min: f32,
    /// Longest valid range, m.
    pub range_max: f32,
    /// Ranges, m.
    pub ranges: Vec<f32>,
    /// Intensities (device units; may be empty).
    pub intensities: Vec<f32>,
}
ros_type!(LaserScan, "sensor_msgs", "LaserScan");

/// `geometry_msgs/msg/Vector3`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Vector3 {
    /// x.
    pub x: f64,
    /// y.
    pub y: f64,
    /// z.
    pub z: f64,
}

/// `geometry_msgs/msg/Quaternion`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Quaternion {
    /// x.
    pub x: f64,
    /// y.
    pub y: f64,
    /// z.
    pub z: f64,
    /// w.
    pub w: f64,
}

impl Default for Quaternion {
    fn default() -> Self {
        Quaternion::IDENTITY
    }
}

impl Quaternion {
    /// No rotation.
    pub const IDENTITY: Quaternion = Quaternion {
        x: 0.0,
        y: 0.0,
        z: 0.0,
        w: 1.0,
    };

    /// A rotation by `yaw` (rad) about z.
    pub fn from_yaw(yaw: f64) -> Self {
        Quaternion {
            x: 0.0,
            y: 0.0,
            z: (0.5 * yaw).sin(),
            w: (0.5 * yaw).cos(),
        }
    }
}

/// `sensor_msgs/msg/Imu` (rad/s for angular velocity, REP 145: in the IMU's
/// frame, z up).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Imu {
    /// Stamp and frame.
    pub header: Header,
    /// Orientation.
    pub orientation: Quaternion,
    /// Row-major 3×3 covariance; element 0 = -1: no orientation.
    pub orientation_covariance: [f64; 9],
    /// Angular velocity, rad/s.
    pub angular_velocity: Vector3,
    /// Its covariance.
    pub angular_velocity_covariance: [f64; 9],
    /// Linear acceleration, m/s².
    pub linear_acceleration: Vector3,
    /// Its covariance.
    pub linear_acceleration_covariance: [f64; 9],
}
ros_type!(Imu, "sensor_msgs", "Imu");

/// `geometry_msgs/msg/Point`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Point {
    /// x, m.
    pub x: f64,
    /// y, m.
    pub y: f64,
    /// z, m.
    pub z: f64,
}

/// `geometry_msgs/msg/Pose`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Pose {
    /// Position, m.
    pub position: Point,
    /// Orientation.
    pub orientation: Quaternion,
}

/// `geometry_msgs/msg/PoseWithCovariance`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct PoseWithCovariance {
    /// The pose.
    pub pose: Pose,
    /// Row-major 6×6 covariance (x, y, z, rotations about x, y, z).
    #[serde(with = "BigArray")]
    pub covariance: [f64; 36],
}

impl Default for PoseWithCovariance {
    fn default() -> Self {
        PoseWithCovariance {
            pose: Pose::default(),
            covariance: [0.0; 36],
        }
    }
}

/// `geometry_msgs/msg/Twist` (m/s, rad/s).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Twist {
    /// Linear velocity, m/s (x forward).
    pub linear: Vector3,
    /// Angular velocity, rad/s (z: turning left positive).
    pub angular: Vector3,
}
ros_type!(Twist, "geometry_msgs", "Twist");

impl Twist {
    /// Forward speed `v` (m/s) and yaw rate `w` (rad/s).
    pub fn planar(v: f64, w: f64) -> Self {
        Twist {
            linear: Vector3 {
                x: v,
                ..Vector3::default()
            },
            angular: Vector3 {
                z: w,
                ..Vector3::default()
            },
        }
    }
}

/// `geometry_msgs/msg/TwistStamped`.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct TwistStamped {
    /// Stamp and frame.
    pub header: Header,
    /// The twist.
    pub twist: Twist,
}
ros_type!(TwistStamped, "geometry_msgs", "TwistStamped");

/// `geometry_msgs/msg/TwistWithCovariance`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct TwistWithCovariance {
    /// The twist.
    pub twist: Twist,
    /// Row-major 6×6 covariance.
    #[serde(with = "BigArray")]
    pub covariance: [f64; 36],
}

impl Default for TwistWithCovariance {
    fn default() -> Self {
        TwistWithCovariance {
            twist: Twist::default(),
            covariance: [0.0; 36],
        }
    }
}

/// `nav_msgs/msg/Odometry` (the node reads `twist.twist.linear.x`, m/s).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Odometry {
    /// Stamp and the pose's frame.
    pub header: Header,
    /// The twist's frame.
    pub child_frame_id: String,
    /// Pose.
    pub pose: PoseWithCovariance,
    /// Velocity, in `child_frame_id`.
    pub twist: TwistWithCovariance,
}
ros_type!(Odometry, "nav_msgs", "Odometry");

/// `rosgraph_msgs/msg/Clock`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct Clock {
    /// The simulated time.
    pub clock: Time,
}
ros_type!(Clock, "rosgraph_msgs", "Clock");

/// `geometry_msgs/msg/Transform`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Transform {
    /// Translation, m.
    pub translation: Vector3,
    /// Rotation.
    pub rotation: Quaternion,
}

/// `geometry_msgs/msg/TransformStamped`.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct TransformStamped {
    /// Stamp and parent frame.
    pub header: Header,
    /// Child frame.
    pub child_frame_id: String,
    /// The child frame's pose in the parent's.
    pub transform: Transform,
}

/// `tf2_msgs/msg/TFMessage`.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct TfMessage {
    /// The transforms.
    pub transforms: Vec<TransformStamped>,
}
ros_type!(TfMessage, "tf2_msgs", "TFMessage");

/// `diagnostic_msgs/msg/KeyValue`.
#[derive(Clone, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct KeyValue {
    /// Key.
    pub key: String,
    /// Value.
    pub value: String,
}

/// `diagnostic_msgs/msg/DiagnosticStatus` levels.
pub mod level {
    /// OK.
    pub const OK: u8 = 0;
    /// Warning.
    pub const WARN: u8 = 1;
    /// Error.
    pub const ERROR: u8 = 2;
    /// Stale.
    pub const STALE: u8 = 3;
}

/// `diagnostic_msgs/msg/DiagnosticStatus`.
#[derive(Clone, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct DiagnosticStatus {
    /// One of [`level`].
    pub level: u8,
    /// What is reported on.
    pub name: String,
    /// Summary.
    pub message: String,
    /// Hardware identifier.
    pub hardware_id: String,
    /// Details.
    pub values: Vec<KeyValue>,
}

/// `diagnostic_msgs/msg/DiagnosticArray`.
#[derive(Clone, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct DiagnosticArray {
    /// Stamp.
    pub header: Header,
    /// Statuses.
    pub status: Vec<DiagnosticStatus>,
}
ros_type!(DiagnosticArray, "diagnostic_msgs", "DiagnosticArray");

/// `rowfollow_msgs/msg/RowEstimate`: the node's row estimate after a scan
/// (the definition ships in `rowfollow_msgs/msg/RowEstimate.msg`).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct RowEstimate {
    /// The scan's stamp and frame.
    pub header: Header,
    /// Distance to the left row line, m.
    pub d_left: f32,
    /// Distance to the right row line, m.
    pub d_right: f32,
    /// Heading to the rows, rad (nose toward the left row positive).
    pub heading: f32,
    /// Cross-track error `0.5 (d_right - d_left)`, m (left of centre positive).
    pub cte: f32,
    /// `d_left + d_right`, m.
    pub lane_width: f32,
    /// The row finder saw the left row in this scan.
    pub valid_left: bool,
    /// The row finder saw the right row in this scan.
    pub valid_right: bool,
    /// The guidance's reference heading, rad.
    pub reference_heading: f32,
    /// Commanded forward speed, m/s (0 when stopped).
    pub speed: f32,
    /// Commanded yaw rate, rad/s (0 when stopped).
    pub yaw_rate: f32,
    /// False while the safety rules hold the robot.
    pub driving: bool,
    /// Why it is stopped (empty while driving).
    pub stop_reason: String,
    /// Where in the field it is (`in row 1/2`, `turning 1R (across)`, …).
    pub state: String,
}
ros_type!(RowEstimate, "rowfollow_msgs", "RowEstimate");

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn dds_names_follow_the_ros_convention() {
        assert_eq!(
            dds_type_name::<LaserScan>(),
            "sensor_msgs::msg::dds_::LaserScan_"
        );
        assert_eq!(
            dds_type_name::<RowEstimate>(),
            "rowfollow_msgs::msg::dds_::RowEstimate_"
        );
    }

    #[test]
    fn times_round_trip_and_refuse_bad_values() {
        let t = Instant::from_micros(1_234_567_890);
        assert_eq!(Time::from_instant(t).to_instant(), Some(t));
        let t = Time::from_instant(Instant::from_micros(3_000_250));
        assert_eq!(
            t,
            Time {
                sec: 3,
                nanosec: 250_000
            }
        );
        assert_eq!(t.as_nanos(), 3_000_250_000);
        assert_eq!(
            Time {
                sec: -1,
                nanosec: 0
            }
            .to_instant(),
            None
        );
        assert_eq!(
            Time {
                sec: 1,
                nanosec: 1_000_000_000
            }
            .to_instant(),
            None
        );
    }
}
