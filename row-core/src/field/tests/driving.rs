//! The field follower driving lanes, gaps and headland turns.

use super::*;

/// The default field layer for `n` lanes.
fn with_lanes(n: u16) -> FieldConfig {
    FieldConfig {
        lanes: n,
        ..FieldConfig::default()
    }
}

/// Four rows of plants every 0.2 m over 8 m: the lane the robot starts in
/// and the two to its left.
fn three_lanes_of_8_m() -> Vec<(f32, f32)> {
    rows(&[-0.38, 0.38, 1.14, 1.90], 0.0, 8.0, 0.2, None)
}

#[test]
fn turn_plans_respect_the_lane_offset_and_the_headland() {
    let c = FieldConfig::default();
    let one = TurnPlan::new(
        TurnStep {
            lanes: 1,
            side: TurnSide::Left,
        },
        &c,
    );
    assert!((one.radius - 0.38).abs() < 1e-6);
    assert!((one.target_y - 0.76).abs() < 1e-6);
    assert!((one.turn_x - (0.15 + 0.27 + END_MARGIN)).abs() < 1e-6);
    let three = TurnPlan::new(
        TurnStep {
            lanes: 3,
            side: TurnSide::Right,
        },
        &c,
    );
    assert_eq!(three.radius, 0.6);
    assert!((three.target_y + 2.28).abs() < 1e-6);
    // Apex of the arc plus the body's reach stays inside the headland.
    let reach = three.turn_x + three.radius + 0.5 * (0.54f32.hypot(0.32));
    assert!(reach <= c.headland - c.clearance);
    let shallow = FieldConfig { headland: 0.8, ..c };
    let p = TurnPlan::new(
        TurnStep {
            lanes: 1,
            side: TurnSide::Left,
        },
        &shallow,
    );
    assert_eq!(p.radius, 0.0, "too shallow for an arc: point turns");
}

#[test]
fn one_lane_stops_at_the_row_end() {
    let plants = rows(&[-1.14, -0.38, 0.38, 1.14], 0.0, 8.0, 0.2, None);
    let o = drive(FieldConfig::default(), &plants, 30.0);
    assert_eq!(o.state, FieldState::Done, "{:?}", o.events);
    assert_eq!(
        o.events.iter().map(|e| e.1).collect::<Vec<_>>(),
        [FieldEvent::LastRowEnd, FieldEvent::EndOfField]
    );
    // Stopped at the end: the LiDAR within a bin of the last plant.
    let lidar_x = o.final_pose.0 + 0.27;
    assert!((lidar_x - 8.0).abs() < 0.3, "lidar stopped at {lidar_x}");
}

#[test]
fn a_gap_is_driven_through() {
    let plants = rows(
        &[-1.14, -0.38, 0.38, 1.14],
        0.0,
        12.0,
        0.2,
        Some((4.0, 6.0)),
    );
    let o = drive(FieldConfig::default(), &plants, 40.0);
    assert_eq!(o.state, FieldState::Done);
    let lidar_x = o.final_pose.0 + 0.27;
    assert!(
        lidar_x > 11.4,
        "stopped at {lidar_x}: the gap was taken for the end"
    );
}

#[test]
fn a_left_turn_enters_the_next_lane() {
    let plants = three_lanes_of_8_m();
    let config = with_lanes(2);
    let o = drive(config, &plants, 60.0);
    assert_eq!(o.turns, 1, "{:?}", o.events);
    assert_eq!(o.lane, 1);
    assert_eq!(o.state, FieldState::Done, "{:?}", o.events);
    let (x, y, yaw) = o.final_pose;
    // Back at the start of lane 1, heading the other way.
    assert!((y - 0.76).abs() < 0.12, "y {y}");
    assert!(crate::angle::wrap(yaw - PI).abs() < 0.15, "yaw {yaw}");
    assert!(x + 0.27 * yaw.cos() < 0.3, "x {x}");
    assert!(o.max_x < 8.0 + 3.0 - 0.15, "left the headland: {}", o.max_x);
    assert!(
        o.min_clearance > 0.0,
        "touched a plant: {}",
        o.min_clearance
    );
}

#[test]
fn a_two_lane_right_skip_goes_to_the_right() {
    let plants = rows(&[-1.90, -1.14, -0.38, 0.38], 0.0, 8.0, 0.2, None);
    let config = FieldConfig {
        lanes: 0,
        pattern: TurnPattern::parse(["2R"]).unwrap(),
        ..FieldConfig::default()
    };
    let o = drive(config, &plants, 60.0);
    assert_eq!(o.turns, 1, "{:?}", o.events);
    assert_eq!(o.lane, -2);
    let (_, y, _) = o.final_pose;
    assert!((y + 1.52).abs() < 0.12, "y {y}");
    assert!(o.max_x < 8.0 + 3.0 - 0.15);
    assert!(
        o.min_clearance > 0.0,
        "touched a plant: {}",
        o.min_clearance
    );
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(48))]

    /// Any scans and motion, in any state: no panic, bounded commands.
    #[test]
    fn never_panics_and_commands_stay_bounded(
        ranges in proptest::collection::vec(prop_oneof![
            Just(f32::NAN), Just(f32::INFINITY), Just(-1.0f32), 0.0f32..12.0
        ], 16),
        motion in proptest::collection::vec((-3.0f32..3.0, -4.0f32..4.0, 0u64..80_000), 1..60),
        lanes in 0u16..4,
    ) {
        let config = FieldConfig { lanes, ..FieldConfig::default() };
        let mut ff = field_follower(config);
        let mut t = 0u64;
        for (i, (v, w, dt)) in motion.iter().enumerate() {
            t += dt;
            let now = Instant::from_micros(t);
            for c in [ff.on_speed(now, *v), ff.on_yaw_rate(now, *w)].into_iter().flatten() {
                prop_assert!(c.speed.is_finite() && c.speed.abs() <= 0.7 + 1e-6);
                prop_assert!(c.yaw_rate.is_finite() && c.yaw_rate.abs() <= 1.5 + 1e-6);
            }
            let mut raw = [f32::NAN; N];
            for (k, r) in raw.iter_mut().enumerate() {
                *r = ranges[(k * 7 + i) % ranges.len()];
            }
            if let Ok(s) = ff.on_scan(&Scan::new(raw, now, BeamGeometry::UST10LX)) {
                prop_assert!(s.command.speed.is_finite() && s.command.speed.abs() <= 0.7 + 1e-6);
                prop_assert!(s.command.yaw_rate.is_finite() && s.command.yaw_rate.abs() <= 1.5 + 1e-6);
            }
        }
    }

    /// The headland steering from any pose: bounded commands, no panic.
    #[test]
    fn headland_steering_is_bounded(
        x in -5.0f32..5.0, y in -5.0f32..5.0, yaw in -4.0f32..4.0,
        lanes in 1u8..5, left in any::<bool>(), phase in 0usize..6,
    ) {
        let mut ff = field_follower(with_lanes(3));
        let side = if left { TurnSide::Left } else { TurnSide::Right };
        ff.plan = Some(TurnPlan::new(TurnStep { lanes, side }, &ff.config));
        ff.pose = TurnPose { x, y, yaw };
        ff.state = [FieldState::Out, FieldState::Back, FieldState::FirstTurn, FieldState::Across,
            FieldState::SecondTurn, FieldState::Enter][phase];
        ff.steer(Instant::from_micros(1));
        let c = ff.command();
        // Forward at turn speed at most; backwards only while backing up.
        let slowest = if ff.state() == FieldState::Back { -0.4 - 1e-6 } else { 0.0 };
        prop_assert!(c.speed.is_finite() && c.speed >= slowest && c.speed <= 0.4 + 1e-6);
        prop_assert!(c.yaw_rate.is_finite() && c.yaw_rate.abs() <= 1.5 + 1e-6);
    }
}

#[test]
fn after_a_failed_turn_the_operator_resumes_in_the_lane_it_was_turning_into() {
    let plants = three_lanes_of_8_m();
    let config = FieldConfig {
        lanes: 3,
        // Too short for driving out past the row end: the turn fails.
        phase_timeout: 0.2,
        ..FieldConfig::default()
    };
    let mut o = drive(config, &plants, 60.0);
    assert_eq!(o.state, FieldState::Failed, "{:?}", o.events);
    assert_eq!(o.turns, 0);
    // Put down at the start of lane 1, facing back along the field.
    assert_eq!(o.ff.resume(false), Some((1, -1)));
    assert_eq!(o.ff.state(), FieldState::InRow);
    assert_eq!((o.ff.turns_done(), o.ff.lanes_done()), (0, 1));
    // At the start of its rows: the lane's length is known again.
    assert_eq!(o.ff.lane_pos, Some(0.0));
    // In a row, a resume keeps the lane.
    assert_eq!(o.ff.resume(false), Some((1, -1)));
    assert_eq!(o.ff.state(), FieldState::InRow);
}

#[test]
fn a_resume_changes_nothing_at_the_end_of_the_field_or_during_a_turn() {
    let plants = rows(&[-1.14, -0.38, 0.38, 1.14], 0.0, 8.0, 0.2, None);
    let mut o = drive(FieldConfig::default(), &plants, 30.0);
    assert_eq!(o.state, FieldState::Done);
    assert_eq!(o.ff.resume(false), None);
    assert_eq!(o.ff.resume(true), None);
    assert_eq!(o.ff.state(), FieldState::Done);
    // A turn under way goes on; only a turn the loop gave up is resumed in
    // its target lane.
    let config = with_lanes(2);
    let mut ff = field_follower(config);
    let step = TurnStep {
        lanes: 1,
        side: TurnSide::Left,
    };
    ff.plan = Some(TurnPlan::new(step, &config));
    ff.lane = 1;
    ff.state = FieldState::Across;
    assert_eq!(ff.resume(false), None);
    assert_eq!(ff.state(), FieldState::Across);
    assert_eq!(ff.resume(true), Some((1, -1)));
    assert_eq!(ff.state(), FieldState::InRow);
}

#[test]
fn a_turn_that_would_leave_the_headland_stops_at_its_edge() {
    let plants = three_lanes_of_8_m();
    let config = with_lanes(2);
    // The robot does not turn: it drives on into the headland.
    let o = drive_steering(config, &plants, 60.0, 0.0);
    assert_eq!(o.state, FieldState::Failed, "{:?}", o.events);
    let (failed_at, _) = o.events.last().copied().unwrap();
    assert_eq!(o.events.last().map(|e| e.1), Some(FieldEvent::TurnFailed));
    // Stopped with the body at the 3 m headland's edge (the rows end at
    // 8 m; the turn frame starts where the detector ends them, within one
    // of its 0.25 m bins), not after 30 s of driving on.
    let reach = o.max_x + config.half_diagonal();
    let bin = config.row_end.bin;
    assert!(
        reach <= 8.0 + 3.0 + bin + HEADLAND_SLACK + 0.02,
        "reached {reach}: {:?}",
        o.events
    );
    assert!(failed_at > 8.0 + 3.0 - 0.5, "gave up early, at {failed_at}");
}

#[test]
fn skipping_a_lane_follows_the_pattern() {
    let config = FieldConfig {
        lanes: 0,
        pattern: TurnPattern::parse(["2L", "1R"]).unwrap(),
        ..FieldConfig::default()
    };
    let mut ff = field_follower(config);
    assert_eq!(ff.skip_lane(), Some((2, -1)));
    assert_eq!(ff.state(), FieldState::InRow);
    // Driving the other way, a right turn goes further left in the field.
    assert_eq!(ff.skip_lane(), Some((3, 1)));
    assert_eq!(ff.skip_lane(), None);
    assert_eq!(ff.state(), FieldState::Done);
    assert_eq!(ff.lanes_done(), 3);
}

#[test]
fn a_turn_found_late_starts_where_the_robot_is_and_fits() {
    let config = FieldConfig::default();
    let step = TurnStep {
        lanes: 1,
        side: TurnSide::Left,
    };
    let plan = TurnPlan::new(step, &config);
    // Found in time: unchanged.
    assert_eq!(plan.from_late(plan.turn_x - 0.3, &config), plan);
    let reach = |p: &TurnPlan| p.turn_x + p.radius + 0.5 * 0.54f32.hypot(0.32);
    // A little late: the same arc from where the robot is.
    let p = plan.from_late(plan.turn_x + 0.5, &config);
    assert!((p.turn_x - (plan.turn_x + 0.5)).abs() < 1e-6);
    assert_eq!(p.radius, plan.radius);
    assert!(reach(&p) <= 3.0 - 0.15);
    // Later: a tighter arc that still fits, then point turns.
    let p = plan.from_late(2.3, &config);
    assert!(p.radius > 0.05 && p.radius < plan.radius, "{p:?}");
    assert!((reach(&p) - (3.0 - 0.15)).abs() < 1e-5);
    let p = plan.from_late(2.5, &config);
    assert_eq!(p.radius, 0.0);
    assert_eq!(p.turn_x, 2.5);
}

#[test]
fn a_row_end_found_late_backs_up_to_the_turn_start() {
    let plants = three_lanes_of_8_m();
    // Rows declared ended only with the LiDAR 1.5 m past their end (the body
    // 1.2 m past it, well past the first arc's start).
    let late = RowEndConfig {
        lead: -1.5,
        ..RowEndConfig::default()
    };
    let config = FieldConfig {
        lanes: 2,
        row_end: late,
        ..FieldConfig::default()
    };
    let plan = TurnPlan::new(
        TurnStep {
            lanes: 1,
            side: TurnSide::Left,
        },
        &config,
    );
    let o = drive(config, &plants, 60.0);
    assert_eq!(o.turns, 1, "{:?}", o.events);
    assert_eq!(o.lane, 1);
    assert!(o.max_x > 8.0 + 1.0, "not late: {}", o.max_x);
    // It reversed at turn speed, no faster, and began the planned arc
    // where it would have in time (the rows end within a bin of 8 m).
    assert!(
        o.slowest < -0.3 && o.slowest >= -0.4 - 1e-6,
        "{}",
        o.slowest
    );
    let x = o.first_turn_x.unwrap();
    assert!((x - (8.0 + plan.turn_x)).abs() < 0.35, "first arc at {x}");
    assert!(o.min_clearance > 0.05, "{}", o.min_clearance);
    // A robot that must not reverse turns from where it is.
    let no_reverse = FieldConfig {
        max_back_up: 0.0,
        ..config
    };
    let o = drive(no_reverse, &plants, 60.0);
    assert!(o.slowest >= 0.0, "{}", o.slowest);
    assert!(o.first_turn_x.unwrap() > 8.0 + plan.turn_x + 0.4);
    // Backed into something it cannot see, the robot stalls: it gives up
    // within twice the back-up's time, not after the phase timeout.
    let o = drive_model(config, &plants, 27.0, 1.0, 0.0);
    assert_eq!(o.state, FieldState::Failed, "{:?}", o.events);
    let failed = o.events.iter().filter(|e| e.1 == FieldEvent::TurnFailed);
    assert_eq!(failed.count(), 1);
    assert!(o.first_turn_x.is_none());
    // Odometry that reads backing up as driving on: given up once it puts
    // the body further out than where it began.
    let o = drive_model(config, &plants, 27.0, 1.0, -1.0);
    assert_eq!(o.state, FieldState::Failed, "{:?}", o.events);
    assert!(o.max_x < 8.0 + 1.6 + 0.35, "drove on to {}", o.max_x);
}

#[test]
fn a_stray_plant_in_the_arcs_path_makes_the_turn_point_turns() {
    let config = with_lanes(2);
    let step = TurnStep {
        lanes: 1,
        side: TurnSide::Left,
    };
    let plan = TurnPlan::new(step, &config);
    let radius_after = |plants: &[(f32, f32)]| {
        let mut ff = field_follower(config);
        ff.plan = Some(plan);
        ff.state = FieldState::Out;
        // Driving out, the body 0.3 m short of the first arc's start.
        ff.pose = TurnPose {
            x: plan.turn_x - 0.3,
            y: 0.0,
            yaw: 0.0,
        };
        let lidar_x = ff.pose.x + config.lidar_ahead;
        ff.on_scan(&scan_of(plants, lidar_x, 0.0, 0.0, Instant::from_micros(1)))
            .unwrap();
        ff.plan().unwrap().radius
    };
    // The rows' last plants, behind the turn's start: the arcs are clear.
    let rows_end = rows(&[-0.38, 0.38, 1.14], -3.0, 0.0, 0.2, None);
    assert_eq!(radius_after(&rows_end), plan.radius);
    // A stray plant 0.6 m past the arc's start, 0.3 m toward the turn:
    // inside the arc's sweep, beyond a point turn's.
    let mut stray = rows_end.clone();
    stray.push((plan.turn_x + 0.6, 0.3));
    assert_eq!(radius_after(&stray), 0.0);
    // One further out than the arcs reach changes nothing.
    let mut far = rows_end;
    far.push((plan.turn_x + 1.4, 0.3));
    assert_eq!(radius_after(&far), plan.radius);
}

#[test]
fn a_late_turn_backs_up_no_nearer_the_rows_than_the_open_ground_allows() {
    let turn_x = 0.62;
    // Open since the LiDAR was 1 m short of the rows' end: they end there.
    assert_eq!(back_up_start(turn_x, 1.5, Some(2.5), 1.0), turn_x);
    // Open only for the last metre (a line of plants held the box until
    // then): the rows may go on to 1.5 m; the rear keeps its room from there.
    assert!((back_up_start(turn_x, 1.5, Some(1.0), 1.0) - (1.5 + turn_x)).abs() < 1e-6);
    // Not open, or nonsense: the plan's own start.
    assert_eq!(back_up_start(turn_x, 1.5, None, 1.0), turn_x);
    assert_eq!(back_up_start(turn_x, f32::NAN, Some(1.0), 1.0), turn_x);
}
