//! The subcommands of `row-follow`.

mod error;
pub mod estimate;

pub use error::CliError;
