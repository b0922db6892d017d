//! The picture of a whole field (several lanes with headlands): an overview
//! of every row, the headlands and the LiDAR's path through every lane and
//! turn, the across-the-rows scale stretched so that lanes stay apart, and
//! close-ups of headland turns drawn to true scale.
//!
//! Everything is drawn in lane coordinates: distance along the rows
//! (`s`, metres, from the start of the first lane's rows) and lateral offset
//! from the first lane's centreline (`d`, metres, left of the first lane's
//! direction positive), so a curved field is drawn straightened.

use row_core::Instant;
use row_sim::{InterventionEvent, Robot, RunHooks, TruthSample};

use super::*;

/// One sample of the path of a run: where the LiDAR was at a scan.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PathSample {
    /// Simulated time, seconds.
    pub t: f64,
    /// World x of the LiDAR, metres.
    pub x: f32,
    /// World y of the LiDAR, metres.
    pub y: f32,
    /// World yaw of the LiDAR, radians.
    pub yaw: f32,
}

/// Run hooks that keep the LiDAR's true path (one sample per scan), for
/// [`write_field`].
#[derive(Clone, Debug, Default)]
pub struct PathRecorder {
    /// The samples, in time order.
    pub samples: Vec<PathSample>,
}

impl RunHooks for PathRecorder {
    fn on_truth(&mut self, stamp: Instant, truth: &TruthSample) {
        self.samples.push(PathSample {
            t: stamp.as_micros() as f64 * 1e-6,
            x: truth.x,
            y: truth.y,
            yaw: truth.yaw,
        });
    }
    fn on_intervention(&mut self, _event: &InterventionEvent) {}
}

/// Draws `result`, a run of the multi-lane field `spec` with `options`, to
/// `path` as SVG: the whole field from above with the path `samples` (from a
/// [`PathRecorder`] on the same run), the turns, the interventions, and
/// close-ups of turns.
pub fn write_field(
    path: &Path,
    spec: &FieldSpec,
    options: &RunOptions,
    result: &RunResult,
    samples: &[PathSample],
) -> Result<(), CliError> {
    let svg = render_field(spec, options, result, samples);
    write_file(path, &svg)
}

const FIELD_STYLE: &str = "<style>\
.hland{fill:#efe4c4}.rowz{fill:#f7f5ec}.fbound{fill:none;stroke:#9e8f6a;stroke-width:1;stroke-dasharray:5 4}\
.rowl{stroke:#2e7d32;stroke-width:1.6;stroke-linecap:round;fill:none}\
.plant{fill:#2e7d32}.stray{fill:#558b2f}.weedd{fill:#b5a000}\
.fpath{stroke:#0d47a1;stroke-width:1.4;stroke-linejoin:round;fill:none}\
.carry{stroke:#777;stroke-width:1;stroke-dasharray:3 3;fill:none}\
.tstart{fill:#0d47a1;stroke:#fff;stroke-width:0.8}.tend{fill:#fff;stroke:#0d47a1;stroke-width:1.6}\
.fp{fill:#3949ab;fill-opacity:0.06;stroke:#3949ab;stroke-opacity:0.45;stroke-width:0.8}\
.bar{stroke:#222;stroke-width:2}.cz{fill:none;stroke:#0d47a1;stroke-width:1;stroke-dasharray:2 2}\
.evl{font-size:10px;font-weight:bold}\
</style>";

/// Where the path leaves the rows for a headland and where it comes back.
#[derive(Clone, Debug)]
struct Turn {
    /// Index of the first sample outside the rows.
    start: usize,
    /// Index of the first sample back in the rows (`None`: the operator
    /// moved the robot first, or the run ended).
    end: Option<usize>,
    /// In the far headland (past the rows' end) rather than the near one.
    far: bool,
    /// Interventions (indices into the events) during it.
    events: Vec<usize>,
}

/// A sample in lane coordinates.
#[derive(Clone, Copy, Debug)]
pub(super) struct Pt {
    t: f64,
    s: f64,
    d: f64,
    /// World pose, for footprints.
    x: f32,
    y: f32,
    yaw: f32,
    /// The operator moved the robot (or the path jumped) before this sample.
    restart: bool,
}

fn project_path(samples: &[PathSample], layout: &Layout, events: &[InterventionEvent]) -> Vec<Pt> {
    let mut hint = 0.0f32;
    let mut next_event = 0;
    let mut out: Vec<Pt> = Vec::with_capacity(samples.len());
    for p in samples {
        let (s, d) = layout.project(p.x, p.y, hint);
        if !(s.is_finite() && d.is_finite()) {
            continue;
        }
        hint = s;
        let mut restart = false;
        while next_event < events.len() && events[next_event].time_s < p.t {
            restart = true;
            next_event += 1;
        }
        if let Some(prev) = out.last() {
            let jump = (f64::from(p.x - prev.x)).hypot(f64::from(p.y - prev.y));
            if jump > 0.3 {
                restart = true;
            }
        }
        out.push(Pt {
            t: p.t,
            s: f64::from(s),
            d: f64::from(d),
            x: p.x,
            y: p.y,
            yaw: p.yaw,
            restart,
        });
    }
    out
}

fn find_turns(pts: &[Pt], length: f64, events: &[InterventionEvent]) -> Vec<Turn> {
    let inside = |p: &Pt| p.s >= 0.0 && p.s <= length;
    let mut turns: Vec<Turn> = Vec::new();
    let mut open: Option<Turn> = None;
    for (i, p) in pts.iter().enumerate() {
        if p.restart {
            if let Some(t) = open.take() {
                turns.push(t);
            }
        }
        match (&mut open, inside(p)) {
            (None, false) if i > 0 && !p.restart && inside(&pts[i - 1]) => {
                open = Some(Turn {
                    start: i,
                    end: None,
                    far: p.s > length,
                    events: Vec::new(),
                });
            }
            (Some(t), true) => {
                t.end = Some(i);
                if let Some(t) = open.take() {
                    turns.push(t);
                }
            }
            _ => {}
        }
    }
    if let Some(t) = open.take() {
        turns.push(t);
    }
    // Interventions from the turn's start to a little after its end (the
    // way into the lane belongs to the turn).
    for t in &mut turns {
        let t0 = pts[t.start].t;
        let t1 = t.end.map_or(f64::INFINITY, |e| pts[e].t + 3.0);
        t.events = events
            .iter()
            .enumerate()
            .filter(|(_, e)| e.time_s >= t0 && e.time_s <= t1 && e.cause == Cause::Turn)
            .map(|(k, _)| k)
            .collect();
    }
    turns
}

/// A 2D map from lane coordinates to the page: `s` across, `d` up.
#[derive(Clone, Copy, Debug)]
struct View {
    xs: Scale,
    /// `d` to y: the top of the view is `d1`.
    d1: f64,
    y0: f64,
    py: f64,
}

impl View {
    fn x(&self, s: f64) -> f64 {
        self.xs.at(s)
    }
    fn y(&self, d: f64) -> f64 {
        self.y0 + (self.d1 - d) * self.py
    }
}

/// Polyline path data of `pts` in `view`, broken at restarts, dropping
/// points closer than `min_px` to the last one kept.
fn path_data(pts: &[Pt], view: &View, min_px: f64) -> String {
    let mut d = String::new();
    let mut last: Option<(f64, f64)> = None;
    for (i, p) in pts.iter().enumerate() {
        let (x, y) = (view.x(p.s), view.y(p.d));
        let is_last = i + 1 == pts.len() || pts[i + 1].restart;
        match last {
            Some((lx, ly)) if !p.restart => {
                if (x - lx).hypot(y - ly) >= min_px || is_last {
                    let _ = write!(d, "L{x:.1} {y:.1}");
                    last = Some((x, y));
                }
            }
            _ => {
                let _ = write!(d, "M{x:.1} {y:.1}");
                last = Some((x, y));
            }
        }
    }
    d
}

/// The operator's carries: from the last sample before a restart to the
/// first after it, dashed.
fn carry_data(pts: &[Pt], view: &View) -> String {
    let mut d = String::new();
    for w in pts.windows(2) {
        if w[1].restart {
            let _ = write!(
                d,
                "M{:.1} {:.1}L{:.1} {:.1}",
                view.x(w[0].s),
                view.y(w[0].d),
                view.x(w[1].s),
                view.y(w[1].d)
            );
        }
    }
    d
}

/// Plants in lane coordinates, by row (`row`, `s`, `d`, radius).
fn project_plants(field: &Field) -> Vec<(i32, f64, f64, f64)> {
    let mut hint = 0.0f32;
    field
        .stalks
        .iter()
        .filter_map(|k| {
            let (s, d) = field.layout.project(k.base.x, k.base.y, hint);
            (s.is_finite() && d.is_finite()).then(|| {
                hint = s;
                (k.row, f64::from(s), f64::from(d), f64::from(k.base.r))
            })
        })
        .collect()
}

fn ordinal(n: usize) -> String {
    let suffix = match (n % 10, n % 100) {
        (1, x) if x != 11 => "st",
        (2, x) if x != 12 => "nd",
        (3, x) if x != 13 => "rd",
        _ => "th",
    };
    format!("{n}{suffix}")
}

/// Lane index of a lateral offset.
fn lane_of(d: f64, lw: f64) -> i64 {
    (d / lw).round() as i64
}

fn event_label(e: &InterventionEvent) -> String {
    format!("{} ({})", cause_name(e.cause), trigger_name(e.trigger))
}

#[allow(clippy::too_many_lines)]
pub(super) fn render_field(
    spec: &FieldSpec,
    options: &RunOptions,
    result: &RunResult,
    samples: &[PathSample],
) -> String {
    let field = Field::generate(spec, options.seed);
    let layout = &field.layout;
    let length = f64::from(spec.length);
    let headland = f64::from(spec.headland);
    let lw = f64::from(spec.lane_width);
    let lanes = spec.lanes.max(1);
    // Lanes counted to the left of the first (negative to its right).
    let (low, high) = layout.lane_range;
    let events = &result.events;
    let pts = project_path(samples, layout, events);
    let turns = find_turns(&pts, length, events);
    let plants = project_plants(&field);

    let mut doc = Doc::new();
    doc.push(FIELD_STYLE);

    // Header.
    open_header(
        &mut doc,
        result,
        &format!("{lanes} lanes of {length:.0} m \u{b7} "),
    );
    let iv = &result.interventions;
    let mean_turn = if result.turn_seconds.is_empty() {
        "no turn done".to_string()
    } else {
        format!(
            "{:.1} s per done turn",
            result.turn_seconds.iter().sum::<f64>() / result.turn_seconds.len() as f64
        )
    };
    doc.text(
        PLOT_X0 - 70.0,
        52.0,
        "t2",
        &format!(
            "{} of {} lanes completed \u{b7} turns: {} done, {} needed the operator \u{b7} {mean_turn} \u{b7} {} intervention{} (turn {}, gap {}, perception {}, control {}, bad start {})",
            result.lanes_completed,
            lanes,
            result.turns.done,
            result.turns.failed,
            iv.total,
            if iv.total == 1 { "" } else { "s" },
            iv.turn,
            iv.gap,
            iv.perception,
            iv.control,
            iv.bad_start
        ),
    );
    let overshoot = result
        .end_of_row_overshoot_m
        .max
        .map_or_else(|| "no row end".to_string(), |m| format!("{m:.2} m"));
    doc.text(
        PLOT_X0 - 70.0,
        71.0,
        "t2",
        &format!(
            "{:.1} m driven autonomously in the rows \u{b7} largest row-end overshoot {overshoot} \u{b7} {} row ends declared early \u{b7} RMSE heading {:.2}\u{b0} \u{b7} {:.0} s simulated",
            result.distance_m,
            result.row_ends_early,
            result.rmse.heading_deg,
            result.sim_seconds
        ),
    );
    doc.push("</g>");

    // Legend.
    let mut y = 98.0;
    doc.push("<g id=\"legend\">");
    let mut items = vec![
        (Swatch::Line("rowl"), "row (plants; breaks are gaps)"),
        (Swatch::Band("hland"), "headland"),
        (Swatch::Line("fpath"), "path of the LiDAR"),
        (Swatch::Line("carry"), "carried by the operator"),
    ];
    if !field.layout.gaps().is_empty() {
        items.push((Swatch::Band("gapz"), "gap across the rows"));
    }
    y = legend_row(&mut doc, y, "field", &items);
    // Turn marks (drawn by hand: the legend has no circle swatch of a class).
    let x = PLOT_X1 - 330.0;
    let _ = write!(
        doc.body,
        "<circle cx=\"{:.1}\" cy=\"{y:.1}\" r=\"4\" class=\"tstart\"/>",
        x
    );
    doc.text(x + 9.0, y + 4.0, "", "leaves the rows");
    let _ = write!(
        doc.body,
        "<circle cx=\"{:.1}\" cy=\"{y:.1}\" r=\"4\" class=\"tend\"/>",
        x + 130.0
    );
    doc.text(x + 139.0, y + 4.0, "", "back in the rows");
    y += 22.0;
    let triggers = [
        "hit a plant",
        "left the lane / headland",
        "stalled / turn given up",
    ];
    y = interventions_row(&mut doc, y, true, triggers) + 22.0;
    doc.push("</g>");

    // Overview.
    let s0 = f64::from(layout.begin) - headland - 0.6;
    let s1 = length + headland + 0.6;
    let d0 = (f64::from(low) - 1.5) * lw - 0.15;
    let d1 = (f64::from(high) + 1.5) * lw + 0.15;
    let lane_px = (440.0 / (f64::from(lanes) + 2.0)).clamp(30.0, 70.0);
    let py = lane_px / lw;
    let xs = Scale::new(s0, s1, PLOT_X0, PLOT_X1);
    let stretch = py / xs.gain();
    doc.text(
        PLOT_X0 - 70.0,
        y + 4.0,
        "lbl",
        &format!(
            "The whole field from above: along the rows across, across the rows up (stretched \u{d7}{stretch:.1}){}",
            if !spec.curves.is_empty() {
                ", straightened"
            } else {
                ""
            }
        ),
    );
    y += 22.0;
    let view = View { xs, d1, y0: y, py };
    let (top, bottom) = (view.y(d1), view.y(d0));
    doc.push("<g id=\"overview\">");
    doc.rect(
        view.x(-headland),
        view.y(d1 - 0.15),
        view.x(0.0) - view.x(-headland),
        view.y(d0 + 0.15) - view.y(d1 - 0.15),
        "hland",
    );
    doc.rect(
        view.x(length),
        view.y(d1 - 0.15),
        view.x(length + headland) - view.x(length),
        view.y(d0 + 0.15) - view.y(d1 - 0.15),
        "hland",
    );
    doc.rect(
        view.x(0.0),
        view.y(d1 - 0.15),
        view.x(length) - view.x(0.0),
        view.y(d0 + 0.15) - view.y(d1 - 0.15),
        "rowz",
    );
    doc.rect(
        view.x(-headland),
        view.y(d1 - 0.15),
        view.x(length + headland) - view.x(-headland),
        view.y(d0 + 0.15) - view.y(d1 - 0.15),
        "fbound",
    );
    for g in field.layout.gaps() {
        let (a, b) = (view.x(f64::from(g.start)), view.x(f64::from(g.end)));
        doc.rect(a, top, (b - a).max(1.0), bottom - top, "gapz");
    }
    doc.text(view.x(-0.5 * headland), top - 4.0, "sm mid", "headland");
    doc.text(
        view.x(length + 0.5 * headland),
        top - 4.0,
        "sm mid",
        "headland",
    );
    draw_rows_overview(&mut doc, &plants, &view);
    draw_loose_plants(&mut doc, &field, &plants, &view, 1.2);
    // Lanes: number, and the direction and order driven.
    let mut order: Vec<(i64, f64, f64)> = Vec::new(); // lane, first time, direction
    for w in pts.windows(2) {
        let (a, b) = (&w[0], &w[1]);
        if b.restart || a.s < 0.0 || a.s > length {
            continue;
        }
        let lane = lane_of(a.d, lw);
        match order.iter_mut().find(|o| o.0 == lane) {
            Some(o) => o.2 += b.s - a.s,
            None => order.push((lane, a.t, b.s - a.s)),
        }
    }
    order.sort_by(|a, b| a.1.total_cmp(&b.1));
    for k in i64::from(low)..=i64::from(high) {
        let yc = view.y(k as f64 * lw);
        let (label, arrow) = match order.iter().position(|o| o.0 == k) {
            Some(i) => (
                format!("lane {k}"),
                format!(
                    "{} {}",
                    ordinal(i + 1),
                    if order[i].2 >= 0.0 {
                        "\u{2192}"
                    } else {
                        "\u{2190}"
                    }
                ),
            ),
            None => (format!("lane {k}"), "not driven".to_string()),
        };
        doc.text(PLOT_X0 - 8.0, yc - 1.0, "lbl end", &label);
        doc.text(PLOT_X0 - 8.0, yc + 10.0, "xs end", &arrow);
    }
    let _ = write!(
        doc.body,
        "<path d=\"{}\" class=\"carry\"/><path d=\"{}\" class=\"fpath\"/>",
        carry_data(&pts, &view),
        path_data(&pts, &view, 1.5)
    );
    draw_turn_marks(&mut doc, &pts, &turns, &view, 3.5);
    let numbered: Vec<(usize, InterventionEvent)> = events.iter().copied().enumerate().collect();
    draw_field_events(&mut doc, &numbered, layout, &view, true);
    // Distance ticks along the bottom.
    let step = nice_step(length, 10.0);
    let mut s = 0.0;
    while s <= length + 1e-6 {
        let x = view.x(s);
        doc.line(x, bottom, x, bottom + 4.0, "tick");
        doc.text(x, bottom + 15.0, "xs mid", &format!("{s:.0}"));
        s += step;
    }
    doc.text(PLOT_X0 - 8.0, bottom + 15.0, "xs end", "m");
    doc.push("</g>");
    y = bottom + 26.0;

    // Scale bars.
    doc.push("<g id=\"scale\">");
    let bar_m = nice_step(length, 8.0);
    let bx = PLOT_X0;
    doc.line(bx, y + 8.0, bx + bar_m * xs.gain(), y + 8.0, "bar");
    doc.text(
        bx + 0.5 * bar_m * xs.gain(),
        y + 22.0,
        "sm mid",
        &format!("{bar_m:.0} m along"),
    );
    let vx = bx + bar_m * xs.gain() + 40.0;
    doc.line(vx, y, vx, y + py, "bar");
    doc.text(vx + 6.0, y + 0.5 * py + 4.0, "sm", "1 m across");
    doc.text(
        vx + 90.0,
        y + 12.0,
        "sm",
        &format!(
            "rows {lw:.2} m apart, headlands {headland:.1} m deep; dashed: where the body must stay (one lane width beside the outer rows)"
        ),
    );
    doc.push("</g>");
    y += py.max(26.0) + 16.0;

    // Interventions, listed.
    if !events.is_empty() {
        doc.push("<g id=\"events\">");
        doc.text(PLOT_X0 - 70.0, y + 4.0, "lbl", "interventions");
        let col_w = 430.0;
        let cols = 3usize;
        let mut hint = 0.0f32;
        for (k, e) in events.iter().enumerate() {
            let (s, d) = layout.project(e.x, e.y, hint);
            hint = s;
            let (c, r) = (k % cols, k / cols);
            let x = PLOT_X0 + 20.0 + c as f64 * col_w;
            let yy = y + r as f64 * 16.0;
            let _ = write!(
                doc.body,
                "<circle cx=\"{:.1}\" cy=\"{yy:.1}\" r=\"4.5\" fill=\"{}\"/>",
                x,
                cause_colour(e.cause)
            );
            doc.text(
                x + 9.0,
                yy + 4.0,
                "",
                &format!(
                    "{}: lane {}, {:.1} m, {:.0} s \u{2014} {}",
                    k + 1,
                    lane_of(f64::from(d), lw),
                    s,
                    e.time_s,
                    event_label(e)
                ),
            );
        }
        y += (events.len().div_ceil(cols)) as f64 * 16.0 + 14.0;
        doc.push("</g>");
    }

    // Close-ups of turns, true scale.
    let picks = pick_close_ups(&turns);
    if !picks.is_empty() {
        y += 8.0;
        let gap = 24.0;
        let panel_w = (PLOT_X1 - PLOT_X0 - gap * (picks.len() as f64 - 1.0)) / picks.len() as f64;
        let mut bottom_max = y;
        for (i, (ti, why)) in picks.iter().enumerate() {
            let turn = &turns[*ti];
            let x0 = PLOT_X0 + i as f64 * (panel_w + gap);
            let b = draw_turn_close_up(
                &mut doc,
                &field,
                &plants,
                &pts,
                &turns,
                turn,
                events,
                why,
                x0,
                panel_w,
                y,
                i + 1,
            );
            bottom_max = bottom_max.max(b);
        }
        y = bottom_max + 10.0;
    }
    doc.finish(y + 10.0)
}

/// Rows as lines through their plants, broken where plants are more than
/// 0.5 m apart (a gap or a missing stretch).
fn draw_rows_overview(doc: &mut Doc, plants: &[(i32, f64, f64, f64)], view: &View) {
    let mut rows: Vec<i32> = plants.iter().map(|p| p.0).filter(|&r| r != 0).collect();
    rows.sort_unstable();
    rows.dedup();
    doc.push("<g id=\"rows\">");
    for row in rows {
        let mut pts: Vec<(f64, f64)> = plants
            .iter()
            .filter(|p| p.0 == row)
            .map(|p| (p.1, p.2))
            .collect();
        pts.sort_by(|a, b| a.0.total_cmp(&b.0));
        // Plants averaged over bins a few pixels wide (a row's plants
        // scatter by centimetres: drawn one by one at this scale the line
        // would zigzag); a run breaks where plants are more than 0.5 m apart.
        let bin_m = 4.0 / view.xs.gain();
        let mut d = String::new();
        let mut run: Vec<(f64, f64)> = Vec::new();
        let mut bin = (0.0f64, 0.0f64, 0u32, f64::NEG_INFINITY); // sum s, sum d, count, start
        let mut prev_s = f64::NEG_INFINITY;
        let flush_run = |run: &mut Vec<(f64, f64)>, d: &mut String| {
            for (k, &(s, dd)) in run.iter().enumerate() {
                let (x, y) = (view.x(s), view.y(dd));
                let _ = write!(d, "{}{x:.1} {y:.1}", if k == 0 { "M" } else { "L" });
            }
            if run.len() == 1 {
                d.push_str("h0.1");
            }
            run.clear();
        };
        for &(s, dd) in &pts {
            if s - prev_s > 0.5 || s - bin.3 > bin_m {
                if bin.2 > 0 {
                    let n = f64::from(bin.2);
                    run.push((bin.0 / n, bin.1 / n));
                }
                if s - prev_s > 0.5 {
                    flush_run(&mut run, &mut d);
                }
                bin = (0.0, 0.0, 0, s);
            }
            bin.0 += s;
            bin.1 += dd;
            bin.2 += 1;
            prev_s = s;
        }
        if bin.2 > 0 {
            let n = f64::from(bin.2);
            run.push((bin.0 / n, bin.1 / n));
        }
        flush_run(&mut run, &mut d);
        let _ = write!(
            doc.body,
            "<path d=\"{d}\" class=\"rowl\" data-row=\"{row}\"/>"
        );
    }
    doc.push("</g>");
}

/// Stray plants in the headlands and weeds there, as dots (one per pixel
/// at most).
fn draw_loose_plants(
    doc: &mut Doc,
    field: &Field,
    plants: &[(i32, f64, f64, f64)],
    view: &View,
    r: f64,
) {
    let length = f64::from(field.spec.length);
    let mut seen = std::collections::HashSet::new();
    let mut d = String::new();
    for p in plants.iter().filter(|p| p.0 == 0) {
        let (x, y) = (view.x(p.1), view.y(p.2));
        if seen.insert(((x * 0.5) as i64, (y * 0.5) as i64)) {
            let _ = write!(
                doc.body,
                "<circle cx=\"{x:.1}\" cy=\"{y:.1}\" r=\"{:.1}\" class=\"stray\"/>",
                r + 0.8
            );
        }
    }
    let mut hint = 0.0f32;
    for w in &field.weed_stems {
        let (s, dd) = field.layout.project(w.x, w.y, hint);
        if !(s.is_finite() && dd.is_finite()) {
            continue;
        }
        hint = s;
        let s = f64::from(s);
        if s >= 0.0 && s <= length {
            continue;
        }
        let (x, y) = (view.x(s), view.y(f64::from(dd)));
        if seen.insert(((x * 0.5) as i64, (y * 0.5) as i64)) {
            let _ = write!(d, "M{x:.1} {y:.1}h0.1");
        }
    }
    if !d.is_empty() {
        let _ = write!(
            doc.body,
            "<path d=\"{d}\" class=\"weed\" stroke-width=\"{:.1}\"/>",
            2.0 * r
        );
    }
}

fn draw_turn_marks(doc: &mut Doc, pts: &[Pt], turns: &[Turn], view: &View, r: f64) {
    doc.push("<g class=\"turns\">");
    for t in turns {
        let p = &pts[t.start];
        let _ = write!(
            doc.body,
            "<circle cx=\"{:.1}\" cy=\"{:.1}\" r=\"{r:.1}\" class=\"tstart\"/>",
            view.x(p.s),
            view.y(p.d)
        );
        if let Some(e) = t.end {
            let p = &pts[e];
            let _ = write!(
                doc.body,
                "<circle cx=\"{:.1}\" cy=\"{:.1}\" r=\"{r:.1}\" class=\"tend\"/>",
                view.x(p.s),
                view.y(p.d)
            );
        }
    }
    doc.push("</g>");
}

/// Intervention symbols (trigger shape, cause colour), numbered; with
/// `labels`, the cause written beside each.
fn draw_field_events(
    doc: &mut Doc,
    events: &[(usize, InterventionEvent)],
    layout: &Layout,
    view: &View,
    labels: bool,
) {
    doc.push("<g id=\"interventions\">");
    let mut hint = 0.0f32;
    let mut placed: Vec<(f64, f64, f64)> = Vec::new(); // label boxes: x0, x1, y
    for (k, e) in events {
        let (s, d) = layout.project(e.x, e.y, hint);
        hint = s;
        let (x, y) = (view.x(f64::from(s)), view.y(f64::from(d)));
        let _ = write!(
            doc.body,
            "<g class=\"event\" data-cause=\"{}\">",
            cause_name(e.cause)
        );
        trigger_symbol(doc, e.trigger, x, y, cause_colour(e.cause));
        let label = if labels {
            format!("{} {}", k + 1, cause_name(e.cause))
        } else {
            format!("{}", k + 1)
        };
        let w = bold_width(&label, 10.0);
        // Above the mark, else below, else further up, avoiding labels
        // already placed.
        let candidates = [y - 9.0, y + 17.0, y - 21.0, y + 29.0, y - 33.0];
        let ly = candidates
            .iter()
            .copied()
            .find(|&cy| {
                !placed
                    .iter()
                    .any(|&(a, b, py)| (py - cy).abs() < 11.0 && x + 2.0 + w > a && x - 2.0 < b)
            })
            .unwrap_or(candidates[0]);
        placed.push((x - 2.0, x + 2.0 + w, ly));
        let _ = write!(
            doc.body,
            "<text x=\"{:.1}\" y=\"{ly:.1}\" class=\"evl\" style=\"fill:{}\" stroke=\"#fff\" stroke-width=\"2.5\" paint-order=\"stroke\">{}</text></g>",
            x - 3.0,
            cause_colour(e.cause),
            escape(&label)
        );
    }
    doc.push("</g>");
}

/// The turns worth a close-up: the first that needed the operator (if
/// any), and the first turn done cleanly at the other end of the field (or
/// the first turn).
fn pick_close_ups(turns: &[Turn]) -> Vec<(usize, String)> {
    let mut out: Vec<(usize, String)> = Vec::new();
    let failed = turns
        .iter()
        .position(|t| !t.events.is_empty() || t.end.is_none());
    let clean = |far: Option<bool>| {
        turns.iter().position(|t| {
            t.events.is_empty() && t.end.is_some() && far.map_or(true, |f| t.far == f)
        })
    };
    match failed {
        Some(f) => {
            out.push((f, "the first turn that needed the operator".into()));
            if let Some(c) = clean(None) {
                out.push((c, "the first turn done without help".into()));
            }
        }
        None => {
            if let Some(c) = clean(None) {
                out.push((c, "the first turn".into()));
                if let Some(d) = clean(Some(!turns[c].far)) {
                    out.push((d, "the first turn at the other end".into()));
                }
            }
        }
    }
    out
}

/// One turn at true scale in a panel `w` wide at `(x0, y0)`; returns the y
/// below it.
#[allow(clippy::too_many_arguments)]
fn draw_turn_close_up(
    doc: &mut Doc,
    field: &Field,
    plants: &[(i32, f64, f64, f64)],
    pts: &[Pt],
    turns: &[Turn],
    turn: &Turn,
    events: &[InterventionEvent],
    why: &str,
    x0: f64,
    w: f64,
    y0: f64,
    number: usize,
) -> f64 {
    let spec = &field.spec;
    let length = f64::from(spec.length);
    let headland = f64::from(spec.headland);
    let lw = f64::from(spec.lane_width);
    // The samples of the turn and a little around it.
    let t0 = pts[turn.start].t - 4.0;
    let t1 = turn.end.map_or(f64::INFINITY, |e| pts[e].t + 4.0);
    let near: Vec<Pt> = pts
        .iter()
        .copied()
        .filter(|p| p.t >= t0 && p.t <= t1)
        .filter(|p| {
            if turn.far {
                p.s > length - 4.5
            } else {
                p.s < 4.5
            }
        })
        .collect();
    let (mut dmin, mut dmax) = (f64::INFINITY, f64::NEG_INFINITY);
    for p in &near {
        dmin = dmin.min(p.d);
        dmax = dmax.max(p.d);
    }
    if !dmin.is_finite() {
        return y0;
    }
    let (low, high) = field.layout.lane_range;
    let fd0 = (f64::from(low) - 1.5) * lw;
    let fd1 = (f64::from(high) + 1.5) * lw;
    let d0 = (dmin - 0.9 * lw).max(fd0 - 0.1);
    let d1 = (dmax + 0.9 * lw).min(fd1 + 0.1);
    let (s0, s1) = if turn.far {
        (length - 3.5, length + headland + 0.3)
    } else {
        (-headland - 0.3, 3.5)
    };
    let max_h = 380.0;
    let gain = (w / (s1 - s0)).min(max_h / (d1 - d0));
    let pw = gain * (s1 - s0);
    let ph = gain * (d1 - d0);
    let title_h = 34.0;
    // Far-end turns read left to right into the headland; near-end ones
    // are drawn as they lie (headland on the left).
    let view = View {
        xs: Scale::new(s0, s1, x0, x0 + pw),
        d1,
        y0: y0 + title_h,
        py: gain,
    };
    let id = format!("turn-{number}");
    let _ = write!(doc.body, "<g id=\"{id}\" class=\"closeup\">");
    let lanes_txt = {
        let a = lane_of(pts[turn.start].d, lw);
        match turn.end {
            Some(e) => format!("lane {a} \u{2192} lane {}", lane_of(pts[e].d, lw)),
            None => format!("from lane {a}"),
        }
    };
    let n = turns
        .iter()
        .position(|t| t.start == turn.start)
        .map_or(0, |i| i + 1);
    doc.text(
        x0,
        y0 + 12.0,
        "lbl",
        &format!(
            "Close-up {number}: {why} ({} turn, {lanes_txt}, at {:.0} s)",
            ordinal(n),
            pts[turn.start].t
        ),
    );
    doc.text(
        x0,
        y0 + 26.0,
        "sm",
        &format!(
            "true scale; the robot's {:.2} \u{d7} {:.2} m footprint every second",
            LENGTH, WIDTH
        ),
    );
    let clip = doc.clip(x0, view.y0, pw, ph);
    let _ = write!(doc.body, "<g clip-path=\"url(#{clip})\">");
    // Ground, headland and field boundary.
    doc.rect(x0, view.y0, pw, ph, "rowz");
    let (ha, hb) = if turn.far {
        (length, length + headland)
    } else {
        (-headland, 0.0)
    };
    doc.rect(
        view.x(ha),
        view.y(fd1),
        view.x(hb) - view.x(ha),
        view.y(fd0) - view.y(fd1),
        "hland",
    );
    doc.rect(
        view.x(-headland),
        view.y(fd1),
        view.x(length + headland) - view.x(-headland),
        view.y(fd0) - view.y(fd1),
        "fbound",
    );
    for g in field.layout.gaps() {
        let (a, b) = (view.x(f64::from(g.start)), view.x(f64::from(g.end)));
        if b > x0 && a < x0 + pw {
            doc.rect(a, view.y0, (b - a).max(1.0), ph, "gapz");
        }
    }
    // Plants at their size.
    let in_view = |s: f64, d: f64| s >= s0 - 0.2 && s <= s1 + 0.2 && d >= d0 - 0.2 && d <= d1 + 0.2;
    for p in plants.iter().filter(|p| in_view(p.1, p.2)) {
        let _ = write!(
            doc.body,
            "<circle cx=\"{:.1}\" cy=\"{:.1}\" r=\"{:.1}\" class=\"{}\"/>",
            view.x(p.1),
            view.y(p.2),
            (p.3 * gain).max(1.6),
            if p.0 == 0 { "stray" } else { "plant" }
        );
    }
    let mut hint = 0.0f32;
    let mut weeds = String::new();
    for c in &field.weed_stems {
        let (s, d) = field.layout.project(c.x, c.y, hint);
        if !(s.is_finite() && d.is_finite()) {
            continue;
        }
        hint = s;
        let (s, d) = (f64::from(s), f64::from(d));
        if in_view(s, d) {
            let _ = write!(weeds, "M{:.1} {:.1}h0.1", view.x(s), view.y(d));
        }
    }
    if !weeds.is_empty() {
        let _ = write!(doc.body, "<path d=\"{weeds}\" class=\"weed\"/>");
    }
    for (segs, class) in [(&field.fallen, "fall"), (&field.leaves, "leaf")] {
        let mut dd = String::new();
        let mut hint = 0.0f32;
        for sgm in segs.iter() {
            let (sa, da) = field.layout.project(sgm.ax, sgm.ay, hint);
            let (sb, db) = field.layout.project(sgm.bx, sgm.by, sa);
            if !(sa.is_finite() && sb.is_finite() && da.is_finite() && db.is_finite()) {
                continue;
            }
            hint = sa;
            let (sa, da, sb, db) = (f64::from(sa), f64::from(da), f64::from(sb), f64::from(db));
            if in_view(sa, da) || in_view(sb, db) {
                let _ = write!(
                    dd,
                    "M{:.1} {:.1}L{:.1} {:.1}",
                    view.x(sa),
                    view.y(da),
                    view.x(sb),
                    view.y(db)
                );
            }
        }
        if !dd.is_empty() {
            let _ = write!(doc.body, "<path d=\"{dd}\" class=\"{class}\"/>");
        }
    }
    // Footprints every second, then the path and marks.
    let mut next_t = f64::NEG_INFINITY;
    for p in &near {
        if p.t < next_t && !p.restart {
            continue;
        }
        next_t = p.t + 1.0;
        let (cx, cy) = Robot::centre_for_lidar(p.x, p.y, p.yaw);
        let (ux, uy) = (p.yaw.cos(), p.yaw.sin());
        let corners = [(1.0f32, 1.0f32), (1.0, -1.0), (-1.0, -1.0), (-1.0, 1.0)].map(|(a, b)| {
            let (u, v) = (a * 0.5 * LENGTH, b * 0.5 * WIDTH);
            (cx + u * ux - v * uy, cy + u * uy + v * ux)
        });
        let mut dd = String::new();
        let mut hint = p.s as f32;
        for (k, (x, y)) in corners.iter().enumerate() {
            let (s, d) = field.layout.project(*x, *y, hint);
            hint = s;
            let _ = write!(
                dd,
                "{}{:.1} {:.1}",
                if k == 0 { "M" } else { "L" },
                view.x(f64::from(s)),
                view.y(f64::from(d))
            );
        }
        let _ = write!(doc.body, "<path d=\"{dd}Z\" class=\"fp\"/>");
    }
    let _ = write!(
        doc.body,
        "<path d=\"{}\" class=\"carry\"/><path d=\"{}\" class=\"fpath\"/>",
        carry_data(&near, &view),
        path_data(&near, &view, 1.0)
    );
    draw_turn_marks(doc, pts, std::slice::from_ref(turn), &view, 4.5);
    let shown: Vec<(usize, InterventionEvent)> = events
        .iter()
        .copied()
        .enumerate()
        .filter(|(_, e)| e.time_s >= t0 && e.time_s <= t1)
        .collect();
    draw_field_events(doc, &shown, &field.layout, &view, true);
    doc.push("</g>");
    doc.rect(x0, view.y0, pw, ph, "frame");
    // Lane numbers at the edge, a 1 m bar.
    for k in i64::from(field.layout.lane_range.0)..=i64::from(field.layout.lane_range.1) {
        let d = k as f64 * lw;
        if d > d0 + 0.1 && d < d1 - 0.1 {
            let x = if turn.far { x0 + 4.0 } else { x0 + pw - 4.0 };
            let class = if turn.far { "sm" } else { "sm end" };
            doc.text(x, view.y(d) + 4.0, class, &format!("lane {k}"));
        }
    }
    let by = view.y0 + ph + 14.0;
    doc.line(x0, by, x0 + gain, by, "bar");
    doc.text(x0 + gain + 6.0, by + 4.0, "sm", "1 m");
    doc.push("</g>");
    by + 10.0
}

/// A path sample in lane coordinates, for tests.
#[cfg(test)]
pub(super) fn test_point(t: f64, s: f64, d: f64, restart: bool) -> Pt {
    Pt {
        t,
        s,
        d,
        x: s as f32,
        y: d as f32,
        yaw: 0.0,
        restart,
    }
}

/// The turns of `pts` as (in the far headland, came back into the rows).
#[cfg(test)]
pub(super) fn test_turns(pts: &[Pt], length: f64) -> Vec<(bool, bool)> {
    find_turns(pts, length, &[])
        .iter()
        .map(|t| (t.far, t.end.is_some()))
        .collect()
}
