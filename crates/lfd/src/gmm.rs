//! Gaussian mixture models fitted by expectation-maximisation, with full covariances (the
//! thesis's) or scikit-learn's three restricted kinds ([`CovarianceType`]: one covariance shared
//! by every component, diagonal ones, or one variance per component).
//! This is the generalisation step of thesis section 2.1.3.2 (equations 2.1 and 2.2, after
//! Calinon & Billard 2008): `kmeans` gives the start, `bic` chooses K, `gmr` conditions the result.
//!
//! ## The algorithm
//!
//! * **Start**: k-means++ then Lloyd on the data (`n_init` restarts, each with its own
//!   k-means seed, keeping the mixture with the highest final mean log-likelihood), or
//!   parameters handed in ([`GmmValidParams::fit_from`]).
//! * **E-step**, in log space: `ln p(x, k) = ln w_k - D/2 ln 2pi - 1/2 ln|S_k| - 1/2 |L_k^-1 (x - mu_k)|^2`
//!   with `L_k` the Cholesky factor of `S_k`, precomputed once per iteration; responsibilities
//!   by log-sum-exp. The pass runs by blocks of 64 samples, each step a loop across the block
//!   that the compiler vectorises on baseline x86-64, with an exponential of our own within
//!   2 ulp of `f64::exp` (`linalg::exp_nonpositive`).
//! * **M-step**: `N_k = sum r_ik (+ 10 eps)`, `w_k = N_k / N`, `mu_k = sum r_ik x_i / N_k`,
//!   `S_k = sum r_ik (x_i - mu_k)(x_i - mu_k)^T / N_k + reg_covar I`. The statistics are
//!   accumulated around the previous means in the same pass as the E-step, which keeps
//!   them accurate and reads the data once per iteration.
//!   A restricted [`CovarianceType`] then keeps only its part of these full covariances
//!   (scikit-learn's estimates, the same numbers): tied `S = sum_k w_k S_k` (which is
//!   `sum_k sum_n r_nk (x_n - mu_k)(x_n - mu_k)^T / N + reg_covar I`), diag the diagonal of
//!   each `S_k`, spherical the mean of that diagonal. Full covariances are kept as they are.
//! * **Stop** when the mean log-likelihood changes by less than `tol`, or after `max_iter`
//!   iterations (then `converged` is false). A `keep_going` hook ([`GmmValidParams::fit_init_until`])
//!   is asked before every iteration and every restart and stops the fit when it says no.
//!
//! Every kind of covariance is held the same way: `K` full `D x D` matrices, the restricted kinds
//! with their structure (zeros off the diagonal, equal matrices, equal diagonal values), so the
//! E-step, scoring, sampling and GMR are one code path for all four; [`GaussianMixture::compact_covariances`]
//! gives scikit-learn's shapes.
//!
//! `reg_covar` is added to the diagonal of every covariance, in the M-step and in the
//! k-means start: it keeps components of nearly collinear data invertible.

use nalgebra::{DMatrix, DVector};
use rand::Rng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};
use thiserror::Error;

use crate::kmeans::{KMeansError, KMeansParams};
use crate::linalg;
use crate::samples::{Samples, SamplesView};

const LN_2PI: f64 = 1.837_877_066_409_345_5;

/// Why a Gaussian mixture could not be built, fitted or used.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum GmmError {
    /// `n_components` was 0.
    #[error("n_components must be at least 1: ask for one component or more")]
    ZeroComponents,
    /// More components than samples.
    #[error("n_components ({n_components}) is larger than the number of samples ({n_samples}): try fewer components or more data")]
    TooManyComponents {
        /// Components asked for.
        n_components: usize,
        /// Samples given.
        n_samples: usize,
    },
    /// `reg_covar` negative or not finite.
    #[error("reg_covar must be finite and >= 0, got {0}: 1e-6 is the usual choice")]
    InvalidRegCovar(f64),
    /// `tol` negative or not finite.
    #[error("tol must be finite and >= 0, got {0}: 1e-3 is the usual choice (0 runs exactly max_iter iterations)")]
    InvalidTolerance(f64),
    /// `max_iter` was 0.
    #[error("max_iter must be at least 1: 100 is the usual choice")]
    ZeroMaxIter,
    /// `n_init` was 0.
    #[error("n_init must be at least 1: use 1 restart, or more to escape poor local optima")]
    ZeroInit,
    /// Data or a query with the wrong number of columns.
    #[error("the model has {expected} dimensions but the data has {got}: give samples with {expected} columns")]
    DimensionMismatch {
        /// Dimensions of the model.
        expected: usize,
        /// Dimensions given.
        got: usize,
    },
    /// A covariance became singular during EM.
    #[error("component {component} has an ill-defined empirical covariance (it collapsed onto too few or collinear samples): try fewer components, or increase reg_covar")]
    IllDefinedCovariance {
        /// The component that collapsed.
        component: usize,
    },
    /// A covariance handed in is not symmetric positive definite.
    #[error("covariance {component} is not symmetric positive definite: give a valid covariance (add a small value to its diagonal)")]
    NotPositiveDefinite {
        /// The bad component.
        component: usize,
    },
    /// Weights handed in are negative, not finite or do not sum to 1.
    #[error("mixture weights must be positive, finite and sum to 1 (got sum {sum}): normalise the weights")]
    InvalidWeights {
        /// Their sum.
        sum: f64,
    },
    /// Weights, means and covariances of different counts or shapes.
    #[error("{what}: give one weight, one mean of D values and one D x D covariance per component")]
    InconsistentShapes {
        /// What did not match.
        what: String,
    },
    /// A mean or covariance value that is NaN or infinite.
    #[error("a mean or covariance value is not finite: check the model parameters")]
    NotFinite,
    /// The k-means start failed.
    #[error("k-means initialisation failed: {0}")]
    KMeans(#[from] KMeansError),
    /// A covariance type that is none of the four.
    #[error("covariance type {0:?} is unknown: use full, tied, diag or spherical")]
    UnknownCovarianceType(String),
    /// The `keep_going` hook of a fit said no (a Ctrl-C, a deadline).
    #[error("the fit was stopped before it finished")]
    Stopped,
}

/// The structure of the components' covariances, as scikit-learn's `covariance_type` names it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum CovarianceType {
    /// Every component its own symmetric positive definite `D x D` covariance (the thesis's).
    #[default]
    Full,
    /// One full covariance shared by every component.
    Tied,
    /// Every component its own diagonal covariance.
    Diag,
    /// Every component its own single variance, `s_k I`.
    Spherical,
}

impl CovarianceType {
    /// The four, in scikit-learn's order.
    pub const ALL: [CovarianceType; 4] =
        [CovarianceType::Full, CovarianceType::Tied, CovarianceType::Diag, CovarianceType::Spherical];

    /// The name scikit-learn and the command line use: "full", "tied", "diag" or "spherical".
    pub fn name(self) -> &'static str {
        match self {
            CovarianceType::Full => "full",
            CovarianceType::Tied => "tied",
            CovarianceType::Diag => "diag",
            CovarianceType::Spherical => "spherical",
        }
    }

    /// Whether this is [`CovarianceType::Full`] (serde's test for leaving the default out).
    pub fn is_full(&self) -> bool {
        *self == CovarianceType::Full
    }

    /// Free parameters of a mixture of `n_components` components in `n_dims` dimensions:
    /// `K - 1` weights, `K D` mean values and the covariances' values: `K D (D + 1) / 2` full,
    /// `D (D + 1) / 2` tied, `K D` diag, `K` spherical (scikit-learn's `_n_parameters`).
    pub fn n_parameters(self, n_components: usize, n_dims: usize) -> usize {
        let (k, d) = (n_components, n_dims);
        let covariance = match self {
            CovarianceType::Full => k * d * (d + 1) / 2,
            CovarianceType::Tied => d * (d + 1) / 2,
            CovarianceType::Diag => k * d,
            CovarianceType::Spherical => k,
        };
        (k - 1) + k * d + covariance
    }

    /// Values in the compact layout of [`GaussianMixture::compact_covariances`]: `K D D`, `D D`,
    /// `K D` or `K`.
    pub fn compact_len(self, n_components: usize, n_dims: usize) -> usize {
        let (k, d) = (n_components, n_dims);
        match self {
            CovarianceType::Full => k * d * d,
            CovarianceType::Tied => d * d,
            CovarianceType::Diag => k * d,
            CovarianceType::Spherical => k,
        }
    }

    /// Keeps of the full covariances `covs` (`K x D x D`, row-major) the part this type has,
    /// in place: the weighted mean `sum_k w_k S_k` for tied, the diagonals for diag, the mean of
    /// each diagonal for spherical; full covariances are left as they are.
    fn restrict(self, d: usize, weights: &[f64], covs: &mut [f64]) {
        let dd = d * d;
        match self {
            CovarianceType::Full => {}
            CovarianceType::Tied => {
                let mut shared = vec![0.0; dd];
                for (w, s) in weights.iter().zip(covs.chunks_exact(dd)) {
                    shared.iter_mut().zip(s).for_each(|(t, v)| *t += w * v);
                }
                covs.chunks_exact_mut(dd).for_each(|s| s.copy_from_slice(&shared));
            }
            CovarianceType::Diag | CovarianceType::Spherical => {
                for s in covs.chunks_exact_mut(dd) {
                    let mean = (0..d).map(|i| s[i * d + i]).sum::<f64>() / d as f64;
                    for i in 0..d {
                        for j in 0..d {
                            if i != j {
                                s[i * d + j] = 0.0;
                            } else if self == CovarianceType::Spherical {
                                s[i * d + j] = mean;
                            }
                        }
                    }
                }
            }
        }
    }
}

impl std::fmt::Display for CovarianceType {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

impl std::str::FromStr for CovarianceType {
    type Err = GmmError;

    fn from_str(name: &str) -> Result<Self, GmmError> {
        CovarianceType::ALL
            .into_iter()
            .find(|t| t.name() == name)
            .ok_or_else(|| GmmError::UnknownCovarianceType(name.to_string()))
    }
}

/// Hyperparameters of a Gaussian mixture fit; check them with [`GmmParams::check`].
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct GmmParams {
    /// Number of components K (required, >= 1).
    pub n_components: usize,
    /// Largest number of EM iterations (default 100).
    pub max_iter: usize,
    /// Stop when the mean log-likelihood changes by less than this (default 1e-3; 0 runs
    /// exactly `max_iter` iterations).
    pub tol: f64,
    /// Added to the diagonal of every covariance (default 1e-6).
    pub reg_covar: f64,
    /// Number of k-means-initialised restarts; the best is kept (default 1).
    pub n_init: usize,
    /// The structure of the covariances (default full; left out of JSON when full, so the
    /// records of full fits read and write as before).
    #[serde(default, skip_serializing_if = "CovarianceType::is_full")]
    pub covariance_type: CovarianceType,
}

impl GmmParams {
    /// Parameters for `n_components` components with the documented defaults.
    pub fn new(n_components: usize) -> Self {
        Self {
            n_components,
            max_iter: 100,
            tol: 1e-3,
            reg_covar: 1e-6,
            n_init: 1,
            covariance_type: CovarianceType::Full,
        }
    }

    /// Sets `covariance_type`.
    pub fn covariance_type(mut self, covariance_type: CovarianceType) -> Self {
        self.covariance_type = covariance_type;
        self
    }

    /// Sets `max_iter`.
    pub fn max_iter(mut self, max_iter: usize) -> Self {
        self.max_iter = max_iter;
        self
    }

    /// Sets `tol`.
    pub fn tol(mut self, tol: f64) -> Self {
        self.tol = tol;
        self
    }

    /// Sets `reg_covar`.
    pub fn reg_covar(mut self, reg_covar: f64) -> Self {
        self.reg_covar = reg_covar;
        self
    }

    /// Sets `n_init`.
    pub fn n_init(mut self, n_init: usize) -> Self {
        self.n_init = n_init;
        self
    }

    /// Checks every rule, once, before fitting.
    pub fn check(&self) -> Result<GmmValidParams, GmmError> {
        if self.n_components == 0 {
            return Err(GmmError::ZeroComponents);
        }
        if !(self.reg_covar.is_finite() && self.reg_covar >= 0.0) {
            return Err(GmmError::InvalidRegCovar(self.reg_covar));
        }
        if !(self.tol.is_finite() && self.tol >= 0.0) {
            return Err(GmmError::InvalidTolerance(self.tol));
        }
        if self.max_iter == 0 {
            return Err(GmmError::ZeroMaxIter);
        }
        if self.n_init == 0 {
            return Err(GmmError::ZeroInit);
        }
        Ok(GmmValidParams(self.clone()))
    }
}

/// Checked Gaussian mixture parameters: the only way to fit.
#[derive(Debug, Clone, PartialEq)]
pub struct GmmValidParams(GmmParams);

/// How a fit went.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FitInfo {
    /// Mean log-likelihood per sample of the final parameters on the training data.
    pub log_likelihood: f64,
    /// EM iterations run.
    pub n_iter: usize,
    /// Whether the change of mean log-likelihood fell below `tol` before `max_iter`.
    pub converged: bool,
    /// Number of training samples.
    pub n_samples: usize,
}

/// Per-component quantities derived from the parameters, in flat buffers for the hot loop.
#[derive(Debug, Clone, PartialEq)]
struct Derived {
    /// Means, `k x d`.
    means: Vec<f64>,
    /// Cholesky factors `L_k`, `k x d x d` lower.
    chol: Vec<f64>,
    /// Inverse Cholesky factors `L_k^-1`, `k x d x d` lower.
    prec_chol: Vec<f64>,
    /// `ln w_k - d/2 ln 2pi - 1/2 ln |S_k|`.
    log_norm: Vec<f64>,
}

impl Derived {
    /// Builds the factors; `Err(component)` if a covariance is not positive definite.
    fn new(weights: &[f64], means: &[f64], covs: &[f64], d: usize) -> Result<Self, usize> {
        let k = weights.len();
        let mut chol = vec![0.0; k * d * d];
        let mut prec_chol = vec![0.0; k * d * d];
        let mut log_norm = vec![0.0; k];
        for c in 0..k {
            let l = &mut chol[c * d * d..(c + 1) * d * d];
            if !linalg::cholesky(&covs[c * d * d..(c + 1) * d * d], d, l) {
                return Err(c);
            }
            linalg::invert_lower(l, d, &mut prec_chol[c * d * d..(c + 1) * d * d]);
            let log_det = linalg::log_det_from_cholesky(l, d);
            log_norm[c] = weights[c].ln() - 0.5 * (d as f64 * LN_2PI + log_det);
            if !log_norm[c].is_finite() {
                return Err(c);
            }
        }
        Ok(Self { means: means.to_vec(), chol, prec_chol, log_norm })
    }
}

/// A Gaussian mixture `p(x) = sum_k w_k N(x | mu_k, S_k)`, its covariances of one
/// [`CovarianceType`].
///
/// **Invariant:** weights positive and summing to 1; every covariance symmetric positive
/// definite, with the structure of `kind` (equal for tied, diagonal for diag, a multiple of
/// the identity for spherical); the derived Cholesky factors match the parameters.
#[derive(Debug, Clone, PartialEq)]
pub struct GaussianMixture {
    n_dims: usize,
    kind: CovarianceType,
    weights: Vec<f64>,
    /// Row-major covariances, `k x d x d`, of every kind.
    covs: Vec<f64>,
    derived: Derived,
    fit: Option<FitInfo>,
}

/// The model JSON of DESIGN section 6 (`helplab gmm fit --out MODEL.json`).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct GmmRecord {
    /// Mixture weights.
    pub weights: Vec<f64>,
    /// One mean per component.
    pub means: Vec<Vec<f64>>,
    /// One covariance per component, as rows.
    pub covariances: Vec<Vec<Vec<f64>>>,
    /// Mean log-likelihood per training sample (null for a model that was not fitted).
    pub log_likelihood: Option<f64>,
    /// BIC on the training samples, `N` = number of samples (null if not fitted).
    pub bic: Option<f64>,
    /// EM iterations run (0 if not fitted).
    pub n_iter: usize,
    /// Whether EM converged (false if not fitted).
    pub converged: bool,
    /// The structure of the covariances ("full" when absent, as in records written before the
    /// other types existed). `covariances` holds K full matrices for every type.
    #[serde(default)]
    pub covariance_type: CovarianceType,
}

impl GaussianMixture {
    /// Builds a mixture from its parameters, checking them (weights may be off from 1 by
    /// at most 1e-6 and are then renormalised).
    pub fn new(weights: Vec<f64>, means: Vec<DVector<f64>>, covariances: Vec<DMatrix<f64>>) -> Result<Self, GmmError> {
        let k = weights.len();
        if k == 0 {
            return Err(GmmError::ZeroComponents);
        }
        if means.len() != k || covariances.len() != k {
            return Err(GmmError::InconsistentShapes {
                what: format!("{} weights, {} means and {} covariances", k, means.len(), covariances.len()),
            });
        }
        let d = means[0].len();
        if d == 0 {
            return Err(GmmError::InconsistentShapes { what: "means have no values".into() });
        }
        let mut flat_means = Vec::with_capacity(k * d);
        let mut covs = Vec::with_capacity(k * d * d);
        for (c, (m, s)) in means.iter().zip(&covariances).enumerate() {
            if m.len() != d || s.nrows() != d || s.ncols() != d {
                return Err(GmmError::InconsistentShapes {
                    what: format!(
                        "component {c} has a mean of {} values and a {}x{} covariance where {d} was expected",
                        m.len(),
                        s.nrows(),
                        s.ncols()
                    ),
                });
            }
            flat_means.extend(m.iter().copied());
            for i in 0..d {
                for j in 0..d {
                    covs.push(s[(i, j)]);
                }
            }
        }
        Self::from_flat(d, weights, flat_means, covs)
    }

    /// Builds a mixture from flat row-major buffers (`k`, `k x d`, `k x d x d`).
    pub(crate) fn from_flat(d: usize, weights: Vec<f64>, means: Vec<f64>, covs: Vec<f64>) -> Result<Self, GmmError> {
        Self::checked(d, weights, means, covs, false)
    }

    /// [`Self::from_flat`]; with `keep_weights`, weights summing to 1 within 1e-12 (a mixture's
    /// own, written out) are kept as they are instead of divided by their sum, so a record or
    /// a weight set back reads as the very same mixture.
    fn checked(
        d: usize,
        mut weights: Vec<f64>,
        means: Vec<f64>,
        covs: Vec<f64>,
        keep_weights: bool,
    ) -> Result<Self, GmmError> {
        let k = weights.len();
        if means.iter().chain(&covs).any(|v| !v.is_finite()) {
            return Err(GmmError::NotFinite);
        }
        let sum: f64 = weights.iter().sum();
        if weights.iter().any(|w| !(w.is_finite() && *w > 0.0)) || (sum - 1.0).abs() > 1e-6 {
            return Err(GmmError::InvalidWeights { sum });
        }
        if !(keep_weights && (sum - 1.0).abs() <= 1e-12) {
            weights.iter_mut().for_each(|w| *w /= sum);
        }
        for c in 0..k {
            let s = &covs[c * d * d..(c + 1) * d * d];
            for i in 0..d {
                for j in 0..i {
                    let (a, b) = (s[i * d + j], s[j * d + i]);
                    if (a - b).abs() > 1e-9 * (1.0 + a.abs().max(b.abs())) {
                        return Err(GmmError::NotPositiveDefinite { component: c });
                    }
                }
            }
        }
        let derived = Derived::new(&weights, &means, &covs, d)
            .map_err(|component| GmmError::NotPositiveDefinite { component })?;
        Ok(Self { n_dims: d, kind: CovarianceType::Full, weights, covs, derived, fit: None })
    }

    /// Builds a mixture of the given covariance type from flat buffers: `weights` (K), `means`
    /// (`K x D`, row-major) and `covariances` in the compact layout of that type (scikit-learn's
    /// shapes, row-major: `K x D x D` full, `D x D` tied, `K x D` diag, `K` spherical), checking
    /// them as [`GaussianMixture::new`] does (weights summing to 1 within 1e-12 are kept as
    /// given, others within 1e-6 divided by their sum).
    pub fn with_covariance_type(
        n_dims: usize,
        kind: CovarianceType,
        weights: Vec<f64>,
        means: Vec<f64>,
        covariances: &[f64],
    ) -> Result<Self, GmmError> {
        let (k, d) = (weights.len(), n_dims);
        if k == 0 {
            return Err(GmmError::ZeroComponents);
        }
        if d == 0 || means.len() != k * d || covariances.len() != kind.compact_len(k, d) {
            return Err(GmmError::InconsistentShapes {
                what: format!(
                    "{k} weights, {} mean values and {} {kind} covariance values for {d} dimensions \
                     (expected {} mean values and {} covariance values)",
                    means.len(),
                    covariances.len(),
                    k * d,
                    kind.compact_len(k, d)
                ),
            });
        }
        let dd = d * d;
        let mut covs = vec![0.0; k * dd];
        for (c, s) in covs.chunks_exact_mut(dd).enumerate() {
            match kind {
                CovarianceType::Full => s.copy_from_slice(&covariances[c * dd..(c + 1) * dd]),
                CovarianceType::Tied => s.copy_from_slice(covariances),
                CovarianceType::Diag => (0..d).for_each(|i| s[i * d + i] = covariances[c * d + i]),
                CovarianceType::Spherical => (0..d).for_each(|i| s[i * d + i] = covariances[c]),
            }
        }
        let mut model = Self::checked(d, weights, means, covs, true)?;
        model.kind = kind;
        Ok(model)
    }

    /// The same mixture with covariances of type `kind`: of full covariances, tied keeps their
    /// mean weighted by the weights, diag their diagonals and spherical the mean of each
    /// diagonal (what the M-step of that type keeps); a restricted mixture is already full, so
    /// to full it only changes its type. The record of the fit is dropped.
    pub fn to_covariance_type(&self, kind: CovarianceType) -> Result<Self, GmmError> {
        let mut covs = self.covs.clone();
        if kind != CovarianceType::Full {
            kind.restrict(self.n_dims, &self.weights, &mut covs);
        }
        let derived = Derived::new(&self.weights, &self.derived.means, &covs, self.n_dims)
            .map_err(|component| GmmError::NotPositiveDefinite { component })?;
        Ok(Self { n_dims: self.n_dims, kind, weights: self.weights.clone(), covs, derived, fit: None })
    }

    /// The first component whose covariance lacks the structure of `kind` (full: none).
    fn lacks_structure(kind: CovarianceType, d: usize, covs: &[f64]) -> Option<usize> {
        let dd = d * d;
        covs.chunks_exact(dd).position(|s| {
            let off_diagonal = (0..dd).any(|i| i / d != i % d && s[i] != 0.0);
            match kind {
                CovarianceType::Full => false,
                CovarianceType::Tied => s != &covs[..dd],
                CovarianceType::Diag => off_diagonal,
                CovarianceType::Spherical => off_diagonal || (0..d).any(|i| s[i * d + i] != s[0]),
            }
        })
    }

    /// The hard-assignment M-step: one component per label value, as the k-means start uses.
    /// `reg_covar` is added to each covariance diagonal; an empty label gets the overall
    /// mean, a tiny weight and `reg_covar I`.
    pub fn from_labels<'a>(
        samples: impl Into<SamplesView<'a>>,
        labels: &[usize],
        n_components: usize,
        reg_covar: f64,
    ) -> Result<Self, GmmError> {
        Self::from_labels_as(samples, labels, n_components, reg_covar, CovarianceType::Full)
    }

    /// [`GaussianMixture::from_labels`] with covariances of type `kind` (each label's
    /// covariance restricted as the M-step of that type restricts it).
    pub fn from_labels_as<'a>(
        samples: impl Into<SamplesView<'a>>,
        labels: &[usize],
        n_components: usize,
        reg_covar: f64,
        kind: CovarianceType,
    ) -> Result<Self, GmmError> {
        let samples = samples.into();
        let d = samples.n_dims();
        let n = samples.n_samples();
        if labels.len() != n {
            return Err(GmmError::InconsistentShapes { what: format!("{} labels for {} samples", labels.len(), n) });
        }
        if let Some(&bad) = labels.iter().find(|&&l| l >= n_components) {
            return Err(GmmError::InconsistentShapes { what: format!("label {bad} for {n_components} components") });
        }
        let k = n_components;
        let overall = samples.column_means();
        let mut counts = vec![0.0; k];
        let mut means = vec![0.0; k * d];
        for (x, &l) in samples.rows().zip(labels) {
            counts[l] += 1.0;
            for (m, v) in means[l * d..(l + 1) * d].iter_mut().zip(x) {
                *m += v;
            }
        }
        for c in 0..k {
            for j in 0..d {
                means[c * d + j] = if counts[c] > 0.0 { means[c * d + j] / counts[c] } else { overall[j] };
            }
        }
        let mut covs = vec![0.0; k * d * d];
        for (x, &l) in samples.rows().zip(labels) {
            let m = &means[l * d..(l + 1) * d];
            let s = &mut covs[l * d * d..(l + 1) * d * d];
            for i in 0..d {
                let di = x[i] - m[i];
                for j in 0..=i {
                    s[i * d + j] += di * (x[j] - m[j]);
                }
            }
        }
        let eps10 = 10.0 * f64::EPSILON;
        let mut weights = vec![0.0; k];
        for c in 0..k {
            let nk = counts[c] + eps10;
            weights[c] = nk / n as f64;
            let s = &mut covs[c * d * d..(c + 1) * d * d];
            for i in 0..d {
                for j in 0..=i {
                    let v = s[i * d + j] / nk;
                    s[i * d + j] = v;
                    s[j * d + i] = v;
                }
                s[i * d + i] += reg_covar;
            }
        }
        let sum: f64 = weights.iter().sum();
        weights.iter_mut().for_each(|w| *w /= sum);
        kind.restrict(d, &weights, &mut covs);
        let derived = Derived::new(&weights, &means, &covs, d)
            .map_err(|component| GmmError::IllDefinedCovariance { component })?;
        Ok(Self { n_dims: d, kind, weights, covs, derived, fit: None })
    }

    /// The soft M-step: component `c` of the result has weight `N_c / N`, mean
    /// `sum_n r_nc x_n / N_c` and covariance `sum_n r_nc (x_n - mu_c)(x_n - mu_c)^T / N_c`
    /// plus `reg_covar` on the diagonal, with `N_c = sum_n r_nc` (plus `10 eps`, as the
    /// hard-assignment start has it). `responsibilities` is row-major `n_samples x K`: the
    /// joint EM of a task-parameterised GMM ([`crate::tpgmm`]) updates every frame's mixture
    /// from the same responsibilities through this.
    pub(crate) fn from_responsibilities(
        samples: SamplesView<'_>,
        responsibilities: &[f64],
        n_components: usize,
        reg_covar: f64,
    ) -> Result<Self, GmmError> {
        let (d, n, k) = (samples.n_dims(), samples.n_samples(), n_components);
        if responsibilities.len() != n * k {
            return Err(GmmError::InconsistentShapes {
                what: format!("{} responsibilities for {n} samples and {k} components", responsibilities.len()),
            });
        }
        let eps10 = 10.0 * f64::EPSILON;
        let mut nk = vec![eps10; k];
        let mut means = vec![0.0; k * d];
        for (x, r) in samples.rows().zip(responsibilities.chunks_exact(k)) {
            for c in 0..k {
                nk[c] += r[c];
                for (m, v) in means[c * d..(c + 1) * d].iter_mut().zip(x) {
                    *m += r[c] * v;
                }
            }
        }
        for c in 0..k {
            means[c * d..(c + 1) * d].iter_mut().for_each(|m| *m /= nk[c]);
        }
        let mut covs = vec![0.0; k * d * d];
        for (x, r) in samples.rows().zip(responsibilities.chunks_exact(k)) {
            for c in 0..k {
                let m = &means[c * d..(c + 1) * d];
                let s = &mut covs[c * d * d..(c + 1) * d * d];
                for i in 0..d {
                    let di = r[c] * (x[i] - m[i]);
                    for j in 0..=i {
                        s[i * d + j] += di * (x[j] - m[j]);
                    }
                }
            }
        }
        for c in 0..k {
            let s = &mut covs[c * d * d..(c + 1) * d * d];
            for i in 0..d {
                for j in 0..=i {
                    let v = s[i * d + j] / nk[c];
                    s[i * d + j] = v;
                    s[j * d + i] = v;
                }
                s[i * d + i] += reg_covar;
            }
        }
        let total: f64 = nk.iter().sum();
        let weights: Vec<f64> = nk.iter().map(|v| v / total).collect();
        if means.iter().chain(&covs).any(|v| !v.is_finite()) {
            return Err(GmmError::NotFinite);
        }
        let derived = Derived::new(&weights, &means, &covs, d)
            .map_err(|component| GmmError::IllDefinedCovariance { component })?;
        Ok(Self { n_dims: d, kind: CovarianceType::Full, weights, covs, derived, fit: None })
    }

    /// `ln N(x | mu_k, S_k)` of every component for one sample (the weights left out), into
    /// `out` (length K).
    pub(crate) fn component_log_densities(&self, x: &[f64], out: &mut [f64]) {
        self.joint_log_prob(x, out);
        for (o, w) in out.iter_mut().zip(&self.weights) {
            *o -= w.ln();
        }
    }

    /// The same mixture recording how its fit went (a fit made outside [`GmmValidParams`], or
    /// parameters changed after one).
    pub fn with_fit(mut self, fit: FitInfo) -> Self {
        self.fit = Some(fit);
        self
    }

    /// Rebuilds a model from its JSON record (its weights as written when they sum to 1 within
    /// 1e-12, so a model read back is the model written).
    pub fn from_record(record: &GmmRecord) -> Result<Self, GmmError> {
        let k = record.weights.len();
        let d = record.means.first().map_or(0, Vec::len);
        if record.means.len() != k || record.covariances.len() != k {
            return Err(GmmError::InconsistentShapes {
                what: format!("{k} weights, {} means and {} covariances", record.means.len(), record.covariances.len()),
            });
        }
        if k == 0 {
            return Err(GmmError::ZeroComponents);
        }
        if d == 0 {
            return Err(GmmError::InconsistentShapes { what: "means have no values".into() });
        }
        for (c, (m, rows)) in record.means.iter().zip(&record.covariances).enumerate() {
            if m.len() != d || rows.len() != d || rows.iter().any(|r| r.len() != d) {
                return Err(GmmError::InconsistentShapes {
                    what: format!("component {c} has a mean of {} values or a covariance that is not {d}x{d}", m.len()),
                });
            }
        }
        let means = record.means.concat();
        let covs: Vec<f64> = record.covariances.iter().flat_map(|rows| rows.concat()).collect();
        let mut model = Self::checked(d, record.weights.clone(), means, covs, true)?;
        if let Some(component) = Self::lacks_structure(record.covariance_type, d, &model.covs) {
            return Err(GmmError::InconsistentShapes {
                what: format!(
                    "covariance {component} does not have the structure of a {} mixture",
                    record.covariance_type
                ),
            });
        }
        model.kind = record.covariance_type;
        if let Some(ll) = record.log_likelihood {
            model.fit =
                Some(FitInfo { log_likelihood: ll, n_iter: record.n_iter, converged: record.converged, n_samples: 0 });
        }
        Ok(model)
    }

    /// The JSON record of DESIGN section 6; BIC uses the number of training samples.
    pub fn to_record(&self) -> GmmRecord {
        let d = self.n_dims;
        GmmRecord {
            weights: self.weights.clone(),
            means: self.derived.means.chunks_exact(d).map(|m| m.to_vec()).collect(),
            covariances: self
                .covs
                .chunks_exact(d * d)
                .map(|s| s.chunks_exact(d).map(|r| r.to_vec()).collect())
                .collect(),
            log_likelihood: self.fit.map(|f| f.log_likelihood),
            bic: self
                .fit
                .filter(|f| f.n_samples > 0)
                .map(|f| crate::bic::mixture_bic(self, f.log_likelihood, f.n_samples as f64)),
            n_iter: self.fit.map_or(0, |f| f.n_iter),
            converged: self.fit.is_some_and(|f| f.converged),
            covariance_type: self.kind,
        }
    }

    /// Number of components K.
    pub fn n_components(&self) -> usize {
        self.weights.len()
    }

    /// Number of dimensions D.
    pub fn n_dims(&self) -> usize {
        self.n_dims
    }

    /// Mixture weights.
    pub fn weights(&self) -> &[f64] {
        &self.weights
    }

    /// Mean of component `k` as a slice.
    pub fn mean(&self, k: usize) -> &[f64] {
        &self.derived.means[k * self.n_dims..(k + 1) * self.n_dims]
    }

    /// Covariance of component `k`, row-major `d x d`.
    pub fn covariance_slice(&self, k: usize) -> &[f64] {
        let dd = self.n_dims * self.n_dims;
        &self.covs[k * dd..(k + 1) * dd]
    }

    /// The structure of the covariances.
    pub fn covariance_type(&self) -> CovarianceType {
        self.kind
    }

    /// Free parameters of this mixture ([`CovarianceType::n_parameters`]), what BIC and AIC count.
    pub fn n_parameters(&self) -> usize {
        self.kind.n_parameters(self.n_components(), self.n_dims)
    }

    /// The covariances in scikit-learn's layout for the type (row-major): `K x D x D` full,
    /// `D x D` tied, `K x D` diag (the diagonals), `K` spherical (the variances).
    pub fn compact_covariances(&self) -> Vec<f64> {
        let (k, d) = (self.n_components(), self.n_dims);
        match self.kind {
            CovarianceType::Full => self.covs.clone(),
            CovarianceType::Tied => self.covariance_slice(0).to_vec(),
            CovarianceType::Diag => (0..k * d).map(|i| self.covariance_slice(i / d)[(i % d) * (d + 1)]).collect(),
            CovarianceType::Spherical => (0..k).map(|c| self.covariance_slice(c)[0]).collect(),
        }
    }

    /// The inverse Cholesky factor `L_k^-1` of component `k`'s covariance (`S_k = L_k L_k^T`),
    /// row-major `d x d`, lower triangular: the E-step's `|L_k^-1 (x - mu_k)|^2`.
    pub fn precision_cholesky_slice(&self, k: usize) -> &[f64] {
        let dd = self.n_dims * self.n_dims;
        &self.derived.prec_chol[k * dd..(k + 1) * dd]
    }

    /// The precision `S_k^-1 = L_k^-T L_k^-1` of component `k`, row-major `d x d`.
    pub fn precision(&self, k: usize) -> Vec<f64> {
        let d = self.n_dims;
        let mut out = vec![0.0; d * d];
        linalg::inverse_from_inv_cholesky(self.precision_cholesky_slice(k), d, &mut out);
        out
    }

    /// Means as vectors.
    pub fn means(&self) -> Vec<DVector<f64>> {
        (0..self.n_components()).map(|k| DVector::from_row_slice(self.mean(k))).collect()
    }

    /// Covariances as matrices.
    pub fn covariances(&self) -> Vec<DMatrix<f64>> {
        let d = self.n_dims;
        (0..self.n_components()).map(|k| DMatrix::from_row_slice(d, d, self.covariance_slice(k))).collect()
    }

    /// How the fit went; `None` for a model built from parameters.
    pub fn fit_info(&self) -> Option<FitInfo> {
        self.fit
    }

    fn check_dims(&self, samples: SamplesView<'_>) -> Result<(), GmmError> {
        if samples.n_dims() != self.n_dims {
            return Err(GmmError::DimensionMismatch { expected: self.n_dims, got: samples.n_dims() });
        }
        Ok(())
    }

    /// `ln p(x, k)` for every component of one sample, written into `out` (length K).
    fn joint_log_prob(&self, x: &[f64], out: &mut [f64]) {
        let d = self.n_dims;
        for (c, o) in out.iter_mut().enumerate() {
            let mu = &self.derived.means[c * d..(c + 1) * d];
            let p = &self.derived.prec_chol[c * d * d..(c + 1) * d * d];
            let mut maha = 0.0;
            for i in 0..d {
                let mut y = 0.0;
                for j in 0..=i {
                    y += p[i * d + j] * (x[j] - mu[j]);
                }
                maha += y * y;
            }
            *o = self.derived.log_norm[c] - 0.5 * maha;
        }
    }

    /// `ln p(x)` of every sample.
    pub fn score_samples<'a>(&self, samples: impl Into<SamplesView<'a>>) -> Result<Vec<f64>, GmmError> {
        let samples = samples.into();
        self.check_dims(samples)?;
        let mut lp = vec![0.0; self.n_components()];
        Ok(samples
            .rows()
            .map(|x| {
                self.joint_log_prob(x, &mut lp);
                log_sum_exp(&lp)
            })
            .collect())
    }

    /// Mean log-likelihood per sample.
    pub fn log_likelihood<'a>(&self, samples: impl Into<SamplesView<'a>>) -> Result<f64, GmmError> {
        let samples = samples.into();
        self.check_dims(samples)?;
        let mut stats = Stats::new(self.n_components(), self.n_dims);
        let sum = em_pass::<false>(self.n_dims, self.n_components(), samples.as_slice(), &self.derived, &mut stats);
        Ok(sum / samples.n_samples() as f64)
    }

    /// Responsibilities `p(k | x)`, row-major `n_samples x K` (one row per sample, each
    /// summing to 1), in the layout numpy and `Samples` use.
    pub fn predict_proba<'a>(&self, samples: impl Into<SamplesView<'a>>) -> Result<Vec<f64>, GmmError> {
        let samples = samples.into();
        self.check_dims(samples)?;
        let k = self.n_components();
        let mut out = vec![0.0; samples.n_samples() * k];
        for (x, row) in samples.rows().zip(out.chunks_exact_mut(k)) {
            self.joint_log_prob(x, row);
            let lse = log_sum_exp(row);
            row.iter_mut().for_each(|v| *v = (*v - lse).exp());
        }
        Ok(out)
    }

    /// Most responsible component of every sample.
    pub fn predict<'a>(&self, samples: impl Into<SamplesView<'a>>) -> Result<Vec<usize>, GmmError> {
        let samples = samples.into();
        self.check_dims(samples)?;
        let mut lp = vec![0.0; self.n_components()];
        Ok(samples
            .rows()
            .map(|x| {
                self.joint_log_prob(x, &mut lp);
                (0..lp.len()).max_by(|&a, &b| lp[a].total_cmp(&lp[b])).unwrap_or(0)
            })
            .collect())
    }

    /// Draws `n` samples (`n >= 1`; 0 is treated as 1): a component by weight, then `mu + L z`.
    pub fn sample(&self, n: usize, rng: &mut impl Rng) -> Samples {
        let d = self.n_dims;
        let n = n.max(1);
        let mut values = Vec::with_capacity(n * d);
        let mut z = vec![0.0; d];
        for _ in 0..n {
            let u: f64 = rng.gen();
            let mut acc = 0.0;
            let mut comp = self.n_components() - 1;
            for (c, w) in self.weights.iter().enumerate() {
                acc += w;
                if u < acc {
                    comp = c;
                    break;
                }
            }
            z.iter_mut().for_each(|v| *v = StandardNormal.sample(rng));
            let l = &self.derived.chol[comp * d * d..(comp + 1) * d * d];
            let mu = self.mean(comp);
            for i in 0..d {
                let mut v = mu[i];
                for j in 0..=i {
                    v += l[i * d + j] * z[j];
                }
                values.push(v);
            }
        }
        Samples::new(d, values).expect("samples of a valid mixture are finite")
    }

    /// One EM iteration from this model on `samples`: returns the updated model and the
    /// mean log-likelihood of *this* model (the value the stopping rule compares).
    pub fn em_step<'a>(
        &self,
        samples: impl Into<SamplesView<'a>>,
        reg_covar: f64,
    ) -> Result<(GaussianMixture, f64), GmmError> {
        let samples = samples.into();
        self.check_dims(samples)?;
        if !(reg_covar.is_finite() && reg_covar >= 0.0) {
            return Err(GmmError::InvalidRegCovar(reg_covar));
        }
        let mut stats = Stats::new(self.n_components(), self.n_dims);
        let ll = em_pass::<true>(self.n_dims, self.n_components(), samples.as_slice(), &self.derived, &mut stats);
        let next = self.m_step(&stats, samples.n_samples(), reg_covar)?;
        Ok((next, ll / samples.n_samples() as f64))
    }

    fn m_step(&self, stats: &Stats, n: usize, reg_covar: f64) -> Result<GaussianMixture, GmmError> {
        let k = self.n_components();
        let d = self.n_dims;
        let eps10 = 10.0 * f64::EPSILON;
        let mut weights = vec![0.0; k];
        let mut means = vec![0.0; k * d];
        let mut covs = vec![0.0; k * d * d];
        let mut shift = vec![0.0; d];
        for c in 0..k {
            let nk = stats.nk[c] + eps10;
            weights[c] = nk / n as f64;
            for j in 0..d {
                shift[j] = stats.s1[c * d + j] / nk;
                means[c * d + j] = self.derived.means[c * d + j] + shift[j];
            }
            let s2 = &stats.s2[c * d * d..(c + 1) * d * d];
            let s = &mut covs[c * d * d..(c + 1) * d * d];
            for i in 0..d {
                for j in 0..=i {
                    let v = s2[i * d + j] / nk - shift[i] * shift[j];
                    s[i * d + j] = v;
                    s[j * d + i] = v;
                }
                s[i * d + i] += reg_covar;
            }
        }
        let sum: f64 = weights.iter().sum();
        weights.iter_mut().for_each(|w| *w /= sum);
        self.kind.restrict(d, &weights, &mut covs);
        if means.iter().chain(&covs).any(|v| !v.is_finite()) {
            return Err(GmmError::NotFinite);
        }
        let derived = Derived::new(&weights, &means, &covs, d)
            .map_err(|component| GmmError::IllDefinedCovariance { component })?;
        Ok(GaussianMixture { n_dims: d, kind: self.kind, weights, covs, derived, fit: None })
    }
}

/// `ln sum exp(v)`, stable.
pub(crate) fn log_sum_exp(v: &[f64]) -> f64 {
    let m = v.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    if m == f64::NEG_INFINITY {
        return m;
    }
    m + v.iter().map(|x| (x - m).exp()).sum::<f64>().ln()
}

/// Samples per block of the E-step: the block's values, log-probabilities and weighted
/// differences stay in L1 cache, and every inner loop runs over a fixed-length array.
const BLOCK: usize = 64;

/// Samples handled together in the Mahalanobis step (two SSE2 registers per value).
const WIDTH: usize = 4;

/// One value per sample of a block.
type Lane = [f64; BLOCK];

/// Sufficient statistics of one E-step, accumulated around the current means, and the
/// block buffers of the pass (allocated once per fit).
struct Stats {
    nk: Vec<f64>,
    s1: Vec<f64>,
    /// Lower triangles of `sum r (x - mu)(x - mu)^T`.
    s2: Vec<f64>,
    /// The block transposed: column `j` holds value `j` of every sample.
    cols: Vec<Lane>,
    /// `ln p(x, k)`, then `exp(ln p(x, k) - max_k)`, per component.
    lp: Vec<Lane>,
}

impl Stats {
    fn new(k: usize, d: usize) -> Self {
        Self {
            nk: vec![0.0; k],
            s1: vec![0.0; k * d],
            s2: vec![0.0; k * d * d],
            cols: vec![[0.0; BLOCK]; d],
            lp: vec![[0.0; BLOCK]; k],
        }
    }

    fn clear(&mut self) {
        self.nk.iter_mut().for_each(|v| *v = 0.0);
        self.s1.iter_mut().for_each(|v| *v = 0.0);
        self.s2.iter_mut().for_each(|v| *v = 0.0);
    }
}

/// Dimensions per tile of [`accumulate`]: a tile's differences and sums fit in registers.
const TILE: usize = 8;

/// Adds one block's statistics of one component, with `r` its responsibilities (0 for padding):
/// `nk += sum r`, `s1_j += sum r (x_j - mu_j)`, `s2_jl += sum r (x_j - mu_j)(x_l - mu_l)` for
/// `l <= j`. Two samples at a time, the dimensions in tiles of [`TILE`] (one tile when
/// `d <= 8`), so the differences and partial sums stay in registers (the sums are two-lane, and
/// their lanes are added at the end of the block).
#[inline(always)]
fn accumulate(d: usize, cols: &[Lane], mu: &[f64], r: &Lane, nk: &mut f64, s1: &mut [f64], s2: &mut [f64]) {
    for j0 in (0..d).step_by(TILE) {
        let jn = (d - j0).min(TILE);
        for l0 in (0..=j0).step_by(TILE) {
            let ln = (d - l0).min(TILE);
            let diag = l0 == j0;
            let mut acc2 = [[0.0; 2]; TILE * TILE];
            let mut acc1 = [[0.0; 2]; TILE];
            let mut acc0 = [0.0; 2];
            for i in (0..BLOCK).step_by(2) {
                let rr = [r[i], r[i + 1]];
                let mut wj = [[0.0; 2]; TILE];
                let mut dl = [[0.0; 2]; TILE];
                for a in 0..jn {
                    let (col, m) = (&cols[j0 + a], mu[j0 + a]);
                    for q in 0..2 {
                        wj[a][q] = rr[q] * (col[i + q] - m);
                    }
                }
                for b in 0..ln {
                    let (col, m) = (&cols[l0 + b], mu[l0 + b]);
                    for q in 0..2 {
                        dl[b][q] = col[i + q] - m;
                    }
                }
                for a in 0..jn {
                    for b in 0..ln {
                        if !diag || b <= a {
                            for q in 0..2 {
                                acc2[a * TILE + b][q] += wj[a][q] * dl[b][q];
                            }
                        }
                    }
                }
                if l0 == 0 {
                    for a in 0..jn {
                        for q in 0..2 {
                            acc1[a][q] += wj[a][q];
                        }
                    }
                }
                for q in 0..2 {
                    acc0[q] += rr[q];
                }
            }
            for a in 0..jn {
                for b in 0..ln {
                    if !diag || b <= a {
                        let v = &acc2[a * TILE + b];
                        s2[(j0 + a) * d + l0 + b] += v[0] + v[1];
                    }
                }
            }
            if l0 == 0 {
                for a in 0..jn {
                    s1[j0 + a] += acc1[a][0] + acc1[a][1];
                }
                if j0 == 0 {
                    *nk += acc0[0] + acc0[1];
                }
            }
        }
    }
}

/// One pass over the data: E-step and (if `ACC`) the M-step statistics; returns the summed
/// log-likelihood. Dispatches to a copy specialised for small `d` so the inner loops unroll.
fn em_pass<const ACC: bool>(d: usize, k: usize, data: &[f64], derived: &Derived, stats: &mut Stats) -> f64 {
    match d {
        1 => em_pass_fixed::<1, ACC>(k, data, derived, stats),
        2 => em_pass_fixed::<2, ACC>(k, data, derived, stats),
        3 => em_pass_fixed::<3, ACC>(k, data, derived, stats),
        4 => em_pass_fixed::<4, ACC>(k, data, derived, stats),
        5 => em_pass_fixed::<5, ACC>(k, data, derived, stats),
        6 => em_pass_fixed::<6, ACC>(k, data, derived, stats),
        7 => em_pass_fixed::<7, ACC>(k, data, derived, stats),
        8 => em_pass_fixed::<8, ACC>(k, data, derived, stats),
        _ => em_pass_impl::<ACC>(d, k, data, derived, stats),
    }
}

fn em_pass_fixed<const D: usize, const ACC: bool>(k: usize, data: &[f64], derived: &Derived, stats: &mut Stats) -> f64 {
    em_pass_impl::<ACC>(D, k, data, derived, stats)
}

/// The pass by blocks of [`BLOCK`] samples, each step a loop across the block's samples (which
/// the compiler vectorises): transpose the block; per component the differences to the mean,
/// the Mahalanobis term through `L_k^-1` and `ln p(x, k)`; the maximum over components; the
/// exponentials ([`linalg::exp_nonpositive`]) and their sum; `ln p(x)`; then (if `ACC`) the
/// responsibilities and the statistics ([`accumulate`]). A last, partial block is padded with
/// copies of its first sample that get responsibility 0. The sums run in another order than
/// sample by sample, so results differ from a per-sample pass in the last digits only.
#[inline(always)]
fn em_pass_impl<const ACC: bool>(d: usize, k: usize, data: &[f64], derived: &Derived, stats: &mut Stats) -> f64 {
    let Stats { nk, s1, s2, cols, lp } = stats;
    let means = &derived.means[..k * d];
    let prec = &derived.prec_chol[..k * d * d];
    let log_norm = &derived.log_norm[..k];
    let (cols, lp) = (&mut cols[..d], &mut lp[..k]);
    let mut total = 0.0;
    let mut max = [0.0; BLOCK];
    let mut sum = [0.0; BLOCK];
    let mut inv = [0.0; BLOCK];
    let mut r = [0.0; BLOCK];
    for block in data.chunks(BLOCK * d) {
        let n_block = block.len() / d;
        for (i, x) in block.chunks_exact(d).enumerate() {
            for j in 0..d {
                cols[j][i] = x[j];
            }
        }
        for i in n_block..BLOCK {
            for j in 0..d {
                cols[j][i] = block[j];
            }
        }
        for c in 0..k {
            let mu = &means[c * d..c * d + d];
            let p = &prec[c * d * d..c * d * d + d * d];
            let (out, norm) = (&mut lp[c], log_norm[c]);
            // Four samples at a time with the loops over d innermost: once d is a constant
            // they unroll, and the four lanes become vector operations held in registers.
            for i0 in (0..BLOCK).step_by(WIDTH) {
                let mut maha = [0.0; WIDTH];
                for row in 0..d {
                    let mut y = [0.0; WIDTH];
                    for j in 0..=row {
                        let (a, m) = (p[row * d + j], mu[j]);
                        let x = &cols[j][i0..i0 + WIDTH];
                        for l in 0..WIDTH {
                            y[l] += a * (x[l] - m);
                        }
                    }
                    for l in 0..WIDTH {
                        maha[l] += y[l] * y[l];
                    }
                }
                for l in 0..WIDTH {
                    out[i0 + l] = norm - 0.5 * maha[l];
                }
            }
        }
        max.copy_from_slice(&lp[0]);
        for l in lp[1..].iter() {
            for i in 0..BLOCK {
                max[i] = if l[i] > max[i] { l[i] } else { max[i] };
            }
        }
        sum.iter_mut().for_each(|v| *v = 0.0);
        for l in lp.iter_mut() {
            for i in 0..BLOCK {
                l[i] = linalg::exp_nonpositive(l[i] - max[i]);
                sum[i] += l[i];
            }
        }
        for i in 0..n_block {
            total += max[i] + sum[i].ln();
        }
        if ACC {
            for i in 0..BLOCK {
                inv[i] = if i < n_block { 1.0 / sum[i] } else { 0.0 };
            }
            for c in 0..k {
                let e = &lp[c];
                for i in 0..BLOCK {
                    r[i] = e[i] * inv[i];
                }
                accumulate(
                    d,
                    cols,
                    &means[c * d..c * d + d],
                    &r,
                    &mut nk[c],
                    &mut s1[c * d..c * d + d],
                    &mut s2[c * d * d..c * d * d + d * d],
                );
            }
        }
    }
    total
}

/// How an EM start partitions the samples before its first M-step (scikit-learn's
/// `init_params`; each start then is [`GaussianMixture::from_labels`] of the partition).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum GmmInit {
    /// k-means (k-means++ seeds, then Lloyd iterations): "kmeans".
    #[default]
    KMeans,
    /// The nearest of k-means++ seeds, without Lloyd iterations: "k-means++".
    KMeansPlusPlus,
    /// A uniformly random component for every sample: "random".
    Random,
    /// The nearest of `n_components` distinct samples drawn uniformly: "random_from_data".
    RandomFromData,
}

impl GmmInit {
    /// The component of every sample at the start.
    pub fn labels<'a>(
        self,
        samples: impl Into<SamplesView<'a>>,
        n_components: usize,
        rng: &mut impl Rng,
    ) -> Result<Vec<usize>, GmmError> {
        self.labels_until(samples, n_components, rng, &|| true)
    }

    /// [`Self::labels`], asking `keep_going` before every k-means iteration
    /// ([`crate::kmeans::KMeansValidParams::fit_until`]): false ends it with [`GmmError::Stopped`].
    pub fn labels_until<'a>(
        self,
        samples: impl Into<SamplesView<'a>>,
        n_components: usize,
        rng: &mut impl Rng,
        keep_going: &dyn Fn() -> bool,
    ) -> Result<Vec<usize>, GmmError> {
        let samples = samples.into();
        let kmeans = KMeansParams::new(n_components).check()?;
        Ok(match self {
            GmmInit::KMeans => match kmeans.fit_until(samples, rng, keep_going) {
                Ok(fitted) => fitted.labels,
                Err(KMeansError::Stopped) => return Err(GmmError::Stopped),
                Err(e) => return Err(e.into()),
            },
            GmmInit::KMeansPlusPlus => crate::kmeans::nearest(samples, &kmeans.seed_centroids(samples, rng)?),
            GmmInit::Random => (0..samples.n_samples()).map(|_| rng.gen_range(0..n_components)).collect(),
            GmmInit::RandomFromData => {
                if n_components > samples.n_samples() {
                    return Err(GmmError::TooManyComponents { n_components, n_samples: samples.n_samples() });
                }
                let picked = rand::seq::index::sample(rng, samples.n_samples(), n_components);
                let centroids: Vec<f64> = picked.iter().flat_map(|i| samples.row(i).iter().copied()).collect();
                crate::kmeans::nearest(samples, &centroids)
            }
        })
    }
}

impl GmmValidParams {
    /// The checked parameters.
    pub fn params(&self) -> &GmmParams {
        &self.0
    }

    fn check_data(&self, samples: SamplesView<'_>) -> Result<(), GmmError> {
        if self.0.n_components > samples.n_samples() {
            return Err(GmmError::TooManyComponents {
                n_components: self.0.n_components,
                n_samples: samples.n_samples(),
            });
        }
        Ok(())
    }

    /// Fits with `n_init` k-means++ starts (seeds drawn from `rng`), keeping the best.
    pub fn fit<'a>(
        &self,
        samples: impl Into<SamplesView<'a>>,
        rng: &mut impl Rng,
    ) -> Result<GaussianMixture, GmmError> {
        self.fit_init(samples, GmmInit::KMeans, rng)
    }

    /// [`Self::fit`] with `n_init` starts of the kind `init`.
    pub fn fit_init<'a>(
        &self,
        samples: impl Into<SamplesView<'a>>,
        init: GmmInit,
        rng: &mut impl Rng,
    ) -> Result<GaussianMixture, GmmError> {
        self.fit_init_until(samples, init, rng, &|| true)
    }

    /// [`Self::fit_init`], asking `keep_going` before every restart and every EM iteration:
    /// once it answers false the fit ends with [`GmmError::Stopped`]. Asking it changes no
    /// result (a Ctrl-C handler, a deadline).
    pub fn fit_init_until<'a>(
        &self,
        samples: impl Into<SamplesView<'a>>,
        init: GmmInit,
        rng: &mut impl Rng,
        keep_going: &dyn Fn() -> bool,
    ) -> Result<GaussianMixture, GmmError> {
        let samples = samples.into();
        self.check_data(samples)?;
        let mut best: Option<GaussianMixture> = None;
        let mut last_err = None;
        for _ in 0..self.0.n_init {
            if !keep_going() {
                return Err(GmmError::Stopped);
            }
            let mut init_rng: ChaCha8Rng = rand::SeedableRng::seed_from_u64(rng.gen());
            let labels = init.labels_until(samples, self.0.n_components, &mut init_rng, keep_going)?;
            let kind = self.0.covariance_type;
            let result = GaussianMixture::from_labels_as(samples, &labels, self.0.n_components, self.0.reg_covar, kind)
                .and_then(|init| self.fit_from_until(samples, &init, keep_going));
            match result {
                Ok(model) => {
                    let better = best.as_ref().is_none_or(|b| {
                        model.fit.map_or(f64::NEG_INFINITY, |f| f.log_likelihood)
                            > b.fit.map_or(f64::NEG_INFINITY, |f| f.log_likelihood)
                    });
                    if better {
                        best = Some(model);
                    }
                }
                Err(GmmError::Stopped) => return Err(GmmError::Stopped),
                Err(e) => last_err = Some(e),
            }
        }
        match best {
            Some(b) => Ok(b),
            None => Err(last_err.unwrap_or(GmmError::ZeroInit)),
        }
    }

    /// Runs EM from the given initial mixture (its weights, means and covariances are used
    /// as they are, its covariances first restricted to this fit's covariance type as
    /// [`GaussianMixture::to_covariance_type`] does; `reg_covar` applies from the first
    /// M-step on).
    pub fn fit_from<'a>(
        &self,
        samples: impl Into<SamplesView<'a>>,
        init: &GaussianMixture,
    ) -> Result<GaussianMixture, GmmError> {
        self.fit_from_until(samples, init, &|| true)
    }

    /// [`Self::fit_from`], asking `keep_going` before every EM iteration (false: the fit ends
    /// with [`GmmError::Stopped`]).
    pub fn fit_from_until<'a>(
        &self,
        samples: impl Into<SamplesView<'a>>,
        init: &GaussianMixture,
        keep_going: &dyn Fn() -> bool,
    ) -> Result<GaussianMixture, GmmError> {
        let samples = samples.into();
        if init.n_dims != samples.n_dims() {
            return Err(GmmError::DimensionMismatch { expected: init.n_dims, got: samples.n_dims() });
        }
        self.check_data(samples)?;
        let n = samples.n_samples();
        let mut model = if init.kind == self.0.covariance_type {
            init.clone()
        } else {
            init.to_covariance_type(self.0.covariance_type)?
        };
        let mut stats = Stats::new(model.n_components(), model.n_dims);
        let mut previous = f64::NEG_INFINITY;
        let mut converged = false;
        let mut n_iter = 0;
        for _ in 0..self.0.max_iter {
            if !keep_going() {
                return Err(GmmError::Stopped);
            }
            n_iter += 1;
            stats.clear();
            let ll =
                em_pass::<true>(model.n_dims, model.n_components(), samples.as_slice(), &model.derived, &mut stats)
                    / n as f64;
            if !ll.is_finite() {
                return Err(GmmError::NotFinite);
            }
            model = model.m_step(&stats, n, self.0.reg_covar)?;
            if (ll - previous).abs() < self.0.tol {
                converged = true;
                break;
            }
            previous = ll;
        }
        let log_likelihood = model.log_likelihood(samples)?;
        model.fit = Some(FitInfo { log_likelihood, n_iter, converged, n_samples: n });
        Ok(model)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;
    use rand::SeedableRng;

    fn two_blobs(n: usize, seed: u64) -> Samples {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let mut values = Vec::new();
        for i in 0..n {
            let (cx, cy) = if i % 3 == 0 { (5.0, 5.0) } else { (-2.0, 0.0) };
            let a: f64 = StandardNormal.sample(&mut rng);
            let b: f64 = StandardNormal.sample(&mut rng);
            values.push(cx + a);
            values.push(cy + 0.5 * a + 0.3 * b);
        }
        Samples::new(2, values).unwrap()
    }

    #[test]
    fn invalid_n_components() {
        // K = 0 is refused before fitting.
        assert_eq!(GmmParams::new(0).check(), Err(GmmError::ZeroComponents));
    }

    #[test]
    fn invalid_reg_covar() {
        // A negative reg_covar is refused.
        assert!(matches!(GmmParams::new(2).reg_covar(-1e-3).check(), Err(GmmError::InvalidRegCovar(_))));
    }

    #[test]
    fn invalid_tol() {
        // A NaN tolerance is refused.
        assert!(matches!(GmmParams::new(2).tol(f64::NAN).check(), Err(GmmError::InvalidTolerance(_))));
    }

    #[test]
    fn invalid_max_iter_and_n_init() {
        // Zero iterations or zero restarts are refused.
        assert_eq!(GmmParams::new(2).max_iter(0).check(), Err(GmmError::ZeroMaxIter));
        assert_eq!(GmmParams::new(2).n_init(0).check(), Err(GmmError::ZeroInit));
    }

    #[test]
    fn more_components_than_samples() {
        // K larger than N is a clear error, not a panic.
        let s = Samples::from_rows(&[[0.0], [1.0]]).unwrap();
        let err = GmmParams::new(3).check().unwrap().fit(&s, &mut ChaCha8Rng::seed_from_u64(0)).unwrap_err();
        assert!(matches!(err, GmmError::TooManyComponents { .. }));
    }

    #[test]
    fn collapsed_component_says_what_to_try() {
        // Duplicated points with reg_covar = 0 give a singular covariance: the error names it.
        let s = Samples::from_rows(&[[1.0, 1.0], [1.0, 1.0], [2.0, 2.0], [3.0, 3.0]]).unwrap();
        let err =
            GmmParams::new(2).reg_covar(0.0).check().unwrap().fit(&s, &mut ChaCha8Rng::seed_from_u64(0)).unwrap_err();
        assert!(err.to_string().contains("reg_covar"), "{err}");
    }

    #[test]
    fn wrong_dimension_query_is_an_error() {
        // Scoring 3-D data with a 2-D model is an error.
        let model =
            GmmParams::new(2).check().unwrap().fit(&two_blobs(90, 1), &mut ChaCha8Rng::seed_from_u64(1)).unwrap();
        let bad = Samples::from_rows(&[[0.0, 0.0, 0.0]]).unwrap();
        assert!(matches!(model.score_samples(&bad), Err(GmmError::DimensionMismatch { expected: 2, got: 3 })));
    }

    #[test]
    fn recovers_two_blobs() {
        // Two well-separated blobs with weights 1/3 and 2/3: EM recovers means and weights.
        let s = two_blobs(3000, 2);
        let model = GmmParams::new(2).n_init(2).check().unwrap().fit(&s, &mut ChaCha8Rng::seed_from_u64(3)).unwrap();
        let big = if model.weights()[0] > 0.5 { 0 } else { 1 };
        assert!((model.weights()[big] - 2.0 / 3.0).abs() < 0.03);
        assert!((model.mean(big)[0] + 2.0).abs() < 0.1);
        assert!((model.mean(1 - big)[0] - 5.0).abs() < 0.15);
        let info = model.fit_info().unwrap();
        assert!(info.converged);
    }

    #[test]
    fn single_gaussian_is_the_sample_moments() {
        // With K = 1 one EM step gives the sample mean and biased covariance (+ reg_covar).
        let s = two_blobs(500, 4);
        let model =
            GmmParams::new(1).reg_covar(0.0).check().unwrap().fit(&s, &mut ChaCha8Rng::seed_from_u64(0)).unwrap();
        let means = s.column_means();
        let vars = s.column_variances();
        assert!((model.mean(0)[0] - means[0]).abs() < 1e-9);
        assert!((model.covariance_slice(0)[0] - vars[0]).abs() < 1e-9);
        assert!((model.covariance_slice(0)[3] - vars[1]).abs() < 1e-9);
    }

    #[test]
    fn record_round_trip() {
        // A model written to its JSON record and read back predicts the same densities.
        let s = two_blobs(300, 5);
        let model = GmmParams::new(2).check().unwrap().fit(&s, &mut ChaCha8Rng::seed_from_u64(5)).unwrap();
        let json = serde_json::to_string(&model.to_record()).unwrap();
        let back = GaussianMixture::from_record(&serde_json::from_str(&json).unwrap()).unwrap();
        let a = model.score_samples(&s).unwrap();
        let b = back.score_samples(&s).unwrap();
        for (x, y) in a.iter().zip(&b) {
            assert!((x - y).abs() < 1e-9);
        }
        assert!(model.to_record().bic.unwrap().is_finite());
    }

    #[test]
    fn bad_parameters_are_refused() {
        // Negative weights or an indefinite covariance cannot make a model.
        let m = vec![DVector::from_vec(vec![0.0])];
        assert!(matches!(
            GaussianMixture::new(vec![-1.0], m.clone(), vec![DMatrix::from_element(1, 1, 1.0)]),
            Err(GmmError::InvalidWeights { .. })
        ));
        assert!(matches!(
            GaussianMixture::new(vec![1.0], m, vec![DMatrix::from_element(1, 1, -1.0)]),
            Err(GmmError::NotPositiveDefinite { component: 0 })
        ));
    }

    #[test]
    fn sampling_reproduces_the_moments() {
        // Samples drawn from a single Gaussian have its mean and covariance.
        let model = GaussianMixture::new(
            vec![1.0],
            vec![DVector::from_vec(vec![1.0, -2.0])],
            vec![DMatrix::from_row_slice(2, 2, &[2.0, 0.6, 0.6, 1.0])],
        )
        .unwrap();
        let s = model.sample(20_000, &mut ChaCha8Rng::seed_from_u64(9));
        let m = s.column_means();
        let v = s.column_variances();
        assert!((m[0] - 1.0).abs() < 0.05 && (m[1] + 2.0).abs() < 0.05);
        assert!((v[0] - 2.0).abs() < 0.08 && (v[1] - 1.0).abs() < 0.05);
    }

    /// Three axis-aligned clusters in 3-D with known standard deviations per axis.
    fn axis_aligned(n: usize, seed: u64) -> (Samples, [[f64; 3]; 3]) {
        let centres = [[0.0, 0.0, 0.0], [10.0, 0.0, 5.0], [0.0, 12.0, -6.0]];
        let sds = [[1.0, 0.3, 2.0], [0.5, 1.5, 0.8], [2.5, 0.4, 1.0]];
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let mut values = Vec::with_capacity(n * 3);
        for i in 0..n {
            let c = i % 3;
            for j in 0..3 {
                let z: f64 = StandardNormal.sample(&mut rng);
                values.push(centres[c][j] + sds[c][j] * z);
            }
        }
        (Samples::new(3, values).unwrap(), sds)
    }

    /// `ln N(x | mu, S)` for a 2 x 2 covariance, written out: `-ln 2pi - 1/2 ln det S - 1/2 e^T S^-1 e`.
    fn log_normal_2d(x: [f64; 2], mu: [f64; 2], s: [[f64; 2]; 2]) -> f64 {
        let det = s[0][0] * s[1][1] - s[0][1] * s[1][0];
        let e = [x[0] - mu[0], x[1] - mu[1]];
        let q = (s[1][1] * e[0] * e[0] - 2.0 * s[0][1] * e[0] * e[1] + s[0][0] * e[1] * e[1]) / det;
        -(2.0 * std::f64::consts::PI).ln() - 0.5 * det.ln() - 0.5 * q
    }

    #[test]
    fn covariance_type_names_parse_and_unknown_ones_say_what_to_use() {
        for kind in CovarianceType::ALL {
            assert_eq!(kind.name().parse::<CovarianceType>(), Ok(kind));
        }
        let err = "diagonal".parse::<CovarianceType>().unwrap_err();
        assert_eq!(err.to_string(), "covariance type \"diagonal\" is unknown: use full, tied, diag or spherical");
        assert_eq!(CovarianceType::default(), CovarianceType::Full);
        assert_eq!(GmmParams::new(2).covariance_type, CovarianceType::Full);
    }

    #[test]
    fn n_parameters_per_type_is_scikit_learns_formula() {
        // K = 3 components in D = 4 dimensions: 2 weights and 12 mean values, then the
        // covariances: 3 x 10 full, 10 tied, 3 x 4 diag, 3 spherical.
        let (k, d) = (3, 4);
        assert_eq!(CovarianceType::Full.n_parameters(k, d), 2 + 12 + 30);
        assert_eq!(CovarianceType::Tied.n_parameters(k, d), 2 + 12 + 10);
        assert_eq!(CovarianceType::Diag.n_parameters(k, d), 2 + 12 + 12);
        assert_eq!(CovarianceType::Spherical.n_parameters(k, d), 2 + 12 + 3);
        assert_eq!(CovarianceType::Full.n_parameters(k, d), crate::bic::n_parameters(k, d));
        for kind in CovarianceType::ALL {
            let model = GaussianMixture::with_covariance_type(
                d,
                kind,
                vec![0.2, 0.3, 0.5],
                (0..k * d).map(|i| i as f64).collect(),
                &match kind {
                    CovarianceType::Full => (0..k).flat_map(|_| identity(d)).collect::<Vec<_>>(),
                    CovarianceType::Tied => identity(d),
                    CovarianceType::Diag => vec![1.5; k * d],
                    CovarianceType::Spherical => vec![2.0; k],
                },
            )
            .unwrap();
            assert_eq!(model.n_parameters(), kind.n_parameters(k, d), "{kind}");
            assert_eq!(model.compact_covariances().len(), kind.compact_len(k, d), "{kind}");
        }
    }

    fn identity(d: usize) -> Vec<f64> {
        (0..d * d).map(|i| if i / d == i % d { 1.0 } else { 0.0 }).collect()
    }

    #[test]
    fn log_likelihood_of_each_type_equals_the_density_written_out() {
        // Two components in 2-D; each type's covariances expanded by hand into 2 x 2 matrices.
        let weights = vec![0.3, 0.7];
        let means = vec![0.0, 1.0, 3.0, -2.0];
        type Matrices = [[[f64; 2]; 2]; 2];
        let cases: [(CovarianceType, Vec<f64>, Matrices); 4] = [
            (
                CovarianceType::Full,
                vec![2.0, 0.5, 0.5, 1.0, 0.7, -0.2, -0.2, 0.4],
                [[[2.0, 0.5], [0.5, 1.0]], [[0.7, -0.2], [-0.2, 0.4]]],
            ),
            (CovarianceType::Tied, vec![2.0, 0.5, 0.5, 1.0], [[[2.0, 0.5], [0.5, 1.0]], [[2.0, 0.5], [0.5, 1.0]]]),
            (CovarianceType::Diag, vec![2.0, 1.0, 0.7, 0.4], [[[2.0, 0.0], [0.0, 1.0]], [[0.7, 0.0], [0.0, 0.4]]]),
            (CovarianceType::Spherical, vec![1.5, 0.3], [[[1.5, 0.0], [0.0, 1.5]], [[0.3, 0.0], [0.0, 0.3]]]),
        ];
        let points = [[0.5, 0.5], [2.0, -1.0], [-1.0, 3.0], [3.5, -2.5]];
        let data = Samples::from_rows(&points).unwrap();
        for (kind, compact, full) in cases {
            let model =
                GaussianMixture::with_covariance_type(2, kind, weights.clone(), means.clone(), &compact).unwrap();
            assert_eq!(model.covariance_type(), kind);
            assert_eq!(model.compact_covariances(), compact);
            let scores = model.score_samples(&data).unwrap();
            let mut total = 0.0;
            for (x, score) in points.iter().zip(&scores) {
                let p: f64 = (0..2)
                    .map(|c| weights[c] * log_normal_2d(*x, [means[2 * c], means[2 * c + 1]], full[c]).exp())
                    .sum();
                assert!((score - p.ln()).abs() < 1e-12, "{kind}: {score} vs {}", p.ln());
                total += p.ln();
            }
            assert!((model.log_likelihood(&data).unwrap() - total / 4.0).abs() < 1e-12, "{kind}");
            // predict_proba by hand too.
            let proba = model.predict_proba(&data).unwrap();
            for (x, row) in points.iter().zip(proba.chunks_exact(2)) {
                let joint: Vec<f64> = (0..2)
                    .map(|c| weights[c] * log_normal_2d(*x, [means[2 * c], means[2 * c + 1]], full[c]).exp())
                    .collect();
                let sum: f64 = joint.iter().sum();
                assert!((row[0] - joint[0] / sum).abs() < 1e-12 && (row[1] - joint[1] / sum).abs() < 1e-12);
            }
        }
    }

    #[test]
    fn a_diag_fit_recovers_the_variances_of_axis_aligned_clusters() {
        let (s, sds) = axis_aligned(6000, 21);
        let params = GmmParams::new(3).n_init(2).covariance_type(CovarianceType::Diag).check().unwrap();
        let model = params.fit(&s, &mut ChaCha8Rng::seed_from_u64(4)).unwrap();
        assert_eq!(model.covariance_type(), CovarianceType::Diag);
        let variances = model.compact_covariances();
        for c in 0..3 {
            // Which cluster: by the mean's largest coordinate.
            let m = model.mean(c);
            let cluster = if m[0] > 5.0 {
                1
            } else if m[1] > 6.0 {
                2
            } else {
                0
            };
            for j in 0..3 {
                let truth = sds[cluster][j] * sds[cluster][j];
                let got = variances[c * 3 + j];
                assert!((got - truth).abs() < 0.08 * truth, "cluster {cluster} axis {j}: {got} vs {truth}");
                for i in 0..3 {
                    if i != j {
                        assert_eq!(model.covariance_slice(c)[i * 3 + j], 0.0);
                    }
                }
            }
        }
        assert!((model.weights().iter().map(|w| (w - 1.0 / 3.0).abs()).sum::<f64>()) < 0.03);
    }

    #[test]
    fn each_types_m_step_is_its_formula_over_the_responsibilities() {
        // One EM step from the same start for every type, against the formulas computed here
        // from the start's responsibilities: N_k = sum r (+ 10 eps), mu_k, then tied
        // sum_k sum_n r (x - mu_k)(x - mu_k)^T / sum N_k, diag the diagonal of each component's
        // covariance, spherical its mean; reg_covar on the diagonal.
        let s = two_blobs(400, 8);
        let reg = 1e-3;
        let full_start = GaussianMixture::with_covariance_type(
            2,
            CovarianceType::Full,
            vec![0.5, 0.5],
            vec![4.0, 4.0, -1.0, 0.5],
            &[1.0, 0.2, 0.2, 1.0, 2.0, 0.0, 0.0, 2.0],
        )
        .unwrap();
        let (n, k, d) = (s.n_samples(), 2, 2);
        let eps10 = 10.0 * f64::EPSILON;
        for kind in CovarianceType::ALL {
            let start = full_start.to_covariance_type(kind).unwrap();
            let r = start.predict_proba(&s).unwrap();
            let nk: Vec<f64> = (0..k).map(|c| (0..n).map(|i| r[i * k + c]).sum::<f64>() + eps10).collect();
            let mu: Vec<[f64; 2]> = (0..k)
                .map(|c| {
                    let mut m = [0.0; 2];
                    for (i, x) in s.rows().enumerate() {
                        m[0] += r[i * k + c] * x[0];
                        m[1] += r[i * k + c] * x[1];
                    }
                    [m[0] / nk[c], m[1] / nk[c]]
                })
                .collect();
            let scatter: Vec<[f64; 4]> = (0..k)
                .map(|c| {
                    let mut v = [0.0; 4];
                    for (i, x) in s.rows().enumerate() {
                        let e = [x[0] - mu[c][0], x[1] - mu[c][1]];
                        for a in 0..2 {
                            for b in 0..2 {
                                v[a * 2 + b] += r[i * k + c] * e[a] * e[b];
                            }
                        }
                    }
                    v
                })
                .collect();
            let total: f64 = nk.iter().sum();
            let (next, _) = start.em_step(&s, reg).unwrap();
            assert_eq!(next.covariance_type(), kind);
            let on_diagonal = |i: usize| if i == 0 || i == 3 { reg } else { 0.0 };
            let expected: Vec<f64> = match kind {
                CovarianceType::Full => {
                    (0..k * 4).map(|i| scatter[i / 4][i % 4] / nk[i / 4] + on_diagonal(i % 4)).collect()
                }
                CovarianceType::Tied => {
                    (0..4).map(|i| (scatter[0][i] + scatter[1][i]) / total + on_diagonal(i)).collect()
                }
                CovarianceType::Diag => (0..k * d).map(|i| scatter[i / d][(i % d) * 3] / nk[i / d] + reg).collect(),
                CovarianceType::Spherical => {
                    (0..k).map(|c| (scatter[c][0] + scatter[c][3]) / (2.0 * nk[c]) + reg).collect()
                }
            };
            let got = next.compact_covariances();
            assert_eq!(got.len(), expected.len());
            for (g, e) in got.iter().zip(&expected) {
                assert!((g - e).abs() < 1e-10 * e.abs().max(1.0), "{kind}: {got:?} vs {expected:?}");
            }
            for c in 0..k {
                assert!((next.weights()[c] - nk[c] / total).abs() < 1e-12);
                assert!((next.mean(c)[0] - mu[c][0]).abs() < 1e-10 && (next.mean(c)[1] - mu[c][1]).abs() < 1e-10);
            }
        }
    }

    #[test]
    fn the_full_type_is_the_default_and_unchanged() {
        // Full with the type given explicitly is the default fit, bit for bit.
        let s = two_blobs(500, 12);
        let a = GmmParams::new(3).n_init(2).check().unwrap().fit(&s, &mut ChaCha8Rng::seed_from_u64(6)).unwrap();
        let b = GmmParams::new(3)
            .n_init(2)
            .covariance_type(CovarianceType::Full)
            .check()
            .unwrap()
            .fit(&s, &mut ChaCha8Rng::seed_from_u64(6))
            .unwrap();
        assert_eq!(a, b);
        // The record of a full fit reads "full"; params of a full fit leave the type out of JSON.
        assert_eq!(serde_json::to_value(a.to_record()).unwrap()["covariance_type"], "full");
        assert!(serde_json::to_value(GmmParams::new(2)).unwrap().get("covariance_type").is_none());
    }

    #[test]
    fn every_type_round_trips_through_its_record_and_a_wrong_structure_is_refused() {
        let s = two_blobs(300, 15);
        for kind in CovarianceType::ALL {
            let model = GmmParams::new(2)
                .covariance_type(kind)
                .check()
                .unwrap()
                .fit(&s, &mut ChaCha8Rng::seed_from_u64(2))
                .unwrap();
            let record = model.to_record();
            assert_eq!(record.covariance_type, kind);
            let json = serde_json::to_string(&record).unwrap();
            let back = GaussianMixture::from_record(&serde_json::from_str(&json).unwrap()).unwrap();
            assert_eq!(back.covariance_type(), kind);
            assert_eq!(back.weights(), model.weights());
            assert_eq!(back.compact_covariances(), model.compact_covariances());
            assert_eq!(back.score_samples(&s).unwrap(), model.score_samples(&s).unwrap());
            let bic = crate::bic::bic_of(model.fit_info().unwrap().log_likelihood, 300.0, kind.n_parameters(2, 2));
            assert_eq!(record.bic, Some(bic));
        }
        // Weights that sum to 1 only within rounding are read back as written.
        let odd = GaussianMixture::with_covariance_type(
            1,
            CovarianceType::Spherical,
            vec![0.7, 0.2, 0.1],
            vec![0.0, 1.0, 2.0],
            &[1.0, 1.0, 1.0],
        )
        .unwrap();
        assert_ne!(odd.weights().iter().sum::<f64>(), 1.0);
        assert_eq!(odd.weights(), &[0.7, 0.2, 0.1]);
        assert_eq!(GaussianMixture::from_record(&odd.to_record()).unwrap(), odd);
        // A full record relabelled diag is refused; a record without a type reads as full.
        let full = GmmParams::new(2).check().unwrap().fit(&s, &mut ChaCha8Rng::seed_from_u64(2)).unwrap();
        let mut record = full.to_record();
        record.covariance_type = CovarianceType::Diag;
        assert!(matches!(GaussianMixture::from_record(&record), Err(GmmError::InconsistentShapes { .. })));
        let mut value = serde_json::to_value(full.to_record()).unwrap();
        value.as_object_mut().unwrap().remove("covariance_type");
        let old: GmmRecord = serde_json::from_value(value).unwrap();
        assert_eq!(GaussianMixture::from_record(&old).unwrap().covariance_type(), CovarianceType::Full);
    }

    #[test]
    fn a_restricted_type_fits_where_full_covariances_collapse() {
        // Samples on a line: with reg_covar = 0 a full covariance is singular, a diag one is not.
        let rows: Vec<[f64; 2]> = (0..60).map(|i| [i as f64 % 30.0, 2.0 * (i as f64 % 30.0)]).collect();
        let s = Samples::from_rows(&rows).unwrap();
        let full = GmmParams::new(1).reg_covar(0.0).check().unwrap().fit(&s, &mut ChaCha8Rng::seed_from_u64(0));
        assert!(full.is_err());
        let diag = GmmParams::new(1)
            .reg_covar(0.0)
            .covariance_type(CovarianceType::Diag)
            .check()
            .unwrap()
            .fit(&s, &mut ChaCha8Rng::seed_from_u64(0))
            .unwrap();
        let v = diag.compact_covariances();
        assert!((v[1] - 4.0 * v[0]).abs() < 1e-9, "{v:?}");
    }

    #[test]
    fn sampling_a_diag_mixture_reproduces_its_variances() {
        let model =
            GaussianMixture::with_covariance_type(2, CovarianceType::Diag, vec![1.0], vec![1.0, -2.0], &[4.0, 0.25])
                .unwrap();
        let s = model.sample(20_000, &mut ChaCha8Rng::seed_from_u64(3));
        let v = s.column_variances();
        assert!((v[0] - 4.0).abs() < 0.15 && (v[1] - 0.25).abs() < 0.01, "{v:?}");
    }

    #[test]
    fn precisions_are_the_inverse_covariances() {
        let model = GaussianMixture::with_covariance_type(
            2,
            CovarianceType::Tied,
            vec![0.4, 0.6],
            vec![0.0, 0.0, 1.0, 1.0],
            &[2.0, 0.6, 0.6, 1.0],
        )
        .unwrap();
        for c in 0..2 {
            let p = model.precision(c);
            let s = model.covariance_slice(c);
            for i in 0..2 {
                for j in 0..2 {
                    let v: f64 = (0..2).map(|m| s[i * 2 + m] * p[m * 2 + j]).sum();
                    assert!((v - if i == j { 1.0 } else { 0.0 }).abs() < 1e-12);
                }
            }
            let l = model.precision_cholesky_slice(c);
            assert_eq!(l[1], 0.0, "lower triangular");
        }
    }

    #[test]
    fn keep_going_stops_a_fit_and_asking_it_changes_nothing() {
        let s = two_blobs(400, 3);
        let params = GmmParams::new(2).n_init(3).check().unwrap();
        let asked = std::cell::Cell::new(0usize);
        let counting = || {
            asked.set(asked.get() + 1);
            true
        };
        let a = params.fit_init_until(&s, GmmInit::KMeans, &mut ChaCha8Rng::seed_from_u64(1), &counting).unwrap();
        let b = params.fit(&s, &mut ChaCha8Rng::seed_from_u64(1)).unwrap();
        assert_eq!(a, b);
        assert!(asked.get() >= 3 + a.fit_info().unwrap().n_iter, "asked {} times", asked.get());
        let calls = std::cell::Cell::new(0usize);
        let stop_soon = || {
            calls.set(calls.get() + 1);
            calls.get() < 5
        };
        let stopped = params.fit_init_until(&s, GmmInit::KMeans, &mut ChaCha8Rng::seed_from_u64(1), &stop_soon);
        assert_eq!(stopped, Err(GmmError::Stopped));
        assert_eq!(calls.get(), 5, "nothing runs after the hook says no");
        // The k-means start asks too: a no on the second call (the first Lloyd iteration of the
        // first start) stops the fit inside k-means, as Stopped, not as a k-means error.
        let calls = std::cell::Cell::new(0usize);
        let stop_in_kmeans = || {
            calls.set(calls.get() + 1);
            calls.get() < 2
        };
        let stopped = params.fit_init_until(&s, GmmInit::KMeans, &mut ChaCha8Rng::seed_from_u64(1), &stop_in_kmeans);
        assert_eq!(stopped, Err(GmmError::Stopped));
        assert_eq!(calls.get(), 2);
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(24))]

        #[test]
        fn responsibilities_sum_to_one(seed in 0u64..500, k in 1usize..5) {
            // Every row of predict_proba is a probability distribution.
            let s = two_blobs(120, seed);
            let model = GmmParams::new(k).check().unwrap().fit(&s, &mut ChaCha8Rng::seed_from_u64(seed)).unwrap();
            let r = model.predict_proba(&s).unwrap();
            prop_assert_eq!(r.len(), s.n_samples() * k);
            for row in r.chunks_exact(k) {
                prop_assert!((row.iter().sum::<f64>() - 1.0).abs() < 1e-9);
                prop_assert!(row.iter().all(|v| *v >= 0.0));
            }
        }

        #[test]
        fn em_never_decreases_log_likelihood(seed in 0u64..500, k in 1usize..5) {
            // Each EM step must not lower the mean log-likelihood (up to rounding and the
            // small reg_covar term).
            let s = two_blobs(150, seed);
            let mut rng = ChaCha8Rng::seed_from_u64(seed);
            let partition = KMeansParams::new(k).check().unwrap().fit(&s, &mut rng).unwrap();
            let mut model = GaussianMixture::from_labels(&s, &partition.labels, k, 1e-9).unwrap();
            let mut previous = f64::NEG_INFINITY;
            for _ in 0..15 {
                let (next, ll) = model.em_step(&s, 1e-9).unwrap();
                prop_assert!(ll >= previous - 1e-7, "{} < {}", ll, previous);
                previous = ll;
                model = next;
            }
        }

        #[test]
        fn log_likelihood_is_mean_of_scores(seed in 0u64..500) {
            // The mean log-likelihood equals the mean of score_samples, and the fused EM
            // pass computes the same value as the slow per-sample path.
            let s = two_blobs(80, seed);
            let model = GmmParams::new(2).max_iter(3).check().unwrap().fit(&s, &mut ChaCha8Rng::seed_from_u64(seed)).unwrap();
            let scores = model.score_samples(&s).unwrap();
            let mean = scores.iter().sum::<f64>() / scores.len() as f64;
            prop_assert!((mean - model.log_likelihood(&s).unwrap()).abs() < 1e-9);
            let (_, ll) = model.em_step(&s, 1e-6).unwrap();
            prop_assert!((ll - mean).abs() < 1e-9);
        }
    }
}
