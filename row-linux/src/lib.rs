//! # row-linux
//!
//! rowfollow on Linux (a Raspberry Pi on the robot, or any PC for simulation and
//! replay): the Hokuyo UST-10LX over SCIP 2.0, and the `row-follow` binary.
#![cfg_attr(not(test), deny(clippy::unwrap_used, clippy::expect_used))]

pub mod cli;
pub mod config;
pub mod devices;
mod excerpt;
pub mod record;
pub mod scip;
#[cfg(feature = "sim")]
pub mod sim_scans;
