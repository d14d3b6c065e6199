//! The MBP model of the combination lock (thesis sections 3.3.1 and 3.3.3): whether "unlock"
//! works is a conjunction over the lock's term bits (one per tumbler), learned by the
//! mistake-bound [`MbConjunction`] through [`MbToMbp`]; the other actions follow
//! [`LockDynamics`], given or learned tabularly.
//!
//! [`crate::MbpAgent::conjunction_lock`] plans with it. One trace that ends in a successful
//! unlock teaches the combination: the conjunction learner then keeps exactly the literals true
//! in that state, and each later valid trace can only drop literals of tumblers that do not
//! matter, so at most n traces are needed for n tumblers.

use crate::conjunction::MbConjunction;
use crate::model_agent::{BoxedModel, MbpAgent, ModelAgent, ModelChange, ModelLearner, ValidMbpParams};
use crate::online::{MbToMbp, MbpLearner};
use crate::{KwikLearner, KwikTabular, RlError, Sample};
use help_mdp::{ObjectView, Outcome, TabularMdp, Transition};

/// How the lock's actions other than "unlock" are modelled.
#[derive(Debug, Clone, PartialEq)]
pub enum LockDynamics {
    /// Given: their outcomes are read from this MDP (the lock's own); only the unlock condition
    /// is learned.
    Given(TabularMdp),
    /// Learned tabularly: a pair is known after one sample and predicted "no change" with the
    /// default reward before.
    Learned,
}

#[derive(Debug, Clone, PartialEq)]
enum Dynamics {
    Given(TabularMdp),
    Learned(KwikTabular),
}

/// The combination lock's model for the MBP-Agent.
///
/// ## The model
/// "Unlock" in `s` is predicted to succeed (end the episode with the reward of the first
/// success seen) exactly when the [`MbConjunction`] over the terms of `s` holds; otherwise to
/// fail, leaving the lock as it is, with the reward of the first failure seen (the default
/// reward before one). Positive examples are unlock transitions that ended the episode. The
/// conjunction learner starts with all 2n literals, so it predicts failure everywhere until the
/// first success: the autonomous agent has no reason to try, the teacher's trace shows it.
#[derive(Debug, Clone, PartialEq)]
pub struct ConjunctionLockModel {
    n_states: usize,
    n_actions: usize,
    unlock_action: usize,
    terms: Vec<u64>,
    conjunction: MbToMbp<MbConjunction>,
    success_reward: Option<f64>,
    failure_reward: Option<f64>,
    default_reward: f64,
    dynamics: Dynamics,
}

impl ConjunctionLockModel {
    /// A model of states `0..n_states` of `view` (whose terms are the tumbler bits), with
    /// `n_actions` actions of which `unlock_action` unlocks.
    ///
    /// # Errors
    /// A size of 0, `unlock_action` out of range, a view with no terms or more than 64, a
    /// non-finite default reward, or given dynamics of another size.
    pub fn new(
        view: &dyn ObjectView,
        n_states: usize,
        n_actions: usize,
        unlock_action: usize,
        dynamics: LockDynamics,
        default_reward: f64,
    ) -> Result<Self, RlError> {
        crate::greedy::check_sizes(n_states, n_actions)?;
        if unlock_action >= n_actions {
            return Err(RlError::ActionOutOfRange { action: unlock_action, n_actions });
        }
        if !default_reward.is_finite() {
            return Err(RlError::BadParameter {
                name: "default_reward",
                value: default_reward.to_string(),
                expected: "a finite reward, pessimistic: the lock's step cost",
            });
        }
        let n_terms = view.term_names().len();
        let conjunction = MbToMbp::new(MbConjunction::new(n_terms).map_err(|_| RlError::BadParameter {
            name: "n_terms",
            value: n_terms.to_string(),
            expected: "a lock view with one term per tumbler, 1 to 64 of them",
        })?);
        let dynamics = match dynamics {
            LockDynamics::Given(mdp) => {
                if mdp.n_states() != n_states || mdp.n_actions() != n_actions {
                    return Err(RlError::BadParameter {
                        name: "given dynamics",
                        value: format!("{} states x {} actions", mdp.n_states(), mdp.n_actions()),
                        expected: "the lock's own MDP, of n_states x n_actions",
                    });
                }
                Dynamics::Given(mdp)
            }
            LockDynamics::Learned => Dynamics::Learned(KwikTabular::deterministic(n_states, n_actions)?),
        };
        let terms = (0..n_states).map(|s| view.terms(s) & crate::conjunction::full_mask(n_terms)).collect();
        Ok(Self {
            n_states,
            n_actions,
            unlock_action,
            terms,
            conjunction,
            success_reward: None,
            failure_reward: None,
            default_reward,
            dynamics,
        })
    }

    /// The conjunction learner.
    pub fn conjunction(&self) -> &MbConjunction {
        self.conjunction.inner()
    }

    /// The unlock action.
    pub fn unlock_action(&self) -> usize {
        self.unlock_action
    }
}

impl ModelLearner for ConjunctionLockModel {
    fn n_states(&self) -> usize {
        self.n_states
    }

    fn n_actions(&self) -> usize {
        self.n_actions
    }

    fn learn(&mut self, t: &Transition) -> Result<ModelChange, RlError> {
        crate::model_agent::check_transition(t, self.n_states, self.n_actions)?;
        if t.action == self.unlock_action {
            let before = self.conjunction.inner().kept();
            self.conjunction.learn(&self.terms[t.state], &t.terminal)?;
            let slot = if t.terminal { &mut self.success_reward } else { &mut self.failure_reward };
            let first = slot.is_none();
            slot.get_or_insert(t.reward);
            let changed = first || self.conjunction.inner().kept() != before;
            return Ok(if changed { ModelChange::Action(self.unlock_action) } else { ModelChange::Unchanged });
        }
        match &mut self.dynamics {
            Dynamics::Given(_) => Ok(ModelChange::Unchanged),
            Dynamics::Learned(table) => {
                let input = (t.state, t.action);
                if table.predict(&input).is_some() {
                    return Ok(ModelChange::Unchanged);
                }
                table.learn(&input, &Sample { next_state: t.next_state, reward: t.reward, terminal: t.terminal })?;
                Ok(ModelChange::Pair(t.state, t.action))
            }
        }
    }

    fn predict(&self, state: usize, action: usize, outcomes: &mut Vec<Outcome>) -> bool {
        outcomes.clear();
        if action == self.unlock_action {
            let outcome = match (self.conjunction.predict(&self.terms[state]), self.success_reward) {
                (true, Some(reward)) => Outcome { probability: 1.0, next_state: state, reward, terminal: true },
                _ => Outcome {
                    probability: 1.0,
                    next_state: state,
                    reward: self.failure_reward.unwrap_or(self.default_reward),
                    terminal: false,
                },
            };
            outcomes.push(outcome);
            return true;
        }
        match &self.dynamics {
            Dynamics::Given(mdp) => outcomes.extend_from_slice(mdp.outcomes(state, action)),
            Dynamics::Learned(table) => match table.predict(&(state, action)) {
                Some(known) => outcomes.extend(known),
                None => outcomes.push(Outcome {
                    probability: 1.0,
                    next_state: state,
                    reward: self.default_reward,
                    terminal: false,
                }),
            },
        }
        true
    }
}

impl MbpAgent {
    /// The MBP-Agent for the combination lock: the MB conjunction learner for "unlock" (whose
    /// success is a conjunction over the view's tumbler terms), the other actions per
    /// `dynamics`, the pessimistic `params.default_reward()` where nothing was observed.
    ///
    /// # Errors
    /// As [`ConjunctionLockModel::new`].
    pub fn conjunction_lock(
        view: &dyn ObjectView,
        n_states: usize,
        n_actions: usize,
        unlock_action: usize,
        dynamics: LockDynamics,
        params: &ValidMbpParams,
    ) -> Result<Self, RlError> {
        let model: BoxedModel = Box::new(ConjunctionLockModel::new(
            view,
            n_states,
            n_actions,
            unlock_action,
            dynamics,
            params.default_reward(),
        )?);
        ModelAgent::with_model(model, params.gamma(), params.pessimistic_value(), params.tolerance())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::conjunction::Conjunction;
    use crate::test_worlds::{protocol, Lock, OptimalTeacher};
    use crate::{MbpParams, MistakeBoundLearner, RMax, RMaxParams};
    use help_mdp::apprenticeship::ProtocolConfig;
    use help_mdp::{Agent, Discount, EvaluationSet, Evaluator, NoTeacher, Teacher, Trace};

    fn params() -> ValidMbpParams {
        MbpParams::new(0.95, -1.0).check().unwrap()
    }

    fn agent(lock: &Lock, dynamics: LockDynamics) -> MbpAgent {
        MbpAgent::conjunction_lock(lock, lock.n_states(), lock.n_actions(), lock.n, dynamics, &params()).unwrap()
    }

    #[test]
    fn one_trace_that_unlocks_teaches_the_combination() {
        let lock = Lock { n: 4, relevant: 0b1111, prize: 100.0 };
        let mdp = lock.mdp();
        let mut mbp = agent(&lock, LockDynamics::Given(mdp.clone()));
        let t = |state: usize, action: usize| {
            let o = mdp.outcomes(state, action)[0];
            help_mdp::Transition { state, action, reward: o.reward, next_state: o.next_state, terminal: o.terminal }
        };
        let trace = Trace { start: 0b0101, transitions: vec![t(0b0101, 1), t(0b0111, 3), t(0b1111, 4)] };
        mbp.learn_from_trace(&trace);
        let evaluator =
            Evaluator::new(mdp.clone(), Discount::new(0.95).unwrap(), EvaluationSet::StartStates, 1e-6).unwrap();
        assert!(evaluator.judge(&mbp.greedy_policy()).unwrap().optimal, "optimal everywhere after one trace");
    }

    /// The regression test of the "optimal before any trace" bug: the uninformed model ties
    /// every action everywhere, so the greedy policy (lowest index: flip tumbler 0) must not
    /// open the lock; with every tumbler relevant, one trace from the optimal teacher then
    /// teaches the whole combination (thesis section 3.3.3).
    #[test]
    fn the_agent_knows_nothing_before_a_trace_and_everything_after_one() {
        for n in 2usize..=8 {
            for relevant in [(1u64 << n) - 1, 0b1, 1 << (n - 1)] {
                let lock = Lock { n, relevant, prize: 100.0 };
                let mdp = lock.mdp();
                let evaluator =
                    Evaluator::new(mdp.clone(), Discount::new(0.95).unwrap(), EvaluationSet::StartStates, 1e-6)
                        .unwrap();
                let mut mbp = agent(&lock, LockDynamics::Given(mdp.clone()));
                let before = mbp.greedy_policy();
                assert!(!evaluator.judge(&before).unwrap().optimal, "n = {n}, {relevant:#b}: optimal untaught");
                for s in 0..lock.n_states() {
                    let q = mbp.planner().q_row(s);
                    assert!(q.iter().all(|&v| (v - q[0]).abs() < 1e-9), "n = {n}: untaught Q-values tie: {q:?}");
                    assert_eq!(before.action(s), 0, "ties go to the lowest action");
                }
                if relevant != (1 << n) - 1 {
                    continue;
                }
                let env = help_mdp::TabularEnvironment::new(mdp.clone());
                let mut teacher = OptimalTeacher::new(&mdp, 0.95, 50);
                let mut rng = help_mdp::rng_from_seed(n as u64);
                let trace = teacher.review(&help_mdp::Episode::new(0), &env, &mut rng).expect("a trace");
                assert!(trace.transitions.last().is_some_and(|t| t.terminal), "the teacher's trace unlocks");
                mbp.learn_from_trace(&trace);
                assert!(evaluator.judge(&mbp.greedy_policy()).unwrap().optimal, "n = {n}: optimal after one trace");
            }
        }
    }

    /// "Given" dynamics give the flips only: the unlock outcomes of the given MDP are never read.
    #[test]
    fn given_dynamics_do_not_reveal_the_unlock_condition() {
        let lock = Lock { n: 3, relevant: 0b111, prize: 100.0 };
        let model = ConjunctionLockModel::new(
            &lock,
            lock.n_states(),
            lock.n_actions(),
            3,
            LockDynamics::Given(lock.mdp()),
            -1.0,
        )
        .unwrap();
        let mut outcomes = Vec::new();
        for s in 0..lock.n_states() {
            assert!(model.predict(s, 3, &mut outcomes));
            assert_eq!(outcomes, vec![Outcome { probability: 1.0, next_state: s, reward: -1.0, terminal: false }]);
            assert!(model.predict(s, 1, &mut outcomes));
            assert_eq!(outcomes[0].next_state, s ^ 0b010, "the flips are given");
        }
    }

    #[test]
    fn the_conjunction_keeps_exactly_the_literals_of_the_unlocking_state() {
        let lock = Lock { n: 3, relevant: 0b011, prize: 10.0 };
        let mut model =
            ConjunctionLockModel::new(&lock, lock.n_states(), lock.n_actions(), 3, LockDynamics::Learned, -1.0)
                .unwrap();
        let change = model
            .learn(&help_mdp::Transition { state: 0b011, action: 3, reward: 10.0, next_state: 0b011, terminal: true })
            .unwrap();
        assert_eq!(change, ModelChange::Action(3));
        assert_eq!(model.conjunction().kept(), Conjunction { positive: 0b011, negative: 0b100 });
        assert_eq!(model.conjunction().n_mistakes(), 1);
        let mut outcomes = Vec::new();
        assert!(model.predict(0b011, 3, &mut outcomes));
        assert!(outcomes[0].terminal && outcomes[0].reward == 10.0);
        assert!(model.predict(0b111, 3, &mut outcomes));
        assert!(!outcomes[0].terminal, "tumbler 2's literal is kept until a trace shows it does not matter");
        // Learned flips: "no change" until seen.
        assert!(model.predict(0b000, 0, &mut outcomes));
        assert_eq!(outcomes[0].next_state, 0b000);
    }

    /// The MBP-Agent needs at most n traces for every n (thesis section 3.3.2).
    #[test]
    fn the_mbp_agent_opens_an_n_tumbler_lock_with_at_most_n_traces() {
        for n in 2usize..=7 {
            let relevant = (1u64 << n.div_ceil(2)) - 1;
            let lock = Lock { n, relevant, prize: 100.0 };
            let mdp = lock.mdp();
            let mut mbp = agent(&lock, LockDynamics::Given(mdp.clone()));
            let mut teacher = OptimalTeacher::new(&mdp, 0.95, 50);
            let config = ProtocolConfig { horizon: 50, max_agent_steps: 20_000, max_episodes: 300 };
            let out = protocol(&mdp, &mut mbp, &mut teacher, 0.95, &config, n as u64);
            assert!(out.steps_to_optimal.is_some(), "n = {n}");
            assert!((1..=n).contains(&out.traces), "n = {n}: {} traces", out.traces);
        }
    }

    /// Flat R-Max (the autonomous KWIK agent) must try unlock in every setting it reaches: its
    /// cost grows exponentially with n.
    #[test]
    fn the_autonomous_kwik_agents_cost_grows_exponentially() {
        let steps: Vec<usize> = (3..=7)
            .map(|n| {
                let lock = Lock { n, relevant: (1 << n) - 1, prize: 100.0 };
                let mdp = lock.mdp();
                let mut rmax =
                    RMax::new(RMaxParams::new(lock.n_states(), lock.n_actions(), 0.95, 100.0).check().unwrap());
                let config = ProtocolConfig { horizon: 100, max_agent_steps: 100_000, max_episodes: 10_000 };
                protocol(&mdp, &mut rmax, &mut NoTeacher, 0.95, &config, 1).steps_to_optimal.expect("optimal")
            })
            .collect();
        for w in steps.windows(2) {
            assert!(w[1] as f64 > 1.6 * w[0] as f64, "{steps:?}");
        }
    }

    #[test]
    fn bad_parameters_are_errors() {
        let lock = Lock { n: 2, relevant: 0b11, prize: 1.0 };
        let p = params();
        assert!(matches!(
            MbpAgent::conjunction_lock(&lock, 4, 3, 3, LockDynamics::Learned, &p),
            Err(RlError::ActionOutOfRange { .. })
        ));
        let other = Lock { n: 3, relevant: 0b1, prize: 1.0 }.mdp();
        assert!(MbpAgent::conjunction_lock(&lock, 4, 3, 2, LockDynamics::Given(other), &p).is_err());
        assert!(ConjunctionLockModel::new(&lock, 4, 3, 2, LockDynamics::Learned, f64::NAN).is_err());
        let mut model = ConjunctionLockModel::new(&lock, 4, 3, 2, LockDynamics::Learned, -1.0).unwrap();
        let bad = help_mdp::Transition { state: 4, action: 0, reward: 0.0, next_state: 0, terminal: false };
        assert!(model.learn(&bad).is_err());
    }
}
