//! The two roles of the apprenticeship protocol: the learning [`Agent`] and the [`Teacher`].
//!
//! A human teacher (through the studio) and a simulated one (help-teach) implement the same
//! trait, so no algorithm can tell them apart. The protocol loop that joins them is in
//! `apprenticeship`.

use crate::{Environment, Episode, Policy, Rng, Trace, Transition};

/// A learning agent that acts, learns from its own experience and from a teacher's traces.
pub trait Agent {
    /// Chooses the action to take in `state` (it may explore).
    fn act(&mut self, state: usize, rng: &mut Rng) -> usize;

    /// Learns from one step of its own experience.
    fn observe(&mut self, transition: &Transition);

    /// Learns from a teacher's trace. Algorithm 2 of the thesis learns from every transition
    /// of the trace exactly as from its own, which is what this default does.
    fn learn_from_trace(&mut self, trace: &Trace) {
        for transition in &trace.transitions {
            self.observe(transition);
        }
    }

    /// Called when an episode ends (after the last `observe`), e.g. to decay exploration.
    fn end_episode(&mut self) {}

    /// The policy the agent would follow without exploring, one action per state; this is what
    /// is evaluated exactly on the true MDP.
    fn greedy_policy(&self) -> Policy;

    /// Whether its learner can predict the outcome of `action` in `state` (a KWIK learner's
    /// answer other than "I don't know"; an MBP learner's prediction not a default). `None`: the
    /// agent cannot say (the default).
    fn can_predict(&self, state: usize, action: usize) -> Option<bool> {
        let _ = (state, action);
        None
    }

    /// Whether it can act with confidence from `start` for at most `horizon` steps: its learner
    /// can predict every pair on the plan it would follow, and that plan ends the episode (for a
    /// pessimistic agent: reaches the goal). `None`: the agent cannot say (the default), and then
    /// it never asks for help.
    fn confident_from(&self, start: usize, horizon: usize) -> Option<bool> {
        let _ = (start, horizon);
        None
    }

    /// The outcome its own model finds likeliest for `action` in `state`, as (next state,
    /// terminal), where its learner can predict the pair. `None`: it cannot predict the pair,
    /// or cannot say (the default).
    fn likeliest_outcome(&self, state: usize, action: usize) -> Option<(usize, bool)> {
        let _ = (state, action);
        None
    }
}

/// The agent's question to its teacher in the agent-initiated protocol: it cannot act with
/// confidence from `start` and asks for a trace.
pub struct TraceRequest<'a> {
    /// The start state the agent is unsure of (the episode's start).
    pub start: usize,
    /// The agent's greedy policy now.
    pub policy: &'a Policy,
    /// Whether the teacher may give its trace from a start of its own choice, one of `starts`.
    pub may_choose_start: bool,
    /// The start states a trace may begin in when the teacher chooses.
    pub starts: &'a [usize],
    /// Whether the agent's learner can predict a (state, action) pair (`false` where it cannot
    /// say). No person in the studio sees this, and the simulated teacher does not read it; a
    /// teacher that does is an oracle, an upper bound on what choosing the start can give.
    pub can_predict: &'a dyn Fn(usize, usize) -> bool,
}

/// A teacher of the apprenticeship protocol (thesis section 3.2.1).
pub trait Teacher {
    /// Watches the agent's episode and, if it believes it can do better, returns a trace from
    /// the same start state, executed in `env` so that it obeys the dynamics.
    fn review(&mut self, episode: &Episode, env: &dyn Environment, rng: &mut Rng) -> Option<Trace>;

    /// V^piT(state) when the teacher knows the value of its own policy (a simulated teacher
    /// does, a person does not); `None` makes the protocol use the trace's own return.
    fn policy_value(&self, state: usize) -> Option<f64> {
        let _ = state;
        None
    }

    /// Whether this teacher reviews the agent's episodes at all (a person or a simulated
    /// teacher does, each review costing human effort; the absent teacher of autonomous
    /// learning does not).
    fn reviews(&self) -> bool {
        true
    }

    /// Answers the agent's question (agent-initiated protocol): a trace from `question.start`
    /// (or, if `question.may_choose_start`, from one of `question.starts`), executed in `env`,
    /// or `None` to decline. The default declines.
    fn answer(&mut self, question: &TraceRequest<'_>, env: &dyn Environment, rng: &mut Rng) -> Option<Trace> {
        let _ = (question, env, rng);
        None
    }

    /// Sees an episode the agent played on its own, with no review asked of the teacher (the
    /// agent-initiated protocols: the studio shows a person these episodes between questions).
    /// It costs no effort and gives nothing back; a simulated teacher remembers what it saw, so
    /// that it knows what a person watching the same screen would. The default ignores it.
    fn watch(&mut self, episode: &Episode) {
        let _ = episode;
    }
}

/// The absent teacher of autonomous learning: it never gives a trace.
#[derive(Debug, Clone, Copy, Default)]
pub struct NoTeacher;

impl Teacher for NoTeacher {
    fn review(&mut self, _episode: &Episode, _env: &dyn Environment, _rng: &mut Rng) -> Option<Trace> {
        None
    }

    fn reviews(&self) -> bool {
        false
    }
}
