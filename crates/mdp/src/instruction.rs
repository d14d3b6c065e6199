//! The instruction protocol of thesis chapter 4: while the world is paused an instructor may
//! give a reward (motivational), an action (directive) or a cluster label (associative), and
//! the learner takes it into account before the world moves on.
//!
//! This module holds the vocabulary ([`Intervention`], [`InstructionView`], the [`Instructor`]
//! and [`InstructedLearner`] traits) and the loop, which counts steps, collisions and
//! interactions by kind and measures `steps_to_optimal` with the one definition of DESIGN
//! section 5 (the same as [`crate::apprenticeship`]). The loop is a state machine,
//! [`InstructionLoop`] (`machine.rs`: one event in, an input at a pause or "move on", its phase
//! out), which owns every rule below; [`run`] drives it with a simulated [`Instructor`], and the
//! studio's session (help-teach) drives the same machine with a person's inputs. Simulated
//! instructors live in help-teach, the learners in help-rl.
//!
//! # One step of the loop
//! 1. The learner proposes an action for the current state ([`InstructedLearner::propose`]).
//! 2. The world pauses: unless the interaction budget is spent, the instructor sees an
//!    [`InstructionView`] (the state, the proposed action, the previous transition) and may
//!    intervene. A [`Intervention::Reward`] is the human's judgement of the *previous*
//!    transition (the action just taken; an instructor who judges early or late still attaches
//!    its reward there); [`Intervention::Action`] replaces the proposed action;
//!    [`Intervention::Cluster`] makes that cluster the active one (continuous clustering, thesis
//!    section 4.3.3: every following state joins it until another is named).
//! 3. The previous transition is handed to the learner ([`InstructedLearner::learn`]) with the
//!    reward it should learn from: the human's if one was given, else the environment's
//!    ([`RewardSource::Environment`]) or the default human reward of 0
//!    ([`RewardSource::Instructor`], the motivational setting: "for all states where the human
//!    does not provide reinforcement, the agent receives a default reward of 0").
//! 4. If a cluster is active the current state is linked to it ([`InstructedLearner::link`]).
//! 5. The chosen action is executed; the step and a collision (if the configured test says so)
//!    are counted.
//!
//! # When the budget is spent
//! Once the instructor has given `interaction_budget` inputs it is no longer asked, and a real
//! study would have the person leave the room. Two things then change, so that spending the
//! budget never destroys what was learned:
//! - under [`RewardSource::Instructor`] a step nobody judged has *no* reward: the default human
//!   reward of 0 means "the instructor watched and said nothing", which is no longer true. Such
//!   steps are not handed to the learner at all (it keeps acting on what it learned from the
//!   rewards already given, including their carry-over by feature configuration). Handing them
//!   over with reward 0, as an earlier version did, made Q-learning wash every punishment out
//!   (all targets 0) and lose the optimal policy it had reached. Under
//!   [`RewardSource::Environment`] the environment's reward is still there and every step is
//!   learned from, with `instructor_asked = false`;
//! - no cluster is active any more: continuous clustering links a state to the active cluster
//!   only because the instructor is watching and would name another when it stops fitting, so
//!   after the budget no state joins a cluster (states keep the links they have). Otherwise
//!   every later state would join the last cluster named, merging all of them.
//!
//! When an episode ends (a terminal step, the horizon, or the end of the budget) the world
//! pauses once more so the instructor can judge the last step (only a reward is taken then).
//! The learner's greedy policy is judged exactly by the [`Evaluator`] every `check_every` steps
//! (and before the first step and after the last).
//!
//! # No early stop
//! The loop always spends the whole step budget. `steps_to_optimal` is the step after which the
//! greedy policy was optimal at *every* later check (DESIGN section 5: "stays so for the rest of
//! the run"); stopping a run some steps after the first optimal check would hide a later relapse
//! (Q-learning with the associative instructor on the highway: a median of 4,650 steps to
//! optimal with a stop 2,000 steps after it, 27,375 over the whole 30,000-step run, 6 seeds).
//! Because that definition moves with the budget for a learner that relapses late,
//! [`stable_optimum`] gives the budget-free one from the records: the first check after which the
//! policy stayed optimal for a stated window, with the relapses that followed and the share of the
//! remaining steps spent optimal (each record's `worst_loss` lets it judge at another accuracy).
//! Full runs stay cheap because a check reuses the last report when the greedy policy has not
//! changed in any state it can reach from the evaluation set (the report cannot differ then;
//! see `Judge`).

mod machine;

pub use machine::{InputRefused, InstructionLoop, LoopPhase, Stepped, World};

use crate::{Environment, Evaluator, MdpError, Policy, PolicyReport, Rng, Transition};
use std::fmt;
use std::sync::Arc;

/// The label of an associative instructor's cluster, below [`InstructionConfig::max_clusters`].
pub type ClusterId = usize;

/// One input of an instructor while the world is paused.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Intervention {
    /// Motivational: a scalar judgement of the previous transition (negative punishes, positive
    /// praises). Must be finite.
    Reward(f64),
    /// Directive: the action to take now instead of the proposed one.
    Action(usize),
    /// Associative: the cluster the current state, and every following one until another cluster
    /// is named, belongs to.
    Cluster(ClusterId),
}

impl Intervention {
    /// Which kind of input this is.
    pub fn kind(&self) -> InterventionKind {
        match self {
            Intervention::Reward(_) => InterventionKind::Reward,
            Intervention::Action(_) => InterventionKind::Action,
            Intervention::Cluster(_) => InterventionKind::Cluster,
        }
    }
}

/// The three kinds of human input of chapter 4.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum InterventionKind {
    /// Motivational rewards.
    Reward,
    /// Directive actions.
    Action,
    /// Associative cluster labels.
    Cluster,
}

/// What the instructor sees while the world is paused.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct InstructionView {
    /// The current state.
    pub state: usize,
    /// The action the learner is about to take (what a directive instructor may override).
    pub proposed_action: usize,
    /// The transition that led here in this episode (its reward is the environment's), `None`
    /// at the start of an episode. A motivational reward is attached to it.
    pub previous: Option<Transition>,
    /// The learner's steps so far (this one not included).
    pub step: usize,
    /// Steps so far in this episode.
    pub episode_step: usize,
    /// Interactions so far, all kinds.
    pub interactions: usize,
    /// The cluster new states currently join, if one has been named this episode.
    pub active_cluster: Option<ClusterId>,
}

/// An instructor of the paused-world protocol (thesis section 4.2.3): simulated in help-teach,
/// or a person through the studio.
pub trait Instructor {
    /// Looks at the paused world and maybe intervenes.
    fn intervene(&mut self, view: &InstructionView, rng: &mut Rng) -> Option<Intervention>;

    /// Answers the learner's question (agent initiative, [`Initiative::Agent`]), or declines
    /// (`None`). The default answers as the instructor would intervene at that pause: a
    /// directive instructor asked about a bad proposal gives the action to take, and declines
    /// when the proposal is fine; a motivational one asked about the last step judges it.
    fn answer(&mut self, question: &Question, view: &InstructionView, rng: &mut Rng) -> Option<Intervention> {
        let _ = question;
        self.intervene(view, rng)
    }

    /// Called when an episode ends, so an instructor can forget what it remembered of it.
    fn end_episode(&mut self) {}
}

/// The absent instructor of autonomous learning: it never intervenes.
#[derive(Debug, Clone, Copy, Default)]
pub struct NoInstructor;

impl Instructor for NoInstructor {
    fn intervene(&mut self, _view: &InstructionView, _rng: &mut Rng) -> Option<Intervention> {
        None
    }
}

/// One step of experience as the loop hands it to the learner.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct InstructedStep {
    /// The transition of the action actually taken; its `reward` is the one to learn from
    /// (the human's, the environment's or the default; see [`RewardSource`]).
    pub transition: Transition,
    /// The human's reward for this step, if one was given (also in `transition.reward`).
    pub human_reward: Option<f64>,
    /// Whether the instructor was asked about this step's reward (the budget was not spent), so
    /// that silence means "nothing to say". Under [`RewardSource::Instructor`] the loop hands
    /// over only steps the instructor was asked about (module doc, "When the budget is spent").
    pub instructor_asked: bool,
    /// The action the learner had proposed.
    pub proposed_action: usize,
    /// Whether a directive instructor replaced it (`transition.action` is the instructor's).
    pub overridden: bool,
}

/// A learner the instruction loop can drive. The loop validates everything it passes on
/// (indices in range, finite rewards, cluster ids below the configured maximum), so these methods
/// cannot fail.
pub trait InstructedLearner {
    /// The action the learner would take in `state` (it may explore).
    fn propose(&mut self, state: usize, rng: &mut Rng) -> usize;

    /// Learns from one step (see [`InstructedStep`]).
    fn learn(&mut self, step: &InstructedStep);

    /// Links `state` to `cluster`; `named` is true when the instructor named the cluster in this
    /// very state, false when the state joined the active cluster (continuous clustering).
    fn link(&mut self, state: usize, cluster: ClusterId, named: bool);

    /// Called when an episode ends (after the last `learn`).
    fn end_episode(&mut self) {}

    /// The policy the learner would follow without exploring, one action per state.
    fn greedy_policy(&self) -> Policy;

    /// Whether the learner is unsure of taking `action` in `state`, so that, when it has the
    /// initiative ([`Initiative::Agent`]), it asks the instructor about it. The default is never.
    fn unsure(&self, state: usize, action: usize) -> bool {
        let _ = (state, action);
        false
    }
}

/// Who pauses the world.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Initiative {
    /// The thesis's protocol: the instructor watches every step and pauses the world when it
    /// wants to give an input.
    #[default]
    Instructor,
    /// The learner pauses the world and asks for an input of this kind where it is unsure
    /// ([`InstructedLearner::unsure`]): for an action before a step it is unsure of, or for a
    /// reward after one. The instructor answers or declines ([`Instructor::answer`]) and watches
    /// nothing else: a step nobody was asked about is unjudged, as after the interaction budget.
    /// Each (state, action) is asked about at most once.
    Agent(InterventionKind),
}

/// A question of the learner (agent initiative).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Question {
    /// What it asks for: an action to take now, or a reward for its last step.
    pub kind: InterventionKind,
    /// The state it is unsure of (for a reward, the state of the step just taken).
    pub state: usize,
    /// The action it is unsure of (the proposed one, or the one just taken).
    pub action: usize,
}

/// Where the reward a learner learns from comes from when the instructor gives none.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum RewardSource {
    /// The environment's reward (directive and associative instruction). A human reward, when
    /// given, still replaces it for that step.
    #[default]
    Environment,
    /// The instructor is the reward function (motivational instruction, thesis eq. 4.3): the
    /// environment's reward is hidden and a step without a human reward is worth
    /// [`InstructionConfig::default_human_reward`].
    Instructor,
}

/// A test that says whether a transition was a collision (domain-provided, e.g. the highway's
/// `is_collision`), so help-mdp stays domain-agnostic.
pub type CollisionTest = Arc<dyn Fn(&Transition) -> bool + Send + Sync>;

/// The instruction loop's settings. Build with [`InstructionConfig::new`] and adjust fields.
#[derive(Clone)]
pub struct InstructionConfig {
    /// The learner's step budget (required, >= 1).
    pub max_steps: usize,
    /// Steps per episode before the environment is reset (default `usize::MAX`: one continuing
    /// drive; terminal transitions also end an episode).
    pub horizon: usize,
    /// Judge the greedy policy every this many steps (default 100, >= 1).
    pub check_every: usize,
    /// After this many interactions the instructor is no longer asked (default `None`: no
    /// limit). `Some(0)` is refused: use [`NoInstructor`] for autonomous learning.
    pub interaction_budget: Option<usize>,
    /// Where the reward comes from (default [`RewardSource::Environment`]).
    pub reward_source: RewardSource,
    /// The reward of a step without a human reward under [`RewardSource::Instructor`]
    /// (default 0, finite).
    pub default_human_reward: f64,
    /// Cluster ids must be below this (default 16, >= 1).
    pub max_clusters: usize,
    /// Counts collisions (default `None`: none are counted).
    pub is_collision: Option<CollisionTest>,
    /// Who pauses the world (default [`Initiative::Instructor`], the thesis's protocol).
    pub initiative: Initiative,
}

impl fmt::Debug for InstructionConfig {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("InstructionConfig")
            .field("max_steps", &self.max_steps)
            .field("horizon", &self.horizon)
            .field("check_every", &self.check_every)
            .field("interaction_budget", &self.interaction_budget)
            .field("reward_source", &self.reward_source)
            .field("default_human_reward", &self.default_human_reward)
            .field("max_clusters", &self.max_clusters)
            .field("is_collision", &self.is_collision.as_ref().map(|_| "fn"))
            .field("initiative", &self.initiative)
            .finish()
    }
}

impl InstructionConfig {
    /// A budget of `max_steps` steps, everything else at its default.
    pub fn new(max_steps: usize) -> Self {
        Self {
            max_steps,
            horizon: usize::MAX,
            check_every: 100,
            interaction_budget: None,
            reward_source: RewardSource::Environment,
            default_human_reward: 0.0,
            max_clusters: 16,
            is_collision: None,
            initiative: Initiative::Instructor,
        }
    }

    /// Checks every rule: max_steps, horizon, check_every and max_clusters >= 1, a budget of at
    /// least 1 if any, a finite default reward.
    pub fn check(&self) -> Result<(), MdpError> {
        for (name, value) in [
            ("max_steps", self.max_steps),
            ("horizon", self.horizon),
            ("check_every", self.check_every),
            ("max_clusters", self.max_clusters),
        ] {
            if value == 0 {
                return Err(MdpError::BadParameter { name, value: "0".into(), expected: "at least 1" });
            }
        }
        if self.interaction_budget == Some(0) {
            return Err(MdpError::BadParameter {
                name: "interaction_budget",
                value: "0".into(),
                expected: "at least 1, or none for no limit; use NoInstructor to learn without an instructor",
            });
        }
        if self.initiative == Initiative::Agent(InterventionKind::Cluster) {
            return Err(MdpError::BadParameter {
                name: "initiative",
                value: "agent asking for clusters".into(),
                expected:
                    "an agent that asks for actions or rewards; clusters are named on the instructor's initiative",
            });
        }
        if !self.default_human_reward.is_finite() {
            return Err(MdpError::BadParameter {
                name: "default_human_reward",
                value: self.default_human_reward.to_string(),
                expected: "a finite number, normally 0",
            });
        }
        Ok(())
    }
}

/// Interactions counted by kind.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct InteractionCounts {
    /// Motivational rewards.
    pub rewards: usize,
    /// Directive actions.
    pub actions: usize,
    /// Associative cluster labels.
    pub clusters: usize,
}

impl InteractionCounts {
    /// All interactions.
    pub fn total(&self) -> usize {
        self.rewards + self.actions + self.clusters
    }

    fn add(&mut self, kind: InterventionKind) {
        match kind {
            InterventionKind::Reward => self.rewards += 1,
            InterventionKind::Action => self.actions += 1,
            InterventionKind::Cluster => self.clusters += 1,
        }
    }
}

/// Where the run stood at one check of the greedy policy.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CheckRecord {
    /// Steps so far.
    pub step: usize,
    /// Collisions so far.
    pub collisions: usize,
    /// Interactions so far, all kinds.
    pub interactions: usize,
    /// Interactions so far, by kind.
    pub counts: InteractionCounts,
    /// Human effort so far ([`InstructionOutcome::human_effort`]).
    pub human_effort: usize,
    /// Fraction of the evaluation set where the greedy policy is epsilon-optimal.
    pub fraction_optimal: f64,
    /// Whether it is optimal on the whole set.
    pub optimal: bool,
    /// The mean over the set of V^pi(s) - V*(s): the value the greedy policy loses (0 when
    /// optimal; graded where `fraction_optimal` is all or nothing, as on the continuing highway).
    pub mean_regret: f64,
    /// The largest loss over the set, max of V*(s) - V^pi(s) (infinite where a value is): the
    /// policy is optimal at any accuracy at least this, so one run tells how `steps_to_optimal`
    /// moves with the evaluator's epsilon ([`stable_optimum`] at another accuracy).
    pub worst_loss: f64,
}

/// The result of a whole run.
#[derive(Debug, Clone, PartialEq)]
pub struct InstructionOutcome {
    /// The learner's steps.
    pub steps: usize,
    /// Episodes started.
    pub episodes: usize,
    /// Collisions (0 without a collision test).
    pub collisions: usize,
    /// Interactions by kind.
    pub interactions: InteractionCounts,
    /// Steps at which the instructor was asked.
    pub pauses: usize,
    /// Steps whose action a directive instructor changed (an `Action` equal to the proposed one
    /// counts as an interaction but not as an override).
    pub overrides: usize,
    /// Rewards given when there was no previous transition to attach them to (counted as
    /// interactions, otherwise ignored).
    pub unattached_rewards: usize,
    /// The step at which the interaction budget ran out, if it did.
    pub budget_spent_at: Option<usize>,
    /// The steps after which the greedy policy was optimal at every check to the end of the run;
    /// `None` if it was not optimal at the end.
    pub steps_to_optimal: Option<usize>,
    /// Collisions by that point.
    pub collisions_to_optimal: Option<usize>,
    /// Interactions by that point.
    pub interactions_to_optimal: Option<InteractionCounts>,
    /// Whether the greedy policy was optimal before any step.
    pub optimal_at_start: bool,
    /// Fraction of the evaluation set where the greedy policy was epsilon-optimal before any step.
    pub initial_fraction_optimal: f64,
    /// The same after the last step.
    pub final_fraction_optimal: f64,
    /// One record per check (the one before the first step included).
    pub records: Vec<CheckRecord>,
    /// Checks that evaluated the greedy policy in full; the others reused the last report
    /// because the policy had not changed anywhere it can reach from the evaluation set.
    pub evaluations: usize,
    /// Pauses the instructor made: pauses, on its own initiative, at which it gave at least one
    /// input (a simulated instructor is offered every step; only the pauses it used count).
    pub instructor_pauses: usize,
    /// Questions the learner asked (agent initiative), answered or declined.
    pub questions: usize,
    /// Questions the instructor declined.
    pub declined: usize,
    /// Human effort (DESIGN section 5) by the point of `steps_to_optimal`.
    pub human_effort_to_optimal: Option<usize>,
}

impl InstructionOutcome {
    /// Every human input counted once, whoever started it (DESIGN section 5): each pause the
    /// instructor made, each reward, action or cluster given, each question asked (answered or
    /// declined). A question answered with an action costs two, as a pause with an action does.
    pub fn human_effort(&self) -> usize {
        self.instructor_pauses + self.interactions.total() + self.questions
    }
}

/// The step taken but not yet handed to the learner (it waits for the instructor's judgement).
#[derive(Debug, Clone, Copy, PartialEq)]
struct Pending {
    transition: Transition,
    proposed_action: usize,
    overridden: bool,
    /// Whether the learner was unsure of the step's pair before taking it (agent initiative:
    /// it asks for a reward for it).
    unsure: bool,
}

/// Judges policies as the [`Evaluator`] would, cheaply. The report covers the evaluation set
/// only, and the values of its states depend only on the actions of the states the policy can
/// reach from them (through outcomes of positive probability). So:
/// - if the new policy takes the last judged one's action in every state it reaches from the set,
///   it reaches exactly the same states with the same actions, its values on the set are the
///   same, and so is the report: no evaluation at all (a greedy policy changes mostly where the
///   learner has just been, often off its own greedy path);
/// - otherwise, on a stochastic MDP with a discount below 1, the policy is evaluated on the states
///   it reaches only, by Gauss-Seidel sweeps to the same tolerance as
///   [`crate::evaluate_policy`] (1e-12), starting from the values of the last evaluation (any
///   start converges to the same fixed point; a policy that changed in a few states starts
///   close to it). Deterministic MDPs and a discount of 1 (improper policies) go to the
///   evaluator itself.
///
/// The judge keeps no reference to the evaluator (so a steppable loop can own it); every call
/// must pass the same one.
#[derive(Debug, Clone)]
pub(crate) struct Judge {
    last: Option<(Policy, Judged)>,
    /// Evaluations run (the other checks reused the last report).
    pub(crate) evaluations: usize,
    seen: Vec<bool>,
    stack: Vec<usize>,
    /// The states the policy being evaluated reaches, in the order found.
    order: Vec<usize>,
    /// The values of the last evaluation on its reachable states (0 elsewhere).
    values: Vec<f64>,
}

/// One judgement: the evaluator's report and the largest loss over its set.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Judged {
    pub(crate) report: PolicyReport,
    pub(crate) worst_loss: f64,
}

impl Judged {
    fn of(evaluator: &Evaluator, values: &[f64]) -> Self {
        let optimal = evaluator.optimal_values();
        let worst_loss = evaluator
            .states()
            .iter()
            .map(|&s| {
                let v = values.get(s).copied().unwrap_or(f64::NEG_INFINITY);
                if v.is_nan() {
                    f64::INFINITY
                } else {
                    optimal[s] - v
                }
            })
            .fold(0.0, f64::max);
        Self { report: evaluator.report(values), worst_loss }
    }
}

/// The residual at which a sweep counts as converged (as in [`crate::evaluate_policy`]).
const EVALUATION_TOLERANCE: f64 = 1e-12;
const MAX_SWEEPS: usize = 1_000_000;

impl Judge {
    pub(crate) fn new(evaluator: &Evaluator) -> Self {
        let n = evaluator.mdp().n_states();
        Self {
            last: None,
            evaluations: 0,
            seen: vec![false; n],
            stack: Vec::new(),
            order: Vec::new(),
            values: vec![0.0; n],
        }
    }

    pub(crate) fn judge(&mut self, evaluator: &Evaluator, policy: Policy) -> Result<Judged, MdpError> {
        if let Some((last, judged)) = self.last.take() {
            if !self.differs_where_reachable(evaluator, last.actions(), policy.actions()) {
                self.last = Some((policy, judged));
                return Ok(judged);
            }
        }
        let judged = self.evaluate(evaluator, &policy)?;
        self.evaluations += 1;
        self.last = Some((policy, judged));
        Ok(judged)
    }

    fn evaluate(&mut self, evaluator: &Evaluator, policy: &Policy) -> Result<Judged, MdpError> {
        let mdp = evaluator.mdp();
        let gamma = evaluator.gamma().get();
        if mdp.is_deterministic() || gamma >= 1.0 {
            return Ok(Judged::of(evaluator, &evaluator.reached_values(policy, &[])?));
        }
        policy.check_against(mdp)?;
        let actions = policy.actions();
        self.reach(evaluator, actions, None);
        let mut residual = f64::INFINITY;
        for _ in 0..MAX_SWEEPS {
            residual = 0.0;
            // Successors were found after their predecessors: back them up first.
            for &s in self.order.iter().rev() {
                let v = crate::solve::backup(mdp, &self.values, gamma, s, actions[s]);
                residual = residual.max((v - self.values[s]).abs());
                self.values[s] = v;
            }
            if residual <= EVALUATION_TOLERANCE {
                return Ok(Judged::of(evaluator, &self.values));
            }
        }
        Err(MdpError::NotConverged { what: "policy evaluation", sweeps: MAX_SWEEPS, residual, gamma })
    }

    /// Walks the states `new` reaches from the evaluation set into `order`; with `last`, stops at
    /// the first one where the two policies differ and returns whether there was one.
    fn reach(&mut self, evaluator: &Evaluator, new: &[usize], last: Option<&[usize]>) -> bool {
        let mdp = evaluator.mdp();
        self.seen.fill(false);
        self.stack.clear();
        self.order.clear();
        for &s in evaluator.states() {
            if !self.seen[s] {
                self.seen[s] = true;
                self.stack.push(s);
            }
        }
        while let Some(s) = self.stack.pop() {
            if last.is_some_and(|last| last[s] != new[s]) {
                return true;
            }
            self.order.push(s);
            for o in mdp.outcomes(s, new[s]) {
                if o.probability > 0.0 && !o.terminal && !self.seen[o.next_state] {
                    self.seen[o.next_state] = true;
                    self.stack.push(o.next_state);
                }
            }
        }
        false
    }

    /// Whether `new` takes another action than `last` in a state it reaches from the evaluation
    /// set (true for policies of another size, so that the evaluation reports the error).
    fn differs_where_reachable(&mut self, evaluator: &Evaluator, last: &[usize], new: &[usize]) -> bool {
        let mdp = evaluator.mdp();
        let n = mdp.n_states();
        if last.len() != n || new.len() != n || new.iter().any(|&a| a >= mdp.n_actions()) {
            return true;
        }
        self.reach(evaluator, new, Some(last))
    }
}

/// Runs the paused-world instruction loop (module doc) until the step budget is spent: a thin
/// driver of [`InstructionLoop`] that asks `instructor` at every pause and steps on.
///
/// # Errors
/// A bad configuration; a proposed or instructed action out of range; a non-finite human reward;
/// a cluster id `>= max_clusters`; a greedy policy of the wrong size.
pub fn run(
    env: &dyn Environment,
    learner: &mut dyn InstructedLearner,
    instructor: &mut dyn Instructor,
    evaluator: &Evaluator,
    config: &InstructionConfig,
    rng: &mut Rng,
) -> Result<InstructionOutcome, MdpError> {
    run_until(env, learner, instructor, evaluator, config, rng, &mut || true)
}

/// [`run`], stopped early as soon as `keep_going` returns false (asked before every step): the
/// outcome then holds what was measured so far. The Python binding stops a run this way when
/// Ctrl-C is pressed.
///
/// # Errors
/// Those of [`run`].
pub fn run_until(
    env: &dyn Environment,
    learner: &mut dyn InstructedLearner,
    instructor: &mut dyn Instructor,
    evaluator: &Evaluator,
    config: &InstructionConfig,
    rng: &mut Rng,
    keep_going: &mut dyn FnMut() -> bool,
) -> Result<InstructionOutcome, MdpError> {
    let mut world = World { env, learner, evaluator, rng };
    let mut machine = InstructionLoop::start(config, &mut world)?;
    while machine.phase() != LoopPhase::Done && keep_going() {
        if let Some(view) = machine.view() {
            let given = match machine.question() {
                Some(question) => instructor.answer(&question, &view, world.rng),
                None => instructor.intervene(&view, world.rng),
            };
            if let Some(given) = given {
                match machine.give(env, given) {
                    // After an episode's last step an action or a cluster has nothing to act on,
                    // and an answer of another kind than asked answers nothing: neither is
                    // applied nor counted (an unanswered question counts as declined).
                    Ok(()) | Err(InputRefused::OnlyReward | InputRefused::NotAsked { .. }) => {}
                    Err(InputRefused::Invalid(error)) => return Err(error),
                    Err(refused) => unreachable!("one input per pause, asked only with budget left: {refused}"),
                }
            }
        }
        if machine.step(&mut world)?.episode_ended {
            instructor.end_episode();
        }
    }
    Ok(machine.into_outcome())
}

/// When a run's greedy policy became optimal for good enough: the first check after which it was
/// optimal at every check for `window` steps, with what followed (relapses, time spent optimal).
/// Unlike [`InstructionOutcome::steps_to_optimal`] ("optimal at every later check"), it does not
/// depend on the budget beyond the window: a learner that relapses late keeps its first stable
/// optimum, and the relapses are counted instead.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StableOptimum {
    /// The check at which the window started (its steps, collisions, interactions, effort).
    pub at: CheckRecord,
    /// Times the policy went from optimal to not optimal after `at`.
    pub relapses: usize,
    /// The fraction of the steps from `at` to the end of the run during which the policy was
    /// optimal (each check's verdict holding until the next check; 1 when `at` is the end).
    pub fraction_after: f64,
}

/// The first stable optimum of `records` (checks in step order, as in
/// [`InstructionOutcome::records`]): a check optimal at every check within `window` steps after it,
/// the window ending within the run. `accuracy`: judge optimality as `worst_loss <= accuracy`
/// instead of each record's `optimal` (the evaluator's epsilon); `None` uses `optimal`. `None`
/// when no check qualifies (the run ended before a window fitted, or the policy kept relapsing).
pub fn stable_optimum(records: &[CheckRecord], window: usize, accuracy: Option<f64>) -> Option<StableOptimum> {
    let ok = |r: &CheckRecord| accuracy.map_or(r.optimal, |eps| r.worst_loss <= eps);
    let end = records.last()?.step;
    let mut i = 0;
    let first = loop {
        let r = records.get(i)?;
        if !ok(r) {
            i += 1;
            continue;
        }
        let window_end = r.step.checked_add(window)?;
        if window_end > end {
            return None;
        }
        let relapse = records[i..].iter().take_while(|later| later.step <= window_end).position(|later| !ok(later));
        match relapse {
            None => break i,
            Some(k) => i += k + 1,
        }
    };
    let after = &records[first..];
    let relapses = after.windows(2).filter(|w| ok(&w[0]) && !ok(&w[1])).count();
    let span = end - records[first].step;
    let optimal_steps: usize = after.windows(2).filter(|w| ok(&w[0])).map(|w| w[1].step - w[0].step).sum();
    let fraction_after = if span == 0 { 1.0 } else { optimal_steps as f64 / span as f64 };
    Some(StableOptimum { at: records[first], relapses, fraction_after })
}

/// Hands a step to the learner, unless nobody judged it while the instructor is the reward
/// function (module doc, "When the budget is spent"): such a step has no reward at all.
fn hand_over(
    learner: &mut dyn InstructedLearner,
    p: Pending,
    human_reward: Option<f64>,
    asked: bool,
    config: &InstructionConfig,
) {
    if asked || human_reward.is_some() || config.reward_source == RewardSource::Environment {
        learner.learn(&to_step(p, human_reward, asked, config));
    }
}

fn to_step(p: Pending, human_reward: Option<f64>, asked: bool, config: &InstructionConfig) -> InstructedStep {
    let reward = match (human_reward, config.reward_source) {
        (Some(r), _) => r,
        (None, RewardSource::Environment) => p.transition.reward,
        (None, RewardSource::Instructor) => config.default_human_reward,
    };
    InstructedStep {
        transition: Transition { reward, ..p.transition },
        human_reward,
        instructor_asked: asked,
        proposed_action: p.proposed_action,
        overridden: p.overridden,
    }
}

fn record(out: &mut InstructionOutcome, judged: &Judged) {
    let report = &judged.report;
    let (optimal, fraction) = (report.optimal, report.fraction_optimal);
    if !optimal {
        out.steps_to_optimal = None;
        out.collisions_to_optimal = None;
        out.interactions_to_optimal = None;
        out.human_effort_to_optimal = None;
    } else if out.steps_to_optimal.is_none() {
        out.steps_to_optimal = Some(out.steps);
        out.collisions_to_optimal = Some(out.collisions);
        out.interactions_to_optimal = Some(out.interactions);
        out.human_effort_to_optimal = Some(out.human_effort());
    }
    out.final_fraction_optimal = fraction;
    out.records.push(CheckRecord {
        step: out.steps,
        collisions: out.collisions,
        interactions: out.interactions.total(),
        counts: out.interactions,
        human_effort: out.human_effort(),
        fraction_optimal: fraction,
        optimal,
        mean_regret: report.mean_regret,
        worst_loss: judged.worst_loss,
    });
}

#[cfg(test)]
mod tests;
