//! The free-floating quantities of paper eq. 1-5 in one pass (`free_floating_terms`), the zero-momentum base twist, the reduced joint-space dynamics, centre of mass, momentum and kinetic energy.

use crate::crba::{crba_base, crba_outputs, rotate_columns};
use crate::data::InertiaSolver;
use crate::kinematics::{
    base_pass, check_data, check_finite6, check_pose, check_state, check_vec, inertia_pass,
    point_jacobian, to_base, velocity_pass,
};
use crate::linalg::{cholesky_into, cholesky_solve};
use crate::rnea::{base_spatial_acc, rnea_base, wrench_to_world};
use crate::{Data, DynamicsError, Model};
use ffsm_spatial::{Force, Motion, Transform, Vec3};
use nalgebra::Vector3;

/// `J_bmᵇ = −H_bᵇ⁻¹ H_bmᵇ` in base coordinates, after `crba_base` (paper eq. 4); leaves the
/// factorized `I^C_0` in `data.ic0` (see [`ic0`]).
#[inline]
pub(crate) fn jbm_base(data: &mut Data) -> Result<(), DynamicsError> {
    data.ic0 = data.b_ic[0].solver();
    let solver = ic0(data)?;
    for (c, d) in data
        .b_hbm
        .as_slice()
        .chunks_exact(6)
        .zip(data.b_jbm.as_mut_slice().chunks_exact_mut(6))
    {
        let (v, w) = solver.solve(&Vec3::new(c[0], c[1], c[2]), &Vec3::new(c[3], c[4], c[5]));
        d[..3].copy_from_slice((-v).as_slice());
        d[3..].copy_from_slice((-w).as_slice());
    }
    Ok(())
}

/// The factorized `I^C_0` of the last [`jbm_base`]: valid only after it within the same
/// algorithm call (every caller runs it, directly or through `ff_reduced`, first).
#[inline]
pub(crate) fn ic0(data: &Data) -> Result<InertiaSolver, DynamicsError> {
    data.ic0.ok_or(DynamicsError::NotPositiveDefinite {
        what: "H_b (the system's composite inertia)",
        body: 0,
    })
}

/// `Σ_j X[:, j] x_j` for a 6×n matrix as a motion.
#[inline]
pub(crate) fn mul6(m: &nalgebra::DMatrix<f64>, x: &[f64]) -> Motion {
    let mut acc = [0.0; 6];
    for (j, xj) in x.iter().enumerate() {
        let c = m.column(j);
        for k in 0..6 {
            acc[k] += c[k] * xj;
        }
    }
    Motion {
        lin: Vec3::new(acc[0], acc[1], acc[2]),
        ang: Vec3::new(acc[3], acc[4], acc[5]),
    }
}

/// The part of [`ff_core`] the reduced joint-space model needs: kinematics, CRBA, `J_bm`, the
/// zero-momentum velocities (returned: the base twist in base coordinates, paper eq. 4), `H*`
/// (paper eq. 5) and `J_bm` in Σ_I axes. Arguments already checked.
pub(crate) fn ff_reduced(
    data: &mut Data,
    base_pose: &Transform,
    q: &[f64],
    qd: &[f64],
) -> Result<Motion, DynamicsError> {
    let n = data.nb - 1;
    data.base_pose = *base_pose;
    base_pass(data, q);
    inertia_pass(data);
    crba_base(data);
    jbm_base(data)?;
    // ẋ_bᵇ = J_bmᵇ q̇ (paper eq. 4, base coordinates).
    let v0 = mul6(&data.b_jbm, qd);
    velocity_pass(data, &v0, qd);
    // H* = H_m − H_bmᵀ H_b⁻¹ H_bm = H_m + H_bmᵀ J_bm (paper eq. 5), symmetric by construction.
    // (flat column-major slices: the same sums without 2-D bounds checks)
    let (hbm, hm) = (data.b_hbm.as_slice(), data.ff.h_m.as_slice());
    let hs = data.ff.h_star.as_mut_slice();
    for (j, jc) in data.b_jbm.as_slice().chunks_exact(6).enumerate() {
        for (i, hc) in hbm.chunks_exact(6).enumerate().take(j + 1) {
            let mut s = hm[j * n + i];
            for k in 0..6 {
                s += hc[k] * jc[k];
            }
            hs[j * n + i] = s;
            hs[i * n + j] = s;
        }
    }
    rotate_columns(&base_pose.rot, &data.b_jbm, &mut data.ff.j_bm);
    Ok(v0)
}

/// Everything of paper eq. 1, 2, 4, 5 that does not depend on a frame:
/// `H_b`, `H_bm`, `H_m`, `J_bm`, the zero-momentum base twist, `c_b`, `c_m`
/// at that twist, `H*`, `c*`, centre of mass, momentum and kinetic energy.
/// Arguments already checked.
pub(crate) fn ff_core(
    data: &mut Data,
    base_pose: &Transform,
    q: &[f64],
    qd: &[f64],
) -> Result<(), DynamicsError> {
    ff_core_with(data, base_pose, q, qd, true)
}

/// [`ff_core`]; with `full = false` only what the reduced model needs (`H_m`, `J_bm`, `H*`,
/// `c_m`, `c*`, `c_b` and the base twist: the same operations, so the same bits), without `H_b`
/// and `H_bm` in Σ_I, momentum, kinetic energy and centre of mass.
pub(crate) fn ff_core_with(
    data: &mut Data,
    base_pose: &Transform,
    q: &[f64],
    qd: &[f64],
    full: bool,
) -> Result<(), DynamicsError> {
    let n = data.nb - 1;
    let v0 = ff_reduced(data, base_pose, q, qd)?;
    let a0 = base_spatial_acc(base_pose, &v0, &Motion::zero());
    let mut c_m = std::mem::take(&mut data.ff.c_m);
    rnea_base(data, &a0, qd, None, c_m.as_mut_slice());
    data.ff.c_m = c_m;
    let cb = data.b_f[0];
    // c* = c_m − H_bmᵀ H_b⁻¹ c_b = c_m + J_bmᵀ c_b (rotation-invariant, paper eq. 5).
    for (j, col) in data.b_jbm.as_slice().chunks_exact(6).enumerate() {
        let dot = col[0] * cb.lin.x
            + col[1] * cb.lin.y
            + col[2] * cb.lin.z
            + col[3] * cb.ang.x
            + col[4] * cb.ang.y
            + col[5] * cb.ang.z;
        data.ff.c_star[j] = data.ff.c_m[j] + dot;
    }
    // Outputs in the conventions.
    let r = base_pose.rot;
    data.ff.c_b = wrench_to_world(base_pose, &cb).to_vector();
    data.ff.base_twist = Motion {
        lin: r * v0.lin,
        ang: r * v0.ang,
    };
    if !full {
        return Ok(());
    }
    crba_outputs(data);
    // Momentum at the base origin from H ν: H_b ẋ_b + H_bm q̇, and the kinetic energy ½ νᵀ H ν.
    let hb = data.b_ic[0].mul(&v0) + {
        let m = mul6(&data.b_hbm, qd);
        Force {
            lin: m.lin,
            ang: m.ang,
        }
    };
    let mut e = v0.dot(&hb);
    let hm = data.ff.h_m.as_slice();
    for (j, hc) in data.b_hbm.as_slice().chunks_exact(6).enumerate() {
        let mut s = hc[0] * v0.lin.x
            + hc[1] * v0.lin.y
            + hc[2] * v0.lin.z
            + hc[3] * v0.ang.x
            + hc[4] * v0.ang.y
            + hc[5] * v0.ang.z;
        // H_m[j, k] = H_m[k, j] (symmetric): column j, contiguous
        for (h, qk) in hm[j * n..(j + 1) * n].iter().zip(qd) {
            s += h * qk;
        }
        e += qd[j] * s;
    }
    data.ff.kinetic_energy = 0.5 * e;
    data.ff.momentum = momentum_to_origin(base_pose, &hb);
    let c = data.b_ic[0];
    data.ff.com = base_pose.act_point(&(c.h / c.m));
    Ok(())
}

/// A momentum at the base origin in base axes, expressed about the Σ_I origin in Σ_I axes.
#[inline]
fn momentum_to_origin(pose: &Transform, h: &Force) -> Force {
    let lin = pose.rot * h.lin;
    Force {
        lin,
        ang: pose.rot * h.ang + pose.trans.cross(&lin),
    }
}

/// All free-floating quantities of paper eq. 1-5 at `(base_pose, q, q̇)` with
/// the base twist that makes the total momentum zero (paper eq. 2, 4:
/// `ẋ_b = J_bm q̇`), for the end-effector frame `ee_frame`, written to
/// `data.ff` ([`FreeFloatingTerms`](crate::FreeFloatingTerms)).
///
/// One pass: forward kinematics in base coordinates; CRBA (Featherstone 2008,
/// Table 6.2) giving `H_b`, `H_bm`, `H_m` from the same composite inertias;
/// `J_bm = −H_b⁻¹ H_bm` by a 3×3 Cholesky of the system's inertia about its
/// centre of mass (Schur complement of the 6×6 `H_b`); RNEA (Table 5.1) with
/// `ẍ_b = 0, q̈ = 0` at that base twist giving `c_b`, `c_m`; `H* = H_m + H_bmᵀ J_bm`,
/// `c* = c_m + J_bmᵀ c_b` (paper eq. 5); the frame Jacobians `J_b`, `J_m` (eq. 3)
/// and `J_float = J_m + J_b J_bm` (eq. 4).
pub fn free_floating_terms(
    model: &Model,
    data: &mut Data,
    base_pose: &Transform,
    q: &[f64],
    qd: &[f64],
    ee_frame: usize,
) -> Result<(), DynamicsError> {
    check_state(model, data, base_pose, q, qd)?;
    let frame = model
        .frames
        .get(ee_frame)
        .ok_or(DynamicsError::FrameOutOfRange {
            index: ee_frame,
            count: model.frames.len(),
        })?;
    ff_core(data, base_pose, q, qd)?;
    let p = data.b_m[frame.body].act_point(&frame.placement.trans);
    let mut j_b = data.ff.j_b;
    let mut j_m = std::mem::take(&mut data.ff.j_m);
    point_jacobian(data, frame.body, &p, &mut j_b, &mut j_m);
    data.ff.j_b = j_b;
    data.ff.j_m = j_m;
    // J_float = J_m + J_b J_bm with J_b = [[1, −[r]×], [0, 1]]: v += v_bm − r × ω_bm, ω += ω_bm.
    let rw = base_pose.rot * p;
    let cols = data
        .ff
        .j_bm
        .as_slice()
        .chunks_exact(6)
        .zip(data.ff.j_m.as_slice().chunks_exact(6))
        .zip(data.ff.j_float.as_mut_slice().chunks_exact_mut(6));
    for ((b, m), f) in cols {
        let bl = Vec3::new(b[0], b[1], b[2]);
        let ba = Vec3::new(b[3], b[4], b[5]);
        let lin = bl - rw.cross(&ba);
        f[0] = m[0] + lin.x;
        f[1] = m[1] + lin.y;
        f[2] = m[2] + lin.z;
        f[3] = m[3] + ba.x;
        f[4] = m[4] + ba.y;
        f[5] = m[5] + ba.z;
    }
    let bm = data.b_m[frame.body];
    data.ff.ee_pose = base_pose.compose(&bm.compose(&frame.placement));
    // ẋ_e = J_b ẋ_b + J_m q̇ (paper eq. 3).
    let xb = data.ff.base_twist;
    let jm = mul6(&data.ff.j_m, qd);
    data.ff.ee_twist = Motion {
        lin: xb.lin - rw.cross(&xb.ang) + jm.lin,
        ang: xb.ang + jm.ang,
    };
    Ok(())
}

/// The base twist `ẋ_b` (Σ_I) that gives the system the momentum `h` (`[p; L]`
/// about the Σ_I origin) for joint rates `q̇`: `H_b ẋ_b = h_o − H_bm q̇`
/// (paper eq. 2 generalized; `h = 0` gives `ẋ_b = J_bm q̇`, eq. 4), with `h_o`
/// the momentum about the base origin.
pub fn base_twist_for_momentum(
    model: &Model,
    data: &mut Data,
    base_pose: &Transform,
    q: &[f64],
    qd: &[f64],
    momentum: &Force,
) -> Result<Motion, DynamicsError> {
    check_state(model, data, base_pose, q, qd)?;
    check_finite6("momentum", &momentum.lin, &momentum.ang)?;
    data.base_pose = *base_pose;
    base_pass(data, q);
    inertia_pass(data);
    crba_base(data);
    let solver = data.b_ic[0]
        .solver()
        .ok_or(DynamicsError::NotPositiveDefinite {
            what: "H_b (the system's composite inertia)",
            body: 0,
        })?;
    let r = base_pose.rot;
    // About the base origin: L_b = L_O − p_b × p; then base axes.
    let lb = momentum.ang - base_pose.trans.cross(&momentum.lin);
    let hm = mul6(&data.b_hbm, qd);
    let f_lin = r.tr_mul(&momentum.lin) - hm.lin;
    let f_ang = r.tr_mul(&lb) - hm.ang;
    let (v, w) = solver.solve(&f_lin, &f_ang);
    Ok(Motion {
        lin: r * v,
        ang: r * w,
    })
}

/// The base twist of zero total momentum, `ẋ_b = J_bm q̇` (paper eq. 2, 4).
pub fn zero_momentum_base_twist(
    model: &Model,
    data: &mut Data,
    base_pose: &Transform,
    q: &[f64],
    qd: &[f64],
) -> Result<Motion, DynamicsError> {
    base_twist_for_momentum(model, data, base_pose, q, qd, &Force::zero())
}

/// Reduced (zero-momentum) joint-space forward dynamics, paper eq. 5-6:
/// `q̈ = H*⁻¹ (τ − c*)` (`data.qdd`, Cholesky solve) with the base twist
/// `ẋ_b = J_bm q̇` (`data.ff.base_twist`); also fills every frame-independent
/// field of `data.ff` (as [`free_floating_terms`] does).
pub fn reduced_forward_dynamics(
    model: &Model,
    data: &mut Data,
    base_pose: &Transform,
    q: &[f64],
    qd: &[f64],
    tau: &[f64],
) -> Result<(), DynamicsError> {
    let n = check_state(model, data, base_pose, q, qd)?;
    check_vec("tau", tau, n)?;
    reduced_unchecked(data, base_pose, q, qd, tau)
}

pub(crate) fn reduced_unchecked(
    data: &mut Data,
    base_pose: &Transform,
    q: &[f64],
    qd: &[f64],
    tau: &[f64],
) -> Result<(), DynamicsError> {
    reduced_unchecked_with(data, base_pose, q, qd, tau, true)
}

/// [`reduced_unchecked`] with the `full` of [`ff_core_with`] (`q̈` and the base twist are the
/// same bits either way).
pub(crate) fn reduced_unchecked_with(
    data: &mut Data,
    base_pose: &Transform,
    q: &[f64],
    qd: &[f64],
    tau: &[f64],
    full: bool,
) -> Result<(), DynamicsError> {
    ff_core_with(data, base_pose, q, qd, full)?;
    if !cholesky_into(&data.ff.h_star, &mut data.red_l) {
        return Err(DynamicsError::NotPositiveDefinite {
            what: "H* (generalized inertia, paper eq. 5)",
            body: 0,
        });
    }
    for (i, t) in tau.iter().enumerate() {
        data.red_rhs[i] = t - data.ff.c_star[i];
    }
    cholesky_solve(&data.red_l, &mut data.red_rhs);
    data.qdd.copy_from(&data.red_rhs);
    Ok(())
}

/// Centre of mass of the whole system in Σ_I: `Σ m_i c_i / Σ m_i`.
pub fn center_of_mass(
    model: &Model,
    data: &mut Data,
    base_pose: &Transform,
    q: &[f64],
) -> Result<Vector3<f64>, DynamicsError> {
    check_data(model, data)?;
    check_pose(base_pose)?;
    check_vec("q", q, data.nb - 1)?;
    data.base_pose = *base_pose;
    base_pass(data, q);
    let mut m = 0.0;
    let mut h = Vec3::zeros();
    for i in 0..data.nb {
        let b = &data.consts[i].inertia;
        m += b.mass;
        h += data.b_m[i].act_point(&b.com) * b.mass;
    }
    if m.is_nan() || m <= 0.0 {
        return Err(DynamicsError::NotPositiveDefinite {
            what: "total mass",
            body: 0,
        });
    }
    Ok(base_pose.act_point(&(h / m)))
}

fn body_sums(
    model: &Model,
    data: &mut Data,
    base_pose: &Transform,
    q: &[f64],
    base_twist: &Motion,
    qd: &[f64],
) -> Result<(Force, f64), DynamicsError> {
    check_state(model, data, base_pose, q, qd)?;
    check_finite6("base_twist", &base_twist.lin, &base_twist.ang)?;
    data.base_pose = *base_pose;
    base_pass(data, q);
    inertia_pass(data);
    let v0 = to_base(base_pose, base_twist);
    velocity_pass(data, &v0, qd);
    let mut h = Force::zero();
    let mut e = 0.0;
    for i in 0..data.nb {
        let hi = data.b_i[i].mul(&data.b_v[i]);
        e += 0.5 * data.b_v[i].dot(&hi);
        h += hi;
    }
    Ok((momentum_to_origin(base_pose, &h), e))
}

/// Total momentum `[p; L]` about the Σ_I origin (Σ_I axes) as the sum of the
/// body momenta `I_i v_i` (Featherstone 2008, §2.13 eq. 2.62 per body).
pub fn momentum(
    model: &Model,
    data: &mut Data,
    base_pose: &Transform,
    q: &[f64],
    base_twist: &Motion,
    qd: &[f64],
) -> Result<Force, DynamicsError> {
    body_sums(model, data, base_pose, q, base_twist, qd).map(|r| r.0)
}

/// Kinetic energy as the sum of the body energies `½ v_iᵀ I_i v_i`.
pub fn kinetic_energy(
    model: &Model,
    data: &mut Data,
    base_pose: &Transform,
    q: &[f64],
    base_twist: &Motion,
    qd: &[f64],
) -> Result<f64, DynamicsError> {
    body_sums(model, data, base_pose, q, base_twist, qd).map(|r| r.1)
}
