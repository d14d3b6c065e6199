//! The domains helplab can name on the command line (`solve`, `export-mdp`, experiment files),
//! each built from help-domains with its tabular MDP, labels, default discount and, where the
//! learners need it, its object-oriented view.
//!
//! Adding a domain means adding one arm to [`build`]; everything else (solve, export, the
//! apprenticeship study) works from the [`Domain`] it returns.

use crate::bad_input::bad_input;
use help_domains::combination_lock::{CombinationLock, LockConfig};
use help_domains::highway::Highway;
use help_domains::robot_taxi::RobotTaxi;
use help_domains::taxi::{Taxi, TaxiMap};
use help_mdp::instruction::CollisionTest;
use help_mdp::FeatureTable;
use help_mdp::{EffectView, Environment, FactoredView, ObjectView, TabularMdp};
use std::sync::Arc;

/// The names [`build`] accepts, with a one-line description each.
pub const DOMAINS: &[(&str, &str)] = &[
    ("taxi", "5x5 Taxi (Dietterich 2000), Gymnasium Taxi-v3 dynamics, 500 states, 6 actions"),
    ("taxi10", "10x10 Taxi with 8 stands (Dietterich 2000), same dynamics"),
    ("lock", "combination lock: n binary tumblers (param n, default 6), the first k matter (param k, default n)"),
    ("highway", "the highway of thesis section 4.2.1: 3 lanes between off-road columns, N oncoming cars (param n_cars, default 2)"),
    ("robot-taxi", "the robot taxi of thesis section 3.4.2: a noisy robot on a 40 x 40 inch table, 6000 states (param heading_slip, default 0)"),
];

/// The domains, one a line, for the commands' `--help`.
pub fn listing() -> String {
    let mut out = String::from("Domains:");
    for (name, description) in DOMAINS {
        out.push_str(&format!("\n  {name:<11} {description}"));
    }
    out
}

/// What a learner may need to know about a domain beyond its MDP.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Extra {
    /// Nothing.
    None,
    /// A combination lock, with the index of its unlock action.
    Lock {
        /// The unlock action.
        unlock_action: usize,
    },
    /// The robot taxi (its condition sets are in help-domains).
    RobotTaxi,
}

/// A domain ready to use: its environment, its true MDP and what to call things.
pub struct Domain {
    /// The name it was built from.
    pub name: String,
    /// The environment agents act in.
    pub env: Arc<dyn Environment + Send + Sync>,
    /// The object-oriented view, for DOORmax and the MBP learners.
    pub view: Option<Arc<dyn ObjectView + Send + Sync>>,
    /// The domain's named effects, for the condition-effect learners (the robot taxi's
    /// heading-relative motions).
    pub effects: Option<Arc<dyn EffectView + Send + Sync>>,
    /// The factored (DBN) view, for Factored R-Max.
    pub factored: Option<Arc<dyn FactoredView + Send + Sync>>,
    /// The true MDP (for exact solution and evaluation).
    pub mdp: TabularMdp,
    /// The discount used when none is given.
    pub default_gamma: f64,
    /// One name per action.
    pub action_names: Vec<String>,
    /// One label per state.
    pub state_labels: Vec<String>,
    /// Domain-specific facts some learners use.
    pub extra: Extra,
    /// Each state's feature configuration, to carry a human reward over to states alike.
    pub features: Option<FeatureTable>,
    /// Which transitions are collisions (the instruction loop counts them).
    pub collision: Option<CollisionTest>,
}

fn names<E: Environment>(env: &E) -> Vec<String> {
    (0..env.n_actions()).map(|a| env.action_name(a)).collect()
}

/// Reads an integer parameter with a default.
fn usize_param(domain: &str, params: &toml::Table, key: &str, default: usize) -> anyhow::Result<usize> {
    match params.get(key) {
        None => Ok(default),
        Some(toml::Value::Integer(v)) if *v >= 0 => Ok(*v as usize),
        Some(other) => Err(bad_input(format!("domain {domain:?}: {key} = {other} must be a whole number >= 0"))),
    }
}

/// Builds the domain called `name` with its parameters, or says which names and parameters exist.
pub fn build(name: &str, params: &toml::Table) -> anyhow::Result<Domain> {
    match name {
        "taxi" | "taxi10" => {
            refuse_params(name, params, &[])?;
            let map = if name == "taxi" { TaxiMap::classic() } else { TaxiMap::large() };
            let taxi = Arc::new(Taxi::new(map));
            let state_labels = (0..taxi.n_states()).map(|s| taxi.state_label(s)).collect::<Result<_, _>>()?;
            Ok(Domain {
                name: name.to_string(),
                mdp: taxi.tabular_mdp(),
                action_names: names(taxi.as_ref()),
                state_labels,
                env: taxi.clone(),
                view: Some(taxi.clone()),
                factored: Some(taxi),
                effects: None,
                default_gamma: 0.95,
                extra: Extra::None,
                features: None,
                collision: None,
            })
        }
        "lock" => {
            refuse_params(name, params, &["n", "k"])?;
            let n = usize_param(name, params, "n", 6)?;
            let k = usize_param(name, params, "k", n)?;
            let config = LockConfig::all_ones(n, k).map_err(|e| bad_input(format!("domain lock: {e}")))?;
            let lock = Arc::new(CombinationLock::new(&config).map_err(|e| bad_input(format!("domain lock: {e}")))?);
            let mdp = lock.tabular_mdp().map_err(|e| bad_input(format!("domain lock: {e}")))?;
            let state_labels = (0..lock.n_states()).map(|s| lock.state_label(s)).collect::<Result<_, _>>()?;
            Ok(Domain {
                name: format!("lock(n={n}, k={k})"),
                mdp,
                action_names: names(lock.as_ref()),
                state_labels,
                extra: Extra::Lock { unlock_action: lock.unlock_action() },
                env: lock.clone(),
                view: Some(lock),
                effects: None,
                factored: None,
                default_gamma: 0.95,
                features: None,
                collision: None,
            })
        }
        "robot-taxi" => {
            refuse_params(name, params, &["heading_slip"])?;
            let heading_slip = match params.get("heading_slip") {
                None => 0.0,
                Some(v) => v.as_float().ok_or_else(|| {
                    bad_input(format!("domain robot-taxi: heading_slip = {v}: use a probability such as 0.2"))
                })?,
            };
            let noise = help_domains::robot_taxi::MotionNoise { heading_slip, ..Default::default() };
            let robot = Arc::new(RobotTaxi::new(noise).map_err(|e| bad_input(format!("domain robot-taxi: {e}")))?);
            let state_labels = (0..robot.n_states()).map(|s| robot.state_label(s)).collect::<Result<_, _>>()?;
            Ok(Domain {
                name: if heading_slip > 0.0 {
                    format!("robot-taxi(heading_slip={heading_slip})")
                } else {
                    name.to_string()
                },
                mdp: robot.tabular_mdp(),
                action_names: names(robot.as_ref()),
                state_labels,
                env: robot.clone(),
                view: Some(robot.clone()),
                effects: Some(robot),
                factored: None,
                default_gamma: 0.95,
                extra: Extra::RobotTaxi,
                features: None,
                collision: None,
            })
        }
        "highway" => {
            refuse_params(name, params, &["n_cars"])?;
            let n_cars = usize_param(name, params, "n_cars", 2)?;
            let highway = Arc::new(Highway::new(n_cars).map_err(|e| bad_input(format!("domain highway: {e}")))?);
            let state_labels = (0..highway.n_states()).map(|s| highway.state_label(s)).collect::<Result<_, _>>()?;
            let features = FeatureTable::from_view(highway.as_ref(), highway.n_states())?;
            Ok(Domain {
                name: format!("highway(N={n_cars})"),
                mdp: highway.tabular_mdp(),
                action_names: names(highway.as_ref()),
                state_labels,
                collision: Some(highway.collision_test()),
                env: highway,
                view: None,
                effects: None,
                factored: None,
                default_gamma: 0.95,
                extra: Extra::None,
                features: Some(features),
            })
        }
        _ => {
            let names: Vec<&str> = DOMAINS.iter().map(|(n, _)| *n).collect();
            Err(bad_input(format!("unknown domain {name:?}: use one of {}", names.join(", "))))
        }
    }
}

/// An error naming the first parameter of `params` that is not in `known`.
fn refuse_params(domain: &str, params: &toml::Table, known: &[&str]) -> anyhow::Result<()> {
    match params.keys().find(|k| !known.contains(&k.as_str())) {
        None => Ok(()),
        Some(key) if known.is_empty() => {
            Err(bad_input(format!("domain {domain:?} takes no parameter, but {key:?} was given: remove it")))
        }
        Some(key) => Err(bad_input(format!(
            "domain {domain:?} has no parameter {key:?}: its parameters are {}",
            known.join(", ")
        ))),
    }
}
