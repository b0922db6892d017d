//! Lane acquisition: the cost of one scan's search for the lane, and each
//! pipeline's scans-to-lock over 16 leafy poses of the acquisition box
//! (within ±15° of the rows and ±40 % of the half-lane off centre, lanes
//! 0.8–1.2 × the nominal 0.75 m, 20 still scans each). The distribution of
//! scans-to-lock is printed once before the timings.
//!
//! `cargo bench -p rowfollow-benches --bench acquire`

use std::hint::black_box;

use criterion::{criterion_group, criterion_main, Criterion};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use row_core::acquire::LaneSearch;
use row_core::{BeamGeometry, Instant, PipelineName, Scan};
use row_sim::acquisition::{estimates, scans_to_lock};
use row_sim::leaf_scans::{still_scans, Geometry, StillPose};

const NOMINAL: f32 = 0.75;

fn poses(count: usize) -> Vec<Geometry> {
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    (0..count)
        .map(|_| {
            let lane_width = NOMINAL * rng.random_range(0.8..=1.2f32);
            let pose = StillPose {
                lane_width,
                offset: 0.5 * lane_width * rng.random_range(-0.4..=0.4f32),
                heading: rng.random_range(-15.0..=15.0f32).to_radians(),
                leaves: true,
                field_seed: rng.random(),
                lidar_seed: rng.random(),
            };
            still_scans(&pose, 20)
        })
        .collect()
}

fn bench(c: &mut Criterion) {
    let geometries = poses(16);
    for &p in PipelineName::ALL {
        let locks: Vec<String> = geometries
            .iter()
            .map(|g| {
                scans_to_lock(&estimates(p, NOMINAL, g), g).map_or("-".into(), |k| k.to_string())
            })
            .collect();
        println!("{p} scans-to-lock: {}", locks.join(" "));
    }
    let search = LaneSearch {
        nominal_width: NOMINAL,
        heading_range: 20f32.to_radians(),
    };
    let scan = Scan::new(
        geometries[0].scans[0],
        Instant::from_micros(0),
        BeamGeometry::UST10LX,
    );
    c.bench_function("acquire/search_one_scan", |b| {
        b.iter(|| search.find(black_box(&scan)))
    });
    for &p in PipelineName::ALL {
        c.bench_function(&format!("acquire/{p}_16_poses_20_scans"), |b| {
            b.iter(|| {
                geometries
                    .iter()
                    .map(|g| scans_to_lock(&estimates(p, NOMINAL, black_box(g)), g).unwrap_or(0))
                    .sum::<usize>()
            })
        });
    }
}

criterion_group!(benches, bench);
criterion_main!(benches);
