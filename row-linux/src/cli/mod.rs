//! The subcommands of `row-follow`.

pub mod drive;
pub mod emulate;
mod error;
pub mod estimate;
mod field_arg;
mod results_json;
mod stop_signal;
pub mod replay;
pub mod sim;
mod svg;
pub mod trial;

pub use error::CliError;
