//! A row finder that fits both rows at once, as two parallel curves sharing
//! one heading and one curvature, robustly and only where the prediction says
//! the rows are.
//!
//! Per scan:
//! 1. every valid beam ahead is rotated into the path frame by the predicted
//!    heading and kept if it lies in the box;
//! 2. a point joins the left or right row if it lies within a search gate of
//!    that row's predicted curve `y = ±d + q₀ x²` (the gate widens while no
//!    row is seen, so a lost row is searched for farther out);
//! 3. the model `y = a_L + m x + q x²` (left) and `y = -a_R + m x + q x²`
//!    (right), with `q` the estimator's curvature held, is fitted by
//!    iteratively reweighted least squares with Tukey's
//!    biweight, its scale shrinking from the gate to `tukey_scale`, starting
//!    from each side's residual mode and pulled weakly toward the prediction (a ridge on each
//!    parameter) so that the fit is defined even when one row is missing;
//! 4. each side is accepted on its own inliers: enough points, long enough
//!    along the rows, tight enough.
//!
//! A leaf is a short segment tilted across a row: sharing its heading with the
//! other row and with the rest of its own row, it is outvoted and then given
//! no weight by the biweight, and points are weighted by their range so that
//! the many beams a leaf close to the LiDAR returns do not outnumber the rows.
//! Neighbouring beams whose returns lie close together are one object; an
//! object wider than a stalk (a leaf) counts about as much as one stalk in
//! the fit, and only stalk-sized objects count toward accepting a side, so
//! the tips of two leaves cannot make a row. A side hidden by a leaf beyond
//! its first stalks is still accepted when it is short but the other side is
//! accepted (the heading comes from both); a row hidden altogether while
//! the rows are being found is placed from the spacing between the other row
//! and the row beyond it (`neighbour_row`). When the rows lie well off the
//! predicted heading, they are searched for once more along the heading just
//! fitted. Distances are to the planting lines: the fit runs through the
//! stalks' near faces, and one mean stalk radius is added.
//!
//! Memory is fixed: a beam table and the kept points of one scan (`12 · N`
//! bytes besides the table), no allocation.

use nalgebra::{Matrix3, Vector3, Vector4};

use super::alley_bound::{bounded, AlleyBound};
use super::biweight::{line_moments, Weighting};
use super::clearance::{ClearanceTracker, Corridor};
use super::kept_points::{KeptPoints, Mark};
use super::neighbour_row::{find_neighbour, NeighbourRow, NeighbourSearch};
use super::parallel_config::ParallelFinderConfig;
use super::{RowFinder, RowMeasurement, SideFit, SideVerdict};
use crate::angle::wrap;
use crate::beam_table::BeamTable;
use crate::config_error::ConfigError;
use crate::rows::RowState;
use crate::scan::{BeamGeometry, Scan};

/// Scans after a reset during which the rows are searched for a second time
/// when the first fit's heading is far from the prediction.
const REFINE_SCANS: u16 = 10;

/// Scans after a lane was found by a search from scratch during which a row
/// estimated off the nominal lane is searched for where it is estimated (2 s
/// at 40 Hz: the acquisition and the first metre of driving; past it the
/// guidance has centred the robot and the nominal lane is the search's
/// anchor again, as it must be across alleys to plots planted to one side).
const AROUND_ESTIMATE_SCANS: u16 = 80;

/// The near faces of a plot's rows (left, right; metres outward), each when
/// seen.
type OldFaces = (Option<f32>, Option<f32>);

/// Least points on a row of the plot being left for its face to bound the
/// lane past an alley.
const OLD_FACE_POINTS: u32 = 4;
/// Bins of the along-row occupancy used to find alleys.
const X_BINS: usize = 32;
/// Width of a bin of the residual histogram that starts the fit, metres.
const MODE_BIN: f32 = 0.02;
/// Most bins of that histogram (a gate of up to 0.32 m each way).
const MODE_BINS: usize = 32;

/// The parallel-rows finder for scans of `N` beams (see the module docs).
#[derive(Clone, Debug)]
pub struct ParallelRowFinder<const N: usize> {
    config: ParallelFinderConfig,
    table: BeamTable<N>,
    /// The points kept in this scan, by row.
    points: KeptPoints<N>,
    /// Curvature term the rows are searched along in this scan (the
    /// estimator's prior, or none), 1/m.
    curvature: f32,
    /// Scans since each side (left, right) was last accepted.
    misses: [u32; 2],
    /// Scans since the last reset (saturating).
    scans: u16,
    /// The search gate of the points gathered, metres.
    used_gate: f32,
    /// The search gate of each side (left, right), metres.
    side_gates: [f32; 2],
    /// Obstacles inside the lane.
    clearance: ClearanceTracker,
    /// The estimator's curvature for the next scan, 1/m, if it gave one.
    curvature_prior: Option<f32>,
    /// Scans since the last alley cut (saturating).
    since_cut: u16,
    /// The last scan saw a new section ahead.
    section: bool,
    /// The plot being left, as bounds of the lane.
    alley: AlleyBound,
    /// The near faces of the plot being left, seen before an alley in this
    /// scan (left, right; metres outward, each if seen), and where the alley
    /// begins, metres ahead.
    old_faces: Option<(OldFaces, f32)>,
    /// How far the plot being left reaches into the lane after the last
    /// scan (left, right; metres), while it bounds it.
    alley_reaches: Option<(f32, f32)>,
    /// Scans left in which a row whose estimate lies off the nominal lane is
    /// searched for around the estimate (after the lane was found by a
    /// search from scratch).
    around_estimate: u16,
}

/// Per-side statistics of a fit.
#[derive(Clone, Copy, Debug)]
struct SideStats {
    points: u32,
    x_min: f32,
    x_max: f32,
    sum_w: f32,
    sum_wr2: f32,
}

impl SideStats {
    const EMPTY: SideStats = SideStats {
        points: 0,
        x_min: f32::INFINITY,
        x_max: f32::NEG_INFINITY,
        sum_w: 0.0,
        sum_wr2: 0.0,
    };

    fn length(&self) -> f32 {
        if self.points >= 2 {
            self.x_max - self.x_min
        } else {
            0.0
        }
    }

    fn residual_sd(&self) -> f32 {
        if self.sum_w > 0.0 {
            libm::sqrtf(self.sum_wr2 / self.sum_w)
        } else {
            f32::NAN
        }
    }
}

/// One object along the beams: returns of neighbouring beams close together.
#[derive(Clone, Copy)]
struct Object {
    /// First return, robot frame, metres.
    first: (f32, f32),
    /// Last return so far, robot frame, metres.
    last: (f32, f32),
    /// Where the rows' kept points stood when it began.
    since: Mark,
}

impl Object {
    fn at(point: (f32, f32), since: Mark) -> Self {
        Object {
            first: point,
            last: point,
            since,
        }
    }
}

/// Distance between two points, metres.
#[inline]
fn distance(a: (f32, f32), b: (f32, f32)) -> f32 {
    libm::sqrtf(squared_distance(a, b))
}

/// Squared distance between two points, m² (no root in the per-beam loop).
#[inline]
fn squared_distance(a: (f32, f32), b: (f32, f32)) -> f32 {
    let (dx, dy) = (a.0 - b.0, a.1 - b.1);
    dx * dx + dy * dy
}

/// Weighs the points kept since `since`, of one object `extent` metres
/// across, by `object_size / extent` if it is wider than a stalk and no wider
/// than a leaf can be.
fn weigh_object<const N: usize>(
    points: &mut KeptPoints<N>,
    since: Mark,
    extent: f32,
    c: &ParallelFinderConfig,
) {
    if extent > c.object_size && extent <= c.object_max {
        points.weigh_since(since, c.object_size / extent);
    }
}

impl<const N: usize> ParallelRowFinder<N> {
    /// A finder with `config`, for scans of the default UST-10LX geometry (the
    /// table is rebuilt if a scan brings another geometry).
    pub fn new(config: ParallelFinderConfig) -> Result<Self, ConfigError> {
        config.validate()?;
        Ok(ParallelRowFinder {
            config,
            table: BeamTable::new(BeamGeometry::default()),
            points: KeptPoints::new(),
            curvature: 0.0,
            misses: [0; 2],
            scans: 0,
            used_gate: config.gate,
            side_gates: [config.gate; 2],
            clearance: ClearanceTracker::new(config.clearance)?,
            curvature_prior: None,
            since_cut: u16::MAX,
            section: false,
            alley: AlleyBound::new(),
            old_faces: None,
            alley_reaches: None,
            around_estimate: 0,
        })
    }

    /// The configuration in use.
    pub fn config(&self) -> &ParallelFinderConfig {
        &self.config
    }

    /// The search gate this scan, metres.
    fn gate(&self, side: usize) -> f32 {
        let c = &self.config;
        let misses = self.misses.get(side).copied().unwrap_or(0);
        (c.gate + c.gate_growth * misses as f32).min(c.max_gate)
    }

    /// Projects the beams into the path frame (rotated by `heading`, radians)
    /// and keeps those within the gate of the rows searched for at `d_left`,
    /// `d_right` (metres). Returns the number kept.
    fn gather(
        &mut self,
        scan: &Scan<N>,
        heading: f32,
        d_left: f32,
        d_right: f32,
        gates: (f32, f32),
        offer_clearance: bool,
    ) -> usize {
        let c = self.config;
        let (gate_left, gate_right) = gates;
        self.used_gate = gate_left.max(gate_right);
        self.side_gates = [gate_left, gate_right];
        let q0 = self.curvature;
        let (sin_p, cos_p) = (libm::sinf(heading), libm::cosf(heading));
        let reach = libm::atan2f(c.box_half_width, c.box_x_min.max(0.01)) + libm::fabsf(heading);
        let (first, last) = self.table.forward_window(reach.min(core::f32::consts::PI));
        let ranges = scan.raw().get(first..last).unwrap_or(&[]);
        let cos = self.table.cos().get(first..last).unwrap_or(&[]);
        let sin = self.table.sin().get(first..last).unwrap_or(&[]);
        let (r_min, r_max) = (scan.geometry.range_min.max(0.0), scan.geometry.range_max);
        self.points.clear();
        // The object being followed along the beams.
        let mut object: Option<Object> = None;
        let link2 = c.object_link * c.object_link;
        for ((&r, &cb), &sb) in ranges.iter().zip(cos).zip(sin) {
            if !(r > r_min && r <= r_max) {
                continue;
            }
            let (xr, yr) = (r * cb, r * sb);
            let here = (xr, yr);
            object = match object {
                Some(o) if squared_distance(o.last, here) <= link2 => {
                    Some(Object { last: here, ..o })
                }
                Some(o) => {
                    weigh_object(&mut self.points, o.since, distance(o.first, o.last), &c);
                    Some(Object::at(here, self.points.mark()))
                }
                None => Some(Object::at(here, self.points.mark())),
            };
            let x = xr * cos_p - yr * sin_p;
            let y = xr * sin_p + yr * cos_p;
            if !(x > c.box_x_min && x < c.box_x_max && libm::fabsf(y) < c.box_half_width) {
                continue;
            }
            if offer_clearance {
                self.clearance.offer(x, y);
            }
            // Stored without the bend the rows are searched along: the fit
            // is of straight lines in that frame.
            let yb = y - q0 * x * x;
            let rl = libm::fabsf(yb - d_left);
            let rr = libm::fabsf(yb + d_right);
            if rl <= rr && rl < gate_left {
                self.points.push(true, x, yb);
            } else if rr < rl && rr < gate_right {
                self.points.push(false, x, yb);
            }
        }
        if let Some(o) = object {
            weigh_object(&mut self.points, o.since, distance(o.first, o.last), &c);
        }
        self.points.len()
    }

    /// The start of the points beyond the last alley (a stretch of at least
    /// `alley_min` with no point on either row) that has at least
    /// `alley_far_min` of points beyond it, metres ahead.
    fn find_alley(&self) -> Option<(f32, f32)> {
        let c = self.config;
        if !c.alley_cut {
            return None;
        }
        let span = c.box_x_max - c.box_x_min;
        let bin = span / X_BINS as f32;
        if !(bin > 0.0) {
            return None;
        }
        let per_bin = 1.0 / bin;
        let mut occupied = [false; X_BINS];
        for left in [true, false] {
            for &x in self.points.row(left).xs {
                let k = ((x - c.box_x_min) * per_bin) as usize;
                if let Some(o) = occupied.get_mut(k.min(X_BINS - 1)) {
                    *o = true;
                }
            }
        }
        let last = occupied.iter().rposition(|o| *o)?;
        let first = occupied.iter().position(|o| *o)?;
        let far_end = c.box_x_min + (last as f32 + 1.0) * bin;
        let mut cut = None;
        let mut run = 0usize;
        for (k, &o) in occupied.iter().enumerate().take(last + 1).skip(first) {
            if o {
                let start = c.box_x_min + k as f32 * bin;
                let gap = run as f32 * bin;
                if gap >= c.alley_min && far_end - start >= c.alley_far_min {
                    cut = Some((start, gap));
                }
                run = 0;
            } else {
                run += 1;
            }
        }
        cut
    }

    /// The mean near faces (left, right; metres outward, each when at least
    /// [`OLD_FACE_POINTS`] points show it) of the points kept before `end`
    /// metres ahead: the plot being left, at an alley.
    fn faces_before(&self, end: f32) -> OldFaces {
        let face = |left: bool| {
            let row = self.points.row(left);
            let (mut n, mut sum) = (0u32, 0.0f32);
            for (&x, &y) in row.xs.iter().zip(row.ys) {
                if x <= end {
                    n += 1;
                    sum += y;
                }
            }
            let mean = sum / n.max(1) as f32;
            (n >= OLD_FACE_POINTS).then_some(if left { mean } else { -mean })
        };
        (face(true), face(false))
    }

    /// Gathers the points around the rows predicted at `heading` (radians)
    /// with near faces at `faces` (left, right; metres), cuts at an alley,
    /// and fits; returns the parameters and the per-side statistics.
    fn search(
        &mut self,
        scan: &Scan<N>,
        geometry_ok: bool,
        heading: f32,
        faces: (f32, f32),
        gates: (f32, f32),
        first: bool,
    ) -> (Vector4<f32>, [SideStats; 2]) {
        let c = self.config;
        let (d_left, d_right) = faces;
        let curvature = self.curvature;
        // Only the first search of a scan looks for obstacles and sections.
        let gathered = geometry_ok && self.gather(scan, heading, d_left, d_right, gates, first) > 0;
        if gathered {
            if let Some((cut, gap)) = self.find_alley() {
                if first {
                    // A new section: a wide alley, not one seen a moment ago
                    // (the far end of a row flickers in and out of view).
                    self.section = gap >= c.section_min_gap && self.since_cut > c.section_quiet;
                    self.since_cut = 0;
                }
                if first {
                    let end = cut - gap;
                    self.old_faces = Some((self.faces_before(end), end));
                }
                // A new plot ahead: its rows may sit well to the side of this
                // one's, so they are searched for with the widest gate.
                if c.max_gate > gates.0.min(gates.1) {
                    let widest = (c.max_gate, c.max_gate);
                    self.gather(scan, heading, d_left, d_right, widest, false);
                }
                self.points.drop_before(cut);
            }
        }
        if gathered && self.points.len() > 0 {
            self.fit(Vector4::new(d_left, d_right, 0.0, curvature))
        } else {
            self.points.clear();
            (
                Vector4::new(d_left, d_right, 0.0, curvature),
                [SideStats::EMPTY; 2],
            )
        }
    }

    /// How a pass at `scale` metres weighs the points.
    fn weighting(&self, scale: f32) -> Weighting {
        Weighting {
            inv_scale2: if scale.is_finite() && scale > 0.0 {
                1.0 / (scale * scale)
            } else {
                0.0
            },
        }
    }

    /// One reweighted pass with the curvature term held (the points are
    /// already straightened by it): the normal equations of `[a_L, a_R, m]`
    /// from five weighted moments per row.
    fn straight_pass(
        &self,
        p: Vector4<f32>,
        p0: Vector4<f32>,
        d: &Vector3<f32>,
        scale: f32,
    ) -> Option<Vector4<f32>> {
        let w = self.weighting(scale);
        let l = line_moments(self.points.row(true), p.x, p.z, w);
        let r = line_moments(self.points.row(false), -p.y, p.z, w);
        let a = Matrix3::new(
            l[0],
            0.0,
            l[1], //
            0.0,
            r[0],
            -r[1], //
            l[1],
            -r[1],
            l[2] + r[2],
        ) + Matrix3::from_diagonal(d);
        let b = Vector3::new(l[3], -r[3], l[4] + r[4])
            + d.component_mul(&Vector3::new(p0.x, p0.y, p0.z));
        let next = a.cholesky()?.solve(&b);
        next.iter()
            .all(|v| v.is_finite())
            .then(|| Vector4::new(next.x, next.y, next.z, p.w))
    }

    /// The offset of each row (left, right) moved to the mode of its points'
    /// residuals from `p0` (a histogram of `MODE_BIN` bins over the gate,
    /// three bins together, leaves counting as single objects).
    fn residual_modes(&self, p0: Vector4<f32>, gate: f32) -> Vector4<f32> {
        let bins = ((2.0 * gate / MODE_BIN) as usize).clamp(1, MODE_BINS);
        let per_bin = 1.0 / MODE_BIN;
        let mut p = p0;
        for left in [true, false] {
            let mut hist = [0.0f32; MODE_BINS];
            let offset = if left { p0.x } else { -p0.y };
            let row = self.points.row(left);
            for ((&x, &y), &ow) in row.xs.iter().zip(row.ys).zip(row.ws) {
                let k = ((y - offset + gate) * per_bin) as usize;
                if let Some(h) = hist.get_mut(k) {
                    *h += ow * x;
                }
            }
            let h = hist.get(..bins).unwrap_or(&[]);
            let mut best = (0usize, 0.0f32);
            for (k, &v) in h.iter().enumerate() {
                // Three bins together, so that a row straddling two bins is
                // not split.
                let sum = v
                    + k.checked_sub(1)
                        .and_then(|j| h.get(j))
                        .copied()
                        .unwrap_or(0.0)
                    + h.get(k + 1).copied().unwrap_or(0.0);
                if sum > best.1 {
                    best = (k, sum);
                }
            }
            if best.1 > 0.0 {
                let shift = (best.0 as f32 + 0.5) * MODE_BIN - gate;
                if left {
                    p.x += shift;
                } else {
                    p.y -= shift;
                }
            }
        }
        p
    }

    /// The robust fit from the prior `p0 = [a_L, a_R, m, q]`; returns the
    /// parameters and the per-side statistics of the final weights.
    fn fit(&self, p0: Vector4<f32>) -> (Vector4<f32>, [SideStats; 2]) {
        let c = &self.config;
        let gate = self.used_gate;
        let ridge = Vector3::new(c.offset_prior, c.offset_prior, c.slope_prior);
        // The points were stored straightened by the prior's bend: the fit's
        // curvature term is the change from it.
        let bend = p0.w;
        let p0 = Vector4::new(p0.x, p0.y, p0.z, 0.0);
        let iterations = c.iterations;
        // Start each row's offset where its points are, so that a row found
        // well away from where it was predicted (after a start, past an
        // alley, missing for a while) is fitted where it is, not pulled from
        // the prediction.
        let mut p = self.residual_modes(p0, gate);
        for it in 0..iterations {
            // The scale shrinks from the gate to the final one: the first
            // passes see the rows as the gate caught them, the last only the
            // points on the fitted curves.
            let t = (it as f32 + 1.0) / iterations as f32;
            let scale = gate + (c.tukey_scale - gate) * t;
            match self.straight_pass(p, p0, &ridge, scale) {
                Some(next) => p = next,
                None => break,
            }
        }
        // The bend the rows were searched along, clamped.
        let total = (p.w + bend).clamp(-c.max_curvature_term, c.max_curvature_term);
        // Statistics with the final scale.
        let scale = c.tukey_scale;
        let mut stats = [SideStats::EMPTY; 2];
        for (st, left) in stats.iter_mut().zip([true, false]) {
            let offset = if left { p.x } else { -p.y };
            let row = self.points.row(left);
            for ((&x, &y), &ow) in row.xs.iter().zip(row.ys).zip(row.ws) {
                let r = y - (offset + p.z * x + p.w * x * x);
                // Only points of stalk-sized objects count for acceptance:
                // the tips of two leaves must not make a row.
                if libm::fabsf(r) >= scale || ow < 0.5 {
                    continue;
                }
                st.points += 1;
                st.sum_w += 1.0;
                st.sum_wr2 += r * r;
                if x < st.x_min {
                    st.x_min = x;
                }
                if x > st.x_max {
                    st.x_max = x;
                }
            }
        }
        p.w = total;
        (p, stats)
    }

    /// The outer neighbour of the row accepted in the fit `p` (searched at
    /// `heading`, radians), beyond the left row if `left` else the right one,
    /// at a spacing the lane filter allows (0.5–1.5 times the nominal width).
    fn neighbour(
        &self,
        scan: &Scan<N>,
        heading: f32,
        p: &Vector4<f32>,
        left: bool,
    ) -> Option<NeighbourRow> {
        let c = &self.config;
        let w = c.nominal_lane_width;
        let search = NeighbourSearch {
            heading,
            bend: self.curvature,
            offset: if left { p.x } else { -p.y },
            slope: p.z,
            outward: if left { 1.0 } else { -1.0 },
            spacing: (0.5 * w, 1.5 * w),
            x_range: (c.box_x_min, c.box_x_max),
            min_points: c.min_points,
            min_length: c.min_line_length,
            max_sd: c.max_residual_sd,
        };
        find_neighbour(scan, &self.table, &search)
    }

    fn judge(&self, st: &SideStats, offset: f32) -> SideVerdict {
        let c = &self.config;
        if st.points < c.min_points {
            SideVerdict::TooFewPoints
        } else if !(st.length() >= c.min_line_length) {
            SideVerdict::TooShort
        } else if !(st.residual_sd() <= c.max_residual_sd) {
            SideVerdict::TooSpread
        } else if !(offset > 0.0 && offset < c.box_half_width) {
            SideVerdict::OutOfRange
        } else {
            SideVerdict::Valid
        }
    }
}

impl<const N: usize> RowFinder<N> for ParallelRowFinder<N> {
    fn find(&mut self, scan: &Scan<N>, heading_prior: f32) -> RowMeasurement {
        let half = 0.5 * self.config.nominal_lane_width;
        let prior = RowState {
            d_left: half,
            d_right: half,
            heading: heading_prior,
        };
        self.find_with_prior(scan, &prior)
    }

    fn find_with_prior(&mut self, scan: &Scan<N>, prior: &RowState) -> RowMeasurement {
        let c = self.config;
        let half = 0.5 * c.nominal_lane_width;
        let plausible = |d: f32| d.is_finite() && d > 0.0 && d < c.box_half_width;
        let heading = if prior.heading.is_finite() {
            wrap(prior.heading)
        } else {
            0.0
        };
        let known = plausible(prior.d_left) && plausible(prior.d_right);
        // A side not measured reports the prior's distance, wherever the
        // rows are searched for.
        let held = if known {
            (prior.d_left, prior.d_right)
        } else {
            (half, half)
        };
        // The rows are searched for around a centred lane of the nominal
        // width: each side's gate, the robust weights and the corridor keep
        // the fit on its row. A lane found by a search from scratch may lie
        // well off it (a robot put down off centre, a lane wider than the
        // nominal one): a row estimated farther from the nominal lane than
        // half a gate is then searched for where it is estimated.
        let around = |d: f32| {
            if self.around_estimate > 0 && known && libm::fabsf(d - half) > 0.5 * c.gate {
                d
            } else {
                half
            }
        };
        let (d_left, d_right) = (around(prior.d_left), around(prior.d_right));
        self.around_estimate = self.around_estimate.saturating_sub(1);
        let geometry_ok = scan.geometry.validate().is_ok();
        if geometry_ok && *self.table.geometry() != scan.geometry {
            self.table.rebuild(scan.geometry);
        }
        // The bend the rows are searched along: the estimator's curvature
        // when it tracks one (y = ±d + κ x² / 2 in the rows' frame), else
        // none.
        self.curvature = self
            .curvature_prior
            .take()
            .filter(|k| k.is_finite())
            .map_or(0.0, |k| {
                (0.5 * k).clamp(-c.max_curvature_term, c.max_curvature_term)
            });
        // Each row is searched for within its own gate, wider the longer the
        // row has been missing (a width gone wrong must not hide it for ever).
        let gates = (self.gate(0), self.gate(1));
        // Intrusions are measured from the rows searched for and handed to
        // the guidance as insets from the estimator's rows, which it narrows
        // by them.
        self.clearance
            .begin(d_left - c.stalk_radius, d_right - c.stalk_radius);
        self.clearance
            .guide_between(held.0 - c.stalk_radius, held.1 - c.stalk_radius);
        // The rows' near faces, where the points are.
        let (d_left, d_right) = (d_left - c.stalk_radius, d_right - c.stalk_radius);
        self.section = false;
        self.since_cut = self.since_cut.saturating_add(1);
        let faces = (d_left, d_right);
        self.old_faces = None;
        let (mut p, mut stats) = self.search(scan, geometry_ok, heading, faces, gates, true);
        self.clearance.finish(scan.stamp);
        if let Some((old, end)) = self.old_faces.take() {
            // The new plot's faces where the old one ends, from this fit.
            let (left, right) = (p.x + p.z * end, p.y - p.z * end);
            let seen = |old: Option<f32>, st: &SideStats, offset: f32| {
                old.filter(|_| self.judge(st, offset) == SideVerdict::Valid)
            };
            let ended = old.0.is_some() && old.1.is_some();
            let old = (seen(old.0, &stats[0], p.x), seen(old.1, &stats[1], p.y));
            // Both old rows seen ending and both rows ahead found: an alley
            // crosses every row, a gap in one plot's rows often does not.
            let starts = ended && old.0.is_some() && old.1.is_some();
            self.alley
                .observe(old, (left, right), scan.stamp, c.alley_hold, starts);
        }
        self.alley_reaches = self.alley.reaches(scan.stamp, c.alley_hold);
        let accepted = |st: &[SideStats; 2], p: &Vector4<f32>, f: &Self| {
            usize::from(f.judge(&st[0], p.x) == SideVerdict::Valid)
                + usize::from(f.judge(&st[1], p.y) == SideVerdict::Valid)
        };
        let first = accepted(&stats, &p, self);
        let mut heading = heading;
        // While tracking with both rows the prediction is good enough; a
        // second search pays only while the rows are being found (a start,
        // a reset, a new section, one row missing).
        let starting = self.scans < REFINE_SCANS;
        let finding = first < 2 || self.section || starting;
        self.scans = self.scans.saturating_add(1);
        if first > 0 && finding && libm::fabsf(libm::atanf(p.z)) > c.refine_heading {
            // The rows lie well off the predicted heading: search again along
            // the rows just found, so that the far points the first gate
            // missed are fitted too.
            let norm = libm::sqrtf(1.0 + p.z * p.z);
            let again = wrap(heading - libm::atanf(p.z));
            let offsets = (p.x / norm, p.y / norm);
            let (p2, stats2) = self.search(scan, geometry_ok, again, offsets, gates, false);
            if accepted(&stats2, &p2, self) >= first {
                (p, stats, heading) = (p2, stats2, again);
            }
        }
        let norm = libm::sqrtf(1.0 + p.z * p.z);
        let fitted_heading = wrap(heading - libm::atanf(p.z));
        let side = |st: &SideStats, offset: f32, verdict: SideVerdict| SideFit {
            points: st.points,
            length: st.length(),
            residual_sd: st.residual_sd(),
            distance: if offset.is_finite() {
                offset / norm + c.stalk_radius
            } else {
                f32::NAN
            },
            heading: fitted_heading,
            verdict,
        };
        let [sl, sr] = stats;
        let (mut vl, mut vr) = (self.judge(&sl, p.x), self.judge(&sr, p.y));
        // A short side beside an accepted one (a leaf hides the rest of its
        // row): the heading comes from both, so its offset is still defined.
        let paired = |v: SideVerdict, st: &SideStats, other: SideVerdict| {
            if v == SideVerdict::TooShort
                && other == SideVerdict::Valid
                && st.length() >= c.min_paired_length
            {
                SideVerdict::Valid
            } else {
                v
            }
        };
        (vl, vr) = (paired(vl, &sl, vr), paired(vr, &sr, vl));
        let mut left = side(&sl, p.x, vl);
        let mut right = side(&sr, p.y, vr);
        let valid_left = vl == SideVerdict::Valid;
        let valid_right = vr == SideVerdict::Valid;
        let any = valid_left || valid_right;
        for (m, valid) in self.misses.iter_mut().zip([valid_left, valid_right]) {
            *m = if valid { 0 } else { m.saturating_add(1) };
        }
        // One row hidden while the lane's width is still the nominal one: the
        // row beyond the one seen gives the width.
        if starting && valid_left != valid_right && geometry_ok {
            let (seen, hidden) = if valid_left {
                (&left, &mut right)
            } else {
                (&right, &mut left)
            };
            if let Some(n) = self.neighbour(scan, heading, &p, valid_left) {
                let d = n.spacing / norm - seen.distance;
                if d > 0.0 && d < c.box_half_width {
                    *hidden = SideFit {
                        points: n.points,
                        length: n.length,
                        residual_sd: n.residual_sd,
                        distance: d,
                        heading: fitted_heading,
                        verdict: SideVerdict::FromNeighbour,
                    };
                }
            }
        }
        let inferred = |fit: &SideFit| fit.verdict == SideVerdict::FromNeighbour;
        let (valid_left, valid_right) = (
            valid_left || inferred(&left),
            valid_right || inferred(&right),
        );
        let pick = |valid: bool, fit: &SideFit, held: f32| {
            if valid && fit.distance.is_finite() {
                fit.distance
            } else {
                held
            }
        };
        RowMeasurement {
            d_left: pick(valid_left, &left, held.0),
            d_right: pick(valid_right, &right, held.1),
            heading: if any && fitted_heading.is_finite() {
                fitted_heading
            } else {
                heading
            },
            valid_left,
            valid_right,
            valid_heading: any,
            left,
            right,
        }
    }

    fn reset(&mut self) {
        self.curvature = 0.0;
        self.misses = [0; 2];
        self.scans = 0;
        self.points.clear();
        self.clearance.reset();
        self.curvature_prior = None;
        self.since_cut = u16::MAX;
        self.section = false;
        self.alley.reset();
        self.old_faces = None;
        self.alley_reaches = None;
        self.around_estimate = 0;
    }

    fn search_around_estimate(&mut self) {
        self.around_estimate = AROUND_ESTIMATE_SCANS;
    }

    fn new_section(&self) -> bool {
        self.section
    }

    fn corridor(&self) -> Option<Corridor> {
        let obstacles = self.clearance.corridor();
        match self.alley_reaches {
            Some(reaches) => bounded(
                obstacles,
                self.clearance.lane(),
                reaches,
                self.config.clearance.min_width,
            ),
            None => obstacles,
        }
    }

    fn predict_curvature(&mut self, curvature: f32) {
        self.curvature_prior = Some(curvature);
    }
}

#[cfg(test)]
mod tests;
