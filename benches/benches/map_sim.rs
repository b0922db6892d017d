//! The simulator on a plant map against the same field generated: a
//! generated field of three 15 m lanes is driven whole, then the same
//! plants, given as a plant map (the stalks with their rows), are driven
//! again. Both runs are printed with their simulated seconds first, so the
//! cost per simulated second of each follows from the two times.
//!
//! `cargo bench -p rowfollow-benches --bench map_sim`

use std::hint::black_box;
use std::sync::Arc;

use criterion::{criterion_group, criterion_main, Criterion};
use row_sim::map_field::{MapField, MapHandle};
use row_sim::{run_on, Field, FieldSpec, PipelineName, Plant, PlantKind, PlantMap, RunOptions};

fn generated() -> FieldSpec {
    FieldSpec {
        name: "bench-lanes".into(),
        length: 15.0,
        lanes: 3,
        headland: 3.0,
        leaves_per_plant: 0.0,
        ..FieldSpec::default()
    }
}

/// The generated field's stalks as a plant map, built into a spec.
fn as_map(field: &Field) -> FieldSpec {
    let plants = field
        .stalks
        .iter()
        .enumerate()
        .filter(|(_, s)| s.row != 0)
        .map(|(i, s)| Plant {
            x: s.base.x,
            y: s.base.y,
            kind: PlantKind::Crop,
            stem_diameter: Some(2.0 * s.base.r),
            canopy_radius: None,
            height: None,
            row: Some(i64::from(s.row)),
            line: i as u64 + 2,
        })
        .collect();
    let mut spec = FieldSpec {
        name: "bench-lanes".into(),
        headland: 3.0,
        leaves_per_plant: 0.0,
        ..FieldSpec::default()
    };
    let built = MapField::build(&PlantMap { plants }, &spec).expect("the map builds");
    built.set_spec(&mut spec);
    spec.map = Some(MapHandle(Arc::new(built)));
    spec
}

fn bench(c: &mut Criterion) {
    let options = RunOptions::new(PipelineName::Robust, 1);
    let field = Field::generate(&generated(), 1);
    let map_spec = as_map(&field);
    let map_field = Field::generate(&map_spec, 1);
    for (name, f) in [("generated", &field), ("map", &map_field)] {
        let r = run_on(f, &options).expect("the run");
        eprintln!(
            "map_sim/{name}: {:.1} simulated s, {} lanes completed, {} stalks",
            r.sim_seconds,
            r.lanes_completed,
            f.stalks.len()
        );
    }
    let mut group = c.benchmark_group("map_sim");
    group.sample_size(10);
    group.bench_function("generated_3x15m", |b| {
        b.iter(|| run_on(black_box(&field), &options).expect("runs"))
    });
    group.bench_function("map_3x15m", |b| {
        b.iter(|| run_on(black_box(&map_field), &options).expect("runs"))
    });
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
