//! `--svg`: pictures of a run.
//!
//! [`write_run`] draws a simulated run: for each stretch of the lane (a
//! *strip* of 20–50 m), a straightened top-down view (distance along the lane
//! across, lateral offset up, left up, the lateral scale strongly exaggerated)
//! with the stalks, leaves, clutter, gaps, the true path of the LiDAR with the
//! robot's width around it and the interventions marked by cause, and under it,
//! on the same distance axis, the cross-track error and the heading: truth,
//! measurement and estimate, with the gaps shaded and the scans where a side
//! was invalid marked. [`write_series`] draws the same time series from a
//! slice of [`SeriesPoint`]s against time, for runs with no field geometry
//! (`replay`).
//!
//! The SVG is written by hand: plain elements and CSS classes, text as SVG
//! text (no font files needed), every group named (`id`/`class`) so that
//! tests and users can find the parts. Lines are decimated per pixel column
//! (minimum and maximum kept, so spikes survive) to a few thousand points.

use std::fmt::Write as _;
use std::path::Path;

#[cfg(feature = "sim")]
use row_sim::layout::{GapZone, Layout, Straightener};
#[cfg(feature = "sim")]
use row_sim::robot::{LENGTH, WIDTH};
#[cfg(feature = "sim")]
use row_sim::{Cause, Field, FieldSpec, RunOptions, RunResult, Side, TracePoint, Trigger};

use super::CliError;

mod axes;
mod decimate;
mod document;
// The run and field pages draw a simulated field (cargo feature `sim`); the
// series page of `replay` needs only the drawing helpers.
#[cfg(feature = "sim")]
mod field_page;
#[cfg(feature = "sim")]
mod flat;
#[cfg(feature = "sim")]
mod lane_strip;
mod legend;
#[cfg(feature = "sim")]
mod markers;
mod panels;
#[cfg(feature = "sim")]
mod run_page;
mod series_page;
#[cfg(all(test, feature = "sim"))]
mod tests;

use axes::*;
use decimate::*;
use document::*;
#[cfg(feature = "sim")]
pub use field_page::{write_field, PathRecorder};
#[cfg(feature = "sim")]
use flat::*;
#[cfg(feature = "sim")]
use lane_strip::*;
use legend::*;
#[cfg(feature = "sim")]
use markers::*;
use panels::*;
#[cfg(feature = "sim")]
use run_page::*;
use series_page::*;

/// One sample of the time series that [`write_series`] draws (one scan).
///
/// Distances in metres, angles in radians, signs of the robot frame (x
/// forward, y left): the cross-track error is positive left of the lane
/// centre, the heading positive with the nose toward the left row.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SeriesPoint {
    /// Time, seconds.
    pub t: f64,
    /// True cross-track error, if known (simulation only).
    pub cte_true: Option<f32>,
    /// Cross-track error as the row finder measured it (drawn only where both
    /// sides were valid).
    pub cte_measured: f32,
    /// Cross-track error as the pipeline estimated it.
    pub cte_estimate: f32,
    /// True heading, if known (simulation only).
    pub heading_true: Option<f32>,
    /// Heading as the row finder measured it (drawn only where a side was
    /// valid).
    pub heading_measured: f32,
    /// Heading as the pipeline estimated it.
    pub heading_estimate: f32,
    /// The left row was measured in this scan.
    pub valid_left: bool,
    /// The right row was measured in this scan.
    pub valid_right: bool,
    /// The scan lies in a known gap of the rows (shaded); `false` if unknown.
    pub in_gap: bool,
    /// The pipeline was restarted just before this scan (after an intervention
    /// or a reset): lines break here and a mark is drawn.
    pub restart: bool,
}

const PAGE_W: f64 = 1400.0;
const PLOT_X0: f64 = 86.0;
const PLOT_X1: f64 = 1378.0;
#[cfg(feature = "sim")]
const LANE_H: f64 = 170.0;
#[cfg(feature = "sim")]
const MARKS_H: f64 = 44.0;
const PANEL_H: f64 = 112.0;
const PANEL_GAP: f64 = 8.0;
const VALID_H: f64 = 22.0;
const STRIP_GAP: f64 = 34.0;
/// Points kept per drawn line over the whole picture (about).
const POINT_BUDGET: usize = 3800;
/// Wanted strip length, metres (of distance) or seconds (of time).
#[cfg(feature = "sim")]
const STRIP_TARGET_M: f64 = 40.0;
const STRIP_TARGET_S: f64 = 60.0;
const MAX_STRIPS: usize = 8;

/// Draws `result`, a run of `spec` with `options`, to `path` as SVG: the
/// straightened top-down view of the lane with the true path and the
/// interventions, and the cross-track error and heading under it.
///
/// The field is regenerated from `spec` and `options.seed` (deterministic, so
/// it is the field of the run). Without a trace (`options.record_trace`
/// false) only the lane and the interventions are drawn.
#[cfg(feature = "sim")]
pub fn write_run(
    path: &Path,
    spec: &FieldSpec,
    options: &RunOptions,
    result: &RunResult,
) -> Result<(), CliError> {
    let svg = render_run(spec, options, result);
    write_file(path, &svg)
}

/// Draws the time series `samples` (cross-track error and heading: truth
/// where known, measurement, estimate; gaps shaded, invalid sides marked)
/// against time to `path` as SVG, under the heading `title`.
///
/// For `row-follow replay --svg` (no field geometry there).
pub fn write_series(path: &Path, title: &str, samples: &[SeriesPoint]) -> Result<(), CliError> {
    let svg = render_series(title, samples);
    write_file(path, &svg)
}

fn write_file(path: &Path, svg: &str) -> Result<(), CliError> {
    std::fs::write(path, svg)
        .map_err(|e| CliError::Runtime(format!("cannot write {}: {e}", path.display())))
}
