//! The learners as Python objects: one base class [`PyAgent`] (`act`, `observe`, `end_episode`,
//! `greedy_policy`) and one subclass per learner, each built with help-rl's own parameter
//! checks (so a bad value is refused with the words the command line prints).

use crate::domain::{Domain, DomainInner};
use crate::value_error;
use help_mdp::{rng_from_seed, Agent, Rng, Transition};
use help_rl::{
    DoormaxAgent, DoormaxParams, EffectCondition, FactoredRmaxAgent, FactoredRmaxParams, LockDynamics, MbpAgent,
    MbpConditions, MbpParams, NamedEffects, QLearningParams, RMax, RMaxParams, StochasticEffects, ValidQLearningParams,
};
use numpy::{IntoPyArray, PyArray1};
use pyo3::exceptions::PyRuntimeError;
use pyo3::prelude::*;
use pyo3::types::PyTuple;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex, MutexGuard, TryLockError};

/// `mutex` locked, or a RuntimeError naming `what` when it is in use (a run holds it, or a call
/// from another thread). Never waits, so no call blocks with the interpreter held.
pub(crate) fn try_lock<'a, T: ?Sized>(mutex: &'a Mutex<T>, what: &str) -> PyResult<MutexGuard<'a, T>> {
    match mutex.try_lock() {
        Ok(guard) => Ok(guard),
        Err(TryLockError::Poisoned(e)) => Ok(e.into_inner()),
        Err(TryLockError::WouldBlock) => Err(PyRuntimeError::new_err(format!(
            "this {what} is in use by a run or by another thread: wait for it to return, or give each thread its own {what}"
        ))),
    }
}

/// The domain behind `env`: a `Domain`, a helplab Gymnasium environment (its `unwrapped.domain`)
/// or anything with a `domain` attribute.
pub(crate) fn domain_of(env: &Bound<'_, PyAny>) -> PyResult<Arc<DomainInner>> {
    if let Ok(d) = env.cast::<Domain>() {
        return Ok(d.get().inner.clone());
    }
    for path in [&["unwrapped", "domain"][..], &["domain"][..]] {
        let mut obj = env.clone();
        let mut found = true;
        for attr in path {
            match obj.getattr(*attr) {
                Ok(next) => obj = next,
                Err(_) => {
                    found = false;
                    break;
                }
            }
        }
        if found {
            if let Ok(d) = obj.cast::<Domain>() {
                return Ok(d.get().inner.clone());
            }
        }
    }
    Err(value_error(format!(
        "{} is not a helplab domain: give a helplab.Domain or a helplab environment (gymnasium.make(\"helplab/...\"))",
        env.repr()?
    )))
}

/// A learner: `act(state)` picks an action (its own seeded generator breaks ties and explores),
/// `observe(state, action, reward, next_state, terminated)` learns from one step.
#[pyclass(subclass, module = "helplab._core", name = "Agent")]
pub struct PyAgent {
    pub(crate) agent: Mutex<Box<dyn Agent + Send>>,
    rng: Mutex<Rng>,
    n_states: usize,
    n_actions: usize,
    /// The constructor call (see [`crate::recipe`]): an agent not used yet is pickled as it.
    recipe: Py<PyAny>,
    /// Whether the agent has acted or learned (then it cannot be pickled).
    used: AtomicBool,
}

impl PyAgent {
    fn new(agent: Box<dyn Agent + Send>, n_states: usize, n_actions: usize, seed: u64, recipe: Py<PyAny>) -> Self {
        let (agent, rng, used) = (Mutex::new(agent), Mutex::new(rng_from_seed(seed)), AtomicBool::new(false));
        Self { agent, rng, n_states, n_actions, recipe, used }
    }

    /// The learner, locked for one call or one run; a RuntimeError if a run (or a call from
    /// another thread) has it, never a wait: a wait with the interpreter held would deadlock
    /// against a run that calls back into Python.
    pub(crate) fn lock(&self) -> PyResult<MutexGuard<'_, Box<dyn Agent + Send>>> {
        let guard = try_lock(&self.agent, "agent")?;
        self.used.store(true, Ordering::Relaxed);
        Ok(guard)
    }

    fn check(&self, state: usize, action: Option<usize>) -> PyResult<()> {
        if state >= self.n_states {
            return Err(value_error(help_mdp::MdpError::StateOutOfRange { state, n_states: self.n_states }));
        }
        if let Some(action) = action.filter(|&a| a >= self.n_actions) {
            return Err(value_error(help_mdp::MdpError::ActionOutOfRange { action, n_actions: self.n_actions }));
        }
        Ok(())
    }
}

#[pymethods]
impl PyAgent {
    /// The action the learner takes in `state`.
    fn act(&self, state: usize) -> PyResult<usize> {
        self.check(state, None)?;
        let mut rng = try_lock(&self.rng, "agent")?;
        Ok(self.lock()?.act(state, &mut rng))
    }

    /// Learns from one step.
    #[pyo3(signature = (state, action, reward, next_state, terminated=false))]
    fn observe(&self, state: usize, action: usize, reward: f64, next_state: usize, terminated: bool) -> PyResult<()> {
        self.check(state, Some(action))?;
        self.check(next_state, None)?;
        if !reward.is_finite() {
            return Err(value_error(format!("reward {reward} is not finite")));
        }
        self.lock()?.observe(&Transition { state, action, reward, next_state, terminal: terminated });
        Ok(())
    }

    /// Tells the learner an episode ended.
    fn end_episode(&self) -> PyResult<()> {
        self.lock()?.end_episode();
        Ok(())
    }

    /// The greedy policy, one action per state.
    fn greedy_policy<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray1<i64>>> {
        let policy = self.lock()?.greedy_policy();
        Ok(policy.actions().iter().map(|&a| a as i64).collect::<Vec<_>>().into_pyarray(py))
    }

    /// Restarts the learner's generator from `seed`.
    fn seed(&self, seed: u64) -> PyResult<()> {
        *try_lock(&self.rng, "agent")? = rng_from_seed(seed);
        self.used.store(true, Ordering::Relaxed);
        Ok(())
    }

    /// Number of states.
    #[getter]
    fn n_states(&self) -> usize {
        self.n_states
    }

    /// Pickling and copying: an agent that has not acted or learned yet is rebuilt from its
    /// constructor's arguments; a used one raises TypeError (help-rl's learners have no
    /// serialized form).
    fn __reduce__<'py>(&self, py: Python<'py>) -> PyResult<(Py<PyAny>, Bound<'py, PyTuple>)> {
        if self.used.load(Ordering::Relaxed) {
            return Err(crate::not_picklable("agent"));
        }
        Ok((self.recipe.clone_ref(py), PyTuple::empty(py)))
    }

    /// Number of actions.
    #[getter]
    fn n_actions(&self) -> usize {
        self.n_actions
    }
}

/// `(n_states, n_actions)` from a domain or environment, or from two numbers.
fn sizes(env: &Bound<'_, PyAny>, n_actions: Option<usize>) -> PyResult<(usize, usize, Option<Arc<DomainInner>>)> {
    match n_actions {
        Some(m) => Ok((env.extract::<usize>()?, m, None)),
        None => {
            let d = domain_of(env)?;
            Ok((d.mdp.n_states(), d.mdp.n_actions(), Some(d)))
        }
    }
}

fn gamma_of(gamma: Option<f64>, domain: &Option<Arc<DomainInner>>) -> f64 {
    gamma.unwrap_or_else(|| domain.as_ref().map_or(0.95, |d| d.default_gamma))
}

/// The largest reward of the domain's true MDP (R-Max's default `rmax`).
fn max_reward(domain: &DomainInner) -> f64 {
    let mdp = &domain.mdp;
    let mut best = f64::NEG_INFINITY;
    for s in 0..mdp.n_states() {
        for a in 0..mdp.n_actions() {
            for o in mdp.outcomes(s, a) {
                best = best.max(o.reward);
            }
        }
    }
    best
}

/// Q-learning's parameters, the library's defaults where none is given, checked by help-rl.
pub(crate) fn q_learning_params(
    n_states: usize,
    n_actions: usize,
    gamma: f64,
    alpha: Option<f64>,
    epsilon: Option<f64>,
    q_init: Option<f64>,
) -> PyResult<ValidQLearningParams> {
    let mut params = QLearningParams::new(n_states, n_actions, gamma);
    if let Some(a) = alpha {
        params = params.alpha(a);
    }
    if let Some(e) = epsilon {
        params = params.epsilon(e);
    }
    if let Some(q) = q_init {
        params = params.q_init(q);
    }
    params.check().map_err(value_error)
}

/// Tabular Q-learning, epsilon-greedy: `QLearning(env)` or `QLearning(n_states, n_actions)`.
#[pyclass(extends = PyAgent, module = "helplab._core", name = "QLearning")]
pub struct PyQLearning;

#[pymethods]
impl PyQLearning {
    #[new]
    #[pyo3(signature = (env, n_actions=None, *, gamma=None, alpha=None, epsilon=None, q_init=None, seed=0))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        env: &Bound<'_, PyAny>,
        n_actions: Option<usize>,
        gamma: Option<f64>,
        alpha: Option<f64>,
        epsilon: Option<f64>,
        q_init: Option<f64>,
        seed: u64,
    ) -> PyResult<PyClassInitializer<Self>> {
        let recipe = crate::recipe!(env.py(), Self, (env), {n_actions, gamma, alpha, epsilon, q_init, seed});
        let (n, m, domain) = sizes(env, n_actions)?;
        // A value and a visit count per pair.
        crate::check_allocation(n.saturating_mul(m), 16, &format!("QLearning({n}, {m})"))?;
        let agent = help_rl::QLearning::new(q_learning_params(n, m, gamma_of(gamma, &domain), alpha, epsilon, q_init)?);
        Ok(PyClassInitializer::from(PyAgent::new(Box::new(agent), n, m, seed, recipe)).add_subclass(Self))
    }
}

/// R-Max (Brafman and Tennenholtz 2002): `RMax(env, m=..., rmax=...)`.
#[pyclass(extends = PyAgent, module = "helplab._core", name = "RMax")]
pub struct PyRMax;

#[pymethods]
impl PyRMax {
    #[new]
    #[pyo3(signature = (env, n_actions=None, *, gamma=None, rmax=None, m=None, seed=0))]
    fn new(
        env: &Bound<'_, PyAny>,
        n_actions: Option<usize>,
        gamma: Option<f64>,
        rmax: Option<f64>,
        m: Option<usize>,
        seed: u64,
    ) -> PyResult<PyClassInitializer<Self>> {
        let recipe = crate::recipe!(env.py(), Self, (env), {n_actions, gamma, rmax, m, seed});
        let (n, actions, domain) = sizes(env, n_actions)?;
        // Counts, outcome lists, planner slots and values per pair.
        crate::check_allocation(n.saturating_mul(actions), 64, &format!("RMax({n}, {actions})"))?;
        let rmax = match (rmax, &domain) {
            (Some(r), _) => r,
            (None, Some(d)) => max_reward(d),
            (None, None) => return Err(value_error("give rmax, the largest reward, when no domain is given")),
        };
        let mut params = RMaxParams::new(n, actions, gamma_of(gamma, &domain), rmax);
        if let Some(m) = m {
            params = params.m(m);
        }
        let agent = RMax::new(params.check().map_err(value_error)?);
        Ok(PyClassInitializer::from(PyAgent::new(Box::new(agent), n, actions, seed, recipe)).add_subclass(Self))
    }
}

/// Factored R-Max on the domain's DBN (Taxi).
#[pyclass(extends = PyAgent, module = "helplab._core", name = "FactoredRMax")]
pub struct PyFactoredRMax;

#[pymethods]
impl PyFactoredRMax {
    #[new]
    #[pyo3(signature = (env, *, gamma=None, rmax=None, m=None, seed=0))]
    fn new(
        env: &Bound<'_, PyAny>,
        gamma: Option<f64>,
        rmax: Option<f64>,
        m: Option<usize>,
        seed: u64,
    ) -> PyResult<PyClassInitializer<Self>> {
        let recipe = crate::recipe!(env.py(), Self, (env), {gamma, rmax, m, seed});
        let d = domain_of(env)?;
        let factored = d
            .factored()
            .ok_or_else(|| value_error(format!("domain {} has no factored (DBN) view for factored-rmax", d.name)))?;
        let mut params =
            FactoredRmaxParams::new(gamma_of(gamma, &Some(d.clone())), rmax.unwrap_or_else(|| max_reward(&d)));
        if let Some(m) = m {
            params = params.m(m);
        }
        let params = params.check().map_err(value_error)?;
        let (n, a) = (d.mdp.n_states(), d.mdp.n_actions());
        let agent = FactoredRmaxAgent::factored_rmax(factored, n, a, &params).map_err(value_error)?;
        Ok(PyClassInitializer::from(PyAgent::new(Box::new(agent), n, a, seed, recipe)).add_subclass(Self))
    }
}

fn view_of(d: &DomainInner) -> PyResult<&dyn help_mdp::ObjectView> {
    d.view().ok_or_else(|| value_error(format!("domain {} has no object-oriented view for this agent", d.name)))
}

/// DOORmax (Diuk, Cohen and Littman 2008) on the domain's object-oriented view.
#[pyclass(extends = PyAgent, module = "helplab._core", name = "DoormaxAgent")]
pub struct PyDoormax;

#[pymethods]
impl PyDoormax {
    #[new]
    #[pyo3(signature = (env, *, gamma=None, rmax=None, k=None, seed=0))]
    fn new(
        env: &Bound<'_, PyAny>,
        gamma: Option<f64>,
        rmax: Option<f64>,
        k: Option<usize>,
        seed: u64,
    ) -> PyResult<PyClassInitializer<Self>> {
        let recipe = crate::recipe!(env.py(), Self, (env), {gamma, rmax, k, seed});
        let d = domain_of(env)?;
        let view = view_of(&d)?;
        let mut params = DoormaxParams::new(gamma_of(gamma, &Some(d.clone())), rmax.unwrap_or_else(|| max_reward(&d)));
        if let Some(k) = k {
            params = params.k(k);
        }
        let params = params.check().map_err(value_error)?;
        let (n, a) = (d.mdp.n_states(), d.mdp.n_actions());
        let agent = DoormaxAgent::new(view, n, a, &params).map_err(value_error)?;
        Ok(PyClassInitializer::from(PyAgent::new(Box::new(agent), n, a, seed, recipe)).add_subclass(Self))
    }
}

/// The MBP-Agent (thesis Algorithm 2): pessimistic, taught by traces. On Taxi its model is
/// DOORmax's conditions (`conditions="general"`, our extension, or `"thesis"`, the most specific
/// ones); on a combination lock, the conjunction learner with the flips learned; on the robot
/// taxi, effect distributions per condition (`setting`, `m`, `keep_counting`, re-planning when an
/// estimate moves by more than `replan_tolerance`), as `mbp-robot`.
#[pyclass(extends = PyAgent, module = "helplab._core", name = "MBPAgent")]
pub struct PyMbpAgent;

#[pymethods]
impl PyMbpAgent {
    #[new]
    #[pyo3(signature = (env, *, gamma=None, default_reward=-1.0, conditions="general", setting="walls-given", m=5,
        keep_counting=false, replan_tolerance=0.01, seed=0),
        text_signature = "(env, *, gamma=None, default_reward=-1.0, conditions='general', setting='walls-given', m=5, \
        keep_counting=False, replan_tolerance=0.01, seed=0)")]
    #[allow(clippy::too_many_arguments)]
    fn new(
        env: &Bound<'_, PyAny>,
        gamma: Option<f64>,
        default_reward: f64,
        conditions: &str,
        setting: &str,
        m: usize,
        keep_counting: bool,
        replan_tolerance: f64,
        seed: u64,
    ) -> PyResult<PyClassInitializer<Self>> {
        let recipe = crate::recipe!(env.py(), Self, (env), {gamma, default_reward, conditions, setting, m, keep_counting,
            replan_tolerance, seed});
        let d = domain_of(env)?;
        if let Some(help_domains::registry::World::RobotTaxi(robot)) = &d.world {
            let agent =
                robot_mbp(&d, robot, gamma, default_reward, setting, m, keep_counting.then_some(replan_tolerance))?;
            let (n, a) = (d.mdp.n_states(), d.mdp.n_actions());
            return Ok(PyClassInitializer::from(PyAgent::new(Box::new(agent), n, a, seed, recipe)).add_subclass(Self));
        }
        let conditions = match conditions {
            "general" => MbpConditions::MostGeneral,
            "thesis" => MbpConditions::MostSpecific,
            other => return Err(value_error(format!("conditions {other:?}: use \"general\" or \"thesis\""))),
        };
        let params = MbpParams::new(gamma_of(gamma, &Some(d.clone())), default_reward)
            .conditions(conditions)
            .check()
            .map_err(value_error)?;
        let (n, a) = (d.mdp.n_states(), d.mdp.n_actions());
        let agent = match &d.world {
            Some(help_domains::registry::World::Lock(lock)) => {
                MbpAgent::conjunction_lock(view_of(&d)?, n, a, lock.unlock_action(), LockDynamics::Learned, &params)
            }
            _ => MbpAgent::doormax(view_of(&d)?, n, a, &params),
        }
        .map_err(value_error)?;
        Ok(PyClassInitializer::from(PyAgent::new(Box::new(agent), n, a, seed, recipe)).add_subclass(Self))
    }
}

/// The robot taxi's MBP-Agent (thesis section 3.4.2): effect distributions of the robot's named
/// motions per condition, `setting` "walls-given" (6 conditions) or "walls-learned" (54), trusted
/// after `m` samples (or counted on, `keep_counting`: re-planned when an estimate moves by more than
/// that tolerance). The same learner as `helplab`'s
/// `mbp-robot` agent.
fn robot_mbp(
    d: &DomainInner,
    robot: &Arc<help_domains::robot_taxi::RobotTaxi>,
    gamma: Option<f64>,
    default_reward: f64,
    setting: &str,
    m: usize,
    keep_counting: Option<f64>,
) -> PyResult<MbpAgent> {
    use help_domains::robot_taxi::RobotTaxiSetting;
    let setting = match setting {
        "walls-given" => RobotTaxiSetting::WallsGiven,
        "walls-learned" => RobotTaxiSetting::WallsLearned,
        other => return Err(value_error(format!("setting {other:?}: use \"walls-given\" or \"walls-learned\""))),
    };
    if m == 0 {
        return Err(value_error("agent.m = 0: a condition needs at least 1 sample"));
    }
    let (n, a) = (d.mdp.n_states(), d.mdp.n_actions());
    // Each condition is learned where it holds and used where its scope holds.
    let conditions = (0..a)
        .map(|action| {
            let scoped = |c: &help_domains::robot_taxi::Condition| {
                let scope = setting.scope(c);
                EffectCondition::new(scope.mask, scope.values).learned_where(c.mask, c.values)
            };
            setting.conditions(action).iter().map(scoped).collect()
        })
        .collect();
    let named = NamedEffects { effects: robot.clone(), conditions, obstacles_given: setting.walls_given() };
    let params = MbpParams::new(gamma.unwrap_or(d.default_gamma), default_reward).check().map_err(value_error)?;
    let model = StochasticEffects::mbp_named(view_of(d)?, n, a, named, m, default_reward).map_err(value_error)?;
    let model = match keep_counting {
        Some(tolerance) => model.keep_counting(tolerance).map_err(value_error)?,
        None => model,
    };
    MbpAgent::with_effects(model, &params).map_err(value_error)
}

/// Registers the classes.
pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyAgent>()?;
    m.add_class::<PyQLearning>()?;
    m.add_class::<PyRMax>()?;
    m.add_class::<PyFactoredRMax>()?;
    m.add_class::<PyDoormax>()?;
    m.add_class::<PyMbpAgent>()?;
    Ok(())
}
