//! Drive a whole field: every lane, with the headland turns between them.
//!
//! Above any pipeline sits row-core's field layer (`FieldFollower`): it
//! tells when the rows end, turns in the headland by the field's pattern
//! (every lane in turn, or Field Robot Event patterns that skip lanes) and
//! hands the next lane to the follower. [`row_sim::run_field`] drives a
//! generated field of several lanes that way and scores it: lanes completed,
//! turns done or failed and how long each took, how far past the last plant
//! each row end was found, and the interventions (a wrong lane entered or a
//! plant touched during a turn counts as one, cause `turn`). The field suite
//! ([`row_sim::field_suite`]) holds whole fields to try; a field file with
//! `lanes`, `headland` and `pattern` keys makes your own.
//!
//! ```text
//! cargo run --release -p row-sim --example whole_field -- [FIELD] [PIPELINE] [SEED]
//! ```
//!
//! Defaults: `field-skips`, `robust`, seed 0. Without a field name that
//! exists, the names of the field suite are listed.

use row_sim::{field_suite, run_field, Field, PipelineName, RunOptions};

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let name = args.first().map_or("field-skips", String::as_str);
    let suite = field_suite();
    let Some(spec) = suite.iter().find(|s| s.name == name) else {
        let names: Vec<&str> = suite.iter().map(|s| s.name.as_str()).collect();
        fail(&format!(
            "unknown field {name} (known: {})",
            names.join(", ")
        ))
    };
    let pipeline = args.get(1).map_or(PipelineName::Robust, |p| {
        PipelineName::parse(p).unwrap_or_else(|e| fail(&e.to_string()))
    });
    let seed: u64 = args.get(2).map_or(0, |s| {
        s.parse()
            .unwrap_or_else(|_| fail("the seed must be a whole number"))
    });

    spec.validate().unwrap_or_else(|e| fail(&e.to_string()));
    let field = Field::generate(spec, seed);
    let result = run_field(&field, &RunOptions::new(pipeline, seed))
        .unwrap_or_else(|e| fail(&e.to_string()));

    println!(
        "{} with {pipeline} (seed {seed}): {} of {} lanes completed, {:.0} m driven in {:.0} s",
        result.scenario, result.lanes_completed, spec.lanes, result.distance_m, result.sim_seconds
    );
    let turns: Vec<String> = result
        .turn_seconds
        .iter()
        .map(|t| format!("{t:.1} s"))
        .collect();
    println!(
        "turns: {} done, {} failed; times {}",
        result.turns.done,
        result.turns.failed,
        turns.join(", ")
    );
    let ends: Vec<String> = result
        .end_of_row_overshoot_m
        .lanes
        .iter()
        .map(|m| format!("{m:+.2}"))
        .collect();
    println!(
        "row ends found past the last plant (m): {}; {} declared early",
        ends.join(" "),
        result.row_ends_early
    );
    let n = &result.interventions;
    println!(
        "interventions: {} (turn {}, bad start {}, gap {}, perception {}, control {})",
        n.total, n.turn, n.bad_start, n.gap, n.perception, n.control
    );
    for e in &result.events {
        println!(
            "  at {:5.1} s, ({:.1}, {:.1}) m: {:?}, cause {:?}",
            e.time_s, e.x, e.y, e.trigger, e.cause
        );
    }
}

/// Prints `message` and exits with status 2 (bad input).
fn fail(message: &str) -> ! {
    eprintln!("whole_field: {message}");
    std::process::exit(2)
}
