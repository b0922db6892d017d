//! The node's path from a `/scan` to its `/cmd_vel`, and its CPU and
//! memory at 40 Hz: this binary runs the `row_follow` node in a child
//! process of its own (loopback only, a domain of its own) and is its peer:
//! 1081-beam scans at 40 Hz, the gyro at 100 Hz and the odometry at 50 Hz
//! of a straight lane, for `SECONDS` (default 20) of wall time.
//!
//! Printed: the node's own scan-arrival-to-publish percentiles (its
//! histogram, 10 µs bins), the peer's round trip from publishing a scan to
//! receiving the command stamped with it, the node process's CPU over the
//! streaming (`/proc/self/stat`) and its peak resident memory (`VmHWM`),
//! and the machine's load average.
//!
//! `cargo bench -p row-ros2 --bench node_latency [-- SECONDS]`

use std::io::BufRead;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant as Wall};

use row_core::{BeamGeometry, Follower, FollowerConfig, Instant, PipelineName};
use row_hal::NavigatorConfig;
use row_ros2::args::RosArgs;
use row_ros2::node::{self, NodeSetup};
use row_ros2::world::World;

fn wall_now() -> Instant {
    let d = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .unwrap_or_default();
    Instant::from_micros(d.as_micros() as u64)
}

/// The process's CPU time (user + system), s: `/proc/self/stat` counts in
/// the kernel's USER_HZ, 100 per second on Linux.
fn cpu_seconds() -> f64 {
    let stat = std::fs::read_to_string("/proc/self/stat").unwrap_or_default();
    let after = stat.rsplit_once(')').map_or("", |(_, r)| r);
    let f: Vec<&str> = after.split_whitespace().collect();
    let ticks = |i: usize| {
        f.get(i)
            .and_then(|v| v.parse::<f64>().ok())
            .unwrap_or(f64::NAN)
    };
    // Fields 14 and 15 of the line, 12 and 13 after the command's name.
    (ticks(11) + ticks(12)) / 100.0
}

fn vm_hwm_kb() -> u64 {
    std::fs::read_to_string("/proc/self/status")
        .unwrap_or_default()
        .lines()
        .find_map(|l| l.strip_prefix("VmHWM:"))
        .and_then(|v| v.trim().trim_end_matches("kB").trim().parse().ok())
        .unwrap_or(0)
}

fn ros_args(domain: u16, stamped: bool) -> RosArgs {
    let mut a = RosArgs {
        domain_id: domain,
        localhost_only: true,
        ..RosArgs::default()
    };
    if stamped {
        a.params
            .insert("cmd_vel_stamped".into(), serde_yaml::Value::Bool(true));
    }
    a
}

/// The node, until its stdin closes; reports on stdout.
fn node_process(domain: u16) {
    let args = ros_args(domain, true);
    let params = row_ros2::params::read(&args).expect("parameters");
    let follower =
        Follower::for_pipeline(PipelineName::Robust, &FollowerConfig::for_lane_width(0.76))
            .expect("follower");
    let stop = Arc::new(AtomicBool::new(false));
    let window = Arc::new(std::sync::Mutex::new((0.0f64, Wall::now(), 0.0f64, 0.0f64)));
    {
        let (stop, window) = (Arc::clone(&stop), Arc::clone(&window));
        std::thread::spawn(move || {
            let stdin = std::io::stdin();
            for line in stdin.lock().lines() {
                if line.map_or(true, |l| l.trim() == "go") {
                    let mut w = window.lock().unwrap();
                    w.0 = cpu_seconds();
                    w.1 = Wall::now();
                }
            }
            let mut w = window.lock().unwrap();
            w.2 = cpu_seconds() - w.0;
            w.3 = w.1.elapsed().as_secs_f64();
            stop.store(true, Ordering::Relaxed);
        });
    }
    let mut quiet = |_: String| {};
    let summary = node::run(
        follower,
        NodeSetup {
            args: &args,
            params: &params,
            navigator: NavigatorConfig::for_scan_rate(40.0),
            rate_known: true,
            pipeline: "robust",
            stop: &stop,
            note: &mut quiet,
        },
    )
    .expect("node");
    let w = *window.lock().unwrap();
    let (p50, p99) = summary.latency_ms.unwrap_or((f64::NAN, f64::NAN));
    println!(
        "{} {} {p50} {p99} {} {} {}",
        summary.scans,
        summary.refused,
        w.2,
        w.3,
        vm_hwm_kb()
    );
}

fn quantile(sorted: &[f64], q: f64) -> f64 {
    if sorted.is_empty() {
        return f64::NAN;
    }
    let rank = ((q * sorted.len() as f64).ceil() as usize).clamp(1, sorted.len());
    sorted[rank - 1]
}

fn main() {
    let argv: Vec<String> = std::env::args().collect();
    if let Some(i) = argv.iter().position(|a| a == "--node") {
        let domain = argv.get(i + 1).and_then(|d| d.parse().ok()).unwrap_or(0);
        node_process(domain);
        return;
    }
    let seconds: f64 = argv
        .iter()
        .skip(1)
        .filter(|a| !a.starts_with('-'))
        .find_map(|a| a.parse().ok())
        .unwrap_or(20.0);
    let domain = 150 + (std::process::id() % 80) as u16;
    let mut child = std::process::Command::new(std::env::current_exe().expect("exe"))
        .args(["--node", &domain.to_string()])
        .stdin(std::process::Stdio::piped())
        .stdout(std::process::Stdio::piped())
        .spawn()
        .expect("the node's process");
    let mut world = World::new(&ros_args(domain, false), true).expect("world");
    world.publish_tf_static();
    assert!(
        world.wait_for_controller(Duration::from_secs(30)),
        "the node did not show up"
    );
    let mut stdin = child.stdin.take().expect("stdin");
    use std::io::Write;
    writeln!(stdin, "go").expect("go");
    let geometry = BeamGeometry::UST10LX;
    let start = Wall::now();
    let (mut next_imu, mut next_odom, mut next_scan) = (0u64, 0u64, 0u64);
    let mut k = 0u64;
    let mut round_trips = Vec::new();
    let mut unanswered = 0u64;
    let end_us = (seconds * 1e6) as u64;
    loop {
        let t = start.elapsed().as_micros() as u64;
        if t >= end_us {
            break;
        }
        let now = wall_now();
        if t >= next_imu {
            world.publish_imu(now, 0.0);
            next_imu += 10_000;
        }
        if t >= next_odom {
            world.publish_odom(now, 0.7, (0.0, 0.0, 0.0));
            next_odom += 20_000;
        }
        if t >= next_scan {
            world.drain_commands();
            let ranges = row_ros2::synthetic::lane_ranges(0.38, k);
            k += 1;
            let sent = Wall::now();
            world.publish_scan(now, &ranges, &geometry, 0.025);
            match world.wait_command(now, Duration::from_millis(9)) {
                Some(_) => round_trips.push(sent.elapsed().as_secs_f64() * 1e3),
                None => unanswered += 1,
            }
            next_scan += 25_000;
        }
        let t = start.elapsed().as_micros() as u64;
        let next = next_imu.min(next_odom).min(next_scan);
        if next > t {
            std::thread::sleep(Duration::from_micros(next - t));
        }
    }
    drop(stdin);
    let out = child.wait_with_output().expect("the node's report");
    let report = String::from_utf8_lossy(&out.stdout);
    let f: Vec<f64> = report
        .split_whitespace()
        .map(|v| v.parse().unwrap_or(f64::NAN))
        .collect();
    let get = |i: usize| f.get(i).copied().unwrap_or(f64::NAN);
    round_trips.sort_by(f64::total_cmp);
    let load = std::fs::read_to_string("/proc/loadavg").unwrap_or_default();
    println!("node_latency: {k} scans at 40 Hz over {seconds} s (1081 beams, robust)");
    println!(
        "  node, scan taken to /cmd_vel published: p50 {:.3} ms, p99 {:.3} ms ({} scans, {} refused)",
        get(2),
        get(3),
        get(0),
        get(1)
    );
    println!(
        "  peer, scan published to its command received: p50 {:.3} ms, p99 {:.3} ms ({} answered, {unanswered} not within 9 ms)",
        quantile(&round_trips, 0.5),
        quantile(&round_trips, 0.99),
        round_trips.len()
    );
    println!(
        "  node process: CPU {:.2} s over {:.1} s = {:.1} % of one core; VmHWM {:.1} MiB",
        get(4),
        get(5),
        100.0 * get(4) / get(5),
        get(6) / 1024.0
    );
    println!("  load average: {}", load.trim());
}
