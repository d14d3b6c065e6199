//! Gaussian mixture regression: a `gmm` mixture conditioned on any subset of its dimensions.
//! This is the regression of thesis section 2.1.3.2 and DESIGN section 8 (Calinon & Billard
//! 2008; Sung 2004): `task` queries it at every reproduction step, once per object frame.
//!
//! For inputs `i` and outputs `o`, component k gives
//! `h_k ~ w_k N(x_i | mu_i,k, S_ii,k)`, `m_k = mu_o,k + S_oi,k S_ii,k^-1 (x_i - mu_i,k)` and
//! `S_k = S_oo,k - S_oi,k S_ii,k^-1 S_io,k`; the prediction is moment-matched:
//! `m = sum h_k m_k`, `S = sum h_k (S_k + (m_k - m)(m_k - m)^T)`.
//! Everything that does not depend on the query (the gains `S_oi S_ii^-1`, the conditional
//! covariances, the inverse Cholesky factors and log-determinants of `S_ii`) is computed
//! once in [`Gmr::new`]; a query allocates nothing.

use thiserror::Error;

use crate::gmm::GaussianMixture;
use crate::linalg;

const LN_2PI: f64 = 1.837_877_066_409_345_5;

/// Why a regression could not be built or queried.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum GmrError {
    /// No input dimension given.
    #[error("no input dimensions: condition on at least one dimension (e.g. time, dimension 0)")]
    NoInputs,
    /// No dimension left to predict.
    #[error("no output dimensions: leave at least one dimension of the model out of the inputs")]
    NoOutputs,
    /// A dimension index outside the model.
    #[error("dimension {index} is outside the model, which has dimensions 0..{n_dims}: use indices below {n_dims}")]
    DimensionOutOfRange {
        /// The bad index.
        index: usize,
        /// Dimensions of the model.
        n_dims: usize,
    },
    /// A dimension used twice.
    #[error("dimension {0} is given twice: list each input and output dimension once")]
    DuplicateDimension(usize),
    /// A query of the wrong length.
    #[error("the query has {got} values but the regression has {expected} inputs: give one value per input dimension")]
    QueryLength {
        /// Inputs of the regression.
        expected: usize,
        /// Values given.
        got: usize,
    },
    /// A NaN or infinite query value.
    #[error("query value {0} is not finite: give finite inputs")]
    QueryNotFinite(f64),
    /// The input block of a component's covariance is singular.
    #[error(
        "component {0}'s covariance restricted to the inputs is not positive definite: refit with a larger reg_covar"
    )]
    SingularInputBlock(usize),
    /// Samples with fewer columns than the dimensions the regression reads.
    #[error("the samples have {got} columns but the regression reads dimensions up to {expected}: give rows over every dimension of the mixture")]
    SampleWidth {
        /// Columns the regression needs.
        expected: usize,
        /// Columns given.
        got: usize,
    },
    /// An output buffer of the wrong size.
    #[error("output buffer made for another regression: get it from Gmr::new_output")]
    BufferSize,
}

/// How a prediction's covariance combines the components' conditional covariances `S_k`
/// with responsibilities `h_k`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
pub enum GmrCovariance {
    /// The covariance of the mixture, moment-matched (DESIGN section 8):
    /// `sum h_k (S_k + (m_k - m)(m_k - m)^T)`. Honest about the spread between components,
    /// including the linear extrapolation of a broad component's mean into a phase where
    /// it has no data.
    #[default]
    MomentMatched,
    /// The covariance of `m = sum h_k m_k` as a linear combination of independent Gaussian
    /// estimates: `sum h_k^2 S_k` (Calinon, Guenter & Billard 2007, the formulation the
    /// thesis's mouse task comes from). A component with a small responsibility adds
    /// almost nothing, so a tight component keeps its precision where it holds.
    IndependentComponents,
}

/// A mixture conditioned on a fixed set of input dimensions, ready for fast queries.
#[derive(Debug, Clone, PartialEq)]
pub struct Gmr {
    input_dims: Vec<usize>,
    output_dims: Vec<usize>,
    n_components: usize,
    mu_in: Vec<f64>,
    mu_out: Vec<f64>,
    /// `S_oi S_ii^-1`, `k x n_out x n_in`.
    gain: Vec<f64>,
    /// `S_oo - S_oi S_ii^-1 S_io`, `k x n_out x n_out`.
    cond_cov: Vec<f64>,
    /// Inverse Cholesky factors of `S_ii`, `k x n_in x n_in`.
    prec_chol_in: Vec<f64>,
    /// `ln w_k - n_in/2 ln 2pi - 1/2 ln |S_ii,k|`.
    log_norm_in: Vec<f64>,
}

/// Caller-owned result and scratch space of a query; make it with [`Gmr::new_output`].
#[derive(Debug, Clone, PartialEq)]
pub struct GmrOutput {
    /// Predicted mean, one value per output dimension.
    pub mean: Vec<f64>,
    /// Predicted covariance, row-major `n_out x n_out`.
    pub covariance: Vec<f64>,
    /// Responsibilities `h_k` of the last query.
    pub responsibilities: Vec<f64>,
    component_means: Vec<f64>,
    diff: Vec<f64>,
}

impl GmrOutput {
    /// Entry `(i, j)` of the covariance.
    pub fn covariance_at(&self, i: usize, j: usize) -> f64 {
        self.covariance[i * self.mean.len() + j]
    }
}

impl Gmr {
    /// Conditions `gmm` on `input_dims`; the outputs are the other dimensions, in order.
    pub fn new(gmm: &GaussianMixture, input_dims: &[usize]) -> Result<Self, GmrError> {
        let outputs: Vec<usize> = (0..gmm.n_dims()).filter(|d| !input_dims.contains(d)).collect();
        Self::with_outputs(gmm, input_dims, &outputs)
    }

    /// Conditions `gmm` on `input_dims` and predicts `output_dims` (any disjoint subsets).
    pub fn with_outputs(gmm: &GaussianMixture, input_dims: &[usize], output_dims: &[usize]) -> Result<Self, GmrError> {
        let d = gmm.n_dims();
        if input_dims.is_empty() {
            return Err(GmrError::NoInputs);
        }
        if output_dims.is_empty() {
            return Err(GmrError::NoOutputs);
        }
        let mut seen = vec![false; d];
        for &index in input_dims.iter().chain(output_dims) {
            if index >= d {
                return Err(GmrError::DimensionOutOfRange { index, n_dims: d });
            }
            if seen[index] {
                return Err(GmrError::DuplicateDimension(index));
            }
            seen[index] = true;
        }
        let (ni, no, k) = (input_dims.len(), output_dims.len(), gmm.n_components());
        let mut gmr = Gmr {
            input_dims: input_dims.to_vec(),
            output_dims: output_dims.to_vec(),
            n_components: k,
            mu_in: Vec::with_capacity(k * ni),
            mu_out: Vec::with_capacity(k * no),
            gain: vec![0.0; k * no * ni],
            cond_cov: vec![0.0; k * no * no],
            prec_chol_in: vec![0.0; k * ni * ni],
            log_norm_in: vec![0.0; k],
        };
        let mut s_ii = vec![0.0; ni * ni];
        let mut l = vec![0.0; ni * ni];
        let mut s_ii_inv = vec![0.0; ni * ni];
        for c in 0..k {
            let mean = gmm.mean(c);
            let s = gmm.covariance_slice(c);
            gmr.mu_in.extend(input_dims.iter().map(|&i| mean[i]));
            gmr.mu_out.extend(output_dims.iter().map(|&o| mean[o]));
            for (a, &i) in input_dims.iter().enumerate() {
                for (b, &j) in input_dims.iter().enumerate() {
                    s_ii[a * ni + b] = s[i * d + j];
                }
            }
            if !linalg::cholesky(&s_ii, ni, &mut l) {
                return Err(GmrError::SingularInputBlock(c));
            }
            let p = &mut gmr.prec_chol_in[c * ni * ni..(c + 1) * ni * ni];
            linalg::invert_lower(&l, ni, p);
            linalg::inverse_from_inv_cholesky(p, ni, &mut s_ii_inv);
            gmr.log_norm_in[c] =
                gmm.weights()[c].ln() - 0.5 * (ni as f64 * LN_2PI + linalg::log_det_from_cholesky(&l, ni));
            let gain = &mut gmr.gain[c * no * ni..(c + 1) * no * ni];
            for (a, &o) in output_dims.iter().enumerate() {
                for b in 0..ni {
                    gain[a * ni + b] =
                        input_dims.iter().enumerate().map(|(p_idx, &i)| s[o * d + i] * s_ii_inv[p_idx * ni + b]).sum();
                }
            }
            let cond = &mut gmr.cond_cov[c * no * no..(c + 1) * no * no];
            for (a, &o1) in output_dims.iter().enumerate() {
                for (b, &o2) in output_dims.iter().enumerate() {
                    let correction: f64 =
                        input_dims.iter().enumerate().map(|(p_idx, &i)| gain[a * ni + p_idx] * s[i * d + o2]).sum();
                    cond[a * no + b] = s[o1 * d + o2] - correction;
                }
            }
            // Symmetrise against rounding.
            for a in 0..no {
                for b in 0..a {
                    let v = 0.5 * (cond[a * no + b] + cond[b * no + a]);
                    cond[a * no + b] = v;
                    cond[b * no + a] = v;
                }
            }
        }
        Ok(gmr)
    }

    /// Input dimensions of the model, in query order.
    pub fn input_dims(&self) -> &[usize] {
        &self.input_dims
    }

    /// Output dimensions of the model, in prediction order.
    pub fn output_dims(&self) -> &[usize] {
        &self.output_dims
    }

    /// A result buffer sized for this regression.
    pub fn new_output(&self) -> GmrOutput {
        let (ni, no, k) = (self.input_dims.len(), self.output_dims.len(), self.n_components);
        GmrOutput {
            mean: vec![0.0; no],
            covariance: vec![0.0; no * no],
            responsibilities: vec![0.0; k],
            component_means: vec![0.0; k * no],
            diff: vec![0.0; ni],
        }
    }

    /// Predicts the conditional mean and covariance at `input` into `out`, allocating nothing.
    pub fn predict_into(&self, input: &[f64], out: &mut GmrOutput) -> Result<(), GmrError> {
        self.predict_into_with(input, GmrCovariance::MomentMatched, out)
    }

    /// As [`Gmr::predict_into`], with the covariance combined by `rule` (the mean is the
    /// same for every rule).
    pub fn predict_into_with(&self, input: &[f64], rule: GmrCovariance, out: &mut GmrOutput) -> Result<(), GmrError> {
        let (ni, no, k) = (self.input_dims.len(), self.output_dims.len(), self.n_components);
        if input.len() != ni {
            return Err(GmrError::QueryLength { expected: ni, got: input.len() });
        }
        if let Some(&bad) = input.iter().find(|v| !v.is_finite()) {
            return Err(GmrError::QueryNotFinite(bad));
        }
        if out.mean.len() != no || out.responsibilities.len() != k || out.diff.len() != ni {
            return Err(GmrError::BufferSize);
        }
        let GmrOutput { mean, covariance, responsibilities: h, component_means, diff } = out;
        let mut max_log = f64::NEG_INFINITY;
        for c in 0..k {
            let mu_in = &self.mu_in[c * ni..(c + 1) * ni];
            for j in 0..ni {
                diff[j] = input[j] - mu_in[j];
            }
            let p = &self.prec_chol_in[c * ni * ni..(c + 1) * ni * ni];
            let mut maha = 0.0;
            for a in 0..ni {
                let mut y = 0.0;
                for b in 0..=a {
                    y += p[a * ni + b] * diff[b];
                }
                maha += y * y;
            }
            let log_h = self.log_norm_in[c] - 0.5 * maha;
            h[c] = log_h;
            if log_h > max_log {
                max_log = log_h;
            }
            let gain = &self.gain[c * no * ni..(c + 1) * no * ni];
            let mu_out = &self.mu_out[c * no..(c + 1) * no];
            let m = &mut component_means[c * no..(c + 1) * no];
            for a in 0..no {
                let mut v = mu_out[a];
                for b in 0..ni {
                    v += gain[a * ni + b] * diff[b];
                }
                m[a] = v;
            }
        }
        let mut sum = 0.0;
        for v in h.iter_mut() {
            *v = (*v - max_log).exp();
            sum += *v;
        }
        let inv = 1.0 / sum;
        mean.iter_mut().for_each(|v| *v = 0.0);
        for c in 0..k {
            h[c] *= inv;
            let m = &component_means[c * no..(c + 1) * no];
            for a in 0..no {
                mean[a] += h[c] * m[a];
            }
        }
        covariance.iter_mut().for_each(|v| *v = 0.0);
        for c in 0..k {
            let m = &component_means[c * no..(c + 1) * no];
            let s = &self.cond_cov[c * no * no..(c + 1) * no * no];
            let hc = h[c];
            for a in 0..no {
                let da = m[a] - mean[a];
                for b in 0..=a {
                    covariance[a * no + b] += match rule {
                        GmrCovariance::MomentMatched => hc * (s[a * no + b] + da * (m[b] - mean[b])),
                        GmrCovariance::IndependentComponents => hc * hc * s[a * no + b],
                    };
                }
            }
        }
        for a in 0..no {
            for b in 0..a {
                covariance[b * no + a] = covariance[a * no + b];
            }
        }
        Ok(())
    }

    /// Convenience: a query returning a fresh buffer.
    pub fn predict(&self, input: &[f64]) -> Result<GmrOutput, GmrError> {
        let mut out = self.new_output();
        self.predict_into(input, &mut out)?;
        Ok(out)
    }
}

/// `chi2_{d, 0.95}`, the 95% quantile of the chi-squared distribution with `d` degrees of
/// freedom: a sample of `N(m, S)` in `d` dimensions lies within Mahalanobis distance
/// `sqrt(chi2_{d,0.95})` of `m` with probability 0.95. Exact (to 1e-9) for `d <= 3`
/// (for `d = 2` it is `-2 ln 0.05`); the Wilson-Hilferty approximation above (within 0.5%).
pub fn chi2_95(d: usize) -> f64 {
    match d {
        0 => 0.0,
        1 => 3.841_458_820_694_124,
        2 => -2.0 * 0.05f64.ln(),
        3 => 7.814_727_903_251_178,
        _ => {
            let (d, z) = (d as f64, 1.644_853_626_951_472_2);
            let v = 2.0 / (9.0 * d);
            d * (1.0 - v + z * v.sqrt()).powi(3)
        }
    }
}

impl Gmr {
    /// Coverage of the regression's band: the fraction of `samples` (rows over every
    /// dimension of the mixture, e.g. `(s, c_1, .., c_D)`) whose outputs lie inside the band
    /// at their inputs, that is `(x_o - m(x_i))^T S(x_i)^-1 (x_o - m(x_i)) <= chi2_{D,0.95}`
    /// with `m` and `S` the prediction under `rule` and `D` the number of outputs (the band
    /// holds 95% of what it predicts). Samples must have as many columns as the mixture had.
    pub fn band_coverage(&self, samples: &crate::samples::Samples, rule: GmrCovariance) -> Result<f64, GmrError> {
        let n_dims = self.input_dims.iter().chain(&self.output_dims).max().map_or(0, |m| m + 1);
        if samples.n_dims() < n_dims {
            return Err(GmrError::SampleWidth { expected: n_dims, got: samples.n_dims() });
        }
        let (ni, no) = (self.input_dims.len(), self.output_dims.len());
        let threshold = chi2_95(no);
        let mut out = self.new_output();
        let (mut input, mut e) = (vec![0.0; ni], vec![0.0; no]);
        let (mut l, mut y) = (vec![0.0; no * no], vec![0.0; no]);
        let mut inside = 0usize;
        for row in 0..samples.n_samples() {
            let x = samples.row(row);
            for (v, &i) in input.iter_mut().zip(&self.input_dims) {
                *v = x[i];
            }
            self.predict_into_with(&input, rule, &mut out)?;
            for ((v, &o), m) in e.iter_mut().zip(&self.output_dims).zip(&out.mean) {
                *v = x[o] - m;
            }
            inside += usize::from(linalg::squared_mahalanobis(&out.covariance, &e, no, &mut l, &mut y) <= threshold);
        }
        Ok(inside as f64 / samples.n_samples() as f64)
    }

    /// Width of the regression's band: the mean over `inputs` (each one query, e.g. `[s]` on
    /// a time grid) of `sqrt(trace S)`, the root of the summed variances of the predicted
    /// covariance `S` under `rule` (in the outputs' units; for one output, its standard
    /// deviation). `0` for no inputs.
    pub fn band_width(&self, inputs: &[Vec<f64>], rule: GmrCovariance) -> Result<f64, GmrError> {
        let no = self.output_dims.len();
        let mut out = self.new_output();
        let mut sum = 0.0;
        for input in inputs {
            self.predict_into_with(input, rule, &mut out)?;
            sum += (0..no).map(|a| out.covariance[a * no + a]).sum::<f64>().max(0.0).sqrt();
        }
        Ok(if inputs.is_empty() { 0.0 } else { sum / inputs.len() as f64 })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{DMatrix, DVector};
    use proptest::prelude::*;

    fn spd(values: &[f64], d: usize) -> DMatrix<f64> {
        let a = DMatrix::from_row_slice(d, d, values);
        &a * a.transpose() + DMatrix::identity(d, d) * 0.5
    }

    #[test]
    fn refuses_bad_dimensions() {
        // Inputs outside the model, no inputs, or all dimensions as inputs are errors.
        let g = GaussianMixture::new(vec![1.0], vec![DVector::zeros(3)], vec![DMatrix::identity(3, 3)]).unwrap();
        assert!(matches!(Gmr::new(&g, &[3]), Err(GmrError::DimensionOutOfRange { index: 3, n_dims: 3 })));
        assert_eq!(Gmr::new(&g, &[]), Err(GmrError::NoInputs));
        assert_eq!(Gmr::new(&g, &[0, 1, 2]), Err(GmrError::NoOutputs));
        assert_eq!(Gmr::with_outputs(&g, &[0], &[0, 1]), Err(GmrError::DuplicateDimension(0)));
        let gmr = Gmr::new(&g, &[0]).unwrap();
        assert!(matches!(gmr.predict(&[0.0, 1.0]), Err(GmrError::QueryLength { expected: 1, got: 2 })));
        assert!(matches!(gmr.predict(&[f64::NAN]), Err(GmrError::QueryNotFinite(_))));
    }

    #[test]
    fn a_restricted_mixture_conditions_as_its_full_covariances() {
        // GMR of a tied, diag or spherical mixture is GMR of the same mixture with its
        // covariances written out as full matrices, to the last bit.
        use crate::gmm::CovarianceType;
        let (weights, means) = (vec![0.4, 0.6], vec![0.0, 1.0, -1.0, 2.0, 0.5, 3.0]);
        for (kind, compact) in [
            (CovarianceType::Tied, vec![1.0, 0.3, 0.1, 0.3, 2.0, 0.4, 0.1, 0.4, 1.5]),
            (CovarianceType::Diag, vec![1.0, 2.0, 0.5, 0.3, 0.7, 1.2]),
            (CovarianceType::Spherical, vec![0.8, 1.7]),
        ] {
            let restricted =
                GaussianMixture::with_covariance_type(3, kind, weights.clone(), means.clone(), &compact).unwrap();
            let full = GaussianMixture::new(weights.clone(), restricted.means(), restricted.covariances()).unwrap();
            assert_eq!(full.covariance_type(), CovarianceType::Full);
            let (a, b) = (Gmr::new(&restricted, &[0]).unwrap(), Gmr::new(&full, &[0]).unwrap());
            for t in [-1.0, 0.0, 0.3, 2.0] {
                assert_eq!(a.predict(&[t]).unwrap(), b.predict(&[t]).unwrap(), "{kind} at {t}");
            }
        }
    }

    #[test]
    fn independent_components_rule_weights_covariances_by_squared_responsibility() {
        // Midway between two equally weighted components the rule gives
        // 0.25 (S_1 + S_2) and no between-component spread; the mean is unchanged.
        let g = GaussianMixture::new(
            vec![0.5, 0.5],
            vec![DVector::from_vec(vec![0.0, 10.0]), DVector::from_vec(vec![1.0, -10.0])],
            vec![
                DMatrix::from_row_slice(2, 2, &[0.01, 0.0, 0.0, 1.0]),
                DMatrix::from_row_slice(2, 2, &[0.01, 0.0, 0.0, 3.0]),
            ],
        )
        .unwrap();
        let gmr = Gmr::new(&g, &[0]).unwrap();
        let mut a = gmr.new_output();
        let mut b = gmr.new_output();
        gmr.predict_into_with(&[0.5], GmrCovariance::IndependentComponents, &mut a).unwrap();
        gmr.predict_into_with(&[0.5], GmrCovariance::MomentMatched, &mut b).unwrap();
        assert!((a.mean[0] - b.mean[0]).abs() < 1e-12);
        assert!((a.covariance[0] - 0.25 * (1.0 + 3.0)).abs() < 1e-9, "{:?}", a.covariance);
        assert!(b.covariance[0] > 50.0, "moment matching includes the spread: {:?}", b.covariance);
    }

    #[test]
    fn mixture_of_two_separated_lines_picks_the_near_one() {
        // Two components at t = 0 and t = 1 with different outputs: near t = 0 the
        // prediction is component 0's, and the variance there is its own.
        let g = GaussianMixture::new(
            vec![0.5, 0.5],
            vec![DVector::from_vec(vec![0.0, 10.0]), DVector::from_vec(vec![1.0, -10.0])],
            vec![DMatrix::from_row_slice(2, 2, &[0.01, 0.0, 0.0, 1.0]); 2],
        )
        .unwrap();
        let out = Gmr::new(&g, &[0]).unwrap().predict(&[0.0]).unwrap();
        assert!((out.mean[0] - 10.0).abs() < 1e-6);
        assert!((out.covariance[0] - 1.0).abs() < 1e-6);
        let mid = Gmr::new(&g, &[0]).unwrap().predict(&[0.5]).unwrap();
        // Halfway, both are equally responsible: mean 0, variance 1 + 100 (spread of means).
        assert!(mid.mean[0].abs() < 1e-9);
        assert!((mid.covariance[0] - 101.0).abs() < 1e-6);
    }

    /// `n` samples of `N(mean, cov)` as rows, from a seeded generator.
    fn draw(mean: &DVector<f64>, cov: &DMatrix<f64>, n: usize, seed: u64) -> crate::samples::Samples {
        use rand::{Rng, SeedableRng};
        let l = cov.clone().cholesky().unwrap().l();
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
        let d = mean.len();
        let mut values = Vec::with_capacity(n * d);
        for _ in 0..n {
            let z = DVector::from_fn(d, |_, _| rng.sample::<f64, _>(rand_distr::StandardNormal));
            values.extend((mean + &l * z).iter());
        }
        crate::samples::Samples::new(d, values).unwrap()
    }

    #[test]
    fn chi2_quantiles_match_the_tables() {
        // chi2_{d,0.95} for d = 1, 2, 3 (tables: 3.841, 5.991, 7.815) and the approximation
        // for d = 4 and 10 (9.488, 18.307) within 0.5%.
        assert!((chi2_95(1) - 3.841_459).abs() < 1e-6);
        assert!((chi2_95(2) - 5.991_465).abs() < 1e-6);
        assert!((chi2_95(3) - 7.814_728).abs() < 1e-6);
        assert!((chi2_95(4) / 9.487_729 - 1.0).abs() < 5e-3, "{}", chi2_95(4));
        assert!((chi2_95(10) / 18.307_038 - 1.0).abs() < 5e-3, "{}", chi2_95(10));
    }

    #[test]
    fn the_band_of_a_single_gaussian_holds_95_percent_of_its_samples() {
        // Samples of one known Gaussian on (s, c1, c2): its GMR on s is the exact conditional,
        // so 95% of the samples lie in the band (4000 samples: standard error 0.0034).
        // The same model with a quarter of the covariance (half the width) holds only
        // P(chi2_2 <= 5.99 / 4) = 1 - exp(-0.749) = 0.527 of them.
        let mean = DVector::from_vec(vec![0.5, 10.0, -3.0]);
        let cov = spd(&[0.3, 0.0, 0.0, 0.4, 1.2, 0.0, -0.2, 0.5, 0.9], 3);
        let samples = draw(&mean, &cov, 4000, 7);
        let wide = GaussianMixture::new(vec![1.0], vec![mean.clone()], vec![cov.clone()]).unwrap();
        let narrow = GaussianMixture::new(vec![1.0], vec![mean.clone()], vec![&cov * 0.25]).unwrap();
        let (wide, narrow) = (Gmr::new(&wide, &[0]).unwrap(), Gmr::new(&narrow, &[0]).unwrap());
        for rule in [GmrCovariance::MomentMatched, GmrCovariance::IndependentComponents] {
            let c = wide.band_coverage(&samples, rule).unwrap();
            assert!((c - 0.95).abs() < 0.015, "{rule:?}: {c}");
            let c = narrow.band_coverage(&samples, rule).unwrap();
            assert!((c - 0.527).abs() < 0.03, "{rule:?}: {c}");
        }
        // Width: sqrt(trace) of the textbook conditional covariance at every time, and half
        // that for the narrow model.
        let cond = |a: usize, b: usize| cov[(a, b)] - cov[(a, 0)] * cov[(0, b)] / cov[(0, 0)];
        let expected = (cond(1, 1) + cond(2, 2)).sqrt();
        let grid: Vec<Vec<f64>> = (0..11).map(|j| vec![j as f64 / 10.0]).collect();
        let w = wide.band_width(&grid, GmrCovariance::MomentMatched).unwrap();
        assert!((w - expected).abs() < 1e-9, "{w} {expected}");
        let w = narrow.band_width(&grid, GmrCovariance::MomentMatched).unwrap();
        assert!((w - 0.5 * expected).abs() < 1e-9, "{w}");
        assert_eq!(wide.band_width(&[], GmrCovariance::MomentMatched).unwrap(), 0.0);
    }

    #[test]
    fn band_width_follows_the_covariance_rule_between_components() {
        // Midway between two components (variances 1 and 3) the independent-components band
        // has variance 0.25 (1 + 3) = 1, so width 1; the moment-matched one includes the
        // spread of the means (variance 2 + 100).
        let g = GaussianMixture::new(
            vec![0.5, 0.5],
            vec![DVector::from_vec(vec![0.0, 10.0]), DVector::from_vec(vec![1.0, -10.0])],
            vec![
                DMatrix::from_row_slice(2, 2, &[0.01, 0.0, 0.0, 1.0]),
                DMatrix::from_row_slice(2, 2, &[0.01, 0.0, 0.0, 3.0]),
            ],
        )
        .unwrap();
        let gmr = Gmr::new(&g, &[0]).unwrap();
        let w = gmr.band_width(&[vec![0.5]], GmrCovariance::IndependentComponents).unwrap();
        assert!((w - 1.0).abs() < 1e-9, "{w}");
        let w = gmr.band_width(&[vec![0.5]], GmrCovariance::MomentMatched).unwrap();
        assert!((w - 102f64.sqrt()).abs() < 1e-6, "{w}");
        // A sample at the mean is inside; one 3 sd out (of the width-1 band) is not.
        let samples = crate::samples::Samples::new(2, vec![0.5, 0.0, 0.5, 3.0]).unwrap();
        assert_eq!(gmr.band_coverage(&samples, GmrCovariance::IndependentComponents).unwrap(), 0.5);
        let short = crate::samples::Samples::new(1, vec![0.5]).unwrap();
        assert!(matches!(
            gmr.band_coverage(&short, GmrCovariance::MomentMatched),
            Err(GmrError::SampleWidth { expected: 2, got: 1 })
        ));
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(64))]

        #[test]
        fn single_gaussian_gives_the_textbook_conditional(
            values in proptest::collection::vec(-2.0f64..2.0, 9),
            mean in proptest::collection::vec(-5.0f64..5.0, 3),
            t in -3.0f64..3.0,
            input in 0usize..3,
        ) {
            // With K = 1, GMR must equal mu_o + S_oi S_ii^-1 (x - mu_i) and
            // S_oo - S_oi S_ii^-1 S_io computed directly with nalgebra.
            let s = spd(&values, 3);
            let g = GaussianMixture::new(vec![1.0], vec![DVector::from_vec(mean.clone())], vec![s.clone()]).unwrap();
            let gmr = Gmr::new(&g, &[input]).unwrap();
            let out = gmr.predict(&[t]).unwrap();
            let outs: Vec<usize> = (0..3).filter(|&d| d != input).collect();
            for (a, &o) in outs.iter().enumerate() {
                let expected = mean[o] + s[(o, input)] / s[(input, input)] * (t - mean[input]);
                prop_assert!((out.mean[a] - expected).abs() < 1e-9);
                for (b, &o2) in outs.iter().enumerate() {
                    let expected = s[(o, o2)] - s[(o, input)] * s[(input, o2)] / s[(input, input)];
                    prop_assert!((out.covariance_at(a, b) - expected).abs() < 1e-9);
                }
            }
            prop_assert!((out.responsibilities[0] - 1.0).abs() < 1e-12);
        }

        #[test]
        fn responsibilities_sum_to_one_and_covariance_is_psd(
            t in -2.0f64..3.0,
            offsets in proptest::collection::vec(-3.0f64..3.0, 5),
        ) {
            // For any query the h_k form a distribution and the moment-matched covariance
            // is symmetric with a positive diagonal and determinant.
            let means = offsets.iter().enumerate().map(|(i, o)| DVector::from_vec(vec![i as f64 * 0.25, *o, -o])).collect();
            let covs = (0..5).map(|i| spd(&[1.0, 0.1 * i as f64, 0.0, 0.2, 1.0, 0.3, 0.0, 0.1, 1.0], 3) * 0.1).collect();
            let g = GaussianMixture::new(vec![0.2; 5], means, covs).unwrap();
            let out = Gmr::new(&g, &[0]).unwrap().predict(&[t]).unwrap();
            prop_assert!((out.responsibilities.iter().sum::<f64>() - 1.0).abs() < 1e-12);
            let c = DMatrix::from_row_slice(2, 2, &out.covariance);
            prop_assert!((c[(0, 1)] - c[(1, 0)]).abs() < 1e-12);
            prop_assert!(c[(0, 0)] > 0.0 && c.determinant() > 0.0);
        }
    }
}
