//! Drive one lane of the simulated corn field and see how it went.
//!
//! A field file ([`row_sim::FieldSpec`]) and a seed make a field; [`row_sim::run`]
//! puts the simulated robot down at the start of the lane, lets row-hal's
//! `Navigator` drive it with a named row-core pipeline on the simulated
//! LiDAR, gyro and wheel odometry, and scores the run the reference paper's
//! way: every time the body touched a stalk, left the lane or turned more
//! than 45° to the rows, an operator carried it on (an intervention, tagged
//! with its cause). The paper's scenarios are built in
//! ([`row_sim::scenario`]); a field file of your own loads with
//! [`row_sim::FieldSpec::from_toml_str`].
//!
//! ```text
//! cargo run --release -p row-sim --example drive_lane -- [SCENARIO[@HZ]] [PIPELINE] [SEED]
//! cargo run --release -p row-sim --example drive_lane -- lane-b@10 pl-ekf 3
//! ```
//!
//! Defaults: `lane-b`, `robust`, seed 0. `@HZ` runs the LiDAR at another rate.

use row_sim::{run, scenario, PipelineName, RunOptions, SCENARIOS};

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let arg = |k: usize, default: &str| args.get(k).cloned().unwrap_or_else(|| default.into());
    let named = arg(0, "lane-b");
    let (name, rate) = match named.split_once('@') {
        Some((n, r)) => (n.to_string(), Some(r)),
        None => (named.clone(), None),
    };
    let Some(spec) = scenario(&name) else {
        fail(&format!(
            "unknown scenario {name} (known: {})",
            SCENARIOS.join(", ")
        ))
    };
    let pipeline = PipelineName::parse(&arg(1, "robust")).unwrap_or_else(|e| fail(&e.to_string()));
    let seed: u64 = arg(2, "0")
        .parse()
        .unwrap_or_else(|_| fail("the seed must be a whole number"));
    let mut options = RunOptions::new(pipeline, seed);
    if let Some(rate) = rate {
        let hz = rate.parse().unwrap_or_else(|_| {
            fail(&format!(
                "the rate after @ must be a number of Hz, not {rate}"
            ))
        });
        options.rate_hz = Some(hz);
    }

    let result = run(&spec, &options).unwrap_or_else(|e| fail(&e.to_string()));

    println!(
        "{} with {} (seed {seed}, {} Hz, {} m/s): {:.1} m driven in {:.0} s",
        result.scenario,
        result.pipeline,
        result.rate_hz,
        result.speed_mps,
        result.distance_m,
        result.sim_seconds
    );
    let n = &result.interventions;
    println!(
        "interventions: {} (bad start {}, gap {}, perception {}, control {})",
        n.total, n.bad_start, n.gap, n.perception, n.control
    );
    match result.distance_per_intervention_m {
        Some(d) => println!("distance per intervention: {d:.1} m"),
        None => println!("no intervention"),
    }
    println!(
        "estimate RMSE: left row {:.3} m, right row {:.3} m, heading {:.2}°",
        result.rmse.d_left, result.rmse.d_right, result.rmse.heading_deg
    );
    for e in &result.events {
        let carried = e
            .resumed_s
            .map_or("the run ended".into(), |s| format!("put down at {s:.1} m"));
        println!(
            "  at {:6.1} m ({:5.1} s): {:?}, cause {:?}; {carried}",
            e.s, e.time_s, e.trigger, e.cause
        );
    }
}

/// Prints `message` and exits with status 2 (bad input).
fn fail(message: &str) -> ! {
    eprintln!("drive_lane: {message}");
    std::process::exit(2)
}
