//! Field files: the TOML description of a lane.
//!
//! Every key is optional and defaults to the documented value. Reading a file
//! checks it in four steps, each failure naming the key at fault:
//! 1. TOML syntax;
//! 2. the key schema (unknown keys, wrong types, whole numbers in range),
//!    walked by hand so the message carries the dotted key path
//!    (`lidar.rate`, `gap[2].side`);
//! 3. the values ([`FieldSpec::validate`]): lengths positive, ranges ordered,
//!    probabilities in `[0, 1]`, `rows` from 2 to 64, curves no tighter than
//!    the robot can turn, gaps and curves inside the lane, the LiDAR rate from
//!    [`MIN_LIDAR_RATE_HZ`] to [`MAX_LIDAR_RATE_HZ`], the speed from
//!    [`MIN_SPEED_MPS`] to [`MAX_SPEED_MPS`];
//! 4. the resource budget: a field whose keys describe more than
//!    [`MAX_FIELD_OBJECTS`] objects (stalks, leaves, weeds and grass, fallen
//!    stalks; see [`FieldSpec::object_estimate`]) is refused before anything
//!    is generated, with the keys that make it so big named. At about
//!    [`BYTES_PER_OBJECT`] bytes each while a field is built and indexed, the
//!    budget is about 4 GB per field (`trial` builds one per worker thread).
//!
//! A value quoted in a message is cut to [`QUOTE_LIMIT`] characters with an
//! ellipsis, so a careless 200 kB string never floods the terminal.
//!
//! [`FieldSpec`] itself deserialises with `deny_unknown_fields`, so a spec
//! built by serde from any other format gets the same key discipline.

use serde::{Deserialize, Serialize};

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

/// Most objects (stalks, leaves, weeds and grass, fallen stalks) one field
/// may hold. See [`FieldSpec::object_estimate`].
pub const MAX_FIELD_OBJECTS: f64 = 20.0e6;

/// Peak memory per object while a field is generated and indexed for ray
/// casting, bytes (measured: about 170 for a stalk, 210 for a leaf).
pub const BYTES_PER_OBJECT: f64 = 200.0;

/// Longest part of a value quoted in an error message, characters.
pub const QUOTE_LIMIT: usize = 40;

/// `text` cut to [`QUOTE_LIMIT`] characters, with an ellipsis if it was longer.
fn excerpt(text: &str) -> String {
    match text.char_indices().nth(QUOTE_LIMIT) {
        Some((end, _)) => format!("{}…", text.get(..end).unwrap_or_default()),
        None => text.to_string(),
    }
}

/// `message` with every span between backticks or double quotes longer than
/// [`QUOTE_LIMIT`] cut short: for messages of the TOML parser, which quote
/// what they refuse.
fn shorten_quoted(message: &str) -> String {
    let mut out = String::with_capacity(message.len().min(4 * QUOTE_LIMIT));
    let mut rest = message;
    while let Some(open) = rest.find(['`', '"']) {
        let (before, tail) = rest.split_at(open);
        out.push_str(before);
        let quote = if tail.starts_with('`') { '`' } else { '"' };
        let inner = tail.get(1..).unwrap_or_default();
        match inner.find(quote) {
            Some(close) => {
                out.push(quote);
                out.push_str(&excerpt(inner.get(..close).unwrap_or_default()));
                out.push(quote);
                rest = inner.get(close + 1..).unwrap_or_default();
            }
            None => {
                out.push(quote);
                out.push_str(&excerpt(inner));
                rest = "";
            }
        }
    }
    out.push_str(rest);
    out
}

/// A number for a message: plain when short, else in scientific notation
/// (`1e-30`, not thirty zeros).
fn num(v: f32) -> String {
    let plain = format!("{v}");
    if plain.len() <= 12 {
        plain
    } else {
        format!("{v:e}")
    }
}

/// Millions, for the budget message.
fn millions(n: f64) -> String {
    if n >= 10.0e6 {
        format!("{:.0} M", n / 1e6)
    } else {
        format!("{:.1} M", n / 1e6)
    }
}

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
}

impl Default for GapsEvery {
    fn default() -> Self {
        GapsEvery {
            section: 5.0,
            gap: 0.5,
            offset_sd: 0.0,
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
}

impl Default for LidarSpec {
    fn default() -> Self {
        LidarSpec {
            rate: 40.0,
            range_noise: 0.013,
            dropout: 0.01,
            max_range: 10.0,
        }
    }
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
    /// Rows modelled (>= 2); the robot's lane is in the middle.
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
            lanes: 1,
            headland: 3.0,
            pattern: Vec::new(),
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
    fn new(key: impl Into<String>, problem: impl Into<String>) -> Self {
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

#[derive(Clone, Copy, PartialEq)]
enum Kind {
    Number,
    /// A whole number in `[min, max]`.
    Integer(i64, i64),
    Text,
    Range,
    Table(&'static [(&'static str, Kind)]),
    ArrayOfTables(&'static [(&'static str, Kind)]),
    /// An array of strings.
    TextArray,
}

const GAP_KEYS: &[(&str, Kind)] = &[
    ("at", Kind::Number),
    ("length", Kind::Number),
    ("side", Kind::Text),
];
const GAPS_EVERY_KEYS: &[(&str, Kind)] = &[
    ("section", Kind::Number),
    ("gap", Kind::Number),
    ("offset_sd", Kind::Number),
];
const CURVE_KEYS: &[(&str, Kind)] = &[
    ("at", Kind::Number),
    ("length", Kind::Number),
    ("radius", Kind::Number),
];
const ROBOT_KEYS: &[(&str, Kind)] = &[("speed", Kind::Number)];
const LIDAR_KEYS: &[(&str, Kind)] = &[
    ("rate", Kind::Number),
    ("range_noise", Kind::Number),
    ("dropout", Kind::Number),
    ("max_range", Kind::Number),
];
const TOP_KEYS: &[(&str, Kind)] = &[
    ("name", Kind::Text),
    ("length", Kind::Number),
    ("lane_width", Kind::Number),
    ("lane_width_sd", Kind::Number),
    ("rows", Kind::Integer(2, 64)),
    ("plant_spacing", Kind::Number),
    ("plant_spacing_sd", Kind::Number),
    ("plant_jitter", Kind::Number),
    ("stalk_diameter", Kind::Range),
    ("missing_prob", Kind::Number),
    ("lodging_prob", Kind::Number),
    ("lodging_shift", Kind::Range),
    ("leaves_per_plant", Kind::Number),
    ("leaf_length", Kind::Range),
    ("weeds_per_m2", Kind::Number),
    ("fallen_stalks_per_100m", Kind::Number),
    ("ground_hits_prob", Kind::Number),
    ("border", Kind::Text),
    ("gap", Kind::ArrayOfTables(GAP_KEYS)),
    ("gaps_every", Kind::Table(GAPS_EVERY_KEYS)),
    ("curve", Kind::ArrayOfTables(CURVE_KEYS)),
    ("robot", Kind::Table(ROBOT_KEYS)),
    ("lidar", Kind::Table(LIDAR_KEYS)),
    ("lanes", Kind::Integer(1, 200)),
    ("headland", Kind::Number),
    ("pattern", Kind::TextArray),
];

fn describe(v: &toml::Value) -> &'static str {
    match v {
        toml::Value::String(_) => "a string",
        toml::Value::Integer(_) => "an integer",
        toml::Value::Float(_) => "a number",
        toml::Value::Boolean(_) => "a boolean",
        toml::Value::Datetime(_) => "a date",
        toml::Value::Array(_) => "an array",
        toml::Value::Table(_) => "a table",
    }
}

fn is_number(v: &toml::Value) -> bool {
    matches!(v, toml::Value::Integer(_) | toml::Value::Float(_))
}

fn check_table(
    table: &toml::Table,
    schema: &[(&'static str, Kind)],
    prefix: &str,
) -> Result<(), FieldFileError> {
    for (key, value) in table {
        let path = if prefix.is_empty() {
            excerpt(key)
        } else {
            format!("{prefix}.{}", excerpt(key))
        };
        let Some((_, kind)) = schema.iter().find(|(k, _)| k == key) else {
            let known: Vec<&str> = schema.iter().map(|(k, _)| *k).collect();
            return Err(FieldFileError::new(
                path,
                format!("is not a known key (known here: {})", known.join(", ")),
            ));
        };
        let wrong = |expected: &str| {
            FieldFileError::new(
                path.clone(),
                format!("must be {expected}, not {}", describe(value)),
            )
        };
        match *kind {
            Kind::Number if !is_number(value) => return Err(wrong("a number")),
            Kind::Integer(min, max) => match value.as_integer() {
                None => return Err(wrong("an integer")),
                Some(i) if !(min..=max).contains(&i) => {
                    return Err(FieldFileError::new(
                        path,
                        format!("must be a whole number from {min} to {max}, not {i}"),
                    ))
                }
                Some(_) => {}
            },
            Kind::Text if !matches!(value, toml::Value::String(_)) => {
                return Err(wrong("a string"))
            }
            Kind::Range => {
                let ok = value
                    .as_array()
                    .is_some_and(|a| a.len() == 2 && a.iter().all(is_number));
                if !ok {
                    return Err(wrong("a range of two numbers `[min, max]`"));
                }
            }
            Kind::TextArray => {
                let ok = value
                    .as_array()
                    .is_some_and(|a| a.iter().all(|v| v.is_str()));
                if !ok {
                    return Err(wrong("an array of strings"));
                }
            }
            Kind::Table(sub) => match value.as_table() {
                Some(t) => check_table(t, sub, &path)?,
                None => return Err(wrong("a table")),
            },
            Kind::ArrayOfTables(sub) => {
                let Some(items) = value.as_array() else {
                    return Err(wrong("an array of tables"));
                };
                for (i, item) in items.iter().enumerate() {
                    let p = format!("{path}[{i}]");
                    match item.as_table() {
                        Some(t) => check_table(t, sub, &p)?,
                        None => {
                            return Err(FieldFileError::new(
                                p,
                                format!("must be a table, not {}", describe(item)),
                            ))
                        }
                    }
                }
            }
            _ => {}
        }
        // Enumerated strings.
        if let Some(s) = value.as_str() {
            let allowed: &[&str] = match key.as_str() {
                "side" => &["both", "left", "right"],
                "border" => &["none", "left", "right"],
                _ => &[],
            };
            if !allowed.is_empty() && !allowed.contains(&s) {
                return Err(FieldFileError::new(
                    path,
                    format!(
                        "must be one of {}, not \"{}\"",
                        allowed.join(", "),
                        excerpt(s)
                    ),
                ));
            }
        }
    }
    Ok(())
}

impl FieldSpec {
    /// Parses and validates a field file's text.
    pub fn from_toml_str(text: &str) -> Result<FieldSpec, FieldFileError> {
        let table: toml::Table = text.parse().map_err(|e: toml::de::Error| {
            FieldFileError::new(
                "",
                format!("is not valid TOML: {}", shorten_quoted(e.message())),
            )
        })?;
        check_table(&table, TOP_KEYS, "")?;
        let spec: FieldSpec = toml::from_str(text)
            .map_err(|e: toml::de::Error| FieldFileError::new("", shorten_quoted(e.message())))?;
        spec.validate()?;
        Ok(spec)
    }

    /// Reads a field file. An I/O failure is reported as an error without a key.
    pub fn load(path: &std::path::Path) -> Result<FieldSpec, FieldFileError> {
        let text = std::fs::read_to_string(path)
            .map_err(|e| FieldFileError::new("", format!("cannot be read: {e}")))?;
        FieldSpec::from_toml_str(&text)
    }

    /// `lanes`, `headland` and `pattern` fit together: every lane the
    /// pattern visits lies in the field (lanes are counted to the left of the
    /// first, as seen driving it).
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
        let (mut lane, mut dir) = (0i64, 1i64);
        for (i, step) in steps.steps().iter().enumerate() {
            lane += dir * i64::from(step.signed_lanes());
            dir = -dir;
            if lane < 0 || lane >= i64::from(self.lanes) {
                return Err(FieldFileError::new(
                    format!("pattern[{i}]"),
                    format!(
                        "leads out of the field (to lane {lane} of lanes 0 to {})",
                        self.lanes - 1
                    ),
                ));
            }
        }
        Ok(())
    }

    /// The turn pattern (a serpentine, first turn to the left, when empty).
    pub fn turn_pattern(&self) -> Result<row_core::TurnPattern, FieldFileError> {
        let mut p = row_core::TurnPattern::default();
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
        positive("length", self.length)?;
        self.validate_lanes()?;
        if self.length > 100_000.0 {
            return Err(FieldFileError::new("length", "must be at most 100 km"));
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
                "must be at most a quarter of lane_width",
            ));
        }
        if self.rows < 2 {
            return Err(FieldFileError::new(
                "rows",
                format!(
                    "must be at least 2 (the lane's own rows), not {}",
                    self.rows
                ),
            ));
        }
        if self.rows > 64 {
            return Err(FieldFileError::new("rows", "must be at most 64"));
        }
        positive("plant_spacing", self.plant_spacing)?;
        if self.plant_spacing < 0.01 {
            return Err(FieldFileError::new(
                "plant_spacing",
                "must be at least 0.01 m",
            ));
        }
        non_negative("plant_spacing_sd", self.plant_spacing_sd)?;
        non_negative("plant_jitter", self.plant_jitter)?;
        if self.plant_jitter > 0.25 * self.lane_width {
            return Err(FieldFileError::new(
                "plant_jitter",
                "must be at most a quarter of lane_width",
            ));
        }
        range("stalk_diameter", self.stalk_diameter, false)?;
        if self.stalk_diameter[1] > 0.2 {
            return Err(FieldFileError::new(
                "stalk_diameter",
                "must be at most 0.2 m",
            ));
        }
        probability("missing_prob", self.missing_prob)?;
        probability("lodging_prob", self.lodging_prob)?;
        range("lodging_shift", self.lodging_shift, true)?;
        if self.lodging_shift[1] > 0.5 * self.lane_width {
            return Err(FieldFileError::new(
                "lodging_shift",
                "must not exceed half the lane width",
            ));
        }
        non_negative("leaves_per_plant", self.leaves_per_plant)?;
        if self.leaves_per_plant > 20.0 {
            return Err(FieldFileError::new(
                "leaves_per_plant",
                "must be at most 20",
            ));
        }
        range("leaf_length", self.leaf_length, false)?;
        if self.leaf_length[1] > 2.0 {
            return Err(FieldFileError::new("leaf_length", "must be at most 2 m"));
        }
        non_negative("weeds_per_m2", self.weeds_per_m2)?;
        if self.weeds_per_m2 > 200.0 {
            return Err(FieldFileError::new("weeds_per_m2", "must be at most 200"));
        }
        non_negative("fallen_stalks_per_100m", self.fallen_stalks_per_100m)?;
        if self.fallen_stalks_per_100m > 1000.0 {
            return Err(FieldFileError::new(
                "fallen_stalks_per_100m",
                "must be at most 1000",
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
                    "must be at most a quarter of lane_width",
                ));
            }
            if e.section < 0.5 {
                return Err(FieldFileError::new(
                    "gaps_every.section",
                    "must be at least 0.5 m",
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
                "must be at most 1 m",
            ));
        }
        probability("lidar.dropout", l.dropout)?;
        positive("lidar.max_range", l.max_range)?;
        if l.max_range <= 0.02 || l.max_range > 30.0 {
            return Err(FieldFileError::new(
                "lidar.max_range",
                "must lie between 0.02 m and 30 m",
            ));
        }
        self.check_budget()
    }

    /// About how many objects [`Field::generate`](crate::Field::generate)
    /// would make of this spec, by kind: the expected counts from the keys,
    /// before gaps (an upper estimate). Cheap: nothing is generated.
    pub fn object_estimate(&self) -> ObjectEstimate {
        // Plants are placed from 1 m before the lane to 3 m beyond it; the
        // mean step is at least the spacing (short steps are clamped).
        let row_length = f64::from(self.length) + 4.0;
        let spacing = f64::from(self.plant_spacing).max(0.01);
        let kept = (1.0 - f64::from(self.missing_prob)).clamp(0.0, 1.0);
        let plants = f64::from(self.rows) * (row_length / spacing).ceil() * kept;
        let leaves = plants * f64::from(self.leaves_per_plant).max(0.0);
        let weeds = f64::from(self.weeds_per_m2).max(0.0)
            * f64::from(self.length)
            * f64::from(self.lane_width);
        let fallen =
            f64::from(self.fallen_stalks_per_100m).max(0.0) * f64::from(self.length) / 100.0;
        ObjectEstimate {
            plants,
            leaves,
            weeds,
            fallen,
        }
    }

    /// Refuses a spec over the object budget, naming the keys behind the bulk.
    fn check_budget(&self) -> Result<(), FieldFileError> {
        let e = self.object_estimate();
        let total = e.total();
        if !total.is_finite() {
            return Err(FieldFileError::new(
                "",
                "describes an unbounded number of objects",
            ));
        }
        if total <= MAX_FIELD_OBJECTS {
            return Ok(());
        }
        let plant_keys = format!(
            "length = {}, rows = {} and plant_spacing = {}",
            num(self.length),
            self.rows,
            num(self.plant_spacing)
        );
        let mut parts = vec![
            (
                e.plants,
                format!("{} plants from {plant_keys}", millions(e.plants)),
            ),
            (
                e.leaves,
                format!(
                    "{} leaves from leaves_per_plant = {} on those plants",
                    millions(e.leaves),
                    num(self.leaves_per_plant)
                ),
            ),
            (
                e.weeds,
                format!(
                    "{} weeds from weeds_per_m2 = {} over length × lane_width",
                    millions(e.weeds),
                    num(self.weeds_per_m2)
                ),
            ),
            (
                e.fallen,
                format!(
                    "{} fallen stalks from fallen_stalks_per_100m = {} over length",
                    millions(e.fallen),
                    num(self.fallen_stalks_per_100m)
                ),
            ),
        ];
        // Name what matters: the kinds that make up at least a tenth of it,
        // and the plants whenever their leaves are named.
        let leaves_named = e.leaves >= 0.1 * total;
        if let Some(plants) = parts.first_mut() {
            if leaves_named {
                plants.0 = plants.0.max(e.leaves);
            }
        }
        parts.sort_by(|a, b| b.0.total_cmp(&a.0));
        let named: Vec<String> = parts
            .into_iter()
            .filter(|(n, _)| *n >= 0.1 * total)
            .map(|(_, text)| text)
            .collect();
        Err(FieldFileError::new(
            "",
            format!(
                "is too big to simulate: about {} objects ({}), more than the budget of {} objects (about {:.0} GB); shorten length or lower the keys named",
                millions(total),
                named.join("; "),
                millions(MAX_FIELD_OBJECTS),
                MAX_FIELD_OBJECTS * BYTES_PER_OBJECT / 1e9
            ),
        ))
    }
}

/// The expected number of objects of a field, by kind (see
/// [`FieldSpec::object_estimate`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ObjectEstimate {
    /// Stalks of every row.
    pub plants: f64,
    /// Leaves crossing the scan plane.
    pub leaves: f64,
    /// Weed stems and grass blades in the lane.
    pub weeds: f64,
    /// Fallen stalks.
    pub fallen: f64,
}

impl ObjectEstimate {
    /// All objects.
    pub fn total(&self) -> f64 {
        self.plants + self.leaves + self.weeds + self.fallen
    }

    /// Peak memory to generate and index them, bytes (about).
    pub fn bytes(&self) -> f64 {
        self.total() * BYTES_PER_OBJECT
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn err(text: &str) -> FieldFileError {
        FieldSpec::from_toml_str(text).unwrap_err()
    }

    #[test]
    fn empty_file_is_the_defaults() {
        assert_eq!(FieldSpec::from_toml_str("").unwrap(), FieldSpec::default());
    }

    #[test]
    fn the_design_example_parses() {
        let text = r#"
name = "my-field"
length = 220.0
lane_width = 0.76
lane_width_sd = 0.03
rows = 4
plant_spacing = 0.10
plant_spacing_sd = 0.03
plant_jitter = 0.02
stalk_diameter = [0.018, 0.030]
missing_prob = 0.0
lodging_prob = 0.0
lodging_shift = [0.05, 0.20]
leaves_per_plant = 0.5
leaf_length = [0.10, 0.45]
weeds_per_m2 = 0.0
fallen_stalks_per_100m = 0.0
ground_hits_prob = 0.0
border = "none"

[[gap]]
at = 40.0
length = 1.0
side = "both"

[gaps_every]
section = 5.0
gap = 0.5

[[curve]]
at = 150.0
length = 25.0
radius = 8.0

[robot]
speed = 0.7

[lidar]
rate = 40.0
range_noise = 0.013
dropout = 0.01
max_range = 10.0
"#;
        let s = FieldSpec::from_toml_str(text).unwrap();
        assert_eq!(s.gaps.len(), 1);
        assert_eq!(s.curves[0].radius, 8.0);
        assert_eq!(s.gaps_every, Some(GapsEvery::default()));
        // Integers are accepted where numbers are expected.
        let s = FieldSpec::from_toml_str("length = 100\n[lidar]\nrate = 10").unwrap();
        assert_eq!((s.length, s.lidar.rate), (100.0, 10.0));
    }

    #[test]
    fn unknown_keys_are_named() {
        let e = err("lenght = 3.0");
        assert_eq!(e.key, "lenght");
        assert!(e.to_string().contains("`lenght`"), "{e}");
        assert_eq!(err("[lidar]\nrte = 3.0").key, "lidar.rte");
        assert_eq!(err("[[gap]]\nat = 3.0\nwidth = 1.0").key, "gap[0].width");
        assert_eq!(err("[sensor]\nx = 1").key, "sensor");
    }

    #[test]
    fn wrong_types_are_named() {
        let e = err("length = \"long\"");
        assert_eq!(e.key, "length");
        assert!(e.to_string().contains("must be a number"), "{e}");
        assert_eq!(err("rows = 4.5").key, "rows");
        assert_eq!(err("stalk_diameter = 0.02").key, "stalk_diameter");
        assert_eq!(err("stalk_diameter = [0.02]").key, "stalk_diameter");
        assert_eq!(err("border = 3").key, "border");
        assert_eq!(err("border = \"top\"").key, "border");
        assert_eq!(err("lidar = 3").key, "lidar");
        assert_eq!(err("[[gap]]\nside = \"middle\"").key, "gap[0].side");
        assert_eq!(err("gap = 5").key, "gap");
    }

    #[test]
    fn bad_values_are_named() {
        let cases = [
            ("length = -5.0", "length"),
            ("length = 0", "length"),
            ("lane_width = 0.0", "lane_width"),
            ("plant_spacing = -0.1", "plant_spacing"),
            ("plant_spacing_sd = -0.1", "plant_spacing_sd"),
            ("stalk_diameter = [0.03, 0.02]", "stalk_diameter"),
            ("leaf_length = [-0.1, 0.2]", "leaf_length"),
            ("lodging_shift = [0.3, 0.1]", "lodging_shift"),
            ("missing_prob = 1.5", "missing_prob"),
            ("lodging_prob = -0.1", "lodging_prob"),
            ("ground_hits_prob = 2", "ground_hits_prob"),
            ("rows = 1", "rows"),
            ("weeds_per_m2 = -1", "weeds_per_m2"),
            ("[[curve]]\nat = 10\nlength = 5\nradius = 0.5", "curve[0].radius"),
            ("[[curve]]\nat = 10\nlength = 5\nradius = -0.9", "curve[0].radius"),
            ("[[curve]]\nat = 10\nlength = 5\nradius = 0", "curve[0].radius"),
            ("length = 50\n[[curve]]\nat = 48\nlength = 5\nradius = 20", "curve[0].at"),
            ("[[curve]]\nat = 10\nlength = -5\nradius = 20", "curve[0].length"),
            (
                "[[curve]]\nat = 10\nlength = 5\nradius = 20\n[[curve]]\nat = 12\nlength = 5\nradius = 20",
                "curve[1].at",
            ),
            ("length = 50\n[[gap]]\nat = 49.5\nlength = 1", "gap[0].at"),
            ("[[gap]]\nat = 10\nlength = 0", "gap[0].length"),
            ("[[gap]]\nat = -1\nlength = 1", "gap[0].at"),
            ("[gaps_every]\nsection = 0\ngap = 0.5", "gaps_every.section"),
            ("[gaps_every]\nsection = 5\ngap = -0.5", "gaps_every.gap"),
            (
                "[gaps_every]\nsection = 5\ngap = 0.5\noffset_sd = -0.1",
                "gaps_every.offset_sd",
            ),
            ("[robot]\nspeed = 0", "robot.speed"),
            ("[lidar]\nrate = 0", "lidar.rate"),
            ("[lidar]\nrate = -40", "lidar.rate"),
            ("[lidar]\nrate = 1e-30", "lidar.rate"),
            ("[lidar]\nrate = 0.5", "lidar.rate"),
            ("[lidar]\nrate = 150", "lidar.rate"),
            ("[robot]\nspeed = 1e-30", "robot.speed"),
            ("[robot]\nspeed = 2", "robot.speed"),
            ("rows = -1", "rows"),
            ("rows = 65", "rows"),
            ("rows = 5000000000", "rows"),
            ("[lidar]\ndropout = 1.1", "lidar.dropout"),
            ("[lidar]\nmax_range = 0", "lidar.max_range"),
            ("[lidar]\nrange_noise = -0.01", "lidar.range_noise"),
            ("name = \"\"", "name"),
        ];
        for (text, key) in cases {
            let e = err(text);
            assert_eq!(e.key, key, "{text}: {e}");
            assert!(e.to_string().contains(&format!("`{key}`")), "{e}");
        }
    }

    #[test]
    fn syntax_errors_are_sentences() {
        let e = err("length = ");
        assert_eq!(e.key, "");
        assert!(e.to_string().starts_with("is not valid TOML"), "{e}");
    }

    #[test]
    fn rates_and_speeds_at_the_limits_are_accepted() {
        for text in [
            "[lidar]\nrate = 1",
            "[lidar]\nrate = 100",
            "[robot]\nspeed = 0.1",
            "[robot]\nspeed = 1.2",
        ] {
            assert!(FieldSpec::from_toml_str(text).is_ok(), "{text}");
        }
        let e = err("[lidar]\nrate = 1e-30");
        assert_eq!(
            e.to_string(),
            "key `lidar.rate` must lie between 1 and 100 Hz, not 1e-30"
        );
        assert_eq!(
            err("rows = -1").to_string(),
            "key `rows` must be a whole number from 2 to 64, not -1"
        );
    }

    #[test]
    fn long_values_are_quoted_short() {
        let long = "x".repeat(200_000);
        for text in [
            format!("border = \"{long}\""),
            format!("{long} = 1"),
            format!("[lidar]\n{long} = 1"),
            format!("name = \"{long}"),
            format!("length = {long}"),
        ] {
            let m = err(&text).to_string();
            assert!(m.len() < 400, "{} characters: {}", m.len(), &m[..400]);
        }
        let e = err(&format!("border = \"{long}\""));
        assert!(
            e.to_string().contains(&format!("\"{}…\"", "x".repeat(40))),
            "{e}"
        );
        assert_eq!(excerpt("short"), "short");
        assert_eq!(excerpt(&"é".repeat(41)), format!("{}…", "é".repeat(40)));
        assert_eq!(
            shorten_quoted(&format!("unknown `{long}`, expected \"ab\"")),
            format!("unknown `{}…`, expected \"ab\"", "x".repeat(40))
        );
        assert_eq!(shorten_quoted("no quotes"), "no quotes");
        assert_eq!(shorten_quoted("open `abc"), "open `abc");
    }

    #[test]
    fn the_object_estimate_matches_a_generated_field() {
        let spec = FieldSpec {
            length: 60.0,
            leaves_per_plant: 2.0,
            weeds_per_m2: 3.0,
            fallen_stalks_per_100m: 20.0,
            ..FieldSpec::default()
        };
        let e = spec.object_estimate();
        let f = crate::Field::generate(&spec, 1);
        let near = |est: f64, n: usize, tol: f64| {
            let n = n as f64;
            assert!(
                (est - n).abs() <= tol * n.max(10.0),
                "estimate {est}, made {n}"
            );
        };
        near(e.plants, f.stalks.len(), 0.05);
        near(e.leaves, f.leaves.len(), 0.05);
        near(e.weeds, f.weed_stems.len() + f.weed_blades.len(), 0.3);
        near(e.fallen, f.fallen.len(), 0.5);
        assert!(e.total() < 2.0 * FieldSpec::default().object_estimate().total());
    }

    #[test]
    fn fields_over_the_budget_are_refused_naming_the_keys() {
        let text = "length = 1000\nrows = 64\nplant_spacing = 0.01\nleaves_per_plant = 20";
        let started = std::time::Instant::now();
        let e = err(text);
        assert!(
            started.elapsed().as_secs_f64() < 1.0,
            "it must not generate"
        );
        let m = e.to_string();
        for key in [
            "length",
            "rows",
            "plant_spacing",
            "leaves_per_plant",
            "20 M",
        ] {
            assert!(m.contains(key), "{key} missing from: {m}");
        }
        assert!(m.starts_with("is too big to simulate: about 135 M objects (6.4 M plants from length = 1000, rows = 64 and plant_spacing = 0.01; 129 M leaves"), "{m}");
        // Weeds alone can be too many too, and only their keys are named.
        let m = err("length = 100000\nlane_width = 3\nweeds_per_m2 = 200").to_string();
        assert!(m.contains("weeds_per_m2 = 200"), "{m}");
        assert!(!m.contains("leaves_per_plant"), "{m}");
        // Every built-in scenario is far inside it.
        for spec in crate::paper_suite() {
            assert!(spec.object_estimate().total() < 0.01 * MAX_FIELD_OBJECTS);
        }
        // Just inside it is accepted.
        let ok = FieldSpec {
            length: 4000.0,
            rows: 40,
            plant_spacing: 0.01,
            leaves_per_plant: 0.0,
            ..FieldSpec::default()
        };
        assert!(ok.object_estimate().total() < MAX_FIELD_OBJECTS);
        assert_eq!(ok.validate(), Ok(()));
    }
}
