//! Metrics and profiles against hand-computed values: eq. 31 energy index, eq. 9 integrand and the trapezoidal rule, end-effector errors, quintic/cubic boundary conditions and derivative consistency.

use ffsm_planner::file::Profile;
use ffsm_planner::metrics::{cost_integrand, ee_error, energy_index, peak_abs, trapezoid};
use ffsm_planner::trajectory::{JointTrajectory, PolynomialMove};
use ffsm_spatial::{Transform, Vec3, so3};
use nalgebra::DVector;

#[test]
fn trapezoid_is_exact_on_linear_functions_and_second_order_otherwise() {
    let h = 0.01;
    let lin: Vec<f64> = (0..=100).map(|k| 3.0 + 2.0 * k as f64 * h).collect();
    assert!((trapezoid(&lin, h) - (3.0 + 1.0)).abs() < 1e-12); // ∫₀¹ 3 + 2t = 4
    let quad: Vec<f64> = (0..=100).map(|k| (k as f64 * h).powi(2)).collect();
    // Trapezoid error for t² on [0,1]: h²/6 exactly.
    assert!((trapezoid(&quad, h) - (1.0 / 3.0 + h * h / 6.0)).abs() < 1e-14);
}

#[test]
fn energy_index_matches_the_hand_integral() {
    // One joint with q̇ = t, τ = 2; a second with q̇ = 1, τ = −3 t: E = ∫₀¹ 4t² + 9t² dt = 13/3
    // (trapezoid adds 13 h²/6).
    let h = 0.001;
    let qd: Vec<DVector<f64>> = (0..=1000)
        .map(|k| DVector::from_vec(vec![k as f64 * h, 1.0]))
        .collect();
    let tau: Vec<DVector<f64>> = (0..=1000)
        .map(|k| DVector::from_vec(vec![2.0, -3.0 * k as f64 * h]))
        .collect();
    let e = energy_index(&qd, &tau, h, 1000);
    assert!(
        (e - (13.0 / 3.0 + 13.0 * h * h / 6.0)).abs() < 1e-12,
        "E = {e}"
    );
    // Only up to t = 0.5: 13/24 + 13 h²/12.
    let e_half = energy_index(&qd, &tau, h, 500);
    assert!(
        (e_half - (13.0 / 24.0 + 13.0 * h * h / 12.0)).abs() < 1e-12,
        "E = {e_half}"
    );
    assert_eq!(peak_abs(&tau), (3.0, 1000, 1));
}

#[test]
fn cost_integrand_matches_the_hand_value() {
    // eᵀQe = 3·1 + 4·4 = 19; uᵀRu = 0.5·4 = 2; ẋ_bᵀSẋ_b = 1·1 + 2·1 = 3.
    let v = cost_integrand(
        &[1.0, 2.0],
        &[3.0, 4.0],
        &[2.0],
        &[0.5],
        &[1.0, 0.0, 0.0, 0.0, 0.0, 1.0],
        &[1.0, 1.0, 1.0, 1.0, 1.0, 2.0],
    );
    assert_eq!(v, 24.0);
}

#[test]
fn ee_error_is_position_difference_and_rotation_vector() {
    let d = Transform::new(so3::rot_x(0.3), Vec3::new(1.0, 2.0, 3.0));
    let a = Transform::new(so3::rot_x(0.3) * so3::rot_z(0.1), Vec3::new(1.5, 2.0, 2.0));
    let (dp, rv) = ee_error(&d, &a);
    assert!((dp - Vec3::new(-0.5, 0.0, 1.0)).norm() < 1e-15);
    assert!((rv - Vec3::new(0.0, 0.0, 0.1)).norm() < 1e-14);
}

#[test]
fn profiles_meet_their_boundary_conditions_and_derivatives_are_consistent() {
    for p in [Profile::Linear, Profile::Cubic, Profile::Quintic] {
        assert_eq!(p.eval(0.0).0, 0.0);
        assert_eq!(p.eval(1.0).0, 1.0);
        let eps = 1e-6;
        for i in 1..100 {
            let t = i as f64 / 100.0;
            let (s0, v0, a0) = p.eval(t);
            let (sp, vp, _) = p.eval(t + eps);
            let (sm, vm, _) = p.eval(t - eps);
            assert!(
                ((sp - sm) / (2.0 * eps) - v0).abs() < 1e-7,
                "{p:?} velocity at {t}"
            );
            assert!(
                ((vp - vm) / (2.0 * eps) - a0).abs() < 1e-6,
                "{p:?} acceleration at {t}"
            );
            assert!((0.0..=1.0).contains(&s0) || p == Profile::Linear);
            assert!(v0.abs() <= p.peak_rate() + 1e-12);
        }
    }
    // Zero boundary velocity (cubic, quintic) and acceleration (quintic), just inside [0, 1].
    let e = 1e-9;
    for p in [Profile::Cubic, Profile::Quintic] {
        assert!(p.eval(e).1.abs() < 1e-8 && p.eval(1.0 - e).1.abs() < 1e-8);
    }
    assert!(
        Profile::Quintic.eval(e).2.abs() < 1e-7 && Profile::Quintic.eval(1.0 - e).2.abs() < 1e-7
    );
    assert!((Profile::Quintic.eval(0.5).1 - 1.875).abs() < 1e-15);
}

#[test]
fn polynomial_move_hits_both_configurations() {
    let mv = PolynomialMove {
        q0: vec![0.1, -0.2],
        q1: vec![1.1, 0.3],
        t0: 2.0,
        duration: 10.0,
        profile: Profile::Quintic,
    };
    let (mut q, mut qd, mut qdd) = (vec![0.0; 2], vec![0.0; 2], vec![0.0; 2]);
    mv.sample(2.0, &mut q, &mut qd, &mut qdd);
    assert_eq!(
        (q.clone(), qd.clone(), qdd.clone()),
        (vec![0.1, -0.2], vec![0.0; 2], vec![0.0; 2])
    );
    mv.sample(12.0, &mut q, &mut qd, &mut qdd);
    assert!((q[0] - 1.1).abs() < 1e-15 && (q[1] - 0.3).abs() < 1e-15);
    mv.sample(7.0, &mut q, &mut qd, &mut qdd);
    // Midpoint: half way, peak rate 1.875·Δq/T, zero acceleration.
    assert!((q[0] - 0.6).abs() < 1e-15);
    assert!((qd[0] - 1.875 * 1.0 / 10.0).abs() < 1e-15);
    assert!(qdd[0].abs() < 1e-15);
}
