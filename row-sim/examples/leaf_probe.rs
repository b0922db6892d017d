//! The leaf benchmark in one process, with what each missed geometry saw:
//! `leaf_probe SEED[,SEED...] [COUNT] [leaves|clean] [v|t]`.
//!
//! Runs `robust` (the follower, as `row-follow estimate` does) on the scans of
//! `row_sim::leaf_scans`, rounded to 0.1 mm as the scan files are, and prints
//! the share recovered (3 cm on both distances, 2° on the heading after six
//! scans). With `v`, one line per miss: the lane, the pose, which sides each
//! scan accepted, the final errors and the last scan's verdicts; with `t`,
//! every scan of every geometry (measurement, estimate, truth).

use row_core::{BeamGeometry, Follower, FollowerConfig, Instant, PipelineName, Scan};
use row_sim::leaf_scans::{geometry, SCANS_PER_GEOMETRY};

fn main() {
    let mut args = std::env::args().skip(1);
    let seeds: Vec<u64> = args
        .next()
        .unwrap_or_else(|| "1".into())
        .split(',')
        .filter_map(|s| s.parse().ok())
        .collect();
    let count: usize = args.next().and_then(|s| s.parse().ok()).unwrap_or(200);
    let leaves = args.next().map_or(true, |s| s != "clean");
    let mode = args.next().unwrap_or_default();
    let verbose = mode == "v";
    // `t`: every scan of every geometry (use with one seed and a small count).
    let trace = mode == "t";
    let (mut ok, mut total) = (0usize, 0usize);
    for &seed in &seeds {
        let mut ok_seed = 0usize;
        for k in 0..count {
            let g = geometry(seed, k, leaves);
            let mut f =
                Follower::<1081>::for_pipeline(PipelineName::Robust, &FollowerConfig::default())
                    .unwrap();
            let mut flags = String::new();
            let mut last = None;
            for (n, ranges) in g.scans.iter().enumerate() {
                let mut r = *ranges;
                for v in r.iter_mut() {
                    if v.is_finite() {
                        *v = format!("{v:.4}").parse().unwrap();
                        if *v == 0.0 {
                            *v = f32::NAN;
                        }
                    }
                }
                let scan = Scan::new(
                    r,
                    Instant::from_micros(25_000 * n as u64),
                    BeamGeometry::UST10LX,
                );
                let step = f.on_scan(&scan).unwrap();
                let m = step.report.measurement;
                flags.push(match (m.valid_left, m.valid_right) {
                    (true, true) => 'B',
                    (true, false) => 'L',
                    (false, true) => 'R',
                    (false, false) => '-',
                });
                if trace {
                    let e = step.report.estimate.state;
                    println!(
                        "  #{k} scan {n}: meas L {:.3} R {:.3} h {:+.2}° ({:?}/{:?}) est L {:.3} R {:.3} h {:+.2}° | truth L {:.3} R {:.3} h {:+.2}°",
                        m.d_left, m.d_right, m.heading.to_degrees(), m.left.verdict, m.right.verdict,
                        e.d_left, e.d_right, e.heading.to_degrees(),
                        g.truth.d_left, g.truth.d_right, g.truth.heading.to_degrees()
                    );
                }
                last = Some((step.report.estimate.state, m));
            }
            assert_eq!(flags.len(), SCANS_PER_GEOMETRY);
            let (e, m) = last.unwrap();
            let el = e.d_left - g.truth.d_left;
            let er = e.d_right - g.truth.d_right;
            let eh = (e.heading - g.truth.heading).to_degrees();
            let good = el.abs() <= 0.03 && er.abs() <= 0.03 && eh.abs() <= 2.0;
            if good {
                ok_seed += 1;
            } else if verbose {
                println!(
                    "s{seed} #{k:3} w {:.3} off {:+.3} h {:+.1}° | {flags} | err L {:+.3} R {:+.3} h {:+.2}° | L {:?} n{} len {:.2} | R {:?} n{} len {:.2}",
                    g.lane_width,
                    g.offset,
                    g.truth.heading.to_degrees(),
                    el,
                    er,
                    eh,
                    m.left.verdict,
                    m.left.points,
                    m.left.length,
                    m.right.verdict,
                    m.right.points,
                    m.right.length,
                );
            }
        }
        println!(
            "seed {seed} {}: {:.1} % ({ok_seed} of {count})",
            if leaves { "leaves" } else { "clean" },
            100.0 * ok_seed as f64 / count as f64
        );
        ok += ok_seed;
        total += count;
    }
    println!(
        "all: {:.2} % ({ok} of {total})",
        100.0 * ok as f64 / total as f64
    );
}
