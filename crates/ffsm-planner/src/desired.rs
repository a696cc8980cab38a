//! The desired motion on the simulation grid: joint trajectory, the base motion it induces at zero momentum (paper eq. 4 integrated, RKMK4), the desired end-effector path X_e_des (eq. 25-27) and the desired torques by reduced inverse dynamics τ = H* q̈ + c* (eq. 5).

use crate::PlannerError;
use crate::trajectory::JointTrajectory;
use ffsm_dynamics::{Data, Model, free_floating_terms, zero_momentum_base_twist};
use ffsm_spatial::{Motion, Transform, Vec3, quat, so3};
use nalgebra::DVector;

/// The desired motion sampled at t_k = k·dt, k = 0..=K.
#[derive(Debug, Clone)]
pub struct DesiredMotion {
    /// Grid step (s).
    pub dt: f64,
    /// Sample times.
    pub t: Vec<f64>,
    /// Index of t_f (the end of the motion horizon; samples after it are the settling tail).
    pub k_final: usize,
    /// Desired joint angles.
    pub q: Vec<DVector<f64>>,
    /// Desired joint rates.
    pub qd: Vec<DVector<f64>>,
    /// Desired joint accelerations.
    pub qdd: Vec<DVector<f64>>,
    /// Base pose following from zero momentum along the desired joint motion.
    pub base_pose: Vec<Transform>,
    /// Base twist `[v; ω]` (Σ_I) = J_bm q̇ (paper eq. 4).
    pub base_twist: Vec<Motion>,
    /// Desired end-effector pose (forward kinematics at the desired base pose and joints).
    pub ee_pose: Vec<Transform>,
    /// Desired end-effector twist `[v; ω]` (Σ_I) = J_float q̇.
    pub ee_twist: Vec<Motion>,
    /// Torques along the desired path by reduced inverse dynamics, τ = H*(q) q̈ + c*(q, q̇).
    pub tau: Vec<DVector<f64>>,
}

impl DesiredMotion {
    /// Samples `traj` on the grid t_k = k dt, k = 0..=K with K = round((horizon + settle)/dt),
    /// integrates the base from `base_pose0` with ẋ_b = J_bm(q) q̇ (RKMK4, stages at t, t + dt/2,
    /// t + dt from the trajectory itself), and evaluates the end-effector path and the desired
    /// torques at every sample.
    pub fn build(
        model: &Model,
        traj: &dyn JointTrajectory,
        base_pose0: &Transform,
        ee_frame: usize,
        dt: f64,
        horizon: f64,
        settle: f64,
    ) -> Result<DesiredMotion, PlannerError> {
        let n = model.nq();
        if traj.dof() != n {
            return Err(PlannerError::InvalidArgument {
                name: "traj",
                reason: format!("has {} joints, the model {n}", traj.dof()),
            });
        }
        if !(dt > 0.0 && dt.is_finite()) {
            return Err(PlannerError::InvalidArgument {
                name: "dt",
                reason: format!("must be finite and > 0, got {dt}"),
            });
        }
        let steps = (horizon + settle) / dt;
        if !(horizon >= 0.0 && settle >= 0.0 && steps <= crate::file::MAX_GRID_STEPS) {
            return Err(PlannerError::InvalidArgument {
                name: "horizon, settle, dt",
                reason: format!(
                    "need horizon, settle ≥ 0 and (horizon + settle)/dt ≤ {:e}, got ({horizon} + {settle})/{dt}",
                    crate::file::MAX_GRID_STEPS
                ),
            });
        }
        let k_final = (horizon / dt).round() as usize;
        let k_total = ((horizon + settle) / dt).round() as usize;
        let mut data = Data::new(model);
        let mut out = DesiredMotion {
            dt,
            t: Vec::with_capacity(k_total + 1),
            k_final,
            q: Vec::with_capacity(k_total + 1),
            qd: Vec::with_capacity(k_total + 1),
            qdd: Vec::with_capacity(k_total + 1),
            base_pose: Vec::with_capacity(k_total + 1),
            base_twist: Vec::with_capacity(k_total + 1),
            ee_pose: Vec::with_capacity(k_total + 1),
            ee_twist: Vec::with_capacity(k_total + 1),
            tau: Vec::with_capacity(k_total + 1),
        };
        let (mut q, mut qd, mut qdd) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
        let mut pose = *base_pose0;
        for k in 0..=k_total {
            let t = k as f64 * dt;
            traj.sample(t, &mut q, &mut qd, &mut qdd);
            crate::error::check_finite("desired q", &q, t)?;
            crate::error::check_finite("desired q̇", &qd, t)?;
            crate::error::check_finite("desired q̈", &qdd, t)?;
            free_floating_terms(model, &mut data, &pose, &q, &qd, ee_frame).map_err(
                PlannerError::dynamics("evaluating the desired path", Some(t)),
            )?;
            let ff = &data.ff;
            let tau = &ff.h_star * DVector::from_column_slice(&qdd) + &ff.c_star;
            out.t.push(t);
            out.q.push(DVector::from_column_slice(&q));
            out.qd.push(DVector::from_column_slice(&qd));
            out.qdd.push(DVector::from_column_slice(&qdd));
            out.base_pose.push(pose);
            out.base_twist.push(ff.base_twist);
            out.ee_pose.push(ff.ee_pose);
            out.ee_twist.push(ff.ee_twist);
            out.tau.push(tau);
            if k < k_total {
                pose = integrate_base(model, &mut data, &pose, t, dt, traj)?;
            }
        }
        Ok(out)
    }

    /// Number of samples K + 1.
    pub fn len(&self) -> usize {
        self.t.len()
    }

    /// True when there are no samples.
    pub fn is_empty(&self) -> bool {
        self.t.is_empty()
    }

    /// The desired state X_des = [q; q̇] at sample k (paper eq. 8).
    pub fn state(&self, k: usize) -> DVector<f64> {
        let n = self.q[k].len();
        let mut x = DVector::zeros(2 * n);
        x.rows_mut(0, n).copy_from(&self.q[k]);
        x.rows_mut(n, n).copy_from(&self.qd[k]);
        x
    }
}

/// One RKMK4 step of the base pose under ẋ_b = J_bm(q(t)) q̇(t) (zero momentum, paper eq. 4),
/// the joint motion taken from `traj` at t, t + h/2, t + h. The attitude is advanced as
/// R = exp([Θ]×) R₀ with Θ̇ = J_l(Θ)⁻¹ ω (Munthe-Kaas), the position with classical RK4.
pub fn integrate_base(
    model: &Model,
    data: &mut Data,
    pose0: &Transform,
    t: f64,
    h: f64,
    traj: &dyn JointTrajectory,
) -> Result<Transform, PlannerError> {
    let n = model.nq();
    let (mut q, mut qd, mut qdd) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
    let c = [0.0, 0.5, 0.5, 1.0];
    let mut dp = [Vec3::zeros(); 4];
    let mut dth = [Vec3::zeros(); 4];
    let r0 = quat::from_matrix(&pose0.rot);
    for s in 0..4 {
        let (theta, p) = if s == 0 {
            (Vec3::zeros(), pose0.trans)
        } else {
            (
                dth[s - 1] * (c[s] * h),
                pose0.trans + dp[s - 1] * (c[s] * h),
            )
        };
        let rq = quat::integrate_world(&r0, &theta, 1.0);
        let pose = Transform::new(quat::to_matrix(&rq), p);
        traj.sample(t + c[s] * h, &mut q, &mut qd, &mut qdd);
        let x = zero_momentum_base_twist(model, data, &pose, &q, &qd).map_err(
            PlannerError::dynamics("integrating the desired base motion", Some(t)),
        )?;
        dp[s] = x.lin;
        dth[s] = so3::left_jacobian_inv(&theta) * x.ang;
    }
    let w = h / 6.0;
    let comb = |k: &[Vec3; 4]| (k[0] + k[1] * 2.0 + k[2] * 2.0 + k[3]) * w;
    let rq = quat::integrate_world(&r0, &comb(&dth), 1.0);
    Ok(Transform::new(
        quat::to_matrix(&rq),
        pose0.trans + comb(&dp),
    ))
}
