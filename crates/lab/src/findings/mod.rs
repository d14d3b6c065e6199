//! The claims the report checks: the thesis's findings, the published numbers it compares with,
//! and the issues' targets, each declared as data and judged against this run's seeds.
//!
//! A [`Claim`] names what it compares ([`Measure`]s: experiment, arm, metric) and how ([`Test`]);
//! [`judge_all`] judges every claim and [`section`] prints one table per chapter, [`claims_json`]
//! the same rows for a program. Every comparison is a statistic over seeds with a bootstrap
//! interval (`crate::confidence`): a median against a reference, the paired difference or ratio
//! of two arms' medians, a fraction of seeds with its exact interval, a growth rate fitted over
//! sizes. A comparison **holds** when its whole interval is on the claimed side, **does not
//! hold** when it is wholly on the other side, and is **undecided** at its number of seeds when
//! the interval straddles the reference. Nothing is left out: a claim whose experiment, arm or
//! metric is missing, or whose seeds gave no value, is a row that says `not measured` and why.
//! A seed capped by its budget stays a lower bound inside the resampling, so it can show that
//! something is large, never that it is small.
//!
//! Universal claims ("in every seed", "never") are read as rates: at least (at most)
//! [`UNIVERSAL_RATE`] of runs, judged on the Clopper-Pearson interval, since no number of seeds
//! can show a rate of exactly 1.

mod apprenticeship;
mod asking;
mod baselines;
mod demonstration;
mod instruction;

use crate::confidence::{self, Combine, Estimate, Interval, Obs, Statistic};
use crate::config::ArmConfig;
use crate::format::number;
use crate::runner::{ArmSummary, RunSummary};
use serde::Serialize;
use std::fmt::Write as _;

/// The rate a universal claim is read as: "every seed" means at least this fraction of runs,
/// "no seed" at most one minus it.
pub const UNIVERSAL_RATE: f64 = 0.8;

/// The most a "no seed" claim allows: `1 - UNIVERSAL_RATE`, rounded so that it prints as 0.2.
pub fn universal_none() -> f64 {
    ((1.0 - UNIVERSAL_RATE) * 1e9).round() / 1e9
}

/// The error rate of every verdict: 5%, split evenly across the looks of a sequential run.
pub const ALPHA: f64 = 0.05;

/// The part of the thesis (or the literature) a claim belongs to; the report has one table each.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Chapter {
    /// Autonomous learners against Diuk, Cohen and Littman 2008.
    Baselines,
    /// Chapter 2, learning by demonstration.
    Demonstration,
    /// Chapter 3, generalized apprenticeship learning.
    Apprenticeship,
    /// Chapter 4, modes of human instruction.
    Instruction,
    /// Beyond the thesis: the agent asks, the teacher chooses (issue 13).
    Asking,
}

impl Chapter {
    const ALL: [Chapter; 5] =
        [Chapter::Demonstration, Chapter::Apprenticeship, Chapter::Instruction, Chapter::Asking, Chapter::Baselines];

    fn title(self) -> &'static str {
        match self {
            Chapter::Baselines => "Autonomous baselines (Diuk, Cohen and Littman 2008)",
            Chapter::Demonstration => "Chapter 2: learning by demonstration",
            Chapter::Apprenticeship => "Chapter 3: generalized apprenticeship learning",
            Chapter::Instruction => "Chapter 4: modes of human instruction",
            Chapter::Asking => "Beyond the thesis: the agent asks, the teacher chooses",
        }
    }

    /// Its short name in claim ids and JSON.
    fn key(self) -> &'static str {
        match self {
            Chapter::Baselines => "baselines",
            Chapter::Demonstration => "ch2",
            Chapter::Apprenticeship => "ch3",
            Chapter::Instruction => "ch4",
            Chapter::Asking => "asking",
        }
    }
}

/// One metric of one arm of one experiment.
#[derive(Debug, Clone, PartialEq, Eq, PartialOrd, Ord, Serialize)]
pub struct Measure {
    /// The experiment's name.
    pub experiment: &'static str,
    /// The arm's name.
    pub arm: String,
    /// The metric's key in the results.
    pub metric: &'static str,
}

/// Shorthand for a [`Measure`].
pub fn at(experiment: &'static str, arm: impl Into<String>, metric: &'static str) -> Measure {
    Measure { experiment, arm: arm.into(), metric }
}

/// How two numbers are compared.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Cmp {
    /// Strictly smaller.
    Less,
    /// Smaller or equal.
    AtMost,
    /// Strictly larger.
    Greater,
    /// Larger or equal.
    AtLeast,
}

impl Cmp {
    fn symbol(self) -> &'static str {
        match self {
            Cmp::Less => "<",
            Cmp::AtMost => "<=",
            Cmp::Greater => ">",
            Cmp::AtLeast => ">=",
        }
    }

    /// Whether the claim wants the left side small (so a smaller seed is an improvement).
    fn wants_small(self) -> bool {
        matches!(self, Cmp::Less | Cmp::AtMost)
    }

    /// The verdict on "statistic cmp reference" from the statistic's interval: holds when the
    /// whole interval is on the claimed side, does not hold when it is wholly on the other side.
    pub fn verdict(self, ci: Interval, reference: f64) -> Outcome {
        let (holds, fails) = match self {
            Cmp::Less => (ci.hi < reference, ci.lo >= reference),
            Cmp::AtMost => (ci.hi <= reference, ci.lo > reference),
            Cmp::Greater => (ci.lo > reference, ci.hi <= reference),
            Cmp::AtLeast => (ci.lo >= reference, ci.hi < reference),
        };
        if holds {
            Outcome::Holds
        } else if fails {
            Outcome::DoesNotHold
        } else {
            Outcome::Undecided
        }
    }
}

/// A row's verdict: the four outcomes of issue 20.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Outcome {
    /// The whole interval is on the claimed side.
    Holds,
    /// The whole interval is on the other side.
    DoesNotHold,
    /// The interval straddles the reference at this many seeds.
    Undecided,
    /// The claim's experiment, arm or metric gave no value.
    NotMeasured,
}

impl Outcome {
    /// Several comparisons that must all hold: holds when every one does, does not hold when
    /// any does not, undecided otherwise.
    fn all(outcomes: impl IntoIterator<Item = Outcome>) -> Outcome {
        let mut result = Outcome::Holds;
        for o in outcomes {
            match o {
                Outcome::DoesNotHold => return Outcome::DoesNotHold,
                Outcome::Undecided | Outcome::NotMeasured => result = Outcome::Undecided,
                Outcome::Holds => {}
            }
        }
        result
    }
}

/// Which arms of an experiment a pooled test reads.
pub enum Arms {
    /// These arms, by name.
    Named(Vec<String>),
    /// Every arm whose `group` starts with this prefix, in the experiment's order.
    Group(&'static str),
    /// Every arm of the experiment (the per-seed test leaves out the seeds it does not judge).
    All,
}

/// One seed's pass or fail for a [`Test::Fraction`]: `None` when the seed did not measure it.
/// The arm's configuration is given where the experiment file lists its arms.
pub type SeedTest = dyn Fn(Option<&ArmConfig>, &crate::runner::SeedResult) -> Option<bool> + Send + Sync;

/// What a claim compares, and how.
pub enum Test {
    /// The median of one measure against a fixed reference (a published number, a target).
    Median {
        /// What is measured.
        of: Measure,
        /// How it must compare with the reference.
        cmp: Cmp,
        /// The reference value.
        reference: f64,
    },
    /// The medians of two measures compared, through the difference `left - right` (paired over
    /// the seeds both ran when they are arms of one experiment) against 0.
    Between {
        /// The left side.
        left: Measure,
        /// How left must compare with right.
        cmp: Cmp,
        /// The right side.
        right: Measure,
    },
    /// The ratio of two medians at most a bound (e.g. human effort with asking against the
    /// thesis's protocol), paired like [`Test::Between`]. A capped numerator leaves the ratio's
    /// top open; a capped denominator only makes the true ratio smaller.
    Ratio {
        /// The numerator.
        of: Measure,
        /// The denominator.
        to: Measure,
        /// The largest ratio for which the claim holds.
        at_most: f64,
    },
    /// Medians strictly increasing in the order given (each neighbour a [`Test::Between`]).
    Ascending(Vec<Measure>),
    /// A universal claim on the arm's own criterion: reached in every seed (`all`) or in none,
    /// read as a rate of at least (at most) [`UNIVERSAL_RATE`] of runs (1 - it).
    Reached {
        /// The experiment.
        experiment: &'static str,
        /// The arm.
        arm: String,
        /// All seeds (true) or no seed (false).
        all: bool,
    },
    /// The fraction of seeds, pooled over arms, that pass a per-seed test, with its exact
    /// interval, against a reference rate.
    Fraction {
        /// The experiment.
        experiment: &'static str,
        /// The arms pooled.
        arms: Arms,
        /// What a passing seed is, in words ("no valid trace in the second half").
        passing: &'static str,
        /// The per-seed test.
        test: Box<SeedTest>,
        /// How the rate must compare with the reference.
        cmp: Cmp,
        /// The reference rate.
        reference: f64,
    },
    /// A growth claim: the factor per unit of the arms' `x` (exp of the fitted slope of the log
    /// median over the sizes run, seeds resampled within each size) compared by `cmp` with
    /// `factor` (at least a rate for "exponential", at most one for "at most polynomial").
    Growth {
        /// The experiment.
        experiment: &'static str,
        /// The arms, a group with an `x` each.
        group: &'static str,
        /// The metric.
        metric: &'static str,
        /// What a unit of x is ("extra tumbler").
        unit: &'static str,
        /// How the fitted factor must compare with `factor`.
        cmp: Cmp,
        /// The factor per unit the claim names.
        factor: f64,
    },
    /// A gap that widens: `wide[0] - wide[1]` larger than `narrow[0] - narrow[1]` (medians; the
    /// four arms paired over their common seeds when they are arms of one experiment), e.g. one
    /// learner falling further behind another as a domain grows.
    WiderGap {
        /// The gap that must be wider (left minus right).
        wide: [Measure; 2],
        /// The gap it is compared with.
        narrow: [Measure; 2],
    },
    /// Every one of these tests (a claim with several conditions).
    All(Vec<Test>),
}

/// A claim: a statement, where it comes from, and the test that decides it.
pub struct Claim {
    /// Which table it goes in.
    pub chapter: Chapter,
    /// Where the claim comes from: a thesis section, a paper, or an issue's target.
    pub source: &'static str,
    /// The claim, in a sentence.
    pub statement: String,
    /// How it is decided.
    pub test: Test,
    /// Measures shown beside the judged ones, for context (not judged).
    pub beside: Vec<Measure>,
}

impl Claim {
    /// A claim with nothing shown beside its test.
    pub fn new(chapter: Chapter, source: &'static str, statement: impl Into<String>, test: Test) -> Self {
        Self { chapter, source, statement: statement.into(), test, beside: Vec::new() }
    }

    /// The same claim, showing `measures` beside its test.
    pub fn with_beside(mut self, measures: Vec<Measure>) -> Self {
        self.beside = measures;
        self
    }
}

/// A metric's median across seeds, with how far it can be trusted (for text and context).
#[derive(Debug, Clone, Copy)]
pub struct Value {
    /// The median over the finite values.
    pub median: f64,
    /// Seeds.
    pub n: usize,
    /// Seeds whose value was finite.
    pub n_finite: usize,
    /// Seeds whose value is capped by the budget.
    pub capped: usize,
    /// Whether the median is only a lower bound (it falls among capped seeds).
    pub lower_bound: bool,
}

impl Value {
    /// The value as the tables print it: `1,234`, or `>= 100,000 (10/10 seeds capped)` when the
    /// median is a lower bound, with the capped and non-finite counts where there are any.
    pub fn show(&self) -> String {
        let mut out = show_median(self.median, self.lower_bound);
        let mut notes = Vec::new();
        if self.capped > 0 {
            notes.push(format!("{}/{} seeds capped at the budget", self.capped, self.n));
        }
        if self.n_finite < self.n {
            notes.push(format!("{}/{} seeds finite", self.n_finite, self.n));
        }
        if !notes.is_empty() {
            let _ = write!(out, " ({})", notes.join(", "));
        }
        out
    }
}

/// A median as the tables print it: `1,234`, or `>= 1,234` when it is only a lower bound.
pub fn show_median(median: f64, lower_bound: bool) -> String {
    if lower_bound {
        format!(">= {}", number(median))
    } else {
        number(median)
    }
}

/// Whether a median over `n` seeds of which `capped` are capped is only a lower bound: capped
/// seeds hold the budget, the largest values, so the median is one of them (or the mean of one
/// and a measured value) once at least half are capped.
pub fn median_is_lower_bound(n: usize, capped: usize) -> bool {
    capped > 0 && 2 * capped >= n
}

/// An estimate as the tables print it: a number, `>= x` when it rests on capped seeds that
/// could only make it larger, `<= x` when they could only make it smaller.
pub fn show_estimate(e: &Estimate) -> String {
    if !e.low.is_finite() && !e.high.is_finite() {
        "unknown (capped on both sides)".to_string()
    } else if e.is_exact() {
        number(e.low)
    } else if e.high == f64::INFINITY || !e.high.is_finite() {
        format!(">= {}", number(e.low))
    } else if !e.low.is_finite() {
        format!("<= {}", number(e.high))
    } else {
        format!("{} to {}", number(e.low), number(e.high))
    }
}

/// An interval as the tables print it: `[4,650, >= 30,000]` when its top is open (capped seeds).
pub fn show_interval(i: &Interval) -> String {
    let lo = if i.lo.is_finite() {
        number(i.lo)
    } else if i.lo_known.is_finite() {
        format!("<= {}", number(i.lo_known))
    } else {
        "-inf".to_string()
    };
    let hi = if i.hi.is_finite() {
        number(i.hi)
    } else if i.hi_known.is_finite() {
        format!(">= {}", number(i.hi_known))
    } else {
        "+inf".to_string()
    };
    format!("[{lo}, {hi}]")
}

/// One metric's seeds: their numbers, and each value as measured or as a lower bound.
#[derive(Debug, Clone)]
pub struct Sample {
    /// The seeds, in the run's order.
    pub seeds: Vec<u64>,
    /// Their values.
    pub obs: Vec<Obs>,
}

impl Sample {
    /// The values of the seeds both samples ran, in this sample's order (for paired tests).
    fn common(&self, other: &Sample) -> (Vec<Obs>, Vec<Obs>) {
        let mut mine = Vec::new();
        let mut theirs = Vec::new();
        for (seed, obs) in self.seeds.iter().zip(&self.obs) {
            if let Some(j) = other.seeds.iter().position(|s| s == seed) {
                mine.push(*obs);
                theirs.push(other.obs[j]);
            }
        }
        (mine, theirs)
    }
}

/// This run's summaries, looked up with reasons for what is missing.
pub struct Runs<'a>(pub &'a [RunSummary]);

impl<'a> Runs<'a> {
    /// The run of `experiment`.
    pub fn run(&self, experiment: &str) -> Result<&'a RunSummary, String> {
        self.0.iter().find(|s| s.experiment == experiment).ok_or_else(|| format!("{experiment} did not run"))
    }

    /// The summary of `arm` in `experiment`.
    pub fn arm(&self, experiment: &str, arm: &str) -> Result<&'a ArmSummary, String> {
        self.run(experiment)?.arms.get(arm).ok_or_else(|| format!("{experiment} has no arm \"{arm}\""))
    }

    /// The per-seed results of `arm` in `experiment`.
    pub fn seeds(&self, experiment: &str, arm: &str) -> Result<&'a [crate::runner::SeedResult], String> {
        self.arm(experiment, arm)?;
        self.run(experiment)?
            .per_seed
            .get(arm)
            .map(Vec::as_slice)
            .ok_or_else(|| format!("{experiment} kept no per-seed results of {arm}"))
    }

    /// The median of a measure, with its capped and finite counts.
    pub fn value(&self, m: &Measure) -> Result<Value, String> {
        let arm = self.arm(m.experiment, &m.arm)?;
        let s = arm
            .metrics
            .get(m.metric)
            .ok_or_else(|| format!("{} / {} has no metric {}", m.experiment, m.arm, m.metric))?;
        if s.n_finite == 0 {
            return Err(format!("no seed of {} / {} gave a finite {}", m.experiment, m.arm, m.metric));
        }
        let capped = arm.capped.get(m.metric).copied().unwrap_or(0);
        Ok(Value {
            median: s.median,
            n: s.n,
            n_finite: s.n_finite,
            capped,
            lower_bound: median_is_lower_bound(s.n, capped),
        })
    }

    /// A measure's seeds, each measured or a lower bound. Errors as [`Runs::value`] does.
    pub fn sample(&self, m: &Measure) -> Result<Sample, String> {
        self.value(m)?;
        let seeds = self.seeds(m.experiment, &m.arm)?;
        let mut sample = Sample { seeds: Vec::new(), obs: Vec::new() };
        for s in seeds {
            let value = s.metrics.get(m.metric).copied().unwrap_or(f64::NAN);
            sample.seeds.push(s.seed);
            sample.obs.push(Obs { value, capped: s.capped.contains(m.metric) });
        }
        Ok(sample)
    }

    /// Seeds that reached the arm's criterion, seeds, and the criterion's name.
    pub fn reached(&self, experiment: &str, arm: &str) -> Result<(usize, usize, &'a str), String> {
        let a = self.arm(experiment, arm)?;
        let seeds = self.seeds(experiment, arm)?;
        Ok((seeds.iter().filter(|s| s.reached).count(), seeds.len(), a.reached_criterion.as_str()))
    }

    /// The arms of `experiment` that `arms` names, in the run's order, with their configurations
    /// where the experiment file lists its arms (a demonstration study builds its own).
    fn arms(&self, experiment: &str, arms: &Arms) -> Result<Vec<(&'a str, Option<&'a ArmConfig>)>, String> {
        let run = self.run(experiment)?;
        let config_of = |name: &str| run.config.arms.iter().find(|a| a.name == name);
        let chosen: Vec<(&str, Option<&ArmConfig>)> = match arms {
            Arms::Named(names) => names
                .iter()
                .map(|n| {
                    self.arm(experiment, n)?;
                    let name = run.arm_order.iter().find(|a| *a == n).expect("the arm exists").as_str();
                    Ok((name, config_of(n)))
                })
                .collect::<Result<_, String>>()?,
            Arms::Group(prefix) => run
                .config
                .arms
                .iter()
                .filter(|a| a.group.as_deref().is_some_and(|g| g.starts_with(prefix)))
                .map(|a| (a.name.as_str(), Some(a)))
                .collect(),
            Arms::All => run.arm_order.iter().map(|a| (a.as_str(), config_of(a))).collect(),
        };
        if chosen.is_empty() {
            return Err(match arms {
                Arms::Group(prefix) => format!("{experiment} has no arm in a group starting {prefix:?}"),
                _ => format!("{experiment} has no arm"),
            });
        }
        Ok(chosen)
    }
}

/// The significance of the run's verdicts: `alpha` for each, the 5% split over the looks of a
/// sequential run (`--seeds auto`), so that the chance that any look errs stays within 5%.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Level {
    /// The error rate each verdict is decided at.
    pub alpha: f64,
    /// The looks it was split over (1 for a fixed number of seeds).
    pub looks: usize,
}

impl Level {
    /// The level of a run with `looks` planned looks.
    pub fn with_looks(looks: usize) -> Self {
        let looks = looks.max(1);
        Self { alpha: ALPHA / looks as f64, looks }
    }

    /// The confidence of the decision intervals, as a percentage.
    fn percent(&self) -> String {
        let p = 100.0 * (1.0 - self.alpha);
        if (p - p.round()).abs() < 1e-9 {
            format!("{p:.0}%")
        } else {
            format!("{p:.2}%")
        }
    }
}

/// What a comparison is against: a number, or another measure.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(untagged)]
pub enum Reference {
    /// A fixed value (a published number, a target, a rate).
    Value(f64),
    /// Another arm's statistic.
    Measure(Measure),
}

/// One comparison of a claim, judged.
#[derive(Debug, Clone, PartialEq)]
pub struct Part {
    /// What it reads.
    pub measures: Vec<Measure>,
    /// The statistic judged, in words.
    pub statistic: String,
    /// What the statistic is compared with.
    pub reference: Reference,
    /// How.
    pub cmp: Cmp,
    /// The number the statistic is compared with (the reference value, or 0 for a difference).
    pub threshold: f64,
    /// The statistic on the seeds run.
    pub estimate: Estimate,
    /// Its 95% interval.
    pub ci95: Interval,
    /// Its interval at the run's decision level (equal to `ci95` with one look).
    pub ci: Interval,
    /// Seeds behind it (pooled units for a fraction; the fewest of a size for a growth).
    pub n_seeds: usize,
    /// Its verdict, on `ci`.
    pub verdict: Outcome,
    /// Whether the seeds' own estimate already straddles the reference because of capped seeds:
    /// more seeds of the same budget cannot decide it (a larger budget could), so the sequential
    /// rule does not add any.
    pub budget_bound: bool,
    /// For two arms: the probability that a seed of the left improves on one of the right, with
    /// its 95% interval.
    pub poi: Option<(f64, Interval)>,
    /// The same comparison on interquartile means (rliable's IQM), with its 95% interval, shown
    /// beside the median's (not judged).
    pub iqm: Option<(Estimate, Interval)>,
    /// In words, with the numbers.
    pub text: String,
}

/// A claim's comparisons, judged.
#[derive(Debug, Clone, PartialEq)]
pub struct Judged {
    /// Each comparison.
    pub parts: Vec<Part>,
    /// What was measured, in words.
    pub text: String,
    /// The verdict.
    pub verdict: Outcome,
}

impl Judged {
    fn of_parts(mut parts: Vec<Part>) -> Self {
        for p in &mut parts {
            let own = Interval::new(p.estimate.low, p.estimate.high);
            p.budget_bound = p.verdict == Outcome::Undecided
                && !p.estimate.is_exact()
                && p.cmp.verdict(own, p.threshold) == Outcome::Undecided;
            if p.budget_bound {
                p.text.push_str(
                    " (capped seeds leave the estimate itself open: a larger budget, not more seeds, would decide it)",
                );
            }
        }
        let verdict = Outcome::all(parts.iter().map(|p| p.verdict));
        let text = parts.iter().map(|p| p.text.as_str()).collect::<Vec<_>>().join("; ");
        Self { parts, text, verdict }
    }

    /// The fewest seeds behind any comparison.
    pub fn n_seeds(&self) -> usize {
        self.parts.iter().map(|p| p.n_seeds).min().unwrap_or(0)
    }
}

/// The interval at `alpha` and at 5% of a bootstrap, or why there is none.
fn intervals(
    groups: &[&[Obs]],
    paired: bool,
    combine: Combine,
    level: Level,
    seed: u64,
) -> Result<(Estimate, Interval, Interval), String> {
    let boot = |alpha| confidence::bootstrap(groups, paired, Statistic::Median, combine, alpha, seed);
    let (estimate, ci95) = boot(ALPHA).ok_or("no seed gave a value")?;
    let ci = if level.alpha == ALPHA { ci95 } else { boot(level.alpha).ok_or("no seed gave a value")?.1 };
    Ok((estimate, ci95, ci))
}

/// The interquartile means' comparison at 95%, beside the medians'.
fn iqm(groups: &[&[Obs]], paired: bool, combine: Combine, seed: u64) -> Option<(Estimate, Interval)> {
    confidence::bootstrap(groups, paired, Statistic::Iqm, combine, ALPHA, seed ^ 2)
}

/// The level note printed after an interval when it is not the plain 95%.
fn level_note(level: Level) -> String {
    if level.looks > 1 {
        format!(" ({}, {} looks)", level.percent(), level.looks)
    } else {
        String::new()
    }
}

fn median_part(runs: &Runs, of: &Measure, cmp: Cmp, reference: f64, level: Level, seed: u64) -> Result<Part, String> {
    let sample = runs.sample(of)?;
    let (estimate, ci95, ci) = intervals(&[&sample.obs], false, Combine::One, level, seed)?;
    let value = runs.value(of)?;
    let mut text = format!(
        "{} / {}: median {} = {} {}{} over {} seeds",
        of.experiment,
        of.arm,
        of.metric,
        show_estimate(&estimate),
        show_interval(&ci),
        level_note(level),
        sample.obs.len()
    );
    if value.capped > 0 {
        let _ = write!(text, " ({} capped at the budget)", value.capped);
    }
    if value.n_finite < value.n {
        let _ = write!(text, " ({}/{} finite)", value.n_finite, value.n);
    }
    text.push_str(&probe_note(runs, of));
    let _ = write!(text, " (claim: {} {})", cmp.symbol(), number(reference));
    Ok(Part {
        measures: vec![of.clone()],
        statistic: "median".into(),
        reference: Reference::Value(reference),
        cmp,
        threshold: reference,
        estimate,
        ci95,
        ci,
        n_seeds: sample.obs.len(),
        verdict: cmp.verdict(ci, reference),
        budget_bound: false,
        poi: None,
        iqm: iqm(&[&sample.obs], false, Combine::One, seed),
        text,
    })
}

/// Two measures' samples, paired over their common seeds when they are arms of one experiment.
fn two_samples(runs: &Runs, left: &Measure, right: &Measure) -> Result<(Vec<Obs>, Vec<Obs>, bool), String> {
    let (l, r) = (runs.sample(left)?, runs.sample(right)?);
    if left.experiment == right.experiment {
        let (a, b) = l.common(&r);
        if a.is_empty() {
            return Err(format!("{} / {} and {} share no seed", left.experiment, left.arm, right.arm));
        }
        Ok((a, b, true))
    } else {
        Ok((l.obs, r.obs, false))
    }
}

fn between_part(
    runs: &Runs,
    left: &Measure,
    cmp: Cmp,
    right: &Measure,
    level: Level,
    seed: u64,
) -> Result<Part, String> {
    let (l, r, paired) = two_samples(runs, left, right)?;
    let (estimate, ci95, ci) = intervals(&[&l, &r], paired, Combine::Difference, level, seed)?;
    let name = |m: &Measure| {
        if left.experiment == right.experiment {
            m.arm.clone()
        } else {
            format!("{} / {}", m.experiment, m.arm)
        }
    };
    let metric = if left.metric == right.metric {
        left.metric.to_string()
    } else {
        format!("{} against {}", left.metric, right.metric)
    };
    let poi = confidence::probability_of_improvement(&l, &r, cmp.wants_small(), ALPHA, seed ^ 1);
    let (lv, rv) = (runs.value(left)?, runs.value(right)?);
    let mut text = format!(
        "median {metric}: {} {} {} {} {}; difference {} {}{} over {} seeds{}",
        name(left),
        lv.show(),
        cmp.symbol(),
        name(right),
        rv.show(),
        show_estimate(&estimate),
        show_interval(&ci),
        level_note(level),
        l.len().min(r.len()),
        if paired { ", paired" } else { "" }
    );
    if let Some((p, pi)) = poi {
        let _ = write!(
            text,
            ", P(left {} right) {:.2} [{:.2}, {:.2}]",
            if cmp.wants_small() { "<" } else { ">" },
            p,
            pi.lo,
            pi.hi
        );
    }
    Ok(Part {
        measures: vec![left.clone(), right.clone()],
        statistic: format!("difference of medians (left - right{})", if paired { ", paired" } else { "" }),
        reference: Reference::Measure(right.clone()),
        cmp,
        threshold: 0.0,
        estimate,
        ci95,
        ci,
        n_seeds: l.len().min(r.len()),
        verdict: cmp.verdict(ci, 0.0),
        budget_bound: false,
        poi,
        iqm: iqm(&[&l, &r], paired, Combine::Difference, seed),
        text,
    })
}

fn ratio_part(runs: &Runs, of: &Measure, to: &Measure, at_most: f64, level: Level, seed: u64) -> Result<Part, String> {
    let d = runs.value(to)?;
    if d.median <= 0.0 {
        return Err(format!(
            "the median {} of {} / {} is {}: no ratio",
            to.metric,
            to.experiment,
            to.arm,
            number(d.median)
        ));
    }
    let (l, r, paired) = two_samples(runs, of, to)?;
    let (estimate, ci95, ci) = intervals(&[&l, &r], paired, Combine::Ratio, level, seed)?;
    let n = runs.value(of)?;
    let ratio = |v: f64| if v.is_finite() { format!("{v:.2}") } else { v.to_string() };
    let shown_ratio = if estimate.is_exact() {
        ratio(estimate.low)
    } else if !estimate.high.is_finite() {
        format!(">= {}", ratio(estimate.low))
    } else if estimate.low <= 0.0 {
        format!("<= {}", ratio(estimate.high))
    } else {
        format!("{} to {}", ratio(estimate.low), ratio(estimate.high))
    };
    let text = format!(
        "median {}: {} {} against {} {}, ratio {shown_ratio} {}{} over {} seeds{} (claim: <= {at_most})",
        of.metric,
        of.arm,
        n.show(),
        to.arm,
        d.show(),
        show_interval(&ci),
        level_note(level),
        l.len().min(r.len()),
        if paired { ", paired" } else { "" }
    );
    Ok(Part {
        measures: vec![of.clone(), to.clone()],
        statistic: format!("ratio of medians{}", if paired { " (paired)" } else { "" }),
        reference: Reference::Value(at_most),
        cmp: Cmp::AtMost,
        threshold: at_most,
        estimate,
        ci95,
        ci,
        n_seeds: l.len().min(r.len()),
        verdict: Cmp::AtMost.verdict(ci, at_most),
        budget_bound: false,
        poi: None,
        iqm: iqm(&[&l, &r], paired, Combine::Ratio, seed),
        text,
    })
}

fn wider_gap_part(
    runs: &Runs,
    wide: &[Measure; 2],
    narrow: &[Measure; 2],
    level: Level,
    seed: u64,
) -> Result<Part, String> {
    let measures = [&wide[0], &wide[1], &narrow[0], &narrow[1]];
    let samples: Vec<Sample> = measures.iter().map(|m| runs.sample(m)).collect::<Result<_, _>>()?;
    let paired = measures.iter().all(|m| m.experiment == wide[0].experiment);
    let groups: Vec<Vec<Obs>> = if paired {
        // The seeds all four ran, in the first's order.
        let common: Vec<u64> =
            samples[0].seeds.iter().copied().filter(|s| samples.iter().all(|x| x.seeds.contains(s))).collect();
        if common.is_empty() {
            return Err(format!("the arms of {} share no seed", wide[0].experiment));
        }
        samples
            .iter()
            .map(|x| common.iter().map(|s| x.obs[x.seeds.iter().position(|t| t == s).expect("common")]).collect())
            .collect()
    } else {
        samples.iter().map(|x| x.obs.clone()).collect()
    };
    let views: Vec<&[Obs]> = groups.iter().map(Vec::as_slice).collect();
    let (estimate, ci95, ci) = intervals(&views, paired, Combine::GapChange, level, seed)?;
    let shown = |m: &Measure| runs.value(m).map_or("?".into(), |v| format!("{} {}", m.arm, v.show()));
    let n_seeds = groups.iter().map(Vec::len).min().unwrap_or(0);
    let text = format!(
        "median {}: gap {} - {} against {} - {}; widening {} {}{} over {n_seeds} seeds{} (claim: > 0)",
        wide[0].metric,
        shown(&wide[0]),
        shown(&wide[1]),
        shown(&narrow[0]),
        shown(&narrow[1]),
        show_estimate(&estimate),
        show_interval(&ci),
        level_note(level),
        if paired { ", paired" } else { "" }
    );
    Ok(Part {
        measures: measures.iter().map(|m| (*m).clone()).collect(),
        statistic: "change of a difference of medians: (wide left - wide right) - (narrow left - narrow right)".into(),
        reference: Reference::Value(0.0),
        cmp: Cmp::Greater,
        threshold: 0.0,
        estimate,
        ci95,
        ci,
        n_seeds,
        verdict: Cmp::Greater.verdict(ci, 0.0),
        budget_bound: false,
        poi: None,
        iqm: None,
        text,
    })
}

/// A fraction's part: `k` of `n` units passing, against `reference`.
fn fraction_part(
    measures: Vec<Measure>,
    what: String,
    (k, n): (usize, usize),
    cmp: Cmp,
    reference: f64,
    level: Level,
) -> Result<Part, String> {
    if n == 0 {
        return Err(format!("no seed measured {what}"));
    }
    let ci95 = confidence::clopper_pearson(k, n, ALPHA);
    let ci = confidence::clopper_pearson(k, n, level.alpha);
    let rate = k as f64 / n as f64;
    let text = format!(
        "{what}: {k}/{n} = {rate:.2} [{:.2}, {:.2}]{} (claim: rate {} {reference})",
        ci.lo,
        ci.hi,
        level_note(level),
        cmp.symbol()
    );
    Ok(Part {
        measures,
        statistic: "fraction of seeds (Clopper-Pearson interval)".into(),
        reference: Reference::Value(reference),
        cmp,
        threshold: reference,
        estimate: Estimate { low: rate, high: rate },
        ci95,
        ci,
        n_seeds: n,
        verdict: cmp.verdict(ci, reference),
        budget_bound: false,
        poi: None,
        iqm: None,
        text,
    })
}

fn growth_part(
    runs: &Runs,
    (experiment, group, metric): (&'static str, &'static str, &'static str),
    unit: &str,
    (cmp, claimed): (Cmp, f64),
    level: Level,
    seed: u64,
) -> Result<Part, String> {
    let arms = runs.arms(experiment, &Arms::Group(group))?;
    let mut points: Vec<(f64, Sample, Measure)> = Vec::new();
    let mut left_out = Vec::new();
    for (name, config) in arms {
        let Some(x) = config.and_then(|c| c.x) else { continue };
        let m = at(experiment, name, metric);
        // A size whose median is a lower bound (half its seeds capped) says only "at least the
        // budget": shown, not fitted.
        let value = runs.value(&m)?;
        if value.lower_bound {
            left_out.push(format!("{} {}", number(x), value.show()));
            continue;
        }
        let sample = runs.sample(&m)?;
        points.push((x, sample, m));
    }
    if points.len() < 3 {
        return Err(format!("fewer than 3 sizes of {group} in {experiment} ({})", points.len()));
    }
    points.sort_by(|a, b| a.0.total_cmp(&b.0));
    let fit = |alpha| {
        let views: Vec<(f64, &[Obs])> = points.iter().map(|(x, s, _)| (*x, s.obs.as_slice())).collect();
        confidence::growth_rate(&views, Statistic::Median, alpha, seed)
    };
    let (slope, ci95) = fit(ALPHA).ok_or("no seed gave a value")?;
    let ci = if level.alpha == ALPHA { ci95 } else { fit(level.alpha).ok_or("no seed gave a value")?.1 };
    let factor = |i: Interval| i.map(f64::exp);
    let estimate = Estimate { low: slope.low.exp(), high: slope.high.exp() };
    let (ci95, ci) = (factor(ci95), factor(ci));
    let medians: Vec<String> = points
        .iter()
        .map(|(x, _, m)| format!("{} {}", number(*x), runs.value(m).map_or("?".into(), |v| v.show())))
        .collect();
    let n_seeds = points.iter().map(|(_, s, _)| s.obs.len()).min().unwrap_or(0);
    let text = format!(
        "median {metric} by size: {}{}; fitted growth factor per {unit} {} {}{} (claim: {} {})",
        medians.join(", "),
        if left_out.is_empty() {
            String::new()
        } else {
            format!(" (not fitted, medians capped: {})", left_out.join(", "))
        },
        show_estimate(&estimate),
        show_interval(&ci),
        level_note(level),
        cmp.symbol(),
        number(claimed)
    );
    Ok(Part {
        measures: points.into_iter().map(|(_, _, m)| m).collect(),
        statistic: format!("growth factor per {unit}: exp of the least-squares slope of ln(median) on size"),
        reference: Reference::Value(claimed),
        cmp,
        threshold: claimed,
        estimate,
        ci95,
        ci,
        n_seeds,
        verdict: cmp.verdict(ci, claimed),
        budget_bound: false,
        poi: None,
        iqm: None,
        text,
    })
}

/// Judges `test`; `id` seeds its resampling, so the same results give the same intervals.
fn judge(test: &Test, runs: &Runs, level: Level, id: &str) -> Result<Judged, String> {
    let seed = |k: usize| confidence::seed_of(&format!("{id}#{k}"));
    match test {
        Test::Median { of, cmp, reference } => {
            Ok(Judged::of_parts(vec![median_part(runs, of, *cmp, *reference, level, seed(0))?]))
        }
        Test::Between { left, cmp, right } => {
            Ok(Judged::of_parts(vec![between_part(runs, left, *cmp, right, level, seed(0))?]))
        }
        Test::Ratio { of, to, at_most } => {
            Ok(Judged::of_parts(vec![ratio_part(runs, of, to, *at_most, level, seed(0))?]))
        }
        Test::Ascending(measures) => {
            let parts = measures
                .windows(2)
                .enumerate()
                .map(|(k, w)| between_part(runs, &w[0], Cmp::Less, &w[1], level, seed(k)))
                .collect::<Result<Vec<_>, _>>()?;
            let mut judged = Judged::of_parts(parts);
            let shown: Vec<String> = measures
                .iter()
                .map(|m| runs.value(m).map_or("?".into(), |v| format!("{} {}", m.arm, v.show())))
                .collect();
            let differences: Vec<String> = judged
                .parts
                .iter()
                .map(|p| format!("{} {}", show_estimate(&p.estimate), show_interval(&p.ci)))
                .collect();
            judged.text = format!("medians: {}; differences {}", shown.join(" < "), differences.join(", "));
            Ok(judged)
        }
        Test::Reached { experiment, arm, all } => {
            let (n, seeds, criterion) = runs.reached(experiment, arm)?;
            let (cmp, reference) = if *all { (Cmp::AtLeast, UNIVERSAL_RATE) } else { (Cmp::AtMost, universal_none()) };
            let what = format!("{experiment} / {arm}: seeds that reached {criterion}");
            let part =
                fraction_part(vec![at(experiment, arm.clone(), "reached")], what, (n, seeds), cmp, reference, level)?;
            Ok(Judged::of_parts(vec![part]))
        }
        Test::Fraction { experiment, arms, passing, test, cmp, reference } => {
            let chosen = runs.arms(experiment, arms)?;
            let (mut k, mut n) = (0, 0);
            let mut shown = Vec::new();
            let mut measures = Vec::new();
            for (name, config) in chosen {
                let seeds = runs.seeds(experiment, name)?;
                let verdicts: Vec<bool> = seeds.iter().filter_map(|s| test(config, s)).collect();
                let passed = verdicts.iter().filter(|v| **v).count();
                if verdicts.is_empty() {
                    continue;
                }
                shown.push(format!("{name} {passed}/{}", verdicts.len()));
                k += passed;
                n += verdicts.len();
                measures.push(at(experiment, name, "per-seed test"));
            }
            let what = format!("{experiment}, seeds with {passing} ({})", shown.join(", "));
            Ok(Judged::of_parts(vec![fraction_part(measures, what, (k, n), *cmp, *reference, level)?]))
        }
        Test::Growth { experiment, group, metric, unit, cmp, factor } => Ok(Judged::of_parts(vec![growth_part(
            runs,
            (experiment, group, metric),
            unit,
            (*cmp, *factor),
            level,
            seed(0),
        )?])),
        Test::WiderGap { wide, narrow } => {
            Ok(Judged::of_parts(vec![wider_gap_part(runs, wide, narrow, level, seed(0))?]))
        }
        Test::All(tests) => {
            let mut parts = Vec::new();
            for (k, t) in tests.iter().enumerate() {
                parts.extend(judge(t, runs, level, &format!("{id}/{k}"))?.parts);
            }
            Ok(Judged::of_parts(parts))
        }
    }
}

/// Published Taxi numbers were judged on a few probe states: a steps-to-optimal median is shown
/// with that count beside it where the experiment measured it.
fn probe_note(runs: &Runs, m: &Measure) -> String {
    if m.metric != "steps_to_optimal" {
        return String::new();
    }
    let probes = runs.run(m.experiment).ok().and_then(|s| s.config.protocol.as_ref()).map_or(0, |p| p.probe_states);
    if probes == 0 {
        return String::new();
    }
    runs.value(&at(m.experiment, m.arm.clone(), "steps_to_optimal_probes"))
        .map_or(String::new(), |v| format!(" (on {probes} probe states: {})", v.show()))
}

/// A judged claim, as one row of the report.
#[derive(Debug, Clone, PartialEq)]
pub struct Row {
    /// A stable id: the chapter, the statement's first words and a hash of all of it.
    pub id: String,
    /// The claim's chapter.
    pub chapter: Chapter,
    /// Its source.
    pub source: &'static str,
    /// The statement.
    pub statement: String,
    /// The verdict, or why it could not be measured.
    pub outcome: Result<Judged, String>,
}

impl Row {
    /// The row's verdict.
    pub fn verdict(&self) -> Outcome {
        self.outcome.as_ref().map_or(Outcome::NotMeasured, |j| j.verdict)
    }
}

/// A claim's id: its chapter, a slug of its statement's first words, and a hash of the whole.
fn claim_id(chapter: Chapter, statement: &str) -> String {
    let mut slug = String::new();
    for c in statement.chars() {
        if c.is_ascii_alphanumeric() {
            slug.push(c.to_ascii_lowercase());
        } else if !slug.ends_with('-') {
            slug.push('-');
        }
        if slug.len() >= 48 {
            break;
        }
    }
    format!("{}-{}-{:06x}", chapter.key(), slug.trim_matches('-'), confidence::seed_of(statement) & 0xff_ffff)
}

/// Every claim the report checks, in the order of the tables.
pub fn claims() -> Vec<Claim> {
    let mut all = demonstration::claims();
    all.extend(apprenticeship::claims());
    all.extend(instruction::claims());
    all.extend(asking::claims());
    all.extend(baselines::claims());
    all
}

/// Judges every claim on this run's seeds at `level`.
pub fn judge_all(summaries: &[RunSummary], level: Level) -> Vec<Row> {
    judge_all_cached(summaries, level, &mut Cache::default())
}

/// Rows judged before, kept with the seed counts of the experiments they read: a report rewritten
/// after every experiment judges again only the rows whose experiments changed.
#[derive(Default)]
pub struct Cache {
    rows: std::collections::HashMap<String, (Level, Fingerprint, Row)>,
}

/// The experiments a row read, each with its arms' seed counts.
type Fingerprint = Vec<(String, Vec<usize>)>;

/// The experiments a judged row read, each with its arms' seed counts (`None` when one is gone).
fn fingerprint(judged: &Judged, runs: &Runs) -> Option<Fingerprint> {
    let mut names: Vec<&str> = judged.parts.iter().flat_map(|p| p.measures.iter().map(|m| m.experiment)).collect();
    names.sort_unstable();
    names.dedup();
    if names.is_empty() {
        return None;
    }
    names.into_iter().map(|n| runs.run(n).ok().map(|r| (n.to_string(), crate::runner::seed_counts(r)))).collect()
}

/// [`judge_all`], reusing the rows of `cache` whose experiments have not changed.
pub fn judge_all_cached(summaries: &[RunSummary], level: Level, cache: &mut Cache) -> Vec<Row> {
    let runs = Runs(summaries);
    claims()
        .into_iter()
        .map(|c| {
            let id = claim_id(c.chapter, &c.statement);
            if let Some((cached_level, print, row)) = cache.rows.get(&id) {
                let still = row.outcome.as_ref().ok().and_then(|j| fingerprint(j, &runs));
                if *cached_level == level && still.as_ref() == Some(print) {
                    return row.clone();
                }
            }
            let mut outcome = judge(&c.test, &runs, level, &id);
            if let Ok(judged) = &mut outcome {
                let beside: Vec<String> = c
                    .beside
                    .iter()
                    .map(|m| match runs.value(m) {
                        Ok(v) => format!("{} {}", m.arm, v.show()),
                        Err(reason) => format!("{} not measured ({reason})", m.arm),
                    })
                    .collect();
                if !beside.is_empty() {
                    let _ = write!(judged.text, "; beside: {}", beside.join(", "));
                }
            }
            let row = Row { id: id.clone(), chapter: c.chapter, source: c.source, statement: c.statement, outcome };
            // Rows whose beside measures name other experiments are not cached (they may change).
            let beside_elsewhere = c.beside.iter().any(|m| {
                row.outcome
                    .as_ref()
                    .map_or(true, |j| j.parts.iter().all(|p| p.measures.iter().all(|x| x.experiment != m.experiment)))
            });
            if let Some(print) = row.outcome.as_ref().ok().and_then(|j| fingerprint(j, &runs)) {
                if !beside_elsewhere {
                    cache.rows.insert(id, (level, print, row.clone()));
                }
            }
            row
        })
        .collect()
}

/// The (experiment, arm) pairs behind an undecided comparison that more seeds could decide (not
/// one held open by capped seeds).
pub fn undecided_arms(rows: &[Row]) -> std::collections::BTreeSet<(String, String)> {
    let mut out = std::collections::BTreeSet::new();
    for row in rows {
        let Ok(judged) = &row.outcome else { continue };
        if judged.verdict != Outcome::Undecided {
            continue;
        }
        for part in judged.parts.iter().filter(|p| p.verdict == Outcome::Undecided && !p.budget_bound) {
            out.extend(part.measures.iter().map(|m| (m.experiment.to_string(), m.arm.clone())));
        }
    }
    out
}

/// How many rows have each outcome: holds, does not hold, undecided, not measured.
pub fn counts(rows: &[Row]) -> [usize; 4] {
    let mut c = [0; 4];
    for r in rows {
        c[match r.verdict() {
            Outcome::Holds => 0,
            Outcome::DoesNotHold => 1,
            Outcome::Undecided => 2,
            Outcome::NotMeasured => 3,
        }] += 1;
    }
    c
}

/// The one line that counts the verdicts, as the report and README open with it.
pub fn count_line(rows: &[Row]) -> String {
    let [h, d, u, m] = counts(rows);
    format!("{} claims: {h} hold, {d} do not hold, {u} undecided, {m} not measured", rows.len())
}

/// The verdict as a table cell.
fn verdict_cell(row: &Row) -> String {
    match &row.outcome {
        Ok(j) => match j.verdict {
            Outcome::Holds => "holds".into(),
            Outcome::DoesNotHold => "**does not hold**".into(),
            Outcome::Undecided if j.parts.iter().any(|p| p.budget_bound) => {
                format!("undecided at {} seeds (held open by capped seeds)", j.n_seeds())
            }
            Outcome::Undecided => format!("undecided at {} seeds", j.n_seeds()),
            Outcome::NotMeasured => "not measured".into(),
        },
        Err(_) => "not measured".into(),
    }
}

/// The findings section of the report: the verdict counts, then one table per chapter, every
/// claim a row.
pub fn section(rows: &[Row], level: Level, seeds_note: &str) -> String {
    let mut md = String::new();
    let _ = writeln!(md, "## Findings and targets\n");
    let _ = writeln!(md, "**{}.**\n", count_line(rows));
    let _ = writeln!(
        md,
        "Each claim of the thesis, of the papers it compares with, or target of this project, measured in this \
         run. Every comparison is a statistic over seeds with a percentile-bootstrap interval (2,000 resamples; \
         two arms of one experiment resampled together, paired over their common seeds; a fraction of seeds with \
         its exact Clopper-Pearson interval). A claim **holds** when its whole interval is on the claimed side, \
         **does not hold** when it is wholly on the other side, and is **undecided** when the interval straddles \
         the reference. A value written `>= x` rests on seeds that ran out of budget: they stay lower bounds in \
         the resampling, so they can show that something is large, never that it is small. A universal claim \
         (\"every seed\", \"never\") is read as at least (at most) {:.0}% of runs. {}{}\n",
        100.0 * UNIVERSAL_RATE,
        if level.looks > 1 {
            format!(
                "Intervals are at {} ({} looks of the sequential rule share the 5% error rate). ",
                level.percent(),
                level.looks
            )
        } else {
            "Intervals are at 95%. ".to_string()
        },
        seeds_note
    );
    for chapter in Chapter::ALL {
        let mine: Vec<&Row> = rows.iter().filter(|r| r.chapter == chapter).collect();
        if mine.is_empty() {
            continue;
        }
        let _ = writeln!(md, "### {}\n", chapter.title());
        let _ = writeln!(md, "| claim | source | measured: estimate [interval], seeds | verdict |");
        let _ = writeln!(md, "| --- | --- | --- | --- |");
        for r in mine {
            let measured = match &r.outcome {
                Ok(j) => j.text.clone(),
                Err(reason) => format!("not measured: {reason}"),
            };
            let _ = writeln!(md, "| {} | {} | {} | {} |", r.statement, r.source, measured, verdict_cell(r));
        }
        let _ = writeln!(md);
    }
    md
}

/// An interval as JSON: `[lo, hi]`, `null` for an open end.
fn interval_json(i: &Interval) -> serde_json::Value {
    serde_json::json!(i.ends())
}

fn part_json(p: &Part) -> serde_json::Value {
    serde_json::json!({
        "measures": p.measures,
        "statistic": p.statistic,
        "reference": p.reference,
        "cmp": p.cmp.symbol(),
        "threshold": p.threshold,
        "estimate": if p.estimate.is_exact() { serde_json::json!(p.estimate.low) } else { serde_json::Value::Null },
        "estimate_range": interval_json(&Interval::new(p.estimate.low, p.estimate.high)),
        "ci95": interval_json(&p.ci95),
        "ci_decision": interval_json(&p.ci),
        "n_seeds": p.n_seeds,
        "verdict": p.verdict,
        "probability_of_improvement": p.poi.map(|(v, i)| serde_json::json!({ "estimate": v, "ci95": interval_json(&i) })),
        "interquartile_mean": p.iqm.map(|(e, i)| serde_json::json!({
            "estimate_range": interval_json(&Interval::new(e.low, e.high)),
            "ci95": interval_json(&i),
        })),
    })
}

/// `claims.json`: one object per row (DESIGN section 6 and issue 20's fields), the parts of a
/// claim with several comparisons under `parts`.
pub fn claims_json(rows: &[Row], level: Level) -> serde_json::Value {
    let objects: Vec<serde_json::Value> = rows
        .iter()
        .map(|r| {
            let mut o = serde_json::json!({
                "id": r.id,
                "chapter": r.chapter.key(),
                "source": r.source,
                "statement": r.statement,
                "verdict": r.verdict(),
            });
            let map = o.as_object_mut().expect("an object");
            match &r.outcome {
                Err(reason) => {
                    for key in ["measures", "statistic", "reference", "cmp", "estimate", "ci95", "n_seeds"] {
                        map.insert(key.into(), serde_json::Value::Null);
                    }
                    map.insert("reason".into(), reason.clone().into());
                }
                Ok(j) => {
                    if let [only] = j.parts.as_slice() {
                        if let serde_json::Value::Object(fields) = part_json(only) {
                            map.extend(fields);
                        }
                    } else {
                        let measures: Vec<&Measure> = j.parts.iter().flat_map(|p| &p.measures).collect();
                        map.insert("measures".into(), serde_json::json!(measures));
                        map.insert("statistic".into(), format!("all of {} comparisons", j.parts.len()).into());
                        for key in ["reference", "cmp", "estimate", "ci95"] {
                            map.insert(key.into(), serde_json::Value::Null);
                        }
                        map.insert("n_seeds".into(), j.n_seeds().into());
                        map.insert("parts".into(), j.parts.iter().map(part_json).collect());
                    }
                    map.insert("reason".into(), j.text.clone().into());
                }
            }
            o
        })
        .collect();
    let [h, d, u, m] = counts(rows);
    serde_json::json!({
        "alpha": level.alpha,
        "looks": level.looks,
        "counts": { "holds": h, "does-not-hold": d, "undecided": u, "not-measured": m },
        "claims": objects,
    })
}

#[cfg(test)]
pub(crate) mod testing;
#[cfg(test)]
mod tests;
