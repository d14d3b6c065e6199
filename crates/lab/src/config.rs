//! Experiment files: the TOML schema, `--set key=value` overrides, `--quick` overrides, and
//! every range check, done before anything runs or is written.
//!
//! A file is read into a `toml::Value`, overridden, then deserialised into [`ExperimentConfig`]
//! with unknown keys refused; [`ExperimentConfig::check`] validates values, and the study
//! modules build agents from the [`AgentConfig`]s (which runs the learners' own checks).

use crate::bad_input::bad_input;
use serde::{Deserialize, Serialize};

/// One experiment, as written in `experiments/NAME.toml`.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ExperimentConfig {
    /// The name `helplab run NAME` uses (lowercase, dashes).
    pub name: String,
    /// A title for the report.
    pub title: String,
    /// One line for `helplab list`.
    pub description: String,
    /// Markdown printed under the experiment's table in the report.
    #[serde(default)]
    pub notes: String,
    /// Which study runs it.
    pub kind: StudyKind,
    /// Number of seeds.
    pub seeds: usize,
    /// The most seeds `--seeds auto` may give an arm behind an undecided claim (default four
    /// times `seeds`; see `crate::sequential`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_seeds: Option<usize>,
    /// The first seed; seed i is `seed + i`.
    #[serde(default)]
    pub seed: u64,
    /// The domain (apprenticeship studies).
    pub domain: Option<DomainConfig>,
    /// The protocol's limits (apprenticeship studies).
    pub protocol: Option<ProtocolSection>,
    /// The arms compared.
    #[serde(default)]
    pub arms: Vec<ArmConfig>,
    /// The instruction loop's limits (instruction studies).
    pub instruction: Option<InstructionSection>,
    /// The demonstration study's settings.
    pub demonstration: Option<crate::studies::demonstration::DemonstrationSection>,
    /// The x axis label of scaling figures (arms with `group` and `x`).
    pub scaling_x_label: Option<String>,
    /// Overrides applied by `--quick`, as `"dotted.key" = value`. They are applied to the raw
    /// TOML before deserialisation, so nothing reads this field; it exists so the key is allowed.
    #[allow(dead_code)]
    #[serde(default, skip_serializing)]
    pub quick: toml::Table,
}

/// The kinds of study the runner knows.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum StudyKind {
    /// Agents learning an MDP through the protocol of Algorithm 1 (with or without a teacher).
    Apprenticeship,
    /// Learning by demonstration with GMM/GMR (help-lfd's experiments).
    Demonstration,
    /// Learners taught by instructors while the world is paused (thesis chapter 4).
    Instruction,
    /// Algorithm 1 on combination locks drawn at random per seed (thesis sections 3.3.2-3.3.3).
    Lock,
}

/// Which domain, its discount, and its own parameters (e.g. `n = 8` for the lock).
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct DomainConfig {
    /// A domain name of `helplab solve` (e.g. `taxi`, `taxi10`).
    pub name: String,
    /// The discount factor used for planning and for evaluation.
    pub gamma: f64,
    /// The domain's own parameters; `domains::build` refuses the ones it does not know.
    #[serde(flatten)]
    pub params: toml::Table,
}

/// The protocol's limits and the evaluation accuracy.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ProtocolSection {
    /// H, the most steps in an episode.
    pub horizon: usize,
    /// The agent's step budget.
    pub max_agent_steps: usize,
    /// The most episodes.
    pub max_episodes: usize,
    /// Accuracy epsilon of the optimality check (V^pi >= V* - epsilon).
    pub epsilon: f64,
    /// Points on the learning-curve grid.
    #[serde(default = "default_curve_points")]
    pub curve_points: usize,
    /// Episodes shown in the return-per-episode figure (0: no such figure).
    #[serde(default)]
    pub return_curve_episodes: usize,
    /// Also count steps until the policy is optimal on this many start states drawn at random per
    /// seed (`steps_to_optimal_probes`), the weaker criterion of published Taxi results (0: no).
    #[serde(default)]
    pub probe_states: usize,
    /// What an arm's `reached` counts (default: an optimal policy that stays optimal).
    #[serde(default)]
    pub reached: ReachedCriterion,
    /// The human-effort axis of the `optimal_by_effort` figure, 0 to this (0: no such figure).
    #[serde(default)]
    pub effort_curve_max: usize,
}

/// Who takes the initiative in an arm or a studio condition: the person (the thesis's protocols)
/// or the agent. One setting for both protocols, `initiative = "agent"` in either.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Initiative {
    /// The thesis's protocols: the teacher reviews every episode and gives traces from its start;
    /// the instructor watches and pauses the world (`"instructor"` is accepted too).
    #[default]
    #[serde(alias = "instructor")]
    Teacher,
    /// The agent asks: for a trace when it cannot act with confidence (no episode is reviewed),
    /// or, paused, for an action or a reward where it is unsure.
    Agent,
    /// Apprenticeship only: as `agent`, and the teacher gives its trace from the start of its choice.
    TeacherChoosesStart,
}

impl Initiative {
    /// Whether this is the default, the person's initiative (for `skip_serializing_if`).
    pub fn is_default(&self) -> bool {
        *self == Initiative::Teacher
    }
}

/// The event an apprenticeship arm's `reached` counts.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ReachedCriterion {
    /// The greedy policy is optimal on every start state and stays so (`steps_to_optimal`).
    #[default]
    Optimal,
    /// The agent completes the task in two episodes in a row (thesis section 3.4.2,
    /// `steps_to_two_successes`).
    TwoSuccesses,
}

fn default_curve_points() -> usize {
    80
}

/// One arm: a named agent (and, later, teacher) configuration.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ArmConfig {
    /// The arm's name in tables and figures.
    pub name: String,
    /// The learner.
    pub agent: AgentConfig,
    /// A published steps-to-optimal figure to set beside ours, if any.
    pub published_steps_to_optimal: Option<f64>,
    /// Where that figure comes from.
    pub published_source: Option<String>,
    /// The teacher that reviews this arm's episodes (none by default: autonomous learning).
    #[serde(default)]
    pub teacher: TeacherConfig,
    /// Who takes the initiative (default: the teacher or instructor, the thesis's protocols). For
    /// an instruction arm `agent` means the learner pauses the world and asks where it is unsure,
    /// for an action from a directive instructor or a reward from a motivational one.
    #[serde(default, skip_serializing_if = "Initiative::is_default")]
    pub initiative: Initiative,
    /// A domain for this arm instead of the experiment's (for scaling experiments).
    pub domain: Option<DomainConfig>,
    /// The instructor of an instruction study (none by default: the learner alone).
    #[serde(default)]
    pub instructor: InstructorConfig,
    /// The most interactions the instructor may give (the loop stops asking after them).
    pub interaction_budget: Option<usize>,
    /// Instruction only: whether a directive override also tells the learner that the action it
    /// proposed was bad (a veto in that state), our extension. Default false, the thesis's setting
    /// (section 4.3.2.1): the learner only takes the directed action and learns from its outcome.
    #[serde(default)]
    pub veto: bool,
    /// Apprenticeship only: the accuracy epsilon of this arm's judge and teacher's test of value
    /// instead of the protocol's (for a sweep of epsilon in one experiment).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub epsilon: Option<f64>,
    /// Apprenticeship only: this arm's budget of agent steps instead of the protocol's (for a
    /// sweep whose budget grows with 1/epsilon).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_agent_steps: Option<usize>,
    /// For scaling figures: the line this arm belongs to (e.g. "MBP-Agent") ...
    pub group: Option<String>,
    /// ... and its position on the x axis (e.g. the number of tumblers).
    pub x: Option<f64>,
}

/// The instruction loop's limits and the evaluation accuracy (thesis chapter 4).
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct InstructionSection {
    /// The learner's step budget.
    pub max_steps: usize,
    /// Steps per episode before the world is reset to a start state.
    pub horizon: usize,
    /// Judge the greedy policy every this many steps.
    pub check_every: usize,
    /// Accuracy epsilon of the optimality check.
    pub epsilon: f64,
    /// A second accuracy, reported beside the first (`steps_to_optimal_sensitivity`), to show
    /// how the results move with epsilon.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub sensitivity_epsilon: Option<f64>,
    /// A seed reaches the optimum when its greedy policy is optimal and stays so for this many
    /// steps (`help_mdp::instruction::stable_optimum`); default none: optimal at every check to
    /// the end of the run.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub stable_window: Option<usize>,
    /// Points on the learning-curve grid.
    #[serde(default = "default_curve_points")]
    pub curve_points: usize,
    /// If set, also draw performance against cumulative human effort, up to this much effort.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub effort_axis: Option<usize>,
}

/// An instructor of the instruction study (thesis section 4.3).
#[derive(Debug, Clone, Default, Serialize, Deserialize)]
#[serde(tag = "type", rename_all = "kebab-case", deny_unknown_fields)]
pub enum InstructorConfig {
    /// No instructor: the learner alone with the environment's reward.
    #[default]
    None,
    /// Rewards: a punishment after an action worse than optimal, sometimes praise for a good one.
    Motivational {
        /// The reward after a bad action (default -1).
        #[serde(default = "default_punishment")]
        punishment: f64,
        /// The reward of praise (default 1).
        #[serde(default = "default_praise")]
        praise: f64,
        /// Probability of praising a good action (default 0).
        #[serde(default)]
        praise_probability: f64,
        /// Human-like imperfections (default: a perfect instructor).
        #[serde(default)]
        human: HumanConfig,
    },
    /// Actions: it pauses the world when it notices a bad proposal and gives the optimal action.
    Directive {
        /// Steps between noticing a bad proposal and the world stopping (default 0: it steps in
        /// before the bad action; with attention 1, the every-step overrule).
        #[serde(default)]
        reaction: usize,
        /// At its first this-many interventions it directs the worst action instead, so the
        /// learner is shown a negative reward (thesis section 4.3.2.2; default 0: never).
        #[serde(default)]
        show_negative: usize,
        /// Human-like imperfections.
        #[serde(default)]
        human: HumanConfig,
    },
    /// Cluster labels: it names a cluster (one per optimal action) when the right action changes.
    Associative {
        /// Human-like imperfections.
        #[serde(default)]
        human: HumanConfig,
    },
}

fn default_punishment() -> f64 {
    -1.0
}

fn default_praise() -> f64 {
    1.0
}

/// Human-like imperfections of a simulated instructor.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct HumanConfig {
    /// Probability of paying attention at a pause, in (0, 1].
    pub attention: f64,
    /// When a motivational reward comes: `early` (before the action, as people did), `on-time`, `late`.
    pub timing: TimingConfig,
    /// Error probability of the first interaction.
    pub error: f64,
    /// Added to the error probability per interaction (fatigue).
    pub fatigue: f64,
    /// The error probability never exceeds this.
    pub max_error: f64,
}

impl Default for HumanConfig {
    fn default() -> Self {
        Self { attention: 1.0, timing: TimingConfig::OnTime, error: 0.0, fatigue: 0.0, max_error: 0.5 }
    }
}

/// When a motivational reward comes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum TimingConfig {
    /// Judging the action about to be taken.
    Early,
    /// Judging the step just taken.
    OnTime,
    /// Judging the step before.
    Late,
}

/// Who reviews the agent's episodes and gives traces (thesis section 3.2.1).
#[derive(Debug, Clone, Default, Serialize, Deserialize)]
#[serde(tag = "type", rename_all = "kebab-case", deny_unknown_fields)]
pub enum TeacherConfig {
    /// No teacher: autonomous learning.
    #[default]
    None,
    /// The optimal teacher: follows pi* of the true MDP.
    Optimal,
    /// The optimal teacher on the robot's protocol (thesis 3.4.2): a trace after every episode
    /// until the agent completes the task in two episodes in a row.
    UntilTwoSuccesses,
    /// A noisy teacher: pi* with a uniformly random action with probability `p`.
    Noisy {
        /// Probability of a random action, in [0, 1].
        p: f64,
    },
    /// A deterministic suboptimal teacher: pi* except in a `fraction` of the states, drawn per
    /// seed, where it always takes one other action (`help_teach::SimulatedTeacher::with_wrong_actions`).
    WrongActions {
        /// Fraction of the states with a wrong action, in [0, 1].
        fraction: f64,
    },
}

/// A learner and its hyperparameters.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "type", rename_all = "kebab-case", deny_unknown_fields)]
pub enum AgentConfig {
    /// Tabular epsilon-greedy Q-learning.
    QLearning {
        /// Learning rate in (0, 1].
        alpha: f64,
        /// Exploration probability in [0, 1].
        epsilon: f64,
        /// Initial Q-value (a high value is the optimistic start).
        #[serde(default)]
        q_init: f64,
        /// Learning-rate schedule: the n-th update of a pair uses alpha / n^alpha_power
        /// (default 0: a constant rate).
        #[serde(default)]
        alpha_power: f64,
        /// Per-episode factor of epsilon (default 1: no decay).
        #[serde(default = "default_epsilon_decay")]
        epsilon_decay: f64,
    },
    /// Flat R-Max.
    Rmax {
        /// Visits after which a pair is known.
        m: usize,
        /// The largest reward, so unknown pairs are worth rmax / (1 - gamma).
        rmax: f64,
    },
    /// Factored R-Max: R-Max on the domain's DBN (its factored view), entries known after `m` samples.
    FactoredRmax {
        /// Samples after which an entry (a parent configuration) is known.
        m: usize,
        /// The largest reward, so unknown pairs are worth rmax / (1 - gamma).
        rmax: f64,
    },
    /// DOORmax (Diuk, Cohen and Littman 2008): optimistic condition-effect learning on the OO view.
    Doormax {
        /// The largest reward, so unpredictable transitions are worth rmax / (1 - gamma).
        rmax: f64,
        /// At most this many effect hypotheses per action, attribute and effect type (default 3).
        #[serde(default = "default_k")]
        k: usize,
    },
    /// The MBP-Agent (Algorithm 2) with our most-general-condition extension of DOORmax's
    /// hypotheses (`help_rl::GeneralConditions`), pessimistic where unseen.
    MbpDoormax {
        /// The reward predicted where none was seen (e.g. -1 in Taxi).
        default_reward: f64,
    },
    /// `mbp-doormax` blending autonomous exploration with asking (Walsh, Hewlett and Morrison
    /// 2011; `help_rl::ModelAgent::blending`): a pair its model cannot predict is worth
    /// rmax / (1 - gamma) where exploring it is safe (every reward its action gave so far was at
    /// least `-safe_cost`), and keeps the pessimistic default where it is not.
    MbpDoormaxBlend {
        /// The reward predicted where none was seen (e.g. -1 in Taxi).
        default_reward: f64,
        /// The cost a wrong guess may have: the safe actions are those that never gave less than
        /// `-safe_cost` (1 in Taxi: a move, never an illegal pickup or dropoff).
        safe_cost: f64,
        /// The largest reward, so a safe unknown pair is worth rmax / (1 - gamma).
        rmax: f64,
    },
    /// The thesis's MBP-Agent: Algorithm 2 with DOORmax's own (most specific) hypotheses,
    /// pessimistic where unseen. (`mbp-doormax` is our extension, `help_rl::GeneralConditions`.)
    MbpDoormaxThesis {
        /// The reward predicted where none was seen (e.g. -1 in Taxi).
        default_reward: f64,
    },
    /// The MBP-Agent on a combination lock: the unlock condition is a mistake-bound conjunction.
    MbpLock {
        /// Whether the tumbler flips are given (`given`) or learned tabularly (`learned`).
        flips: LockFlips,
        /// The reward predicted where none was seen.
        default_reward: f64,
    },
    /// A combination-lock agent planning in closed form, learning only the unlock condition
    /// (experiments of kind `lock`; see `help_rl::lock_agents`).
    LockConjunction {
        /// `mb`, `kwik-to-mbp` or `kwik-optimistic`; the KWIK learners enumerate conjunctions of
        /// at most the lock's number of relevant tumblers.
        learner: LockLearner,
        /// The blend of exploring and asking (with `initiative = "agent"`): an unlock the
        /// learner cannot predict is tried on its own when every reward the unlock gave so far
        /// was at least `-safe_cost` (`help_rl::LockAgent::is_safe`); absent: it asks instead.
        #[serde(default)]
        safe_cost: Option<f64>,
    },
    /// The MBP-Agent on the robot taxi: given conditions, learned stochastic effects.
    MbpRobot {
        /// `walls-given` (6 conditions) or `walls-learned` (54).
        setting: RobotSetting,
        /// Samples after which a condition's effect distribution is trusted.
        m: usize,
        /// Whether each condition's counts stop at `m` samples (`frozen`, default) or go on with
        /// every label (`keep-counting`), re-planning when an estimate moves by more than
        /// `replan_tolerance`.
        #[serde(default)]
        counting: EffectCounting,
        /// With `keep-counting`: the change of an outcome probability that makes the planner
        /// re-plan (default 0.01).
        #[serde(default = "default_replan_tolerance")]
        replan_tolerance: f64,
        /// The reward predicted where none was seen.
        default_reward: f64,
        /// Blend exploring with asking (as `mbp-doormax-blend`): a condition it cannot predict
        /// yet is explored optimistically where every reward its action gave was at least
        /// `-safe_cost`. Absent: the plain MBP-Agent.
        #[serde(default)]
        safe_cost: Option<f64>,
        /// The largest reward, for the blend's optimism (rmax / (1 - gamma)); needed with `safe_cost`.
        #[serde(default)]
        rmax: Option<f64>,
    },
}

fn default_k() -> usize {
    3
}

fn default_replan_tolerance() -> f64 {
    0.01
}

/// How the robot's MBP-Agent counts effect samples (see `help_rl::StochasticEffects::keep_counting`).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum EffectCounting {
    /// A condition's distribution is frozen after `m` samples.
    #[default]
    Frozen,
    /// Every sample is counted; the planner is refreshed at each of the first `m` and whenever an
    /// estimate moves by more than the agent's `replan_tolerance`.
    KeepCounting,
}

/// The conjunction learner of a `lock-conjunction` agent (see `help_rl::ConjunctionLearner`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum LockLearner {
    /// Mistake-bound elimination (the MBP-Agent with a teacher; alone it never sees a positive).
    Mb,
    /// KWIK enumeration through Proposition 1's adaptor, pessimistic where it does not know.
    KwikToMbp,
    /// KWIK enumeration, optimistic where it does not know (the autonomous KWIK agent).
    KwikOptimistic,
}

/// How the lock's MBP-Agent knows the tumbler flips.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum LockFlips {
    /// Read from the lock's own MDP.
    Given,
    /// Learned per (state, action).
    Learned,
}

/// The robot taxi's two learning settings (thesis section 3.4.2).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum RobotSetting {
    /// The walls' effects are given.
    WallsGiven,
    /// The walls' effects are learned.
    WallsLearned,
}

impl ExperimentConfig {
    /// The most seeds `--seeds auto` may give an arm: `max_seeds`, or four times `seeds`.
    pub fn max_seeds(&self) -> usize {
        self.max_seeds.unwrap_or(4 * self.seeds).max(self.seeds)
    }

    /// Parses a TOML document, applies `--quick` overrides (if `quick`) and then `--set` overrides.
    pub fn parse(source: &str, origin: &str, quick: bool, sets: &[String]) -> anyhow::Result<Self> {
        let mut value: toml::Value =
            toml::from_str(source).map_err(|e| bad_input(format!("{origin} is not valid TOML: {}", one_line(&e))))?;
        if quick {
            let overrides = value.get("quick").and_then(|q| q.as_table()).cloned().unwrap_or_default();
            for (key, replacement) in overrides {
                set_path(&mut value, &key, replacement).map_err(|e| bad_input(format!("{origin}: [quick] {e}")))?;
            }
        }
        for assignment in sets {
            let (key, raw) = assignment
                .split_once('=')
                .ok_or_else(|| bad_input(format!("--set {assignment:?} has no '=': write --set key=value")))?;
            set_path(&mut value, key.trim(), parse_literal(raw.trim()))
                .map_err(|e| bad_input(format!("--set {assignment}: {e}")))?;
        }
        let config: Self =
            value.try_into().map_err(|e: toml::de::Error| bad_input(format!("{origin}: {}", one_line(&e))))?;
        config.check()?;
        Ok(config)
    }

    /// Checks every value's range; the message names the key and what is allowed.
    pub fn check(&self) -> anyhow::Result<()> {
        let name = &self.name;
        if self.seeds == 0 {
            return Err(bad_input(format!("{name}: seeds = 0: use at least 1 seed")));
        }
        if let Some(max) = self.max_seeds {
            if max < self.seeds {
                return Err(bad_input(format!(
                    "{name}: max_seeds = {max} is below seeds = {}: --seeds auto only adds seeds; set max_seeds to at \
                     least seeds",
                    self.seeds
                )));
            }
        }
        if self.kind != StudyKind::Apprenticeship {
            if let Some(arm) = self.arms.iter().find(|a| a.epsilon.is_some()) {
                return Err(bad_input(format!(
                    "{name}: arm {:?}: an arm's own epsilon is for apprenticeship experiments; set protocol.epsilon",
                    arm.name
                )));
            }
            if let Some(arm) = self.arms.iter().find(|a| a.max_agent_steps.is_some()) {
                return Err(bad_input(format!(
                    "{name}: arm {:?}: an arm's own max_agent_steps is for apprenticeship experiments; set \
                     protocol.max_agent_steps",
                    arm.name
                )));
            }
        }
        match self.kind {
            StudyKind::Apprenticeship | StudyKind::Lock => {
                let domain = self.domain.as_ref().ok_or_else(|| bad_input(format!("{name}: missing [domain]")))?;
                if !(0.0..=1.0).contains(&domain.gamma) {
                    return Err(bad_input(format!(
                        "{name}: domain.gamma = {} is not a discount factor: use a value in [0, 1]",
                        domain.gamma
                    )));
                }
                let protocol =
                    self.protocol.as_ref().ok_or_else(|| bad_input(format!("{name}: missing [protocol]")))?;
                for (key, value) in [
                    ("horizon", protocol.horizon),
                    ("max_agent_steps", protocol.max_agent_steps),
                    ("max_episodes", protocol.max_episodes),
                ] {
                    if value == 0 {
                        return Err(bad_input(format!("{name}: protocol.{key} = 0: use at least 1")));
                    }
                }
                if protocol.curve_points < 2 {
                    return Err(bad_input(format!("{name}: protocol.curve_points must be at least 2")));
                }
                if !(protocol.epsilon.is_finite() && protocol.epsilon >= 0.0) {
                    return Err(bad_input(format!(
                        "{name}: protocol.epsilon = {} is invalid: use a finite number >= 0",
                        protocol.epsilon
                    )));
                }
                if self.arms.is_empty() {
                    return Err(bad_input(format!("{name}: no [[arms]]: add at least one arm")));
                }
                for arm in &self.arms {
                    check_agent(name, &arm.name, &arm.agent)?;
                    if let TeacherConfig::Noisy { p: value } | TeacherConfig::WrongActions { fraction: value } =
                        arm.teacher
                    {
                        if !(0.0..=1.0).contains(&value) {
                            let field =
                                if matches!(arm.teacher, TeacherConfig::Noisy { .. }) { "p" } else { "fraction" };
                            return Err(bad_input(format!(
                                "{name}: arm {:?}: teacher.{field} = {value}: use a value in [0, 1]",
                                arm.name
                            )));
                        }
                    }
                    if let Some(epsilon) = arm.epsilon {
                        if !(epsilon.is_finite() && epsilon >= 0.0) {
                            return Err(bad_input(format!(
                                "{name}: arm {:?}: epsilon = {epsilon} is invalid: use a finite number >= 0",
                                arm.name
                            )));
                        }
                    }
                    if arm.max_agent_steps == Some(0) {
                        return Err(bad_input(format!(
                            "{name}: arm {:?}: max_agent_steps = 0: give the arm at least one step",
                            arm.name
                        )));
                    }
                    if let Some(domain) = &arm.domain {
                        if !(0.0..=1.0).contains(&domain.gamma) {
                            return Err(bad_input(format!(
                                "{name}: arm {:?}: domain.gamma = {} is not a discount factor: use a value in [0, 1]",
                                arm.name, domain.gamma
                            )));
                        }
                    }
                    if arm.group.is_some() != arm.x.is_some() {
                        return Err(bad_input(format!(
                            "{name}: arm {:?}: give both group and x (for the scaling figure) or neither",
                            arm.name
                        )));
                    }
                }
            }
            StudyKind::Instruction => {
                let section =
                    self.instruction.as_ref().ok_or_else(|| bad_input(format!("{name}: missing [instruction]")))?;
                let domain = self.domain.as_ref().ok_or_else(|| bad_input(format!("{name}: missing [domain]")))?;
                if !(0.0..1.0).contains(&domain.gamma) {
                    return Err(bad_input(format!(
                        "{name}: domain.gamma = {}: the instruction study needs a discount in [0, 1)",
                        domain.gamma
                    )));
                }
                for (key, value) in [
                    ("max_steps", section.max_steps),
                    ("horizon", section.horizon),
                    ("check_every", section.check_every),
                ] {
                    if value == 0 {
                        return Err(bad_input(format!("{name}: instruction.{key} = 0: use at least 1")));
                    }
                }
                if section.effort_axis == Some(0) {
                    return Err(bad_input(format!("{name}: instruction.effort_axis must be at least 1")));
                }
                if let Some(e) = section.sensitivity_epsilon.filter(|e| !(e.is_finite() && *e >= 0.0)) {
                    return Err(bad_input(format!(
                        "{name}: instruction.sensitivity_epsilon = {e}: use a finite number >= 0"
                    )));
                }
                if section.stable_window.is_some_and(|w| w > section.max_steps) {
                    return Err(bad_input(format!(
                        "{name}: instruction.stable_window is longer than max_steps: no seed could reach the optimum"
                    )));
                }
                if !(section.epsilon.is_finite() && section.epsilon >= 0.0) {
                    return Err(bad_input(format!(
                        "{name}: instruction.epsilon = {}: use a finite number >= 0",
                        section.epsilon
                    )));
                }
                if self.arms.is_empty() {
                    return Err(bad_input(format!("{name}: no [[arms]]: add at least one arm")));
                }
                for arm in &self.arms {
                    check_agent(name, &arm.name, &arm.agent)?;
                    if arm.interaction_budget == Some(0) {
                        return Err(bad_input(format!(
                            "{name}: arm {:?}: interaction_budget = 0: allow at least 1 interaction, or remove the key",
                            arm.name
                        )));
                    }
                    let asks = matches!(
                        arm.instructor,
                        InstructorConfig::Motivational { .. } | InstructorConfig::Directive { .. }
                    );
                    if arm.initiative == Initiative::TeacherChoosesStart {
                        return Err(bad_input(format!(
                            "{name}: arm {:?}: initiative = \"teacher-chooses-start\" is for apprenticeship; an instruction arm takes \"instructor\" or \"agent\"",
                            arm.name
                        )));
                    }
                    if arm.initiative == Initiative::Agent && !asks {
                        return Err(bad_input(format!(
                            "{name}: arm {:?}: initiative = \"agent\" needs a motivational or directive instructor to ask",
                            arm.name
                        )));
                    }
                }
            }
            StudyKind::Demonstration => {
                if self.demonstration.is_none() {
                    return Err(bad_input(format!("{name}: missing [demonstration]")));
                }
            }
        }
        let mut names: Vec<&str> = self.arms.iter().map(|a| a.name.as_str()).collect();
        names.sort_unstable();
        if let Some(w) = names.windows(2).find(|w| w[0] == w[1]) {
            return Err(bad_input(format!("{name}: two arms are named {:?}: give each a different name", w[0])));
        }
        Ok(())
    }
}

fn default_epsilon_decay() -> f64 {
    1.0
}

fn check_agent(experiment: &str, arm: &str, agent: &AgentConfig) -> anyhow::Result<()> {
    let problem = match *agent {
        AgentConfig::QLearning { alpha, epsilon, q_init, .. } => {
            if !(alpha > 0.0 && alpha <= 1.0) {
                Some(format!("agent.alpha = {alpha}: use a learning rate in (0, 1]"))
            } else if !(0.0..=1.0).contains(&epsilon) {
                Some(format!("agent.epsilon = {epsilon}: use an exploration probability in [0, 1]"))
            } else if !q_init.is_finite() {
                Some(format!("agent.q_init = {q_init}: use a finite number"))
            } else {
                None
            }
        }
        AgentConfig::Doormax { rmax, k } => {
            if !(rmax.is_finite() && rmax > 0.0) {
                Some(format!("agent.rmax = {rmax}: use the largest reward, a positive number"))
            } else if k == 0 {
                Some("agent.k = 0: allow at least 1 effect hypothesis".to_string())
            } else {
                None
            }
        }
        AgentConfig::MbpDoormax { default_reward }
        | AgentConfig::MbpDoormaxThesis { default_reward }
        | AgentConfig::MbpLock { default_reward, .. } => (!default_reward.is_finite())
            .then(|| format!("agent.default_reward = {default_reward}: use a finite number")),
        AgentConfig::MbpDoormaxBlend { default_reward, safe_cost, rmax } => {
            if !default_reward.is_finite() {
                Some(format!("agent.default_reward = {default_reward}: use a finite number"))
            } else if !(safe_cost.is_finite() && safe_cost >= 0.0) {
                Some(format!("agent.safe_cost = {safe_cost}: use a cost of at least 0"))
            } else if !(rmax.is_finite() && rmax > 0.0) {
                Some(format!("agent.rmax = {rmax}: use the largest reward, a positive number"))
            } else {
                None
            }
        }
        AgentConfig::MbpRobot { m, default_reward, safe_cost, rmax, .. } => {
            if m == 0 {
                Some("agent.m = 0: a condition needs at least 1 sample".to_string())
            } else if safe_cost.is_some_and(|c| !(c.is_finite() && c >= 0.0)) {
                Some("agent.safe_cost: use a cost of at least 0".to_string())
            } else if safe_cost.is_some() && !rmax.is_some_and(|r| r.is_finite() && r > 0.0) {
                Some("agent.safe_cost needs agent.rmax, the largest reward (a positive number)".to_string())
            } else if !default_reward.is_finite() {
                Some(format!("agent.default_reward = {default_reward}: use a finite number"))
            } else {
                None
            }
        }
        AgentConfig::LockConjunction { safe_cost, .. } => safe_cost
            .filter(|c| !(c.is_finite() && *c >= 0.0))
            .map(|c| format!("agent.safe_cost = {c}: use a cost of at least 0")),
        AgentConfig::Rmax { m, rmax } | AgentConfig::FactoredRmax { m, rmax } => {
            if m == 0 {
                Some("agent.m = 0: a pair (or DBN entry) needs at least 1 visit to become known".to_string())
            } else if !(rmax.is_finite() && rmax > 0.0) {
                Some(format!("agent.rmax = {rmax}: use the largest reward, a positive number"))
            } else {
                None
            }
        }
    };
    match problem {
        Some(p) => Err(bad_input(format!("{experiment}: arm {arm:?}: {p}"))),
        None => Ok(()),
    }
}

/// A TOML error's message on one line.
fn one_line(error: &dyn std::fmt::Display) -> String {
    error.to_string().split_whitespace().collect::<Vec<_>>().join(" ")
}

/// Reads a `--set` value as a TOML literal (number, boolean, string, array), or else as a string.
fn parse_literal(raw: &str) -> toml::Value {
    toml::from_str::<toml::Table>(&format!("v = {raw}"))
        .ok()
        .and_then(|mut t| t.remove("v"))
        .unwrap_or_else(|| toml::Value::String(raw.to_string()))
}

/// Sets a dotted key; inside an array of tables a path element selects the table whose `name`
/// equals it (or the element at that index).
fn set_path(root: &mut toml::Value, path: &str, replacement: toml::Value) -> Result<(), String> {
    let parts: Vec<&str> = path.split('.').collect();
    if parts.iter().any(|p| p.is_empty()) {
        return Err(format!("{path:?} is not a dotted key such as protocol.horizon"));
    }
    let mut node = root;
    for (i, part) in parts.iter().enumerate() {
        let last = i + 1 == parts.len();
        node = match node {
            toml::Value::Table(table) => {
                if last {
                    table.insert((*part).to_string(), replacement);
                    return Ok(());
                }
                table.entry((*part).to_string()).or_insert_with(|| toml::Value::Table(toml::Table::new()))
            }
            toml::Value::Array(items) => {
                let position = items
                    .iter()
                    .position(|item| item.get("name").and_then(|n| n.as_str()) == Some(part))
                    .or_else(|| part.parse::<usize>().ok().filter(|&k| k < items.len()))
                    .ok_or_else(|| format!("no element named {part:?} in {}", parts[..i].join(".")))?;
                if last {
                    items[position] = replacement;
                    return Ok(());
                }
                &mut items[position]
            }
            _ => return Err(format!("{} is not a table", parts[..i].join("."))),
        };
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::bad_input::is_bad_input;

    const EXAMPLE: &str = r#"
name = "t"
title = "T"
description = "d"
kind = "apprenticeship"
seeds = 3
[domain]
name = "taxi"
gamma = 0.95
[protocol]
horizon = 100
max_agent_steps = 1000
max_episodes = 100
epsilon = 0.01
[[arms]]
name = "q"
agent = { type = "q-learning", alpha = 0.1, epsilon = 0.1 }
[[arms]]
name = "r"
agent = { type = "rmax", m = 1, rmax = 20.0 }
[quick]
seeds = 1
"protocol.max_agent_steps" = 10
"#;

    #[test]
    fn overrides_apply_in_order_quick_then_set() {
        let c =
            ExperimentConfig::parse(EXAMPLE, "t.toml", true, &["seeds=2".into(), "arms.r.agent.m=5".into()]).unwrap();
        assert_eq!(c.seeds, 2);
        assert_eq!(c.protocol.as_ref().unwrap().max_agent_steps, 10);
        assert!(matches!(c.arms[1].agent, AgentConfig::Rmax { m: 5, .. }));
        let c = ExperimentConfig::parse(EXAMPLE, "t.toml", false, &["arms.0.agent.alpha=0.5".into()]).unwrap();
        assert!(matches!(c.arms[0].agent, AgentConfig::QLearning { alpha, .. } if alpha == 0.5));
    }

    fn error_of(sets: &[&str]) -> String {
        let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
        let err = ExperimentConfig::parse(EXAMPLE, "t.toml", false, &sets).unwrap_err();
        assert!(is_bad_input(&err));
        err.to_string()
    }

    #[test]
    fn out_of_range_values_are_bad_input_naming_the_key() {
        assert!(error_of(&["domain.gamma=1.5"]).contains("domain.gamma = 1.5"));
        assert!(error_of(&["seeds=0"]).contains("seeds = 0"));
        assert!(error_of(&["arms.q.agent.epsilon=-0.1"]).contains("agent.epsilon = -0.1"));
        assert!(error_of(&["protocol.epsilon=-1"]).contains("protocol.epsilon"));
        assert!(error_of(&["arms.r.agent.m=0"]).contains("agent.m = 0"));
        assert!(error_of(&["protocol.horizon=0"]).contains("protocol.horizon = 0"));
    }

    #[test]
    fn an_arms_own_epsilon_and_a_flawed_teacher_are_checked() {
        let c = ExperimentConfig::parse(EXAMPLE, "t.toml", false, &["arms.q.epsilon=0.2".into()]).unwrap();
        assert_eq!((c.arms[0].epsilon, c.arms[1].epsilon), (Some(0.2), None));
        assert!(error_of(&["arms.q.epsilon=-0.2"]).contains("epsilon = -0.2"));
        let flawed = EXAMPLE.replace(
            "agent = { type = \"rmax\", m = 1, rmax = 20.0 }",
            "agent = { type = \"rmax\", m = 1, rmax = 20.0 }\nteacher = { type = \"wrong-actions\", fraction = 0.3 }",
        );
        let c = ExperimentConfig::parse(&flawed, "t.toml", false, &[]).unwrap();
        assert!(matches!(c.arms[1].teacher, TeacherConfig::WrongActions { fraction } if fraction == 0.3));
        let err =
            ExperimentConfig::parse(&flawed, "t.toml", false, &["arms.r.teacher.fraction=1.5".into()]).unwrap_err();
        assert!(err.to_string().contains("teacher.fraction = 1.5"), "{err}");
        // Other kinds judge at their own section's epsilon.
        let err =
            ExperimentConfig::parse(INSTRUCTION, "h.toml", false, &["arms.plain.epsilon=0.1".into()]).unwrap_err();
        assert!(err.to_string().contains("apprenticeship experiments"), "{err}");
        // So does an arm's own budget.
        let err = ExperimentConfig::parse(INSTRUCTION, "h.toml", false, &["arms.plain.max_agent_steps=10".into()])
            .unwrap_err();
        assert!(err.to_string().contains("own max_agent_steps is for apprenticeship"), "{err}");
    }

    const INSTRUCTION: &str = r#"
name = "h"
title = "H"
description = "d"
kind = "instruction"
seeds = 2
[domain]
name = "highway"
gamma = 0.95
n_cars = 2
[instruction]
max_steps = 1000
horizon = 100
check_every = 50
epsilon = 0.001
[[arms]]
name = "plain"
agent = { type = "rmax", m = 1, rmax = 1.0 }
instructor = { type = "directive" }
[[arms]]
name = "negatives"
agent = { type = "rmax", m = 1, rmax = 1.0 }
instructor = { type = "directive", show_negative = 5 }
"#;

    #[test]
    fn a_directive_instructor_shows_negatives_only_when_asked() {
        let c = ExperimentConfig::parse(INSTRUCTION, "h.toml", false, &[]).unwrap();
        assert!(matches!(c.arms[0].instructor, InstructorConfig::Directive { show_negative: 0, .. }));
        assert!(matches!(c.arms[1].instructor, InstructorConfig::Directive { show_negative: 5, .. }));
        let c =
            ExperimentConfig::parse(INSTRUCTION, "h.toml", false, &["arms.plain.instructor.show_negative=20".into()])
                .unwrap();
        assert!(matches!(c.arms[0].instructor, InstructorConfig::Directive { show_negative: 20, .. }));
        let bad = ["arms.plain.instructor.show_negative=-1".to_string()];
        assert!(is_bad_input(&ExperimentConfig::parse(INSTRUCTION, "h.toml", false, &bad).unwrap_err()));
        // Only the directive instructor has the option.
        let motivational =
            INSTRUCTION.replace("type = \"directive\", show_negative", "type = \"motivational\", show_negative");
        let err = ExperimentConfig::parse(&motivational, "h.toml", false, &[]).unwrap_err();
        assert!(err.to_string().contains("show_negative"), "{err}");
    }

    #[test]
    fn malformed_and_unknown_input_is_bad_input() {
        assert!(error_of(&["noequals"]).contains("no '='"));
        assert!(error_of(&["arms.zz.agent.m=1"]).contains("no element named"));
        assert!(error_of(&["protocol.horizont=3"]).contains("unknown field"));
        let err = ExperimentConfig::parse("name = ", "bad.toml", false, &[]).unwrap_err();
        assert!(is_bad_input(&err) && err.to_string().contains("bad.toml is not valid TOML"));
        let dup = EXAMPLE.replace("name = \"r\"", "name = \"q\"");
        assert!(ExperimentConfig::parse(&dup, "t", false, &[]).unwrap_err().to_string().contains("two arms"));
    }
}
