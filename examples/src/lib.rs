//! Shared helpers of the examples and benchmarks: fixed, seeded scans.

use row_core::{Instant, UST10LX_BEAMS};
use row_sim::field::stream;
use row_sim::lidar::SensorPose;
use row_sim::{Field, SimLidar};

/// One scan's ranges, metres.
pub type Ranges = [f32; UST10LX_BEAMS];

/// Kinds of simulated scans for benchmarks.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SceneKind {
    /// `lane-a`: straight continuous rows, few leaves.
    Straight,
    /// `cluttered-f`: grass, weeds and rough ground.
    Cluttered,
    /// `lane-b`, driving into its 2 m gap.
    Gap,
}

impl SceneKind {
    /// All kinds.
    pub const ALL: [SceneKind; 3] = [SceneKind::Straight, SceneKind::Cluttered, SceneKind::Gap];

    /// Short name.
    pub fn name(self) -> &'static str {
        match self {
            SceneKind::Straight => "straight",
            SceneKind::Cluttered => "cluttered",
            SceneKind::Gap => "gap",
        }
    }
}

/// `count` consecutive 40 Hz scans (seed 0) from a sensor carried down the lane
/// centre at 0.7 m/s, for `kind`. Deterministic.
pub fn simulated_scans(kind: SceneKind, count: usize) -> Vec<Ranges> {
    let name = match kind {
        SceneKind::Straight => "lane-a",
        SceneKind::Cluttered => "cluttered-f",
        SceneKind::Gap => "lane-b",
    };
    let Some(spec) = row_sim::scenario(name) else {
        return Vec::new();
    };
    let field = Field::generate(&spec, 0);
    let start = match kind {
        // 1.5 m before the longest gap: the row thins out, then disappears.
        SceneKind::Gap => field
            .layout
            .gaps()
            .iter()
            .max_by(|a, b| (a.end - a.start).total_cmp(&(b.end - b.start)))
            .map_or(50.0, |g| g.start - 1.5),
        _ => 50.0,
    };
    let mut lidar = SimLidar::new(
        &spec.lidar,
        40.0,
        spec.ground_hits_prob,
        stream(0, name, 0xbe7c),
    );
    (0..count)
        .map(|k| {
            let s = start + 0.0175 * k as f32;
            let c = field.layout.centre(s);
            lidar.capture(
                field.scan_scene(),
                SensorPose {
                    x: c.x,
                    y: c.y,
                    yaw: c.theta,
                },
                Instant::from_micros(25_000 * k as u64),
            );
            lidar.clear();
            *lidar.last_scan().raw()
        })
        .collect()
}
