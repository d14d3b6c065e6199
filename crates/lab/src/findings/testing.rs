//! Summaries made by hand for the findings' tests.

use crate::config::ExperimentConfig;
use crate::runner::{ArmSummary, RunSummary};
use crate::stats::Summary;
use std::collections::BTreeMap;

/// One arm of a hand-made run: its name, seeds reached, and per metric its seed values and how
/// many of them are capped.
pub struct FakeArm {
    pub name: String,
    pub n_reached: usize,
    pub metrics: Vec<(&'static str, Vec<f64>, usize)>,
}

/// An arm whose metrics have one value each (its median), none capped.
pub fn arm(name: &str, n_reached: usize, medians: &[(&'static str, f64)]) -> FakeArm {
    FakeArm { name: name.into(), n_reached, metrics: medians.iter().map(|(m, v)| (*m, vec![*v], 0)).collect() }
}

/// A run of the built-in `experiment` with these arms (10 seeds).
pub fn run(experiment: &str, arms: Vec<FakeArm>) -> RunSummary {
    let source = crate::registry::find(experiment).unwrap().source;
    let config = ExperimentConfig::parse(source, experiment, false, &[]).unwrap();
    let mut summaries = BTreeMap::new();
    let mut order = Vec::new();
    for a in arms {
        let mut metrics = BTreeMap::new();
        let mut capped = BTreeMap::new();
        for (metric, values, n_capped) in a.metrics {
            metrics.insert(metric.to_string(), Summary::of(&values).unwrap());
            if n_capped > 0 {
                capped.insert(metric.to_string(), n_capped);
            }
        }
        order.push(a.name.clone());
        summaries.insert(
            a.name,
            ArmSummary { metrics, n_reached: a.n_reached, reached_criterion: "optimal policy".into(), capped },
        );
    }
    RunSummary {
        experiment: experiment.into(),
        seeds: 10,
        arm_order: order,
        config,
        arms: summaries,
        per_seed: Default::default(),
        curve_specs: Vec::new(),
        curves: Default::default(),
        elapsed_seconds: 0.0,
    }
}
