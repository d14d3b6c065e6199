//! Exact values of the noisy ("mixed") teacher policy: with probability `1 - p` the base
//! action `pi(s)`, with probability `p` an action drawn uniformly from all actions.
//!
//! help-mdp's `evaluate_policy` handles deterministic policies only; this module iterates the
//! mixed policy's Bellman equation
//! `V(s) = (1 - p) Q(s, pi(s)) + p / |A| sum_a Q(s, a)`, `Q(s, a) = sum p (r + gamma V(s'))`
//! (Gauss-Seidel sweeps to a tolerance), with help-mdp's convention for `gamma = 1`: a state
//! from which the episode may never end is worth `-inf`. With `p = 0` it defers to
//! `evaluate_policy` (exact, closed form on deterministic MDPs). The simulated teacher
//! (`super::SimulatedTeacher`) uses it for `V^piT` and `Q^piT`. It could move to help-mdp.

use super::TeacherError;
use help_mdp::{evaluate_policy, improper_states, Discount, MdpError, Policy, TabularMdp};

/// When the iterative evaluation stops.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EvaluationLimits {
    /// Stop when no value changes by more than this in a sweep (default 1e-12).
    pub tolerance: f64,
    /// Fail with `NotConverged` after this many sweeps (default 1,000,000).
    pub max_sweeps: usize,
}

impl Default for EvaluationLimits {
    fn default() -> Self {
        Self { tolerance: 1e-12, max_sweeps: 1_000_000 }
    }
}

impl EvaluationLimits {
    pub(crate) fn check(&self) -> Result<(), TeacherError> {
        if !(self.tolerance.is_finite() && self.tolerance > 0.0) || self.max_sweeps == 0 {
            return Err(TeacherError::BadEvaluationLimits { tolerance: self.tolerance, max_sweeps: self.max_sweeps });
        }
        Ok(())
    }
}

/// An error unless `policy` has one in-range action per state of `mdp`.
pub(crate) fn check_policy(mdp: &TabularMdp, policy: &Policy) -> Result<(), TeacherError> {
    if policy.actions().len() != mdp.n_states() {
        return Err(TeacherError::PolicySize { got: policy.actions().len(), expected: mdp.n_states() });
    }
    if let Some((state, &action)) = policy.actions().iter().enumerate().find(|(_, &a)| a >= mdp.n_actions()) {
        return Err(TeacherError::PolicyAction { state, action, n_actions: mdp.n_actions() });
    }
    Ok(())
}

/// `Q(s, a)` under `values`; outcomes of probability 0 are skipped so that a `-inf` value they
/// lead to does not turn the sum into NaN.
pub(crate) fn q_value(mdp: &TabularMdp, values: &[f64], gamma: f64, state: usize, action: usize) -> f64 {
    mdp.outcomes(state, action)
        .iter()
        .filter(|o| o.probability > 0.0)
        .map(|o| {
            let future = if o.terminal { 0.0 } else { gamma * values[o.next_state] };
            o.probability * (o.reward + future)
        })
        .sum()
}

/// V(s) of the policy that takes `policy.action(s)` with probability `1 - noise` and a uniformly
/// random action with probability `noise`, for every state (see the module doc).
pub fn evaluate_mixed_policy(
    mdp: &TabularMdp,
    policy: &Policy,
    noise: f64,
    gamma: Discount,
    limits: &EvaluationLimits,
) -> Result<Vec<f64>, TeacherError> {
    if !(0.0..=1.0).contains(&noise) {
        return Err(TeacherError::BadNoise(noise));
    }
    limits.check()?;
    check_policy(mdp, policy)?;
    if noise == 0.0 {
        return Ok(evaluate_policy(mdp, policy, gamma)?);
    }
    let g = gamma.get();
    let n_states = mdp.n_states();
    let n_actions = mdp.n_actions();
    // With noise every action has positive probability, so every action counts.
    let improper = if g >= 1.0 { improper_states(mdp, &|_, _| true) } else { vec![false; n_states] };
    let mut values: Vec<f64> = improper.iter().map(|&i| if i { f64::NEG_INFINITY } else { 0.0 }).collect();
    let base_weight = 1.0 - noise;
    let uniform_weight = noise / n_actions as f64;
    let mut residual = f64::INFINITY;
    for _ in 0..limits.max_sweeps {
        residual = 0.0;
        for state in 0..n_states {
            if improper[state] {
                continue;
            }
            let mut v = 0.0;
            for action in 0..n_actions {
                let weight = uniform_weight + if action == policy.action(state) { base_weight } else { 0.0 };
                if weight > 0.0 {
                    v += weight * q_value(mdp, &values, g, state, action);
                }
            }
            residual = residual.max((v - values[state]).abs());
            values[state] = v;
        }
        if residual <= limits.tolerance {
            return Ok(values);
        }
    }
    Err(MdpError::NotConverged { what: "mixed-policy evaluation", sweeps: limits.max_sweeps, residual, gamma: g }
        .into())
}

#[cfg(test)]
mod tests {
    use super::*;
    use help_mdp::TabularMdpBuilder;
    use proptest::prelude::*;

    /// One state, two actions: action 0 ends with +10, action 1 ends with 0.
    fn fork() -> TabularMdp {
        let mut b = TabularMdpBuilder::new(1, 2);
        b.outcome(0, 0, 1.0, 0, 10.0, true).unwrap();
        b.outcome(0, 1, 1.0, 0, 0.0, true).unwrap();
        b.start(0, 1.0);
        b.build().unwrap()
    }

    #[test]
    fn mixing_is_the_weighted_average_of_the_actions() {
        let gamma = Discount::new(1.0).unwrap();
        let policy = Policy::new(vec![0]);
        let limits = EvaluationLimits::default();
        // (1 - p) * 10 + p * (10 + 0) / 2 with p = 0.4: 6 + 2 = 8.
        let v = evaluate_mixed_policy(&fork(), &policy, 0.4, gamma, &limits).unwrap();
        assert!((v[0] - 8.0).abs() < 1e-12, "{v:?}");
        assert_eq!(evaluate_mixed_policy(&fork(), &policy, 0.0, gamma, &limits).unwrap(), vec![10.0]);
        assert!((evaluate_mixed_policy(&fork(), &policy, 1.0, gamma, &limits).unwrap()[0] - 5.0).abs() < 1e-12);
    }

    #[test]
    fn a_state_that_can_never_end_is_minus_infinity_at_gamma_one() {
        // State 0 ends with action 0; state 1 loops forever whatever it does; 0's action 1 goes to 1.
        let mut b = TabularMdpBuilder::new(2, 2);
        b.outcome(0, 0, 1.0, 0, 1.0, true).unwrap();
        b.outcome(0, 1, 1.0, 1, -1.0, false).unwrap();
        b.outcome(1, 0, 1.0, 1, -1.0, false).unwrap();
        b.outcome(1, 1, 1.0, 1, -1.0, false).unwrap();
        b.start(0, 1.0);
        let mdp = b.build().unwrap();
        let gamma = Discount::new(1.0).unwrap();
        let v =
            evaluate_mixed_policy(&mdp, &Policy::new(vec![0, 0]), 0.1, gamma, &EvaluationLimits::default()).unwrap();
        assert_eq!(v, vec![f64::NEG_INFINITY, f64::NEG_INFINITY]);
        // Discounted, everything is finite: V(1) = -1 / (1 - 0.5) = -2.
        let gamma = Discount::new(0.5).unwrap();
        let v =
            evaluate_mixed_policy(&mdp, &Policy::new(vec![0, 0]), 0.1, gamma, &EvaluationLimits::default()).unwrap();
        assert!((v[1] + 2.0).abs() < 1e-9, "{v:?}");
        // V(0) = 0.95 * 1 + 0.05 * (-1 + 0.5 * -2).
        assert!((v[0] - (0.95 - 0.05 * 2.0)).abs() < 1e-9, "{v:?}");
    }

    #[test]
    fn bad_arguments_are_errors() {
        let gamma = Discount::new(1.0).unwrap();
        let limits = EvaluationLimits::default();
        let policy = Policy::new(vec![0]);
        for p in [-0.1, 1.1, f64::NAN] {
            assert!(matches!(
                evaluate_mixed_policy(&fork(), &policy, p, gamma, &limits),
                Err(TeacherError::BadNoise(_))
            ));
        }
        assert!(matches!(
            evaluate_mixed_policy(&fork(), &Policy::new(vec![0, 0]), 0.1, gamma, &limits),
            Err(TeacherError::PolicySize { got: 2, expected: 1 })
        ));
        assert!(matches!(
            evaluate_mixed_policy(&fork(), &Policy::new(vec![2]), 0.1, gamma, &limits),
            Err(TeacherError::PolicyAction { state: 0, action: 2, n_actions: 2 })
        ));
        let bad = EvaluationLimits { tolerance: 0.0, max_sweeps: 10 };
        assert!(evaluate_mixed_policy(&fork(), &policy, 0.1, gamma, &bad).is_err());
    }

    proptest! {
        /// The values returned satisfy the mixed policy's Bellman equation on random MDPs.
        #[test]
        fn values_solve_the_mixed_bellman_equation(
            n in 1usize..7,
            table in proptest::collection::vec((0usize..7, -5.0f64..5.0, any::<bool>(), 0.0f64..1.0), 21),
            actions in proptest::collection::vec(0usize..3, 7),
            noise in 0.0f64..=1.0,
        ) {
            let mut b = TabularMdpBuilder::new(n, 3);
            for s in 0..n {
                for a in 0..3 {
                    let (next, reward, terminal, split) = table[s * 3 + a];
                    b.outcome(s, a, split, next % n, reward, terminal).unwrap();
                    b.outcome(s, a, 1.0 - split, (next + 1) % n, -reward, false).unwrap();
                }
            }
            b.start(0, 1.0);
            let mdp = b.build().unwrap();
            let policy = Policy::new(actions[..n].to_vec());
            let gamma = Discount::new(0.8).unwrap();
            let v = evaluate_mixed_policy(&mdp, &policy, noise, gamma, &EvaluationLimits::default()).unwrap();
            for s in 0..n {
                let mut expected = 0.0;
                for a in 0..3 {
                    let w = noise / 3.0 + if a == policy.action(s) { 1.0 - noise } else { 0.0 };
                    expected += w * q_value(&mdp, &v, 0.8, s, a);
                }
                prop_assert!((v[s] - expected).abs() < 1e-8, "state {s}: {} vs {expected}", v[s]);
            }
        }
    }
}
