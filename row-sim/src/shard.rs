//! Splitting a trial's run list into shards for several machines.
//!
//! Shard `K` of `N` is a fixed subset of a [`Plan`]'s runs: the runs are
//! dealt in plan order, each to the shard with the least expected simulated
//! time so far (the lowest-numbered on a tie). Every process that knows the
//! plan and `N` computes the same split without talking to the others, the
//! shards' expected times differ by at most one run's, and since the runs of
//! one scenario and pipeline are dealt round the shards in turn, each shard
//! gets a share of every scenario and pipeline (so a pipeline that computes
//! more per scan slows every shard alike).

use std::cmp::Reverse;
use std::collections::BinaryHeap;

use crate::field_file::FieldSpec;
use crate::trial::{Plan, MAX_RUNS};

/// Most shards a trial may be split into (as many as it may have runs).
pub const MAX_SHARDS: u64 = MAX_RUNS;

/// One of `count` slices of a trial.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct Shard {
    /// Which slice, `0..count`.
    pub index: u64,
    /// How many slices.
    pub count: u64,
}

/// Why a shard is not one.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum ShardError {
    /// Not `K/N` with two whole numbers.
    Syntax(String),
    /// `N` is 0 or more than [`MAX_SHARDS`].
    Count(u64),
    /// `K` is not below `N`.
    Index {
        /// K.
        index: u64,
        /// N.
        count: u64,
    },
}

impl core::fmt::Display for ShardError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            ShardError::Syntax(s) => write!(
                f,
                "{s:?} is not a shard: write K/N with whole numbers, 0 <= K < N (or `auto`)"
            ),
            ShardError::Count(n) => write!(
                f,
                "a trial cannot be split into {n} shards: the count must be 1 to {MAX_SHARDS}"
            ),
            ShardError::Index { index, count } => write!(
                f,
                "shard {index}/{count} does not exist: the shards of {count} are 0 to {}",
                count.saturating_sub(1)
            ),
        }
    }
}

impl std::error::Error for ShardError {}

impl Shard {
    /// The whole trial as one shard.
    pub const WHOLE: Shard = Shard { index: 0, count: 1 };

    /// Shard `index` of `count`, checked.
    pub fn new(index: u64, count: u64) -> Result<Shard, ShardError> {
        if count == 0 || count > MAX_SHARDS {
            return Err(ShardError::Count(count));
        }
        if index >= count {
            return Err(ShardError::Index { index, count });
        }
        Ok(Shard { index, count })
    }

    /// Parses `K/N`.
    pub fn parse(text: &str) -> Result<Shard, ShardError> {
        let syntax = || ShardError::Syntax(text.to_string());
        let (k, n) = text.split_once('/').ok_or_else(syntax)?;
        let k: u64 = k.trim().parse().map_err(|_| syntax())?;
        let n: u64 = n.trim().parse().map_err(|_| syntax())?;
        Shard::new(k, n)
    }
}

impl core::fmt::Display for Shard {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        write!(f, "{}/{}", self.index, self.count)
    }
}

/// Simulated time a run of `spec` is expected to take, milliseconds: its
/// lanes driven end to end at the commanded speed, with the headland of
/// every turn. (Interventions, stalls and resets make the real time differ;
/// this only weighs the runs against each other.)
pub fn expected_sim_ms(spec: &FieldSpec) -> u64 {
    let lanes = f64::from(spec.lanes.max(1));
    let lane = f64::from(spec.length.max(0.0));
    let turns = (lanes - 1.0) * 2.0 * f64::from(spec.headland.max(0.0));
    let speed = f64::from(spec.robot.speed);
    let seconds = if speed > 0.0 {
        (lanes * lane + turns) / speed
    } else {
        0.0
    };
    // At least a millisecond, so that runs of an empty field still spread.
    // The cast saturates for absurd values; fields are validated far below.
    ((seconds * 1000.0).round() as u64).max(1)
}

/// The shard of every run of `plan` split `count` ways, in plan order (see
/// the module docs). `count` must be at least 1.
pub fn assignment<'p>(plan: &'p Plan<'_>, count: u64) -> impl Iterator<Item = u64> + 'p {
    let weights: Vec<u64> = plan.specs().iter().map(expected_sim_ms).collect();
    let per_spec = plan.runs_per_spec();
    // Only the `count.min(runs)` first shards ever get a run: the others
    // would take the next runs only after these, and there are no more.
    let used = count.clamp(1, plan.len() as u64);
    let mut load: BinaryHeap<Reverse<(u64, u64)>> = (0..used).map(|k| Reverse((0, k))).collect();
    (0..plan.len()).map(move |k| {
        let weight = weights.get(k / per_spec.max(1)).copied().unwrap_or(1);
        match load.pop() {
            Some(Reverse((l, shard))) => {
                load.push(Reverse((l.saturating_add(weight), shard)));
                shard
            }
            None => 0,
        }
    })
}

/// The runs (plan indices, ascending) of `shard`.
pub fn shard_runs(plan: &Plan<'_>, shard: Shard) -> Vec<usize> {
    assignment(plan, shard.count)
        .enumerate()
        .filter_map(|(k, s)| (s == shard.index).then_some(k))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use row_core::PipelineName;

    #[test]
    fn shards_parse_and_refuse_what_is_not_one() {
        assert_eq!(Shard::parse("2/5"), Ok(Shard { index: 2, count: 5 }));
        assert_eq!(Shard::parse("0/1"), Ok(Shard::WHOLE));
        assert_eq!(
            Shard::parse("5/5"),
            Err(ShardError::Index { index: 5, count: 5 })
        );
        assert_eq!(Shard::parse("0/0"), Err(ShardError::Count(0)));
        for bad in ["", "3", "a/b", "-1/4", "1/", "/4", "1/2/3"] {
            assert!(
                matches!(Shard::parse(bad), Err(ShardError::Syntax(_))),
                "{bad}"
            );
        }
        assert!(ShardError::Index { index: 5, count: 5 }
            .to_string()
            .contains("0 to 4"));
    }

    #[test]
    fn every_run_is_in_exactly_one_shard_and_the_shards_are_balanced() {
        let specs = crate::suite::paper_suite();
        let pipelines = [PipelineName::Pl, PipelineName::PlEkf, PipelineName::Robust];
        let plan = Plan::new(&specs, &pipelines, 7).unwrap();
        let weights: Vec<u64> = specs.iter().map(expected_sim_ms).collect();
        let biggest = *weights.iter().max().unwrap();
        for count in [1u64, 2, 3, 7, 16, 300, 1000] {
            let mut seen = vec![0u32; plan.len()];
            let mut loads = vec![0u64; count as usize];
            for index in 0..count {
                let runs = shard_runs(&plan, Shard::new(index, count).unwrap());
                for k in runs {
                    seen[k] += 1;
                    loads[index as usize] += weights[k / (pipelines.len() * 7)];
                }
            }
            assert!(seen.iter().all(|&n| n == 1), "{count} shards");
            let used = &loads[..(count as usize).min(plan.len())];
            let (lo, hi) = (used.iter().min().unwrap(), used.iter().max().unwrap());
            assert!(hi - lo <= biggest, "{count} shards: {lo}..{hi}");
        }
    }

    #[test]
    fn the_split_weighs_time_not_count() {
        // Three long runs, then three a tenth as long: the shard that got two
        // long ones gets no short one.
        let mut long = crate::suite::lane_a();
        long.length = 300.0;
        let mut short = crate::suite::lane_a();
        short.length = 30.0;
        let specs = [long, short];
        let plan = Plan::new(&specs, &[PipelineName::Pl], 3).unwrap();
        let a = shard_runs(&plan, Shard::new(0, 2).unwrap());
        let b = shard_runs(&plan, Shard::new(1, 2).unwrap());
        assert_eq!(a, [0, 2]);
        assert_eq!(b, [1, 3, 4, 5]);
        // The same split every time.
        assert_eq!(a, shard_runs(&plan, Shard::new(0, 2).unwrap()));
    }

    #[test]
    fn the_expected_time_follows_length_lanes_and_speed() {
        let a = crate::suite::lane_a();
        let ms = expected_sim_ms(&a);
        let want = f64::from(a.length) / f64::from(a.robot.speed) * 1000.0;
        assert!((ms as f64 - want).abs() <= 1.0, "{ms} {want}");
        let field = crate::suite::field_serpentine();
        assert!(expected_sim_ms(&field) > 9 * expected_sim_ms(&crate::suite::lane_a()) / 3);
        let mut stopped = a.clone();
        stopped.robot.speed = 0.0;
        assert_eq!(expected_sim_ms(&stopped), 1);
    }
}
