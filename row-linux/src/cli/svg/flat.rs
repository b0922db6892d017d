//! The field and the interventions in lane coordinates (distance along the
//! lane, lateral offset), as the top-down view draws them.

use super::*;

/// A stalk, straightened.
pub(super) struct FlatStalk {
    pub(super) s: f32,
    pub(super) d: f32,
    /// Where its base stands, if it leans (lodged).
    pub(super) base: Option<(f32, f32)>,
    pub(super) own_row: bool,
}

pub(super) type FlatSegment = [(f32, f32); 2];

/// The field's objects in lane coordinates.
pub(super) struct FlatField {
    pub(super) stalks: Vec<FlatStalk>,
    pub(super) leaves: Vec<FlatSegment>,
    pub(super) weed_stems: Vec<(f32, f32)>,
    pub(super) weed_blades: Vec<FlatSegment>,
    pub(super) fallen: Vec<FlatSegment>,
    /// Lane centre (between the lane's rows): (s, d) every 0.25 m.
    pub(super) lane_centre: Vec<(f32, f32)>,
}

pub(super) fn flatten_segments(
    st: &Straightener,
    segs: &[row_sim::geometry::Segment],
) -> Vec<FlatSegment> {
    let mut hint = 0.0;
    segs.iter()
        .map(|g| {
            let a = st.at(g.ax, g.ay, &mut hint);
            let b = st.at(g.bx, g.by, &mut hint);
            [a, b]
        })
        .collect()
}

pub(super) fn flatten(field: &Field, st: &Straightener) -> FlatField {
    let mut hint = 0.0;
    let stalks = field
        .stalks
        .iter()
        .map(|k| {
            let (s, d) = st.at(k.scan.x, k.scan.y, &mut hint);
            let base = if k.lodged {
                let mut h = s;
                Some(st.at(k.base.x, k.base.y, &mut h))
            } else {
                None
            };
            FlatStalk {
                s,
                d,
                base,
                own_row: k.row.abs() == 1,
            }
        })
        .collect();
    let mut hint = 0.0;
    let weed_stems = field
        .weed_stems
        .iter()
        .map(|c| st.at(c.x, c.y, &mut hint))
        .collect();
    let n = (field.layout.length / 0.25).ceil() as usize;
    let lane_centre = (0..=n)
        .map(|k| {
            let s = (k as f32 * 0.25).min(field.layout.length);
            let (l, r) = field.layout.lane_rows(s);
            (s, 0.5 * (l + r))
        })
        .collect();
    FlatField {
        stalks,
        leaves: flatten_segments(st, &field.leaves),
        weed_stems,
        weed_blades: flatten_segments(st, &field.weed_blades),
        fallen: flatten_segments(st, &field.fallen),
        lane_centre,
    }
}

/// An intervention, straightened.
pub(super) struct FlatEvent {
    pub(super) number: usize,
    pub(super) s: f32,
    /// Body centre.
    pub(super) centre: (f32, f32),
    /// Footprint corners.
    pub(super) footprint: [(f32, f32); 4],
    pub(super) cause: Cause,
    pub(super) trigger: Trigger,
}

pub(super) fn flatten_events(
    result: &RunResult,
    field: &Field,
    st: &Straightener,
) -> Vec<FlatEvent> {
    let trace = result.trace.as_deref().unwrap_or(&[]);
    result
        .events
        .iter()
        .enumerate()
        .map(|(k, e)| {
            let yaw = trace
                .iter()
                .rev()
                .find(|p| p.t <= e.time_s)
                .map_or_else(|| field.layout.centre(e.s).theta, |p| p.yaw);
            let mut hint = e.s - 0.5 * LENGTH;
            let centre = st.at(e.x, e.y, &mut hint);
            let (c, s) = (yaw.cos(), yaw.sin());
            let corner = |a: f32, b: f32, hint: &mut f32| {
                st.at(e.x + a * c - b * s, e.y + a * s + b * c, hint)
            };
            let (hl, hw) = (0.5 * LENGTH, 0.5 * WIDTH);
            let footprint = [
                corner(hl, hw, &mut hint),
                corner(hl, -hw, &mut hint),
                corner(-hl, -hw, &mut hint),
                corner(-hl, hw, &mut hint),
            ];
            FlatEvent {
                number: k + 1,
                s: e.s,
                centre,
                footprint,
                cause: e.cause,
                trigger: e.trigger,
            }
        })
        .collect()
}
