//! Polylines as SVG path data, decimated per pixel column so that a long
//! run stays a few thousand points and its spikes survive.

use super::*;

/// Decimates one polyline (pixel coordinates): per bucket of `bucket` pixels
/// along x, keeps the lowest and highest point in their order, plus the ends.
pub(super) fn decimate(run: &[(f64, f64)], bucket: f64) -> Vec<(f64, f64)> {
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
pub(super) fn path_data(runs: &[Vec<(f64, f64)>]) -> String {
    let mut d = String::new();
    for run in runs.iter().filter(|r| r.len() >= 2) {
        for (k, (x, y)) in run.iter().enumerate() {
            let _ = write!(d, "{}{x:.1} {y:.1}", if k == 0 { "M" } else { " " });
        }
    }
    d
}

/// SVG path data for dots: zero-length subpaths drawn with round caps.
pub(super) fn dot_data(d: &mut String, x: f64, y: f64) {
    let _ = write!(d, "M{x:.1} {y:.1}h0");
}
