//! The `row_follow` node: a pilot (a row follower, or the field layer around
//! one) behind row-hal's Navigator, on ROS 2 topics.
//!
//! In: `/scan`, `/imu/data`, `/odom` (best effort), `/clock` with
//! `use_sim_time`, `/tf_static` (reliable, transient local). Out: `/cmd_vel`
//! (Twist, or TwistStamped with `cmd_vel_stamped`), `/row_follow/estimate`
//! after every scan the follower processed, `/diagnostics` once a second;
//! the service `/row_follow/resume` (std_srvs/srv/Trigger) in whole-field
//! mode. Topic names go through the `-r` remappings.
//!
//! Safety: every message becomes a device sample the Navigator judges (see
//! [`crate::devices`]), with header stamps read against the node's clock
//! (wall time, or `/clock`): a silent, late, frozen (repeated stamp or
//! identical ranges) or malformed input stops the robot as it does on the
//! robot's own devices. A malformed message — a stamp that is not a time, a
//! NaN rate, a frame that changed, a beam count that changed, a scan the
//! buffer cannot take, a stamp further ahead of the node's clock than a
//! scan may be old — is refused and named on `/diagnostics`. A clock that
//! steps back (more than [`CLOCK_STEP_US`]) restarts the pilot, stopped
//! until data of the new timeline come. Without a `scan_rate`, the
//! timeouts follow the first scans' own rate. `/cmd_vel`
//! is published after every scan, at once when the Navigator stops or
//! drives again, and otherwise repeated at `command_rate`, so a base with
//! its own command timeout also sees the stop. At exit a zero Twist.

use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

use ros2_client::{Publisher, ServiceMapping, ServiceTypeName, Subscription};
use row_core::{DriveCommand, Instant, Pilot, UST10LX_BEAMS};
use row_hal::{Navigator, NavigatorConfig, Sample, StopReason, Tick};
use rustdds::mio1::{Events, Interest, Poll, Token};

use crate::args::{RosArgs, NODE_NAME};
use crate::dds;
use crate::devices::{TopicLidar, TopicOdometry, TopicSamples, TwistDrive};
use crate::latency::Histogram;
use crate::msg::{
    self, Clock, DiagnosticArray, DiagnosticStatus, Header, Imu, KeyValue, LaserScan, Odometry,
    RowEstimate, TfMessage, Time, TriggerRequest, TriggerResponse, Twist, TwistStamped,
};
use crate::params::Params;
use crate::scan_map::{map_scan, Mount};
use crate::tf::{Rigid, Tree};

/// The topics the node uses, by their default names.
pub mod topics {
    /// LaserScans in.
    pub const SCAN: &str = "/scan";
    /// Imu in.
    pub const IMU: &str = "/imu/data";
    /// Odometry in.
    pub const ODOM: &str = "/odom";
    /// Clock in.
    pub const CLOCK: &str = "/clock";
    /// Static transforms in.
    pub const TF_STATIC: &str = "/tf_static";
    /// Commands out.
    pub const CMD_VEL: &str = "/cmd_vel";
    /// Row estimates out.
    pub const ESTIMATE: &str = "/row_follow/estimate";
    /// Diagnostics out.
    pub const DIAGNOSTICS: &str = "/diagnostics";
    /// The resume service.
    pub const RESUME: &str = "/row_follow/resume";
    /// The reset service: the pilot restarts as at start (a simulator's
    /// operator carried the robot on).
    pub const RESET: &str = "/row_follow/reset";
}

/// How the node runs besides its pilot.
pub struct NodeSetup<'a> {
    /// ROS arguments and environment.
    pub args: &'a RosArgs,
    /// The parameters.
    pub params: &'a Params,
    /// The Navigator's timeouts.
    pub navigator: NavigatorConfig,
    /// The LiDAR's rate was given (a parameter, a configuration): the
    /// timeouts stay as `navigator` has them. Otherwise they are set from
    /// the first scan's `scan_time` (or, where that is 0, from the gap
    /// between the first two scans' stamps).
    pub rate_known: bool,
    /// The pipeline's name, for the diagnostics.
    pub pipeline: &'a str,
    /// Ends the loop when set.
    pub stop: &'a AtomicBool,
    /// Messages for a person (the command line prints them).
    pub note: &'a mut dyn FnMut(String),
}

/// What a run did, at exit.
#[derive(Clone, Debug, Default)]
pub struct RunSummary {
    /// Scans taken.
    pub scans: u64,
    /// Scans refused as malformed.
    pub refused: u64,
    /// Time from taking a scan to publishing its `/cmd_vel`, ms: p50 and p99.
    pub latency_ms: Option<(f64, f64)>,
}

enum CmdVel {
    Plain(Publisher<Twist>),
    Stamped(Publisher<TwistStamped>),
}

/// A topic's first frame and message count.
#[derive(Default)]
struct Input {
    frame: Option<String>,
    count: u32,
    last_stamp: Option<Instant>,
}

impl Input {
    /// Checks `frame` against the first one seen.
    fn frame(&mut self, frame: &str) -> Result<(), String> {
        match &self.frame {
            None => {
                self.frame = Some(frame.to_owned());
                Ok(())
            }
            Some(f) if f == frame => Ok(()),
            Some(f) => Err(format!("frame_id changed from {f:?} to {frame:?}")),
        }
    }
}

impl Input {
    /// Counts a message and checks its stamp, its frame and that `value`
    /// (the field `name`) is finite.
    fn sample(&mut self, t: Time, frame: &str, name: &str, value: f64) -> Result<Sample, String> {
        self.count += 1;
        let stamp = stamp_of(t)?;
        self.frame(frame)?;
        if !value.is_finite() {
            return Err(format!("{name} is {value}"));
        }
        Ok(Sample {
            stamp,
            value: value as f32,
        })
    }
}

/// Pushes a checked sample into `samples` (noting its stamp in `input`), or
/// refuses the topic and returns the error.
fn deliver(
    checked: Result<Sample, String>,
    input: &mut Input,
    samples: &mut TopicSamples,
) -> Option<String> {
    match checked {
        Ok(s) => {
            input.last_stamp = Some(s.stamp);
            samples.push(s);
            None
        }
        Err(e) => {
            samples.refuse();
            Some(e)
        }
    }
}

fn stamp_of(t: Time) -> Result<Instant, String> {
    t.to_instant()
        .ok_or_else(|| format!("header stamp {}.{:09} s is not a time", t.sec, t.nanosec))
}

fn wall_now() -> Instant {
    let d = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .unwrap_or_default();
    Instant::from_micros(u64::try_from(d.as_micros()).unwrap_or(u64::MAX))
}

/// A reader of `name` with `qos`.
fn subscribe<M: 'static + msg::RosType + serde::de::DeserializeOwned>(
    node: &mut ros2_client::Node,
    name: &str,
    qos: &ros2_client::QosProfile,
) -> Result<Subscription<M>, String> {
    let t = dds::topic::<M>(node, name, qos)?;
    node.create_subscription(&t, None)
        .map_err(|e| format!("cannot create a reader of {name}: {e:?}"))
}

/// Refuses a scan (counted in `summary`) and returns what to tell the user.
fn refuse_scan(
    summary: &mut RunSummary,
    lidar: &mut TopicLidar,
    args: &RosArgs,
    e: &dyn std::fmt::Display,
) -> String {
    summary.refused += 1;
    lidar.refuse();
    format!("{}: {e}", args.topic(topics::SCAN))
}

/// A writer of `name` with reliable delivery (depth 10).
fn reliable_publisher<M: msg::RosType + serde::Serialize>(
    node: &mut ros2_client::Node,
    name: &str,
) -> Result<Publisher<M>, String> {
    let t = dds::topic::<M>(node, name, &dds::reliable_qos(10))?;
    node.create_publisher(&t, None)
        .map_err(|e| format!("cannot create a reader or writer: {e:?}"))
}

/// A std_srvs/srv/Trigger server on `name`.
fn trigger_server(
    node: &mut ros2_client::Node,
    name: &str,
) -> Result<ros2_client::Server<TriggerRequest, TriggerResponse>, String> {
    let qos = dds::reliable_qos(10);
    node.create_server::<TriggerRequest, TriggerResponse>(
        ServiceMapping::Enhanced,
        &dds::name(name)?,
        &ServiceTypeName::new("std_srvs", "Trigger"),
        qos.clone(),
        qos,
    )
    .map_err(|e| format!("cannot create the service {name}: {e:?}"))
}

/// A step back of the node's clock longer than this, µs, is taken as the
/// clock being set back (a wall clock stepped, a simulator or a bag
/// restarted): every stamp seen before belongs to another timeline.
pub const CLOCK_STEP_US: u64 = 1_000;

/// The LiDAR's rate a LaserScan's own `scan_time` (s) gives, if it is one
/// the node accepts (1 to 200 Hz).
pub fn rate_of_scan_time(scan_time: f32) -> Option<f32> {
    (scan_time.is_finite() && (0.005..=1.0).contains(&scan_time)).then(|| 1.0 / scan_time)
}

/// The LiDAR's rate two scan stamps `gap_us` apart give (1 to 200 Hz).
pub fn rate_of_gap(gap_us: u64) -> Option<f32> {
    (5_000..=1_000_000)
        .contains(&gap_us)
        .then(|| 1e6 / gap_us as f32)
}

/// Runs the node with `pilot` until `setup.stop` is set; publishes a zero
/// Twist last.
pub fn run<P: Pilot<UST10LX_BEAMS>>(pilot: P, setup: NodeSetup<'_>) -> Result<RunSummary, String> {
    let NodeSetup {
        args,
        params,
        navigator,
        rate_known,
        pipeline,
        stop,
        note,
    } = setup;
    let context = dds::context(args)?;
    let mut node = dds::node(&context, NODE_NAME)?;
    let create = |e: ros2_client::CreateError| format!("cannot create a reader or writer: {e:?}");

    let mut scan_sub: Subscription<LaserScan> =
        subscribe(&mut node, &args.topic(topics::SCAN), &dds::sensor_qos(5))?;
    let mut imu_sub: Subscription<Imu> =
        subscribe(&mut node, &args.topic(topics::IMU), &dds::sensor_qos(10))?;
    let mut odom_sub: Subscription<Odometry> =
        subscribe(&mut node, &args.topic(topics::ODOM), &dds::sensor_qos(10))?;
    let mut clock_sub: Subscription<Clock> =
        subscribe(&mut node, &args.topic(topics::CLOCK), &dds::sensor_qos(1))?;
    let mut tf_sub: Subscription<TfMessage> = subscribe(
        &mut node,
        &args.topic(topics::TF_STATIC),
        &dds::latched_qos(),
    )?;

    let cmd_name = args.topic(topics::CMD_VEL);
    let cmd_vel = if params.cmd_vel_stamped {
        let t = dds::topic::<TwistStamped>(&mut node, &cmd_name, &dds::reliable_qos(10))?;
        CmdVel::Stamped(node.create_publisher(&t, None).map_err(create)?)
    } else {
        let t = dds::topic::<Twist>(&mut node, &cmd_name, &dds::reliable_qos(10))?;
        CmdVel::Plain(node.create_publisher(&t, None).map_err(create)?)
    };
    let estimate_pub: Publisher<RowEstimate> =
        reliable_publisher(&mut node, &args.topic(topics::ESTIMATE))?;
    let diag_pub: Publisher<DiagnosticArray> =
        reliable_publisher(&mut node, &args.topic(topics::DIAGNOSTICS))?;
    let resume = trigger_server(&mut node, &args.topic(topics::RESUME))?;
    let reset = trigger_server(&mut node, &args.topic(topics::RESET))?;

    let mut poll = Poll::new().map_err(|e| format!("cannot poll: {e}"))?;
    let reg = poll.registry();
    let io = |e: std::io::Error| format!("cannot poll a reader: {e}");
    let sources: [&mut dyn rustdds::mio1::event::Source; 5] = [
        &mut scan_sub,
        &mut imu_sub,
        &mut odom_sub,
        &mut clock_sub,
        &mut tf_sub,
    ];
    for (k, source) in sources.into_iter().enumerate() {
        reg.register(source, Token(k), Interest::READABLE)
            .map_err(io)?;
    }
    let mut events = Events::with_capacity(16);

    let mut nav = Navigator::new(
        pilot,
        TopicLidar::default(),
        TopicSamples::default(),
        TopicOdometry::default(),
        TwistDrive::default(),
        navigator,
    );
    let mut sim_now: Option<Instant> = None;
    let now_of = |sim: Option<Instant>| {
        if params.use_sim_time {
            sim.unwrap_or(Instant::ZERO)
        } else {
            wall_now()
        }
    };
    nav.start(now_of(sim_now))
        .map_err(|e| format!("cannot command a stop: {e:?}"))?;
    note(format!(
        "node /{NODE_NAME} on domain {}{}: {pipeline} from {} to {}{}",
        args.domain_id,
        if args.localhost_only {
            " (loopback only)"
        } else {
            ""
        },
        args.topic(topics::SCAN),
        cmd_name,
        if params.cmd_vel_stamped {
            " (TwistStamped)"
        } else {
            ""
        }
    ));

    let mut tf = Tree::default();
    let (mut scan_in, mut imu_in, mut odom_in) =
        (Input::default(), Input::default(), Input::default());
    let mut beams: Option<usize> = None;
    let mut refusal: Option<String> = None;
    let mut summary = RunSummary::default();
    let mut repeated = 0u64;
    let mut latencies = Histogram::default();
    let mut last_now: Option<Instant> = None;
    // The LiDAR's rate still to be learnt: the first scan's stamp once seen.
    let mut rate_pending: Option<Option<Instant>> = (!rate_known).then_some(None);
    let mut commands = Commands {
        last_stopped: None,
        last_publish: None,
        repeat_us: (1e6 / params.command_rate.max(1.0)) as u64,
    };
    let mut last_tick: Option<Tick> = None;
    let mut next_diag = std::time::Instant::now();
    let mut diag_window = std::time::Instant::now();
    let mut scan_frame = String::new();
    let mut mount_source = "parameters";

    let publish_cmd = |cmd: DriveCommand, stamp: Instant, cmd_vel: &CmdVel| {
        let twist = Twist::planar(f64::from(cmd.speed), f64::from(cmd.yaw_rate));
        let _ = match cmd_vel {
            CmdVel::Plain(p) => p.publish(twist).map_err(|_| ()),
            CmdVel::Stamped(p) => p
                .publish(TwistStamped {
                    header: Header::new(stamp, &params.base_frame),
                    twist,
                })
                .map_err(|_| ()),
        };
    };

    while !stop.load(Ordering::Relaxed) {
        let _ = poll.poll(&mut events, Some(Duration::from_millis(5)));
        while let Ok(Some((c, _))) = clock_sub.take() {
            if let Some(t) = c.clock.to_instant() {
                sim_now = Some(t);
            }
        }
        let now = now_of(sim_now);
        if let Some(back) = last_now
            .and_then(|last| last.micros_since(now))
            .filter(|us| *us > CLOCK_STEP_US)
        {
            // The clock was set back: stamps from before lie in its future
            // and would look fresh. The pilot starts again, stopped until
            // data of the new timeline come.
            scan_in.last_stamp = None;
            imu_in.last_stamp = None;
            odom_in.last_stamp = None;
            let _ = nav.reset(now);
            refusal = Some(format!(
                "the node's clock stepped back {:.1} ms: stopped until fresh data",
                back as f64 * 1e-3
            ));
            publish_cmd(DriveCommand::STOP, now, &cmd_vel);
            commands.last_publish = Some(now);
            commands.last_stopped = None;
        }
        last_now = Some(now);
        while let Ok(Some((m, _))) = tf_sub.take() {
            for t in m.transforms {
                let tr = t.transform;
                let q = tr.rotation;
                if let Some(pose) = Rigid::checked(
                    [tr.translation.x, tr.translation.y, tr.translation.z],
                    [q.x, q.y, q.z, q.w],
                ) {
                    tf.insert(&t.header.frame_id, &t.child_frame_id, pose);
                }
            }
        }
        while let Ok(Some((m, _))) = imu_sub.take() {
            let checked = imu_in.sample(
                m.header.stamp,
                &m.header.frame_id,
                "angular_velocity.z",
                m.angular_velocity.z,
            );
            if let Some(e) = deliver(checked, &mut imu_in, nav.gyro_mut()) {
                refusal = Some(format!("{}: {e}", args.topic(topics::IMU)));
            }
        }
        while let Ok(Some((m, _))) = odom_sub.take() {
            let checked = odom_in.sample(
                m.header.stamp,
                &m.header.frame_id,
                "twist.twist.linear.x",
                m.twist.twist.linear.x,
            );
            if let Some(e) = deliver(checked, &mut odom_in, &mut nav.odometry_mut().0) {
                refusal = Some(format!("{}: {e}", args.topic(topics::ODOM)));
            }
        }
        let mut polled = false;
        let ahead_limit_us = nav.config().max_scan_age_us;
        while let Ok(Some((m, _))) = scan_sub.take() {
            let arrived = std::time::Instant::now();
            scan_in.count += 1;
            let frame = m.header.frame_id.trim_start_matches('/').to_owned();
            let checked = stamp_of(m.header.stamp).and_then(|stamp| {
                if let Some(ahead) = stamp.micros_since(now).filter(|a| *a > ahead_limit_us) {
                    // Taken as new, it would make every later scan look old.
                    return Err(format!(
                        "header stamp {:.1} ms ahead of the node's clock (at most {:.0} ms)",
                        ahead as f64 * 1e-3,
                        ahead_limit_us as f64 * 1e-3
                    ));
                }
                scan_in.frame(&m.header.frame_id)?;
                let n = m.ranges.len();
                if let Some(b) = beams.filter(|b| *b != n) {
                    return Err(format!("the beam count changed from {b} to {n}"));
                }
                beams = Some(n);
                Ok(stamp)
            });
            let stamp = match checked {
                Ok(s) => s,
                Err(e) => {
                    refusal = Some(refuse_scan(&mut summary, nav.lidar_mut(), args, &e));
                    let now = now_of(sim_now);
                    let tick = nav.poll(now);
                    commands.send(&tick, now, now, true, &|c, s| publish_cmd(c, s, &cmd_vel));
                    last_tick = Some(tick);
                    polled = true;
                    continue;
                }
            };
            if scan_in.last_stamp.is_some_and(|l| stamp <= l) {
                // The same scan again, or an older one: not new data.
                repeated += 1;
                continue;
            }
            scan_in.last_stamp = Some(stamp);
            if let Some(first) = rate_pending {
                let hz = rate_of_scan_time(m.scan_time).or_else(|| {
                    first
                        .and_then(|f| stamp.micros_since(f))
                        .and_then(rate_of_gap)
                });
                match hz {
                    Some(hz) => {
                        nav.set_config(NavigatorConfig::for_scan_rate(hz));
                        note(format!(
                            "the LiDAR scans at {hz:.1} Hz: a scan is stale after {:.0} ms",
                            nav.config().scan_timeout_us as f64 * 1e-3
                        ));
                        rate_pending = None;
                    }
                    None if first.is_some() => {
                        note(format!(
                            "the scans give no rate (scan_time {} s): timeouts for {:.1} Hz (-p scan_rate:=HZ sets them)",
                            m.scan_time,
                            1e6 / nav.config().scan_period_us.max(1) as f64
                        ));
                        rate_pending = None;
                    }
                    None => rate_pending = Some(Some(stamp)),
                }
            }
            let mount = if frame == params.base_frame {
                mount_source = "the base frame itself";
                Mount::default()
            } else if let Some(m) = tf
                .lookup(&params.base_frame, &frame)
                .and_then(|p| Mount::from_transform(p.t, p.q))
            {
                mount_source = "/tf_static";
                m
            } else {
                mount_source = "parameters";
                params.mount
            };
            scan_frame.clone_from(&frame);
            let buffer = nav.lidar_mut().buffer();
            match map_scan(&m, &mount, buffer) {
                Ok(_) => {
                    buffer.stamp = stamp;
                    buffer.sensor_stamp = None;
                    nav.lidar_mut().deliver();
                    summary.scans += 1;
                }
                Err(e) => {
                    refusal = Some(refuse_scan(&mut summary, nav.lidar_mut(), args, &e));
                }
            }
            let now = now_of(sim_now);
            let tick = nav.poll(now);
            polled = true;
            if let Some(step) = &tick.step {
                let e = step.report.estimate.state;
                let ms = &step.report.measurement;
                let _ = estimate_pub.publish(RowEstimate {
                    header: Header::new(stamp, &frame),
                    d_left: e.d_left,
                    d_right: e.d_right,
                    heading: e.heading,
                    cte: e.cte(),
                    lane_width: e.d_left + e.d_right,
                    valid_left: ms.valid_left,
                    valid_right: ms.valid_right,
                    reference_heading: step.report.reference_heading,
                    speed: tick.command.speed,
                    yaw_rate: tick.command.yaw_rate,
                    driving: tick.stopped.is_none(),
                    stop_reason: tick.stopped.map(|r| r.to_string()).unwrap_or_default(),
                    state: tick.state.to_string(),
                });
            }
            commands.send(&tick, now, stamp, true, &|c, s| publish_cmd(c, s, &cmd_vel));
            latencies.record(u64::try_from(arrived.elapsed().as_micros()).unwrap_or(u64::MAX));
            last_tick = Some(tick);
        }
        if !polled {
            let now = now_of(sim_now);
            let tick = nav.poll(now);
            commands.send(&tick, now, now, false, &|c, s| publish_cmd(c, s, &cmd_vel));
            if let Some(last) = last_tick.as_mut() {
                last.stopped = tick.stopped;
                last.command = tick.command;
                last.state = tick.state;
            } else {
                last_tick = Some(tick);
            }
        }
        while let Ok(Some((id, _req))) = resume.receive_request() {
            let now = now_of(sim_now);
            let response = if !params.field {
                TriggerResponse {
                    success: false,
                    message: "not in whole-field mode (-p field:=true): nothing to resume".into(),
                }
            } else {
                match nav.resume(now) {
                    Ok(true) => {
                        note(format!("operator: resumed ({})", nav.pilot().state()));
                        TriggerResponse {
                            success: true,
                            message: format!(
                                "resumed ({}), stopped until fresh data",
                                nav.pilot().state()
                            ),
                        }
                    }
                    Ok(false) => TriggerResponse {
                        success: false,
                        message: format!("nothing to resume ({})", nav.pilot().state()),
                    },
                    Err(e) => TriggerResponse {
                        success: false,
                        message: format!("resume failed: {e:?}"),
                    },
                }
            };
            let _ = resume.send_response(id, response);
        }
        while let Ok(Some((id, _req))) = reset.receive_request() {
            let now = now_of(sim_now);
            let response = match nav.reset(now) {
                Ok(()) => {
                    // The next scan is judged afresh, whatever its stamp.
                    scan_in.last_stamp = None;
                    TriggerResponse {
                        success: true,
                        message: "reset: stopped until fresh data".into(),
                    }
                }
                Err(e) => TriggerResponse {
                    success: false,
                    message: format!("reset failed: {e:?}"),
                },
            };
            let _ = reset.send_response(id, response);
        }
        if std::time::Instant::now() >= next_diag {
            let now = now_of(sim_now);
            let seconds = diag_window.elapsed().as_secs_f64().max(1e-3);
            diag_window = std::time::Instant::now();
            next_diag = diag_window + Duration::from_secs(1);
            let age = |s: Option<Instant>| {
                s.and_then(|s| now.micros_since(s)).map_or_else(
                    || "none".to_string(),
                    |us| format!("{:.1}", us as f64 * 1e-3),
                )
            };
            let (p50, p99) = (
                latencies.quantile_ms(0.5).unwrap_or(f64::NAN),
                latencies.quantile_ms(0.99).unwrap_or(f64::NAN),
            );
            let stopped = last_tick.as_ref().and_then(|t| t.stopped);
            let level = match stopped {
                None => msg::level::OK,
                Some(StopReason::NoScanYet | StopReason::EndOfRow) => msg::level::WARN,
                Some(_) => msg::level::ERROR,
            };
            let kv = |k: &str, v: String| KeyValue {
                key: k.into(),
                value: v,
            };
            let values = vec![
                kv("driving", stopped.is_none().to_string()),
                kv(
                    "stop_reason",
                    stopped.map(|r| r.to_string()).unwrap_or_default(),
                ),
                kv(
                    "state",
                    last_tick
                        .as_ref()
                        .map(|t| t.state.to_string())
                        .unwrap_or_default(),
                ),
                kv("pipeline", pipeline.to_owned()),
                kv(
                    "scan_rate_hz",
                    format!("{:.1}", f64::from(scan_in.count) / seconds),
                ),
                kv(
                    "imu_rate_hz",
                    format!("{:.1}", f64::from(imu_in.count) / seconds),
                ),
                kv(
                    "odom_rate_hz",
                    format!("{:.1}", f64::from(odom_in.count) / seconds),
                ),
                kv("scan_age_ms", age(scan_in.last_stamp)),
                kv("imu_age_ms", age(imu_in.last_stamp)),
                kv("odom_age_ms", age(odom_in.last_stamp)),
                kv("last_refusal", refusal.clone().unwrap_or_default()),
                kv("scans", summary.scans.to_string()),
                kv("scans_refused", summary.refused.to_string()),
                kv("scans_repeated", repeated.to_string()),
                kv("scan_frame", scan_frame.clone()),
                kv("lidar_mount_from", mount_source.to_owned()),
                kv("scan_to_cmd_vel_p50_ms", format!("{p50:.3}")),
                kv("scan_to_cmd_vel_p99_ms", format!("{p99:.3}")),
            ];
            let message = match stopped {
                None => "driving".to_string(),
                Some(StopReason::DeviceError(_)) => match &refusal {
                    Some(r) => format!("stopped: {r}"),
                    None => "stopped: a device error".into(),
                },
                Some(r) => format!("stopped: {r}"),
            };
            let _ = diag_pub.publish(DiagnosticArray {
                header: Header::new(now, ""),
                status: vec![DiagnosticStatus {
                    level,
                    name: format!("{NODE_NAME}: navigator"),
                    message,
                    hardware_id: NODE_NAME.into(),
                    values,
                }],
            });
            scan_in.count = 0;
            imu_in.count = 0;
            odom_in.count = 0;
        }
    }
    let _ = nav.stop();
    let now = now_of(sim_now);
    publish_cmd(DriveCommand::STOP, now, &cmd_vel);
    // Reliable delivery of the last zero needs the writer alive a moment.
    std::thread::sleep(Duration::from_millis(100));
    summary.latency_ms = latencies.quantile_ms(0.5).zip(latencies.quantile_ms(0.99));
    Ok(summary)
}

/// When `/cmd_vel` was last published, and with what stop.
struct Commands {
    last_stopped: Option<Option<StopReason>>,
    last_publish: Option<Instant>,
    repeat_us: u64,
}

impl Commands {
    /// Publishes `tick`'s command (stamped `stamp`) after a scan (`force`),
    /// when the Navigator stopped or drives again, or when it was last sent
    /// `repeat_us` ago.
    fn send(
        &mut self,
        tick: &Tick,
        now: Instant,
        stamp: Instant,
        force: bool,
        publish: &dyn Fn(DriveCommand, Instant),
    ) {
        let changed = self.last_stopped != Some(tick.stopped);
        let due = self.last_publish.map_or(true, |t| {
            now.micros_since(t).map_or(true, |d| d >= self.repeat_us)
        });
        if force || changed || due {
            let command = if tick.stopped.is_some() {
                DriveCommand::STOP
            } else {
                tick.command
            };
            publish(command, stamp);
            self.last_publish = Some(now);
            self.last_stopped = Some(tick.stopped);
        }
    }
}
