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
            PipelineName::Robust => {
                let (finder, filter) = robust_configs(config);
                (
                    AnyRowFinder::Parallel(ParallelRowFinder::new(finder)?),
                    AnyEstimator::Lane(LaneFilter::new(filter, initial)?),
                )
            }
        })
    }
}

/// The linear term `robust` adds to the vector field, rad per metre of
/// lateral error: 5 cm off the middle of the free stretch asks for about
/// 2.3° more heading than the paper's field alone (which asks for 0.6°), so
/// a narrow plot or an obstacle is lined up within a metre or two.
pub const ROBUST_LATERAL_GAIN: f32 = 0.8;

fn robust_lateral_gain() -> f32 {
    #[cfg(feature = "ablation")]
    {
        ablation::lateral_gain(ROBUST_LATERAL_GAIN)
    }
    #[cfg(not(feature = "ablation"))]
    {
        ROBUST_LATERAL_GAIN
    }
}

/// The `robust` pipeline's stage configurations for a follower configuration:
/// its lane width and box come from `config.finder`.
pub fn robust_configs(config: &FollowerConfig) -> (ParallelFinderConfig, LaneFilterConfig) {
    let lane_width = config.finder.nominal_lane_width;
    let mut finder = ParallelFinderConfig::for_lane_width(lane_width);
    finder.box_half_width = config.finder.box_half_width;
    let filter = LaneFilterConfig::for_lane_width(lane_width);
    #[cfg(feature = "ablation")]
    let (finder, filter) = ablation::apply(finder, filter);
    (finder, filter)
}

/// Switches for measuring what each part of `robust` contributes: a
/// process-wide mask read when a `robust` follower is built. Only with the
/// `ablation` feature; never in a deployed build.
#[cfg(feature = "ablation")]
pub mod ablation {
    use super::{LaneFilterConfig, ParallelFinderConfig};
    use core::sync::atomic::{AtomicU32, Ordering};

    static OFF: AtomicU32 = AtomicU32::new(0);

    /// The components that can be switched off, by name, with their bit.
    pub const COMPONENTS: &[(&str, u32)] = &[
        ("prior-search", 1),
        ("robust-weights", 2),
        ("curvature-fit", 4),
        ("range-weighting", 8),
        ("gate", 16),
        ("width-state", 32),
        ("curvature-state", 64),
        ("feed-forward", 128),
        ("fresh-only", 256),
        ("slow-down", 512),
        ("alley-cut", 1024),
        ("clearance", 2048),
        ("lateral-gain", 4096),
        ("curvature-prior", 8192),
        ("new-section", 16384),
        ("hidden-row", 32768),
        ("alley-bound", 65536),
        ("alley-both-rows", 131072),
        ("solid-side", 262144),
        ("solid-slope", 524288),
        ("corridor-estimate", 1048576),
        ("alley-one-ahead", 2097152),
        ("corridor-frame", 4194304),
    ];

    /// Numeric parameters that can be overridden, by name.
    pub const PARAMETERS: &[&str] = &[
        "offset_prior",
        "slope_prior",
        "curvature_prior",
        "r_heading",
        "r_distance",
        "gate",
        "tukey_scale",
        "q_e",
        "q_phi",
        "q_w",
        "q_k",
        "box_x_max",
        "search_gate",
        "full_length",
        "min_line_length",
        "iterations",
        "shift_agreement",
        "reacquire_after",
        "max_gate",
        "alley_far_min",
        "lateral_gain",
        "clearance_hold",
        "clearance_margin",
        "clearance_look_ahead",
        "section_scans",
        "clearance_min_width",
        "section_min_gap",
        "max_curvature",
        "refine_heading_deg",
        "alley_hold",
        "clearance_solid_span",
        "clearance_solid_ratio",
        "clearance_solid_slope",
    ];

    const UNSET: u32 = 0x7fc0_0001;
    #[allow(clippy::declare_interior_mutable_const)]
    const CELL: AtomicU32 = AtomicU32::new(UNSET);
    static VALUES: [AtomicU32; 40] = [CELL; 40];

    /// Overrides parameter `name` (one of [`PARAMETERS`]) with `value`;
    /// false for an unknown name.
    pub fn set_parameter(name: &str, value: f32) -> bool {
        match PARAMETERS.iter().position(|p| *p == name) {
            Some(i) => {
                if let Some(cell) = VALUES.get(i) {
                    cell.store(value.to_bits(), Ordering::Relaxed);
                }
                true
            }
            None => false,
        }
    }

    fn get(i: usize) -> Option<f32> {
        let bits = VALUES.get(i)?.load(Ordering::Relaxed);
        (bits != UNSET).then(|| f32::from_bits(bits))
    }

    /// `default` unless overridden, 0 with the lateral-gain bit set.
    pub fn lateral_gain(default: f32) -> f32 {
        if OFF.load(Ordering::Relaxed) & 4096 != 0 {
            return 0.0;
        }
        get(20).unwrap_or(default)
    }

    /// Sets the mask of switched-off components (bits of [`COMPONENTS`]).
    pub fn set_off(mask: u32) {
        OFF.store(mask, Ordering::Relaxed);
    }

    /// `finder` and `filter` with the masked components switched off (the
    /// prior-search, corridor-estimate, alley-one-ahead, curvature-fit,
    /// slow-down and solid-slope bits switch those on instead: they are off
    /// by default; solid-slope at 0.36).
    pub fn apply(
        mut finder: ParallelFinderConfig,
        mut filter: LaneFilterConfig,
    ) -> (ParallelFinderConfig, LaneFilterConfig) {
        let off = OFF.load(Ordering::Relaxed);
        let has = |bit: u32| off & bit != 0;
        finder.use_prior ^= has(1);
        finder.robust &= !has(2);
        finder.fit_curvature ^= has(4);
        finder.range_weighting &= !has(8);
        filter.use_gate &= !has(16);
        filter.track_width &= !has(32);
        filter.track_curvature &= !has(64);
        filter.feed_forward &= !has(128);
        filter.fresh_only &= !has(256);
        filter.slow_down ^= has(512);
        finder.alley_cut &= !has(1024);
        finder.clearance.enabled &= !has(2048);
        finder.use_curvature_prior &= !has(8192);
        finder.infer_hidden_row &= !has(32768);
        finder.alley_bound &= !has(65536);
        finder.alley_both_rows &= !has(131072);
        finder.corridor_from_estimate ^= has(1048576);
        finder.alley_one_ahead ^= has(2097152);
        finder.corridor_in_estimate_frame &= !has(4194304);
        if has(262144) {
            finder.clearance.solid_span = 0.0;
        }
        if has(524288) {
            finder.clearance.solid_slope = 0.36;
        }
        if has(16384) {
            filter.section_scans = 0;
        }
        let set = |i: usize, target: &mut f32| {
            if let Some(v) = get(i) {
                *target = v;
            }
        };
        set(0, &mut finder.offset_prior);
        set(1, &mut finder.slope_prior);
        set(2, &mut finder.curvature_prior);
        set(3, &mut filter.r_heading);
        set(4, &mut filter.r_distance);
        set(5, &mut filter.gate);
        set(6, &mut finder.tukey_scale);
        for k in 0..4 {
            if let Some(q) = filter.q.get_mut(k) {
                set(7 + k, q);
            }
        }
        set(11, &mut finder.box_x_max);
        set(12, &mut finder.gate);
        set(13, &mut filter.full_length);
        set(14, &mut finder.min_line_length);
        set(16, &mut filter.shift_agreement);
        if let Some(v) = get(17) {
            filter.reacquire_after = v as u16;
        }
        set(18, &mut finder.max_gate);
        set(19, &mut finder.alley_far_min);
        set(21, &mut finder.clearance.hold);
        set(22, &mut finder.clearance.row_margin);
        set(23, &mut finder.clearance.look_ahead);
        if let Some(v) = get(24) {
            filter.section_scans = v as u16;
        }
        set(25, &mut finder.clearance.min_width);
        set(26, &mut finder.section_min_gap);
        set(27, &mut filter.max_curvature);
        if let Some(v) = get(28) {
            finder.refine_heading = v.to_radians();
        }
        set(29, &mut finder.alley_hold);
        set(30, &mut finder.clearance.solid_span);
        set(31, &mut finder.clearance.solid_ratio);
        set(32, &mut finder.clearance.solid_slope);
        if let Some(v) = get(15) {
            finder.iterations = v as u8;
        }
        (finder, filter)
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
        let (finder, estimator) = name.stages(config)?;
        let guidance = VectorFieldGuidance::new(config.guidance)?;
        let guidance = match name {
            PipelineName::Robust => guidance.with_lateral_gain(robust_lateral_gain())?,
            _ => guidance,
        };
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
