//! Our extension of the MBP-Agent's DOORmax model (not in Diuk, Cohen and Littman 2008, nor in
//! the thesis): [`GeneralConditions`] learns the same effects (types, at most `k` per action
//! and attribute) but gives each the *most general* condition consistent with every example,
//! where Diuk's learner ([`crate::Doormax`]) keeps the most specific one. It was designed and
//! tuned on 5x5 Taxi; `taxi-apprenticeship` and `taxi-scaling` run it beside the thesis's
//! hypotheses on 5x5 and 10x10 Taxi to show whether it carries over.

use crate::doormax::{all_terms, check_default_reward, slot, Condition, EffectHypothesis, EffectType, RewardLearning};
use crate::doormax::{change_of, Rewards, TypeHypotheses};
use crate::model_agent::{check_k, ModelChange, ModelLearner};
use crate::oo_table::OoTable;
use crate::RlError;
use help_mdp::{ObjectView, Outcome, Transition};

/// The most-general-condition model, pessimistic (an MBP learner).
///
/// ## The algorithm
/// Every distinct example `(s, a, s')` of an action is kept (once per state). For each
/// attribute and effect type, the effects seen (at most `k`, else the type is discarded) each get
/// a condition: from the literals of the most specific one (the terms common to every example
/// of the effect), a greedy smallest set that excludes every example of the action where the
/// attribute did something else (other effects, blocked moves). Between effect types that both
/// predict, the one with fewer hypotheses wins (the simpler explanation). It predicts effects
/// in term configurations never seen and may be wrong there (an MBP learner may err a bounded
/// number of times; the agent's own failed tries correct it).
///
/// The pessimistic "no change" default is applied per attribute, the unit of an OO-MDP effect:
/// an attribute whose effect it cannot decide (types tied or in conflict, or none predicting)
/// keeps its value, and the attributes it can decide still change (the taxi still moves when
/// only the effect on the destination is undecided). If the predicted attributes are not a
/// state (an effect generalised to where it cannot hold, such as a waiting passenger moving
/// with the taxi) and exactly one attribute keeping its value makes them one, that is the
/// prediction; otherwise the whole state stays. Rewards are learned as by [`crate::Doormax`].
#[derive(Debug, Clone)]
pub struct GeneralConditions {
    table: OoTable,
    n_actions: usize,
    k: usize,
    all_terms: u64,
    rewards: Rewards,
    default_reward: f64,
    /// Per action, whether it was seen in each state (one example each).
    seen: Vec<Vec<bool>>,
    /// Per action, `(terms, state, next_state)` of every example.
    examples: Vec<Vec<(u64, usize, usize)>>,
    /// Hypotheses with their most general conditions, per (action, attribute, type).
    general: Vec<TypeHypotheses>,
}

impl GeneralConditions {
    /// The model for states `0..n_states` of `view` and `n_actions` actions, at most `k` effects
    /// per (action, attribute, type), rewards learned as `rewards` says, `default_reward` where
    /// none was seen.
    ///
    /// # Errors
    /// A size of 0, `k = 0`, a reward table with `m = 0`, a non-finite `default_reward`, or a
    /// view the [`OoTable`] rejects.
    pub fn new(
        view: &dyn ObjectView,
        n_states: usize,
        n_actions: usize,
        k: usize,
        rewards: RewardLearning,
        default_reward: f64,
    ) -> Result<Self, RlError> {
        crate::greedy::check_sizes(n_states, n_actions)?;
        check_k(k)?;
        check_default_reward(default_reward)?;
        let table = OoTable::new(view, n_states)?;
        Ok(Self {
            all_terms: all_terms(&table),
            rewards: Rewards::new(rewards, n_actions, &table)?,
            seen: vec![vec![false; table.n_states()]; n_actions],
            examples: vec![Vec::new(); n_actions],
            general: vec![TypeHypotheses::default(); n_actions * table.n_attributes() * 2],
            table,
            n_actions,
            k,
            default_reward,
        })
    }

    /// The predicted next state: per attribute, the value of the simplest type whose matching
    /// hypotheses agree, or the attribute's own value where that is undecided; see the type's
    /// doc for predictions that are not states. `None` means "no change" to the caller. Panics
    /// if an index is out of range.
    pub fn predict_next_state(&self, state: usize, action: usize) -> Option<usize> {
        let terms = self.table.terms(state);
        let old = self.table.attributes(state);
        let mut new = Vec::with_capacity(old.len());
        for (attribute, &value) in old.iter().enumerate() {
            new.push(self.predict_attribute_general(terms, action, attribute, value).unwrap_or(value));
        }
        if let Some(next) = self.table.state(&new) {
            return Some(next);
        }
        let mut repaired = None;
        for attribute in (0..old.len()).filter(|&i| new[i] != old[i]) {
            let mut candidate = new.clone();
            candidate[attribute] = old[attribute];
            if let Some(next) = self.table.state(&candidate) {
                if repaired.is_some() {
                    return None; // ambiguous: which effect was over-generalised is not known
                }
                repaired = Some(next);
            }
        }
        repaired
    }

    /// The value one attribute takes: that of the effect type with the fewest hypotheses among
    /// the types whose matching hypotheses agree; `None` if no type predicts or the simplest
    /// ones disagree.
    fn predict_attribute_general(&self, terms: u64, action: usize, attribute: usize, value: i64) -> Option<i64> {
        // (number of hypotheses of the type, predicted value)
        let mut best: Option<(usize, i64)> = None;
        let mut tied = false;
        for effect_type in EffectType::ALL {
            let slot = &self.general[slot(self.table.n_attributes(), action, attribute, effect_type)];
            if slot.discarded {
                continue;
            }
            let mut predicted = None;
            let mut conflict = false;
            for h in slot.hypotheses.iter().filter(|h| h.condition.matches(terms)) {
                let v = effect_type.apply(value, h.effect);
                conflict |= predicted.is_some_and(|p| p != v);
                predicted = Some(v);
            }
            let (Some(v), false) = (predicted, conflict) else { continue };
            let size = slot.hypotheses.len();
            match best {
                Some((n, w)) if n < size || w == v => {}
                Some((n, _)) if n == size => tied = true,
                _ => {
                    best = Some((size, v));
                    tied = false;
                }
            }
        }
        match (best, tied) {
            (Some((_, v)), false) => Some(v),
            _ => None,
        }
    }

    /// Records the example (once per state) and rebuilds the action's hypotheses; returns
    /// whether any changed.
    fn learn_transition(&mut self, state: usize, action: usize, next_state: usize) -> bool {
        if std::mem::replace(&mut self.seen[action][state], true) {
            return false;
        }
        let terms = self.table.terms(state);
        self.examples[action].push((terms, state, next_state));
        let mut changed = false;
        for attribute in 0..self.table.n_attributes() {
            for effect_type in EffectType::ALL {
                let index = slot(self.table.n_attributes(), action, attribute, effect_type);
                let rebuilt = self.rebuild_general(action, attribute, effect_type);
                if rebuilt != self.general[index] {
                    self.general[index] = rebuilt;
                    changed = true;
                }
            }
        }
        changed
    }

    fn rebuild_general(&self, action: usize, attribute: usize, effect_type: EffectType) -> TypeHypotheses {
        let discarded = TypeHypotheses { discarded: true, hypotheses: Vec::new() };
        // (terms, effect, failure): a failure (the action changed nothing) is never an example of
        // an effect, only a counter-example to every effect that would have changed something.
        let examples: Vec<(u64, i64, bool)> = self.examples[action]
            .iter()
            .map(|&(terms, s, n)| {
                let (old, new) = (self.table.attributes(s)[attribute], self.table.attributes(n)[attribute]);
                // Distinct states have distinct attributes (the table checks it).
                (terms, effect_type.effect(old, new), s == n)
            })
            .collect();
        let mut effects: Vec<i64> = examples.iter().filter(|x| !x.2).map(|x| x.1).collect();
        effects.sort_unstable();
        effects.dedup();
        if effects.len() > self.k {
            return discarded;
        }
        let mut hypotheses = Vec::with_capacity(effects.len());
        for &effect in &effects {
            let mut specific: Option<Condition> = None;
            for &(terms, e, failure) in &examples {
                if e == effect && !failure {
                    specific =
                        Some(specific.map_or(Condition::exactly(terms, self.all_terms), |c| c.generalize(terms)));
                }
            }
            let specific = specific.expect("every effect has an example");
            let negatives: Vec<u64> = examples.iter().filter(|&&(_, e, _)| e != effect).map(|&(t, _, _)| t).collect();
            if negatives.iter().any(|&t| specific.matches(t)) {
                return discarded; // not a conjunction over the terms
            }
            // Greedy cover: add the literal of `specific` that excludes the most remaining negatives.
            let mut condition = Condition { mask: 0, value: 0 };
            let mut remaining = negatives;
            while !remaining.is_empty() {
                let mut best = (0usize, 0u64);
                let mut bits = specific.mask & !condition.mask;
                while bits != 0 {
                    let bit = bits & bits.wrapping_neg();
                    bits &= bits - 1;
                    let excluded = remaining.iter().filter(|&&t| (t ^ specific.value) & bit != 0).count();
                    if excluded > best.0 {
                        best = (excluded, bit);
                    }
                }
                let bit = best.1;
                condition.mask |= bit;
                condition.value |= specific.value & bit;
                remaining.retain(|&t| condition.matches(t));
            }
            hypotheses.push(EffectHypothesis { condition, effect });
        }
        TypeHypotheses { discarded: false, hypotheses }
    }
}

impl ModelLearner for GeneralConditions {
    fn n_states(&self) -> usize {
        self.table.n_states()
    }

    fn n_actions(&self) -> usize {
        self.n_actions
    }

    fn learn(&mut self, t: &Transition) -> Result<ModelChange, RlError> {
        let reward_changed = self.rewards.learn_checked(&self.table, self.n_actions, t)?;
        Ok(change_of(t, reward_changed | self.learn_transition(t.state, t.action, t.next_state)))
    }

    /// Known where the reward is learned and, unless it ends the episode, the next state too
    /// (not the pessimistic "no change").
    fn knows(&self, state: usize, action: usize) -> bool {
        self.rewards.knows(self.table.terms(state), action, || self.predict_next_state(state, action).is_some())
    }

    fn predict(&self, state: usize, action: usize, outcomes: &mut Vec<Outcome>) -> bool {
        outcomes.clear();
        let (reward, terminal) =
            self.rewards.predict(self.table.terms(state), action).unwrap_or((self.default_reward, false));
        let next_state = self.predict_next_state(state, action).unwrap_or(state);
        outcomes.push(Outcome { probability: 1.0, next_state, reward, terminal });
        true
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::test_worlds::GridTaxi;

    fn step(world: &GridTaxi, state: usize, action: usize) -> Transition {
        let (next_state, reward, terminal) = world.step(state, action);
        Transition { state, action, reward, next_state, terminal }
    }

    fn most_general(world: &GridTaxi) -> GeneralConditions {
        GeneralConditions::new(world, world.n_states(), 6, 3, RewardLearning::Conditions, -1.0).unwrap()
    }

    /// South seen only with one destination: for destination.x, `+= 0` and `:= 4` are both one
    /// hypothesis, a tie. The tie leaves that attribute unchanged; it does not stop the taxi
    /// (it used to make the whole prediction "no change", as if south were unknown).
    #[test]
    fn an_undecided_attribute_keeps_its_value_and_the_rest_still_changes() {
        let world = GridTaxi::classic();
        let mut model = most_general(&world);
        let south = 0;
        for (x, y) in [(1, 3), (1, 2)] {
            let _ = model.learn(&step(&world, world.encode(x, y, 0, 1), south)).unwrap();
        }
        // Another destination, at x = 0: the taxi moves south, the destination stays.
        let from = world.encode(2, 2, 0, 2);
        assert_eq!(model.predict_next_state(from, south), Some(world.encode(2, 1, 0, 2)));
        assert_eq!(world.step(from, south).0, world.encode(2, 1, 0, 2), "and that is the truth");
    }

    /// East seen only with the passenger aboard: `passenger.x += 1` has no counter-example and
    /// its most general condition is "always", which would move a waiting passenger off its
    /// stand, not a state. Keeping that one attribute makes a state: the taxi moves alone.
    #[test]
    fn an_effect_that_makes_no_state_is_dropped_for_that_attribute_only() {
        let world = GridTaxi::classic();
        let mut model = most_general(&world);
        let east = 2;
        for x in [0, 1] {
            let _ = model.learn(&step(&world, world.encode(x, 2, 4, 1), east)).unwrap();
        }
        assert_eq!(model.predict_next_state(world.encode(2, 2, 4, 1), east), Some(world.encode(3, 2, 4, 1)));
        let waiting = world.encode(2, 2, 0, 1);
        assert_eq!(model.predict_next_state(waiting, east), Some(world.encode(3, 2, 0, 1)));
        assert_eq!(world.step(waiting, east).0, world.encode(3, 2, 0, 1), "and that is the truth");
    }

    /// The MBP-Agent says what it cannot predict although its pessimistic model predicts every
    /// pair, and it is confident from a start only once its plan from there is known to the goal.
    #[test]
    fn the_mbp_agent_knows_what_it_does_not_know_and_when_its_plan_reaches_the_goal() {
        use crate::{MbpAgent, MbpParams};
        use help_mdp::Agent;
        let world = GridTaxi::classic();
        let params = MbpParams::new(0.95, -1.0).check().unwrap();
        let mut agent = MbpAgent::doormax(&world, world.n_states(), 6, &params).unwrap();
        let start = world.encode(1, 1, 0, 1);
        assert_eq!(agent.can_predict(start, 0), Some(false), "nothing seen yet");
        assert_eq!(agent.can_predict(world.n_states(), 0), None, "out of range");
        assert_eq!(agent.confident_from(start, 50), Some(false));
        let mut teacher = crate::test_worlds::OptimalTeacher::new(&world.mdp(), 0.95, 50);
        let env = help_mdp::TabularEnvironment::new(world.mdp());
        let mut rng = help_mdp::rng_from_seed(0);
        let mut traces = 0;
        while agent.confident_from(start, 50) != Some(true) && traces < 10 {
            let trace =
                help_mdp::Teacher::review(&mut teacher, &help_mdp::Episode::new(start), &env, &mut rng).unwrap();
            agent.learn_from_trace(&trace);
            assert!(trace.transitions.iter().all(|t| agent.can_predict(t.state, t.action) == Some(true)));
            traces += 1;
            // Then its own episode, as the protocol plays it after the answer: the plan may use
            // pairs the trace generalised to but whose reward it has not seen yet.
            let mut state = start;
            for _ in 0..50 {
                let action = agent.greedy_action(state);
                let (next_state, reward, terminal) = world.step(state, action);
                agent.observe(&Transition { state, action, reward, next_state, terminal });
                if terminal {
                    break;
                }
                state = next_state;
            }
        }
        assert_eq!(agent.confident_from(start, 50), Some(true), "confident after {traces} traces");
        // And rightly so: its greedy plan reaches the goal in the true world.
        let (mut state, mut ended) = (start, false);
        for _ in 0..50 {
            let (next, _, terminal) = world.step(state, agent.greedy_action(state));
            if terminal {
                ended = true;
                break;
            }
            state = next;
        }
        assert!(ended, "the plan it is sure of ends the episode");
        assert_eq!(agent.confident_from(start, 2), Some(false), "but not within 2 steps");
        // Its model's likeliest outcome is given for the pairs it can predict, and is the truth
        // there (Taxi is deterministic); none for a pair it cannot.
        for state in 0..world.n_states() {
            for action in 0..6 {
                let likeliest = agent.likeliest_outcome(state, action);
                if agent.can_predict(state, action) == Some(true) {
                    let (next, _, terminal) = world.step(state, action);
                    assert_eq!(likeliest, Some((next, terminal)), "({state}, {action})");
                } else {
                    assert_eq!(likeliest, None, "({state}, {action})");
                }
            }
        }
        assert_eq!(agent.likeliest_outcome(world.n_states(), 0), None, "out of range");
    }
}
