//! # row-ros2
//!
//! rowfollow on ROS 2, with no ROS installation: the row follower as the
//! node `row_follow` ([`node`]), and the DDS side of the simulator as a ROS 2
//! world ([`world`]), on `ros2-client` (pure Rust DDS).
//!
//! - [`msg`]: the messages, as serde structs in the ROS field order;
//! - [`args`]: ROS's command-line habits (`--ros-args -r -p --params-file`)
//!   and environment (`ROS_DOMAIN_ID`, `ROS_LOCALHOST_ONLY`,
//!   `ROS_AUTOMATIC_DISCOVERY_RANGE`);
//! - [`params`]: the node's parameters;
//! - [`scan_map`]: any LaserScan onto row-core's scan buffer, or refused
//!   with the reason;
//! - [`devices`]: topics as row-hal devices, so that the Navigator's safety
//!   rules judge every message.
#![cfg_attr(not(test), deny(clippy::unwrap_used, clippy::expect_used))]

pub mod args;
pub mod dds;
pub mod devices;
pub mod latency;
pub mod msg;
pub mod node;
pub mod params;
pub mod scan_map;
pub mod synthetic;
pub mod tf;
pub mod world;
