//! Rough edges a careless user finds: each is one sentence on stderr naming
//! the flag, key or file at fault, exit code 2, and a bad value is quoted
//! short however long it is.

use std::path::Path;
use std::process::Command;

fn row_follow(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_row-follow"))
        .args(args)
        .output()
        .unwrap()
}

/// Exit 2, nothing on stdout, one line on stderr containing every `expect`.
fn bad_input(args: &[&str], expect: &[&str]) -> String {
    let out = row_follow(args);
    let err = String::from_utf8(out.stderr).unwrap();
    assert_eq!(out.status.code(), Some(2), "{args:?}: {err}");
    assert!(out.stdout.is_empty(), "{args:?}");
    assert_eq!(err.lines().count(), 1, "one sentence: {err}");
    assert!(!err.contains("panicked"), "{err}");
    for e in expect {
        assert!(err.contains(e), "{e:?} not in: {err}");
    }
    err
}

fn write(dir: &Path, name: &str, text: &str) -> String {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p.to_str().unwrap().to_string()
}

#[test]
fn negative_rows_name_the_key() {
    let dir = tempfile::tempdir().unwrap();
    let f = write(dir.path(), "rows.toml", "rows = -1\n");
    bad_input(
        &["sim", "--field", &f],
        &[&f, "key `rows`", "from 2 to 64", "-1"],
    );
}

#[test]
fn rates_and_speeds_outside_the_sane_range_are_refused() {
    for (flag, value) in [
        ("--rate", "1e-30"),
        ("--rate", "0.5"),
        ("--rate", "1000"),
        ("--rate", "NaN"),
        ("--speed", "1e-30"),
        ("--speed", "5"),
    ] {
        bad_input(
            &["sim", "--field", "lane-a", flag, value],
            &[&format!("{flag} must lie between")],
        );
    }
    let err = bad_input(&["sim", "--field", "lane-a", "--rate", "1e-30"], &["1e-30"]);
    assert!(err.contains("1 and 100 Hz"), "{err}");
    let dir = tempfile::tempdir().unwrap();
    let f = write(dir.path(), "rate.toml", "[lidar]\nrate = 1e-30\n");
    bad_input(
        &["sim", "--field", &f],
        &["key `lidar.rate`", "between 1 and 100 Hz", "1e-30"],
    );
    let f = write(dir.path(), "speed.toml", "[robot]\nspeed = 1e-30\n");
    bad_input(&["trial", "--field", &f], &["key `robot.speed`"]);
}

#[test]
fn replaying_a_directory_says_it_is_one() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path().to_str().unwrap();
    let err = bad_input(&["replay", d], &[d, "is a directory", ".mcap"]);
    assert!(!err.contains("no such"), "{err}");
    // A ROS 2 bag directory: the file inside is pointed at.
    let bag = dir.path().join("bag");
    std::fs::create_dir(&bag).unwrap();
    write(&bag, "bag_0.mcap", "");
    bad_input(&["replay", bag.to_str().unwrap()], &["bag_0.mcap"]);
    // A missing file is still called missing.
    let missing = dir.path().join("none.mcap");
    bad_input(
        &["replay", missing.to_str().unwrap()],
        &["no such recording file"],
    );
}

#[test]
fn long_bad_values_are_quoted_short() {
    let dir = tempfile::tempdir().unwrap();
    let long = "v".repeat(200_000);
    let cut = format!("{}…", "v".repeat(40));
    let limit = 600;

    // Field files: an enumerated string, an unknown key, a broken value.
    for (name, text) in [
        ("border.toml", format!("border = \"{long}\"\n")),
        ("key.toml", format!("{long} = 1\n")),
        ("syntax.toml", format!("length = {long}\n")),
    ] {
        let f = write(dir.path(), name, &text);
        let err = bad_input(&["sim", "--field", &f], &[&f]);
        assert!(err.len() < limit, "{name}: {} bytes", err.len());
    }
    let f = write(dir.path(), "b.toml", &format!("border = \"{long}\"\n"));
    bad_input(&["sim", "--field", &f], &[&cut]);

    // Drive configurations: a bad string value and an unknown key; refused
    // before any device is touched.
    let tables = |address: &str| {
        format!(
            "imu = \"none\"\nencoders = \"none\"\n[lidar]\naddress = \"{address}\"\n\
             [motors]\nroot = \"/nonexistent\"\n"
        )
    };
    let good = tables("127.0.0.1");
    for (name, text) in [
        ("pipe.toml", format!("pipeline = \"{long}\"\n{good}")),
        ("unknown.toml", format!("{long} = 1\n{good}")),
        ("addr.toml", tables(&long)),
    ] {
        let f = write(dir.path(), name, &text);
        let err = bad_input(&["drive", "--config", &f], &[&f]);
        assert!(err.len() < limit, "{name}: {} bytes: {err}", err.len());
        assert!(err.contains('…'), "{name}: {err}");
    }

    // Scan files.
    let mut fields = vec!["1.0".to_string(); 1081];
    fields[5] = "v".repeat(30_000);
    let f = write(dir.path(), "scan.csv", &fields.join(","));
    let err = bad_input(&["estimate", "--scans", &f], &["line 1: value 6", &cut]);
    assert!(err.len() < limit, "{} bytes", err.len());
    // A line too long to be a scan is refused without being read whole.
    fields[5] = long.clone();
    let f = write(dir.path(), "line.csv", &fields.join(","));
    let err = bad_input(
        &["estimate", "--scans", &f],
        &["line 1: the line is longer than"],
    );
    assert!(err.len() < limit, "{} bytes", err.len());

    // A --field argument that is neither a scenario nor a file.
    // (one argument may be at most 128 kB)
    let arg = "v".repeat(100_000);
    let err = bad_input(
        &["sim", "--field", &arg],
        &["neither a built-in scenario", &cut],
    );
    assert!(err.len() < limit, "{} bytes", err.len());
}

#[test]
fn oversized_input_files_are_refused_unread() {
    let dir = tempfile::tempdir().unwrap();
    let big = format!("# {}\n", "c".repeat(2 << 20));
    let f = write(dir.path(), "big.toml", &big);
    bad_input(
        &["sim", "--field", &f],
        &[&f, "bytes a field file may have"],
    );
    bad_input(
        &["drive", "--config", &f],
        &[&f, "bytes a configuration may have"],
    );
    let d = dir.path().to_str().unwrap();
    bad_input(&["sim", "--field", d], &["is a directory"]);
    bad_input(&["drive", "--config", d], &["is a directory"]);
    bad_input(&["estimate", "--scans", d], &["is a directory"]);
}

#[test]
fn field_settings_out_of_range_state_the_accepted_range() {
    let dir = tempfile::tempdir().unwrap();
    let devices = "[lidar]\n[imu]\n[encoders]\n[motors]\n[field]\nlanes = 3\n";
    for (table, expect) in [
        (
            "[field.row_end]\nconfirm_scans = 4294967295\n",
            "key `field.row_end.confirm_scans` must be between 1 and 40 (got 4294967295)",
        ),
        (
            "entry_depth = 1e9\n",
            "key `field.entry_depth` must be between 0 and 2 m (got 1e9)",
        ),
        (
            "entry_scans = 0\n",
            "key `field.entry_scans` must be between 1 and 40 (got 0)",
        ),
        (
            "min_row_travel = 500.0\n",
            "key `field.min_row_travel` must be between 0 and 10 m (got 500.0)",
        ),
        (
            "phase_timeout = 1e30\n",
            "key `field.phase_timeout` must be above 0 and at most 60 s (got 1e30)",
        ),
        (
            "[field.row_end]\nfar = 0.5\n",
            "key `field.row_end.far` must be above 0 and at most 10 m, and beyond field.row_end.near (got 0.5)",
        ),
        (
            "[field.row_end]\nopen_travel = 4.0\n",
            "key `field.row_end.open_travel` must be above 0 and at most 10 m, and at most far - near (got 4.0)",
        ),
        (
            "turn_speed = -1.0\n",
            "key `field.turn_speed` must be above 0 and at most 2 m/s (got -1.0)",
        ),
    ] {
        let f = write(dir.path(), "drive.toml", &format!("{devices}{table}"));
        bad_input(&["check", "--config", &f], &[&f, expect]);
    }
    // Confirming a row must take less than the row-loss timeout at the
    // configured scan rate.
    let f = write(
        dir.path(),
        "slow.toml",
        "[lidar]\nrate = 5\n[imu]\n[encoders]\n[motors]\n[field]\nlanes = 3\n[field.row_end]\nconfirm_scans = 30\n",
    );
    bad_input(
        &["check", "--config", &f],
        &["key `field.row_end.confirm_scans` (30 scans, 6 s at lidar.rate = 5 Hz) must take less than timeouts.row_loss (4 s)"],
    );
}

#[test]
fn follower_settings_out_of_range_state_the_accepted_range() {
    let dir = tempfile::tempdir().unwrap();
    let devices = "[lidar]\n[imu]\n[encoders]\n[motors]\n";
    for (table, expect) in [
        ("speed = 6.0\n", "key `speed` must be between 0 and 5 m/s (got 6.0)"),
        (
            "[finder]\nlane_width = 5.0\n",
            "key `finder.lane_width` must be between 0.2 and 3 m (got 5.0)",
        ),
        (
            "[finder]\nmin_points = 1\n",
            "key `finder.min_points` must be at least 2 (got 1)",
        ),
        (
            "[finder]\ntrim_passes = 9\n",
            "key `finder.trim_passes` must be between 0 and 8 (got 9)",
        ),
        (
            "[finder]\nmax_line_tilt = 2.0\n",
            "key `finder.max_line_tilt` must be above 0 and at most 1.5708 rad (a right angle) (got 2.0)",
        ),
        (
            "[guidance]\nd_ref = 2.0\n",
            "key `guidance.d_ref` must be between -1 and 1 m (got 2.0)",
        ),
        (
            "[pid]\nkp = -1.0\n",
            "key `pid.kp` must be a finite number, 0 or more (got -1.0)",
        ),
        (
            "[pid]\noutput_limit = 0.0\n",
            "key `pid.output_limit` must be a finite number above 0 (got 0.0)",
        ),
    ] {
        let f = write(dir.path(), "drive.toml", &format!("{table}{devices}"));
        bad_input(&["check", "--config", &f], &[&f, expect]);
    }
}

#[test]
fn an_unknown_suite_lists_the_known_ones() {
    bad_input(
        &["trial", "--suite", "fre-2019"],
        &["fre-2019", "paper", "field", "fre"],
    );
}

#[test]
fn an_fre_task_drives_by_name() {
    let out = row_follow(&[
        "sim",
        "--field",
        "fre-2021-task3",
        "--seed",
        "5",
        "--json",
        "-",
    ]);
    let text = String::from_utf8(out.stdout).unwrap();
    assert_eq!(
        out.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let doc: serde_json::Value = serde_json::from_str(&text).unwrap();
    let v = &doc["results"][0];
    assert_eq!(v["fre"]["task"], "fre-2021-task3", "{text}");
    assert!(v["fre"]["distance_in_task_m"].as_f64().unwrap() > 0.0);
    assert!(v["lanes_completed"].as_u64().unwrap() > 0);
}
