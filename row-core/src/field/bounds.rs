//! The accepted range of every numeric setting of the field layer
//! ([`FieldConfig`](super::FieldConfig) and
//! [`RowEndConfig`](super::RowEndConfig)), one table that the `validate`
//! methods check and a configuration reader quotes in its messages.
//!
//! The bounds keep every rule of the field layer working: a setting that
//! would switch a rule off (a row that never counts as held, a lane whose end
//! is never looked for, a headland phase that never times out, a hand-over
//! to the follower that never comes) is refused, not merely discouraged.
//! Why each bound is where it is stands on its constant.

/// The accepted range of one setting.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Bound {
    /// The setting's name in its config struct.
    pub field: &'static str,
    /// Smallest accepted value, in `unit`.
    pub min: f32,
    /// True if `min` itself is refused: the value must lie above it.
    pub above_min: bool,
    /// Largest accepted value, in `unit`.
    pub max: f32,
    /// Unit of the value (`"m"`, `"s"`, `"m/s"`, `"rad"`, `"rad/s"`; empty
    /// for counts and fractions).
    pub unit: &'static str,
    /// What else the value must satisfy, relative to other settings, as the
    /// end of a sentence (empty: nothing).
    pub also: &'static str,
}

impl Bound {
    /// True for a finite value within the range (the relative condition in
    /// `also` is checked by `validate`).
    pub fn accepts(&self, v: f32) -> bool {
        let low = if self.above_min {
            v > self.min
        } else {
            v >= self.min
        };
        v.is_finite() && low && v <= self.max
    }

    /// True for a count within the range.
    pub fn accepts_count(&self, n: u32) -> bool {
        // Counts are bounded far below 2^24: a larger one is refused
        // whatever its rounding to f32.
        n <= 1 << 24 && self.accepts(n as f32)
    }
}

const fn closed(field: &'static str, min: f32, max: f32, unit: &'static str) -> Bound {
    Bound {
        field,
        min,
        above_min: false,
        max,
        unit,
        also: "",
    }
}

const fn above(field: &'static str, min: f32, max: f32, unit: &'static str) -> Bound {
    Bound {
        field,
        min,
        above_min: true,
        max,
        unit,
        also: "",
    }
}

const fn with(b: Bound, also: &'static str) -> Bound {
    Bound { also, ..b }
}

/// Most scans a band must hold its row in before the row counts
/// ([`RowEndConfig::confirm_scans`](super::RowEndConfig::confirm_scans)):
/// 1 s at the UST-10LX's 40 Hz, 4 s at 10 Hz, so a row seen again after a
/// gap counts well within the navigator's 4 s row-loss timeout at any rate
/// from 10 Hz up. Unbounded, no row would ever count and every scan would
/// look like open ground.
pub const MAX_CONFIRM_SCANS: u32 = 40;

/// Most scans with both rows valid that hand a new lane to the follower
/// ([`FieldConfig::entry_scans`](super::FieldConfig::entry_scans)): the same
/// second at 40 Hz as [`MAX_CONFIRM_SCANS`].
pub const MAX_ENTRY_SCANS: u32 = 40;

/// Deepest the robot drives into a new lane on odometry alone before the
/// follower takes over, metres
/// ([`FieldConfig::entry_depth`](super::FieldConfig::entry_depth)): about
/// four robot lengths. Deeper, the body drives among the plants with no row
/// fit steering it; unbounded, the hand-over by depth never comes.
pub const MAX_ENTRY_DEPTH: f32 = 2.0;

/// Longest travel in a lane before its end is looked for, metres
/// ([`FieldConfig::min_row_travel`](super::FieldConfig::min_row_travel)):
/// a lane shorter than this would be driven off its end, so a larger value
/// switches row-end detection off for the short lanes of research plots.
pub const MAX_MIN_ROW_TRAVEL: f32 = 10.0;

/// Longest a headland phase may take before the layer gives up, seconds
/// ([`FieldConfig::phase_timeout`](super::FieldConfig::phase_timeout)): the
/// navigator's default headland timeout, so the layer's own give-up can
/// still come first.
pub const MAX_PHASE_TIMEOUT: f32 = 60.0;

/// Farthest the robot may back up to a turn's start, metres
/// ([`FieldConfig::max_back_up`](super::FieldConfig::max_back_up)): it
/// reverses on odometry with the LiDAR looking the other way.
pub const MAX_BACK_UP: f32 = 5.0;

/// Farthest ahead the row-end box may reach, metres
/// ([`RowEndConfig::far`](super::RowEndConfig::far)): the UST-10LX's rated
/// range. Beyond it no return comes back and every band looks empty.
pub const MAX_ROW_END_FAR: f32 = 10.0;

/// Bounds of [`RowEndConfig`](super::RowEndConfig)'s settings.
pub mod row_end {
    use super::*;

    /// `near`: the box starts in front of the LiDAR, before `far`.
    pub const NEAR: Bound = with(above("near", 0.0, 5.0, "m"), "and below field.row_end.far");
    /// `far`: within the LiDAR's range ([`MAX_ROW_END_FAR`]).
    pub const FAR: Bound = with(
        above("far", 0.0, MAX_ROW_END_FAR, "m"),
        "and beyond field.row_end.near",
    );
    /// `band`: a band wider than a metre takes in the next row out.
    pub const BAND: Bound = above("band", 0.0, 1.0, "m");
    /// `bin`: the box holds at most [`MAX_BINS`](super::super::row_end::MAX_BINS) bins.
    pub const BIN: Bound = with(
        above("bin", 0.0, 1.0, "m"),
        "and cut far - near into at most 64 bins",
    );
    /// `min_run`: at least one bin, no more than the box holds.
    pub const MIN_RUN: Bound = with(
        closed("min_run", 1.0, 64.0, ""),
        "and at most the bins of the box, (far - near) / bin",
    );
    /// `row_step`: half a metre sideways is no longer one row.
    pub const ROW_STEP: Bound = above("row_step", 0.0, 0.5, "m");
    /// `confirm_scans`: see [`MAX_CONFIRM_SCANS`].
    pub const CONFIRM_SCANS: Bound = closed("confirm_scans", 1.0, MAX_CONFIRM_SCANS as f32, "");
    /// `open_travel`: the open ground is seen within the box; asking for
    /// more travel than the box is long means the rows end behind the LiDAR.
    pub const OPEN_TRAVEL: Bound = with(
        above("open_travel", 0.0, MAX_ROW_END_FAR, "m"),
        "and at most far - near",
    );
    /// `lead`: within the box either way.
    pub const LEAD: Bound = with(
        closed("lead", -MAX_ROW_END_FAR, MAX_ROW_END_FAR, "m"),
        "and at most far in size",
    );
    /// `sector`: less than a right angle each side.
    pub const SECTOR: Bound = above("sector", 0.0, 1.57, "rad");
    /// `max_blocked`: a fraction.
    pub const MAX_BLOCKED: Bound = closed("max_blocked", 0.0, 1.0, "");
    /// `max_band_hidden`: a fraction (1: a band is never hidden).
    pub const MAX_BAND_HIDDEN: Bound = closed("max_band_hidden", 0.0, 1.0, "");

    /// Every bound, in the struct's order.
    pub const ALL: [Bound; 12] = [
        NEAR,
        FAR,
        BAND,
        BIN,
        MIN_RUN,
        ROW_STEP,
        CONFIRM_SCANS,
        OPEN_TRAVEL,
        LEAD,
        SECTOR,
        MAX_BLOCKED,
        MAX_BAND_HIDDEN,
    ];
}

/// Bounds of [`FieldConfig`](super::FieldConfig)'s numeric settings.
pub mod field {
    use super::*;

    /// `lane_width`: the row finder's own range.
    pub const LANE_WIDTH: Bound = above("lane_width", 0.0, 3.0, "m");
    /// `headland`: as deep as a simulated field's may be.
    pub const HEADLAND: Bound = above("headland", 0.0, 50.0, "m");
    /// `turn_speed`.
    pub const TURN_SPEED: Bound = above("turn_speed", 0.0, 2.0, "m/s");
    /// `max_turn_radius`: wider arcs do not fit any headland of the bound.
    pub const MAX_TURN_RADIUS: Bound = closed("max_turn_radius", 0.0, 10.0, "m");
    /// `max_yaw_rate`.
    pub const MAX_YAW_RATE: Bound = above("max_yaw_rate", 0.0, 5.0, "rad/s");
    /// `robot_length`.
    pub const ROBOT_LENGTH: Bound = above("robot_length", 0.0, 3.0, "m");
    /// `robot_width`.
    pub const ROBOT_WIDTH: Bound = above("robot_width", 0.0, 3.0, "m");
    /// `lidar_ahead`.
    pub const LIDAR_AHEAD: Bound = closed("lidar_ahead", 0.0, 3.0, "m");
    /// `clearance`.
    pub const CLEARANCE: Bound = closed("clearance", 0.0, 2.0, "m");
    /// `min_row_travel`: see [`MAX_MIN_ROW_TRAVEL`].
    pub const MIN_ROW_TRAVEL: Bound = closed("min_row_travel", 0.0, MAX_MIN_ROW_TRAVEL, "m");
    /// `entry_scans`: see [`MAX_ENTRY_SCANS`]; 0 would hand over on no
    /// evidence at all.
    pub const ENTRY_SCANS: Bound = closed("entry_scans", 1.0, MAX_ENTRY_SCANS as f32, "");
    /// `entry_depth`: see [`MAX_ENTRY_DEPTH`].
    pub const ENTRY_DEPTH: Bound = closed("entry_depth", 0.0, MAX_ENTRY_DEPTH, "m");
    /// `phase_timeout`: see [`MAX_PHASE_TIMEOUT`].
    pub const PHASE_TIMEOUT: Bound = above("phase_timeout", 0.0, MAX_PHASE_TIMEOUT, "s");
    /// `max_back_up`: see [`MAX_BACK_UP`].
    pub const MAX_BACK_UP_M: Bound = closed("max_back_up", 0.0, MAX_BACK_UP, "m");

    /// Every bound, in the struct's order.
    pub const ALL: [Bound; 14] = [
        LANE_WIDTH,
        HEADLAND,
        TURN_SPEED,
        MAX_TURN_RADIUS,
        MAX_YAW_RATE,
        ROBOT_LENGTH,
        ROBOT_WIDTH,
        LIDAR_AHEAD,
        CLEARANCE,
        MIN_ROW_TRAVEL,
        ENTRY_SCANS,
        ENTRY_DEPTH,
        PHASE_TIMEOUT,
        MAX_BACK_UP_M,
    ];
}

/// The bound of a [`FieldConfig`](super::FieldConfig) setting by its field
/// name (as a [`ConfigError`](crate::ConfigError) names it).
pub fn field_bound(name: &str) -> Option<Bound> {
    field::ALL.iter().copied().find(|b| b.field == name)
}

/// The bound of a [`RowEndConfig`](super::RowEndConfig) setting by its field
/// name.
pub fn row_end_bound(name: &str) -> Option<Bound> {
    row_end::ALL.iter().copied().find(|b| b.field == name)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::field::{FieldConfig, RowEndConfig};
    use crate::ConfigError;

    #[test]
    fn settings_that_would_switch_a_rule_off_are_refused() {
        /// The defaults with one setting changed.
        fn with(set: impl FnOnce(&mut FieldConfig)) -> FieldConfig {
            let mut c = FieldConfig::default();
            set(&mut c);
            c
        }
        let with_row_end = |set: fn(&mut RowEndConfig)| with(|c| set(&mut c.row_end));
        for (config, field) in [
            (
                with_row_end(|r| r.confirm_scans = u32::MAX),
                "confirm_scans",
            ),
            (
                with_row_end(|r| r.confirm_scans = MAX_CONFIRM_SCANS + 1),
                "confirm_scans",
            ),
            (with_row_end(|r| r.open_travel = 1e9), "open_travel"),
            (with_row_end(|r| r.far = 1e9), "far"),
            (with(|c| c.entry_depth = 1e9), "entry_depth"),
            (with(|c| c.entry_scans = 0), "entry_scans"),
            (with(|c| c.min_row_travel = 1e9), "min_row_travel"),
            (with(|c| c.phase_timeout = f32::INFINITY), "phase_timeout"),
            (with(|c| c.max_back_up = 100.0), "max_back_up"),
        ] {
            assert_eq!(config.validate(), Err(ConfigError { field }));
        }
        assert_eq!(FieldConfig::default().validate(), Ok(()));
    }

    #[test]
    fn every_bound_takes_its_ends_and_refuses_beyond_them() {
        for b in field::ALL.iter().chain(row_end::ALL.iter()) {
            assert!(b.min < b.max, "{}", b.field);
            assert_eq!(b.accepts(b.min), !b.above_min, "{}", b.field);
            assert!(b.accepts(b.max), "{}", b.field);
            assert!(!b.accepts(b.max + 0.01 * (b.max - b.min)), "{}", b.field);
            assert!(!b.accepts(b.min - 0.01 * (b.max - b.min)), "{}", b.field);
            assert!(!b.accepts(f32::NAN), "{}", b.field);
            assert_eq!(field_bound(b.field).or(row_end_bound(b.field)), Some(*b));
        }
        assert!(!row_end::CONFIRM_SCANS.accepts_count(u32::MAX));
        assert!(row_end::CONFIRM_SCANS.accepts_count(MAX_CONFIRM_SCANS));
        assert_eq!(field_bound("pattern"), None);
    }

    #[test]
    fn the_defaults_lie_inside_every_bound() {
        let f = FieldConfig::default();
        let r = f.row_end;
        let values = [
            f.lane_width,
            f.headland,
            f.turn_speed,
            f.max_turn_radius,
            f.max_yaw_rate,
            f.robot_length,
            f.robot_width,
            f.lidar_ahead,
            f.clearance,
            f.min_row_travel,
            f.entry_scans as f32,
            f.entry_depth,
            f.phase_timeout,
            f.max_back_up,
        ];
        for (b, v) in field::ALL.iter().zip(values) {
            assert!(b.accepts(v) && v < b.max, "{} = {v}", b.field);
        }
        let values = [
            r.near,
            r.far,
            r.band,
            r.bin,
            r.min_run as f32,
            r.row_step,
            r.confirm_scans as f32,
            r.open_travel,
            r.lead,
            r.sector,
            r.max_blocked,
            r.max_band_hidden,
        ];
        for (b, v) in row_end::ALL.iter().zip(values) {
            assert!(b.accepts(v), "{} = {v}", b.field);
        }
    }
}
