//! `row-follow estimate` as a user runs it.

mod support;
use support::{assert_success, json_lines, row_follow};

fn example() -> String {
    format!(
        "{}/../examples/data/straight-lane.csv",
        env!("CARGO_MANIFEST_DIR")
    )
}

#[test]
fn estimates_the_example_lane() {
    let out = row_follow()
        .args(["estimate", "--scans", &example()])
        .output()
        .unwrap();
    assert_success(&out);
    let lines = json_lines(out.stdout);
    assert_eq!(lines.len(), 40);
    for (k, l) in lines.iter().enumerate() {
        let keys: Vec<&str> = l.as_object().unwrap().keys().map(String::as_str).collect();
        assert_eq!(keys.len(), 5, "{keys:?}");
        assert!(l["valid_left"].as_bool().unwrap() && l["valid_right"].as_bool().unwrap());
        // The example robot starts 8 cm left of centre in a 0.76 m lane, nose 4°
        // to the right, drifting right at 0.7 m/s · sin 4° (stalk faces are ~1 cm
        // nearer than the row line).
        let drift = 0.7 * 0.025 * k as f64 * (4f64).to_radians().sin();
        let d_left = l["d_left"].as_f64().unwrap();
        let d_right = l["d_right"].as_f64().unwrap();
        let heading = l["heading"].as_f64().unwrap();
        assert!(
            (d_left - (0.30 + drift - 0.012)).abs() < 0.03,
            "scan {k}: {l}"
        );
        assert!(
            (d_right - (0.46 - drift - 0.012)).abs() < 0.03,
            "scan {k}: {l}"
        );
        assert!(
            (heading - (-4f64).to_radians()).abs() < 2f64.to_radians(),
            "scan {k}: {l}"
        );
    }
}

fn write_temp(name: &str, text: &str) -> std::path::PathBuf {
    let dir = std::env::temp_dir().join(format!("rowfollow-cli-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

fn assert_bad_input(args: &[&str], expect: &str) {
    let out = row_follow().args(args).output().unwrap();
    assert_eq!(out.status.code(), Some(2), "{args:?}");
    assert!(out.stdout.is_empty(), "nothing printed for a bad file");
    let err = String::from_utf8(out.stderr).unwrap();
    assert_eq!(err.lines().count(), 1, "one sentence: {err}");
    assert!(err.contains(expect), "{err}");
}

#[test]
fn bad_files_exit_2_with_one_sentence() {
    let short = write_temp("short.csv", &vec!["1.0"; 1000].join(","));
    assert_bad_input(
        &["estimate", "--scans", short.to_str().unwrap()],
        "line 1: expected 1081 ranges, found 1000",
    );
    let mut fields = vec!["1.0".to_string(); 1081];
    fields[9] = "x".into();
    let good = vec!["1.0"; 1081].join(",");
    let bad = write_temp("bad.csv", &format!("{good}\n{}\n", fields.join(",")));
    assert_bad_input(
        &["estimate", "--scans", bad.to_str().unwrap()],
        "line 2: value 10",
    );
    assert_bad_input(
        &["estimate", "--scans", "/nonexistent/scans.csv"],
        "cannot read scan file /nonexistent/scans.csv",
    );
    let empty = write_temp("empty.csv", "\n\n");
    assert_bad_input(
        &["estimate", "--scans", empty.to_str().unwrap()],
        "holds no scans",
    );
}

#[test]
fn usage_errors_exit_2() {
    let out = row_follow().args(["estimate"]).output().unwrap();
    assert_eq!(out.status.code(), Some(2));
    let out = row_follow().args(["no-such-command"]).output().unwrap();
    assert_eq!(out.status.code(), Some(2));
}
