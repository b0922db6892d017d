//! A generated field: every stalk, leaf, weed and fallen stalk of one lane and
//! its neighbours, drawn from a [`FieldSpec`] and a seed, with the two spatial
//! indexes the simulator needs (what the LiDAR sees at scan height, what the
//! robot's body can touch).

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal, Poisson};
use serde::Serialize;

use crate::field_file::{FieldSpec, ALLEY_EDGE_M};
use crate::geometry::{Circle, Segment};
use crate::layout::{GapZone, Layout};
use crate::map_field::MapField;
use crate::plant_map::PlantKind;
use crate::raycast::Scene;

/// Cell size of the spatial indexes, metres: about two plants of a row per
/// cell, so a beam tests a handful of objects per cell.
const CELL: f32 = 0.2;

/// A deterministic random stream for one purpose of one run.
pub fn stream(seed: u64, name: &str, purpose: u64) -> ChaCha8Rng {
    // FNV-1a of the scenario name, so different scenarios with the same seed
    // get different fields, and one scenario at different rates the same one.
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for b in name.bytes() {
        h ^= u64::from(b);
        h = h.wrapping_mul(0x0100_0000_01b3);
    }
    let mixed = seed
        .wrapping_mul(0x9e37_79b9_7f4a_7c15)
        .wrapping_add(h)
        .wrapping_add(purpose.wrapping_mul(0xd1b5_4a32_d192_ed03));
    ChaCha8Rng::seed_from_u64(mixed)
}

/// One plant's stalk.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Stalk {
    /// Where it stands on the ground: what the robot's body can touch.
    pub base: Circle,
    /// Where it crosses the scan plane (moved into the lane if lodged).
    pub scan: Circle,
    /// Row index (±1: the lane's own rows; see [`crate::layout::RowLine`]).
    /// 0 for a stray plant in a headland.
    pub row: i32,
    /// Leans into the lane at scan height.
    pub lodged: bool,
}

/// Everything in a field, for a top-down picture. World frame, metres.
#[derive(Clone, Debug, Serialize)]
pub struct FieldGeometry {
    /// Lane length, metres.
    pub length: f32,
    /// Nominal row spacing, metres.
    pub lane_width: f32,
    /// The lane's centreline, every 0.5 m.
    pub centreline: Vec<(f32, f32)>,
    /// The lane's left and right row lines (planting lines), every 0.5 m.
    pub row_lines: [Vec<(f32, f32)>; 2],
    /// All stalks.
    pub stalks: Vec<Stalk>,
    /// Leaves crossing the scan plane.
    pub leaves: Vec<Segment>,
    /// Weed and grass stems.
    pub weed_stems: Vec<Circle>,
    /// Weed leaves and grass blades.
    pub weed_blades: Vec<Segment>,
    /// Fallen stalks.
    pub fallen: Vec<Segment>,
    /// Gap zones along the lane.
    pub gaps: Vec<GapZone>,
}

/// A generated field.
#[derive(Clone, Debug)]
pub struct Field {
    /// The spec it was generated from.
    pub spec: FieldSpec,
    /// Centreline, rows and gaps.
    pub layout: Layout,
    /// All stalks.
    pub stalks: Vec<Stalk>,
    /// Leaves crossing the scan plane.
    pub leaves: Vec<Segment>,
    /// Weed and grass stems.
    pub weed_stems: Vec<Circle>,
    /// Weed leaves and grass blades.
    pub weed_blades: Vec<Segment>,
    /// Fallen stalks (in the scan plane and obstacles for the body).
    pub fallen: Vec<Segment>,
    /// Plants and obstacles of a plant map lower than the scan plane: not
    /// seen, but in the robot's way.
    pub unseen: Vec<Circle>,
    scan_scene: Scene,
    body_scene: Scene,
}

fn uniform(rng: &mut impl Rng, r: [f32; 2]) -> f32 {
    if r[1] > r[0] {
        rng.random_range(r[0]..=r[1])
    } else {
        r[0]
    }
}

fn poisson(rng: &mut impl Rng, mean: f32) -> u32 {
    if mean <= 0.0 {
        return 0;
    }
    match Poisson::new(f64::from(mean)) {
        Ok(p) => p.sample(rng) as u32,
        Err(_) => 0,
    }
}

/// One weed or grass blade at `s` metres along a lane (a random lane of a
/// multi-lane field), at a random place across it clear of the rows: a stem
/// (circle) or a blade (segment).
fn weed(
    spec: &FieldSpec,
    layout: &Layout,
    rng: &mut ChaCha8Rng,
    s: f32,
    weed_stems: &mut Vec<Circle>,
    weed_blades: &mut Vec<Segment>,
) {
    let multi = spec.lanes > 1;
    let lanes = spec.lanes.max(1);
    let (left, right) = if multi {
        let lane = layout.lane_range.0 + rng.random_range(0..lanes) as i32;
        layout.lane_rows_of(lane, s)
    } else {
        layout.lane_rows(s)
    };
    let margin = 0.04;
    if left - right <= 2.0 * margin {
        return;
    }
    let d = rng.random_range(right + margin..left - margin);
    let (x, y) = layout.point(s, d);
    weed_or_blade(rng, x, y, weed_stems, weed_blades);
}

/// A weed stem (circle, 60 %) or a grass blade (segment) at `(x, y)`.
fn weed_or_blade(
    rng: &mut impl Rng,
    x: f32,
    y: f32,
    weed_stems: &mut Vec<Circle>,
    weed_blades: &mut Vec<Segment>,
) {
    if rng.random::<f32>() < 0.6 {
        weed_stems.push(Circle {
            x,
            y,
            r: 0.5 * rng.random_range(0.005..0.03f32),
        });
    } else {
        let a = rng.random_range(0.0..std::f32::consts::TAU);
        let l = rng.random_range(0.05..0.25f32);
        let (hx, hy) = (0.5 * l * a.cos(), 0.5 * l * a.sin());
        weed_blades.push(Segment {
            ax: x - hx,
            ay: y - hy,
            bx: x + hx,
            by: y + hy,
        });
    }
}

/// Extra leaves (mean per plant) of a plant `s` metres along a lane of
/// periodic plots: `gaps_every.end_leaves` within
/// [`ALLEY_EDGE_M`] of an alley, else 0.
pub(crate) fn alley_edge_leaves(spec: &FieldSpec, s: f32) -> f32 {
    let Some(e) = spec.gaps_every.filter(|e| e.end_leaves > 0.0) else {
        return 0.0;
    };
    let period = e.section + e.gap;
    let u = s.rem_euclid(period);
    let after_alley = s >= period && u < ALLEY_EDGE_M;
    let before_alley =
        u < e.section && u > e.section - ALLEY_EDGE_M && s - u + period <= spec.length;
    if after_alley || before_alley {
        e.end_leaves
    } else {
        0.0
    }
}

/// Diameter of an obstacle a plant map gives no size for, metres (a drink
/// can).
pub const OBSTACLE_DIAMETER_M: f32 = 0.066;

/// How far inside the field a row may start or stop, metres.
pub const RAGGED_END_M: f32 = 0.5;
/// Extra chance a plant is missing within 1.5 m of a row end.
const END_MISSING_PROB: f32 = 0.25;
/// Stray plants in the headland stand at least this far past the row ends,
/// metres (volunteers, not the rows' continuation).
pub const STRAY_MIN_M: f32 = 1.6;

/// Weeds and a few stray plants in both headlands, across the whole field.
fn headland_clutter(
    spec: &FieldSpec,
    layout: &Layout,
    rng: &mut impl Rng,
    stalks: &mut Vec<Stalk>,
    weed_stems: &mut Vec<Circle>,
    weed_blades: &mut Vec<Segment>,
) {
    let lw = spec.lane_width;
    let lanes = spec.lanes.max(1) as f32;
    // From a lane's width right of the rightmost lane's right row to as far
    // left of the leftmost lane's left row.
    let (low, high) = layout.lane_range;
    let (lat0, lat1) = ((low as f32 - 1.0) * lw, (high as f32 + 1.0) * lw);
    let depth = spec.headland;
    let density = spec.weeds_per_m2.max(0.3);
    for end in [false, true] {
        let (s0, s1) = if end {
            (spec.length + 0.2, spec.length + depth)
        } else {
            (-depth, -0.2)
        };
        if s1 <= s0 {
            continue;
        }
        for _ in 0..poisson(rng, density * (s1 - s0) * (lat1 - lat0)) {
            let s = rng.random_range(s0..s1);
            let d = rng.random_range(lat0..lat1);
            let (x, y) = layout.point(s, d);
            weed_or_blade(rng, x, y, weed_stems, weed_blades);
        }
        // Stray plants, far enough out that a turn passes inside them.
        let (a, b) = if end {
            (spec.length + STRAY_MIN_M, spec.length + depth - 0.2)
        } else {
            (-depth + 0.2, -STRAY_MIN_M)
        };
        if b > a {
            for _ in 0..poisson(rng, 0.15 * lanes) {
                let s = rng.random_range(a..b);
                let d = rng.random_range(lat0..lat1);
                let (x, y) = layout.point(s, d);
                let c = Circle {
                    x,
                    y,
                    r: 0.5 * uniform(rng, spec.stalk_diameter),
                };
                stalks.push(Stalk {
                    base: c,
                    scan: c,
                    row: 0,
                    lodged: false,
                });
            }
        }
    }
}

/// Fallen stalks: broken at the base, lying along a row and into the
/// lane, propped up by neighbours at scan height.
fn fallen_stalks(spec: &FieldSpec, layout: &Layout, rng: &mut impl Rng) -> Vec<Segment> {
    let multi = spec.lanes > 1;
    let lanes = spec.lanes.max(1);
    let lane_min = layout.lane_range.0;
    // Fallen stalks: broken at the base, lying along a row and into the
    // lane, propped up by neighbours at scan height.
    let mut fallen = Vec::new();
    for _ in 0..poisson(rng, spec.fallen_stalks_per_100m * spec.length / 100.0) {
        let s = rng.random_range(0.0..spec.length);
        let left_side = rng.random::<bool>();
        let (left, right) = if multi {
            let lane = lane_min + rng.random_range(0..lanes) as i32;
            layout.lane_rows_of(lane, s)
        } else {
            layout.lane_rows(s)
        };
        let (row_off, inward) = if left_side {
            (left, -1.0)
        } else {
            (right, 1.0)
        };
        let (x, y) = layout.point(s, row_off);
        let theta = layout.centre(s).theta;
        let forward = if rng.random::<bool>() {
            0.0
        } else {
            std::f32::consts::PI
        };
        let alpha = rng.random_range(5f32.to_radians()..30f32.to_radians());
        let intrusion = rng.random_range(0.05..0.25f32);
        let len = (intrusion / alpha.sin()).min(2.0);
        // Angle into the lane relative to the chosen direction along it.
        let turn = if forward == 0.0 { inward } else { -inward };
        let dir = theta + forward + turn * alpha;
        fallen.push(Segment {
            ax: x,
            ay: y,
            bx: x + len * dir.cos(),
            by: y + len * dir.sin(),
        });
    }
    fallen
}

impl Field {
    /// Generates the field of `spec` for `seed`.
    pub fn generate(spec: &FieldSpec, seed: u64) -> Field {
        if spec.fre.is_some() && spec.map.is_none() {
            // An FRE scenario draws its map per seed; a map that cannot be
            // built (never seen: the suite's tests build many seeds) leaves
            // the scenario's generated 0.75 m field.
            if let Ok(std::borrow::Cow::Owned(drawn)) = spec.for_seed(seed) {
                return Field::generate(&drawn, seed);
            }
        }
        if let Some(map) = &spec.map {
            return Field::from_map(spec, &map.0, seed);
        }
        let mut rng = stream(seed, &spec.name, 1);
        let layout = Layout::new(spec, &mut rng);
        let lw = spec.lane_width;
        let spacing_noise = Normal::new(0.0f32, spec.plant_spacing_sd.max(0.0)).ok();
        let jitter = Normal::new(0.0f32, spec.plant_jitter.max(0.0)).ok();
        let mut stalks = Vec::new();
        let mut leaves = Vec::new();
        let multi = spec.lanes > 1;
        for row in layout.rows() {
            let (s_begin, s_end) = if multi {
                // Ragged row ends: each row starts and stops up to half a
                // metre inside the field.
                (
                    rng.random_range(0.0..RAGGED_END_M),
                    spec.length - rng.random_range(0.0..RAGGED_END_M),
                )
            } else {
                (-1.0f32, spec.length + 3.0)
            };
            let mut s = s_begin + rng.random_range(0.0..spec.plant_spacing);
            while s < s_end {
                let here = s;
                let step = spec.plant_spacing + spacing_noise.map_or(0.0, |n| n.sample(&mut rng));
                s += step.max(0.25 * spec.plant_spacing).max(0.01);
                if layout.in_gap(row, here) {
                    continue;
                }
                if spec.missing_prob > 0.0 && rng.random::<f32>() < spec.missing_prob {
                    continue;
                }
                // Plants go missing more often near the headlands.
                let near_end = here - s_begin < 1.5 || s_end - here < 1.5;
                if multi && near_end && rng.random::<f32>() < END_MISSING_PROB {
                    continue;
                }
                let offset =
                    layout.row_offset(row, here) + jitter.map_or(0.0, |n| n.sample(&mut rng));
                let (x, y) = layout.point(here, offset);
                let r = 0.5 * uniform(&mut rng, spec.stalk_diameter);
                let base = Circle { x, y, r };
                // Toward the robot's lane for its own rows; either way for neighbours.
                let inward = if row.index.abs() == 1 {
                    -(row.index.signum() as f32)
                } else if rng.random::<bool>() {
                    1.0
                } else {
                    -1.0
                };
                let lodged = spec.lodging_prob > 0.0 && rng.random::<f32>() < spec.lodging_prob;
                let scan = if lodged {
                    let shift = uniform(&mut rng, spec.lodging_shift);
                    let along = rng.random_range(-0.05..0.05);
                    let (sx, sy) = layout.point(here + along, offset + inward * shift);
                    Circle { x: sx, y: sy, r }
                } else {
                    base
                };
                stalks.push(Stalk {
                    base,
                    scan,
                    row: row.index,
                    lodged,
                });
                let theta = layout.centre(here).theta;
                let leaves_here = spec.leaves_per_plant + alley_edge_leaves(spec, here);
                for _ in 0..poisson(&mut rng, leaves_here) {
                    // Leaves grow on both sides of the stalk; one pointing into
                    // a lane crosses it at any angle from the row direction.
                    let side = if rng.random::<bool>() {
                        inward
                    } else {
                        -inward
                    };
                    let angle = rng.random_range(10f32.to_radians()..170f32.to_radians());
                    let dir = theta + side * angle;
                    let start = rng.random_range(0.0..0.12f32);
                    let len = uniform(&mut rng, spec.leaf_length);
                    let (ux, uy) = (dir.cos(), dir.sin());
                    leaves.push(Segment {
                        ax: scan.x + ux * (scan.r + start),
                        ay: scan.y + uy * (scan.r + start),
                        bx: scan.x + ux * (scan.r + start + len),
                        by: scan.y + uy * (scan.r + start + len),
                    });
                }
            }
        }
        // Weeds and grass inside the lane: stems (circles) and blades (segments).
        let mut weed_stems = Vec::new();
        let mut weed_blades = Vec::new();
        let lanes = spec.lanes.max(1);
        let area = spec.length * lw * lanes as f32;
        let mut add_weed = |rng: &mut ChaCha8Rng, s: f32| {
            weed(spec, &layout, rng, s, &mut weed_stems, &mut weed_blades);
        };
        for _ in 0..poisson(&mut rng, spec.weeds_per_m2 * area) {
            let s = rng.random_range(0.0..spec.length);
            add_weed(&mut rng, s);
        }
        // Alleys between plots are not cultivated: their own weeds and grass.
        if let Some(e) = spec.gaps_every.filter(|e| e.alley_weeds_per_m2 > 0.0) {
            for zone in layout.gaps().iter().filter(|g| g.all_rows) {
                let alley = (zone.end - zone.start) * lw * lanes as f32;
                for _ in 0..poisson(&mut rng, e.alley_weeds_per_m2 * alley) {
                    let s = rng.random_range(zone.start..zone.end.max(zone.start + 1e-3));
                    add_weed(&mut rng, s);
                }
            }
        }
        let fallen = fallen_stalks(spec, &layout, &mut rng);
        if multi {
            headland_clutter(
                spec,
                &layout,
                &mut rng,
                &mut stalks,
                &mut weed_stems,
                &mut weed_blades,
            );
        }
        let mut field = Field {
            spec: spec.clone(),
            layout,
            stalks,
            leaves,
            weed_stems,
            weed_blades,
            fallen,
            unseen: Vec::new(),
            scan_scene: Scene::new(Vec::new(), Vec::new(), CELL),
            body_scene: Scene::new(Vec::new(), Vec::new(), CELL),
        };
        field.index();
        field
    }

    /// The field of a plant map (see [`crate::map_field`]) for `seed`:
    /// each plant where the map puts it, stalk diameters the map does not
    /// give drawn from `stalk_diameter`, leaves from the leaf keys (within
    /// a plant's canopy radius when the map gives one), fallen stalks from
    /// `fallen_stalks_per_100m`.
    fn from_map(spec: &FieldSpec, map: &MapField, seed: u64) -> Field {
        let mut rng = stream(seed, &spec.name, 1);
        let layout = map.layout.clone();
        let scan_height = spec.lidar.height;
        let mut stalks = Vec::new();
        let mut leaves = Vec::new();
        let mut weed_stems = Vec::new();
        let mut unseen = Vec::new();
        let mut hint = 0.0f32;
        for mp in &map.plants {
            let p = &mp.plant;
            let seen = p.height.map_or(true, |h| h >= scan_height);
            let r = 0.5
                * p.stem_diameter.unwrap_or_else(|| match p.kind {
                    PlantKind::Crop => uniform(&mut rng, spec.stalk_diameter),
                    PlantKind::Weed => rng.random_range(0.005..0.03f32),
                    PlantKind::Obstacle => OBSTACLE_DIAMETER_M,
                });
            let c = Circle { x: p.x, y: p.y, r };
            match (p.kind, seen) {
                (PlantKind::Weed, true) => weed_stems.push(c),
                (PlantKind::Weed, false) => {}
                (_, false) => unseen.push(c),
                (PlantKind::Obstacle, true) => stalks.push(Stalk {
                    base: c,
                    scan: c,
                    row: 0,
                    lodged: false,
                }),
                (PlantKind::Crop, true) => {
                    stalks.push(Stalk {
                        base: c,
                        scan: c,
                        row: mp.row,
                        lodged: false,
                    });
                    let (s, _) = layout.project(p.x, p.y, hint);
                    hint = s;
                    let theta = layout.centre(s).theta;
                    for _ in 0..poisson(&mut rng, spec.leaves_per_plant) {
                        let side = if rng.random::<bool>() { 1.0 } else { -1.0 };
                        let angle = rng.random_range(10f32.to_radians()..170f32.to_radians());
                        let dir = theta + side * angle;
                        let start = rng.random_range(0.0..0.12f32);
                        let mut len = uniform(&mut rng, spec.leaf_length);
                        if let Some(reach) = p.canopy_radius {
                            len = len.min(reach - r - start);
                        }
                        if len <= 0.0 {
                            continue;
                        }
                        let (ux, uy) = (dir.cos(), dir.sin());
                        leaves.push(Segment {
                            ax: c.x + ux * (r + start),
                            ay: c.y + uy * (r + start),
                            bx: c.x + ux * (r + start + len),
                            by: c.y + uy * (r + start + len),
                        });
                    }
                }
            }
        }
        let fallen = fallen_stalks(spec, &layout, &mut rng);
        let mut field = Field {
            spec: spec.clone(),
            layout,
            stalks,
            leaves,
            weed_stems,
            weed_blades: Vec::new(),
            fallen,
            unseen,
            scan_scene: Scene::new(Vec::new(), Vec::new(), CELL),
            body_scene: Scene::new(Vec::new(), Vec::new(), CELL),
        };
        field.index();
        field
    }

    /// Where the robot starts: the field file's `start` on a plant map,
    /// else centred between the first lane's rows at its start, aligned
    /// with them.
    pub fn start_place(&self) -> crate::scoring::ResetPlace {
        match &self.spec.map {
            Some(m) => m.0.start,
            None => crate::scoring::centred_at(&self.layout, 0.0),
        }
    }

    /// This field with `extra` fallen stalks added to the generated ones, in
    /// the scan plane and in the body's way (for scenes built by hand: one
    /// stalk across the lane, say). World frame, metres.
    pub fn with_fallen(mut self, extra: impl IntoIterator<Item = Segment>) -> Field {
        self.fallen.extend(extra);
        self.index();
        self
    }

    /// Builds the two spatial indexes from the objects.
    fn index(&mut self) {
        let mut scan_circles: Vec<Circle> = self.stalks.iter().map(|s| s.scan).collect();
        scan_circles.extend_from_slice(&self.weed_stems);
        let mut scan_segments = self.leaves.clone();
        scan_segments.extend_from_slice(&self.weed_blades);
        scan_segments.extend_from_slice(&self.fallen);
        self.scan_scene = Scene::new(scan_circles, scan_segments, CELL);
        let mut body: Vec<Circle> = self.stalks.iter().map(|s| s.base).collect();
        body.extend_from_slice(&self.unseen);
        self.body_scene = Scene::new(body, self.fallen.clone(), CELL);
    }

    /// What the LiDAR sees: stalks at scan height, leaves, weeds, fallen stalks.
    pub fn scan_scene(&self) -> &Scene {
        &self.scan_scene
    }

    /// What the robot's body can touch: stalk bases and fallen stalks. Leaves,
    /// grass and weeds bend away; a lodged stalk is pushed aside above the
    /// ground, so only its base counts.
    pub fn body_scene(&self) -> &Scene {
        &self.body_scene
    }

    /// Copies of every object, for drawing.
    pub fn geometry(&self) -> FieldGeometry {
        let step = 0.5;
        let n = (self.layout.length / step).ceil() as usize;
        let mut lines = [Vec::new(), Vec::new()];
        for k in 0..=n {
            let s = (k as f32 * step).min(self.layout.length);
            let (l, r) = self.layout.lane_rows(s);
            lines[0].push(self.layout.point(s, l));
            lines[1].push(self.layout.point(s, r));
        }
        FieldGeometry {
            length: self.layout.length,
            lane_width: self.layout.lane_width,
            centreline: self.layout.centreline(step),
            row_lines: lines,
            stalks: self.stalks.clone(),
            leaves: self.leaves.clone(),
            weed_stems: self.weed_stems.clone(),
            weed_blades: self.weed_blades.clone(),
            fallen: self.fallen.clone(),
            gaps: self.layout.gaps().to_vec(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::field_file::{Gap, Side};

    #[test]
    fn rows_are_planted_at_the_spacing_with_gaps_empty() {
        let spec = FieldSpec {
            length: 50.0,
            gaps: vec![Gap {
                at: 20.0,
                length: 2.0,
                side: Side::Left,
            }],
            ..Default::default()
        };
        let f = Field::generate(&spec, 3);
        let left: Vec<&Stalk> = f.stalks.iter().filter(|s| s.row == 1).collect();
        // 54 m of row at 0.1 m, minus the 2 m gap.
        assert!((500..560).contains(&left.len()), "{}", left.len());
        let in_gap = |st: &Stalk| {
            let (s, _) = f.layout.project(st.base.x, st.base.y, st.base.x);
            (20.0..22.0).contains(&s)
        };
        assert_eq!(left.iter().filter(|s| in_gap(s)).count(), 0);
        assert!(f.stalks.iter().filter(|s| s.row == -1).any(in_gap));
        // Same seed, same field; another seed, another field.
        assert_eq!(Field::generate(&spec, 3).stalks, f.stalks);
        assert_ne!(Field::generate(&spec, 4).stalks, f.stalks);
    }

    /// Plots' end plants carry `end_leaves` more leaves and the alleys
    /// their own weeds; with both 0 the field is the one without the keys.
    #[test]
    fn alley_edges_are_bushier_and_alleys_weedy() {
        let plain = FieldSpec {
            length: 55.0,
            leaves_per_plant: 0.2,
            gaps_every: Some(Default::default()),
            ..Default::default()
        };
        let mut bushy = plain.clone();
        if let Some(e) = &mut bushy.gaps_every {
            e.end_leaves = 2.0;
            e.alley_weeds_per_m2 = 10.0;
        }
        // Which plants are end plants: the ones within 0.5 m of an alley,
        // not at the lane's start or end.
        assert_eq!(alley_edge_leaves(&bushy, 0.2), 0.0);
        assert_eq!(alley_edge_leaves(&bushy, 4.7), 2.0);
        assert_eq!(alley_edge_leaves(&bushy, 5.7), 2.0);
        assert_eq!(alley_edge_leaves(&bushy, 2.5), 0.0);
        assert_eq!(alley_edge_leaves(&bushy, 54.8), 0.0);
        assert_eq!(alley_edge_leaves(&plain, 4.7), 0.0);
        let a = Field::generate(&plain, 5);
        let b = Field::generate(&bushy, 5);
        let near_alley = |f: &Field, x: f32| {
            let (s, _) = f.layout.project(x, 0.0, x);
            alley_edge_leaves(&bushy, s) > 0.0
        };
        // Mid-plot: at least a metre from any alley.
        let mid_plot = |f: &Field, x: f32| {
            let (s, _) = f.layout.project(x, 0.0, x);
            (1.0..4.0).contains(&s.rem_euclid(5.5))
        };
        let count = |f: &Field| {
            let n = f.leaves.iter().filter(|l| near_alley(f, l.ax)).count();
            let m = f.leaves.iter().filter(|l| mid_plot(f, l.ax)).count();
            (n, m)
        };
        let (near_a, far_a) = count(&a);
        let (near_b, far_b) = count(&b);
        // Ten alleys, ~2 × 0.5 m of end plants on each side of each of 4
        // rows at 10 plants a metre: ~400 end plants, 2 leaves more each.
        assert!(near_b > near_a + 500, "{near_a} → {near_b}");
        let far = far_b as f32 / far_a as f32;
        assert!((0.85..1.15).contains(&far), "{far_a} → {far_b}");
        // 10 weeds per m² over ten 0.5 m × 0.76 m alleys: ~38, all in them.
        let in_alley = |x: f32| {
            let (s, _) = b.layout.project(x, 0.0, x);
            b.layout
                .gaps()
                .iter()
                .any(|g| (g.start..g.end).contains(&s))
        };
        let extra = b.weed_stems.len() + b.weed_blades.len();
        assert!((20..60).contains(&extra), "{extra}");
        assert!(b.weed_stems.iter().all(|w| in_alley(w.x)));
        assert_eq!(a.weed_stems.len() + a.weed_blades.len(), 0);
        // Without the keys nothing changes: same stalks, same leaves.
        let mut zero = bushy.clone();
        if let Some(e) = &mut zero.gaps_every {
            e.end_leaves = 0.0;
            e.alley_weeds_per_m2 = 0.0;
        }
        let z = Field::generate(&zero, 5);
        assert_eq!(z.leaves, a.leaves);
        assert_eq!(z.stalks, a.stalks);
    }
}
