//! What every tabular learner here shares: the greedy tie rule and R-Max's optimistic value.
//!
//! The tie rule is help-mdp's own `argmax_lowest`, re-exported: the one `help_mdp::greedy_policy` uses (values within 1e-9 of the best tie,
//! the lowest action index wins), so a learner's greedy policy and an exact solution agree on
//! ties. The optimistic value Rmax/(1-gamma) is the value of R-Max's fictitious absorbing state
//! (used by `planner` and `rmax`) and of Q-learning's "optimistic start" (`q_learning`).

use crate::RlError;

pub use help_mdp::{argmax_lowest, TIE_TOLERANCE};

/// Rmax/(1-gamma): the discounted value of receiving Rmax forever, which is what R-Max's
/// fictitious absorbing state is worth (Brafman and Tennenholtz 2002) and the usual optimistic
/// initial Q-value (Diuk 2008's "Q-learning with optimistic start" on Taxi uses Rmax = 20).
///
/// Not Rmax: with Q(s, a_unknown) = Rmax a known loop paying less than Rmax each step can be
/// worth more than an unexplored action, and the agent stops exploring.
///
/// # Errors
/// [`RlError::BadParameter`] unless `rmax` is finite and `gamma` lies in [0, 1).
pub fn optimistic_value(rmax: f64, gamma: f64) -> Result<f64, RlError> {
    if !rmax.is_finite() {
        return Err(RlError::BadParameter {
            name: "rmax",
            value: rmax.to_string(),
            expected: "a finite upper bound on the reward, such as 20 for Taxi",
        });
    }
    if !(0.0..1.0).contains(&gamma) {
        return Err(RlError::BadParameter {
            name: "gamma",
            value: gamma.to_string(),
            expected: "a discount in [0, 1): Rmax/(1-gamma) is infinite at gamma = 1; use e.g. 0.95",
        });
    }
    Ok(rmax / (1.0 - gamma))
}

/// An error unless `value` lies in `lo..=hi` (both inclusive) and is not NaN.
pub(crate) fn check_closed(
    name: &'static str,
    value: f64,
    lo: f64,
    hi: f64,
    expected: &'static str,
) -> Result<(), RlError> {
    if !(lo..=hi).contains(&value) {
        return Err(RlError::BadParameter { name, value: value.to_string(), expected });
    }
    Ok(())
}

/// An error unless both sizes are at least 1.
pub(crate) fn check_sizes(n_states: usize, n_actions: usize) -> Result<(), RlError> {
    for (name, value) in [("n_states", n_states), ("n_actions", n_actions)] {
        if value == 0 {
            return Err(RlError::BadParameter {
                name,
                value: "0".into(),
                expected: "at least 1: use the environment's n_states and n_actions",
            });
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ties_go_to_the_lowest_action() {
        assert_eq!(argmax_lowest(&[1.0, 3.0, 3.0, 2.0]), 1);
        assert_eq!(argmax_lowest(&[0.0, 0.0]), 0);
        assert_eq!(argmax_lowest(&[-1.0, 5.0 - 1e-12, 5.0]), 1);
        assert_eq!(argmax_lowest(&[-1.0, 5.0 - 1e-6, 5.0]), 2);
    }

    #[test]
    fn optimistic_value_is_rmax_over_one_minus_gamma() {
        assert!((optimistic_value(20.0, 0.95).unwrap() - 400.0).abs() < 1e-9);
        assert_eq!(optimistic_value(1.0, 0.0).unwrap(), 1.0);
        assert!(optimistic_value(1.0, 1.0).is_err());
        assert!(optimistic_value(f64::INFINITY, 0.5).is_err());
    }
}
