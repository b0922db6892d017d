//! Every registered pipeline works wherever a pipeline is chosen: `estimate`,
//! `sim`, `replay` and the drive configuration. A pipeline added to row-core's
//! registry is picked up here without touching this file.

use std::process::Command;

use row_core::PipelineName;

fn row_follow(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_row-follow"))
        .args(args)
        .output()
        .unwrap()
}

fn ok(args: &[&str]) -> String {
    let out = row_follow(args);
    assert!(
        out.status.success(),
        "{args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8(out.stdout).unwrap()
}

#[test]
fn estimate_runs_every_pipeline_on_recorded_scans() {
    let scans = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../examples/data/straight-lane.csv"
    );
    for &p in PipelineName::ALL {
        let text = ok(&["estimate", "--scans", scans, "--pipeline", p.as_str()]);
        let lines: Vec<serde_json::Value> = text
            .lines()
            .map(|l| serde_json::from_str(l).unwrap())
            .collect();
        assert!(lines.len() >= 10, "{p}: {} lines", lines.len());
        // The example lane is 0.76 m between stalk centres (the lines lie on
        // the stalks' near faces, 2–3 cm narrower): every pipeline finds it.
        let last = lines.last().unwrap();
        let width = last["d_left"].as_f64().unwrap() + last["d_right"].as_f64().unwrap();
        assert!((width - 0.76).abs() < 0.04, "{p}: lane width {width}");
        assert_eq!(last["valid_left"], true, "{p}");
    }
    let out = row_follow(&["estimate", "--scans", scans, "--pipeline", "nope"]);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    for &p in PipelineName::ALL {
        assert!(err.contains(p.as_str()), "the error lists {p}: {err}");
    }
}

#[test]
fn sim_and_replay_run_every_pipeline() {
    let dir = tempfile::tempdir().unwrap();
    let field = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../examples/fields/short-lane.toml"
    );
    for &p in PipelineName::ALL {
        let rec = dir.path().join(format!("{p}.mcap"));
        let json = ok(&[
            "sim",
            "--field",
            field,
            "--pipeline",
            p.as_str(),
            "--json",
            "-",
            "--record",
            rec.to_str().unwrap(),
        ]);
        let v: serde_json::Value = serde_json::from_str(&json).unwrap();
        let r = &v["results"][0];
        assert_eq!(r["pipeline"], p.as_str());
        assert!(r["distance_m"].as_f64().unwrap() > 5.0, "{p}: {r}");
        for &q in PipelineName::ALL {
            let lines = ok(&["replay", rec.to_str().unwrap(), "--pipeline", q.as_str()]);
            assert!(lines.lines().count() > 20, "{p} replayed with {q}");
        }
    }
}

#[test]
fn the_drive_config_takes_every_pipeline() {
    for &p in PipelineName::ALL {
        let text = format!("pipeline = \"{p}\"\n[lidar]\n[imu]\n[encoders]\n[motors]\n");
        let c = row_linux::config::parse(&text).unwrap();
        assert_eq!(c.pipeline, p);
        assert!(c.warnings.is_empty(), "{p}: {:?}", c.warnings);
        assert!(c.build_follower().is_ok(), "{p}");
        // Without motion sensors a pipeline that fuses them falls back.
        let bare =
            format!("pipeline = \"{p}\"\nimu = \"none\"\nencoders = \"none\"\n[lidar]\n[motors]\n");
        let c = row_linux::config::parse(&bare).unwrap();
        assert!(!c.pipeline.needs_motion_sensors(), "{p}");
        assert_eq!(c.warnings.is_empty(), !p.needs_motion_sensors(), "{p}");
    }
}
