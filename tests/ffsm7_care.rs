//! The 14-state SDRE Riccati problem of the paper's arm with the real H* at q_ini (a problem that
//! SLICOT SB02MD refuses without balancing), solved by ffsm-riccati and checked against its
//! closed form, its residual evaluated independently of the solver in nalgebra.

use faer::Mat;
use ffsm_dynamics::{Data, free_floating_terms};
use ffsm_riccati::{CareOptions, care};
use ffsm_spatial::Transform;
use ffsm_tests::{ffsm7_with_payload, q_ini};
use nalgebra::{DMatrix, SymmetricEigen};

const QP: f64 = 1e10;
const QV: f64 = 1e8;

/// H* of ffsm7 + payload at q_ini, base at the origin (H* does not depend on the base pose).
fn hstar_at_q_ini() -> DMatrix<f64> {
    let model = ffsm7_with_payload().expect("the shipped robot loads");
    let mut data = Data::new(&model);
    let ee = model.frame_index("ee").expect("ffsm7 has an `ee` frame");
    free_floating_terms(
        &model,
        &mut data,
        &Transform::identity(),
        &q_ini(),
        &[0.0; 7],
        ee,
    )
    .expect("free-floating terms at q_ini");
    data.ff.h_star.clone()
}

/// Closed form: with H* = V Λ Vᵀ the problem splits into 7 scalar double integrators
/// ÿ = u/λ with Q = diag(qp, qv), R = 1, whose CARE gives x₂ = λ√qp,
/// x₃ = λ√(2λ√qp + qv), x₁ = √qp·√(2λ√qp + qv); then X = diag(V, V) X_modal diag(V, V)ᵀ.
fn closed_form(h: &DMatrix<f64>) -> DMatrix<f64> {
    let n = h.nrows();
    let eig = SymmetricEigen::new(h.clone());
    let v = &eig.eigenvectors;
    let mut x = DMatrix::zeros(2 * n, 2 * n);
    for (k, &lam) in eig.eigenvalues.iter().enumerate() {
        let s = (2.0 * lam * QP.sqrt() + QV).sqrt();
        let (x1, x2, x3) = (QP.sqrt() * s, lam * QP.sqrt(), lam * s);
        let vk = v.column(k);
        let outer = vk * vk.transpose();
        let mut blk = x.view_mut((0, 0), (n, n));
        blk += &outer * x1;
        let mut blk = x.view_mut((0, n), (n, n));
        blk += &outer * x2;
        let mut blk = x.view_mut((n, 0), (n, n));
        blk += &outer * x2;
        let mut blk = x.view_mut((n, n), (n, n));
        blk += &outer * x3;
    }
    x
}

fn to_faer(m: &DMatrix<f64>) -> Mat<f64> {
    Mat::from_fn(m.nrows(), m.ncols(), |i, j| m[(i, j)])
}

fn to_na(m: &Mat<f64>) -> DMatrix<f64> {
    DMatrix::from_fn(m.nrows(), m.ncols(), |i, j| m[(i, j)])
}

/// The relative residual of docs/conventions.md evaluated in nalgebra, independently of the
/// solver: `Res = AᵀX + XA − (XB)R⁻¹(XB)ᵀ + Q`, `‖Res‖₁ / (‖Q‖₁ + ‖AᵀX + XA‖₁ + ‖XGX‖₁)`.
fn independent_residual(
    a: &Mat<f64>,
    b: &Mat<f64>,
    q: &Mat<f64>,
    r: &Mat<f64>,
    x: &Mat<f64>,
) -> f64 {
    let (a, b, q, r, x) = (to_na(a), to_na(b), to_na(q), to_na(r), to_na(x));
    let rinv = r.try_inverse().expect("R is invertible");
    let xb = &x * &b;
    let xgx = &xb * rinv * xb.transpose();
    let lin = a.transpose() * &x + &x * &a;
    let res = &lin - &xgx + &q;
    let norm1 = |m: &DMatrix<f64>| {
        m.column_iter()
            .map(|c| c.iter().map(|v| v.abs()).sum::<f64>())
            .fold(0.0, f64::max)
    };
    norm1(&res) / (norm1(&q) + norm1(&lin) + norm1(&xgx))
}

#[test]
fn ffsm7_sdre_care_at_q_ini_meets_the_residual_goal() {
    let h = hstar_at_q_ini();
    let n = h.nrows();
    assert_eq!(n, 7);
    let eig = SymmetricEigen::new(h.clone()).eigenvalues;
    let (lo, hi) = (eig.min(), eig.max());
    // eig(H*) at q_ini spans 6.7e2 to 1.15e6 (this test pins the measured spread).
    assert!(
        (6.0e2..7.5e2).contains(&lo) && (1.1e6..1.2e6).contains(&hi),
        "{lo} {hi}"
    );

    let hinv = h.clone().try_inverse().expect("H* is positive definite");
    let a = Mat::from_fn(
        2 * n,
        2 * n,
        |i, j| if i < n && j == i + n { 1.0 } else { 0.0 },
    );
    let b = Mat::from_fn(2 * n, n, |i, j| if i >= n { hinv[(i - n, j)] } else { 0.0 });
    let q = Mat::from_fn(2 * n, 2 * n, |i, j| match (i == j, i < n) {
        (true, true) => QP,
        (true, false) => QV,
        _ => 0.0,
    });
    let r = Mat::<f64>::identity(n, n);

    let sol = care(
        a.as_ref(),
        b.as_ref(),
        q.as_ref(),
        r.as_ref(),
        &CareOptions::default(),
    )
    .expect("the FFSM CARE is solvable");
    assert!(
        sol.relative_residual <= 1e-13,
        "residual {:e}",
        sol.relative_residual
    );
    let rr = independent_residual(&a, &b, &q, &r, &sol.x);
    assert!(rr <= 1e-13, "independent residual {rr:e}");
    assert!(sol.closed_loop_max_real < 0.0);

    let exact = to_faer(&closed_form(&h));
    let scale = (0..2 * n)
        .flat_map(|i| (0..2 * n).map(move |j| (i, j)))
        .map(|(i, j)| exact[(i, j)].abs())
        .fold(0.0, f64::max);
    let mut diff = 0.0f64;
    for i in 0..2 * n {
        for j in 0..2 * n {
            diff = diff.max((sol.x[(i, j)] - exact[(i, j)]).abs());
            assert_eq!(sol.x[(i, j)], sol.x[(j, i)], "X must be exactly symmetric");
        }
    }
    eprintln!(
        "ffsm7 CARE at q_ini: relative residual {:e} (independent {rr:e}), closed-form difference {:e}, method {:?}",
        sol.relative_residual,
        diff / scale,
        sol.method
    );
    assert!(
        diff / scale < 1e-10,
        "relative difference from the closed form {:e}",
        diff / scale
    );
}
