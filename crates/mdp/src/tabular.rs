//! The checked tabular MDP: every (state, action) pair's outcomes and the start distribution.
//!
//! Built once through [`TabularMdpBuilder`] (or [`TabularMdp::new`]), checked on construction,
//! then read by the planners in `solve` and `policy`. Outcomes are stored contiguously
//! (one offset per pair) so a sweep of value iteration walks memory in order.

use crate::MdpError;

/// Tolerance on a pair's total outcome probability (and on the start distribution).
const PROBABILITY_TOLERANCE: f64 = 1e-9;

/// One possible result of taking an action in a state.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Outcome {
    /// Probability of this outcome, in [0, 1].
    pub probability: f64,
    /// The state reached.
    pub next_state: usize,
    /// The reward received.
    pub reward: f64,
    /// Whether the episode ends with this transition (the next state's value is not counted).
    pub terminal: bool,
}

/// A finite MDP whose tables have been checked: indices in range, probabilities summing to 1,
/// finite rewards, a valid start distribution.
#[derive(Debug, Clone, PartialEq)]
pub struct TabularMdp {
    n_states: usize,
    n_actions: usize,
    /// `offsets[s * n_actions + a] .. offsets[s * n_actions + a + 1]` indexes `outcomes`.
    offsets: Vec<usize>,
    outcomes: Vec<Outcome>,
    start: Vec<(usize, f64)>,
    /// Whether every pair has exactly one outcome (computed once: the evaluator asks per policy).
    deterministic: bool,
}

impl TabularMdp {
    /// Builds and checks an MDP from one outcome list per pair, in order
    /// `s * n_actions + a`, and a start distribution of `(state, probability)`.
    pub fn new(
        n_states: usize,
        n_actions: usize,
        outcomes_per_pair: Vec<Vec<Outcome>>,
        start: Vec<(usize, f64)>,
    ) -> Result<Self, MdpError> {
        if n_states == 0 || n_actions == 0 {
            return Err(MdpError::Empty { n_states, n_actions });
        }
        let n_pairs = n_states * n_actions;
        if outcomes_per_pair.len() != n_pairs {
            return Err(MdpError::SizeMismatch {
                what: "the outcome table",
                got: outcomes_per_pair.len(),
                expected: n_pairs,
            });
        }
        let mut offsets = Vec::with_capacity(n_pairs + 1);
        let mut outcomes = Vec::with_capacity(outcomes_per_pair.iter().map(Vec::len).sum());
        offsets.push(0);
        for (pair, list) in outcomes_per_pair.into_iter().enumerate() {
            let (state, action) = (pair / n_actions, pair % n_actions);
            if list.is_empty() {
                return Err(MdpError::NoOutcome { state, action });
            }
            let mut sum = 0.0;
            for outcome in &list {
                if !(0.0..=1.0).contains(&outcome.probability) {
                    return Err(MdpError::BadProbability { state, action, probability: outcome.probability });
                }
                if outcome.next_state >= n_states {
                    return Err(MdpError::StateOutOfRange { state: outcome.next_state, n_states });
                }
                if !outcome.reward.is_finite() {
                    return Err(MdpError::NonFiniteReward { state, action, reward: outcome.reward });
                }
                sum += outcome.probability;
            }
            if (sum - 1.0).abs() > PROBABILITY_TOLERANCE {
                return Err(MdpError::ProbabilitiesDoNotSumToOne { state, action, sum });
            }
            outcomes.extend(list);
            offsets.push(outcomes.len());
        }
        check_start(&start, n_states)?;
        let deterministic = offsets.windows(2).all(|w| w[1] - w[0] == 1);
        Ok(Self { n_states, n_actions, offsets, outcomes, start, deterministic })
    }

    /// Number of states.
    pub fn n_states(&self) -> usize {
        self.n_states
    }

    /// Number of actions.
    pub fn n_actions(&self) -> usize {
        self.n_actions
    }

    /// The outcomes of taking `action` in `state`. Indices must be in range (checked by debug assertion;
    /// use [`TabularMdp::checked_outcomes`] for untrusted indices).
    #[inline]
    pub fn outcomes(&self, state: usize, action: usize) -> &[Outcome] {
        debug_assert!(state < self.n_states && action < self.n_actions);
        let pair = state * self.n_actions + action;
        &self.outcomes[self.offsets[pair]..self.offsets[pair + 1]]
    }

    /// The one outcome of a pair of a deterministic MDP, read without the offset table (one
    /// memory access instead of two: policy evaluation reads one pair per state).
    #[inline]
    pub(crate) fn deterministic_outcome(&self, state: usize, action: usize) -> &Outcome {
        debug_assert!(self.deterministic && state < self.n_states && action < self.n_actions);
        &self.outcomes[state * self.n_actions + action]
    }

    /// The outcomes of a pair, or an error if an index is out of range.
    pub fn checked_outcomes(&self, state: usize, action: usize) -> Result<&[Outcome], MdpError> {
        self.check_state(state)?;
        if action >= self.n_actions {
            return Err(MdpError::ActionOutOfRange { action, n_actions: self.n_actions });
        }
        Ok(self.outcomes(state, action))
    }

    /// The start distribution as `(state, probability)` pairs.
    pub fn start_distribution(&self) -> &[(usize, f64)] {
        &self.start
    }

    /// The states with positive start probability, in increasing order.
    pub fn start_states(&self) -> Vec<usize> {
        let mut states: Vec<usize> = self.start.iter().filter(|(_, p)| *p > 0.0).map(|(s, _)| *s).collect();
        states.sort_unstable();
        states.dedup();
        states
    }

    /// Whether every pair has exactly one outcome (a deterministic MDP).
    pub fn is_deterministic(&self) -> bool {
        self.deterministic
    }

    /// The largest absolute reward of any outcome.
    pub fn max_abs_reward(&self) -> f64 {
        self.outcomes.iter().map(|o| o.reward.abs()).fold(0.0, f64::max)
    }

    /// Total number of stored outcomes (the size of the transition table).
    pub fn n_outcomes(&self) -> usize {
        self.outcomes.len()
    }

    /// An error unless `state < n_states`.
    pub fn check_state(&self, state: usize) -> Result<(), MdpError> {
        if state >= self.n_states {
            return Err(MdpError::StateOutOfRange { state, n_states: self.n_states });
        }
        Ok(())
    }
}

fn check_start(start: &[(usize, f64)], n_states: usize) -> Result<(), MdpError> {
    if start.is_empty() {
        return Err(MdpError::BadStartDistribution { problem: "is empty".into() });
    }
    let mut sum = 0.0;
    for &(state, probability) in start {
        if state >= n_states {
            return Err(MdpError::StateOutOfRange { state, n_states });
        }
        if !(0.0..=1.0).contains(&probability) {
            return Err(MdpError::BadStartDistribution {
                problem: format!("gives state {state} probability {probability}"),
            });
        }
        sum += probability;
    }
    if (sum - 1.0).abs() > PROBABILITY_TOLERANCE {
        return Err(MdpError::BadStartDistribution { problem: format!("sums to {sum}") });
    }
    Ok(())
}

/// Collects outcomes pair by pair, then checks them all in [`TabularMdpBuilder::build`].
#[derive(Debug, Clone)]
pub struct TabularMdpBuilder {
    n_states: usize,
    n_actions: usize,
    outcomes: Vec<Vec<Outcome>>,
    start: Vec<(usize, f64)>,
}

impl TabularMdpBuilder {
    /// An empty table for `n_states` states and `n_actions` actions.
    pub fn new(n_states: usize, n_actions: usize) -> Self {
        Self { n_states, n_actions, outcomes: vec![Vec::new(); n_states * n_actions], start: Vec::new() }
    }

    /// Adds one outcome to the pair `(state, action)`; out-of-range indices are reported by `build`.
    pub fn outcome(
        &mut self,
        state: usize,
        action: usize,
        probability: f64,
        next_state: usize,
        reward: f64,
        terminal: bool,
    ) -> Result<&mut Self, MdpError> {
        if state >= self.n_states {
            return Err(MdpError::StateOutOfRange { state, n_states: self.n_states });
        }
        if action >= self.n_actions {
            return Err(MdpError::ActionOutOfRange { action, n_actions: self.n_actions });
        }
        self.outcomes[state * self.n_actions + action].push(Outcome { probability, next_state, reward, terminal });
        Ok(self)
    }

    /// Adds a start state with the given probability.
    pub fn start(&mut self, state: usize, probability: f64) -> &mut Self {
        self.start.push((state, probability));
        self
    }

    /// Makes the start distribution uniform over `states`.
    pub fn uniform_start(&mut self, states: &[usize]) -> &mut Self {
        let p = 1.0 / states.len().max(1) as f64;
        self.start = states.iter().map(|&s| (s, p)).collect();
        self
    }

    /// Checks everything and returns the MDP.
    pub fn build(self) -> Result<TabularMdp, MdpError> {
        TabularMdp::new(self.n_states, self.n_actions, self.outcomes, self.start)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn one(next_state: usize, reward: f64) -> Vec<Outcome> {
        vec![Outcome { probability: 1.0, next_state, reward, terminal: false }]
    }

    #[test]
    fn probabilities_must_sum_to_one() {
        let half = vec![Outcome { probability: 0.5, next_state: 0, reward: 0.0, terminal: false }];
        let err = TabularMdp::new(1, 1, vec![half], vec![(0, 1.0)]).unwrap_err();
        assert!(matches!(err, MdpError::ProbabilitiesDoNotSumToOne { state: 0, action: 0, .. }));
    }

    #[test]
    fn next_state_out_of_range_is_refused() {
        let err = TabularMdp::new(2, 1, vec![one(0, 0.0), one(2, 0.0)], vec![(0, 1.0)]).unwrap_err();
        assert_eq!(err, MdpError::StateOutOfRange { state: 2, n_states: 2 });
    }

    #[test]
    fn nan_reward_is_refused() {
        let err = TabularMdp::new(1, 1, vec![one(0, f64::NAN)], vec![(0, 1.0)]).unwrap_err();
        assert!(matches!(err, MdpError::NonFiniteReward { .. }));
    }

    #[test]
    fn negative_probability_is_refused() {
        let list = vec![
            Outcome { probability: -0.5, next_state: 0, reward: 0.0, terminal: false },
            Outcome { probability: 1.5, next_state: 0, reward: 0.0, terminal: false },
        ];
        let err = TabularMdp::new(1, 1, vec![list], vec![(0, 1.0)]).unwrap_err();
        assert!(matches!(err, MdpError::BadProbability { .. }));
    }

    #[test]
    fn start_distribution_is_checked() {
        assert!(matches!(
            TabularMdp::new(1, 1, vec![one(0, 0.0)], vec![]).unwrap_err(),
            MdpError::BadStartDistribution { .. }
        ));
        assert!(matches!(
            TabularMdp::new(1, 1, vec![one(0, 0.0)], vec![(0, 0.4)]).unwrap_err(),
            MdpError::BadStartDistribution { .. }
        ));
        assert_eq!(
            TabularMdp::new(1, 1, vec![one(0, 0.0)], vec![(3, 1.0)]).unwrap_err(),
            MdpError::StateOutOfRange { state: 3, n_states: 1 }
        );
    }

    #[test]
    fn builder_refuses_bad_indices_and_empty_pairs() {
        let mut builder = TabularMdpBuilder::new(2, 2);
        assert!(builder.outcome(0, 2, 1.0, 0, 0.0, false).is_err());
        assert!(builder.outcome(2, 0, 1.0, 0, 0.0, false).is_err());
        builder.outcome(0, 0, 1.0, 1, -1.0, false).unwrap();
        builder.start(0, 1.0);
        assert!(matches!(builder.build().unwrap_err(), MdpError::NoOutcome { state: 0, action: 1 }));
    }

    #[test]
    fn outcomes_are_read_back_per_pair() {
        let mut builder = TabularMdpBuilder::new(2, 2);
        builder.outcome(0, 0, 1.0, 1, -1.0, false).unwrap();
        builder.outcome(0, 1, 0.25, 0, 2.0, false).unwrap();
        builder.outcome(0, 1, 0.75, 1, 3.0, true).unwrap();
        builder.outcome(1, 0, 1.0, 1, 0.0, false).unwrap();
        builder.outcome(1, 1, 1.0, 0, 0.0, false).unwrap();
        builder.uniform_start(&[0, 1]);
        let mdp = builder.build().unwrap();
        assert_eq!(mdp.outcomes(0, 1).len(), 2);
        assert_eq!(mdp.outcomes(0, 1)[1].reward, 3.0);
        assert!(mdp.outcomes(0, 1)[1].terminal);
        assert!(!mdp.is_deterministic());
        assert_eq!(mdp.start_states(), vec![0, 1]);
        assert_eq!(mdp.max_abs_reward(), 3.0);
        assert!(mdp.checked_outcomes(0, 5).is_err());
    }
}
