//! help-teach: the teachers of the apprenticeship protocol and the instructors of the
//! instruction loop, simulated for experiments.
//!
//! A simulated teacher implements the same `help_mdp::Teacher` (or `Instructor`) trait a human
//! session does, so learners cannot tell them apart. Simulations know the true MDP's optimal
//! values and may be noisy, tired, late or on a budget.

pub mod instructor;
pub mod session;
pub mod teacher;

pub use instructor::{
    AssociativeInstructor, AssociativeParams, DirectiveInstructor, DirectiveParams, HumanLike, InstructorError,
    InstructorMemory, MotivationalInstructor, MotivationalParams, OptimalQ, SimulatedInstructor, Timing,
};
pub use teacher::{
    evaluate_mixed_policy, EvaluationLimits, PolicyTeacher, SimulatedTeacher, TeacherConfig, TeacherError,
    TeacherMemory, TraceRule, TraceWhen,
};
