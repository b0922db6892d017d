//! What the end-of-row count sees near the row ends of one field run (the
//! count alone: without the detector's memory of where each row was seen to
//! go on, so rows carried over their last plants show here as ended):
//! every scan within a few metres of either end of the lanes is counted with
//! the true row state (so the estimate's errors are left out) and printed.
//! `cargo run --release -p row-sim --example row_end_probe -- FIELD SEED [PIPELINE]`

use row_core::field::{count_ahead, RowEndConfig};
use row_core::{BeamTable, Instant, RowState, Scan, UST10LX_BEAMS};
use row_sim::{field_suite, run_field_with, InterventionEvent, RunHooks, RunOptions, TruthSample};

struct Probe {
    window: (f64, f64),
    length: f32,
    lo: f32,
    truth: Option<TruthSample>,
    table: BeamTable<UST10LX_BEAMS>,
    config: RowEndConfig,
}

impl RunHooks for Probe {
    fn on_truth(&mut self, stamp: Instant, truth: &TruthSample) {
        self.truth = Some(*truth);
        let t = stamp.as_micros() as f64 * 1e-6;
        if t >= self.window.0 && t <= self.window.1 {
            println!(
                "POSE t {t:7.2} s {:7.2} lidar ({:7.2}, {:6.2}) yaw {:6.3} dl {:5.2} dr {:5.2} h {:6.3}",
                truth.s, truth.x, truth.y, truth.yaw, truth.d_left, truth.d_right, truth.heading
            );
        }
    }

    fn on_scan(&mut self, stamp: Instant, scan: &Scan<UST10LX_BEAMS>) {
        let Some(t) = self.truth else { return };
        let near_end = t.s < self.lo || t.s > self.length - self.lo;
        if !near_end || t.s < -3.5 || t.s > self.length + 3.5 {
            return;
        }
        let state = RowState {
            d_left: t.d_left,
            d_right: t.d_right,
            heading: t.heading,
        };
        let c = count_ahead(scan, &self.table, &state, &self.config);
        let side = |b: row_core::field::BandCount| {
            format!(
                "{:>2} run {} to {}",
                b.planted,
                b.longest_run,
                b.row_to.map_or("-".into(), |v| format!("{v:.2}"))
            )
        };
        println!(
            "t {:7.2} s {:7.2} dl {:5.2} dr {:5.2} h {:6.3} | L {} | R {} | blocked {}/{} open {}",
            stamp.as_micros() as f64 * 1e-6,
            t.s,
            t.d_left,
            t.d_right,
            t.heading,
            side(c.left),
            side(c.right),
            c.blocked,
            c.sector_beams,
            c.is_open(&self.config)
        );
    }

    fn on_intervention(&mut self, e: &InterventionEvent) {
        println!(
            "INTERVENTION {:?} {:?} at s {:.2} t {:.1}",
            e.cause, e.trigger, e.s, e.time_s
        );
    }
}

fn main() {
    let mut args = std::env::args().skip(1);
    let name = args.next().unwrap_or_else(|| "field-serpentine".into());
    let seed: u64 = args.next().and_then(|s| s.parse().ok()).unwrap_or(0);
    let pipeline = args
        .next()
        .and_then(|s| s.parse().ok())
        .unwrap_or(row_core::PipelineName::PlEkf);
    let Some(spec) = field_suite().into_iter().find(|s| s.name == name) else {
        eprintln!("no field {name}");
        return;
    };
    let field = row_sim::Field::generate(&spec, seed);
    let mut probe = Probe {
        length: spec.length,
        window: std::env::var("PROBE_T")
            .ok()
            .and_then(|v| {
                let (a, b) = v.split_once(',')?;
                Some((a.parse().ok()?, b.parse().ok()?))
            })
            .unwrap_or((-1.0, -1.0)),
        lo: std::env::var("PROBE_WITHIN")
            .ok()
            .and_then(|v| v.parse().ok())
            .unwrap_or(3.5),
        truth: None,
        table: BeamTable::new(row_core::BeamGeometry::default()),
        config: RowEndConfig::default(),
    };
    match run_field_with(&field, &RunOptions::new(pipeline, seed), &mut probe) {
        Ok(r) => println!(
            "overshoots {:?} turns {:?}",
            r.end_of_row_overshoot_m.lanes, r.turns
        ),
        Err(e) => println!("{e}"),
    }
}
