//! Plant maps: a field given plant by plant, as a CSV file (a surveyed
//! field, an RTK planter log, a world exported from another simulator).
//!
//! The file has a header row; columns are found by name, in any order:
//!
//! | column | required | meaning |
//! |---|---|---|
//! | `x_m`, `y_m` | yes | field-local metres: x along the rows, y to the left |
//! | `kind` | no (`crop`) | `crop`, `weed` or `obstacle` |
//! | `stem_diameter_m` | no | stalk diameter at scan height |
//! | `canopy_radius_m` | no | how far the plant's leaves reach |
//! | `height_m` | no | plant height |
//! | `row` | no | integer row index |
//!
//! An empty cell of an optional column takes the default. Parsing never panics: any input gives a
//! [`PlantMap`] or a [`PlantMapError`] naming the line (1 is the header) and
//! the column at fault. Limits: [`MAX_PLANT_MAP_BYTES`], [`MAX_PLANTS`],
//! coordinates within [`MAX_COORDINATE_M`], no two plants closer than
//! [`DUPLICATE_M`], sizes within the bounds of each column.

/// Largest plant map read, bytes (16 MiB: about 300,000 lines of all seven
/// columns).
pub const MAX_PLANT_MAP_BYTES: usize = 16 << 20;
/// Most plants a map may list.
pub const MAX_PLANTS: usize = 200_000;
/// Largest |x| or |y| of a plant, metres (a field-local frame: a field of
/// 10 km across is not a field).
pub const MAX_COORDINATE_M: f32 = 5_000.0;
/// Two plants closer than this are one plant listed twice, metres.
pub const DUPLICATE_M: f32 = 0.002;
/// Largest stalk diameter, metres.
pub const MAX_STEM_DIAMETER_M: f32 = 0.5;
/// Largest canopy radius, metres.
pub const MAX_CANOPY_RADIUS_M: f32 = 3.0;
/// Tallest plant, metres.
pub const MAX_HEIGHT_M: f32 = 10.0;
/// Largest |row| index.
pub const MAX_ROW_INDEX: i64 = 100_000;

/// What a plant of the map is.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PlantKind {
    /// A crop plant: the rows are made of them; the robot must not touch one.
    Crop,
    /// A weed: seen by the LiDAR, bends away under the robot.
    Weed,
    /// An obstacle (a can, a stone): seen and in the robot's way.
    Obstacle,
}

/// One plant of a map.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Plant {
    /// Field-local x, metres (along the rows).
    pub x: f32,
    /// Field-local y, metres (to the left).
    pub y: f32,
    /// Crop, weed or obstacle.
    pub kind: PlantKind,
    /// Stalk diameter at scan height, metres (`None`: the field file's range).
    pub stem_diameter: Option<f32>,
    /// Reach of the leaves, metres (`None`: the field file's leaf keys alone).
    pub canopy_radius: Option<f32>,
    /// Height, metres (`None`: taller than the scan plane).
    pub height: Option<f32>,
    /// Row index given in the file.
    pub row: Option<i64>,
    /// Line of the file it was read from (1 is the header).
    pub line: u64,
}

/// The plants of a map, in file order.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct PlantMap {
    /// Every plant.
    pub plants: Vec<Plant>,
}

/// A plant map that cannot be used: the line (1: the header; 0: the file as
/// a whole) and column at fault, and what is wrong.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct PlantMapError {
    /// Line number, from 1 (the header); 0 for the file as a whole.
    pub line: u64,
    /// Column name, empty when no column is at fault.
    pub column: String,
    /// What is wrong, as the end of a sentence.
    pub problem: String,
}

impl PlantMapError {
    fn new(line: u64, column: &str, problem: impl Into<String>) -> Self {
        PlantMapError {
            line,
            column: column.into(),
            problem: problem.into(),
        }
    }
}

impl core::fmt::Display for PlantMapError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match (self.line, self.column.is_empty()) {
            (0, _) => write!(f, "{}", self.problem),
            (l, true) => write!(f, "line {l}: {}", self.problem),
            (l, false) => write!(f, "line {l}, column `{}`: {}", self.column, self.problem),
        }
    }
}

impl std::error::Error for PlantMapError {}

/// The columns a map may have.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Column {
    X,
    Y,
    Kind,
    StemDiameter,
    CanopyRadius,
    Height,
    Row,
}

/// Column names, as in the header.
const COLUMNS: [(&str, Column); 7] = [
    ("x_m", Column::X),
    ("y_m", Column::Y),
    ("kind", Column::Kind),
    ("stem_diameter_m", Column::StemDiameter),
    ("canopy_radius_m", Column::CanopyRadius),
    ("height_m", Column::Height),
    ("row", Column::Row),
];

fn column_name(c: Column) -> &'static str {
    COLUMNS
        .iter()
        .find(|(_, k)| *k == c)
        .map_or("", |(name, _)| name)
}

/// `text` cut short for a message.
fn quote(text: &str) -> String {
    match text.char_indices().nth(24) {
        Some((end, _)) => format!("\"{}…\"", text.get(..end).unwrap_or_default()),
        None => format!("{text:?}"),
    }
}

/// A number of a cell: finite, within `[min, max]` (`min` excluded when
/// `open_min`).
fn number(
    cell: &str,
    line: u64,
    column: Column,
    (min, max): (f32, f32),
    open_min: bool,
) -> Result<f32, PlantMapError> {
    let name = column_name(column);
    let v: f32 = cell
        .parse()
        .map_err(|_| PlantMapError::new(line, name, format!("{} is not a number", quote(cell))))?;
    if !v.is_finite() {
        return Err(PlantMapError::new(
            line,
            name,
            format!("must be a finite number, not {}", quote(cell)),
        ));
    }
    let low_ok = if open_min { v > min } else { v >= min };
    if !(low_ok && v <= max) {
        let low = if open_min { "greater than" } else { "at least" };
        return Err(PlantMapError::new(
            line,
            name,
            format!("must be {low} {min} and at most {max}, not {v}"),
        ));
    }
    Ok(v)
}

impl PlantMap {
    /// Parses a plant map's bytes (see the module docs for the format).
    pub fn from_csv(bytes: &[u8]) -> Result<PlantMap, PlantMapError> {
        if bytes.len() > MAX_PLANT_MAP_BYTES {
            return Err(PlantMapError::new(
                0,
                "",
                format!(
                    "is {} bytes long, more than the {MAX_PLANT_MAP_BYTES} bytes a plant map may have",
                    bytes.len()
                ),
            ));
        }
        let mut reader = csv::ReaderBuilder::new()
            .has_headers(true)
            .trim(csv::Trim::All)
            .flexible(false)
            .from_reader(bytes);
        // Line numbers from byte offsets, counted once through the file.
        let line_at = |byte: u64| {
            let end = usize::try_from(byte).unwrap_or(usize::MAX).min(bytes.len());
            1 + bytes
                .get(..end)
                .map_or(0, |b| b.iter().filter(|&&c| c == b'\n').count()) as u64
        };
        let csv_error = |e: csv::Error| {
            let line = e.position().map_or(0, |p| line_at(p.byte()));
            let problem = match e.kind() {
                csv::ErrorKind::UnequalLengths {
                    expected_len, len, ..
                } => format!("has {len} cells where the header has {expected_len}"),
                csv::ErrorKind::Utf8 { .. } => "is not UTF-8 text".to_string(),
                _ => format!("cannot be read: {e}"),
            };
            PlantMapError::new(line, "", problem)
        };
        let header = reader.headers().map_err(csv_error)?.clone();
        let header_line = header.position().map_or(1, |p| line_at(p.byte()));
        let mut columns: Vec<Column> = Vec::with_capacity(header.len());
        for name in header.iter() {
            let column = COLUMNS
                .iter()
                .find(|(n, _)| *n == name)
                .map(|(_, c)| *c)
                .ok_or_else(|| {
                    PlantMapError::new(
                        header_line,
                        name,
                        format!(
                            "is not a known column (known: {})",
                            COLUMNS.map(|(n, _)| n).join(", ")
                        ),
                    )
                })?;
            if columns.contains(&column) {
                return Err(PlantMapError::new(header_line, name, "appears twice"));
            }
            columns.push(column);
        }
        for required in [Column::X, Column::Y] {
            if !columns.contains(&required) {
                return Err(PlantMapError::new(
                    header_line,
                    column_name(required),
                    "is required and missing from the header",
                ));
            }
        }
        let coordinate = (-MAX_COORDINATE_M, MAX_COORDINATE_M);
        let mut plants = Vec::new();
        let mut record = csv::StringRecord::new();
        // Newlines counted so far, up to byte `counted`.
        let (mut counted, mut line) = (0usize, 1u64);
        while reader.read_record(&mut record).map_err(csv_error)? {
            let byte = record
                .position()
                .map_or(counted, |p| usize::try_from(p.byte()).unwrap_or(usize::MAX))
                .min(bytes.len());
            // The reported start may lie on blank lines skipped before it.
            let skipped = bytes.get(byte..).map_or(0, |b| {
                b.iter().take_while(|&&c| c == b'\n' || c == b'\r').count()
            });
            let byte = byte + skipped;
            if byte > counted {
                line += bytes
                    .get(counted..byte)
                    .map_or(0, |b| b.iter().filter(|&&c| c == b'\n').count())
                    as u64;
                counted = byte;
            }
            if plants.len() >= MAX_PLANTS {
                return Err(PlantMapError::new(
                    line,
                    "",
                    format!("is past the {MAX_PLANTS} plants a map may list"),
                ));
            }
            let mut plant = Plant {
                x: 0.0,
                y: 0.0,
                kind: PlantKind::Crop,
                stem_diameter: None,
                canopy_radius: None,
                height: None,
                row: None,
                line,
            };
            for (cell, &column) in record.iter().zip(&columns) {
                let name = column_name(column);
                if cell.is_empty() {
                    if matches!(column, Column::X | Column::Y) {
                        return Err(PlantMapError::new(line, name, "is empty"));
                    }
                    continue;
                }
                match column {
                    Column::X => plant.x = number(cell, line, column, coordinate, false)?,
                    Column::Y => plant.y = number(cell, line, column, coordinate, false)?,
                    Column::Kind => {
                        plant.kind = match cell {
                            "crop" => PlantKind::Crop,
                            "weed" => PlantKind::Weed,
                            "obstacle" => PlantKind::Obstacle,
                            _ => {
                                return Err(PlantMapError::new(
                                    line,
                                    name,
                                    format!("must be crop, weed or obstacle, not {}", quote(cell)),
                                ))
                            }
                        }
                    }
                    Column::StemDiameter => {
                        plant.stem_diameter = Some(number(
                            cell,
                            line,
                            column,
                            (0.0, MAX_STEM_DIAMETER_M),
                            true,
                        )?)
                    }
                    Column::CanopyRadius => {
                        plant.canopy_radius = Some(number(
                            cell,
                            line,
                            column,
                            (0.0, MAX_CANOPY_RADIUS_M),
                            false,
                        )?)
                    }
                    Column::Height => {
                        plant.height = Some(number(cell, line, column, (0.0, MAX_HEIGHT_M), true)?)
                    }
                    Column::Row => {
                        let v: i64 = cell.parse().map_err(|_| {
                            PlantMapError::new(
                                line,
                                name,
                                format!("{} is not a whole number", quote(cell)),
                            )
                        })?;
                        if v.unsigned_abs() > MAX_ROW_INDEX.unsigned_abs() {
                            return Err(PlantMapError::new(
                                line,
                                name,
                                format!("must lie between -{MAX_ROW_INDEX} and {MAX_ROW_INDEX}, not {v}"),
                            ));
                        }
                        plant.row = Some(v);
                    }
                }
            }
            plants.push(plant);
        }
        let map = PlantMap { plants };
        map.check_duplicates()?;
        map.check_rows_given()?;
        Ok(map)
    }

    /// Reads a plant map file; the error names neither the file nor I/O
    /// details beyond one sentence (the caller adds the file's name).
    pub fn load(path: &std::path::Path) -> Result<PlantMap, PlantMapError> {
        use std::io::Read;
        let unreadable =
            |e: std::io::Error| PlantMapError::new(0, "", format!("cannot be read: {e}"));
        let file = std::fs::File::open(path).map_err(unreadable)?;
        let mut bytes = Vec::new();
        // One byte more than allowed, so that a longer file is refused.
        file.take(MAX_PLANT_MAP_BYTES as u64 + 1)
            .read_to_end(&mut bytes)
            .map_err(unreadable)?;
        PlantMap::from_csv(&bytes)
    }

    /// Refuses two plants closer than [`DUPLICATE_M`], naming both lines.
    fn check_duplicates(&self) -> Result<(), PlantMapError> {
        // Plants keyed by their cell of the duplicate distance, sorted: the
        // three cells (cx + dx, cy - 1 ..= cy + 1) of each column are one
        // run of the sorted keys, found by binary search (no hashing).
        let cell = |v: f32| (v / DUPLICATE_M).floor() as i64;
        let mut keyed: Vec<((i64, i64), usize)> = self
            .plants
            .iter()
            .enumerate()
            .map(|(i, p)| ((cell(p.x), cell(p.y)), i))
            .collect();
        keyed.sort_unstable();
        // The first plant (in file order) with an earlier one too close,
        // and the earliest such other.
        let mut found: Option<(usize, usize)> = None;
        for (i, p) in self.plants.iter().enumerate() {
            let (cx, cy) = (cell(p.x), cell(p.y));
            for dx in -1..=1 {
                let from = keyed.partition_point(|k| k.0 < (cx + dx, cy - 1));
                let to = keyed.partition_point(|k| k.0 <= (cx + dx, cy + 1));
                for &(_, j) in keyed.get(from..to).unwrap_or(&[]) {
                    let Some(q) = self.plants.get(j) else {
                        continue;
                    };
                    let close = j < i && (p.x - q.x).hypot(p.y - q.y) < DUPLICATE_M;
                    if close && found.map_or(true, |(_, k)| j < k) {
                        found = Some((i, j));
                    }
                }
            }
            if found.is_some() {
                break;
            }
        }
        if let Some((i, j)) = found {
            let line = |k: usize| self.plants.get(k).map_or(0, |p| p.line);
            return Err(PlantMapError::new(
                line(i),
                "x_m",
                format!(
                    "puts a plant where line {} has one already (closer than {DUPLICATE_M} m)",
                    line(j)
                ),
            ));
        }
        Ok(())
    }

    /// With a `row` column, every crop plant has a row or none has.
    fn check_rows_given(&self) -> Result<(), PlantMapError> {
        let mut crops = self.plants.iter().filter(|p| p.kind == PlantKind::Crop);
        let Some(first) = crops.next() else {
            return Ok(());
        };
        let given = first.row.is_some();
        match crops.find(|p| p.row.is_some() != given) {
            Some(p) => Err(PlantMapError::new(
                p.line,
                "row",
                format!(
                    "must be given for every crop plant or for none (line {} {} one)",
                    first.line,
                    if given { "has" } else { "has no" }
                ),
            )),
            None => Ok(()),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn err(text: &str) -> PlantMapError {
        PlantMap::from_csv(text.as_bytes()).unwrap_err()
    }

    #[test]
    fn columns_by_name_in_any_order() {
        let m = PlantMap::from_csv(
            b"y_m,kind,x_m,row,height_m\n0.38,crop,1.5,2,1.8\n\n-0.1,weed,2.0,,\n",
        )
        .unwrap();
        assert_eq!(m.plants.len(), 2);
        let p = m.plants[0];
        assert_eq!(
            (p.x, p.y, p.kind, p.row, p.height),
            (1.5, 0.38, PlantKind::Crop, Some(2), Some(1.8))
        );
        assert_eq!(p.line, 2);
        let w = m.plants[1];
        assert_eq!(
            (w.kind, w.row, w.height, w.line),
            (PlantKind::Weed, None, None, 4)
        );
    }

    #[test]
    fn errors_name_line_and_column() {
        let e = err("x_m,y_m,colour\n1,2,red\n");
        assert_eq!((e.line, e.column.as_str()), (1, "colour"));
        assert!(e.to_string().contains("not a known column"), "{e}");
        let e = err("x_m\n1\n");
        assert_eq!((e.line, e.column.as_str()), (1, "y_m"));
        let e = err("x_m,y_m\n1,2\n3,NaN\n");
        assert_eq!((e.line, e.column.as_str()), (3, "y_m"), "{e}");
        let e = err("x_m,y_m\n1,2\n3,abc\n");
        assert_eq!((e.line, e.column.as_str()), (3, "y_m"));
        assert!(e.to_string().contains("\"abc\" is not a number"), "{e}");
        let e = err("x_m,y_m\n1e9,2\n");
        assert_eq!((e.line, e.column.as_str()), (2, "x_m"));
        let e = err("x_m,y_m\n1,2\n1,2.0005\n");
        assert_eq!((e.line, e.column.as_str()), (3, "x_m"));
        assert!(e.to_string().contains("line 2"), "{e}");
        let e = err("x_m,y_m,stem_diameter_m\n1,2,0\n");
        assert_eq!((e.line, e.column.as_str()), (2, "stem_diameter_m"));
        let e = err("x_m,y_m,kind\n1,2,tree\n");
        assert_eq!((e.line, e.column.as_str()), (2, "kind"));
        let e = err("x_m,y_m,row\n1,2,1.5\n");
        assert_eq!((e.line, e.column.as_str()), (2, "row"));
        let e = err("x_m,y_m,row\n1,2,-9223372036854775808\n");
        assert_eq!((e.line, e.column.as_str()), (2, "row"), "{e}");
        assert!(e.to_string().contains("must lie between"), "{e}");
        let e = err("x_m,y_m,row\n1,2,1\n2,2,\n");
        assert_eq!((e.line, e.column.as_str()), (3, "row"));
        let e = err("x_m,y_m\n1,2,3\n");
        assert_eq!(e.line, 2);
        assert!(e.to_string().contains("3 cells"), "{e}");
        let e = err("x_m,x_m,y_m\n1,2,3\n");
        assert_eq!((e.line, e.column.as_str()), (1, "x_m"));
        let e = err("x_m,y_m\n,2\n");
        assert_eq!((e.line, e.column.as_str()), (2, "x_m"));
    }

    #[test]
    fn too_big_is_refused_before_parsing() {
        let big = vec![b'1'; MAX_PLANT_MAP_BYTES + 1];
        let e = PlantMap::from_csv(&big).unwrap_err();
        assert_eq!(e.line, 0);
        assert!(e.to_string().contains("bytes"), "{e}");
    }

    proptest! {
        #[test]
        fn any_bytes_give_a_map_or_an_error(bytes in proptest::collection::vec(any::<u8>(), 0..400)) {
            let _ = PlantMap::from_csv(&bytes);
        }

        #[test]
        fn csv_like_text_gives_a_map_or_an_error(
            header in proptest::sample::subsequence(
                vec!["x_m", "y_m", "kind", "row", "height_m", "stem_diameter_m", "canopy_radius_m", "junk"], 0..8),
            cells in proptest::collection::vec("[-0-9.eNa,a-z]{0,8}", 0..40),
        ) {
            let mut text = header.join(",");
            text.push('\n');
            for (k, c) in cells.iter().enumerate() {
                text.push_str(c);
                text.push(if k % 3 == 2 { '\n' } else { ',' });
            }
            match PlantMap::from_csv(text.as_bytes()) {
                Ok(m) => {
                    for p in &m.plants {
                        prop_assert!(p.x.is_finite() && p.y.is_finite());
                        prop_assert!(p.x.abs() <= MAX_COORDINATE_M);
                    }
                }
                Err(e) => prop_assert!(!e.to_string().is_empty()),
            }
        }

        #[test]
        fn written_plants_read_back(points in proptest::collection::vec((-100i32..100, -100i32..100), 0..50)) {
            let mut unique = points.clone();
            unique.sort();
            unique.dedup();
            let mut text = String::from("x_m,y_m\n");
            for (x, y) in &unique {
                text.push_str(&format!("{},{}\n", *x as f32 * 0.1, *y as f32 * 0.1));
            }
            let m = PlantMap::from_csv(text.as_bytes()).unwrap();
            prop_assert_eq!(m.plants.len(), unique.len());
        }
    }
}
