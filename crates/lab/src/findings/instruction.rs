//! Chapter 4's claims: the learners and the modes of instruction on the highway.

use super::{at, Chapter, Claim, Cmp, Runs, Test, Verdict};

const MODES: [&str; 3] = ["motivational", "directive", "associative"];
const LEARNERS: [&str; 2] = ["Q-learning", "R-Max"];

/// The numbers of purposeful negatives `highway-negative` compares (its arms `LEARNER, K = k`).
const SHOWN_NEGATIVES: [usize; 3] = [0, 5, 20];

fn experiment(mode: &str) -> &'static str {
    match mode {
        "motivational" => "highway-motivational",
        "directive" => "highway-directive",
        _ => "highway-associative",
    }
}

/// The chapter's claims.
pub fn claims() -> Vec<Claim> {
    let mut claims = Vec::new();
    for mode in MODES {
        let e = experiment(mode);
        claims.push(Claim::new(
            Chapter::Instruction,
            "thesis 4.3",
            format!("R-Max learns faster than Q-learning ({mode})"),
            Test::Between {
                left: at(e, format!("R-Max + {mode}"), "steps_to_optimal"),
                cmp: Cmp::Less,
                right: at(e, format!("Q-learning + {mode}"), "steps_to_optimal"),
            },
        ));
        for learner in LEARNERS {
            let arm = format!("{learner} + {mode}");
            claims.push(Claim::new(
                Chapter::Instruction,
                "thesis 4.3",
                format!("{arm} reaches the optimal policy for N = 2 in every seed"),
                Test::Reached { experiment: e, arm, all: true },
            ));
        }
    }
    claims.push(Claim::new(
        Chapter::Instruction,
        "thesis 4.3.2",
        "R-Max's exploration costs extra directive corrections",
        Test::Between {
            left: at("highway-directive", "R-Max + directive", "actions_to_optimal"),
            cmp: Cmp::Greater,
            right: at("highway-directive", "Q-learning + directive", "actions_to_optimal"),
        },
    ));
    claims.push(Claim::new(
        Chapter::Instruction,
        "thesis 4.4",
        "R-Max with the associative instructor is the best pairing (fewest interactions)",
        Test::Rule(Box::new(best_pairing)),
    ));
    for learner in LEARNERS {
        let arm = |k: usize| format!("{learner}, K = {k}");
        let against_none = |metric: &'static str, cmp: Cmp| {
            Test::All(
                SHOWN_NEGATIVES[1..]
                    .iter()
                    .map(|&k| Test::Between {
                        left: at("highway-negative", arm(k), metric),
                        cmp,
                        right: at("highway-negative", arm(0), metric),
                    })
                    .collect(),
            )
        };
        claims.push(Claim::new(
            Chapter::Instruction,
            "thesis 4.3.2.2",
            format!(
                "Purposefully showing a negative reward helps: {learner} needs fewer steps to optimal when the \
                 directive instructor first directs the worst action K times"
            ),
            against_none("steps_to_optimal", Cmp::Less),
        ));
        claims.push(Claim::new(
            Chapter::Instruction,
            "thesis 4.3.2.2",
            format!("Purposefully shown negatives cost no extra interactions ({learner}; each shown negative is one)"),
            against_none("interactions_to_optimal", Cmp::AtMost),
        ));
    }
    for learner in LEARNERS {
        claims.push(Claim::new(
            Chapter::Instruction,
            "thesis 4.3.2.2",
            format!(
                "A learner only ever steered to good actions never learns what is bad ({learner}, directive, no veto)"
            ),
            Test::All(vec![
                Test::Reached { experiment: "highway-negative", arm: format!("{learner}, no veto, K = 0"), all: false },
                Test::Reached { experiment: "highway-negative", arm: format!("{learner}, K = 0"), all: true },
            ]),
        ));
    }
    for learner in LEARNERS {
        let arm = |timing: &str| format!("{learner}, motivational, human {timing}");
        let slower = |timing: &str| Test::Between {
            left: at("highway-human-like", arm(timing), "steps_to_optimal"),
            cmp: Cmp::Greater,
            right: at("highway-human-like", arm("on time"), "steps_to_optimal"),
        };
        claims.push(Claim::new(
            Chapter::Instruction,
            "project (human timing)",
            format!("Rewards given early or late (human timing) slow learning ({learner}, motivational)"),
            Test::All(vec![slower("early"), slower("late")]),
        ));
    }
    claims
}

/// The six (learner, mode) pairings ranked by median interactions to optimal.
fn best_pairing(runs: &Runs) -> Result<Verdict, String> {
    let mut pairings: Vec<(String, super::Value)> = Vec::new();
    for mode in MODES {
        for learner in LEARNERS {
            let arm = format!("{learner} + {mode}");
            let v = runs.value(&at(experiment(mode), arm.clone(), "interactions_to_optimal"))?;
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
