//! Beyond the thesis (issue 13): the agent asks, the teacher chooses. Each asking arm against the
//! thesis's own protocol on the same seeds: human effort to an optimal policy at most 0.7 of the
//! thesis protocol's, at a final policy at least as good.

use super::{at, Chapter, Claim, Cmp, Test};

/// Human effort to optimal with `asking` at most 0.7 of `thesis`'s in `experiment`, with the final
/// fraction of start states optimal no lower.
fn effort_claim(experiment: &'static str, asking: String, thesis: String, statement: String) -> Claim {
    effort_claim_on(experiment, asking, thesis, ("human_effort_to_optimal", "final_fraction_optimal"), statement)
}

/// [`effort_claim`] on other metrics: `(effort up to the arm's criterion, final value)`.
fn effort_claim_on(
    experiment: &'static str,
    asking: String,
    thesis: String,
    (effort, final_value): (&'static str, &'static str),
    statement: String,
) -> Claim {
    Claim::new(
        Chapter::Asking,
        "issue 13 target",
        statement,
        Test::All(vec![
            Test::Ratio {
                of: at(experiment, asking.clone(), effort),
                to: at(experiment, thesis.clone(), effort),
                at_most: 0.7,
            },
            Test::Between {
                left: at(experiment, asking, final_value),
                cmp: Cmp::AtLeast,
                right: at(experiment, thesis, final_value),
            },
        ]),
    )
}

/// The asking claims.
pub fn claims() -> Vec<Claim> {
    let mut claims = Vec::new();
    for (experiment, map) in [("taxi-asking", "5x5"), ("taxi10-asking", "10x10")] {
        for (arm, who) in [
            ("agent-initiated", "the agent asks for traces"),
            ("teacher-chooses-start", "the teacher also chooses the start"),
        ] {
            claims.push(effort_claim(
                experiment,
                arm.into(),
                "teacher-initiated".into(),
                format!(
                    "In {map} Taxi, when {who}, the MBP-Agent needs at most 0.7 of the thesis protocol's human effort to an \
                     optimal policy, at a final policy as good"
                ),
            ));
        }
    }
    for experiment in ["taxi-asking", "taxi10-asking"] {
        let map = if experiment == "taxi-asking" { "5x5" } else { "10x10" };
        claims.push(effort_claim(
            experiment,
            "agent-initiated-blend".into(),
            "teacher-initiated".into(),
            format!(
                "In {map} Taxi, when the agent explores on its own where a wrong guess is cheap and asks elsewhere (the \
                 blend), the MBP-Agent needs at most 0.7 of the thesis protocol's human effort to an optimal policy, at a \
                 final policy as good"
            ),
        ));
    }
    // The lock's teacher-chooses-start arm is not judged: it equals agent-initiated by
    // construction (lock-asking's notes say why), so a row on it would test nothing.
    for (arm, who) in [
        ("agent-initiated", "the MB agent asks for traces"),
        ("KWIK optimistic agent-initiated", "the optimistic KWIK agent asks for traces"),
        ("agent-initiated-blend", "the agent explores where a failed unlock is cheap and asks elsewhere (the blend)"),
    ] {
        claims.push(effort_claim(
            "lock-asking",
            arm.into(),
            "teacher-initiated".into(),
            format!(
                "On a random 12-tumbler lock, when {who}, it needs at most 0.7 of the thesis protocol's human effort to \
                 an optimal policy, at a final policy as good"
            ),
        ));
    }
    for arm in ["agent-initiated", "teacher-chooses-start", "agent-initiated-blend"] {
        claims.push(
            Claim::new(
                Chapter::Asking,
                "issue 13 target (5.5 traces with the thesis's protocol)",
                format!("In 5x5 Taxi the MBP-Agent is optimal after at most 4 traces (median), {arm}"),
                Test::Median { of: at("taxi-asking", arm, "traces_to_optimal"), cmp: Cmp::AtMost, reference: 4.0 },
            )
            .with_beside(vec![at("taxi-asking", "teacher-initiated", "traces_to_optimal")]),
        );
    }
    for (arm, who) in [
        ("agent-initiated", "the agent asks for traces"),
        ("teacher-chooses-start", "the teacher also chooses the start"),
        ("agent-initiated-blend", "the agent explores where a wrong guess is cheap and asks elsewhere (the blend)"),
    ] {
        claims.push(effort_claim_on(
            "robot-taxi-asking",
            arm.into(),
            "teacher-initiated".into(),
            ("human_effort_to_two_successes", "final_value"),
            format!(
                "On the robot taxi, when {who}, two successes in a row take at most 0.7 of the thesis protocol's human \
                 effort, at a final value as good"
            ),
        ));
    }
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
