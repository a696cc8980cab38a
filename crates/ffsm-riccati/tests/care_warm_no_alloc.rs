//! Proves that warm CARE solves back to back allocate nothing once their `CareWorkspace` exists and a cold solve has run: a counting global allocator (this test binary only) counts heap allocations on the test thread while `care_warm_in_place` solves a walk of nearby 14-state SDRE problems, each closed loop proved stable by the Lyapunov certificate.

mod common;

use common::{ffsm_problem, synthetic_hstar};
use faer::Mat;
use ffsm_riccati::{CareOptions, CareWorkspace, care_in_place, care_warm_in_place};

#[path = "../../../tests/support/counting_alloc.rs"]
mod counting;
use counting::count;

/// A CARE's `(A, B, Q, R)`.
type Problem = (Mat<f64>, Mat<f64>, Mat<f64>, Mat<f64>);

/// The synthetic H* with its first row and column scaled by `1 + δ` (a step along a path).
fn problem(delta: f64) -> Problem {
    let mut h = synthetic_hstar();
    let k = h.nrows();
    for j in 0..k {
        h[(0, j)] *= 1.0 + delta;
        h[(j, 0)] *= 1.0 + delta;
    }
    ffsm_problem(h.as_ref(), 1e10, 1e8)
}

/// A workspace and the cold solution of the unperturbed problem under `opts`, to warm-start from.
fn started(opts: &CareOptions) -> (CareWorkspace, Mat<f64>) {
    let (a, b, q, r) = problem(0.0);
    let n = a.nrows();
    let mut ws = CareWorkspace::new(n, b.ncols());
    let mut x = Mat::<f64>::zeros(n, n);
    care_in_place(
        a.as_ref(),
        b.as_ref(),
        q.as_ref(),
        r.as_ref(),
        opts,
        x.as_mut(),
        &mut ws,
    )
    .unwrap();
    (ws, x)
}

/// Warm solves of `problems` one after another from `x`: each one's diagnostics and its count of
/// allocations (the problems are built before, so that nothing else runs between the solves).
fn warm_walk(
    problems: &[Problem],
    opts: &CareOptions,
    x: &mut Mat<f64>,
    ws: &mut CareWorkspace,
) -> Vec<(ffsm_riccati::CareInfo, usize)> {
    problems
        .iter()
        .map(|(a, b, q, r)| {
            let (info, allocs) = count(|| {
                care_warm_in_place(
                    a.as_ref(),
                    b.as_ref(),
                    q.as_ref(),
                    r.as_ref(),
                    opts,
                    x.as_mut(),
                    ws,
                )
            });
            (info.unwrap(), allocs)
        })
        .collect()
}

#[test]
fn a_certified_warm_solve_allocates_nothing() {
    let opts = CareOptions {
        stability_certificate: true,
        ..CareOptions::default()
    };
    let (mut ws, mut x) = started(&opts);
    // a walk of nearby problems, each warm-started from the last solution
    let problems: Vec<_> = (1..=20).map(|i| problem(1e-6 * i as f64)).collect();
    let mut total = 0;
    for (info, allocs) in warm_walk(&problems, &opts, &mut x, &mut ws) {
        assert!(
            info.closed_loop_max_real < 0.0 && info.relative_residual < 1e-12,
            "{info:?}"
        );
        total += allocs;
    }
    assert_eq!(total, 0, "allocations in 20 certified warm solves");
}

#[test]
fn the_counter_sees_allocations() {
    // the same solve without the certificate computes the closed-loop eigenvalues, which
    // allocate: the counter is live
    let opts = CareOptions::default();
    let (mut ws, mut x) = started(&opts);
    let walk = warm_walk(&[problem(1e-6)], &opts, &mut x, &mut ws);
    assert!(walk[0].1 > 0);
}
