//! `row-follow sim --svg` as a user runs it: a short lane with a gap.

use std::path::{Path, PathBuf};
use std::process::Output;

mod support;
use support::{assert_success, row_follow, write_file};

/// 20 m of lane with a 3.5 m gap, leaves, weeds, fallen and lodged stalks:
/// the unfiltered `pl` pipeline needs the operator here.
const FIELD: &str = r#"
name = "short-gap"
length = 20.0
leaves_per_plant = 0.3
weeds_per_m2 = 0.5
fallen_stalks_per_100m = 10.0
lodging_prob = 0.05

[[gap]]
at = 8.0
length = 3.5
side = "both"
"#;

fn field_file(dir: &Path) -> PathBuf {
    write_file(dir, "short-gap.toml", FIELD)
}

fn sim(field: &Path, svg: &Path) -> Output {
    row_follow()
        .args(["sim", "--pipeline", "pl", "--field"])
        .arg(field)
        .arg("--svg")
        .arg(svg)
        .output()
        .unwrap()
}

/// Checks that `svg` is well-formed enough: every element closed in order,
/// attributes quoted, nothing after the root. Returns the element count.
fn check_xmlish(svg: &str) -> usize {
    let body = svg
        .strip_prefix("<?xml version=\"1.0\" encoding=\"UTF-8\"?>")
        .expect("XML declaration");
    let mut stack: Vec<&str> = Vec::new();
    let mut elements = 0;
    let mut rest = body;
    let mut closed_root = false;
    while let Some(open) = rest.find('<') {
        let text = &rest[..open];
        assert!(!text.contains('>'), "stray '>' in text {text:?}");
        assert!(
            !closed_root || text.trim().is_empty(),
            "content after the root"
        );
        let close = rest[open..].find('>').expect("unclosed tag") + open;
        let tag = &rest[open + 1..close];
        assert!(!tag.contains('<'), "'<' inside tag {tag:?}");
        assert_eq!(
            tag.matches('"').count() % 2,
            0,
            "unbalanced quotes in {tag:?}"
        );
        if let Some(name) = tag.strip_prefix('/') {
            assert_eq!(stack.pop(), Some(name.trim()), "mismatched </{name}>");
            closed_root = stack.is_empty();
        } else {
            assert!(!closed_root, "second root element");
            let name = tag
                .trim_end_matches('/')
                .split_whitespace()
                .next()
                .unwrap_or("");
            assert!(
                !name.is_empty() && name.chars().all(|c| c.is_ascii_alphanumeric()),
                "bad element name in {tag:?}"
            );
            elements += 1;
            if !tag.ends_with('/') {
                stack.push(name);
            }
        }
        rest = &rest[close + 1..];
    }
    assert!(stack.is_empty(), "unclosed elements {stack:?}");
    assert!(closed_root, "no root element");
    for entity in rest.split('&').skip(1) {
        let name = entity.split(';').next().unwrap();
        assert!(
            ["amp", "lt", "gt", "quot", "apos"].contains(&name),
            "&{name};"
        );
    }
    elements
}

#[test]
fn draws_the_lane_the_path_the_interventions_and_the_series() {
    let dir = tempfile::tempdir().unwrap();
    let field = field_file(dir.path());
    let out_path = dir.path().join("run.svg");
    let out = sim(&field, &out_path);
    assert_success(&out);
    let stdout = String::from_utf8(out.stdout).unwrap();
    let interventions = stdout.matches("  intervention at ").count();
    assert!(
        interventions >= 1,
        "the field should defeat pl at least once (make the gap longer if the simulator improved):\n{stdout}"
    );

    let svg = std::fs::read_to_string(&out_path).unwrap();
    assert!(svg.len() < 1_000_000, "{} bytes for 20 m", svg.len());
    assert!(check_xmlish(&svg) > 50);
    assert!(svg.contains("<svg xmlns=\"http://www.w3.org/2000/svg\""));
    assert!(svg.contains("short-gap \u{b7} pl \u{b7} seed 0"));
    // One strip for 20 m: the top-down view and its parts, then the series.
    for id in [
        "header",
        "legend",
        "strip-1",
        "lane-1",
        "cte-1",
        "heading-1",
        "validity-1",
    ] {
        assert!(svg.contains(&format!("id=\"{id}\"")), "no #{id}");
    }
    assert!(!svg.contains("id=\"strip-2\""));
    for class in [
        "lane-view",
        "stalks",
        "leaves leaf",
        "clutter",
        "gaps",
        "lane-centre ctr",
        "true-path",
        "interventions",
        "series cte",
        "series heading",
    ] {
        assert!(svg.contains(&format!("class=\"{class}\"")), "no .{class}");
    }
    for series in ["truth", "measured", "estimate"] {
        // In the cte and the heading panels, and the true path in the view.
        let n = svg.matches(&format!("class=\"{series}\" d=\"M")).count();
        assert!(n >= 2, "{series}: {n}");
    }
    assert!(svg.contains("class=\"lod\""), "lodged stalks");
    assert!(svg.contains("class=\"fall\""), "fallen stalks");
    assert!(svg.contains("gap 3.5 m"));
    // Every intervention has its footprint and its numbered label.
    assert_eq!(svg.matches("class=\"foot\"").count(), interventions);
    assert!(svg.contains(">#1 "));
    // The same run draws the same picture.
    let again = dir.path().join("again.svg");
    assert!(sim(&field, &again).status.success());
    assert_eq!(std::fs::read_to_string(&again).unwrap(), svg);
}

#[test]
fn an_unwritable_svg_path_is_a_runtime_error_in_one_sentence() {
    let dir = tempfile::tempdir().unwrap();
    let field = field_file(dir.path());
    let bad = dir.path().join("no-such-dir").join("run.svg");
    let out = sim(&field, &bad);
    assert_eq!(out.status.code(), Some(1));
    let stderr = String::from_utf8(out.stderr).unwrap();
    assert_eq!(stderr.lines().count(), 1, "{stderr}");
    assert!(
        stderr.starts_with(&format!("row-follow: cannot write {}: ", bad.display())),
        "{stderr}"
    );
    assert!(!stderr.contains("panicked"));
    assert!(!bad.exists());
}
