//! Scans of a standing robot between two straight rows, with their truth: the
//! input of the leaf benchmark for `row-follow estimate`.
//!
//! Each *geometry* is a short straight lane of its own (row spacing drawn from
//! 0.6–0.9 m, research-lane stalks: 0.10 m apart with 3 cm spacing scatter,
//! 2 cm lateral placement scatter, 18–30 mm thick, 3 % missing, neighbour
//! rows on both sides) and a LiDAR pose in it (lateral offset within ±0.1 m
//! of the lane centre, heading within ±5° of the rows). The robot stands
//! still while [`SCANS_PER_GEOMETRY`] scans are taken 25 ms apart, each with
//! new range noise and dropouts (13 mm, 1 %).
//!
//! With leaves, plants carry on average one leaf crossing the scan plane in
//! [`LEAF_PLANTS`] (a Poisson number per plant, as the field generator draws
//! them), 0.10–0.45 m long, pointing into the lane or away from it at any
//! angle from 10° to 170° to the row. The clean variant of a geometry is the
//! same field with its leaves taken away, seen with the same LiDAR stream.
//!
//! Truth is the simulator's: perpendicular distances from the LiDAR to the
//! two planting lines and the heading relative to them. A stalk's near face is
//! about one radius (9–15 mm) nearer than its planting line.
//!
//! Everything is deterministic in the seed.

use std::io::Write;
use std::path::Path;

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use row_core::{Instant, UST10LX_BEAMS};

use crate::field::Field;
use crate::field_file::FieldSpec;
use crate::lidar::{SensorPose, SimLidar};
use crate::scoring::Truth;

/// Scans taken of each geometry.
pub const SCANS_PER_GEOMETRY: usize = 6;
/// One leaf crossing the scan plane per this many plants, on average.
pub const LEAF_PLANTS: f32 = 12.0;
/// Time between scans, microseconds (40 Hz).
pub const SCAN_PERIOD_US: u64 = 25_000;
/// Where along its lane the robot stands, metres (rows start 1 m behind
/// the lane start and run 3 m past its end).
const STAND_AT: f32 = 3.0;
/// Length of each geometry's lane, metres: the 2.2 m the finders look at,
/// and room to spare.
const LANE_LENGTH: f32 = 8.0;

/// Ranges of one scan, metres, no return as NaN.
pub type Ranges = [f32; UST10LX_BEAMS];

/// One geometry: where the robot stands, the truth there, and its scans.
#[derive(Clone, Debug)]
pub struct Geometry {
    /// Index in its set (from 0).
    pub index: usize,
    /// Nominal row spacing of the lane, metres.
    pub lane_width: f32,
    /// Lateral offset of the LiDAR from the lane centre, metres, left positive.
    pub offset: f32,
    /// Truth at the LiDAR: distances to the planting lines (metres) and the
    /// heading to the rows (radians, nose toward the left row positive).
    pub truth: Truth,
    /// Leaves crossing the scan plane in this geometry's field.
    pub leaves: usize,
    /// The scans, in order.
    pub scans: Vec<Ranges>,
}

/// The field of one geometry: a straight research-farm lane `lane_width`
/// metres wide, with one leaf per [`LEAF_PLANTS`] plants if `leaves`.
pub fn field_spec(lane_width: f32, leaves: bool) -> FieldSpec {
    FieldSpec {
        name: "leaf-scans".into(),
        length: LANE_LENGTH,
        lane_width,
        lane_width_sd: 0.0,
        rows: 4,
        plant_spacing: 0.10,
        plant_spacing_sd: 0.03,
        plant_jitter: 0.02,
        stalk_diameter: [0.018, 0.030],
        missing_prob: 0.03,
        leaves_per_plant: if leaves { 1.0 / LEAF_PLANTS } else { 0.0 },
        leaf_length: [0.10, 0.45],
        weeds_per_m2: 0.0,
        ground_hits_prob: 0.0,
        ..FieldSpec::default()
    }
}

/// `count` geometries drawn from `seed`, with leaves or clean. The same seed
/// gives the same lanes, poses and LiDAR noise either way; only the leaves
/// differ.
pub fn geometries(seed: u64, count: usize, leaves: bool) -> Vec<Geometry> {
    (0..count).map(|k| geometry(seed, k, leaves)).collect()
}

/// Geometry `index` of the set of `seed`.
pub fn geometry(seed: u64, index: usize, leaves: bool) -> Geometry {
    let mut rng = crate::field::stream(seed, "leaf-scans", index as u64);
    let lane_width = rng.random_range(0.6..0.9f32);
    let offset = rng.random_range(-0.1..0.1f32);
    let heading = rng.random_range(-5.0..5.0f32).to_radians();
    let field_seed: u64 = rng.random();
    let lidar_seed: u64 = rng.random();
    let pose = StillPose {
        lane_width,
        offset,
        heading,
        leaves,
        field_seed,
        lidar_seed,
    };
    let mut g = still_scans(&pose, SCANS_PER_GEOMETRY);
    g.index = index;
    g
}

/// A standing robot in a lane of its own: the lane, the pose in it and the
/// seeds of the field and of the LiDAR's noise.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StillPose {
    /// Row spacing of the lane, metres.
    pub lane_width: f32,
    /// Lateral offset of the LiDAR from the lane centre, metres, left positive.
    pub offset: f32,
    /// Heading to the rows, radians, nose toward the left row positive.
    pub heading: f32,
    /// Leaves cross the scan plane (one per [`LEAF_PLANTS`] plants), or none.
    pub leaves: bool,
    /// Seed of the field (stalks and leaves).
    pub field_seed: u64,
    /// Seed of the LiDAR's range noise and dropouts.
    pub lidar_seed: u64,
}

/// `count` scans, 25 ms apart, of a robot standing at `pose` (index 0): a
/// research-farm lane as [`geometry`] draws them, at any pose.
pub fn still_scans(pose: &StillPose, count: usize) -> Geometry {
    let spec = field_spec(pose.lane_width, true);
    let mut field = Field::generate(&spec, pose.field_seed);
    if !pose.leaves {
        field.leaves.clear();
        // Rebuilds the scan index without the leaves.
        field = field.with_fallen([]);
    }
    let centre = field.layout.centre(STAND_AT);
    let (x, y) = field.layout.point(STAND_AT, pose.offset);
    let sensor = SensorPose {
        x,
        y,
        yaw: centre.theta + pose.heading,
    };
    let truth = Truth::at(&field.layout, sensor, STAND_AT);
    let mut lidar = SimLidar::new(
        &spec.lidar,
        40.0,
        0.0,
        ChaCha8Rng::seed_from_u64(pose.lidar_seed),
    );
    let scans = (0..count as u64)
        .map(|k| {
            lidar.capture(
                field.scan_scene(),
                sensor,
                Instant::from_micros(k * SCAN_PERIOD_US),
            );
            *lidar.last_scan().raw()
        })
        .collect();
    Geometry {
        index: 0,
        lane_width: pose.lane_width,
        offset: pose.offset,
        truth,
        leaves: field.leaves.len(),
        scans,
    }
}

/// Writes `scans` in the format `row-follow estimate --scans` reads: one scan
/// per line, 1081 comma-separated ranges in metres (0.1 mm steps), an empty
/// field for no return.
pub fn write_scans(path: &Path, scans: &[Ranges]) -> std::io::Result<()> {
    let mut out = std::io::BufWriter::new(std::fs::File::create(path)?);
    for scan in scans {
        let mut line = String::with_capacity(8 * UST10LX_BEAMS);
        for (i, r) in scan.iter().enumerate() {
            if i > 0 {
                line.push(',');
            }
            if r.is_finite() {
                line.push_str(&format!("{r:.4}"));
            }
        }
        line.push('\n');
        out.write_all(line.as_bytes())?;
    }
    out.flush()
}

/// The truth file's header line.
pub const TRUTH_HEADER: &str = "file,lane_width,offset,d_left,d_right,heading_deg,leaves";

/// One line of the truth file for geometry `g` stored as `file`.
pub fn truth_line(g: &Geometry, file: &str) -> String {
    format!(
        "{file},{:.4},{:.4},{:.4},{:.4},{:.3},{}",
        g.lane_width,
        g.offset,
        g.truth.d_left,
        g.truth.d_right,
        g.truth.heading.to_degrees(),
        g.leaves
    )
}

/// The file name of geometry `index`.
pub fn file_name(index: usize) -> String {
    format!("geometry-{index:04}.csv")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_geometry_is_what_it_says() {
        let g = geometry(5, 3, true);
        assert_eq!(g.scans.len(), SCANS_PER_GEOMETRY);
        assert!((0.6..0.9).contains(&g.lane_width));
        // Straight rows: the truth is the nominal lane at the drawn pose.
        assert!((g.truth.d_left + g.truth.d_right - g.lane_width).abs() < 1e-4);
        assert!((g.truth.cte() - g.offset).abs() < 1e-4);
        assert!(g.truth.heading.abs() <= 5f32.to_radians());
        // New noise every scan, same field.
        let bits =
            |g: &Geometry| -> Vec<u32> { g.scans.iter().flatten().map(|r| r.to_bits()).collect() };
        assert!(g.scans[0]
            .iter()
            .zip(&g.scans[1])
            .any(|(a, b)| a.is_finite() && b.is_finite() && a != b));
        let clean = geometry(5, 3, false);
        assert_eq!(clean.leaves, 0);
        assert_eq!(clean.truth, g.truth);
        // About one leaf per twelve plants over 4 rows of 12 m at 0.1 m.
        let many: usize = (0..20).map(|k| geometry(5, k, true).leaves).sum();
        let per_geometry = many as f32 / 20.0;
        assert!((25.0..55.0).contains(&per_geometry), "{per_geometry}");
        // Deterministic.
        assert!(bits(&geometry(5, 3, true)) == bits(&g));
    }

    #[test]
    fn scan_files_read_back() {
        let dir = std::env::temp_dir().join(format!("leaf-scans-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let g = geometry(1, 0, true);
        let path = dir.join(file_name(0));
        write_scans(&path, &g.scans).unwrap();
        let text = std::fs::read_to_string(&path).unwrap();
        std::fs::remove_dir_all(&dir).unwrap();
        let lines: Vec<&str> = text.lines().collect();
        assert_eq!(lines.len(), SCANS_PER_GEOMETRY);
        for (line, scan) in lines.iter().zip(&g.scans) {
            let fields: Vec<&str> = line.split(',').collect();
            assert_eq!(fields.len(), UST10LX_BEAMS);
            for (f, r) in fields.iter().zip(scan) {
                if r.is_finite() {
                    assert!((f.parse::<f32>().unwrap() - r).abs() < 6e-5);
                } else {
                    assert!(f.is_empty());
                }
            }
        }
    }
}
