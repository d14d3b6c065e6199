//! help-rl: the learners of HELP's reinforcement-learning case studies.
//!
//! - [`QLearning`]: model-free tabular Q-learning with epsilon-greedy exploration
//!   (thesis section 4.2.2.1).
//! - [`RMax`]: model-based R-Max (thesis section 4.2.2.2, Algorithm 3), built from two reusable
//!   pieces: the [`TabularModel`] (counts, known after `m` visits, empirical outcomes) and the
//!   [`OptimisticPlanner`] (incremental value iteration with unknown pairs worth
//!   Rmax/(1-gamma)).
//!
//! Every learner implements [`help_mdp::Agent`] and is built from checked hyperparameters
//! (`XParams::new(required...).option(value).check()?`). This crate depends only on help-mdp:
//! a learner never names a concrete domain, it only needs `n_states` and `n_actions`. There is
//! no I/O and no global random number generator; given a seed, a run is deterministic.

mod error;
mod greedy;
mod model;
mod planner;
mod q_learning;
mod rmax;

pub use error::RlError;
pub use greedy::{argmax_lowest, optimistic_value, TIE_TOLERANCE};
pub use model::{ObservedOutcome, Recorded, TabularModel};
pub use planner::OptimisticPlanner;
pub use q_learning::{QLearning, QLearningParams, ValidQLearningParams};
pub use rmax::{RMax, RMaxParams, ValidRMaxParams};
