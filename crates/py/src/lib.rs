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

use pyo3::exceptions::PyTypeError;
use pyo3::exceptions::{PyMemoryError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyTuple};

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

/// The TypeError of pickling or copying an object whose learned state has no serialized form.
pub(crate) fn not_picklable(what: &str) -> PyErr {
    PyTypeError::new_err(format!(
        "this {what} has been used, and what it learned or remembers has no serialized form: pickle or copy it before its first use (it is then rebuilt from its constructor's arguments)"
    ))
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
