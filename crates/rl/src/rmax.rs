//! Flat R-Max (Brafman and Tennenholtz 2002; thesis section 4.2.2.2, Algorithm 3) as an
//! [`Agent`]: a [`TabularModel`] that learns each pair after `m` visits, an
//! [`OptimisticPlanner`] that values unknown pairs at Rmax/(1-gamma), and greedy action.
//!
//! The two pieces are public so other learners can reuse them: the apprenticeship study's
//! KWIK learners share the model, and the instruction study can feed [`RMax::try_observe`] a
//! transition whose reward a human replaced or whose action an instructor chose.

use crate::greedy::{check_sizes, optimistic_value};
use crate::model::check_m;
use crate::planner::{check_planning_gamma, check_tolerance};
use crate::{OptimisticPlanner, Recorded, RlError, TabularModel};
use help_mdp::{Agent, Discount, Policy, Rng, Transition};

/// Checked hyperparameters of [`RMax`]; made by [`RMaxParams::check`].
#[derive(Debug, Clone, PartialEq)]
pub struct ValidRMaxParams {
    n_states: usize,
    n_actions: usize,
    gamma: f64,
    rmax: f64,
    m: usize,
    tolerance: f64,
}

impl ValidRMaxParams {
    /// Number of states.
    pub fn n_states(&self) -> usize {
        self.n_states
    }
    /// Number of actions.
    pub fn n_actions(&self) -> usize {
        self.n_actions
    }
    /// The discount gamma, in [0, 1).
    pub fn gamma(&self) -> Discount {
        Discount::new(self.gamma).expect("checked by RMaxParams::check")
    }
    /// The upper bound on the reward.
    pub fn rmax(&self) -> f64 {
        self.rmax
    }
    /// Visits after which a pair is known.
    pub fn m(&self) -> usize {
        self.m
    }
    /// The planner's convergence tolerance.
    pub fn tolerance(&self) -> f64 {
        self.tolerance
    }
    /// Rmax/(1-gamma), the value of an unknown pair.
    pub fn optimistic_value(&self) -> f64 {
        self.rmax / (1.0 - self.gamma)
    }
}

/// Hyperparameters of [`RMax`], unchecked until [`RMaxParams::check`].
///
/// Required: the sizes, the discount (< 1) and Rmax, an upper bound on any reward (20 for
/// Taxi). Defaults: `m = 1` (right for deterministic domains; raise it for stochastic ones),
/// `tolerance = 1e-6` (the planner's stopping threshold on value changes).
#[derive(Debug, Clone, PartialEq)]
pub struct RMaxParams(ValidRMaxParams);

impl RMaxParams {
    /// The default visits after which a pair is known.
    pub const DEFAULT_M: usize = 1;

    /// Parameters for `n_states` x `n_actions` with discount `gamma` and reward bound `rmax`.
    pub fn new(n_states: usize, n_actions: usize, gamma: f64, rmax: f64) -> Self {
        Self(ValidRMaxParams { n_states, n_actions, gamma, rmax, m: Self::DEFAULT_M, tolerance: 1e-6 })
    }

    /// Sets the visits after which a pair is known (>= 1; default 1).
    pub fn m(mut self, m: usize) -> Self {
        self.0.m = m;
        self
    }

    /// Sets the planner's tolerance (positive, >= 1e-12 * Rmax/(1-gamma); default 1e-6).
    pub fn tolerance(mut self, tolerance: f64) -> Self {
        self.0.tolerance = tolerance;
        self
    }

    /// Checks every rule once: sizes >= 1, gamma in [0, 1), rmax finite and > 0, m >= 1,
    /// tolerance positive and reachable.
    pub fn check(&self) -> Result<ValidRMaxParams, RlError> {
        let p = &self.0;
        check_sizes(p.n_states, p.n_actions)?;
        check_planning_gamma(p.gamma)?;
        crate::planner::check_rmax(p.rmax)?;
        check_m(p.m)?;
        check_tolerance(p.tolerance, optimistic_value(p.rmax, p.gamma)?)?;
        Ok(p.clone())
    }
}

/// R-Max: explore by optimism, plan by value iteration when a pair becomes known.
///
/// ## The algorithm
/// Every pair starts unknown and, in the planner's model, leads to a fictitious absorbing state
/// worth Rmax/(1-gamma) (Rmax forever), so Q(s, a) = Rmax/(1-gamma) for unknown pairs, not Rmax.
/// Each observed transition is counted by the [`TabularModel`]; on a pair's `m`-th visit its
/// empirical model (transition frequencies, mean rewards, terminal outcomes with no future
/// value) replaces the optimistic one and the [`OptimisticPlanner`] replans, warm-started from
/// the previous values. That is the only time it replans ([`RMax::n_replans`] counts them).
/// The agent always takes the greedy action of its Q-table, lowest index on ties; exploration
/// comes from optimism alone, so `act` uses no randomness.
///
/// Diuk (2008) reports 4,151 steps to an optimal policy in 5x5 Taxi for R-Max.
#[derive(Debug, Clone)]
pub struct RMax {
    params: ValidRMaxParams,
    model: TabularModel,
    planner: OptimisticPlanner,
    n_replans: usize,
}

impl RMax {
    /// An agent that knows nothing yet.
    pub fn new(params: ValidRMaxParams) -> Self {
        let model =
            TabularModel::new(params.n_states, params.n_actions, params.m).expect("checked by RMaxParams::check");
        let planner = OptimisticPlanner::new(
            params.n_states,
            params.n_actions,
            params.gamma(),
            params.optimistic_value(),
            params.tolerance,
        )
        .expect("checked by RMaxParams::check");
        Self { params, model, planner, n_replans: 0 }
    }

    /// The hyperparameters it was built with.
    pub fn params(&self) -> &ValidRMaxParams {
        &self.params
    }

    /// Learns from one transition: counts it and, if that makes its pair known, replans.
    ///
    /// # Errors
    /// An index out of range or a non-finite reward; the agent is then unchanged.
    pub fn try_observe(&mut self, transition: &Transition) -> Result<Recorded, RlError> {
        let recorded = self.model.record(transition)?;
        if recorded == Recorded::BecameKnown {
            let outcomes = self.model.empirical_outcomes(transition.state, transition.action);
            self.planner.set_known(transition.state, transition.action, &outcomes)?;
            self.n_replans += 1;
        }
        Ok(recorded)
    }

    /// How many times the agent replanned (once per pair that became known).
    pub fn n_replans(&self) -> usize {
        self.n_replans
    }

    /// The learned model.
    pub fn model(&self) -> &TabularModel {
        &self.model
    }

    /// The planner and its values.
    pub fn planner(&self) -> &OptimisticPlanner {
        &self.planner
    }

    /// The Q-table, laid out `state * n_actions + action`.
    pub fn q_table(&self) -> &[f64] {
        self.planner.q_table()
    }

    /// Q(state, action). Panics if an index is out of range.
    pub fn q(&self, state: usize, action: usize) -> f64 {
        self.planner.q(state, action)
    }

    /// The greedy action in `state`, lowest index on ties. Panics if `state` is out of range.
    pub fn greedy_action(&self, state: usize) -> usize {
        self.planner.greedy_action(state)
    }
}

impl Agent for RMax {
    fn act(&mut self, state: usize, _rng: &mut Rng) -> usize {
        self.greedy_action(state)
    }

    /// # Panics
    /// If the transition's indices are out of range or its reward is not finite (use
    /// [`RMax::try_observe`] to handle such input as an error).
    fn observe(&mut self, transition: &Transition) {
        if let Err(error) = self.try_observe(transition) {
            panic!("R-Max cannot learn from {transition:?}: {error}");
        }
    }

    fn greedy_policy(&self) -> Policy {
        self.planner.greedy_policy()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use help_mdp::apprenticeship::{run, ProtocolConfig, ProtocolOutcome};
    use help_mdp::{
        rng_from_seed, Environment, EvaluationSet, Evaluator, NoTeacher, TabularEnvironment, TabularMdp,
        TabularMdpBuilder,
    };

    fn agent(params: RMaxParams) -> RMax {
        RMax::new(params.check().unwrap())
    }

    fn rule(params: RMaxParams) -> &'static str {
        match params.check().unwrap_err() {
            RlError::BadParameter { name, .. } => name,
            other => panic!("expected a bad parameter, got {other}"),
        }
    }

    fn learn(mdp: &TabularMdp, agent: &mut RMax, gamma: f64, config: &ProtocolConfig, seed: u64) -> ProtocolOutcome {
        let env = TabularEnvironment::new(mdp.clone());
        let evaluator =
            Evaluator::new(mdp.clone(), Discount::new(gamma).unwrap(), EvaluationSet::StartStates, 1e-6).unwrap();
        run(&env, agent, &mut NoTeacher, &evaluator, config, &mut rng_from_seed(seed)).unwrap()
    }

    /// A corridor of `n` states: action 0 moves right (-1; from the last state it reaches the goal,
    /// +10, terminal), action 1 moves left (-1, a wall at 0). Start in 0.
    fn corridor(n: usize) -> TabularMdp {
        let mut b = TabularMdpBuilder::new(n, 2);
        for s in 0..n {
            if s + 1 == n {
                b.outcome(s, 0, 1.0, s, 10.0, true).unwrap();
            } else {
                b.outcome(s, 0, 1.0, s + 1, -1.0, false).unwrap();
            }
            b.outcome(s, 1, 1.0, s.saturating_sub(1), -1.0, false).unwrap();
        }
        b.start(0, 1.0);
        b.build().unwrap()
    }

    /// The trap that separates Rmax/(1-gamma) from Rmax. In state 0, action 0 loops paying 0.5;
    /// action 1 leads (reward 0) to state 1, where every action loops paying 1 = Rmax. Optimal is
    /// action 1 (V = 0.9 * 10 = 9 > 5). Trying action 0 first (lowest index), an agent valuing
    /// unknown pairs at Rmax = 1 finds Q(0,0) = 0.5 / (1 - 0.9) = 5 > 1 and never explores
    /// action 1; valuing them at Rmax/(1-gamma) = 10 it does.
    fn lure() -> TabularMdp {
        let mut b = TabularMdpBuilder::new(2, 2);
        b.outcome(0, 0, 1.0, 0, 0.5, false).unwrap();
        b.outcome(0, 1, 1.0, 1, 0.0, false).unwrap();
        b.outcome(1, 0, 1.0, 1, 1.0, false).unwrap();
        b.outcome(1, 1, 1.0, 1, 1.0, false).unwrap();
        b.start(0, 1.0);
        b.build().unwrap()
    }

    /// A Taxi-sized deterministic MDP (500 states x 6 actions, no domain code): 25 cells of a 5x5
    /// grid times 20 "modes". Actions 0-3 move south/north/east/west (-1, walls at the border);
    /// action 4 advances the mode (-1) where the cell equals the mode (mod 25), else -10;
    /// action 5 at cell 24 in mode 19 ends the episode with +20, else -10.
    fn taxi_sized() -> TabularMdp {
        let mut b = TabularMdpBuilder::new(500, 6);
        for s in 0..500 {
            let (cell, mode): (usize, usize) = (s / 20, s % 20);
            let (row, col): (usize, usize) = (cell / 5, cell % 5);
            let moves = [
                ((row + 1).min(4), col),
                (row.saturating_sub(1), col),
                (row, (col + 1).min(4)),
                (row, col.saturating_sub(1)),
            ];
            for (a, (r, c)) in moves.into_iter().enumerate() {
                b.outcome(s, a, 1.0, (r * 5 + c) * 20 + mode, -1.0, false).unwrap();
            }
            if cell == mode % 25 && mode < 19 {
                b.outcome(s, 4, 1.0, s + 1, -1.0, false).unwrap();
            } else {
                b.outcome(s, 4, 1.0, s, -10.0, false).unwrap();
            }
            if cell == 24 && mode == 19 {
                b.outcome(s, 5, 1.0, s, 20.0, true).unwrap();
            } else {
                b.outcome(s, 5, 1.0, s, -10.0, false).unwrap();
            }
        }
        b.uniform_start(&(0..25).map(|cell| cell * 20).collect::<Vec<_>>());
        b.build().unwrap()
    }

    #[test]
    fn unknown_pairs_are_worth_rmax_over_one_minus_gamma() {
        let r = agent(RMaxParams::new(4, 3, 0.95, 20.0));
        assert!((r.params().optimistic_value() - 400.0).abs() < 1e-9);
        assert!(r.q_table().iter().all(|&q| q == r.params().optimistic_value()));
        let mut r = agent(RMaxParams::new(2, 2, 0.9, 1.0));
        r.observe(&Transition { state: 0, action: 0, reward: 0.5, next_state: 0, terminal: false });
        assert!((r.q(0, 1) - 10.0).abs() < 1e-9, "unknown pair: {}", r.q(0, 1));
        assert!((r.q(0, 0) - 9.5).abs() < 1e-6, "0.5 + 0.9 * V(0) with V(0) = 10: {}", r.q(0, 0));
        assert_eq!(r.greedy_action(0), 1);
    }

    #[test]
    fn the_lure_is_escaped_because_unknowns_are_worth_rmax_over_one_minus_gamma() {
        let mut r = agent(RMaxParams::new(2, 2, 0.9, 1.0));
        let config = ProtocolConfig { horizon: 20, max_agent_steps: 200, max_episodes: 100 };
        let out = learn(&lure(), &mut r, 0.9, &config, 1);
        assert_eq!(out.steps_to_optimal, Some(20), "optimal after the first episode");
        assert_eq!(r.greedy_policy().actions()[0], 1);
        assert!(r.model().is_known(0, 1));
    }

    /// Bound: with m = 1 in a deterministic MDP every step either visits an unknown pair (at most
    /// S * A = 10 such steps), travels over known pairs towards one (fewer than S = 5 steps each
    /// time, the corridor's length), or ends an episode at the goal (then the next episode
    /// restarts; one such step per unknown visit at most). So all pairs are known, and the model
    /// is exact, after at most S * A * (S + 1) = 60 steps; its greedy policy is then optimal.
    #[test]
    fn learns_the_optimal_policy_of_a_corridor_within_the_bound() {
        let (n, gamma) = (5, 0.95);
        let mut r = agent(RMaxParams::new(n, 2, gamma, 10.0));
        let config = ProtocolConfig { horizon: 100, max_agent_steps: 500, max_episodes: 200 };
        let out = learn(&corridor(n), &mut r, gamma, &config, 7);
        let steps = out.steps_to_optimal.expect("R-Max reaches the optimal policy");
        assert!(steps <= n * 2 * (n + 1), "{steps} steps");
        assert_eq!(r.greedy_policy().actions(), &[0; 5]);
        assert_eq!(r.model().n_known(), 10);
        assert_eq!(r.n_replans(), 10);
    }

    #[test]
    fn replans_exactly_when_a_pair_becomes_known() {
        let mdp = corridor(4);
        let env = TabularEnvironment::new(mdp);
        let mut r = agent(RMaxParams::new(4, 2, 0.9, 10.0).m(2));
        let mut rng = rng_from_seed(3);
        let mut state = 0;
        for _ in 0..60 {
            let action = r.act(state, &mut rng);
            let transition = env.step(state, action, &mut rng);
            let q_before = r.q_table().to_vec();
            let replans_before = r.n_replans();
            let recorded = r.try_observe(&transition).unwrap();
            if recorded == Recorded::BecameKnown {
                assert_eq!(r.n_replans(), replans_before + 1);
            } else {
                assert_eq!(r.n_replans(), replans_before);
                assert_eq!(r.q_table(), &q_before[..], "no replan, so no change");
            }
            assert_eq!(r.n_replans(), r.model().n_known());
            state = if transition.terminal { 0 } else { transition.next_state };
        }
        assert_eq!(r.n_replans(), 8, "all 8 pairs known after 60 steps");
    }

    #[test]
    fn with_m_above_one_it_estimates_probabilities_on_a_stochastic_mdp() {
        // State 0, action 0: 1/4 to state 1 (reward 1), 3/4 back to 0 (reward 0); state 1 ends.
        let mut b = TabularMdpBuilder::new(2, 1);
        b.outcome(0, 0, 0.25, 1, 1.0, false).unwrap();
        b.outcome(0, 0, 0.75, 0, 0.0, false).unwrap();
        b.outcome(1, 0, 1.0, 1, 0.0, true).unwrap();
        b.start(0, 1.0);
        let env = TabularEnvironment::new(b.build().unwrap());
        let gamma = 0.9;
        let mut r = agent(RMaxParams::new(2, 1, gamma, 1.0).m(400).tolerance(1e-9));
        let mut rng = rng_from_seed(21);
        let mut n_steps = 0;
        while !r.model().is_known(0, 0) {
            r.observe(&env.step(0, 0, &mut rng));
            n_steps += 1;
        }
        assert_eq!(n_steps, 400);
        let outcomes = r.model().known_outcomes(0, 0).unwrap();
        let p1: f64 = outcomes.iter().filter(|o| o.next_state == 1).map(|o| o.probability).sum();
        assert!((p1 - 0.25).abs() < 0.06, "estimated {p1}");
        assert!((r.model().mean_reward(0, 0).unwrap() - p1).abs() < 1e-12);
        // Q(0,0) = p1 * (1 + gamma V(1)) + (1 - p1) gamma V(0), V(1) = 10 (still unknown): solve for V(0).
        let v1 = r.params().optimistic_value();
        let v0 = (p1 * (1.0 + gamma * v1)) / (1.0 - gamma * (1.0 - p1));
        assert!((r.q(0, 0) - v0).abs() < 1e-6, "{} vs {v0}", r.q(0, 0));
        assert_eq!(r.n_replans(), 1);
    }

    #[test]
    fn learns_a_taxi_sized_mdp_and_the_same_seed_gives_the_same_run() {
        let mdp = taxi_sized();
        let gamma = 0.95;
        let config = ProtocolConfig { horizon: 200, max_agent_steps: 20_000, max_episodes: 1_000 };
        let once = |seed| {
            let mut r = agent(RMaxParams::new(500, 6, gamma, 20.0));
            let out = learn(&mdp, &mut r, gamma, &config, seed);
            (out, r.q_table().to_vec(), r.n_replans(), r.planner().n_state_backups())
        };
        let (out, q, n_replans, n_backups) = once(5);
        assert!(out.steps_to_optimal.is_some(), "not optimal after {} steps", out.agent_steps);
        assert!(n_replans > 1000);
        // Incremental planning: a replan backs up a few states on average, not the whole table.
        assert!((n_backups as f64) < 100.0 * n_replans as f64, "{n_backups} backups for {n_replans} replans");
        assert_eq!(once(5), (out, q, n_replans, n_backups));
    }

    #[test]
    fn bad_transitions_are_errors() {
        let mut r = agent(RMaxParams::new(2, 2, 0.9, 1.0));
        let bad = Transition { state: 0, action: 3, reward: 0.0, next_state: 0, terminal: false };
        assert!(matches!(r.try_observe(&bad), Err(RlError::ActionOutOfRange { action: 3, .. })));
        let nan = Transition { reward: f64::NAN, action: 0, ..bad };
        assert!(matches!(r.try_observe(&nan), Err(RlError::NonFiniteReward { .. })));
        assert_eq!(r.n_replans(), 0);
    }

    #[test]
    fn gamma_must_be_below_one() {
        assert_eq!(rule(RMaxParams::new(2, 2, 1.0, 1.0)), "gamma");
        assert_eq!(rule(RMaxParams::new(2, 2, -0.5, 1.0)), "gamma");
        assert!(RMaxParams::new(2, 2, 0.0, 1.0).check().is_ok());
    }

    #[test]
    fn rmax_must_be_finite_and_positive() {
        assert_eq!(rule(RMaxParams::new(2, 2, 0.9, 0.0)), "rmax");
        assert_eq!(rule(RMaxParams::new(2, 2, 0.9, -1.0)), "rmax");
        assert_eq!(rule(RMaxParams::new(2, 2, 0.9, f64::INFINITY)), "rmax");
    }

    #[test]
    fn m_must_be_at_least_one() {
        assert_eq!(rule(RMaxParams::new(2, 2, 0.9, 1.0).m(0)), "m");
    }

    #[test]
    fn tolerance_must_be_positive_and_reachable() {
        assert_eq!(rule(RMaxParams::new(2, 2, 0.9, 1.0).tolerance(0.0)), "tolerance");
        assert_eq!(rule(RMaxParams::new(2, 2, 0.9, 1.0).tolerance(f64::NAN)), "tolerance");
        assert_eq!(rule(RMaxParams::new(2, 2, 0.9, 1.0).tolerance(1e-15)), "tolerance");
    }

    #[test]
    fn sizes_must_be_positive() {
        assert_eq!(rule(RMaxParams::new(0, 2, 0.9, 1.0)), "n_states");
        assert_eq!(rule(RMaxParams::new(2, 0, 0.9, 1.0)), "n_actions");
    }

    #[test]
    fn defaults_are_documented_values() {
        let p = RMaxParams::new(3, 2, 0.9, 1.0).check().unwrap();
        assert_eq!((p.m(), p.tolerance(), p.rmax(), p.gamma().get()), (1, 1e-6, 1.0, 0.9));
    }
}
