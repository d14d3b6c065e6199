//! HELP from Python: the native module `helplab._core` of the `helplab` wheel.
//!
//! This crate only adapts: every number comes from help-mdp, help-domains, help-rl, help-teach
//! and help-lfd, and every refusal carries the library's own words (the command line prints the
//! same ones) as a Python `ValueError`. The Python half of the package (`python/helplab`) adds
//! the Gymnasium classes and the scikit-learn style names on top of these classes.
//!
//! Long computations (a GMM fit, a protocol run, value iteration, a batch of environment steps)
//! run with the interpreter released (`Python::detach`); a Python teacher called from inside
//! one re-attaches for its own call.

use pyo3::exceptions::{PyMemoryError, PyValueError};
use pyo3::prelude::*;

mod domain;
mod learners;
mod mixture;
mod protocols;

/// A 1-D numpy array bound to the interpreter.
pub(crate) type Np1<'py, T> = Bound<'py, numpy::PyArray1<T>>;
/// A 2-D numpy array bound to the interpreter.
pub(crate) type Np2<'py, T> = Bound<'py, numpy::PyArray2<T>>;
/// A 3-D numpy array bound to the interpreter.
pub(crate) type Np3<'py, T> = Bound<'py, numpy::PyArray3<T>>;

/// A Python `ValueError` carrying a Rust error's message.
pub(crate) fn value_error(error: impl std::fmt::Display) -> PyErr {
    PyValueError::new_err(error.to_string())
}

/// A `MemoryError` unless `count` items of `bytes_each` bytes (what a constructor is about to
/// allocate, at least) can be had: asked of the allocator before building, so that a size too
/// large raises instead of aborting the interpreter (Rust aborts when an allocation fails).
pub(crate) fn check_allocation(count: usize, bytes_each: usize, what: &str) -> PyResult<()> {
    let refuse = |bytes: String| {
        PyMemoryError::new_err(format!("{what} needs {bytes} bytes of memory, more than can be allocated"))
    };
    let bytes = count
        .checked_mul(bytes_each)
        .filter(|&b| b <= isize::MAX as usize)
        .ok_or_else(|| refuse(format!("{count} x {bytes_each}")))?;
    let mut probe: Vec<u8> = Vec::new();
    probe.try_reserve_exact(bytes).map_err(|_| refuse(bytes.to_string()))
}

/// The native module.
#[pymodule]
#[pyo3(name = "_core")]
fn core_module(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    domain::register(m)?;
    learners::register(m)?;
    mixture::register(m)?;
    protocols::register(m)?;
    Ok(())
}
