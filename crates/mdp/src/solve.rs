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
    value_iteration_until(mdp, config, &mut || true)
}

/// [`value_iteration`], asking `keep_going` before each sweep: a long solve can be stopped (from
/// Python, by Ctrl-C), with [`MdpError::Interrupted`].
pub fn value_iteration_until(
    mdp: &TabularMdp,
    config: &ValueIterationConfig,
    keep_going: &mut dyn FnMut() -> bool,
) -> Result<Values, MdpError> {
    config.check()?;
    let mut sweeper = ValueSweeper::new(mdp, config.gamma)?;
    let mut residual = f64::INFINITY;
    for sweep in 1..=config.max_sweeps {
        if !keep_going() {
            return Err(MdpError::Interrupted { what: "value iteration", sweeps: sweep - 1 });
        }
        residual = sweeper.sweep();
        if residual <= config.tolerance {
            return Ok(Values { values: sweeper.values().to_vec(), sweeps: sweep, residual });
        }
    }
    Err(MdpError::NotConverged {
        what: "value iteration",
        sweeps: config.max_sweeps,
        residual,
        gamma: config.gamma.get(),
    })
}

/// Synchronous Bellman optimality sweeps over an MDP compiled for them: what
/// [`value_iteration`] runs, exposed so a benchmark can time a fixed number of sweeps.
///
/// The outcomes are copied once into flat arrays (struct of arrays, every pair's outcomes
/// contiguous), and a terminal outcome points at a value slot held at 0, so a backup is
/// `sum_o p (r + gamma V[next])` with no branch. Every number is the one
/// `max_a sum_o p (r + [not terminal] gamma V[s'])` gives, in the same order of operations, so
/// the results are bit for bit those of a backup over [`Outcome`](crate::Outcome)s, and the
/// sweep is Jacobi: every V'(s) from the V of the sweep before. Three layouts:
///
/// - **deterministic, at most 65,532 states** (Taxi, the lock, highway): a pair is one
///   `(next, reward)` and its backup `r + gamma V[next]`. States go in blocks of four lanes;
///   for each block and action the four successors are 16-bit indices packed in one `u64` and
///   the four rewards are contiguous, so one sweep of a block is, per action, one index load,
///   four gathers, and two-wide multiplies, adds and maxima that baseline x86-64 (SSE2) has.
///   The value tables hold 2^10, 2^13 or 2^16 slots (the smallest that fits), read as arrays
///   of that constant size with the index masked by the constant, so every gather is in range
///   by construction (no bounds check), and the last slot, the sentinel, holds 0. The maximum over
///   actions is `if q > best { q } else { best }` in action order (`maxpd`, the same number
///   as `f64::max` for values that are not NaN), and the residual is the largest change, kept
///   per lane and combined at the end (a maximum of non-negative numbers does not depend on
///   the order);
/// - **deterministic, larger**: the same with 32-bit indices, one state at a time;
/// - **stochastic**: `ends[pair]` delimits each pair's outcomes, `sum_o p (r + gamma V[next])`.
#[derive(Debug, Clone)]
pub struct ValueSweeper {
    n_states: usize,
    n_actions: usize,
    gamma: f64,
    layout: Layout,
}

/// The sizes of the narrow layout's value tables: the smallest that holds every lane and the
/// sentinel (its last slot) is used, so that a small MDP zeroes a small table.
const NARROW_TABLES: [usize; 3] = [1 << 10, 1 << 13, 1 << 16];
/// States per block of the narrow layout.
const LANES: usize = 4;

/// How a [`ValueSweeper`] holds its MDP (see its doc).
#[derive(Debug, Clone)]
enum Layout {
    Narrow {
        /// `next[block * n_actions + a]`: the four lanes' successors, lane `l` in bits `16 l..`.
        next: Vec<u64>,
        /// `reward[(block * n_actions + a) * LANES + l]`.
        reward: Vec<f64>,
        /// `NARROW_TABLES[k]` slots each, the last one the sentinel.
        values: Vec<f64>,
        scratch: Vec<f64>,
    },
    Wide {
        next: Vec<u32>,
        reward: Vec<f64>,
        values: Vec<f64>,
        scratch: Vec<f64>,
    },
    Stochastic {
        /// `ends[pair]` is one past the pair's last outcome.
        ends: Vec<u32>,
        next: Vec<u32>,
        reward: Vec<f64>,
        probability: Vec<f64>,
        values: Vec<f64>,
        scratch: Vec<f64>,
    },
}

impl ValueSweeper {
    /// Compiles `mdp` for sweeps with discount `gamma`, starting from V = 0.
    ///
    /// # Errors
    /// An MDP with more than `u32::MAX - 1` states or outcomes.
    pub fn new(mdp: &TabularMdp, gamma: Discount) -> Result<Self, MdpError> {
        Self::with_narrow_limit(mdp, gamma, NARROW_TABLES[NARROW_TABLES.len() - 1] - LANES)
    }

    /// [`ValueSweeper::new`], taking the narrow layout only for fewer than `narrow_limit` states
    /// (tests force the wide one on small MDPs with 0).
    fn with_narrow_limit(mdp: &TabularMdp, gamma: Discount, narrow_limit: usize) -> Result<Self, MdpError> {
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
        let layout = if deterministic && n_states < narrow_limit {
            let blocks = n_states.div_ceil(LANES);
            let table = NARROW_TABLES.into_iter().find(|&t| blocks * LANES < t).expect("below the narrow limit");
            let sentinel = (table - 1) as u16;
            let mut next = vec![0u64; blocks * n_actions];
            let mut reward = vec![0.0; blocks * n_actions * LANES];
            for block in 0..blocks {
                for action in 0..n_actions {
                    let pair = block * n_actions + action;
                    for lane in 0..LANES {
                        let state = block * LANES + lane;
                        // A padding lane points at the sentinel with reward 0: it stays at 0.
                        let (to, r) = if state < n_states {
                            let o = mdp.outcomes(state, action)[0];
                            (if o.terminal { sentinel } else { o.next_state as u16 }, o.reward)
                        } else {
                            (sentinel, 0.0)
                        };
                        next[pair] |= u64::from(to) << (16 * lane);
                        reward[pair * LANES + lane] = r;
                    }
                }
            }
            Layout::Narrow { next, reward, values: vec![0.0; table], scratch: vec![0.0; table] }
        } else if deterministic {
            let sentinel = n_states as u32;
            let mut next = Vec::with_capacity(n_states * n_actions);
            let mut reward = Vec::with_capacity(n_states * n_actions);
            for state in 0..n_states {
                for action in 0..n_actions {
                    let o = mdp.outcomes(state, action)[0];
                    next.push(if o.terminal { sentinel } else { o.next_state as u32 });
                    reward.push(o.reward);
                }
            }
            let size = (n_states + 1).next_power_of_two();
            Layout::Wide { next, reward, values: vec![0.0; size], scratch: vec![0.0; size] }
        } else {
            let n = mdp.n_outcomes();
            let (mut ends, mut next) = (Vec::with_capacity(n_states * n_actions), Vec::with_capacity(n));
            let (mut reward, mut probability) = (Vec::with_capacity(n), Vec::with_capacity(n));
            for state in 0..n_states {
                for action in 0..n_actions {
                    for o in mdp.outcomes(state, action) {
                        next.push(if o.terminal { n_states as u32 } else { o.next_state as u32 });
                        reward.push(o.reward);
                        probability.push(o.probability);
                    }
                    ends.push(next.len() as u32);
                }
            }
            let values = vec![0.0; n_states + 1];
            Layout::Stochastic { ends, next, reward, probability, scratch: values.clone(), values }
        };
        Ok(Self { n_states, n_actions, gamma: gamma.get(), layout })
    }

    /// One synchronous sweep: V'(s) = max_a Q(s, a) under the current V for every state, then
    /// V = V'. Returns the largest change `max_s |V'(s) - V(s)|`.
    pub fn sweep(&mut self) -> f64 {
        let (gamma, n_actions) = (self.gamma, self.n_actions);
        match &mut self.layout {
            Layout::Narrow { next, reward, values, scratch } => {
                let sweep = match values.len() {
                    t if t == NARROW_TABLES[0] => narrow_sweep_for::<{ NARROW_TABLES[0] }>(n_actions),
                    t if t == NARROW_TABLES[1] => narrow_sweep_for::<{ NARROW_TABLES[1] }>(n_actions),
                    _ => narrow_sweep_for::<{ NARROW_TABLES[2] }>(n_actions),
                };
                let residual = sweep(n_actions, self.n_states, next, reward, gamma, values, scratch);
                std::mem::swap(values, scratch);
                residual
            }
            Layout::Wide { next, reward, values, scratch } => {
                let residual = sweep_wide(n_actions, next, reward, gamma, values, scratch);
                std::mem::swap(values, scratch);
                residual
            }
            Layout::Stochastic { ends, next, reward, probability, values, scratch } => {
                let mut residual: f64 = 0.0;
                let mut begin = 0usize;
                for (ends, (slot, &old)) in ends.chunks_exact(n_actions).zip(scratch.iter_mut().zip(values.iter())) {
                    let mut best = f64::NEG_INFINITY;
                    for &end in ends {
                        let range = begin..end as usize;
                        let q: f64 = next[range.clone()]
                            .iter()
                            .zip(&reward[range.clone()])
                            .zip(&probability[range])
                            .map(|((&s, &r), &p)| p * (r + gamma * values[s as usize]))
                            .sum();
                        best = best.max(q);
                        begin = end as usize;
                    }
                    residual = residual.max((best - old).abs());
                    *slot = best;
                }
                std::mem::swap(values, scratch);
                residual
            }
        }
    }

    /// The current V(s) for every state.
    pub fn values(&self) -> &[f64] {
        match &self.layout {
            Layout::Narrow { values, .. } | Layout::Wide { values, .. } | Layout::Stochastic { values, .. } => {
                &values[..self.n_states]
            }
        }
    }
}

/// `if a > b { a } else { b }`: `f64::max` for numbers that are not NaN, without its NaN
/// fix-up (one `maxsd`/`maxpd`).
#[inline(always)]
fn larger(a: f64, b: f64) -> f64 {
    if a > b {
        a
    } else {
        b
    }
}

/// The narrow sweep over tables of `T` slots, its loop over actions unrolled at compile time
/// for small action counts (Taxi has 6).
type NarrowSweep = fn(usize, usize, &[u64], &[f64], f64, &[f64], &mut [f64]) -> f64;
fn narrow_sweep_for<const T: usize>(n_actions: usize) -> NarrowSweep {
    match n_actions {
        1 => sweep_narrow::<1, T>,
        2 => sweep_narrow::<2, T>,
        3 => sweep_narrow::<3, T>,
        4 => sweep_narrow::<4, T>,
        5 => sweep_narrow::<5, T>,
        6 => sweep_narrow::<6, T>,
        7 => sweep_narrow::<7, T>,
        8 => sweep_narrow::<8, T>,
        _ => sweep_narrow::<0, T>,
    }
}

/// One sweep of the narrow layout (see [`ValueSweeper`]), `N` actions per state (0: read
/// `n_actions`), from `values` into `out`, tables of `T` slots (a power of two, at most 2^16);
/// returns the residual over the first `n_states` slots (padding lanes stay at 0). The index
/// is masked with the constant `T - 1` (nothing for `T = 2^16`) and the tables are arrays of
/// `T`, so the compiler proves every gather in range.
fn sweep_narrow<const N: usize, const T: usize>(
    n_actions: usize,
    n_states: usize,
    next: &[u64],
    reward: &[f64],
    gamma: f64,
    values: &[f64],
    out: &mut [f64],
) -> f64 {
    let values: &[f64; T] = values.try_into().expect("a narrow table has T slots");
    let out: &mut [f64; T] = out.try_into().expect("a narrow table has T slots");
    let width = if N == 0 { n_actions } else { N };
    let mut residual = [0.0f64; LANES];
    let blocks = n_states.div_ceil(LANES);
    let lanes = out[..blocks * LANES].chunks_exact_mut(LANES).zip(values.chunks_exact(LANES));
    let pairs = next.chunks_exact(width).zip(reward.chunks_exact(width * LANES));
    for ((slots, old), (next, reward)) in lanes.zip(pairs) {
        let mut best = [f64::NEG_INFINITY; LANES];
        for (&packed, reward) in next.iter().zip(reward.chunks_exact(LANES)) {
            for lane in 0..LANES {
                let to = usize::from((packed >> (16 * lane)) as u16) & (T - 1);
                best[lane] = larger(reward[lane] + gamma * values[to], best[lane]);
            }
        }
        for lane in 0..LANES {
            residual[lane] = larger((best[lane] - old[lane]).abs(), residual[lane]);
            slots[lane] = best[lane];
        }
    }
    residual.into_iter().fold(0.0, |a, b| larger(b, a))
}

/// One sweep of the wide deterministic layout: pairs `(next, reward)`, one state at a time.
fn sweep_wide(n_actions: usize, next: &[u32], reward: &[f64], gamma: f64, values: &[f64], out: &mut [f64]) -> f64 {
    let mut residual: f64 = 0.0;
    let pairs = next.chunks_exact(n_actions).zip(reward.chunks_exact(n_actions));
    for ((slot, &old), (next, reward)) in out.iter_mut().zip(values).zip(pairs) {
        let mut best = f64::NEG_INFINITY;
        for (&s, &r) in next.iter().zip(reward) {
            best = larger(r + gamma * values[s as usize], best);
        }
        residual = larger((best - old).abs(), residual);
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
    fn value_iteration_stops_when_asked() {
        let mut asked = 0;
        let error =
            value_iteration_until(&chain(), &ValueIterationConfig::new(Discount::new(1.0).unwrap()), &mut || {
                asked += 1;
                asked <= 2
            })
            .unwrap_err();
        assert_eq!(error, MdpError::Interrupted { what: "value iteration", sweeps: 2 });
        let solved =
            value_iteration_until(&chain(), &ValueIterationConfig::new(Discount::new(1.0).unwrap()), &mut || true);
        assert_eq!(solved.unwrap().values, vec![8.0, 9.0, 10.0]);
    }

    #[test]
    fn gamma_one_without_termination_reports_non_convergence() {
        let mut b = TabularMdpBuilder::new(1, 1);
        b.outcome(0, 0, 1.0, 0, 1.0, false).unwrap();
        b.start(0, 1.0);
        let mdp = b.build().unwrap();
        let mut config = ValueIterationConfig::new(Discount::new(1.0).unwrap());
        config.max_sweeps = 50;
        let error = value_iteration(&mdp, &config).unwrap_err();
        assert!(matches!(error, MdpError::NotConverged { sweeps: 50, .. }));
        assert!(error.to_string().contains("with gamma = 1 some policy never reaches a terminal state"), "{error}");
    }

    #[test]
    fn a_discount_just_below_one_is_blamed_for_the_slow_convergence_not_gamma_one() {
        let mut b = TabularMdpBuilder::new(1, 1);
        b.outcome(0, 0, 1.0, 0, 1.0, false).unwrap();
        b.start(0, 1.0);
        let mdp = b.build().unwrap();
        let mut config = ValueIterationConfig::new(Discount::new(0.999_999_999).unwrap());
        config.max_sweeps = 50;
        let message = value_iteration(&mdp, &config).unwrap_err().to_string();
        assert!(!message.contains("gamma = 1 "), "{message}");
        assert!(
            message.contains("with gamma = 0.999999999 each sweep shrinks the error only by a factor gamma"),
            "{message}"
        );
        assert!(message.contains("1/(1 - gamma) = 1.000e9 sweeps"), "{message}");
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
        /// ValueSweeper's layouts (the narrow deterministic one, unrolled for every action count
        /// up to 9 and with 1 to 3 padding lanes, the wide one, and the stochastic one) give the
        /// plain backup's values and residual bit for bit, sweep after sweep: a wrong sentinel,
        /// lane, padding, order of operations or max would show.
        #[test]
        fn the_sweeper_is_the_plain_backup_bit_for_bit(
            n in 1usize..12,
            n_actions in 1usize..10,
            table in proptest::collection::vec((0usize..12, -5.0f64..5.0, proptest::bool::weighted(0.2)), 1..40),
            stochastic in proptest::bool::ANY,
            gamma in 0.0f64..=1.0,
        ) {
            let mdp = crate::policy::tests::random_mdp(n, n_actions, &table, stochastic);
            let discount = Discount::new(gamma).unwrap();
            let mut narrow = ValueSweeper::new(&mdp, discount).unwrap();
            let mut wide = ValueSweeper::with_narrow_limit(&mdp, discount, 0).unwrap();
            let mut values = vec![0.0; n];
            let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
            for _ in 0..5 {
                let (next, residual) = plain_sweep(&mdp, &values, gamma);
                for sweeper in [&mut narrow, &mut wide] {
                    proptest::prop_assert_eq!(sweeper.sweep().to_bits(), residual.to_bits());
                    proptest::prop_assert_eq!(bits(sweeper.values()), bits(&next));
                }
                values = next;
            }
        }
    }

    /// The two larger narrow tables (2^13 and 2^16 slots) and the wide layout give the plain
    /// backup bit for bit on deterministic MDPs too big for the smallest table.
    #[test]
    fn every_narrow_table_size_is_the_plain_backup() {
        for n in [1021, 1500, 9000] {
            let mut b = TabularMdpBuilder::new(n, 3);
            for s in 0..n {
                for a in 0..3 {
                    let next = (s * 7919 + a * 104_729 + 13) % n;
                    b.outcome(s, a, 1.0, next, ((s + a) % 11) as f64 - 5.0, (s + a) % 17 == 0).unwrap();
                }
            }
            b.start(0, 1.0);
            let mdp = b.build().unwrap();
            let discount = Discount::new(0.9).unwrap();
            let mut narrow = ValueSweeper::new(&mdp, discount).unwrap();
            let mut wide = ValueSweeper::with_narrow_limit(&mdp, discount, 0).unwrap();
            assert!(matches!(narrow.layout, Layout::Narrow { .. }) && matches!(wide.layout, Layout::Wide { .. }));
            let mut values = vec![0.0; n];
            for _ in 0..4 {
                let (next, residual) = plain_sweep(&mdp, &values, 0.9);
                for sweeper in [&mut narrow, &mut wide] {
                    assert_eq!(sweeper.sweep().to_bits(), residual.to_bits(), "{n} states");
                    assert!(sweeper.values().iter().zip(&next).all(|(a, b)| a.to_bits() == b.to_bits()), "{n} states");
                }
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
