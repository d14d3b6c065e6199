//! The error type of help-mdp: a bad MDP, a bad parameter, or a computation that did not converge.
//!
//! Every message says what was wrong and what to try; the library never panics on bad input.

/// Why sweeps run out, and what to do, at discount `gamma`.
fn not_converged_advice(gamma: f64) -> String {
    if gamma >= 1.0 {
        return "with gamma = 1 some policy never reaches a terminal state: use gamma < 1 or raise max_sweeps".into();
    }
    // Each sweep shrinks the error by a factor gamma at worst, so the sweeps needed grow as
    // 1 / (1 - gamma).
    format!(
        "with gamma = {gamma} each sweep shrinks the error only by a factor gamma, so it needs on the order of 1/(1 - gamma) = {:.3e} sweeps or more: use a smaller gamma or raise max_sweeps",
        1.0 / (1.0 - gamma)
    )
}

/// What can go wrong when building, solving or running an MDP.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum MdpError {
    /// The MDP has no states or no actions.
    #[error("an MDP needs at least one state and one action (got {n_states} states, {n_actions} actions)")]
    Empty {
        /// Number of states given.
        n_states: usize,
        /// Number of actions given.
        n_actions: usize,
    },
    /// A state index is outside `0..n_states`.
    #[error("state {state} is out of range: the MDP has {n_states} states; valid states are 0 to {}", .n_states.saturating_sub(1))]
    StateOutOfRange {
        /// The offending index.
        state: usize,
        /// Number of states.
        n_states: usize,
    },
    /// An action index is outside `0..n_actions`.
    #[error("action {action} is out of range: the MDP has {n_actions} actions; valid actions are 0 to {}", .n_actions.saturating_sub(1))]
    ActionOutOfRange {
        /// The offending index.
        action: usize,
        /// Number of actions.
        n_actions: usize,
    },
    /// The outcome probabilities of a state-action pair do not sum to 1.
    #[error(
        "the outcome probabilities of state {state}, action {action} sum to {sum}, not 1: check the transition table"
    )]
    ProbabilitiesDoNotSumToOne {
        /// State of the pair.
        state: usize,
        /// Action of the pair.
        action: usize,
        /// The sum found.
        sum: f64,
    },
    /// A probability is negative, above 1 or not finite.
    #[error("state {state}, action {action} has probability {probability}: probabilities must lie in [0, 1]")]
    BadProbability {
        /// State of the pair.
        state: usize,
        /// Action of the pair.
        action: usize,
        /// The probability found.
        probability: f64,
    },
    /// A reward is NaN or infinite.
    #[error("state {state}, action {action} has reward {reward}: rewards must be finite numbers")]
    NonFiniteReward {
        /// State of the pair.
        state: usize,
        /// Action of the pair.
        action: usize,
        /// The reward found.
        reward: f64,
    },
    /// A state-action pair was given no outcome.
    #[error("state {state}, action {action} has no outcome: every pair needs at least one")]
    NoOutcome {
        /// State of the pair.
        state: usize,
        /// Action of the pair.
        action: usize,
    },
    /// The start distribution is empty or does not sum to 1.
    #[error("the start distribution {problem}: give at least one start state with probabilities summing to 1")]
    BadStartDistribution {
        /// What is wrong with it.
        problem: String,
    },
    /// A discount factor outside [0, 1].
    #[error("gamma = {0} is not a discount factor: use a value in [0, 1] (1 only on episodic MDPs)")]
    BadDiscount(f64),
    /// A parameter outside its allowed range.
    #[error("{name} = {value} is invalid: {expected}")]
    BadParameter {
        /// Parameter name.
        name: &'static str,
        /// The value given, rendered.
        value: String,
        /// What is allowed.
        expected: &'static str,
    },
    /// Value iteration or policy evaluation did not converge.
    #[error("{what} did not converge in {sweeps} sweeps (last change {residual:e}); {}", not_converged_advice(*.gamma))]
    NotConverged {
        /// Which computation.
        what: &'static str,
        /// Sweeps done.
        sweeps: usize,
        /// Largest value change in the last sweep.
        residual: f64,
        /// The discount it ran with.
        gamma: f64,
    },
    /// The caller asked a long computation to stop.
    #[error("{what} was interrupted after {sweeps} sweeps")]
    Interrupted {
        /// Which computation.
        what: &'static str,
        /// Sweeps done.
        sweeps: usize,
    },
    /// A policy, value table or evaluation set does not match the MDP's size.
    #[error("{what} has length {got} but the MDP has {expected}")]
    SizeMismatch {
        /// What was mis-sized.
        what: &'static str,
        /// Length given.
        got: usize,
        /// Length expected.
        expected: usize,
    },
}

#[cfg(test)]
mod tests {
    use super::MdpError;

    #[test]
    fn out_of_range_messages_name_the_last_valid_index() {
        let state = MdpError::StateOutOfRange { state: 500, n_states: 500 }.to_string();
        assert_eq!(state, "state 500 is out of range: the MDP has 500 states; valid states are 0 to 499");
        let action = MdpError::ActionOutOfRange { action: 6, n_actions: 6 }.to_string();
        assert_eq!(action, "action 6 is out of range: the MDP has 6 actions; valid actions are 0 to 5");
        assert!(!state.contains("0..") && !action.contains("0.."), "no range that reads as inclusive");
    }
}
