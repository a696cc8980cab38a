//! The Taylor-series SDRE (paper eq. 16-24; Wernli & Cook 1975): K(x) ≈ Σₙ₌₀ᴺ Lₙ(x), L₀ from one
//! CARE at the expansion point, L₁..L_N from Lyapunov equations that share the one closed-loop
//! matrix A_cl = A₀ − B₀R⁻¹B₀ᵀL₀ (factored once), in a general form (any ΔA(x), ΔB(x), ΔŜ(x)) and
//! the paper's separable form (eq. 20-23: constant L_A^i, L_B^i, L_S^i precomputed, L₁ a linear
//! combination), with an optional re-centering policy (about the current state or a given point
//! such as the reference). The order-1 control step (`SdreGain::update_apply`) computes K(x)v in
//! the Schur coordinates of A_cl without forming L₁ (docs/theory.md §5).
//!
//! The recursion (derived in docs/theory.md, correcting the typos of the paper's eq. 18): with
//! G₀ = B₀R⁻¹B₀ᵀ, G₁ = B₀R⁻¹ΔBᵀ + ΔBR⁻¹B₀ᵀ, G₂ = ΔBR⁻¹ΔBᵀ and
//!
//! ```text
//! A_clᵀ Lₙ + Lₙ A_cl + Mₙ = 0,
//! Mₙ = Lₙ₋₁ΔA + ΔAᵀLₙ₋₁ − Σ_{i=1}^{n−1} Lᵢ G₀ Lₙ₋ᵢ − Σ_{i=0}^{n−1} Lᵢ G₁ Lₙ₋₁₋ᵢ
//!      − Σ_{i=0}^{n−2} Lᵢ G₂ Lₙ₋₂₋ᵢ + δₙ₁ ΔŜ.
//! ```

use crate::SdreError;
use crate::gain::{GainInfo, SdreGain, check_weights};
use crate::system::{SdcMatrices, SdcSystem, evaluate_checked};
use crate::util::{check_len, copy_from_faer, fro, fview, fview_mut, mm, symmetrize};
use crate::weights::{WeightScratch, Weights, coupling_into, cross_coupling_into};
use ffsm_riccati::{
    CareMethod, CareOptions, CareWorkspace, LyapunovFactor, LyapunovWorkspace, care_in_place,
    care_warm_in_place,
};
use nalgebra::{DMatrix, DVector};

/// Re-centering policy: a new expansion point (and a new L₀ by CARE) when the variation grows,
/// or when the series' correction does.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RecenterPolicy {
    /// Re-centre when max(‖ΔA‖_F/‖A_cl‖_F, ‖ΔB‖_F/‖B₀‖_F) exceeds this (A_cl: closed loop at the
    /// expansion point, the natural rate scale; ‖A₀‖ may be zero), and, after the series is
    /// formed, when its correction ‖K − L₀‖_F = ‖L₁ + … + L_N‖_F exceeds
    /// [`RECENTER_CORRECTION_FACTOR`] × this × ‖L₀‖_F: the CARE solution can be far more sensitive to
    /// the state than the SDC matrices are (a slow, weakly weighted mode beside fast ones), and
    /// a truncated series whose correction is large is no longer near K(x) — on the paper case's
    /// re-planned path the order-1 gain's closed loop along X_des turned unstable (max Re λ up to
    /// +20 1/s for 0.4 s) at a variation of 0.008 while its correction was 0.03 of L₀ (typically
    /// 0.002–0.006).
    pub threshold: f64,
}

/// The correction bound of [`RecenterPolicy`] in units of its threshold.
pub const RECENTER_CORRECTION_FACTOR: f64 = 2.0;

/// Options of [`TaylorSdre`].
#[derive(Clone, Debug)]
pub struct TaylorOptions {
    /// Series order N ≥ 0 (N = 1 is the paper's eq. 24: K ≈ L₀ + L₁).
    pub order: usize,
    /// Optional re-centering.
    pub recenter: Option<RecenterPolicy>,
    /// Options of the CARE solved at each expansion point.
    pub care: CareOptions,
}

impl Default for TaylorOptions {
    fn default() -> Self {
        Self {
            order: 1,
            recenter: None,
            care: CareOptions {
                estimate_sep: false,
                ..CareOptions::default()
            },
        }
    }
}

/// The entries of A, B and Ŝ that vary with the state: the paper's separable form eq. 20-21 with
/// unit basis matrices, (ΔA)(x) = Σ ΔA_ij(x) E_ij, the coefficient functions fᵢ(x) being the
/// entries themselves. Ŝ entries are given as (i, j) with i ≤ j, basis E_ij + E_ji (E_ii on the
/// diagonal).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct SeparableBasis {
    a: Vec<(usize, usize)>,
    b: Vec<(usize, usize)>,
    s: Vec<(usize, usize)>,
}

impl SeparableBasis {
    /// Validates the entry lists for n states and m inputs.
    pub fn entrywise(
        n: usize,
        m: usize,
        a: Vec<(usize, usize)>,
        b: Vec<(usize, usize)>,
        s: Vec<(usize, usize)>,
    ) -> Result<Self, SdreError> {
        let bad = |what: &str, i: usize, j: usize| SdreError::InvalidParameter {
            name: "SeparableBasis",
            reason: format!("{what} entry ({i}, {j}) out of range or not upper (n = {n}, m = {m})"),
        };
        for &(i, j) in &a {
            if i >= n || j >= n {
                return Err(bad("A", i, j));
            }
        }
        for &(i, j) in &b {
            if i >= n || j >= m {
                return Err(bad("B", i, j));
            }
        }
        for &(i, j) in &s {
            if i >= n || j >= n || i > j {
                return Err(bad("Ŝ", i, j));
            }
        }
        let mut out = Self { a, b, s };
        out.a.sort_unstable();
        out.a.dedup();
        out.b.sort_unstable();
        out.b.dedup();
        out.s.sort_unstable();
        out.s.dedup();
        Ok(out)
    }

    /// Every entry of A, B and the upper triangle of Ŝ.
    pub fn dense(n: usize, m: usize) -> Self {
        let a = (0..n).flat_map(|j| (0..n).map(move |i| (i, j))).collect();
        let b = (0..m).flat_map(|j| (0..n).map(move |i| (i, j))).collect();
        let s = (0..n).flat_map(|j| (0..=j).map(move |i| (i, j))).collect();
        Self { a, b, s }
    }

    /// Number of basis matrices (n₁ + n₂ + n₃ of paper eq. 22).
    pub fn len(&self) -> usize {
        self.a.len() + self.b.len() + self.s.len()
    }

    /// True when no entry varies.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

/// How L₁ is computed.
#[derive(Clone, Debug)]
pub enum Expansion {
    /// A Lyapunov solve per step with the prefactored A_cl, for any ΔA(x), ΔB(x), ΔŜ(x).
    General,
    /// The paper's eq. 20-23: L₁ = Σ fᵢ L_A^i + Σ gᵢ L_B^i + Σ hᵢ L_S^i with the constant
    /// L_A^i, L_B^i, L_S^i precomputed at each expansion point. Orders ≥ 2 use the general
    /// recursion on top.
    Separable(SeparableBasis),
}

#[derive(Clone, Debug)]
struct SepData {
    basis: SeparableBasis,
    /// Column k = vec(L^k) (n² entries, column-major).
    lmat: DMatrix<f64>,
    coeff: DVector<f64>,
}

/// Taylor-series SDRE of order N about an expansion point x₀ (paper eq. 16-24).
#[derive(Clone, Debug)]
pub struct TaylorSdre {
    weights: Weights,
    opts: TaylorOptions,
    x0: DVector<f64>,
    a0: DMatrix<f64>,
    b0: DMatrix<f64>,
    s0: DMatrix<f64>,
    g0: DMatrix<f64>,
    acl: DMatrix<f64>,
    acl_norm: f64,
    b0_norm: f64,
    /// The one Schur form of A_cl per expansion point, with its prepared column systems.
    factor: LyapunovFactor,
    ws: LyapunovWorkspace,
    /// The workspace of the CARE for L₀ (sized for n states and m inputs).
    care_ws: CareWorkspace,
    /// The candidate L₀ of a re-centering (the warm start's guess on entry), kept only once
    /// accepted.
    l0_new: DMatrix<f64>,
    l: Vec<DMatrix<f64>>,
    k: DMatrix<f64>,
    feedback: DMatrix<f64>,
    sdc: SdcMatrices,
    qx: DMatrix<f64>,
    scratch: WeightScratch,
    da: DMatrix<f64>,
    db: DMatrix<f64>,
    ds: DMatrix<f64>,
    g1: DMatrix<f64>,
    g2: DMatrix<f64>,
    rhs: DMatrix<f64>,
    tmp: DMatrix<f64>,
    sep: Option<SepData>,
    info0: GainInfo,
    recenters: usize,
    last_variation: f64,
    /// ‖L₀‖_F of the expansion (for the correction bound of [`RecenterPolicy`]).
    l0_norm: f64,
    /// The next [`TaylorSdre::begin_step`] re-centres whatever the variation (set when the
    /// series' correction exceeded its bound).
    force_recenter: bool,
    fast: FastFirstOrder,
    /// Where a policy-triggered re-centering expands (None: the current state).
    recenter_point: Option<DVector<f64>>,
}

/// Buffers of the first-order step in Schur coordinates ([`TaylorSdre::update_apply`]).
#[derive(Clone, Debug)]
struct FastFirstOrder {
    /// The Schur vectors U of A_cl = U T Uᵀ at the expansion point (a copy of the factor's, for
    /// nalgebra's products).
    u: DMatrix<f64>,
    /// P = Uᵀ L₀.
    p: DMatrix<f64>,
    /// Rows where B₀ is non-zero.
    b0_rows: Vec<bool>,
    /// Row and column supports of the step (R, C of docs/theory.md §5), capacity n each.
    rows: Vec<usize>,
    cols: Vec<usize>,
    row_acc: Vec<f64>,
    col_acc: Vec<f64>,
    /// B₀[R, :] (n × m, first |R| rows used) and (R⁻¹ΔBᵀ)[:, R] (m × n).
    b0r: DMatrix<f64>,
    rdbr: DMatrix<f64>,
    /// Z = [P[:, R] | U[C, :]ᵀ] (n × 2n, first |R| + |C| columns used) and N (2n × 2n).
    z: DMatrix<f64>,
    nmat: DMatrix<f64>,
    zn: DMatrix<f64>,
    /// R⁻¹ ΔBᵀ (m × n).
    rdb: DMatrix<f64>,
    /// M̃ → L̃ in place (n × n).
    mt: DMatrix<f64>,
    vt: DVector<f64>,
    yt: DVector<f64>,
    /// K x and Bᵀ K x for [`SdreGain::regulate`].
    kx: DVector<f64>,
    bkx: DVector<f64>,
}

impl FastFirstOrder {
    fn new(n: usize, m: usize) -> Self {
        Self {
            u: DMatrix::identity(n, n),
            p: DMatrix::zeros(n, n),
            b0_rows: vec![false; n],
            rows: Vec::with_capacity(n),
            cols: Vec::with_capacity(n),
            row_acc: vec![0.0; n],
            col_acc: vec![0.0; n],
            b0r: DMatrix::zeros(n, m),
            rdbr: DMatrix::zeros(m, n),
            z: DMatrix::zeros(n, 2 * n),
            nmat: DMatrix::zeros(2 * n, 2 * n),
            zn: DMatrix::zeros(n, 2 * n),
            rdb: DMatrix::zeros(m, n),
            mt: DMatrix::zeros(n, n),
            vt: DVector::zeros(n),
            yt: DVector::zeros(n),
            kx: DVector::zeros(n),
            bkx: DVector::zeros(m),
        }
    }
}

impl TaylorSdre {
    /// Builds the expansion at `x0`: one CARE for L₀ (paper eq. 18 first line / eq. 23 first
    /// line), the factorization of A_cl, and in the separable form the constant L^i (eq. 23).
    pub fn new<S: SdcSystem + ?Sized>(
        sys: &mut S,
        weights: Weights,
        x0: &DVector<f64>,
        opts: TaylorOptions,
        expansion: Expansion,
    ) -> Result<Self, SdreError> {
        let (n, m, p) = (sys.state_dim(), sys.input_dim(), sys.output_dim());
        check_weights(&weights, n, m, p)?;
        if let Some(rp) = opts.recenter
            && !(rp.threshold.is_finite() && rp.threshold > 0.0)
        {
            return Err(SdreError::InvalidParameter {
                name: "recenter.threshold",
                reason: format!("must be finite and > 0, got {}", rp.threshold),
            });
        }
        let sep = match expansion {
            Expansion::General => None,
            Expansion::Separable(basis) => {
                if let Some(&(i, j)) = basis.a.iter().find(|&&(i, j)| i >= n || j >= n) {
                    return Err(SdreError::InvalidParameter {
                        name: "SeparableBasis",
                        reason: format!("A entry ({i}, {j}) out of range for n = {n}"),
                    });
                }
                if let Some(&(i, j)) = basis.b.iter().find(|&&(i, j)| i >= n || j >= m) {
                    return Err(SdreError::InvalidParameter {
                        name: "SeparableBasis",
                        reason: format!("B entry ({i}, {j}) out of range for n = {n}, m = {m}"),
                    });
                }
                if let Some(&(i, j)) = basis.s.iter().find(|&&(_, j)| j >= n) {
                    return Err(SdreError::InvalidParameter {
                        name: "SeparableBasis",
                        reason: format!("Ŝ entry ({i}, {j}) out of range for n = {n}"),
                    });
                }
                let len = basis.len();
                Some(SepData {
                    basis,
                    lmat: DMatrix::zeros(n * n, len),
                    coeff: DVector::zeros(len),
                })
            }
        };
        let order = opts.order;
        let placeholder =
            LyapunovFactor::new(fview(&DMatrix::<f64>::from_diagonal_element(n, n, -1.0)))
                .map_err(SdreError::riccati("Taylor SDRE: workspace setup"))?;
        let mut s = Self {
            weights,
            opts,
            x0: x0.clone(),
            a0: DMatrix::zeros(n, n),
            b0: DMatrix::zeros(n, m),
            s0: DMatrix::zeros(n, n),
            g0: DMatrix::zeros(n, n),
            acl: DMatrix::zeros(n, n),
            acl_norm: 1.0,
            b0_norm: 1.0,
            factor: placeholder,
            ws: LyapunovWorkspace::new(n),
            care_ws: CareWorkspace::new(n, m),
            l0_new: DMatrix::zeros(n, n),
            l: (0..=order).map(|_| DMatrix::zeros(n, n)).collect(),
            k: DMatrix::zeros(n, n),
            feedback: DMatrix::zeros(m, n),
            sdc: SdcMatrices::zeros(n, m, p),
            qx: DMatrix::zeros(n, n),
            scratch: WeightScratch::new(n, m, p),
            da: DMatrix::zeros(n, n),
            db: DMatrix::zeros(n, m),
            ds: DMatrix::zeros(n, n),
            g1: DMatrix::zeros(n, n),
            g2: DMatrix::zeros(n, n),
            rhs: DMatrix::zeros(n, n),
            tmp: DMatrix::zeros(n, n),
            sep,
            info0: GainInfo::default(),
            recenters: 0,
            last_variation: 0.0,
            l0_norm: 1.0,
            force_recenter: false,
            fast: FastFirstOrder::new(n, m),
            recenter_point: None,
        };
        evaluate_checked(sys, x0, &mut s.sdc)?;
        s.expand_here(x0, false)?;
        s.recenters = 0;
        Ok(s)
    }

    /// Re-centres the expansion at `x` (new A₀, B₀, Ŝ₀, L₀, A_cl factor, separable L^i).
    pub fn recenter<S: SdcSystem + ?Sized>(
        &mut self,
        sys: &mut S,
        x: &DVector<f64>,
    ) -> Result<(), SdreError> {
        evaluate_checked(sys, x, &mut self.sdc)?;
        self.expand_here(x, true)
    }

    /// Expansion at the state whose SDC matrices are in `self.sdc`.
    fn expand_here(&mut self, x: &DVector<f64>, warm: bool) -> Result<(), SdreError> {
        self.x0.copy_from(x);
        self.a0.copy_from(&self.sdc.a);
        self.b0.copy_from(&self.sdc.b);
        self.weights
            .output_weight_into(&self.sdc.c, &mut self.s0, &mut self.scratch.sc);
        self.qx.copy_from(self.weights.q());
        self.qx += &self.s0;
        let (a, b, q, r) = (
            fview(&self.a0),
            fview(&self.b0),
            fview(&self.qx),
            fview(self.weights.r()),
        );
        // care_warm_in_place falls back to the Schur method by itself
        // (CareOptions::warm_fallback).
        let sol = if warm {
            self.l0_new.copy_from(&self.l[0]);
            care_warm_in_place(
                a,
                b,
                q,
                r,
                &self.opts.care,
                fview_mut(&mut self.l0_new),
                &mut self.care_ws,
            )
        } else {
            care_in_place(
                a,
                b,
                q,
                r,
                &self.opts.care,
                fview_mut(&mut self.l0_new),
                &mut self.care_ws,
            )
        }
        .map_err(SdreError::riccati("Taylor SDRE: CARE for L0"))?;
        let was_warm = sol.method == CareMethod::NewtonFromGuess;
        if sol.relative_residual.is_nan() || sol.relative_residual > 1e-8 {
            return Err(SdreError::InaccurateRiccati {
                context: "Taylor SDRE: CARE for L0",
                residual: sol.relative_residual,
                bound: 1e-8,
            });
        }
        std::mem::swap(&mut self.l[0], &mut self.l0_new);
        self.info0 = GainInfo {
            relative_residual: sol.relative_residual,
            closed_loop_max_real: sol.closed_loop_max_real,
            warm: was_warm,
            recentered: true,
        };
        coupling_into(
            &self.b0,
            self.weights.r_inv(),
            &mut self.g0,
            &mut self.scratch.rb,
        );
        self.acl.copy_from(&self.a0);
        mm(
            &mut self.acl,
            -1.0,
            &self.g0,
            false,
            &self.l[0],
            false,
            true,
        );
        self.acl_norm = fro(&self.acl).max(f64::MIN_POSITIVE);
        self.b0_norm = fro(&self.b0);
        self.l0_norm = fro(&self.l[0]);
        self.factor = LyapunovFactor::new(fview(&self.acl))
            .map_err(SdreError::riccati("Taylor SDRE: Schur factor of A_cl"))?;
        let abscissa = self.factor.spectral_abscissa();
        if abscissa >= 0.0 {
            return Err(SdreError::NotHurwitz {
                what: "A_cl = A0 - B0 R^-1 B0^T L0",
                abscissa,
            });
        }
        // the one Schur form of this expansion point: its column systems serve the order-1
        // step in Schur coordinates, its vectors the products there
        self.factor
            .prepare_column_systems()
            .map_err(SdreError::riccati("Taylor SDRE: column systems of A_cl"))?;
        copy_from_faer(&mut self.fast.u, self.factor.schur_vectors());
        mm(
            &mut self.fast.p,
            1.0,
            &self.fast.u,
            true,
            &self.l[0],
            false,
            false,
        );
        for (i, r) in self.fast.b0_rows.iter_mut().enumerate() {
            *r = self.b0.row(i).iter().any(|&v| v != 0.0);
        }
        self.recenters += 1;
        if self.sep.is_some() {
            self.precompute_separable()?;
        }
        Ok(())
    }

    /// The start of every step: A, B, C at `x`, Q + Ŝ(x), ΔA, ΔB, ΔŜ, the variation, and the
    /// re-centering (true when the expansion moved to `x`).
    fn begin_step(&mut self, sys: &mut dyn SdcSystem, x: &DVector<f64>) -> Result<bool, SdreError> {
        evaluate_checked(sys, x, &mut self.sdc)?;
        self.weights
            .output_weight_into(&self.sdc.c, &mut self.scratch.s_hat, &mut self.scratch.sc);
        // one pass each over contiguous storage (the norms fused with the differences)
        combine_into(&mut self.qx, self.weights.q(), &self.scratch.s_hat, 1.0);
        let da2 = combine_into(&mut self.da, &self.sdc.a, &self.a0, -1.0);
        let db2 = combine_into(&mut self.db, &self.sdc.b, &self.b0, -1.0);
        combine_into(&mut self.ds, &self.scratch.s_hat, &self.s0, -1.0);
        let rho_a = da2.sqrt() / self.acl_norm;
        let rho_b = if self.b0_norm > 0.0 {
            db2.sqrt() / self.b0_norm
        } else {
            db2.sqrt()
        };
        self.last_variation = rho_a.max(rho_b);
        let forced = std::mem::take(&mut self.force_recenter);
        if let Some(rp) = self.opts.recenter
            && (self.last_variation > rp.threshold || forced)
        {
            let Some(p) = self.recenter_point.take() else {
                self.expand_here(x, true)?;
                return Ok(true);
            };
            // Expand about the given point (the reference), then the series at x about it.
            let r =
                evaluate_checked(sys, &p, &mut self.sdc).and_then(|()| self.expand_here(&p, true));
            self.recenter_point = Some(p);
            r?;
            self.opts.recenter = None;
            let r = self.begin_step(sys, x);
            self.opts.recenter = Some(rp);
            return r;
        }
        Ok(false)
    }

    /// Sets where a re-centering triggered by the [`RecenterPolicy`] expands: `Some(x_ref)`
    /// (e.g. the reference X_des(t) of the tracking law, the natural expansion point in
    /// tracking) or `None` (the current state, the default). With a point, the step that
    /// triggers evaluates the system at x_ref (CARE, factor), then again at the state, and its
    /// gain is the series about x_ref. Errors on a length mismatch or non-finite entries.
    pub fn set_recenter_point(&mut self, x_ref: Option<&DVector<f64>>) -> Result<(), SdreError> {
        match x_ref {
            None => self.recenter_point = None,
            Some(p) => {
                check_len("re-centering point", p, self.x0.len())?;
                crate::util::check_finite_vec("re-centering point", p)?;
                match self.recenter_point.as_mut() {
                    Some(q) => q.copy_from(p),
                    None => self.recenter_point = Some(p.clone()),
                }
            }
        }
        Ok(())
    }

    /// One step of [`SdreGain::update`]'s series: the re-centering test, then L₁ … L_N at `x`
    /// (zero after a re-centre at `x` itself).
    fn series_step(
        &mut self,
        sys: &mut dyn SdcSystem,
        x: &DVector<f64>,
    ) -> Result<GainInfo, SdreError> {
        if self.begin_step(sys, x)? {
            for t in self.l.iter_mut().skip(1) {
                t.fill(0.0);
            }
            Ok(self.info0)
        } else {
            self.gather_coefficients()?;
            self.series()?;
            Ok(self.step_info())
        }
    }

    /// ‖L₁ + … + L_N‖_F of the series in `self.l`.
    fn correction_norm(&self) -> f64 {
        let mut sum = 0.0;
        for idx in 0..self.l[0].len() {
            let v: f64 = self.l.iter().skip(1).map(|t| t[idx]).sum();
            sum += v * v;
        }
        sum.sqrt()
    }

    /// The correction bound of [`RecenterPolicy`]: true when the policy is on and
    /// `norm > RECENTER_CORRECTION_FACTOR · threshold · ‖L₀‖_F`.
    fn correction_too_large(&self, norm: f64) -> bool {
        self.opts
            .recenter
            .is_some_and(|rp| norm > RECENTER_CORRECTION_FACTOR * rp.threshold * self.l0_norm)
    }

    fn step_info(&self) -> GainInfo {
        GainInfo {
            recentered: false,
            warm: false,
            ..self.info0
        }
    }

    /// K(x) v = L₀v + U L̃₁ Uᵀv for order 1 in Schur coordinates (docs/theory.md §5), with ΔA,
    /// ΔB, ΔŜ in `self.da`, `self.db`, `self.ds`.
    fn first_order_action(
        &mut self,
        v: &DVector<f64>,
        kv: &mut DVector<f64>,
    ) -> Result<(), SdreError> {
        let n = self.a0.nrows();
        let f = &mut self.fast;
        // Supports: R ⊇ rows of ΔA, ΔB, B₀; C ⊇ columns of ΔA and rows/columns of ΔŜ.
        f.rows.clear();
        f.cols.clear();
        // Σ|entries| per row/column: zero exactly when the row/column is structurally zero
        // (a sum of non-negative finite terms), and the loops vectorize.
        for (acc, &b0) in f.row_acc.iter_mut().zip(&f.b0_rows) {
            *acc = if b0 { 1.0 } else { 0.0 };
        }
        let (da, ds, db) = (self.da.as_slice(), self.ds.as_slice(), self.db.as_slice());
        let row_acc = &mut f.row_acc[..n];
        for (j, cacc) in f.col_acc[..n].iter_mut().enumerate() {
            let (ca, cs) = (&da[j * n..(j + 1) * n], &ds[j * n..(j + 1) * n]);
            let mut c = 0.0;
            for ((acc, &a), &s) in row_acc.iter_mut().zip(ca).zip(cs) {
                *acc += a.abs();
                c += a.abs() + s.abs();
            }
            *cacc = c;
        }
        for cb in db.chunks_exact(n) {
            for (acc, &b) in row_acc.iter_mut().zip(cb) {
                *acc += b.abs();
            }
        }
        for i in 0..n {
            if f.row_acc[i] != 0.0 {
                f.rows.push(i);
            }
            if f.col_acc[i] != 0.0 {
                f.cols.push(i);
            }
        }
        let (nr, nc) = (f.rows.len(), f.cols.len());
        let w = nr + nc;
        kv.gemv(1.0, &self.l[0], v, 0.0);
        if w == 0 {
            return Ok(());
        }
        // N = [[−G₁[R,R], ΔA[R,C]], [ΔA[R,C]ᵀ, ΔŜ[C,C]]], G₁ = B₀R⁻¹ΔBᵀ + ΔBR⁻¹B₀ᵀ.
        mm(
            &mut f.rdb,
            1.0,
            self.weights.r_inv(),
            false,
            &self.db,
            true,
            false,
        );
        let m = self.b0.ncols();
        for (a, &ra) in f.rows.iter().enumerate() {
            for k in 0..m {
                f.b0r[(a, k)] = self.b0[(ra, k)];
            }
            f.rdbr.column_mut(a).copy_from(&f.rdb.column(ra));
        }
        faer::linalg::matmul::matmul(
            fview_mut(&mut f.nmat).submatrix_mut(0, 0, nr, nr),
            faer::Accum::Replace,
            fview(&f.b0r).submatrix(0, 0, nr, m),
            fview(&f.rdbr).submatrix(0, 0, m, nr),
            -1.0,
            faer::Par::Seq,
        );
        {
            let ld = f.nmat.nrows();
            let nm = f.nmat.as_mut_slice();
            for b in 0..nr {
                for a in 0..=b {
                    let g = nm[a + ld * b] + nm[b + ld * a];
                    nm[a + ld * b] = g;
                    nm[b + ld * a] = g;
                }
            }
            let (da, ds) = (self.da.as_slice(), self.ds.as_slice());
            for (b, &cb) in f.cols.iter().enumerate() {
                let (dac, dsc) = (&da[cb * n..(cb + 1) * n], &ds[cb * n..(cb + 1) * n]);
                let col = &mut nm[ld * (nr + b)..ld * (nr + b) + w];
                for (x, &ra) in col[..nr].iter_mut().zip(&f.rows) {
                    *x = dac[ra];
                }
                for (x, &ca) in col[nr..].iter_mut().zip(&f.cols) {
                    *x = dsc[ca];
                }
            }
            // the lower-left block ΔA[R,C]ᵀ mirrors the upper-right one
            for b in 0..nc {
                for a in 0..nr {
                    nm[(nr + b) + ld * a] = nm[a + ld * (nr + b)];
                }
            }
        }
        // Z = [P[:, R] | U[C, :]ᵀ]
        for (a, &ra) in f.rows.iter().enumerate() {
            f.z.column_mut(a).copy_from(&f.p.column(ra));
        }
        {
            let (u, un) = (f.u.as_slice(), f.u.nrows());
            let zn = f.z.nrows();
            let z = f.z.as_mut_slice();
            for (b, &cb) in f.cols.iter().enumerate() {
                let zc = &mut z[(nr + b) * zn..(nr + b) * zn + n];
                for (i, zi) in zc.iter_mut().enumerate() {
                    *zi = u[i * un + cb];
                }
            }
        }
        // −M̃₁ = −Z N Zᵀ
        let zv = fview(&f.z).submatrix(0, 0, n, w);
        let nv = fview(&f.nmat).submatrix(0, 0, w, w);
        faer::linalg::matmul::matmul(
            fview_mut(&mut f.zn).submatrix_mut(0, 0, n, w),
            faer::Accum::Replace,
            zv,
            nv,
            1.0,
            faer::Par::Seq,
        );
        faer::linalg::matmul::matmul(
            fview_mut(&mut f.mt),
            faer::Accum::Replace,
            fview(&f.zn).submatrix(0, 0, n, w),
            zv.transpose(),
            -1.0,
            faer::Par::Seq,
        );
        // Tᵀ L̃₁ + L̃₁ T = −M̃₁
        self.factor
            .solve_schur_symmetric(fview_mut(&mut f.mt), &mut self.ws)
            .map_err(SdreError::riccati(
                "Taylor SDRE: Schur-coordinate Lyapunov solve",
            ))?;
        f.vt.gemv_tr(1.0, &f.u, v, 0.0);
        f.yt.gemv(1.0, &f.mt, &f.vt, 0.0);
        kv.gemv(1.0, &f.u, &f.yt, 1.0);
        Ok(())
    }

    /// Paper eq. 23: the constant L_A^i, L_B^i, L_S^i for unit basis matrices.
    fn precompute_separable(&mut self) -> Result<(), SdreError> {
        let n = self.a0.nrows();
        let m = self.b0.ncols();
        let Some(sep) = self.sep.as_mut() else {
            return Ok(());
        };
        let mut out = DMatrix::zeros(n, n);
        let mut unit_b = DMatrix::zeros(n, m);
        let mut col = 0;
        let l0 = &self.l[0];
        let solve = |rhs: &DMatrix<f64>,
                     out: &mut DMatrix<f64>,
                     ws: &mut LyapunovWorkspace|
         -> Result<(), SdreError> {
            self.factor
                .solve_into(fview(rhs), fview_mut(out), ws)
                .map_err(SdreError::riccati("Taylor SDRE: separable Lyapunov solve"))
        };
        let basis = sep.basis.clone();
        for &(i, j) in &basis.a {
            // L0 E_ij + E_ji L0: column j of L0·E_ij is L0[:, i].
            self.rhs.fill(0.0);
            for r in 0..n {
                self.rhs[(r, j)] += l0[(r, i)];
                self.rhs[(j, r)] += l0[(i, r)];
            }
            solve(&self.rhs, &mut out, &mut self.ws)?;
            sep.lmat.column_mut(col).copy_from_slice(out.as_slice());
            col += 1;
        }
        for &(i, j) in &basis.b {
            unit_b.fill(0.0);
            unit_b[(i, j)] = 1.0;
            cross_coupling_into(
                &self.b0,
                &unit_b,
                self.weights.r_inv(),
                &mut self.g1,
                &mut self.scratch.rb,
            );
            mm(&mut self.tmp, 1.0, &self.g1, false, l0, false, false);
            mm(&mut self.rhs, -1.0, l0, false, &self.tmp, false, false);
            symmetrize(&mut self.rhs);
            solve(&self.rhs, &mut out, &mut self.ws)?;
            sep.lmat.column_mut(col).copy_from_slice(out.as_slice());
            col += 1;
        }
        for &(i, j) in &basis.s {
            self.rhs.fill(0.0);
            self.rhs[(i, j)] = 1.0;
            self.rhs[(j, i)] = 1.0;
            solve(&self.rhs, &mut out, &mut self.ws)?;
            sep.lmat.column_mut(col).copy_from_slice(out.as_slice());
            col += 1;
        }
        Ok(())
    }

    /// The expansion point x₀.
    pub fn expansion_point(&self) -> &DVector<f64> {
        &self.x0
    }

    /// The series terms L₀..L_N of the last update.
    pub fn terms(&self) -> &[DMatrix<f64>] {
        &self.l
    }

    /// A_cl = A₀ − B₀R⁻¹B₀ᵀL₀.
    pub fn closed_loop(&self) -> &DMatrix<f64> {
        &self.acl
    }

    /// Number of re-centerings since construction (the initial expansion not counted).
    pub fn recenter_count(&self) -> usize {
        self.recenters
    }

    /// max(‖ΔA‖_F/‖A_cl‖_F, ‖ΔB‖_F/‖B₀‖_F) at the last update (before any re-centering).
    pub fn last_variation(&self) -> f64 {
        self.last_variation
    }

    /// Series order N.
    pub fn order(&self) -> usize {
        self.opts.order
    }

    /// Replaces the weights and re-expands at `x` (L₀ depends on Q, R, S).
    pub fn set_weights<S: SdcSystem + ?Sized>(
        &mut self,
        sys: &mut S,
        weights: Weights,
        x: &DVector<f64>,
    ) -> Result<(), SdreError> {
        check_weights(
            &weights,
            self.weights.state_dim(),
            self.weights.input_dim(),
            self.weights.output_dim(),
        )?;
        self.weights = weights;
        evaluate_checked(sys, x, &mut self.sdc)?;
        self.expand_here(x, false)
    }

    fn lyap_into(&mut self, nidx: usize) -> Result<(), SdreError> {
        symmetrize(&mut self.rhs);
        self.factor
            .solve_into(fview(&self.rhs), fview_mut(&mut self.l[nidx]), &mut self.ws)
            .map_err(SdreError::riccati("Taylor SDRE: Lyapunov solve for L_n"))
    }

    /// `rhs −= L_i G L_j` for the given coupling matrix.
    fn sub_lgl(
        rhs: &mut DMatrix<f64>,
        tmp: &mut DMatrix<f64>,
        li: &DMatrix<f64>,
        g: &DMatrix<f64>,
        lj: &DMatrix<f64>,
    ) {
        mm(tmp, 1.0, g, false, lj, false, false);
        mm(rhs, -1.0, li, false, tmp, false, true);
    }

    /// Gathers the separable coefficients and checks that nothing varies outside the basis.
    fn gather_coefficients(&mut self) -> Result<(), SdreError> {
        let Some(sep) = self.sep.as_mut() else {
            return Ok(());
        };
        let n = self.da.nrows();
        let m = self.db.ncols();
        let mut col = 0;
        // Tolerance for "structurally zero": a few ulps of the entries' scale.
        let ta = 64.0 * f64::EPSILON * (self.sdc.a.amax() + self.a0.amax());
        let tb = 64.0 * f64::EPSILON * (self.sdc.b.amax() + self.b0.amax());
        let ts = 64.0 * f64::EPSILON * (self.scratch.s_hat.amax() + self.s0.amax());
        // Mark used entries by zeroing copies: check the rest is zero.
        for &(i, j) in &sep.basis.a {
            sep.coeff[col] = self.da[(i, j)];
            col += 1;
        }
        for &(i, j) in &sep.basis.b {
            sep.coeff[col] = self.db[(i, j)];
            col += 1;
        }
        for &(i, j) in &sep.basis.s {
            sep.coeff[col] = self.ds[(i, j)];
            col += 1;
        }
        let outside = |what: &'static str, row: usize, col: usize, value: f64| {
            SdreError::InvalidParameter {
                name: "SeparableBasis",
                reason: format!(
                    "Δ{what} has a non-zero entry {value:e} at ({row}, {col}) outside the separable basis"
                ),
            }
        };
        for j in 0..n {
            for i in 0..n {
                let v = self.da[(i, j)];
                if v.abs() > ta && sep.basis.a.binary_search(&(i, j)).is_err() {
                    return Err(outside("A", i, j, v));
                }
                let (u, w) = if i <= j { (i, j) } else { (j, i) };
                let v = self.ds[(i, j)];
                if v.abs() > ts && sep.basis.s.binary_search(&(u, w)).is_err() {
                    return Err(outside("Ŝ", i, j, v));
                }
            }
        }
        for j in 0..m {
            for i in 0..n {
                let v = self.db[(i, j)];
                if v.abs() > tb && sep.basis.b.binary_search(&(i, j)).is_err() {
                    return Err(outside("B", i, j, v));
                }
            }
        }
        Ok(())
    }

    /// Computes L₁..L_N for the current ΔA, ΔB, ΔŜ (in `self.da`, `self.db`, `self.ds`).
    fn series(&mut self) -> Result<(), SdreError> {
        let order = self.opts.order;
        if order == 0 {
            return Ok(());
        }
        let need_g = self.sep.is_none() || order >= 2;
        if need_g {
            cross_coupling_into(
                &self.b0,
                &self.db,
                self.weights.r_inv(),
                &mut self.g1,
                &mut self.scratch.rb,
            );
        }
        if order >= 2 {
            coupling_into(
                &self.db,
                self.weights.r_inv(),
                &mut self.g2,
                &mut self.scratch.rb,
            );
        }
        // n = 1
        if let Some(sep) = self.sep.as_ref() {
            let n = self.da.nrows();
            let out = faer::MatMut::from_column_major_slice_mut(self.l[1].as_mut_slice(), n * n, 1);
            let c = faer::MatRef::from_column_major_slice(sep.coeff.as_slice(), sep.coeff.len(), 1);
            faer::linalg::matmul::matmul(
                out,
                faer::Accum::Replace,
                fview(&sep.lmat),
                c,
                1.0,
                faer::Par::Seq,
            );
        } else {
            mm(
                &mut self.tmp,
                1.0,
                &self.l[0],
                false,
                &self.da,
                false,
                false,
            );
            self.rhs.copy_from(&self.tmp);
            self.rhs.tr_add_assign_fix();
            self.rhs += &self.ds;
            Self::sub_lgl(
                &mut self.rhs,
                &mut self.tmp,
                &self.l[0],
                &self.g1,
                &self.l[0],
            );
            self.lyap_into(1)?;
        }
        for nn in 2..=order {
            mm(
                &mut self.tmp,
                1.0,
                &self.l[nn - 1],
                false,
                &self.da,
                false,
                false,
            );
            self.rhs.copy_from(&self.tmp);
            self.rhs.tr_add_assign_fix();
            for i in 1..nn {
                Self::sub_lgl(
                    &mut self.rhs,
                    &mut self.tmp,
                    &self.l[i],
                    &self.g0,
                    &self.l[nn - i],
                );
            }
            for i in 0..nn {
                Self::sub_lgl(
                    &mut self.rhs,
                    &mut self.tmp,
                    &self.l[i],
                    &self.g1,
                    &self.l[nn - 1 - i],
                );
            }
            for i in 0..nn - 1 {
                Self::sub_lgl(
                    &mut self.rhs,
                    &mut self.tmp,
                    &self.l[i],
                    &self.g2,
                    &self.l[nn - 2 - i],
                );
            }
            self.lyap_into(nn)?;
        }
        Ok(())
    }
}

/// `m += mᵀ` in place for a square matrix (helper trait to keep the recursion readable).
trait TrAddAssign {
    fn tr_add_assign_fix(&mut self);
}

impl TrAddAssign for DMatrix<f64> {
    fn tr_add_assign_fix(&mut self) {
        let n = self.nrows();
        for j in 0..n {
            for i in 0..=j {
                let v = self[(i, j)] + self[(j, i)];
                self[(i, j)] = v;
                self[(j, i)] = v;
            }
        }
    }
}

/// `dst = a + σ b` entrywise (equal shapes) over the contiguous storage; returns ‖dst‖²_F.
fn combine_into(dst: &mut DMatrix<f64>, a: &DMatrix<f64>, b: &DMatrix<f64>, sigma: f64) -> f64 {
    debug_assert!(dst.shape() == a.shape() && a.shape() == b.shape());
    let mut ss = 0.0;
    for ((d, &x), &y) in dst
        .as_mut_slice()
        .iter_mut()
        .zip(a.as_slice())
        .zip(b.as_slice())
    {
        let v = x + sigma * y;
        *d = v;
        ss += v * v;
    }
    ss
}

impl SdreGain for TaylorSdre {
    fn update(&mut self, sys: &mut dyn SdcSystem, x: &DVector<f64>) -> Result<GainInfo, SdreError> {
        let mut info = self.series_step(sys, x)?;
        if !info.recentered && self.correction_too_large(self.correction_norm()) {
            self.force_recenter = true;
            info = self.series_step(sys, x)?;
            info.recentered = true;
        }
        self.k.copy_from(&self.l[0]);
        for t in self.l.iter().skip(1) {
            self.k += t;
        }
        // eq. 24: u = −R⁻¹ B(x)ᵀ (L₀ + L₁ + …) x
        mm(
            &mut self.scratch.rb,
            1.0,
            self.weights.r_inv(),
            false,
            &self.sdc.b,
            true,
            false,
        );
        mm(
            &mut self.feedback,
            1.0,
            &self.scratch.rb,
            false,
            &self.k,
            false,
            false,
        );
        Ok(info)
    }

    /// Order 1: K(x)v = L₀v + U L̃₁ Uᵀ v with L̃₁ = Uᵀ L₁ U solved in Schur coordinates from
    /// M̃₁ = Z N Zᵀ (docs/theory.md §5), without forming L₁, K or the feedback matrix; so after
    /// this call [`SdreGain::riccati`] and [`SdreGain::feedback`] still hold the last
    /// [`SdreGain::update`]'s values (and the separable form's off-basis check is not made).
    /// Other orders: `update` then K v.
    fn update_apply(
        &mut self,
        sys: &mut dyn SdcSystem,
        x: &DVector<f64>,
        v: &DVector<f64>,
        kv: &mut DVector<f64>,
    ) -> Result<GainInfo, SdreError> {
        let n = self.a0.nrows();
        check_len("v", v, n)?;
        check_len("K v output", kv, n)?;
        if self.opts.order != 1 {
            let info = self.update(sys, x)?;
            kv.gemv(1.0, &self.k, v, 0.0);
            return Ok(info);
        }
        if self.begin_step(sys, x)? {
            kv.gemv(1.0, &self.l[0], v, 0.0);
            return Ok(self.info0);
        }
        self.first_order_action(v, kv)?;
        // ‖L₁‖_F = ‖L̃₁‖_F (orthogonal Schur vectors)
        if self.correction_too_large(fro(&self.fast.mt)) {
            self.force_recenter = true;
            if self.begin_step(sys, x)? {
                kv.gemv(1.0, &self.l[0], v, 0.0);
                return Ok(self.info0);
            }
            self.first_order_action(v, kv)?;
            let mut info = self.step_info();
            info.recentered = true;
            return Ok(info);
        }
        Ok(self.step_info())
    }

    /// Order 1: u = −R⁻¹ B(x)ᵀ (K(x) x) through [`SdreGain::update_apply`] (same caveat:
    /// `riccati()`/`feedback()` are not updated). Other orders: the default.
    fn regulate(
        &mut self,
        sys: &mut dyn SdcSystem,
        x: &DVector<f64>,
        u: &mut DVector<f64>,
    ) -> Result<GainInfo, SdreError> {
        check_len("u", u, sys.input_dim())?;
        let mut kx = std::mem::take(&mut self.fast.kx);
        let r = self.update_apply(sys, x, x, &mut kx);
        if r.is_ok() {
            self.fast.bkx.gemv_tr(1.0, &self.sdc.b, &kx, 0.0);
            u.gemv(-1.0, self.weights.r_inv(), &self.fast.bkx, 0.0);
        }
        self.fast.kx = kx;
        r
    }

    fn riccati(&self) -> &DMatrix<f64> {
        &self.k
    }
    fn feedback(&self) -> &DMatrix<f64> {
        &self.feedback
    }
    fn sdc(&self) -> &SdcMatrices {
        &self.sdc
    }
    fn state_weight(&self) -> &DMatrix<f64> {
        &self.qx
    }
    fn weights(&self) -> &Weights {
        &self.weights
    }
}
