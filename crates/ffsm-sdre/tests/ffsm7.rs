//! SDRE on the paper's 7-DOF arm with its heavy payload: SDC identities of both factorizations,
//! the Taylor gain's error order, separable = general, closed-loop Hurwitz, and the regulator
//! bringing a perturbed state to rest in the full free-floating simulator.

use ffsm_dynamics::{Data, FloatingState, Model, Payload, Simulator, free_floating_terms};
use ffsm_sdre::{
    ArmFactorization, Expansion, FreeFloatingArm, PointwiseOptions, PointwiseSdre, SdcMatrices,
    SdcSystem, SdreGain, TaylorOptions, TaylorSdre, TorquePenalty, TrackingLaw, Weights,
};
use ffsm_spatial::Transform;
use nalgebra::{DMatrix, DVector};
use std::path::PathBuf;

fn model() -> Model {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../robots");
    Model::from_urdf_file(root.join("ffsm7.urdf"))
        .unwrap()
        .with_payload(&Payload::from_ron_file(root.join("ffsm7.payload.ron")).unwrap())
        .unwrap()
}

const DEG: f64 = std::f64::consts::PI / 180.0;

fn q_ini() -> DVector<f64> {
    DVector::from_vec(vec![-20.0, 0.0, -10.0, -140.0, 110.0, 155.0, 70.0]) * DEG
}

fn weights(qp: f64, qv: f64, s_ang: f64) -> Weights {
    let n = 7;
    let mut q = DMatrix::zeros(2 * n, 2 * n);
    for i in 0..n {
        q[(i, i)] = qp;
        q[(n + i, n + i)] = qv;
    }
    let mut s = DMatrix::zeros(6, 6);
    for i in 3..6 {
        s[(i, i)] = s_ang;
    }
    Weights::new(2 * n, n, 6, q, DMatrix::identity(n, n), s).unwrap()
}

fn state(q: &DVector<f64>, qd: &DVector<f64>) -> DVector<f64> {
    let mut x = DVector::zeros(14);
    x.rows_mut(0, 7).copy_from(q);
    x.rows_mut(7, 7).copy_from(qd);
    x
}

fn arm(f: ArmFactorization) -> FreeFloatingArm {
    FreeFloatingArm::new(model(), Transform::identity(), f).unwrap()
}

#[test]
fn both_factorizations_reproduce_the_drift() {
    let qd = DVector::from_vec(vec![0.02, -0.01, 0.015, 0.03, -0.02, 0.01, 0.025]);
    let x = state(&q_ini(), &qd);
    let mut c = arm(ArmFactorization::Coriolis);
    let mut p = arm(ArmFactorization::PseudoInverse { min_norm: 1e-9 });
    let mut mc = SdcMatrices::for_system(&c);
    let mut mp = SdcMatrices::for_system(&p);
    c.evaluate(&x, &mut mc).unwrap();
    p.evaluate(&x, &mut mp).unwrap();
    // f(X) = [q̇; −H*⁻¹c*] from the dynamics (a workspace of its own): H* (f₂) = −c*.
    let mut d = Data::new(c.model());
    free_floating_terms(
        c.model(),
        &mut d,
        &Transform::identity(),
        q_ini().as_slice(),
        qd.as_slice(),
        0,
    )
    .unwrap();
    let (h, cs) = (d.ff.h_star.clone(), d.ff.c_star.clone());
    assert_eq!(c.data().ff.h_star, h);
    assert_eq!(c.data().ff.j_bm, d.ff.j_bm);
    for m in [&mc, &mp] {
        let f = &m.a * &x;
        assert!((f.rows(0, 7) - &qd).norm() < 1e-15);
        let r = &h * f.rows(7, 7) + &cs;
        assert!(r.norm() < 1e-9 * cs.norm(), "{}", r.norm());
        // B = [0; H*⁻¹]
        let hb = &h * m.b.rows(7, 7);
        assert!((hb - DMatrix::<f64>::identity(7, 7)).norm() < 1e-9);
        // C X = J_bm q̇ (the base twist at zero momentum)
        let y = &m.c * &x;
        assert!((y - &c.data().ff.j_bm * &qd).norm() < 1e-15);
    }
    // Near X = 0 the pseudo-inverse form falls back to the Coriolis one.
    let mut p2 = arm(ArmFactorization::PseudoInverse { min_norm: 10.0 });
    let mut m2 = SdcMatrices::for_system(&p2);
    p2.evaluate(&x, &mut m2).unwrap();
    assert_eq!(m2.a, mc.a);
}

fn slope(eps: &[f64], err: &[f64]) -> f64 {
    let lx: Vec<f64> = eps.iter().map(|v| v.ln()).collect();
    let ly: Vec<f64> = err.iter().map(|v| v.ln()).collect();
    let m = lx.len() as f64;
    let (mx, my) = (lx.iter().sum::<f64>() / m, ly.iter().sum::<f64>() / m);
    let sxy: f64 = lx.iter().zip(&ly).map(|(a, b)| (a - mx) * (b - my)).sum();
    let sxx: f64 = lx.iter().map(|a| (a - mx) * (a - mx)).sum();
    sxy / sxx
}

#[test]
fn ffsm7_taylor_gain_error_falls_as_eps_to_the_n_plus_one() {
    let x0 = state(&q_ini(), &DVector::zeros(7));
    let mut delta = DVector::zeros(14);
    for i in 0..7 {
        delta[i] = (10.0 - 2.5 * i as f64) * DEG;
        delta[7 + i] = (1.0 - 0.3 * i as f64) * DEG;
    }
    let w = weights(1e10, 1e8, 1e12);
    let eps = [0.04, 0.02, 0.01];
    let mut esys = arm(ArmFactorization::Coriolis);
    let mut exact = PointwiseSdre::new(&esys, w.clone(), PointwiseOptions::default()).unwrap();
    let ks: Vec<DMatrix<f64>> = eps
        .iter()
        .map(|e| {
            exact.update(&mut esys, &(&x0 + &delta * *e)).unwrap();
            exact.riccati().clone()
        })
        .collect();
    for order in 0..=3 {
        let mut sys = arm(ArmFactorization::Coriolis);
        let opts = TaylorOptions {
            order,
            ..TaylorOptions::default()
        };
        let mut t = TaylorSdre::new(&mut sys, w.clone(), &x0, opts, Expansion::General).unwrap();
        let errs: Vec<f64> = eps
            .iter()
            .zip(&ks)
            .map(|(e, k)| {
                t.update(&mut sys, &(&x0 + &delta * *e)).unwrap();
                (t.riccati() - k).norm() / k.norm()
            })
            .collect();
        let s = slope(&eps, &errs);
        assert!(
            approx::abs_diff_eq!(s, order as f64 + 1.0, epsilon = 0.3),
            "order {order}: slope {s}, {errs:?}"
        );
    }
}

#[test]
fn ffsm7_separable_first_order_equals_general_and_closes_a_hurwitz_loop() {
    let x0 = state(&q_ini(), &DVector::zeros(7));
    let w = weights(1e10, 1e8, 0.0);
    let mut s1 = arm(ArmFactorization::Coriolis);
    let mut s2 = arm(ArmFactorization::Coriolis);
    let basis = s2.separable_basis();
    let mut g = TaylorSdre::new(
        &mut s1,
        w.clone(),
        &x0,
        TaylorOptions::default(),
        Expansion::General,
    )
    .unwrap();
    let mut p = TaylorSdre::new(
        &mut s2,
        w,
        &x0,
        TaylorOptions::default(),
        Expansion::Separable(basis),
    )
    .unwrap();
    let qd = DVector::from_vec(vec![0.01, -0.02, 0.01, 0.02, -0.01, 0.0, 0.01]);
    // S = 0 and 0.5° on every joint: the first-order gain is Hurwitz here. Measured while writing
    // this test (docs/theory.md §4): with S = 1e12 on the base rates the first-order closed loop
    // is unstable already at 0.5° (abscissa +9.3) and at 3° (+4.8e3), and with S = 0 at 3°;
    // the exact SDRE is Hurwitz at all of them. Re-centre (RecenterPolicy) well before that.
    let x = state(&(q_ini() + DVector::from_element(7, 0.5 * DEG)), &qd);
    g.update(&mut s1, &x).unwrap();
    p.update(&mut s2, &x).unwrap();
    let d = (p.riccati() - g.riccati()).norm() / g.riccati().norm();
    assert!(d < 1e-10, "separable vs general: {d}");
    let acl = &p.sdc().a - &p.sdc().b * p.feedback();
    let re = acl
        .complex_eigenvalues()
        .iter()
        .map(|z| z.re)
        .fold(f64::NEG_INFINITY, f64::max);
    let mut es = arm(ArmFactorization::Coriolis);
    let mut ex =
        PointwiseSdre::new(&es, weights(1e10, 1e8, 0.0), PointwiseOptions::default()).unwrap();
    ex.update(&mut es, &x).unwrap();
    let acl2 = &ex.sdc().a - &ex.sdc().b * ex.feedback();
    let re2 = acl2
        .complex_eigenvalues()
        .iter()
        .map(|z| z.re)
        .fold(f64::NEG_INFINITY, f64::max);
    assert!(re2 < 0.0, "exact closed loop abscissa {re2}");
    assert!(re < 0.0, "Taylor closed loop abscissa {re} (exact {re2})");
}

#[test]
fn ffsm7_regulator_brings_a_perturbed_state_to_rest_in_the_full_simulator() {
    let model = model();
    let q0 = q_ini();
    let x_des = state(&q0, &DVector::zeros(7));
    let mut sys = FreeFloatingArm::new(
        model.clone(),
        Transform::identity(),
        ArmFactorization::Coriolis,
    )
    .unwrap();
    let w = weights(1e10, 1e9, 0.0);
    let mut gain = PointwiseSdre::new(&sys, w, PointwiseOptions::default()).unwrap();
    let mut law = TrackingLaw::new(14, 7, TorquePenalty::Deviation);
    let dq = DVector::from_vec(vec![2.0, -2.0, 1.5, 2.0, -1.0, 2.0, -2.0]) * DEG;
    let mut data = Data::new(&model);
    let qs = q0.clone() + &dq;
    let mut st = FloatingState::zero_momentum(
        &model,
        &mut data,
        &Transform::identity(),
        qs.as_slice(),
        &[0.0; 7],
    )
    .unwrap();
    let mut sim = Simulator::new(&model);
    let mut u = DVector::zeros(7);
    let zero_u = DVector::zeros(7);
    let dt = 0.01;
    let e0 = dq.norm();
    for _ in 0..4000 {
        sys.set_base_pose(st.base_pose());
        let x = state(&st.q, &st.qd);
        law.control(&mut gain, &mut sys, &x, &x_des, &zero_u, None, &mut u)
            .unwrap();
        sim.step(&model, &mut st, u.as_slice(), dt).unwrap();
    }
    let eq = (&st.q - &q0).norm();
    let ev = st.qd.norm();
    assert!(eq < 1e-3 * e0, "joint error {eq} (start {e0})");
    assert!(ev < 1e-4, "joint rates {ev}");
    let p = sim.momentum(&model, &st).unwrap();
    // Zero momentum is conserved by the simulator (total mass ~1e5 kg, payload inertia ~6e5 kg·m²).
    assert!(
        p.lin.norm() < 1e-4 && p.ang.norm() < 1e-3,
        "momentum drift {p:?}"
    );
    assert!(gain.stats().warm_solves > 3900, "{:?}", gain.stats());
}

/// Runs `steps` control steps of 10 ms in the full simulator from `q_start` (at rest), tracking
/// `desired(t) -> (q, q̇, q̈)` with the Deviation law and u_des from the inverse dynamics; returns
/// the final state and the largest joint error (rad), or `None` if the error left 1 rad.
fn closed_loop(
    gain: &mut dyn SdreGain,
    q_start: &DVector<f64>,
    steps: usize,
    desired: &dyn Fn(f64) -> (DVector<f64>, DVector<f64>, DVector<f64>),
) -> Option<(FloatingState, f64)> {
    let model = model();
    let mut sys = arm(ArmFactorization::Coriolis);
    let mut ref_sys = arm(ArmFactorization::Coriolis);
    let mut law = TrackingLaw::new(14, 7, TorquePenalty::Deviation);
    let mut data = Data::new(&model);
    let mut st = FloatingState::zero_momentum(
        &model,
        &mut data,
        &Transform::identity(),
        q_start.as_slice(),
        &[0.0; 7],
    )
    .unwrap();
    let mut sim = Simulator::new(&model);
    let (mut u, mut u_des) = (DVector::zeros(7), DVector::zeros(7));
    let dt = 0.01;
    let mut worst: f64 = 0.0;
    for k in 0..steps {
        let (q, qd, qdd) = desired(k as f64 * dt);
        ref_sys.set_base_pose(st.base_pose());
        ref_sys
            .inverse_dynamics(q.as_slice(), qd.as_slice(), qdd.as_slice(), &mut u_des)
            .unwrap();
        sys.set_base_pose(st.base_pose());
        let x = state(&st.q, &st.qd);
        law.control(gain, &mut sys, &x, &state(&q, &qd), &u_des, None, &mut u)
            .ok()?;
        sim.step(&model, &mut st, u.as_slice(), dt).unwrap();
        let e = (&st.q - &q).amax();
        if e.is_nan() || e >= 1.0 {
            return None;
        }
        worst = worst.max(e);
    }
    Some((st, worst))
}

fn taylor_for(order: usize, threshold: Option<f64>, x0: &DVector<f64>) -> TaylorSdre {
    let mut sys = arm(ArmFactorization::Coriolis);
    TaylorSdre::new(
        &mut sys,
        weights(1e10, 1e9, 0.0),
        x0,
        TaylorOptions {
            order,
            recenter: threshold.map(|threshold| ffsm_sdre::RecenterPolicy { threshold }),
            ..TaylorOptions::default()
        },
        Expansion::General,
    )
    .unwrap()
}

#[test]
fn ffsm7_taylor_regulator_with_recentering_brings_a_perturbed_state_to_rest() {
    let q0 = q_ini();
    let dq = DVector::from_vec(vec![2.0, -2.0, 1.5, 2.0, -1.0, 2.0, -2.0]) * DEG;
    let qs = &q0 + &dq;
    let rest = |_t: f64| (q0.clone(), DVector::zeros(7), DVector::zeros(7));
    let x_start = state(&qs, &DVector::zeros(7));
    // Measured (examples/closed_loop.rs, docs/theory.md §4): without re-centering the first-order
    // loop leaves the 1 rad band; with threshold 0.01 it matches the exact SDRE.
    let mut free = taylor_for(1, None, &x_start);
    assert!(closed_loop(&mut free, &qs, 2000, &rest).is_none());
    for order in [1, 2] {
        let mut g = taylor_for(order, Some(0.01), &x_start);
        let (st, _) = closed_loop(&mut g, &qs, 4000, &rest)
            .unwrap_or_else(|| panic!("order {order} left the band"));
        let eq = (&st.q - &q0).norm();
        assert!(eq < 1e-3 * dq.norm(), "order {order}: joint error {eq}");
        assert!(st.qd.norm() < 1e-4, "order {order}: rates {}", st.qd.norm());
        assert!(
            g.recenter_count() >= 2,
            "order {order}: {}",
            g.recenter_count()
        );
    }
}

#[test]
fn ffsm7_taylor_tracks_the_start_of_the_quintic_like_the_exact_sdre() {
    let q0 = q_ini();
    let delta = DVector::from_vec(vec![40.0, 30.0, 30.0, 60.0, -40.0, -30.0, 30.0]) * DEG;
    let tf = 120.0;
    let quintic = |t: f64| {
        let r: f64 = t / tf;
        let s = 10.0 * r.powi(3) - 15.0 * r.powi(4) + 6.0 * r.powi(5);
        let sd = (30.0 * r.powi(2) - 60.0 * r.powi(3) + 30.0 * r.powi(4)) / tf;
        let sdd = (60.0 * r - 180.0 * r.powi(2) + 120.0 * r.powi(3)) / (tf * tf);
        (&q0 + &delta * s, &delta * sd, &delta * sdd)
    };
    // 15 s: the reference moves 0.84° on joint 4 (s(1/8) = 0.0140).
    let steps = 1500;
    let esys = arm(ArmFactorization::Coriolis);
    let mut exact =
        PointwiseSdre::new(&esys, weights(1e10, 1e9, 0.0), PointwiseOptions::default()).unwrap();
    let (_, e_exact) = closed_loop(&mut exact, &q0, steps, &quintic).unwrap();
    let x0 = state(&q0, &DVector::zeros(7));
    for order in [1, 2] {
        let mut g = taylor_for(order, Some(0.01), &x0);
        let (_, e) = closed_loop(&mut g, &q0, steps, &quintic).unwrap();
        assert!(
            e <= 1.05 * e_exact + 1e-9,
            "order {order}: max error {e} vs exact {e_exact}"
        );
    }
    assert!(e_exact < 1e-3, "exact max error {e_exact}");
}
