//! Chapter 3's claims: the MBP-Agent (the thesis's, with Diuk's DOORmax hypotheses, and our
//! extension, named apart) against DOORmax in Taxi, the random combination locks, valid traces
//! staying bounded, the robot taxi and the teacher the agent can beat.

use super::{at, Arms, Chapter, Claim, Cmp, Test, UNIVERSAL_RATE};
use crate::config::ArmConfig;
use crate::runner::SeedResult;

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
    // Diuk 2008 judged optimality on a few probe states, not on every start: the same agent on
    // that criterion, so the row above (every start) and this one show where its tail is.
    claims.push(Claim::new(
        Chapter::Apprenticeship,
        "thesis 3.4.1, on Diuk 2008's probe states",
        "On Diuk's probe states, the thesis's MBP-Agent needs fewer of its own steps than DOORmax in 10x10 Taxi",
        Test::Between {
            left: at("taxi-scaling", "MBP-Agent (thesis) 10x10", "steps_to_optimal_probes"),
            cmp: Cmp::Less,
            right: at("taxi-scaling", "DOORmax 10x10", "steps_to_optimal_probes"),
        },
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
        "our reading of thesis 3.3.2",
        "The MBP-Agent is optimal in a lock after at most r traces, one per relevant tumbler, for every n and seed",
        lock_traces("MBP-Agent", Bound::Relevant),
    ));
    claims.push(Claim::new(
        Chapter::Apprenticeship,
        "thesis 3.3.2",
        "The MBP-Agent is optimal in a lock after at most n traces (n tumblers), for every n and seed",
        lock_traces("MBP-Agent", Bound::Tumblers),
    ));
    // "Exponential in r": the learner cannot tell the 2^r settings of the relevant tumblers
    // apart, and r = n/4 in lock-scaling, so the rate the claim names is 2 per relevant tumbler,
    // 2^(1/4) per tumbler.
    claims.push(Claim::new(
        Chapter::Apprenticeship,
        "thesis 3.3.3",
        "The KWIK conjunction learner alone says \"I don't know\" exponentially often in the lock's size: at \
         least 2 times more per relevant tumbler (r = n/4)",
        Test::Growth {
            experiment: "lock-scaling",
            group: "KWIK conjunctions",
            metric: "dont_knows",
            unit: "extra tumbler",
            cmp: Cmp::AtLeast,
            factor: 2f64.powf(0.25),
        },
    ));
    // The thesis's own setting of 3.3.3: a conjunction of size O(n), every tumbler may matter,
    // so the learner "has no idea which of the 2^n settings" opens the lock and must say "I don't
    // know" at each new one: about 2^(n-1) of them before it finds the one. Judged at half that
    // rate on a log scale (2 times more per two extra tumblers), which a polynomial count over
    // n = 4..10 (n^3 grows 1.58 times per tumbler there) would not reach by much.
    claims.push(Claim::new(
        Chapter::Apprenticeship,
        "thesis 3.3.3 (every tumbler may matter)",
        "With every tumbler relevant (2^n combinations), the KWIK conjunction learner alone says \"I don't know\" \
         exponentially often in n: at least 2 times more per two extra tumblers",
        Test::Growth {
            experiment: "lock-scaling",
            group: "Thesis setting (r = n): KWIK",
            metric: "dont_knows",
            unit: "extra tumbler",
            cmp: Cmp::AtLeast,
            factor: std::f64::consts::SQRT_2,
        },
    ));
    claims.push(Claim::new(
        Chapter::Apprenticeship,
        "thesis 3.3.3 (every tumbler may matter)",
        "With every tumbler relevant, the MBP-Agent (KWIK conjunctions) is optimal after one trace: \"if it does see \
         this one positive example it will have learned the correct combination\", for every n and seed",
        lock_traces("Thesis setting (r = n): MBP-Agent", Bound::One),
    ));
    claims.push(Claim::new(
        Chapter::Apprenticeship,
        "thesis 3.3.1",
        "Flat R-Max's steps to an optimal policy in the lock grow exponentially in n: at least 2 times more per \
         tumbler (2^n states)",
        Test::Growth {
            experiment: "lock-scaling",
            group: "R-Max",
            metric: "steps_to_optimal",
            unit: "extra tumbler",
            cmp: Cmp::AtLeast,
            factor: 2.0,
        },
    ));
    claims.push(Claim::new(
        Chapter::Apprenticeship,
        "thesis 3.3.2",
        "The mistake-bound learner without a teacher never reaches an optimal policy",
        Test::Fraction {
            experiment: "lock-scaling",
            arms: Arms::Group("MB conjunctions"),
            passing: "an optimal policy",
            test: Box::new(|_, seed| Some(seed.reached)),
            cmp: Cmp::AtMost,
            reference: super::universal_none(),
        },
    ));
    // Definition 2 and Theorem 1: valid traces are bounded, so in a long run they stop. Judged on
    // the arms whose teacher decides by the agent's value (the Q test); the thesis protocol's
    // "a trace after every episode until two successes" stops by construction and is left out.
    // The robot taxi's m = 5 arms freeze each condition, so they are not the epsilon-accurate
    // learner the theorem is about: judged instead in robot-taxi-accuracy, below.
    claims.push(Claim::new(
        Chapter::Apprenticeship,
        "thesis Definition 2, Theorem 1",
        format!(
            "Valid traces stop: none in the second half of the run in at least 90% of seeds (taxi-apprenticeship: \
             {THESIS_MBP}; {EXTENSION_MBP})"
        ),
        valid_traces_stop("taxi-apprenticeship", Arms::Named(vec![THESIS_MBP.into(), EXTENSION_MBP.into()])),
    ));
    claims.push(Claim::new(
        Chapter::Apprenticeship,
        "thesis Definition 2, Theorem 1",
        "Valid traces stop in the lock: none in the second half of the run in at least 90% of seeds (every MBP-Agent arm)",
        valid_traces_stop("lock-scaling", Arms::Group("MBP-Agent")),
    ));
    // Theorem 1 on a learner whose accuracy matches epsilon (robot-taxi-accuracy): bounded valid
    // traces fall with the run, and grow with 1/epsilon more slowly than the budget, which grows
    // 4 times per halving of epsilon there (a learner that never learned would grow as fast).
    let accuracy_arms = ["epsilon = 0.2", "epsilon = 0.1", "epsilon = 0.05"];
    claims.push(Claim::new(
        Chapter::Apprenticeship,
        "thesis Definition 2, Theorem 1",
        "Robot taxi, an epsilon-accurate MBP-Agent: its valid traces fall with the run, fewer in the second half \
         than in the first (median), at every epsilon",
        Test::All(
            accuracy_arms
                .iter()
                .map(|arm| Test::Between {
                    left: at("robot-taxi-accuracy", *arm, "valid_traces_second_half"),
                    cmp: Cmp::Less,
                    right: at("robot-taxi-accuracy", *arm, "valid_traces_first_half"),
                })
                .collect(),
        ),
    ));
    claims.push(Claim::new(
        Chapter::Apprenticeship,
        "thesis Definition 3, Theorem 1 (degree ours)",
        "Robot taxi, an epsilon-accurate MBP-Agent: its valid traces grow at most polynomially in 1/epsilon, by less \
         than 4 times per halving of epsilon (its budget grows 4 times)",
        Test::Growth {
            experiment: "robot-taxi-accuracy",
            group: "MBP-Agent, keep counting, planner within epsilon",
            metric: "valid_traces",
            unit: "halving of epsilon",
            cmp: Cmp::Less,
            factor: 4.0,
        },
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
    // Valid traces let an agent outperform its teacher (thesis 3.2, after Definition 1). Judged on
    // a teacher with a fixed flaw: with a noisy one the agent learns the deterministic model from
    // any transition and ends at pi*, so its margin is V* minus the mixed teacher's value in every
    // seed, true by construction (the noisy arms stay in the experiment, reported, not judged).
    for (agent, arm) in [("thesis", THESIS_MBP), ("extension", EXTENSION_MBP)] {
        for percent in [10, 30] {
            claims.push(Claim::new(
                Chapter::Apprenticeship,
                if agent == "thesis" {
                    "thesis 3.2.1 (valid traces)"
                } else {
                    "thesis 3.2.1 (valid traces; extension)"
                },
                format!(
                    "{arm} ends with a better policy than a teacher who takes a fixed wrong action in {percent}% of \
                     states: final value above the teacher's"
                ),
                Test::Median {
                    of: at("noisy-teacher", format!("{agent}, wrong in {percent}% of states"), "value_over_teacher"),
                    cmp: Cmp::Greater,
                    reference: 0.0,
                },
            ));
        }
    }
    claims
}

/// What the MBP-Agent's traces are bounded by in the lock.
#[derive(Clone, Copy)]
enum Bound {
    /// r, the relevant tumblers (the lock's `k`).
    Relevant,
    /// n, all tumblers.
    Tumblers,
    /// One trace (one positive example).
    One,
}

/// The lock's MBP-Agent arms of `group`: the fraction of seeds optimal within the bound on
/// traces, every size pooled, read as a universal claim.
fn lock_traces(group: &'static str, bound: Bound) -> Test {
    Test::Fraction {
        experiment: "lock-scaling",
        arms: Arms::Group(group),
        passing: match bound {
            Bound::Relevant => "an optimal policy within r traces",
            Bound::Tumblers => "an optimal policy within n traces",
            Bound::One => "an optimal policy within one trace",
        },
        test: Box::new(move |arm: Option<&ArmConfig>, seed: &SeedResult| {
            let params = arm?.domain.as_ref().map(|d| &d.params);
            let get = |key: &str| params.and_then(|p| p.get(key)).and_then(|v| v.as_integer()).map(|v| v as f64);
            let n = get("n")?;
            let limit = match bound {
                Bound::Relevant => get("k").unwrap_or(n),
                Bound::Tumblers => n,
                Bound::One => 1.0,
            };
            let traces = seed.metrics.get("traces_to_optimal")?;
            Some(seed.reached && !seed.capped.contains("traces_to_optimal") && *traces <= limit)
        }),
        cmp: Cmp::AtLeast,
        reference: UNIVERSAL_RATE,
    }
}

/// The fraction of seeds of `arms` with no valid trace in the second half of the run, at least
/// 0.9.
fn valid_traces_stop(experiment: &'static str, arms: Arms) -> Test {
    Test::Fraction {
        experiment,
        arms,
        passing: "no valid trace in the second half",
        test: Box::new(|_, seed| seed.metrics.get("valid_traces_second_half").map(|v| *v == 0.0)),
        cmp: Cmp::AtLeast,
        reference: 0.9,
    }
}
