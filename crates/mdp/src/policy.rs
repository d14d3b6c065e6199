//! Deterministic policies and their exact evaluation on a [`TabularMdp`].
//!
//! On a deterministic MDP the value of every state is computed in closed form by following the
//! policy's path (a cycle's discounted sum is a geometric series); on a stochastic one by
//! iterating the policy's Bellman equation to 1e-12. With `gamma = 1` a state from which the
//! policy may never end the episode (an improper policy) is worth `-inf`: it is never optimal.

use crate::solve::backup;
use crate::{Discount, MdpError, TabularMdp};

/// A deterministic policy: one action per state.
#[derive(Debug, Clone, PartialEq, Eq, Hash)]
pub struct Policy {
    actions: Vec<usize>,
}

impl Policy {
    /// The policy taking `actions[s]` in state `s`.
    pub fn new(actions: Vec<usize>) -> Self {
        Self { actions }
    }

    /// The action taken in `state`.
    pub fn action(&self, state: usize) -> usize {
        self.actions[state]
    }

    /// All actions, indexed by state.
    pub fn actions(&self) -> &[usize] {
        &self.actions
    }

    /// An error unless the policy has one in-range action per state of `mdp`.
    pub fn check_against(&self, mdp: &TabularMdp) -> Result<(), MdpError> {
        if self.actions.len() != mdp.n_states() {
            return Err(MdpError::SizeMismatch {
                what: "the policy",
                got: self.actions.len(),
                expected: mdp.n_states(),
            });
        }
        if let Some(&action) = self.actions.iter().find(|&&a| a >= mdp.n_actions()) {
            return Err(MdpError::ActionOutOfRange { action, n_actions: mdp.n_actions() });
        }
        Ok(())
    }
}

/// V^pi(s) for every state, exactly (see the module doc for the gamma = 1 convention).
pub fn evaluate_policy(mdp: &TabularMdp, policy: &Policy, gamma: Discount) -> Result<Vec<f64>, MdpError> {
    policy.check_against(mdp)?;
    if mdp.is_deterministic() {
        Ok(evaluate_deterministic(mdp, policy, gamma.get()))
    } else {
        evaluate_stochastic(mdp, policy, gamma.get())
    }
}

/// Follows the policy's unique path from each state; memoised, so linear in the number of states.
fn evaluate_deterministic(mdp: &TabularMdp, policy: &Policy, gamma: f64) -> Vec<f64> {
    let n = mdp.n_states();
    let mut value: Vec<Option<f64>> = vec![None; n];
    // Position of a state on the path being walked, to detect cycles.
    let mut on_path: Vec<usize> = vec![usize::MAX; n];
    let mut path: Vec<(usize, f64)> = Vec::new();
    for first in 0..n {
        if value[first].is_some() {
            continue;
        }
        path.clear();
        let mut state = first;
        // Value of what follows the last state on the path.
        let tail: f64 = loop {
            let outcome = mdp.outcomes(state, policy.action(state))[0];
            on_path[state] = path.len();
            path.push((state, outcome.reward));
            if outcome.terminal {
                break 0.0;
            }
            let next = outcome.next_state;
            if let Some(v) = value[next] {
                break v;
            }
            if on_path[next] != usize::MAX {
                // A cycle from path[start..]: solve it in closed form.
                let start = on_path[next];
                let cycle = &path[start..];
                let k = cycle.len();
                for offset in 0..k {
                    let v = if gamma < 1.0 {
                        let sum: f64 = (0..k).map(|i| gamma.powi(i as i32) * cycle[(offset + i) % k].1).sum();
                        sum / (1.0 - gamma.powi(k as i32))
                    } else {
                        f64::NEG_INFINITY
                    };
                    value[cycle[offset].0] = Some(v);
                    on_path[cycle[offset].0] = usize::MAX;
                }
                path.truncate(start);
                break value[next].unwrap_or(f64::NEG_INFINITY);
            }
            state = next;
        };
        let mut v = tail;
        for &(s, r) in path.iter().rev() {
            v = if v.is_finite() { r + gamma * v } else { v };
            value[s] = Some(v);
        }
        for &(s, _) in &path {
            on_path[s] = usize::MAX;
        }
    }
    value.into_iter().map(|v| v.unwrap_or(f64::NEG_INFINITY)).collect()
}

/// Iterates V(s) = sum p (r + gamma V(s')) under the policy to a tolerance of 1e-12.
fn evaluate_stochastic(mdp: &TabularMdp, policy: &Policy, gamma: f64) -> Result<Vec<f64>, MdpError> {
    const TOLERANCE: f64 = 1e-12;
    const MAX_SWEEPS: usize = 1_000_000;
    let n = mdp.n_states();
    let improper = if gamma >= 1.0 { improper_states(mdp, &|s, a| a == policy.action(s)) } else { vec![false; n] };
    let mut values: Vec<f64> = improper.iter().map(|&i| if i { f64::NEG_INFINITY } else { 0.0 }).collect();
    for _ in 0..MAX_SWEEPS {
        let mut residual: f64 = 0.0;
        for state in 0..n {
            if improper[state] {
                continue;
            }
            let v = backup(mdp, &values, gamma, state, policy.action(state));
            residual = residual.max((v - values[state]).abs());
            values[state] = v;
        }
        if residual <= TOLERANCE {
            return Ok(values);
        }
    }
    Err(MdpError::NotConverged { what: "policy evaluation", sweeps: MAX_SWEEPS, residual: f64::NAN })
}

/// States from which a policy may fail to end the episode with probability 1 (an improper policy
/// at gamma = 1): those that can reach, through positive-probability outcomes of the actions the
/// policy may take (`takes(state, action)`), a state from which no such action sequence ends.
pub fn improper_states(mdp: &TabularMdp, takes: &dyn Fn(usize, usize) -> bool) -> Vec<bool> {
    let n = mdp.n_states();
    let mut predecessors: Vec<Vec<usize>> = vec![Vec::new(); n];
    let mut can_end = vec![false; n];
    for s in 0..n {
        for a in (0..mdp.n_actions()).filter(|&a| takes(s, a)) {
            for o in mdp.outcomes(s, a).iter().filter(|o| o.probability > 0.0) {
                if o.terminal {
                    can_end[s] = true;
                } else {
                    predecessors[o.next_state].push(s);
                }
            }
        }
    }
    // Backward closure: states that can reach an ending transition.
    let mut stack: Vec<usize> = (0..n).filter(|&s| can_end[s]).collect();
    while let Some(s) = stack.pop() {
        for &p in &predecessors[s] {
            if !can_end[p] {
                can_end[p] = true;
                stack.push(p);
            }
        }
    }
    // A state is improper if it can reach a state that cannot end.
    let mut improper: Vec<bool> = can_end.iter().map(|&c| !c).collect();
    let mut stack: Vec<usize> = (0..n).filter(|&s| improper[s]).collect();
    while let Some(s) = stack.pop() {
        for &p in &predecessors[s] {
            if !improper[p] {
                improper[p] = true;
                stack.push(p);
            }
        }
    }
    improper
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{value_iteration, TabularMdpBuilder, ValueIterationConfig};
    use proptest::prelude::*;

    fn looping_chain() -> TabularMdp {
        // 0 -> 1 -> 2 (goal, +10 terminal); action 1 in 1 goes back to 0; action 1 elsewhere stays.
        let mut b = TabularMdpBuilder::new(3, 2);
        b.outcome(0, 0, 1.0, 1, -1.0, false).unwrap();
        b.outcome(1, 0, 1.0, 2, -1.0, false).unwrap();
        b.outcome(2, 0, 1.0, 2, 10.0, true).unwrap();
        b.outcome(0, 1, 1.0, 0, -2.0, false).unwrap();
        b.outcome(1, 1, 1.0, 0, -1.0, false).unwrap();
        b.outcome(2, 1, 1.0, 2, -1.0, false).unwrap();
        b.start(0, 1.0);
        b.build().unwrap()
    }

    #[test]
    fn deterministic_cycle_has_geometric_value() {
        let g = 0.9;
        let policy = Policy::new(vec![0, 1, 1]);
        let v = evaluate_policy(&looping_chain(), &policy, Discount::new(g).unwrap()).unwrap();
        // 0 -> 1 -> 0 -> ... rewards -1, -1 forever.
        let cycle = -1.0 / (1.0 - g);
        assert!((v[0] - cycle).abs() < 1e-9, "{v:?}");
        assert!((v[1] - cycle).abs() < 1e-9);
        assert!((v[2] - (-1.0 / (1.0 - g))).abs() < 1e-9);
    }

    #[test]
    fn improper_policy_is_minus_infinity_at_gamma_one() {
        let policy = Policy::new(vec![0, 1, 0]);
        let v = evaluate_policy(&looping_chain(), &policy, Discount::new(1.0).unwrap()).unwrap();
        assert_eq!(v[0], f64::NEG_INFINITY);
        assert_eq!(v[1], f64::NEG_INFINITY);
        assert_eq!(v[2], 10.0);
    }

    #[test]
    fn mis_sized_policy_is_refused() {
        let policy = Policy::new(vec![0, 0]);
        assert!(evaluate_policy(&looping_chain(), &policy, Discount::new(0.9).unwrap()).is_err());
        let policy = Policy::new(vec![0, 0, 7]);
        assert!(evaluate_policy(&looping_chain(), &policy, Discount::new(0.9).unwrap()).is_err());
    }

    /// A random MDP, deterministic or not, with a random policy.
    fn random_mdp(n: usize, seed: Vec<(usize, f64, bool)>, stochastic: bool) -> TabularMdp {
        let mut b = TabularMdpBuilder::new(n, 2);
        for s in 0..n {
            for a in 0..2 {
                let (next, reward, terminal) = seed[(s * 2 + a) % seed.len()];
                if stochastic {
                    b.outcome(s, a, 0.5, next % n, reward, terminal).unwrap();
                    b.outcome(s, a, 0.5, (next + s + 1) % n, -reward, false).unwrap();
                } else {
                    b.outcome(s, a, 1.0, next % n, reward, terminal).unwrap();
                }
            }
        }
        b.start(0, 1.0);
        b.build().unwrap()
    }

    proptest! {
        /// The optimal policy's exact value equals value iteration's V*, deterministic or stochastic.
        #[test]
        fn greedy_policy_of_v_star_evaluates_to_v_star(
            n in 1usize..8,
            seed in proptest::collection::vec((0usize..8, -5.0f64..5.0, any::<bool>()), 1..20),
            stochastic in any::<bool>(),
        ) {
            let mdp = random_mdp(n, seed, stochastic);
            let gamma = Discount::new(0.8).unwrap();
            let v_star = value_iteration(&mdp, &ValueIterationConfig::new(gamma)).unwrap();
            let policy = crate::greedy_policy(&mdp, &v_star.values, gamma).unwrap();
            let v = evaluate_policy(&mdp, &policy, gamma).unwrap();
            for s in 0..n {
                prop_assert!((v[s] - v_star.values[s]).abs() < 1e-6, "state {s}: {} vs {}", v[s], v_star.values[s]);
            }
        }

        /// On a deterministic MDP the closed-form evaluation equals the iterative one.
        #[test]
        fn closed_form_equals_iteration(
            n in 1usize..8,
            seed in proptest::collection::vec((0usize..8, -5.0f64..5.0, any::<bool>()), 1..20),
            actions in proptest::collection::vec(0usize..2, 8),
        ) {
            let mdp = random_mdp(n, seed, false);
            let policy = Policy::new(actions[..n].to_vec());
            let closed = evaluate_deterministic(&mdp, &policy, 0.7);
            let iterated = evaluate_stochastic(&mdp, &policy, 0.7).unwrap();
            for s in 0..n {
                prop_assert!((closed[s] - iterated[s]).abs() < 1e-8, "state {s}: {} vs {}", closed[s], iterated[s]);
            }
        }
    }
}
