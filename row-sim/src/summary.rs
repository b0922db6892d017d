//! The paper-style table: per scenario, rate and pipeline, the distance, the
//! interventions by cause, metres per intervention and the accuracy figures,
//! summed or averaged over seeds.

use serde::Serialize;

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
    let mut rows: Vec<SummaryRow> = Vec::new();
    for r in results {
        let idx = rows.iter().position(|row| {
            row.scenario == r.scenario && row.pipeline == r.pipeline && row.rate_hz == r.rate_hz
        });
        let row = match idx {
            Some(i) => &mut rows[i],
            None => {
                rows.push(SummaryRow {
                    scenario: r.scenario.clone(),
                    pipeline: r.pipeline.clone(),
                    rate_hz: r.rate_hz,
                    runs: 0,
                    distance_m: 0.0,
                    interventions: Interventions::default(),
                    end_of_lane: 0,
                    distance_per_intervention_m: None,
                    rmse_d_left: 0.0,
                    rmse_d_right: 0.0,
                    rmse_heading_deg: 0.0,
                    lane_width_within_5cm: 0.0,
                    sim_seconds: 0.0,
                    wall_seconds: 0.0,
                });
                rows.last_mut().expect("just pushed")
            }
        };
        row.runs += 1;
        row.distance_m += r.distance_m;
        row.interventions.merge(&r.interventions);
        row.end_of_lane += r.end_of_lane;
        row.rmse_d_left += r.rmse.d_left;
        row.rmse_d_right += r.rmse.d_right;
        row.rmse_heading_deg += r.rmse.heading_deg;
        row.lane_width_within_5cm += r.lane_width_within_5cm;
        row.sim_seconds += r.sim_seconds;
        row.wall_seconds += r.wall_seconds;
    }
    for row in &mut rows {
        let n = f64::from(row.runs.max(1));
        row.rmse_d_left /= n;
        row.rmse_d_right /= n;
        row.rmse_heading_deg /= n;
        row.lane_width_within_5cm /= n;
        let total = row.interventions.total;
        row.distance_per_intervention_m = (total > 0).then(|| row.distance_m / f64::from(total));
    }
    rows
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
