//! Prints a run's trace around a distance: `trace SCENARIO PIPELINE SEED FROM TO [RATE]`.
use row_sim::{run, PipelineName, RunOptions};

fn main() {
    let a: Vec<String> = std::env::args().collect();
    let mut spec = row_sim::scenario(&a[1]).unwrap();
    if let Some(r) = a.get(6) {
        spec.lidar.rate = r.parse().unwrap();
    }
    let p = PipelineName::parse(&a[2]).unwrap();
    let seed: u64 = a[3].parse().unwrap();
    let (from, to): (f32, f32) = (a[4].parse().unwrap(), a[5].parse().unwrap());
    let r = run(
        &spec,
        &RunOptions {
            record_trace: true,
            ..RunOptions::new(p, seed)
        },
    )
    .unwrap();
    for t in r.trace.unwrap().iter().filter(|t| t.s >= from && t.s <= to) {
        println!(
            "t={:.2} s={:.2} cte T{:+.3} M{:+.3} E{:+.3} | h T{:+.1} M{:+.1} E{:+.1} | lw T{:.2} E{:.2} v{}{} w={:+.2} ref{:+.1}",
            t.t, t.s, t.cte_true, t.cte_measured, t.cte_estimate,
            t.heading_true.to_degrees(), t.heading_measured.to_degrees(), t.heading_estimate.to_degrees(),
            t.lane_width_true, t.lane_width_estimate, t.valid_left as u8, t.valid_right as u8, t.yaw_rate_command, t.reference_heading.to_degrees()
        );
    }
    for e in &r.events {
        println!("{e:?}");
    }
}
