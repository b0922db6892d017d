//! A field from a plant map: its rows (given by the `row` column or found
//! from the crop plants), the lanes between adjacent rows, and the layout the
//! simulator's truth and scoring use, built once when the field file is read
//! (nothing here depends on the seed).
//!
//! Rows found from the crop plants: plants closer than [`LINK_M`] are one
//! row; pieces of a row are joined across holes of up to [`MAX_HOLE_M`]
//! where one piece's end, carried on along its direction and curvature,
//! meets the other's within [`HOLE_LATERAL_M`]; pieces of fewer than
//! [`MIN_ROW_PLANTS`] plants are no row (their plants stay obstacles, put in
//! a row afterwards when they stand on its line). Rows closer than about
//! half a metre need the `row` column.
//!
//! The rows are ordered right to left as seen from the start (by default the
//! start of the rightmost lane, heading along +x; with `start`, the lane the
//! robot stands in and the way it faces). The first lane's centreline (the
//! middle between its two rows, smoothed, carried straight on past their
//! ends) is the layout's reference: every row's offset is measured from it
//! at every point of its table, so curved rows, rows of different lengths
//! and rows whose spacing changes along them keep their shape.

use std::sync::Arc;

use crate::field_file::{FieldFileError, FieldSpec};
use crate::layout::{CentrePoint, GapZone, Layout, MapLayoutParts, TABLE_STEP};
use crate::plant_map::{Plant, PlantKind, PlantMap};

/// Crop plants closer than this belong to one row, metres.
pub const LINK_M: f32 = 0.45;
/// Longest hole in a row bridged when rows are found, metres.
pub const MAX_HOLE_M: f32 = 3.0;
/// How far off a piece's carried-on line the next piece may begin, metres.
pub const HOLE_LATERAL_M: f32 = 0.15;
/// Fewest plants of a row.
pub const MIN_ROW_PLANTS: usize = 5;
/// A stray crop plant this close to a row's line belongs to it, metres.
const STRAY_TO_ROW_M: f32 = 0.2;
/// Holes in a row longer than this are gaps for the scoring's `gap` cause,
/// metres.
pub const GAP_M: f32 = 0.5;
/// Most rows a map may have: as many as a generated field.
pub const MAX_MAP_ROWS: usize = crate::field_file::MAX_ROWS as usize;
/// Keys whose values a plant map gives, refused beside `plants`.
pub const REPLACED_KEYS: [&str; 17] = [
    "length",
    "lane_width",
    "lane_width_sd",
    "rows",
    "plant_spacing",
    "plant_spacing_sd",
    "plant_jitter",
    "missing_prob",
    "lodging_prob",
    "lodging_shift",
    "weeds_per_m2",
    "border",
    "lanes",
    "lanes_side",
    "gap",
    "gaps_every",
    "curve",
];

/// A loaded plant map, shared by the specs cloned from its field file.
#[derive(Clone, Debug)]
pub struct MapHandle(pub Arc<MapField>);

impl PartialEq for MapHandle {
    fn eq(&self, other: &Self) -> bool {
        Arc::ptr_eq(&self.0, &other.0) || self.0.plants == other.0.plants
    }
}

/// A plant of the map with the row it belongs to.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MapPlant {
    /// The plant as the map gives it.
    pub plant: Plant,
    /// Row index (see [`crate::layout::RowLine`]); 0: in no row.
    pub row: i32,
}

/// A plant map made into a field's layout (see the module docs).
#[derive(Clone, Debug)]
pub struct MapField {
    /// Every plant, with its row.
    pub plants: Vec<MapPlant>,
    /// Centreline, rows and gaps.
    pub layout: Layout,
    /// Lanes, rightmost to leftmost, counted to the left of the first.
    pub lane_range: (i32, i32),
    /// Rows found.
    pub rows: u32,
    /// Where the robot starts: LiDAR arc length, body centre and heading.
    pub start: crate::scoring::ResetPlace,
}

/// Refuses the generator's keys beside `plants`, naming the first.
pub fn refuse_replaced_keys(text: &str) -> Result<(), FieldFileError> {
    let table: toml::Table = text
        .parse()
        .map_err(|_| FieldFileError::new("", "is not valid TOML"))?;
    for key in REPLACED_KEYS {
        if table.contains_key(key) {
            return Err(FieldFileError::new(
                key,
                "cannot be given with `plants`: the plant map's rows give it",
            ));
        }
    }
    Ok(())
}

/// An ordered row: plant indices (into the crop list) and their smoothed line.
struct Row {
    members: Vec<usize>,
    line: Vec<(f32, f32)>,
}

fn dist(a: (f32, f32), b: (f32, f32)) -> f32 {
    // Field-local coordinates stay within a few kilometres: the plain root
    // cannot overflow, and is several times cheaper than `hypot`.
    dist2(a, b).sqrt()
}

/// Squared distance, for comparisons.
fn dist2(a: (f32, f32), b: (f32, f32)) -> f32 {
    (a.0 - b.0).powi(2) + (a.1 - b.1).powi(2)
}

/// Union-find root with path halving.
fn root(parent: &mut [usize], mut i: usize) -> usize {
    while let Some(&p) = parent.get(i) {
        if p == i {
            break;
        }
        let gp = parent.get(p).copied().unwrap_or(p);
        if let Some(slot) = parent.get_mut(i) {
            *slot = gp;
        }
        i = gp;
    }
    i
}

fn union(parent: &mut [usize], a: usize, b: usize) -> bool {
    let (ra, rb) = (root(parent, a), root(parent, b));
    if ra == rb {
        return false;
    }
    if let Some(slot) = parent.get_mut(ra.max(rb)) {
        *slot = ra.min(rb);
    }
    true
}

/// `members` ordered along the line between its two extreme plants.
fn order_along(points: &[(f32, f32)], members: &mut [usize]) {
    let at = |i: usize| points.get(i).copied().unwrap_or((0.0, 0.0));
    let Some(&first) = members.first() else {
        return;
    };
    let farthest = |from: (f32, f32), members: &[usize]| {
        members
            .iter()
            .copied()
            .max_by(|&a, &b| dist(from, at(a)).total_cmp(&dist(from, at(b))))
            .unwrap_or(first)
    };
    let a = farthest(at(first), members);
    let b = farthest(at(a), members);
    let (pa, pb) = (at(a), at(b));
    let (ux, uy) = (pb.0 - pa.0, pb.1 - pa.1);
    members.sort_by(|&i, &j| {
        let (pi, pj) = (at(i), at(j));
        let si = (pi.0 - pa.0) * ux + (pi.1 - pa.1) * uy;
        let sj = (pj.0 - pa.0) * ux + (pj.1 - pa.1) * uy;
        si.total_cmp(&sj).then(i.cmp(&j))
    });
}

/// Moving average of a polyline over ±`half` points (fewer near its ends).
fn smooth(points: &[(f32, f32)], half: usize) -> Vec<(f32, f32)> {
    let n = points.len();
    (0..n)
        .map(|i| {
            let w = half.min(i).min(n - 1 - i);
            let slice = points.get(i - w..=i + w).unwrap_or(&[]);
            let k = slice.len().max(1) as f32;
            let (sx, sy) = slice.iter().fold((0.0, 0.0), |a, p| (a.0 + p.0, a.1 + p.1));
            (sx / k, sy / k)
        })
        .collect()
}

/// One end of a piece of a row: where it is, the outward direction, the
/// signed curvature (left positive, seen going outward).
#[derive(Clone, Copy)]
struct End {
    piece: usize,
    at: (f32, f32),
    dir: (f32, f32),
    curvature: f32,
}

/// The end of an ordered piece (`forward`: its last plant), or `None` when
/// the piece is too short to have a direction.
fn piece_end(points: &[(f32, f32)], members: &[usize], piece: usize, forward: bool) -> Option<End> {
    let at = |k: usize| {
        let idx = if forward {
            members.len().checked_sub(1 + k)?
        } else {
            k
        };
        members.get(idx).and_then(|&i| points.get(i)).copied()
    };
    let end = at(0)?;
    // Points about 0.5 m and 1 m back from the end.
    let mut back = [None, None];
    for k in 1..members.len() {
        let p = at(k)?;
        let d = dist(p, end);
        if back[0].is_none() && d >= 0.5 {
            back[0] = Some(p);
        }
        if d >= 1.0 {
            back[1] = Some(p);
            break;
        }
    }
    let mid = back[0]?;
    let far = back[1].unwrap_or(mid);
    let d = dist(mid, end).max(1e-3);
    let dir = ((end.0 - mid.0) / d, (end.1 - mid.1) / d);
    // Menger curvature of far, mid, end (0 when they nearly coincide).
    let (a, b) = (
        (mid.0 - far.0, mid.1 - far.1),
        (end.0 - mid.0, end.1 - mid.1),
    );
    let cross = a.0 * b.1 - a.1 * b.0;
    let denom = dist(far, mid) * dist(mid, end) * dist(far, end);
    let curvature = if denom > 1e-4 {
        2.0 * cross / denom
    } else {
        0.0
    };
    Some(End {
        piece,
        at: end,
        dir,
        curvature,
    })
}

/// How well `b` carries on from `a` across a hole: the gap's length, or
/// `None` when it does not.
fn carries_on(a: &End, b: &End) -> Option<f32> {
    let g = (b.at.0 - a.at.0, b.at.1 - a.at.1);
    let along = g.0 * a.dir.0 + g.1 * a.dir.1;
    if !(along > 0.0 && along <= MAX_HOLE_M) {
        return None;
    }
    let lateral = a.dir.0 * g.1 - a.dir.1 * g.0;
    let expected = 0.5 * a.curvature * along * along;
    let facing = -(a.dir.0 * b.dir.0 + a.dir.1 * b.dir.1);
    let ok = (lateral - expected).abs() <= HOLE_LATERAL_M + 0.05 * along && facing > 0.8;
    ok.then(|| along.hypot(lateral))
}

/// Rows found from crop plants at `points` (see the module docs): each an
/// ordered list of indices; the plants in no row are left out.
fn find_rows(points: &[(f32, f32)]) -> Vec<Vec<usize>> {
    let n = points.len();
    let mut parent: Vec<usize> = (0..n).collect();
    // Link plants closer than LINK_M through a grid of that cell size.
    let cell = |p: (f32, f32)| ((p.0 / LINK_M).floor() as i64, (p.1 / LINK_M).floor() as i64);
    let mut grid: std::collections::HashMap<(i64, i64), Vec<usize>> = Default::default();
    for (i, &p) in points.iter().enumerate() {
        grid.entry(cell(p)).or_default().push(i);
    }
    for (i, &p) in points.iter().enumerate() {
        let (cx, cy) = cell(p);
        for dx in -1..=1 {
            for dy in -1..=1 {
                for &j in grid.get(&(cx + dx, cy + dy)).map_or(&[][..], |v| v) {
                    if j > i && points.get(j).is_some_and(|&q| dist(p, q) < LINK_M) {
                        union(&mut parent, i, j);
                    }
                }
            }
        }
    }
    let mut pieces: std::collections::BTreeMap<usize, Vec<usize>> = Default::default();
    for i in 0..n {
        let r = root(&mut parent, i);
        pieces.entry(r).or_default().push(i);
    }
    let mut pieces: Vec<Vec<usize>> = pieces.into_values().collect();
    for p in &mut pieces {
        order_along(points, p);
    }
    // Join pieces across holes: candidate end pairs, shortest first.
    let ends: Vec<End> = pieces
        .iter()
        .enumerate()
        .flat_map(|(k, m)| {
            [
                piece_end(points, m, k, false),
                piece_end(points, m, k, true),
            ]
        })
        .flatten()
        .collect();
    let mut pairs: Vec<(f32, usize, usize)> = Vec::new();
    for (i, a) in ends.iter().enumerate() {
        for (j, b) in ends.iter().enumerate().skip(i + 1) {
            if a.piece == b.piece || dist(a.at, b.at) > MAX_HOLE_M + 0.5 {
                continue;
            }
            if let (Some(g1), Some(g2)) = (carries_on(a, b), carries_on(b, a)) {
                pairs.push((g1.max(g2), i, j));
            }
        }
    }
    pairs.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)).then(a.2.cmp(&b.2)));
    let mut used = vec![false; ends.len()];
    let mut joined: Vec<usize> = (0..pieces.len()).collect();
    for (_, i, j) in pairs {
        if used.get(i).copied().unwrap_or(true) || used.get(j).copied().unwrap_or(true) {
            continue;
        }
        let (Some(a), Some(b)) = (ends.get(i), ends.get(j)) else {
            continue;
        };
        if union(&mut joined, a.piece, b.piece) {
            for k in [i, j] {
                if let Some(u) = used.get_mut(k) {
                    *u = true;
                }
            }
        }
    }
    let mut rows: std::collections::BTreeMap<usize, Vec<usize>> = Default::default();
    for (k, piece) in pieces.into_iter().enumerate() {
        let r = root(&mut joined, k);
        rows.entry(r).or_default().extend(piece);
    }
    rows.into_values()
        .filter(|m| m.len() >= MIN_ROW_PLANTS)
        .map(|mut m| {
            order_along(points, &mut m);
            m
        })
        .collect()
}

/// Arc length and signed lateral offset (left positive) of `p` from the
/// polyline `line`, its ends carried on straight.
fn project_on(line: &[(f32, f32)], p: (f32, f32)) -> (f32, f32) {
    let mut best = (f32::INFINITY, 0.0f32, 0.0f32);
    let mut s0 = 0.0f32;
    let last = line.len().saturating_sub(2);
    for (k, w) in line.windows(2).enumerate() {
        let (a, b) = (w[0], w[1]);
        let len = dist(a, b).max(1e-6);
        let u = ((b.0 - a.0) / len, (b.1 - a.1) / len);
        let (dx, dy) = (p.0 - a.0, p.1 - a.1);
        let mut t = dx * u.0 + dy * u.1;
        if k > 0 {
            t = t.max(0.0);
        }
        if k < last {
            t = t.min(len);
        }
        let foot = (a.0 + u.0 * t, a.1 + u.1 * t);
        let d = dist(p, foot);
        if d < best.0 {
            best = (d, s0 + t, u.0 * dy - u.1 * dx);
        }
        s0 += len;
    }
    (best.1, best.2)
}

/// Points of `line` every `step` metres of arc length, with `before` and
/// `after` metres of straight line added at its ends.
fn resample(line: &[(f32, f32)], step: f32, before: f32, after: f32) -> Vec<(f32, f32)> {
    let (Some(&first), Some(&last)) = (line.first(), line.last()) else {
        return Vec::new();
    };
    let dir_at = |a: (f32, f32), b: (f32, f32)| {
        let d = dist(a, b).max(1e-6);
        ((b.0 - a.0) / d, (b.1 - a.1) / d)
    };
    let d0 = dir_at(first, line.get(1).copied().unwrap_or(first));
    let n = line.len();
    let d1 = dir_at(line.get(n.saturating_sub(2)).copied().unwrap_or(last), last);
    let mut out = Vec::new();
    let k0 = (before / step).ceil() as usize;
    for k in (1..=k0).rev() {
        let t = k as f32 * step;
        out.push((first.0 - d0.0 * t, first.1 - d0.1 * t));
    }
    // Walk the polyline at equal arc-length steps.
    let mut carry = 0.0f32;
    out.push(first);
    let mut end = first;
    for w in line.windows(2) {
        let (a, b) = (w[0], w[1]);
        let len = dist(a, b);
        let u = dir_at(a, b);
        let mut t = step - carry;
        while t <= len {
            out.push((a.0 + u.0 * t, a.1 + u.1 * t));
            t += step;
        }
        carry = len - (t - step);
        end = b;
    }
    let _ = end;
    let k1 = (after / step).ceil() as usize;
    let tail = *out.last().unwrap_or(&last);
    for k in 1..=k1 {
        let t = k as f32 * step;
        out.push((tail.0 + d1.0 * t, tail.1 + d1.1 * t));
    }
    out
}

fn median(v: &mut [f32]) -> Option<f32> {
    v.sort_by(f32::total_cmp);
    v.get(v.len() / 2).copied()
}

impl MapField {
    /// The field of `map` for the keys of `spec` (`start`, `headland`); the
    /// error is the end of a sentence about the map.
    pub fn build(map: &PlantMap, spec: &FieldSpec) -> Result<MapField, String> {
        let crops: Vec<usize> = map
            .plants
            .iter()
            .enumerate()
            .filter(|(_, p)| p.kind == PlantKind::Crop)
            .map(|(i, _)| i)
            .collect();
        let points: Vec<(f32, f32)> = crops
            .iter()
            .filter_map(|&i| map.plants.get(i))
            .map(|p| (p.x, p.y))
            .collect();
        // Rows: by the `row` column, else found.
        let given = crops
            .first()
            .and_then(|&i| map.plants.get(i))
            .is_some_and(|p| p.row.is_some());
        let mut groups: Vec<Vec<usize>> = if given {
            let mut by: std::collections::BTreeMap<i64, Vec<usize>> = Default::default();
            for (k, &i) in crops.iter().enumerate() {
                if let Some(r) = map.plants.get(i).and_then(|p| p.row) {
                    by.entry(r).or_default().push(k);
                }
            }
            let mut out = Vec::new();
            for (r, mut m) in by {
                if m.len() < 2 {
                    return Err(format!("has row {r} of a single plant"));
                }
                order_along(&points, &mut m);
                out.push(m);
            }
            out
        } else {
            find_rows(&points)
        };
        if groups.len() < 2 {
            return Err(format!(
                "has {} row{} of crop plants, and a field needs at least two",
                groups.len(),
                if groups.len() == 1 { "" } else { "s" }
            ));
        }
        if groups.len() > MAX_MAP_ROWS {
            return Err(format!(
                "has {} rows, more than the {MAX_MAP_ROWS} a map may have",
                groups.len()
            ));
        }
        // The direction of travel from the start.
        let travel = spec
            .start
            .map_or((1.0f32, 0.0f32), |s| (s.heading.cos(), s.heading.sin()));
        let at = |k: usize| points.get(k).copied().unwrap_or((0.0, 0.0));
        for g in &mut groups {
            let (a, b) = (at(g[0]), at(*g.last().unwrap_or(&g[0])));
            if (b.0 - a.0) * travel.0 + (b.1 - a.1) * travel.1 < 0.0 {
                g.reverse();
            }
        }
        let mut rows: Vec<Row> = groups
            .into_iter()
            .map(|members| {
                let raw: Vec<(f32, f32)> = members.iter().map(|&k| at(k)).collect();
                let line = smooth(&raw, 3);
                Row { members, line }
            })
            .collect();
        // Order right to left against the longest row.
        let reference = rows
            .iter()
            .max_by_key(|r| r.members.len())
            .map(|r| r.line.clone())
            .unwrap_or_default();
        let lateral_of = |r: &Row| {
            let mid = r.line.get(r.line.len() / 2).copied().unwrap_or((0.0, 0.0));
            project_on(&reference, mid).1
        };
        let mut keyed: Vec<(f32, Row)> = rows.drain(..).map(|r| (lateral_of(&r), r)).collect();
        if given {
            // The file's row numbers give the order across (the lateral of
            // a row's middle can mislead where rows bend more sharply than
            // the field is wide); the laterals only say which end is right.
            let (a, b) = (keyed.first().map(|k| k.0), keyed.last().map(|k| k.0));
            if a > b {
                keyed.reverse();
            }
        } else {
            keyed.sort_by(|a, b| a.0.total_cmp(&b.0));
        }
        for w in keyed.windows(2).filter(|_| !given) {
            if (w[1].0 - w[0].0).abs() < 0.2 {
                return Err(format!(
                    "has two rows less than 0.2 m apart (near x = {:.2}, y = {:.2}); give each plant its row in a `row` column",
                    w[1].1.line.first().map_or(0.0, |p| p.0),
                    w[1].1.line.first().map_or(0.0, |p| p.1)
                ));
            }
        }
        let (laterals, rows): (Vec<f32>, Vec<Row>) = keyed.into_iter().unzip();
        // The first lane: the one the start stands in, or the rightmost.
        let first = match spec.start {
            Some(s) => {
                let d = project_on(&reference, (s.x, s.y)).1;
                laterals
                    .windows(2)
                    .position(|w| w[0] < d && d < w[1])
                    .ok_or_else(|| {
                        format!(
                            "has no lane at the start (x = {}, y = {}): it lies outside the rows",
                            s.x, s.y
                        )
                    })?
            }
            None => 0,
        };
        let (Some(right), Some(left)) = (rows.get(first), rows.get(first + 1)) else {
            return Err("has no lane".into());
        };
        // The first lane's centreline: midpoints between its rows.
        let mut mids = Vec::new();
        let left_len: f32 = left.line.windows(2).map(|w| dist(w[0], w[1])).sum();
        for &p in &right.line {
            let (s, _) = project_on(&left.line, p);
            if s > 0.0 && s < left_len {
                let nearest = left
                    .line
                    .iter()
                    .copied()
                    .min_by(|a, b| dist2(*a, p).total_cmp(&dist2(*b, p)))
                    .unwrap_or(p);
                mids.push(((p.0 + nearest.0) * 0.5, (p.1 + nearest.1) * 0.5));
            }
        }
        if mids.len() < 2 {
            return Err(format!(
                "has no stretch where both rows of its first lane (rows {} and {} from the right) have plants side by side",
                first + 1,
                first + 2
            ));
        }
        let centre = smooth(&mids, 5);
        // Carried on straight far enough for every row and the headlands.
        let (mut lo, mut hi) = ((f32::MAX, f32::MAX), (f32::MIN, f32::MIN));
        for p in &points {
            lo = (lo.0.min(p.0), lo.1.min(p.1));
            hi = (hi.0.max(p.0), hi.1.max(p.1));
        }
        let extent = (hi.0 - lo.0).hypot(hi.1 - lo.1);
        let lead = extent + spec.headland + 8.0;
        let pts = resample(&centre, TABLE_STEP, lead, lead);
        let n = pts.len();
        let mut table: Vec<CentrePoint> = Vec::with_capacity(n);
        let mut prev_theta = None;
        for k in 0..n {
            let a = pts.get(k.saturating_sub(1)).copied().unwrap_or((0.0, 0.0));
            let b = pts.get((k + 1).min(n - 1)).copied().unwrap_or((0.0, 0.0));
            let mut theta = (b.1 - a.1).atan2(b.0 - a.0);
            if let Some(p) = prev_theta {
                theta = p + crate::scoring::wrap(theta - p);
            }
            prev_theta = Some(theta);
            let (x, y) = pts.get(k).copied().unwrap_or((0.0, 0.0));
            table.push(CentrePoint { x, y, theta });
        }
        let k0 = (lead / TABLE_STEP).ceil();
        let provisional = MapLayoutParts {
            length: 1.0,
            lane_width: 0.76,
            lane_range: (0, 0),
            begin: 0.0,
            table_start: -k0 * TABLE_STEP,
            table: table.clone(),
            rows: Vec::new(),
            gaps: Vec::new(),
        };
        let layout0 = Layout::from_map(provisional);
        // Every row's plants in lane coordinates, from its first plant on.
        let coarse: Vec<(f32, f32, f32)> = (0..n)
            .step_by(10)
            .filter_map(|k| {
                table
                    .get(k)
                    .map(|c| (layout0.table_start() + k as f32 * TABLE_STEP, c.x, c.y))
            })
            .collect();
        let project_row = |r: &Row| -> Vec<(f32, f32)> {
            let mut hint = None;
            r.members
                .iter()
                .map(|&k| {
                    let p = at(k);
                    let h = hint.unwrap_or_else(|| {
                        coarse
                            .iter()
                            .min_by(|a, b| dist((a.1, a.2), p).total_cmp(&dist((b.1, b.2), p)))
                            .map_or(0.0, |c| c.0)
                    });
                    let (s, d) = layout0.project(p.0, p.1, h);
                    hint = Some(s);
                    (s, d)
                })
                .collect()
        };
        let mut lane_coords: Vec<Vec<(f32, f32)>> = rows.iter().map(project_row).collect();
        for c in &mut lane_coords {
            c.sort_by(|a, b| a.0.total_cmp(&b.0));
        }
        let span = |c: &[(f32, f32)]| {
            (
                c.first().map_or(0.0, |p| p.0),
                c.last().map_or(0.0, |p| p.0),
            )
        };
        // s = 0 where the first lane's rows begin.
        let origin = span(lane_coords.get(first).map_or(&[], |v| v))
            .0
            .min(span(lane_coords.get(first + 1).map_or(&[], |v| v)).0);
        let table_start = -k0 * TABLE_STEP - origin;
        for c in &mut lane_coords {
            for p in c.iter_mut() {
                p.0 -= origin;
            }
        }
        let begin = lane_coords
            .iter()
            .map(|c| span(c).0)
            .fold(f32::MAX, f32::min);
        let length = lane_coords
            .iter()
            .map(|c| span(c).1)
            .fold(f32::MIN, f32::max);
        // Offsets at every table point: the smoothed plant offsets,
        // interpolated, held beyond the row's ends.
        let offsets: Vec<Vec<f32>> = lane_coords
            .iter()
            .map(|c| {
                let d: Vec<(f32, f32)> = c.iter().map(|p| (p.0, p.1)).collect();
                let smoothed = smooth(&d, 3);
                let mut out = Vec::with_capacity(n);
                let mut j = 0usize;
                for k in 0..n {
                    let s = table_start + k as f32 * TABLE_STEP;
                    while j + 1 < smoothed.len() && smoothed.get(j + 1).is_some_and(|p| p.0 < s) {
                        j += 1;
                    }
                    let v = match (smoothed.get(j), smoothed.get(j + 1)) {
                        (Some(a), _) if s <= a.0 => a.1,
                        (Some(a), Some(b)) if b.0 > a.0 => {
                            a.1 + (b.1 - a.1) * ((s - a.0) / (b.0 - a.0)).min(1.0)
                        }
                        (Some(a), _) => a.1,
                        _ => 0.0,
                    };
                    out.push(v);
                }
                out
            })
            .collect();
        // Row indices: the first lane's rows are -1 and +1.
        let first_i = first as i32;
        let index_of = |k: usize| {
            let k = k as i32;
            if k <= first_i {
                k - first_i - 1
            } else {
                k - first_i
            }
        };
        let lane_range = (-first_i, rows.len() as i32 - 2 - first_i);
        // Lane width: the median over lanes of each lane's median width.
        let mut widths = Vec::new();
        for (k, w) in offsets.windows(2).enumerate() {
            let (a, b) = (
                span(lane_coords.get(k).map_or(&[], |v| v)),
                span(lane_coords.get(k + 1).map_or(&[], |v| v)),
            );
            let (s0, s1) = (a.0.max(b.0), a.1.min(b.1));
            let mut lane: Vec<f32> = (0..n)
                .filter(|&i| {
                    let s = table_start + i as f32 * TABLE_STEP;
                    s >= s0 && s <= s1
                })
                .filter_map(|i| Some(w[1].get(i)? - w[0].get(i)?))
                .collect();
            if let Some(m) = median(&mut lane) {
                widths.push(m);
            }
        }
        let lane_width = median(&mut widths).unwrap_or(0.76);
        // Holes in the rows are gaps.
        let mut gaps = Vec::new();
        for c in &lane_coords {
            for w in c.windows(2) {
                if w[1].0 - w[0].0 > GAP_M {
                    gaps.push(GapZone {
                        start: w[0].0,
                        end: w[1].0,
                        side: crate::field_file::Side::Both,
                        all_rows: false,
                    });
                }
            }
        }
        gaps.sort_by(|a, b| a.start.total_cmp(&b.start));
        let layout = Layout::from_map(MapLayoutParts {
            length,
            lane_width,
            lane_range,
            begin,
            table_start,
            table,
            rows: offsets
                .into_iter()
                .enumerate()
                .map(|(k, o)| (index_of(k), o))
                .collect(),
            gaps,
        });
        // Every plant with its row; stray crop plants on a row's line join it.
        let mut row_of = vec![0i32; map.plants.len()];
        for (k, r) in rows.iter().enumerate() {
            for &m in &r.members {
                if let Some(slot) = crops.get(m).and_then(|&i| row_of.get_mut(i)) {
                    *slot = index_of(k);
                }
            }
        }
        let mut hint = 0.0f32;
        for (i, p) in map.plants.iter().enumerate() {
            if p.kind != PlantKind::Crop || row_of.get(i).copied().unwrap_or(1) != 0 {
                continue;
            }
            let (s, d) = layout.project(p.x, p.y, hint);
            hint = s;
            let near = layout.rows().iter().enumerate().find(|(k, r)| {
                let (a, b) = span(lane_coords.get(*k).map_or(&[], |v| v));
                s >= a && s <= b && (layout.row_offset(r, s) - d).abs() < STRAY_TO_ROW_M
            });
            if let (Some((_, r)), Some(slot)) = (near, row_of.get_mut(i)) {
                *slot = r.index;
            }
        }
        let plants = map
            .plants
            .iter()
            .zip(&row_of)
            .map(|(p, &row)| MapPlant { plant: *p, row })
            .collect();
        let start = match spec.start {
            Some(s) => {
                let (lx, ly) = (
                    s.x + 0.5 * crate::robot::LENGTH * s.heading.cos(),
                    s.y + 0.5 * crate::robot::LENGTH * s.heading.sin(),
                );
                let (ls, _) = layout.project(lx, ly, 0.0);
                crate::scoring::ResetPlace {
                    s: ls,
                    x: s.x,
                    y: s.y,
                    yaw: s.heading,
                }
            }
            None => crate::scoring::centred_at(&layout, 0.0),
        };
        Ok(MapField {
            plants,
            layout,
            lane_range,
            rows: rows.len() as u32,
            start,
        })
    }

    /// Sets the keys the map gives in `spec`: `length`, `lane_width`,
    /// `rows`, `lanes`.
    pub fn set_spec(&self, spec: &mut FieldSpec) {
        spec.length = self.layout.length;
        spec.lane_width = self.layout.lane_width;
        spec.rows = self.rows;
        spec.lanes = u32::try_from(self.lane_range.1 - self.lane_range.0 + 1).unwrap_or(1);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::field_file::StartPose;

    fn crop(x: f32, y: f32, row: Option<i64>, line: u64) -> Plant {
        Plant {
            x,
            y,
            kind: PlantKind::Crop,
            stem_diameter: None,
            canopy_radius: None,
            height: None,
            row,
            line,
        }
    }

    /// `rows` straight rows 0.75 m apart along +x, of `length` metres, with
    /// a 1.2 m hole in row 1 and plants 0.15 m apart.
    fn straight(rows: usize, length: f32, with_row: bool) -> PlantMap {
        let mut plants = Vec::new();
        for r in 0..rows {
            let mut x = 0.0;
            let mut k = 0;
            while x < length {
                let wobble = 0.01 * ((k * 7 + r * 3) % 5) as f32 - 0.02;
                if !(r == 1 && (5.0..6.2).contains(&x)) {
                    let row = with_row.then_some(r as i64);
                    plants.push(crop(
                        x,
                        0.75 * r as f32 + wobble,
                        row,
                        plants.len() as u64 + 2,
                    ));
                }
                x += 0.15;
                k += 1;
            }
        }
        PlantMap { plants }
    }

    #[test]
    fn straight_rows_are_found_and_make_lanes() {
        for with_row in [false, true] {
            let m = MapField::build(&straight(4, 12.0, with_row), &FieldSpec::default()).unwrap();
            assert_eq!(m.rows, 4);
            assert_eq!(m.lane_range, (0, 2));
            let l = &m.layout;
            assert!((l.lane_width - 0.75).abs() < 0.01, "{}", l.lane_width);
            assert!((l.length - 11.9).abs() < 0.2, "{}", l.length);
            // The first lane is the rightmost, centred on y = 0.375.
            let (left, right) = l.lane_rows(5.0);
            assert!(
                (left - 0.375).abs() < 0.02 && (right + 0.375).abs() < 0.02,
                "{left} {right}"
            );
            let (x, y) = l.point(5.0, 0.0);
            assert!(
                (x - 5.0).abs() < 0.05 && (y - 0.375).abs() < 0.02,
                "{x} {y}"
            );
            // Lane 2's rows lie two lanes further left.
            let (l2, r2) = l.lane_rows_of(2, 5.0);
            assert!(
                (l2 - 1.875).abs() < 0.03 && (r2 - 1.125).abs() < 0.03,
                "{l2} {r2}"
            );
            // The hole in row 1 is a gap; every crop plant is in a row.
            assert!(l.near_gap(5.5, 0.0) && !l.near_gap(9.0, 0.0));
            assert!(m.plants.iter().all(|p| p.row != 0));
            assert_eq!(m.start.s, 0.0);
        }
    }

    #[test]
    fn concentric_arcs_of_different_lengths_keep_their_spacing() {
        // Four rows on arcs about (0, 8): inner radius 5 m, a quarter turn
        // to the left; each row 0.75 m further out, so longer.
        let mut plants = Vec::new();
        for r in 0..4 {
            let radius = 8.0 - 0.75 * r as f32;
            let steps = (radius * std::f32::consts::FRAC_PI_2 / 0.15) as usize;
            for k in 0..steps {
                let a = k as f32 * 0.15 / radius;
                plants.push(crop(
                    radius * a.sin(),
                    8.0 - radius * a.cos(),
                    None,
                    plants.len() as u64 + 2,
                ));
            }
        }
        let m = MapField::build(&PlantMap { plants }, &FieldSpec::default()).unwrap();
        assert_eq!(m.rows, 4);
        assert!(
            (m.layout.lane_width - 0.75).abs() < 0.02,
            "{}",
            m.layout.lane_width
        );
        // Halfway round, the first lane is still 0.75 m wide and the
        // centreline turns with it.
        let s = 0.5 * 7.625 * std::f32::consts::FRAC_PI_2;
        let (left, right) = m.layout.lane_rows(s);
        assert!((left - right - 0.75).abs() < 0.03, "{left} {right}");
        let theta = m.layout.centre(s).theta;
        assert!(
            (theta - std::f32::consts::FRAC_PI_4).abs() < 0.05,
            "{theta}"
        );
    }

    #[test]
    fn a_start_in_a_middle_lane_facing_back_counts_lanes_from_there() {
        let spec = FieldSpec {
            start: Some(StartPose {
                x: 11.0,
                y: 1.125,
                heading: std::f32::consts::PI,
            }),
            ..FieldSpec::default()
        };
        let m = MapField::build(&straight(5, 12.0, false), &spec).unwrap();
        // Facing -x, lanes at y 1.875 and 2.625 lie to the right, those at
        // 0.375 to the left.
        assert_eq!(m.lane_range, (-2, 1));
        assert!((m.start.yaw - std::f32::consts::PI).abs() < 1e-6);
        let c = m.layout.centre(m.start.s);
        assert!((c.y - 1.125).abs() < 0.03, "{c:?}");
        let outside = FieldSpec {
            start: Some(StartPose {
                x: 3.0,
                y: 9.0,
                heading: 0.0,
            }),
            ..FieldSpec::default()
        };
        let e = MapField::build(&straight(3, 12.0, false), &outside).unwrap_err();
        assert!(e.contains("outside the rows"), "{e}");
    }

    #[test]
    fn too_few_rows_are_refused() {
        let e = MapField::build(&straight(1, 5.0, false), &FieldSpec::default()).unwrap_err();
        assert!(e.contains("1 row of crop plants"), "{e}");
    }
}
