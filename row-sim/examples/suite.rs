//! Runs the paper suite and prints the table, for calibration:
//! `cargo run --release -p row-sim --example suite -- [SEEDS] [SCENARIO...]`.

use row_sim::{format_table, jobs, paper_suite, run_trial, summarize, PipelineName};

fn main() {
    let mut args = std::env::args().skip(1);
    let seeds: u64 = args.next().and_then(|s| s.parse().ok()).unwrap_or(3);
    let only: Vec<String> = args.collect();
    let suite: Vec<_> = paper_suite()
        .into_iter()
        .filter(|s| {
            only.is_empty()
                || only
                    .iter()
                    .any(|o| *o == s.name || format!("{}@{}", s.name, s.lidar.rate) == *o)
        })
        .collect();
    // SET="key=value;key=value" overrides top-level keys of every scenario.
    let suite: Vec<_> = match std::env::var("SET") {
        Ok(set) => suite
            .into_iter()
            .map(|s| {
                let mut table: toml::Table = toml::from_str(&toml::to_string(&s).unwrap()).unwrap();
                for kv in set.split(';').filter(|kv| !kv.is_empty()) {
                    let extra: toml::Table = toml::from_str(kv).unwrap();
                    for (k, v) in extra {
                        table.insert(k, v);
                    }
                }
                row_sim::FieldSpec::from_toml_str(&toml::to_string(&table).unwrap()).unwrap()
            })
            .collect(),
        Err(_) => suite,
    };
    let jobs = jobs(&suite, PipelineName::ALL, seeds);
    let wall = std::time::Instant::now();
    let results = run_trial(&jobs, 0, |p| {
        if let Some(r) = p.result {
            eprint!(
                "\r{}/{} {} {} {}   ",
                p.done, p.total, r.scenario, r.pipeline, r.seed
            );
        }
    });
    eprintln!();
    let ok: Vec<_> = results.into_iter().filter_map(Result::ok).collect();
    if std::env::var("EVENTS").is_ok() {
        for r in &ok {
            for e in &r.events {
                println!(
                    "{} {} {} {:.0}Hz s={:.1} {:?} {:?} err={:?}",
                    r.scenario,
                    r.pipeline,
                    r.seed,
                    r.rate_hz,
                    e.s,
                    e.trigger,
                    e.cause,
                    e.estimate_error.map(|e| (e.cte, e.heading.to_degrees()))
                );
            }
        }
    }
    print!("{}", format_table(&summarize(&ok)));
    let sim: f64 = ok.iter().map(|r| r.sim_seconds).sum();
    let cpu: f64 = ok.iter().map(|r| r.wall_seconds).sum();
    println!(
        "wall {:.1} s, {:.0} sim s per core-second",
        wall.elapsed().as_secs_f64(),
        sim / cpu.max(1e-9)
    );
}
