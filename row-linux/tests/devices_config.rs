//! The drive configuration file: the shipped example, defaults, and every
//! class of mistake, each named by its key.

use std::time::Duration;

use row_core::{FollowerConfig, PipelineName};
use row_hal::{NavigatorConfig, SkidSteerMixer};
use row_linux::config::{self, ConfigError, ConfigWarning, DriveConfig};
use row_linux::devices::TickEdge;

const EXAMPLE: &str = include_str!("../config/terrasentia.toml");

const MINIMAL: &str = r#"
imu = "none"
encoders = "none"
[lidar]
[motors]
"#;

const FULL_DEVICES: &str = r#"
[lidar]
[imu]
[encoders]
[motors]
"#;

fn err(text: &str) -> ConfigError {
    match config::parse(text) {
        Ok(c) => panic!("accepted: {c:?}"),
        Err(e) => e,
    }
}

/// Parses `extra` added to a config with every device.
fn with(extra: &str) -> Result<DriveConfig, ConfigError> {
    config::parse(&format!("{extra}\n{FULL_DEVICES}"))
}

/// `extra` lines inside table `table` of a config with every device.
fn in_table(table: &str, extra: &str) -> Result<DriveConfig, ConfigError> {
    let text = FULL_DEVICES.replace(&format!("[{table}]\n"), &format!("[{table}]\n{extra}\n"));
    let text = if text.contains(&format!("[{table}]")) {
        text
    } else {
        format!("{text}\n[{table}]\n{extra}\n")
    };
    config::parse(&text)
}

fn assert_invalid(result: Result<DriveConfig, ConfigError>, key: &str) -> String {
    let e = result.expect_err("should be refused");
    assert!(
        matches!(e, ConfigError::Invalid { .. }),
        "{key}: expected an invalid value, got {e:?}"
    );
    assert_eq!(e.key(), Some(key), "{e}");
    let msg = e.to_string();
    assert!(msg.contains(&format!("`{key}`")), "{msg}");
    assert!(!msg.contains('\n'), "one sentence: {msg}");
    msg
}

#[test]
fn the_shipped_example_parses_as_documented() {
    let c = config::parse(EXAMPLE).unwrap();
    assert_eq!(c.pipeline, PipelineName::PlEkf);
    assert!(c.warnings.is_empty());
    assert_eq!(c.lidar.address.to_string(), "192.168.0.10:10940");
    assert_eq!(c.lidar.rate_hz, 40.0);
    let imu = c.imu.as_ref().unwrap();
    assert_eq!(imu.address, 0x28);
    assert_eq!(imu.sample_period_us, 10_000);
    assert_eq!(imu.bias.samples, 200);
    let enc = c.encoders.as_ref().unwrap();
    assert_eq!(
        (enc.left_lines.clone(), enc.right_lines.clone()),
        (vec![17], vec![27])
    );
    assert_eq!(enc.edge, TickEdge::Rising);
    assert_eq!(enc.ticks.ticks_per_rev, 90);
    assert_eq!(enc.debounce_us, 200);
    assert_eq!(c.motors.left.period_ns, 20_000_000);
    assert_eq!(c.motors.right.neutral_ns, 1_500_000);
    assert_eq!((c.motors.left.channel, c.motors.right.channel), (0, 1));
    assert!(!c.motors.left_ppm.settings().reversed && c.motors.right_ppm.settings().reversed);
    assert!((c.mixer.effective_track_width - 0.405).abs() < 1e-6);
    assert_eq!(c.navigator, NavigatorConfig::for_scan_rate(40.0));
    assert_eq!(c.info_interval, Duration::from_secs(1));
    // The example's row-core values are row-core's defaults.
    let d = FollowerConfig::default();
    let f = FollowerConfig::from(&c);
    assert_eq!(f.speed, d.speed);
    assert_eq!(f.ekf, d.ekf);
    assert_eq!(f.guidance, d.guidance);
    assert_eq!(f.pid, d.pid);
    assert_eq!(f.finder.nominal_lane_width, d.finder.nominal_lane_width);
    assert!((f.finder.max_line_tilt - d.finder.max_line_tilt).abs() < 1e-3);
    assert_eq!(NavigatorConfig::from(&c), c.navigator);
    assert_eq!(SkidSteerMixer::from(&c), c.mixer);
    c.build_follower().unwrap();
}

#[test]
fn the_example_loads_from_its_file() {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("config/terrasentia.toml");
    config::load(&path).unwrap();
    let missing = path.with_file_name("nope.toml");
    let e = config::load(&missing).unwrap_err();
    assert!(matches!(e, ConfigError::Read { .. }));
    assert!(e.to_string().contains("nope.toml"), "{e}");
}

#[test]
fn errors_in_a_file_name_the_file() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("robot.toml");
    std::fs::write(&path, format!("speed = -1\n{FULL_DEVICES}")).unwrap();
    let e = config::load(&path).unwrap_err();
    let msg = e.to_string();
    assert!(
        msg.contains("robot.toml") && msg.contains("`speed`"),
        "{msg}"
    );
    assert_eq!(e.key(), Some("speed"));
}

#[test]
fn without_motion_sensors_the_pipeline_is_pl_with_a_warning() {
    let c = config::parse(MINIMAL).unwrap();
    assert_eq!(c.pipeline, PipelineName::Pl);
    assert!(c.imu.is_none() && c.encoders.is_none());
    assert_eq!(
        c.warnings,
        vec![ConfigWarning::PipelineFallback {
            wanted: PipelineName::PlEkf,
            fallback: PipelineName::Pl,
            missing: "imu and encoders"
        }]
    );
    assert!(c.warnings[0].to_string().contains("running pl"));

    let text = MINIMAL.replace("encoders = \"none\"", "pipeline = \"pl-ekf\"\n[encoders]");
    let c = config::parse(&text).unwrap();
    assert_eq!(c.pipeline, PipelineName::Pl);
    assert_eq!(
        c.warnings,
        vec![ConfigWarning::PipelineFallback {
            wanted: PipelineName::PlEkf,
            fallback: PipelineName::Pl,
            missing: "imu"
        }]
    );

    // Asking for pl is no reason to warn.
    let c = config::parse(&format!("pipeline = \"pl\"\n{MINIMAL}")).unwrap();
    assert!(c.warnings.is_empty());
    // With both sensors the default is the paper's full system.
    assert_eq!(with("").unwrap().pipeline, PipelineName::PlEkf);
}

#[test]
fn the_timeouts_scale_with_the_scan_rate() {
    let c = in_table("lidar", "rate = 5.0").unwrap();
    assert_eq!(c.navigator, NavigatorConfig::for_scan_rate(5.0));
    assert_eq!(c.navigator.scan_timeout_us, 800_000);
    let c = in_table("timeouts", "scan = 0.3\nmotion = 0.2\nrow_loss = 2").unwrap();
    assert_eq!(
        (
            c.navigator.scan_timeout_us,
            c.navigator.motion_timeout_us,
            c.navigator.row_loss_timeout_us
        ),
        (300_000, 200_000, 2_000_000)
    );
    let c = in_table("lidar", "address = \"127.0.0.1\"\nport = 20940").unwrap();
    assert_eq!(c.lidar.address.to_string(), "127.0.0.1:20940");
}

#[test]
fn unknown_keys_are_named() {
    let e = err(&format!("sped = 0.7\n{FULL_DEVICES}"));
    assert!(matches!(e, ConfigError::Schema { .. }), "{e:?}");
    let msg = e.to_string();
    assert_eq!(e.key(), Some("sped"), "{msg}");
    assert!(msg.contains("unknown field `sped`"), "{msg}");

    let e = in_table("pid", "kq = 1.0").unwrap_err();
    let msg = e.to_string();
    assert_eq!(e.key(), Some("pid.kq"), "{msg}");
    assert!(msg.contains("`kq`") && msg.contains("line"), "{msg}");

    let e = in_table("imu", "adress = 0x28").unwrap_err();
    assert_eq!(e.key(), Some("imu.adress"), "{e}");
    assert!(e.to_string().contains("unknown field `adress`"), "{e}");

    let e = err(&format!("[gemoetry]\n{FULL_DEVICES}"));
    assert!(e.to_string().contains("gemoetry"), "{e}");
}

#[test]
fn wrong_types_are_named_with_their_key() {
    let e = in_table("lidar", "rate = \"fast\"").unwrap_err();
    assert!(matches!(e, ConfigError::Schema { .. }), "{e:?}");
    assert_eq!(e.key(), Some("lidar.rate"), "{e}");
    assert!(e.to_string().contains("line"), "{e}");

    let e = in_table("encoders", "left_lines = 17").unwrap_err();
    assert_eq!(e.key(), Some("encoders.left_lines"), "{e}");

    let e = in_table("ekf", "q = [0.1, 0.1]").unwrap_err();
    assert_eq!(e.key(), Some("ekf.q"), "{e}");

    let e = in_table("imu", "address = 300").unwrap_err();
    assert_eq!(e.key(), Some("imu.address"), "{e}");

    let e = err("imu = \"bno\"\n[lidar]\n[encoders]\n[motors]\n");
    assert_eq!(e.key(), Some("imu"), "{e}");
    assert!(e.to_string().contains("none"), "{e}");

    let e = err("imu = 3\n[lidar]\n[encoders]\n[motors]\n");
    assert_eq!(e.key(), Some("imu"), "{e}");
}

#[test]
fn missing_device_tables_are_named() {
    let e = err("encoders = \"none\"\n[lidar]\n[motors]\n");
    assert!(e.to_string().contains("`imu`"), "{e}");
    let e = err("imu = \"none\"\nencoders = \"none\"\n[motors]\n");
    assert!(e.to_string().contains("`lidar`"), "{e}");
}

#[test]
fn syntax_errors_give_the_line() {
    let e = err("speed = 0.7\n[lidar\n");
    assert!(
        matches!(e, ConfigError::Syntax { line: Some(2), .. }),
        "{e:?}"
    );
    assert!(e.to_string().starts_with("line 2:"), "{e}");
}

#[test]
fn non_finite_and_non_positive_values() {
    assert_invalid(with("speed = nan"), "speed");
    assert_invalid(with("speed = -0.1"), "speed");
    assert_invalid(with("info_interval = 0"), "info_interval");
    for (table, line, key) in [
        ("lidar", "rate = inf", "lidar.rate"),
        ("pid", "kp = -1", "pid.kp"),
        ("pid", "output_limit = 0", "pid.output_limit"),
        ("guidance", "b = 0", "guidance.b"),
        ("ekf", "r = [0.05, -0.05, 0.5]", "ekf.r"),
        ("ekf", "q_period = nan", "ekf.q_period"),
        ("geometry", "wheel_radius = 0", "geometry.wheel_radius"),
        ("geometry", "ticks_per_rev = 0", "geometry.ticks_per_rev"),
        ("imu", "bias_max_sd = 0", "imu.bias_max_sd"),
        ("encoders", "debounce = -0.001", "encoders.debounce"),
        ("prediction", "max_step = 0", "prediction.max_step"),
        ("timeouts", "motion = 0", "timeouts.motion"),
    ] {
        assert_invalid(in_table(table, line), key);
    }
}

#[test]
fn out_of_range_values() {
    let msg = assert_invalid(with("speed = 9"), "speed");
    assert!(msg.contains("got 9"), "{msg}");
    assert_invalid(with("speed = 1.5"), "speed"); // above max_wheel_speed
    for (table, line, key) in [
        ("lidar", "rate = 0.5", "lidar.rate"),
        ("lidar", "port = 0", "lidar.port"),
        ("finder", "lane_width = 10", "finder.lane_width"),
        ("finder", "bin_width = 0.001", "finder.bin_width"),
        ("finder", "min_points = 1", "finder.min_points"),
        ("finder", "max_line_tilt = 2", "finder.max_line_tilt"),
        (
            "geometry",
            "track_width_factor = 0.5",
            "geometry.track_width_factor",
        ),
        ("motors", "neutral_us = 3000", "motors.neutral_us"),
        ("imu", "bias_samples = 1", "imu.bias_samples"),
        ("imu", "sample_period = 5", "imu.sample_period"),
        ("encoders", "window = 1", "encoders.window"),
        ("encoders", "window = 17", "encoders.window"),
        ("timeouts", "row_loss = 100", "timeouts.row_loss"),
    ] {
        assert_invalid(in_table(table, line), key);
    }
}

#[test]
fn the_live_view_client_limit_is_4_unless_given_and_1_to_32() {
    assert_eq!(with("").unwrap().live_clients, 4);
    assert_eq!(in_table("live", "clients = 1").unwrap().live_clients, 1);
    assert_eq!(in_table("live", "clients = 32").unwrap().live_clients, 32);
    for bad in ["0", "33", "-1", "100000000000"] {
        let msg = assert_invalid(
            in_table("live", &format!("clients = {bad}")),
            "live.clients",
        );
        assert!(msg.contains("between 1 and 32"), "{msg}");
        assert!(msg.contains(&format!("got {bad}")), "{msg}");
    }
    let e = in_table("live", "client = 4").expect_err("an unknown key");
    assert_eq!(e.key(), Some("live.client"), "{e}");
}

#[test]
fn bad_names_and_addresses() {
    let msg = assert_invalid(with("pipeline = \"ekf\""), "pipeline");
    assert!(msg.contains("\"ekf\""), "{msg}");
    assert_invalid(in_table("encoders", "edge = \"up\""), "encoders.edge");
    assert_invalid(
        in_table("lidar", "address = \"hokuyo.local\""),
        "lidar.address",
    );
    let msg = assert_invalid(in_table("imu", "address = 0x30"), "imu.address");
    assert!(msg.contains("0x30"), "{msg}");
}

#[test]
fn inconsistent_values() {
    for (table, line, key) in [
        (
            "motors",
            "left_channel = 1\nright_channel = 1",
            "motors.right_channel",
        ),
        (
            "motors",
            "min_us = 1600\nneutral_us = 1500",
            "motors.neutral_us",
        ),
        ("motors", "period_us = 2500\nmax_us = 2500", "motors.max_us"),
        (
            "finder",
            "box_x_min = 1.0\nbox_x_max = 0.5",
            "finder.box_x_max",
        ),
        (
            "encoders",
            "left_lines = [17]\nright_lines = [17]",
            "encoders.right_lines",
        ),
        (
            "encoders",
            "left_lines = []\nright_lines = []",
            "encoders.left_lines",
        ),
        (
            "encoders",
            "min_interval = 0.5\ntimeout = 0.25",
            "encoders.min_interval",
        ),
    ] {
        assert_invalid(in_table(table, line), key);
    }
    // A scan timeout shorter than two scan periods would never let it drive.
    assert_invalid(
        config::parse(
            &FULL_DEVICES.replace("[lidar]", "[lidar]\nrate = 10\n[timeouts]\nscan = 0.1"),
        ),
        "timeouts.scan",
    );
    // The gyro and encoders must report well within the motion timeout.
    assert_invalid(in_table("timeouts", "motion = 0.03"), "timeouts.motion");
}

#[test]
fn the_finder_box_follows_the_lane_width_unless_given() {
    let c = in_table("finder", "lane_width = 1.0").unwrap();
    assert_eq!(c.follower.finder.nominal_lane_width, 1.0);
    assert_eq!(c.follower.finder.box_half_width, 1.0);
    let c = in_table("finder", "lane_width = 1.0\nbox_half_width = 0.8").unwrap();
    assert_eq!(c.follower.finder.box_half_width, 0.8);
    let c = with("").unwrap();
    assert_eq!(c.follower.finder, row_core::RowFinderConfig::default());
}

#[test]
fn follower_errors_quote_the_value_as_written() {
    let msg = assert_invalid(in_table("ekf", "r = [0.05, -0.05, 0.5]"), "ekf.r");
    assert!(msg.contains("got [0.05, -0.05, 0.5]"), "{msg}");
    let msg = assert_invalid(in_table("pid", "kp = -1"), "pid.kp");
    assert!(msg.contains("got -1"), "{msg}");
    // An array over several lines, with a comment, is quoted on one line.
    let msg = assert_invalid(
        in_table("ekf", "q = [\n  0.001, # left\n  -0.001,\n  0.01,\n]"),
        "ekf.q",
    );
    assert!(msg.contains("got [0.001, -0.001, 0.01]"), "{msg}");
    // A default that a given value makes impossible is named as the default.
    let msg = assert_invalid(in_table("finder", "box_x_min = 2.5"), "finder.box_x_max");
    assert!(msg.contains("got the default"), "{msg}");
}

#[test]
fn row_core_configs_deserialize_with_defaults_and_refuse_unknown_keys() {
    let f: FollowerConfig = toml::from_str("speed = 0.5\n[pid]\nkp = 3.0\n").unwrap();
    assert_eq!(f.speed, 0.5);
    assert_eq!(f.pid.kp, 3.0);
    assert_eq!(f.pid.ki, row_core::PidConfig::default().ki);
    assert_eq!(f.finder, row_core::RowFinderConfig::default());
    let f: FollowerConfig = toml::from_str("[finder]\nlane_width = 0.9\n").unwrap();
    assert_eq!(f.finder.nominal_lane_width, 0.9);
    let e = toml::from_str::<FollowerConfig>("[ekf]\nqq = [1.0, 1.0, 1.0]\n").unwrap_err();
    assert!(e.to_string().contains("unknown field `qq`"), "{e}");
}
