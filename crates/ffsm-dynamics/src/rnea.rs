//! The recursive Newton–Euler algorithm with a floating base (Featherstone 2008, §5.3, Table 5.1; floating base §9.3): inverse dynamics and the bias terms `c_b`, `c_m` of paper eq. 1.

use crate::kinematics::{
    base_pass, check_finite6, check_state, check_vec, inertia_pass, to_base, velocity_pass,
};
use crate::{Data, DynamicsError, Model};
use ffsm_spatial::{Force, Motion, Transform};

/// RNEA core in base coordinates after `base_pass`, `inertia_pass`,
/// `velocity_pass`: with the base spatial acceleration `a0` (base coordinates)
/// and `q̈` (`None` = 0), fills `b_a`, `b_f` (`b_f[0]` = base wrench at the base
/// origin, base axes) and writes the joint forces into `tau`.
#[inline]
pub(crate) fn rnea_base(
    data: &mut Data,
    a0: &Motion,
    qd: &[f64],
    qdd: Option<&[f64]>,
    tau: &mut [f64],
) {
    let nb = data.nb;
    data.b_a[0] = *a0;
    let v0 = data.b_v[0];
    let h0 = data.b_i[0].mul(&v0);
    data.b_f[0] = data.b_i[0].mul(a0) + v0.cross_force(&h0);
    for i in 1..nb {
        let p = data.consts[i].parent;
        let s = data.b_s[i];
        let v = data.b_v[i];
        let mut a = data.b_a[p] + v.cross_motion(&(s * qd[i - 1]));
        if let Some(qdd) = qdd {
            a += s * qdd[i - 1];
        }
        data.b_a[i] = a;
        let bi = &data.b_i[i];
        let h = bi.mul(&v);
        data.b_f[i] = bi.mul(&a) + v.cross_force(&h);
    }
    for i in (1..nb).rev() {
        tau[i - 1] = data.b_s[i].dot(&data.b_f[i]);
        let p = data.consts[i].parent;
        let fi = data.b_f[i];
        data.b_f[p] += fi;
    }
}

/// Base spatial acceleration in base coordinates for the classical
/// acceleration `ẍ_b = [a_o; ω̇]` (Σ_I axes) of the base origin:
/// `a = [Rᵀ a_o − ωᵇ × v_oᵇ; Rᵀ ω̇]` (the spatial acceleration at a fixed point
/// coinciding with the base origin differs from `a_o` by `−ω × v_o`).
#[inline]
pub(crate) fn base_spatial_acc(pose: &Transform, v0_b: &Motion, acc: &Motion) -> Motion {
    let a = to_base(pose, acc);
    Motion {
        lin: a.lin - v0_b.ang.cross(&v0_b.lin),
        ang: a.ang,
    }
}

/// Rotates a base-coordinate wrench at the base origin to Σ_I axes (same origin).
#[inline]
pub(crate) fn wrench_to_world(pose: &Transform, f: &Force) -> Force {
    Force {
        lin: pose.rot * f.lin,
        ang: pose.rot * f.ang,
    }
}

/// Inverse dynamics of the free-floating system, recursive Newton–Euler
/// (Featherstone 2008, §5.3, Table 5.1, floating base §9.3): the base wrench
/// `F_b` (force and moment about the base origin, Σ_I axes; `data.base_wrench`)
/// and joint forces `τ` (`data.tau`) that produce the accelerations
/// `ẍ_b = d/dt [v_o; ω]` and `q̈` at `(base_pose, q, ẋ_b, q̇)`, i.e. the
/// right-hand side of paper eq. 1 with `F_e = 0`:
/// `[F_b; τ] = H [ẍ_b; q̈] + [c_b; c_m]`.
#[allow(clippy::too_many_arguments)]
pub fn rnea(
    model: &Model,
    data: &mut Data,
    base_pose: &Transform,
    q: &[f64],
    base_twist: &Motion,
    qd: &[f64],
    base_acc: &Motion,
    qdd: &[f64],
) -> Result<(), DynamicsError> {
    let n = check_state(model, data, base_pose, q, qd)?;
    check_vec("qdd", qdd, n)?;
    check_finite6("base_twist", &base_twist.lin, &base_twist.ang)?;
    check_finite6("base_acc", &base_acc.lin, &base_acc.ang)?;
    data.base_pose = *base_pose;
    base_pass(data, q);
    inertia_pass(data);
    let v0 = to_base(base_pose, base_twist);
    velocity_pass(data, &v0, qd);
    let a0 = base_spatial_acc(base_pose, &v0, base_acc);
    let mut tau = std::mem::take(&mut data.tau);
    rnea_base(data, &a0, qd, Some(qdd), tau.as_mut_slice());
    data.tau = tau;
    data.base_wrench = wrench_to_world(base_pose, &data.b_f[0]);
    Ok(())
}

/// The bias terms `c_b`, `c_m` of paper eq. 1 (`data.ff.c_b`, `data.ff.c_m`):
/// [`rnea`] with `ẍ_b = 0` and `q̈ = 0` (Featherstone 2008, §5.3 with zero
/// accelerations; Pinocchio's `nonLinearEffects` without gravity).
pub fn nonlinear_effects(
    model: &Model,
    data: &mut Data,
    base_pose: &Transform,
    q: &[f64],
    base_twist: &Motion,
    qd: &[f64],
) -> Result<(), DynamicsError> {
    check_state(model, data, base_pose, q, qd)?;
    check_finite6("base_twist", &base_twist.lin, &base_twist.ang)?;
    data.base_pose = *base_pose;
    base_pass(data, q);
    inertia_pass(data);
    let v0 = to_base(base_pose, base_twist);
    velocity_pass(data, &v0, qd);
    let a0 = base_spatial_acc(base_pose, &v0, &Motion::zero());
    let mut c_m = std::mem::take(&mut data.ff.c_m);
    rnea_base(data, &a0, qd, None, c_m.as_mut_slice());
    data.ff.c_m = c_m;
    data.ff.c_b = wrench_to_world(base_pose, &data.b_f[0]).to_vector();
    Ok(())
}
