//! The generators of the fuzz seed corpora:
//! - `fuzz/corpus/scip_decode/seed-*`: the replies of the virtual UST-10LX to a
//!   client's start-up sequence and a few streamed scans, captured on loopback;
//! - `fuzz/corpus/field_file/seed-*`: every built-in scenario as a field file,
//!   and the example field files;
//! - `fuzz/corpus/scan_pipeline/seed-*`: framed simulated scans and motion
//!   samples (straight, cluttered, a gap, the production curve).
//!
//! As ordinary tests they write into a temporary directory and check what they
//! wrote, so the generators keep working; the source tree is left alone. To
//! refresh the checked-in corpora (after a change to the SCIP replies, the
//! field-file format or the scenarios), set `ROWFOLLOW_REGENERATE=1`, which is
//! what `scripts/regenerate-fixtures.sh fuzz-seeds` does.

use std::io::{Read, Write};
use std::net::TcpStream;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use row_linux::scip::{emulator, reply_len, EmulatorConfig, TestPattern};

/// Where a generator writes: the checked-in corpus when regenerating, else a
/// temporary directory removed at the end of the test.
struct Corpus {
    dir: PathBuf,
    _temp: Option<tempfile::TempDir>,
}

impl Corpus {
    fn path(&self) -> &Path {
        &self.dir
    }
}

/// Where the seeds of `target` go: into `fuzz/corpus/` when `write`, else
/// into a temporary directory.
fn corpus(target: &str, write: bool) -> Corpus {
    if write {
        let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
            .join("../fuzz/corpus")
            .join(target);
        std::fs::create_dir_all(&dir).unwrap();
        println!("writing {}", dir.display());
        Corpus { dir, _temp: None }
    } else {
        let temp = tempfile::tempdir().unwrap();
        Corpus {
            dir: temp.path().to_path_buf(),
            _temp: Some(temp),
        }
    }
}

#[test]
fn write_scip_seeds() {
    write_scip_seeds_into(false);
}

fn write_scip_seeds_into(write: bool) {
    let emu = emulator::start(
        EmulatorConfig::new("127.0.0.1:0".parse().unwrap()),
        TestPattern,
    )
    .unwrap();
    let mut s = TcpStream::connect_timeout(&emu.local_addr(), Duration::from_secs(2)).unwrap();
    s.set_read_timeout(Some(Duration::from_millis(100)))
        .unwrap();
    s.write_all(b"\nQT\nPP\nVV\nII\n%ST\nGD0000108000\nBM\nBM\nTM0\nTM1\nTM2\nXX\nMD0000200001\nGD0000108001\nMD0000108000003\n")
        .unwrap();
    let mut bytes = Vec::new();
    let deadline = Instant::now() + Duration::from_millis(800);
    let mut buf = [0u8; 65536];
    while Instant::now() < deadline {
        match s.read(&mut buf) {
            Ok(0) => break,
            Ok(n) => bytes.extend_from_slice(&buf[..n]),
            Err(_) => {}
        }
    }
    emu.stop();
    let out = corpus("scip_decode", write);
    let dir = out.path();
    let mut rest = bytes.as_slice();
    let mut k = 0;
    while let Some(n) = reply_len(rest) {
        let (one, tail) = rest.split_at(n);
        std::fs::write(dir.join(format!("seed-{k:02}")), one).unwrap();
        rest = tail;
        k += 1;
    }
    std::fs::write(dir.join("seed-stream"), &bytes).unwrap();
    assert!(k >= 15, "captured only {k} replies");
}

#[test]
fn write_field_file_seeds() {
    write_field_file_seeds_into(false);
}

fn write_field_file_seeds_into(write: bool) {
    let out = corpus("field_file", write);
    let dir = out.path();
    for spec in row_sim::paper_suite()
        .into_iter()
        .take(row_sim::SCENARIOS.len())
    {
        let text = toml::to_string(&spec).unwrap();
        let path = dir.join(format!("seed-{}.toml", spec.name));
        std::fs::write(&path, text).unwrap();
        // Each seed reads back as the scenario it was written from.
        let back = std::fs::read_to_string(&path).unwrap();
        assert_eq!(
            row_sim::FieldSpec::from_toml_str(&back).unwrap(),
            spec,
            "{}",
            path.display()
        );
    }
    let examples = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../examples/fields");
    let mut copied = 0;
    for entry in std::fs::read_dir(examples).unwrap() {
        let p = entry.unwrap().path();
        let name = p.file_name().unwrap().to_string_lossy().to_string();
        std::fs::copy(&p, dir.join(format!("seed-example-{name}"))).unwrap();
        copied += 1;
    }
    assert!(copied > 0, "no example field files found");
}

#[test]
fn write_scan_pipeline_seeds() {
    write_scan_pipeline_seeds_into(false);
}

fn write_scan_pipeline_seeds_into(write: bool) {
    use row_linux::scip::ScanSource;
    use row_linux::sim_scans::{Carrier, FieldScanSource};
    let out = corpus("scan_pipeline", write);
    let dir = out.path();
    for (name, start) in [
        ("lane-a", 50.0),
        ("cluttered-f", 50.0),
        ("lane-b", 121.0),
        ("production", 145.0),
    ] {
        let spec = row_sim::scenario(name).unwrap();
        let mut source = FieldScanSource::new(&spec, 0, Carrier::Centreline { start, speed: 0.7 });
        let mut bytes = spec.lane_width.to_le_bytes().to_vec();
        let mut ranges = [0f32; 1081];
        for k in 0..20u32 {
            // Gyro and wheel speed every scan, then the scan, 25 ms apart.
            bytes.extend_from_slice(&[3, 0, 0]);
            bytes.extend_from_slice(&0.0f32.to_le_bytes());
            bytes.extend_from_slice(&[2, 0, 0]);
            bytes.extend_from_slice(&0.7f32.to_le_bytes());
            source.next_scan(&mut ranges, 25 * k);
            let returns = ranges.iter().filter(|r| r.is_finite() && **r > 0.0).count();
            assert!(returns > 200, "{name}, scan {k}: only {returns} returns");
            bytes.push(0);
            bytes.extend_from_slice(&25_000u16.to_le_bytes());
            for r in ranges {
                let mm = if r.is_finite() && r > 0.0 {
                    (r * 1000.0).round().min(65_535.0) as u16
                } else {
                    0
                };
                bytes.extend_from_slice(&mm.to_le_bytes());
            }
        }
        // The lane width, then 20 × (gyro 7 B, speed 7 B, scan 3 + 2 · 1081 B).
        assert_eq!(bytes.len(), 4 + 20 * (7 + 7 + 3 + 2 * 1081), "{name}");
        std::fs::write(dir.join(format!("seed-{name}")), bytes).unwrap();
    }
}

/// Writes every seed into `fuzz/corpus/` (run deliberately, with
/// `--ignored`, after a change to what the seeds are made from).
#[test]
#[ignore = "writes fuzz/corpus/"]
fn write_the_fuzz_seeds() {
    write_scip_seeds_into(true);
    write_field_file_seeds_into(true);
    write_scan_pipeline_seeds_into(true);
}
