//! The named pipelines (`pl`, `pl-ekf`): the CLI and the simulator build
//! followers by these names. Both stay faithful to the reference paper.

use crate::config_error::ConfigError;
use crate::estimator::{AnyEstimator, Ekf, Passthrough, RowState};
use crate::follower::{Follower, FollowerConfig};
use crate::guidance::VectorFieldGuidance;
use crate::pid::Pid;
use crate::row_finder::HistogramRowFinder;

/// A pipeline by name.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[non_exhaustive]
pub enum PipelineName {
    /// `pl`: the paper's row finder without a filter, guidance and PID.
    Pl,
    /// `pl-ekf`: the paper's full system.
    PlEkf,
}

/// The name is not a known pipeline.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct UnknownPipeline;

impl core::fmt::Display for UnknownPipeline {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.write_str("unknown pipeline (known: pl, pl-ekf)")
    }
}

impl PipelineName {
    /// Every named pipeline.
    pub const ALL: [PipelineName; 2] = [PipelineName::Pl, PipelineName::PlEkf];

    /// The name as the CLI and JSON spell it.
    pub const fn as_str(self) -> &'static str {
        match self {
            PipelineName::Pl => "pl",
            PipelineName::PlEkf => "pl-ekf",
        }
    }

    /// Parses `pl` or `pl-ekf`.
    pub fn parse(name: &str) -> Result<Self, UnknownPipeline> {
        PipelineName::ALL
            .into_iter()
            .find(|p| p.as_str() == name)
            .ok_or(UnknownPipeline)
    }
}

impl core::fmt::Display for PipelineName {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.write_str(self.as_str())
    }
}

impl core::str::FromStr for PipelineName {
    type Err = UnknownPipeline;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        PipelineName::parse(s)
    }
}

impl<const N: usize> Follower<N> {
    /// The follower of a named pipeline with `config`.
    pub fn for_pipeline(name: PipelineName, config: &FollowerConfig) -> Result<Self, ConfigError> {
        config.validate()?;
        let initial = RowState::centred(config.finder.nominal_lane_width);
        let estimator = match name {
            PipelineName::Pl => AnyEstimator::Passthrough(Passthrough::new(initial, config.ekf.r)),
            PipelineName::PlEkf => AnyEstimator::Ekf(Ekf::new(config.ekf, initial)?),
        };
        Ok(Follower::from_parts(
            HistogramRowFinder::new(config.finder)?,
            estimator,
            VectorFieldGuidance::new(config.guidance)?,
            Pid::new(config.pid)?,
            config.settings(),
        ))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_round_trip() {
        for p in PipelineName::ALL {
            assert_eq!(PipelineName::parse(p.as_str()), Ok(p));
        }
        assert_eq!(PipelineName::parse("PL"), Err(UnknownPipeline));
        assert_eq!("pl-ekf".parse::<PipelineName>(), Ok(PipelineName::PlEkf));
    }

    #[test]
    fn bad_config_is_refused() {
        let cfg = FollowerConfig {
            speed: f32::NAN,
            ..Default::default()
        };
        assert_eq!(
            Follower::<1081>::for_pipeline(PipelineName::Pl, &cfg).err(),
            Some(ConfigError { field: "speed" })
        );
    }
}
