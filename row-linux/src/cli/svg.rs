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

use row_sim::layout::{GapZone, Layout};
use row_sim::robot::{LENGTH, WIDTH};
use row_sim::{Cause, Field, FieldSpec, RunOptions, RunResult, Side, TracePoint, Trigger};

use super::CliError;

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

// ---------------------------------------------------------------------------
// Page geometry, pixels.

const PAGE_W: f64 = 1400.0;
const PLOT_X0: f64 = 86.0;
const PLOT_X1: f64 = 1378.0;
const LANE_H: f64 = 170.0;
const MARKS_H: f64 = 44.0;
const PANEL_H: f64 = 112.0;
const PANEL_GAP: f64 = 8.0;
const VALID_H: f64 = 22.0;
const STRIP_GAP: f64 = 34.0;
/// Points kept per drawn line over the whole picture (about).
const POINT_BUDGET: usize = 3800;
/// Wanted strip length, metres (of distance) or seconds (of time).
const STRIP_TARGET_M: f64 = 40.0;
const STRIP_TARGET_S: f64 = 60.0;
const MAX_STRIPS: usize = 8;

const STYLE: &str = "\
text{font-family:'DejaVu Sans',Helvetica,Arial,sans-serif;font-size:11px;fill:#333}\
.t1{font-size:20px;font-weight:bold;fill:#111}.t2{font-size:13px;fill:#222}\
.sm{font-size:10px;fill:#555}.xs{font-size:9px;fill:#555}.lbl{font-size:11px;font-weight:bold}\
.end{text-anchor:end}.mid{text-anchor:middle}\
.frame{fill:none;stroke:#b0b0b0}.grid{stroke:#e6e6e6;stroke-width:1}\
.zero{stroke:#8a8a8a;stroke-width:0.8}.tick{stroke:#8a8a8a}\
.ground{fill:#f7f5ec}.gapz{fill:#ffcf80;fill-opacity:0.5}\
.stk{stroke:#2e7d32;stroke-width:2.8;stroke-linecap:round;fill:none}\
.stn{stroke:#9cc3a0;stroke-width:2.4;stroke-linecap:round;fill:none}\
.lod{stroke:#8d6e63;stroke-width:3;stroke-linecap:round;fill:none}\
.lodl{stroke:#8d6e63;stroke-width:0.8;fill:none}\
.leaf{stroke:#7cb342;stroke-width:0.9;fill:none}\
.weed{stroke:#b5a000;stroke-width:2.2;stroke-linecap:round;fill:none}\
.blade{stroke:#b5a000;stroke-width:0.9;fill:none}\
.fall{stroke:#6d4c41;stroke-width:2.4;stroke-linecap:round;fill:none}\
.ctr{stroke:#a0a0a0;stroke-width:1;stroke-dasharray:6 4;fill:none}\
.body{stroke:#3949ab;stroke-opacity:0.13;stroke-linecap:round;stroke-linejoin:round;fill:none}\
.truth{stroke:#212121;stroke-width:1.5;stroke-linejoin:round;fill:none}\
.measured{stroke:#f57c00;stroke-width:2.6;stroke-opacity:0.85;stroke-linecap:round;fill:none}\
.estimate{stroke:#1e88e5;stroke-width:1.5;stroke-linejoin:round;fill:none}\
.inv{fill:#e53935;fill-opacity:0.8}.vbg{fill:#fafafa}\
.foot{fill-opacity:0.12;stroke-width:1.2}\
.ev{stroke-width:1;stroke-dasharray:4 3;stroke-opacity:0.75;fill:none}\
.restart{stroke:#777;stroke-width:1;stroke-dasharray:2 3}";

// ---------------------------------------------------------------------------
// Public entry points.

/// Draws `result`, a run of `spec` with `options`, to `path` as SVG: the
/// straightened top-down view of the lane with the true path and the
/// interventions, and the cross-track error and heading under it.
///
/// The field is regenerated from `spec` and `options.seed` (deterministic, so
/// it is the field of the run). Without a trace (`options.record_trace`
/// false) only the lane and the interventions are drawn.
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

// ---------------------------------------------------------------------------
// The document.

/// An SVG document being written: definitions (clip paths) and body.
struct Doc {
    defs: String,
    body: String,
    clips: usize,
}

impl Doc {
    fn new() -> Doc {
        Doc {
            defs: String::new(),
            body: String::new(),
            clips: 0,
        }
    }

    /// A clip path for the rectangle; returns its id.
    fn clip(&mut self, x: f64, y: f64, w: f64, h: f64) -> String {
        self.clips += 1;
        let id = format!("clip{}", self.clips);
        let _ = write!(
            self.defs,
            "<clipPath id=\"{id}\"><rect x=\"{x:.1}\" y=\"{y:.1}\" width=\"{w:.1}\" height=\"{h:.1}\"/></clipPath>"
        );
        id
    }

    fn push(&mut self, s: &str) {
        self.body.push_str(s);
    }

    fn text(&mut self, x: f64, y: f64, class: &str, s: &str) {
        let _ = write!(
            self.body,
            "<text x=\"{x:.1}\" y=\"{y:.1}\" class=\"{class}\">{}</text>",
            escape(s)
        );
    }

    fn line(&mut self, x0: f64, y0: f64, x1: f64, y1: f64, class: &str) {
        let _ = write!(
            self.body,
            "<line x1=\"{x0:.1}\" y1=\"{y0:.1}\" x2=\"{x1:.1}\" y2=\"{y1:.1}\" class=\"{class}\"/>"
        );
    }

    fn rect(&mut self, x: f64, y: f64, w: f64, h: f64, class: &str) {
        let _ = write!(
            self.body,
            "<rect x=\"{x:.1}\" y=\"{y:.1}\" width=\"{w:.1}\" height=\"{h:.1}\" class=\"{class}\"/>"
        );
    }

    fn finish(self, height: f64) -> String {
        let mut out = String::with_capacity(self.body.len() + self.defs.len() + 4096);
        let _ = write!(
            out,
            "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n\
             <svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{PAGE_W}\" height=\"{height:.0}\" \
             viewBox=\"0 0 {PAGE_W} {height:.0}\">\n<style>{STYLE}</style>\n\
             <defs>{}</defs>\n<rect width=\"100%\" height=\"100%\" fill=\"#ffffff\"/>\n",
            self.defs
        );
        out.push_str(&self.body);
        out.push_str("</svg>\n");
        out
    }
}

fn escape(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&apos;"),
            c if c.is_control() => out.push(' '),
            c => out.push(c),
        }
    }
    out
}

/// Rough width of `s` in pixels at font size `size` (DejaVu Sans, the
/// widest of the fonts named).
fn text_width(s: &str, size: f64) -> f64 {
    s.chars().count() as f64 * size * 0.6
}

/// Rough width of `s` in bold.
fn bold_width(s: &str, size: f64) -> f64 {
    s.chars().count() as f64 * size * 0.69
}

/// A linear map from values to pixels.
#[derive(Clone, Copy, Debug)]
struct Scale {
    v0: f64,
    v1: f64,
    p0: f64,
    p1: f64,
}

impl Scale {
    fn new(v0: f64, v1: f64, p0: f64, p1: f64) -> Scale {
        let v1 = if v1 > v0 { v1 } else { v0 + 1.0 };
        Scale { v0, v1, p0, p1 }
    }

    fn at(&self, v: f64) -> f64 {
        self.p0 + (v - self.v0) / (self.v1 - self.v0) * (self.p1 - self.p0)
    }

    /// Pixels per unit.
    fn gain(&self) -> f64 {
        ((self.p1 - self.p0) / (self.v1 - self.v0)).abs()
    }
}

/// A step of 1, 2 or 5 × 10^k giving about `count` steps over `span`.
fn nice_step(span: f64, count: f64) -> f64 {
    let raw = (span / count).max(1e-9);
    let mag = 10f64.powf(raw.log10().floor());
    let f = raw / mag;
    let n = if f < 1.5 {
        1.0
    } else if f < 3.5 {
        2.0
    } else if f < 7.5 {
        5.0
    } else {
        10.0
    };
    n * mag
}

/// Rounds `v` up to 1, 1.5, 2, 3, 4, 5, 6 or 8 × 10^k.
fn nice_ceil(v: f64) -> f64 {
    let v = v.max(1e-9);
    let mag = 10f64.powf(v.log10().floor());
    let f = v / mag;
    let n = [1.0, 1.5, 2.0, 3.0, 4.0, 5.0, 6.0, 8.0, 10.0]
        .into_iter()
        .find(|&n| f <= n + 1e-9)
        .unwrap_or(10.0);
    n * mag
}

/// Formats a tick value without trailing noise.
fn tick_label(v: f64, step: f64) -> String {
    let decimals = (0..6)
        .find(|&d| {
            let scaled = step * 10f64.powi(d as i32);
            (scaled - scaled.round()).abs() < 1e-6 * scaled.max(1.0)
        })
        .unwrap_or(6);
    let v = if v.abs() < step * 1e-6 { 0.0 } else { v };
    let s = format!("{v:.decimals$}");
    s.replace('-', "\u{2212}")
}

/// Splits `[x0, x1]` into strips of about `target`, at most [`MAX_STRIPS`].
fn strips(x0: f64, x1: f64, target: f64) -> Vec<(f64, f64)> {
    let span = (x1 - x0).max(1e-3);
    let n = ((span / target).ceil() as usize).clamp(1, MAX_STRIPS);
    let len = span / n as f64;
    (0..n)
        .map(|k| (x0 + k as f64 * len, x0 + (k + 1) as f64 * len))
        .collect()
}

/// Decimates one polyline (pixel coordinates): per bucket of `bucket` pixels
/// along x, keeps the lowest and highest point in their order, plus the ends.
fn decimate(run: &[(f64, f64)], bucket: f64) -> Vec<(f64, f64)> {
    if run.len() <= 2 || bucket <= 0.0 {
        return run.to_vec();
    }
    let mut out = Vec::new();
    let mut i = 0;
    while i < run.len() {
        let b = (run[i].0 / bucket).floor();
        let (mut lo, mut hi, mut j) = (i, i, i);
        while j < run.len() && (run[j].0 / bucket).floor() == b {
            if run[j].1 < run[lo].1 {
                lo = j;
            }
            if run[j].1 > run[hi].1 {
                hi = j;
            }
            j += 1;
        }
        let (a, b) = (lo.min(hi), lo.max(hi));
        if i == 0 && a != 0 {
            out.push(run[0]);
        }
        out.push(run[a]);
        if b != a {
            out.push(run[b]);
        }
        i = j;
    }
    let last = run[run.len() - 1];
    if out.last() != Some(&last) {
        out.push(last);
    }
    out
}

/// SVG path data for polylines (pixel coordinates), one subpath each.
fn path_data(runs: &[Vec<(f64, f64)>]) -> String {
    let mut d = String::new();
    for run in runs.iter().filter(|r| r.len() >= 2) {
        for (k, (x, y)) in run.iter().enumerate() {
            let _ = write!(d, "{}{x:.1} {y:.1}", if k == 0 { "M" } else { " " });
        }
    }
    d
}

/// SVG path data for dots: zero-length subpaths drawn with round caps.
fn dot_data(d: &mut String, x: f64, y: f64) {
    let _ = write!(d, "M{x:.1} {y:.1}h0");
}

// ---------------------------------------------------------------------------
// Causes and triggers.

fn cause_name(c: Cause) -> &'static str {
    match c {
        Cause::BadStart => "bad start",
        Cause::Gap => "gap",
        Cause::Perception => "perception",
        Cause::Control => "control",
        Cause::Turn => "turn",
    }
}

fn cause_colour(c: Cause) -> &'static str {
    match c {
        Cause::BadStart => "#546e7a",
        Cause::Gap => "#d32f2f",
        Cause::Perception => "#7b1fa2",
        Cause::Control => "#00897b",
        Cause::Turn => "#f57c00",
    }
}

fn trigger_name(t: Trigger) -> &'static str {
    match t {
        Trigger::Collision => "hit a stalk",
        Trigger::LeftLane => "left the lane",
        Trigger::Heading => "heading > 45\u{b0}",
        Trigger::Stalled => "stalled",
    }
}

/// A symbol for `trigger` centred on `(x, y)`, filled and stroked in `colour`.
fn trigger_symbol(doc: &mut Doc, t: Trigger, x: f64, y: f64, colour: &str) {
    let r = 5.5;
    let s = match t {
        Trigger::Collision => format!(
            "<path d=\"M{:.1} {:.1}L{:.1} {:.1}M{:.1} {:.1}L{:.1} {:.1}\" stroke=\"{colour}\" stroke-width=\"2.6\" fill=\"none\"/>",
            x - r, y - r, x + r, y + r, x - r, y + r, x + r, y - r
        ),
        Trigger::LeftLane => format!(
            "<path d=\"M{:.1} {:.1}L{:.1} {:.1}L{:.1} {:.1}Z\" fill=\"{colour}\" stroke=\"#fff\" stroke-width=\"0.8\"/>",
            x, y - r, x + r, y + r * 0.8, x - r, y + r * 0.8
        ),
        Trigger::Heading => format!(
            "<path d=\"M{:.1} {:.1}L{:.1} {:.1}L{:.1} {:.1}L{:.1} {:.1}Z\" fill=\"{colour}\" stroke=\"#fff\" stroke-width=\"0.8\"/>",
            x, y - r, x + r, y, x, y + r, x - r, y
        ),
        Trigger::Stalled => format!(
            "<rect x=\"{:.1}\" y=\"{:.1}\" width=\"{:.1}\" height=\"{:.1}\" fill=\"{colour}\" stroke=\"#fff\" stroke-width=\"0.8\"/>",
            x - r * 0.8, y - r * 0.8, r * 1.6, r * 1.6
        ),
    };
    doc.push(&s);
}

// ---------------------------------------------------------------------------
// Straightening the lane.

/// World points to (distance along the lane, lateral offset from the
/// centreline), robust to poor hints on curves.
struct Straightener<'a> {
    layout: &'a Layout,
    /// Centreline samples every metre: (s, x, y).
    coarse: Vec<(f32, f32, f32)>,
}

impl<'a> Straightener<'a> {
    fn new(layout: &'a Layout) -> Self {
        let n = (layout.length + 8.0).ceil() as usize;
        let coarse = (0..=n)
            .map(|k| {
                let s = k as f32 - 3.0;
                let c = layout.centre(s);
                (s, c.x, c.y)
            })
            .collect();
        Straightener { layout, coarse }
    }

    /// `(s, d)` of the world point `(x, y)`; `hint` is a nearby `s`, updated.
    fn at(&self, x: f32, y: f32, hint: &mut f32) -> (f32, f32) {
        let converged = |s: f32, d: f32| {
            let c = self.layout.centre(s);
            let along = (x - c.x) * c.theta.cos() + (y - c.y) * c.theta.sin();
            along.abs() < 0.02 && d.abs() < 3.0
        };
        let (mut s, mut d) = self.layout.project(x, y, *hint);
        if !converged(s, d) {
            let nearest = self
                .coarse
                .iter()
                .min_by(|a, b| {
                    let da = (a.1 - x).powi(2) + (a.2 - y).powi(2);
                    let db = (b.1 - x).powi(2) + (b.2 - y).powi(2);
                    da.total_cmp(&db)
                })
                .map_or(*hint, |c| c.0);
            (s, d) = self.layout.project(x, y, nearest);
        }
        if s.is_finite() && d.is_finite() {
            *hint = s;
        }
        (s, d)
    }
}

/// A stalk, straightened.
struct FlatStalk {
    s: f32,
    d: f32,
    /// Where its base stands, if it leans (lodged).
    base: Option<(f32, f32)>,
    own_row: bool,
}

type FlatSegment = [(f32, f32); 2];

/// The field's objects in lane coordinates.
struct FlatField {
    stalks: Vec<FlatStalk>,
    leaves: Vec<FlatSegment>,
    weed_stems: Vec<(f32, f32)>,
    weed_blades: Vec<FlatSegment>,
    fallen: Vec<FlatSegment>,
    /// Lane centre (between the lane's rows): (s, d) every 0.25 m.
    lane_centre: Vec<(f32, f32)>,
}

fn flatten_segments(st: &Straightener, segs: &[row_sim::geometry::Segment]) -> Vec<FlatSegment> {
    let mut hint = 0.0;
    segs.iter()
        .map(|g| {
            let a = st.at(g.ax, g.ay, &mut hint);
            let b = st.at(g.bx, g.by, &mut hint);
            [a, b]
        })
        .collect()
}

fn flatten(field: &Field, st: &Straightener) -> FlatField {
    let mut hint = 0.0;
    let stalks = field
        .stalks
        .iter()
        .map(|k| {
            let (s, d) = st.at(k.scan.x, k.scan.y, &mut hint);
            let base = if k.lodged {
                let mut h = s;
                Some(st.at(k.base.x, k.base.y, &mut h))
            } else {
                None
            };
            FlatStalk {
                s,
                d,
                base,
                own_row: k.row.abs() == 1,
            }
        })
        .collect();
    let mut hint = 0.0;
    let weed_stems = field
        .weed_stems
        .iter()
        .map(|c| st.at(c.x, c.y, &mut hint))
        .collect();
    let n = (field.layout.length / 0.25).ceil() as usize;
    let lane_centre = (0..=n)
        .map(|k| {
            let s = (k as f32 * 0.25).min(field.layout.length);
            let (l, r) = field.layout.lane_rows(s);
            (s, 0.5 * (l + r))
        })
        .collect();
    FlatField {
        stalks,
        leaves: flatten_segments(st, &field.leaves),
        weed_stems,
        weed_blades: flatten_segments(st, &field.weed_blades),
        fallen: flatten_segments(st, &field.fallen),
        lane_centre,
    }
}

/// An intervention, straightened.
struct FlatEvent {
    number: usize,
    s: f32,
    /// Body centre.
    centre: (f32, f32),
    /// Footprint corners.
    footprint: [(f32, f32); 4],
    cause: Cause,
    trigger: Trigger,
}

fn flatten_events(result: &RunResult, field: &Field, st: &Straightener) -> Vec<FlatEvent> {
    let trace = result.trace.as_deref().unwrap_or(&[]);
    result
        .events
        .iter()
        .enumerate()
        .map(|(k, e)| {
            let yaw = trace
                .iter()
                .rev()
                .find(|p| p.t <= e.time_s)
                .map_or_else(|| field.layout.centre(e.s).theta, |p| p.yaw);
            let mut hint = e.s - 0.5 * LENGTH;
            let centre = st.at(e.x, e.y, &mut hint);
            let (c, s) = (yaw.cos(), yaw.sin());
            let corner = |a: f32, b: f32, hint: &mut f32| {
                st.at(e.x + a * c - b * s, e.y + a * s + b * c, hint)
            };
            let (hl, hw) = (0.5 * LENGTH, 0.5 * WIDTH);
            let footprint = [
                corner(hl, hw, &mut hint),
                corner(hl, -hw, &mut hint),
                corner(-hl, -hw, &mut hint),
                corner(-hl, hw, &mut hint),
            ];
            FlatEvent {
                number: k + 1,
                s: e.s,
                centre,
                footprint,
                cause: e.cause,
                trigger: e.trigger,
            }
        })
        .collect()
}

// ---------------------------------------------------------------------------
// Time series.

/// A vertical mark across the panels of a strip.
struct VMark {
    x: f64,
    colour: Option<&'static str>,
}

/// The y ranges of the panels, shared by every strip.
struct SeriesRanges {
    cte: f64,
    heading_deg: f64,
}

fn percentile_abs(mut v: Vec<f64>, q: f64) -> f64 {
    v.retain(|x| x.is_finite());
    if v.is_empty() {
        return 0.0;
    }
    v.sort_by(f64::total_cmp);
    let i = ((v.len() - 1) as f64 * q).round() as usize;
    v[i.min(v.len() - 1)]
}

fn series_ranges(pts: &[(f64, SeriesPoint)]) -> SeriesRanges {
    let abs = |f: fn(&SeriesPoint) -> Option<f32>| -> Vec<f64> {
        pts.iter()
            .filter_map(|(_, p)| f(p))
            .map(|v| f64::from(v).abs())
            .collect()
    };
    let cte_true = percentile_abs(abs(|p| p.cte_true), 1.0);
    let cte_est = percentile_abs(abs(|p| Some(p.cte_estimate)), 0.995);
    let cte_mea = percentile_abs(
        abs(|p| (p.valid_left && p.valid_right).then_some(p.cte_measured)),
        0.98,
    );
    let h_true = percentile_abs(abs(|p| p.heading_true), 1.0).to_degrees();
    let h_est = percentile_abs(abs(|p| Some(p.heading_estimate)), 0.995).to_degrees();
    let h_mea = percentile_abs(
        abs(|p| (p.valid_left || p.valid_right).then_some(p.heading_measured)),
        0.98,
    )
    .to_degrees();
    SeriesRanges {
        cte: nice_ceil(1.1 * cte_true.max(cte_est).max(cte_mea).max(0.08)).min(1.0),
        heading_deg: nice_ceil(1.1 * h_true.max(h_est).max(h_mea).max(4.0)).min(90.0),
    }
}

/// Runs of consecutive `x` where `pred` holds, as `[start, end]` intervals.
fn runs_where(pts: &[(f64, SeriesPoint)], pred: impl Fn(&SeriesPoint) -> bool) -> Vec<(f64, f64)> {
    let mut out: Vec<(f64, f64)> = Vec::new();
    let mut open: Option<(f64, f64)> = None;
    for (k, (x, p)) in pts.iter().enumerate() {
        if pred(p) {
            // Extend half a sample each way so single scans show.
            let prev = if k > 0 { pts[k - 1].0 } else { *x };
            let next = pts.get(k + 1).map_or(*x, |q| q.0);
            let (a, b) = (0.5 * (prev + x), 0.5 * (x + next));
            open = Some(match open {
                Some((s, _)) if !p.restart => (s, b),
                Some(r) => {
                    out.push(r);
                    (a, b)
                }
                None => (a, b),
            });
        } else if let Some(r) = open.take() {
            out.push(r);
        }
    }
    out.extend(open);
    out
}

/// One panel's series as pixel polylines, broken at restarts, at samples
/// where `value` is `None`, and decimated.
fn series_runs(
    pts: &[(f64, SeriesPoint)],
    xs: &Scale,
    ys: &Scale,
    value: impl Fn(&SeriesPoint) -> Option<f64>,
    bucket: f64,
) -> Vec<Vec<(f64, f64)>> {
    let mut runs = Vec::new();
    let mut cur: Vec<(f64, f64)> = Vec::new();
    let lim = (ys.p0 - ys.p1).abs() * 2.0;
    let mid = 0.5 * (ys.p0 + ys.p1);
    for (x, p) in pts {
        let v = value(p).filter(|v| v.is_finite());
        if p.restart || v.is_none() {
            if !cur.is_empty() {
                runs.push(decimate(&cur, bucket));
            }
            cur.clear();
        }
        if let Some(v) = v {
            // Clamp far outliers so the clip path has sane numbers to cut.
            let y = ys.at(v).clamp(mid - lim, mid + lim);
            cur.push((xs.at(*x), y));
        }
    }
    if !cur.is_empty() {
        runs.push(decimate(&cur, bucket));
    }
    runs
}

/// Draws x grid lines and tick labels for `[x0, x1]` between `top` and
/// `bottom`, labels under `bottom`.
fn x_axis(doc: &mut Doc, xs: &Scale, top: f64, bottom: f64, unit: &str, labels: bool) {
    let step = nice_step(xs.v1 - xs.v0, 8.0);
    let mut v = (xs.v0 / step).ceil() * step;
    let mut grid = String::new();
    while v <= xs.v1 + 1e-9 {
        let x = xs.at(v);
        let _ = write!(grid, "M{x:.1} {top:.1}V{bottom:.1}");
        if labels {
            doc.line(x, bottom, x, bottom + 4.0, "tick");
            doc.text(
                x,
                bottom + 15.0,
                "sm mid",
                &format!("{} {unit}", tick_label(v, step)),
            );
        }
        v += step;
    }
    let _ = write!(doc.body, "<path d=\"{grid}\" class=\"grid\"/>");
}

/// A series value of a sample, if it is to be drawn.
type Value = Box<dyn Fn(&SeriesPoint) -> Option<f64>>;

/// Which panel a [`draw_panel`] call draws.
#[derive(Clone, Copy, PartialEq)]
enum Quantity {
    Cte,
    Heading,
}

/// Draws one series panel (cte or heading) of `pts` over `xs` at `top`,
/// with the intervals `shade` (gaps) shaded.
#[allow(clippy::too_many_arguments)]
fn draw_panel(
    doc: &mut Doc,
    id: &str,
    pts: &[(f64, SeriesPoint)],
    xs: &Scale,
    top: f64,
    quantity: Quantity,
    ranges: &SeriesRanges,
    bucket: f64,
    shade: &[(f64, f64)],
) {
    let (lim, label, unit, scale): (f64, &str, &str, f64) = match quantity {
        Quantity::Cte => (ranges.cte, "cross-track error", "m", 1.0),
        Quantity::Heading => (
            ranges.heading_deg,
            "heading",
            "\u{b0}",
            180.0 / std::f64::consts::PI,
        ),
    };
    let class = match quantity {
        Quantity::Cte => "cte",
        Quantity::Heading => "heading",
    };
    let bottom = top + PANEL_H;
    let ys = Scale::new(-lim, lim, bottom, top);
    let _ = write!(doc.body, "<g id=\"{id}\" class=\"series {class}\">");
    let clip = doc.clip(PLOT_X0, top, PLOT_X1 - PLOT_X0, PANEL_H);
    // Gap shading.
    let mut shading = String::new();
    for &(a, b) in shade {
        let (xa, xb) = (xs.at(a).max(PLOT_X0), xs.at(b).min(PLOT_X1));
        if xb > xa {
            let _ = write!(shading, "M{xa:.1} {top:.1}H{xb:.1}V{bottom:.1}H{xa:.1}Z");
        }
    }
    if !shading.is_empty() {
        let _ = write!(doc.body, "<path d=\"{shading}\" class=\"gapz\"/>");
    }
    // Horizontal grid and labels.
    let step = nice_step(2.0 * lim, 4.0);
    let mut v = -(lim / step).floor() * step;
    let mut grid = String::new();
    while v <= lim + 1e-9 {
        let y = ys.at(v);
        if v.abs() > step * 1e-6 {
            let _ = write!(grid, "M{PLOT_X0:.1} {y:.1}H{PLOT_X1:.1}");
        }
        if y > top + 5.0 && y < bottom - 5.0 {
            doc.text(PLOT_X0 - 5.0, y + 3.5, "sm end", &tick_label(v, step));
        }
        v += step;
    }
    let _ = write!(doc.body, "<path d=\"{grid}\" class=\"grid\"/>");
    doc.line(PLOT_X0, ys.at(0.0), PLOT_X1, ys.at(0.0), "zero");
    // Axis title, rotated, left of the tick labels.
    let (tx, ty) = (PLOT_X0 - 48.0, top + 0.5 * PANEL_H);
    let _ = write!(
        doc.body,
        "<text x=\"{tx:.1}\" y=\"{ty:.1}\" class=\"sm mid\" transform=\"rotate(-90 {tx:.1} {ty:.1})\">{} ({})</text>",
        escape(label),
        escape(unit)
    );
    // Lines: measured under truth under estimate.
    let (measured, truth, estimate): (Value, Value, Value) = match quantity {
        Quantity::Cte => (
            Box::new(|p| (p.valid_left && p.valid_right).then_some(f64::from(p.cte_measured))),
            Box::new(|p| p.cte_true.map(f64::from)),
            Box::new(|p| Some(f64::from(p.cte_estimate))),
        ),
        Quantity::Heading => (
            Box::new(move |p| {
                (p.valid_left || p.valid_right).then_some(f64::from(p.heading_measured) * scale)
            }),
            Box::new(move |p| p.heading_true.map(|v| f64::from(v) * scale)),
            Box::new(move |p| Some(f64::from(p.heading_estimate) * scale)),
        ),
    };
    let _ = write!(doc.body, "<g clip-path=\"url(#{clip})\">");
    for (class, f) in [
        ("measured", measured),
        ("truth", truth),
        ("estimate", estimate),
    ] {
        let runs = series_runs(pts, xs, &ys, f, bucket);
        let d = if class == "measured" {
            let mut d = String::new();
            for &(x, y) in runs.iter().flatten() {
                dot_data(&mut d, x, y);
            }
            d
        } else {
            path_data(&runs)
        };
        if !d.is_empty() {
            let _ = write!(doc.body, "<path class=\"{class}\" d=\"{d}\"/>");
        }
    }
    doc.push("</g>");
    doc.rect(PLOT_X0, top, PLOT_X1 - PLOT_X0, PANEL_H, "frame");
    doc.push("</g>");
}

/// Draws the invalid-side track of `pts` at `top`.
fn draw_validity(doc: &mut Doc, id: &str, pts: &[(f64, SeriesPoint)], xs: &Scale, top: f64) {
    let _ = write!(doc.body, "<g id=\"{id}\" class=\"validity\">");
    doc.rect(PLOT_X0, top, PLOT_X1 - PLOT_X0, VALID_H, "vbg");
    let row_h = 0.5 * VALID_H - 1.0;
    for (k, (name, left)) in [("left", true), ("right", false)].into_iter().enumerate() {
        let y = top + 0.5 + k as f64 * 0.5 * VALID_H;
        let mut d = String::new();
        for (a, b) in runs_where(pts, |p| if left { !p.valid_left } else { !p.valid_right }) {
            let (xa, xb) = (xs.at(a).max(PLOT_X0), xs.at(b).min(PLOT_X1));
            if xb > xa {
                let w = (xb - xa).max(0.8);
                let _ = write!(d, "M{xa:.1} {y:.1}h{w:.1}v{row_h:.1}h{:.1}Z", -w);
            }
        }
        if !d.is_empty() {
            let _ = write!(doc.body, "<path d=\"{d}\" class=\"inv\"/>");
        }
        doc.text(
            PLOT_X0 - 5.0,
            y + row_h - 1.5,
            "xs end",
            &format!("{name} invalid"),
        );
    }
    doc.rect(PLOT_X0, top, PLOT_X1 - PLOT_X0, VALID_H, "frame");
    doc.push("</g>");
}

/// Vertical marks (interventions, restarts) from `top` to `bottom`.
fn draw_vmarks(doc: &mut Doc, marks: &[VMark], xs: &Scale, top: f64, bottom: f64) {
    for m in marks {
        if m.x < xs.v0 || m.x > xs.v1 {
            continue;
        }
        let x = xs.at(m.x);
        match m.colour {
            Some(c) => {
                let _ = write!(
                    doc.body,
                    "<line x1=\"{x:.1}\" y1=\"{top:.1}\" x2=\"{x:.1}\" y2=\"{bottom:.1}\" class=\"ev\" stroke=\"{c}\"/>"
                );
            }
            None => doc.line(x, top, x, bottom, "restart"),
        }
    }
}

/// Draws the cte and heading panels and the validity track of the samples in
/// `[x0, x1]`; returns the y below them (tick labels included).
#[allow(clippy::too_many_arguments)]
fn draw_series_block(
    doc: &mut Doc,
    k: &str,
    pts: &[(f64, SeriesPoint)],
    x0: f64,
    x1: f64,
    top: f64,
    ranges: &SeriesRanges,
    bucket: f64,
    marks: &[VMark],
    shade: &[(f64, f64)],
    unit: &str,
) -> f64 {
    let xs = Scale::new(x0, x1, PLOT_X0, PLOT_X1);
    let shade: Vec<(f64, f64)> = shade
        .iter()
        .copied()
        .filter(|&(a, b)| b >= x0 && a <= x1)
        .collect();
    // Samples in the strip and one either side, so lines reach the edges.
    let first = pts.partition_point(|(x, _)| *x < x0).saturating_sub(1);
    let last = (pts.partition_point(|(x, _)| *x <= x1) + 1).min(pts.len());
    let slice = &pts[first..last];
    let bottom = top + 2.0 * PANEL_H + PANEL_GAP + 4.0 + VALID_H;
    x_axis(doc, &xs, top, bottom, unit, true);
    draw_panel(
        doc,
        &format!("cte-{k}"),
        slice,
        &xs,
        top,
        Quantity::Cte,
        ranges,
        bucket,
        &shade,
    );
    let htop = top + PANEL_H + PANEL_GAP;
    draw_panel(
        doc,
        &format!("heading-{k}"),
        slice,
        &xs,
        htop,
        Quantity::Heading,
        ranges,
        bucket,
        &shade,
    );
    draw_validity(
        doc,
        &format!("validity-{k}"),
        slice,
        &xs,
        htop + PANEL_H + 4.0,
    );
    draw_vmarks(doc, marks, &xs, top, bottom);
    bottom + 20.0
}

/// Legend items: (kind, label), drawn in a row from `x` at `y`.
enum Swatch {
    Dot(&'static str),
    Line(&'static str),
    Band(&'static str),
    /// A thick stroke of the class (the robot's width).
    Thick(&'static str),
    Cause(Cause),
    Trigger(Trigger),
}

/// Draws a legend row at `y`, wrapping onto further lines; returns the y
/// of the last line.
fn legend_row(doc: &mut Doc, mut y: f64, title: &str, items: &[(Swatch, &str)]) -> f64 {
    doc.text(PLOT_X0 - 70.0, y + 4.0, "lbl", title);
    let mut x = PLOT_X0 + 20.0;
    for (swatch, label) in items {
        let w = 24.0 + text_width(label, 11.0) + 22.0;
        if x + w - 22.0 > PLOT_X1 && x > PLOT_X0 + 20.0 {
            x = PLOT_X0 + 20.0;
            y += 20.0;
        }
        match swatch {
            Swatch::Dot(class) => {
                let _ = write!(
                    doc.body,
                    "<path d=\"M{:.1} {y:.1}h0M{:.1} {y:.1}h0M{:.1} {y:.1}h0\" class=\"{class}\"/>",
                    x + 2.0,
                    x + 9.0,
                    x + 16.0
                );
            }
            Swatch::Line(class) => {
                let _ = write!(
                    doc.body,
                    "<path d=\"M{:.1} {:.1}L{:.1} {:.1}\" class=\"{class}\"/>",
                    x,
                    y + 3.0,
                    x + 18.0,
                    y - 3.0
                );
            }
            Swatch::Band(class) => doc.rect(x, y - 6.0, 18.0, 12.0, class),
            Swatch::Thick(class) => {
                let _ = write!(
                    doc.body,
                    "<path d=\"M{:.1} {y:.1}H{:.1}\" class=\"{class}\" stroke-width=\"12\"/>",
                    x + 6.0,
                    x + 12.0
                );
            }
            Swatch::Cause(c) => {
                let _ = write!(
                    doc.body,
                    "<circle cx=\"{:.1}\" cy=\"{y:.1}\" r=\"5.5\" fill=\"{}\"/>",
                    x + 9.0,
                    cause_colour(*c)
                );
            }
            Swatch::Trigger(t) => trigger_symbol(doc, *t, x + 9.0, y, "#555"),
        }
        doc.text(x + 24.0, y + 4.0, "", label);
        x += w;
    }
    y
}

fn series_legend(doc: &mut Doc, y: f64, with_truth: bool) -> f64 {
    let mut items = Vec::new();
    if with_truth {
        items.push((Swatch::Line("truth"), "truth"));
    }
    items.push((
        Swatch::Dot("measured"),
        "measured (row finder, valid scans)",
    ));
    items.push((Swatch::Line("estimate"), "estimate (pipeline)"));
    items.push((Swatch::Band("inv"), "side invalid in that scan"));
    items.push((Swatch::Band("gapz"), "gap in the rows"));
    legend_row(doc, y, "series", &items)
}

// ---------------------------------------------------------------------------
// The top-down view.

/// Everything the top-down view of a run needs.
struct LaneScene<'a> {
    flat: &'a FlatField,
    gaps: &'a [GapZone],
    /// Half the lateral window, metres.
    half: f64,
    /// The true path of the LiDAR, runs between interventions: (s, d).
    path: &'a [Vec<(f32, f32)>],
    events: &'a [FlatEvent],
}

/// Draws one strip `[s0, s1]` of the lane at `top`; `k` numbers it. Returns
/// the lateral exaggeration (lateral over along-lane scale).
fn draw_lane_strip(
    doc: &mut Doc,
    k: &str,
    scene: &LaneScene,
    s0: f64,
    s1: f64,
    top: f64,
    bucket: f64,
) -> f64 {
    let xs = Scale::new(s0, s1, PLOT_X0, PLOT_X1);
    let bottom = top + LANE_H;
    let ys = Scale::new(-scene.half, scene.half, bottom, top);
    let visible = |s: f32, d: f32| {
        let (s, d) = (f64::from(s), f64::from(d));
        s >= s0 - 1.0 && s <= s1 + 1.0 && d.abs() <= scene.half + 0.5
    };
    let px = |(s, d): (f32, f32)| (xs.at(f64::from(s)), ys.at(f64::from(d)));
    let _ = write!(doc.body, "<g id=\"lane-{k}\" class=\"lane-view\">");
    let clip = doc.clip(PLOT_X0, top, PLOT_X1 - PLOT_X0, LANE_H);
    doc.rect(PLOT_X0, top, PLOT_X1 - PLOT_X0, LANE_H, "ground");
    let _ = write!(doc.body, "<g clip-path=\"url(#{clip})\">");

    // Gaps.
    doc.push("<g class=\"gaps\">");
    let mut labels = Vec::new();
    for g in scene.gaps {
        let (a, b) = (f64::from(g.start), f64::from(g.end));
        if b < s0 || a > s1 {
            continue;
        }
        let (y0, y1) = match (g.all_rows, g.side) {
            (true, _) | (false, Side::Both) => (top, bottom),
            (false, Side::Left) => (top, ys.at(0.0)),
            (false, Side::Right) => (ys.at(0.0), bottom),
        };
        let (xa, xb) = (xs.at(a), xs.at(b));
        doc.rect(xa, y0, (xb - xa).max(1.0), y1 - y0, "gapz");
        if !g.all_rows {
            labels.push((0.5 * (xa + xb), y0, format!("gap {:.1} m", b - a)));
        }
    }
    for (x, y, l) in labels {
        doc.text(x, y + 11.0, "sm mid", &l);
    }
    doc.push("</g>");

    // Lateral grid and lane centre.
    let step = nice_step(2.0 * scene.half, 4.0);
    let mut grid = String::new();
    let mut v = -(scene.half / step).floor() * step;
    while v <= scene.half + 1e-9 {
        let _ = write!(grid, "M{PLOT_X0:.1} {:.1}H{PLOT_X1:.1}", ys.at(v));
        v += step;
    }
    let _ = write!(doc.body, "<path d=\"{grid}\" class=\"grid\"/>");
    let centre: Vec<(f64, f64)> = scene
        .flat
        .lane_centre
        .iter()
        .filter(|(s, d)| visible(*s, *d))
        .map(|&p| px(p))
        .collect();
    let _ = write!(
        doc.body,
        "<path class=\"lane-centre ctr\" d=\"{}\"/>",
        path_data(&[centre])
    );

    // Field objects.
    let segs = |doc: &mut Doc, class: &str, segs: &[FlatSegment]| {
        let mut d = String::new();
        for [a, b] in segs {
            if visible(a.0, a.1) || visible(b.0, b.1) {
                let ((xa, ya), (xb, yb)) = (px(*a), px(*b));
                let _ = write!(d, "M{xa:.1} {ya:.1}L{xb:.1} {yb:.1}");
            }
        }
        let _ = write!(doc.body, "<path class=\"{class}\" d=\"{d}\"/>");
    };
    segs(doc, "leaves leaf", &scene.flat.leaves);
    let (mut own, mut other, mut lodged, mut lean) =
        (String::new(), String::new(), String::new(), String::new());
    for st in scene.flat.stalks.iter().filter(|st| visible(st.s, st.d)) {
        let (x, y) = px((st.s, st.d));
        if let Some(base) = st.base {
            let (bx, by) = px(base);
            let _ = write!(lean, "M{bx:.1} {by:.1}L{x:.1} {y:.1}");
            dot_data(&mut lodged, x, y);
        } else if st.own_row {
            dot_data(&mut own, x, y);
        } else {
            dot_data(&mut other, x, y);
        }
    }
    doc.push("<g class=\"stalks\">");
    let _ = write!(doc.body, "<path class=\"stn\" d=\"{other}\"/>");
    let _ = write!(doc.body, "<path class=\"stk\" d=\"{own}\"/>");
    if !lodged.is_empty() {
        let _ = write!(doc.body, "<path class=\"lodl\" d=\"{lean}\"/>");
        let _ = write!(doc.body, "<path class=\"lod\" d=\"{lodged}\"/>");
    }
    doc.push("</g><g class=\"clutter\">");
    let mut stems = String::new();
    for &(s, d) in scene
        .flat
        .weed_stems
        .iter()
        .filter(|(s, d)| visible(*s, *d))
    {
        let (x, y) = px((s, d));
        dot_data(&mut stems, x, y);
    }
    let _ = write!(doc.body, "<path class=\"weed\" d=\"{stems}\"/>");
    segs(doc, "blade", &scene.flat.weed_blades);
    segs(doc, "fall", &scene.flat.fallen);
    doc.push("</g>");

    // The true path with the robot's width around it.
    let runs: Vec<Vec<(f64, f64)>> = scene
        .path
        .iter()
        .map(|run| {
            let pts: Vec<(f64, f64)> = run
                .iter()
                .filter(|(s, d)| visible(*s, *d))
                .map(|&p| px(p))
                .collect();
            decimate(&pts, bucket)
        })
        .collect();
    let d = path_data(&runs);
    if !d.is_empty() {
        let body_px = f64::from(WIDTH) * ys.gain();
        let _ = write!(
            doc.body,
            "<g class=\"true-path\"><path class=\"body\" stroke-width=\"{body_px:.1}\" d=\"{d}\"/>\
             <path class=\"truth\" d=\"{d}\"/></g>"
        );
    }

    // Interventions: footprint and symbol.
    doc.push("<g class=\"interventions\">");
    for e in scene
        .events
        .iter()
        .filter(|e| visible(e.centre.0, e.centre.1))
    {
        let colour = cause_colour(e.cause);
        let mut d = String::new();
        for (i, &c) in e.footprint.iter().enumerate() {
            let (x, y) = px(c);
            let _ = write!(d, "{}{x:.1} {y:.1}", if i == 0 { "M" } else { "L" });
        }
        let _ = write!(
            doc.body,
            "<path class=\"foot\" d=\"{d}Z\" fill=\"{colour}\" stroke=\"{colour}\"/>"
        );
        let (x, y) = px(e.centre);
        trigger_symbol(doc, e.trigger, x, y, colour);
    }
    doc.push("</g></g>");

    // Frame and lateral labels.
    doc.rect(PLOT_X0, top, PLOT_X1 - PLOT_X0, LANE_H, "frame");
    let mut v = -(scene.half / step).floor() * step;
    while v <= scene.half + 1e-9 {
        doc.text(
            PLOT_X0 - 5.0,
            ys.at(v) + 3.5,
            "sm end",
            &tick_label(v, step),
        );
        v += step;
    }
    let (tx, ty) = (PLOT_X0 - 48.0, top + 0.5 * LANE_H);
    let _ = write!(
        doc.body,
        "<text x=\"{tx:.1}\" y=\"{ty:.1}\" class=\"sm mid\" transform=\"rotate(-90 {tx:.1} {ty:.1})\">left of centreline (m)</text>"
    );
    doc.push("</g>");
    ys.gain() / xs.gain()
}

/// Labels of the interventions in `[s0, s1]`, in the band above the lane
/// view (staggered on two lines), with a dashed line down through the strip.
fn draw_event_labels(
    doc: &mut Doc,
    events: &[FlatEvent],
    s0: f64,
    s1: f64,
    top: f64,
    bottom: f64,
) -> Vec<VMark> {
    let xs = Scale::new(s0, s1, PLOT_X0, PLOT_X1);
    let mut marks = Vec::new();
    let mut ends = [f64::NEG_INFINITY; 2];
    for e in events {
        let s = f64::from(e.s);
        if s < s0 || s >= s1 {
            continue;
        }
        let colour = cause_colour(e.cause);
        let x = xs.at(s);
        let labels = [
            format!(
                "#{} {} \u{b7} {}",
                e.number,
                cause_name(e.cause),
                trigger_name(e.trigger)
            ),
            format!("#{} {}", e.number, cause_name(e.cause)),
            format!("#{}", e.number),
        ];
        // The longest label that fits on a free line; none if even the
        // number does not (the line and the footprint still show).
        let place = |label: &str| {
            let w = bold_width(label, 11.0);
            let anchor_right = x + w > PLOT_X1;
            let (lx, rx) = if anchor_right { (x - w, x) } else { (x, x + w) };
            (0..2)
                .find(|&l| lx > ends[l] + 6.0)
                .map(|l| (l, anchor_right, rx))
        };
        let placed = labels.iter().find_map(|l| place(l).map(|p| (l.clone(), p)));
        let y_line = match placed {
            Some((label, (line, anchor_right, rx))) => {
                ends[line] = rx;
                let y = top + 12.0 + line as f64 * 14.0;
                let _ = write!(
                    doc.body,
                    "<text x=\"{:.1}\" y=\"{y:.1}\" class=\"lbl{}\" style=\"fill:{colour}\">{}</text>",
                    if anchor_right { x - 2.0 } else { x + 2.0 },
                    if anchor_right { " end" } else { "" },
                    escape(&label)
                );
                y + 3.0
            }
            None => top + 30.0,
        };
        let _ = write!(
            doc.body,
            "<line x1=\"{x:.1}\" y1=\"{y_line:.1}\" x2=\"{x:.1}\" y2=\"{bottom:.1}\" class=\"ev\" stroke=\"{colour}\"/>"
        );
        marks.push(VMark {
            x: s,
            colour: Some(colour),
        });
    }
    marks
}

// ---------------------------------------------------------------------------
// Whole pictures.

fn trace_series(
    trace: &[TracePoint],
    result: &RunResult,
    layout: &Layout,
) -> Vec<(f64, SeriesPoint)> {
    let mut next_event = 0;
    let mut prev_t = f64::NEG_INFINITY;
    trace
        .iter()
        .map(|p| {
            let mut restart = false;
            while next_event < result.events.len() && result.events[next_event].time_s < p.t {
                if result.events[next_event].time_s >= prev_t {
                    restart = true;
                }
                next_event += 1;
            }
            prev_t = p.t;
            let in_gap = layout.gaps().iter().any(|g| p.s >= g.start && p.s < g.end);
            (
                f64::from(p.s),
                SeriesPoint {
                    t: p.t,
                    cte_true: Some(p.cte_true),
                    cte_measured: p.cte_measured,
                    cte_estimate: p.cte_estimate,
                    heading_true: Some(p.heading_true),
                    heading_measured: p.heading_measured,
                    heading_estimate: p.heading_estimate,
                    valid_left: p.valid_left,
                    valid_right: p.valid_right,
                    in_gap,
                    restart,
                },
            )
        })
        .collect()
}

fn true_path(
    trace: &[TracePoint],
    series: &[(f64, SeriesPoint)],
    st: &Straightener,
) -> Vec<Vec<(f32, f32)>> {
    let mut runs: Vec<Vec<(f32, f32)>> = Vec::new();
    let mut cur = Vec::new();
    for (p, (_, sp)) in trace.iter().zip(series) {
        if sp.restart && !cur.is_empty() {
            runs.push(std::mem::take(&mut cur));
        }
        let mut hint = p.s;
        cur.push(st.at(p.x, p.y, &mut hint));
    }
    if !cur.is_empty() {
        runs.push(cur);
    }
    runs
}

/// The stretch worth a close-up, like the paper's heading-around-a-gap
/// figure: the longest gap the robot drove into, else the first stretch with
/// an intervention. `(start, end, what)`.
fn close_up(
    field: &Field,
    series: &[(f64, SeriesPoint)],
    length: f64,
) -> Option<(f64, f64, String)> {
    let reached = |s: f64| series.iter().any(|(x, _)| *x >= s);
    let gap = field
        .layout
        .gaps()
        .iter()
        .filter(|g| reached(f64::from(g.start)))
        .fold(None::<&GapZone>, |best, g| match best {
            Some(b) if b.end - b.start >= g.end - g.start => Some(b),
            _ => Some(g),
        });
    let (a, b, what) = match gap {
        Some(g) => (
            f64::from(g.start),
            f64::from(g.end),
            format!("the {:.1} m gap at {:.1} m", g.end - g.start, g.start),
        ),
        None => {
            let first = series.iter().find(|(_, p)| p.restart)?.0;
            (
                first - 1.0,
                first,
                format!("the first intervention, at {first:.1} m"),
            )
        }
    };
    let s0 = (a - 4.0).max(0.0);
    let s1 = (b + 6.0).min(length);
    (s1 - s0 > 1.0).then_some((s0, s1, what))
}

/// One stretch `[s0, s1]`: title, intervention labels, the top-down view and,
/// with a trace, the series under it. Returns the y below it.
#[allow(clippy::too_many_arguments)]
fn draw_stretch(
    doc: &mut Doc,
    id: &str,
    title: &str,
    scene: &LaneScene,
    series: &[(f64, SeriesPoint)],
    s0: f64,
    s1: f64,
    mut y: f64,
    bucket: f64,
    ranges: &SeriesRanges,
) -> f64 {
    let class = if id == "closeup" { "closeup" } else { "strip" };
    let _ = write!(doc.body, "<g id=\"strip-{id}\" class=\"{class}\">");
    doc.text(PLOT_X0, y + 12.0, "lbl", title);
    let lane_top = y + MARKS_H;
    let bottom = if series.is_empty() {
        lane_top + LANE_H
    } else {
        lane_top + LANE_H + PANEL_GAP + 2.0 * PANEL_H + PANEL_GAP + 4.0 + VALID_H
    };
    let marks = draw_event_labels(doc, scene.events, s0, s1, y + 14.0, bottom);
    draw_lane_strip(doc, id, scene, s0, s1, lane_top, bucket);
    y = lane_top + LANE_H;
    if series.is_empty() {
        let xs = Scale::new(s0, s1, PLOT_X0, PLOT_X1);
        x_axis(doc, &xs, lane_top, y, "m", true);
        y += 20.0;
    } else {
        y = draw_series_block(
            doc,
            id,
            series,
            s0,
            s1,
            y + PANEL_GAP,
            ranges,
            bucket,
            &marks,
            &scene
                .gaps
                .iter()
                .map(|g| (f64::from(g.start), f64::from(g.end)))
                .collect::<Vec<_>>(),
            "m",
        );
    }
    doc.push("</g>");
    y + STRIP_GAP
}

fn render_run(spec: &FieldSpec, options: &RunOptions, result: &RunResult) -> String {
    let field = Field::generate(spec, options.seed);
    let st = Straightener::new(&field.layout);
    let flat = flatten(&field, &st);
    let events = flatten_events(result, &field, &st);
    let trace = result.trace.as_deref().unwrap_or(&[]);
    let series = trace_series(trace, result, &field.layout);
    let path = true_path(trace, &series, &st);
    let length = f64::from(field.layout.length);
    let half = 0.5 * f64::from(spec.lane_width) + 0.42;

    let mut doc = Doc::new();
    // Header.
    doc.push("<g id=\"header\">");
    doc.text(
        PLOT_X0 - 70.0,
        30.0,
        "t1",
        &format!(
            "{} \u{b7} {} \u{b7} seed {} \u{b7} {} Hz \u{b7} {} m/s",
            result.scenario, result.pipeline, result.seed, result.rate_hz, result.speed_mps
        ),
    );
    let iv = &result.interventions;
    let per = result.distance_per_intervention_m.map_or_else(
        || "no interventions".to_string(),
        |d| format!("{d:.1} m per intervention"),
    );
    doc.text(
        PLOT_X0 - 70.0,
        52.0,
        "t2",
        &format!(
            "{:.1} m of {:.0} m driven autonomously{} \u{b7} {} interventions (gap {}, perception {}, control {}, bad start {}) \u{b7} {per}",
            result.distance_m,
            length,
            if result.end_of_lane > 0 { ", end of lane reached" } else { "" },
            iv.total,
            iv.gap,
            iv.perception,
            iv.control,
            iv.bad_start
        ),
    );
    doc.text(
        PLOT_X0 - 70.0,
        71.0,
        "t2",
        &format!(
            "RMSE d_left {:.3} m, d_right {:.3} m, heading {:.2}\u{b0} \u{b7} lane width within 5 cm {:.0} % \u{b7} {} scans, {:.0} s simulated",
            result.rmse.d_left,
            result.rmse.d_right,
            result.rmse.heading_deg,
            100.0 * result.lane_width_within_5cm,
            result.scans,
            result.sim_seconds
        ),
    );
    doc.push("</g>");

    let parts = strips(0.0, length, STRIP_TARGET_M);
    let bucket = (PLOT_X1 - PLOT_X0) * parts.len() as f64 * 2.0 / POINT_BUDGET as f64;
    let along = (PLOT_X1 - PLOT_X0) / (parts[0].1 - parts[0].0);
    let exaggeration = (LANE_H / (2.0 * half)) / along;

    // Legend: what this field has.
    let mut y = 98.0;
    doc.push("<g id=\"legend\">");
    let mut lane_items = vec![(Swatch::Dot("stk"), "stalks of the lane's rows")];
    let in_view = |d: f32| f64::from(d).abs() <= half;
    if flat.stalks.iter().any(|k| !k.own_row && in_view(k.d)) {
        lane_items.push((Swatch::Dot("stn"), "neighbouring rows"));
    }
    if flat.stalks.iter().any(|k| k.base.is_some()) {
        lane_items.push((Swatch::Dot("lod"), "lodged stalk (at scan height)"));
    }
    if !flat.leaves.is_empty() {
        lane_items.push((Swatch::Line("leaf"), "leaf"));
    }
    if !flat.weed_stems.is_empty() || !flat.weed_blades.is_empty() {
        lane_items.push((Swatch::Dot("weed"), "weeds and grass"));
    }
    if !flat.fallen.is_empty() {
        lane_items.push((Swatch::Line("fall"), "fallen stalk"));
    }
    if !field.layout.gaps().is_empty() {
        lane_items.push((Swatch::Band("gapz"), "gap"));
    }
    lane_items.push((Swatch::Line("ctr"), "lane centre"));
    if !path.is_empty() {
        lane_items.push((Swatch::Line("truth"), "true path (LiDAR)"));
        lane_items.push((Swatch::Thick("body"), "robot width"));
    }
    y = legend_row(&mut doc, y, "lane", &lane_items) + 22.0;
    y = legend_row(
        &mut doc,
        y,
        "interventions",
        &[
            (Swatch::Cause(Cause::Gap), "gap"),
            (Swatch::Cause(Cause::Perception), "perception"),
            (Swatch::Cause(Cause::Control), "control"),
            (Swatch::Cause(Cause::BadStart), "bad start"),
            (Swatch::Trigger(Trigger::Collision), "hit a stalk"),
            (Swatch::Trigger(Trigger::LeftLane), "left the lane"),
            (Swatch::Trigger(Trigger::Heading), "heading > 45\u{b0}"),
            (Swatch::Trigger(Trigger::Stalled), "stalled"),
        ],
    ) + 22.0;
    if !series.is_empty() {
        y = series_legend(&mut doc, y, true) + 22.0;
    }
    doc.text(
        PLOT_X0 - 70.0,
        y + 4.0,
        "sm",
        &format!(
            "Top-down views are straightened: distance along the lane across, offset from the centreline up (left up), lateral scale \u{d7}{exaggeration:.1}. Footprints show the robot where each intervention was called."
        ),
    );
    doc.push("</g>");
    y += 26.0;

    let ranges = series_ranges(&series);
    let scene = LaneScene {
        flat: &flat,
        gaps: field.layout.gaps(),
        half,
        path: &path,
        events: &events,
    };
    let strip_len = parts[0].1 - parts[0].0;
    // A close-up only where the strips are too coarse to show it.
    if let Some((s0, s1, title)) =
        close_up(&field, &series, length).filter(|(a, b, _)| b - a < 0.6 * strip_len)
    {
        let lateral = LANE_H / (2.0 * half);
        let along = (PLOT_X1 - PLOT_X0) / (s1 - s0);
        let title = format!(
            "Close-up: {title}, {s0:.1}\u{2013}{s1:.1} m (lateral scale \u{d7}{:.1})",
            lateral / along
        );
        y = draw_stretch(
            &mut doc, "closeup", &title, &scene, &series, s0, s1, y, 1.0, &ranges,
        );
        y += 10.0;
    }
    for (k, &(s0, s1)) in parts.iter().enumerate() {
        let id = (k + 1).to_string();
        let title = format!("{s0:.1}\u{2013}{s1:.1} m");
        y = draw_stretch(
            &mut doc, &id, &title, &scene, &series, s0, s1, y, bucket, &ranges,
        );
    }
    doc.finish(y)
}

fn render_series(title: &str, samples: &[SeriesPoint]) -> String {
    let pts: Vec<(f64, SeriesPoint)> = samples
        .iter()
        .filter(|p| p.t.is_finite())
        .map(|p| (p.t, *p))
        .collect();
    let mut doc = Doc::new();
    doc.push("<g id=\"header\">");
    doc.text(PLOT_X0 - 70.0, 30.0, "t1", title);
    let (t0, t1) = match (pts.first(), pts.last()) {
        (Some(a), Some(b)) => (a.0, b.0.max(a.0 + 1.0)),
        _ => (0.0, 1.0),
    };
    let invalid = pts
        .iter()
        .filter(|(_, p)| !(p.valid_left && p.valid_right))
        .count();
    doc.text(
        PLOT_X0 - 70.0,
        52.0,
        "t2",
        &format!(
            "{} scans over {:.1} s \u{b7} {} with a side invalid",
            pts.len(),
            t1 - t0,
            invalid
        ),
    );
    doc.push("</g>");
    let with_truth = pts
        .iter()
        .any(|(_, p)| p.cte_true.is_some() || p.heading_true.is_some());
    let mut y = 80.0;
    doc.push("<g id=\"legend\">");
    y = series_legend(&mut doc, y, with_truth);
    doc.push("</g>");
    y += 26.0;
    let parts = strips(t0, t1, STRIP_TARGET_S);
    let bucket = (PLOT_X1 - PLOT_X0) * parts.len() as f64 * 2.0 / POINT_BUDGET as f64;
    let ranges = series_ranges(&pts);
    let marks: Vec<VMark> = pts
        .iter()
        .filter(|(_, p)| p.restart)
        .map(|(x, _)| VMark {
            x: *x,
            colour: None,
        })
        .collect();
    let shade = runs_where(&pts, |p| p.in_gap);
    for (k, &(a, b)) in parts.iter().enumerate() {
        let k = k + 1;
        let _ = write!(doc.body, "<g id=\"strip-{k}\" class=\"strip\">");
        doc.text(PLOT_X0, y + 12.0, "lbl", &format!("{a:.1}\u{2013}{b:.1} s"));
        y = draw_series_block(
            &mut doc,
            &k.to_string(),
            &pts,
            a,
            b,
            y + 20.0,
            &ranges,
            bucket,
            &marks,
            &shade,
            "s",
        );
        doc.push("</g>");
        y += STRIP_GAP;
    }
    doc.finish(y)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// 300 s of synthetic scans at 10 Hz: a restart at 100 s, a gap (both
    /// sides invalid) at 150–152 s, the left side invalid now and then.
    fn synthetic() -> Vec<SeriesPoint> {
        (0..3000)
            .map(|k| {
                let t = k as f64 * 0.1;
                let in_gap = (150.0..152.0).contains(&t);
                let h = 0.05 * (t * 0.3).sin() as f32;
                SeriesPoint {
                    t,
                    cte_true: None,
                    cte_measured: 0.02 * (t * 0.1).cos() as f32 + 0.01,
                    cte_estimate: 0.02 * (t * 0.1).cos() as f32,
                    heading_true: None,
                    heading_measured: h + 0.01,
                    heading_estimate: h,
                    valid_left: !in_gap && k % 37 != 0,
                    valid_right: !in_gap,
                    in_gap,
                    restart: k == 1000,
                }
            })
            .collect()
    }

    #[test]
    fn series_alone_draw_strips_of_time() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("replay.svg");
        write_series(&path, "replay of <robot> & co", &synthetic()).unwrap();
        let svg = std::fs::read_to_string(&path).unwrap();
        assert!(svg.starts_with("<?xml") && svg.trim_end().ends_with("</svg>"));
        assert!(svg.contains("replay of &lt;robot&gt; &amp; co"));
        // 300 s in strips of about a minute.
        for k in 1..=5 {
            for part in ["strip", "cte", "heading", "validity"] {
                assert!(svg.contains(&format!("id=\"{part}-{k}\"")), "{part}-{k}");
            }
        }
        assert!(!svg.contains("id=\"strip-6\""));
        // No truth without truth; measurement, estimate, restart mark, gap.
        assert!(!svg.contains("class=\"truth\""));
        assert!(svg.contains("class=\"measured\"") && svg.contains("class=\"estimate\""));
        assert!(svg.contains("class=\"restart\"") && svg.contains("class=\"gapz\""));
        assert!(svg.contains("class=\"inv\""));
        // Decimated: 3000 samples a line, two panels; "x y x y ..." has
        // about two spaces a point.
        let spaces = svg
            .split("class=\"estimate\" d=\"")
            .skip(1)
            .map(|p| p.split('"').next().unwrap().matches(' ').count())
            .sum::<usize>();
        let points = spaces / 2;
        assert!(points > 1000 && points < 2 * POINT_BUDGET, "{points}");
    }

    #[test]
    fn series_to_a_bad_path_is_a_runtime_error() {
        let err = write_series(Path::new("/no/such/dir/x.svg"), "t", &synthetic()).unwrap_err();
        assert_eq!(err.exit_code(), 1);
        assert!(
            err.to_string()
                .starts_with("cannot write /no/such/dir/x.svg: "),
            "{err}"
        );
    }

    #[test]
    fn no_samples_still_make_a_picture() {
        let svg = render_series("empty", &[]);
        assert!(svg.contains("id=\"strip-1\"") && svg.trim_end().ends_with("</svg>"));
    }

    #[test]
    fn straightening_puts_the_rows_of_a_curved_lane_at_their_offsets() {
        let spec = FieldSpec {
            length: 60.0,
            lane_width_sd: 0.0,
            plant_jitter: 0.0,
            curves: vec![row_sim::Curve {
                at: 20.0,
                length: 20.0,
                radius: 8.0,
            }],
            ..Default::default()
        };
        let field = Field::generate(&spec, 5);
        let st = Straightener::new(&field.layout);
        let flat = flatten(&field, &st);
        let half = 0.5 * spec.lane_width;
        let own: Vec<&FlatStalk> = flat.stalks.iter().filter(|k| k.own_row).collect();
        assert!(own.len() > 800);
        for k in own {
            assert!(
                (k.d.abs() - half).abs() < 0.01,
                "stalk at s {} d {}",
                k.s,
                k.d
            );
            assert!((-1.5..64.0).contains(&k.s), "s {}", k.s);
        }
    }

    #[test]
    fn decimation_keeps_extremes_and_ends() {
        let run: Vec<(f64, f64)> = (0..1000)
            .map(|i| (i as f64 * 0.1, if i == 537 { 50.0 } else { (i % 7) as f64 }))
            .collect();
        let d = decimate(&run, 4.0);
        assert!(d.len() <= 2 * 26 + 2, "{}", d.len());
        assert_eq!(d.first(), run.first());
        assert_eq!(d.last(), run.last());
        assert!(d.iter().any(|p| p.1 == 50.0));
        assert!(d.windows(2).all(|w| w[0].0 <= w[1].0));
    }

    #[test]
    fn ticks_and_ranges_are_round() {
        assert_eq!(nice_step(36.7, 8.0), 5.0);
        assert!((nice_ceil(0.23) - 0.3).abs() < 1e-12);
        assert!((nice_ceil(13.0) - 15.0).abs() < 1e-9);
        assert_eq!(tick_label(-0.1, 0.1), "\u{2212}0.1");
        assert_eq!(tick_label(0.25, 0.05), "0.25");
        assert_eq!(tick_label(7.5, 2.5), "7.5");
        assert_eq!(tick_label(40.0, 5.0), "40");
        assert_eq!(strips(0.0, 220.0, 40.0).len(), 6);
        assert_eq!(strips(0.0, 10_000.0, 40.0).len(), MAX_STRIPS);
    }

    #[test]
    fn text_is_escaped() {
        assert_eq!(escape("a<b & \"c\""), "a&lt;b &amp; &quot;c&quot;");
    }
}
