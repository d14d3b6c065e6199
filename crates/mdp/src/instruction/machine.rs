//! The instruction loop as a state machine: one event in (an input given at a pause, or "move
//! the world on"), its phase out. It owns every rule of the loop of the parent module (what a
//! pause shows, what each input does and how it is counted, the budget, the episode's last
//! judgement, collisions, the checks of the greedy policy and `steps_to_optimal`), so that the
//! library's [`super::run`] (a simulated instructor) and the studio's session (a person) go
//! through the same code.
//!
//! The machine owns no environment, learner, evaluator or random generator: each event borrows
//! them as a [`World`], so a caller that owns them (a session) and a caller that borrows them
//! (`run`) drive it alike. Pass the same world to every event of one run.

use super::{
    hand_over, record, CheckRecord, ClusterId, Initiative, InstructedLearner, InstructionConfig, InstructionOutcome,
    InstructionView, InteractionCounts, Intervention, InterventionKind, Judge, Pending, Question,
};
use crate::{Environment, Evaluator, MdpError, Rng, Transition};

/// What one event of the machine borrows.
pub struct World<'a> {
    /// The environment.
    pub env: &'a dyn Environment,
    /// The learner.
    pub learner: &'a mut dyn InstructedLearner,
    /// The judge of the greedy policy (the same one at every event).
    pub evaluator: &'a Evaluator,
    /// The run's random generator (the environment's and the learner's draws).
    pub rng: &'a mut Rng,
}

/// Where the loop stands.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LoopPhase {
    /// Paused before a step, the instructor asked ([`InstructionLoop::view`]; with the agent's
    /// initiative, about [`InstructionLoop::question`]): give inputs (at most one of each kind;
    /// with the agent's initiative, one of the kind asked for), then [`InstructionLoop::step`]
    /// (without an input, a question counts as declined).
    Paused,
    /// Paused after an episode's last step, the instructor asked: only a reward for that step is
    /// taken, then `step` ends the episode (and starts the next).
    EpisodeOver,
    /// The instructor is not asked (its interaction budget is spent, or the learner has the
    /// initiative and asks nothing now): `step` runs the world on.
    Unattended,
    /// The step budget is spent, or the run was stopped: nothing more is taken.
    Done,
}

/// Why an input was not taken (the machine is unchanged).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum InputRefused {
    /// The instructor's interaction budget is spent.
    #[error("the interaction budget of {budget} is spent")]
    BudgetSpent {
        /// The budget.
        budget: usize,
    },
    /// The world is not paused for the instructor now.
    #[error("the instructor is not asked now ({phase:?})")]
    NotAsked {
        /// The phase.
        phase: LoopPhase,
    },
    /// After an episode's last step only a reward for it is taken.
    #[error("the episode just ended: only a reward for its last step is taken")]
    OnlyReward,
    /// An input of this kind was already given at this pause.
    #[error("one input of each kind per pause")]
    Repeated(InterventionKind),
    /// The input's value is out of range (the error says which).
    #[error(transparent)]
    Invalid(MdpError),
}

/// What the instructor gave at the current pause.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
struct PauseInputs {
    reward: Option<f64>,
    action: Option<usize>,
    cluster: Option<ClusterId>,
}

/// What one [`InstructionLoop::step`] did.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Stepped {
    /// The step the world took, if it moved (it does not when the step only closes an episode's
    /// last pause).
    pub transition: Option<Transition>,
    /// Whether an episode ended (the caller tells its instructor).
    pub episode_ended: bool,
}

/// The paused-world loop of chapter 4, steppable (module doc; the rules are the parent module's).
#[derive(Clone)]
pub struct InstructionLoop {
    config: InstructionConfig,
    judge: Judge,
    out: InstructionOutcome,
    phase: LoopPhase,
    state: usize,
    proposed: usize,
    episode_step: usize,
    pending: Option<Pending>,
    active_cluster: Option<ClusterId>,
    inputs: PauseInputs,
    /// Whether the instructor gave an input at this pause (the pause it made counts once).
    pause_used: bool,
    /// The learner's question at this pause (agent initiative).
    question: Option<Question>,
    /// `asked_about[s * n_actions + a]`: the learner already asked about (s, a) (agent
    /// initiative; empty otherwise).
    asked_about: Vec<bool>,
    n_actions: usize,
}

impl std::fmt::Debug for InstructionLoop {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("InstructionLoop")
            .field("phase", &self.phase)
            .field("state", &self.state)
            .field("steps", &self.out.steps)
            .finish_non_exhaustive()
    }
}

impl InstructionLoop {
    /// Checks the configuration, judges the learner's greedy policy before any step, starts the
    /// first episode and pauses before its first step (or runs unattended).
    ///
    /// # Errors
    /// A bad configuration; a proposed action out of range; a greedy policy of the wrong size.
    pub fn start(config: &InstructionConfig, world: &mut World<'_>) -> Result<Self, MdpError> {
        config.check()?;
        let mut judge = Judge::new(world.evaluator);
        let first = judge.judge(world.evaluator, world.learner.greedy_policy())?;
        let (optimal, fraction) = (first.report.optimal, first.report.fraction_optimal);
        let out = InstructionOutcome {
            steps: 0,
            episodes: 1,
            collisions: 0,
            interactions: InteractionCounts::default(),
            pauses: 0,
            overrides: 0,
            unattached_rewards: 0,
            budget_spent_at: None,
            steps_to_optimal: optimal.then_some(0),
            collisions_to_optimal: optimal.then_some(0),
            interactions_to_optimal: optimal.then_some(InteractionCounts::default()),
            optimal_at_start: optimal,
            initial_fraction_optimal: fraction,
            final_fraction_optimal: fraction,
            records: vec![CheckRecord {
                step: 0,
                collisions: 0,
                interactions: 0,
                counts: InteractionCounts::default(),
                human_effort: 0,
                fraction_optimal: fraction,
                optimal,
                mean_regret: first.report.mean_regret,
                worst_loss: first.worst_loss,
            }],
            evaluations: judge.evaluations,
            instructor_pauses: 0,
            questions: 0,
            declined: 0,
            human_effort_to_optimal: optimal.then_some(0),
        };
        let state = world.env.reset(world.rng);
        let mut machine = Self {
            config: config.clone(),
            judge,
            out,
            phase: LoopPhase::Unattended,
            state,
            proposed: 0,
            episode_step: 0,
            pending: None,
            active_cluster: None,
            inputs: PauseInputs::default(),
            pause_used: false,
            question: None,
            asked_about: match config.initiative {
                Initiative::Agent(_) => vec![false; world.env.n_states() * world.env.n_actions()],
                Initiative::Instructor => Vec::new(),
            },
            n_actions: world.env.n_actions(),
        };
        machine.before_step(world)?;
        Ok(machine)
    }

    /// The phase.
    pub fn phase(&self) -> LoopPhase {
        self.phase
    }

    /// The configuration.
    pub fn config(&self) -> &InstructionConfig {
        &self.config
    }

    /// The current state.
    pub fn state(&self) -> usize {
        self.state
    }

    /// The learner's proposed action in the current state.
    pub fn proposed_action(&self) -> usize {
        self.proposed
    }

    /// The step that led here in this episode and is not yet handed to the learner (what a
    /// reward judges).
    pub fn previous(&self) -> Option<Transition> {
        self.pending.map(|p| p.transition)
    }

    /// The cluster new states join, if one is active.
    pub fn active_cluster(&self) -> Option<ClusterId> {
        self.active_cluster
    }

    /// The run so far: counters, `steps_to_optimal` and the checks (complete once
    /// [`LoopPhase::Done`]).
    pub fn outcome(&self) -> &InstructionOutcome {
        &self.out
    }

    /// The run's result.
    pub fn into_outcome(self) -> InstructionOutcome {
        self.out
    }

    /// The learner's question at this pause, if it has the initiative and asks.
    pub fn question(&self) -> Option<Question> {
        self.question
    }

    /// What the instructor sees, while the world is paused for it.
    pub fn view(&self) -> Option<InstructionView> {
        matches!(self.phase, LoopPhase::Paused | LoopPhase::EpisodeOver).then(|| InstructionView {
            state: self.state,
            proposed_action: self.proposed,
            previous: self.previous(),
            step: self.out.steps,
            episode_step: self.episode_step,
            interactions: self.out.interactions.total(),
            active_cluster: self.active_cluster,
        })
    }

    fn budget_left(&self) -> bool {
        self.config.interaction_budget.is_none_or(|b| self.out.interactions.total() < b)
    }

    /// Whether an input of `kind` would be taken now (its value aside).
    ///
    /// # Errors
    /// Why not (see [`InputRefused`]).
    pub fn takes(&self, kind: InterventionKind) -> Result<(), InputRefused> {
        if self.phase == LoopPhase::Done {
            return Err(InputRefused::NotAsked { phase: self.phase });
        }
        if let Some(budget) = self.config.interaction_budget.filter(|_| !self.budget_left()) {
            return Err(InputRefused::BudgetSpent { budget });
        }
        if self.phase == LoopPhase::Unattended {
            return Err(InputRefused::NotAsked { phase: self.phase });
        }
        if self.config.initiative != Initiative::Instructor && self.question.is_none_or(|q| q.kind != kind) {
            return Err(InputRefused::NotAsked { phase: self.phase });
        }
        if self.phase == LoopPhase::EpisodeOver && kind != InterventionKind::Reward {
            return Err(InputRefused::OnlyReward);
        }
        let given = match kind {
            InterventionKind::Reward => self.inputs.reward.is_some(),
            InterventionKind::Action => self.inputs.action.is_some(),
            InterventionKind::Cluster => self.inputs.cluster.is_some(),
        };
        if given {
            return Err(InputRefused::Repeated(kind));
        }
        Ok(())
    }

    /// Takes one input at the current pause and counts it (parent module doc, step 2): a reward
    /// judges the previous step (counted but ignored when there is none), an action replaces
    /// the proposed one, a cluster becomes the active one.
    ///
    /// # Errors
    /// See [`Self::takes`]; a non-finite reward, an action out of range, a cluster id
    /// `>= max_clusters` ([`InputRefused::Invalid`]). A refused input changes nothing.
    pub fn give(&mut self, env: &dyn Environment, given: Intervention) -> Result<(), InputRefused> {
        self.takes(given.kind())?;
        match given {
            Intervention::Reward(r) => {
                if !r.is_finite() {
                    return Err(InputRefused::Invalid(MdpError::BadParameter {
                        name: "human reward",
                        value: r.to_string(),
                        expected: "a finite number: check the instructor's input",
                    }));
                }
                if self.pending.is_some() {
                    self.inputs.reward = Some(r);
                } else {
                    self.out.unattached_rewards += 1;
                }
            }
            Intervention::Action(a) => {
                env.check(self.state, a).map_err(InputRefused::Invalid)?;
                self.inputs.action = Some(a);
            }
            Intervention::Cluster(c) => {
                if c >= self.config.max_clusters {
                    return Err(InputRefused::Invalid(MdpError::BadParameter {
                        name: "cluster id",
                        value: c.to_string(),
                        expected:
                            "an id below max_clusters: raise InstructionConfig::max_clusters or name fewer clusters",
                    }));
                }
                self.inputs.cluster = Some(c);
                self.active_cluster = Some(c);
            }
        }
        self.out.interactions.add(given.kind());
        if !self.pause_used && self.config.initiative == Initiative::Instructor {
            self.out.instructor_pauses += 1;
        }
        self.pause_used = true;
        if self.config.interaction_budget == Some(self.out.interactions.total()) {
            self.out.budget_spent_at = Some(self.out.steps);
        }
        Ok(())
    }

    /// Moves on: from a pause before a step (or unattended), the step runs with the inputs given
    /// (parent module doc, steps 3 to 5); from the pause after an episode's last step, the
    /// episode ends with the reward given, the greedy policy is checked if due and the next
    /// episode starts. Does nothing once [`LoopPhase::Done`].
    ///
    /// # Errors
    /// A proposed action out of range; a greedy policy of the wrong size.
    pub fn step(&mut self, world: &mut World<'_>) -> Result<Stepped, MdpError> {
        match self.phase {
            LoopPhase::Done => Ok(Stepped { transition: None, episode_ended: false }),
            LoopPhase::EpisodeOver => {
                let inputs = self.close_pause();
                if let Some(p) = self.pending.take() {
                    hand_over(world.learner, p, inputs.reward, true, &self.config);
                }
                self.end_episode(world)?;
                Ok(Stepped { transition: None, episode_ended: true })
            }
            LoopPhase::Paused | LoopPhase::Unattended => {
                let asked = self.previous_judged();
                let inputs = self.close_pause();
                if let Some(p) = self.pending.take() {
                    hand_over(world.learner, p, inputs.reward, asked, &self.config);
                }
                if let Some(c) = self.active_cluster {
                    world.learner.link(self.state, c, inputs.cluster.is_some());
                }
                let action = inputs.action.unwrap_or(self.proposed);
                let unsure = self.config.initiative == Initiative::Agent(InterventionKind::Reward)
                    && world.learner.unsure(self.state, action);
                let transition = world.env.step(self.state, action, world.rng);
                self.out.steps += 1;
                self.episode_step += 1;
                if action != self.proposed {
                    self.out.overrides += 1;
                }
                if self.config.is_collision.as_ref().is_some_and(|f| f(&transition)) {
                    self.out.collisions += 1;
                }
                self.pending = Some(Pending {
                    transition,
                    proposed_action: self.proposed,
                    overridden: action != self.proposed,
                    unsure,
                });
                self.state = transition.next_state;
                let episode_over = transition.terminal || self.episode_step >= self.config.horizon;
                let run_over = self.out.steps >= self.config.max_steps;
                if !(episode_over || run_over) {
                    self.check_if_due(world, false)?;
                    self.before_step(world)?;
                    return Ok(Stepped { transition: Some(transition), episode_ended: false });
                }
                let last_pause = self.budget_left()
                    && match self.config.initiative {
                        Initiative::Instructor => true,
                        Initiative::Agent(_) => self.reward_question(),
                    };
                if last_pause {
                    // The last pause of the episode: the instructor may judge its last step.
                    self.proposed = world.learner.propose(self.state, world.rng);
                    world.env.check(self.state, self.proposed)?;
                    self.out.pauses += 1;
                    self.phase = LoopPhase::EpisodeOver;
                    return Ok(Stepped { transition: Some(transition), episode_ended: false });
                }
                if let Some(p) = self.pending.take() {
                    hand_over(world.learner, p, None, false, &self.config);
                }
                self.end_episode(world)?;
                Ok(Stepped { transition: Some(transition), episode_ended: true })
            }
        }
    }

    /// Ends the run now (a person who stops early): the last step is handed over with the
    /// reward given at this pause, the episode ends and the greedy policy is judged a last time.
    ///
    /// # Errors
    /// A greedy policy of the wrong size.
    pub fn stop(&mut self, world: &mut World<'_>) -> Result<(), MdpError> {
        if self.phase == LoopPhase::Done {
            return Ok(());
        }
        let asked = self.phase == LoopPhase::EpisodeOver || self.previous_judged();
        let inputs = self.close_pause();
        if let Some(p) = self.pending.take() {
            hand_over(world.learner, p, inputs.reward, asked, &self.config);
        }
        world.learner.end_episode();
        self.phase = LoopPhase::Done;
        self.check_if_due(world, true)
    }

    /// Whether the instructor was asked about the previous step at this pause: always when it
    /// watches (its initiative), only through a question for a reward otherwise.
    fn previous_judged(&self) -> bool {
        match self.config.initiative {
            Initiative::Instructor => self.phase == LoopPhase::Paused,
            Initiative::Agent(_) => self.question.is_some_and(|q| q.kind == InterventionKind::Reward),
        }
    }

    /// Takes the inputs of the pause that closes; a question without one was declined.
    fn close_pause(&mut self) -> PauseInputs {
        let inputs = std::mem::take(&mut self.inputs);
        if self.question.take().is_some() && !self.pause_used {
            self.out.declined += 1;
        }
        self.pause_used = false;
        inputs
    }

    /// Asks about `(state, action)` unless the learner asked about it before: the question of
    /// this pause, counted.
    fn ask(&mut self, kind: InterventionKind, state: usize, action: usize) -> bool {
        let slot = &mut self.asked_about[state * self.n_actions + action];
        if std::mem::replace(slot, true) {
            return false;
        }
        self.question = Some(Question { kind, state, action });
        self.out.questions += 1;
        true
    }

    /// Asks for a reward for the step just taken if the learner was unsure of it.
    fn reward_question(&mut self) -> bool {
        match self.pending {
            Some(p) if p.unsure => self.ask(InterventionKind::Reward, p.transition.state, p.transition.action),
            _ => false,
        }
    }

    /// The end of an episode: the learner is told, the greedy policy checked if due, and the next
    /// episode starts (or the run is done).
    fn end_episode(&mut self, world: &mut World<'_>) -> Result<(), MdpError> {
        world.learner.end_episode();
        let run_over = self.out.steps >= self.config.max_steps;
        self.check_if_due(world, run_over)?;
        if run_over {
            self.phase = LoopPhase::Done;
            return Ok(());
        }
        self.state = world.env.reset(world.rng);
        self.episode_step = 0;
        self.active_cluster = None;
        self.out.episodes += 1;
        self.before_step(world)
    }

    /// Judges the greedy policy every `check_every` steps (and when `now`).
    fn check_if_due(&mut self, world: &mut World<'_>, now: bool) -> Result<(), MdpError> {
        if now || self.out.steps.is_multiple_of(self.config.check_every) {
            let report = self.judge.judge(world.evaluator, world.learner.greedy_policy())?;
            record(&mut self.out, &report);
            self.out.evaluations = self.judge.evaluations;
        }
        Ok(())
    }

    /// The learner proposes; the world pauses for the instructor unless its budget is spent.
    fn before_step(&mut self, world: &mut World<'_>) -> Result<(), MdpError> {
        self.proposed = world.learner.propose(self.state, world.rng);
        world.env.check(self.state, self.proposed)?;
        if !self.budget_left() {
            // The instructor is gone: nobody names clusters any more, so no state joins one.
            self.active_cluster = None;
            self.phase = LoopPhase::Unattended;
            return Ok(());
        }
        let pause = match self.config.initiative {
            Initiative::Instructor => true,
            Initiative::Agent(InterventionKind::Action) => {
                world.learner.unsure(self.state, self.proposed)
                    && self.ask(InterventionKind::Action, self.state, self.proposed)
            }
            Initiative::Agent(_) => self.reward_question(),
        };
        if pause {
            self.out.pauses += 1;
            self.phase = LoopPhase::Paused;
        } else {
            self.phase = LoopPhase::Unattended;
        }
        Ok(())
    }
}
