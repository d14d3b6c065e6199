//! The marker for user mistakes: an error wrapped in [`BadInput`] exits with status 2, anything
//! else with status 1 (DESIGN section 6).
//!
//! Commands wrap what the user typed or wrote (flags, TOML files, values out of range) with
//! [`bad_input`]; `main` looks for the marker in the error chain.

use std::fmt;

/// An error caused by the user's input, not by a failure of helplab.
#[derive(Debug)]
pub struct BadInput(pub String);

impl fmt::Display for BadInput {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for BadInput {}

/// Builds a bad-input error from a message saying what is wrong and what to do.
pub fn bad_input(message: impl Into<String>) -> anyhow::Error {
    anyhow::Error::new(BadInput(message.into()))
}

/// Whether `error` (or anything it wraps) is a [`BadInput`].
pub fn is_bad_input(error: &anyhow::Error) -> bool {
    error.chain().any(|cause| cause.is::<BadInput>())
}
