//! The exact pointwise SDRE controller: the CARE K A + Aᵀ K − K B R⁻¹ Bᵀ K + Q + Ŝ = 0 solved at
//! each state (paper eq. 15), warm-started by Newton–Kleinman from the previous steps' solutions
//! (their extrapolation, then the last one) with a cold (Schur) solve as fallback. Both solves run in the in-place cores of ffsm-riccati
//! with a CARE workspace the controller holds, sized once.

use crate::SdreError;
use crate::gain::{GainInfo, SdreGain};
use crate::system::{SdcMatrices, SdcSystem, evaluate_checked};
use crate::util::{fview, fview_mut, mm};
use crate::weights::{WeightScratch, Weights};
use ffsm_riccati::{CareOptions, CareWorkspace, care_in_place, care_warm_in_place};
use nalgebra::{DMatrix, DVector};

/// Options of [`PointwiseSdre`].
#[derive(Clone, Debug)]
pub struct PointwiseOptions {
    /// Options passed to the CARE solvers (`ffsm_riccati::care_in_place`, `care_warm_in_place`).
    pub care: CareOptions,
    /// Warm-start Newton–Kleinman from the previous solution when there is one.
    pub warm_start: bool,
    /// First try the extrapolation of the previous solutions as the warm start: quadratic,
    /// `3(K_{k−1} − K_{k−2}) + K_{k−3}`, with three of them, linear, `2K_{k−1} − K_{k−2}`, with
    /// two (successive updates are successive samples of one path: the sweep's, the control
    /// loop's). On the paper case the last solution alone is at a relative residual of about
    /// 1e-4–1e-3 of the next step's CARE in mid-move and Newton took 3–5 steps from it; from the
    /// quadratic extrapolation it takes one (`ffsm plan` without re-planning: controller time per
    /// step 95.5 → 50.8 µs). A rejected extrapolated start falls back to the last solution, then
    /// to the cold solve; every result passes the same acceptance tests, so it is the same CARE
    /// solution to the working accuracy.
    pub extrapolate: bool,
    /// A warm solution is accepted only if its relative residual (conventions.md definition) is at
    /// most this and its closed loop is Hurwitz; otherwise the cold solver is used.
    pub max_warm_residual: f64,
    /// A cold solution with a larger relative residual is rejected
    /// ([`SdreError::InaccurateRiccati`]).
    pub max_residual: f64,
}

impl Default for PointwiseOptions {
    fn default() -> Self {
        Self {
            // the warm solves' closed loop is proved Hurwitz by a Lyapunov certificate where it
            // is conclusive (ffsm_riccati::CareOptions::stability_certificate): the eigenvalues
            // of the closed loop took 7.8 % of `ffsm plan` on the paper scenario (perf)
            care: CareOptions {
                estimate_sep: false,
                stability_certificate: true,
                ..CareOptions::default()
            },
            warm_start: true,
            extrapolate: true,
            max_warm_residual: 1e-10,
            max_residual: 1e-8,
        }
    }
}

/// Counters of the solves done by a [`PointwiseSdre`].
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct PointwiseStats {
    /// Accepted warm-started (Newton–Kleinman) solves.
    pub warm_solves: usize,
    /// Cold (Schur) solves, first step included.
    pub cold_solves: usize,
    /// Warm attempts rejected (error, residual too large or closed loop not Hurwitz).
    pub warm_rejected: usize,
    /// Of the accepted warm solves, those from the extrapolated start.
    pub extrapolated_solves: usize,
}

/// Exact pointwise SDRE (paper eq. 12-15): at each state the CARE with A(x), B(x), Q + Ŝ(x), R.
#[derive(Clone, Debug)]
pub struct PointwiseSdre {
    weights: Weights,
    opts: PointwiseOptions,
    warm_opts: CareOptions,
    sdc: SdcMatrices,
    qx: DMatrix<f64>,
    scratch: WeightScratch,
    k: DMatrix<f64>,
    /// The candidate solution (the warm start's guess on entry): it replaces `k` only once
    /// accepted, so that a rejected or failed solve leaves `k` as it was.
    k_new: DMatrix<f64>,
    have_k: bool,
    /// The two solutions before `k` (for the extrapolated warm start).
    k_prev: DMatrix<f64>,
    have_prev: bool,
    k_prev2: DMatrix<f64>,
    have_prev2: bool,
    /// The workspace of the CARE solves (sized for n states and m inputs).
    care_ws: CareWorkspace,
    feedback: DMatrix<f64>,
    stats: PointwiseStats,
    info: GainInfo,
}

impl PointwiseSdre {
    /// A controller for `sys` with `weights` (dimensions checked against the system).
    pub fn new<S: SdcSystem + ?Sized>(
        sys: &S,
        weights: Weights,
        opts: PointwiseOptions,
    ) -> Result<Self, SdreError> {
        let (n, m, p) = (sys.state_dim(), sys.input_dim(), sys.output_dim());
        crate::gain::check_weights(&weights, n, m, p)?;
        let warm_opts = CareOptions {
            warm_fallback: false,
            ..opts.care.clone()
        };
        Ok(Self {
            weights,
            opts,
            warm_opts,
            sdc: SdcMatrices::zeros(n, m, p),
            qx: DMatrix::zeros(n, n),
            scratch: WeightScratch::new(n, m, p),
            k: DMatrix::zeros(n, n),
            k_new: DMatrix::zeros(n, n),
            have_k: false,
            k_prev: DMatrix::zeros(n, n),
            have_prev: false,
            k_prev2: DMatrix::zeros(n, n),
            have_prev2: false,
            care_ws: CareWorkspace::new(n, m),
            feedback: DMatrix::zeros(m, n),
            stats: PointwiseStats::default(),
            info: GainInfo::default(),
        })
    }

    /// Solve counters.
    pub fn stats(&self) -> PointwiseStats {
        self.stats
    }

    /// Forgets the previous solution: the next update is a cold solve.
    pub fn reset_warm_start(&mut self) {
        self.have_k = false;
        self.have_prev = false;
        self.have_prev2 = false;
    }

    /// The options in use.
    pub fn options(&self) -> &PointwiseOptions {
        &self.opts
    }

    /// Replaces the weights (dimensions must match). Forces a cold solve next.
    pub fn set_weights(&mut self, weights: Weights) -> Result<(), SdreError> {
        crate::gain::check_weights(
            &weights,
            self.weights.state_dim(),
            self.weights.input_dim(),
            self.weights.output_dim(),
        )?;
        self.weights = weights;
        self.have_k = false;
        self.have_prev = false;
        self.have_prev2 = false;
        Ok(())
    }

    fn solve(&mut self) -> Result<(), SdreError> {
        if self.have_k && self.opts.warm_start {
            let extrapolate = self.have_prev && self.opts.extrapolate;
            if extrapolate {
                // K_new = 2K − K_prev
                if self.have_prev2 {
                    for (((o, k), p), p2) in self
                        .k_new
                        .iter_mut()
                        .zip(&self.k)
                        .zip(&self.k_prev)
                        .zip(&self.k_prev2)
                    {
                        *o = 3.0 * (k - p) + p2;
                    }
                } else {
                    for ((o, k), p) in self.k_new.iter_mut().zip(&self.k).zip(&self.k_prev) {
                        *o = 2.0 * k - p;
                    }
                }
                if self.warm() {
                    self.stats.extrapolated_solves += 1;
                    return Ok(());
                }
            }
            self.k_new.copy_from(&self.k);
            if self.warm() {
                return Ok(());
            }
        }
        let a = fview(&self.sdc.a);
        let b = fview(&self.sdc.b);
        let q = fview(&self.qx);
        let r = fview(self.weights.r());
        let sol = care_in_place(
            a,
            b,
            q,
            r,
            &self.opts.care,
            fview_mut(&mut self.k_new),
            &mut self.care_ws,
        )
        .map_err(SdreError::riccati("pointwise CARE"))?;
        if sol.relative_residual.is_nan() || sol.relative_residual > self.opts.max_residual {
            return Err(SdreError::InaccurateRiccati {
                context: "pointwise CARE",
                residual: sol.relative_residual,
                bound: self.opts.max_residual,
            });
        }
        self.accept();
        self.stats.cold_solves += 1;
        self.info = GainInfo {
            relative_residual: sol.relative_residual,
            closed_loop_max_real: sol.closed_loop_max_real,
            warm: false,
            recentered: false,
        };
        Ok(())
    }
}

impl PointwiseSdre {
    /// One warm solve from the guess in `k_new`; on acceptance (relative residual at most
    /// [`PointwiseOptions::max_warm_residual`], closed loop Hurwitz) `k_new` becomes the
    /// solution. False (counted as rejected) otherwise, `k` and `k_prev` untouched.
    fn warm(&mut self) -> bool {
        match care_warm_in_place(
            fview(&self.sdc.a),
            fview(&self.sdc.b),
            fview(&self.qx),
            fview(self.weights.r()),
            &self.warm_opts,
            fview_mut(&mut self.k_new),
            &mut self.care_ws,
        ) {
            Ok(sol)
                if sol.relative_residual <= self.opts.max_warm_residual
                    && sol.closed_loop_max_real < 0.0 =>
            {
                self.accept();
                self.stats.warm_solves += 1;
                self.info = GainInfo {
                    relative_residual: sol.relative_residual,
                    closed_loop_max_real: sol.closed_loop_max_real,
                    warm: true,
                    recentered: false,
                };
                true
            }
            _ => {
                self.stats.warm_rejected += 1;
                false
            }
        }
    }

    /// `k_new` is the new solution: (k_prev, k) ← (k, k_new).
    fn accept(&mut self) {
        std::mem::swap(&mut self.k_prev2, &mut self.k_prev);
        std::mem::swap(&mut self.k_prev, &mut self.k);
        std::mem::swap(&mut self.k, &mut self.k_new);
        self.have_prev2 = self.have_prev;
        self.have_prev = self.have_k;
        self.have_k = true;
    }
}

impl SdreGain for PointwiseSdre {
    fn update(&mut self, sys: &mut dyn SdcSystem, x: &DVector<f64>) -> Result<GainInfo, SdreError> {
        evaluate_checked(sys, x, &mut self.sdc)?;
        self.weights
            .output_weight_into(&self.sdc.c, &mut self.scratch.s_hat, &mut self.scratch.sc);
        self.qx.copy_from(self.weights.q());
        self.qx += &self.scratch.s_hat;
        self.solve()?;
        // feedback = R⁻¹ Bᵀ K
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
        Ok(self.info)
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
    /// The new R is validated with Q and S into new [`Weights`]; the previous solution stays the
    /// warm start (guarded like every warm solve: a residual or stability failure falls back to
    /// a cold solve).
    fn set_input_weight(&mut self, r: &DMatrix<f64>) -> Result<(), SdreError> {
        let w = Weights::new(
            self.weights.state_dim(),
            self.weights.input_dim(),
            self.weights.output_dim(),
            self.weights.q().clone(),
            r.clone(),
            self.weights.s().clone(),
        )?;
        self.weights = w;
        Ok(())
    }

    fn weights(&self) -> &Weights {
        &self.weights
    }
}
