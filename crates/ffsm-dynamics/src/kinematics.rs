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

/// `(sin x, cos x)` for a joint angle: reduced to `r = x − k·π/2`, `|r| ≤ π/4`, with `π/2` split
/// in three parts (Cody & Waite 1980: the first two carry 33 significant bits, so `k·P₁` and
/// `k·P₂` are exact for `|k| < 2²⁰`), then the Taylor series of sin and cos on `r²` (through
/// `r¹⁷` and `r¹⁶`, evaluated by Estrin's scheme; the omitted terms are below 5·10⁻¹⁸ for
/// `|r| ≤ π/4`, so the result is within
/// about one ulp of the libm pair), and the quadrant `k mod 4`. Arguments beyond `|x| ≤ 10⁵`
/// (and NaN) go to [`f64::sin_cos`]. Every algorithm's kinematics pass takes one per revolute
/// joint: with libm's pair, [`crate::crba`] on the random chain of n = 18 took 1660 ns, 1543 ns
/// with this one (fastest of 11 runs each, 2026-12-18); Horner's chain of eight dependent
/// multiply-adds in place of Estrin's scheme was no faster than libm.
#[inline]
pub(crate) fn sin_cos(x: f64) -> (f64, f64) {
    // π/2 = P1 + P2 + P3 (P1, P2 with 33 significant bits)
    const P1: f64 = 1.570_796_326_734_125_6;
    const P2: f64 = 6.077_100_506_303_966e-11;
    const P3: f64 = 2.022_266_248_795_950_6e-21;
    // adding 1.5·2⁵² rounds to the nearest integer, which lands in the low mantissa bits
    const SHIFT: f64 = 6_755_399_441_055_744.0;
    if x.is_nan() || x.abs() > 1.0e5 {
        return x.sin_cos();
    }
    let t = x * std::f64::consts::FRAC_2_PI + SHIFT;
    let quadrant = t.to_bits() & 3;
    let k = t - SHIFT;
    let r = ((x - k * P1) - k * P2) - k * P3;
    let z = r * r;
    // sin r = r (1 − z/3! + z²/5! − …), cos r = 1 − z/2! + z²/4! − … (Horner on z)
    const S: [f64; 8] = [
        -1.0 / 6.0,
        1.0 / 120.0,
        -1.0 / 5_040.0,
        1.0 / 362_880.0,
        -1.0 / 39_916_800.0,
        1.0 / 6_227_020_800.0,
        -1.0 / 1_307_674_368_000.0,
        1.0 / 355_687_428_096_000.0,
    ];
    const C: [f64; 8] = [
        -0.5,
        1.0 / 24.0,
        -1.0 / 720.0,
        1.0 / 40_320.0,
        -1.0 / 3_628_800.0,
        1.0 / 479_001_600.0,
        -1.0 / 87_178_291_200.0,
        1.0 / 20_922_789_888_000.0,
    ];
    // Estrin's scheme (pairs, then pairs of pairs): a dependency chain of four multiply-adds
    // instead of Horner's eight
    let (z2, z4) = (z * z, z * z * (z * z));
    let est = |k: &[f64; 8]| {
        (k[0] + z * k[1])
            + z2 * (k[2] + z * k[3])
            + z4 * ((k[4] + z * k[5]) + z2 * (k[6] + z * k[7]))
    };
    let (ps, pc) = (est(&S), est(&C));
    let s = r + r * z * ps;
    let c = 1.0 + z * pc;
    match quadrant {
        0 => (s, c),
        1 => (c, -s),
        2 => (-s, -c),
        _ => (-c, s),
    }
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
                let (s, co) = sin_cos(qi);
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

#[cfg(test)]
mod tests {
    use super::sin_cos;

    /// [`sin_cos`] against libm's pair: a dense sweep over several turns, the quadrant
    /// boundaries, tiny, negative and large arguments, the fallback range and non-finite input,
    /// within one ulp of 1.
    #[test]
    fn sin_cos_matches_libm_to_an_ulp() {
        let mut xs: Vec<f64> = (-40_000..=40_000)
            .map(|i| i as f64 * 7.853_981_6e-4)
            .collect();
        for k in -64..=64 {
            let b = k as f64 * std::f64::consts::FRAC_PI_4;
            xs.extend([b, b.next_up(), b.next_down()]);
        }
        xs.extend([
            0.0,
            -0.0,
            1e-300,
            -1e-8,
            3.0e4 + 0.1,
            -99_999.7,
            1.0e5,
            2.5e5,
            1.0e12,
        ]);
        for x in xs {
            let (s, c) = sin_cos(x);
            let (ws, wc) = x.sin_cos();
            // one ulp of 1 (|sin|, |cos| ≤ 1)
            assert!((s - ws).abs() <= 2.3e-16, "sin({x}) = {s}, libm {ws}");
            assert!((c - wc).abs() <= 2.3e-16, "cos({x}) = {c}, libm {wc}");
        }
        let (s, c) = sin_cos(f64::NAN);
        assert!(s.is_nan() && c.is_nan());
        let (s, c) = sin_cos(f64::INFINITY);
        assert!(s.is_nan() && c.is_nan());
    }
}
