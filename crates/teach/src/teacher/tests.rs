//! Tests of the simulated and scripted teachers on Gymnasium's 5x5 Taxi (help-domains is a
//! dev-dependency): when a trace is given, what it contains, and the noisy teacher's values
//! against a Monte-Carlo estimate.

use super::*;
use help_domains::taxi::{Taxi, TaxiAction};
use help_mdp::{rng_from_seed, value_iteration, EvaluationSet, Evaluator, Transition, ValueIterationConfig};

fn gamma_one() -> Discount {
    Discount::new(1.0).unwrap()
}

fn optimal_teacher(taxi: &Taxi) -> SimulatedTeacher {
    SimulatedTeacher::new(&taxi.tabular_mdp(), &TeacherConfig::new(gamma_one(), 1e-6, 200)).unwrap()
}

/// Runs `actions` first, then `policy`, from `start` until the episode ends (at most 200 steps).
fn episode(taxi: &Taxi, start: usize, actions: &[usize], policy: &Policy) -> Episode {
    let mut rng = rng_from_seed(0);
    let mut e = Episode::new(start);
    let mut s = start;
    for i in 0..200 {
        let a = actions.get(i).copied().unwrap_or_else(|| policy.action(s));
        let t: Transition = taxi.step(s, a, &mut rng);
        e.transitions.push(t);
        if t.terminal {
            break;
        }
        s = t.next_state;
    }
    e
}

/// A start state whose taxi is not on the passenger's stand (so pickup there is illegal).
fn start_away_from_passenger(taxi: &Taxi) -> usize {
    use help_mdp::ObjectView;
    *taxi.start_states().iter().find(|&&s| taxi.terms(s) & help_domains::taxi::ON_PASSENGER == 0).unwrap()
}

#[test]
fn an_optimal_episode_gets_no_trace() {
    let taxi = Taxi::classic();
    let mut teacher = optimal_teacher(&taxi);
    let policy = teacher.policy().clone();
    let mut rng = rng_from_seed(1);
    for &start in taxi.start_states().iter().step_by(7) {
        let e = episode(&taxi, start, &[], &policy);
        assert!(e.ended());
        assert_eq!(teacher.first_mistake(&e), None);
        assert!(teacher.review(&e, &taxi, &mut rng).is_none());
    }
    assert_eq!(teacher.traces_given(), 0);
    assert!(teacher.episodes_reviewed() > 0);
}

#[test]
fn an_equally_good_action_is_not_a_mistake() {
    // From a start where two moves are optimal, the teacher takes the lower-index one; the other is no mistake.
    let taxi = Taxi::classic();
    let teacher = optimal_teacher(&taxi);
    let mut found = false;
    for &s in taxi.start_states() {
        let own = teacher.q_value(s, teacher.policy().action(s)).unwrap();
        if let Some(other) = (0..6).find(|&a| a != teacher.policy().action(s) && teacher.q_value(s, a) == Some(own)) {
            let e = episode(&taxi, s, &[other], teacher.policy());
            assert_eq!(teacher.first_mistake(&e), None);
            found = true;
            break;
        }
    }
    assert!(found, "some taxi start state has two optimal actions");
}

#[test]
fn one_suboptimal_step_gets_an_optimal_trace_from_the_same_start() {
    let taxi = Taxi::classic();
    let mdp = taxi.tabular_mdp();
    let v_star = value_iteration(&mdp, &ValueIterationConfig::new(gamma_one())).unwrap().values;
    let mut teacher = optimal_teacher(&taxi);
    let policy = teacher.policy().clone();
    let start = start_away_from_passenger(&taxi);
    // An illegal pickup (-10) first, then optimal actions.
    let e = episode(&taxi, start, &[TaxiAction::Pickup.index()], &policy);
    assert_eq!(teacher.first_mistake(&e), Some(0));
    let mut rng = rng_from_seed(2);
    let trace = teacher.review(&e, &taxi, &mut rng).expect("a mistake earns a trace");
    assert_eq!(trace.start, start);
    assert!(trace.ended());
    assert_eq!(trace.total_reward(), v_star[start]);
    assert_eq!(teacher.policy_value(start), Some(v_star[start]));
    assert_eq!(teacher.traces_given(), 1);
    // Every step is a transition the true dynamics can produce, and the steps chain.
    trace.check_chain().unwrap();
    let evaluator = Evaluator::new(mdp, gamma_one(), EvaluationSet::StartStates, 1e-6).unwrap();
    for t in &trace.transitions {
        evaluator.check_transition(t).unwrap();
    }
}

#[test]
fn a_late_mistake_is_found_and_the_trace_still_starts_at_s0() {
    let taxi = Taxi::classic();
    let mut teacher = optimal_teacher(&taxi);
    let policy = teacher.policy().clone();
    let start = start_away_from_passenger(&taxi);
    // Two optimal steps, then a dropoff without the passenger (-10).
    let mut rng = rng_from_seed(0);
    let first = policy.action(start);
    let s1 = taxi.step(start, first, &mut rng).next_state;
    let second = policy.action(s1);
    let e = episode(&taxi, start, &[first, second, TaxiAction::Dropoff.index()], &policy);
    assert_eq!(teacher.first_mistake(&e), Some(2));
    let trace = teacher.review(&e, &taxi, &mut rng).unwrap();
    assert_eq!(trace.start, start);
}

#[test]
fn the_horizon_cuts_the_trace() {
    let taxi = Taxi::classic();
    let mut teacher = SimulatedTeacher::new(&taxi.tabular_mdp(), &TeacherConfig::new(gamma_one(), 0.0, 3)).unwrap();
    let start = start_away_from_passenger(&taxi);
    let e = episode(&taxi, start, &[TaxiAction::Pickup.index()], &teacher.policy().clone());
    let trace = teacher.review(&e, &taxi, &mut rng_from_seed(0)).unwrap();
    assert_eq!(trace.len(), 3);
    assert!(!trace.ended());
}

#[test]
fn a_fixed_teacher_judges_by_its_own_q_values() {
    let taxi = Taxi::classic();
    let mdp = taxi.tabular_mdp();
    let optimal = optimal_teacher(&taxi);
    // The optimal policy, except that it tries an illegal dropoff first in one start state:
    // suboptimal, yet an episode following it is no mistake by its own values.
    let start = start_away_from_passenger(&taxi);
    let mut actions = optimal.policy().actions().to_vec();
    actions[start] = TaxiAction::Dropoff.index();
    // Dropoff changes nothing there, so this policy loops forever from `start`: use gamma < 1.
    let config = TeacherConfig::new(Discount::new(0.9).unwrap(), 1e-6, 50);
    let mut fixed = SimulatedTeacher::with_policy(&mdp, Policy::new(actions.clone()), &config).unwrap();
    let e = episode(&taxi, start, &[actions[start]; 3], &Policy::new(actions));
    assert_eq!(fixed.first_mistake(&e), None);
    assert!(fixed.review(&e, &taxi, &mut rng_from_seed(0)).is_none());
    assert!(fixed.values()[start] < optimal.values()[start]);
    // By the optimal teacher's values the same episode is a mistake.
    assert_eq!(optimal.first_mistake(&e), Some(0));
}

#[test]
fn a_teacher_with_wrong_actions_differs_from_pi_star_in_about_that_fraction_of_states_and_is_worse() {
    let taxi = Taxi::classic();
    let mdp = taxi.tabular_mdp();
    let config = TeacherConfig::new(Discount::new(0.95).unwrap(), 1e-6, 50);
    let optimal = SimulatedTeacher::new(&mdp, &config).unwrap();
    let flawed = SimulatedTeacher::with_wrong_actions(&mdp, &config, 0.3, &mut rng_from_seed(4)).unwrap();
    let changed = (0..mdp.n_states()).filter(|&s| flawed.policy().action(s) != optimal.policy().action(s)).count();
    // 500 states, each drawn with probability 0.3 (about 150); in Taxi most wrong actions are
    // undone by pi* at the next step (a loop that never ends the episode), so most are refused
    // and about one in eight is kept.
    assert!((5..=60).contains(&changed), "{changed} states changed");
    // Every start still ends the episode: the flaw costs value, never the task.
    let improper = help_mdp::improper_states(&mdp, &|s, a| flawed.policy().action(s) == a);
    assert!(taxi.start_states().iter().all(|&s| !improper[s]));
    let starts = taxi.start_states();
    let mean = |t: &SimulatedTeacher| starts.iter().map(|&s| t.values()[s]).sum::<f64>() / starts.len() as f64;
    assert!(mean(&flawed) < mean(&optimal) - 0.01, "{} against {}", mean(&flawed), mean(&optimal));
    // The same draw gives the same teacher; fraction 0 is the optimal teacher; out of range is an error.
    let again = SimulatedTeacher::with_wrong_actions(&mdp, &config, 0.3, &mut rng_from_seed(4)).unwrap();
    assert_eq!(again.policy(), flawed.policy());
    let none = SimulatedTeacher::with_wrong_actions(&mdp, &config, 0.0, &mut rng_from_seed(4)).unwrap();
    assert_eq!(none.policy(), optimal.policy());
    assert!(matches!(
        SimulatedTeacher::with_wrong_actions(&mdp, &config, 1.5, &mut rng_from_seed(4)),
        Err(TeacherError::BadWrongFraction(_))
    ));
}

#[test]
fn the_noisy_teachers_value_is_below_the_optimal_one_and_matches_monte_carlo() {
    let taxi = Taxi::classic();
    let mdp = taxi.tabular_mdp();
    let optimal = optimal_teacher(&taxi);
    let config = TeacherConfig::new(gamma_one(), 1e-6, 100_000).with_noise(0.2);
    let noisy = SimulatedTeacher::new(&mdp, &config).unwrap();
    assert_eq!(noisy.policy(), optimal.policy());
    for &s in taxi.start_states() {
        assert!(noisy.values()[s] < optimal.values()[s] - 0.1, "state {s}");
    }
    let mut rng = rng_from_seed(3);
    for &start in &taxi.start_states()[..3] {
        let n = 4000;
        let returns: Vec<f64> = (0..n)
            .map(|_| {
                let trace = noisy.demonstrate(start, &taxi, &mut rng);
                assert!(trace.ended());
                trace.total_reward()
            })
            .collect();
        let mean = returns.iter().sum::<f64>() / n as f64;
        let var = returns.iter().map(|r| (r - mean).powi(2)).sum::<f64>() / (n - 1) as f64;
        let standard_error = (var / n as f64).sqrt();
        let exact = noisy.policy_value(start).unwrap();
        assert!(
            (mean - exact).abs() < 4.0 * standard_error,
            "state {start}: MC {mean} +- {standard_error}, exact {exact}"
        );
    }
}

#[test]
fn a_noisy_teacher_uses_the_mixed_q_values() {
    let taxi = Taxi::classic();
    let config = TeacherConfig::new(gamma_one(), 1e-6, 200).with_noise(0.3);
    let noisy = SimulatedTeacher::new(&taxi.tabular_mdp(), &config).unwrap();
    let s = taxi.start_states()[0];
    let n_actions = 6;
    // V = 0.7 Q(s, pi(s)) + 0.3 mean_a Q(s, a).
    let mean: f64 = (0..n_actions).map(|a| noisy.q_value(s, a).unwrap()).sum::<f64>() / n_actions as f64;
    let expected = 0.7 * noisy.q_value(s, noisy.policy().action(s)).unwrap() + 0.3 * mean;
    assert!((noisy.values()[s] - expected).abs() < 1e-8);
    assert_eq!(noisy.q_value(500, 0), None);
    assert_eq!(noisy.q_value(0, 6), None);
}

#[test]
fn bad_parameters_are_errors() {
    let mdp = Taxi::classic().tabular_mdp();
    let base = TeacherConfig::new(gamma_one(), 1e-6, 100);
    for p in [-0.1, 1.5, f64::NAN] {
        assert!(matches!(SimulatedTeacher::new(&mdp, &base.with_noise(p)), Err(TeacherError::BadNoise(_))));
    }
    assert!(matches!(
        SimulatedTeacher::new(&mdp, &TeacherConfig { epsilon: -1.0, ..base }),
        Err(TeacherError::BadEpsilon(_))
    ));
    assert!(matches!(
        SimulatedTeacher::new(&mdp, &TeacherConfig { epsilon: f64::INFINITY, ..base }),
        Err(TeacherError::BadEpsilon(_))
    ));
    assert_eq!(
        SimulatedTeacher::new(&mdp, &TeacherConfig { horizon: 0, ..base }).unwrap_err(),
        TeacherError::ZeroHorizon
    );
    assert!(matches!(
        SimulatedTeacher::with_policy(&mdp, Policy::new(vec![0; 3]), &base),
        Err(TeacherError::PolicySize { got: 3, expected: 500 })
    ));
    assert!(matches!(
        SimulatedTeacher::with_policy(&mdp, Policy::new(vec![9; 500]), &base),
        Err(TeacherError::PolicyAction { state: 0, action: 9, n_actions: 6 })
    ));
    let message = TeacherError::BadNoise(1.5).to_string();
    assert!(message.contains("[0, 1]"), "{message}");
    assert!(PolicyTeacher::new(Policy::new(vec![0; 500]), 0).is_err());
}

#[test]
fn a_mismatched_environment_gets_no_trace() {
    let taxi = Taxi::classic();
    let large = Taxi::large();
    let mut teacher = optimal_teacher(&taxi);
    let start = large.start_states()[0];
    let e = Episode { start, transitions: vec![large.step(start, 4, &mut rng_from_seed(0))] };
    assert!(teacher.review(&e, &large, &mut rng_from_seed(0)).is_none());
}

#[test]
fn the_policy_teacher_follows_its_rule_and_budget() {
    let taxi = Taxi::classic();
    let policy = optimal_teacher(&taxi).policy().clone();
    let start = start_away_from_passenger(&taxi);
    let ended = episode(&taxi, start, &[], &policy);
    let cut = Episode { start, transitions: ended.transitions[..1].to_vec() };
    let mut rng = rng_from_seed(0);

    let mut always = PolicyTeacher::new(policy.clone(), 100).unwrap().with_max_traces(2);
    let trace = always.review(&ended, &taxi, &mut rng).unwrap();
    assert_eq!(trace.transitions, ended.transitions);
    assert!(always.review(&ended, &taxi, &mut rng).is_some());
    assert!(always.review(&ended, &taxi, &mut rng).is_none(), "budget of 2 spent");
    assert_eq!(always.traces_given(), 2);
    assert_eq!(always.policy_value(start), None);

    let mut unless = PolicyTeacher::new(policy, 100).unwrap().with_rule(TraceRule::UnlessEnded);
    assert!(unless.review(&ended, &taxi, &mut rng).is_none());
    assert!(unless.review(&cut, &taxi, &mut rng).is_some());

    let mut wrong_size = PolicyTeacher::new(Policy::new(vec![0; 3]), 10).unwrap();
    assert!(wrong_size.review(&ended, &taxi, &mut rng).is_none());
}

/// The robot's protocol (thesis 3.4.2): a trace after every episode, even a perfect one, until two
/// episodes in a row have ended on their own; never again after that.
#[test]
fn until_two_successes_gives_a_trace_after_every_episode_then_stops() {
    let taxi = Taxi::classic();
    let config = TeacherConfig::new(gamma_one(), 1e-6, 200).with_traces(TraceWhen::UntilTwoSuccesses);
    let mut teacher = SimulatedTeacher::new(&taxi.tabular_mdp(), &config).unwrap();
    let start = start_away_from_passenger(&taxi);
    let policy = teacher.policy().clone();
    let perfect = episode(&taxi, start, &[], &policy);
    let mut cut = perfect.clone();
    cut.transitions.truncate(2);
    assert!(perfect.ended() && !cut.ended());
    let mut rng = rng_from_seed(1);
    let given: Vec<bool> = [&cut, &perfect, &cut, &perfect, &perfect, &cut, &perfect]
        .iter()
        .map(|e| teacher.review(e, &taxi, &mut rng).is_some())
        .collect();
    assert_eq!(given, [true, true, true, true, false, false, false]);
    let mut on_mistake = optimal_teacher(&taxi);
    assert!(on_mistake.review(&perfect, &taxi, &mut rng).is_none(), "the default judges the episode instead");
}

/// The agent asks from `start` with `policy`; whether it may choose, and what it can predict.
fn ask(
    teacher: &mut SimulatedTeacher,
    taxi: &Taxi,
    start: usize,
    policy: &Policy,
    choose: bool,
    can_predict: &dyn Fn(usize, usize) -> bool,
) -> Option<Trace> {
    let starts = taxi.start_states();
    let question = TraceRequest { start, policy, may_choose_start: choose, starts, can_predict };
    teacher.answer(&question, taxi, &mut rng_from_seed(3))
}

#[test]
fn a_question_is_declined_when_the_agents_plan_is_as_good_and_answered_from_its_start_otherwise() {
    let taxi = Taxi::classic();
    let mut teacher = optimal_teacher(&taxi);
    let optimal = teacher.policy().clone();
    let start = start_away_from_passenger(&taxi);
    let knows_nothing = |_: usize, _: usize| false;
    assert!(ask(&mut teacher, &taxi, start, &optimal, false, &knows_nothing).is_none(), "nothing to teach");
    // A policy that only ever picks up where no passenger is: a mistake on its first step.
    let stuck = Policy::new(vec![TaxiAction::Pickup as usize; taxi.n_states()]);
    let trace = ask(&mut teacher, &taxi, start, &stuck, false, &knows_nothing).unwrap();
    assert_eq!(trace.start, start);
    assert!(trace.ended());
    assert_eq!(teacher.questions_answered(), 2);
    assert_eq!(teacher.traces_given(), 1);
}

#[test]
fn the_most_informative_start_is_where_the_trace_shows_the_most_the_predicate_calls_unknown() {
    let taxi = Taxi::classic();
    let teacher = optimal_teacher(&taxi);
    let asked = start_away_from_passenger(&taxi);
    // The learner can predict everything but the dropoff: every optimal trace ends with one,
    // so no start shows more than one unknown pair, and the agent's start is kept.
    let all_but_dropoff = |_: usize, a: usize| a != TaxiAction::Dropoff as usize;
    assert_eq!(teacher.most_informative_start(taxi.start_states(), asked, &all_but_dropoff), asked);
    // It cannot predict anything west: the chosen start's trace goes west most often.
    let no_west = |_: usize, a: usize| a != TaxiAction::West as usize;
    let chosen = teacher.most_informative_start(taxi.start_states(), asked, &no_west);
    let wests = |start: usize| {
        let plan = teacher.plan(teacher.policy(), start);
        let mut pairs: Vec<usize> =
            plan.transitions.iter().filter(|t| t.action == TaxiAction::West as usize).map(|t| t.state).collect();
        pairs.sort_unstable();
        pairs.dedup();
        pairs.len()
    };
    assert!(taxi.start_states().iter().all(|&s| wests(s) <= wests(chosen)), "no start shows more");
    let fewest = *taxi.start_states().iter().min_by_key(|&&s| wests(s)).unwrap();
    assert!(wests(chosen) > wests(fewest));
    assert_eq!(teacher.most_informative_start(taxi.start_states(), fewest, &no_west), chosen);
}

/// Choosing the start, the simulated teacher judges by what it has seen (the episodes it
/// reviewed, its own traces), as a person would, never by the learner's `can_predict`.
#[test]
fn a_teacher_that_chooses_starts_judges_by_what_it_has_seen_not_by_the_learner() {
    let taxi = Taxi::classic();
    let stuck = Policy::new(vec![TaxiAction::Pickup as usize; taxi.n_states()]);
    let asked = start_away_from_passenger(&taxi);
    let knows_all = |_: usize, _: usize| true;
    let knows_nothing = |_: usize, _: usize| false;
    let (mut a, mut b) = (optimal_teacher(&taxi), optimal_teacher(&taxi));
    let first = ask(&mut a, &taxi, asked, &stuck, true, &knows_all).unwrap();
    assert_eq!(
        ask(&mut b, &taxi, asked, &stuck, true, &knows_nothing).unwrap().start,
        first.start,
        "the learner is not read"
    );
    // Nothing seen yet: the start whose trace shows the most pairs.
    let distinct = |t: &Trace| {
        let mut pairs: Vec<(usize, usize)> = t.transitions.iter().map(|t| (t.state, t.action)).collect();
        pairs.sort_unstable();
        pairs.dedup();
        pairs.len()
    };
    let longest = taxi.start_states().iter().map(|&s| distinct(&a.plan(a.policy(), s))).max().unwrap();
    assert_eq!(distinct(&a.plan(a.policy(), first.start)), longest);
    assert!(first.transitions.iter().all(|t| a.has_seen(t.state, t.action)), "its own trace is remembered");
    // Next time a start that shows something it has not shown yet.
    let second = ask(&mut a, &taxi, asked, &stuck, true, &knows_all).unwrap();
    assert_ne!(second.start, first.start);
    let new_pairs = |t: &Trace, seen: &dyn Fn(usize, usize) -> bool| {
        t.transitions.iter().filter(|t| !seen(t.state, t.action)).count()
    };
    let fresh = optimal_teacher(&taxi);
    let seen_after_first = |s: usize, act: usize| first.transitions.iter().any(|t| (t.state, t.action) == (s, act));
    assert!(new_pairs(&fresh.plan(fresh.policy(), second.start), &seen_after_first) > 0);
    // An episode it reviews counts as seen too.
    let mut watcher = optimal_teacher(&taxi);
    let _ = watcher.review(&first, &taxi, &mut rng_from_seed(1));
    assert!(first.transitions.iter().all(|t| watcher.has_seen(t.state, t.action)));
    // So does one it is only shown (the agent's own episode between questions), at no cost.
    let mut shown = optimal_teacher(&taxi);
    shown.watch(&first);
    assert!(first.transitions.iter().all(|t| shown.has_seen(t.state, t.action)));
    assert_eq!(shown.episodes_reviewed(), 0);
    // Having seen the longest start's pairs, it chooses another.
    assert_ne!(ask(&mut shown, &taxi, asked, &stuck, true, &knows_all).unwrap().start, first.start);
}

#[test]
fn a_resumed_teacher_carries_on_exactly_where_the_first_left_off() {
    let taxi = Taxi::classic();
    let config = TeacherConfig::new(gamma_one(), 1e-6, 200).with_traces(TraceWhen::UntilTwoSuccesses);
    let mut first = SimulatedTeacher::new(&taxi.tabular_mdp(), &config).unwrap();
    let start = start_away_from_passenger(&taxi);
    let policy = first.policy().clone();
    let perfect = episode(&taxi, start, &[], &policy);
    let mut rng = rng_from_seed(1);
    assert!(first.review(&perfect, &taxi, &mut rng).is_some());
    let memory = first.memory();
    assert_eq!((memory.episodes_reviewed, memory.traces_given, memory.successes_in_a_row), (1, 1, 1));
    let mut resumed = SimulatedTeacher::new(&taxi.tabular_mdp(), &config).unwrap();
    resumed.resume(memory.clone()).unwrap();
    assert_eq!(resumed.memory(), memory);
    let (a, b) = (perfect.transitions[0].state, perfect.transitions[0].action);
    assert!(resumed.has_seen(a, b));
    // One more success is the second in a row: the first teacher and the resumed one stop
    // giving traces, a fresh one does not.
    let mut fresh = SimulatedTeacher::new(&taxi.tabular_mdp(), &config).unwrap();
    assert!(first.review(&perfect, &taxi, &mut rng.clone()).is_none());
    assert!(resumed.review(&perfect, &taxi, &mut rng.clone()).is_none());
    assert!(fresh.review(&perfect, &taxi, &mut rng).is_some());
    assert_eq!(resumed.memory(), first.memory());
}

#[test]
fn a_memory_the_teacher_cannot_have_is_refused() {
    let taxi = Taxi::classic();
    let mut teacher = optimal_teacher(&taxi);
    let pairs = taxi.n_states() * taxi.n_actions();
    let refused = |m: TeacherMemory, t: &mut SimulatedTeacher| t.resume(m).unwrap_err().to_string();
    let short = TeacherMemory { seen: vec![false; 3], ..Default::default() };
    assert!(refused(short, &mut teacher).contains("3 seen flags for an MDP of 500 states x 6 actions (3000 pairs)"));
    let streak =
        TeacherMemory { successes_in_a_row: 2, episodes_reviewed: 1, seen: vec![false; pairs], ..Default::default() };
    assert!(refused(streak, &mut teacher).contains("2 successes in a row out of 1 episodes"));
    let traces = TeacherMemory {
        traces_given: 4,
        episodes_reviewed: 2,
        questions_answered: 1,
        seen: vec![false; pairs],
        ..Default::default()
    };
    assert!(refused(traces, &mut teacher).contains("4 traces given"));
    assert_eq!(
        teacher.memory(),
        TeacherMemory { seen: vec![false; pairs], ..Default::default() },
        "a refusal changes nothing"
    );
}
