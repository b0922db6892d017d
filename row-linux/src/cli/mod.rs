//! The subcommands of `row-follow`.

pub mod check;
pub mod drive;
#[cfg(feature = "sim")]
pub mod emulate;
mod error;
pub mod estimate;
#[cfg(feature = "sim")]
mod field_arg;
#[cfg(feature = "sim")]
pub mod field_import;
pub mod live;
pub mod neutral;
pub mod output;
pub mod replay;
#[cfg(feature = "sim")]
mod results_json;
#[cfg(feature = "ros2")]
pub mod ros2;
#[cfg(feature = "sim")]
pub mod sim;
#[cfg(feature = "sim")]
mod sim_record;
#[cfg(all(feature = "sim", feature = "ros2"))]
mod sim_ros2;
mod stop_signal;
mod svg;
#[cfg(feature = "sim")]
pub mod trial;
#[cfg(feature = "sim")]
mod trial_file;
#[cfg(feature = "sim")]
mod trial_merge;
#[cfg(feature = "sim")]
mod trial_shard;

pub use error::CliError;

/// Parses a pipeline name for clap.
pub fn parse_pipeline(s: &str) -> Result<row_core::PipelineName, String> {
    row_core::PipelineName::parse(s).map_err(|e| format!("{s:?}: {e}"))
}
