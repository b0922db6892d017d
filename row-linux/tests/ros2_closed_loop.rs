//! `row-follow ros2` in closed loop with `row-follow sim --ros2` over
//! loopback DDS: two processes, the node on simulated time, the world in
//! lockstep with its commands. On lane-b (220 m, 13 gaps) with `pl-ekf`
//! the run must end the lane with as many interventions as the in-process
//! run of the same seed, give or take one (DDS delivers the gyro, odometry
//! and scan topics through separate readers, so a motion sample can reach
//! the node just after its scan), and the node's estimate must be scored
//! (the accuracy close to the in-process run's).
//!
//! Every participant is limited to 127.0.0.1 (`ROS_LOCALHOST_ONLY=1`) on a
//! domain of its own; both processes are killed at the deadline.
#![cfg(all(feature = "sim", feature = "ros2"))]

use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use row_sim::{run, suite, PipelineName, RunOptions};

/// The whole test (the world waits for each command, so its wall time is
/// the round trips: about a minute on an idle 2-core machine).
const DEADLINE: Duration = Duration::from_secs(900);

struct Killed(Child);

impl Drop for Killed {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

fn row_follow(domain: u16) -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_row-follow"));
    c.env("ROS_LOCALHOST_ONLY", "1")
        .env("ROS_DOMAIN_ID", domain.to_string())
        .env_remove("ROS_AUTOMATIC_DISCOVERY_RANGE");
    c
}

/// Waits for `child` to exit, polling every 50 ms; fails with `what` once
/// [`DEADLINE`] has passed since `start`.
fn wait_by_deadline(child: &mut Child, start: Instant, what: &str) -> std::process::ExitStatus {
    loop {
        if let Some(s) = child.try_wait().unwrap() {
            return s;
        }
        assert!(start.elapsed() < DEADLINE, "{what}");
        std::thread::sleep(Duration::from_millis(50));
    }
}

#[test]
fn the_node_drives_lane_b_from_the_ros2_world_as_the_in_process_run_does() {
    let seed = 1;
    let spec = suite::scenario("lane-b").unwrap();
    let local = run(
        &spec,
        &RunOptions {
            pipeline: PipelineName::PlEkf,
            seed,
            rate_hz: None,
            speed_mps: None,
            record_trace: false,
        },
    )
    .unwrap();

    let domain = 100 + (std::process::id() % 100) as u16;
    let dir = tempfile::tempdir().unwrap();
    let json = dir.path().join("ros2.json");
    let node = Killed(
        row_follow(domain)
            .args([
                "ros2",
                "--pipeline",
                "pl-ekf",
                "--ros-args",
                "-p",
                "use_sim_time:=true",
            ])
            .stdout(Stdio::null())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap(),
    );
    let mut world = Killed(
        row_follow(domain)
            .args(["sim", "--ros2", "--field", "lane-b", "--pipeline", "pl-ekf"])
            .args(["--seed", &seed.to_string(), "--json"])
            .arg(&json)
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .unwrap(),
    );
    let start = Instant::now();
    let status = wait_by_deadline(&mut world.0, start, "the ROS 2 run did not end in time");
    assert!(status.success(), "sim --ros2 failed: {status:?}");
    // SIGINT: the node publishes a zero Twist and exits 0.
    let pid = nix::unistd::Pid::from_raw(node.0.id() as i32);
    nix::sys::signal::kill(pid, nix::sys::signal::Signal::SIGINT).unwrap();
    let mut node = node;
    let node_status = wait_by_deadline(&mut node.0, start, "the node did not stop on SIGINT");
    assert!(node_status.success(), "the node's exit: {node_status:?}");

    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    let r = &v["results"][0];
    let remote = r["interventions"]["total"].as_u64().unwrap();
    let here = u64::from(local.interventions.total);
    assert!(
        remote.abs_diff(here) <= 1,
        "interventions over ROS 2 {remote}, in process {here}: {r}"
    );
    assert_eq!(r["end_of_lane"], 1, "{r}");
    let dist = r["distance_m"].as_f64().unwrap();
    assert!(
        (dist - local.distance_m).abs() < 5.0,
        "{dist} vs {}",
        local.distance_m
    );
    let rmse = r["rmse"]["d_left"]
        .as_f64()
        .unwrap_or_else(|| panic!("no estimate was scored: {r}"));
    assert!(
        (rmse - local.rmse.d_left).abs() < 0.01,
        "the node's estimate scored {rmse} m, in process {} m",
        local.rmse.d_left
    );
}
