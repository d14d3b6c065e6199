//! DOORmax (Diuk, Cohen and Littman 2008, "An object-oriented representation for efficient
//! reinforcement learning"): a KWIK condition-effect learner of OO-MDP dynamics, read through
//! [`help_mdp::ObjectView`], and its MBP counterpart for the apprentice (thesis section 3.4).
//!
//! [`Doormax`] is the model ([`crate::ModelLearner`]); [`DoormaxAgent`] is the autonomous
//! optimistic agent and [`crate::MbpAgent::doormax`] the pessimistic MBP-Agent of Algorithm 2
//! built on the same hypotheses. Neither names a domain: Taxi's attributes and terms come from
//! its `ObjectView`.

use crate::doormax_general::GeneralConditions;
use crate::model_agent::{check_k, BoxedModel, MbpAgent, ModelAgent, ModelChange, ModelLearner, ValidMbpParams};
use crate::oo_table::{ConditionRewards, OoTable, TermRewards};
use crate::planner::{check_planning_gamma, check_tolerance};
use crate::RlError;
use help_mdp::{Discount, ObjectView, Outcome, Transition};
use std::collections::HashSet;

/// How an action changes one attribute (Diuk et al. 2008's effect types).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum EffectType {
    /// `attribute += c`.
    Arithmetic,
    /// `attribute := c`.
    Assignment,
}

impl EffectType {
    /// Both types, in the order they are stored.
    pub const ALL: [EffectType; 2] = [EffectType::Arithmetic, EffectType::Assignment];

    /// The effect of this type that turns `old` into `new`.
    pub fn effect(self, old: i64, new: i64) -> i64 {
        match self {
            EffectType::Arithmetic => new.wrapping_sub(old),
            EffectType::Assignment => new,
        }
    }

    /// The value `effect` gives an attribute that was `old`.
    pub fn apply(self, old: i64, effect: i64) -> i64 {
        match self {
            EffectType::Arithmetic => old.wrapping_add(effect),
            EffectType::Assignment => effect,
        }
    }

    pub(crate) fn index(self) -> usize {
        match self {
            EffectType::Arithmetic => 0,
            EffectType::Assignment => 1,
        }
    }
}

/// A conjunction over the term bits: the terms in `mask` must have the values in `value`; the
/// others are "don't care".
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct Condition {
    /// Which terms the condition constrains.
    pub mask: u64,
    /// Their required values (only bits in `mask` matter).
    pub value: u64,
}

impl Condition {
    /// The most specific condition true of `terms`: every term constrained.
    pub fn exactly(terms: u64, all_terms: u64) -> Self {
        Self { mask: all_terms, value: terms & all_terms }
    }

    /// Whether `terms` satisfies it.
    pub fn matches(&self, terms: u64) -> bool {
        (terms ^ self.value) & self.mask == 0
    }

    /// The most specific condition true of everything this one is and of `terms`: the terms on
    /// which they differ become "don't care".
    pub fn generalize(&self, terms: u64) -> Self {
        let mask = self.mask & !(terms ^ self.value);
        Self { mask, value: self.value & mask }
    }

    /// Whether some term values satisfy both.
    pub fn overlaps(&self, other: &Condition) -> bool {
        (self.value ^ other.value) & self.mask & other.mask == 0
    }
}

/// One hypothesis: under `condition`, the action's effect of some type on some attribute is
/// `effect`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct EffectHypothesis {
    /// When it applies.
    pub condition: Condition,
    /// The effect (the constant of `+= c` or `:= c`).
    pub effect: i64,
}

#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub(crate) struct TypeHypotheses {
    pub(crate) discarded: bool,
    pub(crate) hypotheses: Vec<EffectHypothesis>,
}

/// How a [`Doormax`] model learns rewards and terminations.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RewardLearning {
    /// A KWIK [`TermRewards`] table keyed by (all terms, action), known after `m` samples: never
    /// wrong, but each term configuration must be tried (the autonomous default).
    Table {
        /// Samples per key.
        m: usize,
    },
    /// [`ConditionRewards`]: conditions over the terms, generalised across configurations; may
    /// err where it over-generalises (the MBP default).
    Conditions,
}

#[derive(Debug, Clone, PartialEq)]
pub(crate) enum Rewards {
    Table(TermRewards),
    Conditions(ConditionRewards),
}

impl Rewards {
    pub(crate) fn record(&mut self, terms: u64, action: usize, reward: f64, terminal: bool) -> Result<bool, RlError> {
        match self {
            Rewards::Table(t) => t.record(terms, action, reward, terminal),
            Rewards::Conditions(c) => c.record(terms, action, reward, terminal),
        }
    }

    /// Whether a pair is known: its reward is learned and, unless that reward ends the episode,
    /// `next_known()` (the effect model predicts the next state).
    pub(crate) fn knows(&self, terms: u64, action: usize, next_known: impl FnOnce() -> bool) -> bool {
        match self.predict(terms, action) {
            Some((_, true)) => true,
            Some((_, false)) => next_known(),
            None => false,
        }
    }

    pub(crate) fn predict(&self, terms: u64, action: usize) -> Option<(f64, bool)> {
        match self {
            Rewards::Table(t) => t.predict(terms, action),
            Rewards::Conditions(c) => c.predict(terms, action),
        }
    }
}

impl Rewards {
    pub(crate) fn new(rewards: RewardLearning, n_actions: usize, table: &OoTable) -> Result<Self, RlError> {
        Ok(match rewards {
            RewardLearning::Table { m } => Rewards::Table(TermRewards::new(n_actions, m, u64::MAX)?),
            RewardLearning::Conditions => Rewards::Conditions(ConditionRewards::new(n_actions, table.n_terms())?),
        })
    }
}

impl Rewards {
    /// Checks `t` against the model's sizes and records its reward; whether the rewards changed.
    pub(crate) fn learn_checked(&mut self, table: &OoTable, n_actions: usize, t: &Transition) -> Result<bool, RlError> {
        crate::model_agent::check_transition(t, table.n_states(), n_actions)?;
        self.record(table.terms(t.state), t.action, t.reward, t.terminal)
    }
}

/// The change a transition made to a DOORmax-style model: its action's pairs, or nothing.
pub(crate) fn change_of(t: &Transition, changed: bool) -> ModelChange {
    if changed {
        ModelChange::Action(t.action)
    } else {
        ModelChange::Unchanged
    }
}

/// Every term bit of `table` (0 without terms).
pub(crate) fn all_terms(table: &OoTable) -> u64 {
    if table.n_terms() == 0 {
        0
    } else {
        crate::conjunction::full_mask(table.n_terms())
    }
}

/// The index of the hypotheses of (action, attribute, type) among `n_attributes` attributes.
pub(crate) fn slot(n_attributes: usize, action: usize, attribute: usize, effect_type: EffectType) -> usize {
    (action * n_attributes + attribute) * 2 + effect_type.index()
}

/// A pessimistic model's default reward must be finite.
pub(crate) fn check_default_reward(default_reward: f64) -> Result<(), RlError> {
    if !default_reward.is_finite() {
        return Err(RlError::BadParameter {
            name: "default_reward",
            value: default_reward.to_string(),
            expected: "a finite reward, pessimistic: the smallest reward of the domain",
        });
    }
    Ok(())
}

/// How the MBP (pessimistic) DOORmax model turns its examples into conditions.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum MbpConditions {
    /// DOORmax's own hypotheses (Diuk et al. 2008; the thesis's MBP-Agent): the most specific
    /// condition (intersection of the terms of every observation of the effect); "no change"
    /// wherever no hypothesis matches. The model is [`Doormax::pessimistic`].
    MostSpecific,
    /// Our extension, [`crate::GeneralConditions`]: the most general consistent condition: from the literals of the most specific one, a
    /// greedy smallest set that excludes every observation of the action where the attribute did
    /// something else (other effects, blocked moves). Between effect types that both predict,
    /// the one with fewer hypotheses wins (the simpler explanation). It predicts effects in term
    /// configurations never seen and may be wrong there (an MBP learner may err a bounded number
    /// of times; the agent's own failed tries correct it).
    ///
    /// The pessimistic "no change" default is applied per attribute, the unit of an OO-MDP
    /// effect: an attribute whose effect it cannot decide (types tied or in conflict, or none
    /// predicting) keeps its value, and the attributes it can decide still change (the taxi
    /// still moves when only the effect on the destination is undecided). If the predicted
    /// attributes are not a state (an effect generalised to where it cannot hold, such as a
    /// waiting passenger moving with the taxi) and exactly one attribute keeping its value makes
    /// them one, that is the prediction; otherwise the whole state stays.
    MostGeneral,
}

/// Whether unknown predictions are optimistic (KWIK, autonomous) or "no change" (MBP).
#[derive(Debug, Clone, Copy, PartialEq)]
enum Mode {
    Optimistic,
    Pessimistic { default_reward: f64 },
}

/// The DOORmax condition-effect model of an OO-MDP's deterministic dynamics, with rewards
/// learned by a KWIK table keyed by (terms, action).
///
/// ## The algorithm (Diuk, Cohen and Littman 2008)
/// For every action, attribute and effect type (arithmetic, assignment) it keeps at most `k`
/// hypotheses (condition, effect). On a transition `s --a--> s'`:
/// - if no attribute changed, the terms of `s` become a *failure condition* of `a` (the move
///   was blocked, e.g. by a wall): `a` is then predicted to change nothing wherever the terms
///   are exactly those;
/// - otherwise, for each attribute and type, the effect that explains the change is computed.
///   A hypothesis with that effect has its condition generalised: the terms on which its
///   condition and `s` differ become "don't care" (so a condition is the conjunction of term
///   values common to every observation of that effect). A new effect gets a hypothesis with the
///   most specific condition, the terms of `s`. If two hypotheses of one type now have
///   overlapping conditions (they would predict differently in the same terms), or a type has
///   more than `k` hypotheses, that type is discarded for this action and attribute.
///
/// To predict `a` in `s`: a failure condition matching `s` means "no change"; otherwise every
/// attribute needs a prediction from a matching hypothesis, and types that predict must agree;
/// the resulting attributes must be a state. Otherwise "I don't know" — optimistic (Rmax/(1-gamma))
/// for [`DoormaxAgent`], "no change" for the MBP version (as the thesis's robot did: pessimistic,
/// never optimistic).
///
/// Rewards and termination: a [`TermRewards`] table keyed by the terms of `s` and `a`, known
/// after one sample (Taxi's rewards are functions of the terms and the action). Unknown rewards
/// are optimistic, or the MBP's pessimistic default reward. A pair whose reward is known to end
/// the episode is known whatever its transition, as the next state then does not matter.
///
/// Transitions that end the episode are learned from like any other (Taxi's final dropoff has
/// the same effect as a dropoff at another stand).
#[derive(Debug, Clone)]
pub struct Doormax {
    table: OoTable,
    n_actions: usize,
    k: usize,
    all_terms: u64,
    effects: Vec<TypeHypotheses>,
    failures: Vec<HashSet<u64>>,
    rewards: Rewards,
    mode: Mode,
}

impl Doormax {
    /// The optimistic (KWIK) model for states `0..n_states` of `view` and `n_actions` actions,
    /// with at most `k` hypotheses per (action, attribute, type), rewards learned as `rewards`
    /// says.
    ///
    /// # Errors
    /// A size of 0, `k = 0`, a reward table with `m = 0`, or a view the [`OoTable`] rejects.
    pub fn optimistic(
        view: &dyn ObjectView,
        n_states: usize,
        n_actions: usize,
        k: usize,
        rewards: RewardLearning,
    ) -> Result<Self, RlError> {
        Self::build(view, n_states, n_actions, k, rewards, Mode::Optimistic)
    }

    /// The pessimistic (MBP) model: "no change" and `default_reward` where the optimistic one
    /// would say "I don't know".
    ///
    /// # Errors
    /// As [`Doormax::optimistic`], or a non-finite `default_reward`.
    pub fn pessimistic(
        view: &dyn ObjectView,
        n_states: usize,
        n_actions: usize,
        k: usize,
        rewards: RewardLearning,
        default_reward: f64,
    ) -> Result<Self, RlError> {
        check_default_reward(default_reward)?;
        Self::build(view, n_states, n_actions, k, rewards, Mode::Pessimistic { default_reward })
    }

    fn build(
        view: &dyn ObjectView,
        n_states: usize,
        n_actions: usize,
        k: usize,
        rewards: RewardLearning,
        mode: Mode,
    ) -> Result<Self, RlError> {
        crate::greedy::check_sizes(n_states, n_actions)?;
        check_k(k)?;
        let table = OoTable::new(view, n_states)?;
        let all_terms = all_terms(&table);
        let rewards = Rewards::new(rewards, n_actions, &table)?;
        Ok(Self {
            effects: vec![TypeHypotheses::default(); n_actions * table.n_attributes() * 2],
            failures: vec![HashSet::new(); n_actions],
            table,
            n_actions,
            k,
            all_terms,
            rewards,
            mode,
        })
    }

    /// The precomputed view.
    pub fn table(&self) -> &OoTable {
        &self.table
    }

    /// The bound on hypotheses per (action, attribute, type).
    pub fn k(&self) -> usize {
        self.k
    }

    /// The hypotheses of one (action, attribute, type), `None` if that type was discarded.
    /// Panics if an index is out of range.
    pub fn hypotheses(&self, action: usize, attribute: usize, effect_type: EffectType) -> Option<&[EffectHypothesis]> {
        let slot = &self.effects[self.slot(action, attribute, effect_type)];
        (!slot.discarded).then_some(&slot.hypotheses[..])
    }

    /// The failure conditions of an action (exact term bit sets), sorted. Panics if out of range.
    pub fn failure_conditions(&self, action: usize) -> Vec<u64> {
        let mut list: Vec<u64> = self.failures[action].iter().copied().collect();
        list.sort_unstable();
        list
    }

    /// The learned `(reward, terminal)` of `action` where the terms are `terms`, `None` if
    /// unknown.
    pub fn predict_reward(&self, terms: u64, action: usize) -> Option<(f64, bool)> {
        self.rewards.predict(terms, action)
    }

    /// The KWIK prediction of the state `action` leads to from `state`: `None` for "I don't
    /// know". Panics if an index is out of range.
    pub fn predict_next_state(&self, state: usize, action: usize) -> Option<usize> {
        let terms = self.table.terms(state);
        if self.failures[action].contains(&terms) {
            return Some(state);
        }
        let old = self.table.attributes(state);
        let mut new = Vec::with_capacity(old.len());
        for (attribute, &value) in old.iter().enumerate() {
            let mut predicted = None;
            for effect_type in EffectType::ALL {
                let slot = &self.effects[self.slot(action, attribute, effect_type)];
                if slot.discarded {
                    continue;
                }
                for h in slot.hypotheses.iter().filter(|h| h.condition.matches(terms)) {
                    let v = effect_type.apply(value, h.effect);
                    match predicted {
                        Some(p) if p != v => return None,
                        _ => predicted = Some(v),
                    }
                }
            }
            new.push(predicted?);
        }
        self.table.state(&new)
    }

    fn slot(&self, action: usize, attribute: usize, effect_type: EffectType) -> usize {
        slot(self.table.n_attributes(), action, attribute, effect_type)
    }

    /// Learns the transition part; returns whether any hypothesis or failure condition changed.
    fn learn_transition(&mut self, state: usize, action: usize, next_state: usize) -> bool {
        let terms = self.table.terms(state);
        let n_attributes = self.table.n_attributes();
        if self.table.attributes(state) == self.table.attributes(next_state) {
            return self.failures[action].insert(terms);
        }
        let mut changed = false;
        for attribute in 0..n_attributes {
            let old = self.table.attributes(state)[attribute];
            let new = self.table.attributes(next_state)[attribute];
            for effect_type in EffectType::ALL {
                let effect = effect_type.effect(old, new);
                let slot_index = self.slot(action, attribute, effect_type);
                let k = self.k;
                let exact = Condition::exactly(terms, self.all_terms);
                let slot = &mut self.effects[slot_index];
                if slot.discarded {
                    continue;
                }
                match slot.hypotheses.iter().position(|h| h.effect == effect) {
                    Some(i) => {
                        let general = slot.hypotheses[i].condition.generalize(terms);
                        if general == slot.hypotheses[i].condition {
                            continue;
                        }
                        changed = true;
                        let clash =
                            slot.hypotheses.iter().enumerate().any(|(j, h)| j != i && h.condition.overlaps(&general));
                        if clash {
                            slot.discarded = true;
                            slot.hypotheses.clear();
                        } else {
                            slot.hypotheses[i].condition = general;
                        }
                    }
                    None => {
                        changed = true;
                        let clash = slot.hypotheses.iter().any(|h| h.condition.overlaps(&exact));
                        if clash || slot.hypotheses.len() >= k {
                            slot.discarded = true;
                            slot.hypotheses.clear();
                        } else {
                            slot.hypotheses.push(EffectHypothesis { condition: exact, effect });
                        }
                    }
                }
            }
        }
        changed
    }
}

impl ModelLearner for Doormax {
    fn n_states(&self) -> usize {
        self.table.n_states()
    }

    fn n_actions(&self) -> usize {
        self.n_actions
    }

    fn learn(&mut self, t: &Transition) -> Result<ModelChange, RlError> {
        let reward_changed = self.rewards.learn_checked(&self.table, self.n_actions, t)?;
        Ok(change_of(t, reward_changed | self.learn_transition(t.state, t.action, t.next_state)))
    }

    /// Known where the optimistic model predicts: the reward is known, and so is the next
    /// state unless the reward ends the episode.
    fn knows(&self, state: usize, action: usize) -> bool {
        self.rewards.knows(self.table.terms(state), action, || self.predict_next_state(state, action).is_some())
    }

    fn predict(&self, state: usize, action: usize, outcomes: &mut Vec<Outcome>) -> bool {
        outcomes.clear();
        let reward = self.rewards.predict(self.table.terms(state), action);
        let next_state = self.predict_next_state(state, action);
        let (next_state, reward, terminal) = match self.mode {
            Mode::Optimistic => match (next_state, reward) {
                (next, Some((reward, true))) => (next.unwrap_or(state), reward, true),
                (Some(next), Some((reward, false))) => (next, reward, false),
                _ => return false,
            },
            Mode::Pessimistic { default_reward } => {
                let (reward, terminal) = reward.unwrap_or((default_reward, false));
                (next_state.unwrap_or(state), reward, terminal)
            }
        };
        outcomes.push(Outcome { probability: 1.0, next_state, reward, terminal });
        true
    }
}

/// Checked hyperparameters of [`DoormaxAgent`]; made by [`DoormaxParams::check`].
#[derive(Debug, Clone, PartialEq)]
pub struct ValidDoormaxParams {
    gamma: f64,
    rmax: f64,
    k: usize,
    reward_m: usize,
    generalize_rewards: bool,
    tolerance: f64,
}

impl ValidDoormaxParams {
    /// The discount, in [0, 1).
    pub fn gamma(&self) -> Discount {
        Discount::new(self.gamma).expect("checked by DoormaxParams::check")
    }
    /// The upper bound on the reward.
    pub fn rmax(&self) -> f64 {
        self.rmax
    }
    /// The bound on hypotheses per (action, attribute, effect type).
    pub fn k(&self) -> usize {
        self.k
    }
    /// Samples after which a (terms, action) reward is known.
    pub fn reward_m(&self) -> usize {
        self.reward_m
    }
    /// Whether rewards are learned as generalised conditions rather than a KWIK table.
    pub fn generalize_rewards(&self) -> bool {
        self.generalize_rewards
    }
    /// The planner's tolerance.
    pub fn tolerance(&self) -> f64 {
        self.tolerance
    }
    /// How the model learns rewards.
    pub fn reward_learning(&self) -> RewardLearning {
        if self.generalize_rewards {
            RewardLearning::Conditions
        } else {
            RewardLearning::Table { m: self.reward_m }
        }
    }
    /// Rmax/(1-gamma), the value of an unknown pair.
    pub fn optimistic_value(&self) -> f64 {
        self.rmax / (1.0 - self.gamma)
    }
}

/// Hyperparameters of [`DoormaxAgent`], unchecked until [`DoormaxParams::check`].
///
/// Required: the discount (< 1) and Rmax, an upper bound on any reward (20 for Taxi).
/// Defaults: `k = 3` hypotheses per (action, attribute, effect type), `reward_m = 1` (Taxi's
/// rewards are deterministic), `generalize_rewards = false` (a KWIK table keyed by (terms,
/// action), never wrong), `tolerance = 1e-6`.
#[derive(Debug, Clone, PartialEq)]
pub struct DoormaxParams(ValidDoormaxParams);

impl DoormaxParams {
    /// The default bound on hypotheses per (action, attribute, effect type).
    pub const DEFAULT_K: usize = 3;

    /// Parameters with discount `gamma` and reward bound `rmax`.
    pub fn new(gamma: f64, rmax: f64) -> Self {
        Self(ValidDoormaxParams {
            gamma,
            rmax,
            k: Self::DEFAULT_K,
            reward_m: 1,
            generalize_rewards: false,
            tolerance: 1e-6,
        })
    }

    /// Sets the bound on hypotheses (>= 1; default 3).
    pub fn k(mut self, k: usize) -> Self {
        self.0.k = k;
        self
    }

    /// Sets the samples after which a reward is known (>= 1; default 1).
    pub fn reward_m(mut self, reward_m: usize) -> Self {
        self.0.reward_m = reward_m;
        self
    }

    /// Learns rewards as generalised conditions ([`RewardLearning::Conditions`]) instead of the
    /// KWIK table (default false).
    pub fn generalize_rewards(mut self, generalize: bool) -> Self {
        self.0.generalize_rewards = generalize;
        self
    }

    /// Sets the planner's tolerance (positive; default 1e-6).
    pub fn tolerance(mut self, tolerance: f64) -> Self {
        self.0.tolerance = tolerance;
        self
    }

    /// Checks: gamma in [0, 1), rmax finite and positive, k >= 1, reward_m >= 1, a positive
    /// reachable tolerance.
    pub fn check(&self) -> Result<ValidDoormaxParams, RlError> {
        let p = &self.0;
        check_planning_gamma(p.gamma)?;
        crate::planner::check_rmax(p.rmax)?;
        check_k(p.k)?;
        crate::model::check_m(p.reward_m)?;
        check_tolerance(p.tolerance, p.rmax / (1.0 - p.gamma))?;
        Ok(p.clone())
    }
}

/// The autonomous DOORmax agent: the optimistic [`Doormax`] model planned on by the incremental
/// planner, unknown pairs worth Rmax/(1-gamma) (Diuk, Cohen and Littman 2008 report 529 steps to
/// an optimal policy in 5x5 Taxi, 821 in 10x10).
pub type DoormaxAgent = ModelAgent<Doormax>;

impl ModelAgent<Doormax> {
    /// The DOORmax agent for states `0..n_states` of `view` and `n_actions` actions.
    ///
    /// # Errors
    /// A size of 0 or a view the [`OoTable`] rejects.
    pub fn new(
        view: &dyn ObjectView,
        n_states: usize,
        n_actions: usize,
        params: &ValidDoormaxParams,
    ) -> Result<Self, RlError> {
        let model = Doormax::optimistic(view, n_states, n_actions, params.k, params.reward_learning())?;
        ModelAgent::with_model(model, params.gamma(), params.optimistic_value(), params.tolerance)
    }
}

impl MbpAgent {
    /// The MBP-Agent with a pessimistic DOORmax-style model: Diuk's hypotheses
    /// ([`Doormax::pessimistic`], the thesis's Taxi apprentice) or our most-general extension
    /// ([`crate::GeneralConditions`]), as `params.conditions` says. It predicts "no change" and
    /// the default reward wherever the model does not know, so it never explores on its own and
    /// relies on traces.
    ///
    /// # Errors
    /// A size of 0 or a view the [`OoTable`] rejects.
    pub fn doormax(
        view: &dyn ObjectView,
        n_states: usize,
        n_actions: usize,
        params: &ValidMbpParams,
    ) -> Result<Self, RlError> {
        let (k, rewards, default_reward) = (params.k, params.reward_learning(), params.default_reward);
        let model: BoxedModel = match params.conditions {
            MbpConditions::MostSpecific => {
                Box::new(Doormax::pessimistic(view, n_states, n_actions, k, rewards, default_reward)?)
            }
            MbpConditions::MostGeneral => {
                Box::new(GeneralConditions::new(view, n_states, n_actions, k, rewards, default_reward)?)
            }
        };
        ModelAgent::with_model(model, params.gamma(), params.pessimistic_value(), params.tolerance)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::test_worlds::{protocol, GridTaxi, OptimalTeacher, TOUCH_E, TOUCH_N, TOUCH_S, TOUCH_W};
    use crate::{MbpAgent, MbpParams};
    use help_mdp::apprenticeship::ProtocolConfig;
    use help_mdp::{Agent, NoTeacher};

    fn step(world: &GridTaxi, state: usize, action: usize) -> Transition {
        let (next_state, reward, terminal) = world.step(state, action);
        Transition { state, action, reward, next_state, terminal }
    }

    #[test]
    fn learns_arithmetic_moves_and_wall_failures() {
        let world = GridTaxi::tiny(); // 3 x 2, wall east of (0, 0)
        let mut model = Doormax::optimistic(&world, world.n_states(), 6, 3, RewardLearning::Table { m: 1 }).unwrap();
        let east = 2;
        let from_middle = world.encode(1, 0, 0, 1);
        let from_top = world.encode(0, 1, 0, 1);
        assert_eq!(model.learn(&step(&world, from_middle, east)).unwrap(), ModelChange::Action(east));
        assert_eq!(model.learn(&step(&world, from_top, east)).unwrap(), ModelChange::Action(east));
        let arithmetic = model.hypotheses(east, 0, EffectType::Arithmetic).unwrap();
        assert_eq!(arithmetic.len(), 1);
        assert_eq!(arithmetic[0].effect, 1, "taxi.x += 1");
        // The two observations differ in touchN and touchS, which become "don't care"; touchE
        // was 0 in both and touchW 1 in both (the wall, the border): both stay in the condition.
        let condition = arithmetic[0].condition;
        assert_eq!(condition.mask & (TOUCH_N | TOUCH_S), 0);
        assert_eq!(condition.value & TOUCH_W, TOUCH_W);
        assert_eq!((condition.mask & TOUCH_E, condition.value & TOUCH_E), (TOUCH_E, 0));
        // Unseen terms: "I don't know"; terms seen: the right next state.
        assert_eq!(model.predict_next_state(from_top, east), Some(world.encode(1, 1, 0, 1)));
        let mut outcomes = Vec::new();
        assert!(model.predict(from_middle, east, &mut outcomes));
        assert_eq!(outcomes[0].next_state, world.encode(2, 0, 0, 1));
        // The wall: east from (0, 0) changes nothing, a failure condition of east.
        let at_wall = world.encode(0, 0, 1, 0);
        assert_eq!(model.predict_next_state(at_wall, east), None);
        assert_eq!(model.learn(&step(&world, at_wall, east)).unwrap(), ModelChange::Action(east));
        assert_eq!(model.failure_conditions(east), vec![world.terms(at_wall)]);
        assert_eq!(model.predict_next_state(at_wall, east), Some(at_wall));
        assert_eq!(model.learn(&step(&world, at_wall, east)).unwrap(), ModelChange::Unchanged);
        // Assignment (taxi.x := 1, := 2 under different terms) survives while consistent.
        assert!(model.hypotheses(east, 0, EffectType::Assignment).is_some());
    }

    #[test]
    fn a_type_with_more_than_k_effects_is_discarded() {
        let world = GridTaxi::classic();
        let mut model = Doormax::optimistic(&world, world.n_states(), 6, 2, RewardLearning::Table { m: 1 }).unwrap();
        for x in 0..3 {
            let _ = model.learn(&step(&world, world.encode(x, 2, 0, 1), 2)).unwrap();
        }
        assert!(model.hypotheses(2, 0, EffectType::Assignment).is_none(), "taxi.x := 1, 2, 3 is more than k = 2");
        assert_eq!(model.hypotheses(2, 0, EffectType::Arithmetic).unwrap().len(), 1);
    }

    fn doormax_run(world: &GridTaxi, seed: u64) -> (help_mdp::apprenticeship::ProtocolOutcome, DoormaxAgent) {
        let params = DoormaxParams::new(0.95, 20.0).check().unwrap();
        let mut agent = DoormaxAgent::new(world, world.n_states(), 6, &params).unwrap();
        let config = ProtocolConfig { horizon: 200, max_agent_steps: 3_000, max_episodes: 1_000 };
        (protocol(&world.mdp(), &mut agent, &mut NoTeacher, 0.95, &config, seed), agent)
    }

    /// Diuk, Cohen and Littman (2008) report 529 steps in 5x5 Taxi; we measured 427 to 553 over
    /// seeds 0 to 4.
    #[test]
    fn autonomous_doormax_reaches_an_optimal_policy_in_taxi_within_600_steps() {
        let world = GridTaxi::classic();
        for seed in [0, 1] {
            let (out, agent) = doormax_run(&world, seed);
            let steps = out.steps_to_optimal.expect("DOORmax reaches the optimal policy");
            assert!(steps <= 600, "seed {seed}: {steps} steps");
            assert!(agent.n_replans() < 400, "re-plans only when the model changes: {}", agent.n_replans());
        }
    }

    #[test]
    fn autonomous_doormax_learns_a_tiny_world_within_its_bound() {
        let world = GridTaxi::tiny();
        let (out, _) = doormax_run(&world, 3);
        assert!(out.steps_to_optimal.expect("optimal") <= 200);
    }

    #[test]
    fn the_same_seed_gives_the_same_run() {
        let world = GridTaxi::tiny();
        let (a, agent_a) = doormax_run(&world, 9);
        let (b, agent_b) = doormax_run(&world, 9);
        assert_eq!(a, b);
        assert_eq!(agent_a.planner().q_table(), agent_b.planner().q_table());
    }

    fn mbp_run(
        world: &GridTaxi,
        params: &ValidMbpParams,
        seed: u64,
    ) -> (help_mdp::apprenticeship::ProtocolOutcome, MbpAgent) {
        let mdp = world.mdp();
        let mut agent = MbpAgent::doormax(world, world.n_states(), 6, params).unwrap();
        let mut teacher = OptimalTeacher::new(&mdp, 0.95, 200);
        let config = ProtocolConfig { horizon: 100, max_agent_steps: 3_000, max_episodes: 200 };
        (protocol(&mdp, &mut agent, &mut teacher, 0.95, &config, seed), agent)
    }

    /// Measured with the default (most general) conditions, seeds 0 to 4: 6, 6, 5, 6, 5 traces
    /// (5, 6, 5, 8, 5 before undecided attributes kept their value instead of the whole state).
    #[test]
    fn the_mbp_agent_learns_taxi_from_a_few_traces_and_is_never_optimistic() {
        let world = GridTaxi::classic();
        let params = MbpParams::new(0.95, -1.0).check().unwrap();
        let (out, agent) = mbp_run(&world, &params, 0);
        assert!(out.traces_to_optimal.expect("optimal") <= 8, "{:?}", out.traces_to_optimal);
        assert_eq!(out.traces, out.valid_traces, "an optimal teacher's traces are all valid");
        assert_eq!(agent.planner().n_known(), world.n_states() * 6, "an MBP model predicts every pair");
        assert!(agent.planner().values().iter().all(|&v| v <= 20.0 + 1e-9));
    }

    #[test]
    fn the_mbp_agent_with_diuks_own_hypotheses_also_learns_taxi() {
        let world = GridTaxi::classic();
        let params = MbpParams::new(0.95, -1.0).conditions(MbpConditions::MostSpecific).check().unwrap();
        let (out, _) = mbp_run(&world, &params, 1);
        assert!(out.traces_to_optimal.expect("optimal") <= 15, "{:?}", out.traces_to_optimal);
    }

    #[test]
    fn before_any_experience_the_mbp_model_predicts_no_change() {
        let world = GridTaxi::tiny();
        let params = MbpParams::new(0.9, -1.0).check().unwrap();
        let agent = MbpAgent::doormax(&world, world.n_states(), 6, &params).unwrap();
        for s in 0..world.n_states() {
            for a in 0..6 {
                let p = agent.prediction(s, a).unwrap();
                assert_eq!((p[0].next_state, p[0].reward, p[0].terminal), (s, -1.0, false));
            }
        }
        assert_eq!(agent.n_replans(), 0);
    }

    #[test]
    fn bad_parameters_are_errors() {
        let name = |r: Result<ValidDoormaxParams, RlError>| match r.unwrap_err() {
            RlError::BadParameter { name, .. } => name,
            other => panic!("{other}"),
        };
        assert_eq!(name(DoormaxParams::new(0.95, 20.0).k(0).check()), "k");
        assert_eq!(name(DoormaxParams::new(1.0, 20.0).check()), "gamma");
        assert_eq!(name(DoormaxParams::new(-0.1, 20.0).check()), "gamma");
        assert_eq!(name(DoormaxParams::new(0.9, 0.0).check()), "rmax");
        assert_eq!(name(DoormaxParams::new(0.9, f64::NAN).check()), "rmax");
        assert_eq!(name(DoormaxParams::new(0.9, 1.0).reward_m(0).check()), "m");
        assert_eq!(name(DoormaxParams::new(0.9, 1.0).tolerance(0.0).check()), "tolerance");
        assert!(MbpParams::new(0.9, f64::INFINITY).check().is_err());
        assert!(MbpParams::new(0.9, -1.0).k(0).check().is_err());
        assert!(MbpParams::new(1.0, -1.0).check().is_err());
        let world = GridTaxi::tiny();
        let params = DoormaxParams::new(0.9, 1.0).check().unwrap();
        assert!(DoormaxAgent::new(&world, world.n_states() + 1, 6, &params).is_err(), "a state the view lacks");
        assert!(DoormaxAgent::new(&world, 0, 6, &params).is_err());
        assert!(DoormaxAgent::new(&world, world.n_states(), 0, &params).is_err());
        let mut agent = DoormaxAgent::new(&world, world.n_states(), 6, &params).unwrap();
        let bad = Transition { state: 0, action: 6, reward: 0.0, next_state: 0, terminal: false };
        assert!(matches!(agent.try_observe(&bad), Err(RlError::ActionOutOfRange { .. })));
        let nan = Transition { action: 0, reward: f64::NAN, ..bad };
        assert!(matches!(agent.try_observe(&nan), Err(RlError::NonFiniteReward { .. })));
        let far = Transition { action: 0, next_state: 10_000, ..bad };
        assert!(matches!(agent.try_observe(&far), Err(RlError::StateOutOfRange { .. })));
        assert_eq!(agent.greedy_policy().actions().len(), world.n_states());
    }
}
