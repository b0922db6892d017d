//! The standard ROS 2 message types rowfollow records and replays, as plain
//! structs with CDR encoding and decoding (field order and types exactly as in
//! their `.msg` definitions, see the `schemas` module).

use row_core::Instant;

use super::cdr::{CdrError, CdrReader, CdrWriter};
use super::schemas;

/// A ROS 2 message type that can be written to and read from CDR.
pub trait RosMessage: Sized {
    /// The full type name, e.g. `sensor_msgs/msg/LaserScan` (the MCAP schema name).
    const NAME: &'static str;
    /// The `ros2msg` schema text: the definition followed by its dependencies.
    const DEFINITION: &'static str;
    /// Writes the message's fields.
    fn encode_fields(&self, w: &mut CdrWriter<'_>);
    /// Reads the message's fields.
    fn decode_fields(r: &mut CdrReader<'_>) -> Result<Self, CdrError>;

    /// The message as one CDR payload (encapsulation header included), written
    /// into `out` (cleared first, so its capacity is reused).
    fn encode_into(&self, out: &mut Vec<u8>) {
        out.clear();
        let mut w = CdrWriter::new(out);
        self.encode_fields(&mut w);
    }

    /// Decodes one CDR payload.
    fn decode(payload: &[u8]) -> Result<Self, CdrError> {
        let mut r = CdrReader::new(payload)?;
        Self::decode_fields(&mut r)
    }
}

/// `builtin_interfaces/msg/Time`: seconds and nanoseconds.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Time {
    /// Whole seconds.
    pub sec: i32,
    /// Nanoseconds, `0..1_000_000_000`.
    pub nanosec: u32,
}

impl Time {
    /// The time of a row-core [`Instant`] (microseconds since its epoch).
    /// Saturates past year 2038 of a `sec` counted from 1970.
    pub fn from_instant(t: Instant) -> Self {
        let us = t.as_micros();
        Time {
            sec: i32::try_from(us / 1_000_000).unwrap_or(i32::MAX),
            nanosec: (us % 1_000_000) as u32 * 1000,
        }
    }

    /// The [`Instant`] of this time, truncated to whole microseconds; `None`
    /// for a negative time or nanoseconds out of range.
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

    pub(crate) fn encode(&self, w: &mut CdrWriter<'_>) {
        w.i32(self.sec);
        w.u32(self.nanosec);
    }

    pub(crate) fn decode(r: &mut CdrReader<'_>) -> Result<Self, CdrError> {
        Ok(Time {
            sec: r.i32()?,
            nanosec: r.u32()?,
        })
    }
}

/// `std_msgs/msg/Header`: time stamp and coordinate frame.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Header {
    /// When the data were measured.
    pub stamp: Time,
    /// The frame the data are expressed in.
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

    pub(crate) fn encode(&self, w: &mut CdrWriter<'_>) {
        self.stamp.encode(w);
        w.string(&self.frame_id);
    }

    pub(crate) fn decode(r: &mut CdrReader<'_>) -> Result<Self, CdrError> {
        Ok(Header {
            stamp: Time::decode(r)?,
            frame_id: r.string()?,
        })
    }
}

impl RosMessage for Header {
    const NAME: &'static str = "std_msgs/msg/Header";
    const DEFINITION: &'static str = schemas::HEADER;

    fn encode_fields(&self, w: &mut CdrWriter<'_>) {
        self.encode(w);
    }

    fn decode_fields(r: &mut CdrReader<'_>) -> Result<Self, CdrError> {
        Header::decode(r)
    }
}

/// `std_msgs/msg/String`: one text.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct StringMsg {
    /// The text.
    pub data: String,
}

impl RosMessage for StringMsg {
    const NAME: &'static str = "std_msgs/msg/String";
    const DEFINITION: &'static str = schemas::STRING;

    fn encode_fields(&self, w: &mut CdrWriter<'_>) {
        w.string(&self.data);
    }

    fn decode_fields(r: &mut CdrReader<'_>) -> Result<Self, CdrError> {
        Ok(StringMsg { data: r.string()? })
    }
}

/// `geometry_msgs/msg/Vector3` (also the wire layout of `geometry_msgs/msg/Point`).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Vector3 {
    /// x.
    pub x: f64,
    /// y.
    pub y: f64,
    /// z.
    pub z: f64,
}

impl Vector3 {
    pub(crate) fn encode(&self, w: &mut CdrWriter<'_>) {
        w.f64(self.x);
        w.f64(self.y);
        w.f64(self.z);
    }

    pub(crate) fn decode(r: &mut CdrReader<'_>) -> Result<Self, CdrError> {
        Ok(Vector3 {
            x: r.f64()?,
            y: r.f64()?,
            z: r.f64()?,
        })
    }
}

/// `geometry_msgs/msg/Quaternion`.
#[derive(Clone, Copy, Debug, PartialEq)]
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

    /// A rotation of `yaw` radians about z (counter-clockwise positive).
    pub fn from_yaw(yaw: f64) -> Self {
        let h = 0.5 * yaw;
        Quaternion {
            x: 0.0,
            y: 0.0,
            z: h.sin(),
            w: h.cos(),
        }
    }

    pub(crate) fn encode(&self, w: &mut CdrWriter<'_>) {
        w.f64(self.x);
        w.f64(self.y);
        w.f64(self.z);
        w.f64(self.w);
    }

    pub(crate) fn decode(r: &mut CdrReader<'_>) -> Result<Self, CdrError> {
        Ok(Quaternion {
            x: r.f64()?,
            y: r.f64()?,
            z: r.f64()?,
            w: r.f64()?,
        })
    }
}

/// `sensor_msgs/msg/LaserScan`: one planar scan.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct LaserScan {
    /// Stamp of the first beam, and the LiDAR's frame.
    pub header: Header,
    /// Angle of the first beam, radians.
    pub angle_min: f32,
    /// Angle of the last beam, radians.
    pub angle_max: f32,
    /// Angle between beams, radians.
    pub angle_increment: f32,
    /// Time between beams, seconds.
    pub time_increment: f32,
    /// Time between scans, seconds.
    pub scan_time: f32,
    /// Shortest believable range, metres.
    pub range_min: f32,
    /// Longest believable range, metres.
    pub range_max: f32,
    /// Ranges, metres (NaN or out of limits: no return).
    pub ranges: Vec<f32>,
    /// Intensities (device units; may be empty).
    pub intensities: Vec<f32>,
}

impl RosMessage for LaserScan {
    const NAME: &'static str = "sensor_msgs/msg/LaserScan";
    const DEFINITION: &'static str = schemas::LASER_SCAN;

    fn encode_fields(&self, w: &mut CdrWriter<'_>) {
        self.header.encode(w);
        for v in [
            self.angle_min,
            self.angle_max,
            self.angle_increment,
            self.time_increment,
            self.scan_time,
            self.range_min,
            self.range_max,
        ] {
            w.f32(v);
        }
        w.f32_seq(&self.ranges);
        w.f32_seq(&self.intensities);
    }

    fn decode_fields(r: &mut CdrReader<'_>) -> Result<Self, CdrError> {
        let header = Header::decode(r)?;
        let mut f = [0f32; 7];
        for v in &mut f {
            *v = r.f32()?;
        }
        let [angle_min, angle_max, angle_increment, time_increment, scan_time, range_min, range_max] =
            f;
        let mut ranges = Vec::new();
        r.f32_seq_into(&mut ranges)?;
        let mut intensities = Vec::new();
        r.f32_seq_into(&mut intensities)?;
        Ok(LaserScan {
            header,
            angle_min,
            angle_max,
            angle_increment,
            time_increment,
            scan_time,
            range_min,
            range_max,
            ranges,
            intensities,
        })
    }
}

/// `sensor_msgs/msg/Imu`. rowfollow uses the yaw rate (`angular_velocity.z`).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Imu {
    /// Stamp and frame.
    pub header: Header,
    /// Orientation (unknown: covariance element 0 is -1).
    pub orientation: Quaternion,
    /// Row-major covariance of the orientation.
    pub orientation_covariance: [f64; 9],
    /// Angular velocity, rad/s.
    pub angular_velocity: Vector3,
    /// Row-major covariance of the angular velocity.
    pub angular_velocity_covariance: [f64; 9],
    /// Linear acceleration, m/s².
    pub linear_acceleration: Vector3,
    /// Row-major covariance of the acceleration.
    pub linear_acceleration_covariance: [f64; 9],
}

impl RosMessage for Imu {
    const NAME: &'static str = "sensor_msgs/msg/Imu";
    const DEFINITION: &'static str = schemas::IMU;

    fn encode_fields(&self, w: &mut CdrWriter<'_>) {
        self.header.encode(w);
        self.orientation.encode(w);
        w.f64_array(&self.orientation_covariance);
        self.angular_velocity.encode(w);
        w.f64_array(&self.angular_velocity_covariance);
        self.linear_acceleration.encode(w);
        w.f64_array(&self.linear_acceleration_covariance);
    }

    fn decode_fields(r: &mut CdrReader<'_>) -> Result<Self, CdrError> {
        Ok(Imu {
            header: Header::decode(r)?,
            orientation: Quaternion::decode(r)?,
            orientation_covariance: r.f64_array()?,
            angular_velocity: Vector3::decode(r)?,
            angular_velocity_covariance: r.f64_array()?,
            linear_acceleration: Vector3::decode(r)?,
            linear_acceleration_covariance: r.f64_array()?,
        })
    }
}

/// `geometry_msgs/msg/Twist`: linear and angular velocity.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Twist {
    /// m/s; `x` is forward speed.
    pub linear: Vector3,
    /// rad/s; `z` is the yaw rate (positive left).
    pub angular: Vector3,
}

impl RosMessage for Twist {
    const NAME: &'static str = "geometry_msgs/msg/Twist";
    const DEFINITION: &'static str = schemas::TWIST;

    fn encode_fields(&self, w: &mut CdrWriter<'_>) {
        self.linear.encode(w);
        self.angular.encode(w);
    }

    fn decode_fields(r: &mut CdrReader<'_>) -> Result<Self, CdrError> {
        Ok(Twist {
            linear: Vector3::decode(r)?,
            angular: Vector3::decode(r)?,
        })
    }
}

/// `nav_msgs/msg/Odometry`. rowfollow records the wheel speed as
/// `twist.twist.linear.x` and its dead-reckoned pose.
#[derive(Clone, Debug, PartialEq)]
pub struct Odometry {
    /// Stamp and the pose's parent frame.
    pub header: Header,
    /// The frame the twist is expressed in.
    pub child_frame_id: String,
    /// Position, metres (`geometry_msgs/msg/Point`).
    pub position: Vector3,
    /// Orientation.
    pub orientation: Quaternion,
    /// Row-major 6×6 covariance of the pose.
    pub pose_covariance: [f64; 36],
    /// Velocity in the child frame.
    pub twist: Twist,
    /// Row-major 6×6 covariance of the twist.
    pub twist_covariance: [f64; 36],
}

impl Default for Odometry {
    fn default() -> Self {
        Odometry {
            header: Header::default(),
            child_frame_id: String::new(),
            position: Vector3::default(),
            orientation: Quaternion::IDENTITY,
            pose_covariance: [0.0; 36],
            twist: Twist::default(),
            twist_covariance: [0.0; 36],
        }
    }
}

impl RosMessage for Odometry {
    const NAME: &'static str = "nav_msgs/msg/Odometry";
    const DEFINITION: &'static str = schemas::ODOMETRY;

    fn encode_fields(&self, w: &mut CdrWriter<'_>) {
        self.header.encode(w);
        w.string(&self.child_frame_id);
        self.position.encode(w);
        self.orientation.encode(w);
        w.f64_array(&self.pose_covariance);
        self.twist.encode_fields(w);
        w.f64_array(&self.twist_covariance);
    }

    fn decode_fields(r: &mut CdrReader<'_>) -> Result<Self, CdrError> {
        Ok(Odometry {
            header: Header::decode(r)?,
            child_frame_id: r.string()?,
            position: Vector3::decode(r)?,
            orientation: Quaternion::decode(r)?,
            pose_covariance: r.f64_array()?,
            twist: Twist::decode_fields(r)?,
            twist_covariance: r.f64_array()?,
        })
    }
}

/// `geometry_msgs/msg/TransformStamped`: the pose of `child_frame_id` in
/// `header.frame_id`.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct TransformStamped {
    /// Stamp and parent frame.
    pub header: Header,
    /// The child frame.
    pub child_frame_id: String,
    /// Translation, metres.
    pub translation: Vector3,
    /// Rotation.
    pub rotation: Quaternion,
}

impl TransformStamped {
    pub(crate) fn encode(&self, w: &mut CdrWriter<'_>) {
        self.header.encode(w);
        w.string(&self.child_frame_id);
        self.translation.encode(w);
        self.rotation.encode(w);
    }

    pub(crate) fn decode(r: &mut CdrReader<'_>) -> Result<Self, CdrError> {
        Ok(TransformStamped {
            header: Header::decode(r)?,
            child_frame_id: r.string()?,
            translation: Vector3::decode(r)?,
            rotation: Quaternion::decode(r)?,
        })
    }
}

/// `tf2_msgs/msg/TFMessage`: a batch of transforms (the `/tf` topic).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct TfMessage {
    /// The transforms.
    pub transforms: Vec<TransformStamped>,
}

impl RosMessage for TfMessage {
    const NAME: &'static str = "tf2_msgs/msg/TFMessage";
    const DEFINITION: &'static str = schemas::TF_MESSAGE;

    fn encode_fields(&self, w: &mut CdrWriter<'_>) {
        w.seq_len(self.transforms.len());
        for t in &self.transforms {
            t.encode(w);
        }
    }

    fn decode_fields(r: &mut CdrReader<'_>) -> Result<Self, CdrError> {
        // A transform is at least 4 + 4 + 4 + 4 + 56 bytes on the wire.
        let n = r.seq_len(72)?;
        let mut transforms = Vec::with_capacity(n);
        for _ in 0..n {
            transforms.push(TransformStamped::decode(r)?);
        }
        Ok(TfMessage { transforms })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn round_trip<M: RosMessage + PartialEq + core::fmt::Debug>(m: &M) {
        let mut buf = Vec::new();
        m.encode_into(&mut buf);
        assert_eq!(&M::decode(&buf).unwrap(), m);
        // Every strict prefix is refused, never a panic.
        for cut in 0..buf.len() {
            let _ = M::decode(&buf[..cut]);
        }
    }

    #[test]
    fn messages_round_trip() {
        round_trip(&LaserScan {
            header: Header::new(Instant::from_micros(1_234_567), "laser"),
            angle_min: -1.0,
            angle_max: 1.0,
            angle_increment: 0.5,
            ranges: vec![1.0, f32::INFINITY, 2.5, 0.0, 3.0],
            ..Default::default()
        });
        round_trip(&Imu {
            header: Header::new(Instant::from_millis(5), "imu"),
            angular_velocity: Vector3 {
                x: 0.0,
                y: 0.0,
                z: -0.25,
            },
            orientation_covariance: [-1.0, 0., 0., 0., 0., 0., 0., 0., 0.],
            ..Default::default()
        });
        round_trip(&Odometry {
            header: Header::new(Instant::from_millis(7), "odom"),
            child_frame_id: "base_link".into(),
            twist: Twist {
                linear: Vector3 {
                    x: 0.7,
                    ..Default::default()
                },
                ..Default::default()
            },
            ..Default::default()
        });
        round_trip(&TfMessage {
            transforms: vec![TransformStamped {
                header: Header::new(Instant::from_millis(9), "odom"),
                child_frame_id: "base_link".into(),
                translation: Vector3 {
                    x: 1.0,
                    y: 2.0,
                    z: 0.0,
                },
                rotation: Quaternion::from_yaw(0.3),
            }],
        });
    }

    #[test]
    fn time_conversions() {
        let t = Time::from_instant(Instant::from_micros(3_000_250));
        assert_eq!(
            t,
            Time {
                sec: 3,
                nanosec: 250_000
            }
        );
        assert_eq!(t.to_instant(), Some(Instant::from_micros(3_000_250)));
        assert_eq!(t.as_nanos(), 3_000_250_000);
        assert_eq!(
            Time {
                sec: -1,
                nanosec: 0
            }
            .to_instant(),
            None
        );
    }
}
