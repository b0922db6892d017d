//! Shared pieces of the `drive` black-box tests: the virtual UST-10LX on a
//! simulated lane, a temporary sysfs PWM tree and its duty cycles, the drive
//! configuration, and a child process that is killed if a test fails.
#![allow(dead_code)]

use std::io::Read;
use std::net::SocketAddr;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use tempfile::TempDir;

use row_linux::devices::sysfs_pwm::create_fake_pwm_chip;
use row_linux::record::ros_msgs::{RosMessage, StringMsg};
use row_linux::scip::{emulator, EmulatorConfig, EmulatorHandle};
use row_linux::sim_scans::{Carrier, FieldScanSource};

/// The neutral pulse (1.5 ms) as a sysfs duty cycle, ns.
pub const NEUTRAL_NS: u64 = 1_500_000;

/// Starts the emulator on `addr`; a port just freed by the previous emulator
/// may take a moment, so binding is retried for up to 5 s.
pub fn start_emulator(addr: SocketAddr) -> EmulatorHandle {
    let deadline = Instant::now() + Duration::from_secs(5);
    loop {
        match emulator::start(EmulatorConfig::new(addr), lane_source(3, 20.0, 0.7)) {
            Ok(h) => return h,
            Err(e) if Instant::now() < deadline => {
                eprintln!("bind {addr}: {e}, retrying");
                std::thread::sleep(Duration::from_millis(100));
            }
            Err(e) => panic!("cannot start the emulator: {e}"),
        }
    }
}

/// Scans of the `lane-a` scenario (field seed `seed`) seen from a carrier
/// on the centreline that starts at `start` m and moves at `speed` m/s.
pub fn lane_source(seed: u64, start: f32, speed: f32) -> FieldScanSource {
    let spec = row_sim::scenario("lane-a").unwrap();
    FieldScanSource::new(&spec, seed, Carrier::Centreline { start, speed })
}

/// A temporary folder with a fake sysfs PWM chip 0 (channels 0 and 1) in
/// its `pwm/` subfolder; returns the folder and the PWM root.
pub fn fake_pwm() -> (TempDir, PathBuf) {
    let dir = tempfile::tempdir().unwrap();
    let root = dir.path().join("pwm");
    create_fake_pwm_chip(&root, 0, &[0, 1]).unwrap();
    (dir, root)
}

/// What most drive tests start from: a temporary folder with a fake PWM
/// tree (its root second), the emulator on a free loopback port, and a drive
/// configuration naming both (its path last). Keep the folder bound until
/// the test ends.
pub fn rig() -> (TempDir, PathBuf, EmulatorHandle, PathBuf) {
    let (dir, root) = fake_pwm();
    let emu = start_emulator("127.0.0.1:0".parse().unwrap());
    let cfg = config(dir.path(), emu.local_addr().port(), &root);
    (dir, root, emu, cfg)
}

pub fn duty(root: &Path, channel: u32) -> Option<u64> {
    let text =
        std::fs::read_to_string(root.join(format!("pwmchip0/pwm{channel}/duty_cycle"))).ok()?;
    text.trim().parse().ok()
}

/// Both duty cycles, ns. A plain file (unlike sysfs) can be read mid-write,
/// empty: such a read is retried.
pub fn both(root: &Path) -> Option<(u64, u64)> {
    (0..20).find_map(|_| {
        let d = (duty(root, 0), duty(root, 1));
        match d {
            (Some(l), Some(r)) => Some((l, r)),
            _ => {
                std::thread::sleep(Duration::from_micros(200));
                None
            }
        }
    })
}

/// Polls every millisecond until `pred` holds for both outputs; returns the
/// time it took, or `None` after `limit`. At least five polls are made
/// however long this thread is kept off the CPU (a loaded machine), so a
/// short window is never judged on no reading at all.
pub fn wait_for(root: &Path, limit: Duration, pred: impl Fn(u64, u64) -> bool) -> Option<Duration> {
    let start = Instant::now();
    let mut polls = 0;
    while polls < 5 || start.elapsed() < limit {
        polls += 1;
        if let Some((l, r)) = both(root) {
            if pred(l, r) {
                return Some(start.elapsed());
            }
        }
        std::thread::sleep(Duration::from_millis(1));
    }
    None
}

pub struct Driver(pub Child);

/// Starts `row-follow drive --config CONFIG --record RECORDING`, its output
/// piped (to be read) or discarded.
pub fn spawn_drive(config: &Path, recording: &Path, piped: bool) -> Driver {
    let out = || if piped { Stdio::piped() } else { Stdio::null() };
    let child = Command::new(env!("CARGO_BIN_EXE_row-follow"))
        .args(["drive", "--config"])
        .arg(config)
        .arg("--record")
        .arg(recording)
        .stdout(out())
        .stderr(out())
        .spawn()
        .unwrap();
    Driver(child)
}

impl Drop for Driver {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

pub fn config(dir: &Path, port: u16, root: &Path) -> PathBuf {
    let text = format!(
        r#"
pipeline = "pl"
speed = 0.7
info_interval = 0.5
imu = "none"
encoders = "none"

[lidar]
address = "127.0.0.1"
port = {port}
rate = 40.0
connect_timeout = 0.5

[motors]
root = "{root}"
chip = 0
left_channel = 0
right_channel = 1

[finder]
lane_width = 0.76
"#,
        root = root.display()
    );
    let path = dir.join("drive.toml");
    std::fs::write(&path, text).unwrap();
    path
}

impl Driver {
    /// Everything the (exited) drive wrote to its piped stdout and stderr,
    /// also shown on the test's stderr.
    pub fn output(&mut self) -> (String, String) {
        let (mut stdout, mut stderr) = (String::new(), String::new());
        let child = &mut self.0;
        child
            .stdout
            .take()
            .unwrap()
            .read_to_string(&mut stdout)
            .unwrap();
        child
            .stderr
            .take()
            .unwrap()
            .read_to_string(&mut stderr)
            .unwrap();
        eprintln!("stdout:\n{stdout}\nstderr:\n{stderr}");
        (stdout, stderr)
    }

    /// Sends SIGTERM and waits (at most 5 s) for a clean exit.
    pub fn terminate(&mut self) -> std::process::ExitStatus {
        let pid = self.0.id().to_string();
        assert!(Command::new("kill")
            .args(["-TERM", &pid])
            .status()
            .unwrap()
            .success());
        let deadline = Instant::now() + Duration::from_secs(5);
        loop {
            if let Some(s) = self.0.try_wait().unwrap() {
                return s;
            }
            assert!(Instant::now() < deadline, "drive did not exit on SIGTERM");
            std::thread::sleep(Duration::from_millis(10));
        }
    }
}

/// Both outputs at neutral.
pub fn neutral(l: u64, r: u64) -> bool {
    l == NEUTRAL_NS && r == NEUTRAL_NS
}

/// Both outputs written and commanding motion.
pub fn moving(l: u64, r: u64) -> bool {
    l > 0 && r > 0 && l != NEUTRAL_NS && r != NEUTRAL_NS
}

/// The navigator states a `drive --record` file holds on `/rowfollow/state`,
/// in order.
pub fn recorded_states(recording: &Path) -> Vec<String> {
    let bytes = std::fs::read(recording).unwrap();
    mcap::MessageStream::new(&bytes)
        .unwrap()
        .map(|m| m.unwrap())
        .filter(|m| m.channel.topic == "/rowfollow/state")
        .map(|m| StringMsg::decode(&m.data).unwrap().data)
        .collect()
}
