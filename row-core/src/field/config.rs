//! How the field layer drives a field: [`FieldConfig`], its defaults and
//! its checks.

use super::pattern::TurnPattern;
use super::row_end::RowEndConfig;
use crate::config_error::{check, ConfigError};

/// How to drive the field.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FieldConfig {
    /// Row spacing, metres.
    pub lane_width: f32,
    /// Depth of the headland past the row ends, metres.
    pub headland: f32,
    /// Lanes to drive in all, the first included (0: as many as the pattern
    /// has turns plus one; a serpentine needs a count). 1 stops at the first
    /// row end.
    pub lanes: u16,
    /// Turns to make.
    pub pattern: TurnPattern,
    /// End-of-row detection.
    pub row_end: RowEndConfig,
    /// Forward speed in the headland, m/s.
    pub turn_speed: f32,
    /// Largest arc radius of a turn, metres.
    pub max_turn_radius: f32,
    /// Largest yaw rate commanded in the headland, rad/s.
    pub max_yaw_rate: f32,
    /// Robot length, metres.
    pub robot_length: f32,
    /// Robot width, metres.
    pub robot_width: f32,
    /// Distance from the body centre forward to the LiDAR, metres.
    pub lidar_ahead: f32,
    /// Distance the rear keeps from the row ends before turning, and the
    /// body from the headland's outer edge, metres.
    pub clearance: f32,
    /// Travel in a lane before its end may be detected, metres.
    pub min_row_travel: f32,
    /// Consecutive scans with both rows valid that hand the entry over to
    /// the follower.
    pub entry_scans: u32,
    /// The follower takes over at the latest once the LiDAR is this far into
    /// the new lane, metres.
    pub entry_depth: f32,
    /// Longest time a headland phase may take before the layer gives up and
    /// stops, seconds.
    pub phase_timeout: f32,
    /// Farthest the robot backs up, metres, when the row end is found with
    /// it already past the first arc's start: it reverses at `turn_speed`
    /// along the lane's line to that start and turns as planned. Found later
    /// than this (or with 0: a robot that must not reverse), the turn starts
    /// where the robot is, tightened to fit the headland.
    pub max_back_up: f32,
}

impl Default for FieldConfig {
    fn default() -> Self {
        FieldConfig {
            lane_width: 0.76,
            headland: 3.0,
            lanes: 1,
            pattern: TurnPattern::default(),
            row_end: RowEndConfig::default(),
            turn_speed: 0.4,
            max_turn_radius: 0.6,
            max_yaw_rate: 1.5,
            robot_length: 0.54,
            robot_width: 0.32,
            lidar_ahead: 0.27,
            clearance: 0.15,
            min_row_travel: 2.0,
            entry_scans: 3,
            entry_depth: 0.8,
            phase_timeout: 30.0,
            max_back_up: 2.0,
        }
    }
}

impl FieldConfig {
    /// Half the diagonal of the robot's footprint, metres: how far any part
    /// of the body reaches from its centre, whatever its heading.
    pub fn half_diagonal(&self) -> f32 {
        0.5 * libm::sqrtf(
            self.robot_length * self.robot_length + self.robot_width * self.robot_width,
        )
    }

    /// Checks every field against its [`bounds`](super::bounds); names the first bad one.
    pub fn validate(&self) -> Result<(), ConfigError> {
        use super::bounds::field as b;
        check(b::LANE_WIDTH.accepts(self.lane_width), "lane_width")?;
        check(b::HEADLAND.accepts(self.headland), "headland")?;
        self.row_end.validate()?;
        check(b::TURN_SPEED.accepts(self.turn_speed), "turn_speed")?;
        check(
            b::MAX_TURN_RADIUS.accepts(self.max_turn_radius),
            "max_turn_radius",
        )?;
        check(b::MAX_YAW_RATE.accepts(self.max_yaw_rate), "max_yaw_rate")?;
        check(b::ROBOT_LENGTH.accepts(self.robot_length), "robot_length")?;
        check(b::ROBOT_WIDTH.accepts(self.robot_width), "robot_width")?;
        check(b::LIDAR_AHEAD.accepts(self.lidar_ahead), "lidar_ahead")?;
        check(b::CLEARANCE.accepts(self.clearance), "clearance")?;
        check(
            b::MIN_ROW_TRAVEL.accepts(self.min_row_travel),
            "min_row_travel",
        )?;
        check(
            b::ENTRY_SCANS.accepts_count(self.entry_scans),
            "entry_scans",
        )?;
        check(b::ENTRY_DEPTH.accepts(self.entry_depth), "entry_depth")?;
        check(
            b::PHASE_TIMEOUT.accepts(self.phase_timeout),
            "phase_timeout",
        )?;
        check(b::MAX_BACK_UP_M.accepts(self.max_back_up), "max_back_up")
    }
}
