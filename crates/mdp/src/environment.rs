//! What an agent acts in: the [`Environment`] trait, its [`Transition`]s, and the [`Episode`]s
//! and [`Trace`]s made of them.
//!
//! Environments are pure: a step depends only on the state, the action and the random number
//! generator handed in, so a teacher's trace from `s0` obeys the same dynamics as the agent's
//! episode. [`TabularEnvironment`] runs any [`TabularMdp`] as an environment.

use crate::{MdpError, TabularMdp};
use rand::Rng as _;

/// The random number generator every HELP component takes (seeded, never global).
pub type Rng = rand_chacha::ChaCha8Rng;

/// One step of experience: `state --action--> next_state` with `reward`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Transition {
    /// The state the action was taken in.
    pub state: usize,
    /// The action taken.
    pub action: usize,
    /// The reward received.
    pub reward: f64,
    /// The state reached.
    pub next_state: usize,
    /// Whether the episode ended with this step.
    pub terminal: bool,
}

/// A world an agent can act in, with states and actions numbered from 0.
pub trait Environment {
    /// Number of states (the size of the state index space).
    fn n_states(&self) -> usize;
    /// Number of actions.
    fn n_actions(&self) -> usize;
    /// Draws a start state.
    fn reset(&self, rng: &mut Rng) -> usize;
    /// Takes `action` in `state`. Indices must be in range; callers validate untrusted input
    /// with [`Environment::check`] first.
    fn step(&self, state: usize, action: usize, rng: &mut Rng) -> Transition;
    /// A short name for each action, for renders and exports.
    fn action_name(&self, action: usize) -> String {
        format!("a{action}")
    }
    /// An error unless `state` and `action` are in range.
    fn check(&self, state: usize, action: usize) -> Result<(), MdpError> {
        if state >= self.n_states() {
            return Err(MdpError::StateOutOfRange { state, n_states: self.n_states() });
        }
        if action >= self.n_actions() {
            return Err(MdpError::ActionOutOfRange { action, n_actions: self.n_actions() });
        }
        Ok(())
    }
}

/// A sequence of transitions from a start state, as the agent (or the teacher) executed it.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Episode {
    /// The state the episode started in (`s0`).
    pub start: usize,
    /// The steps, in order; each one's `state` is the previous one's `next_state`.
    pub transitions: Vec<Transition>,
}

/// A teacher's demonstration from the agent's start state: the thesis's
/// tau = (s0, a0, r0), ..., (s_g, r_g) (section 3.2.1). It has the same shape as an
/// [`Episode`] because it is one: the teacher executed it in the environment.
pub type Trace = Episode;

impl Episode {
    /// An empty episode starting in `start`.
    pub fn new(start: usize) -> Self {
        Self { start, transitions: Vec::new() }
    }

    /// Number of steps.
    pub fn len(&self) -> usize {
        self.transitions.len()
    }

    /// Whether no step was taken.
    pub fn is_empty(&self) -> bool {
        self.transitions.is_empty()
    }

    /// Whether the last step ended the episode.
    pub fn ended(&self) -> bool {
        self.transitions.last().is_some_and(|t| t.terminal)
    }

    /// The discounted return `sum_t gamma^t r_t`.
    pub fn discounted_return(&self, gamma: f64) -> f64 {
        let mut weight = 1.0;
        let mut total = 0.0;
        for t in &self.transitions {
            total += weight * t.reward;
            weight *= gamma;
        }
        total
    }

    /// The undiscounted return.
    pub fn total_reward(&self) -> f64 {
        self.transitions.iter().map(|t| t.reward).sum()
    }

    /// An error unless the steps chain (each starts where the previous ended) from `start`,
    /// and nothing follows a terminal step.
    pub fn check_chain(&self) -> Result<(), MdpError> {
        let mut expected = self.start;
        for (i, t) in self.transitions.iter().enumerate() {
            if t.state != expected {
                return Err(MdpError::BadParameter {
                    name: "trace step",
                    value: format!("{i} starts in state {} but the previous step ended in {expected}", t.state),
                    expected: "a trace whose steps follow one another",
                });
            }
            if t.terminal && i + 1 != self.transitions.len() {
                return Err(MdpError::BadParameter {
                    name: "trace step",
                    value: format!("{i} is terminal but more steps follow"),
                    expected: "a trace that ends at its terminal step",
                });
            }
            expected = t.next_state;
        }
        Ok(())
    }
}

/// Any [`TabularMdp`] as an environment: starts drawn from its start distribution, outcomes
/// drawn with their probabilities.
#[derive(Debug, Clone)]
pub struct TabularEnvironment {
    mdp: TabularMdp,
}

impl TabularEnvironment {
    /// Wraps a checked MDP.
    pub fn new(mdp: TabularMdp) -> Self {
        Self { mdp }
    }

    /// The MDP being run.
    pub fn mdp(&self) -> &TabularMdp {
        &self.mdp
    }
}

impl Environment for TabularEnvironment {
    fn n_states(&self) -> usize {
        self.mdp.n_states()
    }

    fn n_actions(&self) -> usize {
        self.mdp.n_actions()
    }

    fn reset(&self, rng: &mut Rng) -> usize {
        let start = self.mdp.start_distribution();
        let mut u: f64 = rng.gen();
        for &(state, p) in start {
            if u < p {
                return state;
            }
            u -= p;
        }
        start[start.len() - 1].0
    }

    fn step(&self, state: usize, action: usize, rng: &mut Rng) -> Transition {
        let outcomes = self.mdp.outcomes(state, action);
        let chosen = if outcomes.len() == 1 {
            outcomes[0]
        } else {
            let mut u: f64 = rng.gen();
            let mut pick = outcomes[outcomes.len() - 1];
            for o in outcomes {
                if u < o.probability {
                    pick = *o;
                    break;
                }
                u -= o.probability;
            }
            pick
        };
        Transition { state, action, reward: chosen.reward, next_state: chosen.next_state, terminal: chosen.terminal }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{rng_from_seed, TabularMdpBuilder};

    #[test]
    fn sampled_outcomes_follow_their_probabilities() {
        let mut b = TabularMdpBuilder::new(2, 1);
        b.outcome(0, 0, 0.25, 0, 0.0, false).unwrap();
        b.outcome(0, 0, 0.75, 1, 1.0, false).unwrap();
        b.outcome(1, 0, 1.0, 1, 0.0, true).unwrap();
        b.start(0, 0.5).start(1, 0.5);
        let env = TabularEnvironment::new(b.build().unwrap());
        let mut rng = rng_from_seed(7);
        let n = 20_000;
        let to_one = (0..n).filter(|_| env.step(0, 0, &mut rng).next_state == 1).count();
        let frac = to_one as f64 / n as f64;
        assert!((frac - 0.75).abs() < 0.02, "{frac}");
        let starts_in_one = (0..n).filter(|_| env.reset(&mut rng) == 1).count() as f64 / n as f64;
        assert!((starts_in_one - 0.5).abs() < 0.02);
    }

    #[test]
    fn broken_chains_are_reported() {
        let t = |state, next_state, terminal| Transition { state, action: 0, reward: 0.0, next_state, terminal };
        let ok = Episode { start: 0, transitions: vec![t(0, 1, false), t(1, 2, true)] };
        assert!(ok.check_chain().is_ok());
        let gap = Episode { start: 0, transitions: vec![t(0, 1, false), t(2, 3, false)] };
        assert!(gap.check_chain().is_err());
        let after_end = Episode { start: 0, transitions: vec![t(0, 1, true), t(1, 2, false)] };
        assert!(after_end.check_chain().is_err());
        assert!(Episode { start: 5, transitions: vec![t(0, 1, false)] }.check_chain().is_err());
    }

    #[test]
    fn returns_are_discounted() {
        let t = |reward| Transition { state: 0, action: 0, reward, next_state: 0, terminal: false };
        let e = Episode { start: 0, transitions: vec![t(1.0), t(2.0), t(4.0)] };
        assert_eq!(e.total_reward(), 7.0);
        assert!((e.discounted_return(0.5) - (1.0 + 1.0 + 1.0)).abs() < 1e-12);
    }
}
