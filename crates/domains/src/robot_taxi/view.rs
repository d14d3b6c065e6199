//! The robot taxi seen by learners and people: the OO-MDP view with the thesis's seven
//! predicates (section 3.4.2), one-line state labels and a text render.
//!
//! Attributes (Cartesian, as in the module doc): `robot.x`, `robot.y`, `robot.heading` (bins),
//! `passenger.x`, `passenger.y`, `passenger.in_robot`, `destination.x`, `destination.y`; a
//! passenger in the robot has the robot's coordinates. Terms, bit `i` being `TERM_NAMES[i]`:
//! 0 `WallToLeft`, 1 `WallToRight`, 2 `WallBehind`, 3 `WallInFront` (the neighbouring cell that
//! way, relative to the heading's dominant direction, is off the table), 4 `HasPassenger`,
//! 5 `PassengerReachable` (the passenger waits in the cell ahead), 6 `AtDestination` (the robot
//! is in the destination's cell). The heading changes modulo 12, so DOORmax's arithmetic effects
//! do not fit it: learners use the robot-relative effects of `effects` instead.

use super::{
    at_destination, compass_of, dominant_direction, neighbour, passenger_reachable, Movement, RobotPassenger,
    RobotState, RobotTaxi, RobotTaxiError, GRID_SIZE, HEADING_DEGREES, STANDS,
};
use help_mdp::ObjectView;

/// The attribute names, in the order [`ObjectView::attributes`] returns them.
pub const ATTRIBUTE_NAMES: [&str; 8] = [
    "robot.x",
    "robot.y",
    "robot.heading",
    "passenger.x",
    "passenger.y",
    "passenger.in_robot",
    "destination.x",
    "destination.y",
];

/// The term names; bit `i` of [`ObjectView::terms`] is term `i`.
pub const TERM_NAMES: [&str; 7] =
    ["WallToLeft", "WallToRight", "WallBehind", "WallInFront", "HasPassenger", "PassengerReachable", "AtDestination"];

/// Bit of `WallToLeft`.
pub const WALL_TO_LEFT: u64 = 1 << 0;
/// Bit of `WallToRight`.
pub const WALL_TO_RIGHT: u64 = 1 << 1;
/// Bit of `WallBehind`.
pub const WALL_BEHIND: u64 = 1 << 2;
/// Bit of `WallInFront`.
pub const WALL_IN_FRONT: u64 = 1 << 3;
/// Bit of `HasPassenger`.
pub const HAS_PASSENGER: u64 = 1 << 4;
/// Bit of `PassengerReachable`.
pub const PASSENGER_REACHABLE: u64 = 1 << 5;
/// Bit of `AtDestination`.
pub const AT_DESTINATION: u64 = 1 << 6;
/// The four wall bits.
pub const WALLS: u64 = WALL_TO_LEFT | WALL_TO_RIGHT | WALL_BEHIND | WALL_IN_FRONT;

/// The terms of a state in its parts.
pub(crate) fn terms_of(s: &RobotState) -> u64 {
    let wall = |movement| compass_of(s.heading, movement).and_then(|d| neighbour(s.x, s.y, d)).is_none();
    let mut bits = 0;
    for (bit, on) in [
        (WALL_TO_LEFT, wall(Movement::Left)),
        (WALL_TO_RIGHT, wall(Movement::Right)),
        (WALL_BEHIND, wall(Movement::Behind)),
        (WALL_IN_FRONT, wall(Movement::Ahead)),
        (HAS_PASSENGER, s.passenger == RobotPassenger::InRobot),
        (PASSENGER_REACHABLE, passenger_reachable(s)),
        (AT_DESTINATION, at_destination(s)),
    ] {
        if on {
            bits |= bit;
        }
    }
    bits
}

impl ObjectView for RobotTaxi {
    fn attribute_names(&self) -> Vec<String> {
        ATTRIBUTE_NAMES.iter().map(|s| s.to_string()).collect()
    }

    /// The eight attributes of `state`; empty if it is out of range.
    fn attributes(&self, state: usize) -> Vec<i64> {
        let Ok(s) = self.decode(state) else {
            return Vec::new();
        };
        let (rx, ry) = (s.x as i64, s.y as i64);
        let ((px, py), in_robot) = match s.passenger {
            RobotPassenger::InRobot => ((rx, ry), 1),
            RobotPassenger::AtStand(i) => ((STANDS[i].1 as i64, STANDS[i].2 as i64), 0),
        };
        let (_, dx, dy) = STANDS[s.destination];
        vec![rx, ry, s.heading as i64, px, py, in_robot, dx as i64, dy as i64]
    }

    fn term_names(&self) -> Vec<String> {
        TERM_NAMES.iter().map(|s| s.to_string()).collect()
    }

    /// The terms of `state` as a bit set; 0 if it is out of range.
    fn terms(&self, state: usize) -> u64 {
        self.decode(state).map(|s| terms_of(&s)).unwrap_or(0)
    }

    /// The state with these eight attributes, or `None` if none has them.
    fn state_from_attributes(&self, attributes: &[i64]) -> Option<usize> {
        let &[rx, ry, heading, px, py, in_robot, dx, dy] = attributes else {
            return None;
        };
        let to_index = |v: i64| usize::try_from(v).ok();
        let stand = |x: i64, y: i64| STANDS.iter().position(|&(_, sx, sy)| (sx as i64, sy as i64) == (x, y));
        let passenger = match in_robot {
            1 if (px, py) == (rx, ry) => RobotPassenger::InRobot,
            0 => RobotPassenger::AtStand(stand(px, py)?),
            _ => return None,
        };
        let state = RobotState {
            x: to_index(rx)?,
            y: to_index(ry)?,
            heading: to_index(heading)?,
            passenger,
            destination: stand(dx, dy)?,
        };
        self.encode(&state).ok()
    }
}

/// The arrow drawn for a heading's dominant direction.
fn arrow(heading: usize) -> char {
    ['>', '^', '<', 'v'][dominant_direction(heading)]
}

impl RobotTaxi {
    /// A one-line label such as `robot(2,3) heading=60 passenger=R destination=B`
    /// (`passenger=robot` while it is carried); coordinates are `(x, y)`.
    pub fn state_label(&self, state: usize) -> Result<String, RobotTaxiError> {
        let s = self.decode(state)?;
        let passenger = match s.passenger {
            RobotPassenger::AtStand(i) => STANDS[i].0.to_string(),
            RobotPassenger::InRobot => "robot".to_string(),
        };
        Ok(format!(
            "robot({},{}) heading={} passenger={} destination={}",
            s.x,
            s.y,
            s.heading * HEADING_DEGREES,
            passenger,
            STANDS[s.destination].0
        ))
    }

    /// The table as text, north at the top: `.` an empty cell, a stand's letter, the robot as an
    /// arrow of its dominant direction (`>`, `^`, `<`, `v`), then a line with the exact heading,
    /// the passenger and the destination.
    pub fn render(&self, state: usize) -> Result<String, RobotTaxiError> {
        let s = self.decode(state)?;
        let frame = format!("+{}+\n", "-".repeat(2 * GRID_SIZE + 1));
        let mut out = frame.clone();
        for y in (0..GRID_SIZE).rev() {
            out.push('|');
            for x in 0..GRID_SIZE {
                out.push(' ');
                let c = if (x, y) == (s.x, s.y) {
                    arrow(s.heading)
                } else {
                    STANDS.iter().find(|&&(_, sx, sy)| (sx, sy) == (x, y)).map_or('.', |&(name, _, _)| name)
                };
                out.push(c);
            }
            out.push_str(" |\n");
        }
        out.push_str(&frame);
        let passenger = match s.passenger {
            RobotPassenger::AtStand(i) => format!("at {}", STANDS[i].0),
            RobotPassenger::InRobot => "in the robot".to_string(),
        };
        out.push_str(&format!(
            "robot ({},{}) heading {} deg, passenger {}, destination {}\n",
            s.x,
            s.y,
            s.heading * HEADING_DEGREES,
            passenger,
            STANDS[s.destination].0
        ));
        Ok(out)
    }
}
