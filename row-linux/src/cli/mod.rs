//! The subcommands of `row-follow`.

pub mod check;
pub mod drive;
pub mod emulate;
mod error;
pub mod estimate;
mod field_arg;
pub mod live;
pub mod neutral;
pub mod output;
pub mod replay;
mod results_json;
pub mod sim;
mod sim_record;
mod stop_signal;
mod svg;
pub mod trial;

pub use error::CliError;
