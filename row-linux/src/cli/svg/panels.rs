//! The time-series panels under the top-down view: cross-track error and
//! heading (truth, measurement, estimate), validity strip, gap shading.

use super::*;

/// A vertical mark across the panels of a strip.
pub(super) struct VMark {
    pub(super) x: f64,
    pub(super) colour: Option<&'static str>,
}

/// The y ranges of the panels, shared by every strip.
pub(super) struct SeriesRanges {
    pub(super) cte: f64,
    pub(super) heading_deg: f64,
}

pub(super) fn percentile_abs(mut v: Vec<f64>, q: f64) -> f64 {
    v.retain(|x| x.is_finite());
    if v.is_empty() {
        return 0.0;
    }
    v.sort_by(f64::total_cmp);
    let i = ((v.len() - 1) as f64 * q).round() as usize;
    v[i.min(v.len() - 1)]
}

pub(super) fn series_ranges(pts: &[(f64, SeriesPoint)]) -> SeriesRanges {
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
pub(super) fn runs_where(
    pts: &[(f64, SeriesPoint)],
    pred: impl Fn(&SeriesPoint) -> bool,
) -> Vec<(f64, f64)> {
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
pub(super) fn series_runs(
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

/// A series value of a sample, if it is to be drawn.
pub(super) type Value = Box<dyn Fn(&SeriesPoint) -> Option<f64>>;

/// Which panel a [`draw_panel`] call draws.
#[derive(Clone, Copy, PartialEq)]
pub(super) enum Quantity {
    Cte,
    Heading,
}

/// Draws one series panel (cte or heading) of `pts` over `xs` at `top`,
/// with the intervals `shade` (gaps) shaded.
#[allow(clippy::too_many_arguments)]
pub(super) fn draw_panel(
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
pub(super) fn draw_validity(
    doc: &mut Doc,
    id: &str,
    pts: &[(f64, SeriesPoint)],
    xs: &Scale,
    top: f64,
) {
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
pub(super) fn draw_vmarks(doc: &mut Doc, marks: &[VMark], xs: &Scale, top: f64, bottom: f64) {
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
pub(super) fn draw_series_block(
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
