//! Input validation shared by the solvers: shapes, finiteness, symmetry, positive definiteness.

use faer::MatRef;

use crate::dense::Dm;

use crate::RiccatiError;

/// `a` must be square and non-empty.
pub(crate) fn check_square(what: &'static str, a: MatRef<'_, f64>) -> Result<(), RiccatiError> {
    if a.nrows() != a.ncols() {
        return Err(RiccatiError::DimensionMismatch {
            what,
            expected: (a.nrows(), a.nrows()),
            got: (a.nrows(), a.ncols()),
        });
    }
    if a.nrows() == 0 {
        return Err(RiccatiError::Empty { what });
    }
    Ok(())
}

/// `a` must have shape `(r, c)`.
pub(crate) fn check_shape(
    what: &'static str,
    a: MatRef<'_, f64>,
    r: usize,
    c: usize,
) -> Result<(), RiccatiError> {
    if a.nrows() != r || a.ncols() != c {
        return Err(RiccatiError::DimensionMismatch {
            what,
            expected: (r, c),
            got: (a.nrows(), a.ncols()),
        });
    }
    Ok(())
}

/// Every entry of `a` must be finite.
pub(crate) fn check_finite(what: &'static str, a: MatRef<'_, f64>) -> Result<(), RiccatiError> {
    for j in 0..a.ncols() {
        for i in 0..a.nrows() {
            let v = a[(i, j)];
            if !v.is_finite() {
                return Err(RiccatiError::NonFinite {
                    what,
                    row: i,
                    col: j,
                    value: v,
                });
            }
        }
    }
    Ok(())
}

/// [`check_finite`] on a copy already in a [`Dm`]: the vectorized [`Dm::all_finite`] first,
/// the position of the first non-finite entry (column by column) only on failure.
pub(crate) fn check_finite_dm(what: &'static str, a: &Dm) -> Result<(), RiccatiError> {
    if a.all_finite() {
        return Ok(());
    }
    check_finite(what, a.view())
}

/// `a` (square, finite, copied into a [`Dm`]) must be symmetric to `100·eps·max|a|` entrywise;
/// the error names the first offending pair, column by column.
pub(crate) fn check_symmetric_dm(what: &'static str, a: &Dm) -> Result<(), RiccatiError> {
    let n = a.r;
    let mx = a.max_abs();
    let tol = 100.0 * f64::EPSILON * mx;
    for j in 0..n {
        for i in (j + 1)..n {
            let d = (a.d[i + j * n] - a.d[j + i * n]).abs();
            if d > tol {
                return Err(RiccatiError::NotSymmetric {
                    what,
                    row: i,
                    col: j,
                    difference: d,
                });
            }
        }
    }
    Ok(())
}
