//! Golden results of a small deterministic suite: shortened versions of five
//! paper scenarios (lane B with its first gaps, the sparse border lane D,
//! cluttered lane F, the production field with its curve moved near the
//! start, ES 1 with its plot alleys) and lane B again at 5 Hz, × seeds 0 and
//! 1 × pipelines `pl` and `pl-ekf`.
//!
//! The results, in the structure `row-follow trial --json` writes, are kept in
//! `tests/golden/suite.json` and must come out the same: any change to the
//! row finder, the filter, guidance, control, the simulator or the scoring
//! that moves a single number shows up here, with the fields that moved.
//! When a change is meant to move them, regenerate the file deliberately:
//!
//! ```text
//! cargo test -p row-sim --test golden_suite -- --ignored write_the_golden_results
//! ```
//!
//! (or `scripts/regenerate-fixtures.sh golden`), and commit it with the change.
//!
//! Whether regenerating or not, the suite must also show the filter's benefit,
//! which the reference paper reports in all of these fields: summed over the
//! suite, and in the production field and in ES 1 alone, `pl-ekf` needs no
//! more interventions than `pl` and drives at least as far per intervention.
//!
//! The 24 runs take a few seconds with the workspace's test profile
//! (`opt-level = 1`); unoptimised they take over a minute.

use std::path::PathBuf;

use row_sim::{
    format_table, jobs, run_trial, suite, summarize, FieldSpec, PipelineName, RunResult,
};
use serde_json::Value;

/// Set to `1` to rewrite the golden file instead of comparing with it.
const REGENERATE: &str =
    "`cargo test -p row-sim --test golden_suite -- --ignored write_the_golden_results`";
const SEEDS: u64 = 2;

fn golden_path() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/golden/suite.json")
}

/// The shortened scenarios. Names stay the paper suite's, so that the table
/// groups them as `trial` does.
fn small_suite() -> Vec<FieldSpec> {
    let mut lane_b = suite::lane_b();
    lane_b.length = 50.0;
    lane_b.gaps.retain(|g| g.at + g.length < 50.0); // gaps at 14, 29.5 and 45 m
    let mut sparse_d = suite::sparse_d();
    sparse_d.length = 40.0;
    let mut cluttered_f = suite::cluttered_f();
    cluttered_f.length = 40.0;
    let mut production = suite::production();
    production.length = 45.0;
    // The curve (20 m, 8 m, 20 m radius) moved from 140 m to 20 m.
    for curve in &mut production.curves {
        curve.at -= 120.0;
    }
    let mut es1 = suite::es1();
    es1.length = 40.0; // seven 5 m plots with 0.5 m alleys
                       // Lane B again with the LiDAR at 5 Hz, where the unfiltered heading
                       // suffers most from the slow updates.
    let mut lane_b_5hz = lane_b.clone();
    lane_b_5hz.lidar.rate = 5.0;
    vec![lane_b, sparse_d, cluttered_f, production, es1, lane_b_5hz]
}

fn run_small_suite() -> Vec<RunResult> {
    let js = jobs(
        &small_suite(),
        &[PipelineName::Pl, PipelineName::PlEkf],
        SEEDS,
    );
    run_trial(&js, 0, |_| {})
        .into_iter()
        .map(|r| r.expect("every small-suite run is valid"))
        .collect()
}

/// Differences between `expected` and `actual`, one line each, by JSON path.
/// Integers, strings, booleans and nulls must be equal; floats may differ by
/// a relative 1e-9 (printing and parsing round-trips exactly, so this only
/// absorbs nothing-changed noise).
fn diff(path: &str, expected: &Value, actual: &Value, out: &mut Vec<String>) {
    match (expected, actual) {
        (Value::Object(e), Value::Object(a)) => {
            for (k, ev) in e {
                match a.get(k) {
                    Some(av) => diff(&format!("{path}.{k}"), ev, av, out),
                    None => out.push(format!("{path}.{k}: missing (expected {ev})")),
                }
            }
            for k in a.keys().filter(|k| !e.contains_key(*k)) {
                out.push(format!("{path}.{k}: unexpected (got {})", a[k]));
            }
        }
        (Value::Array(e), Value::Array(a)) => {
            if e.len() != a.len() {
                out.push(format!("{path}: {} entries, expected {}", a.len(), e.len()));
            }
            for (k, (ev, av)) in e.iter().zip(a).enumerate() {
                diff(&format!("{path}[{k}]"), ev, av, out);
            }
        }
        (Value::Number(e), Value::Number(a)) => {
            let same = match (e.as_i64(), a.as_i64(), e.as_f64(), a.as_f64()) {
                (Some(x), Some(y), _, _) => x == y,
                (_, _, Some(x), Some(y)) => (x - y).abs() <= 1e-9 * x.abs().max(y.abs()).max(1.0),
                _ => false,
            };
            if !same {
                out.push(format!("{path}: {a}, expected {e}"));
            }
        }
        (e, a) if e == a => {}
        (e, a) => out.push(format!("{path}: {a}, expected {e}")),
    }
}

/// A readable label for result `k`, for the difference lines.
fn label(results: &Value, k: usize) -> String {
    let r = &results["results"][k];
    format!(
        "{} {} Hz {} seed {}",
        r["scenario"].as_str().unwrap_or("?"),
        r["rate_hz"],
        r["pipeline"].as_str().unwrap_or("?"),
        r["seed"]
    )
}

#[derive(Debug, Default)]
struct Aggregate {
    distance_m: f64,
    interventions: u32,
}

impl Aggregate {
    /// Metres per intervention; infinite without interventions.
    fn per_intervention(&self) -> f64 {
        if self.interventions == 0 {
            f64::INFINITY
        } else {
            self.distance_m / f64::from(self.interventions)
        }
    }
}

/// Sums of the runs of `pipeline` on `scenarios`.
fn aggregate(results: &[RunResult], scenarios: &[&str], pipeline: &str) -> Aggregate {
    results
        .iter()
        .filter(|r| r.pipeline == pipeline && scenarios.contains(&r.scenario.as_str()))
        .fold(Aggregate::default(), |mut a, r| {
            a.distance_m += r.distance_m;
            a.interventions += r.interventions.total;
            a
        })
}

#[test]
fn small_suite_matches_the_golden_results() {
    golden_suite(false);
}

/// Rewrites the golden file from the code as it is (run deliberately, with
/// `--ignored`, when a change is meant to move the results).
#[test]
#[ignore = "writes tests/golden/suite.json"]
fn write_the_golden_results() {
    golden_suite(true);
}

/// Runs the suite, checks the filter's benefit, then compares the results
/// with the golden file, or writes them into it.
fn golden_suite(write: bool) {
    let clock = std::time::Instant::now();
    let results = run_small_suite();
    println!(
        "{} runs in {:.1} s\n{}",
        results.len(),
        clock.elapsed().as_secs_f64(),
        format_table(&summarize(&results))
    );
    let actual = serde_json::json!({ "results": results });

    // The filter's benefit, checked before anything is written: over the
    // whole suite, in the production field and in ES 1. The research-farm
    // lanes are printed too, but a sample of this size holds a few interventions
    // per pipeline there, too few to rank the pipelines on their own.
    let all: &[&str] = &["lane-b", "sparse-d", "cluttered-f", "production", "es1"];
    let groups: [(&str, &[&str], bool); 4] = [
        ("whole suite", all, true),
        ("production", &["production"], true),
        ("es1", &["es1"], true),
        (
            "research farm",
            &["lane-b", "sparse-d", "cluttered-f"],
            false,
        ),
    ];
    for (group, scenarios, checked) in groups {
        let pl = aggregate(&results, scenarios, "pl");
        let ekf = aggregate(&results, scenarios, "pl-ekf");
        println!(
            "{group}: pl {:.1} m / {} interventions = {:.1} m; pl-ekf {:.1} m / {} = {:.1} m",
            pl.distance_m,
            pl.interventions,
            pl.per_intervention(),
            ekf.distance_m,
            ekf.interventions,
            ekf.per_intervention()
        );
        if !checked {
            continue;
        }
        assert!(
            ekf.interventions <= pl.interventions,
            "{group}: pl-ekf needed more interventions than pl: {ekf:?} vs {pl:?}"
        );
        assert!(
            ekf.per_intervention() >= pl.per_intervention(),
            "{group}: pl-ekf drove less far per intervention than pl: {ekf:?} vs {pl:?}"
        );
    }
    assert!(
        aggregate(&results, all, "pl").interventions >= 5,
        "the small suite must be hard enough for pl to need help, or it guards nothing"
    );

    let path = golden_path();
    if write {
        let text = serde_json::to_string_pretty(&actual).unwrap() + "\n";
        std::fs::create_dir_all(path.parent().unwrap()).unwrap();
        std::fs::write(&path, text).unwrap();
        println!("wrote {}", path.display());
        return;
    }
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| {
        panic!(
            "cannot read {}: {e}; create it with {REGENERATE}",
            path.display()
        )
    });
    let expected: Value = serde_json::from_str(&text).expect("the golden file is JSON");
    let mut lines = Vec::new();
    diff("", &expected, &actual, &mut lines);
    if !lines.is_empty() {
        let runs = expected["results"].as_array().map_or(0, Vec::len);
        let mut changed: Vec<String> = (0..runs)
            .filter(|&k| {
                let prefix = format!(".results[{k}].");
                lines.iter().any(|l| l.starts_with(&prefix))
            })
            .map(|k| label(&expected, k))
            .collect();
        changed.dedup();
        panic!(
            "the small suite no longer gives the golden results ({} differences; runs changed: {}):\n{}\n\
             if the change is intended, regenerate with {REGENERATE} and commit {}",
            lines.len(),
            changed.join(", "),
            lines.iter().take(40).cloned().collect::<Vec<_>>().join("\n"),
            path.display()
        );
    }
}
