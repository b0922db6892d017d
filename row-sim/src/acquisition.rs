//! Lane acquisition from a standing start: a pipeline fed still scans of a
//! lane (from [`leaf_scans::still_scans`](crate::leaf_scans::still_scans)),
//! 25 ms apart with no motion, as `row-follow estimate` feeds it, and how many
//! scans it takes until its estimate stays within a tolerance of the truth.

use row_core::acquire::AcquireConfig;
use row_core::{
    BeamGeometry, Follower, FollowerConfig, Instant, PipelineName, RowState, Scan, UST10LX_BEAMS,
};

use crate::leaf_scans::{Geometry, SCAN_PERIOD_US};

/// Tolerance of a locked estimate: each row distance within 3 cm, the
/// heading within 2°.
pub const LOCK_DISTANCE: f32 = 0.03;
/// Heading tolerance of a locked estimate, radians (2°).
pub const LOCK_HEADING: f32 = 2.0 * core::f32::consts::PI / 180.0;

/// How the follower starts.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Start {
    /// As configured: from the centred, aligned lane, searching for it.
    Searching,
    /// From the centred, aligned lane without the search (the pipelines as
    /// they were before they acquired lanes).
    Blind,
    /// From the truth of the scans, without the search: what the pipeline
    /// gives where it knows where it stands.
    AtTruth,
}

/// The estimates of `pipeline`, configured for a nominal lane `nominal_width`
/// metres wide, after each scan of `g`.
pub fn estimates(pipeline: PipelineName, nominal_width: f32, g: &Geometry) -> Vec<RowState> {
    estimates_from(pipeline, nominal_width, g, Start::Searching)
}

/// [`estimates`] with the follower started as `start` says.
pub fn estimates_from(
    pipeline: PipelineName,
    nominal_width: f32,
    g: &Geometry,
    start: Start,
) -> Vec<RowState> {
    let config = FollowerConfig::for_lane_width(nominal_width);
    let Ok(follower) = Follower::<UST10LX_BEAMS>::for_pipeline(pipeline, &config) else {
        return Vec::new();
    };
    let off = AcquireConfig {
        enabled: false,
        ..AcquireConfig::default()
    };
    let t = &g.truth;
    let mut follower = match start {
        Start::Searching => follower,
        Start::Blind => follower.with_acquisition(off),
        Start::AtTruth => follower.with_acquisition(off).with_start(RowState {
            d_left: t.d_left,
            d_right: t.d_right,
            heading: t.heading,
        }),
    };
    g.scans
        .iter()
        .enumerate()
        .map(|(k, ranges)| {
            let stamp = Instant::from_micros(SCAN_PERIOD_US.saturating_mul(k as u64));
            let scan = Scan::new(*ranges, stamp, BeamGeometry::UST10LX);
            match follower.on_scan(&scan) {
                Ok(step) => step.report.estimate.state,
                Err(_) => follower.estimate().state,
            }
        })
        .collect()
}

/// `e` is within the lock tolerance of the truth of `g`.
pub fn within(e: &RowState, g: &Geometry) -> bool {
    let t = &g.truth;
    (e.d_left - t.d_left).abs() <= LOCK_DISTANCE
        && (e.d_right - t.d_right).abs() <= LOCK_DISTANCE
        && row_core::angle::wrap(e.heading - t.heading).abs() <= LOCK_HEADING
}

/// Scans until the estimate is within tolerance and stays there to the last
/// scan (1 = from the first scan on), or `None` if it is not within it at the
/// last scan.
pub fn scans_to_lock(estimates: &[RowState], g: &Geometry) -> Option<usize> {
    let outside = estimates.iter().rposition(|e| !within(e, g));
    match outside {
        None if !estimates.is_empty() => Some(1),
        None => None,
        Some(k) if k + 1 < estimates.len() => Some(k + 2),
        Some(_) => None,
    }
}
