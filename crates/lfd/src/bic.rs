//! The Bayesian information criterion for Gaussian mixtures and the choice of K by it.
//! Thesis section 2.1.3.2 names BIC (after Calinon & Billard 2008) for choosing the number of
//! components; DESIGN section 8 asks for an effective sample count because samples along
//! one demonstration are strongly correlated. Fitting is done by `gmm`.

use rand::Rng;

use crate::gmm::{GaussianMixture, GmmError, GmmParams};
use crate::samples::Samples;

/// Number of free parameters of a full-covariance mixture: `(K-1) + K D + K D(D+1)/2`.
pub fn n_parameters(n_components: usize, n_dims: usize) -> usize {
    let (k, d) = (n_components, n_dims);
    (k - 1) + k * d + k * d * (d + 1) / 2
}

/// `BIC = -2 ln L + p ln N_eff` where `ln L = N_eff x mean log-likelihood`: each effective
/// sample carries the mean log-likelihood of the data it stands for.
pub fn bic(mean_log_likelihood: f64, n_effective: f64, n_components: usize, n_dims: usize) -> f64 {
    -2.0 * mean_log_likelihood * n_effective + n_parameters(n_components, n_dims) as f64 * n_effective.ln()
}

/// How many independent samples a data set counts as in BIC.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub enum EffectiveSamples {
    /// Every sample counts: right for independent data (`helplab gmm fit`).
    All,
    /// Demonstrations: `N_eff = n_demonstrations x points_per_demonstration`, at most N.
    /// Samples along one trajectory are nearly copies of their neighbours, so a
    /// demonstration counts as a few independent points (default 8, about one per
    /// distinguishable stretch of a reaching gesture); plain N would make BIC add
    /// components until each hugs a few neighbouring samples.
    PerDemonstration {
        /// Number of demonstrations behind the samples.
        n_demonstrations: usize,
        /// Independent points each demonstration counts as.
        points_per_demonstration: usize,
    },
}

impl EffectiveSamples {
    /// The effective count for `n_samples` samples (at least 1).
    pub fn count(&self, n_samples: usize) -> f64 {
        match *self {
            EffectiveSamples::All => n_samples as f64,
            EffectiveSamples::PerDemonstration { n_demonstrations, points_per_demonstration } => {
                (n_demonstrations * points_per_demonstration).clamp(1, n_samples.max(1)) as f64
            }
        }
    }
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

/// Fits every K in `k_range` (skipping values larger than the number of samples, and K
/// whose fit fails when a smaller K already fitted) with the settings of `template` and
/// picks the smallest BIC under `effective`.
pub fn select_k(
    samples: &Samples,
    k_range: std::ops::RangeInclusive<usize>,
    template: &GmmParams,
    effective: EffectiveSamples,
    rng: &mut impl Rng,
) -> Result<KSelection, GmmError> {
    let n_eff = effective.count(samples.n_samples());
    let mut scores = Vec::new();
    let mut best: Option<(f64, usize, GaussianMixture)> = None;
    let mut first_err = None;
    for k in k_range {
        if k > samples.n_samples() {
            break;
        }
        let params = GmmParams { n_components: k, ..template.clone() }.check()?;
        match params.fit(samples, rng) {
            Ok(model) => {
                let ll = model.fit_info().map_or(f64::NEG_INFINITY, |f| f.log_likelihood);
                let score = bic(ll, n_eff, k, samples.n_dims());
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
    fn effective_count_is_capped() {
        // The per-demonstration rule never counts more samples than there are.
        let rule = EffectiveSamples::PerDemonstration { n_demonstrations: 4, points_per_demonstration: 8 };
        assert_eq!(rule.count(1000), 32.0);
        assert_eq!(rule.count(10), 10.0);
    }
}
