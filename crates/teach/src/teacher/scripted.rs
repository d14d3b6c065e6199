//! A scripted teacher for tests and demonstrations: it runs a given [`Policy`] from the
//! episode's start on a simple rule, with no model of the world and so no values.
//!
//! Unlike `SimulatedTeacher` it does not judge the agent's actions; it gives a trace after
//! every episode, or after every episode that did not reach a terminal state, up to an optional
//! number of traces.

use super::TeacherError;
use help_mdp::{Environment, Episode, Policy, Rng, Teacher, Trace};

/// When a [`PolicyTeacher`] gives a trace.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum TraceRule {
    /// After every episode (default).
    #[default]
    Always,
    /// After every episode whose last step was not terminal (cut by the horizon).
    UnlessEnded,
}

/// Demonstrates a fixed policy (see the module doc).
#[derive(Debug, Clone)]
pub struct PolicyTeacher {
    policy: Policy,
    horizon: usize,
    rule: TraceRule,
    max_traces: Option<usize>,
    traces_given: usize,
}

impl PolicyTeacher {
    /// A teacher running `policy` for at most `horizon` steps (>= 1), after every episode.
    pub fn new(policy: Policy, horizon: usize) -> Result<Self, TeacherError> {
        if horizon == 0 {
            return Err(TeacherError::ZeroHorizon);
        }
        Ok(Self { policy, horizon, rule: TraceRule::Always, max_traces: None, traces_given: 0 })
    }

    /// The same teacher, giving traces by `rule`.
    pub fn with_rule(mut self, rule: TraceRule) -> Self {
        self.rule = rule;
        self
    }

    /// The same teacher, giving at most `max_traces` traces in all.
    pub fn with_max_traces(mut self, max_traces: usize) -> Self {
        self.max_traces = Some(max_traces);
        self
    }

    /// How many traces it has given.
    pub fn traces_given(&self) -> usize {
        self.traces_given
    }

    /// The policy it demonstrates.
    pub fn policy(&self) -> &Policy {
        &self.policy
    }
}

impl Teacher for PolicyTeacher {
    /// `None` when the rule says so, the trace budget is spent, or the policy does not have one
    /// in-range action per state of `env`.
    fn review(&mut self, episode: &Episode, env: &dyn Environment, rng: &mut Rng) -> Option<Trace> {
        if self.max_traces.is_some_and(|max| self.traces_given >= max) {
            return None;
        }
        if self.rule == TraceRule::UnlessEnded && episode.ended() {
            return None;
        }
        let actions = self.policy.actions();
        if actions.len() != env.n_states() || actions.iter().any(|&a| a >= env.n_actions()) {
            return None;
        }
        if episode.start >= env.n_states() {
            return None;
        }
        let mut trace = Episode::new(episode.start);
        let mut state = episode.start;
        for _ in 0..self.horizon {
            let transition = env.step(state, self.policy.action(state), rng);
            trace.transitions.push(transition);
            if transition.terminal {
                break;
            }
            state = transition.next_state;
        }
        self.traces_given += 1;
        Some(trace)
    }
}
