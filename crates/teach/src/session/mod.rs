//! The human-session state machines of the teaching studio: pure, events in, state out.
//!
//! One machine per case study: [`ApprenticeshipSession`] (the agent's episode, then the person's
//! decision to give a trace, driven step by step through the real dynamics), [`InstructionSession`]
//! (the world advances on request; while it is paused the person gives a reward, an action or a
//! cluster as the session allows) and [`DemonstrationSession`] (samples of a dragged cursor, then
//! learning, then reproductions with objects possibly moved while they run).
//!
//! **Invariant:** a session is a pure function of what it was built from (domain, learner,
//! configuration, seed) and the events applied to it: replaying the same events on a session
//! built the same way gives the same state, bit for bit. Every event is validated (kind, phase,
//! range, budget) *before* anything changes; a refused event returns a [`SessionError`] and leaves
//! the session exactly as it was, so it carries on. The web layer (helplab) stores each event
//! before applying it and replays the log to resume or audit a session.

pub mod apprenticeship;
pub mod demonstration;
pub mod instruction;

pub use apprenticeship::{
    ApprenticeshipConfig, ApprenticeshipCounters, ApprenticeshipEvent, ApprenticeshipPhase, ApprenticeshipPoint,
    ApprenticeshipSession, ApprenticeshipSnapshot,
};
pub use demonstration::{
    DemoObject, DemonstrationConfig, DemonstrationCounters, DemonstrationEvent, DemonstrationLearner,
    DemonstrationPhase, DemonstrationPoint, DemonstrationSession, DemonstrationSnapshot, Layout, ObjectMove,
    RecordedDemonstration, Reproducer,
};
pub use instruction::{
    AllowedKinds, InstructionCounters, InstructionEvent, InstructionPhase, InstructionPoint, InstructionSession,
    InstructionSessionConfig, InstructionSnapshot,
};

/// Why an event was refused (the session is unchanged) or a session could not be built.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SessionError {
    /// The event does not fit the session's current phase.
    #[error("{event} is not possible now ({phase}): {hint}")]
    WrongPhase {
        /// The event refused.
        event: &'static str,
        /// The phase the session is in.
        phase: &'static str,
        /// What the person can do instead.
        hint: &'static str,
    },
    /// A value of the event is out of range.
    #[error("{what} = {value} is out of range: {expected}")]
    OutOfRange {
        /// Which value.
        what: &'static str,
        /// The value given.
        value: String,
        /// What is allowed.
        expected: String,
    },
    /// This session's condition does not allow that kind of input.
    #[error("{0} is not allowed in this session's condition")]
    NotAllowed(&'static str),
    /// A cap that is not the interaction budget (the reproductions, the object moves of one
    /// reproduction) is reached.
    #[error("at most {cap} {what}, and all are used: end the session, or go on with what is left")]
    CapReached {
        /// What is capped.
        what: &'static str,
        /// The cap.
        cap: usize,
    },
    /// The interaction budget is spent.
    #[error("the interaction budget of {budget} is spent: let the agent carry on on its own, or end the session")]
    BudgetSpent {
        /// The budget.
        budget: usize,
    },
    /// The session has ended; nothing more is taken.
    #[error("the session has ended")]
    Ended,
    /// A bad session configuration.
    #[error("bad session configuration: {0}")]
    Config(String),
    /// The learner could not use the input (e.g. demonstrations it cannot learn from).
    #[error("the learner could not use this input: {0}")]
    Learner(String),
}

/// An interaction budget: `limit` inputs at most (`None`: no limit), `used` so far.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Budget {
    /// The most inputs allowed, if limited.
    pub limit: Option<usize>,
    /// Inputs used so far.
    pub used: usize,
}

impl Budget {
    /// A fresh budget.
    pub fn new(limit: Option<usize>) -> Self {
        Self { limit, used: 0 }
    }

    /// Inputs left (`None`: unlimited).
    pub fn left(&self) -> Option<usize> {
        self.limit.map(|l| l.saturating_sub(self.used))
    }

    /// An error if no input is left.
    pub fn check(&self) -> Result<(), SessionError> {
        match self.limit {
            Some(limit) if self.used >= limit => Err(SessionError::BudgetSpent { budget: limit }),
            _ => Ok(()),
        }
    }
}

/// Checks that `value` is finite and in `[low, high]`.
pub(crate) fn check_in(what: &'static str, value: f64, low: f64, high: f64) -> Result<(), SessionError> {
    if value.is_finite() && (low..=high).contains(&value) {
        Ok(())
    } else {
        Err(SessionError::OutOfRange {
            what,
            value: short_number(value),
            expected: format!("a number in [{low}, {high}]"),
        })
    }
}

/// A number as a person would read it in a refusal: `1e308` rather than its 309 digits.
fn short_number(value: f64) -> String {
    let magnitude = value.abs();
    if value.is_finite() && magnitude != 0.0 && !(1e-4..1e6).contains(&magnitude) {
        format!("{value:e}")
    } else {
        value.to_string()
    }
}

/// Checks that `value < n`.
pub(crate) fn check_below(what: &'static str, value: usize, n: usize) -> Result<(), SessionError> {
    if value < n {
        Ok(())
    } else {
        Err(SessionError::OutOfRange {
            what,
            value: value.to_string(),
            expected: format!("0 to {}", n.saturating_sub(1)),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_budget_counts_down_and_refuses_when_spent() {
        let mut b = Budget::new(Some(2));
        assert_eq!(b.left(), Some(2));
        b.used = 2;
        assert_eq!(b.left(), Some(0));
        assert_eq!(b.check(), Err(SessionError::BudgetSpent { budget: 2 }));
        assert!(Budget::new(None).check().is_ok());
        assert_eq!(Budget::new(None).left(), None);
    }

    #[test]
    fn range_checks_refuse_non_finite_values() {
        assert!(check_in("x", f64::NAN, 0.0, 1.0).is_err());
        assert!(check_in("x", 2.0, 0.0, 1.0).is_err());
        assert!(check_in("x", 1.0, 0.0, 1.0).is_ok());
        assert!(check_below("a", 3, 3).is_err());
        assert!(check_below("a", 2, 3).is_ok());
    }

    /// A refusal quotes a huge or tiny number in a few characters, an ordinary one as typed.
    #[test]
    fn refused_numbers_are_quoted_short() {
        let text = check_in("reward", 1e308, -10.0, 10.0).unwrap_err().to_string();
        assert!(text.contains("1e308") && text.len() < 120, "{text}");
        let text = check_in("reward", -2.5e-9, 0.0, 1.0).unwrap_err().to_string();
        assert!(text.contains("-2.5e-9"), "{text}");
        let text = check_in("reward", 12.5, -10.0, 10.0).unwrap_err().to_string();
        assert!(text.contains("12.5") && !text.contains("1.25e1"), "{text}");
    }
}
