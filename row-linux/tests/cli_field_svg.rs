//! `row-follow sim --svg` and `trial --svg` on a field of several lanes: the
//! whole-field picture as a user makes it.

mod support;
use support::{assert_success, row_follow, temp_file};

/// Three 12 m lanes with headland turns.
const FIELD: &str = r#"
name = "three-lanes"
length = 12.0
lanes = 3
headland = 3.0
leaves_per_plant = 0.05
"#;

/// The picture's parts a reader looks for.
fn check_field_picture(svg: &str) {
    assert!(svg.starts_with("<?xml") && svg.trim_end().ends_with("</svg>"));
    assert_eq!(
        svg.matches("<g").count(),
        svg.matches("</g>").count(),
        "groups closed"
    );
    assert!(svg.contains("three-lanes \u{b7} pl-ekf \u{b7} seed 3"));
    assert!(svg.contains("id=\"overview\""));
    for k in 0..3 {
        assert!(svg.contains(&format!(">lane {k}</text>")), "lane {k}");
    }
    // Rows of the three lanes and the outer neighbours.
    assert!(svg.matches("class=\"rowl\"").count() >= 4);
    // The path is drawn, and not empty.
    assert!(svg.contains("class=\"fpath\"/>"));
    assert!(!svg.contains("<path d=\"\" class=\"fpath\""));
    assert!(svg.contains("m along") && svg.contains("1 m across"));
}

#[test]
fn sim_draws_the_whole_field() {
    let (dir, field) = temp_file("three-lanes.toml", FIELD);
    let svg = dir.path().join("field.svg");
    let out = row_follow()
        .args(["sim", "--pipeline", "pl-ekf", "--seed", "3", "--field"])
        .arg(&field)
        .arg("--svg")
        .arg(&svg)
        .output()
        .unwrap();
    assert_success(&out);
    let text = std::fs::read_to_string(&svg).unwrap();
    check_field_picture(&text);
    // Not the single-lane picture.
    assert!(!text.contains("id=\"strip-1\""));
}

#[test]
fn trial_draws_the_first_seed_of_each_field() {
    let (dir, field) = temp_file("three-lanes.toml", FIELD);
    let pictures = dir.path().join("pictures");
    let out = row_follow()
        .args([
            "trial",
            "--pipelines",
            "pl-ekf",
            "--seeds",
            "2",
            "--seed-start",
            "3",
            "--threads",
            "1",
            "--field",
        ])
        .arg(&field)
        .arg("--svg")
        .arg(&pictures)
        .output()
        .unwrap();
    assert_success(&out);
    let names: Vec<String> = std::fs::read_dir(&pictures)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    assert_eq!(names, vec!["three-lanes-pl-ekf-seed3.svg".to_string()]);
    let text = std::fs::read_to_string(pictures.join(&names[0])).unwrap();
    check_field_picture(&text);
}
