//! Mixtures in scikit-learn's words: [`PyGaussianMixture`] (help-lfd's EM with k-means++
//! starts), [`PyGmr`] (conditioning on input dimensions) and [`PyTaskModel`] (learn a task from
//! demonstrations, reproduce it for new object positions).

use crate::{value_error, Interrupts, Np1, Np2};
use help_lfd::gmm::GmmInit;
use help_lfd::{
    Alignment, Components, CovarianceType, Demonstrations, GaussianMixture, GmmParams, Gmr, GmrCovariance, LearnParams,
    ReproduceParams, Samples, SamplesView, TaskModel,
};
use nalgebra::{DMatrix, DVector};
use numpy::ndarray::{Array2, Array3, ArrayD, IxDyn};
use numpy::{
    AllowTypeChange, IntoPyArray, PyArray1, PyArray2, PyArray3, PyArrayLike1, PyArrayLike2, PyArrayLikeDyn,
    PyUntypedArrayMethods,
};
use pyo3::exceptions::PyAttributeError;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use rand::{Rng as _, SeedableRng};
use std::sync::Arc;

/// The samples of a 2-D array, read in place or copied once.
enum Data<'a> {
    /// A C-contiguous float64 array: help-lfd reads numpy's buffer itself.
    Borrowed(SamplesView<'a>),
    /// Any other layout (Fortran order, a strided slice), copied into row-major order.
    Owned(Samples),
}

impl Data<'_> {
    fn view(&self) -> SamplesView<'_> {
        match self {
            Data::Borrowed(view) => *view,
            Data::Owned(samples) => samples.view(),
        }
    }
}

/// The samples of `x` without a copy when it is C-contiguous float64 (numpy's default layout);
/// otherwise one copy into row-major order. Arrays of another dtype (float32, int) are converted
/// to float64 by numpy before this, which is a copy too.
fn samples<'a>(x: &'a PyArrayLike2<'_, f64, AllowTypeChange>) -> PyResult<Data<'a>> {
    let (_, d) = x.as_array().dim();
    if x.is_c_contiguous() {
        if let Ok(values) = x.as_slice() {
            return SamplesView::new(d, values).map(Data::Borrowed).map_err(value_error);
        }
    }
    Samples::new(d, x.as_array().iter().copied().collect()).map(Data::Owned).map_err(value_error)
}

/// Test hook: the address of the buffer a fit of `x` would read, and whether it is `x`'s own
/// (True) or a copy (False). The tests compare it with numpy's `x.ctypes.data`.
#[pyfunction]
fn _samples_address(x: PyArrayLike2<'_, f64, AllowTypeChange>) -> PyResult<(usize, bool)> {
    let data = samples(&x)?;
    Ok((data.view().as_slice().as_ptr() as usize, matches!(data, Data::Borrowed(_))))
}

fn not_fitted() -> PyErr {
    PyAttributeError::new_err("this GaussianMixture is not fitted yet: call fit(X) first")
}

/// scikit-learn's shape of a covariance-like attribute of a `kind` mixture of `k` components in
/// `d` dimensions: `(k, d, d)` full, `(d, d)` tied, `(k, d)` diag, `(k,)` spherical.
fn shape_of(kind: CovarianceType, k: usize, d: usize) -> Vec<usize> {
    match kind {
        CovarianceType::Full => vec![k, d, d],
        CovarianceType::Tied => vec![d, d],
        CovarianceType::Diag => vec![k, d],
        CovarianceType::Spherical => vec![k],
    }
}

/// An array of scikit-learn's shape for the type ([`shape_of`]) whose entries are read from
/// per-component `d x d` row-major matrices `matrix(c)`: all of them full, the first tied, the
/// diagonals diag, the first diagonal value spherical.
fn typed_array<'py>(
    py: Python<'py>,
    model: &GaussianMixture,
    matrix: impl Fn(usize) -> Vec<f64>,
) -> PyResult<Bound<'py, PyAny>> {
    let (kind, k, d) = (model.covariance_type(), model.n_components(), model.n_dims());
    let values: Vec<f64> = match kind {
        CovarianceType::Full => (0..k).flat_map(matrix).collect(),
        CovarianceType::Tied => matrix(0),
        CovarianceType::Diag => (0..k).flat_map(|c| matrix(c).into_iter().step_by(d + 1)).collect(),
        CovarianceType::Spherical => (0..k).map(|c| matrix(c)[0]).collect(),
    };
    let array = ArrayD::from_shape_vec(IxDyn(&shape_of(kind, k, d)), values).map_err(value_error)?;
    Ok(array.into_pyarray(py).into_any())
}

/// A shape as numpy prints it: `(2, 3)`, `(4,)`.
fn python_shape(shape: &[usize]) -> String {
    match shape {
        [n] => format!("({n},)"),
        _ => format!("({})", shape.iter().map(usize::to_string).collect::<Vec<_>>().join(", ")),
    }
}

/// `value` as a float64 array of scikit-learn's shape for a `kind` mixture, flattened in C
/// order; `name` says which parameter it is in the ValueError of a wrong shape.
fn typed_values(value: &Bound<'_, PyAny>, kind: CovarianceType, k: usize, d: usize, name: &str) -> PyResult<Vec<f64>> {
    let array: PyArrayLikeDyn<'_, f64, AllowTypeChange> = value.extract()?;
    let array = array.as_array();
    let expected = shape_of(kind, k, d);
    if array.shape() != expected.as_slice() {
        return Err(value_error(format!(
            "{name} has shape {}: a {kind} mixture of {k} components and {d} features takes shape {}",
            python_shape(array.shape()),
            python_shape(&expected)
        )));
    }
    Ok(array.iter().copied().collect())
}

/// Covariances (compact, [`GaussianMixture::compact_covariances`]'s layout) of the precisions
/// `values` (the same layout): full and tied matrices inverted (and symmetrised against
/// rounding), diag and spherical values `1 / p`; a singular or non-positive one is refused.
fn covariances_of_precisions(kind: CovarianceType, d: usize, values: &[f64], name: &str) -> PyResult<Vec<f64>> {
    let refused = |c: usize| value_error(format!("{name}: precision {c} is not symmetric positive definite"));
    match kind {
        CovarianceType::Full | CovarianceType::Tied => {
            let mut out = Vec::with_capacity(values.len());
            for (c, p) in values.chunks_exact(d * d).enumerate() {
                let precision = DMatrix::from_row_slice(d, d, p);
                let covariance = precision.try_inverse().ok_or_else(|| refused(c))?;
                let covariance = (&covariance + covariance.transpose()) * 0.5;
                out.extend((0..d * d).map(|i| covariance[(i / d, i % d)]));
            }
            Ok(out)
        }
        CovarianceType::Diag | CovarianceType::Spherical => values
            .iter()
            .enumerate()
            .map(|(i, &p)| {
                if p.is_finite() && p > 0.0 {
                    Ok(1.0 / p)
                } else {
                    Err(refused(if kind == CovarianceType::Diag { i / d } else { i }))
                }
            })
            .collect(),
    }
}

/// Precisions (compact layout) of precision Cholesky factors in scikit-learn's convention
/// (`precision = P P^T` for full and tied, `P^2` for diag and spherical, whose `P` must be
/// positive).
fn precisions_of_cholesky(kind: CovarianceType, d: usize, values: &[f64]) -> PyResult<Vec<f64>> {
    match kind {
        CovarianceType::Full | CovarianceType::Tied => Ok(values
            .chunks_exact(d * d)
            .flat_map(|p| (0..d * d).map(move |i| (0..d).map(|m| p[(i / d) * d + m] * p[(i % d) * d + m]).sum::<f64>()))
            .collect()),
        CovarianceType::Diag | CovarianceType::Spherical => {
            if let Some(bad) = values.iter().find(|p| !(p.is_finite() && **p > 0.0)) {
                return Err(value_error(format!(
                    "precisions_cholesky_ of a {kind} mixture holds 1 / standard deviations, which are positive: got {bad}"
                )));
            }
            Ok(values.iter().map(|p| p * p).collect())
        }
    }
}

/// A Gaussian mixture with scikit-learn's constructor, methods and fitted attributes
/// (`weights_`, `means_`, `covariances_`, `precisions_`, `precisions_cholesky_`, `converged_`,
/// `n_iter_`, `lower_bound_`). EM is help-lfd's (k-means++ then Lloyd starts, log space, Cholesky
/// factors); `random_state` seeds the same generator as `helplab gmm fit --seed`, so equal
/// settings give the same model. `lower_bound_` is the mean log-likelihood of the final
/// parameters.
///
/// `covariance_type` is scikit-learn's: "full" (each component its own covariance), "tied" (one
/// shared by all), "diag" (each its own diagonal) or "spherical" (each a single variance), and
/// `covariances_`, `precisions_` and `precisions_cholesky_` take scikit-learn's shapes for it:
/// (K, D, D), (D, D), (K, D) or (K,). `precisions_cholesky_` is scikit-learn's too: upper
/// triangular with `precision = P P^T` (full, tied), `1 / sqrt(variance)` (diag, spherical).
///
/// The fitted attributes are writable, as scikit-learn users set them: `weights_`, `means_`,
/// `covariances_`, `precisions_` and `precisions_cholesky_` take a value of the fitted shape
/// (weights positive and summing to 1, covariances symmetric positive definite, or a
/// `ValueError`), and every other attribute, `predict`, `score_samples` and `sample` follow at
/// once: setting `covariances_` recomputes the precisions and setting either precision
/// recomputes the covariances (scikit-learn's predictions read `precisions_cholesky_` only).
/// `converged_`, `n_iter_` and `lower_bound_` still describe the fit.
///
/// Inputs: a C-contiguous float64 array (numpy's default) is read in place, without a copy; a
/// Fortran-ordered or strided array is copied once into row-major order, and another dtype is
/// converted to float64 by numpy first (also a copy). The interpreter is released during a fit,
/// so do not write to the array from another thread meanwhile. Outputs are new numpy arrays
/// that take over help-lfd's buffers. Works with scikit-learn's `clone`, `Pipeline` and
/// `GridSearchCV` (the parameters are kept as the objects given and checked by `fit`).
#[pyclass(module = "helplab._core", name = "GaussianMixture", subclass)]
pub struct PyGaussianMixture {
    /// Number of components K (default 1).
    #[pyo3(get, set)]
    n_components: Py<PyAny>,
    /// "full" (default), "tied", "diag" or "spherical".
    #[pyo3(get, set)]
    covariance_type: Py<PyAny>,
    /// Stop when the mean log-likelihood changes by less than this (default 1e-3).
    #[pyo3(get, set)]
    tol: Py<PyAny>,
    /// Added to every covariance's diagonal (default 1e-6).
    #[pyo3(get, set)]
    reg_covar: Py<PyAny>,
    /// EM iterations at most (default 100).
    #[pyo3(get, set)]
    max_iter: Py<PyAny>,
    /// Restarts; the best log-likelihood is kept (default 1).
    #[pyo3(get, set)]
    n_init: Py<PyAny>,
    /// How a start partitions the data: "kmeans" (k-means++ then Lloyd, the default),
    /// "k-means++" (the nearest k-means++ seed), "random" (a random component per sample) or
    /// "random_from_data" (the nearest of K random samples).
    #[pyo3(get, set)]
    init_params: Py<PyAny>,
    /// Seed of the starts: None (a fresh one per fit), an int, a numpy `RandomState` or
    /// `Generator` (one draw from it per fit).
    #[pyo3(get, set)]
    random_state: Py<PyAny>,
    /// Start a fit from the previous fit's model (one start, default False).
    #[pyo3(get, set)]
    warm_start: Py<PyAny>,
    /// 1: print whether the fit converged; 2: also its time and log-likelihood (default 0).
    #[pyo3(get, set)]
    verbose: Py<PyAny>,
    /// Kept for scikit-learn's signature: help-lfd's EM reports no iterations (default 10).
    #[pyo3(get, set)]
    verbose_interval: Py<PyAny>,
    /// Initial weights (K), or None.
    #[pyo3(get, set)]
    weights_init: Py<PyAny>,
    /// Initial means (K, D), or None.
    #[pyo3(get, set)]
    means_init: Py<PyAny>,
    /// Initial precisions of scikit-learn's shape for the covariance type ((K, D, D) full,
    /// (D, D) tied, (K, D) diag, (K,) spherical), or None.
    #[pyo3(get, set)]
    precisions_init: Py<PyAny>,
    /// The fitted model, shared with the calls using it (a fit replaces it, never changes it).
    model: Option<Arc<GaussianMixture>>,
}

/// The constructor's parameters in scikit-learn's order (sorted by name), each with its default
/// (None for those whose default is None).
const PARAMETERS: [&str; 14] = [
    "covariance_type",
    "init_params",
    "max_iter",
    "means_init",
    "n_components",
    "n_init",
    "precisions_init",
    "random_state",
    "reg_covar",
    "tol",
    "verbose",
    "verbose_interval",
    "warm_start",
    "weights_init",
];

/// A parameter's value as `T`, or a ValueError naming it.
fn parameter<'py, T: pyo3::conversion::FromPyObjectOwned<'py>>(
    py: Python<'py>,
    name: &str,
    value: &Py<PyAny>,
) -> PyResult<T> {
    let value = value.bind(py);
    value.extract::<T>().map_err(|e| {
        let e: PyErr = e.into();
        value_error(format!("{name} = {value}: {e}"))
    })
}

impl PyGaussianMixture {
    /// EM on `data` with the interpreter released; the fitted model replaces the previous one.
    fn fit_view(slf: &Bound<'_, Self>, data: SamplesView<'_>) -> PyResult<()> {
        let py = slf.py();
        let started = std::time::Instant::now();
        let (params, init, seed, warm, verbose) = {
            let this = slf.try_borrow()?;
            let warm: bool = parameter(py, "warm_start", &this.warm_start)?;
            let warm = this.model.clone().filter(|m| warm && m.n_dims() == data.n_dims());
            let verbose: usize = parameter(py, "verbose", &this.verbose)?;
            let _: usize = parameter(py, "verbose_interval", &this.verbose_interval)?;
            let (params, init) = this.params(py)?;
            (params, init, this.seed(py)?, warm, verbose)
        };
        let valid = params.check().map_err(value_error)?;
        let initial = match warm {
            Some(model) => Some((*model).clone()),
            None => slf.try_borrow()?.initial(py, data, &params, init, seed)?,
        };
        // Ctrl-C is looked for between EM iterations, restarts and k-means iterations.
        let interrupts = Interrupts::new();
        let result = py.detach(|| {
            let keep_going = || interrupts.keep_going();
            match &initial {
                Some(start) => valid.fit_from_until(data, start, &keep_going),
                None => {
                    valid.fit_init_until(data, init, &mut rand_chacha::ChaCha8Rng::seed_from_u64(seed), &keep_going)
                }
            }
        });
        let model = interrupts.finish(result)?;
        let info = model.fit_info();
        slf.try_borrow_mut()?.model = Some(Arc::new(model));
        let converged = info.is_some_and(|f| f.converged);
        if verbose >= 1 {
            let mut line = format!("Initialization {}.", if converged { "converged" } else { "did not converge" });
            if verbose >= 2 {
                let ll = info.map_or(f64::NAN, |f| f.log_likelihood);
                line = format!("{line} time lapse {:.5}s\t lower bound {ll:.5}.", started.elapsed().as_secs_f64());
            }
            py.import("builtins")?.getattr("print")?.call1((line,))?;
        }
        if !converged {
            let category = match py.import("sklearn.exceptions") {
                Ok(m) => m.getattr("ConvergenceWarning")?,
                Err(_) => py.get_type::<pyo3::exceptions::PyUserWarning>().into_any(),
            };
            let message = c"Best performing initialization did not converge. Try different init parameters, or increase max_iter, tol, or check for degenerate data.";
            PyErr::warn(py, &category, message, 1)?;
        }
        Ok(())
    }

    fn model(&self) -> PyResult<&GaussianMixture> {
        self.model.as_deref().ok_or_else(not_fitted)
    }

    /// The fitted model, borrowed from `slf` only for the moment of cloning its `Arc`: a call
    /// that releases the interpreter holds no borrow, so another thread may fit or set
    /// parameters meanwhile.
    fn fitted(slf: &Bound<'_, Self>) -> PyResult<Arc<GaussianMixture>> {
        slf.try_borrow()?.model.clone().ok_or_else(not_fitted)
    }

    fn params(&self, py: Python<'_>) -> PyResult<(GmmParams, GmmInit)> {
        let covariance_type: String = parameter(py, "covariance_type", &self.covariance_type)?;
        let covariance_type: CovarianceType = covariance_type.parse().map_err(value_error)?;
        let init_params: String = parameter(py, "init_params", &self.init_params)?;
        let init = match init_params.as_str() {
            "kmeans" => GmmInit::KMeans,
            "k-means++" => GmmInit::KMeansPlusPlus,
            "random" => GmmInit::Random,
            "random_from_data" => GmmInit::RandomFromData,
            other => {
                return Err(value_error(format!(
                    "init_params {other:?}: use \"kmeans\", \"k-means++\", \"random\" or \"random_from_data\""
                )))
            }
        };
        let params = GmmParams::new(parameter(py, "n_components", &self.n_components)?)
            .tol(parameter(py, "tol", &self.tol)?)
            .reg_covar(parameter(py, "reg_covar", &self.reg_covar)?)
            .max_iter(parameter(py, "max_iter", &self.max_iter)?)
            .n_init(parameter(py, "n_init", &self.n_init)?)
            .covariance_type(covariance_type);
        params.check().map_err(value_error)?;
        Ok((params, init))
    }

    /// The seed of `random_state`: the int given, one draw from a numpy `Generator` or
    /// `RandomState`, or a fresh one when it is None.
    fn seed(&self, py: Python<'_>) -> PyResult<u64> {
        let state = self.random_state.bind(py);
        if state.hasattr("integers")? {
            return state.call_method1("integers", (0u64, 1u64 << 63))?.extract();
        }
        if state.hasattr("randint")? {
            return state.call_method1("randint", (0u64, i32::MAX))?.extract();
        }
        let seed: Option<u64> = parameter(py, "random_state", &self.random_state)?;
        Ok(seed.unwrap_or_else(|| rand::thread_rng().gen()))
    }

    /// The parameters by name, in [`PARAMETERS`]' order.
    fn parameter_values(&self) -> [&Py<PyAny>; 14] {
        [
            &self.covariance_type,
            &self.init_params,
            &self.max_iter,
            &self.means_init,
            &self.n_components,
            &self.n_init,
            &self.precisions_init,
            &self.random_state,
            &self.reg_covar,
            &self.tol,
            &self.verbose,
            &self.verbose_interval,
            &self.warm_start,
            &self.weights_init,
        ]
    }

    /// The start the user gave, if any of weights_init, means_init and precisions_init is: as
    /// scikit-learn does, a partition by `init` gives the rest (with covariances of the fit's
    /// type), and the given ones replace theirs. `precisions_init` has scikit-learn's shape for
    /// the type.
    fn initial(
        &self,
        py: Python<'_>,
        data: SamplesView<'_>,
        params: &GmmParams,
        init: GmmInit,
        seed: u64,
    ) -> PyResult<Option<GaussianMixture>> {
        let given = |v: &Py<PyAny>| (!v.is_none(py)).then(|| v.bind(py).clone());
        let (w, m, p) = (given(&self.weights_init), given(&self.means_init), given(&self.precisions_init));
        if w.is_none() && m.is_none() && p.is_none() {
            return Ok(None);
        }
        let (k, d, kind) = (params.n_components, data.n_dims(), params.covariance_type);
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
        let start = py
            .detach(|| {
                let labels = init.labels(data, k, &mut rng)?;
                GaussianMixture::from_labels_as(data, &labels, k, params.reg_covar, kind)
            })
            .map_err(value_error)?;
        let weights = match w {
            Some(w) => {
                let w: PyArrayLike1<'_, f64, AllowTypeChange> = w.extract()?;
                let w = w.as_array().to_vec();
                if w.len() != k {
                    return Err(value_error(format!("weights_init has {} values for n_components = {k}", w.len())));
                }
                w
            }
            None => start.weights().to_vec(),
        };
        let means = match m {
            Some(m) => {
                let m: PyArrayLike2<'_, f64, AllowTypeChange> = m.extract()?;
                let m = m.as_array();
                if m.dim() != (k, d) {
                    return Err(value_error(format!(
                        "means_init has shape {:?}: give (n_components, n_features) = ({k}, {d})",
                        m.dim()
                    )));
                }
                m.iter().copied().collect()
            }
            None => (0..k).flat_map(|c| start.mean(c).to_vec()).collect(),
        };
        let covariances = match p {
            Some(p) => {
                let precisions = typed_values(&p, kind, k, d, "precisions_init")?;
                covariances_of_precisions(kind, d, &precisions, "precisions_init")?
            }
            None => start.compact_covariances(),
        };
        GaussianMixture::with_covariance_type(d, kind, weights, means, &covariances).map(Some).map_err(value_error)
    }

    /// The fitted model with one part replaced, checked as a new mixture (its fit record kept:
    /// `converged_`, `n_iter_` and `lower_bound_` describe the fit). `name` is the attribute set.
    fn replace(&mut self, name: &str, part: Part) -> PyResult<()> {
        let model = self.model.as_deref().ok_or_else(|| {
            PyAttributeError::new_err(format!(
                "this GaussianMixture is not fitted yet: call fit(X) first, then set {name} (the number of \
                 components and features come from the fit)"
            ))
        })?;
        let (k, d, kind) = (model.n_components(), model.n_dims(), model.covariance_type());
        let mut weights = model.weights().to_vec();
        let mut means: Vec<f64> = (0..k).flat_map(|c| model.mean(c).to_vec()).collect();
        let mut covariances = model.compact_covariances();
        match part {
            Part::Weights(w) => {
                if w.len() != k {
                    return Err(value_error(format!(
                        "{name} has {} values for a mixture of {k} components: give {k} (refit to change the number \
                         of components)",
                        w.len()
                    )));
                }
                weights = w;
            }
            Part::Means(m, shape) => {
                if shape != (k, d) {
                    return Err(value_error(format!(
                        "{name} has shape {shape:?}: a mixture of {k} components and {d} features takes ({k}, {d})"
                    )));
                }
                means = m;
            }
            Part::Covariances(c) => covariances = c,
        }
        let mut next =
            GaussianMixture::with_covariance_type(d, kind, weights, means, &covariances).map_err(value_error)?;
        if let Some(fit) = model.fit_info() {
            next = next.with_fit(fit);
        }
        self.model = Some(Arc::new(next));
        Ok(())
    }
}

/// What a fitted attribute's setter replaces.
enum Part {
    Weights(Vec<f64>),
    /// The values, row-major, and the shape given.
    Means(Vec<f64>, (usize, usize)),
    /// In the compact layout of the model's type.
    Covariances(Vec<f64>),
}

#[pymethods]
impl PyGaussianMixture {
    /// The parameters are kept as the objects given (scikit-learn's `clone` checks that
    /// `get_params` returns them unchanged) and checked by `fit`; None stands for the default.
    #[new]
    #[pyo3(signature = (n_components=None, *, covariance_type=None, tol=None, reg_covar=None,
        max_iter=None, n_init=None, init_params=None, weights_init=None, means_init=None,
        precisions_init=None, random_state=None, warm_start=None, verbose=None, verbose_interval=None),
        text_signature = "(n_components=1, *, covariance_type='full', tol=0.001, reg_covar=1e-06, max_iter=100, \
        n_init=1, init_params='kmeans', weights_init=None, means_init=None, precisions_init=None, random_state=None, \
        warm_start=False, verbose=0, verbose_interval=10)")]
    #[allow(clippy::too_many_arguments)]
    fn new(
        py: Python<'_>,
        n_components: Option<Py<PyAny>>,
        covariance_type: Option<Py<PyAny>>,
        tol: Option<Py<PyAny>>,
        reg_covar: Option<Py<PyAny>>,
        max_iter: Option<Py<PyAny>>,
        n_init: Option<Py<PyAny>>,
        init_params: Option<Py<PyAny>>,
        weights_init: Option<Py<PyAny>>,
        means_init: Option<Py<PyAny>>,
        precisions_init: Option<Py<PyAny>>,
        random_state: Option<Py<PyAny>>,
        warm_start: Option<Py<PyAny>>,
        verbose: Option<Py<PyAny>>,
        verbose_interval: Option<Py<PyAny>>,
    ) -> PyResult<Self> {
        let or = |value: Option<Py<PyAny>>, default: Bound<'_, PyAny>| value.unwrap_or_else(|| default.unbind());
        let none = || py.None();
        Ok(Self {
            n_components: or(n_components, 1usize.into_pyobject(py)?.into_any()),
            covariance_type: or(covariance_type, "full".into_pyobject(py)?.into_any()),
            tol: or(tol, 1e-3f64.into_pyobject(py)?.into_any()),
            reg_covar: or(reg_covar, 1e-6f64.into_pyobject(py)?.into_any()),
            max_iter: or(max_iter, 100usize.into_pyobject(py)?.into_any()),
            n_init: or(n_init, 1usize.into_pyobject(py)?.into_any()),
            init_params: or(init_params, "kmeans".into_pyobject(py)?.into_any()),
            random_state: random_state.unwrap_or_else(none),
            weights_init: weights_init.unwrap_or_else(none),
            means_init: means_init.unwrap_or_else(none),
            precisions_init: precisions_init.unwrap_or_else(none),
            warm_start: or(warm_start, pyo3::types::PyBool::new(py, false).to_owned().into_any()),
            verbose: or(verbose, 0usize.into_pyobject(py)?.into_any()),
            verbose_interval: or(verbose_interval, 10usize.into_pyobject(py)?.into_any()),
            model: None,
        })
    }

    /// Fits by EM (the interpreter is released meanwhile); returns self. A C-contiguous float64
    /// `x` is read in place; other layouts and dtypes are copied once (see `_samples_address`).
    #[pyo3(signature = (x, y=None))]
    fn fit<'py>(
        slf: Bound<'py, Self>,
        x: PyArrayLike2<'py, f64, AllowTypeChange>,
        y: Option<Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, Self>> {
        let _ = y;
        Self::fit_view(&slf, samples(&x)?.view())?;
        Ok(slf)
    }

    /// Fits, then the most responsible component of every training sample.
    #[pyo3(signature = (x, y=None))]
    fn fit_predict<'py>(
        slf: Bound<'py, Self>,
        x: PyArrayLike2<'py, f64, AllowTypeChange>,
        y: Option<Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyArray1<i64>>> {
        let _ = y;
        let data = samples(&x)?;
        Self::fit_view(&slf, data.view())?;
        let labels = Self::fitted(&slf)?.predict(data.view()).map_err(value_error)?;
        Ok(labels.into_iter().map(|l| l as i64).collect::<Vec<_>>().into_pyarray(slf.py()))
    }

    /// The most responsible component of every sample.
    fn predict<'py>(
        slf: &Bound<'py, Self>,
        x: PyArrayLike2<'py, f64, AllowTypeChange>,
    ) -> PyResult<Bound<'py, PyArray1<i64>>> {
        let data = samples(&x)?;
        let py = slf.py();
        let model = Self::fitted(slf)?;
        let labels = py.detach(|| model.predict(data.view())).map_err(value_error)?;
        Ok(labels.into_iter().map(|l| l as i64).collect::<Vec<_>>().into_pyarray(py))
    }

    /// Responsibilities `p(k | x)`, shape (n_samples, n_components).
    fn predict_proba<'py>(
        slf: &Bound<'py, Self>,
        x: PyArrayLike2<'py, f64, AllowTypeChange>,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let data = samples(&x)?;
        let py = slf.py();
        let model = Self::fitted(slf)?;
        let n = data.view().n_samples();
        let proba = py.detach(|| model.predict_proba(data.view())).map_err(value_error)?;
        // The row-major buffer becomes the array's own: no copy.
        Ok(Array2::from_shape_vec((n, model.n_components()), proba).map_err(value_error)?.into_pyarray(py))
    }

    /// `ln p(x)` of every sample.
    fn score_samples<'py>(
        slf: &Bound<'py, Self>,
        x: PyArrayLike2<'py, f64, AllowTypeChange>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let data = samples(&x)?;
        let py = slf.py();
        let model = Self::fitted(slf)?;
        Ok(py.detach(|| model.score_samples(data.view())).map_err(value_error)?.into_pyarray(py))
    }

    /// Mean log-likelihood per sample.
    #[pyo3(signature = (x, y=None))]
    fn score(
        slf: &Bound<'_, Self>,
        x: PyArrayLike2<'_, f64, AllowTypeChange>,
        y: Option<Bound<'_, PyAny>>,
    ) -> PyResult<f64> {
        let _ = y;
        let data = samples(&x)?;
        let py = slf.py();
        let model = Self::fitted(slf)?;
        py.detach(|| model.log_likelihood(data.view())).map_err(value_error)
    }

    /// Bayesian information criterion on `x` (lower is better), scikit-learn's definition.
    fn bic(slf: &Bound<'_, Self>, x: PyArrayLike2<'_, f64, AllowTypeChange>) -> PyResult<f64> {
        let data = samples(&x)?;
        let py = slf.py();
        let model = Self::fitted(slf)?;
        let ll = py.detach(|| model.log_likelihood(data.view())).map_err(value_error)?;
        Ok(help_lfd::bic::mixture_bic(&model, ll, data.view().n_samples() as f64))
    }

    /// Akaike information criterion on `x` (lower is better), scikit-learn's definition.
    fn aic(slf: &Bound<'_, Self>, x: PyArrayLike2<'_, f64, AllowTypeChange>) -> PyResult<f64> {
        let data = samples(&x)?;
        let py = slf.py();
        let model = Self::fitted(slf)?;
        let ll = py.detach(|| model.log_likelihood(data.view())).map_err(value_error)?;
        Ok(help_lfd::bic::mixture_aic(&model, ll, data.view().n_samples() as f64))
    }

    /// `(X, y)`: `n_samples` draws and their components, grouped by component as scikit-learn
    /// does (the counts drawn by weight, then each component's draws).
    #[pyo3(signature = (n_samples=1))]
    fn sample<'py>(slf: &Bound<'py, Self>, n_samples: usize) -> PyResult<(Np2<'py, f64>, Np1<'py, i64>)> {
        if n_samples == 0 {
            return Err(value_error("n_samples must be at least 1"));
        }
        let py = slf.py();
        let model = Self::fitted(slf)?;
        // The draws and their labels, asked for before drawing.
        let (k, d) = (model.n_components(), model.n_dims());
        crate::check_allocation(n_samples, 8 * (d + 1), &format!("sample({n_samples})"))?;
        let seed = slf.try_borrow()?.seed(py)?;
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
        let mut counts = vec![0usize; k];
        for _ in 0..n_samples {
            let u: f64 = rng.gen();
            let mut acc = 0.0;
            let mut comp = k - 1;
            for (c, w) in model.weights().iter().enumerate() {
                acc += w;
                if u < acc {
                    comp = c;
                    break;
                }
            }
            counts[comp] += 1;
        }
        let covariances = model.covariances();
        let mut values = Vec::with_capacity(n_samples * d);
        let mut labels = Vec::with_capacity(n_samples);
        for (c, &count) in counts.iter().enumerate() {
            if count == 0 {
                continue;
            }
            let single = GaussianMixture::new(
                vec![1.0],
                vec![DVector::from_column_slice(model.mean(c))],
                vec![covariances[c].clone()],
            )
            .map_err(value_error)?;
            values.extend_from_slice(single.sample(count, &mut rng).as_slice());
            labels.extend(std::iter::repeat_n(c as i64, count));
        }
        let x = Array2::from_shape_vec((n_samples, d), values).map_err(value_error)?;
        Ok((x.into_pyarray(py), labels.into_pyarray(py)))
    }

    /// Mixture weights (n_components,); settable (positive, summing to 1).
    #[getter]
    fn weights_<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray1<f64>>> {
        Ok(self.model()?.weights().to_vec().into_pyarray(py))
    }

    #[setter]
    fn set_weights_(&mut self, value: PyArrayLike1<'_, f64, AllowTypeChange>) -> PyResult<()> {
        self.replace("weights_", Part::Weights(value.as_array().to_vec()))
    }

    /// Means (n_components, n_features); settable.
    #[getter]
    fn means_<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let m = self.model()?;
        Ok(Array2::from_shape_fn((m.n_components(), m.n_dims()), |(c, i)| m.mean(c)[i]).into_pyarray(py))
    }

    #[setter]
    fn set_means_(&mut self, value: PyArrayLike2<'_, f64, AllowTypeChange>) -> PyResult<()> {
        let array = value.as_array();
        self.replace("means_", Part::Means(array.iter().copied().collect(), array.dim()))
    }

    /// Covariances in scikit-learn's shape for the covariance type: (n_components, n_features,
    /// n_features) full, (n_features, n_features) tied, (n_components, n_features) diag,
    /// (n_components,) spherical. Settable (symmetric positive definite); setting them
    /// recomputes the precisions.
    #[getter]
    fn covariances_<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let m = self.model()?;
        typed_array(py, m, |c| m.covariance_slice(c).to_vec())
    }

    #[setter]
    fn set_covariances_(&mut self, value: Bound<'_, PyAny>) -> PyResult<()> {
        let m = self.model()?;
        let (kind, k, d) = (m.covariance_type(), m.n_components(), m.n_dims());
        let values = typed_values(&value, kind, k, d, "covariances_")?;
        self.replace("covariances_", Part::Covariances(values))
    }

    /// Precisions, the inverse covariances, in the shape of `covariances_`. Settable; setting
    /// them recomputes the covariances.
    #[getter]
    fn precisions_<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let m = self.model()?;
        typed_array(py, m, |c| m.precision(c))
    }

    #[setter]
    fn set_precisions_(&mut self, value: Bound<'_, PyAny>) -> PyResult<()> {
        let m = self.model()?;
        let (kind, k, d) = (m.covariance_type(), m.n_components(), m.n_dims());
        let precisions = typed_values(&value, kind, k, d, "precisions_")?;
        let covariances = covariances_of_precisions(kind, d, &precisions, "precisions_")?;
        self.replace("precisions_", Part::Covariances(covariances))
    }

    /// Cholesky factors of the precisions, scikit-learn's: in the shape of `covariances_`, upper
    /// triangular with `precision = P P^T` (full, tied), `1 / sqrt(variance)` (diag,
    /// spherical). Settable; setting them recomputes the covariances.
    #[getter]
    fn precisions_cholesky_<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let m = self.model()?;
        let d = m.n_dims();
        // help-lfd keeps L^-1 (lower, S = L L^T); scikit-learn's factor is its transpose.
        typed_array(py, m, |c| {
            let lower = m.precision_cholesky_slice(c);
            (0..d * d).map(|i| lower[(i % d) * d + i / d]).collect()
        })
    }

    #[setter]
    fn set_precisions_cholesky_(&mut self, value: Bound<'_, PyAny>) -> PyResult<()> {
        let m = self.model()?;
        let (kind, k, d) = (m.covariance_type(), m.n_components(), m.n_dims());
        let factors = typed_values(&value, kind, k, d, "precisions_cholesky_")?;
        let precisions = precisions_of_cholesky(kind, d, &factors)?;
        let covariances = covariances_of_precisions(kind, d, &precisions, "precisions_cholesky_")?;
        self.replace("precisions_cholesky_", Part::Covariances(covariances))
    }

    /// Whether EM converged.
    #[getter]
    fn converged_(&self) -> PyResult<bool> {
        Ok(self.model()?.fit_info().is_some_and(|f| f.converged))
    }

    /// EM iterations of the best start.
    #[getter]
    fn n_iter_(&self) -> PyResult<usize> {
        Ok(self.model()?.fit_info().map_or(0, |f| f.n_iter))
    }

    /// Mean log-likelihood of the final parameters on the training data.
    #[getter]
    fn lower_bound_(&self) -> PyResult<f64> {
        Ok(self.model()?.fit_info().map_or(f64::NAN, |f| f.log_likelihood))
    }

    /// Whether `fit` has run: what scikit-learn's `check_is_fitted` asks.
    fn __sklearn_is_fitted__(&self) -> bool {
        self.model.is_some()
    }

    /// The model as `helplab gmm fit --json` prints it.
    fn to_json(&self) -> PyResult<String> {
        model_json(self.model()?)
    }

    /// Pickling and copying: the parameters (the objects given) and the fitted model as the JSON
    /// of `helplab gmm fit` (help-lfd's `GmmRecord`), exact to the last bit.
    /// A subclass's own attributes (its `__dict__`: `n_features_in_`, `feature_names_in_`) are
    /// kept too.
    fn __getstate__<'py>(slf: &Bound<'py, Self>) -> PyResult<Bound<'py, PyDict>> {
        let py = slf.py();
        let state = PyDict::new(py);
        if let Ok(own) = slf.getattr("__dict__") {
            state.update(own.cast::<pyo3::types::PyMapping>()?)?;
        }
        let this = slf.try_borrow()?;
        state.update(this.get_params(py, false)?.as_mapping())?;
        state.set_item("_model", this.model.as_ref().map(|m| model_json(m)).transpose()?)?;
        Ok(state)
    }

    fn __setstate__(slf: &Bound<'_, Self>, state: &Bound<'_, PyDict>) -> PyResult<()> {
        for (key, value) in state.iter() {
            let name: String = key.extract()?;
            if name == "_model" {
                let model = match value.extract::<Option<String>>()? {
                    Some(json) => Some(Arc::new(model_from_json(&json)?)),
                    None => None,
                };
                slf.try_borrow_mut()?.model = model;
            } else {
                slf.setattr(name.as_str(), value)?;
            }
        }
        Ok(())
    }

    /// The constructor's parameters, as scikit-learn's `get_params`: the objects given (or the
    /// defaults), sorted by name.
    #[pyo3(signature = (deep=true))]
    fn get_params<'py>(&self, py: Python<'py>, deep: bool) -> PyResult<Bound<'py, PyDict>> {
        let _ = deep;
        let d = PyDict::new(py);
        for (name, value) in PARAMETERS.iter().zip(self.parameter_values()) {
            d.set_item(name, value.clone_ref(py))?;
        }
        Ok(d)
    }

    /// Sets constructor parameters by name, as scikit-learn's `set_params`; returns self.
    #[pyo3(signature = (**params))]
    fn set_params<'py>(slf: Bound<'py, Self>, params: Option<Bound<'py, PyDict>>) -> PyResult<Bound<'py, Self>> {
        for (key, value) in params.iter().flat_map(|p| p.iter()) {
            let name: String = key.extract()?;
            if !PARAMETERS.contains(&name.as_str()) {
                return Err(value_error(format!(
                    "GaussianMixture has no parameter {name}: the parameters are {}",
                    PARAMETERS.join(", ")
                )));
            }
            slf.setattr(name.as_str(), value)?;
        }
        Ok(slf)
    }

    /// scikit-learn's style: the parameters that differ from their defaults, sorted by name.
    fn __repr__(&self, py: Python<'_>) -> PyResult<String> {
        let defaults =
            Self::new(py, None, None, None, None, None, None, None, None, None, None, None, None, None, None)?;
        let mut parts = Vec::new();
        for ((name, value), default) in PARAMETERS.iter().zip(self.parameter_values()).zip(defaults.parameter_values())
        {
            let (value, default) = (value.bind(py), default.bind(py));
            let same = if default.is_none() {
                value.is_none()
            } else {
                value.eq(default).unwrap_or(false) && value.get_type().is(default.get_type())
            };
            if !same {
                parts.push(format!("{name}={}", value.repr()?));
            }
        }
        Ok(format!("GaussianMixture({})", parts.join(", ")))
    }
}

/// A fitted mixture as `helplab gmm fit --json` prints it.
fn model_json(model: &GaussianMixture) -> PyResult<String> {
    serde_json::to_string(&model.to_record()).map_err(value_error)
}

/// The mixture of [`model_json`]'s text.
fn model_from_json(json: &str) -> PyResult<GaussianMixture> {
    let record: help_lfd::GmmRecord = serde_json::from_str(json).map_err(value_error)?;
    GaussianMixture::from_record(&record).map_err(value_error)
}

/// Gaussian mixture regression: `GMR(gmm).predict(X, in_dims)` conditions the mixture on the
/// input dimensions and returns the conditional means (n, n_out) and covariances (n, n_out, n_out)
/// of the others.
#[pyclass(module = "helplab._core", name = "GMR", frozen)]
pub struct PyGmr {
    model: GaussianMixture,
}

#[pymethods]
impl PyGmr {
    #[new]
    fn new(gmm: PyRef<'_, PyGaussianMixture>) -> PyResult<Self> {
        Ok(Self { model: gmm.model()?.clone() })
    }

    /// A GMR of the mixture in `json` (what pickling stores).
    #[staticmethod]
    fn _from_json(json: &str) -> PyResult<Self> {
        Ok(Self { model: model_from_json(json)? })
    }

    /// Pickling and copying: the mixture as JSON.
    fn __reduce__<'py>(&self, py: Python<'py>) -> PyResult<(Bound<'py, PyAny>, (String,))> {
        Ok((py.get_type::<Self>().getattr("_from_json")?, (model_json(&self.model)?,)))
    }

    /// Conditional means and covariances; `covariance="moment"` (the default) or `"sum_h2"`
    /// (Calinon, Guenter and Billard 2007).
    #[pyo3(signature = (x, in_dims, covariance="moment"))]
    #[allow(clippy::type_complexity)]
    fn predict<'py>(
        &self,
        py: Python<'py>,
        x: PyArrayLike2<'py, f64, AllowTypeChange>,
        in_dims: Vec<usize>,
        covariance: &str,
    ) -> PyResult<(Bound<'py, PyArray2<f64>>, Bound<'py, PyArray3<f64>>)> {
        let rule = match covariance {
            "moment" => GmrCovariance::MomentMatched,
            "sum_h2" => GmrCovariance::IndependentComponents,
            other => return Err(value_error(format!("covariance {other:?}: use \"moment\" or \"sum_h2\""))),
        };
        let gmr = Gmr::new(&self.model, &in_dims).map_err(value_error)?;
        let view = x.as_array();
        let (n, d_in) = view.dim();
        if d_in != in_dims.len() {
            return Err(value_error(format!("X has {d_in} columns for {} input dimensions", in_dims.len())));
        }
        let rows: Vec<f64> = view.iter().copied().collect();
        let d_out = gmr.output_dims().len();
        let interrupts = Interrupts::new();
        let result = py.detach(|| {
                let mut out = gmr.new_output();
                let mut means = Vec::with_capacity(n * d_out);
                let mut covs = Vec::with_capacity(n * d_out * d_out);
                for (i, row) in rows.chunks(d_in.max(1)).take(n).enumerate() {
                    // Ctrl-C is looked for every 1024 rows.
                    if i % 1024 == 1023 && !interrupts.keep_going() {
                        return Err("stopped".to_string());
                    }
                    gmr.predict_into_with(row, rule, &mut out).map_err(|e| e.to_string())?;
                    if out.mean.iter().chain(&out.covariance).any(|v| !v.is_finite()) {
                        return Err(format!(
                            "row {i} of X ({row:?}) is too far from every component: its conditional mean or covariance is not finite in float64"
                        ));
                    }
                    means.extend_from_slice(&out.mean);
                    covs.extend_from_slice(&out.covariance);
                }
                Ok((means, covs))
            });
        let (means, covs) = interrupts.finish(result)?;
        let means = Array2::from_shape_vec((n, d_out), means).map_err(value_error)?;
        let covs = Array3::from_shape_vec((n, d_out, d_out), covs).map_err(value_error)?;
        Ok((means.into_pyarray(py), covs.into_pyarray(py)))
    }
}

/// A task model (thesis chapter 2): one GMM per object frame, fused by product of Gaussians.
#[pyclass(module = "helplab._core", name = "TaskModel", frozen)]
pub struct PyTaskModel {
    model: TaskModel,
}

#[pymethods]
impl PyTaskModel {
    /// Learns from demonstrations as text (the CSV or JSON of `helplab lfd learn`);
    /// `components`: a number, or "auto" (K = 1..10 by BIC under the effective-sample cap, as
    /// `lfd learn --components auto`); `alignment`: "resample", "dtw" or "landmarks";
    /// `model`: "per-frame" (the thesis's) or "tp-gmm" (the joint TP-GMM);
    /// `isotropic_prior`: the per-frame fusion's prior against thin ellipses (what the studio and
    /// `helplab lfd learn --isotropic-prior` use; for few straight, hand-drawn demonstrations).
    #[staticmethod]
    #[pyo3(signature = (demonstrations, format="csv", components=None, alignment=None, key_points=false, model="per-frame", isotropic_prior=false))]
    #[allow(clippy::too_many_arguments)] // Python's keyword arguments
    fn learn(
        py: Python<'_>,
        demonstrations: &str,
        format: &str,
        components: Option<Bound<'_, PyAny>>,
        alignment: Option<&str>,
        key_points: bool,
        model: &str,
        isotropic_prior: bool,
    ) -> PyResult<Self> {
        let demos = match format {
            "csv" => Demonstrations::from_csv_str(demonstrations),
            "json" => Demonstrations::from_json_str(demonstrations),
            other => return Err(value_error(format!("format {other:?}: use \"csv\" or \"json\""))),
        }
        .map_err(value_error)?;
        let model = match model {
            "per-frame" => help_lfd::ModelKind::PerFrame,
            "tp-gmm" => help_lfd::ModelKind::TpGmm,
            other => return Err(value_error(format!("model {other:?}: use \"per-frame\" or \"tp-gmm\""))),
        };
        let mut params = LearnParams { key_points, model, isotropic_prior, ..LearnParams::default() };
        let n_points = params.alignment.n_points();
        if let Some(c) = components {
            if let Ok(k) = c.extract::<usize>() {
                if k == 0 {
                    return Err(value_error("K = 0: use at least 1 component, or auto"));
                }
                params.components = Components::Fixed(k);
            } else if c.extract::<String>().is_ok_and(|s| s == "auto") {
                // `lfd learn --components auto`: BIC over K = 1..10 under the effective-sample cap,
                // per frame or on the joint TP-GMM.
                params.components = Components::Bic { min: 1, max: 10 };
            } else {
                return Err(value_error(format!("{c} is neither a number of components nor auto")));
            }
        }
        match alignment {
            Some("resample") => params.alignment = Alignment::Resample { n_points },
            Some("dtw") => params.alignment = Alignment::Dtw { n_points },
            Some("landmarks") => params.alignment = Alignment::Landmarks { n_points },
            Some(other) => {
                return Err(value_error(format!("{other:?} is not an alignment: use resample, dtw or landmarks")))
            }
            None => {}
        }
        let params = params.check().map_err(value_error)?;
        let interrupts = Interrupts::new();
        let result = py.detach(|| TaskModel::learn_until(&demos, &params, &|| interrupts.keep_going()));
        let model = interrupts.finish(result)?;
        Ok(Self { model })
    }

    /// A model from the JSON `helplab lfd learn` writes.
    #[staticmethod]
    fn from_json(text: &str) -> PyResult<Self> {
        Ok(Self { model: TaskModel::from_json(text).map_err(value_error)? })
    }

    /// The model as JSON (what `helplab lfd learn` writes).
    fn to_json(&self) -> String {
        self.model.to_json()
    }

    /// Pickling and copying: the model as JSON.
    fn __reduce__<'py>(&self, py: Python<'py>) -> PyResult<(Bound<'py, PyAny>, (String,))> {
        Ok((py.get_type::<Self>().getattr("from_json")?, (self.model.to_json(),)))
    }

    /// The object names, in the model's order.
    #[getter]
    fn objects(&self) -> Vec<String> {
        self.model.object_names()
    }

    /// Position dimensions (2 or 3).
    #[getter]
    fn dims(&self) -> usize {
        self.model.dims()
    }

    /// Reproduces the task for objects at `objects` (name -> position) from `start` (default:
    /// where the demonstrations started relative to these objects); returns a dict of numpy
    /// arrays: `times`, `phases` and `positions` (n_steps, dims).
    #[pyo3(signature = (objects, start=None))]
    fn reproduce<'py>(
        &self,
        py: Python<'py>,
        objects: Vec<(String, Vec<f64>)>,
        start: Option<Vec<f64>>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let model = &self.model;
        let refs: Vec<(&str, &[f64])> = objects.iter().map(|(n, p)| (n.as_str(), p.as_slice())).collect();
        let positions = model.object_positions(&refs).map_err(value_error)?;
        let start = match start {
            Some(point) if point.len() != model.dims() => {
                return Err(value_error(format!(
                    "start has {} values but the model is {}-dimensional",
                    point.len(),
                    model.dims()
                )))
            }
            Some(point) => point,
            None => {
                let mut buffers = model.new_buffers();
                let mut target = vec![0.0; model.dims()];
                let mut covariance = vec![0.0; model.dims() * model.dims()];
                model.fused_target(0.0, &positions, &mut buffers, &mut target, &mut covariance).map_err(value_error)?;
                target
            }
        };
        let run = py
            .detach(|| model.reproduce(&ReproduceParams::for_model(model), &start, &positions))
            .map_err(value_error)?;
        let d = run.dims;
        let flat: Vec<f64> = run.positions.iter().flatten().copied().collect();
        let out = PyDict::new(py);
        out.set_item("times", run.times.clone().into_pyarray(py))?;
        out.set_item("phases", run.phases.clone().into_pyarray(py))?;
        out.set_item(
            "positions",
            Array2::from_shape_vec((run.positions.len(), d), flat).map_err(value_error)?.into_pyarray(py),
        )?;
        Ok(out)
    }
}

/// Registers the classes.
pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyGaussianMixture>()?;
    m.add_class::<PyGmr>()?;
    m.add_class::<PyTaskModel>()?;
    m.add_function(wrap_pyfunction!(_samples_address, m)?)?;
    Ok(())
}
