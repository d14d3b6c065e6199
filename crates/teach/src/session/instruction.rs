//! The instruction session (thesis chapter 4 with a person as the instructor): the paused-world
//! loop of `help_mdp::instruction`, driven by events.
//!
//! The session drives the library's own state machine, [`InstructionLoop`], so a person goes
//! through exactly the code a simulated instructor goes through in `help_mdp::instruction::run`:
//! what a pause shows, what each input does and how it is counted, the budget, the episode's last
//! judgement, collisions, the checks of the greedy policy and `steps_to_optimal` are the loop's.
//! The session adds what only a person needs: the world only moves on
//! [`InstructionEvent::Advance`] (the page asks for steps at the speed the person chose, and
//! stops asking when they pause); the condition's [`AllowedKinds`]; ranges for a person's inputs
//! (rewards within `max_abs_reward`, no reward before the episode's first step, refused rather
//! than counted as the loop counts a simulation's); an early end; and the transitions of the last
//! advance, for the page to animate. Between two steps the world is paused in a state with the
//! learner's proposed action known, and the person may give at most one input of each kind; when
//! an episode ends the session pauses on its last state, where only a reward for the last step is
//! taken, and the next `Advance` starts a new episode.
//!
//! With the agent's initiative ([`Initiative::Agent`]) the learner pauses the world where it is
//! unsure and asks for an action or a reward ([`InstructionSession::question`]); the world stops
//! there, the person answers ([`InstructionEvent::Give`]) or declines ([`InstructionEvent::Decline`],
//! or an `Advance`), and gives nothing unasked. Questions are a pure function of the events
//! before them, so a replay asks them again, exactly.

use super::{check_below, check_in, Budget, SessionError};
use help_mdp::instruction::{
    CollisionTest, InputRefused, InstructionConfig, InstructionLoop, InstructionOutcome, LoopPhase, RewardSource, World,
};
use help_mdp::{
    rng_from_seed, ClusterId, Environment, Evaluator, Initiative, InstructedLearner, InstructionView, Intervention,
    InterventionKind, MdpError, Policy, Question, Rng, Transition,
};
use std::sync::Arc;

/// Which kinds of input a session's condition takes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct AllowedKinds {
    /// Motivational rewards.
    pub reward: bool,
    /// Directive actions.
    pub action: bool,
    /// Associative cluster labels.
    pub cluster: bool,
}

impl AllowedKinds {
    /// Whether `kind` is allowed.
    pub fn allows(&self, kind: InterventionKind) -> bool {
        match kind {
            InterventionKind::Reward => self.reward,
            InterventionKind::Action => self.action,
            InterventionKind::Cluster => self.cluster,
        }
    }
}

/// The settings of an instruction session.
#[derive(Clone)]
pub struct InstructionSessionConfig {
    /// The learner's step budget (>= 1).
    pub max_steps: usize,
    /// Steps per episode (>= 1).
    pub horizon: usize,
    /// Judge the greedy policy every this many steps (>= 1).
    pub check_every: usize,
    /// The most inputs the person may give (`None`: no limit; `Some(0)` refused).
    pub interaction_budget: Option<usize>,
    /// The kinds of input taken (at least one).
    pub allowed: AllowedKinds,
    /// Where a step's reward comes from when the person gives none.
    pub reward_source: RewardSource,
    /// The reward of a step without a human reward under [`RewardSource::Instructor`].
    pub default_human_reward: f64,
    /// Human rewards must lie in `[-max_abs_reward, max_abs_reward]` (> 0).
    pub max_abs_reward: f64,
    /// Cluster ids must be below this (1 to 10, so a digit names one).
    pub max_clusters: usize,
    /// The most steps one `Advance` may ask for (>= 1).
    pub max_advance: usize,
    /// Counts collisions.
    pub is_collision: Option<CollisionTest>,
    /// Who pauses the world: the person (the thesis's protocol, the default) or the learner,
    /// which asks for an input of an allowed kind where it is unsure.
    pub initiative: Initiative,
}

impl std::fmt::Debug for InstructionSessionConfig {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("InstructionSessionConfig")
            .field("max_steps", &self.max_steps)
            .field("horizon", &self.horizon)
            .field("interaction_budget", &self.interaction_budget)
            .field("allowed", &self.allowed)
            .finish_non_exhaustive()
    }
}

impl InstructionSessionConfig {
    /// `max_steps` steps with `allowed` inputs; horizon 100, checks every 50 steps, a budget of
    /// 200 inputs, rewards in [-10, 10], 10 clusters, 50 steps per advance at most. A session
    /// taking rewards only makes the person the reward function ([`RewardSource::Instructor`]).
    pub fn new(max_steps: usize, allowed: AllowedKinds) -> Self {
        let motivational_only = allowed.reward && !allowed.action && !allowed.cluster;
        Self {
            max_steps,
            horizon: 100,
            check_every: 50,
            interaction_budget: Some(200),
            allowed,
            reward_source: if motivational_only { RewardSource::Instructor } else { RewardSource::Environment },
            default_human_reward: 0.0,
            max_abs_reward: 10.0,
            max_clusters: 10,
            max_advance: 50,
            is_collision: None,
            initiative: Initiative::Instructor,
        }
    }

    /// Checks every rule: the loop's ([`InstructionConfig::check`]) and the session's own.
    pub fn check(&self) -> Result<(), SessionError> {
        self.loop_config().check().map_err(|e| SessionError::Config(e.to_string()))?;
        if self.max_advance == 0 {
            return Err(SessionError::Config("max_advance must be at least 1".into()));
        }
        if !(1..=10).contains(&self.max_clusters) {
            return Err(SessionError::Config("max_clusters must be 1 to 10 (one digit per cluster)".into()));
        }
        if !(self.max_abs_reward.is_finite() && self.max_abs_reward > 0.0) {
            return Err(SessionError::Config("max_abs_reward must be finite and positive".into()));
        }
        if !(self.allowed.reward || self.allowed.action || self.allowed.cluster) {
            return Err(SessionError::Config("allow at least one kind of input".into()));
        }
        if let Initiative::Agent(kind) = self.initiative {
            if !self.allowed.allows(kind) {
                return Err(SessionError::Config(
                    "the agent asks for a kind of input the condition does not take".into(),
                ));
            }
        }
        Ok(())
    }

    /// The library loop's settings this session runs with.
    pub fn loop_config(&self) -> InstructionConfig {
        InstructionConfig {
            horizon: self.horizon,
            check_every: self.check_every,
            interaction_budget: self.interaction_budget,
            reward_source: self.reward_source,
            default_human_reward: self.default_human_reward,
            max_clusters: self.max_clusters,
            is_collision: self.is_collision.clone(),
            initiative: self.initiative,
            ..InstructionConfig::new(self.max_steps)
        }
    }
}

/// One input of the person.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum InstructionEvent {
    /// Run this many steps (1 to `max_advance`; fewer if the step budget ends first).
    Advance(usize),
    /// An input while the world is paused.
    Give(Intervention),
    /// After an episode's last step: close its last pause and pause again before the first step
    /// of the next episode (an `Advance` there closes it and steps on at once).
    NextEpisode,
    /// The agent asked (agent initiative): answer nothing and let the world move on one step (an
    /// `Advance` at a question also declines it).
    Decline,
    /// End the session now.
    End,
}

impl InstructionEvent {
    fn name(&self) -> &'static str {
        match self {
            Self::Advance(_) => "advance",
            Self::Give(Intervention::Reward(_)) => "reward",
            Self::Give(Intervention::Action(_)) => "action",
            Self::Give(Intervention::Cluster(_)) => "cluster",
            Self::NextEpisode => "next_episode",
            Self::Decline => "decline",
            Self::End => "end",
        }
    }
}

/// Where the session stands.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum InstructionPhase {
    /// Paused between two steps of an episode.
    Paused,
    /// Paused on the last state of an episode (only a reward for its last step is taken).
    EpisodeOver,
    /// Nothing more is taken.
    Ended,
}

impl InstructionPhase {
    /// A short name, for messages and exports.
    pub fn name(&self) -> &'static str {
        match self {
            Self::Paused => "paused",
            Self::EpisodeOver => "episode_over",
            Self::Ended => "ended",
        }
    }
}

/// The session's counters.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct InstructionCounters {
    /// The learner's steps.
    pub steps: usize,
    /// Episodes started.
    pub episodes: usize,
    /// Collisions.
    pub collisions: usize,
    /// All inputs, against the budget.
    pub interactions: Budget,
    /// Rewards given.
    pub rewards: usize,
    /// Actions given.
    pub actions: usize,
    /// Clusters named.
    pub clusters: usize,
    /// Steps whose action the person changed.
    pub overrides: usize,
    /// Questions the agent asked (agent initiative), answered or declined.
    pub questions: usize,
    /// Questions the person declined.
    pub declined: usize,
    /// Every human input counted once: pauses the person made, inputs, questions (DESIGN
    /// section 5).
    pub human_effort: usize,
    /// The steps after which the greedy policy was optimal at every check since.
    pub steps_to_optimal: Option<usize>,
    /// Interactions by then.
    pub interactions_to_optimal: Option<usize>,
}

/// One point of the learning curve (a check of the greedy policy).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct InstructionPoint {
    /// Steps so far.
    pub step: usize,
    /// Collisions so far.
    pub collisions: usize,
    /// Rewards so far.
    pub rewards: usize,
    /// Actions so far.
    pub actions: usize,
    /// Clusters so far.
    pub clusters: usize,
    /// Fraction of the evaluation set where the greedy policy is epsilon-optimal.
    pub fraction_optimal: f64,
    /// Whether it is optimal on the whole set.
    pub optimal: bool,
}

/// Everything observable about a session, for equality checks of replays.
#[derive(Debug, Clone, PartialEq)]
pub struct InstructionSnapshot {
    /// The phase.
    pub phase: InstructionPhase,
    /// The current state.
    pub state: usize,
    /// The learner's proposed action in it.
    pub proposed_action: usize,
    /// The previous transition of this episode.
    pub previous: Option<Transition>,
    /// The active cluster.
    pub active_cluster: Option<ClusterId>,
    /// The counters.
    pub counters: InstructionCounters,
    /// The learning curve.
    pub curve: Vec<InstructionPoint>,
    /// The learner's greedy policy.
    pub policy: Policy,
}

/// The environment, learner, evaluator and random generator the loop borrows at each event.
struct Parts {
    env: Arc<dyn Environment + Send + Sync>,
    learner: Box<dyn InstructedLearner + Send>,
    evaluator: Arc<Evaluator>,
    rng: Rng,
}

impl Parts {
    fn world(&mut self) -> World<'_> {
        World { env: self.env.as_ref(), learner: self.learner.as_mut(), evaluator: &self.evaluator, rng: &mut self.rng }
    }
}

/// The instruction session (module doc).
pub struct InstructionSession {
    parts: Parts,
    /// Boxed: the loop carries its whole outcome and the judge's buffers.
    machine: Box<InstructionLoop>,
    config: InstructionSessionConfig,
    recent: Vec<Transition>,
}

impl std::fmt::Debug for InstructionSession {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("InstructionSession").field("machine", &self.machine).finish_non_exhaustive()
    }
}

fn learner_error(error: MdpError) -> SessionError {
    SessionError::Learner(error.to_string())
}

impl InstructionSession {
    /// Builds the session: the first episode starts, paused before its first step.
    pub fn new(
        env: Arc<dyn Environment + Send + Sync>,
        learner: Box<dyn InstructedLearner + Send>,
        evaluator: Arc<Evaluator>,
        config: InstructionSessionConfig,
        seed: u64,
    ) -> Result<Self, SessionError> {
        config.check()?;
        if evaluator.mdp().n_states() != env.n_states() || evaluator.mdp().n_actions() != env.n_actions() {
            return Err(SessionError::Config("the evaluator's MDP does not match the environment".into()));
        }
        let mut parts = Parts { env, learner, evaluator, rng: rng_from_seed(seed) };
        let machine = InstructionLoop::start(&config.loop_config(), &mut parts.world()).map_err(learner_error)?;
        Ok(Self { parts, machine: Box::new(machine), config, recent: Vec::new() })
    }

    /// The phase.
    pub fn phase(&self) -> InstructionPhase {
        match self.machine.phase() {
            LoopPhase::Paused | LoopPhase::Unattended => InstructionPhase::Paused,
            LoopPhase::EpisodeOver => InstructionPhase::EpisodeOver,
            LoopPhase::Done => InstructionPhase::Ended,
        }
    }

    /// The current state.
    pub fn state(&self) -> usize {
        self.machine.state()
    }

    /// The action the learner will take unless the person gives another.
    pub fn proposed_action(&self) -> usize {
        self.machine.proposed_action()
    }

    /// The active cluster.
    pub fn active_cluster(&self) -> Option<ClusterId> {
        self.machine.active_cluster()
    }

    /// What the instructor sees while the world is paused for it (`None` once its budget is
    /// spent or the session has ended): what a simulated instructor driving the session reads.
    pub fn view(&self) -> Option<InstructionView> {
        self.machine.view()
    }

    /// The agent's question, while it waits for the answer (agent initiative).
    pub fn question(&self) -> Option<Question> {
        self.machine.question()
    }

    /// The run so far as the library loop reports it (counters, checks, `steps_to_optimal`).
    pub fn outcome(&self) -> &InstructionOutcome {
        self.machine.outcome()
    }

    /// The counters.
    pub fn counters(&self) -> InstructionCounters {
        let out = self.machine.outcome();
        InstructionCounters {
            steps: out.steps,
            episodes: out.episodes,
            collisions: out.collisions,
            interactions: Budget { limit: self.config.interaction_budget, used: out.interactions.total() },
            rewards: out.interactions.rewards,
            actions: out.interactions.actions,
            clusters: out.interactions.clusters,
            overrides: out.overrides,
            questions: out.questions,
            declined: out.declined,
            human_effort: out.human_effort(),
            steps_to_optimal: out.steps_to_optimal,
            interactions_to_optimal: out.interactions_to_optimal.map(|c| c.total()),
        }
    }

    /// The learning curve.
    pub fn curve(&self) -> Vec<InstructionPoint> {
        self.machine
            .outcome()
            .records
            .iter()
            .map(|r| InstructionPoint {
                step: r.step,
                collisions: r.collisions,
                rewards: r.counts.rewards,
                actions: r.counts.actions,
                clusters: r.counts.clusters,
                fraction_optimal: r.fraction_optimal,
                optimal: r.optimal,
            })
            .collect()
    }

    /// The transitions of the last `Advance`, for the page to animate.
    pub fn recent(&self) -> &[Transition] {
        &self.recent
    }

    /// The configuration.
    pub fn config(&self) -> &InstructionSessionConfig {
        &self.config
    }

    /// Everything observable, for replay checks.
    pub fn snapshot(&self) -> InstructionSnapshot {
        InstructionSnapshot {
            phase: self.phase(),
            state: self.state(),
            proposed_action: self.proposed_action(),
            previous: self.machine.previous(),
            active_cluster: self.active_cluster(),
            counters: self.counters(),
            curve: self.curve(),
            policy: self.parts.learner.greedy_policy(),
        }
    }

    /// Applies one input of the person; a refused one leaves the session unchanged.
    pub fn apply(&mut self, event: &InstructionEvent) -> Result<(), SessionError> {
        if self.phase() == InstructionPhase::Ended {
            return Err(SessionError::Ended);
        }
        match *event {
            InstructionEvent::End => self.machine.stop(&mut self.parts.world()).map_err(learner_error),
            InstructionEvent::Decline => {
                if self.machine.question().is_none() {
                    return Err(SessionError::WrongPhase {
                        event: event.name(),
                        phase: self.phase().name(),
                        hint: "the agent has asked nothing: advance the world instead",
                    });
                }
                self.recent.clear();
                let stepped = self.machine.step(&mut self.parts.world()).map_err(learner_error)?;
                self.recent.extend(stepped.transition);
                Ok(())
            }
            InstructionEvent::NextEpisode => {
                if self.machine.phase() != LoopPhase::EpisodeOver {
                    return Err(SessionError::WrongPhase {
                        event: event.name(),
                        phase: self.phase().name(),
                        hint: "only after an episode's last step: advance the world instead",
                    });
                }
                self.recent.clear();
                self.machine.step(&mut self.parts.world()).map_err(learner_error)?;
                Ok(())
            }
            InstructionEvent::Advance(n) => {
                if n == 0 || n > self.config.max_advance {
                    return Err(SessionError::OutOfRange {
                        what: "steps to advance",
                        value: n.to_string(),
                        expected: format!("1 to {}", self.config.max_advance),
                    });
                }
                self.recent.clear();
                if self.machine.phase() == LoopPhase::EpisodeOver {
                    // The episode's last pause closes; the next one starts.
                    self.machine.step(&mut self.parts.world()).map_err(learner_error)?;
                }
                for _ in 0..n {
                    if self.machine.phase() == LoopPhase::Done {
                        break;
                    }
                    let stepped = self.machine.step(&mut self.parts.world()).map_err(learner_error)?;
                    self.recent.extend(stepped.transition);
                    // The world stops at an episode's end and at the agent's question.
                    if self.machine.phase() == LoopPhase::EpisodeOver || self.machine.question().is_some() {
                        break;
                    }
                }
                Ok(())
            }
            InstructionEvent::Give(intervention) => self.give(event, intervention),
        }
    }

    /// A person's input: the condition's rules and ranges first, then the loop's.
    fn give(&mut self, event: &InstructionEvent, intervention: Intervention) -> Result<(), SessionError> {
        if !self.config.allowed.allows(intervention.kind()) {
            return Err(SessionError::NotAllowed(event.name()));
        }
        self.machine.takes(intervention.kind()).map_err(|refused| refusal(event, refused))?;
        match intervention {
            Intervention::Reward(r) => {
                let m = self.config.max_abs_reward;
                check_in("reward", r, -m, m)?;
                if self.machine.previous().is_none() {
                    return Err(SessionError::WrongPhase {
                        event: "reward",
                        phase: "start of an episode",
                        hint: "there is no step to judge yet: advance the world first",
                    });
                }
            }
            Intervention::Action(a) => check_below("action", a, self.parts.env.n_actions())?,
            Intervention::Cluster(c) => check_below("cluster", c, self.config.max_clusters)?,
        }
        self.machine.give(self.parts.env.as_ref(), intervention).map_err(|refused| refusal(event, refused))
    }

    /// Judges the greedy policy as it is now, without recording anything: the point a check
    /// now would add. Inputs given at the current pause are counted, though the learner takes
    /// them only when the world moves on.
    pub fn measure_now(&self) -> Result<InstructionPoint, SessionError> {
        let report = self.parts.evaluator.judge(&self.parts.learner.greedy_policy()).map_err(learner_error)?;
        let c = self.counters();
        Ok(InstructionPoint {
            step: c.steps,
            collisions: c.collisions,
            rewards: c.rewards,
            actions: c.actions,
            clusters: c.clusters,
            fraction_optimal: report.fraction_optimal,
            optimal: report.optimal,
        })
    }
}

/// The loop's refusal in the session's words.
fn refusal(event: &InstructionEvent, refused: InputRefused) -> SessionError {
    match refused {
        InputRefused::BudgetSpent { budget } => SessionError::BudgetSpent { budget },
        InputRefused::NotAsked { phase: LoopPhase::Done } => SessionError::Ended,
        InputRefused::NotAsked { .. } => SessionError::WrongPhase {
            event: event.name(),
            phase: "agent's initiative",
            hint: "the agent pauses the world when it is unsure: answer what it asks for, or decline",
        },
        InputRefused::OnlyReward => SessionError::WrongPhase {
            event: event.name(),
            phase: InstructionPhase::EpisodeOver.name(),
            hint: "the episode just ended: only a reward for its last step is taken; advance to start the next",
        },
        InputRefused::Repeated(_) => SessionError::WrongPhase {
            event: event.name(),
            phase: "paused",
            hint: "one input of each kind per pause: advance the world first",
        },
        InputRefused::Invalid(error) => SessionError::Learner(error.to_string()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use help_domains::highway::Highway;
    use help_mdp::{Discount, EvaluationSet, InstructedStep};

    /// Stays in lane unless told otherwise; remembers the last action given in each state.
    struct Obedient {
        told: Vec<Option<usize>>,
        learned: usize,
        linked: usize,
        rewards: Vec<f64>,
    }

    impl InstructedLearner for Obedient {
        fn propose(&mut self, state: usize, _rng: &mut Rng) -> usize {
            self.told[state].unwrap_or(1)
        }
        fn learn(&mut self, step: &InstructedStep) {
            self.learned += 1;
            self.rewards.push(step.transition.reward);
            if step.overridden {
                self.told[step.transition.state] = Some(step.transition.action);
            }
        }
        fn link(&mut self, _state: usize, _cluster: ClusterId, _named: bool) {
            self.linked += 1;
        }
        fn greedy_policy(&self) -> Policy {
            Policy::new(self.told.iter().map(|a| a.unwrap_or(1)).collect())
        }
        /// Unsure wherever it was never told what to do.
        fn unsure(&self, state: usize, _action: usize) -> bool {
            self.told[state].is_none()
        }
    }

    fn all() -> AllowedKinds {
        AllowedKinds { reward: true, action: true, cluster: true }
    }

    fn session(seed: u64, config: InstructionSessionConfig) -> InstructionSession {
        let highway = Arc::new(Highway::new(2).unwrap());
        let evaluator = Arc::new(
            Evaluator::new(highway.tabular_mdp(), Discount::new(0.95).unwrap(), EvaluationSet::StartStates, 0.01)
                .unwrap(),
        );
        let learner =
            Box::new(Obedient { told: vec![None; highway.n_states()], learned: 0, linked: 0, rewards: vec![] });
        let mut config = config;
        config.is_collision = Some(highway.collision_test());
        InstructionSession::new(highway, learner, evaluator, config, seed).unwrap()
    }

    fn config() -> InstructionSessionConfig {
        InstructionSessionConfig {
            max_steps: 300,
            horizon: 40,
            check_every: 20,
            ..InstructionSessionConfig::new(300, all())
        }
    }

    fn script() -> Vec<InstructionEvent> {
        use InstructionEvent as E;
        vec![
            E::Advance(5),
            E::Give(Intervention::Reward(-2.0)),
            E::Give(Intervention::Action(0)),
            E::Advance(1),
            E::Give(Intervention::Cluster(3)),
            E::Advance(50),
            E::Give(Intervention::Action(2)),
            E::Give(Intervention::Reward(f64::NAN)),
            E::Advance(37),
            E::Give(Intervention::Reward(1.0)),
            E::Advance(20),
        ]
    }

    #[test]
    fn replaying_the_same_events_rebuilds_the_same_session() {
        let run = |seed| {
            let mut s = session(seed, config());
            for e in script() {
                let _ = s.apply(&e);
            }
            s.snapshot()
        };
        let a = run(4);
        assert_eq!(a, run(4));
        // 5 + 1 steps, then episodes end at the horizon (40 and 80 steps) and stop the advances.
        assert_eq!(a.counters.steps, 80);
        assert_eq!(a.phase, InstructionPhase::EpisodeOver);
        // The action at the end of the episode and the NaN reward were refused.
        assert_eq!(a.counters.interactions.used, 4);
        assert_eq!((a.counters.rewards, a.counters.actions, a.counters.clusters), (2, 1, 1));
        // Checks at steps 0, 20, 40 and 60; the one at 80 waits for the episode's last pause
        // to close (the loop judges the policy after the last step's reward is learned).
        assert_eq!(a.curve.len(), 4);
        assert_ne!(run(5).state, a.state);
    }

    #[test]
    fn a_given_action_replaces_the_proposed_one() {
        let mut s = session(1, config());
        s.apply(&InstructionEvent::Give(Intervention::Action(0))).unwrap();
        s.apply(&InstructionEvent::Advance(1)).unwrap();
        assert_eq!(s.recent()[0].action, 0);
        assert_eq!(s.counters().overrides, 1);
        assert_eq!(s.counters().interactions.left(), Some(199));
    }

    #[test]
    fn bad_events_are_refused_and_change_nothing() {
        let mut s = session(2, config());
        let start = s.snapshot();
        // Nothing to judge before the first step.
        assert!(s.apply(&InstructionEvent::Give(Intervention::Reward(1.0))).is_err());
        assert!(s.apply(&InstructionEvent::Advance(0)).is_err());
        assert!(s.apply(&InstructionEvent::Advance(51)).is_err());
        assert_eq!(s.snapshot(), start);
        s.apply(&InstructionEvent::Advance(3)).unwrap();
        let paused = s.snapshot();
        for bad in [
            InstructionEvent::Give(Intervention::Reward(11.0)),
            InstructionEvent::Give(Intervention::Reward(f64::INFINITY)),
            InstructionEvent::Give(Intervention::Action(3)),
            InstructionEvent::Give(Intervention::Cluster(10)),
        ] {
            assert!(matches!(s.apply(&bad), Err(SessionError::OutOfRange { .. })), "{bad:?}");
            assert_eq!(s.snapshot(), paused);
        }
        s.apply(&InstructionEvent::Give(Intervention::Action(2))).unwrap();
        let given = s.snapshot();
        assert!(s.apply(&InstructionEvent::Give(Intervention::Action(0))).is_err(), "one action per pause");
        assert_eq!(s.snapshot(), given);
    }

    #[test]
    fn the_condition_decides_which_inputs_are_taken() {
        let rewards_only = AllowedKinds { reward: true, action: false, cluster: false };
        let mut s = session(2, InstructionSessionConfig::new(100, rewards_only));
        assert_eq!(s.config().reward_source, RewardSource::Instructor);
        assert_eq!(s.apply(&InstructionEvent::Give(Intervention::Action(0))), Err(SessionError::NotAllowed("action")));
        s.apply(&InstructionEvent::Advance(1)).unwrap();
        s.apply(&InstructionEvent::Give(Intervention::Reward(-1.0))).unwrap();
    }

    #[test]
    fn the_interaction_budget_is_enforced() {
        let mut s = session(2, InstructionSessionConfig { interaction_budget: Some(2), ..config() });
        for _ in 0..2 {
            s.apply(&InstructionEvent::Give(Intervention::Action(1))).unwrap();
            s.apply(&InstructionEvent::Advance(1)).unwrap();
        }
        assert_eq!(
            s.apply(&InstructionEvent::Give(Intervention::Action(1))),
            Err(SessionError::BudgetSpent { budget: 2 })
        );
        s.apply(&InstructionEvent::Advance(10)).unwrap();
        assert_eq!(s.counters().steps, 12);
    }

    #[test]
    fn episodes_end_at_the_horizon_and_the_session_at_its_budget() {
        let mut s = session(2, config());
        s.apply(&InstructionEvent::Advance(45)).unwrap();
        assert_eq!(s.phase(), InstructionPhase::EpisodeOver);
        assert_eq!(s.counters().steps, 40);
        assert!(s.apply(&InstructionEvent::Give(Intervention::Action(0))).is_err());
        s.apply(&InstructionEvent::Give(Intervention::Reward(2.0))).unwrap();
        s.apply(&InstructionEvent::Advance(1)).unwrap();
        assert_eq!(s.counters().episodes, 2);
        assert_eq!(s.counters().steps, 41);
        while s.phase() != InstructionPhase::Ended {
            s.apply(&InstructionEvent::Advance(50)).unwrap();
        }
        assert_eq!(s.counters().steps, 300);
        assert_eq!(s.apply(&InstructionEvent::Advance(1)), Err(SessionError::Ended));
    }

    #[test]
    fn measuring_now_judges_the_current_policy_and_records_nothing() {
        let mut s = session(3, config());
        s.apply(&InstructionEvent::Advance(2)).unwrap();
        let before = s.snapshot();
        let now = s.measure_now().unwrap();
        assert_eq!(s.snapshot(), before, "nothing recorded");
        assert_eq!((now.step, now.actions), (2, 0));
        // The obedient learner's policy is "stay" everywhere: the same judgement a check makes.
        s.apply(&InstructionEvent::Advance(18)).unwrap();
        let checked = *s.curve().last().unwrap();
        assert_eq!(checked.step, 20);
        assert_eq!(checked.fraction_optimal, now.fraction_optimal);
        // An action changes the policy at once; measuring sees it before any check does.
        s.apply(&InstructionEvent::Give(Intervention::Action(0))).unwrap();
        s.apply(&InstructionEvent::Advance(1)).unwrap();
        let after = s.measure_now().unwrap();
        assert_eq!((after.step, after.actions), (21, 1));
        assert_eq!(s.curve().len(), 2, "no check at step 21");
    }

    #[test]
    fn with_the_agents_initiative_the_world_stops_at_its_questions_and_replays_exactly() {
        let directive = AllowedKinds { reward: false, action: true, cluster: false };
        let config = InstructionSessionConfig {
            initiative: Initiative::Agent(InterventionKind::Action),
            horizon: 40,
            check_every: 20,
            ..InstructionSessionConfig::new(300, directive)
        };
        let mut s = session(6, config.clone());
        // The learner was told nothing: it asks about its first proposal at once.
        let q = s.question().expect("a question before the first step");
        assert_eq!((q.kind, q.state, q.action), (InterventionKind::Action, s.state(), s.proposed_action()));
        assert!(matches!(
            s.apply(&InstructionEvent::Give(Intervention::Reward(1.0))),
            Err(SessionError::NotAllowed("reward"))
        ));
        s.apply(&InstructionEvent::Give(Intervention::Action(0))).unwrap();
        assert!(
            matches!(s.apply(&InstructionEvent::Give(Intervention::Action(2))), Err(SessionError::WrongPhase { .. })),
            "one answer"
        );
        // The world moves on and stops at the next question (every new state is one here).
        s.apply(&InstructionEvent::Advance(50)).unwrap();
        assert_eq!(s.counters().steps, 1);
        assert!(s.question().is_some());
        s.apply(&InstructionEvent::Decline).unwrap();
        assert_eq!(s.counters().steps, 2);
        let c = s.counters();
        assert_eq!((c.questions, c.declined, c.actions), (3, 1, 1), "the third question is pending");
        assert_eq!(c.human_effort, 4, "three questions and one action");
        let script = [
            InstructionEvent::Give(Intervention::Action(2)),
            InstructionEvent::Advance(30),
            InstructionEvent::Decline,
            InstructionEvent::Advance(50),
            InstructionEvent::Give(Intervention::Action(1)),
            InstructionEvent::Advance(50),
        ];
        let replay = |seed| {
            let mut s = session(seed, config.clone());
            for e in &script {
                let _ = s.apply(e);
            }
            (s.snapshot(), s.question())
        };
        let (a, question) = replay(6);
        assert_eq!((a.clone(), question), replay(6));
        assert_eq!(a.counters.human_effort, a.counters.questions + a.counters.actions);
        assert!(s.apply(&InstructionEvent::Decline).is_ok());
    }
}
