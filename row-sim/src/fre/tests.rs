use super::*;

/// Plants of `row`, in order along it.
fn row_plants(field: &FreField, row: i64) -> Vec<(f32, f32)> {
    field
        .map
        .plants
        .iter()
        .filter(|p| p.row == Some(row))
        .map(|p| (p.x, p.y))
        .collect()
}

fn polyline_length(line: &[(f32, f32)]) -> f32 {
    line.windows(2)
        .map(|w| (w[1].0 - w[0].0).hypot(w[1].1 - w[0].1))
        .sum()
}

/// Largest distance between neighbouring plants of a row.
fn widest_step(plants: &[(f32, f32)]) -> f32 {
    plants
        .windows(2)
        .map(|w| (w[1].0 - w[0].0).hypot(w[1].1 - w[0].1))
        .fold(0.0, f32::max)
}

#[test]
fn names_round_trip_and_specs_are_valid() {
    for task in FreTask::ALL {
        assert_eq!(FreTask::from_name(task.name()), Some(task));
        let spec = task.spec();
        assert_eq!(spec.validate(), Ok(()), "{}", task.name());
        assert_eq!(spec.lidar.height, LIDAR_HEIGHT_M);
        assert_eq!(spec.headland, HEADLAND_M);
    }
    assert_eq!(FreTask::from_name("fre-2020"), None);
    assert_eq!(fre_suite().len(), 4);
}

#[test]
fn a_seed_draws_one_field() {
    for task in FreTask::ALL {
        let a = task.generate(7);
        assert_eq!(a, task.generate(7), "{}", task.name());
        assert_ne!(a.map, task.generate(8).map, "{}", task.name());
        assert!((ROW_LENGTH_M[0]..ROW_LENGTH_M[1]).contains(&a.row_length));
    }
}

#[test]
fn rows_are_three_quarters_of_a_metre_apart() {
    for task in [FreTask::Task2021Two, FreTask::Navigation2022] {
        for seed in 0..5 {
            let f = task.generate(seed);
            for k in 0..task.rows() as i64 - 1 {
                let (a, b) = (row_plants(&f, k), row_plants(&f, k + 1));
                // Across the rows at the first plants (straight there).
                let dy = b[0].1 - a[0].1;
                assert!(
                    (dy - ROW_WIDTH_M).abs() < 0.05,
                    "{} seed {seed} row {k}: {dy}",
                    task.name()
                );
            }
        }
    }
}

#[test]
fn task1_arcs_are_4_to_5_m_inside_and_rows_differ_in_length() {
    let rows = FreTask::Task2021One.rows();
    let width = ROW_WIDTH_M * (rows as f32 - 1.0);
    let mut arcs = 0;
    for seed in 0..20 {
        let mut rng = stream(seed, "arcs", 1);
        let pieces = arc_pieces(&mut rng, rows, 12.0);
        let mut heading = 0.0f32;
        for p in &pieces {
            if let Piece::Arc { radius, angle } = *p {
                arcs += 1;
                let inner = radius.abs().min((radius - width).abs());
                assert!(
                    (3.999..=5.0).contains(&inner),
                    "seed {seed}: inner radius {inner}"
                );
                assert!(angle.abs() <= ARC_ANGLE_RAD[1]);
                heading += angle;
                assert!(
                    heading.abs() <= CURVE_BUDGET_RAD + 1e-4,
                    "seed {seed}: {heading}"
                );
            }
        }
        // Concentric rows: every row keeps 0.75 m to its neighbour.
        let first = offset_path(&pieces, 0.0);
        let second = offset_path(&pieces, ROW_WIDTH_M);
        for &(x, y) in first.iter().step_by(25) {
            let d = second
                .iter()
                .map(|q| (q.0 - x).hypot(q.1 - y))
                .fold(f32::MAX, f32::min);
            assert!((d - ROW_WIDTH_M).abs() < 0.01, "seed {seed}: {d}");
        }
    }
    assert!(arcs >= 20, "{arcs}");
    // Fields that turn have rows of different lengths.
    let spread = (0..10)
        .map(|seed| {
            let f = FreTask::Task2021One.generate(seed);
            let lengths: Vec<f32> = (0..rows as i64)
                .map(|k| polyline_length(&row_plants(&f, k)))
                .collect();
            lengths.iter().fold(f32::MIN, |a, &b| a.max(b))
                - lengths.iter().fold(f32::MAX, |a, &b| a.min(b))
        })
        .fold(0.0, f32::max);
    assert!(spread > 1.0, "{spread}");
}

#[test]
fn holes_keep_to_the_task() {
    let step = PLANT_SPACING_M[1] + 2.0 * PLACEMENT_ERROR_M;
    let mut longest_2021 = 0.0f32;
    for seed in 0..10 {
        let f = FreTask::Task2021Two.generate(seed);
        for k in 0..11 {
            longest_2021 = longest_2021.max(widest_step(&row_plants(&f, k)));
        }
        // Task 1 has no holes.
        let t1 = FreTask::Task2021One.generate(seed);
        for k in 0..11 {
            assert!(widest_step(&row_plants(&t1, k)) < step + 0.01);
        }
        // 2022: holes in the first rows, none in the last four.
        let n = FreTask::Navigation2022.generate(seed);
        for k in 8..12 {
            assert!(
                widest_step(&row_plants(&n, k)) < step + 0.01,
                "seed {seed} row {k}"
            );
        }
    }
    // A hole of six plants spans at most 1.2 m (seven steps at most).
    assert!(longest_2021 > 2.0 * PLANT_SPACING_M[1], "{longest_2021}");
    assert!(longest_2021 <= MAX_HOLE_2021_M + step, "{longest_2021}");
    let longest_2022 = (0..10)
        .map(|seed| widest_step(&row_plants(&FreTask::Navigation2022.generate(seed), 0)))
        .fold(0.0, f32::max);
    assert!(longest_2022 > 1.2, "{longest_2022}");
    assert!(longest_2022 <= 11.0 * step, "{longest_2022}");
}

#[test]
fn task3_has_weeds_and_cans() {
    let f = FreTask::Task2021Three.generate(1);
    let count = |k: PlantKind| f.map.plants.iter().filter(|p| p.kind == k).count();
    assert_eq!(count(PlantKind::Weed), TASK3_OBJECTS);
    assert_eq!(count(PlantKind::Obstacle), TASK3_OBJECTS);
    assert_eq!(
        FreTask::Task2021Two
            .generate(1)
            .map
            .plants
            .iter()
            .filter(|p| p.kind != PlantKind::Crop)
            .count(),
        0
    );
}

#[test]
fn patterns_stay_in_the_field_and_skip() {
    let mut skips = 0;
    for seed in 0..20 {
        let f = FreTask::Task2021Two.generate(seed);
        assert!(!f.pattern.is_empty());
        skips += f.pattern.iter().filter(|t| !t.starts_with('1')).count();
        assert!(FreTask::Task2021One.generate(seed).pattern.is_empty());
    }
    assert!(skips > 0);
}

#[test]
fn every_seed_builds_a_field_of_its_rows() {
    for task in FreTask::ALL {
        for seed in 0..12 {
            let spec = task.spec();
            let drawn = spec
                .for_seed(seed)
                .unwrap_or_else(|e| panic!("{} {seed}: {e}", task.name()));
            assert_eq!(drawn.rows as usize, task.rows(), "{} {seed}", task.name());
            assert_eq!(drawn.lanes as usize, task.rows() - 1);
            assert!(
                (drawn.lane_width - ROW_WIDTH_M).abs() < 0.03,
                "{}",
                drawn.lane_width
            );
            assert_eq!(drawn.lane_range(), (0, task.rows() as i32 - 2));
            assert_eq!(drawn.validate(), Ok(()));
            // The field of the drawn spec is the seed's.
            let field = crate::Field::generate(&spec, seed);
            assert_eq!(field.spec.lanes as usize, task.rows() - 1);
        }
    }
}
