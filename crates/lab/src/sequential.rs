//! `--seeds auto`: enough seeds to decide, by a sequential rule whose error rate is controlled.
//!
//! Every experiment starts at its configured `seeds`. At look `j` (1, 2, ...) an arm behind a
//! comparison still undecided grows to `min(seeds * 2^j, max_seeds)` seeds; the extra seeds are
//! new ones (`seed + n`, `seed + n + 1`, ...), never reruns. An experiment plans
//! `1 + ceil(log2(max_seeds / seeds))` looks, and a run as many as its experiment that plans the
//! most; every verdict of the run is decided at `alpha = 5% / looks` (Bonferroni over the looks),
//! so the chance that any look's interval misses stays within 5% however early a claim is
//! decided. The rule reads only the results, and each (arm, seed) result depends only on the
//! configuration and the seed, so the same command gives the same seeds, verdicts and files, on
//! one machine or on many (`--shard` then `merge` replays the rule on the gathered results).

use crate::config::ExperimentConfig;
use crate::findings::{self, Level, Row};
use crate::runner::{self, RunSummary};
use std::collections::BTreeSet;

/// How many seeds to run: a fixed number for every experiment, or enough to decide.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Seeds {
    /// Exactly this many per arm (overrides the files).
    Fixed(usize),
    /// Each file's count, grown by the sequential rule up to its `max_seeds`.
    Auto,
}

impl std::str::FromStr for Seeds {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        if s.trim() == "auto" {
            return Ok(Seeds::Auto);
        }
        match s.trim().parse::<usize>() {
            Ok(n) if n > 0 => Ok(Seeds::Fixed(n)),
            _ => Err(format!("--seeds {s:?}: a positive number of seeds, or `auto` (enough to decide each claim)")),
        }
    }
}

/// The looks an experiment plans under the rule: 1 + the doublings from `seeds` to `max_seeds`.
pub fn looks(config: &ExperimentConfig) -> usize {
    let (mut n, mut looks) = (config.seeds, 1);
    while n < config.max_seeds() {
        n = (2 * n).min(config.max_seeds());
        looks += 1;
    }
    looks
}

/// The decision level of a run of `configs` under the rule (`auto`) or with fixed seeds.
pub fn level<'a>(configs: impl IntoIterator<Item = &'a ExperimentConfig>, auto: bool) -> Level {
    if !auto {
        return Level::with_looks(1);
    }
    Level::with_looks(configs.into_iter().map(looks).max().unwrap_or(1))
}

/// The seeds an arm has at look `look` if it has been behind an undecided claim at every look.
pub fn target(config: &ExperimentConfig, look: usize) -> usize {
    let mut n = config.seeds;
    for _ in 0..look {
        n = (2 * n).min(config.max_seeds());
    }
    n
}

/// The seed counts per arm, for each summary, that look `look` asks for: arms behind a still
/// undecided comparison grow to the look's target; others keep what they have. `None` when no
/// arm grows (every claim decided, or every undecided one at its cap).
pub fn next_counts(summaries: &[RunSummary], rows: &[Row], look: usize) -> Option<Vec<Vec<usize>>> {
    let wanted: BTreeSet<(String, String)> = findings::undecided_arms(rows);
    let mut grew = false;
    let counts = summaries
        .iter()
        .map(|s| {
            let goal = target(&s.config, look);
            runner::seed_counts(s)
                .into_iter()
                .zip(&s.arm_order)
                .map(|(have, arm)| {
                    if wanted.contains(&(s.experiment.clone(), arm.clone())) && have < goal {
                        grew = true;
                        goal
                    } else {
                        have
                    }
                })
                .collect()
        })
        .collect();
    grew.then_some(counts)
}

/// A line per row left undecided, and how many seeds the rule used, for the report.
pub fn note(rows: &[Row], summaries: &[RunSummary], auto: bool, looks_run: usize) -> String {
    if !auto {
        return "Seeds were fixed for this run (`--seeds N`): no claim got more.".to_string();
    }
    let grown: Vec<String> = summaries
        .iter()
        .filter_map(|s| {
            let counts = runner::seed_counts(s);
            let max = counts.iter().copied().max().unwrap_or(0);
            (max > s.seeds).then(|| format!("{} (up to {max} of at most {})", s.experiment, s.config.max_seeds()))
        })
        .collect();
    let undecided: Vec<&Row> = rows.iter().filter(|r| r.verdict() == findings::Outcome::Undecided).collect();
    let budget_bound =
        undecided.iter().filter(|r| r.outcome.as_ref().is_ok_and(|j| j.parts.iter().any(|p| p.budget_bound))).count();
    format!(
        "Seeds were chosen by `--seeds auto` in {looks_run} look(s): arms behind an undecided claim got more seeds \
         (doubling, up to each experiment's `max_seeds`; none for a comparison held open by capped seeds, which \
         only a larger budget could decide). {} {} row(s) stayed undecided, {budget_bound} of them held open by \
         capped seeds.",
        if grown.is_empty() {
            "No experiment needed more seeds than configured.".to_string()
        } else {
            format!("Experiments that got more seeds: {}.", grown.join(", "))
        },
        undecided.len(),
    )
}
