//! `row-follow replay` as a user runs it: rowfollow recordings replay to the
//! recorded estimates; bags from elsewhere replay or are refused in one
//! sentence with exit code 2.

mod record_support;
mod support;

use std::collections::BTreeMap;
use std::io::Cursor;
use std::path::Path;
use std::process::Output;

use mcap::records::MessageHeader;
use row_core::{Instant, PipelineName};
use row_linux::record::ros_msgs::{Header, Imu, LaserScan, Odometry, RosMessage, Twist, Vector3};
use row_linux::record::RecorderOptions;

use record_support::record_sim_run;
use support::{assert_success, json_lines, replay};

fn sim_recording(dir: &Path, metres: f32) -> (std::path::PathBuf, Vec<row_core::Report>) {
    let (run, out) = record_sim_run(
        Cursor::new(Vec::new()),
        RecorderOptions::default(),
        PipelineName::PlEkf,
        metres,
        3,
    );
    let path = dir.join("sim.mcap");
    std::fs::write(&path, out.into_inner()).unwrap();
    (path, run.reports)
}

/// Exit code 2 and one sentence on stderr that names the file.
fn assert_refused(out: &Output, file: &Path, needle: &str) {
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "stderr: {err}");
    assert_eq!(err.trim_end().lines().count(), 1, "{err}");
    assert!(err.contains(&file.display().to_string()), "{err}");
    assert!(err.contains(needle), "{needle:?} not in {err}");
    assert!(!err.contains("panicked"), "{err}");
}

#[test]
fn replays_a_sim_recording_to_its_estimates() {
    let dir = tempfile::tempdir().unwrap();
    let (path, reports) = sim_recording(dir.path(), 4.0);
    let json = dir.path().join("out.json");
    let out = replay(&[path.to_str().unwrap(), "--json", json.to_str().unwrap()]);
    assert_success(&out);
    let lines = json_lines(out.stdout);
    assert_eq!(lines.len(), reports.len() + 1);
    for (l, r) in lines.iter().zip(&reports) {
        let f = |k: &str| l[k].as_f64().unwrap() as f32;
        let s = r.estimate.state;
        assert_eq!(f("d_left").to_bits(), s.d_left.to_bits());
        assert_eq!(f("d_right").to_bits(), s.d_right.to_bits());
        assert_eq!(f("heading").to_bits(), s.heading.to_bits());
        assert_eq!(l["valid_left"].as_bool(), Some(r.measurement.valid_left));
        assert_eq!(l["valid_right"].as_bool(), Some(r.measurement.valid_right));
        assert!(l["speed"].is_number() && l["yaw_rate"].is_number());
    }
    let summary = &lines.last().unwrap()["summary"];
    assert_eq!(summary["scans"].as_u64(), Some(reports.len() as u64));
    assert_eq!(summary["pipeline"], "pl-ekf");
    assert_eq!(summary["settings_from_recording"], true);
    assert_eq!(summary["scans_resampled"], 0);
    let doc: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    assert_eq!(doc["scans"].as_array().unwrap().len(), reports.len());

    // The other pipeline runs on the same recording.
    let out = replay(&[path.to_str().unwrap(), "--pipeline", "pl"]);
    assert!(out.status.success());
    assert!(String::from_utf8_lossy(&out.stdout).contains("\"pipeline\":\"pl\""));
}

#[test]
fn truncated_or_foreign_files_exit_2() {
    let dir = tempfile::tempdir().unwrap();
    let (path, _) = sim_recording(dir.path(), 1.0);
    let bytes = std::fs::read(&path).unwrap();
    for (name, content) in [
        ("half.mcap", bytes[..bytes.len() / 2].to_vec()),
        ("tail.mcap", bytes[..bytes.len() - 3].to_vec()),
        ("empty.mcap", Vec::new()),
        ("text.mcap", b"d_left,d_right\n0.3,0.4\n".to_vec()),
    ] {
        let p = dir.path().join(name);
        std::fs::write(&p, content).unwrap();
        let out = replay(&[p.to_str().unwrap()]);
        assert_refused(&out, &p, "MCAP");
        assert!(out.stdout.is_empty(), "{name}");
    }
    let missing = dir.path().join("nope.mcap");
    assert_refused(&replay(&[missing.to_str().unwrap()]), &missing, "no such");
}

#[test]
fn missing_topics_exit_2_and_list_the_topics() {
    let dir = tempfile::tempdir().unwrap();
    let (path, _) = sim_recording(dir.path(), 1.0);
    let p = path.to_str().unwrap();
    let out = replay(&[p, "--scan-topic", "/front/scan"]);
    assert_refused(&out, &path, "/front/scan");
    assert!(String::from_utf8_lossy(&out.stderr).contains("/odom"));
    assert_refused(
        &replay(&[p, "--imu-topic", "/imu/data"]),
        &path,
        "/imu/data",
    );
    assert_refused(&replay(&[p, "--odom-topic", "/wheel"]), &path, "/wheel");
    // A topic of the wrong type.
    let out = replay(&[p, "--scan-topic", "/cmd_vel"]);
    assert_refused(&out, &path, "geometry_msgs/msg/Twist");
}

/// A bag as another ROS 2 robot might record it.
struct Bag {
    writer: mcap::Writer<Cursor<Vec<u8>>>,
    seq: u32,
}

impl Bag {
    fn new() -> Self {
        let writer = mcap::WriteOptions::new()
            .profile("ros2")
            .compression(Some(mcap::Compression::Lz4))
            .create(Cursor::new(Vec::new()))
            .unwrap();
        Bag { writer, seq: 0 }
    }

    fn channel<M: RosMessage>(&mut self, topic: &str) -> u16 {
        let schema = self
            .writer
            .add_schema(M::NAME, "ros2msg", M::DEFINITION.as_bytes())
            .unwrap();
        self.writer
            .add_channel(schema, topic, "cdr", &BTreeMap::new())
            .unwrap()
    }

    fn write<M: RosMessage>(&mut self, channel: u16, log_ns: u64, m: &M) {
        let mut buf = Vec::new();
        m.encode_into(&mut buf);
        self.seq += 1;
        let header = MessageHeader {
            channel_id: channel,
            sequence: self.seq,
            log_time: log_ns,
            publish_time: log_ns,
        };
        self.writer.write_to_known_channel(&header, &buf).unwrap();
    }

    fn save(mut self, path: &Path) {
        self.writer.finish().unwrap();
        std::fs::write(path, self.writer.into_inner().into_inner()).unwrap();
    }
}

/// A lane as a 360° LiDAR at `step_deg` sees it: rows at ±0.38 m, a stalk
/// every 10 cm from 0.2 m to 3 m ahead (nearest return per beam).
fn lane_scan(step_deg: f64, first_deg: f64, count: usize, stamp: Instant) -> LaserScan {
    let ranges = (0..count)
        .map(|j| {
            let a = (first_deg + step_deg * j as f64).to_radians();
            let (s, c) = a.sin_cos();
            if c <= 0.05 || s.abs() < 1e-3 {
                return f32::INFINITY;
            }
            let d = 0.38 / s.abs();
            let x = d * c;
            if x < 3.0 && x > 0.2 {
                d as f32
            } else {
                f32::INFINITY
            }
        })
        .collect();
    LaserScan {
        header: Header::new(stamp, "laser_frame"),
        angle_min: first_deg.to_radians() as f32,
        angle_increment: step_deg.to_radians() as f32,
        angle_max: (first_deg + step_deg * (count - 1) as f64).to_radians() as f32,
        range_min: 0.15,
        range_max: 12.0,
        ranges,
        ..Default::default()
    }
}

fn foreign_bag(path: &Path, step_deg: f64, first_deg: f64, count: usize) {
    let mut bag = Bag::new();
    let scan = bag.channel::<LaserScan>("/front/scan");
    let imu = bag.channel::<Imu>("/imu/data");
    let odom = bag.channel::<Odometry>("/wheel/odom");
    let other = bag.channel::<Twist>("/joy_teleop/cmd_vel");
    // ROS time: nanoseconds since 1970.
    let t0: u64 = 1_700_000_000_000_000;
    for k in 0..100u64 {
        let t = Instant::from_micros(t0 + k * 10_000);
        let ns = t.as_micros() * 1000;
        let mut m = Imu {
            header: Header::new(t, "imu_link"),
            ..Default::default()
        };
        m.angular_velocity = Vector3 {
            x: 0.0,
            y: 0.0,
            z: 0.01,
        };
        bag.write(imu, ns, &m);
        if k % 2 == 0 {
            let mut o = Odometry {
                header: Header::new(t, "odom"),
                ..Default::default()
            };
            o.twist.twist.linear.x = 0.5;
            bag.write(odom, ns, &o);
            bag.write(other, ns, &Twist::default());
        }
        if k % 10 == 5 {
            bag.write(scan, ns + 1000, &lane_scan(step_deg, first_deg, count, t));
        }
    }
    bag.save(path);
}

#[test]
fn a_ros2_bag_with_another_lidar_replays_resampled() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("bag.mcap");
    foreign_bag(&path, 0.5, -180.0, 720);
    let p = path.to_str().unwrap();
    let topics = [
        "--scan-topic",
        "/front/scan",
        "--imu-topic",
        "/imu/data",
        "--odom-topic",
        "/wheel/odom",
    ];
    let mut args = vec![p];
    args.extend(topics);
    let out = replay(&args);
    assert_success(&out);
    let lines = json_lines(out.stdout);
    assert_eq!(lines.len(), 11);
    for l in &lines[..10] {
        assert_eq!(l["valid_left"], true, "{l}");
        assert_eq!(l["valid_right"], true, "{l}");
        let d = l["d_left"].as_f64().unwrap();
        assert!((d - 0.38).abs() < 0.03, "{l}");
    }
    let s = &lines[10]["summary"];
    assert_eq!(s["scans_resampled"], 10);
    assert_eq!(s["imu_samples"], 100);
    assert_eq!(s["odom_samples"], 50);
    assert_eq!(s["settings_from_recording"], false);

    // The default topics are not there: no /scan.
    assert_refused(&replay(&[p]), &path, "/scan");

    // A LiDAR that sees only ±60° is refused with the reason.
    let narrow = dir.path().join("narrow.mcap");
    foreign_bag(&narrow, 0.5, -60.0, 241);
    let mut args = vec![narrow.to_str().unwrap()];
    args.extend(topics);
    assert_refused(&replay(&args), &narrow, "-90° to 90°");
}
