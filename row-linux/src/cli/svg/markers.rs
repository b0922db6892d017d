//! How interventions are marked: a colour per cause, a symbol per trigger.

use super::*;

pub(super) fn cause_name(c: Cause) -> &'static str {
    match c {
        Cause::BadStart => "bad start",
        Cause::Gap => "gap",
        Cause::Perception => "perception",
        Cause::Control => "control",
        Cause::Turn => "turn",
    }
}

pub(super) fn cause_colour(c: Cause) -> &'static str {
    match c {
        Cause::BadStart => "#546e7a",
        Cause::Gap => "#d32f2f",
        Cause::Perception => "#7b1fa2",
        Cause::Control => "#00897b",
        Cause::Turn => "#f57c00",
    }
}

pub(super) fn trigger_name(t: Trigger) -> &'static str {
    match t {
        Trigger::Collision => "hit a stalk",
        Trigger::LeftLane => "left the lane",
        Trigger::Heading => "heading > 45\u{b0}",
        Trigger::Stalled => "stalled",
        Trigger::RowEndEarly => "row end declared early",
    }
}

/// A symbol for `trigger` centred on `(x, y)`, filled and stroked in `colour`.
pub(super) fn trigger_symbol(doc: &mut Doc, t: Trigger, x: f64, y: f64, colour: &str) {
    let r = 5.5;
    let s = match t {
        Trigger::Collision => format!(
            "<path d=\"M{:.1} {:.1}L{:.1} {:.1}M{:.1} {:.1}L{:.1} {:.1}\" stroke=\"{colour}\" stroke-width=\"2.6\" fill=\"none\"/>",
            x - r, y - r, x + r, y + r, x - r, y + r, x + r, y - r
        ),
        Trigger::LeftLane => format!(
            "<path d=\"M{:.1} {:.1}L{:.1} {:.1}L{:.1} {:.1}Z\" fill=\"{colour}\" stroke=\"#fff\" stroke-width=\"0.8\"/>",
            x, y - r, x + r, y + r * 0.8, x - r, y + r * 0.8
        ),
        Trigger::Heading => format!(
            "<path d=\"M{:.1} {:.1}L{:.1} {:.1}L{:.1} {:.1}L{:.1} {:.1}Z\" fill=\"{colour}\" stroke=\"#fff\" stroke-width=\"0.8\"/>",
            x, y - r, x + r, y, x, y + r, x - r, y
        ),
        Trigger::Stalled | Trigger::RowEndEarly => format!(
            "<rect x=\"{:.1}\" y=\"{:.1}\" width=\"{:.1}\" height=\"{:.1}\" fill=\"{colour}\" stroke=\"#fff\" stroke-width=\"0.8\"/>",
            x - r * 0.8, y - r * 0.8, r * 1.6, r * 1.6
        ),
    };
    doc.push(&s);
}
