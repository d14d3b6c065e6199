//! Criterion benchmark of exact policy evaluation as the protocols judge a policy: the whole MDP
//! (`Evaluator::policy_values`) against the states the policy reaches from the evaluation set
//! (`Evaluator::reached_values`, whose stochastic sweeps start from V*).
//!
//! Two domains of help-domains, each with its start states as the evaluation set: Taxi (500
//! states, 300 starts, deterministic) and the robot taxi (6,000 states, 300 starts, stochastic).
//! Two policies each, built outside the timed closures: the optimal one (greedy in V*), and a
//! learner's (the optimal one with the action of every seventh state replaced by a fixed other
//! one, so that some paths loop). Run with `cargo bench -p help-mdp --bench evaluation`.

use criterion::{black_box, criterion_main, Criterion};
use help_domains::robot_taxi::{MotionNoise, RobotTaxi};
use help_domains::taxi::{Taxi, TaxiMap};
use help_mdp::{greedy_policy, Discount, EvaluationSet, Evaluator, Policy, TabularMdp};

/// The optimal policy of `evaluator`'s MDP, and the same with every seventh state's action changed.
fn policies(evaluator: &Evaluator) -> [(&'static str, Policy); 2] {
    let optimal = greedy_policy(evaluator.mdp(), evaluator.optimal_values(), evaluator.gamma()).expect("sizes match");
    let n_actions = evaluator.mdp().n_actions();
    let learner =
        optimal.actions().iter().enumerate().map(|(s, &a)| if s % 7 == 0 { (a + 1) % n_actions } else { a }).collect();
    [("optimal", optimal), ("learner", Policy::new(learner))]
}

/// Both evaluations of both policies of both domains.
fn evaluation(c: &mut Criterion) {
    let gamma = Discount::new(0.95).expect("0.95 is a discount");
    let domains: [(&str, TabularMdp); 2] = [
        ("taxi", Taxi::new(TaxiMap::classic()).tabular_mdp()),
        ("robot_taxi", RobotTaxi::new(MotionNoise::default()).expect("the default noise is valid").tabular_mdp()),
    ];
    for (domain, mdp) in domains {
        let evaluator = Evaluator::new(mdp, gamma, EvaluationSet::StartStates, 1e-6).expect("the domain solves");
        for (which, policy) in policies(&evaluator) {
            // The two give the same verdict (the test of `reached_values` checks the values).
            let full = evaluator.report(&evaluator.policy_values(&policy).expect("a valid policy"));
            assert_eq!(full.optimal, evaluator.judge(&policy).expect("a valid policy").optimal);
            c.bench_function(&format!("policy_values_{domain}_{which}"), |b| {
                b.iter(|| evaluator.policy_values(black_box(&policy)).expect("a valid policy"))
            });
            c.bench_function(&format!("reached_values_{domain}_{which}"), |b| {
                b.iter(|| evaluator.reached_values(black_box(&policy), &[]).expect("a valid policy"))
            });
        }
    }
}

/// The benchmarks in one group (what `criterion_group!` would generate, documented).
fn benches() {
    let mut c = Criterion::default().configure_from_args();
    evaluation(&mut c);
}

criterion_main!(benches);
