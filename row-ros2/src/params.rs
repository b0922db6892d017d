//! The node's parameters (`-p name:=value`, `--params-file`), checked:
//! an unknown name or a value of the wrong kind or out of range is an error
//! naming it.

use crate::args::{boolean, number, string, RosArgs};
use crate::scan_map::Mount;

/// Every parameter the node takes.
pub const NAMES: [&str; 12] = [
    "pipeline",
    "speed",
    "lane_width",
    "scan_rate",
    "lidar_x",
    "lidar_y",
    "lidar_yaw",
    "cmd_vel_stamped",
    "field",
    "use_sim_time",
    "base_frame",
    "command_rate",
];

/// The parameters as given (`None`: not given, the configuration's or the
/// default value holds).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Params {
    /// `pipeline`: a pipeline name (`pl`, `pl-ekf`, `robust`).
    pub pipeline: Option<String>,
    /// `speed`: forward speed, m/s.
    pub speed: Option<f32>,
    /// `lane_width`: nominal row spacing, m.
    pub lane_width: Option<f32>,
    /// `scan_rate`: the LiDAR's rate, Hz (sets the timeouts; default 40).
    pub scan_rate: Option<f32>,
    /// `lidar_x`, `lidar_y`, `lidar_yaw`: the mounting when `/tf_static`
    /// has no transform from the base frame to the scan's frame (m, m, rad).
    pub mount: Mount,
    /// `cmd_vel_stamped`: publish `geometry_msgs/msg/TwistStamped`.
    pub cmd_vel_stamped: bool,
    /// `field`: whole-field mode (the configuration's `[field]` table).
    pub field: bool,
    /// `use_sim_time`: the node's clock is `/clock`.
    pub use_sim_time: bool,
    /// `base_frame`: the robot's frame in `/tf_static` (default `base_link`).
    pub base_frame: String,
    /// `command_rate`: how often `/cmd_vel` is repeated when no new scan
    /// produced one, Hz (default 20).
    pub command_rate: f32,
}

/// Reads the parameters of `args`.
pub fn read(args: &RosArgs) -> Result<Params, String> {
    let mut p = Params {
        base_frame: "base_link".into(),
        command_rate: 20.0,
        ..Params::default()
    };
    for (name, v) in &args.params {
        match name.as_str() {
            "pipeline" => p.pipeline = Some(string(name, v)?),
            "speed" => p.speed = Some(bounded(name, v, 0.0, 1.2)?),
            "lane_width" => p.lane_width = Some(bounded(name, v, 0.2, 3.0)?),
            "scan_rate" => p.scan_rate = Some(bounded(name, v, 1.0, 200.0)?),
            "lidar_x" => p.mount.x = f64::from(bounded(name, v, -5.0, 5.0)?),
            "lidar_y" => p.mount.y = f64::from(bounded(name, v, -5.0, 5.0)?),
            "lidar_yaw" => p.mount.yaw = f64::from(bounded(name, v, -7.0, 7.0)?),
            "cmd_vel_stamped" => p.cmd_vel_stamped = boolean(name, v)?,
            "field" => p.field = boolean(name, v)?,
            "use_sim_time" => p.use_sim_time = boolean(name, v)?,
            "base_frame" => p.base_frame = string(name, v)?.trim_start_matches('/').to_owned(),
            "command_rate" => p.command_rate = bounded(name, v, 1.0, 1000.0)?,
            other => {
                return Err(format!(
                    "unknown parameter {other:?} (the node takes {})",
                    NAMES.join(", ")
                ))
            }
        }
    }
    Ok(p)
}

fn bounded(name: &str, v: &serde_yaml::Value, lo: f64, hi: f64) -> Result<f32, String> {
    let x = number(name, v)?;
    // Positive quantities exclude their lower bound; signed ones include it.
    let low_ok = if lo < 0.0 { x >= lo } else { x > lo };
    if !(low_ok && x <= hi) {
        return Err(format!("parameter {name}: {x} is outside {lo} to {hi}"));
    }
    Ok(x as f32)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn with(pairs: &[(&str, &str)]) -> Result<Params, String> {
        let mut a = RosArgs::default();
        for (k, v) in pairs {
            a.params
                .insert((*k).into(), serde_yaml::from_str(v).unwrap());
        }
        read(&a)
    }

    #[test]
    fn parameters_are_read_and_checked() {
        let p = with(&[
            ("speed", "0.5"),
            ("lidar_yaw", "0.1"),
            ("cmd_vel_stamped", "true"),
            ("base_frame", "/base_footprint"),
        ])
        .unwrap();
        assert_eq!(p.speed, Some(0.5));
        assert!((p.mount.yaw - 0.1).abs() < 1e-6);
        assert!(p.cmd_vel_stamped);
        assert_eq!(p.base_frame, "base_footprint");
        assert_eq!(with(&[]).unwrap().base_frame, "base_link");
        let e = with(&[("speed", "3")]).unwrap_err();
        assert_eq!(e, "parameter speed: 3 is outside 0 to 1.2");
        let e = with(&[("sped", "0.3")]).unwrap_err();
        assert!(e.starts_with("unknown parameter \"sped\""), "{e}");
        let e = with(&[("field", "yes please")]).unwrap_err();
        assert!(e.contains("is not true or false"), "{e}");
    }
}
