//! The ROS 2 messages the node and the simulated world exchange: the
//! message types of `row-ros-msgs` (shared with the recorder, which needs no
//! DDS), and the `std_srvs/srv/Trigger` service types ros2-client serves.

pub use row_ros_msgs::*;
use serde::{Deserialize, Serialize};

/// `std_srvs/srv/Trigger` request (empty: one placeholder byte, as every
/// ROS 2 empty message).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct TriggerRequest {
    /// Placeholder.
    pub structure_needs_at_least_one_member: u8,
}

/// `std_srvs/srv/Trigger` response.
#[derive(Clone, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct TriggerResponse {
    /// Whether it did anything.
    pub success: bool,
    /// What happened.
    pub message: String,
}

impl ros2_client::Message for TriggerRequest {}
impl ros2_client::Message for TriggerResponse {}
