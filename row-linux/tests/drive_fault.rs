//! `row-follow drive` against the virtual UST-10LX and a temporary sysfs PWM
//! folder: it drives while scans flow, both outputs return to 1.5 ms within
//! 200 ms of the sensor going away, and it drives again when the sensor is
//! back. Loopback only; every wait is bounded.

use std::process::Command;
use std::time::Duration;

mod drive_support;
mod support;
use drive_support::{
    both, recorded_states, rig, spawn_drive, start_emulator, wait_for, NEUTRAL_NS,
};
use support::assert_success;

#[test]
fn outputs_go_neutral_when_the_sensor_stops_and_drive_again_when_it_returns() {
    let (dir, root, emu, cfg) = rig();
    let addr = emu.local_addr();
    let recording = dir.path().join("drive.mcap");
    let mut driver = spawn_drive(&cfg, &recording, false);

    // Neutral first (safe start), then driving once scans flow.
    let first = wait_for(&root, Duration::from_secs(5), |l, r| l > 0 && r > 0);
    assert!(first.is_some(), "outputs never written: {:?}", both(&root));
    let driving = wait_for(&root, Duration::from_secs(10), |l, r| {
        l != NEUTRAL_NS && r != NEUTRAL_NS
    });
    assert!(driving.is_some(), "never drove: {:?}", both(&root));

    // The sensor goes away: neutral within 200 ms.
    emu.stop();
    let neutral = wait_for(&root, Duration::from_secs(2), drive_support::neutral);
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
    let status = driver.terminate();
    assert!(status.success(), "{status:?}");
    assert_eq!(both(&root), Some((NEUTRAL_NS, NEUTRAL_NS)));
    emu.stop();

    // The recording says when and why the robot held neutral.
    let states = recorded_states(&recording);
    assert_eq!(
        states.first().map(String::as_str),
        Some("neutral: no scan yet")
    );
    // The sensor's going away is seen as its connection lost (or, first, as
    // scans going stale).
    let stale = states
        .iter()
        .position(|s| s == "neutral: device disconnected" || s == "neutral: scans are stale")
        .unwrap_or_else(|| panic!("the lost sensor is not recorded: {states:?}"));
    assert!(states[..stale].iter().any(|s| s == "driving"), "{states:?}");
    assert!(states[stale..].iter().any(|s| s == "driving"), "{states:?}");

    // The drive was recorded, and the recording replays.
    let out = Command::new(env!("CARGO_BIN_EXE_row-follow"))
        .args(["replay", recording.to_str().unwrap(), "--pipeline", "pl"])
        .output()
        .unwrap();
    assert_success(&out);
    let lines = String::from_utf8(out.stdout).unwrap();
    assert!(
        lines.lines().count() > 20,
        "only {} lines replayed: {lines}",
        lines.lines().count()
    );
}
