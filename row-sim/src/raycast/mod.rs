//! Analytic ray casting against circles and segments through a uniform grid.
//!
//! Objects are binned into square cells (a compact CSR layout: one offset
//! array, one item array); a ray walks the cells it crosses in order
//! (Amanatides–Woo DDA) and stops as soon as the nearest hit found lies within
//! the cell being visited, so a beam costs the cells up to its first hit,
//! never more than `max_range`.
//!
//! A whole scan is cast faster as a *sweep* ([`Scene::cast_fan`]): the objects
//! within `max_range` of the sensor are gathered from a coarse index (each
//! object once), each one's angular interval as seen from the sensor is
//! turned into the range of beams it can meet, and only those beams are
//! tested against it, keeping the nearest hit per beam. The intersection
//! formulas are the same as [`Scene::cast`]'s, so a beam's distance is the
//! same float; the intervals are widened by more than the rounding of the
//! formulas and of the angle approximation, so no object a beam can hit is
//! left out.

mod sweep;
#[cfg(test)]
mod tests;

pub use sweep::Fan;
use sweep::SweepIndex;

use crate::geometry::{Circle, OrientedBox, Segment};

const SEGMENT_FLAG: u32 = 1 << 31;

/// Counting sort of `items` by `cells` (each below `n`): CSR offsets and the
/// items in cell order.
fn bin<T: Copy>(items: &[T], cells: &[usize], n: usize) -> (Vec<u32>, Vec<T>) {
    let mut start = vec![0u32; n + 1];
    for &c in cells {
        start[c + 1] += 1;
    }
    for c in 0..n {
        start[c + 1] += start[c];
    }
    // Stable: objects keep their given order within a cell.
    let mut order: Vec<usize> = (0..items.len()).collect();
    order.sort_by_key(|&k| cells[k]);
    let out = order.iter().map(|&k| items[k]).collect();
    (start, out)
}

/// Circles and segments with a grid index for rays and box queries.
#[derive(Clone, Debug)]
pub struct Scene {
    circles: Vec<Circle>,
    segments: Vec<Segment>,
    x0: f32,
    y0: f32,
    cell: f32,
    inv_cell: f32,
    nx: usize,
    ny: usize,
    /// `cell_start[c]..cell_start[c + 1]` index `items` for cell `c`.
    cell_start: Vec<u32>,
    items: Vec<u32>,
    /// The coarse index of [`Scene::cast_fan`].
    sweep: SweepIndex,
    /// Per cell, `(first circle, first segment)` in the inline copies below.
    inline_start: Vec<(u32, u32)>,
    /// Circles by cell, copied inline for the ray loop (no indirection).
    inline_circles: Vec<Circle>,
    /// Segments by cell, copied inline.
    inline_segments: Vec<Segment>,
}

impl Scene {
    /// Indexes `circles` and `segments` in cells of `cell` metres (at least
    /// 5 cm; enlarged if the area would need more than 16 M cells).
    pub fn new(circles: Vec<Circle>, segments: Vec<Segment>, cell: f32) -> Scene {
        let mut bounds = (
            f32::INFINITY,
            f32::INFINITY,
            f32::NEG_INFINITY,
            f32::NEG_INFINITY,
        );
        let mut grow = |b: (f32, f32, f32, f32)| {
            bounds.0 = bounds.0.min(b.0);
            bounds.1 = bounds.1.min(b.1);
            bounds.2 = bounds.2.max(b.2);
            bounds.3 = bounds.3.max(b.3);
        };
        circles.iter().for_each(|c| grow(c.bounds()));
        segments.iter().for_each(|s| grow(s.bounds()));
        if !bounds.0.is_finite() {
            bounds = (0.0, 0.0, 1.0, 1.0);
        }
        let (x0, y0) = (bounds.0 - 0.01, bounds.1 - 0.01);
        let (w, h) = (bounds.2 - x0 + 0.01, bounds.3 - y0 + 0.01);
        let mut cell = cell.max(0.05);
        while (w / cell).ceil() * (h / cell).ceil() > 16.0e6 {
            cell *= 1.5;
        }
        let nx = ((w / cell).ceil() as usize).max(1);
        let ny = ((h / cell).ceil() as usize).max(1);
        let inv_cell = 1.0 / cell;
        let sweep = SweepIndex::new(&circles, &segments, x0, y0, w, h);
        let mut scene = Scene {
            sweep,
            circles,
            segments,
            x0,
            y0,
            cell,
            inv_cell,
            nx,
            ny,
            cell_start: Vec::new(),
            items: Vec::new(),
            inline_start: Vec::new(),
            inline_circles: Vec::new(),
            inline_segments: Vec::new(),
        };
        scene.build();
        scene
    }

    fn cell_range(&self, b: (f32, f32, f32, f32)) -> (usize, usize, usize, usize) {
        let cx =
            |x: f32| (((x - self.x0) * self.inv_cell).floor().max(0.0) as usize).min(self.nx - 1);
        let cy =
            |y: f32| (((y - self.y0) * self.inv_cell).floor().max(0.0) as usize).min(self.ny - 1);
        (cx(b.0), cy(b.1), cx(b.2), cy(b.3))
    }

    /// Cells a segment crosses (a thin walk, so long fallen stalks do not fill
    /// their whole bounding box).
    fn segment_cells(&self, s: &Segment, out: &mut Vec<usize>) {
        out.clear();
        let len = s.length();
        let steps = ((len * self.inv_cell * 4.0).ceil() as usize).max(1);
        for k in 0..=steps {
            let u = k as f32 / steps as f32;
            let (x, y) = (s.ax + u * (s.bx - s.ax), s.ay + u * (s.by - s.ay));
            // A small margin covers the cells the line grazes between samples.
            let m = 0.26 * self.cell;
            let (i0, j0, i1, j1) = self.cell_range((x - m, y - m, x + m, y + m));
            for j in j0..=j1 {
                for i in i0..=i1 {
                    out.push(j * self.nx + i);
                }
            }
        }
        out.sort_unstable();
        out.dedup();
    }

    fn build(&mut self) {
        let n_cells = self.nx * self.ny;
        let mut counts = vec![0u32; n_cells + 1];
        let mut scratch = Vec::new();
        let mut per_object: Vec<(u32, usize)> = Vec::new();
        for (k, c) in self.circles.iter().enumerate() {
            let (i0, j0, i1, j1) = self.cell_range(c.bounds());
            for j in j0..=j1 {
                for i in i0..=i1 {
                    per_object.push((k as u32, j * self.nx + i));
                }
            }
        }
        for (k, s) in self.segments.iter().enumerate() {
            self.segment_cells(s, &mut scratch);
            for &c in &scratch {
                per_object.push((k as u32 | SEGMENT_FLAG, c));
            }
        }
        for &(_, c) in &per_object {
            counts[c + 1] += 1;
        }
        for c in 0..n_cells {
            counts[c + 1] += counts[c];
        }
        let mut fill = counts.clone();
        let mut items = vec![0u32; per_object.len()];
        for &(item, c) in &per_object {
            items[fill[c] as usize] = item;
            fill[c] += 1;
        }
        self.cell_start = counts;
        self.items = items;
        let mut inline_start = Vec::with_capacity(n_cells + 1);
        let (mut circles, mut segments) = (Vec::new(), Vec::new());
        for c in 0..n_cells {
            inline_start.push((circles.len() as u32, segments.len() as u32));
            for &item in self.cell_items(c) {
                if item & SEGMENT_FLAG != 0 {
                    segments.push(self.segments[(item & !SEGMENT_FLAG) as usize]);
                } else {
                    circles.push(self.circles[item as usize]);
                }
            }
        }
        inline_start.push((circles.len() as u32, segments.len() as u32));
        self.inline_start = inline_start;
        self.inline_circles = circles;
        self.inline_segments = segments;
    }

    /// The circles, in the order given.
    pub fn circles(&self) -> &[Circle] {
        &self.circles
    }

    /// The segments, in the order given.
    pub fn segments(&self) -> &[Segment] {
        &self.segments
    }

    #[inline]
    fn cell_items(&self, c: usize) -> &[u32] {
        let a = self.cell_start[c] as usize;
        let b = self.cell_start[c + 1] as usize;
        &self.items[a..b]
    }

    /// Nearest hit among the objects of cell `c`, or `best` if none is nearer.
    #[inline]
    fn cell_hit(&self, c: usize, ox: f32, oy: f32, dx: f32, dy: f32, mut best: f32) -> f32 {
        let (c0, s0) = self.inline_start[c];
        let (c1, s1) = self.inline_start[c + 1];
        for circle in &self.inline_circles[c0 as usize..c1 as usize] {
            if let Some(t) = circle.ray_hit(ox, oy, dx, dy) {
                best = best.min(t);
            }
        }
        for segment in &self.inline_segments[s0 as usize..s1 as usize] {
            if let Some(t) = segment.ray_hit(ox, oy, dx, dy) {
                best = best.min(t);
            }
        }
        best
    }

    /// Distance from `(ox, oy)` along the unit direction `(dx, dy)` to the
    /// nearest object, if one lies within `max_range` metres.
    pub fn cast(&self, ox: f32, oy: f32, dx: f32, dy: f32, max_range: f32) -> Option<f32> {
        let w = self.nx as f32 * self.cell;
        let h = self.ny as f32 * self.cell;
        // Ray in grid coordinates, clipped to the grid rectangle.
        let (gx, gy) = (ox - self.x0, oy - self.y0);
        let mut t_enter = 0.0f32;
        let mut t_leave = max_range;
        for (o, d, size) in [(gx, dx, w), (gy, dy, h)] {
            if d.abs() < 1e-12 {
                if o < 0.0 || o >= size {
                    return None;
                }
            } else {
                let (a, b) = ((0.0 - o) / d, (size - o) / d);
                let (a, b) = if a < b { (a, b) } else { (b, a) };
                t_enter = t_enter.max(a);
                t_leave = t_leave.min(b);
            }
        }
        if t_enter > t_leave {
            return None;
        }
        let px = gx + dx * t_enter;
        let py = gy + dy * t_enter;
        let mut i = ((px * self.inv_cell) as isize).clamp(0, self.nx as isize - 1);
        let mut j = ((py * self.inv_cell) as isize).clamp(0, self.ny as isize - 1);
        let step_i: isize = if dx > 0.0 { 1 } else { -1 };
        let step_j: isize = if dy > 0.0 { 1 } else { -1 };
        let t_delta_x = if dx != 0.0 {
            (self.cell / dx).abs()
        } else {
            f32::INFINITY
        };
        let t_delta_y = if dy != 0.0 {
            (self.cell / dy).abs()
        } else {
            f32::INFINITY
        };
        let next_boundary =
            |k: isize, step: isize| (k + if step > 0 { 1 } else { 0 }) as f32 * self.cell;
        let mut t_max_x = if dx != 0.0 {
            (next_boundary(i, step_i) - gx) / dx
        } else {
            f32::INFINITY
        };
        let mut t_max_y = if dy != 0.0 {
            (next_boundary(j, step_j) - gy) / dy
        } else {
            f32::INFINITY
        };
        let mut best = f32::INFINITY;
        loop {
            let c = j as usize * self.nx + i as usize;
            best = self.cell_hit(c, ox, oy, dx, dy, best);
            let t_exit = t_max_x.min(t_max_y);
            if best <= t_exit || t_exit > t_leave {
                break;
            }
            if t_max_x < t_max_y {
                i += step_i;
                if i < 0 || i >= self.nx as isize {
                    break;
                }
                t_max_x += t_delta_x;
            } else {
                j += step_j;
                if j < 0 || j >= self.ny as isize {
                    break;
                }
                t_max_y += t_delta_y;
            }
        }
        (best <= max_range).then_some(best)
    }

    /// True if any object touches the box.
    pub fn touches(&self, b: &OrientedBox) -> bool {
        self.first_touch(b).is_some()
    }

    /// The first object (in index order) that touches the box:
    /// `Ok(circle index)` or `Err(segment index)`.
    pub fn first_touch(&self, b: &OrientedBox) -> Option<Result<usize, usize>> {
        let (i0, j0, i1, j1) = self.cell_range(b.bounds());
        let mut found: Option<(u32, Result<usize, usize>)> = None;
        for j in j0..=j1 {
            for i in i0..=i1 {
                for &item in self.cell_items(j * self.nx + i) {
                    let hit = if item & SEGMENT_FLAG != 0 {
                        let k = (item & !SEGMENT_FLAG) as usize;
                        b.touches_segment(&self.segments[k]).then_some(Err(k))
                    } else {
                        let k = item as usize;
                        b.touches_circle(&self.circles[k]).then_some(Ok(k))
                    };
                    if let Some(h) = hit {
                        if found.map_or(true, |(f, _)| item < f) {
                            found = Some((item, h));
                        }
                    }
                }
            }
        }
        found.map(|(_, h)| h)
    }
}
