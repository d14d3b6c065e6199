//! The task-parameterised GMM (TP-GMM) as pbdlib fits it (Calinon 2016, "A tutorial on
//! task-parameterized movement learning and retrieval", sections 3 and 4): the second kind of
//! task model ([`crate::task::ModelKind::TpGmm`]) beside the thesis's one GMM per object frame.
//! `task` stores, learns and reproduces it; this file holds its EM and its retrieval.
//!
//! * **Model**: ONE mixture of K components; component k has a prior `pi_k` and a Gaussian
//!   `N(mu_k^(j), S_k^(j))` on `(s, c_j)` in every frame j. It is stored as one
//!   [`GaussianMixture`] per frame, all with the same weights, so the task model's frames,
//!   figures and JSON keep their shape.
//! * **E-step**: `h_nk = pi_k prod_j N(X_n^(j) | mu_k^(j), S_k^(j)) / sum_i (...)`, in logs
//!   (log-sum-exp), `X_n^(j)` the n-th sample seen from frame j (the same demonstration point).
//! * **M-step**: `pi_k = sum_n h_nk / N`; in every frame the `h`-weighted mean and covariance
//!   of that frame's samples, plus `reg_covar` (`GaussianMixture::from_responsibilities`).
//! * **Stop**: when the mean log-likelihood per sample, `mean_n ln sum_k pi_k prod_j N(..)`,
//!   changes by less than `tol`, or after `max_iter` iterations: the same rule and settings as
//!   the thesis model's per-frame EM (`LearnParams::gmm`: tol 1e-9, at most 1000).
//! * **Start**: the partitions `task` gives (time slices, as pbdlib's
//!   `init_tensorGMM_timeBased`, and optional k-means++ partitions of the stacked local data),
//!   one hard-assignment M-step per frame from the same labels; the best likelihood is kept.
//! * **Retrieval** for new object poses `(A_j, b_j)`: component k's Gaussian of frame j in the
//!   world is `N(A_j mu + b_j, A_j S A_j^T)` with `A_j = diag(1, R_j)` and `b_j = (0, o_j)` (time
//!   is not moved), and the component's global Gaussian is the product over frames
//!   (`global_mixture`); GMR on `s` of that global mixture gives the target `task` reproduces.

use crate::frame::FramePose;
use crate::gmm::{log_sum_exp, FitInfo, GaussianMixture, GmmError, GmmParams};
use crate::linalg::GaussianProduct;
use crate::samples::Samples;

/// Free parameters of a TP-GMM of `k` components over `n_frames` frames of `n_dims` columns:
/// `(K - 1) + J K (D + D (D + 1) / 2)` (one set of priors shared by the frames).
pub fn n_parameters(k: usize, n_frames: usize, n_dims: usize) -> usize {
    (k - 1) + n_frames * k * (n_dims + n_dims * (n_dims + 1) / 2)
}

/// Responsibilities `h` (row-major `N x K`) of the joint mixture `mixtures` (one per frame,
/// same weights) for the frames' samples, and the mean log-likelihood per sample.
pub(crate) fn responsibilities(mixtures: &[GaussianMixture], frames: &[Samples]) -> (Vec<f64>, f64) {
    let k = mixtures[0].n_components();
    let n = frames[0].n_samples();
    let log_pi: Vec<f64> = mixtures[0].weights().iter().map(|w| w.ln()).collect();
    let mut h = vec![0.0; n * k];
    let mut densities = vec![0.0; k];
    let mut total = 0.0;
    for (i, row) in h.chunks_exact_mut(k).enumerate() {
        row.copy_from_slice(&log_pi);
        for (m, samples) in mixtures.iter().zip(frames) {
            m.component_log_densities(samples.row(i), &mut densities);
            row.iter_mut().zip(&densities).for_each(|(r, l)| *r += l);
        }
        let lse = log_sum_exp(row);
        total += lse;
        row.iter_mut().for_each(|r| *r = (*r - lse).exp());
    }
    (h, total / n as f64)
}

/// One joint M-step: every frame's mixture from the same responsibilities.
pub(crate) fn m_step(
    frames: &[Samples],
    h: &[f64],
    k: usize,
    reg_covar: f64,
) -> Result<Vec<GaussianMixture>, GmmError> {
    frames.iter().map(|f| GaussianMixture::from_responsibilities(f.view(), h, k, reg_covar)).collect()
}

/// Fits the joint mixture of `k` components to `frames` (frame j's `(s, c_j)` samples, row n
/// of every frame the same demonstration point) by EM from each partition of `starts`,
/// keeping the highest mean log-likelihood. Settings (tol, max_iter, reg_covar) from `params`.
pub(crate) fn fit(
    frames: &[Samples],
    starts: &[Vec<usize>],
    k: usize,
    params: &GmmParams,
    keep_going: &dyn Fn() -> bool,
) -> Result<Vec<GaussianMixture>, GmmError> {
    let n = frames.first().map_or(0, Samples::n_samples);
    if let Some(f) = frames.iter().find(|f| f.n_samples() != n || f.n_dims() != frames[0].n_dims()) {
        return Err(GmmError::InconsistentShapes {
            what: format!("a frame has {} samples of {} columns where {n} were expected", f.n_samples(), f.n_dims()),
        });
    }
    if k > n {
        return Err(GmmError::TooManyComponents { n_components: k, n_samples: n });
    }
    let mut best: Option<(Vec<GaussianMixture>, f64)> = None;
    let mut first_err = None;
    for labels in starts {
        let fitted = frames
            .iter()
            .map(|f| GaussianMixture::from_labels(f, labels, k, params.reg_covar))
            .collect::<Result<Vec<_>, _>>()
            .and_then(|init| run_em(init, frames, k, params, keep_going));
        match fitted {
            Ok((m, ll)) => {
                if best.as_ref().is_none_or(|(_, b)| ll > *b) {
                    best = Some((m, ll));
                }
            }
            Err(GmmError::Stopped) => return Err(GmmError::Stopped),
            Err(e) => {
                first_err.get_or_insert(e);
            }
        }
    }
    best.map(|(m, _)| m).ok_or_else(|| first_err.unwrap_or(GmmError::ZeroInit))
}

/// EM from `model` until the mean log-likelihood changes by less than `tol` or `max_iter`.
fn run_em(
    mut model: Vec<GaussianMixture>,
    frames: &[Samples],
    k: usize,
    params: &GmmParams,
    keep_going: &dyn Fn() -> bool,
) -> Result<(Vec<GaussianMixture>, f64), GmmError> {
    let (mut previous, mut converged, mut n_iter) = (f64::NEG_INFINITY, false, 0);
    for _ in 0..params.max_iter {
        if !keep_going() {
            return Err(GmmError::Stopped);
        }
        n_iter += 1;
        let (h, ll) = responsibilities(&model, frames);
        if !ll.is_finite() {
            return Err(GmmError::NotFinite);
        }
        model = m_step(frames, &h, k, params.reg_covar)?;
        if (ll - previous).abs() < params.tol {
            converged = true;
            break;
        }
        previous = ll;
    }
    let (_, log_likelihood) = responsibilities(&model, frames);
    let info = FitInfo { log_likelihood, n_iter, converged, n_samples: frames[0].n_samples() };
    Ok((model.into_iter().map(|m| m.with_fit(info)).collect(), log_likelihood))
}

/// The global mixture on `(s, x)` for the frames' poses: component k is the product over
/// frames j of `N(A_j mu_k^(j) + b_j, A_j S_k^(j) A_j^T)`, `A_j = diag(1, R_j)`, `b_j = (0, o_j)`,
/// with the shared prior `pi_k`. `mixtures[j]` is frame j's mixture on `(s, c_j)`.
pub(crate) fn global_mixture(mixtures: &[&GaussianMixture], poses: &[FramePose]) -> Result<GaussianMixture, GmmError> {
    let first = mixtures.first().ok_or(GmmError::ZeroComponents)?;
    let (k, dd) = (first.n_components(), first.n_dims());
    let mut means = vec![0.0; k * dd];
    let mut covs = vec![0.0; k * dd * dd];
    let (mut mean, mut cov) = ([0.0; 4], [0.0; 16]);
    for c in 0..k {
        let mut product = GaussianProduct::new(dd);
        for (m, pose) in mixtures.iter().zip(poses) {
            to_world(pose, m.mean(c), m.covariance_slice(c), &mut mean, &mut cov);
            if !product.add(&mean[..dd], &cov[..dd * dd]) {
                return Err(GmmError::NotPositiveDefinite { component: c });
            }
        }
        if !product.finish(&mut means[c * dd..(c + 1) * dd], &mut covs[c * dd * dd..(c + 1) * dd * dd]) {
            return Err(GmmError::NotPositiveDefinite { component: c });
        }
    }
    GaussianMixture::from_flat(dd, first.weights().to_vec(), means, covs)
}

/// A frame's Gaussian on `(s, c)` in the world's `(s, x)`: `A m + b`, `A S A^T` with
/// `A = diag(1, R)` and `b = (0, o)` for the pose's rotation `R` and offset `o`.
fn to_world(pose: &FramePose, mean: &[f64], covariance: &[f64], world_mean: &mut [f64], world_cov: &mut [f64]) {
    let d = pose.dims();
    let dd = d + 1;
    let mut a = [0.0; 16];
    a[0] = 1.0;
    for (i, row) in pose.rotation().chunks_exact(d).enumerate() {
        a[(i + 1) * dd + 1..(i + 1) * dd + 1 + d].copy_from_slice(row);
    }
    world_mean[0] = mean[0];
    for i in 1..dd {
        world_mean[i] = (0..dd).map(|p| a[i * dd + p] * mean[p]).sum::<f64>() + pose.offset()[i - 1];
    }
    let mut as_ = [0.0; 16];
    for i in 0..dd {
        for j in 0..dd {
            as_[i * dd + j] = (0..dd).map(|p| a[i * dd + p] * covariance[p * dd + j]).sum();
        }
    }
    for i in 0..dd {
        for j in 0..dd {
            world_cov[i * dd + j] = (0..dd).map(|p| as_[i * dd + p] * a[j * dd + p]).sum();
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn samples(rows: &[[f64; 2]]) -> Samples {
        Samples::from_rows(rows).unwrap()
    }

    /// The product of two Gaussians by hand: in 1-D, N(0, 1) N(2, 1) ~ N(1, 1/2); N(0, 1) N(3, 2)
    /// ~ N(1, 2/3) (precision 1 + 1/2 = 3/2, mean (0 + 3/2) / (3/2) = 1).
    #[test]
    fn gaussian_product_by_hand() {
        let (mut m, mut s) = ([0.0; 1], [0.0; 1]);
        let mut p = GaussianProduct::new(1);
        assert!(p.add(&[0.0], &[1.0]) && p.add(&[2.0], &[1.0]) && p.finish(&mut m, &mut s));
        assert!((m[0] - 1.0).abs() < 1e-15 && (s[0] - 0.5).abs() < 1e-15, "{m:?} {s:?}");
        let mut p = GaussianProduct::new(1);
        assert!(p.add(&[0.0], &[1.0]) && p.add(&[3.0], &[2.0]) && p.finish(&mut m, &mut s));
        assert!((m[0] - 1.0).abs() < 1e-15 && (s[0] - 2.0 / 3.0).abs() < 1e-15, "{m:?} {s:?}");
        // 2-D with diagonal covariances: each axis is its own 1-D product. x: N(0, 1) N(4, 3)
        // -> precision 4/3, mean (4/3) / (4/3) = 1, variance 3/4; y: N(2, 2) N(-1, 1) -> precision
        // 3/2, mean (1 - 1) / (3/2) = 0, variance 2/3.
        let (mut m2, mut s2) = ([0.0; 2], [0.0; 4]);
        let mut p = GaussianProduct::new(2);
        assert!(p.add(&[0.0, 2.0], &[1.0, 0.0, 0.0, 2.0]) && p.add(&[4.0, -1.0], &[3.0, 0.0, 0.0, 1.0]));
        assert!(p.finish(&mut m2, &mut s2));
        for (got, want) in m2.iter().chain(&s2).zip([1.0, 0.0, 0.75, 0.0, 0.0, 2.0 / 3.0]) {
            assert!((got - want).abs() < 1e-14, "{m2:?} {s2:?}");
        }
        // A singular factor is refused, not multiplied in.
        assert!(!GaussianProduct::new(1).add(&[0.0], &[0.0]));
    }

    /// One component, two frames: EM converges at once to each frame's sample mean and
    /// (biased) covariance plus reg_covar, and the prior is 1. Frame 0 sees (s, c) =
    /// (0, 1), (1, 3): mean (0.5, 2), covariance [[0.25, 0.5], [0.5, 1]]; frame 1 sees (0, -1),
    /// (1, -1): mean (0.5, -1), covariance [[0.25, 0], [0, 0]] (+ reg).
    #[test]
    fn one_component_closed_form() {
        let reg = 1e-3;
        let frames = [samples(&[[0.0, 1.0], [1.0, 3.0]]), samples(&[[0.0, -1.0], [1.0, -1.0]])];
        let params = GmmParams::new(1).max_iter(100).tol(1e-12).reg_covar(reg);
        let m = fit(&frames, &[vec![0, 0]], 1, &params, &|| true).unwrap();
        assert_eq!(m[0].weights(), &[1.0]);
        assert_eq!(m[1].weights(), &[1.0]);
        let expect = [([0.5, 2.0], [0.25 + reg, 0.5, 0.5, 1.0 + reg]), ([0.5, -1.0], [0.25 + reg, 0.0, 0.0, reg])];
        for (mix, (mean, cov)) in m.iter().zip(expect) {
            for (g, w) in mix.mean(0).iter().zip(mean) {
                assert!((g - w).abs() < 1e-12, "{:?}", mix.mean(0));
            }
            for (g, w) in mix.covariance_slice(0).iter().zip(cov) {
                assert!((g - w).abs() < 1e-12, "{:?}", mix.covariance_slice(0));
            }
        }
        assert!(m[0].fit_info().unwrap().converged);
    }

    /// One E-step on two components by hand. Two frames of 1 column each (so each frame's
    /// component is a 1-D Gaussian); components with equal priors and unit variances, means
    /// 0 and 1 in frame 0 and 0 and 2 in frame 1. For the sample seen as 1 in frame 0 and 2 in
    /// frame 1: ln p(k=0) = ln 1/2 - (1 + 4) / 2 + const, ln p(k=1) = ln 1/2 - 0 + const, so
    /// h_0 = e^-2.5 / (1 + e^-2.5). For the sample (0, 0): h_0 = 1 / (1 + e^-2.5).
    #[test]
    fn responsibilities_by_hand() {
        let frame0 = GaussianMixture::from_flat(1, vec![0.5, 0.5], vec![0.0, 1.0], vec![1.0, 1.0]).unwrap();
        let frame1 = GaussianMixture::from_flat(1, vec![0.5, 0.5], vec![0.0, 2.0], vec![1.0, 1.0]).unwrap();
        let data = [Samples::new(1, vec![1.0, 0.0]).unwrap(), Samples::new(1, vec![2.0, 0.0]).unwrap()];
        let (h, ll) = responsibilities(&[frame0, frame1], &data);
        let e = (-2.5f64).exp();
        let want = [e / (1.0 + e), 1.0 / (1.0 + e), 1.0 / (1.0 + e), e / (1.0 + e)];
        for (g, w) in h.iter().zip(want) {
            assert!((g - w).abs() < 1e-14, "{h:?}");
        }
        // ln p(x) of each sample: ln(1/2 (e^-2.5 + 1)) - 2 * ln(2 pi) / 2 (two 1-D densities).
        let per = (0.5 * (1.0 + e)).ln() - (2.0 * std::f64::consts::PI).ln();
        assert!((ll - per).abs() < 1e-12, "{ll} {per}");
        // The M-step from those responsibilities: frame 0's component 0 has weight
        // (e/(1+e) + 1/(1+e)) / 2 = 1/2 and mean (1 * e/(1+e) + 0) / (1/2 * 2) = e/(1+e).
        let next = m_step(&data, &h, 2, 0.0).unwrap();
        assert!((next[0].weights()[0] - 0.5).abs() < 1e-12);
        assert!((next[0].mean(0)[0] - e / (1.0 + e)).abs() < 1e-12, "{:?}", next[0].mean(0));
        assert!((next[1].mean(0)[0] - 2.0 * e / (1.0 + e)).abs() < 1e-12, "{:?}", next[1].mean(0));
    }

    /// Retrieval by hand. Turning a 2-D frame by 90 degrees at (10, 20) maps the local
    /// (s, c) mean (0.5, 1, 0) to (0.5, 10, 21) and swaps the c variances 4 and 1, time kept.
    /// The product over two translation-only 2-D frames, frame 0's local mean (0.5, 1, 0) at
    /// object (0, 0) and frame 1's (0.5, -1, 0) at object (5, 0), unit covariances: world
    /// means (0.5, 1, 0) and (0.5, 4, 0), so the global component is ((0.5, 2.5, 0), I / 2).
    #[test]
    fn global_mixture_by_hand() {
        let (mut m, mut s) = ([0.0; 4], [0.0; 16]);
        let local_cov = [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 4.0];
        let turned = FramePose::planar(&[10.0, 20.0], std::f64::consts::FRAC_PI_2);
        to_world(&turned, &[0.5, 1.0, 0.0], &local_cov, &mut m, &mut s);
        for (g, w) in m[..3].iter().zip([0.5, 10.0, 21.0]) {
            assert!((g - w).abs() < 1e-12, "{m:?}");
        }
        for (g, w) in s[..9].iter().zip([1.0, 0.0, 0.0, 0.0, 4.0, 0.0, 0.0, 0.0, 1.0]) {
            assert!((g - w).abs() < 1e-12, "{s:?}");
        }
        let a = GaussianMixture::from_flat(3, vec![1.0], vec![0.5, 1.0, 0.0], identity3()).unwrap();
        let b = GaussianMixture::from_flat(3, vec![1.0], vec![0.5, -1.0, 0.0], identity3()).unwrap();
        let poses = [FramePose::planar(&[0.0, 0.0], 0.0), FramePose::planar(&[5.0, 0.0], 0.0)];
        let g = global_mixture(&[&a, &b], &poses).unwrap();
        for (got, want) in g.mean(0).iter().zip([0.5, 2.5, 0.0]) {
            assert!((got - want).abs() < 1e-12, "{:?}", g.mean(0));
        }
        for (i, got) in g.covariance_slice(0).iter().enumerate() {
            let want = if i % 4 == 0 { 0.5 } else { 0.0 };
            assert!((got - want).abs() < 1e-12, "{:?}", g.covariance_slice(0));
        }
    }

    fn identity3() -> Vec<f64> {
        vec![1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0]
    }

    #[test]
    fn parameter_count() {
        // K = 3, 2 frames of (s, x, y): 2 + 2 * 3 * (3 + 6) = 56.
        assert_eq!(n_parameters(3, 2, 3), 56);
        assert_eq!(n_parameters(1, 1, 1), 2);
    }
}
