//! What the end-of-row count sees near the row ends of one field run (the
//! count alone: without the detector's memory of where each row was seen to
//! go on, so rows carried over their last plants show here as ended):
//! every scan within a few metres of either end of the lanes is counted with
//! the true row state (so the estimate's errors are left out) and printed.
//! With `PROBE_DETECTOR=1` it prints instead, scan by scan near the ends,
//! what a copy of the field layer's own detector makes of them (with the
//! follower's estimate, as in the field layer): where each row is known to
//! go on to, ahead of the LiDAR, and whether the rows have ended.
//! `cargo run --release -p row-sim --example row_end_probe -- FIELD SEED [PIPELINE]`
//! (with `--features ablation` for `OFF=` / `SET=`)

use row_core::field::{count_ahead, count_ahead_known, FieldEvent, RowEndConfig, RowEndDetector};
use row_core::{BeamTable, Instant, RowState, Scan, UST10LX_BEAMS};
use row_sim::{field_suite, run_field_with, InterventionEvent, RunHooks, RunOptions, TruthSample};

struct Probe {
    window: (f64, f64),
    length: f32,
    lo: f32,
    truth: Option<TruthSample>,
    table: BeamTable<UST10LX_BEAMS>,
    config: RowEndConfig,
    /// The copy of the detector, while in a row, and the odometry it is fed.
    detector: Option<RowEndDetector>,
    in_row: bool,
    speed: (Instant, f32),
    scan: Option<Scan<UST10LX_BEAMS>>,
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

    fn on_speed(&mut self, stamp: Instant, m_s: f32) {
        let (t0, v) = self.speed;
        if let (Some(d), Some(dt)) = (self.detector.as_mut(), stamp.seconds_since(t0)) {
            if self.in_row {
                d.travelled((v * dt).abs());
            }
        }
        self.speed = (stamp, m_s);
    }

    fn on_tick(&mut self, _stamp: Instant, tick: &row_hal::Tick) {
        let Some(d) = self.detector.as_mut() else {
            return;
        };
        if let (Some(step), Some(scan), true) = (tick.step, self.scan.as_ref(), self.in_row) {
            let state = step.report.estimate.state;
            let known = d.known_ahead();
            let offsets = d.known_offsets();
            let c = count_ahead_known(scan, &self.table, &state, &self.config, known, offsets);
            let ended = d.on_count(c);
            if let Some(t) = self.truth {
                if t.s < self.lo || t.s > self.length - self.lo {
                    let f = |v: Option<f32>| v.map_or("-".into(), |v| format!("{v:.2}"));
                    let [l, r] = d.known_ahead();
                    println!(
                        "D t {:7.2} s {:7.2} L {} (run {} to {} car {}) R {} (run {} to {} car {}) known {} {} open {} seen {} ({}/{}) bands {:?}/{:?} est h {:.3} dl {:.2} dr {:.2} truth h {:.3} dl {:.2} dr {:.2} ended {ended}",
                        scan.stamp.as_micros() as f64 * 1e-6,
                        t.s,
                        c.left.planted,
                        c.left.longest_run,
                        f(c.left.row_to),
                        f(c.left.carried_to),
                        c.right.planted,
                        c.right.longest_run,
                        f(c.right.row_to),
                        f(c.right.carried_to),
                        f(l),
                        f(r),
                        f(d.open_for()),
                        c.is_seen(&self.config),
                        c.blocked,
                        c.sector_beams,
                        c.band_hidden,
                        c.band_bins,
                        state.heading,
                        state.d_left,
                        state.d_right,
                        t.heading,
                        t.d_left,
                        t.d_right,
                    );
                }
            }
        }
        match tick.event {
            Some(FieldEvent::RowEnd | FieldEvent::LastRowEnd) => {
                println!(
                    "EVENT {:?} at s {:.2}",
                    tick.event,
                    self.truth.map_or(0.0, |t| t.s)
                );
                self.in_row = false;
            }
            Some(FieldEvent::LaneEntered) => {
                d.reset();
                self.in_row = true;
            }
            _ => {}
        }
    }

    fn on_scan(&mut self, stamp: Instant, scan: &Scan<UST10LX_BEAMS>) {
        if self.detector.is_some() {
            self.scan = Some(scan.clone());
            return;
        }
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
        if let Some(d) = self.detector.as_mut() {
            d.reset();
            self.in_row = true;
        }
        println!(
            "INTERVENTION {:?} {:?} at s {:.2} t {:.1}",
            e.cause, e.trigger, e.s, e.time_s
        );
    }
}

#[cfg(feature = "ablation")]
#[path = "support/ablation_env.rs"]
mod ablation_env;

fn main() {
    #[cfg(feature = "ablation")]
    ablation_env::apply();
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
        detector: std::env::var("PROBE_DETECTOR")
            .is_ok()
            .then(|| RowEndDetector::new(RowEndConfig::default())),
        in_row: true,
        speed: (Instant::ZERO, 0.0),
        scan: None,
    };
    match run_field_with(&field, &RunOptions::new(pipeline, seed), &mut probe) {
        Ok(r) => println!(
            "overshoots {:?} turns {:?}",
            r.end_of_row_overshoot_m.lanes, r.turns
        ),
        Err(e) => println!("{e}"),
    }
}
