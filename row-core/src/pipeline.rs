//! The registry of named pipelines: the CLI, the simulator, the replayer and
//! the drive configuration build followers by these names, and learn from the
//! registry what each needs and does.
//!
//! Adding a pipeline: its stage file(s) (a finder under `row_finder/`, an
//! estimator under `estimator/`, each with a variant in `AnyRowFinder` /
//! `AnyEstimator`), then one entry here — a variant of [`PipelineName`], its
//! line in [`PipelineName::ALL`] and its arms in `entry` and `stages`. Every
//! command that takes a pipeline picks it up from here.

use crate::config_error::ConfigError;
use crate::estimator::{AnyEstimator, Ekf, LaneFilter, LaneFilterConfig, Passthrough, RowState};
use crate::follower::{Follower, FollowerConfig};
use crate::guidance::VectorFieldGuidance;
use crate::pid::Pid;
use crate::row_finder::{
    AnyRowFinder, HistogramRowFinder, ParallelFinderConfig, ParallelRowFinder,
};

/// A pipeline by name.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[non_exhaustive]
pub enum PipelineName {
    /// `pl`: the paper's row finder without a filter, guidance and PID.
    Pl,
    /// `pl-ekf`: the paper's full system.
    PlEkf,
    /// `robust`: the parallel-rows finder and the lane filter, guidance and
    /// PID with curvature feed-forward.
    Robust,
}

/// What the registry knows of a pipeline.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct PipelineEntry {
    /// The name as the CLI and JSON spell it.
    pub name: &'static str,
    /// One line for `--help` and the docs.
    pub description: &'static str,
    /// Whether it fuses a gyro and wheel odometry (a robot without them runs
    /// [`fallback`](Self::fallback) instead).
    pub needs_motion_sensors: bool,
    /// The pipeline to run when the motion sensors are missing.
    pub fallback: PipelineName,
}

/// The name is not a known pipeline.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct UnknownPipeline;

impl core::fmt::Display for UnknownPipeline {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.write_str("unknown pipeline (known: ")?;
        for (i, p) in PipelineName::ALL.iter().enumerate() {
            if i > 0 {
                f.write_str(", ")?;
            }
            f.write_str(p.as_str())?;
        }
        f.write_str(")")
    }
}

impl PipelineName {
    /// Every registered pipeline, in the order tables list them.
    pub const ALL: &'static [PipelineName] =
        &[PipelineName::Pl, PipelineName::PlEkf, PipelineName::Robust];

    /// The registry entry.
    pub const fn entry(self) -> PipelineEntry {
        match self {
            PipelineName::Pl => PipelineEntry {
                name: "pl",
                description: "the reference paper's row finder, guidance and PID, no filter",
                needs_motion_sensors: false,
                fallback: PipelineName::Pl,
            },
            PipelineName::PlEkf => PipelineEntry {
                name: "pl-ekf",
                description: "the reference paper's full system: row finder, EKF with gyro and wheel odometry, guidance, PID",
                needs_motion_sensors: true,
                fallback: PipelineName::Pl,
            },
            PipelineName::Robust => PipelineEntry {
                name: "robust",
                description: "both rows fitted as parallel curves within a gate of each row, a lane filter (offset, heading, width, curvature) updated per measured side behind a gate, guidance, PID with curvature feed-forward",
                needs_motion_sensors: true,
                fallback: PipelineName::Pl,
            },
        }
    }

    /// The name as the CLI and JSON spell it.
    pub const fn as_str(self) -> &'static str {
        self.entry().name
    }

    /// One line describing the pipeline.
    pub const fn description(self) -> &'static str {
        self.entry().description
    }

    /// Whether the pipeline needs a gyro and wheel odometry.
    pub const fn needs_motion_sensors(self) -> bool {
        self.entry().needs_motion_sensors
    }

    /// Parses a registered name.
    pub fn parse(name: &str) -> Result<Self, UnknownPipeline> {
        PipelineName::ALL
            .iter()
            .copied()
            .find(|p| p.as_str() == name)
            .ok_or(UnknownPipeline)
    }

    /// The row finder and estimator of this pipeline.
    fn stages<const N: usize>(
        self,
        config: &FollowerConfig,
    ) -> Result<(AnyRowFinder<N>, AnyEstimator), ConfigError> {
        let initial = RowState::centred(config.finder.nominal_lane_width);
        let histogram = || HistogramRowFinder::new(config.finder).map(AnyRowFinder::Histogram);
        Ok(match self {
            PipelineName::Pl => (
                histogram()?,
                AnyEstimator::Passthrough(Passthrough::new(initial, config.ekf.r)),
            ),
            PipelineName::PlEkf => (
                histogram()?,
                AnyEstimator::Ekf(Ekf::new(config.ekf, initial)?),
            ),
            PipelineName::Robust => robust_stages(&RobustConfig::for_follower(config), initial)?,
        })
    }
}

/// The default of [`RobustConfig::lateral_gain`], rad per metre of lateral
/// error: 5 cm off the middle of the free stretch asks for about 2.3° more
/// heading than the paper's field alone (which asks for 0.6°), so a narrow
/// plot or an obstacle is lined up within a metre or two.
pub const ROBUST_LATERAL_GAIN: f32 = 0.8;

/// The `robust` pipeline's own configuration: its row finder, its lane
/// filter and the linear term it adds to the guidance. A follower
/// configuration gives the defaults ([`RobustConfig::for_follower`]); a user
/// or a study changes fields of it and builds the follower with
/// [`Follower::robust`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RobustConfig {
    /// The parallel-rows finder.
    pub finder: ParallelFinderConfig,
    /// The lane filter.
    pub filter: LaneFilterConfig,
    /// The linear term added to the vector field's heading command, rad per
    /// metre of lateral error (default [`ROBUST_LATERAL_GAIN`], 0.8; 0 leaves
    /// the paper's field alone). Larger lines the robot up with a narrow
    /// plot or the free stretch beside an obstacle sooner, at the price of
    /// more weaving.
    pub lateral_gain: f32,
}

impl RobustConfig {
    /// The defaults for a follower configuration: the lane width and the
    /// box's half-width come from `config.finder`.
    pub fn for_follower(config: &FollowerConfig) -> Self {
        let lane_width = config.finder.nominal_lane_width;
        let mut finder = ParallelFinderConfig::for_lane_width(lane_width);
        finder.box_half_width = config.finder.box_half_width;
        RobustConfig {
            finder,
            filter: LaneFilterConfig::for_lane_width(lane_width),
            lateral_gain: ROBUST_LATERAL_GAIN,
        }
    }
}

/// The `robust` pipeline's finder and estimator.
fn robust_stages<const N: usize>(
    robust: &RobustConfig,
    initial: RowState,
) -> Result<(AnyRowFinder<N>, AnyEstimator), ConfigError> {
    Ok((
        AnyRowFinder::Parallel(ParallelRowFinder::new(robust.finder)?),
        AnyEstimator::Lane(LaneFilter::new(robust.filter, initial)?),
    ))
}

/// The `robust` pipeline's stage configurations for a follower configuration
/// (those of [`RobustConfig::for_follower`]).
pub fn robust_configs(config: &FollowerConfig) -> (ParallelFinderConfig, LaneFilterConfig) {
    let robust = RobustConfig::for_follower(config);
    (robust.finder, robust.filter)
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
        if name == PipelineName::Robust {
            return Follower::robust(config, &RobustConfig::for_follower(config));
        }
        config.validate()?;
        let (finder, estimator) = name.stages(config)?;
        Ok(Follower::from_parts(
            finder,
            estimator,
            VectorFieldGuidance::new(config.guidance)?,
            Pid::new(config.pid)?,
            config.settings(),
        ))
    }

    /// The `robust` follower with `config` for what all pipelines share
    /// (speed, guidance, PID, the lane width the defaults came from) and
    /// `robust` for its own stages.
    pub fn robust(config: &FollowerConfig, robust: &RobustConfig) -> Result<Self, ConfigError> {
        config.validate()?;
        let initial = RowState::centred(config.finder.nominal_lane_width);
        let (finder, estimator) = robust_stages(robust, initial)?;
        let guidance =
            VectorFieldGuidance::new(config.guidance)?.with_lateral_gain(robust.lateral_gain)?;
        Ok(Follower::from_parts(
            finder,
            estimator,
            guidance,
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
        for &p in PipelineName::ALL {
            assert_eq!(PipelineName::parse(p.as_str()), Ok(p));
            assert!(!p.description().is_empty());
            assert!(!p.entry().fallback.needs_motion_sensors());
        }
        assert_eq!(PipelineName::parse("PL"), Err(UnknownPipeline));
        assert_eq!("pl-ekf".parse::<PipelineName>(), Ok(PipelineName::PlEkf));
    }

    #[test]
    fn the_unknown_name_message_lists_every_pipeline() {
        use std::string::ToString;
        let text = UnknownPipeline.to_string();
        for p in PipelineName::ALL {
            assert!(text.contains(p.as_str()), "{text}");
        }
    }

    #[test]
    fn every_pipeline_builds_for_every_plausible_lane_width() {
        for &p in PipelineName::ALL {
            for w in [0.3f32, 0.5, 0.75, 0.76, 0.8, 1.0, 1.5, 2.0] {
                let cfg = FollowerConfig::for_lane_width(w);
                assert!(
                    Follower::<1081>::for_pipeline(p, &cfg).is_ok(),
                    "{p} at {w} m"
                );
            }
        }
        assert_eq!(PipelineName::parse("robust"), Ok(PipelineName::Robust));
        assert!(PipelineName::Robust.needs_motion_sensors());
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
