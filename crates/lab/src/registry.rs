//! The built-in experiments: the TOML files under `experiments/`, compiled into the binary.
//!
//! `helplab list` and `helplab reproduce` read them from here; `helplab show NAME` prints one
//! so a user can copy and edit it, then run the copy with `helplab run FILE.toml`.

/// One built-in experiment: its file name stem and TOML text.
#[derive(Debug, Clone, Copy)]
pub struct BuiltIn {
    /// The name, equal to the file's stem and to its `name` key.
    pub name: &'static str,
    /// The TOML source.
    pub source: &'static str,
}

macro_rules! built_in {
    ($($name:literal),* $(,)?) => {
        &[$(BuiltIn { name: $name, source: include_str!(concat!("../../../experiments/", $name, ".toml")) }),*]
    };
}

/// Every built-in experiment, in the order `reproduce` runs them.
pub const BUILT_IN: &[BuiltIn] = built_in![
    "taxi-autonomous",
    "taxi-apprenticeship",
    "taxi-scaling",
    "lock-scaling",
    "robot-taxi",
    "robot-taxi-accuracy",
    "noisy-teacher",
    "taxi-asking",
    "taxi10-asking",
    "robot-taxi-asking",
    "lock-asking",
    "highway-learners",
    "highway-motivational",
    "highway-directive",
    "highway-associative",
    "highway-scaling",
    "highway-human-like",
    "highway-negative",
    "highway-asking",
    "mouse-task",
    "mouse-perturbation",
    "obstacle-avoidance",
    "gmm-components",
    "demo-outlier",
    "nao-reach",
    "nao-obstacle",
    "rotated-objects",
];

/// The built-in experiment called `name`.
pub fn find(name: &str) -> Option<&'static BuiltIn> {
    BUILT_IN.iter().find(|b| b.name == name)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::ExperimentConfig;

    #[test]
    fn every_built_in_parses_with_and_without_quick_and_is_named_after_its_file() {
        for built_in in BUILT_IN {
            for quick in [false, true] {
                let config = ExperimentConfig::parse(built_in.source, built_in.name, quick, &[]).unwrap();
                assert_eq!(config.name, built_in.name);
            }
        }
    }
}
