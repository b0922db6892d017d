//! Finding the two rows in a scan.
//!
//! [`HistogramRowFinder`] is the reference paper's perception ("PL"): box filter,
//! per-side histogram of the lateral coordinate, least-squares line through the
//! peak bins, validation. Other finders implement [`RowFinder`] too.

mod alley_bound;
mod any;
mod biweight;
mod clearance;
mod config;
mod histogram;
mod kept_points;
pub mod line_fit;
mod neighbour_row;
mod parallel;
mod parallel_config;
mod validation;

pub use any::AnyRowFinder;
pub use clearance::{ClearanceConfig, ClearanceTracker, Corridor};
pub use config::{RowFinderConfig, MAX_BINS, MAX_LANE_WIDTH, MIN_LANE_WIDTH};
pub use histogram::HistogramRowFinder;
pub use parallel::ParallelRowFinder;
pub use parallel_config::ParallelFinderConfig;
pub use validation::{SideValidator, SideVerdict};

use crate::estimator::RowState;
use crate::scan::Scan;

/// What the finder made of one side of the lane in one scan.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SideFit {
    /// Points in the peak bins (0 when the side had none).
    pub points: u32,
    /// Extent of the fitted points along the rows, metres.
    pub length: f32,
    /// RMS residual of the line, metres (NaN when no line was fitted).
    pub residual_sd: f32,
    /// Perpendicular distance from the LiDAR to the fitted line, metres (NaN when
    /// no line was fitted).
    pub distance: f32,
    /// Heading the line implies, radians (NaN when no line was fitted).
    pub heading: f32,
    /// Whether the side was accepted, and if not why.
    pub verdict: SideVerdict,
}

impl SideFit {
    /// A side with nothing to fit.
    pub const NONE: SideFit = SideFit {
        points: 0,
        length: 0.0,
        residual_sd: f32::NAN,
        distance: f32::NAN,
        heading: f32::NAN,
        verdict: SideVerdict::TooFewPoints,
    };
}

/// The rows as one scan measured them, with the paper's hold rule applied: a side
/// that fails validation reports its last valid distance, and the heading is the
/// last valid one when neither side is valid.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RowMeasurement {
    /// Distance to the left row, metres (positive).
    pub d_left: f32,
    /// Distance to the right row, metres (positive).
    pub d_right: f32,
    /// Heading relative to the rows, radians, positive with the nose toward the
    /// left row.
    pub heading: f32,
    /// The left distance comes from this scan.
    pub valid_left: bool,
    /// The right distance comes from this scan.
    pub valid_right: bool,
    /// The heading comes from this scan (at least one side is valid).
    pub valid_heading: bool,
    /// Details of the left fit.
    pub left: SideFit,
    /// Details of the right fit.
    pub right: SideFit,
}

impl RowMeasurement {
    /// Cross-track error `0.5 (d_right - d_left)`, metres, positive when the robot
    /// is left of the lane centre.
    pub fn cte(&self) -> f32 {
        0.5 * (self.d_right - self.d_left)
    }

    /// Lane width `d_left + d_right`, metres.
    pub fn lane_width(&self) -> f32 {
        self.d_left + self.d_right
    }
}

/// A row finder: one scan plus the current heading estimate in, a measurement out.
///
/// For implementers: never panic and never return a non-finite distance or
/// heading, whatever the scan holds; mark what you could not measure invalid.
pub trait RowFinder<const N: usize> {
    /// Measures the rows in `scan`. `heading_prior` (radians) is the current
    /// heading estimate, used to rotate the points so that the rows lie along x.
    fn find(&mut self, scan: &Scan<N>, heading_prior: f32) -> RowMeasurement;

    /// Measures the rows in `scan` given the whole predicted row state (where
    /// the rows should be, metres, and the heading, radians). The follower
    /// calls this; a finder that uses only the heading keeps the default.
    fn find_with_prior(&mut self, scan: &Scan<N>, prior: &RowState) -> RowMeasurement {
        self.find(scan, prior.heading)
    }

    /// Forgets everything learned from earlier scans (after an intervention).
    fn reset(&mut self);

    /// The free stretch of the lane after the last scan, when obstacles
    /// inside the lane narrow it (lane frame, metres). A finder that does not
    /// look for obstacles keeps the default, `None`, and the guidance steers
    /// on the rows alone.
    fn corridor(&self) -> Option<Corridor> {
        None
    }

    /// The rows' predicted curvature for the next scan, 1/m (positive when
    /// they bend left), from an estimator that tracks it. A finder that fits
    /// straight lines ignores it (the default).
    fn predict_curvature(&mut self, _curvature: f32) {}

    /// The last scan was the first to see a new section of the rows ahead,
    /// past an alley across them. A finder that does not look for alleys
    /// keeps the default, `false`.
    fn new_section(&self) -> bool {
        false
    }
}

impl<const N: usize, T: RowFinder<N> + ?Sized> RowFinder<N> for &mut T {
    fn find(&mut self, scan: &Scan<N>, heading_prior: f32) -> RowMeasurement {
        T::find(self, scan, heading_prior)
    }
    fn find_with_prior(&mut self, scan: &Scan<N>, prior: &RowState) -> RowMeasurement {
        T::find_with_prior(self, scan, prior)
    }
    fn reset(&mut self) {
        T::reset(self)
    }
    fn corridor(&self) -> Option<Corridor> {
        T::corridor(self)
    }
    fn predict_curvature(&mut self, curvature: f32) {
        T::predict_curvature(self, curvature)
    }
    fn new_section(&self) -> bool {
        T::new_section(self)
    }
}
