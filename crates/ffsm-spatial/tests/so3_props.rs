//! Property tests of the SO(3) maps: exp/log round trips (also within 1e-9 of 0 and π), exp against nalgebra's matrix exponential, Jacobians against finite differences, roll-pitch-yaw.

mod common;

use common::*;
use ffsm_spatial::{Mat3, Vec3, skew, so3};
use proptest::prelude::*;
use std::f64::consts::{FRAC_PI_2, PI};

const EPS: f64 = f64::EPSILON;

#[test]
fn exp_is_a_rotation_and_matches_matrix_exponential() {
    // Any angle, also beyond π; nalgebra's Padé matrix exponential is the oracle.
    check("exp_vs_expm", rot_vec(10.0), |phi| {
        let r = so3::exp(&phi);
        ensure_abs!("RᵀR = 1", r.transpose() * r, Mat3::identity(), 20.0 * EPS)?;
        ensure_abs!("det R = 1", r.determinant(), 1.0, 20.0 * EPS)?;
        let oracle = skew(&phi).exp();
        ensure_abs!(
            "exp(φ) vs expm([φ]×)",
            r,
            oracle,
            1e-13 * (1.0 + phi.norm())
        )
    });
}

#[test]
fn exp_of_log_is_identity_on_rotations() {
    check("exp_log_any", rotation(), |r| {
        let phi = so3::log(&r);
        ensure_le("|log R| ≤ π", phi.norm() - PI, 4.0 * EPS)?;
        ensure_abs!("exp(log R) = R", so3::exp(&phi), r, 1e-14)
    });
}

#[test]
fn exp_of_log_near_zero() {
    check("exp_log_zero", rot_vec_near_zero(), |phi| {
        let r = nalgebra::Rotation3::new(phi).into_inner();
        let l = so3::log(&r);
        ensure_abs!("exp(log R) = R", so3::exp(&l), r, 4.0 * EPS)?;
        // Relative accuracy survives down to 1e-20 rad.
        ensure_abs!("log R = φ", l, phi, 1e-14 * phi.norm())
    });
}

#[test]
fn exp_of_log_at_and_near_pi() {
    check("exp_log_pi", rot_vec_at_or_near_pi(), |phi| {
        let r = nalgebra::Rotation3::new(phi).into_inner();
        let l = so3::log(&r);
        ensure_le("|log R| ≤ π", l.norm() - PI, 4.0 * EPS)?;
        ensure_abs!("exp(log R) = R", so3::exp(&l), r, 1e-14)?;
        // Within ~1e-15 of π, ±φ are both logarithms up to rounding.
        let sign = if l.dot(&phi) >= 0.0 { 1.0 } else { -1.0 };
        ensure_abs!("log R = ±φ", l, phi * sign, 1e-13)
    });
}

#[test]
fn log_of_exp_is_identity_below_pi() {
    check("log_exp_below_pi", rot_vec(PI - 1e-9), |phi| {
        ensure_abs!(
            "log(exp φ) = φ",
            so3::log(&so3::exp(&phi)),
            phi,
            1e-14 * (1.0 + phi.norm())
        )
    });
    check("log_exp_near_zero", rot_vec_near_zero(), |phi| {
        ensure_abs!(
            "log(exp φ) = φ",
            so3::log(&so3::exp(&phi)),
            phi,
            4.0 * EPS * phi.norm()
        )
    });
    // π − δ with δ ∈ [1e-12, 1e-9]: sin θ ≥ 1e-12 still fixes the sign.
    check("log_exp_near_pi", rot_vec_near_pi(-12.0, -9.0), |phi| {
        ensure_abs!("log(exp φ) = φ", so3::log(&so3::exp(&phi)), phi, 1e-13)
    });
}

#[test]
fn hat_vee_roundtrip() {
    check("hat_vee", vec3(10.0), |w| {
        ensure_abs!("vee(hat ω) = ω", so3::vee(&so3::hat(&w)), w, 0.0)?;
        ensure_abs!(
            "hat(ω) x = ω × x",
            so3::hat(&w) * Vec3::new(1.0, -2.0, 0.5),
            w.cross(&Vec3::new(1.0, -2.0, 0.5)),
            4.0 * EPS * w.norm()
        )
    });
}

/// Rotation vectors for the Jacobian tests: tiny, around the series threshold, and large.
fn jacobian_arg() -> impl Strategy<Value = Vec3> {
    prop_oneof![
        rot_vec_near_zero(),
        rot_vec(2.0 * so3::SMALL_ANGLE),
        rot_vec(3.0),
    ]
}

#[test]
fn jacobians_match_central_differences() {
    let h = 1e-5;
    check("jacobian_fd", jacobian_arg(), |phi| {
        let r = so3::exp(&phi);
        let mut jr_fd = Mat3::zeros();
        let mut jl_fd = Mat3::zeros();
        for i in 0..3 {
            let mut d = Vec3::zeros();
            d[i] = h;
            let rp = so3::exp(&(phi + d));
            let rm = so3::exp(&(phi - d));
            let cr =
                (so3::log(&(r.transpose() * rp)) - so3::log(&(r.transpose() * rm))) / (2.0 * h);
            let cl =
                (so3::log(&(rp * r.transpose())) - so3::log(&(rm * r.transpose()))) / (2.0 * h);
            jr_fd.set_column(i, &cr);
            jl_fd.set_column(i, &cl);
        }
        // Truncation O(h²) ≈ 1e-10, rounding O(ε/h) ≈ 1e-11.
        ensure_abs!("J_r vs FD", so3::right_jacobian(&phi), jr_fd, 1e-8)?;
        ensure_abs!("J_l vs FD", so3::left_jacobian(&phi), jl_fd, 1e-8)
    });
}

#[test]
fn jacobian_identities() {
    // Up to |φ| = 6 < 2π, where the inverses stay finite.
    let arg = prop_oneof![jacobian_arg(), rot_vec(6.0)];
    check("jacobian_identities", arg, |phi| {
        let jl = so3::left_jacobian(&phi);
        let jr = so3::right_jacobian(&phi);
        let jli = so3::left_jacobian_inv(&phi);
        let jri = so3::right_jacobian_inv(&phi);
        let i3 = Mat3::identity();
        let scale = 1.0 + jli.norm();
        ensure_abs!("J_l J_l⁻¹ = 1", (jl * jli), i3, 1e-14 * scale)?;
        ensure_abs!("J_r J_r⁻¹ = 1", (jr * jri), i3, 1e-14 * scale)?;
        ensure_abs!("J_r = J_lᵀ", jr, jl.transpose(), 4.0 * EPS)?;
        ensure_abs!("J_r⁻¹ = J_l⁻ᵀ", jri, jli.transpose(), 4.0 * EPS * scale)?;
        ensure_abs!(
            "J_l = exp(φ) J_r",
            jl,
            (so3::exp(&phi) * jr),
            1e-14 * (1.0 + phi.norm())
        )?;
        ensure_abs!("J_l φ = φ", jl * phi, phi, 1e-14 * (1.0 + phi.norm()))
    });
}

#[test]
fn elementary_rotations_are_exponentials() {
    check("rot_xyz", -10.0..10.0f64, |a| {
        let tol = 1e-14 * (1.0 + a.abs());
        ensure_abs!("rot_x", so3::rot_x(a), so3::exp(&(Vec3::x() * a)), tol)?;
        ensure_abs!("rot_y", so3::rot_y(a), so3::exp(&(Vec3::y() * a)), tol)?;
        ensure_abs!("rot_z", so3::rot_z(a), so3::exp(&(Vec3::z() * a)), tol)
    });
}

#[test]
fn rpy_is_urdf_convention_and_roundtrips() {
    let angles = (-PI..PI, -FRAC_PI_2 + 1e-3..FRAC_PI_2 - 1e-3, -PI..PI);
    check("rpy_roundtrip", angles, |(r, p, y)| {
        let m = so3::from_rpy(r, p, y);
        let composed = so3::rot_z(y) * so3::rot_y(p) * so3::rot_x(r);
        ensure_abs!("R = Rz Ry Rx", m, composed, 8.0 * EPS)?;
        let nal = nalgebra::Rotation3::from_euler_angles(r, p, y).into_inner();
        ensure_abs!("R = nalgebra euler", m, nal, 8.0 * EPS)?;
        // Away from gimbal lock the angles come back (cos p ≥ sin 1e-3).
        let back = so3::to_rpy(&m);
        ensure_abs!("to_rpy(from_rpy(a)) = a", back, Vec3::new(r, p, y), 1e-11)
    });
}

#[test]
fn to_rpy_reconstructs_any_rotation_including_gimbal_lock() {
    check("rpy_any", rotation(), |m| {
        let a = so3::to_rpy(&m);
        ensure_le("pitch range", a.y.abs() - FRAC_PI_2, 0.0)?;
        ensure_abs!(
            "from_rpy(to_rpy R) = R",
            so3::from_rpy(a.x, a.y, a.z),
            m,
            1e-14
        )
    });
    // Pitch at or within 1e-9 of ±π/2.
    let gimbal = (
        -PI..PI,
        prop_oneof![Just(0.0), (-16.0..-9.0f64).prop_map(|e| 10f64.powf(e))],
        prop::bool::ANY,
        -PI..PI,
    );
    check("rpy_gimbal", gimbal, |(r, d, up, y)| {
        let p = if up { FRAC_PI_2 - d } else { -FRAC_PI_2 + d };
        let m = so3::from_rpy(r, p, y);
        let a = so3::to_rpy(&m);
        ensure_abs!(
            "from_rpy(to_rpy R) = R at gimbal lock",
            so3::from_rpy(a.x, a.y, a.z),
            m,
            1e-14
        )
    });
}

#[test]
fn left_jacobian_inv_derivative_matches_central_differences() {
    // Arguments on both sides of the series switch of the coefficient slope (θ = 0.1), tiny and
    // large; x of unit scale.
    let arg = prop_oneof![rot_vec_near_zero(), rot_vec(0.2), rot_vec(3.0),];
    let x = (-1.0..1.0f64, -1.0..1.0f64, -1.0..1.0f64).prop_map(|(a, b, c)| Vec3::new(a, b, c));
    check("jl_inv_derivative_fd", (arg, x), |(phi, x)| {
        let h = 1e-4;
        let mut fd = Mat3::zeros();
        for i in 0..3 {
            let mut d = Vec3::zeros();
            d[i] = h;
            let f = |p: Vec3| so3::left_jacobian_inv(&p) * x;
            // fourth-order central differences: truncation O(h⁴), rounding O(ε/h)
            let c = (8.0 * (f(phi + d) - f(phi - d)) - (f(phi + 2.0 * d) - f(phi - 2.0 * d)))
                / (12.0 * h);
            fd.set_column(i, &c);
        }
        ensure_abs!(
            "∂(J_l⁻¹(φ)x)/∂φ vs FD",
            so3::left_jacobian_inv_derivative(&phi, &x),
            fd,
            1e-10
        )
    });
}
