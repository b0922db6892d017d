//! The field layer: a whole field driven unattended, lane after lane.
//!
//! [`FieldFollower`] wraps a [`Follower`] and sits above it. Inside a row the
//! follower drives exactly as alone; the field layer only watches the scan
//! ahead for the end of the rows ([`row_end`]). At the end it either stops
//! (no turn left: the last lane, or no pattern) or drives a headland turn on
//! gyro and wheel odometry alone:
//!
//! ```text
//! in row ─► out ─► first turn ─► across ─► second turn ─► enter ─► in row
//!    │       └─► back up ─┘ (row end found late)              (follower reset)
//!    └─► done (end of rows, nothing left to drive)
//! ```
//!
//! The turn is planned in a frame fixed at the end of the rows: x along the
//! rows the robot just left (metres past the last plant), y to the left of
//! the lane centre. The robot drives out until its rear is clear of the
//! plants, turns a quarter circle of radius at most half the lateral move
//! (a point turn when the headland is too shallow), drives across, turns the
//! second quarter and drives back into the rows on the target lane's
//! centreline until the follower sees both of its rows; the follower, reset
//! for the new lane, takes over from there. On the way in, the follower's
//! fits of the target lane's two rows pull the pose toward where those rows
//! are, so the robot lines up with the lane it sees before it enters.
//!
//! Time is passed in; nothing allocates or panics.

pub mod bounds;
mod config;
pub mod pattern;
pub mod row_end;
mod state;
mod turn_plan;

use crate::angle::wrap;
use crate::beam_table::BeamTable;
use crate::config_error::ConfigError;
use crate::estimator::Estimator;
use crate::follower::{DriveCommand, Follower, InputError};
use crate::guidance::Guidance;
use crate::pid::Controller;
use crate::row_finder::RowFinder;
use crate::scan::Scan;
use crate::time::Instant;

pub use config::FieldConfig;
pub use pattern::{PatternError, TurnPattern, TurnSide, TurnStep, MAX_TURNS};
pub use row_end::{
    count_ahead, count_ahead_from, count_ahead_known, AheadCount, BandCount, RowEndConfig,
    RowEndDetector,
};
pub use state::{FieldEvent, FieldState, FieldStep};
pub use turn_plan::{TurnPlan, TurnPose, END_MARGIN, HEADLAND_SLACK};

use core::f32::consts::{FRAC_PI_2, PI};

/// A turn found late backs up only when it would start at least this much
/// nearer the rows, metres.
const BACK_UP_MIN: f32 = 0.05;

/// Room kept around the ground the body sweeps in an arc when looking
/// there for plants, metres.
const ARC_SWEEP_MARGIN: f32 = 0.05;

/// Share of the difference between the pose and a measurement of the target
/// lane's rows taken per scan while entering.
const LINE_UP_GAIN: f32 = 0.25;
/// Largest difference (metres sideways, radians of yaw) between the pose and
/// a measurement of the target lane taken as a measurement of it.
const LINE_UP_MAX_ERROR: f32 = 0.3;
/// The target lane's rows are measured once the LiDAR is this close to
/// their ends, metres.
const LINE_UP_FROM: f32 = 1.5;

/// Rows found to end more than this before where the previous lane's rows
/// ended (both counted from the rows' start) end early for that lane: most
/// likely a gap the detector took for the end, metres.
pub const SHORT_LANE_MARGIN: f32 = 2.0;
/// Open ground, metres of odometry, that ends a lane early for its
/// predecessor's length: the LiDAR then has passed any gap a row may have.
pub const SHORT_LANE_OPEN: f32 = 2.5;

/// Body-centre x where a turn found late begins after backing up, metres
/// in the turn frame: `turn_x` (the plan's start), or later when the rows
/// may go on past the frame's origin. With the LiDAR at `lidar_x` and the
/// box ahead open for the last `open_for` metres of travel (`None`: not
/// open), the rows end at the latest `near` metres past where the LiDAR was
/// when it opened: no row was in the box then.
fn back_up_start(turn_x: f32, lidar_x: f32, open_for: Option<f32>, near: f32) -> f32 {
    let rows_to = open_for
        .filter(|d| d.is_finite())
        .map(|d| lidar_x - d + near);
    match rows_to {
        Some(to) if to.is_finite() => turn_x.max(to + turn_x),
        _ => turn_x,
    }
}

/// Both rows of `m` valid and fitted in this scan: a row placed from its
/// neighbour (robust's finder, while it finds the rows) is not one the
/// entry may line up with or count.
fn both_fitted(m: &crate::row_finder::RowMeasurement) -> bool {
    use crate::row_finder::SideVerdict::FromNeighbour;
    m.valid_left
        && m.valid_right
        && m.left.verdict != FromNeighbour
        && m.right.verdict != FromNeighbour
}

fn clamp(v: f32, limit: f32) -> f32 {
    if v.is_finite() {
        v.clamp(-limit, limit)
    } else {
        0.0
    }
}

/// The field layer around a follower (see the module docs).
#[derive(Clone, Debug)]
pub struct FieldFollower<
    const N: usize = { crate::scan::UST10LX_BEAMS },
    F = crate::row_finder::AnyRowFinder<N>,
    E = crate::estimator::AnyEstimator,
    G = crate::guidance::VectorFieldGuidance,
    C = crate::pid::Pid,
> {
    follower: Follower<N, F, E, G, C>,
    config: FieldConfig,
    detector: RowEndDetector,
    table: BeamTable<N>,
    state: FieldState,
    command: DriveCommand,
    plan: Option<TurnPlan>,
    pose: TurnPose,
    held_speed: f32,
    held_yaw_rate: f32,
    integrated_to: Option<Instant>,
    lane_travel: f32,
    /// LiDAR travel along the lane from the line where its rows begin,
    /// metres (`None`: not known, after the robot was put down in a lane
    /// that was not entered from the headland).
    lane_pos: Option<f32>,
    /// True once an operator has put the robot back in this lane (a reset
    /// in a row): `lane_pos` goes on from where it was but misses the
    /// stretch the robot was carried, so it is only a lower bound.
    lane_pos_short: bool,
    /// Where the previous lane's rows ended, from the line where they began,
    /// metres (`None`: not known).
    prior_end: Option<f32>,
    /// True if `prior_end` is only a lower bound (that lane had a reset).
    prior_end_short: bool,
    /// `prior_end` and `prior_end_short` before the last row end, for
    /// [`FieldFollower::undo_row_end`].
    prior_before: (Option<f32>, bool),
    phase_start: Option<Instant>,
    /// Body-centre x of the turn frame where backing up began, metres.
    back_from: f32,
    now: Option<Instant>,
    both_valid: u32,
    pending: Option<FieldEvent>,
    lanes_done: u16,
    turns_done: u16,
    lane: i32,
    direction: i32,
}

impl<const N: usize, F, E, G, C> FieldFollower<N, F, E, G, C>
where
    F: RowFinder<N>,
    E: Estimator,
    G: Guidance,
    C: Controller,
{
    /// The field layer around `follower`.
    pub fn new(
        follower: Follower<N, F, E, G, C>,
        config: FieldConfig,
    ) -> Result<Self, ConfigError> {
        config.validate()?;
        Ok(FieldFollower {
            follower,
            config,
            detector: RowEndDetector::new(config.row_end),
            table: BeamTable::new(crate::scan::BeamGeometry::default()),
            state: FieldState::InRow,
            command: DriveCommand::STOP,
            plan: None,
            pose: TurnPose::default(),
            held_speed: 0.0,
            held_yaw_rate: 0.0,
            integrated_to: None,
            lane_travel: 0.0,
            lane_pos: Some(0.0),
            lane_pos_short: false,
            prior_end: None,
            prior_end_short: false,
            prior_before: (None, false),
            phase_start: None,
            back_from: 0.0,
            now: None,
            both_valid: 0,
            pending: None,
            lanes_done: 0,
            turns_done: 0,
            lane: 0,
            direction: 1,
        })
    }

    /// Restarts the current lane as at power-on (after an intervention that
    /// put the robot in a row): the follower is reset and the state is
    /// [`FieldState::InRow`]. Counters and the lane are kept, and so is
    /// the position along the lane, from then on short by however far the
    /// robot was carried: the lane's length it gives at the row end is a
    /// lower bound, which the next lane checks its row end against (not
    /// where it expects it).
    pub fn reset(&mut self) {
        let pos = self.lane_pos;
        self.follower.reset();
        self.restart_lane();
        // Put back where it was taken out, or a little further on: the lane
        // position goes on from there, short by the carried stretch, and
        // still bounds the lane's length from below for the next lane.
        self.lane_pos = pos;
        self.lane_pos_short = pos.is_some();
    }

    /// [`reset`](Self::reset), and the robot is now in `lane` (in lanes to
    /// the left of the first lane) driving in `direction` (`1`: as in the
    /// first lane, `-1`: opposite). Used when an operator puts the robot at
    /// the start of the lane it should have entered.
    pub fn reset_in_lane(&mut self, lane: i32, direction: i32) {
        self.lane = lane;
        self.direction = if direction < 0 { -1 } else { 1 };
        self.reset();
    }

    /// Takes back the last row end: an operator found it declared where the
    /// rows go on and put the robot back in `lane` driving in `direction`
    /// (as [`reset_in_lane`](Self::reset_in_lane)). The lane is not counted
    /// as done, the turn it began is dropped, and the next lane's row end is
    /// checked against the lane before, as if this end had not been found.
    pub fn undo_row_end(&mut self, lane: i32, direction: i32) {
        self.lanes_done = self.lanes_done.saturating_sub(1);
        (self.prior_end, self.prior_end_short) = self.prior_before;
        self.reset_in_lane(lane, direction);
    }

    /// Restarts after an operator put the robot down and said so; `turn_lost`
    /// says the loop around gave the current headland turn up (its own
    /// bound on the headland). After a failed or lost turn the robot is taken
    /// to be at the start of the lane it was turning into ([`reset_in_lane`]
    /// with that lane, driving back; the turn is not counted as done). In a
    /// row it is in the lane it was in ([`reset`]). During a turn that goes
    /// on, and at the end of the field, there is nothing to resume: nothing
    /// changes. Returns the lane and the direction it resumes in, `None` when
    /// it did not.
    ///
    /// [`reset_in_lane`]: Self::reset_in_lane
    /// [`reset`]: Self::reset
    pub fn resume(&mut self, turn_lost: bool) -> Option<(i32, i32)> {
        let lost = self.state == FieldState::Failed || (turn_lost && self.state.in_headland());
        if lost && self.plan.is_some() {
            // The target lane is taken when the turn starts; the direction
            // flips only when the lane is entered.
            self.reset_in_lane(self.lane, -self.direction);
            // Put down at the start of the lane: where its rows begin.
            self.lane_pos = Some(0.0);
        } else if self.state == FieldState::InRow {
            self.reset();
        } else {
            return None;
        }
        Some((self.lane, self.direction))
    }

    /// Counts the current lane as done without driving its end (an operator
    /// carried the robot past it) and moves on to the next lane of the
    /// pattern: returns that lane and its direction (see
    /// [`reset_in_lane`](Self::reset_in_lane)), the follower reset, or
    /// `None` when the current lane was the last (the state is then
    /// [`FieldState::Done`]).
    pub fn skip_lane(&mut self) -> Option<(i32, i32)> {
        self.lanes_done = self.lanes_done.saturating_add(1);
        let done = usize::from(self.lanes_done - 1);
        match self
            .config
            .pattern
            .turn_after(done, usize::from(self.config.lanes))
        {
            Some(turn) => {
                let lane = self.lane + self.direction * turn.signed_lanes();
                self.reset_in_lane(lane, -self.direction);
                Some((self.lane, self.direction))
            }
            None => {
                self.follower.reset();
                self.restart_lane();
                self.state = FieldState::Done;
                None
            }
        }
    }

    fn restart_lane(&mut self) {
        self.detector.reset();
        self.state = FieldState::InRow;
        self.command = DriveCommand::STOP;
        self.plan = None;
        self.held_speed = 0.0;
        self.held_yaw_rate = 0.0;
        self.integrated_to = None;
        self.lane_travel = 0.0;
        // Put down somewhere in a lane: how far along it is not known.
        self.lane_pos = None;
        self.lane_pos_short = false;
        self.phase_start = None;
        self.both_valid = 0;
        self.pending = None;
    }

    /// The state.
    pub fn state(&self) -> FieldState {
        self.state
    }

    /// The latest command.
    pub fn command(&self) -> DriveCommand {
        self.command
    }

    /// The wrapped follower.
    pub fn follower(&self) -> &Follower<N, F, E, G, C> {
        &self.follower
    }

    /// The settings.
    pub fn config(&self) -> &FieldConfig {
        &self.config
    }

    /// Lanes the field layer will drive in all, the first included.
    pub fn planned_lanes(&self) -> u16 {
        let c = self.config();
        if c.lanes > 0 {
            c.lanes
        } else if c.pattern.is_serpentine() {
            // A serpentine without a count never turns.
            1
        } else {
            u16::try_from(c.pattern.steps().len().saturating_add(1)).unwrap_or(u16::MAX)
        }
    }

    /// Lanes whose end has been reached.
    pub fn lanes_done(&self) -> u16 {
        self.lanes_done
    }

    /// Turns completed (the follower took over the new lane).
    pub fn turns_done(&self) -> u16 {
        self.turns_done
    }

    /// The lane the robot is in or heading for, in lanes to the left of the
    /// first lane (as seen driving the first lane).
    pub fn lane(&self) -> i32 {
        self.lane
    }

    /// `1` when driving as in the first lane, `-1` when opposite.
    pub fn direction(&self) -> i32 {
        self.direction
    }

    /// The pose in the current turn frame (meaningful in the headland).
    pub fn turn_pose(&self) -> TurnPose {
        self.pose
    }

    /// The current turn plan, in the headland.
    pub fn plan(&self) -> Option<TurnPlan> {
        self.plan
    }

    /// The end-of-row detector.
    pub fn detector(&self) -> &RowEndDetector {
        &self.detector
    }

    /// Integrates the held motion up to `now`.
    fn advance(&mut self, now: Instant) {
        self.now = Some(now);
        let Some(from) = self.integrated_to else {
            self.integrated_to = Some(now);
            return;
        };
        let Some(dt) = now.seconds_since(from) else {
            return;
        };
        self.integrated_to = Some(now);
        if !(dt > 0.0 && dt <= 1.0) {
            return;
        }
        let v = self.held_speed;
        let ds = v * dt;
        let mid = self.pose.yaw + 0.5 * self.held_yaw_rate * dt;
        self.pose.x += ds * libm::cosf(mid);
        self.pose.y += ds * libm::sinf(mid);
        self.pose.yaw = wrap(self.pose.yaw + self.held_yaw_rate * dt);
        let travel = libm::fabsf(ds);
        self.lane_travel += travel;
        if let Some(p) = self.lane_pos.as_mut() {
            *p += travel;
        }
        self.detector.travelled(travel);
    }

    /// A wheel-odometry sample: forward speed in m/s at `now`. Returns the
    /// command to send now.
    pub fn on_speed(&mut self, now: Instant, speed: f32) -> Result<DriveCommand, InputError> {
        self.follower.on_speed(now, speed)?;
        self.advance(now);
        self.held_speed = speed;
        self.steer(now);
        Ok(self.command)
    }

    /// A gyro sample: yaw rate in rad/s (positive left) at `now`. Returns the
    /// command to send now.
    pub fn on_yaw_rate(&mut self, now: Instant, yaw_rate: f32) -> Result<DriveCommand, InputError> {
        self.follower.on_yaw_rate(now, yaw_rate)?;
        self.advance(now);
        self.held_yaw_rate = yaw_rate;
        self.steer(now);
        Ok(self.command)
    }

    /// Processes one scan.
    pub fn on_scan(&mut self, scan: &Scan<N>) -> Result<FieldStep, InputError> {
        if *self.table.geometry() != scan.geometry {
            self.table.rebuild(scan.geometry);
        }
        self.advance(scan.stamp);
        let mut event = None;
        let mut step = None;
        match self.state {
            FieldState::InRow => {
                let s = self.follower.on_scan(scan)?;
                self.command = s.command;
                step = Some(s);
                let state = s.report.estimate.state;
                // Only exact positions place the end: a lower bound would
                // call the last plants of a row clutter short of the end.
                let exact = !(self.prior_end_short || self.lane_pos_short);
                let expected = self
                    .prior_end
                    .zip(self.lane_pos)
                    .filter(|_| exact)
                    .map(|(e, p)| e - p);
                self.detector.expect_end(expected);
                let known = self.detector.known_ahead();
                let offsets = self.detector.known_offsets();
                let count = count_ahead_known(
                    scan,
                    &self.table,
                    &state,
                    &self.config.row_end,
                    known,
                    offsets,
                );
                let ended = self.detector.on_count(count);
                if ended
                    && self.lane_travel >= self.config.min_row_travel
                    && self.end_is_plausible()
                {
                    event = Some(self.row_ended(scan.stamp, &state));
                }
            }
            FieldState::Enter => {
                let s = self.follower.on_scan(scan)?;
                step = Some(s);
                let m = &s.report.measurement;
                if both_fitted(m) {
                    self.both_valid = self.both_valid.saturating_add(1);
                } else {
                    self.both_valid = 0;
                }
                self.line_up(m);
                let lidar_x = self.lidar_x();
                let close = lidar_x <= self.config.row_end.near;
                if (close && self.both_valid >= self.config.entry_scans)
                    || lidar_x <= -self.config.entry_depth
                {
                    self.enter_lane();
                    self.command = s.command;
                    event = Some(FieldEvent::LaneEntered);
                } else {
                    self.steer(scan.stamp);
                }
            }
            FieldState::Out | FieldState::Back => {
                self.avoid_plants_in_the_arcs(scan);
                self.steer(scan.stamp);
            }
            _ => self.steer(scan.stamp),
        }
        if let Some(p) = self.pending.take() {
            event = event.or(Some(p));
        }
        if let Some(t) = self.given_up(scan.stamp) {
            event = Some(t);
        }
        Ok(FieldStep {
            command: self.command,
            state: self.state,
            step,
            event,
        })
    }

    /// LiDAR position along the rows of the turn frame, counted into the
    /// target lane (positive: still in the headland), metres.
    fn lidar_x(&self) -> f32 {
        self.pose.x + self.config.lidar_ahead * libm::cosf(self.pose.yaw)
    }

    /// On the way into the target lane: a measurement of both of its rows
    /// pulls the pose (its sideways position and yaw in the turn frame) a
    /// step toward where the rows put it, so that the robot lines up with the
    /// lane it sees rather than the one dead reckoning expects. Fits that do
    /// not look like the target lane (too wide, too narrow, too far off the
    /// expected pose, or seen from too far out) are ignored.
    fn line_up(&mut self, m: &crate::row_finder::RowMeasurement) {
        let Some(plan) = self.plan else {
            return;
        };
        if !(both_fitted(m) && m.valid_heading) {
            return;
        }
        let width = m.d_left + m.d_right;
        let w = self.config.lane_width;
        let (cte, heading) = (m.cte(), m.heading);
        if !(libm::fabsf(width - w) <= 0.25 * w
            && libm::fabsf(cte) <= 0.4 * w
            && libm::fabsf(heading) <= LINE_UP_MAX_ERROR
            && self.lidar_x() <= LINE_UP_FROM)
        {
            return;
        }
        // Driving into the lane (yaw π), the robot's left is −y.
        let yaw = wrap(PI + heading);
        let lidar_y = plan.target_y - cte;
        let y = lidar_y - self.config.lidar_ahead * libm::sinf(yaw);
        let dy = y - self.pose.y;
        let dyaw = wrap(yaw - self.pose.yaw);
        if libm::fabsf(dy) > LINE_UP_MAX_ERROR || libm::fabsf(dyaw) > LINE_UP_MAX_ERROR {
            return;
        }
        self.pose.y += LINE_UP_GAIN * dy;
        self.pose.yaw = wrap(self.pose.yaw + LINE_UP_GAIN * dyaw);
    }

    /// Before the first arc: a return in the ground the arcs would sweep but
    /// point turns would not (a stray plant in the headland, a metre or so
    /// past the row ends) makes the turn two point turns, which keep the
    /// body within half its diagonal of the turn points and on the line
    /// between them.
    fn avoid_plants_in_the_arcs(&mut self, scan: &Scan<N>) {
        let Some(plan) = self.plan.as_mut() else {
            return;
        };
        if !(plan.radius > 0.0) {
            return;
        }
        let r = plan.radius;
        let half_width = 0.5 * self.config.robot_width;
        let half_length = 0.5 * self.config.robot_length;
        let outer = libm::hypotf(r + half_width, half_length) + ARC_SWEEP_MARGIN;
        let inner = (r - half_width - ARC_SWEEP_MARGIN).max(0.0);
        // Point turns sweep this far along the rows, and the line between
        // their turn points.
        let point_reach = plan.turn_x + self.config.half_diagonal() + ARC_SWEEP_MARGIN;
        let across = plan.turn_x + r + half_width + ARC_SWEEP_MARGIN;
        let centres = [plan.sign * r, plan.target_y - plan.sign * r];
        let yaw = self.pose.yaw;
        let (sy, cy) = (libm::sinf(yaw), libm::cosf(yaw));
        let a = self.config.lidar_ahead;
        let (lx, ly) = (self.pose.x + a * cy, self.pose.y + a * sy);
        let beams = scan
            .raw()
            .iter()
            .zip(self.table.cos())
            .zip(self.table.sin());
        for ((range, c), s) in beams {
            if !scan.is_believable(*range) {
                continue;
            }
            let px = lx + range * (c * cy - s * sy);
            let py = ly + range * (s * cy + c * sy);
            if !(px > point_reach) {
                continue;
            }
            let in_arc = centres.iter().any(|&cy| {
                let d = libm::hypotf(px - plan.turn_x, py - cy);
                d >= inner && d <= outer
            });
            let [c1, c2] = centres;
            let between = (py - c1) * (py - c2) <= 0.0 && px <= across;
            if in_arc || between {
                plan.radius = 0.0;
                return;
            }
        }
    }

    /// Where the rows of this lane end, from the line where they began,
    /// metres (`None`: not known).
    fn end_pos(&self) -> Option<f32> {
        Some(self.lane_pos? + self.detector.end_ahead()?)
    }

    /// False while the rows seem to end well before the previous lane's rows
    /// did (the lanes of a field are about as long as each other) and the
    /// ground has not been open for [`SHORT_LANE_OPEN`] yet: a gap that
    /// looks like the end is driven into until it shows the rows beyond it.
    fn end_is_plausible(&self) -> bool {
        // A short lane position would make a true end look early; a short
        // previous lane only makes the check more lenient.
        if self.lane_pos_short {
            return true;
        }
        let (Some(prior), Some(end)) = (self.prior_end, self.end_pos()) else {
            return true;
        };
        end >= prior - SHORT_LANE_MARGIN
            || self
                .detector
                .open_for()
                .is_some_and(|d| d >= SHORT_LANE_OPEN)
    }

    fn row_ended(&mut self, now: Instant, state: &crate::estimator::RowState) -> FieldEvent {
        self.lanes_done = self.lanes_done.saturating_add(1);
        self.prior_before = (self.prior_end, self.prior_end_short);
        if let Some(end) = self.end_pos() {
            self.prior_end = Some(end);
            self.prior_end_short = self.lane_pos_short;
        }
        let done = usize::from(self.lanes_done - 1);
        let lanes = usize::from(self.config.lanes);
        let turn = self.config.pattern.turn_after(done, lanes);
        // The turn frame starts at the end of the rows.
        let lidar_x = -self.detector.end_ahead().unwrap_or(0.0);
        let h = if state.heading.is_finite() {
            state.heading
        } else {
            0.0
        };
        let lidar_y = if state.cte().is_finite() {
            state.cte()
        } else {
            0.0
        };
        let a = self.config.lidar_ahead;
        self.pose = TurnPose {
            x: lidar_x - a * libm::cosf(h),
            y: lidar_y - a * libm::sinf(h),
            yaw: h,
        };
        // Found late, already past the first arc's start: back up to it
        // (the ground just driven is clear), or, too far past it, the turn
        // starts here, tighter if the headland leaves no room for the arc.
        let planned = turn.map(|t| TurnPlan::new(t, &self.config));
        let start = planned.map(|p| self.back_up_to(&p, lidar_x));
        let past = start.map_or(0.0, |s| self.pose.x - s);
        let back = past > BACK_UP_MIN && past <= self.config.max_back_up;
        self.plan = planned.map(|p| {
            p.from_late(
                if back {
                    start.unwrap_or(p.turn_x)
                } else {
                    self.pose.x
                },
                &self.config,
            )
        });
        if let Some(t) = turn {
            self.lane += self.direction * t.signed_lanes();
        }
        self.back_from = self.pose.x;
        let phase = if back {
            FieldState::Back
        } else {
            FieldState::Out
        };
        self.enter_phase(phase, now);
        self.steer(now);
        if turn.is_some() {
            FieldEvent::RowEnd
        } else {
            FieldEvent::LastRowEnd
        }
    }

    /// Body-centre x of the turn frame where a turn found late may begin
    /// after backing up, for `plan` and the LiDAR at `lidar_x`: the plan's
    /// start, or later if the rows may go on past the frame's origin. No row
    /// was in the box ahead when it last opened, so the rows end at the
    /// latest at its near edge then; the rear keeps its room from there.
    fn back_up_to(&self, plan: &TurnPlan, lidar_x: f32) -> f32 {
        back_up_start(
            plan.turn_x,
            lidar_x,
            self.detector.open_for(),
            self.config.row_end.near,
        )
    }

    fn enter_phase(&mut self, state: FieldState, now: Instant) {
        self.state = state;
        self.phase_start = Some(now);
        if state == FieldState::Enter {
            // Steering into the lane from the turn: the finder takes up the
            // rows as they come into view, no search for a lane to lock on.
            self.follower.reset_tracking();
            self.both_valid = 0;
        }
    }

    fn enter_lane(&mut self) {
        self.turns_done = self.turns_done.saturating_add(1);
        // The new lane's rows begin about where the old lane's ended, at the
        // turn frame's x = 0.
        self.lane_pos = Some(-self.lidar_x());
        self.lane_pos_short = false;
        self.direction = -self.direction;
        self.detector.reset();
        self.state = FieldState::InRow;
        self.plan = None;
        self.lane_travel = 0.0;
        self.phase_start = None;
    }

    fn given_up(&mut self, now: Instant) -> Option<FieldEvent> {
        if !self.state.in_headland() {
            return None;
        }
        let limit = if self.state == FieldState::Back {
            self.back_up_time()
        } else {
            self.config.phase_timeout
        };
        let late = self
            .phase_start
            .and_then(|start| now.seconds_since(start))
            .is_some_and(|t| t > limit);
        if late || self.left_headland() {
            self.state = FieldState::Failed;
            self.command = DriveCommand::STOP;
            return Some(FieldEvent::TurnFailed);
        }
        None
    }

    /// Longest time backing up may take, seconds: twice what the planned
    /// stretch takes at `turn_speed`, and a second to start and stop. The
    /// LiDAR does not see behind; a robot that has backed into something
    /// and stalls is stopped here rather than pushing on.
    fn back_up_time(&self) -> f32 {
        let stretch = self.plan.map_or(0.0, |p| self.back_from - p.turn_x);
        let t = 2.0 * stretch.max(0.0) / self.config.turn_speed + 1.0;
        if t.is_finite() {
            t.min(self.config.phase_timeout)
        } else {
            self.config.phase_timeout
        }
    }

    /// True when dead reckoning puts some part of the body more than
    /// [`HEADLAND_SLACK`] past the headland's outer edge (or, for a turn
    /// begun late, past the reach of its plan), or more than a lane beyond
    /// the target lane (or a lane the wrong way): the turn is not going as
    /// planned, and what lies beyond the headland (a fence, a road, the next
    /// field) is not for the robot to find.
    fn left_headland(&self) -> bool {
        let Some(plan) = self.plan else {
            return false;
        };
        let half_diag = self.config.half_diagonal();
        let planned = plan.turn_x + plan.radius + half_diag;
        let edge = self.config.headland.max(planned) + HEADLAND_SLACK;
        let across = plan.sign * self.pose.y;
        let target = plan.sign * plan.target_y;
        let w = self.config.lane_width;
        // Backing up drives toward the rows, back inside the headland: it
        // must not get further out than where it began.
        let past_edge = if self.state == FieldState::Back {
            self.pose.x > self.back_from + HEADLAND_SLACK
        } else {
            self.pose.x + half_diag > edge
        };
        past_edge || across > target + w || across < -w
    }

    /// Track the line through `(px, py)` with direction `theta` at `speed`.
    fn track(&self, px: f32, py: f32, theta: f32, speed: f32) -> DriveCommand {
        self.track_along(px, py, theta, speed, 1.0)
    }

    /// Reverse at `speed` along the line through `(px, py)` with direction
    /// `theta`, the robot facing `theta`.
    fn track_back(&self, px: f32, py: f32, theta: f32, speed: f32) -> DriveCommand {
        self.track_along(px, py, theta, speed, -1.0)
    }

    /// Track the line forwards (`way` 1) or backwards (`way` −1, facing
    /// `theta`).
    fn track_along(&self, px: f32, py: f32, theta: f32, speed: f32, way: f32) -> DriveCommand {
        let (s, c) = (libm::sinf(theta), libm::cosf(theta));
        let e = -(self.pose.x - px) * s + (self.pose.y - py) * c;
        let he = wrap(self.pose.yaw - theta);
        // Aim at most 45° at the line; backwards, a heading to the left of
        // the line moves the robot to its right, so aim the other way.
        let aim = clamp(-1.5 * way * e, 0.8);
        let w = 2.5 * wrap(aim - he);
        DriveCommand {
            speed: way * speed,
            yaw_rate: clamp(w, self.config.max_yaw_rate),
        }
    }

    /// Arc (or point turn) of the plan.
    fn arc(&self, plan: &TurnPlan) -> DriveCommand {
        let limit = self.config.max_yaw_rate;
        if plan.radius > 0.0 {
            let mut v = self.config.turn_speed;
            let mut w = v / plan.radius;
            if w > limit {
                v *= limit / w;
                w = limit;
            }
            DriveCommand {
                speed: v,
                yaw_rate: plan.sign * w,
            }
        } else {
            DriveCommand {
                speed: 0.0,
                yaw_rate: plan.sign * 0.7 * limit,
            }
        }
    }

    /// Headland steering: updates the phase and the command from the pose.
    fn steer(&mut self, now: Instant) {
        if self.state == FieldState::Out && self.plan.is_none() {
            // The last lane: on to the row end, then stop.
            if self.lidar_x() >= 0.0 {
                self.state = FieldState::Done;
                self.command = DriveCommand::STOP;
                self.pending = Some(FieldEvent::EndOfField);
            } else {
                self.command = self.track(0.0, 0.0, 0.0, self.config.turn_speed);
            }
            return;
        }
        let Some(plan) = self.plan else {
            return;
        };
        let v = self.config.turn_speed;
        let sign = plan.sign;
        // Heading turned so far, toward the turn side, radians (0 … π).
        let turned = {
            let y = sign * self.pose.yaw;
            // Past π the wrap flips the sign: keep it near π.
            if y < -FRAC_PI_2 {
                y + 2.0 * PI
            } else {
                y
            }
        };
        loop {
            match self.state {
                FieldState::Out => {
                    if self.pose.x >= plan.turn_x {
                        self.enter_phase(FieldState::FirstTurn, now);
                        continue;
                    }
                    self.command = self.track(0.0, 0.0, 0.0, v);
                }
                FieldState::Back => {
                    if self.pose.x <= plan.turn_x {
                        self.enter_phase(FieldState::FirstTurn, now);
                        continue;
                    }
                    self.command = self.track_back(0.0, 0.0, 0.0, v);
                }
                FieldState::FirstTurn => {
                    if turned >= FRAC_PI_2 - 0.02 {
                        self.enter_phase(FieldState::Across, now);
                        continue;
                    }
                    self.command = self.arc(&plan);
                }
                FieldState::Across => {
                    let remaining = sign * (plan.target_y - self.pose.y);
                    if remaining <= plan.radius {
                        self.enter_phase(FieldState::SecondTurn, now);
                        continue;
                    }
                    let x = plan.turn_x + plan.radius;
                    self.command = self.track(x, 0.0, sign * FRAC_PI_2, v);
                }
                FieldState::SecondTurn => {
                    if turned >= PI - 0.05 {
                        self.enter_phase(FieldState::Enter, now);
                        continue;
                    }
                    self.command = self.arc(&plan);
                }
                FieldState::Enter => {
                    self.command = self.track(0.0, plan.target_y, PI, v);
                }
                _ => {}
            }
            break;
        }
    }
}

#[cfg(test)]
mod tests;
