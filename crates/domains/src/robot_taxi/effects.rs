//! What the robot taxi's learners learn: robot-relative effects of actions, and the condition
//! sets of the thesis's two settings (section 3.4.2).
//!
//! An effect ([`RobotEffect`]) is a movement relative to the robot's heading before the action
//! (stay, ahead, left, behind, right), a heading change in bins and a passenger change. In the
//! robot's frame the noise does not depend on the heading, so a learner can pool experience
//! across headings: [`RobotTaxi::effect_of`] names the effect a transition had and
//! [`RobotTaxi::apply_effect`] predicts the state an effect leads to. Each effect has an index
//! below [`N_EFFECTS`], for count-based (KWIK) learners of effect distributions.
//!
//! A [`Condition`] is a conjunction over the view's terms (`terms & mask == values`) under
//! which one action has one effect distribution. The two settings ([`RobotTaxiSetting`]):
//!
//! - `WallsGiven`, 6 conditions, one per action, as in the thesis: the walls' effects are
//!   known, so the motion actions are learned only where no wall is in the way of any of their
//!   movements (forward: no wall ahead, left or right; backward: none behind, left or right;
//!   turns: none ahead), and predicted next to walls by [`RobotTaxi::apply_effect_with_walls`]
//!   (a movement into a wall stays). Pickup is learned under `PassengerReachable`, dropoff under
//!   `HasPassenger and AtDestination`; where no condition holds they change nothing (the MBP
//!   learner's pessimistic default happens to be right there).
//! - `WallsLearned`: the learner must find out what walls do, so every action's condition is
//!   split by the configuration of the four wall predicates. On a rectangular table that is
//!   larger than one cell, opposite walls never hold together, which leaves 9 configurations
//!   (no wall, one of 4 single walls, one of 4 corners): 9 per action, 54 in all. The thesis
//!   reports 60 for its robot without saying how it counted; 54 is what this model gives.
//!   Motion conditions then partition the states; blocked movements are learned as "stay".
//!   Some conditions can never hold and so never need learning (the learner does not know
//!   which): a reachable passenger is only ever seen with one side wall (2 of pickup's 9) and
//!   a delivery only in a corner (4 of dropoff's 9), so 42 of the 54 occur.

use super::{apply, RobotState, RobotTaxi, RobotTaxiError, N_ACTIONS};
use super::{RobotAction, RobotPassenger, WALL_TO_LEFT, WALL_TO_RIGHT};
use super::{AT_DESTINATION, HAS_PASSENGER, PASSENGER_REACHABLE, WALLS, WALL_BEHIND, WALL_IN_FRONT};
use help_mdp::EffectView;

/// A movement relative to the robot's heading before the action.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Movement {
    /// No change of cell.
    Stay,
    /// One cell in the heading's dominant direction.
    Ahead,
    /// One cell to the left of it.
    Left,
    /// One cell behind.
    Behind,
    /// One cell to the right.
    Right,
}

impl Movement {
    /// All movements, in index order.
    pub const ALL: [Movement; 5] = [Movement::Stay, Movement::Ahead, Movement::Left, Movement::Behind, Movement::Right];
}

/// What happened to the passenger.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum PassengerEffect {
    /// Nothing.
    Unchanged,
    /// It was picked up.
    PickedUp,
    /// It was dropped off in the robot's cell.
    DroppedOff,
}

impl PassengerEffect {
    /// All passenger effects, in index order.
    pub const ALL: [PassengerEffect; 3] =
        [PassengerEffect::Unchanged, PassengerEffect::PickedUp, PassengerEffect::DroppedOff];
}

/// Number of distinct effects: 5 movements x 7 heading changes (-3..=3) x 3 passenger effects.
pub const N_EFFECTS: usize = 5 * 7 * 3;

/// One robot-relative effect of an action (see the module doc).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct RobotEffect {
    /// The change of cell.
    pub movement: Movement,
    /// The change of heading in bins, -3..=3 (positive = counter-clockwise, left).
    pub turn: i64,
    /// The change of the passenger.
    pub passenger: PassengerEffect,
}

impl RobotEffect {
    /// No change at all.
    pub const NONE: RobotEffect =
        RobotEffect { movement: Movement::Stay, turn: 0, passenger: PassengerEffect::Unchanged };

    /// The effect's index below [`N_EFFECTS`], or `None` if `turn` is outside -3..=3.
    pub fn index(&self) -> Option<usize> {
        if !(-3..=3).contains(&self.turn) {
            return None;
        }
        let movement = Movement::ALL.iter().position(|&m| m == self.movement).unwrap_or(0);
        let passenger = PassengerEffect::ALL.iter().position(|&p| p == self.passenger).unwrap_or(0);
        Some((movement * 7 + (self.turn + 3) as usize) * 3 + passenger)
    }

    /// The effect with this index, if `index < N_EFFECTS`.
    pub fn from_index(index: usize) -> Option<Self> {
        if index >= N_EFFECTS {
            return None;
        }
        Some(Self {
            movement: Movement::ALL[index / 21],
            turn: ((index / 3) % 7) as i64 - 3,
            passenger: PassengerEffect::ALL[index % 3],
        })
    }
}

/// A conjunction over the terms under which `action` has one effect distribution.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct Condition {
    /// The action it is about.
    pub action: usize,
    /// The terms it constrains.
    pub mask: u64,
    /// Their required truth values (within `mask`).
    pub values: u64,
}

impl Condition {
    /// Whether a state with these terms satisfies the condition.
    pub fn matches(&self, terms: u64) -> bool {
        terms & self.mask == self.values
    }
}

/// The two learning settings of the thesis's robot experiment (see the module doc).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum RobotTaxiSetting {
    /// The walls' effects are given: 6 conditions, one per action.
    WallsGiven,
    /// The walls' effects are to be learned: 9 wall configurations per action, 54 conditions.
    WallsLearned,
}

/// The 9 configurations of the four wall terms possible on the table (opposite walls excluded).
fn wall_configurations() -> Vec<u64> {
    let mut list = Vec::with_capacity(9);
    for front_back in [0, WALL_IN_FRONT, WALL_BEHIND] {
        for left_right in [0, WALL_TO_LEFT, WALL_TO_RIGHT] {
            list.push(front_back | left_right);
        }
    }
    list.sort_unstable();
    list
}

impl RobotTaxiSetting {
    /// Both settings.
    pub const ALL: [RobotTaxiSetting; 2] = [RobotTaxiSetting::WallsGiven, RobotTaxiSetting::WallsLearned];

    /// A short name (`walls-given`, `walls-learned`).
    pub fn name(self) -> &'static str {
        match self {
            RobotTaxiSetting::WallsGiven => "walls-given",
            RobotTaxiSetting::WallsLearned => "walls-learned",
        }
    }

    /// The conditions a learner must learn `action`'s effects under (empty for an action out of
    /// range).
    pub fn conditions(self, action: usize) -> Vec<Condition> {
        let Some(kind) = RobotAction::from_index(action) else {
            return Vec::new();
        };
        let (given_mask, given_values) = match kind {
            RobotAction::Forward => (WALL_IN_FRONT | WALL_TO_LEFT | WALL_TO_RIGHT, 0),
            RobotAction::Backward => (WALL_BEHIND | WALL_TO_LEFT | WALL_TO_RIGHT, 0),
            RobotAction::TurnLeft | RobotAction::TurnRight => (WALL_IN_FRONT, 0),
            RobotAction::Pickup => (PASSENGER_REACHABLE, PASSENGER_REACHABLE),
            RobotAction::Dropoff => (HAS_PASSENGER | AT_DESTINATION, HAS_PASSENGER | AT_DESTINATION),
        };
        match self {
            RobotTaxiSetting::WallsGiven => vec![Condition { action, mask: given_mask, values: given_values }],
            RobotTaxiSetting::WallsLearned => {
                let (mask, values) = (given_mask & !WALLS, given_values & !WALLS);
                wall_configurations()
                    .into_iter()
                    .map(|walls| Condition { action, mask: mask | WALLS, values: values | walls })
                    .collect()
            }
        }
    }

    /// Every action's conditions, action by action.
    pub fn all_conditions(self) -> Vec<Condition> {
        (0..N_ACTIONS).flat_map(|a| self.conditions(a)).collect()
    }

    /// How many conditions the setting has (6 and 54).
    pub fn n_conditions(self) -> usize {
        self.all_conditions().len()
    }

    /// The states where the effect distribution learned under `condition` is used. With the
    /// walls learned, the condition's own states. With the walls given, the condition without
    /// its wall terms: a motion's distribution is learned where no wall is in its way and used
    /// everywhere, a movement into a wall leaving the robot in its cell
    /// ([`RobotTaxi::apply_effect_with_walls`]; the model's "walls given").
    pub fn scope(self, condition: &Condition) -> Condition {
        match self {
            RobotTaxiSetting::WallsGiven => {
                Condition { action: condition.action, mask: condition.mask & !WALLS, values: condition.values & !WALLS }
            }
            RobotTaxiSetting::WallsLearned => *condition,
        }
    }

    /// Whether a learner uses [`RobotTaxi::apply_effect_with_walls`] (walls given) rather than
    /// [`RobotTaxi::apply_effect`].
    pub fn walls_given(self) -> bool {
        self == RobotTaxiSetting::WallsGiven
    }
}

impl RobotTaxi {
    /// The effect that took `state` to `next_state`, or `None` if no single effect does (the
    /// destination changed, a jump of more than one cell, a turn of more than 3 bins, ...).
    /// A movement stopped by a wall shows as [`Movement::Stay`].
    pub fn effect_of(&self, state: usize, next_state: usize) -> Option<RobotEffect> {
        let (s, t) = (self.decode(state).ok()?, self.decode(next_state).ok()?);
        if s.destination != t.destination {
            return None;
        }
        let passenger = match (s.passenger, t.passenger) {
            (a, b) if a == b => PassengerEffect::Unchanged,
            (RobotPassenger::AtStand(_), RobotPassenger::InRobot) => PassengerEffect::PickedUp,
            (RobotPassenger::InRobot, RobotPassenger::AtStand(_)) => PassengerEffect::DroppedOff,
            _ => return None,
        };
        let turn = (t.heading as i64 - s.heading as i64).rem_euclid(12);
        let turn = if turn > 6 { turn - 12 } else { turn };
        let movement = Movement::ALL.into_iter().find(|&m| {
            let moved = super::compass_of(s.heading, m).and_then(|d| super::neighbour(s.x, s.y, d));
            match moved {
                Some(cell) => cell == (t.x, t.y),
                None => m == Movement::Stay && (s.x, s.y) == (t.x, t.y),
            }
        })?;
        let effect = RobotEffect { movement, turn, passenger };
        // Checks the passenger change too (e.g. a drop-off must land on a stand).
        (self.apply_effect(state, &effect) == Some(next_state)).then_some(effect)
    }

    /// The state `effect` leads to from `state` when nothing stops it, or `None` if it moves off
    /// the table or its passenger change is impossible there (the walls-learned reading).
    pub fn apply_effect(&self, state: usize, effect: &RobotEffect) -> Option<usize> {
        let s: RobotState = self.decode(state).ok()?;
        apply(&s, effect, false).map(|t| super::encode_unchecked(&t))
    }

    /// The state `effect` leads to from `state` when a movement into a wall leaves the robot in
    /// its cell (the walls-given reading), or `None` if the passenger change is impossible.
    pub fn apply_effect_with_walls(&self, state: usize, effect: &RobotEffect) -> Option<usize> {
        let s: RobotState = self.decode(state).ok()?;
        apply(&s, effect, true).map(|t| super::encode_unchecked(&t))
    }

    /// The distribution of effects of `action` in `state`, from the true dynamics: each outcome's
    /// effect with its probability, in effect order. An error if an index is out of range.
    pub fn effect_distribution(&self, state: usize, action: usize) -> Result<Vec<(RobotEffect, f64)>, RobotTaxiError> {
        let outcomes = self.outcomes(state, action)?;
        let mut list: Vec<(RobotEffect, f64)> = outcomes
            .iter()
            .map(|o| {
                let effect = self.effect_of(state, o.next_state).expect("every outcome is one effect");
                (effect, o.probability)
            })
            .collect();
        list.sort_by_key(|entry| entry.0);
        Ok(list)
    }
}

/// The robot taxi's effects for condition-effect learners, numbered by [`RobotEffect::index`]:
/// [`EffectView::apply_effect`] is [`RobotTaxi::apply_effect`] (nothing stops a movement; off
/// the table is `None`) and [`EffectView::apply_effect_blocked`] is
/// [`RobotTaxi::apply_effect_with_walls`] (a movement into a wall stays, the turn and passenger
/// change still happen).
impl EffectView for RobotTaxi {
    fn n_effects(&self) -> usize {
        N_EFFECTS
    }

    fn effect_of(&self, state: usize, next_state: usize) -> Option<usize> {
        RobotTaxi::effect_of(self, state, next_state)?.index()
    }

    fn apply_effect(&self, state: usize, effect: usize) -> Option<usize> {
        RobotTaxi::apply_effect(self, state, &RobotEffect::from_index(effect)?)
    }

    fn apply_effect_blocked(&self, state: usize, effect: usize) -> Option<usize> {
        self.apply_effect_with_walls(state, &RobotEffect::from_index(effect)?)
    }
}
