//! Learning conjunctions over `n` boolean inputs (thesis section 3.3.3), the class that separates
//! autonomous from apprenticeship learning: [`MbConjunction`], the mistake-bound elimination
//! learner, and [`KwikConjunctions`], the KWIK enumeration learner for conjunctions of at most
//! `k` literals.
//!
//! Inputs are bit sets (`u64`, bit `i` = input `i`), the form `help_mdp::ObjectView::terms`
//! gives; the combination lock's "unlock works" is such a conjunction over its tumbler terms.
//! Both learners implement the traits of `online`.

use crate::online::{KwikLearner, MistakeBoundLearner};
use crate::RlError;

/// The most hypotheses [`KwikConjunctions`] will enumerate.
pub const MAX_ENUMERATED_HYPOTHESES: usize = 1 << 22;

/// A conjunction of literals: `x_i` for every bit of `positive`, `not x_i` for every bit of
/// `negative`. With a bit in both it is unsatisfiable (false everywhere).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub struct Conjunction {
    /// Inputs that must be true.
    pub positive: u64,
    /// Inputs that must be false.
    pub negative: u64,
}

impl Conjunction {
    /// The empty conjunction (true everywhere).
    pub const TRUE: Self = Self { positive: 0, negative: 0 };

    /// Whether `input` satisfies every literal.
    pub fn holds(&self, input: u64) -> bool {
        input & self.positive == self.positive && input & self.negative == 0
    }

    /// Number of literals.
    pub fn n_literals(&self) -> u32 {
        self.positive.count_ones() + self.negative.count_ones()
    }
}

/// All `n_inputs` bits set.
pub(crate) fn full_mask(n_inputs: usize) -> u64 {
    if n_inputs >= 64 {
        u64::MAX
    } else {
        (1u64 << n_inputs) - 1
    }
}

fn check_n_inputs(n_inputs: usize) -> Result<(), RlError> {
    if !(1..=64).contains(&n_inputs) {
        return Err(RlError::BadParameter {
            name: "n_inputs",
            value: n_inputs.to_string(),
            expected: "between 1 and 64 boolean inputs (one bit of a u64 each)",
        });
    }
    Ok(())
}

fn check_input(input: u64, n_inputs: usize) -> Result<(), RlError> {
    if input & !full_mask(n_inputs) != 0 {
        return Err(RlError::BadParameter {
            name: "input",
            value: format!("{input:#b}"),
            expected: "a bit set using only the learner's n_inputs lowest bits: build the learner with the view's number of terms",
        });
    }
    Ok(())
}

/// The mistake-bound conjunction learner (Littlestone 1988; Valiant 1984; Kearns and Vazirani
/// 1994; thesis section 3.3.3).
///
/// ## The algorithm
/// Start with all 2n literals (`x_i` and `not x_i` for every input, so it predicts false
/// everywhere). On a positive example keep only the literals true in it. Predict true exactly
/// when every kept literal holds. Negative examples teach nothing and are ignored. The target's
/// own literals are never dropped, so it never predicts true wrongly; every mistake is a missed
/// positive, the first removes n literals and each later one at least one more: at most n + 1
/// mistakes on any sequence labelled by a conjunction.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct MbConjunction {
    n_inputs: usize,
    kept: Conjunction,
    n_mistakes: usize,
    n_positives: usize,
}

impl MbConjunction {
    /// A learner over `n_inputs` boolean inputs (1 to 64).
    ///
    /// # Errors
    /// `n_inputs` outside 1..=64.
    pub fn new(n_inputs: usize) -> Result<Self, RlError> {
        check_n_inputs(n_inputs)?;
        let all = full_mask(n_inputs);
        Ok(Self { n_inputs, kept: Conjunction { positive: all, negative: all }, n_mistakes: 0, n_positives: 0 })
    }

    /// Number of inputs.
    pub fn n_inputs(&self) -> usize {
        self.n_inputs
    }

    /// The literals kept so far (all 2n before the first positive example).
    pub fn kept(&self) -> Conjunction {
        self.kept
    }

    /// Positive examples seen.
    pub fn n_positives(&self) -> usize {
        self.n_positives
    }
}

impl MistakeBoundLearner for MbConjunction {
    type Input = u64;
    type Label = bool;

    fn predict(&self, input: &u64) -> bool {
        self.kept.holds(*input)
    }

    fn learn(&mut self, input: &u64, label: &bool) -> Result<(), RlError> {
        check_input(*input, self.n_inputs)?;
        if self.predict(input) != *label {
            self.n_mistakes += 1;
        }
        if *label {
            self.n_positives += 1;
            self.kept.positive &= *input;
            self.kept.negative &= !*input & full_mask(self.n_inputs);
        }
        Ok(())
    }

    fn n_mistakes(&self) -> usize {
        self.n_mistakes
    }
}

/// The KWIK enumeration learner for conjunctions of at most `k` literals (Li, Littman and Walsh
/// 2008; thesis section 3.3.3).
///
/// ## The algorithm
/// Keep every conjunction of at most `k` literals over the n inputs (each input absent, positive
/// or negative), sum_{j <= k} C(n, j) 2^j of them. Predict only when all surviving hypotheses
/// agree, else say "I don't know"; on a label, drop every hypothesis that disagrees with it.
/// Each "I don't know" removes at least one hypothesis, so there are at most |H| - 1 of them
/// and no prediction is ever wrong when the target is in the class. With k = n this is
/// exponential in n: the reason an autonomous KWIK agent needs exponentially many tries to open
/// the combination lock. If every hypothesis has been eliminated (the target is not a
/// k-conjunction), it says "I don't know" forever.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct KwikConjunctions {
    n_inputs: usize,
    k: usize,
    hypotheses: Vec<Conjunction>,
    n_dont_know: usize,
}

impl KwikConjunctions {
    /// All conjunctions of at most `k` literals over `n_inputs` inputs.
    ///
    /// # Errors
    /// `n_inputs` outside 1..=64, `k = 0` or `k > n_inputs`, or more than
    /// [`MAX_ENUMERATED_HYPOTHESES`] hypotheses (use [`MbConjunction`] for long conjunctions).
    pub fn new(n_inputs: usize, k: usize) -> Result<Self, RlError> {
        check_n_inputs(n_inputs)?;
        if k == 0 || k > n_inputs {
            return Err(RlError::BadParameter {
                name: "k",
                value: k.to_string(),
                expected: "between 1 and n_inputs literals per conjunction",
            });
        }
        let count = Self::class_size(n_inputs, k);
        if count > MAX_ENUMERATED_HYPOTHESES {
            return Err(RlError::BadParameter {
                name: "k",
                value: format!("{k} (with {n_inputs} inputs: {count} hypotheses)"),
                expected: "a class of at most 2^22 conjunctions: lower k, or learn long conjunctions with the mistake-bound MbConjunction",
            });
        }
        let mut hypotheses = Vec::with_capacity(count);
        enumerate(n_inputs, k, 0, Conjunction::TRUE, &mut hypotheses);
        Ok(Self { n_inputs, k, hypotheses, n_dont_know: 0 })
    }

    /// |H| = sum_{j <= k} C(n, j) 2^j, saturating.
    pub fn class_size(n_inputs: usize, k: usize) -> usize {
        // j = 0: the empty conjunction; then C(n, j) 2^j for j = 1..=k.
        let mut total: usize = 1;
        let mut binomial: usize = 1; // C(n, j); once saturated, the total is huge anyway
        for j in 1..=k.min(n_inputs) {
            binomial = binomial.saturating_mul(n_inputs - j + 1) / j;
            total = total.saturating_add(binomial.saturating_mul(1usize.checked_shl(j as u32).unwrap_or(usize::MAX)));
        }
        total
    }

    /// Number of inputs.
    pub fn n_inputs(&self) -> usize {
        self.n_inputs
    }

    /// The largest number of literals per hypothesis.
    pub fn k(&self) -> usize {
        self.k
    }

    /// The hypotheses still consistent with every label.
    pub fn hypotheses(&self) -> &[Conjunction] {
        &self.hypotheses
    }

    /// Labels learned from (each followed an "I don't know").
    pub fn n_dont_know(&self) -> usize {
        self.n_dont_know
    }
}

fn enumerate(n_inputs: usize, budget: usize, from: usize, current: Conjunction, out: &mut Vec<Conjunction>) {
    out.push(current);
    if budget == 0 {
        return;
    }
    for i in from..n_inputs {
        let bit = 1u64 << i;
        enumerate(n_inputs, budget - 1, i + 1, Conjunction { positive: current.positive | bit, ..current }, out);
        enumerate(n_inputs, budget - 1, i + 1, Conjunction { negative: current.negative | bit, ..current }, out);
    }
}

impl KwikLearner for KwikConjunctions {
    type Input = u64;
    type Prediction = bool;
    type Label = bool;

    fn predict(&self, input: &u64) -> Option<bool> {
        let first = self.hypotheses.first()?.holds(*input);
        self.hypotheses.iter().all(|h| h.holds(*input) == first).then_some(first)
    }

    fn learn(&mut self, input: &u64, label: &bool) -> Result<(), RlError> {
        check_input(*input, self.n_inputs)?;
        self.n_dont_know += 1;
        self.hypotheses.retain(|h| h.holds(*input) == *label);
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::online::{KwikToMbp, MbToMbp, MbpLearner};
    use proptest::prelude::*;

    fn target_strategy(n: usize) -> impl Strategy<Value = Conjunction> {
        (0u64..(1 << n), 0u64..(1 << n)).prop_map(|(p, q)| Conjunction { positive: p & !q, negative: q & !p })
    }

    proptest! {
        /// At most n + 1 mistakes on any sequence labelled by any conjunction, all on positives.
        #[test]
        fn mb_conjunction_makes_at_most_n_plus_one_mistakes(
            target in target_strategy(10),
            inputs in prop::collection::vec(0u64..1024, 0..300),
        ) {
            let mut learner = MbConjunction::new(10).unwrap();
            for x in inputs {
                let label = target.holds(x);
                let predicted = learner.predict(&x);
                prop_assert!(!predicted || label, "never a false positive");
                learner.learn(&x, &label).unwrap();
            }
            prop_assert!(learner.n_mistakes() <= 11);
        }

        /// KWIK enumeration never predicts wrongly and says "I don't know" at most |H| - 1 times.
        #[test]
        fn kwik_enumeration_is_never_wrong(
            target in target_strategy(5).prop_filter("at most 2 literals", |c| c.n_literals() <= 2),
            inputs in prop::collection::vec(0u64..32, 0..200),
        ) {
            let mut learner = KwikConjunctions::new(5, 2).unwrap();
            let size = learner.hypotheses().len();
            for x in inputs {
                let label = target.holds(x);
                match learner.predict(&x) {
                    Some(p) => prop_assert_eq!(p, label),
                    None => learner.learn(&x, &label).unwrap(),
                }
            }
            prop_assert!(learner.n_dont_know() < size);
            prop_assert!(learner.hypotheses().contains(&target));
        }
    }

    #[test]
    fn one_positive_example_teaches_exactly_its_literals() {
        let mut learner = MbConjunction::new(4).unwrap();
        assert!(!learner.predict(&0b1010));
        learner.learn(&0b1010, &true).unwrap();
        assert_eq!(learner.kept(), Conjunction { positive: 0b1010, negative: 0b0101 });
        assert!(learner.predict(&0b1010) && !learner.predict(&0b1011));
        assert_eq!(learner.n_mistakes(), 1);
        learner.learn(&0b0000, &false).unwrap();
        assert_eq!(learner.kept(), Conjunction { positive: 0b1010, negative: 0b0101 }, "negatives teach nothing");
    }

    #[test]
    fn class_size_counts_signed_subsets() {
        assert_eq!(KwikConjunctions::class_size(3, 1), 1 + 6);
        assert_eq!(KwikConjunctions::class_size(3, 3), 27);
        assert_eq!(KwikConjunctions::new(3, 3).unwrap().hypotheses().len(), 27);
        assert_eq!(KwikConjunctions::new(6, 2).unwrap().hypotheses().len(), KwikConjunctions::class_size(6, 2));
    }

    #[test]
    fn a_full_length_lock_costs_kwik_exponentially_many_dont_knows() {
        // Target: all 8 tumblers set. Negative examples rule out few hypotheses.
        let n = 8;
        let target = Conjunction { positive: full_mask(n), negative: 0 };
        let mut kwik = KwikConjunctions::new(n, n).unwrap();
        for x in 0..(1u64 << n) {
            if kwik.predict(&x).is_none() {
                kwik.learn(&x, &target.holds(x)).unwrap();
            }
        }
        assert!(kwik.n_dont_know() >= 1 << (n - 1), "{}", kwik.n_dont_know());
    }

    #[test]
    fn kwik_to_mbp_shows_only_labels_after_dont_know() {
        let mut mbp = KwikToMbp::new(KwikConjunctions::new(3, 1).unwrap(), false);
        let target = Conjunction { positive: 0b001, negative: 0 };
        let mut expected_shown = 0;
        for x in [0b000u64, 0b001, 0b011, 0b000, 0b111, 0b110, 0b101, 0b001] {
            let unknown = mbp.inner().predict(&x).is_none();
            let before = mbp.inner().hypotheses().to_vec();
            let prediction = mbp.predict(&x);
            if !unknown {
                assert_eq!(prediction, target.holds(x));
            }
            mbp.learn(&x, &target.holds(x)).unwrap();
            if unknown {
                expected_shown += 1;
            } else {
                assert_eq!(mbp.inner().hypotheses(), &before[..], "a known input teaches the KWIK learner nothing");
            }
        }
        assert_eq!(mbp.n_shown(), expected_shown);
        assert_eq!(mbp.inner().n_dont_know(), expected_shown);
        assert_eq!(mbp.n_labels(), 8);
        assert!(mbp.n_shown() < 8);
    }

    #[test]
    fn mb_to_mbp_forwards() {
        let mut mbp = MbToMbp::new(MbConjunction::new(2).unwrap());
        assert!(!mbp.predict(&0b11));
        mbp.learn(&0b11, &true).unwrap();
        assert!(mbp.predict(&0b11));
        assert_eq!(mbp.inner().n_mistakes(), 1);
    }

    #[test]
    fn bad_parameters_and_inputs_are_errors() {
        assert!(MbConjunction::new(0).is_err());
        assert!(MbConjunction::new(65).is_err());
        assert!(KwikConjunctions::new(4, 0).is_err());
        assert!(KwikConjunctions::new(4, 5).is_err());
        assert!(matches!(KwikConjunctions::new(40, 20), Err(RlError::BadParameter { name: "k", .. })));
        let mut mb = MbConjunction::new(3).unwrap();
        assert!(mb.learn(&0b1000, &true).is_err());
        assert_eq!(mb.kept(), MbConjunction::new(3).unwrap().kept());
        let mut kwik = KwikConjunctions::new(3, 1).unwrap();
        assert!(kwik.learn(&0b1000, &true).is_err());
        assert!(MbConjunction::new(64).unwrap().learn(&u64::MAX, &true).is_ok());
    }
}
