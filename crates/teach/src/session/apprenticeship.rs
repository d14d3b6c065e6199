//! The apprenticeship session (thesis chapter 3, Algorithm 1 with a person as the teacher).
//!
//! The agent plays an episode of at most `horizon` steps from a fresh start state; the session
//! then waits in [`ApprenticeshipPhase::Review`] for the person: [`ApprenticeshipEvent::Decline`]
//! lets the agent go on, [`ApprenticeshipEvent::StartTrace`] begins a trace from the episode's
//! own start state, which the person drives one action at a time
//! ([`ApprenticeshipEvent::Move`]): every move is a step of the real dynamics
//! ([`Environment::step`]), never a state the person chose. A trace ends at a terminal step, at
//! `max_trace_steps`, or when the person finishes it; the agent then learns from it
//! ([`Agent::learn_from_trace`]). After each review the greedy policy is judged exactly (the one
//! definition of DESIGN section 5) and the next episode plays, until the step or episode budget
//! is spent, the person ends the session, or (if configured) the policy is optimal.
//! With the agent's initiative the session asks instead ([`ApprenticeshipPhase::Question`]); where the
//! person may choose the start ([`Initiative::AgentTeacherChoosesStart`]), the agent suggests one
//! ([`ApprenticeshipSession::suggestion`]) and [`ApprenticeshipEvent::StartTraceFrom`] takes the
//! person's (a trace costs one whatever its start, as in the simulations).
//! A trace is valid (Definition 1) when its discounted return beats, by more than epsilon, the
//! value from `s0` of the policy the agent held when the episode began: a person's value is
//! the return of the trace they gave, as in `help_mdp::apprenticeship`.

use super::{check_below, Budget, SessionError};
use help_mdp::apprenticeship::{
    suggest_start, Initiative, Phase, Protocol, ProtocolConfig, ProtocolOutcome, StartSuggestion, World,
};
use help_mdp::{rng_from_seed, Agent, Environment, Episode, Evaluator, MdpError, Policy, Rng, Trace};
use std::sync::Arc;

/// The limits of an apprenticeship session.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ApprenticeshipConfig {
    /// H: the most steps of one agent episode (>= 1).
    pub horizon: usize,
    /// The agent's own step budget (>= 1); the session ends after the review of the episode that
    /// reaches it.
    pub max_agent_steps: usize,
    /// The most episodes (>= 1).
    pub max_episodes: usize,
    /// The most traces the person may give (`None`: no limit; `Some(0)` is refused).
    pub trace_budget: Option<usize>,
    /// The longest trace (>= 1); a trace that reaches it ends by itself.
    pub max_trace_steps: usize,
    /// End the session as soon as the greedy policy is optimal.
    pub stop_when_optimal: bool,
    /// Who takes the initiative: the person reviews every episode (the thesis's protocol, the
    /// default) or the agent asks before an episode it is unsure of ([`ApprenticeshipPhase::Question`]).
    pub initiative: Initiative,
}

impl ApprenticeshipConfig {
    /// Defaults for a person: H = 50, 5,000 steps, 200 episodes, 20 traces of at most 100 steps,
    /// stop when optimal.
    pub fn for_people() -> Self {
        Self {
            horizon: 50,
            max_agent_steps: 5_000,
            max_episodes: 200,
            trace_budget: Some(20),
            max_trace_steps: 100,
            stop_when_optimal: true,
            initiative: Initiative::Teacher,
        }
    }

    /// Checks every rule.
    pub fn check(&self) -> Result<(), SessionError> {
        for (name, v) in [
            ("horizon", self.horizon),
            ("max_agent_steps", self.max_agent_steps),
            ("max_episodes", self.max_episodes),
            ("max_trace_steps", self.max_trace_steps),
        ] {
            if v == 0 {
                return Err(SessionError::Config(format!("{name} must be at least 1")));
            }
        }
        if self.trace_budget == Some(0) {
            return Err(SessionError::Config("trace_budget must be at least 1, or none for no limit".into()));
        }
        Ok(())
    }
}

/// One input of the person.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ApprenticeshipEvent {
    /// Give no trace for this episode.
    Decline,
    /// Begin a trace from the episode's start state (or, answering a question, from the start
    /// the agent asked about).
    StartTrace,
    /// Answering a question when the person may choose the start
    /// ([`Initiative::AgentTeacherChoosesStart`]): begin a trace from this state, a start state of
    /// the task (the one the agent suggests, [`ApprenticeshipSession::suggestion`], the one it
    /// asked about, or any other).
    StartTraceFrom(usize),
    /// One action of the trace (Taxi: 0 south, 1 north, 2 east, 3 west, 4 pickup, 5 dropoff).
    Move(usize),
    /// Hand over the trace as it is (it has at least one step).
    FinishTrace,
    /// Throw the trace away (not counted, nothing learned).
    AbandonTrace,
    /// End the session now.
    End,
}

impl ApprenticeshipEvent {
    fn name(&self) -> &'static str {
        match self {
            Self::Decline => "decline",
            Self::StartTrace | Self::StartTraceFrom(_) => "start_trace",
            Self::Move(_) => "move",
            Self::FinishTrace => "finish_trace",
            Self::AbandonTrace => "abandon_trace",
            Self::End => "end",
        }
    }
}

/// Where the session stands.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ApprenticeshipPhase {
    /// The agent's episode has played; waiting for the person's decision.
    Review,
    /// The agent asks for a trace from the next episode's start (the agent's initiative):
    /// [`ApprenticeshipEvent::StartTrace`] answers, [`ApprenticeshipEvent::Decline`] declines.
    Question,
    /// The person is driving a trace.
    Tracing,
    /// Nothing more is taken.
    Ended,
}

impl ApprenticeshipPhase {
    /// A short name, for messages and exports.
    pub fn name(&self) -> &'static str {
        match self {
            Self::Review => "review",
            Self::Question => "question",
            Self::Tracing => "tracing",
            Self::Ended => "ended",
        }
    }
}

/// The session's counters.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ApprenticeshipCounters {
    /// Episodes played.
    pub episodes: usize,
    /// The agent's own steps.
    pub agent_steps: usize,
    /// Steps of the person's traces (not the agent's).
    pub teacher_steps: usize,
    /// Traces given (the interactions of this study).
    pub traces: Budget,
    /// Traces valid by Definition 1.
    pub valid_traces: usize,
    /// Episodes the person let pass without a trace (and questions declined).
    pub declined: usize,
    /// Questions the agent asked.
    pub questions: usize,
    /// Traces started and thrown away.
    pub abandoned: usize,
    /// The agent steps after which the greedy policy was optimal and stayed so.
    pub steps_to_optimal: Option<usize>,
    /// Traces by then.
    pub traces_to_optimal: Option<usize>,
}

/// One point of the learning curve, after each review.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ApprenticeshipPoint {
    /// Episode number, from 1 (0: before any).
    pub episode: usize,
    /// The agent's steps so far.
    pub agent_steps: usize,
    /// Traces so far.
    pub traces: usize,
    /// The episode's undiscounted return (0 for the point before any episode).
    pub episode_return: f64,
    /// Fraction of the evaluation set where the greedy policy is epsilon-optimal.
    pub fraction_optimal: f64,
    /// Whether it is optimal on the whole set.
    pub optimal: bool,
}

/// Everything observable about a session, for equality checks of replays.
#[derive(Debug, Clone, PartialEq)]
pub struct ApprenticeshipSnapshot {
    /// The phase.
    pub phase: ApprenticeshipPhase,
    /// The counters.
    pub counters: ApprenticeshipCounters,
    /// The learning curve.
    pub curve: Vec<ApprenticeshipPoint>,
    /// The last agent episode.
    pub episode: Episode,
    /// The agent's own episodes since the person's last input.
    pub played: Vec<Episode>,
    /// The trace being driven, if any.
    pub trace: Option<Trace>,
    /// The agent's greedy policy.
    pub policy: Policy,
}

/// The apprenticeship session (module doc).
pub struct ApprenticeshipSession {
    env: Arc<dyn Environment + Send + Sync>,
    agent: Box<dyn Agent + Send>,
    evaluator: Arc<Evaluator>,
    config: ApprenticeshipConfig,
    rng: Rng,
    /// Algorithm 1 itself: every rule and count of the protocol (boxed: the session is one of
    /// several kinds a caller may hold in one enum).
    protocol: Box<Protocol>,
    phase: ApprenticeshipPhase,
    episode: Episode,
    /// The agent's own episodes since the person's last input ([`Self::played`]).
    played: Vec<Episode>,
    trace: Option<Trace>,
    /// The phase a trace returns to when abandoned (the review or the question it answers).
    before_trace: ApprenticeshipPhase,
    /// The state last put before the person (a question's start, a trace's state, an episode's
    /// end): what the session shows once it has ended.
    last_shown: usize,
    counters: ApprenticeshipCounters,
    curve: Vec<ApprenticeshipPoint>,
}

impl std::fmt::Debug for ApprenticeshipSession {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("ApprenticeshipSession").field("phase", &self.phase).field("counters", &self.counters).finish()
    }
}

/// A protocol error as the session reports it.
fn learner_error(e: MdpError) -> SessionError {
    SessionError::Learner(e.to_string())
}

impl ApprenticeshipSession {
    /// Builds the session and plays the agent's first episode. The evaluator must judge the
    /// environment's true MDP.
    pub fn new(
        env: Arc<dyn Environment + Send + Sync>,
        mut agent: Box<dyn Agent + Send>,
        evaluator: Arc<Evaluator>,
        config: ApprenticeshipConfig,
        seed: u64,
    ) -> Result<Self, SessionError> {
        config.check()?;
        if evaluator.mdp().n_states() != env.n_states() || evaluator.mdp().n_actions() != env.n_actions() {
            return Err(SessionError::Config("the evaluator's MDP does not match the environment".into()));
        }
        let protocol_config = ProtocolConfig {
            horizon: config.horizon,
            max_agent_steps: config.max_agent_steps,
            max_episodes: config.max_episodes,
        };
        let mut world = World { env: env.as_ref(), agent: agent.as_mut(), evaluator: evaluator.as_ref() };
        let mut protocol =
            Protocol::new(&mut world, &protocol_config, &[]).map_err(learner_error)?.with_initiative(config.initiative);
        if config.stop_when_optimal {
            protocol = protocol.stopping_when_optimal();
        }
        let first = protocol.outcome().clone();
        let mut session = Self {
            env,
            agent,
            evaluator,
            config,
            rng: rng_from_seed(seed),
            protocol: Box::new(protocol),
            phase: ApprenticeshipPhase::Review,
            episode: Episode::new(0),
            played: Vec::new(),
            trace: None,
            before_trace: ApprenticeshipPhase::Review,
            last_shown: 0,
            counters: ApprenticeshipCounters {
                episodes: 0,
                agent_steps: 0,
                teacher_steps: 0,
                traces: Budget::new(config.trace_budget),
                valid_traces: 0,
                declined: 0,
                questions: 0,
                abandoned: 0,
                steps_to_optimal: first.steps_to_optimal,
                traces_to_optimal: first.traces_to_optimal,
            },
            curve: vec![ApprenticeshipPoint {
                episode: 0,
                agent_steps: 0,
                traces: 0,
                episode_return: 0.0,
                fraction_optimal: first.initial_fraction_optimal,
                optimal: first.optimal_at_start,
            }],
        };
        session.play_episode()?;
        session.last_shown = session.current_state();
        Ok(session)
    }

    /// The phase.
    pub fn phase(&self) -> ApprenticeshipPhase {
        self.phase
    }

    /// The counters.
    pub fn counters(&self) -> &ApprenticeshipCounters {
        &self.counters
    }

    /// The learning curve, one point after each review (and one before the first episode).
    pub fn curve(&self) -> &[ApprenticeshipPoint] {
        &self.curve
    }

    /// The agent's own episodes since the person's last input, in order: with the agent's
    /// initiative, those it played (judged, not reviewed) before it asked again or the session
    /// ended; with the thesis's, the episode under review.
    pub fn played(&self) -> &[Episode] {
        &self.played
    }

    /// The last episode the agent played (what the person reviews).
    pub fn episode(&self) -> &Episode {
        &self.episode
    }

    /// The trace being driven.
    pub fn trace(&self) -> Option<&Trace> {
        self.trace.as_ref()
    }

    /// The state the taxi is in for the person: the trace's current state while tracing, the
    /// start asked about during a question, the end of the agent's episode in a review, and once
    /// the session has ended, the state it last showed (the trace's last state if it ended on a
    /// trace, not the end of an episode the person was not looking at).
    pub fn current_state(&self) -> usize {
        match (&self.trace, self.question()) {
            (Some(t), _) => t.transitions.last().map_or(t.start, |s| s.next_state),
            (None, Some(start)) => start,
            (None, None) if self.phase == ApprenticeshipPhase::Ended => self.last_shown,
            (None, None) => self.episode.transitions.last().map_or(self.episode.start, |s| s.next_state),
        }
    }

    /// The configuration.
    pub fn config(&self) -> &ApprenticeshipConfig {
        &self.config
    }

    /// The environment.
    pub fn env(&self) -> &(dyn Environment + Send + Sync) {
        self.env.as_ref()
    }

    /// Everything observable, for replay checks.
    pub fn snapshot(&self) -> ApprenticeshipSnapshot {
        ApprenticeshipSnapshot {
            phase: self.phase,
            counters: self.counters,
            curve: self.curve.clone(),
            episode: self.episode.clone(),
            played: self.played.clone(),
            trace: self.trace.clone(),
            policy: self.agent.greedy_policy(),
        }
    }

    fn wrong(&self, event: &ApprenticeshipEvent, hint: &'static str) -> SessionError {
        SessionError::WrongPhase { event: event.name(), phase: self.phase.name(), hint }
    }

    /// Applies one input of the person; a refused one leaves the session unchanged.
    pub fn apply(&mut self, event: &ApprenticeshipEvent) -> Result<(), SessionError> {
        self.apply_event(event)?;
        if self.phase != ApprenticeshipPhase::Ended {
            self.last_shown = self.current_state();
        }
        Ok(())
    }

    fn apply_event(&mut self, event: &ApprenticeshipEvent) -> Result<(), SessionError> {
        use ApprenticeshipEvent as E;
        use ApprenticeshipPhase as P;
        match (self.phase, event) {
            (P::Ended, _) => Err(SessionError::Ended),
            (_, E::End) => {
                self.trace = None;
                self.phase = P::Ended;
                Ok(())
            }
            (P::Question, E::Decline) => {
                let mut world =
                    World { env: self.env.as_ref(), agent: self.agent.as_mut(), evaluator: &self.evaluator };
                self.protocol.answer(&mut world, None, None).map_err(learner_error)?;
                self.counters.declined += 1;
                self.after_review()
            }
            (P::Question, E::StartTrace) => {
                self.counters.traces.check()?;
                self.trace = Some(Trace::new(self.current_state()));
                self.before_trace = P::Question;
                self.phase = P::Tracing;
                Ok(())
            }
            (P::Question, E::StartTraceFrom(start)) => {
                if self.config.initiative != Initiative::AgentTeacherChoosesStart {
                    return Err(SessionError::NotAllowed("a trace from a start of the person's choice"));
                }
                self.check_start(*start)?;
                self.counters.traces.check()?;
                self.trace = Some(Trace::new(*start));
                self.before_trace = P::Question;
                self.phase = P::Tracing;
                Ok(())
            }
            (P::Question, _) => Err(self.wrong(event, "give a trace from this start, or decline")),
            (P::Review, E::Decline) => {
                let mut world =
                    World { env: self.env.as_ref(), agent: self.agent.as_mut(), evaluator: &self.evaluator };
                self.protocol.decline(&mut world).map_err(learner_error)?;
                self.counters.declined += 1;
                self.after_review()
            }
            (P::Review, E::StartTrace) => {
                self.counters.traces.check()?;
                self.trace = Some(Trace::new(self.episode.start));
                self.before_trace = P::Review;
                self.phase = P::Tracing;
                Ok(())
            }
            (P::Review, E::StartTraceFrom(_)) => Err(self.wrong(
                event,
                "a trace after an episode starts from the episode's own start (Algorithm 1): start it without a state",
            )),
            (P::Review, _) => Err(self.wrong(event, "decline, or start a trace")),
            (P::Tracing, E::Move(action)) => {
                check_below("action", *action, self.env.n_actions())?;
                let state = self.current_state();
                let transition = self.env.step(state, *action, &mut self.rng);
                let trace = self.trace.as_mut().expect("tracing has a trace");
                trace.transitions.push(transition);
                self.last_shown = transition.next_state;
                if transition.terminal || trace.len() >= self.config.max_trace_steps {
                    self.finish_trace()
                } else {
                    Ok(())
                }
            }
            (P::Tracing, E::FinishTrace) => {
                if self.trace.as_ref().is_none_or(|t| t.is_empty()) {
                    return Err(SessionError::WrongPhase {
                        event: event.name(),
                        phase: self.phase.name(),
                        hint: "make at least one move, or abandon the trace",
                    });
                }
                self.finish_trace()
            }
            (P::Tracing, E::AbandonTrace) => {
                self.trace = None;
                self.counters.abandoned += 1;
                self.phase = self.before_trace;
                Ok(())
            }
            (P::Tracing, _) => Err(self.wrong(event, "move, finish the trace, or abandon it")),
        }
    }

    /// A start the person chose: a state of the task, not terminal, and one of the start states
    /// of the evaluation set (the states a trace answering a question may begin in).
    fn check_start(&self, start: usize) -> Result<(), SessionError> {
        check_below("start", start, self.env.n_states())?;
        if self.evaluator.states().contains(&start) {
            return Ok(());
        }
        let mdp = self.evaluator.mdp();
        let terminal = (0..mdp.n_states()).any(|s| {
            (0..mdp.n_actions()).any(|a| mdp.outcomes(s, a).iter().any(|o| o.terminal && o.next_state == start))
        });
        Err(SessionError::OutOfRange {
            what: "start",
            value: start.to_string(),
            expected: if terminal {
                "not a terminal state (the episode has ended there, there is nothing to show): one of the task's start states".into()
            } else {
                format!(
                    "one of the task's {} start states (this state is never a start)",
                    self.evaluator.states().len()
                )
            },
        })
    }

    /// The start the agent suggests for the trace answering its question, where the person may
    /// choose the start ([`Initiative::AgentTeacherChoosesStart`]): its own choice by its own
    /// model ([`suggest_start`]); `None` otherwise.
    pub fn suggestion(&self) -> Option<StartSuggestion> {
        let asked = self.question()?;
        if self.config.initiative != Initiative::AgentTeacherChoosesStart {
            return None;
        }
        let agent: &dyn Agent = self.agent.as_ref();
        Some(suggest_start(agent, self.evaluator.states(), asked, self.config.horizon, self.env.n_actions()))
    }

    /// Hands the person's trace to the protocol, which checks it, counts it, judges whether it
    /// is valid (from the trace's own return: a person does not know a value) and teaches it.
    fn finish_trace(&mut self) -> Result<(), SessionError> {
        let trace = self.trace.take().expect("a trace to finish");
        let mut world = World { env: self.env.as_ref(), agent: self.agent.as_mut(), evaluator: &self.evaluator };
        if self.before_trace == ApprenticeshipPhase::Question {
            self.protocol.answer(&mut world, Some(&trace), None).map_err(learner_error)?;
        } else {
            self.protocol.give_trace(&mut world, &trace, None).map_err(learner_error)?;
        }
        self.counters.traces.used += 1;
        self.after_review()
    }

    /// Takes the protocol's counts and judgement into the session's view, then plays the next
    /// episode or ends.
    fn after_review(&mut self) -> Result<(), SessionError> {
        self.sync_curve();
        self.play_episode()
    }

    /// Plays one agent episode and waits for the review, or ends when the protocol is done.
    /// With the agent's initiative the agent plays on (every episode judged, none reviewed)
    /// until it asks or the protocol is done; the episodes it played are kept ([`Self::played`]).
    fn play_episode(&mut self) -> Result<(), SessionError> {
        let mut world = World { env: self.env.as_ref(), agent: self.agent.as_mut(), evaluator: &self.evaluator };
        let mut phase = self.protocol.phase();
        self.played.clear();
        while phase == Phase::Acting {
            phase = self.protocol.play_episode(&mut world, &mut self.rng).map_err(learner_error)?;
            // The episodes the agent played on its own, as the protocol hands them to a teacher.
            self.played.extend(self.protocol.take_unreviewed());
        }
        // The episode waiting for review (teacher-initiated).
        if let Some(e) = self.protocol.episode().filter(|e| !e.transitions.is_empty()) {
            self.played.push(e.clone());
        }
        match phase {
            Phase::Done => self.phase = ApprenticeshipPhase::Ended,
            Phase::Question { .. } => self.phase = ApprenticeshipPhase::Question,
            _ => {
                self.episode = self.protocol.episode().cloned().unwrap_or_else(|| Episode::new(0));
                self.phase = ApprenticeshipPhase::Review;
            }
        }
        let outcome = self.protocol.outcome();
        self.counters.episodes = outcome.episodes;
        self.counters.agent_steps = outcome.agent_steps;
        if self.config.initiative != Initiative::Teacher {
            // Episodes played on the agent's own between two questions are judged already.
            self.sync_curve();
        }
        Ok(())
    }

    fn sync_curve(&mut self) {
        let outcome = self.protocol.outcome();
        let c = &mut self.counters;
        c.teacher_steps = outcome.teacher_steps;
        c.valid_traces = outcome.valid_traces;
        c.steps_to_optimal = outcome.steps_to_optimal;
        c.traces_to_optimal = outcome.traces_to_optimal;
        c.questions = outcome.effort.questions;
        for record in &outcome.records[self.curve.len() - 1..] {
            self.curve.push(ApprenticeshipPoint {
                episode: record.episode,
                agent_steps: record.agent_steps,
                traces: record.traces,
                episode_return: record.total_reward,
                fraction_optimal: record.fraction_optimal,
                optimal: record.optimal,
            });
        }
    }

    /// The start the agent asks about, while it asks.
    pub fn question(&self) -> Option<usize> {
        match self.protocol.phase() {
            Phase::Question { start } => Some(start),
            _ => None,
        }
    }

    /// The protocol's own counts and per-episode records (what a simulation's
    /// `help_mdp::apprenticeship::run` returns).
    pub fn outcome(&self) -> &ProtocolOutcome {
        self.protocol.outcome()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use help_domains::taxi::Taxi;
    use help_mdp::{Discount, EvaluationSet, Transition};
    use rand::Rng as _;

    /// Acts at random until it has seen a trace through a state, then copies the trace there.
    struct Copycat {
        learned: Vec<Option<usize>>,
        n_actions: usize,
    }

    impl Agent for Copycat {
        fn act(&mut self, state: usize, rng: &mut Rng) -> usize {
            self.learned[state].unwrap_or_else(|| rng.gen_range(0..self.n_actions))
        }
        fn observe(&mut self, _t: &Transition) {}
        fn learn_from_trace(&mut self, trace: &Trace) {
            for t in &trace.transitions {
                self.learned[t.state] = Some(t.action);
            }
        }
        fn greedy_policy(&self) -> Policy {
            Policy::new(self.learned.iter().map(|a| a.unwrap_or(0)).collect())
        }
    }

    fn session(seed: u64, config: ApprenticeshipConfig) -> ApprenticeshipSession {
        let taxi = Arc::new(Taxi::classic());
        let evaluator = Arc::new(
            Evaluator::new(taxi.tabular_mdp(), Discount::new(0.95).unwrap(), EvaluationSet::StartStates, 0.01).unwrap(),
        );
        let agent = Box::new(Copycat { learned: vec![None; taxi.n_states()], n_actions: taxi.n_actions() });
        ApprenticeshipSession::new(taxi, agent, evaluator, config, seed).unwrap()
    }

    fn config() -> ApprenticeshipConfig {
        ApprenticeshipConfig {
            horizon: 10,
            max_agent_steps: 200,
            max_episodes: 10,
            ..ApprenticeshipConfig::for_people()
        }
    }

    fn script() -> Vec<ApprenticeshipEvent> {
        use ApprenticeshipEvent as E;
        let mut events = vec![E::Decline, E::StartTrace];
        events.extend((0..6).map(|i| E::Move(i % 4)));
        events.push(E::FinishTrace);
        events.extend([E::Decline, E::StartTrace, E::Move(9), E::Move(0), E::AbandonTrace, E::Decline]);
        events
    }

    #[test]
    fn the_first_episode_plays_at_once_and_waits_for_the_review() {
        let s = session(3, config());
        assert_eq!(s.phase(), ApprenticeshipPhase::Review);
        assert_eq!(s.counters().episodes, 1);
        assert_eq!(s.played(), std::slice::from_ref(s.episode()), "the episode under review");
        assert_eq!(s.counters().agent_steps, s.episode().len());
        assert!(s.episode().len() <= 10);
    }

    #[test]
    fn a_trace_follows_the_real_dynamics_and_is_counted() {
        let mut s = session(3, config());
        s.apply(&ApprenticeshipEvent::StartTrace).unwrap();
        let start = s.trace().unwrap().start;
        s.apply(&ApprenticeshipEvent::Move(1)).unwrap();
        let t = s.trace().unwrap().transitions[0];
        assert_eq!(t.state, start);
        assert_eq!(t, Taxi::classic().step(start, 1, &mut rng_from_seed(0)), "Taxi is deterministic");
        s.apply(&ApprenticeshipEvent::FinishTrace).unwrap();
        assert_eq!(s.counters().traces.used, 1);
        assert_eq!(s.counters().teacher_steps, 1);
        assert_eq!(s.counters().episodes, 2);
        assert_eq!(s.curve().len(), 2);
    }

    #[test]
    fn replaying_the_same_events_rebuilds_the_same_session() {
        let run = || {
            let mut s = session(11, config());
            for e in script() {
                let _ = s.apply(&e);
            }
            s.snapshot()
        };
        let (a, b) = (run(), run());
        assert_eq!(a, b);
        assert_eq!(a.counters.traces.used, 1);
        assert_eq!(a.counters.abandoned, 1);
        assert_ne!(session(12, config()).snapshot().episode, session(11, config()).snapshot().episode);
    }

    #[test]
    fn bad_events_are_refused_and_change_nothing() {
        let mut s = session(5, config());
        let before = s.snapshot();
        for bad in [ApprenticeshipEvent::Move(0), ApprenticeshipEvent::FinishTrace, ApprenticeshipEvent::AbandonTrace] {
            assert!(matches!(s.apply(&bad), Err(SessionError::WrongPhase { .. })));
            assert_eq!(s.snapshot(), before);
        }
        s.apply(&ApprenticeshipEvent::StartTrace).unwrap();
        let tracing = s.snapshot();
        assert!(matches!(s.apply(&ApprenticeshipEvent::Move(6)), Err(SessionError::OutOfRange { .. })));
        assert!(s.apply(&ApprenticeshipEvent::FinishTrace).is_err(), "an empty trace is not handed over");
        assert!(s.apply(&ApprenticeshipEvent::Decline).is_err());
        assert_eq!(s.snapshot(), tracing);
    }

    #[test]
    fn the_trace_budget_is_enforced() {
        let mut s = session(5, ApprenticeshipConfig { trace_budget: Some(1), ..config() });
        s.apply(&ApprenticeshipEvent::StartTrace).unwrap();
        s.apply(&ApprenticeshipEvent::Move(0)).unwrap();
        s.apply(&ApprenticeshipEvent::FinishTrace).unwrap();
        assert_eq!(s.counters().traces.left(), Some(0));
        assert_eq!(s.apply(&ApprenticeshipEvent::StartTrace), Err(SessionError::BudgetSpent { budget: 1 }));
        assert_eq!(s.phase(), ApprenticeshipPhase::Review);
    }

    #[test]
    fn the_session_ends_with_its_step_budget_or_on_request() {
        let mut s = session(5, ApprenticeshipConfig { max_episodes: 3, ..config() });
        for _ in 0..3 {
            s.apply(&ApprenticeshipEvent::Decline).unwrap();
        }
        assert_eq!(s.phase(), ApprenticeshipPhase::Ended);
        assert_eq!(s.apply(&ApprenticeshipEvent::Decline), Err(SessionError::Ended));
        let mut s = session(5, config());
        s.apply(&ApprenticeshipEvent::End).unwrap();
        assert_eq!(s.phase(), ApprenticeshipPhase::Ended);
    }

    /// The MBP-Agent of the thesis (Algorithm 2 on pessimistic DOORmax) on 5x5 Taxi.
    fn mbp_agent(taxi: &Taxi) -> help_rl::MbpAgent {
        let params = help_rl::MbpParams::new(0.95, -1.0).check().unwrap();
        help_rl::MbpAgent::doormax(taxi, taxi.n_states(), taxi.n_actions(), &params).unwrap()
    }

    /// A simulated optimal teacher goes through the person's session (its decisions turned into
    /// the person's events: decline, or start a trace and move as its policy says) and through
    /// the library loop with the same seed: the protocol's counts and records are the same, so
    /// a person's session runs exactly the code of the simulations.
    #[test]
    fn a_simulated_teacher_gets_the_same_result_through_the_session_and_the_library_loop() {
        use crate::{SimulatedTeacher, TeacherConfig};
        use help_mdp::apprenticeship::{run, ProtocolConfig};
        let taxi = Arc::new(Taxi::classic());
        let gamma = Discount::new(0.95).unwrap();
        let evaluator = Arc::new(Evaluator::new(taxi.tabular_mdp(), gamma, EvaluationSet::StartStates, 0.01).unwrap());
        let horizon = 50;
        let teacher = || SimulatedTeacher::new(&taxi.tabular_mdp(), &TeacherConfig::new(gamma, 0.01, horizon)).unwrap();
        let (max_agent_steps, max_episodes) = (3_000, 200);
        let seed = 7;

        let protocol = ProtocolConfig { horizon, max_agent_steps, max_episodes };
        let mut agent = mbp_agent(&taxi);
        let library =
            run(taxi.as_ref(), &mut agent, &mut teacher(), &evaluator, &protocol, &mut rng_from_seed(seed)).unwrap();

        let config = ApprenticeshipConfig {
            horizon,
            max_agent_steps,
            max_episodes,
            trace_budget: None,
            max_trace_steps: horizon,
            stop_when_optimal: false,
            initiative: Initiative::Teacher,
        };
        let mut session =
            ApprenticeshipSession::new(taxi.clone(), Box::new(mbp_agent(&taxi)), evaluator.clone(), config, seed)
                .unwrap();
        let person = teacher();
        while session.phase() != ApprenticeshipPhase::Ended {
            if person.first_mistake(session.episode()).is_none() {
                session.apply(&ApprenticeshipEvent::Decline).unwrap();
                continue;
            }
            session.apply(&ApprenticeshipEvent::StartTrace).unwrap();
            while session.phase() == ApprenticeshipPhase::Tracing {
                let action = person.policy().action(session.current_state());
                session.apply(&ApprenticeshipEvent::Move(action)).unwrap();
            }
        }
        let through_session = session.outcome();
        assert!(library.traces >= 3 && library.steps_to_optimal.is_some(), "the run teaches: {library:?}");
        assert_eq!(through_session.records, library.records, "per-episode records");
        assert_eq!(through_session, &library, "steps, traces, valid traces, steps_to_optimal, every count");
        assert_eq!(session.counters().traces.used, library.traces);
        assert_eq!(session.curve().len(), library.records.len() + 1);
    }

    /// With the agent's initiative the person answers questions instead of reviewing: the
    /// MBP-Agent knows nothing, so it asks before its first episode; a trace answers it (from
    /// that start), a decline costs one too, and replaying the events rebuilds the session.
    #[test]
    fn the_agent_asks_and_the_person_answers_or_declines() {
        let run = || {
            let taxi = Arc::new(Taxi::classic());
            let evaluator = Arc::new(
                Evaluator::new(taxi.tabular_mdp(), Discount::new(0.95).unwrap(), EvaluationSet::StartStates, 0.01)
                    .unwrap(),
            );
            let config = ApprenticeshipConfig { initiative: Initiative::Agent, ..config() };
            ApprenticeshipSession::new(taxi.clone(), Box::new(mbp_agent(&taxi)), evaluator, config, 4).unwrap()
        };
        let mut s = run();
        assert_eq!(s.phase(), ApprenticeshipPhase::Question);
        let start = s.question().unwrap();
        assert_eq!(s.current_state(), start, "the page shows the start asked about");
        assert_eq!(s.counters().episodes, 0, "it asks before it acts");
        s.apply(&ApprenticeshipEvent::StartTrace).unwrap();
        assert_eq!(s.trace().unwrap().start, start);
        s.apply(&ApprenticeshipEvent::Move(1)).unwrap();
        s.apply(&ApprenticeshipEvent::FinishTrace).unwrap();
        assert_eq!(s.outcome().effort.questions, 1);
        assert_eq!(s.outcome().effort.traces, 1);
        assert_eq!(s.outcome().effort.episodes_reviewed, 0, "no episode is reviewed");
        assert!(s.counters().episodes >= 1, "the episode from that start played");
        // The episodes the agent played on its own after the answer are kept, whole: the first
        // from the start asked about, each a chain of steps, as many steps as the agent took.
        let played = s.played();
        assert_eq!(played.len(), s.counters().episodes);
        assert_eq!(played[0].start, start);
        assert_eq!(played.iter().map(Episode::len).sum::<usize>(), s.counters().agent_steps);
        for (e, r) in played.iter().zip(&s.outcome().records) {
            assert_eq!((e.start, e.len(), e.total_reward()), (r.start, r.length, r.total_reward));
            for w in e.transitions.windows(2) {
                assert_eq!(w[0].next_state, w[1].state);
            }
        }
        if s.phase() == ApprenticeshipPhase::Question {
            s.apply(&ApprenticeshipEvent::Decline).unwrap();
            assert_eq!(s.outcome().effort.questions_declined, 1);
        }
        assert_eq!(s.curve().len(), s.outcome().records.len() + 1, "a point per episode");
        let mut again = run();
        for e in [
            ApprenticeshipEvent::StartTrace,
            ApprenticeshipEvent::Move(1),
            ApprenticeshipEvent::FinishTrace,
            ApprenticeshipEvent::Decline,
        ] {
            let _ = again.apply(&e);
        }
        let mut first = run();
        for e in [
            ApprenticeshipEvent::StartTrace,
            ApprenticeshipEvent::Move(1),
            ApprenticeshipEvent::FinishTrace,
            ApprenticeshipEvent::Decline,
        ] {
            let _ = first.apply(&e);
        }
        assert_eq!(first.snapshot(), again.snapshot(), "replay is exact");
    }

    /// Where the person may choose the start, the agent suggests one by its own model; the
    /// person's trace starts at the state they pick (suggested, asked, or any start state), costs
    /// one trace and one question whatever its start, and replaying the events rebuilds the
    /// session. A start out of range, a terminal state or a state that is never a start is
    /// refused with the reason and changes nothing.
    #[test]
    fn the_person_may_start_the_trace_where_the_agent_suggests_or_anywhere() {
        let build = |initiative| {
            let taxi = Arc::new(Taxi::classic());
            let evaluator = Arc::new(
                Evaluator::new(taxi.tabular_mdp(), Discount::new(0.95).unwrap(), EvaluationSet::StartStates, 0.01)
                    .unwrap(),
            );
            let config = ApprenticeshipConfig { initiative, ..config() };
            ApprenticeshipSession::new(taxi.clone(), Box::new(mbp_agent(&taxi)), evaluator, config, 4).unwrap()
        };
        let mut s = build(Initiative::AgentTeacherChoosesStart);
        assert_eq!(s.phase(), ApprenticeshipPhase::Question);
        let asked = s.question().unwrap();
        let suggestion = s.suggestion().expect("the agent suggests a start when the person may choose");
        assert!(s.evaluator.states().contains(&suggestion.start));
        assert!(suggestion.unknown_pairs >= suggestion.unknown_pairs_from_asked);
        let before = s.snapshot();
        let mdp = Taxi::classic().tabular_mdp();
        let terminal = (0..mdp.n_states())
            .flat_map(|st| (0..mdp.n_actions()).map(move |a| (st, a)))
            .find_map(|(st, a)| mdp.outcomes(st, a).iter().find(|o| o.terminal).map(|o| o.next_state))
            .unwrap();
        let never_a_start =
            (0..mdp.n_states()).find(|st| !s.evaluator.states().contains(st) && *st != terminal).unwrap();
        for (bad, words) in [(500, "0 to 499"), (terminal, "terminal"), (never_a_start, "never a start")] {
            let err = s.apply(&ApprenticeshipEvent::StartTraceFrom(bad)).unwrap_err();
            assert!(err.to_string().contains(words), "{bad}: {err}");
            assert_eq!(s.snapshot(), before, "a refused start changes nothing");
        }
        let chosen = *s.evaluator.states().iter().find(|&&st| st != asked && st != suggestion.start).unwrap();
        s.apply(&ApprenticeshipEvent::StartTraceFrom(chosen)).unwrap();
        assert_eq!(s.trace().unwrap().start, chosen, "the trace starts where the person picked");
        assert_eq!(s.current_state(), chosen);
        s.apply(&ApprenticeshipEvent::Move(1)).unwrap();
        assert_eq!(s.trace().unwrap().transitions[0].state, chosen);
        s.apply(&ApprenticeshipEvent::FinishTrace).unwrap();
        let effort = s.outcome().effort;
        assert_eq!((effort.traces, effort.questions, effort.trace_steps), (1, 1, 1), "a trace costs one");
        assert_eq!(s.counters().traces.used, 1);

        let script = [
            ApprenticeshipEvent::StartTraceFrom(suggestion.start),
            ApprenticeshipEvent::Move(0),
            ApprenticeshipEvent::Move(2),
            ApprenticeshipEvent::FinishTrace,
            ApprenticeshipEvent::StartTraceFrom(9_999),
            ApprenticeshipEvent::StartTrace,
            ApprenticeshipEvent::Move(3),
            ApprenticeshipEvent::FinishTrace,
        ];
        let play = || {
            let mut s = build(Initiative::AgentTeacherChoosesStart);
            for e in &script {
                let _ = s.apply(e);
            }
            s
        };
        let (a, b) = (play(), play());
        assert_eq!(a.snapshot(), b.snapshot(), "replay is exact");
        assert_eq!(a.outcome(), b.outcome());

        // Only where the person may choose, and never after an episode (Algorithm 1).
        let mut s = build(Initiative::Agent);
        assert_eq!(s.suggestion(), None);
        let start = s.question().unwrap();
        assert_eq!(
            s.apply(&ApprenticeshipEvent::StartTraceFrom(start)),
            Err(SessionError::NotAllowed("a trace from a start of the person's choice"))
        );
        let mut s = build(Initiative::Teacher);
        let start = s.episode().start;
        assert!(matches!(s.apply(&ApprenticeshipEvent::StartTraceFrom(start)), Err(SessionError::WrongPhase { .. })));
    }

    /// Once ended, the session shows the state it last showed: the trace's state when the person
    /// ends it mid-trace, the question's start with the agent's initiative (not the end of an
    /// episode no one was looking at, nor a placeholder).
    #[test]
    fn the_ended_session_shows_the_state_last_shown() {
        let mut s = session(5, config());
        s.apply(&ApprenticeshipEvent::StartTrace).unwrap();
        s.apply(&ApprenticeshipEvent::Move(1)).unwrap();
        let traced = s.current_state();
        s.apply(&ApprenticeshipEvent::End).unwrap();
        assert_eq!(s.current_state(), traced);
        let taxi = Arc::new(Taxi::classic());
        let evaluator = Arc::new(
            Evaluator::new(taxi.tabular_mdp(), Discount::new(0.95).unwrap(), EvaluationSet::StartStates, 0.01).unwrap(),
        );
        let config = ApprenticeshipConfig { initiative: Initiative::Agent, ..config() };
        let mut s = ApprenticeshipSession::new(taxi.clone(), Box::new(mbp_agent(&taxi)), evaluator, config, 4).unwrap();
        let asked = s.question().unwrap();
        s.apply(&ApprenticeshipEvent::End).unwrap();
        assert_eq!(s.current_state(), asked);
    }

    #[test]
    fn a_bad_configuration_is_refused() {
        assert!(ApprenticeshipConfig { horizon: 0, ..config() }.check().is_err());
        assert!(ApprenticeshipConfig { trace_budget: Some(0), ..config() }.check().is_err());
    }
}
