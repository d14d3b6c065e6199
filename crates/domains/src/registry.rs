//! The named domains, one table for every front end: the command line (`helplab solve taxi`,
//! experiment files' `[domain]`) and the Python binding (`helplab.Domain("lock", n=8)`).
//!
//! [`DOMAINS`] lists each name with its description and parameters; [`build`] checks the
//! parameters (a front end turns its own values, TOML or Python, into [`ParamValue`]s first) and
//! returns the [`NamedDomain`]: the world, its true MDP and what the learners and protocols need
//! beyond it. Every error is a [`DomainError`] whose words both front ends show unchanged.
//! Adding a domain means adding a row to [`DOMAINS`] and an arm to [`build`].

use crate::combination_lock::{CombinationLock, LockConfig};
use crate::highway::Highway;
use crate::robot_taxi::{MotionNoise, RobotTaxi};
use crate::taxi::{Taxi, TaxiMap};
use help_mdp::instruction::CollisionTest;
use help_mdp::{EffectView, Environment, FactoredView, FeatureTable, ObjectView, TabularMdp};
use std::sync::Arc;

/// A named domain of [`DOMAINS`]: its name, a one-line description and its parameters.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct DomainSpec {
    /// The name [`build`] accepts.
    pub name: &'static str,
    /// One line: what it is, its parameters and their defaults.
    pub description: &'static str,
    /// The parameters [`build`] accepts for it.
    pub params: &'static [&'static str],
}

/// The named domains, in the order listings and error messages give them.
pub const DOMAINS: &[DomainSpec] = &[
    DomainSpec {
        name: "taxi",
        description: "5x5 Taxi (Dietterich 2000), Gymnasium Taxi-v3 dynamics, 500 states, 6 actions",
        params: &[],
    },
    DomainSpec {
        name: "taxi10",
        description: "10x10 Taxi with 8 stands (Dietterich 2000), same dynamics",
        params: &[],
    },
    DomainSpec {
        name: "lock",
        description:
            "combination lock: n binary tumblers (param n, default 6), the first k matter (param k, default n), \
                      or an explicit combination of (tumbler, position) pairs (param combination)",
        params: &["n", "k", "combination"],
    },
    DomainSpec {
        name: "highway",
        description: "the highway of thesis section 4.2.1: 3 lanes between off-road columns, N oncoming cars \
                      (param n_cars, default 2)",
        params: &["n_cars"],
    },
    DomainSpec {
        name: "robot-taxi",
        description: "the robot taxi of thesis section 3.4.2: a noisy robot on a 40 x 40 inch table, 6000 states \
                      (param heading_slip, default 0)",
        params: &["heading_slip"],
    },
];

/// The domains, one a line, for a command's `--help`.
pub fn listing() -> String {
    let mut out = String::from("Domains:");
    for spec in DOMAINS {
        out.push_str(&format!("\n  {:<11} {}", spec.name, spec.description));
    }
    out
}

/// A parameter's value as a front end read it.
#[derive(Debug, Clone, PartialEq)]
pub enum ParamValue {
    /// A whole number.
    Integer(i64),
    /// A number with a fraction.
    Float(f64),
    /// A list of `(index, bool)` pairs (the lock's combination).
    Pairs(Vec<(usize, bool)>),
    /// Anything else, as the front end writes it (for the error message).
    Other(String),
}

impl std::fmt::Display for ParamValue {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::Integer(v) => write!(f, "{v}"),
            Self::Float(v) => write!(f, "{v:?}"),
            Self::Pairs(pairs) => {
                let items: Vec<String> = pairs.iter().map(|(i, b)| format!("[{i}, {b}]")).collect();
                write!(f, "[{}]", items.join(", "))
            }
            Self::Other(text) => f.write_str(text),
        }
    }
}

/// A domain that could not be built: an unknown name or parameter, or a bad value.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{0}")]
pub struct DomainError(pub String);

/// The world behind a [`NamedDomain`], shared so that its views can be handed out.
#[derive(Debug, Clone)]
pub enum World {
    /// Taxi on a map.
    Taxi(Arc<Taxi>),
    /// A combination lock.
    Lock(Arc<CombinationLock>),
    /// The robot taxi.
    RobotTaxi(Arc<RobotTaxi>),
    /// The highway.
    Highway(Arc<Highway>),
}

impl World {
    /// The environment agents act in.
    pub fn env(&self) -> Arc<dyn Environment + Send + Sync> {
        match self {
            Self::Taxi(t) => t.clone(),
            Self::Lock(l) => l.clone(),
            Self::RobotTaxi(r) => r.clone(),
            Self::Highway(h) => h.clone(),
        }
    }

    /// The object-oriented view, for DOORmax and the MBP learners.
    pub fn view(&self) -> Option<Arc<dyn ObjectView + Send + Sync>> {
        match self {
            Self::Taxi(t) => Some(t.clone()),
            Self::Lock(l) => Some(l.clone()),
            Self::RobotTaxi(r) => Some(r.clone()),
            Self::Highway(_) => None,
        }
    }

    /// The named effects, for the condition-effect learners (the robot taxi's motions).
    pub fn effects(&self) -> Option<Arc<dyn EffectView + Send + Sync>> {
        match self {
            Self::RobotTaxi(r) => Some(r.clone()),
            _ => None,
        }
    }

    /// The factored (DBN) view, for Factored R-Max.
    pub fn factored(&self) -> Option<Arc<dyn FactoredView + Send + Sync>> {
        match self {
            Self::Taxi(t) => Some(t.clone()),
            _ => None,
        }
    }

    /// A short label of `state`.
    pub fn state_label(&self, state: usize) -> Result<String, DomainError> {
        self.text(state, false)
    }

    /// `state` drawn as text (the lock, which has no picture, gives its label).
    pub fn render(&self, state: usize) -> Result<String, DomainError> {
        self.text(state, true)
    }

    fn text(&self, state: usize, picture: bool) -> Result<String, DomainError> {
        let text = match self {
            Self::Taxi(t) if picture => t.render(state).map_err(|e| e.to_string()),
            Self::Taxi(t) => t.state_label(state).map_err(|e| e.to_string()),
            Self::Lock(l) => l.state_label(state).map_err(|e| e.to_string()),
            Self::RobotTaxi(r) if picture => r.render(state).map_err(|e| e.to_string()),
            Self::RobotTaxi(r) => r.state_label(state).map_err(|e| e.to_string()),
            Self::Highway(h) if picture => h.render(state).map_err(|e| e.to_string()),
            Self::Highway(h) => h.state_label(state).map_err(|e| e.to_string()),
        };
        text.map_err(DomainError)
    }
}

/// A domain ready to use: its world, its true MDP and what learners and protocols need of it.
#[derive(Clone)]
pub struct NamedDomain {
    /// The name with its parameters, e.g. `lock(n=8, k=3)`.
    pub name: String,
    /// The world.
    pub world: World,
    /// The true MDP (for exact solution and evaluation).
    pub mdp: TabularMdp,
    /// The discount used when none is given.
    pub default_gamma: f64,
    /// Each state's feature configuration (the highway), to carry a human reward over.
    pub features: Option<FeatureTable>,
    /// Which transitions are collisions (the highway; the instruction loop counts them).
    pub collision: Option<CollisionTest>,
}

impl std::fmt::Debug for NamedDomain {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("NamedDomain")
            .field("name", &self.name)
            .field("n_states", &self.mdp.n_states())
            .field("n_actions", &self.mdp.n_actions())
            .field("default_gamma", &self.default_gamma)
            .field("collision", &self.collision.is_some())
            .finish_non_exhaustive()
    }
}

/// The parameters given to [`build`], as `(name, value)` pairs.
pub type Params = [(String, ParamValue)];

/// Builds the domain called `name` with `params`, or says which names and parameters exist.
///
/// # Errors
/// An unknown name or parameter, a value of the wrong kind, or parameters the domain refuses.
pub fn build(name: &str, params: &Params) -> Result<NamedDomain, DomainError> {
    let unknown = || {
        let names: Vec<&str> = DOMAINS.iter().map(|spec| spec.name).collect();
        DomainError(format!("unknown domain {name:?}: use one of {}", names.join(", ")))
    };
    let spec = DOMAINS.iter().find(|spec| spec.name == name).ok_or_else(unknown)?;
    refuse_unknown(spec, params)?;
    let get = |key: &str| params.iter().find(|(k, _)| k == key).map(|(_, v)| v);
    let bad = |e: &dyn std::fmt::Display| DomainError(format!("domain {name}: {e}"));
    let plain = |world: World, mdp: TabularMdp, name: String| NamedDomain {
        name,
        world,
        mdp,
        default_gamma: 0.95,
        features: None,
        collision: None,
    };
    match name {
        "taxi" | "taxi10" => {
            let taxi = Arc::new(Taxi::new(if name == "taxi" { TaxiMap::classic() } else { TaxiMap::large() }));
            let mdp = taxi.tabular_mdp();
            Ok(plain(World::Taxi(taxi), mdp, name.to_string()))
        }
        "lock" => {
            let n = whole(name, "n", get("n"), 6)?;
            let config = match get("combination") {
                Some(ParamValue::Pairs(_)) if get("k").is_some() => {
                    return Err(DomainError(format!(
                        "domain {name:?}: give k (the first k tumblers at 1) or combination, not both"
                    )))
                }
                Some(ParamValue::Pairs(pairs)) => LockConfig::new(n, pairs.clone()),
                Some(other) => {
                    return Err(DomainError(format!(
                        "domain {name:?}: combination = {other} must be a list of (tumbler, position) pairs"
                    )))
                }
                None => LockConfig::all_ones(n, whole(name, "k", get("k"), n)?).map_err(|e| bad(&e))?,
            };
            let lock = CombinationLock::new(&config).map_err(|e| bad(&e))?;
            let mdp = lock.tabular_mdp().map_err(|e| bad(&e))?;
            let k = config.combination.len();
            Ok(plain(World::Lock(Arc::new(lock)), mdp, format!("lock(n={n}, k={k})")))
        }
        "robot-taxi" => {
            let heading_slip = match get("heading_slip") {
                None => 0.0,
                Some(ParamValue::Float(p)) => *p,
                Some(ParamValue::Integer(p)) => *p as f64,
                Some(v) => {
                    return Err(DomainError(format!(
                        "domain robot-taxi: heading_slip = {v}: use a probability such as 0.2"
                    )))
                }
            };
            let robot = RobotTaxi::new(MotionNoise { heading_slip, ..Default::default() }).map_err(|e| bad(&e))?;
            let label =
                if heading_slip > 0.0 { format!("robot-taxi(heading_slip={heading_slip})") } else { name.into() };
            let mdp = robot.tabular_mdp();
            Ok(plain(World::RobotTaxi(Arc::new(robot)), mdp, label))
        }
        "highway" => {
            let n_cars = whole(name, "n_cars", get("n_cars"), 2)?;
            let highway = Highway::new(n_cars).map_err(|e| bad(&e))?;
            let features = FeatureTable::from_view(&highway, highway.n_states()).map_err(|e| bad(&e))?;
            Ok(NamedDomain {
                name: format!("highway(N={n_cars})"),
                mdp: highway.tabular_mdp(),
                collision: Some(highway.collision_test()),
                world: World::Highway(Arc::new(highway)),
                default_gamma: 0.95,
                features: Some(features),
            })
        }
        _ => Err(unknown()),
    }
}

/// A whole-number parameter `key` of `domain`, or `default` when not given.
fn whole(domain: &str, key: &str, value: Option<&ParamValue>, default: usize) -> Result<usize, DomainError> {
    match value {
        None => Ok(default),
        Some(ParamValue::Integer(v)) if *v >= 0 => Ok(*v as usize),
        Some(other) => Err(DomainError(format!("domain {domain:?}: {key} = {other} must be a whole number >= 0"))),
    }
}

/// An error naming the first parameter the domain does not take.
fn refuse_unknown(spec: &DomainSpec, params: &Params) -> Result<(), DomainError> {
    let domain = spec.name;
    match params.iter().map(|(k, _)| k).find(|k| !spec.params.contains(&k.as_str())) {
        None => Ok(()),
        Some(key) if spec.params.is_empty() => {
            Err(DomainError(format!("domain {domain:?} has no parameter {key:?}: it takes none, remove it")))
        }
        Some(key) => Err(DomainError(format!(
            "domain {domain:?} has no parameter {key:?}: its parameters are {}",
            spec.params.join(", ")
        ))),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn params(pairs: &[(&str, ParamValue)]) -> Vec<(String, ParamValue)> {
        pairs.iter().map(|(k, v)| (k.to_string(), v.clone())).collect()
    }

    #[test]
    fn every_listed_domain_builds_with_its_defaults() {
        for spec in DOMAINS {
            let domain = build(spec.name, &[]).unwrap();
            assert_eq!(domain.mdp.n_states(), domain.world.env().n_states(), "{}", spec.name);
            assert!(domain.world.state_label(0).is_ok() && domain.world.render(0).is_ok(), "{}", spec.name);
            assert!(listing().contains(&format!("  {}", spec.name)));
        }
    }

    #[test]
    fn parameters_are_read_and_named() {
        let lock = build("lock", &params(&[("n", ParamValue::Integer(4)), ("k", ParamValue::Integer(2))])).unwrap();
        assert_eq!((lock.name.as_str(), lock.mdp.n_states()), ("lock(n=4, k=2)", 16));
        let pairs = ParamValue::Pairs(vec![(0, true), (3, false)]);
        let explicit = build("lock", &params(&[("n", ParamValue::Integer(5)), ("combination", pairs)])).unwrap();
        assert_eq!(explicit.name, "lock(n=5, k=2)");
        let highway = build("highway", &params(&[("n_cars", ParamValue::Integer(3))])).unwrap();
        assert!(highway.name == "highway(N=3)" && highway.features.is_some() && highway.collision.is_some());
        let slip = build("robot-taxi", &params(&[("heading_slip", ParamValue::Float(0.2))])).unwrap();
        assert_eq!(slip.name, "robot-taxi(heading_slip=0.2)");
        assert!(matches!(build("taxi10", &[]).unwrap().world, World::Taxi(_)));
    }

    #[test]
    fn bad_names_parameters_and_values_say_what_to_do() {
        let message = |name: &str, given: &[(&str, ParamValue)]| build(name, &params(given)).unwrap_err().0;
        assert_eq!(
            message("chess", &[]),
            "unknown domain \"chess\": use one of taxi, taxi10, lock, highway, robot-taxi"
        );
        assert_eq!(
            message("taxi", &[("n", ParamValue::Integer(3))]),
            "domain \"taxi\" has no parameter \"n\": it takes none, remove it"
        );
        assert_eq!(
            message("lock", &[("m", ParamValue::Integer(3))]),
            "domain \"lock\" has no parameter \"m\": its parameters are n, k, combination"
        );
        assert_eq!(
            message("lock", &[("n", ParamValue::Integer(-1))]),
            "domain \"lock\": n = -1 must be a whole number >= 0"
        );
        assert_eq!(
            message("highway", &[("n_cars", ParamValue::Float(2.5))]),
            "domain \"highway\": n_cars = 2.5 must be a whole number >= 0"
        );
        assert_eq!(
            message("robot-taxi", &[("heading_slip", ParamValue::Other("\"a\"".into()))]),
            "domain robot-taxi: heading_slip = \"a\": use a probability such as 0.2"
        );
        assert!(message("lock", &[("n", ParamValue::Integer(40))]).starts_with("domain lock: "));
        assert!(message("highway", &[("n_cars", ParamValue::Integer(99))]).starts_with("domain highway: "));
    }
}
