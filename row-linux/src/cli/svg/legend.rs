//! Legend rows: a swatch and a label per item, wrapped to the page width.

use super::*;

/// Legend items: (kind, label), drawn in a row from `x` at `y`.
pub(super) enum Swatch {
    Dot(&'static str),
    Line(&'static str),
    Band(&'static str),
    /// A thick stroke of the class (the robot's width).
    #[cfg(feature = "sim")]
    Thick(&'static str),
    #[cfg(feature = "sim")]
    Cause(Cause),
    #[cfg(feature = "sim")]
    Trigger(Trigger),
}

/// Draws a legend row at `y`, wrapping onto further lines; returns the y
/// of the last line.
pub(super) fn legend_row(doc: &mut Doc, mut y: f64, title: &str, items: &[(Swatch, &str)]) -> f64 {
    doc.text(PLOT_X0 - 70.0, y + 4.0, "lbl", title);
    let mut x = PLOT_X0 + 20.0;
    for (swatch, label) in items {
        let w = 24.0 + text_width(label, 11.0) + 22.0;
        if x + w - 22.0 > PLOT_X1 && x > PLOT_X0 + 20.0 {
            x = PLOT_X0 + 20.0;
            y += 20.0;
        }
        match swatch {
            Swatch::Dot(class) => {
                let _ = write!(
                    doc.body,
                    "<path d=\"M{:.1} {y:.1}h0M{:.1} {y:.1}h0M{:.1} {y:.1}h0\" class=\"{class}\"/>",
                    x + 2.0,
                    x + 9.0,
                    x + 16.0
                );
            }
            Swatch::Line(class) => {
                let _ = write!(
                    doc.body,
                    "<path d=\"M{:.1} {:.1}L{:.1} {:.1}\" class=\"{class}\"/>",
                    x,
                    y + 3.0,
                    x + 18.0,
                    y - 3.0
                );
            }
            Swatch::Band(class) => doc.rect(x, y - 6.0, 18.0, 12.0, class),
            #[cfg(feature = "sim")]
            Swatch::Thick(class) => {
                let _ = write!(
                    doc.body,
                    "<path d=\"M{:.1} {y:.1}H{:.1}\" class=\"{class}\" stroke-width=\"12\"/>",
                    x + 6.0,
                    x + 12.0
                );
            }
            #[cfg(feature = "sim")]
            Swatch::Cause(c) => {
                let _ = write!(
                    doc.body,
                    "<circle cx=\"{:.1}\" cy=\"{y:.1}\" r=\"5.5\" fill=\"{}\"/>",
                    x + 9.0,
                    cause_colour(*c)
                );
            }
            #[cfg(feature = "sim")]
            Swatch::Trigger(t) => trigger_symbol(doc, *t, x + 9.0, y, "#555"),
        }
        doc.text(x + 24.0, y + 4.0, "", label);
        x += w;
    }
    y
}

pub(super) fn series_legend(doc: &mut Doc, y: f64, with_truth: bool) -> f64 {
    let mut items = Vec::new();
    if with_truth {
        items.push((Swatch::Line("truth"), "truth"));
    }
    items.push((
        Swatch::Dot("measured"),
        "measured (row finder, valid scans)",
    ));
    items.push((Swatch::Line("estimate"), "estimate (pipeline)"));
    items.push((Swatch::Band("inv"), "side invalid in that scan"));
    items.push((Swatch::Band("gapz"), "gap in the rows"));
    legend_row(doc, y, "series", &items)
}

/// The interventions' legend row at `y` (see [`legend_row`]): their causes,
/// the turn first when `with_turns`, then the triggers a page draws, with
/// the page's names for hitting a plant, leaving the lane and stalling.
#[cfg(feature = "sim")]
pub(super) fn interventions_row(
    doc: &mut Doc,
    y: f64,
    with_turns: bool,
    [hit, left, stalled]: [&str; 3],
) -> f64 {
    let causes = [
        (Cause::Turn, "turn"),
        (Cause::Gap, "gap"),
        (Cause::Perception, "perception"),
        (Cause::Control, "control"),
        (Cause::BadStart, "bad start"),
    ];
    let mut items: Vec<(Swatch, &str)> = causes
        .into_iter()
        .filter(|(cause, _)| with_turns || *cause != Cause::Turn)
        .map(|(cause, label)| (Swatch::Cause(cause), label))
        .collect();
    items.extend([
        (Swatch::Trigger(Trigger::Collision), hit),
        (Swatch::Trigger(Trigger::LeftLane), left),
        (Swatch::Trigger(Trigger::Heading), "heading > 45\u{b0}"),
        (Swatch::Trigger(Trigger::Stalled), stalled),
    ]);
    legend_row(doc, y, "interventions", &items)
}
