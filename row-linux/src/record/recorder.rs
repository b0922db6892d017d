//! [`Recorder`]: writes what a run saw and did as an MCAP file of ROS 2
//! messages (profile `ros2`, schema encoding `ros2msg`, message encoding
//! `cdr`), chunked, compressed and indexed with a summary section, so that
//! Foxglove opens it and `row-follow replay` runs a pipeline on it again.
//!
//! Call it from the loop that feeds the follower, in the order the follower
//! consumes its inputs; each call takes `now`, the loop's clock. The log time
//! of a message is `now`, but never earlier than the previous message's, so
//! that the recorded time order is the order the follower saw: a replay in
//! log-time order then reproduces the run bit for bit. Header stamps are the
//! data's own (the scan's, the sample's).
//!
//! Nothing here allocates per call once the buffers have grown to a scan's
//! size; compression runs on the calling thread, a block at a time.

use std::collections::BTreeMap;
use std::fs::File;
use std::io::{BufWriter, Seek, Write};
use std::path::Path;

use mcap::records::MessageHeader;
use mcap::{Compression, WriteOptions, Writer};
use row_core::{DriveCommand, Instant, PilotState, Report, RowState, Scan};
use row_hal::{Sample, StopReason};

use super::error::RecordError;
use super::ros_msgs::{
    Header, Imu, LaserScan, Odometry, Point, Pose, PoseWithCovariance, Quaternion, RosMessage,
    StringMsg, TfMessage, Transform, TransformStamped, Twist, TwistWithCovariance, Vector3,
};
use super::row_estimate_msg::RowEstimateMsg;
use super::run_info::RunInfo;
use super::topics;

/// Chunk compression of a recording.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum RecordCompression {
    /// zstd (smallest files; Foxglove and rosbag2's default).
    #[default]
    Zstd,
    /// lz4 (cheaper to write).
    Lz4,
    /// No compression.
    None,
}

/// How to write a recording.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct RecorderOptions {
    /// Chunk compression.
    pub compression: RecordCompression,
    /// Target uncompressed chunk size, bytes.
    pub chunk_size: u64,
    /// Write `/tf` (dead-reckoned pose, lane and row frames) with each estimate.
    pub transforms: bool,
}

impl Default for RecorderOptions {
    fn default() -> Self {
        RecorderOptions {
            compression: RecordCompression::Zstd,
            chunk_size: 1024 * 1024,
            transforms: true,
        }
    }
}

/// The simulator's truth at a scan, for `/ground_truth` and the `world` frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GroundTruth {
    /// True distances to the rows and heading relative to them.
    pub state: RowState,
    /// LiDAR position in the field, metres.
    pub x: f32,
    /// See `x`.
    pub y: f32,
    /// LiDAR heading in the field, radians.
    pub yaw: f32,
}

/// What a finished recording holds.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct RecordingStats {
    /// Messages written.
    pub messages: u64,
    /// Scans written.
    pub scans: u64,
    /// Size of the file, bytes.
    pub bytes: u64,
    /// Log time from the first to the last message, seconds.
    pub duration_s: f64,
}

#[derive(Clone, Copy, Debug)]
struct Channels {
    scan: u16,
    imu: u16,
    odom: u16,
    cmd_vel: u16,
    row_estimate: u16,
    ground_truth: u16,
    tf: u16,
    reset: u16,
    state: u16,
}

/// Dead reckoning from the recorded wheel speed and yaw rate, for `odom → base_link`.
#[derive(Clone, Copy, Debug, Default)]
struct DeadReckoning {
    x: f64,
    y: f64,
    yaw: f64,
    speed: f64,
    yaw_rate: f64,
    at: Option<Instant>,
}

impl DeadReckoning {
    fn advance(&mut self, to: Instant) {
        if let Some(dt) = self.at.and_then(|from| to.micros_since(from)) {
            let dt = dt as f64 * 1e-6;
            // Longer silences are not integrated (the robot was stopped or reset).
            if dt < 1.0 {
                self.x += self.speed * self.yaw.cos() * dt;
                self.y += self.speed * self.yaw.sin() * dt;
                self.yaw += self.yaw_rate * dt;
            }
        }
        if self.at.map_or(true, |t| to > t) {
            self.at = Some(to);
        }
    }
}

/// Writes a run as MCAP with ROS 2 messages. See the module docs.
pub struct Recorder<W: Write + Seek = BufWriter<File>> {
    writer: Writer<W>,
    channels: Channels,
    options: RecorderOptions,
    sequence: u32,
    last_log_ns: u64,
    first_log_ns: Option<u64>,
    messages: u64,
    scans: u64,
    buf: Vec<u8>,
    scan_msg: LaserScan,
    pose: DeadReckoning,
    first_error: Option<RecordError>,
    /// The state last written to `/rowfollow/state`.
    last_state: Option<(Option<StopReason>, Option<PilotState>)>,
}

impl Recorder<BufWriter<File>> {
    /// Creates (or truncates) `path` and starts a recording.
    pub fn create(
        path: &Path,
        options: RecorderOptions,
        info: &RunInfo,
    ) -> Result<Self, RecordError> {
        let file = File::create(path).map_err(|e| RecordError::Io(e.to_string()))?;
        Recorder::new(BufWriter::with_capacity(1 << 16, file), options, info)
    }
}

fn add_channel<M: RosMessage, W: Write + Seek>(
    w: &mut Writer<W>,
    topic: &str,
    metadata: &BTreeMap<String, String>,
) -> Result<u16, RecordError> {
    let schema = w.add_schema(M::NAME, "ros2msg", M::DEFINITION.as_bytes())?;
    Ok(w.add_channel(schema, topic, "cdr", metadata)?)
}

impl<W: Write + Seek> Recorder<W> {
    /// Starts a recording on `out` of a run configured as `info` says.
    pub fn new(out: W, options: RecorderOptions, info: &RunInfo) -> Result<Self, RecordError> {
        let compression = match options.compression {
            RecordCompression::Zstd => Some(Compression::Zstd),
            RecordCompression::Lz4 => Some(Compression::Lz4),
            RecordCompression::None => None,
        };
        let mut writer = WriteOptions::new()
            .profile("ros2")
            .library(concat!("rowfollow ", env!("CARGO_PKG_VERSION")))
            .compression(compression)
            .chunk_size(Some(options.chunk_size.max(4096)))
            // Compress on this thread: no worker threads competing with the
            // control loop, and the same bytes on every machine.
            .compression_threads(0)
            .create(out)?;
        let none = BTreeMap::new();
        let w = &mut writer;
        let channels = Channels {
            scan: add_channel::<LaserScan, _>(w, topics::SCAN, &none)?,
            imu: add_channel::<Imu, _>(w, topics::IMU, &none)?,
            odom: add_channel::<Odometry, _>(w, topics::ODOM, &none)?,
            cmd_vel: add_channel::<Twist, _>(w, topics::CMD_VEL, &none)?,
            row_estimate: add_channel::<RowEstimateMsg, _>(
                w,
                topics::ROW_ESTIMATE,
                &info.to_metadata(),
            )?,
            ground_truth: add_channel::<RowEstimateMsg, _>(w, topics::GROUND_TRUTH, &none)?,
            tf: add_channel::<TfMessage, _>(w, topics::TF, &none)?,
            reset: add_channel::<Header, _>(w, topics::RESET, &none)?,
            state: add_channel::<StringMsg, _>(w, topics::STATE, &none)?,
        };
        Ok(Recorder {
            writer,
            channels,
            options,
            sequence: 0,
            last_log_ns: 0,
            first_log_ns: None,
            messages: 0,
            scans: 0,
            buf: Vec::with_capacity(8192),
            scan_msg: LaserScan::default(),
            pose: DeadReckoning::default(),
            first_error: None,
            last_state: None,
        })
    }

    fn write<M: RosMessage>(
        &mut self,
        channel: u16,
        now: Instant,
        msg: &M,
    ) -> Result<(), RecordError> {
        let log_ns = now.as_micros().saturating_mul(1000).max(self.last_log_ns);
        self.last_log_ns = log_ns;
        self.first_log_ns.get_or_insert(log_ns);
        msg.encode_into(&mut self.buf);
        self.sequence = self.sequence.wrapping_add(1);
        let header = MessageHeader {
            channel_id: channel,
            sequence: self.sequence,
            log_time: log_ns,
            publish_time: log_ns,
        };
        if let Err(e) = self.writer.write_to_known_channel(&header, &self.buf) {
            let e = RecordError::from(e);
            self.first_error.get_or_insert(e.clone());
            return Err(e);
        }
        self.messages += 1;
        Ok(())
    }

    /// A scan the follower is about to process (`/scan`, frame `laser`).
    pub fn scan<const N: usize>(
        &mut self,
        now: Instant,
        scan: &Scan<N>,
    ) -> Result<(), RecordError> {
        let g = scan.geometry;
        let mut msg = std::mem::take(&mut self.scan_msg);
        msg.header.stamp = super::ros_msgs::Time::from_instant(scan.stamp);
        if msg.header.frame_id != topics::LASER {
            msg.header.frame_id = topics::LASER.to_owned();
        }
        msg.angle_min = g.angle_min;
        msg.angle_increment = g.angle_increment;
        msg.angle_max = g.angle(N.saturating_sub(1));
        msg.range_min = g.range_min;
        msg.range_max = g.range_max;
        msg.ranges.clear();
        msg.ranges.extend_from_slice(scan.raw());
        let result = self.write(self.channels.scan, now, &msg);
        self.scan_msg = msg;
        self.scans += 1;
        result
    }

    /// A gyro sample the follower is about to take (`/imu`, `angular_velocity.z`
    /// in rad/s; orientation unknown).
    pub fn imu(&mut self, now: Instant, sample: Sample) -> Result<(), RecordError> {
        self.pose.advance(sample.stamp);
        self.pose.yaw_rate = f64::from(sample.value);
        let mut unknown = [0.0; 9];
        unknown[0] = -1.0;
        let msg = Imu {
            header: Header::new(sample.stamp, topics::BASE_LINK),
            orientation_covariance: unknown,
            angular_velocity: Vector3 {
                x: 0.0,
                y: 0.0,
                z: f64::from(sample.value),
            },
            linear_acceleration_covariance: unknown,
            ..Default::default()
        };
        self.write(self.channels.imu, now, &msg)
    }

    /// A wheel-speed sample the follower is about to take (`/odom`,
    /// `twist.twist.linear.x` in m/s, with the dead-reckoned pose).
    pub fn odom(&mut self, now: Instant, sample: Sample) -> Result<(), RecordError> {
        self.pose.advance(sample.stamp);
        self.pose.speed = f64::from(sample.value);
        let p = self.pose;
        let msg = Odometry {
            header: Header::new(sample.stamp, topics::ODOM_FRAME),
            child_frame_id: topics::BASE_LINK.to_owned(),
            pose: PoseWithCovariance {
                pose: Pose {
                    position: Point {
                        x: p.x,
                        y: p.y,
                        z: 0.0,
                    },
                    orientation: Quaternion::from_yaw(p.yaw),
                },
                ..Default::default()
            },
            twist: TwistWithCovariance {
                twist: Twist::planar(f64::from(sample.value), 0.0),
                ..Default::default()
            },
        };
        self.write(self.channels.odom, now, &msg)
    }

    /// The command sent to the drive (`/cmd_vel`: `linear.x` m/s, `angular.z` rad/s).
    pub fn cmd(&mut self, now: Instant, command: DriveCommand) -> Result<(), RecordError> {
        let msg = Twist::planar(f64::from(command.speed), f64::from(command.yaw_rate));
        self.write(self.channels.cmd_vel, now, &msg)
    }

    /// The follower's report for a scan (`/row_estimate`), and with it the
    /// transforms `odom → base_link`, `base_link → laser`, `base_link → lane`,
    /// `base_link → row_left`, `base_link → row_right` on `/tf`.
    pub fn estimate(&mut self, now: Instant, report: &Report) -> Result<(), RecordError> {
        let msg = RowEstimateMsg::from_report(report, topics::BASE_LINK);
        self.write(self.channels.row_estimate, now, &msg)?;
        if !self.options.transforms {
            return Ok(());
        }
        let s = report.estimate.state;
        self.pose.advance(report.stamp);
        let p = self.pose;
        let stamp = report.stamp;
        let (phi, cte) = (f64::from(s.heading), f64::from(s.cte()));
        let (sin, cos) = phi.sin_cos();
        let rows_yaw = Quaternion::from_yaw(-phi);
        // A point `b` to the left across the rows, seen from the robot:
        // rotate (0, b) by the rows' direction in the robot frame, -phi.
        let across = |b: f64| Vector3 {
            x: b * sin,
            y: b * cos,
            z: 0.0,
        };
        let tf = |parent: &str, child: &str, translation: Vector3, rotation: Quaternion| {
            TransformStamped {
                header: Header::new(stamp, parent),
                child_frame_id: child.to_owned(),
                transform: Transform {
                    translation,
                    rotation,
                },
            }
        };
        let msg = TfMessage {
            transforms: vec![
                tf(
                    topics::ODOM_FRAME,
                    topics::BASE_LINK,
                    Vector3 {
                        x: p.x,
                        y: p.y,
                        z: 0.0,
                    },
                    Quaternion::from_yaw(p.yaw),
                ),
                tf(
                    topics::BASE_LINK,
                    topics::LASER,
                    Vector3::default(),
                    Quaternion::IDENTITY,
                ),
                tf(topics::BASE_LINK, topics::LANE, across(-cte), rows_yaw),
                tf(
                    topics::BASE_LINK,
                    topics::ROW_LEFT,
                    across(f64::from(s.d_left)),
                    rows_yaw,
                ),
                tf(
                    topics::BASE_LINK,
                    topics::ROW_RIGHT,
                    across(-f64::from(s.d_right)),
                    rows_yaw,
                ),
            ],
        };
        self.write(self.channels.tf, now, &msg)
    }

    /// The simulator's truth at a scan stamped `stamp` (`/ground_truth`, and
    /// `world → base_link_truth` on `/tf`).
    pub fn truth(
        &mut self,
        now: Instant,
        stamp: Instant,
        truth: &GroundTruth,
    ) -> Result<(), RecordError> {
        let msg = RowEstimateMsg::from_truth(stamp, truth.state, topics::BASE_LINK);
        self.write(self.channels.ground_truth, now, &msg)?;
        if !self.options.transforms {
            return Ok(());
        }
        let msg = TfMessage {
            transforms: vec![TransformStamped {
                header: Header::new(stamp, topics::WORLD),
                child_frame_id: topics::BASE_LINK_TRUTH.to_owned(),
                transform: Transform {
                    translation: Vector3 {
                        x: f64::from(truth.x),
                        y: f64::from(truth.y),
                        z: 0.0,
                    },
                    rotation: Quaternion::from_yaw(f64::from(truth.yaw)),
                },
            }],
        };
        self.write(self.channels.tf, now, &msg)
    }

    /// The follower was reset (start, intervention): a replay resets too.
    pub fn reset(&mut self, now: Instant) -> Result<(), RecordError> {
        self.pose.at = None;
        let msg = Header::new(now, topics::BASE_LINK);
        self.write(self.channels.reset, now, &msg)
    }

    /// The navigator's state (`None`: driving; else why it holds neutral),
    /// written to `/rowfollow/state` only when it changes.
    pub fn state(&mut self, now: Instant, stopped: Option<StopReason>) -> Result<(), RecordError> {
        self.field_state(now, stopped, None)
    }

    /// [`state`](Self::state) with the field layer's state after it, as
    /// `driving | in row 3/10` or `neutral: end of row | end of row`
    /// (`field` `None`: one lane, as `state`).
    pub fn field_state(
        &mut self,
        now: Instant,
        stopped: Option<StopReason>,
        field: Option<PilotState>,
    ) -> Result<(), RecordError> {
        if self.last_state == Some((stopped, field)) {
            return Ok(());
        }
        self.last_state = Some((stopped, field));
        let mut data = match stopped {
            None => "driving".to_owned(),
            Some(why) => format!("neutral: {why}"),
        };
        if let Some(f) = field {
            data.push_str(&format!(" | {f}"));
        }
        self.write(self.channels.state, now, &StringMsg { data })
    }

    /// Messages written so far.
    pub fn messages(&self) -> u64 {
        self.messages
    }

    /// Writes the last chunk and the summary section (indexes, statistics).
    /// Fails with the first error of any earlier call, if there was one.
    pub fn finish(self) -> Result<RecordingStats, RecordError> {
        self.finish_into_inner().map(|(stats, _)| stats)
    }

    /// [`finish`](Self::finish), handing back the output as well.
    pub fn finish_into_inner(mut self) -> Result<(RecordingStats, W), RecordError> {
        if let Some(e) = self.first_error.take() {
            return Err(e);
        }
        self.writer.finish()?;
        let mut out = self.writer.into_inner();
        out.flush().map_err(|e| RecordError::Io(e.to_string()))?;
        let bytes = out
            .stream_position()
            .map_err(|e| RecordError::Io(e.to_string()))?;
        let first = self.first_log_ns.unwrap_or(0);
        let stats = RecordingStats {
            messages: self.messages,
            scans: self.scans,
            bytes,
            duration_s: self.last_log_ns.saturating_sub(first) as f64 * 1e-9,
        };
        Ok((stats, out))
    }
}
