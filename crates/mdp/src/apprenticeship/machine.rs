//! Algorithm 1 as a state machine: one event in, the phase out.
//!
//! [`Protocol`] owns every rule and every count of the protocol: when an episode starts and
//! ends (the horizon, a terminal step, the step budget), what a trace must be (from the
//! episode's start, a chain of steps the true dynamics can produce), when it is valid
//! (Definition 1), the judgement of the greedy policy after each review, `steps_to_optimal`
//! and its companions, and when the run is over. It holds none of the roles: each call is
//! handed the [`World`] (environment, agent, judge), so a simulation's loop
//! ([`super::run_with_probes`]) and a person's session (help-teach) drive the same machine.
//!
//! The judge is whatever values the agent's policy on the true MDP ([`Judge`]): the exact
//! [`Evaluator`] of a tabular MDP for any [`Agent`], or a closed-form judge for an agent whose
//! policy has a value in closed form (the combination lock's conjunction agents, on locks far
//! too large to tabulate), so one implementation of the protocol serves both.
//!
//! The phases: [`Phase::Acting`] (the agent is to take its next step; the first step of an
//! episode draws its start), [`Phase::Review`] (an episode has ended; the teacher gives a trace
//! or declines), [`Phase::Question`] (with the agent's initiative: before an episode from whose
//! start it cannot act with confidence, the agent asks for a trace; the teacher answers or
//! declines, and the episode then plays with no review) and [`Phase::Done`].
//!
//! Human effort is counted here too, each input once: a review (trace or not), a trace, a
//! question (answered or declined).

use super::{EpisodeRecord, HumanEffort, Initiative, ProtocolConfig, ProtocolOutcome};
use crate::{
    Agent, Environment, Episode, Evaluator, MdpError, Policy, PolicyReport, Rng, Teacher, Trace, TraceRequest,
    Transition,
};

/// The roles a [`Protocol`] is driven with: the environment the agent acts in, the agent, and
/// the judge of the agent's policy on the environment's true MDP (by default the exact
/// [`Evaluator`] of its tabular MDP).
pub struct World<'a, A: ?Sized + Agent = dyn Agent + 'a, J: ?Sized = Evaluator> {
    /// The environment (pure: the same dynamics for the agent's episodes and the teacher's traces).
    pub env: &'a dyn Environment,
    /// The learning agent.
    pub agent: &'a mut A,
    /// The judge of the agent's greedy policy, and of the trace steps.
    pub evaluator: &'a J,
}

/// The judgement of the agent's greedy policy after an episode.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Judgement {
    /// Over the evaluation set.
    pub report: PolicyReport,
    /// Whether it is optimal on the probe states (true without probes).
    pub optimal_on_probes: bool,
}

/// What the protocol needs to know of the true MDP: the evaluation set, the discount and
/// epsilon, whether a trace step is possible, and the value of the agent's policy (now, and as
/// it was when the episode began). `Memo` is the judge's own state, kept by the protocol
/// between calls (e.g. the last policy evaluated).
pub trait Judge<A: ?Sized> {
    /// Kept by the [`Protocol`] for the judge between calls.
    type Memo: Default + std::fmt::Debug;

    /// The evaluation set (the states a policy must be optimal from; where a trace may start
    /// when the teacher chooses).
    fn states(&self) -> &[usize];

    /// Whether `state` is in the evaluation set.
    fn in_set(&self, state: usize) -> bool {
        self.states().contains(&state)
    }

    /// The number of states of the true MDP.
    fn n_states(&self) -> usize;

    /// The discount.
    fn gamma(&self) -> f64;

    /// Epsilon of epsilon-optimality and of Definition 1.
    fn epsilon(&self) -> f64;

    /// An error unless `transition` is a step the true dynamics can produce.
    fn check_transition(&self, transition: &Transition) -> Result<(), MdpError>;

    /// Judges the agent's greedy policy over the evaluation set and on `probes`.
    fn judge(&self, memo: &mut Self::Memo, agent: &A, probes: &[usize]) -> Result<Judgement, MdpError>;

    /// An episode from `start` begins: remember the policy the agent holds now.
    fn begin_episode(&self, memo: &mut Self::Memo, agent: &A, start: usize);

    /// The value from `state` of the policy remembered by [`Judge::begin_episode`] (of the
    /// greedy policy now if none is).
    fn value_at_episode_start(&self, memo: &mut Self::Memo, agent: &A, state: usize) -> Result<f64, MdpError>;

    /// The value from `state` of the agent's greedy policy now.
    fn value_now(&self, memo: &mut Self::Memo, agent: &A, state: usize) -> Result<f64, MdpError>;
}

/// A shared judge judges as the judge it shares (a session keeps its evaluator in an `Arc`).
impl<A: ?Sized, J: Judge<A> + ?Sized> Judge<A> for std::sync::Arc<J> {
    type Memo = J::Memo;

    fn states(&self) -> &[usize] {
        (**self).states()
    }

    fn in_set(&self, state: usize) -> bool {
        (**self).in_set(state)
    }

    fn n_states(&self) -> usize {
        (**self).n_states()
    }

    fn gamma(&self) -> f64 {
        (**self).gamma()
    }

    fn epsilon(&self) -> f64 {
        (**self).epsilon()
    }

    fn check_transition(&self, transition: &Transition) -> Result<(), MdpError> {
        (**self).check_transition(transition)
    }

    fn judge(&self, memo: &mut Self::Memo, agent: &A, probes: &[usize]) -> Result<Judgement, MdpError> {
        (**self).judge(memo, agent, probes)
    }

    fn begin_episode(&self, memo: &mut Self::Memo, agent: &A, start: usize) {
        (**self).begin_episode(memo, agent, start)
    }

    fn value_at_episode_start(&self, memo: &mut Self::Memo, agent: &A, state: usize) -> Result<f64, MdpError> {
        (**self).value_at_episode_start(memo, agent, state)
    }

    fn value_now(&self, memo: &mut Self::Memo, agent: &A, state: usize) -> Result<f64, MdpError> {
        (**self).value_now(memo, agent, state)
    }
}

/// Where a [`Protocol`] stands.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Phase {
    /// The agent takes its next step ([`Protocol::step`]); a new episode draws its start first.
    Acting,
    /// An episode has ended: the teacher gives a trace ([`Protocol::give_trace`]) or declines
    /// ([`Protocol::decline`]).
    Review,
    /// The agent cannot act with confidence from `start` and asks for a trace
    /// ([`Protocol::answer`]); the episode from `start` plays after the answer.
    Question {
        /// The episode's start, drawn already.
        start: usize,
    },
    /// The step budget or the episode limit is spent (or, if asked, the policy is optimal).
    Done,
}

impl Phase {
    /// A short name, for messages.
    pub fn name(&self) -> &'static str {
        match self {
            Self::Acting => "acting",
            Self::Review => "review",
            Self::Question { .. } => "question",
            Self::Done => "done",
        }
    }
}

/// The [`Evaluator`]'s memo: the last policy evaluated and its values, and the agent's policy
/// when the episode began. The policy at an episode's start is the one judged after the
/// previous episode, and once the model stops changing every judged policy is the same, so
/// most exact evaluations (the loop's main cost on large stochastic MDPs) are skipped. Values
/// are computed only on the states the policy reaches from the evaluation set and the probes
/// ([`Evaluator::reached_values`]); a state outside them is evaluated in full when asked for.
#[derive(Debug, Default)]
pub struct PolicyMemo {
    last: Option<(Policy, Vec<f64>)>,
    at_start: Option<Policy>,
    probes: Vec<usize>,
}

impl PolicyMemo {
    /// V^policy on the states it reaches from the set and the probes, evaluated unless
    /// `policy` is the last one evaluated.
    fn values(&mut self, evaluator: &Evaluator, policy: Policy) -> Result<&[f64], MdpError> {
        let fresh = match &self.last {
            Some((last, _)) => *last != policy,
            None => true,
        };
        if fresh {
            let values = evaluator.reached_values(&policy, &self.probes)?;
            self.last = Some((policy, values));
        }
        Ok(self.last.as_ref().map_or(&[][..], |(_, values)| &values[..]))
    }

    /// V^policy(state), exactly, wherever `state` is.
    fn value_at(&mut self, evaluator: &Evaluator, policy: Policy, state: usize) -> Result<f64, MdpError> {
        let value = self.values(evaluator, policy.clone())?[state];
        if !value.is_nan() {
            return Ok(value);
        }
        let all = evaluator.policy_values(&policy)?;
        let value = all[state];
        self.last = Some((policy, all));
        Ok(value)
    }
}

/// The exact judge of any agent's greedy policy ([`Agent::greedy_policy`]) on a tabular MDP.
impl<A: Agent + ?Sized> Judge<A> for Evaluator {
    type Memo = PolicyMemo;

    fn states(&self) -> &[usize] {
        Evaluator::states(self)
    }

    fn n_states(&self) -> usize {
        self.mdp().n_states()
    }

    fn gamma(&self) -> f64 {
        Evaluator::gamma(self).get()
    }

    fn epsilon(&self) -> f64 {
        Evaluator::epsilon(self)
    }

    fn check_transition(&self, transition: &Transition) -> Result<(), MdpError> {
        Evaluator::check_transition(self, transition)
    }

    fn judge(&self, memo: &mut PolicyMemo, agent: &A, probes: &[usize]) -> Result<Judgement, MdpError> {
        if memo.probes != probes {
            memo.probes = probes.to_vec();
            memo.last = None;
        }
        let values = memo.values(self, agent.greedy_policy())?;
        let optimal_on_probes = probes.is_empty() || self.report_on(values, probes).optimal;
        Ok(Judgement { report: self.report(values), optimal_on_probes })
    }

    fn begin_episode(&self, memo: &mut PolicyMemo, agent: &A, _start: usize) {
        memo.at_start = Some(agent.greedy_policy());
    }

    fn value_at_episode_start(&self, memo: &mut PolicyMemo, agent: &A, state: usize) -> Result<f64, MdpError> {
        let policy = memo.at_start.clone().unwrap_or_else(|| agent.greedy_policy());
        memo.value_at(self, policy, state)
    }

    fn value_now(&self, memo: &mut PolicyMemo, agent: &A, state: usize) -> Result<f64, MdpError> {
        memo.value_at(self, agent.greedy_policy(), state)
    }
}

/// Algorithm 1, stepped (module doc).
#[derive(Debug)]
pub struct Protocol<M = PolicyMemo> {
    config: ProtocolConfig,
    probes: Vec<usize>,
    stop_when_optimal: bool,
    phase: Phase,
    /// The episode being played or reviewed; `None` between episodes.
    episode: Option<Episode>,
    /// The judge's memo (for the [`Evaluator`]: the last policy evaluated, the policy at the
    /// episode's start).
    memo: M,
    outcome: ProtocolOutcome,
    initiative: Initiative,
    /// The start of the next episode when a question drew it already.
    next_start: Option<usize>,
    /// Whether the answer to this episode's question was a trace, and a valid one.
    answered: Option<bool>,
    /// The episodes the agent played with no review (agent-initiated protocols) since the
    /// driver last took them to show the teacher ([`Protocol::take_unreviewed`]).
    unreviewed: Vec<Episode>,
}

impl<M: Default + std::fmt::Debug> Protocol<M> {
    /// Checks the configuration and the probe states, and judges the agent's greedy policy
    /// before any step; the protocol then waits for the agent's first step.
    pub fn new<A, J>(world: &mut World<'_, A, J>, config: &ProtocolConfig, probes: &[usize]) -> Result<Self, MdpError>
    where
        A: Agent + ?Sized,
        J: Judge<A, Memo = M> + ?Sized,
    {
        config.check()?;
        let n_states = world.evaluator.n_states();
        if let Some(&state) = probes.iter().find(|&&s| s >= n_states) {
            return Err(MdpError::StateOutOfRange { state, n_states });
        }
        let mut memo = M::default();
        let judgement = world.evaluator.judge(&mut memo, world.agent, probes)?;
        let first = judgement.report;
        let first_on_probes = judgement.optimal_on_probes;
        let outcome = ProtocolOutcome {
            agent_steps: 0,
            teacher_steps: 0,
            episodes: 0,
            traces: 0,
            valid_traces: 0,
            steps_to_optimal: first.optimal.then_some(0),
            traces_to_optimal: first.optimal.then_some(0),
            episodes_to_optimal: first.optimal.then_some(0),
            steps_to_optimal_on_probes: (!probes.is_empty() && first_on_probes).then_some(0),
            optimal_at_start: first.optimal,
            initial_fraction_optimal: first.fraction_optimal,
            records: Vec::new(),
            effort: HumanEffort::default(),
            human_effort_to_optimal: first.optimal.then_some(0),
        };
        Ok(Self {
            config: *config,
            probes: probes.to_vec(),
            stop_when_optimal: false,
            phase: Phase::Acting,
            episode: None,
            memo,
            outcome,
            initiative: Initiative::Teacher,
            next_start: None,
            answered: None,
            unreviewed: Vec::new(),
        })
    }

    /// The same protocol with `initiative` (the thesis's, [`Initiative::Teacher`], by default).
    pub fn with_initiative(mut self, initiative: Initiative) -> Self {
        self.initiative = initiative;
        self
    }

    /// Who takes the initiative.
    pub fn initiative(&self) -> Initiative {
        self.initiative
    }

    /// The same protocol, ending as soon as the greedy policy is optimal on the evaluation set
    /// (a person's session need not go on teaching an agent that has learned); if it already
    /// is, it is done at once.
    pub fn stopping_when_optimal(mut self) -> Self {
        self.stop_when_optimal = true;
        if self.outcome.optimal_at_start {
            self.phase = Phase::Done;
        }
        self
    }

    /// The phase.
    pub fn phase(&self) -> Phase {
        self.phase
    }

    /// The counts so far (the records hold one entry per reviewed episode).
    pub fn outcome(&self) -> &ProtocolOutcome {
        &self.outcome
    }

    /// The counts, once the run is over (or whenever the caller stops).
    pub fn into_outcome(self) -> ProtocolOutcome {
        self.outcome
    }

    /// The configuration.
    pub fn config(&self) -> &ProtocolConfig {
        &self.config
    }

    /// The episode being played or waiting for review; `None` before the first step of an episode.
    pub fn episode(&self) -> Option<&Episode> {
        self.episode.as_ref()
    }

    /// Takes the episodes the agent played with no review since the last call (agent-initiated
    /// protocols; in order), to show the teacher ([`Teacher::watch`]). Empty under the teacher's
    /// initiative, where every episode is reviewed.
    pub fn take_unreviewed(&mut self) -> Vec<Episode> {
        std::mem::take(&mut self.unreviewed)
    }

    fn wrong(&self, event: &'static str) -> MdpError {
        MdpError::BadParameter {
            name: event,
            value: self.phase.name().into(),
            expected: "an event of the current phase",
        }
    }

    /// The agent's next step: starts an episode (drawing its start) if none is running, lets the
    /// agent act and learn from the step, and ends the episode at a terminal step, the horizon
    /// or the step budget (then the phase is [`Phase::Review`]).
    pub fn step<A, J>(&mut self, world: &mut World<'_, A, J>, rng: &mut Rng) -> Result<Phase, MdpError>
    where
        A: Agent + ?Sized,
        J: Judge<A, Memo = M> + ?Sized,
    {
        if self.phase != Phase::Acting {
            return Err(self.wrong("step"));
        }
        let episode = match &mut self.episode {
            Some(episode) => episode,
            None => {
                let start = match self.next_start.take() {
                    Some(start) => start,
                    None => {
                        let start = world.env.reset(rng);
                        let asks = self.initiative != Initiative::Teacher
                            && world.agent.confident_from(start, self.config.horizon) == Some(false);
                        if asks {
                            self.phase = Phase::Question { start };
                            return Ok(self.phase);
                        }
                        start
                    }
                };
                world.evaluator.begin_episode(&mut self.memo, world.agent, start);
                self.episode.insert(Episode::new(start))
            }
        };
        let state = episode.transitions.last().map_or(episode.start, |t| t.next_state);
        let action = world.agent.act(state, rng);
        world.env.check(state, action)?;
        let transition = world.env.step(state, action, rng);
        world.agent.observe(&transition);
        episode.transitions.push(transition);
        self.outcome.agent_steps += 1;
        if transition.terminal
            || episode.len() >= self.config.horizon
            || self.outcome.agent_steps >= self.config.max_agent_steps
        {
            world.agent.end_episode();
            self.outcome.episodes += 1;
            self.phase = Phase::Review;
            if self.initiative != Initiative::Teacher {
                // No review: the agent asked before the episode if it needed to.
                let answered = self.answered.take();
                return self.after_review(world, answered);
            }
        }
        Ok(self.phase)
    }

    /// Steps until the episode ends.
    pub fn play_episode<A, J>(&mut self, world: &mut World<'_, A, J>, rng: &mut Rng) -> Result<Phase, MdpError>
    where
        A: Agent + ?Sized,
        J: Judge<A, Memo = M> + ?Sized,
    {
        while self.phase == Phase::Acting {
            self.step(world, rng)?;
        }
        Ok(self.phase)
    }

    /// The teacher lets the episode pass without a trace.
    pub fn decline<A, J>(&mut self, world: &mut World<'_, A, J>) -> Result<Phase, MdpError>
    where
        A: Agent + ?Sized,
        J: Judge<A, Memo = M> + ?Sized,
    {
        if self.phase != Phase::Review {
            return Err(self.wrong("decline"));
        }
        self.outcome.effort.episodes_reviewed += 1;
        self.after_review(world, None)
    }

    /// The teacher's trace after the episode. It must start at the episode's start and be a
    /// chain of steps the true dynamics can produce; it is valid (Definition 1) when the
    /// teacher's value from `s0` (`teacher_value`, or the trace's discounted return when the
    /// teacher does not know its value, as a person does not) beats by more than epsilon the
    /// value of the policy the agent held when the episode began. The agent learns from it.
    /// A refused trace leaves the protocol unchanged.
    pub fn give_trace<A, J>(
        &mut self,
        world: &mut World<'_, A, J>,
        trace: &Trace,
        teacher_value: Option<f64>,
    ) -> Result<Phase, MdpError>
    where
        A: Agent + ?Sized,
        J: Judge<A, Memo = M> + ?Sized,
    {
        let (Phase::Review, Some(episode)) = (self.phase, &self.episode) else {
            return Err(self.wrong("give_trace"));
        };
        let start = episode.start;
        if trace.start != start {
            return Err(MdpError::BadParameter {
                name: "trace start",
                value: trace.start.to_string(),
                expected: "a trace from the episode's own start state",
            });
        }
        let valid = self.teach(world, trace, teacher_value, true)?;
        self.outcome.effort.episodes_reviewed += 1;
        self.after_review(world, Some(valid))
    }

    /// Counts a checked trace, judges it by Definition 1 against the value at the trace's start
    /// of the agent's policy (as it was when the episode began if `at_episode_start`, else
    /// now), and lets the agent learn from it; returns whether it was valid.
    fn teach<A, J>(
        &mut self,
        world: &mut World<'_, A, J>,
        trace: &Trace,
        teacher_value: Option<f64>,
        at_episode_start: bool,
    ) -> Result<bool, MdpError>
    where
        A: Agent + ?Sized,
        J: Judge<A, Memo = M> + ?Sized,
    {
        trace.check_chain()?;
        for transition in &trace.transitions {
            world.evaluator.check_transition(transition)?;
        }
        let gamma = world.evaluator.gamma();
        let teacher_value = teacher_value.unwrap_or_else(|| trace.discounted_return(gamma));
        let agent_value = if at_episode_start {
            world.evaluator.value_at_episode_start(&mut self.memo, world.agent, trace.start)?
        } else {
            world.evaluator.value_now(&mut self.memo, world.agent, trace.start)?
        };
        let valid = teacher_value - world.evaluator.epsilon() > agent_value;
        self.outcome.traces += 1;
        self.outcome.valid_traces += usize::from(valid);
        self.outcome.teacher_steps += trace.len();
        self.outcome.effort.traces += 1;
        self.outcome.effort.trace_steps += trace.len();
        world.agent.learn_from_trace(trace);
        Ok(valid)
    }

    /// The teacher's answer to the agent's question: a trace (from the question's start or, if
    /// the teacher chooses starts, from a state of the evaluation set; checked and judged as in
    /// [`Protocol::give_trace`], against the agent's policy now) or `None` to decline. Either
    /// way the question counts one; the episode from the question's start plays next. A refused
    /// trace leaves the protocol unchanged.
    pub fn answer<A, J>(
        &mut self,
        world: &mut World<'_, A, J>,
        trace: Option<&Trace>,
        teacher_value: Option<f64>,
    ) -> Result<Phase, MdpError>
    where
        A: Agent + ?Sized,
        J: Judge<A, Memo = M> + ?Sized,
    {
        let Phase::Question { start } = self.phase else {
            return Err(self.wrong("answer"));
        };
        match trace {
            None => self.outcome.effort.questions_declined += 1,
            Some(trace) => {
                let chosen =
                    self.initiative == Initiative::AgentTeacherChoosesStart && world.evaluator.in_set(trace.start);
                if trace.start != start && !chosen {
                    return Err(MdpError::BadParameter {
                        name: "trace start",
                        value: trace.start.to_string(),
                        expected:
                            "a trace from the start the agent asked about (or, if the teacher chooses, a start state)",
                    });
                }
                let valid = self.teach(world, trace, teacher_value, false)?;
                self.answered = Some(valid);
            }
        }
        self.outcome.effort.questions += 1;
        self.next_start = Some(start);
        self.phase = Phase::Acting;
        Ok(self.phase)
    }

    /// The question put to a simulated (or any) [`Teacher`] through [`Teacher::answer`].
    pub fn ask<A, J>(
        &mut self,
        teacher: &mut dyn Teacher,
        world: &mut World<'_, A, J>,
        rng: &mut Rng,
    ) -> Result<Phase, MdpError>
    where
        A: Agent + ?Sized,
        J: Judge<A, Memo = M> + ?Sized,
    {
        let Phase::Question { start } = self.phase else {
            return Err(self.wrong("ask"));
        };
        let policy = world.agent.greedy_policy();
        let trace = {
            let agent: &A = &*world.agent;
            let can_predict = |s: usize, a: usize| agent.can_predict(s, a).unwrap_or(false);
            let question = TraceRequest {
                start,
                policy: &policy,
                may_choose_start: self.initiative == Initiative::AgentTeacherChoosesStart,
                starts: world.evaluator.states(),
                can_predict: &can_predict,
            };
            teacher.answer(&question, world.env, rng)
        };
        let value = trace.as_ref().and_then(|t| teacher.policy_value(t.start));
        self.answer(world, trace.as_ref(), value)
    }

    /// The review by a simulated (or any) [`Teacher`]: its trace if it gives one, with its own
    /// value from the start when it knows it.
    pub fn review_by<A, J>(
        &mut self,
        teacher: &mut dyn Teacher,
        world: &mut World<'_, A, J>,
        rng: &mut Rng,
    ) -> Result<Phase, MdpError>
    where
        A: Agent + ?Sized,
        J: Judge<A, Memo = M> + ?Sized,
    {
        let Some(episode) = self.episode.as_ref().filter(|_| self.phase == Phase::Review) else {
            return Err(self.wrong("review"));
        };
        if !teacher.reviews() {
            return self.after_review(world, None);
        }
        match teacher.review(episode, world.env, rng) {
            Some(trace) => {
                let value = teacher.policy_value(episode.start);
                self.give_trace(world, &trace, value)
            }
            None => self.decline(world),
        }
    }

    /// Judges the greedy policy, keeps the optimality counts and the episode's record, and
    /// decides whether the run goes on.
    fn after_review<A, J>(&mut self, world: &mut World<'_, A, J>, trace_valid: Option<bool>) -> Result<Phase, MdpError>
    where
        A: Agent + ?Sized,
        J: Judge<A, Memo = M> + ?Sized,
    {
        let episode = self.episode.take().expect("a reviewed episode");
        let judgement = world.evaluator.judge(&mut self.memo, world.agent, &self.probes)?;
        let report = judgement.report;
        let outcome = &mut self.outcome;
        if !self.probes.is_empty() {
            if !judgement.optimal_on_probes {
                outcome.steps_to_optimal_on_probes = None;
            } else if outcome.steps_to_optimal_on_probes.is_none() {
                outcome.steps_to_optimal_on_probes = Some(outcome.agent_steps);
            }
        }
        if !report.optimal {
            outcome.steps_to_optimal = None;
            outcome.traces_to_optimal = None;
            outcome.episodes_to_optimal = None;
            outcome.human_effort_to_optimal = None;
        } else if outcome.steps_to_optimal.is_none() {
            outcome.steps_to_optimal = Some(outcome.agent_steps);
            outcome.traces_to_optimal = Some(outcome.traces);
            outcome.episodes_to_optimal = Some(outcome.episodes);
            outcome.human_effort_to_optimal = Some(outcome.effort.total());
        }
        outcome.records.push(EpisodeRecord {
            episode: outcome.episodes,
            agent_steps: outcome.agent_steps,
            traces: outcome.traces,
            valid_traces: outcome.valid_traces,
            start: episode.start,
            length: episode.len(),
            total_reward: episode.total_reward(),
            ended: episode.ended(),
            trace_given: trace_valid.is_some(),
            trace_valid: trace_valid.unwrap_or(false),
            fraction_optimal: report.fraction_optimal,
            optimal: report.optimal,
            human_effort: outcome.effort.total(),
        });
        if self.initiative != Initiative::Teacher {
            self.unreviewed.push(episode);
        }
        let over = outcome.agent_steps >= self.config.max_agent_steps
            || outcome.episodes >= self.config.max_episodes
            || (report.optimal && self.stop_when_optimal);
        self.phase = if over { Phase::Done } else { Phase::Acting };
        Ok(self.phase)
    }
}
