//! The feature view of a state: the small set of features a person sees and judges (thesis
//! section 4.3.1), used to carry a human reward over to unseen states with the same features.
//!
//! A domain offering this view (the highway: collision, off-road left, off-road right, lane)
//! maps every state to one of a few *feature configurations*; the instructed learners of
//! help-rl read only that index, so they never name a concrete domain. Its neighbour
//! `object_view` is the richer OO-MDP view of the apprenticeship study.

use crate::MdpError;

/// A domain's feature view: named integer features per state and the configuration index they
/// make up.
pub trait FeatureView {
    /// Names of the features, in the order [`FeatureView::features`] returns them.
    fn feature_names(&self) -> Vec<String>;

    /// The feature values of `state` (booleans as 0/1). `state` must be in range.
    fn features(&self, state: usize) -> Vec<i64>;

    /// How many distinct feature configurations there are (the range of
    /// [`FeatureView::configuration`]).
    fn n_configurations(&self) -> usize;

    /// The index, in `0..n_configurations()`, of `state`'s feature configuration: two states
    /// have the same index exactly when all their features agree. `state` must be in range.
    fn configuration(&self, state: usize) -> usize;
}

/// Every state's feature configuration, tabulated once from a [`FeatureView`] so a learner can
/// look it up without holding the domain.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct FeatureTable {
    n_configurations: usize,
    configuration_of: Vec<usize>,
}

impl FeatureTable {
    /// Tabulates `view` for states `0..n_states`.
    ///
    /// # Errors
    /// `n_states = 0`, no configurations, or a configuration index out of range (a broken view).
    pub fn from_view(view: &dyn FeatureView, n_states: usize) -> Result<Self, MdpError> {
        let configuration_of = (0..n_states).map(|s| view.configuration(s)).collect();
        Self::new(view.n_configurations(), configuration_of)
    }

    /// A table from explicit indices, one per state.
    ///
    /// # Errors
    /// An empty table, `n_configurations = 0`, or an index `>= n_configurations`.
    pub fn new(n_configurations: usize, configuration_of: Vec<usize>) -> Result<Self, MdpError> {
        if configuration_of.is_empty() || n_configurations == 0 {
            return Err(MdpError::BadParameter {
                name: "feature table",
                value: format!("{} states, {n_configurations} configurations", configuration_of.len()),
                expected: "at least one state and one configuration",
            });
        }
        if let Some((state, &c)) = configuration_of.iter().enumerate().find(|(_, &c)| c >= n_configurations) {
            return Err(MdpError::BadParameter {
                name: "feature configuration",
                value: format!("{c} for state {state}"),
                expected: "an index below n_configurations: check the domain's FeatureView",
            });
        }
        Ok(Self { n_configurations, configuration_of })
    }

    /// The table that gives every state its own configuration (no carry-over at all).
    pub fn identity(n_states: usize) -> Result<Self, MdpError> {
        Self::new(n_states, (0..n_states).collect())
    }

    /// Number of configurations.
    pub fn n_configurations(&self) -> usize {
        self.n_configurations
    }

    /// Number of states tabulated.
    pub fn n_states(&self) -> usize {
        self.configuration_of.len()
    }

    /// The configuration of `state`. Panics if `state` is out of range.
    pub fn configuration(&self, state: usize) -> usize {
        self.configuration_of[state]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    struct Parity;

    impl FeatureView for Parity {
        fn feature_names(&self) -> Vec<String> {
            vec!["odd".into()]
        }
        fn features(&self, state: usize) -> Vec<i64> {
            vec![(state % 2) as i64]
        }
        fn n_configurations(&self) -> usize {
            2
        }
        fn configuration(&self, state: usize) -> usize {
            state % 2
        }
    }

    #[test]
    fn a_view_is_tabulated_and_checked() {
        let t = FeatureTable::from_view(&Parity, 5).unwrap();
        assert_eq!((t.n_states(), t.n_configurations()), (5, 2));
        assert_eq!(t.configuration(3), 1);
        assert!(FeatureTable::from_view(&Parity, 0).is_err());
        assert!(FeatureTable::new(2, vec![0, 2]).is_err());
        assert_eq!(FeatureTable::identity(3).unwrap().configuration(2), 2);
    }
}
