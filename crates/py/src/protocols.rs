//! The protocols from Python: `solve`, the simulated teachers and instructors, a Python teacher
//! adapted to [`Teacher`], `run_apprenticeship` (Algorithm 1) and `run_instruction` (the
//! paused-world loop of chapter 4), returning the metrics the command line reports.

use crate::domain::DomainInner;
use crate::learners::{domain_of, try_lock, PyAgent};
use crate::{value_error, Interrupts, Np1};
use help_mdp::apprenticeship::{self, ProtocolConfig};
use help_mdp::instruction::{self, InstructionConfig, RewardSource};
use help_mdp::{
    greedy_policy, rng_from_seed, value_iteration_until, Discount, Environment, Episode, EvaluationSet, Evaluator,
    InstructedLearner, Instructor, NoInstructor, NoTeacher, Rng, Teacher, Trace, Transition, ValueIterationConfig,
};
use help_rl::{InstructedQLearning, InstructedRMax, InstructionOptions, RMaxParams};
use help_teach::{
    AssociativeInstructor, AssociativeParams, DirectiveInstructor, DirectiveParams, HumanLike, InstructorMemory,
    MotivationalInstructor, MotivationalParams, OptimalQ, SimulatedInstructor, SimulatedTeacher, TeacherMemory, Timing,
    TraceWhen,
};
use numpy::IntoPyArray;
use pyo3::prelude::*;
use pyo3::types::{PyBytes, PyDict, PyList, PyTuple};
use std::sync::{Arc, Mutex};

fn discount(gamma: Option<f64>, domain: &DomainInner) -> PyResult<Discount> {
    Discount::new(gamma.unwrap_or(domain.default_gamma)).map_err(value_error)
}

/// `(V*, optimal policy)` of a domain's true MDP by value iteration (ties to the lowest action).
#[pyfunction]
#[pyo3(signature = (env, gamma=None))]
fn solve<'py>(
    py: Python<'py>,
    env: &Bound<'py, PyAny>,
    gamma: Option<f64>,
) -> PyResult<(Np1<'py, f64>, Np1<'py, i64>)> {
    let domain = domain_of(env)?;
    let gamma = discount(gamma, &domain)?;
    let interrupts = Interrupts::new();
    let solved = py.detach(|| {
        let values =
            value_iteration_until(&domain.mdp, &ValueIterationConfig::new(gamma), &mut || interrupts.keep_going())?;
        let policy = greedy_policy(&domain.mdp, &values.values, gamma)?;
        Ok::<_, help_mdp::MdpError>((values.values, policy))
    });
    let (values, policy) = interrupts.finish(solved)?;
    let actions: Vec<i64> = policy.actions().iter().map(|&a| a as i64).collect();
    Ok((values.into_pyarray(py), actions.into_pyarray(py)))
}

/// The simulated teacher of thesis section 3.2.1: optimal (or noisy with probability `noise`);
/// after an episode with a mistake (`traces="on-mistake"`), or after every episode until two in
/// a row succeed (`"until-two-successes"`), it gives a trace from the episode's start.
#[pyclass(frozen, module = "helplab._core", name = "SimulatedTeacher")]
pub struct PySimulatedTeacher {
    teacher: Mutex<SimulatedTeacher>,
    domain: Arc<DomainInner>,
    /// The constructor call: a pickle rebuilds the teacher with it, then restores its memory.
    recipe: Py<PyAny>,
}

#[pymethods]
impl PySimulatedTeacher {
    #[new]
    #[pyo3(signature = (env, *, gamma=None, epsilon=0.01, horizon=50, noise=0.0, traces="on-mistake"))]
    fn new(
        py: Python<'_>,
        env: &Bound<'_, PyAny>,
        gamma: Option<f64>,
        epsilon: f64,
        horizon: usize,
        noise: f64,
        traces: &str,
    ) -> PyResult<Self> {
        let recipe = crate::recipe!(py, Self, (env), {gamma, epsilon, horizon, noise, traces});
        let domain = domain_of(env)?;
        let when = match traces {
            "on-mistake" => TraceWhen::OnMistake,
            "until-two-successes" => TraceWhen::UntilTwoSuccesses,
            other => {
                return Err(value_error(format!("traces {other:?}: use \"on-mistake\" or \"until-two-successes\"")))
            }
        };
        let config = help_teach::TeacherConfig::new(discount(gamma, &domain)?, epsilon, horizon)
            .with_noise(noise)
            .with_traces(when);
        config.check().map_err(value_error)?;
        let teacher = py.detach(|| SimulatedTeacher::new(&domain.mdp, &config)).map_err(value_error)?;
        Ok(Self { teacher: Mutex::new(teacher), domain, recipe })
    }

    /// Pickling and copying: the teacher is rebuilt from its constructor's arguments, then given
    /// back what it remembers (episodes reviewed, traces given, successes in a row, questions
    /// answered, the pairs it has seen taken), so that it carries on as the original would.
    fn __reduce__<'py>(&self, py: Python<'py>) -> PyResult<(Py<PyAny>, Bound<'py, PyTuple>, Bound<'py, PyTuple>)> {
        let m = try_lock(&self.teacher, "teacher")?.memory();
        let seen: Vec<u8> = m.seen.iter().map(|&s| u8::from(s)).collect();
        let counts = (m.episodes_reviewed, m.traces_given, m.successes_in_a_row, m.questions_answered);
        let state = (counts, PyBytes::new(py, &seen)).into_pyobject(py)?;
        Ok((self.recipe.clone_ref(py), PyTuple::empty(py), state))
    }

    /// Restores a pickled teacher's memory.
    fn __setstate__(&self, state: ((usize, usize, usize, usize), Vec<u8>)) -> PyResult<()> {
        let ((episodes_reviewed, traces_given, successes_in_a_row, questions_answered), seen) = state;
        if let Some(bad) = seen.iter().find(|&&b| b > 1) {
            return Err(value_error(format!("cannot unpickle the teacher: a seen flag is {bad}, neither 0 nor 1")));
        }
        let seen = seen.iter().map(|&b| b == 1).collect();
        let memory = TeacherMemory { episodes_reviewed, traces_given, successes_in_a_row, questions_answered, seen };
        try_lock(&self.teacher, "teacher")?.resume(memory).map_err(value_error)
    }

    /// What the teacher does after `episode` (see `review` of a Python teacher): a trace as a
    /// list of `(state, action, reward, next_state, terminated)`, or None.
    #[pyo3(signature = (episode, seed=0))]
    fn review<'py>(&self, py: Python<'py>, episode: &Bound<'py, PyAny>, seed: u64) -> PyResult<Bound<'py, PyAny>> {
        let episode = episode_from_py(episode, &self.domain, &mut rng_from_seed(seed))?;
        let mut teacher = try_lock(&self.teacher, "teacher")?;
        match teacher.review(&episode, self.domain.env(), &mut rng_from_seed(seed)) {
            Some(trace) => Ok(episode_to_py(py, &trace)?.into_any()),
            None => Ok(py.None().into_bound(py)),
        }
    }
}

/// An episode as Python sees it: `{"start": s0, "transitions": [(s, a, r, s2, terminated), ...],
/// "total_reward": ...}`.
fn episode_to_py<'py>(py: Python<'py>, episode: &Episode) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("start", episode.start)?;
    let list = PyList::empty(py);
    for t in &episode.transitions {
        list.append((t.state, t.action, t.reward, t.next_state, t.terminal))?;
    }
    d.set_item("transitions", list)?;
    d.set_item("total_reward", episode.total_reward())?;
    Ok(d)
}

/// A trace from Python: a dict like [`episode_to_py`]'s, a list of transitions
/// `(state, action, reward, next_state, terminated)` (the first one's state is the start), or a
/// list of actions, driven in the environment from `start`.
fn trace_from_py(value: &Bound<'_, PyAny>, start: usize, env: &dyn Environment, rng: &mut Rng) -> PyResult<Trace> {
    let (start, items) = if let Ok(d) = value.cast::<PyDict>() {
        let s: usize = match d.get_item("start")? {
            Some(s) => s.extract()?,
            None => start,
        };
        let items = d.get_item("transitions")?.ok_or_else(|| {
            value_error("a trace dict needs \"transitions\": a list of (state, action, reward, next_state, terminated)")
        })?;
        (s, items)
    } else {
        (start, value.clone())
    };
    let mut trace = Episode::new(start);
    let mut state = start;
    for (i, item) in items.try_iter()?.enumerate() {
        let item = item?;
        if let Ok(action) = item.extract::<usize>() {
            env.check(state, action).map_err(|e| value_error(format!("trace step {i}: {e}")))?;
            let t = env.step(state, action, rng);
            trace.transitions.push(t);
            state = t.next_state;
            if t.terminal {
                break;
            }
        } else if let Ok((s, a, r, s2, terminal)) = item.extract::<(usize, usize, f64, usize, bool)>() {
            if i == 0 && !value.is_instance_of::<PyDict>() {
                trace.start = s;
            }
            trace.transitions.push(Transition { state: s, action: a, reward: r, next_state: s2, terminal });
            state = s2;
        } else {
            return Err(value_error(format!(
                "trace step {i} is {}: give an action, or a (state, action, reward, next_state, terminated) tuple",
                item.repr()?
            )));
        }
    }
    Ok(trace)
}

/// An episode given to `SimulatedTeacher.review` from Python (the same formats as a trace).
fn episode_from_py(value: &Bound<'_, PyAny>, domain: &DomainInner, rng: &mut Rng) -> PyResult<Episode> {
    let start = match value.cast::<PyDict>() {
        Ok(d) => d.get_item("start")?.map(|s| s.extract()).transpose()?.unwrap_or(0),
        Err(_) => 0,
    };
    trace_from_py(value, start, domain.env(), rng)
}

/// A Python object with `review(episode) -> trace or None`, as a help-mdp [`Teacher`]. Its
/// first exception (or malformed trace) is kept in `error`, which stops the run and is raised
/// when it returns.
struct PythonTeacher<'a> {
    object: Py<PyAny>,
    error: &'a Interrupts,
}

impl Teacher for PythonTeacher<'_> {
    fn review(&mut self, episode: &Episode, env: &dyn Environment, rng: &mut Rng) -> Option<Trace> {
        Python::attach(|py| {
            let result =
                episode_to_py(py, episode).and_then(|e| self.object.bind(py).call_method1("review", (e,))).and_then(
                    |v| if v.is_none() { Ok(None) } else { trace_from_py(&v, episode.start, env, rng).map(Some) },
                );
            match result {
                Ok(trace) => trace,
                Err(e) => {
                    self.error.keep(e);
                    None
                }
            }
        })
    }
}

/// The teacher argument of `run_apprenticeship`.
enum TeacherArg<'a> {
    None,
    Simulated(&'a mut SimulatedTeacher),
    Python(PythonTeacher<'a>),
}

/// A dict of metrics; `None` values for events that did not happen.
fn put<'py, T: pyo3::IntoPyObject<'py>>(d: &Bound<'py, PyDict>, key: &str, value: T) -> PyResult<()> {
    d.set_item(key, value)
}

/// Algorithm 1 of the thesis: the agent acts for an episode of at most `horizon` steps, then the
/// teacher (None, a `SimulatedTeacher`, or any object with `review(episode)`) may give a trace
/// from the episode's start; repeated until `max_agent_steps` or `max_episodes`. Returns the
/// metrics `helplab run` reports for an apprenticeship arm, and one record per episode.
#[pyfunction]
#[pyo3(signature = (env, agent, teacher=None, *, gamma=None, epsilon=0.01, horizon=50, max_agent_steps=20_000,
    max_episodes=2_000, seed=0))]
#[allow(clippy::too_many_arguments)]
fn run_apprenticeship<'py>(
    py: Python<'py>,
    env: &Bound<'py, PyAny>,
    agent: PyRef<'py, PyAgent>,
    teacher: Option<&Bound<'py, PyAny>>,
    gamma: Option<f64>,
    epsilon: f64,
    horizon: usize,
    max_agent_steps: usize,
    max_episodes: usize,
    seed: u64,
) -> PyResult<Bound<'py, PyDict>> {
    let domain = domain_of(env)?;
    let gamma = discount(gamma, &domain)?;
    let simulated = teacher.and_then(|t| t.cast::<PySimulatedTeacher>().ok()).cloned();
    if let Some(t) = &simulated {
        t.get().domain.check_same(&domain, "teacher")?;
    }
    let mut simulated_guard = simulated.as_ref().map(|t| try_lock(&t.get().teacher, "teacher")).transpose()?;
    let interrupts = Interrupts::new();
    let mut teacher_arg = match (teacher, simulated_guard.as_deref_mut()) {
        (None, _) => TeacherArg::None,
        (Some(_), Some(t)) => TeacherArg::Simulated(t),
        (Some(t), None) if t.is_none() => TeacherArg::None,
        (Some(t), None) => {
            if !t.hasattr("review")? {
                return Err(value_error(format!(
                    "teacher {} has no review(episode) method: give an object whose review returns a trace or None",
                    t.repr()?
                )));
            }
            TeacherArg::Python(PythonTeacher { object: t.clone().unbind(), error: &interrupts })
        }
    };
    let protocol = ProtocolConfig { horizon, max_agent_steps, max_episodes };
    let mut guard = agent.lock()?;
    let journaled: &mut help_mdp::JournaledAgent = &mut guard;
    let result = py.detach(|| {
        let evaluator = Evaluator::new(domain.mdp.clone(), gamma, EvaluationSet::StartStates, epsilon)?;
        let mut no_teacher = NoTeacher;
        let teacher: &mut dyn Teacher = match &mut teacher_arg {
            TeacherArg::None => &mut no_teacher,
            TeacherArg::Simulated(t) => &mut **t,
            TeacherArg::Python(t) => t,
        };
        let mut rng = rng_from_seed(seed);
        let mut keep_going = || interrupts.keep_going();
        let outcome = apprenticeship::run_until(
            domain.env(),
            journaled,
            teacher,
            &evaluator,
            &protocol,
            &mut rng,
            &mut keep_going,
        )?;
        let starts = evaluator.states().to_vec();
        let agent_values = evaluator.policy_values(&help_mdp::Agent::greedy_policy(journaled))?;
        let mean = |f: &dyn Fn(usize) -> f64| starts.iter().map(|&s| f(s)).sum::<f64>() / starts.len() as f64;
        let final_value = mean(&|s| agent_values[s]);
        let optimal_value = mean(&|s| evaluator.optimal_values()[s]);
        let teacher_value = starts
            .iter()
            .all(|&s| teacher.policy_value(s).is_some())
            .then(|| mean(&|s| teacher.policy_value(s).unwrap_or(f64::NAN)));
        Ok::<_, help_mdp::MdpError>((outcome, final_value, optimal_value, teacher_value))
    });
    let (outcome, final_value, optimal_value, teacher_value) = interrupts.finish(result)?;
    let d = PyDict::new(py);
    put(&d, "steps_to_optimal", outcome.steps_to_optimal)?;
    put(&d, "episodes_to_optimal", outcome.episodes_to_optimal)?;
    put(&d, "traces_to_optimal", outcome.traces_to_optimal)?;
    put(&d, "traces", outcome.traces)?;
    put(&d, "valid_traces", outcome.valid_traces)?;
    put(&d, "teacher_steps", outcome.teacher_steps)?;
    put(&d, "agent_steps", outcome.agent_steps)?;
    put(&d, "episodes", outcome.episodes)?;
    let final_fraction = outcome.records.last().map_or(outcome.initial_fraction_optimal, |r| r.fraction_optimal);
    put(&d, "final_fraction_optimal", final_fraction)?;
    let two = outcome.records.windows(2).find(|w| w[0].ended && w[1].ended).map(|w| w[1]);
    put(&d, "steps_to_two_successes", two.map(|r| r.agent_steps))?;
    put(&d, "traces_to_two_successes", two.map(|r| r.traces))?;
    put(&d, "final_value", final_value)?;
    put(&d, "optimal_value", optimal_value)?;
    if let Some(v) = teacher_value {
        put(&d, "teacher_value", v)?;
        put(&d, "value_over_teacher", final_value - v)?;
    }
    put(&d, "optimal_at_start", outcome.optimal_at_start)?;
    put(&d, "initial_fraction_optimal", outcome.initial_fraction_optimal)?;
    let records = PyList::empty(py);
    for r in &outcome.records {
        let row = PyDict::new(py);
        row.set_item("episode", r.episode)?;
        row.set_item("agent_steps", r.agent_steps)?;
        row.set_item("traces", r.traces)?;
        row.set_item("valid_traces", r.valid_traces)?;
        row.set_item("start", r.start)?;
        row.set_item("length", r.length)?;
        row.set_item("total_reward", r.total_reward)?;
        row.set_item("ended", r.ended)?;
        row.set_item("trace_given", r.trace_given)?;
        row.set_item("trace_valid", r.trace_valid)?;
        row.set_item("fraction_optimal", r.fraction_optimal)?;
        row.set_item("optimal", r.optimal)?;
        records.append(row)?;
    }
    d.set_item("records", records)?;
    Ok(d)
}

/// Human-like imperfections of an instructor (help-teach's `HumanLike`).
fn human(attention: f64, timing: &str, error: f64, fatigue: f64, max_error: f64) -> PyResult<HumanLike> {
    let timing = match timing {
        "early" => Timing::Early,
        "on-time" => Timing::OnTime,
        "late" => Timing::Late,
        other => return Err(value_error(format!("timing {other:?}: use \"early\", \"on-time\" or \"late\""))),
    };
    let h = HumanLike { attention, timing, error, fatigue, max_error, budget: None };
    h.check().map_err(value_error)?;
    Ok(h)
}

/// A simulated instructor of thesis section 4.3: `Instructor(env, "motivational" | "directive" |
/// "associative", ...)`, knowing Q*, with human-like attention, timing, errors and fatigue; a
/// directive one with `reaction = r >= 1` is a watcher who stops the world `r` steps after noticing
/// a bad proposal (0, the default: before it).
#[pyclass(frozen, module = "helplab._core", name = "Instructor")]
pub struct PyInstructor {
    instructor: Mutex<Box<dyn SimulatedInstructor + Send>>,
    motivational: bool,
    domain: Arc<DomainInner>,
    /// The constructor call: a pickle rebuilds the instructor with it, then restores its memory.
    recipe: Py<PyAny>,
}

#[pymethods]
impl PyInstructor {
    #[new]
    #[pyo3(signature = (env, kind, *, gamma=None, epsilon=0.01, punishment=-1.0, praise=1.0, praise_probability=0.0,
        show_negative=0, reaction=0, attention=1.0, timing="on-time", error=0.0, fatigue=0.0, max_error=0.5),
        text_signature = "(env, kind, *, gamma=None, epsilon=0.01, punishment=-1.0, praise=1.0, praise_probability=0.0, \
        show_negative=0, reaction=0, attention=1.0, timing='on-time', error=0.0, fatigue=0.0, max_error=0.5)")]
    #[allow(clippy::too_many_arguments)]
    fn new(
        py: Python<'_>,
        env: &Bound<'_, PyAny>,
        kind: &str,
        gamma: Option<f64>,
        epsilon: f64,
        punishment: f64,
        praise: f64,
        praise_probability: f64,
        show_negative: usize,
        reaction: usize,
        attention: f64,
        timing: &str,
        error: f64,
        fatigue: f64,
        max_error: f64,
    ) -> PyResult<Self> {
        let recipe = crate::recipe!(py, Self, (env, kind), {gamma, epsilon, punishment, praise, praise_probability,
            show_negative, reaction, attention, timing, error, fatigue, max_error});
        let domain = domain_of(env)?;
        let gamma = discount(gamma, &domain)?;
        let human = human(attention, timing, error, fatigue, max_error)?;
        let optimal = py.detach(|| OptimalQ::new(&domain.mdp, gamma)).map_err(value_error)?;
        if !(epsilon.is_finite() && epsilon >= 0.0) {
            return Err(value_error(format!("epsilon = {epsilon}: give a finite value >= 0")));
        }
        // The instructors judge with a strict margin: 0 stands for the smallest one.
        let epsilon = epsilon.max(1e-9);
        let instructor: Box<dyn SimulatedInstructor + Send> = match kind {
            "motivational" => Box::new(
                MotivationalInstructor::new(
                    optimal,
                    MotivationalParams { epsilon, punishment, praise, praise_probability, human },
                )
                .map_err(value_error)?,
            ),
            "directive" => Box::new(
                DirectiveInstructor::new(optimal, DirectiveParams { epsilon, reaction, show_negative, human })
                    .map_err(value_error)?,
            ),
            "associative" => Box::new(
                AssociativeInstructor::new(optimal, AssociativeParams { epsilon, human }).map_err(value_error)?,
            ),
            other => {
                return Err(value_error(format!(
                    "instructor {other:?}: use \"motivational\", \"directive\" or \"associative\""
                )))
            }
        };
        let motivational = kind == "motivational";
        Ok(Self { instructor: Mutex::new(instructor), motivational, domain, recipe })
    }

    /// Pickling and copying: the instructor is rebuilt from its constructor's arguments, then
    /// given back what it remembers of its runs (interactions given, which its fatigue and
    /// budget count; negatives shown and a pending click for a directive one; the transition a
    /// late motivational one judges next).
    fn __reduce__<'py>(&self, py: Python<'py>) -> PyResult<(Py<PyAny>, Bound<'py, PyTuple>, Bound<'py, PyTuple>)> {
        let m = try_lock(&self.instructor, "instructor")?.memory();
        let before = m.before_previous.map(|t| (t.state, t.action, t.reward, t.next_state, t.terminal));
        let state = (m.given, m.negatives_shown, m.pending, before).into_pyobject(py)?;
        Ok((self.recipe.clone_ref(py), PyTuple::empty(py), state))
    }

    /// Restores a pickled instructor's memory.
    #[allow(clippy::type_complexity)]
    fn __setstate__(
        &self,
        state: (usize, usize, Option<usize>, Option<(usize, usize, f64, usize, bool)>),
    ) -> PyResult<()> {
        let (given, negatives_shown, pending, before) = state;
        let n = self.domain.mdp.n_states();
        let before_previous = match before {
            Some((s, a, r, s2, terminal)) => {
                if s >= n || s2 >= n || a >= self.domain.mdp.n_actions() || !r.is_finite() {
                    return Err(value_error(format!(
                        "cannot unpickle the instructor: its remembered transition ({s}, {a}, {r}, {s2}) does not fit the domain"
                    )));
                }
                Some(Transition { state: s, action: a, reward: r, next_state: s2, terminal })
            }
            None => None,
        };
        let memory = InstructorMemory { given, negatives_shown, pending, before_previous };
        try_lock(&self.instructor, "instructor")?.resume(memory).map_err(value_error)
    }
}

/// The paused-world loop of thesis chapter 4: a Q-learning or R-Max learner (`learner="q-learning"`
/// or `"rmax"`) instructed by an `Instructor` (or none) for `max_steps` steps. Returns the metrics
/// `helplab run` reports for an instruction arm, and one record per check.
#[pyfunction]
#[pyo3(signature = (env, learner="q-learning", instructor=None, *, gamma=None, epsilon=0.01, max_steps=20_000,
    horizon=100, check_every=100, interaction_budget=None, veto=true, alpha=None, exploration=None, q_init=None,
    m=None, rmax=None, seed=0))]
#[allow(clippy::too_many_arguments)]
fn run_instruction<'py>(
    py: Python<'py>,
    env: &Bound<'py, PyAny>,
    learner: &str,
    instructor: Option<PyRef<'py, PyInstructor>>,
    gamma: Option<f64>,
    epsilon: f64,
    max_steps: usize,
    horizon: usize,
    check_every: usize,
    interaction_budget: Option<usize>,
    veto: bool,
    alpha: Option<f64>,
    exploration: Option<f64>,
    q_init: Option<f64>,
    m: Option<usize>,
    rmax: Option<f64>,
    seed: u64,
) -> PyResult<Bound<'py, PyDict>> {
    let domain = domain_of(env)?;
    let discount = discount(gamma, &domain)?;
    let g = discount.get();
    let (n, a) = (domain.mdp.n_states(), domain.mdp.n_actions());
    let mut options = match &domain.features {
        Some(f) => InstructionOptions::with_features(f.clone()),
        None => InstructionOptions::default(),
    };
    options.veto_overridden = veto;
    let mut learner: Box<dyn InstructedLearner + Send> = match learner {
        "q-learning" => {
            let params = crate::learners::q_learning_params(n, a, g, alpha, exploration, q_init)?;
            Box::new(InstructedQLearning::new(params, options).map_err(value_error)?)
        }
        "rmax" => {
            let worst = domain.mdp.max_abs_reward();
            let mut params = RMaxParams::new(n, a, g, rmax.unwrap_or(worst));
            if let Some(m) = m {
                params = params.m(m);
            }
            let params = params.check().map_err(value_error)?;
            Box::new(InstructedRMax::new(params, options, -worst / (1.0 - g)).map_err(value_error)?)
        }
        other => return Err(value_error(format!("learner {other:?}: instruction takes q-learning or rmax learners"))),
    };
    let mut config = InstructionConfig::new(max_steps);
    config.horizon = horizon;
    config.check_every = check_every;
    config.interaction_budget = interaction_budget;
    config.is_collision = domain.collision.clone();
    if instructor.as_ref().is_some_and(|i| i.motivational) {
        config.reward_source = RewardSource::Instructor;
    }
    config.check().map_err(value_error)?;
    if let Some(i) = &instructor {
        i.domain.check_same(&domain, "instructor")?;
    }
    let mut guard = instructor.as_ref().map(|i| try_lock(&i.instructor, "instructor")).transpose()?;
    let interrupts = Interrupts::new();
    let mut instructor_box: Option<&mut Box<dyn SimulatedInstructor + Send>> = guard.as_deref_mut();
    let outcome = py.detach(|| {
        let evaluator = Evaluator::new(domain.mdp.clone(), discount, EvaluationSet::StartStates, epsilon)?;
        let mut none = NoInstructor;
        let instructor: &mut dyn Instructor = match &mut instructor_box {
            Some(g) => g.as_mut(),
            None => &mut none,
        };
        let mut rng = rng_from_seed(seed);
        let mut keep_going = || interrupts.keep_going();
        instruction::run_until(
            domain.env(),
            learner.as_mut(),
            instructor,
            &evaluator,
            &config,
            &mut rng,
            &mut keep_going,
        )
    });
    let outcome = interrupts.finish(outcome)?;
    let d = PyDict::new(py);
    put(&d, "steps_to_optimal", outcome.steps_to_optimal)?;
    put(&d, "collisions_to_optimal", outcome.collisions_to_optimal)?;
    let to = outcome.interactions_to_optimal;
    put(&d, "interactions_to_optimal", to.map(|c| c.total()))?;
    put(&d, "rewards_to_optimal", to.map(|c| c.rewards))?;
    put(&d, "actions_to_optimal", to.map(|c| c.actions))?;
    put(&d, "clusters_to_optimal", to.map(|c| c.clusters))?;
    put(&d, "interactions", outcome.interactions.total())?;
    put(&d, "collisions", outcome.collisions)?;
    put(&d, "steps", outcome.steps)?;
    put(&d, "final_fraction_optimal", outcome.final_fraction_optimal)?;
    put(&d, "final_value_lost", outcome.records.last().map_or(f64::NAN, |r| -r.mean_regret))?;
    let records = PyList::empty(py);
    for r in &outcome.records {
        records.append(PyTuple::new(
            py,
            [r.step as f64, r.collisions as f64, r.interactions as f64, r.fraction_optimal, -r.mean_regret],
        )?)?;
    }
    d.set_item("records", records)?;
    d.set_item("record_fields", ("step", "collisions", "interactions", "fraction_optimal", "value_lost"))?;
    Ok(d)
}

/// Registers the functions and classes.
pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(solve, m)?)?;
    m.add_function(wrap_pyfunction!(run_apprenticeship, m)?)?;
    m.add_function(wrap_pyfunction!(run_instruction, m)?)?;
    m.add_class::<PySimulatedTeacher>()?;
    m.add_class::<PyInstructor>()?;
    Ok(())
}
