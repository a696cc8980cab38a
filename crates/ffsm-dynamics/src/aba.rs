//! The articulated-body algorithm with a floating base (Featherstone 2008, §7.3, Table 7.1, and the floating-base ABA of §9.3): forward dynamics of the free-floating system.

use crate::kinematics::{
    base_pass, check_finite6, check_state, check_vec, inertia_pass, to_base, velocity_pass,
};
use crate::{Data, DynamicsError, Model};
use ffsm_spatial::{Force, Mat6, Motion, Transform, Vec6};

/// ABA core in base coordinates after `base_pass`, `inertia_pass`,
/// `velocity_pass`. `f0` is the external wrench on the base (base origin, base
/// axes). Returns the base spatial acceleration (base coordinates) and writes `q̈`.
#[inline]
pub(crate) fn aba_base(
    data: &mut Data,
    qd: &[f64],
    tau: &[f64],
    f0: &Force,
    qdd: &mut [f64],
) -> Result<Motion, DynamicsError> {
    let nb = data.nb;
    // Pass 1: velocity-product accelerations c_i = v_i × S_i q̇_i and bias forces p_i = v_i ×* I_i v_i.
    for i in 0..nb {
        let v = data.b_v[i];
        let bi = data.b_i[i];
        data.aba_ia[i] = bi.to_matrix();
        let mut p = v.cross_force(&bi.mul(&v));
        if i == 0 {
            p -= *f0;
        } else {
            data.aba_c[i] = v.cross_motion(&(data.b_s[i] * qd[i - 1]));
        }
        data.aba_pa[i] = p.to_vector();
    }
    // Pass 2 (tip to base): articulated inertias I^A and bias forces p^A (Table 7.1).
    for i in (1..nb).rev() {
        let s = data.b_s[i].to_vector();
        let ia = data.aba_ia[i];
        let u = ia * s;
        let d = s.dot(&u);
        if d.is_nan() || d <= 0.0 || !d.is_finite() {
            return Err(DynamicsError::NotPositiveDefinite {
                what: "joint-axis articulated inertia D_i = S_iᵀ I^A_i S_i",
                body: i,
            });
        }
        let dinv = 1.0 / d;
        let uu = tau[i - 1] - s.dot(&data.aba_pa[i]);
        let c = data.aba_c[i].to_vector();
        let ud = u * dinv;
        // I^a = I^A − U Uᵀ / D ; p^a = p^A + I^a c + U u / D.
        let pa = data.aba_pa[i] + ia * c - ud * u.dot(&c) + ud * uu;
        let p = data.consts[i].parent;
        let mut ip: Mat6 = data.aba_ia[p] + ia;
        ip.ger(-1.0, &ud, &u, 1.0);
        data.aba_ia[p] = ip;
        data.aba_pa[p] += pa;
        data.aba_u[i] = u;
        data.aba_dinv[i] = dinv;
        data.aba_uu[i] = uu;
    }
    // Pass 3: base acceleration a_0 = −(I^A_0)⁻¹ p^A_0 (§9.3), then joints.
    let a0v: Vec6 = -spd6_solve(&data.aba_ia[0], &data.aba_pa[0]).ok_or(
        DynamicsError::NotPositiveDefinite {
            what: "articulated inertia of the base I^A_0",
            body: 0,
        },
    )?;
    let a0 = Motion::from_vector(&a0v);
    data.b_a[0] = a0;
    for i in 1..nb {
        let p = data.consts[i].parent;
        let a = data.b_a[p] + data.aba_c[i];
        let av = a.to_vector();
        let qi = (data.aba_uu[i] - data.aba_u[i].dot(&av)) * data.aba_dinv[i];
        qdd[i - 1] = qi;
        data.b_a[i] = a + data.b_s[i] * qi;
    }
    Ok(a0)
}

/// `x = A⁻¹ b` for a symmetric positive definite 6×6 `A` (lower triangle read) by its Cholesky
/// factor `A = L Lᵀ` and two triangular solves on fixed-size arrays. `None` when a pivot is not
/// positive and finite. (nalgebra's `Cholesky` of the `Matrix6` and its solve took about 640
/// instructions, this about 435; kept out of line, which callgrind counts favour.)
#[inline(never)]
fn spd6_solve(a: &Mat6, b: &Vec6) -> Option<Vec6> {
    let a = a.as_slice();
    // l[6j + i] = L[i, j] (column-major, as `a`)
    let mut l = [0.0f64; 36];
    l.copy_from_slice(a);
    let mut inv = [0.0f64; 6];
    for j in 0..6 {
        for k in 0..j {
            let f = l[6 * k + j];
            for i in j..6 {
                l[6 * j + i] -= l[6 * k + i] * f;
            }
        }
        let d = l[6 * j + j];
        if d.is_nan() || d <= 0.0 || !d.is_finite() {
            return None;
        }
        let d = d.sqrt();
        let r = 1.0 / d;
        inv[j] = r;
        for i in j..6 {
            l[6 * j + i] *= r;
        }
    }
    let mut y = [b[0], b[1], b[2], b[3], b[4], b[5]];
    for j in 0..6 {
        y[j] *= inv[j];
        for i in j + 1..6 {
            y[i] -= l[6 * j + i] * y[j];
        }
    }
    for i in (0..6).rev() {
        let mut s = y[i];
        for k in i + 1..6 {
            s -= l[6 * i + k] * y[k];
        }
        y[i] = s * inv[i];
    }
    Some(Vec6::from(y))
}

/// Converts a base spatial acceleration in base coordinates into the classical
/// `ẍ_b = [a_o; ω̇]` in Σ_I axes: `ω̇ = R aᵇ_ang`, `a_o = R aᵇ_lin + ω × v_o`.
#[inline]
pub(crate) fn base_classical_acc(pose: &Transform, v0_b: &Motion, a0: &Motion) -> Motion {
    let r = pose.rot;
    let w = r * v0_b.ang;
    let vo = r * v0_b.lin;
    Motion {
        lin: r * a0.lin + w.cross(&vo),
        ang: r * a0.ang,
    }
}

/// Forward dynamics of the free-floating system by the articulated-body
/// algorithm with a floating base (Featherstone 2008, §7.3 Table 7.1 and
/// §9.3): from `(base_pose, q, ẋ_b, q̇)`, joint forces `τ` and the external
/// wrench `F_b` on the base (force and moment about the base origin, Σ_I axes;
/// zero for the free-floating case), computes `ẍ_b = d/dt [v_o; ω]` (Σ_I;
/// `data.base_acc`) and `q̈` (`data.qdd`) solving paper eq. 1 with `F_e = 0`.
#[allow(clippy::too_many_arguments)]
pub fn aba(
    model: &Model,
    data: &mut Data,
    base_pose: &Transform,
    q: &[f64],
    base_twist: &Motion,
    qd: &[f64],
    tau: &[f64],
    base_wrench: &Force,
) -> Result<(), DynamicsError> {
    let n = check_state(model, data, base_pose, q, qd)?;
    check_vec("tau", tau, n)?;
    check_finite6("base_twist", &base_twist.lin, &base_twist.ang)?;
    check_finite6("base_wrench", &base_wrench.lin, &base_wrench.ang)?;
    aba_unchecked(data, base_pose, q, base_twist, qd, tau, base_wrench)
}

/// [`aba`] without the argument checks (used by the simulator, which checks once).
pub(crate) fn aba_unchecked(
    data: &mut Data,
    base_pose: &Transform,
    q: &[f64],
    base_twist: &Motion,
    qd: &[f64],
    tau: &[f64],
    base_wrench: &Force,
) -> Result<(), DynamicsError> {
    data.base_pose = *base_pose;
    base_pass(data, q);
    inertia_pass(data);
    let v0 = to_base(base_pose, base_twist);
    velocity_pass(data, &v0, qd);
    let f0 = Force {
        lin: base_pose.rot.tr_mul(&base_wrench.lin),
        ang: base_pose.rot.tr_mul(&base_wrench.ang),
    };
    let mut qdd = std::mem::take(&mut data.qdd);
    let r = aba_base(data, qd, tau, &f0, qdd.as_mut_slice());
    data.qdd = qdd;
    let a0 = r?;
    data.base_acc = base_classical_acc(base_pose, &v0, &a0);
    Ok(())
}
