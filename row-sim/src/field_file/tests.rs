//! Field files: defaults, every class of mistake, quoting and the budget.

use super::wording::excerpt;

use super::*;

/// A message with its quoted values cut as field-file errors cut them.
fn shortened(message: &str) -> String {
    row_core::text::shorten_quoted(message, QUOTE_LIMIT).to_string()
}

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
    assert_eq!(err("border = 3").problem, "must be a string");
    assert_eq!(
        err("[[gap]]\nside = \"middle\"").problem,
        "must be one of both, left, right, not \"middle\""
    );
    assert_eq!(
        err("stalk_diameter = [0.02]").problem,
        "must be a range of two numbers `[min, max]`, not an array of 1"
    );
    assert_eq!(
        err("rows = 4.5").problem,
        "must be an integer, not a number"
    );
    assert_eq!(
        err("[robot]\nx = 1").to_string(),
        "key `robot.x` is not a known key (known here: speed)"
    );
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
        (
            "[gaps_every]\nsection = 5\ngap = 0.5\nend_leaves = -1",
            "gaps_every.end_leaves",
        ),
        (
            "[gaps_every]\nsection = 5\ngap = 0.5\nalley_weeds_per_m2 = 500",
            "gaps_every.alley_weeds_per_m2",
        ),
        ("[ground]\nsoft_spots_per_100m = -1", "ground.soft_spots_per_100m"),
        ("[ground]\nsoft_spot_length = [0, 0.5]", "ground.soft_spot_length"),
        ("[ground]\nsoft_spot_length = [1, 20]", "ground.soft_spot_length"),
        ("[ground]\nsoft_spot_grip = [0.5, 0.2]", "ground.soft_spot_grip"),
        ("[ground]\nsoft_spot_grip = [0, 1.5]", "ground.soft_spot_grip"),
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
        // Short: the quoted excerpt and, for an unknown key, the list of
        // the keys known there (about 400 characters at the top level).
        let m = err(&text).to_string();
        assert!(m.len() < 600, "{} characters: {}", m.len(), &m[..600]);
    }
    let e = err(&format!("border = \"{long}\""));
    assert!(
        e.to_string().contains(&format!("\"{}…\"", "x".repeat(40))),
        "{e}"
    );
    assert_eq!(excerpt("short"), "short");
    assert_eq!(excerpt(&"é".repeat(41)), format!("{}…", "é".repeat(40)));
    assert_eq!(
        shortened(&format!("unknown `{long}`, expected \"ab\"")),
        format!("unknown `{}…`, expected \"ab\"", "x".repeat(40))
    );
    assert_eq!(shortened("no quotes"), "no quotes");
    assert_eq!(shortened("open `abc"), "open `abc");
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
        "more than the 1.0 GB a field may use",
    ] {
        assert!(m.contains(key), "{key} missing from: {m}");
    }
    // Steps of 0.01 m ± 0.03 m, none shorter than 0.01 m, average 0.0220 m.
    assert!(m.starts_with("is too big to simulate: about 61 M objects (2.9 M plants from length = 1000, rows = 64 and plant_spacing = 0.01; 58 M leaves"), "{m}");
    assert!(m.contains("would need about 14.2 GB to build"), "{m}");
    // Weeds alone can be too many too, and only their keys are named.
    let m = err("length = 100000\nlane_width = 3\nweeds_per_m2 = 200").to_string();
    assert!(m.contains("weeds_per_m2 = 200"), "{m}");
    assert!(!m.contains("leaves_per_plant"), "{m}");
    // Every built-in scenario is far inside it.
    for spec in crate::paper_suite() {
        assert!(
            spec.object_estimate().bytes() < 0.1 * MAX_FIELD_BYTES,
            "{}",
            spec.name
        );
    }
    // Just inside it is accepted.
    let ok = FieldSpec {
        length: 4000.0,
        rows: 24,
        plant_spacing: 0.01,
        leaves_per_plant: 0.0,
        ..FieldSpec::default()
    };
    let bytes = ok.object_estimate().bytes();
    assert!(
        bytes < MAX_FIELD_BYTES && bytes > 0.8 * MAX_FIELD_BYTES,
        "{bytes}"
    );
    assert_eq!(ok.validate(), Ok(()));
}

#[test]
fn the_estimate_follows_steps_lengthened_by_their_noise() {
    // Steps of 0.01 m with an sd of 0.03 m: most would be shorter than the
    // 0.01 m floor, so the mean step is about 0.022 m, not 0.01 m.
    let spec = FieldSpec {
        length: 20.0,
        plant_spacing: 0.01,
        leaves_per_plant: 20.0,
        ..FieldSpec::default()
    };
    let e = spec.object_estimate();
    let f = crate::Field::generate(&spec, 2);
    let made = f.stalks.len() as f64;
    assert!(
        (e.plants - made).abs() < 0.05 * made,
        "{} vs {made}",
        e.plants
    );
    let leaves = f.leaves.len() as f64;
    assert!(
        (e.leaves - leaves).abs() < 0.05 * leaves,
        "{} vs {leaves}",
        e.leaves
    );
}

#[test]
fn long_leaves_and_fallen_stalks_cost_more_than_short_ones() {
    let short = FieldSpec {
        leaves_per_plant: 10.0,
        leaf_length: [0.1, 0.1],
        ..FieldSpec::default()
    };
    let long = FieldSpec {
        leaf_length: [2.0, 2.0],
        ..short.clone()
    };
    let (a, b) = (short.object_estimate(), long.object_estimate());
    assert_eq!(a.total(), b.total());
    // 140 + 340 × 0.1 against 140 + 340 × 2 bytes a leaf.
    let leaf_bytes =
        |e: &ObjectEstimate| e.bytes() - e.plants * STALK_BYTES - e.grid_cells * GRID_CELL_BYTES;
    let ratio = leaf_bytes(&b) / leaf_bytes(&a);
    assert!((ratio - 820.0 / 174.0).abs() < 0.01, "{ratio}");
}

#[test]
fn range_errors_state_the_range_and_the_value() {
    for (text, key, expect) in [
        (
            "leaves_per_plant = 25",
            "leaves_per_plant",
            "must lie between 0 and 20, not 25",
        ),
        (
            "weeds_per_m2 = 300",
            "weeds_per_m2",
            "must lie between 0 and 200, not 300",
        ),
        (
            "length = 2e5",
            "length",
            "between 0 and 100000 m (100 km), not 200000",
        ),
        (
            "plant_spacing = 0.001",
            "plant_spacing",
            "at least 0.01 m, not 0.001",
        ),
        (
            "leaf_length = [0.1, 3.0]",
            "leaf_length",
            "within 0 to 2 m, not [0.1, 3]",
        ),
        (
            "lane_width_sd = 0.5",
            "lane_width_sd",
            "a quarter of lane_width (0.19 m), not 0.5",
        ),
        (
            "[lidar]\nmax_range = 50",
            "lidar.max_range",
            "between 0.02 m and 30 m, not 50",
        ),
        (
            "[lidar]\nrange_noise = 2",
            "lidar.range_noise",
            "between 0 and 1 m, not 2",
        ),
    ] {
        let e = err(text);
        assert_eq!(e.key, key, "{text}");
        assert!(e.problem.contains(expect), "{text}: {e}");
    }
}

#[test]
fn plant_maps_replace_the_generator_keys() {
    let dir = std::env::temp_dir().join(format!("row-sim-map-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let mut csv = String::from("x_m,y_m\n");
    for r in 0..3 {
        for k in 0..60 {
            csv.push_str(&format!("{},{}\n", k as f32 * 0.15, r as f32 * 0.8));
        }
    }
    std::fs::write(dir.join("m.csv"), csv).unwrap();
    let spec = FieldSpec::from_toml_str_in("plants = \"m.csv\"\nheadland = 2.0", &dir).unwrap();
    assert_eq!((spec.rows, spec.lanes), (3, 2));
    assert!((spec.lane_width - 0.8).abs() < 0.01, "{}", spec.lane_width);
    assert!((spec.length - 8.85).abs() < 0.05, "{}", spec.length);
    let e = FieldSpec::from_toml_str_in("plants = \"m.csv\"\nlength = 30.0", &dir).unwrap_err();
    assert_eq!(e.key, "length");
    let e =
        FieldSpec::from_toml_str_in("plants = \"m.csv\"\n[[curve]]\nat = 1.0", &dir).unwrap_err();
    assert_eq!(e.key, "curve");
    let e = FieldSpec::from_toml_str_in("plants = \"none.csv\"", &dir).unwrap_err();
    assert_eq!(e.key, "plants");
    std::fs::write(dir.join("bad.csv"), "x_m,y_m\n1,2\n3,inf\n").unwrap();
    let e = FieldSpec::from_toml_str_in("plants = \"bad.csv\"", &dir).unwrap_err();
    assert!(
        e.to_string().contains("bad.csv: line 3, column `y_m`"),
        "{e}"
    );
    let e = err("start = { x = 1.0, y = 0.0, heading = 0.0 }");
    assert_eq!(e.key, "start");
    // A pattern that leaves the map's two lanes.
    let e =
        FieldSpec::from_toml_str_in("plants = \"m.csv\"\npattern = [\"2L\"]", &dir).unwrap_err();
    assert_eq!(e.key, "pattern[0]");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_field_may_lie_right_of_its_first_lane() {
    let text = "lanes = 3\npattern = [\"1R\", \"1L\"]";
    assert_eq!(err(text).key, "pattern[0]");
    let spec = FieldSpec::from_toml_str(&format!("{text}\nlanes_side = \"right\"")).unwrap();
    assert_eq!(spec.lane_range(), (-2, 0));
    // A serpentine turns toward the field first.
    let spec = FieldSpec::from_toml_str("lanes = 3\nlanes_side = \"right\"").unwrap();
    let p = spec.turn_pattern().unwrap();
    assert_eq!(p.turn_after(0, 3).unwrap().side, row_core::TurnSide::Right);
    assert_eq!(err("lanes_side = \"up\"").key, "lanes_side");
}
