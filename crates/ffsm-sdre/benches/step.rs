//! Timing of one SDRE control step for the ffsm7 arm (14 states): exact pointwise (warm
//! Newton–Kleinman), Taylor order 1 (general and separable), with and without the dynamics
//! evaluation, and a Taylor re-centering. Run: `cargo bench -p ffsm-sdre --bench step`. Prints ns per step.

use ffsm_dynamics::{
    Data, Model, Payload, free_floating_terms, reduced_coriolis_matrix, reduced_coriolis_recursive,
};
use ffsm_sdre::{
    ArmFactorization, Expansion, FnSystem, FreeFloatingArm, PointwiseOptions, PointwiseSdre,
    SdcMatrices, SdcSystem, SdreGain, TaylorOptions, TaylorSdre, Weights,
};
use ffsm_spatial::Transform;
use nalgebra::{DMatrix, DVector};
use std::hint::black_box;
use std::path::PathBuf;
use std::time::Instant;

const DEG: f64 = std::f64::consts::PI / 180.0;

/// Runs `f` in 201 short batches of `iters / 201` calls after a warm-up and prints the minimum
/// and the median batch mean (ns per call); returns the minimum (short batches so that some run
/// undisturbed by other load on a shared machine).
fn time<F: FnMut(usize)>(name: &str, iters: usize, mut f: F) -> f64 {
    for i in 0..iters / 10 + 1 {
        f(i);
    }
    let per = (iters / 201).max(1);
    let mut t: Vec<f64> = (0..201)
        .map(|b| {
            let t0 = Instant::now();
            for i in 0..per {
                f(b * per + i);
            }
            t0.elapsed().as_nanos() as f64 / per as f64
        })
        .collect();
    t.sort_by(f64::total_cmp);
    println!(
        "{name:<58} min {:>9.0} ns   median {:>9.0} ns",
        t[0], t[100]
    );
    t[0]
}

fn main() {
    faer::set_global_parallelism(faer::Par::Seq);
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../robots");
    let model = Model::from_urdf_file(root.join("ffsm7.urdf"))
        .and_then(|m| m.with_payload(&Payload::from_ron_file(root.join("ffsm7.payload.ron"))?))
        .expect("robots/ffsm7 loads");
    let n = 7;
    let q_ini = [-20.0, 0.0, -10.0, -140.0, 110.0, 155.0, 70.0];
    let mut x0 = DVector::zeros(14);
    for i in 0..n {
        x0[i] = q_ini[i] * DEG;
    }
    let mut q = DMatrix::zeros(14, 14);
    for i in 0..n {
        q[(i, i)] = 1e10;
        q[(n + i, n + i)] = 1e8;
    }
    let mut s = DMatrix::zeros(6, 6);
    for i in 3..6 {
        s[(i, i)] = 1e12;
    }
    let w = Weights::new(14, 7, 6, q, DMatrix::identity(7, 7), s).expect("weights");
    // A short path of states (0.01° and 0.001 °/s apart), as consecutive control steps see.
    let states: Vec<DVector<f64>> = (0..64)
        .map(|k| {
            let mut x = x0.clone();
            for i in 0..n {
                x[i] += 0.01 * DEG * k as f64 * (1.0 + 0.1 * i as f64);
                x[n + i] = 0.001 * DEG * k as f64;
            }
            x
        })
        .collect();
    let path = |i: usize| {
        let k = i % 128;
        if k < 64 { k } else { 127 - k }
    };
    let mut arm = FreeFloatingArm::new(model, Transform::identity(), ArmFactorization::Coriolis)
        .expect("arm");
    // Pre-evaluated SDC matrices, for timings without the dynamics.
    let cache: Vec<SdcMatrices> = states
        .iter()
        .map(|x| {
            let mut m = SdcMatrices::for_system(&arm);
            arm.evaluate(x, &mut m).expect("evaluate");
            m
        })
        .collect();
    let cache_ref = &cache;
    let idx = std::cell::Cell::new(0usize);
    let idx_ref = &idx;
    let mut cached = FnSystem::new(14, 7, 6, move |_x: &DVector<f64>, out: &mut SdcMatrices| {
        let m = &cache_ref[idx_ref.get()];
        out.a.copy_from(&m.a);
        out.b.copy_from(&m.b);
        out.c.copy_from(&m.c);
    })
    .expect("cached system");

    {
        let m = arm.model().clone();
        let mut d = Data::new(&m);
        let pose = Transform::identity();
        let qs: Vec<(Vec<f64>, Vec<f64>)> = states
            .iter()
            .map(|x| (x.as_slice()[..n].to_vec(), x.as_slice()[n..].to_vec()))
            .collect();
        time(
            "  C* dense projection (reduced_coriolis_matrix)",
            20_000,
            |i| {
                let (q, qd) = &qs[path(i)];
                reduced_coriolis_matrix(&m, &mut d, &pose, q, qd).expect("C*");
                black_box(&d.c_star_matrix);
            },
        );
        time(
            "  C* recursive O(n²) (reduced_coriolis_recursive)",
            20_000,
            |i| {
                let (q, qd) = &qs[path(i)];
                reduced_coriolis_recursive(&m, &mut d, &pose, q, qd).expect("C*");
                black_box(&d.c_star_matrix);
            },
        );
        time(
            "  free-floating bundle alone (free_floating_terms)",
            20_000,
            |i| {
                let (q, qd) = &qs[path(i)];
                free_floating_terms(&m, &mut d, &pose, q, qd, 0).expect("ff");
                black_box(&d.ff.h_star);
            },
        );
    }
    let mut sdc = SdcMatrices::for_system(&arm);
    time(
        "dynamics only: FreeFloatingArm::evaluate (A, B, C at x)",
        20_000,
        |i| {
            arm.evaluate(&states[path(i)], &mut sdc).expect("eval");
            black_box(&sdc);
        },
    );

    let mut exact =
        PointwiseSdre::new(&arm, w.clone(), PointwiseOptions::default()).expect("exact");
    let mut u = DVector::zeros(7);
    let t_exact = time(
        "exact pointwise SDRE step (warm NK) incl. dynamics",
        2_000,
        |i| {
            exact
                .regulate(&mut arm, &states[path(i)], &mut u)
                .expect("exact step");
            black_box(&u);
        },
    );
    let mut exact2 =
        PointwiseSdre::new(&cached, w.clone(), PointwiseOptions::default()).expect("exact");
    let t_exact_c = time(
        "exact pointwise SDRE step (warm NK), SDC given",
        2_000,
        |i| {
            idx.set(path(i));
            exact2
                .regulate(&mut cached, &states[path(i)], &mut u)
                .expect("exact step");
            black_box(&u);
        },
    );
    println!("  exact stats: {:?}", exact.stats());

    let mut tg = TaylorSdre::new(
        &mut arm,
        w.clone(),
        &x0,
        TaylorOptions::default(),
        Expansion::General,
    )
    .expect("taylor");
    let t_g = time(
        "Taylor order 1, general (Schur-coordinate step) incl. dynamics",
        20_000,
        |i| {
            tg.regulate(&mut arm, &states[path(i)], &mut u)
                .expect("taylor step");
            black_box(&u);
        },
    );
    let mut tg2 = TaylorSdre::new(
        &mut cached,
        w.clone(),
        &x0,
        TaylorOptions::default(),
        Expansion::General,
    )
    .expect("taylor");
    idx.set(0);
    let t_gc = time("Taylor order 1, general, SDC given", 20_000, |i| {
        idx.set(path(i));
        tg2.regulate(&mut cached, &states[path(i)], &mut u)
            .expect("taylor step");
        black_box(&u);
    });
    let basis = arm.separable_basis();
    let mut ts = TaylorSdre::new(
        &mut arm,
        w.clone(),
        &x0,
        TaylorOptions::default(),
        Expansion::Separable(basis.clone()),
    )
    .expect("taylor");
    let t_s = time(
        "Taylor order 1, separable expansion incl. dynamics",
        20_000,
        |i| {
            ts.regulate(&mut arm, &states[path(i)], &mut u)
                .expect("taylor step");
            black_box(&u);
        },
    );
    idx.set(0);
    let mut ts2 = TaylorSdre::new(
        &mut cached,
        w.clone(),
        &x0,
        TaylorOptions::default(),
        Expansion::Separable(basis),
    )
    .expect("taylor");
    let t_sc = time(
        "Taylor order 1, separable expansion, SDC given",
        20_000,
        |i| {
            idx.set(path(i));
            ts2.regulate(&mut cached, &states[path(i)], &mut u)
                .expect("taylor step");
            black_box(&u);
        },
    );
    // a re-centering (the planner's Taylor path re-centres about every 0.25°): the warm CARE
    // for L₀, the Schur form of A_cl with its prepared column systems, P = UᵀL₀
    let mut tr = TaylorSdre::new(
        &mut arm,
        w.clone(),
        &x0,
        TaylorOptions::default(),
        Expansion::General,
    )
    .expect("taylor");
    time(
        "Taylor re-centre (warm CARE, Schur form, column systems)",
        2_000,
        |i| {
            tr.recenter(&mut arm, &states[path(i)])
                .expect("taylor re-centre");
            black_box(&tr);
        },
    );
    println!(
        "ratios to exact (incl. dynamics / SDC given): general {:.3} / {:.3}, separable {:.3} / {:.3}",
        t_g / t_exact,
        t_gc / t_exact_c,
        t_s / t_exact,
        t_sc / t_exact_c
    );
}
