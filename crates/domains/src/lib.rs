//! help-domains: the worlds HELP agents learn in.
//!
//! Each domain is a pure [`help_mdp::Environment`] (a step depends only on the state, the
//! action and the random number generator handed in) and, being enumerable, also gives its
//! [`help_mdp::TabularMdp`] for exact planning and evaluation. Domains that learners model
//! through objects offer the [`help_mdp::ObjectView`] as well. This crate depends on `help-mdp`
//! only; learners (`help-rl`) never name a concrete domain.
//!
//! - [`taxi`]: Dietterich's Taxi with exactly Gymnasium Taxi-v3's dynamics, on the 5x5 map or
//!   the 10x10 one with 8 stands, with the OO-MDP view of Diuk, Cohen and Littman (2008).
//! - [`registry`]: the named domains (`taxi`, `taxi10`, `lock`, `highway`, `robot-taxi`) with
//!   their parameters, built from one table by the command line and the Python binding alike.

pub mod combination_lock;
pub mod highway;
pub mod registry;
pub mod robot_taxi;
pub mod taxi;

pub use taxi::{Passenger, Taxi, TaxiAction, TaxiError, TaxiMap, TaxiState};
