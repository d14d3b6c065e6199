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
}

/// The absent teacher of autonomous learning: it never gives a trace.
#[derive(Debug, Clone, Copy, Default)]
pub struct NoTeacher;

impl Teacher for NoTeacher {
    fn review(&mut self, _episode: &Episode, _env: &dyn Environment, _rng: &mut Rng) -> Option<Trace> {
        None
    }
}
