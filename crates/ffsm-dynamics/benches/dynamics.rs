//! Benchmark (never a test): median wall time of `free_floating_terms`, ABA, the derivatives and the other algorithms on ffsm7 with its payload, std::time medians over batches.

use ffsm_dynamics::*;
use ffsm_spatial::{Force, Motion, Transform, Vec3};
use nalgebra::Rotation3;
use std::hint::black_box;
use std::time::Instant;

/// Median over `rounds` batches of `iters` calls, in ns per call.
fn median_ns(rounds: usize, iters: usize, mut f: impl FnMut()) -> f64 {
    for _ in 0..iters {
        f();
    }
    let mut t: Vec<f64> = (0..rounds)
        .map(|_| {
            let s = Instant::now();
            for _ in 0..iters {
                f();
            }
            s.elapsed().as_nanos() as f64 / iters as f64
        })
        .collect();
    t.sort_by(|a, b| a.total_cmp(b));
    t[rounds / 2]
}

fn main() {
    let root = concat!(env!("CARGO_MANIFEST_DIR"), "/../../robots/");
    let m = Model::from_urdf_file(format!("{root}ffsm7.urdf"))
        .and_then(|m| m.with_payload(&Payload::from_ron_file(format!("{root}ffsm7.payload.ron"))?))
        .unwrap_or_else(|e| panic!("cannot load ffsm7: {e}"));
    let ee = m.frame_index("ee").unwrap_or_else(|| panic!("no ee frame"));
    let mut d = Data::new(&m);
    let q = [-0.35, 0.1, -0.17, -2.44, 1.92, 2.7, 1.22];
    let qd = [0.01, -0.02, 0.015, 0.005, 0.02, -0.01, 0.01];
    let tau = [100.0, -50.0, 30.0, 200.0, -80.0, 10.0, 5.0];
    let pose = Transform::new(
        Rotation3::from_scaled_axis(Vec3::new(0.1, -0.2, 0.3)).into_inner(),
        Vec3::new(1.0, 2.0, -0.5),
    );
    let twist = zero_momentum_base_twist(&m, &mut d, &pose, &q, &qd).unwrap_or_default();
    let (r, it) = (201, 2000);
    println!("ffsm7 + payload (n = 7), median ns per call over {r} batches of {it}:");
    let row = |name: &str, ns: f64| println!("  {name:<34} {ns:>9.1} ns");
    let t = median_ns(r, it, || {
        free_floating_terms(
            &m,
            &mut d,
            black_box(&pose),
            black_box(&q),
            black_box(&qd),
            ee,
        )
        .unwrap_or(())
    });
    row("free_floating_terms (bundle)", t);
    let t = median_ns(r, it, || {
        aba(
            &m,
            &mut d,
            black_box(&pose),
            black_box(&q),
            &twist,
            black_box(&qd),
            &tau,
            &Force::zero(),
        )
        .unwrap_or(())
    });
    row("aba (floating base)", t);
    let t = median_ns(r, it, || {
        crba(&m, &mut d, black_box(&pose), black_box(&q)).unwrap_or(())
    });
    row("crba", t);
    let t = median_ns(r, it, || {
        nonlinear_effects(
            &m,
            &mut d,
            black_box(&pose),
            black_box(&q),
            &twist,
            black_box(&qd),
        )
        .unwrap_or(())
    });
    row("nonlinear_effects (rnea, zero acc)", t);
    let t = median_ns(r, it, || {
        rnea(
            &m,
            &mut d,
            black_box(&pose),
            &q,
            &twist,
            &qd,
            &Motion::zero(),
            &tau,
        )
        .unwrap_or(())
    });
    row("rnea", t);
    let t = median_ns(r, it, || {
        reduced_forward_dynamics(&m, &mut d, black_box(&pose), &q, &qd, &tau).unwrap_or(())
    });
    row("reduced_forward_dynamics", t);
    let t = median_ns(r, it / 4, || {
        rnea_derivatives(
            &m,
            &mut d,
            black_box(&pose),
            black_box(&q),
            &twist,
            black_box(&qd),
            &Motion::zero(),
            &tau,
        )
        .unwrap_or(())
    });
    row("rnea_derivatives", t);
    let t = median_ns(r, it / 4, || {
        aba_derivatives(
            &m,
            &mut d,
            black_box(&pose),
            black_box(&q),
            &twist,
            black_box(&qd),
            &tau,
            &Force::zero(),
        )
        .unwrap_or(())
    });
    row("aba_derivatives", t);
    let t = median_ns(r, it / 4, || {
        reduced_forward_derivatives(&m, &mut d, black_box(&pose), &q, &qd, &tau).unwrap_or(())
    });
    row("reduced_forward_derivatives", t);
    let t = median_ns(r / 2, it / 4, || {
        reduced_coriolis_matrix(&m, &mut d, black_box(&pose), &q, &qd).unwrap_or(())
    });
    row("reduced_coriolis_matrix (C*)", t);
    let mut sim = Simulator::new(&m);
    let mut s =
        FloatingState::zero_momentum(&m, &mut d, &pose, &q, &qd).unwrap_or_else(|e| panic!("{e}"));
    let t = median_ns(r, it / 4, || sim.step(&m, &mut s, &tau, 1e-3).unwrap_or(()));
    row("Simulator::step (RKMK4, 4 ABA)", t);

    // The Cholesky factor-and-solve of H* (7×7) inside reduced_forward_dynamics: the crate's own
    // allocation-free kernel against nalgebra's `cholesky()` + `solve` (which allocate the
    // factor and the solution).
    free_floating_terms(&m, &mut d, &pose, &q, &qd, ee).unwrap_or(());
    let h = d.ff.h_star.clone();
    let rhs = nalgebra::DVector::from_column_slice(&tau);
    let mut l = nalgebra::DMatrix::zeros(7, 7);
    let mut x = rhs.clone();
    let t = median_ns(r, it, || {
        x.copy_from(&rhs);
        black_box(kernel_bench::cholesky_factor_solve(
            black_box(&h),
            &mut l,
            &mut x,
        ));
    });
    row("kernel cholesky n=7 (ours)", t);
    let t = median_ns(r, it, || {
        black_box(black_box(&h).clone().cholesky().map(|c| c.solve(&rhs)));
    });
    row("kernel cholesky n=7 (nalgebra)", t);
}
