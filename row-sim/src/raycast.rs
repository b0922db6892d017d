//! Analytic ray casting against circles and segments through a uniform grid.
//!
//! Objects are binned into square cells (a compact CSR layout: one offset
//! array, one item array); a ray walks the cells it crosses in order
//! (Amanatides–Woo DDA) and stops as soon as the nearest hit found lies within
//! the cell being visited, so a beam costs the cells up to its first hit,
//! never more than `max_range`.

use crate::geometry::{Circle, OrientedBox, Segment};

const SEGMENT_FLAG: u32 = 1 << 31;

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
        let mut scene = Scene {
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

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    /// Brute force over every object.
    fn brute(scene: &Scene, ox: f32, oy: f32, dx: f32, dy: f32, max: f32) -> Option<f32> {
        let c = scene
            .circles
            .iter()
            .filter_map(|c| c.ray_hit(ox, oy, dx, dy));
        let s = scene
            .segments
            .iter()
            .filter_map(|s| s.ray_hit(ox, oy, dx, dy));
        c.chain(s)
            .fold(None, |a: Option<f32>, t| Some(a.map_or(t, |a| a.min(t))))
            .filter(|t| *t <= max)
    }

    #[test]
    fn circle_distance_is_analytic() {
        // A circle of radius 0.5 at (3, 0): the ray along +x hits at 2.5; a ray
        // at angle a hits at 3 cos a - sqrt(0.25 - 9 sin² a).
        let scene = Scene::new(
            vec![Circle {
                x: 3.0,
                y: 0.0,
                r: 0.5,
            }],
            vec![],
            0.2,
        );
        let t = scene.cast(0.0, 0.0, 1.0, 0.0, 10.0).unwrap();
        assert!((t - 2.5).abs() < 1e-5, "{t}");
        for a in [0.05f32, 0.1, -0.12, 0.16] {
            let expected = 3.0 * a.cos() - (0.25 - 9.0 * a.sin().powi(2)).sqrt();
            let t = scene.cast(0.0, 0.0, a.cos(), a.sin(), 10.0).unwrap();
            assert!((t - expected).abs() < 1e-4, "a={a}: {t} vs {expected}");
        }
        // Tangent-missing ray and out-of-range.
        assert!(scene
            .cast(0.0, 0.0, 0.17f32.cos(), 0.17f32.sin(), 10.0)
            .is_none());
        assert!(scene.cast(0.0, 0.0, 1.0, 0.0, 2.0).is_none());
        // From the far side, backwards.
        let t = scene.cast(6.0, 0.0, -1.0, 0.0, 10.0).unwrap();
        assert!((t - 2.5).abs() < 1e-5);
    }

    #[test]
    fn segment_distance_is_analytic() {
        // A wall x = 2 from y = -1 to y = 1: a ray at angle a hits at 2 / cos a
        // while |2 tan a| <= 1.
        let scene = Scene::new(
            vec![],
            vec![Segment {
                ax: 2.0,
                ay: -1.0,
                bx: 2.0,
                by: 1.0,
            }],
            0.25,
        );
        for a in [0.0f32, 0.2, -0.4, 0.46] {
            let t = scene.cast(0.0, 0.0, a.cos(), a.sin(), 10.0).unwrap();
            assert!((t - 2.0 / a.cos()).abs() < 1e-4, "a={a}: {t}");
        }
        assert!(scene
            .cast(0.0, 0.0, 0.5f32.cos(), 0.5f32.sin(), 10.0)
            .is_none());
        // A diagonal segment y = x - 1 from (1,0) to (3,2); the ray along +y from
        // (2, -5) hits at y = 1, t = 6.
        let scene = Scene::new(
            vec![],
            vec![Segment {
                ax: 1.0,
                ay: 0.0,
                bx: 3.0,
                by: 2.0,
            }],
            0.1,
        );
        let t = scene.cast(2.0, -5.0, 0.0, 1.0, 10.0).unwrap();
        assert!((t - 6.0).abs() < 1e-4);
        // Origin outside the grid, pointing in.
        let t = scene.cast(-10.0, 0.5, 1.0, 0.0, 20.0).unwrap();
        assert!((t - 11.5).abs() < 1e-4, "{t}");
    }

    #[test]
    fn grid_agrees_with_brute_force() {
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        let circles: Vec<Circle> = (0..400)
            .map(|_| Circle {
                x: rng.random_range(-5.0..5.0),
                y: rng.random_range(-5.0..5.0),
                r: rng.random_range(0.005..0.1),
            })
            .collect();
        let segments: Vec<Segment> = (0..100)
            .map(|_| {
                let (x, y): (f32, f32) = (rng.random_range(-5.0..5.0), rng.random_range(-5.0..5.0));
                let a: f32 = rng.random_range(0.0..6.3);
                let l: f32 = rng.random_range(0.05..2.0);
                Segment {
                    ax: x,
                    ay: y,
                    bx: x + l * a.cos(),
                    by: y + l * a.sin(),
                }
            })
            .collect();
        let scene = Scene::new(circles, segments, 0.3);
        for _ in 0..3000 {
            let (ox, oy): (f32, f32) = (rng.random_range(-6.0..6.0), rng.random_range(-6.0..6.0));
            let a: f32 = rng.random_range(0.0..6.3);
            let (dx, dy) = (a.cos(), a.sin());
            let g = scene.cast(ox, oy, dx, dy, 8.0);
            let b = brute(&scene, ox, oy, dx, dy, 8.0);
            match (g, b) {
                (Some(g), Some(b)) => assert!((g - b).abs() < 1e-4, "{g} {b}"),
                (None, None) => {}
                other => panic!("grid {other:?} at ({ox},{oy}) dir {a}"),
            }
        }
    }
}
