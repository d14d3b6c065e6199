//! Combination-lock agents that plan in closed form, for locks too large to tabulate (thesis
//! sections 3.3.2 and 3.3.3): the flips are known, so the only thing to learn is the unlock
//! condition, a conjunction over the tumbler bits, and every plan is "flip the tumblers that
//! violate a target conjunction (lowest index first), then unlock".
//!
//! - [`ConjunctionLearner::Mb`]: the MBP-Agent with the mistake-bound [`MbConjunction`] through
//!   [`MbToMbp`]; its target is the kept conjunction once satisfiable (one positive example).
//! - [`ConjunctionLearner::KwikToMbp`]: the MBP-Agent with the KWIK [`KwikConjunctions`]
//!   through [`KwikToMbp`] (default "unlock fails", Proposition 1): it believes unlock works
//!   where every surviving hypothesis holds, i.e. where the union of their literals holds.
//! - [`ConjunctionLearner::KwikOptimistic`]: the autonomous KWIK agent: where its learner says
//!   "I don't know" it assumes the unlock works (R-Max's optimism), so its target from a state
//!   is the surviving hypothesis with the fewest violated literals there.
//!
//! A learner without a target (nothing believed to open the lock) is indifferent between all
//! actions and picks one uniformly at random. An agent's greedy policy is optimal from every
//! start exactly when [`LockAgent::knows`] the combination, in closed form (see its doc).

use crate::conjunction::{full_mask, Conjunction, KwikConjunctions, MbConjunction};
use crate::online::{KwikLearner, KwikToMbp, MbToMbp, MbpLearner, MistakeBoundLearner};
use crate::RlError;
use help_mdp::Rng;
use rand::Rng as _;

/// Which conjunction learner a [`LockAgent`] uses, and how it plans with it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ConjunctionLearner {
    /// Mistake-bound elimination, pessimistic (the thesis's MBP-Agent on the lock).
    Mb,
    /// KWIK enumeration of conjunctions of at most `k` literals, pessimistic where unknown.
    KwikToMbp {
        /// The most literals per hypothesis.
        k: usize,
    },
    /// KWIK enumeration of conjunctions of at most `k` literals, optimistic where unknown.
    KwikOptimistic {
        /// The most literals per hypothesis.
        k: usize,
    },
}

enum Learner {
    Mb(MbToMbp<MbConjunction>),
    KwikToMbp(KwikToMbp<KwikConjunctions>),
    KwikOptimistic(KwikConjunctions),
}

/// An agent on an `n`-tumbler flip lock (actions `0..n` flip, `n` unlocks; the state is the
/// tumbler bit mask), learning only the unlock condition (see the module doc).
pub struct LockAgent {
    n: usize,
    learner: Learner,
    /// The optimistic agent's current target, kept while it walks to it (its argmin does not
    /// change as it flips that target's violated tumblers) and cleared when it learns.
    target: Option<Conjunction>,
}

/// The literals of `c` violated in `state`.
fn violated(c: &Conjunction, state: u64) -> u64 {
    (c.positive & !state) | (c.negative & state)
}

/// Whether `c` can hold somewhere (no input both required and forbidden).
fn satisfiable(c: &Conjunction) -> bool {
    c.positive & c.negative == 0
}

impl LockAgent {
    /// An agent for an `n`-tumbler lock (1 to 64) with this learner.
    ///
    /// # Errors
    /// `n` outside 1..=64, or a KWIK class that is empty or too large to enumerate.
    pub fn new(n: usize, learner: ConjunctionLearner) -> Result<Self, RlError> {
        let learner = match learner {
            ConjunctionLearner::Mb => Learner::Mb(MbToMbp::new(MbConjunction::new(n)?)),
            ConjunctionLearner::KwikToMbp { k } => {
                Learner::KwikToMbp(KwikToMbp::new(KwikConjunctions::new(n, k)?, false))
            }
            ConjunctionLearner::KwikOptimistic { k } => Learner::KwikOptimistic(KwikConjunctions::new(n, k)?),
        };
        Ok(Self { n, learner, target: None })
    }

    /// The unlock action's index (`n`).
    pub fn unlock_action(&self) -> usize {
        self.n
    }

    /// The conjunction the greedy policy satisfies from `state` before unlocking, or `None` when
    /// it believes nothing opens the lock.
    pub fn target(&self, state: u64) -> Option<Conjunction> {
        match &self.learner {
            Learner::Mb(mb) => Some(mb.inner().kept()).filter(satisfiable),
            Learner::KwikToMbp(kwik) => {
                let hypotheses = kwik.inner().hypotheses();
                if hypotheses.is_empty() {
                    return None;
                }
                let union = hypotheses.iter().fold(Conjunction::TRUE, |u, h| Conjunction {
                    positive: u.positive | h.positive,
                    negative: u.negative | h.negative,
                });
                Some(union).filter(satisfiable)
            }
            Learner::KwikOptimistic(kwik) => {
                kwik.hypotheses().iter().min_by_key(|h| violated(h, state).count_ones()).copied()
            }
        }
    }

    /// The greedy action in `state` towards `target`: the lowest violated tumbler, else unlock.
    fn towards(&self, target: &Conjunction, state: u64) -> usize {
        let wrong = violated(target, state);
        if wrong == 0 {
            self.n
        } else {
            wrong.trailing_zeros() as usize
        }
    }

    /// The action the agent takes in `state` (a uniformly random one when it has no target).
    pub fn act(&mut self, state: u64, rng: &mut Rng) -> usize {
        let target = match &self.learner {
            Learner::KwikOptimistic(_) => {
                if self.target.is_none() {
                    self.target = self.target(state);
                }
                self.target
            }
            _ => self.target(state),
        };
        match target {
            Some(t) => self.towards(&t, state),
            None => rng.gen_range(0..=self.n),
        }
    }

    /// Learns from an unlock tried in `state` (by the agent or in a trace): whether it opened.
    ///
    /// # Errors
    /// A state with bits beyond the lock's tumblers.
    pub fn observe_unlock(&mut self, state: u64, opened: bool) -> Result<(), RlError> {
        match &mut self.learner {
            Learner::Mb(mb) => mb.learn(&state, &opened),
            Learner::KwikToMbp(kwik) => kwik.learn(&state, &opened),
            Learner::KwikOptimistic(kwik) => {
                if kwik.predict(&state).is_none() {
                    kwik.learn(&state, &opened)?;
                    self.target = None;
                }
                Ok(())
            }
        }
    }

    /// A new episode starts: the optimistic agent chooses its target afresh.
    pub fn end_episode(&mut self) {
        self.target = None;
    }

    /// Whether the greedy policy is optimal from every one of the `2^n` states of the lock whose
    /// unlock condition is `truth`. For the MB learner: its kept conjunction is `truth` (it keeps a
    /// superset of the target's literals, and an extra literal is violated in half the states).
    /// For KWIK through `KwikToMbp`: the union of the survivors' literals is `truth`. For the
    /// optimistic KWIK agent: every surviving hypothesis contains `truth`'s literals (a survivor
    /// missing one holds somewhere `truth` does not, and from there the agent tries to unlock in
    /// vain; a superset of `truth` is never nearer than `truth`, and reaching it opens the lock).
    pub fn knows(&self, truth: &Conjunction) -> bool {
        let contains = |h: &Conjunction| {
            h.positive & truth.positive == truth.positive && h.negative & truth.negative == truth.negative
        };
        match &self.learner {
            Learner::Mb(_) | Learner::KwikToMbp(_) => self.target(0).as_ref() == Some(truth),
            Learner::KwikOptimistic(kwik) => kwik.hypotheses().iter().all(contains),
        }
    }

    /// The discounted value, on the lock opened by `truth`, of following the greedy policy held
    /// now from `state` without learning: `d` flips then a successful unlock, or `step_reward`
    /// forever when the target does not open the lock (or there is none).
    pub fn policy_value(
        &self,
        state: u64,
        truth: &Conjunction,
        gamma: f64,
        step_reward: f64,
        unlock_reward: f64,
    ) -> f64 {
        let never = step_reward / (1.0 - gamma);
        let Some(target) = self.target(state) else { return never };
        let d = violated(&target, state).count_ones() as i32;
        let reached = state ^ violated(&target, state);
        if !truth.holds(reached) {
            return never;
        }
        step_reward * (1.0 - gamma.powi(d)) / (1.0 - gamma) + gamma.powi(d) * unlock_reward
    }

    /// The KWIK learner's "I don't know"s so far (each a label it was shown); `None` for MB.
    pub fn n_dont_know(&self) -> Option<usize> {
        match &self.learner {
            Learner::Mb(_) => None,
            Learner::KwikToMbp(kwik) => Some(kwik.inner().n_dont_know()),
            Learner::KwikOptimistic(kwik) => Some(kwik.n_dont_know()),
        }
    }

    /// The MB learner's mistakes so far; `None` for KWIK.
    pub fn n_mistakes(&self) -> Option<usize> {
        match &self.learner {
            Learner::Mb(mb) => Some(mb.inner().n_mistakes()),
            _ => None,
        }
    }

    /// All tumbler bits.
    pub fn mask(&self) -> u64 {
        full_mask(self.n)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use help_mdp::rng_from_seed;

    /// Tumblers 1 and 3 must read 1 and 0 of a 6-tumbler lock.
    const TRUTH: Conjunction = Conjunction { positive: 0b000010, negative: 0b001000 };

    #[test]
    fn one_positive_example_gives_the_mb_agent_a_plan_that_opens_but_flips_irrelevant_tumblers() {
        let mut agent = LockAgent::new(6, ConjunctionLearner::Mb).unwrap();
        assert_eq!(agent.target(0), None, "no positive example: nothing opens the lock");
        assert!((agent.policy_value(0, &TRUTH, 0.9, -1.0, 100.0) + 10.0).abs() < 1e-9, "never opens: -1 forever");
        agent.observe_unlock(0b110010, true).unwrap();
        assert!(!agent.knows(&TRUTH), "tumblers 0, 2, 4, 5 are still believed to matter");
        let mut rng = rng_from_seed(1);
        assert_eq!(agent.act(0b000000, &mut rng), 1, "tumbler 1 is the lowest violated literal");
        assert_eq!(agent.act(0b110010, &mut rng), 6, "the example's state: unlock");
        // From 0b000010: tumblers 4 and 5 are flipped needlessly (2 flips), then it opens.
        let v = agent.policy_value(0b000010, &TRUTH, 0.9, -1.0, 100.0);
        assert!((v - (-1.0 - 0.9 + 0.81 * 100.0)).abs() < 1e-9, "{v}");
        agent.observe_unlock(0b000110, true).unwrap();
        agent.observe_unlock(0b000011, true).unwrap();
        assert!(agent.knows(&TRUTH), "{:?}", agent.target(0));
    }

    #[test]
    fn the_optimistic_kwik_agent_knows_once_every_survivor_contains_the_truth() {
        let mut agent = LockAgent::new(4, ConjunctionLearner::KwikOptimistic { k: 2 }).unwrap();
        let truth = Conjunction { positive: 0b0001, negative: 0b0100 };
        assert!(!agent.knows(&truth), "the empty conjunction survives");
        let mut rng = rng_from_seed(2);
        let mut state = 0u64;
        let mut tries = 0;
        while !agent.knows(&truth) {
            let action = agent.act(state, &mut rng);
            if action == agent.unlock_action() {
                let opened = truth.holds(state);
                agent.observe_unlock(state, opened).unwrap();
                tries += 1;
                if opened {
                    state = rng.gen_range(0..16);
                    agent.end_episode();
                }
            } else {
                state ^= 1 << action;
            }
            assert!(tries < 500, "the class is finite: the agent must learn");
        }
        let kwik_dont_knows = agent.n_dont_know().unwrap();
        assert!(kwik_dont_knows >= 2 && kwik_dont_knows < KwikConjunctions::class_size(4, 2));
        for s in 0..16u64 {
            let v = agent.policy_value(s, &truth, 0.9, -1.0, 100.0);
            let w = violated(&truth, s).count_ones() as i32;
            let optimal = -(1.0 - 0.9f64.powi(w)) / 0.1 + 0.9f64.powi(w) * 100.0;
            assert!((v - optimal).abs() < 1e-9, "state {s:#b}: {v} against {optimal}");
        }
    }

    #[test]
    fn kwik_to_mbp_believes_only_where_every_survivor_holds() {
        let mut agent = LockAgent::new(3, ConjunctionLearner::KwikToMbp { k: 3 }).unwrap();
        let truth = Conjunction { positive: 0b001, negative: 0 };
        assert_eq!(agent.target(0), None, "the survivors contradict each other");
        agent.observe_unlock(0b011, true).unwrap();
        assert_eq!(agent.target(0), Some(Conjunction { positive: 0b011, negative: 0b100 }));
        agent.observe_unlock(0b101, true).unwrap();
        agent.observe_unlock(0b001, true).unwrap();
        agent.observe_unlock(0b111, true).unwrap();
        assert!(agent.knows(&truth), "{:?}", agent.target(0));
    }
}
