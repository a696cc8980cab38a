//! Small column-major dense matrices and the lean kernels (products, norms, Givens and Householder
//! helpers, LU; Cholesky and triangular solves through faer) that the Schur, Sylvester and
//! Riccati code is built on.

use faer::dyn_stack::MemStack;
use faer::linalg::cholesky::llt::factor::{
    LltError, LltRegularization, cholesky_in_place, cholesky_in_place_scratch,
};
use faer::linalg::matmul::matmul;
use faer::linalg::triangular_solve::solve_lower_triangular_in_place;
use faer::{Accum, Mat, MatMut, MatRef, Par};
use std::mem::MaybeUninit;

/// A dense column-major matrix with leading dimension equal to its row count.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct Dm {
    /// Number of rows.
    pub r: usize,
    /// Number of columns.
    pub c: usize,
    /// Entries, column after column.
    pub d: Vec<f64>,
}

impl Dm {
    pub fn zeros(r: usize, c: usize) -> Self {
        Self {
            r,
            c,
            d: vec![0.0; r * c],
        }
    }

    pub fn eye(n: usize) -> Self {
        let mut m = Self::zeros(n, n);
        for i in 0..n {
            m.d[i + i * n] = 1.0;
        }
        m
    }

    pub fn from_faer(a: MatRef<'_, f64>) -> Self {
        let mut m = Self::zeros(a.nrows(), a.ncols());
        m.copy_from_faer(a);
        m
    }

    /// Copies `a` (same shape) into `self`.
    pub fn copy_from_faer(&mut self, a: MatRef<'_, f64>) {
        debug_assert!(a.nrows() == self.r && a.ncols() == self.c);
        for j in 0..self.c {
            let col = &mut self.d[j * self.r..(j + 1) * self.r];
            // contiguous columns (the common case) as slices, else entry by entry
            match a.col(j).try_as_col_major() {
                Some(src) => col.copy_from_slice(src.as_slice()),
                None => {
                    for (i, x) in col.iter_mut().enumerate() {
                        *x = a[(i, j)];
                    }
                }
            }
        }
    }

    pub fn to_faer(&self) -> Mat<f64> {
        let mut m = Mat::zeros(self.r, self.c);
        for j in 0..self.c {
            m.col_as_slice_mut(j).copy_from_slice(self.col(j));
        }
        m
    }

    /// Writes `self` into `out` (same shape).
    pub fn write_faer(&self, mut out: MatMut<'_, f64>) {
        for j in 0..self.c {
            for i in 0..self.r {
                out[(i, j)] = self.d[i + j * self.r];
            }
        }
    }

    pub fn view(&self) -> MatRef<'_, f64> {
        MatRef::from_column_major_slice(&self.d, self.r, self.c)
    }

    pub fn view_mut(&mut self) -> MatMut<'_, f64> {
        MatMut::from_column_major_slice_mut(&mut self.d, self.r, self.c)
    }

    #[inline(always)]
    pub fn col(&self, j: usize) -> &[f64] {
        &self.d[j * self.r..(j + 1) * self.r]
    }

    #[inline(always)]
    pub fn col_mut(&mut self, j: usize) -> &mut [f64] {
        &mut self.d[j * self.r..(j + 1) * self.r]
    }

    /// Two distinct columns `j < k`, mutably.
    #[inline(always)]
    pub fn two_cols_mut(&mut self, j: usize, k: usize) -> (&mut [f64], &mut [f64]) {
        debug_assert!(j < k);
        let r = self.r;
        let (lo, hi) = self.d.split_at_mut(k * r);
        (&mut lo[j * r..(j + 1) * r], &mut hi[..r])
    }

    /// Replaces `self` by `(self + selfᵀ)/2` (square only).
    pub fn symmetrize(&mut self) {
        let n = self.r;
        for j in 0..n {
            for i in (j + 1)..n {
                let v = 0.5 * (self.d[i + j * n] + self.d[j + i * n]);
                self.d[i + j * n] = v;
                self.d[j + i * n] = v;
            }
        }
    }

    /// [`Dm::symmetrize`], returning [`Dm::all_finite`] of the result from the same pass (a
    /// non-finite entry makes its symmetrized pair non-finite).
    pub fn symmetrize_finite(&mut self) -> bool {
        let n = self.r;
        let mut bad = false;
        for j in 0..n {
            bad |= !is_finite_bits(self.d[j + j * n]);
            for i in (j + 1)..n {
                let v = 0.5 * (self.d[i + j * n] + self.d[j + i * n]);
                self.d[i + j * n] = v;
                self.d[j + i * n] = v;
                bad |= !is_finite_bits(v);
            }
        }
        !bad
    }

    /// Induced 1-norm (maximum absolute column sum).
    pub fn norm1(&self) -> f64 {
        (0..self.c)
            .map(|j| sum_abs(self.col(j)))
            .fold(0.0, f64::max)
    }

    pub fn max_abs(&self) -> f64 {
        self.d.iter().fold(0.0, |m, x| m.max(x.abs()))
    }

    /// No NaN or infinite entry: `x − x` is `0` for a finite `x` and NaN otherwise, so the sum
    /// of those differences (four partial sums, which vectorize) is `0` exactly when every entry
    /// is finite (it cannot overflow).
    #[allow(clippy::eq_op)] // `x − x` is the test itself
    pub fn all_finite(&self) -> bool {
        let mut acc = [0.0f64; 4];
        let chunks = self.d.chunks_exact(4);
        let mut tail = 0.0;
        for x in chunks.remainder() {
            tail += x - x;
        }
        for c in chunks {
            for l in 0..4 {
                acc[l] += c[l] - c[l];
            }
        }
        (acc[0] + acc[1]) + (acc[2] + acc[3]) + tail == 0.0
    }
}

impl std::ops::Index<(usize, usize)> for Dm {
    type Output = f64;
    #[inline(always)]
    fn index(&self, (i, j): (usize, usize)) -> &f64 {
        &self.d[i + j * self.r]
    }
}

impl std::ops::IndexMut<(usize, usize)> for Dm {
    #[inline(always)]
    fn index_mut(&mut self, (i, j): (usize, usize)) -> &mut f64 {
        &mut self.d[i + j * self.r]
    }
}

/// `Σ |v_i|` with four partial sums (independent dependency chains; the order of a plain
/// sequential sum would make every addition wait for the previous one).
#[inline]
pub(crate) fn sum_abs(v: &[f64]) -> f64 {
    let mut acc = [0.0f64; 4];
    let chunks = v.chunks_exact(4);
    let rest = chunks.remainder();
    for c in chunks {
        for (a, x) in acc.iter_mut().zip(c) {
            *a += x.abs();
        }
    }
    let mut s = (acc[0] + acc[1]) + (acc[2] + acc[3]);
    for x in rest {
        s += x.abs();
    }
    s
}

/// `dst = srcᵀ` (`dst` of the transposed shape).
pub(crate) fn transpose_into(dst: &mut Dm, src: &Dm) {
    debug_assert!(dst.r == src.c && dst.c == src.r);
    let r = src.r;
    for (j, col) in src.d.chunks_exact(r).enumerate() {
        for (i, &v) in col.iter().enumerate() {
            dst.d[j + i * dst.r] = v;
        }
    }
}

/// [`transpose_into`], returning whether every entry is finite (as [`Dm::all_finite`], from the
/// same pass).
pub(crate) fn transpose_into_finite(dst: &mut Dm, src: &Dm) -> bool {
    debug_assert!(dst.r == src.c && dst.c == src.r);
    let r = src.r;
    let mut bad = false;
    for (j, col) in src.d.chunks_exact(r).enumerate() {
        for (i, &v) in col.iter().enumerate() {
            dst.d[j + i * dst.r] = v;
            bad |= !is_finite_bits(v);
        }
    }
    !bad
}

/// `x` is finite: its exponent field is not all ones (integer operations only, so that a running
/// OR of the test carries no floating-point latency).
#[inline(always)]
fn is_finite_bits(x: f64) -> bool {
    const EXP: u64 = 0x7ff0_0000_0000_0000;
    x.to_bits() & EXP != EXP
}

/// `dst = alpha·op(a)·op(b) (+ dst if add)`, sequential faer product.
pub(crate) fn gemm(dst: &mut Dm, add: bool, a: MatRef<'_, f64>, b: MatRef<'_, f64>, alpha: f64) {
    let acc = if add { Accum::Add } else { Accum::Replace };
    matmul(dst.view_mut(), acc, a, b, alpha, Par::Seq);
}

/// [`gemm`] into any (strided) destination view.
pub(crate) fn gemm_view(
    dst: MatMut<'_, f64>,
    add: bool,
    a: MatRef<'_, f64>,
    b: MatRef<'_, f64>,
    alpha: f64,
) {
    let acc = if add { Accum::Add } else { Accum::Replace };
    matmul(dst, acc, a, b, alpha, Par::Seq);
}

/// The `nrows × ncols` block starting at row `row0` of the column-major buffer `buf` with
/// leading dimension `ld`.
pub(crate) fn block(
    buf: &[f64],
    row0: usize,
    nrows: usize,
    ncols: usize,
    ld: usize,
) -> MatRef<'_, f64> {
    MatRef::from_column_major_slice_with_stride(&buf[row0..], nrows, ncols, ld)
}

/// Mutable [`block`].
pub(crate) fn block_mut(
    buf: &mut [f64],
    row0: usize,
    nrows: usize,
    ncols: usize,
    ld: usize,
) -> MatMut<'_, f64> {
    MatMut::from_column_major_slice_with_stride_mut(&mut buf[row0..], nrows, ncols, ld)
}

/// `√(a² + b²)` without the cost of libm's correctly rounded `hypot` when no overflow or harmful
/// underflow can occur (both moduli in `[2⁻⁴⁹⁰, 2⁴⁹⁰]` or zero), else `f64::hypot` (as LAPACK
/// `dlapy2` guards the same cases).
#[inline(always)]
pub(crate) fn hypot(a: f64, b: f64) -> f64 {
    const HI: f64 = 1.0e147;
    const LO: f64 = 1.0e-147;
    let (x, y) = (a.abs(), b.abs());
    if x < HI && y < HI && (x > LO || x == 0.0) && (y > LO || y == 0.0) {
        (x * x + y * y).sqrt()
    } else {
        x.hypot(y)
    }
}

/// LAPACK `dlartg`-like plane rotation: returns `(c, s, r)` with `c·f + s·g = r`, `−s·f + c·g = 0`.
///
/// Kept hand-written: `cargo bench -p ffsm-riccati --bench riccati`, rows `kernel givens ×14 ours`
/// and `kernel givens ×14 faer rotg` (14 rotations from the same pairs; faer's
/// `linalg::jacobi::JacobiRotation::rotg`, `#[doc(hidden)]`, with the opposite sign of `s`),
/// measured 78 ns against faer's 116 ns for 14 rotations and 153 ns against 228 ns for 28;
/// callgrind counted about the same instructions (805 against 799 for 14): faer's spends the
/// time in the divisions of its scaled norm.
#[inline]
pub(crate) fn givens(f: f64, g: f64) -> (f64, f64, f64) {
    if g == 0.0 {
        (1.0, 0.0, f)
    } else if f == 0.0 {
        (0.0, g.signum(), g.abs())
    } else {
        let r = hypot(f, g);
        let r = if f < 0.0 { -r } else { r };
        (f / r, g / r, r)
    }
}

/// Applies the rotation `x ← c·x + s·y`, `y ← c·y − s·x` elementwise (BLAS `drot`).
#[inline(always)]
pub(crate) fn rot(x: &mut [f64], y: &mut [f64], c: f64, s: f64) {
    for (xi, yi) in x.iter_mut().zip(y.iter_mut()) {
        let t = c * *xi + s * *yi;
        *yi = c * *yi - s * *xi;
        *xi = t;
    }
}

/// Rotation of rows `i < k` of `m` over columns `j0..j1`.
#[inline(always)]
pub(crate) fn rot_rows(m: &mut Dm, i: usize, k: usize, j0: usize, j1: usize, c: f64, s: f64) {
    let r = m.r;
    for j in j0..j1 {
        let x = m.d[i + j * r];
        let y = m.d[k + j * r];
        m.d[i + j * r] = c * x + s * y;
        m.d[k + j * r] = c * y - s * x;
    }
}

/// Rotation of columns `j < k` of `m` over rows `i0..i1`.
#[inline(always)]
pub(crate) fn rot_cols(m: &mut Dm, j: usize, k: usize, i0: usize, i1: usize, c: f64, s: f64) {
    let (x, y) = m.two_cols_mut(j, k);
    rot(&mut x[i0..i1], &mut y[i0..i1], c, s);
}

/// LAPACK `dlarfg`: given `alpha` and `x`, returns `(beta, tau)` and overwrites `x` with `v[1..]`
/// so that `(I − tau·v·vᵀ)·[alpha; x] = [beta; 0]` with `v = [1; x]`.
///
/// Kept hand-written: `cargo bench -p ffsm-riccati --bench riccati`, rows
/// `kernel householder n=14 ours` and `kernel householder n=14 faer` (faer's
/// `linalg::householder::make_householder_in_place` on the same column), measured 24 ns against
/// faer's 55 ns at n = 14 and 41 ns against 61 ns at n = 28; callgrind counted 238 against 388
/// instructions at n = 14. faer's also fails this module's scale test: at scale `1e-310` (a
/// subnormal head, a tail norm below `f64::MIN_POSITIVE`) it returns no reflection (`beta = 0`,
/// its `tau = ∞`).
#[inline(always)]
pub(crate) fn householder(alpha: f64, x: &mut [f64]) -> (f64, f64) {
    // ‖[alpha; x]‖ with one square root when no overflow or harmful underflow can occur (the
    // ranges of `hypot`), else from the scaled norm of x (`dnrm2`) and `hypot`
    const HI: f64 = 1.0e147;
    const LO: f64 = 1.0e-147;
    let ss = x.iter().map(|v| v * v).sum::<f64>();
    let aa = alpha.abs();
    if ss > LO * LO && ss < HI * HI && aa < HI && (aa > LO || aa == 0.0) {
        let mut beta = (alpha * alpha + ss).sqrt();
        if alpha >= 0.0 {
            beta = -beta;
        }
        let tau = (beta - alpha) / beta;
        let scal = 1.0 / (alpha - beta);
        for v in x.iter_mut() {
            *v *= scal;
        }
        return (beta, tau);
    }
    householder_scaled(alpha, x)
}

/// [`householder`] outside the range of its one-square-root norm, as LAPACK `dlarfg`: the norm
/// of x by scaling with its largest entry, and, when `|beta|` is below the safe minimum,
/// `alpha` and `x` scaled up by powers of `1/safmin` until it is not (so that `1/(alpha − beta)`
/// does not overflow), `beta` scaled back at the end.
#[cold]
fn householder_scaled(mut alpha: f64, x: &mut [f64]) -> (f64, f64) {
    let scaled_norm = |x: &[f64]| {
        let m = x.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        if m == 0.0 || !m.is_finite() {
            return m;
        }
        m * x.iter().map(|v| (v / m) * (v / m)).sum::<f64>().sqrt()
    };
    let mut xnorm = scaled_norm(x);
    if xnorm == 0.0 {
        return (alpha, 0.0);
    }
    let safmin = f64::MIN_POSITIVE / f64::EPSILON;
    let mut beta = -hypot(alpha, xnorm).copysign(alpha);
    let mut knt = 0;
    while beta.abs() < safmin && knt < 20 {
        knt += 1;
        for v in x.iter_mut() {
            *v /= safmin;
        }
        beta /= safmin;
        alpha /= safmin;
    }
    if knt > 0 {
        xnorm = scaled_norm(x);
        beta = -hypot(alpha, xnorm).copysign(alpha);
    }
    let tau = (beta - alpha) / beta;
    let scal = 1.0 / (alpha - beta);
    for v in x.iter_mut() {
        *v *= scal;
    }
    for _ in 0..knt {
        beta *= safmin;
    }
    (beta, tau)
}

/// In-place lower Cholesky factor `A = L·Lᵀ` of the symmetric `l` (Golub & Van Loan §4.2) by
/// faer's `linalg::cholesky::llt::factor::cholesky_in_place` (sequential; it reads and writes the
/// lower triangle only, the strict upper triangle is left as it was, unused); `Err(j)` when
/// pivot j is not positive. faer's kernel replaced two hand-written ones (left-looking by
/// columns, and by rows for R) after `cargo bench -p ffsm-riccati --bench riccati`, rows
/// `kernel cholesky n=14 ours (rcond basis)` and `kernel cholesky n=14 ours (R)` (removed with
/// them) against `kernel cholesky n=14 faer llt (no det)` (same SPD input),
/// measured 0.52 µs (left-looking) and 0.48 µs (by rows) against faer's 0.44 µs at n = 14 and
/// 2.12 µs and 3.28 µs against 1.52 µs at n = 28; callgrind counted 6391 and 7651 instructions
/// against faer's 5007 at n = 14.
pub(crate) fn cholesky_lower_in_place(l: &mut Dm) -> Result<(), usize> {
    cholesky_lower_in_place_in(l, &mut Vec::new())
}

/// [`cholesky_lower_in_place`] with faer's scratch in `buf` (grown when it is too small for
/// the order of `l`, so that a buffer sized once by [`cholesky_scratch`] makes it allocation-free).
pub(crate) fn cholesky_lower_in_place_in(
    l: &mut Dm,
    buf: &mut Vec<MaybeUninit<u8>>,
) -> Result<(), usize> {
    let bytes = cholesky_in_place_scratch::<f64>(l.r, Par::Seq, Default::default())
        .unaligned_bytes_required();
    if buf.len() < bytes {
        buf.resize(bytes, MaybeUninit::uninit());
    }
    cholesky_in_place(
        l.view_mut(),
        LltRegularization::default(),
        Par::Seq,
        MemStack::new(buf),
        Default::default(),
    )
    .map(|_| ())
    .map_err(|LltError::NonPositivePivot { index }| index)
}

/// A scratch buffer for [`cholesky_lower_in_place_in`] on orders up to `n` (empty, allocating
/// nothing, for `n = 0`).
pub(crate) fn cholesky_scratch(n: usize) -> Vec<MaybeUninit<u8>> {
    if n == 0 {
        return Vec::new();
    }
    let bytes = cholesky_in_place_scratch::<f64>(n, Par::Seq, Default::default())
        .unaligned_bytes_required();
    vec![MaybeUninit::uninit(); bytes]
}

/// `X ← X·L⁻ᵀ` for lower triangular `L` (m×m; X n×m), as `Xᵀ ← L⁻¹·Xᵀ` by faer's
/// `linalg::triangular_solve::solve_lower_triangular_in_place` (sequential; BLAS `dtrsm`, side
/// right, lower, transposed), reading the lower triangle of `l` only. faer's kernel replaced a
/// hand-written column-oriented substitution after `cargo bench -p ffsm-riccati --bench riccati`,
/// rows `kernel trsm n=14 ours` (removed with it) and `kernel trsm n=14 faer lower_triangular`
/// (same L and X),
/// measured 0.58 µs against faer's 0.39 µs at n = 14 and 2.94 µs against 1.57 µs at n = 28;
/// callgrind counted 10067 instructions against faer's 4732 at n = 14.
pub(crate) fn solve_right_lower_t(x: &mut Dm, l: &Dm) {
    solve_lower_triangular_in_place(l.view(), x.view_mut().transpose_mut(), Par::Seq);
}

/// Applies the reflector `I − tau·v·vᵀ` (v of length 3, v\[0\] = 1 implied by caller) from the
/// left to rows `i..i+3` of `m`, columns `j0..j1`.
#[inline(always)]
pub(crate) fn refl3_left(m: &mut Dm, v: &[f64; 3], tau: f64, i: usize, j0: usize, j1: usize) {
    let r = m.r;
    for j in j0..j1 {
        let c = &mut m.d[j * r + i..j * r + i + 3];
        let s = tau * (v[0] * c[0] + v[1] * c[1] + v[2] * c[2]);
        c[0] -= s * v[0];
        c[1] -= s * v[1];
        c[2] -= s * v[2];
    }
}

/// Applies the reflector `I − tau·v·vᵀ` (length 3) from the right to columns `j..j+3` of `m`,
/// rows `i0..i1`.
#[inline(always)]
pub(crate) fn refl3_right(m: &mut Dm, v: &[f64; 3], tau: f64, j: usize, i0: usize, i1: usize) {
    let r = m.r;
    let (a, rest) = m.d[j * r..(j + 3) * r].split_at_mut(r);
    let (b, c) = rest.split_at_mut(r);
    let (a, b, c) = (&mut a[i0..i1], &mut b[i0..i1], &mut c[i0..i1]);
    for ((x, y), z) in a.iter_mut().zip(b.iter_mut()).zip(c.iter_mut()) {
        let s = tau * (v[0] * *x + v[1] * *y + v[2] * *z);
        *x -= s * v[0];
        *y -= s * v[1];
        *z -= s * v[2];
    }
}

/// Solves the small dense system `M·x = b` (size ≤ 4, column-major `m`) by Gaussian elimination
/// with complete pivoting. Returns `None` if a pivot is below `smin`.
pub(crate) fn solve_small(m: &mut [f64; 16], b: &mut [f64; 4], k: usize, smin: f64) -> Option<()> {
    let lu = SmallLu::factor(*m, k, smin)?;
    lu.solve(b);
    Some(())
}

/// LU factorization with complete pivoting `P·M·Q = L·U` of a matrix of order `k ≤ 4` (the
/// diagonal-block systems of LAPACK `dlasy2`), stored so that it can be reused for many
/// right-hand sides.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct SmallLu {
    /// `L` (unit, below the diagonal) and `U`, column-major with leading dimension 4.
    m: [f64; 16],
    /// Row interchanged with row `p` at step `p`.
    rows: [u8; 4],
    /// Column permutation: unknown `p` of the permuted system is `x[cols[p]]`.
    cols: [u8; 4],
    /// Order.
    k: u8,
}

impl SmallLu {
    /// Factors the leading `k×k` part of `m`; `None` if a pivot is not above `smin`.
    pub fn factor(m: [f64; 16], k: usize, smin: f64) -> Option<Self> {
        // one fully unrolled kernel per order
        match k {
            1 => Self::factor_k::<1>(m, smin),
            2 => Self::factor_k::<2>(m, smin),
            3 => Self::factor_k::<3>(m, smin),
            _ => Self::factor_k::<4>(m, smin),
        }
    }

    #[inline(always)]
    fn factor_k<const K: usize>(mut m: [f64; 16], smin: f64) -> Option<Self> {
        let mut rows = [0u8, 1, 2, 3];
        let mut cols = [0u8, 1, 2, 3];
        for p in 0..K {
            let (mut pi, mut pj, mut best) = (p, p, -1.0);
            for j in p..K {
                for i in p..K {
                    let v = m[i + 4 * j].abs();
                    if v > best {
                        best = v;
                        pi = i;
                        pj = j;
                    }
                }
            }
            if !(best > smin) {
                return None;
            }
            rows[p] = pi as u8;
            if pi != p {
                for j in 0..K {
                    m.swap(p + 4 * j, pi + 4 * j);
                }
            }
            if pj != p {
                for i in 0..K {
                    m.swap(i + 4 * p, i + 4 * pj);
                }
                cols.swap(p, pj);
            }
            let piv = m[p + 4 * p];
            for i in (p + 1)..K {
                let l = m[i + 4 * p] / piv;
                m[i + 4 * p] = l;
                for j in (p + 1)..K {
                    m[i + 4 * j] -= l * m[p + 4 * j];
                }
            }
        }
        Some(Self {
            m,
            rows,
            cols,
            k: K as u8,
        })
    }

    /// Solves `M·x = b` in place.
    #[inline]
    pub fn solve(&self, b: &mut [f64; 4]) {
        // one fully unrolled kernel per order
        match self.k {
            1 => self.solve_k::<1>(b),
            2 => self.solve_k::<2>(b),
            3 => self.solve_k::<3>(b),
            _ => self.solve_k::<4>(b),
        }
    }

    #[inline(always)]
    fn solve_k<const K: usize>(&self, b: &mut [f64; 4]) {
        let m = &self.m;
        // the factorization swapped whole rows (stored multipliers included, as LAPACK
        // `dgetc2`), so all interchanges come first
        let mut y = *b;
        for p in 0..K {
            y.swap(p, self.rows[p] as usize);
        }
        for p in 0..K {
            for i in (p + 1)..K {
                y[i] -= m[i + 4 * p] * y[p];
            }
        }
        for p in (0..K).rev() {
            for j in (p + 1)..K {
                y[p] -= m[p + 4 * j] * y[j];
            }
            y[p] /= m[p + 4 * p];
        }
        for p in 0..K {
            b[self.cols[p] as usize] = y[p];
        }
    }
}

/// In-place LU factorization with partial pivoting `P·A = L·U` (LAPACK `dgetf2`, right-looking,
/// column-oriented so that every inner loop runs over a contiguous column). `piv[k]` is the row
/// swapped with row `k` at step `k`. Returns `false` on an exactly zero pivot. Stays
/// hand-written: `cargo bench -p ffsm-riccati --bench riccati`, rows `kernel lu n=14 ours` and
/// `kernel lu n=14 faer partial_pivoting` (faer's `lu_in_place`, sequential, same input),
/// measured 0.69 µs against faer's 1.14 µs at n = 14 and 3.59 µs against 3.60 µs at n = 28.
pub(crate) fn lu_factor(a: &mut Dm, piv: &mut [usize]) -> bool {
    let n = a.r;
    debug_assert!(a.c == n && piv.len() >= n);
    for k in 0..n {
        let col = a.col(k);
        let (mut p, mut best) = (k, 0.0f64);
        for (i, v) in col.iter().enumerate().skip(k) {
            if v.abs() > best {
                best = v.abs();
                p = i;
            }
        }
        piv[k] = p;
        if best == 0.0 {
            return false;
        }
        if p != k {
            for j in 0..n {
                a.d.swap(k + j * n, p + j * n);
            }
        }
        let (lo, hi) = a.d.split_at_mut((k + 1) * n);
        let ck = &mut lo[k * n..];
        let inv = 1.0 / ck[k];
        for v in &mut ck[k + 1..n] {
            *v *= inv;
        }
        let lk = &ck[k + 1..n];
        for cj in hi.chunks_exact_mut(n) {
            let f = cj[k];
            if f != 0.0 {
                for (x, l) in cj[k + 1..].iter_mut().zip(lk) {
                    *x -= f * l;
                }
            }
        }
    }
    true
}

/// Layout `(off, ld)` of the augmented rows of an n×n system with `r` right-hand sides for
/// [`solve_rows`]: the right-hand sides start at `off = n` rounded up to a multiple of 4 and the
/// rows are `ld = off + r` rounded up to a multiple of 4 long, so that every row update runs over
/// whole 4-lane chunks.
pub(crate) fn row_layout(n: usize, r: usize) -> (usize, usize) {
    let off = n.next_multiple_of(4);
    (off, off + r.next_multiple_of(4))
}

/// Solves `M·X = B` by Gaussian elimination with partial pivoting on the augmented system stored
/// by rows (LAPACK `dgesv`: `P·M = L·U`, forward elimination of the right-hand sides with the
/// factorization, back substitution with `U`). `aug` is column-major `ld × n` ([`row_layout`])
/// with column `i` holding augmented row `i`: `M[i, 0..n]`, zeros up to `off`, `B[i, ..]` from
/// `off`, zeros up to `ld`. Every update is then a contiguous row operation over whole 4-lane
/// chunks (the elimination at step k starts at column `k + 1` rounded down to a multiple of 4:
/// the columns `≤ k` it also touches are not read again), which vectorizes for the small orders
/// here (a column-oriented triangular solve runs over columns of length ≤ n). The pivot steps
/// go in pairs: the second pivot is chosen from column `k + 1` as the first step leaves it
/// (computed entry by entry, as that step would), and the rows below both pivots get the two
/// updates in one pass — the same operations in the same order as one step at a time, so the
/// result is identical, with half the passes over the rows. The back substitution keeps up to
/// four vectors of a right-hand-side row in registers over the whole sum `Σ_{j>i} u_ij·X[j]`
/// (in the order of a row-by-row update, again the same result) instead of updating the row in
/// memory once per `j`. On return column
/// `i` holds `X[i, ..]` from entry `off` on, so the block below row `off` is `Xᵀ` column-major
/// with leading dimension `ld`. Returns the smallest and largest `|u_kk|`, or `None` on an
/// exactly zero pivot.
///
/// Kept hand-written: `cargo bench -p ffsm-riccati --bench riccati`, rows
/// `kernel solve n=14 ours solve_rows` and `kernel solve n=14 faer lu + solve` (faer's
/// `lu_in_place` and `linalg::lu::partial_pivoting::solve::solve_in_place`, sequential, same
/// system with n right-hand sides), measured 1.17 µs against faer's 2.45 µs at n = 14 and
/// 5.79 µs against 8.05 µs at n = 28; callgrind counted 19427 against 27199 instructions at
/// n = 14.
pub(crate) fn solve_rows(aug: &mut [f64], ld: usize, n: usize, off: usize) -> Option<(f64, f64)> {
    debug_assert!(aug.len() >= ld * n && ld >= off && off >= n);
    debug_assert!(off.is_multiple_of(4) && ld.is_multiple_of(4));
    pulp::Arch::new().dispatch(SolveRows { aug, ld, n, off })
}

/// [`solve_rows`] as a [`pulp::WithSimd`] operation: the kernel is inlined into pulp's
/// target-feature entry point, so its row updates compile to AVX2/FMA-width vectors.
struct SolveRows<'a> {
    aug: &'a mut [f64],
    ld: usize,
    n: usize,
    off: usize,
}

impl pulp::WithSimd for SolveRows<'_> {
    type Output = Option<(f64, f64)>;

    #[inline(always)]
    fn with_simd<S: pulp::Simd>(self, _simd: S) -> Self::Output {
        // fused multiply-adds wherever the instruction set has them (not on the scalar fallback,
        // where `mul_add` would be a library call)
        if S::IS_SCALAR {
            solve_rows_kernel::<S, false>(_simd, self.aug, self.ld, self.n, self.off)
        } else {
            solve_rows_kernel::<S, true>(_simd, self.aug, self.ld, self.n, self.off)
        }
    }
}

/// `x − l·u`, fused when `FUSED`.
#[inline(always)]
fn sub_mul<const FUSED: bool>(x: f64, l: f64, u: f64) -> f64 {
    if FUSED { (-l).mul_add(u, x) } else { x - l * u }
}

/// `x ← x − l·u` over whole 4-lane chunks (equal lengths, multiples of 4).
#[inline(always)]
fn axpy_neg4<const FUSED: bool>(x: &mut [f64], l: f64, u: &[f64]) {
    for (xi, ui) in x.iter_mut().zip(u) {
        *xi = sub_mul::<FUSED>(*xi, l, *ui);
    }
}

/// `x ← (x − l0·u0) − l1·u1`: two row updates of the elimination in one pass over `x`, with the
/// rounding of two separate passes.
#[inline(always)]
fn axpy2_neg<const FUSED: bool>(x: &mut [f64], l0: f64, u0: &[f64], l1: f64, u1: &[f64]) {
    for ((xi, a), b) in x.iter_mut().zip(u0).zip(u1) {
        *xi = sub_mul::<FUSED>(sub_mul::<FUSED>(*xi, l0, *a), l1, *b);
    }
}

/// `W` vectors of a right-hand-side row: `y ← (y − Σ_j u_j·x_j)·inv` over the rows `x_j` below
/// (vectors `g..g + W` of their right-hand sides), in registers.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn back_group<S: pulp::Simd, const FUSED: bool, const W: usize>(
    simd: S,
    y: &mut [S::f64s],
    u: &[f64],
    below: &[f64],
    ld: usize,
    off: usize,
    g: usize,
    inv: S::f64s,
) {
    let mut acc: [S::f64s; W] = std::array::from_fn(|l| y[l]);
    for (rj, &uj) in below.chunks_exact(ld).zip(u) {
        let (xj, _) = S::as_simd_f64s(&rj[off..]);
        let xj = &xj[g..g + W];
        let nu = simd.splat_f64s(-uj);
        for (a, &x) in acc.iter_mut().zip(xj) {
            *a = if FUSED {
                simd.mul_add_f64s(nu, x, *a)
            } else {
                simd.add_f64s(*a, simd.mul_f64s(nu, x))
            };
        }
    }
    for (o, a) in y.iter_mut().zip(acc) {
        *o = simd.mul_f64s(a, inv);
    }
}

#[inline(always)]
fn solve_rows_kernel<S: pulp::Simd, const FUSED: bool>(
    simd: S,
    aug: &mut [f64],
    ld: usize,
    n: usize,
    off: usize,
) -> Option<(f64, f64)> {
    let aug = &mut aug[..ld * n];
    let (mut lo, mut hi) = (f64::INFINITY, 0.0f64);
    let pivot = |aug: &[f64], k: usize, col: usize| -> (usize, f64) {
        let (mut p, mut best) = (k, 0.0f64);
        for i in k..n {
            let v = aug[col + i * ld].abs();
            if v > best {
                best = v;
                p = i;
            }
        }
        (p, best)
    };
    let mut k = 0;
    while k < n {
        let (p, best) = pivot(aug, k, k);
        if best == 0.0 {
            return None;
        }
        lo = lo.min(best);
        hi = hi.max(best);
        if p != k {
            let (a, b) = aug.split_at_mut(p * ld);
            a[k * ld + k..(k + 1) * ld].swap_with_slice(&mut b[k..ld]);
        }
        if k + 1 == n {
            break;
        }
        let inv0 = 1.0 / aug[k * ld + k];
        let ukk1 = aug[k * ld + k + 1];
        // column k + 1 after the elimination with pivot k: the second pivot
        let (mut p2, mut best2) = (k + 1, 0.0f64);
        for i in (k + 1)..n {
            let l = aug[k + i * ld] * inv0;
            let w = if l != 0.0 {
                sub_mul::<FUSED>(aug[k + 1 + i * ld], l, ukk1)
            } else {
                aug[k + 1 + i * ld]
            };
            if w.abs() > best2 {
                best2 = w.abs();
                p2 = i;
            }
        }
        if p2 != k + 1 {
            let (a, b) = aug.split_at_mut(p2 * ld);
            a[(k + 1) * ld + k..(k + 2) * ld].swap_with_slice(&mut b[k..ld]);
        }
        // row k + 1 with pivot k
        let c0 = (k + 1) & !3;
        {
            let (head, tail) = aug.split_at_mut((k + 1) * ld);
            let rk = &head[k * ld..];
            let r1 = &mut tail[..ld];
            let l = r1[k] * inv0;
            if l != 0.0 {
                axpy_neg4::<FUSED>(&mut r1[c0..], l, &rk[c0..]);
            }
        }
        if best2 == 0.0 {
            return None;
        }
        lo = lo.min(best2);
        hi = hi.max(best2);
        let (head, tail) = aug.split_at_mut((k + 2) * ld);
        let (rk, r1) = head[k * ld..].split_at(ld);
        let inv1 = 1.0 / r1[k + 1];
        let c1 = (k + 2) & !3;
        let (u0, u1) = (&rk[c1..], &r1[c1..]);
        for ri in tail[..(n - k - 2) * ld].chunks_exact_mut(ld) {
            let l0 = ri[k] * inv0;
            let w = if l0 != 0.0 {
                sub_mul::<FUSED>(ri[k + 1], l0, rk[k + 1])
            } else {
                ri[k + 1]
            };
            let l1 = w * inv1;
            if l0 != 0.0 && l1 != 0.0 {
                axpy2_neg::<FUSED>(&mut ri[c1..], l0, u0, l1, u1);
            } else if l0 != 0.0 {
                axpy_neg4::<FUSED>(&mut ri[c1..], l0, u0);
            } else if l1 != 0.0 {
                axpy_neg4::<FUSED>(&mut ri[c1..], l1, u1);
            }
        }
        k += 2;
    }
    // back substitution, rows from the last: X[i] = (Y[i] − Σ_{j>i} u_ij·X[j]) / u_ii, the
    // right-hand side of row i in groups of up to four vectors held in registers over the sum
    for i in (0..n).rev() {
        let (head, tail) = aug.split_at_mut((i + 1) * ld);
        let (ui, yi) = head[i * ld..(i + 1) * ld].split_at_mut(off);
        let ui = &ui[..n];
        let inv_s = 1.0 / ui[i];
        let inv = simd.splat_f64s(inv_s);
        let below = &tail[..(n - i - 1) * ld];
        let rhs = yi.len();
        let (yv, ytail) = S::as_mut_simd_f64s(yi);
        // entries past the last whole vector (none with 4-lane vectors: the rows are multiples of
        // 4 long), one at a time in the same order
        let t0 = rhs - ytail.len();
        for (t, y) in ytail.iter_mut().enumerate() {
            let mut acc = *y;
            for (rj, &uj) in below.chunks_exact(ld).zip(&ui[i + 1..]) {
                acc = sub_mul::<FUSED>(acc, uj, rj[off + t0 + t]);
            }
            *y = acc * inv_s;
        }
        let nv = yv.len();
        let mut g = 0;
        while g < nv {
            let w = (nv - g).min(4);
            // one const-generic instance per group width
            macro_rules! group {
                ($w:literal) => {
                    back_group::<S, FUSED, $w>(
                        simd,
                        &mut yv[g..g + $w],
                        &ui[i + 1..],
                        below,
                        ld,
                        off,
                        g,
                        inv,
                    )
                };
            }
            match w {
                4 => group!(4),
                3 => group!(3),
                2 => group!(2),
                _ => group!(1),
            }
            g += w;
        }
    }
    Some((lo, hi))
}

/// The (nk·nl)×(nk·nl) matrix of the diagonal-block system `op(S_kk)·X + X·T_ll` (`op(S) = Sᵀ`
/// when `trans_s`), acting on `vec X` (column-major, `X` nk×nl), entry (i, j) at `i + 4j`:
/// the small Kronecker system `I ⊗ op(S_kk) + T_llᵀ ⊗ I` that LAPACK `dlasy2` solves.
pub(crate) fn block_system(
    s: &Dm,
    (k, nk): (usize, usize),
    t: &Dm,
    (l, nl): (usize, usize),
    trans_s: bool,
) -> [f64; 16] {
    let mut mm = [0.0f64; 16];
    for q in 0..nl {
        for p in 0..nk {
            let row = p + nk * q;
            for r in 0..nk {
                mm[row + 4 * (r + nk * q)] += if trans_s {
                    s[(k + r, k + p)]
                } else {
                    s[(k + p, k + r)]
                };
            }
            for ss in 0..nl {
                mm[row + 4 * (p + nk * ss)] += t[(l + ss, l + q)];
            }
        }
    }
    mm
}

/// Inner product with four accumulators (the reduction is latency-bound otherwise).
#[inline(always)]
pub(crate) fn dot(a: &[f64], b: &[f64]) -> f64 {
    // four accumulators so that the reduction vectorizes
    let mut acc = [0.0f64; 4];
    let ca = a.chunks_exact(4);
    let cb = b.chunks_exact(4);
    let (ra, rb) = (ca.remainder(), cb.remainder());
    for (x, y) in ca.zip(cb) {
        acc[0] += x[0] * y[0];
        acc[1] += x[1] * y[1];
        acc[2] += x[2] * y[2];
        acc[3] += x[3] * y[3];
    }
    let mut s = (acc[0] + acc[1]) + (acc[2] + acc[3]);
    for (x, y) in ra.iter().zip(rb) {
        s += x * y;
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A reproducible pseudo-random entry in [−1, 1).
    fn rnd(s: &mut u64) -> f64 {
        *s ^= *s << 13;
        *s ^= *s >> 7;
        *s ^= *s << 17;
        (*s % 20_000) as f64 / 10_000.0 - 1.0
    }

    /// `solve_rows` (two pivot steps per pass) against the system it solves: the residual of
    /// `M·X = B` relative to `‖M‖·‖X‖`, for odd and even orders, right-hand-side counts that
    /// are and are not multiples of 4, and matrices whose leading entries are zero (so that
    /// every step pivots) or tiny.
    #[test]
    fn solve_rows_solves_with_partial_pivoting() {
        let mut seed = 0x9e37_79b9_7f4a_7c15u64;
        for n in 1..=19 {
            for r in [1, 3, 4, 7, 28] {
                for variant in 0..3 {
                    if variant == 1 && n == 1 {
                        continue; // [0] is singular
                    }
                    let mut m = Dm::zeros(n, n);
                    for v in m.d.iter_mut() {
                        *v = rnd(&mut seed);
                    }
                    if variant == 1 {
                        // zero diagonal: the first pivot of every pair must come from below
                        for i in 0..n {
                            m[(i, i)] = 0.0;
                        }
                    } else if variant == 2 {
                        for i in 0..n {
                            m[(i, i)] *= 1e-12;
                        }
                    }
                    let mut b = Dm::zeros(n, r);
                    for v in b.d.iter_mut() {
                        *v = rnd(&mut seed);
                    }
                    let (off, ld) = row_layout(n, r);
                    let mut aug0 = vec![0.0; ld * n];
                    for i in 0..n {
                        for j in 0..n {
                            aug0[j + i * ld] = m[(i, j)];
                        }
                        for j in 0..r {
                            aug0[off + j + i * ld] = b[(i, j)];
                        }
                    }
                    // the dispatched kernel, the scalar fallback (no fused multiply-adds) and
                    // 8-lane vectors (emulated), whose rows end in a partial vector
                    for kind in 0..3 {
                        let scalar = kind > 0;
                        let mut aug = aug0.clone();
                        let op = SolveRows {
                            aug: &mut aug,
                            ld,
                            n,
                            off,
                        };
                        let solved = {
                            use pulp::WithSimd;
                            match kind {
                                0 => solve_rows(op.aug, ld, n, off),
                                1 => op.with_simd(pulp::Scalar::new()),
                                _ => op.with_simd(pulp::Scalar512b),
                            }
                        };
                        if solved.is_none() {
                            // only an exactly singular M may refuse; these are not
                            panic!("n = {n}, r = {r}, variant {variant}: refused");
                        }
                        let x = |i: usize, j: usize| aug[off + j + i * ld];
                        let (mut res, mut xn) = (0.0f64, 0.0f64);
                        for j in 0..r {
                            for i in 0..n {
                                let mx: f64 = (0..n).map(|k| m[(i, k)] * x(k, j)).sum();
                                res = res.max((mx - b[(i, j)]).abs());
                                xn = xn.max(x(i, j).abs());
                            }
                        }
                        let mn = m.max_abs() * n as f64;
                        assert!(
                            res <= 1e3 * n as f64 * f64::EPSILON * (mn * xn + b.max_abs()),
                            "n = {n}, r = {r}, variant {variant}, scalar {scalar}: residual {res:e}"
                        );
                    }
                }
            }
        }
        // an exactly zero column refuses, at the first and at the second step of a pair
        for zero_col in [0, 1] {
            let n = 4;
            let (off, ld) = row_layout(n, 1);
            let mut aug = vec![0.0; ld * n];
            for i in 0..n {
                for j in 0..n {
                    aug[j + i * ld] = if j == zero_col { 0.0 } else { rnd(&mut seed) };
                }
                aug[off + i * ld] = 1.0;
            }
            assert!(solve_rows(&mut aug, ld, n, off).is_none());
        }
    }

    /// `householder` maps `[alpha; x]` to `[beta; 0]` with `|beta| = ‖[alpha; x]‖`, in the
    /// one-square-root range and at scales where it must go through the scaled path (squares
    /// that overflow or underflow, subnormal entries).
    #[test]
    fn householder_reflects_onto_the_first_axis_at_every_scale() {
        for scale in [1.0, 1e-160, 1e-200, 1e160, 1e200, 1e-310] {
            for (alpha, x0) in [
                (3.0, vec![4.0, 12.0]),
                (-3.0, vec![4.0]),
                (0.0, vec![1.0, -2.0, 2.0]),
                (1e-3, vec![1.0, 1e-3]),
            ] {
                let alpha = alpha * scale;
                let x0: Vec<f64> = x0.iter().map(|v| v * scale).collect();
                let mut x = x0.clone();
                let (beta, tau) = householder(alpha, &mut x);
                let norm = x0
                    .iter()
                    .chain(std::iter::once(&alpha))
                    .map(|v| (v / scale).powi(2))
                    .sum::<f64>()
                    .sqrt()
                    * scale;
                // subnormal inputs and results carry fewer digits
                let tol = if scale < 1e-300 { 1e-11 } else { 1e-14 };
                assert!(
                    approx::relative_eq!(beta.abs(), norm, epsilon = 0.0, max_relative = tol),
                    "scale {scale:e}: |beta| {beta:e} vs {norm:e}"
                );
                // H·[alpha; x0] with v = [1; x], evaluated on the inputs divided by the scale
                let (a1, n1) = (alpha / scale, norm / scale);
                let x1: Vec<f64> = x0.iter().map(|v| v / scale).collect();
                let vx = a1 + x1.iter().zip(&x).map(|(a, b)| a * b).sum::<f64>();
                let first = a1 - tau * vx;
                approx::assert_abs_diff_eq!(first, beta / scale, epsilon = tol * n1);
                for (a, v) in x1.iter().zip(&x) {
                    approx::assert_abs_diff_eq!(*a, tau * vx * v, epsilon = tol * n1);
                }
            }
        }
    }
}
