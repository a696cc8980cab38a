//! Forward kinematics of bodies and frames (Featherstone 2008, §4.7 and Table 4.1) and body/frame Jacobians (the columns are the joint motion subspaces along the support path, Featherstone 2008, ch. 4-5).
//!
//! Internally every body quantity is expressed in base-frame coordinates: a
//! fixed frame coinciding with Σ_b at the current instant. Public outputs are
//! in Σ_I coordinates with twists `[v; ω]`, `v` the velocity of the frame's own
//! origin (the project conventions).

use crate::data::RigidInertia;
use crate::{Data, DynamicsError, JointKind, Model};
use ffsm_spatial::{Motion, Transform, Vec3, skew};
use nalgebra::{DMatrix, Matrix6};

pub(crate) fn check_data(model: &Model, data: &Data) -> Result<(), DynamicsError> {
    if data.nb != model.bodies.len() || data.nframes != model.frames.len() {
        return Err(DynamicsError::DataModelMismatch {
            data_bodies: data.nb,
            model_bodies: model.bodies.len(),
        });
    }
    Ok(())
}

/// True when every entry is finite: one pass summing `x·0` (NaN for ±∞ and NaN, else 0), folded
/// without early exit so the loop stays branch-free; the failing index is searched only on
/// failure. Every algorithm checks its arguments: with the `position` search over nalgebra's
/// chained iterators as the first pass, `check_state` took 438 instructions per call on ffsm7,
/// 202 with this one (callgrind).
#[inline]
fn all_finite(x: &[f64]) -> bool {
    x.iter().fold(0.0f64, |acc, v| acc + v * 0.0) == 0.0
}

pub(crate) fn check_vec(what: &'static str, x: &[f64], n: usize) -> Result<(), DynamicsError> {
    if x.len() != n {
        return Err(DynamicsError::DimensionMismatch {
            what,
            expected: n,
            got: x.len(),
        });
    }
    if all_finite(x) {
        return Ok(());
    }
    if let Some(index) = x.iter().position(|v| !v.is_finite()) {
        return Err(DynamicsError::NonFinite {
            what,
            index,
            time: None,
        });
    }
    Ok(())
}

pub(crate) fn check_finite6(
    what: &'static str,
    lin: &Vec3,
    ang: &Vec3,
) -> Result<(), DynamicsError> {
    if all_finite(lin.as_slice()) && all_finite(ang.as_slice()) {
        return Ok(());
    }
    if let Some(index) = lin.iter().chain(ang.iter()).position(|v| !v.is_finite()) {
        return Err(DynamicsError::NonFinite {
            what,
            index,
            time: None,
        });
    }
    Ok(())
}

/// The checks every algorithm taking a state makes: `data` sized for `model`, a finite proper
/// base pose, `q` and `qd` of length n. Returns n.
pub(crate) fn check_state(
    model: &Model,
    data: &Data,
    base_pose: &Transform,
    q: &[f64],
    qd: &[f64],
) -> Result<usize, DynamicsError> {
    check_data(model, data)?;
    check_pose(base_pose)?;
    let n = data.nb - 1;
    check_vec("q", q, n)?;
    check_vec("qd", qd, n)?;
    Ok(n)
}

pub(crate) fn check_pose(pose: &Transform) -> Result<(), DynamicsError> {
    if all_finite(pose.rot.as_slice()) && all_finite(pose.trans.as_slice()) {
        return Ok(());
    }
    if let Some(index) = pose
        .rot
        .iter()
        .chain(pose.trans.iter())
        .position(|v| !v.is_finite())
    {
        return Err(DynamicsError::NonFinite {
            what: "base_pose",
            index,
            time: None,
        });
    }
    Ok(())
}

/// Placements `ᵇM_i` and joint axes `S_i` of every body in base coordinates
/// (Featherstone 2008, Table 4.1 joint transforms; Rodrigues' formula with the
/// precomputed `P`, `P[a]×`, `P[a]×²`). `q` must have been checked.
#[inline]
pub(crate) fn base_pass(data: &mut Data, q: &[f64]) {
    data.b_m[0] = Transform::identity();
    for i in 1..data.nb {
        let c = &data.consts[i];
        let qi = q[i - 1];
        let (rot, trans) = match c.kind {
            JointKind::Revolute => {
                let (s, co) = qi.sin_cos();
                (c.rot0 + c.rot1 * s + c.rot2 * (1.0 - co), c.trans)
            }
            JointKind::Prismatic => (c.rot0, c.trans + c.pa * qi),
        };
        // children of the base: its placement is the identity
        let (x, axis) = if c.parent == 0 {
            (Transform { rot, trans }, c.pa)
        } else {
            let par = data.b_m[c.parent];
            (
                Transform {
                    rot: par.rot * rot,
                    trans: par.trans + par.rot * trans,
                },
                par.rot * c.pa,
            )
        };
        data.b_s[i] = match c.kind {
            JointKind::Revolute => Motion {
                lin: x.trans.cross(&axis),
                ang: axis,
            },
            JointKind::Prismatic => Motion {
                lin: axis,
                ang: Vec3::zeros(),
            },
        };
        data.b_m[i] = x;
    }
}

/// Body inertias in base coordinates (Featherstone 2008, eq. 2.66); the base's own, `b_i[0]`,
/// is constant (its placement is the identity) and was set by `Data::new`.
#[inline]
pub(crate) fn inertia_pass(data: &mut Data) {
    for i in 1..data.nb {
        data.b_i[i] = RigidInertia::from_body(&data.consts[i].inertia, &data.b_m[i]);
    }
}

/// Body spatial velocities in base coordinates from the base twist in base
/// coordinates `v0` and the joint rates (`v_i = v_λ(i) + S_i q̇_i`, Featherstone 2008, §5.3).
#[inline]
pub(crate) fn velocity_pass(data: &mut Data, v0: &Motion, qd: &[f64]) {
    data.b_v[0] = *v0;
    for i in 1..data.nb {
        let p = data.consts[i].parent;
        data.b_v[i] = data.b_v[p] + data.b_s[i] * qd[i - 1];
    }
}

/// `R̄ᵀ ẋ` for a Σ_I-axes twist `ẋ` at the base origin: the same twist in base coordinates.
#[inline]
pub(crate) fn to_base(pose: &Transform, m: &Motion) -> Motion {
    Motion {
        lin: pose.rot.tr_mul(&m.lin),
        ang: pose.rot.tr_mul(&m.ang),
    }
}

/// Forward kinematics (Featherstone 2008, §4.7): the world placement `ᴵM_i` of
/// every body and `ᴵM_f` of every frame for the base pose `ᴵM_b` and joint
/// positions `q`. Read them with [`Data::body_pose`] and [`Data::frame_pose`].
pub fn forward_kinematics(
    model: &Model,
    data: &mut Data,
    base_pose: &Transform,
    q: &[f64],
) -> Result<(), DynamicsError> {
    check_data(model, data)?;
    check_pose(base_pose)?;
    check_vec("q", q, data.nb - 1)?;
    data.base_pose = *base_pose;
    base_pass(data, q);
    for i in 0..data.nb {
        data.body_pose[i] = base_pose.compose(&data.b_m[i]);
    }
    for (f, frame) in model.frames.iter().enumerate() {
        data.frame_pose[f] = data.body_pose[frame.body].compose(&frame.placement);
    }
    Ok(())
}

/// Forward kinematics with velocities (Featherstone 2008, §4.7): as
/// [`forward_kinematics`], plus every body's twist `[v; ω]` (velocity of the
/// body origin, Σ_I axes) for the base twist `ẋ_b` and joint rates `q̇`. Read
/// them with [`Data::body_twist`] and [`frame_twist`].
pub fn forward_velocity(
    model: &Model,
    data: &mut Data,
    base_pose: &Transform,
    q: &[f64],
    base_twist: &Motion,
    qd: &[f64],
) -> Result<(), DynamicsError> {
    forward_kinematics(model, data, base_pose, q)?;
    check_vec("qd", qd, data.nb - 1)?;
    check_finite6("base_twist", &base_twist.lin, &base_twist.ang)?;
    let v0 = to_base(base_pose, base_twist);
    velocity_pass(data, &v0, qd);
    let r = base_pose.rot;
    for i in 0..data.nb {
        let v = data.b_v[i];
        data.body_twist[i] = Motion {
            lin: r * (v.lin + v.ang.cross(&data.b_m[i].trans)),
            ang: r * v.ang,
        };
    }
    Ok(())
}

/// The twist `[v; ω]` of frame `f` (velocity of the frame origin, Σ_I axes),
/// valid after [`forward_velocity`]: `v = v_body + ω × (p_f − p_body)`.
pub fn frame_twist(model: &Model, data: &Data, f: usize) -> Result<Motion, DynamicsError> {
    let frame = model.frames.get(f).ok_or(DynamicsError::FrameOutOfRange {
        index: f,
        count: model.frames.len(),
    })?;
    let vb = data.body_twist[frame.body];
    let r = data.frame_pose[f].trans - data.body_pose[frame.body].trans;
    Ok(Motion {
        lin: vb.lin + vb.ang.cross(&r),
        ang: vb.ang,
    })
}

/// Fills `j_b` (6×6) and `j_m` (6×n) for the point `p_b` (base coordinates)
/// fixed to body `body`, in the project conventions. Requires [`base_pass`].
pub(crate) fn point_jacobian(
    data: &Data,
    body: usize,
    p_b: &Vec3,
    j_b: &mut Matrix6<f64>,
    j_m: &mut DMatrix<f64>,
) {
    let r = data.base_pose.rot;
    let jm = j_m.as_mut_slice();
    jm.fill(0.0);
    let mut i = body;
    while i != 0 {
        let s = data.b_s[i];
        let lin = r * (s.lin + s.ang.cross(p_b));
        let ang = r * s.ang;
        let col = &mut jm[6 * (i - 1)..6 * i];
        col[..3].copy_from_slice(lin.as_slice());
        col[3..].copy_from_slice(ang.as_slice());
        i = data.consts[i].parent;
    }
    // ẋ_e from ẋ_b: v_e = v_o + ω × r_w = v_o − [r_w]× ω, ω_e = ω (paper eq. 3).
    let rw = r * p_b;
    *j_b = Matrix6::identity();
    j_b.fixed_view_mut::<3, 3>(0, 3).copy_from(&(-skew(&rw)));
}

fn check_jac(j_m: &DMatrix<f64>, n: usize) -> Result<(), DynamicsError> {
    if j_m.nrows() != 6 || j_m.ncols() != n {
        return Err(DynamicsError::DimensionMismatch {
            what: "j_m (must be 6×n; the value is the column count)",
            expected: n,
            got: if j_m.nrows() == 6 { j_m.ncols() } else { 0 },
        });
    }
    Ok(())
}

/// The Jacobians of body `body`'s origin (columns `S_j` along the support path, Featherstone 2008, ch. 4;
/// and paper eq. 3): `ẋ_body = J_b ẋ_b + J_m q̇` with `ẋ_body = [v; ω]`, `v`
/// the velocity of the body origin, Σ_I axes. Valid after
/// [`forward_kinematics`]. `j_m` must be 6×n.
pub fn body_jacobian(
    model: &Model,
    data: &Data,
    body: usize,
    j_b: &mut Matrix6<f64>,
    j_m: &mut DMatrix<f64>,
) -> Result<(), DynamicsError> {
    check_data(model, data)?;
    if body >= data.nb {
        return Err(DynamicsError::BodyOutOfRange {
            index: body,
            count: data.nb,
        });
    }
    check_jac(j_m, data.nb - 1)?;
    let p = data.b_m[body].trans;
    point_jacobian(data, body, &p, j_b, j_m);
    Ok(())
}

/// The Jacobians of frame `f` (paper eq. 3): `ẋ_e = J_b ẋ_b + J_m q̇` with
/// `ẋ_e = [v; ω]`, `v` the velocity of the frame origin, Σ_I axes. Valid
/// after [`forward_kinematics`]. `j_m` must be 6×n.
pub fn frame_jacobian(
    model: &Model,
    data: &Data,
    f: usize,
    j_b: &mut Matrix6<f64>,
    j_m: &mut DMatrix<f64>,
) -> Result<(), DynamicsError> {
    check_data(model, data)?;
    let frame = model.frames.get(f).ok_or(DynamicsError::FrameOutOfRange {
        index: f,
        count: model.frames.len(),
    })?;
    check_jac(j_m, data.nb - 1)?;
    let p = data.b_m[frame.body].act_point(&frame.placement.trans);
    point_jacobian(data, frame.body, &p, j_b, j_m);
    Ok(())
}
