//! The simulated teacher of the apprenticeship protocol (thesis section 3.2.1), and a scripted
//! policy teacher for tests.
//!
//! [`SimulatedTeacher`] knows the true [`TabularMdp`]. Its policy piT is the optimal one by
//! default (value iteration, greedy with the lowest action index winning ties), or a fixed
//! policy given to it; either can be made noisy: with probability `p` it takes an action drawn
//! uniformly from all actions, when it demonstrates and in its values alike. After each episode
//! it looks for a step with `Q^piT(s_t, a_t) < Q^piT(s_t, piT(s_t)) - epsilon` (the thesis's test
//! of value; for a noisy teacher Q is the mixed policy's and `piT(s_t)` its base action) and, if
//! there is one, runs piT in the environment from the episode's start `s0` for at most
//! `horizon` steps or until the episode ends: the trace obeys the dynamics because
//! [`Environment::step`] made it. [`PolicyTeacher`] demonstrates a given policy on a simple rule,
//! without a model. Neighbours: `evaluation` (values of the noisy policy), `error`.

mod error;
mod evaluation;
mod scripted;
#[cfg(test)]
mod tests;

pub use error::TeacherError;
pub use evaluation::{evaluate_mixed_policy, EvaluationLimits};
pub use scripted::{PolicyTeacher, TraceRule};

use evaluation::{check_policy, q_value};
use help_mdp::{
    greedy_policy, improper_states, value_iteration, Discount, Environment, Episode, Policy, Rng, TabularMdp, Teacher,
    Trace, TraceRequest, Transition, ValueIterationConfig, TIE_TOLERANCE,
};
use rand::Rng as _;
use std::sync::Arc;

/// How a [`SimulatedTeacher`] judges and demonstrates. `gamma`, `epsilon` and `horizon` are
/// required ([`TeacherConfig::new`]); the rest have defaults. Checked when the teacher is built.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TeacherConfig {
    /// The discount of the teacher's values (use the protocol's).
    pub gamma: Discount,
    /// The accuracy epsilon of the test of value: a step is a mistake when its Q-value is more
    /// than `epsilon` below the teacher's own action's (>= 0). Differences below
    /// [`help_mdp::TIE_TOLERANCE`] are ties, never mistakes.
    pub epsilon: f64,
    /// The most steps of a trace (usually the protocol's horizon H; >= 1).
    pub horizon: usize,
    /// The probability `p` in [0, 1] of a uniformly random action instead of piT's (default 0).
    pub noise: f64,
    /// Limits of the iterative evaluation of a noisy policy (default 1e-12, 1,000,000 sweeps).
    pub evaluation: EvaluationLimits,
    /// When it gives a trace (default: after an episode with a mistake, the test of value).
    pub when: TraceWhen,
}

/// When a [`SimulatedTeacher`] gives a trace.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum TraceWhen {
    /// After an episode in which [`SimulatedTeacher::first_mistake`] finds a mistake.
    #[default]
    OnMistake,
    /// After every episode until the agent has completed the task (ended in a terminal state)
    /// in two episodes in a row, then never again: the protocol of the thesis's robot taxi
    /// (section 3.4.2, "traces after each episode until it completed the task twice on its own").
    UntilTwoSuccesses,
}

impl TeacherConfig {
    /// A noiseless teacher with these required values.
    pub fn new(gamma: Discount, epsilon: f64, horizon: usize) -> Self {
        Self {
            gamma,
            epsilon,
            horizon,
            noise: 0.0,
            evaluation: EvaluationLimits::default(),
            when: TraceWhen::OnMistake,
        }
    }

    /// The same teacher, giving traces `when` says.
    pub fn with_traces(mut self, when: TraceWhen) -> Self {
        self.when = when;
        self
    }

    /// The same teacher, taking a uniformly random action with probability `noise`.
    pub fn with_noise(mut self, noise: f64) -> Self {
        self.noise = noise;
        self
    }

    /// Every rule, one error each.
    pub fn check(&self) -> Result<(), TeacherError> {
        if !(self.epsilon.is_finite() && self.epsilon >= 0.0) {
            return Err(TeacherError::BadEpsilon(self.epsilon));
        }
        if !(0.0..=1.0).contains(&self.noise) {
            return Err(TeacherError::BadNoise(self.noise));
        }
        if self.horizon == 0 {
            return Err(TeacherError::ZeroHorizon);
        }
        self.evaluation.check()
    }
}

/// A simulated teacher that knows the true MDP (see the module doc).
#[derive(Debug, Clone)]
pub struct SimulatedTeacher {
    n_states: usize,
    n_actions: usize,
    policy: Policy,
    config: TeacherConfig,
    /// V^piT(s).
    values: Vec<f64>,
    /// Q^piT(s, a) at `s * n_actions + a`.
    q: Vec<f64>,
    episodes_reviewed: usize,
    traces_given: usize,
    /// Episodes in a row that ended in a terminal state (for [`TraceWhen::UntilTwoSuccesses`]).
    successes_in_a_row: usize,
    /// The true MDP, to follow a policy in thought (the agent's plan, its own traces).
    mdp: Arc<TabularMdp>,
    questions_answered: usize,
    /// The (state, action) pairs this teacher has seen taken, at `s * n_actions + a`: in the
    /// episodes it reviewed or watched and in its own traces. What a person in the studio could know of
    /// what the agent has been shown; it never reads the agent's learner.
    seen: Vec<bool>,
}

/// What a [`SimulatedTeacher`] remembers of a run beyond its settings; see
/// [`SimulatedTeacher::memory`] and [`SimulatedTeacher::resume`].
#[derive(Debug, Clone, PartialEq, Default)]
pub struct TeacherMemory {
    /// Episodes reviewed so far.
    pub episodes_reviewed: usize,
    /// Traces given so far.
    pub traces_given: usize,
    /// Episodes in a row that ended in a terminal state.
    pub successes_in_a_row: usize,
    /// The agent's questions answered so far.
    pub questions_answered: usize,
    /// Whether it has seen each (state, action) pair taken, at `s * n_actions + a`.
    pub seen: Vec<bool>,
}

impl SimulatedTeacher {
    /// The optimal teacher of `mdp` (noisy if `config.noise > 0`): piT is greedy in V*, found by
    /// value iteration, with the lowest action index winning ties.
    pub fn new(mdp: &TabularMdp, config: &TeacherConfig) -> Result<Self, TeacherError> {
        config.check()?;
        let optimal = value_iteration(mdp, &ValueIterationConfig::new(config.gamma))?;
        let policy = greedy_policy(mdp, &optimal.values, config.gamma)?;
        Self::with_policy(mdp, policy, config)
    }

    /// The optimal teacher with a fixed flaw, a detour: in each state, with probability
    /// `fraction` (drawn once, in state order, from `rng`), piT takes one fixed action other than
    /// pi*'s, drawn uniformly, unless that action would make piT improper from that state (able to
    /// fail to end the episode, [`help_mdp::improper_states`]; then pi*'s is kept): a teacher who
    /// knows the task, takes it the long way round in places and still finishes it. Elsewhere
    /// pi*'s. Deterministic (noisy too if `config.noise > 0`), it judges by its own policy's
    /// Q-values: the teacher an agent can end up better than (thesis section 3.2.1).
    ///
    /// # Errors
    /// `fraction` outside [0, 1], or what [`SimulatedTeacher::with_policy`] refuses.
    pub fn with_wrong_actions(
        mdp: &TabularMdp,
        config: &TeacherConfig,
        fraction: f64,
        rng: &mut Rng,
    ) -> Result<Self, TeacherError> {
        if !(0.0..=1.0).contains(&fraction) {
            return Err(TeacherError::BadWrongFraction(fraction));
        }
        config.check()?;
        let optimal = value_iteration(mdp, &ValueIterationConfig::new(config.gamma))?;
        let mut actions = greedy_policy(mdp, &optimal.values, config.gamma)?.actions().to_vec();
        let n_actions = mdp.n_actions();
        for state in 0..mdp.n_states() {
            if n_actions < 2 || rng.gen::<f64>() >= fraction {
                continue;
            }
            // One of the other n_actions - 1 actions, uniformly.
            let best = actions[state];
            let other = rng.gen_range(0..n_actions - 1);
            actions[state] = if other >= best { other + 1 } else { other };
            if improper_states(mdp, &|s, a| actions[s] == a)[state] {
                actions[state] = best;
            }
        }
        Self::with_policy(mdp, Policy::new(actions), config)
    }

    /// A teacher following the fixed (maybe suboptimal) `policy` (noisy if `config.noise > 0`);
    /// it judges the agent by the Q-values of that policy, not by Q*.
    pub fn with_policy(mdp: &TabularMdp, policy: Policy, config: &TeacherConfig) -> Result<Self, TeacherError> {
        config.check()?;
        check_policy(mdp, &policy)?;
        let values = evaluate_mixed_policy(mdp, &policy, config.noise, config.gamma, &config.evaluation)?;
        let (n_states, n_actions) = (mdp.n_states(), mdp.n_actions());
        let gamma = config.gamma.get();
        let mut q = Vec::with_capacity(n_states * n_actions);
        for state in 0..n_states {
            for action in 0..n_actions {
                q.push(q_value(mdp, &values, gamma, state, action));
            }
        }
        Ok(Self {
            n_states,
            n_actions,
            policy,
            config: *config,
            values,
            q,
            episodes_reviewed: 0,
            traces_given: 0,
            successes_in_a_row: 0,
            mdp: Arc::new(mdp.clone()),
            questions_answered: 0,
            seen: vec![false; n_states * n_actions],
        })
    }

    /// The teacher's base policy piT (without its noise).
    pub fn policy(&self) -> &Policy {
        &self.policy
    }

    /// The configuration it was built with.
    pub fn config(&self) -> &TeacherConfig {
        &self.config
    }

    /// V^piT(s) for every state (of the noisy policy if it is noisy).
    pub fn values(&self) -> &[f64] {
        &self.values
    }

    /// Q^piT(state, action), or `None` if an index is out of range.
    pub fn q_value(&self, state: usize, action: usize) -> Option<f64> {
        (state < self.n_states && action < self.n_actions).then(|| self.q[state * self.n_actions + action])
    }

    /// How many episodes it has reviewed.
    pub fn episodes_reviewed(&self) -> usize {
        self.episodes_reviewed
    }

    /// How many traces it has given.
    pub fn traces_given(&self) -> usize {
        self.traces_given
    }

    /// What it remembers of the run so far: its counts, and the pairs it has seen taken.
    pub fn memory(&self) -> TeacherMemory {
        TeacherMemory {
            episodes_reviewed: self.episodes_reviewed,
            traces_given: self.traces_given,
            successes_in_a_row: self.successes_in_a_row,
            questions_answered: self.questions_answered,
            seen: self.seen.clone(),
        }
    }

    /// Carries on from `memory`, taken from a teacher with the same settings: it then reviews,
    /// answers and counts exactly as that one would have (Python's pickling of a used teacher).
    ///
    /// # Errors
    /// [`TeacherError::BadMemory`] if `seen` is not one flag per (state, action) pair, or the
    /// counts contradict each other (more successes in a row than episodes, more traces than
    /// episodes and questions).
    pub fn resume(&mut self, memory: TeacherMemory) -> Result<(), TeacherError> {
        let pairs = self.n_states * self.n_actions;
        if memory.seen.len() != pairs {
            return Err(TeacherError::BadMemory(format!(
                "{} seen flags for an MDP of {} states x {} actions ({pairs} pairs)",
                memory.seen.len(),
                self.n_states,
                self.n_actions
            )));
        }
        if memory.successes_in_a_row > memory.episodes_reviewed {
            return Err(TeacherError::BadMemory(format!(
                "{} successes in a row out of {} episodes reviewed",
                memory.successes_in_a_row, memory.episodes_reviewed
            )));
        }
        if memory.traces_given > memory.episodes_reviewed + memory.questions_answered {
            return Err(TeacherError::BadMemory(format!(
                "{} traces given for {} episodes reviewed and {} questions answered",
                memory.traces_given, memory.episodes_reviewed, memory.questions_answered
            )));
        }
        let TeacherMemory { episodes_reviewed, traces_given, successes_in_a_row, questions_answered, seen } = memory;
        self.episodes_reviewed = episodes_reviewed;
        self.traces_given = traces_given;
        self.successes_in_a_row = successes_in_a_row;
        self.questions_answered = questions_answered;
        self.seen = seen;
        Ok(())
    }

    /// The first step of `episode` whose action the teacher judges a mistake:
    /// `Q^piT(s_t, a_t) < Q^piT(s_t, piT(s_t)) - epsilon` (beyond the tie tolerance). Steps with
    /// out-of-range indices cannot be judged and are skipped.
    pub fn first_mistake(&self, episode: &Episode) -> Option<usize> {
        let slack = self.config.epsilon + TIE_TOLERANCE;
        episode.transitions.iter().position(|t| {
            if t.state >= self.n_states || t.action >= self.n_actions {
                return false;
            }
            let row = t.state * self.n_actions;
            let own = self.q[row + self.policy.action(t.state)];
            self.q[row + t.action] < own - slack
        })
    }

    /// Runs piT (with its noise) in `env` from `start` for at most `horizon` steps or until the
    /// episode ends. The noiseless teacher draws nothing from `rng` itself (the environment may).
    /// `start` must be a state of the MDP and `env` must have its sizes.
    pub fn demonstrate(&self, start: usize, env: &dyn Environment, rng: &mut Rng) -> Trace {
        let mut trace = Episode::new(start);
        let mut state = start;
        for _ in 0..self.config.horizon {
            let action = if self.config.noise > 0.0 && rng.gen::<f64>() < self.config.noise {
                rng.gen_range(0..self.n_actions)
            } else {
                self.policy.action(state)
            };
            let transition = env.step(state, action, rng);
            trace.transitions.push(transition);
            if transition.terminal {
                break;
            }
            state = transition.next_state;
        }
        trace
    }
}

impl SimulatedTeacher {
    /// `policy` followed from `start` in thought on the true MDP, taking the likeliest outcome of
    /// each step, for at most `horizon` steps or until the episode ends.
    pub fn plan(&self, policy: &Policy, start: usize) -> Episode {
        let mut plan = Episode::new(start);
        let mut state = start;
        for _ in 0..self.config.horizon {
            let action = policy.action(state);
            let Some(o) =
                self.mdp.outcomes(state, action).iter().max_by(|a, b| a.probability.total_cmp(&b.probability))
            else {
                break;
            };
            plan.transitions.push(Transition {
                state,
                action,
                reward: o.reward,
                next_state: o.next_state,
                terminal: o.terminal,
            });
            if o.terminal {
                break;
            }
            state = o.next_state;
        }
        plan
    }

    /// Machine teaching: of `starts`, the one whose trace (piT followed in thought) covers the
    /// most distinct (state, action) pairs the learner cannot predict; `preferred` on ties
    /// (then the lowest state), and `preferred` when no trace covers any.
    pub fn most_informative_start(
        &self,
        starts: &[usize],
        preferred: usize,
        can_predict: &dyn Fn(usize, usize) -> bool,
    ) -> usize {
        let uncovered = |start: usize| {
            let mut pairs: Vec<(usize, usize)> = self
                .plan(&self.policy, start)
                .transitions
                .iter()
                .map(|t| (t.state, t.action))
                .filter(|&(s, a)| !can_predict(s, a))
                .collect();
            pairs.sort_unstable();
            pairs.dedup();
            pairs.len()
        };
        let mut best = (uncovered(preferred), preferred);
        for &start in starts.iter().filter(|&&s| s < self.n_states && s != preferred) {
            let n = uncovered(start);
            if n > best.0 {
                best = (n, start);
            }
        }
        best.1
    }

    /// How many of the agent's questions it has answered (with a trace or not).
    pub fn questions_answered(&self) -> usize {
        self.questions_answered
    }

    /// Whether this teacher has seen `action` taken in `state` (in an episode it reviewed or a
    /// trace it gave). Panics if an index is out of range.
    pub fn has_seen(&self, state: usize, action: usize) -> bool {
        assert!(state < self.n_states && action < self.n_actions, "pair ({state}, {action}) is out of range");
        self.seen[state * self.n_actions + action]
    }

    /// Notes every pair taken in `episode` as seen.
    fn remember(&mut self, episode: &Episode) {
        for t in &episode.transitions {
            if t.state < self.n_states && t.action < self.n_actions {
                self.seen[t.state * self.n_actions + t.action] = true;
            }
        }
    }

    /// A trace from `start`, remembered as seen.
    fn give_trace(&mut self, start: usize, env: &dyn Environment, rng: &mut Rng) -> Trace {
        self.traces_given += 1;
        let trace = self.demonstrate(start, env, rng);
        self.remember(&trace);
        trace
    }
}

impl Teacher for SimulatedTeacher {
    /// Remembers the pairs the agent took in an episode it played on its own (what the studio
    /// shows a person between questions), for choosing a start.
    fn watch(&mut self, episode: &Episode) {
        self.remember(episode);
    }

    /// A trace from the episode's start when [`SimulatedTeacher::first_mistake`] finds a mistake
    /// (or, with [`TraceWhen::UntilTwoSuccesses`], after every episode until two in a row ended).
    /// `None` as well when `env` does not have the MDP's sizes or the start is out of range (the
    /// trait cannot report errors; the protocol would reject such a trace anyway).
    fn review(&mut self, episode: &Episode, env: &dyn Environment, rng: &mut Rng) -> Option<Trace> {
        self.episodes_reviewed += 1;
        if env.n_states() != self.n_states || env.n_actions() != self.n_actions || episode.start >= self.n_states {
            return None;
        }
        self.remember(episode);
        match self.config.when {
            TraceWhen::OnMistake => {
                self.first_mistake(episode)?;
            }
            TraceWhen::UntilTwoSuccesses => {
                if self.successes_in_a_row >= 2 {
                    return None;
                }
                self.successes_in_a_row = if episode.ended() { self.successes_in_a_row + 1 } else { 0 };
                if self.successes_in_a_row >= 2 {
                    return None;
                }
            }
        }
        Some(self.give_trace(episode.start, env, rng))
    }

    fn policy_value(&self, state: usize) -> Option<f64> {
        self.values.get(state).copied()
    }

    /// Declines when the agent's plan from the start (its greedy policy followed in thought on
    /// the true MDP) ends the episode with no mistake by the test of value: the agent already
    /// does as well as the teacher from there. Otherwise a trace from the question's start, or,
    /// when it may choose, from [`SimulatedTeacher::most_informative_start`] judged on what this
    /// teacher has seen ([`SimulatedTeacher::has_seen`]: the pairs of the episodes it reviewed
    /// and of its own traces), as a person in the studio would judge; it does not read the
    /// learner's `can_predict` that the question carries (no person sees it).
    fn answer(&mut self, question: &TraceRequest<'_>, env: &dyn Environment, rng: &mut Rng) -> Option<Trace> {
        self.questions_answered += 1;
        let fits = env.n_states() == self.n_states && env.n_actions() == self.n_actions;
        if !fits || question.start >= self.n_states || question.policy.actions().len() != self.n_states {
            return None;
        }
        if question.policy.actions().iter().any(|&a| a >= self.n_actions) {
            return None;
        }
        let plan = self.plan(question.policy, question.start);
        if plan.ended() && self.first_mistake(&plan).is_none() {
            return None;
        }
        let start = if question.may_choose_start {
            self.most_informative_start(question.starts, question.start, &|s, a| self.has_seen(s, a))
        } else {
            question.start
        };
        Some(self.give_trace(start, env, rng))
    }
}
