//! The `robust` ablation switches from the environment, for the examples
//! that run with the `ablation` feature: `SET=name=value,...` overrides
//! parameters, `OFF=component,...` switches components off (see
//! `row_core::pipeline::ablation`).

/// Applies `SET` and `OFF`; panics naming an unknown parameter or component.
pub fn apply() {
    use row_core::pipeline::ablation;
    if let Ok(set) = std::env::var("SET") {
        for kv in set.split(',').filter(|n| !n.is_empty()) {
            let (k, v) = kv.split_once('=').expect("SET takes name=value");
            assert!(
                ablation::set_parameter(k, v.parse().expect("a number")),
                "unknown parameter {k}"
            );
        }
    }
    if let Ok(off) = std::env::var("OFF") {
        let mut mask = 0;
        for name in off.split(',').filter(|n| !n.is_empty()) {
            mask |= ablation::COMPONENTS
                .iter()
                .find(|(n, _)| *n == name)
                .unwrap_or_else(|| panic!("unknown component {name}"))
                .1;
        }
        ablation::set_off(mask);
    }
}
