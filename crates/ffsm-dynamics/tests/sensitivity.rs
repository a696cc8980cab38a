//! The reduced RKMK4 step's Jacobians against central finite differences of whole steps, on random trees and on ffsm7 with its payload; the step with its Jacobian lands on the same state as the plain step.

mod common;

use common::{State, ffsm7, model_and_state, rotate, run, state};
use ffsm_dynamics::*;
use ffsm_spatial::{Vec3, quat, so3};
use nalgebra::{DMatrix, DVector};
use proptest::prelude::*;
use proptest::test_runner::TestCaseError;

/// Largest entry error relative to the largest entry of either matrix.
fn rel_err(a: &DMatrix<f64>, b: &DMatrix<f64>) -> f64 {
    let scale = a.amax().max(b.amax());
    if scale == 0.0 {
        0.0
    } else {
        (a - b).amax() / scale
    }
}

fn reduced_state(m: &Model, s: &State) -> ReducedState {
    let mut d = Data::new(m);
    let f = FloatingState::zero_momentum(m, &mut d, &s.pose, &s.q, &s.qd).unwrap();
    ReducedState {
        base_position: f.base_position,
        base_orientation: f.base_orientation,
        q: f.q,
        qd: f.qd,
    }
}

/// The state moved along the tangent `[δp; δθ; δq; δq̇]` (left perturbation of the base pose).
fn moved(x: &ReducedState, dx: &DVector<f64>) -> ReducedState {
    let n = x.q.len();
    let mut y = x.clone();
    y.base_position += Vec3::new(dx[0], dx[1], dx[2]);
    y.base_orientation =
        quat::integrate_world(&x.base_orientation, &Vec3::new(dx[3], dx[4], dx[5]), 1.0);
    for i in 0..n {
        y.q[i] += dx[6 + i];
        y.qd[i] += dx[6 + n + i];
    }
    y
}

/// `y ⊖ x` in the same tangent.
fn minus(y: &ReducedState, x: &ReducedState) -> DVector<f64> {
    let n = x.q.len();
    let mut v = DVector::zeros(6 + 2 * n);
    v.rows_mut(0, 3)
        .copy_from(&(y.base_position - x.base_position));
    let dr =
        quat::to_matrix(&y.base_orientation) * quat::to_matrix(&x.base_orientation).transpose();
    v.rows_mut(3, 3).copy_from(&so3::log(&dr));
    v.rows_mut(6, n).copy_from(&(&y.q - &x.q));
    v.rows_mut(6 + n, n).copy_from(&(&y.qd - &x.qd));
    v
}

fn check_step(m: &Model, s: &State, dt: f64) -> Result<(), TestCaseError> {
    let n = m.nq();
    let nx = 6 + 2 * n;
    let x0 = reduced_state(m, s);
    let tau = s.tau.clone();
    let mut sim = ReducedSimulator::new(m);
    let mut jac = StepJacobian::new(m);
    let mut x1 = x0.clone();
    sim.step_with_jacobian(m, &mut x1, &tau, dt, &mut jac)
        .unwrap();
    let mut plain = x0.clone();
    ReducedSimulator::new(m)
        .step(m, &mut plain, &tau, dt)
        .unwrap();
    prop_assert_eq!(&plain, &x1, "step_with_jacobian moved to another state");

    let mut w = ReducedSimulator::new(m);
    let mut after = |x: ReducedState, t: &[f64]| {
        let mut y = x;
        w.step(m, &mut y, t, dt).unwrap();
        minus(&y, &x1)
    };
    // fourth-order central differences; the torque step is larger (a torque moves the state by
    // far less per unit than a state perturbation does, so a small step would drown in rounding)
    let fd4 = |h: f64, f: &mut dyn FnMut(f64) -> DVector<f64>| {
        (8.0 * (f(h) - f(-h)) - (f(2.0 * h) - f(-2.0 * h))) / (12.0 * h)
    };
    let mut fd_x = DMatrix::zeros(nx, nx);
    for c in 0..nx {
        let col = fd4(1e-4, &mut |e| {
            let mut dx = DVector::zeros(nx);
            dx[c] = e;
            after(moved(&x0, &dx), &tau)
        });
        fd_x.set_column(c, &col);
    }
    let mut fd_t = DMatrix::zeros(nx, n);
    for c in 0..n {
        let col = fd4(1.0, &mut |e| {
            let mut t = tau.clone();
            t[c] += e;
            after(x0.clone(), &t)
        });
        fd_t.set_column(c, &col);
    }
    let (ex, et) = (rel_err(&jac.dstate, &fd_x), rel_err(&jac.dtau, &fd_t));
    prop_assert!(
        ex <= 1e-6,
        "∂x₁/∂x₀: relative error {ex:e}\n{}\n{fd_x}\n{}",
        jac.dstate,
        &jac.dstate - &fd_x
    );
    prop_assert!(
        et <= 1e-6,
        "∂x₁/∂τ: relative error {et:e}\n{}\n{fd_t}",
        jac.dtau
    );
    Ok(())
}

#[test]
fn step_jacobians_match_finite_differences_on_random_trees() {
    run("step_jacobian", 24, model_and_state(1..=8), |(m, s)| {
        check_step(&m, &s, 0.05)
    });
}

#[test]
fn step_jacobians_match_finite_differences_on_ffsm7_with_payload() {
    let m = ffsm7();
    run("ffsm7_step_jacobian", 6, state(m.nq()), |s| {
        check_step(&m, &s, 0.1)
    });
}

#[test]
fn a_jacobian_for_another_model_is_refused() {
    let m = ffsm7();
    let root = concat!(env!("CARGO_MANIFEST_DIR"), "/../../robots/");
    let other = Model::from_urdf_file(format!("{root}sat6.urdf")).unwrap();
    let mut jac = StepJacobian::new(&other);
    let n = m.nq();
    let s = State {
        pose: ffsm_spatial::Transform::new(
            rotate(&Vec3::new(0.1, 0.2, 0.3), &ffsm_spatial::Mat3::identity()),
            Vec3::zeros(),
        ),
        twist: ffsm_spatial::Motion::zero(),
        q: vec![0.1; n],
        qd: vec![0.01; n],
        qdd: vec![0.0; n],
        acc: ffsm_spatial::Motion::zero(),
        tau: vec![0.0; n],
    };
    let mut x = reduced_state(&m, &s);
    let err = ReducedSimulator::new(&m)
        .step_with_jacobian(&m, &mut x, &s.tau, 0.1, &mut jac)
        .unwrap_err();
    assert!(
        matches!(err, DynamicsError::DataModelMismatch { .. }),
        "{err}"
    );
}
