//! The structure-preserving doubling algorithm (SDA) against the ordered Schur method: agreement
//! on random problems and on CAREX examples, and the automatic fallback on hard cases.
//! Case count: `FFSM_PROPTEST_CASES` (default 64).

mod common;

use std::sync::atomic::{AtomicUsize, Ordering};

use common::*;
use faer::Mat;
use ffsm_riccati::{CareAlgorithm, CareMethod, CareOptions, RiccatiError, care};
use proptest::prelude::*;
use proptest::test_runner::{Config, RngAlgorithm, TestRng, TestRunner};

fn cases() -> u32 {
    std::env::var("FFSM_PROPTEST_CASES")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(64)
}

fn with(alg: CareAlgorithm) -> CareOptions {
    CareOptions {
        algorithm: alg,
        // the agreement tolerance below depends on it
        estimate_sep: true,
        ..CareOptions::default()
    }
}

type Problem4 = (Mat<f64>, Mat<f64>, Mat<f64>, Mat<f64>);

/// Solves with `alg`; on success the solver's relative residual is checked against the one of
/// [`independent_care_residual`] on the returned X (within a factor 4, or both at the rounding
/// level `64·n·eps` of the independent evaluation).
fn run(p: &Problem4, alg: CareAlgorithm) -> Result<ffsm_riccati::CareSolution, RiccatiError> {
    let s = care(
        p.0.as_ref(),
        p.1.as_ref(),
        p.2.as_ref(),
        p.3.as_ref(),
        &with(alg),
    )?;
    let indep = independent_care_residual(
        p.0.as_ref(),
        p.1.as_ref(),
        p.2.as_ref(),
        p.3.as_ref(),
        s.x.as_ref(),
    );
    let floor = 64.0 * p.0.nrows() as f64 * f64::EPSILON;
    assert!(
        indep <= (4.0 * s.relative_residual).max(floor),
        "{alg:?}: independent residual {indep:e}, solver's {:e}",
        s.relative_residual
    );
    Ok(s)
}

fn random_problem(n: usize, m: usize, seed: u64) -> Problem4 {
    let mut rng = Rng(seed);
    let a = rng.mat(n, n);
    let b = rng.mat(n, m);
    let c = rng.mat(n, n);
    let q = c.transpose() * &c + eye(n) * 1e-2;
    let q = Mat::from_fn(n, n, |i, j| 0.5 * (q[(i, j)] + q[(j, i)]));
    let d = rng.mat(m, m);
    let r = d.transpose() * &d + eye(m);
    let r = Mat::from_fn(m, m, |i, j| 0.5 * (r[(i, j)] + r[(j, i)]));
    (a, b, q, r)
}

#[test]
fn sda_agrees_with_schur_on_random_problems() {
    let ran = AtomicUsize::new(0);
    let by_sda = AtomicUsize::new(0);
    let mut runner = TestRunner::new_with_rng(
        Config {
            cases: cases(),
            ..Config::default()
        },
        TestRng::from_seed(RngAlgorithm::ChaCha, &[11u8; 32]),
    );
    runner
        .run(&(1usize..=24, 1usize..=6, any::<u64>()), |(n, m, seed)| {
            let m = m.max(n / 3).min(n);
            let p = random_problem(n, m, seed);
            let schur = run(&p, CareAlgorithm::Schur)
                .map_err(|e| TestCaseError::fail(format!("schur n={n}: {e}")))?;
            let auto = run(&p, CareAlgorithm::Auto)
                .map_err(|e| TestCaseError::fail(format!("auto n={n}: {e}")))?;
            ran.fetch_add(1, Ordering::Relaxed);
            prop_assert!(is_exactly_symmetric(auto.x.as_ref()));
            prop_assert!(auto.closed_loop_max_real < 0.0);
            match run(&p, CareAlgorithm::Sda) {
                Ok(sda) => {
                    by_sda.fetch_add(1, Ordering::Relaxed);
                    prop_assert_eq!(sda.method, CareMethod::Sda);
                    // the automatic choice takes an accepted SDA result as is
                    prop_assert_eq!(auto.method, CareMethod::Sda);
                    prop_assert_eq!(&auto.x, &sda.x);
                    prop_assert!(
                        sda.relative_residual <= 1e-13,
                        "{:e}",
                        sda.relative_residual
                    );
                    prop_assert!(sda.closed_loop_max_real < 0.0);
                    // the two methods agree to the conditioning of the problem
                    let tol = if schur.condition_estimate >= 1e-4 && schur.sep_estimate >= 1e-3 {
                        1e-11
                    } else {
                        1e-7
                    };
                    let d = rel_diff(sda.x.as_ref(), schur.x.as_ref());
                    prop_assert!(d <= tol, "n={} m={} rel diff {:e}", n, m, d);
                    // both bases span the same subspace: 2-norm condition numbers agree, the
                    // 1-norm estimates within a factor n
                    let ratio = sda.condition_estimate / schur.condition_estimate;
                    prop_assert!(
                        ratio <= n as f64 * 1.01 && ratio >= 1.0 / (n as f64 * 1.01),
                        "rcond {} vs {}",
                        sda.condition_estimate,
                        schur.condition_estimate
                    );
                }
                Err(e) => {
                    prop_assert!(
                        matches!(e, RiccatiError::SdaFailed { .. }),
                        "unexpected SDA error {}",
                        e
                    );
                    prop_assert_eq!(auto.method, CareMethod::Schur);
                    prop_assert_eq!(&auto.x, &schur.x);
                }
            }
            Ok(())
        })
        .unwrap();
    let ran = ran.load(Ordering::Relaxed);
    assert!(ran > 0 && ran >= cases() as usize, "{ran} cases ran");
    // the doubling is the method that runs on most well-posed random problems
    assert!(
        4 * by_sda.load(Ordering::Relaxed) >= 3 * ran,
        "SDA accepted on {by_sda:?} of {ran}"
    );
}

/// CAREX examples (Benner, Laub & Mehrmann 1995) with closed forms where the SDA must be chosen
/// automatically and be as accurate as the tests of the Schur method require.
#[test]
fn sda_on_carex_examples() {
    // 2.1 (nearly unstabilizable as ε → 0)
    for &eps in &[1.0, 1e-2, 1e-4, 1e-6] {
        let p = (
            diag(&[1.0, -2.0]),
            from_rows(&[&[eps], &[0.0]]),
            from_rows(&[&[1.0, 1.0], &[1.0, 1.0]]),
            eye(1),
        );
        let s = run(&p, CareAlgorithm::Auto).unwrap();
        assert_eq!(s.method, CareMethod::Sda, "2.1 eps={eps}");
        let t = (1.0f64 + eps * eps).sqrt();
        let x11 = (1.0 + t) / (eps * eps);
        let x12 = 1.0 / (2.0 + t);
        let x22 = (1.0 - eps * x12) * (1.0 + eps * x12) / 4.0;
        let exact = from_rows(&[&[x11, x12], &[x12, x22]]);
        assert!(
            rel_diff(s.x.as_ref(), exact.as_ref()) < 1e-13,
            "2.1 eps={eps}"
        );
        assert!(s.relative_residual < 1e-14);
    }
    // 2.3 (ill-conditioned as ε → ∞)
    for &eps in &[1.0, 1e3, 1e5, 1e7] {
        let p = (
            from_rows(&[&[0.0, eps], &[0.0, 0.0]]),
            from_rows(&[&[0.0], &[1.0]]),
            eye(2),
            eye(1),
        );
        let s = run(&p, CareAlgorithm::Auto).unwrap();
        assert_eq!(s.method, CareMethod::Sda, "2.3 eps={eps}");
        let t = (1.0 + 2.0 * eps).sqrt();
        let exact = from_rows(&[&[t / eps, 1.0], &[1.0, t]]);
        for i in 0..2 {
            for j in 0..2 {
                let e = ((s.x[(i, j)] - exact[(i, j)]) / exact[(i, j)]).abs();
                assert!(e < 1e-9, "2.3 eps={eps} X[{i},{j}] rel err {e:e}");
            }
        }
    }
    // 3.2 (circulant)
    for &n in &[8usize, 20] {
        let a = Mat::from_fn(n, n, |i, j| {
            if i == j {
                -2.0
            } else if (i + 1) % n == j || (j + 1) % n == i {
                1.0
            } else {
                0.0
            }
        });
        let t = 2.0 * std::f64::consts::PI / n as f64;
        let d: Vec<f64> = (0..n)
            .map(|i| {
                let c = (t * i as f64).cos();
                -2.0 + 2.0 * c + (5.0 + 4.0 * c * (c - 2.0)).sqrt()
            })
            .collect();
        let col: Vec<f64> = (0..n)
            .map(|j| {
                (0..n)
                    .map(|i| d[i] * (t * (i * j) as f64).cos())
                    .sum::<f64>()
                    / n as f64
            })
            .collect();
        let exact = Mat::from_fn(n, n, |i, j| col[(i + n - j) % n]);
        let s = run(&(a, eye(n), eye(n), eye(n)), CareAlgorithm::Auto).unwrap();
        assert_eq!(s.method, CareMethod::Sda, "3.2 n={n}");
        assert!(rel_diff(s.x.as_ref(), exact.as_ref()) < 1e-13, "3.2 n={n}");
    }
}

#[test]
fn ffsm_problem_uses_sda() {
    let h = synthetic_hstar();
    let p = ffsm_problem(h.as_ref(), 1e10, 1e8);
    let s = run(&p, CareAlgorithm::Auto).unwrap();
    assert_eq!(s.method, CareMethod::Sda);
    assert!(s.relative_residual <= 1e-13, "{:e}", s.relative_residual);
    let exact = ffsm_closed_form(h.as_ref(), 1e10, 1e8);
    assert!(rel_diff(s.x.as_ref(), exact.as_ref()) < 1e-9);
    let schur = run(&p, CareAlgorithm::Schur).unwrap();
    assert!(rel_diff(s.x.as_ref(), schur.x.as_ref()) < 1e-12);
}

/// Hard cases: the SDA refuses (typed `SdaFailed`) and the automatic choice falls back to the
/// Schur method, which solves the problem or refuses with its own typed error.
#[test]
fn fallback_to_schur_on_hard_cases() {
    // CAREX 2.4 at ε = 1e-6: closed-loop pole at −√2·ε, below the separation threshold.
    let eps = 1e-6;
    let t = eps + 1.0;
    let p = (
        from_rows(&[&[t, 1.0], &[1.0, t]]),
        eye(2),
        diag(&[eps * eps, eps * eps]),
        eye(2),
    );
    let e = run(&p, CareAlgorithm::Sda).unwrap_err();
    assert!(matches!(e, RiccatiError::SdaFailed { .. }), "{e}");
    assert!(e.to_string().contains("sda_min_separation"), "{e}");
    let s = run(&p, CareAlgorithm::Auto).unwrap();
    assert_eq!(s.method, CareMethod::Schur);
    let x11 = (2.0 * t + 2f64.sqrt() * ((t * t + 1.0).sqrt() + eps)) / 2.0;
    let x12 = x11 / (x11 - t);
    let exact = from_rows(&[&[x11, x12], &[x12, x11]]);
    assert!(rel_diff(s.x.as_ref(), exact.as_ref()) < 1e-12);
    // CAREX 4.1 (n = 21): X grows so fast that the doubling's result is not accepted.
    let n = 21;
    let p = (
        Mat::from_fn(n, n, |i, j| if j == i + 1 { 1.0 } else { 0.0 }),
        Mat::from_fn(n, 1, |i, _| if i == n - 1 { 1.0 } else { 0.0 }),
        Mat::from_fn(n, n, |i, j| if i == 0 && j == 0 { 1.0 } else { 0.0 }),
        eye(1),
    );
    let e = run(&p, CareAlgorithm::Sda).unwrap_err();
    assert!(matches!(e, RiccatiError::SdaFailed { .. }), "{e}");
    let s = run(&p, CareAlgorithm::Auto).unwrap();
    assert_eq!(s.method, CareMethod::Schur);
    assert!(s.relative_residual < 1e-13);
    // Undamped oscillator without input: no stabilizing solution; the fallback's typed error.
    let p = (
        from_rows(&[&[0.0, 1.0], &[-1.0, 0.0]]),
        from_rows(&[&[0.0], &[0.0]]),
        eye(2),
        eye(1),
    );
    assert!(run(&p, CareAlgorithm::Sda).is_err());
    let e = run(&p, CareAlgorithm::Auto).unwrap_err();
    assert!(
        matches!(e, RiccatiError::ImaginaryAxisEigenvalues { .. }),
        "{e}"
    );
    // Unstabilizable mode at +1: SDA refuses, the Schur method reports no stabilizing solution.
    let p = (
        diag(&[1.0, -1.0]),
        from_rows(&[&[0.0], &[1.0]]),
        eye(2),
        eye(1),
    );
    assert!(run(&p, CareAlgorithm::Sda).is_err());
    let e = run(&p, CareAlgorithm::Auto).unwrap_err();
    assert!(
        matches!(e, RiccatiError::NoStabilizingSolution { .. }),
        "{e}"
    );
}
