//! Scales from values to pixels, round tick steps and labels, the x axis,
//! and the division of a long run into strips.

use super::*;

/// A linear map from values to pixels.
#[derive(Clone, Copy, Debug)]
pub(super) struct Scale {
    pub(super) v0: f64,
    pub(super) v1: f64,
    pub(super) p0: f64,
    pub(super) p1: f64,
}

impl Scale {
    pub(super) fn new(v0: f64, v1: f64, p0: f64, p1: f64) -> Scale {
        let v1 = if v1 > v0 { v1 } else { v0 + 1.0 };
        Scale { v0, v1, p0, p1 }
    }

    pub(super) fn at(&self, v: f64) -> f64 {
        self.p0 + (v - self.v0) / (self.v1 - self.v0) * (self.p1 - self.p0)
    }

    /// Pixels per unit.
    #[cfg(feature = "sim")]
    pub(super) fn gain(&self) -> f64 {
        ((self.p1 - self.p0) / (self.v1 - self.v0)).abs()
    }
}

/// A step of 1, 2 or 5 × 10^k giving about `count` steps over `span`.
pub(super) fn nice_step(span: f64, count: f64) -> f64 {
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
pub(super) fn nice_ceil(v: f64) -> f64 {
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
pub(super) fn tick_label(v: f64, step: f64) -> String {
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
pub(super) fn strips(x0: f64, x1: f64, target: f64) -> Vec<(f64, f64)> {
    let span = (x1 - x0).max(1e-3);
    let n = ((span / target).ceil() as usize).clamp(1, MAX_STRIPS);
    let len = span / n as f64;
    (0..n)
        .map(|k| (x0 + k as f64 * len, x0 + (k + 1) as f64 * len))
        .collect()
}

/// Draws x grid lines and tick labels for `[x0, x1]` between `top` and
/// `bottom`, labels under `bottom`.
pub(super) fn x_axis(doc: &mut Doc, xs: &Scale, top: f64, bottom: f64, unit: &str, labels: bool) {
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
