//! The bytes the node's writers put on the wire, for a check by another
//! implementation: each message serialized by the very adapter
//! ros2-client's publishers use (CDR, little endian, after the 4-byte
//! encapsulation header), written to `$CARGO_TARGET_TMPDIR/ros2-cdr/`.
//! `tests/interop/ros2_interop.py` decodes them with rosbags' Humble and
//! Jazzy type stores and checks every value set here.

use row_core::Instant;
use row_ros2::msg::*;
use rustdds::no_key::SerializerAdapter;
use rustdds::CDRSerializerAdapter;
use serde::Serialize;

fn bytes<T: Serialize>(m: &T) -> Vec<u8> {
    let body =
        <CDRSerializerAdapter<T, byteorder::LittleEndian> as SerializerAdapter<T>>::to_bytes(m)
            .unwrap();
    let mut out = vec![0x00, 0x01, 0x00, 0x00];
    out.extend_from_slice(&body);
    out
}

fn write<T: Serialize + RosType>(dir: &std::path::Path, m: &T) {
    let name = format!("{}__msg__{}.cdr", T::PACKAGE, T::NAME);
    std::fs::write(dir.join(name), bytes(m)).unwrap();
}

#[test]
fn every_message_the_node_and_the_world_publish_is_written_for_the_peer() {
    let dir = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join("ros2-cdr");
    std::fs::create_dir_all(&dir).unwrap();
    let stamp = Instant::from_micros(1_700_000_123_456_789);
    let header = |f: &str| Header::new(stamp, f);
    write(
        &dir,
        &LaserScan {
            header: header("laser"),
            angle_min: -2.356_194_5,
            angle_max: 2.356_194_5,
            angle_increment: 0.004_363_323,
            time_increment: 0.0,
            scan_time: 0.025,
            range_min: 0.02,
            range_max: 30.0,
            ranges: vec![1.5, f32::INFINITY, f32::NEG_INFINITY, 0.25],
            intensities: vec![],
        },
    );
    let mut cov = [0.0; 9];
    cov[0] = -1.0;
    write(
        &dir,
        &Imu {
            header: header("imu_link"),
            orientation: Quaternion::from_yaw(0.0),
            orientation_covariance: cov,
            angular_velocity: Vector3 {
                x: 0.0,
                y: 0.0,
                z: -0.125,
            },
            angular_velocity_covariance: [0.0; 9],
            linear_acceleration: Vector3 {
                x: 0.0,
                y: 0.0,
                z: 9.81,
            },
            linear_acceleration_covariance: [0.0; 9],
        },
    );
    let mut pose = PoseWithCovariance::default();
    pose.pose.position.x = 12.5;
    pose.covariance[35] = 0.5;
    write(
        &dir,
        &Odometry {
            header: header("odom"),
            child_frame_id: "base_link".into(),
            pose,
            twist: TwistWithCovariance {
                twist: Twist::planar(0.7, 0.0),
                covariance: [0.0; 36],
            },
        },
    );
    write(&dir, &Twist::planar(0.7, -0.25));
    write(
        &dir,
        &TwistStamped {
            header: header("base_link"),
            twist: Twist::planar(0.7, 0.25),
        },
    );
    write(
        &dir,
        &Clock {
            clock: Time::from_instant(stamp),
        },
    );
    write(
        &dir,
        &TfMessage {
            transforms: vec![TransformStamped {
                header: header("base_link"),
                child_frame_id: "laser".into(),
                transform: Transform {
                    translation: Vector3 {
                        x: 0.3,
                        y: 0.0,
                        z: 0.2,
                    },
                    rotation: Quaternion::from_yaw(0.0),
                },
            }],
        },
    );
    write(
        &dir,
        &DiagnosticArray {
            header: header(""),
            status: vec![DiagnosticStatus {
                level: level::ERROR,
                name: "row_follow: navigator".into(),
                message: "stopped: scans stale".into(),
                hardware_id: "row_follow".into(),
                values: vec![KeyValue {
                    key: "scan_rate_hz".into(),
                    value: "40.0".into(),
                }],
            }],
        },
    );
    write(
        &dir,
        &RowEstimate {
            header: header("laser"),
            d_left: 0.33,
            d_right: 0.43,
            heading: 0.02,
            cte: 0.05,
            lane_width: 0.76,
            valid_left: true,
            valid_right: false,
            reference_heading: -0.01,
            speed: 0.7,
            yaw_rate: -0.2,
            driving: true,
            stop_reason: String::new(),
            state: "in row 1/2".into(),
        },
    );
    assert_eq!(std::fs::read_dir(&dir).unwrap().count(), 9);
}
