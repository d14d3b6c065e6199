//! The object-oriented view of a state (Diuk, Cohen and Littman 2008) that DOORmax and the MBP
//! condition-effect learners read, so they never name a concrete domain.
//!
//! A domain offering this view exposes its state as integer attributes of objects and as the
//! truth values of relational terms; learners predict attribute changes and map them back to a
//! state index with [`ObjectView::state_from_attributes`].

/// A domain's OO-MDP view: attributes, terms, and the way back from attributes to a state.
pub trait ObjectView {
    /// Names of the attributes, e.g. `taxi.x`, in the order [`ObjectView::attributes`] returns them.
    fn attribute_names(&self) -> Vec<String>;

    /// The attribute values of `state`.
    fn attributes(&self, state: usize) -> Vec<i64>;

    /// Names of the terms, e.g. `touchN(taxi, wall)`, bit `i` of [`ObjectView::terms`] being term `i`.
    fn term_names(&self) -> Vec<String>;

    /// The truth values of the terms in `state`, as a bit set (at most 64 terms).
    fn terms(&self, state: usize) -> u64;

    /// The state with these attribute values, or `None` if no state has them (e.g. off the map).
    fn state_from_attributes(&self, attributes: &[i64]) -> Option<usize>;
}
