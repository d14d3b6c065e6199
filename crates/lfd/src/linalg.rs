//! Small dense linear algebra on flat row-major buffers: Cholesky, triangular inverse and solves.
//! `gmm` and `gmr` call these in their hot loops, where nalgebra's dynamic matrices
//! would allocate; sizes here are a handful of dimensions. Also [`exp_nonpositive`], the
//! exponential of the E-step's log-sum-exp, written so that a loop of it vectorises.

/// Cholesky factor `L` (lower, row-major `d x d`) of the symmetric matrix `a`, so `a = L L^T`.
/// Returns `false` (and leaves `l` partly written) when `a` is not positive definite.
pub(crate) fn cholesky(a: &[f64], d: usize, l: &mut [f64]) -> bool {
    l[..d * d].iter_mut().for_each(|v| *v = 0.0);
    for i in 0..d {
        for j in 0..=i {
            let mut sum = a[i * d + j];
            for p in 0..j {
                sum -= l[i * d + p] * l[j * d + p];
            }
            if i == j {
                if sum.is_nan() || sum <= 0.0 || !sum.is_finite() {
                    return false;
                }
                l[i * d + i] = sum.sqrt();
            } else {
                l[i * d + j] = sum / l[j * d + j];
            }
        }
    }
    true
}

/// `e^T S^-1 e` for a symmetric `S` (row-major `d x d`), through its Cholesky factor (written
/// to `l`, `d * d`) and the forward solve `L y = e` (`y`, `d`); infinite when `S` is not
/// positive definite.
pub(crate) fn squared_mahalanobis(cov: &[f64], e: &[f64], d: usize, l: &mut [f64], y: &mut [f64]) -> f64 {
    if !cholesky(cov, d, l) {
        return f64::INFINITY;
    }
    for i in 0..d {
        let mut v = e[i];
        for j in 0..i {
            v -= l[i * d + j] * y[j];
        }
        y[i] = v / l[i * d + i];
    }
    y[..d].iter().map(|v| v * v).sum()
}

/// Inverse of the lower-triangular `l` (row-major `d x d`), itself lower-triangular.
pub(crate) fn invert_lower(l: &[f64], d: usize, inv: &mut [f64]) {
    inv[..d * d].iter_mut().for_each(|v| *v = 0.0);
    for j in 0..d {
        inv[j * d + j] = 1.0 / l[j * d + j];
        for i in j + 1..d {
            let mut sum = 0.0;
            for p in j..i {
                sum -= l[i * d + p] * inv[p * d + j];
            }
            inv[i * d + j] = sum / l[i * d + i];
        }
    }
}

/// `ln det(a)` from its Cholesky factor: `2 sum ln L_ii`.
pub(crate) fn log_det_from_cholesky(l: &[f64], d: usize) -> f64 {
    2.0 * (0..d).map(|i| l[i * d + i].ln()).sum::<f64>()
}

/// `a^-1` (row-major `d x d`) from the inverse Cholesky factor `m = L^-1`: `a^-1 = m^T m`.
pub(crate) fn inverse_from_inv_cholesky(m: &[f64], d: usize, out: &mut [f64]) {
    for i in 0..d {
        for j in 0..d {
            let mut sum = 0.0;
            for p in i.max(j)..d {
                sum += m[p * d + i] * m[p * d + j];
            }
            out[i * d + j] = sum;
        }
    }
}

/// A product of Gaussians in information form, `prod_n N(m_n, S_n)` proportional to
/// `N(m, S)` with `S = (sum S_n^-1)^-1` and `m = S sum S_n^-1 m_n`, for up to 4 dimensions:
/// the fusion of the task model's frames (`task`) and the per-component product of a
/// task-parameterised GMM (`tpgmm`) both accumulate through it.
#[derive(Debug, Clone, Copy)]
pub(crate) struct GaussianProduct {
    d: usize,
    precision: [f64; 16],
    weighted: [f64; 4],
}

impl GaussianProduct {
    /// The empty product in `d <= 4` dimensions (no factor yet).
    pub(crate) fn new(d: usize) -> Self {
        debug_assert!(d <= 4);
        Self { d, precision: [0.0; 16], weighted: [0.0; 4] }
    }

    /// Multiplies in `N(mean, covariance)`; `false` (nothing added) when the covariance is not
    /// positive definite.
    pub(crate) fn add(&mut self, mean: &[f64], covariance: &[f64]) -> bool {
        let d = self.d;
        let (mut l, mut inv_l, mut inv) = ([0.0; 16], [0.0; 16], [0.0; 16]);
        if !cholesky(&covariance[..d * d], d, &mut l) {
            return false;
        }
        invert_lower(&l, d, &mut inv_l);
        inverse_from_inv_cholesky(&inv_l, d, &mut inv);
        for i in 0..d {
            for j in 0..d {
                self.precision[i * d + j] += inv[i * d + j];
                self.weighted[i] += inv[i * d + j] * mean[j];
            }
        }
        true
    }

    /// The product's mean and covariance into `mean` (`d`) and `covariance` (`d x d`);
    /// `false` when the summed precision is not positive definite (no factor, or singular).
    pub(crate) fn finish(&self, mean: &mut [f64], covariance: &mut [f64]) -> bool {
        let d = self.d;
        let (mut l, mut inv_l) = ([0.0; 16], [0.0; 16]);
        if !cholesky(&self.precision[..d * d], d, &mut l) {
            return false;
        }
        invert_lower(&l, d, &mut inv_l);
        inverse_from_inv_cholesky(&inv_l, d, &mut covariance[..d * d]);
        for i in 0..d {
            mean[i] = (0..d).map(|j| covariance[i * d + j] * self.weighted[j]).sum();
        }
        true
    }
}

/// Inverse of a symmetric positive-definite `a`; `None` when it is not positive definite.
#[allow(dead_code)]
pub(crate) fn spd_inverse(a: &[f64], d: usize) -> Option<Vec<f64>> {
    let mut l = vec![0.0; d * d];
    if !cholesky(a, d, &mut l) {
        return None;
    }
    let mut m = vec![0.0; d * d];
    invert_lower(&l, d, &mut m);
    let mut out = vec![0.0; d * d];
    inverse_from_inv_cholesky(&m, d, &mut out);
    Some(out)
}

/// Below this, [`exp_nonpositive`] returns 0 (`e^-708` is 3.3e-308, next to the smallest
/// normal number; a term this small cannot change a sum that contains 1).
pub(crate) const EXP_MIN_ARG: f64 = -708.0;

/// `e^x` for `x <= 0` (the argument of log-sum-exp, `ln p_k - max ln p`), within 2 ulp of
/// `f64::exp` on `[-708, 0]` (the test below measures 1 ulp at most on a dense grid), and exactly 0
/// below -708 or for NaN. Branch-free and without calls, so the compiler vectorises a loop of it
/// on baseline x86-64 (SSE2, two lanes) where glibc's `exp` is one call per value.
///
/// Cody-Waite reduction `x = k ln 2 + r`, `|r| <= ln 2 / 2`, with `ln 2` split in a high part
/// whose last 32 bits are zero (so `k * LN2_HI` is exact) and a low part; `e^r` by its Taylor
/// polynomial of degree 13 (truncation below 0.06 ulp); `2^k` built in the
/// exponent bits. `k` is rounded with the `1.5 * 2^52` shift, which needs no rounding instruction.
#[inline(always)]
pub(crate) fn exp_nonpositive(x: f64) -> f64 {
    const LOG2E: f64 = std::f64::consts::LOG2_E;
    // fdlibm's split of ln 2: 6.93147180369123816490e-01 and 1.90821492927058770002e-10.
    const LN2_HI: f64 = f64::from_bits(0x3fe6_2e42_fee0_0000);
    const LN2_LO: f64 = f64::from_bits(0x3dea_39ef_3579_3c76);
    const SHIFT: f64 = 6_755_399_441_055_744.0; // 1.5 * 2^52
    let xc = if x > EXP_MIN_ARG { x } else { EXP_MIN_ARG };
    let t = xc * LOG2E + SHIFT;
    let k = t - SHIFT;
    let r = (xc - k * LN2_HI) - k * LN2_LO;
    // The small tail `sum_{n=4}^{13} r^(n-4) / n!` by Estrin's scheme (short dependency chains,
    // its rounding is far below an ulp of the result), then the leading terms by Horner's rule.
    let r2 = r * r;
    let r4 = r2 * r2;
    let q0 = 1.0 / 24.0 + r * (1.0 / 120.0);
    let q1 = 1.0 / 720.0 + r * (1.0 / 5_040.0);
    let q2 = 1.0 / 40_320.0 + r * (1.0 / 362_880.0);
    let q3 = 1.0 / 3_628_800.0 + r * (1.0 / 39_916_800.0);
    let q4 = 1.0 / 479_001_600.0 + r * (1.0 / 6_227_020_800.0);
    let tail = (q0 + q1 * r2) + (q2 + q3 * r2) * r4 + q4 * (r4 * r4);
    let p = 1.0 + r * (1.0 + r * (0.5 + r * (1.0 / 6.0 + r * tail)));
    // The low bits of `t` hold `k` (two's complement in the mantissa); shifted into the
    // exponent field with the bias they make `2^k` (k is in [-1022, 0] here).
    let scale = f64::from_bits(t.to_bits().wrapping_add(1023) << 52);
    if x > EXP_MIN_ARG {
        p * scale
    } else {
        0.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ulps(a: f64, b: f64) -> u64 {
        a.to_bits().abs_diff(b.to_bits())
    }

    #[test]
    fn exp_is_within_two_ulp_of_std_on_the_range_used() {
        // Every point of a dense grid over [-708, 0], and a finer one near 0 where most
        // responsibilities live, must be within 2 ulp of std's exp (1 ulp is what we measure);
        // below the range and for -inf the result is exactly 0.
        let mut worst = 0;
        let n = 2_000_000;
        for i in 0..=n {
            let x = EXP_MIN_ARG * (i as f64 / n as f64) + 1e-9;
            let x = x.min(0.0);
            worst = worst.max(ulps(exp_nonpositive(x), x.exp()));
        }
        for i in 0..=200_000 {
            let x = -(i as f64) * 1e-5;
            worst = worst.max(ulps(exp_nonpositive(x), x.exp()));
        }
        for x in [0.0, -0.0, -f64::MIN_POSITIVE, -1e-300, -0.5 * std::f64::consts::LN_2, -700.0, -707.999] {
            worst = worst.max(ulps(exp_nonpositive(x), x.exp()));
        }
        eprintln!("exp_nonpositive: worst error {worst} ulp");
        assert!(worst <= 2, "worst error {worst} ulp");
        assert_eq!(exp_nonpositive(-709.0), 0.0);
        assert_eq!(exp_nonpositive(f64::NEG_INFINITY), 0.0);
        assert_eq!(exp_nonpositive(f64::NAN), 0.0);
        assert_eq!(exp_nonpositive(0.0), 1.0);
    }

    #[test]
    fn cholesky_inverse_matches_nalgebra() {
        // Our flat Cholesky and inverse must agree with nalgebra's on an SPD matrix.
        let a = [4.0, 1.0, 0.5, 1.0, 3.0, 0.2, 0.5, 0.2, 2.0];
        let inv = spd_inverse(&a, 3).unwrap();
        let na = nalgebra::Matrix3::from_row_slice(&a);
        let ni = na.try_inverse().unwrap();
        for i in 0..3 {
            for j in 0..3 {
                assert!((inv[i * 3 + j] - ni[(i, j)]).abs() < 1e-12);
            }
        }
        let mut l = [0.0; 9];
        assert!(cholesky(&a, 3, &mut l));
        assert!((log_det_from_cholesky(&l, 3) - na.determinant().ln()).abs() < 1e-12);
    }

    #[test]
    fn cholesky_refuses_indefinite() {
        // A matrix with a negative eigenvalue has no Cholesky factor.
        let a = [1.0, 2.0, 2.0, 1.0];
        let mut l = [0.0; 4];
        assert!(!cholesky(&a, 2, &mut l));
    }
}
