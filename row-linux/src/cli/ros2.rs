//! `row-follow ros2 [--config FILE] [--pipeline P] [--ros-args …]`: the
//! row follower as the ROS 2 node `row_follow` (see the row-ros2 crate and
//! docs/ros2.md).
//!
//! What the node runs, in order of precedence: the ROS parameters
//! (`pipeline`, `speed`, `lane_width`, `scan_rate`), then `--pipeline`, then
//! the drive configuration's pipeline, follower settings, navigator
//! timeouts and `[field]` table (its device sections are not used), then
//! the defaults (`robust`, 0.7 m/s, 0.76 m rows, 40 Hz). `-p field:=true`
//! needs a configuration with a `[field]` table.

use std::path::PathBuf;

use row_core::field::FieldFollower;
use row_core::{Follower, FollowerConfig, PipelineName};
use row_hal::NavigatorConfig;
use row_ros2::node::{self, NodeSetup};

use super::output::note;
use super::{parse_pipeline, stop_signal, CliError};
use crate::config;

/// Arguments of `ros2`.
#[derive(clap::Args, Debug)]
pub struct Ros2Args {
    /// A drive configuration (TOML) for the pipeline's settings, timeouts and
    /// `[field]` table; its devices are not opened.
    #[arg(long, value_name = "FILE")]
    pub config: Option<PathBuf>,
    /// The pipeline (the ROS parameter `pipeline` wins).
    #[arg(long, value_parser = parse_pipeline)]
    pub pipeline: Option<PipelineName>,
    /// ROS arguments, last: `--ros-args -r FROM:=TO -p NAME:=VALUE --params-file FILE`.
    #[arg(long = "ros-args", num_args = 0.., allow_hyphen_values = true, value_name = "ARG")]
    pub ros: Vec<String>,
}

/// Runs the node until SIGINT or SIGTERM.
pub fn run(a: &Ros2Args) -> Result<(), CliError> {
    let bad = CliError::BadInput;
    let ros = row_ros2::args::parse(&ros_tokens(&a.ros), |k| std::env::var(k).ok()).map_err(bad)?;
    let params = row_ros2::params::read(&ros).map_err(CliError::BadInput)?;
    let cfg = match &a.config {
        Some(path) => {
            let cfg = config::load(path).map_err(|e| CliError::BadInput(e.to_string()))?;
            Some(cfg)
        }
        None => None,
    };
    let pipeline = match &params.pipeline {
        Some(p) => PipelineName::parse(p)
            .map_err(|e| CliError::BadInput(format!("parameter pipeline: {p:?}: {e}")))?,
        None => a
            .pipeline
            .or(cfg.as_ref().map(|c| c.pipeline))
            .unwrap_or(PipelineName::Robust),
    };
    let mut follower = match (params.lane_width, &cfg) {
        (Some(lw), _) => FollowerConfig::for_lane_width(lw),
        (None, Some(c)) => c.follower,
        (None, None) => FollowerConfig::for_lane_width(0.76),
    };
    if let Some(v) = params.speed {
        follower.speed = v;
    }
    let navigator = match (params.scan_rate, &cfg) {
        (Some(hz), _) => NavigatorConfig::for_scan_rate(hz),
        (None, Some(c)) => c.navigator,
        (None, None) => NavigatorConfig::for_scan_rate(40.0),
    };
    let built = Follower::for_pipeline(pipeline, &follower)
        .map_err(|e| CliError::BadInput(format!("the {pipeline} pipeline's settings: {e}")))?;
    let stop = stop_signal::install()?;
    let mut say = |s: String| note(s);
    let setup = NodeSetup {
        args: &ros,
        params: &params,
        navigator,
        rate_known: params.scan_rate.is_some() || cfg.is_some(),
        pipeline: pipeline.as_str(),
        stop: &stop,
        note: &mut say,
    };
    let summary = if params.field {
        let field = cfg.as_ref().and_then(|c| c.field).ok_or_else(|| {
            CliError::BadInput(
                "-p field:=true needs --config FILE with a [field] table (the field's lanes, pattern and headland)".into(),
            )
        })?;
        let pilot = FieldFollower::new(built, field)
            .map_err(|e| CliError::BadInput(format!("the [field] table: {e:?}")))?;
        node::run(pilot, setup)
    } else {
        node::run(built, setup)
    }
    .map_err(CliError::Runtime)?;
    match summary.latency_ms {
        Some((p50, p99)) => note(format_args!(
            "stopped after {} scans ({} refused); scan to /cmd_vel p50 {p50:.3} ms, p99 {p99:.3} ms",
            summary.scans, summary.refused
        )),
        None => note(format_args!("stopped after {} scans", summary.scans)),
    }
    Ok(())
}

/// The values of `--ros-args` as the ROS argument parser reads them.
pub(super) fn ros_tokens(values: &[String]) -> Vec<String> {
    std::iter::once("--ros-args".to_string())
        .chain(values.iter().cloned())
        .collect()
}
