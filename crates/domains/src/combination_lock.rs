//! The combination lock of the thesis (sections 3.3.1 and 3.3.3): `n` binary tumblers, a subset
//! of which must hold required values for the "unlock" action to work.
//!
//! Autonomously this is hopeless: a KWIK learner must try the unlock action in up to `2^n`
//! settings, since a failed unlock says almost nothing. With a teacher it is easy: the unlock
//! condition is a conjunction of literals over the tumbler bits, and each trace's successful
//! unlock is a positive example that removes at least one wrong literal from an MB conjunction
//! learner's hypothesis, so at most `n` traces are needed.
//!
//! # The model
//!
//! - A state is the bit mask of the tumblers: bit `i` set means tumbler `i` reads 1; the state
//!   index *is* the mask, so there are `2^n` states and a step is O(1).
//! - Actions ([`LockActions`]): either `Flip` (default; action `i < n` toggles tumbler `i`) or
//!   `Set` (action `2i` sets tumbler `i` to 0, `2i + 1` sets it to 1); the last action (`n` or
//!   `2n`) is "unlock". Tumbler actions always work and cost `step_reward` (default -1).
//! - Unlock when every relevant tumbler holds its required value: `unlock_reward` (default
//!   +100) and the episode ends. Any other unlock costs `step_reward` and changes nothing.
//! - Start ([`LockStart`]): all tumblers 0 (default), or uniform over all `2^n` settings.
//!
//! Everything is deterministic. The optimal number of steps from a state is the number of
//! relevant tumblers that are wrong, plus one; [`CombinationLock::optimal_value`] gives V* in
//! closed form for locks too large to tabulate. The [`ObjectView`] has one attribute and one
//! term per tumbler (term `i`: "tumbler `i` is 1"), so a conjunction learner over the terms and
//! their negations can learn the unlock condition.

use help_mdp::{Environment, ObjectView, Outcome, Rng, TabularMdp, Transition};
use rand::seq::index::sample;
use rand::Rng as _;

/// The largest number of tumblers a lock may have (2^24 = 16,777,216 states).
pub const MAX_TUMBLERS: usize = 24;
/// The largest lock [`CombinationLock::tabular_mdp`] builds: 2^20 states x 21 actions is 22M
/// outcomes, about 0.9 GB once built, 2.4 GB and 9 s while building (measured): prefer
/// [`CombinationLock::optimal_value`] and `step` for the largest locks.
pub const MAX_TABULAR_TUMBLERS: usize = 20;
/// Default reward of a successful unlock.
pub const DEFAULT_UNLOCK_REWARD: f64 = 100.0;
/// Default reward of every other step (tumbler actions and failed unlocks).
pub const DEFAULT_STEP_REWARD: f64 = -1.0;

/// What can go wrong when building or querying a lock.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum LockError {
    /// A lock with no tumblers.
    #[error("a combination lock needs at least 1 tumbler (got 0): use n_tumblers >= 1")]
    NoTumblers,
    /// More tumblers than supported.
    #[error(
        "a lock with {n_tumblers} tumblers has 2^{n_tumblers} states, more than supported: use at most {max} tumblers"
    )]
    TooManyTumblers {
        /// Tumblers asked for.
        n_tumblers: usize,
        /// The supported maximum.
        max: usize,
    },
    /// More relevant tumblers than tumblers.
    #[error("{n_relevant} relevant tumblers were asked for but the lock has only {n_tumblers}: use at most n_tumblers relevant tumblers")]
    TooManyRelevant {
        /// Relevant tumblers asked for.
        n_relevant: usize,
        /// Tumblers of the lock.
        n_tumblers: usize,
    },
    /// A relevant tumbler index is not a tumbler of the lock.
    #[error("relevant tumbler {tumbler} does not exist: the lock's tumblers are 0 to {}", .n_tumblers.saturating_sub(1))]
    TumblerOutOfRange {
        /// The index given.
        tumbler: usize,
        /// Tumblers of the lock.
        n_tumblers: usize,
    },
    /// A tumbler appears twice in the combination.
    #[error("tumbler {0} appears more than once in the combination: give each relevant tumbler once")]
    DuplicateTumbler(usize),
    /// A reward is not finite, the step reward is positive or the unlock reward negative.
    #[error("{name} = {value} is invalid: {expected}")]
    BadReward {
        /// Which reward.
        name: &'static str,
        /// The value given.
        value: f64,
        /// What is allowed.
        expected: &'static str,
    },
    /// The lock is too large to tabulate.
    #[error("a {n_tumblers}-tumbler lock is too large to tabulate (at most {max} tumblers): use a smaller lock, or CombinationLock::optimal_value for exact values")]
    TooLargeForTable {
        /// Tumblers of the lock.
        n_tumblers: usize,
        /// The largest lock tabulated.
        max: usize,
    },
    /// A state index is outside `0..2^n`.
    #[error("state {state} is out of range: this lock has {n_states} states; valid states are 0 to {}", .n_states.saturating_sub(1))]
    StateOutOfRange {
        /// The index given.
        state: usize,
        /// Number of states.
        n_states: usize,
    },
    /// A setting with the wrong number of tumbler values.
    #[error("{got} tumbler values were given but the lock has {n_tumblers} tumblers: give one value per tumbler")]
    WrongTumblerCount {
        /// Values given.
        got: usize,
        /// Tumblers of the lock.
        n_tumblers: usize,
    },
    /// An action index is out of range.
    #[error("action {action} is out of range: this lock has {n_actions} actions; valid actions are 0 to {}", .n_actions.saturating_sub(1))]
    ActionOutOfRange {
        /// The index given.
        action: usize,
        /// Number of actions.
        n_actions: usize,
    },
}

/// Which tumbler actions the lock offers (the unlock action is always the last).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum LockActions {
    /// `n` actions "flip tumbler i", then unlock (`n + 1` actions).
    #[default]
    Flip,
    /// `2n` actions "set tumbler i to 0" (`2i`) and "set tumbler i to 1" (`2i + 1`), then unlock.
    Set,
}

/// How episodes start.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum LockStart {
    /// Every tumbler at 0 (state 0).
    #[default]
    AllZero,
    /// Uniformly over all `2^n` settings.
    Uniform,
}

/// One lock action, decoded.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum LockAction {
    /// Toggle this tumbler.
    Flip(usize),
    /// Set this tumbler to this value.
    Set(usize, bool),
    /// Try to open the lock.
    Unlock,
}

/// A lock's parameters: `n_tumblers` and the combination are required, the rest have defaults.
#[derive(Debug, Clone, PartialEq)]
pub struct LockConfig {
    /// Number of tumblers `n` (1..=[`MAX_TUMBLERS`]).
    pub n_tumblers: usize,
    /// The relevant tumblers with their required values; the others do not matter.
    pub combination: Vec<(usize, bool)>,
    /// Reward of a successful unlock (finite, >= 0; default +100).
    pub unlock_reward: f64,
    /// Reward of every other step (finite, <= 0; default -1).
    pub step_reward: f64,
    /// The tumbler actions (default [`LockActions::Flip`]).
    pub actions: LockActions,
    /// The start rule (default [`LockStart::AllZero`]).
    pub start: LockStart,
}

impl LockConfig {
    /// A lock of `n_tumblers` opened by `combination`, with the default rewards, actions and start.
    pub fn new(n_tumblers: usize, combination: Vec<(usize, bool)>) -> Self {
        Self {
            n_tumblers,
            combination,
            unlock_reward: DEFAULT_UNLOCK_REWARD,
            step_reward: DEFAULT_STEP_REWARD,
            actions: LockActions::default(),
            start: LockStart::default(),
        }
    }

    /// The first `n_relevant` tumblers must read 1 (from the all-zero start, every relevant
    /// tumbler is wrong: the hardest lock for a given subset size).
    pub fn all_ones(n_tumblers: usize, n_relevant: usize) -> Result<Self, LockError> {
        check_relevant_count(n_tumblers, n_relevant)?;
        Ok(Self::new(n_tumblers, (0..n_relevant).map(|i| (i, true)).collect()))
    }

    /// `n_relevant` distinct tumblers drawn uniformly, each with a uniformly drawn value.
    pub fn random(n_tumblers: usize, n_relevant: usize, rng: &mut Rng) -> Result<Self, LockError> {
        check_relevant_count(n_tumblers, n_relevant)?;
        let mut tumblers = sample(rng, n_tumblers, n_relevant).into_vec();
        tumblers.sort_unstable();
        Ok(Self::new(n_tumblers, tumblers.into_iter().map(|i| (i, rng.gen::<bool>())).collect()))
    }
}

fn check_relevant_count(n_tumblers: usize, n_relevant: usize) -> Result<(), LockError> {
    if n_tumblers == 0 {
        return Err(LockError::NoTumblers);
    }
    if n_tumblers > MAX_TUMBLERS {
        return Err(LockError::TooManyTumblers { n_tumblers, max: MAX_TUMBLERS });
    }
    if n_relevant > n_tumblers {
        return Err(LockError::TooManyRelevant { n_relevant, n_tumblers });
    }
    Ok(())
}

/// The combination lock (see the module doc).
#[derive(Debug, Clone, PartialEq)]
pub struct CombinationLock {
    n_tumblers: usize,
    /// Bits of the relevant tumblers.
    relevant: usize,
    /// Required values, within `relevant`.
    required: usize,
    unlock_reward: f64,
    step_reward: f64,
    actions: LockActions,
    start: LockStart,
}

impl CombinationLock {
    /// Checks `config` and builds the lock.
    pub fn new(config: &LockConfig) -> Result<Self, LockError> {
        let n = config.n_tumblers;
        check_relevant_count(n, config.combination.len())?;
        let (mut relevant, mut required) = (0usize, 0usize);
        for &(tumbler, value) in &config.combination {
            if tumbler >= n {
                return Err(LockError::TumblerOutOfRange { tumbler, n_tumblers: n });
            }
            if relevant & (1 << tumbler) != 0 {
                return Err(LockError::DuplicateTumbler(tumbler));
            }
            relevant |= 1 << tumbler;
            if value {
                required |= 1 << tumbler;
            }
        }
        if !(config.unlock_reward.is_finite() && config.unlock_reward >= 0.0) {
            return Err(LockError::BadReward {
                name: "unlock_reward",
                value: config.unlock_reward,
                expected: "a finite number >= 0, such as 100",
            });
        }
        if !(config.step_reward.is_finite() && config.step_reward <= 0.0) {
            return Err(LockError::BadReward {
                name: "step_reward",
                value: config.step_reward,
                expected: "a finite number <= 0, such as -1",
            });
        }
        Ok(Self {
            n_tumblers: n,
            relevant,
            required,
            unlock_reward: config.unlock_reward,
            step_reward: config.step_reward,
            actions: config.actions,
            start: config.start,
        })
    }

    /// Number of tumblers `n`.
    pub fn n_tumblers(&self) -> usize {
        self.n_tumblers
    }

    /// The relevant tumblers with their required values, in increasing tumbler order.
    pub fn combination(&self) -> Vec<(usize, bool)> {
        (0..self.n_tumblers)
            .filter(|i| self.relevant & (1 << i) != 0)
            .map(|i| (i, self.required & (1 << i) != 0))
            .collect()
    }

    /// The bit mask of the relevant tumblers.
    pub fn relevant_mask(&self) -> u64 {
        self.relevant as u64
    }

    /// The required values of the relevant tumblers, as bits within [`CombinationLock::relevant_mask`].
    pub fn required_bits(&self) -> u64 {
        self.required as u64
    }

    /// The tumbler actions offered.
    pub fn action_kind(&self) -> LockActions {
        self.actions
    }

    /// The start rule.
    pub fn start_rule(&self) -> LockStart {
        self.start
    }

    /// The index of the unlock action (the last one).
    pub fn unlock_action(&self) -> usize {
        self.n_actions_inner() - 1
    }

    fn n_actions_inner(&self) -> usize {
        match self.actions {
            LockActions::Flip => self.n_tumblers + 1,
            LockActions::Set => 2 * self.n_tumblers + 1,
        }
    }

    fn n_states_inner(&self) -> usize {
        1 << self.n_tumblers
    }

    /// The action with this index, or `None` if it is out of range.
    pub fn decode_action(&self, action: usize) -> Option<LockAction> {
        if action >= self.n_actions_inner() {
            return None;
        }
        Some(if action == self.unlock_action() {
            LockAction::Unlock
        } else {
            match self.actions {
                LockActions::Flip => LockAction::Flip(action),
                LockActions::Set => LockAction::Set(action / 2, action % 2 == 1),
            }
        })
    }

    /// The index of an action, or an error if this lock does not offer it.
    pub fn encode_action(&self, action: LockAction) -> Result<usize, LockError> {
        let n_actions = self.n_actions_inner();
        let index = match (action, self.actions) {
            (LockAction::Unlock, _) => return Ok(self.unlock_action()),
            (LockAction::Flip(i), LockActions::Flip) if i < self.n_tumblers => i,
            (LockAction::Set(i, v), LockActions::Set) if i < self.n_tumblers => 2 * i + usize::from(v),
            (LockAction::Flip(i) | LockAction::Set(i, _), _) if i >= self.n_tumblers => {
                return Err(LockError::TumblerOutOfRange { tumbler: i, n_tumblers: self.n_tumblers })
            }
            _ => n_actions,
        };
        if index >= n_actions {
            return Err(LockError::ActionOutOfRange { action: index, n_actions });
        }
        Ok(index)
    }

    /// Whether the relevant tumblers of `state` hold their required values.
    pub fn is_open(&self, state: usize) -> bool {
        state & self.relevant == self.required
    }

    /// How many relevant tumblers of `state` are wrong.
    pub fn n_wrong(&self, state: usize) -> usize {
        ((state & self.relevant) ^ self.required).count_ones() as usize
    }

    /// The fewest steps to open the lock from `state`: the wrong relevant tumblers, plus the unlock.
    pub fn optimal_steps(&self, state: usize) -> usize {
        self.n_wrong(state) + 1
    }

    /// V*(state) in closed form: `sum_{k < w} gamma^k step_reward + gamma^w unlock_reward` with
    /// `w` wrong relevant tumblers (with the rewards' signs enforced by [`CombinationLock::new`],
    /// opening the lock by the shortest path is optimal).
    pub fn optimal_value(&self, state: usize, gamma: help_mdp::Discount) -> f64 {
        let g = gamma.get();
        let w = self.n_wrong(state) as i32;
        let steps: f64 = (0..w).map(|k| g.powi(k) * self.step_reward).sum();
        steps + g.powi(w) * self.unlock_reward
    }

    /// The optimal action with the lowest index: the first wrong relevant tumbler's action,
    /// or unlock when none is wrong (the choice value iteration's greedy policy makes).
    pub fn optimal_action(&self, state: usize) -> usize {
        let wrong = (state & self.relevant) ^ self.required;
        if wrong == 0 {
            return self.unlock_action();
        }
        let i = wrong.trailing_zeros() as usize;
        match self.actions {
            LockActions::Flip => i,
            LockActions::Set => 2 * i + usize::from(self.required & (1 << i) != 0),
        }
    }

    /// The outcome of `action` in `state`, or an error if either is out of range.
    pub fn outcome(&self, state: usize, action: usize) -> Result<Outcome, LockError> {
        self.check_state(state)?;
        if action >= self.n_actions_inner() {
            return Err(LockError::ActionOutOfRange { action, n_actions: self.n_actions_inner() });
        }
        Ok(self.outcome_unchecked(state, action))
    }

    fn outcome_unchecked(&self, state: usize, action: usize) -> Outcome {
        let n = self.n_tumblers;
        let (next_state, reward, terminal) = if action == self.unlock_action() {
            if self.is_open(state) {
                (state, self.unlock_reward, true)
            } else {
                (state, self.step_reward, false)
            }
        } else {
            let next = match self.actions {
                LockActions::Flip => state ^ (1 << action),
                LockActions::Set if action % 2 == 1 => state | (1 << (action / 2)),
                LockActions::Set => state & !(1 << (action / 2)),
            };
            debug_assert!(next < 1 << n);
            (next, self.step_reward, false)
        };
        Outcome { probability: 1.0, next_state, reward, terminal }
    }

    fn check_state(&self, state: usize) -> Result<(), LockError> {
        if state >= self.n_states_inner() {
            return Err(LockError::StateOutOfRange { state, n_states: self.n_states_inner() });
        }
        Ok(())
    }

    /// The whole lock as a checked tabular MDP, or an error above [`MAX_TABULAR_TUMBLERS`].
    /// The start distribution follows the start rule.
    pub fn tabular_mdp(&self) -> Result<TabularMdp, LockError> {
        if self.n_tumblers > MAX_TABULAR_TUMBLERS {
            return Err(LockError::TooLargeForTable { n_tumblers: self.n_tumblers, max: MAX_TABULAR_TUMBLERS });
        }
        let (n_states, n_actions) = (self.n_states_inner(), self.n_actions_inner());
        let mut outcomes = Vec::with_capacity(n_states * n_actions);
        for state in 0..n_states {
            for action in 0..n_actions {
                outcomes.push(vec![self.outcome_unchecked(state, action)]);
            }
        }
        let start = match self.start {
            LockStart::AllZero => vec![(0, 1.0)],
            LockStart::Uniform => (0..n_states).map(|s| (s, 1.0 / n_states as f64)).collect(),
        };
        Ok(TabularMdp::new(n_states, n_actions, outcomes, start)
            .expect("the lock's table is a valid MDP: one certain, finite outcome per pair"))
    }

    /// A label such as `tumblers=0110 open` (tumbler 0 first; `open` when the combination is right).
    pub fn state_label(&self, state: usize) -> Result<String, LockError> {
        self.check_state(state)?;
        let bits: String = (0..self.n_tumblers).map(|i| if state & (1 << i) != 0 { '1' } else { '0' }).collect();
        Ok(if self.is_open(state) { format!("tumblers={bits} open") } else { format!("tumblers={bits}") })
    }

    /// The state with these tumbler values (tumbler 0 first), or an error if the count is wrong.
    pub fn encode(&self, tumblers: &[bool]) -> Result<usize, LockError> {
        if tumblers.len() != self.n_tumblers {
            return Err(LockError::WrongTumblerCount { got: tumblers.len(), n_tumblers: self.n_tumblers });
        }
        Ok(tumblers.iter().enumerate().filter(|(_, &on)| on).map(|(i, _)| 1 << i).sum())
    }
}

impl Environment for CombinationLock {
    fn n_states(&self) -> usize {
        self.n_states_inner()
    }

    fn n_actions(&self) -> usize {
        self.n_actions_inner()
    }

    /// State 0, or a uniformly drawn setting (see [`LockStart`]).
    fn reset(&self, rng: &mut Rng) -> usize {
        match self.start {
            LockStart::AllZero => 0,
            LockStart::Uniform => rng.gen_range(0..self.n_states_inner()),
        }
    }

    /// O(1) bit operations; deterministic, so `rng` is not used.
    fn step(&self, state: usize, action: usize, _rng: &mut Rng) -> Transition {
        debug_assert!(state < self.n_states_inner() && action < self.n_actions_inner());
        let o = self.outcome_unchecked(state, action);
        Transition { state, action, reward: o.reward, next_state: o.next_state, terminal: o.terminal }
    }

    /// `flip3`, `set3=1`, `unlock`.
    fn action_name(&self, action: usize) -> String {
        match self.decode_action(action) {
            Some(LockAction::Flip(i)) => format!("flip{i}"),
            Some(LockAction::Set(i, v)) => format!("set{i}={}", u8::from(v)),
            Some(LockAction::Unlock) => "unlock".to_string(),
            None => format!("a{action}"),
        }
    }
}

impl ObjectView for CombinationLock {
    /// `tumbler.0`, `tumbler.1`, ...
    fn attribute_names(&self) -> Vec<String> {
        (0..self.n_tumblers).map(|i| format!("tumbler.{i}")).collect()
    }

    /// One 0/1 value per tumbler; empty if `state` is out of range.
    fn attributes(&self, state: usize) -> Vec<i64> {
        if state >= self.n_states_inner() {
            return Vec::new();
        }
        (0..self.n_tumblers).map(|i| i64::from(state & (1 << i) != 0)).collect()
    }

    /// `tumbler_is_1(0)`, ...: term `i` is true when tumbler `i` reads 1.
    fn term_names(&self) -> Vec<String> {
        (0..self.n_tumblers).map(|i| format!("tumbler_is_1({i})")).collect()
    }

    /// The state mask itself (term `i` = bit `i`); 0 if `state` is out of range.
    fn terms(&self, state: usize) -> u64 {
        if state >= self.n_states_inner() {
            return 0;
        }
        state as u64
    }

    /// The state with these tumbler values, or `None` unless there are `n` values, each 0 or 1.
    fn state_from_attributes(&self, attributes: &[i64]) -> Option<usize> {
        if attributes.len() != self.n_tumblers {
            return None;
        }
        let mut state = 0;
        for (i, &v) in attributes.iter().enumerate() {
            match v {
                0 => {}
                1 => state |= 1 << i,
                _ => return None,
            }
        }
        Some(state)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use help_mdp::{greedy_policy, rng_from_seed, value_iteration, Discount, ValueIterationConfig};

    fn lock(n: usize, combination: &[(usize, bool)]) -> CombinationLock {
        CombinationLock::new(&LockConfig::new(n, combination.to_vec())).unwrap()
    }

    fn step(lock: &CombinationLock, s: usize, a: usize) -> (usize, f64, bool) {
        let t = lock.step(s, a, &mut rng_from_seed(0));
        (t.next_state, t.reward, t.terminal)
    }

    #[test]
    fn unlocking_works_only_with_the_right_combination() {
        // Tumblers 1 and 3 must read 1 and 0; 0 and 2 do not matter.
        let l = lock(4, &[(1, true), (3, false)]);
        let unlock = l.unlock_action();
        assert_eq!(unlock, 4);
        for s in 0..16 {
            let right = s & 0b0010 != 0 && s & 0b1000 == 0;
            assert_eq!(l.is_open(s), right);
            let expected = if right { (s, 100.0, true) } else { (s, -1.0, false) };
            assert_eq!(step(&l, s, unlock), expected, "state {s:04b}");
        }
    }

    #[test]
    fn flips_and_sets_change_one_tumbler_for_minus_one() {
        let l = lock(3, &[(0, true)]);
        assert_eq!(step(&l, 0b000, 2), (0b100, -1.0, false));
        assert_eq!(step(&l, 0b100, 2), (0b000, -1.0, false));
        let mut config = LockConfig::new(3, vec![(0, true)]);
        config.actions = LockActions::Set;
        let l = CombinationLock::new(&config).unwrap();
        assert_eq!(l.n_actions(), 7);
        assert_eq!(step(&l, 0b000, 5), (0b100, -1.0, false), "set 2 to 1");
        assert_eq!(step(&l, 0b100, 5), (0b100, -1.0, false), "set 2 to 1 again");
        assert_eq!(step(&l, 0b101, 0), (0b100, -1.0, false), "set 0 to 0");
        assert_eq!(l.action_name(5), "set2=1");
        assert_eq!(l.action_name(6), "unlock");
        assert_eq!(l.decode_action(4), Some(LockAction::Set(2, false)));
        assert_eq!(l.encode_action(LockAction::Set(2, true)), Ok(5));
        assert!(l.encode_action(LockAction::Flip(0)).is_err());
        assert!(l.encode_action(LockAction::Set(3, true)).is_err());
    }

    #[test]
    fn state_and_action_counts() {
        for n in 1..=10 {
            let l = lock(n, &[(0, true)]);
            assert_eq!(l.n_states(), 1 << n);
            assert_eq!(l.n_actions(), n + 1);
            let mdp = l.tabular_mdp().unwrap();
            assert_eq!(mdp.n_states(), 1 << n);
            assert_eq!(mdp.n_outcomes(), (1 << n) * (n + 1));
            assert_eq!(mdp.start_states(), vec![0]);
        }
        let mut config = LockConfig::new(3, vec![]);
        config.start = LockStart::Uniform;
        let l = CombinationLock::new(&config).unwrap();
        assert_eq!(l.tabular_mdp().unwrap().start_states(), (0..8).collect::<Vec<_>>());
        let mut rng = rng_from_seed(5);
        let mut seen = [false; 8];
        for _ in 0..200 {
            seen[l.reset(&mut rng)] = true;
        }
        assert!(seen.iter().all(|&s| s));
    }

    #[test]
    fn value_iteration_needs_wrong_relevant_tumblers_plus_one_steps() {
        let mut rng = rng_from_seed(11);
        for (n, k) in [(1, 1), (3, 2), (5, 3), (6, 0), (6, 6)] {
            for actions in [LockActions::Flip, LockActions::Set] {
                let mut config = LockConfig::random(n, k, &mut rng).unwrap();
                config.actions = actions;
                let l = CombinationLock::new(&config).unwrap();
                let mdp = l.tabular_mdp().unwrap();
                for gamma in [1.0, 0.9] {
                    let gamma = Discount::new(gamma).unwrap();
                    let v = value_iteration(&mdp, &ValueIterationConfig::new(gamma)).unwrap().values;
                    let policy = greedy_policy(&mdp, &v, gamma).unwrap();
                    for s in 0..l.n_states() {
                        assert!((v[s] - l.optimal_value(s, gamma)).abs() < 1e-8, "n {n} state {s}");
                        assert_eq!(policy.action(s), l.optimal_action(s), "n {n} state {s}");
                        // Following the greedy policy opens the lock in exactly n_wrong + 1 steps.
                        let (mut state, mut steps) = (s, 0);
                        loop {
                            let (next, _, terminal) = step(&l, state, policy.action(state));
                            steps += 1;
                            if terminal {
                                break;
                            }
                            state = next;
                            assert!(steps <= n + 1);
                        }
                        assert_eq!(steps, l.optimal_steps(s));
                    }
                }
            }
        }
        // With gamma = 1 from all-zero: -(wrong) + 100.
        let l = CombinationLock::new(&LockConfig::all_ones(5, 3).unwrap()).unwrap();
        assert_eq!(l.optimal_value(0, Discount::new(1.0).unwrap()), 97.0);
        assert_eq!(l.optimal_steps(0), 4);
    }

    #[test]
    fn the_object_view_exposes_the_tumbler_bits() {
        let l = lock(5, &[(4, true)]);
        assert_eq!(l.attribute_names().len(), 5);
        assert_eq!(l.term_names()[2], "tumbler_is_1(2)");
        assert_eq!(l.attributes(0b10010), vec![0, 1, 0, 0, 1]);
        assert_eq!(l.terms(0b10010), 0b10010);
        for s in 0..32 {
            assert_eq!(l.state_from_attributes(&l.attributes(s)), Some(s));
        }
        assert_eq!(l.state_from_attributes(&[0, 1, 2, 0, 0]), None);
        assert_eq!(l.state_from_attributes(&[0, 1]), None);
        assert!(l.attributes(32).is_empty());
        assert_eq!(l.terms(32), 0);
        assert_eq!(l.state_label(0b10010).unwrap(), "tumblers=01001 open");
        assert_eq!(l.state_label(0).unwrap(), "tumblers=00000");
        assert!(l.state_label(32).is_err());
        assert_eq!(l.encode(&[false, true, false, false, true]).unwrap(), 0b10010);
        assert!(l.encode(&[true]).is_err());
    }

    #[test]
    fn bad_locks_are_errors() {
        assert_eq!(CombinationLock::new(&LockConfig::new(0, vec![])).unwrap_err(), LockError::NoTumblers);
        assert_eq!(LockConfig::all_ones(0, 0).unwrap_err(), LockError::NoTumblers);
        assert_eq!(
            LockConfig::all_ones(3, 4).unwrap_err(),
            LockError::TooManyRelevant { n_relevant: 4, n_tumblers: 3 }
        );
        assert!(LockConfig::random(3, 4, &mut rng_from_seed(0)).is_err());
        assert_eq!(
            CombinationLock::new(&LockConfig::new(3, vec![(0, true), (1, true), (2, true), (0, false)])).unwrap_err(),
            LockError::TooManyRelevant { n_relevant: 4, n_tumblers: 3 }
        );
        assert_eq!(
            CombinationLock::new(&LockConfig::new(3, vec![(3, true)])).unwrap_err(),
            LockError::TumblerOutOfRange { tumbler: 3, n_tumblers: 3 }
        );
        assert_eq!(
            CombinationLock::new(&LockConfig::new(3, vec![(1, true), (1, false)])).unwrap_err(),
            LockError::DuplicateTumbler(1)
        );
        assert!(matches!(
            CombinationLock::new(&LockConfig::new(25, vec![])).unwrap_err(),
            LockError::TooManyTumblers { n_tumblers: 25, max: 24 }
        ));
        for (unlock, step) in [(f64::NAN, -1.0), (-5.0, -1.0), (100.0, 1.0), (100.0, f64::INFINITY)] {
            let mut config = LockConfig::new(3, vec![]);
            config.unlock_reward = unlock;
            config.step_reward = step;
            assert!(matches!(CombinationLock::new(&config), Err(LockError::BadReward { .. })));
        }
        let big = CombinationLock::new(&LockConfig::all_ones(21, 21).unwrap()).unwrap();
        assert!(matches!(big.tabular_mdp(), Err(LockError::TooLargeForTable { n_tumblers: 21, max: 20 })));
        let l = lock(3, &[]);
        assert!(l.outcome(8, 0).is_err());
        assert!(l.outcome(0, 4).is_err());
        assert!(l.outcome(7, 3).unwrap().terminal, "an empty combination always opens");
        let message = LockError::TooManyRelevant { n_relevant: 4, n_tumblers: 3 }.to_string();
        assert!(message.contains("at most"), "{message}");
    }

    #[test]
    fn a_large_lock_steps_without_a_table() {
        let l = CombinationLock::new(&LockConfig::all_ones(24, 24).unwrap()).unwrap();
        assert_eq!(l.n_states(), 1 << 24);
        let mut state = 0;
        for i in 0..24 {
            state = step(&l, state, i).0;
        }
        assert_eq!(step(&l, state, l.unlock_action()), (state, 100.0, true));
    }
}
