//! The one definition of "optimal" every experiment uses (DESIGN section 5).
//!
//! An [`Evaluator`] holds the true MDP, its optimal values V*, an evaluation set and an accuracy
//! `epsilon`; a policy is optimal when V^pi(s) >= V*(s) - epsilon for every state of the set,
//! with V^pi computed exactly by `evaluate_policy`. The protocol loops call it after every
//! episode to measure `steps_to_optimal`.

use crate::{
    evaluate_policy, evaluate_policy_from, value_iteration, Discount, MdpError, Policy, TabularMdp, Transition,
    ValueIterationConfig,
};

/// Which states a policy must be near-optimal in.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum EvaluationSet {
    /// Every state with positive start probability (Taxi: all 300 start states).
    StartStates,
    /// Every state of the MDP.
    AllStates,
    /// An explicit list (e.g. a few probe states, as Diuk 2008 used).
    States(Vec<usize>),
}

/// What one evaluation of a policy found.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PolicyReport {
    /// Whether the policy is epsilon-optimal in every state of the set.
    pub optimal: bool,
    /// The fraction of the set's states in which it is epsilon-optimal.
    pub fraction_optimal: f64,
    /// The mean over the set of V^pi(s) - V*(s) (0 when optimal; `-inf` if some state's value is).
    pub mean_regret: f64,
}

/// Judges policies on the true MDP.
#[derive(Debug, Clone)]
pub struct Evaluator {
    mdp: TabularMdp,
    gamma: Discount,
    epsilon: f64,
    optimal_values: Vec<f64>,
    states: Vec<usize>,
}

/// An error unless `epsilon` is a finite number >= 0.
fn check_epsilon(epsilon: f64) -> Result<(), MdpError> {
    if epsilon.is_finite() && epsilon >= 0.0 {
        return Ok(());
    }
    Err(MdpError::BadParameter {
        name: "epsilon",
        value: epsilon.to_string(),
        expected: "a finite number >= 0, such as 1e-6",
    })
}

impl Evaluator {
    /// Solves `mdp` exactly and prepares to judge policies over `set` with accuracy `epsilon`.
    pub fn new(mdp: TabularMdp, gamma: Discount, set: EvaluationSet, epsilon: f64) -> Result<Self, MdpError> {
        check_epsilon(epsilon)?;
        let states = match set {
            EvaluationSet::StartStates => mdp.start_states(),
            EvaluationSet::AllStates => (0..mdp.n_states()).collect(),
            EvaluationSet::States(states) => {
                for &s in &states {
                    mdp.check_state(s)?;
                }
                states
            }
        };
        if states.is_empty() {
            return Err(MdpError::BadParameter {
                name: "evaluation set",
                value: "[]".into(),
                expected: "at least one state",
            });
        }
        let optimal_values = value_iteration(&mdp, &ValueIterationConfig::new(gamma))?.values;
        Ok(Self { mdp, gamma, epsilon, optimal_values, states })
    }

    /// The true MDP.
    pub fn mdp(&self) -> &TabularMdp {
        &self.mdp
    }

    /// The discount used for V* and V^pi.
    pub fn gamma(&self) -> Discount {
        self.gamma
    }

    /// The accuracy epsilon.
    pub fn epsilon(&self) -> f64 {
        self.epsilon
    }

    /// The same judge with accuracy `epsilon` instead, without solving the MDP again.
    ///
    /// # Errors
    /// An epsilon that is negative or not finite.
    pub fn with_epsilon(&self, epsilon: f64) -> Result<Self, MdpError> {
        check_epsilon(epsilon)?;
        Ok(Self { epsilon, ..self.clone() })
    }

    /// V*(s) for every state.
    pub fn optimal_values(&self) -> &[f64] {
        &self.optimal_values
    }

    /// The evaluation set's states.
    pub fn states(&self) -> &[usize] {
        &self.states
    }

    /// V^pi(s) for every state, exactly.
    pub fn policy_values(&self, policy: &Policy) -> Result<Vec<f64>, MdpError> {
        evaluate_policy(&self.mdp, policy, self.gamma)
    }

    /// V^pi(s), exactly, on every state the policy reaches from the evaluation set and from
    /// `also` (e.g. probe states; the roots included), and NaN on the states it does not reach:
    /// all a report on those states reads, for less work than [`Evaluator::policy_values`] when
    /// the set is small (see [`evaluate_policy_from`]). On a deterministic MDP these are
    /// [`Evaluator::policy_values`]'s numbers bit for bit; on a stochastic one the sweeps start
    /// from V* (warm: a learner's policy is mostly near-optimal, and the fixed point is the
    /// same) and the values are within the tolerance (1e-12) of [`Evaluator::policy_values`]'s.
    /// A set of every state evaluates every state, as [`Evaluator::policy_values`] does.
    pub fn reached_values(&self, policy: &Policy, also: &[usize]) -> Result<Vec<f64>, MdpError> {
        if self.states.len() == self.mdp.n_states() {
            return evaluate_policy(&self.mdp, policy, self.gamma);
        }
        let warm = Some(&self.optimal_values[..]);
        if also.is_empty() {
            return evaluate_policy_from(&self.mdp, policy, self.gamma, &self.states, warm);
        }
        let roots: Vec<usize> = self.states.iter().chain(also).copied().collect();
        evaluate_policy_from(&self.mdp, policy, self.gamma, &roots, warm)
    }

    /// Evaluates `policy` over the set.
    pub fn judge(&self, policy: &Policy) -> Result<PolicyReport, MdpError> {
        Ok(self.report(&self.reached_values(policy, &[])?))
    }

    /// The report on a policy whose values [`Evaluator::policy_values`] gave (so a caller that
    /// needs both evaluates once). Values missing for a state of the set count as not optimal.
    pub fn report(&self, values: &[f64]) -> PolicyReport {
        self.report_on(values, &self.states)
    }

    /// The report over `states` instead of the evaluator's set (e.g. a few probe states, as Diuk
    /// 2008 judged). An empty list is optimal. States out of range count as not optimal.
    pub fn report_on(&self, values: &[f64], states: &[usize]) -> PolicyReport {
        if states.is_empty() {
            return PolicyReport { optimal: true, fraction_optimal: 1.0, mean_regret: 0.0 };
        }
        let mut n_optimal = 0usize;
        let mut regret = 0.0;
        for &s in states {
            let Some(&optimal) = self.optimal_values.get(s) else {
                regret = f64::NEG_INFINITY;
                continue;
            };
            let value = values.get(s).copied().unwrap_or(f64::NEG_INFINITY);
            if value >= optimal - self.epsilon {
                n_optimal += 1;
            }
            regret += value - optimal;
        }
        let n = states.len();
        PolicyReport {
            optimal: n_optimal == n,
            fraction_optimal: n_optimal as f64 / n as f64,
            mean_regret: regret / n as f64,
        }
    }

    /// An error unless `transition` is a possible outcome of its state and action in the true MDP
    /// (so a trace cannot be invented: it must obey the dynamics).
    pub fn check_transition(&self, transition: &Transition) -> Result<(), MdpError> {
        let outcomes = self.mdp.checked_outcomes(transition.state, transition.action)?;
        let possible = outcomes.iter().any(|o| {
            o.probability > 0.0
                && o.next_state == transition.next_state
                && o.terminal == transition.terminal
                && (o.reward - transition.reward).abs() <= 1e-9
        });
        if possible {
            Ok(())
        } else {
            Err(MdpError::BadParameter {
                name: "transition",
                value: format!(
                    "{} --{}--> {} (reward {}, terminal {})",
                    transition.state, transition.action, transition.next_state, transition.reward, transition.terminal
                ),
                expected: "a transition the environment's dynamics can produce",
            })
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::TabularMdpBuilder;

    fn two_way() -> TabularMdp {
        // From 0: action 0 ends with +1, action 1 ends with +0.5. State 1 is never a start.
        let mut b = TabularMdpBuilder::new(2, 2);
        b.outcome(0, 0, 1.0, 0, 1.0, true).unwrap();
        b.outcome(0, 1, 1.0, 0, 0.5, true).unwrap();
        b.outcome(1, 0, 1.0, 1, 0.0, true).unwrap();
        b.outcome(1, 1, 1.0, 1, 3.0, true).unwrap();
        b.start(0, 1.0);
        b.build().unwrap()
    }

    #[test]
    fn optimality_is_judged_on_the_evaluation_set_only() {
        let gamma = Discount::new(1.0).unwrap();
        let starts = Evaluator::new(two_way(), gamma, EvaluationSet::StartStates, 1e-6).unwrap();
        let all = Evaluator::new(two_way(), gamma, EvaluationSet::AllStates, 1e-6).unwrap();
        let policy = Policy::new(vec![0, 0]);
        assert!(starts.judge(&policy).unwrap().optimal);
        let report = all.judge(&policy).unwrap();
        assert!(!report.optimal);
        assert_eq!(report.fraction_optimal, 0.5);
        assert!((report.mean_regret - (-1.5)).abs() < 1e-12);
    }

    #[test]
    fn another_epsilon_changes_the_verdict_not_the_solution() {
        let gamma = Discount::new(1.0).unwrap();
        let strict = Evaluator::new(two_way(), gamma, EvaluationSet::StartStates, 1e-6).unwrap();
        let loose = strict.with_epsilon(0.6).unwrap();
        assert_eq!((loose.epsilon(), loose.optimal_values()), (0.6, strict.optimal_values()));
        // Action 1 from the start loses 0.5: a mistake at 1e-6, within 0.6.
        let second_best = Policy::new(vec![1, 0]);
        assert!(!strict.judge(&second_best).unwrap().optimal);
        assert!(loose.judge(&second_best).unwrap().optimal);
        assert!(strict.with_epsilon(-1.0).is_err() && strict.with_epsilon(f64::NAN).is_err());
    }

    #[test]
    fn a_report_on_probe_states_judges_only_those() {
        let gamma = Discount::new(1.0).unwrap();
        let all = Evaluator::new(two_way(), gamma, EvaluationSet::AllStates, 1e-6).unwrap();
        let values = all.policy_values(&Policy::new(vec![0, 0])).unwrap();
        assert!(all.report_on(&values, &[0]).optimal, "state 0 alone is fine");
        let one = all.report_on(&values, &[1]);
        assert!(!one.optimal && one.fraction_optimal == 0.0 && (one.mean_regret + 3.0).abs() < 1e-12);
        assert_eq!(all.report_on(&values, &[0, 1]), all.report(&values));
        assert!(all.report_on(&values, &[]).optimal);
        assert!(!all.report_on(&values, &[7]).optimal, "a state out of range is not optimal");
    }

    /// Values from the evaluation set (and extra roots) are the full values there and NaN where
    /// the policy does not go, and the verdict is the full one: state 1 is never reached from
    /// the start state 0, so only `also` brings it in.
    #[test]
    fn reached_values_cover_the_set_and_the_extra_roots() {
        let gamma = Discount::new(1.0).unwrap();
        let starts = Evaluator::new(two_way(), gamma, EvaluationSet::StartStates, 1e-6).unwrap();
        let policy = Policy::new(vec![0, 0]);
        let full = starts.policy_values(&policy).unwrap();
        let reached = starts.reached_values(&policy, &[]).unwrap();
        assert_eq!(reached[0], full[0]);
        assert!(reached[1].is_nan(), "state 1 is not reached from 0");
        assert_eq!(starts.reached_values(&policy, &[1]).unwrap(), full);
        assert_eq!(starts.judge(&policy).unwrap(), starts.report(&full));
        let all = Evaluator::new(two_way(), gamma, EvaluationSet::AllStates, 1e-6).unwrap();
        assert_eq!(all.reached_values(&policy, &[]).unwrap(), full);
    }

    #[test]
    fn epsilon_forgives_small_losses() {
        let gamma = Discount::new(1.0).unwrap();
        let strict = Evaluator::new(two_way(), gamma, EvaluationSet::StartStates, 0.1).unwrap();
        let loose = Evaluator::new(two_way(), gamma, EvaluationSet::StartStates, 0.6).unwrap();
        let worse = Policy::new(vec![1, 0]);
        assert!(!strict.judge(&worse).unwrap().optimal);
        assert!(loose.judge(&worse).unwrap().optimal);
    }

    #[test]
    fn bad_epsilon_and_states_are_refused() {
        let gamma = Discount::new(1.0).unwrap();
        assert!(Evaluator::new(two_way(), gamma, EvaluationSet::StartStates, -1.0).is_err());
        assert!(Evaluator::new(two_way(), gamma, EvaluationSet::States(vec![9]), 0.0).is_err());
        assert!(Evaluator::new(two_way(), gamma, EvaluationSet::States(vec![]), 0.0).is_err());
    }

    #[test]
    fn invented_transitions_are_refused() {
        let gamma = Discount::new(1.0).unwrap();
        let e = Evaluator::new(two_way(), gamma, EvaluationSet::StartStates, 0.0).unwrap();
        let real = Transition { state: 0, action: 0, reward: 1.0, next_state: 0, terminal: true };
        assert!(e.check_transition(&real).is_ok());
        assert!(e.check_transition(&Transition { reward: 5.0, ..real }).is_err());
        assert!(e.check_transition(&Transition { action: 9, ..real }).is_err());
    }
}
