//! The error type of the simulated instructors: a parameter out of range, or a true MDP that
//! could not be solved for Q*.
//!
//! Every message says what was wrong and what to try.

use help_mdp::MdpError;

/// What can go wrong when building a simulated instructor.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum InstructorError {
    /// A parameter outside its allowed range.
    #[error("{name} = {value} is invalid: {expected}")]
    BadParameter {
        /// Parameter name.
        name: &'static str,
        /// The value given, rendered.
        value: String,
        /// What is allowed, and what to try.
        expected: &'static str,
    },
    /// A remembered state this instructor cannot be in (see [`crate::SimulatedInstructor::resume`]).
    #[error("cannot resume the instructor: {0}")]
    BadMemory(String),
    /// Solving the true MDP failed.
    #[error("cannot compute Q* of the true MDP: {0}")]
    Mdp(#[from] MdpError),
}
