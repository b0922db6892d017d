//! `ros2msg` schema texts, in the form rosbag2 stores them in MCAP: the
//! type's own fields, then each dependency after a line of 80 `=` and a
//! `MSG: package/Type` line. Field names, types and order follow the ROS 2
//! interface definitions (comments and constants left out).

macro_rules! dep {
    ($name:literal, $body:expr) => {
        concat!(
            "================================================================================\n",
            "MSG: ",
            $name,
            "\n",
            $body
        )
    };
}

macro_rules! time_def {
    () => {
        "int32 sec\nuint32 nanosec\n"
    };
}

macro_rules! header_def {
    () => {
        "builtin_interfaces/Time stamp\nstring frame_id\n"
    };
}

macro_rules! header_deps {
    () => {
        concat!(
            dep!("std_msgs/Header", header_def!()),
            dep!("builtin_interfaces/Time", time_def!())
        )
    };
}

macro_rules! vector3_def {
    () => {
        "float64 x\nfloat64 y\nfloat64 z\n"
    };
}

macro_rules! quaternion_def {
    () => {
        "float64 x 0\nfloat64 y 0\nfloat64 z 0\nfloat64 w 1\n"
    };
}

macro_rules! twist_def {
    () => {
        "Vector3 linear\nVector3 angular\n"
    };
}

/// `sensor_msgs/msg/LaserScan`.
pub const LASER_SCAN: &str = concat!(
    "std_msgs/Header header\n",
    "float32 angle_min\nfloat32 angle_max\nfloat32 angle_increment\n",
    "float32 time_increment\nfloat32 scan_time\n",
    "float32 range_min\nfloat32 range_max\n",
    "float32[] ranges\nfloat32[] intensities\n",
    header_deps!()
);

/// `sensor_msgs/msg/Imu`.
pub const IMU: &str = concat!(
    "std_msgs/Header header\n",
    "geometry_msgs/Quaternion orientation\nfloat64[9] orientation_covariance\n",
    "geometry_msgs/Vector3 angular_velocity\nfloat64[9] angular_velocity_covariance\n",
    "geometry_msgs/Vector3 linear_acceleration\nfloat64[9] linear_acceleration_covariance\n",
    header_deps!(),
    dep!("geometry_msgs/Quaternion", quaternion_def!()),
    dep!("geometry_msgs/Vector3", vector3_def!())
);

/// `std_msgs/msg/String`.
pub const STRING: &str = "string data\n";

/// `geometry_msgs/msg/Twist`.
pub const TWIST: &str = concat!(twist_def!(), dep!("geometry_msgs/Vector3", vector3_def!()));

/// `nav_msgs/msg/Odometry`.
pub const ODOMETRY: &str = concat!(
    "std_msgs/Header header\nstring child_frame_id\n",
    "geometry_msgs/PoseWithCovariance pose\ngeometry_msgs/TwistWithCovariance twist\n",
    header_deps!(),
    dep!(
        "geometry_msgs/PoseWithCovariance",
        "Pose pose\nfloat64[36] covariance\n"
    ),
    dep!(
        "geometry_msgs/Pose",
        "Point position\nQuaternion orientation\n"
    ),
    dep!("geometry_msgs/Point", vector3_def!()),
    dep!("geometry_msgs/Quaternion", quaternion_def!()),
    dep!(
        "geometry_msgs/TwistWithCovariance",
        "Twist twist\nfloat64[36] covariance\n"
    ),
    dep!("geometry_msgs/Twist", twist_def!()),
    dep!("geometry_msgs/Vector3", vector3_def!())
);

/// `tf2_msgs/msg/TFMessage`.
pub const TF_MESSAGE: &str = concat!(
    "geometry_msgs/TransformStamped[] transforms\n",
    dep!(
        "geometry_msgs/TransformStamped",
        "std_msgs/Header header\nstring child_frame_id\nTransform transform\n"
    ),
    header_deps!(),
    dep!(
        "geometry_msgs/Transform",
        "Vector3 translation\nQuaternion rotation\n"
    ),
    dep!("geometry_msgs/Vector3", vector3_def!()),
    dep!("geometry_msgs/Quaternion", quaternion_def!())
);

/// `std_msgs/msg/Header` (rowfollow's reset marker on `/rowfollow/reset`).
pub const HEADER: &str = concat!(header_def!(), dep!("builtin_interfaces/Time", time_def!()));

/// `rowfollow_msgs/msg/RowEstimate`: rowfollow's own row estimate.
pub const ROW_ESTIMATE: &str = concat!(
    "# Distances (m) from the LiDAR centre to the left and right row lines,\n",
    "# heading (rad) from the row direction to the robot's x axis, positive\n",
    "# toward the left row; validity of each side in this scan; row-major 3x3\n",
    "# covariance of (d_left, d_right, heading).\n",
    "std_msgs/Header header\n",
    "float32 d_left\nfloat32 d_right\nfloat32 heading\n",
    "bool valid_left\nbool valid_right\n",
    "float32[9] covariance\n",
    header_deps!()
);

#[cfg(test)]
mod tests {
    #[test]
    fn dependencies_follow_separators() {
        for text in [
            super::LASER_SCAN,
            super::IMU,
            super::TWIST,
            super::ODOMETRY,
            super::TF_MESSAGE,
            super::ROW_ESTIMATE,
            super::HEADER,
        ] {
            let lines: Vec<&str> = text.lines().collect();
            for (i, l) in lines.iter().enumerate() {
                if l.starts_with('=') {
                    assert_eq!(l.len(), 80);
                    assert!(lines[i + 1].starts_with("MSG: "));
                }
            }
        }
    }
}
