//! Whole-field mode on the robot: the `[field]` table of the drive
//! configuration (defaults, every key checked and named, unknown keys
//! refused), and `row-follow drive` with a turn pattern against the virtual
//! UST-10LX, reporting the field state on its info line and in its
//! recording. Loopback only; every wait is bounded.

use std::time::Duration;

use row_core::field::{TurnSide, TurnStep};
use row_core::FieldConfig;
use row_linux::config::{self, ConfigError, ConfigWarning};

mod drive_support;
use drive_support::{both, recorded_states, rig, spawn_drive, wait_for};

const DEVICES: &str = r#"
[lidar]
[imu]
[encoders]
[motors]
"#;

fn field(table: &str) -> Result<config::DriveConfig, ConfigError> {
    config::parse(&format!("{DEVICES}\n[field]\n{table}\n"))
}

#[test]
fn without_a_field_table_drive_follows_one_lane() {
    let c = config::parse(DEVICES).unwrap();
    assert_eq!(c.field, None);
    assert!(c.build_field_follower().unwrap().is_none());
}

#[test]
fn the_field_table_takes_lanes_pattern_and_the_turn_settings() {
    let c = field(
        r#"
lanes = 4
pattern = ["2L", "1r", "3R"]
headland = 4.0
turn_speed = 0.3
max_turn_radius = 0.5
phase_timeout = 20.0
max_back_up = 1.5
[field.row_end]
far = 4.0
open_travel = 0.7
"#,
    )
    .unwrap();
    let f = c.field.unwrap();
    assert_eq!(f.lanes, 4);
    assert_eq!(
        f.pattern.steps(),
        [
            TurnStep {
                lanes: 2,
                side: TurnSide::Left
            },
            TurnStep {
                lanes: 1,
                side: TurnSide::Right
            },
            TurnStep {
                lanes: 3,
                side: TurnSide::Right
            },
        ]
    );
    assert_eq!(f.headland, 4.0);
    assert_eq!(f.turn_speed, 0.3);
    assert_eq!(f.max_turn_radius, 0.5);
    assert_eq!(f.phase_timeout, 20.0);
    assert_eq!(f.max_back_up, 1.5);
    assert_eq!(f.row_end.far, 4.0);
    assert_eq!(f.row_end.open_travel, 0.7);
    // The lane width is the finder's; the rest keeps the defaults.
    let d = FieldConfig::default();
    assert_eq!(f.lane_width, c.follower.finder.nominal_lane_width);
    assert_eq!(f.clearance, d.clearance);
    assert_eq!(f.row_end.near, d.row_end.near);
    let ff = c.build_field_follower().unwrap().unwrap();
    assert_eq!(ff.planned_lanes(), 4);
    assert!(c.warnings.is_empty(), "{:?}", c.warnings);
}

#[test]
fn a_pattern_without_a_lane_count_drives_one_lane_per_turn_plus_one() {
    let c = field(r#"pattern = ["1L", "1R"]"#).unwrap();
    let f = c.field.unwrap();
    assert_eq!(f.lanes, 0);
    assert_eq!(
        c.build_field_follower().unwrap().unwrap().planned_lanes(),
        3
    );
    // A serpentine without a count drives one lane to its row end; a count
    // of 0 would never end.
    let c = field("first_turn = \"right\"").unwrap();
    assert_eq!(c.field.unwrap().lanes, 1);
    let e = field("lanes = 0").unwrap_err();
    assert_eq!(e.key(), Some("field.lanes"), "{e}");
    let c = field("lanes = 6\nfirst_turn = \"right\"").unwrap();
    assert_eq!(c.field.unwrap().pattern.serpentine_first, TurnSide::Right);
}

#[test]
fn bad_field_keys_are_named() {
    for (table, key) in [
        (r#"pattern = ["1L", "X"]"#, "field.pattern[1]"),
        (r#"pattern = ["0L"]"#, "field.pattern[0]"),
        ("lanes = 3\nfirst_turn = \"up\"", "field.first_turn"),
        ("lanes = 3\nturn_speed = -1.0", "field.turn_speed"),
        ("lanes = 3\nheadland = 0.0", "field.headland"),
        ("lanes = 3\nphase_timeout = 0.0", "field.phase_timeout"),
        ("lanes = 3\nmax_back_up = -1.0", "field.max_back_up"),
        ("lanes = 3\n[field.row_end]\nfar = 0.5", "field.row_end.far"),
    ] {
        let e = field(table).unwrap_err();
        assert_eq!(e.key(), Some(key), "{table}: {e}");
        assert!(e.to_string().contains(&format!("`{key}`")), "{e}");
        assert!(!e.to_string().contains('\n'), "one sentence: {e}");
    }
    for (table, key) in [
        ("lanes = 3\nturns = 2", "field.turns"),
        (
            "lanes = 3\n[field.row_end]\nfarr = 4.0",
            "field.row_end.farr",
        ),
    ] {
        let e = field(table).unwrap_err();
        assert!(matches!(e, ConfigError::Schema { .. }), "{e:?}");
        assert_eq!(e.key(), Some(key), "{e}");
    }
}

#[test]
fn the_headland_timeout_is_configurable() {
    let c = config::parse(&format!("{DEVICES}\n[timeouts]\nheadland = 45.0\n")).unwrap();
    assert_eq!(c.navigator.headland_timeout_us, 45_000_000);
    let c = config::parse(DEVICES).unwrap();
    assert_eq!(
        c.navigator.headland_timeout_us,
        row_hal::DEFAULT_HEADLAND_TIMEOUT_US
    );
    let e = config::parse(&format!("{DEVICES}\n[timeouts]\nheadland = -1.0\n")).unwrap_err();
    assert_eq!(e.key(), Some("timeouts.headland"), "{e}");
}

#[test]
fn field_mode_without_motion_sensors_is_warned_about() {
    let text = "imu = \"none\"\nencoders = \"none\"\n[lidar]\n[motors]\n[field]\nlanes = 3\n";
    let c = config::parse(text).unwrap();
    assert!(
        c.warnings
            .iter()
            .any(|w| matches!(w, ConfigWarning::FieldWithoutMotion { .. })),
        "{:?}",
        c.warnings
    );
}

#[test]
fn drive_with_a_pattern_reports_the_field_state() {
    let (dir, root, emu, cfg) = rig();
    let mut text = std::fs::read_to_string(&cfg).unwrap();
    text.push_str("\n[field]\nlanes = 3\npattern = [\"1L\", \"1R\"]\n");
    std::fs::write(&cfg, text).unwrap();
    let recording = dir.path().join("field.mcap");
    let mut driver = spawn_drive(&cfg, &recording, true);
    let driving = wait_for(&root, Duration::from_secs(10), drive_support::moving);
    assert!(driving.is_some(), "never drove: {:?}", both(&root));
    // A few info lines (every 0.5 s).
    std::thread::sleep(Duration::from_millis(1_600));
    // The operator's "go on" (SIGUSR1): in a row, the lane restarts.
    let pid = driver.0.id().to_string();
    assert!(std::process::Command::new("kill")
        .args(["-USR1", &pid])
        .status()
        .unwrap()
        .success());
    std::thread::sleep(Duration::from_millis(300));
    let again = wait_for(&root, Duration::from_secs(5), drive_support::moving);
    assert!(again.is_some(), "never drove again: {:?}", both(&root));
    std::thread::sleep(Duration::from_millis(300));
    let status = driver.terminate();
    assert!(status.success(), "{status:?}");
    emu.stop();

    let (stdout, stderr) = driver.output();
    assert!(stderr.contains("field mode: 3 lane(s)"), "{stderr}");
    let resumed = stderr
        .find("operator: resumed (in row 1/3), neutral until fresh data")
        .unwrap_or_else(|| panic!("no resume note: {stderr}"));
    assert!(
        stderr[resumed..].contains("fresh valid data, driving"),
        "{stderr}"
    );
    // Without a gyro and encoders the layer cannot turn, and says so.
    assert!(stderr.contains("[field] needs a gyro"), "{stderr}");
    // The existing fields, then the field state.
    let lines: Vec<_> = stdout
        .lines()
        .filter(|l| l.contains("v 0.70 m/s") && l.ends_with("| driving | in row 1/3"))
        .collect();
    assert!(lines.len() >= 2, "info lines:\n{stdout}");
    assert!(lines[0].contains(" ms old | d_left "), "{}", lines[0]);
    // The recording carries it on /rowfollow/state.
    let states = recorded_states(&recording);
    assert!(
        states.iter().any(|s| s == "driving | in row 1/3"),
        "{states:?}"
    );
    assert_eq!(
        states.first().map(String::as_str),
        Some("neutral: no scan yet | in row 1/3")
    );
}
