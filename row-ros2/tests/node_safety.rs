//! The node in a thread and a peer (the simulator's world publishers) over
//! loopback DDS on simulated time: the node stops for a clock set back and
//! for a scan stamped in the future, and drives again on good data; a
//! 10 Hz LiDAR whose rate the node learns from `scan_time` is not stopped
//! as stale. Every participant is on 127.0.0.1, on a domain of its own.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::Duration;

use row_core::{BeamGeometry, DriveCommand, Follower, FollowerConfig, Instant, PipelineName};
use row_hal::NavigatorConfig;
use row_ros2::args::RosArgs;
use row_ros2::node::{self, NodeSetup};
use row_ros2::world::World;

struct Node {
    stop: Arc<AtomicBool>,
    thread: Option<std::thread::JoinHandle<()>>,
}

impl Drop for Node {
    fn drop(&mut self) {
        self.stop.store(true, Ordering::Relaxed);
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}

fn args(domain: u16) -> RosArgs {
    let mut a = RosArgs {
        domain_id: domain,
        localhost_only: true,
        ..RosArgs::default()
    };
    a.params
        .insert("use_sim_time".into(), serde_yaml::Value::Bool(true));
    a.params
        .insert("cmd_vel_stamped".into(), serde_yaml::Value::Bool(true));
    a
}

fn start_node(domain: u16, rate_known: bool) -> (Node, World) {
    let stop = Arc::new(AtomicBool::new(false));
    let flag = Arc::clone(&stop);
    let thread = std::thread::spawn(move || {
        let args = args(domain);
        let params = row_ros2::params::read(&args).unwrap();
        let follower =
            Follower::for_pipeline(PipelineName::PlEkf, &FollowerConfig::for_lane_width(0.76))
                .unwrap();
        let mut quiet = |_: String| {};
        node::run(
            follower,
            NodeSetup {
                args: &args,
                params: &params,
                navigator: NavigatorConfig::for_scan_rate(40.0),
                rate_known,
                pipeline: "pl-ekf",
                stop: &flag,
                note: &mut quiet,
            },
        )
        .unwrap();
    });
    let node = Node {
        stop,
        thread: Some(thread),
    };
    let mut world_args = args(domain);
    world_args.params.clear();
    let world = World::new(&world_args, true).unwrap();
    world.publish_tf_static();
    assert!(
        world.wait_for_controller(Duration::from_secs(30)),
        "the node did not show up"
    );
    (node, world)
}

/// Publishes motion at `t` and, with `scan`, scan number `k` stamped
/// `scan_stamp`; returns the command answering the scan.
fn step(world: &mut World, t: Instant, scan: Option<(u64, Instant, f32)>) -> Option<DriveCommand> {
    world.publish_clock(t);
    world.publish_imu(t, 0.0);
    world.publish_odom(t, 0.5, (0.0, 0.0, 0.0));
    let (k, stamp, period) = scan?;
    world.drain_commands();
    let ranges = row_ros2::synthetic::lane_ranges(0.38, k);
    world.publish_scan(stamp, &ranges, &BeamGeometry::UST10LX, period);
    world
        .wait_command(stamp.min(t), Duration::from_secs(2))
        .map(|c| c.command)
}

/// The first command (of any stamp) within `limit` that satisfies `f`.
fn wait_for(
    world: &mut World,
    limit: Duration,
    f: impl Fn(DriveCommand) -> bool,
) -> Option<Duration> {
    let start = std::time::Instant::now();
    while start.elapsed() < limit {
        if let Some(c) = world.wait_command(Instant::ZERO, Duration::from_millis(5)) {
            if f(c.command) {
                return Some(start.elapsed());
            }
        }
    }
    None
}

fn drive_until_moving(world: &mut World, k0: u64, t0_ms: u64, scans: u64) -> (u64, u64) {
    let mut moving = 0;
    for k in 0..scans {
        let t = Instant::from_millis(t0_ms + 25 * k);
        let c = step(world, t, Some((k0 + k, t, 0.025)));
        if c.is_some_and(|c| c.speed > 0.0) {
            moving += 1;
        } else {
            moving = 0;
        }
    }
    (moving, t0_ms + 25 * scans)
}

#[test]
fn a_clock_set_back_and_a_future_scan_stop_the_robot_and_good_data_drive_again() {
    let domain = 20 + (std::process::id() % 60) as u16;
    let (_node, mut world) = start_node(domain, true);
    let (moving, t_ms) = drive_until_moving(&mut world, 0, 10_000, 60);
    assert!(
        moving >= 20,
        "the node drives on fresh data ({moving} scans moving)"
    );

    // The simulator restarts: its clock goes back 8 s and nothing else
    // comes yet. The node must not keep the last command.
    world.publish_clock(Instant::from_millis(t_ms - 8_000));
    let stopped = wait_for(&mut world, Duration::from_secs(2), |c| {
        c == DriveCommand::STOP
    });
    assert!(
        stopped.is_some(),
        "no zero Twist after the clock stepped back"
    );
    eprintln!(
        "zero Twist {:?} after the clock stepped back",
        stopped.unwrap()
    );
    // Data of the new timeline drive again.
    let (moving, t_ms) = drive_until_moving(&mut world, 100, t_ms - 8_000 + 25, 60);
    assert!(
        moving >= 20,
        "the new timeline drives ({moving} scans moving)"
    );

    // A scan stamped 5 s ahead: refused, the robot stops.
    let t = Instant::from_millis(t_ms);
    let c = step(
        &mut world,
        t,
        Some((500, Instant::from_millis(t_ms + 5_000), 0.025)),
    );
    assert_eq!(
        c,
        Some(DriveCommand::STOP),
        "a future-stamped scan stops the robot"
    );
    // ... and does not block the good scans that follow.
    let (moving, _) = drive_until_moving(&mut world, 600, t_ms + 25, 60);
    assert!(
        moving >= 20,
        "good scans after a future one drive ({moving})"
    );
}

#[test]
fn a_10_hz_lidar_is_not_stopped_by_a_40_hz_assumption() {
    let domain = 90 + (std::process::id() % 60) as u16;
    let (_node, mut world) = start_node(domain, false);
    // Motion every 10 ms, a scan every 100 ms (scan_time 0.1 s), 4 s.
    let mut answers = Vec::new();
    for i in 0..400u64 {
        let t = Instant::from_millis(10_000 + 10 * i);
        let scan = (i % 10 == 0).then_some((i / 10, t, 0.1));
        if let Some(c) = step(&mut world, t, scan) {
            answers.push(c);
        } else if scan.is_none() {
            std::thread::sleep(Duration::from_millis(1));
        }
    }
    assert_eq!(answers.len(), 40, "every scan answered");
    let stopped_late = answers.iter().skip(20).filter(|c| c.speed <= 0.0).count();
    assert_eq!(
        stopped_late, 0,
        "stopped for {stopped_late} of the last 20 scans: {answers:?}"
    );
}
