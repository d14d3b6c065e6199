//! Seeded k-means: k-means++ seeding (Arthur & Vassilvitskii 2007) then Lloyd iterations.
//! It gives the Gaussian mixture of `gmm` its starting partition (thesis section 2.1.3.2:
//! "a rough k-means clustering technique is first applied to the data").

use rand::Rng;
use thiserror::Error;

use crate::samples::SamplesView;

/// Calls `$f::<D>(args)` with `D` the number of dimensions `$d` when it is 1 to 8, so that the
/// loops over dimensions unroll, and `$f::<0>` (dimensions read at run time) otherwise. The
/// arithmetic is the same in every copy, so results are bit for bit those of the generic one.
macro_rules! by_dims {
    ($d:expr, $f:ident($($arg:expr),*)) => {
        match $d {
            1 => $f::<1>($($arg),*),
            2 => $f::<2>($($arg),*),
            3 => $f::<3>($($arg),*),
            4 => $f::<4>($($arg),*),
            5 => $f::<5>($($arg),*),
            6 => $f::<6>($($arg),*),
            7 => $f::<7>($($arg),*),
            8 => $f::<8>($($arg),*),
            _ => $f::<0>($($arg),*),
        }
    };
}

/// Why k-means refused its parameters or data.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum KMeansError {
    /// `n_clusters` was 0.
    #[error("n_clusters must be at least 1: ask for one cluster or more")]
    ZeroClusters,
    /// More clusters than samples.
    #[error(
        "n_clusters ({n_clusters}) is larger than the number of samples ({n_samples}): try fewer clusters or more data"
    )]
    TooManyClusters {
        /// Clusters asked for.
        n_clusters: usize,
        /// Samples given.
        n_samples: usize,
    },
    /// `max_iter` was 0.
    #[error("max_iter must be at least 1: 300 is the usual choice")]
    ZeroMaxIter,
    /// `tol` was negative or not finite.
    #[error("tol must be finite and >= 0, got {0}: 1e-4 is the usual choice")]
    InvalidTolerance(f64),
    /// The `keep_going` hook of [`KMeansValidParams::fit_until`] said no (a Ctrl-C, a deadline).
    #[error("k-means stopped before it converged: keep_going answered false")]
    Stopped,
}

/// Hyperparameters of k-means; check them with [`KMeansParams::check`].
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct KMeansParams {
    /// Number of clusters (required, >= 1).
    pub n_clusters: usize,
    /// Largest number of Lloyd iterations (default 300).
    pub max_iter: usize,
    /// Stop when the squared movement of all centroids is below `tol` times the mean
    /// per-column variance of the data (scikit-learn's rule; default 1e-4).
    pub tol: f64,
}

impl KMeansParams {
    /// Parameters for `n_clusters` clusters with the documented defaults.
    pub fn new(n_clusters: usize) -> Self {
        Self { n_clusters, max_iter: 300, tol: 1e-4 }
    }

    /// Checks every rule, once, before fitting.
    pub fn check(&self) -> Result<KMeansValidParams, KMeansError> {
        if self.n_clusters == 0 {
            return Err(KMeansError::ZeroClusters);
        }
        if self.max_iter == 0 {
            return Err(KMeansError::ZeroMaxIter);
        }
        if !(self.tol.is_finite() && self.tol >= 0.0) {
            return Err(KMeansError::InvalidTolerance(self.tol));
        }
        Ok(KMeansValidParams(self.clone()))
    }
}

/// Checked k-means parameters.
#[derive(Debug, Clone, PartialEq)]
pub struct KMeansValidParams(KMeansParams);

/// A fitted k-means partition.
#[derive(Debug, Clone, PartialEq)]
pub struct KMeans {
    /// Centroids, `n_clusters x n_dims`, row-major.
    pub centroids: Vec<f64>,
    /// Number of values per centroid.
    pub n_dims: usize,
    /// Cluster index of every sample.
    pub labels: Vec<usize>,
    /// Sum of squared distances of the samples to their centroids.
    pub inertia: f64,
    /// Lloyd iterations done.
    pub n_iter: usize,
}

impl KMeans {
    /// Centroid `cluster` as a slice.
    pub fn centroid(&self, cluster: usize) -> &[f64] {
        &self.centroids[cluster * self.n_dims..(cluster + 1) * self.n_dims]
    }
}

#[inline(always)]
fn squared_distance(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| (x - y) * (x - y)).sum()
}

impl KMeansValidParams {
    /// The checked parameters.
    pub fn params(&self) -> &KMeansParams {
        &self.0
    }

    /// k-means++ seeding: the first centre uniformly, then each next centre drawn with
    /// probability proportional to the squared distance to the nearest centre so far,
    /// keeping the best of `2 + ln k` candidates (the greedy variant).
    pub fn seed_centroids<'a>(
        &self,
        samples: impl Into<SamplesView<'a>>,
        rng: &mut impl Rng,
    ) -> Result<Vec<f64>, KMeansError> {
        let samples = samples.into();
        let k = self.0.n_clusters;
        let n = samples.n_samples();
        let d = samples.n_dims();
        if k > n {
            return Err(KMeansError::TooManyClusters { n_clusters: k, n_samples: n });
        }
        let mut centroids = Vec::with_capacity(k * d);
        centroids.extend_from_slice(samples.row(rng.gen_range(0..n)));
        let mut closest: Vec<f64> = samples.rows().map(|x| squared_distance(x, &centroids[0..d])).collect();
        let n_trials = 2 + (k as f64).ln().floor() as usize;
        let mut candidate_dist = vec![0.0; n];
        let mut best_dist = vec![0.0; n];
        for _ in 1..k {
            let total: f64 = closest.iter().sum();
            let mut best_candidate = None;
            let mut best_potential = f64::INFINITY;
            for _ in 0..n_trials {
                let candidate = if total > 0.0 {
                    let mut target = rng.gen::<f64>() * total;
                    let mut chosen = n - 1;
                    for (i, c) in closest.iter().enumerate() {
                        if target < *c {
                            chosen = i;
                            break;
                        }
                        target -= c;
                    }
                    chosen
                } else {
                    rng.gen_range(0..n)
                };
                let c = samples.row(candidate);
                let potential = by_dims!(d, capped_distances(samples, c, &closest, &mut candidate_dist));
                if potential < best_potential {
                    best_potential = potential;
                    best_candidate = Some(candidate);
                    std::mem::swap(&mut best_dist, &mut candidate_dist);
                }
            }
            let chosen = best_candidate.unwrap_or(0);
            centroids.extend_from_slice(samples.row(chosen));
            std::mem::swap(&mut closest, &mut best_dist);
        }
        Ok(centroids)
    }

    /// Seeds with k-means++ and runs Lloyd iterations until the centroids stop moving.
    /// An empty cluster is moved to the sample farthest from its centroid.
    pub fn fit<'a>(&self, samples: impl Into<SamplesView<'a>>, rng: &mut impl Rng) -> Result<KMeans, KMeansError> {
        self.fit_until(samples, rng, &|| true)
    }

    /// [`Self::fit`], asking `keep_going` before every Lloyd iteration: once it answers false
    /// the fit ends with [`KMeansError::Stopped`]. Asking it changes no result.
    pub fn fit_until<'a>(
        &self,
        samples: impl Into<SamplesView<'a>>,
        rng: &mut impl Rng,
        keep_going: &dyn Fn() -> bool,
    ) -> Result<KMeans, KMeansError> {
        let samples = samples.into();
        let mut centroids = self.seed_centroids(samples, rng)?;
        let k = self.0.n_clusters;
        let n = samples.n_samples();
        let d = samples.n_dims();
        let mean_var = samples.column_variances().iter().sum::<f64>() / d as f64;
        let threshold = self.0.tol * mean_var;
        let mut labels = vec![0usize; n];
        let mut dist = vec![0.0; n];
        let mut sums = vec![0.0; k * d];
        let mut counts = vec![0usize; k];
        let mut n_iter = 0;
        for _ in 0..self.0.max_iter {
            if !keep_going() {
                return Err(KMeansError::Stopped);
            }
            n_iter += 1;
            assign(samples, &centroids, k, &mut labels, &mut dist);
            sums.iter_mut().for_each(|s| *s = 0.0);
            counts.iter_mut().for_each(|c| *c = 0);
            for (i, x) in samples.rows().enumerate() {
                let l = labels[i];
                counts[l] += 1;
                for (s, v) in sums[l * d..(l + 1) * d].iter_mut().zip(x) {
                    *s += v;
                }
            }
            let mut shift = 0.0;
            for c in 0..k {
                let new: Vec<f64> = if counts[c] == 0 {
                    let far = (0..n).max_by(|&a, &b| dist[a].total_cmp(&dist[b])).unwrap_or(0);
                    dist[far] = 0.0;
                    samples.row(far).to_vec()
                } else {
                    sums[c * d..(c + 1) * d].iter().map(|s| s / counts[c] as f64).collect()
                };
                shift += squared_distance(&new, &centroids[c * d..(c + 1) * d]);
                centroids[c * d..(c + 1) * d].copy_from_slice(&new);
            }
            if shift <= threshold {
                break;
            }
        }
        let inertia = assign(samples, &centroids, k, &mut labels, &mut dist);
        Ok(KMeans { centroids, n_dims: d, labels, inertia, n_iter })
    }
}

/// The nearest of `centroids` (row-major, `samples.n_dims()` values each) for every sample.
pub fn nearest<'a>(samples: impl Into<SamplesView<'a>>, centroids: &[f64]) -> Vec<usize> {
    let samples = samples.into();
    let k = centroids.len() / samples.n_dims().max(1);
    let mut labels = vec![0; samples.n_samples()];
    let mut dist = vec![0.0; samples.n_samples()];
    assign(samples, centroids, k, &mut labels, &mut dist);
    labels
}

/// `out[i] = min(|x_i - centre|^2, bound[i])` for every sample; returns the sum (the potential
/// of a k-means++ candidate). `D` as in [`by_dims`].
fn capped_distances<const D: usize>(samples: SamplesView<'_>, centre: &[f64], bound: &[f64], out: &mut [f64]) -> f64 {
    let d = if D == 0 { samples.n_dims() } else { D };
    let centre = &centre[..d];
    let mut potential = 0.0;
    for ((x, b), o) in samples.as_slice().chunks_exact(d).zip(bound).zip(out.iter_mut()) {
        let dist = squared_distance(x, centre).min(*b);
        *o = dist;
        potential += dist;
    }
    potential
}

/// Assigns every sample to its nearest centroid; returns the inertia.
fn assign(samples: SamplesView<'_>, centroids: &[f64], k: usize, labels: &mut [usize], dist: &mut [f64]) -> f64 {
    by_dims!(samples.n_dims(), assign_dims(samples, centroids, k, labels, dist))
}

fn assign_dims<const D: usize>(
    samples: SamplesView<'_>,
    centroids: &[f64],
    k: usize,
    labels: &mut [usize],
    dist: &mut [f64],
) -> f64 {
    let d = if D == 0 { samples.n_dims() } else { D };
    let centroids = &centroids[..k * d];
    let mut inertia = 0.0;
    for ((x, label), best_dist) in samples.as_slice().chunks_exact(d).zip(labels.iter_mut()).zip(dist.iter_mut()) {
        let mut best = f64::INFINITY;
        let mut best_c = 0;
        for (c, centre) in centroids.chunks_exact(d).enumerate() {
            let dd = squared_distance(x, centre);
            if dd < best {
                best = dd;
                best_c = c;
            }
        }
        *label = best_c;
        *best_dist = best;
        inertia += best;
    }
    inertia
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::samples::Samples;
    use proptest::prelude::{prop_assert, prop_assert_eq, proptest};
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;

    fn blobs(seed: u64) -> Samples {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let centres = [[0.0, 0.0], [10.0, 10.0], [-10.0, 10.0]];
        let mut rows = Vec::new();
        for c in &centres {
            for _ in 0..50 {
                rows.push([c[0] + rng.gen::<f64>() - 0.5, c[1] + rng.gen::<f64>() - 0.5]);
            }
        }
        Samples::from_rows(&rows).unwrap()
    }

    #[test]
    fn keep_going_is_asked_before_every_lloyd_iteration_and_stops_the_fit() {
        // A hook that always says yes is asked once per iteration and changes nothing; one
        // that says no on its second call ends the fit there, with Stopped.
        let s = blobs(4);
        let p = KMeansParams::new(3).check().unwrap();
        let asked = std::cell::Cell::new(0usize);
        let counting = || {
            asked.set(asked.get() + 1);
            true
        };
        let a = p.fit_until(&s, &mut ChaCha8Rng::seed_from_u64(2), &counting).unwrap();
        assert_eq!(a, p.fit(&s, &mut ChaCha8Rng::seed_from_u64(2)).unwrap());
        assert_eq!(asked.get(), a.n_iter);
        let calls = std::cell::Cell::new(0usize);
        let stop_second = || {
            calls.set(calls.get() + 1);
            calls.get() < 2
        };
        assert_eq!(p.fit_until(&s, &mut ChaCha8Rng::seed_from_u64(2), &stop_second), Err(KMeansError::Stopped));
        assert_eq!(calls.get(), 2, "nothing runs after the hook says no");
    }

    #[test]
    fn invalid_n_clusters() {
        // k = 0 must be refused before any work.
        assert_eq!(KMeansParams::new(0).check(), Err(KMeansError::ZeroClusters));
    }

    #[test]
    fn invalid_max_iter() {
        // max_iter = 0 would never assign labels: refused.
        let mut p = KMeansParams::new(2);
        p.max_iter = 0;
        assert_eq!(p.check(), Err(KMeansError::ZeroMaxIter));
    }

    #[test]
    fn invalid_tol() {
        // A negative or NaN tolerance is refused.
        let mut p = KMeansParams::new(2);
        p.tol = -1.0;
        assert!(matches!(p.check(), Err(KMeansError::InvalidTolerance(_))));
        p.tol = f64::NAN;
        assert!(matches!(p.check(), Err(KMeansError::InvalidTolerance(_))));
    }

    #[test]
    fn more_clusters_than_samples_is_an_error() {
        // Asking for 5 clusters of 3 samples must be an error, not a panic.
        let s = Samples::from_rows(&[[0.0], [1.0], [2.0]]).unwrap();
        let mut rng = ChaCha8Rng::seed_from_u64(0);
        let err = KMeansParams::new(5).check().unwrap().fit(&s, &mut rng).unwrap_err();
        assert!(matches!(err, KMeansError::TooManyClusters { .. }));
    }

    #[test]
    fn finds_three_separated_blobs() {
        // Three well-separated blobs: each must get its own cluster of 50 samples.
        let s = blobs(1);
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        let fit = KMeansParams::new(3).check().unwrap().fit(&s, &mut rng).unwrap();
        let mut counts = [0; 3];
        for &l in &fit.labels {
            counts[l] += 1;
        }
        counts.sort_unstable();
        assert_eq!(counts, [50, 50, 50]);
        assert!(fit.inertia < 150.0 * 0.5);
    }

    proptest! {
        #[test]
        fn deterministic_for_a_seed(seed in 0u64..1000) {
            // Two runs from the same seed must give bit-identical centroids.
            let s = blobs(seed);
            let p = KMeansParams::new(3).check().unwrap();
            let a = p.fit(&s, &mut ChaCha8Rng::seed_from_u64(seed)).unwrap();
            let b = p.fit(&s, &mut ChaCha8Rng::seed_from_u64(seed)).unwrap();
            prop_assert_eq!(a, b);
        }

        #[test]
        fn every_label_is_the_nearest_centroid(seed in 0u64..1000, k in 1usize..6) {
            // After Lloyd converges, each sample's label is its nearest centroid.
            let s = blobs(seed);
            let fit = KMeansParams::new(k).check().unwrap().fit(&s, &mut ChaCha8Rng::seed_from_u64(seed)).unwrap();
            for (i, x) in s.rows().enumerate() {
                let own = squared_distance(x, fit.centroid(fit.labels[i]));
                for c in 0..k {
                    prop_assert!(own <= squared_distance(x, fit.centroid(c)) + 1e-12);
                }
            }
        }
    }
}
