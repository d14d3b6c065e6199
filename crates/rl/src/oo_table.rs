//! What the OO-MDP learners read of a domain, computed once: every state's attributes and term
//! bits from a [`help_mdp::ObjectView`], and the way back from attributes to a state index
//! ([`OoTable`]); plus the KWIK reward table keyed by (term bits, action) that DOORmax and its
//! MBP counterpart share ([`TermRewards`]).
//!
//! Precomputing the view makes a model's prediction a few array reads and one hash lookup, which
//! is what keeps a DOORmax step (re-planning included) far below a millisecond; the learners
//! then hold no reference to the domain.

use crate::RlError;
use help_mdp::ObjectView;
use std::collections::HashMap;

/// Every state's attributes and terms, and the inverse map from attributes to states.
#[derive(Debug, Clone, PartialEq)]
pub struct OoTable {
    n_states: usize,
    n_attributes: usize,
    n_terms: usize,
    attributes: Vec<i64>,
    terms: Vec<u64>,
    index: HashMap<Box<[i64]>, usize>,
}

impl OoTable {
    /// Reads states `0..n_states` through `view`.
    ///
    /// # Errors
    /// `n_states = 0`, more than 64 terms, a state whose attributes are not one value per
    /// attribute name, or two states with the same attributes (the learners could not tell them
    /// apart), or a view whose `state_from_attributes` disagrees with its `attributes`.
    pub fn new(view: &dyn ObjectView, n_states: usize) -> Result<Self, RlError> {
        if n_states == 0 {
            return Err(RlError::BadParameter {
                name: "n_states",
                value: "0".into(),
                expected: "at least 1: use the environment's n_states",
            });
        }
        let n_attributes = view.attribute_names().len();
        let n_terms = view.term_names().len();
        if n_terms > 64 {
            return Err(RlError::BadParameter {
                name: "n_terms",
                value: n_terms.to_string(),
                expected: "at most 64 terms (one bit of a u64 each)",
            });
        }
        let mut attributes = Vec::with_capacity(n_states * n_attributes);
        let mut terms = Vec::with_capacity(n_states);
        let mut index = HashMap::with_capacity(n_states);
        for state in 0..n_states {
            let values = view.attributes(state);
            if values.len() != n_attributes {
                return Err(RlError::BadParameter {
                    name: "view attributes",
                    value: format!("state {state} has {} values for {n_attributes} attribute names", values.len()),
                    expected: "one value per attribute for every state 0..n_states: check n_states against the domain",
                });
            }
            if view.state_from_attributes(&values) != Some(state) {
                return Err(RlError::BadParameter {
                    name: "view attributes",
                    value: format!(
                        "state {state} has attributes {values:?} that map back to {:?}",
                        view.state_from_attributes(&values)
                    ),
                    expected:
                        "a view whose state_from_attributes inverts attributes (distinct states, distinct attributes)",
                });
            }
            attributes.extend_from_slice(&values);
            terms.push(view.terms(state));
            index.insert(values.into_boxed_slice(), state);
        }
        Ok(Self { n_states, n_attributes, n_terms, attributes, terms, index })
    }

    /// Number of states.
    pub fn n_states(&self) -> usize {
        self.n_states
    }

    /// Number of attributes per state.
    pub fn n_attributes(&self) -> usize {
        self.n_attributes
    }

    /// Number of terms.
    pub fn n_terms(&self) -> usize {
        self.n_terms
    }

    /// The attributes of `state`. Panics if `state` is out of range.
    pub fn attributes(&self, state: usize) -> &[i64] {
        &self.attributes[state * self.n_attributes..(state + 1) * self.n_attributes]
    }

    /// The term bits of `state`. Panics if `state` is out of range.
    pub fn terms(&self, state: usize) -> u64 {
        self.terms[state]
    }

    /// The state with these attributes, if any.
    pub fn state(&self, attributes: &[i64]) -> Option<usize> {
        self.index.get(attributes).copied()
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Default)]
struct RewardCounts {
    n: usize,
    reward_sum: f64,
    n_terminal: usize,
}

/// Rewards and terminations learned as a KWIK table keyed by (term bits, action), known after
/// `m` samples per key (mean reward; terminal when most samples were).
///
/// DOORmax (Diuk, Cohen and Littman 2008) assumes rewards are learned separately; in Taxi they
/// are a function of the terms and the action (-1 a step, -10 for a misplaced pickup or
/// dropoff, +20 and the end for a dropoff on the destination with the passenger), so one sample
/// per term configuration and action suffices: far fewer keys than (state, action) pairs.
/// Once a key is known it is frozen, as in R-Max.
#[derive(Debug, Clone, PartialEq)]
pub struct TermRewards {
    n_actions: usize,
    m: usize,
    mask: u64,
    counts: HashMap<(u64, usize), RewardCounts>,
}

impl TermRewards {
    /// A table for `n_actions` actions keyed by the terms selected by `mask`, known after `m`
    /// samples.
    ///
    /// # Errors
    /// `n_actions = 0` or `m = 0`.
    pub fn new(n_actions: usize, m: usize, mask: u64) -> Result<Self, RlError> {
        crate::greedy::check_sizes(1, n_actions)?;
        crate::model::check_m(m)?;
        Ok(Self { n_actions, m, mask, counts: HashMap::new() })
    }

    /// Records a reward; returns whether that made its key known.
    ///
    /// # Errors
    /// An action out of range or a non-finite reward.
    pub fn record(&mut self, terms: u64, action: usize, reward: f64, terminal: bool) -> Result<bool, RlError> {
        if action >= self.n_actions {
            return Err(RlError::ActionOutOfRange { action, n_actions: self.n_actions });
        }
        if !reward.is_finite() {
            return Err(RlError::NonFiniteReward { state: terms as usize, action, reward });
        }
        let entry = self.counts.entry((terms & self.mask, action)).or_default();
        if entry.n >= self.m {
            return Ok(false);
        }
        entry.n += 1;
        entry.reward_sum += reward;
        entry.n_terminal += usize::from(terminal);
        Ok(entry.n == self.m)
    }

    /// `(mean reward, terminal)` once the key has `m` samples, `None` ("I don't know") before.
    pub fn predict(&self, terms: u64, action: usize) -> Option<(f64, bool)> {
        let c = self.counts.get(&(terms & self.mask, action))?;
        (c.n >= self.m).then(|| (c.reward_sum / c.n as f64, 2 * c.n_terminal > c.n))
    }

    /// Number of keys known.
    pub fn n_known(&self) -> usize {
        self.counts.values().filter(|c| c.n >= self.m).count()
    }
}

/// One reward hypothesis of [`ConditionRewards`]: under `condition` (a conjunction over the
/// terms, see [`crate::doormax::Condition`]) the action pays `reward` and ends the episode if
/// `terminal`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RewardHypothesis {
    /// When it applies.
    pub condition: crate::doormax::Condition,
    /// The reward.
    pub reward: f64,
    /// Whether the episode ends.
    pub terminal: bool,
}

/// Rewards learned as conditions over the terms, per action, in the style of DOORmax's effects:
/// a disjunction of conjunctions per reward value.
///
/// ## The algorithm
/// Every (terms, action) example is kept (the first reward seen for it: rewards are taken to be
/// deterministic). The hypotheses of an action are rebuilt when it gets an example for new
/// terms: examples are taken in order of their terms; each joins the first hypothesis of its own
/// value whose condition, generalised by intersection with it, still matches no example of
/// another value; otherwise it starts a hypothesis with its exact terms. Prediction: the value
/// every matching hypothesis agrees on, `None` if none matches or they disagree. This
/// generalises across term configurations the table [`TermRewards`] must see one by one (the
/// +20 dropoff is learned at one destination and predicted at all), at the price of possible
/// mistakes where it over-generalises: right for an MBP learner, which may err a bounded number
/// of times, not for a KWIK one.
#[derive(Debug, Clone, PartialEq)]
pub struct ConditionRewards {
    n_actions: usize,
    all_terms: u64,
    examples: Vec<std::collections::BTreeMap<u64, (f64, bool)>>,
    hypotheses: Vec<Vec<RewardHypothesis>>,
}

impl ConditionRewards {
    /// A learner for `n_actions` actions over `n_terms` terms.
    ///
    /// # Errors
    /// `n_actions = 0` or more than 64 terms.
    pub fn new(n_actions: usize, n_terms: usize) -> Result<Self, RlError> {
        crate::greedy::check_sizes(1, n_actions)?;
        if n_terms > 64 {
            return Err(RlError::BadParameter {
                name: "n_terms",
                value: n_terms.to_string(),
                expected: "at most 64 terms (one bit of a u64 each)",
            });
        }
        let all_terms = if n_terms == 0 { 0 } else { crate::conjunction::full_mask(n_terms) };
        Ok(Self {
            n_actions,
            all_terms,
            examples: vec![Default::default(); n_actions],
            hypotheses: vec![Vec::new(); n_actions],
        })
    }

    /// Records a reward; returns whether the action's hypotheses changed.
    ///
    /// # Errors
    /// An action out of range or a non-finite reward.
    pub fn record(&mut self, terms: u64, action: usize, reward: f64, terminal: bool) -> Result<bool, RlError> {
        if action >= self.n_actions {
            return Err(RlError::ActionOutOfRange { action, n_actions: self.n_actions });
        }
        if !reward.is_finite() {
            return Err(RlError::NonFiniteReward { state: terms as usize, action, reward });
        }
        let terms = terms & self.all_terms;
        if self.examples[action].contains_key(&terms) {
            return Ok(false);
        }
        self.examples[action].insert(terms, (reward, terminal));
        let before = std::mem::take(&mut self.hypotheses[action]);
        let mut hypotheses: Vec<RewardHypothesis> = Vec::new();
        let examples = &self.examples[action];
        for (&t, &(r, term)) in examples {
            let joined = hypotheses.iter().position(|h| {
                let general = h.condition.generalize(t);
                same_value(h.reward, h.terminal, r, term)
                    && examples.iter().all(|(&u, &(r2, term2))| same_value(r, term, r2, term2) || !general.matches(u))
            });
            if let Some(i) = joined {
                hypotheses[i].condition = hypotheses[i].condition.generalize(t);
            }
            if joined.is_none() {
                hypotheses.push(RewardHypothesis {
                    condition: crate::doormax::Condition::exactly(t, self.all_terms),
                    reward: r,
                    terminal: term,
                });
            }
        }
        let changed = hypotheses != before;
        self.hypotheses[action] = hypotheses;
        Ok(changed)
    }

    /// `(reward, terminal)` on which every matching hypothesis agrees; `None` if none matches or
    /// they disagree.
    pub fn predict(&self, terms: u64, action: usize) -> Option<(f64, bool)> {
        let mut found: Option<(f64, bool)> = None;
        for h in self.hypotheses[action].iter().filter(|h| h.condition.matches(terms & self.all_terms)) {
            match found {
                Some((r, t)) if !same_value(r, t, h.reward, h.terminal) => return None,
                _ => found = Some((h.reward, h.terminal)),
            }
        }
        found
    }

    /// The hypotheses of one action. Panics if out of range.
    pub fn hypotheses(&self, action: usize) -> &[RewardHypothesis] {
        &self.hypotheses[action]
    }
}

fn same_value(r1: f64, t1: bool, r2: f64, t2: bool) -> bool {
    t1 == t2 && (r1 - r2).abs() <= 1e-9 * (1.0 + r1.abs().max(r2.abs()))
}
