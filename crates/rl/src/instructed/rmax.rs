//! R-Max (thesis Algorithm 3) that takes instruction: human rewards in its model and carried
//! over to unknown pairs by feature configuration, vetoes from directive overrides planned as
//! worthless, and planning on the abstract MDP of the associative instructor's clusters (see the
//! parent module for the semantics).

use super::{check_step, Guidance, InstructionOptions};
use crate::{OptimisticPlanner, Recorded, RlError, TabularModel, ValidRMaxParams};
use help_mdp::{ClusterId, InstructedLearner, InstructedStep, Outcome, Policy, Rng};

/// What the planner currently holds for a pair.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Applied {
    Unknown,
    Prior(f64),
    Veto,
    Known,
}

/// Pooled outcomes of a cluster's members for one action: `(raw next state, terminal, count,
/// reward sum)`.
#[derive(Debug, Clone, Default)]
struct Pool {
    visits: usize,
    synced_at: usize,
    outcomes: Vec<(usize, bool, usize, f64)>,
}

/// R-Max driven by the instruction loop.
///
/// ## The algorithm
/// The planner ([`OptimisticPlanner`]) has one planning state per environment state, one per
/// cluster and a fictitious state `S_o` worth Rmax/(1-gamma) (Algorithm 3's extra state). A
/// pair of an environment state is, in this order of precedence: vetoed (worth `veto_value`,
/// no future), known (its empirical model from the [`TabularModel`], after `m` visits), carried
/// over (unknown, but its feature configuration has a mean human reward `h`: reward `h`, then
/// `S_o`), or unknown (Rmax/(1-gamma)). A cluster's pair pools the outcomes of its members'
/// transitions under that action, known from `m` pooled visits and refreshed at `2m`, `4m`, ...
/// Every known model's successors are mapped to planning states: a linked state to its cluster.
/// The agent takes the greedy non-vetoed action of its planning state (its cluster's if linked);
/// exploration comes from optimism alone, so acting uses no randomness.
#[derive(Debug, Clone)]
pub struct InstructedRMax {
    params: ValidRMaxParams,
    guidance: Guidance,
    model: TabularModel,
    planner: OptimisticPlanner,
    veto_value: f64,
    fictitious: usize,
    applied: Vec<Applied>,
    pools: Vec<Pool>,
    /// `users[s]`: planning pairs (`node * n_actions + a`) whose model has raw successor `s`.
    users: Vec<Vec<u32>>,
    /// States by feature configuration, to re-apply carried-over rewards.
    states_of_configuration: Vec<Vec<u32>>,
    applied_prior: Vec<f64>,
    /// Per environment pair: the sum of human rewards, the steps asked about, and whether any
    /// reward was given (a known pair's reward once one was).
    human_sum: Vec<f64>,
    human_asked: Vec<u32>,
    human_given: Vec<bool>,
    /// The mean judgement last put into the planner for a known pair (NaN: none).
    applied_human: Vec<f64>,
    n_replans: usize,
}

impl InstructedRMax {
    /// A learner with the given R-Max hyperparameters (gamma < 1, Rmax, m, tolerance) and
    /// instruction options. `veto_value` is what a vetoed pair is worth to the planner; use a
    /// lower bound on any value, Rmin/(1-gamma) (e.g. -11/(1-0.95) = -220 on the highway).
    ///
    /// # Errors
    /// Bad options, or a `veto_value` that is not finite or not below Rmax/(1-gamma).
    pub fn new(params: ValidRMaxParams, options: InstructionOptions, veto_value: f64) -> Result<Self, RlError> {
        let (n_states, n_actions) = (params.n_states(), params.n_actions());
        let optimistic = params.optimistic_value();
        if !(veto_value.is_finite() && veto_value < optimistic) {
            return Err(RlError::BadParameter {
                name: "veto_value",
                value: veto_value.to_string(),
                expected: "a finite lower bound on any value, Rmin/(1-gamma), below Rmax/(1-gamma)",
            });
        }
        let guidance = Guidance::new(n_states, n_actions, options)?;
        let n_clusters = guidance.options.max_clusters;
        let n_nodes = n_states + n_clusters + 1;
        let planner = OptimisticPlanner::new(n_nodes, n_actions, params.gamma(), optimistic, params.tolerance())?;
        let model = TabularModel::new(n_states, n_actions, params.m())?;
        let n_configurations = guidance.options.features.as_ref().map_or(n_states, |t| t.n_configurations());
        let mut states_of_configuration = vec![Vec::new(); n_configurations];
        for s in 0..n_states {
            states_of_configuration[guidance.configuration(s)].push(s as u32);
        }
        Ok(Self {
            veto_value,
            fictitious: n_states + n_clusters,
            applied: vec![Applied::Unknown; n_nodes * n_actions],
            pools: vec![Pool::default(); n_clusters * n_actions],
            users: vec![Vec::new(); n_states],
            states_of_configuration,
            applied_prior: vec![f64::NAN; n_configurations * n_actions],
            human_sum: vec![0.0; n_states * n_actions],
            human_asked: vec![0; n_states * n_actions],
            human_given: vec![false; n_states * n_actions],
            applied_human: vec![f64::NAN; n_states * n_actions],
            n_replans: 0,
            params,
            guidance,
            model,
            planner,
        })
    }

    /// The hyperparameters.
    pub fn params(&self) -> &ValidRMaxParams {
        &self.params
    }

    /// The learned model of the environment's own pairs.
    pub fn model(&self) -> &TabularModel {
        &self.model
    }

    /// The planner (planning states: the environment's, then one per cluster, then `S_o`).
    pub fn planner(&self) -> &OptimisticPlanner {
        &self.planner
    }

    /// How many times a pair's model changed in the planner (the changes of one step or link are
    /// replanned together, incrementally).
    pub fn n_replans(&self) -> usize {
        self.n_replans
    }

    /// The planning state of `state`: its cluster's if linked. Panics if out of range.
    fn node(&self, state: usize) -> usize {
        match self.guidance.cluster_of[state] {
            Some(c) => self.params.n_states() + c as usize,
            None => state,
        }
    }

    /// Q(state, action) as the agent plans it (its cluster's row if linked).
    pub fn q(&self, state: usize, action: usize) -> f64 {
        self.planner.q(self.node(state), action)
    }

    /// Whether the instructor's override vetoed `action` in `state`.
    pub fn is_vetoed(&self, state: usize, action: usize) -> bool {
        self.guidance.is_vetoed(state, action)
    }

    /// The cluster `state` is linked to.
    pub fn cluster_of(&self, state: usize) -> Option<ClusterId> {
        self.guidance.cluster_of[state].map(|c| c as usize)
    }

    /// The pooled visits of a cluster's members per action.
    ///
    /// # Errors
    /// A cluster id that was never named (no state is linked to it) or `>= max_clusters`.
    pub fn cluster_visits(&self, cluster: ClusterId) -> Result<Vec<usize>, RlError> {
        let c = self.guidance.check_cluster(cluster)?;
        if !self.guidance.cluster_of.contains(&Some(c)) {
            return Err(RlError::BadParameter {
                name: "cluster id",
                value: cluster.to_string(),
                expected: "a cluster the instructor has named",
            });
        }
        let n = self.params.n_actions();
        Ok((0..n).map(|a| self.pools[c as usize * n + a].visits).collect())
    }

    /// The carried-over human reward of (state's feature configuration, action), if any.
    pub fn carried_reward(&self, state: usize, action: usize) -> Option<f64> {
        self.guidance.prior(state, action)
    }

    /// The greedy non-vetoed action of `state`'s planning state, lowest index on ties.
    pub fn greedy_action(&self, state: usize) -> usize {
        let node = self.node(state);
        self.guidance.best_allowed(state, |a| self.planner.q(node, a))
    }

    fn map_outcomes(&self, raw: impl Iterator<Item = Outcome>) -> Vec<Outcome> {
        raw.map(|o| Outcome { next_state: self.node(o.next_state), ..o }).collect()
    }

    fn register_users(&mut self, key: usize, successors: impl Iterator<Item = usize>) {
        for s in successors {
            let list = &mut self.users[s];
            if !list.contains(&(key as u32)) {
                list.push(key as u32);
            }
        }
    }

    /// Puts into the planner what an environment pair should be worth now.
    fn sync_state_pair(&mut self, state: usize, action: usize, force: bool) -> Result<(), RlError> {
        let n = self.params.n_actions();
        let key = state * n + action;
        let desired = if self.guidance.is_vetoed(state, action) {
            Applied::Veto
        } else if self.model.is_known(state, action) {
            Applied::Known
        } else if let Some(p) = self.guidance.prior(state, action) {
            Applied::Prior(p)
        } else {
            Applied::Unknown
        };
        if desired == self.applied[key] && !force {
            return Ok(());
        }
        match desired {
            Applied::Unknown => {
                self.planner.set_unknown_deferred(state, action)?;
            }
            Applied::Veto => {
                let o = Outcome { probability: 1.0, next_state: state, reward: self.veto_value, terminal: true };
                self.planner.set_known_deferred(state, action, &[o])?;
            }
            Applied::Prior(p) => {
                let o = Outcome { probability: 1.0, next_state: self.fictitious, reward: p, terminal: false };
                self.planner.set_known_deferred(state, action, &[o])?;
            }
            Applied::Known => {
                let raw = self.model.empirical_outcomes(state, action);
                let successors: Vec<usize> = raw.iter().map(|o| o.next_state).collect();
                let mut mapped = self.map_outcomes(raw.into_iter());
                // The human's mean judgement of the pair is its reward (parent module doc).
                if let Some(h) = self.human_mean(key) {
                    for o in &mut mapped {
                        o.reward = h;
                    }
                    self.applied_human[key] = h;
                }
                self.planner.set_known_deferred(state, action, &mapped)?;
                self.register_users(key, successors.into_iter());
            }
        }
        self.applied[key] = desired;
        self.n_replans += 1;
        Ok(())
    }

    /// Puts a cluster pair's pooled model into the planner.
    fn sync_cluster_pair(&mut self, cluster: usize, action: usize) -> Result<(), RlError> {
        let n = self.params.n_actions();
        let pool = &self.pools[cluster * n + action];
        if pool.visits == 0 {
            return Ok(());
        }
        let total = pool.visits as f64;
        let raw: Vec<Outcome> = pool
            .outcomes
            .iter()
            .map(|&(next_state, terminal, count, reward_sum)| Outcome {
                probability: count as f64 / total,
                next_state,
                reward: reward_sum / count as f64,
                terminal,
            })
            .collect();
        let successors: Vec<usize> = raw.iter().map(|o| o.next_state).collect();
        let node = self.params.n_states() + cluster;
        let mapped = self.map_outcomes(raw.into_iter());
        self.planner.set_known_deferred(node, action, &mapped)?;
        self.register_users(node * n + action, successors.into_iter());
        self.applied[node * n + action] = Applied::Known;
        self.pools[cluster * n + action].synced_at = self.pools[cluster * n + action].visits;
        self.n_replans += 1;
        Ok(())
    }

    /// The mean human judgement of an environment pair (silence counting as 0), once a human
    /// reward was given for it.
    fn human_mean(&self, key: usize) -> Option<f64> {
        self.human_given[key].then(|| self.human_sum[key] / f64::from(self.human_asked[key].max(1)))
    }

    /// The mean human judgement of `(state, action)`, once a human reward was given for it: the
    /// reward the planner uses for the pair once it is known.
    pub fn human_reward(&self, state: usize, action: usize) -> Option<f64> {
        self.human_mean(state * self.params.n_actions() + action)
    }

    /// Records a step's human judgement of its own pair and refreshes a known pair whose mean
    /// moved by more than the prior tolerance.
    fn record_human(&mut self, step: &InstructedStep) -> Result<(), RlError> {
        if !step.instructor_asked && step.human_reward.is_none() {
            return Ok(());
        }
        let t = &step.transition;
        let key = t.state * self.params.n_actions() + t.action;
        self.human_asked[key] = self.human_asked[key].saturating_add(1);
        if let Some(r) = step.human_reward {
            self.human_sum[key] += r;
            self.human_given[key] = true;
        }
        if self.applied[key] == Applied::Known {
            if let Some(h) = self.human_mean(key) {
                let last = self.applied_human[key];
                if last.is_nan() || (h - last).abs() > self.guidance.options.prior_tolerance {
                    self.sync_state_pair(t.state, t.action, true)?;
                }
            }
        }
        Ok(())
    }

    /// Re-applies a carried-over reward to the unknown pairs of its configuration and action.
    fn sync_prior(&mut self, prior_key: usize) -> Result<(), RlError> {
        let n = self.params.n_actions();
        let (configuration, action) = (prior_key / n, prior_key % n);
        let Some(state) = self.states_of_configuration[configuration].first().map(|&s| s as usize) else {
            return Ok(());
        };
        let Some(p) = self.guidance.prior(state, action) else { return Ok(()) };
        let last = self.applied_prior[prior_key];
        if !last.is_nan() && (p - last).abs() <= self.guidance.options.prior_tolerance {
            return Ok(());
        }
        self.applied_prior[prior_key] = p;
        for i in 0..self.states_of_configuration[configuration].len() {
            let s = self.states_of_configuration[configuration][i] as usize;
            if matches!(self.applied[s * n + action], Applied::Unknown | Applied::Prior(_)) {
                self.sync_state_pair(s, action, false)?;
            }
        }
        Ok(())
    }

    /// Learns from one step; the fallible form of [`InstructedLearner::learn`].
    ///
    /// # Errors
    /// An index out of range or a non-finite reward; the learner is then unchanged.
    pub fn try_learn(&mut self, step: &InstructedStep) -> Result<(), RlError> {
        let n = self.params.n_actions();
        check_step(step, self.params.n_states(), n)?;
        let t = step.transition;
        let recorded = self.model.record(&t)?;
        for (s, a) in self.guidance.record_directive(step) {
            self.sync_state_pair(s, a, false)?;
        }
        if let Some(key) = self.guidance.record_judgement(step) {
            self.sync_prior(key)?;
        }
        if recorded == Recorded::BecameKnown {
            self.sync_state_pair(t.state, t.action, false)?;
        }
        self.record_human(step)?;
        if let Some(c) = self.guidance.cluster_of[t.state] {
            let c = c as usize;
            let pool = &mut self.pools[c * n + t.action];
            pool.visits += 1;
            match pool.outcomes.iter_mut().find(|o| o.0 == t.next_state && o.1 == t.terminal) {
                Some(o) => {
                    o.2 += 1;
                    o.3 += t.reward;
                }
                None => pool.outcomes.push((t.next_state, t.terminal, 1, t.reward)),
            }
            let m = self.params.m();
            if pool.visits >= m && (pool.synced_at == 0 || pool.visits >= 2 * pool.synced_at) {
                self.sync_cluster_pair(c, t.action)?;
            }
        }
        self.planner.replan();
        Ok(())
    }

    /// Links a state to a cluster; the fallible form of [`InstructedLearner::link`].
    ///
    /// # Errors
    /// A state out of range or a cluster id `>= max_clusters`.
    pub fn try_link(&mut self, state: usize, cluster: ClusterId) -> Result<(), RlError> {
        if state >= self.params.n_states() {
            return Err(RlError::StateOutOfRange { state, n_states: self.params.n_states() });
        }
        let c = self.guidance.check_cluster(cluster)?;
        if !self.guidance.vote_link(state, c) {
            return Ok(());
        }
        // Every known model that leads into `state` now leads into the cluster.
        let n = self.params.n_actions();
        let users = std::mem::take(&mut self.users[state]);
        for &key in &users {
            let (node, action) = (key as usize / n, key as usize % n);
            if node < self.params.n_states() {
                if self.applied[key as usize] == Applied::Known {
                    self.sync_state_pair(node, action, true)?;
                }
            } else {
                self.sync_cluster_pair(node - self.params.n_states(), action)?;
            }
        }
        for key in users {
            if !self.users[state].contains(&key) {
                self.users[state].push(key);
            }
        }
        self.planner.replan();
        Ok(())
    }
}

impl InstructedLearner for InstructedRMax {
    fn propose(&mut self, state: usize, _rng: &mut Rng) -> usize {
        self.greedy_action(state)
    }

    /// # Panics
    /// On input the loop never passes (an index out of range, a non-finite reward); use
    /// [`InstructedRMax::try_learn`] for untrusted input.
    fn learn(&mut self, step: &InstructedStep) {
        if let Err(error) = self.try_learn(step) {
            panic!("instructed R-Max cannot learn from {step:?}: {error}");
        }
    }

    /// # Panics
    /// On input the loop never passes; use [`InstructedRMax::try_link`] for untrusted input.
    fn link(&mut self, state: usize, cluster: ClusterId, _named: bool) {
        if let Err(error) = self.try_link(state, cluster) {
            panic!("instructed R-Max cannot link state {state} to cluster {cluster}: {error}");
        }
    }

    /// Unsure of a pair it does not know yet (and has not been told to avoid).
    fn unsure(&self, state: usize, action: usize) -> bool {
        !self.model.is_known(state, action) && !self.guidance.is_vetoed(state, action)
    }

    fn greedy_policy(&self) -> Policy {
        Policy::new((0..self.params.n_states()).map(|s| self.greedy_action(s)).collect())
    }
}
