//! Q-learning (thesis equations 4.1 to 4.3) that takes instruction: human rewards carried over by
//! feature configuration, vetoes from directive overrides, and one shared Q-row per associative
//! cluster (see the parent module for the semantics).

use super::{check_step, Guidance, InstructionOptions};
use crate::{RlError, ValidQLearningParams};
use help_mdp::{ClusterId, InstructedLearner, InstructedStep, Policy, Rng};
use rand::Rng as _;

/// Tabular Q-learning driven by the instruction loop.
///
/// ## The algorithm
/// Q-values are read through the guidance: in a state linked to cluster `c` the row is the
/// cluster's `Qc[c]`; elsewhere `Q[s]`, where a pair never updated is worth
/// `q_init + carried-over human reward` (0 if none). After each step `(s, a, r, s')` the pair's
/// entry (the cluster's if `s` is linked) moves towards `r + gamma * max_a' Q(s', a')`, the
/// maximum taken over the actions not vetoed in `s'` (eq. 4.1; eq. 4.3 when `r` is the human's).
/// The step size of an entry's `n`-th update is `alpha / n^omega` ([`crate::QLearningParams`]'s
/// schedule; a cluster's entry counts the updates of all its members). Acting is epsilon-greedy
/// over the actions not vetoed in `s`; the greedy policy (eq. 4.2) is the
/// best non-vetoed action, lowest index on ties. Epsilon decays by `epsilon_decay` per episode.
#[derive(Debug, Clone)]
pub struct InstructedQLearning {
    params: ValidQLearningParams,
    guidance: Guidance,
    q: Vec<f64>,
    touched: Vec<bool>,
    cluster_q: Vec<f64>,
    cluster_started: Vec<bool>,
    /// Updates of each own entry and each cluster entry (the learning-rate schedule's `n`).
    visits: Vec<u32>,
    cluster_visits: Vec<u32>,
    epsilon: f64,
    n_updates: usize,
}

impl InstructedQLearning {
    /// A learner with the given Q-learning hyperparameters (alpha, gamma, epsilon, decay, q_init)
    /// and instruction options.
    ///
    /// # Errors
    /// Bad options (see [`InstructionOptions`]), e.g. a feature table of the wrong size.
    pub fn new(params: ValidQLearningParams, options: InstructionOptions) -> Result<Self, RlError> {
        let (n_states, n_actions) = (params.n_states(), params.n_actions());
        let guidance = Guidance::new(n_states, n_actions, options)?;
        let n_clusters = guidance.options.max_clusters;
        Ok(Self {
            q: vec![params.q_init(); n_states * n_actions],
            touched: vec![false; n_states * n_actions],
            cluster_q: vec![params.q_init(); n_clusters * n_actions],
            cluster_started: vec![false; n_clusters],
            visits: vec![0; n_states * n_actions],
            cluster_visits: vec![0; n_clusters * n_actions],
            epsilon: params.epsilon(),
            n_updates: 0,
            params,
            guidance,
        })
    }

    /// The hyperparameters.
    pub fn params(&self) -> &ValidQLearningParams {
        &self.params
    }

    /// Q(state, action) as the learner sees it (cluster row, own entry, or carried-over prior).
    /// Panics if an index is out of range.
    pub fn q(&self, state: usize, action: usize) -> f64 {
        let n = self.params.n_actions();
        if let Some(c) = self.guidance.cluster_of[state] {
            return self.cluster_q[c as usize * n + action];
        }
        let pair = state * n + action;
        if self.touched[pair] {
            self.q[pair]
        } else {
            self.params.q_init() + self.guidance.prior(state, action).unwrap_or(0.0)
        }
    }

    /// Whether the instructor's override vetoed `action` in `state`.
    pub fn is_vetoed(&self, state: usize, action: usize) -> bool {
        self.guidance.is_vetoed(state, action)
    }

    /// The cluster `state` is linked to.
    pub fn cluster_of(&self, state: usize) -> Option<ClusterId> {
        self.guidance.cluster_of[state].map(|c| c as usize)
    }

    /// A cluster's Q-row.
    ///
    /// # Errors
    /// A cluster id that was never named (no state was ever linked to it).
    pub fn cluster_q_row(&self, cluster: ClusterId) -> Result<&[f64], RlError> {
        let c = self.guidance.check_cluster(cluster)? as usize;
        if !self.cluster_started[c] {
            return Err(RlError::BadParameter {
                name: "cluster id",
                value: cluster.to_string(),
                expected: "a cluster the instructor has named",
            });
        }
        let n = self.params.n_actions();
        Ok(&self.cluster_q[c * n..(c + 1) * n])
    }

    /// The carried-over human reward of (state's feature configuration, action), if any.
    pub fn carried_reward(&self, state: usize, action: usize) -> Option<f64> {
        self.guidance.prior(state, action)
    }

    /// The current exploration rate.
    pub fn epsilon(&self) -> f64 {
        self.epsilon
    }

    /// Updates applied.
    pub fn n_updates(&self) -> usize {
        self.n_updates
    }

    /// The greedy action (best non-vetoed, lowest index on ties). Panics if out of range.
    pub fn greedy_action(&self, state: usize) -> usize {
        self.guidance.best_allowed(state, |a| self.q(state, a))
    }

    /// Learns from one step; the fallible form of [`InstructedLearner::learn`].
    ///
    /// # Errors
    /// An index out of range or a non-finite reward; the learner is then unchanged.
    pub fn try_learn(&mut self, step: &InstructedStep) -> Result<(), RlError> {
        let n = self.params.n_actions();
        check_step(step, self.params.n_states(), n)?;
        self.guidance.record_directive(step);
        self.guidance.record_judgement(step);
        let t = step.transition;
        let bootstrap = if t.terminal {
            0.0
        } else {
            self.params.gamma().get() * self.guidance.max_allowed(t.next_state, |a| self.q(t.next_state, a))
        };
        let target = t.reward + bootstrap;
        let (slot, visits) = match self.guidance.cluster_of[t.state] {
            Some(c) => {
                let entry = c as usize * n + t.action;
                (&mut self.cluster_q[entry], &mut self.cluster_visits[entry])
            }
            None => {
                let pair = t.state * n + t.action;
                if !self.touched[pair] {
                    self.q[pair] = self.params.q_init() + self.guidance.prior(t.state, t.action).unwrap_or(0.0);
                    self.touched[pair] = true;
                }
                (&mut self.q[pair], &mut self.visits[pair])
            }
        };
        *visits = visits.saturating_add(1);
        *slot += self.params.rate(*visits) * (target - *slot);
        self.n_updates += 1;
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
        if !self.cluster_started[c as usize] {
            let n = self.params.n_actions();
            for a in 0..n {
                self.cluster_q[c as usize * n + a] = self.q(state, a);
            }
            self.cluster_started[c as usize] = true;
        }
        self.guidance.vote_link(state, c);
        Ok(())
    }
}

impl InstructedLearner for InstructedQLearning {
    fn propose(&mut self, state: usize, rng: &mut Rng) -> usize {
        if self.epsilon > 0.0 && rng.gen::<f64>() < self.epsilon {
            let allowed: Vec<usize> =
                (0..self.params.n_actions()).filter(|&a| !self.guidance.is_vetoed(state, a)).collect();
            return allowed[rng.gen_range(0..allowed.len())];
        }
        self.greedy_action(state)
    }

    /// # Panics
    /// On input the loop never passes (an index out of range, a non-finite reward); use
    /// [`InstructedQLearning::try_learn`] for untrusted input.
    fn learn(&mut self, step: &InstructedStep) {
        if let Err(error) = self.try_learn(step) {
            panic!("instructed Q-learning cannot learn from {step:?}: {error}");
        }
    }

    /// # Panics
    /// On input the loop never passes; use [`InstructedQLearning::try_link`] for untrusted input.
    fn link(&mut self, state: usize, cluster: ClusterId, _named: bool) {
        if let Err(error) = self.try_link(state, cluster) {
            panic!("instructed Q-learning cannot link state {state} to cluster {cluster}: {error}");
        }
    }

    fn end_episode(&mut self) {
        self.epsilon *= self.params.epsilon_decay();
    }

    /// Unsure of a pair it never learned from (its value is only `q_init` or a reward carried
    /// over by feature configuration: on the highway a configuration ignores the cars, so a
    /// carried-over value alone would make it confidently wrong), in a state whose feature
    /// configuration no human input ever concerned (a state unlike any instructed one), or in a
    /// state whose best two action values are closer than `ask_gap`.
    fn unsure(&self, state: usize, action: usize) -> bool {
        let n = self.params.n_actions();
        let untried = self.guidance.cluster_of[state].is_none() && !self.touched[state * n + action];
        untried
            || !self.guidance.instructed_like(state)
            || self.guidance.top_gap(state, |a| self.q(state, a)) < self.guidance.options.ask_gap
    }

    fn greedy_policy(&self) -> Policy {
        Policy::new((0..self.params.n_states()).map(|s| self.greedy_action(s)).collect())
    }
}
