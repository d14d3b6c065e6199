//! Tests of the interval code against answers computed independently: the exact bootstrap
//! distribution of a median, scipy's numbers (recorded, not called), closed forms of the
//! Clopper-Pearson interval, coverage on simulated data, pairing and capped seeds.

use super::*;

fn measured(values: &[f64]) -> Vec<Obs> {
    values.iter().map(|&v| Obs::measured(v)).collect()
}

/// P(X >= k), X ~ Binomial(n, p), by the direct sum (independent of the module's log-space sum).
fn binomial_at_least(k: usize, n: usize, p: f64) -> f64 {
    let choose = |n: usize, i: usize| -> f64 { (0..i).map(|j| (n - j) as f64 / (j + 1) as f64).product() };
    (k..=n).map(|i| choose(n, i) * p.powi(i as i32) * (1.0 - p).powi((n - i) as i32)).sum()
}

#[test]
fn the_median_interval_is_the_exact_bootstrap_distributions_percentiles() {
    // For an odd count n of distinct values, a resample's median is at most the j-th smallest
    // exactly when at least (n+1)/2 of the n draws are among the j smallest: the bootstrap
    // distribution of the median in closed form.
    let data = [12.0, 15.0, 3.0, 44.0, 9.0, 27.0, 31.0, 8.0, 19.0, 22.0, 5.0];
    let mut sorted = data.to_vec();
    sorted.sort_by(f64::total_cmp);
    let n = data.len();
    let cdf: Vec<f64> = (1..=n).map(|j| binomial_at_least(n.div_ceil(2), n, j as f64 / n as f64)).collect();
    let lo = sorted[cdf.iter().position(|&c| c > 0.025).unwrap()];
    let hi = sorted[cdf.iter().position(|&c| c >= 0.975).unwrap()];
    // The Monte Carlo quantiles can only land elsewhere if a cumulative probability sits within
    // a few standard errors (0.0035 at 2,000 resamples) of 0.025 or 0.975: not so for these data.
    assert!(cdf.iter().all(|c| (c - 0.025).abs() > 0.012 && (c - 0.975).abs() > 0.012), "{cdf:?}");
    let (estimate, interval) = bootstrap(&[&measured(&data)], false, Statistic::Median, Combine::One, 0.05, 7).unwrap();
    assert_eq!(estimate, Estimate { low: 15.0, high: 15.0 });
    assert_eq!((interval.lo, interval.hi), (lo, hi));
    // scipy 1.17.1: bootstrap((x,), np.median, method='percentile', n_resamples=200000,
    // random_state=1).confidence_interval = (8.0, 27.0).
    assert_eq!((interval.lo, interval.hi), (8.0, 27.0));
}

#[test]
fn the_interquartile_mean_is_scipys_trim_mean_and_its_interval_is_scipys() {
    let data = [12.0, 15.0, 3.0, 44.0, 9.0, 27.0, 31.0, 8.0, 19.0, 22.0, 5.0];
    // scipy.stats.trim_mean(x, 0.25) = 16.0: two values cut from each end of 11.
    assert_eq!(Statistic::Iqm.of(&mut data.to_vec()), 16.0);
    assert_eq!(Statistic::Iqm.of(&mut [1.0, 2.0, 3.0, 4.0]), 2.5);
    let (_, interval) = bootstrap(&[&measured(&data)], false, Statistic::Iqm, Combine::One, 0.05, 3).unwrap();
    // scipy 1.17.1, percentile bootstrap of trim_mean(., 0.25), 200,000 resamples:
    // (9.142857, 25.142857); ours has 2,000, so Monte Carlo error of a few tenths.
    assert!((interval.lo - 9.142857).abs() < 1.0 && (interval.hi - 25.142857).abs() < 1.0, "{interval:?}");
}

#[test]
fn the_median_interval_covers_a_known_median_about_95_percent_of_the_time() {
    // Exponential samples of 25 (median ln 2), 400 experiments.
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    let truth = std::f64::consts::LN_2;
    let trials = 400;
    let mut covered = 0;
    for t in 0..trials {
        let sample: Vec<Obs> = (0..25).map(|_| Obs::measured(-(1.0 - rng.gen::<f64>()).ln())).collect();
        let (_, i) = bootstrap(&[&sample], false, Statistic::Median, Combine::One, 0.05, t).unwrap();
        covered += usize::from(i.lo <= truth && truth <= i.hi);
    }
    let coverage = covered as f64 / trials as f64;
    // A binomial 400 at 0.95 has a standard error of 0.011; the percentile interval of a median
    // of 25 is a little conservative from its discreteness.
    assert!((0.91..=0.99).contains(&coverage), "coverage {coverage}");
}

#[test]
fn clopper_pearson_matches_its_closed_forms_and_scipy() {
    for n in [1, 5, 20, 80] {
        let none = clopper_pearson(0, n, 0.05);
        assert_eq!(none.lo, 0.0);
        assert!((none.hi - (1.0 - 0.025f64.powf(1.0 / n as f64))).abs() < 1e-9, "n {n}: {none:?}");
        let all = clopper_pearson(n, n, 0.05);
        assert_eq!(all.hi, 1.0);
        assert!((all.lo - 0.025f64.powf(1.0 / n as f64)).abs() < 1e-9, "n {n}: {all:?}");
    }
    // scipy 1.17.1 binomtest(k, n).proportion_ci(method='exact').
    for (k, n, lo, hi) in
        [(5, 10, 0.1870860284474045, 0.8129139715525955), (17, 20, 0.6210731734547044, 0.9679290628144552)]
    {
        let i = clopper_pearson(k, n, 0.05);
        assert!((i.lo - lo).abs() < 1e-9 && (i.hi - hi).abs() < 1e-9, "{k}/{n}: {i:?}");
    }
    assert!((clopper_pearson(0, 20, 0.05).hi - 0.16843347098308548).abs() < 1e-9);
}

#[test]
fn paired_resampling_keeps_the_pairs() {
    // The right arm is the left one plus 1 seed by seed, over a wide spread: paired, the medians
    // differ by exactly 1 in every resample; resampled apart, the difference spreads widely.
    let left: Vec<f64> = (0..15).map(|i| (i * i * 7 % 101) as f64).collect();
    let right: Vec<f64> = left.iter().map(|v| v + 1.0).collect();
    let (l, r) = (measured(&left), measured(&right));
    let (e, paired) = bootstrap(&[&l, &r], true, Statistic::Median, Combine::Difference, 0.05, 5).unwrap();
    assert_eq!((e.low, paired.lo, paired.hi), (-1.0, -1.0, -1.0));
    let (_, apart) = bootstrap(&[&l, &r], false, Statistic::Median, Combine::Difference, 0.05, 5).unwrap();
    assert!(apart.lo < -10.0 && apart.hi > 8.0, "{apart:?}");
    // Over all pairs of seeds the left beats the right a little more often than not (each seed
    // beats its own pair): (n (n + 1) / 2 + 0) / n^2 with ties counted half is 8/15.
    let (p, pi) = probability_of_improvement(&l, &r, true, 0.05, 5).unwrap();
    let wins: f64 = left
        .iter()
        .map(|a| {
            right
                .iter()
                .map(|b| {
                    if a < b {
                        1.0
                    } else if a == b {
                        0.5
                    } else {
                        0.0
                    }
                })
                .sum::<f64>()
        })
        .sum();
    assert_eq!(p, wins / 225.0);
    assert!(pi.lo < p && p < pi.hi, "{p} {pi:?}");
    let (one, _) = probability_of_improvement(&l, &measured(&[1000.0; 3]), true, 0.05, 5).unwrap();
    assert_eq!(one, 1.0);
}

#[test]
fn capped_seeds_stay_lower_bounds_and_open_the_interval() {
    // 6 of 10 seeds capped at 30,000: the median is one of them, so the interval has no top;
    // its bottom counts the capped seeds at their bound, never below it.
    let mut seeds: Vec<Obs> = [4650.0, 5100.0, 7000.0, 9000.0].iter().map(|&v| Obs::measured(v)).collect();
    seeds.extend((0..6).map(|_| Obs::at_least(30000.0)));
    let (e, i) = bootstrap(&[&seeds], false, Statistic::Median, Combine::One, 0.05, 1).unwrap();
    assert_eq!(e.low, 30000.0);
    assert_eq!(e.high, f64::INFINITY);
    assert!(i.lo >= 4650.0 && i.lo <= 30000.0 && i.hi == f64::INFINITY, "{i:?}");
    assert_eq!(i.ends()[1], None);
    // Against a finite arm, a ratio's capped numerator opens the top; a capped denominator
    // lets the ratio reach 0 but never invents a value above what the bound allows.
    let finite = measured(&[10000.0; 10]);
    let (_, ratio) = bootstrap(&[&seeds, &finite], true, Statistic::Median, Combine::Ratio, 0.05, 1).unwrap();
    assert!(ratio.hi == f64::INFINITY && ratio.lo <= 3.0);
    let (_, inverse) = bootstrap(&[&finite, &seeds], true, Statistic::Median, Combine::Ratio, 0.05, 1).unwrap();
    assert_eq!(inverse.lo, 0.0);
    assert!(inverse.hi <= 10000.0 / 4650.0 + 1e-12, "{inverse:?}");
}

#[test]
fn a_growth_rate_is_the_fitted_log_slope() {
    // y = 3 * 2^x exactly at every seed: slope ln 2 with a point interval.
    let sizes = [4.0, 8.0, 12.0];
    let groups: Vec<Vec<Obs>> = sizes.iter().map(|&x: &f64| measured(&[3.0 * x.exp2(); 5])).collect();
    let points: Vec<(f64, &[Obs])> = sizes.iter().zip(&groups).map(|(&x, g)| (x, g.as_slice())).collect();
    let (e, i) = growth_rate(&points, Statistic::Median, 0.05, 2).unwrap();
    assert!((e.low - std::f64::consts::LN_2).abs() < 1e-12 && (i.hi - i.lo).abs() < 1e-12, "{e:?} {i:?}");
    // A capped largest size keeps the low end (its bound) and opens the top.
    let mut capped = groups.clone();
    capped[2] = vec![Obs::at_least(100.0); 5];
    let points: Vec<(f64, &[Obs])> = sizes.iter().zip(&capped).map(|(&x, g)| (x, g.as_slice())).collect();
    let (_, i) = growth_rate(&points, Statistic::Median, 0.05, 2).unwrap();
    assert_eq!(i.hi, f64::INFINITY);
    assert!((i.lo - (100.0f64 / 48.0).ln() / 8.0).abs() < 1e-12, "{i:?}");
}

#[test]
fn the_same_seed_gives_the_same_interval_and_the_estimate_ignores_nan_seeds() {
    let data = measured(&[1.0, 5.0, f64::NAN, 2.0, 8.0, 3.0]);
    let a = bootstrap(&[&data], false, Statistic::Median, Combine::One, 0.05, 9).unwrap();
    let b = bootstrap(&[&data], false, Statistic::Median, Combine::One, 0.05, 9).unwrap();
    assert_eq!(a, b);
    assert_eq!(a.0.low, 3.0);
    assert_eq!(seed_of("lock"), seed_of("lock"));
    assert_ne!(seed_of("lock"), seed_of("lack"));
}

#[test]
fn the_order_statistic_interval_of_a_median_is_the_textbook_one() {
    // n = 20: P(Bin(20, 1/2) <= 5) = 0.0207 <= 0.025 < P(<= 6) = 0.0577, so x_(6) and x_(15).
    let sorted: Vec<f64> = (1..=20).map(f64::from).collect();
    assert_eq!(median_order_interval(&sorted, 0.05), (6.0, 15.0));
    // n = 10: x_(2) and x_(9) (P(<= 1) = 0.0107, P(<= 2) = 0.0547).
    assert_eq!(median_order_interval(&sorted[..10], 0.05), (2.0, 9.0));
    // Too few values for 95%: the range.
    assert_eq!(median_order_interval(&sorted[..5], 0.05), (1.0, 5.0));
}
