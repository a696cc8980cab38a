//! Task-space paths (end-effector waypoints with a per-segment time profile) and their inverse kinematics through the generalized Jacobian J_float (paper eq. 4): closed-loop resolved rate, damped least squares, null-space redundancy resolution, the base following from zero momentum.

use crate::PlannerError;
use crate::file::{IkSpec, NullSpace, Profile};
use crate::trajectory::SampledTrajectory;
use ffsm_dynamics::{Data, Model, free_floating_terms};
use ffsm_spatial::{Mat3, Transform, Vec3, quat, so3};
use nalgebra::{DVector, Matrix6, Vector6};

/// A piecewise end-effector path: from the start pose at t = 0 through the waypoints; on each
/// segment p(t) = p_k + s(τ)(p_{k+1} − p_k), R(t) = R_k Exp(s(τ) φ_k), φ_k = Log(R_kᵀ R_{k+1}).
#[derive(Debug, Clone)]
pub struct TaskPath {
    times: Vec<f64>,
    positions: Vec<Vec3>,
    rotations: Vec<Mat3>,
    profile: Profile,
}

/// A point of a task path: pose and twist `[v; ω]` (Σ_I).
#[derive(Debug, Clone, Copy)]
pub struct TaskSample {
    /// Position (m).
    pub position: Vec3,
    /// Attitude.
    pub rotation: Mat3,
    /// Linear velocity (m/s).
    pub velocity: Vec3,
    /// Angular velocity (rad/s, Σ_I).
    pub angular_velocity: Vec3,
}

/// One end-effector waypoint of a task-space path, in SI (Σ_I).
#[derive(Debug, Clone, PartialEq)]
pub struct Waypoint {
    /// Arrival time (s), strictly increasing, > 0.
    pub t: f64,
    /// End-effector position (m).
    pub position: Vec3,
    /// End-effector attitude; `None`: the previous waypoint's (the start attitude for the first).
    pub rotation: Option<Mat3>,
}

impl TaskPath {
    /// The path from `start` through `waypoints`.
    pub fn new(start: &Transform, waypoints: &[Waypoint], profile: Profile) -> TaskPath {
        let mut times = vec![0.0];
        let mut positions = vec![start.trans];
        let mut rotations = vec![start.rot];
        for w in waypoints {
            times.push(w.t);
            positions.push(w.position);
            let r = w.rotation.unwrap_or(rotations[rotations.len() - 1]);
            rotations.push(r);
        }
        TaskPath {
            times,
            positions,
            rotations,
            profile,
        }
    }

    /// End time (s).
    pub fn end(&self) -> f64 {
        self.times[self.times.len() - 1]
    }

    /// Pose and twist at time t (at rest at the last waypoint after the end).
    pub fn sample(&self, t: f64) -> TaskSample {
        let last = self.times.len() - 1;
        let k = if t >= self.end() {
            last - 1
        } else {
            self.times
                .partition_point(|&s| s <= t)
                .saturating_sub(1)
                .min(last - 1)
        };
        let (t0, t1) = (self.times[k], self.times[k + 1]);
        let dur = t1 - t0;
        let (s, sd, _) = self.profile.eval((t - t0) / dur);
        let dp = self.positions[k + 1] - self.positions[k];
        let phi = so3::log(&(self.rotations[k].transpose() * self.rotations[k + 1]));
        TaskSample {
            position: self.positions[k] + dp * s,
            rotation: self.rotations[k] * so3::exp(&(phi * s)),
            velocity: dp * (sd / dur),
            angular_velocity: self.rotations[k] * phi * (sd / dur),
        }
    }
}

/// Result of the inverse kinematics: the joint trajectory and how closely it follows the path.
#[derive(Debug, Clone)]
pub struct IkResult {
    /// The joint trajectory on the grid.
    pub trajectory: SampledTrajectory,
    /// Largest end-effector position deviation from the task path (m).
    pub max_position_error: f64,
    /// Largest orientation deviation (rad, rotation angle).
    pub max_orientation_error: f64,
    /// How close J_float came to losing rank along the path.
    pub conditioning: IkConditioning,
}

/// Rank loss of J_float along an IK solution. The damped least-squares inverse
/// Jᵀ(JJᵀ + λ²1)⁻¹ keeps the joint rates bounded when a singular value σ of the (angular-row
/// scaled) Jacobian goes to zero: the gain on that direction is σ/(σ² + λ²) ≤ 1/(2λ) instead of
/// 1/σ. Where σ_min < λ the damping dominates and the path is followed only approximately in
/// that direction; this is where the Jacobian was (close to) singular.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IkConditioning {
    /// Smallest value over the grid of the min(6, n)-th singular value σ_min of J (scaled as in
    /// [`solve_ik`]).
    pub min_singular_value: f64,
    /// Grid time (s) at which `min_singular_value` occurred.
    pub min_singular_time: f64,
    /// The damping λ.
    pub damping: f64,
    /// Number of grid samples with σ_min < λ (rank loss handled by damping).
    pub damped_samples: usize,
    /// First grid time with σ_min < λ, if any.
    pub first_damped_time: Option<f64>,
}

/// The min(rows, cols)-th singular value of `j` (the smallest one that is not structurally
/// zero), from the eigenvalues of the smaller Gram matrix.
/// The damped least-squares factor of a 6×n task Jacobian J: the Cholesky factor of
/// JJᵀ + λ²1, so that q̇ = Jᵀ(JJᵀ + λ²1)⁻¹ ẋ is the damped least-squares inverse of ẋ = J q̇
/// (Nakamura & Hanafusa 1986; Wampler 1986). `None` when the factorization fails (non-finite J).
/// Used by the IK and by the closed loop's end-effector outer loop.
pub(crate) fn dls_factor(
    j: &nalgebra::DMatrix<f64>,
    damping: f64,
) -> Option<nalgebra::Cholesky<f64, nalgebra::U6>> {
    let m = j * j.transpose();
    (Matrix6::from_fn(|r, c| m[(r, c)]) + Matrix6::identity() * damping.powi(2)).cholesky()
}

fn min_singular_value(j: &nalgebra::DMatrix<f64>) -> f64 {
    let g = if j.ncols() <= j.nrows() {
        j.transpose() * j
    } else {
        j * j.transpose()
    };
    if g.nrows() == 0 {
        return 0.0;
    }
    let ev = g.symmetric_eigenvalues();
    ev.iter()
        .fold(f64::INFINITY, |m, &x| m.min(x))
        .max(0.0)
        .sqrt()
}

/// Inverse kinematics of `path` through J_float, on the grid t_k = k h up to `t_end`:
///
/// q̇ = J⁺_λ (ẋ_d + k_e e) + (1 − J⁺_λ J) z,  J⁺_λ = Jᵀ(JJᵀ + λ²1)⁻¹,  z = −k_ns (q − q_ref),
///
/// with J = W J_float (angular rows scaled by `orientation_scale`, W the scaling), e the pose
/// error (position difference; rotation vector of R_d Rᵀ), the base advanced with
/// ẋ_b = J_bm q̇ (zero momentum) and q by Heun's method (second order). q̈ by central differences
/// of q̇. Fails with a typed error when a joint leaves its range or a value turns non-finite.
/// Rank loss of J_float is not an error: the damping handles it and
/// [`IkResult::conditioning`] reports where and how close it came.
#[allow(clippy::too_many_arguments)]
pub fn solve_ik(
    model: &Model,
    path: &TaskPath,
    q0: &[f64],
    base_pose0: &Transform,
    ee_frame: usize,
    spec: &IkSpec,
    h: f64,
    t_end: f64,
) -> Result<IkResult, PlannerError> {
    let n = model.nq();
    let steps = t_end / h;
    if !(h > 0.0 && t_end >= 0.0 && steps <= crate::file::MAX_GRID_STEPS) {
        return Err(PlannerError::InvalidArgument {
            name: "h, t_end",
            reason: format!(
                "need h > 0, t_end ≥ 0 and t_end/h ≤ {:e}, got {t_end}/{h}",
                crate::file::MAX_GRID_STEPS
            ),
        });
    }
    let steps = steps.round() as usize;
    let mut data = Data::new(model);
    let q_ref: Vec<f64> = match spec.null_space {
        NullSpace::JointRangeCentre => model
            .joints()
            .zip(q0)
            .map(|(j, &q)| j.limits.as_ref().map_or(q, |l| 0.5 * (l.lower + l.upper)))
            .collect(),
        _ => q0.to_vec(),
    };
    let ns_gain = if spec.null_space == NullSpace::None {
        0.0
    } else {
        spec.null_space_gain
    };
    let rate = |data: &mut Data,
                pose: &Transform,
                q: &[f64],
                t: f64|
     -> Result<(DVector<f64>, ffsm_spatial::Motion, f64, f64, f64), PlannerError> {
        let zero = vec![0.0; n];
        free_floating_terms(model, data, pose, q, &zero, ee_frame)
            .map_err(PlannerError::dynamics("inverse kinematics", Some(t)))?;
        let d = path.sample(t);
        let ee = data.ff.ee_pose;
        let ep = d.position - ee.trans;
        let eo = so3::log(&(d.rotation * ee.rot.transpose()));
        let l = spec.orientation_scale;
        let mut xd = Vector6::zeros();
        for i in 0..3 {
            xd[i] = d.velocity[i] + spec.error_gain * ep[i];
            xd[3 + i] = l * (d.angular_velocity[i] + spec.error_gain * eo[i]);
        }
        let mut j = data.ff.j_float.clone();
        for c in 0..n {
            for r in 3..6 {
                j[(r, c)] *= l;
            }
        }
        let sigma_min = min_singular_value(&j);
        let chol = dls_factor(&j, spec.damping).ok_or_else(|| PlannerError::Ik {
            time: t,
            reason: "JJᵀ + λ²1 is not positive definite".into(),
        })?;
        let y = chol.solve(&xd);
        let mut qd = j.transpose() * DVector::from_column_slice(y.as_slice());
        if ns_gain > 0.0 {
            let z =
                DVector::from_iterator(n, q.iter().zip(&q_ref).map(|(a, b)| -ns_gain * (a - b)));
            // (1 − J⁺J) z = z − Jᵀ(JJᵀ + λ²)⁻¹ J z
            let jz = &j * &z;
            let w = chol.solve(&Vector6::from_column_slice(jz.as_slice()));
            qd += z - j.transpose() * DVector::from_column_slice(w.as_slice());
        }
        crate::error::check_finite("IK joint rates", qd.as_slice(), t)?;
        let zero_mom =
            ffsm_dynamics::zero_momentum_base_twist(model, data, pose, q, qd.as_slice()).map_err(
                PlannerError::dynamics("inverse kinematics (base twist)", Some(t)),
            )?;
        Ok((
            qd,
            zero_mom,
            ep.norm(),
            so3::log(&(d.rotation.transpose() * ee.rot)).norm(),
            sigma_min,
        ))
    };
    let mut q = DVector::from_column_slice(q0);
    let mut pose = *base_pose0;
    let mut qs = Vec::with_capacity(steps + 1);
    let mut qds = Vec::with_capacity(steps + 1);
    let (mut max_p, mut max_o) = (0.0f64, 0.0f64);
    let mut cond = IkConditioning {
        min_singular_value: f64::INFINITY,
        min_singular_time: 0.0,
        damping: spec.damping,
        damped_samples: 0,
        first_damped_time: None,
    };
    for k in 0..=steps {
        let t = k as f64 * h;
        let (qd, xb, ep, eo, sigma) = rate(&mut data, &pose, q.as_slice(), t)?;
        max_p = max_p.max(ep);
        max_o = max_o.max(eo);
        if sigma < cond.min_singular_value {
            cond.min_singular_value = sigma;
            cond.min_singular_time = t;
        }
        if sigma < spec.damping {
            cond.damped_samples += 1;
            cond.first_damped_time.get_or_insert(t);
        }
        for (i, j) in model.joints().enumerate() {
            if let Some(l) = &j.limits
                && (q[i] < l.lower || q[i] > l.upper)
            {
                return Err(PlannerError::Ik {
                    time: t,
                    reason: format!(
                        "joint {} at {:.2}° left its range [{:.1}°, {:.1}°]",
                        i + 1,
                        q[i].to_degrees(),
                        l.lower.to_degrees(),
                        l.upper.to_degrees()
                    ),
                });
            }
        }
        qs.push(q.as_slice().to_vec());
        qds.push(qd.as_slice().to_vec());
        if k == steps {
            break;
        }
        // Heun: predictor with the rate at t, corrector with the rate at the predicted point.
        let q_pred = &q + &qd * h;
        let pose_pred = step_pose(&pose, &xb, h);
        let (qd2, xb2, _, _, _) = rate(&mut data, &pose_pred, q_pred.as_slice(), t + h)?;
        q += (&qd + &qd2) * (0.5 * h);
        let avg = ffsm_spatial::Motion {
            lin: (xb.lin + xb2.lin) * 0.5,
            ang: (xb.ang + xb2.ang) * 0.5,
        };
        pose = step_pose(&pose, &avg, h);
    }
    let len = qds.len();
    let qdds: Vec<Vec<f64>> = (0..len)
        .map(|k| {
            let (a, b, span) = if len < 2 {
                (0, 0, 1.0)
            } else if k == 0 {
                (0, 1, h)
            } else if k == len - 1 {
                (k - 1, k, h)
            } else {
                (k - 1, k + 1, 2.0 * h)
            };
            (0..n).map(|i| (qds[b][i] - qds[a][i]) / span).collect()
        })
        .collect();
    Ok(IkResult {
        trajectory: SampledTrajectory {
            t0: 0.0,
            h,
            q: qs,
            qd: qds,
            qdd: qdds,
        },
        max_position_error: max_p,
        max_orientation_error: max_o,
        conditioning: cond,
    })
}

fn step_pose(pose: &Transform, twist: &ffsm_spatial::Motion, h: f64) -> Transform {
    let r = quat::integrate_world(&quat::from_matrix(&pose.rot), &twist.ang, h);
    Transform::new(quat::to_matrix(&r), pose.trans + twist.lin * h)
}
