//! Scans-to-lock of each pipeline from a standing start at a bad pose: the
//! robot within ±15° of the rows and ±40 % of the half-lane off centre, in
//! lanes within ±20 % of the nominal width, with leaves reaching into the
//! lane (or clean), 40 still scans at 40 Hz each.
//!
//! `cargo run --release -p row-sim --example acquire -- --poses 200`

use clap::Parser;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use row_core::PipelineName;
use row_sim::acquisition::{estimates_from, scans_to_lock, within, Start};
use row_sim::leaf_scans::{still_scans, StillPose};

#[derive(Parser)]
struct Args {
    /// Poses per pipeline.
    #[arg(long, default_value_t = 100)]
    poses: usize,
    /// Seed of the poses.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Nominal lane width the pipelines are configured for, metres.
    #[arg(long, default_value_t = 0.75)]
    nominal: f32,
    /// Scans per pose.
    #[arg(long, default_value_t = 40)]
    scans: usize,
    /// Clean rows (no leaves).
    #[arg(long)]
    clean: bool,
    /// Start without the acquisition search (as before it).
    #[arg(long)]
    blind: bool,
    /// One line per pose.
    #[arg(long)]
    verbose: bool,
}

fn main() {
    let args = Args::parse();
    let mut rng = ChaCha8Rng::seed_from_u64(args.seed);
    let poses: Vec<StillPose> = (0..args.poses)
        .map(|_| {
            let lane_width = args.nominal * rng.random_range(0.8..=1.2f32);
            StillPose {
                lane_width,
                offset: 0.5 * lane_width * rng.random_range(-0.4..=0.4f32),
                heading: rng.random_range(-15.0..=15.0f32).to_radians(),
                leaves: !args.clean,
                field_seed: rng.random(),
                lidar_seed: rng.random(),
            }
        })
        .collect();
    let geometries: Vec<_> = poses.iter().map(|p| still_scans(p, args.scans)).collect();
    println!(
        "pipeline  poses  at6  at10  at20  at{}  lock_median  lock_p90  lock_max  never",
        args.scans
    );
    for &p in PipelineName::ALL {
        let mut locks = Vec::new();
        let (mut at6, mut at10, mut at20, mut at_end, mut never) = (0, 0, 0, 0, 0);
        for g in &geometries {
            let e = estimates_from(
                p,
                args.nominal,
                g,
                if args.blind {
                    Start::Blind
                } else {
                    Start::Searching
                },
            );
            at6 += usize::from(e.get(5).is_some_and(|e| within(e, g)));
            at10 += usize::from(e.get(9).is_some_and(|e| within(e, g)));
            at20 += usize::from(e.get(19).is_some_and(|e| within(e, g)));
            at_end += usize::from(e.last().is_some_and(|e| within(e, g)));
            match scans_to_lock(&e, g) {
                Some(k) => locks.push(k),
                None => never += 1,
            }
            if args.verbose {
                let last = e
                    .last()
                    .copied()
                    .unwrap_or(row_core::RowState::centred(0.75));
                let search = row_core::acquire::LaneSearch {
                    nominal_width: args.nominal,
                    heading_range: 20f32.to_radians(),
                };
                let raw = g.scans.first().copied().unwrap_or([f32::NAN; 1081]);
                let scan = row_core::Scan::new(
                    raw,
                    row_core::Instant::from_micros(0),
                    row_core::BeamGeometry::UST10LX,
                );
                let c = search.find(&scan);
                if let Some(c) =
                    c.filter(|c| (c.heading - g.truth.heading).abs() > 2f32.to_radians())
                {
                    println!(
                        "    found {:.2}° score {:?}; truth {:.2}°",
                        c.heading.to_degrees(),
                        search.score_at(&scan, c.heading).map(|s| s.0),
                        g.truth.heading.to_degrees()
                    );
                    for k in -20..=20 {
                        let phi = g.truth.heading + (k as f32 * 0.5).to_radians();
                        if let Some((score, l)) = search.score_at(&scan, phi) {
                            println!(
                                "    {:+.1}°: {score:.0} dl {:+.3} dr {:+.3}",
                                k as f32 * 0.5,
                                l.d_left - g.truth.d_left,
                                l.d_right - g.truth.d_right
                            );
                        }
                    }
                }
                let cand = c.map_or("none".to_string(), |c| {
                    format!(
                        "search dl {:+.3} dr {:+.3} h {:+.2}°",
                        c.d_left - g.truth.d_left,
                        c.d_right - g.truth.d_right,
                        (c.heading - g.truth.heading).to_degrees()
                    )
                });
                println!(
                    "  {p} w {:.3} off {:+.3} h {:+.1}°: lock {:?}  last dl {:+.3} dr {:+.3} h {:+.2}°  {cand}",
                    g.lane_width,
                    g.offset,
                    g.truth.heading.to_degrees(),
                    scans_to_lock(&e, g),
                    last.d_left - g.truth.d_left,
                    last.d_right - g.truth.d_right,
                    (last.heading - g.truth.heading).to_degrees()
                );
            }
        }
        locks.sort_unstable();
        let q = |f: f32| {
            locks
                .get(((locks.len() as f32 * f) as usize).min(locks.len().saturating_sub(1)))
                .map_or("-".to_string(), |k| k.to_string())
        };
        println!(
            "{:<8} {:>6} {:>4} {:>5} {:>5} {:>5} {:>12} {:>9} {:>9} {:>6}",
            p.as_str(),
            geometries.len(),
            at6,
            at10,
            at20,
            at_end,
            q(0.5),
            q(0.9),
            locks.last().map_or("-".to_string(), |k| k.to_string()),
            never
        );
    }
}
