//! The claims the report checks: the thesis's findings and the issues' targets, each stated,
//! measured from the run summaries, and marked as holding or not.
//!
//! A claim whose experiment did not run is left out. Every number comes from the summaries of
//! this run; the claims' thresholds come from the thesis and the papers it cites.

use crate::format::number;
use crate::runner::RunSummary;
use std::fmt::Write as _;

/// One checked claim.
struct Check {
    claim: String,
    measured: String,
    holds: bool,
}

/// Looks up the median of `metric` for `arm` in `experiment`.
fn median(summaries: &[RunSummary], experiment: &str, arm: &str, metric: &str) -> Option<f64> {
    let s = summaries.iter().find(|s| s.experiment == experiment)?;
    Some(s.arms.get(arm)?.metrics.get(metric)?.median)
}

/// Seeds that reached the goal, and seeds, for `arm` in `experiment`.
fn reached(summaries: &[RunSummary], experiment: &str, arm: &str) -> Option<(usize, usize)> {
    let s = summaries.iter().find(|s| s.experiment == experiment)?;
    Some((s.arms.get(arm)?.n_reached, s.seeds))
}

fn at_most(
    summaries: &[RunSummary],
    checks: &mut Vec<Check>,
    experiment: &str,
    arm: &str,
    metric: &str,
    bound: f64,
    claim: &str,
) {
    if let Some(value) = median(summaries, experiment, arm, metric) {
        checks.push(Check {
            claim: claim.to_string(),
            measured: format!("{experiment} / {arm}: median {metric} = {}", number(value)),
            holds: value <= bound,
        });
    }
}

fn apprenticeship(summaries: &[RunSummary], checks: &mut Vec<Check>) {
    at_most(
        summaries,
        checks,
        "taxi-apprenticeship",
        "DOORmax",
        "steps_to_optimal",
        529.0,
        "DOORmax needs at most 529 steps in 5x5 Taxi (Diuk 2008)",
    );
    at_most(
        summaries,
        checks,
        "taxi-scaling",
        "DOORmax 10x10",
        "steps_to_optimal",
        821.0,
        "DOORmax needs at most 821 steps in 10x10 Taxi (Diuk 2008)",
    );
    let mbp = "MBP-Agent + optimal teacher";
    at_most(
        summaries,
        checks,
        "taxi-apprenticeship",
        mbp,
        "traces_to_optimal",
        4.0,
        "The MBP-Agent is optimal in 5x5 Taxi after at most 4 traces (median)",
    );
    if let (Some(own), Some(door)) = (
        median(summaries, "taxi-apprenticeship", mbp, "steps_to_optimal"),
        median(summaries, "taxi-apprenticeship", "DOORmax", "steps_to_optimal"),
    ) {
        checks.push(Check {
            claim: "The MBP-Agent needs fewer of its own steps than DOORmax in 5x5 Taxi".into(),
            measured: format!("{} against {} (medians)", number(own), number(door)),
            holds: own < door,
        });
    }
    if let Some(lock) = summaries.iter().find(|s| s.experiment == "lock-scaling") {
        let mut worst: Option<(f64, f64)> = None;
        let mut all = true;
        let mut rmax: Vec<(f64, f64)> = Vec::new();
        for arm in &lock.config.arms {
            let (Some(group), Some(x)) = (&arm.group, arm.x) else { continue };
            let Some(summary) = lock.arms.get(&arm.name) else { continue };
            if group.starts_with("MBP") {
                if let Some(t) = summary.metrics.get("traces_to_optimal") {
                    all &= t.max <= x && summary.n_reached == lock.seeds;
                    if worst.is_none_or(|(_, w)| t.max - x > w) {
                        worst = Some((x, t.max - x));
                    }
                }
            } else if let Some(steps) = summary.metrics.get("steps_to_optimal") {
                if summary.n_reached == lock.seeds {
                    rmax.push((x, steps.median));
                }
            }
        }
        if let Some((x, excess)) = worst {
            checks.push(Check {
                claim: "The MBP-Agent opens an n-tumbler lock after at most n traces, for every n and seed".into(),
                measured: format!("largest (traces - n) over seeds: {} at n = {}", number(excess), number(x)),
                holds: all,
            });
        }
        if rmax.len() >= 3 {
            rmax.sort_by(|a, b| a.0.total_cmp(&b.0));
            let factors: Vec<f64> = rmax.windows(2).map(|w| (w[1].1 / w[0].1).powf(1.0 / (w[1].0 - w[0].0))).collect();
            let min_factor = factors.iter().copied().fold(f64::INFINITY, f64::min);
            checks.push(Check {
                claim: "The autonomous learner's cost grows exponentially in n".into(),
                measured: format!(
                    "steps grow by a factor of at least {:.2} per extra tumbler over n = {}..{} (where every seed finished)",
                    min_factor,
                    number(rmax[0].0),
                    number(rmax[rmax.len() - 1].0)
                ),
                holds: min_factor > 1.3,
            });
        }
    }
    for (arm, traces, steps) in
        [("walls given (6 conditions)", 5.0, 159.0), ("walls learned (54 conditions)", 10.0, 516.0)]
    {
        if let (Some(t), Some(s)) = (
            median(summaries, "robot-taxi", arm, "traces_to_two_successes"),
            median(summaries, "robot-taxi", arm, "steps_to_two_successes"),
        ) {
            checks.push(Check {
                claim: format!(
                    "Robot taxi, {arm}: at most {traces} traces and {steps} steps (the thesis's real robot)"
                ),
                measured: format!("median {} traces, {} steps", number(t), number(s)),
                holds: t <= traces && s <= steps,
            });
        }
    }
}

fn instruction(summaries: &[RunSummary], checks: &mut Vec<Check>) {
    let modes = ["motivational", "directive", "associative"];
    for mode in modes {
        let experiment = format!("highway-{mode}");
        let (q, r) = (format!("Q-learning + {mode}"), format!("R-Max + {mode}"));
        if let (Some(qs), Some(rs)) = (
            median(summaries, &experiment, &q, "steps_to_optimal"),
            median(summaries, &experiment, &r, "steps_to_optimal"),
        ) {
            checks.push(Check {
                claim: format!("R-Max learns faster than Q-learning ({mode})"),
                measured: format!("steps to optimal: R-Max {}, Q-learning {}", number(rs), number(qs)),
                holds: rs < qs,
            });
        }
        for arm in [&q, &r] {
            if let Some((n, seeds)) = reached(summaries, &experiment, arm) {
                checks.push(Check {
                    claim: format!("{arm} reaches the optimal policy for N = 2 in every seed"),
                    measured: format!("{n} of {seeds} seeds"),
                    holds: n == seeds,
                });
            }
        }
    }
    if let (Some(q), Some(r)) = (
        median(summaries, "highway-directive", "Q-learning + directive", "actions_to_optimal"),
        median(summaries, "highway-directive", "R-Max + directive", "actions_to_optimal"),
    ) {
        checks.push(Check {
            claim: "R-Max's exploration costs extra directive corrections".into(),
            measured: format!("corrections to optimal: R-Max {}, Q-learning {}", number(r), number(q)),
            holds: r > q,
        });
    }
    let mut pairings: Vec<(String, f64)> = Vec::new();
    for mode in modes {
        for learner in ["Q-learning", "R-Max"] {
            let arm = format!("{learner} + {mode}");
            if let Some(v) = median(summaries, &format!("highway-{mode}"), &arm, "interactions_to_optimal") {
                pairings.push((arm, v));
            }
        }
    }
    if pairings.len() == 6 {
        pairings.sort_by(|a, b| a.1.total_cmp(&b.1));
        let ranking: Vec<String> = pairings.iter().map(|(a, v)| format!("{a} {}", number(*v))).collect();
        checks.push(Check {
            claim: "R-Max with the associative instructor is the best pairing (fewest interactions)".into(),
            measured: format!("median interactions to optimal, fewest first: {}", ranking.join("; ")),
            holds: pairings[0].0 == "R-Max + associative",
        });
    }
    for learner in ["Q-learning", "R-Max"] {
        if let (Some(early), Some(on_time)) = (
            median(
                summaries,
                "highway-human-like",
                &format!("{learner}, motivational, human early"),
                "steps_to_optimal",
            ),
            median(
                summaries,
                "highway-human-like",
                &format!("{learner}, motivational, human on time"),
                "steps_to_optimal",
            ),
        ) {
            checks.push(Check {
                claim: format!("Showing a negative reward early helps ({learner})"),
                measured: format!("steps to optimal: early {}, on time {}", number(early), number(on_time)),
                holds: early < on_time,
            });
        }
    }
}

fn demonstration(summaries: &[RunSummary], checks: &mut Vec<Check>) {
    if let Some(v) = median(summaries, "mouse-task", "4 demonstrations", "success_rate") {
        checks.push(Check {
            claim: "With 4 demonstrations the mouse task succeeds on at least 95% of new configurations".into(),
            measured: format!("median success rate over seeds {:.1}%", 100.0 * v),
            holds: v >= 0.95,
        });
    }
    for scenario in ["file-moved-midway", "bin-moved-last-step"] {
        if let Some(v) = median(summaries, "mouse-perturbation", scenario, "success_rate") {
            checks.push(Check {
                claim: format!("The perturbed runs still succeed ({scenario})"),
                measured: format!("median success rate {:.1}%", 100.0 * v),
                holds: v >= 0.95,
            });
        }
    }
    if let Some(s) = summaries.iter().find(|s| s.experiment == "obstacle-avoidance") {
        let mut lowest: Option<(String, f64)> = None;
        for name in &s.arm_order {
            if let Some(c) = s.arms.get(name).and_then(|a| a.metrics.get("clearance_min")) {
                if lowest.as_ref().is_none_or(|(_, v)| c.min < *v) {
                    lowest = Some((name.clone(), c.min));
                }
            }
        }
        if let Some((arm, v)) = lowest {
            checks.push(Check {
                claim: "The obstacle paths clear every untrained height".into(),
                measured: format!("smallest clearance over all seeds and runs: {} ({arm})", number(v)),
                holds: v > 0.0,
            });
        }
    }
}

/// The findings section of the report, or an empty string when no claim's experiment ran.
pub fn section(summaries: &[RunSummary]) -> String {
    let mut checks = Vec::new();
    apprenticeship(summaries, &mut checks);
    instruction(summaries, &mut checks);
    demonstration(summaries, &mut checks);
    if checks.is_empty() {
        return String::new();
    }
    let mut md = String::new();
    let held = checks.iter().filter(|c| c.holds).count();
    let _ = writeln!(md, "## Findings and targets\n");
    let _ = writeln!(
        md,
        "Each claim of the thesis, or target of this project, measured in this run: {held} of {} hold.\n",
        checks.len()
    );
    let _ = writeln!(md, "| claim | measured | holds |");
    let _ = writeln!(md, "| --- | --- | --- |");
    for c in &checks {
        let _ = writeln!(md, "| {} | {} | {} |", c.claim, c.measured, if c.holds { "yes" } else { "**no**" });
    }
    let _ = writeln!(md);
    md
}
