//! The error type of the taxi domain: a map text that does not parse, or a state or state
//! component out of range.
//!
//! Map errors come from [`TaxiMap::parse`](super::TaxiMap::parse); range errors from
//! [`Taxi::encode`](super::Taxi::encode), [`Taxi::decode`](super::Taxi::decode) and the renders.
//! Every message says what was wrong and what to try.

/// What can go wrong when building a taxi map or naming a taxi state.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum TaxiError {
    /// The map text has no grid rows.
    #[error("the taxi map has no rows: give one text row per grid row, such as \"|R: | : :G|\"")]
    EmptyMap,
    /// A grid row does not have the shape `|c?c?...c|` (odd length, at least 3).
    #[error(
        "map row {row} has {len} characters: a row is `|`, then per column a cell and a separator \
         (2 * columns + 1 characters), as in \"|R: |G|\""
    )]
    BadRowWidth {
        /// Grid row (0 = top).
        row: usize,
        /// Its length in characters.
        len: usize,
    },
    /// The grid rows have different lengths.
    #[error("map row {row} has {len} characters but row 0 has {expected}: give every row the same number of columns")]
    RaggedRow {
        /// Grid row (0 = top).
        row: usize,
        /// Its length in characters.
        len: usize,
        /// The length of row 0.
        expected: usize,
    },
    /// A separator position holds something other than `:` or `|`, or the border is not `|`.
    #[error(
        "map row {row}, character {position} is {found:?}: separators must be `:` (open) or `|` (wall), \
         and the first and last character of a row must be `|`"
    )]
    BadSeparator {
        /// Grid row (0 = top).
        row: usize,
        /// Character position in the row (0-based).
        position: usize,
        /// The character found.
        found: char,
    },
    /// A cell holds something other than a space or a stand letter.
    #[error("map row {row}, column {col} holds {found:?}: a cell is a space or a stand letter A-Z")]
    BadCell {
        /// Grid row (0 = top).
        row: usize,
        /// Grid column (0 = left).
        col: usize,
        /// The character found.
        found: char,
    },
    /// Two cells carry the same stand letter.
    #[error("stand {name} appears more than once in the map: give every stand its own letter")]
    DuplicateStand {
        /// The repeated letter.
        name: char,
    },
    /// Fewer than two stands: no start state would have the passenger away from its destination.
    #[error(
        "the map has {n_stands} stand(s): a taxi map needs at least 2 so that passenger and destination can differ"
    )]
    TooFewStands {
        /// Number of stands found.
        n_stands: usize,
    },
    /// The state space would be too large to tabulate.
    #[error(
        "a {n_rows}x{n_cols} map with {n_stands} stands has {n_states} states, more than the {max} supported: \
         use a smaller map or fewer stands"
    )]
    TooLarge {
        /// Grid rows.
        n_rows: usize,
        /// Grid columns.
        n_cols: usize,
        /// Stands.
        n_stands: usize,
        /// States the map would have (saturated at `usize::MAX`).
        n_states: usize,
        /// The largest supported number of states.
        max: usize,
    },
    /// A state index is outside `0..n_states`.
    #[error("state {state} is out of range: this taxi has {n_states} states; valid states are 0 to {}", .n_states.saturating_sub(1))]
    StateOutOfRange {
        /// The offending index.
        state: usize,
        /// Number of states.
        n_states: usize,
    },
    /// A component of a [`TaxiState`](super::TaxiState) is out of range for the map.
    #[error("{what} = {value} is out of range: it must be below {limit} on this map")]
    FieldOutOfRange {
        /// Which component (`row`, `col`, `passenger stand`, `destination`).
        what: &'static str,
        /// The value given.
        value: usize,
        /// The exclusive upper bound.
        limit: usize,
    },
}
