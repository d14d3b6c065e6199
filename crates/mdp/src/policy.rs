//! Deterministic policies and their exact evaluation on a [`TabularMdp`].
//!
//! On a deterministic MDP the value of every state is computed in closed form by following the
//! policy's path (a cycle's discounted sum is a geometric series); on a stochastic one by
//! iterating the policy's Bellman equation to 1e-12. With `gamma = 1` a state from which the
//! policy may never end the episode (an improper policy) is worth `-inf`: it is never optimal.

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
        Ok(evaluate_deterministic(mdp, policy, gamma.get(), None))
    } else {
        evaluate_stochastic(mdp, policy, gamma.get(), None, None)
    }
}

/// V^pi(s), exactly, on every state the policy reaches from `roots` (through outcomes of positive
/// probability; the roots included), and NaN on the others: the value of a state depends only
/// on the states it reaches, so these are [`evaluate_policy`]'s numbers on those states, bit for
/// bit on a deterministic MDP. On a stochastic one the reached states' strongly connected
/// components are the same, each solved to the same tolerance (1e-12), but a component may be
/// swept in another order (the depth-first search starts from the roots, not from state 0), so
/// a value may differ from [`evaluate_policy`]'s by about that tolerance. A discount of 1 on a
/// stochastic MDP (whose improper states need the whole MDP) evaluates every state.
///
/// `warm`, one value per state, is where a stochastic evaluation's sweeps start instead of 0
/// (e.g. V*, close to the value of a policy that is nearly optimal): any start converges to the
/// same fixed point, to the same tolerance, in fewer sweeps from a close one. A deterministic
/// MDP and a discount of 1 ignore it.
///
/// # Errors
/// A policy of the wrong size or with an action out of range, a root out of range, a `warm`
/// of the wrong size, or a stochastic evaluation that diverges.
pub fn evaluate_policy_from(
    mdp: &TabularMdp,
    policy: &Policy,
    gamma: Discount,
    roots: &[usize],
    warm: Option<&[f64]>,
) -> Result<Vec<f64>, MdpError> {
    policy.check_against(mdp)?;
    for &root in roots {
        mdp.check_state(root)?;
    }
    if let Some(warm) = warm.filter(|w| w.len() != mdp.n_states()) {
        return Err(MdpError::SizeMismatch { what: "the warm start", got: warm.len(), expected: mdp.n_states() });
    }
    if mdp.is_deterministic() {
        Ok(evaluate_deterministic(mdp, policy, gamma.get(), Some(roots)))
    } else if gamma.get() >= 1.0 {
        evaluate_stochastic(mdp, policy, gamma.get(), None, None)
    } else {
        evaluate_stochastic(mdp, policy, gamma.get(), Some(roots), warm)
    }
}

/// Follows the policy's unique path from each state (or from each of `roots` only, leaving the
/// states none of them reaches at NaN); memoised, so linear in the number of states walked.
///
/// For every state, each state's one outcome under the policy is read first, in state order (a
/// strided walk through the MDP's table that the hardware prefetcher follows), into two compact
/// arrays; the path walks then jump around those only. From roots, the outcomes are read as the
/// walks reach them. The numbers are the same either way: a state's value is computed from its
/// own path only.
fn evaluate_deterministic(mdp: &TabularMdp, policy: &Policy, gamma: f64, roots: Option<&[usize]>) -> Vec<f64> {
    let n = mdp.n_states();
    let lookup = |state: usize| {
        let outcome = mdp.deterministic_outcome(state, policy.action(state));
        (if outcome.terminal { END } else { outcome.next_state }, outcome.reward)
    };
    match roots {
        None => {
            let table: Vec<(usize, f64)> = (0..n).map(lookup).collect();
            walk_paths(n, 0..n, |state| table[state], gamma)
        }
        Some(roots) => walk_paths(n, roots.iter().copied(), lookup, gamma),
    }
}

/// `next` of a state whose outcome ends the episode.
const END: usize = usize::MAX;

/// The path walks of [`evaluate_deterministic`] from `firsts`, `step(s)` giving the state after
/// `s` ([`END`] when the episode ends) and the reward on the way.
fn walk_paths(
    n: usize,
    firsts: impl Iterator<Item = usize>,
    step: impl Fn(usize) -> (usize, f64),
    gamma: f64,
) -> Vec<f64> {
    let mut value = vec![f64::NAN; n];
    let mut known = vec![false; n];
    // Position of a state on the path being walked, to detect cycles.
    let mut on_path: Vec<usize> = vec![usize::MAX; n];
    // The path's states with their rewards.
    let mut path: Vec<(usize, f64)> = Vec::new();
    let mut powers: Vec<f64> = Vec::new();
    for first in firsts {
        if known[first] {
            continue;
        }
        path.clear();
        let mut state = first;
        // Value of what follows the last state on the path.
        let tail: f64 = loop {
            let (after, reward) = step(state);
            on_path[state] = path.len();
            path.push((state, reward));
            if after == END {
                break 0.0;
            }
            if known[after] {
                break value[after];
            }
            if on_path[after] != usize::MAX {
                // A cycle from path[start..]: solve it in closed form.
                let start = on_path[after];
                let k = path.len() - start;
                powers.clear();
                powers.extend((0..k).map(|i| gamma.powi(i as i32)));
                for offset in 0..k {
                    let v = if gamma < 1.0 {
                        let sum: f64 = (0..k).map(|i| powers[i] * path[start + (offset + i) % k].1).sum();
                        sum / (1.0 - gamma.powi(k as i32))
                    } else {
                        f64::NEG_INFINITY
                    };
                    let s = path[start + offset].0;
                    value[s] = v;
                    known[s] = true;
                    on_path[s] = usize::MAX;
                }
                path.truncate(start);
                break value[after];
            }
            state = after;
        };
        let mut v = tail;
        for &(s, reward) in path.iter().rev() {
            v = if v.is_finite() { reward + gamma * v } else { v };
            value[s] = v;
            known[s] = true;
        }
        for &(s, _) in &path {
            on_path[s] = usize::MAX;
        }
    }
    value
}

/// Solves V(s) = sum p (r + gamma V(s')) under the policy to a tolerance of 1e-12.
///
/// The policy's outcomes are copied first into flat arrays (a terminal outcome points at an
/// extra value slot held at 0). The states are split into the strongly connected components of
/// the policy's graph (outcomes of positive probability), which Tarjan's algorithm yields
/// successors first; each component is solved in turn with everything it leads to already
/// final: by Gauss-Seidel sweeps over the component alone until no value moves by more than the
/// tolerance, each backup solving its state's own equation exactly (a self-loop of probability
/// `p` divides by `1 - gamma p` instead of being iterated). A state on no cycle is exact in one
/// backup, and a state that loops on itself forever (a pickup where nothing happens) too; sweeps
/// over the whole state space would need hundreds of rounds for the slowest such loop. Any
/// order converges to the same fixed point; the result is within the tolerance of it.
fn evaluate_stochastic(
    mdp: &TabularMdp,
    policy: &Policy,
    gamma: f64,
    roots: Option<&[usize]>,
    warm: Option<&[f64]>,
) -> Result<Vec<f64>, MdpError> {
    const TOLERANCE: f64 = 1e-12;
    const MAX_SWEEPS: usize = 1_000_000;
    let n = mdp.n_states();
    // Improper states are -inf; with roots, the states they do not reach are left out (NaN).
    let (excluded, start) = match roots {
        _ if gamma >= 1.0 => (improper_states(mdp, &|s, a| a == policy.action(s)), f64::NEG_INFINITY),
        None => (vec![false; n], f64::NAN),
        Some(roots) => (reached(mdp, policy, roots).into_iter().map(|r| !r).collect(), f64::NAN),
    };
    let mut graph = PolicyGraph::new(mdp, policy, &excluded);
    let initial = |s: usize| warm.map_or(0.0, |w| w[s]);
    let mut values: Vec<f64> = excluded.iter().enumerate().map(|(s, &x)| if x { start } else { initial(s) }).collect();
    values.push(0.0);
    graph.find_components(&excluded);
    for component in graph.components() {
        for _ in 0..MAX_SWEEPS {
            let mut residual: f64 = 0.0;
            for &state in component {
                let v = graph.solve_state(state, &values, gamma);
                residual = residual.max((v - values[state]).abs());
                values[state] = v;
            }
            if residual <= TOLERANCE || component.len() == 1 {
                break;
            }
            if residual.is_nan() {
                return Err(MdpError::NotConverged { what: "policy evaluation", sweeps: 1, residual, gamma });
            }
        }
    }
    values.truncate(n);
    Ok(values)
}

/// A policy's outcomes in flat arrays: `begins[s]..begins[s + 1]` index state `s`'s, and a
/// terminal outcome's `next` is `n_states` (a value slot held at 0).
struct PolicyGraph {
    begins: Vec<usize>,
    next: Vec<usize>,
    reward: Vec<f64>,
    probability: Vec<f64>,
    /// The components found by [`PolicyGraph::components`], concatenated.
    order: Vec<usize>,
    /// One past the end of each component in `order`.
    component_ends: Vec<usize>,
}

/// The states `policy` reaches from `roots` through outcomes of positive probability.
fn reached(mdp: &TabularMdp, policy: &Policy, roots: &[usize]) -> Vec<bool> {
    let mut seen = vec![false; mdp.n_states()];
    let mut stack: Vec<usize> = Vec::with_capacity(roots.len());
    for &root in roots {
        if !std::mem::replace(&mut seen[root], true) {
            stack.push(root);
        }
    }
    while let Some(state) = stack.pop() {
        for o in mdp.outcomes(state, policy.action(state)) {
            if o.probability > 0.0 && !o.terminal && !std::mem::replace(&mut seen[o.next_state], true) {
                stack.push(o.next_state);
            }
        }
    }
    seen
}

impl PolicyGraph {
    /// The policy's outcomes of every state not `excluded` (an excluded state has none).
    fn new(mdp: &TabularMdp, policy: &Policy, excluded: &[bool]) -> Self {
        let n = mdp.n_states();
        let mut graph = Self {
            begins: Vec::with_capacity(n + 1),
            next: Vec::new(),
            reward: Vec::new(),
            probability: Vec::new(),
            order: Vec::with_capacity(n),
            component_ends: Vec::new(),
        };
        for state in 0..n {
            graph.begins.push(graph.next.len());
            if excluded[state] {
                continue;
            }
            for o in mdp.outcomes(state, policy.action(state)) {
                graph.next.push(if o.terminal { n } else { o.next_state });
                graph.reward.push(o.reward);
                graph.probability.push(o.probability);
            }
        }
        graph.begins.push(graph.next.len());
        graph
    }

    /// The state's value given the others': `sum p (r + gamma V(s'))` over its outcomes, with
    /// its own value on the right-hand side eliminated.
    fn solve_state(&self, state: usize, values: &[f64], gamma: f64) -> f64 {
        let (mut others, mut self_probability) = (0.0, 0.0);
        for i in self.begins[state]..self.begins[state + 1] {
            let p = self.probability[i];
            if self.next[i] == state {
                others += p * self.reward[i];
                self_probability += p;
            } else {
                others += p * (self.reward[i] + gamma * values[self.next[i]]);
            }
        }
        if self_probability == 0.0 {
            others
        } else {
            others / (1.0 - gamma * self_probability)
        }
    }

    /// Finds the strongly connected components of the graph restricted to the states not
    /// `excluded`, along outcomes of positive probability, each component after every component
    /// it leads to (Tarjan 1972, iteratively).
    fn find_components(&mut self, excluded: &[bool]) {
        let n = excluded.len();
        const UNSEEN: usize = usize::MAX;
        let mut index = vec![UNSEEN; n];
        let mut low = vec![0usize; n];
        let mut on_stack = vec![false; n];
        let mut stack: Vec<usize> = Vec::new();
        // (state, its next outcome to follow)
        let mut calls: Vec<(usize, usize)> = Vec::new();
        let mut counter = 0;
        self.order.clear();
        self.component_ends.clear();
        for root in 0..n {
            if excluded[root] || index[root] != UNSEEN {
                continue;
            }
            index[root] = counter;
            low[root] = counter;
            counter += 1;
            stack.push(root);
            on_stack[root] = true;
            calls.push((root, self.begins[root]));
            while let Some(&mut (state, ref mut cursor)) = calls.last_mut() {
                if *cursor < self.begins[state + 1] {
                    let i = *cursor;
                    *cursor += 1;
                    let to = self.next[i];
                    if to >= n || excluded[to] || self.probability[i] <= 0.0 {
                        continue;
                    }
                    if index[to] == UNSEEN {
                        index[to] = counter;
                        low[to] = counter;
                        counter += 1;
                        stack.push(to);
                        on_stack[to] = true;
                        calls.push((to, self.begins[to]));
                    } else if on_stack[to] {
                        low[state] = low[state].min(index[to]);
                    }
                    continue;
                }
                calls.pop();
                if let Some(&(caller, _)) = calls.last() {
                    low[caller] = low[caller].min(low[state]);
                }
                if low[state] == index[state] {
                    while let Some(member) = stack.pop() {
                        on_stack[member] = false;
                        self.order.push(member);
                        if member == state {
                            break;
                        }
                    }
                    self.component_ends.push(self.order.len());
                }
            }
        }
    }

    /// The components [`PolicyGraph::find_components`] found, in its order.
    fn components(&self) -> impl Iterator<Item = &[usize]> {
        let order = &self.order;
        let starts = std::iter::once(0).chain(self.component_ends.iter().copied());
        starts.zip(&self.component_ends).map(move |(start, &end)| &order[start..end])
    }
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
pub(crate) mod tests {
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

    /// A random MDP with `n_actions` actions, deterministic or not (then two outcomes a pair).
    pub(crate) fn random_mdp(n: usize, n_actions: usize, seed: &[(usize, f64, bool)], stochastic: bool) -> TabularMdp {
        let mut b = TabularMdpBuilder::new(n, n_actions);
        for s in 0..n {
            for a in 0..n_actions {
                let (next, reward, terminal) = seed[(s * n_actions + a) % seed.len()];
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
            let mdp = random_mdp(n, 2, &seed, stochastic);
            let gamma = Discount::new(0.8).unwrap();
            let v_star = value_iteration(&mdp, &ValueIterationConfig::new(gamma)).unwrap();
            let policy = crate::greedy_policy(&mdp, &v_star.values, gamma).unwrap();
            let v = evaluate_policy(&mdp, &policy, gamma).unwrap();
            for s in 0..n {
                prop_assert!((v[s] - v_star.values[s]).abs() < 1e-6, "state {s}: {} vs {}", v[s], v_star.values[s]);
            }
        }

        /// From roots, the values of the states the policy reaches are evaluate_policy's (bit for
        /// bit on a deterministic MDP, within 1e-10 on a stochastic one, at gamma 1 too, started
        /// from 0 or warm from arbitrary values) and the others NaN; the roots are always reached. A state reached but left out, or a value
        /// from another fixed point, would show.
        #[test]
        fn values_from_roots_are_the_full_values_on_the_states_reached(
            n in 1usize..10,
            seed in proptest::collection::vec((0usize..10, -5.0f64..5.0, any::<bool>()), 1..24),
            actions in proptest::collection::vec(0usize..3, 10),
            roots in proptest::collection::vec(0usize..10, 1..4),
            stochastic in any::<bool>(),
            gamma in prop_oneof![Just(1.0), 0.0f64..0.99],
        ) {
            let mdp = random_mdp(n, 3, &seed, stochastic);
            let policy = Policy::new(actions[..n].to_vec());
            let roots: Vec<usize> = roots.iter().map(|r| r % n).collect();
            let gamma = Discount::new(gamma).unwrap();
            let full = evaluate_policy(&mdp, &policy, gamma).unwrap();
            let from = evaluate_policy_from(&mdp, &policy, gamma, &roots, None).unwrap();
            let warm: Vec<f64> = (0..n).map(|s| seed[s % seed.len()].1 * 3.0).collect();
            let warmed = evaluate_policy_from(&mdp, &policy, gamma, &roots, Some(&warm)).unwrap();
            let reached = reached(&mdp, &policy, &roots);
            prop_assert!(roots.iter().all(|&r| reached[r]));
            for s in 0..n {
                if !reached[s] {
                    prop_assert!(from[s].is_nan() || gamma.get() >= 1.0 && stochastic, "state {s}: {}", from[s]);
                } else if stochastic && full[s].is_finite() {
                    prop_assert!((from[s] - full[s]).abs() <= 1e-10, "state {s}: {} vs {}", from[s], full[s]);
                    prop_assert!((warmed[s] - full[s]).abs() <= 1e-10, "state {s}: {} vs {}", warmed[s], full[s]);
                } else {
                    prop_assert_eq!(from[s].to_bits(), full[s].to_bits(), "state {}: {} vs {}", s, from[s], full[s]);
                    prop_assert_eq!(warmed[s].to_bits(), full[s].to_bits(), "state {}: warm start", s);
                }
            }
        }

        /// On a deterministic MDP the closed-form evaluation equals the iterative one.
        #[test]
        fn closed_form_equals_iteration(
            n in 1usize..8,
            seed in proptest::collection::vec((0usize..8, -5.0f64..5.0, any::<bool>()), 1..20),
            actions in proptest::collection::vec(0usize..2, 8),
        ) {
            let mdp = random_mdp(n, 2, &seed, false);
            let policy = Policy::new(actions[..n].to_vec());
            let closed = evaluate_deterministic(&mdp, &policy, 0.7, None);
            let iterated = evaluate_stochastic(&mdp, &policy, 0.7, None, None).unwrap();
            for s in 0..n {
                prop_assert!((closed[s] - iterated[s]).abs() < 1e-8, "state {s}: {} vs {}", closed[s], iterated[s]);
            }
        }
    }
}
