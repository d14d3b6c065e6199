//! The domains helplab can name on the command line (`solve`, `export-mdp`, experiment files):
//! help-domains' one table ([`help_domains::registry`], shared with the Python binding), read
//! from TOML, with each domain's labels and the views the learners take.
//!
//! Adding a domain means adding it to that registry; everything else (solve, export, the
//! apprenticeship study) works from the [`Domain`] it returns.

use crate::bad_input::bad_input;
use help_domains::registry::{self, ParamValue, World};
use help_mdp::instruction::CollisionTest;
use help_mdp::FeatureTable;
use help_mdp::{EffectView, Environment, FactoredView, ObjectView, TabularMdp};
use std::sync::Arc;

/// The domains, one a line, for the commands' `--help`.
pub fn listing() -> String {
    registry::listing()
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

/// A TOML value as the registry reads it.
fn param_value(value: &toml::Value) -> ParamValue {
    match value {
        toml::Value::Integer(v) => ParamValue::Integer(*v),
        toml::Value::Float(v) => ParamValue::Float(*v),
        toml::Value::Array(items) => {
            let pair = |item: &toml::Value| match item.as_array().map(Vec::as_slice) {
                Some([toml::Value::Integer(i), toml::Value::Boolean(b)]) if *i >= 0 => Some((*i as usize, *b)),
                _ => None,
            };
            match items.iter().map(pair).collect::<Option<Vec<_>>>() {
                Some(pairs) => ParamValue::Pairs(pairs),
                None => ParamValue::Other(value.to_string()),
            }
        }
        other => ParamValue::Other(other.to_string()),
    }
}

/// Builds the domain called `name` with its parameters, or says which names and parameters exist.
pub fn build(name: &str, params: &toml::Table) -> anyhow::Result<Domain> {
    let params: Vec<(String, ParamValue)> = params.iter().map(|(k, v)| (k.clone(), param_value(v))).collect();
    let named = registry::build(name, &params).map_err(|e| bad_input(e.0))?;
    let state_labels = (0..named.mdp.n_states()).map(|s| named.world.state_label(s)).collect::<Result<_, _>>()?;
    let env = named.world.env();
    let extra = match &named.world {
        World::Lock(lock) => Extra::Lock { unlock_action: lock.unlock_action() },
        World::RobotTaxi(_) => Extra::RobotTaxi,
        World::Taxi(_) | World::Highway(_) => Extra::None,
    };
    Ok(Domain {
        name: named.name,
        action_names: (0..env.n_actions()).map(|a| env.action_name(a)).collect(),
        state_labels,
        view: named.world.view(),
        effects: named.world.effects(),
        factored: named.world.factored(),
        env,
        mdp: named.mdp,
        default_gamma: named.default_gamma,
        extra,
        features: named.features,
        collision: named.collision,
    })
}
