//! The Bayesian information criterion for Gaussian mixtures and the choice of K by it.
//! Thesis section 2.1.3.2 names BIC (after Calinon & Billard 2008) for choosing the number of
//! components; DESIGN section 8 asks for an effective sample count because samples along
//! one demonstration are strongly correlated: [`effective_sample_count`] estimates it from the
//! samples' autocorrelation, and [`max_components`] caps K so that no mixture has more
//! parameters than the effective samples carry. Fitting is done by `gmm`.

use rand::Rng;

use crate::gmm::{CovarianceType, GaussianMixture, GmmError, GmmParams};
use crate::samples::{Samples, SamplesView};

/// Number of free parameters of a full-covariance mixture: `(K-1) + K D + K D(D+1)/2`
/// ([`CovarianceType::n_parameters`] counts every type).
pub fn n_parameters(n_components: usize, n_dims: usize) -> usize {
    CovarianceType::Full.n_parameters(n_components, n_dims)
}

/// `BIC = -2 ln L + p ln N` where `ln L = N x mean log-likelihood`, for `n_samples` samples
/// (the samples themselves, or an effective count, each standing for the mean log-likelihood
/// of the data it stands for), of a full-covariance mixture.
pub fn bic(mean_log_likelihood: f64, n_samples: f64, n_components: usize, n_dims: usize) -> f64 {
    bic_of(mean_log_likelihood, n_samples, n_parameters(n_components, n_dims))
}

/// `BIC = -2 ln L + p ln N` for a model of `n_parameters` free parameters.
pub fn bic_of(mean_log_likelihood: f64, n_samples: f64, n_parameters: usize) -> f64 {
    -2.0 * mean_log_likelihood * n_samples + n_parameters as f64 * n_samples.ln()
}

/// BIC of `model` (its own covariance type's parameter count) at a mean log-likelihood.
pub fn mixture_bic(model: &GaussianMixture, mean_log_likelihood: f64, n_samples: f64) -> f64 {
    bic_of(mean_log_likelihood, n_samples, model.n_parameters())
}

/// `AIC = -2 ln L + 2 p` of `model` (scikit-learn's definition) at a mean log-likelihood.
pub fn mixture_aic(model: &GaussianMixture, mean_log_likelihood: f64, n_samples: f64) -> f64 {
    -2.0 * mean_log_likelihood * n_samples + 2.0 * model.n_parameters() as f64
}

/// How many independent samples a data set counts as in BIC and in the parameter cap.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub enum EffectiveSamples {
    /// Every sample counts: right for independent data (`helplab gmm fit`).
    All,
    /// A count estimated from the data, e.g. by [`effective_sample_count`] for samples along
    /// trajectories (at most the number of samples).
    Estimated(f64),
}

impl EffectiveSamples {
    /// The effective count for `n_samples` samples (at least 1).
    pub fn count(&self, n_samples: usize) -> f64 {
        match *self {
            EffectiveSamples::All => n_samples.max(1) as f64,
            EffectiveSamples::Estimated(n) => n.clamp(1.0, n_samples.max(1) as f64),
        }
    }
}

/// The effective number of independent samples in `sequences`, each the samples of one
/// trajectory in order (rows of a [`Samples`]): `N_eff = N / tau`, with `tau` the integrated
/// autocorrelation time `1 + 2 sum_{k >= 1} rho_k` of the pooled autocorrelation `rho_k`
/// (every column of every sequence, each centred on its own mean, weighted by its variance),
/// summed up to the first lag where `rho_k` is no longer positive (Geyer's initial positive
/// sequence, simplified). Constant columns (the phase is not, but a coordinate may be) carry no
/// information and are skipped. Samples along a smooth trajectory are near copies of their
/// neighbours, so `tau` is large and a demonstration counts as a few samples; independent
/// rows give `tau` near 1. The result lies in `[n_sequences, N]`.
pub fn effective_sample_count(sequences: &[Samples]) -> f64 {
    let total: usize = sequences.iter().map(Samples::n_samples).sum();
    if total == 0 {
        return 0.0;
    }
    let max_lag = sequences.iter().map(Samples::n_samples).max().unwrap_or(0);
    // Pooled autocovariance sums per lag and the pooled variance (lag 0).
    let mut cov = vec![0.0; max_lag];
    for seq in sequences {
        let (n, d) = (seq.n_samples(), seq.n_dims());
        let means = seq.column_means();
        for c in 0..d {
            let x: Vec<f64> = seq.rows().map(|r| r[c] - means[c]).collect();
            let var: f64 = x.iter().map(|v| v * v).sum();
            if var <= 1e-12 * n as f64 {
                continue;
            }
            for (k, slot) in cov.iter_mut().enumerate().take(n) {
                *slot += x.iter().zip(&x[k..]).map(|(a, b)| a * b).sum::<f64>();
            }
        }
    }
    if cov[0] <= 0.0 {
        return total as f64;
    }
    let mut tau = 1.0;
    for c in &cov[1..] {
        let rho = c / cov[0];
        if rho <= 0.0 {
            break;
        }
        tau += 2.0 * rho;
    }
    (total as f64 / tau).clamp(sequences.len().min(total) as f64, total as f64)
}

/// The largest K whose full-covariance mixture in `n_dims` dimensions has no more free
/// parameters than the numbers `n_effective` independent samples carry (`n_effective x
/// n_dims`); at least 1. A mixture with more parameters than that can fit the noise of each
/// sample, and BIC's penalty no longer guards against it.
pub fn max_components(n_effective: f64, n_dims: usize) -> usize {
    max_components_of(CovarianceType::Full, n_effective, n_dims)
}

/// [`max_components`] for mixtures of covariance type `kind` (a restricted type has fewer
/// parameters per component, so its cap is higher).
pub fn max_components_of(kind: CovarianceType, n_effective: f64, n_dims: usize) -> usize {
    max_components_by(n_effective * n_dims as f64, |k| kind.n_parameters(k, n_dims))
}

/// The largest K (at least 1) whose model has no more free parameters, `n_parameters(K)`
/// (increasing in K), than `numbers`: the cap of [`max_components_of`] for any model family
/// (the joint TP-GMM counts its own parameters).
pub fn max_components_by(numbers: f64, n_parameters: impl Fn(usize) -> usize) -> usize {
    let mut k = 1;
    while n_parameters(k + 1) as f64 <= numbers {
        k += 1;
    }
    k
}

/// The outcome of [`select_k`]: every K tried with its BIC, and the chosen model.
#[derive(Debug, Clone)]
pub struct KSelection {
    /// `(K, BIC)` for every K that fitted, in increasing K.
    pub scores: Vec<(usize, f64)>,
    /// K with the smallest BIC.
    pub best_k: usize,
    /// The model fitted with `best_k` components.
    pub model: GaussianMixture,
}

/// Fits every K in `k_range` (skipping values larger than the number of samples, values
/// with more parameters than the effective samples carry ([`max_components`]; the smallest
/// K of the range is always tried), and K whose fit fails when a smaller K already fitted)
/// with the settings of `template` and picks the smallest BIC under `effective`.
pub fn select_k<'a>(
    samples: impl Into<SamplesView<'a>>,
    k_range: std::ops::RangeInclusive<usize>,
    template: &GmmParams,
    effective: EffectiveSamples,
    rng: &mut impl Rng,
) -> Result<KSelection, GmmError> {
    let samples = samples.into();
    let n_eff = effective.count(samples.n_samples());
    let mut scores = Vec::new();
    let mut best: Option<(f64, usize, GaussianMixture)> = None;
    let mut first_err = None;
    let cap = max_components_of(template.covariance_type, n_eff, samples.n_dims());
    let lowest = *k_range.start();
    for k in k_range {
        if k > samples.n_samples() || (k > cap && k > lowest) {
            break;
        }
        let params = GmmParams { n_components: k, ..template.clone() }.check()?;
        match params.fit(samples, rng) {
            Ok(model) => {
                let ll = model.fit_info().map_or(f64::NEG_INFINITY, |f| f.log_likelihood);
                let score = mixture_bic(&model, ll, n_eff);
                scores.push((k, score));
                if best.as_ref().is_none_or(|(b, _, _)| score < *b) {
                    best = Some((score, k, model));
                }
            }
            Err(e) => {
                if first_err.is_none() {
                    first_err = Some(e);
                }
            }
        }
    }
    match best {
        Some((_, best_k, model)) => Ok(KSelection { scores, best_k, model }),
        None => Err(first_err.unwrap_or(GmmError::ZeroComponents)),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;
    use rand_distr::{Distribution, StandardNormal};

    #[test]
    fn parameter_count_matches_the_formula() {
        // K = 3, D = 2: 2 weights + 6 mean values + 9 covariance values = 17.
        assert_eq!(n_parameters(3, 2), 17);
        assert_eq!(n_parameters(1, 1), 2);
    }

    #[test]
    fn bic_picks_the_true_number_of_blobs() {
        // Three separated blobs of independent samples: BIC over K = 1..5 must pick 3.
        let mut rng = ChaCha8Rng::seed_from_u64(11);
        let mut values = Vec::new();
        for i in 0..600 {
            let c = [(0.0, 0.0), (8.0, 0.0), (0.0, 8.0)][i % 3];
            let a: f64 = StandardNormal.sample(&mut rng);
            let b: f64 = StandardNormal.sample(&mut rng);
            values.extend([c.0 + a, c.1 + b]);
        }
        let s = Samples::new(2, values).unwrap();
        let sel = select_k(&s, 1..=5, &GmmParams::new(1).n_init(2), EffectiveSamples::All, &mut rng).unwrap();
        assert_eq!(sel.best_k, 3, "{:?}", sel.scores);
        assert_eq!(sel.scores.len(), 5);
    }

    #[test]
    fn select_k_counts_the_parameters_of_the_templates_covariance_type() {
        // A spherical template: every K's score is BIC with spherical's parameter count, and
        // the chosen model is spherical; its cap comes later than full's.
        let mut rng = ChaCha8Rng::seed_from_u64(4);
        let mut values = Vec::new();
        for i in 0..300 {
            let c = [(0.0, 0.0), (9.0, 0.0)][i % 2];
            let a: f64 = StandardNormal.sample(&mut rng);
            let b: f64 = StandardNormal.sample(&mut rng);
            values.extend([c.0 + a, c.1 + b]);
        }
        let s = Samples::new(2, values).unwrap();
        let template = GmmParams::new(1).covariance_type(CovarianceType::Spherical);
        let sel = select_k(&s, 1..=4, &template, EffectiveSamples::All, &mut ChaCha8Rng::seed_from_u64(1)).unwrap();
        assert_eq!(sel.best_k, 2, "{:?}", sel.scores);
        assert_eq!(sel.model.covariance_type(), CovarianceType::Spherical);
        let ll = sel.model.fit_info().unwrap().log_likelihood;
        let p = CovarianceType::Spherical.n_parameters(2, 2);
        assert_eq!(p, 1 + 4 + 2);
        let (_, score) = sel.scores.iter().find(|(k, _)| *k == 2).copied().unwrap();
        assert_eq!(score, -2.0 * ll * 300.0 + p as f64 * 300f64.ln());
        assert_eq!(mixture_bic(&sel.model, ll, 300.0), score);
        assert_eq!(mixture_aic(&sel.model, ll, 300.0), -2.0 * ll * 300.0 + 2.0 * p as f64);
        // 4 points in 2-D (8 numbers): full allows K = 1 (5 parameters; 2 would need 11),
        // spherical K = 2 (7 parameters; 3 would need 11).
        assert_eq!(max_components_of(CovarianceType::Full, 4.0, 2), 1);
        assert_eq!(max_components_of(CovarianceType::Spherical, 4.0, 2), 2);
    }

    #[test]
    fn effective_count_is_capped() {
        // An estimated count never exceeds the samples, and is at least 1.
        assert_eq!(EffectiveSamples::Estimated(32.0).count(1000), 32.0);
        assert_eq!(EffectiveSamples::Estimated(32.0).count(10), 10.0);
        assert_eq!(EffectiveSamples::Estimated(0.0).count(10), 1.0);
    }

    #[test]
    fn independent_rows_count_fully_and_smooth_trajectories_count_as_a_few() {
        // White noise has no autocorrelation: N_eff near N (within 25%). A smooth stroke of
        // 100 samples (a smoothstep plus a slow bow) is nearly its own neighbours: it counts
        // as fewer than 10 samples, and three of them as three times one.
        let mut rng = ChaCha8Rng::seed_from_u64(5);
        let noise: Vec<f64> = (0..400).map(|_| StandardNormal.sample(&mut rng)).collect();
        let white = Samples::new(2, noise).unwrap();
        let n = effective_sample_count(std::slice::from_ref(&white));
        assert!((150.0..=200.0).contains(&n), "{n}");
        let stroke = |phase: f64| {
            let rows: Vec<[f64; 2]> = (0..100)
                .map(|i| {
                    let u = i as f64 / 99.0;
                    [u * u * (3.0 - 2.0 * u) * 40.0, 5.0 * (std::f64::consts::PI * u + phase).sin()]
                })
                .collect();
            Samples::from_rows(&rows).unwrap()
        };
        let one = effective_sample_count(&[stroke(0.0)]);
        assert!((1.0..10.0).contains(&one), "{one}");
        let three = effective_sample_count(&[stroke(0.0), stroke(0.0), stroke(0.0)]);
        assert!((three - 3.0 * one).abs() < 1e-9, "{three} {one}");
    }

    #[test]
    fn no_mixture_has_more_parameters_than_the_effective_numbers() {
        // 2D: K = 1 has 5 parameters, K = 2 has 11. Four independent points carry 8 numbers,
        // so K = 1 is the most; 24 effective samples in 3D (72 numbers) allow K = 7 (69).
        assert_eq!(max_components(4.0, 2), 1);
        assert_eq!(max_components(24.0, 3), 7);
        assert!(n_parameters(7, 3) <= 72 && n_parameters(8, 3) > 72);
        // select_k on 4 points never goes past K = 1.
        let s = Samples::from_rows(&[[0.0, 0.0], [1.0, 0.5], [5.0, 5.0], [6.0, 4.0]]).unwrap();
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        let sel = select_k(&s, 1..=4, &GmmParams::new(1), EffectiveSamples::All, &mut rng).unwrap();
        assert_eq!(sel.best_k, 1, "{:?}", sel.scores);
        assert_eq!(sel.scores.len(), 1);
    }
}
