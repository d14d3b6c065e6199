//! The OO-MDP view of Taxi (Diuk, Cohen and Littman 2008), as the [`ObjectView`] that DOORmax
//! and the MBP condition-effect learners read.
//!
//! Classes: `Taxi(x, y)`, `Passenger(x, y, in_taxi)`, `Destination(x, y)` and `Wall`. Walls
//! are fixed by the [`TaxiMap`](super::TaxiMap), so they carry no attributes and appear only
//! through the `touch` terms. Coordinates are Cartesian as in Diuk's papers: `x` is the
//! column (east is `x + 1`) and `y = n_rows - 1 - row`, so north is `y + 1` and the bottom row
//! is `y = 0`. A passenger in the taxi has the taxi's coordinates (it moves with it).
//!
//! Terms, bit `i` of [`ObjectView::terms`] being `TERM_NAMES[i]`:
//! 0 `touchN(taxi, wall)`, 1 `touchS(taxi, wall)`, 2 `touchE(taxi, wall)`, 3 `touchW(taxi, wall)`
//! (a wall or the border on that side: the move in that direction is blocked),
//! 4 `on(taxi, passenger)` (same cell; also true while the passenger rides in the taxi),
//! 5 `on(taxi, destination)`, 6 `passenger.in_taxi`, and 7 `on(taxi, stand)`.
//! The first seven are Diuk's. The eighth is there because Gymnasium's dropoff at a stand
//! other than the destination leaves the passenger there (-1), while elsewhere it does nothing
//! (-10): without a term that tells a stand from an ordinary cell, no conjunction of Diuk's
//! seven terms predicts the effect of dropoff.

use super::{Passenger, Taxi, TaxiState};
use help_mdp::ObjectView;

/// The attribute names, in the order [`ObjectView::attributes`] returns them.
pub const ATTRIBUTE_NAMES: [&str; 7] =
    ["taxi.x", "taxi.y", "passenger.x", "passenger.y", "passenger.in_taxi", "destination.x", "destination.y"];

/// The term names; bit `i` of [`ObjectView::terms`] is term `i`.
pub const TERM_NAMES: [&str; 8] = [
    "touchN(taxi, wall)",
    "touchS(taxi, wall)",
    "touchE(taxi, wall)",
    "touchW(taxi, wall)",
    "on(taxi, passenger)",
    "on(taxi, destination)",
    "passenger.in_taxi",
    "on(taxi, stand)",
];

/// Bit of `touchN(taxi, wall)`.
pub const TOUCH_N: u64 = 1 << 0;
/// Bit of `touchS(taxi, wall)`.
pub const TOUCH_S: u64 = 1 << 1;
/// Bit of `touchE(taxi, wall)`.
pub const TOUCH_E: u64 = 1 << 2;
/// Bit of `touchW(taxi, wall)`.
pub const TOUCH_W: u64 = 1 << 3;
/// Bit of `on(taxi, passenger)`.
pub const ON_PASSENGER: u64 = 1 << 4;
/// Bit of `on(taxi, destination)`.
pub const ON_DESTINATION: u64 = 1 << 5;
/// Bit of `passenger.in_taxi`.
pub const IN_TAXI: u64 = 1 << 6;
/// Bit of `on(taxi, stand)`.
pub const ON_STAND: u64 = 1 << 7;

impl Taxi {
    /// The Cartesian `(x, y)` of a grid cell (see the module doc).
    fn xy(&self, row: usize, col: usize) -> (i64, i64) {
        (col as i64, (self.map().n_rows() - 1 - row) as i64)
    }

    /// The grid cell `(row, col)` at Cartesian `(x, y)`, if it is on the grid.
    fn cell(&self, x: i64, y: i64) -> Option<(usize, usize)> {
        let (n_rows, n_cols) = (self.map().n_rows() as i64, self.map().n_cols() as i64);
        if !(0..n_cols).contains(&x) || !(0..n_rows).contains(&y) {
            return None;
        }
        Some(((n_rows - 1 - y) as usize, x as usize))
    }

    /// The stand at Cartesian `(x, y)`, if any.
    fn stand_at_xy(&self, x: i64, y: i64) -> Option<usize> {
        let (row, col) = self.cell(x, y)?;
        self.map().stand_at(row, col)
    }
}

impl ObjectView for Taxi {
    fn attribute_names(&self) -> Vec<String> {
        ATTRIBUTE_NAMES.iter().map(|s| s.to_string()).collect()
    }

    /// The seven attributes of `state`; empty if `state` is out of range.
    fn attributes(&self, state: usize) -> Vec<i64> {
        let Ok(s) = self.decode(state) else {
            return Vec::new();
        };
        let stands = self.map().stands();
        let (taxi_x, taxi_y) = self.xy(s.row, s.col);
        let ((passenger_x, passenger_y), in_taxi) = match s.passenger {
            Passenger::InTaxi => ((taxi_x, taxi_y), 1),
            Passenger::AtStand(i) => (self.xy(stands[i].row, stands[i].col), 0),
        };
        let (destination_x, destination_y) = self.xy(stands[s.destination].row, stands[s.destination].col);
        vec![taxi_x, taxi_y, passenger_x, passenger_y, in_taxi, destination_x, destination_y]
    }

    fn term_names(&self) -> Vec<String> {
        TERM_NAMES.iter().map(|s| s.to_string()).collect()
    }

    /// The terms of `state` as a bit set; 0 if `state` is out of range.
    fn terms(&self, state: usize) -> u64 {
        let Ok(s) = self.decode(state) else {
            return 0;
        };
        let map = self.map();
        let here = map.stand_at(s.row, s.col);
        let mut bits = 0;
        let mut set = |bit: u64, on: bool| {
            if on {
                bits |= bit;
            }
        };
        set(TOUCH_N, map.blocks_north(s.row));
        set(TOUCH_S, map.blocks_south(s.row));
        set(TOUCH_E, map.blocks_east(s.row, s.col));
        set(TOUCH_W, map.blocks_west(s.row, s.col));
        set(
            ON_PASSENGER,
            match s.passenger {
                Passenger::InTaxi => true,
                Passenger::AtStand(i) => here == Some(i),
            },
        );
        set(ON_DESTINATION, here == Some(s.destination));
        set(IN_TAXI, s.passenger == Passenger::InTaxi);
        set(ON_STAND, here.is_some());
        bits
    }

    /// The state with these seven attributes, or `None` if none has them: a coordinate off the
    /// grid, a destination that is not a stand, a waiting passenger not on a stand, a riding
    /// passenger not on the taxi's cell, `in_taxi` other than 0 or 1, or not seven values.
    fn state_from_attributes(&self, attributes: &[i64]) -> Option<usize> {
        let &[taxi_x, taxi_y, passenger_x, passenger_y, in_taxi, destination_x, destination_y] = attributes else {
            return None;
        };
        let (row, col) = self.cell(taxi_x, taxi_y)?;
        let destination = self.stand_at_xy(destination_x, destination_y)?;
        let passenger = match in_taxi {
            1 if (passenger_x, passenger_y) == (taxi_x, taxi_y) => Passenger::InTaxi,
            0 => Passenger::AtStand(self.stand_at_xy(passenger_x, passenger_y)?),
            _ => return None,
        };
        self.encode(&TaxiState { row, col, passenger, destination }).ok()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::taxi::TaxiState;

    fn state(taxi: &Taxi, row: usize, col: usize, passenger: Passenger, destination: usize) -> usize {
        taxi.encode(&TaxiState { row, col, passenger, destination }).unwrap()
    }

    fn term_set(taxi: &Taxi, s: usize) -> Vec<&'static str> {
        let bits = taxi.terms(s);
        TERM_NAMES.iter().enumerate().filter(|(i, _)| bits & (1 << i) != 0).map(|(_, n)| *n).collect()
    }

    #[test]
    fn names_match_the_values() {
        let taxi = Taxi::classic();
        assert_eq!(taxi.attribute_names().len(), taxi.attributes(0).len());
        assert_eq!(taxi.term_names().len(), TERM_NAMES.len());
        assert!(TERM_NAMES.len() <= 64);
    }

    /// Attributes are Cartesian: x = column, y counted from the bottom row; a riding passenger
    /// has the taxi's coordinates.
    #[test]
    fn attributes_of_chosen_states() {
        let taxi = Taxi::classic();
        // Taxi at row 1, col 3; passenger waiting at Y (4,0); destination B (4,3).
        let s = state(&taxi, 1, 3, Passenger::AtStand(2), 3);
        assert_eq!(taxi.attributes(s), vec![3, 3, 0, 0, 0, 3, 0]);
        // Taxi at row 0, col 0 with the passenger aboard; destination G (0,4).
        let s = state(&taxi, 0, 0, Passenger::InTaxi, 1);
        assert_eq!(taxi.attributes(s), vec![0, 4, 0, 4, 1, 4, 4]);
        assert!(taxi.attributes(500).is_empty());
        assert_eq!(taxi.terms(500), 0);
    }

    /// The terms in states chosen to exercise every wall side, the border and the "on" relations.
    #[test]
    fn terms_of_chosen_states() {
        let taxi = Taxi::classic();
        // R corner with the passenger waiting there: north and west border; the east side is open.
        let s = state(&taxi, 0, 0, Passenger::AtStand(0), 1);
        assert_eq!(
            term_set(&taxi, s),
            ["touchN(taxi, wall)", "touchW(taxi, wall)", "on(taxi, passenger)", "on(taxi, stand)"]
        );
        // (0,1): the `|` east of it.
        let s = state(&taxi, 0, 1, Passenger::AtStand(0), 1);
        assert_eq!(term_set(&taxi, s), ["touchN(taxi, wall)", "touchE(taxi, wall)"]);
        // (1,2): the `|` west of it, nothing else.
        let s = state(&taxi, 1, 2, Passenger::AtStand(0), 1);
        assert_eq!(term_set(&taxi, s), ["touchW(taxi, wall)"]);
        // (2,2): the open middle of the map.
        let s = state(&taxi, 2, 2, Passenger::AtStand(0), 1);
        assert_eq!(term_set(&taxi, s), Vec::<&str>::new());
        // B (4,3) with the passenger aboard and B the destination: south border, wall to the west.
        let s = state(&taxi, 4, 3, Passenger::InTaxi, 3);
        assert_eq!(
            term_set(&taxi, s),
            [
                "touchS(taxi, wall)",
                "touchW(taxi, wall)",
                "on(taxi, passenger)",
                "on(taxi, destination)",
                "passenger.in_taxi",
                "on(taxi, stand)"
            ]
        );
        // Y (4,0), walls on both sides, passenger aboard, destination elsewhere: a stand but not the destination.
        let s = state(&taxi, 4, 0, Passenger::InTaxi, 1);
        assert_eq!(
            term_set(&taxi, s),
            [
                "touchS(taxi, wall)",
                "touchE(taxi, wall)",
                "touchW(taxi, wall)",
                "on(taxi, passenger)",
                "passenger.in_taxi",
                "on(taxi, stand)"
            ]
        );
        // G (0,4) as destination, passenger waiting at R: on the destination only.
        let s = state(&taxi, 0, 4, Passenger::AtStand(0), 1);
        assert_eq!(
            term_set(&taxi, s),
            ["touchN(taxi, wall)", "touchE(taxi, wall)", "on(taxi, destination)", "on(taxi, stand)"]
        );
    }

    /// The touch terms say exactly which moves are blocked, in every state of both maps.
    #[test]
    fn touch_terms_are_the_blocked_moves() {
        use help_mdp::Environment;
        for taxi in [Taxi::classic(), Taxi::large()] {
            let mut rng = help_mdp::rng_from_seed(0);
            for s in 0..taxi.n_states() {
                let bits = taxi.terms(s);
                for (action, bit) in [(0, TOUCH_S), (1, TOUCH_N), (2, TOUCH_E), (3, TOUCH_W)] {
                    let blocked = taxi.step(s, action, &mut rng).next_state == s;
                    assert_eq!(bits & bit != 0, blocked, "state {s}, action {action}");
                }
            }
        }
    }

    /// attributes -> state_from_attributes is the identity on every state of both maps.
    #[test]
    fn attributes_round_trip() {
        use help_mdp::Environment;
        for taxi in [Taxi::classic(), Taxi::large()] {
            for s in 0..taxi.n_states() {
                assert_eq!(taxi.state_from_attributes(&taxi.attributes(s)), Some(s));
            }
        }
    }

    #[test]
    fn impossible_attributes_have_no_state() {
        let taxi = Taxi::classic();
        let good = [3, 3, 0, 0, 0, 3, 0];
        assert!(taxi.state_from_attributes(&good).is_some());
        let with = |i: usize, v: i64| {
            let mut a = good;
            a[i] = v;
            a
        };
        assert_eq!(taxi.state_from_attributes(&with(0, 5)), None, "taxi off the grid (east)");
        assert_eq!(taxi.state_from_attributes(&with(1, -1)), None, "taxi off the grid (south)");
        assert_eq!(taxi.state_from_attributes(&with(2, 1)), None, "waiting passenger not on a stand");
        assert_eq!(taxi.state_from_attributes(&with(4, 1)), None, "riding passenger away from the taxi");
        assert_eq!(taxi.state_from_attributes(&with(4, 2)), None, "in_taxi is 0 or 1");
        assert_eq!(taxi.state_from_attributes(&with(5, 2)), None, "destination not a stand");
        assert_eq!(taxi.state_from_attributes(&good[..6]), None, "too few attributes");
        // The passenger riding: coordinates must be the taxi's.
        assert!(taxi.state_from_attributes(&[3, 3, 3, 3, 1, 3, 0]).is_some());
    }
}
