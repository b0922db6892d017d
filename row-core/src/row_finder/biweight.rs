//! The weighted moments of one row of points about a line, for one pass of
//! the parallel-rows fit's iteratively reweighted least squares.
//!
//! A point's weight is the weight of its object, times its range `x` (so
//! that the many beams a leaf close to the LiDAR returns do not outnumber
//! the rows), times Tukey's biweight `(1 − (r/s)²)²` of its
//! residual `r` (zero beyond the scale `s`). The loops have no branch per
//! point, so that the compiler can keep them short.

use super::kept_points::Row;

/// How the points of a pass are weighted.
#[derive(Clone, Copy, Debug)]
pub(super) struct Weighting {
    /// `1 / s²` for Tukey's biweight at scale `s` metres (0: every residual
    /// weighs 1), 1/m².
    pub inv_scale2: f32,
}

impl Weighting {
    #[inline(always)]
    fn weight(&self, x: f32, r: f32, ow: f32) -> f32 {
        let t = 1.0 - r * r * self.inv_scale2;
        let t = if t > 0.0 { t } else { 0.0 };
        let base = ow * x;
        base * (t * t)
    }
}

/// Points summed side by side: the sums are kept in this many lanes and added
/// at the end, so that the compiler can use vector instructions.
const LANES: usize = 4;

/// One point's contribution to the line moments.
#[inline(always)]
fn line_terms(x: f32, y: f32, ow: f32, offset: f32, slope: f32, w: Weighting) -> [f32; 5] {
    let r = y - (offset + slope * x);
    let w = w.weight(x, r, ow);
    let (wx, wy) = (w * x, w * y);
    [w, wx, wx * x, wy, wy * x]
}

/// Sums `terms` over the points of `row`, `LANES` points at a time.
#[inline(always)]
fn sum_terms<const K: usize>(row: Row<'_>, terms: impl Fn(f32, f32, f32) -> [f32; K]) -> [f32; K] {
    let mut lanes = [[0.0f32; K]; LANES];
    let xs = row.xs.chunks_exact(LANES);
    let ys = row.ys.chunks_exact(LANES);
    let ws = row.ws.chunks_exact(LANES);
    let rest = (xs.remainder(), ys.remainder(), ws.remainder());
    for ((x, y), ow) in xs.zip(ys).zip(ws) {
        for (l, lane) in lanes.iter_mut().enumerate() {
            let (Some(&x), Some(&y), Some(&ow)) = (x.get(l), y.get(l), ow.get(l)) else {
                continue;
            };
            let t = terms(x, y, ow);
            for (a, t) in lane.iter_mut().zip(t) {
                *a += t;
            }
        }
    }
    let mut m = [0.0f32; K];
    for ((&x, &y), &ow) in rest.0.iter().zip(rest.1).zip(rest.2) {
        for (a, t) in m.iter_mut().zip(terms(x, y, ow)) {
            *a += t;
        }
    }
    for lane in lanes {
        for (a, t) in m.iter_mut().zip(lane) {
            *a += t;
        }
    }
    m
}

/// Moments of a row about `y = offset + slope·x` (metres): `[Σw, Σwx, Σwx²,
/// Σwy, Σwxy]`.
pub(super) fn line_moments(row: Row<'_>, offset: f32, slope: f32, w: Weighting) -> [f32; 5] {
    sum_terms(row, |x, y, ow| line_terms(x, y, ow, offset, slope, w))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn moments_by_hand() {
        // Points on y = 0.3 + 0.1 x, and one 0.2 m off it.
        let xs = [1.0f32, 2.0, 1.5];
        let ys = [0.4f32, 0.5, 0.65];
        let ws = [1.0f32, 0.5, 1.0];
        let row = Row {
            xs: &xs,
            ys: &ys,
            ws: &ws,
        };
        // Least squares weighted by object and range only: x · ow is 1, 1
        // and 1.5.
        let plain = Weighting { inv_scale2: 0.0 };
        let m = line_moments(row, 0.3, 0.1, plain);
        let want = [3.5, 5.25, 8.375, 1.875, 2.8625];
        for (a, b) in m.iter().zip(want) {
            assert!((a - b).abs() < 1e-5, "{m:?}");
        }
        // Biweight at 0.1 m: the point 0.2 m off weighs nothing.
        let robust = Weighting { inv_scale2: 100.0 };
        let m = line_moments(row, 0.3, 0.1, robust);
        let want = [2.0, 3.0, 5.0, 0.9, 1.4];
        for (a, b) in m.iter().zip(want) {
            assert!((a - b).abs() < 1e-5, "{m:?}");
        }
        // A residual of half the scale weighs (1 − 0.25)².
        let half = Row {
            xs: &xs[..1],
            ys: &[0.45],
            ws: &ws[..1],
        };
        let m = line_moments(half, 0.3, 0.1, robust);
        assert!((m[0] - 0.5625).abs() < 1e-5, "{m:?}");
        assert!((m[3] - 0.5625 * 0.45).abs() < 1e-5, "{m:?}");
    }

    /// Every length, including the points left over after whole lanes,
    /// sums to what one plain loop gives.
    #[test]
    fn lanes_and_leftovers_sum_like_one_loop() {
        let xs: [f32; 11] = core::array::from_fn(|i| 0.2 + 0.17 * i as f32);
        let ys: [f32; 11] = core::array::from_fn(|i| 0.3 + 0.01 * ((i * 7) % 5) as f32);
        let ws: [f32; 11] = core::array::from_fn(|i| if i % 3 == 0 { 0.4 } else { 1.0 });
        let w = Weighting {
            inv_scale2: 1.0 / (0.05 * 0.05),
        };
        for n in 0..=11 {
            let row = Row {
                xs: &xs[..n],
                ys: &ys[..n],
                ws: &ws[..n],
            };
            let mut want = [0.0f32; 5];
            for i in 0..n {
                let x = xs[i];
                let r = ys[i] - (0.31 + 0.002 * x);
                let t = (1.0 - r * r * w.inv_scale2).max(0.0);
                let pw = ws[i] * x * t * t;
                let terms = [pw, pw * x, pw * x * x, pw * ys[i], pw * ys[i] * x];
                for (a, t) in want.iter_mut().zip(terms) {
                    *a += t;
                }
            }
            let got = line_moments(row, 0.31, 0.002, w);
            for (a, b) in got.iter().zip(want) {
                assert!(
                    (a - b).abs() < 1e-4 * (1.0 + b.abs()),
                    "{n}: {got:?} {want:?}"
                );
            }
        }
    }
}
