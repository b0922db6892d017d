//! The lane's shape: its centreline (straight stretches and arcs), the
//! lateral offsets of every row along it (with slow width variation), and the
//! gap zones. Everything is a function of the arc length `s` along the
//! centreline, from the lane start (`s = 0`) to its end (`s = length`).

use rand::Rng;
use rand_distr::{Distribution, StandardNormal};

use crate::field_file::{Border, FieldSpec, LanesSide, Side};

/// Spacing of neighbouring rows within a plot of a field planted plot by
/// plot, as a share of the nominal spacing: the reference paper measured
/// lanes of 0.548–1.072 m in fields planted at 0.75 m.
const PLOT_SPACING: core::ops::RangeInclusive<f32> = 0.73..=1.43;
/// Draws of a plot's row offset before it is clamped into [`PLOT_SPACING`].
const PLOT_SPACING_DRAWS: usize = 16;
/// Distance before the lane start that the layout covers, metres.
pub const LEAD_IN: f32 = 3.0;
/// Distance past the lane end that the layout covers, metres.
pub const LEAD_OUT: f32 = 5.0;
/// Step of the centreline table, metres.
pub const TABLE_STEP: f32 = 0.1;

/// Smooth 1-D noise of unit standard deviation: Gaussian values at knots every
/// `period` metres, joined by cubic (Catmull–Rom) interpolation.
#[derive(Clone, Debug)]
pub struct SmoothNoise {
    start: f32,
    period: f32,
    knots: Vec<f32>,
}

impl SmoothNoise {
    /// Noise over `[start, end]` with knots every `period` metres.
    pub fn new(rng: &mut impl Rng, start: f32, end: f32, period: f32) -> Self {
        let n = ((end - start) / period).ceil() as usize + 4;
        // Catmull–Rom through unit-variance knots has ~0.8 of their variance
        // between knots; scale it back up.
        let knots = (0..n)
            .map(|_| {
                let v: f32 = StandardNormal.sample(rng);
                v * 1.12
            })
            .collect();
        SmoothNoise {
            start: start - period,
            period,
            knots,
        }
    }

    /// Value at `s`.
    pub fn at(&self, s: f32) -> f32 {
        let u = ((s - self.start) / self.period).max(0.0);
        let i = (u as usize).min(self.knots.len().saturating_sub(4));
        let t = (u - i as f32).clamp(0.0, 1.0);
        let k = |j: usize| self.knots.get(i + j).copied().unwrap_or(0.0);
        let (p0, p1, p2, p3) = (k(0), k(1), k(2), k(3));
        0.5 * (2.0 * p1
            + (-p0 + p2) * t
            + (2.0 * p0 - 5.0 * p1 + 4.0 * p2 - p3) * t * t
            + (-p0 + 3.0 * p1 - 3.0 * p2 + p3) * t * t * t)
    }
}

/// A point of the centreline.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CentrePoint {
    /// World x, metres.
    pub x: f32,
    /// World y, metres.
    pub y: f32,
    /// Direction of the lane, radians.
    pub theta: f32,
}

/// A stretch of lane where plants are missing on purpose.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct GapZone {
    /// Start, metres along the lane.
    pub start: f32,
    /// End, metres along the lane.
    pub end: f32,
    /// Rows of the robot's lane affected.
    #[serde(serialize_with = "side_name")]
    pub side: Side,
    /// True for the periodic plot alleys (every row), false for planned gaps
    /// (the lane's own rows only).
    pub all_rows: bool,
}

fn side_name<S: serde::Serializer>(side: &Side, s: S) -> Result<S::Ok, S::Error> {
    s.serialize_str(match side {
        Side::Both => "both",
        Side::Left => "left",
        Side::Right => "right",
    })
}

/// One row: its index (negative right of the lane, positive left; ±1 are the
/// lane's own rows) and the smooth wander of its line.
#[derive(Clone, Debug)]
pub struct RowLine {
    /// `-1`/`+1`: the lane's right/left row; `±2, ±3…`: neighbours.
    pub index: i32,
    nominal: f32,
    wander: SmoothNoise,
    wander_sd: f32,
    /// Lateral offset of each planted section (periodic gaps), metres.
    section_offsets: Vec<f32>,
    /// A plant map's row: its offset at every point of the centreline
    /// table, metres (in place of the nominal offset and its wander).
    map_offsets: Option<Vec<f32>>,
}

/// The lane: centreline, rows and gaps.
#[derive(Clone, Debug)]
pub struct Layout {
    /// Lane length, metres.
    pub length: f32,
    /// Lanes side by side (lane `k` lies `k` lanes left of the first,
    /// `-k` to its right).
    pub lanes: u32,
    /// Nominal row spacing, metres.
    pub lane_width: f32,
    /// The lanes, from the rightmost to the leftmost (lane 0 is the first
    /// one driven).
    pub lane_range: (i32, i32),
    /// Where the earliest row of the field begins, metres along the lane
    /// (0 for a generated field; a plant map's other rows may begin before
    /// the first lane's).
    pub begin: f32,
    section_period: f32,
    /// Arc length of the first table point, metres.
    table_start: f32,
    table: Vec<CentrePoint>,
    rows: Vec<RowLine>,
    gaps: Vec<GapZone>,
}

impl Layout {
    /// The layout of `spec`, its random parts drawn from `rng`.
    pub fn new(spec: &FieldSpec, rng: &mut impl Rng) -> Layout {
        let (s0, s1) = if spec.lanes > 1 {
            // The headlands at both ends, and room around them.
            let lead = spec.headland + 2.0;
            (-lead.max(LEAD_IN), spec.length + lead.max(LEAD_OUT))
        } else {
            (-LEAD_IN, spec.length + LEAD_OUT)
        };
        let n = ((s1 - s0) / TABLE_STEP).ceil() as usize + 1;
        let mut table = Vec::with_capacity(n);
        let (mut x, mut y, mut theta) = (0.0f32, 0.0f32, 0.0f32);
        // Start before the lane on the straight line through the origin.
        x += s0;
        let curvature = |s: f32| -> f32 {
            spec.curves
                .iter()
                .find(|c| s >= c.at && s < c.at + c.length)
                .map_or(0.0, |c| 1.0 / c.radius)
        };
        for k in 0..n {
            table.push(CentrePoint { x, y, theta });
            let s = s0 + k as f32 * TABLE_STEP;
            let kappa = curvature(s + 0.5 * TABLE_STEP);
            let dtheta = kappa * TABLE_STEP;
            // Exact arc of constant curvature over the step (chord at the mid angle).
            let chord = if kappa.abs() > 1e-9 {
                2.0 * (0.5 * dtheta).sin() / kappa
            } else {
                TABLE_STEP
            };
            let mid = theta + 0.5 * dtheta;
            x += chord * mid.cos();
            y += chord * mid.sin();
            theta += dtheta;
        }
        let lw = spec.lane_width;
        // The other lanes of a field lie to the left of the first, or to
        // its right.
        let extra_lanes = spec.lanes.max(1) - 1;
        let (left_rows, right_rows) = match spec.lanes_side {
            LanesSide::Left => (spec.rows - spec.rows / 2 + extra_lanes, spec.rows / 2),
            LanesSide::Right => (spec.rows - spec.rows / 2, spec.rows / 2 + extra_lanes),
        };
        let mut rows = Vec::new();
        // Each lane row wanders with sd lane_width_sd/√2, so the width varies with
        // sd lane_width_sd and the lane centre wanders a little too.
        let wander_sd = spec.lane_width_sd / std::f32::consts::SQRT_2;
        let mut indices = Vec::new();
        for k in (1..=right_rows).rev() {
            if k == 1 || spec.border != Border::Right {
                indices.push(-(k as i32));
            }
        }
        for k in 1..=left_rows {
            if k == 1 || spec.border != Border::Left {
                indices.push(k as i32);
            }
        }
        let period = spec.gaps_every.map(|e| (e.section + e.gap, e.offset_sd));
        let mut right_neighbour: Option<Vec<f32>> = None;
        for index in indices {
            let magnitude = index.unsigned_abs() as f32 - 0.5;
            let nominal = index.signum() as f32 * magnitude * lw;
            let wander = SmoothNoise::new(rng, s0, s1, 6.0);
            let section_offsets: Vec<f32> = match period {
                Some((p, sd)) if sd > 0.0 => {
                    let n = (s1 / p).ceil() as usize + 2;
                    let draw = |rng: &mut _| {
                        let v: f32 = StandardNormal.sample(rng);
                        // Clamped at 2 sd: a planter is never that far off.
                        sd * v.clamp(-2.0, 2.0)
                    };
                    (0..n)
                        .map(|k| {
                            let mut offset = draw(rng);
                            // Rows are planted no closer or farther apart than
                            // lanes are measured to be in research fields: a
                            // plot's row is drawn again until it is.
                            if let Some(prev) = right_neighbour.as_ref().and_then(|r| r.get(k)) {
                                for _ in 0..PLOT_SPACING_DRAWS {
                                    let spacing = (lw + offset - prev) / lw;
                                    if PLOT_SPACING.contains(&spacing) {
                                        break;
                                    }
                                    offset = draw(rng);
                                }
                                offset = offset.clamp(
                                    prev + (PLOT_SPACING.start() - 1.0) * lw,
                                    prev + (PLOT_SPACING.end() - 1.0) * lw,
                                );
                            }
                            offset
                        })
                        .collect()
                }
                _ => Vec::new(),
            };
            right_neighbour = Some(section_offsets.clone());
            rows.push(RowLine {
                index,
                nominal,
                wander,
                wander_sd,
                section_offsets,
                map_offsets: None,
            });
        }
        let mut gaps: Vec<GapZone> = spec
            .gaps
            .iter()
            .map(|g| GapZone {
                start: g.at,
                end: g.at + g.length,
                side: g.side,
                all_rows: false,
            })
            .collect();
        if let Some(e) = &spec.gaps_every {
            let mut s = e.section;
            while s < spec.length {
                gaps.push(GapZone {
                    start: s,
                    end: (s + e.gap).min(spec.length),
                    side: Side::Both,
                    all_rows: true,
                });
                s += e.section + e.gap;
            }
        }
        gaps.sort_by(|a, b| a.start.total_cmp(&b.start));
        Layout {
            length: spec.length,
            lanes: spec.lanes.max(1),
            lane_width: lw,
            lane_range: spec.generated_lane_range(),
            begin: 0.0,
            section_period: period.map_or(0.0, |(p, _)| p),
            // The table begins at s0: before the headland of a field of
            // several lanes, farther back than a single lane's lead-in.
            table_start: s0,
            table,
            rows,
            gaps,
        }
    }

    /// The centreline at arc length `s` (clamped to the covered stretch).
    pub fn centre(&self, s: f32) -> CentrePoint {
        let u = ((s - self.table_start) / TABLE_STEP).max(0.0);
        let last = self.table.len() - 1;
        let i = (u as usize).min(last - 1);
        let t = (u - i as f32).min(1.0 + (u - last as f32).max(0.0));
        let (a, b) = (self.table[i], self.table[i + 1]);
        CentrePoint {
            x: a.x + (b.x - a.x) * t,
            y: a.y + (b.y - a.y) * t,
            theta: a.theta + (b.theta - a.theta) * t,
        }
    }

    /// World position of the point `offset` metres left of the centreline at `s`.
    pub fn point(&self, s: f32, offset: f32) -> (f32, f32) {
        let c = self.centre(s);
        (c.x - offset * c.theta.sin(), c.y + offset * c.theta.cos())
    }

    /// Arc length and lateral offset (left positive) of the world point
    /// `(x, y)`, searching near `hint`.
    pub fn project(&self, x: f32, y: f32, hint: f32) -> (f32, f32) {
        let mut s = hint;
        for _ in 0..4 {
            let c = self.centre(s);
            let (dx, dy) = (x - c.x, y - c.y);
            let along = dx * c.theta.cos() + dy * c.theta.sin();
            s += along;
            if along.abs() < 1e-4 {
                break;
            }
        }
        let c = self.centre(s);
        let lateral = -(x - c.x) * c.theta.sin() + (y - c.y) * c.theta.cos();
        (s, lateral)
    }

    /// The rows, right to left.
    pub fn rows(&self) -> &[RowLine] {
        &self.rows
    }

    /// Lateral offset of `row` from the centreline at `s`, metres.
    pub fn row_offset(&self, row: &RowLine, s: f32) -> f32 {
        if let Some(table) = &row.map_offsets {
            return self.table_value(table, s);
        }
        let section = if self.section_period > 0.0 {
            let k = (s.max(0.0) / self.section_period) as usize;
            row.section_offsets.get(k).copied().unwrap_or(0.0)
        } else {
            0.0
        };
        row.nominal + row.wander_sd * row.wander.at(s) + section
    }

    /// `table` (one value per centreline table point) at `s`, linearly
    /// interpolated, held beyond its ends.
    fn table_value(&self, table: &[f32], s: f32) -> f32 {
        let u = ((s - self.table_start) / TABLE_STEP).max(0.0);
        let i = u as usize;
        let t = (u - i as f32).clamp(0.0, 1.0);
        match (table.get(i), table.get(i + 1)) {
            (Some(a), Some(b)) => a + (b - a) * t,
            (Some(a), None) => *a,
            _ => table.last().copied().unwrap_or(0.0),
        }
    }

    /// A layout of a plant map: its centreline table from `table_start`
    /// (arc length of the first point, metres), its rows' offsets
    /// (`(index, offsets)`, right to left, one offset per table point) and
    /// the holes in its rows.
    pub(crate) fn from_map(parts: MapLayoutParts) -> Layout {
        let rows = parts
            .rows
            .into_iter()
            .map(|(index, offsets)| {
                let nominal = offsets.iter().sum::<f32>() / offsets.len().max(1) as f32;
                RowLine {
                    index,
                    nominal,
                    wander: SmoothNoise {
                        start: 0.0,
                        period: 1.0,
                        knots: Vec::new(),
                    },
                    wander_sd: 0.0,
                    section_offsets: Vec::new(),
                    map_offsets: Some(offsets),
                }
            })
            .collect();
        Layout {
            length: parts.length,
            lanes: u32::try_from(parts.lane_range.1 - parts.lane_range.0 + 1).unwrap_or(1),
            lane_width: parts.lane_width,
            lane_range: parts.lane_range,
            begin: parts.begin,
            section_period: 0.0,
            table_start: parts.table_start,
            table: parts.table,
            rows,
            gaps: parts.gaps,
        }
    }

    /// The centreline table: points every [`TABLE_STEP`] from
    /// [`Layout::table_start`].
    pub fn table(&self) -> &[CentrePoint] {
        &self.table
    }

    /// Arc length of the centreline table's first point, metres.
    pub fn table_start(&self) -> f32 {
        self.table_start
    }

    /// Offsets of the lane's left and right rows at `s`, metres (left positive).
    pub fn lane_rows(&self, s: f32) -> (f32, f32) {
        let mut left = 0.5 * self.lane_width;
        let mut right = -0.5 * self.lane_width;
        for r in &self.rows {
            match r.index {
                1 => left = self.row_offset(r, s),
                -1 => right = self.row_offset(r, s),
                _ => {}
            }
        }
        (left, right)
    }

    /// The row with index `index`, if modelled.
    pub fn row(&self, index: i32) -> Option<&RowLine> {
        self.rows.iter().find(|r| r.index == index)
    }

    /// Indices of the right and left rows of lane `lane` (0: the first
    /// lane, whose rows are −1 and +1; lanes to its right are negative).
    pub fn lane_row_indices(lane: i32) -> (i32, i32) {
        match lane {
            0 => (-1, 1),
            k if k > 0 => (k, k + 1),
            k => (k - 1, k),
        }
    }

    /// Offsets of the left and right rows of lane `lane` at `s`, metres
    /// (left of the first lane's centreline positive).
    pub fn lane_rows_of(&self, lane: i32, s: f32) -> (f32, f32) {
        let (ri, li) = Self::lane_row_indices(lane);
        let lw = self.lane_width;
        let centre = lane as f32 * lw;
        let left = self
            .row(li)
            .map_or(centre + 0.5 * lw, |r| self.row_offset(r, s));
        let right = self
            .row(ri)
            .map_or(centre - 0.5 * lw, |r| self.row_offset(r, s));
        (left, right)
    }

    /// The gap zones, ordered by start.
    pub fn gaps(&self) -> &[GapZone] {
        &self.gaps
    }

    /// True if `row` has no plants at `s`. In a field of several lanes a
    /// planned gap on both sides runs across every row.
    pub fn in_gap(&self, row: &RowLine, s: f32) -> bool {
        let every_row = self.lanes > 1;
        self.gaps.iter().any(|g| {
            s >= g.start
                && s < g.end
                && (g.all_rows
                    || (every_row && g.side == Side::Both)
                    || matches!(
                        (g.side, row.index),
                        (Side::Both, 1 | -1) | (Side::Left, 1) | (Side::Right, -1)
                    ))
        })
    }

    /// True if `s` lies inside a gap or within `after` metres past its end.
    pub fn near_gap(&self, s: f32, after: f32) -> bool {
        self.gaps.iter().any(|g| s >= g.start && s < g.end + after)
    }

    /// Centreline points every `step` metres from the lane start to its end.
    pub fn centreline(&self, step: f32) -> Vec<(f32, f32)> {
        let n = (self.length / step).ceil() as usize;
        (0..=n)
            .map(|k| {
                let c = self.centre((k as f32 * step).min(self.length));
                (c.x, c.y)
            })
            .collect()
    }
}

/// What a plant map's layout is made of (see [`Layout::from_map`]).
pub(crate) struct MapLayoutParts {
    pub(crate) length: f32,
    pub(crate) lane_width: f32,
    pub(crate) lane_range: (i32, i32),
    pub(crate) begin: f32,
    pub(crate) table_start: f32,
    pub(crate) table: Vec<CentrePoint>,
    pub(crate) rows: Vec<(i32, Vec<f32>)>,
    pub(crate) gaps: Vec<GapZone>,
}

/// World points to lane coordinates (distance along the lane, lateral offset
/// from the centreline, metres), robust to poor hints on curves: where the
/// projection from the hint does not converge, it restarts from the nearest
/// centreline sample of a 1 m grid. For pictures of a run (a straightened
/// top-down view).
pub struct Straightener<'a> {
    layout: &'a Layout,
    /// Centreline samples every metre: (s, x, y).
    coarse: Vec<(f32, f32, f32)>,
}

impl<'a> Straightener<'a> {
    /// A straightener for `layout`.
    pub fn new(layout: &'a Layout) -> Self {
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

    /// `(s, d)` of the world point `(x, y)` (metres); `hint` is a nearby `s`,
    /// updated to the result when it is finite.
    pub fn at(&self, x: f32, y: f32, hint: &mut f32) -> (f32, f32) {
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::field_file::Curve;
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;

    /// `rows` rows of even spacing planted in 5 m plots with 0.5 m gaps
    /// between them, each plot shifted sideways by a normal draw of
    /// `offset_sd`, metres.
    fn plots(rows: u32, offset_sd: f32) -> FieldSpec {
        FieldSpec {
            rows,
            lane_width_sd: 0.0,
            gaps_every: Some(crate::field_file::GapsEvery {
                section: 5.0,
                gap: 0.5,
                offset_sd,
                ..Default::default()
            }),
            ..Default::default()
        }
    }

    /// A lane of `length` with one curve.
    fn curved(length: f32, at: f32, arc: f32, radius: f32) -> FieldSpec {
        FieldSpec {
            length,
            curves: vec![Curve {
                at,
                length: arc,
                radius,
            }],
            ..FieldSpec::default()
        }
    }

    #[test]
    fn a_field_of_lanes_has_its_lane_start_at_the_origin() {
        // The headland's lead (5 m) is longer than a lane's lead-in: the
        // centreline's arc length must still be measured from the origin,
        // and a curve must begin where its `at` says.
        for headland in [1.5, 3.0, 5.0] {
            let spec = FieldSpec {
                lanes: 3,
                headland,
                ..curved(30.0, 10.0, 5.0, 20.0)
            };
            let layout = Layout::new(&spec, &mut ChaCha8Rng::seed_from_u64(1));
            let c = layout.centre(0.0);
            assert!(c.x.abs() < 1e-3 && c.y.abs() < 1e-3, "{headland}: {c:?}");
            let before = layout.centre(9.9);
            assert!(
                (before.x - 9.9).abs() < 1e-3 && before.theta == 0.0,
                "{before:?}"
            );
            let after = layout.centre(15.0);
            assert!((after.theta - 0.25).abs() < 1e-3, "{after:?}");
        }
    }

    #[test]
    fn a_quarter_circle_ends_where_geometry_says() {
        let spec = FieldSpec {
            length: 40.0,
            curves: vec![Curve {
                at: 10.0,
                length: std::f32::consts::FRAC_PI_2 * 8.0,
                radius: 8.0,
            }],
            ..Default::default()
        };
        let l = Layout::new(&spec, &mut ChaCha8Rng::seed_from_u64(1));
        let end = l.centre(10.0 + std::f32::consts::FRAC_PI_2 * 8.0);
        assert!(
            (end.x - 18.0).abs() < 0.01 && (end.y - 8.0).abs() < 0.01,
            "{end:?}"
        );
        assert!((end.theta - std::f32::consts::FRAC_PI_2).abs() < 1e-3);
        // Projection inverts point().
        let (x, y) = l.point(14.0, 0.3);
        let (s, d) = l.project(x, y, 13.0);
        assert!((s - 14.0).abs() < 0.01 && (d - 0.3).abs() < 0.01, "{s} {d}");
    }

    #[test]
    fn plots_planted_one_at_a_time_keep_their_rows_a_lane_apart() {
        // Shifts as large as validation allows: unconstrained, neighbouring
        // rows would often come closer than the robot is wide.
        let spec = plots(6, 0.19);
        let lw = spec.lane_width;
        let (mut narrowest, mut widest) = (f32::INFINITY, 0.0f32);
        let mut shifts = 0;
        for seed in 0..20 {
            let l = Layout::new(&spec, &mut ChaCha8Rng::seed_from_u64(seed));
            for k in 0..20 {
                let s = 5.5 * k as f32 + 2.0;
                let offsets: Vec<f32> = l.rows().iter().map(|r| l.row_offset(r, s)).collect();
                for pair in offsets.windows(2) {
                    let spacing = pair[1] - pair[0];
                    narrowest = narrowest.min(spacing);
                    widest = widest.max(spacing);
                    if (spacing - lw).abs() > 0.1 {
                        shifts += 1;
                    }
                }
            }
        }
        assert!(narrowest >= 0.73 * lw - 1e-4, "{narrowest}");
        assert!(widest <= 1.43 * lw + 1e-4, "{widest}");
        // The plots still shift: many spacings are off by more than 10 cm.
        assert!(shifts > 300, "{shifts}");
    }

    #[test]
    fn rows_and_gaps() {
        let spec = plots(4, 0.0);
        let l = Layout::new(&spec, &mut ChaCha8Rng::seed_from_u64(1));
        let idx: Vec<i32> = l.rows().iter().map(|r| r.index).collect();
        assert_eq!(idx, [-2, -1, 1, 2]);
        assert_eq!(l.lane_rows(3.0), (0.38, -0.38));
        assert!(l.near_gap(5.2, 2.0) && l.near_gap(7.4, 2.0) && !l.near_gap(8.1, 2.0));
        let spec = FieldSpec {
            rows: 3,
            border: Border::Left,
            ..spec
        };
        let l = Layout::new(&spec, &mut ChaCha8Rng::seed_from_u64(1));
        let idx: Vec<i32> = l.rows().iter().map(|r| r.index).collect();
        assert_eq!(idx, [-1, 1]);
    }

    #[test]
    fn straightening_a_curve_recovers_distance_and_offset_even_from_a_bad_hint() {
        let spec = curved(60.0, 20.0, 20.0, 8.0);
        let layout = Layout::new(&spec, &mut ChaCha8Rng::seed_from_u64(3));
        let st = Straightener::new(&layout);
        for (s, d) in [(5.0, 0.3), (30.0, -0.38), (35.0, 0.2), (55.0, -0.1)] {
            let (x, y) = layout.point(s, d);
            // A hint 25 m away: the projection from it alone does not converge.
            let mut hint = if s > 30.0 { 0.0 } else { 55.0 };
            let (s2, d2) = st.at(x, y, &mut hint);
            assert!(
                (s2 - s).abs() < 0.02 && (d2 - d).abs() < 0.02,
                "{s} {d}: {s2} {d2}"
            );
            assert_eq!(hint, s2);
        }
    }
}
