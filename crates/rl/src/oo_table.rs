//! What the OO-MDP learners read of a domain, computed once: every state's attributes and term
//! bits from a [`help_mdp::ObjectView`], and the way back from attributes to a state index
//! ([`OoTable`]); plus the KWIK reward table keyed by (term bits, action) that DOORmax and its
//! MBP counterpart share ([`TermRewards`]).
//!
//! Precomputing the view makes a model's prediction a few array reads and one index lookup
//! (a dense mixed-radix table where the attributes' ranges allow, a hash map otherwise), which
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
    index: AttributeIndex,
}

/// The way back from attributes to a state.
#[derive(Debug, Clone, PartialEq)]
enum AttributeIndex {
    /// Every attribute within `low[i] .. low[i] + radix[i]`: the state of a combination is one
    /// read at its mixed-radix offset (`u32::MAX`: no state has it).
    Dense { low: Vec<i64>, radix: Vec<u64>, cells: Vec<u32> },
    /// For views whose attribute ranges span too many combinations for a dense table.
    Hashed(HashMap<Box<[i64]>, usize>),
}

/// A dense index is used when it has at most this many cells per state (and at most
/// [`MAX_DENSE_CELLS`], 64 MiB): the 5 x 5 Taxi's view fills 1 in 62 cells of its box, the
/// 10 x 10 Taxi's 1 in 280 (2 million cells, 8 MiB).
const DENSE_CELLS_PER_STATE: u64 = 512;
const MAX_DENSE_CELLS: u64 = 1 << 24;

impl AttributeIndex {
    fn new(attributes: &[i64], n_attributes: usize, n_states: usize) -> Self {
        let mut low = vec![i64::MAX; n_attributes];
        let mut high = vec![i64::MIN; n_attributes];
        for values in attributes.chunks(n_attributes.max(1)).take(n_states) {
            for (i, &v) in values.iter().enumerate() {
                low[i] = low[i].min(v);
                high[i] = high[i].max(v);
            }
        }
        if n_states >= u32::MAX as usize {
            return Self::hashed(attributes, n_attributes, n_states);
        }
        let limit = (DENSE_CELLS_PER_STATE * n_states as u64).clamp(1 << 16, MAX_DENSE_CELLS);
        let mut radix = Vec::with_capacity(n_attributes);
        let mut cells = 1u64;
        for (&l, &h) in low.iter().zip(&high) {
            let r = (h as i128 - l as i128 + 1) as u128;
            cells = match u64::try_from(r).ok().and_then(|r| cells.checked_mul(r)) {
                Some(c) if c <= limit => c,
                _ => return Self::hashed(attributes, n_attributes, n_states),
            };
            radix.push(r as u64);
        }
        let mut index = Self::Dense { low, radix, cells: vec![u32::MAX; cells as usize] };
        for state in 0..n_states {
            let offset = index.offset(&attributes[state * n_attributes..(state + 1) * n_attributes]);
            if let (Self::Dense { cells, .. }, Some(offset)) = (&mut index, offset) {
                cells[offset] = state as u32;
            }
        }
        index
    }

    fn hashed(attributes: &[i64], n_attributes: usize, n_states: usize) -> Self {
        let mut index = HashMap::with_capacity(n_states);
        for state in 0..n_states {
            index.insert(attributes[state * n_attributes..(state + 1) * n_attributes].into(), state);
        }
        Self::Hashed(index)
    }

    /// The dense offset of `values`, `None` if one is outside its range (or the index is hashed).
    fn offset(&self, values: &[i64]) -> Option<usize> {
        let Self::Dense { low, radix, .. } = self else { return None };
        if values.len() != low.len() {
            return None;
        }
        let mut offset = 0u64;
        for ((&v, &l), &r) in values.iter().zip(low).zip(radix) {
            let digit = v.wrapping_sub(l) as u64;
            if digit >= r {
                return None;
            }
            offset = offset * r + digit;
        }
        Some(offset as usize)
    }

    fn state(&self, values: &[i64]) -> Option<usize> {
        match self {
            Self::Dense { cells, .. } => {
                let cell = cells[self.offset(values)?];
                (cell != u32::MAX).then_some(cell as usize)
            }
            Self::Hashed(index) => index.get(values).copied(),
        }
    }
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
        }
        let index = AttributeIndex::new(&attributes, n_attributes, n_states);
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
        self.index.state(attributes)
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

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;
    use std::collections::BTreeSet;

    proptest! {
        /// The dense index finds exactly the states the hash map finds, for the states' own
        /// attributes and for combinations next to them or far outside every range.
        #[test]
        fn the_dense_index_answers_as_the_hash_map(
            rows in proptest::collection::btree_set(proptest::collection::vec(-3i64..4, 3), 1..60),
            queries in proptest::collection::vec(proptest::collection::vec(-6i64..7, 3), 0..80),
        ) {
            let rows: Vec<Vec<i64>> = rows.into_iter().collect();
            let flat: Vec<i64> = rows.concat();
            let dense = AttributeIndex::new(&flat, 3, rows.len());
            let is_dense = matches!(dense, AttributeIndex::Dense { .. });
            prop_assert!(is_dense, "small ranges give a dense index");
            let hashed = AttributeIndex::hashed(&flat, 3, rows.len());
            for (state, row) in rows.iter().enumerate() {
                prop_assert_eq!(dense.state(row), Some(state));
            }
            let far = [vec![i64::MIN, 0, 0], vec![0, i64::MAX, 0], vec![0, 0]];
            for q in queries.iter().chain(&far) {
                prop_assert_eq!(dense.state(q), hashed.state(q), "{:?}", q);
            }
        }
    }

    /// Attributes spread over a range too wide for a dense table fall back to the hash map.
    #[test]
    fn wide_ranges_use_the_hash_map() {
        let rows: BTreeSet<[i64; 2]> = [[0, 0], [1 << 40, 5], [-(1 << 40), 7]].into_iter().collect();
        let flat: Vec<i64> = rows.iter().flatten().copied().collect();
        let index = AttributeIndex::new(&flat, 2, rows.len());
        assert!(matches!(index, AttributeIndex::Hashed(_)));
        for (state, row) in rows.iter().enumerate() {
            assert_eq!(index.state(row), Some(state));
        }
        assert_eq!(index.state(&[1, 0]), None);
    }
}
