//! The `SCENARIO[@HZ]` argument of the probing examples: a paper-suite
//! scenario, its LiDAR rate overridden when `@HZ` is given.

/// The scenario `arg` names, at the rate after `@` if there is one; panics
/// naming an unknown scenario.
pub fn scenario_at(arg: &str) -> row_sim::FieldSpec {
    let (name, rate) = match arg.split_once('@') {
        Some((n, r)) => (n, r.parse::<f32>().ok()),
        None => (arg, None),
    };
    let mut spec = row_sim::scenario(name).unwrap_or_else(|| panic!("unknown scenario {name}"));
    if let Some(r) = rate {
        spec.lidar.rate = r;
    }
    spec
}
