//! Loading a plant map: a field file naming a CSV of 1,000 crop plants (ten
//! rows of 100 plants 0.15 m apart, 0.75 m between rows, a slight curve),
//! read, parsed, its rows found and its layout built, as `sim --field` and
//! `trial --field` do once per file.
//!
//! `cargo bench -p rowfollow-benches --bench plant_map`

use std::hint::black_box;

use criterion::{criterion_group, criterion_main, Criterion};
use row_sim::{FieldSpec, PlantMap};

fn csv(rows: usize, per_row: usize) -> String {
    let mut out = String::from("x_m,y_m,kind\n");
    for r in 0..rows {
        for k in 0..per_row {
            let x = k as f32 * 0.15;
            // A bend of 2 cm per metre squared, and a little jitter.
            let y = 0.75 * r as f32 + 0.02 * x * x / 10.0 + 0.01 * ((k * 7 + r) % 3) as f32;
            out.push_str(&format!("{x:.3},{y:.3},crop\n"));
        }
    }
    out
}

fn bench(c: &mut Criterion) {
    let text = csv(10, 100);
    let dir = std::env::temp_dir().join(format!("rowfollow-bench-map-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("a temporary directory");
    std::fs::write(dir.join("map.csv"), &text).expect("the map is written");
    std::fs::write(dir.join("field.toml"), "plants = \"map.csv\"\n")
        .expect("the field file is written");
    let field = dir.join("field.toml");
    let spec = FieldSpec::load(&field).expect("the map loads");
    assert_eq!(spec.rows, 10);
    c.bench_function("plant_map/parse_1000", |b| {
        b.iter(|| PlantMap::from_csv(black_box(text.as_bytes())).expect("parses"))
    });
    c.bench_function("plant_map/load_1000", |b| {
        b.iter(|| FieldSpec::load(black_box(&field)).expect("loads"))
    });
    let _ = std::fs::remove_dir_all(&dir);
}

criterion_group!(benches, bench);
criterion_main!(benches);
