//! Lyapunov and Sylvester solvers: residuals on random, nearly singular and singular cases; the
//! factor-once solver against the one-shot one; allocation-free solves into caller buffers; the
//! symmetric kernel with prepared column systems against the substitution kernel.

mod common;

use std::sync::atomic::{AtomicUsize, Ordering};

use common::*;
use faer::{Mat, MatRef};
use ffsm_riccati::{LyapunovFactor, LyapunovWorkspace, RiccatiError, lyapunov, sylvester};
use proptest::prelude::*;
use proptest::test_runner::{Config, RngAlgorithm, TestRng, TestRunner};

fn cases() -> u32 {
    std::env::var("FFSM_PROPTEST_CASES")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(64)
}

fn norm1(m: MatRef<'_, f64>) -> f64 {
    (0..m.ncols())
        .map(|j| (0..m.nrows()).map(|i| m[(i, j)].abs()).sum::<f64>())
        .fold(0.0, f64::max)
}

/// ‖AᵀX + XA + Q‖₁ / (‖Q‖₁ + 2‖A‖₁‖X‖₁)
fn lyap_res(a: MatRef<'_, f64>, q: MatRef<'_, f64>, x: MatRef<'_, f64>) -> f64 {
    let r = a.transpose() * x + x * a + q;
    norm1(r.as_ref()) / (norm1(q) + 2.0 * norm1(a) * norm1(x))
}

/// ‖AX + XB − C‖₁ / (‖C‖₁ + (‖A‖₁ + ‖B‖₁)‖X‖₁)
fn sylv_res(a: MatRef<'_, f64>, b: MatRef<'_, f64>, c: MatRef<'_, f64>, x: MatRef<'_, f64>) -> f64 {
    let r = a * x + x * b - c;
    norm1(r.as_ref()) / (norm1(c) + (norm1(a) + norm1(b)) * norm1(x))
}

#[test]
fn random_lyapunov_and_sylvester() {
    let ran = AtomicUsize::new(0);
    let mut runner = TestRunner::new_with_rng(
        Config {
            cases: cases(),
            ..Config::default()
        },
        TestRng::from_seed(RngAlgorithm::ChaCha, &[3u8; 32]),
    );
    runner
        .run(&(1usize..=30, 1usize..=20, any::<u64>()), |(n, m, seed)| {
            let mut rng = Rng(seed);
            // stable A: shift the random matrix left
            let a = rng.mat(n, n) - eye(n) * (n as f64).sqrt() * 1.5;
            let c = rng.mat(n, n);
            let q = c.transpose() * &c;
            let q = Mat::from_fn(n, n, |i, j| 0.5 * (q[(i, j)] + q[(j, i)]));
            let x = lyapunov(a.as_ref(), q.as_ref())
                .map_err(|e| TestCaseError::fail(format!("{e}")))?;
            prop_assert!(is_exactly_symmetric(x.as_ref()));
            let r = lyap_res(a.as_ref(), q.as_ref(), x.as_ref());
            prop_assert!(r < 50.0 * n as f64 * f64::EPSILON, "lyap n={} {:e}", n, r);
            // X ≥ 0 for stable A and Q ≥ 0 (up to roundoff): Cholesky of X + tiny shift
            let xs = &x + eye(n) * (1e-12 * norm1(x.as_ref()));
            prop_assert!(xs.llt(faer::Side::Lower).is_ok());
            // general Sylvester, non-square C, arbitrary (not stable) A and B with a separation
            let a2 = rng.mat(n, n) + eye(n) * 3.0 * (n as f64).sqrt();
            let b2 = rng.mat(m, m) + eye(m) * 3.0 * (m as f64).sqrt();
            let c2 = rng.mat(n, m);
            let x2 = sylvester(a2.as_ref(), b2.as_ref(), c2.as_ref())
                .map_err(|e| TestCaseError::fail(format!("{e}")))?;
            let r2 = sylv_res(a2.as_ref(), b2.as_ref(), c2.as_ref(), x2.as_ref());
            prop_assert!(r2 < 50.0 * (n + m) as f64 * f64::EPSILON, "sylv {:e}", r2);
            ran.fetch_add(1, Ordering::Relaxed);
            Ok(())
        })
        .unwrap();
    let ran = ran.load(Ordering::Relaxed);
    assert!(ran > 0 && ran >= cases() as usize, "{ran} cases ran");
}

#[test]
fn factor_once_solve_many_matches_one_shot() {
    let mut rng = Rng(11);
    let n = 14;
    let a = rng.mat(n, n) - eye(n) * 4.0;
    let f = LyapunovFactor::new(a.as_ref()).expect("factor");
    assert_eq!(f.dim(), n);
    assert!(f.spectral_abscissa() < 0.0);
    let mut ws = LyapunovWorkspace::new(n);
    let mut out = Mat::<f64>::zeros(n, n);
    for k in 0..5 {
        let c = rng.mat(n, n);
        let q = c.transpose() * &c + eye(n) * k as f64;
        let q = Mat::from_fn(n, n, |i, j| 0.5 * (q[(i, j)] + q[(j, i)]));
        f.solve_into(q.as_ref(), out.as_mut(), &mut ws)
            .expect("solve_into");
        let one = lyapunov(a.as_ref(), q.as_ref()).expect("one shot");
        assert_eq!(
            out, one,
            "prepared and one-shot solves run the same arithmetic"
        );
        assert!(lyap_res(a.as_ref(), q.as_ref(), out.as_ref()) < 1e-14);
        assert_eq!(f.solve(q.as_ref()).unwrap(), one);
    }
    // nonsymmetric right-hand side: still a solution, not symmetrized
    let q = rng.mat(n, n);
    let x = f.solve(q.as_ref()).unwrap();
    assert!(lyap_res(a.as_ref(), q.as_ref(), x.as_ref()) < 1e-14);
    // shape errors
    let e = f
        .solve_into(Mat::zeros(n, n + 1).as_ref(), out.as_mut(), &mut ws)
        .unwrap_err();
    assert!(
        matches!(e, RiccatiError::DimensionMismatch { what: "Q", .. }),
        "{e}"
    );
    let mut small = Mat::<f64>::zeros(n - 1, n - 1);
    let e = f
        .solve_into(q.as_ref(), small.as_mut(), &mut ws)
        .unwrap_err();
    assert!(
        matches!(
            e,
            RiccatiError::DimensionMismatch {
                what: "output X",
                ..
            }
        ),
        "{e}"
    );
    // a workspace of the wrong size is resized, not an error
    let mut ws_small = LyapunovWorkspace::new(3);
    f.solve_into(q.as_ref(), out.as_mut(), &mut ws_small)
        .unwrap();
    assert_eq!(out, x);
}

#[test]
fn nearly_singular_lyapunov_and_sylvester() {
    // λ_1 + λ_2 = δ: the solution grows like 1/δ but the residual stays at roundoff.
    let mut rng = Rng(5);
    let v = random_orthogonal(4, &mut rng);
    for &delta in &[1e-4, 1e-8, 1e-11] {
        let a =
            &v * from_rows(&[
                &[1.0, 1.0, 0.0, 0.0],
                &[0.0, -1.0 + delta, 0.0, 0.0],
                &[0.0, 0.0, -2.0, 0.5],
                &[0.0, 0.0, -0.5, -2.0],
            ]) * v.transpose();
        let q = eye(4);
        let x = lyapunov(a.as_ref(), q.as_ref()).expect("nearly singular lyapunov");
        let r = lyap_res(a.as_ref(), q.as_ref(), x.as_ref());
        assert!(r < 1e-13, "delta={delta}: {r:e}");
        assert!(norm1(x.as_ref()) > 0.1 / delta);
        let b = -(&a) + eye(4) * delta;
        let c = rng.mat(4, 4);
        let x = sylvester(a.as_ref(), b.as_ref(), c.as_ref()).expect("nearly singular sylvester");
        assert!(sylv_res(a.as_ref(), b.as_ref(), c.as_ref(), x.as_ref()) < 1e-13);
    }
}

#[test]
fn singular_equations_are_refused() {
    // Lyapunov: eigenvalues 1 and −1 ⇒ λ_1 + λ_2 = 0.
    let e = lyapunov(diag(&[1.0, -1.0]).as_ref(), eye(2).as_ref()).unwrap_err();
    assert!(matches!(e, RiccatiError::SingularSylvester { .. }), "{e}");
    // eigenvalue 0 ⇒ λ + λ = 0
    let e = lyapunov(
        from_rows(&[&[0.0, 1.0], &[0.0, -1.0]]).as_ref(),
        eye(2).as_ref(),
    )
    .unwrap_err();
    assert!(matches!(e, RiccatiError::SingularSylvester { .. }), "{e}");
    // purely imaginary pair ±i: λ + λ̄ = 0 inside a 2×2 block
    let e = lyapunov(
        from_rows(&[&[0.0, 1.0], &[-1.0, 0.0]]).as_ref(),
        eye(2).as_ref(),
    )
    .unwrap_err();
    assert!(matches!(e, RiccatiError::SingularSylvester { .. }), "{e}");
    // Sylvester with B = −A (rotated, so the Schur forms are not trivially diagonal)
    let mut rng = Rng(9);
    let v = random_orthogonal(5, &mut rng);
    let a = &v * diag(&[1.0, 2.0, -3.0, 4.0, 0.5]) * v.transpose();
    let b = -(&a);
    let e = sylvester(a.as_ref(), b.as_ref(), rng.mat(5, 5).as_ref()).unwrap_err();
    assert!(matches!(e, RiccatiError::SingularSylvester { .. }), "{e}");
    assert!(e.to_string().contains("λ_i + λ_j"));
}

#[test]
fn lyapunov_sylvester_input_errors() {
    let a = eye(2) * -1.0;
    let e = lyapunov(Mat::zeros(2, 3).as_ref(), eye(2).as_ref()).unwrap_err();
    assert!(
        matches!(e, RiccatiError::DimensionMismatch { what: "A", .. }),
        "{e}"
    );
    let e = lyapunov(a.as_ref(), eye(3).as_ref()).unwrap_err();
    assert!(
        matches!(e, RiccatiError::DimensionMismatch { what: "Q", .. }),
        "{e}"
    );
    let e = lyapunov(Mat::zeros(0, 0).as_ref(), Mat::zeros(0, 0).as_ref()).unwrap_err();
    assert!(matches!(e, RiccatiError::Empty { .. }), "{e}");
    let mut bad = a.clone();
    bad[(0, 1)] = f64::NAN;
    let e = lyapunov(bad.as_ref(), eye(2).as_ref()).unwrap_err();
    assert!(
        matches!(
            e,
            RiccatiError::NonFinite {
                what: "A",
                row: 0,
                col: 1,
                ..
            }
        ),
        "{e}"
    );
    let e = LyapunovFactor::new(bad.as_ref()).unwrap_err();
    assert!(matches!(e, RiccatiError::NonFinite { .. }), "{e}");
    let e = lyapunov(a.as_ref(), bad.as_ref()).unwrap_err();
    assert!(
        matches!(e, RiccatiError::NonFinite { what: "Q", .. }),
        "{e}"
    );
    let e = sylvester(a.as_ref(), eye(3).as_ref(), Mat::zeros(2, 2).as_ref()).unwrap_err();
    assert!(
        matches!(e, RiccatiError::DimensionMismatch { what: "C", .. }),
        "{e}"
    );
    let e = sylvester(a.as_ref(), eye(3).as_ref(), bad.as_ref()).unwrap_err();
    assert!(matches!(e, RiccatiError::DimensionMismatch { .. }), "{e}");
    let e = sylvester(a.as_ref(), a.as_ref(), bad.as_ref()).unwrap_err();
    assert!(
        matches!(e, RiccatiError::NonFinite { what: "C", .. }),
        "{e}"
    );
}

#[test]
fn lyapunov_closed_form() {
    // A = −I·α: X = Q/(2α); A = [[-1, 1],[0, -1]], Q = I: solve by hand
    let x = lyapunov((eye(3) * -2.0).as_ref(), diag(&[4.0, 8.0, 1.0]).as_ref()).unwrap();
    assert!(rel_diff(x.as_ref(), diag(&[1.0, 2.0, 0.25]).as_ref()) < 1e-15);
    // Aᵀ X + X A + I = 0 with A = [[-1, 1],[0, -1]]: X = [[1/2, 1/4],[1/4, 3/4]]
    let a = from_rows(&[&[-1.0, 1.0], &[0.0, -1.0]]);
    let x = lyapunov(a.as_ref(), eye(2).as_ref()).unwrap();
    assert!(
        rel_diff(
            x.as_ref(),
            from_rows(&[&[0.5, 0.25], &[0.25, 0.75]]).as_ref()
        ) < 1e-15,
        "{x:?}"
    );
}

/// The symmetric Bartels–Stewart kernel in Schur coordinates, prepared (column systems, n ≤ 32)
/// and by substitution (n > 32, or not prepared): `TᵀY + YT = F` for `F = −UᵀQU` reading only
/// its upper triangle (the lower one is spoiled with NaN), `X = UYUᵀ` solves `AᵀX + XA + Q = 0`,
/// the two paths agree, and the prepared factor's symmetric `solve_into` matches the unprepared
/// one. Stable matrices with complex pairs beside real eigenvalues, orders across the padded
/// heights 8, 16, 32 and beyond.
#[test]
fn prepared_symmetric_kernel_matches_substitution() {
    let (mut seen_pairs, mut seen_mixed, mut prepared_runs) = (false, false, 0usize);
    for n in [1usize, 2, 3, 4, 5, 8, 9, 14, 16, 17, 24, 32, 33, 40] {
        for w in [0.0, 0.7, 1.5, 3.0] {
            let a = Mat::from_fn(n, n, |i, j| {
                let x = (i * 7 + j * 3 + n) as f64;
                0.4 * (x * 0.37).sin() - if i == j { 2.0 + 0.1 * i as f64 } else { 0.0 }
                    + if j == i + 1 {
                        w * (1.0 + 0.2 * i as f64)
                    } else {
                        0.0
                    }
                    - if i == j + 1 { w } else { 0.0 }
            });
            let q = Mat::from_fn(n, n, |i, j| ((i + j) as f64 * 0.3).cos() + (i * j) as f64);
            let plain = LyapunovFactor::new(a.as_ref()).unwrap();
            let mut prepared = plain.clone();
            prepared.prepare_column_systems().unwrap();
            let t = prepared.schur_form();
            let sizes: Vec<bool> = (0..n.saturating_sub(1))
                .map(|k| t[(k + 1, k)] != 0.0)
                .collect();
            seen_pairs |= sizes.contains(&true);
            seen_mixed |= sizes.contains(&true) && sizes.contains(&false);
            let u = prepared.schur_vectors().to_owned();
            let f0 = -(u.transpose() * &q * &u);
            let spoiled = Mat::from_fn(n, n, |i, j| if i > j { f64::NAN } else { f0[(i, j)] });
            let mut ws = LyapunovWorkspace::new(n);
            let mut y_prep = spoiled.clone();
            prepared
                .solve_schur_symmetric(y_prep.as_mut(), &mut ws)
                .unwrap();
            let mut y_sub = spoiled.clone();
            plain
                .solve_schur_symmetric(y_sub.as_mut(), &mut ws)
                .unwrap();
            assert!(is_exactly_symmetric(y_prep.as_ref()), "n = {n}");
            assert!(is_exactly_symmetric(y_sub.as_ref()), "n = {n}");
            let x = &u * &y_prep * u.transpose();
            let r = lyap_res(a.as_ref(), q.as_ref(), x.as_ref());
            assert!(r < 1e-13, "n = {n}, w = {w}: residual {r:e}");
            let scale = norm1(y_sub.as_ref());
            for j in 0..n {
                for i in 0..n {
                    assert!(
                        approx::abs_diff_eq!(
                            y_prep[(i, j)],
                            y_sub[(i, j)],
                            epsilon = 1e-12 * scale
                        ),
                        "n = {n}, w = {w}: Y[{i},{j}] {} vs {}",
                        y_prep[(i, j)],
                        y_sub[(i, j)]
                    );
                }
            }
            let (mut xp, mut xs) = (Mat::zeros(n, n), Mat::zeros(n, n));
            prepared
                .solve_into(q.as_ref(), xp.as_mut(), &mut ws)
                .unwrap();
            plain.solve_into(q.as_ref(), xs.as_mut(), &mut ws).unwrap();
            let xscale = norm1(xs.as_ref());
            for j in 0..n {
                for i in 0..n {
                    assert!(
                        approx::abs_diff_eq!(xp[(i, j)], xs[(i, j)], epsilon = 1e-12 * xscale),
                        "n = {n}: X[{i},{j}]"
                    );
                }
            }
            if n <= 32 {
                prepared_runs += 1;
            }
        }
    }
    assert!(prepared_runs > 0);
    assert!(
        seen_pairs && seen_mixed,
        "want complex pairs beside real ones"
    );
}
