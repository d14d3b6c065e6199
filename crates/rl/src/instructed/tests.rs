//! Tests of the instructed learners on small hand-built MDPs (help-rl names no domain): the
//! carry-over of human rewards by feature configuration, vetoes, shared cluster values, bad
//! input, and whole runs of the instruction loop with a directive instructor that knows Q*.

use super::*;
use crate::{QLearningParams, RMaxParams};
use help_mdp::instruction::{run, InstructionConfig, RewardSource};
use help_mdp::{
    q_values, rng_from_seed, value_iteration, Discount, EvaluationSet, Evaluator, InstructedLearner, InstructionView,
    Instructor, Intervention, Rng, TabularEnvironment, TabularMdp, TabularMdpBuilder, Transition, ValueIterationConfig,
};

fn step(state: usize, action: usize, reward: f64, next_state: usize, human: Option<f64>) -> InstructedStep {
    InstructedStep {
        transition: Transition { state, action, reward, next_state, terminal: false },
        human_reward: human,
        instructor_asked: true,
        proposed_action: action,
        overridden: false,
    }
}

fn overridden(state: usize, proposed: usize, action: usize, next_state: usize) -> InstructedStep {
    InstructedStep { proposed_action: proposed, overridden: true, ..step(state, action, 0.0, next_state, None) }
}

/// Four states, two configurations: {0, 1} and {2, 3}.
fn features() -> FeatureTable {
    FeatureTable::new(2, vec![0, 0, 1, 1]).unwrap()
}

fn q_learner(options: InstructionOptions) -> InstructedQLearning {
    let params = QLearningParams::new(4, 3, 0.9).alpha(0.5).epsilon(0.0).check().unwrap();
    InstructedQLearning::new(params, options).unwrap()
}

fn rmax(options: InstructionOptions) -> InstructedRMax {
    let params = RMaxParams::new(4, 3, 0.9, 1.0).check().unwrap();
    InstructedRMax::new(params, options, -100.0).unwrap()
}

#[test]
fn a_human_reward_carries_over_to_an_unseen_state_with_the_same_features() {
    let mut q = q_learner(InstructionOptions::with_features(features()));
    q.try_learn(&step(0, 2, -4.0, 2, Some(-4.0))).unwrap();
    assert_eq!(q.carried_reward(1, 2), Some(-4.0));
    assert_eq!(q.q(1, 2), -4.0, "state 1 was never seen but shares state 0's features");
    assert_eq!(q.q(2, 2), 0.0, "other features: nothing carried");
    assert_eq!(q.greedy_action(1), 0);
    // Silence on a later asked step halves the mean.
    q.try_learn(&step(1, 2, 0.0, 2, None)).unwrap();
    assert_eq!(q.carried_reward(0, 2), Some(-2.0));
    // Without a feature view nothing carries over.
    let mut plain = q_learner(InstructionOptions::default());
    plain.try_learn(&step(0, 2, -4.0, 2, Some(-4.0))).unwrap();
    assert_eq!(plain.q(1, 2), 0.0);

    let mut r = rmax(InstructionOptions::with_features(features()));
    let optimistic = r.params().optimistic_value();
    r.try_learn(&step(0, 2, -4.0, 2, Some(-4.0))).unwrap();
    assert!((r.q(1, 2) - (-4.0 + 0.9 * optimistic)).abs() < 1e-6, "{}", r.q(1, 2));
    assert!((r.q(3, 2) - optimistic).abs() < 1e-6);
    assert_ne!(r.greedy_action(1), 2);
}

#[test]
fn an_override_vetoes_the_proposed_action_until_it_is_directed() {
    let mut q = q_learner(InstructionOptions::default());
    q.try_learn(&overridden(0, 0, 1, 1)).unwrap();
    assert!(q.is_vetoed(0, 0));
    assert_ne!(q.greedy_action(0), 0);
    let mut rng = rng_from_seed(1);
    let mut explorer = InstructedQLearning::new(
        QLearningParams::new(4, 3, 0.9).epsilon(1.0).check().unwrap(),
        InstructionOptions::default(),
    )
    .unwrap();
    explorer.try_learn(&overridden(0, 0, 1, 1)).unwrap();
    assert!((0..200).all(|_| explorer.propose(0, &mut rng) != 0), "exploration skips vetoed actions");
    // Directing the vetoed action lifts the veto; every action is never vetoed at once.
    q.try_learn(&overridden(0, 1, 0, 1)).unwrap();
    assert!(!q.is_vetoed(0, 0) && q.is_vetoed(0, 1));
    q.try_learn(&overridden(0, 2, 0, 1)).unwrap();
    assert!(q.is_vetoed(0, 2) && !q.is_vetoed(0, 0));
    // With the option off, an override only teaches the transition taken.
    let mut off = q_learner(InstructionOptions { veto_overridden: false, ..InstructionOptions::default() });
    off.try_learn(&overridden(0, 0, 1, 1)).unwrap();
    assert!(!off.is_vetoed(0, 0));

    let mut r = rmax(InstructionOptions::default());
    r.try_learn(&overridden(0, 0, 1, 1)).unwrap();
    assert!(r.is_vetoed(0, 0));
    assert_eq!(r.planner().q(0, 0), -100.0, "the planner values a vetoed pair at veto_value");
    assert_ne!(r.greedy_action(0), 0);
}

#[test]
fn linked_states_share_the_clusters_values() {
    let mut q = q_learner(InstructionOptions::default());
    q.try_link(0, 3).unwrap();
    q.try_link(1, 3).unwrap();
    q.try_learn(&step(0, 0, -2.0, 2, None)).unwrap();
    assert_eq!(q.q(1, 0), -1.0, "state 1 was never tried but is in state 0's cluster");
    assert_eq!(q.cluster_q_row(3).unwrap(), &[-1.0, 0.0, 0.0]);
    assert!(q.cluster_q_row(2).is_err(), "cluster 2 was never named");
    assert!(q.try_link(0, 16).is_err());
    assert_eq!(q.greedy_action(1), 1);

    let mut r = rmax(InstructionOptions::default());
    r.try_link(0, 1).unwrap();
    r.try_link(1, 1).unwrap();
    r.try_learn(&step(0, 0, -1.0, 2, None)).unwrap();
    assert_eq!(r.cluster_visits(1).unwrap(), vec![1, 0, 0]);
    // The cluster's action 0 is known (-1 then state 2, worth Rmax/(1-gamma)); state 1 has
    // never acted but plans with it.
    let optimistic = r.params().optimistic_value();
    assert!((r.q(1, 0) - (-1.0 + 0.9 * optimistic)).abs() < 1e-6, "{}", r.q(1, 0));
    assert!(r.cluster_visits(0).is_err());
    assert!(r.cluster_visits(99).is_err());
}

#[test]
fn linking_a_successor_redirects_the_models_that_lead_to_it() {
    let mut r = rmax(InstructionOptions::default());
    // State 2, action 0 is known to lead to state 3.
    r.try_learn(&step(2, 0, 0.0, 3, None)).unwrap();
    // Cluster 0 learns that its action 1 is bad: -1 forever (a self-loop through state 0).
    r.try_link(0, 0).unwrap();
    for _ in 0..40 {
        for a in 0..3 {
            r.try_learn(&step(0, a, -1.0, 0, None)).unwrap();
        }
    }
    let before = r.q(2, 0);
    r.try_link(3, 0).unwrap();
    let after = r.q(2, 0);
    assert!(after < before - 1.0, "state 3 now plans as cluster 0: {before} -> {after}");
}

#[test]
fn bad_input_is_an_error_and_changes_nothing() {
    let mut q = q_learner(InstructionOptions::default());
    assert!(matches!(q.try_learn(&step(0, 0, f64::NAN, 1, None)), Err(RlError::NonFiniteReward { .. })));
    assert!(matches!(q.try_learn(&step(4, 0, 0.0, 1, None)), Err(RlError::StateOutOfRange { .. })));
    assert!(matches!(q.try_learn(&step(0, 3, 0.0, 1, None)), Err(RlError::ActionOutOfRange { .. })));
    assert_eq!(q.n_updates(), 0);
    let params = QLearningParams::new(5, 3, 0.9).check().unwrap();
    assert!(InstructedQLearning::new(params, InstructionOptions::with_features(features())).is_err());
    let params = RMaxParams::new(4, 3, 0.9, 1.0).check().unwrap();
    assert!(InstructedRMax::new(params.clone(), InstructionOptions::default(), f64::NAN).is_err());
    assert!(InstructedRMax::new(params.clone(), InstructionOptions::default(), 50.0).is_err());
    let no_clusters = InstructionOptions { max_clusters: 0, ..InstructionOptions::default() };
    assert!(InstructedRMax::new(params, no_clusters, -10.0).is_err());
    let mut r = rmax(InstructionOptions::default());
    assert!(r.try_learn(&step(0, 0, f64::INFINITY, 1, None)).is_err());
    assert_eq!(r.model().n_known(), 0);
    assert!(r.try_link(4, 0).is_err());
}

/// A ring of 6 states with a "car" rule: action 0 moves on (reward 0, but -10 into state 0),
/// action 1 moves on too but pays -1 (a lane change), action 2 stays (-1). From state 5, action 1
/// jumps to state 1 (dodging state 0 for -1): optimal is action 0 everywhere but in 5.
fn ring() -> TabularMdp {
    let mut b = TabularMdpBuilder::new(6, 3);
    for s in 0..6 {
        let next = (s + 1) % 6;
        b.outcome(s, 0, 1.0, next, if next == 0 { -10.0 } else { 0.0 }, false).unwrap();
        if s == 5 {
            b.outcome(s, 1, 1.0, 1, -1.0, false).unwrap();
        } else {
            b.outcome(s, 1, 1.0, next, if next == 0 { -11.0 } else { -1.0 }, false).unwrap();
        }
        b.outcome(s, 2, 1.0, s, -1.0, false).unwrap();
    }
    b.uniform_start(&[1, 2, 3]);
    b.build().unwrap()
}

/// Overrides every action worse than optimal with the optimal one.
struct Directive {
    q: Vec<f64>,
}

impl Instructor for Directive {
    fn intervene(&mut self, view: &InstructionView, _rng: &mut Rng) -> Option<Intervention> {
        let row = &self.q[view.state * 3..view.state * 3 + 3];
        let best = crate::argmax_lowest(row);
        (row[view.proposed_action] < row[best] - 1e-6).then_some(Intervention::Action(best))
    }
}

fn directive(mdp: &TabularMdp, gamma: Discount) -> Directive {
    let v = value_iteration(mdp, &ValueIterationConfig::new(gamma)).unwrap();
    Directive { q: q_values(mdp, &v.values, gamma).unwrap() }
}

#[test]
fn a_directive_instructor_teaches_both_learners_the_ring() {
    let mdp = ring();
    let gamma = Discount::new(0.9).unwrap();
    let env = TabularEnvironment::new(mdp.clone());
    let evaluator = Evaluator::new(mdp.clone(), gamma, EvaluationSet::StartStates, 1e-6).unwrap();
    let mut config = InstructionConfig::new(300);
    config.check_every = 1;
    config.is_collision = Some(std::sync::Arc::new(|t: &Transition| t.reward <= -10.0));
    let mut learners: Vec<Box<dyn InstructedLearner>> = vec![
        Box::new(
            InstructedQLearning::new(
                QLearningParams::new(6, 3, 0.9).alpha(0.5).epsilon(0.0).check().unwrap(),
                InstructionOptions::default(),
            )
            .unwrap(),
        ),
        Box::new(
            InstructedRMax::new(
                RMaxParams::new(6, 3, 0.9, 1.0).check().unwrap(),
                InstructionOptions::default(),
                -110.0,
            )
            .unwrap(),
        ),
    ];
    for learner in &mut learners {
        let mut instructor = directive(&mdp, gamma);
        let out = run(&env, learner.as_mut(), &mut instructor, &evaluator, &config, &mut rng_from_seed(3)).unwrap();
        assert!(out.steps_to_optimal.is_some(), "{out:?}");
        assert_eq!(out.collisions, 0, "the instructor never lets it crash");
        assert!(out.interactions.actions > 0 && out.interactions.actions <= 18, "{:?}", out.interactions);
        assert_eq!(learner.greedy_policy().action(5), 1);
    }
}

#[test]
fn without_vetoes_a_directive_instructor_cannot_teach_rmax_what_is_wrong() {
    // The thesis's observation (section 4.3.2.2): shown only good actions, the agent never learns
    // that the others are bad, so its optimistic untried actions keep winning.
    let mdp = ring();
    let gamma = Discount::new(0.9).unwrap();
    let env = TabularEnvironment::new(mdp.clone());
    let evaluator = Evaluator::new(mdp.clone(), gamma, EvaluationSet::StartStates, 1e-6).unwrap();
    let config = InstructionConfig::new(300);
    let mut learner = InstructedRMax::new(
        RMaxParams::new(6, 3, 0.9, 1.0).check().unwrap(),
        InstructionOptions { veto_overridden: false, ..InstructionOptions::default() },
        -110.0,
    )
    .unwrap();
    let out = run(&env, &mut learner, &mut directive(&mdp, gamma), &evaluator, &config, &mut rng_from_seed(3)).unwrap();
    assert_eq!(out.steps_to_optimal, None);
    assert!(out.interactions.actions > 200, "the instructor corrects it forever: {:?}", out.interactions);
}

#[test]
fn motivational_rewards_alone_teach_q_learning_the_ring() {
    // The instructor is the reward function: -1 after an action worse than optimal, else silence.
    struct Motivational {
        q: Vec<f64>,
    }
    impl Instructor for Motivational {
        fn intervene(&mut self, view: &InstructionView, _rng: &mut Rng) -> Option<Intervention> {
            let t = view.previous?;
            let row = &self.q[t.state * 3..t.state * 3 + 3];
            (row[t.action] < row[crate::argmax_lowest(row)] - 1e-6).then_some(Intervention::Reward(-1.0))
        }
    }
    let mdp = ring();
    let gamma = Discount::new(0.9).unwrap();
    let env = TabularEnvironment::new(mdp.clone());
    let evaluator = Evaluator::new(mdp.clone(), gamma, EvaluationSet::StartStates, 1e-6).unwrap();
    let mut config = InstructionConfig::new(2000);
    config.reward_source = RewardSource::Instructor;
    let mut learner = InstructedQLearning::new(
        QLearningParams::new(6, 3, 0.9).alpha(0.5).epsilon(0.1).check().unwrap(),
        InstructionOptions::default(),
    )
    .unwrap();
    let mut instructor = Motivational { q: directive(&mdp, gamma).q };
    let out = run(&env, &mut learner, &mut instructor, &evaluator, &config, &mut rng_from_seed(5)).unwrap();
    assert!(out.steps_to_optimal.is_some(), "{:?}", out.records.last());
    assert!(out.interactions.rewards > 0);
}

/// A human-like motivational instructor on the ring, as help-teach's: it looks at a pause with
/// probability `attention`, punishes an action worse than optimal, and a share `error` of the
/// inputs it gives have the wrong sign (praise); `budget` inputs at most (the loop's).
struct HumanMotivational {
    q: Vec<f64>,
    attention: f64,
    error: f64,
}

impl Instructor for HumanMotivational {
    fn intervene(&mut self, view: &InstructionView, rng: &mut Rng) -> Option<Intervention> {
        use rand::Rng as _;
        let t = view.previous?;
        if rng.gen::<f64>() >= self.attention {
            return None;
        }
        let row = &self.q[t.state * 3..t.state * 3 + 3];
        if row[t.action] >= row[crate::argmax_lowest(row)] - 1e-6 {
            return None;
        }
        Some(Intervention::Reward(if rng.gen::<f64>() < self.error { 1.0 } else { -1.0 }))
    }
}

fn human_motivational_run(
    learner: &mut dyn InstructedLearner,
    attention: f64,
    error: f64,
    budget: Option<usize>,
    seed: u64,
) -> help_mdp::instruction::InstructionOutcome {
    human_motivational_run_for(learner, attention, error, budget, seed, 3000)
}

fn human_motivational_run_for(
    learner: &mut dyn InstructedLearner,
    attention: f64,
    error: f64,
    budget: Option<usize>,
    seed: u64,
    steps: usize,
) -> help_mdp::instruction::InstructionOutcome {
    let mdp = ring();
    let gamma = Discount::new(0.9).unwrap();
    let env = TabularEnvironment::new(mdp.clone());
    let evaluator = Evaluator::new(mdp.clone(), gamma, EvaluationSet::StartStates, 1e-6).unwrap();
    let mut config = InstructionConfig::new(steps);
    config.reward_source = RewardSource::Instructor;
    config.interaction_budget = budget;
    config.check_every = 10;
    let mut instructor = HumanMotivational { q: directive(&mdp, gamma).q, attention, error };
    run(&env, learner, &mut instructor, &evaluator, &config, &mut rng_from_seed(seed)).unwrap()
}

fn ring_q_learner() -> InstructedQLearning {
    InstructedQLearning::new(
        QLearningParams::new(6, 3, 0.9).alpha(0.5).epsilon(0.1).check().unwrap(),
        InstructionOptions::default(),
    )
    .unwrap()
}

fn ring_rmax() -> InstructedRMax {
    InstructedRMax::new(RMaxParams::new(6, 3, 0.9, 1.0).check().unwrap(), InstructionOptions::default(), -110.0)
        .unwrap()
}

#[test]
fn both_learners_still_reach_optimal_with_a_mildly_human_like_motivational_instructor() {
    // Regression: R-Max with m = 1 froze the first reward of a pair, so one missed pause
    // (silence, 0) or one wrong praise after the costly move made it look harmless for ever.
    let make = |name: &str| -> Box<dyn InstructedLearner> {
        if name == "R-Max" {
            Box::new(ring_rmax())
        } else {
            Box::new(ring_q_learner())
        }
    };
    for seed in 0..5 {
        for name in ["Q-learning", "R-Max"] {
            let perfect = human_motivational_run(make(name).as_mut(), 1.0, 0.0, None, seed);
            let human = human_motivational_run(make(name).as_mut(), 0.9, 0.1, None, seed);
            assert!(perfect.steps_to_optimal.is_some(), "{name}, seed {seed}: {:?}", perfect.records.last());
            assert!(human.steps_to_optimal.is_some(), "{name}, seed {seed}: {:?}", human.records.last());
            let (p, h) = (perfect.interactions.rewards, human.interactions.rewards);
            assert!(h <= 3 * p.max(5), "{name}, seed {seed}: {h} interactions against {p} for a perfect instructor");
        }
    }
}

#[test]
fn rmax_keeps_averaging_the_human_judgement_of_a_known_pair() {
    let mut learner = rmax(InstructionOptions::default());
    // Silence first (a missed pause): the pair becomes known with reward 0 ...
    learner.learn(&step(0, 1, 0.0, 1, None));
    assert_eq!(learner.human_reward(0, 1), None);
    let q_before = learner.q(0, 1);
    // ... then two punishments: its reward is the mean judgement, -2/3, not the first 0.
    learner.learn(&step(0, 1, -1.0, 1, Some(-1.0)));
    learner.learn(&step(0, 1, -1.0, 1, Some(-1.0)));
    let mean = learner.human_reward(0, 1).unwrap();
    assert!((mean + 2.0 / 3.0).abs() < 1e-12, "{mean}");
    assert!(learner.q(0, 1) < q_before - 0.5, "{} then {}", q_before, learner.q(0, 1));
    // Steps nobody was asked about change nothing.
    learner.learn(&InstructedStep { instructor_asked: false, ..step(0, 1, 0.0, 1, None) });
    assert_eq!(learner.human_reward(0, 1), Some(mean));
}

#[test]
fn spending_the_budget_does_not_destroy_a_learned_policy() {
    // The budget runs out long before the step budget; afterwards the loop no longer hands over
    // unjudged steps as reward 0, so the policy learned from the rewards given stays optimal.
    // (R-Max stops exploring once it knows the ring, so it needs about 20 rewards in all.)
    let out = human_motivational_run_for(&mut ring_q_learner(), 1.0, 0.0, Some(60), 1, 30_000);
    let spent = out.budget_spent_at.unwrap_or_else(|| panic!("budget not spent: {:?}", out.interactions));
    assert!(spent < 2500, "{spent}");
    assert!(out.steps_to_optimal.is_some(), "{:?}", out.records.last());
    assert_eq!(out.final_fraction_optimal, 1.0);
}

#[test]
fn a_state_belongs_to_the_cluster_it_was_linked_to_most_often() {
    // A human-like associative instructor who missed a pause lets a state join a wrong cluster
    // once; that single link must not undo two right ones.
    let mut q = q_learner(InstructionOptions::default());
    let mut r = rmax(InstructionOptions::default());
    for learner in [&mut q as &mut dyn InstructedLearner, &mut r] {
        learner.link(1, 0, true);
        learner.link(1, 0, false);
        learner.link(1, 2, false);
    }
    assert_eq!((q.cluster_of(1), r.cluster_of(1)), (Some(0), Some(0)));
    // On a tie the latest link wins (a perfect instructor's relink still decides at once).
    q.link(2, 0, true);
    q.link(2, 1, true);
    assert_eq!(q.cluster_of(2), Some(1));
}

#[test]
fn rmax_is_unsure_of_the_pairs_it_does_not_know_and_has_not_been_told_to_avoid() {
    let mut r = rmax(InstructionOptions::default());
    assert!(r.unsure(0, 1));
    r.learn(&step(0, 1, 0.0, 1, None));
    assert!(!r.unsure(0, 1), "known after m = 1 visit");
    assert!(r.unsure(0, 0));
    // Steered from 0 to 2 in state 0: 0 is vetoed there, so no question about it.
    r.learn(&overridden(0, 0, 2, 1));
    assert!(!r.unsure(0, 0));
}

#[test]
fn q_learning_is_unsure_of_untried_pairs_uninstructed_states_and_close_values() {
    let mut q = q_learner(InstructionOptions::with_features(features()));
    assert!(q.unsure(0, 0), "never tried");
    // A human reward for (0, 0): tried, and configuration {0, 1} is now instructed.
    q.learn(&step(0, 0, -4.0, 1, Some(-4.0)));
    q.learn(&step(0, 1, 0.0, 1, None));
    q.learn(&step(0, 2, 0.0, 1, None));
    // Actions 1 and 2 are worth the same in state 0: still unsure there.
    assert!(q.unsure(0, 1));
    q.learn(&step(0, 2, 2.0, 1, Some(2.0)));
    // Action 2 is now clearly best in state 0, which is tried and instructed: sure.
    assert!(!q.unsure(0, 2));
    // State 2's configuration was never instructed; state 1's pairs were never tried.
    q.learn(&step(2, 0, 0.0, 3, None));
    assert!(q.unsure(2, 0) && q.unsure(1, 0));
}
