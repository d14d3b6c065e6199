//! The learners as Python objects: one base class [`PyAgent`] (`act`, `observe`, `end_episode`,
//! `greedy_policy`) and one subclass per learner, each built with help-rl's own parameter
//! checks (so a bad value is refused with the words the command line prints).

use crate::domain::{Domain, DomainInner};
use crate::value_error;
use help_mdp::{rng_from_seed, Agent, JournalError, JournaledAgent, Rng, Transition};
use help_rl::{
    DoormaxAgent, DoormaxParams, EffectCondition, FactoredRmaxAgent, FactoredRmaxParams, LockDynamics, MbpAgent,
    MbpConditions, MbpParams, NamedEffects, QLearningParams, RMax, RMaxParams, StochasticEffects, ValidQLearningParams,
};
use numpy::{IntoPyArray, PyArray1};
use pyo3::exceptions::PyRuntimeError;
use pyo3::prelude::*;
use pyo3::types::{PyBytes, PyTuple};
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
    /// The learner with every call that changed it (what a pickle replays).
    pub(crate) agent: Mutex<JournaledAgent>,
    rng: Mutex<Rng>,
    n_states: usize,
    n_actions: usize,
    /// The constructor call (see [`crate::recipe`]): a pickle rebuilds the agent with it, then
    /// replays the journal.
    recipe: Py<PyAny>,
}

impl PyAgent {
    fn new(agent: Box<dyn Agent + Send>, n_states: usize, n_actions: usize, seed: u64, recipe: Py<PyAny>) -> Self {
        let (agent, rng) = (Mutex::new(JournaledAgent::new(agent)), Mutex::new(rng_from_seed(seed)));
        Self { agent, rng, n_states, n_actions, recipe }
    }

    /// The learner, locked for one call or one run; a RuntimeError if a run (or a call from
    /// another thread) has it, never a wait: a wait with the interpreter held would deadlock
    /// against a run that calls back into Python.
    pub(crate) fn lock(&self) -> PyResult<MutexGuard<'_, JournaledAgent>> {
        try_lock(&self.agent, "agent")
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
        Ok(())
    }

    /// Number of states.
    #[getter]
    fn n_states(&self) -> usize {
        self.n_states
    }

    /// Pickling and copying: the agent is rebuilt from its constructor's arguments, then given
    /// again every call that changed it (`act`, `observe`, `end_episode`, the steps and traces of
    /// a run), in order, and its generator is put where it was. The copy is the same learner and
    /// acts as the original would; unpickling takes about as long as the learning did.
    fn __reduce__<'py>(&self, py: Python<'py>) -> PyResult<(Py<PyAny>, Bound<'py, PyTuple>, Bound<'py, PyTuple>)> {
        let journal = PyBytes::new(py, &self.lock()?.to_bytes());
        let rng = crate::rng_state(&*try_lock(&self.rng, "agent")?);
        let state = (journal, rng).into_pyobject(py)?;
        Ok((self.recipe.clone_ref(py), PyTuple::empty(py), state))
    }

    /// Replays a pickled journal into this agent, which must not have been used.
    fn __setstate__(&self, py: Python<'_>, state: (Vec<u8>, crate::RngState)) -> PyResult<()> {
        let (journal, rng) = state;
        let rng = crate::rng_from_state(rng)?;
        let mut guard = self.lock()?;
        let agent: &mut JournaledAgent = &mut guard;
        if !agent.is_fresh() {
            return Err(value_error("__setstate__ replays into a new agent: this one has been used"));
        }
        let (n, m) = (self.n_states, self.n_actions);
        let interrupts = crate::Interrupts::new();
        let replayed = py.detach(|| agent.replay(&journal, n, m, &mut || interrupts.keep_going()));
        interrupts.finish(replayed.map_err(|e: JournalError| format!("cannot unpickle the agent: {e}")))?;
        *try_lock(&self.rng, "agent")? = rng;
        Ok(())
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
    // The defaults are help-rl's; the text signature shows their values (test_protocols.py checks
    // that the two agree).
    #[pyo3(signature = (env, n_actions=None, *, gamma=None, alpha=QLearningParams::DEFAULT_ALPHA,
        epsilon=QLearningParams::DEFAULT_EPSILON, q_init=QLearningParams::DEFAULT_Q_INIT, seed=0),
        text_signature = "(env, n_actions=None, *, gamma=None, alpha=0.1, epsilon=0.1, q_init=0.0, seed=0)")]
    #[allow(clippy::too_many_arguments)]
    fn new(
        env: &Bound<'_, PyAny>,
        n_actions: Option<usize>,
        gamma: Option<f64>,
        alpha: f64,
        epsilon: f64,
        q_init: f64,
        seed: u64,
    ) -> PyResult<PyClassInitializer<Self>> {
        let recipe = crate::recipe!(env.py(), Self, (env), {n_actions, gamma, alpha, epsilon, q_init, seed});
        let (n, m, domain) = sizes(env, n_actions)?;
        // A value and a visit count per pair.
        crate::check_allocation(n.saturating_mul(m), 16, &format!("QLearning({n}, {m})"))?;
        let params = q_learning_params(n, m, gamma_of(gamma, &domain), Some(alpha), Some(epsilon), Some(q_init))?;
        let agent = help_rl::QLearning::new(params);
        Ok(PyClassInitializer::from(PyAgent::new(Box::new(agent), n, m, seed, recipe)).add_subclass(Self))
    }
}

/// R-Max (Brafman and Tennenholtz 2002): `RMax(env, m=..., rmax=...)`.
#[pyclass(extends = PyAgent, module = "helplab._core", name = "RMax")]
pub struct PyRMax;

#[pymethods]
impl PyRMax {
    #[new]
    #[pyo3(signature = (env, n_actions=None, *, gamma=None, rmax=None, m=RMaxParams::DEFAULT_M, seed=0),
        text_signature = "(env, n_actions=None, *, gamma=None, rmax=None, m=1, seed=0)")]
    fn new(
        env: &Bound<'_, PyAny>,
        n_actions: Option<usize>,
        gamma: Option<f64>,
        rmax: Option<f64>,
        m: usize,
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
        let params = RMaxParams::new(n, actions, gamma_of(gamma, &domain), rmax).m(m);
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
    #[pyo3(signature = (env, *, gamma=None, rmax=None, m=FactoredRmaxParams::DEFAULT_M, seed=0),
        text_signature = "(env, *, gamma=None, rmax=None, m=1, seed=0)")]
    fn new(
        env: &Bound<'_, PyAny>,
        gamma: Option<f64>,
        rmax: Option<f64>,
        m: usize,
        seed: u64,
    ) -> PyResult<PyClassInitializer<Self>> {
        let recipe = crate::recipe!(env.py(), Self, (env), {gamma, rmax, m, seed});
        let d = domain_of(env)?;
        let factored = d
            .factored()
            .ok_or_else(|| value_error(format!("domain {} has no factored (DBN) view for factored-rmax", d.name)))?;
        let params = FactoredRmaxParams::new(gamma_of(gamma, &Some(d.clone())), rmax.unwrap_or_else(|| max_reward(&d)))
            .m(m)
            .check()
            .map_err(value_error)?;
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
    #[pyo3(signature = (env, *, gamma=None, rmax=None, k=DoormaxParams::DEFAULT_K, seed=0),
        text_signature = "(env, *, gamma=None, rmax=None, k=3, seed=0)")]
    fn new(
        env: &Bound<'_, PyAny>,
        gamma: Option<f64>,
        rmax: Option<f64>,
        k: usize,
        seed: u64,
    ) -> PyResult<PyClassInitializer<Self>> {
        let recipe = crate::recipe!(env.py(), Self, (env), {gamma, rmax, k, seed});
        let d = domain_of(env)?;
        let view = view_of(&d)?;
        let params = DoormaxParams::new(gamma_of(gamma, &Some(d.clone())), rmax.unwrap_or_else(|| max_reward(&d)))
            .k(k)
            .check()
            .map_err(value_error)?;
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
