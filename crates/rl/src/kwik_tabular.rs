//! KWIK learners of a flat MDP's transitions and rewards (Li, Littman and Walsh 2008; thesis
//! section 3.3.1.1): a [`KwikTabular`] learner predicts a pair's outcomes once it has `m`
//! samples of it and says "I don't know" before.
//!
//! It is a thin [`KwikLearner`] face on help-rl's [`TabularModel`] (the counts R-Max uses), so
//! the two never disagree. With `m = 1` it learns deterministic dynamics exactly
//! ([`KwikTabular::deterministic`]); with larger `m` it predicts the empirical outcome
//! distribution of its first `m` samples ([`KwikTabular::stochastic`]).

use crate::online::KwikLearner;
use crate::{RlError, TabularModel};
use help_mdp::{Outcome, Transition};

/// One observed result of a (state, action) pair: the label a [`KwikTabular`] learns from.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sample {
    /// The state reached.
    pub next_state: usize,
    /// The reward received.
    pub reward: f64,
    /// Whether the episode ended.
    pub terminal: bool,
}

/// KWIK transitions and rewards of a flat MDP, known after `m` samples per pair.
#[derive(Debug, Clone, PartialEq)]
pub struct KwikTabular {
    model: TabularModel,
}

impl KwikTabular {
    /// Deterministic dynamics: a pair is known after one sample.
    ///
    /// # Errors
    /// A size of 0.
    pub fn deterministic(n_states: usize, n_actions: usize) -> Result<Self, RlError> {
        Self::stochastic(n_states, n_actions, 1)
    }

    /// Stochastic dynamics: a pair is known after `m` samples and then predicts their empirical
    /// distribution (outcome frequencies, mean rewards).
    ///
    /// # Errors
    /// A size of 0 or `m = 0`.
    pub fn stochastic(n_states: usize, n_actions: usize, m: usize) -> Result<Self, RlError> {
        Ok(Self { model: TabularModel::new(n_states, n_actions, m)? })
    }

    /// The underlying counts.
    pub fn model(&self) -> &TabularModel {
        &self.model
    }
}

impl KwikLearner for KwikTabular {
    type Input = (usize, usize);
    type Prediction = Vec<Outcome>;
    type Label = Sample;

    /// The pair's empirical outcomes once it has `m` samples; `None` before, and for indices out
    /// of range.
    fn predict(&self, &(state, action): &(usize, usize)) -> Option<Vec<Outcome>> {
        if state >= self.model.n_states() || action >= self.model.n_actions() {
            return None;
        }
        self.model.known_outcomes(state, action)
    }

    fn learn(&mut self, &(state, action): &(usize, usize), label: &Sample) -> Result<(), RlError> {
        let t =
            Transition { state, action, reward: label.reward, next_state: label.next_state, terminal: label.terminal };
        self.model.record(&t).map(|_| ())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::online::{KwikToMbp, MbpLearner};

    #[test]
    fn deterministic_pairs_are_known_after_one_sample() {
        let mut k = KwikTabular::deterministic(3, 2).unwrap();
        assert_eq!(k.predict(&(0, 1)), None);
        k.learn(&(0, 1), &Sample { next_state: 2, reward: -1.0, terminal: false }).unwrap();
        assert_eq!(
            k.predict(&(0, 1)),
            Some(vec![Outcome { probability: 1.0, next_state: 2, reward: -1.0, terminal: false }])
        );
        assert_eq!(k.predict(&(9, 0)), None);
        assert!(k.learn(&(9, 0), &Sample { next_state: 0, reward: 0.0, terminal: false }).is_err());
    }

    #[test]
    fn stochastic_pairs_predict_their_empirical_distribution_after_m() {
        let mut k = KwikTabular::stochastic(3, 1, 4).unwrap();
        for next_state in [1, 2, 1, 1] {
            assert_eq!(k.predict(&(0, 0)), None);
            k.learn(&(0, 0), &Sample { next_state, reward: next_state as f64, terminal: false }).unwrap();
        }
        let p = k.predict(&(0, 0)).unwrap();
        assert_eq!(p.len(), 2);
        assert_eq!((p[0].next_state, p[0].probability), (1, 0.75));
        assert_eq!((p[1].next_state, p[1].probability, p[1].reward), (2, 0.25, 2.0));
        assert!(KwikTabular::stochastic(3, 1, 0).is_err());
    }

    #[test]
    fn as_an_mbp_it_predicts_the_default_until_known() {
        let stay = vec![Outcome { probability: 1.0, next_state: 0, reward: -10.0, terminal: false }];
        let mut mbp = KwikToMbp::new(KwikTabular::deterministic(2, 1).unwrap(), stay.clone());
        assert_eq!(mbp.predict(&(0, 0)), stay);
        mbp.learn(&(0, 0), &Sample { next_state: 1, reward: 1.0, terminal: true }).unwrap();
        mbp.learn(&(0, 0), &Sample { next_state: 0, reward: 5.0, terminal: false }).unwrap();
        assert_eq!(mbp.predict(&(0, 0))[0].next_state, 1);
        assert_eq!((mbp.n_labels(), mbp.n_shown()), (2, 1));
    }
}
