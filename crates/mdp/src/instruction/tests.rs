//! Tests of the instruction loop with a scripted learner and scripted instructors on a tiny
//! corridor: what each kind of intervention does, what is counted, and the budget.

use super::*;
use crate::{rng_from_seed, Discount, EvaluationSet, TabularEnvironment, TabularMdp, TabularMdpBuilder};

/// States 0..4 in a ring: action 0 moves right (-1, or -10 from state 3 = a "collision"),
/// action 1 stays (0). Optimal: stay everywhere. Start in 0.
fn ring() -> TabularMdp {
    let mut b = TabularMdpBuilder::new(4, 2);
    for s in 0..4 {
        let reward = if s == 3 { -10.0 } else { -1.0 };
        b.outcome(s, 0, 1.0, (s + 1) % 4, reward, false).unwrap();
        b.outcome(s, 1, 1.0, s, 0.0, false).unwrap();
    }
    b.start(0, 1.0);
    b.build().unwrap()
}

fn evaluator() -> Evaluator {
    Evaluator::new(ring(), Discount::new(0.9).unwrap(), EvaluationSet::AllStates, 1e-6).unwrap()
}

/// Always proposes action 0; its greedy policy is "stay" in the states it was told to stay in.
#[derive(Default)]
struct Recorder {
    learned: Vec<InstructedStep>,
    links: Vec<(usize, ClusterId, bool)>,
    stay: Vec<bool>,
    episodes: usize,
}

impl InstructedLearner for Recorder {
    fn propose(&mut self, _state: usize, _rng: &mut Rng) -> usize {
        0
    }
    fn learn(&mut self, step: &InstructedStep) {
        if step.transition.action == 1 {
            self.stay[step.transition.state] = true;
        }
        self.learned.push(*step);
    }
    fn link(&mut self, state: usize, cluster: ClusterId, named: bool) {
        self.links.push((state, cluster, named));
    }
    fn end_episode(&mut self) {
        self.episodes += 1;
    }
    fn greedy_policy(&self) -> Policy {
        Policy::new(self.stay.iter().map(|&s| usize::from(s)).collect())
    }
}

fn recorder() -> Recorder {
    Recorder { stay: vec![false; 4], ..Recorder::default() }
}

/// Gives the scripted intervention at each step (by step number), nothing after the script.
struct Script(Vec<Option<Intervention>>, Vec<InstructionView>);

impl Instructor for Script {
    fn intervene(&mut self, view: &InstructionView, _rng: &mut Rng) -> Option<Intervention> {
        self.1.push(*view);
        self.0.get(view.step).copied().flatten()
    }
}

fn run_with(script: Vec<Option<Intervention>>, config: &InstructionConfig) -> (InstructionOutcome, Recorder, Script) {
    let env = TabularEnvironment::new(ring());
    let mut learner = recorder();
    let mut instructor = Script(script, Vec::new());
    let out = run(&env, &mut learner, &mut instructor, &evaluator(), config, &mut rng_from_seed(1)).unwrap();
    (out, learner, instructor)
}

#[test]
fn a_reward_replaces_the_previous_steps_reward() {
    let script = vec![None, Some(Intervention::Reward(-5.0)), None];
    let mut config = InstructionConfig::new(3);
    let (out, learner, _) = run_with(script.clone(), &config);
    assert_eq!(out.interactions, InteractionCounts { rewards: 1, actions: 0, clusters: 0 });
    let rewards: Vec<f64> = learner.learned.iter().map(|s| s.transition.reward).collect();
    assert_eq!(rewards, vec![-5.0, -1.0, -1.0], "the judgement lands on step 0, the others keep the environment's");
    assert_eq!(learner.learned[0].human_reward, Some(-5.0));
    // Motivational: the environment's reward is hidden, silence is worth the default.
    config.reward_source = RewardSource::Instructor;
    config.default_human_reward = 0.5;
    let (_, learner, _) = run_with(script, &config);
    let rewards: Vec<f64> = learner.learned.iter().map(|s| s.transition.reward).collect();
    assert_eq!(rewards, vec![-5.0, 0.5, 0.5]);
}

#[test]
fn the_instructor_sees_the_proposal_and_the_previous_transition() {
    let (_, _, instructor) = run_with(vec![], &InstructionConfig::new(2));
    let views = &instructor.1;
    assert_eq!(views.len(), 3, "two steps and the pause after the last");
    assert_eq!(views[2].previous.unwrap().state, 1);
    assert_eq!((views[0].state, views[0].proposed_action, views[0].previous), (0, 0, None));
    let previous = views[1].previous.unwrap();
    assert_eq!((previous.state, previous.action, previous.next_state, previous.reward), (0, 0, 1, -1.0));
    assert_eq!((views[1].state, views[1].step, views[1].episode_step), (1, 1, 1));
}

#[test]
fn the_last_step_of_an_episode_is_judged_too() {
    // Step 1 is the last; the pause after it (view.step = 2) judges it.
    let (out, learner, _) = run_with(vec![None, None, Some(Intervention::Reward(-3.0))], &InstructionConfig::new(2));
    assert_eq!(learner.learned[1].human_reward, Some(-3.0));
    assert_eq!(out.interactions.rewards, 1);
    // An action there has nothing to act on: ignored, not counted.
    let (out, _, _) = run_with(vec![None, None, Some(Intervention::Action(1))], &InstructionConfig::new(2));
    assert_eq!(out.interactions.total(), 0);
}

#[test]
fn a_reward_with_nothing_to_judge_is_counted_but_ignored() {
    let (out, learner, _) = run_with(vec![Some(Intervention::Reward(1.0))], &InstructionConfig::new(1));
    assert_eq!(out.unattached_rewards, 1);
    assert_eq!(out.interactions.rewards, 1);
    assert_eq!(learner.learned[0].human_reward, None);
}

#[test]
fn a_directive_action_is_executed_and_learned_from() {
    let mut config = InstructionConfig::new(4);
    config.check_every = 1;
    let script =
        vec![Some(Intervention::Action(1)), Some(Intervention::Action(1)), None, Some(Intervention::Action(0))];
    let (out, learner, _) = run_with(script, &config);
    assert_eq!(out.interactions.actions, 3);
    assert_eq!(out.overrides, 2, "the last one agreed with the proposal");
    assert!(learner.learned[0].overridden && learner.learned[0].transition.action == 1);
    assert_eq!(learner.learned[0].transition.next_state, 0, "stayed");
    assert_eq!(learner.learned[0].proposed_action, 0);
    assert!(!learner.learned[2].overridden);
}

#[test]
fn a_named_cluster_takes_every_following_state() {
    let script = vec![None, Some(Intervention::Cluster(2)), None, None, Some(Intervention::Cluster(0))];
    let (out, learner, _) = run_with(script, &InstructionConfig::new(6));
    assert_eq!(out.interactions.clusters, 2);
    // States visited: 0, 1, 2, 3, 0, 1 (always moving right).
    assert_eq!(learner.links, vec![(1, 2, true), (2, 2, false), (3, 2, false), (0, 0, true), (1, 0, false)]);
}

#[test]
fn an_unknown_cluster_a_bad_reward_or_action_is_an_error() {
    let env = TabularEnvironment::new(ring());
    let config = InstructionConfig::new(3);
    for bad in [Intervention::Cluster(16), Intervention::Reward(f64::NAN), Intervention::Action(2)] {
        let mut instructor = Script(vec![None, Some(bad)], Vec::new());
        let err =
            run(&env, &mut recorder(), &mut instructor, &evaluator(), &config, &mut rng_from_seed(1)).unwrap_err();
        assert!(matches!(err, MdpError::BadParameter { .. } | MdpError::ActionOutOfRange { .. }), "{err}");
    }
}

#[test]
fn the_budget_stops_the_questions() {
    let mut config = InstructionConfig::new(10);
    config.interaction_budget = Some(2);
    let script = vec![Some(Intervention::Action(1)); 10];
    let (out, _, instructor) = run_with(script, &config);
    assert_eq!(out.interactions.total(), 2);
    assert_eq!(out.pauses, 2);
    assert_eq!(instructor.1.len(), 2);
    assert_eq!(out.budget_spent_at, Some(1));
    config.interaction_budget = Some(0);
    let env = TabularEnvironment::new(ring());
    assert!(run(&env, &mut recorder(), &mut NoInstructor, &evaluator(), &config, &mut rng_from_seed(1)).is_err());
}

#[test]
fn bad_configs_are_refused() {
    let env = TabularEnvironment::new(ring());
    let mut config = InstructionConfig::new(0);
    assert!(run(&env, &mut recorder(), &mut NoInstructor, &evaluator(), &config, &mut rng_from_seed(1)).is_err());
    config = InstructionConfig::new(5);
    config.check_every = 0;
    assert!(run(&env, &mut recorder(), &mut NoInstructor, &evaluator(), &config, &mut rng_from_seed(1)).is_err());
    config = InstructionConfig::new(5);
    config.default_human_reward = f64::INFINITY;
    assert!(run(&env, &mut recorder(), &mut NoInstructor, &evaluator(), &config, &mut rng_from_seed(1)).is_err());
}

#[test]
fn collisions_and_steps_to_optimal_are_counted_as_configured() {
    // Moving right until told to stay: steps 0..3 move 0->1->2->3->0 (the last is a collision),
    // then the instructor makes the learner stay once in every state.
    let mut config = InstructionConfig::new(12);
    config.check_every = 2;
    config.is_collision = Some(Arc::new(|t: &Transition| t.reward <= -10.0));
    let mut script = vec![None; 4];
    script.extend([Some(Intervention::Action(1)), None]); // stay in 0, then move to 1
    script.extend([Some(Intervention::Action(1)), None]); // stay in 1, then move to 2
    script.extend([Some(Intervention::Action(1)), None]); // stay in 2, then move to 3
    script.extend([Some(Intervention::Action(1)), None]); // stay in 3, then move to 0 (collision)
    let (out, learner, _) = run_with(script, &config);
    assert_eq!(learner.greedy_policy().actions(), &[1, 1, 1, 1]);
    assert_eq!(out.collisions, 2);
    // The stay in 3 (step 10) is learned at step 11's pause, so only the last check (step 12)
    // sees a policy that stays everywhere.
    assert_eq!(out.steps_to_optimal, Some(12));
    assert_eq!(out.collisions_to_optimal, Some(2));
    assert_eq!(out.interactions_to_optimal.unwrap().actions, 4);
    assert_eq!(out.records.len(), 1 + 6);
    assert!(!out.optimal_at_start);
    assert_eq!(out.final_fraction_optimal, 1.0);
    // The value lost shrinks as states learn to stay, to none at the optimum.
    let lost: Vec<f64> = out.records.iter().map(|r| -r.mean_regret).collect();
    assert!(lost[0] > 0.0 && lost.windows(2).all(|w| w[1] <= w[0] + 1e-12), "{lost:?}");
    assert_eq!(*lost.last().unwrap(), 0.0);
    assert!(out.records.iter().all(|r| r.optimal == (r.mean_regret.abs() < 1e-9)));
}

#[test]
fn the_horizon_resets_the_world_and_the_active_cluster() {
    let mut config = InstructionConfig::new(5);
    config.horizon = 2;
    let (out, learner, instructor) = run_with(vec![Some(Intervention::Cluster(1))], &config);
    assert_eq!(out.episodes, 3);
    assert_eq!(learner.episodes, 3);
    assert_eq!(learner.links, vec![(0, 1, true), (1, 1, false)]);
    // Pauses: steps 0, 1, the end of episode 1, then step 2 starts episode 2.
    assert_eq!(instructor.1[2].previous.unwrap().state, 1);
    assert_eq!(instructor.1[3].episode_step, 0);
    assert_eq!(instructor.1[3].previous, None);
    assert_eq!(instructor.1[3].active_cluster, None);
    assert_eq!(learner.learned.len(), 5);
}

#[test]
fn after_the_budget_unjudged_steps_have_no_human_reward_and_no_cluster() {
    // Under RewardSource::Instructor a step nobody judged is not handed over as reward 0
    // (that washed out every punishment); under Environment it still is.
    let mut config = InstructionConfig::new(10);
    config.interaction_budget = Some(2);
    config.reward_source = RewardSource::Instructor;
    let script = vec![None, Some(Intervention::Reward(-1.0)), Some(Intervention::Reward(-1.0))];
    let (out, learner, _) = run_with(script.clone(), &config);
    assert_eq!(out.budget_spent_at, Some(2));
    assert!(learner.learned.iter().all(|s| s.instructor_asked), "{:?}", learner.learned);
    assert_eq!(learner.learned.len(), 2, "steps 0 and 1, judged at the pauses of steps 1 and 2");
    config.reward_source = RewardSource::Environment;
    let (_, learner, _) = run_with(script, &config);
    assert_eq!(learner.learned.len(), 10);
    // Once the instructor is gone no state joins the last cluster named.
    let mut config = InstructionConfig::new(6);
    config.interaction_budget = Some(1);
    let (_, learner, _) = run_with(vec![Some(Intervention::Cluster(1))], &config);
    assert_eq!(learner.links, vec![(0, 1, true)]);
}

/// Optimal (stays everywhere) while it has learned from `optimal_while` steps, else never stays.
struct Relapsing {
    learned: usize,
    optimal_while: fn(usize) -> bool,
}

impl InstructedLearner for Relapsing {
    fn propose(&mut self, _state: usize, _rng: &mut Rng) -> usize {
        0
    }
    fn learn(&mut self, _step: &InstructedStep) {
        self.learned += 1;
    }
    fn link(&mut self, _state: usize, _cluster: ClusterId, _named: bool) {}
    fn greedy_policy(&self) -> Policy {
        Policy::new(vec![usize::from((self.optimal_while)(self.learned)); 4])
    }
}

#[test]
fn a_relapse_after_being_optimal_is_seen_because_the_whole_budget_is_spent() {
    // Optimal after learning 1 to 3 steps, then not, then again from 7 on: a run stopped a few
    // steps after its first optimal check would report 1 (or 2) and hide the relapse.
    let mut config = InstructionConfig::new(12);
    config.check_every = 1;
    let env = TabularEnvironment::new(ring());
    let mut learner = Relapsing { learned: 0, optimal_while: |n| (1..4).contains(&n) || n >= 7 };
    let out = run(&env, &mut learner, &mut NoInstructor, &evaluator(), &config, &mut rng_from_seed(1)).unwrap();
    assert_eq!(out.steps, 12, "every step of the budget is taken");
    assert_eq!(out.records.len(), 13);
    let optimal: Vec<bool> = out.records.iter().map(|r| r.optimal).collect();
    assert!(optimal[2] && !optimal[6], "optimal early, then a relapse: {optimal:?}");
    // A step is learned at the next step's pause, so the 7th is learned during step 8.
    assert_eq!(out.steps_to_optimal, Some(8), "the step it last became optimal: {optimal:?}");
}

/// Five states: 0 (the only start) goes to 1 (action 0, certain) or to 2 or 3 at random
/// (action 1); 4 is reached from nowhere but itself. Every pair has its own reward.
fn branching() -> TabularMdp {
    let mut b = TabularMdpBuilder::new(5, 2);
    b.outcome(0, 0, 1.0, 1, -1.0, false).unwrap();
    b.outcome(0, 1, 0.5, 2, -2.0, false).unwrap();
    b.outcome(0, 1, 0.5, 3, 0.5, false).unwrap();
    for s in 1..5 {
        b.outcome(s, 0, 1.0, s, -(s as f64), false).unwrap();
        b.outcome(s, 1, 1.0, (s + 1) % 5, 0.25 * s as f64, false).unwrap();
    }
    b.start(0, 1.0);
    b.build().unwrap()
}

proptest::proptest! {
    /// The judge reuses a report only when it cannot differ: after any sequence of policies its
    /// report equals a fresh evaluation of the policy every time (up to the evaluation's own
    /// tolerance: iterating to 1e-12 from other values leaves other last digits).
    #[test]
    fn the_judge_reports_what_a_fresh_evaluation_would(policies in proptest::collection::vec(proptest::collection::vec(0usize..2, 5), 1..12)) {
        let evaluator = Evaluator::new(branching(), Discount::new(0.9).unwrap(), EvaluationSet::StartStates, 1e-9).unwrap();
        let mut judge = Judge::new(&evaluator);
        for actions in policies {
            let policy = Policy::new(actions);
            let fresh = evaluator.judge(&policy).unwrap();
            let values = evaluator.policy_values(&policy).unwrap();
            let worst = evaluator.states().iter().map(|&s| evaluator.optimal_values()[s] - values[s]).fold(0.0, f64::max);
            let judged = judge.judge(&evaluator, policy).unwrap();
            proptest::prop_assert!((judged.worst_loss - worst).abs() < 1e-9, "worst loss {} not {worst}", judged.worst_loss);
            let reused = judged.report;
            proptest::prop_assert_eq!((reused.optimal, reused.fraction_optimal), (fresh.optimal, fresh.fraction_optimal));
            proptest::prop_assert!((reused.mean_regret - fresh.mean_regret).abs() < 1e-9, "{:?} {:?}", reused, fresh);
        }
    }
}

#[test]
fn the_judge_skips_changes_off_the_reachable_states_only() {
    let evaluator = Evaluator::new(branching(), Discount::new(0.9).unwrap(), EvaluationSet::StartStates, 1e-9).unwrap();
    let mut judge = Judge::new(&evaluator);
    judge.judge(&evaluator, Policy::new(vec![0, 0, 0, 0, 0])).unwrap();
    // 0 -> 1 -> 1 ...: states 2, 3 and 4 are off the path.
    judge.judge(&evaluator, Policy::new(vec![0, 0, 1, 1, 1])).unwrap();
    assert_eq!(judge.evaluations, 1, "only unreachable states changed");
    // Now 1 leads on to 2, which the policy sends to 3, and so on.
    judge.judge(&evaluator, Policy::new(vec![0, 1, 1, 1, 1])).unwrap();
    assert_eq!(judge.evaluations, 2, "a reachable state changed");
    // The random branch reaches 2 and 3 at once.
    judge.judge(&evaluator, Policy::new(vec![1, 1, 1, 1, 1])).unwrap();
    assert_eq!(judge.evaluations, 3);
}

/// The recorder, unsure of any pair it has not learned from yet.
struct Curious(Recorder, Vec<bool>);

impl InstructedLearner for Curious {
    fn propose(&mut self, state: usize, rng: &mut Rng) -> usize {
        self.0.propose(state, rng)
    }
    fn learn(&mut self, step: &InstructedStep) {
        self.1[step.transition.state * 2 + step.transition.action] = true;
        self.0.learn(step);
    }
    fn link(&mut self, state: usize, cluster: ClusterId, named: bool) {
        self.0.link(state, cluster, named);
    }
    fn greedy_policy(&self) -> Policy {
        self.0.greedy_policy()
    }
    fn unsure(&self, state: usize, action: usize) -> bool {
        !self.1[state * 2 + action]
    }
}

/// Answers every question in state 2 (with `answer`), declines the others, and never
/// intervenes on its own.
struct Answers(Intervention, Vec<Question>);

impl Instructor for Answers {
    fn intervene(&mut self, _view: &InstructionView, _rng: &mut Rng) -> Option<Intervention> {
        panic!("with the agent's initiative the instructor is only asked questions")
    }
    fn answer(&mut self, question: &Question, _view: &InstructionView, _rng: &mut Rng) -> Option<Intervention> {
        self.1.push(*question);
        (question.state == 2).then_some(self.0)
    }
}

fn run_asking(
    kind: InterventionKind,
    answer: Intervention,
    max_steps: usize,
) -> (InstructionOutcome, Curious, Answers) {
    let env = TabularEnvironment::new(ring());
    let mut learner = Curious(recorder(), vec![false; 8]);
    let mut instructor = Answers(answer, Vec::new());
    let mut config = InstructionConfig::new(max_steps);
    config.initiative = Initiative::Agent(kind);
    if kind == InterventionKind::Reward {
        config.reward_source = RewardSource::Instructor;
    }
    let out = run(&env, &mut learner, &mut instructor, &evaluator(), &config, &mut rng_from_seed(1)).unwrap();
    (out, learner, instructor)
}

#[test]
fn an_agent_asks_for_an_action_where_it_is_unsure_once_per_pair() {
    // Proposes "move right" around the ring, unsure of each (s, 0) it has not taken; it asks
    // about each pair once; in state 2 it is told to stay (once: it then asked about (2, 0)).
    let (out, learner, instructor) = run_asking(InterventionKind::Action, Intervention::Action(1), 10);
    let asked: Vec<(usize, usize)> = instructor.1.iter().map(|q| (q.state, q.action)).collect();
    assert_eq!(asked, vec![(0, 0), (1, 0), (2, 0), (3, 0)]);
    assert!(instructor.1.iter().all(|q| q.kind == InterventionKind::Action));
    assert_eq!((out.questions, out.declined, out.interactions.actions), (4, 3, 1));
    assert_eq!(out.pauses, 4, "the world pauses only for questions");
    assert_eq!(out.instructor_pauses, 0);
    assert_eq!(out.human_effort(), 5, "four questions and one action");
    assert_eq!(out.overrides, 1);
    let stayed: Vec<usize> = learner.0.learned.iter().filter(|s| s.overridden).map(|s| s.transition.state).collect();
    assert_eq!(stayed, vec![2]);
    // The environment's reward: every step is learned from, none judged by the instructor.
    assert_eq!(learner.0.learned.len(), 10);
    assert!(learner.0.learned.iter().all(|s| !s.instructor_asked));
}

#[test]
fn an_agent_asks_for_a_reward_after_a_step_it_was_unsure_of() {
    let (out, learner, instructor) = run_asking(InterventionKind::Reward, Intervention::Reward(-2.0), 8);
    // Steps (0,0), (1,0), (2,0), (3,0) are new: a question after each; (0,0) again is not.
    let asked: Vec<(usize, usize)> = instructor.1.iter().map(|q| (q.state, q.action)).collect();
    assert_eq!(asked, vec![(0, 0), (1, 0), (2, 0), (3, 0)]);
    assert_eq!((out.questions, out.declined, out.interactions.rewards), (4, 3, 1));
    assert_eq!(out.human_effort(), 5);
    let judged: Vec<(usize, Option<f64>)> =
        learner.0.learned.iter().map(|s| (s.transition.state, s.human_reward)).collect();
    assert_eq!(judged, vec![(0, None), (1, None), (2, Some(-2.0)), (3, None)], "only the steps asked about");
    assert_eq!(out.records.last().unwrap().human_effort, 5);
}

#[test]
fn with_the_instructors_initiative_each_pause_it_uses_counts_once() {
    let script = vec![Some(Intervention::Action(1)), None, Some(Intervention::Reward(-1.0))];
    let (out, _, _) = run_with(script, &InstructionConfig::new(3));
    assert_eq!((out.instructor_pauses, out.questions), (2, 0));
    assert_eq!(out.human_effort(), 4, "two pauses, an action and a reward");
    let mut config = InstructionConfig::new(3);
    config.initiative = Initiative::Agent(InterventionKind::Cluster);
    assert!(config.check().is_err(), "clusters are named on the instructor's initiative");
}

/// Checks at these steps, optimal where `ok` says so, with a worst loss of 0 or 1.
fn checks(ok: &[(usize, bool)]) -> Vec<CheckRecord> {
    ok.iter()
        .map(|&(step, optimal)| CheckRecord {
            step,
            collisions: step / 10,
            interactions: 0,
            counts: InteractionCounts::default(),
            human_effort: 0,
            fraction_optimal: if optimal { 1.0 } else { 0.0 },
            optimal,
            mean_regret: 0.0,
            worst_loss: if optimal { 0.0 } else { 1.0 },
        })
        .collect()
}

#[test]
fn a_stable_optimum_needs_the_whole_window_and_counts_the_relapses_after_it() {
    use super::stable_optimum;
    // Optimal at 100 but not at 200; optimal from 300 to 600, relapsing at 700, back at 800.
    let records = checks(&[
        (0, false),
        (100, true),
        (200, false),
        (300, true),
        (400, true),
        (500, true),
        (600, true),
        (700, false),
        (800, true),
        (900, true),
    ]);
    let s = stable_optimum(&records, 300, None).unwrap();
    assert_eq!((s.at.step, s.at.collisions, s.relapses), (300, 30, 1));
    // Optimal for 500 of the 600 steps from 300 to 900.
    assert!((s.fraction_after - 500.0 / 600.0).abs() < 1e-12, "{}", s.fraction_after);
    // A window longer than any optimal stretch, or running past the end, is never met.
    assert_eq!(stable_optimum(&records, 400, None), None);
    assert_eq!(stable_optimum(&checks(&[(0, false), (100, true)]), 100, None), None);
    // The loop's own definition (optimal to the end) would say 800; a window of 0 says 100.
    assert_eq!(stable_optimum(&records, 0, None).map(|s| s.at.step), Some(100));
    // Another accuracy judges the worst loss instead of the evaluator's verdict.
    assert_eq!(stable_optimum(&records, 300, Some(1.0)).map(|s| (s.at.step, s.relapses)), Some((0, 0)));
}
