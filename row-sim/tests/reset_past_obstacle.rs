//! After an intervention the operator carries the robot past what it touched:
//! one obstacle is one intervention, and the carried stretch is not counted
//! as driven.

use row_sim::geometry::Segment;
use row_sim::scoring::{centred_at, reset_place, RESET_ADVANCE_M, RESET_SEARCH_STEP_M};
use row_sim::{suite, Field, FieldSpec, PipelineName, RunOptions, Trigger};

const LENGTH: f32 = 20.0;

/// A short, clean lane-A-like lane: straight, no leaves, no gaps.
fn clean_lane() -> FieldSpec {
    let mut spec = suite::lane_a();
    spec.name = "one-fallen-stalk".into();
    spec.length = LENGTH;
    spec.leaves_per_plant = 0.0;
    spec.lane_width_sd = 0.0;
    spec
}

/// A stalk lying on the ground from the left row at `s0` to the right row
/// at `s1` (metres along the lane), 5 cm past each row line so that nothing
/// gets round it.
fn stalk_across(field: &Field, s0: f32, s1: f32) -> Segment {
    let l = &field.layout;
    let (left, _) = l.lane_rows(s0);
    let (_, right) = l.lane_rows(s1);
    let (ax, ay) = l.point(s0, left + 0.05);
    let (bx, by) = l.point(s1, right - 0.05);
    Segment { ax, ay, bx, by }
}

fn field_with(stalk: impl Fn(&Field) -> Segment) -> (Field, Segment) {
    let field = Field::generate(&clean_lane(), 0);
    let seg = stalk(&field);
    (field.with_fallen([seg]), seg)
}

#[test]
fn the_search_starts_half_a_metre_on_and_steps_past_what_is_in_the_way() {
    let (field, seg) = field_with(|f| stalk_across(f, 8.01, 8.01));
    // Nothing in the way: exactly 0.5 m on.
    let free = reset_place(&field, 3.0).expect("a clear lane");
    assert_eq!(free.s, 3.0 + RESET_ADVANCE_M);
    assert!(!field.body_scene().touches(&free.footprint()));
    // Half a metre past a hit at 8.0 the body (0.54 m) still lies across the
    // stalk; the first clear place puts its rear just past it.
    assert!(centred_at(&field.layout, 8.0 + RESET_ADVANCE_M)
        .footprint()
        .touches_segment(&seg));
    let p = reset_place(&field, 8.0).expect("room after the stalk");
    assert!(!p.footprint().touches_segment(&seg));
    assert!(!field.body_scene().touches(&p.footprint()));
    let rear = p.s - row_sim::robot::LENGTH;
    assert!(
        rear > 8.01 && rear <= 8.01 + RESET_SEARCH_STEP_M + 1e-4,
        "put down at {} (rear at {rear})",
        p.s
    );
    // The search never goes past the lane end.
    assert_eq!(reset_place(&field, LENGTH - 0.4), None);
    let (field, _) = field_with(|f| stalk_across(f, LENGTH - 3.0, LENGTH + 1.0));
    assert_eq!(reset_place(&field, LENGTH - 2.0), None);
}

#[test]
fn one_fallen_stalk_across_the_lane_is_one_intervention() {
    let (field, seg) = field_with(|f| stalk_across(f, 8.0, 8.3));
    for &pipeline in PipelineName::ALL {
        let r = row_sim::run_on(&field, &RunOptions::new(pipeline, 0)).unwrap();
        assert_eq!(r.interventions.total, 1, "{pipeline:?}: {:#?}", r.events);
        let e = r.events[0];
        assert_eq!(e.trigger, Trigger::Collision, "{pipeline:?}: {e:?}");
        assert!((7.9..8.4).contains(&e.s), "{pipeline:?}: hit at {}", e.s);
        // Put down clear of the stalk, at least 0.5 m on.
        let resumed = e.resumed_s.expect("room after the stalk");
        assert!(resumed >= e.s + RESET_ADVANCE_M, "{resumed} after {}", e.s);
        let place = centred_at(&field.layout, resumed);
        assert!(!place.footprint().touches_segment(&seg), "{place:?}");
        assert!(!field.body_scene().touches(&place.footprint()));
        // Half a metre on the footprint would still have been on the stalk
        // (where the old rule put the robot down, to hit it again at once).
        assert!(centred_at(&field.layout, e.s + RESET_ADVANCE_M)
            .footprint()
            .touches_segment(&seg));
        // Driven: start to the hit, then the put-down place to the lane end;
        // the carried stretch is not counted.
        assert_eq!(r.end_of_lane, 1);
        let driven = f64::from(e.s) + f64::from(LENGTH - resumed);
        assert!(
            (r.distance_m - driven).abs() < 0.02,
            "{pipeline:?}: {} m counted, {driven} m driven",
            r.distance_m
        );
        assert_eq!(r.distance_per_intervention_m, Some(r.distance_m));
    }
}

#[test]
fn no_clear_place_before_the_lane_end_ends_the_run() {
    // A stalk lying diagonally from the left row 3 m before the end to the
    // right row 1 m past it: once the robot touches it, every place left in
    // the lane touches it too.
    let (field, _) = field_with(|f| stalk_across(f, LENGTH - 3.0, LENGTH + 1.0));
    let r = row_sim::run_on(&field, &RunOptions::new(PipelineName::PlEkf, 0)).unwrap();
    assert_eq!(r.interventions.total, 1, "{:#?}", r.events);
    let e = r.events[0];
    assert_eq!(e.trigger, Trigger::Collision, "{e:?}");
    assert_eq!(e.resumed_s, None);
    assert_eq!(r.end_of_lane, 1);
    assert!(
        (r.distance_m - f64::from(e.s)).abs() < 1e-4,
        "{} m counted, hit at {}",
        r.distance_m,
        e.s
    );
}
