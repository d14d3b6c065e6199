//! The model-based agent every apprenticeship learner here is: a [`ModelLearner`] (transitions
//! and rewards, KWIK or MBP) feeding help-rl's incremental [`OptimisticPlanner`], acting greedily.
//!
//! With a KWIK model whose unknown pairs stay unknown in the planner (worth Rmax/(1-gamma)) it
//! is an optimistic, autonomous explorer in the style of R-Max (the DOORmax agent); with an MBP
//! model, which predicts every pair, it is the MBP-Agent of thesis Algorithm 2 (Walsh,
//! Subramanian, Littman and Diuk 2010). The constructors for the case study's agents are in
//! `doormax`, `lock_model` and `stochastic_effects`.

use crate::greedy::check_sizes;
use crate::planner::check_tolerance;
use crate::{OptimisticPlanner, RlError};
use help_mdp::{Agent, Discount, Outcome, Policy, Rng, Trace, Transition};

/// Which predictions a learning step may have changed.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[must_use]
pub enum ModelChange {
    /// None.
    Unchanged,
    /// Those of one action, in any state (a condition-effect learner generalises over states).
    Action(usize),
    /// Those of one (state, action) pair.
    Pair(usize, usize),
    /// Possibly all.
    All,
}

/// A learner of a domain's transitions and rewards that an agent can plan with.
///
/// A KWIK model may say "I don't know" (return `false` from [`ModelLearner::predict`]); an MBP
/// model never does (thesis Definition 3). Implementations: `Doormax`, `ConjunctionLockModel`,
/// `StochasticEffects`.
pub trait ModelLearner {
    /// Number of states.
    fn n_states(&self) -> usize;

    /// Number of actions.
    fn n_actions(&self) -> usize;

    /// Learns from one transition (the agent's own or a trace's) and says which predictions may
    /// have changed.
    ///
    /// # Errors
    /// An index out of range or a non-finite reward; the model is then unchanged.
    fn learn(&mut self, transition: &Transition) -> Result<ModelChange, RlError>;

    /// Writes the predicted outcomes of `action` in `state` into `outcomes` (cleared first) and
    /// returns `true`, or returns `false` for "I don't know". The outcomes form a distribution
    /// over states `0..n_states` with finite rewards. Indices must be in range.
    fn predict(&self, state: usize, action: usize, outcomes: &mut Vec<Outcome>) -> bool;

    /// Whether the model knows the pair: a KWIK model's prediction (the default: `predict`
    /// returns `true`); an MBP model overrides it to say whether its prediction is learned
    /// rather than its pessimistic default. Indices must be in range.
    fn knows(&self, state: usize, action: usize) -> bool {
        self.predict(state, action, &mut Vec::new())
    }
}

impl<M: ModelLearner + ?Sized> ModelLearner for Box<M> {
    fn n_states(&self) -> usize {
        (**self).n_states()
    }
    fn n_actions(&self) -> usize {
        (**self).n_actions()
    }
    fn learn(&mut self, transition: &Transition) -> Result<ModelChange, RlError> {
        (**self).learn(transition)
    }
    fn predict(&self, state: usize, action: usize, outcomes: &mut Vec<Outcome>) -> bool {
        (**self).predict(state, action, outcomes)
    }
    fn knows(&self, state: usize, action: usize) -> bool {
        (**self).knows(state, action)
    }
}

/// A model learner that can be sent to another thread (the runner's seeds run in parallel).
pub type BoxedModel = Box<dyn ModelLearner + Send + Sync>;

/// Plans with its current model and acts greedily; re-plans only when the model's predictions
/// change, and then only for the pairs whose prediction changed (the planner's incremental
/// value iteration, warm-started).
///
/// ## The algorithm (thesis Algorithm 2 with an MBP model; R-Max-style with a KWIK model)
/// Each pair's prediction is handed to the planner: a prediction becomes that pair's model
/// (`set_known`), "I don't know" leaves the pair worth Rmax/(1-gamma) (`set_unknown`). After
/// every observed transition, own or from a trace ([`Agent::learn_from_trace`] learns from
/// every transition of a trace, as Algorithm 2 does), the model learns; the predictions it may
/// have changed are recomputed and those that did change are passed on. The agent takes the
/// greedy action, lowest index on ties; `act` uses no randomness.
#[derive(Debug, Clone)]
pub struct ModelAgent<M> {
    model: M,
    planner: OptimisticPlanner,
    cache: Vec<Option<Vec<Outcome>>>,
    scratch: Vec<Outcome>,
    n_replans: usize,
    n_pair_updates: usize,
    blend: Option<Blend>,
    /// Inside [`Agent::learn_from_trace`]: changes go to the planner, the re-plan waits for
    /// the trace's end (no action is chosen in between, so one re-plan gives the same plan).
    deferring: bool,
}

/// The blend of autonomous exploration with asking (Walsh, Hewlett and Morrison 2011): a pair
/// the model cannot predict (it knows only its default) is explored optimistically, worth the
/// planner's optimistic value, where that is safe, and keeps the model's pessimistic default
/// where it is not. Safe: the agent has seen the pair's action at least once and every reward
/// it gave (own steps and traces, any state) was at least `-safe_cost`, so a wrong guess costs
/// at most that, as far as the agent has seen. An empirical bound, re-judged as it learns: an
/// action that once gives less stops being explored.
#[derive(Debug, Clone)]
struct Blend {
    safe_cost: f64,
    /// The lowest reward each action has given.
    worst: Vec<Option<f64>>,
}

impl Blend {
    fn safe(&self, action: usize) -> bool {
        self.worst.get(action).copied().flatten().is_some_and(|w| w >= -self.safe_cost)
    }
}

impl<M: ModelLearner> ModelAgent<M> {
    /// An agent planning with `model`, discount `gamma` (< 1), unknown pairs worth
    /// `optimistic_value` (Rmax/(1-gamma) for an explorer) and the planner's `tolerance`. The
    /// planner's values start at `optimistic_value`; an MBP model has no unknown pairs, and its
    /// constructors pass [`ValidMbpParams::pessimistic_value`], the exact value of the
    /// uninformed model, so that ties before any learning stay exact ties.
    ///
    /// # Errors
    /// A model of size 0, gamma = 1, a non-finite `optimistic_value` or a bad tolerance.
    pub fn with_model(model: M, gamma: Discount, optimistic_value: f64, tolerance: f64) -> Result<Self, RlError> {
        let (n_states, n_actions) = (model.n_states(), model.n_actions());
        check_sizes(n_states, n_actions)?;
        check_tolerance(tolerance, optimistic_value)?;
        let planner = OptimisticPlanner::new(n_states, n_actions, gamma, optimistic_value, tolerance)?;
        let mut agent = Self {
            model,
            planner,
            cache: vec![None; n_states * n_actions],
            scratch: Vec::new(),
            n_replans: 0,
            n_pair_updates: 0,
            blend: None,
            deferring: false,
        };
        agent.refresh(ModelChange::All)?;
        agent.n_replans = 0;
        Ok(agent)
    }

    /// Learns from one transition and re-plans if the model's predictions changed; returns
    /// whether they changed (whether it re-planned, outside a trace).
    ///
    /// # Errors
    /// An index out of range or a non-finite reward; the agent is then unchanged.
    pub fn try_observe(&mut self, transition: &Transition) -> Result<bool, RlError> {
        let (n_states, n_actions) = (self.model.n_states(), self.model.n_actions());
        for state in [transition.state, transition.next_state] {
            if state >= n_states {
                return Err(RlError::StateOutOfRange { state, n_states });
            }
        }
        if transition.action >= n_actions {
            return Err(RlError::ActionOutOfRange { action: transition.action, n_actions });
        }
        if !transition.reward.is_finite() {
            return Err(RlError::NonFiniteReward {
                state: transition.state,
                action: transition.action,
                reward: transition.reward,
            });
        }
        let change = self.model.learn(transition)?;
        let Some(blend) = &mut self.blend else { return self.refresh(change) };
        let action = transition.action;
        let was_safe = blend.safe(action);
        let worst = blend.worst[action].map_or(transition.reward, |w| w.min(transition.reward));
        blend.worst[action] = Some(worst);
        // The visited pair may be known now with its prediction unchanged (an explored pair
        // must stop being worth the optimistic value); a change of safety re-judges the action.
        let also = if blend.safe(action) != was_safe {
            ModelChange::Action(action)
        } else {
            ModelChange::Pair(transition.state, action)
        };
        let replanned = self.refresh(change)?;
        Ok(self.refresh(also)? || replanned)
    }

    /// The same agent blending exploration with asking: pairs its model cannot
    /// predict are worth `optimistic_value` (Rmax/(1-gamma)) where exploring them is safe,
    /// that is where every reward their action gave so far was at least `-safe_cost`; the
    /// others keep the model's pessimistic default. Meant for an MBP model (one that knows
    /// which of its predictions are defaults, [`ModelLearner::knows`]).
    ///
    /// # Errors
    /// A negative or non-finite `safe_cost`, or a bad `optimistic_value`.
    pub fn blending(mut self, safe_cost: f64, optimistic_value: f64) -> Result<Self, RlError> {
        if !(safe_cost.is_finite() && safe_cost >= 0.0) {
            return Err(RlError::BadParameter {
                name: "safe_cost",
                value: safe_cost.to_string(),
                expected: "a finite cost of at least 0",
            });
        }
        let (n_states, n_actions) = (self.model.n_states(), self.model.n_actions());
        let tolerance = self.planner.tolerance();
        check_tolerance(tolerance, optimistic_value)?;
        let gamma = Discount::new(self.planner.gamma()).map_err(|e| RlError::BadParameter {
            name: "gamma",
            value: e.to_string(),
            expected: "the planner's discount",
        })?;
        self.planner = OptimisticPlanner::new(n_states, n_actions, gamma, optimistic_value, tolerance)?;
        self.cache = vec![None; n_states * n_actions];
        self.blend = Some(Blend { safe_cost, worst: vec![None; n_actions] });
        self.refresh(ModelChange::All)?;
        self.n_replans = 0;
        Ok(self)
    }

    /// Whether the agent explores the pair optimistically (blending, safe, not known).
    fn explores(&self, state: usize, action: usize) -> bool {
        self.blend.as_ref().is_some_and(|b| b.safe(action)) && !self.model.knows(state, action)
    }

    fn refresh(&mut self, change: ModelChange) -> Result<bool, RlError> {
        let (n_states, n_actions) = (self.model.n_states(), self.model.n_actions());
        let mut any = false;
        // Every changed pair is handed over first, then the planner replans once.
        match change {
            ModelChange::Unchanged => {}
            ModelChange::Pair(s, a) => any |= self.refresh_pair(s, a)?,
            ModelChange::Action(a) => {
                for s in 0..n_states {
                    any |= self.refresh_pair(s, a)?;
                }
            }
            ModelChange::All => {
                for s in 0..n_states {
                    for a in 0..n_actions {
                        any |= self.refresh_pair(s, a)?;
                    }
                }
            }
        }
        if any && !self.deferring {
            self.planner.replan();
            self.n_replans += 1;
        }
        Ok(any)
    }

    fn refresh_pair(&mut self, state: usize, action: usize) -> Result<bool, RlError> {
        let known = self.model.predict(state, action, &mut self.scratch) && !self.explores(state, action);
        let pair = state * self.model.n_actions() + action;
        let unchanged = match &self.cache[pair] {
            None => !known,
            Some(old) => known && *old == self.scratch,
        };
        if unchanged {
            return Ok(false);
        }
        if known {
            self.planner.set_known_deferred(state, action, &self.scratch)?;
            match &mut self.cache[pair] {
                Some(cached) => {
                    cached.clear();
                    cached.extend_from_slice(&self.scratch);
                }
                empty => *empty = Some(self.scratch.clone()),
            }
        } else {
            self.planner.set_unknown_deferred(state, action)?;
            self.cache[pair] = None;
        }
        self.n_pair_updates += 1;
        Ok(true)
    }

    /// The model learner.
    pub fn model(&self) -> &M {
        &self.model
    }

    /// The planner and its values.
    pub fn planner(&self) -> &OptimisticPlanner {
        &self.planner
    }

    /// Learning steps after which the agent re-planned (its model's predictions changed).
    pub fn n_replans(&self) -> usize {
        self.n_replans
    }

    /// Pair models handed to the planner over the agent's life.
    pub fn n_pair_updates(&self) -> usize {
        self.n_pair_updates
    }

    /// The prediction the planner holds for a pair (`None`: unknown). Panics if out of range.
    pub fn prediction(&self, state: usize, action: usize) -> Option<&[Outcome]> {
        self.cache[state * self.model.n_actions() + action].as_deref()
    }

    /// Q(state, action). Panics if an index is out of range.
    pub fn q(&self, state: usize, action: usize) -> f64 {
        self.planner.q(state, action)
    }

    /// The greedy action in `state`, lowest index on ties. Panics if `state` is out of range.
    pub fn greedy_action(&self, state: usize) -> usize {
        self.planner.greedy_action(state)
    }
}

impl<M: ModelLearner> Agent for ModelAgent<M> {
    fn act(&mut self, state: usize, _rng: &mut Rng) -> usize {
        self.greedy_action(state)
    }

    /// # Panics
    /// If the transition's indices are out of range or its reward is not finite (use
    /// [`ModelAgent::try_observe`] to handle such input as an error).
    fn observe(&mut self, transition: &Transition) {
        if let Err(error) = self.try_observe(transition) {
            panic!("the model-based agent cannot learn from {transition:?}: {error}");
        }
    }

    /// Learns from every transition of the trace, as Algorithm 2 does, handing each changed
    /// prediction to the planner, and re-plans once at the end: no action is chosen during a
    /// trace, so one re-plan gives the plan of re-planning after every transition (within the
    /// planner's tolerance) at a fraction of the cost.
    ///
    /// # Panics
    /// As [`Agent::observe`].
    fn learn_from_trace(&mut self, trace: &Trace) {
        self.deferring = true;
        let mut changed = false;
        for transition in &trace.transitions {
            match self.try_observe(transition) {
                Ok(c) => changed |= c,
                Err(error) => panic!("the model-based agent cannot learn from {transition:?}: {error}"),
            }
        }
        self.deferring = false;
        if changed {
            self.planner.replan();
            self.n_replans += 1;
        }
    }

    fn greedy_policy(&self) -> Policy {
        self.planner.greedy_policy()
    }

    fn can_predict(&self, state: usize, action: usize) -> Option<bool> {
        (state < self.model.n_states() && action < self.model.n_actions()).then(|| self.model.knows(state, action))
    }

    /// Follows the greedy plan in its own model from `start` (the most likely outcome of each
    /// step): confident when every pair on it is known and it ends the episode within `horizon`
    /// steps without visiting a state twice. (Knowing every action along the plan instead asks
    /// before nearly every episode in Taxi: some pairs, e.g. a pickup where no passenger can be,
    /// are never seen by a pessimistic agent.)
    fn confident_from(&self, start: usize, horizon: usize) -> Option<bool> {
        let n_states = self.model.n_states();
        if start >= n_states {
            return None;
        }
        let mut seen = vec![false; n_states];
        let mut state = start;
        for _ in 0..horizon {
            if std::mem::replace(&mut seen[state], true) {
                return Some(false);
            }
            let action = self.greedy_action(state);
            if self.explores(state, action) {
                // Blending: a pair it may explore safely, so it goes on its own.
                return Some(true);
            }
            if !self.model.knows(state, action) {
                return Some(false);
            }
            let likeliest = self
                .prediction(state, action)
                .and_then(|outcomes| outcomes.iter().max_by(|a, b| a.probability.total_cmp(&b.probability)));
            match likeliest {
                None => return Some(false),
                Some(o) if o.terminal => return Some(true),
                Some(o) => state = o.next_state,
            }
        }
        Some(false)
    }

    fn likeliest_outcome(&self, state: usize, action: usize) -> Option<(usize, bool)> {
        if state >= self.model.n_states() || action >= self.model.n_actions() || !self.model.knows(state, action) {
            return None;
        }
        let outcomes = self.prediction(state, action)?;
        outcomes.iter().max_by(|a, b| a.probability.total_cmp(&b.probability)).map(|o| (o.next_state, o.terminal))
    }
}

/// The MBP-Agent of thesis Algorithm 2 with any MBP model (boxed, so the Taxi, lock and robot
/// versions are one type). Constructors: [`MbpAgent::doormax`], [`MbpAgent::conjunction_lock`],
/// [`MbpAgent::stochastic_effects`], or [`ModelAgent::with_model`] for another model.
pub type MbpAgent = ModelAgent<BoxedModel>;

/// An error unless `t`'s states and action are in range and its reward is finite: the check every
/// model learner makes before it learns from a transition.
pub(crate) fn check_transition(t: &Transition, n_states: usize, n_actions: usize) -> Result<(), RlError> {
    for state in [t.state, t.next_state] {
        if state >= n_states {
            return Err(RlError::StateOutOfRange { state, n_states });
        }
    }
    if t.action >= n_actions {
        return Err(RlError::ActionOutOfRange { action: t.action, n_actions });
    }
    if !t.reward.is_finite() {
        return Err(RlError::NonFiniteReward { state: t.state, action: t.action, reward: t.reward });
    }
    Ok(())
}

/// Checked hyperparameters of the MBP-Agent; made by [`MbpParams::check`].
#[derive(Debug, Clone, PartialEq)]
pub struct ValidMbpParams {
    pub(crate) gamma: f64,
    pub(crate) default_reward: f64,
    pub(crate) k: usize,
    pub(crate) generalize_rewards: bool,
    pub(crate) conditions: crate::doormax::MbpConditions,
    pub(crate) tolerance: f64,
}

impl ValidMbpParams {
    /// The discount, in [0, 1).
    pub fn gamma(&self) -> Discount {
        Discount::new(self.gamma).expect("checked by MbpParams::check")
    }
    /// The reward predicted where none has been observed (pessimistic: the domain's smallest).
    pub fn default_reward(&self) -> f64 {
        self.default_reward
    }
    /// DOORmax's bound on effect hypotheses per (action, attribute, effect type).
    pub fn k(&self) -> usize {
        self.k
    }
    /// Whether the DOORmax model learns rewards as generalised conditions.
    pub fn generalize_rewards(&self) -> bool {
        self.generalize_rewards
    }
    /// How the DOORmax model forms conditions.
    pub fn condition_learning(&self) -> crate::doormax::MbpConditions {
        self.conditions
    }
    /// How the DOORmax model learns rewards.
    pub fn reward_learning(&self) -> crate::doormax::RewardLearning {
        if self.generalize_rewards {
            crate::doormax::RewardLearning::Conditions
        } else {
            crate::doormax::RewardLearning::Table { m: 1 }
        }
    }
    /// The planner's tolerance.
    pub fn tolerance(&self) -> f64 {
        self.tolerance
    }
    /// `default_reward / (1 - gamma)`: the value of paying the default reward forever, which is
    /// the exact value of every state under an MBP model that has learned nothing yet (every
    /// pair "no change, default reward"). The MBP constructors start the planner there: value
    /// iteration started anywhere else stops within its tolerance of that fixed point but with
    /// residuals that differ from state to state, and those residuals (about the tolerance,
    /// far above the 1e-9 tie rule) would break the all-tied Q-values of the uninformed model
    /// in some arbitrary direction: on the all-ones lock they happened to point straight at
    /// the combination, so the agent "knew" it before any trace.
    pub fn pessimistic_value(&self) -> f64 {
        self.default_reward / (1.0 - self.gamma)
    }
}

/// Hyperparameters of the MBP-Agent, unchecked until [`MbpParams::check`].
///
/// Required: the discount (< 1) and the default reward, predicted for (terms, action) pairs
/// never observed; pessimism asks for the smallest reward of the domain (-10 in Taxi, the step
/// cost -1 for the lock). Defaults: `k = 3` and `generalize_rewards = true` (used by the
/// DOORmax model: rewards as conditions over the terms, see `ConditionRewards`; false gives the
/// (terms, action) table), `tolerance = 1e-6`.
#[derive(Debug, Clone, PartialEq)]
pub struct MbpParams(ValidMbpParams);

impl MbpParams {
    /// Parameters with discount `gamma` and pessimistic `default_reward`.
    pub fn new(gamma: f64, default_reward: f64) -> Self {
        Self(ValidMbpParams {
            gamma,
            default_reward,
            k: 3,
            generalize_rewards: true,
            conditions: crate::doormax::MbpConditions::MostGeneral,
            tolerance: 1e-6,
        })
    }

    /// Sets DOORmax's bound on effect hypotheses (>= 1; default 3).
    pub fn k(mut self, k: usize) -> Self {
        self.0.k = k;
        self
    }

    /// How the DOORmax model forms conditions (default [`crate::doormax::MbpConditions::MostGeneral`]).
    pub fn conditions(mut self, conditions: crate::doormax::MbpConditions) -> Self {
        self.0.conditions = conditions;
        self
    }

    /// Whether the DOORmax model generalises rewards over term conditions (default true).
    pub fn generalize_rewards(mut self, generalize: bool) -> Self {
        self.0.generalize_rewards = generalize;
        self
    }

    /// Sets the planner's tolerance (positive; default 1e-6).
    pub fn tolerance(mut self, tolerance: f64) -> Self {
        self.0.tolerance = tolerance;
        self
    }

    /// Checks: gamma in [0, 1), a finite default reward, k >= 1, a positive reachable tolerance.
    pub fn check(&self) -> Result<ValidMbpParams, RlError> {
        let p = &self.0;
        crate::planner::check_planning_gamma(p.gamma)?;
        if !p.default_reward.is_finite() {
            return Err(RlError::BadParameter {
                name: "default_reward",
                value: p.default_reward.to_string(),
                expected: "a finite reward, pessimistic: the smallest reward of the domain (-10 for Taxi)",
            });
        }
        check_k(p.k)?;
        check_tolerance(p.tolerance, p.default_reward.abs() / (1.0 - p.gamma))?;
        Ok(p.clone())
    }
}

pub(crate) fn check_k(k: usize) -> Result<(), RlError> {
    if k == 0 {
        return Err(RlError::BadParameter {
            name: "k",
            value: "0".into(),
            expected:
                "at least 1 effect hypothesis per action, attribute and effect type (DOORmax); 3 is plenty for Taxi",
        });
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The blend explores an unknown pair whose action has only ever cost one step, without
    /// asking, and keeps the pessimistic default (so asks) where the action once cost more.
    #[test]
    fn the_blend_explores_a_pair_it_deems_safe_without_asking_and_asks_for_one_it_does_not() {
        use crate::test_worlds::GridTaxi;
        use crate::{MbpAgent, MbpParams};
        let world = GridTaxi::tiny();
        let params = MbpParams::new(0.95, -1.0).check().unwrap();
        let plain = || MbpAgent::doormax(&world, world.n_states(), 6, &params).unwrap();
        let mut blend = plain().blending(1.0, 20.0 / 0.05).unwrap();
        let mut asker = plain();
        let starts = world.start_states();
        let asks = |agent: &MbpAgent| starts.iter().filter(|&&s| agent.confident_from(s, 50) == Some(false)).count();
        assert_eq!(asks(&blend), starts.len(), "nothing seen: no action is known to be safe, it asks everywhere");
        // One move south (-1) and one illegal dropoff (-10), from the first start.
        let s0 = starts[0];
        for action in [0, 5] {
            let (next, reward, terminal) = world.step(s0, action);
            let t = Transition { state: s0, action, reward, next_state: next, terminal };
            blend.observe(&t);
            asker.observe(&t);
        }
        let rules = blend.blend.as_ref().unwrap();
        assert!(rules.safe(0) && !rules.safe(5), "{:?}", rules.worst);
        let unknown_south = (0..world.n_states()).find(|&s| !blend.model().knows(s, 0)).unwrap();
        assert!(blend.prediction(unknown_south, 0).is_none(), "a safe unknown pair is worth the optimistic value");
        let unknown_dropoff = (0..world.n_states()).find(|&s| !blend.model().knows(s, 5)).unwrap();
        assert!(blend.prediction(unknown_dropoff, 5).is_some(), "an unsafe one keeps the pessimistic default");
        let explores = starts.iter().filter(|&&s| blend.confident_from(s, 50) == Some(true)).count();
        assert!(explores > 0, "some start's plan leads to a safe unknown pair: it goes on its own");
        assert_eq!(asks(&asker), starts.len(), "without the blend the same agent still asks everywhere");
    }

    /// A trace is learned with one re-plan at its end, and the plan is the one re-planning
    /// after every transition gives (values within the planner's accuracy, same greedy policy).
    #[test]
    fn a_trace_is_learned_with_one_replan_and_the_plan_of_replanning_after_every_step() {
        use crate::test_worlds::GridTaxi;
        use crate::{MbpAgent, MbpParams};
        let world = GridTaxi::tiny();
        let params = MbpParams::new(0.95, -1.0).check().unwrap();
        let mut deferred = MbpAgent::doormax(&world, world.n_states(), 6, &params).unwrap();
        let mut stepwise = MbpAgent::doormax(&world, world.n_states(), 6, &params).unwrap();
        // A walk through every action from a start, as a teacher's trace of 30 steps.
        let mut state = world.start_states()[0];
        let mut trace = Trace { start: state, transitions: Vec::new() };
        for step in 0..30 {
            let action = [0, 2, 1, 3, 4, 5][step % 6];
            let (next_state, reward, terminal) = world.step(state, action);
            trace.transitions.push(Transition { state, action, reward, next_state, terminal });
            if terminal {
                break;
            }
            state = next_state;
        }
        deferred.learn_from_trace(&trace);
        let mut replans = 0;
        for t in &trace.transitions {
            replans += usize::from(stepwise.try_observe(t).unwrap());
        }
        assert!(replans > 1, "the trace changes the model several times: {replans}");
        assert_eq!(deferred.n_replans(), 1);
        assert_eq!(deferred.n_pair_updates(), stepwise.n_pair_updates(), "the same predictions are handed over");
        let accuracy = 1e-6 / (1.0 - 0.95) * 4.0;
        for (a, b) in deferred.planner().values().iter().zip(stepwise.planner().values()) {
            assert!((a - b).abs() < accuracy, "{a} vs {b}");
        }
        assert_eq!(deferred.greedy_policy(), stepwise.greedy_policy());
    }
}
