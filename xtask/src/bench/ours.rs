//! The ffsm side of `cargo xtask bench`: timings of the dynamics, the Riccati solvers and the
//! SDRE steps, with the problems they solve (so the peers can be handed identical inputs).

use super::BenchError;
use super::chain::SplitMix64;
use super::timing::{Plan, Stats, measure};
use faer::Mat;
use ffsm_dynamics::{
    Data, DynamicsError, Model, aba, aba_derivatives, crba, free_floating_terms, nonlinear_effects,
    reduced_forward_derivatives, reduced_forward_dynamics, rnea, rnea_derivatives,
    zero_momentum_base_twist,
};
use ffsm_riccati::{CareOptions, LyapunovFactor, LyapunovWorkspace, care, lyapunov};
use ffsm_sdre::{
    ArmFactorization, Expansion, FreeFloatingArm, PointwiseOptions, PointwiseSdre, SdcMatrices,
    SdcSystem, SdreGain, TaylorOptions, TaylorSdre, Weights,
};
use ffsm_spatial::{Force, Motion, Transform, Vec3};
use nalgebra::{DMatrix, DVector, Rotation3};
use std::hint::black_box;

/// q_ini of the paper (Section 5), degrees.
pub const Q_INI_DEG: [f64; 7] = [-20.0, 0.0, -10.0, -140.0, 110.0, 155.0, 70.0];

/// One state of a model: base pose (position, quaternion wxyz), q, q̇, τ and q̈ for RNEA.
#[derive(Debug, Clone)]
pub struct State {
    /// Base position in Σ_I (m).
    pub pos: [f64; 3],
    /// Base attitude, unit quaternion w, x, y, z.
    pub quat_wxyz: [f64; 4],
    /// Joint angles (rad).
    pub q: Vec<f64>,
    /// Joint rates (rad/s).
    pub qd: Vec<f64>,
    /// Joint torques for ABA (N·m).
    pub tau: Vec<f64>,
    /// Joint accelerations for RNEA (rad/s²).
    pub qdd: Vec<f64>,
}

impl State {
    /// A seeded random state: angles in [−π, π), rates in [−0.5, 0.5) rad/s, torques in
    /// [−100, 100) N·m, accelerations in [−0.1, 0.1) rad/s², base within 3 m, any attitude.
    pub fn random(n: usize, seed: u64) -> State {
        let mut r = SplitMix64(seed);
        let pi = std::f64::consts::PI;
        let pos = [
            r.uniform(-3.0, 3.0),
            r.uniform(-3.0, 3.0),
            r.uniform(-3.0, 3.0),
        ];
        let quat_wxyz = loop {
            let v = [
                r.uniform(-1.0, 1.0),
                r.uniform(-1.0, 1.0),
                r.uniform(-1.0, 1.0),
                r.uniform(-1.0, 1.0),
            ];
            let nn = v.iter().map(|x| x * x).sum::<f64>().sqrt();
            if (0.2..=1.0).contains(&nn) {
                break [v[0] / nn, v[1] / nn, v[2] / nn, v[3] / nn];
            }
        };
        State {
            pos,
            quat_wxyz,
            q: (0..n).map(|_| r.uniform(-pi, pi)).collect(),
            qd: (0..n).map(|_| r.uniform(-0.5, 0.5)).collect(),
            tau: (0..n).map(|_| r.uniform(-100.0, 100.0)).collect(),
            qdd: (0..n).map(|_| r.uniform(-0.1, 0.1)).collect(),
        }
    }

    /// The base pose as an ffsm transform (Σ_I ← base).
    pub fn pose(&self) -> Transform {
        let [w, x, y, z] = self.quat_wxyz;
        let uq = nalgebra::UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(w, x, y, z));
        Transform::new(
            Rotation3::from(uq).into_inner(),
            Vec3::new(self.pos[0], self.pos[1], self.pos[2]),
        )
    }
}

/// Dynamics timings on one model and state, and the values both sides must agree on.
pub struct DynFigures {
    /// `free_floating_terms` (the bundle).
    pub bundle: Stats,
    /// Floating-base ABA at the zero-momentum base twist.
    pub aba: Stats,
    /// CRBA.
    pub crba: Stats,
    /// RNEA with joint accelerations, base acceleration zero.
    pub rnea: Stats,
    /// RNEA with zero accelerations (nonlinear effects; None in the scaling runs).
    pub nle: Option<Stats>,
    /// `rnea_derivatives` at the state of the RNEA row.
    pub rnea_derivatives: Stats,
    /// `aba_derivatives` at the state of the ABA row.
    pub aba_derivatives: Stats,
    /// The reduced-dynamics derivatives and their finite-difference baseline (None in the
    /// scaling runs).
    pub reduced: Option<ReducedFigures>,
    /// The values at this state that the peer must reproduce.
    pub check: Check,
}

/// `reduced_forward_derivatives` against central finite differences of
/// `reduced_forward_dynamics` for the same three matrices.
pub struct ReducedFigures {
    /// `reduced_forward_derivatives` (∂q̈*/∂q, ∂q̈*/∂q̇, ∂q̈*/∂τ, and with them ∂τ*/∂q, ∂τ*/∂q̇
    /// and ∂(J_bm q̇)/∂q).
    pub analytic: Stats,
    /// Central differences of `reduced_forward_dynamics` for ∂q̈*/∂q, ∂q̈*/∂q̇, ∂q̈*/∂τ: two
    /// evaluations per column, 6n evaluations.
    pub central_fd: Stats,
    /// Worst of the three matrices of max |analytic − differences| / max |analytic|.
    pub fd_max_rel: f64,
}

/// Values at the benchmark state, in ffsm's conventions, that Pinocchio must reproduce before
/// its times are compared (pin_bench's "check" object).
pub struct Check {
    /// H* of the bundle.
    pub h_star: DMatrix<f64>,
    /// c* of the bundle.
    pub c_star: DVector<f64>,
    /// J_float of the bundle.
    pub j_float: DMatrix<f64>,
    /// The mass matrix `H` ((6+n)×(6+n), base block in Σ_I).
    pub mass: DMatrix<f64>,
    /// Joint accelerations of the ABA row.
    pub aba_qdd: DVector<f64>,
    /// Joint torques of the RNEA row.
    pub rnea_tau: DVector<f64>,
    /// Joint-joint blocks (n×n) of `drnea_dq`, `drnea_dv`, `daba_dq`, `daba_dv`, `daba_dtau`.
    pub drnea_dq: DMatrix<f64>,
    /// See `drnea_dq`.
    pub drnea_dv: DMatrix<f64>,
    /// See `drnea_dq`.
    pub daba_dq: DMatrix<f64>,
    /// See `drnea_dq`.
    pub daba_dv: DMatrix<f64>,
    /// See `drnea_dq`.
    pub daba_dtau: DMatrix<f64>,
}

fn dyn_err(what: &str, e: impl std::fmt::Display) -> BenchError {
    BenchError::Model(format!("{what}: {e}"))
}

/// The joint-joint block (rows and columns 6..) of a floating-base matrix.
fn joint_block(m: &DMatrix<f64>) -> DMatrix<f64> {
    let n = m.nrows() - 6;
    m.view((6, 6), (n, n)).into_owned()
}

/// Relative step of the central differences: ∛ε (balances truncation and rounding).
const FD_STEP: f64 = 6.0e-6;

/// Central differences of `reduced_forward_dynamics` in `x = [q, q̇, τ]` (perturbed in place and
/// restored): column j of `out[k]` is `(q̈*(x + h e_j) − q̈*(x − h e_j)) / 2h` for input `k`,
/// `h = FD_STEP · max(1, |x_j|)`. Allocation-free.
fn reduced_central_differences(
    model: &Model,
    d: &mut Data,
    pose: &Transform,
    x: &mut [Vec<f64>; 3],
    out: &mut [DMatrix<f64>; 3],
) -> Result<(), DynamicsError> {
    for (k, m) in out.iter_mut().enumerate() {
        for j in 0..m.ncols() {
            let x0 = x[k][j];
            let h = FD_STEP * x0.abs().max(1.0);
            x[k][j] = x0 + h;
            reduced_forward_dynamics(model, d, pose, &x[0], &x[1], &x[2])?;
            m.column_mut(j).copy_from(&d.qdd);
            x[k][j] = x0 - h;
            reduced_forward_dynamics(model, d, pose, &x[0], &x[1], &x[2])?;
            x[k][j] = x0;
            let inv = 0.5 / h;
            for (o, v) in m.column_mut(j).iter_mut().zip(d.qdd.iter()) {
                *o = (*o - v) * inv;
            }
        }
    }
    Ok(())
}

/// max |a − b| / max |a| (0 for two zero matrices).
fn rel_diff(a: &DMatrix<f64>, b: &DMatrix<f64>) -> f64 {
    let scale = a.amax().max(f64::MIN_POSITIVE);
    (a - b).amax() / scale
}

/// Times the bundle, ABA, CRBA, RNEA and the RNEA and ABA derivatives (and, when `all`, the
/// nonlinear effects and the reduced-dynamics derivatives against central differences) on
/// `model` at `s`, with end-effector frame `ee`.
pub fn dynamics(
    plan: Plan,
    model: &Model,
    ee: usize,
    s: &State,
    all: bool,
) -> Result<DynFigures, BenchError> {
    let mut d = Data::new(model);
    let pose = s.pose();
    let (q, qd, tau, qdd) = (&s.q[..], &s.qd[..], &s.tau[..], &s.qdd[..]);
    free_floating_terms(model, &mut d, &pose, q, qd, ee)
        .map_err(|e| dyn_err("free_floating_terms", e))?;
    let (h_star, c_star, j_float) = (
        d.ff.h_star.clone(),
        d.ff.c_star.clone(),
        d.ff.j_float.clone(),
    );
    let twist = zero_momentum_base_twist(model, &mut d, &pose, q, qd)
        .map_err(|e| dyn_err("zero_momentum_base_twist", e))?;
    aba(model, &mut d, &pose, q, &twist, qd, tau, &Force::zero()).map_err(|e| dyn_err("aba", e))?;
    let aba_qdd = d.qdd.clone();
    crba(model, &mut d, &pose, q).map_err(|e| dyn_err("crba", e))?;
    rnea(model, &mut d, &pose, q, &twist, qd, &Motion::zero(), qdd)
        .map_err(|e| dyn_err("rnea", e))?;
    let rnea_tau = d.tau.clone();
    rnea_derivatives(model, &mut d, &pose, q, &twist, qd, &Motion::zero(), qdd)
        .map_err(|e| dyn_err("rnea_derivatives", e))?;
    let mass = d.deriv.mass.clone();
    let (drnea_dq, drnea_dv) = (
        joint_block(&d.deriv.drnea_dq),
        joint_block(&d.deriv.drnea_dv),
    );
    aba_derivatives(model, &mut d, &pose, q, &twist, qd, tau, &Force::zero())
        .map_err(|e| dyn_err("aba_derivatives", e))?;
    let check = Check {
        h_star,
        c_star,
        j_float,
        mass,
        aba_qdd,
        rnea_tau,
        drnea_dq,
        drnea_dv,
        daba_dq: joint_block(&d.deriv.daba_dq),
        daba_dv: joint_block(&d.deriv.daba_dv),
        daba_dtau: joint_block(&d.deriv.daba_dtau),
    };
    // All calls above succeeded on these inputs, so the timed calls below cannot fail; their
    // results are discarded through black_box.
    let bundle = measure(plan, || {
        let _ = black_box(free_floating_terms(
            model,
            &mut d,
            black_box(&pose),
            black_box(q),
            black_box(qd),
            ee,
        ));
    });
    let aba_t = measure(plan, || {
        let _ = black_box(aba(
            model,
            &mut d,
            black_box(&pose),
            black_box(q),
            &twist,
            black_box(qd),
            tau,
            &Force::zero(),
        ));
    });
    let crba_t = measure(plan, || {
        let _ = black_box(crba(model, &mut d, black_box(&pose), black_box(q)));
    });
    let rnea_t = measure(plan, || {
        let _ = black_box(rnea(
            model,
            &mut d,
            black_box(&pose),
            black_box(q),
            &twist,
            black_box(qd),
            &Motion::zero(),
            qdd,
        ));
    });
    let rnea_d = measure(plan, || {
        let _ = black_box(rnea_derivatives(
            model,
            &mut d,
            black_box(&pose),
            black_box(q),
            &twist,
            black_box(qd),
            &Motion::zero(),
            qdd,
        ));
    });
    let aba_d = measure(plan, || {
        let _ = black_box(aba_derivatives(
            model,
            &mut d,
            black_box(&pose),
            black_box(q),
            &twist,
            black_box(qd),
            tau,
            &Force::zero(),
        ));
    });
    let (mut nle_t, mut reduced) = (None, None);
    if all {
        nle_t = Some(measure(plan, || {
            let _ = black_box(nonlinear_effects(
                model,
                &mut d,
                black_box(&pose),
                black_box(q),
                &twist,
                black_box(qd),
            ));
        }));
        reduced = Some(reduced_figures(plan, model, &mut d, &pose, s)?);
    }
    Ok(DynFigures {
        bundle,
        aba: aba_t,
        crba: crba_t,
        rnea: rnea_t,
        nle: nle_t,
        rnea_derivatives: rnea_d,
        aba_derivatives: aba_d,
        reduced,
        check,
    })
}

/// Times `reduced_forward_derivatives` and the central differences of the same three matrices
/// at `s` (joint torques `s.tau`), after checking that both give the same matrices.
fn reduced_figures(
    plan: Plan,
    model: &Model,
    d: &mut Data,
    pose: &Transform,
    s: &State,
) -> Result<ReducedFigures, BenchError> {
    let (q, qd, tau) = (&s.q[..], &s.qd[..], &s.tau[..]);
    let n = q.len();
    reduced_forward_derivatives(model, d, pose, q, qd, tau)
        .map_err(|e| dyn_err("reduced_forward_derivatives", e))?;
    let analytic = [
        d.deriv.dqdd_star_dq.clone(),
        d.deriv.dqdd_star_dqd.clone(),
        d.deriv.dqdd_star_dtau.clone(),
    ];
    let mut x = [q.to_vec(), qd.to_vec(), tau.to_vec()];
    let mut out = [
        DMatrix::zeros(n, n),
        DMatrix::zeros(n, n),
        DMatrix::zeros(n, n),
    ];
    reduced_central_differences(model, d, pose, &mut x, &mut out)
        .map_err(|e| dyn_err("reduced_forward_dynamics", e))?;
    let mut fd_max_rel: f64 = 0.0;
    for (what, a, f) in [
        ("dqdd*/dq", &analytic[0], &out[0]),
        ("dqdd*/dqd", &analytic[1], &out[1]),
        ("dqdd*/dtau", &analytic[2], &out[2]),
    ] {
        let e = rel_diff(a, f);
        if e.is_nan() || e > 1e-5 {
            return Err(BenchError::Disagree {
                peer: "central differences".into(),
                what: what.into(),
                err: e,
            });
        }
        fd_max_rel = fd_max_rel.max(e);
    }
    let analytic_t = measure(plan, || {
        let _ = black_box(reduced_forward_derivatives(
            model,
            d,
            black_box(pose),
            black_box(q),
            black_box(qd),
            tau,
        ));
    });
    let central_fd = measure(plan, || {
        let _ = black_box(reduced_central_differences(
            model,
            d,
            black_box(pose),
            &mut x,
            &mut out,
        ));
    });
    Ok(ReducedFigures {
        analytic: analytic_t,
        central_fd,
        fd_max_rel,
    })
}

/// A CARE problem `AᵀX + XA − XBR⁻¹BᵀX + Q = 0`.
pub struct CareProblem {
    /// Name (JSON key).
    pub name: String,
    /// A (n×n).
    pub a: Mat<f64>,
    /// B (n×m).
    pub b: Mat<f64>,
    /// Q (n×n, symmetric ≥ 0).
    pub q: Mat<f64>,
    /// R (m×m, symmetric > 0).
    pub r: Mat<f64>,
}

/// The 14-state FFSM problem at q_ini (base at the origin, at rest): `A = [[0, I₇], [0, 0]]`,
/// `B = [0; H*⁻¹]`, `Q = diag(1e10 I₇, 1e8 I₇)`, `R = I₇` (the pointwise SDRE of the paper's
/// Section 4 with the double-integrator factorization).
pub fn care14_problem(model: &Model) -> Result<CareProblem, BenchError> {
    let ee = model
        .frame_index("ee")
        .ok_or_else(|| BenchError::Model("no frame `ee`".into()))?;
    let mut d = Data::new(model);
    let q: Vec<f64> = Q_INI_DEG.iter().map(|x| x.to_radians()).collect();
    free_floating_terms(model, &mut d, &Transform::identity(), &q, &[0.0; 7], ee)
        .map_err(|e| dyn_err("free_floating_terms at q_ini", e))?;
    let hinv =
        d.ff.h_star
            .clone()
            .try_inverse()
            .ok_or_else(|| BenchError::Model("H* at q_ini is singular".into()))?;
    let k = 7;
    Ok(CareProblem {
        name: "care14".into(),
        a: Mat::from_fn(
            2 * k,
            2 * k,
            |i, j| if i < k && j == i + k { 1.0 } else { 0.0 },
        ),
        b: Mat::from_fn(2 * k, k, |i, j| if i >= k { hinv[(i - k, j)] } else { 0.0 }),
        q: Mat::from_fn(2 * k, 2 * k, |i, j| match (i == j, i < k) {
            (false, _) => 0.0,
            (true, true) => 1e10,
            (true, false) => 1e8,
        }),
        r: Mat::identity(k, k),
    })
}

/// A seeded random CARE of state size `n`, `m = max(n/2, 1)` inputs: A, B uniform in [−1, 1),
/// `Q = CᵀC + 10⁻² I` with C uniform, `R = I`.
pub fn random_care(n: usize, seed: u64) -> CareProblem {
    let mut r = SplitMix64(seed ^ (n as u64).wrapping_mul(0x9E37_79B9));
    let m = (n / 2).max(1);
    let a = Mat::from_fn(n, n, |_, _| r.uniform(-1.0, 1.0));
    let b = Mat::from_fn(n, m, |_, _| r.uniform(-1.0, 1.0));
    let c = Mat::from_fn(n, n, |_, _| r.uniform(-1.0, 1.0));
    let ctc = c.transpose() * &c;
    let q = Mat::from_fn(n, n, |i, j| {
        0.5 * (ctc[(i, j)] + ctc[(j, i)]) + if i == j { 1e-2 } else { 0.0 }
    });
    CareProblem {
        name: format!("care_n{n}"),
        a,
        b,
        q,
        r: Mat::identity(m, m),
    }
}

/// Times `care` (default options) on `p`; returns the statistics and the relative residual.
pub fn time_care(plan: Plan, p: &CareProblem) -> Result<(Stats, f64), BenchError> {
    time_care_with(plan, p, &CareOptions::default())
}

/// [`time_care`] with the given options (e.g. with the separation estimate, off by default).
pub fn time_care_with(
    plan: Plan,
    p: &CareProblem,
    opts: &CareOptions,
) -> Result<(Stats, f64), BenchError> {
    let s = care(p.a.as_ref(), p.b.as_ref(), p.q.as_ref(), p.r.as_ref(), opts)
        .map_err(|e| BenchError::Model(format!("care on {}: {e}", p.name)))?;
    let t = measure(plan, || {
        let _ = black_box(care(
            black_box(p.a.as_ref()),
            p.b.as_ref(),
            p.q.as_ref(),
            p.r.as_ref(),
            opts,
        ));
    });
    Ok((t, s.relative_residual))
}

/// Times `care_in_place` (default options) on `p` with one caller-owned `CareWorkspace` held
/// across calls (the product path of the exact pointwise SDRE).
pub fn time_care_in_place(plan: Plan, p: &CareProblem) -> Result<Stats, BenchError> {
    let n = p.a.nrows();
    let mut ws = ffsm_riccati::CareWorkspace::new(n, p.b.ncols());
    let mut x = Mat::<f64>::zeros(n, n);
    let opts = CareOptions::default();
    let mut solve = || {
        ffsm_riccati::care_in_place(
            black_box(p.a.as_ref()),
            p.b.as_ref(),
            p.q.as_ref(),
            p.r.as_ref(),
            &opts,
            x.as_mut(),
            &mut ws,
        )
    };
    solve().map_err(|e| BenchError::Model(format!("care_in_place on {}: {e}", p.name)))?;
    Ok(measure(plan, || {
        let _ = black_box(solve());
    }))
}

/// The Lyapunov figures at n = 14 on the closed loop `A_c = A − BR⁻¹BᵀX` of the CARE14
/// solution: `AcᵀY + YAc + Q = 0`.
pub struct LyapFigures {
    /// `LyapunovFactor::solve_into` with the factorization prepared once.
    pub prepared: Stats,
    /// `lyapunov` (Schur form included), the like-for-like figure against SciPy.
    pub full: Stats,
    /// Relative residual ‖AcᵀY + YAc + Q‖ / (2‖Ac‖‖Y‖ + ‖Q‖) (Frobenius).
    pub residual: f64,
    /// A_c.
    pub ac: Mat<f64>,
    /// Q.
    pub q: Mat<f64>,
}

/// Times the Lyapunov solves on the CARE14 closed loop.
pub fn lyap14(plan: Plan, p: &CareProblem) -> Result<LyapFigures, BenchError> {
    let s = care(
        p.a.as_ref(),
        p.b.as_ref(),
        p.q.as_ref(),
        p.r.as_ref(),
        &CareOptions::default(),
    )
    .map_err(|e| BenchError::Model(format!("care14: {e}")))?;
    let ac = &p.a - &p.b * p.b.transpose() * &s.x;
    let f = LyapunovFactor::new(ac.as_ref())
        .map_err(|e| BenchError::Model(format!("LyapunovFactor: {e}")))?;
    let n = ac.nrows();
    let mut ws = LyapunovWorkspace::new(n);
    let mut y = Mat::<f64>::zeros(n, n);
    f.solve_into(p.q.as_ref(), y.as_mut(), &mut ws)
        .map_err(|e| BenchError::Model(format!("Lyapunov solve: {e}")))?;
    let res = ac.transpose() * &y + &y * &ac + &p.q;
    let residual = res.norm_l2() / (2.0 * ac.norm_l2() * y.norm_l2() + p.q.norm_l2());
    let prepared = measure(plan, || {
        let _ = black_box(f.solve_into(black_box(p.q.as_ref()), y.as_mut(), &mut ws));
    });
    let full = measure(plan, || {
        let _ = black_box(lyapunov(black_box(ac.as_ref()), p.q.as_ref()));
    });
    Ok(LyapFigures {
        prepared,
        full,
        residual,
        ac,
        q: p.q.clone(),
    })
}

/// SDRE step timings on ffsm7 (as in crates/ffsm-sdre/benches/step.rs, dynamics included):
/// consecutive control steps along a short path of states near q_ini.
pub struct SdreFigures {
    /// TaylorSdre order 1, general expansion (one Lyapunov solve per order).
    pub taylor: Stats,
    /// TaylorSdre order 1, separable expansion (paper eq. 22).
    pub taylor_separable: Stats,
    /// PointwiseSdre (a CARE per step, warm-started Newton–Kleinman).
    pub exact: Stats,
}

/// Times one SDRE control step (`SdreGain::regulate`, dynamics evaluation included).
pub fn sdre_steps(plan: Plan, model: &Model) -> Result<SdreFigures, BenchError> {
    let n = 7;
    let deg = std::f64::consts::PI / 180.0;
    let mut x0 = DVector::zeros(14);
    for i in 0..n {
        x0[i] = Q_INI_DEG[i] * deg;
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
    let sd = |e: ffsm_sdre::SdreError| BenchError::Model(format!("ffsm-sdre: {e}"));
    let w = Weights::new(14, 7, 6, q, DMatrix::identity(7, 7), s).map_err(sd)?;
    // 64 states 0.01° and 0.001 °/s apart, walked forth and back
    let states: Vec<DVector<f64>> = (0..64)
        .map(|k| {
            let mut x = x0.clone();
            for i in 0..n {
                x[i] += 0.01 * deg * k as f64 * (1.0 + 0.1 * i as f64);
                x[n + i] = 0.001 * deg * k as f64;
            }
            x
        })
        .collect();
    let path = |i: usize| {
        let k = i % 128;
        if k < 64 { k } else { 127 - k }
    };
    let mut arm = FreeFloatingArm::new(
        model.clone(),
        Transform::identity(),
        ArmFactorization::Coriolis,
    )
    .map_err(sd)?;
    let mut u = DVector::zeros(7);
    let mut sdc = SdcMatrices::for_system(&arm);
    arm.evaluate(&x0, &mut sdc).map_err(sd)?;

    let mut exact = PointwiseSdre::new(&arm, w.clone(), PointwiseOptions::default()).map_err(sd)?;
    for (i, _) in states.iter().enumerate().take(128) {
        exact
            .regulate(&mut arm, &states[path(i)], &mut u)
            .map_err(sd)?;
    }
    let mut i = 0usize;
    let exact_t = measure(plan, || {
        let _ = black_box(exact.regulate(&mut arm, &states[path(i)], &mut u));
        i += 1;
    });
    let mut taylor = TaylorSdre::new(
        &mut arm,
        w.clone(),
        &x0,
        TaylorOptions::default(),
        Expansion::General,
    )
    .map_err(sd)?;
    taylor.regulate(&mut arm, &states[1], &mut u).map_err(sd)?;
    let mut i = 0usize;
    let taylor_t = measure(plan, || {
        let _ = black_box(taylor.regulate(&mut arm, &states[path(i)], &mut u));
        i += 1;
    });
    let basis = arm.separable_basis();
    let mut sep = TaylorSdre::new(
        &mut arm,
        w,
        &x0,
        TaylorOptions::default(),
        Expansion::Separable(basis),
    )
    .map_err(sd)?;
    sep.regulate(&mut arm, &states[1], &mut u).map_err(sd)?;
    let mut i = 0usize;
    let sep_t = measure(plan, || {
        let _ = black_box(sep.regulate(&mut arm, &states[path(i)], &mut u));
        i += 1;
    });
    Ok(SdreFigures {
        taylor: taylor_t,
        taylor_separable: sep_t,
        exact: exact_t,
    })
}
