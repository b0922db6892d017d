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

/// `RosMessage` for a type named `$name` with the schema `$definition`.
macro_rules! ros_message {
    ($ty:ident, $name:literal, $definition:path) => {
        impl RosMessage for $ty {
            const NAME: &'static str = $name;
            const DEFINITION: &'static str = $definition;
        }
    };
}

/// `CdrFields` for a struct whose fields are each `CdrFields`: written and
/// read in the order listed, which must be the definition's.
macro_rules! cdr_fields {
    ($ty:ident { $($field:ident),+ $(,)? }) => {
        impl CdrFields for $ty {
            fn encode_fields(&self, w: &mut CdrWriter<'_>) {
                $(self.$field.encode_fields(w);)+
            }

            fn decode_fields(r: &mut CdrReader<'_>) -> Result<Self, CdrError> {
                // Struct fields are evaluated in the order written.
                Ok($ty {
                    $($field: CdrFields::decode_fields(r)?,)+
                })
            }
        }
    };
}

/// `CdrFields` for a primitive the writer and reader have a method for.
macro_rules! cdr_primitive {
    ($($ty:ident),+) => {
        $(impl CdrFields for $ty {
            fn encode_fields(&self, w: &mut CdrWriter<'_>) {
                w.$ty(*self);
            }

            fn decode_fields(r: &mut CdrReader<'_>) -> Result<Self, CdrError> {
                r.$ty()
            }
        })+
    };
}

cdr_primitive!(i32, u32, f64);

impl CdrFields for String {
    fn encode_fields(&self, w: &mut CdrWriter<'_>) {
        w.string(self);
    }

    fn decode_fields(r: &mut CdrReader<'_>) -> Result<Self, CdrError> {
        r.string()
    }
}

/// A fixed `float64[K]` array (a covariance).
impl<const K: usize> CdrFields for [f64; K] {
    fn encode_fields(&self, w: &mut CdrWriter<'_>) {
        for v in self {
            w.f64(*v);
        }
    }

    fn decode_fields(r: &mut CdrReader<'_>) -> Result<Self, CdrError> {
        r.f64_array()
    }
}

cdr_fields!(Time { sec, nanosec });

cdr_fields!(Header { stamp, frame_id });

ros_message!(Header, "std_msgs/msg/Header", schemas::HEADER);

/// `std_msgs/msg/String`: one text.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct StringMsg {
    /// The text.
    pub data: String,
}

cdr_fields!(StringMsg { data });

ros_message!(StringMsg, "std_msgs/msg/String", schemas::STRING);

cdr_fields!(Vector3 { x, y, z });

// `geometry_msgs/msg/Point` has the wire layout of `Vector3`.
cdr_fields!(Point { x, y, z });

cdr_fields!(Quaternion { x, y, z, w });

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

ros_message!(LaserScan, "sensor_msgs/msg/LaserScan", schemas::LASER_SCAN);

cdr_fields!(Imu {
    header,
    orientation,
    orientation_covariance,
    angular_velocity,
    angular_velocity_covariance,
    linear_acceleration,
    linear_acceleration_covariance
});

ros_message!(Imu, "sensor_msgs/msg/Imu", schemas::IMU);

cdr_fields!(Twist { linear, angular });

ros_message!(Twist, "geometry_msgs/msg/Twist", schemas::TWIST);

cdr_fields!(Pose {
    position,
    orientation
});

cdr_fields!(PoseWithCovariance { pose, covariance });

cdr_fields!(TwistWithCovariance { twist, covariance });

cdr_fields!(Odometry {
    header,
    child_frame_id,
    pose,
    twist
});

ros_message!(Odometry, "nav_msgs/msg/Odometry", schemas::ODOMETRY);

cdr_fields!(Transform {
    translation,
    rotation
});
cdr_fields!(TransformStamped {
    header,
    child_frame_id,
    transform
});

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

ros_message!(TfMessage, "tf2_msgs/msg/TFMessage", schemas::TF_MESSAGE);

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
