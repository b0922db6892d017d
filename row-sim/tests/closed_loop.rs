//! Closed-loop runs through the public API.

use row_sim::{jobs, run, run_trial, suite, PipelineName, RunOptions};

fn short_lane_a() -> row_sim::FieldSpec {
    let mut spec = suite::lane_a();
    spec.length = 30.0;
    spec
}

/// Options of a run of `pipeline` with field seed `seed` that keeps its
/// per-scan trace.
fn traced(pipeline: PipelineName, seed: u64) -> RunOptions {
    RunOptions {
        record_trace: true,
        ..RunOptions::new(pipeline, seed)
    }
}

#[test]
fn thirty_metres_of_lane_a_with_the_ekf_need_no_intervention() {
    let result = run(&short_lane_a(), &RunOptions::new(PipelineName::PlEkf, 1)).unwrap();
    assert_eq!(result.interventions.total, 0, "{:?}", result.events);
    assert_eq!(result.end_of_lane, 1);
    assert!(result.distance_m > 29.5, "{}", result.distance_m);
    assert_eq!(result.distance_per_intervention_m, None);
    assert!(result.rmse.heading_deg < 5.0, "{:?}", result.rmse);
    assert!(result.lane_width_within_5cm > 0.5);
    // At 0.7 m/s, 30 m take about 43 s; 40 scans a second.
    assert!(
        (40.0..50.0).contains(&result.sim_seconds),
        "{}",
        result.sim_seconds
    );
    assert!(result.scans > 1500);
}

#[test]
fn the_same_seed_gives_identical_json() {
    let spec = short_lane_a();
    let options = traced(PipelineName::Pl, 7);
    let a = serde_json::to_string(&run(&spec, &options).unwrap()).unwrap();
    let b = serde_json::to_string(&run(&spec, &options).unwrap()).unwrap();
    assert_eq!(a, b);
    let other = RunOptions { seed: 8, ..options };
    let c = serde_json::to_string(&run(&spec, &other).unwrap()).unwrap();
    assert_ne!(a, c);
}

#[test]
fn json_has_the_contract_fields() {
    let mut spec = short_lane_a();
    spec.length = 5.0;
    let r = run(&spec, &RunOptions::new(PipelineName::PlEkf, 0)).unwrap();
    let v: serde_json::Value = serde_json::to_value(&r).unwrap();
    for key in [
        "scenario",
        "pipeline",
        "seed",
        "rate_hz",
        "speed_mps",
        "distance_m",
        "interventions",
        "end_of_lane",
        "distance_per_intervention_m",
        "rmse",
        "lane_width_within_5cm",
    ] {
        assert!(v.get(key).is_some(), "missing {key}");
    }
    for key in ["bad_start", "control", "gap", "perception", "total"] {
        assert!(v["interventions"][key].is_u64(), "interventions.{key}");
    }
    for key in ["d_left", "d_right", "heading_deg"] {
        assert!(v["rmse"][key].is_number(), "rmse.{key}");
    }
    assert!(v["end_of_lane"].is_u64());
    assert_eq!(v["scenario"], "lane-a");
    assert_eq!(v["pipeline"], "pl-ekf");
    assert_eq!(v["rate_hz"], 40.0);
    assert!(v.get("trace").is_none(), "no trace unless asked");
    assert!(
        v.get("wall_seconds").is_none(),
        "wall time would break determinism"
    );
}

#[test]
fn options_override_rate_and_speed() {
    let mut spec = short_lane_a();
    spec.length = 5.0;
    let options = RunOptions {
        rate_hz: Some(10.0),
        speed_mps: Some(0.5),
        ..RunOptions::new(PipelineName::Pl, 0)
    };
    let r = run(&spec, &options).unwrap();
    assert_eq!((r.rate_hz, r.speed_mps), (10.0, 0.5));
    assert!(r.sim_seconds > 9.0, "slower: {}", r.sim_seconds);
    let bad = RunOptions {
        rate_hz: Some(0.0),
        ..options
    };
    assert!(run(&spec, &bad).unwrap_err().to_string().contains("rate"));
}

#[test]
fn trials_keep_job_order() {
    let mut spec = short_lane_a();
    spec.length = 4.0;
    let js = jobs(&[spec], PipelineName::ALL, 3);
    let seen = std::sync::atomic::AtomicUsize::new(0);
    let results = run_trial(&js, 2, |_| {
        seen.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    });
    assert_eq!(seen.into_inner(), 3 * PipelineName::ALL.len());
    let order: Vec<(String, u64)> = results
        .iter()
        .map(|r| {
            let r = r.as_ref().unwrap();
            (r.pipeline.clone(), r.seed)
        })
        .collect();
    let expected: Vec<(String, u64)> = PipelineName::ALL
        .iter()
        .flat_map(|p| (0..3).map(move |s| (p.as_str().to_string(), s)))
        .collect();
    assert_eq!(order, expected);
}

#[test]
fn a_tuning_changes_only_the_robust_runs_and_an_invalid_one_is_named() {
    use row_sim::{run_trial_tuned, run_tuned};
    let spec = short_lane_a();
    let robust = traced(PipelineName::Robust, 3);
    let json = |r: row_sim::RunResult| serde_json::to_string(&r).unwrap();
    let plain = json(run(&spec, &robust).unwrap());
    // Changing nothing is the plain run, bit for bit.
    assert_eq!(json(run_tuned(&spec, &robust, &|_| {}).unwrap()), plain);
    // Without the lateral term the robot steers otherwise.
    let no_gain = |c: &mut row_core::RobustConfig| c.lateral_gain = 0.0;
    assert_ne!(json(run_tuned(&spec, &robust, &no_gain).unwrap()), plain);
    // Other pipelines ignore the tuning.
    let ekf = RunOptions::new(PipelineName::PlEkf, 3);
    assert_eq!(
        json(run_tuned(&spec, &ekf, &no_gain).unwrap()),
        json(run(&spec, &ekf).unwrap())
    );
    // A value the configuration refuses names its field.
    let bad = |c: &mut row_core::RobustConfig| c.filter.r_distance = -1.0;
    let results = run_trial_tuned(&jobs(&[spec], &[PipelineName::Robust], 1), 1, &bad, |_| {});
    match &results[..] {
        [Err(row_sim::SimError::Config(e))] => assert_eq!(e.field, "r_distance"),
        other => panic!("{other:?}"),
    }
}
