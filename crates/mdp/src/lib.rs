//! help-mdp: the vocabulary every HELP case study shares.
//!
//! A checked [`TabularMdp`], exact planning ([`value_iteration`], [`evaluate_policy`]),
//! the [`Environment`] an agent acts in, the [`Transition`]s, [`Episode`]s and [`Trace`]s
//! it produces, the [`Agent`] and [`Teacher`] traits, the [`Evaluator`] that decides
//! whether a policy is optimal (DESIGN section 5), the apprenticeship protocol loop
//! of the thesis's Algorithm 1 ([`apprenticeship`]), and the paused-world instruction loop of
//! chapter 4 ([`instruction`], with the [`Instructor`] and [`InstructedLearner`] traits and the
//! [`FeatureView`] that carries a human reward over to states with the same features), and the
//! [`ObjectView`], [`EffectView`] and [`FactoredView`] through which model learners read a domain.
//! Domains (`help-domains`) and learners (`help-rl`) depend only on this crate, never on each
//! other.

mod agent;
pub mod apprenticeship;
mod effect_view;
mod environment;
mod error;
mod evaluation;
mod factored_view;
mod feature_view;
pub mod instruction;
mod journal;
mod object_view;
mod policy;
mod solve;
mod tabular;

pub use agent::{Agent, NoTeacher, Teacher, TraceRequest};
pub use effect_view::EffectView;
pub use environment::{Environment, Episode, Rng, TabularEnvironment, Trace, Transition};
pub use error::MdpError;
pub use evaluation::{EvaluationSet, Evaluator, PolicyReport};
pub use factored_view::FactoredView;
pub use feature_view::{FeatureTable, FeatureView};
pub use instruction::{
    ClusterId, Initiative, InstructedLearner, InstructedStep, InstructionView, Instructor, Intervention,
    InterventionKind, NoInstructor, Question,
};
pub use journal::{JournalError, JournaledAgent};
pub use object_view::ObjectView;
pub use policy::{evaluate_policy, evaluate_policy_from, improper_states, Policy};
pub use solve::{
    argmax_lowest, greedy_policy, q_values, value_iteration, value_iteration_until, Discount, ValueIterationConfig,
    ValueSweeper, Values, TIE_TOLERANCE,
};
pub use tabular::{Outcome, TabularMdp, TabularMdpBuilder};

/// Creates the seeded random number generator every HELP component uses.
///
/// There is no global RNG: a run is reproducible from the seed it was given.
pub fn rng_from_seed(seed: u64) -> Rng {
    use rand::SeedableRng;
    Rng::seed_from_u64(seed)
}
