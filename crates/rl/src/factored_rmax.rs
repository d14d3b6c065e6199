//! Factored R-Max (Kearns and Koller 1999; Guestrin, Patrascu and Schuurmans 2002): R-Max whose
//! model is a dynamic Bayesian network with a given structure, the "Factored R-Max" baseline of
//! Diuk, Cohen and Littman 2008's Taxi table (1,676 steps), between flat R-Max and DOORmax.
//!
//! The domain's [`FactoredView`] says which current variables each next variable depends on
//! under each action, and which ones the reward depends on. The model keeps, per action and
//! variable, the next values seen for each configuration of the parents, and per action the
//! rewards and endings seen for each configuration of the reward's parents; an entry is known
//! after `m` samples and then frozen (as R-Max's pairs are). A pair's prediction is known when
//! every entry it needs is known: the next state's distribution is the product of the variables'
//! distributions (with the reward's mean and the probability of ending), and otherwise the
//! planner values it at Rmax/(1-gamma), so the agent explores it. Because entries are shared by
//! every state with the same parent values, one step teaches many pairs at once.

use crate::model_agent::{check_transition, ModelAgent, ModelChange, ModelLearner};
use crate::planner::{check_planning_gamma, check_rmax, check_tolerance};
use crate::RlError;
use help_mdp::{Discount, FactoredView, Outcome, Transition};
use std::collections::HashMap;

/// Samples of one variable's next value for one configuration of its parents.
#[derive(Debug, Clone, Default)]
struct NextValues {
    total: usize,
    /// (value, times seen), in the order first seen.
    values: Vec<(i64, usize)>,
}

/// Samples of one action's reward and ending for one configuration of the reward's parents.
#[derive(Debug, Clone, Copy, Default)]
struct RewardSamples {
    total: usize,
    sum: f64,
    endings: usize,
}

/// The factored transition and reward model (module doc).
///
/// Entries are numbered once, at construction: `next_entry[(action * n_variables + variable) *
/// n_states + state]` is the entry (parent configuration) a state reads for that variable under
/// that action, and `reward_entry[action * n_states + state]` its reward entry, so learning and
/// predicting are array lookups.
#[derive(Debug, Clone)]
pub struct FactoredModel {
    n_states: usize,
    n_actions: usize,
    n_variables: usize,
    m: usize,
    /// Each state's variable values.
    variables: Vec<Vec<i64>>,
    /// The way back from variable values to a state.
    states: HashMap<Vec<i64>, usize>,
    next_entry: Vec<u32>,
    reward_entry: Vec<u32>,
    next: Vec<NextValues>,
    rewards: Vec<RewardSamples>,
}

/// Numbers the distinct parent configurations of `parents` over `variables`, one id per state.
fn number_entries(variables: &[Vec<i64>], parents: &[usize], ids: &mut HashMap<Vec<i64>, u32>, out: &mut Vec<u32>) {
    ids.clear();
    for v in variables {
        let key: Vec<i64> = parents.iter().map(|&p| v[p]).collect();
        let next_id = ids.len() as u32;
        out.push(*ids.entry(key).or_insert(next_id));
    }
}

impl FactoredModel {
    /// The model of states `0..n_states` of `view` with `n_actions` actions, entries known after
    /// `m` samples.
    ///
    /// # Errors
    /// A size of 0, `m = 0`, a view whose states do not have the same number of variables, two
    /// states with the same variables, or a parent index out of range.
    pub fn new(view: &dyn FactoredView, n_states: usize, n_actions: usize, m: usize) -> Result<Self, RlError> {
        crate::model::check_m(m)?;
        let bad =
            |value: String, expected: &'static str| RlError::BadParameter { name: "factored view", value, expected };
        if n_states == 0 || n_actions == 0 {
            return Err(bad(format!("{n_states} states, {n_actions} actions"), "at least one state and one action"));
        }
        let variables: Vec<Vec<i64>> = (0..n_states).map(|s| view.variables(s)).collect();
        let n_variables = variables[0].len();
        let mut states = HashMap::with_capacity(n_states);
        for (s, v) in variables.iter().enumerate() {
            if v.len() != n_variables || n_variables == 0 {
                return Err(bad(
                    format!("state {s} has {} variables", v.len()),
                    "the same number (>= 1) in every state",
                ));
            }
            if states.insert(v.clone(), s).is_some() {
                return Err(bad(format!("{v:?} names two states"), "variables that tell every state apart"));
            }
        }
        let in_range = |list: &[usize]| list.iter().all(|&p| p < n_variables);
        let (mut next_entry, mut reward_entry) = (Vec::new(), Vec::new());
        let (mut n_next, mut n_rewards) = (0u32, 0u32);
        let mut ids = HashMap::new();
        for action in 0..n_actions {
            for variable in 0..n_variables {
                let parents = view.transition_parents(action, variable);
                if !in_range(&parents) {
                    return Err(bad(format!("{parents:?}"), "parents among the view's variables"));
                }
                let first = next_entry.len();
                number_entries(&variables, &parents, &mut ids, &mut next_entry);
                for id in &mut next_entry[first..] {
                    *id += n_next;
                }
                n_next += ids.len() as u32;
            }
            let parents = view.reward_parents(action);
            if !in_range(&parents) {
                return Err(bad(format!("{parents:?}"), "parents among the view's variables"));
            }
            let first = reward_entry.len();
            number_entries(&variables, &parents, &mut ids, &mut reward_entry);
            for id in &mut reward_entry[first..] {
                *id += n_rewards;
            }
            n_rewards += ids.len() as u32;
        }
        Ok(Self {
            n_states,
            n_actions,
            n_variables,
            m,
            variables,
            states,
            next_entry,
            reward_entry,
            next: vec![NextValues::default(); n_next as usize],
            rewards: vec![RewardSamples::default(); n_rewards as usize],
        })
    }

    fn next_of(&self, state: usize, action: usize, variable: usize) -> usize {
        self.next_entry[(action * self.n_variables + variable) * self.n_states + state] as usize
    }

    fn reward_of(&self, state: usize, action: usize) -> usize {
        self.reward_entry[action * self.n_states + state] as usize
    }

    /// Entries (parent configurations over all actions and variables, and rewards) known so far.
    pub fn n_known(&self) -> usize {
        self.next.iter().filter(|e| e.total >= self.m).count()
            + self.rewards.iter().filter(|e| e.total >= self.m).count()
    }
}

impl ModelLearner for FactoredModel {
    fn n_states(&self) -> usize {
        self.n_states
    }

    fn n_actions(&self) -> usize {
        self.n_actions
    }

    fn learn(&mut self, t: &Transition) -> Result<ModelChange, RlError> {
        check_transition(t, self.n_states, self.n_actions)?;
        let mut became_known = false;
        for i in 0..self.n_variables {
            let value = self.variables[t.next_state][i];
            let id = self.next_of(t.state, t.action, i);
            let entry = &mut self.next[id];
            if entry.total >= self.m {
                continue; // known entries are frozen, as R-Max's pairs
            }
            entry.total += 1;
            match entry.values.iter_mut().find(|(v, _)| *v == value) {
                Some((_, n)) => *n += 1,
                None => entry.values.push((value, 1)),
            }
            became_known |= entry.total == self.m;
        }
        let id = self.reward_of(t.state, t.action);
        let entry = &mut self.rewards[id];
        if entry.total < self.m {
            entry.total += 1;
            entry.sum += t.reward;
            entry.endings += usize::from(t.terminal);
            became_known |= entry.total == self.m;
        }
        Ok(if became_known { ModelChange::Action(t.action) } else { ModelChange::Unchanged })
    }

    fn predict(&self, state: usize, action: usize, outcomes: &mut Vec<Outcome>) -> bool {
        outcomes.clear();
        let reward = &self.rewards[self.reward_of(state, action)];
        if reward.total < self.m {
            return false;
        }
        let mut entries = Vec::with_capacity(self.n_variables);
        for i in 0..self.n_variables {
            let entry = &self.next[self.next_of(state, action, i)];
            if entry.total < self.m {
                return false;
            }
            entries.push(entry);
        }
        // The product of the variables' next-value distributions, as (probability, values).
        let mut joint: Vec<(f64, Vec<i64>)> = vec![(1.0, Vec::with_capacity(self.n_variables))];
        for entry in entries {
            if let [(v, _)] = entry.values[..] {
                joint.iter_mut().for_each(|(_, values)| values.push(v)); // one value: no branching
                continue;
            }
            let mut grown = Vec::with_capacity(joint.len() * entry.values.len());
            for (p, values) in &joint {
                for &(v, n) in &entry.values {
                    let mut values = values.clone();
                    values.push(v);
                    grown.push((p * n as f64 / entry.total as f64, values));
                }
            }
            joint = grown;
        }
        // Combinations that are no state (a structure too coarse for the domain) are dropped and
        // the rest renormalised; if none is a state the pair stays unknown.
        let states: Vec<(f64, usize)> =
            joint.iter().filter_map(|(p, v)| self.states.get(v.as_slice()).map(|&s| (*p, s))).collect();
        let mass: f64 = states.iter().map(|(p, _)| p).sum();
        if mass <= 0.0 {
            return false;
        }
        let mean = reward.sum / reward.total as f64;
        let ending = reward.endings as f64 / reward.total as f64;
        for (p, next_state) in states {
            let p = p / mass;
            for (terminal, share) in [(false, 1.0 - ending), (true, ending)] {
                if share > 0.0 {
                    outcomes.push(Outcome { probability: p * share, next_state, reward: mean, terminal });
                }
            }
        }
        true
    }
}

/// Checked hyperparameters of [`FactoredRmaxAgent`]; made by [`FactoredRmaxParams::check`].
#[derive(Debug, Clone, PartialEq)]
pub struct ValidFactoredRmaxParams {
    gamma: f64,
    rmax: f64,
    m: usize,
    tolerance: f64,
}

/// Hyperparameters of [`FactoredRmaxAgent`], unchecked until [`FactoredRmaxParams::check`].
///
/// Required: the discount (< 1) and Rmax, an upper bound on any reward (20 for Taxi). Defaults:
/// `m = 1` sample per entry (Taxi is deterministic), `tolerance = 1e-6`.
#[derive(Debug, Clone, PartialEq)]
pub struct FactoredRmaxParams(ValidFactoredRmaxParams);

impl FactoredRmaxParams {
    /// The default samples after which an entry is known.
    pub const DEFAULT_M: usize = 1;

    /// Parameters with discount `gamma` and reward bound `rmax`.
    pub fn new(gamma: f64, rmax: f64) -> Self {
        Self(ValidFactoredRmaxParams { gamma, rmax, m: Self::DEFAULT_M, tolerance: 1e-6 })
    }

    /// Sets the samples after which an entry is known (>= 1; default 1).
    pub fn m(mut self, m: usize) -> Self {
        self.0.m = m;
        self
    }

    /// Sets the planner's tolerance (positive; default 1e-6).
    pub fn tolerance(mut self, tolerance: f64) -> Self {
        self.0.tolerance = tolerance;
        self
    }

    /// Checks: gamma in [0, 1), rmax finite and positive, m >= 1, a positive reachable tolerance.
    pub fn check(&self) -> Result<ValidFactoredRmaxParams, RlError> {
        let p = &self.0;
        check_planning_gamma(p.gamma)?;
        check_rmax(p.rmax)?;
        crate::model::check_m(p.m)?;
        check_tolerance(p.tolerance, p.rmax / (1.0 - p.gamma))?;
        Ok(p.clone())
    }
}

/// Factored R-Max: the [`FactoredModel`] planned on by the incremental optimistic planner.
pub type FactoredRmaxAgent = ModelAgent<FactoredModel>;

impl ModelAgent<FactoredModel> {
    /// The Factored R-Max agent for states `0..n_states` of `view` and `n_actions` actions.
    ///
    /// # Errors
    /// A view [`FactoredModel::new`] rejects.
    pub fn factored_rmax(
        view: &dyn FactoredView,
        n_states: usize,
        n_actions: usize,
        params: &ValidFactoredRmaxParams,
    ) -> Result<Self, RlError> {
        let model = FactoredModel::new(view, n_states, n_actions, params.m)?;
        let gamma = Discount::new(params.gamma).expect("checked by FactoredRmaxParams::check");
        ModelAgent::with_model(model, gamma, params.rmax / (1.0 - params.gamma), params.tolerance)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use help_mdp::{Agent, Environment, TabularEnvironment};

    /// Two independent switches, each flipped by its own action; the reward is +1 when the
    /// flipped switch ends on, else 0; action 2 does nothing. Variables: the two switches.
    struct Switches;

    impl Switches {
        fn env() -> TabularEnvironment {
            let mut b = help_mdp::TabularMdpBuilder::new(4, 3);
            for s in 0..4usize {
                for a in 0..3usize {
                    let next = if a < 2 { s ^ (1 << a) } else { s };
                    let reward = if a < 2 && next & (1 << a) != 0 { 1.0 } else { 0.0 };
                    b.outcome(s, a, 1.0, next, reward, false).unwrap();
                }
            }
            b.start(0, 1.0);
            TabularEnvironment::new(b.build().unwrap())
        }
    }

    impl FactoredView for Switches {
        fn variable_names(&self) -> Vec<String> {
            vec!["a".into(), "b".into()]
        }
        fn variables(&self, state: usize) -> Vec<i64> {
            vec![(state & 1) as i64, (state >> 1) as i64]
        }
        fn state_from_variables(&self, v: &[i64]) -> Option<usize> {
            (v.len() == 2 && v.iter().all(|&x| x == 0 || x == 1)).then(|| (v[0] + 2 * v[1]) as usize)
        }
        fn transition_parents(&self, _action: usize, variable: usize) -> Vec<usize> {
            vec![variable]
        }
        fn reward_parents(&self, action: usize) -> Vec<usize> {
            if action < 2 {
                vec![action]
            } else {
                Vec::new()
            }
        }
    }

    fn step(env: &TabularEnvironment, state: usize, action: usize) -> Transition {
        let o = env.mdp().outcomes(state, action)[0];
        Transition { state, action, reward: o.reward, next_state: o.next_state, terminal: o.terminal }
    }

    #[test]
    fn one_step_teaches_every_state_that_shares_the_parents() {
        let env = Switches::env();
        let mut model = FactoredModel::new(&Switches, 4, 3, 1).unwrap();
        let mut out = Vec::new();
        assert!(!model.predict(0, 0, &mut out), "nothing known yet");
        // Flip switch a from state 0 (a = 0, b = 0): learns a' under action 0 for a = 0, and b'
        // under action 0 for b = 0, and the reward of action 0 for a = 0.
        assert_eq!(model.learn(&step(&env, 0, 0)).unwrap(), ModelChange::Action(0));
        assert!(model.predict(0, 0, &mut out));
        assert_eq!((out.len(), out[0].next_state, out[0].reward), (1, 1, 1.0));
        // State 2 (a = 0, b = 1) needs b' for b = 1: not yet seen.
        assert!(!model.predict(2, 0, &mut out));
        // Action 2 from state 3 teaches a' for a = 1 and b' for b = 1 under action 2 (a no-op).
        let _ = model.learn(&step(&env, 3, 2)).unwrap();
        assert!(!model.predict(0, 2, &mut out), "a = 0 under action 2 is still unknown");
        let _ = model.learn(&step(&env, 0, 2)).unwrap();
        for s in 0..4 {
            assert!(model.predict(s, 2, &mut out), "every configuration of action 2 seen");
            assert_eq!(out[0].next_state, s);
        }
        assert_eq!(model.n_known(), 3 + 5);
    }

    #[test]
    fn known_entries_are_frozen_and_stochastic_ones_give_the_product_distribution() {
        let mut model = FactoredModel::new(&Switches, 4, 3, 2).unwrap();
        let t = |next_state, reward, terminal| Transition { state: 0, action: 2, reward, next_state, terminal };
        // Under action 2 from (0, 0): a' = 0 then 1, b' = 0 twice; rewards 0 and 1, one ending.
        assert_eq!(model.learn(&t(0, 0.0, false)).unwrap(), ModelChange::Unchanged);
        assert_eq!(model.learn(&t(1, 1.0, true)).unwrap(), ModelChange::Action(2));
        let _ = model.learn(&t(1, 5.0, true)).unwrap(); // frozen: ignored
        let mut out = Vec::new();
        assert!(model.predict(0, 2, &mut out));
        let mass: f64 = out.iter().map(|o| o.probability).sum();
        assert!((mass - 1.0).abs() < 1e-12);
        assert_eq!(out.len(), 4, "two next states, each ending or not");
        assert!(out.iter().all(|o| o.reward == 0.5 && (o.probability - 0.25).abs() < 1e-12));
    }

    #[test]
    fn the_agent_learns_the_switches_optimally() {
        let env = Switches::env();
        let params = FactoredRmaxParams::new(0.9, 1.0).check().unwrap();
        let mut agent = FactoredRmaxAgent::factored_rmax(&Switches, 4, 3, &params).unwrap();
        let mut rng = help_mdp::rng_from_seed(1);
        let mut s = 0;
        for _ in 0..40 {
            let a = agent.act(s, &mut rng);
            let t = env.step(s, a, &mut rng);
            agent.observe(&t);
            s = t.next_state;
        }
        // Optimal: flip whichever switch is off (reward 1); when both are on, flipping one off
        // costs nothing and earns 1 on the way back, so never stand still.
        let policy = agent.greedy_policy();
        assert!(policy.action(0) < 2);
        assert_eq!(policy.action(1), 1);
        assert_eq!(policy.action(2), 0);
        assert_ne!(policy.action(3), 2);
    }

    #[test]
    fn bad_parameters_and_views_are_refused() {
        assert!(FactoredRmaxParams::new(1.0, 20.0).check().is_err());
        assert!(FactoredRmaxParams::new(0.9, 0.0).check().is_err());
        assert!(FactoredRmaxParams::new(0.9, 20.0).m(0).check().is_err());
        assert!(FactoredModel::new(&Switches, 0, 3, 1).is_err());
        struct Coarse;
        impl FactoredView for Coarse {
            fn variable_names(&self) -> Vec<String> {
                vec!["x".into()]
            }
            fn variables(&self, _state: usize) -> Vec<i64> {
                vec![0]
            }
            fn state_from_variables(&self, _v: &[i64]) -> Option<usize> {
                Some(0)
            }
            fn transition_parents(&self, _a: usize, _i: usize) -> Vec<usize> {
                vec![3]
            }
            fn reward_parents(&self, _a: usize) -> Vec<usize> {
                Vec::new()
            }
        }
        let e = FactoredModel::new(&Coarse, 2, 1, 1).unwrap_err().to_string();
        assert!(e.contains("names two states"), "{e}");
        let e = FactoredModel::new(&Coarse, 1, 1, 1).unwrap_err().to_string();
        assert!(e.contains("parent"), "{e}");
    }
}
