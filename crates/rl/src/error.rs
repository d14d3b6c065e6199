//! The error type of help-rl: a bad hyperparameter, an index or reward a learner cannot use, or
//! an MDP that could not be built from a learned model.
//!
//! Every message says what was wrong and what to try. Hyperparameters are checked once, by the
//! `check` methods of the `*Params` types, before any learner is built.

use help_mdp::MdpError;

/// What can go wrong when configuring or feeding a learner.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum RlError {
    /// A hyperparameter outside its allowed range.
    #[error("{name} = {value} is invalid: {expected}")]
    BadParameter {
        /// Parameter name.
        name: &'static str,
        /// The value given, rendered.
        value: String,
        /// What is allowed, and what to try.
        expected: &'static str,
    },
    /// A state index outside `0..n_states`.
    #[error("state {state} is out of range: the learner was built for {n_states} states (valid states are 0 to {}); build it with the environment's n_states", .n_states.saturating_sub(1))]
    StateOutOfRange {
        /// The offending index.
        state: usize,
        /// Number of states the learner knows.
        n_states: usize,
    },
    /// An action index outside `0..n_actions`.
    #[error("action {action} is out of range: the learner was built for {n_actions} actions (valid actions are 0 to {}); build it with the environment's n_actions", .n_actions.saturating_sub(1))]
    ActionOutOfRange {
        /// The offending index.
        action: usize,
        /// Number of actions the learner knows.
        n_actions: usize,
    },
    /// A reward that is NaN or infinite.
    #[error("reward {reward} for state {state}, action {action} is not a finite number: check the environment or the instructor's input")]
    NonFiniteReward {
        /// State of the transition.
        state: usize,
        /// Action of the transition.
        action: usize,
        /// The reward given.
        reward: f64,
    },
    /// A model handed to the planner is not a probability distribution over outcomes.
    #[error("the outcomes given for state {state}, action {action} {problem}: give at least one outcome, probabilities in [0, 1] summing to 1")]
    BadOutcomes {
        /// State of the pair.
        state: usize,
        /// Action of the pair.
        action: usize,
        /// What is wrong with them.
        problem: String,
    },
    /// Building an MDP from a learned model failed.
    #[error(transparent)]
    Mdp(#[from] MdpError),
}
