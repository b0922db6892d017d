//! The whole picture of a simulated run: header, strips of the lane with
//! their panels, close-ups and legends.

use super::*;

pub(super) fn trace_series(
    trace: &[TracePoint],
    result: &RunResult,
    layout: &Layout,
) -> Vec<(f64, SeriesPoint)> {
    let mut next_event = 0;
    let mut prev_t = f64::NEG_INFINITY;
    trace
        .iter()
        .map(|p| {
            let mut restart = false;
            while next_event < result.events.len() && result.events[next_event].time_s < p.t {
                if result.events[next_event].time_s >= prev_t {
                    restart = true;
                }
                next_event += 1;
            }
            prev_t = p.t;
            let in_gap = layout.gaps().iter().any(|g| p.s >= g.start && p.s < g.end);
            (
                f64::from(p.s),
                SeriesPoint {
                    t: p.t,
                    cte_true: Some(p.cte_true),
                    cte_measured: p.cte_measured,
                    cte_estimate: p.cte_estimate,
                    heading_true: Some(p.heading_true),
                    heading_measured: p.heading_measured,
                    heading_estimate: p.heading_estimate,
                    valid_left: p.valid_left,
                    valid_right: p.valid_right,
                    in_gap,
                    restart,
                },
            )
        })
        .collect()
}

pub(super) fn true_path(
    trace: &[TracePoint],
    series: &[(f64, SeriesPoint)],
    st: &Straightener,
) -> Vec<Vec<(f32, f32)>> {
    let mut runs: Vec<Vec<(f32, f32)>> = Vec::new();
    let mut cur = Vec::new();
    for (p, (_, sp)) in trace.iter().zip(series) {
        if sp.restart && !cur.is_empty() {
            runs.push(std::mem::take(&mut cur));
        }
        let mut hint = p.s;
        cur.push(st.at(p.x, p.y, &mut hint));
    }
    if !cur.is_empty() {
        runs.push(cur);
    }
    runs
}

/// The stretch worth a close-up, like the paper's heading-around-a-gap
/// figure: the longest gap the robot drove into, else the first stretch with
/// an intervention. `(start, end, what)`.
pub(super) fn close_up(
    field: &Field,
    series: &[(f64, SeriesPoint)],
    length: f64,
) -> Option<(f64, f64, String)> {
    let reached = |s: f64| series.iter().any(|(x, _)| *x >= s);
    let gap = field
        .layout
        .gaps()
        .iter()
        .filter(|g| reached(f64::from(g.start)))
        .fold(None::<&GapZone>, |best, g| match best {
            Some(b) if b.end - b.start >= g.end - g.start => Some(b),
            _ => Some(g),
        });
    let (a, b, what) = match gap {
        Some(g) => (
            f64::from(g.start),
            f64::from(g.end),
            format!("the {:.1} m gap at {:.1} m", g.end - g.start, g.start),
        ),
        None => {
            let first = series.iter().find(|(_, p)| p.restart)?.0;
            (
                first - 1.0,
                first,
                format!("the first intervention, at {first:.1} m"),
            )
        }
    };
    let s0 = (a - 4.0).max(0.0);
    let s1 = (b + 6.0).min(length);
    (s1 - s0 > 1.0).then_some((s0, s1, what))
}

/// One stretch `[s0, s1]`: title, intervention labels, the top-down view and,
/// with a trace, the series under it. Returns the y below it.
#[allow(clippy::too_many_arguments)]
pub(super) fn draw_stretch(
    doc: &mut Doc,
    id: &str,
    title: &str,
    scene: &LaneScene,
    series: &[(f64, SeriesPoint)],
    s0: f64,
    s1: f64,
    mut y: f64,
    bucket: f64,
    ranges: &SeriesRanges,
) -> f64 {
    let class = if id == "closeup" { "closeup" } else { "strip" };
    let _ = write!(doc.body, "<g id=\"strip-{id}\" class=\"{class}\">");
    doc.text(PLOT_X0, y + 12.0, "lbl", title);
    let lane_top = y + MARKS_H;
    let bottom = if series.is_empty() {
        lane_top + LANE_H
    } else {
        lane_top + LANE_H + PANEL_GAP + 2.0 * PANEL_H + PANEL_GAP + 4.0 + VALID_H
    };
    let marks = draw_event_labels(doc, scene.events, s0, s1, y + 14.0, bottom);
    draw_lane_strip(doc, id, scene, s0, s1, lane_top, bucket);
    y = lane_top + LANE_H;
    if series.is_empty() {
        let xs = Scale::new(s0, s1, PLOT_X0, PLOT_X1);
        x_axis(doc, &xs, lane_top, y, "m", true);
        y += 20.0;
    } else {
        y = draw_series_block(
            doc,
            id,
            series,
            s0,
            s1,
            y + PANEL_GAP,
            ranges,
            bucket,
            &marks,
            &scene
                .gaps
                .iter()
                .map(|g| (f64::from(g.start), f64::from(g.end)))
                .collect::<Vec<_>>(),
            "m",
        );
    }
    doc.push("</g>");
    y + STRIP_GAP
}

pub(super) fn render_run(spec: &FieldSpec, options: &RunOptions, result: &RunResult) -> String {
    let field = Field::generate(spec, options.seed);
    let st = Straightener::new(&field.layout);
    let flat = flatten(&field, &st);
    let events = flatten_events(result, &field, &st);
    let trace = result.trace.as_deref().unwrap_or(&[]);
    let series = trace_series(trace, result, &field.layout);
    let path = true_path(trace, &series, &st);
    let length = f64::from(field.layout.length);
    let half = 0.5 * f64::from(spec.lane_width) + 0.42;

    let mut doc = Doc::new();
    // Header.
    open_header(&mut doc, result, "");
    let iv = &result.interventions;
    let per = result.distance_per_intervention_m.map_or_else(
        || "no interventions".to_string(),
        |d| format!("{d:.1} m per intervention"),
    );
    doc.text(
        PLOT_X0 - 70.0,
        52.0,
        "t2",
        &format!(
            "{:.1} m of {:.0} m driven autonomously{} \u{b7} {} interventions (gap {}, perception {}, control {}, bad start {}) \u{b7} {per}",
            result.distance_m,
            length,
            if result.end_of_lane > 0 { ", end of lane reached" } else { "" },
            iv.total,
            iv.gap,
            iv.perception,
            iv.control,
            iv.bad_start
        ),
    );
    doc.text(
        PLOT_X0 - 70.0,
        71.0,
        "t2",
        &format!(
            "RMSE d_left {:.3} m, d_right {:.3} m, heading {:.2}\u{b0} \u{b7} lane width within 5 cm {:.0} % \u{b7} {} scans, {:.0} s simulated",
            result.rmse.d_left,
            result.rmse.d_right,
            result.rmse.heading_deg,
            100.0 * result.lane_width_within_5cm,
            result.scans,
            result.sim_seconds
        ),
    );
    doc.push("</g>");

    let parts = strips(0.0, length, STRIP_TARGET_M);
    let bucket = (PLOT_X1 - PLOT_X0) * parts.len() as f64 * 2.0 / POINT_BUDGET as f64;
    let along = (PLOT_X1 - PLOT_X0) / (parts[0].1 - parts[0].0);
    let exaggeration = (LANE_H / (2.0 * half)) / along;

    // Legend: what this field has.
    let mut y = 98.0;
    doc.push("<g id=\"legend\">");
    let mut lane_items = vec![(Swatch::Dot("stk"), "stalks of the lane's rows")];
    let in_view = |d: f32| f64::from(d).abs() <= half;
    if flat.stalks.iter().any(|k| !k.own_row && in_view(k.d)) {
        lane_items.push((Swatch::Dot("stn"), "neighbouring rows"));
    }
    if flat.stalks.iter().any(|k| k.base.is_some()) {
        lane_items.push((Swatch::Dot("lod"), "lodged stalk (at scan height)"));
    }
    if !flat.leaves.is_empty() {
        lane_items.push((Swatch::Line("leaf"), "leaf"));
    }
    if !flat.weed_stems.is_empty() || !flat.weed_blades.is_empty() {
        lane_items.push((Swatch::Dot("weed"), "weeds and grass"));
    }
    if !flat.fallen.is_empty() {
        lane_items.push((Swatch::Line("fall"), "fallen stalk"));
    }
    if !field.layout.gaps().is_empty() {
        lane_items.push((Swatch::Band("gapz"), "gap"));
    }
    lane_items.push((Swatch::Line("ctr"), "lane centre"));
    if !path.is_empty() {
        lane_items.push((Swatch::Line("truth"), "true path (LiDAR)"));
        lane_items.push((Swatch::Thick("body"), "robot width"));
    }
    y = legend_row(&mut doc, y, "lane", &lane_items) + 22.0;
    y = interventions_row(
        &mut doc,
        y,
        false,
        ["hit a stalk", "left the lane", "stalled"],
    ) + 22.0;
    if !series.is_empty() {
        y = series_legend(&mut doc, y, true) + 22.0;
    }
    doc.text(
        PLOT_X0 - 70.0,
        y + 4.0,
        "sm",
        &format!(
            "Top-down views are straightened: distance along the lane across, offset from the centreline up (left up), lateral scale \u{d7}{exaggeration:.1}. Footprints show the robot where each intervention was called."
        ),
    );
    doc.push("</g>");
    y += 26.0;

    let ranges = series_ranges(&series);
    let scene = LaneScene {
        flat: &flat,
        gaps: field.layout.gaps(),
        half,
        path: &path,
        events: &events,
    };
    let strip_len = parts[0].1 - parts[0].0;
    // A close-up only where the strips are too coarse to show it.
    if let Some((s0, s1, title)) =
        close_up(&field, &series, length).filter(|(a, b, _)| b - a < 0.6 * strip_len)
    {
        let lateral = LANE_H / (2.0 * half);
        let along = (PLOT_X1 - PLOT_X0) / (s1 - s0);
        let title = format!(
            "Close-up: {title}, {s0:.1}\u{2013}{s1:.1} m (lateral scale \u{d7}{:.1})",
            lateral / along
        );
        y = draw_stretch(
            &mut doc, "closeup", &title, &scene, &series, s0, s1, y, 1.0, &ranges,
        );
        y += 10.0;
    }
    for (k, &(s0, s1)) in parts.iter().enumerate() {
        let id = (k + 1).to_string();
        let title = format!("{s0:.1}\u{2013}{s1:.1} m");
        y = draw_stretch(
            &mut doc, &id, &title, &scene, &series, s0, s1, y, bucket, &ranges,
        );
    }
    doc.finish(y)
}

/// Opens the header group with the title line of `result`: field, pipeline,
/// seed, then `extra` (empty, or ending in a separator), rate and speed.
pub(super) fn open_header(doc: &mut Doc, result: &RunResult, extra: &str) {
    doc.push("<g id=\"header\">");
    let title = format!(
        "{} \u{b7} {} \u{b7} seed {} \u{b7} {extra}{} Hz \u{b7} {} m/s",
        result.scenario, result.pipeline, result.seed, result.rate_hz, result.speed_mps
    );
    doc.text(PLOT_X0 - 70.0, 30.0, "t1", &title);
}
