//! Allocation-free dense Cholesky factorization and solve on preallocated nalgebra matrices (LAPACK DPOTRF/DPOTRS, lower variant).

use nalgebra::{DMatrix, DVector};

/// Copies `a` into `l` and factorizes it in place as `L Lᵀ` (lower triangle,
/// LAPACK DPOTRF 'L'); the strict upper triangle of `l` is left untouched and
/// never read. Returns `false` when `a` is not (numerically) positive definite.
///
/// Hand-written rather than nalgebra's `Cholesky` because that one takes its matrix by value
/// and returns a new solution vector (it allocates, and this crate's algorithms allocate
/// nothing after `Data::new`), and because it is slower here: `cargo bench -p ffsm-dynamics
/// --bench dynamics`, rows `kernel cholesky n=7 (ours)` / `(nalgebra)`, factor and solve of the
/// ffsm7 H*: 240–247 ns against 319–334 ns (two runs, 2026-12-18).
pub(crate) fn cholesky_into(a: &DMatrix<f64>, l: &mut DMatrix<f64>) -> bool {
    let n = a.nrows();
    l.copy_from(a);
    for j in 0..n {
        let mut d = l[(j, j)];
        for k in 0..j {
            d -= l[(j, k)] * l[(j, k)];
        }
        if d.is_nan() || d <= 0.0 || !d.is_finite() {
            return false;
        }
        let d = d.sqrt();
        l[(j, j)] = d;
        for i in (j + 1)..n {
            let mut s = l[(i, j)];
            for k in 0..j {
                s -= l[(i, k)] * l[(j, k)];
            }
            l[(i, j)] = s / d;
        }
    }
    true
}

/// Solves `L Lᵀ x = b` in place (LAPACK DPOTRS 'L') with `l` from [`cholesky_into`].
pub(crate) fn cholesky_solve(l: &DMatrix<f64>, b: &mut DVector<f64>) {
    let n = l.nrows();
    for i in 0..n {
        let mut s = b[i];
        for k in 0..i {
            s -= l[(i, k)] * b[k];
        }
        b[i] = s / l[(i, i)];
    }
    for i in (0..n).rev() {
        let mut s = b[i];
        for k in (i + 1)..n {
            s -= l[(k, i)] * b[k];
        }
        b[i] = s / l[(i, i)];
    }
}

/// Solves `L Lᵀ X = B` in place for every column of `b` (LAPACK DPOTRS 'L' with many right-hand
/// sides), `l` from [`cholesky_into`].
pub(crate) fn cholesky_solve_columns(l: &DMatrix<f64>, b: &mut DMatrix<f64>) {
    let n = l.nrows();
    for mut col in b.column_iter_mut() {
        for i in 0..n {
            let mut s = col[i];
            for k in 0..i {
                s -= l[(i, k)] * col[k];
            }
            col[i] = s / l[(i, i)];
        }
        for i in (0..n).rev() {
            let mut s = col[i];
            for k in (i + 1)..n {
                s -= l[(k, i)] * col[k];
            }
            col[i] = s / l[(i, i)];
        }
    }
}
