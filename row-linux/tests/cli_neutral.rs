//! `row-follow neutral --config FILE` puts both outputs at 1.5 ms: on
//! channels left mid-command (as after a kill -9 of `drive`) and on channels
//! not set up yet. A missing PWM controller is a runtime failure (exit 1), a
//! bad configuration bad input (exit 2).

use std::path::Path;
use std::process::Command;

mod drive_support;
mod support;
use drive_support::{both, config, fake_pwm, NEUTRAL_NS};
use support::assert_success;

fn neutral(cfg: &Path) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_row-follow"))
        .args(["neutral", "--config", cfg.to_str().unwrap()])
        .output()
        .unwrap()
}

fn read(root: &Path, channel: u32, file: &str) -> String {
    std::fs::read_to_string(root.join(format!("pwmchip0/pwm{channel}/{file}")))
        .unwrap()
        .trim()
        .to_string()
}

#[test]
fn outputs_left_driving_are_put_back_to_neutral() {
    let (dir, root) = fake_pwm();
    // As `drive` leaves them when killed mid-run: 50 Hz, enabled, driving.
    for (ch, duty) in [(0, "1800000"), (1, "1250000")] {
        let d = root.join(format!("pwmchip0/pwm{ch}"));
        std::fs::write(d.join("period"), "20000000").unwrap();
        std::fs::write(d.join("duty_cycle"), duty).unwrap();
        std::fs::write(d.join("enable"), "1").unwrap();
    }
    let cfg = config(dir.path(), 1, &root);
    let out = neutral(&cfg);
    assert_success(&out);
    assert_eq!(both(&root), Some((NEUTRAL_NS, NEUTRAL_NS)));
    for ch in [0, 1] {
        assert_eq!(read(&root, ch, "enable"), "1");
        assert_eq!(read(&root, ch, "period"), "20000000");
    }
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("left output") && err.contains("at neutral (1.500 ms)"),
        "{err}"
    );
}

#[test]
fn channels_not_set_up_yet_are_opened_at_neutral() {
    let (dir, root) = fake_pwm();
    let cfg = config(dir.path(), 1, &root);
    let out = neutral(&cfg);
    assert_success(&out);
    assert_eq!(both(&root), Some((NEUTRAL_NS, NEUTRAL_NS)));
    assert_eq!(read(&root, 0, "period"), "20000000");
    assert_eq!(read(&root, 1, "enable"), "1");
}

#[test]
fn a_missing_controller_fails_and_a_bad_config_is_bad_input() {
    let dir = tempfile::tempdir().unwrap();
    let cfg = config(dir.path(), 1, &dir.path().join("no-pwm-here"));
    let out = neutral(&cfg);
    assert_eq!(out.status.code(), Some(1));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("left output") && err.contains("right output"),
        "{err}"
    );

    let bad = dir.path().join("bad.toml");
    std::fs::write(&bad, "speed = \"fast\"\n").unwrap();
    assert_eq!(neutral(&bad).status.code(), Some(2));
}
