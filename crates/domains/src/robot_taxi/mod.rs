//! A simulated version of the thesis's Lego robot taxi (section 3.4.2): a robot on a
//! 40 x 40 inch table, its position in 8-inch cells (5 x 5) and its heading in 30-degree bins
//! (12), carrying a passenger (a Rubik's cube) between four stands in the corners.
//!
//! [`RobotTaxi`] is a pure, stochastic [`Environment`] over a discrete state and gives its
//! [`TabularMdp`] (6,000 states). Neighbours: `effects` (the robot-relative effects of actions
//! and the condition sets of the two learning settings, [`RobotTaxiSetting`]), `view` (the
//! OO-MDP view with the thesis's seven predicates, labels and a text render).
//!
//! # The model
//!
//! Coordinates are Cartesian: `x` east 0..5, `y` north 0..5; heading `h` in 0..12 points
//! `30 h` degrees counter-clockwise from east. A heading's *dominant direction* is the compass
//! direction nearest to it: east for h = 11, 0, 1; north for 2, 3, 4; west for 5, 6, 7; south
//! for 8, 9, 10. "Ahead", "left", "behind" and "right" are the dominant direction and its
//! rotations by 90, 180 and 270 degrees, and the wall predicates say whether the neighbouring
//! cell that way is off the table. Stands: R (0, 4), G (4, 4), Y (0, 0), B (4, 0).
//!
//! Actions and their noise (defaults of [`MotionNoise`]; a move towards a wall leaves the robot
//! where it is, as the table's rim stops it):
//! - 0 `forward`: one cell ahead with probability 0.8, no motion (wheel slip) 0.1, one cell to
//!   the left or to the right (drift) 0.05 each;
//! - 1 `backward`: the same with "behind" for "ahead";
//! - 2 `turn_left` by 75 degrees: the heading turns 2 bins (60 degrees) or 3 bins (90 degrees)
//!   with probability 0.5 each, so 75 on average; independently, with probability 0.2 the
//!   slight forward motion of the turn carries the robot into the cell ahead (ahead of its
//!   heading before the turn);
//! - 3 `turn_right`: the same, clockwise;
//! - 4 `pickup`: succeeds (the passenger is in the robot) exactly when `PassengerReachable`:
//!   the passenger waits in the cell ahead, where the gripper's forward nudge makes the touch
//!   sensor fire; otherwise nothing happens;
//! - 5 `dropoff`: with the passenger aboard in the destination's cell, delivers it (+1, the
//!   episode ends); otherwise nothing happens.
//!
//! Every step but the delivery costs -1. Episodes start uniformly over the robot's 300 poses
//! and the 12 (passenger stand, other destination stand) pairs: 3,600 start states.
//! The default motion noise is heading-independent in the robot's frame, so one effect
//! distribution per action describes the robot in open space (the thesis's "6 conditions");
//! [`MotionNoise::heading_slip`] adds a heading-dependent slip (off-axis headings veer and
//! turn short), so that those 6 conditions no longer fit the robot exactly.

mod effects;
#[cfg(test)]
mod tests;
mod view;

pub use effects::{Condition, Movement, PassengerEffect, RobotEffect, RobotTaxiSetting, N_EFFECTS};
pub use view::{
    ATTRIBUTE_NAMES, AT_DESTINATION, HAS_PASSENGER, PASSENGER_REACHABLE, TERM_NAMES, WALLS, WALL_BEHIND, WALL_IN_FRONT,
    WALL_TO_LEFT, WALL_TO_RIGHT,
};

use help_mdp::{Environment, Outcome, Rng, TabularMdp, Transition};
use rand::Rng as _;

/// Cells per side of the table (40 inches in 8-inch cells).
pub const GRID_SIZE: usize = 5;
/// Inches per cell side.
pub const CELL_INCHES: usize = 8;
/// Heading bins (30 degrees each).
pub const N_HEADINGS: usize = 12;
/// Degrees per heading bin.
pub const HEADING_DEGREES: usize = 30;
/// Number of stands (passenger and destination locations).
pub const N_STANDS: usize = 4;
/// The stands as `(name, x, y)`: the four corners of the table.
pub const STANDS: [(char, usize, usize); N_STANDS] = [('R', 0, 4), ('G', 4, 4), ('Y', 0, 0), ('B', 4, 0)];
/// Number of states: 25 cells x 12 headings x 5 passenger places x 4 destinations.
pub const N_STATES: usize = GRID_SIZE * GRID_SIZE * N_HEADINGS * (N_STANDS + 1) * N_STANDS;
/// Number of actions.
pub const N_ACTIONS: usize = 6;
/// Action names by index.
pub const ACTION_NAMES: [&str; N_ACTIONS] = ["forward", "backward", "turn_left", "turn_right", "pickup", "dropoff"];
/// Reward of every step but the delivery.
pub const STEP_REWARD: f64 = -1.0;
/// Reward of the delivery at the destination (the episode ends).
pub const DELIVERY_REWARD: f64 = 1.0;

/// A robot action.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum RobotAction {
    /// 0: drive one cell ahead (noisy).
    Forward,
    /// 1: drive one cell back (noisy).
    Backward,
    /// 2: turn left by about 75 degrees.
    TurnLeft,
    /// 3: turn right by about 75 degrees.
    TurnRight,
    /// 4: lower the gripper.
    Pickup,
    /// 5: raise the gripper.
    Dropoff,
}

impl RobotAction {
    /// All actions in index order.
    pub const ALL: [RobotAction; N_ACTIONS] = [
        RobotAction::Forward,
        RobotAction::Backward,
        RobotAction::TurnLeft,
        RobotAction::TurnRight,
        RobotAction::Pickup,
        RobotAction::Dropoff,
    ];

    /// The action's index.
    pub fn index(self) -> usize {
        self as usize
    }

    /// The action with this index, if `index < 6`.
    pub fn from_index(index: usize) -> Option<Self> {
        Self::ALL.get(index).copied()
    }

    /// The action's name.
    pub fn name(self) -> &'static str {
        ACTION_NAMES[self.index()]
    }
}

/// Where the passenger is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum RobotPassenger {
    /// Waiting at the stand with this index.
    AtStand(usize),
    /// Held by the robot's gripper.
    InRobot,
}

/// A robot-taxi state in its parts.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct RobotState {
    /// Cell column, 0 = west.
    pub x: usize,
    /// Cell row, 0 = south.
    pub y: usize,
    /// Heading bin: `30 * heading` degrees counter-clockwise from east.
    pub heading: usize,
    /// Where the passenger is.
    pub passenger: RobotPassenger,
    /// Index of the destination stand.
    pub destination: usize,
}

/// What can go wrong with robot-taxi parameters or states.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum RobotTaxiError {
    /// A noise probability outside [0, 1], or forward success and slip summing above 1.
    #[error("motion noise {name} = {value} is invalid: {expected}")]
    BadNoise {
        /// Which parameter.
        name: &'static str,
        /// The value given.
        value: f64,
        /// What is allowed.
        expected: &'static str,
    },
    /// A state index outside `0..6000`.
    #[error("state {state} is out of range: the robot taxi has {N_STATES} states; valid states are 0 to {}", N_STATES - 1)]
    StateOutOfRange {
        /// The index given.
        state: usize,
    },
    /// A state component out of range.
    #[error("{what} = {value} is out of range: it must be below {limit}")]
    FieldOutOfRange {
        /// Which component.
        what: &'static str,
        /// The value given.
        value: usize,
        /// The exclusive bound.
        limit: usize,
    },
    /// An action index outside `0..6`.
    #[error("action {0} is out of range: the robot taxi has 6 actions (0 forward .. 5 dropoff)")]
    ActionOutOfRange(usize),
}

/// The motion noise of the robot (see the module doc). Checked by [`RobotTaxi::new`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MotionNoise {
    /// Probability that forward/backward moves the intended cell (default 0.8).
    pub move_success: f64,
    /// Probability that forward/backward does not move at all (default 0.1); the rest is split
    /// evenly between drifting one cell left and one cell right.
    pub slip: f64,
    /// Probability that a turn is 3 bins (90 degrees) rather than 2 (60) (default 0.5).
    pub large_turn: f64,
    /// Probability that a turn also carries the robot one cell ahead (default 0.2).
    pub turn_creep: f64,
    /// Heading-dependent slip (default 0): when the heading is 30 degrees off its dominant
    /// direction, with this probability a successful forward move veers into the neighbouring
    /// cell on the side the heading leans to (a backward move: the other side), and a turn falls
    /// one bin short. The effects then depend on the heading, which no 6 conditions describe.
    pub heading_slip: f64,
}

impl Default for MotionNoise {
    fn default() -> Self {
        Self { move_success: 0.8, slip: 0.1, large_turn: 0.5, turn_creep: 0.2, heading_slip: 0.0 }
    }
}

impl MotionNoise {
    /// No noise at all: moves always succeed, turns are 60 degrees and never creep.
    pub fn none() -> Self {
        Self { move_success: 1.0, slip: 0.0, large_turn: 0.0, turn_creep: 0.0, heading_slip: 0.0 }
    }

    /// Every rule, one error each.
    pub fn check(&self) -> Result<(), RobotTaxiError> {
        for (name, value) in [
            ("move_success", self.move_success),
            ("slip", self.slip),
            ("large_turn", self.large_turn),
            ("turn_creep", self.turn_creep),
            ("heading_slip", self.heading_slip),
        ] {
            if !(0.0..=1.0).contains(&value) {
                return Err(RobotTaxiError::BadNoise { name, value, expected: "a probability in [0, 1]" });
            }
        }
        if self.move_success + self.slip > 1.0 + 1e-12 {
            return Err(RobotTaxiError::BadNoise {
                name: "move_success + slip",
                value: self.move_success + self.slip,
                expected: "at most 1 (the rest is the drift probability)",
            });
        }
        Ok(())
    }

    fn drift(&self) -> f64 {
        ((1.0 - self.move_success - self.slip) / 2.0).max(0.0)
    }
}

/// Which way `heading` leans off its dominant direction: 1 counter-clockwise (left), -1
/// clockwise (right), 0 on the axis (headings 0, 3, 6, 9).
fn lean(heading: usize) -> i64 {
    match heading % 3 {
        0 => 0,
        1 => 1,
        _ => -1,
    }
}

/// The robot taxi (see the module doc).
#[derive(Debug, Clone)]
pub struct RobotTaxi {
    noise: MotionNoise,
    start_states: Vec<usize>,
}

impl Default for RobotTaxi {
    fn default() -> Self {
        Self::new(MotionNoise::default()).expect("the default noise is valid")
    }
}

/// Compass directions, counter-clockwise from east.
const COMPASS: [(i64, i64); 4] = [(1, 0), (0, 1), (-1, 0), (0, -1)];

impl RobotTaxi {
    /// A robot taxi with this motion noise.
    pub fn new(noise: MotionNoise) -> Result<Self, RobotTaxiError> {
        noise.check()?;
        let mut taxi = Self { noise, start_states: Vec::new() };
        taxi.start_states = (0..N_STATES)
            .filter(|&s| {
                let p = taxi.decode_unchecked(s);
                matches!(p.passenger, RobotPassenger::AtStand(i) if i != p.destination)
            })
            .collect();
        Ok(taxi)
    }

    /// The motion noise.
    pub fn noise(&self) -> &MotionNoise {
        &self.noise
    }

    /// The start states (passenger at a stand other than the destination), in increasing order.
    pub fn start_states(&self) -> &[usize] {
        &self.start_states
    }

    /// The index of a state, or an error naming the component out of range.
    pub fn encode(&self, state: &RobotState) -> Result<usize, RobotTaxiError> {
        let check = |what, value, limit| {
            if value >= limit {
                Err(RobotTaxiError::FieldOutOfRange { what, value, limit })
            } else {
                Ok(())
            }
        };
        check("x", state.x, GRID_SIZE)?;
        check("y", state.y, GRID_SIZE)?;
        check("heading", state.heading, N_HEADINGS)?;
        check("destination", state.destination, N_STANDS)?;
        if let RobotPassenger::AtStand(i) = state.passenger {
            check("passenger stand", i, N_STANDS)?;
        }
        Ok(encode_unchecked(state))
    }

    /// The parts of a state index.
    pub fn decode(&self, state: usize) -> Result<RobotState, RobotTaxiError> {
        if state >= N_STATES {
            return Err(RobotTaxiError::StateOutOfRange { state });
        }
        Ok(self.decode_unchecked(state))
    }

    fn decode_unchecked(&self, state: usize) -> RobotState {
        let destination = state % N_STANDS;
        let rest = state / N_STANDS;
        let passenger = rest % (N_STANDS + 1);
        let rest = rest / (N_STANDS + 1);
        let heading = rest % N_HEADINGS;
        let cell = rest / N_HEADINGS;
        RobotState {
            x: cell % GRID_SIZE,
            y: cell / GRID_SIZE,
            heading,
            passenger: if passenger == N_STANDS { RobotPassenger::InRobot } else { RobotPassenger::AtStand(passenger) },
            destination,
        }
    }

    /// The possible outcomes of `action` in `state` (outcomes reaching the same state merged),
    /// or an error if either index is out of range. Probabilities sum to 1.
    pub fn outcomes(&self, state: usize, action: usize) -> Result<Vec<Outcome>, RobotTaxiError> {
        if state >= N_STATES {
            return Err(RobotTaxiError::StateOutOfRange { state });
        }
        let action = RobotAction::from_index(action).ok_or(RobotTaxiError::ActionOutOfRange(action))?;
        Ok(self.outcomes_unchecked(state, action))
    }

    fn outcomes_unchecked(&self, state: usize, action: RobotAction) -> Vec<Outcome> {
        let parts = self.decode_unchecked(state);
        let mut merged: Vec<Outcome> = Vec::with_capacity(4);
        for (probability, effect) in self.intended_effects(&parts, action) {
            if probability <= 0.0 {
                continue;
            }
            let next = apply_with_walls(&parts, &effect).unwrap_or(parts);
            let next_state = encode_unchecked(&next);
            let terminal = effect.passenger == PassengerEffect::DroppedOff;
            let reward = if terminal { DELIVERY_REWARD } else { STEP_REWARD };
            match merged.iter_mut().find(|o| o.next_state == next_state) {
                Some(o) => o.probability += probability,
                None => merged.push(Outcome { probability, next_state, reward, terminal }),
            }
        }
        merged
    }

    /// The effects `action` tries to have in `state`, with their probabilities, before the walls
    /// stop any motion (see the module doc).
    pub(crate) fn intended_effects(&self, state: &RobotState, action: RobotAction) -> Vec<(f64, RobotEffect)> {
        let n = &self.noise;
        let drift = n.drift();
        let still = RobotEffect::NONE;
        let moved = |movement| RobotEffect { movement, ..still };
        match action {
            RobotAction::Forward | RobotAction::Backward => {
                let forward = action == RobotAction::Forward;
                let way = if forward { Movement::Ahead } else { Movement::Behind };
                // Off-axis headings veer towards their lean going forward, away from it backward.
                let veer = match (lean(state.heading), forward) {
                    (0, _) => None,
                    (1, true) | (-1, false) => Some(Movement::Left),
                    _ => Some(Movement::Right),
                };
                let v = if veer.is_some() { n.heading_slip } else { 0.0 };
                let mut list = vec![
                    (n.move_success * (1.0 - v), moved(way)),
                    (n.slip, still),
                    (drift, moved(Movement::Left)),
                    (drift, moved(Movement::Right)),
                ];
                if let Some(m) = veer {
                    list.push((n.move_success * v, moved(m)));
                }
                list
            }
            RobotAction::TurnLeft | RobotAction::TurnRight => {
                let sign = if action == RobotAction::TurnLeft { 1 } else { -1 };
                let short = if lean(state.heading) != 0 { n.heading_slip } else { 0.0 };
                let mut list = Vec::with_capacity(8);
                for (p_turn, bins) in [(1.0 - n.large_turn, 2), (n.large_turn, 3)] {
                    for (p_short, bins) in [(1.0 - short, bins), (short, bins - 1)] {
                        for (p_creep, movement) in
                            [(1.0 - n.turn_creep, Movement::Stay), (n.turn_creep, Movement::Ahead)]
                        {
                            list.push((
                                p_turn * p_short * p_creep,
                                RobotEffect { movement, turn: sign * bins, ..still },
                            ));
                        }
                    }
                }
                list
            }
            RobotAction::Pickup if passenger_reachable(state) => {
                vec![(1.0, RobotEffect { passenger: PassengerEffect::PickedUp, ..still })]
            }
            RobotAction::Dropoff if state.passenger == RobotPassenger::InRobot && at_destination(state) => {
                vec![(1.0, RobotEffect { passenger: PassengerEffect::DroppedOff, ..still })]
            }
            RobotAction::Pickup | RobotAction::Dropoff => vec![(1.0, still)],
        }
    }

    /// The whole domain as a checked tabular MDP, starting uniformly in [`RobotTaxi::start_states`].
    pub fn tabular_mdp(&self) -> TabularMdp {
        let mut table = Vec::with_capacity(N_STATES * N_ACTIONS);
        for state in 0..N_STATES {
            for action in RobotAction::ALL {
                table.push(self.outcomes_unchecked(state, action));
            }
        }
        let p = 1.0 / self.start_states.len() as f64;
        let start = self.start_states.iter().map(|&s| (s, p)).collect();
        TabularMdp::new(N_STATES, N_ACTIONS, table, start)
            .expect("the robot taxi's table is a valid MDP: outcome probabilities sum to 1")
    }
}

pub(crate) fn encode_unchecked(state: &RobotState) -> usize {
    let passenger = match state.passenger {
        RobotPassenger::AtStand(i) => i,
        RobotPassenger::InRobot => N_STANDS,
    };
    (((state.y * GRID_SIZE + state.x) * N_HEADINGS + state.heading) * (N_STANDS + 1) + passenger) * N_STANDS
        + state.destination
}

/// The heading's dominant compass direction (0 east, 1 north, 2 west, 3 south).
pub(crate) fn dominant_direction(heading: usize) -> usize {
    ((heading + 1) % N_HEADINGS) / 3
}

/// The compass direction of a robot-relative movement (`None` for [`Movement::Stay`]).
pub(crate) fn compass_of(heading: usize, movement: Movement) -> Option<usize> {
    let turn = match movement {
        Movement::Stay => return None,
        Movement::Ahead => 0,
        Movement::Left => 1,
        Movement::Behind => 2,
        Movement::Right => 3,
    };
    Some((dominant_direction(heading) + turn) % 4)
}

/// The neighbouring cell of `(x, y)` in a compass direction, if it is on the table.
pub(crate) fn neighbour(x: usize, y: usize, direction: usize) -> Option<(usize, usize)> {
    let (dx, dy) = COMPASS[direction];
    let (nx, ny) = (x as i64 + dx, y as i64 + dy);
    let size = GRID_SIZE as i64;
    ((0..size).contains(&nx) && (0..size).contains(&ny)).then_some((nx as usize, ny as usize))
}

/// The stand in cell `(x, y)`, if any.
pub(crate) fn stand_at(x: usize, y: usize) -> Option<usize> {
    STANDS.iter().position(|&(_, sx, sy)| (sx, sy) == (x, y))
}

/// Whether the passenger waits in the cell ahead of the robot.
pub(crate) fn passenger_reachable(state: &RobotState) -> bool {
    let RobotPassenger::AtStand(i) = state.passenger else {
        return false;
    };
    let (_, px, py) = STANDS[i];
    neighbour(state.x, state.y, dominant_direction(state.heading)) == Some((px, py))
}

/// Whether the robot is in the destination's cell.
pub(crate) fn at_destination(state: &RobotState) -> bool {
    let (_, dx, dy) = STANDS[state.destination];
    (state.x, state.y) == (dx, dy)
}

/// Applies an effect; a movement off the table is `None`, as is an impossible passenger change.
pub(crate) fn apply(state: &RobotState, effect: &RobotEffect, walls_stop: bool) -> Option<RobotState> {
    let mut next = *state;
    if let Some(direction) = compass_of(state.heading, effect.movement) {
        match neighbour(state.x, state.y, direction) {
            Some((x, y)) => (next.x, next.y) = (x, y),
            None if walls_stop => {}
            None => return None,
        }
    }
    if !(-3..=3).contains(&effect.turn) {
        return None;
    }
    next.heading = (state.heading as i64 + effect.turn).rem_euclid(N_HEADINGS as i64) as usize;
    match effect.passenger {
        PassengerEffect::Unchanged => {}
        PassengerEffect::PickedUp => match state.passenger {
            RobotPassenger::AtStand(_) => next.passenger = RobotPassenger::InRobot,
            RobotPassenger::InRobot => return None,
        },
        PassengerEffect::DroppedOff => match (state.passenger, stand_at(next.x, next.y)) {
            (RobotPassenger::InRobot, Some(stand)) => next.passenger = RobotPassenger::AtStand(stand),
            _ => return None,
        },
    }
    Some(next)
}

fn apply_with_walls(state: &RobotState, effect: &RobotEffect) -> Option<RobotState> {
    apply(state, effect, true)
}

impl Environment for RobotTaxi {
    fn n_states(&self) -> usize {
        N_STATES
    }

    fn n_actions(&self) -> usize {
        N_ACTIONS
    }

    /// A start state drawn uniformly from [`RobotTaxi::start_states`].
    fn reset(&self, rng: &mut Rng) -> usize {
        self.start_states[rng.gen_range(0..self.start_states.len())]
    }

    /// Draws one outcome of the action with its probability. Indices must be in range
    /// (see [`Environment::check`]).
    fn step(&self, state: usize, action: usize, rng: &mut Rng) -> Transition {
        debug_assert!(state < N_STATES && action < N_ACTIONS);
        let action_kind = RobotAction::from_index(action).unwrap_or(RobotAction::Pickup);
        let outcomes = self.outcomes_unchecked(state, action_kind);
        let mut chosen = outcomes[outcomes.len() - 1];
        if outcomes.len() > 1 {
            let mut u: f64 = rng.gen();
            for o in &outcomes {
                if u < o.probability {
                    chosen = *o;
                    break;
                }
                u -= o.probability;
            }
        }
        Transition { state, action, reward: chosen.reward, next_state: chosen.next_state, terminal: chosen.terminal }
    }

    fn action_name(&self, action: usize) -> String {
        match RobotAction::from_index(action) {
            Some(a) => a.name().to_string(),
            None => format!("a{action}"),
        }
    }
}
