//! Writes the leaf benchmark's scan files: `leaf_scans DIR [SEED] [COUNT]`.
//!
//! `DIR/leaves/` and `DIR/clean/` get one file per geometry (six scans of a
//! standing robot, in `row-follow estimate --scans` format: each geometry is
//! its own run, because the estimate after one line is the prior of the
//! next) and `DIR/truth.csv` the truth of each (the same for both variants).
//! Defaults: seed 1, 200 geometries.

use std::path::PathBuf;

use row_sim::leaf_scans::{file_name, geometries, truth_line, write_scans, TRUTH_HEADER};

fn main() -> std::io::Result<()> {
    let mut args = std::env::args().skip(1);
    let Some(dir) = args.next().map(PathBuf::from) else {
        eprintln!("usage: leaf_scans DIR [SEED] [COUNT]");
        std::process::exit(2);
    };
    let seed: u64 = args.next().and_then(|s| s.parse().ok()).unwrap_or(1);
    let count: usize = args.next().and_then(|s| s.parse().ok()).unwrap_or(200);
    let mut truth = vec![TRUTH_HEADER.to_string()];
    for (variant, leaves) in [("leaves", true), ("clean", false)] {
        let sub = dir.join(variant);
        std::fs::create_dir_all(&sub)?;
        for g in geometries(seed, count, leaves) {
            let name = file_name(g.index);
            write_scans(&sub.join(&name), &g.scans)?;
            if leaves {
                truth.push(truth_line(&g, &name));
            }
        }
    }
    truth.push(String::new());
    std::fs::write(dir.join("truth.csv"), truth.join("\n"))?;
    println!(
        "{count} geometries (seed {seed}) in {0}/leaves and {0}/clean, truth in {0}/truth.csv",
        dir.display()
    );
    Ok(())
}
