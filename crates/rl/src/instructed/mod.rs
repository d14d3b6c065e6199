//! Q-learning and R-Max as learners of the instruction protocol (thesis chapter 4): they take a
//! human reward in place of the environment's (motivational), have their action overridden
//! (directive), and share values across states an instructor links (associative).
//!
//! [`InstructedQLearning`] (equations 4.1 to 4.3) and [`InstructedRMax`] (Algorithm 3, reusing
//! the [`crate::TabularModel`] and [`crate::OptimisticPlanner`]) implement
//! [`help_mdp::InstructedLearner`], so the loop `help_mdp::instruction::run` drives them; they
//! read only state indices, actions and a [`FeatureTable`] (the domain's feature view), never a
//! domain. The guidance both share lives here.
//!
//! # What each kind of instruction does
//! - **Motivational** (section 4.3.1). The reward of every step is the one the loop passes (the
//!   human's, or the default 0 when the instructor is the reward function). Each human judgement
//!   is also attached to the *feature configuration* of the state it judges and the action
//!   taken: the learner keeps, per (configuration, action), the mean judgement over the steps
//!   the instructor was asked about (silence counting as 0), once at least one reward was given
//!   there. A pair the learner has no experience of takes that mean as its expected immediate
//!   reward, so the judgement carries over to unseen states with the same features ("it will act
//!   as though they are the same state"): Q-learning starts such a pair at
//!   `q_init + mean`; R-Max values such an unknown pair at `mean + gamma * Rmax/(1-gamma)`
//!   (the human's reward now, optimism afterwards) instead of Rmax/(1-gamma).
//! - **Directive** (section 4.3.2). The learner learns from the transition of the action
//!   actually taken (Q-learning is off-policy; R-Max records the pair it visited). An override
//!   also tells it that the proposed action is wrong in that state, which the thesis notes an
//!   agent shown only good actions cannot learn ("it will think that all its actions are good");
//!   with `veto_overridden` (default on) the proposed action is *vetoed* there: it is no longer
//!   proposed nor chosen by the greedy policy, and R-Max plans with it worth `veto_value`. A veto
//!   is lifted when the instructor directs that very action in that state.
//! - **Associative** (section 4.3.3). Linked states share the cluster's action values: "this is
//!   achieved by replacing the Q-values of the agent's policy with Q-values of the instructor's
//!   policy", one row per cluster, refined by the agent's experience in every member ("a two way
//!   communication"). Q-learning keeps a Q-row per cluster, initialised from the first member's
//!   row, and every member's experience updates it (state aggregation). R-Max plans on the
//!   abstract MDP the clusters induce: each cluster is one planning state whose action models
//!   are the pooled outcomes of its members' transitions (known after `m` member visits, updated
//!   at `m`, `2m`, `4m`, ... visits), and transitions into a linked state lead to its cluster. So
//!   R-Max explores each action once per *cluster* instead of once per state, which is why it
//!   needs few interactions with the associative instructor. A state belongs to the cluster it
//!   was linked to *most often* (the latest on ties, so a perfect instructor's single link
//!   decides): a human-like instructor who misses a pause lets the state join the active cluster
//!   even when it does not fit, and one who errs names a wrong cluster; such a link, if it simply
//!   replaced the earlier ones, would undo everything the state had been taught until its next
//!   visit, and with one wrong state somewhere the greedy policy is never optimal on a
//!   continuing drive. Counting links lets the many right ones outvote the rare wrong one.
//!
//! # Human rewards as R-Max's reward model
//! Once a pair is known R-Max's model of its transitions is frozen (Algorithm 3), but its reward
//! under motivational instruction is the *mean human judgement of that pair* over every step the
//! instructor was asked about (silence counting as 0, as the thesis's default reward), kept up
//! to date after the pair is known (refreshed in the planner when it moves by more than
//! `prior_tolerance`). With `m = 1` the single reward a pair happened to get would otherwise be
//! its reward for good: one pause a human-like instructor missed (silence, 0) made a collision
//! look harmless for ever, one wrong praise made it look good, and R-Max then drove into it at
//! every visit while the instructor punished it in vain until the budget was spent. (The mean
//! is per state, not per feature configuration: a highway configuration is the agent's column
//! and whether it collides, so it mixes states where an action is right and wrong; the
//! configuration mean only stands in for pairs never tried, above.) A pair never given a human
//! reward keeps its recorded rewards (directive and associative instruction: the
//! environment's).

mod q_learning;
mod rmax;
#[cfg(test)]
mod tests;

pub use q_learning::InstructedQLearning;
pub use rmax::InstructedRMax;

use crate::RlError;
use help_mdp::{ClusterId, FeatureTable, InstructedStep};

/// How a learner uses instruction, shared by both learners. Defaults: no feature view (each
/// state is its own configuration, so no carry-over), `veto_overridden = true`,
/// `max_clusters = 16`, `prior_tolerance = 0.05`, `ask_gap = 0.1`.
#[derive(Debug, Clone, PartialEq)]
pub struct InstructionOptions {
    /// The domain's feature configurations (from its `FeatureView`), used to carry human
    /// rewards over to unseen states; `None` keeps them per state.
    pub features: Option<FeatureTable>,
    /// Whether a directive override vetoes the proposed action in that state.
    pub veto_overridden: bool,
    /// Cluster ids must be below this (use the loop's `max_clusters`).
    pub max_clusters: usize,
    /// R-Max re-applies a carried-over reward to the unknown pairs it concerns only when its mean
    /// moved by more than this since it was last applied (keeps re-planning cheap).
    pub prior_tolerance: f64,
    /// Q-learning is unsure of a state (and asks, when it has the initiative) where its best two
    /// action values are closer than this (>= 0).
    pub ask_gap: f64,
}

impl Default for InstructionOptions {
    fn default() -> Self {
        Self { features: None, veto_overridden: true, max_clusters: 16, prior_tolerance: 0.05, ask_gap: 0.1 }
    }
}

impl InstructionOptions {
    /// The defaults with a feature view.
    pub fn with_features(features: FeatureTable) -> Self {
        Self { features: Some(features), ..Self::default() }
    }
}

/// The guidance state both learners share: vetoes, clusters and the carried-over rewards.
#[derive(Debug, Clone)]
pub(crate) struct Guidance {
    pub n_actions: usize,
    pub options: InstructionOptions,
    /// `vetoed[s * n_actions + a]`.
    pub vetoed: Vec<bool>,
    pub n_vetoed: Vec<u8>,
    pub cluster_of: Vec<Option<u32>>,
    /// `link_votes[s * max_clusters + c]`: how often `s` was linked to `c`.
    link_votes: Vec<u32>,
    /// Per (configuration, action): the sum of human rewards, the steps asked about, and whether
    /// any reward was given.
    prior_sum: Vec<f64>,
    prior_asked: Vec<u32>,
    prior_given: Vec<bool>,
    /// Per configuration: whether a human input (a reward or an override) ever concerned a
    /// state of it.
    instructed: Vec<bool>,
}

impl Guidance {
    pub fn new(n_states: usize, n_actions: usize, options: InstructionOptions) -> Result<Self, RlError> {
        if options.max_clusters == 0 {
            return Err(RlError::BadParameter {
                name: "max_clusters",
                value: "0".into(),
                expected: "at least 1: use the instruction loop's max_clusters",
            });
        }
        if !(options.ask_gap.is_finite() && options.ask_gap >= 0.0) {
            return Err(RlError::BadParameter {
                name: "ask_gap",
                value: options.ask_gap.to_string(),
                expected: "a finite number >= 0, such as 0.1",
            });
        }
        if !(options.prior_tolerance.is_finite() && options.prior_tolerance >= 0.0) {
            return Err(RlError::BadParameter {
                name: "prior_tolerance",
                value: options.prior_tolerance.to_string(),
                expected: "a finite number >= 0, such as 0.05",
            });
        }
        let n_configurations = match &options.features {
            Some(table) if table.n_states() != n_states => {
                return Err(RlError::BadParameter {
                    name: "features",
                    value: format!("a table of {} states", table.n_states()),
                    expected: "a feature table of the environment's n_states: FeatureTable::from_view(&env, n_states)",
                })
            }
            Some(table) => table.n_configurations(),
            None => n_states,
        };
        let n_prior = n_configurations * n_actions;
        let max_clusters = options.max_clusters;
        Ok(Self {
            n_actions,
            options,
            vetoed: vec![false; n_states * n_actions],
            n_vetoed: vec![0; n_states],
            cluster_of: vec![None; n_states],
            link_votes: vec![0; n_states * max_clusters],
            prior_sum: vec![0.0; n_prior],
            prior_asked: vec![0; n_prior],
            prior_given: vec![false; n_prior],
            instructed: vec![false; n_configurations],
        })
    }

    pub fn configuration(&self, state: usize) -> usize {
        self.options.features.as_ref().map_or(state, |t| t.configuration(state))
    }

    pub fn prior_key(&self, state: usize, action: usize) -> usize {
        self.configuration(state) * self.n_actions + action
    }

    /// The carried-over mean human reward of (state's configuration, action), if any was given.
    pub fn prior(&self, state: usize, action: usize) -> Option<f64> {
        let key = self.prior_key(state, action);
        self.prior_given[key].then(|| self.prior_sum[key] / f64::from(self.prior_asked[key].max(1)))
    }

    /// Whether a human input ever concerned a state with `state`'s feature configuration.
    pub fn instructed_like(&self, state: usize) -> bool {
        self.instructed[self.configuration(state)]
    }

    /// Records a step's human judgement; returns the prior key when the mean changed.
    pub fn record_judgement(&mut self, step: &InstructedStep) -> Option<usize> {
        if step.human_reward.is_some() || step.overridden {
            let c = self.configuration(step.transition.state);
            self.instructed[c] = true;
        }
        if !step.instructor_asked && step.human_reward.is_none() {
            return None;
        }
        let key = self.prior_key(step.transition.state, step.transition.action);
        self.prior_asked[key] += 1;
        if let Some(r) = step.human_reward {
            self.prior_sum[key] += r;
            self.prior_given[key] = true;
        }
        self.prior_given[key].then_some(key)
    }

    /// Applies a step's directive information; returns the pairs whose veto changed.
    pub fn record_directive(&mut self, step: &InstructedStep) -> Vec<(usize, usize)> {
        let mut changed = Vec::new();
        let s = step.transition.state;
        if self.set_veto(s, step.transition.action, false) {
            changed.push((s, step.transition.action));
        }
        if step.overridden
            && self.options.veto_overridden
            && step.proposed_action < self.n_actions
            && self.set_veto(s, step.proposed_action, true)
        {
            changed.push((s, step.proposed_action));
        }
        changed
    }

    fn set_veto(&mut self, state: usize, action: usize, veto: bool) -> bool {
        let slot = &mut self.vetoed[state * self.n_actions + action];
        if *slot == veto {
            return false;
        }
        // Never veto every action of a state.
        if veto && usize::from(self.n_vetoed[state]) + 1 >= self.n_actions {
            return false;
        }
        *slot = veto;
        if veto {
            self.n_vetoed[state] += 1;
        } else {
            self.n_vetoed[state] -= 1;
        }
        true
    }

    /// Counts one link of `state` to `cluster` (checked) and returns whether the state's cluster
    /// changed: a state belongs to the cluster it was linked to most often, the latest on ties.
    pub fn vote_link(&mut self, state: usize, cluster: u32) -> bool {
        let k = self.options.max_clusters;
        let votes = &mut self.link_votes[state * k..(state + 1) * k];
        votes[cluster as usize] = votes[cluster as usize].saturating_add(1);
        match self.cluster_of[state] {
            Some(current) if current == cluster || votes[current as usize] > votes[cluster as usize] => false,
            _ => {
                self.cluster_of[state] = Some(cluster);
                true
            }
        }
    }

    pub fn is_vetoed(&self, state: usize, action: usize) -> bool {
        self.vetoed[state * self.n_actions + action]
    }

    /// Checks a cluster id.
    pub fn check_cluster(&self, cluster: ClusterId) -> Result<u32, RlError> {
        if cluster >= self.options.max_clusters {
            return Err(RlError::BadParameter {
                name: "cluster id",
                value: cluster.to_string(),
                expected: "an id below max_clusters: raise InstructionOptions::max_clusters to the loop's",
            });
        }
        Ok(cluster as u32)
    }

    /// The best allowed action of a state under `value` (lowest index on ties, as
    /// [`crate::argmax_lowest`]; vetoed actions are skipped).
    pub fn best_allowed(&self, state: usize, value: impl Fn(usize) -> f64) -> usize {
        let best = self.max_allowed(state, &value);
        (0..self.n_actions).find(|&a| !self.is_vetoed(state, a) && value(a) >= best - crate::TIE_TOLERANCE).unwrap_or(0)
    }

    /// The gap between the best two allowed values of a state (infinite with one allowed action).
    pub fn top_gap(&self, state: usize, value: impl Fn(usize) -> f64) -> f64 {
        let (mut best, mut second) = (f64::NEG_INFINITY, f64::NEG_INFINITY);
        for v in (0..self.n_actions).filter(|&a| !self.is_vetoed(state, a)).map(value) {
            if v > best {
                second = best;
                best = v;
            } else if v > second {
                second = v;
            }
        }
        best - second
    }

    /// The largest allowed value of a state.
    pub fn max_allowed(&self, state: usize, value: impl Fn(usize) -> f64) -> f64 {
        (0..self.n_actions).filter(|&a| !self.is_vetoed(state, a)).map(value).fold(f64::NEG_INFINITY, f64::max)
    }
}

/// An error unless the step's indices are in range and its reward is finite.
pub(crate) fn check_step(step: &InstructedStep, n_states: usize, n_actions: usize) -> Result<(), RlError> {
    let t = &step.transition;
    crate::model_agent::check_transition(t, n_states, n_actions)?;
    if step.proposed_action >= n_actions {
        return Err(RlError::ActionOutOfRange { action: step.proposed_action, n_actions });
    }
    if step.human_reward.is_some_and(|r| !r.is_finite()) {
        return Err(RlError::NonFiniteReward { state: t.state, action: t.action, reward: t.reward });
    }
    Ok(())
}
