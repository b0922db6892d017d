//! Writes the MCAP that `tests/interop/mcap_interop.py` decodes with the
//! Python `mcap-ros2-support` package, and the values it must find: every
//! message, in file order, with its fields (floats as exact f64 values,
//! non-finite ones as strings). `tests/interop/run.sh` runs it with the
//! directory to write to:
//!
//! ```text
//! ROWFOLLOW_INTEROP_DIR=target/interop cargo test -p row-linux --test record_interop
//! ```
//!
//! Without `ROWFOLLOW_INTEROP_DIR` it writes into a temporary directory, so
//! that the ordinary test run keeps the writer working without leaving files
//! behind.

mod record_support;

use std::io::Cursor;

use row_core::PipelineName;
use row_linux::record::ros_msgs::{
    Header, Imu, LaserScan, Odometry, Point, Quaternion, RosMessage, StringMsg, TfMessage, Twist,
    Vector3,
};
use row_linux::record::{RecorderOptions, RowEstimateMsg};
use serde_json::{json, Value};

fn num(x: f64) -> Value {
    if x.is_finite() {
        json!(x)
    } else if x.is_nan() {
        json!("nan")
    } else if x > 0.0 {
        json!("inf")
    } else {
        json!("-inf")
    }
}

fn nums<T: Copy + Into<f64>>(v: &[T]) -> Value {
    Value::Array(v.iter().map(|x| num((*x).into())).collect())
}

fn header(h: &Header) -> Value {
    json!({"stamp": {"sec": h.stamp.sec, "nanosec": h.stamp.nanosec}, "frame_id": h.frame_id})
}

fn vector(v: &Vector3) -> Value {
    json!({"x": num(v.x), "y": num(v.y), "z": num(v.z)})
}

fn point(p: &Point) -> Value {
    json!({"x": num(p.x), "y": num(p.y), "z": num(p.z)})
}

fn quaternion(q: &Quaternion) -> Value {
    json!({"x": num(q.x), "y": num(q.y), "z": num(q.z), "w": num(q.w)})
}

fn twist(t: &Twist) -> Value {
    json!({"linear": vector(&t.linear), "angular": vector(&t.angular)})
}

fn fields(schema: &str, data: &[u8]) -> Value {
    match schema {
        "sensor_msgs/msg/LaserScan" => {
            let m = LaserScan::decode(data).unwrap();
            json!({
                "header": header(&m.header),
                "angle_min": num(m.angle_min.into()),
                "angle_max": num(m.angle_max.into()),
                "angle_increment": num(m.angle_increment.into()),
                "time_increment": num(m.time_increment.into()),
                "scan_time": num(m.scan_time.into()),
                "range_min": num(m.range_min.into()),
                "range_max": num(m.range_max.into()),
                "ranges": nums(&m.ranges),
                "intensities": nums(&m.intensities),
            })
        }
        "sensor_msgs/msg/Imu" => {
            let m = Imu::decode(data).unwrap();
            json!({
                "header": header(&m.header),
                "orientation": quaternion(&m.orientation),
                "orientation_covariance": nums(&m.orientation_covariance),
                "angular_velocity": vector(&m.angular_velocity),
                "angular_velocity_covariance": nums(&m.angular_velocity_covariance),
                "linear_acceleration": vector(&m.linear_acceleration),
                "linear_acceleration_covariance": nums(&m.linear_acceleration_covariance),
            })
        }
        "nav_msgs/msg/Odometry" => {
            let m = Odometry::decode(data).unwrap();
            json!({
                "header": header(&m.header),
                "child_frame_id": m.child_frame_id,
                "pose": {
                    "pose": {
                        "position": point(&m.pose.pose.position),
                        "orientation": quaternion(&m.pose.pose.orientation),
                    },
                    "covariance": nums(&m.pose.covariance),
                },
                "twist": {"twist": twist(&m.twist.twist), "covariance": nums(&m.twist.covariance)},
            })
        }
        "geometry_msgs/msg/Twist" => twist(&Twist::decode(data).unwrap()),
        "tf2_msgs/msg/TFMessage" => {
            let m = TfMessage::decode(data).unwrap();
            let list: Vec<Value> = m
                .transforms
                .iter()
                .map(|t| {
                    json!({
                        "header": header(&t.header),
                        "child_frame_id": t.child_frame_id,
                        "transform": {
                            "translation": vector(&t.transform.translation),
                            "rotation": quaternion(&t.transform.rotation),
                        },
                    })
                })
                .collect();
            json!({ "transforms": list })
        }
        "rowfollow_msgs/msg/RowEstimate" => {
            let m = RowEstimateMsg::decode(data).unwrap();
            json!({
                "header": header(&m.header),
                "d_left": num(m.d_left.into()),
                "d_right": num(m.d_right.into()),
                "heading": num(m.heading.into()),
                "valid_left": m.valid_left,
                "valid_right": m.valid_right,
                "covariance": nums(&m.covariance),
            })
        }
        "std_msgs/msg/Header" => header(&<Header as RosMessage>::decode(data).unwrap()),
        "std_msgs/msg/String" => json!({ "data": StringMsg::decode(data).unwrap().data }),
        other => panic!("unexpected schema {other}"),
    }
}

#[test]
fn write_interop_recording() {
    // The interop check (tests/interop/run.sh) reads them from here.
    let dir = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join("interop");
    std::fs::create_dir_all(&dir).unwrap();
    let (_, out) = record_support::record_sim_run(
        Cursor::new(Vec::new()),
        RecorderOptions::default(),
        PipelineName::PlEkf,
        1.0,
        11,
    );
    let bytes = out.into_inner();
    let mut expected = Vec::new();
    let mut topics = std::collections::BTreeSet::new();
    for m in mcap::MessageStream::new(&bytes).unwrap() {
        let m = m.unwrap();
        let schema = m.channel.schema.as_ref().unwrap();
        topics.insert(m.channel.topic.clone());
        expected.push(json!({
            "topic": m.channel.topic,
            "schema": schema.name,
            "log_time": m.log_time,
            "fields": fields(&schema.name, &m.data),
        }));
    }
    for t in [
        "/scan",
        "/imu",
        "/odom",
        "/cmd_vel",
        "/row_estimate",
        "/ground_truth",
        "/tf",
    ] {
        assert!(topics.contains(t), "{t} missing");
    }
    std::fs::write(dir.join("ours.mcap"), &bytes).unwrap();
    std::fs::write(
        dir.join("ours.expected.json"),
        serde_json::to_string(&expected).unwrap(),
    )
    .unwrap();
    // What was written reads back.
    let written = std::fs::read(dir.join("ours.mcap")).unwrap();
    assert_eq!(written, bytes);
    let text = std::fs::read_to_string(dir.join("ours.expected.json")).unwrap();
    let back: Value = serde_json::from_str(&text).unwrap();
    assert_eq!(back.as_array().map(Vec::len), Some(expected.len()));
    println!("wrote {} messages to {}", expected.len(), dir.display());
}
