//! A tabular model learner that is KWIK in the sense of Li, Littman and Walsh (2008): for each
//! (state, action) pair it counts visits, next states, terminal outcomes and rewards, and a pair
//! becomes *known* after `m` visits; before that its prediction is "I don't know".
//!
//! R-Max (`rmax`) plans on it through `planner`; the apprenticeship learners can use the same
//! counts. Once a pair is known its model is frozen (later samples are not recorded), as in
//! Brafman and Tennenholtz (2002): the plan built when it became known stays consistent with it.

use crate::greedy::check_sizes;
use crate::RlError;
use help_mdp::{Outcome, TabularMdp, Transition};

/// What a pair's visits produced: one distinct `(next_state, terminal)` result and its tallies.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ObservedOutcome {
    /// The state reached.
    pub next_state: usize,
    /// Whether the transition ended the episode.
    pub terminal: bool,
    /// How many recorded visits gave this result.
    pub count: usize,
    /// The sum of the rewards of those visits.
    pub reward_sum: f64,
}

/// What [`TabularModel::record`] did with a transition.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[must_use]
pub enum Recorded {
    /// The sample was counted; the pair is still unknown.
    Counted,
    /// The sample was counted and made the pair known (its `m`-th visit): replan now.
    BecameKnown,
    /// The pair was already known; the sample was not recorded.
    AlreadyKnown,
}

/// Visit counts and empirical outcomes per (state, action) pair, known after `m` visits.
#[derive(Debug, Clone, PartialEq)]
pub struct TabularModel {
    n_states: usize,
    n_actions: usize,
    m: usize,
    visits: Vec<usize>,
    outcomes: Vec<Vec<ObservedOutcome>>,
    n_known: usize,
}

impl TabularModel {
    /// An empty model of `n_states` x `n_actions` whose pairs become known after `m` visits.
    ///
    /// # Errors
    /// A size of 0 or `m = 0`.
    pub fn new(n_states: usize, n_actions: usize, m: usize) -> Result<Self, RlError> {
        check_sizes(n_states, n_actions)?;
        check_m(m)?;
        let n_pairs = n_states * n_actions;
        Ok(Self { n_states, n_actions, m, visits: vec![0; n_pairs], outcomes: vec![Vec::new(); n_pairs], n_known: 0 })
    }

    /// Number of states.
    pub fn n_states(&self) -> usize {
        self.n_states
    }

    /// Number of actions.
    pub fn n_actions(&self) -> usize {
        self.n_actions
    }

    /// Visits after which a pair is known.
    pub fn m(&self) -> usize {
        self.m
    }

    /// Records one transition of experience (the agent's own, a teacher's trace step, or one
    /// whose reward or action an instructor replaced).
    ///
    /// # Errors
    /// An index out of range or a non-finite reward; the model is then unchanged.
    pub fn record(&mut self, t: &Transition) -> Result<Recorded, RlError> {
        let pair = self.checked_pair(t.state, t.action)?;
        if t.next_state >= self.n_states {
            return Err(RlError::StateOutOfRange { state: t.next_state, n_states: self.n_states });
        }
        if !t.reward.is_finite() {
            return Err(RlError::NonFiniteReward { state: t.state, action: t.action, reward: t.reward });
        }
        if self.visits[pair] >= self.m {
            return Ok(Recorded::AlreadyKnown);
        }
        self.visits[pair] += 1;
        let list = &mut self.outcomes[pair];
        match list.iter_mut().find(|o| o.next_state == t.next_state && o.terminal == t.terminal) {
            Some(o) => {
                o.count += 1;
                o.reward_sum += t.reward;
            }
            None => list.push(ObservedOutcome {
                next_state: t.next_state,
                terminal: t.terminal,
                count: 1,
                reward_sum: t.reward,
            }),
        }
        if self.visits[pair] == self.m {
            self.n_known += 1;
            return Ok(Recorded::BecameKnown);
        }
        Ok(Recorded::Counted)
    }

    /// Recorded visits of a pair (at most `m`). Panics if an index is out of range.
    pub fn visits(&self, state: usize, action: usize) -> usize {
        self.visits[self.pair(state, action)]
    }

    /// Whether a pair has been visited `m` times. Panics if an index is out of range.
    pub fn is_known(&self, state: usize, action: usize) -> bool {
        self.visits(state, action) >= self.m
    }

    /// How many pairs are known.
    pub fn n_known(&self) -> usize {
        self.n_known
    }

    /// The distinct results of a pair's recorded visits, in the order first seen.
    /// Panics if an index is out of range.
    pub fn observed(&self, state: usize, action: usize) -> &[ObservedOutcome] {
        &self.outcomes[self.pair(state, action)]
    }

    /// The mean recorded reward of a pair, `None` if it was never visited.
    pub fn mean_reward(&self, state: usize, action: usize) -> Option<f64> {
        let n = self.visits(state, action);
        (n > 0).then(|| self.observed(state, action).iter().map(|o| o.reward_sum).sum::<f64>() / n as f64)
    }

    /// The fraction of a pair's recorded visits that ended the episode, `None` if never visited.
    pub fn terminal_fraction(&self, state: usize, action: usize) -> Option<f64> {
        let n = self.visits(state, action);
        (n > 0).then(|| {
            self.observed(state, action).iter().filter(|o| o.terminal).map(|o| o.count).sum::<usize>() as f64 / n as f64
        })
    }

    /// The empirical model of a pair from its recorded visits, known or not: one [`Outcome`] per
    /// distinct result with probability `count / visits` and that result's mean reward.
    /// Empty if the pair was never visited.
    pub fn empirical_outcomes(&self, state: usize, action: usize) -> Vec<Outcome> {
        let n = self.visits(state, action) as f64;
        self.observed(state, action)
            .iter()
            .map(|o| Outcome {
                probability: o.count as f64 / n,
                next_state: o.next_state,
                reward: o.reward_sum / o.count as f64,
                terminal: o.terminal,
            })
            .collect()
    }

    /// The KWIK prediction of a pair: its empirical model once known, `None` ("I don't know")
    /// before.
    pub fn known_outcomes(&self, state: usize, action: usize) -> Option<Vec<Outcome>> {
        self.is_known(state, action).then(|| self.empirical_outcomes(state, action))
    }

    /// The optimistic model R-Max plans on, as an explicit MDP of `n_states + 1` states (thesis
    /// Algorithm 3): known pairs follow their empirical model; unknown pairs, and every action of
    /// the fictitious state `S_o = n_states`, move to `S_o` with reward `rmax`, so `S_o` is worth
    /// Rmax/(1-gamma). The start distribution is state 0 (planning does not use it).
    ///
    /// [`crate::OptimisticPlanner`] computes the same values without building this MDP; this is
    /// for inspection, export and tests.
    ///
    /// # Errors
    /// A non-finite `rmax`.
    pub fn optimistic_mdp(&self, rmax: f64) -> Result<TabularMdp, RlError> {
        if !rmax.is_finite() {
            return Err(RlError::BadParameter {
                name: "rmax",
                value: rmax.to_string(),
                expected: "a finite upper bound on the reward",
            });
        }
        let fictitious = self.n_states;
        let to_fictitious = vec![Outcome { probability: 1.0, next_state: fictitious, reward: rmax, terminal: false }];
        let mut table = Vec::with_capacity((self.n_states + 1) * self.n_actions);
        for state in 0..self.n_states {
            for action in 0..self.n_actions {
                table.push(self.known_outcomes(state, action).unwrap_or_else(|| to_fictitious.clone()));
            }
        }
        for _ in 0..self.n_actions {
            table.push(to_fictitious.clone());
        }
        Ok(TabularMdp::new(self.n_states + 1, self.n_actions, table, vec![(0, 1.0)])?)
    }

    fn pair(&self, state: usize, action: usize) -> usize {
        assert!(state < self.n_states && action < self.n_actions, "pair ({state}, {action}) is out of range");
        state * self.n_actions + action
    }

    fn checked_pair(&self, state: usize, action: usize) -> Result<usize, RlError> {
        if state >= self.n_states {
            return Err(RlError::StateOutOfRange { state, n_states: self.n_states });
        }
        if action >= self.n_actions {
            return Err(RlError::ActionOutOfRange { action, n_actions: self.n_actions });
        }
        Ok(state * self.n_actions + action)
    }
}

pub(crate) fn check_m(m: usize) -> Result<(), RlError> {
    if m == 0 {
        return Err(RlError::BadParameter {
            name: "m",
            value: "0".into(),
            expected: "at least 1 visit before a pair is known: 1 for deterministic domains, more for stochastic ones",
        });
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn t(state: usize, action: usize, reward: f64, next_state: usize, terminal: bool) -> Transition {
        Transition { state, action, reward, next_state, terminal }
    }

    #[test]
    fn a_pair_becomes_known_on_its_mth_visit_and_is_then_frozen() {
        let mut model = TabularModel::new(3, 2, 3).unwrap();
        assert_eq!(model.record(&t(0, 1, 1.0, 1, false)).unwrap(), Recorded::Counted);
        assert_eq!(model.known_outcomes(0, 1), None);
        assert_eq!(model.record(&t(0, 1, 3.0, 2, true)).unwrap(), Recorded::Counted);
        assert_eq!(model.record(&t(0, 1, 2.0, 1, false)).unwrap(), Recorded::BecameKnown);
        assert_eq!(model.record(&t(0, 1, 100.0, 0, false)).unwrap(), Recorded::AlreadyKnown);
        assert!(model.is_known(0, 1) && !model.is_known(0, 0));
        assert_eq!((model.visits(0, 1), model.n_known()), (3, 1));
        assert_eq!(model.mean_reward(0, 1), Some(2.0));
        assert_eq!(model.terminal_fraction(0, 1), Some(1.0 / 3.0));
        assert_eq!(model.mean_reward(1, 1), None);
        let outcomes = model.known_outcomes(0, 1).unwrap();
        assert_eq!(outcomes.len(), 2);
        assert_eq!(outcomes[0], Outcome { probability: 2.0 / 3.0, next_state: 1, reward: 1.5, terminal: false });
        assert_eq!(outcomes[1], Outcome { probability: 1.0 / 3.0, next_state: 2, reward: 3.0, terminal: true });
    }

    #[test]
    fn the_same_state_reached_terminally_or_not_is_two_outcomes() {
        let mut model = TabularModel::new(2, 1, 2).unwrap();
        let _ = model.record(&t(0, 0, 0.0, 1, false)).unwrap();
        let _ = model.record(&t(0, 0, 0.0, 1, true)).unwrap();
        assert_eq!(model.observed(0, 0).len(), 2);
    }

    #[test]
    fn bad_transitions_are_errors_and_change_nothing() {
        let mut model = TabularModel::new(2, 2, 1).unwrap();
        let before = model.clone();
        assert!(matches!(model.record(&t(2, 0, 0.0, 0, false)), Err(RlError::StateOutOfRange { state: 2, .. })));
        assert!(matches!(model.record(&t(0, 0, 0.0, 7, false)), Err(RlError::StateOutOfRange { state: 7, .. })));
        assert!(matches!(model.record(&t(0, 2, 0.0, 0, false)), Err(RlError::ActionOutOfRange { action: 2, .. })));
        assert!(matches!(model.record(&t(0, 0, f64::INFINITY, 0, false)), Err(RlError::NonFiniteReward { .. })));
        assert_eq!(model, before);
    }

    #[test]
    fn m_and_sizes_must_be_positive() {
        assert!(matches!(TabularModel::new(2, 2, 0), Err(RlError::BadParameter { name: "m", .. })));
        assert!(matches!(TabularModel::new(0, 2, 1), Err(RlError::BadParameter { name: "n_states", .. })));
        assert!(matches!(TabularModel::new(2, 0, 1), Err(RlError::BadParameter { name: "n_actions", .. })));
    }

    #[test]
    fn the_optimistic_mdp_sends_unknown_pairs_to_a_fictitious_state() {
        let mut model = TabularModel::new(2, 2, 1).unwrap();
        let _ = model.record(&t(0, 0, -1.0, 1, false)).unwrap();
        let mdp = model.optimistic_mdp(5.0).unwrap();
        assert_eq!((mdp.n_states(), mdp.n_actions()), (3, 2));
        assert_eq!(mdp.outcomes(0, 0), &[Outcome { probability: 1.0, next_state: 1, reward: -1.0, terminal: false }]);
        let to_fictitious = Outcome { probability: 1.0, next_state: 2, reward: 5.0, terminal: false };
        assert_eq!(mdp.outcomes(0, 1), &[to_fictitious]);
        assert_eq!(mdp.outcomes(2, 1), &[to_fictitious]);
        assert!(model.optimistic_mdp(f64::NAN).is_err());
    }

    proptest! {
        #[test]
        fn empirical_probabilities_sum_to_one_and_counts_to_visits(
            m in 1usize..20,
            steps in prop::collection::vec((0usize..3, 0usize..2, -5.0f64..5.0, 0usize..3, any::<bool>()), 1..80),
        ) {
            let mut model = TabularModel::new(3, 2, m).unwrap();
            let mut became_known = 0;
            for &(s, a, r, s2, terminal) in &steps {
                if model.record(&t(s, a, r, s2, terminal)).unwrap() == Recorded::BecameKnown {
                    became_known += 1;
                }
            }
            prop_assert_eq!(became_known, model.n_known());
            for s in 0..3 {
                for a in 0..2 {
                    let expected_visits = steps.iter().filter(|x| x.0 == s && x.1 == a).count().min(m);
                    prop_assert_eq!(model.visits(s, a), expected_visits);
                    prop_assert_eq!(model.observed(s, a).iter().map(|o| o.count).sum::<usize>(), expected_visits);
                    let outcomes = model.empirical_outcomes(s, a);
                    if expected_visits == 0 {
                        prop_assert!(outcomes.is_empty());
                    } else {
                        let total: f64 = outcomes.iter().map(|o| o.probability).sum();
                        prop_assert!((total - 1.0).abs() < 1e-12);
                        let mean: f64 = outcomes.iter().map(|o| o.probability * o.reward).sum();
                        prop_assert!((mean - model.mean_reward(s, a).unwrap()).abs() < 1e-9);
                    }
                    prop_assert_eq!(model.known_outcomes(s, a).is_some(), expected_visits == m);
                }
            }
            // The optimistic MDP passes help-mdp's checks (probabilities sum to 1 everywhere).
            prop_assert!(model.optimistic_mdp(5.0).is_ok());
        }
    }
}
