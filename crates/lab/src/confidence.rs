//! Interval estimates over seeds, the one way a claim says how sure it is (issue 20).
//!
//! The field's standard for comparing learners over runs (Agarwal et al. 2021, "Deep RL at the
//! edge of the statistical precipice") is a percentile bootstrap over runs, stratified by arm, the
//! interquartile mean beside the median, and the probability of improvement. This module
//! implements them for what an experiment measures per seed, with one addition: a seed capped
//! by its budget is a *lower bound*, not a value. Each resample therefore computes its statistic
//! twice, once with capped seeds at their bound (`low`) and once with them larger than every
//! finite value (`high`, `+inf`); a statistic that grows with a group's values takes its low end
//! from the low version and its high end from the high one (the other way round for a group it
//! falls with, such as a ratio's denominator). The interval `[lo, hi]` then covers every value the
//! true statistic could take, and a high end that depends on a capped seed is `+inf`: open.
//!
//! The rules, documented once:
//! - `RESAMPLES` = 2,000 resamples, drawn from a ChaCha8 generator seeded by the caller (the
//!   claim's id), so the same results give the same interval, byte for byte.
//! - Percentile interval at level `1 - alpha`: the order statistics `floor(B alpha/2)` and
//!   `ceil(B (1 - alpha/2)) - 1` (0-based) of the sorted resampled statistics.
//! - Two groups measured on the same seeds are resampled together (paired: one draw of seed
//!   indices for both), otherwise each on its own (stratified).
//! - A seed whose value is NaN (not measured) is left out (in a pair, the pair is left out); a
//!   resample whose statistic is NaN (a 0/0 ratio) makes the interval `(-inf, +inf)`.
//! - A fraction of seeds has the exact Clopper-Pearson interval, not the bootstrap.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::Serialize;

/// Resamples per bootstrap interval.
pub const RESAMPLES: usize = 2000;

/// One seed's value of a metric: measured, or only a lower bound (the seed ran out of budget
/// before the event the metric counts, and `value` is what it had spent).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Obs {
    /// The value, or the lower bound when `capped`.
    pub value: f64,
    /// Whether `value` is only a lower bound.
    pub capped: bool,
}

impl Obs {
    /// A measured value.
    #[cfg(test)]
    pub fn measured(value: f64) -> Self {
        Self { value, capped: false }
    }

    /// A lower bound.
    #[cfg(test)]
    pub fn at_least(value: f64) -> Self {
        Self { value, capped: true }
    }

    fn low(self) -> f64 {
        self.value
    }

    fn high(self) -> f64 {
        if self.capped {
            f64::INFINITY
        } else {
            self.value
        }
    }
}

/// The statistic of one group's seeds.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Statistic {
    /// The median (the mean of the two middle values for an even count).
    Median,
    /// The interquartile mean: the mean of the middle half, as rliable computes it (scipy's
    /// `trim_mean(x, 0.25)`: `floor(n/4)` values cut from each end).
    Iqm,
}

impl Statistic {
    /// The statistic of `values`, sorted in place first. Non-decreasing in every value.
    pub fn of(self, values: &mut [f64]) -> f64 {
        if values.is_empty() {
            return f64::NAN;
        }
        values.sort_by(f64::total_cmp);
        let n = values.len();
        match self {
            Statistic::Median => {
                if n % 2 == 1 {
                    values[n / 2]
                } else {
                    middle_mean(values[n / 2 - 1], values[n / 2])
                }
            }
            Statistic::Iqm => {
                // scipy's trim_mean(x, 0.25), as rliable computes it: floor(n/4) values cut
                // from each end, the mean of the rest.
                let cut = n / 4;
                let middle = &values[cut..n - cut];
                if middle[middle.len() - 1] == f64::INFINITY {
                    f64::INFINITY
                } else {
                    middle.iter().sum::<f64>() / middle.len() as f64
                }
            }
        }
    }
}

/// The mean of two middle values, `+inf` when the larger is (never NaN from `inf - inf`).
fn middle_mean(a: f64, b: f64) -> f64 {
    if b == f64::INFINITY {
        f64::INFINITY
    } else {
        (a + b) / 2.0
    }
}

/// An interval; an infinite end is open (`hi = +inf`: no upper bound is known).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Interval {
    /// The low end.
    pub lo: f64,
    /// The high end.
    pub hi: f64,
    /// The low end had every capped seed been exactly its bound: what an open low end is at most.
    pub lo_known: f64,
    /// The high end had every capped seed been exactly its bound: what an open high end is at
    /// least (`[4,650, >= 30,000]`).
    pub hi_known: f64,
}

impl Interval {
    /// The whole line: nothing is known.
    pub const UNKNOWN: Interval =
        Interval { lo: f64::NEG_INFINITY, hi: f64::INFINITY, lo_known: f64::NEG_INFINITY, hi_known: f64::INFINITY };

    /// An interval with nothing capped in it.
    pub fn new(lo: f64, hi: f64) -> Self {
        Self { lo, hi, lo_known: lo, hi_known: hi }
    }

    /// The interval mapped through an increasing function (e.g. `exp`).
    pub fn map(self, f: impl Fn(f64) -> f64) -> Self {
        Self { lo: f(self.lo), hi: f(self.hi), lo_known: f(self.lo_known), hi_known: f(self.hi_known) }
    }

    /// The interval as JSON takes it: `[lo, hi]`, `None` for an open end.
    pub fn ends(&self) -> [Option<f64>; 2] {
        let end = |v: f64| v.is_finite().then_some(v);
        [end(self.lo), end(self.hi)]
    }
}

/// A statistic computed on the seeds themselves: `low` with capped seeds at their bound, `high`
/// with them above every finite value. Equal when nothing capped matters.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Estimate {
    /// The statistic with capped seeds at their bound (a lower bound on the true statistic
    /// where it grows with them).
    pub low: f64,
    /// The statistic with capped seeds above every finite value.
    pub high: f64,
}

impl Estimate {
    /// Whether the estimate is a number rather than a range.
    pub fn is_exact(&self) -> bool {
        self.low.to_bits() == self.high.to_bits() || self.low == self.high
    }
}

/// How group statistics combine into the one judged.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Combine {
    /// One group's statistic.
    One,
    /// The first group's statistic minus the second's.
    Difference,
    /// The first group's statistic over the second's.
    Ratio,
    /// How much wider the first gap is than the second: `(s0 - s1) - (s2 - s3)`.
    GapChange,
}

impl Combine {
    fn signs(self) -> &'static [f64] {
        match self {
            Combine::One => &[1.0],
            Combine::Difference | Combine::Ratio => &[1.0, -1.0],
            Combine::GapChange => &[1.0, -1.0, -1.0, 1.0],
        }
    }

    fn apply(self, s: &[f64]) -> f64 {
        match self {
            Combine::One => s[0],
            Combine::Difference => s[0] - s[1],
            Combine::Ratio => s[0] / s[1],
            Combine::GapChange => (s[0] - s[1]) - (s[2] - s[3]),
        }
    }
}

/// The seeds of `groups` with NaN values left out: each group on its own, or, when `paired`,
/// seeds dropped from every group together.
fn without_nan(groups: &[&[Obs]], paired: bool) -> Vec<Vec<Obs>> {
    if paired {
        let n = groups.iter().map(|g| g.len()).min().unwrap_or(0);
        let keep: Vec<usize> = (0..n).filter(|&i| groups.iter().all(|g| !g[i].value.is_nan())).collect();
        groups.iter().map(|g| keep.iter().map(|&i| g[i]).collect()).collect()
    } else {
        groups.iter().map(|g| g.iter().copied().filter(|o| !o.value.is_nan()).collect()).collect()
    }
}

/// The percentile-bootstrap interval of `combine` over the groups' `statistic`s, at level
/// `1 - alpha`, with the estimate on the seeds themselves. `paired` groups must have equal
/// lengths (their seeds in the same order). `None` when a group has no seed.
pub fn bootstrap(
    groups: &[&[Obs]],
    paired: bool,
    statistic: Statistic,
    combine: Combine,
    alpha: f64,
    seed: u64,
) -> Option<(Estimate, Interval)> {
    let signs = combine.signs();
    assert_eq!(groups.len(), signs.len(), "{combine:?} takes {} groups", signs.len());
    if paired {
        assert!(groups.windows(2).all(|w| w[0].len() == w[1].len()), "paired groups need equal lengths");
    }
    let groups = without_nan(groups, paired);
    if groups.iter().any(|g| g.is_empty()) {
        return None;
    }
    let weights: Vec<f64> = signs.to_vec();
    let combined = |lows: &[f64], highs: &[f64]| -> (f64, f64) {
        let pick = |low_end: bool| -> Vec<f64> {
            weights.iter().enumerate().map(|(g, &w)| if (w > 0.0) == low_end { lows[g] } else { highs[g] }).collect()
        };
        (combine.apply(&pick(true)), combine.apply(&pick(false)))
    };
    let stats_of = |indices: &[Vec<usize>]| -> (Vec<f64>, Vec<f64>) {
        let mut lows = Vec::with_capacity(groups.len());
        let mut highs = Vec::with_capacity(groups.len());
        let mut scratch = Vec::new();
        for (g, group) in groups.iter().enumerate() {
            scratch.clear();
            scratch.extend(indices[g].iter().map(|&i| group[i].low()));
            lows.push(statistic.of(&mut scratch));
            scratch.clear();
            scratch.extend(indices[g].iter().map(|&i| group[i].high()));
            highs.push(statistic.of(&mut scratch));
        }
        (lows, highs)
    };
    let identity: Vec<Vec<usize>> = groups.iter().map(|g| (0..g.len()).collect()).collect();
    let (lows, highs) = stats_of(&identity);
    let (low, high) = combined(&lows, &highs);
    let estimate = Estimate { low, high };

    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut low_stats = Vec::with_capacity(RESAMPLES);
    let mut high_stats = Vec::with_capacity(RESAMPLES);
    let mut drawn: Vec<Vec<usize>> = groups.iter().map(|g| vec![0; g.len()]).collect();
    for _ in 0..RESAMPLES {
        if paired {
            let n = groups[0].len();
            for i in 0..n {
                drawn[0][i] = rng.gen_range(0..n);
            }
            for g in 1..groups.len() {
                let (first, rest) = drawn.split_at_mut(1);
                rest[g - 1].copy_from_slice(&first[0]);
            }
        } else {
            for (g, group) in groups.iter().enumerate() {
                for slot in drawn[g].iter_mut() {
                    *slot = rng.gen_range(0..group.len());
                }
            }
        }
        let (lows, highs) = stats_of(&drawn);
        let (l, h) = combined(&lows, &highs);
        low_stats.push(l);
        high_stats.push(h);
    }
    Some((estimate, percentile_interval(&mut low_stats, &mut high_stats, alpha)))
}

/// The percentile interval of resampled statistics: the low end from the low versions, the high
/// end from the high versions; `(-inf, +inf)` when a resample gave NaN.
fn percentile_interval(low_stats: &mut [f64], high_stats: &mut [f64], alpha: f64) -> Interval {
    if low_stats.iter().chain(high_stats.iter()).any(|v| v.is_nan()) {
        return Interval::UNKNOWN;
    }
    let b = low_stats.len();
    low_stats.sort_by(f64::total_cmp);
    high_stats.sort_by(f64::total_cmp);
    let lo_index = ((b as f64 * alpha / 2.0).floor() as usize).min(b - 1);
    let hi_index = ((b as f64 * (1.0 - alpha / 2.0)).ceil() as usize).clamp(1, b) - 1;
    Interval {
        lo: low_stats[lo_index],
        hi: high_stats[hi_index],
        lo_known: high_stats[lo_index],
        hi_known: low_stats[hi_index],
    }
}

/// The probability of improvement of `left` over `right` (rliable's): the chance that a seed of
/// `left` is better than a seed of `right`, ties counted half, "better" meaning smaller when
/// `smaller_is_better`. Capped seeds are larger than every finite value, and two capped seeds tie.
/// With its percentile-bootstrap interval, each side resampled on its own as rliable does (over
/// all pairs of seeds, a paired draw would count a seed against itself more often than it
/// occurs). `None` when a side has no seed.
pub fn probability_of_improvement(
    left: &[Obs],
    right: &[Obs],
    smaller_is_better: bool,
    alpha: f64,
    seed: u64,
) -> Option<(f64, Interval)> {
    let groups = without_nan(&[left, right], false);
    let (l, r) = (&groups[0], &groups[1]);
    if l.is_empty() || r.is_empty() {
        return None;
    }
    let key = |o: &Obs| o.high();
    let poi = |li: &[usize], ri: &[usize]| -> f64 {
        let mut wins = 0.0;
        for &i in li {
            for &j in ri {
                let (a, b) = (key(&l[i]), key(&r[j]));
                let better = if smaller_is_better { a < b } else { a > b };
                if better {
                    wins += 1.0;
                } else if a == b {
                    wins += 0.5;
                }
            }
        }
        wins / (li.len() * ri.len()) as f64
    };
    let all_l: Vec<usize> = (0..l.len()).collect();
    let all_r: Vec<usize> = (0..r.len()).collect();
    let estimate = poi(&all_l, &all_r);
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut stats = Vec::with_capacity(RESAMPLES);
    let mut li = vec![0; l.len()];
    let mut ri = vec![0; r.len()];
    for _ in 0..RESAMPLES {
        for slot in li.iter_mut() {
            *slot = rng.gen_range(0..l.len());
        }
        for slot in ri.iter_mut() {
            *slot = rng.gen_range(0..r.len());
        }
        stats.push(poi(&li, &ri));
    }
    let mut copy = stats.clone();
    Some((estimate, percentile_interval(&mut stats, &mut copy, alpha)))
}

/// The exact (Clopper-Pearson) interval of a binomial proportion, `successes` of `trials`, at
/// level `1 - alpha`: the `p` where P(X >= successes) and P(X <= successes) equal `alpha / 2`.
pub fn clopper_pearson(successes: usize, trials: usize, alpha: f64) -> Interval {
    assert!(successes <= trials && trials > 0, "{successes} successes of {trials} trials");
    let (k, n) = (successes, trials);
    let lo = if k == 0 { 0.0 } else { solve_monotone(|p| 1.0 - binomial_cdf(k - 1, n, p), alpha / 2.0, true) };
    let hi = if k == n { 1.0 } else { solve_monotone(|p| binomial_cdf(k, n, p), alpha / 2.0, false) };
    Interval::new(lo, hi)
}

/// P(X <= k) for X ~ Binomial(n, p), summed in log space.
fn binomial_cdf(k: usize, n: usize, p: f64) -> f64 {
    if p <= 0.0 {
        return 1.0;
    }
    if p >= 1.0 {
        return if k >= n { 1.0 } else { 0.0 };
    }
    let (lp, lq) = (p.ln(), (1.0 - p).ln());
    let mut log_choose = 0.0; // ln C(n, 0)
    let mut total = 0.0;
    for i in 0..=k.min(n) {
        if i > 0 {
            log_choose += ((n - i + 1) as f64).ln() - (i as f64).ln();
        }
        total += (log_choose + i as f64 * lp + (n - i) as f64 * lq).exp();
    }
    total.min(1.0)
}

/// The `p` in [0, 1] where the monotone `f(p)` equals `target`, by bisection to 1e-12;
/// `increasing` says which way `f` goes.
fn solve_monotone(f: impl Fn(f64) -> f64, target: f64, increasing: bool) -> f64 {
    let (mut lo, mut hi) = (0.0f64, 1.0f64);
    for _ in 0..100 {
        let mid = 0.5 * (lo + hi);
        let above = f(mid) > target;
        if above == increasing {
            hi = mid;
        } else {
            lo = mid;
        }
        if hi - lo < 1e-12 {
            break;
        }
    }
    0.5 * (lo + hi)
}

/// The growth rate of a statistic over sizes: the least-squares slope of `ln(statistic)` on the
/// size `x`, over `points` (each a size and its seeds, resampled within each size: stratified),
/// with its percentile-bootstrap interval. A slope of `ln 2` is a doubling per unit of `x`.
/// `None` with fewer than two distinct sizes or a size without seeds.
pub fn growth_rate(
    points: &[(f64, &[Obs])],
    statistic: Statistic,
    alpha: f64,
    seed: u64,
) -> Option<(Estimate, Interval)> {
    let groups: Vec<Vec<Obs>> =
        points.iter().map(|(_, g)| g.iter().copied().filter(|o| !o.value.is_nan()).collect()).collect();
    if groups.is_empty() || groups.iter().any(|g| g.is_empty()) {
        return None;
    }
    let xs: Vec<f64> = points.iter().map(|(x, _)| *x).collect();
    let mean_x = xs.iter().sum::<f64>() / xs.len() as f64;
    let sxx: f64 = xs.iter().map(|x| (x - mean_x).powi(2)).sum();
    if sxx <= 0.0 {
        return None;
    }
    // slope = sum_i w_i ln(y_i): increasing in the statistics of sizes above the mean size.
    let weights: Vec<f64> = xs.iter().map(|x| (x - mean_x) / sxx).collect();
    let slope = |lows: &[f64], highs: &[f64], low_end: bool| -> f64 {
        let mut total = 0.0;
        for (g, &w) in weights.iter().enumerate() {
            if w == 0.0 {
                continue;
            }
            let y = if (w > 0.0) == low_end { lows[g] } else { highs[g] };
            let term = w * y.ln();
            total += term;
        }
        total
    };
    let stats = |draw: &dyn Fn(usize, usize) -> usize| -> (Vec<f64>, Vec<f64>) {
        let mut lows = Vec::new();
        let mut highs = Vec::new();
        let mut scratch = Vec::new();
        for (g, group) in groups.iter().enumerate() {
            scratch.clear();
            scratch.extend((0..group.len()).map(|i| group[draw(g, i)].low()));
            lows.push(statistic.of(&mut scratch));
            scratch.clear();
            scratch.extend((0..group.len()).map(|i| group[draw(g, i)].high()));
            highs.push(statistic.of(&mut scratch));
        }
        (lows, highs)
    };
    let (lows, highs) = stats(&|_, i| i);
    let estimate = Estimate { low: slope(&lows, &highs, true), high: slope(&lows, &highs, false) };
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut low_stats = Vec::with_capacity(RESAMPLES);
    let mut high_stats = Vec::with_capacity(RESAMPLES);
    let mut drawn: Vec<Vec<usize>> = groups.iter().map(|g| vec![0; g.len()]).collect();
    for _ in 0..RESAMPLES {
        for (g, group) in groups.iter().enumerate() {
            for slot in drawn[g].iter_mut() {
                *slot = rng.gen_range(0..group.len());
            }
        }
        let (lows, highs) = stats(&|g, i| drawn[g][i]);
        low_stats.push(slope(&lows, &highs, true));
        high_stats.push(slope(&lows, &highs, false));
    }
    Some((estimate, percentile_interval(&mut low_stats, &mut high_stats, alpha)))
}

/// The distribution-free interval of a median from sorted values: the order statistics
/// `x_(j)` and `x_(n+1-j)` with `j` the largest rank for which P(Binomial(n, 1/2) < j) is at most
/// `alpha / 2`, so the interval covers the true median with probability at least `1 - alpha`
/// whatever the distribution. With fewer than 6 values no rank qualifies at 5%, and the
/// interval is the range (its coverage is then `1 - 2^(1-n)`, less than asked). Cheap enough
/// for every point of a learning curve.
pub fn median_order_interval(sorted: &[f64], alpha: f64) -> (f64, f64) {
    let n = sorted.len();
    if n == 0 {
        return (f64::NAN, f64::NAN);
    }
    let mut j = 1;
    while j < n.div_ceil(2) && binomial_cdf(j, n, 0.5) <= alpha / 2.0 {
        j += 1;
    }
    (sorted[j - 1], sorted[n - j])
}

/// A seed for a bootstrap from a text (a claim's id): FNV-1a, so it is the same on every machine.
pub fn seed_of(text: &str) -> u64 {
    let mut hash: u64 = 0xcbf2_9ce4_8422_2325;
    for byte in text.bytes() {
        hash ^= u64::from(byte);
        hash = hash.wrapping_mul(0x0000_0100_0000_01b3);
    }
    hash
}

#[cfg(test)]
mod tests;
