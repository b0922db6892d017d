//! Telling the end of the rows from a gap in them.
//!
//! The scan is looked at in a box ahead of the robot, rotated into the row
//! direction by the current heading estimate: two wide bands along the
//! lane's left and right rows (each on its own side of the robot), from
//! `near` to `far` metres ahead. Each band is cut into
//! bins along the row; a bin holding at least one return counts as planted.
//! The ground ahead is *open* when both bands hold at most `max_bins`
//! planted bins (a stray plant or a weed), and the box was in view: most
//! beams toward it reach past `near` (a weed or a leaf right in front of the
//! LiDAR hides everything behind it, which is not open ground). A gap a couple of metres long
//! leaves the rows continuing further ahead inside the box, so it is not
//! open; the end of the field is. The rows have ended once the ground ahead
//! has stayed open for `open_travel` metres of odometry.

use crate::beam_table::BeamTable;
use crate::config_error::{check, positive, ConfigError};
use crate::estimator::RowState;
use crate::scan::Scan;

/// Most bins a band is cut into.
pub const MAX_BINS: usize = 64;

/// Where to look and how much must be missing.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(default, deny_unknown_fields))]
pub struct RowEndConfig {
    /// Start of the box ahead of the LiDAR, metres.
    pub near: f32,
    /// End of the box ahead of the LiDAR, metres (beyond the longest gap a
    /// row may have, and within the LiDAR's range).
    pub far: f32,
    /// Half width of each band around its row line, metres (wide: the far
    /// end of a row moves sideways with any heading error).
    pub band: f32,
    /// Length of a bin along the row, metres.
    pub bin: f32,
    /// Planted bins a band may hold and still count as empty.
    pub max_bins: u32,
    /// Odometry travel with the ground ahead open before the rows count as
    /// ended, metres.
    pub open_travel: f32,
    /// Half angle of the sector ahead whose beams must see past `near` for
    /// the box to count as seen at all, radians.
    pub sector: f32,
    /// Largest fraction of the sector's beams stopped short of `near` (a
    /// weed or a leaf right in front of the LiDAR) with which the box still
    /// counts as seen.
    pub max_blocked: f32,
}

impl Default for RowEndConfig {
    fn default() -> Self {
        RowEndConfig {
            near: 1.0,
            far: 4.5,
            band: 0.35,
            bin: 0.25,
            max_bins: 2,
            open_travel: 0.5,
            sector: 0.25,
            max_blocked: 0.25,
        }
    }
}

impl RowEndConfig {
    /// Checks every field; names the first bad one.
    pub fn validate(&self) -> Result<(), ConfigError> {
        check(positive(self.near), "near")?;
        check(positive(self.far) && self.far > self.near, "far")?;
        check(positive(self.band), "band")?;
        check(
            positive(self.bin) && (self.far - self.near) / self.bin <= MAX_BINS as f32,
            "bin",
        )?;
        check(positive(self.open_travel), "open_travel")?;
        check(
            positive(self.sector) && self.sector < core::f32::consts::FRAC_PI_2,
            "sector",
        )?;
        check(
            self.max_blocked.is_finite() && (0.0..=1.0).contains(&self.max_blocked),
            "max_blocked",
        )
    }

    fn bins(&self) -> usize {
        let n = (self.far - self.near) / self.bin;
        if n.is_finite() && n >= 1.0 {
            (libm::ceilf(n) as usize).min(MAX_BINS)
        } else {
            1
        }
    }
}

/// Planted bins ahead on each side, from one scan.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct AheadCount {
    /// Planted bins along the left row.
    pub left: u32,
    /// Planted bins along the right row.
    pub right: u32,
    /// Beams in the sector ahead.
    pub sector_beams: u32,
    /// Of those, beams stopped short of the box.
    pub blocked: u32,
    /// Distance ahead of the LiDAR to the far edge of the planted bins that
    /// run on from `near` without a break, on the side where they run
    /// furthest (`near` when the first bins are empty), metres: where the
    /// rows end, once they do.
    pub reach: f32,
}

impl AheadCount {
    /// True if the box ahead was seen (not hidden behind something right in
    /// front of the LiDAR) and holds at most `max_bins` planted bins a side.
    pub fn is_open(&self, config: &RowEndConfig) -> bool {
        let seen = (self.blocked as f32) <= config.max_blocked * self.sector_beams as f32;
        seen && self.left <= config.max_bins && self.right <= config.max_bins
    }
}

/// Counts the planted bins ahead in `scan`, with the rows where `state`
/// puts them. Beam directions come from `table`.
pub fn count_ahead<const N: usize>(
    scan: &Scan<N>,
    table: &BeamTable<N>,
    state: &RowState,
    config: &RowEndConfig,
) -> AheadCount {
    let bins = config.bins();
    let mut left = [false; MAX_BINS];
    let mut right = [false; MAX_BINS];
    let (sh, ch) = (libm::sinf(state.heading), libm::cosf(state.heading));
    let (sh, ch) = if sh.is_finite() && ch.is_finite() {
        (sh, ch)
    } else {
        (0.0, 1.0)
    };
    let d_left = if state.d_left.is_finite() {
        state.d_left
    } else {
        0.0
    };
    let d_right = if state.d_right.is_finite() {
        state.d_right
    } else {
        0.0
    };
    let cos_sector = libm::cosf(config.sector);
    let (mut sector_beams, mut blocked) = (0u32, 0u32);
    for ((r, c), s) in scan.raw().iter().zip(table.cos()).zip(table.sin()) {
        // Beam direction against the row direction.
        if c * ch - s * sh >= cos_sector {
            sector_beams += 1;
            if scan.is_believable(*r) && *r < config.near {
                blocked += 1;
            }
        }
        if !scan.is_believable(*r) {
            continue;
        }
        let (x, y) = (r * c, r * s);
        // Into the row frame: x along the rows, y to the left of the lane's
        // own position.
        let along = x * ch - y * sh;
        let across = x * sh + y * ch;
        if !(along >= config.near && along < config.far) {
            continue;
        }
        let k = ((along - config.near) / config.bin) as usize;
        if k >= bins {
            continue;
        }
        // Wide bands: a heading error of a few degrees moves the far end of
        // a row by a quarter metre.
        if across >= 0.0 && libm::fabsf(across - d_left) <= config.band {
            if let Some(b) = left.get_mut(k) {
                *b = true;
            }
        } else if across < 0.0 && libm::fabsf(across + d_right) <= config.band {
            if let Some(b) = right.get_mut(k) {
                *b = true;
            }
        }
    }
    let run = |side: &[bool; MAX_BINS]| side.iter().take(bins).take_while(|b| **b).count();
    let reach = config.near + config.bin * run(&left).max(run(&right)) as f32;
    AheadCount {
        reach,
        left: left.iter().filter(|b| **b).count() as u32,
        right: right.iter().filter(|b| **b).count() as u32,
        sector_beams,
        blocked,
    }
}

/// Follows the open ground ahead over odometry travel.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RowEndDetector {
    config: RowEndConfig,
    /// Travel since the ground ahead opened, metres (`None`: not open).
    open_for: Option<f32>,
    /// Where the rows ended then, ahead of the LiDAR, metres.
    end_ahead: f32,
    last: AheadCount,
}

impl RowEndDetector {
    /// A detector with `config` (checked by the caller).
    pub fn new(config: RowEndConfig) -> Self {
        RowEndDetector {
            config,
            open_for: None,
            end_ahead: 0.0,
            last: AheadCount::default(),
        }
    }

    /// Forgets everything.
    pub fn reset(&mut self) {
        self.open_for = None;
        self.last = AheadCount::default();
    }

    /// The settings.
    pub fn config(&self) -> &RowEndConfig {
        &self.config
    }

    /// Odometry travel, metres, since the last sample.
    pub fn travelled(&mut self, metres: f32) {
        if let Some(d) = self.open_for.as_mut() {
            if metres.is_finite() && metres > 0.0 {
                *d += metres;
            }
        }
    }

    /// One scan's count. Returns true once the rows have ended.
    pub fn on_count(&mut self, count: AheadCount) -> bool {
        self.last = count;
        let open = count.is_open(&self.config);
        if open {
            if self.open_for.is_none() {
                self.open_for = Some(0.0);
                self.end_ahead = count.reach;
            }
        } else {
            self.open_for = None;
        }
        self.ended()
    }

    /// True once the ground ahead has been open for `open_travel`.
    pub fn ended(&self) -> bool {
        self.open_for.is_some_and(|d| d >= self.config.open_travel)
    }

    /// Travel since the ground ahead opened, metres.
    pub fn open_for(&self) -> Option<f32> {
        self.open_for
    }

    /// Distance from the LiDAR to the end of the rows, metres (negative:
    /// behind it), while the ground ahead is open.
    pub fn end_ahead(&self) -> Option<f32> {
        self.open_for.map(|d| self.end_ahead - d)
    }

    /// The latest count.
    pub fn last(&self) -> AheadCount {
        self.last
    }
}
