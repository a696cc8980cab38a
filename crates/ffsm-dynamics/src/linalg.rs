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
/// `W = L⁻¹` (lower triangular, into `w`): column `j` of `W` by forward substitution from
/// `e_j` (axpys with the contiguous columns of `L`, rows `j..n` only), then
/// `S[r, c] = Σ_{k ≥ max(r, c)} W[k, r] W[k, c]`, dot products of contiguous columns of `W`, the
/// lower triangle mirrored: n³/3 multiply-adds against the 2n³/3 of solving `L Lᵀ X = 1`
/// column by column.
pub(crate) fn spd_inverse_into(l: &DMatrix<f64>, w: &mut DMatrix<f64>, s: &mut DMatrix<f64>) {
    let n = l.nrows();
    let ls = l.as_slice();
    let ws = w.as_mut_slice();
    for (j, x) in ws.chunks_exact_mut(n).enumerate() {
        x.fill(0.0);
        x[j] = 1.0;
        // two substitution steps per sweep over the remaining rows (half the passes)
        let mut i = j;
        while i + 1 < n {
            let (c0, c1) = (&ls[i * n..(i + 1) * n], &ls[(i + 1) * n..(i + 2) * n]);
            let x0 = x[i] / c0[i];
            let x1 = (x[i + 1] - x0 * c0[i + 1]) / c1[i + 1];
            x[i] = x0;
            x[i + 1] = x1;
            let xs = &mut x[i + 2..];
            let m = xs.len();
            let (a0, a1) = (&c0[i + 2..i + 2 + m], &c1[i + 2..i + 2 + m]);
            for t in 0..m {
                xs[t] = (xs[t] - x0 * a0[t]) - x1 * a1[t];
            }
            i += 2;
        }
        if i < n {
            x[i] /= ls[i * n + i];
        }
    }
    let ws = w.as_slice();
    let ss = s.as_mut_slice();
    for r in 0..n {
        let wr = &ws[r * n + r..(r + 1) * n];
        for c in 0..=r {
            let wc = &ws[c * n + r..(c + 1) * n];
            // short columns: one running sum (the four-lane dot's set-up costs more)
            let v = if wr.len() < 8 {
                wr.iter().zip(wc).fold(0.0, |acc, (a, b)| acc + a * b)
            } else {
                dot(wr, wc)
            };
            ss[c * n + r] = v;
            ss[r * n + c] = v;
        }
    }
}
