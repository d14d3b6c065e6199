//! Chapter 4's claims: the learners and the modes of instruction on the highway.

use super::{at, Chapter, Claim, Cmp, Runs, Test, Verdict};

const LEARNERS: [&str; 2] = ["Q-learning", "R-Max"];

/// The numbers of purposeful negatives `highway-negative` compares (its arms `LEARNER, K = k`).
const SHOWN_NEGATIVES: [usize; 3] = [0, 5, 20];

/// One way of instructing, as the chapter's experiments name their arms.
#[derive(Clone, Copy)]
struct Mode {
    /// In sentences.
    label: &'static str,
    /// The experiment.
    experiment: &'static str,
    /// The arm's name after the learner's.
    suffix: &'static str,
    /// The thesis's own setting (not one of our extensions).
    thesis: bool,
}

impl Mode {
    fn arm(&self, learner: &str) -> String {
        format!("{learner} + {}", self.suffix)
    }
}

/// The learners alone, at the parameters every instructed highway experiment uses
/// (`highway-learners`, arm, in sentences).
const CHOSEN_ALONE: [(&str, &str); 2] = [
    ("R-Max alone, m = 10 (chosen)", "R-Max (m = 10)"),
    ("Q-learning alone, alpha = 1/n (chosen)", "Q-learning (learning rate 1/n, epsilon 0.05)"),
];

const MOTIVATIONAL: Mode =
    Mode { label: "motivational", experiment: "highway-motivational", suffix: "motivational", thesis: true };
/// The thesis's directive instructor: a watcher who notices a bad proposal with probability 0.5
/// and stops the world one step later (the every-step overrule is a labelled arm of
/// highway-directive, judged by no row: its learners never take a bad action, see the notes).
const DIRECTIVE: Mode = Mode {
    label: "directive (a watcher)",
    experiment: "highway-directive",
    suffix: "directive (thesis)",
    thesis: true,
};
const DIRECTIVE_VETO: Mode = Mode {
    label: "directive with our veto (extension)",
    experiment: "highway-directive",
    suffix: "directive, veto",
    thesis: false,
};
const ASSOCIATIVE: Mode =
    Mode { label: "associative", experiment: "highway-associative", suffix: "associative", thesis: true };

/// The thesis's three modes, in its order.
const THESIS_MODES: [Mode; 3] = [MOTIVATIONAL, DIRECTIVE, ASSOCIATIVE];

fn between(left: super::Measure, cmp: Cmp, right: super::Measure) -> Test {
    Test::Between { left, cmp, right }
}

/// The chapter's claims.
pub fn claims() -> Vec<Claim> {
    let mut claims = Vec::new();
    for (arm, label) in CHOSEN_ALONE {
        claims.push(Claim::new(
            Chapter::Instruction,
            "project (parameter choice)",
            format!(
                "{label} alone, with no instructor, reaches the optimal policy (epsilon 0.2, stable for 5,000 steps) \
                 in every seed within the 40,000-step budget of the instructed experiments"
            ),
            Test::Reached { experiment: "highway-learners", arm: arm.to_string(), all: true },
        ));
    }
    for mode in [MOTIVATIONAL, DIRECTIVE, DIRECTIVE_VETO, ASSOCIATIVE] {
        let e = mode.experiment;
        let source = if mode.thesis { "thesis 4.3, figures 4.7-4.10" } else { "extension (veto)" };
        claims.push(Claim::new(
            Chapter::Instruction,
            source,
            format!("R-Max learns faster than Q-learning ({})", mode.label),
            between(
                at(e, mode.arm("R-Max"), "steps_to_optimal"),
                Cmp::Less,
                at(e, mode.arm("Q-learning"), "steps_to_optimal"),
            ),
        ));
        for learner in LEARNERS {
            claims.push(Claim::new(
                Chapter::Instruction,
                source,
                format!("{learner} taught {} reaches the optimal policy for N = 2 in every seed", mode.label),
                Test::Reached { experiment: e, arm: mode.arm(learner), all: true },
            ));
        }
    }
    let assoc = |learner: &str, metric: &'static str| at(ASSOCIATIVE.experiment, ASSOCIATIVE.arm(learner), metric);
    claims.push(Claim::new(
        Chapter::Instruction,
        "thesis 4.3.3, figure 4.10",
        "Taught associatively, R-Max reaches the optimum with fewer collisions and fewer interactions than Q-learning",
        Test::All(vec![
            between(assoc("R-Max", "collisions_to_optimal"), Cmp::Less, assoc("Q-learning", "collisions_to_optimal")),
            between(
                assoc("R-Max", "interactions_to_optimal"),
                Cmp::Less,
                assoc("Q-learning", "interactions_to_optimal"),
            ),
        ]),
    ));
    // With the veto both learners need exactly the domain's count of bad pairs on the optimal
    // policy's reachable states, and under the every-step overrule both are corrected at almost
    // every step: corrections tell them apart only with the watching instructor, who stops
    // speaking once the learner stops proposing bad actions.
    let dir = |mode: Mode, learner: &str, metric: &'static str| at(mode.experiment, mode.arm(learner), metric);
    claims.push(Claim::new(
        Chapter::Instruction,
        "thesis 4.3.2.1",
        "R-Max's exploration costs extra directive corrections (the watching instructor, corrections over the \
         whole 40,000-step run)",
        between(dir(DIRECTIVE, "R-Max", "interactions"), Cmp::Greater, dir(DIRECTIVE, "Q-learning", "interactions")),
    ));
    claims.push(Claim::new(
        Chapter::Instruction,
        "extension (veto)",
        "With the veto, R-Max loses less value than Q-learning over the run (mean value lost by the greedy policy)",
        between(
            dir(DIRECTIVE_VETO, "R-Max", "mean_value_lost"),
            Cmp::Less,
            dir(DIRECTIVE_VETO, "Q-learning", "mean_value_lost"),
        ),
    ));
    for learner in LEARNERS {
        claims.push(Claim::new(
            Chapter::Instruction,
            "thesis 4.3.2.1",
            format!("Directive instruction teaches {learner} faster than motivational (steps to optimal)"),
            between(
                dir(DIRECTIVE, learner, "steps_to_optimal"),
                Cmp::Less,
                dir(MOTIVATIONAL, learner, "steps_to_optimal"),
            ),
        ));
    }
    claims.push(Claim::new(
        Chapter::Instruction,
        "thesis 4.4",
        "R-Max with the associative instructor is the best pairing (fewest interactions to optimal)",
        Test::Rule(Box::new(best_pairing)),
    ));
    claims.push(Claim::new(
        Chapter::Instruction,
        "thesis 4.3.4",
        "The trade-off of 4.3.4: with the most natural instruction (motivational), R-Max still learns faster and \
         collides less than Q-learning",
        Test::All(vec![
            between(
                dir(MOTIVATIONAL, "R-Max", "steps_to_optimal"),
                Cmp::Less,
                dir(MOTIVATIONAL, "Q-learning", "steps_to_optimal"),
            ),
            between(
                dir(MOTIVATIONAL, "R-Max", "collisions_to_optimal"),
                Cmp::Less,
                dir(MOTIVATIONAL, "Q-learning", "collisions_to_optimal"),
            ),
        ]),
    ));
    claims.push(Claim::new(
        Chapter::Instruction,
        "thesis 4.3.4",
        "The associative instructor is the best form of teaching for R-Max: fewer steps to optimal than motivational \
         or directive instruction",
        Test::All(vec![
            between(assoc("R-Max", "steps_to_optimal"), Cmp::Less, dir(MOTIVATIONAL, "R-Max", "steps_to_optimal")),
            between(assoc("R-Max", "steps_to_optimal"), Cmp::Less, dir(DIRECTIVE, "R-Max", "steps_to_optimal")),
        ]),
    ));
    // Associatively taught Q-learning runs into the step budget at N = 2 and 3, so its gap is read
    // in collisions; the vetoed directive learners never collide, so theirs is read in steps.
    for (label, suffix, gap) in [
        ("associative", "associative", "collisions_to_optimal"),
        ("directive with the veto", "directive (veto)", "steps_to_optimal"),
    ] {
        let arm = move |learner: &str, n: usize| format!("{learner} + {suffix}, N={n}");
        claims.push(Claim::new(
            Chapter::Instruction,
            "thesis 4.3.3.1",
            format!(
                "As the number of cars grows, Q-learning falls further behind R-Max ({label}): more steps to optimal \
                 at every N, and a gap in {gap} that grows with N"
            ),
            Test::Rule(Box::new(move |runs| scaling_gap(runs, &arm, gap))),
        ));
    }
    for learner in LEARNERS {
        let arm = |k: usize| format!("{learner}, K = {k}");
        let against_none = |metric: &'static str, cmp: Cmp| {
            Test::All(
                SHOWN_NEGATIVES[1..]
                    .iter()
                    .map(|&k| {
                        between(at("highway-negative", arm(k), metric), cmp, at("highway-negative", arm(0), metric))
                    })
                    .collect(),
            )
        };
        claims.push(Claim::new(
            Chapter::Instruction,
            "thesis 4.3.2.2",
            format!(
                "Purposefully showing a negative reward helps: {learner} needs fewer steps to optimal when the \
                 watching directive instructor (the thesis's setting, no veto) first directs the worst action K times"
            ),
            against_none("steps_to_optimal", Cmp::Less),
        ));
        claims.push(Claim::new(
            Chapter::Instruction,
            "thesis 4.3.2.2",
            format!(
                "Purposefully shown negatives cost no extra interactions ({learner}, to optimal, the watching \
                 directive instructor, no veto; each shown negative is one)"
            ),
            against_none("interactions_to_optimal", Cmp::AtMost),
        ));
    }
    // Its first half is true by construction (a learner overruled before every bad proposal
    // never takes a bad action, so it can learn nothing about one: highway-negative's notes); the
    // row can fail on its second half, the same learner let to meet bad actions by the watcher.
    for learner in LEARNERS {
        claims.push(Claim::new(
            Chapter::Instruction,
            "thesis 4.3.2.2",
            format!(
                "A learner only ever steered to good actions never learns what is bad ({learner}: none of the seeds \
                 under the every-step overrule, no veto, reaches the optimum; every seed under the watcher, who lets \
                 it meet bad actions, does)"
            ),
            Test::All(vec![
                Test::Reached { experiment: "highway-negative", arm: format!("{learner}, no veto, K = 0"), all: false },
                Test::Reached { experiment: "highway-negative", arm: format!("{learner}, K = 0"), all: true },
            ]),
        ));
    }
    for learner in LEARNERS {
        let arm = |timing: &str| format!("{learner}, motivational, human {timing}");
        // Judged on the value lost over the whole run, which is graded whether or not an arm
        // reaches the optimum (arms that spend the interaction budget unoptimal all cap their
        // steps to optimal at the run's length, which would decide a comparison of steps).
        let slower = |timing: &str| {
            between(
                at("highway-human-like", arm(timing), "mean_value_lost"),
                Cmp::Greater,
                at("highway-human-like", arm("on time"), "mean_value_lost"),
            )
        };
        claims.push(Claim::new(
            Chapter::Instruction,
            "project (human timing)",
            format!(
                "Rewards given early or late (human timing) slow learning ({learner}, motivational): more value \
                 lost over the run than with rewards on time"
            ),
            Test::All(vec![slower("early"), slower("late")]),
        ));
    }
    claims
}

/// highway-scaling: Q-learning needs more steps than R-Max at every N, and its excess in `gap`
/// grows strictly with N.
fn scaling_gap(runs: &Runs, arm: &dyn Fn(&str, usize) -> String, gap: &'static str) -> Result<Verdict, String> {
    let e = "highway-scaling";
    let mut shown = Vec::new();
    let mut slower_everywhere = true;
    let mut gaps = Vec::new();
    for n in 1..=3 {
        let value = |l: &str, metric: &'static str| runs.value(&at(e, arm(l, n), metric));
        let (qs, rs) = (value("Q-learning", "steps_to_optimal")?, value("R-Max", "steps_to_optimal")?);
        let (qg, rg) = (value("Q-learning", gap)?, value("R-Max", gap)?);
        slower_everywhere &= Cmp::Greater.decides(&qs, rs.median, rs.lower_bound);
        // A gap is a measurement only when neither side is a lower bound.
        gaps.push((qg.median - rg.median, rg.lower_bound || qg.lower_bound));
        shown.push(format!(
            "N = {n}: steps Q {} / R-Max {}, {gap} Q {} / R-Max {}",
            qs.show(),
            rs.show(),
            qg.show(),
            rg.show()
        ));
    }
    let growing = gaps.windows(2).all(|w| !w[0].1 && !w[1].1 && w[1].0 > w[0].0);
    Ok(Verdict { measured: format!("medians: {}", shown.join("; ")), holds: slower_everywhere && growing })
}

/// The six (learner, mode) pairings ranked by median interactions to optimal.
fn best_pairing(runs: &Runs) -> Result<Verdict, String> {
    let mut pairings: Vec<(String, super::Value)> = Vec::new();
    for mode in THESIS_MODES {
        for learner in LEARNERS {
            let arm = mode.arm(learner);
            let v = runs.value(&at(mode.experiment, arm.clone(), "interactions_to_optimal"))?;
            pairings.push((arm, v));
        }
    }
    pairings.sort_by(|a, b| a.1.median.total_cmp(&b.1.median));
    let ranking: Vec<String> = pairings.iter().map(|(a, v)| format!("{a} {}", v.show())).collect();
    let (best, value) = &pairings[0];
    Ok(Verdict {
        measured: format!("median interactions to optimal, fewest first: {}", ranking.join("; ")),
        holds: best == "R-Max + associative" && !value.lower_bound && pairings[1].1.median > value.median,
    })
}
