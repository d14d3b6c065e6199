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
//! start exactly when [`LockAgent::knows`] the combination, in closed form (see its doc), and
//! [`LockAgent::fraction_optimal`] gives the fraction of starts it is optimal from.
//!
//! [`LockAgent`] is a [`help_mdp::Agent`] on the flip lock's state numbering (the state is the
//! bit mask), so it goes through the one apprenticeship protocol; there it can ask for a trace
//! ([`Agent::confident_from`]): it is confident from a start when the plan it would follow ends
//! in an unlock its learner predicts to open. With a *safe cost* ([`LockAgent::with_safe_cost`],
//! the blend of autonomous exploration and apprenticeship of Walsh, Hewlett and Morrison 2011)
//! the optimistic agent also goes on its own where its plan ends in an unlock its learner cannot
//! predict, when that is safe: every reward it has seen the unlock give (its own tries and the
//! traces) is at least minus the safe cost, so a wrong guess costs at most that (see
//! [`LockAgent::is_safe`]).

use crate::conjunction::{full_mask, Conjunction, KwikConjunctions, MbConjunction};
use crate::online::{KwikLearner, KwikToMbp, MbToMbp, MbpLearner, MistakeBoundLearner};
use crate::RlError;
use help_mdp::{Agent, Policy, Rng, Transition};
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
    /// Labels that reached the learner (the hypotheses can have changed only then).
    changes: usize,
    /// The blend's safe cost: explore an unknown unlock on its own when every reward the unlock
    /// gave so far is at least `-safe_cost`; `None`: never (ask instead).
    safe_cost: Option<f64>,
    /// The lowest reward the unlock action has given in the agent's experience.
    worst_unlock_reward: Option<f64>,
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
        Ok(Self { n, learner, target: None, changes: 0, safe_cost: None, worst_unlock_reward: None })
    }

    /// The same agent, blending autonomous exploration with asking: where its plan ends in an
    /// unlock its learner cannot predict, it tries it on its own when that is safe
    /// ([`LockAgent::is_safe`]) instead of asking.
    pub fn with_safe_cost(mut self, cost: f64) -> Self {
        self.safe_cost = Some(cost);
        self
    }

    /// Whether trying an unlock whose outcome the learner cannot predict is safe: the agent has
    /// a safe cost `c`, has seen the unlock's outcome at least once, and every reward it gave was
    /// at least `-c` (the worst outcome seen is bounded by the known cost of `c`; an empirical
    /// bound, the agent's own experience and the traces). Never safe without a safe cost.
    pub fn is_safe(&self) -> bool {
        matches!((self.safe_cost, self.worst_unlock_reward), (Some(c), Some(worst)) if worst >= -c)
    }

    /// How many labels reached the learner so far: the greedy policy can have changed only when
    /// this did.
    pub fn changes(&self) -> usize {
        self.changes
    }

    /// Whether the learner can predict the unlock's outcome in `state`: the KWIK learners when
    /// they do not say "I don't know"; `None` for the MB learner, which always predicts and
    /// cannot tell a guess from knowledge.
    pub fn can_predict_unlock(&self, state: u64) -> Option<bool> {
        match &self.learner {
            Learner::Mb(_) => None,
            Learner::KwikToMbp(kwik) => Some(kwik.inner().predict(&state).is_some()),
            Learner::KwikOptimistic(kwik) => Some(kwik.predict(&state).is_some()),
        }
    }

    /// The fraction of the `2^n` starts from which the greedy policy is optimal on the lock
    /// opened by `truth`, exactly; `None` when it is too costly to count. A pessimistic learner's
    /// target `T` holds `truth`'s literals (its survivors or its kept conjunction contain them),
    /// and from a start it flips the violated literals of `T` before unlocking: optimal exactly
    /// where `T`'s extra literals already hold, a fraction `2^-extra` of the starts (each extra
    /// flip costs more than epsilon). Without a target it never opens the lock: 0. The optimistic
    /// learner's target depends on the start, so its starts are counted one by one, at most
    /// `2^24` hypothesis checks.
    pub fn fraction_optimal(
        &self,
        truth: &Conjunction,
        gamma: f64,
        step_reward: f64,
        unlock_reward: f64,
    ) -> Option<f64> {
        if self.knows(truth) {
            return Some(1.0);
        }
        let contains = |h: &Conjunction| {
            h.positive & truth.positive == truth.positive && h.negative & truth.negative == truth.negative
        };
        let states = 1u64 << self.n;
        match &self.learner {
            Learner::Mb(_) | Learner::KwikToMbp(_) => match self.target(0) {
                None => Some(0.0),
                Some(t) if contains(&t) => {
                    let extra =
                        (t.positive & !truth.positive).count_ones() + (t.negative & !truth.negative).count_ones();
                    Some(0.5f64.powi(extra as i32))
                }
                Some(_) => self.count_optimal(truth, gamma, step_reward, unlock_reward, states),
            },
            Learner::KwikOptimistic(kwik) => {
                let work = (kwik.hypotheses().len() as u64).saturating_mul(states);
                if work > 1 << 24 {
                    return None;
                }
                self.count_optimal(truth, gamma, step_reward, unlock_reward, states)
            }
        }
    }

    /// [`LockAgent::fraction_optimal`] by counting the starts one by one (at most 2^20).
    fn count_optimal(
        &self,
        truth: &Conjunction,
        gamma: f64,
        step_reward: f64,
        unlock_reward: f64,
        states: u64,
    ) -> Option<f64> {
        if states > 1 << 20 {
            return None;
        }
        let optimal = (0..states)
            .filter(|&s| {
                let best = Self::value_of_flips(violated(truth, s).count_ones(), gamma, step_reward, unlock_reward);
                // Exact arithmetic on the same formula: optimal means no more flips than needed.
                self.policy_value(s, truth, gamma, step_reward, unlock_reward) >= best - 1e-9
            })
            .count();
        Some(optimal as f64 / states as f64)
    }

    /// The discounted value of `d` flips (`step_reward` each) followed by a successful unlock.
    fn value_of_flips(d: u32, gamma: f64, step_reward: f64, unlock_reward: f64) -> f64 {
        let d = d as i32;
        step_reward * (1.0 - gamma.powi(d)) / (1.0 - gamma) + gamma.powi(d) * unlock_reward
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
            Learner::Mb(mb) => mb.learn(&state, &opened)?,
            Learner::KwikToMbp(kwik) => kwik.learn(&state, &opened)?,
            Learner::KwikOptimistic(kwik) => {
                if kwik.predict(&state).is_none() {
                    kwik.learn(&state, &opened)?;
                    self.target = None;
                }
            }
        }
        self.changes += 1;
        Ok(())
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
        let reached = state ^ violated(&target, state);
        if !truth.holds(reached) {
            return never;
        }
        Self::value_of_flips(violated(&target, state).count_ones(), gamma, step_reward, unlock_reward)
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

/// The lock's states are the tumbler masks and its actions `0..n` flip, `n` unlocks (the
/// flip lock of `help_domains::combination_lock`). The protocol checks every step against the
/// environment before the agent sees it, so a state beyond the tumblers never reaches
/// `observe` (it would be ignored).
impl Agent for LockAgent {
    fn act(&mut self, state: usize, rng: &mut Rng) -> usize {
        LockAgent::act(self, state as u64, rng)
    }

    /// Learns from unlocks only (the flips are known).
    fn observe(&mut self, transition: &Transition) {
        if transition.action == self.n {
            let worst = self.worst_unlock_reward.map_or(transition.reward, |w| w.min(transition.reward));
            self.worst_unlock_reward = Some(worst);
            let _ignored_out_of_range = self.observe_unlock(transition.state as u64, transition.terminal);
        }
    }

    fn end_episode(&mut self) {
        LockAgent::end_episode(self);
    }

    /// Towards each state's target, the lowest violated tumbler first, then unlock; with no
    /// target, unlock (the agent itself acts at random then: it believes nothing opens the
    /// lock, so every action is worth the same to it). One entry per lock state, `2^n`.
    fn greedy_policy(&self) -> Policy {
        let fixed = match self.learner {
            Learner::KwikOptimistic(_) => None,
            _ => Some(self.target(0)),
        };
        let actions = (0..1u64 << self.n)
            .map(|s| match fixed.unwrap_or_else(|| self.target(s)) {
                Some(t) => self.towards(&t, s),
                None => self.n,
            })
            .collect();
        Policy::new(actions)
    }

    /// The flips are known; the unlock as [`LockAgent::can_predict_unlock`] says.
    fn can_predict(&self, state: usize, action: usize) -> Option<bool> {
        if state >> self.n != 0 || action > self.n {
            return None;
        }
        if action < self.n {
            return Some(true);
        }
        self.can_predict_unlock(state as u64)
    }

    /// Its plan from `start` (flip the target's violated tumblers, then unlock) is confident
    /// when it fits in `horizon` steps and ends in an unlock the learner predicts to open (for
    /// the MB learner, which cannot say, whenever it has a target), or, with a safe cost, in an
    /// unlock it cannot predict but may safely try ([`LockAgent::is_safe`]). No target: not
    /// confident.
    fn confident_from(&self, start: usize, horizon: usize) -> Option<bool> {
        if start >> self.n != 0 {
            return None;
        }
        let start = start as u64;
        let Some(target) = self.target(start) else { return Some(false) };
        let wrong = violated(&target, start);
        if wrong.count_ones() as usize + 1 > horizon {
            return Some(false);
        }
        let reached = start ^ wrong;
        let known_to_open = match &self.learner {
            Learner::Mb(_) => Some(true),
            Learner::KwikToMbp(kwik) => kwik.inner().predict(&reached),
            Learner::KwikOptimistic(kwik) => kwik.predict(&reached),
        };
        Some(match known_to_open {
            Some(opens) => opens,
            None => self.is_safe(),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use help_mdp::rng_from_seed;

    /// Tumblers 1 and 3 must read 1 and 0 of a 6-tumbler lock.
    const TRUTH: Conjunction = Conjunction { positive: 0b000010, negative: 0b001000 };

    /// The optimistic KWIK agent with a safe cost tries an unlock it cannot predict once every
    /// unlock it has seen cost at most that (here a failed one, -1), and asks otherwise: before
    /// any unlock, without a safe cost, or after an unlock that cost more.
    #[test]
    fn the_blend_tries_an_unknown_unlock_it_deems_safe_and_asks_for_one_it_does_not() {
        let optimistic = || LockAgent::new(4, ConjunctionLearner::KwikOptimistic { k: 2 }).unwrap();
        let mut blend = optimistic().with_safe_cost(1.0);
        let mut asker = optimistic();
        let mut costly = optimistic().with_safe_cost(1.0);
        let unknown_ends = |agent: &LockAgent| -> Vec<usize> {
            (0..16usize)
                .filter(|&s| {
                    let t = agent.target(s as u64).unwrap();
                    agent.can_predict_unlock(s as u64 ^ violated(&t, s as u64)) == Some(false)
                })
                .collect()
        };
        assert!(unknown_ends(&blend).iter().all(|&s| blend.confident_from(s, 10) == Some(false)), "nothing seen");
        let failed = Transition { state: 0, action: 4, reward: -1.0, next_state: 0, terminal: false };
        blend.observe(&failed);
        asker.observe(&failed);
        costly.observe(&Transition { reward: -5.0, ..failed });
        let starts = unknown_ends(&blend);
        assert!(!starts.is_empty(), "one failed unlock leaves most conjunctions unknown");
        for s in starts {
            assert_eq!(blend.confident_from(s, 10), Some(true), "start {s:#b}: safe, it tries");
            assert_eq!(asker.confident_from(s, 10), Some(false), "start {s:#b}: no safe cost, it asks");
            assert_eq!(costly.confident_from(s, 10), Some(false), "start {s:#b}: an unlock cost 5 > 1, it asks");
        }
    }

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

    #[test]
    fn the_mb_and_kwik_to_mbp_agents_believe_the_same_on_positive_examples_and_differ_after_negatives() {
        // Positive examples only (what a pessimistic agent taught by the optimal teacher sees):
        // the KWIK survivors are the subsets of at most k of the MB learner's kept literals, and
        // their union is those literals, so both agents have the same target after every example.
        let n = 6;
        let mut mb = LockAgent::new(n, ConjunctionLearner::Mb).unwrap();
        let mut kwik = LockAgent::new(n, ConjunctionLearner::KwikToMbp { k: 2 }).unwrap();
        let truth = Conjunction { positive: 0b000001, negative: 0b000010 }; // x0 and not x1
        for state in [0b111101u64, 0b010101, 0b101001, 0b000001, 0b110101] {
            assert!(truth.holds(state));
            mb.observe_unlock(state, true).unwrap();
            kwik.observe_unlock(state, true).unwrap();
            assert_eq!(mb.target(0), kwik.target(0), "after {state:#b}");
        }
        // Negatives can make them differ: each removes the survivors that hold where it failed, and
        // once every survivor with an extra literal is gone the KWIK union is the truth, while the
        // mistake-bound learner, which learns only from positives, keeps its extra literals.
        let mut mb = LockAgent::new(n, ConjunctionLearner::Mb).unwrap();
        let mut kwik = LockAgent::new(n, ConjunctionLearner::KwikToMbp { k: 2 }).unwrap();
        for agent in [&mut mb, &mut kwik] {
            agent.observe_unlock(0b111101, true).unwrap();
            agent.observe_unlock(0b111100, false).unwrap(); // x0 wrong: every survivor without x0 goes
            agent.observe_unlock(0b111111, false).unwrap(); // x1 wrong: every survivor without "not x1" goes
        }
        assert!(kwik.knows(&truth), "{:?}", kwik.target(0));
        assert!(!mb.knows(&truth));
        assert_ne!(mb.target(0), kwik.target(0));
    }
}
