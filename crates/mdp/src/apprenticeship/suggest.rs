//! The agent's own suggestion of where a trace should start (the agent asks, the teacher may
//! choose the start: [`super::Initiative::AgentTeacherChoosesStart`]).
//!
//! The agent knows only its own model, so it scores a start by what its own greedy plan from
//! there would meet: it follows its greedy policy in its own model (the likeliest outcome of each
//! step, [`Agent::likeliest_outcome`]) until the plan takes a pair its model cannot predict, ends
//! the episode, comes back to a state or runs out of `horizon` steps, and counts, at every state
//! the plan stands in, the actions its learner cannot predict there ([`Agent::can_predict`]):
//! a trace through those states is where it would learn most. The suggestion is the start with
//! the highest count; ties go to the start the agent asked about, then to the lowest index. (A
//! simulated teacher choosing starts does the same with the optimal trace it knows,
//! `help-teach`'s machine teacher; the agent has no such trace, only its plan.)

use crate::{Agent, Policy};

/// A start the agent suggests, and its score.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct StartSuggestion {
    /// The suggested start state.
    pub start: usize,
    /// The pairs its learner cannot predict that its greedy plan from there meets.
    pub unknown_pairs: usize,
    /// The same count from the start the agent asked about.
    pub unknown_pairs_from_asked: usize,
}

/// The pairs (state, action) the agent's learner cannot predict at the states its greedy plan
/// from `start` stands in, followed in its own model for at most `horizon` steps (module doc).
/// An agent that cannot say whether it predicts a pair counts none.
pub fn unknown_pairs_on_plan(agent: &dyn Agent, start: usize, horizon: usize, n_actions: usize) -> usize {
    on_plan(agent, &agent.greedy_policy(), start, horizon, n_actions)
}

fn on_plan(agent: &dyn Agent, policy: &Policy, start: usize, horizon: usize, n_actions: usize) -> usize {
    let mut seen = Vec::new();
    let mut state = start;
    let mut unknown = 0;
    for _ in 0..horizon.max(1) {
        if seen.contains(&state) {
            break;
        }
        seen.push(state);
        unknown += (0..n_actions).filter(|&a| agent.can_predict(state, a) == Some(false)).count();
        let Some(action) = policy.actions().get(state).copied() else { break };
        match agent.likeliest_outcome(state, action) {
            Some((next, false)) => state = next,
            _ => break,
        }
    }
    unknown
}

/// The start, among `starts`, the agent suggests for a trace after asking about `asked`: the one
/// whose greedy plan meets the most pairs its learner cannot predict ([`unknown_pairs_on_plan`]);
/// ties go to `asked` (also when `starts` is empty or holds nothing better), then to the lowest
/// index.
pub fn suggest_start(
    agent: &dyn Agent,
    starts: &[usize],
    asked: usize,
    horizon: usize,
    n_actions: usize,
) -> StartSuggestion {
    let policy = agent.greedy_policy();
    let from_asked = on_plan(agent, &policy, asked, horizon, n_actions);
    let mut best = StartSuggestion { start: asked, unknown_pairs: from_asked, unknown_pairs_from_asked: from_asked };
    for &start in starts {
        let unknown = on_plan(agent, &policy, start, horizon, n_actions);
        if unknown > best.unknown_pairs || (unknown == best.unknown_pairs && start < best.start && best.start != asked)
        {
            best.start = start;
            best.unknown_pairs = unknown;
        }
    }
    best
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{Rng, Transition};

    /// A chain 0 -> 1 -> 2 -> 3 (terminal) under action 0 (action 1 stays); it knows the pairs
    /// `known`, and its model predicts the chain's steps for them.
    struct Chain {
        known: Vec<(usize, usize)>,
    }

    impl Agent for Chain {
        fn act(&mut self, _state: usize, _rng: &mut Rng) -> usize {
            0
        }
        fn observe(&mut self, _t: &Transition) {}
        fn greedy_policy(&self) -> Policy {
            Policy::new(vec![0; 5])
        }
        fn can_predict(&self, state: usize, action: usize) -> Option<bool> {
            Some(self.known.contains(&(state, action)))
        }
        fn likeliest_outcome(&self, state: usize, action: usize) -> Option<(usize, bool)> {
            let known = self.known.contains(&(state, action));
            known.then_some(if action == 0 { (state + 1, state + 1 == 3) } else { (state, false) })
        }
    }

    #[test]
    fn the_plan_counts_the_unknown_actions_of_every_state_it_stands_in() {
        // From 0 the plan knows 0 -> 1 -> 2 and stops at the unknown (2, 0): states 0, 1, 2
        // stand on it, with 1 + 1 + 2 unknown actions.
        let agent = Chain { known: vec![(0, 0), (1, 0)] };
        assert_eq!(unknown_pairs_on_plan(&agent, 0, 10, 2), 4);
        assert_eq!(unknown_pairs_on_plan(&agent, 1, 10, 2), 3);
        assert_eq!(unknown_pairs_on_plan(&agent, 0, 1, 2), 1, "the horizon cuts the plan");
        // A terminal step ends the plan: the terminal state is not stood in.
        let agent = Chain { known: vec![(2, 0), (2, 1)] };
        assert_eq!(unknown_pairs_on_plan(&agent, 2, 10, 2), 0);
    }

    #[test]
    fn the_suggestion_is_the_start_that_meets_most_and_ties_go_to_the_asked_start() {
        let agent = Chain { known: vec![(0, 0), (1, 0)] };
        let s = suggest_start(&agent, &[0, 1, 2, 4], 4, 10, 2);
        assert_eq!(s, StartSuggestion { start: 0, unknown_pairs: 4, unknown_pairs_from_asked: 2 });
        // Nothing known: every start meets its own two unknown actions; the asked one stays.
        let agent = Chain { known: vec![] };
        assert_eq!(suggest_start(&agent, &[0, 1, 2], 2, 10, 2).start, 2);
        assert_eq!(suggest_start(&agent, &[], 2, 10, 2).start, 2, "no starts: the asked one");
        // Only a start that meets more than the asked one wins over it.
        let agent = Chain { known: vec![(2, 0), (2, 1), (0, 0), (1, 0), (1, 1)] };
        let s = suggest_start(&agent, &[2, 0, 1], 2, 10, 2);
        assert_eq!((s.start, s.unknown_pairs, s.unknown_pairs_from_asked), (0, 1, 0));
    }
}
