//! The simulator's side of ROS 2: a world that publishes a simulated
//! robot's `/clock`, `/scan`, `/imu/data`, `/odom` and `/tf_static` and
//! takes its drive command from `/cmd_vel` (Twist or TwistStamped), for
//! any ROS 2 row follower to be scored in rowfollow's fields.
//!
//! Frames: `base_link` (the robot, at the LiDAR's centre as rowfollow's
//! robot frame is), `laser` (the LiDAR, identity from `base_link`),
//! `imu_link`, and `odom` for the odometry's pose.

use std::time::Duration;

use ros2_client::{Client, Node, Publisher, ServiceMapping, ServiceTypeName, Subscription};
use row_core::{BeamGeometry, DriveCommand, Instant};
use rustdds::mio1::{Events, Interest, Poll, Token};

use crate::args::RosArgs;
use crate::dds;
use crate::msg::{
    Clock, Header, Imu, LaserScan, Odometry, Point, Pose, PoseWithCovariance, Quaternion,
    RowEstimate, TfMessage, Time, Transform, TransformStamped, TriggerRequest, TriggerResponse,
    Twist, TwistStamped, TwistWithCovariance, Vector3,
};
use crate::node::topics;

/// The robot's frame.
pub const BASE_FRAME: &str = "base_link";
/// The LiDAR's frame.
pub const SCAN_FRAME: &str = "laser";
/// The IMU's frame.
pub const IMU_FRAME: &str = "imu_link";
/// The odometry's fixed frame.
pub const ODOM_FRAME: &str = "odom";

enum CmdSub {
    Plain(Subscription<Twist>),
    Stamped(Subscription<TwistStamped>),
}

/// A command taken from `/cmd_vel`, with its stamp if it was stamped.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Command {
    /// Forward speed, m/s, and yaw rate, rad/s.
    pub command: DriveCommand,
    /// The TwistStamped's stamp.
    pub stamp: Option<Instant>,
}

/// The world's publishers and its `/cmd_vel` reader.
pub struct World {
    node: Node,
    clock: Publisher<Clock>,
    scan: Publisher<LaserScan>,
    imu: Publisher<Imu>,
    odom: Publisher<Odometry>,
    tf: Publisher<TfMessage>,
    cmd: CmdSub,
    estimate: Subscription<RowEstimate>,
    reset: Client<TriggerRequest, TriggerResponse>,
    poll: Poll,
    events: Events,
    cmd_topic: String,
    scan_topic: String,
}

impl World {
    /// A world on `args`' domain (topics remapped by `args`), reading
    /// TwistStamped on `/cmd_vel` if `stamped`.
    pub fn new(args: &RosArgs, stamped: bool) -> Result<World, String> {
        let context = dds::context(args)?;
        let mut node = dds::node(&context, "row_follow_sim")?;
        let create =
            |e: ros2_client::CreateError| format!("cannot create a reader or writer: {e:?}");
        let t = dds::topic::<Clock>(&mut node, &args.topic(topics::CLOCK), &dds::sensor_qos(1))?;
        let clock = node.create_publisher(&t, None).map_err(create)?;
        let scan_topic = args.topic(topics::SCAN);
        let t = dds::topic::<LaserScan>(&mut node, &scan_topic, &dds::sensor_qos(5))?;
        let scan = node.create_publisher(&t, None).map_err(create)?;
        let t = dds::topic::<Imu>(&mut node, &args.topic(topics::IMU), &dds::sensor_qos(10))?;
        let imu = node.create_publisher(&t, None).map_err(create)?;
        let t = dds::topic::<Odometry>(&mut node, &args.topic(topics::ODOM), &dds::sensor_qos(10))?;
        let odom = node.create_publisher(&t, None).map_err(create)?;
        let t = dds::topic::<TfMessage>(
            &mut node,
            &args.topic(topics::TF_STATIC),
            &dds::latched_qos(),
        )?;
        let tf = node.create_publisher(&t, None).map_err(create)?;
        let cmd_topic = args.topic(topics::CMD_VEL);
        let poll = Poll::new().map_err(|e| format!("cannot poll: {e}"))?;
        let io = |e: std::io::Error| format!("cannot poll a reader: {e}");
        let cmd = if stamped {
            let t = dds::topic::<TwistStamped>(&mut node, &cmd_topic, &dds::reliable_qos(10))?;
            let mut s: Subscription<TwistStamped> =
                node.create_subscription(&t, None).map_err(create)?;
            poll.registry()
                .register(&mut s, Token(0), Interest::READABLE)
                .map_err(io)?;
            CmdSub::Stamped(s)
        } else {
            let t = dds::topic::<Twist>(&mut node, &cmd_topic, &dds::reliable_qos(10))?;
            let mut s: Subscription<Twist> = node.create_subscription(&t, None).map_err(create)?;
            poll.registry()
                .register(&mut s, Token(0), Interest::READABLE)
                .map_err(io)?;
            CmdSub::Plain(s)
        };
        let t = dds::topic::<RowEstimate>(
            &mut node,
            &args.topic(topics::ESTIMATE),
            &dds::reliable_qos(10),
        )?;
        let estimate = node.create_subscription(&t, None).map_err(create)?;
        let qos = dds::reliable_qos(10);
        let reset = node
            .create_client::<TriggerRequest, TriggerResponse>(
                ServiceMapping::Enhanced,
                &dds::name(&args.topic(topics::RESET))?,
                &ServiceTypeName::new("std_srvs", "Trigger"),
                qos.clone(),
                qos,
            )
            .map_err(create)?;
        Ok(World {
            node,
            clock,
            scan,
            imu,
            odom,
            tf,
            cmd,
            estimate,
            reset,
            poll,
            events: Events::with_capacity(4),
            cmd_topic,
            scan_topic,
        })
    }

    /// Waits (at most `timeout`) until a node reads the scans and publishes
    /// commands; `false` if none showed up.
    pub fn wait_for_controller(&self, timeout: Duration) -> bool {
        let end = std::time::Instant::now() + timeout;
        while std::time::Instant::now() < end {
            if self.node.publisher_count(&self.cmd_topic) > 0
                && self.node.subscription_count(&self.scan_topic) > 0
            {
                // Discovery has seen both ends; give the matching a moment.
                std::thread::sleep(Duration::from_millis(300));
                return true;
            }
            std::thread::sleep(Duration::from_millis(20));
        }
        false
    }

    /// Publishes the LiDAR's mounting (identity: the robot frame is the
    /// LiDAR's) and the IMU's once, to be kept by transient-local readers.
    pub fn publish_tf_static(&self) {
        let at = |child: &str| TransformStamped {
            header: Header::new(Instant::ZERO, BASE_FRAME),
            child_frame_id: child.into(),
            transform: Transform::default(),
        };
        let _ = self.tf.publish(TfMessage {
            transforms: vec![at(SCAN_FRAME), at(IMU_FRAME)],
        });
    }

    /// Publishes the simulated time.
    pub fn publish_clock(&self, now: Instant) {
        let _ = self.clock.publish(Clock {
            clock: Time::from_instant(now),
        });
    }

    /// Publishes a scan taken at `stamp` (ranges in m, NaN or non-positive:
    /// no return, sent as +inf) of `geometry`, one every `period_s`.
    pub fn publish_scan(
        &self,
        stamp: Instant,
        ranges: &[f32],
        geometry: &BeamGeometry,
        period_s: f32,
    ) {
        let n = ranges.len();
        let (lo, hi) = (geometry.range_min, geometry.range_max);
        let _ = self.scan.publish(LaserScan {
            header: Header::new(stamp, SCAN_FRAME),
            angle_min: geometry.angle_min,
            angle_max: geometry.angle_min + geometry.angle_increment * n.saturating_sub(1) as f32,
            angle_increment: geometry.angle_increment,
            time_increment: 0.0,
            scan_time: period_s,
            range_min: lo,
            range_max: hi,
            ranges: ranges
                .iter()
                .map(|&r| {
                    if r.is_nan() || r > hi {
                        f32::INFINITY
                    } else if r < lo {
                        f32::NEG_INFINITY
                    } else {
                        r
                    }
                })
                .collect(),
            intensities: Vec::new(),
        });
    }

    /// Publishes a gyro sample (yaw rate, rad/s).
    pub fn publish_imu(&self, stamp: Instant, yaw_rate: f32) {
        let mut orientation_covariance = [0.0; 9];
        orientation_covariance[0] = -1.0;
        let _ = self.imu.publish(Imu {
            header: Header::new(stamp, IMU_FRAME),
            orientation: Quaternion::default(),
            orientation_covariance,
            angular_velocity: Vector3 {
                z: f64::from(yaw_rate),
                ..Vector3::default()
            },
            angular_velocity_covariance: [0.0; 9],
            linear_acceleration: Vector3::default(),
            linear_acceleration_covariance: [0.0; 9],
        });
    }

    /// Publishes an odometry sample (forward speed, m/s; pose x, y in m and
    /// yaw in rad).
    pub fn publish_odom(&self, stamp: Instant, speed: f32, pose: (f64, f64, f64)) {
        let _ = self.odom.publish(Odometry {
            header: Header::new(stamp, ODOM_FRAME),
            child_frame_id: BASE_FRAME.into(),
            pose: PoseWithCovariance {
                pose: Pose {
                    position: Point {
                        x: pose.0,
                        y: pose.1,
                        z: 0.0,
                    },
                    orientation: Quaternion::from_yaw(pose.2),
                },
                covariance: [0.0; 36],
            },
            twist: TwistWithCovariance {
                twist: Twist::planar(f64::from(speed), 0.0),
                covariance: [0.0; 36],
            },
        });
    }

    fn take_command(&mut self) -> Option<Command> {
        let of = |t: &Twist| DriveCommand {
            speed: t.linear.x as f32,
            yaw_rate: t.angular.z as f32,
        };
        match &self.cmd {
            CmdSub::Plain(s) => s.take().ok().flatten().map(|(t, _)| Command {
                command: of(&t),
                stamp: None,
            }),
            CmdSub::Stamped(s) => s.take().ok().flatten().map(|(t, _)| Command {
                command: of(&t.twist),
                stamp: t.header.stamp.to_instant(),
            }),
        }
    }

    /// Drops the commands received so far; returns the last one.
    pub fn drain_commands(&mut self) -> Option<Command> {
        let mut last = None;
        while let Some(c) = self.take_command() {
            last = Some(c);
        }
        last
    }

    /// The next command (with a stamp of at least `stamp` if the commands
    /// are stamped), waiting at most `timeout`.
    pub fn wait_command(&mut self, stamp: Instant, timeout: Duration) -> Option<Command> {
        let end = std::time::Instant::now() + timeout;
        loop {
            while let Some(c) = self.take_command() {
                if c.stamp.map_or(true, |s| s >= stamp) {
                    return Some(c);
                }
            }
            let left = end.checked_duration_since(std::time::Instant::now())?;
            let _ = self
                .poll
                .poll(&mut self.events, Some(left.min(Duration::from_millis(2))));
        }
    }

    /// The estimate for the scan stamped `stamp`, waiting at most `timeout`
    /// (older ones are dropped).
    pub fn wait_estimate(&mut self, stamp: Instant, timeout: Duration) -> Option<RowEstimate> {
        let end = std::time::Instant::now() + timeout;
        loop {
            while let Ok(Some((e, _))) = self.estimate.take() {
                match e.header.stamp.to_instant() {
                    Some(s) if s == stamp => return Some(e),
                    Some(s) if s > stamp => return None,
                    _ => {}
                }
            }
            if std::time::Instant::now() >= end {
                return None;
            }
            std::thread::sleep(Duration::from_micros(200));
        }
    }

    /// Asks the controller to restart its pilot (`/row_follow/reset`), waiting
    /// at most `timeout` for the answer; `false` if none came (a controller
    /// without the service).
    pub fn request_reset(&mut self, timeout: Duration) -> bool {
        let Ok(id) = self.reset.send_request(TriggerRequest::default()) else {
            return false;
        };
        let end = std::time::Instant::now() + timeout;
        while std::time::Instant::now() < end {
            if let Ok(Some((rid, r))) = self.reset.receive_response() {
                if rid == id {
                    return r.success;
                }
            }
            std::thread::sleep(Duration::from_micros(200));
        }
        false
    }
}
