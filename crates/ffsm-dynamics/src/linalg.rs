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

/// `out = −a·b` (`a` n×n, `b` and `out` n×m, column-major), the columns `0..c0` of `out` set
/// to zero instead (for a `b` whose leading columns are known to be zero). Register-blocked:
/// each 4×4 block of `out` keeps its sixteen partial sums in registers while `k` runs over the
/// contiguous columns of `a` (two vector loads of `a` and four broadcasts of `b` per sixteen
/// multiply-adds); edge blocks use the same kernel at their size. nalgebra's `gemm` would pack
/// through `matrixmultiply`, which allocates.
pub(crate) fn neg_mul_into(a: &DMatrix<f64>, b: &DMatrix<f64>, out: &mut DMatrix<f64>, c0: usize) {
    let n = a.nrows();
    let m = b.ncols();
    let (av, bv) = (a.as_slice(), b.as_slice());
    let ov = out.as_mut_slice();
    let c0 = c0.min(m);
    ov[..c0 * n].fill(0.0);
    let mut c = c0;
    while c < m {
        let cw = (m - c).min(4);
        let mut r = 0;
        while r < n {
            let rw = (n - r).min(4);
            let at = (av, bv, &mut *ov, n, r, c);
            match (rw, cw) {
                (4, 4) => block::<4, 4>(at),
                (4, 3) => block::<4, 3>(at),
                (4, 2) => block::<4, 2>(at),
                (4, _) => block::<4, 1>(at),
                (3, 4) => block::<3, 4>(at),
                (3, 3) => block::<3, 3>(at),
                (3, 2) => block::<3, 2>(at),
                (3, _) => block::<3, 1>(at),
                (2, 4) => block::<2, 4>(at),
                (2, 3) => block::<2, 3>(at),
                (2, 2) => block::<2, 2>(at),
                (2, _) => block::<2, 1>(at),
                (_, 4) => block::<1, 4>(at),
                (_, 3) => block::<1, 3>(at),
                (_, 2) => block::<1, 2>(at),
                _ => block::<1, 1>(at),
            }
            r += rw;
        }
        c += cw;
    }
}

/// One `R×C` block of [`neg_mul_into`] at rows `r..r+R`, columns `c..c+C`.
#[inline(always)]
fn block<const R: usize, const C: usize>(
    (av, bv, ov, n, r, c): (&[f64], &[f64], &mut [f64], usize, usize, usize),
) {
    let mut acc = [[0.0f64; R]; C];
    let bc: [&[f64]; C] = std::array::from_fn(|j| &bv[(c + j) * n..(c + j) * n + n]);
    if r + R > n {
        return;
    }
    for (acol, k) in av.chunks_exact(n).zip(0..n) {
        let a = &acol[r..r + R];
        for j in 0..C {
            let f = bc[j][k];
            for l in 0..R {
                acc[j][l] -= f * a[l];
            }
        }
    }
    for j in 0..C {
        ov[(c + j) * n + r..(c + j) * n + r + R].copy_from_slice(&acc[j]);
    }
}

/// `S = (L Lᵀ)⁻¹` into `s` (n×n, both triangles) with `l` from [`cholesky_into`], through
/// `U = L⁻ᵀ` (upper triangular, into `w` with its zeros below the diagonal; column `i` of `U` is
/// row `i` of `L⁻¹`): column `i` from `U Lᵀ = 1` as
/// `U[:, i] = (e_i − Σ_{k<i} L[i, k] U[:, k]) / L[i, i]` (axpys with the contiguous columns of
/// `U`, rows `0..=k` only), then `S = U Uᵀ` by register-blocked 4×4 tiles of its lower triangle
/// (each tile's sixteen sums `Σ_{k ≥ r} U[r + a, k] U[c + b, k]` kept in registers over the
/// contiguous columns of `U`, as in [`neg_mul_into`]), mirrored: about n³/3 multiply-adds,
/// against the 2n³/3 of solving `L Lᵀ X = 1` column by column.
pub(crate) fn spd_inverse_into(l: &DMatrix<f64>, w: &mut DMatrix<f64>, s: &mut DMatrix<f64>) {
    let n = l.nrows();
    let ls = l.as_slice();
    let us = w.as_mut_slice();
    for i in 0..n {
        let (done, rest) = us.split_at_mut(i * n);
        let col = &mut rest[..n];
        col.fill(0.0);
        let x = &mut col[..=i];
        x[i] = 1.0;
        // two columns of U a sweep (half the passes over x)
        let mut k = 0;
        while k + 1 < i {
            let (f0, f1) = (ls[k * n + i], ls[(k + 1) * n + i]);
            let u0 = &done[k * n..k * n + k + 1];
            let u1 = &done[(k + 1) * n..(k + 1) * n + k + 2];
            for ((xt, a0), a1) in x[..=k].iter_mut().zip(u0).zip(&u1[..=k]) {
                *xt = (*xt - f0 * a0) - f1 * a1;
            }
            x[k + 1] -= f1 * u1[k + 1];
            k += 2;
        }
        if k < i {
            let f0 = ls[k * n + i];
            for (xt, a0) in x[..=k].iter_mut().zip(&done[k * n..k * n + k + 1]) {
                *xt -= f0 * a0;
            }
        }
        let d = ls[i * n + i];
        for xt in x.iter_mut() {
            *xt /= d;
        }
    }
    let us = w.as_slice();
    let ss = s.as_mut_slice();
    let mut c = 0;
    while c < n {
        let cw = (n - c).min(4);
        let mut r = c;
        while r < n {
            let rw = (n - r).min(4);
            let at = (us, &mut *ss, n, r, c);
            match (rw, cw) {
                (4, 4) => syrk_tile::<4, 4>(at),
                (4, 3) => syrk_tile::<4, 3>(at),
                (4, 2) => syrk_tile::<4, 2>(at),
                (4, _) => syrk_tile::<4, 1>(at),
                (3, 4) => syrk_tile::<3, 4>(at),
                (3, 3) => syrk_tile::<3, 3>(at),
                (3, 2) => syrk_tile::<3, 2>(at),
                (3, _) => syrk_tile::<3, 1>(at),
                (2, 4) => syrk_tile::<2, 4>(at),
                (2, 3) => syrk_tile::<2, 3>(at),
                (2, 2) => syrk_tile::<2, 2>(at),
                (2, _) => syrk_tile::<2, 1>(at),
                (_, 4) => syrk_tile::<1, 4>(at),
                (_, 3) => syrk_tile::<1, 3>(at),
                (_, 2) => syrk_tile::<1, 2>(at),
                _ => syrk_tile::<1, 1>(at),
            }
            r += rw;
        }
        c += cw;
    }
}

/// One `R×C` tile of `S = U Uᵀ` in [`spd_inverse_into`], rows `r..r+R` and columns `c..c+C`
/// (`r ≥ c`), written with its mirror: `S[r + a, c + b] = Σ_{k ≥ r} U[r + a, k] U[c + b, k]`
/// (the terms `k < r` vanish: `U` is upper triangular).
#[inline(always)]
fn syrk_tile<const R: usize, const C: usize>(
    (us, ss, n, r, c): (&[f64], &mut [f64], usize, usize, usize),
) {
    let mut acc = [[0.0f64; R]; C];
    if r + R > n || c + C > n {
        return;
    }
    for ucol in us.chunks_exact(n).skip(r) {
        let a = &ucol[r..r + R];
        let b = &ucol[c..c + C];
        for j in 0..C {
            let f = b[j];
            for l in 0..R {
                acc[j][l] += f * a[l];
            }
        }
    }
    for j in 0..C {
        ss[(c + j) * n + r..(c + j) * n + r + R].copy_from_slice(&acc[j]);
        for l in 0..R {
            ss[(r + l) * n + c + j] = acc[j][l];
        }
    }
}
