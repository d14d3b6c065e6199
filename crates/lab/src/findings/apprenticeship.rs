//! Chapter 3's claims: the MBP-Agent (the thesis's, with Diuk's DOORmax hypotheses, and our
//! extension, named apart) against DOORmax in Taxi, the random combination locks, valid traces
//! staying bounded, the robot taxi and the teacher the agent can beat.

use super::{at, Chapter, Claim, Cmp, Runs, Test, Verdict};
use crate::config::ArmConfig;
use crate::format::number;

const THESIS_MBP: &str = "MBP-Agent, DOORmax hypotheses (thesis)";
const EXTENSION_MBP: &str = "MBP-Agent, most-general conditions (extension)";

/// The chapter's claims.
pub fn claims() -> Vec<Claim> {
    let taxi = |arm: &str, metric: &'static str| at("taxi-apprenticeship", arm, metric);
    let mut claims = Vec::new();
    for (arm, source) in [(THESIS_MBP, "issue target"), (EXTENSION_MBP, "issue target (extension)")] {
        claims.push(Claim::new(
            Chapter::Apprenticeship,
            source,
            format!("{arm} is optimal in 5x5 Taxi after at most 4 traces (median)"),
            Test::Median { of: taxi(arm, "traces_to_optimal"), cmp: Cmp::AtMost, reference: 4.0 },
        ));
    }
    for (arm, source) in [(THESIS_MBP, "thesis 3.4.1"), (EXTENSION_MBP, "thesis 3.4.1 (extension)")] {
        claims.push(Claim::new(
            Chapter::Apprenticeship,
            source,
            format!("{arm} needs fewer of its own steps than DOORmax in 5x5 Taxi"),
            Test::Between {
                left: taxi(arm, "steps_to_optimal"),
                cmp: Cmp::Less,
                right: taxi("DOORmax", "steps_to_optimal"),
            },
        ));
    }
    claims.push(Claim::new(
        Chapter::Apprenticeship,
        "thesis 3.4.1",
        "The thesis's MBP-Agent reaches an optimal policy in 10x10 Taxi in every seed",
        Test::Reached { experiment: "taxi-scaling", arm: "MBP-Agent (thesis) 10x10".into(), all: true },
    ));
    claims.push(Claim::new(
        Chapter::Apprenticeship,
        "extension, off its tuning map",
        "The extension, tuned on 5x5 Taxi, still needs fewer steps than DOORmax on the 10x10 map",
        Test::Between {
            left: at("taxi-scaling", "MBP-Agent (extension) 10x10", "steps_to_optimal"),
            cmp: Cmp::Less,
            right: at("taxi-scaling", "DOORmax 10x10", "steps_to_optimal"),
        },
    ));
    claims.push(Claim::new(
        Chapter::Apprenticeship,
        "thesis 3.3.2",
        "The MBP-Agent opens a lock after at most r traces, one per relevant tumbler, for every n and seed",
        Test::Rule(Box::new(|runs| lock_traces(runs, Bound::Relevant))),
    ));
    claims.push(Claim::new(
        Chapter::Apprenticeship,
        "thesis 3.3.2",
        "The MBP-Agent opens a lock after at most n traces (n tumblers), for every n and seed",
        Test::Rule(Box::new(|runs| lock_traces(runs, Bound::Tumblers))),
    ));
    claims.push(Claim::new(
        Chapter::Apprenticeship,
        "thesis 3.3.3",
        "The KWIK conjunction learner alone says \"I don't know\" exponentially often in the lock's size",
        Test::Rule(Box::new(|runs| lock_growth(runs, "KWIK conjunctions", "dont_knows"))),
    ));
    claims.push(Claim::new(
        Chapter::Apprenticeship,
        "thesis 3.3.1",
        "Flat R-Max's steps to an optimal policy in the lock grow exponentially in n",
        Test::Rule(Box::new(|runs| lock_growth(runs, "R-Max", "steps_to_optimal"))),
    ));
    claims.push(Claim::new(
        Chapter::Apprenticeship,
        "thesis 3.3.2",
        "The mistake-bound learner without a teacher never opens the lock (it never sees a positive example)",
        Test::Rule(Box::new(mb_never_opens)),
    ));
    claims.push(Claim::new(
        Chapter::Apprenticeship,
        "thesis 3.3.2",
        "The mistake-bound learner without a teacher never reaches an optimal policy",
        Test::Rule(Box::new(mb_never_optimal)),
    ));
    // Definition 2 and Theorem 1: valid traces are bounded, so in a long run they stop. Judged on
    // the arms whose teacher decides by the agent's value (the Q test); the thesis protocol's
    // "a trace after every episode until two successes" stops by construction and is left out.
    for (experiment, arms) in [
        ("taxi-apprenticeship", vec![THESIS_MBP, EXTENSION_MBP]),
        ("robot-taxi", vec!["walls given (6 conditions)", "walls learned (54 conditions)"]),
        ("robot-taxi", vec!["walls given, keep counting", "walls learned, keep counting"]),
    ] {
        claims.push(Claim::new(
            Chapter::Apprenticeship,
            "thesis Definition 2, Theorem 1",
            format!(
                "Valid traces stop: none in the second half of the run in at least 90% of seeds ({experiment}: {})",
                arms.join("; ")
            ),
            Test::Rule(Box::new(move |runs| valid_traces_stop(runs, experiment, &arms))),
        ));
    }
    claims.push(Claim::new(
        Chapter::Apprenticeship,
        "thesis Definition 2, Theorem 1",
        "Valid traces stop in the lock: none in the second half of the run in at least 90% of seeds (every MBP-Agent arm)",
        Test::Rule(Box::new(|runs| {
            let lock = runs.run("lock-scaling")?;
            let arms: Vec<&str> =
                lock.config.arms.iter().filter(|a| is_group(a, "MBP-Agent")).map(|a| a.name.as_str()).collect();
            valid_traces_stop(runs, "lock-scaling", &arms)
        })),
    ));
    for (arm, source) in [
        ("walls given, thesis protocol", "thesis 3.4.2"),
        ("walls learned, thesis protocol", "thesis 3.4.2"),
        ("heading slip, walls given, thesis protocol", "thesis 3.4.2 (heading slip)"),
        ("heading slip, walls learned, thesis protocol", "thesis 3.4.2 (heading slip)"),
        ("walls given (6 conditions)", "thesis 3.4.2 (Q-test teacher)"),
        ("walls learned (54 conditions)", "thesis 3.4.2 (Q-test teacher)"),
    ] {
        let (traces, steps) = if arm.contains("walls given") { (5.0, 159.0) } else { (10.0, 516.0) };
        claims.push(Claim::new(
            Chapter::Apprenticeship,
            source,
            format!("Robot taxi, {arm}: at most {traces} traces and {steps} steps to two successes (the thesis's real robot)"),
            Test::All(vec![
                Test::Median { of: at("robot-taxi", arm, "traces_to_two_successes"), cmp: Cmp::AtMost, reference: traces },
                Test::Median { of: at("robot-taxi", arm, "steps_to_two_successes"), cmp: Cmp::AtMost, reference: steps },
            ]),
        ));
    }
    for p in ["0.1", "0.2", "0.3"] {
        claims.push(Claim::new(
            Chapter::Apprenticeship,
            "thesis 3.5",
            format!(
                "The agent ends with a better policy than its noisy teacher (p = {p}): final value above the teacher's"
            ),
            Test::Median {
                of: at("noisy-teacher", format!("p = {p}"), "value_over_teacher"),
                cmp: Cmp::Greater,
                reference: 0.0,
            },
        ));
    }
    claims
}

fn is_group(arm: &ArmConfig, prefix: &str) -> bool {
    arm.group.as_deref().is_some_and(|g| g.starts_with(prefix))
}

/// What the MBP-Agent's traces are bounded by in the lock.
#[derive(Clone, Copy)]
enum Bound {
    /// r, the relevant tumblers (the lock's `k`).
    Relevant,
    /// n, all tumblers.
    Tumblers,
}

/// The lock's MBP-Agent arms: the largest traces-to-optimal over seeds against the bound, every
/// seed optimal.
fn lock_traces(runs: &Runs, bound: Bound) -> Result<Verdict, String> {
    let lock = runs.run("lock-scaling")?;
    let mut worst: Option<(String, f64, f64)> = None;
    let mut all = true;
    for arm in lock.config.arms.iter().filter(|a| is_group(a, "MBP-Agent")) {
        let params = arm.domain.as_ref().map(|d| &d.params);
        let get = |key: &str| params.and_then(|p| p.get(key)).and_then(|v| v.as_integer()).map(|v| v as f64);
        let n = get("n").ok_or_else(|| format!("lock-scaling / {} names no n", arm.name))?;
        let limit = match bound {
            Bound::Relevant => get("k").unwrap_or(n),
            Bound::Tumblers => n,
        };
        let summary = runs.arm("lock-scaling", &arm.name)?;
        let t =
            summary.metrics.get("traces_to_optimal").ok_or_else(|| format!("{} has no traces_to_optimal", arm.name))?;
        all &= t.max <= limit && summary.n_reached == lock.seeds;
        if worst.as_ref().is_none_or(|(_, _, w)| t.max - limit > *w) {
            worst = Some((arm.name.clone(), limit, t.max - limit));
        }
    }
    let (arm, limit, excess) = worst.ok_or("lock-scaling has no MBP-Agent arm")?;
    Ok(Verdict {
        measured: format!(
            "largest (traces - bound) over seeds and arms: {} at {arm} (bound {})",
            number(excess),
            number(limit)
        ),
        holds: all,
    })
}

/// The growth factor per extra tumbler of a group's median `metric` over the lock sizes where
/// every seed finished, at least 1.3 (the relevant tumblers grow with n, r = n/4).
fn lock_growth(runs: &Runs, group: &str, metric: &'static str) -> Result<Verdict, String> {
    let lock = runs.run("lock-scaling")?;
    let mut points: Vec<(f64, f64)> = Vec::new();
    for arm in lock.config.arms.iter().filter(|a| is_group(a, group)) {
        let Some(x) = arm.x else { continue };
        let v = runs.value(&at("lock-scaling", arm.name.clone(), metric))?;
        if v.capped == 0 && v.n_finite == v.n {
            points.push((x, v.median));
        }
    }
    if points.len() < 3 {
        return Err(format!("fewer than 3 lock sizes where every {group} seed finished ({})", points.len()));
    }
    points.sort_by(|a, b| a.0.total_cmp(&b.0));
    let factors: Vec<f64> = points.windows(2).map(|w| (w[1].1 / w[0].1).powf(1.0 / (w[1].0 - w[0].0))).collect();
    let min_factor = factors.iter().copied().fold(f64::INFINITY, f64::min);
    let shown: Vec<String> = points.iter().map(|(x, v)| format!("n = {} {}", number(*x), number(*v))).collect();
    Ok(Verdict {
        measured: format!(
            "median {metric}: {}; grows by a factor of at least {min_factor:.2} per extra tumbler (sizes where every \
             seed finished)",
            shown.join(", ")
        ),
        holds: min_factor > 1.3,
    })
}

/// The MB-alone arms: every seed's first opening capped at the budget (never opened).
fn mb_never_opens(runs: &Runs) -> Result<Verdict, String> {
    let lock = runs.run("lock-scaling")?;
    let mut opened = Vec::new();
    let mut seeds = 0;
    for arm in lock.config.arms.iter().filter(|a| is_group(a, "MB conjunctions")) {
        let a = runs.arm("lock-scaling", &arm.name)?;
        let s =
            a.metrics.get("steps_to_first_open").ok_or_else(|| format!("{} has no steps_to_first_open", arm.name))?;
        let capped = a.capped.get("steps_to_first_open").copied().unwrap_or(0);
        seeds += s.n;
        if capped < s.n {
            opened.push(format!("{} {}/{}", arm.name, s.n - capped, s.n));
        }
    }
    if seeds == 0 {
        return Err("lock-scaling has no MB-alone arm".into());
    }
    Ok(Verdict {
        measured: if opened.is_empty() {
            format!("no seed opened the lock ({seeds} seeds)")
        } else {
            format!("seeds that opened it (by chance): {}", opened.join(", "))
        },
        holds: opened.is_empty(),
    })
}

/// The MB-alone arms: no seed optimal.
fn mb_never_optimal(runs: &Runs) -> Result<Verdict, String> {
    let lock = runs.run("lock-scaling")?;
    let arms: Vec<&ArmConfig> = lock.config.arms.iter().filter(|a| is_group(a, "MB conjunctions")).collect();
    if arms.is_empty() {
        return Err("lock-scaling has no MB-alone arm".into());
    }
    let mut shown = Vec::new();
    let mut none = true;
    for arm in arms {
        let (n, seeds, _) = runs.reached("lock-scaling", &arm.name)?;
        none &= n == 0;
        shown.push(format!("{} {n}/{seeds}", arm.name));
    }
    Ok(Verdict { measured: format!("seeds optimal: {}", shown.join(", ")), holds: none })
}

/// The fraction of seeds, over `arms` of `experiment`, with no valid trace in the second half
/// of the run, at least 0.9.
fn valid_traces_stop(runs: &Runs, experiment: &'static str, arms: &[&str]) -> Result<Verdict, String> {
    let run = runs.run(experiment)?;
    let mut shown = Vec::new();
    let (mut quiet, mut total) = (0, 0);
    for &arm in arms {
        runs.arm(experiment, arm)?;
        let seeds = run.per_seed.get(arm).ok_or_else(|| format!("{experiment} kept no per-seed results of {arm}"))?;
        let values: Vec<f64> = seeds
            .iter()
            .map(|s| s.metrics.get("valid_traces_second_half").copied())
            .collect::<Option<_>>()
            .ok_or_else(|| format!("{experiment} / {arm} has no valid_traces_second_half"))?;
        let zero = values.iter().filter(|v| **v == 0.0).count();
        let median = runs.value(&at(experiment, arm.to_string(), "valid_traces_second_half"))?;
        shown.push(format!(
            "{arm}: {zero}/{} seeds without (median {} in the second half)",
            values.len(),
            median.show()
        ));
        quiet += zero;
        total += values.len();
    }
    if total == 0 {
        return Err(format!("{experiment}: no seeds"));
    }
    Ok(Verdict { measured: shown.join("; "), holds: quiet as f64 >= 0.9 * total as f64 })
}
