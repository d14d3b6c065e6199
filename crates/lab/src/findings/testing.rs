//! Runs made by hand for the findings' tests: per-seed results, summarised as the runner does.

use crate::config::ExperimentConfig;
use crate::runner::{RunSummary, SeedResult};
use std::collections::BTreeMap;

/// One arm of a hand-made run: its name, seeds reached (the first ones), and per metric its seed
/// values (one value stands for every seed) and how many of the last seeds are capped.
pub struct FakeArm {
    pub name: String,
    pub n_reached: usize,
    pub metrics: Vec<(&'static str, Vec<f64>, usize)>,
}

/// An arm whose metrics have the same value at every seed, none capped.
pub fn arm(name: &str, n_reached: usize, medians: &[(&'static str, f64)]) -> FakeArm {
    FakeArm { name: name.into(), n_reached, metrics: medians.iter().map(|(m, v)| (*m, vec![*v], 0)).collect() }
}

/// The seeds of a hand-made arm: the longest metric's values, or 10.
fn n_seeds(a: &FakeArm) -> usize {
    a.metrics.iter().map(|(_, v, _)| v.len()).filter(|&n| n > 1).max().unwrap_or(10).max(a.n_reached.min(10))
}

/// A run of the built-in `experiment` with these arms (seeds 0, 1, ... of each).
pub fn run(experiment: &str, arms: Vec<FakeArm>) -> RunSummary {
    let source = crate::registry::find(experiment).unwrap().source;
    let config = ExperimentConfig::parse(source, experiment, false, &[]).unwrap();
    let mut summaries = BTreeMap::new();
    let mut per_seed = BTreeMap::new();
    let mut arm_seeds = BTreeMap::new();
    let mut order = Vec::new();
    for a in arms {
        let n = n_seeds(&a);
        let seeds: Vec<SeedResult> = (0..n)
            .map(|i| {
                let mut r = SeedResult { seed: config.seed + i as u64, reached: i < a.n_reached, ..Default::default() };
                for (metric, values, n_capped) in &a.metrics {
                    let v = if values.len() == 1 { values[0] } else { values[i] };
                    r.metrics.insert(metric.to_string(), v);
                    if i + n_capped >= n {
                        r.capped.insert(metric.to_string());
                    }
                }
                r
            })
            .collect();
        order.push(a.name.clone());
        summaries.insert(a.name.clone(), crate::runner::summarise_arm(&a.name, &seeds, "optimal policy".into()));
        arm_seeds.insert(a.name.clone(), n);
        per_seed.insert(a.name, seeds);
    }
    RunSummary {
        experiment: experiment.into(),
        seeds: config.seeds,
        arm_seeds,
        arm_order: order,
        config,
        arms: summaries,
        per_seed,
        curve_specs: Vec::new(),
        curves: Default::default(),
        elapsed_seconds: 0.0,
    }
}
