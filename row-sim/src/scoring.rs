//! Scoring (the results in docs/cli.md): what counts as an intervention, which
//! cause it is given, and the per-run accuracy figures.
//!
//! An intervention is triggered by the robot's footprint touching a stalk or a
//! fallen stalk, its centre leaving the lane (crossing a row line), its
//! heading more than 45° off the rows, or (our addition) the robot making no
//! progress for [`STALL_SECONDS`], as when the navigator holds it after losing
//! the rows: an operator would pick it up. The cause, in this order:
//! `bad_start` within 1 m of a start or reset; `gap` inside a gap or within
//! 2 m after one; `perception` when the latest estimate was off the truth by
//! more than 0.1 m in cross-track error or 10° in heading; else `control`.
//!
//! After an intervention the operator carries the robot on past whatever it
//! touched and puts it down in the middle of the lane, aligned with the rows,
//! at the first place at least [`RESET_ADVANCE_M`] further along where its
//! footprint is clear of stalks and fallen stalks ([`reset_place`]). One
//! obstacle is therefore one intervention, not one for every half metre of it.

use row_core::RowState;
use serde::{Deserialize, Serialize};

use crate::field::Field;
use crate::geometry::OrientedBox;
use crate::layout::Layout;
use crate::lidar::SensorPose;
use crate::robot::Robot;

/// Distance after a start or reset within which a failure is a bad start, metres.
pub const BAD_START_M: f32 = 1.0;
/// Distance after a gap within which a failure is blamed on the gap, metres.
pub const AFTER_GAP_M: f32 = 2.0;
/// Cross-track error beyond which the estimate counts as wrong, metres.
pub const PERCEPTION_CTE_M: f32 = 0.1;
/// Heading error beyond which the estimate counts as wrong, degrees.
pub const PERCEPTION_HEADING_DEG: f32 = 10.0;
/// Heading to the rows beyond which the robot has turned out of the lane, degrees.
pub const MAX_HEADING_DEG: f32 = 45.0;
/// No progress for this long is an intervention, seconds.
pub const STALL_SECONDS: f32 = 10.0;
/// How far along, at least, the operator puts the robot down after an
/// intervention, metres (LiDAR to LiDAR).
pub const RESET_ADVANCE_M: f32 = 0.5;
/// Step of the operator's search, beyond [`RESET_ADVANCE_M`], for a place
/// where the robot's footprint touches nothing, metres.
pub const RESET_SEARCH_STEP_M: f32 = 0.02;
/// Accuracy of a lane-width estimate that counts as good, metres.
pub const LANE_WIDTH_TOLERANCE_M: f32 = 0.05;

/// What the robot did that needed the operator.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Deserialize, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Trigger {
    /// The footprint touched a stalk or a fallen stalk.
    Collision,
    /// The body centre crossed a row line.
    LeftLane,
    /// More than 45° off the rows.
    Heading,
    /// No progress for [`STALL_SECONDS`] (in a headland: the turn given
    /// up, or no motion for as long).
    Stalled,
    /// The field layer declared the row end more than
    /// [`EARLY_ROW_END_M`](crate::field_run::EARLY_ROW_END_M) before the
    /// lane's last plant.
    RowEndEarly,
}

/// The paper's intervention causes.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Deserialize, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Cause {
    /// Within 1 m of a start or reset.
    BadStart,
    /// Inside a gap or within 2 m after it.
    Gap,
    /// The estimate was wrong at that moment.
    Perception,
    /// Anything else.
    Control,
    /// In a headland turn: a plant touched, the headland left, the wrong
    /// lane entered or the turn given up.
    Turn,
}

/// The truth about the robot's place in the lane, at the LiDAR.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Truth {
    /// Distance along the lane, metres.
    pub s: f32,
    /// Perpendicular distance to the left row line, metres.
    pub d_left: f32,
    /// Perpendicular distance to the right row line, metres.
    pub d_right: f32,
    /// Heading relative to the rows, radians (nose toward the left row positive).
    pub heading: f32,
}

impl Truth {
    /// The truth for a LiDAR at `pose`, searching near `hint` along the lane.
    pub fn at(layout: &Layout, pose: SensorPose, hint: f32) -> Truth {
        let (s, lateral) = layout.project(pose.x, pose.y, hint);
        let (left, right) = layout.lane_rows(s);
        let theta = layout.centre(s).theta;
        Truth {
            s,
            d_left: left - lateral,
            d_right: lateral - right,
            heading: wrap(pose.yaw - theta),
        }
    }

    /// Cross-track error, metres (positive left of the lane centre).
    pub fn cte(&self) -> f32 {
        0.5 * (self.d_right - self.d_left)
    }

    /// Lane width, metres.
    pub fn lane_width(&self) -> f32 {
        self.d_left + self.d_right
    }
}

/// An estimate's error against the truth at the time it was made.
#[derive(Clone, Copy, Debug, PartialEq, Deserialize, Serialize)]
pub struct EstimateError {
    /// Cross-track error of the estimate minus the truth, metres.
    pub cte: f32,
    /// Heading of the estimate minus the truth, radians.
    pub heading: f32,
}

impl EstimateError {
    /// The error of the estimate `est` against the truth `truth` it was made at.
    pub fn between(est: &RowState, truth: &Truth) -> Self {
        EstimateError {
            cte: est.cte() - truth.cte(),
            heading: wrap(est.heading - truth.heading),
        }
    }

    /// Whether the estimate counts as a perception failure.
    pub fn is_wrong(&self) -> bool {
        self.cte.abs() > PERCEPTION_CTE_M
            || self.heading.abs() > PERCEPTION_HEADING_DEG.to_radians()
    }
}

/// Wraps an angle into `[-π, π)`.
pub fn wrap(a: f32) -> f32 {
    row_core::angle::wrap(a)
}

/// The trigger, if any, for the robot where it is now. `hint` is its body
/// centre's last distance along the lane.
pub fn trigger(field: &crate::field::Field, robot: &Robot, hint: f32) -> (Option<Trigger>, f32) {
    let (s, lateral) = field.layout.project(robot.x, robot.y, hint);
    if field.body_scene().touches(&robot.footprint()) {
        return (Some(Trigger::Collision), s);
    }
    let (left, right) = field.layout.lane_rows(s);
    if lateral > left || lateral < right {
        return (Some(Trigger::LeftLane), s);
    }
    let heading = wrap(robot.yaw - field.layout.centre(s).theta);
    if heading.abs() > MAX_HEADING_DEG.to_radians() {
        return (Some(Trigger::Heading), s);
    }
    (None, s)
}

/// Where the operator puts the robot down after an intervention.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct ResetPlace {
    /// Distance of the LiDAR along the lane, metres.
    pub s: f32,
    /// World position of the body centre, metres.
    pub x: f32,
    /// See `x`.
    pub y: f32,
    /// Heading: the rows' direction there, radians.
    pub yaw: f32,
}

impl ResetPlace {
    /// The robot's footprint put down here.
    pub fn footprint(&self) -> OrientedBox {
        Robot::footprint_at(self.x, self.y, self.yaw)
    }
}

/// The robot centred in the lane and aligned with the rows, its LiDAR at
/// distance `s` along the lane.
pub fn centred_at(layout: &Layout, s: f32) -> ResetPlace {
    let (left, right) = layout.lane_rows(s);
    let (lx, ly) = layout.point(s, 0.5 * (left + right));
    let yaw = layout.centre(s).theta;
    let (x, y) = Robot::centre_for_lidar(lx, ly, yaw);
    ResetPlace { s, x, y, yaw }
}

/// Where the operator puts the robot down after an intervention with the
/// LiDAR at `s` metres along the lane: centred and aligned
/// ([`centred_at`]) at the first distance `s + RESET_ADVANCE_M + k ·
/// RESET_SEARCH_STEP_M` (k = 0, 1, …) where the footprint touches nothing
/// the body can touch (stalk bases, fallen stalks). `None` when no such
/// place is left before the lane end: the run is over there.
pub fn reset_place(field: &Field, s: f32) -> Option<ResetPlace> {
    let first = s + RESET_ADVANCE_M;
    let end = field.layout.length;
    if !first.is_finite() || first >= end {
        return None;
    }
    // A whole number of steps, so that the places tried do not depend on
    // rounding accumulated along the search.
    let steps = ((end - first) / RESET_SEARCH_STEP_M).ceil() as u32;
    (0..steps)
        .map(|k| first + k as f32 * RESET_SEARCH_STEP_M)
        .take_while(|&s| s < end)
        .map(|s| centred_at(&field.layout, s))
        .find(|place| !field.body_scene().touches(&place.footprint()))
}

/// The cause of an intervention with the LiDAR at `s`, `since_start` metres
/// after the last start or reset, with the latest estimate's error (`None`
/// when no scan was processed since the reset).
pub fn cause(layout: &Layout, s: f32, since_start: f32, error: Option<EstimateError>) -> Cause {
    if since_start < BAD_START_M {
        Cause::BadStart
    } else if layout.near_gap(s, AFTER_GAP_M) {
        Cause::Gap
    } else if error.is_some_and(|e| e.is_wrong()) {
        Cause::Perception
    } else {
        Cause::Control
    }
}

/// Interventions by cause (names as in the results JSON, docs/cli.md).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Deserialize, Serialize)]
pub struct Interventions {
    /// Within 1 m of a start or reset.
    pub bad_start: u32,
    /// Neither of the others.
    pub control: u32,
    /// Inside or just after a gap.
    pub gap: u32,
    /// The estimate was wrong.
    pub perception: u32,
    /// In a headland turn (0 in single-lane runs).
    pub turn: u32,
    /// All of them.
    pub total: u32,
}

impl Interventions {
    /// Counts one more.
    pub fn add(&mut self, cause: Cause) {
        match cause {
            Cause::BadStart => self.bad_start += 1,
            Cause::Control => self.control += 1,
            Cause::Gap => self.gap += 1,
            Cause::Perception => self.perception += 1,
            Cause::Turn => self.turn += 1,
        }
        self.total += 1;
    }

    /// Sums two counts.
    pub fn merge(&mut self, other: &Interventions) {
        self.bad_start += other.bad_start;
        self.control += other.control;
        self.gap += other.gap;
        self.perception += other.perception;
        self.turn += other.turn;
        self.total += other.total;
    }
}

/// Root-mean-square errors of the estimate (names as in the results JSON,
/// docs/cli.md).
#[derive(Clone, Copy, Debug, Default, PartialEq, Deserialize, Serialize)]
pub struct Rmse {
    /// Left distance, metres.
    pub d_left: f64,
    /// Right distance, metres.
    pub d_right: f64,
    /// Heading, degrees.
    pub heading_deg: f64,
}

/// Running accuracy of the estimates over a run.
#[derive(Clone, Debug, Default)]
pub struct Accuracy {
    n: u64,
    sq: [f64; 3],
    lane_width_good: u64,
}

impl Accuracy {
    /// Adds one scan's estimate `(d_left, d_right, heading)` against `truth`.
    /// A scan without a finite estimate (a controller over ROS 2 whose
    /// estimate for that scan did not come in time) is not scored.
    pub fn add(&mut self, d_left: f32, d_right: f32, heading: f32, truth: &Truth) {
        if !(d_left.is_finite() && d_right.is_finite() && heading.is_finite()) {
            return;
        }
        let e = [
            f64::from(d_left - truth.d_left),
            f64::from(d_right - truth.d_right),
            f64::from(wrap(heading - truth.heading).to_degrees()),
        ];
        for (s, e) in self.sq.iter_mut().zip(e) {
            *s += e * e;
        }
        if (d_left + d_right - truth.lane_width()).abs() <= LANE_WIDTH_TOLERANCE_M {
            self.lane_width_good += 1;
        }
        self.n += 1;
    }

    /// Scans counted.
    pub fn count(&self) -> u64 {
        self.n
    }

    /// The RMSEs (zeros without scans).
    pub fn rmse(&self) -> Rmse {
        if self.n == 0 {
            return Rmse::default();
        }
        let n = self.n as f64;
        Rmse {
            d_left: (self.sq[0] / n).sqrt(),
            d_right: (self.sq[1] / n).sqrt(),
            heading_deg: (self.sq[2] / n).sqrt(),
        }
    }

    /// Fraction of lane-width estimates within 5 cm of the truth (0 without scans).
    pub fn lane_width_within(&self) -> f64 {
        if self.n == 0 {
            0.0
        } else {
            self.lane_width_good as f64 / self.n as f64
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::field::Field;
    use crate::field_file::{FieldSpec, Gap, Side};
    use crate::robot::RobotParams;

    fn field() -> Field {
        let spec = FieldSpec {
            length: 30.0,
            lane_width: 0.76,
            lane_width_sd: 0.0,
            plant_jitter: 0.0,
            plant_spacing_sd: 0.0,
            stalk_diameter: [0.02, 0.02],
            leaves_per_plant: 0.0,
            gaps: vec![Gap {
                at: 10.0,
                length: 2.0,
                side: Side::Both,
            }],
            ..Default::default()
        };
        Field::generate(&spec, 1)
    }

    /// The trigger of a robot at (`x`, `y`), m, heading along the lane, at
    /// progress `x`.
    fn trigger_at(f: &Field, x: f32, y: f32) -> Option<Trigger> {
        trigger(f, &robot_at(x, y, 0.0), x).0
    }

    fn robot_at(x: f32, y: f32, yaw: f32) -> Robot {
        Robot::new(RobotParams::default(), x, y, yaw).0
    }

    #[test]
    fn centred_and_aligned_is_fine() {
        let f = field();
        assert_eq!(trigger_at(&f, 5.0, 0.0), None);
        assert_eq!(trigger(&f, &robot_at(5.0, 0.15, 0.2), 5.0).0, None);
    }

    #[test]
    fn touching_a_stalk_is_a_collision() {
        // Rows at ±0.38 with 1 cm stalks: the body edge at 0.16 + 0.22 = 0.38.
        let f = field();
        assert_eq!(trigger_at(&f, 5.0, 0.22), Some(Trigger::Collision));
        assert_eq!(trigger_at(&f, 5.0, -0.22), Some(Trigger::Collision));
    }

    #[test]
    fn touching_a_fallen_stalk_is_a_collision() {
        let mut spec = field().spec;
        spec.fallen_stalks_per_100m = 300.0;
        let f = Field::generate(&spec, 2);
        let fallen = f.fallen[0];
        // Put the robot's corner on the fallen stalk's tip.
        let r = robot_at(fallen.bx, fallen.by, 0.0);
        assert!(f.body_scene().touches(&r.footprint()));
        let (t, _) = trigger(&f, &r, fallen.bx);
        assert_eq!(t, Some(Trigger::Collision));
    }

    #[test]
    fn leaving_the_lane_through_a_gap() {
        // In the gap there are no stalks to touch; the centre crosses the row line.
        let f = field();
        assert_eq!(trigger_at(&f, 11.0, 0.40), Some(Trigger::LeftLane));
        assert_eq!(trigger_at(&f, 11.0, -0.40), Some(Trigger::LeftLane));
        assert_eq!(trigger_at(&f, 11.0, 0.30), None);
    }

    #[test]
    fn turning_across_the_rows() {
        // In the gap, centred, turned 50°: heading trigger (not a collision).
        let f = field();
        let (t, _) = trigger(&f, &robot_at(11.0, 0.0, 50f32.to_radians()), 11.0);
        assert_eq!(t, Some(Trigger::Heading));
        let (t, _) = trigger(&f, &robot_at(11.0, 0.0, -40f32.to_radians()), 11.0);
        assert_eq!(t, None);
    }

    #[test]
    fn causes_in_order() {
        let f = field();
        let l = &f.layout;
        let good = Some(EstimateError {
            cte: 0.02,
            heading: 0.02,
        });
        let off_cte = Some(EstimateError {
            cte: 0.12,
            heading: 0.0,
        });
        let off_heading = Some(EstimateError {
            cte: 0.0,
            heading: -0.2,
        });
        assert_eq!(cause(l, 5.0, 0.5, off_cte), Cause::BadStart);
        assert_eq!(
            cause(l, 10.5, 0.5, good),
            Cause::BadStart,
            "bad start wins over gap"
        );
        assert_eq!(cause(l, 10.5, 3.0, off_cte), Cause::Gap, "inside the gap");
        assert_eq!(cause(l, 13.9, 3.0, good), Cause::Gap, "within 2 m after it");
        assert_eq!(
            cause(l, 14.1, 3.0, good),
            Cause::Control,
            "past 2 m after it"
        );
        assert_eq!(cause(l, 9.9, 3.0, good), Cause::Control, "before the gap");
        assert_eq!(cause(l, 20.0, 3.0, off_cte), Cause::Perception);
        assert_eq!(cause(l, 20.0, 3.0, off_heading), Cause::Perception);
        assert_eq!(cause(l, 20.0, 3.0, None), Cause::Control);
    }

    #[test]
    fn truth_and_accuracy() {
        let f = field();
        let t = Truth::at(
            &f.layout,
            SensorPose {
                x: 5.0,
                y: 0.1,
                yaw: 0.1,
            },
            5.0,
        );
        assert!((t.d_left - 0.28).abs() < 1e-4 && (t.d_right - 0.48).abs() < 1e-4);
        assert!((t.cte() - 0.1).abs() < 1e-4 && (t.heading - 0.1).abs() < 1e-6);
        let mut a = Accuracy::default();
        a.add(0.28, 0.48, 0.1, &t);
        a.add(0.31, 0.52, 0.1 + 2f32.to_radians(), &t);
        let r = a.rmse();
        assert!((r.d_left - (0.03f64.powi(2) / 2.0).sqrt()).abs() < 1e-4);
        assert!((r.heading_deg - (2.0f64 / 2f64.sqrt())).abs() < 1e-3);
        assert!((a.lane_width_within() - 0.5).abs() < 1e-9);
        let mut i = Interventions::default();
        i.add(Cause::Gap);
        i.add(Cause::Control);
        assert_eq!((i.gap, i.control, i.total), (1, 1, 2));
    }
}
