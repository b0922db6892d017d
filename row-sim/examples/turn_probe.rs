//! Prints the headland phases of one field run with the LiDAR's true pose at
//! each change, and, at each turn intervention, the stalks within 1 m of
//! the LiDAR: `turn_probe FIELD PIPELINE SEED`.

use row_core::Instant;
use row_core::PilotState;
use row_hal::Tick;
use row_sim::{
    run_with, Field, InterventionEvent, PipelineName, RunHooks, RunOptions, TruthSample,
};

struct Probe<'a> {
    field: &'a Field,
    truth: Option<TruthSample>,
    state: Option<PilotState>,
}

impl RunHooks for Probe<'_> {
    fn on_truth(&mut self, _stamp: Instant, truth: &TruthSample) {
        self.truth = Some(*truth);
    }
    fn on_tick(&mut self, stamp: Instant, tick: &Tick) {
        let changed = self.state != Some(tick.state);
        if changed || tick.event.is_some() {
            if let Some(t) = self.truth {
                println!(
                    "t {:8.2} {:?} {:?} lidar ({:7.2}, {:5.2}) yaw {:+.2} s {:7.2} cmd v {:+.2} w {:+.2}",
                    stamp.as_micros() as f64 * 1e-6,
                    tick.state,
                    tick.event,
                    t.x,
                    t.y,
                    t.yaw,
                    t.s,
                    tick.command.speed,
                    tick.command.yaw_rate
                );
            }
            self.state = Some(tick.state);
        }
    }
    fn on_intervention(&mut self, e: &InterventionEvent) {
        println!("INTERVENTION {e:?}");
        for st in &self.field.stalks {
            let (dx, dy) = (st.base.x - e.x, st.base.y - e.y);
            if dx.hypot(dy) < 1.0 {
                println!(
                    "  stalk row {} at ({:.2}, {:.2})",
                    st.row, st.base.x, st.base.y
                );
            }
        }
    }
}

fn main() {
    let a: Vec<String> = std::env::args().collect();
    let spec = row_sim::field_suite()
        .into_iter()
        .find(|f| f.name == a[1])
        .unwrap();
    let p = PipelineName::parse(&a[2]).unwrap();
    let seed: u64 = a[3].parse().unwrap();
    let field = Field::generate(&spec, seed);
    let mut probe = Probe {
        field: &field,
        truth: None,
        state: None,
    };
    let r = run_with(&field, &RunOptions::new(p, seed), &mut probe).unwrap();
    println!("overshoots {:?}", r.end_of_row_overshoot_m.lanes);
}
