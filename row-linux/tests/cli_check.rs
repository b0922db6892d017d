//! `row-follow check`: against the virtual UST-10LX and a temporary sysfs PWM
//! folder everything passes (exit 0) and the outputs are left at neutral;
//! with devices missing each failing one gets a FAIL line saying what to fix
//! (exit 1); a bad configuration is bad input (exit 2). Loopback only;
//! every wait is bounded.

use std::path::Path;
use std::process::{Command, Output};

use row_linux::scip::{emulator, EmulatorConfig, SensorParams};

mod drive_support;
use drive_support::{both, config, fake_pwm, lane_source, rig, NEUTRAL_NS};
mod support;
use support::temp_file;

fn check(cfg: &Path, extra: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_row-follow"))
        .args(["check", "--config", cfg.to_str().unwrap()])
        .args(extra)
        .output()
        .unwrap()
}

fn text(out: &Output) -> (String, String) {
    let o = String::from_utf8_lossy(&out.stdout).into_owned();
    let e = String::from_utf8_lossy(&out.stderr).into_owned();
    eprintln!("stdout:\n{o}\nstderr:\n{e}");
    (o, e)
}

fn line<'a>(stdout: &'a str, prefix: &str) -> &'a str {
    stdout
        .lines()
        .find(|l| l.starts_with(prefix))
        .unwrap_or_else(|| panic!("no line starting {prefix:?} in:\n{stdout}"))
}

/// A port nothing listens on.
fn closed_port() -> u16 {
    std::net::TcpListener::bind("127.0.0.1:0")
        .unwrap()
        .local_addr()
        .unwrap()
        .port()
}

#[test]
fn everything_configured_passes_and_only_neutral_is_written() {
    let (_dir, root, emu, cfg) = rig();
    let out = check(&cfg, &[]);
    let (stdout, _) = text(&out);
    assert_eq!(out.status.code(), Some(0));
    assert!(line(&stdout, "ok    motors left").contains("holding neutral 1.500 ms"));
    assert!(line(&stdout, "ok    motors right").contains("pwm1"));
    line(&stdout, "skip  imu");
    line(&stdout, "skip  encoders");
    line(&stdout, "ok    lidar: reachable");
    let g = line(&stdout, "ok    lidar geometry");
    assert!(g.contains("1081 steps of 0.250°, front at step 540"), "{g}");
    let rate = line(&stdout, "ok    lidar rate");
    let hz: f32 = rate
        .split("rate: ")
        .nth(1)
        .and_then(|r| r.split(' ').next())
        .and_then(|r| r.parse().ok())
        .unwrap();
    assert!((36.0..=44.0).contains(&hz), "{rate}");
    let rows = line(&stdout, "ok    rows");
    assert!(
        rows.contains("left row at 0.3") && rows.contains("right row at 0.3"),
        "{rows}"
    );
    assert!(!stdout.contains("FAIL"));
    assert_eq!(both(&root), Some((NEUTRAL_NS, NEUTRAL_NS)));
    emu.stop();
}

#[test]
fn each_missing_device_fails_with_what_to_fix() {
    let dir = tempfile::tempdir().unwrap();
    let port = closed_port();
    let text_cfg = format!(
        r#"
pipeline = "pl-ekf"

[lidar]
address = "127.0.0.1"
port = {port}
connect_timeout = 0.3

[imu]
bus = "{dir}/no-i2c-bus"

[encoders]
chip = "{dir}/no-gpiochip"

[motors]
root = "{dir}/no-pwm"
"#,
        dir = dir.path().display()
    );
    let cfg = dir.path().join("drive.toml");
    std::fs::write(&cfg, text_cfg).unwrap();
    let started = std::time::Instant::now();
    let out = check(&cfg, &["--wheels"]);
    let (stdout, stderr) = text(&out);
    assert_eq!(out.status.code(), Some(1));
    assert!(started.elapsed() < std::time::Duration::from_secs(20));
    let m = line(&stdout, "FAIL  motors left");
    assert!(
        m.contains("-> ") && m.contains("dtoverlay=pwm-2chan"),
        "{m}"
    );
    line(&stdout, "FAIL  motors right");
    let i = line(&stdout, "FAIL  imu");
    assert!(
        i.contains("no-i2c-bus") && i.contains("dtparam=i2c_arm=on"),
        "{i}"
    );
    let e = line(&stdout, "FAIL  encoders");
    assert!(e.contains("gpioinfo"), "{e}");
    // The encoders did not open: no wait for the wheels.
    assert!(!stdout.contains("wheels"), "{stdout}");
    let l = line(&stdout, "FAIL  lidar");
    assert!(
        l.contains(&format!("127.0.0.1:{port}")) && l.contains("ping 127.0.0.1"),
        "{l}"
    );
    assert!(stderr.contains("5 checks failed"), "{stderr}");
}

#[test]
fn a_sensor_with_another_geometry_is_named() {
    let (dir, root) = fake_pwm();
    let source = lane_source(1, 5.0, 0.5);
    let mut ec = EmulatorConfig::new("127.0.0.1:0".parse().unwrap());
    ec.params = SensorParams {
        model: "URG-04LX".into(),
        amin: 44,
        amax: 725,
        ares: 1024,
        afrt: 384,
        ..SensorParams::ust10lx()
    };
    let emu = emulator::start(ec, source).unwrap();
    let cfg = config(dir.path(), emu.local_addr().port(), &root);
    let out = check(&cfg, &[]);
    let (stdout, _) = text(&out);
    assert_eq!(out.status.code(), Some(1));
    let g = line(&stdout, "FAIL  lidar geometry");
    assert!(
        g.contains("682 steps") && g.contains("URG-04LX") && g.contains("AFRT 540"),
        "{g}"
    );
    // The motors still passed, at neutral.
    line(&stdout, "ok    motors left");
    assert_eq!(both(&root), Some((NEUTRAL_NS, NEUTRAL_NS)));
    emu.stop();
}

#[test]
fn a_bad_configuration_is_bad_input() {
    let (_dir, cfg) = temp_file(
        "drive.toml",
        "imu = \"none\"\nencoders = \"none\"\n[lidar]\nrate = -3\n[motors]\n",
    );
    let out = check(&cfg, &[]);
    assert_eq!(out.status.code(), Some(2));
    let (_, stderr) = text(&out);
    assert!(stderr.contains("lidar.rate"), "{stderr}");
    let out = check(&cfg, &["--wheels-timeout", "0"]);
    assert_eq!(out.status.code(), Some(2));
}
