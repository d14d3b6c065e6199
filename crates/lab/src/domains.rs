//! The domains helplab can name on the command line (`solve`, `export-mdp`, experiment files),
//! each built from help-domains with its tabular MDP, labels and default discount.
//!
//! Adding a domain means adding one arm to [`build`]; everything else (solve, export, the
//! apprenticeship study) works from the [`Domain`] it returns.

use crate::bad_input::bad_input;
use help_domains::taxi::{Taxi, TaxiMap};
use help_mdp::{Environment, TabularMdp};

/// The names [`build`] accepts, with a one-line description each.
pub const DOMAINS: &[(&str, &str)] = &[
    ("taxi", "5x5 Taxi (Dietterich 2000), Gymnasium Taxi-v3 dynamics, 500 states, 6 actions"),
    ("taxi10", "10x10 Taxi with 8 stands (Dietterich 2000), same dynamics"),
];

/// A domain ready to use: its environment, its true MDP and what to call things.
pub struct Domain {
    /// The name it was built from.
    pub name: String,
    /// The environment agents act in.
    pub env: Box<dyn Environment + Send + Sync>,
    /// The true MDP (for exact solution and evaluation).
    pub mdp: TabularMdp,
    /// The discount used when none is given.
    pub default_gamma: f64,
    /// One name per action.
    pub action_names: Vec<String>,
    /// One label per state.
    pub state_labels: Vec<String>,
}

/// Builds the domain called `name` with its parameters, or says which names and parameters exist.
pub fn build(name: &str, params: &toml::Table) -> anyhow::Result<Domain> {
    match name {
        "taxi" | "taxi10" => {
            refuse_params(name, params, &[])?;
            let map = if name == "taxi" { TaxiMap::classic() } else { TaxiMap::large() };
            let taxi = Taxi::new(map);
            let mdp = taxi.tabular_mdp();
            let action_names = (0..taxi.n_actions()).map(|a| taxi.action_name(a)).collect();
            let state_labels = (0..taxi.n_states()).map(|s| taxi.state_label(s)).collect::<Result<_, _>>()?;
            Ok(Domain {
                name: name.to_string(),
                env: Box::new(taxi),
                mdp,
                default_gamma: 0.95,
                action_names,
                state_labels,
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
