//! The apprenticeship-learning protocol: Algorithm 1 of the thesis (section 3.2.1).
//!
//! For each new start state the agent acts for at most `horizon` steps; then the teacher may
//! give a trace from the same start, which the agent learns from. Only the agent's own steps
//! count towards `steps_to_optimal`; a trace is valid (Definition 1) when the teacher's value
//! from `s0` beats, by more than epsilon, the value of the policy the agent held when the
//! episode began. Autonomous learning is the same loop with [`crate::NoTeacher`].
//!
//! The rules and the counting live in one place, the state machine [`Protocol`] (one event in,
//! its phase out); [`run`] drives it with a [`Teacher`], and the studio's human session drives the
//! same machine with a person's inputs, so a person goes through exactly the code a simulated
//! teacher goes through.

mod machine;
mod suggest;

pub use machine::{Judge, Judgement, Phase, PolicyMemo, Protocol, World};
pub use suggest::{suggest_start, unknown_pairs_on_plan, StartSuggestion};

use crate::{Agent, Environment, Evaluator, MdpError, Rng, Teacher};

/// The protocol's limits.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ProtocolConfig {
    /// H: the most steps an episode may take.
    pub horizon: usize,
    /// The agent's step budget: the run stops when it is spent (mid-episode if need be).
    pub max_agent_steps: usize,
    /// The most episodes to run.
    pub max_episodes: usize,
}

impl ProtocolConfig {
    pub(crate) fn check(&self) -> Result<(), MdpError> {
        for (name, value) in
            [("horizon", self.horizon), ("max_agent_steps", self.max_agent_steps), ("max_episodes", self.max_episodes)]
        {
            if value == 0 {
                return Err(MdpError::BadParameter { name, value: "0".into(), expected: "at least 1" });
            }
        }
        Ok(())
    }
}

/// What happened in one episode, and where the agent stood after it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EpisodeRecord {
    /// Episode number, from 1.
    pub episode: usize,
    /// The agent's own steps so far, this episode included.
    pub agent_steps: usize,
    /// Traces received so far, this episode's included.
    pub traces: usize,
    /// Valid traces received so far.
    pub valid_traces: usize,
    /// The episode's start state.
    pub start: usize,
    /// Steps in this episode.
    pub length: usize,
    /// The episode's undiscounted return.
    pub total_reward: f64,
    /// Whether the episode ended in a terminal state (not cut by the horizon or the budget).
    pub ended: bool,
    /// Whether a trace followed this episode.
    pub trace_given: bool,
    /// Whether that trace was valid.
    pub trace_valid: bool,
    /// Fraction of the evaluation set where the greedy policy is now epsilon-optimal.
    pub fraction_optimal: f64,
    /// Whether the greedy policy is now optimal on the whole evaluation set.
    pub optimal: bool,
    /// Human effort so far ([`HumanEffort::total`]).
    pub human_effort: usize,
}

/// Who takes the initiative for a trace.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Initiative {
    /// The thesis's protocol: the teacher reviews every episode and decides when to give a trace
    /// from its start.
    #[default]
    Teacher,
    /// The agent asks for a trace before an episode from whose start it cannot act with
    /// confidence ([`crate::Agent::confident_from`]); the teacher gives one from that start or
    /// declines. No episode is reviewed.
    Agent,
    /// As [`Initiative::Agent`], but the teacher may give its trace from a start of its own
    /// choice (any state of the evaluation set).
    AgentTeacherChoosesStart,
}

/// The human inputs of a run, each counting one (DESIGN section 5): traces, episodes the
/// teacher reviewed, questions the agent asked (answered or declined).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct HumanEffort {
    /// Traces given.
    pub traces: usize,
    /// Steps of those traces (reported, not part of the total: a trace counts one).
    pub trace_steps: usize,
    /// Episodes the teacher reviewed.
    pub episodes_reviewed: usize,
    /// Questions the agent asked.
    pub questions: usize,
    /// Questions the teacher declined.
    pub questions_declined: usize,
}

impl HumanEffort {
    /// Every human input counted once: traces + episodes reviewed + questions.
    pub fn total(&self) -> usize {
        self.traces + self.episodes_reviewed + self.questions
    }
}

/// The result of a whole run.
#[derive(Debug, Clone, PartialEq)]
pub struct ProtocolOutcome {
    /// The agent's own steps.
    pub agent_steps: usize,
    /// Steps in the teacher's traces (not counted as the agent's).
    pub teacher_steps: usize,
    /// Episodes run.
    pub episodes: usize,
    /// Traces given.
    pub traces: usize,
    /// Traces that were valid by Definition 1.
    pub valid_traces: usize,
    /// The agent steps after which the greedy policy was optimal and stayed so to the end of the
    /// run; `None` if it was not optimal at the end.
    pub steps_to_optimal: Option<usize>,
    /// Traces received by that point.
    pub traces_to_optimal: Option<usize>,
    /// Episodes run by that point.
    pub episodes_to_optimal: Option<usize>,
    /// The agent steps after which the greedy policy was optimal on the probe states (see
    /// [`run_with_probes`]) and stayed so; `None` without probes or if not optimal there at the end.
    pub steps_to_optimal_on_probes: Option<usize>,
    /// Whether the greedy policy was optimal before any step (then steps_to_optimal is 0).
    pub optimal_at_start: bool,
    /// Fraction of the evaluation set where the greedy policy was epsilon-optimal before any step.
    pub initial_fraction_optimal: f64,
    /// One record per episode.
    pub records: Vec<EpisodeRecord>,
    /// The human inputs of the run.
    pub effort: HumanEffort,
    /// Human effort ([`HumanEffort::total`]) by the time the policy was optimal and stayed so.
    pub human_effort_to_optimal: Option<usize>,
}

/// Runs Algorithm 1 until the step budget or the episode limit is reached.
///
/// The evaluator judges the agent's greedy policy after every episode (and once before the
/// first) and checks that every trace step is a transition the true dynamics can produce.
pub fn run(
    env: &dyn Environment,
    agent: &mut dyn Agent,
    teacher: &mut dyn Teacher,
    evaluator: &Evaluator,
    config: &ProtocolConfig,
    rng: &mut Rng,
) -> Result<ProtocolOutcome, MdpError> {
    run_with_probes(env, agent, teacher, evaluator, config, &[], rng)
}

/// [`run`], also judging the greedy policy on `probes` alone after every episode (the same
/// values, no extra evaluation): published Taxi results (Diuk 2008) counted steps until the
/// policy was optimal on a few probe states, a weaker criterion than the evaluator's set, and
/// [`ProtocolOutcome::steps_to_optimal_on_probes`] is that count. Without probes it is `None`.
///
/// A thin driver over [`Protocol`]: the agent plays each episode, the teacher reviews it.
pub fn run_with_probes(
    env: &dyn Environment,
    agent: &mut dyn Agent,
    teacher: &mut dyn Teacher,
    evaluator: &Evaluator,
    config: &ProtocolConfig,
    probes: &[usize],
    rng: &mut Rng,
) -> Result<ProtocolOutcome, MdpError> {
    run_with_initiative(env, agent, teacher, evaluator, config, Initiative::Teacher, probes, rng)
}

/// [`run_with_probes`] with the initiative `initiative` says: the thesis's protocol
/// ([`Initiative::Teacher`]) or the agent's questions ([`Initiative::Agent`],
/// [`Initiative::AgentTeacherChoosesStart`]), answered through [`Teacher::answer`].
#[allow(clippy::too_many_arguments)]
pub fn run_with_initiative(
    env: &dyn Environment,
    agent: &mut dyn Agent,
    teacher: &mut dyn Teacher,
    evaluator: &Evaluator,
    config: &ProtocolConfig,
    initiative: Initiative,
    probes: &[usize],
    rng: &mut Rng,
) -> Result<ProtocolOutcome, MdpError> {
    run_judged(env, agent, teacher, evaluator, config, initiative, probes, rng)
}

/// [`run_with_initiative`] with any [`Judge`] of the agent's policy in place of the exact
/// evaluator of a tabular MDP (e.g. a closed-form judge of an agent on a lock too large to
/// tabulate): the same [`Protocol`], driven the same way.
#[allow(clippy::too_many_arguments)]
pub fn run_judged<A, J>(
    env: &dyn Environment,
    agent: &mut A,
    teacher: &mut dyn Teacher,
    judge: &J,
    config: &ProtocolConfig,
    initiative: Initiative,
    probes: &[usize],
    rng: &mut Rng,
) -> Result<ProtocolOutcome, MdpError>
where
    A: Agent + ?Sized,
    J: Judge<A> + ?Sized,
{
    drive(env, agent, teacher, judge, config, initiative, probes, rng, &mut || true)
}

/// [`run`], stopped early as soon as `keep_going` returns false (asked before every episode and
/// every review): the outcome then holds what was measured so far. The Python binding stops a
/// run this way when Ctrl-C is pressed.
pub fn run_until(
    env: &dyn Environment,
    agent: &mut dyn Agent,
    teacher: &mut dyn Teacher,
    evaluator: &Evaluator,
    config: &ProtocolConfig,
    rng: &mut Rng,
    keep_going: &mut dyn FnMut() -> bool,
) -> Result<ProtocolOutcome, MdpError> {
    drive(env, agent, teacher, evaluator, config, Initiative::Teacher, &[], rng, keep_going)
}

/// The driver of [`run_judged`] and [`run_until`].
#[allow(clippy::too_many_arguments)]
fn drive<A, J>(
    env: &dyn Environment,
    agent: &mut A,
    teacher: &mut dyn Teacher,
    judge: &J,
    config: &ProtocolConfig,
    initiative: Initiative,
    probes: &[usize],
    rng: &mut Rng,
    keep_going: &mut dyn FnMut() -> bool,
) -> Result<ProtocolOutcome, MdpError>
where
    A: Agent + ?Sized,
    J: Judge<A> + ?Sized,
{
    let mut world = World { env, agent, evaluator: judge };
    let mut protocol = Protocol::new(&mut world, config, probes)?.with_initiative(initiative);
    loop {
        if protocol.phase() != Phase::Done && !keep_going() {
            return Ok(protocol.into_outcome());
        }
        match protocol.phase() {
            Phase::Acting => {
                let phase = protocol.play_episode(&mut world, rng)?;
                for episode in protocol.take_unreviewed() {
                    teacher.watch(&episode);
                }
                phase
            }
            Phase::Review => protocol.review_by(teacher, &mut world, rng)?,
            Phase::Question { .. } => protocol.ask(teacher, &mut world, rng)?,
            Phase::Done => return Ok(protocol.into_outcome()),
        };
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{
        rng_from_seed, Discount, Episode, EvaluationSet, NoTeacher, Policy, TabularEnvironment, TabularMdp,
        TabularMdpBuilder, Trace, Transition,
    };

    /// A corridor 0 - 1 - 2 - 3 with the goal reached by moving right from 3 (+10, terminal).
    /// Action 0 = right (-1), action 1 = left (-1, walls at 0).
    fn corridor() -> TabularMdp {
        let mut b = TabularMdpBuilder::new(4, 2);
        for s in 0..4 {
            if s == 3 {
                b.outcome(s, 0, 1.0, 3, 10.0, true).unwrap();
            } else {
                b.outcome(s, 0, 1.0, s + 1, -1.0, false).unwrap();
            }
            b.outcome(s, 1, 1.0, s.saturating_sub(1), -1.0, false).unwrap();
        }
        b.start(0, 1.0);
        b.build().unwrap()
    }

    /// Goes left until it has seen a trace; then copies the trace's actions state by state.
    struct Copycat {
        learned: Vec<Option<usize>>,
        observed: usize,
    }

    impl Agent for Copycat {
        fn act(&mut self, state: usize, _rng: &mut Rng) -> usize {
            self.learned[state].unwrap_or(1)
        }
        fn observe(&mut self, _t: &Transition) {
            self.observed += 1;
        }
        fn learn_from_trace(&mut self, trace: &Trace) {
            for t in &trace.transitions {
                self.learned[t.state] = Some(t.action);
            }
        }
        fn greedy_policy(&self) -> Policy {
            Policy::new(self.learned.iter().map(|a| a.unwrap_or(1)).collect())
        }
        fn can_predict(&self, state: usize, _action: usize) -> Option<bool> {
            Some(self.learned[state].is_some())
        }
        fn confident_from(&self, start: usize, _horizon: usize) -> Option<bool> {
            Some(self.learned[start].is_some())
        }
    }

    /// Gives `scripted` traces: each one runs "always right" from the start, in the environment.
    struct Scripted {
        remaining: usize,
        invent: bool,
        /// (start, length) of each episode it watched.
        watched: Vec<(usize, usize)>,
    }

    impl Teacher for Scripted {
        fn review(&mut self, episode: &Episode, env: &dyn Environment, rng: &mut Rng) -> Option<Trace> {
            self.right_from(episode.start, env, rng)
        }
        fn answer(
            &mut self,
            question: &crate::TraceRequest<'_>,
            env: &dyn Environment,
            rng: &mut Rng,
        ) -> Option<Trace> {
            // When it may choose, it starts one step from the goal (state 3).
            let start = if question.may_choose_start { 3 } else { question.start };
            self.right_from(start, env, rng)
        }
        fn watch(&mut self, episode: &Episode) {
            self.watched.push((episode.start, episode.len()));
        }
    }

    impl Scripted {
        fn right_from(&mut self, start: usize, env: &dyn Environment, rng: &mut Rng) -> Option<Trace> {
            if self.remaining == 0 {
                return None;
            }
            self.remaining -= 1;
            let mut trace = Episode::new(start);
            let mut s = start;
            loop {
                let mut t = env.step(s, 0, rng);
                if self.invent {
                    t.reward = 100.0;
                }
                trace.transitions.push(t);
                s = t.next_state;
                if t.terminal {
                    return Some(trace);
                }
            }
        }
    }

    fn evaluator() -> Evaluator {
        Evaluator::new(corridor(), Discount::new(1.0).unwrap(), EvaluationSet::StartStates, 1e-6).unwrap()
    }

    fn config() -> ProtocolConfig {
        ProtocolConfig { horizon: 5, max_agent_steps: 1000, max_episodes: 6 }
    }

    #[test]
    fn one_trace_teaches_the_copycat_and_is_counted_valid() {
        let env = TabularEnvironment::new(corridor());
        let mut agent = Copycat { learned: vec![None; 4], observed: 0 };
        let mut teacher = Scripted { remaining: 1, invent: false, watched: Vec::new() };
        let mut rng = rng_from_seed(1);
        let out = run(&env, &mut agent, &mut teacher, &evaluator(), &config(), &mut rng).unwrap();
        // Episode 1: 5 steps left (cut by the horizon), then a 4-step trace.
        // Episodes 2..6: 4 steps each to the goal.
        assert_eq!(out.episodes, 6);
        assert_eq!(out.agent_steps, 5 + 5 * 4);
        assert_eq!(out.teacher_steps, 4);
        assert_eq!(out.traces, 1);
        assert_eq!(out.valid_traces, 1);
        assert_eq!(out.steps_to_optimal, Some(5));
        assert_eq!(out.traces_to_optimal, Some(1));
        assert_eq!(out.episodes_to_optimal, Some(1));
        assert_eq!(agent.observed, out.agent_steps);
        assert!(!out.records[0].ended && out.records[1].ended);
        assert_eq!(out.records[1].total_reward, 7.0);
    }

    #[test]
    fn probe_states_are_judged_beside_the_evaluation_set() {
        let env = TabularEnvironment::new(corridor());
        // Knows the last step only: optimal from state 3, not from the start state 0.
        let knows_the_end = || Copycat { learned: vec![None, None, None, Some(0)], observed: 0 };
        let probed = |probes: &[usize]| {
            let mut teacher = Scripted { remaining: 1, invent: false, watched: Vec::new() };
            let mut rng = rng_from_seed(1);
            run_with_probes(&env, &mut knows_the_end(), &mut teacher, &evaluator(), &config(), probes, &mut rng)
        };
        let out = probed(&[3]).unwrap();
        assert_eq!((out.steps_to_optimal_on_probes, out.steps_to_optimal), (Some(0), Some(5)));
        let out = probed(&[0, 3]).unwrap();
        assert_eq!(out.steps_to_optimal_on_probes, Some(5), "the start state is a probe too");
        let plain = run(
            &env,
            &mut knows_the_end(),
            &mut Scripted { remaining: 1, invent: false, watched: Vec::new() },
            &evaluator(),
            &config(),
            &mut rng_from_seed(1),
        )
        .unwrap();
        assert_eq!(plain.steps_to_optimal_on_probes, None, "no probes, no count");
        assert_eq!(plain.records, probed(&[3]).unwrap().records, "probes change nothing else");
        assert!(probed(&[4]).is_err(), "state 4 does not exist");
    }

    #[test]
    fn a_trace_no_better_than_the_agent_is_not_valid() {
        let env = TabularEnvironment::new(corridor());
        // The agent already knows the way; the teacher insists anyway.
        let mut agent = Copycat { learned: vec![Some(0); 4], observed: 0 };
        let mut teacher = Scripted { remaining: 3, invent: false, watched: Vec::new() };
        let mut rng = rng_from_seed(1);
        let out = run(&env, &mut agent, &mut teacher, &evaluator(), &config(), &mut rng).unwrap();
        assert_eq!(out.traces, 3);
        assert_eq!(out.valid_traces, 0);
        assert!(out.optimal_at_start);
        assert_eq!(out.steps_to_optimal, Some(0));
    }

    #[test]
    fn without_a_teacher_the_copycat_never_learns() {
        let env = TabularEnvironment::new(corridor());
        let mut agent = Copycat { learned: vec![None; 4], observed: 0 };
        let mut rng = rng_from_seed(1);
        let out = run(&env, &mut agent, &mut NoTeacher, &evaluator(), &config(), &mut rng).unwrap();
        assert_eq!(out.traces, 0);
        assert_eq!(out.steps_to_optimal, None);
        assert_eq!(out.agent_steps, 6 * 5);
        assert!(out.records.iter().all(|r| r.fraction_optimal == 0.0));
    }

    #[test]
    fn the_step_budget_cuts_the_run() {
        let env = TabularEnvironment::new(corridor());
        let mut agent = Copycat { learned: vec![None; 4], observed: 0 };
        let mut rng = rng_from_seed(1);
        let cfg = ProtocolConfig { horizon: 5, max_agent_steps: 7, max_episodes: 100 };
        let out = run(&env, &mut agent, &mut NoTeacher, &evaluator(), &cfg, &mut rng).unwrap();
        assert_eq!(out.agent_steps, 7);
        assert_eq!(out.episodes, 2);
    }

    #[test]
    fn an_invented_trace_is_an_error() {
        let env = TabularEnvironment::new(corridor());
        let mut agent = Copycat { learned: vec![None; 4], observed: 0 };
        let mut teacher = Scripted { remaining: 1, invent: true, watched: Vec::new() };
        let mut rng = rng_from_seed(1);
        let err = run(&env, &mut agent, &mut teacher, &evaluator(), &config(), &mut rng).unwrap_err();
        assert!(err.to_string().contains("dynamics"), "{err}");
    }

    #[test]
    fn the_teacher_reviewing_every_episode_costs_one_per_review_and_one_per_trace() {
        let env = TabularEnvironment::new(corridor());
        let mut agent = Copycat { learned: vec![None; 4], observed: 0 };
        let mut teacher = Scripted { remaining: 1, invent: false, watched: Vec::new() };
        let out = run(&env, &mut agent, &mut teacher, &evaluator(), &config(), &mut rng_from_seed(1)).unwrap();
        assert_eq!(out.effort.episodes_reviewed, 6, "every episode reviewed");
        assert_eq!((out.effort.traces, out.effort.trace_steps, out.effort.questions), (1, 4, 0));
        assert_eq!(out.effort.total(), 7);
        assert_eq!(out.human_effort_to_optimal, Some(2), "one review and its trace");
        assert_eq!(out.records.iter().map(|r| r.human_effort).collect::<Vec<_>>(), [2, 3, 4, 5, 6, 7]);
        assert!(teacher.watched.is_empty(), "reviewed episodes are not shown again");
        let mut alone = Copycat { learned: vec![None; 4], observed: 0 };
        let out = run(&env, &mut alone, &mut NoTeacher, &evaluator(), &config(), &mut rng_from_seed(1)).unwrap();
        assert_eq!(out.effort.total(), 0, "autonomous learning costs no one anything");
    }

    #[test]
    fn the_agent_asks_before_an_episode_it_is_unsure_of_and_is_never_reviewed() {
        let env = TabularEnvironment::new(corridor());
        let mut agent = Copycat { learned: vec![None; 4], observed: 0 };
        let mut teacher = Scripted { remaining: 5, invent: false, watched: Vec::new() };
        let out = run_with_initiative(
            &env,
            &mut agent,
            &mut teacher,
            &evaluator(),
            &config(),
            Initiative::Agent,
            &[],
            &mut rng_from_seed(1),
        )
        .unwrap();
        // It asks before the first episode, learns the way from the trace, and is sure after.
        assert_eq!((out.effort.questions, out.effort.questions_declined, out.effort.traces), (1, 0, 1));
        assert_eq!(out.effort.episodes_reviewed, 0);
        assert_eq!(out.effort.total(), 2);
        assert_eq!(out.steps_to_optimal, Some(4), "the first episode already follows the trace");
        assert_eq!(out.agent_steps, 6 * 4);
        assert!(out.records[0].trace_given && out.records[0].trace_valid);
        assert!(out.records[1..].iter().all(|r| !r.trace_given));
        assert_eq!(out.human_effort_to_optimal, Some(2));
        // Every episode it played on its own was shown to the teacher, in order, at no cost.
        let played: Vec<(usize, usize)> = out.records.iter().map(|r| (r.start, r.length)).collect();
        assert_eq!(teacher.watched, played);
    }

    #[test]
    fn a_declined_question_still_costs_one_and_the_agent_asks_again() {
        let env = TabularEnvironment::new(corridor());
        let mut agent = Copycat { learned: vec![None; 4], observed: 0 };
        let mut teacher = Scripted { remaining: 0, invent: false, watched: Vec::new() };
        let cfg = ProtocolConfig { horizon: 5, max_agent_steps: 1000, max_episodes: 3 };
        let out = run_with_initiative(
            &env,
            &mut agent,
            &mut teacher,
            &evaluator(),
            &cfg,
            Initiative::Agent,
            &[],
            &mut rng_from_seed(1),
        )
        .unwrap();
        assert_eq!((out.effort.questions, out.effort.questions_declined, out.effort.total()), (3, 3, 3));
        assert_eq!(out.traces, 0);
        assert_eq!(out.human_effort_to_optimal, None);
    }

    #[test]
    fn a_trace_from_another_start_is_taken_only_when_the_teacher_may_choose() {
        let env = TabularEnvironment::new(corridor());
        let evaluator =
            Evaluator::new(corridor(), Discount::new(1.0).unwrap(), EvaluationSet::AllStates, 1e-6).unwrap();
        let mut rng = rng_from_seed(1);
        let mut agent = Copycat { learned: vec![None; 4], observed: 0 };
        let mut world = World { env: &env, agent: &mut agent, evaluator: &evaluator };
        let mut protocol = Protocol::new(&mut world, &config(), &[]).unwrap().with_initiative(Initiative::Agent);
        assert_eq!(protocol.step(&mut world, &mut rng).unwrap(), Phase::Question { start: 0 });
        let from_three =
            Scripted { remaining: 1, invent: false, watched: Vec::new() }.right_from(3, &env, &mut rng).unwrap();
        assert!(protocol.answer(&mut world, Some(&from_three), None).is_err(), "the agent asked about state 0");
        assert_eq!(protocol.phase(), Phase::Question { start: 0 }, "a refused answer changes nothing");
        assert_eq!(protocol.outcome().effort, HumanEffort::default());

        let mut agent = Copycat { learned: vec![None; 4], observed: 0 };
        let mut teacher = Scripted { remaining: 1, invent: false, watched: Vec::new() };
        let out = run_with_initiative(
            &env,
            &mut agent,
            &mut teacher,
            &evaluator,
            &config(),
            Initiative::AgentTeacherChoosesStart,
            &[],
            &mut rng_from_seed(1),
        )
        .unwrap();
        assert_eq!(out.teacher_steps, 1, "the chosen trace starts one step from the goal");
        assert_eq!(agent.learned, vec![None, None, None, Some(0)]);
    }

    #[test]
    fn zero_horizon_is_refused() {
        let env = TabularEnvironment::new(corridor());
        let mut agent = Copycat { learned: vec![None; 4], observed: 0 };
        let mut rng = rng_from_seed(1);
        let cfg = ProtocolConfig { horizon: 0, ..config() };
        assert!(run(&env, &mut agent, &mut NoTeacher, &evaluator(), &cfg, &mut rng).is_err());
    }
}
