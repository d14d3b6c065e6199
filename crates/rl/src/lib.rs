//! help-rl: the learners of HELP's reinforcement-learning case studies.
//!
//! - [`QLearning`]: model-free tabular Q-learning with epsilon-greedy exploration
//!   (thesis section 4.2.2.1).
//! - [`RMax`]: model-based R-Max (thesis section 4.2.2.2, Algorithm 3), built from two reusable
//!   pieces: the [`TabularModel`] (counts, known after `m` visits, empirical outcomes) and the
//!   [`OptimisticPlanner`] (incremental value iteration with unknown pairs worth
//!   Rmax/(1-gamma)); [`FactoredRmaxAgent`] plans the same way on a DBN model ([`factored_rmax`]).
//! - The apprenticeship study (thesis chapter 3; Walsh, Subramanian, Littman and Diuk 2010):
//!   the KWIK, mistake-bound and MBP learner traits and the adaptors of Proposition 1
//!   ([`online`]), conjunction learners ([`conjunction`]), KWIK tables ([`kwik_tabular`]),
//!   DOORmax and its MBP counterpart over an OO-MDP view ([`doormax`]), the lock's conjunction
//!   model ([`lock_model`]), stochastic effects for the robot taxi ([`stochastic_effects`]), and
//!   the agent that plans on any of them ([`model_agent`]: [`DoormaxAgent`], [`MbpAgent`]).
//!
//! # Using a learner in your own code
//!
//! Describe your task as a [`help_mdp::TabularMdp`] (or implement [`help_mdp::Environment`]),
//! build a learner from checked parameters, and run it through Algorithm 1 (or your own loop of
//! `act` and `observe`); the [`help_mdp::Evaluator`] says when its greedy policy is optimal.
//!
//! ```
//! use help_mdp::{apprenticeship, rng_from_seed, Agent, Discount, EvaluationSet, Evaluator, NoTeacher};
//! use help_mdp::{TabularEnvironment, TabularMdpBuilder};
//! use help_rl::{RMax, RMaxParams};
//!
//! // A corridor 0 - 1 - 2 - 3: action 0 moves right (-1 a step, +10 and the end from 3), action 1 left.
//! let mut b = TabularMdpBuilder::new(4, 2);
//! for s in 0..4 {
//!     let right = if s == 3 { (3, 10.0, true) } else { (s + 1, -1.0, false) };
//!     b.outcome(s, 0, 1.0, right.0, right.1, right.2)?;
//!     b.outcome(s, 1, 1.0, s.saturating_sub(1), -1.0, false)?;
//! }
//! b.start(0, 1.0);
//! let mdp = b.build()?;
//!
//! let mut agent = RMax::new(RMaxParams::new(4, 2, 0.9, 10.0).m(1).check()?);
//! let evaluator = Evaluator::new(mdp.clone(), Discount::new(0.9)?, EvaluationSet::AllStates, 1e-6)?;
//! let config = apprenticeship::ProtocolConfig { horizon: 20, max_agent_steps: 500, max_episodes: 100 };
//! let env = TabularEnvironment::new(mdp);
//! let outcome = apprenticeship::run(&env, &mut agent, &mut NoTeacher, &evaluator, &config, &mut rng_from_seed(7))?;
//!
//! assert!(outcome.steps_to_optimal.is_some(), "R-Max explores every pair once, then plans");
//! assert!((0..4).all(|s| agent.greedy_policy().action(s) == 0), "always right");
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
//!
//! Every learner implements [`help_mdp::Agent`] and is built from checked hyperparameters
//! (`XParams::new(required...).option(value).check()?`). This crate depends only on help-mdp:
//! a learner never names a concrete domain, it only needs `n_states` and `n_actions`. There is
//! no I/O and no global random number generator; given a seed, a run is deterministic.

mod error;
mod greedy;
pub mod instructed;
mod model;
mod planner;
mod q_learning;
mod rmax;

// The apprenticeship case study (thesis chapter 3): online learners, OO-MDP model learners, agents.
pub mod conjunction;
pub mod doormax;
pub mod doormax_general;
pub mod factored_rmax;
pub mod kwik_tabular;
pub mod lock_agents;
pub mod lock_model;
pub mod model_agent;
pub mod online;
pub mod oo_table;
pub mod stochastic_effects;
#[cfg(test)]
mod test_worlds;

pub use conjunction::{Conjunction, KwikConjunctions, MbConjunction};
pub use doormax::{
    Condition, Doormax, DoormaxAgent, DoormaxParams, EffectType, MbpConditions, RewardLearning, ValidDoormaxParams,
};
pub use doormax_general::GeneralConditions;
pub use error::RlError;
pub use factored_rmax::{FactoredModel, FactoredRmaxAgent, FactoredRmaxParams, ValidFactoredRmaxParams};
pub use greedy::{argmax_lowest, optimistic_value, TIE_TOLERANCE};
pub use instructed::{InstructedQLearning, InstructedRMax, InstructionOptions};
pub use kwik_tabular::{KwikTabular, Sample};
pub use lock_agents::{ConjunctionLearner, LockAgent};
pub use lock_model::{ConjunctionLockModel, LockDynamics};
pub use model::{ObservedOutcome, Recorded, TabularModel};
pub use model_agent::{BoxedModel, MbpAgent, MbpParams, ModelAgent, ModelChange, ModelLearner, ValidMbpParams};
pub use online::{KwikLearner, KwikToMbp, MbToMbp, MbpLearner, MistakeBoundLearner};
pub use oo_table::{ConditionRewards, OoTable, TermRewards};
pub use planner::OptimisticPlanner;
pub use q_learning::{QLearning, QLearningParams, ValidQLearningParams};
pub use rmax::{RMax, RMaxParams, ValidRMaxParams};
pub use stochastic_effects::{Effect, EffectCondition, EffectOutcome, NamedEffects, StochasticEffects};
