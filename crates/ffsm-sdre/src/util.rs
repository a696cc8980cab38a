//! Shape/finiteness checks and zero-copy nalgebra → faer views.

use crate::SdreError;
use faer::{MatMut, MatRef};
use nalgebra::{DMatrix, DVector};

/// Zero-copy faer view of a column-major nalgebra matrix.
pub(crate) fn fview(m: &DMatrix<f64>) -> MatRef<'_, f64> {
    MatRef::from_column_major_slice(m.as_slice(), m.nrows(), m.ncols())
}

/// Zero-copy mutable faer view of a column-major nalgebra matrix.
pub(crate) fn fview_mut(m: &mut DMatrix<f64>) -> MatMut<'_, f64> {
    let (r, c) = (m.nrows(), m.ncols());
    MatMut::from_column_major_slice_mut(m.as_mut_slice(), r, c)
}

/// Copies a faer matrix into a nalgebra matrix of the same shape.
pub(crate) fn copy_from_faer(dst: &mut DMatrix<f64>, src: MatRef<'_, f64>) {
    debug_assert_eq!((dst.nrows(), dst.ncols()), (src.nrows(), src.ncols()));
    for j in 0..src.ncols() {
        for i in 0..src.nrows() {
            dst[(i, j)] = src[(i, j)];
        }
    }
}

/// Checks the shape of a matrix.
pub(crate) fn check_shape(
    what: &'static str,
    m: &DMatrix<f64>,
    rows: usize,
    cols: usize,
) -> Result<(), SdreError> {
    if m.nrows() != rows || m.ncols() != cols {
        return Err(SdreError::Dimension {
            what,
            expected: (rows, cols),
            got: (m.nrows(), m.ncols()),
        });
    }
    Ok(())
}

/// Checks the length of a vector.
pub(crate) fn check_len(what: &'static str, v: &DVector<f64>, n: usize) -> Result<(), SdreError> {
    if v.len() != n {
        return Err(SdreError::Dimension {
            what,
            expected: (n, 1),
            got: (v.len(), 1),
        });
    }
    Ok(())
}

/// Σ 0·v over `x` in eight independent lanes (a single running sum would be a chain of
/// dependent additions, one per entry).
#[inline]
fn zero_times_sum(x: &[f64]) -> f64 {
    let (chunks, rest) = x.as_chunks::<8>();
    let mut acc = [0.0f64; 8];
    for c in chunks {
        for k in 0..8 {
            acc[k] += 0.0 * c[k];
        }
    }
    acc.iter().sum::<f64>() + rest.iter().map(|v| 0.0 * v).sum::<f64>()
}

/// Checks that every entry is finite.
pub(crate) fn check_finite(what: &'static str, m: &DMatrix<f64>) -> Result<(), SdreError> {
    // Fast path: 0·v is 0 for every finite v and NaN for ±∞ and NaN, so the sum of the 0·v is
    // 0 exactly when all entries are finite (no overflow possible); the loop vectorizes.
    if zero_times_sum(m.as_slice()) == 0.0 {
        return Ok(());
    }
    for j in 0..m.ncols() {
        for i in 0..m.nrows() {
            let v = m[(i, j)];
            if !v.is_finite() {
                return Err(SdreError::NonFinite {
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

/// Checks that every entry of a vector is finite.
pub(crate) fn check_finite_vec(what: &'static str, v: &DVector<f64>) -> Result<(), SdreError> {
    for (i, &x) in v.iter().enumerate() {
        if !x.is_finite() {
            return Err(SdreError::NonFinite {
                what,
                row: i,
                col: 0,
                value: x,
            });
        }
    }
    Ok(())
}

/// Checks symmetry to `100·eps·max|entry|` (the ffsm-riccati tolerance).
pub(crate) fn check_symmetric(what: &'static str, m: &DMatrix<f64>) -> Result<(), SdreError> {
    let scale = m.amax().max(f64::MIN_POSITIVE);
    let tol = 100.0 * f64::EPSILON * scale;
    let mut worst = (0.0, 0, 0);
    for j in 0..m.ncols() {
        for i in 0..j {
            let d = (m[(i, j)] - m[(j, i)]).abs();
            if d > worst.0 {
                worst = (d, i, j);
            }
        }
    }
    if worst.0 > tol {
        return Err(SdreError::NotSymmetric {
            what,
            row: worst.1,
            col: worst.2,
            difference: worst.0,
        });
    }
    Ok(())
}

/// Frobenius norm.
pub(crate) fn fro(m: &DMatrix<f64>) -> f64 {
    m.norm()
}

/// `out = (m + mᵀ)/2` in place.
pub(crate) fn symmetrize(m: &mut DMatrix<f64>) {
    let n = m.nrows();
    for j in 0..n {
        for i in 0..j {
            let v = 0.5 * (m[(i, j)] + m[(j, i)]);
            m[(i, j)] = v;
            m[(j, i)] = v;
        }
    }
}

/// `dst = α·op(a)·op(b) (+ dst if accumulate)` with op = transpose when the flag is set; sequential
/// faer matmul (no threads, no allocation).
pub(crate) fn mm(
    dst: &mut DMatrix<f64>,
    alpha: f64,
    a: &DMatrix<f64>,
    ta: bool,
    b: &DMatrix<f64>,
    tb: bool,
    accumulate: bool,
) {
    let av = if ta { fview(a).transpose() } else { fview(a) };
    let bv = if tb { fview(b).transpose() } else { fview(b) };
    let acc = if accumulate {
        faer::Accum::Add
    } else {
        faer::Accum::Replace
    };
    faer::linalg::matmul::matmul(fview_mut(dst), acc, av, bv, alpha, faer::Par::Seq);
}

#[cfg(test)]
mod tests {
    use super::check_finite;
    use crate::SdreError;
    use nalgebra::DMatrix;

    #[test]
    fn check_finite_names_the_first_non_finite_entry_and_passes_huge_finite_ones() {
        // entries whose sum overflows are still finite
        let big = DMatrix::from_element(3, 3, f64::MAX);
        assert!(check_finite("M", &big).is_ok());
        for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
            let mut m = DMatrix::from_element(3, 4, -0.5);
            m[(2, 1)] = bad;
            m[(1, 3)] = bad;
            match check_finite("M", &m) {
                Err(SdreError::NonFinite { what, row, col, .. }) => {
                    assert_eq!((what, row, col), ("M", 2, 1));
                }
                other => panic!("expected NonFinite at (2, 1), got {other:?}"),
            }
        }
    }
}
