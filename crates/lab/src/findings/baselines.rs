//! Diuk, Cohen and Littman 2008's autonomous learners in Taxi, the published numbers the
//! thesis's chapter 3 sets its own against.

use super::{at, Chapter, Claim, Cmp, Test};

const DIUK: &str = "Diuk 2008";

/// The baselines' claims.
pub fn claims() -> Vec<Claim> {
    let steps = "steps_to_optimal";
    vec![
        // Diuk's Taxi table orders the learners by the structure they are given: objects < a DBN
        // < nothing < an optimistic start < nothing at all.
        Claim::new(
            Chapter::Baselines,
            DIUK,
            "In 5x5 Taxi the learners keep Diuk 2008's order: DOORmax < Factored R-Max < R-Max < optimistic \
             Q-learning < Q-learning (median steps to optimal)",
            Test::Ascending(vec![
                at("taxi-apprenticeship", "DOORmax", steps),
                at("taxi-autonomous", "Factored R-Max", steps),
                at("taxi-autonomous", "R-Max", steps),
                at("taxi-autonomous", "Q-learning, optimistic", steps),
                at("taxi-autonomous", "Q-learning", steps),
            ]),
        ),
        Claim::new(
            Chapter::Baselines,
            DIUK,
            "DOORmax needs at most 529 steps in 5x5 Taxi (Diuk 2008)",
            Test::Median { of: at("taxi-apprenticeship", "DOORmax", steps), cmp: Cmp::AtMost, reference: 529.0 },
        ),
        Claim::new(
            Chapter::Baselines,
            DIUK,
            "DOORmax needs at most 821 steps in 10x10 Taxi (Diuk 2008)",
            Test::Median { of: at("taxi-scaling", "DOORmax 10x10", steps), cmp: Cmp::AtMost, reference: 821.0 },
        ),
    ]
}
