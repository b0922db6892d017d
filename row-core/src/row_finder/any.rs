//! Run-time choice between the row finders of the named pipelines.

use super::{Corridor, HistogramRowFinder, ParallelRowFinder, RowFinder, RowMeasurement};
use crate::rows::RowState;
use crate::scan::Scan;

/// One of the built-in row finders, chosen at run time by a pipeline's
/// registry entry (see [`PipelineName`](crate::PipelineName)). A new finder
/// gets a variant here and an arm in each method.
#[derive(Clone, Debug)]
#[non_exhaustive]
// Both variants are per-beam sized (the difference is fixed, a few kB); a
// boxed variant would need the heap this crate does without.
#[allow(clippy::large_enum_variant)]
pub enum AnyRowFinder<const N: usize> {
    /// The reference paper's histogram finder (`pl`, `pl-ekf`).
    Histogram(HistogramRowFinder<N>),
    /// The parallel-rows robust finder (`robust`).
    Parallel(ParallelRowFinder<N>),
}

impl<const N: usize> RowFinder<N> for AnyRowFinder<N> {
    fn find(&mut self, scan: &Scan<N>, heading_prior: f32) -> RowMeasurement {
        match self {
            AnyRowFinder::Histogram(f) => f.find(scan, heading_prior),
            AnyRowFinder::Parallel(f) => f.find(scan, heading_prior),
        }
    }

    fn find_with_prior(&mut self, scan: &Scan<N>, prior: &RowState) -> RowMeasurement {
        match self {
            AnyRowFinder::Histogram(f) => f.find_with_prior(scan, prior),
            AnyRowFinder::Parallel(f) => f.find_with_prior(scan, prior),
        }
    }

    fn reset(&mut self) {
        match self {
            AnyRowFinder::Histogram(f) => f.reset(),
            AnyRowFinder::Parallel(f) => f.reset(),
        }
    }

    fn corridor(&self) -> Option<Corridor> {
        match self {
            AnyRowFinder::Histogram(f) => f.corridor(),
            AnyRowFinder::Parallel(f) => f.corridor(),
        }
    }

    fn new_section(&self) -> bool {
        match self {
            AnyRowFinder::Histogram(f) => f.new_section(),
            AnyRowFinder::Parallel(f) => f.new_section(),
        }
    }

    fn search_around_estimate(&mut self) {
        match self {
            AnyRowFinder::Histogram(f) => f.search_around_estimate(),
            AnyRowFinder::Parallel(f) => f.search_around_estimate(),
        }
    }

    fn predict_curvature(&mut self, curvature: f32) {
        match self {
            AnyRowFinder::Histogram(f) => f.predict_curvature(curvature),
            AnyRowFinder::Parallel(f) => f.predict_curvature(curvature),
        }
    }
}
