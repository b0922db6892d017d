//! A whole field: several lanes side by side with headlands, driven by
//! row-core's field layer ([`FieldFollower`]) around the named pipeline,
//! run by row-hal's Navigator on the simulated devices exactly as a single
//! lane is (and as on the robot): its safety rules hold in every field
//! state, the row-loss rule only while rows are followed, the headland
//! bound while turning.
//!
//! Scoring, lane by lane (lane `k` lies `k` lanes to the left of the first,
//! driven in the first lane's direction when `k`'s turn count is even):
//! - in a row: the single-lane triggers against the current lane's rows and
//!   the single-lane causes; the operator carries the robot on in the lane;
//! - in the headland (from the row end until the follower takes the new
//!   lane): a plant touched, the body leaving the headland, the turn given
//!   up, or the wrong lane entered is an intervention with cause `turn`; the
//!   operator puts the robot at the start of the lane it should have entered;
//! - in the headland, standing still for as long as a stall in a row is a
//!   stuck turn (cause `turn`);
//! - at each row end the field layer declares: the LiDAR's overshoot past
//!   the last plant of the lane (negative: before it); a row end more than
//!   [`EARLY_ROW_END_M`] before the last plant counts in `row_ends_early`
//!   and is an intervention (trigger `row_end_early`, the cause as for any
//!   in the row): the operator puts the robot back in the lane further on,
//!   and the field layer takes the row end back;
//! - where nothing is clear to put the robot down in a lane, the operator
//!   carries it on to the next lane of the pattern;
//! - the run ends when the field layer stops at the end of the last lane
//!   (or the last lane was carried to its end); a run stopped before that,
//!   by [`MAX_FIELD_INTERVENTIONS_PER_LANE`] or by the time limit, says so
//!   in `stopped`.

use row_core::field::FieldEvent;
use row_core::{DriveCommand, FieldConfig, FieldFollower, FieldState, Instant, UST10LX_BEAMS};
use row_hal::{Navigator, StopReason};

use crate::field::Field;
use crate::imu::SimGyro;
use crate::layout::Layout;
use crate::lidar::{period_us, SensorPose, SimLidar};
use crate::odometry::SimOdometry;
use crate::rig::{field_lidar, physics_step, untuned, Clock, Rig, Setup, Tuning};
use crate::robot::{Robot, LENGTH, WIDTH};
use crate::run::Tally;
use crate::run_data::{
    InterventionEvent, NoHooks, Overshoot, RunHooks, RunOptions, RunResult, RunStop, SimError,
    TruthSample, TurnCounts,
};
use crate::scoring::{
    self, Cause, EstimateError, Trigger, Truth, MAX_HEADING_DEG, RESET_ADVANCE_M,
    RESET_SEARCH_STEP_M, STALL_SECONDS,
};

/// Most interventions per lane of the field before a run is stopped (and
/// reported as stopped by the bound).
pub const MAX_FIELD_INTERVENTIONS_PER_LANE: u32 = 5;

/// A turn counts as done once the robot has driven this far into the new
/// lane without an intervention, metres.
pub const ENTRY_M: f32 = 1.0;

/// Row ends declared more than this before the last plant count as early,
/// metres: beyond the ragged end (rows stop up to 0.5 m apart, plants are
/// missing more often over the last 1.5 m, so the last plant may stand alone
/// a metre past its row's end).
pub const EARLY_ROW_END_M: f32 = 1.5;

/// Runs `field` (of any lane count) with the field layer.
pub fn run_field(field: &Field, options: &RunOptions) -> Result<RunResult, SimError> {
    run_field_with(field, options, &mut NoHooks)
}

/// Where a lane's plants begin and end, along the centreline, metres.
#[derive(Clone, Copy, Debug, PartialEq)]
struct LaneSpan {
    first: f32,
    last: f32,
}

impl LaneSpan {
    /// Where the first plant met (`last` false) or the last one (`last`
    /// true) stands when the lane is driven in direction `dir`, metres.
    fn plant(self, dir: i32, last: bool) -> f32 {
        if (dir >= 0) == last {
            self.last
        } else {
            self.first
        }
    }
}

fn lane_spans(field: &Field) -> Vec<LaneSpan> {
    let layout = &field.layout;
    let (low, high) = layout.lane_range;
    // Along-lane position of every stalk, by row.
    let mut by_row: std::collections::BTreeMap<i32, (f32, f32)> = Default::default();
    let mut hint = 0.0f32;
    for st in &field.stalks {
        if st.row == 0 {
            continue;
        }
        let (s, _) = layout.project(st.base.x, st.base.y, hint);
        hint = s;
        let e = by_row.entry(st.row).or_insert((f32::MAX, f32::MIN));
        e.0 = e.0.min(s);
        e.1 = e.1.max(s);
    }
    (low..=high)
        .map(|lane| {
            let (ri, li) = Layout::lane_row_indices(lane);
            let r = by_row.get(&ri).copied().unwrap_or((0.0, field.spec.length));
            let l = by_row.get(&li).copied().unwrap_or((0.0, field.spec.length));
            LaneSpan {
                first: r.0.min(l.0),
                last: r.1.max(l.1),
            }
        })
        .collect()
}

/// The lane being driven and its direction (`1`: as the first lane).
#[derive(Clone, Copy, Debug, PartialEq)]
struct Lane {
    index: i32,
    dir: i32,
}

impl Lane {
    /// Truth relative to this lane, for a LiDAR at `pose`.
    fn truth(&self, layout: &Layout, pose: SensorPose, hint: f32) -> (Truth, f32) {
        let (s, lateral) = layout.project(pose.x, pose.y, hint);
        let (left, right) = layout.lane_rows_of(self.index, s);
        let theta = layout.centre(s).theta;
        let t = if self.dir >= 0 {
            Truth {
                s,
                d_left: left - lateral,
                d_right: lateral - right,
                heading: scoring::wrap(pose.yaw - theta),
            }
        } else {
            Truth {
                s,
                d_left: lateral - right,
                d_right: left - lateral,
                heading: scoring::wrap(pose.yaw - theta - std::f32::consts::PI),
            }
        };
        (t, lateral)
    }

    /// Progress along the lane in the direction of travel, metres.
    fn progress(&self, s: f32, length: f32) -> f32 {
        if self.dir >= 0 {
            s
        } else {
            length - s
        }
    }

    /// Along-lane position at `progress`.
    fn s_at(&self, progress: f32, length: f32) -> f32 {
        if self.dir >= 0 {
            progress
        } else {
            length - progress
        }
    }
}

/// The robot centred in `lane`, aligned with its direction of travel, its
/// LiDAR at `progress`.
fn place_in(layout: &Layout, lane: Lane, progress: f32) -> (f32, f32, f32, f32) {
    let s = lane.s_at(progress, layout.length);
    let (left, right) = layout.lane_rows_of(lane.index, s);
    let (lx, ly) = layout.point(s, 0.5 * (left + right));
    let mut yaw = layout.centre(s).theta;
    if lane.dir < 0 {
        yaw = scoring::wrap(yaw + std::f32::consts::PI);
    }
    let (x, y) = Robot::centre_for_lidar(lx, ly, yaw);
    (x, y, yaw, s)
}

/// The first place from `progress` on, in steps, where the footprint touches
/// nothing, before `until`.
fn free_place(
    field: &Field,
    lane: Lane,
    progress: f32,
    until: f32,
) -> Option<(f32, f32, f32, f32, f32)> {
    if !progress.is_finite() || progress >= until {
        return None;
    }
    let steps = ((until - progress) / RESET_SEARCH_STEP_M).ceil() as u32;
    (0..steps)
        .map(|k| progress + k as f32 * RESET_SEARCH_STEP_M)
        .take_while(|&p| p < until)
        .map(|p| {
            let (x, y, yaw, s) = place_in(&field.layout, lane, p);
            (x, y, yaw, s, p)
        })
        .find(|&(x, y, yaw, _, _)| !field.body_scene().touches(&Robot::footprint_at(x, y, yaw)))
}

/// True if a corner of the body lies outside the field and its headlands.
fn outside_headland(field: &Field, robot: &Robot, hint: f32) -> bool {
    let spec = &field.spec;
    let (c, s) = (robot.yaw.cos(), robot.yaw.sin());
    let lw = spec.lane_width;
    let (low, high) = field.layout.lane_range;
    let begin = field.layout.begin;
    [(1.0, 1.0), (1.0, -1.0), (-1.0, 1.0), (-1.0, -1.0)]
        .iter()
        .any(|&(a, b)| {
            let (u, v) = (a * 0.5 * LENGTH, b * 0.5 * WIDTH);
            let (x, y) = (robot.x + u * c - v * s, robot.y + u * s + v * c);
            let (along, lateral) = field.layout.project(x, y, hint);
            along > spec.length + spec.headland
                || along < begin - spec.headland
                || lateral < (low as f32 - 1.5) * lw
                || lateral > (high as f32 + 1.5) * lw
        })
}

/// The navigator of a field run on the simulated devices.
type FieldNavigator =
    Navigator<SimLidar, SimGyro, SimOdometry, crate::robot::SimDrive, UST10LX_BEAMS, FieldFollower>;

/// After the operator put the robot down: the devices forget what they had
/// not delivered and the navigator restarts (the field layer keeps the lane
/// it was given), in neutral until fresh data arrive.
fn restart(nav: &mut FieldNavigator, now: Instant) {
    nav.lidar_mut().clear();
    nav.gyro_mut().clear();
    nav.odometry_mut().clear();
    let _ = nav.reset(now);
}

/// [`run_field`], calling `hooks` for scans, motion samples, navigator
/// ticks, the truth and interventions.
pub fn run_field_with(
    field: &Field,
    options: &RunOptions,
    hooks: &mut dyn RunHooks,
) -> Result<RunResult, SimError> {
    run_field_tuned(field, options, hooks, &untuned)
}

/// [`run_field_with`] with `tune` applied to the `robust` pipeline's
/// configuration.
pub(crate) fn run_field_tuned(
    field: &Field,
    options: &RunOptions,
    hooks: &mut dyn RunHooks,
    tune: Tuning<'_>,
) -> Result<RunResult, SimError> {
    let wall = std::time::Instant::now();
    let Setup {
        rate,
        speed,
        follower,
    } = Setup::new(field, options, tune)?;
    let spec = &field.spec;
    let layout = &field.layout;
    let seed = options.seed;
    let pattern = spec.turn_pattern().map_err(SimError::Field)?;
    let config = FieldConfig {
        lane_width: spec.lane_width,
        headland: spec.headland,
        lanes: u16::try_from(spec.lanes_to_drive()).unwrap_or(u16::MAX),
        pattern,
        ..FieldConfig::default()
    };
    let ff = FieldFollower::new(follower, config).map_err(SimError::Config)?;
    let lidar = field_lidar(spec, rate, seed);
    let spans = lane_spans(field);
    let lane_low = layout.lane_range.0;
    let span = |lane: i32| -> LaneSpan {
        spans
            .get(usize::try_from(lane - lane_low).unwrap_or(usize::MAX))
            .copied()
            .unwrap_or(LaneSpan {
                first: 0.0,
                last: spec.length,
            })
    };
    let length = spec.length;
    let mut lane = Lane { index: 0, dir: 1 };
    let Rig {
        mut robot,
        mut nav,
        mut physics_rng,
        mut operator,
    } = Rig::at_start(field, seed, rate, ff, lidar);
    let mut clock = Clock::new(period_us(rate));
    let mut last_command: Option<DriveCommand> = None;

    let mut tally = Tally::default();
    let mut turns = TurnCounts::default();
    let mut turn_seconds = Vec::new();
    let mut overshoot = Overshoot::default();
    let mut row_ends_early = 0u32;
    let mut lanes_completed = 0u32;
    let mut turn_started: Option<u64> = None;
    // Time the follower took over the lane of a turn not yet confirmed.
    let mut entering: Option<u64> = None;

    let start_s = field.start_place().s;
    let mut hint_s = start_s;
    let mut body_hint = start_s - 0.5 * LENGTH;
    let mut segment_progress = start_s;
    let mut last_progress = start_s;
    // The FRE's score: the distance driven in the task's time.
    let task_us = (crate::fre::TASK_SECONDS * 1e6) as u64;
    let mut distance_in_task: Option<f64> = None;
    let mut last_error: Option<EstimateError> = None;
    let mut progress_mark = (0u64, start_s);
    let lanes = spec.lanes.max(1) as f32;
    let limit_us = ((lanes * (4.0 * length / speed + 60.0)) * 1e6) as u64;
    let intervention_bound = MAX_FIELD_INTERVENTIONS_PER_LANE * spec.lanes.max(1);
    // Where the robot last moved a tenth of a metre: time, x, y.
    let start_pose = field.start_place();
    let mut motion_mark = (0u64, start_pose.x, start_pose.y);
    let mut finished = false;
    let mut stopped: Option<RunStop> = None;

    while clock.t_us < limit_us {
        let now = physics_step(&mut robot, &mut nav, &mut physics_rng, &mut clock, hooks);
        let t_us = clock.t_us;
        let pose = robot.lidar_pose();
        let (truth, lateral) = lane.truth(layout, pose, hint_s);
        hint_s = truth.s;
        let progress = lane.progress(truth.s, length);
        if clock.scan_due() {
            hooks.on_truth(now, &TruthSample::new(&truth, pose));
            nav.lidar_mut().capture(field.scan_scene(), pose, now);
            hooks.on_scan(now, nav.lidar_mut().last_scan());
        }
        // Motion samples cannot take the field layer into or out of a row
        // (only scans do), so the state before the poll is the state the
        // scan found.
        let state_before = nav.pilot().state();
        let tick = nav.poll(now);
        if tick.scanned || last_command != Some(tick.command) {
            hooks.on_tick(now, &tick);
            last_command = Some(tick.command);
        }
        let field_event = tick.event;
        if let Some(s) = tick.step.filter(|_| state_before == FieldState::InRow) {
            tally.scans += 1;
            let est = s.report.estimate.state;
            tally
                .accuracy
                .add(est.d_left, est.d_right, est.heading, &truth);
            last_error = Some(EstimateError::between(&est, &truth));
        }
        let ff = nav.pilot();

        // Autonomous distance along the lanes.
        if ff.state() == FieldState::InRow || state_before == FieldState::InRow {
            let d = progress - last_progress;
            if d > 0.0 && d < 1.0 {
                tally.distance += f64::from(d);
            }
        }
        last_progress = progress;
        if distance_in_task.is_none() && t_us >= task_us {
            distance_in_task = Some(tally.distance);
        }

        let lane_span = span(lane.index);
        let last_plant = lane.progress(lane_span.plant(lane.dir, true), length);
        let mut turn_trouble: Option<Trigger> = None;
        // A row end declared mid-lane: the operator stops the robot and
        // puts it back in the lane further on.
        let mut early_end = false;
        match field_event {
            Some(FieldEvent::RowEnd) => {
                let over = progress - last_plant;
                overshoot.add(over);
                if over < -EARLY_ROW_END_M {
                    row_ends_early += 1;
                    early_end = true;
                } else {
                    lanes_completed += 1;
                    turn_started = Some(t_us);
                }
            }
            Some(FieldEvent::LastRowEnd) if progress - last_plant < -EARLY_ROW_END_M => {
                row_ends_early += 1;
                early_end = true;
            }
            Some(FieldEvent::LaneEntered) => {
                let next = Lane {
                    index: ff.lane(),
                    dir: -lane.dir,
                };
                let seen = (lateral / spec.lane_width).round() as i32;
                if seen == next.index {
                    // Done once the robot has driven clear into the lane.
                    entering = Some(t_us);
                    lane = next;
                    let p = lane.progress(truth.s, length);
                    progress_mark = (t_us, p);
                    segment_progress = p;
                    last_progress = p;
                    continue;
                } else {
                    turn_trouble = Some(Trigger::LeftLane);
                }
            }
            Some(FieldEvent::TurnFailed) => turn_trouble = Some(Trigger::Stalled),
            _ => {}
        }
        if tick.stopped == Some(StopReason::TurnTimeout) {
            // The navigator's headland bound: the turn is lost.
            turn_trouble = turn_trouble.or(Some(Trigger::Stalled));
        }
        if ff.state() == FieldState::Done && !early_end {
            // Stopped at the end of the last lane.
            let over = progress - last_plant;
            overshoot.add(over);
            if over >= -EARLY_ROW_END_M {
                lanes_completed += 1;
            }
            tally.end_of_lane = 1;
            finished = true;
            break;
        }
        let in_headland =
            (ff.state().in_headland() || ff.state() == FieldState::Failed) && !early_end;
        let (s_body, _) = layout.project(robot.x, robot.y, body_hint);
        body_hint = s_body;
        if (robot.x - motion_mark.1).hypot(robot.y - motion_mark.2) > 0.1 {
            motion_mark = (t_us, robot.x, robot.y);
        }
        if in_headland || turn_trouble.is_some() {
            if turn_trouble.is_none() {
                if field.body_scene().touches(&robot.footprint()) {
                    turn_trouble = Some(Trigger::Collision);
                } else if outside_headland(field, &robot, s_body) {
                    turn_trouble = Some(Trigger::LeftLane);
                } else if (t_us - motion_mark.0) as f32 * 1e-6 > STALL_SECONDS {
                    // Standing still in the headland: the turn is stuck.
                    turn_trouble = Some(Trigger::Stalled);
                }
            }
            if let Some(trigger) = turn_trouble {
                tally.interventions.add(Cause::Turn);
                turns.failed += 1;
                turn_started = None;
                // The lane it should have entered, from its start.
                let target = Lane {
                    index: ff.lane(),
                    dir: -lane.dir,
                };
                let target_span = span(target.index);
                let first_plant = target.progress(target_span.plant(target.dir, false), length);
                let mut target = target;
                let mut place = free_place(field, target, first_plant + 0.3, length - 1.0);
                if place.is_none() {
                    // Nothing clear in that lane: the operator carries the
                    // robot on to the lanes after it.
                    nav.pilot_mut().reset_in_lane(target.index, target.dir);
                    while place.is_none() {
                        let Some((index, dir)) = nav.pilot_mut().skip_lane() else {
                            break;
                        };
                        target = Lane { index, dir };
                        let sp = span(index);
                        let first = target.progress(sp.plant(dir, false), length);
                        place = free_place(field, target, first + 0.3, length - 1.0);
                    }
                }
                let event = InterventionEvent {
                    time_s: t_us as f64 * 1e-6,
                    s: truth.s,
                    x: robot.x,
                    y: robot.y,
                    trigger,
                    cause: Cause::Turn,
                    estimate_error: None,
                    resumed_s: place.map(|p| p.3),
                };
                hooks.on_intervention(&event);
                tally.events.push(event);
                let Some((x, y, yaw, s, p)) = place else {
                    finished = true;
                    break;
                };
                if tally.interventions.total > intervention_bound {
                    stopped = Some(RunStop::InterventionBound);
                    break;
                }
                lane = target;
                let (x, y, yaw) = operator.place(field, (x, y, yaw));
                robot.place(x, y, yaw);
                motion_mark = (t_us, x, y);
                nav.pilot_mut().reset_in_lane(target.index, target.dir);
                hint_s = s;
                body_hint = s;
                last_progress = p;
                segment_progress = p;
                progress_mark = (t_us, p);
                last_error = None;
                restart(&mut nav, now);
            }
            continue;
        }
        // In a row: the single-lane triggers, against this lane.
        let (left, right) = layout.lane_rows_of(lane.index, s_body);
        let (_, body_lateral) = layout.project(robot.x, robot.y, s_body);
        let body_heading = {
            let theta = layout.centre(s_body).theta;
            let theta = if lane.dir >= 0 {
                theta
            } else {
                theta + std::f32::consts::PI
            };
            scoring::wrap(robot.yaw - theta)
        };
        // Past the last plant there are no rows to leave.
        let within_rows = lane.progress(s_body, length) <= last_plant;
        let mut trig = if early_end {
            Some(Trigger::RowEndEarly)
        } else if field.body_scene().touches(&robot.footprint()) {
            Some(Trigger::Collision)
        } else if outside_headland(field, &robot, s_body) {
            Some(Trigger::LeftLane)
        } else if !within_rows {
            None
        } else if body_lateral > left || body_lateral < right {
            Some(Trigger::LeftLane)
        } else if body_heading.abs() > MAX_HEADING_DEG.to_radians() {
            Some(Trigger::Heading)
        } else {
            None
        };
        if progress > progress_mark.1 + 0.1 {
            progress_mark = (t_us, progress);
        } else if trig.is_none() && (t_us - progress_mark.0) as f32 * 1e-6 > STALL_SECONDS {
            trig = Some(Trigger::Stalled);
        }
        if let Some(t_entered) = entering {
            if trig.is_none() && progress - segment_progress >= ENTRY_M {
                entering = None;
                turns.done += 1;
                if let Some(t0) = turn_started.take() {
                    turn_seconds.push((t_entered - t0) as f64 * 1e-6);
                }
            }
        }
        if let Some(trigger) = trig {
            let cause = if entering.take().is_some() {
                // Touching the rows on the way in belongs to the turn.
                turns.failed += 1;
                turn_started = None;
                Cause::Turn
            } else {
                scoring::cause(layout, truth.s, progress - segment_progress, last_error)
            };
            tally.interventions.add(cause);
            if early_end {
                // The lane goes on: not done, its turn dropped.
                nav.pilot_mut().undo_row_end(lane.index, lane.dir);
                turn_started = None;
            }
            let place = free_place(
                field,
                lane,
                progress.max(segment_progress) + RESET_ADVANCE_M,
                last_plant - 1.0,
            );
            let event = InterventionEvent {
                time_s: t_us as f64 * 1e-6,
                s: truth.s,
                x: robot.x,
                y: robot.y,
                trigger,
                cause,
                estimate_error: last_error,
                resumed_s: place.map(|p| p.3),
            };
            hooks.on_intervention(&event);
            tally.events.push(event);
            let place = match place {
                Some(p) => Some(p),
                None => {
                    // Nothing clear before the lane's end: the operator
                    // carries the robot to the start of the next lane.
                    turn_started = None;
                    match nav.pilot_mut().skip_lane() {
                        Some((index, dir)) => {
                            lane = Lane { index, dir };
                            let sp = span(index);
                            let first = lane.progress(sp.plant(dir, false), length);
                            free_place(field, lane, first + 0.3, length - 1.0)
                        }
                        None => None,
                    }
                }
            };
            let Some((x, y, yaw, s, p)) = place else {
                finished = true;
                break;
            };
            if tally.interventions.total > intervention_bound {
                stopped = Some(RunStop::InterventionBound);
                break;
            }
            let (x, y, yaw) = operator.place(field, (x, y, yaw));
            robot.place(x, y, yaw);
            motion_mark = (t_us, x, y);
            let ff = nav.pilot_mut();
            if ff.state() != FieldState::InRow || ff.lane() != lane.index {
                ff.reset_in_lane(lane.index, lane.dir);
            }
            hint_s = s;
            body_hint = s;
            last_progress = p;
            segment_progress = p;
            progress_mark = (t_us, p);
            last_error = None;
            restart(&mut nav, now);
        }
    }
    if !finished && stopped.is_none() {
        stopped = Some(RunStop::TimeLimit);
    }
    let fre = spec.fre.map(|task| {
        crate::fre::FreScore::new(
            task,
            distance_in_task.unwrap_or(tally.distance),
            &tally.events,
            tally.interventions.total,
        )
    });
    Ok(RunResult {
        lanes_completed,
        turns,
        turn_seconds,
        end_of_row_overshoot_m: overshoot,
        row_ends_early,
        stopped,
        fre,
        trace: None,
        ..tally.result(spec, options, rate, speed, clock.t_us, wall)
    })
}
