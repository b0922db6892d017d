//! The standard ROS 2 messages rowfollow records and replays: the types of
//! `row-ros-msgs` (the same structs the ROS 2 node sends over DDS), written
//! to and read from CDR here (field order and types exactly as in their
//! `.msg` definitions, see the `schemas` module).

pub use row_ros_msgs::{
    Header, Imu, LaserScan, Odometry, Point, Pose, PoseWithCovariance, Quaternion, TfMessage, Time,
    Transform, TransformStamped, Twist, TwistWithCovariance, Vector3,
};

use super::cdr::{CdrError, CdrReader, CdrWriter};
use super::schemas;

/// A message or a part of one (a nested type such as `Header` or `Vector3`)
/// in CDR: its fields in their definition's order.
pub trait CdrFields: Sized {
    /// Writes the fields.
    fn encode_fields(&self, w: &mut CdrWriter<'_>);
    /// Reads the fields.
    fn decode_fields(r: &mut CdrReader<'_>) -> Result<Self, CdrError>;
}

/// A ROS 2 message type that can be written to and read from CDR.
pub trait RosMessage: CdrFields {
    /// The full type name, e.g. `sensor_msgs/msg/LaserScan` (the MCAP schema name).
    const NAME: &'static str;
    /// The `ros2msg` schema text: the definition followed by its dependencies.
    const DEFINITION: &'static str;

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

impl CdrFields for Time {
    fn encode_fields(&self, w: &mut CdrWriter<'_>) {
        w.i32(self.sec);
        w.u32(self.nanosec);
    }

    fn decode_fields(r: &mut CdrReader<'_>) -> Result<Self, CdrError> {
        Ok(Time {
            sec: r.i32()?,
            nanosec: r.u32()?,
        })
    }
}

impl CdrFields for Header {
    fn encode_fields(&self, w: &mut CdrWriter<'_>) {
        self.stamp.encode_fields(w);
        w.string(&self.frame_id);
    }

    fn decode_fields(r: &mut CdrReader<'_>) -> Result<Self, CdrError> {
        Ok(Header {
            stamp: Time::decode_fields(r)?,
            frame_id: r.string()?,
        })
    }
}

impl RosMessage for Header {
    const NAME: &'static str = "std_msgs/msg/Header";
    const DEFINITION: &'static str = schemas::HEADER;
}

/// `std_msgs/msg/String`: one text.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct StringMsg {
    /// The text.
    pub data: String,
}

impl CdrFields for StringMsg {
    fn encode_fields(&self, w: &mut CdrWriter<'_>) {
        w.string(&self.data);
    }

    fn decode_fields(r: &mut CdrReader<'_>) -> Result<Self, CdrError> {
        Ok(StringMsg { data: r.string()? })
    }
}

impl RosMessage for StringMsg {
    const NAME: &'static str = "std_msgs/msg/String";
    const DEFINITION: &'static str = schemas::STRING;
}

impl CdrFields for Vector3 {
    fn encode_fields(&self, w: &mut CdrWriter<'_>) {
        w.f64_array(&[self.x, self.y, self.z]);
    }

    fn decode_fields(r: &mut CdrReader<'_>) -> Result<Self, CdrError> {
        let [x, y, z] = r.f64_array()?;
        Ok(Vector3 { x, y, z })
    }
}

/// `geometry_msgs/msg/Point` has the wire layout of `Vector3`.
impl CdrFields for Point {
    fn encode_fields(&self, w: &mut CdrWriter<'_>) {
        w.f64_array(&[self.x, self.y, self.z]);
    }

    fn decode_fields(r: &mut CdrReader<'_>) -> Result<Self, CdrError> {
        let [x, y, z] = r.f64_array()?;
        Ok(Point { x, y, z })
    }
}

impl CdrFields for Quaternion {
    fn encode_fields(&self, w: &mut CdrWriter<'_>) {
        w.f64_array(&[self.x, self.y, self.z, self.w]);
    }

    fn decode_fields(r: &mut CdrReader<'_>) -> Result<Self, CdrError> {
        let [x, y, z, w] = r.f64_array()?;
        Ok(Quaternion { x, y, z, w })
    }
}

impl CdrFields for LaserScan {
    fn encode_fields(&self, w: &mut CdrWriter<'_>) {
        self.header.encode_fields(w);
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
        let header = Header::decode_fields(r)?;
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

impl RosMessage for LaserScan {
    const NAME: &'static str = "sensor_msgs/msg/LaserScan";
    const DEFINITION: &'static str = schemas::LASER_SCAN;
}

impl CdrFields for Imu {
    fn encode_fields(&self, w: &mut CdrWriter<'_>) {
        self.header.encode_fields(w);
        self.orientation.encode_fields(w);
        w.f64_array(&self.orientation_covariance);
        self.angular_velocity.encode_fields(w);
        w.f64_array(&self.angular_velocity_covariance);
        self.linear_acceleration.encode_fields(w);
        w.f64_array(&self.linear_acceleration_covariance);
    }

    fn decode_fields(r: &mut CdrReader<'_>) -> Result<Self, CdrError> {
        Ok(Imu {
            header: Header::decode_fields(r)?,
            orientation: Quaternion::decode_fields(r)?,
            orientation_covariance: r.f64_array()?,
            angular_velocity: Vector3::decode_fields(r)?,
            angular_velocity_covariance: r.f64_array()?,
            linear_acceleration: Vector3::decode_fields(r)?,
            linear_acceleration_covariance: r.f64_array()?,
        })
    }
}

impl RosMessage for Imu {
    const NAME: &'static str = "sensor_msgs/msg/Imu";
    const DEFINITION: &'static str = schemas::IMU;
}

impl CdrFields for Twist {
    fn encode_fields(&self, w: &mut CdrWriter<'_>) {
        self.linear.encode_fields(w);
        self.angular.encode_fields(w);
    }

    fn decode_fields(r: &mut CdrReader<'_>) -> Result<Self, CdrError> {
        Ok(Twist {
            linear: Vector3::decode_fields(r)?,
            angular: Vector3::decode_fields(r)?,
        })
    }
}

impl RosMessage for Twist {
    const NAME: &'static str = "geometry_msgs/msg/Twist";
    const DEFINITION: &'static str = schemas::TWIST;
}

impl CdrFields for Pose {
    fn encode_fields(&self, w: &mut CdrWriter<'_>) {
        self.position.encode_fields(w);
        self.orientation.encode_fields(w);
    }

    fn decode_fields(r: &mut CdrReader<'_>) -> Result<Self, CdrError> {
        Ok(Pose {
            position: Point::decode_fields(r)?,
            orientation: Quaternion::decode_fields(r)?,
        })
    }
}

impl CdrFields for PoseWithCovariance {
    fn encode_fields(&self, w: &mut CdrWriter<'_>) {
        self.pose.encode_fields(w);
        w.f64_array(&self.covariance);
    }

    fn decode_fields(r: &mut CdrReader<'_>) -> Result<Self, CdrError> {
        Ok(PoseWithCovariance {
            pose: Pose::decode_fields(r)?,
            covariance: r.f64_array()?,
        })
    }
}

impl CdrFields for TwistWithCovariance {
    fn encode_fields(&self, w: &mut CdrWriter<'_>) {
        self.twist.encode_fields(w);
        w.f64_array(&self.covariance);
    }

    fn decode_fields(r: &mut CdrReader<'_>) -> Result<Self, CdrError> {
        Ok(TwistWithCovariance {
            twist: Twist::decode_fields(r)?,
            covariance: r.f64_array()?,
        })
    }
}

impl CdrFields for Odometry {
    fn encode_fields(&self, w: &mut CdrWriter<'_>) {
        self.header.encode_fields(w);
        w.string(&self.child_frame_id);
        self.pose.encode_fields(w);
        self.twist.encode_fields(w);
    }

    fn decode_fields(r: &mut CdrReader<'_>) -> Result<Self, CdrError> {
        Ok(Odometry {
            header: Header::decode_fields(r)?,
            child_frame_id: r.string()?,
            pose: PoseWithCovariance::decode_fields(r)?,
            twist: TwistWithCovariance::decode_fields(r)?,
        })
    }
}

impl RosMessage for Odometry {
    const NAME: &'static str = "nav_msgs/msg/Odometry";
    const DEFINITION: &'static str = schemas::ODOMETRY;
}

impl CdrFields for TransformStamped {
    fn encode_fields(&self, w: &mut CdrWriter<'_>) {
        self.header.encode_fields(w);
        w.string(&self.child_frame_id);
        self.transform.translation.encode_fields(w);
        self.transform.rotation.encode_fields(w);
    }

    fn decode_fields(r: &mut CdrReader<'_>) -> Result<Self, CdrError> {
        Ok(TransformStamped {
            header: Header::decode_fields(r)?,
            child_frame_id: r.string()?,
            transform: Transform {
                translation: Vector3::decode_fields(r)?,
                rotation: Quaternion::decode_fields(r)?,
            },
        })
    }
}

impl CdrFields for TfMessage {
    fn encode_fields(&self, w: &mut CdrWriter<'_>) {
        w.seq_len(self.transforms.len());
        for t in &self.transforms {
            t.encode_fields(w);
        }
    }

    fn decode_fields(r: &mut CdrReader<'_>) -> Result<Self, CdrError> {
        // A transform is at least 4 + 4 + 4 + 4 + 56 bytes on the wire.
        let n = r.seq_len(72)?;
        let mut transforms = Vec::with_capacity(n);
        for _ in 0..n {
            transforms.push(TransformStamped::decode_fields(r)?);
        }
        Ok(TfMessage { transforms })
    }
}

impl RosMessage for TfMessage {
    const NAME: &'static str = "tf2_msgs/msg/TFMessage";
    const DEFINITION: &'static str = schemas::TF_MESSAGE;
}

#[cfg(test)]
mod tests {
    use super::*;
    use row_core::Instant;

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
            pose: PoseWithCovariance {
                pose: Pose {
                    position: Point {
                        x: 1.5,
                        y: -2.0,
                        z: 0.0,
                    },
                    orientation: Quaternion::from_yaw(0.2),
                },
                covariance: [0.5; 36],
            },
            twist: TwistWithCovariance {
                twist: Twist::planar(0.7, -0.1),
                covariance: [0.25; 36],
            },
        });
        round_trip(&TfMessage {
            transforms: vec![TransformStamped {
                header: Header::new(Instant::from_millis(9), "odom"),
                child_frame_id: "base_link".into(),
                transform: Transform {
                    translation: Vector3 {
                        x: 1.0,
                        y: 2.0,
                        z: 0.0,
                    },
                    rotation: Quaternion::from_yaw(0.3),
                },
            }],
        });
    }
}
