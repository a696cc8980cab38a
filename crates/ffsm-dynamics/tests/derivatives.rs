//! The analytical derivatives against central finite differences and against identities, on random kinematic trees and on the paper's ffsm7 arm with its payload.
//!
//! Finite differences perturb the base pose along the documented tangent (`p ← p + ε e_k`,
//! `R ← exp(ε [e_k]×) R`, docs/conventions.md "Derivatives") and every other input directly; a
//! matrix passes when its largest entry error is at most `1e-6` of its largest entry. The
//! identities: `∂q̈/∂τ · H = I`; `∂q̈/∂x = −H⁻¹ ∂τ/∂x` with the RNEA derivatives evaluated
//! separately at the ABA's accelerations; the reduced derivatives rebuilt from the full ones
//! through the zero-momentum base twist and the zero-wrench base acceleration.

mod common;

use common::{State, chain_and_state, ffsm7, model_and_state, rotate, run, state};
use ffsm_dynamics::*;
use ffsm_spatial::{Force, Motion, Transform, Vec3};
use nalgebra::{DMatrix, DVector};
use proptest::prelude::*;
use proptest::test_runner::TestCaseError;

const NS: std::ops::RangeInclusive<usize> = 1..=10;
const TOL: f64 = 1e-6;

/// Largest entry error relative to the largest entry of either matrix.
fn rel_err(a: &DMatrix<f64>, b: &DMatrix<f64>) -> f64 {
    let scale = a.amax().max(b.amax());
    if scale == 0.0 {
        return 0.0;
    }
    (a - b).amax() / scale
}

fn check(what: &str, analytic: &DMatrix<f64>, fd: &DMatrix<f64>) -> Result<(), TestCaseError> {
    let e = rel_err(analytic, fd);
    prop_assert!(
        e <= TOL,
        "{what}: relative error {e:e}\nanalytic {analytic:.6e}\nfinite differences {fd:.6e}\ndifference {:.3e}",
        analytic - fd
    );
    Ok(())
}

/// The full configuration `[δp; δθ; q]` moved by `dx` (left perturbation of the base pose).
fn moved(s: &State, dx: &DVector<f64>) -> (Transform, Vec<f64>) {
    let dp = Vec3::new(dx[0], dx[1], dx[2]);
    let dth = Vec3::new(dx[3], dx[4], dx[5]);
    let pose = Transform::new(rotate(&dth, &s.pose.rot), s.pose.trans + dp);
    let q = s.q.iter().enumerate().map(|(i, q)| q + dx[6 + i]).collect();
    (pose, q)
}

/// Fourth-order central differences of `f` (values of length `rows`) over `cols` inputs, step
/// `h`: `(8(f(h) − f(−h)) − (f(2h) − f(−2h))) / 12h`, truncation `O(h⁴)`, so that a step large
/// enough to keep rounding small (the ffsm7 mass matrix spans many decades) stays accurate.
fn central(
    rows: usize,
    cols: usize,
    h: f64,
    mut f: impl FnMut(usize, f64) -> DVector<f64>,
) -> DMatrix<f64> {
    let mut out = DMatrix::zeros(rows, cols);
    for c in 0..cols {
        let d1 = f(c, h) - f(c, -h);
        let d2 = f(c, 2.0 * h) - f(c, -2.0 * h);
        out.column_mut(c).copy_from(&((d1 * 8.0 - d2) / (12.0 * h)));
    }
    out
}

fn unit(n: usize, c: usize, e: f64) -> DVector<f64> {
    let mut v = DVector::zeros(n);
    v[c] = e;
    v
}

fn stack(top: &Motion, rest: &[f64]) -> DVector<f64> {
    let mut v = DVector::zeros(6 + rest.len());
    v.rows_mut(0, 6).copy_from(&top.to_vector());
    v.rows_mut(6, rest.len()).copy_from_slice(rest);
    v
}

fn split(v: &DVector<f64>) -> (Motion, Vec<f64>) {
    (
        Motion::new(Vec3::new(v[0], v[1], v[2]), Vec3::new(v[3], v[4], v[5])),
        v.rows(6, v.len() - 6).iter().copied().collect(),
    )
}

fn rnea_vec(
    m: &Model,
    d: &mut Data,
    pose: &Transform,
    q: &[f64],
    v: &DVector<f64>,
    a: &DVector<f64>,
) -> DVector<f64> {
    let (tw, qd) = split(v);
    let (acc, qdd) = split(a);
    rnea(m, d, pose, q, &tw, &qd, &acc, &qdd).unwrap();
    let f = d.base_wrench;
    let mut out = DVector::zeros(6 + qd.len());
    out.rows_mut(0, 3).copy_from(&f.lin);
    out.rows_mut(3, 3).copy_from(&f.ang);
    out.rows_mut(6, qd.len()).copy_from(&d.tau);
    out
}

fn aba_vec(
    m: &Model,
    d: &mut Data,
    pose: &Transform,
    q: &[f64],
    v: &DVector<f64>,
    t: &DVector<f64>,
) -> DVector<f64> {
    let (tw, qd) = split(v);
    let (w, tau) = split(t);
    let wrench = Force::new(w.lin, w.ang);
    aba(m, d, pose, q, &tw, &qd, &tau, &wrench).unwrap();
    stack(&d.base_acc, d.qdd.as_slice())
}

fn check_full(m: &Model, s: &State) -> Result<(), TestCaseError> {
    let n = m.nq();
    let nn = 6 + n;
    let mut d = Data::new(m);
    let v = stack(&s.twist, &s.qd);
    let a = stack(&s.acc, &s.qdd);
    rnea_derivatives(m, &mut d, &s.pose, &s.q, &s.twist, &s.qd, &s.acc, &s.qdd).unwrap();
    let dd = d.deriv.clone();
    // the values agree with rnea
    let direct = rnea_vec(m, &mut Data::new(m), &s.pose, &s.q, &v, &a);
    check(
        "rnea value",
        &DMatrix::from_column_slice(nn, 1, direct.as_slice()),
        &DMatrix::from_column_slice(nn, 1, &{
            let mut x = vec![
                d.base_wrench.lin.x,
                d.base_wrench.lin.y,
                d.base_wrench.lin.z,
                d.base_wrench.ang.x,
                d.base_wrench.ang.y,
                d.base_wrench.ang.z,
            ];
            x.extend(d.tau.iter());
            x
        }),
    )?;
    let mut w = Data::new(m);
    let h = 1e-3;
    let fd_q = central(nn, nn, h, |c, e| {
        let (pose, q) = moved(s, &unit(nn, c, e));
        rnea_vec(m, &mut w, &pose, &q, &v, &a)
    });
    check("drnea_dq", &dd.drnea_dq, &fd_q)?;
    let fd_v = central(nn, nn, h, |c, e| {
        rnea_vec(m, &mut w, &s.pose, &s.q, &(&v + unit(nn, c, e)), &a)
    });
    check("drnea_dv", &dd.drnea_dv, &fd_v)?;
    // linear in a, τ: a unit step is exact up to rounding
    let fd_a = central(nn, nn, 1.0, |c, e| {
        rnea_vec(m, &mut w, &s.pose, &s.q, &v, &(&a + unit(nn, c, e)))
    });
    check("mass (∂/∂a)", &dd.mass, &fd_a)?;

    // ABA
    let t = stack(
        &Motion::new(Vec3::new(0.3, -0.2, 0.1), Vec3::new(-0.1, 0.2, 0.05)),
        &s.tau,
    );
    let (tw0, tau) = split(&t);
    let wrench = Force::new(tw0.lin, tw0.ang);
    aba_derivatives(m, &mut d, &s.pose, &s.q, &s.twist, &s.qd, &tau, &wrench).unwrap();
    let ad = d.deriv.clone();
    let fd_q = central(nn, nn, h, |c, e| {
        let (pose, q) = moved(s, &unit(nn, c, e));
        aba_vec(m, &mut w, &pose, &q, &v, &t)
    });
    check("daba_dq", &ad.daba_dq, &fd_q)?;
    let fd_v = central(nn, nn, h, |c, e| {
        aba_vec(m, &mut w, &s.pose, &s.q, &(&v + unit(nn, c, e)), &t)
    });
    check("daba_dv", &ad.daba_dv, &fd_v)?;
    let fd_t = central(nn, nn, 1.0, |c, e| {
        aba_vec(m, &mut w, &s.pose, &s.q, &v, &(&t + unit(nn, c, e)))
    });
    check("daba_dtau", &ad.daba_dtau, &fd_t)?;
    // identities: ∂q̈/∂τ · H = I; ∂q̈/∂x = −H⁻¹ ∂τ/∂x with the RNEA derivatives at the ABA's
    // accelerations, computed separately
    check(
        "daba_dtau · H",
        &(&ad.daba_dtau * &ad.mass),
        &DMatrix::identity(nn, nn),
    )?;
    let (acc, qdd) = (d.base_acc, d.qdd.as_slice().to_vec());
    let mut d2 = Data::new(m);
    rnea_derivatives(m, &mut d2, &s.pose, &s.q, &s.twist, &s.qd, &acc, &qdd).unwrap();
    check(
        "H · daba_dq = −drnea_dq",
        &(&d2.deriv.mass * &ad.daba_dq),
        &(-&d2.deriv.drnea_dq),
    )?;
    check(
        "H · daba_dv = −drnea_dv",
        &(&d2.deriv.mass * &ad.daba_dv),
        &(-&d2.deriv.drnea_dv),
    )?;
    Ok(())
}

/// `τ* = H* q̈ + c*` at `(q, q̇)` (zero momentum), by `free_floating_terms`.
fn tau_star(
    m: &Model,
    d: &mut Data,
    pose: &Transform,
    q: &[f64],
    qd: &[f64],
    qdd: &[f64],
) -> DVector<f64> {
    free_floating_terms(m, d, pose, q, qd, 0).unwrap();
    &d.ff.h_star * DVector::from_column_slice(qdd) + &d.ff.c_star
}

fn check_reduced(m: &Model, s: &State) -> Result<(), TestCaseError> {
    let n = m.nq();
    let mut d = Data::new(m);
    let mut w = Data::new(m);
    let h = 1e-3;
    let shift = |x: &[f64], c: usize, e: f64| -> Vec<f64> {
        let mut y = x.to_vec();
        y[c] += e;
        y
    };
    reduced_inverse_derivatives(m, &mut d, &s.pose, &s.q, &s.qd, &s.qdd).unwrap();
    let rd = d.deriv.clone();
    let ts = tau_star(m, &mut w, &s.pose, &s.q, &s.qd, &s.qdd);
    check(
        "tau* value",
        &DMatrix::from_column_slice(n, 1, d.tau.as_slice()),
        &DMatrix::from_column_slice(n, 1, ts.as_slice()),
    )?;
    let fd_q = central(n, n, h, |c, e| {
        tau_star(m, &mut w, &s.pose, &shift(&s.q, c, e), &s.qd, &s.qdd)
    });
    check("dtau_star_dq", &rd.dtau_star_dq, &fd_q)?;
    let fd_v = central(n, n, h, |c, e| {
        tau_star(m, &mut w, &s.pose, &s.q, &shift(&s.qd, c, e), &s.qdd)
    });
    check("dtau_star_dqd", &rd.dtau_star_dqd, &fd_v)?;
    let twist = |w: &mut Data, q: &[f64]| {
        let t = zero_momentum_base_twist(m, w, &s.pose, q, &s.qd).unwrap();
        DVector::from_column_slice(t.to_vector().as_slice())
    };
    let fd_b = central(6, n, h, |c, e| twist(&mut w, &shift(&s.q, c, e)));
    check("dbase_twist_dq", &rd.dbase_twist_dq, &fd_b)?;

    // forward
    reduced_forward_derivatives(m, &mut d, &s.pose, &s.q, &s.qd, &s.tau).unwrap();
    let fdv = d.deriv.clone();
    let qdd_of = |w: &mut Data, q: &[f64], qd: &[f64], tau: &[f64]| {
        reduced_forward_dynamics(m, w, &s.pose, q, qd, tau).unwrap();
        w.qdd.clone()
    };
    let fd_q = central(n, n, h, |c, e| {
        qdd_of(&mut w, &shift(&s.q, c, e), &s.qd, &s.tau)
    });
    check("dqdd_star_dq", &fdv.dqdd_star_dq, &fd_q)?;
    let fd_v = central(n, n, h, |c, e| {
        qdd_of(&mut w, &s.q, &shift(&s.qd, c, e), &s.tau)
    });
    check("dqdd_star_dqd", &fdv.dqdd_star_dqd, &fd_v)?;
    let fd_t = central(n, n, 1.0, |c, e| {
        qdd_of(&mut w, &s.q, &s.qd, &shift(&s.tau, c, e))
    });
    check("dqdd_star_dtau", &fdv.dqdd_star_dtau, &fd_t)?;

    // the reduced derivatives from the full ones: at ẋ_b = J_bm q̇ and the base acceleration of
    // zero base wrench, dτ*/dx = [∂τ/∂x + ∂τ/∂ẋ_b·V_x] − H_bmᵀH_b⁻¹[∂F_b/∂x + ∂F_b/∂ẋ_b·V_x]
    // with V_q̇ = J_bm, V_q = ∂(J_bm q̇)/∂q
    free_floating_terms(m, &mut w, &s.pose, &s.q, &s.qd, 0).unwrap();
    let ff = w.ff.clone();
    let hb_inv = ff.h_b.try_inverse().unwrap();
    let xb_dd = -hb_inv * (&ff.h_bm * DVector::from_column_slice(&s.qdd) + ff.c_b);
    let acc = Motion::new(
        Vec3::new(xb_dd[0], xb_dd[1], xb_dd[2]),
        Vec3::new(xb_dd[3], xb_dd[4], xb_dd[5]),
    );
    rnea_derivatives(
        m,
        &mut w,
        &s.pose,
        &s.q,
        &ff.base_twist,
        &s.qd,
        &acc,
        &s.qdd,
    )
    .unwrap();
    let full = w.deriv.clone();
    let hb_inv_d = DMatrix::from_fn(6, 6, |i, j| hb_inv[(i, j)]);
    let proj = -(ff.h_bm.transpose() * hb_inv_d); // −H_bmᵀ H_b⁻¹
    let rebuild = |dx: DMatrix<f64>, dfx: DMatrix<f64>, vx: &DMatrix<f64>, src: &DMatrix<f64>| {
        let tau_v = src.view((6, 0), (n, 6)).clone_owned();
        let fb_v = src.view((0, 0), (6, 6)).clone_owned();
        (dx + &tau_v * vx) + &proj * (dfx + &fb_v * vx)
    };
    let via_full_qd = rebuild(
        full.drnea_dv.view((6, 6), (n, n)).clone_owned(),
        full.drnea_dv.view((0, 6), (6, n)).clone_owned(),
        &ff.j_bm,
        &full.drnea_dv,
    );
    check(
        "dtau_star_dqd via the full derivatives",
        &rd.dtau_star_dqd,
        &via_full_qd,
    )?;
    let dq_tau = full.drnea_dq.view((6, 6), (n, n)).clone_owned();
    let dq_fb = full.drnea_dq.view((0, 6), (6, n)).clone_owned();
    let via_full_q = {
        let tau_v = full.drnea_dv.view((6, 0), (n, 6)).clone_owned();
        let fb_v = full.drnea_dv.view((0, 0), (6, 6)).clone_owned();
        (dq_tau + &tau_v * &rd.dbase_twist_dq) + &proj * (dq_fb + &fb_v * &rd.dbase_twist_dq)
    };
    check(
        "dtau_star_dq via the full derivatives",
        &rd.dtau_star_dq,
        &via_full_q,
    )?;
    Ok(())
}

#[test]
fn full_derivatives_match_finite_differences_on_random_trees() {
    run("full_derivatives", 48, model_and_state(NS), |(m, s)| {
        check_full(&m, &s)
    });
}

/// Serial chains of 10 to 20 joints (the serial-chain paths of the pair loop, by entries and,
/// from 16 joints, by columns; longer than the random trees).
#[test]
fn full_and_reduced_derivatives_match_finite_differences_on_random_chains() {
    run(
        "chain_derivatives",
        12,
        chain_and_state(10..=20),
        |(m, s)| {
            check_full(&m, &s)?;
            check_reduced(&m, &s)
        },
    );
}

#[test]
fn reduced_derivatives_match_finite_differences_on_random_trees() {
    run("reduced_derivatives", 48, model_and_state(NS), |(m, s)| {
        check_reduced(&m, &s)
    });
}

#[test]
fn derivatives_match_finite_differences_on_ffsm7_with_payload() {
    let m = ffsm7();
    run("ffsm7_derivatives", 8, state(m.nq()), |s| {
        check_full(&m, &s)?;
        check_reduced(&m, &s)
    });
}
