//! Stochastic condition-effect learning for the robot taxi (thesis section 3.4.2): the
//! conditions are given, as a mask over the term bits per action; the effects and their
//! probabilities are learned with KWIK counts (Li, Littman and Walsh 2008), as in the
//! "Stochastic STRIPS / OO-MDP operators" of Walsh, Subramanian, Littman and Diuk (2010).
//!
//! [`StochasticEffects`] is a [`crate::ModelLearner`]; [`crate::MbpAgent::stochastic_effects`]
//! is the robot's MBP-Agent, and `ModelAgent::with_model` with [`StochasticEffects::kwik`] the
//! optimistic autonomous counterpart.

use crate::model_agent::{BoxedModel, MbpAgent, ModelAgent, ModelChange, ModelLearner, ValidMbpParams};
use crate::oo_table::OoTable;
use crate::RlError;
use help_mdp::{ObjectView, Outcome, Transition};
use std::collections::HashMap;

/// One observed result of an action under a condition: the change of every attribute, whether
/// the episode ended, and its tallies.
#[derive(Debug, Clone, PartialEq)]
pub struct EffectOutcome {
    /// `attributes(s') - attributes(s)`, attribute by attribute.
    pub effect: Vec<i64>,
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
}

/// Whether unknown predictions are "I don't know" (KWIK) or "no change" (MBP).
#[derive(Debug, Clone, Copy, PartialEq)]
enum Mode {
    Kwik,
    Mbp { default_reward: f64 },
}

/// Effect distributions per (action, condition value), learned by counting.
///
/// ## The model
/// The condition of action `a` in state `s` is `terms(s) & masks[a]`. For each (action,
/// condition) the learner counts the *effect vectors* it sees (attribute changes, with the
/// episode's end and the mean reward of each), up to `m` samples, after which that key is
/// frozen. The KWIK version predicts the empirical distribution once a key has `m` samples and
/// "I don't know" before; the MBP version predicts it from the first sample on and "no change"
/// with the default reward for conditions never witnessed (as the thesis's robot did). An effect
/// that would lead off the state space (attributes no state has, e.g. through a wall) is
/// predicted as "no change".
#[derive(Debug, Clone)]
pub struct StochasticEffects {
    table: OoTable,
    n_actions: usize,
    masks: Vec<u64>,
    m: usize,
    mode: Mode,
    counts: HashMap<(usize, u64), EffectCounts>,
}

impl StochasticEffects {
    /// The KWIK learner: states `0..n_states` of `view`, one condition mask per action, a key
    /// known after `m` samples.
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
        Self::build(view, n_states, n_actions, condition_masks, m, Mode::Kwik)
    }

    /// The MBP learner: as [`StochasticEffects::kwik`], but it predicts from the first sample and
    /// "no change" with `default_reward` where nothing was seen.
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
        if !default_reward.is_finite() {
            return Err(RlError::BadParameter {
                name: "default_reward",
                value: default_reward.to_string(),
                expected: "a finite reward, pessimistic: the domain's step cost",
            });
        }
        Self::build(view, n_states, n_actions, condition_masks, m, Mode::Mbp { default_reward })
    }

    fn build(
        view: &dyn ObjectView,
        n_states: usize,
        n_actions: usize,
        condition_masks: &[u64],
        m: usize,
        mode: Mode,
    ) -> Result<Self, RlError> {
        crate::greedy::check_sizes(n_states, n_actions)?;
        crate::model::check_m(m)?;
        if condition_masks.len() != n_actions {
            return Err(RlError::BadParameter {
                name: "condition_masks",
                value: format!("{} masks", condition_masks.len()),
                expected: "one term mask per action (the terms its condition reads)",
            });
        }
        let table = OoTable::new(view, n_states)?;
        let all = crate::conjunction::full_mask(table.n_terms());
        if let Some(bad) = condition_masks.iter().find(|&&mask| mask & !all != 0) {
            return Err(RlError::BadParameter {
                name: "condition_masks",
                value: format!("{bad:#b}"),
                expected: "masks using only the view's term bits",
            });
        }
        Ok(Self { table, n_actions, masks: condition_masks.to_vec(), m, mode, counts: HashMap::new() })
    }

    /// The condition value of `action` in `state`. Panics if an index is out of range.
    pub fn condition(&self, state: usize, action: usize) -> u64 {
        self.table.terms(state) & self.masks[action]
    }

    /// Samples recorded for a key (at most `m`).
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
}

impl ModelLearner for StochasticEffects {
    fn n_states(&self) -> usize {
        self.table.n_states()
    }

    fn n_actions(&self) -> usize {
        self.n_actions
    }

    fn learn(&mut self, t: &Transition) -> Result<ModelChange, RlError> {
        let n_states = self.table.n_states();
        for state in [t.state, t.next_state] {
            if state >= n_states {
                return Err(RlError::StateOutOfRange { state, n_states });
            }
        }
        if t.action >= self.n_actions {
            return Err(RlError::ActionOutOfRange { action: t.action, n_actions: self.n_actions });
        }
        if !t.reward.is_finite() {
            return Err(RlError::NonFiniteReward { state: t.state, action: t.action, reward: t.reward });
        }
        let key = (t.action, self.condition(t.state, t.action));
        let effect: Vec<i64> = self
            .table
            .attributes(t.next_state)
            .iter()
            .zip(self.table.attributes(t.state))
            .map(|(new, old)| new.wrapping_sub(*old))
            .collect();
        let counts = self.counts.entry(key).or_default();
        if counts.n >= self.m {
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
        let changed = match self.mode {
            Mode::Kwik => counts.n == self.m,
            Mode::Mbp { .. } => true,
        };
        Ok(if changed { ModelChange::Action(t.action) } else { ModelChange::Unchanged })
    }

    fn predict(&self, state: usize, action: usize, outcomes: &mut Vec<Outcome>) -> bool {
        outcomes.clear();
        let counts = self.counts.get(&(action, self.condition(state, action)));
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
        let old = self.table.attributes(state);
        let mut new = vec![0i64; old.len()];
        for o in &counts.outcomes {
            for (slot, (value, change)) in new.iter_mut().zip(old.iter().zip(&o.effect)) {
                *slot = value.wrapping_add(*change);
            }
            outcomes.push(Outcome {
                probability: o.count as f64 / n as f64,
                next_state: self.table.state(&new).unwrap_or(state),
                reward: o.reward_sum / o.count as f64,
                terminal: o.terminal,
            });
        }
        true
    }
}

impl MbpAgent {
    /// The robot taxi's MBP-Agent: [`StochasticEffects::mbp`] with the given condition masks
    /// (one per action) and `m` samples per condition before its distribution is frozen.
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
        ModelAgent::with_model(model, params.gamma(), 0.0, params.tolerance())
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
}
