//! HELP from Python: the native module `helplab._core` of the `helplab` wheel.
//!
//! This crate only adapts: every number comes from help-mdp, help-domains, help-rl, help-teach
//! and help-lfd, and every refusal carries the library's own words (the command line prints the
//! same ones) as a Python `ValueError`. The Python half of the package (`python/helplab`) adds
//! the Gymnasium classes and the scikit-learn style names on top of these classes.
//!
//! Long computations (a GMM fit, a protocol run, value iteration, a batch of environment steps)
//! run with the interpreter released (`Python::detach`); a Python teacher called from inside
//! one re-attaches for its own call. Those that can run for long (protocol runs, GMM fits, GMR
//! queries, task learning) look for Ctrl-C through one `Interrupts`.

use pyo3::exceptions::{PyMemoryError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyTuple};
use std::sync::Mutex;
use std::time::{Duration, Instant};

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

/// What stops a computation run with the interpreter released: the first error of a Python
/// callback (a teacher's exception), or the `KeyboardInterrupt` of a Ctrl-C, kept until the
/// computation returns and then raised in place of its result.
pub(crate) struct Interrupts {
    first: Mutex<Option<PyErr>>,
    last_look: Mutex<Instant>,
}

impl Interrupts {
    /// How often [`Interrupts::keep_going`] re-attaches to the interpreter to look for signals.
    const EVERY: Duration = Duration::from_millis(20);

    pub(crate) fn new() -> Self {
        Self { first: Mutex::new(None), last_look: Mutex::new(Instant::now()) }
    }

    /// Keeps `error` unless an earlier one is kept.
    pub(crate) fn keep(&self, error: PyErr) {
        let mut slot = self.first.lock().unwrap_or_else(|e| e.into_inner());
        if slot.is_none() {
            *slot = Some(error);
        }
    }

    /// What the libraries' hooks ask between steps (help-mdp's `run_until`, help-lfd's
    /// `fit_*_until` and `learn_until`): false once an error is kept. Every 20 ms it
    /// re-attaches to the interpreter for a moment to look for signals, so Ctrl-C stops a long
    /// computation with `KeyboardInterrupt` (the look costs a clock read otherwise).
    pub(crate) fn keep_going(&self) -> bool {
        let look = {
            let mut last = self.last_look.lock().unwrap_or_else(|e| e.into_inner());
            let due = last.elapsed() >= Self::EVERY;
            if due {
                *last = Instant::now();
            }
            due
        };
        if look {
            if let Err(e) = Python::attach(|py| py.check_signals()) {
                self.keep(e);
            }
        }
        self.first.lock().unwrap_or_else(|e| e.into_inner()).is_none()
    }

    /// The computation's result, or the kept error in its place; the library's own error
    /// becomes a `ValueError` with its words.
    pub(crate) fn finish<T, E: std::fmt::Display>(self, result: Result<T, E>) -> PyResult<T> {
        match self.first.into_inner().unwrap_or_else(|e| e.into_inner()) {
            Some(error) => Err(error),
            None => result.map_err(value_error),
        }
    }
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

/// `functools.partial(callable, *args, **kwargs)`: how an object is rebuilt when it is unpickled
/// or deep-copied (its `__reduce__` returns `(partial, ())`).
pub(crate) fn partial<'py>(
    callable: &Bound<'py, PyAny>,
    args: Bound<'py, PyTuple>,
    kwargs: &Bound<'py, PyDict>,
) -> PyResult<Py<PyAny>> {
    let py = callable.py();
    let mut all = vec![callable.clone()];
    all.extend(args.iter());
    let partial = py.import("functools")?.getattr("partial")?;
    Ok(partial.call(PyTuple::new(py, all)?, Some(kwargs))?.unbind())
}

/// The recipe of a constructor call, `partial(Class, positional..., keyword=value, ...)` with
/// each keyword argument named as the variable holding it.
macro_rules! recipe {
    ($py:expr, $class:ty, ($($arg:expr),*), {$($key:ident),*}) => {{
        let kwargs = pyo3::types::PyDict::new($py);
        $(kwargs.set_item(stringify!($key), $key)?;)*
        let args = pyo3::types::PyTuple::new($py, [$(pyo3::IntoPyObjectExt::into_bound_py_any($arg, $py)?),*])?;
        crate::partial($py.get_type::<$class>().as_any(), args, &kwargs)?
    }};
}
pub(crate) use recipe;

/// A generator's position as Python pickles it: `(seed, stream, word position)`.
pub(crate) type RngState = (Vec<u8>, u64, u128);

/// Where `rng` is, to pickle.
pub(crate) fn rng_state(rng: &help_mdp::Rng) -> RngState {
    (rng.get_seed().to_vec(), rng.get_stream(), rng.get_word_pos())
}

/// A generator put back where [`rng_state`] found it.
pub(crate) fn rng_from_state((seed, stream, word_pos): RngState) -> PyResult<help_mdp::Rng> {
    let seed: [u8; 32] = seed.try_into().map_err(|_| value_error("a pickled generator has a 32-byte seed"))?;
    let mut rng = <help_mdp::Rng as rand::SeedableRng>::from_seed(seed);
    rng.set_stream(stream);
    rng.set_word_pos(word_pos);
    Ok(rng)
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
