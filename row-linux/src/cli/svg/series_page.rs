//! The whole picture of a time series without field geometry (`replay`).

use super::*;

pub(super) fn render_series(title: &str, samples: &[SeriesPoint]) -> String {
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
