//! The effect view of a domain: a finite set of named effects (changes a transition can have,
//! in whatever frame the domain's dynamics are simplest) that condition-effect learners count,
//! so they never name a concrete domain.
//!
//! Attribute deltas ([`crate::ObjectView`]) describe effects in a fixed frame; some domains'
//! noise is simple only in another one (the robot taxi's motions are relative to its heading:
//! "one cell ahead" is +x facing east and +y facing north). Such a domain numbers its effects
//! `0..n_effects` and says which effect took one state to another and where an effect leads.

/// A domain's effects: which one a transition had, and where one leads from a state.
pub trait EffectView {
    /// Number of effects; they are numbered `0..n_effects()`.
    fn n_effects(&self) -> usize;

    /// The effect that took `state` to `next_state`, or `None` if no single effect does (or an
    /// index is out of range).
    fn effect_of(&self, state: usize, next_state: usize) -> Option<usize>;

    /// The state `effect` leads to from `state` when nothing stops it, or `None` if it cannot
    /// happen there (e.g. it would leave the map) or an index is out of range.
    fn apply_effect(&self, state: usize, effect: usize) -> Option<usize>;

    /// The state `effect` leads to from `state` under the domain's known obstacle rule (e.g. a
    /// movement into a wall leaves the agent in place while the rest of the effect happens), or
    /// `None` if it cannot happen there. A learner told that obstacles are given uses this one.
    /// Default: [`EffectView::apply_effect`].
    fn apply_effect_blocked(&self, state: usize, effect: usize) -> Option<usize> {
        self.apply_effect(state, effect)
    }
}
