//! Timing benchmark (never a test): CARE on the FFSM-like 14-state problem (cold and warm
//! started; default SDA and the Schur method; the convenience `care` and the in-place core with a
//! held workspace), prepared Lyapunov solves and Sylvester at n = 14, this crate's small kernels
//! against faer's, and CARE for n = 4..100 (convenience and in-place).
//! Median of repeated runs with `std::time::Instant`; run with
//! `cargo bench -p ffsm-riccati --bench riccati`.

#[path = "../tests/common/mod.rs"]
mod common;

use std::hint::black_box;
use std::time::{Duration, Instant};

use common::*;
use faer::Mat;
use ffsm_riccati::{
    CareAlgorithm, CareOptions, CareWorkspace, LyapunovFactor, LyapunovWorkspace, care,
    care_in_place, care_warm, care_warm_in_place, sylvester,
};

/// Median time of `f` over batches sized to last ≥ ~2 ms each, 15 batches.
fn median<F: FnMut()>(mut f: F) -> Duration {
    let t0 = Instant::now();
    f();
    let once = t0.elapsed().max(Duration::from_nanos(50));
    let per_batch = ((2e-3 / once.as_secs_f64()).ceil() as usize).clamp(1, 100_000);
    let mut v: Vec<f64> = (0..15)
        .map(|_| {
            let t = Instant::now();
            for _ in 0..per_batch {
                f();
            }
            t.elapsed().as_secs_f64() / per_batch as f64
        })
        .collect();
    v.sort_by(f64::total_cmp);
    Duration::from_secs_f64(v[v.len() / 2])
}

fn fmt(d: Duration) -> String {
    format!("{:10.2} µs", d.as_secs_f64() * 1e6)
}

/// Nanoseconds, for the kernels that take well under a microsecond.
fn fmt_ns(d: Duration) -> String {
    format!("{:10.1} ns", d.as_secs_f64() * 1e9)
}

fn main() {
    let opts = CareOptions::default();
    let h = synthetic_hstar();
    let (a, b, q, r) = ffsm_problem(h.as_ref(), 1e10, 1e8);
    let s = care(a.as_ref(), b.as_ref(), q.as_ref(), r.as_ref(), &opts).expect("care");
    println!(
        "ffsm14: {:?}, relative residual {:.3e}, refinement steps {}, rcond(U11) {:.3e}",
        s.method, s.relative_residual, s.refinement_steps, s.condition_estimate
    );
    let t = median(|| {
        black_box(care(a.as_ref(), b.as_ref(), q.as_ref(), r.as_ref(), &opts).unwrap());
    });
    println!("care ffsm n=14 (default options)          {}", fmt(t));
    let mut ws = CareWorkspace::new(14, 7);
    let mut xout = Mat::<f64>::zeros(14, 14);
    let t = median(|| {
        black_box(
            care_in_place(
                a.as_ref(),
                b.as_ref(),
                q.as_ref(),
                r.as_ref(),
                &opts,
                xout.as_mut(),
                &mut ws,
            )
            .unwrap(),
        );
    });
    println!("care_in_place ffsm n=14 (held workspace)  {}", fmt(t));
    let with_sep = CareOptions {
        estimate_sep: true,
        ..CareOptions::default()
    };
    let t = median(|| {
        black_box(care(a.as_ref(), b.as_ref(), q.as_ref(), r.as_ref(), &with_sep).unwrap());
    });
    println!("care ffsm n=14 (estimate_sep = true)      {}", fmt(t));
    let no_ref = CareOptions {
        estimate_sep: false,
        refine: false,
        ..CareOptions::default()
    };
    let t = median(|| {
        black_box(care(a.as_ref(), b.as_ref(), q.as_ref(), r.as_ref(), &no_ref).unwrap());
    });
    println!("care ffsm n=14 (no refinement, no sep)    {}", fmt(t));
    let schur = CareOptions {
        algorithm: CareAlgorithm::Schur,
        ..CareOptions::default()
    };
    let t = median(|| {
        black_box(care(a.as_ref(), b.as_ref(), q.as_ref(), r.as_ref(), &schur).unwrap());
    });
    println!("care ffsm n=14 (algorithm = Schur)        {}", fmt(t));

    // warm start: previous X for H* perturbed by a relative δ in one row/column pair
    for &delta in &[1e-5, 1e-3] {
        let mut h2 = h.clone();
        for j in 0..7 {
            h2[(0, j)] *= 1.0 + delta;
            h2[(j, 0)] *= 1.0 + delta;
        }
        let (a2, b2, q2, r2) = ffsm_problem(h2.as_ref(), 1e10, 1e8);
        let prev = care(a2.as_ref(), b2.as_ref(), q2.as_ref(), r2.as_ref(), &opts).unwrap();
        let w = care_warm(
            a.as_ref(),
            b.as_ref(),
            q.as_ref(),
            r.as_ref(),
            prev.x.as_ref(),
            &opts,
        )
        .unwrap();
        println!(
            "warm δ={delta:e}: {:?}, steps {}, relative residual {:.3e}",
            w.method, w.refinement_steps, w.relative_residual
        );
        let t = median(|| {
            black_box(
                care_warm(
                    a.as_ref(),
                    b.as_ref(),
                    q.as_ref(),
                    r.as_ref(),
                    prev.x.as_ref(),
                    &opts,
                )
                .unwrap(),
            );
        });
        println!("care_warm ffsm n=14 δ={delta:e} (default)   {}", fmt(t));
        let t = median(|| {
            xout.copy_from(prev.x.as_ref());
            black_box(
                care_warm_in_place(
                    a.as_ref(),
                    b.as_ref(),
                    q.as_ref(),
                    r.as_ref(),
                    &opts,
                    xout.as_mut(),
                    &mut ws,
                )
                .unwrap(),
            );
        });
        println!("care_warm_in_place n=14 δ={delta:e} (held ws) {}", fmt(t));
    }

    // Lyapunov with a prepared factorization (closed loop of the FFSM problem)
    let gx = &b * b.transpose() * &s.x;
    let ac = &a - gx;
    let f = LyapunovFactor::new(ac.as_ref()).unwrap();
    let mut ws = LyapunovWorkspace::new(14);
    let mut out = Mat::<f64>::zeros(14, 14);
    let t = median(|| {
        f.solve_into(black_box(q.as_ref()), out.as_mut(), &mut ws)
            .unwrap();
    });
    println!("lyapunov prepared solve_into n=14         {}", fmt(t));
    let t = median(|| {
        black_box(LyapunovFactor::new(ac.as_ref()).unwrap());
    });
    println!("lyapunov factor (Schur) n=14              {}", fmt(t));
    let mut fp = f.clone();
    fp.prepare_column_systems().unwrap();
    let t = median(|| {
        fp.solve_into(black_box(q.as_ref()), out.as_mut(), &mut ws)
            .unwrap();
    });
    println!("lyapunov prepared + column systems n=14   {}", fmt(t));
    let t = median(|| {
        let mut g = f.clone();
        g.prepare_column_systems().unwrap();
        black_box(g);
    });
    println!("lyapunov column systems (prepare) n=14    {}", fmt(t));
    let qs = Mat::from_fn(14, 14, |i, j| -q[(i, j)]);
    let mut y = qs.clone();
    let t = median(|| {
        y.copy_from(qs.as_ref());
        fp.solve_schur_symmetric(y.as_mut(), &mut ws).unwrap();
        black_box(&y);
    });
    println!("lyapunov Schur-coordinate symmetric n=14  {}", fmt(t));
    let mut rng = Rng(1);
    let sa = rng.mat(14, 14) - eye(14) * 3.0;
    let sb = rng.mat(14, 14) - eye(14) * 3.0;
    let sc = rng.mat(14, 14);
    let t = median(|| {
        black_box(sylvester(sa.as_ref(), sb.as_ref(), sc.as_ref()).unwrap());
    });
    println!("sylvester n=14 (incl. both Schur forms)   {}", fmt(t));

    // this crate's small dense kernels against faer's public ones (sequential), same inputs
    for &n in &[14usize, 28] {
        let mut rng = Rng(7 + n as u64);
        let g = rng.mat(n, n);
        let spd = g.transpose() * &g + eye(n) * n as f64;
        let mut kin = ffsm_riccati::kernel_bench::KernelInput::new(spd.as_ref());
        let t = median(|| {
            black_box(kin.faer_cholesky_logdet());
        });
        println!("kernel cholesky n={n:2} faer llt            {}", fmt(t));
        let t = median(|| {
            black_box(black_box(&mut kin).faer_cholesky());
        });
        println!("kernel cholesky n={n:2} faer llt (no det)   {}", fmt(t));
        let lmat = spd.llt(faer::Side::Lower).expect("spd").L().to_owned();
        let lin = ffsm_riccati::kernel_bench::KernelInput::new(lmat.as_ref());
        let mut kin = ffsm_riccati::kernel_bench::KernelInput::new(g.as_ref());
        let t = median(|| {
            black_box(black_box(&mut kin).faer_trsm(&lin));
        });
        println!("kernel trsm n={n:2} faer lower_triangular   {}", fmt(t));
        let t = median(|| {
            black_box(black_box(&mut kin).ours_householder());
        });
        println!("kernel householder n={n:2} ours             {}", fmt_ns(t));
        let t = median(|| {
            black_box(black_box(&mut kin).faer_householder());
        });
        println!("kernel householder n={n:2} faer             {}", fmt_ns(t));
        let t = median(|| {
            black_box(black_box(&kin).ours_givens());
        });
        println!("kernel givens ×{n:2} ours                   {}", fmt_ns(t));
        let t = median(|| {
            black_box(black_box(&kin).faer_givens());
        });
        println!("kernel givens ×{n:2} faer rotg              {}", fmt_ns(t));

        let mut kin = ffsm_riccati::kernel_bench::KernelInput::new(g.as_ref());
        let t = median(|| {
            black_box(kin.ours_lu());
        });
        println!("kernel lu n={n:2} ours                      {}", fmt(t));
        let t = median(|| {
            black_box(kin.faer_lu());
        });
        println!("kernel lu n={n:2} faer partial_pivoting     {}", fmt(t));
        let rhs = ffsm_riccati::kernel_bench::KernelInput::new(rng.mat(n, n).as_ref());
        let t = median(|| {
            black_box(black_box(&mut kin).ours_solve(&rhs));
        });
        println!("kernel solve n={n:2} ours solve_rows        {}", fmt(t));
        let t = median(|| {
            black_box(black_box(&mut kin).faer_solve(&rhs));
        });
        println!("kernel solve n={n:2} faer lu + solve        {}", fmt(t));
        let t = median(|| {
            black_box(kin.ours_hessenberg());
        });
        println!("kernel hessenberg n={n:2} ours              {}", fmt(t));
        let t = median(|| {
            black_box(kin.faer_hessenberg());
        });
        println!("kernel hessenberg n={n:2} faer              {}", fmt(t));
    }

    // The matrix exponential at the SDRE sweep's order (15 = 14 states + the affine column),
    // a random matrix at 1-norm 8 with a stable shift, as the sweep's step matrices A_cl·h are.
    {
        let n = 15;
        let mut rng = Rng(15);
        let a0 = rng.mat(n, n);
        let n1 = (0..n)
            .map(|j| (0..n).map(|i| a0[(i, j)].abs()).sum::<f64>())
            .fold(0.0, f64::max);
        let a = Mat::from_fn(n, n, |i, j| {
            a0[(i, j)] * 8.0 / n1 - if i == j { 2.0 } else { 0.0 }
        });
        let mut ws = ffsm_riccati::ExpmWorkspace::new(n);
        let t = median(|| {
            black_box(ws.expm(black_box(a.as_ref())).map(|e| e[(0, 0)]).ok());
        });
        println!("expm n={n} ours                            {}", fmt(t));
        let na = nalgebra::DMatrix::from_fn(n, n, |i, j| a[(i, j)]);
        let t = median(|| {
            black_box(black_box(&na).exp());
        });
        println!("expm n={n} nalgebra exp                    {}", fmt(t));
    }

    for &n in &[4usize, 8, 16, 32, 64, 100] {
        let mut rng = Rng(100 + n as u64);
        let m = (n / 2).max(1);
        let a = rng.mat(n, n);
        let b = rng.mat(n, m);
        let c = rng.mat(n, n);
        let q = c.transpose() * &c + eye(n) * 1e-2;
        let q = Mat::from_fn(n, n, |i, j| 0.5 * (q[(i, j)] + q[(j, i)]));
        let r = eye(m);
        let s = care(a.as_ref(), b.as_ref(), q.as_ref(), r.as_ref(), &opts).unwrap();
        let t = median(|| {
            black_box(care(a.as_ref(), b.as_ref(), q.as_ref(), r.as_ref(), &opts).unwrap());
        });
        let mut rws = CareWorkspace::new(n, m);
        let mut rx = Mat::<f64>::zeros(n, n);
        let t2 = median(|| {
            black_box(
                care_in_place(
                    a.as_ref(),
                    b.as_ref(),
                    q.as_ref(),
                    r.as_ref(),
                    &opts,
                    rx.as_mut(),
                    &mut rws,
                )
                .unwrap(),
            );
        });
        println!("care_in_place random n={n:3} (held ws)       {}", fmt(t2));
        println!(
            "care random n={n:3} m={m:2}                    {}   ({:?}, rel. residual {:.2e}, steps {})",
            fmt(t),
            s.method,
            s.relative_residual,
            s.refinement_steps
        );
    }
}
