//! Bartels–Stewart solvers (Bartels & Stewart 1972; LAPACK `dtrsyl`): the quasi-triangular
//! Sylvester kernel, continuous Lyapunov `AᵀX + XA + Q = 0`, Sylvester `AX + XB = C`, and the
//! factor-once / solve-many [`LyapunovFactor`] with its allocation-free [`LyapunovWorkspace`].

use faer::{Mat, MatMut, MatRef};

use crate::RiccatiError;
use crate::check::{check_finite, check_square};
use crate::dense::{Dm, SmallLu, block_system, dot, gemm, solve_small};
use crate::schur::{block_size, eigenvalues, hessenberg, hqr, hqr_eigenvalues};
use crate::symlyap::{ColumnSystems, padded_height};

/// Real Schur factorization `A = U·T·Uᵀ` (standardized quasi-triangular `T`).
#[derive(Clone, Debug)]
pub(crate) struct SchurFactor {
    pub t: Dm,
    pub u: Dm,
}

impl SchurFactor {
    /// Computes the real Schur form of `a` (Hessenberg reduction + Francis double-shift QR).
    pub fn new(a: Dm) -> Result<Self, RiccatiError> {
        let n = a.r;
        let mut t = a;
        let mut u = Dm::eye(n);
        let (mut v, mut w) = (Vec::new(), Vec::new());
        hessenberg(&mut t, Some(&mut u), &mut v, &mut w);
        hqr(&mut t, Some(&mut u))
            .map_err(|index| RiccatiError::SchurNoConvergence { size: n, index })?;
        Ok(Self { t, u })
    }

    /// Largest real part of the eigenvalues.
    pub fn spectral_abscissa(&self) -> f64 {
        let (mut re, mut im) = (Vec::new(), Vec::new());
        eigenvalues(&self.t, &mut re, &mut im);
        re.into_iter().fold(f64::NEG_INFINITY, f64::max)
    }
}

/// The standardized real Schur form `T` of `a` alone (Hessenberg reduction + Francis double-shift
/// QR, the full quasi-triangular `T` but no Schur vectors): for what is orthogonally invariant,
/// the eigenvalues and the Lyapunov kernel's `TᵀY + YT = F` norms ([`schur_abscissa`]).
pub(crate) fn schur_form_only(a: Dm) -> Result<Dm, RiccatiError> {
    let n = a.r;
    let mut t = a;
    let (mut v, mut w) = (Vec::new(), Vec::new());
    hessenberg(&mut t, None, &mut v, &mut w);
    hqr(&mut t, None).map_err(|index| RiccatiError::SchurNoConvergence { size: n, index })?;
    Ok(t)
}

/// The eigenvalues of `a` only, as the diagonal 1×1 and standardized 2×2 blocks of the returned
/// matrix (Hessenberg reduction, then the QR iteration restricted to the active block,
/// [`hqr_eigenvalues`]): what [`schur_abscissa`] reads, at a fraction of [`schur_form_only`]'s
/// cost, but not a Schur form.
pub(crate) fn eigenvalue_blocks(a: Dm) -> Result<Dm, RiccatiError> {
    let n = a.r;
    let mut t = a;
    let (mut v, mut w) = (Vec::new(), Vec::new());
    hessenberg(&mut t, None, &mut v, &mut w);
    hqr_eigenvalues(&mut t).map_err(|index| RiccatiError::SchurNoConvergence { size: n, index })?;
    Ok(t)
}

/// Largest real part of the eigenvalues of the standardized quasi-triangular `t` and their
/// smallest `|Re λ|`.
pub(crate) fn schur_abscissa(t: &Dm) -> (f64, f64) {
    // the real parts as `eigenvalues` computes them (`(t_kk + t_k+1,k+1)/2` for a 2×2 block),
    // without collecting them
    let n = t.r;
    let (mut mx, mut mn) = (f64::NEG_INFINITY, f64::INFINITY);
    let mut k = 0;
    while k < n {
        let (re, width) = if k + 1 < n && t[(k + 1, k)] != 0.0 {
            (0.5 * (t[(k, k)] + t[(k + 1, k + 1)]), 2)
        } else {
            (t[(k, k)], 1)
        };
        mx = mx.max(re);
        mn = mn.min(re.abs());
        k += width;
    }
    (mx, mn)
}

/// Solves `op(S)·Y + Y·T = F` in place (`F` becomes `Y`) for standardized upper
/// quasi-triangular `S` (m×m) and `T` (n×n), with `op(S) = Sᵀ` when `trans_s` (LAPACK `dtrsyl`
/// with `isgn = +1`). Returns the block position on a (near-)singular diagonal system, i.e. when
/// `λ_i(S) + λ_j(T)` is below `smin` in modulus.
pub(crate) fn trsyl(
    s: &Dm,
    t: &Dm,
    f: &mut Dm,
    trans_s: bool,
    smin: f64,
    pre: Option<&BlockLus>,
) -> Result<(), (usize, usize)> {
    let m = s.r;
    let n = t.r;
    let mut l = 0;
    let mut lb = 0;
    while l < n {
        let nl = block_size(t, l);
        // row blocks in dependency order
        let mut kk = 0;
        let mut kb = 0;
        while kk < m {
            let k;
            let nk;
            if trans_s {
                k = kk;
                nk = block_size(s, k);
            } else {
                // bottom-up: find the block ending at m-1-kk
                let e = m - 1 - kk;
                if e >= 1 && s[(e, e - 1)] != 0.0 {
                    k = e - 1;
                    nk = 2;
                } else {
                    k = e;
                    nk = 1;
                }
            }
            // right-hand side
            let mut rhs = [0.0f64; 4];
            for q in 0..nl {
                for p in 0..nk {
                    let mut v = f[(k + p, l + q)];
                    if trans_s && k > 0 {
                        let sc = &s.col(k + p)[..k];
                        let yc = &f.col(l + q)[..k];
                        v -= dot(sc, yc);
                    }
                    rhs[p + nk * q] = v;
                }
            }
            if nk == 1 && nl == 1 {
                let den = s[(k, k)] + t[(l, l)];
                if !(den.abs() > smin) {
                    return Err((k, l));
                }
                rhs[0] /= den;
            } else if let Some(pre) = pre.filter(|_| trans_s) {
                // prepared factorization of this block pair's system (Lyapunov, S = T)
                pre.lus[kb * pre.nb + lb].ok_or((k, l))?.solve(&mut rhs);
            } else {
                let mut mm = block_system(s, (k, nk), t, (l, nl), trans_s);
                solve_small(&mut mm, &mut rhs, nk * nl, smin).ok_or((k, l))?;
            }
            for q in 0..nl {
                for p in 0..nk {
                    f[(k + p, l + q)] = rhs[p + nk * q];
                }
            }
            if !trans_s && k > 0 {
                // F[0..k, l+q] -= S[0..k, k+p]·Y[k+p, l+q]
                for q in 0..nl {
                    for p in 0..nk {
                        let y = rhs[p + nk * q];
                        if y != 0.0 {
                            let r = f.r;
                            let (sc, fc) =
                                (&s.col(k + p)[..k], &mut f.d[(l + q) * r..(l + q) * r + k]);
                            for (fi, si) in fc.iter_mut().zip(sc) {
                                *fi -= si * y;
                            }
                        }
                    }
                }
            }
            kk += nk;
            kb += 1;
        }
        // F[:, j] -= Y[:, l..l+nl]·T[l..l+nl, j] for j beyond the block
        let r = f.r;
        for j in (l + nl)..n {
            for q in 0..nl {
                let tv = t[(l + q, j)];
                if tv != 0.0 {
                    let (lo, hi) = f.d.split_at_mut(j * r);
                    let yc = &lo[(l + q) * r..(l + q + 1) * r];
                    for (fi, yi) in hi[..r].iter_mut().zip(yc) {
                        *fi -= tv * yi;
                    }
                }
            }
        }
        l += nl;
        lb += 1;
    }
    Ok(())
}

/// Solves `TᵀY + YT = F` in place for a standardized upper quasi-triangular `T` and symmetric
/// `F` (only its upper triangle is read); `Y` is symmetric and returned in full (the symmetric
/// variant of [`trsyl`] with `S = T`, as SLICOT `SB03MY`: only the blocks on and above the
/// diagonal are solved, about half the work). Block `(k, l)`, `k ≤ l`, in column-block order:
/// `T_kkᵀY_kl + Y_klT_ll = F_kl − Σ_{i<k} T_ikᵀY_il − Σ_{j<l} Y_kjT_jl`, the second sum read as
/// `Y_jkᵀ` from the blocks done. Returns the block position when `λ_k + λ_l` is below `smin`.
pub(crate) fn lyap_symmetric(t: &Dm, f: &mut Dm, smin: f64) -> Result<(), (usize, usize)> {
    let n = t.r;
    let mut l0 = 0;
    while l0 < n {
        let nl = block_size(t, l0);
        let mut k0 = 0;
        while k0 <= l0 {
            let nk = block_size(t, k0);
            let mut rhs = [0.0f64; 4];
            for q in 0..nl {
                let lq = l0 + q;
                for p in 0..nk {
                    let kp = k0 + p;
                    let mut v = f[(kp.min(lq), kp.max(lq))];
                    // Σ_{i < k0} T[i, kp]·Y[i, lq]
                    v -= dot(&t.col(kp)[..k0], &f.col(lq)[..k0]);
                    // Σ_{j < l0} Y[kp, j]·T[j, lq] = Σ_j Y[j, kp]·T[j, lq]
                    v -= dot(&f.col(kp)[..l0], &t.col(lq)[..l0]);
                    rhs[p + nk * q] = v;
                }
            }
            if nk == 1 && nl == 1 {
                let den = t[(k0, k0)] + t[(l0, l0)];
                if !(den.abs() > smin) {
                    return Err((k0, l0));
                }
                rhs[0] /= den;
            } else {
                match solve_std_blocks(t, (k0, nk), (l0, nl), &mut rhs, smin) {
                    Some(true) => {}
                    Some(false) => return Err((k0, l0)),
                    None => {
                        let mut mm = block_system(t, (k0, nk), t, (l0, nl), true);
                        solve_small(&mut mm, &mut rhs, nk * nl, smin).ok_or((k0, l0))?;
                    }
                }
            }
            for q in 0..nl {
                for p in 0..nk {
                    let v = rhs[p + nk * q];
                    f[(k0 + p, l0 + q)] = v;
                    f[(l0 + q, k0 + p)] = v;
                }
            }
            k0 += nk;
        }
        l0 += nl;
    }
    Ok(())
}

/// Closed-form solution of the block system `T_kkᵀY + YT_ll = F` (`F` column-major in `rhs`,
/// overwritten by `Y`) when the 2×2 blocks among `T_kk`, `T_ll` are standardized complex pairs
/// `[[a, b], [c, a]]`, `bc < 0` (LAPACK `dlanv2` form) and at least one block is 2×2. With
/// `T_kkᵀ = a₁I + M`, `T_ll = a₂I + N` (`M² = b₁c₁I = pI`, `N² = b₂c₂I = qI`; `p = 0` / `M = 0`
/// for a 1×1 block) the operators `𝒜Y = MY` and `ℬY = YN` commute, so with `s = a₁ + a₂`,
/// `(s + 𝒜 + ℬ)(s − 𝒜 − ℬ)(σ + 2𝒜ℬ) = σ² − 4pq`, `σ = s² − p − q`:
/// `Y = (s − 𝒜 − ℬ)(σF + 2MFN) / (σ² − 4pq)` (a 1×2 or 2×1 system reduces to
/// `Y = (s − 𝒜 − ℬ)F/(s² − p − q)`). The denominator is formed as the product of the squared
/// moduli of the eigenvalue sums, `(s² + (√P − √Q)²)(s² + (√P + √Q)²)`, `P = −p`, `Q = −q`,
/// without cancellation. `Some(false)` when the smallest `|λ_k + λ_l|` is not above `smin`;
/// `None` when the blocks are not of that form (the caller then uses the generic kernel).
fn solve_std_blocks(
    t: &Dm,
    (k, nk): (usize, usize),
    (l, nl): (usize, usize),
    rhs: &mut [f64; 4],
    smin: f64,
) -> Option<bool> {
    // (a, off-diagonal of Tᵀ below / above, −product) of each block; M = [[0, c], [b, 0]] for
    // T_kkᵀ, N = [[0, b], [c, 0]] for T_ll
    let blk = |j: usize, nb: usize| -> Option<(f64, f64, f64, f64)> {
        if nb == 1 {
            return Some((t[(j, j)], 0.0, 0.0, 0.0));
        }
        let (a, d, b, c) = (t[(j, j)], t[(j + 1, j + 1)], t[(j, j + 1)], t[(j + 1, j)]);
        let pp = -(b * c);
        (a == d && pp > 0.0).then_some((a, b, c, pp))
    };
    let (a1, b1, c1, pp) = blk(k, nk)?;
    let (a2, b2, c2, qq) = blk(l, nl)?;
    let s = a1 + a2;
    let (rp, rq) = (pp.sqrt(), qq.sqrt());
    let dmin = s * s + (rp - rq) * (rp - rq);
    if !(dmin.sqrt() > smin) {
        return Some(false);
    }
    // Y ↦ MY, Y ↦ YN on nk×nl column-major 2×2 storage (index p + nk·q)
    let m_left = |y: &[f64; 4]| -> [f64; 4] {
        if nk == 1 {
            [0.0; 4]
        } else {
            // rows: (MY)[0, j] = c₁·Y[1, j], (MY)[1, j] = b₁·Y[0, j]
            let mut o = [0.0; 4];
            for q in 0..nl {
                o[2 * q] = c1 * y[2 * q + 1];
                o[2 * q + 1] = b1 * y[2 * q];
            }
            o
        }
    };
    let n_right = |y: &[f64; 4]| -> [f64; 4] {
        if nl == 1 {
            [0.0; 4]
        } else {
            // columns: (YN)[i, 0] = Y[i, 1]·c₂, (YN)[i, 1] = Y[i, 0]·b₂
            let mut o = [0.0; 4];
            for p in 0..nk {
                o[p] = y[p + nk] * c2;
                o[p + nk] = y[p] * b2;
            }
            o
        }
    };
    let m = nk * nl;
    let g = if nk == 2 && nl == 2 {
        let sigma = s * s + pp + qq;
        let den = dmin * (s * s + (rp + rq) * (rp + rq));
        let mfn = m_left(&n_right(rhs));
        let mut g = [0.0; 4];
        for i in 0..m {
            g[i] = (sigma * rhs[i] + 2.0 * mfn[i]) / den;
        }
        g
    } else {
        let den = dmin;
        let mut g = [0.0; 4];
        for i in 0..m {
            g[i] = rhs[i] / den;
        }
        g
    };
    let (mg, gn) = (m_left(&g), n_right(&g));
    for i in 0..m {
        rhs[i] = s * g[i] - mg[i] - gn[i];
    }
    Some(true)
}

/// Complete-pivoting LU factors of the diagonal-block systems `T_kkᵀY + YT_ll = F` of the
/// Lyapunov kernel ([`trsyl`] with `S = T`, `trans_s`), one per block pair `(k, l)` (`None`
/// where the system is singular to `smin`): computed once per [`LyapunovFactor`], so that a
/// solve only substitutes (the factor-once form of LAPACK `dlasy2`).
#[derive(Clone, Debug)]
pub(crate) struct BlockLus {
    nb: usize,
    lus: Vec<Option<SmallLu>>,
}

impl BlockLus {
    fn new(t: &Dm, smin: f64) -> Self {
        let n = t.r;
        let mut starts = Vec::new();
        let mut k = 0;
        while k < n {
            starts.push(k);
            k += block_size(t, k);
        }
        let nb = starts.len();
        let mut lus = Vec::with_capacity(nb * nb);
        for &k in &starts {
            let nk = block_size(t, k);
            for &l in &starts {
                let nl = block_size(t, l);
                lus.push(SmallLu::factor(
                    block_system(t, (k, nk), t, (l, nl), true),
                    nk * nl,
                    smin,
                ));
            }
        }
        Self { nb, lus }
    }
}

/// Singularity threshold for `λ_i + λ_j` in the Bartels–Stewart kernel: `8·n·eps·max|T|`.
pub(crate) fn sylv_smin(s: &Dm, t: &Dm) -> f64 {
    let n = s.r.max(t.r) as f64;
    (8.0 * n * f64::EPSILON * s.max_abs().max(t.max_abs())).max(f64::MIN_POSITIVE)
}

/// Workspace for [`LyapunovFactor::solve_into`] and [`LyapunovFactor::solve_schur_symmetric`]:
/// two n×n scratch matrices and the padded columns of the prepared symmetric kernel, reused
/// across solves so that a solve performs no heap allocation.
#[derive(Clone, Debug)]
pub struct LyapunovWorkspace {
    c: Dm,
    w: Dm,
    /// `Y` with padded columns (`h·n`, [`padded_height`]; empty above its order limit).
    y: Vec<f64>,
}

impl LyapunovWorkspace {
    /// Workspace for problems of order `n`.
    pub fn new(n: usize) -> Self {
        Self {
            c: Dm::zeros(n, n),
            w: Dm::zeros(n, n),
            y: vec![0.0; padded_height(n).map_or(0, |h| h * n)],
        }
    }
}

/// Factor-once / solve-many solver of the continuous Lyapunov equation `AᵀX + XA + Q = 0`
/// (Bartels–Stewart, LAPACK `dtrsyl` on the real Schur form `A = U·T·Uᵀ`; the solve-many form
/// of SLICOT `SB03MD`). [`LyapunovFactor::new`] computes the Schur form once; each solve costs
/// two orthogonal transformations `UᵀQU`, `UYUᵀ` and one quasi-triangular back-substitution.
/// With [`LyapunovFactor::prepare_column_systems`] (orders ≤ 32) a symmetric solve, in the
/// original or in the Schur coordinates ([`LyapunovFactor::solve_schur_symmetric`]), runs the
/// symmetric kernel whose column blocks are products with inverses prepared once (the form that
/// makes many solves per Schur form cheap, as the Taylor SDRE's control steps).
#[derive(Clone, Debug)]
pub struct LyapunovFactor {
    f: SchurFactor,
    smin: f64,
    blocks: BlockLus,
    cols: Option<ColumnSystems>,
}

impl LyapunovFactor {
    /// Factors `a` (square, finite). Errors: [`RiccatiError::DimensionMismatch`],
    /// [`RiccatiError::NonFinite`], [`RiccatiError::SchurNoConvergence`].
    pub fn new(a: MatRef<'_, f64>) -> Result<Self, RiccatiError> {
        check_square("A", a)?;
        check_finite("A", a)?;
        Ok(Self::from_schur(SchurFactor::new(Dm::from_faer(a))?))
    }

    pub(crate) fn from_schur(f: SchurFactor) -> Self {
        let smin = sylv_smin(&f.t, &f.t);
        let blocks = BlockLus::new(&f.t, smin);
        Self {
            f,
            smin,
            blocks,
            cols: None,
        }
    }

    /// Prepares the column systems of the symmetric kernel (n ≤ 32; a no-op above): the inverse
    /// of each column block's map `Y ↦ T[:l₀, :l₀]ᵀY + YT_ll` and of each diagonal block's
    /// system, about `Σ (l₀·n_l)³` flops once, after which every symmetric solve's column block
    /// is a product. Errors: [`RiccatiError::SingularSylvester`] when a system is singular
    /// (`λ_i + λ_j ≈ 0`).
    pub fn prepare_column_systems(&mut self) -> Result<(), RiccatiError> {
        if self.cols.is_none() {
            self.cols = ColumnSystems::new(&self.f.t, self.smin)
                .map_err(|(row, col)| RiccatiError::SingularSylvester { row, col })?;
        }
        Ok(())
    }

    /// The orthogonal Schur vectors `U` of `A = U·T·Uᵀ`.
    pub fn schur_vectors(&self) -> MatRef<'_, f64> {
        self.f.u.view()
    }

    /// The standardized upper quasi-triangular Schur form `T` of `A = U·T·Uᵀ` (1×1 and 2×2
    /// diagonal blocks, the latter complex pairs `[[a, b], [c, a]]`, `bc < 0`).
    pub fn schur_form(&self) -> MatRef<'_, f64> {
        self.f.t.view()
    }

    /// Solves `TᵀY + YT = F` in the Schur coordinates (`Y = UᵀXU` for `AᵀX + XA = UFUᵀ`) for a
    /// symmetric `F`, of which only the upper triangle is read; `f` becomes the full, exactly
    /// symmetric `Y`. With prepared column systems and contiguous columns of `f` the prepared
    /// kernel runs (no allocation), else the symmetric substitution kernel (block `(k, l)`,
    /// `k ≤ l`, as SLICOT `SB03MY`) in the workspace. Errors: dimension mismatch, and
    /// [`RiccatiError::SingularSylvester`] on the substitution path when `λ_i + λ_j ≈ 0` (the
    /// prepared path checked that when preparing).
    pub fn solve_schur_symmetric(
        &self,
        mut f: MatMut<'_, f64>,
        ws: &mut LyapunovWorkspace,
    ) -> Result<(), RiccatiError> {
        let n = self.dim();
        if f.nrows() != n || f.ncols() != n {
            return Err(RiccatiError::DimensionMismatch {
                what: "F",
                expected: (n, n),
                got: (f.nrows(), f.ncols()),
            });
        }
        if ws.c.r != n {
            *ws = LyapunovWorkspace::new(n);
        }
        if let Some(cols) = &self.cols {
            cols.solve(&self.f.t, f, &mut ws.y);
            return Ok(());
        }
        ws.w.copy_from_faer(f.as_ref());
        lyap_symmetric(&self.f.t, &mut ws.w, self.smin)
            .map_err(|(row, col)| RiccatiError::SingularSylvester { row, col })?;
        ws.w.write_faer(f.as_mut());
        Ok(())
    }

    /// Order of `A`.
    pub fn dim(&self) -> usize {
        self.f.t.r
    }

    /// Largest real part of the eigenvalues of `A` (from the Schur form).
    pub fn spectral_abscissa(&self) -> f64 {
        self.f.spectral_abscissa()
    }

    /// Solves `AᵀX + XA + Q = 0` and returns `X` (allocating). If `Q` is symmetric the returned
    /// `X` is exactly symmetric. Errors: dimension mismatch, non-finite `Q`, and
    /// [`RiccatiError::SingularSylvester`] when `λ_i(A) + λ_j(A) ≈ 0`.
    pub fn solve(&self, q: MatRef<'_, f64>) -> Result<Mat<f64>, RiccatiError> {
        let n = self.dim();
        let mut out = Mat::zeros(n, n);
        let mut ws = LyapunovWorkspace::new(n);
        self.solve_into(q, out.as_mut(), &mut ws)?;
        Ok(out)
    }

    /// Allocation-free solve of `AᵀX + XA + Q = 0` into `out` using the caller's workspace.
    pub fn solve_into(
        &self,
        q: MatRef<'_, f64>,
        out: MatMut<'_, f64>,
        ws: &mut LyapunovWorkspace,
    ) -> Result<(), RiccatiError> {
        let n = self.dim();
        if q.nrows() != n || q.ncols() != n {
            return Err(RiccatiError::DimensionMismatch {
                what: "Q",
                expected: (n, n),
                got: (q.nrows(), q.ncols()),
            });
        }
        if out.nrows() != n || out.ncols() != n {
            return Err(RiccatiError::DimensionMismatch {
                what: "output X",
                expected: (n, n),
                got: (out.nrows(), out.ncols()),
            });
        }
        if ws.c.r != n {
            *ws = LyapunovWorkspace::new(n);
        }
        check_finite("Q", q)?;
        ws.w.copy_from_faer(q);
        let symmetric = (0..n).all(|j| (0..j).all(|i| ws.w[(i, j)] == ws.w[(j, i)]));
        self.solve_dm(&mut ws.w, &mut ws.c, symmetric.then_some(&mut ws.y[..]))?;
        ws.w.write_faer(out);
        Ok(())
    }

    /// Core solve on internal matrices: `q` is replaced by `X`, `tmp` is scratch. `symmetric`
    /// (`Q` symmetric) carries the padded scratch of the prepared symmetric kernel, which runs
    /// when the column systems are prepared; otherwise the general quasi-triangular kernel does.
    pub(crate) fn solve_dm(
        &self,
        q: &mut Dm,
        tmp: &mut Dm,
        symmetric: Option<&mut [f64]>,
    ) -> Result<(), RiccatiError> {
        let u = self.f.u.view();
        // tmp = Q·U ; q = −Uᵀ·tmp
        gemm(tmp, false, q.view(), u, 1.0);
        gemm(q, false, u.transpose(), tmp.view(), -1.0);
        let is_symmetric = symmetric.is_some();
        match (&self.cols, symmetric) {
            (Some(cols), Some(y)) => cols.solve(&self.f.t, q.view_mut(), y),
            _ => trsyl(&self.f.t, &self.f.t, q, true, self.smin, Some(&self.blocks))
                .map_err(|(i, j)| RiccatiError::SingularSylvester { row: i, col: j })?,
        }
        // X = U·Y·Uᵀ
        gemm(tmp, false, u, q.view(), 1.0);
        gemm(q, false, tmp.view(), u.transpose(), 1.0);
        if is_symmetric {
            q.symmetrize();
        }
        Ok(())
    }
}

/// Solves the continuous Lyapunov equation `AᵀX + XA + Q = 0` (Bartels–Stewart on the real
/// Schur form of `A`, cf. SLICOT `SB03MD`, LAPACK `dtrsyl`). A unique solution exists iff
/// `λ_i(A) + λ_j(A) ≠ 0` for all `i, j`; otherwise [`RiccatiError::SingularSylvester`].
pub fn lyapunov(a: MatRef<'_, f64>, q: MatRef<'_, f64>) -> Result<Mat<f64>, RiccatiError> {
    check_square("A", a)?;
    let n = a.nrows();
    if q.nrows() != n || q.ncols() != n {
        return Err(RiccatiError::DimensionMismatch {
            what: "Q",
            expected: (n, n),
            got: (q.nrows(), q.ncols()),
        });
    }
    check_finite("Q", q)?;
    LyapunovFactor::new(a)?.solve(q)
}

/// Solves the Sylvester equation `AX + XB = C` (Bartels & Stewart 1972; LAPACK `dtrsyl` on the
/// real Schur forms of `A` (m×m) and `B` (n×n)). A unique solution exists iff
/// `λ_i(A) + λ_j(B) ≠ 0`; otherwise [`RiccatiError::SingularSylvester`].
pub fn sylvester(
    a: MatRef<'_, f64>,
    b: MatRef<'_, f64>,
    c: MatRef<'_, f64>,
) -> Result<Mat<f64>, RiccatiError> {
    check_square("A", a)?;
    check_square("B", b)?;
    let (m, n) = (a.nrows(), b.nrows());
    if c.nrows() != m || c.ncols() != n {
        return Err(RiccatiError::DimensionMismatch {
            what: "C",
            expected: (m, n),
            got: (c.nrows(), c.ncols()),
        });
    }
    check_finite("A", a)?;
    check_finite("B", b)?;
    check_finite("C", c)?;
    let fa = SchurFactor::new(Dm::from_faer(a))?;
    let fb = SchurFactor::new(Dm::from_faer(b))?;
    let mut y = Dm::zeros(m, n);
    let mut tmp = Dm::zeros(m, n);
    let cd = Dm::from_faer(c);
    // Y0 = Uaᵀ·C·Ub
    gemm(&mut tmp, false, cd.view(), fb.u.view(), 1.0);
    gemm(&mut y, false, fa.u.view().transpose(), tmp.view(), 1.0);
    trsyl(&fa.t, &fb.t, &mut y, false, sylv_smin(&fa.t, &fb.t), None)
        .map_err(|(i, j)| RiccatiError::SingularSylvester { row: i, col: j })?;
    gemm(&mut tmp, false, fa.u.view(), y.view(), 1.0);
    gemm(&mut y, false, tmp.view(), fb.u.view().transpose(), 1.0);
    Ok(y.to_faer())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The eigenvalue-only QR iteration finds the eigenvalues of the full Schur form: for
    /// random matrices of orders 1..24 (real and complex eigenvalues, the latter from
    /// skew-symmetric parts), the sorted real parts and imaginary moduli agree to rounding, and
    /// so do the abscissa and the smallest |Re λ| that the CARE diagnostics read.
    #[test]
    fn eigenvalue_blocks_match_the_schur_form() {
        let mut seed = 0x2545_f491_4f6c_dd1du64;
        let mut rnd = || {
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            (seed % 20_000) as f64 / 10_000.0 - 1.0
        };
        for n in 1..=24 {
            for skew in [0.0, 1.0, 4.0] {
                let mut a = Dm::zeros(n, n);
                for j in 0..n {
                    for i in 0..n {
                        a[(i, j)] = rnd();
                    }
                }
                for j in 0..n {
                    for i in 0..j {
                        let v = skew * rnd();
                        a[(i, j)] += v;
                        a[(j, i)] -= v;
                    }
                }
                let full = schur_form_only(a.clone()).unwrap();
                let blocks = eigenvalue_blocks(a.clone()).unwrap();
                let spectrum = |t: &Dm| {
                    let (mut re, mut im) = (Vec::new(), Vec::new());
                    eigenvalues(t, &mut re, &mut im);
                    let mut v: Vec<(f64, f64)> =
                        re.into_iter().zip(im).map(|(r, i)| (r, i.abs())).collect();
                    v.sort_by(|x, y| x.partial_cmp(y).unwrap());
                    v
                };
                let (ef, eb) = (spectrum(&full), spectrum(&blocks));
                let scale = a.max_abs() * n as f64;
                for ((rf, jf), (rb, jb)) in ef.iter().zip(&eb) {
                    assert!(
                        approx::abs_diff_eq!(rf, rb, epsilon = 1e-10 * scale)
                            && approx::abs_diff_eq!(jf, jb, epsilon = 1e-10 * scale),
                        "n = {n}, skew {skew}: {rf} {jf} vs {rb} {jb}"
                    );
                }
                let (af, mf) = schur_abscissa(&full);
                let (ab, mb) = schur_abscissa(&blocks);
                approx::assert_abs_diff_eq!(af, ab, epsilon = 1e-10 * scale);
                approx::assert_abs_diff_eq!(mf, mb, epsilon = 1e-10 * scale);
            }
        }
    }

    #[test]
    fn closed_form_block_solve_matches_the_kronecker_system() {
        // T = diag(real −0.7, pair [[−1.3, 2.5], [−0.4, −1.3]], pair [[−0.2, 0.9], [−3.1, −0.2]])
        let n = 5;
        let mut t = Dm::zeros(n, n);
        t[(0, 0)] = -0.7;
        for (j, (a, b, c)) in [(1, (-1.3, 2.5, -0.4)), (3, (-0.2, 0.9, -3.1))] {
            t[(j, j)] = a;
            t[(j + 1, j + 1)] = a;
            t[(j, j + 1)] = b;
            t[(j + 1, j)] = c;
        }
        for j in 0..n {
            for i in 0..j {
                if t[(i, j)] == 0.0 && !(i + 1 == j && (i == 1 || i == 3)) {
                    t[(i, j)] = 0.3 * (i as f64 - 0.5 * j as f64);
                }
            }
        }
        let smin = sylv_smin(&t, &t);
        for (k, nk) in [(0, 1), (1, 2), (3, 2)] {
            for (l, nl) in [(0, 1), (1, 2), (3, 2)] {
                if nk * nl == 1 {
                    continue;
                }
                let f = [0.8, -1.1, 0.35, 2.0];
                let mut closed = f;
                assert_eq!(
                    solve_std_blocks(&t, (k, nk), (l, nl), &mut closed, smin),
                    Some(true)
                );
                let mut lu = f;
                let mut mm = block_system(&t, (k, nk), &t, (l, nl), true);
                solve_small(&mut mm, &mut lu, nk * nl, smin).unwrap();
                for i in 0..nk * nl {
                    assert!(
                        approx::relative_eq!(
                            closed[i],
                            lu[i],
                            epsilon = 1e-14,
                            max_relative = 1e-14
                        ),
                        "({k},{l}) {i}: {} vs {}",
                        closed[i],
                        lu[i]
                    );
                }
            }
        }
    }

    #[test]
    fn symmetric_kernel_matches_the_general_one_with_complex_pairs() {
        // A matrix with real eigenvalues and complex pairs, in real Schur form.
        let n = 9;
        let a = Dm {
            r: n,
            c: n,
            d: (0..n * n)
                .map(|k| {
                    let (i, j) = (k % n, k / n);
                    0.4 * ((i * 7 + j * 3) as f64 * 0.37).sin()
                        - if i == j { 2.0 + 0.1 * i as f64 } else { 0.0 }
                        + if j == i + 1 { 1.5 } else { 0.0 }
                        - if i == j + 1 { 1.5 } else { 0.0 }
                })
                .collect(),
        };
        let f = SchurFactor::new(a).unwrap();
        assert!(
            (0..n - 1).any(|k| f.t[(k + 1, k)] != 0.0),
            "want complex pairs"
        );
        let mut rhs = Dm::zeros(n, n);
        for j in 0..n {
            for i in 0..=j {
                let v = ((i + 2 * j) as f64 * 0.3).cos() + (i * j) as f64 * 0.1;
                rhs[(i, j)] = v;
                rhs[(j, i)] = v;
            }
        }
        let smin = sylv_smin(&f.t, &f.t);
        let mut y_gen = rhs.clone();
        trsyl(&f.t, &f.t, &mut y_gen, true, smin, None).unwrap();
        let mut y_sym = rhs.clone();
        lyap_symmetric(&f.t, &mut y_sym, smin).unwrap();
        let scale = y_gen.max_abs();
        for (g, s) in y_gen.d.iter().zip(&y_sym.d) {
            approx::assert_abs_diff_eq!(*g, *s, epsilon = 1e-13 * scale);
        }
        for j in 0..n {
            for i in 0..n {
                assert_eq!(y_sym[(i, j)], y_sym[(j, i)]);
            }
        }
    }
}
