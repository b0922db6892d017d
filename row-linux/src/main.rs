//! `row-follow`: the rowfollow command line.
//!
//! Exit codes: 0 success, 2 bad input (file, key or value named on stderr in one
//! sentence), 1 runtime failure. Never a panic or backtrace: a closed stdout
//! or stderr is not a failure (see `cli::output`).
#![cfg_attr(not(test), deny(clippy::unwrap_used, clippy::expect_used))]

use std::process::ExitCode;

use clap::{Parser, Subcommand};
use row_linux::cli;
use row_linux::cli::output::{note, one_line};

#[derive(Parser)]
#[command(
    name = "row-follow",
    version,
    about = "Under-canopy row following with a 2D LiDAR, gyro and wheel odometry"
)]
struct Args {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Perception only, offline: one JSON object per scan line of FILE.
    Estimate(cli::estimate::EstimateArgs),
    /// One closed-loop run in a simulated field.
    #[cfg(feature = "sim")]
    Sim(cli::sim::SimArgs),
    /// Many runs (scenario × pipeline × seed) on every core, with the paper's table.
    #[cfg(feature = "sim")]
    Trial(cli::trial::TrialArgs),
    /// A virtual UST-10LX on the network serving simulated scans.
    #[cfg(feature = "sim")]
    Emulate(cli::emulate::EmulateArgs),
    /// Fields from outside: `field import WORLD.sdf` prints a plant map.
    #[cfg(feature = "sim")]
    Field(cli::field_import::FieldArgs),
    /// Not in this build (it was built without the simulator).
    #[cfg(not(feature = "sim"))]
    #[command(hide = true)]
    Sim(NotBuilt),
    /// Not in this build (it was built without the simulator).
    #[cfg(not(feature = "sim"))]
    #[command(hide = true)]
    Trial(NotBuilt),
    /// Not in this build (it was built without the simulator).
    #[cfg(not(feature = "sim"))]
    #[command(hide = true)]
    Emulate(NotBuilt),
    /// Not in this build (it was built without the simulator).
    #[cfg(not(feature = "sim"))]
    #[command(hide = true)]
    Field(NotBuilt),
    /// Drive the real robot (`--motors off`: observe with outputs at neutral).
    Drive(cli::drive::DriveArgs),
    /// Open every configured device and say what to fix.
    Check(cli::check::CheckArgs),
    /// Write the neutral pulse to both motor outputs and exit.
    Neutral(cli::neutral::NeutralArgs),
    /// Runs a pipeline on a recording (rowfollow or ROS 2 MCAP).
    Replay(cli::replay::ReplayArgs),
    /// The row follower as the ROS 2 node `row_follow`.
    #[cfg(feature = "ros2")]
    Ros2(cli::ros2::Ros2Args),
}

/// The arguments of a simulator command in a build without the simulator:
/// anything, since the command only says that it is not there.
#[cfg(not(feature = "sim"))]
#[derive(clap::Args)]
#[command(disable_help_flag = true)]
struct NotBuilt {
    #[arg(num_args = 0.., trailing_var_arg = true, allow_hyphen_values = true)]
    _args: Vec<String>,
}

/// The error of a simulator command in a build without the simulator.
#[cfg(not(feature = "sim"))]
fn not_built(command: &str) -> Result<(), cli::CliError> {
    Err(cli::CliError::BadInput(format!(
        "`row-follow {command}` is not in this build: it needs the simulator (cargo feature `sim`, on by default)"
    )))
}

fn main() -> ExitCode {
    let args = match Args::try_parse() {
        Ok(a) => a,
        Err(e) => {
            // Help and version go to stdout and succeed; usage mistakes are bad input.
            let code = if e.use_stderr() { 2 } else { 0 };
            let _ = e.print();
            return ExitCode::from(code);
        }
    };
    let result = match args.command {
        Command::Estimate(a) => cli::estimate::run(&a),
        #[cfg(feature = "sim")]
        Command::Sim(a) => cli::sim::run_sim(&a),
        #[cfg(feature = "sim")]
        Command::Trial(a) => cli::trial::run(&a),
        #[cfg(feature = "sim")]
        Command::Emulate(a) => cli::emulate::run(&a),
        #[cfg(feature = "sim")]
        Command::Field(a) => cli::field_import::run(&a),
        #[cfg(not(feature = "sim"))]
        Command::Sim(_) => not_built("sim"),
        #[cfg(not(feature = "sim"))]
        Command::Trial(_) => not_built("trial"),
        #[cfg(not(feature = "sim"))]
        Command::Emulate(_) => not_built("emulate"),
        #[cfg(not(feature = "sim"))]
        Command::Field(_) => not_built("field"),
        Command::Drive(a) => cli::drive::run(&a),
        Command::Check(a) => cli::check::run(&a),
        Command::Neutral(a) => cli::neutral::run(&a),
        Command::Replay(a) => cli::replay::run(&a),
        #[cfg(feature = "ros2")]
        Command::Ros2(a) => cli::ros2::run(&a),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            note(one_line(&e.to_string()));
            ExitCode::from(e.exit_code())
        }
    }
}
