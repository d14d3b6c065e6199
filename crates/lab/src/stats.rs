//! Summaries over seeds, the one way every experiment aggregates (DESIGN section 5).
//!
//! A [`Summary`] is median, quartiles, mean, extremes and count of one metric; the runner builds
//! one per metric and arm, and the report and JSON outputs print them.

use serde::Serialize;

/// The distribution of one metric across seeds.
///
/// The statistics are over the finite values; `n_finite` says how many there were out of `n`,
/// so a metric that some seeds could not measure (a NaN, an infinite value) is kept and shown
/// with its count instead of vanishing.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Summary {
    /// Median (the mean of the two middle values for an even count).
    pub median: f64,
    /// 25th percentile (linear interpolation between order statistics).
    pub p25: f64,
    /// 75th percentile.
    pub p75: f64,
    /// Arithmetic mean.
    pub mean: f64,
    /// Smallest value.
    pub min: f64,
    /// Largest value.
    pub max: f64,
    /// Number of values (seeds).
    pub n: usize,
    /// Number of finite values, the ones the statistics are over.
    pub n_finite: usize,
}

impl Summary {
    /// Summarises `values`; `None` when there are none. With no finite value the statistics are
    /// NaN and `n_finite` is 0.
    pub fn of(values: &[f64]) -> Option<Self> {
        if values.is_empty() {
            return None;
        }
        let mut sorted: Vec<f64> = values.iter().copied().filter(|v| v.is_finite()).collect();
        sorted.sort_by(f64::total_cmp);
        let n_finite = sorted.len();
        if n_finite == 0 {
            let nan = f64::NAN;
            return Some(Self {
                median: nan,
                p25: nan,
                p75: nan,
                mean: nan,
                min: nan,
                max: nan,
                n: values.len(),
                n_finite,
            });
        }
        Some(Self {
            median: quantile(&sorted, 0.5),
            p25: quantile(&sorted, 0.25),
            p75: quantile(&sorted, 0.75),
            mean: sorted.iter().sum::<f64>() / n_finite as f64,
            min: sorted[0],
            max: sorted[n_finite - 1],
            n: values.len(),
            n_finite,
        })
    }

    /// Whether every value was finite.
    pub fn all_finite(&self) -> bool {
        self.n_finite == self.n
    }
}

/// The `q`-quantile of sorted values, interpolating linearly (numpy's default rule).
pub fn quantile(sorted: &[f64], q: f64) -> f64 {
    let position = q * (sorted.len() - 1) as f64;
    let low = position.floor() as usize;
    let high = position.ceil() as usize;
    let fraction = position - low as f64;
    sorted[low] + (sorted[high] - sorted[low]) * fraction
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn summary_matches_numpy_conventions() {
        let s = Summary::of(&[4.0, 1.0, 3.0, 2.0]).unwrap();
        assert_eq!(s.median, 2.5);
        assert_eq!(s.p25, 1.75);
        assert_eq!(s.p75, 3.25);
        assert_eq!(s.mean, 2.5);
        assert_eq!((s.min, s.max, s.n), (1.0, 4.0, 4));
        let odd = Summary::of(&[5.0, 1.0, 3.0]).unwrap();
        assert_eq!(odd.median, 3.0);
    }

    #[test]
    fn non_finite_values_are_counted_not_dropped() {
        assert!(Summary::of(&[]).is_none());
        let s = Summary::of(&[1.0, f64::NAN, 3.0, f64::INFINITY]).unwrap();
        assert_eq!((s.n, s.n_finite, s.median, s.min, s.max), (4, 2, 2.0, 1.0, 3.0));
        assert!(!s.all_finite());
        let none = Summary::of(&[f64::NAN]).unwrap();
        assert_eq!((none.n, none.n_finite), (1, 0));
        assert!(none.median.is_nan());
        assert!(Summary::of(&[2.0]).unwrap().all_finite());
    }
}
