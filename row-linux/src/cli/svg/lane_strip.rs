//! One strip of the straightened top-down view: rows, leaves, clutter,
//! gaps, the true path with the robot's width and the interventions.

use super::*;

/// Everything the top-down view of a run needs.
pub(super) struct LaneScene<'a> {
    pub(super) flat: &'a FlatField,
    pub(super) gaps: &'a [GapZone],
    /// Half the lateral window, metres.
    pub(super) half: f64,
    /// The true path of the LiDAR, runs between interventions: (s, d).
    pub(super) path: &'a [Vec<(f32, f32)>],
    pub(super) events: &'a [FlatEvent],
}

/// Draws one strip `[s0, s1]` of the lane at `top`; `k` numbers it. Returns
/// the lateral exaggeration (lateral over along-lane scale).
pub(super) fn draw_lane_strip(
    doc: &mut Doc,
    k: &str,
    scene: &LaneScene,
    s0: f64,
    s1: f64,
    top: f64,
    bucket: f64,
) -> f64 {
    let xs = Scale::new(s0, s1, PLOT_X0, PLOT_X1);
    let bottom = top + LANE_H;
    let ys = Scale::new(-scene.half, scene.half, bottom, top);
    let visible = |s: f32, d: f32| {
        let (s, d) = (f64::from(s), f64::from(d));
        s >= s0 - 1.0 && s <= s1 + 1.0 && d.abs() <= scene.half + 0.5
    };
    let px = |(s, d): (f32, f32)| (xs.at(f64::from(s)), ys.at(f64::from(d)));
    let _ = write!(doc.body, "<g id=\"lane-{k}\" class=\"lane-view\">");
    let clip = doc.clip(PLOT_X0, top, PLOT_X1 - PLOT_X0, LANE_H);
    doc.rect(PLOT_X0, top, PLOT_X1 - PLOT_X0, LANE_H, "ground");
    let _ = write!(doc.body, "<g clip-path=\"url(#{clip})\">");

    // Gaps.
    doc.push("<g class=\"gaps\">");
    let mut labels = Vec::new();
    for g in scene.gaps {
        let (a, b) = (f64::from(g.start), f64::from(g.end));
        if b < s0 || a > s1 {
            continue;
        }
        let (y0, y1) = match (g.all_rows, g.side) {
            (true, _) | (false, Side::Both) => (top, bottom),
            (false, Side::Left) => (top, ys.at(0.0)),
            (false, Side::Right) => (ys.at(0.0), bottom),
        };
        let (xa, xb) = (xs.at(a), xs.at(b));
        doc.rect(xa, y0, (xb - xa).max(1.0), y1 - y0, "gapz");
        if !g.all_rows {
            labels.push((0.5 * (xa + xb), y0, format!("gap {:.1} m", b - a)));
        }
    }
    for (x, y, l) in labels {
        doc.text(x, y + 11.0, "sm mid", &l);
    }
    doc.push("</g>");

    // Lateral grid and lane centre.
    let step = nice_step(2.0 * scene.half, 4.0);
    let mut grid = String::new();
    let mut v = -(scene.half / step).floor() * step;
    while v <= scene.half + 1e-9 {
        let _ = write!(grid, "M{PLOT_X0:.1} {:.1}H{PLOT_X1:.1}", ys.at(v));
        v += step;
    }
    let _ = write!(doc.body, "<path d=\"{grid}\" class=\"grid\"/>");
    let centre: Vec<(f64, f64)> = scene
        .flat
        .lane_centre
        .iter()
        .filter(|(s, d)| visible(*s, *d))
        .map(|&p| px(p))
        .collect();
    let _ = write!(
        doc.body,
        "<path class=\"lane-centre ctr\" d=\"{}\"/>",
        path_data(&[centre])
    );

    // Field objects.
    let segs = |doc: &mut Doc, class: &str, segs: &[FlatSegment]| {
        let mut d = String::new();
        for [a, b] in segs {
            if visible(a.0, a.1) || visible(b.0, b.1) {
                let ((xa, ya), (xb, yb)) = (px(*a), px(*b));
                let _ = write!(d, "M{xa:.1} {ya:.1}L{xb:.1} {yb:.1}");
            }
        }
        let _ = write!(doc.body, "<path class=\"{class}\" d=\"{d}\"/>");
    };
    segs(doc, "leaves leaf", &scene.flat.leaves);
    let (mut own, mut other, mut lodged, mut lean) =
        (String::new(), String::new(), String::new(), String::new());
    for st in scene.flat.stalks.iter().filter(|st| visible(st.s, st.d)) {
        let (x, y) = px((st.s, st.d));
        if let Some(base) = st.base {
            let (bx, by) = px(base);
            let _ = write!(lean, "M{bx:.1} {by:.1}L{x:.1} {y:.1}");
            dot_data(&mut lodged, x, y);
        } else if st.own_row {
            dot_data(&mut own, x, y);
        } else {
            dot_data(&mut other, x, y);
        }
    }
    doc.push("<g class=\"stalks\">");
    let _ = write!(doc.body, "<path class=\"stn\" d=\"{other}\"/>");
    let _ = write!(doc.body, "<path class=\"stk\" d=\"{own}\"/>");
    if !lodged.is_empty() {
        let _ = write!(doc.body, "<path class=\"lodl\" d=\"{lean}\"/>");
        let _ = write!(doc.body, "<path class=\"lod\" d=\"{lodged}\"/>");
    }
    doc.push("</g><g class=\"clutter\">");
    let mut stems = String::new();
    for &(s, d) in scene
        .flat
        .weed_stems
        .iter()
        .filter(|(s, d)| visible(*s, *d))
    {
        let (x, y) = px((s, d));
        dot_data(&mut stems, x, y);
    }
    let _ = write!(doc.body, "<path class=\"weed\" d=\"{stems}\"/>");
    segs(doc, "blade", &scene.flat.weed_blades);
    segs(doc, "fall", &scene.flat.fallen);
    doc.push("</g>");

    // The true path with the robot's width around it.
    let runs: Vec<Vec<(f64, f64)>> = scene
        .path
        .iter()
        .map(|run| {
            let pts: Vec<(f64, f64)> = run
                .iter()
                .filter(|(s, d)| visible(*s, *d))
                .map(|&p| px(p))
                .collect();
            decimate(&pts, bucket)
        })
        .collect();
    let d = path_data(&runs);
    if !d.is_empty() {
        let body_px = f64::from(WIDTH) * ys.gain();
        let _ = write!(
            doc.body,
            "<g class=\"true-path\"><path class=\"body\" stroke-width=\"{body_px:.1}\" d=\"{d}\"/>\
             <path class=\"truth\" d=\"{d}\"/></g>"
        );
    }

    // Interventions: footprint and symbol.
    doc.push("<g class=\"interventions\">");
    for e in scene
        .events
        .iter()
        .filter(|e| visible(e.centre.0, e.centre.1))
    {
        let colour = cause_colour(e.cause);
        let mut d = String::new();
        for (i, &c) in e.footprint.iter().enumerate() {
            let (x, y) = px(c);
            let _ = write!(d, "{}{x:.1} {y:.1}", if i == 0 { "M" } else { "L" });
        }
        let _ = write!(
            doc.body,
            "<path class=\"foot\" d=\"{d}Z\" fill=\"{colour}\" stroke=\"{colour}\"/>"
        );
        let (x, y) = px(e.centre);
        trigger_symbol(doc, e.trigger, x, y, colour);
    }
    doc.push("</g></g>");

    // Frame and lateral labels.
    doc.rect(PLOT_X0, top, PLOT_X1 - PLOT_X0, LANE_H, "frame");
    let mut v = -(scene.half / step).floor() * step;
    while v <= scene.half + 1e-9 {
        doc.text(
            PLOT_X0 - 5.0,
            ys.at(v) + 3.5,
            "sm end",
            &tick_label(v, step),
        );
        v += step;
    }
    let (tx, ty) = (PLOT_X0 - 48.0, top + 0.5 * LANE_H);
    let _ = write!(
        doc.body,
        "<text x=\"{tx:.1}\" y=\"{ty:.1}\" class=\"sm mid\" transform=\"rotate(-90 {tx:.1} {ty:.1})\">left of centreline (m)</text>"
    );
    doc.push("</g>");
    ys.gain() / xs.gain()
}

/// Labels of the interventions in `[s0, s1]`, in the band above the lane
/// view (staggered on two lines), with a dashed line down through the strip.
pub(super) fn draw_event_labels(
    doc: &mut Doc,
    events: &[FlatEvent],
    s0: f64,
    s1: f64,
    top: f64,
    bottom: f64,
) -> Vec<VMark> {
    let xs = Scale::new(s0, s1, PLOT_X0, PLOT_X1);
    let mut marks = Vec::new();
    let mut ends = [f64::NEG_INFINITY; 2];
    for e in events {
        let s = f64::from(e.s);
        if s < s0 || s >= s1 {
            continue;
        }
        let colour = cause_colour(e.cause);
        let x = xs.at(s);
        let labels = [
            format!(
                "#{} {} \u{b7} {}",
                e.number,
                cause_name(e.cause),
                trigger_name(e.trigger)
            ),
            format!("#{} {}", e.number, cause_name(e.cause)),
            format!("#{}", e.number),
        ];
        // The longest label that fits on a free line; none if even the
        // number does not (the line and the footprint still show).
        let place = |label: &str| {
            let w = bold_width(label, 11.0);
            let anchor_right = x + w > PLOT_X1;
            let (lx, rx) = if anchor_right { (x - w, x) } else { (x, x + w) };
            (0..2)
                .find(|&l| lx > ends[l] + 6.0)
                .map(|l| (l, anchor_right, rx))
        };
        let placed = labels.iter().find_map(|l| place(l).map(|p| (l.clone(), p)));
        let y_line = match placed {
            Some((label, (line, anchor_right, rx))) => {
                ends[line] = rx;
                let y = top + 12.0 + line as f64 * 14.0;
                let _ = write!(
                    doc.body,
                    "<text x=\"{:.1}\" y=\"{y:.1}\" class=\"lbl{}\" style=\"fill:{colour}\">{}</text>",
                    if anchor_right { x - 2.0 } else { x + 2.0 },
                    if anchor_right { " end" } else { "" },
                    escape(&label)
                );
                y + 3.0
            }
            None => top + 30.0,
        };
        let _ = write!(
            doc.body,
            "<line x1=\"{x:.1}\" y1=\"{y_line:.1}\" x2=\"{x:.1}\" y2=\"{bottom:.1}\" class=\"ev\" stroke=\"{colour}\"/>"
        );
        marks.push(VMark {
            x: s,
            colour: Some(colour),
        });
    }
    marks
}
