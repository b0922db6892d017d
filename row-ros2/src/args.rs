//! ROS 2's command-line habits: `--ros-args` with `-r from:=to`
//! (`--remap`), `-p name:=value` (`--param`, the value read as YAML, as
//! ROS does), `--params-file FILE` (a ROS parameter YAML file: the
//! `row_follow:` or `/**:` table's `ros__parameters`), `--log-level`
//! (accepted, ignored), and the environment: `ROS_DOMAIN_ID`,
//! `ROS_LOCALHOST_ONLY=1` and `ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST` (or
//! `OFF`), which keep every packet on the loopback interface.
//!
//! Later settings win: a `-p` after a `--params-file` overrides it.

use std::collections::BTreeMap;
use std::path::Path;

use serde_yaml::Value;

/// The node's name.
pub const NODE_NAME: &str = "row_follow";

/// What `--ros-args` and the environment said.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct RosArgs {
    /// Topic and service remappings, from → to, both absolute.
    pub remaps: BTreeMap<String, String>,
    /// Parameters by name.
    pub params: BTreeMap<String, Value>,
    /// The DDS domain.
    pub domain_id: u16,
    /// Only the loopback interface.
    pub localhost_only: bool,
}

impl RosArgs {
    /// `name` after remapping (absolute, `/` first).
    pub fn topic(&self, name: &str) -> String {
        let name = absolute(name);
        self.remaps.get(&name).cloned().unwrap_or(name)
    }
}

/// `name` with a leading `/`.
fn absolute(name: &str) -> String {
    if name.starts_with('/') {
        name.to_owned()
    } else {
        format!("/{name}")
    }
}

/// Parses the arguments after the command's own (`tokens`, starting at
/// `--ros-args` if there are any) and the environment (`env` looks a
/// variable up). The error is one sentence naming the argument at fault.
pub fn parse(tokens: &[String], env: impl Fn(&str) -> Option<String>) -> Result<RosArgs, String> {
    let mut out = RosArgs::default();
    if let Some(id) = env("ROS_DOMAIN_ID").filter(|s| !s.trim().is_empty()) {
        out.domain_id = id
            .trim()
            .parse::<u16>()
            .ok()
            .filter(|d| *d <= 232)
            .ok_or_else(|| format!("ROS_DOMAIN_ID {id:?} is not a domain id (0 to 232)"))?;
    }
    let localhost = env("ROS_LOCALHOST_ONLY").is_some_and(|v| v.trim() == "1");
    let range = env("ROS_AUTOMATIC_DISCOVERY_RANGE")
        .is_some_and(|v| matches!(v.trim(), "LOCALHOST" | "OFF"));
    out.localhost_only = localhost || range;

    let mut it = tokens.iter();
    let mut in_ros = false;
    while let Some(t) = it.next() {
        if !in_ros {
            if t == "--ros-args" {
                in_ros = true;
                continue;
            }
            return Err(format!(
                "unexpected argument {t:?} (ROS arguments follow --ros-args)"
            ));
        }
        match t.as_str() {
            "--ros-args" => {}
            "--" => in_ros = false,
            "-r" | "--remap" => {
                let rule = it.next().ok_or("-r needs a FROM:=TO rule")?;
                let (from, to) = split_rule(rule, "-r")?;
                let Some(from) = for_this_node(from) else {
                    continue;
                };
                if from.starts_with("__") {
                    return Err(format!(
                        "-r {rule}: renaming the node or its namespace is not supported"
                    ));
                }
                out.remaps.insert(absolute(from), absolute(to));
            }
            "-p" | "--param" => {
                let rule = it.next().ok_or("-p needs a NAME:=VALUE rule")?;
                let (name, value) = split_rule(rule, "-p")?;
                let Some(name) = for_this_node(name) else {
                    continue;
                };
                let value: Value = serde_yaml::from_str(value)
                    .map_err(|e| format!("-p {rule}: the value is not YAML: {e}"))?;
                out.params.insert(name.to_owned(), value);
            }
            "--params-file" => {
                let file = it.next().ok_or("--params-file needs a FILE")?;
                for (k, v) in params_file(Path::new(file))? {
                    out.params.insert(k, v);
                }
            }
            "--log-level" => {
                it.next().ok_or("--log-level needs a LEVEL")?;
            }
            "--enable-rosout-logs"
            | "--disable-rosout-logs"
            | "--enable-stdout-logs"
            | "--disable-stdout-logs" => {}
            other => return Err(format!("unknown ROS argument {other:?}")),
        }
    }
    Ok(out)
}

/// `name` without a `node:` prefix naming this node; `None` when the prefix
/// names another node (the rule is not for us).
fn for_this_node(name: &str) -> Option<&str> {
    match name.split_once(':') {
        Some((node, rest)) if node == NODE_NAME => Some(rest),
        Some(_) => None,
        None => Some(name),
    }
}

fn split_rule<'a>(rule: &'a str, flag: &str) -> Result<(&'a str, &'a str), String> {
    match rule.split_once(":=") {
        Some((a, b)) if !a.is_empty() => Ok((a, b)),
        _ => Err(format!("{flag} {rule:?} is not of the form NAME:=VALUE")),
    }
}

/// The parameters a ROS 2 parameter file gives this node: the
/// `ros__parameters` of its `row_follow` (or `/row_follow`) and `/**`
/// tables, the node's own winning; nested tables become dotted names.
pub fn params_file(path: &Path) -> Result<BTreeMap<String, Value>, String> {
    let text = std::fs::read_to_string(path)
        .map_err(|e| format!("cannot read the parameter file {}: {e}", path.display()))?;
    let doc: Value = serde_yaml::from_str(&text)
        .map_err(|e| format!("the parameter file {} is not YAML: {e}", path.display()))?;
    let Value::Mapping(nodes) = doc else {
        return Err(format!(
            "the parameter file {} holds no node tables",
            path.display()
        ));
    };
    let mut out = BTreeMap::new();
    for wanted in ["/**", "row_follow", "/row_follow"] {
        let Some(table) = nodes.get(wanted) else {
            continue;
        };
        let Some(params) = table.get("ros__parameters") else {
            return Err(format!(
                "the parameter file {}: table {wanted:?} has no ros__parameters",
                path.display()
            ));
        };
        flatten("", params, &mut out);
    }
    Ok(out)
}

fn flatten(prefix: &str, v: &Value, out: &mut BTreeMap<String, Value>) {
    match v {
        Value::Mapping(m) => {
            for (k, v) in m {
                let key = match k {
                    Value::String(s) => s.clone(),
                    other => serde_yaml::to_string(other)
                        .unwrap_or_default()
                        .trim()
                        .to_owned(),
                };
                let name = if prefix.is_empty() {
                    key
                } else {
                    format!("{prefix}.{key}")
                };
                flatten(&name, v, out);
            }
        }
        other => {
            out.insert(prefix.to_owned(), other.clone());
        }
    }
}

/// A parameter as a number (`name` for the message).
pub fn number(name: &str, v: &Value) -> Result<f64, String> {
    v.as_f64()
        .filter(|x| x.is_finite())
        .ok_or_else(|| format!("parameter {name}: {} is not a finite number", show(v)))
}

/// A parameter as a boolean.
pub fn boolean(name: &str, v: &Value) -> Result<bool, String> {
    v.as_bool()
        .ok_or_else(|| format!("parameter {name}: {} is not true or false", show(v)))
}

/// A parameter as a string.
pub fn string(name: &str, v: &Value) -> Result<String, String> {
    match v {
        Value::String(s) => Ok(s.clone()),
        other => Err(format!("parameter {name}: {} is not a string", show(other))),
    }
}

fn show(v: &Value) -> String {
    serde_yaml::to_string(v)
        .unwrap_or_default()
        .trim()
        .to_owned()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn args(s: &str) -> Vec<String> {
        s.split_whitespace().map(str::to_owned).collect()
    }

    fn no_env(_: &str) -> Option<String> {
        None
    }

    #[test]
    fn remaps_params_and_environment() {
        let a = parse(
            &args("--ros-args -r scan:=/front/scan -r row_follow:cmd_vel:=/base/cmd_vel -r other:odom:=/x -p speed:=0.5 -p field:=true -p pipeline:=pl-ekf --log-level info"),
            |k| match k {
                "ROS_DOMAIN_ID" => Some("7".into()),
                "ROS_AUTOMATIC_DISCOVERY_RANGE" => Some("LOCALHOST".into()),
                _ => None,
            },
        )
        .unwrap();
        assert_eq!(a.topic("/scan"), "/front/scan");
        assert_eq!(a.topic("cmd_vel"), "/base/cmd_vel");
        assert_eq!(a.topic("/odom"), "/odom");
        assert_eq!(number("speed", &a.params["speed"]).unwrap(), 0.5);
        assert!(boolean("field", &a.params["field"]).unwrap());
        assert_eq!(string("pipeline", &a.params["pipeline"]).unwrap(), "pl-ekf");
        assert_eq!(a.domain_id, 7);
        assert!(a.localhost_only);
    }

    #[test]
    fn localhost_only_and_bad_domains() {
        let a = parse(&[], |k| (k == "ROS_LOCALHOST_ONLY").then(|| "1".into())).unwrap();
        assert!(a.localhost_only);
        assert!(!parse(&[], no_env).unwrap().localhost_only);
        let e = parse(&[], |k| (k == "ROS_DOMAIN_ID").then(|| "300".into())).unwrap_err();
        assert!(e.contains("ROS_DOMAIN_ID \"300\""), "{e}");
    }

    #[test]
    fn malformed_arguments_are_named() {
        for (a, what) in [
            ("--ros-args -p speed", "-p \"speed\""),
            ("--ros-args -r", "-r needs"),
            ("--ros-args --bogus", "\"--bogus\""),
            ("stray", "\"stray\""),
            ("--ros-args -r __node:=x", "renaming the node"),
        ] {
            let e = parse(&args(a), no_env).unwrap_err();
            assert!(e.contains(what), "{a}: {e}");
        }
        let e = number("speed", &Value::String("fast".into())).unwrap_err();
        assert_eq!(e, "parameter speed: fast is not a finite number");
    }

    #[test]
    fn a_parameter_file_gives_the_nodes_table_and_the_wildcard() {
        let dir = std::env::temp_dir().join(format!("row-ros2-args-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let file = dir.join("p.yaml");
        std::fs::write(
            &file,
            "/**:\n  ros__parameters:\n    use_sim_time: true\n    speed: 0.3\nrow_follow:\n  ros__parameters:\n    speed: 0.6\n    lidar:\n      x: 0.2\nother:\n  ros__parameters:\n    speed: 9.0\n",
        )
        .unwrap();
        let a = parse(
            &args(&format!(
                "--ros-args --params-file {} -p lane_width:=0.8",
                file.display()
            )),
            no_env,
        )
        .unwrap();
        assert_eq!(a.params["speed"].as_f64(), Some(0.6));
        assert_eq!(a.params["use_sim_time"].as_bool(), Some(true));
        assert_eq!(a.params["lidar.x"].as_f64(), Some(0.2));
        assert_eq!(a.params["lane_width"].as_f64(), Some(0.8));
        let _ = std::fs::remove_dir_all(&dir);
    }
}
