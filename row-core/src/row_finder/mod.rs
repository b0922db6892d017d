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
pub use validation::SideValidator;

use crate::rows::RowState;
pub use crate::rows::{RowMeasurement, SideFit, SideVerdict};
use crate::scan::Scan;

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

    /// The lane was just found by a search from scratch (after a start from
    /// a pose far from the centred, aligned one): for its next scans, a
    /// finder that searches for the rows around a lane of its own (the
    /// nominal one) searches around the estimate it is given instead while
    /// that lies off its own. A finder whose search covers the whole box
    /// keeps the default, which does nothing.
    fn search_around_estimate(&mut self) {}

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
    fn search_around_estimate(&mut self) {
        T::search_around_estimate(self)
    }
    fn new_section(&self) -> bool {
        T::new_section(self)
    }
}
