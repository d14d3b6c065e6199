//! The one place an [`AgentConfig`] becomes a learner: apprentices for Algorithm 1 (experiments
//! of kind `apprenticeship` and the studio's Taxi sessions) and instructed learners for the
//! paused-world loop (experiments of kind `instruction` and the studio's highway sessions).
//!
//! Experiment files and study files name learners with the same `agent = { type = ..., ... }`
//! tables, so a condition of a human study can run exactly the learner of a simulated arm. The
//! learners' own parameter checks (`...Params::check`) run here.

use crate::config::{AgentConfig, EffectCounting, LockFlips, RobotSetting};
use crate::domains::{Domain, Extra};
use help_domains::robot_taxi::RobotTaxiSetting;
use help_mdp::{Agent, InstructedLearner, ObjectView};
use help_rl::{DoormaxAgent, DoormaxParams, EffectCondition, LockDynamics, MbpAgent, MbpParams, NamedEffects};
use help_rl::{FactoredRmaxAgent, FactoredRmaxParams};
use help_rl::{InstructedQLearning, InstructedRMax, InstructionOptions, QLearningParams, RMax, RMaxParams};

/// The domain's object view, which DOORmax and the MBP learners read.
fn view(domain: &Domain) -> anyhow::Result<&dyn ObjectView> {
    match &domain.view {
        Some(view) => Ok(view.as_ref()),
        None => anyhow::bail!("domain {} has no object-oriented view for this agent", domain.name),
    }
}

/// The checked Q-learning parameters of a `q-learning` agent (for both loops). Panics on another
/// kind of agent.
fn q_learning_params(
    agent: &AgentConfig,
    n_states: usize,
    n_actions: usize,
    gamma: f64,
) -> anyhow::Result<help_rl::ValidQLearningParams> {
    let AgentConfig::QLearning { alpha, epsilon, q_init, alpha_power, epsilon_decay } = *agent else {
        unreachable!("q_learning_params is called for q-learning agents only")
    };
    Ok(QLearningParams::new(n_states, n_actions, gamma)
        .alpha(alpha)
        .alpha_power(alpha_power)
        .epsilon(epsilon)
        .epsilon_decay(epsilon_decay)
        .q_init(q_init)
        .check()?)
}

/// An agent for Algorithm 1 on `domain` with discount `gamma`.
pub fn apprentice(agent: &AgentConfig, domain: &Domain, gamma: f64) -> anyhow::Result<Box<dyn Agent + Send>> {
    let (n_states, n_actions) = (domain.mdp.n_states(), domain.mdp.n_actions());
    Ok(match *agent {
        AgentConfig::QLearning { .. } => {
            Box::new(help_rl::QLearning::new(q_learning_params(agent, n_states, n_actions, gamma)?))
        }
        AgentConfig::Rmax { m, rmax } => {
            let params = RMaxParams::new(n_states, n_actions, gamma, rmax).m(m);
            Box::new(RMax::new(params.check()?))
        }
        AgentConfig::FactoredRmax { m, rmax } => {
            let Some(factored) = &domain.factored else {
                anyhow::bail!("domain {} has no factored (DBN) view for factored-rmax", domain.name);
            };
            let params = FactoredRmaxParams::new(gamma, rmax).m(m).check()?;
            Box::new(FactoredRmaxAgent::factored_rmax(factored.as_ref(), n_states, n_actions, &params)?)
        }
        AgentConfig::Doormax { rmax, k } => {
            let params = DoormaxParams::new(gamma, rmax).k(k).check()?;
            Box::new(DoormaxAgent::new(view(domain)?, n_states, n_actions, &params)?)
        }
        AgentConfig::MbpDoormaxBlend { default_reward, safe_cost, rmax } => {
            let params = MbpParams::new(gamma, default_reward).check()?;
            let agent = MbpAgent::doormax(view(domain)?, n_states, n_actions, &params)?;
            Box::new(agent.blending(safe_cost, help_rl::optimistic_value(rmax, gamma)?)?)
        }
        AgentConfig::MbpDoormax { default_reward } | AgentConfig::MbpDoormaxThesis { default_reward } => {
            let conditions = match agent {
                AgentConfig::MbpDoormaxThesis { .. } => help_rl::MbpConditions::MostSpecific,
                _ => help_rl::MbpConditions::MostGeneral,
            };
            let params = MbpParams::new(gamma, default_reward).conditions(conditions).check()?;
            Box::new(MbpAgent::doormax(view(domain)?, n_states, n_actions, &params)?)
        }
        AgentConfig::MbpLock { flips, default_reward } => {
            let Extra::Lock { unlock_action } = domain.extra else {
                anyhow::bail!("agent mbp-lock needs the lock domain, not {}", domain.name);
            };
            let dynamics = match flips {
                LockFlips::Given => LockDynamics::Given(domain.mdp.clone()),
                LockFlips::Learned => LockDynamics::Learned,
            };
            let params = MbpParams::new(gamma, default_reward).check()?;
            Box::new(MbpAgent::conjunction_lock(view(domain)?, n_states, n_actions, unlock_action, dynamics, &params)?)
        }
        AgentConfig::LockConjunction { .. } => {
            anyhow::bail!("lock-conjunction agents run in experiments of kind lock, which draw a lock per seed")
        }
        AgentConfig::MbpRobot { setting, m, default_reward, counting, replan_tolerance, safe_cost, rmax } => {
            if domain.extra != Extra::RobotTaxi {
                anyhow::bail!("agent mbp-robot needs the robot-taxi domain, not {}", domain.name);
            }
            let setting = match setting {
                RobotSetting::WallsGiven => RobotTaxiSetting::WallsGiven,
                RobotSetting::WallsLearned => RobotTaxiSetting::WallsLearned,
            };
            let Some(effects) = domain.effects.clone() else {
                anyhow::bail!("agent mbp-robot needs a domain with named effects, not {}", domain.name);
            };
            // Each condition is learned where it holds and used where its scope holds (with the
            // walls given: everywhere, blocked movements staying put).
            let conditions = (0..n_actions)
                .map(|a| {
                    let scoped = |c: &help_domains::robot_taxi::Condition| {
                        let scope = setting.scope(c);
                        EffectCondition::new(scope.mask, scope.values).learned_where(c.mask, c.values)
                    };
                    setting.conditions(a).iter().map(scoped).collect()
                })
                .collect();
            let named = NamedEffects { effects, conditions, obstacles_given: setting.walls_given() };
            let params = MbpParams::new(gamma, default_reward).check()?;
            let model =
                help_rl::StochasticEffects::mbp_named(view(domain)?, n_states, n_actions, named, m, default_reward)?;
            let model = match counting {
                EffectCounting::Frozen => model,
                EffectCounting::KeepCounting => model.keep_counting(replan_tolerance)?,
            };
            let agent = MbpAgent::with_effects(model, &params)?;
            match (safe_cost, rmax) {
                (Some(cost), Some(rmax)) => Box::new(agent.blending(cost, help_rl::optimistic_value(rmax, gamma)?)?),
                _ => Box::new(agent),
            }
        }
    })
}

/// A learner for the paused-world instruction loop on `domain` with discount `gamma`: Q-learning
/// or R-Max, reading the domain's features when it has them (for rewards carried by features);
/// `veto`: whether a directive override vetoes the proposed action in that state.
pub fn instructed(
    agent: &AgentConfig,
    domain: &Domain,
    gamma: f64,
    veto: bool,
) -> anyhow::Result<Box<dyn InstructedLearner + Send>> {
    let (n_states, n_actions) = (domain.mdp.n_states(), domain.mdp.n_actions());
    let mut options = match &domain.features {
        Some(features) => InstructionOptions::with_features(features.clone()),
        None => InstructionOptions::default(),
    };
    options.veto_overridden = veto;
    Ok(match *agent {
        AgentConfig::QLearning { .. } => {
            Box::new(InstructedQLearning::new(q_learning_params(agent, n_states, n_actions, gamma)?, options)?)
        }
        AgentConfig::Rmax { m, rmax } => {
            let params = RMaxParams::new(n_states, n_actions, gamma, rmax).m(m).check()?;
            // A vetoed action is planned at the worst discounted value the domain allows.
            let worst = domain.mdp.max_abs_reward();
            Box::new(InstructedRMax::new(params, options, -worst / (1.0 - gamma))?)
        }
        _ => anyhow::bail!("instruction takes q-learning or rmax learners"),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn learners_that_need_a_view_or_a_domain_say_which() {
        let highway = crate::domains::build("highway", &toml::Table::new()).unwrap();
        let doormax = AgentConfig::Doormax { rmax: 20.0, k: 3 };
        let e = apprentice(&doormax, &highway, 0.95).err().expect("the highway has no OO view");
        assert!(e.to_string().contains("object-oriented view"), "{e}");
        let lock = AgentConfig::MbpLock { flips: LockFlips::Given, default_reward: -1.0 };
        let taxi = crate::domains::build("taxi", &toml::Table::new()).unwrap();
        assert!(apprentice(&lock, &taxi, 0.95).err().unwrap().to_string().contains("lock domain"));
        let factored = AgentConfig::FactoredRmax { m: 1, rmax: 1.0 };
        assert!(apprentice(&factored, &highway, 0.95).err().unwrap().to_string().contains("factored (DBN) view"));
        let e = instructed(&AgentConfig::MbpDoormax { default_reward: -1.0 }, &highway, 0.95, true).err().unwrap();
        assert!(e.to_string().contains("q-learning or rmax"), "{e}");
    }

    #[test]
    fn a_learner_parameter_out_of_range_is_refused_by_its_own_check() {
        let taxi = crate::domains::build("taxi", &toml::Table::new()).unwrap();
        let bad =
            AgentConfig::QLearning { alpha: 0.0, epsilon: 0.1, q_init: 0.0, alpha_power: 0.0, epsilon_decay: 1.0 };
        assert!(apprentice(&bad, &taxi, 0.95).is_err());
        assert!(instructed(&bad, &taxi, 0.95, true).is_err());
        let good =
            AgentConfig::QLearning { alpha: 0.5, epsilon: 0.1, q_init: 0.0, alpha_power: 0.0, epsilon_decay: 1.0 };
        let agent = apprentice(&good, &taxi, 0.95).unwrap();
        // A fresh Q-learner with q_init 0 is greedy on the lowest action everywhere.
        assert_eq!(agent.greedy_policy().action(0), 0);
    }
}
