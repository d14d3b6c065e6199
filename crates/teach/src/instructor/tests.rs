//! Tests of the simulated instructors on the highway with one car: what each says in the
//! situations of figures 4.4, 4.7 and 4.9 (a car ahead in the agent's lane), and every
//! human-like imperfection and bad parameter.

use super::*;
use help_domains::highway::{Car, Highway, HighwayState};
use help_mdp::{rng_from_seed, Environment};

const LEFT: usize = 0;
const STAY: usize = 1;

fn highway() -> Highway {
    Highway::new(1).unwrap()
}

fn optimal(h: &Highway) -> OptimalQ {
    OptimalQ::new(&h.tabular_mdp(), Discount::new(0.9).unwrap()).unwrap()
}

/// The agent in the middle lane with a car one row ahead in that lane: staying collides.
fn danger(h: &Highway) -> usize {
    h.encode(&HighwayState { column: 2, cars: vec![Car { row: 3, lane: 1 }] }).unwrap()
}

/// The agent in the middle lane, the car far away in another lane: staying is right.
fn calm(h: &Highway) -> usize {
    h.encode(&HighwayState { column: 2, cars: vec![Car { row: 0, lane: 0 }] }).unwrap()
}

fn view(state: usize, proposed_action: usize, previous: Option<Transition>) -> InstructionView {
    InstructionView {
        state,
        proposed_action,
        previous,
        step: 0,
        episode_step: 0,
        interactions: 0,
        active_cluster: None,
    }
}

fn transition(h: &Highway, state: usize, action: usize) -> Transition {
    h.step(state, action, &mut rng_from_seed(0))
}

#[test]
fn q_star_sees_the_danger() {
    let h = highway();
    let q = optimal(&h);
    assert!(q.is_bad(danger(&h), STAY, 1e-6));
    assert!(!q.is_bad(danger(&h), LEFT, 1e-6));
    assert_eq!(q.best_action(calm(&h)), STAY);
    assert_eq!((q.n_states(), q.n_actions()), (h.n_states(), 3));
}

#[test]
fn the_directive_instructor_overrides_only_bad_actions() {
    let h = highway();
    let mut d = DirectiveInstructor::new(optimal(&h), DirectiveParams::default()).unwrap();
    let mut rng = rng_from_seed(1);
    assert_eq!(d.intervene(&view(danger(&h), STAY, None), &mut rng), Some(Intervention::Action(LEFT)));
    assert_eq!(d.intervene(&view(danger(&h), LEFT, None), &mut rng), None);
    assert_eq!(d.intervene(&view(calm(&h), STAY, None), &mut rng), None);
    assert_eq!(d.intervene(&view(calm(&h), LEFT, None), &mut rng), Some(Intervention::Action(STAY)));
    assert_eq!(d.interactions(), 2);
}

#[test]
fn the_motivational_instructor_punishes_after_a_bad_action_and_may_praise() {
    let h = highway();
    let (danger, calm) = (danger(&h), calm(&h));
    let mut m = MotivationalInstructor::new(optimal(&h), MotivationalParams::default()).unwrap();
    let mut rng = rng_from_seed(1);
    let crash = transition(&h, danger, STAY);
    assert_eq!(m.intervene(&view(crash.next_state, STAY, Some(crash)), &mut rng), Some(Intervention::Reward(-1.0)));
    let dodge = transition(&h, danger, LEFT);
    assert_eq!(m.intervene(&view(dodge.next_state, STAY, Some(dodge)), &mut rng), None);
    assert_eq!(m.intervene(&view(calm, LEFT, None), &mut rng), None, "nothing to judge yet");
    let params = MotivationalParams { praise_probability: 1.0, praise: 2.0, ..MotivationalParams::default() };
    let mut praising = MotivationalInstructor::new(optimal(&h), params).unwrap();
    assert_eq!(
        praising.intervene(&view(dodge.next_state, STAY, Some(dodge)), &mut rng),
        Some(Intervention::Reward(2.0))
    );
}

#[test]
fn an_early_instructor_judges_the_action_about_to_be_taken_and_a_late_one_the_step_before() {
    let h = highway();
    let (danger, calm) = (danger(&h), calm(&h));
    let human =
        |timing| MotivationalParams { human: HumanLike { timing, ..HumanLike::default() }, ..Default::default() };
    let mut rng = rng_from_seed(1);
    // The step just taken was fine (calm, stay); the agent is about to stay into a car.
    let fine = transition(&h, calm, STAY);
    let mut early = MotivationalInstructor::new(optimal(&h), human(Timing::Early)).unwrap();
    assert_eq!(early.intervene(&view(danger, STAY, Some(fine)), &mut rng), Some(Intervention::Reward(-1.0)));
    let mut on_time = MotivationalInstructor::new(optimal(&h), human(Timing::OnTime)).unwrap();
    assert_eq!(on_time.intervene(&view(danger, STAY, Some(fine)), &mut rng), None);
    // Late: a crash two steps ago is punished now.
    let crash = transition(&h, danger, STAY);
    let after = transition(&h, crash.next_state, STAY);
    let mut late = MotivationalInstructor::new(optimal(&h), human(Timing::Late)).unwrap();
    assert_eq!(late.intervene(&view(crash.next_state, STAY, Some(crash)), &mut rng), None);
    assert_eq!(late.intervene(&view(after.next_state, STAY, Some(after)), &mut rng), Some(Intervention::Reward(-1.0)));
    late.end_episode();
    assert_eq!(late.intervene(&view(after.next_state, STAY, Some(after)), &mut rng), None, "forgotten");
}

#[test]
fn the_associative_instructor_names_a_cluster_when_the_right_action_changes() {
    let h = highway();
    let mut a = AssociativeInstructor::new(optimal(&h), AssociativeParams::default()).unwrap();
    let mut rng = rng_from_seed(1);
    assert_eq!(a.n_clusters(), 3);
    let mut v = view(calm(&h), LEFT, None);
    assert_eq!(a.intervene(&v, &mut rng), Some(Intervention::Cluster(STAY)), "no cluster active yet");
    v.active_cluster = Some(STAY);
    assert_eq!(a.intervene(&v, &mut rng), None, "stay is still right");
    v.state = danger(&h);
    assert_eq!(a.intervene(&v, &mut rng), Some(Intervention::Cluster(LEFT)));
    v.active_cluster = Some(2);
    assert_eq!(a.intervene(&v, &mut rng), None, "going right dodges too: no need to rename");
}

#[test]
fn the_budget_silences_the_instructor() {
    let h = highway();
    let params = DirectiveParams { human: HumanLike { budget: Some(3), ..HumanLike::default() }, ..Default::default() };
    let mut d = DirectiveInstructor::new(optimal(&h), params).unwrap();
    let mut rng = rng_from_seed(1);
    let given = (0..10).filter(|_| d.intervene(&view(danger(&h), STAY, None), &mut rng).is_some()).count();
    assert_eq!(given, 3);
}

#[test]
fn an_inattentive_instructor_misses_about_the_expected_share() {
    let h = highway();
    let params = DirectiveParams { human: HumanLike { attention: 0.3, ..HumanLike::default() }, ..Default::default() };
    let mut d = DirectiveInstructor::new(optimal(&h), params).unwrap();
    let mut rng = rng_from_seed(2);
    let given = (0..4000).filter(|_| d.intervene(&view(danger(&h), STAY, None), &mut rng).is_some()).count();
    assert!((1000..1400).contains(&given), "{given}");
}

#[test]
fn fatigue_makes_errors_grow_with_the_interactions() {
    let h = highway();
    let human = HumanLike { fatigue: 0.001, max_error: 1.0, ..HumanLike::default() };
    let mut d = DirectiveInstructor::new(optimal(&h), DirectiveParams { human, ..Default::default() }).unwrap();
    let mut rng = rng_from_seed(3);
    let wrong: Vec<bool> = (0..2000)
        .map(|_| d.intervene(&view(danger(&h), STAY, None), &mut rng) != Some(Intervention::Action(LEFT)))
        .collect();
    let first = wrong[..500].iter().filter(|&&w| w).count();
    let last = wrong[1500..].iter().filter(|&&w| w).count();
    assert!(first < 200 && last > 350, "errors {first} early, {last} late");
    // A wrong motivational input has the wrong sign: praise after a bad action. Silence after a
    // good action stays silence (an error is a wrong input, never an input out of nothing).
    let human = HumanLike { error: 1.0, max_error: 1.0, ..HumanLike::default() };
    let mut m = MotivationalInstructor::new(optimal(&h), MotivationalParams { human, ..Default::default() }).unwrap();
    let dodge = transition(&h, danger(&h), LEFT);
    assert_eq!(m.intervene(&view(dodge.next_state, STAY, Some(dodge)), &mut rng), None);
    let crash = transition(&h, danger(&h), STAY);
    assert_eq!(m.intervene(&view(crash.next_state, STAY, Some(crash)), &mut rng), Some(Intervention::Reward(1.0)));
}

#[test]
fn errors_do_not_add_motivational_interactions() {
    // Regression: an error inverted the judgement at every pause, so a 1% error rate punished
    // about 1% of the (many) good actions and multiplied the interactions.
    let h = highway();
    let human = HumanLike { attention: 0.9, error: 0.01, fatigue: 0.00002, max_error: 0.1, ..HumanLike::default() };
    let params = MotivationalParams { human, ..Default::default() };
    let mut perfect = MotivationalInstructor::new(optimal(&h), MotivationalParams::default()).unwrap();
    let mut person = MotivationalInstructor::new(optimal(&h), params).unwrap();
    let (dodge, crash) = (transition(&h, danger(&h), LEFT), transition(&h, danger(&h), STAY));
    let mut rng = rng_from_seed(4);
    let (mut wrong, mut given) = (0, 0);
    for i in 0..30_000 {
        // One bad action in twenty, as a learner that mostly drives well.
        let t = if i % 20 == 0 { crash } else { dodge };
        let v = view(t.next_state, STAY, Some(t));
        perfect.intervene(&v, &mut rng);
        if let Some(Intervention::Reward(r)) = person.intervene(&v, &mut rng) {
            given += 1;
            wrong += usize::from(r > 0.0);
        }
    }
    assert_eq!(perfect.interactions(), 1500);
    assert!(given <= perfect.interactions(), "{given} inputs against {}", perfect.interactions());
    assert!((1250..1450).contains(&given), "attention 0.9: {given}");
    assert!(wrong > 0 && wrong < given / 20, "{wrong} wrong of {given}");
}

#[test]
fn bad_parameters_are_refused() {
    let h = highway();
    let q = optimal(&h);
    let rule = |e: InstructorError| match e {
        InstructorError::BadParameter { name, .. } => name,
        other => panic!("{other}"),
    };
    let m = |p: MotivationalParams| rule(MotivationalInstructor::new(q.clone(), p).unwrap_err());
    assert_eq!(m(MotivationalParams { punishment: 0.0, ..Default::default() }), "punishment");
    assert_eq!(m(MotivationalParams { punishment: f64::NEG_INFINITY, ..Default::default() }), "punishment");
    assert_eq!(m(MotivationalParams { praise: f64::NAN, ..Default::default() }), "praise");
    assert_eq!(m(MotivationalParams { praise_probability: 1.5, ..Default::default() }), "praise_probability");
    assert_eq!(m(MotivationalParams { epsilon: -1.0, ..Default::default() }), "epsilon");
    let human = |h: HumanLike| {
        rule(
            DirectiveInstructor::new(
                q.clone(),
                DirectiveParams { human: h, epsilon: 0.0, reaction: 0, show_negative: 0 },
            )
            .unwrap_err(),
        )
    };
    assert_eq!(human(HumanLike { attention: 0.0, ..Default::default() }), "attention");
    assert_eq!(human(HumanLike { error: 2.0, ..Default::default() }), "error");
    assert_eq!(human(HumanLike { fatigue: -0.1, ..Default::default() }), "fatigue");
    assert_eq!(human(HumanLike { max_error: f64::NAN, ..Default::default() }), "max_error");
    assert_eq!(human(HumanLike { budget: Some(0), ..Default::default() }), "budget");
    assert!(
        AssociativeInstructor::new(q.clone(), AssociativeParams { epsilon: f64::NAN, ..Default::default() }).is_err()
    );
    // A continuing MDP with gamma = 1 cannot be solved for Q*.
    assert!(matches!(OptimalQ::new(&h.tabular_mdp(), Discount::new(1.0).unwrap()), Err(InstructorError::Mdp(_))));
}

/// The agent in the left lane with a car one row ahead in that lane: left leaves the road (-6),
/// staying collides (-10, the worst), right dodges.
fn edge_danger(h: &Highway) -> usize {
    h.encode(&HighwayState { column: 1, cars: vec![Car { row: 3, lane: 0 }] }).unwrap()
}

const RIGHT: usize = 2;

#[test]
fn the_worst_action_is_the_one_with_the_lowest_q_star() {
    let h = highway();
    let q = optimal(&h);
    assert_eq!(q.worst_action(danger(&h)), STAY, "the collision");
    assert_eq!(q.worst_action(edge_danger(&h)), STAY, "the collision is worse than leaving the road");
    assert_eq!(q.best_action(edge_danger(&h)), RIGHT);
    assert!(q.is_bad(edge_danger(&h), LEFT, 1e-6) && q.q(edge_danger(&h), LEFT) > q.q(edge_danger(&h), STAY));
}

#[test]
fn a_directive_instructor_showing_negatives_directs_the_worst_action_at_its_first_k_interventions() {
    let h = highway();
    let params = DirectiveParams { show_negative: 2, ..DirectiveParams::default() };
    let mut d = DirectiveInstructor::new(optimal(&h), params).unwrap();
    let mut rng = rng_from_seed(1);
    // A good proposal is never overridden, and uses up no shown negative.
    assert_eq!(d.intervene(&view(calm(&h), STAY, None), &mut rng), None);
    assert_eq!(d.intervene(&view(danger(&h), LEFT, None), &mut rng), None);
    assert_eq!(d.negatives_shown(), 0);
    // First intervention: about to leave the road, it is made to collide (the worst), a
    // negative reward the learner then receives from the environment.
    assert_eq!(d.intervene(&view(edge_danger(&h), LEFT, None), &mut rng), Some(Intervention::Action(STAY)));
    assert_eq!(transition(&h, edge_danger(&h), STAY).reward, -10.0);
    // Second: the proposal is the worst itself; the instructor directs it (an input, no override).
    assert_eq!(d.intervene(&view(danger(&h), STAY, None), &mut rng), Some(Intervention::Action(STAY)));
    assert_eq!(d.negatives_shown(), 2);
    // Afterwards it teaches optimally.
    assert_eq!(d.intervene(&view(edge_danger(&h), LEFT, None), &mut rng), Some(Intervention::Action(RIGHT)));
    assert_eq!(d.intervene(&view(danger(&h), STAY, None), &mut rng), Some(Intervention::Action(LEFT)));
    assert_eq!(d.intervene(&view(calm(&h), LEFT, None), &mut rng), Some(Intervention::Action(STAY)));
    assert_eq!((d.negatives_shown(), d.interactions()), (2, 5), "shown negatives are interactions");
}

#[test]
fn shown_negatives_count_against_the_budget() {
    let h = highway();
    let human = HumanLike { budget: Some(2), ..HumanLike::default() };
    let params = DirectiveParams { show_negative: 5, human, ..DirectiveParams::default() };
    let mut d = DirectiveInstructor::new(optimal(&h), params).unwrap();
    let mut rng = rng_from_seed(1);
    let said: Vec<_> = (0..4).map(|_| d.intervene(&view(edge_danger(&h), LEFT, None), &mut rng)).collect();
    assert_eq!(said, [Some(Intervention::Action(STAY)), Some(Intervention::Action(STAY)), None, None]);
    assert_eq!((d.negatives_shown(), d.interactions()), (2, 2));
}

#[test]
fn bad_pairs_on_the_optimal_path_count_only_the_states_the_optimal_policy_reaches() {
    let h = highway();
    let mdp = h.tabular_mdp();
    let q = optimal(&h);
    let starts = mdp.start_states();
    let on_path = q.bad_pairs_on_optimal_path(&mdp, &starts, 1e-6);
    let everywhere: usize =
        (0..q.n_states()).map(|s| (0..q.n_actions()).filter(|&a| q.is_bad(s, a, 1e-6)).count()).sum();
    // The optimal policy never leaves the road, so the off-road states' bad pairs are not counted.
    let off_road = h.encode(&HighwayState { column: 0, cars: vec![Car { row: 0, lane: 0 }] }).unwrap();
    assert!((0..q.n_actions()).any(|a| q.is_bad(off_road, a, 1e-6)));
    assert!(on_path > 0 && on_path < everywhere, "{on_path} of {everywhere}");
    // No start, nothing reached.
    assert_eq!(q.bad_pairs_on_optimal_path(&mdp, &[], 1e-6), 0);
}

/// A learner that proposes `left` everywhere and records every step the loop hands it.
struct AlwaysLeft {
    n_states: usize,
    steps: Vec<help_mdp::InstructedStep>,
}

impl help_mdp::InstructedLearner for AlwaysLeft {
    fn propose(&mut self, _state: usize, _rng: &mut Rng) -> usize {
        LEFT
    }
    fn learn(&mut self, step: &help_mdp::InstructedStep) {
        self.steps.push(*step);
    }
    fn link(&mut self, _state: usize, _cluster: ClusterId, _named: bool) {}
    fn greedy_policy(&self) -> help_mdp::Policy {
        help_mdp::Policy::new(vec![LEFT; self.n_states])
    }
}

#[test]
fn a_watcher_lets_the_noticed_mistake_happen_and_stops_the_world_after_its_reaction() {
    let h = highway();
    let params = DirectiveParams { reaction: 2, ..Default::default() };
    let mut d = DirectiveInstructor::new(optimal(&h), params).unwrap();
    let mut rng = rng_from_seed(1);
    // Noticed: the bad action goes ahead, and the world stops two pauses later.
    assert_eq!(d.intervene(&view(danger(&h), STAY, None), &mut rng), None);
    assert_eq!(d.intervene(&view(danger(&h), STAY, None), &mut rng), None, "still reacting");
    assert_eq!(d.intervene(&view(danger(&h), STAY, None), &mut rng), Some(Intervention::Action(LEFT)));
    // A late click on a good proposal lets it stand: an input, not an override.
    assert_eq!(d.intervene(&view(calm(&h), LEFT, None), &mut rng), None);
    assert_eq!(d.intervene(&view(calm(&h), LEFT, None), &mut rng), None);
    assert_eq!(d.intervene(&view(calm(&h), STAY, None), &mut rng), Some(Intervention::Action(STAY)));
    // An episode's end cancels a pending click; asked, it answers at once.
    assert_eq!(d.intervene(&view(danger(&h), STAY, None), &mut rng), None);
    d.end_episode();
    assert_eq!(d.intervene(&view(calm(&h), STAY, None), &mut rng), None, "nothing pending, nothing to notice");
    let question = Question { kind: help_mdp::InterventionKind::Action, state: danger(&h), action: STAY };
    assert_eq!(d.answer(&question, &view(danger(&h), STAY, None), &mut rng), Some(Intervention::Action(LEFT)));
    assert_eq!(d.interactions(), 3);
}

#[test]
fn the_watched_learner_meets_bad_actions_and_learns_the_environments_reward_for_the_instructed_one() {
    let h = highway();
    let mdp = h.tabular_mdp();
    let gamma = Discount::new(0.9).unwrap();
    let evaluator = help_mdp::Evaluator::new(mdp.clone(), gamma, help_mdp::EvaluationSet::StartStates, 1e-6).unwrap();
    let q = optimal(&h);
    let run = |params: DirectiveParams| {
        let mut learner = AlwaysLeft { n_states: h.n_states(), steps: Vec::new() };
        let mut d = DirectiveInstructor::new(q.clone(), params).unwrap();
        let mut config = help_mdp::instruction::InstructionConfig::new(3_000);
        config.horizon = 100;
        let outcome =
            help_mdp::instruction::run(&h, &mut learner, &mut d, &evaluator, &config, &mut rng_from_seed(4)).unwrap();
        (learner.steps, outcome)
    };
    let watcher = DirectiveParams {
        reaction: 1,
        human: HumanLike { attention: 0.5, ..HumanLike::default() },
        ..Default::default()
    };
    let (steps, outcome) = run(watcher);
    let bad_proposals = steps.iter().filter(|s| q.is_bad(s.transition.state, s.proposed_action, 1e-6)).count();
    let bad_taken = steps.iter().filter(|s| q.is_bad(s.transition.state, s.transition.action, 1e-6)).count();
    assert!(outcome.interactions.actions > 0 && outcome.overrides > 0);
    assert!(
        2 * outcome.instructor_pauses < bad_proposals,
        "the watcher stopped the world {} times at {bad_proposals} bad proposals",
        outcome.instructor_pauses
    );
    assert!(bad_taken > bad_proposals / 3, "the learner takes bad actions: {bad_taken} of {bad_proposals}");
    for s in steps.iter().filter(|s| s.overridden) {
        let t = s.transition;
        let outcomes = h.outcomes(t.state, t.action).unwrap();
        let (_, _, reward) = outcomes.iter().find(|o| o.1 == t.next_state).copied().unwrap();
        assert_eq!(s.human_reward, None);
        assert_eq!(t.reward, reward, "the environment's reward for the instructed action {}", t.action);
    }
    // The every-step overrule stops the world before every bad proposal: none is taken.
    let (steps, outcome) = run(DirectiveParams::default());
    assert!(steps.iter().all(|s| !q.is_bad(s.transition.state, s.transition.action, 1e-6)));
    assert_eq!(
        outcome.overrides,
        steps.iter().filter(|s| q.is_bad(s.transition.state, s.proposed_action, 1e-6)).count()
    );
}

/// Runs `instructor` over `pauses` of calm and dangerous states with STAY proposed, after a
/// step that crashed or dodged.
fn interventions(
    instructor: &mut dyn Instructor,
    h: &Highway,
    pauses: usize,
    rng: &mut Rng,
) -> Vec<Option<Intervention>> {
    (0..pauses)
        .map(|i| {
            let state = if i % 3 == 0 { calm(h) } else { danger(h) };
            let previous = transition(h, danger(h), if i % 2 == 0 { STAY } else { LEFT });
            instructor.intervene(&view(state, STAY, Some(previous)), rng)
        })
        .collect()
}

#[test]
fn a_resumed_instructor_carries_on_exactly_where_the_first_left_off() {
    let h = highway();
    let human =
        HumanLike { fatigue: 0.02, max_error: 0.9, budget: Some(40), timing: Timing::Late, ..HumanLike::default() };
    let kinds: Vec<Box<dyn Fn() -> Box<dyn SimulatedInstructor>>> = vec![
        Box::new(|| {
            let params = MotivationalParams { human, praise_probability: 0.5, ..Default::default() };
            Box::new(MotivationalInstructor::new(optimal(&highway()), params).unwrap())
        }),
        Box::new(|| {
            let human = HumanLike { timing: Timing::OnTime, ..human };
            let params = DirectiveParams { human, show_negative: 3, reaction: 2, ..Default::default() };
            Box::new(DirectiveInstructor::new(optimal(&highway()), params).unwrap())
        }),
        Box::new(|| {
            let human = HumanLike { timing: Timing::OnTime, ..human };
            Box::new(
                AssociativeInstructor::new(optimal(&highway()), AssociativeParams { human, ..Default::default() })
                    .unwrap(),
            )
        }),
    ];
    for (kind, make) in kinds.iter().enumerate() {
        let mut first = make();
        let mut rng = rng_from_seed(7);
        let _ = interventions(first.as_mut(), &h, 25, &mut rng);
        let memory = first.memory();
        assert!(memory.given > 0, "kind {kind}: the first half gave nothing, so it tests nothing");
        let mut resumed = make();
        resumed.resume(memory).unwrap();
        let mut fresh = make();
        let (mut r1, mut r2, mut r3) = (rng.clone(), rng.clone(), rng);
        let expected = interventions(first.as_mut(), &h, 40, &mut r1);
        assert_eq!(interventions(resumed.as_mut(), &h, 40, &mut r2), expected, "kind {kind}");
        assert_eq!(resumed.memory(), first.memory(), "kind {kind}");
        // Without the memory the same pauses go otherwise (the budget and fatigue count on).
        assert_ne!(interventions(fresh.as_mut(), &h, 40, &mut r3), expected, "kind {kind}: the memory changes nothing");
    }
}

#[test]
fn a_memory_the_instructor_cannot_have_is_refused() {
    let h = highway();
    let budget = HumanLike { budget: Some(5), ..HumanLike::default() };
    let mut d = DirectiveInstructor::new(
        optimal(&h),
        DirectiveParams { human: budget, show_negative: 1, reaction: 2, ..Default::default() },
    )
    .unwrap();
    let refused = |m: InstructorMemory, d: &mut DirectiveInstructor| d.resume(m).unwrap_err().to_string();
    assert!(refused(InstructorMemory { given: 6, ..Default::default() }, &mut d).contains("budget of 5"));
    assert!(
        refused(InstructorMemory { negatives_shown: 2, ..Default::default() }, &mut d).contains("show_negative = 1")
    );
    assert!(refused(InstructorMemory { pending: Some(3), ..Default::default() }, &mut d).contains("reaction of 2"));
    let previous = Some(transition(&h, danger(&h), STAY));
    assert!(
        refused(InstructorMemory { before_previous: previous, ..Default::default() }, &mut d).contains("another kind")
    );
    let mut a = AssociativeInstructor::new(optimal(&h), AssociativeParams::default()).unwrap();
    assert!(a.resume(InstructorMemory { pending: Some(0), ..Default::default() }).is_err());
    let mut m = MotivationalInstructor::new(optimal(&h), MotivationalParams::default()).unwrap();
    assert!(m.resume(InstructorMemory { negatives_shown: 1, ..Default::default() }).is_err());
    assert!(m.resume(InstructorMemory { given: 3, before_previous: previous, ..Default::default() }).is_ok());
    assert_eq!(m.interactions(), 3);
}
