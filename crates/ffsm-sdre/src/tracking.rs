//! The SDRE tracking law u = u_ref + R⁻¹B(x)ᵀ(K(x) e + λ_ff), e = X_des − X (paper eq. 8, 12, 24),
//! and the costate feed-forward λ_ff from a backward sweep along a known desired trajectory (LQ
//! tracking with preview, SDC matrices frozen per step). Derivation: docs/theory.md §3.

use crate::SdreError;
use crate::gain::{GainInfo, SdreGain};
use crate::system::SdcSystem;
use crate::util::{check_finite_vec, check_len, mm};
use ffsm_riccati::ExpmWorkspace;
use nalgebra::{DMatrix, DVector};

/// Which torque the cost penalises (docs/theory.md §3).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum TorquePenalty {
    /// (u − u_des)ᵀR(u − u_des): classical tracking; u_ref = u_des, λ_ff driven by the base term
    /// Ŝ X_des only (λ_ff ≡ 0 when S = 0: pure error feedback plus inverse-dynamics feed-forward).
    Deviation,
    /// uᵀRu, the paper's eq. 9: u_ref = 0 and the whole feed-forward comes from λ_ff, whose sweep
    /// is driven by −K B u_des + Ŝ X_des. This is the law that can trade tracking for torque.
    Total,
}

/// One sample of the desired motion: time, desired state X_des (eq. 8) and the input u_des that
/// produces it (for the arm u_des = H*(q_des) q̈_des + c*(q_des, q̇_des), paper eq. 5).
#[derive(Clone, Debug, PartialEq)]
pub struct DesiredSample {
    /// Time (s).
    pub t: f64,
    /// Desired state X_des(t) (length n).
    pub x: DVector<f64>,
    /// Desired input u_des(t) (length m).
    pub u: DVector<f64>,
}

/// The costate feed-forward λ_ff(t) on the desired trajectory's time grid.
///
/// Backward sweep of λ̇ = −A_clᵀλ + Ŝ X_des − σ K B u_des, λ(t_f) = 0 (σ = 1 for
/// [`TorquePenalty::Total`], 0 for [`TorquePenalty::Deviation`]), with A(X_des,k), B(X_des,k),
/// K(X_des,k), Ŝ(X_des,k) frozen on [t_k, t_{k+1}] and each step integrated exactly (zero-order
/// hold) through the exponential of the augmented matrix [[A_clᵀ, −r], [0, 0]]·h.
#[derive(Clone, Debug)]
pub struct CostateSweep {
    times: Vec<f64>,
    lambda: Vec<DVector<f64>>,
    penalty: TorquePenalty,
}

/// The trajectory the tracking law with a costate feed-forward plans on the frozen SDC models
/// ([`CostateSweep::compute_with_prediction`]): at each grid time the predicted state x*, its
/// rate ẋ* = A_cl x* + B(F X_des + R⁻¹Bᵀλ_ff) and the predicted input
/// u* = F(X_des − x*) + R⁻¹Bᵀλ_ff, with A, B, F = R⁻¹BᵀK frozen at X_des over each step and
/// each step integrated exactly (zero-order hold).
#[derive(Clone, Debug)]
pub struct PredictedTrajectory {
    /// x*(t_k).
    pub x: Vec<DVector<f64>>,
    /// ẋ*(t_k) (the frozen model's rate at the start of step k; the last repeats the one before).
    pub xdot: Vec<DVector<f64>>,
    /// u*(t_k).
    pub u: Vec<DVector<f64>>,
}

impl CostateSweep {
    /// Runs the sweep with the gain provider `gain` (its state is advanced along the path, so a
    /// pointwise SDRE warm-starts from step to step). `desired` must have strictly increasing times
    /// and at least two samples.
    pub fn compute(
        sys: &mut dyn SdcSystem,
        gain: &mut dyn SdreGain,
        desired: &[DesiredSample],
        penalty: TorquePenalty,
    ) -> Result<Self, SdreError> {
        Self::sweep(sys, gain, desired, penalty, None, None)
    }

    /// [`CostateSweep::compute`], and the trajectory the law plans from `x0` on the same frozen
    /// models ([`PredictedTrajectory`]): what the feed-forward assumes the state will do. With
    /// [`TorquePenalty::Total`] it departs from X_des where the torque saving is worth the
    /// error; a controller can then realize it on the true system by tracking x* with the exact
    /// inverse dynamics of ẋ* instead of applying the frozen-model torque open loop.
    pub fn compute_with_prediction(
        sys: &mut dyn SdcSystem,
        gain: &mut dyn SdreGain,
        desired: &[DesiredSample],
        penalty: TorquePenalty,
        x0: &DVector<f64>,
    ) -> Result<(Self, PredictedTrajectory), SdreError> {
        Self::compute_with_prediction_scheduled(sys, gain, desired, penalty, x0, None)
    }

    /// [`CostateSweep::compute_with_prediction`] with a time-varying input weight: when
    /// `r_schedule` is given (one m×m R per sample of `desired`), R(t_k) is set in the gain
    /// ([`SdreGain::set_input_weight`]) before its update at sample k, so the sweep and the
    /// planned trajectory see the R of each step (paper eq. 30 along the run).
    pub fn compute_with_prediction_scheduled(
        sys: &mut dyn SdcSystem,
        gain: &mut dyn SdreGain,
        desired: &[DesiredSample],
        penalty: TorquePenalty,
        x0: &DVector<f64>,
        r_schedule: Option<&[DMatrix<f64>]>,
    ) -> Result<(Self, PredictedTrajectory), SdreError> {
        check_len("initial state", x0, sys.state_dim())?;
        check_finite_vec("initial state", x0)?;
        if let Some(r) = r_schedule
            && r.len() != desired.len()
        {
            return Err(SdreError::InvalidParameter {
                name: "r_schedule",
                reason: format!(
                    "has {} entries for {} desired samples",
                    r.len(),
                    desired.len()
                ),
            });
        }
        let mut steps = Vec::with_capacity(desired.len().saturating_sub(1));
        let sweep = Self::sweep(sys, gain, desired, penalty, Some(&mut steps), r_schedule)?;
        let n = sys.state_dim();
        let len = desired.len();
        let mut x = vec![DVector::zeros(n); len];
        let mut xdot = vec![DVector::zeros(n); len];
        let mut u = vec![DVector::zeros(sys.input_dim()); len];
        x[0].copy_from(x0);
        let mut aug = DMatrix::zeros(n + 1, n + 1);
        let mut expm = ExpmWorkspace::new(n + 1);
        // steps were stored backward: step k is steps[len - 2 - k]
        for k in 0..len - 1 {
            let st = &steps[len - 2 - k];
            // g = B F X_des + B R⁻¹Bᵀλ, ẋ = A_cl x + g, u = F (X_des − x) + R⁻¹Bᵀλ
            let lam = &sweep.lambda[k];
            let ff = &st.rinv_bt * lam;
            let mut g = st.bfx.clone();
            g.gemv(1.0, &st.b, &ff, 1.0);
            let mut xd = g.clone();
            xd.gemv(1.0, &st.acl, &x[k], 1.0);
            let e = &desired[k].x - &x[k];
            let mut uk = ff;
            uk.gemv(1.0, &st.f, &e, 1.0);
            xdot[k] = xd;
            u[k] = uk;
            let h = desired[k + 1].t - desired[k].t;
            aug.fill(0.0);
            for j in 0..n {
                for i in 0..n {
                    aug[(i, j)] = st.acl[(i, j)] * h;
                }
                aug[(j, n)] = g[j] * h;
            }
            let ex = expm
                .expm(mat_ref(&aug))
                .map_err(SdreError::riccati("the predicted state's step exponential"))?;
            let mut next = DVector::zeros(n);
            for i in 0..n {
                let mut v = ex[(i, n)];
                for j in 0..n {
                    v += ex[(i, j)] * x[k][j];
                }
                next[i] = v;
            }
            check_finite_vec("predicted state", &next)?;
            x[k + 1] = next;
        }
        xdot[len - 1] = xdot[len - 2].clone();
        u[len - 1] = u[len - 2].clone();
        Ok((sweep, PredictedTrajectory { x, xdot, u }))
    }

    fn sweep(
        sys: &mut dyn SdcSystem,
        gain: &mut dyn SdreGain,
        desired: &[DesiredSample],
        penalty: TorquePenalty,
        mut steps: Option<&mut Vec<FrozenStep>>,
        r_schedule: Option<&[DMatrix<f64>]>,
    ) -> Result<Self, SdreError> {
        let n = sys.state_dim();
        let m = sys.input_dim();
        if desired.len() < 2 {
            return Err(SdreError::InvalidParameter {
                name: "desired",
                reason: format!("need at least 2 samples, got {}", desired.len()),
            });
        }
        for (k, s) in desired.iter().enumerate() {
            check_len("desired state", &s.x, n)?;
            check_len("desired input", &s.u, m)?;
            check_finite_vec("desired state", &s.x)?;
            check_finite_vec("desired input", &s.u)?;
            if !s.t.is_finite() || (k > 0 && s.t <= desired[k - 1].t) {
                return Err(SdreError::InvalidParameter {
                    name: "desired[].t",
                    reason: format!("times must be finite and strictly increasing (sample {k})"),
                });
            }
        }
        let len = desired.len();
        let mut lambda = vec![DVector::zeros(n); len];
        let mut aug = DMatrix::zeros(n + 1, n + 1);
        let mut expm = ExpmWorkspace::new(n + 1);
        let mut acl = DMatrix::zeros(n, n);
        let mut r = DVector::zeros(n);
        let mut bu = DVector::zeros(n);
        for k in (0..len - 1).rev() {
            let s = &desired[k];
            if let Some(r) = r_schedule {
                gain.set_input_weight(&r[k])?;
            }
            gain.update(sys, &s.x)?;
            let sdc = gain.sdc();
            let kk = gain.riccati();
            // A_cl = A − B R⁻¹ Bᵀ K
            acl.copy_from(&sdc.a);
            let fb = gain.feedback();
            mm(&mut acl, -1.0, &sdc.b, false, fb, false, true);
            // r = Ŝ X_des − σ K B u_des, Ŝ = (Q + Ŝ) − Q
            r.gemv(1.0, gain.state_weight(), &s.x, 0.0);
            r.gemv(-1.0, gain.weights().q(), &s.x, 1.0);
            if penalty == TorquePenalty::Total {
                bu.gemv(1.0, &sdc.b, &s.u, 0.0);
                r.gemv(-1.0, kk, &bu, 1.0);
            }
            if let Some(st) = steps.as_deref_mut() {
                let rinv_bt = gain.weights().r_inv() * sdc.b.transpose();
                st.push(FrozenStep {
                    acl: acl.clone(),
                    bfx: &sdc.b * (fb * &s.x),
                    b: sdc.b.clone(),
                    f: fb.clone(),
                    rinv_bt,
                });
            }
            let h = desired[k + 1].t - s.t;
            aug.fill(0.0);
            for j in 0..n {
                for i in 0..n {
                    aug[(i, j)] = acl[(j, i)] * h;
                }
                aug[(j, n)] = -r[j] * h;
            }
            let e = expm
                .expm(mat_ref(&aug))
                .map_err(SdreError::riccati("the costate step exponential"))?;
            let (head, tail) = lambda.split_at_mut(k + 1);
            let next = &tail[0];
            let cur = &mut head[k];
            for i in 0..n {
                let mut v = e[(i, n)];
                for j in 0..n {
                    v += e[(i, j)] * next[j];
                }
                cur[i] = v;
            }
            check_finite_vec("costate λ_ff", cur)?;
        }
        Ok(Self {
            times: desired.iter().map(|s| s.t).collect(),
            lambda,
            penalty,
        })
    }

    /// The penalty the sweep was computed for.
    pub fn penalty(&self) -> TorquePenalty {
        self.penalty
    }

    /// The time grid.
    pub fn times(&self) -> &[f64] {
        &self.times
    }

    /// λ_ff at the grid points.
    pub fn values(&self) -> &[DVector<f64>] {
        &self.lambda
    }

    /// λ_ff(t) by linear interpolation (clamped to the grid's ends) into `out`.
    pub fn at(&self, t: f64, out: &mut DVector<f64>) -> Result<(), SdreError> {
        check_len("λ_ff output", out, self.lambda[0].len())?;
        let ts = &self.times;
        if t <= ts[0] {
            out.copy_from(&self.lambda[0]);
            return Ok(());
        }
        let last = ts.len() - 1;
        if t >= ts[last] {
            out.copy_from(&self.lambda[last]);
            return Ok(());
        }
        let k = ts.partition_point(|&s| s <= t) - 1;
        let w = (t - ts[k]) / (ts[k + 1] - ts[k]);
        out.copy_from(&self.lambda[k]);
        *out *= 1.0 - w;
        out.axpy(w, &self.lambda[k + 1], 1.0);
        Ok(())
    }
}

/// One step's frozen matrices of a sweep, kept for the prediction: A_cl, B F X_des, B,
/// F = R⁻¹BᵀK and R⁻¹Bᵀ.
#[derive(Clone, Debug)]
struct FrozenStep {
    acl: DMatrix<f64>,
    bfx: DVector<f64>,
    b: DMatrix<f64>,
    f: DMatrix<f64>,
    rinv_bt: DMatrix<f64>,
}

/// The tracking law u = u_ref + R⁻¹B(x)ᵀ(K(x) e + λ_ff), e = X_des − X (docs/theory.md §3).
///
/// Regulation (X_des = 0, u_des = 0, λ_ff = 0) gives u = −R⁻¹BᵀK X: paper eq. 12 with λ = K X
/// (eq. 14), and with a Taylor gain K = L₀ + L₁ paper eq. 24.
///
/// With a gain hold ([`TrackingLaw::with_gain_hold`], period p > 1) the gain K and B are updated
/// at steps 0, p, 2p, … and held in between, while the law itself runs every step
/// ([`TrackingLaw::control_held`]); with p = 1 every step takes [`TrackingLaw::control`], which
/// for a Taylor gain of order 1 never forms K (the fast Schur-coordinate path).
#[derive(Clone, Debug)]
pub struct TrackingLaw {
    penalty: TorquePenalty,
    e: DVector<f64>,
    w: DVector<f64>,
    bw: DVector<f64>,
    period: usize,
    k_held: DMatrix<f64>,
    b_held: DMatrix<f64>,
    info_held: Option<GainInfo>,
}

impl TrackingLaw {
    /// A law for n states and m inputs.
    pub fn new(n: usize, m: usize, penalty: TorquePenalty) -> Self {
        Self {
            penalty,
            e: DVector::zeros(n),
            w: DVector::zeros(n),
            bw: DVector::zeros(m),
            period: 1,
            k_held: DMatrix::zeros(0, 0),
            b_held: DMatrix::zeros(0, 0),
            info_held: None,
        }
    }

    /// A law whose gain is updated every `period` (≥ 1) steps of [`TrackingLaw::control_held`]
    /// and held in between (zero-order hold of K(x) and B(x) at the update state).
    pub fn with_gain_hold(
        n: usize,
        m: usize,
        penalty: TorquePenalty,
        period: usize,
    ) -> Result<Self, SdreError> {
        if period == 0 {
            return Err(SdreError::InvalidParameter {
                name: "gain update period",
                reason: "must be ≥ 1 step".into(),
            });
        }
        let (kn, bn, bm) = if period > 1 { (n, n, m) } else { (0, 0, 0) };
        Ok(Self {
            period,
            k_held: DMatrix::zeros(kn, kn),
            b_held: DMatrix::zeros(bn, bm),
            ..Self::new(n, m, penalty)
        })
    }

    /// The gain update period (1: every step).
    pub fn gain_update_period(&self) -> usize {
        self.period
    }

    /// The torque penalty of the law.
    pub fn penalty(&self) -> TorquePenalty {
        self.penalty
    }

    /// The law at step `step` of a run with the gain hold: the gain is updated at `x` when
    /// `step` is a multiple of the period (always for period 1, through the fast
    /// [`TrackingLaw::control`]) and the held K and B are used otherwise:
    /// u = u_ref + R⁻¹B_holdᵀ(K_hold (x_des − x) + λ_ff). Returns the diagnostics of the last
    /// update. A held step before any update is an error.
    #[allow(clippy::too_many_arguments)]
    pub fn control_held(
        &mut self,
        step: usize,
        gain: &mut dyn SdreGain,
        sys: &mut dyn SdcSystem,
        x: &DVector<f64>,
        x_des: &DVector<f64>,
        u_des: &DVector<f64>,
        lambda_ff: Option<&DVector<f64>>,
        u: &mut DVector<f64>,
    ) -> Result<GainInfo, SdreError> {
        if self.period == 1 {
            return self.control(gain, sys, x, x_des, u_des, lambda_ff, u);
        }
        self.check_args(sys, x, x_des, u_des, lambda_ff, u)?;
        if step.is_multiple_of(self.period) {
            let info = gain.update(sys, x)?;
            self.k_held.copy_from(gain.riccati());
            self.b_held.copy_from(&gain.sdc().b);
            self.info_held = Some(info);
        }
        let info = self.info_held.ok_or(SdreError::InvalidParameter {
            name: "step",
            reason: format!(
                "step {step} holds a gain that was never updated (the first step must be a multiple of the period {})",
                self.period
            ),
        })?;
        self.e.copy_from(x_des);
        self.e -= x;
        self.w.gemv(1.0, &self.k_held, &self.e, 0.0);
        finish(
            self.penalty,
            &mut self.w,
            &mut self.bw,
            &self.b_held,
            gain.weights().r_inv(),
            u_des,
            lambda_ff,
            u,
        );
        Ok(info)
    }

    /// The error e = X_des − X of the last call (paper eq. 8).
    pub fn error(&self) -> &DVector<f64> {
        &self.e
    }

    /// Updates `gain` at the actual state `x` and writes the control into `u`:
    /// u = u_ref + R⁻¹B(x)ᵀ(K(x)(x_des − x) + λ_ff) with u_ref = u_des for
    /// [`TorquePenalty::Deviation`] and 0 for [`TorquePenalty::Total`]; `lambda_ff = None` means 0.
    #[allow(clippy::too_many_arguments)]
    pub fn control(
        &mut self,
        gain: &mut dyn SdreGain,
        sys: &mut dyn SdcSystem,
        x: &DVector<f64>,
        x_des: &DVector<f64>,
        u_des: &DVector<f64>,
        lambda_ff: Option<&DVector<f64>>,
        u: &mut DVector<f64>,
    ) -> Result<GainInfo, SdreError> {
        self.check_args(sys, x, x_des, u_des, lambda_ff, u)?;
        self.e.copy_from(x_des);
        self.e -= x;
        // w = K e + λ_ff (K e through update_apply: the Taylor order-1 step never forms K);
        // u = u_ref + R⁻¹ (Bᵀ w)
        let info = gain.update_apply(sys, x, &self.e, &mut self.w)?;
        finish(
            self.penalty,
            &mut self.w,
            &mut self.bw,
            &gain.sdc().b,
            gain.weights().r_inv(),
            u_des,
            lambda_ff,
            u,
        );
        Ok(info)
    }

    /// The lengths of the law's arguments and workspace against the system's n and m.
    fn check_args(
        &self,
        sys: &dyn SdcSystem,
        x: &DVector<f64>,
        x_des: &DVector<f64>,
        u_des: &DVector<f64>,
        lambda_ff: Option<&DVector<f64>>,
        u: &DVector<f64>,
    ) -> Result<(), SdreError> {
        let n = sys.state_dim();
        let m = sys.input_dim();
        check_len("x_des", x_des, n)?;
        check_len("u_des", u_des, m)?;
        check_len("u", u, m)?;
        check_len("state x", x, n)?;
        check_shape_vec(&self.e, n)?;
        check_len("tracking-law workspace (built for another m)", &self.bw, m)?;
        if let Some(l) = lambda_ff {
            check_len("λ_ff", l, n)?;
        }
        Ok(())
    }
}

/// The end of the law once w = K e is known: w += λ_ff, then u = u_ref + R⁻¹ (Bᵀ w) with
/// u_ref = u_des for [`TorquePenalty::Deviation`] and 0 for [`TorquePenalty::Total`].
#[allow(clippy::too_many_arguments)]
fn finish(
    penalty: TorquePenalty,
    w: &mut DVector<f64>,
    bw: &mut DVector<f64>,
    b: &DMatrix<f64>,
    r_inv: &DMatrix<f64>,
    u_des: &DVector<f64>,
    lambda_ff: Option<&DVector<f64>>,
    u: &mut DVector<f64>,
) {
    if let Some(l) = lambda_ff {
        *w += l;
    }
    bw.gemv_tr(1.0, b, w, 0.0);
    match penalty {
        TorquePenalty::Deviation => u.copy_from(u_des),
        TorquePenalty::Total => u.fill(0.0),
    }
    u.gemv(1.0, r_inv, bw, 1.0);
}

fn check_shape_vec(v: &DVector<f64>, n: usize) -> Result<(), SdreError> {
    check_len("tracking-law workspace (built for another n)", v, n)
}

/// A faer view of a column-major nalgebra matrix (for ffsm_riccati's kernels).
fn mat_ref(m: &DMatrix<f64>) -> faer::MatRef<'_, f64> {
    faer::MatRef::from_column_major_slice(m.as_slice(), m.nrows(), m.ncols())
}
