//! Exact planning on a [`TabularMdp`]: value iteration, Q-values and greedy policies.
//!
//! Value iteration is synchronous (Jacobi) Bellman optimality backups, stopped when no value
//! changes by more than the tolerance (Sutton and Barto 2018, section 4.4). `gamma = 1` is
//! allowed for episodic MDPs and reports [`MdpError::NotConverged`] when the sweeps run out.
//! Policy evaluation lives beside this in `policy`.

use crate::{MdpError, Policy, TabularMdp};

/// Two Q-values closer than this are a tie, and the lowest action index wins.
pub const TIE_TOLERANCE: f64 = 1e-9;

/// A checked discount factor in [0, 1].
#[derive(Debug, Clone, Copy, PartialEq, PartialOrd)]
pub struct Discount(f64);

impl Discount {
    /// Checks that `gamma` lies in [0, 1].
    pub fn new(gamma: f64) -> Result<Self, MdpError> {
        if !(0.0..=1.0).contains(&gamma) {
            return Err(MdpError::BadDiscount(gamma));
        }
        Ok(Self(gamma))
    }

    /// The discount as a number.
    pub fn get(self) -> f64 {
        self.0
    }
}

/// When value iteration stops.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ValueIterationConfig {
    /// The discount factor.
    pub gamma: Discount,
    /// Stop when no state's value changes by more than this in one sweep (default 1e-10).
    pub tolerance: f64,
    /// Give up (with [`MdpError::NotConverged`]) after this many sweeps (default 100,000).
    pub max_sweeps: usize,
}

impl ValueIterationConfig {
    /// The defaults for a discount factor: tolerance 1e-10, at most 100,000 sweeps.
    pub fn new(gamma: Discount) -> Self {
        Self { gamma, tolerance: 1e-10, max_sweeps: 100_000 }
    }

    fn check(&self) -> Result<(), MdpError> {
        if !(self.tolerance.is_finite() && self.tolerance > 0.0) {
            return Err(MdpError::BadParameter {
                name: "tolerance",
                value: self.tolerance.to_string(),
                expected: "a positive finite number such as 1e-10",
            });
        }
        if self.max_sweeps == 0 {
            return Err(MdpError::BadParameter { name: "max_sweeps", value: "0".into(), expected: "at least 1" });
        }
        Ok(())
    }
}

/// The result of value iteration.
#[derive(Debug, Clone, PartialEq)]
pub struct Values {
    /// V*(s) for every state.
    pub values: Vec<f64>,
    /// Sweeps performed.
    pub sweeps: usize,
    /// Largest change in the final sweep.
    pub residual: f64,
}

/// The one-step lookahead value of `(state, action)` under `values`.
#[inline]
pub(crate) fn backup(mdp: &TabularMdp, values: &[f64], gamma: f64, state: usize, action: usize) -> f64 {
    mdp.outcomes(state, action)
        .iter()
        .map(|o| {
            let future = if o.terminal { 0.0 } else { gamma * values[o.next_state] };
            o.probability * (o.reward + future)
        })
        .sum()
}

/// Solves the Bellman optimality equation by synchronous value iteration from V = 0.
pub fn value_iteration(mdp: &TabularMdp, config: &ValueIterationConfig) -> Result<Values, MdpError> {
    config.check()?;
    let gamma = config.gamma.get();
    let n_states = mdp.n_states();
    let mut values = vec![0.0; n_states];
    let mut next = vec![0.0; n_states];
    let mut residual = f64::INFINITY;
    for sweep in 1..=config.max_sweeps {
        residual = 0.0;
        for (state, slot) in next.iter_mut().enumerate() {
            let mut best = f64::NEG_INFINITY;
            for action in 0..mdp.n_actions() {
                best = best.max(backup(mdp, &values, gamma, state, action));
            }
            residual = f64::max(residual, (best - values[state]).abs());
            *slot = best;
        }
        std::mem::swap(&mut values, &mut next);
        if residual <= config.tolerance {
            return Ok(Values { values, sweeps: sweep, residual });
        }
    }
    Err(MdpError::NotConverged { what: "value iteration", sweeps: config.max_sweeps, residual })
}

/// Q(s, a) for every pair, laid out `s * n_actions + a`.
pub fn q_values(mdp: &TabularMdp, values: &[f64], gamma: Discount) -> Result<Vec<f64>, MdpError> {
    check_len(mdp, values)?;
    let mut q = Vec::with_capacity(mdp.n_states() * mdp.n_actions());
    for state in 0..mdp.n_states() {
        for action in 0..mdp.n_actions() {
            q.push(backup(mdp, values, gamma.get(), state, action));
        }
    }
    Ok(q)
}

/// The index of the best value in `row`; values within [`TIE_TOLERANCE`] of the best tie and the
/// lowest index wins, so the choice is deterministic.
pub fn argmax_lowest(row: &[f64]) -> usize {
    let best = row.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    row.iter().position(|&q| q >= best - TIE_TOLERANCE).unwrap_or(0)
}

/// The policy that is greedy with respect to `values` (lowest action index wins ties).
pub fn greedy_policy(mdp: &TabularMdp, values: &[f64], gamma: Discount) -> Result<Policy, MdpError> {
    let q = q_values(mdp, values, gamma)?;
    let actions = q.chunks(mdp.n_actions()).map(argmax_lowest).collect();
    Ok(Policy::new(actions))
}

fn check_len(mdp: &TabularMdp, values: &[f64]) -> Result<(), MdpError> {
    if values.len() != mdp.n_states() {
        return Err(MdpError::SizeMismatch { what: "the value table", got: values.len(), expected: mdp.n_states() });
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::TabularMdpBuilder;

    /// A chain 0 -> 1 -> 2 -> goal: action 0 moves right (-1, +10 into the goal), action 1 stays (-1).
    pub(crate) fn chain() -> TabularMdp {
        let mut b = TabularMdpBuilder::new(3, 2);
        b.outcome(0, 0, 1.0, 1, -1.0, false).unwrap();
        b.outcome(1, 0, 1.0, 2, -1.0, false).unwrap();
        b.outcome(2, 0, 1.0, 2, 10.0, true).unwrap();
        for s in 0..3 {
            b.outcome(s, 1, 1.0, s, -1.0, false).unwrap();
        }
        b.start(0, 1.0);
        b.build().unwrap()
    }

    #[test]
    fn discount_outside_unit_interval_is_refused() {
        assert_eq!(Discount::new(1.5).unwrap_err(), MdpError::BadDiscount(1.5));
        assert!(Discount::new(-0.1).is_err());
        assert!(Discount::new(f64::NAN).is_err());
        assert!(Discount::new(1.0).is_ok());
    }

    #[test]
    fn chain_values_match_hand_computation() {
        let gamma = Discount::new(0.9).unwrap();
        let v = value_iteration(&chain(), &ValueIterationConfig::new(gamma)).unwrap();
        assert!((v.values[2] - 10.0).abs() < 1e-9);
        assert!((v.values[1] - (-1.0 + 0.9 * 10.0)).abs() < 1e-9);
        assert!((v.values[0] - (-1.0 + 0.9 * 8.0)).abs() < 1e-9);
        let policy = greedy_policy(&chain(), &v.values, gamma).unwrap();
        assert_eq!(policy.actions(), &[0, 0, 0]);
    }

    #[test]
    fn gamma_one_converges_on_an_episodic_mdp() {
        let gamma = Discount::new(1.0).unwrap();
        let v = value_iteration(&chain(), &ValueIterationConfig::new(gamma)).unwrap();
        assert_eq!(v.values, vec![8.0, 9.0, 10.0]);
    }

    #[test]
    fn gamma_one_without_termination_reports_non_convergence() {
        let mut b = TabularMdpBuilder::new(1, 1);
        b.outcome(0, 0, 1.0, 0, 1.0, false).unwrap();
        b.start(0, 1.0);
        let mdp = b.build().unwrap();
        let mut config = ValueIterationConfig::new(Discount::new(1.0).unwrap());
        config.max_sweeps = 50;
        assert!(matches!(value_iteration(&mdp, &config).unwrap_err(), MdpError::NotConverged { sweeps: 50, .. }));
    }

    #[test]
    fn ties_go_to_the_lowest_action() {
        assert_eq!(argmax_lowest(&[1.0, 3.0, 3.0, 2.0]), 1);
        assert_eq!(argmax_lowest(&[0.0, 0.0]), 0);
        assert_eq!(argmax_lowest(&[-1.0, 5.0 - 1e-12, 5.0]), 1);
    }

    #[test]
    fn bad_config_and_sizes_are_errors() {
        let gamma = Discount::new(0.9).unwrap();
        let mut config = ValueIterationConfig::new(gamma);
        config.tolerance = 0.0;
        assert!(value_iteration(&chain(), &config).is_err());
        assert!(q_values(&chain(), &[0.0], gamma).is_err());
    }
}
