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
/// sides), `l` from [`cholesky_into`]: column-oriented forward substitution (an axpy with the
/// contiguous column of `L`, skipping a right-hand side's leading zeros) and a backward
/// substitution by dot products with the same columns.
pub(crate) fn cholesky_solve_columns(l: &DMatrix<f64>, b: &mut DMatrix<f64>) {
    let n = l.nrows();
    let ls = l.as_slice();
    for x in b.as_mut_slice().chunks_exact_mut(n) {
        let first = x.iter().position(|v| *v != 0.0).unwrap_or(n);
        for i in first..n {
            let col = &ls[i * n..(i + 1) * n];
            let xi = x[i] / col[i];
            x[i] = xi;
            for (xk, lk) in x[i + 1..].iter_mut().zip(&col[i + 1..]) {
                *xk -= xi * lk;
            }
        }
        for i in (0..n).rev() {
            let col = &ls[i * n..(i + 1) * n];
            x[i] = (x[i] - dot(&x[i + 1..], &col[i + 1..])) / col[i];
        }
    }
}

/// `Σ a_k b_k` with four partial sums (independent chains the compiler can keep in vector
/// lanes; a single running sum must be added in order).
#[inline]
fn dot(a: &[f64], b: &[f64]) -> f64 {
    let mut acc = [0.0f64; 4];
    let (ac, bc) = (a.chunks_exact(4), b.chunks_exact(4));
    let tail: f64 = ac
        .remainder()
        .iter()
        .zip(bc.remainder())
        .map(|(x, y)| x * y)
        .sum();
    for (x, y) in ac.zip(bc) {
        for l in 0..4 {
            acc[l] += x[l] * y[l];
        }
    }
    (acc[0] + acc[1]) + (acc[2] + acc[3]) + tail
}

/// `out = −a·b` (`a` n×n, `b` and `out` n×m, column-major): each output column in blocks of
/// four rows whose partial sums stay in registers while the contiguous columns of `a` stream by.
/// nalgebra's `gemm` would pack through `matrixmultiply`, which allocates.
pub(crate) fn neg_mul_into(a: &DMatrix<f64>, b: &DMatrix<f64>, out: &mut DMatrix<f64>) {
    let n = a.nrows();
    let av = a.as_slice();
    let rows4 = n / 4 * 4;
    for (bj, oj) in b
        .as_slice()
        .chunks_exact(n)
        .zip(out.as_mut_slice().chunks_exact_mut(n))
    {
        // four rows at a time, the partial sums in registers
        for r in (0..rows4).step_by(4) {
            let mut acc = [0.0f64; 4];
            for (k, &f) in bj.iter().enumerate() {
                let ak = &av[k * n + r..k * n + r + 4];
                for l in 0..4 {
                    acc[l] -= f * ak[l];
                }
            }
            oj[r..r + 4].copy_from_slice(&acc);
        }
        for r in rows4..n {
            let mut acc = 0.0;
            for (k, &f) in bj.iter().enumerate() {
                acc -= f * av[k * n + r];
            }
            oj[r] = acc;
        }
    }
}
