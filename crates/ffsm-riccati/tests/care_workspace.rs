//! One caller-owned `CareWorkspace` reused across many solves gives bit-for-bit the answers of a
//! fresh workspace per solve.
//!
//! The Newton phase borrows the doubling's buffers and both phases leave their buffers dirty, so
//! this is the check that nothing reads what an earlier solve, or the other phase, left behind:
//! a sequence that mixes problems, sizes, algorithms (doubling, Schur, the warm start) and a
//! failing solve in between, compared with `care()` / `care_warm()` (which make their own).

mod common;

use common::{Rng, eye, ffsm_problem, synthetic_hstar};
use faer::Mat;
use ffsm_riccati::{
    CareAlgorithm, CareOptions, CareWorkspace, care, care_in_place, care_warm, care_warm_in_place,
};

/// A random stabilizable problem of order `n` with `m` inputs: A shifted to have some unstable
/// modes, B random (controllable almost surely), Q = CᵀC + εI, R = I + small.
fn random_problem(rng: &mut Rng, n: usize, m: usize) -> [Mat<f64>; 4] {
    let a = &rng.mat(n, n) + &(eye(n) * 0.3);
    let b = rng.mat(n, m);
    let c = rng.mat(n, n);
    let q = c.transpose() * &c + eye(n) * 1e-2;
    let rr = rng.mat(m, m) * 0.1;
    let r = eye(m) + rr.transpose() * &rr;
    [a, b, q, r]
}

fn bits(x: &Mat<f64>) -> Vec<u64> {
    (0..x.ncols())
        .flat_map(|j| (0..x.nrows()).map(move |i| (i, j)))
        .map(|(i, j)| x[(i, j)].to_bits())
        .collect()
}

#[test]
fn reused_workspace_matches_a_fresh_one_bit_for_bit() {
    let mut rng = Rng(0x5EED_CA4E);
    let schur = CareOptions {
        algorithm: CareAlgorithm::Schur,
        ..CareOptions::default()
    };
    let sda = CareOptions {
        algorithm: CareAlgorithm::Sda,
        ..CareOptions::default()
    };
    let auto = CareOptions::default();
    let (ff_a, ff_b, ff_q, ff_r) = ffsm_problem(synthetic_hstar().as_ref(), 1e10, 1e8);
    let mut ws = CareWorkspace::new(14, 7);
    let mut solved = 0;
    for round in 0..12 {
        // sizes change every few rounds: the workspace re-sizes and must still agree
        let (n, m) = [(14, 7), (14, 7), (6, 2), (14, 7), (9, 4), (14, 7)][round % 6];
        let [a, b, q, r] = if (n, m) == (14, 7) && round % 2 == 0 {
            [ff_a.clone(), ff_b.clone(), ff_q.clone(), ff_r.clone()]
        } else {
            random_problem(&mut rng, n, m)
        };
        let opts = [&auto, &schur, &sda][round % 3];
        let fresh = care(a.as_ref(), b.as_ref(), q.as_ref(), r.as_ref(), opts);
        let mut x = Mat::<f64>::zeros(n, n);
        let held = care_in_place(
            a.as_ref(),
            b.as_ref(),
            q.as_ref(),
            r.as_ref(),
            opts,
            x.as_mut(),
            &mut ws,
        );
        match (&fresh, &held) {
            (Ok(f), Ok(info)) => {
                assert_eq!(bits(&f.x), bits(&x), "round {round}: X differs");
                assert_eq!(
                    f.relative_residual.to_bits(),
                    info.relative_residual.to_bits(),
                    "round {round}"
                );
                solved += 1;
                // warm start from a perturbed solution, same workspace
                let x0 = &f.x * 1.01;
                let fresh_w = care_warm(
                    a.as_ref(),
                    b.as_ref(),
                    q.as_ref(),
                    r.as_ref(),
                    x0.as_ref(),
                    &auto,
                )
                .map(|s| bits(&s.x));
                let mut xw = x0.clone();
                let held_w = care_warm_in_place(
                    a.as_ref(),
                    b.as_ref(),
                    q.as_ref(),
                    r.as_ref(),
                    &auto,
                    xw.as_mut(),
                    &mut ws,
                )
                .map(|_| bits(&xw));
                assert_eq!(
                    fresh_w.as_ref().ok(),
                    held_w.as_ref().ok(),
                    "round {round}: warm"
                );
            }
            (Err(f), Err(h)) => assert_eq!(f.to_string(), h.to_string(), "round {round}"),
            _ => panic!("round {round}: fresh {fresh:?} vs held {held:?}"),
        }
        // a failing solve in between (A unstable, B = 0: not stabilizable) must not spoil the
        // workspace for the next round
        let bad_a = eye(n);
        let bad_b = Mat::<f64>::zeros(n, m);
        assert!(
            care_in_place(
                bad_a.as_ref(),
                bad_b.as_ref(),
                eye(n).as_ref(),
                eye(m).as_ref(),
                opts,
                Mat::<f64>::zeros(n, n).as_mut(),
                &mut ws,
            )
            .is_err()
        );
    }
    assert!(solved >= 10, "only {solved} of 12 rounds solved");
}
