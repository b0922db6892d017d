//! The leaf benchmark of `row-follow estimate`: a standing robot between two
//! straight rows, six scans of each geometry, with leaves crossing the scan
//! plane on about one plant in twelve (0.10–0.45 m long) and without them.
//! A geometry counts as recovered when the sixth estimate is within 3 cm of
//! the truth on both `d_left` and `d_right` (the planting lines, not the stalk
//! faces) and within 2° on the heading.
//!
//! The scans come from row-sim (`row_sim::leaf_scans`); each geometry is its
//! own file and its own run of the binary, because `estimate` carries its
//! estimate from one line to the next.
//!
//! The asserted set is seed 7001, which was never used while tuning the
//! robust finder (tuning used seeds 1–3, the hidden row's placement seeds
//! 1–6; 7001 was run after each). The floors asserted are the aims, 90 % with
//! leaves and 97 % clean; the finder reaches 92.5 % and 98.0 % on this set.
//! The rates printed
//! (`cargo test -p row-linux --test estimate_leaves -- --nocapture`) are the
//! same on every run and machine. Other seeds, in process and without the
//! binary: `cargo run --release -p row-sim --example follow_scans -- SEED
//! COUNT PIPELINE`.

use std::path::{Path, PathBuf};

use row_sim::leaf_scans::{file_name, geometries, write_scans, Geometry};

mod support;
use support::{assert_success, row_follow};

/// Seed of the asserted set (not a tuning seed).
const SEED: u64 = 7001;
/// Geometries in the asserted set.
const COUNT: usize = 200;
/// Least share of geometries `robust` must recover with leaves, percent.
const LEAVES_FLOOR: f64 = 90.0;
/// Least share clean, percent.
const CLEAN_FLOOR: f64 = 97.0;
const D_TOL_M: f64 = 0.03;
const HEADING_TOL_DEG: f64 = 2.0;

/// What the sixth estimate of one geometry got wrong.
#[derive(Clone, Copy, Debug)]
struct Errors {
    d_left: f64,
    d_right: f64,
    heading_deg: f64,
}

impl Errors {
    fn recovered(&self) -> bool {
        self.d_left.abs() <= D_TOL_M
            && self.d_right.abs() <= D_TOL_M
            && self.heading_deg.abs() <= HEADING_TOL_DEG
    }
}

/// The last line `row-follow estimate --pipeline P --scans FILE` prints.
fn last_estimate(pipeline: &str, file: &Path) -> serde_json::Value {
    let out = row_follow()
        .args(["estimate", "--pipeline", pipeline, "--scans"])
        .arg(file)
        .output()
        .unwrap();
    assert_success(&out);
    let text = String::from_utf8(out.stdout).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(lines.len(), row_sim::leaf_scans::SCANS_PER_GEOMETRY);
    serde_json::from_str(lines.last().unwrap()).unwrap()
}

fn errors(g: &Geometry, e: &serde_json::Value) -> Errors {
    let get = |k: &str| e[k].as_f64().unwrap();
    Errors {
        d_left: get("d_left") - f64::from(g.truth.d_left),
        d_right: get("d_right") - f64::from(g.truth.d_right),
        heading_deg: (get("heading") - f64::from(g.truth.heading)).to_degrees(),
    }
}

/// A directory of scan files, removed when dropped.
struct Files {
    dir: PathBuf,
    geometries: Vec<Geometry>,
}

impl Files {
    fn write(seed: u64, count: usize, leaves: bool) -> Files {
        let dir = std::env::temp_dir().join(format!(
            "rowfollow-leaves-{}-{seed}-{leaves}",
            std::process::id()
        ));
        std::fs::create_dir_all(&dir).unwrap();
        let geometries = geometries(seed, count, leaves);
        for g in &geometries {
            write_scans(&dir.join(file_name(g.index)), &g.scans).unwrap();
        }
        Files { dir, geometries }
    }

    /// Errors of every geometry under `pipeline`, two runs at a time.
    fn score(&self, pipeline: &str) -> Vec<Errors> {
        let half = self.geometries.len().div_ceil(2);
        std::thread::scope(|s| {
            let runs: Vec<_> = self
                .geometries
                .chunks(half.max(1))
                .map(|chunk| {
                    s.spawn(move || {
                        chunk
                            .iter()
                            .map(|g| {
                                let e = last_estimate(pipeline, &self.dir.join(file_name(g.index)));
                                errors(g, &e)
                            })
                            .collect::<Vec<_>>()
                    })
                })
                .collect();
            runs.into_iter().flat_map(|r| r.join().unwrap()).collect()
        })
    }
}

impl Drop for Files {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.dir);
    }
}

/// Percentage recovered, and a line describing the failures.
fn rate(errors: &[Errors]) -> (f64, String) {
    let ok = errors.iter().filter(|e| e.recovered()).count();
    let d = errors
        .iter()
        .filter(|e| e.d_left.abs() > D_TOL_M || e.d_right.abs() > D_TOL_M)
        .count();
    let h = errors
        .iter()
        .filter(|e| e.heading_deg.abs() > HEADING_TOL_DEG)
        .count();
    let pct = 100.0 * ok as f64 / errors.len().max(1) as f64;
    (
        pct,
        format!(
            "{pct:5.1} % ({ok} of {}; {d} off in distance, {h} in heading)",
            errors.len()
        ),
    )
}

/// The rates of `pipelines` on the set of `seed`, leaves and clean, printed.
fn bench(seed: u64, count: usize, pipelines: &[&str]) -> Vec<(String, bool, f64)> {
    let mut out = Vec::new();
    for leaves in [true, false] {
        let files = Files::write(seed, count, leaves);
        for &p in pipelines {
            let (pct, line) = rate(&files.score(p));
            let variant = if leaves { "leaves" } else { "clean " };
            println!("seed {seed} {variant} {p:7} {line}");
            out.push((p.to_string(), leaves, pct));
        }
    }
    out
}

#[test]
fn robust_recovers_the_rows_through_leaves() {
    let results = bench(SEED, COUNT, &["pl", "pl-ekf", "robust"]);
    let robust = |leaves: bool| {
        results
            .iter()
            .find(|(p, l, _)| p == "robust" && *l == leaves)
            .map(|r| r.2)
            .unwrap()
    };
    assert!(
        robust(true) >= LEAVES_FLOOR,
        "with leaves: {:.1} %",
        robust(true)
    );
    assert!(
        robust(false) >= CLEAN_FLOOR,
        "clean: {:.1} %",
        robust(false)
    );
}
