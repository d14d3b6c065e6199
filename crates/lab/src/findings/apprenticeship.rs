//! Chapter 3's claims: the MBP-Agent against DOORmax in Taxi, the combination lock, the robot
//! taxi.

use super::{at, Chapter, Claim, Cmp, Runs, Test, Verdict};
use crate::format::number;

/// The chapter's claims.
pub fn claims() -> Vec<Claim> {
    let mbp = "MBP-Agent + optimal teacher";
    let mut claims = vec![
        Claim::new(
            Chapter::Apprenticeship,
            "issue target",
            "The MBP-Agent is optimal in 5x5 Taxi after at most 4 traces (median)",
            Test::Median { of: at("taxi-apprenticeship", mbp, "traces_to_optimal"), cmp: Cmp::AtMost, reference: 4.0 },
        ),
        Claim::new(
            Chapter::Apprenticeship,
            "thesis 3.3.3",
            "The MBP-Agent needs fewer of its own steps than DOORmax in 5x5 Taxi",
            Test::Between {
                left: at("taxi-apprenticeship", mbp, "steps_to_optimal"),
                cmp: Cmp::Less,
                right: at("taxi-apprenticeship", "DOORmax", "steps_to_optimal"),
            },
        ),
        Claim::new(
            Chapter::Apprenticeship,
            "thesis 3.3.2",
            "The MBP-Agent opens an n-tumbler lock after at most n traces, for every n and seed",
            Test::Rule(Box::new(lock_traces)),
        ),
        Claim::new(
            Chapter::Apprenticeship,
            "thesis 3.3.2",
            "The autonomous learner's cost in the lock grows exponentially in n",
            Test::Rule(Box::new(lock_growth)),
        ),
    ];
    for (arm, traces, steps) in
        [("walls given (6 conditions)", 5.0, 159.0), ("walls learned (54 conditions)", 10.0, 516.0)]
    {
        claims.push(Claim::new(
            Chapter::Apprenticeship,
            "thesis 3.4.2",
            format!("Robot taxi, {arm}: at most {traces} traces and {steps} steps to two successes (the thesis's real robot)"),
            Test::All(vec![
                Test::Median { of: at("robot-taxi", arm, "traces_to_two_successes"), cmp: Cmp::AtMost, reference: traces },
                Test::Median { of: at("robot-taxi", arm, "steps_to_two_successes"), cmp: Cmp::AtMost, reference: steps },
            ]),
        ));
    }
    claims
}

/// The lock's MBP arms: traces never above n, in every seed that ran.
fn lock_traces(runs: &Runs) -> Result<Verdict, String> {
    let lock = runs.run("lock-scaling")?;
    let mut worst: Option<(f64, f64)> = None;
    let mut all = true;
    for arm in &lock.config.arms {
        let (Some(group), Some(x)) = (&arm.group, arm.x) else { continue };
        if !group.starts_with("MBP") {
            continue;
        }
        let summary = runs.arm("lock-scaling", &arm.name)?;
        let t =
            summary.metrics.get("traces_to_optimal").ok_or_else(|| format!("{} has no traces_to_optimal", arm.name))?;
        all &= t.max <= x && summary.n_reached == lock.seeds;
        if worst.is_none_or(|(_, w)| t.max - x > w) {
            worst = Some((x, t.max - x));
        }
    }
    let (x, excess) = worst.ok_or("lock-scaling has no MBP arm")?;
    Ok(Verdict {
        measured: format!("largest (traces - n) over seeds: {} at n = {}", number(excess), number(x)),
        holds: all,
    })
}

/// The lock's autonomous arms: the per-tumbler growth factor of the median steps, over the n
/// where every seed finished, at least 1.3.
fn lock_growth(runs: &Runs) -> Result<Verdict, String> {
    let lock = runs.run("lock-scaling")?;
    let mut rmax: Vec<(f64, f64)> = Vec::new();
    for arm in &lock.config.arms {
        let (Some(group), Some(x)) = (&arm.group, arm.x) else { continue };
        if group.starts_with("MBP") {
            continue;
        }
        let summary = runs.arm("lock-scaling", &arm.name)?;
        if let Some(steps) = summary.metrics.get("steps_to_optimal") {
            if summary.n_reached == lock.seeds {
                rmax.push((x, steps.median));
            }
        }
    }
    if rmax.len() < 3 {
        return Err(format!("fewer than 3 lock sizes where every R-Max seed finished ({})", rmax.len()));
    }
    rmax.sort_by(|a, b| a.0.total_cmp(&b.0));
    let factors: Vec<f64> = rmax.windows(2).map(|w| (w[1].1 / w[0].1).powf(1.0 / (w[1].0 - w[0].0))).collect();
    let min_factor = factors.iter().copied().fold(f64::INFINITY, f64::min);
    Ok(Verdict {
        measured: format!(
            "steps grow by a factor of at least {:.2} per extra tumbler over n = {}..{} (where every seed finished)",
            min_factor,
            number(rmax[0].0),
            number(rmax[rmax.len() - 1].0)
        ),
        holds: min_factor > 1.3,
    })
}
