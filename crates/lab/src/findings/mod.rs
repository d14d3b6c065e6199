//! The claims the report checks: the thesis's findings, the published numbers it compares with,
//! and the issues' targets, each declared as data and judged against this run's summaries.
//!
//! A [`Claim`] names what it compares ([`Measure`]s: experiment, arm, metric) and how ([`Test`]);
//! [`section`] judges every claim and prints one table per chapter. Nothing is left out: a claim
//! whose experiment, arm or metric is missing, or whose seeds gave no finite value, is a row that
//! says `not measured` and why. A median that falls among seeds capped by their budget is a lower
//! bound, not a measurement: it is printed as `>= budget` and judged only where a lower bound
//! decides the comparison (a capped value can show that something is large, never that it is
//! small).

mod apprenticeship;
mod asking;
mod baselines;
mod demonstration;
mod instruction;

use crate::format::number;
use crate::runner::{ArmSummary, RunSummary};
use std::fmt::Write as _;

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
}

/// One metric of one arm of one experiment.
#[derive(Debug, Clone)]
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

    /// Whether `left cmp right` is established, given which side is only a lower bound: a lower
    /// bound on the left can only show the left is large, one on the right only that it is small.
    fn decides(self, left: &Value, right: f64, right_is_lower_bound: bool) -> bool {
        match self {
            Cmp::Less => !left.lower_bound && left.median < right,
            Cmp::AtMost => !left.lower_bound && left.median <= right,
            Cmp::Greater => !right_is_lower_bound && left.median > right,
            Cmp::AtLeast => !right_is_lower_bound && left.median >= right,
        }
    }
}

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
    /// The medians of two measures compared.
    Between {
        /// The left side.
        left: Measure,
        /// How left must compare with right.
        cmp: Cmp,
        /// The right side.
        right: Measure,
    },
    /// The ratio of two medians at most a bound (e.g. human effort with asking against the
    /// thesis's protocol). A capped numerator cannot show the ratio is small; a capped
    /// denominator only makes the true ratio smaller, so it can.
    Ratio {
        /// The numerator.
        of: Measure,
        /// The denominator.
        to: Measure,
        /// The largest ratio for which the claim holds.
        at_most: f64,
    },
    /// Medians strictly increasing in the order given.
    Ascending(Vec<Measure>),
    /// How many seeds reached the arm's own criterion: all of them (`all`) or none.
    Reached {
        /// The experiment.
        experiment: &'static str,
        /// The arm.
        arm: String,
        /// All seeds (true) or no seed (false).
        all: bool,
    },
    /// Every one of these tests (a claim with several conditions).
    All(Vec<Test>),
    /// A rule too particular for the forms above (e.g. a fit over a scaling experiment's arms).
    Rule(Box<RuleFn>),
}

/// A rule's judgement: the verdict, or why the claim could not be measured.
pub type RuleFn = dyn Fn(&Runs) -> Result<Verdict, String> + Send + Sync;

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

/// A judged claim's outcome.
#[derive(Debug, Clone, PartialEq)]
pub struct Verdict {
    /// What was measured, in words with the numbers.
    pub measured: String,
    /// Whether the claim holds.
    pub holds: bool,
}

/// A metric's median across seeds, with how far it can be trusted.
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

    /// Seeds that reached the arm's criterion, seeds, and the criterion's name.
    pub fn reached(&self, experiment: &str, arm: &str) -> Result<(usize, usize, &'a str), String> {
        let run = self.run(experiment)?;
        let a = self.arm(experiment, arm)?;
        Ok((a.n_reached, run.seeds, a.reached_criterion.as_str()))
    }
}

fn judge(test: &Test, runs: &Runs) -> Result<Verdict, String> {
    match test {
        Test::Median { of, cmp, reference } => {
            let v = runs.value(of)?;
            let mut measured = format!("{} / {}: median {} = {}", of.experiment, of.arm, of.metric, v.show());
            measured.push_str(&probe_note(runs, of));
            let _ = write!(measured, " (claim: {} {})", cmp.symbol(), number(*reference));
            Ok(Verdict { measured, holds: cmp.decides(&v, *reference, false) })
        }
        Test::Between { left, cmp, right } => {
            let (l, r) = (runs.value(left)?, runs.value(right)?);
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
            Ok(Verdict {
                measured: format!(
                    "median {metric}: {} {} {} {} {}",
                    name(left),
                    l.show(),
                    cmp.symbol(),
                    name(right),
                    r.show()
                ),
                holds: cmp.decides(&l, r.median, r.lower_bound),
            })
        }
        Test::Ratio { of, to, at_most } => {
            let (n, d) = (runs.value(of)?, runs.value(to)?);
            if d.median <= 0.0 {
                return Err(format!(
                    "the median {} of {} / {} is {}: no ratio",
                    to.metric,
                    to.experiment,
                    to.arm,
                    number(d.median)
                ));
            }
            let ratio = n.median / d.median;
            let bound = if n.lower_bound {
                ">= "
            } else if d.lower_bound {
                "<= "
            } else {
                ""
            };
            Ok(Verdict {
                measured: format!(
                    "median {}: {} {} against {} {}, ratio {bound}{ratio:.2} (claim: <= {at_most})",
                    of.metric,
                    of.arm,
                    n.show(),
                    to.arm,
                    d.show()
                ),
                holds: !n.lower_bound && ratio <= *at_most,
            })
        }
        Test::Ascending(measures) => {
            let values: Vec<Value> = measures.iter().map(|m| runs.value(m)).collect::<Result<_, _>>()?;
            let shown: Vec<String> =
                measures.iter().zip(&values).map(|(m, v)| format!("{} {}", m.arm, v.show())).collect();
            let holds = values.windows(2).all(|w| Cmp::Less.decides(&w[0], w[1].median, w[1].lower_bound));
            Ok(Verdict { measured: format!("medians: {}", shown.join(" < ")), holds })
        }
        Test::Reached { experiment, arm, all } => {
            let (n, seeds, criterion) = runs.reached(experiment, arm)?;
            Ok(Verdict {
                measured: format!("{experiment} / {arm}: {n}/{seeds} seeds reached {criterion}"),
                holds: if *all { n == seeds } else { n == 0 },
            })
        }
        Test::All(tests) => {
            let verdicts: Vec<Verdict> = tests.iter().map(|t| judge(t, runs)).collect::<Result<_, _>>()?;
            Ok(Verdict {
                measured: verdicts.iter().map(|v| v.measured.as_str()).collect::<Vec<_>>().join("; "),
                holds: verdicts.iter().all(|v| v.holds),
            })
        }
        Test::Rule(rule) => rule(runs),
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
#[derive(Debug, Clone)]
pub struct Row {
    /// The claim's chapter.
    pub chapter: Chapter,
    /// Its source.
    pub source: &'static str,
    /// The statement.
    pub statement: String,
    /// The verdict, or why it could not be measured.
    pub outcome: Result<Verdict, String>,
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

/// Judges every claim on this run's summaries.
pub fn judge_all(summaries: &[RunSummary]) -> Vec<Row> {
    let runs = Runs(summaries);
    claims()
        .into_iter()
        .map(|c| {
            let mut outcome = judge(&c.test, &runs);
            if let Ok(verdict) = &mut outcome {
                let beside: Vec<String> = c
                    .beside
                    .iter()
                    .map(|m| match runs.value(m) {
                        Ok(v) => format!("{} {}", m.arm, v.show()),
                        Err(reason) => format!("{} not measured ({reason})", m.arm),
                    })
                    .collect();
                if !beside.is_empty() {
                    let _ = write!(verdict.measured, "; beside: {}", beside.join(", "));
                }
            }
            Row { chapter: c.chapter, source: c.source, statement: c.statement, outcome }
        })
        .collect()
}

/// The findings section of the report: one table per chapter, every claim a row.
pub fn section(summaries: &[RunSummary]) -> String {
    let rows = judge_all(summaries);
    let measured = rows.iter().filter(|r| r.outcome.is_ok()).count();
    let held = rows.iter().filter(|r| r.outcome.as_ref().is_ok_and(|v| v.holds)).count();
    let mut md = String::new();
    let _ = writeln!(md, "## Findings and targets\n");
    let _ = writeln!(
        md,
        "Each claim of the thesis, of the papers it compares with, or target of this project, measured in this \
         run: {held} of {measured} measured claims hold; {} not measured. A median written `>= x` fell among \
         seeds that ran out of budget: it is a lower bound, and a claim that needs it to be small does not hold.\n",
        rows.len() - measured
    );
    for chapter in Chapter::ALL {
        let mine: Vec<&Row> = rows.iter().filter(|r| r.chapter == chapter).collect();
        if mine.is_empty() {
            continue;
        }
        let _ = writeln!(md, "### {}\n", chapter.title());
        let _ = writeln!(md, "| claim | source | measured | holds |");
        let _ = writeln!(md, "| --- | --- | --- | --- |");
        for r in mine {
            let (measured, holds) = match &r.outcome {
                Ok(v) => (v.measured.clone(), if v.holds { "yes".to_string() } else { "**no**".to_string() }),
                Err(reason) => (format!("not measured: {reason}"), "not measured".to_string()),
            };
            let _ = writeln!(md, "| {} | {} | {} | {} |", r.statement, r.source, measured, holds);
        }
        let _ = writeln!(md);
    }
    md
}

#[cfg(test)]
pub(crate) mod testing;
#[cfg(test)]
mod tests;
