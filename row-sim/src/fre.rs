//! The Field Robot Event suite: whole fields made the way the event's world
//! generator (virtual_maize_field) lays out its navigation tasks, as plant
//! maps drawn per seed, so that they are built into fields by the same
//! builder as any CSV map ([`crate::map_field`]).
//!
//! What is taken from the generator's published parameters (its task
//! configurations and defaults): rows 0.75 m apart, 11 rows (12 in 2022),
//! plants every 0.13–0.19 m placed within 2 cm of their spot, plants
//! 0.3–0.6 m tall with leaves reaching 0.3 m, a 2 m headland; holes in a row
//! as runs of missing plants (a hole starts at a plant with the task's
//! probability), and per task:
//! - 2021 task 1: rows of straight pieces (0.5–1 m) and arcs (4–5 m radius
//!   at the innermost row, 0.3–1 rad each, the field's heading kept within
//!   ±45°), all rows concentric, so inner rows are shorter than outer ones;
//!   no holes; a serpentine;
//! - 2021 task 2: straight rows, holes (4 % per plant, up to 6 plants, at
//!   most 1.2 m), a turn pattern with skips;
//! - 2021 task 3: task 2's field with 5 weeds in the lanes and 5 cans (the
//!   event's litter) standing along the rows; a serpentine;
//! - 2022 navigation: rows bent by sine bumps (0.7–1.2 m sideways over
//!   10 m), holes whose probability and size fall across the field from the
//!   first rows (6 %, up to 10 plants) to none in the last four, a turn
//!   pattern with skips.
//!
//! Every field draws its row length from 5–22 m (the generator's task
//! configurations use 7 and 10 m; the range covers its small and large
//! fields). The generator places litter anywhere in the field; a row
//! follower has no obstacle avoidance, so here a can stands in a row's line
//! among the plants, where the robot meets it only when it leaves its lane.

use rand::Rng;
use rand_chacha::ChaCha8Rng;

use crate::field::stream;
use crate::field_file::{FieldFileError, FieldSpec};
use crate::plant_map::{Plant, PlantKind, PlantMap};

/// Row spacing of the event's fields, metres.
pub const ROW_WIDTH_M: f32 = 0.75;
/// Range of the distance between plants along a row, metres.
pub const PLANT_SPACING_M: [f32; 2] = [0.13, 0.19];
/// Largest placement error of a plant, each axis, metres.
pub const PLACEMENT_ERROR_M: f32 = 0.02;
/// Range of plant heights, metres.
pub const PLANT_HEIGHT_M: [f32; 2] = [0.3, 0.6];
/// Reach of a plant's leaves, metres, and its variation (uniform ±).
pub const CANOPY_RADIUS_M: (f32, f32) = (0.3, 0.05);
/// Headland depth, metres.
pub const HEADLAND_M: f32 = 2.0;
/// Range of row lengths drawn per field, metres.
pub const ROW_LENGTH_M: [f32; 2] = [5.0, 22.0];
/// Radius of an arc at the innermost row (2021 task 1), metres.
pub const ARC_RADIUS_M: [f32; 2] = [4.0, 5.0];
/// Turn of one arc (2021 task 1), radians.
pub const ARC_ANGLE_RAD: [f32; 2] = [0.3, 1.0];
/// Most the field's heading turns away from its start (2021 task 1),
/// radians.
pub const CURVE_BUDGET_RAD: f32 = core::f32::consts::FRAC_PI_4;
/// Length of a straight piece between arcs (2021 task 1), metres.
pub const STRAIGHT_PIECE_M: [f32; 2] = [0.5, 1.0];
/// Sideways size of a sine bump (2022), metres.
pub const SINE_OFFSET_M: [f32; 2] = [0.7, 1.2];
/// Length of a sine bump along the rows (2022), metres.
pub const SINE_LENGTH_M: f32 = 10.0;
/// Longest hole of 2021 tasks 2 and 3, metres.
pub const MAX_HOLE_2021_M: f32 = 1.2;
/// Weeds and cans of 2021 task 3.
pub const TASK3_OBJECTS: usize = 5;
/// Diameter and height of a can, metres (under the scan plane: not seen).
pub const CAN_M: (f32, f32) = (0.066, 0.12);
/// Range of weed heights, metres.
pub const WEED_HEIGHT_M: [f32; 2] = [0.1, 0.4];
/// Time of a navigation task, seconds (the event's three minutes).
pub const TASK_SECONDS: f64 = 180.0;
/// Height of the scan plane in this suite, metres: under the young maize
/// of the event's fields (0.3–0.6 m), as on the event's small robots.
pub const LIDAR_HEIGHT_M: f32 = 0.2;
/// The robot of this suite, as the results name it.
pub const ROBOT: &str =
    "TerraSentia-class skid steer 0.54 m x 0.32 m (0.21 m to each row in a 0.75 m lane), LiDAR at the front centre 0.2 m up";
/// 2022 navigation: chance per plant that a hole starts there, by row.
const HOLE_PROB_2022: [f32; 12] = [
    0.06, 0.06, 0.06, 0.05, 0.03, 0.02, 0.02, 0.01, 0.0, 0.0, 0.0, 0.0,
];
/// 2022 navigation: most plants of a hole, by row.
const HOLE_MAX_2022: [u32; 12] = [10, 10, 9, 7, 4, 5, 5, 3, 2, 0, 0, 0];
/// Longest skip of a generated turn pattern, lanes.
const MAX_SKIP: i32 = 3;
/// Sampling step of the row lines, metres.
const LINE_STEP_M: f32 = 0.02;

/// A navigation task of the event.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FreTask {
    /// 2021 task 1: curved rows (concentric arcs), a serpentine.
    Task2021One,
    /// 2021 task 2: straight rows with holes, a pattern with skips.
    Task2021Two,
    /// 2021 task 3: task 2's rows with weeds and cans, a serpentine.
    Task2021Three,
    /// 2022 navigation: sine-bent rows, a gradient of holes, a pattern.
    Navigation2022,
}

/// A field drawn for one seed: its plants and the turns to drive it.
#[derive(Clone, Debug, PartialEq)]
pub struct FreField {
    /// The plants (crops with their row, weeds, cans).
    pub map: PlantMap,
    /// Turn pattern; empty: a serpentine.
    pub pattern: Vec<String>,
    /// Length of the middle row's line, metres.
    pub row_length: f32,
}

/// The FRE suite's scenario names, in table order.
pub const FRE_SCENARIOS: [&str; 4] = [
    "fre-2021-task1",
    "fre-2021-task2",
    "fre-2021-task3",
    "fre-2022-navigation",
];

impl FreTask {
    /// Every task, in table order.
    pub const ALL: [FreTask; 4] = [
        FreTask::Task2021One,
        FreTask::Task2021Two,
        FreTask::Task2021Three,
        FreTask::Navigation2022,
    ];

    /// Scenario name.
    pub fn name(self) -> &'static str {
        match self {
            FreTask::Task2021One => FRE_SCENARIOS[0],
            FreTask::Task2021Two => FRE_SCENARIOS[1],
            FreTask::Task2021Three => FRE_SCENARIOS[2],
            FreTask::Navigation2022 => FRE_SCENARIOS[3],
        }
    }

    /// The task of a scenario name.
    pub fn from_name(name: &str) -> Option<FreTask> {
        FreTask::ALL.into_iter().find(|t| t.name() == name)
    }

    /// Rows of the field.
    pub fn rows(self) -> usize {
        match self {
            FreTask::Navigation2022 => 12,
            _ => 11,
        }
    }

    /// Chance per plant that a hole starts there, and the most plants of a
    /// hole, in row `row` (0: the first, rightmost, row).
    pub fn holes(self, row: usize) -> (f32, u32) {
        match self {
            FreTask::Task2021One => (0.0, 0),
            FreTask::Task2021Two | FreTask::Task2021Three => (0.04, 6),
            FreTask::Navigation2022 => (
                HOLE_PROB_2022.get(row).copied().unwrap_or(0.0),
                HOLE_MAX_2022.get(row).copied().unwrap_or(0),
            ),
        }
    }

    /// Whether the robot drives a turn pattern with skips (else a
    /// serpentine).
    pub fn has_pattern(self) -> bool {
        matches!(self, FreTask::Task2021Two | FreTask::Navigation2022)
    }

    /// The scenario: the suite's robot and LiDAR height, a 2 m headland;
    /// its plants are drawn per seed ([`FieldSpec::for_seed`]).
    pub fn spec(self) -> FieldSpec {
        let mut spec = FieldSpec {
            name: self.name().into(),
            // A typical field, for planning; each seed's map sets them.
            length: 13.5,
            lane_width: ROW_WIDTH_M,
            rows: self.rows() as u32,
            lanes: self.rows() as u32 - 1,
            headland: HEADLAND_M,
            leaves_per_plant: 0.3,
            fre: Some(self),
            ..FieldSpec::default()
        };
        spec.lidar.height = LIDAR_HEIGHT_M;
        spec
    }

    /// The field of `seed`.
    pub fn generate(self, seed: u64) -> FreField {
        let mut rng = stream(seed, self.name(), 11);
        let row_length = rng.random_range(ROW_LENGTH_M[0]..ROW_LENGTH_M[1]);
        let rows = self.rows();
        let lines = match self {
            FreTask::Task2021One => arc_rows(&mut rng, rows, row_length),
            FreTask::Navigation2022 => sine_rows(&mut rng, rows, row_length),
            _ => straight_rows(rows, row_length),
        };
        let mut plants = Vec::new();
        for (k, line) in lines.iter().enumerate() {
            let (prob, most) = self.holes(k);
            plant_row(&mut rng, line, k, prob, most, &mut plants);
        }
        if self == FreTask::Task2021Three {
            scatter(&mut rng, &lines, &mut plants);
        }
        let pattern = if self.has_pattern() {
            random_pattern(&mut rng, rows - 1)
        } else {
            Vec::new()
        };
        for (i, p) in plants.iter_mut().enumerate() {
            p.line = i as u64 + 2;
        }
        FreField {
            map: PlantMap { plants },
            pattern,
            row_length,
        }
    }
}

/// The FRE suite: every task, each seed its own field.
pub fn fre_suite() -> Vec<FieldSpec> {
    FreTask::ALL.into_iter().map(FreTask::spec).collect()
}

impl FieldSpec {
    /// The spec a run of `seed` uses: an FRE scenario with that seed's
    /// plant map and pattern (see [`crate::fre`]); any other spec as it is.
    pub fn for_seed(&self, seed: u64) -> Result<std::borrow::Cow<'_, FieldSpec>, FieldFileError> {
        let Some(task) = self.fre else {
            return Ok(std::borrow::Cow::Borrowed(self));
        };
        if self.map.is_some() {
            return Ok(std::borrow::Cow::Borrowed(self));
        }
        let drawn = task.generate(seed);
        let mut spec = self.clone();
        spec.pattern = drawn.pattern;
        let built = crate::map_field::MapField::build(&drawn.map, &spec).map_err(|problem| {
            FieldFileError::new("", format!("FRE field of seed {seed} {problem}"))
        })?;
        built.set_spec(&mut spec);
        spec.map = Some(crate::map_field::MapHandle(std::sync::Arc::new(built)));
        spec.validate()?;
        Ok(std::borrow::Cow::Owned(spec))
    }
}

fn uniform(rng: &mut ChaCha8Rng, range: [f32; 2]) -> f32 {
    if range[1] > range[0] {
        rng.random_range(range[0]..range[1])
    } else {
        range[0]
    }
}

/// Straight rows along +x from x = 0, row `k` at y = 0.75 k.
fn straight_rows(rows: usize, length: f32) -> Vec<Vec<(f32, f32)>> {
    let n = (length / LINE_STEP_M).ceil() as usize;
    (0..rows)
        .map(|k| {
            let y = ROW_WIDTH_M * k as f32;
            (0..=n)
                .map(|i| ((i as f32 * LINE_STEP_M).min(length), y))
                .collect()
        })
        .collect()
}

/// One piece of the first row's path: a straight length, or an arc of
/// signed radius (positive: turning left) and signed angle.
#[derive(Clone, Copy, Debug)]
enum Piece {
    Straight(f32),
    Arc { radius: f32, angle: f32 },
}

/// 2021 task 1: straight pieces and arcs chained until the middle row is
/// `length` long; every row is the first row's path offset sideways, so
/// the arcs are concentric and inner rows shorter.
fn arc_rows(rng: &mut ChaCha8Rng, rows: usize, length: f32) -> Vec<Vec<(f32, f32)>> {
    let pieces = arc_pieces(rng, rows, length);
    (0..rows)
        .map(|k| offset_path(&pieces, ROW_WIDTH_M * k as f32))
        .collect()
}

/// The pieces of 2021 task 1's first row (see [`arc_rows`]).
fn arc_pieces(rng: &mut ChaCha8Rng, rows: usize, length: f32) -> Vec<Piece> {
    let width = ROW_WIDTH_M * (rows as f32 - 1.0);
    let middle = 0.5 * width;
    let mut pieces = Vec::new();
    let (mut done, mut heading) = (0.0f32, 0.0f32);
    while done < length - 1e-3 {
        let left = length - done;
        if rng.random::<bool>() {
            let l = uniform(rng, STRAIGHT_PIECE_M).min(left);
            pieces.push(Piece::Straight(l));
            done += l;
        } else {
            let inner = uniform(rng, ARC_RADIUS_M);
            let mut angle = uniform(rng, ARC_ANGLE_RAD);
            let mut turn_left = rng.random::<bool>();
            if heading + angle > CURVE_BUDGET_RAD {
                turn_left = false;
            } else if heading - angle < -CURVE_BUDGET_RAD {
                turn_left = true;
            }
            // The arc ends where the field's heading reaches the budget.
            let room = if turn_left {
                CURVE_BUDGET_RAD - heading
            } else {
                CURVE_BUDGET_RAD + heading
            };
            angle = angle.min(room);
            if angle < ARC_ANGLE_RAD[0] {
                continue;
            }
            // Signed radius of the first (rightmost) row: turning left the
            // leftmost row is the inner one.
            let radius = if turn_left { inner + width } else { -inner };
            let mid_radius = (radius - middle).abs();
            angle = angle.min(left / mid_radius);
            let signed = if turn_left { angle } else { -angle };
            pieces.push(Piece::Arc {
                radius,
                angle: signed,
            });
            heading += signed;
            done += angle * mid_radius;
        }
    }
    pieces
}

/// The first row's path of `pieces` from the origin along +x, offset
/// `offset` to its left, sampled every [`LINE_STEP_M`] along the offset
/// line.
fn offset_path(pieces: &[Piece], offset: f32) -> Vec<(f32, f32)> {
    let (mut x, mut y, mut h) = (0.0f32, 0.0f32, 0.0f32);
    let mut out = vec![(-offset * h.sin(), offset * h.cos())];
    for piece in pieces {
        match *piece {
            Piece::Straight(l) => {
                let n = (l / LINE_STEP_M).ceil().max(1.0) as usize;
                for i in 1..=n {
                    let t = l * i as f32 / n as f32;
                    let (px, py) = (x + t * h.cos(), y + t * h.sin());
                    out.push((px - offset * h.sin(), py + offset * h.cos()));
                }
                x += l * h.cos();
                y += l * h.sin();
            }
            Piece::Arc { radius, angle } => {
                let (cx, cy) = (x - radius * h.sin(), y + radius * h.cos());
                let r = radius - offset;
                let n = ((angle * r).abs() / LINE_STEP_M).ceil().max(1.0) as usize;
                for i in 1..=n {
                    let a = h + angle * i as f32 / n as f32;
                    out.push((cx + r * a.sin(), cy - r * a.cos()));
                }
                h += angle;
                x = cx + radius * h.sin();
                y = cy - radius * h.cos();
            }
        }
    }
    out
}

/// 2022 navigation: every row bent by the same sine bumps across the
/// field (each bump moves the rows sideways and back, to either side),
/// row `k` at 0.75 k to the left of the first.
fn sine_rows(rng: &mut ChaCha8Rng, rows: usize, length: f32) -> Vec<Vec<(f32, f32)>> {
    let mut bumps = Vec::new();
    let mut at = 0.0f32;
    while at < length - 1e-3 {
        let l = SINE_LENGTH_M.min(length - at);
        let side = if rng.random::<bool>() { 1.0 } else { -1.0 };
        bumps.push((at, l, side * uniform(rng, SINE_OFFSET_M)));
        at += l;
    }
    let bend = |x: f32| {
        bumps
            .iter()
            .find(|(a, l, _)| x >= *a && x <= a + l)
            .map_or(0.0, |(a, l, amp)| {
                0.5 * amp * (1.0 - (core::f32::consts::TAU * (x - a) / l).cos())
            })
    };
    let n = (length / LINE_STEP_M).ceil() as usize;
    (0..rows)
        .map(|k| {
            let y = ROW_WIDTH_M * k as f32;
            (0..=n)
                .map(|i| {
                    let x = (i as f32 * LINE_STEP_M).min(length);
                    (x, y + bend(x))
                })
                .collect()
        })
        .collect()
}

/// Plants along `line` every 0.13–0.19 m, each within 2 cm of its spot;
/// a hole starts at a plant (never the first or the last) with chance
/// `hole_prob` and takes 1 to `hole_max` plants.
fn plant_row(
    rng: &mut ChaCha8Rng,
    line: &[(f32, f32)],
    row: usize,
    hole_prob: f32,
    hole_max: u32,
    out: &mut Vec<Plant>,
) {
    let mut spots = Vec::new();
    let mut next = 0.0f32;
    let mut walked = 0.0f32;
    for w in line.windows(2) {
        let (a, b) = (w[0], w[1]);
        let len = (b.0 - a.0).hypot(b.1 - a.1);
        while next <= walked + len {
            let t = if len > 0.0 {
                (next - walked) / len
            } else {
                0.0
            };
            spots.push((a.0 + t * (b.0 - a.0), a.1 + t * (b.1 - a.1)));
            next += uniform(rng, PLANT_SPACING_M);
        }
        walked += len;
    }
    let last = spots.len().saturating_sub(1);
    let mut skip = 0u32;
    // The plant after a hole stands, so that two holes never merge.
    let mut after_hole = false;
    for (i, (x, y)) in spots.into_iter().enumerate() {
        if skip > 0 && i < last {
            skip -= 1;
            after_hole = skip == 0;
            continue;
        }
        let may_start = i > 0 && i < last && !after_hole && hole_max > 0;
        after_hole = false;
        if may_start && rng.random::<f32>() < hole_prob {
            skip = rng.random_range(1..=hole_max) - 1;
            after_hole = skip == 0;
            continue;
        }
        let e = PLACEMENT_ERROR_M;
        out.push(Plant {
            x: x + rng.random_range(-e..e),
            y: y + rng.random_range(-e..e),
            kind: PlantKind::Crop,
            stem_diameter: None,
            canopy_radius: Some(
                CANOPY_RADIUS_M.0 + rng.random_range(-CANOPY_RADIUS_M.1..CANOPY_RADIUS_M.1),
            ),
            height: Some(uniform(rng, PLANT_HEIGHT_M)),
            row: Some(row as i64),
            line: 0,
        });
    }
}

/// A point a fraction `f` along `line` (by sample index).
fn along(line: &[(f32, f32)], f: f32) -> (f32, f32) {
    let i = ((line.len().saturating_sub(1)) as f32 * f.clamp(0.0, 1.0)) as usize;
    line.get(i).copied().unwrap_or((0.0, 0.0))
}

/// 2021 task 3: weeds anywhere in the lanes, cans in the rows' lines.
fn scatter(rng: &mut ChaCha8Rng, lines: &[Vec<(f32, f32)>], out: &mut Vec<Plant>) {
    let lanes = lines.len().saturating_sub(1).max(1);
    for _ in 0..TASK3_OBJECTS {
        let k = rng.random_range(0..lanes);
        let f = rng.random_range(0.05..0.95f32);
        let u = rng.random_range(0.2..0.8f32);
        let (Some(a), Some(b)) = (lines.get(k), lines.get(k + 1)) else {
            continue;
        };
        let (p, q) = (along(a, f), along(b, f));
        out.push(Plant {
            x: p.0 + u * (q.0 - p.0),
            y: p.1 + u * (q.1 - p.1),
            kind: PlantKind::Weed,
            stem_diameter: None,
            canopy_radius: None,
            height: Some(uniform(rng, WEED_HEIGHT_M)),
            row: None,
            line: 0,
        });
    }
    for _ in 0..TASK3_OBJECTS {
        let k = rng.random_range(0..lines.len().max(1));
        let f = rng.random_range(0.05..0.95f32);
        let Some(line) = lines.get(k) else {
            continue;
        };
        let p = along(line, f);
        // Beside the plants of the row, not on one of them.
        let dy = if rng.random::<bool>() { 0.05 } else { -0.05 };
        out.push(Plant {
            x: p.0,
            y: p.1 + dy,
            kind: PlantKind::Obstacle,
            stem_diameter: Some(CAN_M.0),
            canopy_radius: None,
            height: Some(CAN_M.1),
            row: None,
            line: 0,
        });
    }
}

/// A turn pattern from lane 0 of `lanes` (counted to the left): each next
/// lane one not yet driven, 1 to 3 lanes away, until none is left within
/// reach; in the event's notation (the lane k to the left or right, as
/// seen in the direction of travel).
fn random_pattern(rng: &mut ChaCha8Rng, lanes: usize) -> Vec<String> {
    let lanes = lanes as i32;
    let mut driven = vec![false; lanes.max(1) as usize];
    let (mut lane, mut dir) = (0i32, 1i32);
    if let Some(d) = driven.get_mut(0) {
        *d = true;
    }
    let mut out = Vec::new();
    loop {
        let choices: Vec<i32> = (-MAX_SKIP..=MAX_SKIP)
            .map(|d| lane + d)
            .filter(|&l| {
                (0..lanes).contains(&l) && !driven.get(l as usize).copied().unwrap_or(true)
            })
            .collect();
        if choices.is_empty() {
            break;
        }
        let next = choices[rng.random_range(0..choices.len())];
        let signed = (next - lane) * dir;
        out.push(if signed > 0 {
            format!("{signed}L")
        } else {
            format!("{}R", -signed)
        });
        if let Some(d) = driven.get_mut(next as usize) {
            *d = true;
        }
        lane = next;
        dir = -dir;
    }
    out
}

/// A run scored the event's way, beside the simulator's own scores.
#[derive(Clone, Debug, PartialEq, serde::Deserialize, serde::Serialize)]
pub struct FreScore {
    /// The task (scenario name).
    pub task: String,
    /// The task's time, seconds.
    pub task_seconds: f64,
    /// Distance driven autonomously along the rows within the task's time,
    /// metres (the event's measure).
    pub distance_in_task_m: f64,
    /// Interventions triggered by touching a plant or a can.
    pub plants_touched: u32,
    /// Interventions of every kind.
    pub interventions: u32,
    /// Row spacing, metres.
    pub row_width_m: f32,
    /// The robot.
    pub robot: String,
    /// Height of the scan plane, metres.
    pub lidar_height_m: f32,
}

impl FreScore {
    /// The scores of a run of `task` that drove `distance_in_task` metres in
    /// the task's time, with `events` and `interventions` in all.
    pub fn new(
        task: FreTask,
        distance_in_task: f64,
        events: &[crate::run_data::InterventionEvent],
        interventions: u32,
    ) -> FreScore {
        let touched = events
            .iter()
            .filter(|e| e.trigger == crate::scoring::Trigger::Collision)
            .count();
        FreScore {
            task: task.name().into(),
            task_seconds: TASK_SECONDS,
            distance_in_task_m: distance_in_task,
            plants_touched: u32::try_from(touched).unwrap_or(u32::MAX),
            interventions,
            row_width_m: ROW_WIDTH_M,
            robot: ROBOT.into(),
            lidar_height_m: LIDAR_HEIGHT_M,
        }
    }
}

#[cfg(test)]
mod tests;
