//! `row-follow drive` against the virtual UST-10LX and a temporary sysfs PWM
//! folder: it drives while scans flow, both outputs return to 1.5 ms within
//! 200 ms of the sensor going away, and it drives again when the sensor is
//! back. Loopback only; every wait is bounded.

use std::net::SocketAddr;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use row_linux::devices::sysfs_pwm::create_fake_pwm_chip;
use row_linux::scip::{emulator, EmulatorConfig, EmulatorHandle};
use row_linux::sim_scans::{Carrier, FieldScanSource};

const NEUTRAL_NS: u64 = 1_500_000;

/// Starts the emulator on `addr`; a port just freed by the previous emulator
/// may take a moment, so binding is retried for up to 5 s.
fn start_emulator(addr: SocketAddr) -> EmulatorHandle {
    let deadline = Instant::now() + Duration::from_secs(5);
    loop {
        let spec = row_sim::scenario("lane-a").unwrap();
        let source = FieldScanSource::new(
            &spec,
            3,
            Carrier::Centreline {
                start: 20.0,
                speed: 0.7,
            },
        );
        match emulator::start(EmulatorConfig::new(addr), source) {
            Ok(h) => return h,
            Err(e) if Instant::now() < deadline => {
                eprintln!("bind {addr}: {e}, retrying");
                std::thread::sleep(Duration::from_millis(100));
            }
            Err(e) => panic!("cannot start the emulator: {e}"),
        }
    }
}

fn duty(root: &Path, channel: u32) -> Option<u64> {
    let text =
        std::fs::read_to_string(root.join(format!("pwmchip0/pwm{channel}/duty_cycle"))).ok()?;
    text.trim().parse().ok()
}

/// Both duty cycles, ns. A plain file (unlike sysfs) can be read mid-write,
/// empty: such a read is retried.
fn both(root: &Path) -> Option<(u64, u64)> {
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
/// time it took, or `None` after `limit`.
fn wait_for(root: &Path, limit: Duration, pred: impl Fn(u64, u64) -> bool) -> Option<Duration> {
    let start = Instant::now();
    while start.elapsed() < limit {
        if let Some((l, r)) = both(root) {
            if pred(l, r) {
                return Some(start.elapsed());
            }
        }
        std::thread::sleep(Duration::from_millis(1));
    }
    None
}

struct Driver(Child);

impl Drop for Driver {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

fn config(dir: &Path, port: u16, root: &Path) -> PathBuf {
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

#[test]
fn outputs_go_neutral_when_the_sensor_stops_and_drive_again_when_it_returns() {
    let dir = tempfile::tempdir().unwrap();
    let root = dir.path().join("pwm");
    create_fake_pwm_chip(&root, 0, &[0, 1]).unwrap();

    let emu = start_emulator("127.0.0.1:0".parse().unwrap());
    let addr = emu.local_addr();
    let cfg = config(dir.path(), addr.port(), &root);
    let recording = dir.path().join("drive.mcap");
    let child = Command::new(env!("CARGO_BIN_EXE_row-follow"))
        .args([
            "drive",
            "--config",
            cfg.to_str().unwrap(),
            "--record",
            recording.to_str().unwrap(),
        ])
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let mut driver = Driver(child);

    // Neutral first (safe start), then driving once scans flow.
    let first = wait_for(&root, Duration::from_secs(5), |l, r| l > 0 && r > 0);
    assert!(first.is_some(), "outputs never written: {:?}", both(&root));
    let driving = wait_for(&root, Duration::from_secs(10), |l, r| {
        l != NEUTRAL_NS && r != NEUTRAL_NS
    });
    assert!(driving.is_some(), "never drove: {:?}", both(&root));

    // The sensor goes away: neutral within 200 ms.
    emu.stop();
    let neutral = wait_for(&root, Duration::from_secs(2), |l, r| {
        l == NEUTRAL_NS && r == NEUTRAL_NS
    });
    let took = neutral.expect("outputs stayed non-neutral after the sensor stopped");
    eprintln!("neutral {took:?} after the sensor stopped");
    assert!(
        took <= Duration::from_millis(200),
        "neutral only after {took:?}"
    );
    // And it stays neutral while the sensor is gone.
    std::thread::sleep(Duration::from_millis(300));
    assert_eq!(both(&root), Some((NEUTRAL_NS, NEUTRAL_NS)));

    // The sensor comes back on the same port: driving resumes.
    let emu = start_emulator(addr);
    let resumed = wait_for(&root, Duration::from_secs(10), |l, r| {
        l != NEUTRAL_NS && r != NEUTRAL_NS
    });
    assert!(resumed.is_some(), "did not resume: {:?}", both(&root));
    // Drive on for a second (about 40 scans) before stopping.
    std::thread::sleep(Duration::from_secs(1));
    assert!(
        wait_for(&root, Duration::from_millis(100), |l, r| l != NEUTRAL_NS
            && r != NEUTRAL_NS)
        .is_some(),
        "stopped driving with the sensor there: {:?}",
        both(&root)
    );

    // SIGTERM: a clean exit with neutral written.
    let pid = driver.0.id().to_string();
    assert!(Command::new("kill")
        .args(["-TERM", &pid])
        .status()
        .unwrap()
        .success());
    let deadline = Instant::now() + Duration::from_secs(5);
    let status = loop {
        if let Some(s) = driver.0.try_wait().unwrap() {
            break s;
        }
        assert!(Instant::now() < deadline, "drive did not exit on SIGTERM");
        std::thread::sleep(Duration::from_millis(10));
    };
    assert!(status.success(), "{status:?}");
    assert_eq!(both(&root), Some((NEUTRAL_NS, NEUTRAL_NS)));
    emu.stop();

    // The drive was recorded, and the recording replays.
    let out = Command::new(env!("CARGO_BIN_EXE_row-follow"))
        .args(["replay", recording.to_str().unwrap(), "--pipeline", "pl"])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let lines = String::from_utf8(out.stdout).unwrap();
    assert!(
        lines.lines().count() > 20,
        "only {} lines replayed: {lines}",
        lines.lines().count()
    );
}
