//! The sweep of a whole scan ([`Scene::cast_fan`]): the coarse index of
//! the objects near the sensor, each object's angular interval turned into
//! the beams it can meet, and the per-beam tests.

use super::{bin, Scene};
use crate::geometry::{Circle, Segment};

/// Cell size of the sweep's coarse index, metres.
const SWEEP_CELL: f32 = 1.0;

/// Widening of every angular interval, radians: ten times the error of
/// [`atan2_approx`] plus the rounding of beam directions and indices.
pub(super) const ANGLE_MARGIN: f32 = 2e-4;

/// Extra squared radius a circle is widened by, relative to `1 + d²`: the
/// rounding of `b² - c` in [`Circle::ray_hit`] at distance `d` is a few
/// `f32::EPSILON · d²` (about `1.2e-7 · d²`), so a ray passing just outside
/// the circle may be counted as a hit; this covers such rays many times over.
const CIRCLE_SLACK: f32 = 1e-5;

/// Perpendicular slack for segments, metres: the rounding of the crossing
/// point of [`Segment::ray_hit`] (a few `f32::EPSILON` times the distance),
/// many times over.
const SEGMENT_SLACK: f32 = 1e-4;

/// How far an object's reference point may lie outside its sweep cell by
/// the rounding of binning, metres (many times over).
const BIN_SLACK: f32 = 0.01;

/// `atan2(y, x)` within 1.1e-5 rad (Hastings' odd polynomial on [0, 1]).
#[inline]
pub(super) fn atan2_approx(y: f32, x: f32) -> f32 {
    use core::f32::consts::{FRAC_PI_2, PI};
    let (ax, ay) = (x.abs(), y.abs());
    let (lo, hi) = if ax > ay { (ay, ax) } else { (ax, ay) };
    if hi == 0.0 {
        return 0.0;
    }
    let a = lo / hi;
    let s = a * a;
    let mut r =
        ((((0.020_835_1 * s - 0.085_133) * s + 0.180_141) * s - 0.330_299_5) * s + 0.999_866) * a;
    if ay > ax {
        r = FRAC_PI_2 - r;
    }
    if x < 0.0 {
        r = PI - r;
    }
    if y < 0.0 {
        -r
    } else {
        r
    }
}

/// [`atan2_approx`] without branches (each case a select), so that a loop
/// of them runs in vector lanes; the same value, bit for bit.
#[inline(always)]
fn atan2_lanes(y: f32, x: f32) -> f32 {
    use core::f32::consts::{FRAC_PI_2, PI};
    let (ax, ay) = (x.abs(), y.abs());
    let steep = ay > ax;
    let (lo, hi) = if steep { (ax, ay) } else { (ay, ax) };
    let a = lo / hi;
    let s = a * a;
    let r =
        ((((0.020_835_1 * s - 0.085_133) * s + 0.180_141) * s - 0.330_299_5) * s + 0.999_866) * a;
    let r = if steep { FRAC_PI_2 - r } else { r };
    let r = if x < 0.0 { PI - r } else { r };
    let r = if y < 0.0 { -r } else { r };
    if hi == 0.0 {
        0.0
    } else {
        r
    }
}

/// `a` wrapped into `[-π, π]` (up to rounding; callers widen intervals).
#[inline]
fn wrap_angle(a: f32) -> f32 {
    use core::f32::consts::{PI, TAU};
    if (-PI..=PI).contains(&a) {
        a
    } else {
        a - TAU * (a / TAU).round()
    }
}

/// Beams a sweep tests at once. A fixed width lets the compiler turn the
/// test into vector instructions without a loop whose exit depends on the
/// object. Four, one SSE vector: in a production scan five circles in six
/// cover at most four beams (counting the one below their interval), and a
/// wider block tests beams that no object needs.
const BLOCK: usize = 4;

/// Circles a sweep finds the beams of before testing any of them.
pub(super) const SPAN_CHUNK: usize = 64;

/// Lowers `out[i]` to `hit(dx[i], dy[i])` (infinity for a miss) where that
/// is nearer, for the beams `i0..=i1` and possibly some of their neighbours
/// (whole blocks of [`BLOCK`] beams; testing a beam more than it needs
/// changes nothing, as `out` keeps the nearest hit).
#[inline(always)]
fn test_beams(
    dx: &[f32],
    dy: &[f32],
    out: &mut [f32],
    (i0, i1): (usize, usize),
    hit: impl Fn(f32, f32) -> f32,
) {
    let n = out.len().min(dx.len()).min(dy.len());
    let mut s = i0;
    while s <= i1 {
        // The last block ends at the fan's last beam.
        let b = s.min(n.saturating_sub(BLOCK));
        let block = (
            <&[f32; BLOCK]>::try_from(&dx[b..(b + BLOCK).min(n)]),
            <&[f32; BLOCK]>::try_from(&dy[b..(b + BLOCK).min(n)]),
            <&mut [f32; BLOCK]>::try_from(&mut out[b..(b + BLOCK).min(n)]),
        );
        if let (Ok(dx), Ok(dy), Ok(out)) = block {
            for k in 0..BLOCK {
                let t = hit(dx[k], dy[k]);
                out[k] = if t < out[k] { t } else { out[k] };
            }
        } else {
            // A fan narrower than a block: beam by beam.
            let beams = dx[i0..=i1].iter().zip(&dy[i0..=i1]);
            for ((&dx, &dy), o) in beams.zip(&mut out[i0..=i1]) {
                let t = hit(dx, dy);
                *o = if t < *o { t } else { *o };
            }
            return;
        }
        s += BLOCK;
    }
}

/// True if each of the beams `i0..=i1` already hit something nearer than
/// `beyond` metres, so that nothing at `beyond` or farther can change them.
#[inline(always)]
fn hidden(out: &[f32], i0: usize, i1: usize, beyond: f32) -> bool {
    out[i0..=i1].iter().all(|&o| o < beyond)
}

/// A fan of beams from one origin, as a scanning LiDAR casts them: beam `i`
/// points along the unit vector `(dx[i], dy[i])`, which must be the direction
/// `yaw + angle_min + i · increment` to within 1e-5 rad.
#[derive(Clone, Copy, Debug)]
pub struct Fan<'a> {
    /// Origin, world x, metres.
    pub ox: f32,
    /// Origin, world y, metres.
    pub oy: f32,
    /// Heading the beam angles are relative to, radians.
    pub yaw: f32,
    /// Angle of beam 0 relative to `yaw`, radians.
    pub angle_min: f32,
    /// Angle between neighbouring beams, radians (> 0).
    pub increment: f32,
    /// Unit direction, x, per beam.
    pub dx: &'a [f32],
    /// Unit direction, y, per beam.
    pub dy: &'a [f32],
}

impl Fan<'_> {
    /// Number of beams.
    pub fn len(&self) -> usize {
        self.dx.len().min(self.dy.len())
    }

    /// True without beams.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Beams `0..=last` whose directions lie in `[lo, hi]` (radians relative
    /// to `yaw`, `lo <= hi`, within 2π of `[-π, π]`), as at most two index
    /// ranges. `per_beam` is `1 / increment` (beams per radian; its rounding
    /// moves a beam position by under 1e-3 beams, far inside the margins the
    /// callers widen their intervals by).
    #[inline(always)]
    pub(super) fn beams(
        &self,
        lo: f32,
        hi: f32,
        (last, per_beam): (f32, f32),
        mut f: impl FnMut(usize, usize),
    ) {
        use core::f32::consts::{PI, TAU};
        // The interval and its turns either way where they reach the fan,
        // tried in one place so that `f` is inlined once.
        let mut turns = [(lo, hi); 3];
        let mut k = 1;
        if lo < -PI {
            turns[1] = (lo + TAU, hi + TAU);
            k = 2;
        }
        if hi > PI {
            turns[k] = (lo - TAU, hi - TAU);
            k += 1;
        }
        for &(lo, hi) in turns.iter().take(k) {
            self.range(lo, hi, (last, per_beam), &mut f);
        }
    }

    /// The beams `0..=last` whose directions lie in `[lo, hi]`, and the beam
    /// at the floor of the interval's start (the one just below it unless the
    /// start falls on a beam), whenever the interval reaches the fan: a
    /// superset, which is all a nearest-hit test needs.
    #[inline(always)]
    fn range(&self, lo: f32, hi: f32, ends: (f32, f32), f: &mut impl FnMut(usize, usize)) {
        let (i0, i1, any) = self.span(lo, hi, ends);
        if any {
            f(i0 as usize, i1 as usize);
        }
    }

    /// [`Fan::range`]'s beams `i0..=i1` for `[lo, hi]`, and whether the
    /// interval reaches the fan (if not, `i0` and `i1` mean nothing), without
    /// a branch.
    #[inline(always)]
    fn span(&self, lo: f32, hi: f32, (last, per_beam): (f32, f32)) -> (u32, u32, bool) {
        // Beam positions, clamped to the fan (a NaN bound is dropped by
        // `max`/`min`, so it gives the whole fan: slow, in bounds). A product,
        // not a quotient: a division per object is slow.
        let a = ((lo - self.angle_min) * per_beam).max(0.0);
        let b = ((hi - self.angle_min) * per_beam).min(last);
        // Truncation is floor for non-negative values (no libm call). Both
        // lie in `[0, n - 1]` when `a <= b` (a sweep has at most 2^24 beams),
        // so the conversions are exact; else
        // they saturate. From the floor of `a`, not its ceiling: a small
        // object's interval often holds no beam, and whether it does is a
        // branch the CPU guesses wrong half the time, dearer than testing
        // one beam more (which changes nothing: a beam keeps its nearest hit).
        (a as u32, b as u32, a <= b)
    }
}

/// The sensor's frame for a sweep: directions relative to the fan's `yaw`,
/// and the wedge behind the sensor that no beam enters.
struct View {
    /// `cos yaw`, `sin yaw`.
    cos: f32,
    sin: f32,
    /// The blind wedge, if it is convex (narrowed by [`ANGLE_MARGIN`]), as
    /// the inward unit normals of its two sides in the world frame: a point
    /// `p` (world offset from the sensor) is inside by more than `m` when
    /// `p · n > m` for both. Zero without a convex wedge: nothing is inside.
    blind: [f32; 4],
}

impl View {
    fn new(fan: &Fan<'_>, n: usize) -> View {
        use core::f32::consts::{FRAC_PI_2, PI};
        let first = fan.angle_min;
        let last = fan.angle_min + (n as f32 - 1.0) * fan.increment;
        let half = PI - 0.5 * (last - first) - 2.0 * ANGLE_MARGIN;
        let (cos, sin) = (fan.yaw.cos(), fan.yaw.sin());
        let mut blind = [0.0; 4];
        if half > 0.0 && half < FRAC_PI_2 {
            // The wedge's axis in the world and the unit vector across it.
            let axis = fan.yaw + 0.5 * (first + last) + PI;
            let (uy, ux) = axis.sin_cos();
            let (vx, vy) = (-uy, ux);
            let (s, c) = half.sin_cos();
            blind = [
                s * ux - c * vx,
                s * uy - c * vy,
                s * ux + c * vx,
                s * uy + c * vy,
            ];
        }
        View { cos, sin, blind }
    }

    /// `(px, py)` (world offsets from the sensor) in the fan's frame.
    #[inline]
    fn rel(&self, px: f32, py: f32) -> (f32, f32) {
        (
            px * self.cos + py * self.sin,
            -px * self.sin + py * self.cos,
        )
    }

    /// True if the disc of radius `margin` at `(px, py)` (world offsets from
    /// the sensor) lies inside the blind wedge.
    #[inline]
    fn blind(&self, px: f32, py: f32, margin: f32) -> bool {
        let [ax, ay, bx, by] = self.blind;
        let m = margin + 1e-5;
        px * ax + py * ay > m && px * bx + py * by > m
    }
}

/// Objects binned once each (circles by their centre, segments by their
/// midpoint) into coarse cells, for gathering what a sweep can hit.
#[derive(Clone, Debug, Default)]
pub(super) struct SweepIndex {
    x0: f32,
    y0: f32,
    inv_cell: f32,
    nx: usize,
    ny: usize,
    circle_start: Vec<u32>,
    circles: Vec<Circle>,
    /// The circles' centres and radii again, each in an array of its own
    /// (in `circles`' order), for the first pass of a sweep to work on
    /// several circles at once.
    circle_x: Vec<f32>,
    circle_y: Vec<f32>,
    circle_r: Vec<f32>,
    segment_start: Vec<u32>,
    segments: Vec<Segment>,
    /// Farthest any point of a circle lies from its centre, metres.
    circle_reach: f32,
    /// Farthest any point of a segment lies from its midpoint, metres.
    segment_reach: f32,
}

impl SweepIndex {
    pub(super) fn new(
        circles: &[Circle],
        segments: &[Segment],
        x0: f32,
        y0: f32,
        w: f32,
        h: f32,
    ) -> Self {
        let mut cell = SWEEP_CELL;
        while (w / cell).ceil() * (h / cell).ceil() > 4.0e6 {
            cell *= 1.5;
        }
        let nx = ((w / cell).ceil() as usize).max(1);
        let ny = ((h / cell).ceil() as usize).max(1);
        let mut index = SweepIndex {
            x0,
            y0,
            inv_cell: 1.0 / cell,
            nx,
            ny,
            ..Default::default()
        };
        let cells: Vec<usize> = circles.iter().map(|c| index.cell_of(c.x, c.y)).collect();
        (index.circle_start, index.circles) = bin(circles, &cells, nx * ny);
        index.circle_x = index.circles.iter().map(|c| c.x).collect();
        index.circle_y = index.circles.iter().map(|c| c.y).collect();
        index.circle_r = index.circles.iter().map(|c| c.r).collect();
        let cells: Vec<usize> = segments
            .iter()
            .map(|s| index.cell_of(0.5 * (s.ax + s.bx), 0.5 * (s.ay + s.by)))
            .collect();
        (index.segment_start, index.segments) = bin(segments, &cells, nx * ny);
        // Slightly widened: the midpoint and half-length are rounded.
        index.circle_reach = circles.iter().fold(0.0f32, |m, c| m.max(c.r)) * 1.001 + 1e-4;
        index.segment_reach =
            segments.iter().fold(0.0f32, |m, s| m.max(0.5 * s.length())) * 1.001 + 1e-4;
        index
    }

    fn cell_of(&self, x: f32, y: f32) -> usize {
        let (i, j) = self.coords(x, y);
        j * self.nx + i
    }

    fn coords(&self, x: f32, y: f32) -> (usize, usize) {
        let i = (((x - self.x0) * self.inv_cell).floor().max(0.0) as usize).min(self.nx - 1);
        let j = (((y - self.y0) * self.inv_cell).floor().max(0.0) as usize).min(self.ny - 1);
        (i, j)
    }

    /// Calls `f` with the index range in `items` of the objects (by
    /// `start`, never empty) of every cell whose
    /// reference points may lie within `radius` of `(x, y)`, nearer cells
    /// first: rows of cells from the one holding `(x, y)` outwards, and in
    /// each row the cells from its column outwards. (The order does not
    /// change a sweep's result, a minimum per beam; visiting near objects
    /// first lets a sweep skip the far ones they hide.) The columns
    /// `skip(j)` (a half-open range) of row `j` are left out.
    #[allow(clippy::too_many_arguments)]
    fn around<'a, T>(
        &self,
        start: &'a [u32],
        items: &'a [T],
        x: f32,
        y: f32,
        radius: f32,
        skip: impl Fn(usize) -> (usize, usize),
        mut f: impl FnMut(usize, usize),
    ) {
        let (i0, j0) = self.coords(x - radius, y - radius);
        let (i1, j1) = self.coords(x + radius, y + radius);
        let (ic, jc) = self.coords(x, y);
        let (ic, jc) = (ic.clamp(i0, i1), jc.clamp(j0, j1));
        let mut row = |j: usize| {
            // Cells `ic..=i1`, then `ic - 1` down to `i0`, but `sa..sb`.
            let base = j * self.nx;
            let (sa, sb) = skip(j);
            let mut cells = |a: usize, b: usize| {
                // Cells `a..b`, in one slice.
                if a < b {
                    let a = start[base + a] as usize;
                    let b = start[base + b] as usize;
                    if a < b && b <= items.len() {
                        f(a, b);
                    }
                }
            };
            if sa < sb {
                cells(ic, sa.clamp(ic, i1 + 1));
                cells(sb.clamp(ic, i1 + 1), i1 + 1);
            } else {
                cells(ic, i1 + 1);
            }
            for i in (i0..ic).rev() {
                if !(sa..sb).contains(&i) {
                    cells(i, i + 1);
                }
            }
        };
        row(jc);
        for k in 1..=(j1 - j0) {
            if jc + k <= j1 {
                row(jc + k);
            }
            if jc >= j0 + k {
                row(jc - k);
            }
        }
    }

    /// The columns of row `j` whose cells lie inside the blind wedge of
    /// `view` (sensor at `(ox, oy)`) by more than `margin` metres beyond the
    /// cell's edges, as a half-open range (empty if none).
    #[inline]
    fn blind_columns(
        &self,
        view: &View,
        ox: f32,
        oy: f32,
        margin: f32,
        j: usize,
    ) -> (usize, usize) {
        let cell = 1.0 / self.inv_cell;
        // The row's extent across, relative to the sensor.
        let yl = self.y0 + j as f32 * cell - oy;
        let yh = yl + cell;
        // Every point of a cell `[xl, xl + cell]` of the row has `p · n > m`
        // when `xl` lies in `(lo, hi)`.
        let (mut lo, mut hi) = (f32::NEG_INFINITY, f32::INFINITY);
        let [ax, ay, bx, by] = view.blind;
        for (nx, ny) in [(ax, ay), (bx, by)] {
            let need = margin - (yl * ny).min(yh * ny);
            if nx > 0.0 {
                lo = lo.max(need / nx);
            } else if nx < 0.0 {
                hi = hi.min(need / nx - cell);
            } else if need >= 0.0 {
                return (0, 0);
            }
        }
        // Column indices, rounded inwards by a hundredth of a cell.
        let a = ((lo + ox - self.x0) * self.inv_cell + 0.01).ceil();
        let b = ((hi + ox - self.x0) * self.inv_cell - 0.01).floor() + 1.0;
        if a < b && a < self.nx as f32 && b > 0.0 {
            // In range and not NaN: the conversions are exact or saturate.
            (a.max(0.0) as usize, b.min(self.nx as f32) as usize)
        } else {
            (0, 0)
        }
    }
}

impl Scene {
    /// Casts every beam of `fan` at once (a sweep; see the module notes):
    /// `out[i]` becomes the distance along beam `i` to the nearest object if
    /// one lies within `max_range` metres, else infinity. Each distance is
    /// bit for bit the nearest of the same intersections [`Scene::cast`]
    /// computes. Beams beyond `out.len()` are not cast.
    pub fn cast_fan(&self, fan: &Fan<'_>, max_range: f32, out: &mut [f32]) {
        let n = fan.len().min(out.len());
        let out = &mut out[..n];
        out.fill(f32::INFINITY);
        if n == 0 {
            return;
        }
        if !(fan.increment > 0.0
            && fan.increment.is_finite()
            && (1.0 / fan.increment).is_finite()
            && max_range.is_finite()
            && n <= 1 << 24
            // The object intervals are mapped with one turn either way, so
            // every beam must lie within half a turn of `yaw`.
            && fan.angle_min >= -core::f32::consts::PI
            && fan.angle_min + fan.increment * (n - 1) as f32 <= core::f32::consts::PI)
        {
            // Not a fan the intervals can be mapped onto: beam by beam.
            for (i, o) in out.iter_mut().enumerate() {
                *o = self
                    .cast(fan.ox, fan.oy, fan.dx[i], fan.dy[i], max_range)
                    .unwrap_or(f32::INFINITY);
            }
            return;
        }
        let (ox, oy) = (fan.ox, fan.oy);
        let (dxs, dys) = (&fan.dx[..n], &fan.dy[..n]);
        let view = View::new(fan, n);
        // The last beam's index, and beams per radian.
        let fan_ends = (n as f32 - 1.0, 1.0 / fan.increment);
        let sweep = &self.sweep;
        // Cells wholly in the blind wedge are skipped: each object there would
        // be found blind by its own test below. The margins are those tests'
        // widest (the circles' widened radius at their farthest in range, the
        // segments' reach and slack), plus the rounding of binning.
        let far = max_range + sweep.circle_reach + 1e-3;
        let circle_margin =
            (sweep.circle_reach * sweep.circle_reach + CIRCLE_SLACK * (1.0 + far * far)).sqrt()
                + 1e-5
                + BIN_SLACK;
        let segment_margin = sweep.segment_reach + SEGMENT_SLACK + 1e-5 + BIN_SLACK;
        // Per run of cells, each circle's beams (index in its chunk, first
        // beam, last beam), filled by the first pass below.
        let mut spans = [(0u32, 0u32, 0u32); SPAN_CHUNK];
        let test_circle = move |c: &Circle, i0: usize, i1: usize, out: &mut [f32]| {
            // `Circle::ray_hit`, its per-object terms hoisted, without branches.
            let (px, py) = (ox - c.x, oy - c.y);
            let cc = px * px + py * py - c.r * c.r;
            test_beams(dxs, dys, out, (i0, i1), |dx, dy| {
                let b = px * dx + py * dy;
                let disc = b * b - cc;
                let s = disc.sqrt();
                let (t0, t1) = (-b - s, -b + s);
                let t = if t0 >= 0.0 {
                    t0
                } else if t1 >= 0.0 {
                    t1
                } else {
                    f32::INFINITY
                };
                if (cc > 0.0 && b > 0.0) || disc < 0.0 {
                    f32::INFINITY
                } else {
                    t
                }
            });
        };
        // A circle's beams and tests, with every case the sweep's first pass
        // leaves to it.
        let one_circle = |c: &Circle, out: &mut [f32]| {
            let (px, py) = (c.x - ox, c.y - oy);
            let d2 = px * px + py * py;
            let reach = max_range + c.r + 1e-3;
            if d2 > reach * reach {
                return;
            }
            // Rays within the widened radius may be counted as hits.
            let e2 = c.r * c.r + CIRCLE_SLACK * (1.0 + d2);
            if d2 <= e2 {
                test_circle(c, 0, n - 1, out);
                return;
            }
            let r_wide = e2.sqrt();
            if view.blind(px, py, r_wide) {
                return;
            }
            let (rx, ry) = view.rel(px, py);
            let d = d2.sqrt();
            let sin = r_wide / d;
            // asin(x) <= 1.0472 x for x <= 0.5.
            let half = if sin <= 0.5 {
                1.048 * sin
            } else {
                1.0001 * sin.min(1.0).asin()
            } + ANGLE_MARGIN;
            let a = atan2_approx(ry, rx);
            // Reaching behind the sensor, its turns too.
            fan.beams(a - half, a + half, fan_ends, |i0, i1| {
                test_circle(c, i0, i1, out);
            });
        };
        sweep.around(
            &sweep.circle_start,
            &sweep.circles,
            ox,
            oy,
            max_range + sweep.circle_reach,
            |j| sweep.blind_columns(&view, ox, oy, circle_margin, j),
            |a, b| {
                // Copies, not the captured references: read once per call,
                // not after every store to `out`.
                let (ox, oy, max_range) = (ox, oy, max_range);
                let circles = sweep.circles.get(a..b).unwrap_or(&[]);
                let xs = sweep.circle_x.get(a..b).unwrap_or(&[]);
                let ys = sweep.circle_y.get(a..b).unwrap_or(&[]);
                let rs = sweep.circle_r.get(a..b).unwrap_or(&[]);
                // Three passes: each circle's beams first, several circles
                // at once (the same arithmetic as one by one, in vector
                // lanes, without branches); then, one by one, the rare
                // circles that need more care, and the list of the others'
                // beams; then the tests. A circle's chain from its centre
                // through its angle to its beams' square roots is long;
                // apart, the first pass has no stores for the next circle to
                // wait on, and more circles are in flight at once.
                let (pi, [ax, ay, bx, by]) = (core::f32::consts::PI, view.blind);
                let (cos, sin) = (view.cos, view.sin);
                let (angle_min, (last, per_beam)) = (fan.angle_min, fan_ends);
                let mut starts = [0f32; SPAN_CHUNK];
                let mut ends = [0f32; SPAN_CHUNK];
                let mut class = [0u8; SPAN_CHUNK];
                let chunks = circles.chunks(SPAN_CHUNK).zip(
                    xs.chunks(SPAN_CHUNK)
                        .zip(ys.chunks(SPAN_CHUNK))
                        .zip(rs.chunks(SPAN_CHUNK)),
                );
                for (chunk, ((xs, ys), rs)) in chunks {
                    let lanes = starts.iter_mut().zip(ends.iter_mut()).zip(class.iter_mut());
                    for (((fa, fb), cl), ((&x, &y), &r)) in lanes.zip(xs.iter().zip(ys).zip(rs)) {
                        let (px, py) = (x - ox, y - oy);
                        let d2 = px * px + py * py;
                        let reach = max_range + r + 1e-3;
                        let far = d2 > reach * reach;
                        let e2 = r * r + CIRCLE_SLACK * (1.0 + d2);
                        let inside = d2 <= e2;
                        let r_wide = e2.sqrt();
                        let m = r_wide + 1e-5;
                        let blind = px * ax + py * ay > m && px * bx + py * by > m;
                        let (rx, ry) = (px * cos + py * sin, -px * sin + py * cos);
                        let d = d2.sqrt();
                        let sin = r_wide / d;
                        let half = 1.048 * sin + ANGLE_MARGIN;
                        let a = atan2_lanes(ry, rx);
                        let (lo, hi) = (a - half, a + half);
                        let wrap = lo < -pi || hi > pi;
                        *fa = ((lo - angle_min) * per_beam).max(0.0);
                        *fb = ((hi - angle_min) * per_beam).min(last);
                        // 0: nothing to test; 1: the beams `fa..=fb`, if
                        // any; 2: one by one (in the sensor's reach, beside
                        // it, reaching behind it, or from within the circle).
                        let skip = far || (!inside && blind);
                        let plain = !inside && sin <= 0.5 && !wrap;
                        *cl = if skip {
                            0
                        } else if plain {
                            1
                        } else {
                            2
                        };
                    }
                    let mut m = 0;
                    let lanes = class.iter().zip(starts.iter().zip(&ends));
                    for (k, (c, (&cl, (&fa, &fb)))) in chunk.iter().zip(lanes).enumerate() {
                        if cl == 1 {
                            // Kept without a branch: written always, counted
                            // only if it reaches the fan. (Not skipped when
                            // its beams already hit something nearer: for a
                            // circle's few beams one block of tests costs
                            // less than checking, a branch that goes either
                            // way as often.) Truncation is floor for
                            // non-negative values; both lie in `[0, n - 1]`
                            // when `fa <= fb`, else they mean nothing.
                            if let Some(slot) = spans.get_mut(m) {
                                *slot = (k as u32, fa as u32, fb as u32);
                            }
                            m += usize::from(fa <= fb);
                        } else if cl == 2 {
                            one_circle(c, out);
                        }
                    }
                    for &(k, i0, i1) in spans.iter().take(m) {
                        if let Some(c) = chunk.get(k as usize) {
                            test_circle(c, i0 as usize, i1 as usize, out);
                        }
                    }
                }
            },
        );
        let test_segment = |s: &Segment, i0: usize, i1: usize, out: &mut [f32]| {
            // `Segment::ray_hit`, its per-object terms hoisted, without branches.
            let (ex, ey) = (s.bx - s.ax, s.by - s.ay);
            let (wx, wy) = (s.ax - ox, s.ay - oy);
            let tn = wx * ey - wy * ex;
            test_beams(dxs, dys, out, (i0, i1), |dx, dy| {
                let denom = dx * ey - dy * ex;
                let t = tn / denom;
                let u = (wx * dy - wy * dx) / denom;
                if denom.abs() >= 1e-12 && t >= 0.0 && (0.0..=1.0).contains(&u) {
                    t
                } else {
                    f32::INFINITY
                }
            });
        };
        // Per run of cells, each segment's beams (index in its chunk, first
        // beam, last beam, the distance nothing of it is nearer than).
        let mut segment_spans = [(0u32, 0u32, 0u32, 0f32); SPAN_CHUNK];
        sweep.around(
            &sweep.segment_start,
            &sweep.segments,
            ox,
            oy,
            max_range + sweep.segment_reach,
            |j| sweep.blind_columns(&view, ox, oy, segment_margin, j),
            |a, b| {
                let segments = sweep.segments.get(a..b).unwrap_or(&[]);
                // Two passes, as for the circles: each segment's beams, then
                // the tests (skipped where its beams already hit nearer).
                for chunk in segments.chunks(SPAN_CHUNK) {
                    let mut m = 0;
                    for (k, s) in chunk.iter().enumerate() {
                        let d_min = s.distance_sq(ox, oy).sqrt();
                        if d_min > max_range + 1e-3 {
                            continue;
                        }
                        let (pa, pb) = ((s.ax - ox, s.ay - oy), (s.bx - ox, s.by - oy));
                        // Both ends in the (convex) blind wedge: all of it is.
                        if view.blind(pa.0, pa.1, SEGMENT_SLACK)
                            && view.blind(pb.0, pb.1, SEGMENT_SLACK)
                        {
                            continue;
                        }
                        let (ax, ay) = view.rel(pa.0, pa.1);
                        let (bx, by) = view.rel(pb.0, pb.1);
                        let a = atan2_approx(ay, ax);
                        let span = wrap_angle(atan2_approx(by, bx) - a);
                        // Near the segment's line the interval approaches a half
                        // turn and its side becomes uncertain: every beam.
                        if d_min < 1e-3 || span.abs() > 2.5 {
                            test_segment(s, 0, n - 1, out);
                            continue;
                        }
                        let margin = SEGMENT_SLACK / d_min + ANGLE_MARGIN;
                        let (lo, hi) = if span < 0.0 {
                            (a + span, a)
                        } else {
                            (a, a + span)
                        };
                        // No point of the segment is nearer than `d_min`.
                        let hidden_beyond = d_min - SEGMENT_SLACK - 1e-3;
                        let (lo, hi) = (lo - margin, hi + margin);
                        if lo < -core::f32::consts::PI || hi > core::f32::consts::PI {
                            fan.beams(lo, hi, fan_ends, |i0, i1| {
                                if !hidden(out, i0, i1, hidden_beyond) {
                                    test_segment(s, i0, i1, out);
                                }
                            });
                            continue;
                        }
                        let (i0, i1, any) = fan.span(lo, hi, fan_ends);
                        if let Some(slot) = segment_spans.get_mut(m) {
                            *slot = (k as u32, i0, i1, hidden_beyond);
                        }
                        m += usize::from(any);
                    }
                    for &(k, i0, i1, hidden_beyond) in segment_spans.iter().take(m) {
                        let (i0, i1) = (i0 as usize, i1 as usize);
                        if let Some(s) = chunk.get(k as usize) {
                            if !hidden(out, i0, i1, hidden_beyond) {
                                test_segment(s, i0, i1, out);
                            }
                        }
                    }
                }
            },
        );
        // A select, not a conditional store: no branch per beam, and the
        // loop vectorises.
        for o in out.iter_mut() {
            *o = if *o > max_range { f32::INFINITY } else { *o };
        }
    }
}
