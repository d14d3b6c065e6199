//! The domains as Python objects: [`Domain`] (a world, its true MDP and its views; one step of
//! it is what the Gymnasium environment calls) and [`VectorStepper`] (many copies stepped in one
//! call, the vectorised environment).

use crate::{value_error, Np2, Np3};
use help_domains::registry::{self, ParamValue, World};
use help_domains::robot_taxi::{self, RobotPassenger};
use help_domains::taxi::Passenger;
use help_mdp::instruction::CollisionTest;
use help_mdp::{
    rng_from_seed, Environment, FactoredView, FeatureTable, ObjectView, Outcome, Rng, TabularEnvironment, TabularMdp,
    TabularMdpBuilder,
};
use numpy::{
    AllowTypeChange, IntoPyArray, PyArray1, PyArray2, PyArrayLike1, PyArrayLike2, PyArrayLike3, PyReadonlyArray1,
};
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyFloat, PyInt, PyList, PyTuple};
use rand::Rng as _;
use std::sync::{Arc, OnceLock};

/// A domain: its world, its true MDP, and what learners and protocols need to know of it.
pub(crate) struct DomainInner {
    pub name: String,
    /// The named world (help-domains' registry); `None` for a user's own tabular MDP.
    pub world: Option<registry::World>,
    env: Arc<dyn Environment + Send + Sync>,
    view: Option<Arc<dyn ObjectView + Send + Sync>>,
    factored: Option<Arc<dyn FactoredView + Send + Sync>>,
    pub mdp: TabularMdp,
    pub default_gamma: f64,
    pub features: Option<FeatureTable>,
    pub collision: Option<CollisionTest>,
    /// Whether Gymnasium gives this domain's rewards as Python ints (Taxi: -1, -10, 20), so that
    /// `P` and a step's reward are ints as there.
    pub integer_rewards: bool,
    /// `masks[state * n_actions + action]`: 1 where the action can change the state (built on
    /// first use; the environments' `action_mask`).
    masks: OnceLock<Vec<i8>>,
}

impl DomainInner {
    /// The environment agents act in.
    pub fn env(&self) -> &(dyn Environment + Send + Sync) {
        self.env.as_ref()
    }

    /// The object-oriented view (DOORmax and the MBP learners read it).
    pub fn view(&self) -> Option<&dyn ObjectView> {
        self.view.as_deref().map(|v| v as &dyn ObjectView)
    }

    /// The factored (DBN) view, for Factored R-Max.
    pub fn factored(&self) -> Option<&dyn FactoredView> {
        self.factored.as_deref().map(|v| v as &dyn FactoredView)
    }

    /// A ValueError unless `other` is this domain (the same object, or the same true MDP):
    /// what a teacher or instructor made for one domain checks before a run on another.
    pub fn check_same(&self, other: &DomainInner, what: &str) -> PyResult<()> {
        if std::ptr::eq(self, other) || self.mdp == other.mdp {
            return Ok(());
        }
        Err(value_error(format!(
            "this {what} was made for {} ({} states, {} actions), not for the run's domain {} ({} states, {} actions): make it with the run's domain",
            self.name,
            self.mdp.n_states(),
            self.mdp.n_actions(),
            other.name,
            other.mdp.n_states(),
            other.mdp.n_actions()
        )))
    }

    fn check(&self, state: usize, action: usize) -> PyResult<()> {
        self.env().check(state, action).map_err(value_error)
    }

    fn render(&self, state: usize) -> PyResult<String> {
        self.check(state, 0)?;
        let text = match &self.world {
            Some(world) => world.render(state).map_err(value_error)?,
            None => format!("state {state}"),
        };
        Ok(if text.ends_with('\n') { text } else { text + "\n" })
    }

    /// Every state's action mask, row-major: 1 where an action changes the state (for Taxi:
    /// exactly Gymnasium's `action_mask`).
    fn masks(&self) -> &[i8] {
        self.masks.get_or_init(|| {
            let mdp = &self.mdp;
            (0..mdp.n_states())
                .flat_map(|s| {
                    (0..mdp.n_actions()).map(move |a| i8::from(mdp.outcomes(s, a).iter().any(|o| o.next_state != s)))
                })
                .collect()
        })
    }

    /// The action mask of one state (in range).
    fn action_mask(&self, state: usize) -> &[i8] {
        let m = self.mdp.n_actions();
        &self.masks()[state * m..(state + 1) * m]
    }

    /// A reward as Python gives it: an int where Gymnasium's counterpart gives ints.
    fn reward_object<'py>(&self, py: Python<'py>, reward: f64) -> PyResult<Bound<'py, PyAny>> {
        if self.integer_rewards && reward.fract() == 0.0 && reward.abs() <= 9.0e15 {
            Ok((reward as i64).into_pyobject(py)?.into_any())
        } else {
            Ok(reward.into_pyobject(py)?.into_any())
        }
    }

    /// The outcome of `(state, action)` that `u` in [0, 1) chooses, as Gymnasium's toy-text
    /// environments choose it (`categorical_sample`: the first outcome whose cumulative
    /// probability exceeds `u`; the last one if rounding leaves none).
    fn choose(&self, state: usize, action: usize, u: f64) -> Outcome {
        let outcomes = self.mdp.outcomes(state, action);
        let mut cumulative = 0.0;
        for o in outcomes {
            cumulative += o.probability;
            if cumulative > u {
                return *o;
            }
        }
        outcomes[outcomes.len() - 1]
    }

    /// What a picture of the domain needs that no state changes (see `Domain.layout`).
    fn layout<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        match &self.world {
            Some(World::Taxi(taxi)) => {
                let map = taxi.map();
                let frame = format!("+{}+", "-".repeat(2 * map.n_cols() - 1));
                let mut rows = vec![frame.clone()];
                rows.extend(map.rows().iter().cloned());
                rows.push(frame);
                let stands: Vec<(String, usize, usize)> =
                    map.stands().iter().map(|s| (s.name.to_string(), s.row, s.col)).collect();
                d.set_item("kind", "taxi")?;
                d.set_item("n_rows", map.n_rows())?;
                d.set_item("n_cols", map.n_cols())?;
                d.set_item("rows", rows)?;
                d.set_item("stands", stands)?;
            }
            Some(World::Lock(lock)) => {
                d.set_item("kind", "lock")?;
                d.set_item("n_tumblers", lock.n_tumblers())?;
                d.set_item("combination", lock.combination())?;
            }
            Some(World::RobotTaxi(_)) => {
                let stands: Vec<(String, usize, usize)> =
                    robot_taxi::STANDS.iter().map(|&(name, x, y)| (name.to_string(), x, y)).collect();
                d.set_item("kind", "robot-taxi")?;
                d.set_item("grid_size", robot_taxi::GRID_SIZE)?;
                d.set_item("n_headings", robot_taxi::N_HEADINGS)?;
                d.set_item("stands", stands)?;
            }
            Some(World::Highway(highway)) => {
                d.set_item("kind", "highway")?;
                d.set_item("n_rows", highway.n_rows())?;
                d.set_item("n_columns", help_domains::highway::N_COLUMNS)?;
                d.set_item("n_cars", highway.n_cars())?;
            }
            None => {
                d.set_item("kind", "tabular")?;
                d.set_item("n_states", self.mdp.n_states())?;
            }
        }
        Ok(d)
    }

    /// A state in its parts (see `Domain.state_parts`).
    fn state_parts<'py>(&self, py: Python<'py>, state: usize) -> PyResult<Bound<'py, PyDict>> {
        self.check(state, 0)?;
        let d = PyDict::new(py);
        match &self.world {
            Some(World::Taxi(taxi)) => {
                let s = taxi.decode(state).map_err(value_error)?;
                d.set_item("row", s.row)?;
                d.set_item("col", s.col)?;
                d.set_item(
                    "passenger",
                    match s.passenger {
                        Passenger::AtStand(i) => i,
                        Passenger::InTaxi => taxi.n_stands(),
                    },
                )?;
                d.set_item("destination", s.destination)?;
            }
            Some(World::Lock(lock)) => {
                let tumblers: Vec<bool> = (0..lock.n_tumblers()).map(|i| state & (1 << i) != 0).collect();
                d.set_item("tumblers", tumblers)?;
                d.set_item("open", lock.is_open(state))?;
            }
            Some(World::RobotTaxi(robot)) => {
                let s = robot.decode(state).map_err(value_error)?;
                d.set_item("x", s.x)?;
                d.set_item("y", s.y)?;
                d.set_item("heading", s.heading)?;
                d.set_item(
                    "passenger",
                    match s.passenger {
                        RobotPassenger::AtStand(i) => i,
                        RobotPassenger::InRobot => robot_taxi::N_STANDS,
                    },
                )?;
                d.set_item("destination", s.destination)?;
            }
            Some(World::Highway(highway)) => {
                let s = highway.decode(state).map_err(value_error)?;
                let cars: Vec<(usize, usize)> = s.cars.iter().map(|c| (c.row, c.lane)).collect();
                d.set_item("column", s.column)?;
                d.set_item("cars", cars)?;
                d.set_item("collision", highway.is_collision_state(state))?;
            }
            None => d.set_item("state", state)?,
        }
        Ok(d)
    }
}

/// A keyword argument as the registry reads it (`None` means not given).
fn param_value(value: &Bound<'_, PyAny>) -> PyResult<Option<ParamValue>> {
    let other = || -> PyResult<ParamValue> { Ok(ParamValue::Other(value.repr()?.to_string())) };
    Ok(Some(if value.is_none() {
        return Ok(None);
    } else if value.is_instance_of::<PyBool>() {
        other()?
    } else if value.is_instance_of::<PyInt>() {
        value.extract::<i64>().map(ParamValue::Integer).or_else(|_| other())?
    } else if value.is_instance_of::<PyFloat>() {
        ParamValue::Float(value.extract()?)
    } else if let Ok(pairs) = value.extract::<Vec<(usize, bool)>>() {
        ParamValue::Pairs(pairs)
    } else {
        other()?
    }))
}

/// Builds a named domain of help-domains' registry (the command line's names and words).
fn build(name: &str, params: &Option<Bound<'_, PyDict>>) -> PyResult<DomainInner> {
    let mut given = Vec::new();
    if let Some(params) = params {
        for (key, value) in params.iter() {
            if let Some(value) = param_value(&value)? {
                given.push((key.extract::<String>()?, value));
            }
        }
    }
    let named = registry::build(name, &given).map_err(value_error)?;
    Ok(DomainInner {
        integer_rewards: matches!(named.world, World::Taxi(_)),
        masks: OnceLock::new(),
        name: named.name,
        env: named.world.env(),
        view: named.world.view(),
        factored: named.world.factored(),
        world: Some(named.world),
        mdp: named.mdp,
        default_gamma: named.default_gamma,
        features: named.features,
        collision: named.collision,
    })
}

/// A domain: `Domain("taxi")`, `Domain("lock", n=8, k=3)`, `Domain("highway", n_cars=3)`, ...,
/// or a user's own tabular MDP with `Domain.from_arrays(P, R, ...)`.
#[pyclass(frozen, module = "helplab._core")]
pub struct Domain {
    pub(crate) inner: Arc<DomainInner>,
    /// The constructor call (`Domain(name, **params)` or `Domain.from_arrays(...)` with copies
    /// of the arrays): a domain is pickled and copied as it.
    recipe: Py<PyAny>,
}

#[pymethods]
impl Domain {
    #[new]
    #[pyo3(signature = (name, **params))]
    fn new(py: Python<'_>, name: &str, params: Option<Bound<'_, PyDict>>) -> PyResult<Self> {
        let inner = Arc::new(build(name, &params)?);
        let kwargs = params.unwrap_or_else(|| PyDict::new(py)).copy()?;
        let recipe = crate::partial(py.get_type::<Self>().as_any(), PyTuple::new(py, [name])?, &kwargs)?;
        Ok(Self { inner, recipe })
    }

    /// A user's own MDP: `transitions[s, a, s2]` probabilities, `rewards[s, a]` (or
    /// `rewards[s, a, s2]`), optional `terminal[s2]` (entering the state ends an episode) and
    /// `start[s]` probabilities (default: uniform over the non-terminal states).
    #[staticmethod]
    #[pyo3(signature = (transitions, rewards, terminal=None, start=None, gamma=0.95, name="tabular".to_string()))]
    fn from_arrays(
        py: Python<'_>,
        transitions: PyArrayLike3<'_, f64, AllowTypeChange>,
        rewards: &Bound<'_, PyAny>,
        terminal: Option<PyArrayLike1<'_, bool, AllowTypeChange>>,
        start: Option<PyArrayLike1<'_, f64, AllowTypeChange>>,
        gamma: f64,
        name: String,
    ) -> PyResult<Self> {
        let p = transitions.as_array();
        let (n_states, n_actions, n_next) = p.dim();
        if n_next != n_states {
            return Err(value_error(format!(
                "transitions has shape ({n_states}, {n_actions}, {n_next}): give (S, A, S) probabilities"
            )));
        }
        let reward_at: Box<dyn Fn(usize, usize, usize) -> f64> =
            if let Ok(r) = rewards.extract::<PyArrayLike2<'_, f64, AllowTypeChange>>() {
                let r = r.as_array().to_owned();
                if r.dim() != (n_states, n_actions) {
                    return Err(value_error(format!("rewards has shape {:?}: give (S, A) or (S, A, S)", r.dim())));
                }
                Box::new(move |s, a, _| r[[s, a]])
            } else {
                let r = rewards.extract::<PyArrayLike3<'_, f64, AllowTypeChange>>()?.as_array().to_owned();
                if r.dim() != (n_states, n_actions, n_states) {
                    return Err(value_error(format!("rewards has shape {:?}: give (S, A) or (S, A, S)", r.dim())));
                }
                Box::new(move |s, a, s2| r[[s, a, s2]])
            };
        let terminal: Vec<bool> = match &terminal {
            Some(t) => t.as_array().to_vec(),
            None => vec![false; n_states],
        };
        if terminal.len() != n_states {
            return Err(value_error(format!("terminal has {} values for {n_states} states", terminal.len())));
        }
        let mut builder = TabularMdpBuilder::new(n_states, n_actions);
        for s in 0..n_states {
            for a in 0..n_actions {
                for s2 in 0..n_states {
                    let prob = p[[s, a, s2]];
                    if prob != 0.0 {
                        builder.outcome(s, a, prob, s2, reward_at(s, a, s2), terminal[s2]).map_err(value_error)?;
                    }
                }
            }
        }
        match &start {
            Some(start) => {
                for (s, &prob) in start.as_array().iter().enumerate() {
                    if prob != 0.0 {
                        builder.start(s, prob);
                    }
                }
            }
            None => {
                let starts: Vec<usize> = (0..n_states).filter(|&s| !terminal[s]).collect();
                builder.uniform_start(&starts);
            }
        }
        let mdp = builder.build().map_err(value_error)?;
        help_mdp::Discount::new(gamma).map_err(value_error)?;
        let kwargs = PyDict::new(py);
        kwargs.set_item("terminal", terminal.into_pyarray(py))?;
        kwargs.set_item("start", start.map(|s| s.as_array().to_owned().into_pyarray(py)))?;
        kwargs.set_item("gamma", gamma)?;
        kwargs.set_item("name", &name)?;
        let args = PyTuple::new(py, [p.to_owned().into_pyarray(py).into_any(), rewards.call_method0("copy")?])?;
        let recipe = crate::partial(&py.get_type::<Self>().getattr("from_arrays")?, args, &kwargs)?;
        Ok(Self {
            recipe,
            inner: Arc::new(DomainInner {
                name,
                world: None,
                env: Arc::new(TabularEnvironment::new(mdp.clone())),
                view: None,
                factored: None,
                mdp,
                default_gamma: gamma,
                features: None,
                collision: None,
                integer_rewards: false,
                masks: OnceLock::new(),
            }),
        })
    }

    /// The domain's name.
    #[getter]
    fn name(&self) -> String {
        self.inner.name.clone()
    }

    /// Number of states.
    #[getter]
    fn n_states(&self) -> usize {
        self.inner.mdp.n_states()
    }

    /// Number of actions.
    #[getter]
    fn n_actions(&self) -> usize {
        self.inner.mdp.n_actions()
    }

    /// The discount used when none is given.
    #[getter]
    fn default_gamma(&self) -> f64 {
        self.inner.default_gamma
    }

    /// One name per action.
    #[getter]
    fn action_names(&self) -> Vec<String> {
        let env = self.inner.env();
        (0..env.n_actions()).map(|a| env.action_name(a)).collect()
    }

    /// The start distribution, one probability per state.
    fn start_distribution<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        let mut p = vec![0.0; self.inner.mdp.n_states()];
        for &(s, prob) in self.inner.mdp.start_distribution() {
            p[s] += prob;
        }
        p.into_pyarray(py)
    }

    /// The true MDP in Gymnasium's format: `P[s][a] = [(probability, next_state, reward, terminated), ...]`
    /// (Taxi's rewards are ints, as in Gymnasium).
    #[allow(non_snake_case)]
    fn gym_P<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let mdp = &self.inner.mdp;
        let p = PyDict::new(py);
        for s in 0..mdp.n_states() {
            let row = PyDict::new(py);
            for a in 0..mdp.n_actions() {
                let outcomes = PyList::empty(py);
                for o in mdp.outcomes(s, a) {
                    outcomes.append(PyTuple::new(
                        py,
                        [
                            o.probability.into_pyobject(py)?.into_any(),
                            o.next_state.into_pyobject(py)?.into_any(),
                            self.inner.reward_object(py, o.reward)?,
                            pyo3::types::PyBool::new(py, o.terminal).to_owned().into_any(),
                        ],
                    )?)?;
                }
                row.set_item(a, outcomes)?;
            }
            p.set_item(s, row)?;
        }
        Ok(p)
    }

    /// The true MDP as dense arrays: `(transitions[s, a, s2], expected rewards[s, a], terminal
    /// probability[s, a])`.
    fn to_arrays<'py>(&self, py: Python<'py>) -> (Np3<'py, f64>, Np2<'py, f64>, Np2<'py, f64>) {
        let mdp = &self.inner.mdp;
        let (n, m) = (mdp.n_states(), mdp.n_actions());
        let mut p = numpy::ndarray::Array3::<f64>::zeros((n, m, n));
        let mut r = numpy::ndarray::Array2::<f64>::zeros((n, m));
        let mut t = numpy::ndarray::Array2::<f64>::zeros((n, m));
        for s in 0..n {
            for a in 0..m {
                for o in mdp.outcomes(s, a) {
                    p[[s, a, o.next_state]] += o.probability;
                    r[[s, a]] += o.probability * o.reward;
                    if o.terminal {
                        t[[s, a]] += o.probability;
                    }
                }
            }
        }
        (p.into_pyarray(py), r.into_pyarray(py), t.into_pyarray(py))
    }

    /// One step of the true MDP, the outcome chosen by `u` in [0, 1) as Gymnasium's toy-text
    /// environments choose it (`categorical_sample`: the first outcome whose cumulative
    /// probability exceeds `u`): `(next_state, reward, terminated, probability)`; the reward is an
    /// int where Gymnasium gives ints (Taxi).
    #[pyo3(signature = (state, action, u=0.0))]
    fn step<'py>(
        &self,
        py: Python<'py>,
        state: usize,
        action: usize,
        u: f64,
    ) -> PyResult<(usize, Bound<'py, PyAny>, bool, f64)> {
        self.inner.check(state, action)?;
        let chosen = self.inner.choose(state, action, u);
        Ok((chosen.next_state, self.inner.reward_object(py, chosen.reward)?, chosen.terminal, chosen.probability))
    }

    /// What a picture of the domain needs that no state changes, as a dict with its `kind`:
    /// `"taxi"` (`n_rows`, `n_cols`, `rows`: the map's text lines with the `+---+` frame, as
    /// Gymnasium's `MAP`; `stands`: `(letter, row, col)` in index order), `"lock"` (`n_tumblers`,
    /// `combination`: `(tumbler, value)` pairs), `"robot-taxi"` (`grid_size`, `n_headings`,
    /// `stands`: `(letter, x, y)`), `"highway"` (`n_rows`, `n_columns`, `n_cars`) or `"tabular"`.
    fn layout<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        self.inner.layout(py)
    }

    /// A state in its parts, as a dict: Taxi `row`, `col`, `passenger` (a stand's index, or the
    /// number of stands while it rides) and `destination`; the lock `tumblers` (tumbler 0 first)
    /// and `open`; the robot taxi `x`, `y` (0 = south), `heading` (bins of 30 degrees
    /// counter-clockwise from east), `passenger` (4 while carried) and `destination`; the highway
    /// `column` (0-4), `cars` as `(row, lane)` and `collision`; a user's MDP `state`.
    fn state_parts<'py>(&self, py: Python<'py>, state: usize) -> PyResult<Bound<'py, PyDict>> {
        self.inner.state_parts(py, state)
    }

    /// The state as text (what `render_mode="ansi"` returns).
    fn render(&self, state: usize) -> PyResult<String> {
        self.inner.render(state)
    }

    /// 1 where the action changes the state (Taxi: Gymnasium's `action_mask`).
    fn action_mask<'py>(&self, py: Python<'py>, state: usize) -> PyResult<Bound<'py, PyArray1<i8>>> {
        self.inner.check(state, 0)?;
        Ok(PyArray1::from_slice(py, self.inner.action_mask(state)))
    }

    /// Pickling and copying: the domain is rebuilt by its constructor call.
    fn __reduce__<'py>(&self, py: Python<'py>) -> (Py<PyAny>, Bound<'py, PyTuple>) {
        (self.recipe.clone_ref(py), PyTuple::empty(py))
    }

    fn __repr__(&self) -> String {
        format!("Domain({:?}: {} states, {} actions)", self.inner.name, self.n_states(), self.n_actions())
    }
}

/// Many copies of a domain stepped in one call, with Gymnasium's next-step autoreset: a copy that
/// ended (terminated, or truncated at `max_episode_steps`) is reset by the following `step`, whose
/// action for it is ignored and whose reward for it is 0.
#[pyclass(module = "helplab._core")]
pub struct VectorStepper {
    /// The Domain object (pickled with the stepper).
    domain_object: Py<Domain>,
    domain: Arc<DomainInner>,
    rng: Rng,
    states: Vec<usize>,
    elapsed: Vec<usize>,
    ended: Vec<bool>,
    max_episode_steps: Option<usize>,
}

#[pymethods]
impl VectorStepper {
    #[new]
    #[pyo3(signature = (domain, num_envs, max_episode_steps=None, seed=0))]
    fn new(domain: &Bound<'_, Domain>, num_envs: usize, max_episode_steps: Option<usize>, seed: u64) -> PyResult<Self> {
        if num_envs == 0 {
            return Err(value_error("num_envs must be at least 1"));
        }
        if max_episode_steps == Some(0) {
            return Err(value_error("max_episode_steps must be at least 1 (or None: no limit)"));
        }
        // A state, a step count and an end flag per copy, and the arrays a step returns.
        crate::check_allocation(num_envs, 40, &format!("VectorStepper with {num_envs} environments"))?;
        Ok(Self {
            domain_object: domain.clone().unbind(),
            domain: domain.get().inner.clone(),
            rng: rng_from_seed(seed),
            states: vec![0; num_envs],
            elapsed: vec![0; num_envs],
            ended: vec![false; num_envs],
            max_episode_steps,
        })
    }

    /// Number of copies.
    #[getter]
    fn num_envs(&self) -> usize {
        self.states.len()
    }

    /// Pickling and copying: rebuilt with the same domain, then `__setstate__` restores the
    /// generator's position and every copy's state.
    #[allow(clippy::type_complexity)]
    fn __reduce__<'py>(
        &self,
        py: Python<'py>,
    ) -> PyResult<(Bound<'py, PyAny>, (Py<Domain>, usize, Option<usize>), Bound<'py, PyTuple>)> {
        let state = (crate::rng_state(&self.rng), self.states.clone(), self.elapsed.clone(), self.ended.clone())
            .into_pyobject(py)?;
        let args = (self.domain_object.clone_ref(py), self.states.len(), self.max_episode_steps);
        Ok((py.get_type::<Self>().into_any(), args, state))
    }

    fn __setstate__(&mut self, state: (crate::RngState, Vec<usize>, Vec<usize>, Vec<bool>)) -> PyResult<()> {
        let (rng, states, elapsed, ended) = state;
        let n = self.states.len();
        let rng = crate::rng_from_state(rng)?;
        if states.len() != n || elapsed.len() != n || ended.len() != n {
            return Err(value_error(format!("a VectorStepper state for {n} environments has {} states", states.len())));
        }
        if let Some(&bad) = states.iter().find(|&&s| s >= self.domain.mdp.n_states()) {
            return Err(value_error(help_mdp::MdpError::StateOutOfRange {
                state: bad,
                n_states: self.domain.mdp.n_states(),
            }));
        }
        self.rng = rng;
        (self.states, self.elapsed, self.ended) = (states, elapsed, ended);
        Ok(())
    }

    /// Resets every copy (restarting the generator from `seed` when one is given); returns the states.
    #[pyo3(signature = (seed=None))]
    fn reset<'py>(&mut self, py: Python<'py>, seed: Option<u64>) -> Bound<'py, PyArray1<i64>> {
        if let Some(seed) = seed {
            self.rng = rng_from_seed(seed);
        }
        let env = self.domain.env();
        for i in 0..self.states.len() {
            self.states[i] = env.reset(&mut self.rng);
            self.elapsed[i] = 0;
            self.ended[i] = false;
        }
        self.states.iter().map(|&s| s as i64).collect::<Vec<_>>().into_pyarray(py)
    }

    /// Steps every copy: `(states, rewards, terminated, truncated, probabilities)` as numpy
    /// arrays. Each copy's outcome is drawn from the true MDP as `Domain.step` draws it (one
    /// uniform number, only where a pair has more than one outcome), and its probability is that
    /// outcome's in `P` (1 for a copy reset by this step, as Gymnasium's reset info says).
    #[allow(clippy::type_complexity)]
    fn step<'py>(
        &mut self,
        py: Python<'py>,
        actions: PyReadonlyArray1<'py, i64>,
    ) -> PyResult<(
        Bound<'py, PyArray1<i64>>,
        Bound<'py, PyArray1<f64>>,
        Bound<'py, PyArray1<bool>>,
        Bound<'py, PyArray1<bool>>,
        Bound<'py, PyArray1<f64>>,
    )> {
        let n = self.states.len();
        let actions = actions.as_array();
        if actions.len() != n {
            return Err(value_error(format!("{} actions for {n} environments", actions.len())));
        }
        let n_actions = self.domain.mdp.n_actions();
        if let Some(bad) = actions.iter().find(|&&a| a < 0 || a as usize >= n_actions) {
            return Err(value_error(help_mdp::MdpError::ActionOutOfRange { action: *bad as usize, n_actions }));
        }
        let mut obs = vec![0i64; n];
        let mut rewards = vec![0.0; n];
        let mut terminated = vec![false; n];
        let mut truncated = vec![false; n];
        let mut probabilities = vec![1.0; n];
        let domain = &self.domain;
        let env = domain.env();
        let limit = self.max_episode_steps.unwrap_or(usize::MAX);
        for i in 0..n {
            if self.ended[i] {
                self.states[i] = env.reset(&mut self.rng);
                self.elapsed[i] = 0;
                self.ended[i] = false;
            } else {
                let (state, action) = (self.states[i], actions[i] as usize);
                let o = if domain.mdp.outcomes(state, action).len() == 1 {
                    domain.mdp.outcomes(state, action)[0]
                } else {
                    domain.choose(state, action, self.rng.gen::<f64>())
                };
                self.states[i] = o.next_state;
                self.elapsed[i] += 1;
                rewards[i] = o.reward;
                probabilities[i] = o.probability;
                terminated[i] = o.terminal;
                truncated[i] = !o.terminal && self.elapsed[i] >= limit;
                self.ended[i] = terminated[i] || truncated[i];
            }
            obs[i] = self.states[i] as i64;
        }
        Ok((
            obs.into_pyarray(py),
            rewards.into_pyarray(py),
            terminated.into_pyarray(py),
            truncated.into_pyarray(py),
            probabilities.into_pyarray(py),
        ))
    }

    /// The action mask of every copy's current state, shape `(num_envs, n_actions)`, int8: 1
    /// where the action can change the state (for Taxi, Gymnasium's `info["action_mask"]`).
    fn action_masks<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<i8>>> {
        let m = self.domain.mdp.n_actions();
        let mut flat = Vec::with_capacity(self.states.len() * m);
        for &s in &self.states {
            flat.extend_from_slice(self.domain.action_mask(s));
        }
        let masks = numpy::ndarray::Array2::from_shape_vec((self.states.len(), m), flat).map_err(value_error)?;
        Ok(masks.into_pyarray(py))
    }
}

/// Registers the classes.
pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<Domain>()?;
    m.add_class::<VectorStepper>()?;
    Ok(())
}
