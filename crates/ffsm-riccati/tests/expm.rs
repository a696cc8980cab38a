//! The matrix exponential (`ExpmWorkspace`): closed forms on every Padé degree and with squarings, the group identity e^A e^{−A} = I, agreement with nalgebra's independent `Matrix::exp` on random matrices, and the typed errors.

mod common;

use approx::assert_relative_eq;
use common::*;
use faer::Mat;
use ffsm_riccati::{ExpmWorkspace, RiccatiError};

/// max |x − y| / max(1, max |y|).
fn rel(x: faer::MatRef<'_, f64>, y: faer::MatRef<'_, f64>) -> f64 {
    let mut d = 0.0f64;
    let mut m = 1.0f64;
    for j in 0..y.ncols() {
        for i in 0..y.nrows() {
            d = d.max((x[(i, j)] - y[(i, j)]).abs());
            m = m.max(y[(i, j)].abs());
        }
    }
    d / m
}

/// exp of a rotation generator θ·[[0, −1], [1, 0]] is the rotation by θ, and of a diagonal the
/// exponentials of its entries, at norms that take each degree (3, 5, 7, 9, 13) and squarings.
#[test]
fn closed_forms_on_every_degree_and_with_squarings() {
    let mut ws = ExpmWorkspace::new(2);
    for theta in [1e-3, 0.2, 0.9, 2.0, 5.0, 40.0, 300.0] {
        let a = Mat::from_fn(2, 2, |i, j| match (i, j) {
            (0, 1) => -theta,
            (1, 0) => theta,
            _ => 0.0,
        });
        let e = ws.expm(a.as_ref()).unwrap();
        let (c, s) = (theta.cos(), theta.sin());
        // the rotation's own conditioning: the squarings lose about θ·eps
        let tol = 4e-15 * theta.max(1.0);
        for (i, j, v) in [(0, 0, c), (0, 1, -s), (1, 0, s), (1, 1, c)] {
            assert!(
                (e[(i, j)] - v).abs() <= tol,
                "θ = {theta}: {} vs {v}",
                e[(i, j)]
            );
        }
        let d = Mat::from_fn(2, 2, |i, j| {
            if i == j {
                [-theta, 0.5 * theta][i]
            } else {
                0.0
            }
        });
        let e = ws.expm(d.as_ref()).unwrap();
        assert_relative_eq!(e[(0, 0)], (-theta).exp(), max_relative = 1e-13);
        assert_relative_eq!(e[(1, 1)], (0.5 * theta).exp(), max_relative = 1e-13);
        assert_eq!(e[(0, 1)], 0.0);
    }
    // a nilpotent Jordan block: e^N = I + N + N²/2 exactly representable
    let mut ws = ExpmWorkspace::new(3);
    let n = Mat::from_fn(3, 3, |i, j| if j == i + 1 { 2.0 } else { 0.0 });
    let e = ws.expm(n.as_ref()).unwrap();
    let want = Mat::from_fn(3, 3, |i, j| match j as i64 - i as i64 {
        0 => 1.0,
        1 => 2.0,
        2 => 2.0,
        _ => 0.0,
    });
    assert!(rel(e, want.as_ref()) < 1e-15, "{e:?}");
}

/// Random 15×15 matrices (the sweep's order) scaled to 1-norms from 1e-3 to 50: e^A e^{−A} = I,
/// and nalgebra's `Matrix::exp` (Al-Mohy & Higham 2009, another scaling rule) agrees.
#[test]
fn inverse_identity_and_nalgebra_agree_on_random_matrices() {
    let n = 15;
    let mut ws = ExpmWorkspace::new(n);
    let mut rng = Rng(42);
    for (k, norm) in [1e-3, 0.1, 0.5, 1.5, 4.0, 8.0, 12.0, 50.0]
        .iter()
        .enumerate()
    {
        let a0 = rng.mat(n, n);
        let n1 = (0..n)
            .map(|j| (0..n).map(|i| a0[(i, j)].abs()).sum::<f64>())
            .fold(0.0, f64::max);
        // a stable shift on every other case, as the sweep's closed loops are
        let shift = if k % 2 == 0 { 0.0 } else { -0.5 * norm };
        let a = Mat::from_fn(n, n, |i, j| {
            a0[(i, j)] * norm / n1 + if i == j { shift } else { 0.0 }
        });
        let e = ws.expm(a.as_ref()).unwrap().to_owned();
        let minus = Mat::from_fn(n, n, |i, j| -a[(i, j)]);
        let f = ws.expm(minus.as_ref()).unwrap().to_owned();
        let prod = &e * &f;
        let cond = 1.0 + (2.0 * norm).exp() * 1e-3;
        assert!(
            rel(prod.as_ref(), eye(n).as_ref()) < 1e-13 * cond,
            "norm {norm}: e^A e^-A"
        );
        let na = nalgebra::DMatrix::from_fn(n, n, |i, j| a[(i, j)]).exp();
        let nf = Mat::from_fn(n, n, |i, j| na[(i, j)]);
        assert!(
            rel(e.as_ref(), nf.as_ref()) < 1e-13,
            "norm {norm}: {:e}",
            rel(e.as_ref(), nf.as_ref())
        );
    }
}

#[test]
fn bad_input_is_a_typed_error() {
    let mut ws = ExpmWorkspace::new(2);
    let r = Mat::<f64>::zeros(2, 3);
    assert!(matches!(
        ws.expm(r.as_ref()),
        Err(RiccatiError::DimensionMismatch { .. })
    ));
    let mut nan = Mat::<f64>::zeros(2, 2);
    nan[(1, 0)] = f64::NAN;
    let e = ws.expm(nan.as_ref()).unwrap_err();
    assert!(
        matches!(e, RiccatiError::NonFinite { row: 1, col: 0, .. }),
        "{e}"
    );
    let empty = Mat::<f64>::zeros(0, 0);
    assert!(matches!(
        ws.expm(empty.as_ref()),
        Err(RiccatiError::Empty { .. })
    ));
    // another order re-sizes the workspace
    let one = Mat::from_fn(1, 1, |_, _| 1.0);
    assert_relative_eq!(
        ws.expm(one.as_ref()).unwrap()[(0, 0)],
        1f64.exp(),
        max_relative = 1e-15
    );
}
