//! Whole fields: several lanes, headland turns, the end of the last row.

use row_sim::{run, FieldSpec, PipelineName, RunOptions};

fn small_field(lanes: u32, pattern: &[&str]) -> FieldSpec {
    FieldSpec {
        name: "small-field".into(),
        length: 15.0,
        lanes,
        headland: 3.0,
        pattern: pattern.iter().map(|s| s.to_string()).collect(),
        missing_prob: 0.03,
        leaves_per_plant: 0.04,
        weeds_per_m2: 0.2,
        ..FieldSpec::default()
    }
}

#[test]
fn a_three_lane_serpentine_is_driven_to_the_end() {
    let spec = small_field(3, &[]);
    let r = run(&spec, &RunOptions::new(PipelineName::PlEkf, 100)).unwrap();
    assert_eq!(r.end_of_lane, 1, "{:?}", r.events);
    assert_eq!(r.lanes_completed, 3, "{:?}", r.end_of_row_overshoot_m);
    assert_eq!((r.turns.done, r.turns.failed), (2, 0), "{:?}", r.events);
    assert_eq!(r.interventions.turn, 0);
    assert_eq!(r.turn_seconds.len(), 2);
    for t in &r.turn_seconds {
        // A one-lane turn at 0.4 m/s: a few seconds, not a stall.
        assert!(*t > 2.0 && *t < 20.0, "turn took {t} s");
    }
    assert_eq!(r.end_of_row_overshoot_m.lanes.len(), 3);
    let max = r.end_of_row_overshoot_m.max.unwrap();
    assert!(max.abs() < 1.5, "overshoot {max}");
    assert_eq!(r.row_ends_early, 0);
    // Most of the 45 m of rows were driven on the follower.
    assert!(r.distance_m > 35.0, "{}", r.distance_m);
}

#[test]
fn a_skip_pattern_reaches_its_last_lane() {
    // Lanes 0 → 2 → 1.
    let spec = small_field(3, &["2L", "1L"]);
    let r = run(&spec, &RunOptions::new(PipelineName::PlEkf, 101)).unwrap();
    assert_eq!(r.end_of_lane, 1, "{:?}", r.events);
    assert_eq!(r.turns.done + r.turns.failed, 2);
    assert_eq!(r.lanes_completed, 3, "{:?}", r.events);
}

#[test]
fn single_lane_runs_report_no_turns() {
    let spec = FieldSpec {
        length: 10.0,
        ..FieldSpec::default()
    };
    let r = run(&spec, &RunOptions::new(PipelineName::PlEkf, 1)).unwrap();
    let json = serde_json::to_value(&r).unwrap();
    assert_eq!(json["interventions"]["turn"], 0);
    assert_eq!(json["turns"]["done"], 0);
    assert_eq!(json["turns"]["failed"], 0);
    assert_eq!(json["lanes_completed"], json["end_of_lane"]);
    assert!(json["end_of_row_overshoot_m"]["max"].is_null());
}

#[test]
fn field_keys_are_checked() {
    let err =
        FieldSpec::from_toml_str("lanes = 3\npattern = [\"1L\", \"1R\", \"1L\"]\n").unwrap_err();
    assert_eq!(err.key, "pattern[2]");
    let err = FieldSpec::from_toml_str("lanes = 3\npattern = [\"1X\"]\n").unwrap_err();
    assert_eq!(err.key, "pattern[0]");
    let err = FieldSpec::from_toml_str("pattern = \"1L\"\n").unwrap_err();
    assert_eq!(err.key, "pattern");
    let err = FieldSpec::from_toml_str("lanes = 0\n").unwrap_err();
    assert_eq!(err.key, "lanes");
    let err = FieldSpec::from_toml_str("lanes = 2\nheadland = 0.5\n").unwrap_err();
    assert_eq!(err.key, "headland");
    let ok = FieldSpec::from_toml_str("lanes = 4\nheadland = 2.5\npattern = [\"2L\", \"1R\"]\n")
        .unwrap();
    assert_eq!((ok.lanes, ok.headland, ok.pattern.len()), (4, 2.5, 2));
}

#[test]
fn a_field_to_the_right_is_driven_to_its_last_lane() {
    let spec = FieldSpec {
        lanes_side: row_sim::LanesSide::Right,
        ..small_field(3, &["1R", "1L"])
    };
    let r = run(&spec, &RunOptions::new(PipelineName::PlEkf, 100)).unwrap();
    assert_eq!(r.end_of_lane, 1, "{:?}", r.events);
    assert_eq!(r.lanes_completed, 3, "{:?}", r.events);
    assert_eq!(r.stopped, None);
}

#[test]
fn a_plant_map_is_driven_lane_by_lane() {
    let path =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../examples/fields/plant-map.toml");
    let spec = FieldSpec::load(&path).unwrap();
    assert_eq!(spec.lanes, 3);
    let r = run(&spec, &RunOptions::new(PipelineName::PlEkf, 1)).unwrap();
    assert_eq!(r.stopped, None, "{:?}", r.events);
    assert_eq!(r.end_of_lane, 1, "{:?}", r.events);
    assert!(r.lanes_completed + r.interventions.total >= 3, "{r:?}");
    assert!(r.distance_m > 30.0, "{}", r.distance_m);
}
