//! Recording and replay as MCAP with ROS 2 messages (see docs/architecture.md).
//!
//! - [`Recorder`] writes a run: `/scan` (`sensor_msgs/msg/LaserScan`), `/imu`
//!   (`sensor_msgs/msg/Imu`), `/odom` (`nav_msgs/msg/Odometry`), `/cmd_vel`
//!   (`geometry_msgs/msg/Twist`), `/row_estimate` and, in the simulator,
//!   `/ground_truth` (`rowfollow_msgs/msg/RowEstimate`), `/tf`
//!   (`tf2_msgs/msg/TFMessage`) and `/rowfollow/reset` (`std_msgs/msg/Header`);
//!   profile `ros2`, schema encoding `ros2msg`, message encoding `cdr`,
//!   zstd-compressed chunks, summary section with indexes. Foxglove opens it.
//! - The [`tap`] wrappers record what a row-hal `Navigator` takes from its
//!   devices, in the order the follower takes it.
//! - [`ReplayReader`] streams a recording's follower inputs in log-time
//!   order, from rowfollow or from rosbag2 (topics configurable, LaserScans of
//!   other layouts mapped onto the row finder's beams by [`beam_map`]).
//! - [`Replayer`] runs a named pipeline on them as the Navigator would.
//!
//! Nothing here panics on any file: bad input is a [`ReplayError`].

pub mod beam_map;
pub mod cdr;
mod chunk_check;
mod error;
pub mod reader;
pub mod recorder;
pub mod replayer;
pub mod ros_msgs;
pub mod row_estimate_msg;
pub mod run_info;
pub mod salvage;
pub mod schemas;
pub mod tap;
pub mod topics;

pub use beam_map::{map_laser_scan, BeamMapping};
pub use error::{RecordError, ReplayError};
pub use reader::{ReadCounts, ReplayEvent, ReplayInput, ReplayReader};
pub use recorder::{GroundTruth, RecordCompression, Recorder, RecorderOptions, RecordingStats};
pub use replayer::{ReplayRefusals, Replayer};
pub use row_estimate_msg::RowEstimateMsg;
pub use run_info::RunInfo;
pub use salvage::SalvagePoint;
pub use topics::ReplayTopics;
