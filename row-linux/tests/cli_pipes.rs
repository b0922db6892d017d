//! A closed stdout (`row-follow … | true`, `| head -c1`) is not a crash: each
//! command stops quietly (or, for `drive`, drives on), never panics.
//! Loopback only; every wait is bounded.

use std::path::{Path, PathBuf};
use std::process::{Child, Command, Output, Stdio};
use std::time::{Duration, Instant};

use row_linux::scip::{emulator, EmulatorConfig};

mod drive_support;
mod support;
use drive_support::{duty, fake_pwm, lane_source, wait_for, NEUTRAL_NS};
use support::{assert_success, write_file};

fn bin() -> &'static str {
    env!("CARGO_BIN_EXE_row-follow")
}

/// A short lane: a run takes well under a second.
fn tiny_field(dir: &Path) -> PathBuf {
    write_file(dir, "tiny.toml", "name = \"tiny\"\nlength = 8\n")
}

/// Runs `args` with stdout a pipe whose reader is closed before the command
/// writes anything; returns what it did.
fn with_closed_stdout(args: &[&str]) -> Output {
    let mut child = Command::new(bin())
        .args(args)
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    drop(child.stdout.take());
    wait_bounded(child, Duration::from_secs(120))
}

fn wait_bounded(mut child: Child, limit: Duration) -> Output {
    let deadline = Instant::now() + limit;
    while child.try_wait().unwrap().is_none() {
        if Instant::now() > deadline {
            let _ = child.kill();
            panic!("still running after {limit:?}");
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    child.wait_with_output().unwrap()
}

fn assert_quiet_stop(args: &[&str], out: &Output) {
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!err.contains("panicked"), "{args:?}: {err}");
    assert_ne!(out.status.code(), Some(101), "{args:?}: {err}");
    assert!(
        matches!(out.status.code(), Some(0 | 1)),
        "{args:?}: {:?} {err}",
        out.status
    );
}

#[test]
fn sim_and_trial_stop_quietly_on_a_closed_stdout() {
    let dir = tempfile::tempdir().unwrap();
    let field = tiny_field(dir.path());
    let field = field.to_str().unwrap();
    let json = dir.path().join("out.json");
    // sim, then trial, each without and with JSON on stdout.
    let sim = ["sim", "--field", field, "--pipeline", "pl"];
    let trial = [
        "trial",
        "--field",
        field,
        "--pipelines",
        "pl",
        "--seeds",
        "1",
    ];
    let cases = [&sim[..], &trial[..]]
        .into_iter()
        .flat_map(|run| [run.to_vec(), [run, &["--json", "-"]].concat()]);
    for args in cases {
        let out = with_closed_stdout(&args);
        assert_quiet_stop(&args, &out);
    }
    // With stdout gone, the files asked for are still written.
    let args = [
        "sim",
        "--field",
        field,
        "--pipeline",
        "pl",
        "--json",
        json.to_str().unwrap(),
    ];
    let out = with_closed_stdout(&args);
    assert_quiet_stop(&args, &out);
    let doc: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    assert_eq!(doc["results"][0]["scenario"], "tiny");
}

#[test]
fn estimate_and_replay_stop_quietly_on_a_closed_stdout() {
    let dir = tempfile::tempdir().unwrap();
    let scans = format!(
        "{}/../examples/data/straight-lane.csv",
        env!("CARGO_MANIFEST_DIR")
    );
    let args = ["estimate", "--scans", scans.as_str()];
    assert_quiet_stop(&args, &with_closed_stdout(&args));

    let field = tiny_field(dir.path());
    let rec = dir.path().join("tiny.mcap");
    let out = Command::new(bin())
        .args([
            "sim",
            "--field",
            field.to_str().unwrap(),
            "--record",
            rec.to_str().unwrap(),
        ])
        .output()
        .unwrap();
    assert_success(&out);
    let rec = rec.to_str().unwrap();
    for args in [
        vec!["replay", rec],
        vec!["replay", rec, "--json", "-"],
        vec!["replay", rec, "--pipeline", "pl"],
    ] {
        let out = with_closed_stdout(&args);
        assert_quiet_stop(&args, &out);
    }
    // stdout and stderr both closed.
    let mut child = Command::new(bin())
        .args(["replay", rec])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    drop(child.stdout.take());
    drop(child.stderr.take());
    let status = wait_bounded(child, Duration::from_secs(60)).status;
    assert!(matches!(status.code(), Some(0 | 1)), "{status:?}");
}

#[test]
fn drive_keeps_driving_with_stdout_closed_and_ends_at_neutral() {
    let (dir, root) = fake_pwm();
    let source = lane_source(3, 20.0, 0.7);
    let emu = emulator::start(EmulatorConfig::new("127.0.0.1:0".parse().unwrap()), source).unwrap();
    let cfg = dir.path().join("drive.toml");
    std::fs::write(
        &cfg,
        format!(
            "pipeline = \"pl\"\ninfo_interval = 0.05\nimu = \"none\"\nencoders = \"none\"\n\
             [lidar]\naddress = \"127.0.0.1\"\nport = {}\nconnect_timeout = 0.5\n\
             [motors]\nroot = \"{}\"\nchip = 0\nleft_channel = 0\nright_channel = 1\n",
            emu.local_addr().port(),
            root.display()
        ),
    )
    .unwrap();
    let mut child = Command::new(bin())
        .args(["drive", "--config", cfg.to_str().unwrap()])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    drop(child.stdout.take());
    let driving = wait_for(&root, Duration::from_secs(10), |l, r| {
        l != NEUTRAL_NS && r != NEUTRAL_NS
    })
    .is_some();
    // Many info lines (every 50 ms) have met the closed pipe by now.
    std::thread::sleep(Duration::from_millis(500));
    let alive = child.try_wait().unwrap().is_none();
    let still_driving = wait_for(&root, Duration::from_secs(1), |l, r| {
        l != NEUTRAL_NS && r != NEUTRAL_NS
    })
    .is_some();
    let pid = child.id().to_string();
    let _ = Command::new("kill").args(["-TERM", &pid]).status();
    let out = wait_bounded(child, Duration::from_secs(5));
    emu.stop();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(driving, "never drove: {err}");
    assert!(alive, "drive exited on a closed stdout: {err}");
    assert!(still_driving, "stopped driving on a closed stdout: {err}");
    assert!(!err.contains("panicked"), "{err}");
    assert!(out.status.success(), "{:?}: {err}", out.status);
    assert_eq!(
        (duty(&root, 0), duty(&root, 1)),
        (Some(NEUTRAL_NS), Some(NEUTRAL_NS))
    );
}
