//! [`RunInfo`]: how a recorded run's follower was configured, kept in the
//! metadata of the `/row_estimate` channel so that a replay can set up the
//! same follower (and so reproduce the run exactly).

use std::collections::BTreeMap;

use row_core::FollowerConfig;

/// The follower settings of a recorded run.
#[derive(Clone, Debug, PartialEq)]
pub struct RunInfo {
    /// Pipeline name (`pl`, `pl-ekf`).
    pub pipeline: String,
    /// Nominal lane width the follower was configured for, metres.
    pub lane_width: f32,
    /// Commanded forward speed, m/s.
    pub speed: f32,
    /// Where the run came from (`sim lane-a seed 0`, `drive`), free text.
    pub source: String,
}

const PIPELINE: &str = "rowfollow.pipeline";
const LANE_WIDTH: &str = "rowfollow.lane_width";
const SPEED: &str = "rowfollow.speed";
const SOURCE: &str = "rowfollow.source";

impl RunInfo {
    /// The info of a follower built from `config` for `pipeline`.
    pub fn new(pipeline: &str, config: &FollowerConfig, source: &str) -> Self {
        RunInfo {
            pipeline: pipeline.to_owned(),
            lane_width: config.finder.nominal_lane_width,
            speed: config.speed,
            source: source.to_owned(),
        }
    }

    /// As channel metadata. Numbers are written in Rust's shortest
    /// round-tripping form, so they read back bit for bit.
    pub fn to_metadata(&self) -> BTreeMap<String, String> {
        BTreeMap::from([
            (PIPELINE.to_owned(), self.pipeline.clone()),
            (LANE_WIDTH.to_owned(), self.lane_width.to_string()),
            (SPEED.to_owned(), self.speed.to_string()),
            (SOURCE.to_owned(), self.source.clone()),
        ])
    }

    /// From channel metadata; `None` unless pipeline, lane width and speed
    /// are there and the numbers parse.
    pub fn from_metadata(m: &BTreeMap<String, String>) -> Option<Self> {
        Some(RunInfo {
            pipeline: m.get(PIPELINE)?.clone(),
            lane_width: m.get(LANE_WIDTH)?.parse().ok()?,
            speed: m.get(SPEED)?.parse().ok()?,
            source: m.get(SOURCE).cloned().unwrap_or_default(),
        })
    }

    /// `base` with this run's lane width and speed.
    pub fn apply(&self, base: FollowerConfig) -> FollowerConfig {
        let mut c = FollowerConfig::for_lane_width(self.lane_width);
        c.speed = self.speed;
        FollowerConfig {
            finder: c.finder,
            speed: c.speed,
            ..base
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn metadata_round_trips() {
        let info = RunInfo {
            pipeline: "pl-ekf".into(),
            lane_width: 0.7612345,
            speed: 0.7,
            source: "sim lane-a seed 3".into(),
        };
        assert_eq!(RunInfo::from_metadata(&info.to_metadata()), Some(info));
        assert_eq!(RunInfo::from_metadata(&BTreeMap::new()), None);
    }
}
