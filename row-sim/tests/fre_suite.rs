//! The FRE suite end to end: a drawn field is driven whole, and its results
//! carry the event's scores beside the usual ones.

use row_sim::{run, FreTask, PipelineName, RunOptions};

/// The seed of the shortest rows among the first few (a quick test field).
fn short_seed(task: FreTask) -> u64 {
    (0..40u64)
        .min_by(|&a, &b| {
            task.generate(a)
                .row_length
                .total_cmp(&task.generate(b).row_length)
        })
        .unwrap_or(0)
}

#[test]
fn an_fre_field_is_driven_in_its_pattern_and_scored() {
    let task = FreTask::Task2021Two;
    let seed = short_seed(task);
    let drawn = task.generate(seed);
    assert!(drawn.row_length < 7.0, "{}", drawn.row_length);
    let spec = task.spec();
    let r = run(&spec, &RunOptions::new(PipelineName::Robust, seed)).unwrap();
    assert_eq!(r.scenario, "fre-2021-task2");
    let lanes = drawn.pattern.len() as u32 + 1;
    assert_eq!(r.turns.done + r.turns.failed, lanes - 1, "{:?}", r.events);
    assert!(
        r.lanes_completed >= lanes - 1,
        "{} of {lanes}: {:?}",
        r.lanes_completed,
        r.events
    );
    assert_eq!(r.stopped, None, "{:?}", r.events);
    let fre = r.fre.as_ref().expect("FRE scores");
    assert_eq!(fre.task, "fre-2021-task2");
    assert_eq!(fre.task_seconds, 180.0);
    assert!(fre.distance_in_task_m > 0.0 && fre.distance_in_task_m <= r.distance_m + 1e-9);
    assert_eq!(fre.interventions, r.interventions.total);
    assert!(fre.plants_touched <= fre.interventions);
    assert_eq!(fre.lidar_height_m, 0.2);
    // The JSON carries them beside the multi-lane fields.
    let json = serde_json::to_value(&r).unwrap();
    for key in ["lanes_completed", "turns", "interventions", "fre"] {
        assert!(json.get(key).is_some(), "{key}");
    }
    // The same seed drives the same field, bit for bit.
    let again = run(&spec, &RunOptions::new(PipelineName::Robust, seed)).unwrap();
    assert_eq!(again.distance_m.to_bits(), r.distance_m.to_bits());
    assert_eq!(again.events, r.events);
}
