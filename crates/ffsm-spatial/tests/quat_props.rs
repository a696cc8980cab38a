//! Property tests of unit quaternions: matrix conversions against nalgebra, exp/log, integration steps against the SO(3) exponential over 10⁴ steps, and input validation.

mod common;

use common::*;
use ffsm_spatial::{SpatialError, quat, so3};
use nalgebra::{Quaternion, UnitQuaternion, Vector4};
use proptest::prelude::*;
use proptest::test_runner::TestCaseError;
use std::f64::consts::PI;

const EPS: f64 = f64::EPSILON;

/// A uniformly distributed unit quaternion of either sign.
fn unit_quat() -> impl Strategy<Value = quat::Quat> {
    (-1.0..=1.0f64, -1.0..=1.0f64, -1.0..=1.0f64, -1.0..=1.0f64)
        .prop_filter("quaternion too short", |(w, x, y, z)| {
            w * w + x * x + y * y + z * z > 0.01
        })
        .prop_map(|(w, x, y, z)| UnitQuaternion::from_quaternion(Quaternion::new(w, x, y, z)))
}

#[test]
fn matrix_conversions_roundtrip() {
    check("quat_matrix", unit_quat(), |q| {
        let r = quat::to_matrix(&q);
        ensure_abs!(
            "to_matrix = nalgebra",
            r,
            q.to_rotation_matrix().into_inner(),
            8.0 * EPS
        )?;
        let back = quat::from_matrix(&r);
        ensure_le("from_matrix has w ≥ 0", -back.w, 0.0)?;
        ensure_quat!("from_matrix(to_matrix q) = ±q", back, q, 8.0 * EPS)?;
        ensure_quat!(
            "canonical(q) = from_matrix(R(q))",
            quat::canonical(&q),
            back,
            8.0 * EPS
        )
    });
    // Rotations at/near π (trace ≈ −1) and near identity, where naive formulas fail.
    let hard = prop_oneof![rot_vec_at_or_near_pi(), rot_vec_near_zero(), rot_vec(PI)];
    check("quat_matrix_hard", hard, |phi| {
        let r = nalgebra::Rotation3::new(phi).into_inner();
        let q = quat::from_matrix(&r);
        ensure_abs!("unit norm", q.into_inner().norm(), 1.0, 4.0 * EPS)?;
        ensure_abs!(
            "to_matrix(from_matrix R) = R",
            quat::to_matrix(&q),
            r,
            1e-15 * 8.0
        )?;
        ensure_quat!(
            "exp(φ) = ±from_matrix(exp φ)",
            quat::exp(&phi),
            q,
            1e-15 * 8.0
        )
    });
}

#[test]
fn exp_and_log_match_so3() {
    check(
        "quat_exp_log",
        prop_oneof![rot_vec(PI - 1e-9), rot_vec_near_zero()],
        |phi| {
            let q = quat::exp(&phi);
            ensure_abs!("|exp φ| = 1", q.into_inner().norm(), 1.0, 4.0 * EPS)?;
            ensure_abs!(
                "R(exp φ) = so3::exp(φ)",
                quat::to_matrix(&q),
                so3::exp(&phi),
                1e-14
            )?;
            ensure_abs!(
                "log(exp φ) = φ",
                quat::log(&q),
                phi,
                1e-14 * phi.norm().max(f64::MIN_POSITIVE)
            )
        },
    );
    check("quat_log_any", unit_quat(), |q| {
        let phi = quat::log(&q);
        ensure_le("|log q| ≤ π", phi.norm() - PI, 4.0 * EPS)?;
        ensure_abs!(
            "log(−q) = log(q)",
            quat::log(&UnitQuaternion::new_unchecked(-q.into_inner())),
            phi,
            0.0
        )?;
        ensure_quat!("exp(log q) = ±q", quat::exp(&phi), q, 1e-15 * 8.0)
    });
}

#[test]
fn integration_step_is_the_exponential_map() {
    check(
        "quat_step",
        (unit_quat(), vec3(10.0), 1e-4..0.1f64),
        |(q, w, dt)| {
            let r = quat::to_matrix(&q);
            let qw = quat::integrate_world(&q, &w, dt);
            let qb = quat::integrate_body(&q, &w, dt);
            ensure_abs!(
                "R(integrate_world) = exp(ω dt) R",
                quat::to_matrix(&qw),
                (so3::exp(&(w * dt)) * r),
                1e-14
            )?;
            ensure_abs!(
                "R(integrate_body) = R exp(ω dt)",
                quat::to_matrix(&qb),
                (r * so3::exp(&(w * dt))),
                1e-14
            )?;
            // A world rate is the rotated body rate: ω_world = R ω_body.
            let qw2 = quat::integrate_world(&q, &(r * w), dt);
            ensure_quat!("world(R ω) = body(ω)", qw2, qb, 1e-14)?;
            // The step keeps the sign continuous (no jump to −q).
            let c = quat::to_wxyz(&q);
            let n = quat::to_wxyz(&qw);
            let dot: f64 = (0..4).map(|i| c[i] * n[i]).sum();
            ensure_le("no sign flip", -dot, 0.0)
        },
    );
}

#[test]
fn ten_thousand_steps_keep_unit_norm_and_match_exp() {
    const STEPS: usize = 10_000;
    check(
        "quat_10k",
        (unit_quat(), vec3(3.0), 1e-4..1e-2f64),
        |(q0, w, dt)| {
            let r0 = quat::to_matrix(&q0);
            let mut qw = q0;
            let mut qb = q0;
            for _ in 0..STEPS {
                qw = quat::integrate_world(&qw, &w, dt);
                qb = quat::integrate_body(&qb, &w, dt);
                ensure_abs!(
                    "unit norm over 10⁴ steps (world)",
                    qw.into_inner().norm(),
                    1.0,
                    4.0 * EPS
                )?;
                ensure_abs!(
                    "unit norm over 10⁴ steps (body)",
                    qb.into_inner().norm(),
                    1.0,
                    4.0 * EPS
                )?;
            }
            // Constant ω: the exact solution is exp(ω t) R₀ (world), R₀ exp(ω t) (body).
            let e = so3::exp(&(w * (dt * STEPS as f64)));
            let tol = 1e-11;
            ensure_abs!(
                "world 10⁴ steps = exp(ωt) R₀",
                quat::to_matrix(&qw),
                (e * r0),
                tol
            )?;
            ensure_abs!(
                "body 10⁴ steps = R₀ exp(ωt)",
                quat::to_matrix(&qb),
                (r0 * e),
                tol
            )
        },
    );
}

#[test]
fn from_wxyz_normalises_valid_input() {
    let comps = (-1e3..1e3f64, -1e3..1e3f64, -1e3..1e3f64, -1e3..1e3f64)
        .prop_filter("not too short", |(w, x, y, z)| {
            w.abs() + x.abs() + y.abs() + z.abs() > 1e-3
        });
    check("from_wxyz_ok", (comps, -8i32..200), |((w, x, y, z), e)| {
        // Scales 10^e up to 1e200, far beyond where a naive norm overflows; down
        // to 1e-8, keeping the norm above MIN_QUATERNION_NORM.
        let s = 10f64.powi(e);
        let raw = [w * s, x * s, y * s, z * s];
        let q = quat::from_wxyz(&raw).map_err(|e| TestCaseError::fail(e.to_string()))?;
        ensure_abs!("unit norm", q.into_inner().norm(), 1.0, 4.0 * EPS)?;
        let n = (w * w + x * x + y * y + z * z).sqrt();
        let expect = [w / n, x / n, y / n, z / n];
        let got = quat::to_wxyz(&q);
        ensure_abs!(
            "same direction and sign",
            Vector4::from(got),
            Vector4::from(expect),
            8.0 * EPS
        )
    });
}

#[test]
fn from_wxyz_rejects_zero_and_non_finite() {
    match quat::from_wxyz(&[0.0; 4]) {
        Err(SpatialError::ZeroQuaternion { norm, .. }) => assert_eq!(norm, 0.0),
        other => panic!("zero quaternion accepted: {other:?}"),
    }
    let tiny = quat::from_wxyz(&[1e-13, 0.0, 0.0, 0.0]);
    assert!(
        matches!(tiny, Err(SpatialError::ZeroQuaternion { .. })),
        "{tiny:?}"
    );
    let msg = quat::from_wxyz(&[0.0; 4]).unwrap_err().to_string();
    assert!(
        msg.contains("norm") && msg.contains("[0.0, 0.0, 0.0, 0.0]"),
        "{msg}"
    );

    let bad = prop_oneof![Just(f64::NAN), Just(f64::INFINITY), Just(f64::NEG_INFINITY)];
    check(
        "from_wxyz_nonfinite",
        (unit_quat(), 0usize..4, bad),
        |(q, k, b)| {
            let mut raw = quat::to_wxyz(&q);
            raw[k] = b;
            match quat::from_wxyz(&raw) {
                Err(SpatialError::NonFiniteQuaternion { index, .. }) if index == k => {
                    let msg = quat::from_wxyz(&raw).unwrap_err().to_string();
                    if msg.contains("non-finite") && msg.contains(&format!("index {k}")) {
                        Ok(())
                    } else {
                        Err(TestCaseError::fail(format!("unhelpful message: {msg}")))
                    }
                }
                other => Err(TestCaseError::fail(format!(
                    "expected NonFiniteQuaternion at {k}, got {other:?}"
                ))),
            }
        },
    );
}

#[test]
fn canonical_picks_non_negative_w() {
    check("canonical", unit_quat(), |q| {
        let c = quat::canonical(&q);
        ensure_le("w ≥ 0", -c.w, 0.0)?;
        ensure_abs!(
            "same rotation",
            quat::to_matrix(&c),
            quat::to_matrix(&q),
            0.0
        )
    });
    // w = 0 exactly: the first non-zero component is made positive.
    let q = quat::from_wxyz(&[0.0, -0.6, 0.8, 0.0]).expect("valid input");
    assert_eq!(quat::to_wxyz(&quat::canonical(&q)), [0.0, 0.6, -0.8, 0.0]);
}
