//! Structure-preserving doubling algorithm (SDA) for the CARE `AᵀX + XA − XGX + Q = 0`
//! (Chu, Fan & Lin 2005; Huang, Li & Lin 2018, *Structure-Preserving Doubling Algorithms for
//! Nonlinear Matrix Equations*, ch. 4): a Cayley transform with parameter `γ > 0` turns the
//! Hamiltonian into a symplectic pencil in standard form, whose doubling iteration works on
//! n×n matrices only and converges quadratically to the stabilizing solution.

use faer::Par;
use faer::dyn_stack::{MemBuffer, MemStack};
use faer::linalg::cholesky::llt::factor::{
    LltRegularization, cholesky_in_place, cholesky_in_place_scratch,
};

use crate::dense::{
    Dm, block, block_mut, gemm, gemm_view, lu_factor, row_layout, solve_right_lower_t, solve_rows,
    sum_abs, transpose_into, transpose_into_finite,
};

/// Why the doubling iteration gave up (the caller then falls back to the Schur method).
#[derive(Clone, Debug, PartialEq)]
pub(crate) enum SdaFailure {
    /// The Hamiltonian is exactly singular (an eigenvalue at 0, i.e. on the imaginary axis).
    SingularHamiltonian,
    /// `A − γI`, `W_γ` or `I + G_kH_k` had an exactly zero LU pivot, or pivots spanning more
    /// than `1/(n·eps)` (numerically singular).
    Singular(&'static str),
    /// A non-finite entry appeared.
    NonFinite(usize),
    /// No convergence in the iteration budget.
    NoConvergence {
        /// Iterations done.
        iterations: usize,
        /// Last relative change of `H_k`.
        change: f64,
    },
}

impl std::fmt::Display for SdaFailure {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::SingularHamiltonian => write!(f, "the Hamiltonian is singular"),
            Self::Singular(what) => write!(f, "{what} is numerically singular"),
            Self::NonFinite(k) => write!(f, "non-finite iterate at doubling step {k}"),
            Self::NoConvergence { iterations, change } => write!(
                f,
                "no convergence after {iterations} doubling steps (relative change {change:e})"
            ),
        }
    }
}

/// Result of [`sda`].
pub(crate) struct SdaOut {
    /// The (symmetrized) limit `H_∞ = X`.
    pub x: Dm,
    /// Doubling steps done.
    pub iterations: usize,
    /// The Cayley parameter `γ`: the geometric mean of the moduli of the closed-loop
    /// eigenvalues (`|det H|^{1/(2n)} = |det(A − GX)|^{1/n}`), reused by the Newton refinement's
    /// Smith iteration on the same closed loop.
    pub gamma: f64,
}

/// Predicted relative error at which [`sda`] stops when a Newton–Kleinman step follows: one
/// Newton step takes an error `e` to `O(e²)`, far below rounding from here.
const REFINED_TAIL: f64 = 1e-10;

/// Reusable buffers of the doubling iteration (held by the caller's `CareWorkspace`).
#[derive(Clone, Debug)]
pub(crate) struct SdaBuffers {
    a: Dm,
    /// `A_kᵀ`, explicit, so that every product has a column-major left factor.
    at: Dm,
    g: Dm,
    h: Dm,
    an: Dm,
    atn: Dm,
    gn: Dm,
    hn: Dm,
    y: Dm,
    v: Dm,
    /// The augmented rows `[I + G_kH_k | A_k | G_k]` of the step's linear system (column `i` is
    /// row `i`, [`row_layout`] with 2n right-hand sides), as [`solve_rows`] takes them; before
    /// the iteration its prefix holds the rows of the n×n systems of the initial pencil
    /// ([`row_layout`] with n right-hand sides, a shorter stride).
    aug: Vec<f64>,
    /// Scratch of the Cholesky factorizations of the Cayley parameter.
    chol: CholScratch,
}

impl SdaBuffers {
    /// Buffers for order `n`.
    pub(crate) fn new(n: usize) -> Self {
        Self {
            a: Dm::zeros(n, n),
            at: Dm::zeros(n, n),
            g: Dm::zeros(n, n),
            h: Dm::zeros(n, n),
            an: Dm::zeros(n, n),
            atn: Dm::zeros(n, n),
            gn: Dm::zeros(n, n),
            hn: Dm::zeros(n, n),
            y: Dm::zeros(n, n),
            v: Dm::zeros(n, n),
            aug: vec![0.0; row_layout(n, 2 * n).1 * n],
            chol: CholScratch::new(n),
        }
    }

    /// The ten n×n matrices and the augmented rows, which the
    /// Newton–Kleinman phase borrows once the doubling is done (see `CareWorkspace`): every one
    /// of them is written before it is read, here and there.
    pub(crate) fn shared(&mut self) -> ([&mut Dm; 10], &mut Vec<f64>) {
        (
            [
                &mut self.a,
                &mut self.at,
                &mut self.g,
                &mut self.h,
                &mut self.an,
                &mut self.atn,
                &mut self.gn,
                &mut self.hn,
                &mut self.y,
                &mut self.v,
            ],
            &mut self.aug,
        )
    }

    /// Makes the augmented rows ready for systems with `r` right-hand sides (`r = n` for the
    /// initial pencil, `2n` for the iteration) whatever wrote them last (an earlier [`sda`], the
    /// other layout, the Newton phase that borrowed them): every non-padding entry is written
    /// before it is read, so only the zero padding of the rows ([`row_layout`]) is cleared.
    fn reset_padding(&mut self, r: usize) {
        let n = self.a.r;
        let (off, ld) = row_layout(n, r);
        for row in self.aug[..ld * n].chunks_exact_mut(ld) {
            row[n..off].fill(0.0);
            row[off + r..].fill(0.0);
        }
    }
}

/// `false` when the LU pivots `|u_kk|` (smallest `lo`, largest `hi`) span more than `1/(n·eps)`
/// (numerically singular).
fn pivots_ok((lo, hi): (f64, f64), n: usize) -> bool {
    lo > hi * n as f64 * f64::EPSILON
}

/// Cayley parameter `γ = |det H|^{1/(2n)}`, the geometric mean of the moduli of the Hamiltonian's
/// eigenvalues (the eigenvalues come in pairs `±λ`). It centres the Cayley map
/// `λ ↦ (λ + γ)/(λ − γ)` on the spectrum, the choice that keeps the slowest contraction factor
/// small when the eigenvalue moduli spread over decades (as for the determinant scaling of the
/// sign function, Byers 1987). `None` if `H` is singular.
///
/// When `Q` is numerically positive definite the determinant comes from n×n factorizations:
/// moving the block row `[−Q, −Aᵀ]` up and eliminating with `−Q` gives
/// `|det H| = det Q · det(G + A·Q⁻¹·Aᵀ)`, with `Q = L·Lᵀ` and `G + (L⁻¹Aᵀ)ᵀ(L⁻¹Aᵀ)` both by
/// Cholesky (a third of the work of the 2n×2n LU). Otherwise, or when that Cholesky fails, the
/// LU of the 2n×2n Hamiltonian decides.
fn cayley_gamma(a: &Dm, g: &Dm, q: &Dm, scratch: &mut CholScratch) -> Option<f64> {
    let n = a.r;
    if let Some(logdet) = logdet_hamiltonian_q_definite(a, g, q, scratch) {
        let gamma = (logdet / (2 * n) as f64).exp();
        if gamma.is_finite() && gamma > 0.0 {
            return Some(gamma);
        }
    }
    let n2 = 2 * n;
    let mut h = Dm::zeros(n2, n2);
    for j in 0..n {
        for i in 0..n {
            h[(i, j)] = a[(i, j)];
            h[(i, j + n)] = -g[(i, j)];
            h[(i + n, j)] = -q[(i, j)];
            h[(i + n, j + n)] = -a[(j, i)];
        }
    }
    let mut piv = vec![0; n2];
    if !lu_factor(&mut h, &mut piv) {
        return None;
    }
    let logdet: f64 = (0..n2).map(|k| h[(k, k)].abs().ln()).sum();
    let gamma = (logdet / n2 as f64).exp();
    (gamma.is_finite() && gamma > 0.0).then_some(gamma)
}

/// The scratch of faer's Cholesky factorization for order `n`, owned by the workspace so that a
/// factorization allocates nothing.
pub(crate) struct CholScratch {
    n: usize,
    mem: MemBuffer,
}

impl CholScratch {
    pub(crate) fn new(n: usize) -> Self {
        Self {
            n,
            mem: MemBuffer::new(cholesky_in_place_scratch::<f64>(
                n,
                Par::Seq,
                Default::default(),
            )),
        }
    }
}

impl Clone for CholScratch {
    fn clone(&self) -> Self {
        Self::new(self.n)
    }
}

impl std::fmt::Debug for CholScratch {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("CholScratch").field("n", &self.n).finish()
    }
}

/// In-place lower Cholesky factor of the symmetric `m` (faer's `linalg::cholesky::llt`,
/// sequential; it reads and writes the lower triangle only); returns `Σ ln l_kk²` = `ln det m`,
/// or `None` when a pivot `l_kk²` is not above `n·eps·max diag(m)` (not numerically positive
/// definite). faer's kernel replaced a hand-written one after
/// `cargo bench -p ffsm-riccati --bench riccati` measured them on the same SPD matrices at
/// n = 14 (0.85 µs faer, 0.84 µs hand-written) and n = 28 (1.58 µs faer, 2.22 µs hand-written).
pub(crate) fn cholesky_logdet(m: &mut Dm, scratch: &mut CholScratch) -> Option<f64> {
    let n = m.r;
    let maxdiag = (0..n).map(|k| m[(k, k)]).fold(0.0f64, f64::max);
    let thr = n as f64 * f64::EPSILON * maxdiag;
    if scratch.n != n {
        *scratch = CholScratch::new(n);
    }
    cholesky_in_place(
        m.view_mut(),
        LltRegularization::default(),
        Par::Seq,
        MemStack::new(&mut scratch.mem),
        Default::default(),
    )
    .ok()?;
    let mut logdet = 0.0;
    for k in 0..n {
        let l = m[(k, k)];
        let d = l * l;
        if !(d > thr) {
            return None;
        }
        logdet += d.ln();
    }
    Some(logdet)
}

/// `ln |det H| = ln det Q + ln det(G + A·Q⁻¹·Aᵀ)` for numerically definite `Q` and
/// `G + A·Q⁻¹·Aᵀ` (see [`cayley_gamma`]); `None` otherwise.
fn logdet_hamiltonian_q_definite(a: &Dm, g: &Dm, q: &Dm, scratch: &mut CholScratch) -> Option<f64> {
    let n = a.r;
    let mut l = q.clone();
    let ld_q = cholesky_logdet(&mut l, scratch)?;
    // Y = L⁻¹·Aᵀ, as Yᵀ = A·L⁻ᵀ (column k of Yᵀ is row k of Y)
    let mut yt = a.clone();
    solve_right_lower_t(&mut yt, &l);
    // M = G + YᵀY
    let mut m = g.clone();
    let mut y = Dm::zeros(n, n);
    transpose_into(&mut y, &yt);
    gemm(&mut m, true, yt.view(), y.view(), 1.0);
    let ld_m = cholesky_logdet(&mut m, scratch)?;
    let ld = ld_q + ld_m;
    ld.is_finite().then_some(ld)
}

/// Relative 1-norm change `‖X − Y‖₁ / ‖X‖₁`.
fn rel_change(x: &Dm, y: &Dm) -> f64 {
    let n = x.r;
    let mut num = 0.0f64;
    let mut den = 0.0f64;
    for j in 0..n {
        let (cx, cy) = (x.col(j), y.col(j));
        // four partial sums over whole 4-chunks (an index modulo 4 does not vectorize)
        let mut acc = [0.0f64; 4];
        let (qx, qy) = (cx.chunks_exact(4), cy.chunks_exact(4));
        let mut tail = 0.0;
        for (a, b) in qx.remainder().iter().zip(qy.remainder()) {
            tail += (a - b).abs();
        }
        for (a, b) in qx.zip(qy) {
            for l in 0..4 {
                acc[l] += (a[l] - b[l]).abs();
            }
        }
        num = num.max((acc[0] + acc[1]) + (acc[2] + acc[3]) + tail);
        den = den.max(sum_abs(cx));
    }
    if num == 0.0 { 0.0 } else { num / den }
}

/// SDA for `AᵀX + XA − XGX + Q = 0` (`G`, `Q` symmetric). Initial pencil (Chu, Fan & Lin 2005,
/// Huang, Li & Lin 2018 eq. 4.6): `A_γ = A − γI`, `W = A_γ + G·A_γ⁻ᵀ·Q`,
/// `A₀ = I + 2γ·W⁻¹`, `G₀ = 2γ·A_γ⁻¹·G·W⁻ᵀ`, `H₀ = 2γ·W⁻ᵀ·Q·A_γ⁻¹`; doubling step
/// `A_{k+1} = A_k(I + G_kH_k)⁻¹A_k`, `G_{k+1} = G_k + A_k(I + G_kH_k)⁻¹G_kA_kᵀ`,
/// `H_{k+1} = H_k + A_kᵀH_k(I + G_kH_k)⁻¹A_k`. Then `H_k → X` with
/// `X − H_k = A_kᵀ·X·S^{2^k}`, `S = (A_c − γI)⁻¹(A_c + γI)`, `A_c = A − GX`: quadratic
/// convergence at the rate `ρ(S)² ` per step. In the quadratic phase the relative change `c_k`
/// of `H_k` is the error of `H_{k−1}`, and the error left after step k is about `C·c_k²` with
/// `C ≈ c_k/c_{k−1}²` measured on the last two steps. Stops when `c_k ≤ 1e-6` and
/// `max(C, 1)·c_k² ≤ eps` (the neglected tail is below rounding), when `c_k ≤ 1e-9`, or when the
/// change stagnates below `1e-10`. With `refined` (a Newton–Kleinman step follows, which squares
/// the relative error) the tail test is `c_k ≤ 1e-4` and `max(C, 1)·c_k² ≤ 1e-10`
/// ([`REFINED_TAIL`]): the doubling step that would take the error from ~1e-10 to rounding is
/// left to the refinement, which the caller runs anyway.
pub(crate) fn sda(
    a: &Dm,
    g: &Dm,
    q: &Dm,
    max_iter: usize,
    refined: bool,
    b: &mut SdaBuffers,
) -> Result<SdaOut, SdaFailure> {
    let (gate, tail_tol) = if refined {
        (1e-4, REFINED_TAIL)
    } else {
        (1e-6, f64::EPSILON)
    };
    let n = a.r;
    let gamma = cayley_gamma(a, g, q, &mut b.chol).ok_or(SdaFailure::SingularHamiltonian)?;
    debug_assert_eq!(b.a.r, n, "SdaBuffers sized for another order");
    b.reset_padding(n);
    let (off, ld) = row_layout(n, n);
    let aug = &mut b.aug[..];
    // P = A_γ⁻¹G, A_γ = A − γI: rows [A_γ[i, ..], G[i, ..]] = [A_γᵀ[.., i]; G[.., i]] (G
    // symmetric); the solution rows leave Pᵀ in rows n..2n
    transpose_into(&mut b.at, a);
    for i in 0..n {
        let c = &mut aug[i * ld..(i + 1) * ld];
        c[..n].copy_from_slice(b.at.col(i));
        c[i] -= gamma;
        c[off..off + n].copy_from_slice(g.col(i));
    }
    match solve_rows(aug, ld, n, off) {
        Some(p) if pivots_ok(p, n) => {}
        _ => return Err(SdaFailure::Singular("A − γI")),
    }
    let pt = block(aug, off, n, n, ld);
    for j in 0..n {
        for (i, v) in b.v.col_mut(j).iter_mut().enumerate() {
            *v = pt[(j, i)];
        }
    }
    // Y = A_γ⁻ᵀQ: rows of [A_γᵀ | Q] are [A_γ[.., i]; Q[.., i]]; Yᵀ in rows n..2n
    for i in 0..n {
        let c = &mut aug[i * ld..(i + 1) * ld];
        c[..n].copy_from_slice(a.col(i));
        c[i] -= gamma;
        c[off..off + n].copy_from_slice(q.col(i));
    }
    match solve_rows(aug, ld, n, off) {
        Some(p) if pivots_ok(p, n) => {}
        _ => return Err(SdaFailure::Singular("A − γI")),
    }
    b.y.copy_from_faer(block(aug, off, n, n, ld));
    // W = A_γ + G·Y: its rows are the columns of Wᵀ = A_γᵀ + Yᵀ·G; with [W | I] the solution
    // rows are Zᵀ, Z = W⁻¹
    for i in 0..n {
        let c = &mut aug[i * ld..(i + 1) * ld];
        c[..n].copy_from_slice(b.at.col(i));
        c[i] -= gamma;
        c[off..].fill(0.0);
        c[off + i] = 1.0;
    }
    gemm_view(block_mut(aug, 0, n, n, ld), true, b.y.view(), g.view(), 1.0);
    match solve_rows(aug, ld, n, off) {
        Some(p) if pivots_ok(p, n) => {}
        _ => return Err(SdaFailure::Singular("W_γ = A_γ + G·A_γ⁻ᵀ·Q")),
    }
    let zt = block(aug, off, n, n, ld);
    // A₀ = I + 2γZ (as A₀ᵀ = I + 2γZᵀ)
    let tg = 2.0 * gamma;
    for j in 0..n {
        for i in 0..n {
            b.at[(i, j)] = tg * zt[(i, j)];
        }
        b.at[(j, j)] += 1.0;
    }
    transpose_into(&mut b.a, &b.at);
    // G₀ = 2γ·P·Zᵀ
    gemm(&mut b.g, false, b.v.view(), zt, tg);
    b.g.symmetrize();
    // H₀ = 2γ·Zᵀ·Q·A_γ⁻¹ = 2γ·Zᵀ·Yᵀ, symmetric
    gemm(&mut b.h, false, zt, b.y.view(), tg);
    b.h.symmetrize();
    if !(b.a.all_finite() && b.g.all_finite() && b.h.all_finite()) {
        return Err(SdaFailure::NonFinite(0));
    }

    b.reset_padding(2 * n);
    let mut prev_change = f64::INFINITY;
    for k in 1..=max_iter {
        // [T1 T2] = M⁻¹·[A_k G_k], M = I + G_k·H_k, by rows: row i of M is column i of
        // Mᵀ = I + H_k·G_k, row i of A_k column i of A_kᵀ, row i of G_k its column i
        let (off, ld) = row_layout(n, 2 * n);
        let aug = &mut b.aug[..];
        gemm_view(
            block_mut(aug, 0, n, n, ld),
            false,
            b.h.view(),
            b.g.view(),
            1.0,
        );
        for i in 0..n {
            let c = &mut aug[i * ld..(i + 1) * ld];
            c[i] += 1.0;
            c[off..off + n].copy_from_slice(b.at.col(i));
            c[off + n..off + 2 * n].copy_from_slice(b.g.col(i));
        }
        if solve_rows(aug, ld, n, off).is_none() {
            return Err(SdaFailure::Singular("I + G_k·H_k"));
        }
        let t1t = block(aug, off, n, n, ld);
        let t2t = block(aug, off + n, n, n, ld);
        // H_{k+1} = H_k + A_kᵀ·H_k·T1 = H_k + (T1ᵀ·H_k)·A_k (symmetric)
        gemm(&mut b.y, false, t1t, b.h.view(), 1.0);
        b.hn.d.copy_from_slice(&b.h.d);
        gemm(&mut b.hn, true, b.y.view(), b.a.view(), 1.0);
        let hn_finite = b.hn.symmetrize_finite();
        // G_{k+1} = G_k + A_k·T2·A_kᵀ = G_k + A_k·(T2ᵀ·A_kᵀ) (T2 = M⁻¹G_k is symmetric)
        gemm(&mut b.v, false, t2t, b.at.view(), 1.0);
        b.gn.d.copy_from_slice(&b.g.d);
        gemm(&mut b.gn, true, b.a.view(), b.v.view(), 1.0);
        let gn_finite = b.gn.symmetrize_finite();
        // A_{k+1} = A_k·T1, as A_{k+1}ᵀ = T1ᵀ·A_kᵀ
        gemm(&mut b.atn, false, t1t, b.at.view(), 1.0);
        let an_finite = transpose_into_finite(&mut b.an, &b.atn);
        if !(hn_finite && gn_finite && an_finite) {
            return Err(SdaFailure::NonFinite(k));
        }
        let change = rel_change(&b.hn, &b.h);
        std::mem::swap(&mut b.a, &mut b.an);
        std::mem::swap(&mut b.at, &mut b.atn);
        std::mem::swap(&mut b.g, &mut b.gn);
        std::mem::swap(&mut b.h, &mut b.hn);
        // quadratic convergence: the error after this step is about C·change² with C measured on
        // the last two changes (at least 1), so stop once that is below eps (or REFINED_TAIL),
        // or the change itself is below 1e-9; the caller checks the residual
        let stagnated = prev_change < 1e-10 && change >= 0.5 * prev_change;
        let tail = if change <= gate && prev_change.is_finite() && prev_change > 0.0 {
            (change / (prev_change * prev_change)).max(1.0) * change * change
        } else {
            f64::INFINITY
        };
        if change <= 1e-9 || tail <= tail_tol || stagnated {
            let x = b.h.clone();
            return Ok(SdaOut {
                x,
                iterations: k,
                gamma,
            });
        }
        prev_change = change;
    }
    Err(SdaFailure::NoConvergence {
        iterations: max_iter,
        change: prev_change,
    })
}
