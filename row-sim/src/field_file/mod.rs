//! Field files: the TOML description of a lane.
//!
//! Every key is optional and defaults to the documented value. Reading a file
//! checks it in four steps, each failure naming the key at fault:
//! 1. TOML syntax;
//! 2. the key schema (unknown keys, wrong types, whole numbers in range):
//!    [`FieldSpec`]'s own serde derive, which refuses unknown keys, with the
//!    dotted key path (`lidar.rate`, `gap[2].side`) taken from the
//!    deserialiser and serde's wording turned into the file's;
//! 3. the values ([`FieldSpec::validate`]): lengths positive, ranges ordered,
//!    probabilities in `[0, 1]`, `rows` from 2 to 64, curves no tighter than
//!    the robot can turn, gaps and curves inside the lane, the LiDAR rate from
//!    [`MIN_LIDAR_RATE_HZ`] to [`MAX_LIDAR_RATE_HZ`], the speed from
//!    [`MIN_SPEED_MPS`] to [`MAX_SPEED_MPS`];
//! 4. the resource budget: a field whose keys describe objects (stalks,
//!    leaves, weeds and grass, fallen stalks; see
//!    [`FieldSpec::object_estimate`]) that would take more than
//!    [`MAX_FIELD_BYTES`] to build and index is refused before anything is
//!    generated, with the keys that make it so big named; `trial` runs as
//!    many fields at once as fit in
//!    [`TRIAL_FIELD_BYTES`](crate::trial::TRIAL_FIELD_BYTES).
//!
//! A value quoted in a message is cut to [`QUOTE_LIMIT`] characters with an
//! ellipsis, so a careless 200 kB string never floods the terminal.
//!
//! Because the schema is the serde derive, a spec read from any other format
//! gets the same key discipline.

use serde::{Deserialize, Serialize};

mod budget;
#[cfg(test)]
mod tests;
mod wording;

pub use budget::{
    ObjectEstimate, FALLEN_BYTES, GRID_CELL_BYTES, LEAF_BYTES, LEAF_BYTES_PER_M, STALK_BYTES,
    WEED_BYTES,
};
use wording::{dotted_key, num, plain_problem};

/// Tightest curve radius the robot follows, metres: a skid steer at 0.7 m/s
/// and the controller's 1.5 rad/s limit turns on ~0.5 m, but the perception
/// assumes parallel rows over its 1.9 m box, so curves below 1 m are refused.
pub const MIN_CURVE_RADIUS: f32 = 1.0;

/// Slowest LiDAR rate a field (or `--rate`) may ask for, Hz: below it the
/// robot travels metres blind between scans.
pub const MIN_LIDAR_RATE_HZ: f32 = 1.0;

/// Fastest LiDAR rate a field (or `--rate`) may ask for, Hz (the UST-10LX
/// scans at 40 Hz).
pub const MAX_LIDAR_RATE_HZ: f32 = 100.0;

/// Slowest commanded speed, m/s: slower runs take hours of simulated time for
/// nothing the paper measures.
pub const MIN_SPEED_MPS: f32 = 0.1;

/// Fastest commanded speed, m/s (the motors' top speed).
pub const MAX_SPEED_MPS: f32 = 1.2;

/// Most memory one field may take while it is generated and indexed for ray
/// casting, bytes, as [`ObjectEstimate::bytes`] estimates it from the keys.
/// `trial` runs fewer fields at once when they are big (see
/// [`TRIAL_FIELD_BYTES`](crate::trial::TRIAL_FIELD_BYTES)).
pub const MAX_FIELD_BYTES: f64 = 1.0e9;

/// Longest part of a value quoted in an error message, characters.
pub const QUOTE_LIMIT: usize = 40;

/// Which side of a lane a gap or border is on.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Deserialize, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Side {
    /// Both rows.
    Both,
    /// The left row only.
    Left,
    /// The right row only.
    Right,
}

/// Which side of the lane has no neighbour rows.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Deserialize, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Border {
    /// Neighbour rows on both sides.
    #[default]
    None,
    /// No neighbour rows on the left (the lane is at the field's left edge).
    Left,
    /// No neighbour rows on the right.
    Right,
}

/// On which side of the first lane the field's other lanes lie, as seen
/// driving it.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Deserialize, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum LanesSide {
    /// To the left: lane `k` lies `k` lanes left of the first.
    #[default]
    Left,
    /// To the right.
    Right,
}

/// Where the robot starts on a plant map: field-local metres and radians.
#[derive(Clone, Copy, Debug, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct StartPose {
    /// x of the robot's centre, metres.
    pub x: f32,
    /// y of the robot's centre, metres.
    pub y: f32,
    /// Heading, radians (0: along +x, counter-clockwise positive).
    pub heading: f32,
}

/// A planned gap: plants removed over `length` metres from `at`.
#[derive(Clone, Copy, Debug, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields, default)]
pub struct Gap {
    /// Start, metres from the lane start.
    pub at: f32,
    /// Length along the lane, metres.
    pub length: f32,
    /// Rows affected.
    pub side: Side,
}

impl Default for Gap {
    fn default() -> Self {
        Gap {
            at: 40.0,
            length: 1.0,
            side: Side::Both,
        }
    }
}

/// Periodic gaps: planted sections of `section` metres separated by `gap`
/// metres of bare ground across every row (research plots and their alleys).
#[derive(Clone, Copy, Debug, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields, default)]
pub struct GapsEvery {
    /// Planted length, metres.
    pub section: f32,
    /// Gap between sections, metres.
    pub gap: f32,
    /// Lateral offset of each section's rows from the row line, standard
    /// deviation, metres: plots are planted one at a time, so consecutive
    /// sections do not line up exactly.
    pub offset_sd: f32,
    /// Extra leaves crossing the scan plane per plant within
    /// [`ALLEY_EDGE_M`] of an alley, mean: plants at a plot's ends get the
    /// alley's light and grow bushier, so a gap's ends are hidden.
    pub end_leaves: f32,
    /// Weeds and grass in the alleys (the bare ground between sections),
    /// per square metre: alleys are not cultivated with the plots.
    pub alley_weeds_per_m2: f32,
}

impl Default for GapsEvery {
    fn default() -> Self {
        GapsEvery {
            section: 5.0,
            gap: 0.5,
            offset_sd: 0.0,
            end_leaves: 0.0,
            alley_weeds_per_m2: 0.0,
        }
    }
}

/// An arc of the lane's centreline.
#[derive(Clone, Copy, Debug, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields, default)]
pub struct Curve {
    /// Start, metres from the lane start.
    pub at: f32,
    /// Arc length, metres.
    pub length: f32,
    /// Radius, metres; positive turns left, negative right.
    pub radius: f32,
}

impl Default for Curve {
    fn default() -> Self {
        Curve {
            at: 150.0,
            length: 25.0,
            radius: 8.0,
        }
    }
}

/// The `[robot]` table.
#[derive(Clone, Copy, Debug, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields, default)]
pub struct RobotSpec {
    /// Commanded forward speed, m/s.
    pub speed: f32,
}

impl Default for RobotSpec {
    fn default() -> Self {
        RobotSpec { speed: 0.7 }
    }
}

/// The `[lidar]` table.
#[derive(Clone, Copy, Debug, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields, default)]
pub struct LidarSpec {
    /// Scan rate, Hz.
    pub rate: f32,
    /// Gaussian range noise, standard deviation, metres.
    pub range_noise: f32,
    /// Chance that a beam returns nothing.
    pub dropout: f32,
    /// Longest usable range, metres (no return beyond).
    pub max_range: f32,
    /// Height of the scan plane above the ground, metres: a plant of a plant
    /// map lower than this is not seen (but can still be hit).
    pub height: f32,
}

impl Default for LidarSpec {
    fn default() -> Self {
        LidarSpec {
            rate: 40.0,
            range_noise: 0.013,
            dropout: 0.01,
            max_range: 10.0,
            height: 0.25,
        }
    }
}

/// How far from an alley a plant counts as one of a plot's end plants
/// (`gaps_every.end_leaves`), metres.
pub const ALLEY_EDGE_M: f32 = 0.5;

/// The `[ground]` table: soft or wet spots where the wheels of one side sink
/// and lose grip, so the skid-steer turns toward that side whatever it is
/// commanded (a control failure the perception cannot prevent). The default
/// has none.
#[derive(Clone, Copy, Debug, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields, default)]
pub struct Ground {
    /// Soft spots met per 100 m driven, mean (a Poisson process in
    /// distance).
    pub soft_spots_per_100m: f32,
    /// Length of a soft spot along the robot's path, uniform range, metres.
    pub soft_spot_length: [f32; 2],
    /// Share of the sinking side's wheel speed that still moves the robot,
    /// uniform range (0: the side stalls; 1: no effect).
    pub soft_spot_grip: [f32; 2],
}

impl Default for Ground {
    fn default() -> Self {
        Ground {
            soft_spots_per_100m: 0.0,
            soft_spot_length: [0.2, 0.6],
            soft_spot_grip: [0.0, 0.5],
        }
    }
}

/// The `[placement]` table: how a person sets the robot down in a lane, at
/// the start and after each intervention. Both spreads 0 (the default): the
/// robot is put down centred between the rows and aligned with them.
#[derive(Clone, Copy, Debug, Default, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields, default)]
pub struct Placement {
    /// Sideways error of the LiDAR from the centre between the rows,
    /// standard deviation, metres (drawn from a normal clamped at two of
    /// them).
    pub offset_sd: f32,
    /// Heading error from the rows' direction, standard deviation, degrees
    /// (drawn from a normal clamped at two of them).
    pub heading_sd_deg: f32,
}

/// A field: the lane the robot drives and everything around it. Field files
/// deserialise into it; every key has the documented default.
#[derive(Clone, Debug, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields, default)]
pub struct FieldSpec {
    /// Scenario name.
    pub name: String,
    /// Lane length, metres.
    pub length: f32,
    /// Nominal row spacing, metres.
    pub lane_width: f32,
    /// Standard deviation of the slow along-lane variation of the row spacing, metres.
    pub lane_width_sd: f32,
    /// Rows modelled ([`MIN_ROWS`] to [`MAX_ROWS`]); the robot's lane is in
    /// the middle.
    #[serde(deserialize_with = "rows_from_file")]
    pub rows: u32,
    /// Mean spacing of plants along a row, metres.
    pub plant_spacing: f32,
    /// Standard deviation of the plant spacing, metres.
    pub plant_spacing_sd: f32,
    /// Lateral placement error of plants, standard deviation, metres.
    pub plant_jitter: f32,
    /// Stalk diameter at scan height, uniform range `[min, max]`, metres.
    pub stalk_diameter: [f32; 2],
    /// Chance that a plant is absent.
    pub missing_prob: f32,
    /// Chance that a stalk leans into the lane at scan height.
    pub lodging_prob: f32,
    /// How far a lodged stalk leans at scan height, uniform range, metres.
    pub lodging_shift: [f32; 2],
    /// Mean number of leaves per plant crossing the scan plane.
    pub leaves_per_plant: f32,
    /// Length of a leaf's cut through the scan plane, uniform range, metres.
    pub leaf_length: [f32; 2],
    /// Weeds and grass inside the lane, per square metre.
    pub weeds_per_m2: f32,
    /// Fallen stalks per 100 m of lane.
    pub fallen_stalks_per_100m: f32,
    /// Chance per scan that pitching puts the ground into the scan plane.
    pub ground_hits_prob: f32,
    /// Side without neighbour rows.
    pub border: Border,
    /// Lanes side by side, driven one after the other (1: the single lane).
    pub lanes: u32,
    /// Depth of the headland past the row ends, metres (with `lanes` > 1).
    pub headland: f32,
    /// Turn pattern (`["2L", "1R"]`); empty: serpentine.
    pub pattern: Vec<String>,
    /// Side of the first lane the other lanes lie on (generated fields).
    pub lanes_side: LanesSide,
    /// A plant map (CSV) to take the field from, relative to the field
    /// file; its rows replace the generator's keys.
    pub plants: Option<String>,
    /// Where the robot starts on a plant map (default: centred at the
    /// start of the map's rightmost lane, heading along +x).
    pub start: Option<StartPose>,
    /// The plant map named by `plants`, loaded with the field file.
    #[serde(skip)]
    pub map: Option<crate::map_field::MapHandle>,
    /// A Field Robot Event task whose plant map is drawn per seed (see
    /// [`crate::fre`]); not a field file key.
    #[serde(skip)]
    pub fre: Option<crate::fre::FreTask>,
    /// Planned gaps (`[[gap]]`).
    #[serde(rename = "gap")]
    pub gaps: Vec<Gap>,
    /// Periodic gaps (`[gaps_every]`).
    pub gaps_every: Option<GapsEvery>,
    /// Curves (`[[curve]]`).
    #[serde(rename = "curve")]
    pub curves: Vec<Curve>,
    /// The robot.
    pub robot: RobotSpec,
    /// The LiDAR.
    pub lidar: LidarSpec,
    /// How the operator sets the robot down.
    pub placement: Placement,
    /// Soft ground under the wheels.
    pub ground: Ground,
}

impl Default for FieldSpec {
    fn default() -> Self {
        FieldSpec {
            name: "my-field".into(),
            length: 220.0,
            lane_width: 0.76,
            lane_width_sd: 0.03,
            rows: 4,
            plant_spacing: 0.10,
            plant_spacing_sd: 0.03,
            plant_jitter: 0.02,
            stalk_diameter: [0.018, 0.030],
            missing_prob: 0.0,
            lodging_prob: 0.0,
            lodging_shift: [0.05, 0.20],
            leaves_per_plant: 0.5,
            leaf_length: [0.10, 0.45],
            weeds_per_m2: 0.0,
            fallen_stalks_per_100m: 0.0,
            ground_hits_prob: 0.0,
            border: Border::None,
            gaps: Vec::new(),
            gaps_every: None,
            curves: Vec::new(),
            robot: RobotSpec::default(),
            lidar: LidarSpec::default(),
            placement: Placement::default(),
            ground: Ground::default(),
            lanes: 1,
            headland: 3.0,
            pattern: Vec::new(),
            lanes_side: LanesSide::Left,
            plants: None,
            start: None,
            map: None,
            fre: None,
        }
    }
}

/// A field file or spec that cannot be used. Its `Display` is one sentence
/// naming the key (the caller adds the file name).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct FieldFileError {
    /// The dotted key at fault (`lidar.rate`, `gap[1].side`), empty for a
    /// syntax error of the file as a whole.
    pub key: String,
    /// What is wrong, as the end of a sentence.
    pub problem: String,
}

impl FieldFileError {
    pub(crate) fn new(key: impl Into<String>, problem: impl Into<String>) -> Self {
        FieldFileError {
            key: key.into(),
            problem: problem.into(),
        }
    }
}

impl core::fmt::Display for FieldFileError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        if self.key.is_empty() {
            write!(f, "{}", self.problem)
        } else {
            write!(f, "key `{}` {}", self.key, self.problem)
        }
    }
}

impl std::error::Error for FieldFileError {}

/// Fewest rows a field may model: the lane's own two.
pub const MIN_ROWS: u32 = 2;

/// Most rows a field may model.
pub const MAX_ROWS: u32 = 64;

/// The number of rows from any TOML integer: out of [`MIN_ROWS`]..=[`MAX_ROWS`]
/// is refused here already, so that `-1` or `5000000000` gets the same
/// sentence as `1` rather than a remark about `u32`.
fn rows_from_file<'de, D: serde::Deserializer<'de>>(deserializer: D) -> Result<u32, D::Error> {
    let n = i64::deserialize(deserializer)?;
    u32::try_from(n)
        .ok()
        .filter(|r| (MIN_ROWS..=MAX_ROWS).contains(r))
        .ok_or_else(|| serde::de::Error::custom(rows_problem(n)))
}

fn rows_problem(n: impl core::fmt::Display) -> String {
    format!("must be a whole number from {MIN_ROWS} to {MAX_ROWS}, not {n}")
}

impl FieldSpec {
    /// Parses and validates a field file's text: one TOML parse, one serde
    /// pass that names the key at fault, then [`FieldSpec::validate`].
    /// A map named with `plants` is read relative to the current directory
    /// (see [`FieldSpec::from_toml_str_in`]).
    pub fn from_toml_str(text: &str) -> Result<FieldSpec, FieldFileError> {
        FieldSpec::from_toml_str_in(text, std::path::Path::new("."))
    }

    /// [`FieldSpec::from_toml_str`] for a file in directory `dir`: a plant
    /// map named with `plants` is read relative to it.
    pub fn from_toml_str_in(
        text: &str,
        dir: &std::path::Path,
    ) -> Result<FieldSpec, FieldFileError> {
        let mut spec = FieldSpec::parse_keys(text)?;
        if spec.plants.is_some() {
            crate::map_field::refuse_replaced_keys(text)?;
            spec.load_map(dir)?;
        } else if spec.start.is_some() {
            return Err(FieldFileError::new(
                "start",
                "places the robot on a plant map and needs `plants`",
            ));
        }
        spec.validate()?;
        Ok(spec)
    }

    /// Loads the plant map named by `plants` (relative to `dir`), finds its
    /// rows and lanes, and sets `length`, `lane_width`, `rows` and `lanes`
    /// from them.
    pub fn load_map(&mut self, dir: &std::path::Path) -> Result<(), FieldFileError> {
        let Some(name) = &self.plants else {
            return Ok(());
        };
        let path = dir.join(name);
        let map = crate::plant_map::PlantMap::load(&path).map_err(|e| {
            FieldFileError::new("plants", format!("names plant map {}: {e}", path.display()))
        })?;
        let built = crate::map_field::MapField::build(&map, self).map_err(|problem| {
            FieldFileError::new(
                "plants",
                format!("names plant map {}, which {problem}", path.display()),
            )
        })?;
        built.set_spec(self);
        self.map = Some(crate::map_field::MapHandle(std::sync::Arc::new(built)));
        Ok(())
    }

    /// The keys of a field file, checked against the schema.
    fn parse_keys(text: &str) -> Result<FieldSpec, FieldFileError> {
        let deserializer = toml::Deserializer::parse(text).map_err(|e| {
            FieldFileError::new(
                "",
                format!(
                    "is not valid TOML: {}",
                    row_core::text::shorten_quoted(e.message().trim(), QUOTE_LIMIT)
                ),
            )
        })?;
        serde_path_to_error::deserialize(deserializer).map_err(|e| {
            let key = dotted_key(e.path());
            FieldFileError::new(key, plain_problem(e.into_inner().message()))
        })
    }

    /// Reads a field file. An I/O failure is reported as an error without a key.
    pub fn load(path: &std::path::Path) -> Result<FieldSpec, FieldFileError> {
        let text = std::fs::read_to_string(path)
            .map_err(|e| FieldFileError::new("", format!("cannot be read: {e}")))?;
        let dir = path.parent().unwrap_or(std::path::Path::new("."));
        FieldSpec::from_toml_str_in(&text, dir)
    }

    /// The lanes of a generated field, rightmost to leftmost (lane 0 is the
    /// first driven; see [`LanesSide`]).
    pub fn generated_lane_range(&self) -> (i32, i32) {
        let extra = i32::try_from(self.lanes.max(1) - 1).unwrap_or(0);
        match self.lanes_side {
            LanesSide::Left => (0, extra),
            LanesSide::Right => (-extra, 0),
        }
    }

    /// The lanes of the field, rightmost to leftmost, in lanes left of the
    /// first one driven (a plant map's, or a generated field's).
    pub fn lane_range(&self) -> (i32, i32) {
        match &self.map {
            Some(m) => m.0.lane_range,
            None => self.generated_lane_range(),
        }
    }

    /// How many lanes the field layer drives: every lane of the field, or
    /// for a serpentine from a lane inside a plant map, the lanes on the
    /// side it turns to.
    pub fn lanes_to_drive(&self) -> u32 {
        let (low, high) = self.lane_range();
        if self.map.is_some() && self.pattern.is_empty() {
            let side = if high > 0 { high } else { -low };
            u32::try_from(side).unwrap_or(0) + 1
        } else {
            self.lanes
        }
    }

    /// `lanes`, `headland` and `pattern` fit together: every lane the
    /// pattern visits lies in the field (lanes are counted to the left of the
    /// first, as seen driving it, and negative to its right).
    fn validate_lanes(&self) -> Result<(), FieldFileError> {
        if !(1..=200).contains(&self.lanes) {
            return Err(FieldFileError::new(
                "lanes",
                format!("must be a whole number from 1 to 200, not {}", self.lanes),
            ));
        }
        if !(self.headland.is_finite() && (1.0..=50.0).contains(&self.headland)) {
            return Err(FieldFileError::new(
                "headland",
                format!("must lie between 1 m and 50 m, not {}", num(self.headland)),
            ));
        }
        if self.lanes > 1 {
            // Every row of the field must fit inside each curve.
            let reach = (self.lanes as f32 - 1.0 + 0.5 * self.rows as f32) * self.lane_width + 0.5;
            if let Some(i) = self
                .curves
                .iter()
                .position(|c| c.radius.is_nan() || c.radius.abs() <= reach)
            {
                return Err(FieldFileError::new(
                    format!("curve[{i}].radius"),
                    format!(
                        "must exceed {} m in magnitude for a field of {} lanes",
                        num(reach),
                        self.lanes
                    ),
                ));
            }
        }
        let steps = self.turn_pattern()?;
        let (low, high) = self.lane_range();
        let (mut lane, mut dir) = (0i64, 1i64);
        for (i, step) in steps.steps().iter().enumerate() {
            lane += dir * i64::from(step.signed_lanes());
            dir = -dir;
            if lane < i64::from(low) || lane > i64::from(high) {
                return Err(FieldFileError::new(
                    format!("pattern[{i}]"),
                    format!(
                        "leads out of the field (to lane {lane} of lanes {low} to {high}, counted to the left of the first; see lanes_side)"
                    ),
                ));
            }
        }
        Ok(())
    }

    /// The turn pattern (a serpentine, first turn to the left, when empty).
    pub fn turn_pattern(&self) -> Result<row_core::TurnPattern, FieldFileError> {
        // A serpentine turns first toward the field's other lanes.
        let first = if self.lane_range().1 > 0 || self.lanes <= 1 {
            row_core::TurnSide::Left
        } else {
            row_core::TurnSide::Right
        };
        let mut p = row_core::TurnPattern::serpentine(first);
        for (i, text) in self.pattern.iter().enumerate() {
            let step = row_core::TurnStep::parse(text).map_err(|e| {
                FieldFileError::new(format!("pattern[{i}]"), format!("is not a turn: {e}"))
            })?;
            p.push(step)
                .map_err(|e| FieldFileError::new("pattern", e.to_string()))?;
        }
        Ok(p)
    }

    /// Lane width at its narrowest plausible point is positive and rows fit.
    /// Checks every value; names the first bad key.
    pub fn validate(&self) -> Result<(), FieldFileError> {
        fn positive(key: &str, v: f32) -> Result<(), FieldFileError> {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                Err(FieldFileError::new(
                    key,
                    format!("must be greater than 0, not {}", num(v)),
                ))
            }
        }
        fn non_negative(key: &str, v: f32) -> Result<(), FieldFileError> {
            if v.is_finite() && v >= 0.0 {
                Ok(())
            } else {
                Err(FieldFileError::new(
                    key,
                    format!("must not be negative, not {}", num(v)),
                ))
            }
        }
        fn probability(key: &str, v: f32) -> Result<(), FieldFileError> {
            if v.is_finite() && (0.0..=1.0).contains(&v) {
                Ok(())
            } else {
                Err(FieldFileError::new(
                    key,
                    format!(
                        "is a probability and must lie between 0 and 1, not {}",
                        num(v)
                    ),
                ))
            }
        }
        /// A value from 0 to `max`.
        fn at_most(key: &str, v: f32, max: f32) -> Result<(), FieldFileError> {
            if v.is_finite() && (0.0..=max).contains(&v) {
                return Ok(());
            }
            Err(FieldFileError::new(
                key,
                format!("must lie between 0 and {}, not {}", num(max), num(v)),
            ))
        }
        /// A range (already checked by `range`) whose maximum is at most
        /// `max` (`unit` appended to it in the message).
        fn range_within(
            key: &str,
            r: [f32; 2],
            max: f32,
            unit: &str,
        ) -> Result<(), FieldFileError> {
            if r[1] <= max {
                return Ok(());
            }
            Err(FieldFileError::new(
                key,
                format!(
                    "must lie within 0 to {}{unit}, not [{}, {}]",
                    num(max),
                    num(r[0]),
                    num(r[1])
                ),
            ))
        }
        fn range(key: &str, r: [f32; 2], allow_zero: bool) -> Result<(), FieldFileError> {
            let [a, b] = r;
            let ok_low = if allow_zero { a >= 0.0 } else { a > 0.0 };
            if !(a.is_finite() && b.is_finite() && ok_low) {
                let bound = if allow_zero {
                    "not be negative"
                } else {
                    "be greater than 0"
                };
                return Err(FieldFileError::new(
                    key,
                    format!("must {bound}, not [{}, {}]", num(a), num(b)),
                ));
            }
            if a > b {
                return Err(FieldFileError::new(
                    key,
                    format!(
                        "is a range whose minimum {} exceeds its maximum {}",
                        num(a),
                        num(b)
                    ),
                ));
            }
            Ok(())
        }
        if self.name.trim().is_empty() {
            return Err(FieldFileError::new("name", "must not be empty"));
        }
        if self.plants.is_some() && self.map.is_none() {
            return Err(FieldFileError::new(
                "plants",
                "names a plant map that was not loaded (read the field file with FieldSpec::load)",
            ));
        }
        positive("length", self.length)?;
        self.validate_lanes()?;
        if self.length > 100_000.0 {
            return Err(FieldFileError::new(
                "length",
                format!(
                    "must lie between 0 and 100000 m (100 km), not {}",
                    num(self.length)
                ),
            ));
        }
        positive("lane_width", self.lane_width)?;
        if self.lane_width < 0.4 || self.lane_width > 3.0 {
            return Err(FieldFileError::new(
                "lane_width",
                format!(
                    "must lie between 0.4 m (the robot is 0.32 m wide) and 3 m, not {}",
                    num(self.lane_width)
                ),
            ));
        }
        non_negative("lane_width_sd", self.lane_width_sd)?;
        if self.lane_width_sd > 0.25 * self.lane_width {
            return Err(FieldFileError::new(
                "lane_width_sd",
                format!(
                    "must lie between 0 and a quarter of lane_width ({} m), not {}",
                    num(0.25 * self.lane_width),
                    num(self.lane_width_sd)
                ),
            ));
        }
        if !(MIN_ROWS..=MAX_ROWS).contains(&self.rows) {
            return Err(FieldFileError::new("rows", rows_problem(self.rows)));
        }
        positive("plant_spacing", self.plant_spacing)?;
        if self.plant_spacing < 0.01 {
            return Err(FieldFileError::new(
                "plant_spacing",
                format!("must be at least 0.01 m, not {}", num(self.plant_spacing)),
            ));
        }
        non_negative("plant_spacing_sd", self.plant_spacing_sd)?;
        non_negative("plant_jitter", self.plant_jitter)?;
        if self.plant_jitter > 0.25 * self.lane_width {
            return Err(FieldFileError::new(
                "plant_jitter",
                format!(
                    "must lie between 0 and a quarter of lane_width ({} m), not {}",
                    num(0.25 * self.lane_width),
                    num(self.plant_jitter)
                ),
            ));
        }
        range("stalk_diameter", self.stalk_diameter, false)?;
        if self.stalk_diameter[1] > 0.2 {
            return Err(FieldFileError::new(
                "stalk_diameter",
                format!(
                    "must lie within 0 to 0.2 m, not [{}, {}]",
                    num(self.stalk_diameter[0]),
                    num(self.stalk_diameter[1])
                ),
            ));
        }
        probability("missing_prob", self.missing_prob)?;
        probability("lodging_prob", self.lodging_prob)?;
        range("lodging_shift", self.lodging_shift, true)?;
        if self.lodging_shift[1] > 0.5 * self.lane_width {
            return Err(FieldFileError::new(
                "lodging_shift",
                format!(
                    "must lie within 0 to half the lane width ({} m), not [{}, {}]",
                    num(0.5 * self.lane_width),
                    num(self.lodging_shift[0]),
                    num(self.lodging_shift[1])
                ),
            ));
        }
        non_negative("leaves_per_plant", self.leaves_per_plant)?;
        if self.leaves_per_plant > 20.0 {
            return Err(FieldFileError::new(
                "leaves_per_plant",
                format!(
                    "must lie between 0 and 20, not {}",
                    num(self.leaves_per_plant)
                ),
            ));
        }
        range("leaf_length", self.leaf_length, false)?;
        if self.leaf_length[1] > 2.0 {
            return Err(FieldFileError::new(
                "leaf_length",
                format!(
                    "must lie within 0 to 2 m, not [{}, {}]",
                    num(self.leaf_length[0]),
                    num(self.leaf_length[1])
                ),
            ));
        }
        non_negative("weeds_per_m2", self.weeds_per_m2)?;
        if self.weeds_per_m2 > 200.0 {
            return Err(FieldFileError::new(
                "weeds_per_m2",
                format!("must lie between 0 and 200, not {}", num(self.weeds_per_m2)),
            ));
        }
        non_negative("fallen_stalks_per_100m", self.fallen_stalks_per_100m)?;
        if self.fallen_stalks_per_100m > 1000.0 {
            return Err(FieldFileError::new(
                "fallen_stalks_per_100m",
                format!(
                    "must lie between 0 and 1000, not {}",
                    num(self.fallen_stalks_per_100m)
                ),
            ));
        }
        probability("ground_hits_prob", self.ground_hits_prob)?;
        for (i, g) in self.gaps.iter().enumerate() {
            non_negative(&format!("gap[{i}].at"), g.at)?;
            positive(&format!("gap[{i}].length"), g.length)?;
            if g.at + g.length > self.length {
                return Err(FieldFileError::new(
                    format!("gap[{i}].at"),
                    format!(
                        "puts the gap ({} m to {} m) beyond the lane's length of {} m",
                        g.at,
                        g.at + g.length,
                        self.length
                    ),
                ));
            }
        }
        if let Some(e) = &self.gaps_every {
            positive("gaps_every.section", e.section)?;
            positive("gaps_every.gap", e.gap)?;
            non_negative("gaps_every.offset_sd", e.offset_sd)?;
            if e.offset_sd > 0.25 * self.lane_width {
                return Err(FieldFileError::new(
                    "gaps_every.offset_sd",
                    format!(
                        "must lie between 0 and a quarter of lane_width ({} m), not {}",
                        num(0.25 * self.lane_width),
                        num(e.offset_sd)
                    ),
                ));
            }
            at_most("gaps_every.end_leaves", e.end_leaves, 20.0)?;
            at_most("gaps_every.alley_weeds_per_m2", e.alley_weeds_per_m2, 200.0)?;
            if e.section < 0.5 {
                return Err(FieldFileError::new(
                    "gaps_every.section",
                    format!("must be at least 0.5 m, not {}", num(e.section)),
                ));
            }
            if e.section + e.gap > self.length {
                return Err(FieldFileError::new(
                    "gaps_every.section",
                    "plus gaps_every.gap must not exceed the lane's length",
                ));
            }
        }
        let mut arcs: Vec<(usize, &Curve)> = self.curves.iter().enumerate().collect();
        for (i, c) in &arcs {
            non_negative(&format!("curve[{i}].at"), c.at)?;
            positive(&format!("curve[{i}].length"), c.length)?;
            let key = format!("curve[{i}].radius");
            if !c.radius.is_finite() || c.radius.abs() < MIN_CURVE_RADIUS {
                return Err(FieldFileError::new(
                    key,
                    format!(
                        "must be at least {MIN_CURVE_RADIUS} m in magnitude (the robot's turning limit), not {}",
                        num(c.radius)
                    ),
                ));
            }
            let outer = 0.5 * self.lane_width * self.rows as f32 + 0.5;
            if c.radius.abs() <= outer {
                return Err(FieldFileError::new(
                    key,
                    format!(
                        "must exceed {outer} m in magnitude so that all {} rows fit inside the curve",
                        self.rows
                    ),
                ));
            }
            if c.at + c.length > self.length {
                return Err(FieldFileError::new(
                    format!("curve[{i}].at"),
                    format!(
                        "puts the curve ({} m to {} m) beyond the lane's length of {} m",
                        c.at,
                        c.at + c.length,
                        self.length
                    ),
                ));
            }
        }
        arcs.sort_by(|a, b| a.1.at.total_cmp(&b.1.at));
        for w in arcs.windows(2) {
            if w[0].1.at + w[0].1.length > w[1].1.at + 1e-4 {
                return Err(FieldFileError::new(
                    format!("curve[{}].at", w[1].0),
                    format!("makes the curve overlap curve[{}]", w[0].0),
                ));
            }
        }
        let speed = self.robot.speed;
        if !(speed.is_finite() && (MIN_SPEED_MPS..=MAX_SPEED_MPS).contains(&speed)) {
            return Err(FieldFileError::new(
                "robot.speed",
                format!(
                    "must lie between {MIN_SPEED_MPS} and {MAX_SPEED_MPS} m/s (the motors' top speed), not {}",
                    num(speed)
                ),
            ));
        }
        let l = &self.lidar;
        if !(l.rate.is_finite() && (MIN_LIDAR_RATE_HZ..=MAX_LIDAR_RATE_HZ).contains(&l.rate)) {
            return Err(FieldFileError::new(
                "lidar.rate",
                format!(
                    "must lie between {MIN_LIDAR_RATE_HZ} and {MAX_LIDAR_RATE_HZ} Hz, not {}",
                    num(l.rate)
                ),
            ));
        }
        non_negative("lidar.range_noise", l.range_noise)?;
        if l.range_noise > 1.0 {
            return Err(FieldFileError::new(
                "lidar.range_noise",
                format!("must lie between 0 and 1 m, not {}", num(l.range_noise)),
            ));
        }
        probability("lidar.dropout", l.dropout)?;
        positive("lidar.max_range", l.max_range)?;
        if l.max_range <= 0.02 || l.max_range > 30.0 {
            return Err(FieldFileError::new(
                "lidar.max_range",
                format!("must lie between 0.02 m and 30 m, not {}", num(l.max_range)),
            ));
        }
        let pl = &self.placement;
        non_negative("placement.offset_sd", pl.offset_sd)?;
        if pl.offset_sd > 0.125 * self.lane_width {
            return Err(FieldFileError::new(
                "placement.offset_sd",
                format!(
                    "must lie between 0 and lane_width / 8 ({} m: two of them put the robot a quarter of the lane off centre), not {}",
                    num(0.125 * self.lane_width),
                    num(pl.offset_sd)
                ),
            ));
        }
        non_negative("placement.heading_sd_deg", pl.heading_sd_deg)?;
        if pl.heading_sd_deg > 10.0 {
            return Err(FieldFileError::new(
                "placement.heading_sd_deg",
                format!(
                    "must lie between 0 and 10 degrees, not {}",
                    num(pl.heading_sd_deg)
                ),
            ));
        }
        let g = &self.ground;
        at_most("ground.soft_spots_per_100m", g.soft_spots_per_100m, 100.0)?;
        range("ground.soft_spot_length", g.soft_spot_length, false)?;
        range_within("ground.soft_spot_length", g.soft_spot_length, 10.0, " m")?;
        range("ground.soft_spot_grip", g.soft_spot_grip, true)?;
        range_within("ground.soft_spot_grip", g.soft_spot_grip, 1.0, "")?;
        if !(l.height.is_finite() && (0.02..=3.0).contains(&l.height)) {
            return Err(FieldFileError::new(
                "lidar.height",
                format!("must lie between 0.02 m and 3 m, not {}", num(l.height)),
            ));
        }
        if self.map.is_some() {
            // The map's own limits bound its size.
            return Ok(());
        }
        self.check_budget()
    }
}
