//! Beyond the thesis (issue 13): the agent asks, the teacher chooses. Each asking arm against the
//! thesis's own protocol on the same seeds: human effort to an optimal policy at most 0.7 of the
//! thesis protocol's, at a final policy at least as good.

use super::{at, Chapter, Claim, Cmp, Test};

/// Human effort with `asking` at most 0.7 of `thesis`'s in `experiment`, with the final fraction
/// of start states optimal no lower.
fn effort_claim(experiment: &'static str, asking: String, thesis: String, statement: String) -> Claim {
    Claim::new(
        Chapter::Asking,
        "issue 13 target",
        statement,
        Test::All(vec![
            Test::Ratio {
                of: at(experiment, asking.clone(), "human_effort_to_optimal"),
                to: at(experiment, thesis.clone(), "human_effort_to_optimal"),
                at_most: 0.7,
            },
            Test::Between {
                left: at(experiment, asking, "final_fraction_optimal"),
                cmp: Cmp::AtLeast,
                right: at(experiment, thesis, "final_fraction_optimal"),
            },
        ]),
    )
}

/// The asking claims.
pub fn claims() -> Vec<Claim> {
    let mut claims = Vec::new();
    for learner in ["Q-learning", "R-Max"] {
        for mode in ["directive", "motivational"] {
            claims.push(effort_claim(
                "highway-asking",
                format!("{learner}, {mode}, agent-initiated"),
                format!("{learner}, {mode}, instructor-initiated"),
                format!(
                    "{learner} taught by the {mode} instructor needs at most 0.7 of the human effort when it asks \
                     than when the instructor pauses, at a final policy as good"
                ),
            ));
        }
    }
    claims
}
