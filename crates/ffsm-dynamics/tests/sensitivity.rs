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

/// A smooth random joint path on `2K+1` nodes of spacing `h/2`, and a random direction.
fn path(n: usize, k: usize, h: f64, seed: &[f64]) -> (DMatrix<f64>, DMatrix<f64>) {
    let nodes = 2 * k + 1;
    let (mut q, mut qd) = (DMatrix::zeros(n, nodes), DMatrix::zeros(n, nodes));
    for j in 0..n {
        let (a, w, ph) = (seed[j % seed.len()], 1.0 + 0.3 * j as f64, 0.7 * j as f64);
        for i in 0..nodes {
            let t = i as f64 * 0.5 * h;
            q[(j, i)] = a + 0.4 * (w * t + ph).sin();
            qd[(j, i)] = 0.4 * w * (w * t + ph).cos();
        }
    }
    (q, qd)
}

fn check_path(m: &Model, s: &State) -> Result<(), TestCaseError> {
    let n = m.nq();
    let (k, h) = (6usize, 0.1);
    let ee = m.frames().len() - 1;
    let (q, qd) = path(n, k, h, &s.q);
    let mut d = Data::new(m);
    let mut ps = PathSensitivity::new(m, k);
    ps.compute(m, &mut d, &s.pose, h, &q, &qd, ee).unwrap();
    // directions: one per node column pattern, m = 3 of them
    let md = 3;
    let dz: Vec<DMatrix<f64>> = (0..2 * k + 1)
        .map(|i| {
            DMatrix::from_fn(2 * n, md, |r, c| {
                ((r * 7 + c * 3 + i * 5) % 11) as f64 / 11.0 - 0.5
            })
        })
        .collect();
    let dp0 = DMatrix::from_fn(6, md, |r, c| if r == c { 0.3 } else { 0.0 });
    let mut out = vec![DMatrix::zeros(6, md); k + 1];
    ps.propagate(&dz, &dp0, &mut out).unwrap();
    let mut w = PathSensitivity::new(m, k);
    let mut wd = Data::new(m);
    let eh = 1e-4;
    for c in 0..md {
        let mut ee_at = |e: f64| {
            let (mut q2, mut qd2) = (q.clone(), qd.clone());
            for i in 0..2 * k + 1 {
                for j in 0..n {
                    q2[(j, i)] += e * dz[i][(j, c)];
                    qd2[(j, i)] += e * dz[i][(n + j, c)];
                }
            }
            let dpc = dp0.column(c);
            let p0 = ffsm_spatial::Transform::new(
                rotate(&(Vec3::new(dpc[3], dpc[4], dpc[5]) * e), &s.pose.rot),
                s.pose.trans + Vec3::new(dpc[0], dpc[1], dpc[2]) * e,
            );
            w.compute(m, &mut wd, &p0, h, &q2, &qd2, ee).unwrap();
            w.ee_poses.clone()
        };
        let (p1, m1, p2, m2) = (ee_at(eh), ee_at(-eh), ee_at(2.0 * eh), ee_at(-2.0 * eh));
        let mut fd = DMatrix::zeros(6, k + 1);
        let mut an = DMatrix::zeros(6, k + 1);
        for kk in 0..=k {
            let base = &ps.ee_poses[kk];
            let tan = |x: &ffsm_spatial::Transform| {
                let mut v = DVector::zeros(6);
                v.rows_mut(0, 3).copy_from(&(x.trans - base.trans));
                v.rows_mut(3, 3)
                    .copy_from(&so3::log(&(x.rot * base.rot.transpose())));
                v
            };
            let col =
                (8.0 * (tan(&p1[kk]) - tan(&m1[kk])) - (tan(&p2[kk]) - tan(&m2[kk]))) / (12.0 * eh);
            fd.set_column(kk, &col);
            an.set_column(kk, &out[kk].column(c));
        }
        let e = rel_err(&an, &fd);
        prop_assert!(e <= 1e-6, "direction {c}: relative error {e:e}\n{an}\n{fd}");
    }
    Ok(())
}

#[test]
fn path_sensitivities_match_finite_differences_on_random_trees() {
    run("path_sensitivity", 16, model_and_state(1..=6), |(m, s)| {
        check_path(&m, &s)
    });
}

#[test]
fn path_sensitivities_match_finite_differences_on_ffsm7_with_payload() {
    let m = ffsm7();
    run("ffsm7_path_sensitivity", 4, state(m.nq()), |s| {
        check_path(&m, &s)
    });
}

/// The chained step Jacobians of a whole simulated run (20 steps, torques switching) against
/// central differences of the whole run.
#[test]
fn chained_step_jacobians_match_a_whole_simulated_run() {
    let m = ffsm7();
    run("ffsm7_run_jacobian", 3, state(m.nq()), |s| {
        let n = m.nq();
        let nx = 6 + 2 * n;
        let (steps, dt) = (20usize, 0.1);
        // moderate rates, so that 2 s of motion stay in the well-resolved regime of the step
        let mut s = s;
        s.qd.iter_mut().for_each(|v| *v *= 0.05);
        let x0 = reduced_state(&m, &s);
        let torque = |k: usize| -> Vec<f64> {
            s.tau
                .iter()
                .enumerate()
                .map(|(i, t)| {
                    t * if (k / 5 + i).is_multiple_of(2) {
                        1.0
                    } else {
                        -0.5
                    }
                })
                .collect()
        };
        let mut sim = ReducedSimulator::new(&m);
        let mut jac = StepJacobian::new(&m);
        let mut x = x0.clone();
        let mut total = DMatrix::<f64>::identity(nx, nx);
        for k in 0..steps {
            sim.step_with_jacobian(&m, &mut x, &torque(k), dt, &mut jac)
                .unwrap();
            total = &jac.dstate * total;
        }
        let mut w = ReducedSimulator::new(&m);
        let xf = x;
        let mut run_from = |x: ReducedState| {
            let mut y = x;
            for k in 0..steps {
                w.step(&m, &mut y, &torque(k), dt).unwrap();
            }
            minus(&y, &xf)
        };
        let h = 1e-4;
        let mut fd = DMatrix::zeros(nx, nx);
        for c in 0..nx {
            let mut at = |e: f64| {
                let mut dx = DVector::zeros(nx);
                dx[c] = e;
                run_from(moved(&x0, &dx))
            };
            let col = (8.0 * (at(h) - at(-h)) - (at(2.0 * h) - at(-2.0 * h))) / (12.0 * h);
            fd.set_column(c, &col);
        }
        let e = rel_err(&total, &fd);
        prop_assert!(e <= 1e-6, "whole run: relative error {e:e}");
        Ok(())
    });
}

/// The joint-wise basis propagation equals the dense propagation of the same directions to the
/// bit, on random trees; a wrong size of its basis values is a typed error.
#[test]
fn joint_basis_propagation_is_the_dense_one_bit_for_bit() {
    run("path_joint_basis", 16, model_and_state(1..=6), |(m, s)| {
        let n = m.nq();
        let (k, h, basis) = (5usize, 0.1, 3usize);
        let nodes = 2 * k + 1;
        let ee = m.frames().len() - 1;
        let (q, qd) = path(n, k, h, &s.q);
        let mut d = Data::new(&m);
        let mut ps = PathSensitivity::new(&m, k);
        ps.compute(&m, &mut d, &s.pose, h, &q, &qd, ee).unwrap();
        let phi: Vec<f64> = (0..2 * basis * nodes)
            .map(|i| ((i * 7 + 3) % 13) as f64 / 13.0 - 0.4)
            .collect();
        let md = n * basis;
        let dz: Vec<DMatrix<f64>> = (0..nodes)
            .map(|i| {
                let mut z = DMatrix::zeros(2 * n, md);
                for j in 0..n {
                    for b in 0..basis {
                        z[(j, j * basis + b)] = phi[2 * (i * basis + b)];
                        z[(n + j, j * basis + b)] = phi[2 * (i * basis + b) + 1];
                    }
                }
                z
            })
            .collect();
        let mut dense = vec![DMatrix::zeros(6, md); k + 1];
        ps.propagate(&dz, &DMatrix::zeros(6, md), &mut dense)
            .unwrap();
        let mut sparse = vec![DMatrix::from_element(6, md, f64::NAN); k + 1];
        ps.propagate_joint_basis(&phi, basis, &mut sparse).unwrap();
        for (a, b) in dense.iter().zip(&sparse) {
            prop_assert!(
                a.iter()
                    .zip(b.iter())
                    .all(|(x, y)| x.to_bits() == y.to_bits() || x == y),
                "dense {a} sparse {b}"
            );
        }
        let err = ps
            .propagate_joint_basis(&phi[1..], basis, &mut sparse)
            .unwrap_err();
        prop_assert!(
            matches!(err, DynamicsError::DimensionMismatch { .. }),
            "{err}"
        );
        Ok(())
    });
}
