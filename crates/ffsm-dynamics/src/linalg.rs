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
///
/// Left-looking, column by column (Golub & Van Loan 2013, Alg. 4.2.1): entry `(i, j)` below the
/// diagonal is `(a_ij − Σ_{k<j} l_ik l_jk) / l_jj`, its sum in the order `k = 0, 1, …` (the
/// bits of the textbook row-dot form), kept for eight rows at a time in registers while `k`
/// runs over the contiguous columns of `L` ([`chol_rows`]). Compiled for AVX2 + FMA and chosen
/// at run time where the CPU has them (pulp's dispatch; nothing fused, so the same results):
/// `aba_derivatives` on the random chain of n = 30 ran 33.6k instructions in this factorization
/// in the row-dot form with 2-D indexing, outside the wide context (callgrind).
pub(crate) fn cholesky_into(a: &DMatrix<f64>, l: &mut DMatrix<f64>) -> bool {
    l.copy_from(a);
    let n = a.nrows();
    wide(CholeskyOp {
        ls: l.as_mut_slice(),
        n,
    })
}

/// [`cholesky_into`]'s factorization as a [`Wide`] operation.
struct CholeskyOp<'a> {
    ls: &'a mut [f64],
    n: usize,
}

impl Wide for CholeskyOp<'_> {
    type Output = bool;

    #[inline(always)]
    fn run(self) -> bool {
        cholesky_body(self.ls, self.n)
    }
}

/// The body of [`cholesky_into`] on the flat column-major `l` (entry `(i, j)` at `j·n + i`).
#[inline(always)]
fn cholesky_body(ls: &mut [f64], n: usize) -> bool {
    for j in 0..n {
        let mut d = ls[j * n + j];
        for k in 0..j {
            let x = ls[k * n + j];
            d -= x * x;
        }
        if d.is_nan() || d <= 0.0 || !d.is_finite() {
            return false;
        }
        let d = d.sqrt();
        ls[j * n + j] = d;
        let mut i = j + 1;
        while i < n {
            let w = n - i;
            if w >= 8 {
                chol_rows::<8>(ls, n, i, j, d);
                i += 8;
            } else if w >= 4 {
                chol_rows::<4>(ls, n, i, j, d);
                i += 4;
            } else if w >= 2 {
                chol_rows::<2>(ls, n, i, j, d);
                i += 2;
            } else {
                chol_rows::<1>(ls, n, i, j, d);
                i += 1;
            }
        }
    }
    true
}

/// Rows `i..i+R` of column `j` in [`cholesky_body`]: `l_tj = (a_tj − Σ_{k<j} l_tk l_jk) / d`,
/// the `R` partial sums in registers over `k` (in order).
#[inline(always)]
fn chol_rows<const R: usize>(ls: &mut [f64], n: usize, i: usize, j: usize, d: f64) {
    let mut acc = [0.0f64; R];
    acc.copy_from_slice(&ls[j * n + i..j * n + i + R]);
    for k in 0..j {
        let f = ls[k * n + j];
        let col = &ls[k * n + i..k * n + i + R];
        for t in 0..R {
            acc[t] -= col[t] * f;
        }
    }
    for (o, a) in ls[j * n + i..j * n + i + R].iter_mut().zip(acc) {
        *o = a / d;
    }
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

/// An operation that [`wide`] runs in pulp's AVX2 + FMA context; `run` must be
/// `#[inline(always)]`, with everything it calls that should share the context.
pub(crate) trait Wide {
    /// What the operation returns.
    type Output;
    /// The operation.
    fn run(self) -> Self::Output;
}

/// Runs `op` inside pulp's run-time dispatch: compiled for AVX2 + FMA where the CPU has them (the
/// baseline otherwise), with the `#[inline(always)]` code it calls inlined into that context.
/// Rust emits no contraction, so nothing is fused or reordered: the results are the baseline
/// build's, only the instruction selection (VEX encoding, wider vectors) changes. A trait rather
/// than a closure: the closure this took before was not inlined into the target-feature
/// function (its body stayed a baseline SSE2 symbol of its own, so it ran no wider).
#[inline(always)]
pub(crate) fn wide<W: Wide>(op: W) -> W::Output {
    pulp::Arch::new().dispatch(WideOp(op))
}

/// [`wide`]'s operation as a [`pulp::WithSimd`] operation.
struct WideOp<W>(W);

impl<W: Wide> pulp::WithSimd for WideOp<W> {
    type Output = W::Output;

    #[inline(always)]
    fn with_simd<S: pulp::Simd>(self, _simd: S) -> W::Output {
        self.0.run()
    }
}

/// `out = −a·b` (`a` n×n, `b` and `out` n×m, column-major), the columns `0..c0` of `out` set
/// to zero instead (for a `b` whose leading columns are known to be zero). Register-blocked:
/// each 8×4 block of `out` keeps its 32 partial sums in registers while `k` runs over the
/// contiguous columns of `a` (vector loads of `a`, four broadcasts of `b` per 32 multiply-adds);
/// edge blocks (4, 2, 1 rows; 3, 2, 1 columns) use the same kernel at their size. Compiled for
/// AVX2 + FMA and chosen at run time where the CPU has them (pulp's dispatch, scalar otherwise):
/// `aba_derivatives_ns` in `cargo xtask bench` is its row (two products, (6+n)² (3+n) multiply-adds
/// each). nalgebra's `gemm` would pack through `matrixmultiply`, which allocates.
pub(crate) fn neg_mul_into(a: &DMatrix<f64>, b: &DMatrix<f64>, out: &mut DMatrix<f64>, c0: usize) {
    let n = a.nrows();
    let m = b.ncols();
    let c0 = c0.min(m);
    let (av, bv) = (a.as_slice(), b.as_slice());
    let ov = out.as_mut_slice();
    ov[..c0 * n].fill(0.0);
    pulp::Arch::new().dispatch(NegMul {
        av,
        bv,
        ov,
        n,
        m,
        c0,
    });
}

/// [`neg_mul_into`]'s blocks as a [`pulp::WithSimd`] operation (inlined into pulp's
/// target-feature context, where the compiler vectorizes the fixed-size accumulators).
struct NegMul<'a> {
    av: &'a [f64],
    bv: &'a [f64],
    ov: &'a mut [f64],
    n: usize,
    m: usize,
    c0: usize,
}

impl pulp::WithSimd for NegMul<'_> {
    type Output = ();

    #[inline(always)]
    fn with_simd<S: pulp::Simd>(self, _simd: S) {
        // fused multiply-adds where the instruction set has them (on the scalar fallback
        // `mul_add` would be a library call)
        if S::IS_SCALAR {
            neg_mul_blocks::<false>(self);
        } else {
            neg_mul_blocks::<true>(self);
        }
    }
}

/// The block loop of [`neg_mul_into`].
#[inline(always)]
fn neg_mul_blocks<const F: bool>(op: NegMul<'_>) {
    let NegMul {
        av,
        bv,
        ov,
        n,
        m,
        c0,
    } = op;
    let mut c = c0;
    while c < m {
        let cw = (m - c).min(4);
        let mut r = 0;
        while r < n {
            let rw = match n - r {
                x if x >= 8 => 8,
                x if x >= 4 => 4,
                x if x >= 2 => 2,
                _ => 1,
            };
            let at = (av, bv, &mut *ov, n, r, c);
            match (rw, cw) {
                (8, 4) => block::<8, 4, F>(at),
                (8, 3) => block::<8, 3, F>(at),
                (8, 2) => block::<8, 2, F>(at),
                (8, _) => block::<8, 1, F>(at),
                (4, 4) => block::<4, 4, F>(at),
                (4, 3) => block::<4, 3, F>(at),
                (4, 2) => block::<4, 2, F>(at),
                (4, _) => block::<4, 1, F>(at),
                (2, 4) => block::<2, 4, F>(at),
                (2, 3) => block::<2, 3, F>(at),
                (2, 2) => block::<2, 2, F>(at),
                (2, _) => block::<2, 1, F>(at),
                (_, 4) => block::<1, 4, F>(at),
                (_, 3) => block::<1, 3, F>(at),
                (_, 2) => block::<1, 2, F>(at),
                _ => block::<1, 1, F>(at),
            }
            r += rw;
        }
        c += cw;
    }
}

/// One `R×C` block of [`neg_mul_into`] at rows `r..r+R`, columns `c..c+C` (fused multiply-adds
/// when `F`).
#[inline(always)]
fn block<const R: usize, const C: usize, const F: bool>(
    (av, bv, ov, n, r, c): (&[f64], &[f64], &mut [f64], usize, usize, usize),
) {
    let mut acc = [[0.0f64; R]; C];
    let bc: [&[f64]; C] = std::array::from_fn(|j| &bv[(c + j) * n..(c + j) * n + n]);
    if r + R > n {
        return;
    }
    for (acol, k) in av.chunks_exact(n).zip(0..n) {
        let a: &[f64; R] = match acol[r..r + R].try_into() {
            Ok(a) => a,
            Err(_) => return,
        };
        for j in 0..C {
            let f = -bc[j][k];
            for l in 0..R {
                acc[j][l] = if F {
                    f.mul_add(a[l], acc[j][l])
                } else {
                    acc[j][l] + f * a[l]
                };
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
///
/// Compiled for AVX2 + FMA and chosen at run time where the CPU has them (pulp's dispatch, as
/// [`neg_mul_into`]; the loops are element-wise axpys and per-entry sums, so the wider vectors
/// change no rounding).
pub(crate) fn spd_inverse_into(l: &DMatrix<f64>, w: &mut DMatrix<f64>, s: &mut DMatrix<f64>) {
    pulp::Arch::new().dispatch(SpdInverse { l, w, s });
}

/// [`spd_inverse_into`] as a [`pulp::WithSimd`] operation.
struct SpdInverse<'a> {
    l: &'a DMatrix<f64>,
    w: &'a mut DMatrix<f64>,
    s: &'a mut DMatrix<f64>,
}

impl pulp::WithSimd for SpdInverse<'_> {
    type Output = ();

    #[inline(always)]
    fn with_simd<S: pulp::Simd>(self, _simd: S) {
        spd_inverse_body(self.l, self.w, self.s);
    }
}

/// The body of [`spd_inverse_into`] (inlined into pulp's target-feature context).
#[inline(always)]
fn spd_inverse_body(l: &DMatrix<f64>, w: &mut DMatrix<f64>, s: &mut DMatrix<f64>) {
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

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    /// [`cholesky_into`] and [`cholesky_solve`] against nalgebra's Cholesky, and the refusal of
    /// matrices that are not positive definite.
    #[test]
    fn cholesky_matches_nalgebra_and_refuses_indefinite() {
        for n in [1, 2, 5, 13] {
            let g = DMatrix::from_fn(n, n, |i, j| ((i * 5 + j * 3) % 7) as f64 - 3.0);
            let a = &g * g.transpose() + DMatrix::identity(n, n) * (n as f64);
            let mut l = DMatrix::from_element(n, n, f64::NAN);
            assert!(cholesky_into(&a, &mut l));
            let want = nalgebra::Cholesky::new(a.clone()).map(|c| c.l());
            let Some(want) = want else {
                panic!("nalgebra refused an SPD matrix");
            };
            assert_relative_eq!(
                l.lower_triangle(),
                want,
                epsilon = 1e-12,
                max_relative = 1e-12
            );
            let b = DVector::from_fn(n, |i, _| i as f64 - 1.5);
            let mut x = b.clone();
            cholesky_solve(&l, &mut x);
            assert_relative_eq!(&a * &x, b, epsilon = 1e-10, max_relative = 1e-10);
            let mut bad = a.clone();
            bad[(n - 1, n - 1)] = -1.0 - (&g * g.transpose())[(n - 1, n - 1)] * 10.0;
            assert!(!cholesky_into(&bad, &mut l));
        }
    }

    /// Both instantiations of [`neg_mul_into`]'s blocks (the fused one the dispatch picks on
    /// AVX2 + FMA machines, the scalar fallback) against the plain product, at sizes that use
    /// every block shape, with leading zero columns.
    #[test]
    fn neg_mul_blocks_match_the_plain_product_fused_and_scalar() {
        for (n, m, c0) in [(1, 1, 0), (7, 5, 0), (13, 13, 3), (15, 10, 2), (36, 33, 3)] {
            let a = DMatrix::from_fn(n, n, |i, j| {
                ((i * 7 + j * 3) % 11) as f64 - 5.0 + 0.1 * j as f64
            });
            let b = DMatrix::from_fn(n, m, |i, j| {
                if j < c0 {
                    0.0
                } else {
                    ((i + 2 * j) % 5) as f64 - 2.0
                }
            });
            let want = -(&a * &b);
            for fused in [true, false] {
                let mut out = DMatrix::from_element(n, m, f64::NAN);
                out.as_mut_slice()[..c0 * n].fill(0.0);
                let op = NegMul {
                    av: a.as_slice(),
                    bv: b.as_slice(),
                    ov: out.as_mut_slice(),
                    n,
                    m,
                    c0,
                };
                if fused {
                    neg_mul_blocks::<true>(op);
                } else {
                    neg_mul_blocks::<false>(op);
                }
                assert_relative_eq!(out, want, epsilon = 1e-12, max_relative = 1e-12);
            }
            let mut out = DMatrix::from_element(n, m, f64::NAN);
            neg_mul_into(&a, &b, &mut out, c0);
            assert_relative_eq!(out, want, epsilon = 1e-12, max_relative = 1e-12);
        }
    }
}
