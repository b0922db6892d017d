//! The files in `deploy/`: the systemd unit starts `drive` after the network,
//! restarts it on failure and always ends with `row-follow neutral`; the
//! install script puts everything in place (into a temporary root here) and
//! keeps an edited configuration; the Foxglove layout shows the live view's
//! topics. `systemd-analyze verify` checks the unit where it is installed.

mod support;
use support::assert_success;

use std::path::{Path, PathBuf};
use std::process::Command;

fn deploy() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../deploy")
}

fn unit() -> String {
    std::fs::read_to_string(deploy().join("row-follow.service")).unwrap()
}

fn key<'a>(unit: &'a str, key: &str) -> Vec<&'a str> {
    unit.lines()
        .filter_map(|l| l.strip_prefix(key).and_then(|r| r.strip_prefix('=')))
        .collect()
}

#[test]
fn the_unit_starts_drive_after_the_network_and_always_ends_at_neutral() {
    let u = unit();
    assert_eq!(key(&u, "After"), ["network-online.target"]);
    assert_eq!(key(&u, "Wants"), ["network-online.target"]);
    assert_eq!(key(&u, "Restart"), ["on-failure"]);
    let start = key(&u, "ExecStart");
    assert_eq!(start.len(), 1);
    assert!(
        start[0].starts_with("/usr/local/bin/row-follow drive --config /etc/row-follow/drive.toml")
    );
    assert_eq!(
        key(&u, "ExecStopPost"),
        ["/usr/local/bin/row-follow neutral --config /etc/row-follow/drive.toml"]
    );
    // Observe mode unless /etc/default/row-follow says otherwise.
    assert_eq!(key(&u, "Environment"), ["ROW_FOLLOW_ARGS=--motors=off"]);
    assert_eq!(key(&u, "WantedBy"), ["multi-user.target"]);
    // A bound on open files, explicit and well above what drive needs.
    let nofile = key(&u, "LimitNOFILE");
    assert_eq!(nofile.len(), 1, "{nofile:?}");
    let n: u32 = nofile[0].parse().unwrap();
    assert!((256..=65_536).contains(&n), "{n}");
}

#[test]
fn install_puts_everything_in_place_and_keeps_an_edited_configuration() {
    let root = tempfile::tempdir().unwrap();
    let run = || {
        Command::new("sh")
            .arg(deploy().join("install.sh"))
            .arg(env!("CARGO_BIN_EXE_row-follow"))
            .arg(Path::new(env!("CARGO_MANIFEST_DIR")).join("config/terrasentia.toml"))
            .env("ROOT", root.path())
            .output()
            .unwrap()
    };
    let out = run();
    assert_success(&out);
    let r = root.path();
    let bin = r.join("usr/local/bin/row-follow");
    assert!(bin.is_file());
    let help = Command::new(&bin).arg("--help").output().unwrap();
    let help = String::from_utf8_lossy(&help.stdout);
    assert!(help.contains("check") && help.contains("neutral"), "{help}");
    assert_eq!(
        std::fs::read_to_string(r.join("etc/systemd/system/row-follow.service")).unwrap(),
        unit()
    );
    let args = std::fs::read_to_string(r.join("etc/default/row-follow")).unwrap();
    assert!(
        args.lines()
            .any(|l| l == "ROW_FOLLOW_ARGS=\"--motors off\""),
        "{args}"
    );
    // The installed configuration loads.
    let cfg = r.join("etc/row-follow/drive.toml");
    row_linux::config::load(&cfg).unwrap();

    // A second install keeps the edited files.
    std::fs::write(&cfg, "# edited\n").unwrap();
    let out = run();
    assert!(out.status.success());
    assert_eq!(std::fs::read_to_string(&cfg).unwrap(), "# edited\n");
    assert!(String::from_utf8_lossy(&out.stdout).contains("keeping"));

    // A missing binary is refused before anything is written.
    let out = Command::new("sh")
        .arg(deploy().join("install.sh"))
        .arg(r.join("no-such-binary"))
        .env("ROOT", r.join("other"))
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(!r.join("other").exists());
}

#[test]
fn systemd_accepts_the_unit() {
    let Ok(probe) = Command::new("systemd-analyze").arg("--version").output() else {
        eprintln!("systemd-analyze not installed: skipped");
        return;
    };
    assert!(probe.status.success());
    // The unit as installed, with the paths pointing at this build.
    let dir = tempfile::tempdir().unwrap();
    let cfg = dir.path().join("drive.toml");
    std::fs::copy(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("config/terrasentia.toml"),
        &cfg,
    )
    .unwrap();
    let text = unit()
        .replace(
            "/usr/local/bin/row-follow",
            env!("CARGO_BIN_EXE_row-follow"),
        )
        .replace("/etc/row-follow/drive.toml", cfg.to_str().unwrap());
    let path = dir.path().join("row-follow.service");
    std::fs::write(&path, text).unwrap();
    let out = Command::new("systemd-analyze")
        .arg("verify")
        .arg(&path)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success() && err.trim().is_empty(), "{err}");
}

#[test]
fn the_layout_shows_the_live_topics() {
    let text = std::fs::read_to_string(deploy().join("foxglove-layout.json")).unwrap();
    let layout: serde_json::Value = serde_json::from_str(&text).unwrap();
    let panels = layout["configById"].as_object().unwrap();
    let three_d = &panels["3D!rows"];
    assert_eq!(three_d["followTf"], "lidar");
    assert_eq!(three_d["topics"]["/scan"]["visible"], true);
    assert_eq!(three_d["topics"]["/rows"]["visible"], true);
    for topic in [
        "/row_estimate.cte",
        "/row_estimate.heading",
        "/cmd.speed",
        "/cmd.yaw_rate",
    ] {
        assert!(text.contains(topic), "{topic}");
    }
    assert_eq!(panels["RawMessages!state"]["topicPath"], "/state");
    // Every panel in the layout tree is configured.
    fn leaves(v: &serde_json::Value, out: &mut Vec<String>) {
        match v {
            serde_json::Value::String(s) => out.push(s.clone()),
            serde_json::Value::Object(o) => {
                for k in ["first", "second"] {
                    if let Some(c) = o.get(k) {
                        leaves(c, out);
                    }
                }
            }
            _ => {}
        }
    }
    let mut ids = Vec::new();
    leaves(&layout["layout"], &mut ids);
    assert_eq!(ids.len(), 5);
    for id in ids {
        assert!(panels.contains_key(&id), "{id}");
    }
}
