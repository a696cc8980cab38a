//! Simulator tests on random kinematic trees: momentum conservation over 10 s of random torques, energy balance (full and reduced), agreement of the full and reduced models, the measured order of RKMK4, and J_float q̇ against the simulator's finite-difference end-effector twist.

mod common;

use approx::abs_diff_eq;
use common::{Torques, ffsm7, log, model, momentum_scale, run, torques};
use ffsm_dynamics::*;
use ffsm_spatial::{Transform, Vec3};
use nalgebra::{DVector, Rotation3, Vector6};
use proptest::prelude::*;
use proptest::test_runner::TestCaseError;

fn setup() -> impl Strategy<Value = (Model, Vec<f64>, Vec<f64>, Transform, Torques)> {
    model(1..=8).prop_flat_map(|m| {
        let n = m.nq();
        (
            Just(m),
            prop::collection::vec(-3.0..3.0f64, n),
            prop::collection::vec(-1.0..1.0f64, n),
            (-3.0..3.0f64, -3.0..3.0f64, -3.0..3.0f64, -2.0..2.0f64),
            torques(n, 2.0),
        )
            .prop_map(|(m, q, qd, (a, b, c, r), tq)| {
                let pose = Transform::new(
                    Rotation3::from_scaled_axis(Vec3::new(r, -r, 0.5 * r)).into_inner(),
                    Vec3::new(a, b, c),
                );
                (m, q, qd, pose, tq)
            })
    })
}

/// Runs the full simulator for `steps` steps; returns (max |Δp|/scale_p, max |ΔL|/scale_L,
/// energy residual relative to the energy scale).
fn simulate_full(
    m: &Model,
    q: &[f64],
    qd: &[f64],
    pose: &Transform,
    tq: &Torques,
    dt: f64,
    steps: usize,
) -> (f64, f64, f64) {
    let n = m.nq();
    let mut d = Data::new(m);
    let mut s = FloatingState::zero_momentum(m, &mut d, pose, q, qd).unwrap();
    let mut sim = Simulator::new(m);
    let h0 = sim.momentum(m, &s).unwrap();
    let e0 = kinetic_energy(m, &mut d, &s.base_pose(), q, &s.base_twist, qd).unwrap();
    let mut tau = vec![0.0; n];
    let (mut dp, mut dl, mut sp, mut sl) = (0.0f64, 0.0f64, 1e-300f64, 1e-300f64);
    let mut work = 0.0;
    let mut emax = e0;
    for k in 0..steps {
        tq.eval(k as f64 * dt, &mut tau);
        let q_before = s.q.clone();
        sim.step(m, &mut s, &tau, dt).unwrap();
        // τ is constant over the step, so the work is exactly τ · Δq.
        work += DVector::from_column_slice(&tau).dot(&(&s.q - q_before));
        if k % 50 == 49 || k + 1 == steps {
            let h = sim.momentum(m, &s).unwrap();
            dp = dp.max((h.lin - h0.lin).norm());
            dl = dl.max((h.ang - h0.ang).norm());
            let (a, b) = momentum_scale(m, &mut d, &s);
            sp = sp.max(a);
            sl = sl.max(b);
            let e = kinetic_energy(
                m,
                &mut d,
                &s.base_pose(),
                s.q.as_slice(),
                &s.base_twist,
                s.qd.as_slice(),
            )
            .unwrap();
            emax = emax.max(e);
        }
    }
    let e1 = kinetic_energy(
        m,
        &mut d,
        &s.base_pose(),
        s.q.as_slice(),
        &s.base_twist,
        s.qd.as_slice(),
    )
    .unwrap();
    let eres = (e1 - e0 - work).abs() / (1e-12 + emax);
    (dp / sp, dl / sl, eres)
}

#[test]
fn momentum_is_conserved_over_10_s_of_random_torques() {
    let worst = std::sync::Mutex::new((0.0f64, 0.0f64, 0.0f64));
    run("momentum_10s", 24, setup(), |(m, q, qd, pose, tq)| {
        let (rp, rl, re) = simulate_full(&m, &q, &qd, &pose, &tq, 2.5e-3, 4000);
        let mut w = worst.lock().unwrap();
        *w = (w.0.max(rp), w.1.max(rl), w.2.max(re));
        prop_assert!(
            rp <= 1e-9 && rl <= 1e-9,
            "momentum drift p {rp:e}, L {rl:e} of scale"
        );
        prop_assert!(re <= 1e-7, "energy balance residual {re:e}");
        Ok(())
    });
    let w = worst.lock().unwrap();
    eprintln!(
        "random trees, 10 s, dt = 1e-3: worst momentum drift p {:.2e}, L {:.2e} (of scale); energy-balance residual {:.2e}",
        w.0, w.1, w.2
    );
}

/// Runs the reduced and the full simulator side by side; checks the reduced energy balance
/// `Δ(½ q̇ᵀH*q̇) = Σ τ·Δq` and the agreement of the two models. Returns (energy residual, state difference).
#[allow(clippy::too_many_arguments)]
fn check_reduced(
    m: &Model,
    q: &[f64],
    qd: &[f64],
    pose: &Transform,
    tq: &Torques,
    dt: f64,
    steps: usize,
    tol_state: f64,
) -> Result<(f64, f64), TestCaseError> {
    let m = m.clone();
    let n = m.nq();
    let mut d = Data::new(&m);
    let mut full = FloatingState::zero_momentum(&m, &mut d, pose, q, qd).unwrap();
    let mut red = ReducedState {
        base_position: full.base_position,
        base_orientation: full.base_orientation,
        q: full.q.clone(),
        qd: full.qd.clone(),
    };
    let mut fs = Simulator::new(&m);
    let mut rs = ReducedSimulator::new(&m);
    let hstar_energy = |d: &mut Data, st: &ReducedState| {
        free_floating_terms(&m, d, &st.base_pose(), st.q.as_slice(), st.qd.as_slice(), 0).unwrap();
        0.5 * st.qd.dot(&(&d.ff.h_star * &st.qd))
    };
    let e0 = hstar_energy(&mut d, &red);
    let mut emax = e0;
    let mut work = 0.0;
    let mut tau = vec![0.0; n];
    for k in 0..steps {
        tq.eval(k as f64 * dt, &mut tau);
        let qb = red.q.clone();
        rs.step(&m, &mut red, &tau, dt).unwrap();
        fs.step(&m, &mut full, &tau, dt).unwrap();
        work += DVector::from_column_slice(&tau).dot(&(&red.q - qb));
        if k % 100 == 99 {
            emax = emax.max(hstar_energy(&mut d, &red));
        }
    }
    let e1 = hstar_energy(&mut d, &red);
    let re = (e1 - e0 - work).abs() / (1e-12 + emax);
    let dq = (&red.q - &full.q).amax().max((&red.qd - &full.qd).amax());
    let dpos = (red.base_position - full.base_position).amax();
    let drot = log(&(red.base_pose().rot * full.base_pose().rot.transpose())).norm();
    prop_assert!(
        abs_diff_eq!(e1 - e0, work, epsilon = 1e-7 * (1e-12 + emax)),
        "reduced energy balance residual {re:e}"
    );
    prop_assert!(
        abs_diff_eq!(red.q, full.q, epsilon = tol_state),
        "q: {dq:e}"
    );
    prop_assert!(
        abs_diff_eq!(red.qd, full.qd, epsilon = tol_state),
        "qd: {dq:e}"
    );
    prop_assert!(
        abs_diff_eq!(red.base_position, full.base_position, epsilon = tol_state),
        "base position: {dpos:e}"
    );
    prop_assert!(
        abs_diff_eq!(
            red.base_pose().rot,
            full.base_pose().rot,
            epsilon = tol_state
        ),
        "base attitude: {drot:e}"
    );
    Ok((re, dq.max(dpos).max(drot)))
}

#[test]
fn reduced_model_energy_balance_and_agreement_with_the_full_model() {
    let worst = std::sync::Mutex::new((0.0f64, 0.0f64));
    run("reduced_vs_full", 12, setup(), |(m, q, qd, pose, tq)| {
        let (re, ds) = check_reduced(&m, &q, &qd, &pose, &tq, 1e-3, 3000, 1e-6)?;
        let mut w = worst.lock().unwrap();
        *w = (w.0.max(re), w.1.max(ds));
        Ok(())
    });
    let w = worst.lock().unwrap();
    eprintln!(
        "random trees, reduced model, 3 s, dt = 1e-3: worst energy-balance residual {:.2e}; worst full-vs-reduced state difference {:.2e}",
        w.0, w.1
    );
}

/// Final state of a 1 s run with step `dt` (full simulator) as one vector.
fn final_state(m: &Model, s0: &FloatingState, tq: &Torques, dt: f64) -> DVector<f64> {
    let n = m.nq();
    let mut s = s0.clone();
    let mut sim = Simulator::new(m);
    let steps = (1.0 / dt).round() as usize;
    let mut tau = vec![0.0; n];
    for k in 0..steps {
        // torque sampled at the step midpoint of the coarsest grid so every dt sees the same τ(t)
        let per_block = (0.02 / dt).round() as usize;
        let tc = (k / per_block) as f64 * 0.02 + 0.01;
        tq.eval(tc, &mut tau);
        sim.step(m, &mut s, &tau, dt).unwrap();
    }
    let mut v = Vec::new();
    v.extend(s.base_position.iter());
    v.extend(log(&s.base_pose().rot).iter());
    v.extend(s.base_twist.to_vector().iter());
    v.extend(s.q.iter());
    v.extend(s.qd.iter());
    DVector::from_vec(v)
}

#[test]
fn rkmk4_converges_with_fourth_order() {
    let orders = std::sync::Mutex::new(Vec::new());
    run("rk4_order", 8, setup(), |(m, q, qd, pose, tq)| {
        let mut d = Data::new(&m);
        // a brisk start so the base rotates noticeably
        let qd3: Vec<f64> = qd.iter().map(|v| 3.0 * v).collect();
        let s0 = FloatingState::zero_momentum(&m, &mut d, &pose, &q, &qd3).unwrap();
        let r = final_state(&m, &s0, &tq, 0.02 / 16.0);
        let e1 = (final_state(&m, &s0, &tq, 0.02) - &r).amax();
        let e2 = (final_state(&m, &s0, &tq, 0.01) - &r).amax();
        let e3 = (final_state(&m, &s0, &tq, 0.005) - &r).amax();
        prop_assume!(e3 > 1e-11); // otherwise round-off dominates
        let p1 = (e1 / e2).log2();
        let p2 = (e2 / e3).log2();
        orders.lock().unwrap().push((p1, p2));
        prop_assert!(
            p2 > 3.5 && p2 < 4.6,
            "observed orders {p1:.2}, {p2:.2} (errors {e1:e} {e2:e} {e3:e})"
        );
        Ok(())
    });
    eprintln!(
        "RKMK4 observed orders (dt 0.02→0.01, 0.01→0.005): {:?}",
        orders.lock().unwrap()
    );
}

#[test]
fn j_float_qdot_equals_the_simulated_end_effector_twist() {
    run("jfloat_fd", 24, setup(), |(m, q, qd, pose, _tq)| {
        let n = m.nq();
        let ee = m.frames().len() - 1;
        let mut d = Data::new(&m);
        let mut s = FloatingState::zero_momentum(&m, &mut d, &pose, &q, &qd).unwrap();
        let mut sim = Simulator::new(&m);
        let tau = vec![0.3; n];
        let h = 1e-4;
        let ee_pose = |d: &mut Data, s: &FloatingState| {
            forward_kinematics(&m, d, &s.base_pose(), s.q.as_slice()).unwrap();
            *d.frame_pose(ee).unwrap()
        };
        let x0 = ee_pose(&mut d, &s);
        sim.step(&m, &mut s, &tau, h).unwrap();
        let s1 = s.clone();
        sim.step(&m, &mut s, &tau, h).unwrap();
        let x2 = ee_pose(&mut d, &s);
        free_floating_terms(
            &m,
            &mut d,
            &s1.base_pose(),
            s1.q.as_slice(),
            s1.qd.as_slice(),
            ee,
        )
        .unwrap();
        let pred = &d.ff.j_float * &s1.qd;
        let v = (x2.trans - x0.trans) / (2.0 * h);
        let w = log(&(x2.rot * x0.rot.transpose())) / (2.0 * h);
        let fd = Vector6::new(v.x, v.y, v.z, w.x, w.y, w.z);
        let pred6 = Vector6::from_iterator(pred.iter().cloned());
        prop_assert!(
            abs_diff_eq!(fd, pred6, epsilon = 1e-6 * (1.0 + pred.amax())),
            "J_float q̇ vs FD: {fd} vs {pred6}"
        );
        // the simulator's base twist stays the zero-momentum one
        prop_assert!(abs_diff_eq!(
            s1.base_twist.to_vector(),
            d.ff.base_twist.to_vector(),
            epsilon = 1e-9 * (1.0 + d.ff.base_twist.to_vector().amax())
        ));
        Ok(())
    });
}

fn ffsm7_setup() -> impl Strategy<Value = (Vec<f64>, Vec<f64>, Transform, Torques)> {
    (
        prop::collection::vec(-3.0..3.0f64, 7),
        prop::collection::vec(-0.02..0.02f64, 7),
        (-3.0..3.0f64, -3.0..3.0f64, -3.0..3.0f64, -2.0..2.0f64),
        // 20 N·m sinusoids already drive the light (payload-roll) mode to ~0.4 rad/s.
        torques(7, 20.0),
    )
        .prop_map(|(q, qd, (a, b, c, r), tq)| {
            let pose = Transform::new(
                Rotation3::from_scaled_axis(Vec3::new(r, 0.5 * r, -r)).into_inner(),
                Vec3::new(a, b, c),
            );
            (q, qd, pose, tq)
        })
}

#[test]
fn ffsm7_momentum_is_conserved_over_10_s_of_random_torques() {
    let m = ffsm7();
    let worst = std::sync::Mutex::new((0.0f64, 0.0f64, 0.0f64));
    run(
        "ffsm7_momentum_10s",
        8,
        ffsm7_setup(),
        |(q, qd, pose, tq)| {
            let (rp, rl, re) = simulate_full(&m, &q, &qd, &pose, &tq, 2.5e-3, 4000);
            let mut w = worst.lock().unwrap();
            *w = (w.0.max(rp), w.1.max(rl), w.2.max(re));
            prop_assert!(
                rp <= 1e-9 && rl <= 1e-9,
                "momentum drift p {rp:e}, L {rl:e} of scale"
            );
            prop_assert!(re <= 1e-7, "energy balance residual {re:e}");
            Ok(())
        },
    );
    let w = worst.lock().unwrap();
    eprintln!(
        "ffsm7 + payload, 10 s, dt = 2.5e-3: worst momentum drift p {:.2e}, L {:.2e} (of scale); energy-balance residual {:.2e}",
        w.0, w.1, w.2
    );
}

#[test]
fn ffsm7_reduced_model_energy_balance_and_agreement_with_the_full_model() {
    let m = ffsm7();
    let worst = std::sync::Mutex::new((0.0f64, 0.0f64));
    run(
        "ffsm7_reduced_vs_full",
        8,
        ffsm7_setup(),
        |(q, qd, pose, tq)| {
            let (re, ds) = check_reduced(&m, &q, &qd, &pose, &tq, 2.5e-3, 4000, 1e-7)?;
            let mut w = worst.lock().unwrap();
            *w = (w.0.max(re), w.1.max(ds));
            Ok(())
        },
    );
    let w = worst.lock().unwrap();
    eprintln!(
        "ffsm7 + payload, reduced model, 10 s, dt = 2.5e-3: worst energy-balance residual {:.2e}; worst full-vs-reduced state difference {:.2e}",
        w.0, w.1
    );
}
