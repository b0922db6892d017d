//! Topic and frame names of rowfollow recordings, and the topics a replay reads.

/// LiDAR scans, `sensor_msgs/msg/LaserScan`.
pub const SCAN: &str = "/scan";
/// Gyro yaw rate, `sensor_msgs/msg/Imu` (`angular_velocity.z`).
pub const IMU: &str = "/imu";
/// Wheel odometry, `nav_msgs/msg/Odometry` (`twist.twist.linear.x`).
pub const ODOM: &str = "/odom";
/// The drive command, `geometry_msgs/msg/Twist`.
pub const CMD_VEL: &str = "/cmd_vel";
/// The follower's estimate per scan, `rowfollow_msgs/msg/RowEstimate`.
pub const ROW_ESTIMATE: &str = "/row_estimate";
/// The simulator's true row state per scan, `rowfollow_msgs/msg/RowEstimate`.
pub const GROUND_TRUTH: &str = "/ground_truth";
/// Transforms, `tf2_msgs/msg/TFMessage`.
pub const TF: &str = "/tf";
/// A follower reset (start, intervention), `std_msgs/msg/Header`.
pub const RESET: &str = "/rowfollow/reset";
/// The navigator's state whenever it changes (`driving`, or `neutral: ` and
/// why), `std_msgs/msg/String`; written by `drive`.
pub const STATE: &str = "/rowfollow/state";

/// Frame of the robot: the LiDAR centre, x forward, y left.
pub const BASE_LINK: &str = "base_link";
/// Frame of the scans: the same origin as `base_link`.
pub const LASER: &str = "laser";
/// Dead-reckoned frame the robot starts in.
pub const ODOM_FRAME: &str = "odom";
/// The simulated field's frame (ground truth).
pub const WORLD: &str = "world";
/// The true robot pose in `world` (simulator only).
pub const BASE_LINK_TRUTH: &str = "base_link_truth";
/// The estimated lane centre line: x along the rows, origin abeam the robot.
pub const LANE: &str = "lane";
/// The estimated left row line (x along the row).
pub const ROW_LEFT: &str = "row_left";
/// The estimated right row line (x along the row).
pub const ROW_RIGHT: &str = "row_right";

/// Which topics a replay takes its inputs from.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ReplayTopics {
    /// `sensor_msgs/msg/LaserScan` topic (required).
    pub scan: String,
    /// `sensor_msgs/msg/Imu` topic.
    pub imu: String,
    /// `nav_msgs/msg/Odometry` topic.
    pub odom: String,
    /// A missing IMU topic is an error (the user named it) rather than a
    /// replay without gyro.
    pub require_imu: bool,
    /// A missing odometry topic is an error rather than a replay without
    /// wheel speed.
    pub require_odom: bool,
}

impl Default for ReplayTopics {
    fn default() -> Self {
        ReplayTopics {
            scan: SCAN.to_owned(),
            imu: IMU.to_owned(),
            odom: ODOM.to_owned(),
            require_imu: false,
            require_odom: false,
        }
    }
}
