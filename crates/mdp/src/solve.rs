//! Exact planning on a [`TabularMdp`]: value iteration, Q-values and greedy policies.
//!
//! Value iteration is synchronous (Jacobi) Bellman optimality backups, stopped when no value
//! changes by more than the tolerance (Sutton and Barto 2018, section 4.4). `gamma = 1` is
//! allowed for episodic MDPs and reports [`MdpError::NotConverged`] when the sweeps run out.
//! Policy evaluation lives beside this in `policy`.

use crate::{MdpError, Policy, TabularMdp};

/// Two Q-values closer than this are a tie, and the lowest action index wins.
pub const TIE_TOLERANCE: f64 = 1e-9;

/// A checked discount factor in [0, 1].
#[derive(Debug, Clone, Copy, PartialEq, PartialOrd)]
pub struct Discount(f64);

impl Discount {
    /// Checks that `gamma` lies in [0, 1].
    pub fn new(gamma: f64) -> Result<Self, MdpError> {
        if !(0.0..=1.0).contains(&gamma) {
            return Err(MdpError::BadDiscount(gamma));
        }
        Ok(Self(gamma))
    }

    /// The discount as a number.
    pub fn get(self) -> f64 {
        self.0
    }
}

/// When value iteration stops.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ValueIterationConfig {
    /// The discount factor.
    pub gamma: Discount,
    /// Stop when no state's value changes by more than this in one sweep (default 1e-10).
    pub tolerance: f64,
    /// Give up (with [`MdpError::NotConverged`]) after this many sweeps (default 100,000).
    pub max_sweeps: usize,
}

impl ValueIterationConfig {
    /// The defaults for a discount factor: tolerance 1e-10, at most 100,000 sweeps.
    pub fn new(gamma: Discount) -> Self {
        Self { gamma, tolerance: 1e-10, max_sweeps: 100_000 }
    }

    fn check(&self) -> Result<(), MdpError> {
        if !(self.tolerance.is_finite() && self.tolerance > 0.0) {
            return Err(MdpError::BadParameter {
                name: "tolerance",
                value: self.tolerance.to_string(),
                expected: "a positive finite number such as 1e-10",
            });
        }
        if self.max_sweeps == 0 {
            return Err(MdpError::BadParameter { name: "max_sweeps", value: "0".into(), expected: "at least 1" });
        }
        Ok(())
    }
}

/// The result of value iteration.
#[derive(Debug, Clone, PartialEq)]
pub struct Values {
    /// V*(s) for every state.
    pub values: Vec<f64>,
    /// Sweeps performed.
    pub sweeps: usize,
    /// Largest change in the final sweep.
    pub residual: f64,
}

/// The one-step lookahead value of `(state, action)` under `values`.
#[inline]
pub(crate) fn backup(mdp: &TabularMdp, values: &[f64], gamma: f64, state: usize, action: usize) -> f64 {
    mdp.outcomes(state, action)
        .iter()
        .map(|o| {
            let future = if o.terminal { 0.0 } else { gamma * values[o.next_state] };
            o.probability * (o.reward + future)
        })
        .sum()
}

/// Solves the Bellman optimality equation by synchronous value iteration from V = 0.
pub fn value_iteration(mdp: &TabularMdp, config: &ValueIterationConfig) -> Result<Values, MdpError> {
    config.check()?;
    let mut sweeper = ValueSweeper::new(mdp, config.gamma)?;
    let mut residual = f64::INFINITY;
    for sweep in 1..=config.max_sweeps {
        residual = sweeper.sweep();
        if residual <= config.tolerance {
            return Ok(Values { values: sweeper.values().to_vec(), sweeps: sweep, residual });
        }
    }
    Err(MdpError::NotConverged { what: "value iteration", sweeps: config.max_sweeps, residual })
}

/// Synchronous Bellman optimality sweeps over an MDP compiled for them: what
/// [`value_iteration`] runs, exposed so a benchmark can time a fixed number of sweeps.
///
/// The outcomes are copied once into flat arrays (struct of arrays, 32-bit state indices, every
/// pair's outcomes contiguous, state by state), and a terminal outcome points at an extra value
/// slot held at 0, so a backup is `sum_o p (r + gamma V[next])` with no branch. On a
/// deterministic MDP (Taxi) a pair is one `(next, reward)` and its backup `r + gamma V[next]`.
/// Every number is the one `max_a sum_o p (r + [not terminal] gamma V[s'])` gives, in the same
/// order of operations, so the results are bit for bit those of a backup over [`Outcome`](crate::Outcome)s
/// (`crate::Outcome`). The layout needs no vector extension: the inner loop is a gather (one
/// load per outcome from a table of `n_states + 1` values, in L1 or L2 for Taxi), a multiply,
/// an add and a max, which baseline x86-64 (SSE2) runs at full speed.
#[derive(Debug, Clone)]
pub struct ValueSweeper {
    n_states: usize,
    n_actions: usize,
    gamma: f64,
    /// `ends[pair]` is one past the pair's last outcome (stochastic MDPs only; empty otherwise).
    ends: Vec<u32>,
    next: Vec<u32>,
    reward: Vec<f64>,
    probability: Vec<f64>,
    values: Vec<f64>,
    scratch: Vec<f64>,
}

impl ValueSweeper {
    /// Compiles `mdp` for sweeps with discount `gamma`, starting from V = 0.
    ///
    /// # Errors
    /// An MDP with more than `u32::MAX - 1` states or outcomes.
    pub fn new(mdp: &TabularMdp, gamma: Discount) -> Result<Self, MdpError> {
        let (n_states, n_actions) = (mdp.n_states(), mdp.n_actions());
        if n_states >= u32::MAX as usize || mdp.n_outcomes() >= u32::MAX as usize {
            return Err(MdpError::BadParameter {
                name: "the MDP",
                value: format!("{n_states} states, {} outcomes", mdp.n_outcomes()),
                expected: "fewer than 2^32 - 1 states and outcomes",
            });
        }
        // One outcome of probability exactly 1 per pair: `1 * x` is `x`, so the multiply can go.
        let deterministic = mdp.is_deterministic()
            && (0..n_states).all(|s| (0..n_actions).all(|a| mdp.outcomes(s, a)[0].probability == 1.0));
        let n = mdp.n_outcomes();
        let mut sweeper = Self {
            n_states,
            n_actions,
            gamma: gamma.get(),
            ends: Vec::with_capacity(if deterministic { 0 } else { n_states * n_actions }),
            next: Vec::with_capacity(n),
            reward: Vec::with_capacity(n),
            probability: Vec::with_capacity(if deterministic { 0 } else { n }),
            values: vec![0.0; (n_states + 1).next_power_of_two()],
            scratch: vec![0.0; (n_states + 1).next_power_of_two()],
        };
        for state in 0..n_states {
            for action in 0..n_actions {
                for o in mdp.outcomes(state, action) {
                    sweeper.next.push(if o.terminal { n_states as u32 } else { o.next_state as u32 });
                    sweeper.reward.push(o.reward);
                    if !deterministic {
                        sweeper.probability.push(o.probability);
                    }
                }
                if !deterministic {
                    sweeper.ends.push(sweeper.next.len() as u32);
                }
            }
        }
        Ok(sweeper)
    }

    /// One synchronous sweep: V'(s) = max_a Q(s, a) under the current V for every state, then
    /// V = V'. Returns the largest change `max_s |V'(s) - V(s)|`.
    pub fn sweep(&mut self) -> f64 {
        let (gamma, n_actions) = (self.gamma, self.n_actions);
        let values = &self.values;
        let mut residual: f64 = 0.0;
        if self.ends.is_empty() {
            // Small action counts get a loop unrolled at compile time (Taxi has 6 actions).
            let sweep = match n_actions {
                1 => sweep_deterministic::<1>,
                2 => sweep_deterministic::<2>,
                3 => sweep_deterministic::<3>,
                4 => sweep_deterministic::<4>,
                5 => sweep_deterministic::<5>,
                6 => sweep_deterministic::<6>,
                7 => sweep_deterministic::<7>,
                8 => sweep_deterministic::<8>,
                _ => sweep_deterministic::<0>,
            };
            residual = sweep(n_actions, &self.next, &self.reward, gamma, values, &mut self.scratch);
        } else {
            let mut begin = 0usize;
            for (ends, (slot, &old)) in self.ends.chunks_exact(n_actions).zip(self.scratch.iter_mut().zip(values)) {
                let mut best = f64::NEG_INFINITY;
                for &end in ends {
                    let range = begin..end as usize;
                    let q: f64 = self.next[range.clone()]
                        .iter()
                        .zip(&self.reward[range.clone()])
                        .zip(&self.probability[range])
                        .map(|((&s, &r), &p)| p * (r + gamma * values[s as usize]))
                        .sum();
                    best = best.max(q);
                    begin = end as usize;
                }
                residual = residual.max((best - old).abs());
                *slot = best;
            }
        }
        std::mem::swap(&mut self.values, &mut self.scratch);
        residual
    }

    /// The current V(s) for every state.
    pub fn values(&self) -> &[f64] {
        &self.values[..self.n_states]
    }
}

/// One sweep of a deterministic MDP's pairs `(next, reward)`, `N` actions per state (0: read
/// `n_actions`), from `values` into `out`; returns the residual. The value table's length is a
/// power of two, so masking an index proves it in range and the gather needs no bounds check;
/// `if q > best` is `f64::max` for numbers that are not NaN, without its NaN fix-up.
fn sweep_deterministic<const N: usize>(
    n_actions: usize,
    next: &[u32],
    reward: &[f64],
    gamma: f64,
    values: &[f64],
    out: &mut [f64],
) -> f64 {
    let width = if N == 0 { n_actions } else { N };
    let mask = values.len() - 1;
    debug_assert!(values.len().is_power_of_two() && out.len() == values.len());
    let mut residual: f64 = 0.0;
    let pairs = next.chunks_exact(width).zip(reward.chunks_exact(width));
    for ((slot, &old), (next, reward)) in out.iter_mut().zip(values).zip(pairs) {
        let mut best = f64::NEG_INFINITY;
        for (&s, &r) in next.iter().zip(reward) {
            let q = r + gamma * values[s as usize & mask];
            best = if q > best { q } else { best };
        }
        let change = (best - old).abs();
        residual = if change > residual { change } else { residual };
        *slot = best;
    }
    residual
}

/// Q(s, a) for every pair, laid out `s * n_actions + a`.
pub fn q_values(mdp: &TabularMdp, values: &[f64], gamma: Discount) -> Result<Vec<f64>, MdpError> {
    check_len(mdp, values)?;
    let mut q = Vec::with_capacity(mdp.n_states() * mdp.n_actions());
    for state in 0..mdp.n_states() {
        for action in 0..mdp.n_actions() {
            q.push(backup(mdp, values, gamma.get(), state, action));
        }
    }
    Ok(q)
}

/// The index of the best value in `row`; values within [`TIE_TOLERANCE`] of the best tie and the
/// lowest index wins, so the choice is deterministic.
#[inline]
pub fn argmax_lowest(row: &[f64]) -> usize {
    let best = row.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    row.iter().position(|&q| q >= best - TIE_TOLERANCE).unwrap_or(0)
}

/// The policy that is greedy with respect to `values` (lowest action index wins ties).
pub fn greedy_policy(mdp: &TabularMdp, values: &[f64], gamma: Discount) -> Result<Policy, MdpError> {
    let q = q_values(mdp, values, gamma)?;
    let actions = q.chunks(mdp.n_actions()).map(argmax_lowest).collect();
    Ok(Policy::new(actions))
}

fn check_len(mdp: &TabularMdp, values: &[f64]) -> Result<(), MdpError> {
    if values.len() != mdp.n_states() {
        return Err(MdpError::SizeMismatch { what: "the value table", got: values.len(), expected: mdp.n_states() });
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::TabularMdpBuilder;

    /// A chain 0 -> 1 -> 2 -> goal: action 0 moves right (-1, +10 into the goal), action 1 stays (-1).
    pub(crate) fn chain() -> TabularMdp {
        let mut b = TabularMdpBuilder::new(3, 2);
        b.outcome(0, 0, 1.0, 1, -1.0, false).unwrap();
        b.outcome(1, 0, 1.0, 2, -1.0, false).unwrap();
        b.outcome(2, 0, 1.0, 2, 10.0, true).unwrap();
        for s in 0..3 {
            b.outcome(s, 1, 1.0, s, -1.0, false).unwrap();
        }
        b.start(0, 1.0);
        b.build().unwrap()
    }

    #[test]
    fn discount_outside_unit_interval_is_refused() {
        assert_eq!(Discount::new(1.5).unwrap_err(), MdpError::BadDiscount(1.5));
        assert!(Discount::new(-0.1).is_err());
        assert!(Discount::new(f64::NAN).is_err());
        assert!(Discount::new(1.0).is_ok());
    }

    #[test]
    fn chain_values_match_hand_computation() {
        let gamma = Discount::new(0.9).unwrap();
        let v = value_iteration(&chain(), &ValueIterationConfig::new(gamma)).unwrap();
        assert!((v.values[2] - 10.0).abs() < 1e-9);
        assert!((v.values[1] - (-1.0 + 0.9 * 10.0)).abs() < 1e-9);
        assert!((v.values[0] - (-1.0 + 0.9 * 8.0)).abs() < 1e-9);
        let policy = greedy_policy(&chain(), &v.values, gamma).unwrap();
        assert_eq!(policy.actions(), &[0, 0, 0]);
    }

    #[test]
    fn gamma_one_converges_on_an_episodic_mdp() {
        let gamma = Discount::new(1.0).unwrap();
        let v = value_iteration(&chain(), &ValueIterationConfig::new(gamma)).unwrap();
        assert_eq!(v.values, vec![8.0, 9.0, 10.0]);
    }

    #[test]
    fn gamma_one_without_termination_reports_non_convergence() {
        let mut b = TabularMdpBuilder::new(1, 1);
        b.outcome(0, 0, 1.0, 0, 1.0, false).unwrap();
        b.start(0, 1.0);
        let mdp = b.build().unwrap();
        let mut config = ValueIterationConfig::new(Discount::new(1.0).unwrap());
        config.max_sweeps = 50;
        assert!(matches!(value_iteration(&mdp, &config).unwrap_err(), MdpError::NotConverged { sweeps: 50, .. }));
    }

    /// The backup written out over `Outcome`s, as value iteration ran it before `ValueSweeper`.
    fn plain_sweep(mdp: &TabularMdp, values: &[f64], gamma: f64) -> (Vec<f64>, f64) {
        let mut residual: f64 = 0.0;
        let next: Vec<f64> = (0..mdp.n_states())
            .map(|s| {
                let best =
                    (0..mdp.n_actions()).map(|a| backup(mdp, values, gamma, s, a)).fold(f64::NEG_INFINITY, f64::max);
                residual = residual.max((best - values[s]).abs());
                best
            })
            .collect();
        (next, residual)
    }

    proptest::proptest! {
        /// ValueSweeper's flat layouts (the unrolled deterministic one for every action count up
        /// to 9, and the stochastic one) give the plain backup's values and residual bit for bit,
        /// sweep after sweep: a wrong sentinel, mask, order of operations or max would show.
        #[test]
        fn the_sweeper_is_the_plain_backup_bit_for_bit(
            n in 1usize..12,
            n_actions in 1usize..10,
            table in proptest::collection::vec((0usize..12, -5.0f64..5.0, proptest::bool::weighted(0.2)), 1..40),
            stochastic in proptest::bool::ANY,
            gamma in 0.0f64..=1.0,
        ) {
            let mdp = crate::policy::tests::random_mdp(n, n_actions, &table, stochastic);
            let mut sweeper = ValueSweeper::new(&mdp, Discount::new(gamma).unwrap()).unwrap();
            let mut values = vec![0.0; n];
            for _ in 0..5 {
                let (next, residual) = plain_sweep(&mdp, &values, gamma);
                let swept = sweeper.sweep();
                proptest::prop_assert_eq!(swept.to_bits(), residual.to_bits());
                let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
                proptest::prop_assert_eq!(bits(sweeper.values()), bits(&next));
                values = next;
            }
        }
    }

    #[test]
    fn ties_go_to_the_lowest_action() {
        assert_eq!(argmax_lowest(&[1.0, 3.0, 3.0, 2.0]), 1);
        assert_eq!(argmax_lowest(&[0.0, 0.0]), 0);
        assert_eq!(argmax_lowest(&[-1.0, 5.0 - 1e-12, 5.0]), 1);
    }

    #[test]
    fn bad_config_and_sizes_are_errors() {
        let gamma = Discount::new(0.9).unwrap();
        let mut config = ValueIterationConfig::new(gamma);
        config.tolerance = 0.0;
        assert!(value_iteration(&chain(), &config).is_err());
        assert!(q_values(&chain(), &[0.0], gamma).is_err());
    }
}
