//! What the body touched at each collision of a run: `touch_probe
//! SCENARIO[@HZ] PIPELINE SEED...` (with `--features ablation` for `OFF=` / `SET=`). For
//! each collision, the fallen stalks and stalk bases the footprint (grown by
//! 1 cm) touches: for a fallen stalk, its side, how far it reaches into the
//! lane and its length; for a base, its side and whether it is lodged.
use row_sim::geometry::OrientedBox;
use row_sim::{run, Field, PipelineName, RunOptions, Trigger};

#[cfg(feature = "ablation")]
#[path = "support/ablation_env.rs"]
mod ablation_env;
#[path = "support/scenario_arg.rs"]
mod scenario_arg;

fn main() {
    let a: Vec<String> = std::env::args().collect();
    // SCENARIO may carry @HZ, as in robust_eval.
    let spec = scenario_arg::scenario_at(&a[1]);
    let p = PipelineName::parse(&a[2]).unwrap();
    #[cfg(feature = "ablation")]
    ablation_env::apply();
    for seed in a[3..].iter().map(|s| s.parse::<u64>().unwrap()) {
        let field = Field::generate(&spec, seed);
        let r = run(
            &spec,
            &RunOptions {
                record_trace: true,
                ..RunOptions::new(p, seed)
            },
        )
        .unwrap();
        let trace = r.trace.unwrap();
        for e in r.events.iter().filter(|e| e.trigger == Trigger::Collision) {
            let Some(t) = trace.iter().rev().find(|t| t.t <= e.time_s) else {
                continue;
            };
            let (cx, cy) = row_sim::Robot::centre_for_lidar(t.x, t.y, t.yaw);
            let body = OrientedBox {
                cx,
                cy,
                ux: t.yaw.cos(),
                uy: t.yaw.sin(),
                half_length: 0.5 * row_sim::robot::LENGTH + 0.01,
                half_width: 0.5 * row_sim::robot::WIDTH + 0.01,
            };
            let (left, right) = field.layout.lane_rows(e.s);
            let (_, lat) = field.layout.project(cx, cy, e.s);
            print!(
                "seed {seed} s={:.1} {:?} cteT{:+.3} lane {:.2}:",
                e.s,
                e.cause,
                lat - 0.5 * (left + right),
                left - right
            );
            for f in field.fallen.iter().filter(|f| body.touches_segment(f)) {
                let (_, la) = field.layout.project(f.ax, f.ay, e.s);
                let (_, lb) = field.layout.project(f.bx, f.by, e.s);
                let (side, reach) = if la > 0.5 * (left + right) {
                    ("L", left - la.min(lb))
                } else {
                    ("R", la.max(lb) - right)
                };
                print!(" fallen {side} reach {reach:.2} len {:.2};", f.length());
            }
            for st in field.stalks.iter().filter(|s| body.touches_circle(&s.base)) {
                let (_, l) = field.layout.project(st.base.x, st.base.y, e.s);
                let side = if l > 0.5 * (left + right) { "L" } else { "R" };
                print!(" base {side}{};", if st.lodged { " lodged" } else { "" });
            }
            // The true cross-track error over the last 3 s, every 0.5 s, cm.
            print!(" | cte");
            for back in (0..=6).rev() {
                let at = e.time_s - 0.5 * back as f64;
                if let Some(p) = trace.iter().rev().find(|p| p.t <= at) {
                    let (l, r) = p.corridor_insets;
                    print!(
                        " {:+.0}[{:.0},{:.0}]",
                        100.0 * p.cte_true,
                        100.0 * l,
                        100.0 * r
                    );
                }
            }
            println!();
        }
    }
}
