//! `row-follow trial merge PART...`: the results files of a trial's shards
//! (`trial --shard K/N --out PART`) as one trial.
//!
//! The parts must be of one build and one trial, shards of one split, and
//! together hold every run exactly once; then the table is the one the whole
//! trial run in one process prints, byte for byte (the table's sums do not
//! depend on the order the runs come in). Memory grows with the table, not
//! with the runs, except for `--json`, whose document holds every run.

use std::path::{Path, PathBuf};

use row_core::PipelineName;
use row_sim::shard::{assignment, Shard};
use row_sim::trial::Plan;
use row_sim::{format_table, FieldSpec, RunResult, Summary};

use super::output::note;
use super::trial_file::{self, Header, Writer};
use super::{results_json, CliError};

/// Arguments of `trial merge`.
#[derive(clap::Args, Debug)]
pub struct MergeArgs {
    /// The shards' `--out` files (plain or gzip), in any order.
    #[arg(required = true, value_name = "PART")]
    pub parts: Vec<PathBuf>,
    /// Write every run's results as one JSON document, in run order, as the
    /// whole trial's --json writes it (`-` for stdout).
    #[arg(long, value_name = "FILE")]
    pub json: Option<PathBuf>,
    /// Write the merged results file: the header of the whole trial, then
    /// every part's run lines.
    #[arg(long, value_name = "FILE.jsonl")]
    pub out: Option<PathBuf>,
}

/// Shards listed by name in the message about missing runs; the rest are
/// counted.
const SHARDS_NAMED: usize = 8;

/// Runs `trial merge`.
pub fn run(args: &MergeArgs) -> Result<(), CliError> {
    if let Some(out) = &args.out {
        if let Some(part) = args.parts.iter().find(|p| same_file(p, out)) {
            // Checked before anything is written or removed: the part stays.
            return Err(CliError::BadInput(format!(
                "--out {} is the part {}: the merged file would overwrite it; write it elsewhere",
                out.display(),
                part.display()
            )));
        }
    }
    let result = merge(args);
    if result.is_err() {
        if let Some(out) = &args.out {
            // A merged file that fails a check is not left looking whole.
            let _ = std::fs::remove_file(out);
        }
    }
    result
}

/// Whether two paths name one existing file.
fn same_file(a: &std::path::Path, b: &std::path::Path) -> bool {
    match (std::fs::canonicalize(a), std::fs::canonicalize(b)) {
        (Ok(a), Ok(b)) => a == b,
        _ => false,
    }
}

fn merge(args: &MergeArgs) -> Result<(), CliError> {
    let mut headers: Vec<Header> = Vec::with_capacity(args.parts.len());
    for path in &args.parts {
        let header = trial_file::read_header(path)?.ok_or_else(|| {
            CliError::BadInput(format!(
                "{} is empty: not a trial results file (did its shard start?)",
                path.display()
            ))
        })?;
        headers.push(header);
    }
    let (Some(first), Some(first_path)) = (headers.first(), args.parts.first()) else {
        return Err(CliError::BadInput(
            "trial merge needs at least one part".into(),
        ));
    };
    for (i, (header, path)) in headers.iter().zip(&args.parts).enumerate().skip(1) {
        if let Some(why) = trial_file::difference(first, header, false) {
            return Err(CliError::BadInput(format!(
                "{} {why} as {} is: merge the parts of one trial and build only",
                path.display(),
                first_path.display()
            )));
        }
        if let Some(j) = headers[..i].iter().position(|h| h.shard == header.shard) {
            return Err(CliError::BadInput(format!(
                "{} and {} are both shard {}: give each shard's file once",
                args.parts[j].display(),
                path.display(),
                header.shard
            )));
        }
    }
    let specs: Vec<FieldSpec> = first.trial.specs.clone();
    let pipelines = first
        .trial
        .pipelines
        .iter()
        .map(|p| {
            PipelineName::parse(p).map_err(|_| {
                CliError::BadInput(format!(
                    "{} names pipeline {p:?}, which this build does not know",
                    first_path.display()
                ))
            })
        })
        .collect::<Result<Vec<_>, _>>()?;
    let plan = Plan::new(&specs, &pipelines, first.trial.seeds)
        .ok()
        .filter(|p| p.len() as u64 == first.trial.runs)
        .ok_or_else(|| {
            CliError::BadInput(format!(
                "{}'s header does not describe {} runs: not a file `trial --out` wrote",
                first_path.display(),
                first.trial.runs
            ))
        })?
        .starting_at(first.trial.seed_start);
    let count = first.shard.count;
    // u32 per run: shards and parts number at most a million.
    let shard_of: Vec<u32> = assignment(&plan, count)
        .map(|s| u32::try_from(s).unwrap_or(u32::MAX))
        .collect();
    const NONE: u32 = u32::MAX;
    let mut owner: Vec<u32> = vec![NONE; plan.len()];

    let mut writer = match &args.out {
        Some(path) => Some(Writer::create(
            path,
            &Header {
                shard: Shard::WHOLE,
                shard_runs: first.trial.runs,
                ..first.clone()
            },
        )?),
        None => None,
    };
    let mut summary = Summary::new();
    let mut kept: Vec<(usize, RunResult)> = Vec::new();
    for (p, (path, header)) in args.parts.iter().zip(&headers).enumerate() {
        let part = u32::try_from(p).unwrap_or(NONE - 1);
        let mut add = |number: usize, line: trial_file::LineIn| -> Result<(), CliError> {
            let k = line.run;
            let at =
                |why: String| CliError::BadInput(format!("{} line {number} {why}", path.display()));
            if let Some(why) = trial_file::not_planned(&plan, k, &line.result) {
                return Err(at(why));
            }
            let in_shard = shard_of.get(k).map(|&s| u64::from(s));
            if in_shard != Some(header.shard.index) {
                return Err(at(format!(
                    "has run {k}, which is in shard {}/{count}, not in this part's shard {}",
                    in_shard.unwrap_or(0),
                    header.shard
                )));
            }
            if let Some(o) = owner.get_mut(k) {
                if *o != NONE {
                    let other = args.parts.get(*o as usize).map_or(Path::new("?"), |q| q);
                    return Err(CliError::BadInput(format!(
                        "the parts overlap: run {k} ({} {} seed {}) is in {} and again in {} line {number}",
                        line.result.scenario,
                        line.result.pipeline,
                        line.result.seed,
                        other.display(),
                        path.display()
                    )));
                }
                *o = part;
            }
            summary.add(k, &line.result);
            if let Some(w) = writer.as_mut() {
                w.write(&trial_file::run_line(k, &line.result)?)?;
            }
            if args.json.is_some() {
                kept.push((k, line.result));
            }
            Ok(())
        };
        trial_file::read_results(path, &mut add)?;
    }
    check_complete(&owner, &shard_of, count, &args.parts, &headers)?;

    let mut out = results_json::human_output(args.json.as_deref());
    out.text(&format_table(&summary.rows()))?;
    out.flush()?;
    note(format_args!(
        "merged {} runs ({:.0} simulated s) from {} part{} of {count}",
        summary.runs(),
        summary.sim_seconds(),
        args.parts.len(),
        if args.parts.len() == 1 { "" } else { "s" }
    ));
    if let Some(path) = &args.json {
        kept.sort_by_key(|(k, _)| *k);
        let results: Vec<RunResult> = kept.into_iter().map(|(_, r)| r).collect();
        results_json::write(path, &results)?;
    }
    Ok(())
}

/// Refuses a merge that misses runs, saying how many and of which shards.
fn check_complete(
    owner: &[u32],
    shard_of: &[u32],
    count: u64,
    parts: &[PathBuf],
    headers: &[Header],
) -> Result<(), CliError> {
    let mut missing: std::collections::BTreeMap<u32, u64> = Default::default();
    for (o, s) in owner.iter().zip(shard_of) {
        if *o == u32::MAX {
            *missing.entry(*s).or_default() += 1;
        }
    }
    if missing.is_empty() {
        return Ok(());
    }
    let total: u64 = missing.values().sum();
    let mut named: Vec<String> = missing
        .iter()
        .take(SHARDS_NAMED)
        .map(|(&s, n)| {
            let part = headers
                .iter()
                .position(|h| h.shard.index == u64::from(s))
                .and_then(|i| parts.get(i));
            match part {
                Some(path) => format!("{n} of shard {s}/{count} ({})", path.display()),
                None => format!("{n} of shard {s}/{count} (no part given)"),
            }
        })
        .collect();
    if missing.len() > SHARDS_NAMED {
        named.push(format!(
            "and runs of {} more shards",
            missing.len() - SHARDS_NAMED
        ));
    }
    Err(CliError::BadInput(format!(
        "the parts miss {total} of the trial's {} runs: {}",
        owner.len(),
        named.join(", ")
    )))
}
