//! The geometry of one headland turn, in a frame fixed at the end of the
//! rows: the pose in it ([`TurnPose`]) and the plan ([`TurnPlan`]).

use super::config::FieldConfig;
use super::pattern::TurnStep;

/// Pose of the body centre in the turn frame: metres and radians.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct TurnPose {
    /// Along the rows left behind, metres past their end.
    pub x: f32,
    /// To the left of the lane left behind, metres.
    pub y: f32,
    /// Yaw from the direction of the rows left behind, radians.
    pub yaw: f32,
}

/// The plan of one headland turn, in the turn frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TurnPlan {
    /// `+1` left, `-1` right.
    pub sign: f32,
    /// Centreline of the target lane, metres (signed like y).
    pub target_y: f32,
    /// Arc radius, metres (0: point turns).
    pub radius: f32,
    /// Body-centre x where the first arc starts, metres.
    pub turn_x: f32,
}

impl TurnPlan {
    /// The turn `step` for `config`: the first arc starts with the rear
    /// `clearance` plus [`END_MARGIN`] past the row end; the arc radius is
    /// half the lateral move at most, `max_turn_radius` at most, and small
    /// enough that the body stays `clearance` inside the headland (otherwise
    /// point turns).
    pub fn new(step: TurnStep, config: &FieldConfig) -> TurnPlan {
        let sign = step.side.sign();
        let offset = f32::from(step.lanes) * config.lane_width;
        let turn_x = config.clearance + 0.5 * config.robot_length + END_MARGIN;
        // Farthest reach of the body during the turn: the arc apex plus the
        // half diagonal of the footprint.
        let half_diag = config.half_diagonal();
        let room = config.headland - config.clearance - half_diag - turn_x;
        let mut radius = (0.5 * offset).min(config.max_turn_radius).min(room);
        if !(radius > 0.05) {
            radius = 0.0;
        }
        TurnPlan {
            sign,
            target_y: sign * offset,
            radius,
            turn_x,
        }
    }

    /// This plan for a robot already at body-centre `x` (metres along the
    /// lane, in the plan's frame), past the first
    /// arc's start (the rows' end found late): the turn starts there, its
    /// radius shrunk so that the body stays `clearance` inside the headland
    /// (point turns when no arc fits).
    pub fn from_late(mut self, x: f32, config: &FieldConfig) -> TurnPlan {
        if !(x > self.turn_x) {
            return self;
        }
        let room = config.headland - config.clearance - config.half_diagonal() - x;
        self.turn_x = x;
        self.radius = self.radius.min(room);
        if !(self.radius > 0.05) {
            self.radius = 0.0;
        }
        self
    }
}

/// The rows' end is known to a bin or so (the last plants of a row stand
/// apart): the rear keeps this much more than `clearance` from it before the
/// first arc, metres.
pub const END_MARGIN: f32 = 0.2;

/// How far dead reckoning may put the body past the headland's edge (or a
/// late turn's planned reach) before the turn is given up, metres: a robot
/// that starts a point turn at speed slides on about 0.1 m while it stops,
/// wheels slip, and the rows' end is known to a bin.
pub const HEADLAND_SLACK: f32 = 0.25;
