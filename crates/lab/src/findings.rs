//! The claims the report checks: the thesis's findings and the issues' targets, each stated,
//! measured from the run summaries, and marked as holding or not.
//!
//! A claim whose experiment did not run is left out. Every number comes from the summaries of
//! this run; the claims' thresholds come from the thesis and the papers it cites.

use crate::format::number;
use crate::runner::RunSummary;
use crate::stats::Summary;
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
        // Published Taxi numbers were judged on a few probe states: show that count beside ours.
        let probes = summaries
            .iter()
            .find(|s| s.experiment == experiment)
            .and_then(|s| s.config.protocol.as_ref())
            .map_or(0, |p| p.probe_states);
        let on_probes = (metric == "steps_to_optimal" && probes > 0)
            .then(|| median(summaries, experiment, arm, "steps_to_optimal_probes"))
            .flatten()
            .map_or(String::new(), |p| format!(" (on {probes} probe states: {})", number(p)));
        checks.push(Check {
            claim: claim.to_string(),
            measured: format!("{experiment} / {arm}: median {metric} = {}{on_probes}", number(value)),
            holds: value <= bound,
        });
    }
}

/// Diuk, Cohen and Littman 2008's Taxi table orders the autonomous learners by the structure
/// they are given: DOORmax (objects) < Factored R-Max (a DBN) < R-Max < Q-learning with an
/// optimistic start < Q-learning, in steps to an optimal policy.
fn autonomous(summaries: &[RunSummary], checks: &mut Vec<Check>) {
    let order = [
        ("taxi-apprenticeship", "DOORmax"),
        ("taxi-autonomous", "Factored R-Max"),
        ("taxi-autonomous", "R-Max"),
        ("taxi-autonomous", "Q-learning, optimistic"),
        ("taxi-autonomous", "Q-learning"),
    ];
    let steps: Option<Vec<f64>> = order.iter().map(|(e, arm)| median(summaries, e, arm, "steps_to_optimal")).collect();
    if let Some(steps) = steps {
        let measured = order
            .iter()
            .zip(&steps)
            .map(|((_, arm), v)| format!("{arm} {}", number(*v)))
            .collect::<Vec<_>>()
            .join(" < ");
        checks.push(Check {
            claim: "In 5x5 Taxi the learners keep Diuk 2008's order: DOORmax < Factored R-Max < R-Max < \
                    optimistic Q-learning < Q-learning (median steps to optimal)"
                .into(),
            measured,
            holds: steps.windows(2).all(|w| w[0] < w[1]),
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
    negative_rewards(summaries, checks);
    steered_only(summaries, checks);
    reward_timing(summaries, checks);
}

/// The numbers of purposeful negatives `highway-negative` compares (its arms `LEARNER, K = k`).
const SHOWN_NEGATIVES: [usize; 3] = [0, 5, 20];

/// Thesis section 4.3.2.2: a directive expert found it important to purposefully show the learner
/// a negative reward. Measured as the directive instructor that directs the worst action at its
/// first K interventions (K > 0) against the optimal one (K = 0): does the learner need fewer
/// steps, and do the shown negatives pay for the interactions they cost?
fn negative_rewards(summaries: &[RunSummary], checks: &mut Vec<Check>) {
    let experiment = "highway-negative";
    for learner in ["Q-learning", "R-Max"] {
        let of = |metric: &str| -> Option<Vec<Summary>> {
            let run = summaries.iter().find(|s| s.experiment == experiment)?;
            SHOWN_NEGATIVES
                .iter()
                .map(|k| run.arms.get(&format!("{learner}, K = {k}"))?.metrics.get(metric).cloned())
                .collect()
        };
        let (Some(steps), Some(interactions)) = (of("steps_to_optimal"), of("interactions_to_optimal")) else {
            continue;
        };
        // Medians, with the quartiles so a reader sees how much of a difference is seed noise.
        let list = |values: &[Summary]| -> String {
            SHOWN_NEGATIVES
                .iter()
                .zip(values)
                .map(|(k, v)| format!("K = {k} {} [{}, {}]", number(v.median), number(v.p25), number(v.p75)))
                .collect::<Vec<_>>()
                .join(", ")
        };
        let all_below = |values: &[Summary]| values[1..].iter().all(|v| v.median < values[0].median);
        let all_at_most = |values: &[Summary]| values[1..].iter().all(|v| v.median <= values[0].median);
        checks.push(Check {
            claim: format!(
                "Purposefully showing a negative reward helps: {learner} needs fewer steps to optimal when the \
                 directive instructor first directs the worst action K times (thesis 4.3.2.2)"
            ),
            measured: format!("median [p25, p75] steps to optimal: {}", list(&steps)),
            holds: all_below(&steps),
        });
        checks.push(Check {
            claim: format!(
                "Purposefully shown negatives cost no extra interactions ({learner}; each shown negative is one)"
            ),
            measured: format!("median [p25, p75] interactions to optimal: {}", list(&interactions)),
            holds: all_at_most(&interactions),
        });
    }
}

/// Thesis 4.3.2.2's observation itself: a learner only ever steered to good actions "doesn't have
/// a notion of what is bad". Without the veto (the learner only takes the directed action), the
/// optimal directive instructor alone should not get it to the optimum; with it, it should.
fn steered_only(summaries: &[RunSummary], checks: &mut Vec<Check>) {
    let experiment = "highway-negative";
    for learner in ["Q-learning", "R-Max"] {
        let (Some((with, seeds)), Some((without, _))) = (
            reached(summaries, experiment, &format!("{learner}, K = 0")),
            reached(summaries, experiment, &format!("{learner}, no veto, K = 0")),
        ) else {
            continue;
        };
        checks.push(Check {
            claim: format!(
                "A learner only ever steered to good actions never learns what is bad ({learner}, directive, no veto; \
                 thesis 4.3.2.2)"
            ),
            measured: format!("optimal in {without}/{seeds} seeds without the veto, {with}/{seeds} with it"),
            holds: without == 0 && with == seeds,
        });
    }
}

/// Human timing noise (not the thesis's "showing a negative reward"): a human-like motivational
/// instructor whose rewards come early (judging the action about to be taken) or late (the step
/// before the last) against one on time, with the same attention, errors and fatigue.
fn reward_timing(summaries: &[RunSummary], checks: &mut Vec<Check>) {
    let experiment = "highway-human-like";
    for learner in ["Q-learning", "R-Max"] {
        let arm = |timing: &str| format!("{learner}, motivational, human {timing}");
        let look = |timing: &str| {
            let steps = median(summaries, experiment, &arm(timing), "steps_to_optimal")?;
            let (n, seeds) = reached(summaries, experiment, &arm(timing))?;
            Some((steps, n, seeds))
        };
        if let (Some(on_time), Some(early), Some(late)) = (look("on time"), look("early"), look("late")) {
            let show =
                |(steps, n, seeds): (f64, usize, usize)| format!("{} ({n}/{seeds} seeds optimal)", number(steps));
            checks.push(Check {
                claim: format!("Rewards given early or late (human timing) slow learning ({learner}, motivational)"),
                measured: format!(
                    "median steps to optimal: on time {}, early {}, late {}",
                    show(on_time),
                    show(early),
                    show(late)
                ),
                holds: early.0 > on_time.0 && late.0 > on_time.0,
            });
        }
    }
}

fn demonstration(summaries: &[RunSummary], checks: &mut Vec<Check>) {
    components(summaries, checks);
    outlier(summaries, checks);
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

/// Thesis 2.1.5, "Choice of Gaussian Components" (figures 2.19 and 2.20): with K = 3 the
/// regressed model is "too narrow and constricted", while K = 2 "accounts for all the training
/// demonstrations". That is a claim about the GMR band (mean and covariance) against the
/// demonstrations it was fitted to, measured by `gmm-components`' `band_coverage` (fraction of
/// the training samples of every frame inside the 95% band at their time) and `band_width`
/// (mean sqrt(trace) of the GMR covariance over the time grid); reproduction success for new
/// object positions is a separate row.
fn components(summaries: &[RunSummary], checks: &mut Vec<Check>) {
    let experiment = "gmm-components";
    let of = |metric: &str| -> Option<(f64, f64, Option<f64>)> {
        Some((
            median(summaries, experiment, "K=2", metric)?,
            median(summaries, experiment, "K=3", metric)?,
            median(summaries, experiment, "BIC", metric),
        ))
    };
    let bic = |v: Option<f64>, show: &dyn Fn(f64) -> String| v.map_or(String::new(), |v| format!(", BIC {}", show(v)));
    let percent = |v: f64| format!("{:.1}%", 100.0 * v);
    let units = |v: f64| format!("{v:.2}");
    if let Some((k2, k3, b)) = of("band_coverage") {
        checks.push(Check {
            claim: "With K = 2 the regressed band accounts for the training demonstrations better than with K = 3 \
                    (thesis 2.1.5, figures 2.19-2.20)"
                .into(),
            measured: format!(
                "median fraction of the training samples inside the 95% GMR band: K = 2 {}, K = 3 {}{}",
                percent(k2),
                percent(k3),
                bic(b, &percent)
            ),
            holds: k2 > k3,
        });
    }
    if let Some((k2, k3, b)) = of("band_width") {
        checks.push(Check {
            claim: "With K = 3 the band is narrower than with K = 2 (thesis 2.1.5: \"too narrow and constricted\")"
                .into(),
            measured: format!(
                "median band width, mean sqrt(trace) of the GMR covariance over time: K = 3 {}, K = 2 {}{}",
                units(k3),
                units(k2),
                bic(b, &units)
            ),
            holds: k3 < k2,
        });
    }
    if let Some((k2, k3, b)) = of("success_rate") {
        checks.push(Check {
            claim: "Reproductions for new object positions succeed at least as often with K = 2 as with K = 3 \
                    (our reading of thesis 2.1.5's \"may not lead to accurate results in all positions\"; \
                    not the band claim)"
                .into(),
            measured: format!(
                "median reproduction success rate for new object positions: K = 2 {}, K = 3 {}{}",
                percent(k2),
                percent(k3),
                bic(b, &percent)
            ),
            holds: k2 >= k3,
        });
    }
}

/// Thesis 2.1.5, "Choice of Demonstrations" (figure 2.21): demonstrations must be similar or
/// the GMM "will not be able to generalize the dataset"; "more demonstrations should be
/// performed focusing on those areas". Measured by `demo-outlier`: the band's coverage of the
/// arm's own training samples, and `gap_rate`, how often a reproduction runs farther than
/// `gap_distance` from every demonstrated route. Rules, fixed before the numbers were seen:
/// spoils = the outlier arm covers less and runs through a gap more often than the similar arm
/// (both strict); restores = the gap arm covers more and runs through a gap less often than the
/// outlier arm (both strict). Success rates and the control arm are shown beside them.
fn outlier(summaries: &[RunSummary], checks: &mut Vec<Check>) {
    let experiment = "demo-outlier";
    let [similar, outlying, gap, control] =
        ["3 similar", "3 with an outlier", "outlier + 3 in the gap", "outlier + 3 similar"];
    let of = |arm: &str| -> Option<(f64, f64, f64)> {
        Some((
            median(summaries, experiment, arm, "band_coverage")?,
            median(summaries, experiment, arm, "gap_rate")?,
            median(summaries, experiment, arm, "success_rate")?,
        ))
    };
    let percent = |v: f64| format!("{:.1}%", 100.0 * v);
    let show = |arm: &str, v: (f64, f64, f64)| {
        format!("{arm}: coverage {}, gap rate {}, success {}", percent(v.0), percent(v.1), percent(v.2))
    };
    let (Some(s), Some(o)) = (of(similar), of(outlying)) else { return };
    checks.push(Check {
        claim: "A demonstration far from the others spoils generalisation (thesis 2.1.5, figure 2.21): the band \
                covers fewer of the training samples and reproductions run where no demonstration went"
            .into(),
        measured: format!("medians over seeds; {}; {}", show(similar, s), show(outlying, o)),
        holds: o.0 < s.0 && o.1 > s.1,
    });
    if let Some(g) = of(gap) {
        let beside = of(control).map_or(String::new(), |c| format!("; control {}", show(control, c)));
        checks.push(Check {
            claim: "More demonstrations near the gap restore it (thesis 2.1.5: \"more demonstrations should be \
                    performed focusing on those areas\")"
                .into(),
            measured: format!("medians over seeds; {}; {}{beside}", show(outlying, o), show(gap, g)),
            holds: g.0 > o.0 && g.1 < o.1,
        });
    }
}

/// The findings section of the report, or an empty string when no claim's experiment ran.
pub fn section(summaries: &[RunSummary]) -> String {
    let mut checks = Vec::new();
    autonomous(summaries, &mut checks);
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::ExperimentConfig;
    use crate::runner::ArmSummary;

    /// A run of the built-in `experiment` whose arms have these medians (one value per metric).
    fn run(experiment: &str, arms: &[(String, f64, f64, usize)]) -> RunSummary {
        let source = crate::registry::find(experiment).unwrap().source;
        let config = ExperimentConfig::parse(source, experiment, false, &[]).unwrap();
        let mut summaries = std::collections::BTreeMap::new();
        for (arm, steps, interactions, n_reached) in arms {
            let mut metrics = std::collections::BTreeMap::new();
            metrics.insert("steps_to_optimal".to_string(), Summary::of(&[*steps]).unwrap());
            metrics.insert("interactions_to_optimal".to_string(), Summary::of(&[*interactions]).unwrap());
            summaries.insert(
                arm.clone(),
                ArmSummary {
                    metrics,
                    n_reached: *n_reached,
                    reached_criterion: "optimal policy".into(),
                    capped: Default::default(),
                },
            );
        }
        RunSummary {
            experiment: experiment.into(),
            seeds: 10,
            arm_order: arms.iter().map(|a| a.0.clone()).collect(),
            config,
            arms: summaries,
            per_seed: Default::default(),
            curve_specs: Vec::new(),
            curves: Default::default(),
            elapsed_seconds: 0.0,
        }
    }

    /// A run of the built-in `experiment` whose arms have these medians, by metric.
    fn run_of(experiment: &str, arms: &[(&str, &[(&str, f64)])]) -> RunSummary {
        let mut summary = run(experiment, &[]);
        for (arm, values) in arms {
            let metrics = values.iter().map(|(m, v)| (m.to_string(), Summary::of(&[*v]).unwrap())).collect();
            summary.arms.insert(
                arm.to_string(),
                ArmSummary {
                    metrics,
                    n_reached: 0,
                    reached_criterion: "optimal policy".into(),
                    capped: Default::default(),
                },
            );
            summary.arm_order.push(arm.to_string());
        }
        summary
    }

    #[test]
    fn the_component_rows_measure_the_band_and_name_reproduction_success_apart() {
        // Coverage: K = 2 must cover more of the training samples than K = 3; width: K = 3
        // must be narrower; success for new positions is its own row.
        let components = |k2: [f64; 3], k3: [f64; 3]| {
            let arm = |v: [f64; 3]| [("band_coverage", v[0]), ("band_width", v[1]), ("success_rate", v[2])];
            let (a2, a3) = (arm(k2), arm(k3));
            let summary = run_of("gmm-components", &[("K=2", &a2), ("K=3", &a3)]);
            let mut checks = Vec::new();
            demonstration(&[summary], &mut checks);
            checks
        };
        let checks = components([0.9, 4.0, 0.0], [0.6, 2.5, 1.0]);
        assert_eq!(checks.len(), 3, "{:?}", checks.iter().map(|c| &c.claim).collect::<Vec<_>>());
        assert!(checks[0].claim.starts_with("With K = 2 the regressed band accounts for the training demonstrations"));
        assert!(checks[0].holds);
        assert_eq!(
            checks[0].measured,
            "median fraction of the training samples inside the 95% GMR band: K = 2 90.0%, K = 3 60.0%"
        );
        assert!(checks[1].claim.starts_with("With K = 3 the band is narrower than with K = 2"));
        assert!(checks[1].holds);
        assert!(checks[1].measured.contains("K = 3 2.50, K = 2 4.00"), "{}", checks[1].measured);
        assert!(checks[2].claim.starts_with("Reproductions for new object positions"), "{}", checks[2].claim);
        assert!(!checks[2].holds, "K = 2 fails where K = 3 succeeds");
        assert!(checks[2].measured.contains("K = 2 0.0%, K = 3 100.0%"), "{}", checks[2].measured);
        let reversed = components([0.6, 2.5, 1.0], [0.9, 4.0, 1.0]);
        assert!(!reversed[0].holds && !reversed[1].holds);
        assert!(reversed[2].holds, "equal success counts as at least as often");
        let equal = components([0.8, 3.0, 1.0], [0.8, 3.0, 1.0]);
        assert!(!equal[0].holds && !equal[1].holds, "ties do not hold: the claims are strict");
        // A BIC arm is shown beside them.
        let bic = [("band_coverage", 0.7), ("band_width", 3.0), ("success_rate", 0.5)];
        let k = [("band_coverage", 0.8), ("band_width", 3.0), ("success_rate", 1.0)];
        let mut checks = Vec::new();
        demonstration(&[run_of("gmm-components", &[("K=2", &k), ("K=3", &k), ("BIC", &bic)])], &mut checks);
        assert!(checks[0].measured.ends_with(", BIC 70.0%"), "{}", checks[0].measured);
        let mut none = Vec::new();
        demonstration(&[run_of("gmm-components", &[("K=2", &k)])], &mut none);
        assert!(none.is_empty(), "no row without both K");
    }

    #[test]
    fn the_component_rows_come_from_a_real_gmm_components_run() {
        // The study's metric names are the ones the rows read: a quick run of the built-in
        // experiment yields the three rows, with coverages as percentages.
        let source = crate::registry::find("gmm-components").unwrap().source;
        let config = ExperimentConfig::parse(source, "gmm-components", true, &[]).unwrap();
        let study = crate::studies::build(&config).unwrap();
        let options = crate::runner::RunOptions { threads: 1, progress: false };
        let summary = crate::runner::run(&config, study.as_ref(), options).unwrap();
        let mut checks = Vec::new();
        demonstration(&[summary], &mut checks);
        let claims: Vec<&str> = checks.iter().map(|c| c.claim.as_str()).collect();
        assert_eq!(checks.len(), 3, "{claims:?}");
        assert!(
            checks[0].measured.starts_with("median fraction of the training samples inside the 95% GMR band: K = 2 "),
            "{}",
            checks[0].measured
        );
        assert!(checks[0].measured.contains(", BIC "), "{}", checks[0].measured);
        assert!(checks[1].measured.contains("K = 3 ") && checks[2].measured.contains("K = 2 "));
    }

    #[test]
    fn the_outlier_rows_compare_coverage_and_gap_rate_strictly() {
        // Spoils: the outlier arm covers less AND runs through a gap more often than the
        // similar arm. Restores: the gap arm covers more AND less often than the outlier arm.
        let rows_of = |arms: &[(&str, [f64; 3])]| {
            let metrics: Vec<(&str, Vec<(&str, f64)>)> = arms
                .iter()
                .map(|(a, v)| (*a, vec![("band_coverage", v[0]), ("gap_rate", v[1]), ("success_rate", v[2])]))
                .collect();
            let arms: Vec<(&str, &[(&str, f64)])> = metrics.iter().map(|(a, m)| (*a, m.as_slice())).collect();
            let mut checks = Vec::new();
            demonstration(&[run_of("demo-outlier", &arms)], &mut checks);
            checks
        };
        let good = [
            ("3 similar", [0.95, 0.0, 1.0]),
            ("3 with an outlier", [0.7, 0.6, 0.8]),
            ("outlier + 3 in the gap", [0.9, 0.1, 1.0]),
            ("outlier + 3 similar", [0.8, 0.5, 0.9]),
        ];
        let checks = rows_of(&good);
        assert_eq!(checks.len(), 2);
        assert!(checks[0].claim.starts_with("A demonstration far from the others spoils generalisation"));
        assert!(checks[1].claim.starts_with("More demonstrations near the gap restore it"));
        assert!(checks[0].holds && checks[1].holds);
        assert!(checks[0].measured.contains("3 with an outlier: coverage 70.0%, gap rate 60.0%, success 80.0%"));
        assert!(checks[1].measured.contains("control outlier + 3 similar: coverage 80.0%"), "{}", checks[1].measured);
        // One condition alone is not enough, and ties do not hold.
        let mut only_coverage = good;
        only_coverage[1].1[1] = 0.0;
        only_coverage[2].1[1] = 0.0;
        let checks = rows_of(&only_coverage);
        assert!(!checks[0].holds && !checks[1].holds);
        let mut only_gap = good;
        only_gap[1].1[0] = 0.95;
        only_gap[2].1[0] = 0.95;
        let checks = rows_of(&only_gap);
        assert!(!checks[0].holds && !checks[1].holds);
        // Without the gap arm only the first row; without the outlier arm none.
        assert_eq!(rows_of(&good[..2]).len(), 1);
        assert!(rows_of(&good[..1]).is_empty());
    }

    #[test]
    fn the_outlier_rows_come_from_a_real_demo_outlier_run() {
        // The study's metric names are the ones the rows read: a quick run yields both rows.
        let source = crate::registry::find("demo-outlier").unwrap().source;
        let config = ExperimentConfig::parse(source, "demo-outlier", true, &[]).unwrap();
        let study = crate::studies::build(&config).unwrap();
        let options = crate::runner::RunOptions { threads: 1, progress: false };
        let summary = crate::runner::run(&config, study.as_ref(), options).unwrap();
        let mut checks = Vec::new();
        demonstration(&[summary], &mut checks);
        assert_eq!(checks.len(), 2, "{:?}", checks.iter().map(|c| &c.claim).collect::<Vec<_>>());
        assert!(checks[1].measured.contains("outlier + 3 in the gap: coverage "), "{}", checks[1].measured);
        assert!(checks[1].measured.contains("control outlier + 3 similar"), "{}", checks[1].measured);
    }

    fn rows(summaries: &[RunSummary]) -> Vec<Check> {
        let mut checks = Vec::new();
        instruction(summaries, &mut checks);
        checks
    }

    #[test]
    fn the_negative_reward_claim_is_measured_from_the_purposeful_negatives() {
        let arm = |learner: &str, k: usize, steps: f64, interactions: f64| {
            (format!("{learner}, K = {k}"), steps, interactions, 10)
        };
        let negative = run(
            "highway-negative",
            &[
                arm("Q-learning", 0, 7000.0, 460.0),
                arm("Q-learning", 5, 6500.0, 466.0),
                arm("Q-learning", 20, 6800.0, 481.0),
                arm("R-Max", 0, 3400.0, 460.0),
                arm("R-Max", 5, 3000.0, 455.0),
                arm("R-Max", 20, 3700.0, 460.0),
            ],
        );
        let checks = rows(&[negative]);
        let find = |learner: &str, what: &str| {
            checks.iter().find(|c| c.claim.contains(learner) && c.claim.contains(what)).unwrap_or_else(|| {
                panic!("no row for {learner} {what}: {:?}", checks.iter().map(|c| &c.claim).collect::<Vec<_>>())
            })
        };
        let q = find("Q-learning", "fewer steps");
        assert!(q.claim.starts_with("Purposefully showing a negative reward helps"), "{}", q.claim);
        assert!(q.holds, "every K > 0 below K = 0");
        assert_eq!(
            q.measured,
            "median [p25, p75] steps to optimal: K = 0 7,000 [7,000, 7,000], K = 5 6,500 [6,500, 6,500], \
             K = 20 6,800 [6,800, 6,800]"
        );
        assert!(!find("R-Max", "fewer steps").holds, "K = 20 is slower");
        assert!(!find("Q-learning", "no extra interactions").holds);
        assert!(find("R-Max", "no extra interactions").holds, "455 and 460 against 460");
        // Neither row comes from the early or late rewards any longer.
        assert!(checks.iter().all(|c| !c.claim.contains("early helps")));
    }

    #[test]
    fn the_autonomous_order_holds_only_when_every_learner_beats_the_next() {
        let arm = |name: &str, steps: f64| (name.to_string(), steps, 0.0, 10);
        let doormax = run("taxi-apprenticeship", &[arm("DOORmax", 486.0)]);
        let table = |factored: f64| {
            run(
                "taxi-autonomous",
                &[
                    arm("Factored R-Max", factored),
                    arm("R-Max", 3170.0),
                    arm("Q-learning, optimistic", 51819.0),
                    arm("Q-learning", 131339.0),
                ],
            )
        };
        let order = |factored: f64| {
            let mut checks = Vec::new();
            autonomous(&[doormax.clone(), table(factored)], &mut checks);
            checks.pop().expect("one row")
        };
        let row = order(1273.0);
        assert!(row.holds);
        assert!(row.measured.starts_with("DOORmax 486 < Factored R-Max 1,273 < R-Max 3,170"), "{}", row.measured);
        assert!(!order(4000.0).holds, "Factored R-Max slower than R-Max breaks the order");
        let mut none = Vec::new();
        autonomous(&[table(1273.0)], &mut none);
        assert!(none.is_empty(), "no row without DOORmax's run");
    }

    #[test]
    fn the_steered_only_claim_needs_no_seed_optimal_without_the_veto_and_all_with_it() {
        let arm = |name: &str, n: usize| (name.to_string(), 30000.0, 100.0, n);
        let rows_for = |without: usize| {
            let run =
                run("highway-negative", &[arm("Q-learning, K = 0", 10), arm("Q-learning, no veto, K = 0", without)]);
            let mut checks = Vec::new();
            steered_only(&[run], &mut checks);
            checks
        };
        let rows = rows_for(0);
        assert_eq!(rows.len(), 1, "no R-Max arms, no R-Max row");
        assert!(rows[0].holds);
        assert_eq!(rows[0].measured, "optimal in 0/10 seeds without the veto, 10/10 with it");
        assert!(!rows_for(3)[0].holds);
    }

    #[test]
    fn early_and_late_rewards_are_their_own_timing_claim() {
        let arm =
            |timing: &str, steps: f64, n: usize| (format!("Q-learning, motivational, human {timing}"), steps, 100.0, n);
        let human =
            run("highway-human-like", &[arm("on time", 5000.0, 10), arm("early", 30000.0, 0), arm("late", 30000.0, 0)]);
        let checks = rows(&[human]);
        assert_eq!(checks.len(), 1, "{:?}", checks.iter().map(|c| &c.claim).collect::<Vec<_>>());
        assert_eq!(
            checks[0].claim,
            "Rewards given early or late (human timing) slow learning (Q-learning, motivational)"
        );
        assert!(checks[0].holds);
        assert!(checks[0].measured.contains("early 30,000 (0/10 seeds optimal)"), "{}", checks[0].measured);
    }
}
