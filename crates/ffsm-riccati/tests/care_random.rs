//! Property tests: random stabilizable/detectable CAREs (seeded, shrinkable on size and seed).
//! Case count: `FFSM_PROPTEST_CASES` (default 64).

mod common;

use std::sync::atomic::{AtomicUsize, Ordering};

use common::*;
use faer::Mat;
use ffsm_riccati::{CareOptions, care, care_warm};
use proptest::prelude::*;
use proptest::test_runner::{Config, RngAlgorithm, TestRng, TestRunner};

/// The default options with the separation estimate, which the tightness criterion reads.
fn with_sep() -> CareOptions {
    CareOptions {
        estimate_sep: true,
        ..CareOptions::default()
    }
}

fn cases() -> u32 {
    std::env::var("FFSM_PROPTEST_CASES")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(64)
}

/// Random A (entries in [-1,1], shifted so that some modes are unstable), full-rank random B
/// (controllable with probability one), Q = CᵀC + 1e-2·I, R = DᵀD + I.
fn problem(n: usize, m: usize, seed: u64) -> (Mat<f64>, Mat<f64>, Mat<f64>, Mat<f64>) {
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
fn random_care_residual_symmetry_stability() {
    let ran = AtomicUsize::new(0);
    let tight = AtomicUsize::new(0);
    let certified = AtomicUsize::new(0);
    let mut runner = TestRunner::new_with_rng(
        Config {
            cases: cases(),
            ..Config::default()
        },
        TestRng::from_seed(RngAlgorithm::ChaCha, &[7u8; 32]),
    );
    let strategy = (1usize..=24, 1usize..=6, any::<u64>());
    runner
        .run(&strategy, |(n, m, seed)| {
            // at least n/3 inputs: random single-input systems of high order are numerically
            // uncontrollable (rcond(U11) at roundoff level), which is a refusal case of its own
            let m = m.max(n / 3).min(n);
            let (a, b, q, r) = problem(n, m, seed);
            let s = care(a.as_ref(), b.as_ref(), q.as_ref(), r.as_ref(), &with_sep())
                .map_err(|e| TestCaseError::fail(format!("n={n} m={m}: {e}")))?;
            ran.fetch_add(1, Ordering::Relaxed);
            prop_assert!(is_exactly_symmetric(s.x.as_ref()));
            prop_assert!(s.closed_loop_max_real < 0.0);
            // near n·eps where well conditioned (rcond(U11) and the closed-loop separation not
            // small); random single-input systems are often nearly uncontrollable, and there the
            // attainable residual degrades with 1/sep.
            let well = s.condition_estimate >= 1e-4 && s.sep_estimate >= 1e-3;
            if well {
                tight.fetch_add(1, Ordering::Relaxed);
            }
            let bound = if well {
                20.0 * n as f64 * f64::EPSILON
            } else {
                1e-10
            };
            prop_assert!(
                s.relative_residual <= bound,
                "n={} rel {:e} > {:e}",
                n,
                s.relative_residual,
                bound
            );
            let rr = independent_care_residual(
                a.as_ref(),
                b.as_ref(),
                q.as_ref(),
                r.as_ref(),
                s.x.as_ref(),
            );
            prop_assert!(
                rr <= 2.0 * bound,
                "independent residual {:e} > {:e}",
                rr,
                2.0 * bound
            );
            // stabilizing X of a CARE with Q > 0 is positive definite: Cholesky must succeed
            prop_assert!(s.x.llt(faer::Side::Lower).is_ok());
            // warm start from the solution of a perturbed Q converges back
            let q2 = &q * 1.01;
            let s2 = care(
                a.as_ref(),
                b.as_ref(),
                q2.as_ref(),
                r.as_ref(),
                &CareOptions::default(),
            )
            .map_err(|e| TestCaseError::fail(format!("{e}")))?;
            let w = care_warm(
                a.as_ref(),
                b.as_ref(),
                q.as_ref(),
                r.as_ref(),
                s2.x.as_ref(),
                &CareOptions::default(),
            )
            .map_err(|e| TestCaseError::fail(format!("{e}")))?;
            prop_assert!(
                w.relative_residual <= 1e-10,
                "warm residual {:e}",
                w.relative_residual
            );
            prop_assert!(w.closed_loop_max_real < 0.0);
            if well {
                let d = rel_diff(w.x.as_ref(), s.x.as_ref());
                prop_assert!(d < 1e-10, "warm diff {:e}", d);
            }
            // the Lyapunov certificate (Q > 0 here): the same X, and a proved bound on the
            // closed loop's abscissa that the eigenvalues of the warm solve respect
            let wc = care_warm(
                a.as_ref(),
                b.as_ref(),
                q.as_ref(),
                r.as_ref(),
                s2.x.as_ref(),
                &CareOptions {
                    stability_certificate: true,
                    ..CareOptions::default()
                },
            )
            .map_err(|e| TestCaseError::fail(format!("{e}")))?;
            prop_assert_eq!(&wc.x, &w.x);
            prop_assert!(
                w.closed_loop_max_real <= wc.closed_loop_max_real && wc.closed_loop_max_real < 0.0,
                "bound {:e}, abscissa {:e}",
                wc.closed_loop_max_real,
                w.closed_loop_max_real
            );
            if wc.closed_loop_max_real != w.closed_loop_max_real {
                certified.fetch_add(1, Ordering::Relaxed);
            }
            Ok(())
        })
        .unwrap();
    let n_ran = ran.load(Ordering::Relaxed);
    assert!(n_ran > 0 && n_ran >= cases() as usize, "{n_ran} cases ran");
    // most cases must have been checked against the tight bound
    assert!(
        2 * tight.load(Ordering::Relaxed) >= ran.load(Ordering::Relaxed),
        "{:?}",
        tight
    );
    // with Q > 0 the certificate is conclusive in most cases
    assert!(
        2 * certified.load(Ordering::Relaxed) >= ran.load(Ordering::Relaxed),
        "certified {certified:?} of {ran:?}"
    );
}

#[test]
fn random_badly_scaled_care() {
    // State-coordinate scaling T = diag(10^k), k ∈ [−4, 4]: A ← T⁻¹AT, B ← T⁻¹B, Q ← TQT,
    // X ← TXT. The balanced solver must keep the relative residual small.
    let ran = AtomicUsize::new(0);
    let tight = AtomicUsize::new(0);
    let mut runner = TestRunner::new_with_rng(
        Config {
            cases: cases() / 2,
            ..Config::default()
        },
        TestRng::from_seed(RngAlgorithm::ChaCha, &[9u8; 32]),
    );
    runner
        .run(&(2usize..=16, any::<u64>()), |(n, seed)| {
            let (a, b, q, r) = problem(n, 2.min(n), seed);
            let mut rng = Rng(seed ^ 0xABCD);
            let t: Vec<f64> = (0..n).map(|_| 10f64.powf(4.0 * rng.uniform())).collect();
            let a2 = Mat::from_fn(n, n, |i, j| a[(i, j)] * t[j] / t[i]);
            let b2 = Mat::from_fn(n, b.ncols(), |i, j| b[(i, j)] / t[i]);
            let q2 = Mat::from_fn(n, n, |i, j| q[(i, j)] * t[i] * t[j]);
            let s = care(a.as_ref(), b.as_ref(), q.as_ref(), r.as_ref(), &with_sep())
                .map_err(|e| TestCaseError::fail(format!("{e}")))?;
            let s2 = care(
                a2.as_ref(),
                b2.as_ref(),
                q2.as_ref(),
                r.as_ref(),
                &CareOptions::default(),
            )
            .map_err(|e| TestCaseError::fail(format!("scaled n={n}: {e}")))?;
            ran.fetch_add(1, Ordering::Relaxed);
            let well = s.condition_estimate >= 1e-4 && s.sep_estimate >= 1e-3;
            if well {
                tight.fetch_add(1, Ordering::Relaxed);
            }
            let bound = if well { 1e-13 } else { 1e-10 };
            prop_assert!(s2.relative_residual <= bound, "{:e}", s2.relative_residual);
            prop_assert!(s2.closed_loop_max_real < 0.0);
            // unscale and compare entrywise relative to the diagonal geometry √(x_ii x_jj)
            for i in 0..n {
                for j in 0..n {
                    let back = s2.x[(i, j)] / (t[i] * t[j]);
                    let tol = 1e-9 * (s.x[(i, i)] * s.x[(j, j)]).sqrt();
                    prop_assert!(
                        approx::abs_diff_eq!(back, s.x[(i, j)], epsilon = tol),
                        "({},{}) {} vs {}",
                        i,
                        j,
                        back,
                        s.x[(i, j)]
                    );
                }
            }
            Ok(())
        })
        .unwrap();
    let n_ran = ran.load(Ordering::Relaxed);
    assert!(
        n_ran > 0 && n_ran >= (cases() / 2) as usize,
        "{n_ran} cases ran"
    );
    assert!(
        2 * tight.load(Ordering::Relaxed) >= ran.load(Ordering::Relaxed),
        "{:?}",
        tight
    );
}
