//! One closed-loop run: the truth is the full free-floating simulator (ffsm-dynamics `Simulator`, RK4 with the torque held over each step) of the problem's model or of a truth model with model error, friction and noise (`TruthModel`), the controller sees the actual (or measured) state; records the actual trajectory, the applied torques, the actual end-effector pose (forward kinematics at the actual base pose and joints, paper eq. 25-27), the errors against the desired path (eq. 28) and the run's metrics (eq. 9, 31).

use crate::PlannerError;
use crate::controller::Controller;
use crate::desired::DesiredMotion;
use crate::error::check_finite;
use crate::ik::dls_factor;
use crate::metrics::{
    RunMetrics, base_rate_in_base, cost_integrand, ee_error, energy_index, peak_abs, trapezoid,
};
use crate::problem::TruthModel;
use crate::weights::PlanWeights;
use ffsm_dynamics::{
    Data, FloatingState, Model, Simulator, forward_kinematics, forward_velocity, frame_twist,
    free_floating_terms,
};
use ffsm_spatial::{Force, Motion, Transform, Vec3, so3};
use nalgebra::DVector;
use nalgebra::Vector6;
use rand::{RngExt, SeedableRng, rngs::StdRng};
use std::time::Instant;

/// Everything recorded in one closed-loop run, one entry per grid sample t_k (k = 0..=K).
#[derive(Debug, Clone)]
pub struct RunRecord {
    /// Sample times (s).
    pub t: Vec<f64>,
    /// Actual states of the truth simulator.
    pub states: Vec<FloatingState>,
    /// Torque computed at each sample; `tau[k]` is applied on [t_k, t_{k+1}) (the last one is
    /// computed at the final state and not applied).
    pub tau: Vec<DVector<f64>>,
    /// Actual end-effector pose.
    pub ee_pose: Vec<Transform>,
    /// Actual end-effector twist `[v; ω]` (Σ_I).
    pub ee_twist: Vec<Motion>,
    /// Momentum `[p; L]` about the Σ_I origin (conserved at zero by the truth simulator).
    pub momentum: Vec<Force>,
    /// Position error p_des − p (m, Σ_I).
    pub ee_position_error: Vec<Vec3>,
    /// Orientation error: rotation vector of R_desᵀR (rad, desired end-effector axes).
    pub ee_orientation_error: Vec<Vec3>,
    /// Base angular velocity in base axes (rad/s).
    pub base_rate: Vec<Vec3>,
    /// Base twist in base axes, `[v; ω]` (for the S term of eq. 9).
    pub base_twist_base: Vec<[f64; 6]>,
    /// Total controller wall time (s).
    pub controller_seconds: f64,
}

/// The divergence guard's bounds (defined beside the controller's plan check, which uses them
/// too).
pub use crate::controller::{DIVERGENCE_RATE_FACTOR, DIVERGENCE_RATE_FLOOR};

/// Runs the closed loop from `initial` along `desired` with `controller` and `weights`;
/// `progress(k, K)` is called every few hundred steps. Stops with [`PlannerError::NonFinite`]
/// naming the quantity and the time if a torque or state turns NaN/Inf, and with
/// [`PlannerError::Diverged`] when the divergence guard ([`DIVERGENCE_RATE_FACTOR`]) trips.
pub fn run_closed_loop(
    model: &Model,
    ee_frame: usize,
    desired: &DesiredMotion,
    controller: &mut dyn Controller,
    weights: &PlanWeights,
    initial: &FloatingState,
    progress: &mut dyn FnMut(usize, usize),
) -> Result<RunRecord, PlannerError> {
    run_closed_loop_with_truth(
        model,
        &LoopOptions::default(),
        ee_frame,
        desired,
        controller,
        weights,
        initial,
        progress,
    )
}

/// Options of [`run_closed_loop_with_truth`] beyond the controller and the path.
#[derive(Debug, Clone, Copy, Default)]
pub struct LoopOptions<'a> {
    /// The truth simulator's model error, friction and noise (`None`: the truth is `model`).
    pub truth: Option<&'a TruthModel>,
    /// Gain K (1/s) of the end-effector outer loop, or `None` (joint-space tracking only). At
    /// each step the planned end-effector pose f(b_plan, q_plan) (forward kinematics of the
    /// controller's model at the path's base pose and joints) is compared with the one the
    /// shifted reference gives at the actual base pose, f(b, q_plan + δ):
    /// e = [p_plan − p; log(R_plan Rᵀ)] in Σ_I, and the reference the controller tracks is shifted
    /// by δ, δ̇ = J_float⁺ K e (damped least squares, λ = [`EE_FEEDBACK_DAMPING`], J_float of the
    /// controller's model at the actual base pose and q_plan + δ), δ integrated by explicit Euler
    /// over the step. Model error moves the base differently from the plan (the system's centre
    /// of mass stays put whatever the payload mass), which no joint-space tracking can see; this
    /// loop moves the arm to put the end effector back. It reads the truth's base pose (an ideal
    /// base pose measurement, as a star tracker and the navigation give); the controller's own
    /// joint tracking error is not in e. |δ̇| is capped ([`EE_FEEDBACK_RATE_CAP`]).
    pub ee_feedback_gain: Option<f64>,
}

/// Damping λ of the end-effector outer loop's least-squares inverse of J_float.
pub const EE_FEEDBACK_DAMPING: f64 = 0.01;

/// The end-effector outer loop's rate |δ̇_i| is capped at this fraction of the run's largest
/// desired joint rate (the divergence guard's scale): near a singularity of J_float (sat6's move
/// passes σ_min ≈ 1e-4) the damped step grows without bound, and uncapped it drove sat6 at
/// K = 3 1/s into the divergence guard.
pub const EE_FEEDBACK_RATE_CAP: f64 = 0.5;

/// [`run_closed_loop`] with a truth that differs from the controller's `model` when
/// `opts.truth` is given, and the end-effector outer loop when `opts.ee_feedback_gain` is: the
/// truth simulator integrates `truth.model()` (and every recorded actual quantity —
/// end-effector pose, momentum, base rate — is the truth's), the torque applied over step k is
/// τ_k + w_k − b ⊙ q̇_k (the commanded torque, seeded Gaussian torque noise w_k, viscous friction
/// at the step's start, all held over the step like the torque), and the controller reads the
/// joints with seeded Gaussian measurement noise added (the base pose and twist it reads are the
/// truth's). `RunRecord::tau` keeps the commanded torque. The same seed gives the same run.
#[allow(clippy::too_many_arguments)]
pub fn run_closed_loop_with_truth(
    model: &Model,
    opts: &LoopOptions<'_>,
    ee_frame: usize,
    desired: &DesiredMotion,
    controller: &mut dyn Controller,
    weights: &PlanWeights,
    initial: &FloatingState,
    progress: &mut dyn FnMut(usize, usize),
) -> Result<RunRecord, PlannerError> {
    let n = model.nq();
    let kk = desired.len().saturating_sub(1);
    controller.prepare(model, desired, weights)?;
    let truth = opts.truth;
    let truth_model = truth.map_or(model, TruthModel::model);
    // the end-effector outer loop's state: the reference offset δ, δ̇ and a workspace on the
    // controller's model
    let mut ee_loop = opts.ee_feedback_gain.map(|k| {
        (
            k,
            Data::new(model),
            vec![0.0; n],
            vec![0.0; n],
            vec![0.0; n],
        )
    });
    let mut sim = Simulator::new(truth_model);
    let mut data = Data::new(truth_model);
    let mut state = initial.clone();
    let mut measured = initial.clone();
    let mut applied = DVector::zeros(n);
    let mut rng = StdRng::seed_from_u64(truth.map_or(0, TruthModel::seed));
    let noisy = truth.is_some_and(TruthModel::has_noise);
    let mut tau = DVector::zeros(n);
    let cap = kk + 1;
    let mut rec = RunRecord {
        t: Vec::with_capacity(cap),
        states: Vec::with_capacity(cap),
        tau: Vec::with_capacity(cap),
        ee_pose: Vec::with_capacity(cap),
        ee_twist: Vec::with_capacity(cap),
        momentum: Vec::with_capacity(cap),
        ee_position_error: Vec::with_capacity(cap),
        ee_orientation_error: Vec::with_capacity(cap),
        base_rate: Vec::with_capacity(cap),
        base_twist_base: Vec::with_capacity(cap),
        controller_seconds: 0.0,
    };
    // the divergence guard's bound on the joint-rate error (rad/s or m/s)
    let rate_scale = desired.qd[..=kk]
        .iter()
        .flat_map(|v| v.iter().map(|x| x.abs()))
        .fold(DIVERGENCE_RATE_FLOOR, f64::max);
    let rate_bound = DIVERGENCE_RATE_FACTOR * rate_scale;
    for k in 0..=kk {
        let t = desired.t[k];
        check_finite("actual state q", state.q.as_slice(), t)?;
        check_finite("actual state q̇", state.qd.as_slice(), t)?;
        let worst = (0..n)
            .map(|i| (i, (state.qd[i] - desired.qd[k][i]).abs()))
            .fold((0, 0.0f64), |a, b| if b.1 > a.1 { b } else { a });
        if worst.1 > rate_bound {
            let mut x = state.q.as_slice().to_vec();
            x.extend_from_slice(state.qd.as_slice());
            return Err(PlannerError::Diverged {
                step: k,
                time: t,
                what: format!(
                    "joint {} rate error |q̇ − q̇_des| = {:.3e} above {DIVERGENCE_RATE_FACTOR} × the largest desired joint rate ({:.3e})",
                    worst.0 + 1,
                    worst.1,
                    rate_scale
                ),
                state: x,
            });
        }
        let pose = state.base_pose();
        forward_velocity(
            truth_model,
            &mut data,
            &pose,
            state.q.as_slice(),
            &state.base_twist,
            state.qd.as_slice(),
        )
        .map_err(PlannerError::dynamics("actual end-effector pose", Some(t)))?;
        let ee = *data
            .frame_pose(ee_frame)
            .ok_or(PlannerError::InvalidArgument {
                name: "ee_frame",
                reason: format!("frame {ee_frame} out of range"),
            })?;
        let ee_tw = frame_twist(truth_model, &data, ee_frame)
            .map_err(PlannerError::dynamics("actual end-effector twist", Some(t)))?;
        let mom = sim
            .momentum(truth_model, &state)
            .map_err(PlannerError::dynamics("momentum", Some(t)))?;
        let t0 = Instant::now();
        let seen = match truth.filter(|_| noisy) {
            Some(tr) => {
                measured.clone_from(&state);
                for i in 0..n {
                    measured.q[i] += tr.position_noise()[i] * gaussian(&mut rng);
                    measured.qd[i] += tr.rate_noise()[i] * gaussian(&mut rng);
                }
                &measured
            }
            None => &state,
        };
        if let Some((gain, cdata, delta, delta_rate, reference)) = ee_loop.as_mut() {
            ee_correction(
                model,
                cdata,
                ee_frame,
                desired,
                k,
                &pose,
                delta,
                reference,
                *gain,
                EE_FEEDBACK_RATE_CAP * rate_scale,
                delta_rate,
            )?;
            controller.set_reference_offset(delta, delta_rate);
            for (d, r) in delta.iter_mut().zip(delta_rate.iter()) {
                *d += desired.dt * r;
            }
        }
        controller.control(model, desired, k, seen, &mut tau)?;
        rec.controller_seconds += t0.elapsed().as_secs_f64();
        check_finite("control torque", tau.as_slice(), t)?;
        let (ep, eo) = ee_error(&desired.ee_pose[k], &ee);
        let wb = base_rate_in_base(&pose.rot, &state.base_twist.ang);
        let vb = pose.rot.transpose() * state.base_twist.lin;
        rec.t.push(t);
        rec.states.push(state.clone());
        rec.tau.push(tau.clone());
        rec.ee_pose.push(ee);
        rec.ee_twist.push(ee_tw);
        rec.momentum.push(mom);
        rec.ee_position_error.push(ep);
        rec.ee_orientation_error.push(eo);
        rec.base_rate.push(wb);
        rec.base_twist_base
            .push([vb.x, vb.y, vb.z, wb.x, wb.y, wb.z]);
        if k < kk {
            applied.copy_from(&tau);
            if let Some(tr) = truth {
                for i in 0..n {
                    applied[i] +=
                        tr.torque_noise()[i] * gaussian(&mut rng) - tr.friction()[i] * state.qd[i];
                }
            }
            sim.step(truth_model, &mut state, applied.as_slice(), desired.dt)
                .map_err(PlannerError::dynamics("the truth simulation step", Some(t)))?;
        }
        if k % 500 == 0 || k == kk {
            progress(k, kk);
        }
    }
    Ok(rec)
}

/// The end-effector outer loop's rate δ̇ = J_float⁺ K e at step `k` ([`LoopOptions`]): `pose` is
/// the actual base pose, `delta` the current offset. The error compares the planned end effector
/// f(b_plan, q_plan) with the one the reference gives at the actual base, f(b, q_plan + δ): what
/// the base's deviation from the plan moved, net of the correction so far, and not the
/// controller's own tracking error (which its joint loop answers for, and which for the
/// total-torque SDRE includes the deviation it plans on purpose).
#[allow(clippy::too_many_arguments)]
fn ee_correction(
    model: &Model,
    data: &mut Data,
    ee_frame: usize,
    desired: &DesiredMotion,
    k: usize,
    pose: &Transform,
    delta: &[f64],
    reference: &mut [f64],
    gain: f64,
    rate_cap: f64,
    rate: &mut [f64],
) -> Result<(), PlannerError> {
    let t = desired.t[k];
    let frame = |data: &Data| {
        data.frame_pose(ee_frame)
            .copied()
            .ok_or(PlannerError::InvalidArgument {
                name: "ee_frame",
                reason: format!("frame {ee_frame} out of range"),
            })
    };
    forward_kinematics(model, data, &desired.base_pose[k], desired.q[k].as_slice()).map_err(
        PlannerError::dynamics("the planned end-effector pose", Some(t)),
    )?;
    let plan = frame(data)?;
    for ((r, q), d) in reference.iter_mut().zip(desired.q[k].iter()).zip(delta) {
        *r = q + d;
    }
    // J_float and the end-effector pose do not depend on the joint rates: the path's own are
    // passed (no buffer to allocate per step)
    free_floating_terms(
        model,
        data,
        pose,
        reference,
        desired.qd[k].as_slice(),
        ee_frame,
    )
    .map_err(PlannerError::dynamics(
        "the end-effector outer loop",
        Some(t),
    ))?;
    let at = data.ff.ee_pose;
    let dp = plan.trans - at.trans;
    let dr = so3::log(&(plan.rot * at.rot.transpose()));
    let xd = Vector6::new(
        gain * dp.x,
        gain * dp.y,
        gain * dp.z,
        gain * dr.x,
        gain * dr.y,
        gain * dr.z,
    );
    let j = &data.ff.j_float;
    let chol = dls_factor(j, EE_FEEDBACK_DAMPING).ok_or(PlannerError::NonFinite {
        quantity: "J_float of the end-effector outer loop",
        index: 0,
        value: f64::NAN,
        time: t,
    })?;
    let y = chol.solve(&xd);
    for (i, r) in rate.iter_mut().enumerate() {
        *r = (0..6).map(|a| j[(a, i)] * y[a]).sum();
    }
    check_finite("end-effector outer loop rate", rate, t)?;
    // near a singularity of J_float the least-squares step grows: the correction's rate is
    // capped, scaled as a whole so its direction is kept
    let top = rate.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    if top > rate_cap {
        rate.iter_mut().for_each(|r| *r *= rate_cap / top);
    }
    Ok(())
}

/// A standard normal sample by the Box–Muller transform of two uniform draws (a 0 first draw is
/// mapped into (0, 1]).
fn gaussian(rng: &mut StdRng) -> f64 {
    let u1 = 1.0 - rng.random::<f64>();
    let u2 = rng.random::<f64>();
    (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
}

/// The metrics of a run (paper eq. 9 with the run's weights, eq. 31, eq. 28 errors).
pub fn metrics(desired: &DesiredMotion, rec: &RunRecord, weights: &PlanWeights) -> RunMetrics {
    metrics_against(desired, desired, rec, weights)
}

/// The metrics of a run that tracked `tracked` (a re-planned joint path) while the desired path
/// is `reference`: J of eq. 9 uses e = X_tracked − X (the controller's error), the desired peak
/// torque and E_desired (eq. 31) are those along `reference`; the end-effector errors are those
/// recorded in `rec` (against whatever path the run was given).
pub fn metrics_against(
    reference: &DesiredMotion,
    desired: &DesiredMotion,
    rec: &RunRecord,
    weights: &PlanWeights,
) -> RunMetrics {
    let kf = desired.k_final.min(rec.t.len().saturating_sub(1));
    let n = desired.q[0].len();
    let mut e = vec![0.0; 2 * n];
    let integrand: Vec<f64> = (0..=kf)
        .map(|k| {
            for i in 0..n {
                e[i] = desired.q[k][i] - rec.states[k].q[i];
                e[n + i] = desired.qd[k][i] - rec.states[k].qd[i];
            }
            cost_integrand(
                &e,
                &weights.q,
                rec.tau[k].as_slice(),
                weights.r_at(k),
                &rec.base_twist_base[k],
                &weights.s,
            )
        })
        .collect();
    let qd_act: Vec<DVector<f64>> = rec.states.iter().map(|s| s.qd.clone()).collect();
    let mut max_comp = [0.0f64; 6];
    let (mut max_p, mut max_o) = (0.0f64, 0.0f64);
    for (ep, eo) in rec.ee_position_error.iter().zip(&rec.ee_orientation_error) {
        max_p = max_p.max(ep.norm());
        max_o = max_o.max(eo.norm());
        for a in 0..3 {
            max_comp[a] = max_comp[a].max(ep[a].abs());
            max_comp[3 + a] = max_comp[3 + a].max(eo[a].abs().to_degrees());
        }
    }
    let last = rec.t.len() - 1;
    let (fp, fo) = (rec.ee_position_error[last], rec.ee_orientation_error[last]);
    let mut base = [0.0f64; 3];
    for w in &rec.base_rate {
        for a in 0..3 {
            base[a] = base[a].max(w[a].abs().to_degrees());
        }
    }
    let final_rate = rec.states[last]
        .qd
        .iter()
        .fold(0.0f64, |m, x| m.max(x.abs()))
        .to_degrees();
    RunMetrics {
        cost_j: trapezoid(&integrand, desired.dt),
        max_torque_desired: peak_abs(&reference.tau).0,
        max_torque_actual: peak_abs(&rec.tau[..last.max(1)]).0,
        energy_desired: energy_index(&reference.qd, &reference.tau, reference.dt, kf),
        energy_actual: energy_index(&qd_act, &rec.tau, desired.dt, kf),
        max_ee_position_error: max_p,
        max_ee_orientation_error_deg: max_o.to_degrees(),
        max_ee_error_components: max_comp,
        final_ee_error: [
            fp.x.abs(),
            fp.y.abs(),
            fp.z.abs(),
            fo.x.abs().to_degrees(),
            fo.y.abs().to_degrees(),
            fo.z.abs().to_degrees(),
        ],
        max_base_rate_deg_s: base,
        max_base_angular_rate_deg_s: base.iter().fold(0.0f64, |m, &x| m.max(x)),
        final_max_joint_rate_deg_s: final_rate,
        controller_time_per_step_s: rec.controller_seconds / rec.t.len() as f64,
    }
}
