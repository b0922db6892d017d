//! `row-follow sim --record` then `row-follow replay`: the replay gives the
//! recorded run's estimates bit for bit, across interventions and resets.

mod support;
use support::{assert_success, json_lines};

use std::path::Path;
use std::process::Command;

use row_linux::record::ros_msgs::RosMessage;
use row_linux::record::RowEstimateMsg;

fn row_follow(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_row-follow"))
        .args(args)
        .output()
        .unwrap()
}

/// The `/row_estimate` messages of a recording, in order.
fn recorded_estimates(path: &Path) -> Vec<RowEstimateMsg> {
    let bytes = std::fs::read(path).unwrap();
    let mut out = Vec::new();
    for m in mcap::MessageStream::new(&bytes).unwrap() {
        let m = m.unwrap();
        if m.channel.topic == "/row_estimate" {
            out.push(RowEstimateMsg::decode(&m.data).unwrap());
        }
    }
    out
}

fn check(field: &Path, pipeline: &str, dir: &Path) -> usize {
    let rec = dir.join(format!("{pipeline}.mcap"));
    let json = dir.join(format!("{pipeline}.json"));
    let out = row_follow(&[
        "sim",
        "--field",
        field.to_str().unwrap(),
        "--pipeline",
        pipeline,
        "--record",
        rec.to_str().unwrap(),
        "--json",
        json.to_str().unwrap(),
    ]);
    assert_success(&out);
    let run: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    let interventions = run["results"][0]["interventions"]["total"]
        .as_u64()
        .unwrap() as usize;
    let scans = run["results"][0]["scans"].as_u64().unwrap() as usize;

    let recorded = recorded_estimates(&rec);
    assert_eq!(recorded.len(), scans, "one estimate per scan of the run");
    let out = row_follow(&["replay", rec.to_str().unwrap(), "--pipeline", pipeline]);
    assert_success(&out);
    let replayed: Vec<serde_json::Value> = json_lines(out.stdout)
        .into_iter()
        .filter(|v| v.get("t").is_some())
        .collect();
    assert_eq!(replayed.len(), recorded.len());
    for (k, (r, m)) in replayed.iter().zip(&recorded).enumerate() {
        let f = |key: &str| r[key].as_f64().unwrap() as f32;
        assert_eq!(f("d_left").to_bits(), m.d_left.to_bits(), "scan {k}");
        assert_eq!(f("d_right").to_bits(), m.d_right.to_bits(), "scan {k}");
        assert_eq!(f("heading").to_bits(), m.heading.to_bits(), "scan {k}");
        assert_eq!(r["valid_left"].as_bool(), Some(m.valid_left), "scan {k}");
    }
    interventions
}

#[test]
fn sim_recordings_replay_to_their_estimates() {
    let dir = tempfile::tempdir().unwrap();
    // 30 m with a 1 m gap, and a 20 m lane dense with leaves where `pl` fails
    // (so the recording holds resets too).
    let easy = dir.path().join("easy.toml");
    std::fs::write(&easy, "name = \"easy\"\nlength = 30.0\nleaves_per_plant = 0.05\n[[gap]]\nat = 15.0\nlength = 1.0\n").unwrap();
    let hard = dir.path().join("hard.toml");
    std::fs::write(&hard, "name = \"hard\"\nlength = 20.0\nleaves_per_plant = 0.6\nweeds_per_m2 = 2.0\n[[gap]]\nat = 8.0\nlength = 2.5\n").unwrap();
    check(&easy, "pl-ekf", dir.path());
    let resets = check(&hard, "pl", dir.path());
    assert!(
        resets > 0,
        "the hard lane should need an intervention (lengthen its gap if not)"
    );
}
