//! The paper-style table: per scenario, rate and pipeline, the distance, the
//! interventions by cause, metres per intervention and the accuracy figures,
//! summed or averaged over seeds.

use std::collections::HashMap;

use serde::Serialize;
use xsum::{Xsum, XsumSmall};

use crate::run_data::RunResult;
use crate::scoring::Interventions;

/// One row of the table.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct SummaryRow {
    /// Scenario name.
    pub scenario: String,
    /// Pipeline name.
    pub pipeline: String,
    /// LiDAR rate, Hz.
    pub rate_hz: f32,
    /// Runs summed.
    pub runs: u32,
    /// Autonomous distance, metres.
    pub distance_m: f64,
    /// Interventions by cause.
    pub interventions: Interventions,
    /// Lanes finished.
    pub end_of_lane: u32,
    /// Distance per intervention, metres (`None` without interventions).
    pub distance_per_intervention_m: Option<f64>,
    /// Mean RMSE of d_left, metres.
    pub rmse_d_left: f64,
    /// Mean RMSE of d_right, metres.
    pub rmse_d_right: f64,
    /// Mean RMSE of the heading, degrees.
    pub rmse_heading_deg: f64,
    /// Mean fraction of lane widths within 5 cm.
    pub lane_width_within_5cm: f64,
    /// Simulated seconds.
    pub sim_seconds: f64,
    /// Wall seconds.
    pub wall_seconds: f64,
}

/// Groups results by (scenario, rate, pipeline) in order of first appearance.
pub fn summarize(results: &[RunResult]) -> Vec<SummaryRow> {
    let mut summary = Summary::new();
    for (k, r) in results.iter().enumerate() {
        summary.add(k, r);
    }
    summary.rows()
}

/// A sum of `f64` values rounded once, at the end: the same bits whatever
/// the order the values came in, so that a trial split into shards and
/// merged sums to exactly what one process sums to.
#[derive(Default)]
struct ExactSum(XsumSmall);

impl ExactSum {
    fn add(&mut self, value: f64) {
        self.0.add(value);
    }

    /// The correctly rounded sum; `+ 0.0` turns the empty sum's `-0.0`
    /// into the `0.0` a sum of non-negative figures prints as.
    fn value(&mut self) -> f64 {
        self.0.sum() + 0.0
    }
}

/// What one row of the table sums.
#[derive(Default)]
struct RowSums {
    /// The smallest run index added: rows are listed in this order.
    first: usize,
    runs: u32,
    distance_m: ExactSum,
    interventions: Interventions,
    end_of_lane: u32,
    rmse_d_left: ExactSum,
    rmse_d_right: ExactSum,
    rmse_heading_deg: ExactSum,
    lane_width_within_5cm: ExactSum,
    sim_seconds: ExactSum,
    wall_seconds: ExactSum,
}

/// The table, accumulated one run at a time: memory grows with the rows
/// (scenario × rate × pipeline), never with the runs, and the figures do
/// not depend on the order runs are added in (sums are exact until
/// rounded once), so a trial streamed from shards in any order gives the
/// table of one process, bit for bit.
#[derive(Default)]
pub struct Summary {
    rows: Vec<RowSums>,
    keys: Vec<(String, String, u32)>,
    index: HashMap<(String, String, u32), usize>,
    runs: u64,
    sim_seconds: ExactSum,
    wall_seconds: ExactSum,
}

impl core::fmt::Debug for Summary {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.debug_struct("Summary")
            .field("rows", &self.rows.len())
            .field("runs", &self.runs)
            .finish()
    }
}

impl Summary {
    /// No run yet.
    pub fn new() -> Self {
        Self::default()
    }

    /// Adds run `k` (its index in the trial's run list: the rows come out
    /// in the order of their first run, as [`summarize`] lists them).
    pub fn add(&mut self, k: usize, r: &RunResult) {
        let key = (r.scenario.clone(), r.pipeline.clone(), r.rate_hz.to_bits());
        let i = match self.index.get(&key) {
            Some(&i) => i,
            None => {
                let i = self.rows.len();
                self.rows.push(RowSums {
                    first: k,
                    ..RowSums::default()
                });
                self.keys.push(key.clone());
                self.index.insert(key, i);
                i
            }
        };
        self.runs += 1;
        self.sim_seconds.add(r.sim_seconds);
        self.wall_seconds.add(r.wall_seconds);
        let Some(row) = self.rows.get_mut(i) else {
            return;
        };
        row.first = row.first.min(k);
        row.runs += 1;
        row.distance_m.add(r.distance_m);
        row.interventions.merge(&r.interventions);
        row.end_of_lane += r.end_of_lane;
        row.rmse_d_left.add(r.rmse.d_left);
        row.rmse_d_right.add(r.rmse.d_right);
        row.rmse_heading_deg.add(r.rmse.heading_deg);
        row.lane_width_within_5cm.add(r.lane_width_within_5cm);
        row.sim_seconds.add(r.sim_seconds);
        row.wall_seconds.add(r.wall_seconds);
    }

    /// Runs added.
    pub fn runs(&self) -> u64 {
        self.runs
    }

    /// Simulated seconds of every run added.
    pub fn sim_seconds(&mut self) -> f64 {
        self.sim_seconds.value()
    }

    /// Wall seconds the runs added took, summed.
    pub fn wall_seconds(&mut self) -> f64 {
        self.wall_seconds.value()
    }

    /// The rows so far, in order of their first run.
    pub fn rows(&mut self) -> Vec<SummaryRow> {
        let mut order: Vec<usize> = (0..self.rows.len()).collect();
        order.sort_by_key(|&i| self.rows.get(i).map_or(usize::MAX, |r| r.first));
        let mut out = Vec::with_capacity(order.len());
        for i in order {
            let (Some(row), Some((scenario, pipeline, rate))) =
                (self.rows.get_mut(i), self.keys.get(i))
            else {
                continue;
            };
            let n = f64::from(row.runs.max(1));
            let distance_m = row.distance_m.value();
            let total = row.interventions.total;
            out.push(SummaryRow {
                scenario: scenario.clone(),
                pipeline: pipeline.clone(),
                rate_hz: f32::from_bits(*rate),
                runs: row.runs,
                distance_m,
                interventions: row.interventions,
                end_of_lane: row.end_of_lane,
                distance_per_intervention_m: (total > 0).then(|| distance_m / f64::from(total)),
                rmse_d_left: row.rmse_d_left.value() / n,
                rmse_d_right: row.rmse_d_right.value() / n,
                rmse_heading_deg: row.rmse_heading_deg.value() / n,
                lane_width_within_5cm: row.lane_width_within_5cm.value() / n,
                sim_seconds: row.sim_seconds.value(),
                wall_seconds: row.wall_seconds.value(),
            });
        }
        out
    }
}

/// The table as text, one line per row, with a header.
pub fn format_table(rows: &[SummaryRow]) -> String {
    let mut out = String::new();
    out.push_str(&format!(
        "{:<12} {:>5} {:<7} {:>4} {:>9} {:>5} {:>5} {:>5} {:>5} {:>5} {:>4} {:>9} {:>7} {:>7} {:>7} {:>6}\n",
        "scenario", "Hz", "pipe", "runs", "dist_m", "bad", "ctrl", "gap", "perc", "total", "end",
        "m/interv", "rmse_dl", "rmse_dr", "rmse_h°", "lw5cm"
    ));
    for r in rows {
        let i = &r.interventions;
        let mpi = r
            .distance_per_intervention_m
            .map_or("-".to_string(), |v| format!("{v:.1}"));
        out.push_str(&format!(
            "{:<12} {:>5} {:<7} {:>4} {:>9.1} {:>5} {:>5} {:>5} {:>5} {:>5} {:>4} {:>9} {:>7.3} {:>7.3} {:>7.2} {:>6.3}\n",
            r.scenario,
            r.rate_hz,
            r.pipeline,
            r.runs,
            r.distance_m,
            i.bad_start,
            i.control,
            i.gap,
            i.perception,
            i.total,
            r.end_of_lane,
            mpi,
            r.rmse_d_left,
            r.rmse_d_right,
            r.rmse_heading_deg,
            r.lane_width_within_5cm
        ));
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scoring::Rmse;

    fn result(scenario: &str, pipeline: &str, seed: u64, distance_m: f64) -> RunResult {
        let mut interventions = Interventions::default();
        for _ in 0..seed % 3 {
            interventions.add(crate::scoring::Cause::Gap);
        }
        RunResult {
            scenario: scenario.into(),
            pipeline: pipeline.into(),
            seed,
            rate_hz: 40.0,
            speed_mps: 0.7,
            distance_m,
            interventions,
            end_of_lane: 1,
            distance_per_intervention_m: None,
            rmse: Rmse {
                d_left: 0.01 * seed as f64 + 0.1,
                d_right: 0.3 / (seed as f64 + 1.0),
                heading_deg: 1.0 / 3.0 + seed as f64,
            },
            lane_width_within_5cm: 0.7 + 1e-17 * seed as f64,
            sim_seconds: 300.0 + 0.1 * seed as f64,
            wall_seconds: 0.0,
            scans: 0,
            lanes_completed: 1,
            turns: Default::default(),
            turn_seconds: Vec::new(),
            end_of_row_overshoot_m: Default::default(),
            row_ends_early: 0,
            events: Vec::new(),
            stopped: None,
            fre: None,
            trace: None,
        }
    }

    #[test]
    fn the_table_does_not_depend_on_the_order_runs_come_in() {
        // Values whose naive sums differ with the order.
        let mut runs = Vec::new();
        for (i, scenario) in ["lane-a", "es1"].iter().enumerate() {
            for pipeline in ["pl", "robust"] {
                for seed in 0..40u64 {
                    let d = [1e16, 1.0, -1e16, 0.1, 219.99999999][(seed % 5) as usize];
                    runs.push(result(scenario, pipeline, seed, d + i as f64));
                }
            }
        }
        let in_order = summarize(&runs);
        assert_eq!(in_order.len(), 4);
        assert_eq!(in_order[0].scenario, "lane-a");
        assert_eq!(in_order[3].pipeline, "robust");
        assert_eq!(in_order[0].runs, 40);
        // Reversed and interleaved, with each run's index kept.
        let mut summary = Summary::new();
        let mut order: Vec<usize> = (0..runs.len()).rev().collect();
        order.rotate_left(37);
        for k in order {
            summary.add(k, &runs[k]);
        }
        assert_eq!(summary.runs(), runs.len() as u64);
        let shuffled = summary.rows();
        assert_eq!(shuffled, in_order);
        assert_eq!(format_table(&shuffled), format_table(&in_order));
        // The naive sum in this order is not the exact one.
        let naive: f64 = runs[..40].iter().map(|r| r.distance_m).sum();
        let exact = in_order[0].distance_m;
        assert_ne!(naive, exact);
        assert!(format_table(&in_order).contains("lane-a"));
    }

    #[test]
    fn an_empty_sum_prints_as_zero() {
        let mut r = result("lane-a", "pl", 0, 0.0);
        r.rmse = Rmse::default();
        r.lane_width_within_5cm = 0.0;
        let rows = summarize(&[r]);
        let table = format_table(&rows);
        assert!(!table.contains("-0.0"), "{table}");
        assert_eq!(rows[0].distance_m.to_bits(), 0.0f64.to_bits());
    }
}
