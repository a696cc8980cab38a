//! Continuous-time algebraic Riccati equation `AᵀX + XA − XBR⁻¹BᵀX + Q = 0`: the
//! structure-preserving doubling algorithm (Chu, Fan & Lin 2005) with the ordered real Schur
//! method on the Hamiltonian (Laub 1979) as fallback, both after scaling and symplectic
//! balancing, and Newton–Kleinman iteration (Kleinman 1968) with the exact line search of
//! Benner & Byers (1998).

use faer::linalg::triangular_solve::solve_lower_triangular_in_place;
use faer::{Mat, MatMut, MatRef, Par};

use crate::RiccatiError;
use crate::check::{check_finite, check_finite_dm, check_shape, check_square, check_symmetric_dm};
use crate::dense::{
    Dm, cholesky_lower_in_place, cholesky_lower_in_place_in, cholesky_scratch, gemm,
    solve_right_lower_t,
};
use crate::schur::{eigenvalues, hessenberg, hqr, reorder};
use crate::sda::{SdaBuffers, sda};
use crate::smith::{SmithWork, smith};

/// Relative increment at which the squared Smith iteration of a Newton step stops: it converges
/// quadratically, so the neglected tail is then of order `1e-18` relative.
const SMITH_TOL: f64 = 1e-9;
/// [`SMITH_TOL`] for the refinement of a Schur or doubling solution: its Newton correction `N` is
/// itself of the order of the (tiny) error of `X`, and after an increment of `1e-6` relative the
/// neglected tail is `~1e-12` of `N`, far below rounding of `X`; one doubling fewer. The
/// refinement also stops the Smith iteration earlier once the predicted tail is below
/// [`REFINE_TAIL_ULPS`]`·eps·‖X‖₁` (see [`smith`]).
const SMITH_TOL_REFINE: f64 = 1e-6;
/// The Smith tail (absolute, 1-norm) accepted in a refinement step, in units of `eps·‖X‖₁`: a
/// tenth of the rounding of `X` itself.
const REFINE_TAIL_ULPS: f64 = 0.1;
/// Doubling budget of the squared Smith iteration (`ρ(A_d)^{2^60}` is zero for any `ρ < 1` not
/// within roundoff of 1).
const SMITH_MAX_ITER: usize = 60;
use crate::sylv::{
    LyapunovFactor, SchurFactor, eigenvalue_blocks, lyap_symmetric, schur_abscissa,
    schur_form_only, sylv_smin,
};

/// Options of [`care`] and [`care_warm`].
#[derive(Clone, Debug, PartialEq)]
pub struct CareOptions {
    /// Scale `X` by `s = 2^round(log₂ √(‖Q‖₁/‖G‖₁))` (equilibrating `‖Q/s‖ = ‖sG‖`, `G = BR⁻¹Bᵀ`)
    /// and balance the Hamiltonian by a symplectic diagonal similarity `diag(D, D⁻¹)` with
    /// power-of-two `D` (a `dgebal`-like sweep that keeps the Hamiltonian structure; it is a
    /// diagonal change of state coordinates, `X = s·D⁻¹·X̃·D⁻¹`). No permutations.
    pub balance: bool,
    /// Refine the Schur solution by Newton–Kleinman steps on the unscaled problem.
    pub refine: bool,
    /// Maximum number of refinement steps after the Schur method.
    pub max_refine_steps: usize,
    /// Refinement stops once the relative residual is at most `tol` (or stops decreasing).
    pub tol: f64,
    /// Hamiltonian eigenvalues with `|Re λ| ≤ imag_axis_tol·‖H‖₁` count as on the imaginary axis.
    pub imag_axis_tol: f64,
    /// Refuse when `rcond₁(U11)` is below this ([`RiccatiError::IllConditionedU11`]).
    pub min_rcond: f64,
    /// Maximum Newton–Kleinman steps of [`care_warm`].
    pub max_warm_steps: usize,
    /// [`care_warm`] accepts its Newton result when the relative residual is at most this.
    pub warm_accept_tol: f64,
    /// [`care_warm`] falls back to the Schur method when the guess is not stabilizing or Newton
    /// does not reach `warm_accept_tol`; otherwise it returns the error.
    pub warm_fallback: bool,
    /// Compute [`CareSolution::sep_estimate`]. Off by default: it needs the full real Schur form
    /// of the closed loop (the abscissa alone needs only its eigenvalues) and one Lyapunov
    /// solve, 4–6 % of a 14-state solve in `cargo xtask bench` (cf. SLICOT `SB02RD`, whose
    /// `JOB` asks for the solution and the condition estimates separately).
    pub estimate_sep: bool,
    /// Which algorithm [`care`] uses (see [`CareAlgorithm`]; default [`CareAlgorithm::Auto`]).
    pub algorithm: CareAlgorithm,
    /// Maximum doubling steps of the SDA ([`CareAlgorithm::Sda`], [`CareAlgorithm::Auto`]).
    pub sda_max_iter: usize,
    /// The SDA result (after the optional Newton refinement) is accepted only when its relative
    /// residual is at most this; otherwise [`CareAlgorithm::Auto`] falls back to the Schur method.
    pub sda_accept_tol: f64,
    /// The SDA result is accepted only when every closed-loop eigenvalue has
    /// `|Re λ| ≥ sda_min_separation·‖H‖₁` (scaled Hamiltonian). Closer to the imaginary axis the
    /// CARE is ill-conditioned and the doubling's forward error (set by the conditioning of its
    /// Cayley-transformed start) exceeds the Schur method's, while the residual stays small.
    pub sda_min_separation: f64,
    /// [`care_warm`]: decide that the closed loop of an accepted Newton–Kleinman result is
    /// Hurwitz by Lyapunov's theorem instead of its eigenvalues when that is conclusive: with
    /// `W = −(A_cᵀX + XA_c) = 2XGX − (AᵀX + XA)` from the residual's own products, `X ≻ 0` and
    /// `W ≻ 0` (Cholesky factorizations of `X − δ_X I` and `W − δ_W I`, the shifts covering the
    /// rounding of the products) prove every eigenvalue of `A_c` to satisfy
    /// `Re λ ≤ −λ_min(W)/(2λ_max(X))` (from `2 Re λ·v*Xv = −v*Wv` for an eigenvector `v`), and
    /// [`CareSolution::closed_loop_max_real`] is then that bound, `−(δ_W + 1/‖L_W⁻¹‖_F²)/(2‖X‖₁)`,
    /// not the abscissa itself. When either factorization fails (e.g. `Q` singular) the
    /// eigenvalues decide as without it. The solution is the same either way; the check costs two
    /// Cholesky factorizations and a triangular inverse instead of a Hessenberg reduction and QR
    /// sweeps. Off by default; ignored with [`CareOptions::estimate_sep`] (which needs the Schur
    /// form anyway).
    pub stability_certificate: bool,
}

/// Algorithm of [`care`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum CareAlgorithm {
    /// The structure-preserving doubling algorithm, with the Schur method as fallback: the SDA
    /// result is kept only if the doubling converged within [`CareOptions::sda_max_iter`] steps,
    /// its relative residual after refinement is at most [`CareOptions::sda_accept_tol`], the
    /// stable-subspace basis is not numerically singular, and the closed loop is stable with every
    /// eigenvalue satisfying `|Re λ| ≥ sda_min_separation·‖H‖₁` and `|Re λ| > imag_axis_tol·‖H‖₁`
    /// (the closed-loop eigenvalues are the Hamiltonian's stable ones). Otherwise the Schur method runs and decides (solution or typed error). An
    /// [`RiccatiError::IllConditionedU11`] on an accepted SDA result is returned as is.
    #[default]
    Auto,
    /// Ordered real Schur method only (Laub 1979).
    Schur,
    /// SDA only: failures are returned as [`RiccatiError::SdaFailed`] (or the typed error of
    /// the acceptance test) instead of falling back.
    Sda,
}

impl Default for CareOptions {
    fn default() -> Self {
        Self {
            balance: true,
            refine: true,
            max_refine_steps: 4,
            tol: 1e-14,
            imag_axis_tol: 1e-8,
            min_rcond: 1e-14,
            max_warm_steps: 30,
            warm_accept_tol: 1e-10,
            warm_fallback: true,
            estimate_sep: false,
            algorithm: CareAlgorithm::Auto,
            sda_max_iter: 60,
            sda_accept_tol: 1e-13,
            sda_min_separation: 1e-3,
            stability_certificate: false,
        }
    }
}

/// How a [`CareSolution`] was obtained.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum CareMethod {
    /// Ordered real Schur method on the Hamiltonian (then optional Newton refinement).
    Schur,
    /// Newton–Kleinman from the caller's initial guess ([`care_warm`]).
    NewtonFromGuess,
    /// Structure-preserving doubling algorithm (then optional Newton refinement).
    Sda,
}

/// Stabilizing CARE solution with diagnostics.
#[derive(Clone, Debug)]
pub struct CareSolution {
    /// The stabilizing solution, exactly symmetric.
    pub x: Mat<f64>,
    /// `‖AᵀX + XA − XGX + Q‖₁ / (‖Q‖₁ + ‖AᵀX + XA‖₁ + ‖XGX‖₁)`, `G = BR⁻¹Bᵀ` (conventions.md).
    pub relative_residual: f64,
    /// `max Re λ(A − BR⁻¹BᵀX)`, from this crate's real Schur form of the closed loop; with
    /// [`CareOptions::stability_certificate`] on a warm solve, the negative upper bound on it that
    /// the Lyapunov certificate proves, when it is conclusive.
    pub closed_loop_max_real: f64,
    /// Reciprocal 1-norm condition number `1/(‖U11‖₁‖U11⁻¹‖₁)` of the `U11` block of the
    /// orthonormal stable-subspace basis `[U11; U21]` of the (scaled, balanced) Hamiltonian
    /// (exact, from the explicit inverse). For the SDA the basis is `[I; X̂]·L⁻ᵀ`,
    /// `L·Lᵀ = I + X̂²` (the same subspace: its 2-norm condition number equals the Schur
    /// method's, the 1-norm one agrees within a factor n). `NaN` for [`care_warm`]'s Newton result.
    pub condition_estimate: f64,
    /// Separation estimate of the closed-loop Lyapunov operator `Ω(Z) = A_cᵀZ + ZA_c`,
    /// `A_c = A − GX`: `1/‖Z‖_F` with `Ω(Z) = −I`. For stable `A_c`, `−Ω⁻¹` is a positive map, so
    /// `‖Ω⁻¹‖₂ = ‖Z‖₂ ≤ ‖Z‖_F ≤ √n·‖Z‖₂`: this is a lower bound of `sep = 1/‖Ω⁻¹‖₂` within a
    /// factor √n. The Frobenius norm is orthogonally invariant, so it comes from the closed
    /// loop's Schur form `T` without its Schur vectors.
    /// A small value means X is sensitive to perturbations. `NaN` unless requested
    /// ([`CareOptions::estimate_sep`], off by default).
    pub sep_estimate: f64,
    /// Newton–Kleinman steps taken (refinement or warm start).
    pub refinement_steps: usize,
    /// Which method produced `x`.
    pub method: CareMethod,
}

/// Diagnostics of a CARE solve: what [`care_in_place`] and [`care_warm_in_place`] return beside
/// the solution they write into the caller's matrix (the fields of [`CareSolution`] but `x`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CareInfo {
    /// See [`CareSolution::relative_residual`].
    pub relative_residual: f64,
    /// See [`CareSolution::closed_loop_max_real`].
    pub closed_loop_max_real: f64,
    /// See [`CareSolution::condition_estimate`].
    pub condition_estimate: f64,
    /// See [`CareSolution::sep_estimate`].
    pub sep_estimate: f64,
    /// See [`CareSolution::refinement_steps`].
    pub refinement_steps: usize,
    /// See [`CareSolution::method`].
    pub method: CareMethod,
}

impl CareSolution {
    /// The solution `x` with the diagnostics of `info`.
    fn from_parts(x: Mat<f64>, info: CareInfo) -> Self {
        Self {
            x,
            relative_residual: info.relative_residual,
            closed_loop_max_real: info.closed_loop_max_real,
            condition_estimate: info.condition_estimate,
            sep_estimate: info.sep_estimate,
            refinement_steps: info.refinement_steps,
            method: info.method,
        }
    }

    /// The diagnostics alone.
    pub fn info(&self) -> CareInfo {
        CareInfo {
            relative_residual: self.relative_residual,
            closed_loop_max_real: self.closed_loop_max_real,
            condition_estimate: self.condition_estimate,
            sep_estimate: self.sep_estimate,
            refinement_steps: self.refinement_steps,
            method: self.method,
        }
    }
}

/// The validated problem: `A`, symmetric `Q`, the factor `W = B·L⁻ᵀ` (`R = L·Lᵀ`) and
/// `G = W·Wᵀ = BR⁻¹Bᵀ` (exactly symmetric). Products with `G` are evaluated through `W`
/// (`GX = W(WᵀX)`, `XGX = (XW)(XW)ᵀ`): on badly scaled problems (`G = H*⁻²` spans 1e-12..1e-6)
/// this avoids the cancellation of `X·(G·X)` and keeps the residual evaluation accurate.
#[derive(Clone, Debug)]
pub(crate) struct Problem {
    n: usize,
    a: Dm,
    q: Dm,
    w: Dm,
    g: Dm,
}

impl Problem {
    fn new(
        a: MatRef<'_, f64>,
        b: MatRef<'_, f64>,
        q: MatRef<'_, f64>,
        r: MatRef<'_, f64>,
    ) -> Result<Self, RiccatiError> {
        let (n, m) = Self::check_shapes(a, b, q, r)?;
        let mut p = Self::empty(n, m);
        p.fill(
            a,
            b,
            q,
            r,
            &mut Dm::zeros(m, m),
            &mut Dm::zeros(m, m),
            &mut Vec::new(),
        )?;
        Ok(p)
    }

    /// `(n, m)` of a problem with these shapes, or the shape error [`Problem::new`] reports.
    fn check_shapes(
        a: MatRef<'_, f64>,
        b: MatRef<'_, f64>,
        q: MatRef<'_, f64>,
        r: MatRef<'_, f64>,
    ) -> Result<(usize, usize), RiccatiError> {
        check_square("A", a)?;
        let n = a.nrows();
        if b.nrows() != n {
            return Err(RiccatiError::DimensionMismatch {
                what: "B",
                expected: (n, b.ncols()),
                got: (b.nrows(), b.ncols()),
            });
        }
        let m = b.ncols();
        if m == 0 {
            return Err(RiccatiError::Empty {
                what: "B (no inputs)",
            });
        }
        check_shape("Q", q, n, n)?;
        check_shape("R", r, m, m)?;
        Ok((n, m))
    }

    /// Buffers for `n` states and `m` inputs ([`Problem::fill`] writes every entry).
    fn empty(n: usize, m: usize) -> Self {
        Self {
            n,
            a: Dm::zeros(n, n),
            q: Dm::zeros(n, n),
            w: Dm::zeros(n, m),
            g: Dm::zeros(n, n),
        }
    }

    /// Validates and stores the problem in these buffers (shapes checked by
    /// [`Problem::check_shapes`]; `rc` and `l` are m×m scratch for `R` and its factor, `chol`
    /// the factorization's).
    #[allow(clippy::too_many_arguments)]
    fn fill(
        &mut self,
        a: MatRef<'_, f64>,
        b: MatRef<'_, f64>,
        q: MatRef<'_, f64>,
        r: MatRef<'_, f64>,
        rc: &mut Dm,
        l: &mut Dm,
        chol: &mut Vec<std::mem::MaybeUninit<u8>>,
    ) -> Result<(), RiccatiError> {
        // contiguous copies first: the checks and everything after run on slices
        self.a.copy_from_faer(a);
        self.w.copy_from_faer(b);
        self.q.copy_from_faer(q);
        rc.copy_from_faer(r);
        check_finite_dm("A", &self.a)?;
        check_finite_dm("B", &self.w)?;
        check_finite_dm("Q", &self.q)?;
        check_finite_dm("R", rc)?;
        check_symmetric_dm("Q", &self.q)?;
        check_symmetric_dm("R", rc)?;
        // Cholesky R = L·Lᵀ (lower L, column-major)
        cholesky_r_in(rc, l, chol)
            .map_err(|(index, pivot)| RiccatiError::RNotPositiveDefinite { index, pivot })?;
        // W = B·L⁻ᵀ: column j of W from W·Lᵀ = B
        solve_right_lower_t(&mut self.w, l);
        gemm(
            &mut self.g,
            false,
            self.w.view(),
            self.w.view().transpose(),
            1.0,
        );
        self.g.symmetrize();
        self.q.symmetrize();
        Ok(())
    }

    /// Residual `R(X) = AᵀX + XA − XGX + Q` with its parts and the relative residual of
    /// [`CareSolution::relative_residual`] into `out` (`xw` is n×m scratch).
    fn residual_into(&self, x: &Dm, xw: &mut Dm, out: &mut Resid) {
        // lin = AᵀX + XA = XA + (XA)ᵀ (X symmetric): one product, into R's buffer, then the
        // exactly symmetric sum
        let n = self.n;
        gemm(&mut out.r, false, x.view(), self.a.view(), 1.0);
        for j in 0..n {
            for i in j..n {
                let v = out.r.d[i + j * n] + out.r.d[j + i * n];
                out.lin.d[i + j * n] = v;
                out.lin.d[j + i * n] = v;
            }
        }
        // XGX = (XW)(XW)ᵀ
        gemm(xw, false, x.view(), self.w.view(), 1.0);
        gemm(&mut out.xgx, false, xw.view(), xw.view().transpose(), 1.0);
        out.xgx.symmetrize();
        // R and the four 1-norms in one pass over the columns
        let (mut nr, mut nl, mut nx, mut nq) = (0.0f64, 0.0f64, 0.0f64, 0.0f64);
        for (((rc, lc), xc), qc) in out
            .r
            .d
            .chunks_exact_mut(n)
            .zip(out.lin.d.chunks_exact(n))
            .zip(out.xgx.d.chunks_exact(n))
            .zip(self.q.d.chunks_exact(n))
        {
            let (mut sr, mut sl, mut sx, mut sq) = (0.0, 0.0, 0.0, 0.0);
            for (((ri, li), xi), qi) in rc.iter_mut().zip(lc).zip(xc).zip(qc) {
                *ri = li - xi + qi;
                sr += ri.abs();
                sl += li.abs();
                sx += xi.abs();
                sq += qi.abs();
            }
            nr = nr.max(sr);
            nl = nl.max(sl);
            nx = nx.max(sx);
            nq = nq.max(sq);
        }
        let den = nq + nl + nx;
        let num = nr;
        out.rel = if num == 0.0 { 0.0 } else { num / den };
    }

    /// `A − G·X = A − W·(XW)ᵀ` (`xw` is n×m scratch).
    fn closed_loop(&self, x: &Dm, xw: &mut Dm) -> Dm {
        let mut ac = Dm::zeros(self.n, self.n);
        self.closed_loop_into(x, xw, &mut ac);
        ac
    }

    /// [`Problem::closed_loop`] into `ac` (n×n).
    fn closed_loop_into(&self, x: &Dm, xw: &mut Dm, ac: &mut Dm) {
        gemm(xw, false, x.view(), self.w.view(), 1.0);
        ac.d.copy_from_slice(&self.a.d);
        gemm(ac, true, self.w.view(), xw.view().transpose(), -1.0);
    }
}

/// The residual `R(X)` of a CARE, its parts `AᵀX + XA` and `XGX`, and the relative residual
/// `‖R‖₁ / (‖Q‖₁ + ‖AᵀX + XA‖₁ + ‖XGX‖₁)`.
#[derive(Clone, Debug)]
struct Resid {
    r: Dm,
    lin: Dm,
    xgx: Dm,
    rel: f64,
}

impl Resid {
    fn new(n: usize) -> Self {
        Self {
            r: Dm::zeros(n, n),
            lin: Dm::zeros(n, n),
            xgx: Dm::zeros(n, n),
            rel: f64::NAN,
        }
    }

    /// No buffers (allocates nothing).
    fn empty() -> Self {
        Self::new(0)
    }
}

/// Scratch matrices reused by the Newton iteration.
#[derive(Clone, Debug)]
struct Scratch {
    /// `X·W` and the like (n×m).
    xw: Dm,
}

impl Scratch {
    fn new(n: usize, m: usize) -> Self {
        Self {
            xw: Dm::zeros(n, m),
        }
    }
}

/// Benner–Byers exact line search: minimizes `f(t) = ‖(1−t)R − t²V‖_F²` over `t ∈ [0, 2]`;
/// returns `t` and `f(t)`, the predicted squared residual of the step in exact arithmetic.
fn line_search(r: &Dm, v: &Dm) -> (f64, f64) {
    // ‖R‖², ⟨R, V⟩, ‖V‖² in one pass with four partial sums each (independent dependency
    // chains)
    let (mut sa, mut sb, mut sd) = ([0.0f64; 4], [0.0f64; 4], [0.0f64; 4]);
    let (rc, vc) = (r.d.chunks_exact(4), v.d.chunks_exact(4));
    let (mut ta, mut tb, mut td) = (0.0, 0.0, 0.0);
    for (x, y) in rc.remainder().iter().zip(vc.remainder()) {
        ta += x * x;
        tb += x * y;
        td += y * y;
    }
    for (x, y) in rc.zip(vc) {
        for l in 0..4 {
            sa[l] += x[l] * x[l];
            sb[l] += x[l] * y[l];
            sd[l] += y[l] * y[l];
        }
    }
    let sum4 = |s: [f64; 4], t: f64| (s[0] + s[1]) + (s[2] + s[3]) + t;
    let (alpha, beta, delta) = (sum4(sa, ta), sum4(sb, tb), sum4(sd, td));
    let f =
        |t: f64| alpha * (1.0 - t) * (1.0 - t) - 2.0 * beta * (1.0 - t) * t * t + delta * t.powi(4);
    let df = |t: f64| {
        4.0 * delta * t.powi(3) + 6.0 * beta * t * t + (2.0 * alpha - 4.0 * beta) * t - 2.0 * alpha
    };
    let ddf = |t: f64| 12.0 * delta * t * t + 12.0 * beta * t + 2.0 * alpha - 4.0 * beta;
    let mut best_t = 1.0;
    let mut best = f(1.0);
    if f(2.0) < best {
        best = f(2.0);
        best_t = 2.0;
    }
    // critical points: sign changes of f' on a grid, each refined by Newton's method on f'
    // safeguarded by bisection of the bracket (the bracket halves whenever a Newton step would
    // leave it), to the resolution of t
    const GRID: usize = 32;
    let mut t0 = 0.0;
    let mut d0 = df(t0);
    for k in 1..=GRID {
        let t1 = 2.0 * k as f64 / GRID as f64;
        let d1 = df(t1);
        if d0 <= 0.0 && d1 >= 0.0 {
            let (mut lo, mut hi) = (t0, t1);
            let mut t = 0.5 * (lo + hi);
            for _ in 0..60 {
                let dt = df(t);
                if dt <= 0.0 {
                    lo = t;
                } else {
                    hi = t;
                }
                let step = dt / ddf(t);
                let tn = t - step;
                let tn = if tn > lo && tn < hi {
                    tn
                } else {
                    0.5 * (lo + hi)
                };
                if (tn - t).abs() <= 4.0 * f64::EPSILON * t.abs() || hi - lo <= f64::EPSILON {
                    t = tn;
                    break;
                }
                t = tn;
            }
            if f(t) < best {
                best = f(t);
                best_t = t;
            }
        }
        t0 = t1;
        d0 = d1;
    }
    (best_t, best.max(0.0))
}

/// Outcome of a Newton–Kleinman run: steps taken and the residual of the final iterate (its
/// buffers are the workspace's: [`NewtonWork::keep`] gives them back).
struct NewtonOut {
    steps: usize,
    res: Resid,
}

/// Newton–Kleinman with exact line search from the symmetric `x` (updated in place). Each step's
/// Lyapunov equation `A_kᵀN + NA_k = −R(X_k)` is solved by the squared Smith iteration
/// ([`smith`], with Cayley parameter `gamma` when given); if that does not converge (closed loop
/// unstable or too close to the axis), by Bartels–Stewart on the real Schur form, which also
/// decides stability. With `refine` (the refinement of a Schur or doubling solution) the Smith
/// iteration uses [`SMITH_TOL_REFINE`] and the tail bound [`REFINE_TAIL_ULPS`], else
/// [`SMITH_TOL`]. Stops when the relative residual is `≤ tol`, after `max_steps`, when it stops decreasing, or after a
/// step whose computed residual `‖R(X₊)‖_F` exceeds 8× the line-search model's prediction
/// `√f(t)` (with at least `n·eps·‖R‖_F` of slack): the residual is then rounding-dominated
/// (the attainable accuracy is reached), and further steps only chase rounding noise.
fn newton(
    p: &Problem,
    x: &mut Dm,
    max_steps: usize,
    tol: f64,
    gamma: Option<f64>,
    refine: bool,
    work: &mut NewtonWork,
) -> Result<NewtonOut, RiccatiError> {
    let smith_tol = if refine { SMITH_TOL_REFINE } else { SMITH_TOL };
    let n = p.n;
    let NewtonWork {
        s,
        sw,
        trial,
        nk,
        v,
        xn,
        res_store,
        ac,
    } = work;
    // the residual's buffers: the workspace's, unless a caller kept the last ones
    let mut res = std::mem::replace(res_store, Resid::empty());
    if res.r.r != n {
        res = Resid::new(n);
    }
    if ac.r != n {
        *ac = Dm::zeros(n, n);
    }
    p.residual_into(x, &mut s.xw, &mut res);
    let mut steps = 0;
    while res.rel > tol && steps < max_steps {
        p.closed_loop_into(x, &mut s.xw, ac);
        nk.d.copy_from_slice(&res.r.d);
        let tail_abs = if refine {
            REFINE_TAIL_ULPS * f64::EPSILON * x.norm1()
        } else {
            0.0
        };
        if smith(ac, nk, sw, smith_tol, tail_abs, SMITH_MAX_ITER, gamma).is_none() {
            // The squared Smith iteration did not converge: the Schur form decides whether the
            // closed loop is stable and, if so, solves the Lyapunov equation by Bartels–Stewart.
            let fac = SchurFactor::new(ac.clone())?;
            let abscissa = fac.spectral_abscissa();
            if !(abscissa < 0.0) {
                if steps == 0 {
                    return Err(RiccatiError::InitialGuessNotStabilizing {
                        closed_loop_max_real: abscissa,
                    });
                }
                break;
            }
            let lf = LyapunovFactor::from_schur(fac);
            nk.d.copy_from_slice(&res.r.d);
            // (this fallback allocates anyway: the Schur form and its scratch)
            let mut t2 = Dm::zeros(n, n);
            if lf.solve_dm(nk, &mut t2, Some(&mut [])).is_err() {
                break;
            }
        }
        // V = N·G·N = (NW)(NW)ᵀ
        gemm(&mut s.xw, false, nk.view(), p.w.view(), 1.0);
        gemm(v, false, s.xw.view(), s.xw.view().transpose(), 1.0);
        v.symmetrize();
        let (t, predicted) = line_search(&res.r, v);
        for ((xni, xi), ni) in xn.d.iter_mut().zip(&x.d).zip(&nk.d) {
            *xni = xi + t * ni;
        }
        xn.symmetrize();
        p.residual_into(xn, &mut s.xw, trial);
        if !(trial.rel < res.rel) {
            break;
        }
        let r_fro = res.r.d.iter().map(|v| v * v).sum::<f64>().sqrt();
        let rn_fro = trial.r.d.iter().map(|v| v * v).sum::<f64>().sqrt();
        let at_floor = rn_fro > 8.0 * predicted.sqrt() + n as f64 * f64::EPSILON * r_fro;
        std::mem::swap(x, xn);
        std::mem::swap(&mut res, trial);
        steps += 1;
        if at_floor {
            break;
        }
    }
    Ok(NewtonOut { steps, res })
}

/// The buffers of [`newton`] other than the returned residual (each is written before it is
/// read, so that they can be reused as they are).
#[derive(Clone, Debug)]
struct NewtonWork {
    s: Scratch,
    sw: SmithWork,
    trial: Resid,
    nk: Dm,
    v: Dm,
    xn: Dm,
    /// The residual's buffers between runs ([`NewtonOut::res`] while the caller holds them).
    res_store: Resid,
    /// The closed loop `A − GX` of a step.
    ac: Dm,
}

impl NewtonWork {
    /// Buffers for `n` states and `m` inputs, the ten of [`NewtonWork::shared`] left empty: the
    /// workspace lends them from the doubling's buffers ([`CareWorkspace::with_newton`]).
    fn borrowing(n: usize, m: usize) -> Self {
        let empty = || Dm::zeros(0, 0);
        Self {
            s: Scratch::new(n, m),
            sw: SmithWork::borrowing(n),
            trial: Resid {
                r: empty(),
                lin: empty(),
                xgx: empty(),
                rel: f64::NAN,
            },
            nk: empty(),
            v: Dm::zeros(n, n),
            xn: Dm::zeros(n, n),
            res_store: Resid::new(n),
            ac: Dm::zeros(n, n),
        }
    }

    /// Takes back the residual buffers of a [`NewtonOut`] for the next run.
    fn keep(&mut self, res: Resid) {
        self.res_store = res;
    }

    /// The n×n buffers the workspace lends in (the squared Smith iteration's six, the trial
    /// residual's three and the Newton step) and the Smith iteration's augmented rows.
    fn shared(&mut self) -> ([&mut Dm; 10], &mut Vec<f64>) {
        let ([lu, p, p2, w, tmp, pt], aug) = self.sw.shared();
        let Resid { r, lin, xgx, .. } = &mut self.trial;
        ([lu, p, p2, w, tmp, pt, r, lin, xgx, &mut self.nk], aug)
    }
}

/// Caller-owned workspace of [`care_in_place`] and [`care_warm_in_place`], sized once for `n`
/// states and `m` inputs: the buffers of the doubling iteration (with the scratch of its
/// Cholesky factorizations) and of the Newton–Kleinman iteration with its squared Smith
/// iteration, reused by every solve of that size (the faer pattern of an explicit scratch
/// argument; no per-thread cache). The two phases never run at once, so the Newton phase
/// borrows ten of the doubling's n×n matrices and its augmented rows instead of owning its own:
/// one set of allocations for both, which is what [`care`] pays for on every call. It also
/// holds the warm path's buffers (the problem and its scaling, the balancing's and the Lyapunov
/// certificate's scratch), so that [`care_warm_in_place`] solves whose closed loops the
/// certificate proves stable allocate nothing once faer's kernels have run on the thread
/// (`tests/care_warm_no_alloc.rs`: twenty such solves back to back after a cold one; a faer
/// operation of another kind in between was seen to make the next solve allocate its kernels'
/// scratch once).
#[derive(Clone, Debug)]
pub struct CareWorkspace {
    n: usize,
    m: usize,
    sda: SdaBuffers,
    newton: NewtonWork,
    warm: WarmBuffers,
}

/// The buffers of [`care_warm_in_place`] besides the Newton phase's: the problem and its
/// scaling, `R`'s copy and factor, the guess and the scaled iterate, the balancing's and the
/// certificate's scratch, the unscaled result. With them a warm solve whose closed loop the
/// certificate proves stable allocates nothing.
#[derive(Clone, Debug)]
struct WarmBuffers {
    sc: Scaled,
    rc: Dm,
    l: Dm,
    x0: Dm,
    xb: Dm,
    bal: BalanceScratch,
    cert: CertScratch,
    xu: Dm,
    inv_d: Vec<f64>,
}

impl WarmBuffers {
    fn new(n: usize, m: usize) -> Self {
        Self {
            sc: Scaled {
                pb: Problem::empty(n, m),
                s: 1.0,
                d: vec![1.0; n],
                q_norm1: 0.0,
            },
            rc: Dm::zeros(m, m),
            l: Dm::zeros(m, m),
            x0: Dm::zeros(n, n),
            xb: Dm::zeros(n, n),
            bal: BalanceScratch::new(n),
            cert: CertScratch::new(n),
            xu: Dm::zeros(n, n),
            inv_d: Vec::with_capacity(n),
        }
    }
}

impl Default for WarmBuffers {
    /// No buffers (allocates nothing): the placeholder while a solve holds the real ones.
    fn default() -> Self {
        Self::new(0, 0)
    }
}

impl CareWorkspace {
    /// Workspace for CAREs with `n` states (A n×n) and `m` inputs (B n×m).
    pub fn new(n: usize, m: usize) -> Self {
        Self {
            n,
            m,
            sda: SdaBuffers::new(n),
            newton: NewtonWork::borrowing(n, m),
            warm: WarmBuffers::new(n, m),
        }
    }

    /// Runs `f` with the Newton buffers, the shared ones lent in from the doubling's and given
    /// back afterwards (a swap of the matrix handles, no copy).
    fn with_newton<T>(&mut self, f: impl FnOnce(&mut NewtonWork) -> T) -> T {
        self.swap_shared();
        let out = f(&mut self.newton);
        self.swap_shared();
        out
    }

    /// Exchanges the shared buffers between the doubling and the Newton phase (an involution).
    fn swap_shared(&mut self) {
        let (sm, sa) = self.sda.shared();
        let (nm, na) = self.newton.shared();
        for (s, n) in sm.into_iter().zip(nm) {
            std::mem::swap(s, n);
        }
        std::mem::swap(sa, na);
    }

    /// `(n, m)` this workspace is sized for.
    pub fn dims(&self) -> (usize, usize) {
        (self.n, self.m)
    }

    /// Re-sizes to `(n, m)` when the workspace was made for another size (allocates then).
    fn fit(&mut self, n: usize, m: usize) {
        if (self.n, self.m) != (n, m) {
            *self = Self::new(n, m);
        }
    }
}

/// Symplectic balancing of `H = [[A, −G], [−Q, −Aᵀ]]` by `diag(D, D⁻¹)`, `D = diag(d)`, powers
/// of two: `A ← D⁻¹AD`, `G ← D⁻¹GD⁻¹`, `Q ← DQD`. Index `i` equilibrates the off-diagonal
/// 1-norms of column `i` of `H` (`A[:,i]`, `Q[:,i]`) and row `i` (`A[i,:]`, `G[i,:]`), which by the
/// Hamiltonian structure also equilibrates row and column `n+i` (cf. `dgebal`; Benner 2000).
/// The symplectic coupling (`Q` and `G` scale with `f²`, not `f`) can make the single-index
/// updates cycle (periods two and three are seen on the FFSM problem): the sweeps stop after one
/// in which no `d_i` moved by more than a factor of two (such a sweep only fine-tunes, and it is
/// where the cycles run), as soon as the scaling repeats one of the [`BALANCE_HISTORY`] before
/// it, or after 30 sweeps. The sweeps work on the magnitudes of the unscaled entries with the
/// current scaling applied in the norms (`‖Â[:,i]‖ = d_i·Σ_k |a_ki|/d_k`, and so on), so that a
/// step costs four inner products and `A`, `G`, `Q` are scaled once at the end (the scalings
/// are powers of two: the result is the same as scaling after every step).
///
/// The scaling `d` is written into `d` (re-sized to `n`), the scratch is the caller's: nothing
/// is allocated when it and `d` already have that size.
fn balance_into(a: &mut Dm, g: &mut Dm, q: &mut Dm, bs: &mut BalanceScratch, d: &mut Vec<f64>) {
    let n = a.r;
    d.clear();
    if n == 0 {
        return;
    }
    let nn = n * n;
    if bs.mags.len() != 4 * nn || bs.e.len() != n {
        *bs = BalanceScratch::new(n);
    }
    // one buffer for |A| by columns and by rows (as the columns of |Aᵀ|), both without the
    // diagonal, |G| and |Q| (symmetric, so that their columns are their rows); every entry is
    // written below
    let BalanceScratch {
        mags,
        e,
        u,
        history,
        ..
    } = bs;
    let (ac, rest) = mags.split_at_mut(nn);
    let (ar, rest) = rest.split_at_mut(nn);
    let (ga, qa) = rest.split_at_mut(nn);
    for (j, ((col, gc), qc)) in
        a.d.chunks_exact(n)
            .zip(g.d.chunks_exact(n))
            .zip(q.d.chunks_exact(n))
            .enumerate()
    {
        for (i, &x) in col.iter().enumerate() {
            let m = if i == j { 0.0 } else { x.abs() };
            ac[i + j * n] = m;
            ar[j + i * n] = m;
        }
        for (o, x) in ga[j * n..(j + 1) * n].iter_mut().zip(gc) {
            *o = x.abs();
        }
        for (o, x) in qa[j * n..(j + 1) * n].iter_mut().zip(qc) {
            *o = x.abs();
        }
    }
    // the scaling as exponents of two, d[i] = 2^e[i], and its reciprocal u
    e.fill(0);
    d.resize(n, 1.0);
    u.fill(1.0);
    const MAX_EXP: i32 = 60;
    // the exponents before each of the last BALANCE_HISTORY sweeps (a ring)
    history.fill(0);
    let mut stored = 0usize;
    for sweep in 0..30 {
        if history
            .chunks_exact(n)
            .take(stored)
            .any(|h| h == e.as_slice())
        {
            break;
        }
        let slot = sweep % BALANCE_HISTORY;
        history[slot * n..(slot + 1) * n].copy_from_slice(e);
        stored = (stored + 1).min(BALANCE_HISTORY);
        let mut changed = false;
        let mut coarse = false;
        for i in 0..n {
            // off-diagonal 1-norms of column i (Â, Q̂) and row i (Â, Ĝ) of the scaled Hamiltonian
            let cols = i * n..(i + 1) * n;
            let c = d[i] * (dot4(&ac[cols.clone()], u) + dot4(&qa[cols.clone()], d));
            let r = u[i] * (dot4(&ar[cols.clone()], d) + dot4(&ga[cols], u));
            if c == 0.0 || r == 0.0 {
                continue;
            }
            let s0 = c + r;
            // f = 2^k with f² ≈ r/c (the power-of-two equilibration that dgebal reaches by
            // repeated doubling), k = round(½·log₂(r/c)) from the binary exponent, |k| ≤ 20
            let k = half_log2_round(r / c).clamp(-20, 20);
            if k == 0 || (e[i] + k).abs() > MAX_EXP {
                continue;
            }
            let f = pow2(k);
            let (cc, rr) = (c * f, r / f);
            if cc + rr < 0.95 * s0 {
                changed = true;
                coarse |= k.abs() > 1;
                e[i] += k;
                d[i] = pow2(e[i]);
                u[i] = pow2(-e[i]);
            }
        }
        if !changed || !coarse {
            break;
        }
    }
    // Â = D⁻¹AD, Ĝ = D⁻¹GD⁻¹, Q̂ = DQD (exact: powers of two)
    for j in 0..n {
        let (dj, uj) = (d[j], u[j]);
        for (((x, y), z), (di, ui)) in a
            .col_mut(j)
            .iter_mut()
            .zip(g.col_mut(j).iter_mut())
            .zip(q.col_mut(j).iter_mut())
            .zip(d.iter().zip(u.iter()))
        {
            *x *= ui * dj;
            *y *= ui * uj;
            *z *= di * dj;
        }
    }
}

/// Scratch of [`balance_into`] for order `n`: the entries' magnitudes, the exponents, the
/// reciprocal scaling and the sweeps' history.
#[derive(Clone, Debug, Default)]
struct BalanceScratch {
    mags: Vec<f64>,
    e: Vec<i32>,
    u: Vec<f64>,
    history: Vec<i32>,
    /// `√s/d_i`, the factors of `W`'s rows ([`Scaled::rescale`]).
    f: Vec<f64>,
}

impl BalanceScratch {
    fn new(n: usize) -> Self {
        Self {
            mags: vec![0.0; 4 * n * n],
            e: vec![0; n],
            u: vec![1.0; n],
            history: vec![0; BALANCE_HISTORY * n],
            f: vec![0.0; n],
        }
    }
}

/// `Σ x_i·y_i` with four partial sums (four independent dependency chains).
#[inline]
fn dot4(x: &[f64], y: &[f64]) -> f64 {
    let mut acc = [0.0f64; 4];
    let (xc, yc) = (x.chunks_exact(4), y.chunks_exact(4));
    let mut tail = 0.0;
    for (a, b) in xc.remainder().iter().zip(yc.remainder()) {
        tail += a * b;
    }
    for (a, b) in xc.zip(yc) {
        for l in 0..4 {
            acc[l] += a[l] * b[l];
        }
    }
    (acc[0] + acc[1]) + (acc[2] + acc[3]) + tail
}

/// Number of earlier sweeps whose scaling [`balance`] compares against (cycle detection).
const BALANCE_HISTORY: usize = 4;

/// `2^k` for `|k| ≤ 1022`, exact.
#[inline]
fn pow2(k: i32) -> f64 {
    debug_assert!(k.abs() <= 1022);
    f64::from_bits(((1023 + k) as u64) << 52)
}

/// `k` with `x ∈ [2^(2k−1), 2^(2k+1))`, i.e. `round(½·log₂ x)` up to the rounding of exact
/// odd powers of two, from the binary exponent of the positive finite `x` (subnormals: the
/// exponent of their normalized value).
#[inline]
fn half_log2_round(x: f64) -> i32 {
    let bits = x.to_bits();
    let biased = ((bits >> 52) & 0x7ff) as i32;
    let e2 = if biased == 0 {
        // subnormal: normalize by 2^64
        (((x * pow2(64)).to_bits() >> 52) & 0x7ff) as i32 - 1023 - 64
    } else {
        biased - 1023
    };
    (e2 + 1).div_euclid(2)
}

/// The problem after scaling and symplectic balancing (see [`CareOptions::balance`]):
/// `Â = D⁻¹AD`, `Ŵ = √s·D⁻¹W` (so `Ĝ = s·D⁻¹GD⁻¹`), `Q̂ = DQD/s`, and `X = s·D⁻¹X̂D⁻¹`.
/// Schur method, Newton refinement and the closed-loop diagnostics all work on `Â, Ĝ, Q̂`: the
/// closed loop `Â − ĜX̂ = D⁻¹(A − GX)D` is similar to the original one but well scaled.
#[derive(Clone, Debug)]
struct Scaled {
    pb: Problem,
    s: f64,
    d: Vec<f64>,
    /// `‖Q‖₁` of the original problem (for its relative residual).
    q_norm1: f64,
}

impl Scaled {
    fn new(p: Problem, balance_on: bool) -> Self {
        let n = p.n;
        let mut sc = Self {
            pb: p,
            s: 1.0,
            d: Vec::with_capacity(n),
            q_norm1: 0.0,
        };
        sc.rescale(balance_on, &mut BalanceScratch::new(n));
        sc
    }

    /// Scales and balances `self.pb`, which holds the unscaled problem, in place (`bs`: the
    /// balancing's scratch; nothing is allocated when it and `self.d` have the problem's size).
    fn rescale(&mut self, balance_on: bool, bs: &mut BalanceScratch) {
        let n = self.pb.n;
        self.q_norm1 = self.pb.q.norm1();
        if !balance_on {
            self.s = 1.0;
            self.d.clear();
            self.d.resize(n, 1.0);
            return;
        }
        let Problem { a, g, q, w, .. } = &mut self.pb;
        // s = 4^k so that √s = 2^k is exact
        let (nq, ng) = (q.norm1(), g.norm1());
        let mut k = 0i32;
        if nq > 0.0 && ng > 0.0 {
            k = (0.25 * (nq / ng).log2()).round() as i32;
        }
        let s = 4f64.powi(k);
        let rs = 2f64.powi(k);
        for v in &mut g.d {
            *v *= s;
        }
        // powers of two: multiplying by the reciprocals is exact, as the divisions would be
        let inv_s = 1.0 / s;
        for v in &mut q.d {
            *v *= inv_s;
        }
        balance_into(a, g, q, bs, &mut self.d);
        bs.f.clear();
        bs.f.extend(self.d.iter().map(|di| rs / di));
        for j in 0..w.c {
            for (v, fi) in w.col_mut(j).iter_mut().zip(&bs.f) {
                *v *= fi;
            }
        }
        self.s = s;
    }

    /// `X = s·D⁻¹X̂D⁻¹` (exact: powers of two) into `x` (`inv_d`: scratch for the reciprocals
    /// `1/d_i`).
    fn unscale_into(&self, xb: &Dm, x: &mut Dm, inv_d: &mut Vec<f64>) {
        // s/(d_i·d_j) = (s/d_j)·(1/d_i), exactly (powers of two)
        x.d.copy_from_slice(&xb.d);
        inv_d.clear();
        inv_d.extend(self.d.iter().map(|di| 1.0 / di));
        for (j, col) in x.d.chunks_exact_mut(xb.r.max(1)).enumerate() {
            let fj = self.s * inv_d[j];
            for (v, idi) in col.iter_mut().zip(inv_d.iter()) {
                *v *= fj * idi;
            }
        }
    }

    /// `X̂ = D·X·D/s` into `xb`.
    fn scale_into(&self, x: &Dm, xb: &mut Dm) {
        xb.d.copy_from_slice(&x.d);
        for j in 0..xb.c {
            for i in 0..xb.r {
                xb[(i, j)] *= self.d[i] * self.d[j] / self.s;
            }
        }
    }
}

/// The ordered Schur method on the (balanced) problem; returns `X̂` (symmetric) and
/// `rcond₁(U11)`.
fn schur_method(p: &Problem, opts: &CareOptions) -> Result<(Dm, f64), RiccatiError> {
    let n = p.n;
    let (a, g, q) = (&p.a, &p.g, &p.q);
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
    let hnorm = h.norm1();
    let mut z = Dm::eye(n2);
    let (mut v, mut w) = (Vec::new(), Vec::new());
    hessenberg(&mut h, Some(&mut z), &mut v, &mut w);
    hqr(&mut h, Some(&mut z))
        .map_err(|index| RiccatiError::SchurNoConvergence { size: n2, index })?;
    let (mut re, mut im) = (Vec::new(), Vec::new());
    eigenvalues(&h, &mut re, &mut im);
    let stable = re.iter().filter(|&&x| x < 0.0).count();
    let min_abs_real = re.iter().fold(f64::INFINITY, |m, x| m.min(x.abs()));
    let threshold = opts.imag_axis_tol * hnorm;
    if stable != n || !(min_abs_real > threshold) {
        return Err(RiccatiError::ImaginaryAxisEigenvalues {
            min_abs_real,
            threshold,
            stable,
            n,
        });
    }
    let ks = reorder(&mut h, Some(&mut z), |x| x < 0.0)
        .map_err(|position| RiccatiError::ReorderFailed { position })?;
    if ks != n {
        return Err(RiccatiError::ReorderFailed { position: ks });
    }
    // U11 = Z[0..n, 0..n], U21 = Z[n..2n, 0..n]; X̃ = U21·U11⁻¹
    let mut u11 = Dm::zeros(n, n);
    let mut u21 = Dm::zeros(n, n);
    for j in 0..n {
        u11.col_mut(j).copy_from_slice(&z.col(j)[..n]);
        u21.col_mut(j).copy_from_slice(&z.col(j)[n..]);
    }
    let u11n = u11.norm1();
    let inv = match invert(&u11) {
        Some(inv) => inv,
        None => {
            return Err(RiccatiError::NoStabilizingSolution {
                reason: "U11 of the stable invariant subspace is exactly singular ((A, B) not stabilizable?)".into(),
            });
        }
    };
    let rcond = 1.0 / (u11n * inv.norm1());
    if !(rcond > n as f64 * f64::EPSILON) {
        return Err(RiccatiError::NoStabilizingSolution {
            reason: format!(
                "U11 of the stable invariant subspace is numerically singular (rcond₁ = {rcond:e}): \
                 (A, B) not stabilizable?"
            ),
        });
    }
    if rcond < opts.min_rcond {
        return Err(RiccatiError::IllConditionedU11 {
            rcond,
            threshold: opts.min_rcond,
        });
    }
    let mut xt = Dm::zeros(n, n);
    gemm(&mut xt, false, u21.view(), inv.view(), 1.0);
    xt.symmetrize();
    Ok((xt, rcond))
}

/// Inverse by LU with partial pivoting; `None` on an exactly zero pivot.
fn invert(a: &Dm) -> Option<Dm> {
    let n = a.r;
    let mut lu = a.clone();
    let mut piv: Vec<usize> = (0..n).collect();
    for k in 0..n {
        let (mut p, mut best) = (k, 0.0);
        for i in k..n {
            let v = lu[(i, k)].abs();
            if v > best {
                best = v;
                p = i;
            }
        }
        if best == 0.0 {
            return None;
        }
        if p != k {
            for j in 0..n {
                lu.d.swap(k + j * n, p + j * n);
            }
            piv.swap(k, p);
        }
        let pk = lu[(k, k)];
        for i in (k + 1)..n {
            lu[(i, k)] /= pk;
        }
        for j in (k + 1)..n {
            let f = lu[(k, j)];
            if f != 0.0 {
                let (lo, hi) = lu.d.split_at_mut(j * n);
                let lk = &lo[k * n..(k + 1) * n];
                for (x, l) in hi[k + 1..n].iter_mut().zip(&lk[k + 1..n]) {
                    *x -= f * l;
                }
            }
        }
    }
    // solve for each column of P·I
    let mut inv = Dm::zeros(n, n);
    for (col, &pi) in piv.iter().enumerate() {
        // column e_pi of the permuted identity goes to column pi of inv: A⁻¹ e_pi
        let _ = col;
        let mut x = vec![0.0; n];
        // P·A = L·U, A⁻¹·e_pi = U⁻¹ L⁻¹ P e_pi; P e_pi = e_col where piv[col] = pi
        x[col] = 1.0;
        for k in 0..n {
            let xk = x[k];
            if xk != 0.0 {
                for i in (k + 1)..n {
                    x[i] -= lu[(i, k)] * xk;
                }
            }
        }
        for k in (0..n).rev() {
            x[k] /= lu[(k, k)];
            let xk = x[k];
            for i in 0..k {
                x[i] -= lu[(i, k)] * xk;
            }
        }
        inv.col_mut(pi).copy_from_slice(&x);
    }
    Some(inv)
}

/// `‖Ĥ‖₁` of the Hamiltonian `[[A, −G], [−Q, −Aᵀ]]` of `p`, without forming it.
fn hamiltonian_norm1(p: &Problem) -> f64 {
    let n = p.n;
    let mut best = 0.0f64;
    for j in 0..n {
        let c1: f64 = p.a.col(j).iter().chain(p.q.col(j)).map(|x| x.abs()).sum();
        let c2: f64 = p.g.col(j).iter().map(|x| x.abs()).sum::<f64>()
            + (0..n).map(|k| p.a[(j, k)].abs()).sum::<f64>();
        best = best.max(c1).max(c2);
    }
    best
}

/// Diagnostics and final checks shared by [`care`] and [`care_warm`]; `xb` is `X̂`, `x` the
/// unscaled `X` with its relative residual `rel`. With `axis = Some((band, separation))` (SDA
/// path) every closed-loop eigenvalue must also satisfy `|Re λ| > band` (the imaginary-axis test
/// of the Schur method; else [`RiccatiError::ImaginaryAxisEigenvalues`]) and
/// `|Re λ| ≥ separation` (else [`RiccatiError::SdaFailed`]).
#[allow(clippy::too_many_arguments)]
fn finish(
    sc: &Scaled,
    xb: &Dm,
    x: &Dm,
    rel: f64,
    rcond: f64,
    steps: usize,
    method: CareMethod,
    opts: &CareOptions,
    axis: Option<(f64, f64)>,
    certified: Option<f64>,
    out: MatMut<'_, f64>,
) -> Result<CareInfo, RiccatiError> {
    if !x.all_finite() {
        return Err(RiccatiError::NoStabilizingSolution {
            reason: "the computed X is not finite".into(),
        });
    }
    if let Some(bound) = certified.filter(|b| *b < 0.0 && axis.is_none() && !opts.estimate_sep) {
        x.write_faer(out);
        return Ok(CareInfo {
            relative_residual: rel,
            closed_loop_max_real: bound,
            condition_estimate: rcond,
            sep_estimate: f64::NAN,
            refinement_steps: steps,
            method,
        });
    }
    let mut xw = Dm::zeros(sc.pb.n, sc.pb.w.c);
    // eigenvalues and sep are orthogonally invariant: the Schur form without Schur vectors,
    // and without the Schur form when only the eigenvalues are needed
    let ac = sc.pb.closed_loop(xb, &mut xw);
    let t = if opts.estimate_sep {
        schur_form_only(ac)?
    } else {
        eigenvalue_blocks(ac)?
    };
    let (cl, min_abs_real) = schur_abscissa(&t);
    if !(cl < 0.0) {
        return Err(RiccatiError::NoStabilizingSolution {
            reason: format!("max Re λ(A − BR⁻¹BᵀX) = {cl:e} is not negative"),
        });
    }
    if let Some((threshold, separation)) = axis {
        if !(min_abs_real > threshold) {
            return Err(RiccatiError::ImaginaryAxisEigenvalues {
                min_abs_real,
                threshold,
                stable: sc.pb.n,
                n: sc.pb.n,
            });
        }
        if !(min_abs_real >= separation) {
            return Err(RiccatiError::SdaFailed {
                reason: format!(
                    "closed-loop min |Re λ| = {min_abs_real:e} is below sda_min_separation·‖H‖₁ = \
                     {separation:e}: the doubling result is not trusted this close to the axis"
                ),
            });
        }
    }
    let sep = if opts.estimate_sep {
        sep_estimate(&t)
    } else {
        f64::NAN
    };
    x.write_faer(out);
    Ok(CareInfo {
        relative_residual: rel,
        closed_loop_max_real: cl,
        condition_estimate: rcond,
        sep_estimate: sep,
        refinement_steps: steps,
        method,
    })
}

/// The Lyapunov certificate of [`CareOptions::stability_certificate`] for the closed loop of
/// `x` (scaled problem `p`, `res` its residual's products at `x`): the bound
/// `−λ_min(W)/(2λ_max(X))` on `max Re λ(A − GX)` when `X ≻ 0` and `W = 2XGX − (AᵀX + XA) ≻ 0`
/// are proved by Cholesky factorizations of `X − δ_X I` and `W − δ_W I`, `None` otherwise. The
/// shifts bound the rounding: `δ_W = 4(n + 2)ε(2‖A‖_F‖X‖_F + 2 tr XGX)` (the products
/// `XA` and `(XW)(XW)ᵀ`, `‖XW‖_F² = tr XGX`), `δ_X = 4(n + 2)ε‖X‖_F`; then
/// `λ_min(W) ≥ δ_W + 1/‖L⁻¹‖_F²` for the factor `L` of `W − δ_W I`, and `λ_max(X) ≤ ‖X‖₁`.
fn lyapunov_certificate(p: &Problem, x: &Dm, res: &Resid, cs: &mut CertScratch) -> Option<f64> {
    let n = x.r;
    if cs.lx.r != n {
        *cs = CertScratch::new(n);
    }
    let CertScratch { lx, w, y, chol } = cs;
    let fro = |m: &Dm| m.d.iter().map(|v| v * v).sum::<f64>().sqrt();
    let c = 4.0 * (n as f64 + 2.0) * f64::EPSILON;
    let tr_xgx: f64 = (0..n).map(|i| res.xgx[(i, i)]).sum();
    let (xf, af) = (fro(x), fro(&p.a));
    let dw = c * (2.0 * af * xf + 2.0 * tr_xgx.abs());
    let dx = c * xf;
    lx.d.copy_from_slice(&x.d);
    for i in 0..n {
        lx[(i, i)] -= dx;
    }
    cholesky_lower_in_place_in(lx, chol).ok()?;
    for ((wi, gi), li) in w.d.iter_mut().zip(&res.xgx.d).zip(&res.lin.d) {
        *wi = 2.0 * gi - li;
    }
    for i in 0..n {
        w[(i, i)] -= dw;
    }
    cholesky_lower_in_place_in(w, chol).ok()?;
    // ‖L⁻¹‖_F² by forward substitution, column j of L⁻¹ from row j down (lower triangle only;
    // every y[k] read is written before, in the same column)
    let mut inv_fro2 = 0.0;
    for j in 0..n {
        for i in j..n {
            let mut v = if i == j { 1.0 } else { 0.0 };
            for k in j..i {
                v -= w[(i, k)] * y[k];
            }
            y[i] = v / w[(i, i)];
            inv_fro2 += y[i] * y[i];
        }
    }
    let lmin = dw + 1.0 / inv_fro2;
    let bound = -lmin / (2.0 * x.norm1());
    (bound.is_finite() && bound < 0.0).then_some(bound)
}

/// Scratch of [`lyapunov_certificate`] for order `n`: the two factors and a column of `L⁻¹`.
#[derive(Clone, Debug)]
struct CertScratch {
    lx: Dm,
    w: Dm,
    y: Vec<f64>,
    /// The factorizations' scratch (also lent to `R`'s by [`care_warm_in_place`]).
    chol: Vec<std::mem::MaybeUninit<u8>>,
}

impl CertScratch {
    fn new(n: usize) -> Self {
        Self {
            lx: Dm::zeros(n, n),
            w: Dm::zeros(n, n),
            y: vec![0.0; n],
            chol: cholesky_scratch(n),
        }
    }
}

/// [`CareSolution::sep_estimate`] `1/‖Z‖_F`, `A_cᵀZ + ZA_c = −I`, from the standardized real
/// Schur form `T = UᵀA_cU` alone: `UᵀIU = I`, so `Y = UᵀZU` solves `TᵀY + YT = −I` (the symmetric
/// Bartels–Stewart kernel) and `‖Z‖_F = ‖Y‖_F`, without the Schur vectors. `0` when the kernel
/// finds `λ_i + λ_j ≈ 0`.
fn sep_estimate(t: &Dm) -> f64 {
    let n = t.r;
    let mut y = Dm::zeros(n, n);
    for i in 0..n {
        y[(i, i)] = -1.0;
    }
    if lyap_symmetric(t, &mut y, sylv_smin(t, t)).is_err() {
        return 0.0;
    }
    1.0 / y.d.iter().map(|v| v * v).sum::<f64>().sqrt()
}

/// Unscales `X̂` and evaluates the relative residual of the original problem from the residual
/// of `X̂` on the scaled one (`res`, computed here when `None`). `X = s·D⁻¹X̂D⁻¹`, `Â = D⁻¹AD`,
/// `Ŵ = √s·D⁻¹W`, `Q̂ = DQD/s` with powers of two, so every entry of `R̂`, `ÂᵀX̂ + X̂Â` and
/// `X̂ĜX̂` is the original problem's one times `d_i·d_j/s`, exactly (rounding commutes with
/// power-of-two scaling, barring underflow): the 1-norms of the original parts follow entrywise,
/// as [`care_relative_residual`] on `X` would evaluate them.
fn unscale_residual(sc: &Scaled, xb: &Dm, res: Option<&Resid>) -> (Dm, f64) {
    let p = &sc.pb;
    let mut x = Dm::zeros(xb.r, xb.c);
    let rel = match res {
        Some(res) => unscale_residual_into(sc, xb, res, &mut x, &mut Vec::new()),
        None => {
            let mut res = Resid::new(p.n);
            let mut xw = Dm::zeros(p.n, p.w.c);
            sc.pb.residual_into(xb, &mut xw, &mut res);
            unscale_residual_into(sc, xb, &res, &mut x, &mut Vec::new())
        }
    };
    (x, rel)
}

/// [`unscale_residual`] with the residual given, `X` written into `x` (`inv_d`: scratch).
fn unscale_residual_into(
    sc: &Scaled,
    xb: &Dm,
    res: &Resid,
    x: &mut Dm,
    inv_d: &mut Vec<f64>,
) -> f64 {
    let p = &sc.pb;
    sc.unscale_into(xb, x, inv_d);
    let inv_d = &*inv_d;
    let norm1 = |m: &Dm| {
        (0..p.n)
            .map(|j| {
                let f = sc.s * inv_d[j];
                m.col(j)
                    .iter()
                    .zip(inv_d.iter())
                    .map(|(v, di)| (v * (f * di)).abs())
                    .sum::<f64>()
            })
            .fold(0.0, f64::max)
    };
    let num = norm1(&res.r);
    let den = sc.q_norm1 + norm1(&res.lin) + norm1(&res.xgx);
    if num == 0.0 { 0.0 } else { num / den }
}

/// Lower Cholesky factor `R = L·Lᵀ` of the symmetric `r` into `l` (m×m, strict upper triangle
/// zero) by [`cholesky_lower_in_place_in`] on `(R + Rᵀ)/2`; `Err((j, d))` for the first pivot
/// `d = l_jj²` (`= r_jj − Σ_{k<j} l_jk²`) that is not above `m·eps·max |diag r|` (R not
/// numerically positive definite). When faer stops at a non-positive pivot j, `d` is evaluated
/// from the factor of the leading j×j block: `d = r_jj − ‖L₁₁⁻¹·r_{0..j, j}‖²`.
/// The factorization's scratch is `buf` ([`cholesky_lower_in_place_in`]).
fn cholesky_r_in(
    r: &Dm,
    l: &mut Dm,
    buf: &mut Vec<std::mem::MaybeUninit<u8>>,
) -> Result<(), (usize, f64)> {
    let m = r.r;
    let maxdiag = (0..m).map(|i| r[(i, i)].abs()).fold(0.0, f64::max);
    let thr = m as f64 * f64::EPSILON * maxdiag;
    l.d.copy_from_slice(&r.d);
    l.symmetrize();
    let failed = cholesky_lower_in_place_in(l, buf).err();
    for j in 0..failed.unwrap_or(m) {
        let d = l[(j, j)] * l[(j, j)];
        if !(d > thr) || maxdiag == 0.0 {
            return Err((j, d));
        }
    }
    if let Some(j) = failed {
        let mut y = Dm::zeros(j, 1);
        for i in 0..j {
            y.d[i] = 0.5 * (r[(i, j)] + r[(j, i)]);
        }
        let l11 = Dm::from_faer(l.view().submatrix(0, 0, j, j));
        solve_lower_triangular_in_place(l11.view(), y.view_mut(), Par::Seq);
        let d = r[(j, j)] - y.d.iter().map(|v| v * v).sum::<f64>();
        return Err((j, d));
    }
    for j in 1..m {
        for i in 0..j {
            l[(i, j)] = 0.0;
        }
    }
    Ok(())
}

/// `rcond₁(U11)` of the orthonormal basis `[I; X̂]·L⁻ᵀ` of the stable invariant subspace,
/// `L·Lᵀ = I + X̂²` (Cholesky): `U11 = L⁻ᵀ`, so `‖U11‖₁ = ‖L⁻¹‖_∞`, `‖U11⁻¹‖₁ = ‖L‖_∞`.
fn graph_basis_rcond(xb: &Dm) -> f64 {
    let n = xb.r;
    // I + X̂², then its Cholesky factor L in place of the lower triangle (the strict upper
    // triangle is left as the product wrote it, unused); I + X̂² ⪰ I, so every pivot is ≥ 1 in
    // exact arithmetic
    let mut l = Dm::zeros(n, n);
    gemm(&mut l, false, xb.view(), xb.view(), 1.0);
    for i in 0..n {
        l[(i, i)] += 1.0;
    }
    if cholesky_lower_in_place(&mut l).is_err() {
        return 0.0;
    }
    // ‖L‖_∞: the row sums of the lower triangle, accumulated column by column
    let mut rl = vec![0.0f64; n];
    for (j, col) in l.d.chunks_exact(n).enumerate() {
        for (r, v) in rl[j..].iter_mut().zip(&col[j..]) {
            *r += v.abs();
        }
    }
    let norm_l = rl.iter().fold(0.0f64, |m, v| m.max(*v));
    // ‖L⁻¹‖_∞: L⁻¹ by forward substitution on the identity (lower triangular), its entries
    // summed by rows
    let mut li = Dm::eye(n);
    solve_lower_triangular_in_place(l.view(), li.view_mut(), Par::Seq);
    rl.fill(0.0);
    for (c, col) in li.d.chunks_exact(n).enumerate() {
        for (r, v) in rl[c..].iter_mut().zip(&col[c..]) {
            *r += v.abs();
        }
    }
    let norm_li = rl.iter().fold(0.0f64, |m, v| m.max(*v));
    1.0 / (norm_l * norm_li)
}

/// Stabilizing solution of the CARE `AᵀX + XA − XBR⁻¹BᵀX + Q = 0` (A n×n, B n×m, Q n×n
/// symmetric, R m×m symmetric positive definite), `G = BR⁻¹Bᵀ`. After optional
/// scaling/balancing ([`CareOptions::balance`]) the algorithm of [`CareOptions::algorithm`] runs:
/// by default ([`CareAlgorithm::Auto`]) the structure-preserving doubling algorithm (Chu, Fan &
/// Lin 2005) on n×n matrices, accepted under the checks listed at [`CareAlgorithm::Auto`], else the
/// ordered real Schur method on the Hamiltonian `H = [[A, −G], [−Q, −Aᵀ]]` (Laub 1979; cf.
/// SLICOT `SB02MD`): Hessenberg + Francis QR, reordering of the n stable eigenvalues to the top
/// (Bai–Demmel swaps), `X = U21·U11⁻¹`. Either result gets optional Newton–Kleinman refinement
/// with exact line search (Benner & Byers 1998). `X` is symmetrized. [`CareSolution::method`]
/// says which algorithm produced `X`.
///
/// The convenience form of [`care_in_place`]: it allocates the solution and a
/// [`CareWorkspace`] per call (fresh memory every time: repeated solves of one size are faster
/// through [`care_in_place`] with a held workspace, the `care_in_place` rows of
/// `cargo bench -p ffsm-riccati --bench riccati`).
pub fn care(
    a: MatRef<'_, f64>,
    b: MatRef<'_, f64>,
    q: MatRef<'_, f64>,
    r: MatRef<'_, f64>,
    opts: &CareOptions,
) -> Result<CareSolution, RiccatiError> {
    let (n, m) = (a.nrows(), b.ncols());
    let mut x = Mat::zeros(n, n);
    let mut ws = CareWorkspace::new(n, m);
    let info = care_in_place(a, b, q, r, opts, x.as_mut(), &mut ws)?;
    Ok(CareSolution::from_parts(x, info))
}

/// The core of [`care`]: the same solve, the stabilizing `X` written into `x` (n×n; written only
/// on success) with the caller's [`CareWorkspace`] (re-sized, allocating, if it was made for
/// another `(n, m)`), returning the diagnostics. Errors: those of [`care`], and
/// [`RiccatiError::DimensionMismatch`] when `x` is not n×n.
pub fn care_in_place(
    a: MatRef<'_, f64>,
    b: MatRef<'_, f64>,
    q: MatRef<'_, f64>,
    r: MatRef<'_, f64>,
    opts: &CareOptions,
    x: MatMut<'_, f64>,
    ws: &mut CareWorkspace,
) -> Result<CareInfo, RiccatiError> {
    let p = Problem::new(a, b, q, r)?;
    check_out(&x, p.n)?;
    ws.fit(p.n, p.w.c);
    let sc = Scaled::new(p, opts.balance);
    match opts.algorithm {
        CareAlgorithm::Schur => solve_schur(&sc, opts, x, ws),
        CareAlgorithm::Sda => solve_sda(&sc, opts, x, ws),
        CareAlgorithm::Auto => {
            let mut x = x;
            match solve_sda(&sc, opts, x.as_mut(), ws) {
                Ok(s) => Ok(s),
                Err(e @ RiccatiError::IllConditionedU11 { .. }) => Err(e),
                Err(_) => solve_schur(&sc, opts, x, ws),
            }
        }
    }
}

/// [`RiccatiError::DimensionMismatch`] unless the output `x` is n×n.
fn check_out(x: &MatMut<'_, f64>, n: usize) -> Result<(), RiccatiError> {
    if x.nrows() != n || x.ncols() != n {
        return Err(RiccatiError::DimensionMismatch {
            what: "output X",
            expected: (n, n),
            got: (x.nrows(), x.ncols()),
        });
    }
    Ok(())
}

fn solve_schur(
    sc: &Scaled,
    opts: &CareOptions,
    out: MatMut<'_, f64>,
    ws: &mut CareWorkspace,
) -> Result<CareInfo, RiccatiError> {
    let (mut xb, rcond) = schur_method(&sc.pb, opts)?;
    let mut steps = 0;
    let mut res = None;
    if opts.refine && opts.max_refine_steps > 0 {
        // A refinement failure keeps the Schur solution; `finish` checks it.
        if let Ok(o) = ws.with_newton(|w| {
            newton(
                &sc.pb,
                &mut xb,
                opts.max_refine_steps,
                opts.tol,
                None,
                true,
                w,
            )
        }) {
            steps = o.steps;
            res = Some(o.res);
        }
    }
    let (x, rel) = unscale_residual(sc, &xb, res.as_ref());
    if let Some(r) = res {
        ws.newton.keep(r);
    }
    finish(
        sc,
        &xb,
        &x,
        rel,
        rcond,
        steps,
        CareMethod::Schur,
        opts,
        None,
        None,
        out,
    )
}

/// SDA on the scaled problem, optional Newton refinement, then the acceptance checks of
/// [`CareAlgorithm::Auto`].
fn solve_sda(
    sc: &Scaled,
    opts: &CareOptions,
    out: MatMut<'_, f64>,
    ws: &mut CareWorkspace,
) -> Result<CareInfo, RiccatiError> {
    let pb = &sc.pb;
    let refined = opts.refine && opts.max_refine_steps > 0;
    let sda_out =
        sda(&pb.a, &pb.g, &pb.q, opts.sda_max_iter, refined, &mut ws.sda).map_err(|f| {
            RiccatiError::SdaFailed {
                reason: f.to_string(),
            }
        })?;
    let mut xb = sda_out.x;
    let mut steps = 0;
    let mut res = None;
    if refined
        && let Ok(o) = ws.with_newton(|w| {
            newton(
                pb,
                &mut xb,
                opts.max_refine_steps,
                opts.tol,
                Some(sda_out.gamma),
                true,
                w,
            )
        })
    {
        steps = o.steps;
        res = Some(o.res);
    }
    let (x, rel) = unscale_residual(sc, &xb, res.as_ref());
    if let Some(r) = res {
        ws.newton.keep(r);
    }
    if !(rel <= opts.sda_accept_tol) {
        return Err(RiccatiError::SdaFailed {
            reason: format!(
                "relative residual {rel:e} after {} doubling and {steps} Newton steps exceeds \
                 sda_accept_tol = {:e}",
                sda_out.iterations, opts.sda_accept_tol
            ),
        });
    }
    let rcond = graph_basis_rcond(&xb);
    if !(rcond > pb.n as f64 * f64::EPSILON) {
        return Err(RiccatiError::SdaFailed {
            reason: format!("U11 of the stable subspace basis is numerically singular ({rcond:e})"),
        });
    }
    if rcond < opts.min_rcond {
        return Err(RiccatiError::IllConditionedU11 {
            rcond,
            threshold: opts.min_rcond,
        });
    }
    let hn = hamiltonian_norm1(pb);
    finish(
        sc,
        &xb,
        &x,
        rel,
        rcond,
        steps,
        CareMethod::Sda,
        opts,
        Some((opts.imag_axis_tol * hn, opts.sda_min_separation * hn)),
        None,
        out,
    )
}

/// CARE by Newton–Kleinman from the initial guess `x0` (Kleinman 1968, with the exact line search
/// of Benner & Byers 1998): each step solves `A_kᵀN + NA_k = −R(X_k)`, `A_k = A − GX_k`, by the
/// squared Smith iteration (Bartels–Stewart on the real Schur form when that does not converge,
/// which also decides stability). `x0` must make `A − BR⁻¹Bᵀx0` stable (e.g. the previous SDRE
/// step's solution). If it does not, or Newton does not reach [`CareOptions::warm_accept_tol`],
/// falls back to the Schur method of [`care`] ([`CareAlgorithm::Schur`]) when
/// [`CareOptions::warm_fallback`] is set, else returns
/// [`RiccatiError::InitialGuessNotStabilizing`] / [`RiccatiError::NewtonNoConvergence`].
///
/// The convenience form of [`care_warm_in_place`]: it allocates the solution and a
/// [`CareWorkspace`] per call (repeated solves of one size are faster through
/// [`care_warm_in_place`] with a held workspace).
pub fn care_warm(
    a: MatRef<'_, f64>,
    b: MatRef<'_, f64>,
    q: MatRef<'_, f64>,
    r: MatRef<'_, f64>,
    x0: MatRef<'_, f64>,
    opts: &CareOptions,
) -> Result<CareSolution, RiccatiError> {
    let (n, m) = (a.nrows(), b.ncols());
    let mut x = x0.to_owned();
    let mut ws = CareWorkspace::new(n, m);
    let info = care_warm_in_place(a, b, q, r, opts, x.as_mut(), &mut ws)?;
    Ok(CareSolution::from_parts(x, info))
}

/// The core of [`care_warm`]: `x` holds the initial guess `X0` on entry and the solution on
/// success (left as it was on error), solved with the caller's [`CareWorkspace`] (re-sized,
/// allocating, if it was made for another `(n, m)`); returns the diagnostics. Errors: those of
/// [`care_warm`].
pub fn care_warm_in_place(
    a: MatRef<'_, f64>,
    b: MatRef<'_, f64>,
    q: MatRef<'_, f64>,
    r: MatRef<'_, f64>,
    opts: &CareOptions,
    x: MatMut<'_, f64>,
    ws: &mut CareWorkspace,
) -> Result<CareInfo, RiccatiError> {
    let (n, m) = Problem::check_shapes(a, b, q, r)?;
    ws.fit(n, m);
    // the warm path's own buffers, out of the workspace while the Newton phase borrows it
    let mut wb = std::mem::take(&mut ws.warm);
    let out = warm_with(a, b, q, r, opts, x, ws, &mut wb);
    ws.warm = wb;
    out
}

/// [`care_warm_in_place`] on the workspace's warm-path buffers `wb` (sized for the problem).
#[allow(clippy::too_many_arguments)]
fn warm_with(
    a: MatRef<'_, f64>,
    b: MatRef<'_, f64>,
    q: MatRef<'_, f64>,
    r: MatRef<'_, f64>,
    opts: &CareOptions,
    x: MatMut<'_, f64>,
    ws: &mut CareWorkspace,
    wb: &mut WarmBuffers,
) -> Result<CareInfo, RiccatiError> {
    let WarmBuffers {
        sc,
        rc,
        l,
        x0,
        xb,
        bal,
        cert,
        xu,
        inv_d,
    } = wb;
    sc.pb.fill(a, b, q, r, rc, l, &mut cert.chol)?;
    let n = sc.pb.n;
    check_shape("X0", x.as_ref(), n, n)?;
    check_finite("X0", x.as_ref())?;
    x0.copy_from_faer(x.as_ref());
    x0.symmetrize();
    sc.rescale(opts.balance, bal);
    sc.scale_into(x0, xb);
    let sc = &*sc;
    match ws.with_newton(|w| newton(&sc.pb, xb, opts.max_warm_steps, opts.tol, None, false, w)) {
        Ok(o) if o.res.rel <= opts.warm_accept_tol => {
            let steps = o.steps;
            let certified = if opts.stability_certificate && !opts.estimate_sep {
                lyapunov_certificate(&sc.pb, xb, &o.res, cert)
            } else {
                None
            };
            let rel = unscale_residual_into(sc, xb, &o.res, xu, inv_d);
            ws.newton.keep(o.res);
            finish(
                sc,
                xb,
                xu,
                rel,
                f64::NAN,
                steps,
                CareMethod::NewtonFromGuess,
                opts,
                None,
                certified,
                x,
            )
        }
        Ok(o) => {
            let (steps, relative_residual) = (o.steps, o.res.rel);
            ws.newton.keep(o.res);
            if opts.warm_fallback {
                solve_schur(sc, opts, x, ws)
            } else {
                Err(RiccatiError::NewtonNoConvergence {
                    steps,
                    relative_residual,
                })
            }
        }
        Err(e) => {
            if opts.warm_fallback {
                solve_schur(sc, opts, x, ws)
            } else {
                Err(e)
            }
        }
    }
}

/// Relative residual of conventions.md,
/// `‖AᵀX + XA − XBR⁻¹BᵀX + Q‖₁ / (‖Q‖₁ + ‖AᵀX + XA‖₁ + ‖XBR⁻¹BᵀX‖₁)`, for any `X` of matching
/// shape. Returns `NaN` when the inputs are invalid (shapes, non-finite, `R` not SPD).
pub fn care_relative_residual(
    a: MatRef<'_, f64>,
    b: MatRef<'_, f64>,
    q: MatRef<'_, f64>,
    r: MatRef<'_, f64>,
    x: MatRef<'_, f64>,
) -> f64 {
    let Ok(p) = Problem::new(a, b, q, r) else {
        return f64::NAN;
    };
    if x.nrows() != p.n || x.ncols() != p.n {
        return f64::NAN;
    }
    let xd = Dm::from_faer(x);
    let mut res = Resid::new(p.n);
    let mut xw = Dm::zeros(p.n, p.w.c);
    p.residual_into(&xd, &mut xw, &mut res);
    res.rel
}
