//! The error type of the simulated teachers: a teacher parameter out of range, a policy that
//! does not fit the MDP, or an MDP computation (solving, evaluating) that failed.
//!
//! Every message says what was wrong and what to try; building a teacher never panics.

use help_mdp::MdpError;

/// What can go wrong when building a simulated teacher.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum TeacherError {
    /// The accuracy epsilon is negative or not finite.
    #[error(
        "teacher epsilon = {0} is invalid: use a finite number >= 0 (0 corrects every worse action, 1e-6 is typical)"
    )]
    BadEpsilon(f64),
    /// The noise probability is outside [0, 1].
    #[error("teacher noise p = {0} is not a probability: use a value in [0, 1] (0 is the noiseless teacher)")]
    BadNoise(f64),
    /// The fraction of states with a wrong action is outside [0, 1].
    #[error("the fraction of states where the teacher takes a wrong action is {0}: use a value in [0, 1] (0 is the optimal teacher)")]
    BadWrongFraction(f64),
    /// A trace horizon of 0 steps.
    #[error("the teacher's trace horizon is 0: give at least 1 step (usually the protocol's horizon H)")]
    ZeroHorizon,
    /// The evaluation tolerance is not a positive finite number, or no sweep is allowed.
    #[error("policy evaluation needs a positive finite tolerance and at least one sweep (got tolerance {tolerance}, max_sweeps {max_sweeps}): try 1e-12 and 1,000,000")]
    BadEvaluationLimits {
        /// The tolerance given.
        tolerance: f64,
        /// The sweep limit given.
        max_sweeps: usize,
    },
    /// The policy does not have one action per state of the MDP.
    #[error("the teacher's policy has {got} actions but the MDP has {expected} states: give one action per state")]
    PolicySize {
        /// Length of the policy.
        got: usize,
        /// Number of states of the MDP.
        expected: usize,
    },
    /// The policy names an action the MDP does not have.
    #[error("the teacher's policy takes action {action} in state {state} but the MDP has {n_actions} actions (valid actions are 0 to {})", .n_actions.saturating_sub(1))]
    PolicyAction {
        /// The state.
        state: usize,
        /// The action the policy takes there.
        action: usize,
        /// Number of actions of the MDP.
        n_actions: usize,
    },
    /// A remembered state this teacher cannot be in (see [`crate::SimulatedTeacher::resume`]).
    #[error("cannot resume the teacher: {0}")]
    BadMemory(String),
    /// Solving or evaluating the MDP failed (e.g. value iteration did not converge).
    #[error(transparent)]
    Mdp(#[from] MdpError),
}
