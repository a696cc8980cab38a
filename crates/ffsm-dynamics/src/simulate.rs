//! Free-floating simulators: fixed-step Runge–Kutta–Munthe-Kaas RK4 on SO(3) × R³ × Rⁿ for the full dynamics (floating-base ABA) and for the reduced zero-momentum joint-space model (paper eq. 5-6).
//!
//! The base orientation evolves by `Ṙ = [ω]× R` with `ω` in Σ_I axes. RKMK
//! (Munthe-Kaas 1998; Hairer, Lubich & Wanner, *Geometric Numerical
//! Integration*, §IV.8) writes `R(t₀ + s) = exp([Θ(s)]×) R₀` and integrates
//! `Θ̇ = dexp⁻¹_Θ(ω) = J_l(Θ)⁻¹ ω` in the vector space so(3) ≅ R³ with the
//! classical RK4 tableau, while position, twist, `q`, `q̇` use RK4 directly.
//! This keeps `R` exactly on SO(3) (a unit quaternion, renormalized against
//! round-off) and inherits RK4's fourth order; the tests measure the order.

use crate::aba::aba_unchecked;
use crate::derivatives::reduced_forward_derivatives_unchecked;
use crate::free_floating::{base_twist_for_momentum, momentum, reduced_unchecked};
use crate::kinematics::{check_data, check_finite6, check_vec};
use crate::sensitivity::StepJacobian;
use crate::{Data, DynamicsError, Model};
use ffsm_spatial::{Force, Motion, Transform, Vec3, quat, so3};
use nalgebra::{DVector, UnitQuaternion, Vector3};

/// `dexp⁻¹_θ(x) = J_l(θ)⁻¹ x` (left trivialization, `ffsm_spatial::so3::left_jacobian_inv`).
#[inline]
fn dexp_inv(theta: &Vec3, x: &Vec3) -> Vec3 {
    so3::left_jacobian_inv(theta) * x
}

/// `exp([θ]×) R₀` as a unit quaternion (`ffsm_spatial::quat::integrate_world` with `dt = 1`).
#[inline]
fn rotate_left(theta: &Vec3, q0: &UnitQuaternion<f64>) -> UnitQuaternion<f64> {
    quat::integrate_world(q0, theta, 1.0)
}

/// The state of the full free-floating simulation.
#[derive(Debug, Clone, PartialEq)]
pub struct FloatingState {
    /// Position of the base origin in Σ_I (m).
    pub base_position: Vector3<f64>,
    /// Base orientation `ᴵR_b` as a unit quaternion.
    pub base_orientation: UnitQuaternion<f64>,
    /// Base twist `ẋ_b = [v_o; ω]`, Σ_I axes.
    pub base_twist: Motion,
    /// Joint positions.
    pub q: DVector<f64>,
    /// Joint rates.
    pub qd: DVector<f64>,
}

impl FloatingState {
    /// Base at `base_pose` with the base twist making the total momentum zero
    /// for the joint rates `qd` (paper eq. 2, 4: `ẋ_b = J_bm q̇`).
    pub fn zero_momentum(
        model: &Model,
        data: &mut Data,
        base_pose: &Transform,
        q: &[f64],
        qd: &[f64],
    ) -> Result<FloatingState, DynamicsError> {
        let base_twist = base_twist_for_momentum(model, data, base_pose, q, qd, &Force::zero())?;
        Ok(FloatingState {
            base_position: base_pose.trans,
            base_orientation: quat::from_matrix(&base_pose.rot),
            base_twist,
            q: DVector::from_column_slice(q),
            qd: DVector::from_column_slice(qd),
        })
    }

    /// The base pose `ᴵM_b`.
    pub fn base_pose(&self) -> Transform {
        Transform::new(quat::to_matrix(&self.base_orientation), self.base_position)
    }
}

fn check_state(
    n: usize,
    p: &Vector3<f64>,
    quat: &UnitQuaternion<f64>,
    q: &DVector<f64>,
    qd: &DVector<f64>,
    time: f64,
) -> Result<(), DynamicsError> {
    let nf = |what, index| DynamicsError::NonFinite {
        what,
        index,
        time: Some(time),
    };
    check_vec("state.q", q.as_slice(), n).map_err(|e| add_time(e, time))?;
    check_vec("state.qd", qd.as_slice(), n).map_err(|e| add_time(e, time))?;
    if let Some(i) = p.iter().position(|x| !x.is_finite()) {
        return Err(nf("state.base_position", i));
    }
    if let Some(i) = quat.coords.iter().position(|x| !x.is_finite()) {
        return Err(nf("state.base_orientation", i));
    }
    Ok(())
}

/// Checks an intermediate RK4 stage (joint state, base position and attitude increment) for
/// NaN/Inf, naming the quantity and the stage time.
fn check_stage(
    n: usize,
    q: &DVector<f64>,
    qd: &DVector<f64>,
    p: &Vector3<f64>,
    theta: &Vec3,
    time: f64,
) -> Result<(), DynamicsError> {
    check_vec("state.q (RK4 stage)", q.as_slice(), n).map_err(|e| add_time(e, time))?;
    check_vec("state.qd (RK4 stage)", qd.as_slice(), n).map_err(|e| add_time(e, time))?;
    let nf = |what, index| DynamicsError::NonFinite {
        what,
        index,
        time: Some(time),
    };
    if let Some(i) = p.iter().position(|x| !x.is_finite()) {
        return Err(nf("state.base_position (RK4 stage)", i));
    }
    if let Some(i) = theta.iter().position(|x| !x.is_finite()) {
        return Err(nf("base attitude increment (RK4 stage)", i));
    }
    Ok(())
}

fn add_time(e: DynamicsError, t: f64) -> DynamicsError {
    match e {
        DynamicsError::NonFinite { what, index, .. } => DynamicsError::NonFinite {
            what,
            index,
            time: Some(t),
        },
        other => other,
    }
}

/// The part of a model's state integrated by plain RK4 beyond `(p, R, q, q̇)`: the base twist
/// for the full model, nothing for the reduced one (whose base twist follows from eq. 4).
trait ExtraState: Copy {
    /// The value held before a stage's derivative is stored (never read).
    fn zero() -> Self;
    /// `self + k h`: the stage value from the previous stage's derivative `k`.
    fn stage(&self, k: &Self, h: f64) -> Self;
    /// `self + (k₀ + 2k₁ + 2k₂ + k₃) w`: the classical RK4 update with `w = dt / 6`.
    fn combine(&self, k: &[Self; 4], w: f64) -> Self;
    /// Fails (naming `what`, at time `t`) if a component is not finite.
    fn check(&self, what: &'static str, t: f64) -> Result<(), DynamicsError>;
}

impl ExtraState for Motion {
    #[inline]
    fn zero() -> Motion {
        Motion::zero()
    }
    #[inline]
    fn stage(&self, k: &Motion, h: f64) -> Motion {
        *self + *k * h
    }
    #[inline]
    fn combine(&self, k: &[Motion; 4], w: f64) -> Motion {
        *self + (k[0] + k[1] * 2.0 + k[2] * 2.0 + k[3]) * w
    }
    fn check(&self, what: &'static str, t: f64) -> Result<(), DynamicsError> {
        check_finite6(what, &self.lin, &self.ang).map_err(|e| add_time(e, t))
    }
}

impl ExtraState for () {
    #[inline]
    fn zero() {}
    #[inline]
    fn stage(&self, _: &(), _: f64) {}
    #[inline]
    fn combine(&self, _: &[(); 4], _: f64) {}
    fn check(&self, _: &'static str, _: f64) -> Result<(), DynamicsError> {
        Ok(())
    }
}

/// The model an RKMK4 step integrates: its stage derivative at a stage state.
trait StageDynamics {
    /// The state beyond `(p, R, q, q̇)` and its derivative.
    type Extra: ExtraState;
    /// Whether [`StageDynamics::derivative`] can also leave the stage derivative's own
    /// derivatives in `data.deriv` (what a step's tangent needs).
    const HAS_DERIVATIVES: bool;
    /// Evaluates the derivative at base pose `pose`, joint state `(q, q̇)` and extra state
    /// `extra` under `tau`: returns the base twist `ẋ_b = [ṗ; ω]` (Σ_I axes) and the extra
    /// state's derivative, with `q̈` left in `data.qdd`; with `derivatives` (only asked of a
    /// model with [`StageDynamics::HAS_DERIVATIVES`]) also their derivatives in `data.deriv`.
    fn derivative(
        data: &mut Data,
        pose: &Transform,
        q: &[f64],
        qd: &[f64],
        extra: &Self::Extra,
        tau: &[f64],
        derivatives: bool,
    ) -> Result<(Motion, Self::Extra), DynamicsError>;
}

/// The full free-floating dynamics (paper eq. 1 with `F_b = 0`, `F_e = 0`) by the
/// floating-base ABA; the extra state is the base twist, its derivative the base acceleration.
struct FullDynamics;

impl StageDynamics for FullDynamics {
    type Extra = Motion;
    const HAS_DERIVATIVES: bool = false;
    #[inline]
    fn derivative(
        data: &mut Data,
        pose: &Transform,
        q: &[f64],
        qd: &[f64],
        x: &Motion,
        tau: &[f64],
        _: bool,
    ) -> Result<(Motion, Motion), DynamicsError> {
        aba_unchecked(data, pose, q, x, qd, tau, &Force::zero())?;
        Ok((*x, data.base_acc))
    }
}

/// The reduced zero-momentum model of paper eq. 5-6 (`q̈ = H*⁻¹ (τ − c*)`), the base twist
/// from eq. 4 (`ẋ_b = J_bm q̇`); no extra state.
struct ReducedDynamics;

impl StageDynamics for ReducedDynamics {
    type Extra = ();
    const HAS_DERIVATIVES: bool = true;
    #[inline]
    fn derivative(
        data: &mut Data,
        pose: &Transform,
        q: &[f64],
        qd: &[f64],
        _: &(),
        tau: &[f64],
        derivatives: bool,
    ) -> Result<(Motion, ()), DynamicsError> {
        if derivatives {
            reduced_forward_derivatives_unchecked(data, pose, q, qd, tau)?;
        } else {
            reduced_unchecked(data, pose, q, qd, tau)?;
        }
        Ok((data.ff.base_twist, ()))
    }
}

/// The state an RKMK4 step advances in place, borrowed from a [`FloatingState`] or a
/// [`ReducedState`].
struct StepState<'a, E> {
    p: &'a mut Vector3<f64>,
    r: &'a mut UnitQuaternion<f64>,
    extra: &'a mut E,
    q: &'a mut DVector<f64>,
    qd: &'a mut DVector<f64>,
}

/// The RKMK4 stepper shared by [`Simulator`] and [`ReducedSimulator`]: the workspace (`Data`,
/// the stage joint state and the four stage slopes of `q` and `q̇`, allocated once) and the
/// simulated time.
#[derive(Debug, Clone)]
struct Rkmk4 {
    data: Data,
    time: f64,
    q: DVector<f64>,
    qd: DVector<f64>,
    kq: [DVector<f64>; 4],
    kqd: [DVector<f64>; 4],
}

impl Rkmk4 {
    fn new(model: &Model) -> Rkmk4 {
        let n = model.nq();
        let z = DVector::zeros(n);
        Rkmk4 {
            data: Data::new(model),
            time: 0.0,
            q: z.clone(),
            qd: z.clone(),
            kq: [z.clone(), z.clone(), z.clone(), z.clone()],
            kqd: [z.clone(), z.clone(), z.clone(), z],
        }
    }

    /// One step of `dt` under `tau` held constant: the classical RK4 tableau (nodes
    /// `c = [0, ½, ½, 1]`, weights `[1, 2, 2, 1] / 6`) for `p`, the extra state, `q`, `q̇`, and
    /// RKMK for the attitude (`R = exp([Θ]×) R₀`, `Θ̇ = dexp⁻¹_Θ(ω)`). The state is checked
    /// finite before the step, at every later stage (before the model sees it) and after.
    /// With `jac`, the step's forward-mode derivative rides along (the stage tangents of
    /// `crate::sensitivity`), for a model with [`StageDynamics::HAS_DERIVATIVES`].
    fn step<D: StageDynamics>(
        &mut self,
        model: &Model,
        state: StepState<'_, D::Extra>,
        tau: &[f64],
        dt: f64,
        mut jac: Option<&mut StepJacobian>,
    ) -> Result<(), DynamicsError> {
        debug_assert!(jac.is_none() || D::HAS_DERIVATIVES);
        check_data(model, &self.data)?;
        if dt.is_nan() || dt <= 0.0 || !dt.is_finite() {
            return Err(DynamicsError::BadTimeStep { dt });
        }
        let n = model.nq();
        let t = self.time;
        check_state(n, state.p, state.r, state.q, state.qd, t)?;
        state.extra.check("state.base_twist", t)?;
        check_vec("tau", tau, n).map_err(|e| add_time(e, t))?;

        let p0 = *state.p;
        let r0 = *state.r;
        let x0 = *state.extra;
        let c = [0.0, 0.5, 0.5, 1.0];
        let mut dp = [Vec3::zeros(); 4];
        let mut dth = [Vec3::zeros(); 4];
        let mut dx = [D::Extra::zero(); 4];
        for s in 0..4 {
            let h = c[s] * dt;
            self.q.copy_from(state.q);
            self.qd.copy_from(state.qd);
            let (theta, p, x) = if s == 0 {
                (Vec3::zeros(), p0, x0)
            } else {
                self.q.axpy(h, &self.kq[s - 1], 1.0);
                self.qd.axpy(h, &self.kqd[s - 1], 1.0);
                (dth[s - 1] * h, p0 + dp[s - 1] * h, x0.stage(&dx[s - 1], h))
            };
            if s > 0 {
                // An overflow inside the step shows up here, named, before the model would see it.
                check_stage(n, &self.q, &self.qd, &p, &theta, t + h)?;
                x.check("state.base_twist (RK4 stage)", t + h)?;
            }
            let rq = rotate_left(&theta, &r0);
            let pose = Transform::new(quat::to_matrix(&rq), p);
            let (twist, xdot) = D::derivative(
                &mut self.data,
                &pose,
                self.q.as_slice(),
                self.qd.as_slice(),
                &x,
                tau,
                jac.is_some(),
            )
            .map_err(|e| add_time(e, t))?;
            if let Some(j) = jac.as_deref_mut() {
                j.t.stage_inputs(s, h, &theta);
                j.t.stage_slopes(s, &theta, &twist, &self.data);
            }
            dp[s] = twist.lin;
            dth[s] = dexp_inv(&theta, &twist.ang);
            dx[s] = xdot;
            self.kq[s].copy_from(&self.qd);
            self.kqd[s].copy_from(&self.data.qdd);
        }
        let w = dt / 6.0;
        let comb3 = |k: &[Vec3; 4]| (k[0] + k[1] * 2.0 + k[2] * 2.0 + k[3]) * w;
        *state.p = p0 + comb3(&dp);
        *state.r = rotate_left(&comb3(&dth), &r0);
        if let Some(j) = jac {
            j.t.finish(w, &comb3(&dth), &mut j.dstate, &mut j.dtau);
        }
        *state.extra = x0.combine(&dx, w);
        for (k, a) in [(0usize, w), (1, 2.0 * w), (2, 2.0 * w), (3, w)] {
            state.q.axpy(a, &self.kq[k], 1.0);
            state.qd.axpy(a, &self.kqd[k], 1.0);
        }
        self.time = t + dt;
        check_state(n, state.p, state.r, state.q, state.qd, self.time)?;
        state.extra.check("state.base_twist", self.time)
    }
}

/// Fixed-step RK4 (RKMK on SO(3)) for the full free-floating dynamics: every
/// stage solves paper eq. 1 with `F_b = 0`, `F_e = 0` by the floating-base
/// ABA ([`aba`](crate::aba)); the joint torque is held constant over a step.
#[derive(Debug, Clone)]
pub struct Simulator {
    rk: Rkmk4,
}

impl Simulator {
    /// A simulator for `model` (allocates its workspace once).
    pub fn new(model: &Model) -> Simulator {
        Simulator {
            rk: Rkmk4::new(model),
        }
    }

    /// Simulated time so far (the sum of the steps taken; used in error messages).
    pub fn time(&self) -> f64 {
        self.rk.time
    }

    /// Sets the simulated time (e.g. when restarting from a saved state).
    pub fn set_time(&mut self, t: f64) {
        self.rk.time = t;
    }

    /// Advances `state` by `dt` under joint torques `tau` (constant over the
    /// step): classical RK4 tableau, the orientation by RKMK with `dexp⁻¹`.
    pub fn step(
        &mut self,
        model: &Model,
        state: &mut FloatingState,
        tau: &[f64],
        dt: f64,
    ) -> Result<(), DynamicsError> {
        let s = StepState {
            p: &mut state.base_position,
            r: &mut state.base_orientation,
            extra: &mut state.base_twist,
            q: &mut state.q,
            qd: &mut state.qd,
        };
        self.rk.step::<FullDynamics>(model, s, tau, dt, None)
    }

    /// Momentum `[p; L]` of a state about the Σ_I origin (Σ_I axes).
    pub fn momentum(
        &mut self,
        model: &Model,
        state: &FloatingState,
    ) -> Result<Force, DynamicsError> {
        momentum(
            model,
            &mut self.rk.data,
            &state.base_pose(),
            state.q.as_slice(),
            &state.base_twist,
            state.qd.as_slice(),
        )
    }

    /// The simulator's workspace (e.g. to evaluate other quantities at a state).
    pub fn data_mut(&mut self) -> &mut Data {
        &mut self.rk.data
    }

    /// The number of steps of `dt` in `duration` (s): `dt` positive and finite, `duration` ≥ 0
    /// and a whole number of steps (relative tolerance 1e-9), at most 1e9 of them.
    pub fn step_count(dt: f64, duration: f64) -> Result<usize, DynamicsError> {
        if !(dt.is_finite() && dt > 0.0) {
            return Err(DynamicsError::BadTimeStep { dt });
        }
        let steps = (duration / dt).round();
        if !(duration.is_finite() && duration >= 0.0)
            || (steps * dt - duration).abs() > 1e-9 * duration.max(dt)
            || steps > 1e9
        {
            return Err(DynamicsError::BadDuration { duration, dt });
        }
        // `steps` is a non-negative integer ≤ 1e9, so the cast is exact.
        Ok(steps as usize)
    }

    /// The open-loop run `ffsm simulate` makes: `steps` steps of `dt` from `state` (its time
    /// [`Simulator::time`] reset to 0), the torque `torque_at(t)` held over the step that starts
    /// at `t`. `visit(t, state, momentum)` sees the initial state and the state after every step
    /// with its momentum `[p; L]` about the Σ_I origin, each checked finite
    /// ([`DynamicsError::NonFinite`] `"state"` / `"momentum"` otherwise); its error, or a
    /// dynamics error mapped by `error(t, e)` with the time it occurred at, ends the run.
    #[allow(clippy::too_many_arguments)]
    pub fn run_open_loop<'a, E>(
        &mut self,
        model: &Model,
        state: &mut FloatingState,
        dt: f64,
        steps: usize,
        torque_at: impl Fn(f64) -> &'a [f64],
        mut visit: impl FnMut(f64, &FloatingState, &Force) -> Result<(), E>,
        error: impl Fn(f64, DynamicsError) -> E,
    ) -> Result<(), E> {
        self.set_time(0.0);
        for k in 0..=steps {
            let t = k as f64 * dt;
            let h = self.momentum(model, state).map_err(|e| error(t, e))?;
            let non_finite = |what, index: Option<usize>| {
                index.map(|index| DynamicsError::NonFinite {
                    what,
                    index,
                    time: Some(t),
                })
            };
            let o = state.base_orientation.quaternion();
            let bad_state = state
                .base_position
                .iter()
                .copied()
                .chain([o.w, o.i, o.j, o.k])
                .chain(state.q.iter().copied())
                .chain(state.base_twist.to_vector().iter().copied())
                .chain(state.qd.iter().copied())
                .position(|x| !x.is_finite());
            let bad_momentum = h.to_vector().iter().position(|x| !x.is_finite());
            if let Some(e) =
                non_finite("state", bad_state).or_else(|| non_finite("momentum", bad_momentum))
            {
                return Err(error(t, e));
            }
            visit(t, state, &h)?;
            if k < steps {
                self.step(model, state, torque_at(t), dt)
                    .map_err(|e| error(t, e))?;
            }
        }
        Ok(())
    }
}

/// The state of the reduced (zero-momentum) model: the base pose follows from
/// `ẋ_b = J_bm q̇` and is carried along; the dynamics live in `(q, q̇)`.
#[derive(Debug, Clone, PartialEq)]
pub struct ReducedState {
    /// Position of the base origin in Σ_I (m).
    pub base_position: Vector3<f64>,
    /// Base orientation as a unit quaternion.
    pub base_orientation: UnitQuaternion<f64>,
    /// Joint positions.
    pub q: DVector<f64>,
    /// Joint rates.
    pub qd: DVector<f64>,
}

impl ReducedState {
    /// The base pose `ᴵM_b`.
    pub fn base_pose(&self) -> Transform {
        Transform::new(quat::to_matrix(&self.base_orientation), self.base_position)
    }
}

/// Fixed-step RK4 (RKMK on SO(3)) for the reduced joint-space model of paper
/// eq. 5-6: `q̈ = H*⁻¹ (τ − c*)`, base pose integrated from `ẋ_b = J_bm q̇` (eq. 4).
#[derive(Debug, Clone)]
pub struct ReducedSimulator {
    rk: Rkmk4,
}

impl ReducedSimulator {
    /// A reduced-model simulator for `model` (allocates its workspace once).
    pub fn new(model: &Model) -> ReducedSimulator {
        ReducedSimulator {
            rk: Rkmk4::new(model),
        }
    }

    /// Simulated time so far.
    pub fn time(&self) -> f64 {
        self.rk.time
    }

    /// Advances `state` by `dt` under joint torques `tau` held constant over the step.
    pub fn step(
        &mut self,
        model: &Model,
        state: &mut ReducedState,
        tau: &[f64],
        dt: f64,
    ) -> Result<(), DynamicsError> {
        let s = StepState {
            p: &mut state.base_position,
            r: &mut state.base_orientation,
            extra: &mut (),
            q: &mut state.q,
            qd: &mut state.qd,
        };
        self.rk.step::<ReducedDynamics>(model, s, tau, dt, None)
    }

    /// [`ReducedSimulator::step`] (the same arithmetic, the same new state) with the step's
    /// Jacobians in `jac`: `∂x₁/∂x₀` and `∂x₁/∂τ` for the state `x = (p, R, q, q̇)` in the
    /// tangent `[δp; δθ; δq; δq̇]` (left perturbation of the base pose in Σ_I), the forward-mode
    /// derivative of the RKMK4 stages (`crate::sensitivity`). Errors as [`ReducedSimulator::step`],
    /// and [`DynamicsError::DataModelMismatch`] when `jac` was made for another model.
    pub fn step_with_jacobian(
        &mut self,
        model: &Model,
        state: &mut ReducedState,
        tau: &[f64],
        dt: f64,
        jac: &mut StepJacobian,
    ) -> Result<(), DynamicsError> {
        if jac.dtau.ncols() != model.nq() {
            return Err(DynamicsError::DataModelMismatch {
                data_bodies: jac.dtau.ncols() + 1,
                model_bodies: model.nq() + 1,
            });
        }
        let s = StepState {
            p: &mut state.base_position,
            r: &mut state.base_orientation,
            extra: &mut (),
            q: &mut state.q,
            qd: &mut state.qd,
        };
        self.rk
            .step::<ReducedDynamics>(model, s, tau, dt, Some(jac))
    }

    /// The simulator's workspace.
    pub fn data_mut(&mut self) -> &mut Data {
        &mut self.rk.data
    }
}
