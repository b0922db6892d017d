//! Where the long-object rule keeps a side: `solid_probe SCENARIO[@HZ] FIRST
//! COUNT [v]` (ablation feature; `OFF=` / `SET=` as for `robust_eval`).
//!
//! Runs `robust` on seeds FIRST.. and prints one line per episode (scans in
//! which the rule kept a side, less than 0.5 s apart): where it began, the
//! longest object of the kept side seen in it (length from its first return
//! to its last, span along the rows, rms distance of its returns from their
//! line), how many scans it lasted, and what of the field lies on that object
//! (`FALLEN` when a fallen stalk does, else `leaf` when a leaf does, else
//! `other`; how often a lodged or a standing stalk's scan circle does). With
//! `v`, every kept scan with the field's objects on the kept side's object.
use row_core::row_finder::solid_probe;
use row_core::Instant;
use row_hal::Tick;
use row_sim::geometry::Segment;
use row_sim::{run_with, Field, PipelineName, RunHooks, RunOptions, TruthSample};
use std::sync::atomic::Ordering;

#[path = "support/ablation_env.rs"]
mod ablation_env;
#[path = "support/scenario_arg.rs"]
mod scenario_arg;

/// One episode of kept scans.
#[derive(Default)]
struct Episode {
    s: f32,
    length: f32,
    span: f32,
    rms: f32,
    scans: u32,
    fallen: bool,
    leaf: bool,
    lodged: u32,
    standing: u32,
}

struct Hooks<'a> {
    field: &'a Field,
    truth: Option<TruthSample>,
    fired: u32,
    last_t: f64,
    episodes: u32,
    scans: u32,
    verbose: bool,
    episode: Option<Episode>,
}

impl Hooks<'_> {
    fn close(&mut self) {
        if let Some(e) = self.episode.take() {
            println!(
                "EP s={:.1} len {:.2} span {:.2} rms {:.3} scans {} lodged {} stalks {} {}",
                e.s,
                e.length,
                e.span,
                e.rms,
                e.scans,
                e.lodged,
                e.standing,
                if e.fallen {
                    "FALLEN"
                } else if e.leaf {
                    "leaf"
                } else {
                    "other"
                }
            );
        }
    }
}

impl RunHooks for Hooks<'_> {
    fn on_truth(&mut self, _: Instant, t: &TruthSample) {
        self.truth = Some(*t);
    }

    fn on_tick(&mut self, stamp: Instant, _tick: &Tick) {
        let n = solid_probe::FIRED.load(Ordering::Relaxed);
        if n == self.fired {
            return;
        }
        self.fired = n;
        self.scans += 1;
        let t = stamp.as_micros() as f64 * 1e-6;
        let new = t - self.last_t > 0.5;
        self.last_t = t;
        if new {
            self.close();
            self.episodes += 1;
        }
        let Some(tr) = self.truth else { return };
        // Kept side, kept span, other span, kept reach, other reach, the
        // object (x0, y0, x1, y1, rows' frame at the LiDAR), rms, returns.
        let v = solid_probe::last();
        let (x0, y0, x1, y1) = (v[5], v[6], v[7], v[8]);
        let e = self.episode.get_or_insert(Episode {
            s: tr.s,
            ..Episode::default()
        });
        e.scans += 1;
        e.length = e.length.max((x1 - x0).hypot(y1 - y0));
        if (x1 - x0).abs() > e.span {
            e.span = (x1 - x0).abs();
            e.rms = v[9];
        }
        // The object in the world: the rows' frame turned by the lane's
        // direction at the LiDAR.
        let th = tr.yaw - tr.heading;
        let (c, s) = (th.cos(), th.sin());
        let points: Vec<(f32, f32)> = (0..=20)
            .map(|i| {
                let f = i as f32 / 20.0;
                let (x, y) = (x0 + f * (x1 - x0), y0 + f * (y1 - y0));
                (tr.x + x * c - y * s, tr.y + x * s + y * c)
            })
            .collect();
        let near = |seg: &Segment| {
            points
                .iter()
                .map(|&(px, py)| seg.distance_sq(px, py).sqrt())
                .fold(f32::INFINITY, f32::min)
                < 0.03
        };
        let f = self.field;
        if self.verbose {
            print!(
                "{} s={:.1} {} kept span {:.2} other {:.2} reach {:.2}/{:.2} obj ({x0:.2},{y0:+.2})-({x1:.2},{y1:+.2}) rms {:.3} n {}",
                if new { " " } else { "   ." },
                tr.s,
                if v[0] == 0.0 { "L" } else { "R" },
                v[1],
                v[2],
                v[3],
                v[4],
                v[9],
                v[10]
            );
        }
        for (kind, list) in [
            ("leaf", &f.leaves),
            ("blade", &f.weed_blades),
            ("fallen", &f.fallen),
        ] {
            for seg in list.iter().filter(|seg| near(seg)) {
                e.fallen |= kind == "fallen";
                e.leaf |= kind == "leaf";
                if self.verbose {
                    print!(" | {kind} len {:.2}", seg.length());
                }
            }
        }
        for st in f.stalks.iter().filter(|st| {
            points
                .iter()
                .any(|p| (st.scan.x - p.0).hypot(st.scan.y - p.1) < st.scan.r + 0.03)
        }) {
            if st.lodged {
                e.lodged += 1;
            } else {
                e.standing += 1;
            }
        }
        if self.verbose {
            println!();
        }
    }
}

fn main() {
    let a: Vec<String> = std::env::args().collect();
    let spec = scenario_arg::scenario_at(&a[1]);
    let first: u64 = a[2].parse().unwrap();
    let count: u64 = a[3].parse().unwrap();
    let verbose = a.get(4).is_some_and(|s| s == "v");
    ablation_env::apply();
    let (mut episodes, mut scans, mut interventions) = (0, 0, 0);
    for seed in first..first + count {
        let field = Field::generate(&spec, seed);
        let mut h = Hooks {
            field: &field,
            truth: None,
            fired: solid_probe::FIRED.load(Ordering::Relaxed),
            last_t: -10.0,
            episodes: 0,
            scans: 0,
            verbose,
            episode: None,
        };
        println!("seed {seed}");
        let r = run_with(&field, &RunOptions::new(PipelineName::Robust, seed), &mut h).unwrap();
        h.close();
        episodes += h.episodes;
        scans += h.scans;
        interventions += r.events.len();
    }
    println!("{episodes} episodes, {scans} scans kept, {interventions} interventions");
}
