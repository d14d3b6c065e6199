//! Tabular Q-learning (Watkins 1989; Watkins and Dayan 1992), thesis section 4.2.2.1, as an
//! [`Agent`] with epsilon-greedy exploration.
//!
//! The learner is model-free: it keeps only the Q-table. Its update is public
//! ([`QLearning::update`]) so the instruction case study (thesis chapter 4) can feed it a
//! human reward in place of the environment's (eq. 4.3) or the transition of an action the
//! instructor chose; Q-learning is off-policy, so an overridden action is learned from like any
//! other. Its neighbour `rmax` is the model-based learner of the same chapter.

use crate::greedy::{argmax_lowest, check_closed, check_sizes};
use crate::RlError;
use help_mdp::{Agent, Discount, Policy, Rng, Transition};
use rand::Rng as _;

/// Checked hyperparameters of [`QLearning`]; made by [`QLearningParams::check`].
#[derive(Debug, Clone, PartialEq)]
pub struct ValidQLearningParams {
    n_states: usize,
    n_actions: usize,
    gamma: f64,
    alpha: f64,
    alpha_power: f64,
    epsilon: f64,
    epsilon_decay: f64,
    q_init: f64,
}

impl ValidQLearningParams {
    /// Number of states.
    pub fn n_states(&self) -> usize {
        self.n_states
    }
    /// Number of actions.
    pub fn n_actions(&self) -> usize {
        self.n_actions
    }
    /// The discount gamma, in [0, 1].
    pub fn gamma(&self) -> Discount {
        Discount::new(self.gamma).expect("checked by QLearningParams::check")
    }
    /// The learning rate alpha, in (0, 1]: the rate of a pair's first update.
    pub fn alpha(&self) -> f64 {
        self.alpha
    }
    /// The learning-rate schedule's power omega, in [0, 1]: the `n`-th update of a pair uses
    /// `alpha / n^omega` (0: a constant rate; see [`QLearningParams::alpha_power`]).
    pub fn alpha_power(&self) -> f64 {
        self.alpha_power
    }
    /// The learning rate of a pair's `n`-th update (`n >= 1`): `alpha / n^omega`.
    pub fn rate(&self, n: u32) -> f64 {
        if self.alpha_power == 0.0 || n <= 1 {
            self.alpha
        } else {
            self.alpha / f64::from(n).powf(self.alpha_power)
        }
    }
    /// The initial exploration rate epsilon, in [0, 1].
    pub fn epsilon(&self) -> f64 {
        self.epsilon
    }
    /// The factor epsilon is multiplied by at the end of every episode, in (0, 1].
    pub fn epsilon_decay(&self) -> f64 {
        self.epsilon_decay
    }
    /// The initial value of every Q(s, a).
    pub fn q_init(&self) -> f64 {
        self.q_init
    }
}

/// Hyperparameters of [`QLearning`], unchecked until [`QLearningParams::check`].
///
/// Required: the sizes and the discount. Defaults: `alpha = 0.1`, `alpha_power = 0` (a constant
/// rate), `epsilon = 0.1`, `epsilon_decay = 1.0` (no decay), `q_init = 0.0`.
///
/// ## A learning-rate schedule for stochastic domains
/// With a constant rate the Q-table keeps moving with every sample of a stochastic outcome (on
/// the highway, the lane a car re-enters in), by about `alpha` times the spread of the targets,
/// so action values closer than that keep swapping and the greedy policy never settles. Watkins
/// and Dayan's convergence needs rates whose sum diverges and whose squares sum; the polynomial
/// schedule `alpha / n^omega` of a pair's `n`-th update satisfies both for omega in (1/2, 1]
/// (Even-Dar and Mansour 2003 find omega near 0.8 fastest: omega = 1, the sample mean, forgets
/// the optimistic start too slowly when the targets themselves are still moving).
///
/// ## Choosing an optimistic `q_init`
/// An optimistic start needs `q_init >= Q*(s, a)` everywhere. The generic bound is
/// [`crate::optimistic_value`]`(rmax, gamma)` = Rmax/(1-gamma), but Q-learning pays for its
/// slack: a model-free backup only removes a factor gamma of the excess optimism per visit, so
/// every pair needs about `ln(excess / epsilon) / ln(1/gamma)` rounds of backups before its value
/// is right, and each doubling of `q_init` costs `ln 2 / ln(1/gamma)` more rounds (about 13.5
/// at gamma = 0.95). When the only positive reward ends the episode and all others are <= 0 (as
/// in Taxi: +20 on the terminal dropoff, -1 or -10 otherwise), Rmax itself bounds every return,
/// so `q_init = Rmax` is still optimistic and far tighter. In 5x5 Taxi (gamma 0.95, alpha 1,
/// epsilon 0) `q_init = 400` needs 154,046 steps and `q_init = 20` needs 51,819
/// (`experiments/taxi-autonomous.toml`). This is not R-Max's case: R-Max's unknown pair stands for
/// a fictitious state that pays Rmax forever, so its value must be Rmax/(1-gamma).
#[derive(Debug, Clone, PartialEq)]
pub struct QLearningParams(ValidQLearningParams);

impl QLearningParams {
    /// The default learning rate.
    pub const DEFAULT_ALPHA: f64 = 0.1;
    /// The default exploration rate.
    pub const DEFAULT_EPSILON: f64 = 0.1;
    /// The default initial Q-value.
    pub const DEFAULT_Q_INIT: f64 = 0.0;

    /// Parameters for `n_states` x `n_actions` with discount `gamma`, the rest at their defaults.
    pub fn new(n_states: usize, n_actions: usize, gamma: f64) -> Self {
        Self(ValidQLearningParams {
            n_states,
            n_actions,
            gamma,
            alpha: Self::DEFAULT_ALPHA,
            alpha_power: 0.0,
            epsilon: Self::DEFAULT_EPSILON,
            epsilon_decay: 1.0,
            q_init: Self::DEFAULT_Q_INIT,
        })
    }

    /// Sets the learning rate alpha (in (0, 1]; default 0.1).
    pub fn alpha(mut self, alpha: f64) -> Self {
        self.0.alpha = alpha;
        self
    }

    /// Sets the learning-rate schedule's power omega (in [0, 1]; default 0, a constant rate): the
    /// `n`-th update of a pair uses `alpha / n^omega`.
    pub fn alpha_power(mut self, alpha_power: f64) -> Self {
        self.0.alpha_power = alpha_power;
        self
    }

    /// Sets the exploration rate epsilon: the probability of a uniformly random action
    /// (in [0, 1]; default 0.1).
    pub fn epsilon(mut self, epsilon: f64) -> Self {
        self.0.epsilon = epsilon;
        self
    }

    /// Sets the per-episode multiplicative decay of epsilon (in (0, 1]; default 1.0 = none).
    pub fn epsilon_decay(mut self, epsilon_decay: f64) -> Self {
        self.0.epsilon_decay = epsilon_decay;
        self
    }

    /// Sets the initial Q-value of every pair (finite; default 0.0).
    pub fn q_init(mut self, q_init: f64) -> Self {
        self.0.q_init = q_init;
        self
    }

    /// Checks every rule once: sizes >= 1, alpha in (0, 1], alpha_power in [0, 1], gamma in
    /// [0, 1], epsilon in [0, 1],
    /// epsilon_decay in (0, 1], q_init finite.
    pub fn check(&self) -> Result<ValidQLearningParams, RlError> {
        let p = &self.0;
        check_sizes(p.n_states, p.n_actions)?;
        if !(p.alpha > 0.0 && p.alpha <= 1.0) {
            return Err(RlError::BadParameter {
                name: "alpha",
                value: p.alpha.to_string(),
                expected: "a learning rate in (0, 1], such as 0.1",
            });
        }
        check_closed("gamma", p.gamma, 0.0, 1.0, "a discount in [0, 1], such as 0.95")?;
        check_closed(
            "alpha_power",
            p.alpha_power,
            0.0,
            1.0,
            "a schedule power in [0, 1]: 0 for a constant rate, 0.5 to 1 for a decaying one, such as 0.8",
        )?;
        check_closed("epsilon", p.epsilon, 0.0, 1.0, "an exploration probability in [0, 1], such as 0.1")?;
        if !(p.epsilon_decay > 0.0 && p.epsilon_decay <= 1.0) {
            return Err(RlError::BadParameter {
                name: "epsilon_decay",
                value: p.epsilon_decay.to_string(),
                expected: "a factor in (0, 1]; use 1 for no decay",
            });
        }
        if !p.q_init.is_finite() {
            return Err(RlError::BadParameter {
                name: "q_init",
                value: p.q_init.to_string(),
                expected: "a finite number: 0, or Rmax/(1-gamma) for an optimistic start",
            });
        }
        Ok(p.clone())
    }
}

/// Tabular Q-learning with epsilon-greedy exploration.
///
/// ## The algorithm
/// After each transition `(s, a, r, s', terminal)` (thesis eq. 4.1; eq. 4.3 when `r` is a
/// human's reward):
///
/// `Q(s, a) += alpha_n * (r + gamma * max_a' Q(s', a') - Q(s, a))`,
///
/// with `alpha_n = alpha / n^omega` at the pair's `n`-th update (a constant `alpha` by default;
/// see [`QLearningParams`]),
/// with the bootstrap term `gamma * max_a' Q(s', a')` replaced by 0 when the transition ended the
/// episode. The greedy policy is `argmax_a Q(s, a)` (eq. 4.2), the lowest action index winning
/// ties. `act` explores: with probability epsilon it takes a uniformly random action, otherwise
/// the greedy one; epsilon is multiplied by `epsilon_decay` at the end of every episode.
///
/// Watkins and Dayan (1992) prove convergence to Q* when every pair is tried infinitely often
/// with suitably decaying learning rates; with a constant alpha on a deterministic MDP the
/// table still converges to Q*. Diuk (2008) reports 106,859 steps to an optimal policy in Taxi
/// for Q-learning and 29,350 with an optimistic start; see [`QLearningParams`] for why the
/// optimistic value should be the tightest bound on Q* the task allows.
#[derive(Debug, Clone)]
pub struct QLearning {
    params: ValidQLearningParams,
    q: Vec<f64>,
    /// `argmax_lowest` of each state's Q-row, updated with the row (a greedy policy is asked for
    /// after every episode; recomputing it costs a pass over the whole table).
    greedy: Vec<usize>,
    /// Updates applied to each pair (the learning-rate schedule's `n`).
    visits: Vec<u32>,
    epsilon: f64,
    n_updates: usize,
}

impl QLearning {
    /// A learner with every Q(s, a) at `q_init`.
    pub fn new(params: ValidQLearningParams) -> Self {
        let q = vec![params.q_init; params.n_states * params.n_actions];
        let greedy = q.chunks(params.n_actions).map(argmax_lowest).collect();
        let epsilon = params.epsilon;
        let visits = vec![0; q.len()];
        Self { params, q, greedy, visits, epsilon, n_updates: 0 }
    }

    /// The hyperparameters it was built with.
    pub fn params(&self) -> &ValidQLearningParams {
        &self.params
    }

    /// The Q-table, laid out `state * n_actions + action`.
    pub fn q_table(&self) -> &[f64] {
        &self.q
    }

    /// The Q-values of one state's actions. Panics if `state` is out of range.
    pub fn q_row(&self, state: usize) -> &[f64] {
        let n = self.params.n_actions;
        &self.q[state * n..(state + 1) * n]
    }

    /// Q(state, action). Panics if an index is out of range.
    pub fn q(&self, state: usize, action: usize) -> f64 {
        self.q_row(state)[action]
    }

    /// The current exploration rate (after any decay).
    pub fn epsilon(&self) -> f64 {
        self.epsilon
    }

    /// How many updates have been applied.
    pub fn n_updates(&self) -> usize {
        self.n_updates
    }

    /// The greedy action in `state` (lowest index on ties). Panics if `state` is out of range.
    pub fn greedy_action(&self, state: usize) -> usize {
        self.greedy[state]
    }

    /// Applies the Q-learning update for one transition and returns its temporal-difference
    /// error `r + gamma * max_a' Q(s', a') - Q(s, a)` (bootstrap 0 when `terminal`).
    ///
    /// This is how callers substitute a human reward for the environment's, or learn from an
    /// action the instructor chose instead of the agent.
    ///
    /// # Errors
    /// An index out of range or a non-finite reward; the table is then left unchanged.
    pub fn update(
        &mut self,
        state: usize,
        action: usize,
        reward: f64,
        next_state: usize,
        terminal: bool,
    ) -> Result<f64, RlError> {
        let (n_states, n_actions) = (self.params.n_states, self.params.n_actions);
        for s in [state, next_state] {
            if s >= n_states {
                return Err(RlError::StateOutOfRange { state: s, n_states });
            }
        }
        if action >= n_actions {
            return Err(RlError::ActionOutOfRange { action, n_actions });
        }
        if !reward.is_finite() {
            return Err(RlError::NonFiniteReward { state, action, reward });
        }
        let bootstrap = if terminal {
            0.0
        } else {
            self.params.gamma * self.q_row(next_state).iter().copied().fold(f64::NEG_INFINITY, f64::max)
        };
        let pair = state * n_actions + action;
        self.visits[pair] = self.visits[pair].saturating_add(1);
        let rate = self.params.rate(self.visits[pair]);
        let slot = &mut self.q[pair];
        let td_error = reward + bootstrap - *slot;
        *slot += rate * td_error;
        self.greedy[state] = argmax_lowest(self.q_row(state));
        self.n_updates += 1;
        Ok(td_error)
    }
}

impl Agent for QLearning {
    /// Epsilon-greedy: one uniform draw decides whether to explore (none when epsilon is 0),
    /// then a uniform action if so, the greedy action otherwise.
    fn act(&mut self, state: usize, rng: &mut Rng) -> usize {
        if self.epsilon > 0.0 && rng.gen::<f64>() < self.epsilon {
            return rng.gen_range(0..self.params.n_actions);
        }
        self.greedy_action(state)
    }

    /// # Panics
    /// If the transition's indices are out of range or its reward is not finite (use
    /// [`QLearning::update`] to handle such input as an error).
    fn observe(&mut self, t: &Transition) {
        if let Err(error) = self.update(t.state, t.action, t.reward, t.next_state, t.terminal) {
            panic!("Q-learning cannot learn from {t:?}: {error}");
        }
    }

    fn end_episode(&mut self) {
        self.epsilon *= self.params.epsilon_decay;
    }

    fn greedy_policy(&self) -> Policy {
        Policy::new(self.greedy.clone())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_rate_one_over_n_makes_each_value_the_mean_of_its_targets() {
        let params = QLearningParams::new(2, 1, 0.9).alpha(1.0).alpha_power(1.0).check().unwrap();
        let mut q = QLearning::new(params);
        for (i, r) in [-3.0, 0.0, -6.0, -1.0].into_iter().enumerate() {
            q.update(0, 0, r, 1, true).unwrap();
            let mean = [-3.0, 0.0, -6.0, -1.0][..=i].iter().sum::<f64>() / (i + 1) as f64;
            assert!((q.q(0, 0) - mean).abs() < 1e-12, "after {} updates: {} not {mean}", i + 1, q.q(0, 0));
        }
        // A constant rate weighs the last target by alpha instead.
        let params = QLearningParams::new(2, 1, 0.9).alpha(0.5).check().unwrap();
        let mut q = QLearning::new(params);
        q.update(0, 0, -4.0, 1, true).unwrap();
        q.update(0, 0, 0.0, 1, true).unwrap();
        assert_eq!(q.q(0, 0), -1.0);
        assert!(QLearningParams::new(2, 1, 0.9).alpha_power(1.5).check().is_err());
    }

    proptest::proptest! {
        /// The greedy action kept with each row is `argmax_lowest` of the row after any sequence
        /// of updates (ties included: q_init 0 and rewards 0 make many), so a stale cache shows.
        #[test]
        fn the_cached_greedy_action_is_the_rows_argmax(
            updates in proptest::collection::vec((0usize..4, 0usize..3, -1i8..=1, 0usize..4, proptest::bool::ANY), 0..60),
        ) {
            let params = QLearningParams::new(4, 3, 0.9).alpha(0.5).check().unwrap();
            let mut q = QLearning::new(params);
            for (s, a, r, s2, terminal) in updates {
                q.update(s, a, f64::from(r), s2, terminal).unwrap();
                for state in 0..4 {
                    proptest::prop_assert_eq!(q.greedy_action(state), argmax_lowest(q.q_row(state)));
                }
            }
            let policy = q.greedy_policy();
            proptest::prop_assert!((0..4).all(|s| policy.action(s) == argmax_lowest(q.q_row(s))));
        }
    }
    use help_mdp::apprenticeship::{run, ProtocolConfig};
    use help_mdp::{
        q_values, rng_from_seed, value_iteration, EvaluationSet, Evaluator, NoTeacher, TabularEnvironment, TabularMdp,
        TabularMdpBuilder, ValueIterationConfig,
    };

    /// A corridor 0 - 1 - 2 - 3: action 0 moves right (-1; from 3 it reaches the goal, +10,
    /// terminal), action 1 moves left (-1, a wall at 0), action 2 stays (-2).
    fn corridor() -> TabularMdp {
        let mut b = TabularMdpBuilder::new(4, 3);
        for s in 0..4 {
            if s == 3 {
                b.outcome(s, 0, 1.0, 3, 10.0, true).unwrap();
            } else {
                b.outcome(s, 0, 1.0, s + 1, -1.0, false).unwrap();
            }
            b.outcome(s, 1, 1.0, s.saturating_sub(1), -1.0, false).unwrap();
            b.outcome(s, 2, 1.0, s, -2.0, false).unwrap();
        }
        b.uniform_start(&[0, 1, 2, 3]);
        b.build().unwrap()
    }

    fn learner(params: QLearningParams) -> QLearning {
        QLearning::new(params.check().unwrap())
    }

    fn rule(params: QLearningParams) -> &'static str {
        match params.check().unwrap_err() {
            RlError::BadParameter { name, .. } => name,
            other => panic!("expected a bad parameter, got {other}"),
        }
    }

    #[test]
    fn one_update_gives_the_hand_computed_value() {
        let mut q = learner(QLearningParams::new(2, 2, 0.9).alpha(0.5).q_init(1.0));
        // Terminal: Q(1,0) = 1 + 0.5 * (2 - 1) = 1.5.
        let td = q.update(1, 0, 2.0, 1, true).unwrap();
        assert_eq!(td, 1.0);
        assert_eq!(q.q(1, 0), 1.5);
        // Non-terminal: target -1 + 0.9 * max(1.5, 1.0) = 0.35, Q(0,1) = 1 + 0.5 * (0.35 - 1) = 0.675.
        let td = q.update(0, 1, -1.0, 1, false).unwrap();
        assert!((td - (-0.65)).abs() < 1e-12);
        assert!((q.q(0, 1) - 0.675).abs() < 1e-12);
        assert_eq!(q.q_table(), &[1.0, q.q(0, 1), 1.5, 1.0]);
        assert_eq!(q.n_updates(), 2);
    }

    #[test]
    fn a_terminal_transition_bootstraps_nothing() {
        let mut q = learner(QLearningParams::new(2, 1, 0.9).alpha(1.0).q_init(100.0));
        q.update(0, 0, 1.0, 1, true).unwrap();
        assert_eq!(q.q(0, 0), 1.0);
        q.update(1, 0, 1.0, 0, false).unwrap();
        assert!((q.q(1, 0) - (1.0 + 0.9 * 1.0)).abs() < 1e-12);
    }

    #[test]
    fn bad_input_to_update_is_an_error_and_changes_nothing() {
        let mut q = learner(QLearningParams::new(2, 2, 0.9));
        assert_eq!(q.update(2, 0, 0.0, 0, false).unwrap_err(), RlError::StateOutOfRange { state: 2, n_states: 2 });
        assert_eq!(q.update(0, 0, 0.0, 5, false).unwrap_err(), RlError::StateOutOfRange { state: 5, n_states: 2 });
        assert_eq!(q.update(0, 2, 0.0, 0, false).unwrap_err(), RlError::ActionOutOfRange { action: 2, n_actions: 2 });
        // The valid range is named by its last index, never as a half-open range read as inclusive.
        let message = q.update(2, 0, 0.0, 0, false).unwrap_err().to_string();
        assert!(message.contains("built for 2 states (valid states are 0 to 1)"), "{message}");
        let message = q.update(0, 2, 0.0, 0, false).unwrap_err().to_string();
        assert!(message.contains("built for 2 actions (valid actions are 0 to 1)"), "{message}");
        assert!(matches!(q.update(0, 0, f64::NAN, 0, false).unwrap_err(), RlError::NonFiniteReward { .. }));
        assert!(q.q_table().iter().all(|&v| v == 0.0));
        assert_eq!(q.n_updates(), 0);
    }

    #[test]
    fn converges_to_q_star_on_a_corridor() {
        let mdp = corridor();
        let gamma = Discount::new(0.9).unwrap();
        let q_star =
            q_values(&mdp, &value_iteration(&mdp, &ValueIterationConfig::new(gamma)).unwrap().values, gamma).unwrap();
        let env = TabularEnvironment::new(mdp.clone());
        let evaluator = Evaluator::new(mdp, gamma, EvaluationSet::AllStates, 1e-9).unwrap();
        // Behaviour is uniformly random (epsilon = 1); Q-learning is off-policy and learns Q* anyway.
        let mut agent = learner(QLearningParams::new(4, 3, 0.9).alpha(0.3).epsilon(1.0));
        let config = ProtocolConfig { horizon: 30, max_agent_steps: 20_000, max_episodes: 100_000 };
        let out = run(&env, &mut agent, &mut NoTeacher, &evaluator, &config, &mut rng_from_seed(3)).unwrap();
        for (learned, exact) in agent.q_table().iter().zip(&q_star) {
            assert!((learned - exact).abs() < 1e-6, "{:?} vs {q_star:?}", agent.q_table());
        }
        assert!(out.steps_to_optimal.is_some());
        assert_eq!(agent.greedy_policy().actions(), &[0, 0, 0, 0]);
    }

    #[test]
    fn the_same_seed_gives_the_same_run() {
        let mdp = corridor();
        let gamma = Discount::new(0.9).unwrap();
        let env = TabularEnvironment::new(mdp.clone());
        let evaluator = Evaluator::new(mdp, gamma, EvaluationSet::StartStates, 1e-6).unwrap();
        let config = ProtocolConfig { horizon: 30, max_agent_steps: 3_000, max_episodes: 10_000 };
        let once = |seed| {
            let mut agent = learner(QLearningParams::new(4, 3, 0.9).epsilon(0.3));
            let out = run(&env, &mut agent, &mut NoTeacher, &evaluator, &config, &mut rng_from_seed(seed)).unwrap();
            (out, agent.q_table().to_vec())
        };
        assert_eq!(once(11), once(11));
        assert_ne!(once(11).1, once(12).1);
    }

    #[test]
    fn greedy_choice_takes_the_lowest_index_on_ties_and_epsilon_one_explores_uniformly() {
        let mut rng = rng_from_seed(5);
        let mut greedy = learner(QLearningParams::new(1, 3, 0.9).epsilon(0.0));
        assert!((0..50).all(|_| greedy.act(0, &mut rng) == 0));
        greedy.update(0, 2, 1.0, 0, true).unwrap();
        assert_eq!(greedy.act(0, &mut rng), 2);

        let mut random = learner(QLearningParams::new(1, 3, 0.9).epsilon(1.0));
        let mut counts = [0usize; 3];
        for _ in 0..3_000 {
            counts[random.act(0, &mut rng)] += 1;
        }
        assert!(counts.iter().all(|&c| (900..1100).contains(&c)), "{counts:?}");
    }

    #[test]
    fn epsilon_decays_at_the_end_of_each_episode() {
        let mut q = learner(QLearningParams::new(1, 2, 0.9).epsilon(0.5).epsilon_decay(0.5));
        q.end_episode();
        q.end_episode();
        assert_eq!(q.epsilon(), 0.125);
    }

    #[test]
    fn optimistic_start_uses_rmax_over_one_minus_gamma() {
        let q_init = crate::optimistic_value(20.0, 0.95).unwrap();
        let q = learner(QLearningParams::new(500, 6, 0.95).q_init(q_init));
        assert!(q.q_table().iter().all(|&v| (v - 400.0).abs() < 1e-9));
    }

    #[test]
    fn an_episode_cut_by_the_horizon_still_bootstraps() {
        // Horizon 1: one step per episode. The last step of a cut episode is not terminal, so its
        // target keeps gamma * max Q(s'); only the goal step (from 3) bootstraps nothing.
        let mdp = corridor();
        let gamma = Discount::new(0.9).unwrap();
        let env = TabularEnvironment::new(mdp.clone());
        let evaluator = Evaluator::new(mdp, gamma, EvaluationSet::AllStates, 1e-9).unwrap();
        let config = ProtocolConfig { horizon: 1, max_agent_steps: 1_000, max_episodes: 1 };
        let mut seen = [false; 2];
        for seed in 0..40 {
            let mut agent = learner(QLearningParams::new(4, 3, 0.9).alpha(1.0).epsilon(0.0).q_init(100.0));
            run(&env, &mut agent, &mut NoTeacher, &evaluator, &config, &mut rng_from_seed(seed)).unwrap();
            let moved: Vec<usize> = (0..4).filter(|&s| agent.q(s, 0) != 100.0).collect();
            assert_eq!(moved.len(), 1, "{:?}", agent.q_table());
            let s = moved[0];
            if s == 3 {
                assert_eq!(agent.q(3, 0), 10.0);
                seen[0] = true;
            } else {
                assert!((agent.q(s, 0) - (-1.0 + 0.9 * 100.0)).abs() < 1e-12);
                seen[1] = true;
            }
        }
        assert_eq!(seen, [true, true]);
    }

    #[test]
    fn a_tighter_optimistic_start_washes_out_sooner() {
        // Every return of the corridor is at most Rmax = 10 (the +10 ends the episode, every other
        // reward is negative), so q_init = 10 is optimistic; Rmax/(1-gamma) = 100 is too, but
        // greedy Q-learning needs more steps to remove the larger excess.
        let mdp = corridor();
        let gamma = Discount::new(0.9).unwrap();
        let env = TabularEnvironment::new(mdp.clone());
        let evaluator = Evaluator::new(mdp, gamma, EvaluationSet::AllStates, 1e-6).unwrap();
        let config = ProtocolConfig { horizon: 30, max_agent_steps: 20_000, max_episodes: 100_000 };
        let steps = |q_init: f64| -> usize {
            (0..10)
                .map(|seed| {
                    let mut agent = learner(QLearningParams::new(4, 3, 0.9).alpha(1.0).epsilon(0.0).q_init(q_init));
                    let out =
                        run(&env, &mut agent, &mut NoTeacher, &evaluator, &config, &mut rng_from_seed(seed)).unwrap();
                    out.steps_to_optimal.expect("an optimistic greedy learner reaches the optimum")
                })
                .sum()
        };
        let (tight, loose) = (steps(10.0), steps(crate::optimistic_value(10.0, 0.9).unwrap()));
        assert!(tight < loose, "q_init = Rmax: {tight} steps, Rmax/(1-gamma): {loose}");
    }

    #[test]
    fn alpha_must_be_in_zero_one() {
        assert_eq!(rule(QLearningParams::new(2, 2, 0.9).alpha(0.0)), "alpha");
        assert_eq!(rule(QLearningParams::new(2, 2, 0.9).alpha(1.01)), "alpha");
        assert_eq!(rule(QLearningParams::new(2, 2, 0.9).alpha(f64::NAN)), "alpha");
        assert!(QLearningParams::new(2, 2, 0.9).alpha(1.0).check().is_ok());
    }

    #[test]
    fn gamma_must_be_in_zero_one_inclusive() {
        assert_eq!(rule(QLearningParams::new(2, 2, 1.5)), "gamma");
        assert_eq!(rule(QLearningParams::new(2, 2, -0.1)), "gamma");
        assert!(QLearningParams::new(2, 2, 1.0).check().is_ok());
        assert!(QLearningParams::new(2, 2, 0.0).check().is_ok());
    }

    #[test]
    fn epsilon_must_be_a_probability() {
        assert_eq!(rule(QLearningParams::new(2, 2, 0.9).epsilon(1.5)), "epsilon");
        assert_eq!(rule(QLearningParams::new(2, 2, 0.9).epsilon(-0.5)), "epsilon");
    }

    #[test]
    fn epsilon_decay_must_be_in_zero_one() {
        assert_eq!(rule(QLearningParams::new(2, 2, 0.9).epsilon_decay(0.0)), "epsilon_decay");
        assert_eq!(rule(QLearningParams::new(2, 2, 0.9).epsilon_decay(1.1)), "epsilon_decay");
    }

    #[test]
    fn q_init_must_be_finite() {
        assert_eq!(rule(QLearningParams::new(2, 2, 0.9).q_init(f64::INFINITY)), "q_init");
    }

    #[test]
    fn sizes_must_be_positive() {
        assert_eq!(rule(QLearningParams::new(0, 2, 0.9)), "n_states");
        assert_eq!(rule(QLearningParams::new(2, 0, 0.9)), "n_actions");
    }

    #[test]
    fn defaults_are_documented_values() {
        let p = QLearningParams::new(3, 2, 0.9).check().unwrap();
        assert_eq!((p.alpha(), p.epsilon(), p.epsilon_decay(), p.q_init()), (0.1, 0.1, 1.0, 0.0));
        assert_eq!(p.gamma().get(), 0.9);
    }
}
