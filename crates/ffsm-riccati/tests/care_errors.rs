//! Every typed refusal of the CARE solvers, triggered by the input that causes it.

mod common;

use common::*;
use faer::Mat;
use ffsm_riccati::{CareOptions, RiccatiError, care, care_relative_residual, care_warm};

fn run(
    a: &Mat<f64>,
    b: &Mat<f64>,
    q: &Mat<f64>,
    r: &Mat<f64>,
) -> Result<ffsm_riccati::CareSolution, RiccatiError> {
    care(
        a.as_ref(),
        b.as_ref(),
        q.as_ref(),
        r.as_ref(),
        &CareOptions::default(),
    )
}

fn di() -> (Mat<f64>, Mat<f64>, Mat<f64>, Mat<f64>) {
    (
        from_rows(&[&[0.0, 1.0], &[0.0, 0.0]]),
        from_rows(&[&[0.0], &[1.0]]),
        eye(2),
        eye(1),
    )
}

#[test]
fn dimension_mismatches() {
    let (a, b, q, r) = di();
    let e = run(&Mat::zeros(2, 3), &b, &q, &r).unwrap_err();
    assert!(
        matches!(e, RiccatiError::DimensionMismatch { what: "A", .. }),
        "{e}"
    );
    let e = run(&a, &Mat::zeros(3, 1), &q, &r).unwrap_err();
    assert!(
        matches!(e, RiccatiError::DimensionMismatch { what: "B", .. }),
        "{e}"
    );
    let e = run(&a, &b, &eye(3), &r).unwrap_err();
    assert!(
        matches!(e, RiccatiError::DimensionMismatch { what: "Q", .. }),
        "{e}"
    );
    let e = run(&a, &b, &q, &eye(2)).unwrap_err();
    assert!(
        matches!(e, RiccatiError::DimensionMismatch { what: "R", .. }),
        "{e}"
    );
    let e = run(&Mat::zeros(0, 0), &Mat::zeros(0, 1), &Mat::zeros(0, 0), &r).unwrap_err();
    assert!(matches!(e, RiccatiError::Empty { what: "A" }), "{e}");
    let e = run(&a, &Mat::zeros(2, 0), &q, &Mat::zeros(0, 0)).unwrap_err();
    assert!(matches!(e, RiccatiError::Empty { .. }), "{e}");
    let e = care_warm(
        a.as_ref(),
        b.as_ref(),
        q.as_ref(),
        r.as_ref(),
        eye(3).as_ref(),
        &CareOptions::default(),
    )
    .unwrap_err();
    assert!(
        matches!(e, RiccatiError::DimensionMismatch { what: "X0", .. }),
        "{e}"
    );
    assert!(
        care_relative_residual(
            a.as_ref(),
            b.as_ref(),
            q.as_ref(),
            r.as_ref(),
            eye(3).as_ref()
        )
        .is_nan()
    );
}

#[test]
fn non_finite_inputs() {
    let (a, b, q, r) = di();
    for (k, bad) in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY]
        .into_iter()
        .enumerate()
    {
        let mut a2 = a.clone();
        a2[(1, 0)] = bad;
        let e = run(&a2, &b, &q, &r).unwrap_err();
        assert!(
            matches!(
                e,
                RiccatiError::NonFinite {
                    what: "A",
                    row: 1,
                    col: 0,
                    ..
                }
            ),
            "{k}: {e}"
        );
        let mut b2 = b.clone();
        b2[(1, 0)] = bad;
        assert!(matches!(
            run(&a, &b2, &q, &r).unwrap_err(),
            RiccatiError::NonFinite { what: "B", .. }
        ));
        let mut q2 = q.clone();
        q2[(0, 0)] = bad;
        assert!(matches!(
            run(&a, &b, &q2, &r).unwrap_err(),
            RiccatiError::NonFinite { what: "Q", .. }
        ));
        let mut r2 = r.clone();
        r2[(0, 0)] = bad;
        assert!(matches!(
            run(&a, &b, &q, &r2).unwrap_err(),
            RiccatiError::NonFinite { what: "R", .. }
        ));
        let mut x0 = eye(2);
        x0[(0, 1)] = bad;
        let e = care_warm(
            a.as_ref(),
            b.as_ref(),
            q.as_ref(),
            r.as_ref(),
            x0.as_ref(),
            &CareOptions::default(),
        )
        .unwrap_err();
        assert!(
            matches!(e, RiccatiError::NonFinite { what: "X0", .. }),
            "{e}"
        );
    }
    let e = RiccatiError::NonFinite {
        what: "A",
        row: 1,
        col: 0,
        value: f64::NAN,
    };
    assert!(e.to_string().contains("A[1, 0]"), "{e}");
}

#[test]
fn r_not_symmetric_positive_definite() {
    let (a, _, q, _) = di();
    let b2 = from_rows(&[&[0.0, 1.0], &[1.0, 0.0]]);
    // the failing pivot and its value r_jj − Σ_{k<j} l_jk²
    for (r, want_index, want_pivot) in [
        (from_rows(&[&[-1.0, 0.0], &[0.0, 1.0]]), 0, -1.0), // negative
        (from_rows(&[&[1.0, 2.0], &[2.0, 1.0]]), 1, -3.0),  // indefinite
        (from_rows(&[&[1.0, 1.0], &[1.0, 1.0]]), 1, 0.0),   // singular
        (Mat::zeros(2, 2), 0, 0.0),
    ] {
        let e = run(&a, &b2, &q, &r).unwrap_err();
        let RiccatiError::RNotPositiveDefinite { index, pivot } = e else {
            panic!("{e}");
        };
        assert_eq!(index, want_index, "{e}");
        approx::assert_abs_diff_eq!(pivot, want_pivot, epsilon = 1e-15);
    }
    let e = run(&a, &b2, &q, &from_rows(&[&[1.0, 0.5], &[0.0, 1.0]])).unwrap_err();
    assert!(
        matches!(
            e,
            RiccatiError::NotSymmetric {
                what: "R",
                row: 1,
                col: 0,
                ..
            }
        ),
        "{e}"
    );
    let e = run(&a, &b2, &from_rows(&[&[1.0, 1e-3], &[0.0, 1.0]]), &eye(2)).unwrap_err();
    assert!(
        matches!(e, RiccatiError::NotSymmetric { what: "Q", .. }),
        "{e}"
    );
}

#[test]
fn imaginary_axis_eigenvalues() {
    // Undamped oscillator with no input: the modes ±i stay in the Hamiltonian spectrum.
    let osc = from_rows(&[&[0.0, 1.0], &[-1.0, 0.0]]);
    let e = run(&osc, &from_rows(&[&[0.0], &[0.0]]), &eye(2), &eye(1)).unwrap_err();
    assert!(
        matches!(e, RiccatiError::ImaginaryAxisEigenvalues { .. }),
        "{e}"
    );
    // Controllable but unobservable oscillator (Q = 0): (Q, A) not detectable on the axis.
    let e = run(
        &osc,
        &from_rows(&[&[0.0], &[1.0]]),
        &Mat::zeros(2, 2),
        &eye(1),
    )
    .unwrap_err();
    assert!(
        matches!(e, RiccatiError::ImaginaryAxisEigenvalues { .. }),
        "{e}"
    );
    // CAREX 2.5 at ε = 0: Hamiltonian eigenvalues exactly ±i.
    let a = from_rows(&[&[3.0, 1.0], &[4.0, 2.0]]);
    let q = from_rows(&[&[-11.0, -5.0], &[-5.0, -2.0]]);
    let e = run(&a, &from_rows(&[&[1.0], &[1.0]]), &q, &eye(1)).unwrap_err();
    assert!(
        matches!(e, RiccatiError::ImaginaryAxisEigenvalues { .. }),
        "{e}"
    );
    assert!(e.to_string().contains("imaginary axis"));
}

#[test]
fn no_stabilizing_solution_when_unstabilizable() {
    // The mode at +1 is not reachable from the input.
    let a = diag(&[1.0, -1.0]);
    let e = run(&a, &from_rows(&[&[0.0], &[1.0]]), &eye(2), &eye(1)).unwrap_err();
    assert!(
        matches!(e, RiccatiError::NoStabilizingSolution { .. }),
        "{e}"
    );
    // Same, hidden by a rotation of the state (U11 numerically, not exactly, singular).
    let mut rng = Rng(7);
    let v = random_orthogonal(3, &mut rng);
    let a = &v * diag(&[2.0, -1.0, -3.0]) * v.transpose();
    let b = &v * from_rows(&[&[0.0], &[1.0], &[1.0]]);
    let e = run(&a, &b, &eye(3), &eye(1)).unwrap_err();
    assert!(
        matches!(
            e,
            RiccatiError::NoStabilizingSolution { .. } | RiccatiError::IllConditionedU11 { .. }
        ),
        "{e}"
    );
}

#[test]
fn ill_conditioned_u11_threshold() {
    // CAREX 2.1 with ε = 1e-6: X11 ≈ 2e12 makes U11 ill-conditioned; a strict threshold refuses.
    let a = diag(&[1.0, -2.0]);
    let b = from_rows(&[&[1e-6], &[0.0]]);
    let q = from_rows(&[&[1.0, 1.0], &[1.0, 1.0]]);
    let s = care(
        a.as_ref(),
        b.as_ref(),
        q.as_ref(),
        eye(1).as_ref(),
        &CareOptions::default(),
    )
    .expect("default");
    assert!(s.condition_estimate < 1e-3, "{}", s.condition_estimate);
    let strict = CareOptions {
        min_rcond: 0.5,
        ..CareOptions::default()
    };
    let e = care(a.as_ref(), b.as_ref(), q.as_ref(), eye(1).as_ref(), &strict).unwrap_err();
    match e {
        RiccatiError::IllConditionedU11 { rcond, threshold } => {
            assert_eq!(threshold, 0.5);
            approx::assert_relative_eq!(rcond, s.condition_estimate, max_relative = 1e-6);
        }
        other => panic!("{other}"),
    }
}

#[test]
fn warm_start_refusals_and_fallback() {
    let (a, b, q, r) = di();
    // X0 = 0 does not stabilize the double integrator.
    let strict = CareOptions {
        warm_fallback: false,
        ..CareOptions::default()
    };
    let e = care_warm(
        a.as_ref(),
        b.as_ref(),
        q.as_ref(),
        r.as_ref(),
        Mat::zeros(2, 2).as_ref(),
        &strict,
    )
    .unwrap_err();
    match e {
        RiccatiError::InitialGuessNotStabilizing {
            closed_loop_max_real,
        } => assert!(closed_loop_max_real >= 0.0),
        other => panic!("{other}"),
    }
    // With fallback the Schur method solves it.
    let s = care_warm(
        a.as_ref(),
        b.as_ref(),
        q.as_ref(),
        r.as_ref(),
        Mat::zeros(2, 2).as_ref(),
        &CareOptions::default(),
    )
    .expect("fallback");
    assert_eq!(s.method, ffsm_riccati::CareMethod::Schur);
    let exact = from_rows(&[&[3f64.sqrt(), 1.0], &[1.0, 3f64.sqrt()]]);
    assert!(rel_diff(s.x.as_ref(), exact.as_ref()) < 1e-14);
    // A stabilizing but far guess with a single allowed step does not converge.
    let x0 = from_rows(&[&[100.0, 50.0], &[50.0, 100.0]]);
    let one = CareOptions {
        warm_fallback: false,
        max_warm_steps: 1,
        ..CareOptions::default()
    };
    let e = care_warm(
        a.as_ref(),
        b.as_ref(),
        q.as_ref(),
        r.as_ref(),
        x0.as_ref(),
        &one,
    )
    .unwrap_err();
    assert!(
        matches!(e, RiccatiError::NewtonNoConvergence { steps: 1, .. }),
        "{e}"
    );
    // ... and converges with the default step budget.
    let s = care_warm(
        a.as_ref(),
        b.as_ref(),
        q.as_ref(),
        r.as_ref(),
        x0.as_ref(),
        &strict,
    )
    .expect("warm");
    assert_eq!(s.method, ffsm_riccati::CareMethod::NewtonFromGuess);
    assert!(rel_diff(s.x.as_ref(), exact.as_ref()) < 1e-14);
    assert!(s.condition_estimate.is_nan());
}
