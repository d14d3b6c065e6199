//! A checked, row-major table of samples: the input type of k-means, EM and BIC.
//! Rows are samples and are stored contiguously so the EM inner loop reads one
//! sample as one short slice; `demo` and `task` build these from demonstrations.
//!
//! [`Samples`] owns its buffer; [`SamplesView`] is the same table borrowed from a buffer
//! someone else owns (a numpy array from Python, a memory-mapped file), so data is fitted in
//! place. Every fitting function takes `impl Into<SamplesView>`, so `&Samples` works as well.

use nalgebra::DMatrix;
use thiserror::Error;

/// Why a table of samples was refused.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum SamplesError {
    /// No rows or no columns.
    #[error("the data has no samples or no columns: give at least one sample with at least one value")]
    Empty,
    /// The flat buffer does not split into whole rows.
    #[error("{n_values} values do not split into rows of {n_dims}: check the number of columns")]
    Ragged {
        /// Number of values given.
        n_values: usize,
        /// Row length asked for.
        n_dims: usize,
    },
    /// A row with a different length than the first.
    #[error("row {row} has {got} values but the first row has {expected}: every sample needs the same columns")]
    RowLength {
        /// Index of the bad row (0-based).
        row: usize,
        /// Length of the first row.
        expected: usize,
        /// Length of this row.
        got: usize,
    },
    /// NaN or infinity.
    #[error("value {value} at row {row}, column {column} is not finite: remove or repair it")]
    NotFinite {
        /// Row (0-based).
        row: usize,
        /// Column (0-based).
        column: usize,
        /// The value found.
        value: f64,
    },
}

/// A non-empty table of finite samples, stored row-major (`n_samples x n_dims`).
///
/// **Invariant:** at least one row, at least one column, every value finite.
#[derive(Debug, Clone, PartialEq)]
pub struct Samples {
    n_dims: usize,
    values: Vec<f64>,
}

/// A non-empty table of finite samples borrowed from a row-major buffer (`n_samples x n_dims`):
/// what k-means, EM, BIC and scoring read. Same invariant as [`Samples`]; copying the view
/// copies two words, never the values.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SamplesView<'a> {
    n_dims: usize,
    values: &'a [f64],
}

fn check(n_dims: usize, values: &[f64]) -> Result<(), SamplesError> {
    if n_dims == 0 || values.is_empty() {
        return Err(SamplesError::Empty);
    }
    if !values.len().is_multiple_of(n_dims) {
        return Err(SamplesError::Ragged { n_values: values.len(), n_dims });
    }
    if let Some(index) = values.iter().position(|v| !v.is_finite()) {
        return Err(SamplesError::NotFinite { row: index / n_dims, column: index % n_dims, value: values[index] });
    }
    Ok(())
}

impl<'a> SamplesView<'a> {
    /// Checks a flat row-major buffer with rows of `n_dims` values and borrows it.
    pub fn new(n_dims: usize, values: &'a [f64]) -> Result<Self, SamplesError> {
        check(n_dims, values)?;
        Ok(Self { n_dims, values })
    }

    /// Number of samples (rows).
    pub fn n_samples(&self) -> usize {
        self.values.len() / self.n_dims
    }

    /// Number of values per sample (columns).
    pub fn n_dims(&self) -> usize {
        self.n_dims
    }

    /// Sample `index` as a slice of `n_dims` values. Panics if `index >= n_samples()`.
    pub fn row(&self, index: usize) -> &'a [f64] {
        &self.values[index * self.n_dims..(index + 1) * self.n_dims]
    }

    /// Iterator over the samples.
    pub fn rows(&self) -> impl ExactSizeIterator<Item = &'a [f64]> + 'a {
        self.values.chunks_exact(self.n_dims)
    }

    /// The flat row-major buffer (the one the view was made from, not a copy).
    pub fn as_slice(&self) -> &'a [f64] {
        self.values
    }

    /// An owned copy.
    pub fn to_samples(&self) -> Samples {
        Samples { n_dims: self.n_dims, values: self.values.to_vec() }
    }

    /// The table as a matrix with one sample per row.
    pub fn to_matrix(&self) -> DMatrix<f64> {
        DMatrix::from_row_slice(self.n_samples(), self.n_dims, self.values)
    }

    /// Per-column mean.
    pub fn column_means(&self) -> Vec<f64> {
        let mut means = vec![0.0; self.n_dims];
        for row in self.rows() {
            for (m, v) in means.iter_mut().zip(row) {
                *m += v;
            }
        }
        let n = self.n_samples() as f64;
        means.iter_mut().for_each(|m| *m /= n);
        means
    }

    /// Per-column (biased) variance.
    pub fn column_variances(&self) -> Vec<f64> {
        let means = self.column_means();
        let mut vars = vec![0.0; self.n_dims];
        for row in self.rows() {
            for ((s, v), m) in vars.iter_mut().zip(row).zip(&means) {
                *s += (v - m) * (v - m);
            }
        }
        let n = self.n_samples() as f64;
        vars.iter_mut().for_each(|s| *s /= n);
        vars
    }
}

impl<'a> From<&'a Samples> for SamplesView<'a> {
    fn from(samples: &'a Samples) -> Self {
        samples.view()
    }
}

impl Samples {
    /// Builds a table from a flat row-major buffer with rows of `n_dims` values.
    pub fn new(n_dims: usize, values: Vec<f64>) -> Result<Self, SamplesError> {
        check(n_dims, &values)?;
        Ok(Self { n_dims, values })
    }

    /// Builds a table from rows of equal length.
    pub fn from_rows<R: AsRef<[f64]>>(rows: &[R]) -> Result<Self, SamplesError> {
        let first = rows.first().ok_or(SamplesError::Empty)?.as_ref().len();
        let mut values = Vec::with_capacity(rows.len() * first);
        for (row_idx, row) in rows.iter().enumerate() {
            let row = row.as_ref();
            if row.len() != first {
                return Err(SamplesError::RowLength { row: row_idx, expected: first, got: row.len() });
            }
            values.extend_from_slice(row);
        }
        Self::new(first, values)
    }

    /// Builds a table from a matrix whose rows are samples.
    pub fn from_matrix(matrix: &DMatrix<f64>) -> Result<Self, SamplesError> {
        let mut values = Vec::with_capacity(matrix.len());
        for row in matrix.row_iter() {
            values.extend(row.iter().copied());
        }
        Self::new(matrix.ncols(), values)
    }

    /// The table borrowed, for the fitting functions.
    pub fn view(&self) -> SamplesView<'_> {
        SamplesView { n_dims: self.n_dims, values: &self.values }
    }

    /// Number of samples (rows).
    pub fn n_samples(&self) -> usize {
        self.view().n_samples()
    }

    /// Number of values per sample (columns).
    pub fn n_dims(&self) -> usize {
        self.n_dims
    }

    /// Sample `index` as a slice of `n_dims` values. Panics if `index >= n_samples()`.
    pub fn row(&self, index: usize) -> &[f64] {
        self.view().row(index)
    }

    /// Iterator over the samples.
    pub fn rows(&self) -> impl ExactSizeIterator<Item = &[f64]> + '_ {
        self.view().rows()
    }

    /// The flat row-major buffer.
    pub fn as_slice(&self) -> &[f64] {
        &self.values
    }

    /// The table as a matrix with one sample per row.
    pub fn to_matrix(&self) -> DMatrix<f64> {
        self.view().to_matrix()
    }

    /// Per-column mean.
    pub fn column_means(&self) -> Vec<f64> {
        self.view().column_means()
    }

    /// Per-column (biased) variance.
    pub fn column_variances(&self) -> Vec<f64> {
        self.view().column_variances()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn refuses_nan_with_its_position() {
        // A NaN must be reported at its row and column, not accepted.
        let err = Samples::new(2, vec![1.0, 2.0, 3.0, f64::NAN]).unwrap_err();
        assert!(matches!(err, SamplesError::NotFinite { row: 1, column: 1, .. }));
    }

    #[test]
    fn refuses_ragged_and_empty_tables() {
        // Tables that do not split into whole rows, or have no rows, are refused.
        assert!(matches!(Samples::new(3, vec![1.0; 4]), Err(SamplesError::Ragged { .. })));
        assert_eq!(Samples::new(3, vec![]), Err(SamplesError::Empty));
        let rows: Vec<Vec<f64>> = vec![vec![1.0, 2.0], vec![1.0]];
        assert!(matches!(Samples::from_rows(&rows), Err(SamplesError::RowLength { row: 1, .. })));
    }

    #[test]
    fn matrix_round_trip_keeps_rows() {
        // Converting to a matrix and back must keep sample order and values.
        let s = Samples::from_rows(&[[1.0, 2.0], [3.0, 4.0], [5.0, 6.0]]).unwrap();
        let back = Samples::from_matrix(&s.to_matrix()).unwrap();
        assert_eq!(s, back);
        assert_eq!(s.row(2), &[5.0, 6.0]);
        assert_eq!(s.column_means(), vec![3.0, 4.0]);
    }

    #[test]
    fn a_view_borrows_the_buffer_and_checks_it() {
        // A view reads the caller's buffer in place (same address), applies the same checks
        // as an owned table, and copies back to an equal table.
        let values = vec![1.0, 2.0, 3.0, 4.0];
        let view = SamplesView::new(2, &values).unwrap();
        assert!(std::ptr::eq(view.as_slice(), values.as_slice()));
        assert_eq!(view.n_samples(), 2);
        assert_eq!(view.to_samples(), Samples::new(2, values.clone()).unwrap());
        assert!(matches!(SamplesView::new(3, &values), Err(SamplesError::Ragged { .. })));
        assert!(matches!(SamplesView::new(1, &[f64::INFINITY]), Err(SamplesError::NotFinite { row: 0, .. })));
    }
}
