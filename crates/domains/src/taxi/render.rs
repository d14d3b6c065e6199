//! Words and pictures for taxi states: the one-line label used in MDP exports and the text render,
//! Gymnasium's ANSI render without colours.
//!
//! Gymnasium marks the taxi, passenger and destination with colours; a plain-text render cannot,
//! so the taxi's cell shows `T` (empty) or `@` (passenger aboard) and a line under the map names
//! the passenger's and the destination's stands.

use super::{Passenger, Taxi, TaxiError};

impl Taxi {
    /// A one-line label for exports, e.g. `taxi(2,3) passenger=R destination=B`
    /// (`passenger=taxi` while it rides); coordinates are `(row, col)`.
    pub fn state_label(&self, state: usize) -> Result<String, TaxiError> {
        let s = self.decode(state)?;
        let stands = self.map().stands();
        let passenger = match s.passenger {
            Passenger::AtStand(i) => stands[i].name.to_string(),
            Passenger::InTaxi => "taxi".to_string(),
        };
        Ok(format!("taxi({},{}) passenger={} destination={}", s.row, s.col, passenger, stands[s.destination].name))
    }

    /// The map as text with the taxi drawn in, as Gymnasium's `ansi` render without colours:
    /// the `+---+` frame, one line per grid row with the taxi's cell shown as `T` (empty) or `@`
    /// (passenger aboard), then a line naming the passenger's and the destination's stands.
    pub fn render(&self, state: usize) -> Result<String, TaxiError> {
        let s = self.decode(state)?;
        let map = self.map();
        let stands = map.stands();
        let width = 2 * map.n_cols() + 1;
        let frame = format!("+{}+", "-".repeat(width - 2));
        let mut out = String::with_capacity((width + 1) * (map.n_rows() + 3) + 64);
        out.push_str(&frame);
        out.push('\n');
        let taxi_mark = if s.passenger == Passenger::InTaxi { '@' } else { 'T' };
        for (row, line) in map.rows().iter().enumerate() {
            for (position, c) in line.chars().enumerate() {
                let is_taxi_cell = row == s.row && position == 2 * s.col + 1;
                out.push(if is_taxi_cell { taxi_mark } else { c });
            }
            out.push('\n');
        }
        out.push_str(&frame);
        out.push('\n');
        let passenger = match s.passenger {
            Passenger::AtStand(i) => format!("at {}", stands[i].name),
            Passenger::InTaxi => "in the taxi".to_string(),
        };
        out.push_str(&format!(
            "taxi ({},{}), passenger {}, destination {}\n",
            s.row, s.col, passenger, stands[s.destination].name
        ));
        Ok(out)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::taxi::TaxiState;

    #[test]
    fn labels_name_the_stands() {
        let taxi = Taxi::classic();
        let s = taxi.encode(&TaxiState { row: 2, col: 3, passenger: Passenger::AtStand(0), destination: 3 }).unwrap();
        assert_eq!(taxi.state_label(s).unwrap(), "taxi(2,3) passenger=R destination=B");
        let s = taxi.encode(&TaxiState { row: 0, col: 4, passenger: Passenger::InTaxi, destination: 2 }).unwrap();
        assert_eq!(taxi.state_label(s).unwrap(), "taxi(0,4) passenger=taxi destination=Y");
        assert!(matches!(taxi.state_label(500), Err(TaxiError::StateOutOfRange { state: 500, n_states: 500 })));
    }

    #[test]
    fn render_draws_the_taxi_on_the_map() {
        let taxi = Taxi::classic();
        let s = taxi.encode(&TaxiState { row: 1, col: 3, passenger: Passenger::AtStand(2), destination: 1 }).unwrap();
        let expected = "\
+---------+
|R: | : :G|
| : | :T: |
| : : : : |
| | : | : |
|Y| : |B: |
+---------+
taxi (1,3), passenger at Y, destination G
";
        assert_eq!(taxi.render(s).unwrap(), expected);
    }

    #[test]
    fn render_marks_a_riding_passenger_even_on_a_stand() {
        let taxi = Taxi::classic();
        let s = taxi.encode(&TaxiState { row: 4, col: 3, passenger: Passenger::InTaxi, destination: 0 }).unwrap();
        let expected = "\
+---------+
|R: | : :G|
| : | : : |
| : : : : |
| | : | : |
|Y| : |@: |
+---------+
taxi (4,3), passenger in the taxi, destination R
";
        assert_eq!(taxi.render(s).unwrap(), expected);
        assert!(taxi.render(10_000).is_err());
    }

    #[test]
    fn the_large_map_renders_too() {
        let taxi = Taxi::large();
        let text = taxi.render(0).unwrap();
        assert_eq!(text.lines().count(), 13);
        assert!(text.starts_with("+-------------------+\n|T: : | : :Y: : |C: |\n"));
    }
}
