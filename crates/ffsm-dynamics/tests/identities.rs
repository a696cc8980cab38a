//! Property tests on random kinematic trees and on the paper's ffsm7 arm with payload: CRBA/RNEA/ABA consistency, symmetry and definiteness, invariances, Jacobians against finite differences, energy and momentum identities, and the Coriolis matrices' skew-symmetry.

mod common;

use approx::abs_diff_eq;
use common::{State, ffsm7, log, model_and_state, rotate, run, state};
use ffsm_dynamics::*;
use ffsm_spatial::{Force, Mat3, Motion, Transform, Vec3};
use nalgebra::{DMatrix, DVector, Matrix6, SymmetricEigen, Vector6};
use proptest::prelude::*;
use proptest::test_runner::TestCaseError;

fn full_h(d: &Data, n: usize) -> DMatrix<f64> {
    let mut h = DMatrix::zeros(n + 6, n + 6);
    h.view_mut((0, 0), (6, 6)).copy_from(&d.ff.h_b);
    h.view_mut((0, 6), (6, n)).copy_from(&d.ff.h_bm);
    h.view_mut((6, 0), (n, 6)).copy_from(&d.ff.h_bm.transpose());
    h.view_mut((6, 6), (n, n)).copy_from(&d.ff.h_m);
    h
}

fn nu(s: &State) -> DVector<f64> {
    let mut v = DVector::zeros(s.q.len() + 6);
    v.rows_mut(0, 6).copy_from(&s.twist.to_vector());
    v.rows_mut(6, s.q.len())
        .copy_from(&DVector::from_column_slice(&s.qd));
    v
}

const NS: std::ops::RangeInclusive<usize> = 1..=12;

fn check_h_and_h_star_symmetric_positive_definite(
    m: &Model,
    s: &State,
) -> Result<(), TestCaseError> {
    let (m, s) = (m.clone(), s.clone());
    let n = m.nq();
    let mut d = Data::new(&m);
    crba(&m, &mut d, &s.pose, &s.q).unwrap();
    let h = full_h(&d, n);
    prop_assert!(
        abs_diff_eq!(h, h.transpose(), epsilon = 1e-12 * h.amax()),
        "H asymmetric: {h}"
    );
    let eig = SymmetricEigen::new(h.clone()).eigenvalues;
    prop_assert!(eig.min() > 0.0, "H not PD: min eig {}", eig.min());
    free_floating_terms(&m, &mut d, &s.pose, &s.q, &s.qd, m.frames().len() - 1).unwrap();
    let hs = &d.ff.h_star;
    prop_assert!(abs_diff_eq!(
        *hs,
        hs.transpose(),
        epsilon = 1e-12 * hs.amax()
    ));
    let es = SymmetricEigen::new(hs.clone()).eigenvalues;
    prop_assert!(es.min() > 0.0, "H* not PD: {}", es.min());
    Ok(())
}

#[test]
fn h_and_h_star_symmetric_positive_definite() {
    run("h_spd", 64, model_and_state(NS), |(m, s)| {
        check_h_and_h_star_symmetric_positive_definite(&m, &s)
    });
}

#[test]
fn ffsm7_h_and_h_star_symmetric_positive_definite() {
    let m = ffsm7();
    run("ffsm7_h_spd", 16, state(7), |s| {
        check_h_and_h_star_symmetric_positive_definite(&m, &s)
    });
}

fn check_crba_columns_equal_rnea_unit_accelerations_minus_bias(
    m: &Model,
    s: &State,
) -> Result<(), TestCaseError> {
    let (m, s) = (m.clone(), s.clone());
    let n = m.nq();
    let mut d = Data::new(&m);
    crba(&m, &mut d, &s.pose, &s.q).unwrap();
    let h = full_h(&d, n);
    let zero = vec![0.0; n];
    rnea(
        &m,
        &mut d,
        &s.pose,
        &s.q,
        &s.twist,
        &s.qd,
        &Motion::zero(),
        &zero,
    )
    .unwrap();
    let mut bias = DVector::zeros(n + 6);
    bias.rows_mut(0, 6).copy_from(&d.base_wrench.to_vector());
    bias.rows_mut(6, n).copy_from(&d.tau);
    // nonlinear_effects must equal RNEA at zero acceleration.
    nonlinear_effects(&m, &mut d, &s.pose, &s.q, &s.twist, &s.qd).unwrap();
    prop_assert!(abs_diff_eq!(
        d.ff.c_b,
        Vector6::from_iterator(bias.rows(0, 6).iter().copied()),
        epsilon = 1e-12 * (1.0 + bias.amax())
    ));
    let scale = 1e-10 * (1.0 + h.amax() + bias.amax());
    for k in 0..n + 6 {
        let mut acc = Vector6::zeros();
        let mut qdd = vec![0.0; n];
        if k < 6 {
            acc[k] = 1.0;
        } else {
            qdd[k - 6] = 1.0;
        }
        rnea(
            &m,
            &mut d,
            &s.pose,
            &s.q,
            &s.twist,
            &s.qd,
            &Motion::from_vector(&acc),
            &qdd,
        )
        .unwrap();
        let mut col = DVector::zeros(n + 6);
        col.rows_mut(0, 6).copy_from(&d.base_wrench.to_vector());
        col.rows_mut(6, n).copy_from(&d.tau);
        prop_assert!(
            abs_diff_eq!(col - &bias, h.column(k).into_owned(), epsilon = scale),
            "column {k}"
        );
    }
    Ok(())
}

#[test]
fn crba_columns_equal_rnea_unit_accelerations_minus_bias() {
    run("crba_rnea", 48, model_and_state(NS), |(m, s)| {
        check_crba_columns_equal_rnea_unit_accelerations_minus_bias(&m, &s)
    });
}

#[test]
fn ffsm7_crba_columns_equal_rnea_unit_accelerations_minus_bias() {
    let m = ffsm7();
    run("ffsm7_crba_rnea", 12, state(7), |s| {
        check_crba_columns_equal_rnea_unit_accelerations_minus_bias(&m, &s)
    });
}

fn check_aba_inverts_rnea(m: &Model, s: &State) -> Result<(), TestCaseError> {
    let (m, s) = (m.clone(), s.clone());
    let mut d = Data::new(&m);
    rnea(&m, &mut d, &s.pose, &s.q, &s.twist, &s.qd, &s.acc, &s.qdd).unwrap();
    let fb = d.base_wrench;
    let tau = d.tau.clone();
    aba(
        &m,
        &mut d,
        &s.pose,
        &s.q,
        &s.twist,
        &s.qd,
        tau.as_slice(),
        &fb,
    )
    .unwrap();
    prop_assert!(
        abs_diff_eq!(d.base_acc.to_vector(), s.acc.to_vector(), epsilon = 1e-8),
        "ABA∘RNEA base acceleration"
    );
    prop_assert!(
        abs_diff_eq!(d.qdd, DVector::from_column_slice(&s.qdd), epsilon = 1e-8),
        "ABA∘RNEA joint acceleration"
    );
    // and RNEA∘ABA on random torques with zero base wrench
    aba(
        &m,
        &mut d,
        &s.pose,
        &s.q,
        &s.twist,
        &s.qd,
        &s.tau,
        &Force::zero(),
    )
    .unwrap();
    let acc = d.base_acc;
    let qdd = d.qdd.clone();
    rnea(
        &m,
        &mut d,
        &s.pose,
        &s.q,
        &s.twist,
        &s.qd,
        &acc,
        qdd.as_slice(),
    )
    .unwrap();
    // force scale: |τ| + |H| (|ẍ_b| + |q̈|) + |c|
    let (fb_out, tau_out) = (d.base_wrench, d.tau.clone());
    crba(&m, &mut d, &s.pose, &s.q).unwrap();
    let hmax = full_h(&d, m.nq()).amax();
    nonlinear_effects(&m, &mut d, &s.pose, &s.q, &s.twist, &s.qd).unwrap();
    let fscale = 1.0
        + s.tau.iter().fold(0.0f64, |a, t| a.max(t.abs()))
        + hmax * (acc.to_vector().amax() + qdd.amax())
        + d.ff.c_b.amax()
        + d.ff.c_m.amax();
    prop_assert!(
        abs_diff_eq!(
            fb_out.to_vector(),
            Vector6::zeros(),
            epsilon = 1e-11 * fscale
        ),
        "F_b residual"
    );
    prop_assert!(
        abs_diff_eq!(
            tau_out,
            DVector::from_column_slice(&s.tau),
            epsilon = 1e-11 * fscale
        ),
        "τ residual"
    );
    Ok(())
}

#[test]
fn aba_inverts_rnea() {
    run("aba_rnea", 64, model_and_state(NS), |(m, s)| {
        check_aba_inverts_rnea(&m, &s)
    });
}

#[test]
fn ffsm7_aba_inverts_rnea() {
    let m = ffsm7();
    run("ffsm7_aba_rnea", 16, state(7), |s| {
        check_aba_inverts_rnea(&m, &s)
    });
}

fn check_free_floating_terms_match_the_separate_algorithms(
    m: &Model,
    s: &State,
) -> Result<(), TestCaseError> {
    let (m, s) = (m.clone(), s.clone());
    let n = m.nq();
    let ee = m.frames().len() - 1;
    let mut d = Data::new(&m);
    free_floating_terms(&m, &mut d, &s.pose, &s.q, &s.qd, ee).unwrap();
    let ff = d.ff.clone();
    let mut d2 = Data::new(&m);
    crba(&m, &mut d2, &s.pose, &s.q).unwrap();
    let sc = 1e-11 * (1.0 + ff.h_b.amax());
    prop_assert!(abs_diff_eq!(ff.h_b, d2.ff.h_b, epsilon = sc));
    prop_assert!(abs_diff_eq!(ff.h_bm, d2.ff.h_bm, epsilon = sc));
    prop_assert!(abs_diff_eq!(ff.h_m, d2.ff.h_m, epsilon = sc));
    nonlinear_effects(&m, &mut d2, &s.pose, &s.q, &ff.base_twist, &s.qd).unwrap();
    let cs = 1e-10 * (1.0 + ff.c_b.amax() + ff.c_m.amax());
    prop_assert!(abs_diff_eq!(ff.c_b, d2.ff.c_b, epsilon = cs));
    prop_assert!(abs_diff_eq!(ff.c_m, d2.ff.c_m, epsilon = cs));
    // paper eq. 4-5 recomputed with a dense inverse
    let hb_inv = ff.h_b.try_inverse().unwrap();
    let hb_inv_d = DMatrix::from_iterator(6, 6, hb_inv.iter().cloned());
    let jbm = -&hb_inv_d * &ff.h_bm;
    prop_assert!(abs_diff_eq!(
        jbm,
        ff.j_bm,
        epsilon = 1e-9 * (1.0 + jbm.amax())
    ));
    let hstar = &ff.h_m - ff.h_bm.transpose() * &hb_inv_d * &ff.h_bm;
    prop_assert!(abs_diff_eq!(
        hstar,
        ff.h_star,
        epsilon = 1e-9 * (1.0 + hstar.amax())
    ));
    let cb = DVector::from_column_slice(ff.c_b.as_slice());
    let cstar = &ff.c_m - ff.h_bm.transpose() * &hb_inv_d * cb;
    prop_assert!(abs_diff_eq!(
        cstar,
        ff.c_star,
        epsilon = 1e-9 * (1.0 + cstar.amax())
    ));
    let jb = DMatrix::from_iterator(6, 6, ff.j_b.iter().cloned());
    let jf = &ff.j_m + &jb * &ff.j_bm;
    prop_assert!(abs_diff_eq!(
        jf,
        ff.j_float,
        epsilon = 1e-12 * (1.0 + jf.amax())
    ));
    // base twist = J_bm q̇, end-effector twist = J_float q̇
    let qd = DVector::from_column_slice(&s.qd);
    let xb = &ff.j_bm * &qd;
    prop_assert!(abs_diff_eq!(
        ff.base_twist.to_vector(),
        Vector6::from_iterator(xb.iter().copied()),
        epsilon = 1e-12 * (1.0 + xb.amax())
    ));
    let xe = &ff.j_float * &qd;
    prop_assert!(abs_diff_eq!(
        ff.ee_twist.to_vector(),
        Vector6::from_iterator(xe.iter().copied()),
        epsilon = 1e-10 * (1.0 + xe.amax())
    ));
    // Jacobians and pose against the standalone frame functions
    forward_kinematics(&m, &mut d2, &s.pose, &s.q).unwrap();
    let mut jb2 = Matrix6::zeros();
    let mut jm2 = DMatrix::zeros(6, n);
    frame_jacobian(&m, &d2, ee, &mut jb2, &mut jm2).unwrap();
    prop_assert!(abs_diff_eq!(jb2, ff.j_b, epsilon = 1e-12));
    prop_assert!(abs_diff_eq!(jm2, ff.j_m, epsilon = 1e-12));
    let pe = d2.frame_pose(ee).unwrap();
    prop_assert!(abs_diff_eq!(pe.trans, ff.ee_pose.trans, epsilon = 1e-12));
    prop_assert!(abs_diff_eq!(pe.rot, ff.ee_pose.rot, epsilon = 1e-12));
    // zero momentum
    let msc = ff.h_b.amax() * (1.0 + xb.amax());
    prop_assert!(abs_diff_eq!(
        ff.momentum.to_vector(),
        Vector6::zeros(),
        epsilon = 1e-12 * msc * (1.0 + s.pose.trans.norm())
    ));
    let com = center_of_mass(&m, &mut d2, &s.pose, &s.q).unwrap();
    prop_assert!(abs_diff_eq!(
        com,
        ff.com,
        epsilon = 1e-12 * (1.0 + com.amax())
    ));
    Ok(())
}

#[test]
fn free_floating_terms_match_the_separate_algorithms() {
    run("ff_parts", 64, model_and_state(NS), |(m, s)| {
        check_free_floating_terms_match_the_separate_algorithms(&m, &s)
    });
}

#[test]
fn ffsm7_free_floating_terms_match_the_separate_algorithms() {
    let m = ffsm7();
    run("ffsm7_ff_parts", 16, state(7), |s| {
        check_free_floating_terms_match_the_separate_algorithms(&m, &s)
    });
}

fn check_invariance(m: &Model, s: &State, pose2: &Transform) -> Result<(), TestCaseError> {
    let (m, s, pose2) = (m.clone(), s.clone(), *pose2);
    let ee = m.frames().len() - 1;
    let mut d = Data::new(&m);
    free_floating_terms(&m, &mut d, &s.pose, &s.q, &s.qd, ee).unwrap();
    let a = d.ff.clone();
    free_floating_terms(&m, &mut d, &pose2, &s.q, &s.qd, ee).unwrap();
    let b = &d.ff;
    prop_assert!(abs_diff_eq!(
        a.h_star,
        b.h_star,
        epsilon = 1e-10 * (1.0 + a.h_star.amax())
    ));
    prop_assert!(abs_diff_eq!(
        a.c_star,
        b.c_star,
        epsilon = 1e-9 * (1.0 + a.c_star.amax())
    ));
    // J_float is expressed in Σ_I: it rotates with the base, R̄₂ R̄₁ᵀ.
    let rel: Mat3 = pose2.rot * s.pose.rot.transpose();
    let mut rb = DMatrix::zeros(6, 6);
    rb.view_mut((0, 0), (3, 3)).copy_from(&rel);
    rb.view_mut((3, 3), (3, 3)).copy_from(&rel);
    let jf = &rb * &a.j_float;
    prop_assert!(abs_diff_eq!(
        jf,
        b.j_float,
        epsilon = 1e-10 * (1.0 + jf.amax())
    ));
    prop_assert!(abs_diff_eq!(
        a.kinetic_energy,
        b.kinetic_energy,
        epsilon = 1e-10 * (1.0 + a.kinetic_energy)
    ));
    Ok(())
}

#[test]
fn reduced_terms_are_invariant_to_the_base_pose() {
    let strat = model_and_state(NS)
        .prop_flat_map(|(m, s)| (Just(m), Just(s), state(0).prop_map(|t| t.pose)));
    run("invariance", 64, strat, |(m, s, p2)| {
        check_invariance(&m, &s, &p2)
    });
}

#[test]
fn ffsm7_reduced_terms_are_invariant_to_the_base_pose() {
    let m = ffsm7();
    let strat = (state(7), state(0).prop_map(|t| t.pose));
    run("ffsm7_invariance", 16, strat, |(s, p2)| {
        check_invariance(&m, &s, &p2)
    });
}

/// Frame pose after moving the base by the twist `x` (Σ_I) and the joints by `dq`, all times `h`.
fn moved_pose(s: &State, x: &Vector6<f64>, dq: &[f64], h: f64) -> (Transform, Vec<f64>) {
    let lin = Vec3::new(x[0], x[1], x[2]) * h;
    let ang = Vec3::new(x[3], x[4], x[5]) * h;
    let pose = Transform::new(rotate(&ang, &s.pose.rot), s.pose.trans + lin);
    let q = s.q.iter().zip(dq).map(|(a, b)| a + b * h).collect();
    (pose, q)
}

fn check_jacobians_match_finite_differences_of_forward_kinematics(
    m: &Model,
    s: &State,
) -> Result<(), TestCaseError> {
    let (m, s) = (m.clone(), s.clone());
    let n = m.nq();
    let ee = m.frames().len() - 1;
    let mut d = Data::new(&m);
    forward_kinematics(&m, &mut d, &s.pose, &s.q).unwrap();
    let mut jb = Matrix6::zeros();
    let mut jm = DMatrix::zeros(6, n);
    frame_jacobian(&m, &d, ee, &mut jb, &mut jm).unwrap();
    let h = 1e-6;
    for k in 0..n + 6 {
        let mut x = Vector6::zeros();
        let mut dq = vec![0.0; n];
        if k < 6 {
            x[k] = 1.0;
        } else {
            dq[k - 6] = 1.0;
        }
        let (p1, q1) = moved_pose(&s, &x, &dq, h);
        let (p0, q0) = moved_pose(&s, &x, &dq, -h);
        forward_kinematics(&m, &mut d, &p1, &q1).unwrap();
        let f1 = *d.frame_pose(ee).unwrap();
        forward_kinematics(&m, &mut d, &p0, &q0).unwrap();
        let f0 = *d.frame_pose(ee).unwrap();
        let v = (f1.trans - f0.trans) / (2.0 * h);
        let w = log(&(f1.rot * f0.rot.transpose())) / (2.0 * h);
        let col = if k < 6 {
            jb.column(k).into_owned()
        } else {
            Vector6::from_iterator(jm.column(k - 6).iter().cloned())
        };
        let fd = Vector6::new(v.x, v.y, v.z, w.x, w.y, w.z);
        prop_assert!(
            abs_diff_eq!(fd, col, epsilon = 1e-6 * (1.0 + col.amax())),
            "column {k}: {fd} vs {col}"
        );
    }
    // forward_velocity's frame twist equals J_b ẋ_b + J_m q̇ (paper eq. 3)
    forward_velocity(&m, &mut d, &s.pose, &s.q, &s.twist, &s.qd).unwrap();
    let tw = frame_twist(&m, &d, ee).unwrap().to_vector();
    let qd = DVector::from_column_slice(&s.qd);
    let jq = &jm * &qd;
    let pred = jb * s.twist.to_vector() + Vector6::from_iterator(jq.iter().cloned());
    prop_assert!(abs_diff_eq!(
        tw,
        pred,
        epsilon = 1e-11 * (1.0 + pred.amax())
    ));
    // body Jacobian of the frame's body vs its twist
    let b = m.frames()[ee].body;
    body_jacobian(&m, &d, b, &mut jb, &mut jm).unwrap();
    let jq = &jm * &qd;
    let pred = jb * s.twist.to_vector() + Vector6::from_iterator(jq.iter().cloned());
    let tb = d.body_twist(b).unwrap().to_vector();
    prop_assert!(abs_diff_eq!(
        tb,
        pred,
        epsilon = 1e-11 * (1.0 + pred.amax())
    ));
    Ok(())
}

#[test]
fn jacobians_match_finite_differences_of_forward_kinematics() {
    run("jacobian_fd", 48, model_and_state(NS), |(m, s)| {
        check_jacobians_match_finite_differences_of_forward_kinematics(&m, &s)
    });
}

#[test]
fn ffsm7_jacobians_match_finite_differences_of_forward_kinematics() {
    let m = ffsm7();
    run("ffsm7_jacobian_fd", 12, state(7), |s| {
        check_jacobians_match_finite_differences_of_forward_kinematics(&m, &s)
    });
}

fn check_coriolis_matrix_reproduces_the_bias_and_hdot_minus_2c_is_skew(
    m: &Model,
    s: &State,
) -> Result<(), TestCaseError> {
    let (m, s) = (m.clone(), s.clone());
    let n = m.nq();
    let mut d = Data::new(&m);
    coriolis_matrix(&m, &mut d, &s.pose, &s.q, &s.twist, &s.qd).unwrap();
    let c = d.coriolis.clone();
    nonlinear_effects(&m, &mut d, &s.pose, &s.q, &s.twist, &s.qd).unwrap();
    let mut bias = DVector::zeros(n + 6);
    bias.rows_mut(0, 6).copy_from(&d.ff.c_b);
    bias.rows_mut(6, n).copy_from(&d.ff.c_m);
    let cv = &c * nu(&s);
    prop_assert!(
        abs_diff_eq!(cv, bias, epsilon = 1e-10 * (1.0 + bias.amax() + c.amax())),
        "C ν ≠ c"
    );
    // Ḣ by central differences along the motion (H depends on R_b and q).
    let h = 1e-5;
    let x = s.twist.to_vector();
    let (p1, q1) = moved_pose(&s, &x, &s.qd, h);
    let (p0, q0) = moved_pose(&s, &x, &s.qd, -h);
    crba(&m, &mut d, &p1, &q1).unwrap();
    let h1 = full_h(&d, n);
    crba(&m, &mut d, &p0, &q0).unwrap();
    let h0 = full_h(&d, n);
    let hdot = (h1 - h0) / (2.0 * h);
    let sk = &hdot - &c * 2.0;
    prop_assert!(
        abs_diff_eq!(
            sk,
            -sk.transpose(),
            epsilon = 1e-6 * (1.0 + hdot.amax() + c.amax())
        ),
        "Ḣ − 2C not skew"
    );
    Ok(())
}

#[test]
fn coriolis_matrix_reproduces_the_bias_and_hdot_minus_2c_is_skew() {
    run("coriolis_full", 48, model_and_state(NS), |(m, s)| {
        check_coriolis_matrix_reproduces_the_bias_and_hdot_minus_2c_is_skew(&m, &s)
    });
}

#[test]
fn ffsm7_coriolis_matrix_reproduces_the_bias_and_hdot_minus_2c_is_skew() {
    let m = ffsm7();
    run("ffsm7_coriolis_full", 12, state(7), |s| {
        check_coriolis_matrix_reproduces_the_bias_and_hdot_minus_2c_is_skew(&m, &s)
    });
}

fn check_reduced_coriolis_matrix_gives_c_star_and_skew_property(
    m: &Model,
    s: &State,
) -> Result<(), TestCaseError> {
    let (m, s) = (m.clone(), s.clone());
    let mut d = Data::new(&m);
    reduced_coriolis_matrix(&m, &mut d, &s.pose, &s.q, &s.qd).unwrap();
    let cs = d.c_star_matrix.clone();
    let qd = DVector::from_column_slice(&s.qd);
    let cq = &cs * &qd;
    let c_star = d.ff.c_star.clone();
    prop_assert!(
        abs_diff_eq!(
            cq,
            c_star,
            epsilon = 1e-9 * (1.0 + c_star.amax() + cs.amax())
        ),
        "C* q̇ ≠ c*"
    );
    let h = 1e-5;
    let qp: Vec<f64> = s.q.iter().zip(&s.qd).map(|(a, b)| a + b * h).collect();
    let qm: Vec<f64> = s.q.iter().zip(&s.qd).map(|(a, b)| a - b * h).collect();
    free_floating_terms(&m, &mut d, &s.pose, &qp, &s.qd, 0).unwrap();
    let hp = d.ff.h_star.clone();
    free_floating_terms(&m, &mut d, &s.pose, &qm, &s.qd, 0).unwrap();
    let hm = d.ff.h_star.clone();
    let hdot = (hp - hm) / (2.0 * h);
    let sk = &hdot - &cs * 2.0;
    prop_assert!(
        abs_diff_eq!(
            sk,
            -sk.transpose(),
            epsilon = 1e-6 * (1.0 + hdot.amax() + cs.amax())
        ),
        "Ḣ* − 2C* not skew"
    );
    // hence q̇ᵀ c* = ½ q̇ᵀ Ḣ* q̇ (the energy identity of the reduced model)
    let lhs = qd.dot(&c_star);
    let rhs = 0.5 * qd.dot(&(&hdot * &qd));
    prop_assert!(abs_diff_eq!(
        lhs,
        rhs,
        epsilon = 1e-6 * (1.0 + lhs.abs() + rhs.abs())
    ));
    Ok(())
}

#[test]
fn reduced_coriolis_matrix_gives_c_star_and_skew_property() {
    run("coriolis_reduced", 48, model_and_state(NS), |(m, s)| {
        check_reduced_coriolis_matrix_gives_c_star_and_skew_property(&m, &s)
    });
}

#[test]
fn ffsm7_reduced_coriolis_matrix_gives_c_star_and_skew_property() {
    let m = ffsm7();
    run("ffsm7_coriolis_reduced", 12, state(7), |s| {
        check_reduced_coriolis_matrix_gives_c_star_and_skew_property(&m, &s)
    });
}

/// The numbers measured with an independent Pinocchio 4.1 model of the same robot
/// (docs/robot-model.md, "Reference numbers") at q_ini, base at the origin, to the digits given there.
#[test]
fn ffsm7_matches_the_reference_model_at_q_ini() {
    let m = ffsm7();
    let deg = std::f64::consts::PI / 180.0;
    let q: Vec<f64> = [-20.0, 0.0, -10.0, -140.0, 110.0, 155.0, 70.0]
        .iter()
        .map(|d| d * deg)
        .collect();
    let mut d = Data::new(&m);
    let ee = m.frame_index("ee").unwrap();
    free_floating_terms(&m, &mut d, &Transform::identity(), &q, &[0.0; 7], ee).unwrap();
    let p = d.ff.ee_pose.trans;
    assert!(
        abs_diff_eq!(p, Vec3::new(-3.58, -3.18, 2.72), epsilon = 0.005),
        "EE at {p:?}"
    );
    let e = SymmetricEigen::new(d.ff.h_star.clone()).eigenvalues;
    approx::assert_relative_eq!(e.min(), 6.7e2, max_relative = 0.01);
    approx::assert_relative_eq!(e.max(), 1.15e6, max_relative = 0.005);
    let sv = d.ff.j_float.clone().svd(false, false).singular_values;
    eprintln!(
        "q_ini: EE {p:?}; eig(H*) {:.4e} .. {:.4e} (condition {:.4e}); sigma_min(J_float) {:.4}",
        e.min(),
        e.max(),
        e.max() / e.min(),
        sv.min()
    );
    assert!(
        abs_diff_eq!(sv.min(), 0.07, epsilon = 0.005),
        "sigma_min(J_float) {}",
        sv.min()
    );
}
