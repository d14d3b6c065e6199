//! Planning on a partly known tabular model with optimistic unknowns: the value-iteration step
//! of R-Max (thesis Algorithm 3), kept incremental so a replan costs microseconds.
//!
//! The planner holds, per (state, action) pair, either a model (expected reward and non-terminal
//! successor distribution, compiled from the [`Outcome`]s a model learner such as
//! [`crate::TabularModel`] predicts) or nothing, and then Q(s, a) = Rmax/(1-gamma), the value
//! of moving to the fictitious absorbing state. `rmax` glues it to the model learner.

use crate::greedy::TIE_TOLERANCE;
use crate::RlError;
use help_mdp::{Discount, Outcome, Policy};
use std::collections::VecDeque;

/// Tolerance on the total probability of the outcomes handed to [`OptimisticPlanner::set_known`].
const PROBABILITY_TOLERANCE: f64 = 1e-9;

/// The known pairs' models, compiled for backups into flat arrays (one allocation for all pairs,
/// so a backup reads its successors from contiguous memory instead of one heap block per pair).
///
/// Pair `p`'s successors are `states[start..start + len]` of its [`Slot`] (with `probabilities`
/// alongside); its place in the arena holds up to `capacity[p]` of them. A new model that fits
/// is written over the old one; one that does not goes to the end of the arena, and the arena is
/// compacted when more than half of it is abandoned places. Neither changes a number the
/// planner computes.
#[derive(Debug, Clone, Default)]
struct PairModels {
    slots: Vec<Slot>,
    capacity: Vec<u32>,
    /// Successor states of the non-terminal outcomes (terminal ones add no future).
    states: Vec<u32>,
    probabilities: Vec<f64>,
    /// Arena entries in abandoned places.
    abandoned: usize,
}

/// One pair's model: its expected immediate reward and where its successors are.
#[derive(Debug, Clone, Copy)]
struct Slot {
    reward: f64,
    start: u32,
    /// [`UNKNOWN`] for a pair without a model.
    len: u32,
}

/// The `len` of an unknown pair's slot.
const UNKNOWN: u32 = u32::MAX;

impl PairModels {
    fn new(n_pairs: usize) -> Self {
        Self {
            slots: vec![Slot { reward: 0.0, start: 0, len: UNKNOWN }; n_pairs],
            capacity: vec![0; n_pairs],
            ..Self::default()
        }
    }

    fn is_known(&self, pair: usize) -> bool {
        self.slots[pair].len != UNKNOWN
    }

    /// Makes a pair unknown; returns whether it was known.
    fn forget(&mut self, pair: usize) -> bool {
        std::mem::replace(&mut self.slots[pair].len, UNKNOWN) != UNKNOWN
    }

    fn set(&mut self, pair: usize, reward: f64, successors: &[(usize, f64)]) {
        let n = successors.len() as u32;
        let mut start = self.slots[pair].start;
        if n > self.capacity[pair] {
            self.abandoned += self.capacity[pair] as usize;
            start = self.states.len() as u32;
            self.capacity[pair] = n;
            self.states.resize(self.states.len() + successors.len(), 0);
            self.probabilities.resize(self.probabilities.len() + successors.len(), 0.0);
        }
        for (i, &(s, p)) in successors.iter().enumerate() {
            self.states[start as usize + i] = s as u32;
            self.probabilities[start as usize + i] = p;
        }
        self.slots[pair] = Slot { reward, start, len: n };
        if self.abandoned > 1024 && self.abandoned * 2 > self.states.len() {
            self.compact();
        }
    }

    /// Rewrites the arena with every place at its pair's current length, in pair order.
    fn compact(&mut self) {
        let mut states = Vec::with_capacity(self.states.len() - self.abandoned);
        let mut probabilities = Vec::with_capacity(states.capacity());
        for (slot, capacity) in self.slots.iter_mut().zip(&mut self.capacity) {
            let (start, len) = (slot.start as usize, if slot.len == UNKNOWN { 0 } else { slot.len as usize });
            slot.start = states.len() as u32;
            *capacity = len as u32;
            states.extend_from_slice(&self.states[start..start + len]);
            probabilities.extend_from_slice(&self.probabilities[start..start + len]);
        }
        self.states = states;
        self.probabilities = probabilities;
        self.abandoned = 0;
    }
}

/// Each state's predecessors (the states with a known pair leading to it), in flat arrays:
/// state `s`'s list is `arena[start[s]..start[s] + len[s]]`, with room for `capacity[s]`; a
/// full list moves to the end of the arena with twice the room. Lists only grow.
#[derive(Debug, Clone)]
struct Predecessors {
    start: Vec<u32>,
    len: Vec<u32>,
    capacity: Vec<u32>,
    arena: Vec<u32>,
}

impl Predecessors {
    fn new(n_states: usize) -> Self {
        Self { start: vec![0; n_states], len: vec![0; n_states], capacity: vec![0; n_states], arena: Vec::new() }
    }

    fn of(&self, state: usize) -> &[u32] {
        let start = self.start[state] as usize;
        &self.arena[start..start + self.len[state] as usize]
    }

    /// Adds `predecessor` to `state`'s list unless it is there.
    fn add(&mut self, state: usize, predecessor: usize) {
        let predecessor = predecessor as u32;
        if self.of(state).contains(&predecessor) {
            return;
        }
        let (start, len) = (self.start[state] as usize, self.len[state] as usize);
        if len as u32 == self.capacity[state] {
            let capacity = (2 * len).max(4);
            let new_start = self.arena.len();
            self.arena.extend_from_within(start..start + len);
            self.arena.resize(new_start + capacity, 0);
            self.start[state] = new_start as u32;
            self.capacity[state] = capacity as u32;
        }
        let at = self.start[state] as usize + len;
        self.arena[at] = predecessor;
        self.len[state] += 1;
    }
}

/// Asynchronous value iteration on a model whose unknown pairs are worth Rmax/(1-gamma).
///
/// ## The algorithm
/// Q(s, a) = Rmax/(1-gamma) for an unknown pair; for a known one
/// Q(s, a) = R(s, a) + gamma * sum_{s'} P(s' | s, a) V(s'), where terminal outcomes contribute
/// their reward and no future; V(s) = max_a Q(s, a). This is the Bellman optimality equation of
/// the thesis's model with a fictitious state S_o (see [`crate::TabularModel::optimistic_mdp`]).
///
/// It starts from the exact solution of the all-unknown model (every value Rmax/(1-gamma)).
/// When a pair's model changes, the planner warm-starts from the previous values and backs up
/// only the states that can be affected: a FIFO work list seeded with the pair's state; a state
/// whose value has moved by more than `tolerance` since its predecessors were last told puts
/// them (the states with a known pair leading to it) on the list. This is Gauss-Seidel value
/// iteration restricted to the states whose values change (as in prioritized sweeping, Moore and
/// Atkeson 1993); with gamma < 1 it converges, and every Bellman residual ends below about
/// `tolerance`, so values are within about tolerance/(1-gamma) of the model's exact solution.
#[derive(Debug, Clone)]
pub struct OptimisticPlanner {
    n_states: usize,
    n_actions: usize,
    gamma: f64,
    optimistic_value: f64,
    tolerance: f64,
    pairs: PairModels,
    /// A compiled model's successors, before it is stored (kept to reuse its allocation).
    compiled: Vec<(usize, f64)>,
    predecessors: Predecessors,
    values: Vec<f64>,
    q: Vec<f64>,
    /// `argmax_lowest` of each state's Q-row, updated with the row.
    greedy: Vec<usize>,
    pending: Vec<f64>,
    queue: VecDeque<usize>,
    queued: Vec<bool>,
    n_known: usize,
    n_state_backups: u64,
}

impl OptimisticPlanner {
    /// A planner for `n_states` x `n_actions` with every pair unknown (so every value is
    /// `optimistic_value`, normally [`crate::optimistic_value`]`(rmax, gamma)`).
    ///
    /// # Errors
    /// A size of 0, gamma = 1 (the optimistic value would be infinite and value iteration need
    /// not converge), a non-finite `optimistic_value`, or a `tolerance` that is not positive or
    /// is below 1e-12 times the optimistic value (floating point could not reach it).
    pub fn new(
        n_states: usize,
        n_actions: usize,
        gamma: Discount,
        optimistic_value: f64,
        tolerance: f64,
    ) -> Result<Self, RlError> {
        crate::greedy::check_sizes(n_states, n_actions)?;
        if n_states >= u32::MAX as usize {
            return Err(RlError::BadParameter {
                name: "n_states",
                value: n_states.to_string(),
                expected: "fewer than 2^32 - 1 states (the planner stores them in 32 bits)",
            });
        }
        check_planning_gamma(gamma.get())?;
        if !optimistic_value.is_finite() {
            return Err(RlError::BadParameter {
                name: "optimistic_value",
                value: optimistic_value.to_string(),
                expected: "a finite number: Rmax/(1-gamma) with a finite Rmax and gamma < 1",
            });
        }
        check_tolerance(tolerance, optimistic_value)?;
        let n_pairs = n_states * n_actions;
        Ok(Self {
            n_states,
            n_actions,
            gamma: gamma.get(),
            optimistic_value,
            tolerance,
            pairs: PairModels::new(n_pairs),
            compiled: Vec::new(),
            predecessors: Predecessors::new(n_states),
            values: vec![optimistic_value; n_states],
            q: vec![optimistic_value; n_pairs],
            greedy: vec![0; n_states],
            pending: vec![0.0; n_states],
            queue: VecDeque::new(),
            queued: vec![false; n_states],
            n_known: 0,
            n_state_backups: 0,
        })
    }

    /// Gives a pair a model (replacing any earlier one) and replans. Returns the number of state
    /// backups the replan took.
    ///
    /// # Errors
    /// An index out of range, or outcomes that are not a distribution with finite rewards; the
    /// planner is then unchanged.
    pub fn set_known(&mut self, state: usize, action: usize, outcomes: &[Outcome]) -> Result<u64, RlError> {
        self.set_known_deferred(state, action, outcomes)?;
        Ok(self.replan())
    }

    /// Gives a pair a model like [`OptimisticPlanner::set_known`] but does not replan: the
    /// pair's state waits on the work list until [`OptimisticPlanner::replan`]. Changing many
    /// pairs at once (a condition-effect model's new prediction for one action in every state)
    /// this way costs one replan instead of one per pair.
    ///
    /// # Errors
    /// As [`OptimisticPlanner::set_known`]; the planner is then unchanged.
    pub fn set_known_deferred(&mut self, state: usize, action: usize, outcomes: &[Outcome]) -> Result<(), RlError> {
        let pair = self.checked_pair(state, action)?;
        let mut compiled = std::mem::take(&mut self.compiled);
        let reward = self.compile(state, action, outcomes, &mut compiled);
        let reward = match reward {
            Ok(reward) => reward,
            Err(error) => {
                self.compiled = compiled;
                return Err(error);
            }
        };
        for &(next_state, _) in &compiled {
            self.predecessors.add(next_state, state);
        }
        if !self.pairs.is_known(pair) {
            self.n_known += 1;
        }
        self.pairs.set(pair, reward, &compiled);
        self.compiled = compiled;
        self.push(state);
        Ok(())
    }

    /// Makes a pair unknown again (worth Rmax/(1-gamma)) and replans; returns the state backups.
    ///
    /// # Errors
    /// An index out of range.
    pub fn set_unknown(&mut self, state: usize, action: usize) -> Result<u64, RlError> {
        self.set_unknown_deferred(state, action)?;
        Ok(self.replan())
    }

    /// Makes a pair unknown like [`OptimisticPlanner::set_unknown`] but leaves the replan to
    /// [`OptimisticPlanner::replan`].
    ///
    /// # Errors
    /// An index out of range.
    pub fn set_unknown_deferred(&mut self, state: usize, action: usize) -> Result<(), RlError> {
        let pair = self.checked_pair(state, action)?;
        if self.pairs.forget(pair) {
            self.n_known -= 1;
            self.push(state);
        }
        Ok(())
    }

    /// Replans after deferred changes: runs the work list until no value moves by more than the
    /// tolerance. Returns the state backups it took (0 if nothing was waiting).
    pub fn replan(&mut self) -> u64 {
        let before = self.n_state_backups;
        while let Some(s) = self.queue.pop_front() {
            self.queued[s] = false;
            let new_value = self.backup_state(s);
            self.pending[s] += (new_value - self.values[s]).abs();
            self.values[s] = new_value;
            if self.pending[s] > self.tolerance {
                self.pending[s] = 0.0;
                let start = self.predecessors.start[s] as usize;
                for i in start..start + self.predecessors.len[s] as usize {
                    let p = self.predecessors.arena[i] as usize;
                    self.push(p);
                }
            }
        }
        self.n_state_backups - before
    }

    /// Whether a pair has a model. Panics if an index is out of range.
    pub fn is_known(&self, state: usize, action: usize) -> bool {
        self.pairs.is_known(self.pair(state, action))
    }

    /// How many pairs have a model.
    pub fn n_known(&self) -> usize {
        self.n_known
    }

    /// V(s) for every state.
    pub fn values(&self) -> &[f64] {
        &self.values
    }

    /// The Q-table, laid out `state * n_actions + action`.
    pub fn q_table(&self) -> &[f64] {
        &self.q
    }

    /// The Q-values of one state's actions. Panics if `state` is out of range.
    pub fn q_row(&self, state: usize) -> &[f64] {
        &self.q[state * self.n_actions..(state + 1) * self.n_actions]
    }

    /// Q(state, action). Panics if an index is out of range.
    pub fn q(&self, state: usize, action: usize) -> f64 {
        self.q[self.pair(state, action)]
    }

    /// The greedy action in `state`, lowest index on ties. Panics if `state` is out of range.
    pub fn greedy_action(&self, state: usize) -> usize {
        self.greedy[state]
    }

    /// The greedy policy over every state.
    pub fn greedy_policy(&self) -> Policy {
        Policy::new(self.greedy.clone())
    }

    /// The value of an unknown pair, Rmax/(1-gamma).
    pub fn optimistic_value(&self) -> f64 {
        self.optimistic_value
    }

    /// The discount.
    pub fn gamma(&self) -> f64 {
        self.gamma
    }

    /// The convergence tolerance.
    pub fn tolerance(&self) -> f64 {
        self.tolerance
    }

    /// State backups done over the planner's life (a measure of planning work).
    pub fn n_state_backups(&self) -> u64 {
        self.n_state_backups
    }

    /// Checks a pair's outcomes and compiles them: returns the expected reward and writes the
    /// non-terminal successors into `successors`.
    fn compile(
        &self,
        state: usize,
        action: usize,
        outcomes: &[Outcome],
        successors: &mut Vec<(usize, f64)>,
    ) -> Result<f64, RlError> {
        let bad = |problem: String| RlError::BadOutcomes { state, action, problem };
        if outcomes.is_empty() {
            return Err(bad("are empty".into()));
        }
        let mut total = 0.0;
        let mut reward = 0.0;
        successors.clear();
        for o in outcomes {
            if !(0.0..=1.0).contains(&o.probability) {
                return Err(bad(format!("include probability {}", o.probability)));
            }
            if o.next_state >= self.n_states {
                return Err(RlError::StateOutOfRange { state: o.next_state, n_states: self.n_states });
            }
            if !o.reward.is_finite() {
                return Err(RlError::NonFiniteReward { state, action, reward: o.reward });
            }
            total += o.probability;
            reward += o.probability * o.reward;
            if !o.terminal && o.probability > 0.0 {
                match successors.iter_mut().find(|(s, _)| *s == o.next_state) {
                    Some((_, p)) => *p += o.probability,
                    None => successors.push((o.next_state, o.probability)),
                }
            }
        }
        if (total - 1.0).abs() > PROBABILITY_TOLERANCE {
            return Err(bad(format!("have probabilities summing to {total}")));
        }
        Ok(reward)
    }

    /// Recomputes `state`'s Q-row (and greedy action) from the current values and returns its
    /// new value.
    fn backup_state(&mut self, state: usize) -> f64 {
        self.n_state_backups += 1;
        let n_actions = self.n_actions;
        let (values, pairs) = (&self.values, &self.pairs);
        let row = &mut self.q[state * n_actions..(state + 1) * n_actions];
        let mut best = f64::NEG_INFINITY;
        for (q, slot) in row.iter_mut().zip(&pairs.slots[state * n_actions..(state + 1) * n_actions]) {
            *q = if slot.len == UNKNOWN {
                self.optimistic_value
            } else {
                let range = slot.start as usize..(slot.start + slot.len) as usize;
                let future: f64 = pairs.states[range.clone()]
                    .iter()
                    .zip(&pairs.probabilities[range])
                    .map(|(&s, &p)| p * values[s as usize])
                    .sum();
                slot.reward + self.gamma * future
            };
            best = best.max(*q);
        }
        // argmax_lowest's rule with the maximum just computed (the same fold, so the same number).
        self.greedy[state] = row.iter().position(|&q| q >= best - TIE_TOLERANCE).unwrap_or(0);
        best
    }

    fn push(&mut self, state: usize) {
        if !self.queued[state] {
            self.queued[state] = true;
            self.queue.push_back(state);
        }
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

/// An error unless `gamma < 1` (R-Max's planning needs a finite optimistic value).
pub(crate) fn check_planning_gamma(gamma: f64) -> Result<(), RlError> {
    if !(0.0..1.0).contains(&gamma) {
        return Err(RlError::BadParameter {
            name: "gamma",
            value: gamma.to_string(),
            expected:
                "a discount in [0, 1) for R-Max: unknown pairs are worth Rmax/(1-gamma), infinite at 1; use e.g. 0.95",
        });
    }
    Ok(())
}

/// An error unless `rmax`, the bound on any reward, is finite and positive.
pub(crate) fn check_rmax(rmax: f64) -> Result<(), RlError> {
    if !(rmax.is_finite() && rmax > 0.0) {
        return Err(RlError::BadParameter {
            name: "rmax",
            value: rmax.to_string(),
            expected: "a finite positive upper bound on the reward, such as 20 for Taxi",
        });
    }
    Ok(())
}

/// An error unless `tolerance` is positive, finite and reachable in floating point.
pub(crate) fn check_tolerance(tolerance: f64, optimistic_value: f64) -> Result<(), RlError> {
    if !(tolerance.is_finite() && tolerance > 0.0 && tolerance >= 1e-12 * optimistic_value.abs()) {
        return Err(RlError::BadParameter {
            name: "tolerance",
            value: tolerance.to_string(),
            expected: "a positive finite number no smaller than 1e-12 * Rmax/(1-gamma), such as 1e-6",
        });
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{optimistic_value, TabularModel};
    use help_mdp::{value_iteration, Transition, ValueIterationConfig};
    use proptest::prelude::*;

    fn planner(n_states: usize, n_actions: usize, gamma: f64, rmax: f64) -> OptimisticPlanner {
        let gamma_d = Discount::new(gamma).unwrap();
        OptimisticPlanner::new(n_states, n_actions, gamma_d, optimistic_value(rmax, gamma).unwrap(), 1e-9).unwrap()
    }

    fn det(next_state: usize, reward: f64, terminal: bool) -> Vec<Outcome> {
        vec![Outcome { probability: 1.0, next_state, reward, terminal }]
    }

    #[test]
    fn an_unknown_pair_is_worth_rmax_over_one_minus_gamma_not_rmax() {
        let mut p = planner(3, 2, 0.95, 20.0);
        assert!(p.q_table().iter().all(|&q| (q - 400.0).abs() < 1e-9));
        assert!(p.values().iter().all(|&v| (v - 400.0).abs() < 1e-9));
        p.set_known(0, 0, &det(1, -1.0, false)).unwrap();
        // Q(0,0) = -1 + 0.95 * V(1) = -1 + 0.95 * 400; the unknown Q(0,1) stays 400, so it is preferred.
        assert!((p.q(0, 0) - (-1.0 + 0.95 * 400.0)).abs() < 1e-9);
        assert_eq!(p.q(0, 1), p.optimistic_value());
        assert!((p.optimistic_value() - 400.0).abs() < 1e-9);
        assert_eq!(p.greedy_action(0), 1);
        assert_eq!(p.greedy_action(2), 0);
    }

    #[test]
    fn terminal_outcomes_add_no_future_value() {
        let mut p = planner(2, 1, 0.9, 10.0);
        p.set_known(0, 0, &det(1, 5.0, true)).unwrap();
        assert!((p.q(0, 0) - 5.0).abs() < 1e-12);
        let half = [
            Outcome { probability: 0.5, next_state: 1, reward: 2.0, terminal: true },
            Outcome { probability: 0.5, next_state: 1, reward: 4.0, terminal: false },
        ];
        p.set_known(0, 0, &half).unwrap();
        assert!((p.q(0, 0) - (3.0 + 0.9 * 0.5 * 100.0)).abs() < 1e-9);
    }

    #[test]
    fn forgetting_a_pair_restores_optimism() {
        let mut p = planner(2, 1, 0.9, 1.0);
        p.set_known(0, 0, &det(0, 0.0, false)).unwrap();
        assert!(p.values()[0].abs() < 1e-6);
        assert_eq!(p.n_known(), 1);
        p.set_unknown(0, 0).unwrap();
        assert_eq!(p.values()[0], p.optimistic_value());
        assert_eq!(p.n_known(), 0);
        assert_eq!(p.set_unknown(0, 0).unwrap(), 0);
    }

    #[test]
    fn bad_models_are_refused() {
        let mut p = planner(2, 2, 0.9, 1.0);
        let before = p.q_table().to_vec();
        assert!(matches!(p.set_known(0, 0, &[]), Err(RlError::BadOutcomes { .. })));
        let short = [Outcome { probability: 0.4, next_state: 1, reward: 0.0, terminal: false }];
        assert!(matches!(p.set_known(0, 0, &short), Err(RlError::BadOutcomes { .. })));
        assert!(matches!(p.set_known(0, 0, &det(2, 0.0, false)), Err(RlError::StateOutOfRange { .. })));
        assert!(matches!(p.set_known(0, 0, &det(1, f64::NAN, false)), Err(RlError::NonFiniteReward { .. })));
        assert!(matches!(p.set_known(0, 2, &det(1, 0.0, false)), Err(RlError::ActionOutOfRange { .. })));
        assert_eq!(p.q_table(), &before[..]);
        assert_eq!(p.n_known(), 0);
    }

    #[test]
    fn planning_needs_gamma_below_one_and_a_reachable_tolerance() {
        let one = Discount::new(1.0).unwrap();
        assert!(matches!(
            OptimisticPlanner::new(2, 2, one, 1.0, 1e-6),
            Err(RlError::BadParameter { name: "gamma", .. })
        ));
        let g = Discount::new(0.9).unwrap();
        for tol in [0.0, -1.0, f64::NAN, 1e-20] {
            assert!(matches!(
                OptimisticPlanner::new(2, 2, g, 10.0, tol),
                Err(RlError::BadParameter { name: "tolerance", .. })
            ));
        }
        assert!(OptimisticPlanner::new(2, 2, g, f64::INFINITY, 1e-6).is_err());
    }

    proptest! {
        /// The incremental planner agrees with exact value iteration on the explicit optimistic
        /// MDP (thesis Algorithm 3's S + 1 states), whatever order pairs become known in.
        #[test]
        fn incremental_planning_matches_value_iteration_on_the_optimistic_mdp(
            steps in prop::collection::vec((0usize..6, 0usize..3, -2.0f64..1.0, 0usize..6, prop::bool::weighted(0.1)), 1..120),
            m in 1usize..3,
            gamma in 0.0f64..0.97,
        ) {
            let rmax = 1.0;
            let mut model = TabularModel::new(6, 3, m).unwrap();
            let mut p = OptimisticPlanner::new(6, 3, Discount::new(gamma).unwrap(), rmax / (1.0 - gamma), 1e-10).unwrap();
            for &(s, a, r, s2, terminal) in &steps {
                let t = Transition { state: s, action: a, reward: r, next_state: s2, terminal };
                if model.record(&t).unwrap() == crate::Recorded::BecameKnown {
                    p.set_known(s, a, &model.empirical_outcomes(s, a)).unwrap();
                }
            }
            let mdp = model.optimistic_mdp(rmax).unwrap();
            let exact = value_iteration(&mdp, &ValueIterationConfig::new(Discount::new(gamma).unwrap())).unwrap();
            let bound = 1e-10 / (1.0 - gamma) * 10.0 + 1e-9;
            for s in 0..6 {
                prop_assert!((p.values()[s] - exact.values[s]).abs() < bound, "state {}: {} vs {}", s, p.values()[s], exact.values[s]);
            }
            prop_assert!((exact.values[6] - rmax / (1.0 - gamma)).abs() < 1e-6);
        }
    }

    /// Models replaced many times over, longer and shorter (so slots move to the end of the
    /// arena, are reused and the arena is compacted), plan exactly as a planner given only the
    /// final models: the arena bookkeeping loses no successor and mixes up no pair.
    #[test]
    fn replaced_models_plan_as_the_final_ones() {
        let n = 200;
        let mut churned = planner(n, 2, 0.9, 1.0);
        let model = |s: usize, round: usize| -> Vec<Outcome> {
            let k = 1 + (s + round) % 5;
            (0..k)
                .map(|i| Outcome {
                    probability: 1.0 / k as f64,
                    next_state: (s + i + round) % n,
                    reward: -(((s + i) % 3) as f64),
                    terminal: i == 4,
                })
                .collect()
        };
        for round in 0..60 {
            for s in 0..n {
                churned.set_known_deferred(s, round % 2, &model(s, round)).unwrap();
            }
            churned.replan();
        }
        let mut fresh = planner(n, 2, 0.9, 1.0);
        for s in 0..n {
            fresh.set_known(s, 0, &model(s, 58)).unwrap();
            fresh.set_known(s, 1, &model(s, 59)).unwrap();
        }
        for s in 0..n {
            assert!((churned.values()[s] - fresh.values()[s]).abs() < 1e-6, "state {s}");
            for a in 0..2 {
                assert!((churned.q(s, a) - fresh.q(s, a)).abs() < 1e-6, "pair ({s}, {a})");
            }
            assert_eq!(churned.greedy_action(s), argmax_lowest_row(&churned, s));
        }
        assert_eq!(churned.n_known(), 2 * n);
    }

    fn argmax_lowest_row(p: &OptimisticPlanner, s: usize) -> usize {
        crate::greedy::argmax_lowest(p.q_row(s))
    }

    /// Deferred changes and one replan reach the same values as replanning after each change.
    #[test]
    fn deferred_changes_then_one_replan_match_immediate_replans() {
        let mut eager = planner(3, 2, 0.9, 1.0);
        let mut lazy = planner(3, 2, 0.9, 1.0);
        let models = [(0, 0, det(1, -1.0, false)), (1, 0, det(2, -1.0, false)), (2, 0, det(2, 5.0, true))];
        for (s, a, o) in &models {
            eager.set_known(*s, *a, o).unwrap();
            lazy.set_known_deferred(*s, *a, o).unwrap();
        }
        assert!(lazy.replan() > 0);
        assert_eq!(lazy.replan(), 0, "nothing left to do");
        for s in 0..3 {
            assert!((eager.values()[s] - lazy.values()[s]).abs() < 1e-6);
        }
        eager.set_unknown(2, 0).unwrap();
        lazy.set_unknown_deferred(2, 0).unwrap();
        lazy.replan();
        for s in 0..3 {
            assert!((eager.values()[s] - lazy.values()[s]).abs() < 1e-6);
        }
        assert!(lazy.set_known_deferred(3, 0, &det(0, 0.0, false)).is_err());
    }
}
