//! SDRE controllers on systems with known answers: LQR (linear), scalar closed-form SDRE, the
//! Taylor series' error order on analytic systems, closed-loop Hurwitz checks, the tracking law,
//! and the tracking law with a gain hold (`TrackingLaw::control_held`).

use ffsm_sdre::{
    CostateSweep, DesiredSample, Expansion, FnSystem, LinearSystem, PointwiseOptions,
    PointwiseSdre, RecenterPolicy, SdcMatrices, SdcSystem, SdreError, SdreGain, SeparableBasis,
    TaylorOptions, TaylorSdre, TorquePenalty, TrackingLaw, Weights,
};
use nalgebra::{DMatrix, DVector};

/// Row-major matrix literal (nalgebra's `macros` feature is not enabled in this workspace).
macro_rules! dmatrix {
    ($($($x:expr),+);+ $(;)?) => {{
        let rows: Vec<Vec<f64>> = vec![$(vec![$($x as f64),+]),+];
        DMatrix::from_fn(rows.len(), rows[0].len(), |i, j| rows[i][j])
    }};
}

/// Vector literal.
macro_rules! dvector {
    ($($x:expr),+ $(,)?) => { DVector::from_vec(vec![$($x as f64),+]) };
}
use proptest::prop_assert;
use std::sync::atomic::{AtomicUsize, Ordering};

fn weights(q: DMatrix<f64>, r: DMatrix<f64>, s: DMatrix<f64>) -> Weights {
    Weights::new(q.nrows(), r.nrows(), s.nrows(), q, r, s).unwrap()
}

/// Least-squares slope of log(err) against log(eps).
fn slope(eps: &[f64], err: &[f64]) -> f64 {
    let xs: Vec<f64> = eps.iter().map(|e| e.ln()).collect();
    let ys: Vec<f64> = err.iter().map(|e| e.ln()).collect();
    let n = xs.len() as f64;
    let mx = xs.iter().sum::<f64>() / n;
    let my = ys.iter().sum::<f64>() / n;
    let sxy: f64 = xs.iter().zip(&ys).map(|(x, y)| (x - mx) * (y - my)).sum();
    let sxx: f64 = xs.iter().map(|x| (x - mx) * (x - mx)).sum();
    sxy / sxx
}

fn rel(a: &DMatrix<f64>, b: &DMatrix<f64>) -> f64 {
    (a - b).norm() / b.norm()
}

/// CARE residual of K for the SDC matrices and state weight stored in a gain provider.
fn care_residual(g: &dyn SdreGain) -> f64 {
    let s = g.sdc();
    let k = g.riccati();
    let gm = &s.b * g.weights().r_inv() * s.b.transpose();
    let res = k * &s.a + s.a.transpose() * k - k * &gm * k + g.state_weight();
    res.norm() / (g.state_weight().norm() + (k * &s.a).norm() * 2.0 + (k * &gm * k).norm())
}

fn max_real_eig(m: &DMatrix<f64>) -> f64 {
    m.complex_eigenvalues()
        .iter()
        .map(|z| z.re)
        .fold(f64::NEG_INFINITY, f64::max)
}

// ---------- scalar closed form: ẋ = (a0 + x)·x + (1 + 0.5x)·u, cost q x² + r u² ----------

const A0: f64 = 0.3;
const QS: f64 = 2.0;
const RS: f64 = 0.5;

fn scalar_system() -> FnSystem<impl FnMut(&DVector<f64>, &mut SdcMatrices)> {
    FnSystem::new(1, 1, 0, |x: &DVector<f64>, out: &mut SdcMatrices| {
        out.a[(0, 0)] = A0 + x[0];
        out.b[(0, 0)] = 1.0 + 0.5 * x[0];
    })
    .unwrap()
}

/// Scalar CARE 2ak − k²b²/r + q = 0, stabilizing root.
fn scalar_k(x: f64) -> f64 {
    let a = A0 + x;
    let b = 1.0 + 0.5 * x;
    RS * (a + (a * a + QS * b * b / RS).sqrt()) / (b * b)
}

fn scalar_weights() -> Weights {
    weights(dmatrix![QS], dmatrix![RS], DMatrix::zeros(0, 0))
}

#[test]
fn scalar_pointwise_matches_closed_form() {
    let mut sys = scalar_system();
    let mut ctl = PointwiseSdre::new(&sys, scalar_weights(), PointwiseOptions::default()).unwrap();
    let mut u = DVector::zeros(1);
    for &x in &[-1.2, -0.5, 0.0, 0.1, 0.7, 1.5, 3.0] {
        let xv = dvector![x];
        ctl.regulate(&mut sys, &xv, &mut u).unwrap();
        let k = scalar_k(x);
        approx::assert_relative_eq!(ctl.riccati()[(0, 0)], k, max_relative = 1e-12);
        let u_exact = -(1.0 + 0.5 * x) * k * x / RS;
        approx::assert_relative_eq!(u[0], u_exact, epsilon = 1e-12, max_relative = 1e-12);
    }
    let st = ctl.stats();
    assert_eq!(st.cold_solves + st.warm_solves, 7);
    assert!(st.warm_solves >= 1, "warm start never used: {st:?}");
}

#[test]
fn extrapolated_warm_starts_along_a_smooth_path_give_the_closed_form_and_a_jump_falls_back() {
    let mut sys = scalar_system();
    let mut ctl = PointwiseSdre::new(&sys, scalar_weights(), PointwiseOptions::default()).unwrap();
    let mut plain = PointwiseSdre::new(
        &sys,
        scalar_weights(),
        PointwiseOptions {
            extrapolate: false,
            ..PointwiseOptions::default()
        },
    )
    .unwrap();
    let mut u = DVector::zeros(1);
    // a smooth path, then a jump far away (the extrapolation of the last two is then a poor
    // guess, possibly not stabilizing), then smooth again
    let path: Vec<f64> = (0..40)
        .map(|i| 0.2 * (0.05 * i as f64).sin())
        .chain([2.5, -1.0])
        .chain((0..10).map(|i| -1.0 + 0.01 * i as f64))
        .collect();
    for &x in &path {
        let xv = dvector![x];
        ctl.regulate(&mut sys, &xv, &mut u).unwrap();
        plain.regulate(&mut sys, &xv, &mut u).unwrap();
        approx::assert_relative_eq!(ctl.riccati()[(0, 0)], scalar_k(x), max_relative = 1e-12);
        approx::assert_relative_eq!(
            ctl.riccati()[(0, 0)],
            plain.riccati()[(0, 0)],
            max_relative = 1e-12
        );
    }
    let st = ctl.stats();
    assert_eq!(st.cold_solves + st.warm_solves, path.len(), "{st:?}");
    // every smooth step after the first two starts from the extrapolation
    assert!(st.extrapolated_solves >= 40, "{st:?}");
    assert_eq!(plain.stats().extrapolated_solves, 0);
}

#[test]
fn scalar_taylor_error_order_is_n_plus_one() {
    let eps = [0.2, 0.1, 0.05, 0.025, 0.0125];
    let x0 = 0.4;
    let delta = 1.0;
    for order in 0..=3 {
        let mut sys = scalar_system();
        let opts = TaylorOptions {
            order,
            ..TaylorOptions::default()
        };
        let mut t = TaylorSdre::new(
            &mut sys,
            scalar_weights(),
            &dvector![x0],
            opts,
            Expansion::General,
        )
        .unwrap();
        let errs: Vec<f64> = eps
            .iter()
            .map(|e| {
                let x = x0 + e * delta;
                t.update(&mut sys, &dvector![x]).unwrap();
                let k = scalar_k(x);
                (t.riccati()[(0, 0)] - k).abs() / k
            })
            .collect();
        let s = slope(&eps, &errs);
        assert!(
            approx::abs_diff_eq!(s, order as f64 + 1.0, epsilon = 0.15),
            "order {order}: slope {s}, errors {errs:?}"
        );
    }
}

// ---------- a 2-state analytic system with varying A, B and output map C ----------

fn pendulum() -> FnSystem<impl FnMut(&DVector<f64>, &mut SdcMatrices)> {
    FnSystem::new(2, 1, 1, |x: &DVector<f64>, out: &mut SdcMatrices| {
        let s = if x[0].abs() < 1e-8 {
            1.0 - x[0] * x[0] / 6.0
        } else {
            x[0].sin() / x[0]
        };
        out.a[(0, 0)] = 0.0;
        out.a[(0, 1)] = 1.0;
        out.a[(1, 0)] = -2.0 * s;
        out.a[(1, 1)] = -0.1 * x[0] * x[0] + 0.2 * x[1];
        out.b[(0, 0)] = 0.0;
        out.b[(1, 0)] = 1.0 + 0.3 * x[0].cos();
        out.c[(0, 0)] = 0.5 * x[0];
        out.c[(0, 1)] = 1.0 + 0.2 * x[1];
    })
    .unwrap()
}

fn pendulum_weights() -> Weights {
    weights(dmatrix![10.0, 0.0; 0.0, 1.0], dmatrix![0.7], dmatrix![2.0])
}

fn pendulum_basis() -> SeparableBasis {
    SeparableBasis::entrywise(
        2,
        1,
        vec![(1, 0), (1, 1)],
        vec![(1, 0)],
        vec![(0, 0), (0, 1), (1, 1)],
    )
    .unwrap()
}

#[test]
fn pendulum_taylor_error_order_and_residual_order() {
    let eps = [0.16, 0.08, 0.04, 0.02, 0.01];
    let x0 = dvector![0.6, -0.3];
    let delta = dvector![1.0, 0.7];
    let mut exact_sys = pendulum();
    let mut exact =
        PointwiseSdre::new(&exact_sys, pendulum_weights(), PointwiseOptions::default()).unwrap();
    for order in 0..=3 {
        for sep in [false, true] {
            let mut sys = pendulum();
            let expansion = if sep {
                Expansion::Separable(pendulum_basis())
            } else {
                Expansion::General
            };
            let opts = TaylorOptions {
                order,
                ..TaylorOptions::default()
            };
            let mut t =
                TaylorSdre::new(&mut sys, pendulum_weights(), &x0, opts, expansion).unwrap();
            let mut errs = Vec::new();
            let mut resid = Vec::new();
            for e in eps {
                let x = &x0 + &delta * e;
                exact.update(&mut exact_sys, &x).unwrap();
                t.update(&mut sys, &x).unwrap();
                errs.push(rel(t.riccati(), exact.riccati()));
                resid.push(care_residual(&t));
            }
            let s = slope(&eps, &errs);
            let sr = slope(&eps, &resid);
            let want = order as f64 + 1.0;
            assert!(
                approx::abs_diff_eq!(s, want, epsilon = 0.2),
                "order {order} sep {sep}: gain slope {s} {errs:?}"
            );
            assert!(
                approx::abs_diff_eq!(sr, want, epsilon = 0.2),
                "order {order} sep {sep}: residual slope {sr} {resid:?}"
            );
        }
    }
}

#[test]
fn separable_and_general_first_order_agree() {
    let x0 = dvector![0.2, 0.1];
    let mut s1 = pendulum();
    let mut s2 = pendulum();
    let opts = TaylorOptions::default();
    let mut g = TaylorSdre::new(
        &mut s1,
        pendulum_weights(),
        &x0,
        opts.clone(),
        Expansion::General,
    )
    .unwrap();
    let mut p = TaylorSdre::new(
        &mut s2,
        pendulum_weights(),
        &x0,
        opts,
        Expansion::Separable(pendulum_basis()),
    )
    .unwrap();
    for x in [dvector![0.5, -0.4], dvector![-0.3, 0.9], dvector![1.1, 0.0]] {
        g.update(&mut s1, &x).unwrap();
        p.update(&mut s2, &x).unwrap();
        assert!(
            rel(p.riccati(), g.riccati()) < 1e-12,
            "{}",
            rel(p.riccati(), g.riccati())
        );
        assert!(rel(&p.terms()[1], &g.terms()[1]) < 1e-11);
    }
}

#[test]
fn separable_rejects_variation_outside_basis() {
    let mut sys = pendulum();
    let narrow = SeparableBasis::entrywise(
        2,
        1,
        vec![(1, 0)],
        vec![(1, 0)],
        vec![(0, 0), (0, 1), (1, 1)],
    )
    .unwrap();
    let mut t = TaylorSdre::new(
        &mut sys,
        pendulum_weights(),
        &dvector![0.0, 0.0],
        TaylorOptions::default(),
        Expansion::Separable(narrow),
    )
    .unwrap();
    let err = t.update(&mut sys, &dvector![0.5, 0.5]).unwrap_err();
    assert!(matches!(err, SdreError::InvalidParameter { .. }), "{err}");
    assert!(err.to_string().contains("(1, 1)"), "{err}");
}

#[test]
fn pendulum_closed_loop_linearization_is_hurwitz() {
    let mut sys = pendulum();
    let mut ctl =
        PointwiseSdre::new(&sys, pendulum_weights(), PointwiseOptions::default()).unwrap();
    let mut tsys = pendulum();
    let mut tay = TaylorSdre::new(
        &mut tsys,
        pendulum_weights(),
        &dvector![0.0, 0.0],
        TaylorOptions {
            order: 2,
            ..TaylorOptions::default()
        },
        Expansion::General,
    )
    .unwrap();
    for i in 0..20 {
        let x = dvector![-1.5 + 0.15 * i as f64, 0.8 - 0.07 * i as f64];
        ctl.update(&mut sys, &x).unwrap();
        let acl = &ctl.sdc().a - &ctl.sdc().b * ctl.feedback();
        assert!(max_real_eig(&acl) < 0.0, "pointwise at {x}");
        assert!(care_residual(&ctl) < 1e-13);
        if x.norm() < 0.6 {
            tay.update(&mut tsys, &x).unwrap();
            let acl = &tay.sdc().a - &tay.sdc().b * tay.feedback();
            assert!(max_real_eig(&acl) < 0.0, "taylor at {x}");
        }
    }
}

#[test]
fn recentering_resets_the_expansion_and_bounds_the_error() {
    let mut sys = pendulum();
    let x0 = dvector![0.0, 0.0];
    let opts = TaylorOptions {
        order: 1,
        recenter: Some(RecenterPolicy { threshold: 0.1 }),
        ..TaylorOptions::default()
    };
    let mut t =
        TaylorSdre::new(&mut sys, pendulum_weights(), &x0, opts, Expansion::General).unwrap();
    let mut esys = pendulum();
    let mut exact =
        PointwiseSdre::new(&esys, pendulum_weights(), PointwiseOptions::default()).unwrap();
    let mut worst: f64 = 0.0;
    for i in 0..=60 {
        let x = dvector![0.03 * i as f64, 0.01 * i as f64];
        let info = t.update(&mut sys, &x).unwrap();
        exact.update(&mut esys, &x).unwrap();
        let e = rel(t.riccati(), exact.riccati());
        if info.recentered {
            assert!(
                e < 1e-12,
                "gain right after re-centering must be exact: {e}"
            );
            assert_eq!(t.expansion_point(), &x);
        }
        worst = worst.max(e);
    }
    assert!(t.recenter_count() >= 2, "{}", t.recenter_count());
    // Without re-centering the first-order error at the far end:
    let mut t2 = TaylorSdre::new(
        &mut sys,
        pendulum_weights(),
        &x0,
        TaylorOptions::default(),
        Expansion::General,
    )
    .unwrap();
    let xf = dvector![1.8, 0.6];
    t2.update(&mut sys, &xf).unwrap();
    exact.update(&mut esys, &xf).unwrap();
    let far = rel(t2.riccati(), exact.riccati());
    assert!(
        worst < far,
        "re-centering should bound the error: worst {worst}, far {far}"
    );
}

// ---------- linear systems: SDRE = LQR; Taylor terms vanish ----------

#[test]
fn double_integrator_closed_form() {
    let mut sys = LinearSystem::new(
        dmatrix![0.0, 1.0; 0.0, 0.0],
        dmatrix![0.0; 1.0],
        DMatrix::zeros(0, 2),
    )
    .unwrap();
    let (qp, qv, r): (f64, f64, f64) = (4.0, 1.0, 0.25);
    let w = weights(
        dmatrix![qp, 0.0; 0.0, qv],
        dmatrix![r],
        DMatrix::zeros(0, 0),
    );
    let mut ctl = PointwiseSdre::new(&sys, w, PointwiseOptions::default()).unwrap();
    ctl.update(&mut sys, &dvector![1.0, 2.0]).unwrap();
    // K12 = √(qp r), K22 = √(r(qv + 2K12)), K11 = K12 K22 / r
    let k12 = (qp * r).sqrt();
    let k22 = (r * (qv + 2.0 * k12)).sqrt();
    let k11 = k12 * k22 / r;
    let want = dmatrix![k11, k12; k12, k22];
    assert!(
        rel(ctl.riccati(), &want) < 1e-10,
        "{} vs {}",
        ctl.riccati(),
        want
    );
}

fn cases() -> u32 {
    std::env::var("FFSM_PROPTEST_CASES")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(48)
}

/// A controllable SISO companion system (4-chain, last row [0, 0, 0.629, 0]) found by the property
/// test below; an earlier ffsm-riccati returned NoStabilizingSolution for it (regression).
#[test]
fn riccati_regression_four_chain() {
    let mut a = DMatrix::zeros(4, 4);
    for i in 0..3 {
        a[(i, i + 1)] = 1.0;
    }
    a[(3, 2)] = 0.6293478805957472;
    let b = DMatrix::from_fn(4, 1, |i, _| if i == 3 { 1.0 } else { 0.0 });
    let w = weights(
        DMatrix::identity(4, 4),
        DMatrix::identity(1, 1) * 0.5,
        DMatrix::zeros(0, 0),
    );
    let mut sys = LinearSystem::new(a, b, DMatrix::zeros(0, 4)).unwrap();
    let mut p = PointwiseSdre::new(&sys, w, PointwiseOptions::default()).unwrap();
    p.update(&mut sys, &DVector::zeros(4)).unwrap();
    assert!(care_residual(&p) < 1e-10);
}

#[test]
fn linear_taylor_equals_pointwise_equals_lqr() {
    use proptest::test_runner::{Config, RngSeed, TestRunner};
    let ran = AtomicUsize::new(0);
    let mut runner = TestRunner::new(Config {
        cases: cases(),
        rng_seed: RngSeed::Fixed(0x5d3e),
        failure_persistence: None,
        ..Config::default()
    });
    let strategy = (
        1usize..6,
        1usize..3,
        proptest::collection::vec(-1.0f64..1.0, 36),
        proptest::collection::vec(-1.0f64..1.0, 12),
        0usize..4,
        proptest::collection::vec(-2.0f64..2.0, 6),
    );
    runner
        .run(&strategy, |(n, m, av, bv, order, xv)| {
            ran.fetch_add(1, Ordering::Relaxed);
            // Companion form (superdiagonal ones, random last row) with B's first column e_n:
            // controllable for any entries, open loop possibly unstable.
            let a = DMatrix::from_fn(n, n, |i, j| {
                if i + 1 == j {
                    1.0
                } else if i + 1 == n {
                    av[j]
                } else {
                    0.0
                }
            });
            let b = DMatrix::from_fn(n, m, |i, j| {
                if j == 0 {
                    if i + 1 == n { 1.0 } else { 0.0 }
                } else {
                    bv[i]
                }
            });
            let w = weights(
                DMatrix::identity(n, n),
                DMatrix::identity(m, m) * 0.5,
                DMatrix::zeros(0, 0),
            );
            let mut sys = LinearSystem::new(a.clone(), b.clone(), DMatrix::zeros(0, n)).unwrap();
            let x = DVector::from_fn(n, |i, _| xv[i]);
            let mut p = PointwiseSdre::new(&sys, w.clone(), PointwiseOptions::default()).unwrap();
            let res = p.update(&mut sys, &x);
            prop_assert!(res.is_ok(), "{res:?}");
            prop_assert!(
                care_residual(&p) < 1e-10,
                "residual {} info {res:?} K {}",
                care_residual(&p),
                p.riccati()
            );
            let acl = &a - &b * p.feedback();
            prop_assert!(max_real_eig(&acl) < 0.0);
            let opts = TaylorOptions {
                order,
                ..TaylorOptions::default()
            };
            let mut t =
                TaylorSdre::new(&mut sys, w, &DVector::zeros(n), opts, Expansion::General).unwrap();
            t.update(&mut sys, &x).unwrap();
            prop_assert!(rel(t.riccati(), p.riccati()) < 1e-10);
            for term in t.terms().iter().skip(1) {
                prop_assert!(term.norm() <= 1e-12 * p.riccati().norm());
            }
            Ok(())
        })
        .unwrap();
    let ran = ran.load(Ordering::Relaxed);
    assert!(ran > 0 && ran >= cases() as usize, "only {ran} cases ran");
}

// ---------- tracking law ----------

#[test]
fn tracking_reduces_to_regulator_at_zero_reference() {
    let mut sys = pendulum();
    let mut ctl =
        PointwiseSdre::new(&sys, pendulum_weights(), PointwiseOptions::default()).unwrap();
    let x = dvector![0.4, -0.2];
    let mut u_reg = DVector::zeros(1);
    ctl.regulate(&mut sys, &x, &mut u_reg).unwrap();
    for pen in [TorquePenalty::Deviation, TorquePenalty::Total] {
        let mut law = TrackingLaw::new(2, 1, pen);
        let mut u = DVector::zeros(1);
        law.control(
            &mut ctl,
            &mut sys,
            &x,
            &DVector::zeros(2),
            &DVector::zeros(1),
            None,
            &mut u,
        )
        .unwrap();
        approx::assert_relative_eq!(u[0], u_reg[0], epsilon = 1e-14, max_relative = 1e-14);
        assert_eq!(law.error(), &(-&x));
    }
}

/// Integrates ẋ = A x + B u with the tracking law (RK4 with u held per step) and returns the cost
/// ∫ eᵀQe + uᵀRu dt.
/// One classical RK4 step of ẋ = A x + B u with the input `u` held over the step.
fn rk4_held(a: &DMatrix<f64>, b: &DMatrix<f64>, u: &DVector<f64>, x: &mut DVector<f64>, dt: f64) {
    let f = |x: &DVector<f64>| a * x + b * u;
    let k1 = f(x);
    let k2 = f(&(&*x + &k1 * (dt / 2.0)));
    let k3 = f(&(&*x + &k2 * (dt / 2.0)));
    let k4 = f(&(&*x + &k3 * dt));
    *x += (k1 + k2 * 2.0 + k3 * 2.0 + k4) * (dt / 6.0);
}

fn lti_tracking_cost(use_ff: bool, pen: TorquePenalty) -> (f64, f64) {
    let a = dmatrix![0.0, 1.0; -1.0, -0.2];
    let b = dmatrix![0.0; 1.0];
    let (q1, q2) = (1.0, 0.1);
    let w = weights(
        dmatrix![q1, 0.0; 0.0, q2],
        dmatrix![1.0],
        DMatrix::zeros(0, 0),
    );
    let mut sys = LinearSystem::new(a.clone(), b.clone(), DMatrix::zeros(0, 2)).unwrap();
    let mut gain = PointwiseSdre::new(&sys, w, PointwiseOptions::default()).unwrap();
    let dt = 0.01;
    let steps = 1000;
    // Desired: x_d = [sin 2t, 2 cos 2t]; ẋ_d = A x_d + B u_d gives u_d = −3 sin 2t + 0.4 cos 2t.
    let desired: Vec<DesiredSample> = (0..=steps)
        .map(|k| {
            let t = k as f64 * dt;
            let xd = dvector![(2.0 * t).sin(), 2.0 * (2.0 * t).cos()];
            let ud = dvector![-3.0 * (2.0 * t).sin() + 0.4 * (2.0 * t).cos()];
            DesiredSample { t, x: xd, u: ud }
        })
        .collect();
    let sweep = CostateSweep::compute(&mut sys, &mut gain, &desired, pen).unwrap();
    let mut law = TrackingLaw::new(2, 1, pen);
    let mut x = desired[0].x.clone();
    let mut u = DVector::zeros(1);
    let mut lam = DVector::zeros(2);
    let mut cost = 0.0;
    let mut umax: f64 = 0.0;
    for d in desired.iter().take(steps) {
        sweep.at(d.t, &mut lam).unwrap();
        law.control(
            &mut gain,
            &mut sys,
            &x,
            &d.x,
            &d.u,
            use_ff.then_some(&lam),
            &mut u,
        )
        .unwrap();
        let e = &d.x - &x;
        cost += (q1 * e[0] * e[0] + q2 * e[1] * e[1] + u[0] * u[0]) * dt;
        umax = umax.max(u[0].abs());
        rk4_held(&a, &b, &u, &mut x, dt);
    }
    (cost, umax)
}

#[test]
fn costate_feedforward_lowers_the_total_cost() {
    // Paper cost (total torque penalised): the law with the swept λ_ff must beat pure error
    // feedback with inverse-dynamics feed-forward, which tracks but ignores the torque cost.
    let (c_fb, u_fb) = lti_tracking_cost(false, TorquePenalty::Deviation);
    let (c_ff, u_ff) = lti_tracking_cost(true, TorquePenalty::Total);
    assert!(
        c_ff < 0.9 * c_fb,
        "cost with feed-forward {c_ff}, feedback only {c_fb}"
    );
    assert!(
        u_ff < u_fb,
        "peak |u| with feed-forward {u_ff}, feedback only {u_fb}"
    );
}

#[test]
fn deviation_sweep_without_output_weight_is_zero_and_steady_state_matches() {
    let a = dmatrix![0.0, 1.0; -1.0, -0.2];
    let b = dmatrix![0.0; 1.0];
    let c = dmatrix![1.0, 0.5];
    let q = dmatrix![5.0, 0.0; 0.0, 1.0];
    let r = dmatrix![2.0];
    let mut sys = LinearSystem::new(a.clone(), b.clone(), DMatrix::zeros(0, 2)).unwrap();
    let mut gain = PointwiseSdre::new(
        &sys,
        weights(q.clone(), r.clone(), DMatrix::zeros(0, 0)),
        PointwiseOptions::default(),
    )
    .unwrap();
    let xd = dvector![1.0, 0.0];
    let ud = dvector![1.0];
    let desired: Vec<DesiredSample> = (0..=1600)
        .map(|k| DesiredSample {
            t: k as f64 * 0.05,
            x: xd.clone(),
            u: ud.clone(),
        })
        .collect();
    let sw =
        CostateSweep::compute(&mut sys, &mut gain, &desired, TorquePenalty::Deviation).unwrap();
    assert!(sw.values().iter().all(|l| l.norm() == 0.0));
    // Total penalty, constant reference: far from t_f the sweep reaches λ = A_cl⁻ᵀ r, r = −K B u_d.
    let sw = CostateSweep::compute(&mut sys, &mut gain, &desired, TorquePenalty::Total).unwrap();
    gain.update(&mut sys, &xd).unwrap();
    let acl = &a - &b * gain.feedback();
    let rr = -(gain.riccati() * &b * &ud);
    let lss = acl.transpose().try_inverse().unwrap() * rr;
    assert!(
        (&sw.values()[0] - &lss).norm() < 1e-9 * lss.norm(),
        "{} vs {}",
        sw.values()[0],
        lss
    );
    assert!(sw.values()[1600].norm() == 0.0);
    // Output weight S on y = C x with Deviation penalty: λ_ss = A_cl⁻ᵀ Ŝ x_d with Ŝ = CᵀSC.
    let mut sys2 = LinearSystem::new(a.clone(), b.clone(), c.clone()).unwrap();
    let s = dmatrix![3.0];
    let mut gain2 =
        PointwiseSdre::new(&sys2, weights(q, r, s.clone()), PointwiseOptions::default()).unwrap();
    let sw =
        CostateSweep::compute(&mut sys2, &mut gain2, &desired, TorquePenalty::Deviation).unwrap();
    gain2.update(&mut sys2, &xd).unwrap();
    let acl = &a - &b * gain2.feedback();
    let lss = acl.transpose().try_inverse().unwrap() * (c.transpose() * s * &c * &xd);
    assert!(
        (&sw.values()[0] - &lss).norm() < 1e-9 * lss.norm(),
        "{} vs {}",
        sw.values()[0],
        lss
    );
}

// ---------- bad input ----------

#[test]
fn bad_input_gives_typed_errors() {
    let mut sys = pendulum();
    let mut ctl =
        PointwiseSdre::new(&sys, pendulum_weights(), PointwiseOptions::default()).unwrap();
    let e = ctl.update(&mut sys, &dvector![1.0]).unwrap_err();
    assert!(matches!(e, SdreError::Dimension { .. }), "{e}");
    let e = ctl.update(&mut sys, &dvector![f64::NAN, 0.0]).unwrap_err();
    assert!(matches!(e, SdreError::NonFinite { .. }), "{e}");
    let e = Weights::new(1, 1, 0, dmatrix![1.0], dmatrix![-1.0], DMatrix::zeros(0, 0)).unwrap_err();
    assert!(matches!(e, SdreError::NotDefinite { what: "R", .. }), "{e}");
    let e = Weights::new(
        2,
        1,
        0,
        dmatrix![1.0, 2.0; 0.0, 1.0],
        dmatrix![1.0],
        DMatrix::zeros(0, 0),
    )
    .unwrap_err();
    assert!(
        matches!(e, SdreError::NotSymmetric { what: "Q", .. }),
        "{e}"
    );
    let e = Weights::new(
        2,
        1,
        0,
        dmatrix![1.0, 0.0; 0.0, -1.0],
        dmatrix![1.0],
        DMatrix::zeros(0, 0),
    )
    .unwrap_err();
    assert!(matches!(e, SdreError::NotDefinite { what: "Q", .. }), "{e}");
    let e = PointwiseSdre::new(&sys, scalar_weights(), PointwiseOptions::default()).unwrap_err();
    assert!(matches!(e, SdreError::Dimension { .. }), "{e}");
    // Uncontrollable-unstable system: the CARE has no stabilizing solution.
    let mut bad = LinearSystem::new(
        dmatrix![1.0, 0.0; 0.0, -1.0],
        dmatrix![0.0; 1.0],
        DMatrix::zeros(0, 2),
    )
    .unwrap();
    let w = weights(DMatrix::identity(2, 2), dmatrix![1.0], DMatrix::zeros(0, 0));
    let mut c = PointwiseSdre::new(&bad, w, PointwiseOptions::default()).unwrap();
    let e = c.update(&mut bad, &dvector![1.0, 1.0]).unwrap_err();
    assert!(matches!(e, SdreError::Riccati { .. }), "{e}");
    let _ = sys.state_dim();
}

// ---------- tracking law with a gain hold ----------

/// States along a short path, a desired state and input, and a feed-forward costate.
fn path() -> Vec<DVector<f64>> {
    (0..7)
        .map(|k| DVector::from_vec(vec![0.5 - 0.07 * k as f64, -0.2 + 0.05 * k as f64]))
        .collect()
}

#[test]
fn period_one_is_the_plain_law() {
    let x_des = DVector::from_vec(vec![0.1, 0.0]);
    let u_des = DVector::from_vec(vec![0.3]);
    let lam = DVector::from_vec(vec![0.05, -0.02]);
    for pen in [TorquePenalty::Deviation, TorquePenalty::Total] {
        let (mut s1, mut s2) = (pendulum(), pendulum());
        let mut g1 =
            PointwiseSdre::new(&s1, pendulum_weights(), PointwiseOptions::default()).unwrap();
        let mut g2 =
            PointwiseSdre::new(&s2, pendulum_weights(), PointwiseOptions::default()).unwrap();
        let mut plain = TrackingLaw::new(2, 1, pen);
        let mut held = TrackingLaw::with_gain_hold(2, 1, pen, 1).unwrap();
        assert_eq!(held.gain_update_period(), 1);
        for (k, x) in path().iter().enumerate() {
            let (mut u1, mut u2) = (DVector::zeros(1), DVector::zeros(1));
            plain
                .control(&mut g1, &mut s1, x, &x_des, &u_des, Some(&lam), &mut u1)
                .unwrap();
            held.control_held(k, &mut g2, &mut s2, x, &x_des, &u_des, Some(&lam), &mut u2)
                .unwrap();
            assert_eq!(u1, u2);
        }
    }
}

#[test]
fn a_longer_period_holds_k_and_b_between_updates() {
    let period = 3;
    let mut sys = pendulum();
    let mut gain =
        PointwiseSdre::new(&sys, pendulum_weights(), PointwiseOptions::default()).unwrap();
    let mut law = TrackingLaw::with_gain_hold(2, 1, TorquePenalty::Deviation, period).unwrap();
    let x_des = DVector::from_vec(vec![0.1, 0.0]);
    let u_des = DVector::from_vec(vec![0.3]);
    let r_inv = 1.0 / 0.7;
    let mut held: Option<(DMatrix<f64>, DMatrix<f64>)> = None;
    let mut reference =
        PointwiseSdre::new(&sys, pendulum_weights(), PointwiseOptions::default()).unwrap();
    let mut ref_sys = pendulum();
    for (k, x) in path().iter().enumerate() {
        if k % period == 0 {
            reference.update(&mut ref_sys, x).unwrap();
            held = Some((reference.riccati().clone(), reference.sdc().b.clone()));
        }
        let (kh, bh) = held.clone().unwrap();
        let mut u = DVector::zeros(1);
        law.control_held(k, &mut gain, &mut sys, x, &x_des, &u_des, None, &mut u)
            .unwrap();
        // u = u_des + R⁻¹ B_holdᵀ K_hold (x_des − x), with K and B of the last multiple of the
        // period.
        let e = &x_des - x;
        let expect = u_des[0] + r_inv * (bh.transpose() * (&kh * &e))[0];
        approx::assert_relative_eq!(u[0], expect, max_relative = 1e-9);
        // The every-step law differs once the state has moved away from the update state.
        if k % period != 0 {
            let mut fresh =
                PointwiseSdre::new(&sys, pendulum_weights(), PointwiseOptions::default()).unwrap();
            let mut plain = TrackingLaw::new(2, 1, TorquePenalty::Deviation);
            let mut u_plain = DVector::zeros(1);
            let mut s = pendulum();
            plain
                .control(&mut fresh, &mut s, x, &x_des, &u_des, None, &mut u_plain)
                .unwrap();
            assert!(
                (u_plain[0] - u[0]).abs() > 1e-9,
                "step {k}: hold had no effect"
            );
        }
    }
}

#[test]
fn a_held_step_before_any_update_and_a_zero_period_are_errors() {
    assert!(TrackingLaw::with_gain_hold(2, 1, TorquePenalty::Total, 0).is_err());
    let mut sys = pendulum();
    let mut gain =
        PointwiseSdre::new(&sys, pendulum_weights(), PointwiseOptions::default()).unwrap();
    let mut law = TrackingLaw::with_gain_hold(2, 1, TorquePenalty::Total, 4).unwrap();
    let mut u = DVector::zeros(1);
    let x = DVector::from_vec(vec![0.2, 0.1]);
    let e = law
        .control_held(
            1,
            &mut gain,
            &mut sys,
            &x,
            &x,
            &DVector::from_vec(vec![0.0]),
            None,
            &mut u,
        )
        .unwrap_err();
    assert!(e.to_string().contains("never updated"), "{e}");
    assert_eq!(sys.state_dim(), 2);
}

/// The trajectory `compute_with_prediction` plans is the one the law produces on the (here
/// linear, so exact) model: the Total-cost law run on the LTI system of `lti_tracking_cost`
/// (RK4, input held over each 1 ms step) stays within 1e-3 of the prediction over 10 s (exact
/// zero-order hold of the frozen closed loop, the feedback acting within the step: the gap is
/// first order in the step, 4.7e-3 at 10 ms), the predicted input matches the law's, and the
/// sweep is the one `compute` gives.
#[test]
fn the_predicted_trajectory_is_what_the_law_does_on_the_frozen_model() {
    let a = dmatrix![0.0, 1.0; -1.0, -0.2];
    let b = dmatrix![0.0; 1.0];
    let w = weights(
        dmatrix![1.0, 0.0; 0.0, 0.1],
        dmatrix![1.0],
        DMatrix::zeros(0, 0),
    );
    let mut sys = LinearSystem::new(a.clone(), b.clone(), DMatrix::zeros(0, 2)).unwrap();
    let mut gain = PointwiseSdre::new(&sys, w, PointwiseOptions::default()).unwrap();
    let dt = 0.001;
    let desired: Vec<DesiredSample> = (0..=10000)
        .map(|k| {
            let t = k as f64 * dt;
            DesiredSample {
                t,
                x: dvector![(2.0 * t).sin(), 2.0 * (2.0 * t).cos()],
                u: dvector![-3.0 * (2.0 * t).sin() + 0.4 * (2.0 * t).cos()],
            }
        })
        .collect();
    let plain = CostateSweep::compute(&mut sys, &mut gain, &desired, TorquePenalty::Total).unwrap();
    let (sweep, pred) = CostateSweep::compute_with_prediction(
        &mut sys,
        &mut gain,
        &desired,
        TorquePenalty::Total,
        &desired[0].x,
    )
    .unwrap();
    assert_eq!(plain.values(), sweep.values());
    let mut law = TrackingLaw::new(2, 1, TorquePenalty::Total);
    let (mut x, mut u, mut lam) = (desired[0].x.clone(), DVector::zeros(1), DVector::zeros(2));
    let (mut worst_x, mut worst_u) = (0.0f64, 0.0f64);
    for (k, d) in desired.iter().enumerate().take(10000) {
        worst_x = worst_x.max((&x - &pred.x[k]).norm());
        sweep.at(d.t, &mut lam).unwrap();
        law.control(&mut gain, &mut sys, &x, &d.x, &d.u, Some(&lam), &mut u)
            .unwrap();
        worst_u = worst_u.max((u[0] - pred.u[k][0]).abs());
        rk4_held(&a, &b, &u, &mut x, dt);
    }
    // the rate is the frozen model's at the predicted state
    let xd0 = &a * &pred.x[10] + &b * &pred.u[10];
    assert!(
        (&xd0 - &pred.xdot[10]).norm() < 1e-12,
        "{xd0} vs {}",
        pred.xdot[10]
    );
    assert!(worst_x < 1e-3, "state {worst_x}");
    assert!(worst_u < 1e-2, "input {worst_u}");
}

// ---------- a CARE far more sensitive to the state than the SDC matrices ----------

/// ẋ₁ = −100 x₁ + u₁, ẋ₂ = (a₂ + x₁) x₂ + u₂ with Q = diag(1, q₂), R = I: the SDC matrices vary
/// by |Δx₁| against ‖A_cl‖_F ≈ 100 (the fast mode), while the weakly weighted slow mode's
/// k₂ = a₂ + x₁ + √((a₂ + x₁)² + q₂) changes by about 1.7 |Δx₁| against ‖L₀‖_F ≈ 0.0055.
const A2: f64 = 1e-3;
const Q2: f64 = 1e-6;

fn sensitive_system() -> FnSystem<impl FnMut(&DVector<f64>, &mut SdcMatrices)> {
    FnSystem::new(2, 2, 0, |x: &DVector<f64>, out: &mut SdcMatrices| {
        out.a.fill(0.0);
        out.a[(0, 0)] = -100.0;
        out.a[(1, 1)] = A2 + x[0];
        out.b.fill_with_identity();
    })
    .unwrap()
}

#[test]
fn the_taylor_gain_recentres_when_its_correction_grows_and_its_closed_loop_stays_stable() {
    // along x₁ = 0 → −0.005 the variation stays below 5e-5, far under the threshold 0.01, and
    // the order-1 series alone reaches k₂ ≈ 0.0024 − 1.7·0.005 < a₂ + x₁ = −0.004: an unstable
    // slow mode; the correction bound re-centres long before
    let w = weights(
        dmatrix![1, 0; 0, Q2],
        DMatrix::identity(2, 2),
        DMatrix::zeros(0, 0),
    );
    for fast_path in [false, true] {
        let mut sys = sensitive_system();
        let opts = TaylorOptions {
            order: 1,
            recenter: Some(RecenterPolicy { threshold: 0.01 }),
            ..TaylorOptions::default()
        };
        let mut t = TaylorSdre::new(
            &mut sys,
            w.clone(),
            &dvector![0, 1],
            opts,
            Expansion::General,
        )
        .unwrap();
        let mut u = DVector::zeros(2);
        for i in 0..=50 {
            let x1 = -1e-4 * i as f64;
            let x = dvector![x1, 1];
            let a22 = A2 + x1;
            let exact = a22 + (a22 * a22 + Q2).sqrt();
            let k22 = if fast_path {
                // u = −K x, K diagonal here: u₂ = −k₂₂ · 1
                t.regulate(&mut sys, &x, &mut u).unwrap();
                -u[1]
            } else {
                t.update(&mut sys, &x).unwrap();
                t.riccati()[(1, 1)]
            };
            assert!(
                t.last_variation() < 1e-3,
                "variation {}",
                t.last_variation()
            );
            assert!(
                a22 - k22 < 0.0,
                "slow mode unstable at x1 = {x1}: a = {a22}, k = {k22} (exact {exact})"
            );
            // the series error stays a fraction of ‖L₀‖_F ≈ 0.0055 (the correction bound is 0.02 of it)
            assert!(
                (k22 - exact).abs() < 5e-5,
                "x1 = {x1}: k = {k22}, exact {exact}"
            );
        }
        assert!(
            t.recenter_count() >= 10,
            "{} re-centres",
            t.recenter_count()
        );
    }
}
