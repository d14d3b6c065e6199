//! A studio session as helplab runs it: its configuration (what a study file's condition says),
//! the pure state machine of `help_teach::session` built from it with the real domains and
//! learners, the wire format of the browser's messages, and the JSON views sent back.
//!
//! [`LiveSession::build`] is the one place a configuration becomes a session, so a live session,
//! one resumed after a crash and one replayed by `helplab sessions replay` are built the same way
//! and, fed the same stored events ([`WireEvent`], normalised JSON), end in the same state
//! ([`LiveSession::fingerprint`]). Every message is checked here for size, shape and kind before
//! the state machine checks phase and range.

use super::questionnaire::AnswerValue;
use crate::config::AgentConfig;
use crate::{domains, learners};
use help_lfd::task::{LearnParams, ReproduceParams, TaskModel};
use help_lfd::{Demonstration, Demonstrations};
use help_mdp::{Discount, EvaluationSet, Evaluator, Intervention};
use help_teach::session::{
    AllowedKinds, ApprenticeshipConfig, ApprenticeshipEvent, ApprenticeshipSession, DemoObject, DemonstrationConfig,
    DemonstrationEvent, DemonstrationLearner, DemonstrationSession, InstructionEvent, InstructionSession,
    InstructionSessionConfig, RecordedDemonstration, Reproducer, SessionError,
};
use serde::{Deserialize, Serialize};
use serde_json::{json, Value};
use std::sync::Arc;

/// The largest message the studio takes from a browser, in bytes.
pub const MAX_MESSAGE_BYTES: usize = 4096;

/// The apprenticeship learners a condition may name in short (`learner = "..."`), each with
/// default parameters; `agent = { type = ..., ... }` names any learner with any parameters.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ApprenticeLearner {
    /// The MBP-Agent on pessimistic DOORmax (Algorithm 2), the thesis's apprentice (default reward -1).
    MbpDoormax,
    /// DOORmax (optimistic, rmax 20; it also learns from traces).
    Doormax,
    /// Tabular R-Max (m = 1, rmax 20).
    Rmax,
    /// Q-learning (alpha 0.5, epsilon 0.1).
    QLearning,
}

impl ApprenticeLearner {
    /// The learner and parameters this short name stands for.
    pub fn agent(self) -> AgentConfig {
        match self {
            Self::MbpDoormax => AgentConfig::MbpDoormax { default_reward: -1.0 },
            Self::Doormax => AgentConfig::Doormax { rmax: 20.0, k: 3 },
            Self::Rmax => AgentConfig::Rmax { m: 1, rmax: 20.0 },
            Self::QLearning => {
                AgentConfig::QLearning { alpha: 0.5, epsilon: 0.1, q_init: 0.0, alpha_power: 0.0, epsilon_decay: 1.0 }
            }
        }
    }
}

/// The instruction learners a condition may name in short, as [`ApprenticeLearner`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum InstructionLearner {
    /// Q-learning (alpha 0.5, epsilon 0.05, q_init 0).
    QLearning,
    /// R-Max (m = 1, rmax 1).
    Rmax,
}

impl InstructionLearner {
    /// The learner and parameters this short name stands for.
    pub fn agent(self) -> AgentConfig {
        match self {
            Self::QLearning => {
                AgentConfig::QLearning { alpha: 0.5, epsilon: 0.05, q_init: 0.0, alpha_power: 0.0, epsilon_decay: 1.0 }
            }
            Self::Rmax => AgentConfig::Rmax { m: 1, rmax: 1.0 },
        }
    }
}

/// The learner a condition names: exactly one of the short name and the full table.
fn resolve_agent(short: Option<AgentConfig>, agent: &Option<AgentConfig>) -> anyhow::Result<AgentConfig> {
    match (short, agent) {
        (Some(_), Some(_)) => {
            Err(crate::bad_input::bad_input("give either learner = \"...\" or agent = { type = ... }, not both"))
        }
        (Some(a), None) => Ok(a),
        (None, Some(a)) => Ok(a.clone()),
        (None, None) => Err(crate::bad_input::bad_input(
            "name the learner: learner = \"...\" or agent = { type = ..., ... } as in experiment files",
        )),
    }
}

/// The instructor types of chapter 4: which inputs a session takes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum InstructorType {
    /// Rewards (the person is the reward function).
    Motivational,
    /// Actions.
    Directive,
    /// Cluster labels.
    Associative,
    /// All three.
    Mixed,
}

fn d_true() -> bool {
    true
}
fn d_gamma() -> f64 {
    0.95
}
fn d_epsilon() -> f64 {
    0.01
}
fn d_horizon() -> usize {
    50
}
fn d_agent_steps() -> usize {
    5_000
}
fn d_episodes() -> usize {
    200
}
fn d_traces() -> Option<usize> {
    Some(20)
}
fn d_trace_steps() -> usize {
    100
}
fn d_n_cars() -> usize {
    2
}
fn d_max_steps() -> usize {
    3_000
}
fn d_hw_horizon() -> usize {
    100
}
fn d_check() -> usize {
    50
}
fn d_interactions() -> Option<usize> {
    Some(200)
}
fn d_min_demos() -> usize {
    2
}
fn d_max_demos() -> usize {
    20
}

/// A session's configuration: a study file's condition, stored with the session as JSON.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "study", rename_all = "kebab-case", deny_unknown_fields)]
pub enum SessionConfig {
    /// Taxi, Algorithm 1 with the person as the teacher.
    Apprenticeship {
        /// The learning agent, in short.
        #[serde(default)]
        learner: Option<ApprenticeLearner>,
        /// The learning agent, as in experiment files (instead of `learner`).
        #[serde(default)]
        agent: Option<AgentConfig>,
        /// The discount.
        #[serde(default = "d_gamma")]
        gamma: f64,
        /// How much worse than optimal (in value, at any start state) still counts as optimal.
        #[serde(default = "d_epsilon")]
        epsilon: f64,
        /// H.
        #[serde(default = "d_horizon")]
        horizon: usize,
        /// The agent's step budget.
        #[serde(default = "d_agent_steps")]
        max_agent_steps: usize,
        /// The most episodes.
        #[serde(default = "d_episodes")]
        max_episodes: usize,
        /// The most traces (the interaction budget).
        #[serde(default = "d_traces")]
        trace_budget: Option<usize>,
        /// The longest trace.
        #[serde(default = "d_trace_steps")]
        max_trace_steps: usize,
        /// End once the agent's policy is optimal.
        #[serde(default = "d_true")]
        stop_when_optimal: bool,
        /// Who takes the initiative: `teacher` (the person reviews every episode, the thesis's
        /// protocol), `agent` (the agent asks for a trace before an episode it is unsure of) or
        /// `teacher-chooses-start` (it asks, suggests a start, and the person may pick any).
        #[serde(default)]
        initiative: crate::config::Initiative,
        /// A practice phase first: its inputs are logged, not counted (the page's "Start the
        /// study" ends it and the session starts afresh).
        #[serde(default)]
        practice: bool,
    },
    /// The highway, with the world paused for the person's inputs.
    Instruction {
        /// The learner, in short.
        #[serde(default)]
        learner: Option<InstructionLearner>,
        /// The learner, as in experiment files (instead of `learner`).
        #[serde(default)]
        agent: Option<AgentConfig>,
        /// The discount.
        #[serde(default = "d_gamma")]
        gamma: f64,
        /// How much worse than optimal (in value, at any start state) still counts as optimal.
        #[serde(default = "d_epsilon")]
        epsilon: f64,
        /// Which inputs are taken.
        instructor: InstructorType,
        /// Oncoming cars (1 to 4).
        #[serde(default = "d_n_cars")]
        n_cars: usize,
        /// The learner's step budget.
        #[serde(default = "d_max_steps")]
        max_steps: usize,
        /// Steps per episode.
        #[serde(default = "d_hw_horizon")]
        horizon: usize,
        /// Steps between two judgements of the greedy policy.
        #[serde(default = "d_check")]
        check_every: usize,
        /// The most inputs.
        #[serde(default = "d_interactions")]
        interaction_budget: Option<usize>,
        /// Who pauses the world: the person (default) or, with `"agent"`, the learner, which asks
        /// a motivational instructor for a reward, a directive one for an action.
        #[serde(default, skip_serializing_if = "crate::config::Initiative::is_default")]
        initiative: crate::config::Initiative,
        /// A practice phase first: its inputs are logged, not counted (the page's "Start the
        /// study" ends it and the session starts afresh).
        #[serde(default)]
        practice: bool,
    },
    /// The mouse task: File and Bin on a canvas.
    Demonstration {
        /// Demonstrations needed before learning.
        #[serde(default = "d_min_demos")]
        min_demos: usize,
        /// The most demonstrations (the interaction budget).
        #[serde(default = "d_max_demos")]
        max_demos: usize,
        /// A practice phase first: its inputs are logged, not counted (the page's "Start the
        /// study" ends it and the session starts afresh).
        #[serde(default)]
        practice: bool,
        /// The task model learned from the person's demonstrations. A study file may leave it
        /// out: the server then writes the current one (`studio`) into every session it opens
        /// ([`SessionConfig::pinned`]), so a stored session replays with the learner it ran
        /// with; a stored session without it ran before the choice existed, with `thesis`.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        model: Option<DemonstrationModel>,
    },
}

/// The task model of a demonstration session.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum DemonstrationModel {
    /// help-lfd's defaults (the thesis's model) with frames at the File and the Bin: the
    /// studio's learner until 2026-12-25, which sessions stored without a model replay with.
    Thesis,
    /// Frames at the File, the Bin and the cursor's start, key points and the fusion's
    /// isotropic prior: what hand-made drags need (see the studio's `LfdLearner`).
    Studio,
}

impl SessionConfig {
    /// The configuration a new session is stored with: every choice a later version could
    /// make otherwise is written out (the demonstration model).
    pub fn pinned(mut self) -> Self {
        if let Self::Demonstration { model: model @ None, .. } = &mut self {
            *model = Some(DemonstrationModel::Studio);
        }
        self
    }

    /// The case study's name.
    pub fn kind(&self) -> &'static str {
        match self {
            Self::Apprenticeship { .. } => "apprenticeship",
            Self::Instruction { .. } => "instruction",
            Self::Demonstration { .. } => "demonstration",
        }
    }

    /// Whether sessions of this condition begin with a practice phase.
    pub fn practice(&self) -> bool {
        match self {
            Self::Apprenticeship { practice, .. }
            | Self::Instruction { practice, .. }
            | Self::Demonstration { practice, .. } => *practice,
        }
    }
}

/// The most of the agent's own episodes a view carries (the last ones played).
const MAX_PLAYED_SHOWN: usize = 50;

/// The practice phase's seed, so that the practice is not a rehearsal of the counted session.
fn practice_seed(seed: u64) -> u64 {
    (seed ^ 0x5052_4143_5449_4345) >> 1
}

/// Every message a browser may send (JSON with a `type`), as stored in the event log.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "type", rename_all = "snake_case", deny_unknown_fields)]
pub enum WireEvent {
    /// Apprenticeship: no trace for this episode (or, answering the agent's question, none for
    /// this start); instruction: decline the agent's question.
    Decline {
        /// Apprenticeship: the episode number the page shows (refused if the session has moved
        /// on, e.g. in another tab of the same session).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        episode: Option<usize>,
        /// Instruction: the step the page shows (as `at` of a reward).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        at: Option<usize>,
    },
    /// Apprenticeship: begin a trace, from the episode's (or the question's) start; answering a
    /// question of a `teacher-chooses-start` condition, from `start` if given.
    StartTrace {
        /// The state the trace starts in (a start state of the task), where the person may choose.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        start: Option<usize>,
        /// The episode number the page shows (refused if the session has moved on).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        episode: Option<usize>,
    },
    /// Apprenticeship: one action of the trace.
    Move {
        /// 0 south, 1 north, 2 east, 3 west, 4 pickup, 5 dropoff.
        action: usize,
        /// The episode number the page shows (refused if the session has moved on).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        episode: Option<usize>,
    },
    /// Apprenticeship: hand over the trace.
    FinishTrace {
        /// The episode number the page shows (refused if the session has moved on).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        episode: Option<usize>,
    },
    /// Apprenticeship: throw the trace away.
    AbandonTrace {
        /// The episode number the page shows (refused if the session has moved on).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        episode: Option<usize>,
    },
    /// Instruction: run this many steps.
    Advance {
        /// 1 to 50.
        steps: usize,
        /// The step the page shows (as `at` of a reward).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        at: Option<usize>,
    },
    /// Instruction: a reward for the previous step.
    Reward {
        /// In [-10, 10].
        value: f64,
        /// The step the page shows (the session's steps so far): refused if the session is at
        /// another (another page of the session moved it on), so that no input is applied to a
        /// state the person did not see.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        at: Option<usize>,
    },
    /// Instruction: the action to take now.
    Action {
        /// 0 left, 1 stay, 2 right.
        action: usize,
        /// The step the page shows (as `at` of a reward).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        at: Option<usize>,
    },
    /// Instruction: the cluster this state joins.
    Cluster {
        /// 0 to 9.
        cluster: usize,
        /// The step the page shows (as `at` of a reward).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        at: Option<usize>,
    },
    /// Demonstration: the cursor's position at the next sample time.
    Sample {
        /// x on the canvas.
        x: f64,
        /// y on the canvas.
        y: f64,
    },
    /// Demonstration: the demonstration is complete.
    EndDemo,
    /// Demonstration: throw the current demonstration away.
    DiscardDemo {
        /// What the page shows: the demonstrations recorded for `discard_demo` and `learn`, the
        /// reproductions run for the others (refused if the session is at another, e.g. moved
        /// on in another tab of the same session).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        at: Option<usize>,
    },
    /// Demonstration: the demonstration in progress was cut off (a reload, a lost connection, a
    /// restart) and is thrown away. Recorded by the server when a page connects, never sent.
    Interrupted,
    /// Demonstration: learn and reproduce.
    Learn {
        /// What the page shows (as `at` of `discard_demo`).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        at: Option<usize>,
    },
    /// Demonstration: move an object while the reproduction runs.
    MoveObject {
        /// `file` or `bin`.
        object: WireObject,
        /// x on the canvas.
        x: f64,
        /// y on the canvas.
        y: f64,
        /// The reproduction step it is moved at.
        step: usize,
        /// What the page shows (as `at` of `discard_demo`).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        at: Option<usize>,
    },
    /// Demonstration: another reproduction.
    Reproduce {
        /// What the page shows (as `at` of `discard_demo`).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        at: Option<usize>,
    },
    /// Demonstration: back to demonstrating.
    Demonstrate {
        /// What the page shows (as `at` of `discard_demo`).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        at: Option<usize>,
    },
    /// Any study: end the session.
    End,
    /// Any study with a practice phase: the practice is over, the counted session starts.
    StartStudy,
    /// Any study, after the end: an answer to an item of one of the study's questionnaires
    /// (checked against the study file before it is stored).
    Answer {
        /// The questionnaire's name.
        questionnaire: String,
        /// The item's id.
        item: String,
        /// The answer.
        value: AnswerValue,
        /// A change of an answer already stored (refused without it, so that a page reloaded
        /// with an old form never overwrites an answer unasked; refused with it where there is
        /// nothing to change).
        #[serde(default, skip_serializing_if = "std::ops::Not::not")]
        revise: bool,
    },
}

/// The objects of the mouse task on the wire.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum WireObject {
    /// The File.
    File,
    /// The Bin.
    Bin,
}

/// Parses and checks one browser message: size, JSON shape, known type. The session then checks
/// phase and range.
pub fn parse_message(text: &str) -> Result<WireEvent, String> {
    if text.len() > MAX_MESSAGE_BYTES {
        return Err(format!("message of {} bytes is too long: at most {MAX_MESSAGE_BYTES}", text.len()));
    }
    let event: WireEvent = serde_json::from_str(text).map_err(|e| format!("bad message: {e}"))?;
    if event == WireEvent::Interrupted {
        return Err("bad message: interrupted is recorded by the server, not sent".into());
    }
    // serde's deny_unknown_fields does not reach the variants without fields: check them here.
    if matches!(event, WireEvent::EndDemo | WireEvent::End | WireEvent::StartStudy) {
        let object: serde_json::Map<String, serde_json::Value> =
            serde_json::from_str(text).map_err(|e| format!("bad message: {e}"))?;
        if let Some(extra) = object.keys().find(|k| *k != "type") {
            let kind = object.get("type").and_then(|t| t.as_str()).unwrap_or("this");
            return Err(format!("bad message: unknown field `{extra}`: a {kind} message has no fields"));
        }
    }
    Ok(event)
}

/// The state machine of one case study (boxed: the sessions differ much in size).
pub enum Machine {
    /// Taxi.
    Apprenticeship(Box<ApprenticeshipSession>),
    /// Highway.
    Instruction(Box<InstructionSession>),
    /// Mouse task.
    Demonstration(Box<DemonstrationSession>),
}

/// A session being run: its configuration, its machine and how many events it has applied.
pub struct LiveSession {
    /// The configuration it was built from.
    pub config: SessionConfig,
    /// The state machine.
    pub machine: Machine,
    /// Events applied (accepted or refused): the next event's sequence number.
    pub n_events: usize,
    /// Events refused.
    pub n_refused: usize,
    /// Questionnaire answers given after the end: (questionnaire, item, value), in order, a
    /// revision after the answer it changes (the last one of an item is its answer).
    pub answers: Vec<(String, String, AnswerValue)>,
    /// How many of [`Self::answers`] are revisions.
    pub revisions: usize,
    /// Whether the session is in its practice phase (its machine then is the practice's).
    pub practicing: bool,
    seed: u64,
    /// Events of the practice phase (logged, not counted), with the one that ended it.
    pub practice_events: usize,
}

impl std::fmt::Debug for LiveSession {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("LiveSession").field("config", &self.config).field("n_events", &self.n_events).finish()
    }
}

/// help-lfd's task model as the demonstration session's learner. With
/// [`DemonstrationModel::Studio`] its frames are the File, the Bin and the cursor's start: each
/// layout draws all three at random, so the start is as much a reference as the objects (without
/// its frame the path first heads for where the starts were on average relative to the objects,
/// up to a few hundred pixels off the canvas). [`DemonstrationModel::Thesis`] has the File and
/// the Bin only.
struct LfdLearner(DemonstrationModel);

struct LfdReproducer {
    model: TaskModel,
    params: ReproduceParams,
    with_start: bool,
}

/// The positions the studio's task model reads, in its frames' order: the File, the Bin, and the
/// start when it is a frame.
fn frame_positions(objects: [[f64; 2]; 2], start: [f64; 2], with_start: bool) -> Vec<f64> {
    let mut p = vec![objects[0][0], objects[0][1], objects[1][0], objects[1][1]];
    if with_start {
        p.extend(start);
    }
    p
}

impl DemonstrationLearner for LfdLearner {
    fn learn(&self, demos: &[RecordedDemonstration], seed: u64) -> Result<Box<dyn Reproducer>, String> {
        let studio = self.0 == DemonstrationModel::Studio;
        let mut list = Vec::with_capacity(demos.len());
        for (i, d) in demos.iter().enumerate() {
            let n = d.samples.len();
            let objects = frame_positions(d.layout.objects, d.layout.start, studio);
            list.push(Demonstration {
                id: format!("demo{}", i + 1),
                times: (0..n).map(|k| k as f64 * d.sample_dt).collect(),
                positions: d.samples.iter().flatten().copied().collect(),
                objects: (0..n).flat_map(|_| objects.iter().copied()).collect(),
            });
        }
        let mut names = vec!["file".into(), "bin".into()];
        if studio {
            names.push("start".into());
        }
        let demos = Demonstrations::new(2, names, list).map_err(|e| e.to_string())?;
        // Demonstrations drawn by hand (three drags are typical), not the thesis's simulated
        // person: the fusion's isotropic prior keeps the product of the frames from running
        // off to where two nearly parallel, spuriously thin ellipses cross (a drag is a
        // straight line in each frame, and two of three often lie on one line through an
        // object), and key points meet the File and the Bin every demonstration met, where
        // K = 3 mixtures of dwell-free drags often fit the drags one by one and none holds
        // the grasp (help-lfd `LearnParams::isotropic_prior`, `LearnParams::key_points`).
        let params = match self.0 {
            DemonstrationModel::Studio => {
                LearnParams { seed, key_points: true, isotropic_prior: true, ..LearnParams::default() }
            }
            DemonstrationModel::Thesis => LearnParams { seed, ..LearnParams::default() },
        };
        let params = params.check().map_err(|e| e.to_string())?;
        let model = TaskModel::learn(&demos, &params).map_err(|e| e.to_string())?;
        let params = ReproduceParams::for_model(&model);
        Ok(Box::new(LfdReproducer { model, params, with_start: studio }))
    }
}

impl Reproducer for LfdReproducer {
    fn reproduce(
        &self,
        start: [f64; 2],
        objects: &mut dyn FnMut(usize) -> [[f64; 2]; 2],
    ) -> Result<Vec<[f64; 2]>, String> {
        let mut failure = None;
        let with_start = self.with_start;
        let fallback = self
            .model
            .object_positions_flat(&frame_positions(objects(0), start, with_start))
            .map_err(|e| e.to_string())?;
        let rep = self
            .model
            .reproduce_with(&self.params, &start, &mut |k| match self.model.object_positions_flat(&frame_positions(
                objects(k),
                start,
                with_start,
            )) {
                Ok(p) => p,
                Err(e) => {
                    failure = Some(e.to_string());
                    fallback.clone()
                }
            })
            .map_err(|e| e.to_string())?;
        if let Some(e) = failure {
            return Err(e);
        }
        Ok(rep.positions.iter().map(|p| [p[0], p[1]]).collect())
    }
}

fn learner_error(e: impl std::fmt::Display) -> anyhow::Error {
    anyhow::anyhow!("cannot build the session's learner: {e}")
}

fn session_error(e: SessionError) -> anyhow::Error {
    crate::bad_input::bad_input(format!("bad session configuration: {e}"))
}

impl LiveSession {
    /// Builds the session a configuration and seed describe (before any event); with a
    /// practice phase, the machine is first the practice's, on a seed of its own.
    pub fn build(config: &SessionConfig, seed: u64) -> anyhow::Result<Self> {
        let practicing = config.practice();
        let machine = Self::machine(config, if practicing { practice_seed(seed) } else { seed })?;
        Ok(Self {
            config: config.clone(),
            machine,
            n_events: 0,
            n_refused: 0,
            answers: Vec::new(),
            revisions: 0,
            practicing,
            practice_events: 0,
            seed,
        })
    }

    fn machine(config: &SessionConfig, seed: u64) -> anyhow::Result<Machine> {
        let machine = match *config {
            SessionConfig::Apprenticeship {
                learner,
                ref agent,
                gamma,
                epsilon,
                horizon,
                max_agent_steps,
                max_episodes,
                trace_budget,
                max_trace_steps,
                stop_when_optimal,
                initiative,
                practice: _,
            } => {
                let agent = resolve_agent(learner.map(ApprenticeLearner::agent), agent)?;
                let domain = domains::build("taxi", &toml::Table::new())?;
                let evaluator = Arc::new(Evaluator::new(
                    domain.mdp.clone(),
                    Discount::new(gamma)?,
                    EvaluationSet::StartStates,
                    epsilon,
                )?);
                let agent = learners::apprentice(&agent, &domain, gamma).map_err(learner_error)?;
                let config = ApprenticeshipConfig {
                    horizon,
                    max_agent_steps,
                    max_episodes,
                    trace_budget,
                    max_trace_steps,
                    stop_when_optimal,
                    initiative: match initiative {
                        crate::config::Initiative::Teacher => help_mdp::apprenticeship::Initiative::Teacher,
                        crate::config::Initiative::Agent => help_mdp::apprenticeship::Initiative::Agent,
                        crate::config::Initiative::TeacherChoosesStart => {
                            help_mdp::apprenticeship::Initiative::AgentTeacherChoosesStart
                        }
                    },
                };
                Machine::Apprenticeship(Box::new(
                    ApprenticeshipSession::new(domain.env.clone(), agent, evaluator, config, seed)
                        .map_err(session_error)?,
                ))
            }
            SessionConfig::Instruction {
                learner,
                ref agent,
                gamma,
                epsilon,
                instructor,
                n_cars,
                max_steps,
                horizon,
                check_every,
                interaction_budget,
                initiative,
                practice: _,
            } => {
                let agent = resolve_agent(learner.map(InstructionLearner::agent), agent)?;
                let mut params = toml::Table::new();
                params.insert("n_cars".into(), toml::Value::Integer(n_cars as i64));
                let domain = domains::build("highway", &params)?;
                let evaluator = Arc::new(Evaluator::new(
                    domain.mdp.clone(),
                    Discount::new(gamma)?,
                    EvaluationSet::StartStates,
                    epsilon,
                )?);
                let learner = learners::instructed(&agent, &domain, gamma, true).map_err(learner_error)?;
                let allowed = match instructor {
                    InstructorType::Motivational => AllowedKinds { reward: true, action: false, cluster: false },
                    InstructorType::Directive => AllowedKinds { reward: false, action: true, cluster: false },
                    InstructorType::Associative => AllowedKinds { reward: false, action: false, cluster: true },
                    InstructorType::Mixed => AllowedKinds { reward: true, action: true, cluster: true },
                };
                let mut session_config = InstructionSessionConfig::new(max_steps, allowed);
                session_config.horizon = horizon;
                session_config.check_every = check_every;
                session_config.interaction_budget = interaction_budget;
                session_config.is_collision = domain.collision.clone();
                if initiative == crate::config::Initiative::TeacherChoosesStart {
                    anyhow::bail!(
                        "initiative = \"teacher-chooses-start\" is for apprenticeship; an instruction condition takes \"instructor\" or \"agent\""
                    );
                }
                if initiative == crate::config::Initiative::Agent {
                    let kind = match instructor {
                        InstructorType::Motivational => help_mdp::InterventionKind::Reward,
                        InstructorType::Directive => help_mdp::InterventionKind::Action,
                        _ => anyhow::bail!(
                            "initiative = \"agent\" needs instructor = \"motivational\" or \"directive\": the agent asks for a reward or an action"
                        ),
                    };
                    session_config.initiative = help_mdp::Initiative::Agent(kind);
                }
                Machine::Instruction(Box::new(
                    InstructionSession::new(domain.env.clone(), learner, evaluator, session_config, seed)
                        .map_err(session_error)?,
                ))
            }
            SessionConfig::Demonstration { min_demos, max_demos, practice: _, model } => {
                let config = DemonstrationConfig { min_demos, max_demos, ..DemonstrationConfig::default() };
                // A stored session without a model ran with the thesis's (see `DemonstrationModel`).
                let learner = LfdLearner(model.unwrap_or(DemonstrationModel::Thesis));
                Machine::Demonstration(Box::new(
                    DemonstrationSession::new(Box::new(learner), config, seed).map_err(session_error)?,
                ))
            }
        };
        Ok(machine)
    }

    /// Applies one (already stored) event; a refused one counts and changes nothing else.
    pub fn apply(&mut self, event: &WireEvent) -> Result<(), String> {
        self.n_events += 1;
        let result = self.apply_inner(event);
        if result.is_err() {
            self.n_refused += 1;
        }
        result
    }

    fn apply_inner(&mut self, event: &WireEvent) -> Result<(), String> {
        use WireEvent as W;
        if *event == W::StartStudy {
            if !self.practicing {
                return Err("start_study: there is no practice phase to end".into());
            }
            self.machine = Self::machine(&self.config, self.seed).map_err(|e| e.to_string())?;
            self.practicing = false;
            self.practice_events = self.n_events;
            return Ok(());
        }
        if self.practicing && *event == W::End {
            return Err("end: this is the practice; start the study first".into());
        }
        if let W::Answer { questionnaire, item, value, revise } = event {
            if !self.ended() {
                return Err("answer: the questionnaires come once the session has ended".into());
            }
            match (self.stored_answer(questionnaire, item), revise) {
                (Some(old), false) => {
                    return Err(format!(
                        "answer: {questionnaire}/{item} is already answered ({}); a change is sent as a revision (\"revise\": true)",
                        old.shown()
                    ))
                }
                (None, true) => {
                    return Err(format!("answer: {questionnaire}/{item} has no answer to revise: send it as an answer"))
                }
                (Some(_), true) => self.revisions += 1,
                (None, false) => {}
            }
            self.answers.push((questionnaire.clone(), item.clone(), value.clone()));
            return Ok(());
        }
        let not_here = || Err(format!("{} is not an input of this session's study", wire_name(event)));
        match &mut self.machine {
            Machine::Apprenticeship(s) => {
                // A decision about the episode the page shows: refused if the session is at
                // another one (another page of the session moved on), so that no one declines,
                // or traces after, an episode they have not seen.
                if let W::Decline { episode: Some(shown), .. }
                | W::StartTrace { episode: Some(shown), .. }
                | W::Move { episode: Some(shown), .. }
                | W::FinishTrace { episode: Some(shown) }
                | W::AbandonTrace { episode: Some(shown) } = *event
                {
                    let now = s.counters().episodes;
                    if shown != now {
                        return Err(format!(
                            "{}: this page showed episode {shown}, but the session is at episode {now} (another page of this session moved on): here it is",
                            wire_name(event)
                        ));
                    }
                }
                let e = match *event {
                    W::Decline { .. } => ApprenticeshipEvent::Decline,
                    W::StartTrace { start: None, .. } => ApprenticeshipEvent::StartTrace,
                    W::StartTrace { start: Some(start), .. } => ApprenticeshipEvent::StartTraceFrom(start),
                    W::Move { action, .. } => ApprenticeshipEvent::Move(action),
                    W::FinishTrace { .. } => ApprenticeshipEvent::FinishTrace,
                    W::AbandonTrace { .. } => ApprenticeshipEvent::AbandonTrace,
                    W::End => ApprenticeshipEvent::End,
                    _ => return not_here(),
                };
                s.apply(&e).map_err(|e| e.to_string())
            }
            Machine::Instruction(s) => {
                // An input names the step the page shows: refused if the session is at another
                // (another page of this session moved on), so none lands on a state not seen.
                if let W::Advance { at: Some(shown), .. }
                | W::Reward { at: Some(shown), .. }
                | W::Action { at: Some(shown), .. }
                | W::Cluster { at: Some(shown), .. }
                | W::Decline { at: Some(shown), .. } = *event
                {
                    let now = s.counters().steps;
                    if shown != now {
                        return Err(format!(
                            "{}: this page showed step {shown}, but the session is at step {now} (another page of this session moved on): here it is",
                            wire_name(event)
                        ));
                    }
                }
                let e = match *event {
                    W::Advance { steps, .. } => InstructionEvent::Advance(steps),
                    W::Reward { value, .. } => InstructionEvent::Give(Intervention::Reward(value)),
                    W::Action { action, .. } => InstructionEvent::Give(Intervention::Action(action)),
                    W::Cluster { cluster, .. } => InstructionEvent::Give(Intervention::Cluster(cluster)),
                    W::Decline { episode: None, .. } => InstructionEvent::Decline,
                    W::End => InstructionEvent::End,
                    _ => return not_here(),
                };
                s.apply(&e).map_err(|e| e.to_string())
            }
            Machine::Demonstration(s) => {
                // An input names what the page shows (the demonstrations recorded, or the
                // reproductions run): refused if the session is elsewhere (another tab moved on).
                let c = s.counters();
                let named = match *event {
                    W::DiscardDemo { at: Some(at) } | W::Learn { at: Some(at) } => {
                        Some((at, c.demos.used, "demonstrations recorded"))
                    }
                    W::MoveObject { at: Some(at), .. }
                    | W::Reproduce { at: Some(at) }
                    | W::Demonstrate { at: Some(at) } => Some((at, c.reproductions, "reproductions run")),
                    _ => None,
                };
                if let Some((shown, now, what)) = named.filter(|(shown, now, _)| shown != now) {
                    return Err(format!(
                        "{}: this page showed {shown} {what}, but the session is at {now} (another page of this session moved on): here it is",
                        wire_name(event)
                    ));
                }
                let e = match *event {
                    W::Sample { x, y } => DemonstrationEvent::Sample { x, y },
                    W::EndDemo => DemonstrationEvent::EndDemo,
                    W::DiscardDemo { .. } => DemonstrationEvent::DiscardDemo,
                    W::Interrupted => DemonstrationEvent::Interrupted,
                    W::Learn { .. } => DemonstrationEvent::Learn,
                    W::MoveObject { object, x, y, step, .. } => DemonstrationEvent::MoveObject {
                        object: match object {
                            WireObject::File => DemoObject::File,
                            WireObject::Bin => DemoObject::Bin,
                        },
                        x,
                        y,
                        step,
                    },
                    W::Reproduce { .. } => DemonstrationEvent::Reproduce,
                    W::Demonstrate { .. } => DemonstrationEvent::Demonstrate,
                    W::End => DemonstrationEvent::End,
                    _ => return not_here(),
                };
                s.apply(&e).map_err(|e| e.to_string())
            }
        }
    }

    /// Samples of a demonstration in progress (0 if none, or not a demonstration session): what
    /// a new connection interrupts.
    pub fn in_progress(&self) -> usize {
        match &self.machine {
            Machine::Demonstration(s) => s.current().len(),
            _ => 0,
        }
    }

    /// The answer stored for an item (its last revision), if any.
    pub fn stored_answer(&self, questionnaire: &str, item: &str) -> Option<&AnswerValue> {
        self.answers.iter().rev().find(|(q, i, _)| q == questionnaire && i == item).map(|(_, _, v)| v)
    }

    /// Each answered item's stored answer, keyed `questionnaire/item`.
    pub fn stored_answers(&self) -> serde_json::Map<String, Value> {
        let mut out = serde_json::Map::new();
        for (q, i, v) in &self.answers {
            out.insert(format!("{q}/{i}"), json!(v));
        }
        out
    }

    /// Whether the session has ended.
    pub fn ended(&self) -> bool {
        !self.practicing && self.machine_ended()
    }

    /// Whether the machine (the practice's, while practising) has ended.
    fn machine_ended(&self) -> bool {
        match &self.machine {
            Machine::Apprenticeship(s) => s.phase() == help_teach::session::ApprenticeshipPhase::Ended,
            Machine::Instruction(s) => s.phase() == help_teach::session::InstructionPhase::Ended,
            Machine::Demonstration(s) => s.phase() == help_teach::session::DemonstrationPhase::Ended,
        }
    }

    /// Everything observable about the state, as text (f64s printed exactly): two sessions with
    /// the same fingerprint are in the same state.
    pub fn fingerprint(&self) -> String {
        let state = match &self.machine {
            Machine::Apprenticeship(s) => format!("{:?}", s.snapshot()),
            Machine::Instruction(s) => format!("{:?}", s.snapshot()),
            Machine::Demonstration(s) => format!("{:?}", s.snapshot()),
        };
        format!(
            "events={} refused={} practicing={} practice_events={} answers={:?} revisions={} {state}",
            self.n_events, self.n_refused, self.practicing, self.practice_events, self.answers, self.revisions
        )
    }

    /// The session's metrics: counters, interactions used and left, the result so far.
    pub fn metrics(&self) -> Value {
        let base = json!({"study": self.config.kind(), "events": self.n_events, "refused": self.n_refused, "ended": self.ended(), "answers": self.answers.len() - self.revisions, "revisions": self.revisions,
            "practice": self.practicing, "practice_events": self.practice_events});
        let mut m = match &self.machine {
            Machine::Apprenticeship(s) => {
                let c = s.counters();
                let last = s.curve().last().map_or(0.0, |p| p.fraction_optimal);
                json!({
                    "phase": s.phase().name(), "episodes": c.episodes, "agent_steps": c.agent_steps,
                    "teacher_steps": c.teacher_steps, "traces": c.traces.used, "traces_left": c.traces.left(),
                    "valid_traces": c.valid_traces, "declined": c.declined, "abandoned": c.abandoned,
                    "questions": c.questions,
                    "interactions": c.traces.used, "interactions_left": c.traces.left(),
                    "steps_to_optimal": c.steps_to_optimal, "traces_to_optimal": c.traces_to_optimal,
                    "fraction_optimal": last,
                })
            }
            Machine::Instruction(s) => {
                let c = s.counters();
                let last = s.curve().last().map_or(0.0, |p| p.fraction_optimal);
                json!({
                    "phase": s.phase().name(), "steps": c.steps, "episodes": c.episodes, "collisions": c.collisions,
                    "interactions": c.interactions.used, "interactions_left": c.interactions.left(),
                    "rewards": c.rewards, "actions": c.actions, "clusters": c.clusters, "overrides": c.overrides,
                    "questions": c.questions, "declined": c.declined, "human_effort": c.human_effort,
                    "steps_to_optimal": c.steps_to_optimal, "interactions_to_optimal": c.interactions_to_optimal,
                    "fraction_optimal": last,
                })
            }
            Machine::Demonstration(s) => {
                let c = s.counters();
                let last = s.curve().last();
                json!({
                    "phase": s.phase().name(), "demos": c.demos.used, "samples": c.samples,
                    "interactions": c.demos.used, "interactions_left": c.demos.left(),
                    "discarded": c.discarded, "interrupted": c.interrupted, "learned": c.learned, "reproductions": c.reproductions, "moves": c.moves,
                    "successes": s.curve().iter().filter(|p| p.success).count(),
                    "last_success": last.map(|p| p.success),
                })
            }
        };
        if let (Some(m), Some(b)) = (m.as_object_mut(), base.as_object()) {
            for (k, v) in b {
                m.insert(k.clone(), v.clone());
            }
        }
        m
    }

    /// Performance against interactions, by kind: the points a researcher plots.
    pub fn curve(&self) -> Value {
        match &self.machine {
            Machine::Apprenticeship(s) => Value::Array(
                s.curve()
                    .iter()
                    .map(|p| json!({"episode": p.episode, "agent_steps": p.agent_steps, "traces": p.traces, "interactions": p.traces, "return": p.episode_return, "fraction_optimal": p.fraction_optimal}))
                    .collect(),
            ),
            Machine::Instruction(s) => Value::Array(
                s.curve()
                    .iter()
                    .map(|p| json!({"step": p.step, "collisions": p.collisions, "rewards": p.rewards, "actions": p.actions, "clusters": p.clusters, "interactions": p.rewards + p.actions + p.clusters, "fraction_optimal": p.fraction_optimal}))
                    .collect(),
            ),
            Machine::Demonstration(s) => Value::Array(
                s.curve()
                    .iter()
                    .map(|p| json!({"demos": p.demos, "interactions": p.demos, "file_distance": finite(p.file_distance), "bin_distance": finite(p.bin_distance), "success": p.success, "moves": p.moves, "fraction_optimal": if p.success {1.0} else {0.0}}))
                    .collect(),
            ),
        }
    }

    /// The human interactions used when the session first reached its goal (the policy optimal,
    /// and staying so; for demonstrations, the first reproduction that reached the File and the
    /// Bin), or `None` if it has not.
    pub fn interactions_to_goal(&self) -> Option<usize> {
        match &self.machine {
            Machine::Apprenticeship(s) => s.counters().traces_to_optimal,
            Machine::Instruction(s) => s.counters().interactions_to_optimal,
            Machine::Demonstration(s) => s.curve().iter().find(|p| p.success).map(|p| p.demos),
        }
    }

    /// The learning curve as the researcher's aggregate reads it: counts of each kind of
    /// interaction and the performance, at every point (for instruction, also now, if inputs
    /// were given since the last check).
    pub fn progress(&self) -> Vec<super::aggregate::Progress> {
        use super::aggregate::Progress;
        match &self.machine {
            Machine::Apprenticeship(s) => s
                .curve()
                .iter()
                .map(|p| Progress { counts: vec![("traces", p.traces)], performance: p.fraction_optimal })
                .collect(),
            Machine::Instruction(s) => {
                let as_progress = |p: &help_teach::session::InstructionPoint| Progress {
                    counts: vec![
                        ("interactions", p.rewards + p.actions + p.clusters),
                        ("rewards", p.rewards),
                        ("actions", p.actions),
                        ("clusters", p.clusters),
                    ],
                    performance: p.fraction_optimal,
                };
                let mut points: Vec<Progress> = s.curve().iter().map(as_progress).collect();
                // Inputs given since the last check: judge the policy as it is now (checks come
                // only every `check_every` steps, and a person may stop in between).
                if let Ok(now) = s.measure_now() {
                    let now = as_progress(&now);
                    if points.last().is_none_or(|last| last.counts != now.counts) {
                        points.push(now);
                    }
                }
                points
            }
            Machine::Demonstration(s) => s
                .curve()
                .iter()
                .map(|p| Progress { counts: vec![("demos", p.demos)], performance: f64::from(u8::from(p.success)) })
                .collect(),
        }
    }

    /// What the page draws: the world, the counters and the curve.
    pub fn view(&self) -> Value {
        let world = match &self.machine {
            Machine::Apprenticeship(s) => {
                let steps = |e: &help_mdp::Episode| -> Vec<Value> {
                    e.transitions
                        .iter()
                        .map(|t| json!([t.state, t.action, t.reward, t.next_state, t.terminal]))
                        .collect()
                };
                json!({
                    "episode_start": s.episode().start,
                    "episode": steps(s.episode()),
                    "episode_number": s.counters().episodes,
                    "trace": s.trace().map(|t| json!({"start": t.start, "steps": steps(t)})),
                    "state": s.current_state(),
                    "horizon": s.config().horizon,
                    "question": s.question(),
                    "suggestion": s.suggestion().map(|g| json!({"start": g.start, "unknown_pairs": g.unknown_pairs, "unknown_pairs_from_asked": g.unknown_pairs_from_asked})),
                    "may_choose_start": s.config().initiative == help_mdp::apprenticeship::Initiative::AgentTeacherChoosesStart,
                    "initiative": match s.config().initiative {
                        help_mdp::apprenticeship::Initiative::Teacher => "teacher",
                        help_mdp::apprenticeship::Initiative::Agent => "agent",
                        help_mdp::apprenticeship::Initiative::AgentTeacherChoosesStart => "teacher-chooses-start",
                    },
                    // While the agent asks: its own episodes since the person's last input (the
                    // last MAX_PLAYED_SHOWN of them), for the page to show; `played_count` says
                    // how many it played.
                    "played": if s.phase() == help_teach::session::ApprenticeshipPhase::Question {
                        let all = s.played();
                        all[all.len().saturating_sub(MAX_PLAYED_SHOWN)..].iter().map(|e| json!({"start": e.start, "steps": steps(e)})).collect::<Vec<_>>()
                    } else {
                        Vec::new()
                    },
                    "played_count": s.played().len(),
                })
            }
            Machine::Instruction(s) => {
                let recent: Vec<Value> =
                    s.recent().iter().map(|t| json!([t.state, t.action, t.reward, t.next_state])).collect();
                let kinds = s.config().allowed;
                json!({
                    "state": s.state(),
                    "road": highway_cells(s.state(), match self.config { SessionConfig::Instruction { n_cars, .. } => n_cars, _ => 2 }),
                    "proposed_action": s.proposed_action(),
                    "active_cluster": s.active_cluster(),
                    "question": s.question().map(|q| json!({"kind": match q.kind {
                        help_mdp::InterventionKind::Reward => "reward",
                        help_mdp::InterventionKind::Action => "action",
                        help_mdp::InterventionKind::Cluster => "cluster",
                    }, "state": q.state, "action": q.action})),
                    "recent": recent,
                    "allowed": {"reward": kinds.reward, "action": kinds.action, "cluster": kinds.cluster},
                    "max_clusters": s.config().max_clusters,
                    "max_abs_reward": s.config().max_abs_reward,
                })
            }
            Machine::Demonstration(s) => {
                let l = s.layout();
                json!({
                    "width": s.config().width, "height": s.config().height, "sample_dt": s.config().sample_dt,
                    "start": l.start, "file": l.objects[0], "bin": l.objects[1],
                    "current_samples": s.current().len(),
                    "reproduction": s.reproduction(),
                    "moves": s.moves().iter().map(|m| json!({"object": m.object.name(), "position": m.position, "step": m.step})).collect::<Vec<_>>(),
                    "min_demos": s.config().min_demos,
                    "reach_radius": s.config().reach_radius,
                })
            }
        };
        json!({"study": self.config.kind(), "world": world, "metrics": self.metrics(), "curve": self.curve()})
    }
}

fn finite(v: f64) -> Value {
    if v.is_finite() {
        json!(v)
    } else {
        Value::Null
    }
}

/// The highway state as rows of cells (top first): 0 off-road, 1 lane, 2 car, 3 agent, 4 crash.
fn highway_cells(state: usize, n_cars: usize) -> Value {
    let Ok(highway) = help_domains::highway::Highway::new(n_cars) else { return Value::Null };
    match highway.render(state) {
        Ok(text) => Value::Array(
            text.lines()
                .map(|line| {
                    Value::Array(
                        line.chars()
                            .map(|c| {
                                json!(match c {
                                    '#' => 0,
                                    '.' => 1,
                                    'v' => 2,
                                    'A' => 3,
                                    _ => 4,
                                })
                            })
                            .collect(),
                    )
                })
                .collect(),
        ),
        Err(_) => Value::Null,
    }
}

fn wire_name(event: &WireEvent) -> String {
    serde_json::to_value(event)
        .ok()
        .and_then(|v| v.get("type").and_then(|t| t.as_str()).map(str::to_string))
        .unwrap_or_else(|| "this message".into())
}

/// Rebuilds a session from its configuration, seed and stored events.
pub fn replay(config_json: &str, seed: u64, events: &[String]) -> anyhow::Result<LiveSession> {
    let config: SessionConfig = serde_json::from_str(config_json)
        .map_err(|e| anyhow::anyhow!("the stored session configuration does not parse: {e}"))?;
    let mut live = LiveSession::build(&config, seed)?;
    for (i, text) in events.iter().enumerate() {
        let event: WireEvent =
            serde_json::from_str(text).map_err(|e| anyhow::anyhow!("stored event {i} does not parse: {e}"))?;
        // A refused event was refused live too; replaying it changes nothing but the count.
        let _ = live.apply(&event);
    }
    Ok(live)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Unknown fields are refused on every message, those without fields included; white space
    /// in valid JSON is not a reason to refuse.
    #[test]
    fn unknown_fields_are_refused_on_every_message_and_spaced_json_is_accepted() {
        for text in [
            r#"{"type":"end","pad":1}"#,
            r#"{"type":"end_demo","x":true}"#,
            r#"{"type":"start_study","condition":"a"}"#,
            r#"{"type":"advance","steps":1,"pad":1}"#,
        ] {
            let refused = parse_message(text).expect_err(text);
            assert!(refused.contains("unknown field"), "{text}: {refused}");
        }
        assert_eq!(parse_message(r#"{ "type" : "end" }"#), Ok(WireEvent::End));
        assert_eq!(parse_message(" {\n\t\"type\": \"start_study\"\n} "), Ok(WireEvent::StartStudy));
        assert!(parse_message(r#"{"type":"interrupted"}"#).is_err(), "recorded by the server only");
    }

    fn events(list: &[&str]) -> Vec<WireEvent> {
        list.iter().map(|t| parse_message(t).unwrap()).collect()
    }

    fn replayed_equals_live(config: &SessionConfig, seed: u64, list: &[&str]) -> LiveSession {
        let mut live = LiveSession::build(config, seed).unwrap();
        let stored: Vec<String> = events(list)
            .iter()
            .map(|e| {
                let _ = live.apply(e);
                serde_json::to_string(e).unwrap()
            })
            .collect();
        let again = replay(&serde_json::to_string(config).unwrap(), seed, &stored).unwrap();
        assert_eq!(again.fingerprint(), live.fingerprint());
        assert_eq!(again.metrics(), live.metrics());
        live
    }

    #[test]
    fn messages_are_checked_for_size_shape_and_type() {
        assert!(parse_message(&" ".repeat(MAX_MESSAGE_BYTES + 1)).is_err());
        assert!(parse_message("not json").is_err());
        assert!(parse_message(r#"{"type":"launch"}"#).is_err());
        assert!(parse_message(r#"{"type":"move"}"#).is_err());
        assert!(parse_message(r#"{"type":"move","action":-1}"#).is_err());
        assert!(parse_message(r#"{"type":"move","action":1,"extra":2}"#).is_err());
        assert_eq!(
            parse_message(r#"{"type":"move","action":1}"#).unwrap(),
            WireEvent::Move { action: 1, episode: None }
        );
    }

    #[test]
    fn an_apprenticeship_session_with_the_mbp_agent_replays_exactly() {
        let config: SessionConfig =
            serde_json::from_str(r#"{"study":"apprenticeship","learner":"mbp-doormax","max_episodes":5}"#).unwrap();
        let live = replayed_equals_live(
            &config,
            3,
            &[
                r#"{"type":"start_trace"}"#,
                r#"{"type":"move","action":0}"#,
                r#"{"type":"move","action":2}"#,
                r#"{"type":"move","action":4}"#,
                r#"{"type":"finish_trace"}"#,
                r#"{"type":"reward","value":1}"#,
                r#"{"type":"decline"}"#,
            ],
        );
        assert_eq!(live.metrics()["traces"], 1);
        assert_eq!(live.n_refused, 1);
    }

    #[test]
    fn an_agent_initiated_apprenticeship_session_records_questions_and_answers_and_replays_exactly() {
        let config: SessionConfig = serde_json::from_str(
            r#"{"study":"apprenticeship","learner":"mbp-doormax","max_episodes":20,"initiative":"agent"}"#,
        )
        .unwrap();
        let live = LiveSession::build(&config, 3).unwrap();
        assert_eq!(live.view()["world"]["question"], live.view()["world"]["state"], "it asks about the start shown");
        let live = replayed_equals_live(
            &config,
            3,
            &[
                r#"{"type":"start_trace"}"#,
                r#"{"type":"move","action":0}"#,
                r#"{"type":"move","action":2}"#,
                r#"{"type":"finish_trace"}"#,
                r#"{"type":"decline"}"#,
            ],
        );
        let m = live.metrics();
        assert_eq!(m["traces"], 1);
        assert!(m["questions"].as_u64().unwrap() >= 1, "{m}");
    }

    #[test]
    fn a_condition_names_its_learner_in_short_or_with_the_experiment_files_table() {
        let run = |json: &str| {
            let config: SessionConfig = serde_json::from_str(json).unwrap();
            let mut live = LiveSession::build(&config, 5).unwrap();
            for e in [
                r#"{"type":"advance","steps":30}"#,
                r#"{"type":"reward","value":-1}"#,
                r#"{"type":"advance","steps":30}"#,
            ] {
                live.apply(&parse_message(e).unwrap()).unwrap();
            }
            live.fingerprint()
        };
        let short = run(r#"{"study":"instruction","learner":"q-learning","instructor":"motivational"}"#);
        let table = r#"{"study":"instruction","instructor":"motivational","agent":{"type":"q-learning","alpha":0.5,"epsilon":0.05,"q_init":0.0}}"#;
        assert_eq!(run(table), short, "the short name stands for these parameters");
        let other = r#"{"study":"instruction","instructor":"motivational","agent":{"type":"q-learning","alpha":0.5,"epsilon":0.05,"q_init":5.0}}"#;
        assert_ne!(run(other), short, "the table's parameters are the ones used");
        let both: SessionConfig = serde_json::from_str(
            r#"{"study":"apprenticeship","learner":"rmax","agent":{"type":"rmax","m":1,"rmax":20.0}}"#,
        )
        .unwrap();
        assert!(LiveSession::build(&both, 0).unwrap_err().to_string().contains("not both"));
        let neither: SessionConfig = serde_json::from_str(r#"{"study":"apprenticeship"}"#).unwrap();
        assert!(LiveSession::build(&neither, 0).unwrap_err().to_string().contains("name the learner"));
        let bad_gamma: SessionConfig =
            serde_json::from_str(r#"{"study":"apprenticeship","learner":"mbp-doormax","gamma":1.5}"#).unwrap();
        assert!(LiveSession::build(&bad_gamma, 0).is_err());
        let wrong_kind: SessionConfig = serde_json::from_str(
            r#"{"study":"instruction","instructor":"directive","agent":{"type":"mbp-doormax","default_reward":-1.0}}"#,
        )
        .unwrap();
        assert!(LiveSession::build(&wrong_kind, 0).unwrap_err().to_string().contains("q-learning or rmax"));
    }

    #[test]
    fn an_instruction_session_with_rmax_replays_exactly() {
        let config: SessionConfig =
            serde_json::from_str(r#"{"study":"instruction","learner":"rmax","instructor":"mixed","max_steps":200}"#)
                .unwrap();
        let live = replayed_equals_live(
            &config,
            8,
            &[
                r#"{"type":"advance","steps":10}"#,
                r#"{"type":"reward","value":-3.5}"#,
                r#"{"type":"action","action":0}"#,
                r#"{"type":"cluster","cluster":2}"#,
                r#"{"type":"advance","steps":40}"#,
                r#"{"type":"action","action":7}"#,
                r#"{"type":"advance","steps":20}"#,
            ],
        );
        assert_eq!(live.metrics()["steps"], 70);
        assert_eq!(live.metrics()["interactions"], 3);
    }

    #[test]
    fn an_agent_initiated_instruction_session_asks_is_answered_or_declined_and_replays_exactly() {
        let config: SessionConfig = serde_json::from_str(
            r#"{"study":"instruction","learner":"rmax","instructor":"directive","initiative":"agent","max_steps":200}"#,
        )
        .unwrap();
        let live = LiveSession::build(&config, 5).unwrap();
        // R-Max knows no pair yet: it asks about its first proposal before the first step.
        let question = live.view()["world"]["question"].clone();
        assert_eq!(question["kind"], "action", "{question}");
        assert_eq!(question["state"], live.view()["world"]["state"]);
        let events = [
            r#"{"type":"action","action":1}"#,
            r#"{"type":"advance","steps":50}"#,
            r#"{"type":"decline"}"#,
            r#"{"type":"advance","steps":50}"#,
            r#"{"type":"reward","value":1}"#,
            r#"{"type":"advance","steps":50}"#,
        ];
        let live = replayed_equals_live(&config, 5, &events);
        let m = live.metrics();
        assert!(m["questions"].as_u64().unwrap() >= 3, "{m}");
        assert_eq!(
            m["declined"].as_u64().unwrap() + m["actions"].as_u64().unwrap(),
            m["questions"].as_u64().unwrap() - u64::from(live.view()["world"]["question"].is_object())
        );
        assert_eq!(m["human_effort"], m["questions"].as_u64().unwrap() + m["interactions"].as_u64().unwrap());
        assert_eq!(m["rewards"], 0, "a reward is not what a directive condition takes");
        // A condition whose instructor cannot be asked is refused with a reason.
        let clusters: SessionConfig = serde_json::from_str(
            r#"{"study":"instruction","learner":"rmax","instructor":"associative","initiative":"agent"}"#,
        )
        .unwrap();
        let Err(error) = LiveSession::build(&clusters, 1) else { panic!("an associative condition cannot be asked") };
        let error = error.to_string();
        assert!(error.contains("motivational"), "{error}");
    }

    /// A decision carries the episode the page shows: one about an episode the session has left
    /// (another tab moved on) is refused with the reason and changes nothing; the current one is
    /// taken; replay is exact.
    #[test]
    fn a_decision_about_an_episode_the_session_has_left_is_refused() {
        let config: SessionConfig =
            serde_json::from_str(r#"{"study":"apprenticeship","learner":"mbp-doormax","max_episodes":20}"#).unwrap();
        let live = replayed_equals_live(
            &config,
            5,
            &[
                r#"{"type":"decline","episode":1}"#,
                r#"{"type":"decline","episode":1}"#,
                r#"{"type":"start_trace","episode":1}"#,
                r#"{"type":"start_trace","episode":2}"#,
            ],
        );
        assert_eq!(live.n_refused, 2, "the second page's decline and trace about episode 1");
        assert_eq!(live.metrics()["declined"], 1);
        assert_eq!(live.metrics()["phase"], "tracing");
        let mut again = LiveSession::build(&config, 5).unwrap();
        again.apply(&parse_message(r#"{"type":"decline","episode":1}"#).unwrap()).unwrap();
        let err = again.apply(&parse_message(r#"{"type":"decline","episode":1}"#).unwrap()).unwrap_err();
        assert!(err.contains("this page showed episode 1, but the session is at episode 2"), "{err}");
        // Instruction has no episodes on review: a decline there names none.
        let instruction: SessionConfig = serde_json::from_str(
            r#"{"study":"instruction","learner":"rmax","instructor":"directive","initiative":"agent"}"#,
        )
        .unwrap();
        let mut hw = LiveSession::build(&instruction, 1).unwrap();
        assert!(hw
            .apply(&parse_message(r#"{"type":"decline","episode":3}"#).unwrap())
            .unwrap_err()
            .contains("not an input"));
    }

    /// Every input names the state the page shows: an instruction input its step, a
    /// demonstration click the demonstrations or reproductions so far, a trace's move its
    /// episode; one naming a state the session has left is refused and changes nothing, and the
    /// replay refuses it too.
    #[test]
    fn an_input_naming_a_state_the_session_has_left_is_refused_on_every_page() {
        let highway: SessionConfig =
            serde_json::from_str(r#"{"study":"instruction","learner":"rmax","instructor":"directive"}"#).unwrap();
        let live = replayed_equals_live(
            &highway,
            2,
            &[
                r#"{"type":"advance","steps":1,"at":0}"#,
                r#"{"type":"advance","steps":1,"at":0}"#,
                r#"{"type":"action","action":0,"at":0}"#,
                r#"{"type":"action","action":2,"at":1}"#,
            ],
        );
        assert_eq!(
            (live.n_refused, live.metrics()["steps"].clone(), live.metrics()["actions"].clone()),
            (2, json!(1), json!(1))
        );
        let mut again = LiveSession::build(&highway, 2).unwrap();
        again.apply(&parse_message(r#"{"type":"advance","steps":3}"#).unwrap()).unwrap();
        let err = again.apply(&parse_message(r#"{"type":"reward","value":1,"at":0}"#).unwrap()).unwrap_err();
        assert!(err.contains("this page showed step 0, but the session is at step 3"), "{err}");
        let mouse: SessionConfig = serde_json::from_str(r#"{"study":"demonstration"}"#).unwrap();
        let mut m = LiveSession::build(&mouse, 1).unwrap();
        let err = m.apply(&parse_message(r#"{"type":"learn","at":2}"#).unwrap()).unwrap_err();
        assert!(err.contains("this page showed 2 demonstrations recorded, but the session is at 0"), "{err}");
        let err = m.apply(&parse_message(r#"{"type":"reproduce","at":1}"#).unwrap()).unwrap_err();
        assert!(err.contains("1 reproductions run, but the session is at 0"), "{err}");
        let taxi: SessionConfig =
            serde_json::from_str(r#"{"study":"apprenticeship","learner":"mbp-doormax","max_episodes":5}"#).unwrap();
        let mut t = LiveSession::build(&taxi, 3).unwrap();
        t.apply(&parse_message(r#"{"type":"start_trace","episode":1}"#).unwrap()).unwrap();
        let err = t.apply(&parse_message(r#"{"type":"move","action":1,"episode":0}"#).unwrap()).unwrap_err();
        assert!(err.contains("this page showed episode 0, but the session is at episode 1"), "{err}");
        t.apply(&parse_message(r#"{"type":"move","action":1,"episode":1}"#).unwrap()).unwrap();
        assert!(t.apply(&parse_message(r#"{"type":"finish_trace","episode":2}"#).unwrap()).is_err());
        t.apply(&parse_message(r#"{"type":"finish_trace","episode":1}"#).unwrap()).unwrap();
    }

    #[test]
    fn instruction_refuses_the_teacher_chooses_start_initiative_with_a_reason() {
        let config: SessionConfig = serde_json::from_str(
            r#"{"study":"instruction","learner":"rmax","instructor":"directive","initiative":"teacher-chooses-start"}"#,
        )
        .unwrap();
        let Err(error) = LiveSession::build(&config, 1) else { panic!("instruction must refuse it") };
        assert!(error.to_string().contains("is for apprenticeship"), "{error}");
        // "instructor" is the person's initiative under its chapter-4 name.
        let config: SessionConfig = serde_json::from_str(
            r#"{"study":"instruction","learner":"rmax","instructor":"directive","initiative":"instructor"}"#,
        )
        .unwrap();
        assert!(LiveSession::build(&config, 1).is_ok());
    }

    /// A `teacher-chooses-start` condition: the view shows the start asked about and the one the
    /// agent suggests; the person's start travels in the event (stored as sent), is checked with
    /// the reason on refusal, and replay is exact; an event without a start answers from the
    /// asked start, and the old log format (no `start`) still parses.
    #[test]
    fn a_teacher_chooses_start_session_takes_the_persons_start_and_replays_exactly() {
        let config: SessionConfig = serde_json::from_str(
            r#"{"study":"apprenticeship","learner":"mbp-doormax","max_episodes":20,"initiative":"teacher-chooses-start"}"#,
        )
        .unwrap();
        let live = LiveSession::build(&config, 3).unwrap();
        let world = live.view()["world"].clone();
        assert_eq!(world["may_choose_start"], true);
        let asked = world["question"].as_u64().expect("it asks first");
        let suggested = world["suggestion"]["start"].as_u64().expect("and suggests a start");
        assert_eq!(world["state"], asked, "the asked start is shown");
        let chosen = format!(r#"{{"type":"start_trace","start":{suggested}}}"#);
        assert_eq!(serde_json::to_string(&parse_message(&chosen).unwrap()).unwrap(), chosen, "stored as sent");
        assert_eq!(
            parse_message(r#"{"type":"start_trace"}"#).unwrap(),
            WireEvent::StartTrace { start: None, episode: None }
        );
        let live = replayed_equals_live(
            &config,
            3,
            &[
                r#"{"type":"start_trace","start":500}"#,
                &chosen,
                r#"{"type":"move","action":1}"#,
                r#"{"type":"finish_trace"}"#,
                r#"{"type":"start_trace"}"#,
                r#"{"type":"move","action":0}"#,
                r#"{"type":"finish_trace"}"#,
            ],
        );
        assert_eq!(live.n_refused, 1, "the start out of range");
        let m = live.metrics();
        assert!(m["traces"].as_u64().unwrap() >= 1, "{m}");
        let mut out = LiveSession::build(&config, 3).unwrap();
        let err = out.apply(&parse_message(r#"{"type":"start_trace","start":500}"#).unwrap()).unwrap_err();
        assert!(err.contains("start = 500 is out of range: 0 to 499"), "{err}");
    }

    #[test]
    fn a_demonstration_session_learns_with_help_lfd_and_replays_exactly() {
        let config = SessionConfig::Demonstration {
            min_demos: 2,
            max_demos: 5,
            practice: false,
            model: Some(DemonstrationModel::Studio),
        };
        let mut live = LiveSession::build(&config, 4).unwrap();
        let mut list: Vec<String> = Vec::new();
        for _ in 0..3 {
            let Machine::Demonstration(s) = &live.machine else { unreachable!() };
            let l = *s.layout();
            // A smooth drag: start -> File -> Bin, 30 samples each leg.
            for leg in 0..2 {
                let (a, b) = if leg == 0 { (l.start, l.objects[0]) } else { (l.objects[0], l.objects[1]) };
                for k in 0..30 {
                    let u = k as f64 / 29.0;
                    let u = u * u * (3.0 - 2.0 * u);
                    list.push(format!(
                        r#"{{"type":"sample","x":{},"y":{}}}"#,
                        a[0] + u * (b[0] - a[0]),
                        a[1] + u * (b[1] - a[1])
                    ));
                    live.apply(&parse_message(list.last().unwrap()).unwrap()).unwrap();
                }
            }
            list.push(r#"{"type":"end_demo"}"#.into());
            live.apply(&WireEvent::EndDemo).unwrap();
        }
        list.push(r#"{"type":"learn"}"#.into());
        live.apply(&WireEvent::Learn { at: None }).unwrap();
        list.push(r#"{"type":"move_object","object":"bin","x":320,"y":240,"step":100}"#.into());
        live.apply(&parse_message(list.last().unwrap()).unwrap()).unwrap();
        let again = replay(&serde_json::to_string(&config).unwrap(), 4, &list).unwrap();
        assert_eq!(again.fingerprint(), live.fingerprint());
        assert_eq!(live.metrics()["reproductions"], 1);
        assert_eq!(live.metrics()["moves"], 1);
        let view = live.view();
        assert!(view["world"]["reproduction"].as_array().unwrap().len() > 100);
    }

    /// The log of a studio session whose reproduction ran off the canvas (e2e run of the
    /// demonstration test, three drags in real time on a loaded machine): its seed, and what
    /// the page sent (the samples, three `end_demo`, `learn`, then the Bin dragged at step 20).
    const RUN_OFF_SEED: u64 = 4_602_213_624_684_396_280;
    const RUN_OFF_LOG: &str =
        include_str!(concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data/three-drags-run-off.jsonl"));

    /// How far a path leaves the `width x height` canvas (0 when it stays on it).
    fn off_canvas(path: &[Value], width: f64, height: f64) -> f64 {
        path.iter()
            .map(|p| {
                let (x, y) = (p[0].as_f64().unwrap(), p[1].as_f64().unwrap());
                (-x).max(x - width).max(-y).max(y - height).max(0.0)
            })
            .fold(0.0, f64::max)
    }

    #[test]
    fn three_real_time_drags_reproduce_on_the_canvas_through_the_file_to_the_bin_and_follow_the_moved_bin() {
        // With the thesis's model as learned (help-lfd's defaults), this session's path ended at
        // (42, -276), 551 px from the Bin and 277 px above the canvas, missing the File by 118 px,
        // and moving the Bin 104 px moved the end the other way ((117, -156), -0.33 of the
        // Bin's displacement): the File and Bin frames at the end were two thin ellipses (4.3 and
        // 6.8 px across, 137 and 32 px along, at 63 and 80 degrees, centres 390 px apart) and
        // their product lay where their lines cross. The studio's learner (a start frame, key
        // points, the isotropic prior) stays on the canvas, meets both and follows the Bin.
        let config = SessionConfig::Demonstration {
            min_demos: 2,
            max_demos: 20,
            practice: false,
            model: Some(DemonstrationModel::Studio),
        };
        let events: Vec<String> = RUN_OFF_LOG.lines().map(str::to_string).collect();
        assert_eq!(events.len(), 361);
        let (learned, moved) = events.split_at(events.len() - 1);
        let mut live = replay(&serde_json::to_string(&config).unwrap(), RUN_OFF_SEED, learned).unwrap();
        assert_eq!(live.n_refused, 0);
        let check = |live: &LiveSession, what: &str| {
            let view = live.view();
            let world = &view["world"];
            let (w, h, reach) = (
                world["width"].as_f64().unwrap(),
                world["height"].as_f64().unwrap(),
                world["reach_radius"].as_f64().unwrap(),
            );
            let path = world["reproduction"].as_array().unwrap();
            let last = view["curve"].as_array().unwrap().last().unwrap().clone();
            let (file, bin) = (last["file_distance"].as_f64().unwrap(), last["bin_distance"].as_f64().unwrap());
            let off = off_canvas(path, w, h);
            assert!(off <= reach, "{what}: the path leaves the canvas by {off:.0} px");
            assert!(last["success"] == true, "{what}: File missed by {file:.1}, Bin by {bin:.1}");
            assert!(file < 2.0 && bin < 2.0, "{what}: File missed by {file:.1}, Bin by {bin:.1}");
            path.last().unwrap().clone()
        };
        let end_before = check(&live, "the reproduction");
        live.apply(&parse_message(&moved[0]).unwrap()).unwrap();
        assert_eq!(live.metrics()["moves"], 1);
        let end_after = check(&live, "with the Bin moved");
        let shift = end_after[0].as_f64().unwrap() - end_before[0].as_f64().unwrap();
        assert!(shift > 60.0, "the end follows the Bin 72 px to the right: it moved {shift:.1}");
    }

    #[test]
    fn a_session_stored_without_a_model_replays_with_the_learner_it_ran_with_and_new_ones_are_pinned() {
        // The run-off session as the studio stored it before the model was a choice: its config
        // has no model, and it replays as it ran then, with the thesis's model (the path ended
        // 277 px above the canvas).
        let stored = r#"{"study":"demonstration","min_demos":2,"max_demos":20,"practice":false}"#;
        let events: Vec<String> = RUN_OFF_LOG.lines().map(str::to_string).collect();
        let live = replay(stored, RUN_OFF_SEED, &events[..events.len() - 1]).unwrap();
        let view = live.view();
        let world = &view["world"];
        let (w, h) = (world["width"].as_f64().unwrap(), world["height"].as_f64().unwrap());
        let off = off_canvas(world["reproduction"].as_array().unwrap(), w, h);
        assert!(off > 250.0, "replayed with another learner than it ran with: off the canvas by {off:.0} px");
        // A study file's condition without a model is stored with the current one written out.
        let from_file: SessionConfig = serde_json::from_str(stored).unwrap();
        let pinned = serde_json::to_value(from_file.clone().pinned()).unwrap();
        assert_eq!(pinned["model"], "studio");
        assert_eq!(serde_json::to_value(&from_file).unwrap().get("model"), None);
        let chosen: SessionConfig = serde_json::from_str(&stored.replace('}', r#","model":"thesis"}"#)).unwrap();
        assert_eq!(serde_json::to_value(chosen.pinned()).unwrap()["model"], "thesis", "a choice is kept");
    }

    #[test]
    fn an_event_of_another_study_is_refused() {
        let config = SessionConfig::Demonstration {
            min_demos: 2,
            max_demos: 5,
            practice: false,
            model: Some(DemonstrationModel::Studio),
        };
        let mut live = LiveSession::build(&config, 1).unwrap();
        let before = live.fingerprint();
        assert!(live.apply(&WireEvent::Advance { steps: 1, at: None }).unwrap_err().contains("not an input"));
        assert_eq!(live.n_refused, 1);
        assert!(live.fingerprint().ends_with(before.split_once(' ').unwrap().1.split_once(' ').unwrap().1));
    }
}
