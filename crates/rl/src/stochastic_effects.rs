//! Stochastic condition-effect learning for the robot taxi (thesis section 3.4.2): the
//! conditions are given, the effects and their probabilities are learned with KWIK counts (Li,
//! Littman and Walsh 2008), as in the "Stochastic STRIPS / OO-MDP operators" of Walsh,
//! Subramanian, Littman and Diuk (2010).
//!
//! Effects come in two representations:
//! - *attribute deltas* through the [`ObjectView`] (`attributes(s') - attributes(s)`), with one
//!   condition per value of `terms & mask` ([`StochasticEffects::kwik`], [`StochasticEffects::mbp`]).
//!   This only fits domains whose effects are the same in a fixed frame;
//! - *named effects* through an [`EffectView`], with explicit [`EffectCondition`]s
//!   ([`StochasticEffects::kwik_named`], [`StochasticEffects::mbp_named`]). The robot taxi needs
//!   these: its motions are relative to its heading, "one cell ahead" is `x + 1` facing east and
//!   `y + 1` facing north, so attribute deltas pooled over headings mix up different motions and
//!   the learned model is wrong wherever the heading differs from the samples'.
//!
//! [`StochasticEffects`] is a [`crate::ModelLearner`]; [`crate::MbpAgent::stochastic_effects`]
//! and [`crate::MbpAgent::stochastic_effects_named`] are the robot's MBP-Agents, and
//! `ModelAgent::with_model` with a KWIK version the optimistic autonomous counterpart.

use crate::model_agent::{BoxedModel, MbpAgent, ModelAgent, ModelChange, ModelLearner, ValidMbpParams};
use crate::oo_table::OoTable;
use crate::RlError;
use help_mdp::{EffectView, ObjectView, Outcome, Transition};
use std::collections::HashMap;
use std::sync::Arc;

/// What an effect is: a vector of attribute changes or an [`EffectView`]'s effect index.
#[derive(Debug, Clone, PartialEq, Eq, Hash)]
pub enum Effect {
    /// `attributes(s') - attributes(s)`, attribute by attribute.
    Delta(Vec<i64>),
    /// An effect `0..n_effects` of the [`EffectView`].
    Named(usize),
}

/// One observed result of an action under a condition: the effect, whether the episode ended,
/// and its tallies.
#[derive(Debug, Clone, PartialEq)]
pub struct EffectOutcome {
    /// The effect.
    pub effect: Effect,
    /// Whether the transition ended the episode.
    pub terminal: bool,
    /// How many samples gave this result.
    pub count: usize,
    /// The sum of their rewards.
    pub reward_sum: f64,
}

#[derive(Debug, Clone, PartialEq, Default)]
struct EffectCounts {
    n: usize,
    outcomes: Vec<EffectOutcome>,
    /// Keep-counting only: each outcome's count (in `outcomes`' order, missing ones 0) and the
    /// total when the planner was last told this key changed.
    planned: Vec<usize>,
    planned_n: usize,
}

impl EffectCounts {
    /// The largest change of an outcome's probability since the planner was last told.
    fn drift(&self) -> f64 {
        let n = self.n as f64;
        let before = self.planned_n.max(1) as f64;
        self.outcomes
            .iter()
            .enumerate()
            .map(|(i, o)| (o.count as f64 / n - self.planned.get(i).copied().unwrap_or(0) as f64 / before).abs())
            .fold(0.0, f64::max)
    }

    /// Records that the planner now uses these counts.
    fn mark_planned(&mut self) {
        self.planned.clear();
        self.planned.extend(self.outcomes.iter().map(|o| o.count));
        self.planned_n = self.n;
    }
}

/// Whether unknown predictions are "I don't know" (KWIK) or "no change" (MBP).
#[derive(Debug, Clone, Copy, PartialEq)]
enum Mode {
    Kwik,
    Mbp { default_reward: f64 },
}

/// One condition of an action for the named-effect learner: the states it covers and the
/// states whose samples it learns from.
///
/// It covers the states with `terms & mask == values` and learns only from those of them with
/// `terms & learn_mask == learn_values`. The two differ when something about the effects is
/// given: with the robot taxi's walls given, "forward" has one distribution, learned where no
/// wall is in the way of any of its movements (there a sample's effect is unambiguous) and used
/// everywhere, a blocked movement leaving the robot in place ([`EffectView::apply_effect_blocked`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct EffectCondition {
    /// The terms that decide whether the condition covers a state.
    pub mask: u64,
    /// Their required values (within `mask`).
    pub values: u64,
    /// The terms that decide whether a covered state's sample is learned from.
    pub learn_mask: u64,
    /// Their required values (within `learn_mask`).
    pub learn_values: u64,
}

impl EffectCondition {
    /// A condition that covers and learns from the states with `terms & mask == values`.
    pub fn new(mask: u64, values: u64) -> Self {
        Self { mask, values, learn_mask: mask, learn_values: values }
    }

    /// This condition, learning only where also `terms & mask == values`.
    pub fn learned_where(mut self, mask: u64, values: u64) -> Self {
        self.learn_mask = mask;
        self.learn_values = values;
        self
    }

    /// Whether it covers a state with these terms.
    pub fn covers(&self, terms: u64) -> bool {
        terms & self.mask == self.values
    }

    /// Whether it learns from a (covered) state with these terms.
    pub fn learns_from(&self, terms: u64) -> bool {
        terms & self.learn_mask == self.learn_values
    }
}

/// What the named-effect learner is told: the domain's effects, each action's conditions, and
/// whether obstacles are given.
#[derive(Clone)]
pub struct NamedEffects {
    /// The domain's effects.
    pub effects: Arc<dyn EffectView + Send + Sync>,
    /// Per action, its conditions; the first that covers a state is that state's condition.
    /// Where none covers a state the action is predicted to change nothing (MBP) or unknown
    /// (KWIK), and samples there are not learned from.
    pub conditions: Vec<Vec<EffectCondition>>,
    /// Whether predictions apply effects with the domain's obstacle rule
    /// ([`EffectView::apply_effect_blocked`]) rather than [`EffectView::apply_effect`].
    pub obstacles_given: bool,
}

impl std::fmt::Debug for NamedEffects {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("NamedEffects")
            .field("n_effects", &self.effects.n_effects())
            .field("conditions", &self.conditions)
            .field("obstacles_given", &self.obstacles_given)
            .finish()
    }
}

/// How conditions are formed and effects represented.
#[derive(Debug, Clone)]
enum Representation {
    /// One condition per value of `terms & masks[a]`; attribute deltas.
    Masks(Vec<u64>),
    /// Explicit conditions (the key is the condition's index); named effects.
    Named(NamedEffects),
}

/// Effect distributions per (action, condition), learned by counting.
///
/// ## The model
/// Each state has, per action, a condition (the value of `terms & mask`, or the first covering
/// [`EffectCondition`]). For each (action, condition) the learner counts the effects it sees
/// (attribute-delta vectors or named effects, with the episode's end and the mean reward of
/// each), up to `m` samples, after which that key is frozen. The KWIK version predicts the
/// empirical distribution once a key has `m` samples and "I don't know" before; the MBP version
/// predicts it from the first sample on and "no change" with the default reward for conditions
/// never witnessed (as the thesis's robot did). An effect that cannot happen in a state (it
/// would lead off the state space, e.g. through a wall) is predicted as "no change".
#[derive(Debug, Clone)]
pub struct StochasticEffects {
    table: OoTable,
    n_actions: usize,
    representation: Representation,
    m: usize,
    mode: Mode,
    counts: HashMap<(usize, u64), EffectCounts>,
    /// MBP only: count every sample instead of freezing a key after `m`, and tell the planner
    /// when an estimate moved by more than this tolerance (see [`StochasticEffects::keep_counting`]).
    keep_counting: Option<f64>,
}

impl StochasticEffects {
    /// The KWIK learner with attribute-delta effects: states `0..n_states` of `view`, one
    /// condition mask per action, a key known after `m` samples.
    ///
    /// # Errors
    /// A size of 0, `m = 0`, not one mask per action, a mask naming a term the view lacks, or a
    /// view the [`OoTable`] rejects.
    pub fn kwik(
        view: &dyn ObjectView,
        n_states: usize,
        n_actions: usize,
        condition_masks: &[u64],
        m: usize,
    ) -> Result<Self, RlError> {
        Self::build(view, n_states, n_actions, Representation::Masks(condition_masks.to_vec()), m, Mode::Kwik)
    }

    /// The MBP learner with attribute-delta effects: as [`StochasticEffects::kwik`], but it
    /// predicts from the first sample and "no change" with `default_reward` where nothing was seen.
    ///
    /// # Errors
    /// As [`StochasticEffects::kwik`], or a non-finite `default_reward`.
    pub fn mbp(
        view: &dyn ObjectView,
        n_states: usize,
        n_actions: usize,
        condition_masks: &[u64],
        m: usize,
        default_reward: f64,
    ) -> Result<Self, RlError> {
        let mode = mbp_mode(default_reward)?;
        Self::build(view, n_states, n_actions, Representation::Masks(condition_masks.to_vec()), m, mode)
    }

    /// The KWIK learner with named effects: states `0..n_states` of `view` (which gives the
    /// terms), the effects and conditions of `named`, a key known after `m` samples.
    ///
    /// # Errors
    /// A size of 0, `m = 0`, not one condition list per action, a condition naming a term the
    /// view lacks, an effect view with no effects, or a view the [`OoTable`] rejects.
    pub fn kwik_named(
        view: &dyn ObjectView,
        n_states: usize,
        n_actions: usize,
        named: NamedEffects,
        m: usize,
    ) -> Result<Self, RlError> {
        Self::build(view, n_states, n_actions, Representation::Named(named), m, Mode::Kwik)
    }

    /// The MBP learner with named effects: as [`StochasticEffects::kwik_named`], but it predicts
    /// from the first sample and "no change" with `default_reward` where nothing was seen.
    ///
    /// # Errors
    /// As [`StochasticEffects::kwik_named`], or a non-finite `default_reward`.
    pub fn mbp_named(
        view: &dyn ObjectView,
        n_states: usize,
        n_actions: usize,
        named: NamedEffects,
        m: usize,
        default_reward: f64,
    ) -> Result<Self, RlError> {
        let mode = mbp_mode(default_reward)?;
        Self::build(view, n_states, n_actions, Representation::Named(named), m, mode)
    }

    fn build(
        view: &dyn ObjectView,
        n_states: usize,
        n_actions: usize,
        representation: Representation,
        m: usize,
        mode: Mode,
    ) -> Result<Self, RlError> {
        crate::greedy::check_sizes(n_states, n_actions)?;
        crate::model::check_m(m)?;
        let table = OoTable::new(view, n_states)?;
        let all = crate::conjunction::full_mask(table.n_terms());
        let bad_mask = |mask: u64| RlError::BadParameter {
            name: "conditions",
            value: format!("{mask:#b}"),
            expected: "masks using only the view's term bits",
        };
        match &representation {
            Representation::Masks(masks) => {
                if masks.len() != n_actions {
                    return Err(RlError::BadParameter {
                        name: "condition_masks",
                        value: format!("{} masks", masks.len()),
                        expected: "one term mask per action (the terms its condition reads)",
                    });
                }
                if let Some(&bad) = masks.iter().find(|&&mask| mask & !all != 0) {
                    return Err(bad_mask(bad));
                }
            }
            Representation::Named(named) => {
                if named.conditions.len() != n_actions {
                    return Err(RlError::BadParameter {
                        name: "conditions",
                        value: format!("{} condition lists", named.conditions.len()),
                        expected: "one list of conditions per action",
                    });
                }
                for c in named.conditions.iter().flatten() {
                    if let Some(bad) =
                        [c.mask, c.values, c.learn_mask, c.learn_values].into_iter().find(|m| m & !all != 0)
                    {
                        return Err(bad_mask(bad));
                    }
                }
                if named.effects.n_effects() == 0 {
                    return Err(RlError::BadParameter {
                        name: "effects",
                        value: "0 effects".into(),
                        expected: "an effect view with at least one effect",
                    });
                }
            }
        }
        Ok(Self { table, n_actions, representation, m, mode, counts: HashMap::new(), keep_counting: None })
    }

    /// The condition of `action` in `state`: the value of `terms & mask`, or the index of the
    /// first covering [`EffectCondition`] (`None` if none covers it). Panics if an index is out
    /// of range.
    pub fn condition(&self, state: usize, action: usize) -> Option<u64> {
        let terms = self.table.terms(state);
        match &self.representation {
            Representation::Masks(masks) => Some(terms & masks[action]),
            Representation::Named(named) => {
                named.conditions[action].iter().position(|c| c.covers(terms)).map(|i| i as u64)
            }
        }
    }

    /// The same MBP learner, never frozen: it counts every sample, so its estimates keep
    /// improving with every label (an MBP learner is shown one after every prediction). It
    /// reports a change to its planner at each of the first `m` samples of a key, and after that
    /// whenever one of the key's outcome probabilities has moved by more than `tolerance` from
    /// what the planner last used: the planner's model stays within `tolerance` of the learner's
    /// estimates, and a key whose estimate has settled costs no more re-plans. The KWIK learner
    /// stays frozen after `m` (its "known" predictions must not change).
    ///
    /// # Errors
    /// A tolerance that is not a positive finite number.
    pub fn keep_counting(mut self, tolerance: f64) -> Result<Self, RlError> {
        if !(tolerance.is_finite() && tolerance > 0.0) {
            return Err(RlError::BadParameter {
                name: "replan_tolerance",
                value: tolerance.to_string(),
                expected: "a positive probability change, e.g. 0.01",
            });
        }
        self.keep_counting = matches!(self.mode, Mode::Mbp { .. }).then_some(tolerance);
        Ok(self)
    }

    /// Samples recorded for a key (at most `m` unless it keeps counting).
    pub fn n_samples(&self, action: usize, condition: u64) -> usize {
        self.counts.get(&(action, condition)).map_or(0, |c| c.n)
    }

    /// The distinct results recorded for a key.
    pub fn observed(&self, action: usize, condition: u64) -> &[EffectOutcome] {
        self.counts.get(&(action, condition)).map_or(&[], |c| &c.outcomes[..])
    }

    /// Number of (action, condition) keys witnessed so far.
    pub fn n_conditions_seen(&self) -> usize {
        self.counts.len()
    }

    /// The precomputed view.
    pub fn table(&self) -> &OoTable {
        &self.table
    }

    /// The key and effect a transition teaches, or `None` if it teaches nothing (no condition
    /// covers its state, the condition does not learn there, or no effect describes it).
    fn lesson(&self, t: &Transition) -> Option<((usize, u64), Effect)> {
        let condition = self.condition(t.state, t.action)?;
        let effect = match &self.representation {
            Representation::Masks(_) => Effect::Delta(
                self.table
                    .attributes(t.next_state)
                    .iter()
                    .zip(self.table.attributes(t.state))
                    .map(|(new, old)| new.wrapping_sub(*old))
                    .collect(),
            ),
            Representation::Named(named) => {
                let rule = &named.conditions[t.action][condition as usize];
                if !rule.learns_from(self.table.terms(t.state)) {
                    return None;
                }
                let effect = named.effects.effect_of(t.state, t.next_state)?;
                if effect >= named.effects.n_effects() {
                    return None;
                }
                Effect::Named(effect)
            }
        };
        Some(((t.action, condition), effect))
    }

    /// The state `effect` leads to from `state` (the state itself where it cannot happen).
    fn successor(&self, state: usize, effect: &Effect, scratch: &mut Vec<i64>) -> usize {
        let n_states = self.table.n_states();
        let next = match (effect, &self.representation) {
            (Effect::Delta(change), _) => {
                scratch.clear();
                scratch.extend(self.table.attributes(state).iter().zip(change).map(|(v, c)| v.wrapping_add(*c)));
                self.table.state(scratch)
            }
            (Effect::Named(e), Representation::Named(named)) if named.obstacles_given => {
                named.effects.apply_effect_blocked(state, *e)
            }
            (Effect::Named(e), Representation::Named(named)) => named.effects.apply_effect(state, *e),
            (Effect::Named(_), Representation::Masks(_)) => None,
        };
        next.filter(|&s| s < n_states).unwrap_or(state)
    }
}

fn mbp_mode(default_reward: f64) -> Result<Mode, RlError> {
    if !default_reward.is_finite() {
        return Err(RlError::BadParameter {
            name: "default_reward",
            value: default_reward.to_string(),
            expected: "a finite reward, pessimistic: the domain's step cost",
        });
    }
    Ok(Mode::Mbp { default_reward })
}

impl ModelLearner for StochasticEffects {
    fn n_states(&self) -> usize {
        self.table.n_states()
    }

    fn n_actions(&self) -> usize {
        self.n_actions
    }

    fn learn(&mut self, t: &Transition) -> Result<ModelChange, RlError> {
        crate::model_agent::check_transition(t, self.table.n_states(), self.n_actions)?;
        let Some((key, effect)) = self.lesson(t) else {
            return Ok(ModelChange::Unchanged);
        };
        let counts = self.counts.entry(key).or_default();
        if counts.n >= self.m && self.keep_counting.is_none() {
            return Ok(ModelChange::Unchanged);
        }
        counts.n += 1;
        match counts.outcomes.iter_mut().find(|o| o.effect == effect && o.terminal == t.terminal) {
            Some(o) => {
                o.count += 1;
                o.reward_sum += t.reward;
            }
            None => {
                counts.outcomes.push(EffectOutcome { effect, terminal: t.terminal, count: 1, reward_sum: t.reward })
            }
        }
        let changed = match (self.mode, self.keep_counting) {
            (Mode::Kwik, _) => counts.n == self.m,
            (Mode::Mbp { .. }, None) => counts.n <= self.m,
            (Mode::Mbp { .. }, Some(tolerance)) => counts.n <= self.m || counts.drift() > tolerance,
        };
        if changed && self.keep_counting.is_some() {
            counts.mark_planned();
        }
        Ok(if changed { ModelChange::Action(t.action) } else { ModelChange::Unchanged })
    }

    /// Known once the pair's condition has `m` samples (when the KWIK version would predict).
    fn knows(&self, state: usize, action: usize) -> bool {
        let counts = self.condition(state, action).and_then(|key| self.counts.get(&(action, key)));
        counts.is_some_and(|c| c.n >= self.m)
    }

    fn predict(&self, state: usize, action: usize, outcomes: &mut Vec<Outcome>) -> bool {
        outcomes.clear();
        let counts = self.condition(state, action).and_then(|key| self.counts.get(&(action, key)));
        let n = counts.map_or(0, |c| c.n);
        match self.mode {
            Mode::Kwik if n < self.m => return false,
            Mode::Mbp { default_reward } if n == 0 => {
                outcomes.push(Outcome { probability: 1.0, next_state: state, reward: default_reward, terminal: false });
                return true;
            }
            _ => {}
        }
        let Some(counts) = counts else { return false };
        let mut scratch = Vec::new();
        // Effects that lead to the same state (e.g. two blocked movements) are merged by their
        // counts, so a merged probability is one count over n, never a sum of rounded quotients
        // (which can exceed 1).
        let mut merged: Vec<(usize, bool, usize, f64)> = Vec::new();
        for o in &counts.outcomes {
            let next_state = self.successor(state, &o.effect, &mut scratch);
            match merged.iter_mut().find(|m| m.0 == next_state && m.1 == o.terminal) {
                Some(m) => {
                    m.2 += o.count;
                    m.3 += o.reward_sum;
                }
                None => merged.push((next_state, o.terminal, o.count, o.reward_sum)),
            }
        }
        outcomes.extend(merged.into_iter().map(|(next_state, terminal, count, reward_sum)| Outcome {
            probability: count as f64 / n as f64,
            next_state,
            reward: reward_sum / count as f64,
            terminal,
        }));
        true
    }
}

impl MbpAgent {
    /// The MBP-Agent with attribute-delta effects: [`StochasticEffects::mbp`] with the given
    /// condition masks (one per action) and `m` samples per condition before its distribution
    /// is frozen. For effects relative to something in the state (the robot taxi's heading) use
    /// [`MbpAgent::stochastic_effects_named`].
    ///
    /// # Errors
    /// As [`StochasticEffects::mbp`].
    pub fn stochastic_effects(
        view: &dyn ObjectView,
        n_states: usize,
        n_actions: usize,
        condition_masks: &[u64],
        m: usize,
        params: &ValidMbpParams,
    ) -> Result<Self, RlError> {
        let model: BoxedModel =
            Box::new(StochasticEffects::mbp(view, n_states, n_actions, condition_masks, m, params.default_reward())?);
        ModelAgent::with_model(model, params.gamma(), params.pessimistic_value(), params.tolerance())
    }

    /// The robot taxi's MBP-Agent: [`StochasticEffects::mbp_named`] with the effects and
    /// conditions of `named` and `m` samples per condition before its distribution is frozen.
    ///
    /// # Errors
    /// As [`StochasticEffects::mbp_named`].
    pub fn stochastic_effects_named(
        view: &dyn ObjectView,
        n_states: usize,
        n_actions: usize,
        named: NamedEffects,
        m: usize,
        params: &ValidMbpParams,
    ) -> Result<Self, RlError> {
        Self::with_effects(
            StochasticEffects::mbp_named(view, n_states, n_actions, named, m, params.default_reward())?,
            params,
        )
    }

    /// The MBP-Agent planning on `model` (e.g. a [`StochasticEffects::keep_counting`] learner).
    ///
    /// # Errors
    /// Parameters the planner rejects.
    pub fn with_effects(model: StochasticEffects, params: &ValidMbpParams) -> Result<Self, RlError> {
        let model: BoxedModel = Box::new(model);
        ModelAgent::with_model(model, params.gamma(), params.pessimistic_value(), params.tolerance())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::MbpParams;
    use help_mdp::{rng_from_seed, Environment, TabularEnvironment, TabularMdpBuilder};

    /// Cells 0..5 in a row; term 0: at the right end. Action 0 moves right with probability 0.75
    /// (else stays), action 1 ends the episode (+1) at the right end, else costs -1.
    struct Line;

    impl ObjectView for Line {
        fn attribute_names(&self) -> Vec<String> {
            vec!["x".into()]
        }
        fn attributes(&self, state: usize) -> Vec<i64> {
            vec![state as i64]
        }
        fn term_names(&self) -> Vec<String> {
            vec!["at_end".into()]
        }
        fn terms(&self, state: usize) -> u64 {
            u64::from(state == 4)
        }
        fn state_from_attributes(&self, a: &[i64]) -> Option<usize> {
            (a.len() == 1 && (0..5).contains(&a[0])).then(|| a[0] as usize)
        }
    }

    fn env() -> TabularEnvironment {
        let mut b = TabularMdpBuilder::new(5, 2);
        for s in 0..5 {
            if s < 4 {
                b.outcome(s, 0, 0.75, s + 1, -1.0, false).unwrap();
                b.outcome(s, 0, 0.25, s, -1.0, false).unwrap();
                b.outcome(s, 1, 1.0, s, -1.0, false).unwrap();
            } else {
                b.outcome(s, 0, 1.0, s, -1.0, false).unwrap();
                b.outcome(s, 1, 1.0, s, 1.0, true).unwrap();
            }
        }
        b.start(0, 1.0);
        TabularEnvironment::new(b.build().unwrap())
    }

    #[test]
    fn learns_effect_probabilities_per_condition_after_m_samples() {
        let env = env();
        let mut model = StochasticEffects::kwik(&Line, 5, 2, &[1, 1], 400).unwrap();
        let mut rng = rng_from_seed(3);
        let mut outcomes = Vec::new();
        for i in 0..400 {
            assert!(!model.predict(0, 0, &mut outcomes), "unknown before m samples");
            let change = model.learn(&env.step(i % 4, 0, &mut rng)).unwrap();
            assert_eq!(change == ModelChange::Action(0), i == 399);
        }
        // Learned in cells 0-3 (condition at_end = 0), predicted in all of them.
        assert!(model.predict(2, 0, &mut outcomes));
        let right: f64 = outcomes.iter().filter(|o| o.next_state == 3).map(|o| o.probability).sum();
        assert!((right - 0.75).abs() < 0.06, "{right}");
        assert!(!model.predict(4, 0, &mut outcomes), "the other condition is unknown");
        assert_eq!(model.n_conditions_seen(), 1);
    }

    #[test]
    fn effects_merged_into_one_state_have_probability_at_most_one() {
        // A learner that keeps counting, at the line's end, where the effects +1, 0 and +2 all stay
        // put, so they merge into one outcome, whose probability must be exactly 1 for every split of the samples. Summed as
        // quotients it is not: 9/28 + 18/28 + 1/28 is 1.0000000000000002, which the planner refuses.
        let mut outcomes = Vec::new();
        for n in 3..=30 {
            for a in 1..n - 1 {
                for b in 1..n - a {
                    let mut model =
                        StochasticEffects::mbp(&Line, 5, 2, &[0, 0], 1, -1.0).unwrap().keep_counting(0.01).unwrap();
                    for (next_state, times) in [(2, a), (1, b), (3, n - a - b)] {
                        let t = help_mdp::Transition { state: 1, action: 0, reward: -1.0, next_state, terminal: false };
                        for _ in 0..times {
                            let _ = model.learn(&t);
                        }
                    }
                    assert!(model.predict(4, 0, &mut outcomes));
                    assert_eq!(outcomes.len(), 1, "{outcomes:?}");
                    assert_eq!((outcomes[0].next_state, outcomes[0].probability), (4, 1.0), "{a}, {b} of {n}");
                }
            }
        }
    }

    #[test]
    fn the_mbp_version_predicts_no_change_where_nothing_was_seen_and_learns_from_one_sample() {
        let env = env();
        let params = MbpParams::new(0.9, -1.0).check().unwrap();
        let mut agent = MbpAgent::stochastic_effects(&Line, 5, 2, &[1, 1], 20, &params).unwrap();
        assert_eq!(agent.prediction(3, 1).unwrap()[0].next_state, 3);
        let mut rng = rng_from_seed(1);
        use help_mdp::Agent;
        agent.observe(&env.step(4, 1, &mut rng));
        let p = agent.prediction(4, 1).unwrap();
        assert!(p[0].terminal && p[0].reward == 1.0);
        // An effect that leads off the line is "no change": +1 learned in cell 3 predicted at 4.
        let mut model = StochasticEffects::mbp(&Line, 5, 2, &[0, 0], 5, -1.0).unwrap();
        let _ =
            model.learn(&help_mdp::Transition { state: 3, action: 0, reward: -1.0, next_state: 4, terminal: false });
        let mut outcomes = Vec::new();
        assert!(model.predict(4, 0, &mut outcomes));
        assert_eq!(outcomes[0].next_state, 4);
    }

    #[test]
    fn a_learner_that_keeps_counting_improves_past_m_and_replans_only_when_an_estimate_moves() {
        let env = env();
        let mut rng = rng_from_seed(5);
        let mut frozen = StochasticEffects::mbp(&Line, 5, 2, &[1, 1], 4, -1.0).unwrap();
        let tolerance = 0.05;
        let mut counting =
            StochasticEffects::mbp(&Line, 5, 2, &[1, 1], 4, -1.0).unwrap().keep_counting(tolerance).unwrap();
        let mut changes = Vec::new();
        for i in 1..=2000usize {
            let t = env.step((i - 1) % 4, 0, &mut rng);
            let _ = frozen.learn(&t).unwrap();
            let before = counting.counts.get(&(0, 0)).map(|c| (c.planned.clone(), c.planned_n));
            if counting.learn(&t).unwrap() == ModelChange::Action(0) {
                changes.push(i);
            } else if i > 4 {
                // No report: the planner's counts stayed as they were, within the tolerance.
                let c = &counting.counts[&(0, 0)];
                assert_eq!(Some((c.planned.clone(), c.planned_n)), before);
                assert!(c.drift() <= tolerance, "step {i}: drift {}", c.drift());
            }
        }
        assert_eq!(changes[..4], [1, 2, 3, 4], "every one of the first m samples");
        // Later reports come while the estimate still moves by 0.05 and stop once it settles
        // (a probability estimated from n samples moves by about 1/n per sample).
        assert!(changes.len() > 4 && changes.len() < 40, "{changes:?}");
        assert!(*changes.last().unwrap() < 500, "{changes:?}");
        assert_eq!((frozen.n_samples(0, 0), counting.n_samples(0, 0)), (4, 2000));
        let mut outcomes = Vec::new();
        assert!(counting.predict(2, 0, &mut outcomes));
        let right: f64 = outcomes.iter().filter(|o| o.next_state == 3).map(|o| o.probability).sum();
        assert!((right - 0.75).abs() < 0.04, "2,000 samples estimate 0.75: {right}");
        let mut kwik = StochasticEffects::kwik(&Line, 5, 2, &[1, 1], 4).unwrap().keep_counting(tolerance).unwrap();
        for i in 0..10 {
            let _ = kwik.learn(&env.step(i % 4, 0, &mut rng)).unwrap();
        }
        assert_eq!(kwik.n_samples(0, 0), 4, "a KWIK learner's known prediction stays frozen");
        for bad in [0.0, -0.1, f64::NAN, f64::INFINITY] {
            assert!(StochasticEffects::mbp(&Line, 5, 2, &[1, 1], 4, -1.0).unwrap().keep_counting(bad).is_err());
        }
    }

    #[test]
    fn bad_parameters_are_errors() {
        assert!(StochasticEffects::kwik(&Line, 5, 2, &[1], 5).is_err(), "one mask per action");
        assert!(StochasticEffects::kwik(&Line, 5, 2, &[1, 2], 5).is_err(), "a term the view lacks");
        assert!(StochasticEffects::kwik(&Line, 5, 2, &[1, 1], 0).is_err(), "m = 0");
        assert!(StochasticEffects::kwik(&Line, 6, 2, &[1, 1], 1).is_err(), "a state the view lacks");
        assert!(StochasticEffects::mbp(&Line, 5, 2, &[1, 1], 1, f64::NAN).is_err());
        let mut model = StochasticEffects::kwik(&Line, 5, 2, &[1, 1], 1).unwrap();
        let bad = help_mdp::Transition { state: 0, action: 2, reward: 0.0, next_state: 0, terminal: false };
        assert!(model.learn(&bad).is_err());
    }

    /// A robot on cells 0..5 facing east (+1) or west (-1): state `2 x + facing_west`. Action 0
    /// moves one cell ahead with probability 0.75 (else stays; at the edge it stays), action 1
    /// turns around. Term 0: a wall ahead. The motion is the same in the robot's frame but
    /// opposite in attribute deltas, like the robot taxi's.
    struct Shuttle;

    const STAY: usize = 0;
    const AHEAD: usize = 1;
    const TURN: usize = 2;

    fn shuttle_parts(state: usize) -> (i64, i64) {
        ((state / 2) as i64, if state.is_multiple_of(2) { 1 } else { -1 })
    }

    fn shuttle_state(x: i64, dir: i64) -> Option<usize> {
        (0..5).contains(&x).then(|| 2 * x as usize + usize::from(dir < 0))
    }

    impl ObjectView for Shuttle {
        fn attribute_names(&self) -> Vec<String> {
            vec!["x".into(), "facing_west".into()]
        }
        fn attributes(&self, state: usize) -> Vec<i64> {
            vec![(state / 2) as i64, (state % 2) as i64]
        }
        fn term_names(&self) -> Vec<String> {
            vec!["wall_ahead".into()]
        }
        fn terms(&self, state: usize) -> u64 {
            let (x, dir) = shuttle_parts(state);
            u64::from(!(0..5).contains(&(x + dir)))
        }
        fn state_from_attributes(&self, a: &[i64]) -> Option<usize> {
            match a {
                &[x, w] if (0..=1).contains(&w) => shuttle_state(x, 1 - 2 * w),
                _ => None,
            }
        }
    }

    impl EffectView for Shuttle {
        fn n_effects(&self) -> usize {
            3
        }
        fn effect_of(&self, state: usize, next_state: usize) -> Option<usize> {
            (0..3).find(|&e| self.apply_effect(state, e) == Some(next_state))
        }
        fn apply_effect(&self, state: usize, effect: usize) -> Option<usize> {
            let (x, dir) = shuttle_parts(state);
            match effect {
                STAY => Some(state),
                AHEAD => shuttle_state(x + dir, dir),
                TURN => shuttle_state(x, -dir),
                _ => None,
            }
        }
        fn apply_effect_blocked(&self, state: usize, effect: usize) -> Option<usize> {
            self.apply_effect(state, effect).or(Some(state).filter(|_| effect == AHEAD))
        }
    }

    fn shuttle_env() -> TabularEnvironment {
        let mut b = TabularMdpBuilder::new(10, 2);
        for s in 0..10 {
            match Shuttle.apply_effect(s, AHEAD) {
                Some(next) => {
                    b.outcome(s, 0, 0.75, next, -1.0, false).unwrap();
                    b.outcome(s, 0, 0.25, s, -1.0, false).unwrap();
                }
                None => {
                    b.outcome(s, 0, 1.0, s, -1.0, false).unwrap();
                }
            }
            b.outcome(s, 1, 1.0, Shuttle.apply_effect(s, TURN).unwrap(), -1.0, false).unwrap();
        }
        b.start(0, 1.0);
        TabularEnvironment::new(b.build().unwrap())
    }

    /// Forward's one distribution, learned where no wall is ahead, used everywhere.
    fn shuttle_named(obstacles_given: bool) -> NamedEffects {
        let forward =
            if obstacles_given { EffectCondition::new(0, 0).learned_where(1, 0) } else { EffectCondition::new(0, 0) };
        NamedEffects {
            effects: Arc::new(Shuttle),
            conditions: vec![vec![forward], vec![EffectCondition::new(0, 0)]],
            obstacles_given,
        }
    }

    /// The regression test of the robot taxi's "never learns": effects relative to the heading,
    /// learned facing east, must predict the mirror motion facing west. Attribute deltas
    /// predict x + 1 facing west too; named effects get it right.
    #[test]
    fn named_effects_carry_a_heading_relative_motion_over_to_other_headings() {
        let env = shuttle_env();
        let mut rng = rng_from_seed(5);
        let east_samples: Vec<Transition> = (0..200).map(|i| env.step(2 * (i % 4), 0, &mut rng)).collect();
        let west = shuttle_state(3, -1).unwrap();
        let mut outcomes = Vec::new();

        let mut deltas = StochasticEffects::kwik(&Shuttle, 10, 2, &[0, 0], 200).unwrap();
        for t in &east_samples {
            let _ = deltas.learn(t).unwrap();
        }
        assert!(deltas.predict(west, 0, &mut outcomes));
        assert!(outcomes.iter().any(|o| o.next_state == shuttle_state(4, -1).unwrap() && o.probability > 0.5));

        let mut named = StochasticEffects::kwik_named(&Shuttle, 10, 2, shuttle_named(true), 200).unwrap();
        for (i, t) in east_samples.iter().enumerate() {
            assert_eq!(named.learn(t).unwrap() == ModelChange::Action(0), i == 199, "known after m samples");
        }
        assert!(named.predict(west, 0, &mut outcomes));
        let ahead: f64 =
            outcomes.iter().filter(|o| o.next_state == shuttle_state(2, -1).unwrap()).map(|o| o.probability).sum();
        assert!((ahead - 0.75).abs() < 0.1, "{outcomes:?}");
        // Obstacles given: facing the west edge, "ahead" stays, so everything stays.
        let edge = shuttle_state(0, -1).unwrap();
        assert!(named.predict(edge, 0, &mut outcomes));
        assert_eq!(outcomes.len(), 1, "{outcomes:?}");
        assert_eq!((outcomes[0].next_state, outcomes[0].probability), (edge, 1.0));
        // Samples at the wall are not learned from when obstacles are given.
        let before = named.n_samples(0, 0);
        let mut fresh = StochasticEffects::kwik_named(&Shuttle, 10, 2, shuttle_named(true), 5).unwrap();
        let _ = fresh.learn(&env.step(edge, 0, &mut rng)).unwrap();
        assert_eq!(fresh.n_samples(0, 0), 0);
        assert_eq!(before, 200);
    }

    /// The untaught named-effect MBP-Agent predicts "no change" with every action tied; bad input is an error.
    #[test]
    fn the_named_mbp_agent_starts_uninformed_and_rejects_bad_input() {
        let params = MbpParams::new(0.9, -1.0).check().unwrap();
        let agent = MbpAgent::stochastic_effects_named(&Shuttle, 10, 2, shuttle_named(true), 5, &params).unwrap();
        // Untaught: "no change" everywhere, every action tied.
        for s in 0..10 {
            assert_eq!(agent.prediction(s, 0).unwrap()[0].next_state, s);
            assert!((agent.q(s, 0) - agent.q(s, 1)).abs() < 1e-9);
        }
        let named = shuttle_named(false);
        let mut bad = named.clone();
        bad.conditions.pop();
        assert!(StochasticEffects::mbp_named(&Shuttle, 10, 2, bad, 5, -1.0).is_err(), "one list per action");
        let mut bad = named.clone();
        bad.conditions[0] = vec![EffectCondition::new(2, 0)];
        assert!(StochasticEffects::mbp_named(&Shuttle, 10, 2, bad, 5, -1.0).is_err(), "a term the view lacks");
        assert!(StochasticEffects::mbp_named(&Shuttle, 10, 2, named.clone(), 0, -1.0).is_err(), "m = 0");
        assert!(StochasticEffects::mbp_named(&Shuttle, 10, 2, named, 5, f64::NAN).is_err());
    }
}
