//! The subcommands of `row-follow`.

mod error;
pub mod estimate;
mod field_arg;
mod results_json;
pub mod sim;
mod svg;
pub mod trial;

pub use error::CliError;
