//! The three online-learning protocols of thesis section 3.3.1 as traits — KWIK
//! ([`KwikLearner`]), mistake bound ([`MistakeBoundLearner`]) and the mistake-bounded predictor
//! ([`MbpLearner`], Definition 3) — and the two adaptors of Proposition 1 that turn a KWIK or an
//! MB learner into an MBP learner ([`KwikToMbp`], [`MbToMbp`]).
//!
//! The concrete learners live next door: `conjunction` (MB and KWIK conjunctions) and
//! `kwik_tabular` (KWIK transition and reward tables). The OO-MDP model learners (`doormax`,
//! `stochastic_effects`) use the same ideas but are specialised to whole transitions, for speed.

use crate::RlError;

/// A KWIK ("knows what it knows") learner (Li, Littman and Walsh 2008; thesis section 3.3.1.1).
///
/// For each input it either predicts or says "I don't know" (`None`). Every prediction it makes
/// must be accurate; the number of `None`s is bounded. It is shown a label only after a `None`:
/// callers follow [`KwikLearner::predict`] returning `None` with one [`KwikLearner::learn`].
pub trait KwikLearner {
    /// The inputs x_t.
    type Input: ?Sized;
    /// What it predicts, y_hat_t.
    type Prediction;
    /// What it observes after "I don't know", z_t (perhaps a noisy sample of the label).
    type Label: ?Sized;

    /// A prediction, or `None` for "I don't know".
    fn predict(&self, input: &Self::Input) -> Option<Self::Prediction>;

    /// Learns from the label of an input it did not know.
    ///
    /// # Errors
    /// An input or label the learner cannot represent (e.g. an index out of range).
    fn learn(&mut self, input: &Self::Input, label: &Self::Label) -> Result<(), RlError>;
}

/// A mistake-bound learner (Littlestone 1988; thesis section 3.3.1.2).
///
/// It always predicts and is shown the true label of a deterministic target; it may be wrong a
/// bounded number of times. [`MistakeBoundLearner::n_mistakes`] counts the mistakes it noticed
/// while learning.
pub trait MistakeBoundLearner {
    /// The inputs.
    type Input: ?Sized;
    /// The labels (predictions and true labels have the same type).
    type Label;

    /// The prediction for `input` (never "I don't know").
    fn predict(&self, input: &Self::Input) -> Self::Label;

    /// Learns from the true label of `input`.
    ///
    /// # Errors
    /// An input the learner cannot represent.
    fn learn(&mut self, input: &Self::Input, label: &Self::Label) -> Result<(), RlError>;

    /// Mistakes noticed so far: labels that differed from what it would have predicted.
    fn n_mistakes(&self) -> usize;
}

/// A mistake-bounded predictor (thesis Definition 3; Walsh, Subramanian, Littman and Diuk 2010).
///
/// It always predicts, receives a (perhaps noisy) label after every prediction, and makes a
/// bounded number of mistakes. The MBP-Agent (thesis Algorithm 2) learns its model with these.
pub trait MbpLearner {
    /// The inputs.
    type Input: ?Sized;
    /// What it predicts.
    type Prediction;
    /// What it observes after each prediction.
    type Label: ?Sized;

    /// The prediction for `input` (never "I don't know").
    fn predict(&self, input: &Self::Input) -> Self::Prediction;

    /// Learns from the label observed for `input`.
    ///
    /// # Errors
    /// An input or label the learner cannot represent.
    fn learn(&mut self, input: &Self::Input, label: &Self::Label) -> Result<(), RlError>;
}

/// Proposition 1, KWIK half: a KWIK learner used as an MBP learner.
///
/// Where the KWIK learner says "I don't know" it predicts a fixed `default` (pessimistic in the
/// MBP-Agent: e.g. "no change"); the underlying learner is shown a label only when it said "I
/// don't know", exactly as the KWIK protocol requires, although the MBP learner receives every
/// label.
#[derive(Debug, Clone, PartialEq)]
pub struct KwikToMbp<L: KwikLearner> {
    learner: L,
    default: L::Prediction,
    n_labels: usize,
    n_shown: usize,
}

impl<L: KwikLearner> KwikToMbp<L> {
    /// Wraps `learner`, predicting `default` where it does not know.
    pub fn new(learner: L, default: L::Prediction) -> Self {
        Self { learner, default, n_labels: 0, n_shown: 0 }
    }

    /// The underlying KWIK learner.
    pub fn inner(&self) -> &L {
        &self.learner
    }

    /// The default prediction.
    pub fn default_prediction(&self) -> &L::Prediction {
        &self.default
    }

    /// Labels received.
    pub fn n_labels(&self) -> usize {
        self.n_labels
    }

    /// Labels passed on to the KWIK learner (each followed one of its "I don't know"s).
    pub fn n_shown(&self) -> usize {
        self.n_shown
    }
}

impl<L: KwikLearner> MbpLearner for KwikToMbp<L>
where
    L::Prediction: Clone,
{
    type Input = L::Input;
    type Prediction = L::Prediction;
    type Label = L::Label;

    fn predict(&self, input: &Self::Input) -> Self::Prediction {
        self.learner.predict(input).unwrap_or_else(|| self.default.clone())
    }

    fn learn(&mut self, input: &Self::Input, label: &Self::Label) -> Result<(), RlError> {
        if self.learner.predict(input).is_none() {
            self.learner.learn(input, label)?;
            self.n_shown += 1;
        }
        self.n_labels += 1;
        Ok(())
    }
}

/// Proposition 1, MB half: a mistake-bound learner used as an MBP learner. MB targets are
/// deterministic, so the labels are the true ones and the two protocols line up: this only
/// forwards.
#[derive(Debug, Clone, PartialEq)]
pub struct MbToMbp<L> {
    learner: L,
}

impl<L: MistakeBoundLearner> MbToMbp<L> {
    /// Wraps `learner`.
    pub fn new(learner: L) -> Self {
        Self { learner }
    }

    /// The underlying MB learner.
    pub fn inner(&self) -> &L {
        &self.learner
    }
}

impl<L: MistakeBoundLearner> MbpLearner for MbToMbp<L> {
    type Input = L::Input;
    type Prediction = L::Label;
    type Label = L::Label;

    fn predict(&self, input: &Self::Input) -> Self::Prediction {
        self.learner.predict(input)
    }

    fn learn(&mut self, input: &Self::Input, label: &Self::Label) -> Result<(), RlError> {
        self.learner.learn(input, label)
    }
}
