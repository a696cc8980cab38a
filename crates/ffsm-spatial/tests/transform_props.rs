//! Property tests of Plücker transforms and spatial cross products: group laws, matrix forms against Featherstone's formulas, motion/force duality, point-velocity geometry, SE(3) exp/log.

mod common;

use common::*;
use ffsm_spatial::{Force, Mat3, Mat6, Motion, Transform, Vec3, quat, skew, so3};
use nalgebra::Matrix4;
use proptest::prelude::*;
use std::f64::consts::PI;

/// `[R | p]` of a transform as one 3×4 matrix, for entry-wise comparison.
fn tf_parts(a: &Transform) -> nalgebra::Matrix3x4<f64> {
    let mut m = nalgebra::Matrix3x4::zeros();
    m.fixed_view_mut::<3, 3>(0, 0).copy_from(&a.rot);
    m.set_column(3, &a.trans);
    m
}

#[test]
fn composition_is_associative_and_inverse_is_inverse() {
    check(
        "compose_assoc",
        (transform(), transform(), transform()),
        |(a, b, c)| {
            let scale = 1.0 + a.trans.norm() + b.trans.norm() + c.trans.norm();
            ensure_abs!(
                "(AB)C = A(BC)",
                tf_parts(&((a * b) * c)),
                tf_parts(&(a * (b * c))),
                1e-14 * scale
            )?;
            let id = Transform::identity();
            ensure_abs!(
                "X X⁻¹ = 1",
                tf_parts(&(a * a.inverse())),
                tf_parts(&id),
                1e-14 * scale
            )?;
            ensure_abs!(
                "X⁻¹ X = 1",
                tf_parts(&(a.inverse() * a)),
                tf_parts(&id),
                1e-14 * scale
            )?;
            ensure_abs!(
                "(AB)⁻¹ = B⁻¹A⁻¹",
                tf_parts(&(a * b).inverse()),
                tf_parts(&(b.inverse() * a.inverse())),
                1e-14 * scale
            )
        },
    );
}

#[test]
fn act_and_inv_act_are_inverse() {
    check(
        "act_inv_act",
        (transform(), vec3(10.0), motion(), force()),
        |(x, p, m, f)| {
            let s = 1.0 + x.trans.norm();
            let tp = 1e-14 * s * (1.0 + p.norm());
            ensure_abs!("point", x.inv_act_point(&x.act_point(&p)), p, tp)?;
            ensure_abs!("point'", x.act_point(&x.inv_act_point(&p)), p, tp)?;
            let tm = 1e-14 * s * (1.0 + m.to_vector().norm());
            ensure_abs!(
                "motion",
                x.inv_act_motion(&x.act_motion(&m)).to_vector(),
                m.to_vector(),
                tm
            )?;
            ensure_abs!(
                "motion'",
                x.act_motion(&x.inv_act_motion(&m)).to_vector(),
                m.to_vector(),
                tm
            )?;
            let tf = 1e-14 * s * (1.0 + f.to_vector().norm());
            ensure_abs!(
                "force",
                x.inv_act_force(&x.act_force(&f)).to_vector(),
                f.to_vector(),
                tf
            )?;
            ensure_abs!(
                "force'",
                x.act_force(&x.inv_act_force(&f)).to_vector(),
                f.to_vector(),
                tf
            )?;
            // inv_act is the action of the inverse transform.
            ensure_abs!(
                "inv_act = act of X⁻¹",
                x.inv_act_motion(&m).to_vector(),
                x.inverse().act_motion(&m).to_vector(),
                tm
            )
        },
    );
}

#[test]
fn matrix_forms_agree_with_actions_and_featherstone() {
    let p = swap_blocks();
    check(
        "matrix_forms",
        (transform(), transform(), motion(), force()),
        |(x, y, m, f)| {
            let s = 1.0 + x.trans.norm();
            let xm = x.to_motion_matrix();
            let xf = x.to_force_matrix();
            let tm = 1e-14 * s * (1.0 + m.to_vector().norm());
            ensure_abs!(
                "X m = act_motion(m)",
                xm * m.to_vector(),
                x.act_motion(&m).to_vector(),
                tm
            )?;
            ensure_abs!(
                "X* f = act_force(f)",
                xf * f.to_vector(),
                x.act_force(&f).to_vector(),
                1e-14 * s * (1.0 + f.to_vector().norm())
            )?;
            let xm_inv = xm.try_inverse().ok_or_else(|| {
                proptest::test_runner::TestCaseError::fail("motion matrix singular")
            })?;
            ensure_abs!("X* = X⁻ᵀ", xf, xm_inv.transpose(), 1e-13 * s * s)?;
            ensure_abs!(
                "mat(X⁻¹) = mat(X)⁻¹",
                x.inverse().to_motion_matrix(),
                xm_inv,
                1e-13 * s * s
            )?;
            ensure_abs!(
                "mat(XY) = mat(X) mat(Y)",
                (x * y).to_motion_matrix(),
                (xm * y.to_motion_matrix()),
                1e-13 * s * (1.0 + y.trans.norm())
            )?;
            // Featherstone (2008) §2.8, angular first: ᴮX_A = [[E, 0], [−E[r]×, E]]
            // with E = ᴮR_A and r the position of B's origin in A. Here A = a,
            // B = b: E = Rᵀ, r = p, and ᴮX_A is the motion matrix of X⁻¹.
            let e = x.rot.transpose();
            let mut bxa = Mat6::zeros();
            bxa.fixed_view_mut::<3, 3>(0, 0).copy_from(&e);
            bxa.fixed_view_mut::<3, 3>(3, 0)
                .copy_from(&(-e * skew(&x.trans)));
            bxa.fixed_view_mut::<3, 3>(3, 3).copy_from(&e);
            ensure_abs!(
                "Featherstone ᴮX_A",
                (p * x.inverse().to_motion_matrix() * p),
                bxa,
                1e-14 * s
            )
        },
    );
}

#[test]
fn power_is_frame_invariant() {
    check("duality", (transform(), motion(), force()), |(x, m, f)| {
        let scale = (1.0 + x.trans.norm()) * m.to_vector().norm() * f.to_vector().norm();
        ensure_abs!(
            "⟨Xm, X*f⟩ = ⟨m, f⟩",
            x.act_motion(&m).dot(&x.act_force(&f)),
            m.dot(&f),
            1e-14 * scale
        )?;
        ensure_abs!(
            "⟨X⁻¹m, X⁻*f⟩ = ⟨m, f⟩",
            x.inv_act_motion(&m).dot(&x.inv_act_force(&f)),
            m.dot(&f),
            1e-14 * scale
        )?;
        ensure_abs!("Force::dot = Motion::dot", f.dot(&m), m.dot(&f), 0.0)
    });
}

#[test]
fn actions_match_rigid_body_geometry() {
    // A body point x (in b) moves with v + ω × x; in a that point is R x + p and
    // its velocity R (v + ω × x) must equal vₐ + ωₐ × (R x + p). A force f at x
    // has moment x × f about b's origin; in a it is (R x + p) × R f.
    check(
        "geometry",
        (transform(), motion(), vec3(5.0), vec3(10.0)),
        |(x, m, pt, f)| {
            let ma = x.act_motion(&m);
            let xa = x.act_point(&pt);
            let lhs = x.rot * (m.lin + m.ang.cross(&pt));
            let rhs = ma.lin + ma.ang.cross(&xa);
            let s = (1.0 + x.trans.norm() + pt.norm()) * (1.0 + m.to_vector().norm());
            ensure_abs!("point velocity", lhs, rhs, 1e-14 * s)?;
            let fb = Force::new(f, pt.cross(&f));
            let fa = x.act_force(&fb);
            ensure_abs!("force direction", fa.lin, x.rot * f, 1e-14 * f.norm())?;
            ensure_abs!(
                "moment about a's origin",
                fa.ang,
                xa.cross(&(x.rot * f)),
                1e-14 * s * f.norm()
            )
        },
    );
}

#[test]
fn cross_products_match_matrices_and_duality() {
    let p = swap_blocks();
    check(
        "cross",
        (motion(), motion(), force(), transform()),
        |(m1, m2, f, x)| {
            let n1 = m1.to_vector().norm();
            let n2 = m2.to_vector().norm();
            let nf = f.to_vector().norm();
            ensure_abs!(
                "crm(m1) m2 = m1 ×ₘ m2",
                m1.crm() * m2.to_vector(),
                m1.cross_motion(&m2).to_vector(),
                1e-14 * n1 * n2
            )?;
            ensure_abs!(
                "crf(m1) f = m1 ×* f",
                m1.crf() * f.to_vector(),
                m1.cross_force(&f).to_vector(),
                1e-14 * n1 * nf
            )?;
            ensure_abs!("crf = −crmᵀ", m1.crf(), (-m1.crm().transpose()), 0.0)?;
            // Featherstone (2008) §2.9, angular first: crm([ω; v]) = [[ω×, 0], [v×, ω×]].
            let mut crm_f = Mat6::zeros();
            crm_f.fixed_view_mut::<3, 3>(0, 0).copy_from(&skew(&m1.ang));
            crm_f.fixed_view_mut::<3, 3>(3, 0).copy_from(&skew(&m1.lin));
            crm_f.fixed_view_mut::<3, 3>(3, 3).copy_from(&skew(&m1.ang));
            ensure_abs!("Featherstone crm", (p * m1.crm() * p), crm_f, 0.0)?;
            ensure_abs!(
                "(m1 ×ₘ m2)·f = −m2·(m1 ×* f)",
                m1.cross_motion(&m2).dot(&f),
                -m2.dot(&m1.cross_force(&f)),
                1e-13 * n1 * n2 * nf
            )?;
            ensure_abs!(
                "m ×ₘ m = 0",
                m1.cross_motion(&m1).to_vector(),
                nalgebra::Vector6::zeros(),
                1e-14 * n1 * n1
            )?;
            let s = 1.0 + x.trans.norm();
            ensure_abs!(
                "X(m1 ×ₘ m2) = Xm1 ×ₘ Xm2",
                x.act_motion(&m1.cross_motion(&m2)).to_vector(),
                x.act_motion(&m1)
                    .cross_motion(&x.act_motion(&m2))
                    .to_vector(),
                1e-13 * s * s * n1 * n2
            )?;
            ensure_abs!(
                "X*(m ×* f) = Xm ×* X*f",
                x.act_force(&m1.cross_force(&f)).to_vector(),
                x.act_motion(&m1).cross_force(&x.act_force(&f)).to_vector(),
                1e-13 * s * s * n1 * nf
            )
        },
    );
}

#[test]
fn transform_constructors() {
    check(
        "constructors",
        (unit_vec3(), -10.0..10.0f64, vec3(5.0), vec3(PI)),
        |(axis, angle, xyz, rpy)| {
            let t = Transform::from_axis_angle(&(axis * 3.0), angle);
            ensure_abs!(
                "from_axis_angle = exp(θa)",
                t.rot,
                so3::exp(&(axis * angle)),
                1e-14 * (1.0 + angle.abs())
            )?;
            let u = Transform::from_xyz_rpy(&xyz, &rpy);
            ensure_abs!("xyz", u.trans, xyz, 0.0)?;
            ensure_abs!(
                "rpy",
                u.rot,
                Transform::from_rpy(rpy.x, rpy.y, rpy.z).rot,
                0.0
            )?;
            ensure_abs!(
                "from_rpy(to_rpy)",
                Transform::from_rpy(u.to_rpy().x, u.to_rpy().y, u.to_rpy().z).rot,
                u.rot,
                1e-14
            )?;
            let v = Transform::from_quat(&u.quat(), u.trans);
            ensure_abs!("quat roundtrip", tf_parts(&u), tf_parts(&v), 1e-14)?;
            ensure_abs!(
                "zero axis gives identity",
                tf_parts(&Transform::from_axis_angle(&Vec3::zeros(), angle)),
                tf_parts(&Transform::identity()),
                0.0
            )?;
            ensure_abs!(
                "quat::to_matrix consistent",
                quat::to_matrix(&u.quat()),
                u.rot,
                1e-14
            )
        },
    );
}

/// The 4×4 homogeneous matrix of a transform.
fn homogeneous(t: &Transform) -> Matrix4<f64> {
    let mut h = Matrix4::identity();
    h.fixed_view_mut::<3, 3>(0, 0).copy_from(&t.rot);
    h.fixed_view_mut::<3, 1>(0, 3).copy_from(&t.trans);
    h
}

#[test]
fn se3_exp_matches_matrix_exponential_and_log_inverts_it() {
    let twist = (vec3(5.0), rot_vec(PI - 1e-6)).prop_map(|(v, w)| Motion::new(v, w));
    check("se3_exp_log", (twist, -1.0..1.0f64), |(xi, s)| {
        // exp([[ω×, v], [0, 0]]) by nalgebra's Padé exponential is the oracle.
        let mut h = Matrix4::zeros();
        h.fixed_view_mut::<3, 3>(0, 0).copy_from(&skew(&xi.ang));
        h.fixed_view_mut::<3, 1>(0, 3).copy_from(&xi.lin);
        let x = Transform::exp(&xi);
        let n = 1.0 + xi.to_vector().norm();
        ensure_abs!("exp vs expm", homogeneous(&x), h.exp(), 1e-13 * n)?;
        ensure_abs!(
            "log(exp ξ) = ξ",
            x.log().to_vector(),
            xi.to_vector(),
            1e-12 * n
        )?;
        // One-parameter subgroup: exp(sξ) exp((1−s)ξ) = exp(ξ).
        let split = Transform::exp(&(xi * s)) * Transform::exp(&(xi * (1.0 - s)));
        ensure_abs!(
            "exp(sξ) exp((1−s)ξ) = exp ξ",
            tf_parts(&split),
            tf_parts(&x),
            1e-13 * n
        )
    });
    check("se3_exp_of_log", transform(), |x| {
        let s = 1.0 + x.trans.norm();
        ensure_abs!(
            "exp(log X) = X",
            tf_parts(&Transform::exp(&x.log())),
            tf_parts(&x),
            1e-12 * s
        )
    });
}

#[test]
fn identity_and_pure_constructors() {
    check("pure", (rotation(), vec3(5.0), motion()), |(r, p, m)| {
        let t = Transform::from_translation(p) * Transform::from_rotation(r);
        ensure_abs!(
            "T(p) R(r) = (r, p)",
            tf_parts(&t),
            tf_parts(&Transform::new(r, p)),
            1e-14 * (1.0 + p.norm())
        )?;
        ensure_abs!(
            "identity acts trivially",
            Transform::identity().act_motion(&m).to_vector(),
            m.to_vector(),
            0.0
        )?;
        ensure_abs!(
            "default is identity",
            tf_parts(&Transform::default()),
            tf_parts(&Transform::identity()),
            0.0
        )?;
        ensure_abs!(
            "rotations stay rotations",
            (r.transpose() * r),
            Mat3::identity(),
            1e-14
        )
    });
}
