//! The highway driving domain of thesis section 4.2.1 (after Abbeel and Ng 2004; Syed et al.
//! 2008): a car at constant speed on a three-lane road between two off-road strips, with `N`
//! oncoming cars, where an instructor teaches it to drive safely (chapter 4).
//!
//! [`Highway`] is a pure [`Environment`], gives its [`TabularMdp`] for exact planning, a
//! [`FeatureView`] (collision, off-road left, off-road right, lane) that the instructed learners
//! use to carry a human reward over to unseen states, and a text render. Its neighbours: the
//! instruction loop (`help_mdp::instruction`) that counts [`Highway::is_collision`]s, and the
//! simulated instructors of help-teach that judge actions by this module's reward.
//!
//! # The world
//! Five columns: 0 off-road left, 1-3 the three lanes, 4 off-road right; `n_rows` visible rows
//! (default 5), row 0 at the top. The agent drives in the bottom row (`n_rows - 1`) and moves
//! one column per step: actions 0 left, 1 stay, 2 right (left in column 0 and right in column 4
//! leave it where it is). Cars drive in the lanes only; every step each car comes down one row,
//! and a car leaving the bottom row re-enters at the top (row 0) in a lane drawn uniformly at
//! random. Because all cars move at the same speed, cars that start in different rows stay in
//! different rows forever: at most one car is in any row, so a collision can always be avoided
//! and at most one car re-enters per step (3 equally likely outcomes, else 1).
//!
//! # The reward: the instructor's goal
//! The reward of a step is read off the state it leads to and the action taken; it states
//! the goal of thesis section 4.2.1 (drive safely, stay on the road, keep lane discipline), and
//! the simulated instructors judge actions by the optimal values of this same reward:
//! - collision (a car in the agent's cell after the step): -10 ([`HighwayRewards::collision`]);
//! - off-road (the agent in column 0 or 4 after the step): -5 per step ([`HighwayRewards::off_road`]);
//! - lane discipline: -1 for every change of column ([`HighwayRewards::lane_change`]);
//! - otherwise 0.
//!
//! So staying in lane is optimal until a car comes, the car must be dodged (one lane change is
//! cheaper than a collision), and leaving the road is never optimal. The task is continuing (no
//! terminal state); use a discount below 1 (0.9 to 0.95).
//!
//! # The state encoding
//! A state is the agent's column, the set of rows holding a car (sorted increasingly) and each
//! of those cars' lane (0-2), in row order. Cars are interchangeable, so this canonical form
//! counts every traffic situation once. The index is
//! `(column * C(n_rows, N) + rank(rows)) * 3^N + sum_i lane_i * 3^i`, with `rank` the
//! lexicographic rank of the row set and car `i` the one in the `i`-th lowest row. There are
//! `5 * C(n_rows, N) * 3^N` states: with 5 rows, 75 (N = 1), 450 (N = 2), 1,350 (N = 3),
//! 2,025 (N = 4). Episodes start with the agent in the middle lane (column 2) and the cars in
//! any situation that is not already a collision, uniformly.

use help_mdp::instruction::CollisionTest;
use help_mdp::{Environment, FeatureView, Rng, TabularMdp, TabularMdpBuilder, Transition};
use rand::Rng as _;
use std::sync::Arc;

/// Number of highway actions.
pub const N_ACTIONS: usize = 3;
/// The action names, by index.
pub const ACTION_NAMES: [&str; N_ACTIONS] = ["left", "stay", "right"];
/// Columns: off-road, three lanes, off-road.
pub const N_COLUMNS: usize = 5;
/// Lanes cars drive in (columns 1 to 3).
pub const N_LANES: usize = 3;
/// The column the agent starts in (the middle lane).
pub const START_COLUMN: usize = 2;
/// The most cars supported.
pub const MAX_CARS: usize = 4;
/// The most visible rows supported.
pub const MAX_ROWS: usize = 10;
/// The most states a highway may have (the tabular MDP must stay small enough to solve exactly).
pub const MAX_N_STATES: usize = 50_000;
/// The names of the features of [`FeatureView::features`], in order.
pub const FEATURE_NAMES: [&str; 4] = ["collision", "off_road_left", "off_road_right", "lane"];

/// What can go wrong when building a highway or naming one of its states.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum HighwayError {
    /// The number of cars is 0, above [`MAX_CARS`], or above the number of rows.
    #[error("n_cars = {n_cars} is not supported: use 1 to {max} oncoming cars (at most one per visible row)")]
    BadCars {
        /// Cars asked for.
        n_cars: usize,
        /// The most allowed here.
        max: usize,
    },
    /// The number of rows is below 2 or above [`MAX_ROWS`].
    #[error("n_rows = {0} is not supported: use 2 to 10 visible rows (5 is the default)")]
    BadRows(usize),
    /// The state space would be too large to enumerate.
    #[error(
        "{n_cars} cars on {n_rows} rows make {n_states} states, more than the {max} supported: use fewer cars or rows"
    )]
    TooLarge {
        /// Cars.
        n_cars: usize,
        /// Rows.
        n_rows: usize,
        /// States it would have.
        n_states: usize,
        /// The largest supported.
        max: usize,
    },
    /// A reward is NaN or infinite.
    #[error("the {which} reward is {value}: rewards must be finite numbers")]
    NonFiniteReward {
        /// Which reward.
        which: &'static str,
        /// Its value.
        value: f64,
    },
    /// A state index is outside `0..n_states`.
    #[error("state {state} is out of range: this highway has {n_states} states; valid states are 0 to {}", .n_states.saturating_sub(1))]
    StateOutOfRange {
        /// The offending index.
        state: usize,
        /// Number of states.
        n_states: usize,
    },
    /// A [`HighwayState`] that is not a valid situation.
    #[error("{problem}: give the agent's column (0-4) and one (row, lane) per car, rows distinct and below n_rows, lanes 0-2")]
    BadState {
        /// What is wrong.
        problem: String,
    },
}

/// The rewards of the instructor's goal (module doc). Defaults: collision -10, off-road -5,
/// lane change -1.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HighwayRewards {
    /// Added when a car is in the agent's cell after the step.
    pub collision: f64,
    /// Added when the agent is off the road after the step.
    pub off_road: f64,
    /// Added when the action changed the agent's column.
    pub lane_change: f64,
}

impl Default for HighwayRewards {
    fn default() -> Self {
        Self { collision: -10.0, off_road: -5.0, lane_change: -1.0 }
    }
}

/// One car: its row (0 at the top) and lane (0-2, i.e. columns 1-3).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct Car {
    /// Row, 0 at the top.
    pub row: usize,
    /// Lane, 0 (left) to 2 (right).
    pub lane: usize,
}

/// A highway state in its parts; [`Highway::encode`] and [`Highway::decode`] convert.
#[derive(Debug, Clone, PartialEq, Eq, Hash)]
pub struct HighwayState {
    /// The agent's column, 0 (off-road left) to 4 (off-road right).
    pub column: usize,
    /// The cars, sorted by row (distinct rows).
    pub cars: Vec<Car>,
}

/// The highway domain (see the module doc).
#[derive(Debug, Clone)]
pub struct Highway {
    n_cars: usize,
    n_rows: usize,
    rewards: HighwayRewards,
    /// Every set of `n_cars` distinct rows, sorted, in rank order.
    row_sets: Vec<Vec<usize>>,
    /// `rank_of_mask[bitmask of rows]` = the rank of that set (only sets of `n_cars` rows).
    rank_of_mask: Vec<u32>,
    lane_codes: usize,
    n_states: usize,
    start_states: Vec<usize>,
}

impl Highway {
    /// `n_cars` oncoming cars (1 to 4) on 5 visible rows with the default rewards.
    pub fn new(n_cars: usize) -> Result<Self, HighwayError> {
        Self::with_rows(n_cars, 5, HighwayRewards::default())
    }

    /// Any supported number of cars and rows (2 to 10, at least as many as cars) and rewards.
    pub fn with_rows(n_cars: usize, n_rows: usize, rewards: HighwayRewards) -> Result<Self, HighwayError> {
        if !(2..=MAX_ROWS).contains(&n_rows) {
            return Err(HighwayError::BadRows(n_rows));
        }
        if n_cars == 0 || n_cars > MAX_CARS.min(n_rows) {
            return Err(HighwayError::BadCars { n_cars, max: MAX_CARS.min(n_rows) });
        }
        for (which, value) in
            [("collision", rewards.collision), ("off_road", rewards.off_road), ("lane_change", rewards.lane_change)]
        {
            if !value.is_finite() {
                return Err(HighwayError::NonFiniteReward { which, value });
            }
        }
        let mut row_sets = Vec::new();
        let mut rank_of_mask = vec![u32::MAX; 1 << n_rows];
        for mask in 0usize..(1 << n_rows) {
            if mask.count_ones() as usize == n_cars {
                row_sets.push((0..n_rows).filter(|r| mask & (1 << r) != 0).collect::<Vec<_>>());
            }
        }
        row_sets.sort();
        for (rank, rows) in row_sets.iter().enumerate() {
            rank_of_mask[rows.iter().map(|r| 1usize << r).sum::<usize>()] = rank as u32;
        }
        let lane_codes = N_LANES.pow(n_cars as u32);
        let n_states = N_COLUMNS * row_sets.len() * lane_codes;
        if n_states > MAX_N_STATES {
            return Err(HighwayError::TooLarge { n_cars, n_rows, n_states, max: MAX_N_STATES });
        }
        let mut highway =
            Self { n_cars, n_rows, rewards, row_sets, rank_of_mask, lane_codes, n_states, start_states: Vec::new() };
        highway.start_states = (0..n_states)
            .filter(|&s| s / highway.per_column() == START_COLUMN && !highway.is_collision_state(s))
            .collect();
        Ok(highway)
    }

    /// Number of oncoming cars.
    pub fn n_cars(&self) -> usize {
        self.n_cars
    }

    /// Number of visible rows (the agent drives in the last).
    pub fn n_rows(&self) -> usize {
        self.n_rows
    }

    /// The rewards.
    pub fn rewards(&self) -> HighwayRewards {
        self.rewards
    }

    /// The start states (agent in the middle lane, no collision), increasing.
    pub fn start_states(&self) -> &[usize] {
        &self.start_states
    }

    /// The largest reward of any step (0 with the default rewards), for R-Max's Rmax.
    pub fn max_reward(&self) -> f64 {
        let r = self.rewards;
        [0.0, r.collision, r.off_road, r.lane_change, r.collision + r.lane_change, r.off_road + r.lane_change]
            .into_iter()
            .fold(f64::NEG_INFINITY, f64::max)
    }

    /// The smallest reward of any step (-11 with the default rewards).
    pub fn min_reward(&self) -> f64 {
        let r = self.rewards;
        [0.0, r.collision, r.off_road, r.lane_change, r.collision + r.lane_change, r.off_road + r.lane_change]
            .into_iter()
            .fold(f64::INFINITY, f64::min)
    }

    fn per_column(&self) -> usize {
        self.row_sets.len() * self.lane_codes
    }

    /// The index of a state. Cars may be given in any order.
    pub fn encode(&self, state: &HighwayState) -> Result<usize, HighwayError> {
        let bad = |problem: String| Err(HighwayError::BadState { problem });
        if state.column >= N_COLUMNS {
            return bad(format!("column {} is not 0-4", state.column));
        }
        if state.cars.len() != self.n_cars {
            return bad(format!("{} cars given on a highway with {}", state.cars.len(), self.n_cars));
        }
        let mut cars = state.cars.clone();
        cars.sort();
        let mut mask = 0usize;
        for car in &cars {
            if car.row >= self.n_rows || car.lane >= N_LANES {
                return bad(format!("car at row {}, lane {} is off the road", car.row, car.lane));
            }
            if mask & (1 << car.row) != 0 {
                return bad(format!("two cars in row {}", car.row));
            }
            mask |= 1 << car.row;
        }
        Ok(self.encode_parts(state.column, mask, cars.iter().map(|c| c.lane)))
    }

    fn encode_parts(&self, column: usize, row_mask: usize, lanes_in_row_order: impl Iterator<Item = usize>) -> usize {
        let rank = self.rank_of_mask[row_mask] as usize;
        let mut code = 0;
        let mut weight = 1;
        for lane in lanes_in_row_order {
            code += lane * weight;
            weight *= N_LANES;
        }
        (column * self.row_sets.len() + rank) * self.lane_codes + code
    }

    /// The parts of a state index.
    pub fn decode(&self, state: usize) -> Result<HighwayState, HighwayError> {
        if state >= self.n_states {
            return Err(HighwayError::StateOutOfRange { state, n_states: self.n_states });
        }
        Ok(self.decode_unchecked(state))
    }

    fn decode_unchecked(&self, state: usize) -> HighwayState {
        let mut code = state % self.lane_codes;
        let rest = state / self.lane_codes;
        let rows = &self.row_sets[rest % self.row_sets.len()];
        let column = rest / self.row_sets.len();
        let cars = rows
            .iter()
            .map(|&row| {
                let lane = code % N_LANES;
                code /= N_LANES;
                Car { row, lane }
            })
            .collect();
        HighwayState { column, cars }
    }

    /// Whether a car is in the agent's cell in `state` (out-of-range states are not collisions).
    pub fn is_collision_state(&self, state: usize) -> bool {
        if state >= self.n_states {
            return false;
        }
        let s = self.decode_unchecked(state);
        s.cars.iter().any(|c| c.row + 1 == self.n_rows && c.lane + 1 == s.column)
    }

    /// Whether a transition ended in a collision (what the instruction loop counts).
    pub fn is_collision(&self, transition: &Transition) -> bool {
        self.is_collision_state(transition.next_state)
    }

    /// [`Highway::is_collision`] as the instruction loop's collision test.
    pub fn collision_test(&self) -> CollisionTest {
        let highway = self.clone();
        Arc::new(move |t: &Transition| highway.is_collision(t))
    }

    /// The agent's column after `action` in `column`.
    fn moved(column: usize, action: usize) -> usize {
        match action {
            0 => column.saturating_sub(1),
            2 => (column + 1).min(N_COLUMNS - 1),
            _ => column,
        }
    }

    /// The possible results of `action` in `state`: `(probability, next_state, reward)`, one
    /// per lane of a re-entering car (or one if none re-enters).
    pub fn outcomes(&self, state: usize, action: usize) -> Result<Vec<(f64, usize, f64)>, HighwayError> {
        if state >= self.n_states {
            return Err(HighwayError::StateOutOfRange { state, n_states: self.n_states });
        }
        if action >= N_ACTIONS {
            return Err(HighwayError::BadState {
                problem: format!("action {action} is not 0 (left), 1 (stay) or 2 (right)"),
            });
        }
        let s = self.decode_unchecked(state);
        let column = Self::moved(s.column, action);
        let leaving = s.cars.iter().any(|c| c.row + 1 == self.n_rows);
        if !leaving {
            let next = self.advance(&s, column, None);
            return Ok(vec![(1.0, next, self.reward(s.column, next))]);
        }
        Ok((0..N_LANES)
            .map(|lane| {
                let next = self.advance(&s, column, Some(lane));
                (1.0 / N_LANES as f64, next, self.reward(s.column, next))
            })
            .collect())
    }

    /// The state after every car comes down a row (the one leaving re-enters at row 0 in
    /// `entry_lane`) with the agent in `column`.
    fn advance(&self, s: &HighwayState, column: usize, entry_lane: Option<usize>) -> usize {
        let mut mask = 0usize;
        // Cars sorted by row: a re-entering car moves from last to first.
        let mut lanes = [0usize; MAX_CARS];
        let mut n = 0;
        if let Some(lane) = entry_lane {
            mask |= 1;
            lanes[0] = lane;
            n = 1;
        }
        for car in &s.cars {
            if car.row + 1 < self.n_rows {
                mask |= 1 << (car.row + 1);
                lanes[n] = car.lane;
                n += 1;
            }
        }
        self.encode_parts(column, mask, lanes[..n].iter().copied())
    }

    /// The reward of arriving in `next` from column `from` (module doc).
    fn reward(&self, from: usize, next: usize) -> f64 {
        let column = next / self.per_column();
        let mut reward = 0.0;
        if self.is_collision_state(next) {
            reward += self.rewards.collision;
        }
        if column == 0 || column == N_COLUMNS - 1 {
            reward += self.rewards.off_road;
        }
        if column != from {
            reward += self.rewards.lane_change;
        }
        reward
    }

    /// The whole domain as a checked tabular MDP, starting uniformly in [`Highway::start_states`].
    pub fn tabular_mdp(&self) -> TabularMdp {
        let mut builder = TabularMdpBuilder::new(self.n_states, N_ACTIONS);
        for state in 0..self.n_states {
            for action in 0..N_ACTIONS {
                for (p, next, reward) in self.outcomes(state, action).expect("indices in range") {
                    builder.outcome(state, action, p, next, reward, false).expect("indices in range");
                }
            }
        }
        builder.uniform_start(&self.start_states);
        builder.build().expect("the highway's outcomes form a valid MDP")
    }

    /// A one-line label, e.g. `agent=2 cars=(1,0) (3,2)` (cars as `(row,lane)`).
    pub fn state_label(&self, state: usize) -> Result<String, HighwayError> {
        let s = self.decode(state)?;
        let cars: Vec<String> = s.cars.iter().map(|c| format!("({},{})", c.row, c.lane)).collect();
        Ok(format!("agent={} cars={}", s.column, cars.join(" ")))
    }

    /// The road as text, one line per row, top first: `#` off-road, `.` empty lane, `v` an
    /// oncoming car, `A` the agent, `X` a collision.
    pub fn render(&self, state: usize) -> Result<String, HighwayError> {
        let s = self.decode(state)?;
        let mut out = String::with_capacity((N_COLUMNS + 1) * self.n_rows);
        for row in 0..self.n_rows {
            for column in 0..N_COLUMNS {
                let car = s.cars.iter().any(|c| c.row == row && c.lane + 1 == column);
                let agent = row + 1 == self.n_rows && column == s.column;
                out.push(match (agent, car) {
                    (true, true) => 'X',
                    (true, false) => 'A',
                    (false, true) => 'v',
                    _ if column == 0 || column == N_COLUMNS - 1 => '#',
                    _ => '.',
                });
            }
            out.push('\n');
        }
        Ok(out)
    }
}

impl Environment for Highway {
    fn n_states(&self) -> usize {
        self.n_states
    }

    fn n_actions(&self) -> usize {
        N_ACTIONS
    }

    /// A start state drawn uniformly from [`Highway::start_states`].
    fn reset(&self, rng: &mut Rng) -> usize {
        self.start_states[rng.gen_range(0..self.start_states.len())]
    }

    /// Moves the agent and the cars; a car leaving the bottom re-enters in a lane drawn from
    /// `rng`. Indices must be in range (see [`Environment::check`]).
    fn step(&self, state: usize, action: usize, rng: &mut Rng) -> Transition {
        debug_assert!(state < self.n_states && action < N_ACTIONS);
        let s = self.decode_unchecked(state);
        let column = Self::moved(s.column, action);
        let leaving = s.cars.iter().any(|c| c.row + 1 == self.n_rows);
        let entry_lane = leaving.then(|| rng.gen_range(0..N_LANES));
        let next_state = self.advance(&s, column, entry_lane);
        Transition { state, action, reward: self.reward(s.column, next_state), next_state, terminal: false }
    }

    fn action_name(&self, action: usize) -> String {
        ACTION_NAMES.get(action).map_or_else(|| format!("a{action}"), |n| n.to_string())
    }
}

impl FeatureView for Highway {
    fn feature_names(&self) -> Vec<String> {
        FEATURE_NAMES.iter().map(|n| n.to_string()).collect()
    }

    /// `[collision, off_road_left, off_road_right, lane]`, the lane being the agent's column 0-4.
    fn features(&self, state: usize) -> Vec<i64> {
        let column = state / self.per_column();
        vec![
            i64::from(self.is_collision_state(state)),
            i64::from(column == 0),
            i64::from(column == N_COLUMNS - 1),
            column as i64,
        ]
    }

    /// 10: collision or not, times the agent's column (the off-road features follow from it).
    fn n_configurations(&self) -> usize {
        2 * N_COLUMNS
    }

    fn configuration(&self, state: usize) -> usize {
        usize::from(self.is_collision_state(state)) * N_COLUMNS + state / self.per_column()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use help_mdp::{rng_from_seed, value_iteration, Discount, FeatureTable, ValueIterationConfig};

    fn state(h: &Highway, column: usize, cars: &[(usize, usize)]) -> usize {
        h.encode(&HighwayState { column, cars: cars.iter().map(|&(row, lane)| Car { row, lane }).collect() }).unwrap()
    }

    #[test]
    fn state_counts_match_the_formula() {
        for (n, expected) in [(1, 75), (2, 450), (3, 1350), (4, 2025)] {
            let h = Highway::new(n).unwrap();
            assert_eq!(h.n_states(), expected, "{n} cars");
            assert_eq!(h.tabular_mdp().n_states(), expected);
        }
        // N = 2, 5 rows: 90 traffic situations, minus the 12 with a car beside the agent's
        // middle lane in the bottom row.
        assert_eq!(Highway::new(2).unwrap().start_states().len(), 90 - 12);
        assert_eq!(Highway::with_rows(3, 6, HighwayRewards::default()).unwrap().n_states(), 5 * 20 * 27);
    }

    #[test]
    fn bad_sizes_and_rewards_are_errors() {
        assert_eq!(Highway::new(0).unwrap_err(), HighwayError::BadCars { n_cars: 0, max: 4 });
        assert!(matches!(Highway::new(5), Err(HighwayError::BadCars { n_cars: 5, .. })));
        assert!(matches!(Highway::with_rows(3, 2, HighwayRewards::default()), Err(HighwayError::BadCars { .. })));
        assert!(matches!(Highway::with_rows(1, 1, HighwayRewards::default()), Err(HighwayError::BadRows(1))));
        assert!(matches!(Highway::with_rows(1, 11, HighwayRewards::default()), Err(HighwayError::BadRows(11))));
        assert!(matches!(Highway::with_rows(4, 10, HighwayRewards::default()), Err(HighwayError::TooLarge { .. })));
        let nan = HighwayRewards { collision: f64::NAN, ..HighwayRewards::default() };
        assert!(matches!(Highway::with_rows(1, 5, nan), Err(HighwayError::NonFiniteReward { which: "collision", .. })));
        let h = Highway::new(2).unwrap();
        assert!(h.decode(450).is_err());
        assert!(h.outcomes(0, 3).is_err());
        assert!(h
            .encode(&HighwayState { column: 5, cars: vec![Car { row: 0, lane: 0 }, Car { row: 1, lane: 0 }] })
            .is_err());
        assert!(h
            .encode(&HighwayState { column: 2, cars: vec![Car { row: 1, lane: 0 }, Car { row: 1, lane: 2 }] })
            .is_err());
        assert!(h.encode(&HighwayState { column: 2, cars: vec![Car { row: 1, lane: 0 }] }).is_err());
        assert!(h.render(9999).is_err());
    }

    #[test]
    fn encoding_round_trips_and_ignores_car_order() {
        for n in 1..=4 {
            let h = Highway::new(n).unwrap();
            for s in 0..h.n_states() {
                assert_eq!(h.encode(&h.decode(s).unwrap()).unwrap(), s);
            }
        }
        let h = Highway::new(2).unwrap();
        assert_eq!(state(&h, 1, &[(3, 2), (0, 1)]), state(&h, 1, &[(0, 1), (3, 2)]));
    }

    #[test]
    fn cars_come_down_one_row_a_step() {
        let h = Highway::new(2).unwrap();
        let s = state(&h, 2, &[(0, 0), (2, 2)]);
        let t = h.step(s, 1, &mut rng_from_seed(0));
        assert_eq!(t.next_state, state(&h, 2, &[(1, 0), (3, 2)]));
        assert_eq!(t.reward, 0.0);
        assert_eq!(h.outcomes(s, 1).unwrap(), vec![(1.0, t.next_state, 0.0)]);
    }

    #[test]
    fn a_car_leaving_the_bottom_reenters_at_the_top_in_a_random_lane() {
        let h = Highway::new(2).unwrap();
        let s = state(&h, 2, &[(1, 1), (4, 0)]);
        let outcomes = h.outcomes(s, 1).unwrap();
        let expected: Vec<usize> = (0..3).map(|lane| state(&h, 2, &[(0, lane), (2, 1)])).collect();
        assert_eq!(outcomes.iter().map(|o| o.1).collect::<Vec<_>>(), expected);
        assert!(outcomes.iter().all(|o| (o.0 - 1.0 / 3.0).abs() < 1e-12));
        let mut rng = rng_from_seed(4);
        let mut counts = [0usize; 3];
        for _ in 0..3000 {
            let next = h.step(s, 1, &mut rng).next_state;
            counts[expected.iter().position(|&e| e == next).unwrap()] += 1;
        }
        assert!(counts.iter().all(|&c| (900..1100).contains(&c)), "{counts:?}");
    }

    #[test]
    fn collisions_off_road_and_lane_changes_are_rewarded_as_documented() {
        let h = Highway::new(1).unwrap();
        let mut rng = rng_from_seed(0);
        // A car in the middle lane one row above the agent: staying collides.
        let s = state(&h, 2, &[(3, 1)]);
        let stay = h.step(s, 1, &mut rng);
        assert_eq!(stay.reward, -10.0);
        assert!(h.is_collision(&stay));
        assert_eq!(h.render(stay.next_state).unwrap(), "#...#\n#...#\n#...#\n#...#\n#.X.#\n");
        // Dodging left costs the lane change only.
        let left = h.step(s, 0, &mut rng);
        assert_eq!(left.reward, -1.0);
        assert!(!h.is_collision(&left));
        assert_eq!(h.render(left.next_state).unwrap(), "#...#\n#...#\n#...#\n#...#\n#Av.#\n");
        // Moving into a car's lane as it arrives collides too.
        let beside = state(&h, 1, &[(3, 1)]);
        assert_eq!(h.step(beside, 2, &mut rng).reward, -11.0);
        // Off-road: -5 per step there, plus -1 for the move onto it.
        let edge = state(&h, 1, &[(0, 0)]);
        assert_eq!(h.step(edge, 0, &mut rng).reward, -6.0);
        let off = state(&h, 0, &[(0, 0)]);
        assert_eq!(h.step(off, 0, &mut rng).reward, -5.0, "left at the edge stays off-road, no lane change");
        assert_eq!(h.step(off, 2, &mut rng).reward, -1.0, "back on the road");
        assert_eq!((h.max_reward(), h.min_reward()), (0.0, -11.0));
    }

    #[test]
    fn features_name_collision_off_road_and_lane() {
        let h = Highway::new(1).unwrap();
        let crash = state(&h, 3, &[(4, 2)]);
        assert_eq!(h.features(crash), vec![1, 0, 0, 3]);
        assert_eq!(h.configuration(crash), 5 + 3);
        let off = state(&h, 4, &[(0, 0)]);
        assert_eq!(h.features(off), vec![0, 0, 1, 4]);
        assert_eq!(h.features(state(&h, 0, &[(2, 1)])), vec![0, 1, 0, 0]);
        // Same features, different traffic: same configuration.
        assert_eq!(h.configuration(state(&h, 2, &[(0, 0)])), h.configuration(state(&h, 2, &[(1, 2)])));
        let table = FeatureTable::from_view(&h, h.n_states()).unwrap();
        assert_eq!(table.n_configurations(), 10);
        assert_eq!(h.feature_names(), FEATURE_NAMES.map(String::from).to_vec());
    }

    #[test]
    fn value_iteration_converges_and_the_optimal_driver_never_crashes() {
        let gamma = Discount::new(0.95).unwrap();
        for n in 1..=3 {
            let h = Highway::new(n).unwrap();
            let mdp = h.tabular_mdp();
            let v = value_iteration(&mdp, &ValueIterationConfig::new(gamma)).unwrap();
            // From a start state it is never worth more than 0 nor as bad as one collision: at
            // most one car per row, so a dodge (-1) is always possible.
            for &s in h.start_states() {
                assert!(v.values[s] <= 1e-9 && v.values[s] > -10.0, "{n} cars, state {s}: {}", v.values[s]);
            }
            let policy = help_mdp::greedy_policy(&mdp, &v.values, gamma).unwrap();
            let mut rng = rng_from_seed(n as u64);
            let mut s = h.reset(&mut rng);
            for _ in 0..2000 {
                let t = h.step(s, policy.action(s), &mut rng);
                assert!(
                    t.reward > -5.0,
                    "{n} cars: the optimal policy crashed or left the road at {}",
                    h.state_label(s).unwrap()
                );
                s = t.next_state;
            }
        }
    }

    #[test]
    fn labels_and_renders() {
        let h = Highway::new(2).unwrap();
        let s = state(&h, 2, &[(1, 0), (3, 2)]);
        assert_eq!(h.state_label(s).unwrap(), "agent=2 cars=(1,0) (3,2)");
        assert_eq!(h.render(s).unwrap(), "#...#\n#v..#\n#...#\n#..v#\n#.A.#\n");
        assert_eq!(h.action_name(0), "left");
        assert_eq!(h.action_name(7), "a7");
    }

    /// What the chapter-4 experiments' accuracy epsilon = 0.2 rests on (highway-learners' notes):
    /// on the two-car highway at gamma = 0.95 the start states' optimal values spread over 1.46,
    /// the smallest gap between a state's best and second-best action is 0.05, and an exact
    /// planner on a model estimated from m = 10 samples of every pair (what R-Max with m = 10
    /// knows once it has tried everything) loses more than 0.001 on some start state in every
    /// one of 10 draws, and at most 0.2 in at least 8 of them.
    #[test]
    fn an_exact_planner_on_ten_samples_a_pair_meets_epsilon_two_tenths_but_not_a_thousandth() {
        use help_mdp::{evaluate_policy, greedy_policy, q_values};
        let h = Highway::new(2).unwrap();
        let mdp = h.tabular_mdp();
        let gamma = Discount::new(0.95).unwrap();
        let v = value_iteration(&mdp, &ValueIterationConfig::new(gamma)).unwrap().values;
        let q = q_values(&mdp, &v, gamma).unwrap();
        let starts = h.start_states();
        let (lo, hi) = starts.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &s| (a.min(v[s]), b.max(v[s])));
        assert!((lo + 3.2096).abs() < 1e-3 && (hi + 1.7447).abs() < 1e-3, "V* on the starts from {lo} to {hi}");
        let smallest_gap = q
            .chunks(N_ACTIONS)
            .map(|row| {
                let mut row = row.to_vec();
                row.sort_by(|a, b| b.total_cmp(a));
                row[0] - row[1]
            })
            .filter(|&gap| gap > 1e-9)
            .fold(f64::INFINITY, f64::min);
        assert!((smallest_gap - 0.05).abs() < 1e-9, "smallest gap {smallest_gap}");
        let m = 10;
        let losses: Vec<f64> = (0..10)
            .map(|draw| {
                let mut rng = rng_from_seed(draw);
                let mut model = TabularMdpBuilder::new(mdp.n_states(), N_ACTIONS);
                for s in 0..mdp.n_states() {
                    for a in 0..N_ACTIONS {
                        let mut seen: Vec<(usize, f64, usize)> = Vec::new();
                        for _ in 0..m {
                            let t = h.step(s, a, &mut rng);
                            match seen.iter_mut().find(|o| o.0 == t.next_state) {
                                Some(o) => o.2 += 1,
                                None => seen.push((t.next_state, t.reward, 1)),
                            }
                        }
                        for (next, reward, count) in seen {
                            model.outcome(s, a, count as f64 / m as f64, next, reward, false).unwrap();
                        }
                    }
                }
                model.uniform_start(starts);
                let model = model.build().unwrap();
                let planned = value_iteration(&model, &ValueIterationConfig::new(gamma)).unwrap().values;
                let policy = greedy_policy(&model, &planned, gamma).unwrap();
                let values = evaluate_policy(&mdp, &policy, gamma).unwrap();
                starts.iter().map(|&s| v[s] - values[s]).fold(0.0, f64::max)
            })
            .collect();
        assert!(losses.iter().all(|&l| l > 1e-3), "{losses:?}");
        assert!(losses.iter().filter(|&&l| l <= 0.2).count() >= 8, "{losses:?}");
    }
}
