//! Optimal re-planning of the desired joint path by sequential convex programming: the correction of [`crate::replan::CorrectedTrajectory`] optimized for the least peak torque or energy (paper eq. 31) within a fraction of the end-effector tolerance (eq. 28), each subproblem a second-order cone program on the analytical derivatives, solved by Clarabel.
//!
//! **Variables.** The correction coefficients `c` (rad; joint `i`, basis `b`:
//! `q_i(t) += c_ib φ_b(s)`, the bumps of [`crate::replan::bump`], which vanish with their first two
//! derivatives at both ends, so the move stays rest to rest), and per subproblem the step `δc`, the
//! peak epigraph variable `t` and one elastic slack `σ ≥ 0`.
//!
//! **Linearizations at the iterate.** The reduced inverse dynamics `τ* = H*(q) q̈ + c*(q, q̇)`
//! (eq. 5) by [`ffsm_dynamics::reduced_inverse_derivatives`]:
//! `δτ = ∂τ*/∂q δq + ∂τ*/∂q̇ δq̇ + H* δq̈` with `δq = Φ δc`; the end-effector pose along the
//! zero-momentum base motion, the base attitude's path dependence included, by
//! [`ffsm_dynamics::PathSensitivity`] on the linearization grid; the base angular rate in base
//! axes `(J_bm q̇)_ω` by [`ffsm_dynamics::zero_momentum_twist_derivatives`]; joint positions and
//! rates are linear in `c` and enter exactly.
//!
//! **Subproblem** (a second-order cone program): minimize `t/τ̂` (peak), or the Gauss–Newton
//! model of `E/Ê` with `E = Σ_j ∫ (q̇_j τ_j)² dt` (energy), or `t/τ̂ + w E/Ê` (mix), plus `μσ`,
//! subject to `|τ_ij + g_ij δc| ≤ t` at the screened samples, the end-effector deviation from
//! the original path as Euclidean cones `‖e_p + J_p δc‖ ≤ f·tol_p (1 + σ)` and
//! `‖e_o + J_o δc‖ ≤ f·tol_o (1 + σ)` on the check grid, torque, joint-rate, position and
//! base-rate limits `(1 + σ)`-relaxed, and the trust region `|δc| ≤ Δ`. The elastic slack keeps
//! every subproblem feasible; a plan is feasible when every constraint holds on the caller's
//! grid. **Row generation:** every row and cone that can reach its bound within the trust
//! region (a row moves by at most `Δ‖g‖₁`; a cone only where the per-component bound
//! `‖(|e_a| + Δ‖J_a‖₁)_a‖ ≥ f·tol`), at every node of the check grid, is a candidate; the solver
//! first gets only those near their bound (torque rows within 3 % of the peak, cones at the local
//! maxima in time of the deviation above 85 % of the tolerance, limits within 10–20 %) and the
//! ones binding at the previous subproblem's solution; after each solve the violated candidates
//! join and the subproblem is solved again (at most 8 times), so the step is that of
//! the subproblem with every candidate, at the factorization cost of the active ones only (the
//! cones on the linearization grid's spacing alone let trial steps of the paper case through
//! to a deviation at the nodes between them). The subproblems hold the deviation
//! 2 % inside its bound, so that the linearization's second-order overshoot does not land in the
//! penalty: on the paper case, trial steps at a radius of 0.01 rad overshot a 0.5 % margin by
//! 0.1–0.5 % and were rejected, which halved the usable steps. Every constraint row is one-sided
//! and kept only on the side that can come near its bound.
//!
//! **Trust region.** A step is accepted when the true merit (objective + `μ`·largest relative
//! violation, evaluated on the check grid) falls by at least a tenth of what the model predicted;
//! the radius grows ×1.5 after a ratio above 3/4 at the boundary (×2 overshot into rejections
//! every other step on the paper case), halves after a rejection; a rejected step keeps the
//! linearization (its rows, screened for the larger radius, cover the smaller one). The
//! iteration stops when the predicted decrease falls below `tol` or the radius below
//! `Δ_min`. If the result violates a constraint on the caller's grid though not on the check
//! grid (between check samples), the enforced fraction or limits are tightened by the overshoot
//! and the penalty raised ×10, and the iterations go on (up to three rounds, a quarter of
//! `max_iterations` each); if it violates on the check grid too, the penalty was not exact and is
//! raised ×10. Torque rows are screened: samples of the linearization grid and the local maxima of
//! `|τ_j|` on the check grid above 60 % of the current peak (so the peak between coarse samples
//! cannot escape), likewise joint rates and the limits near activity; screening is re-done at
//! every iterate and the acceptance test sees every sample. Deterministic: Clarabel runs
//! single-threaded, the same input gives the same plan.

use crate::PlannerError;
use crate::desired::DesiredMotion;
use crate::file::{ReplanObjective, ReplanSpec};
use crate::metrics::{ee_error, energy_index};
use crate::problem::Limits;
use crate::replan::{CorrectedTrajectory, ReplanProblem, bump};
use crate::trajectory::JointTrajectory;
use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettingsBuilder, DefaultSolver, IPSolver, SolverStatus, SupportedConeT,
};
use ffsm_dynamics::{
    Data, PathSensitivity, reduced_inverse_derivatives, zero_momentum_twist_derivatives,
};
use ffsm_spatial::{Transform, Vec3, so3};
use nalgebra::{DMatrix, DVector};

/// Settings of [`scp_replan`].
#[derive(Debug, Clone, PartialEq)]
pub struct ScpSpec {
    /// Basis functions per joint.
    pub basis: usize,
    /// The end-effector path must stay within this fraction of the tolerances of eq. 28.
    pub tolerance_fraction: f64,
    /// What is minimized.
    pub objective: ReplanObjective,
    /// Step of the linearization grid of the end-effector path and base rate (s).
    pub dt_linearize: f64,
    /// Step of the check grid on which every step is judged (s).
    pub dt_check: f64,
    /// SCP iterations (subproblems solved) at most before the tightening rounds.
    pub max_iterations: usize,
    /// Initial trust-region radius (rad, per coefficient).
    pub trust_radius: f64,
    /// Smallest radius before stopping (rad).
    pub min_trust_radius: f64,
    /// Stop when the predicted merit decrease is below this.
    pub tol: f64,
    /// Penalty weight μ of the relative violation (raised ×10 when the iterations end at a
    /// violating point, so that the penalty is exact).
    pub penalty: f64,
}

impl Default for ScpSpec {
    /// The defaults of a scenario's `replan` section ([`ReplanSpec::default`]).
    fn default() -> Self {
        Self::from_replan(&ReplanSpec::default())
    }
}

impl ScpSpec {
    /// The settings of a scenario's `replan` section (the rest at their defaults).
    pub fn from_replan(r: &ReplanSpec) -> Self {
        Self {
            basis: r.basis,
            tolerance_fraction: r.tolerance_fraction,
            objective: r.objective,
            dt_linearize: r.dt,
            dt_check: r.dt_check,
            max_iterations: r.max_iterations,
            trust_radius: 0.02,
            min_trust_radius: 1e-7,
            tol: 1e-7,
            penalty: 10.0,
        }
    }

    fn validate(&self) -> Result<(), PlannerError> {
        let bad =
            |name: &'static str, reason: String| PlannerError::InvalidArgument { name, reason };
        if self.basis == 0 {
            return Err(bad("basis", "must be ≥ 1".into()));
        }
        let positive = [
            ("tolerance_fraction", self.tolerance_fraction),
            ("dt_linearize", self.dt_linearize),
            ("dt_check", self.dt_check),
            ("trust_radius", self.trust_radius),
            ("min_trust_radius", self.min_trust_radius),
            ("tol", self.tol),
            ("penalty", self.penalty),
        ];
        for (name, v) in positive {
            if !(v > 0.0 && v.is_finite()) {
                return Err(bad(name, format!("must be finite and > 0, got {v}")));
            }
        }
        if let ReplanObjective::Mix { energy_weight } = self.objective
            && !(energy_weight >= 0.0 && energy_weight.is_finite())
        {
            return Err(bad(
                "energy_weight",
                format!("must be finite and ≥ 0, got {energy_weight}"),
            ));
        }
        Ok(())
    }
}

/// What [`scp_replan`] reached: its iterations and the result judged on the grid it was given
/// (the scenario's).
#[derive(Debug, Clone, PartialEq)]
pub struct ScpSummary {
    /// Subproblems solved.
    pub iterations: usize,
    /// Steps accepted.
    pub accepted: usize,
    /// The objective (ratios against the original path) at the start and at the end, on the
    /// check grid.
    pub objective: (f64, f64),
    /// The result on the caller's grid ([`assess`]).
    pub result: Assessment,
    /// The coefficients (rad), joint-major.
    pub coeffs: Vec<f64>,
    /// Largest |Δq| of the correction on the caller's grid (deg).
    pub max_correction_deg: f64,
    /// Wall time of the re-planning (s).
    pub wall_time_s: f64,
}

/// One evaluation of a candidate on a grid: the true objective pieces and violations.
struct Eval {
    motion: DesiredMotion,
    peak: f64,
    energy: f64,
    /// Largest relative violation over every constraint and sample (0 if none).
    violation: f64,
    /// The constraint of that violation ("none" when every one holds).
    worst: &'static str,
    max_dev: (f64, f64),
}

struct Ctx<'a, T: JointTrajectory + Clone> {
    pb: &'a ReplanProblem<'a, T>,
    spec: &'a ScpSpec,
    limits: &'a Limits,
    n: usize,
    m: usize,
    reference_check: DesiredMotion,
    reference_lin: DesiredMotion,
    peak_ref: f64,
    energy_ref: f64,
    /// The tolerance fraction the iterations enforce (the spec's, tightened when the caller's
    /// grid finds a deviation between check samples).
    fraction: f64,
    /// The tolerance fraction and limits the merit judges against: the spec's, tightened by the
    /// rounds (without the subproblems' margin).
    merit_fraction: f64,
    /// The penalty weight in force.
    penalty: f64,
    /// The factor on the torque, rate and position limits the subproblems enforce (1, tightened
    /// when the caller's grid finds a violation between check samples).
    limit_scale: f64,
    /// Iterations allowed in all (the spec's, plus a quarter of it per tightening round).
    budget: usize,
    /// Times of the caller's grid where a limit came near: sampled in every later subproblem.
    extra_times: Vec<f64>,
}

impl<T: JointTrajectory + Clone> Ctx<'_, T> {
    fn trajectory(&self, c: &[f64]) -> CorrectedTrajectory<T> {
        CorrectedTrajectory {
            base: self.pb.base.clone(),
            t0: self.pb.window.0,
            duration: self.pb.window.1,
            basis: self.spec.basis,
            coeffs_deg: c.iter().map(|v| v.to_degrees()).collect(),
        }
    }

    fn objective(&self, peak: f64, energy: f64) -> f64 {
        match self.spec.objective {
            ReplanObjective::Peak => peak / self.peak_ref,
            ReplanObjective::Energy => energy / self.energy_ref,
            ReplanObjective::Mix { energy_weight } => {
                peak / self.peak_ref + energy_weight * energy / self.energy_ref
            }
        }
    }

    fn merit(&self, e: &Eval) -> f64 {
        self.objective(e.peak, e.energy) + self.penalty * e.violation
    }

    /// Evaluates `c` on the grid `dt` against `reference` (the original path on that grid), the
    /// end-effector deviation against the spec's fraction (the true constraint; the subproblems
    /// enforce the tighter [`Ctx::fraction`]).
    fn evaluate(
        &self,
        c: &[f64],
        dt: f64,
        reference: &DesiredMotion,
    ) -> Result<Eval, PlannerError> {
        self.evaluate_at(c, dt, reference, self.merit_fraction, self.limit_scale)
    }

    /// [`Ctx::evaluate`] against the tolerance fraction `f`.
    fn evaluate_at(
        &self,
        c: &[f64],
        dt: f64,
        reference: &DesiredMotion,
        f: f64,
        ls: f64,
    ) -> Result<Eval, PlannerError> {
        let pb = self.pb;
        let motion = pb.motion_of(&self.trajectory(c), dt)?;
        let kf = motion.k_final.min(reference.k_final);
        let lim = self.limits;
        let (tp, to) = (f * pb.tolerances.0, f * pb.tolerances.1);
        let (mut peak, mut dp, mut dr) = (0.0f64, 0.0f64, 0.0f64);
        let (mut viol, mut worst) = (0.0f64, "none");
        let mut see = |v: f64, what: &'static str| {
            if v > viol {
                viol = v;
                worst = what;
            }
        };
        for k in 0..=kf {
            let (ep, eo) = ee_error(&reference.ee_pose[k], &motion.ee_pose[k]);
            dp = dp.max(ep.norm());
            dr = dr.max(eo.norm());
            see(ep.norm() / tp - 1.0, "end-effector position deviation");
            see(eo.norm() / to - 1.0, "end-effector orientation deviation");
            for j in 0..self.n {
                let tau = motion.tau[k][j];
                peak = peak.max(tau.abs());
                see(tau / (ls * lim.u_max[j]) - 1.0, "torque upper limit");
                see(tau / (ls * lim.u_min[j]) - 1.0, "torque lower limit");
                see(
                    motion.qd[k][j].abs() / (ls * lim.joint_rate_max[j]) - 1.0,
                    "joint rate limit",
                );
                if let Some((lo, hi)) = lim.joint_position[j] {
                    let q = motion.q[k][j];
                    let span = (hi - lo).abs().max(1e-12);
                    let shrink = 0.5 * span * (1.0 - ls);
                    let (lo, hi) = (lo + shrink, hi - shrink);
                    see((q - hi) / span, "joint position upper limit");
                    see((lo - q) / span, "joint position lower limit");
                }
            }
            let wb = motion.base_pose[k].rot.tr_mul(&motion.base_twist[k].ang);
            for a in 0..3 {
                see(
                    wb[a].abs() / (ls * lim.base_rate_max[a]) - 1.0,
                    "base angular rate limit",
                );
            }
        }
        let energy = energy_index(&motion.qd, &motion.tau, motion.dt, kf);
        if !(peak.is_finite() && energy.is_finite() && viol.is_finite()) {
            return Err(PlannerError::NonFinite {
                quantity: "SCP re-planning evaluation",
                index: 0,
                value: peak + energy + viol,
                time: 0.0,
            });
        }
        Ok(Eval {
            motion,
            peak,
            energy,
            violation: viol.max(0.0),
            worst,
            max_dev: (dp, dr),
        })
    }

    /// Basis values at time `t`: `(φ_b(s), φ_b'(s)/T, φ_b''(s)/T²)` for every `b`.
    fn basis_at(&self, t: f64) -> Vec<(f64, f64, f64)> {
        let (t0, d) = self.pb.window;
        let s = (t - t0) / d;
        (0..self.spec.basis)
            .map(|b| {
                let (f, f1, f2) = bump(b, s);
                (f, f1 / d, f2 / (d * d))
            })
            .collect()
    }
}

/// The subproblems keep the end-effector deviation this fraction inside its bound, so that the
/// linearization's second-order overshoot along an active deviation lands inside the true
/// bound instead of in the merit's penalty.
const EE_MARGIN: f64 = 2e-2;

/// Which constraint a row or cone is, so that a later subproblem can recognize it: (kind,
/// sample — the time's bits or the check node —, joint or axis and side).
type Key = (u8, u64, usize);

/// A linear row `a·x ≤ b` over x = [δc; t; σ].
type Lin = (Vec<f64>, f64);

/// A second-order cone of dimension 4: rows (coefficients, rhs) in the order [s0; s1..3],
/// `s = b − A x`, `‖s1..3‖ ≤ s0`.
type Soc = [(Vec<f64>, f64); 4];

/// The constraint rows of a subproblem: the active ones handed to the solver and the pool of
/// those that can come near their bound within the trust region, checked at every solution.
struct Rows {
    /// Nonnegative-cone rows.
    lin: Vec<(Lin, Key)>,
    /// Second-order cones.
    soc: Vec<(Soc, Key)>,
    /// Linear rows not yet handed to the solver.
    lin_pool: Vec<(Lin, Key)>,
    /// Cones likewise.
    soc_pool: Vec<(Soc, Key)>,
    /// The keys that were binding at the previous subproblem's solution: active from the start.
    memory: std::collections::BTreeSet<Key>,
}

fn dot(a: &[f64], x: &[f64]) -> f64 {
    a.iter().zip(x).map(|(u, v)| u * v).sum()
}

/// How far `x` is beyond the row's bound (relative units; negative inside).
fn lin_excess(r: &Lin, x: &[f64]) -> f64 {
    dot(&r.0, x) - r.1
}

/// How far `x` is outside the cone (relative units; negative inside).
fn soc_excess(c: &Soc, x: &[f64]) -> f64 {
    let sv: [f64; 4] = std::array::from_fn(|i| c[i].1 - dot(&c[i].0, x));
    (sv[1] * sv[1] + sv[2] * sv[2] + sv[3] * sv[3]).sqrt() - sv[0]
}

impl Rows {
    /// No rows yet; `memory`: the keys active from the start.
    fn new(memory: std::collections::BTreeSet<Key>) -> Self {
        Self {
            lin: Vec::new(),
            soc: Vec::new(),
            lin_pool: Vec::new(),
            soc_pool: Vec::new(),
            memory,
        }
    }
    fn add_lin(&mut self, r: Lin, key: Key, active: bool) {
        if active || self.memory.contains(&key) {
            self.lin.push((r, key));
        } else {
            self.lin_pool.push((r, key));
        }
    }
    fn add_soc(&mut self, c: Soc, key: Key, active: bool) {
        if active || self.memory.contains(&key) {
            self.soc.push((c, key));
        } else {
            self.soc_pool.push((c, key));
        }
    }
    /// Moves the pool's rows and cones that `x` violates into the active ones; true if any.
    fn generate(&mut self, x: &[f64]) -> bool {
        let before = (self.lin.len(), self.soc.len());
        let (add, keep): (Vec<_>, Vec<_>) = std::mem::take(&mut self.lin_pool)
            .into_iter()
            .partition(|(r, _)| lin_excess(r, x) > GEN_TOL);
        self.lin.extend(add);
        self.lin_pool = keep;
        let (add, keep): (Vec<_>, Vec<_>) = std::mem::take(&mut self.soc_pool)
            .into_iter()
            .partition(|(c, _)| soc_excess(c, x) > GEN_TOL);
        self.soc.extend(add);
        self.soc_pool = keep;
        (self.lin.len(), self.soc.len()) != before
    }
    /// The keys of the active rows and cones binding (within [`NEAR_BINDING`]) at `x`.
    fn binding(&self, x: &[f64]) -> std::collections::BTreeSet<Key> {
        let lin = self
            .lin
            .iter()
            .filter(|(r, _)| lin_excess(r, x) >= -NEAR_BINDING)
            .map(|(_, k)| *k);
        let soc = self
            .soc
            .iter()
            .filter(|(c, _)| soc_excess(c, x) >= -NEAR_BINDING)
            .map(|(_, k)| *k);
        lin.chain(soc).collect()
    }
}

/// A row or cone within this (relative) distance of its bound at a subproblem's solution is
/// active from the start in the next subproblem.
const NEAR_BINDING: f64 = 1e-2;

/// A pooled row or cone is violated at a subproblem's solution when it exceeds its (relative)
/// bound by more than this.
const GEN_TOL: f64 = 1e-6;

/// Clarabel's gap and feasibility tolerances (its default 1e-8): the pool is checked to
/// [`GEN_TOL`], and on the paper case 1e-6 gave the same plan to every printed digit with
/// fewer interior-point iterations.
const SOLVER_TOL: f64 = 1e-6;

/// A torque row at a sample within this fraction of the current peak is active from the start.
const PEAK_ACTIVE: f64 = 0.97;

/// A cone at a local maximum in time of the deviation above this fraction of the (enforced)
/// tolerance is active from the start.
const CONE_ACTIVE: f64 = 0.85;

/// Triplets of dense rows into Clarabel's compressed-column form.
fn csc_from_rows(rows: &[&(Vec<f64>, f64)], ncols: usize) -> CscMatrix<f64> {
    let mut cols: Vec<Vec<(usize, f64)>> = vec![Vec::new(); ncols];
    for (r, (a, _)) in rows.iter().enumerate() {
        for (c, v) in a.iter().enumerate() {
            if *v != 0.0 {
                cols[c].push((r, *v));
            }
        }
    }
    let mut colptr = Vec::with_capacity(ncols + 1);
    let (mut rowval, mut nzval) = (Vec::new(), Vec::new());
    colptr.push(0);
    for col in &cols {
        for (r, v) in col {
            rowval.push(*r);
            nzval.push(*v);
        }
        colptr.push(rowval.len());
    }
    CscMatrix::new(rows.len(), ncols, colptr, rowval, nzval)
}

/// Upper triangle of a dense symmetric matrix in compressed-column form.
fn csc_upper(p: &DMatrix<f64>) -> CscMatrix<f64> {
    let n = p.ncols();
    let mut colptr = vec![0];
    let (mut rowval, mut nzval) = (Vec::new(), Vec::new());
    for c in 0..n {
        for r in 0..=c {
            let v = p[(r, c)];
            if v != 0.0 {
                rowval.push(r);
                nzval.push(v);
            }
        }
        colptr.push(rowval.len());
    }
    CscMatrix::new(n, n, colptr, rowval, nzval)
}

/// Optimizes the correction of `pb.base` by sequential convex programming (module
/// documentation) from the coefficients `start` (rad, joint-major, `n·spec.basis`; `None`: the
/// original path) and returns the corrected trajectory and what it reaches on the grid `dt`.
/// Every accepted step lowers the merit (objective + μ·violation on the check grid), which is the
/// objective at a feasible start: a start from a tighter tolerance's plan only improves while
/// the iterations run.
/// Errors: invalid settings or start, the dynamics' errors, a subproblem the solver cannot solve
/// ([`PlannerError::InvalidArgument`] naming the status), non-finite evaluations.
pub fn scp_replan<T: JointTrajectory + Clone>(
    pb: &ReplanProblem<'_, T>,
    spec: &ScpSpec,
    limits: &Limits,
    dt: f64,
    start: Option<&[f64]>,
    progress: &mut dyn FnMut(&ScpProgress),
) -> Result<(CorrectedTrajectory<T>, ScpSummary), PlannerError> {
    spec.validate()?;
    let clock = std::time::Instant::now();
    if !(pb.window.1 > 0.0 && pb.window.1.is_finite()) {
        return Err(PlannerError::InvalidArgument {
            name: "replan window",
            reason: format!("duration must be > 0, got {}", pb.window.1),
        });
    }
    let n = pb.model.nq();
    let m = n * spec.basis;
    let reference_check = pb.original(spec.dt_check)?;
    let kf = reference_check.k_final;
    let peak_ref = crate::metrics::peak_abs(&reference_check.tau[..=kf])
        .0
        .max(1e-300);
    let energy_ref = energy_index(
        &reference_check.qd,
        &reference_check.tau,
        reference_check.dt,
        kf,
    )
    .max(1e-300);
    let mut ctx = Ctx {
        pb,
        spec,
        limits,
        n,
        m,
        reference_lin: pb.original(spec.dt_linearize)?,
        reference_check,
        peak_ref,
        energy_ref,
        fraction: spec.tolerance_fraction * (1.0 - EE_MARGIN),
        merit_fraction: spec.tolerance_fraction,
        penalty: spec.penalty,
        limit_scale: 1.0,
        budget: spec.max_iterations,
        extra_times: Vec::new(),
    };
    // one workspace per half of a subproblem built side by side
    let (mut data, mut data2) = (Data::new(pb.model), Data::new(pb.model));
    let steps = ctx.reference_check.k_final;
    let mut path = PathSensitivity::new(pb.model, steps);
    let mut c = match start {
        None => vec![0.0; m],
        Some(s) if s.len() == m && s.iter().all(|v| v.is_finite()) => s.to_vec(),
        Some(s) => {
            return Err(PlannerError::InvalidArgument {
                name: "start",
                reason: format!("expected {m} finite coefficients, got {} ({s:?})", s.len()),
            });
        }
    };
    let cur0 = ctx.evaluate(&c, spec.dt_check, &ctx.reference_check)?;
    let obj_start = ctx.objective(cur0.peak, cur0.energy);
    let (mut iterations, mut accepted) = (0, 0);
    let mut a;
    // Iterate; when the caller's grid finds the end-effector deviation above the fraction
    // between check samples, tighten the enforced fraction by the overshoot and go on from
    // the iterate (at most three times).
    // the original path on the caller's grid, for every round's judgement
    let caller_ref = pb.original(dt)?;
    let mut rounds = 0;
    // the trust region carries over from round to round
    let mut radius = spec.trust_radius;
    loop {
        let cur = ctx.evaluate(&c, spec.dt_check, &ctx.reference_check)?;
        iterate(
            &ctx,
            &mut data,
            &mut data2,
            &mut path,
            &mut c,
            cur,
            &mut iterations,
            &mut accepted,
            &mut radius,
            progress,
        )?;
        let (assessed, near) = assess_motion(&ctx, &c, &caller_ref)?;
        a = assessed;
        ctx.extra_times.extend(near);
        rounds += 1;
        let check = ctx.evaluate(&c, spec.dt_check, &ctx.reference_check)?;
        if a.feasible || rounds > 3 {
            break;
        }
        ctx.budget = iterations + (spec.max_iterations / 4).max(5);
        // a round starts from a radius large enough to move onto the tightened constraints
        radius = radius.max(0.05 * spec.trust_radius);
        if check.violation > 0.0 {
            // the penalty was not exact: the iterations stopped at a violating point
            ctx.penalty *= 10.0;
            continue;
        }
        // feasible on the check grid, not on the caller's: tighten what the subproblems
        // enforce by the overshoot between check samples
        let over = (a.max_ee_deviation.0 / (spec.tolerance_fraction * pb.tolerances.0))
            .max(a.max_ee_deviation.1 / (spec.tolerance_fraction * pb.tolerances.1));
        if over > 1.0 {
            ctx.fraction /= over * (1.0 + 1e-3);
            ctx.merit_fraction /= over * (1.0 + 1e-3);
        } else {
            ctx.limit_scale /= (1.0 + a.max_violation) * (1.0 + 1e-3);
        }
        // and the elastic slack must not buy the overshoot back
        ctx.penalty *= 10.0;
    }
    let cur = ctx.evaluate(&c, spec.dt_check, &ctx.reference_check)?;
    let obj_end = ctx.objective(cur.peak, cur.energy);
    let traj = ctx.trajectory(&c);
    let (mut q0, mut q1, mut scratch) = (vec![0.0; n], vec![0.0; n], (vec![0.0; n], vec![0.0; n]));
    let mut max_dq = 0.0f64;
    for &t in &caller_ref.t[..=caller_ref.k_final] {
        pb.base.sample(t, &mut q0, &mut scratch.0, &mut scratch.1);
        traj.sample(t, &mut q1, &mut scratch.0, &mut scratch.1);
        max_dq = q0
            .iter()
            .zip(&q1)
            .fold(max_dq, |m, (a, b)| m.max((a - b).abs()));
    }
    let summary = ScpSummary {
        iterations,
        accepted,
        objective: (obj_start, obj_end),
        result: a,
        coeffs: c,
        max_correction_deg: max_dq.to_degrees(),
        wall_time_s: clock.elapsed().as_secs_f64(),
    };
    Ok((traj, summary))
}

/// The trust-region iterations from `c` (module documentation), counting into `iterations`
/// and `accepted` up to the spec's limit.
#[allow(clippy::too_many_arguments)]
fn iterate<T: JointTrajectory + Clone>(
    ctx: &Ctx<'_, T>,
    data: &mut Data,
    data2: &mut Data,
    path: &mut PathSensitivity,
    c: &mut Vec<f64>,
    mut cur: Eval,
    iterations: &mut usize,
    accepted: &mut usize,
    radius_io: &mut f64,
    progress: &mut dyn FnMut(&ScpProgress),
) -> Result<(), PlannerError> {
    let spec = ctx.spec;
    let mut radius = *radius_io;
    // The linearization at `c`, kept while `c` stays (after a rejected step or a failed solve
    // the radius shrinks: rows screened for the larger radius are a superset of those the
    // smaller one needs, and only the trust region is rebuilt).
    let mut model: Option<(Rows, DMatrix<f64>, DVector<f64>)> = None;
    // the rows binding at the last solution, active from the start in the next subproblem
    let mut memory = std::collections::BTreeSet::new();
    while *iterations < ctx.budget && radius >= spec.min_trust_radius {
        *iterations += 1;
        let iterations = *iterations;
        let (rows, pmat, qvec) = match &mut model {
            Some(m) => m,
            None => model.insert(subproblem(
                ctx,
                data,
                data2,
                path,
                c,
                &cur,
                radius,
                std::mem::take(&mut memory),
            )?),
        };
        let Some(step) = solve(ctx, rows, pmat, qvec, radius)? else {
            radius *= 0.5;
            continue;
        };
        memory = rows.binding(&step.x);
        let merit0 = ctx.merit(&cur);
        // the model's decrease: peak ratio, energy ratio and μ·violation, from δc = 0 to δc
        let peak0 = if matches!(spec.objective, ReplanObjective::Energy) {
            0.0
        } else {
            cur.peak / ctx.peak_ref
        };
        let predicted =
            (peak0 - step.peak) - step.energy_change + ctx.penalty * (cur.violation - step.slack);
        // (a NaN prediction stops as well)
        if predicted.is_nan() || predicted <= spec.tol * merit0.abs().max(1.0) {
            break;
        }
        let dc = step.dc;
        let trial: Vec<f64> = c.iter().zip(&dc).map(|(a, b)| a + b).collect();
        let next = ctx.evaluate(&trial, spec.dt_check, &ctx.reference_check)?;
        let rho = (merit0 - ctx.merit(&next)) / predicted;
        progress(&ScpProgress {
            iteration: iterations,
            radius,
            merit: merit0,
            predicted,
            actual: merit0 - ctx.merit(&next),
            accepted: rho >= 0.1,
        });
        if rho >= 0.1 {
            *c = trial;
            cur = next;
            model = None;
            *accepted += 1;
            let at_boundary = dc.iter().fold(0.0f64, |a, v| a.max(v.abs())) >= 0.99 * radius;
            if rho > 0.75 && at_boundary {
                radius *= 1.5;
            }
        } else {
            radius *= 0.5;
        }
    }
    *radius_io = radius;
    Ok(())
}

/// One SCP iteration as reported to the progress callback of [`scp_replan`].
#[derive(Debug, Clone, PartialEq)]
pub struct ScpProgress {
    /// Subproblem number (from 1).
    pub iteration: usize,
    /// Trust-region radius of the subproblem (rad).
    pub radius: f64,
    /// True merit at the iterate (objective + μ·violation).
    pub merit: f64,
    /// The decrease the convex model predicted.
    pub predicted: f64,
    /// The decrease the step achieved.
    pub actual: f64,
    /// Whether the step was taken.
    pub accepted: bool,
}

/// A correction judged on a grid: the ratios against the original path, the deviation, the
/// largest relative violation and feasibility, as [`scp_replan`] reports them.
#[derive(Debug, Clone, PartialEq)]
pub struct Assessment {
    /// Peak |τ| / the original path's.
    pub torque_ratio: f64,
    /// E (eq. 31) / the original path's.
    pub energy_ratio: f64,
    /// The objective of the spec (ratios).
    pub objective: f64,
    /// Largest end-effector deviation from the original path (m, rad).
    pub max_ee_deviation: (f64, f64),
    /// Largest relative violation (0 when every constraint holds).
    pub max_violation: f64,
    /// The constraint of that violation ("none" when every one holds).
    pub worst_constraint: &'static str,
    /// Every constraint holds.
    pub feasible: bool,
}

/// Judges the coefficients `coeffs` (rad, joint-major, `n·spec.basis`) on the grid `dt`: what
/// [`scp_replan`] reports for its result, for any correction (a reference for tests and
/// studies).
pub fn assess<T: JointTrajectory + Clone>(
    pb: &ReplanProblem<'_, T>,
    spec: &ScpSpec,
    limits: &Limits,
    coeffs: &[f64],
    dt: f64,
) -> Result<Assessment, PlannerError> {
    spec.validate()?;
    let n = pb.model.nq();
    if coeffs.len() != n * spec.basis {
        return Err(PlannerError::InvalidArgument {
            name: "coeffs",
            reason: format!(
                "expected {} coefficients, got {}",
                n * spec.basis,
                coeffs.len()
            ),
        });
    }
    let reference = pb.original(dt)?;
    let kf = reference.k_final;
    let ctx = Ctx {
        pb,
        spec,
        limits,
        n,
        m: n * spec.basis,
        peak_ref: crate::metrics::peak_abs(&reference.tau[..=kf])
            .0
            .max(1e-300),
        energy_ref: energy_index(&reference.qd, &reference.tau, reference.dt, kf).max(1e-300),
        reference_lin: reference.clone(),
        reference_check: reference,
        fraction: spec.tolerance_fraction,
        merit_fraction: spec.tolerance_fraction,
        penalty: spec.penalty,
        limit_scale: 1.0,
        budget: spec.max_iterations,
        extra_times: Vec::new(),
    };
    Ok(assess_motion(&ctx, coeffs, &ctx.reference_check)?.0)
}

/// The assessment of `c` on the grid of `fine_ref` (the original path on it), and the times on
/// that grid where a joint torque or rate peaks within 0.5 % of its limit or above (the samples
/// a tightening round adds to the subproblems).
fn assess_motion<T: JointTrajectory + Clone>(
    ctx: &Ctx<'_, T>,
    c: &[f64],
    fine_ref: &DesiredMotion,
) -> Result<(Assessment, Vec<f64>), PlannerError> {
    let dt = fine_ref.dt;
    // judged against the spec's fraction, whatever the iterations enforced
    let fine = ctx.evaluate_at(c, dt, fine_ref, ctx.spec.tolerance_fraction, 1.0)?;
    let kf = fine.motion.k_final;
    let peak_ref = crate::metrics::peak_abs(&fine_ref.tau[..=kf]).0.max(1e-300);
    let energy_ref = energy_index(&fine_ref.qd, &fine_ref.tau, fine_ref.dt, kf).max(1e-300);
    let (tr, er) = (fine.peak / peak_ref, fine.energy / energy_ref);
    let lim = ctx.limits;
    // per joint, the local maxima in time of its torque's and rate's use of their limits (the
    // signals are smooth: a long stretch at or over a limit gives one time, not every sample)
    let mut near = Vec::new();
    let m = &fine.motion;
    for j in 0..ctx.n {
        let use_tau = |k: usize| (m.tau[k][j] / lim.u_max[j]).max(m.tau[k][j] / lim.u_min[j]);
        let use_rate = |k: usize| m.qd[k][j].abs() / lim.joint_rate_max[j];
        for f in [&use_tau as &dyn Fn(usize) -> f64, &use_rate] {
            for k in 0..=kf {
                let v = f(k);
                let left = k == 0 || v >= f(k - 1);
                let right = k == kf || v > f(k + 1);
                if v >= 0.995 && left && right {
                    near.push(m.t[k]);
                }
            }
        }
    }
    near.sort_by(f64::total_cmp);
    near.dedup();
    let objective = match ctx.spec.objective {
        ReplanObjective::Peak => tr,
        ReplanObjective::Energy => er,
        ReplanObjective::Mix { energy_weight } => tr + energy_weight * er,
    };
    Ok((
        Assessment {
            torque_ratio: tr,
            energy_ratio: er,
            objective,
            max_ee_deviation: fine.max_dev,
            max_violation: fine.violation,
            worst_constraint: fine.worst,
            feasible: fine.violation <= 0.0,
        },
        near,
    ))
}

/// The convex subproblem at `c` (module documentation): constraint rows over
/// `x = [δc (m); t; σ]`, the quadratic objective's `P` (upper triangle used) and linear part.
/// The torque rows and the energy model (on `data`) and the end-effector cones and base-rate
/// rows (on `data2`, `path`) are built side by side (`rayon::join`); the rows are then joined in
/// the one order a sequential build gives (torque, then base rate), so the subproblem is the
/// same to the bit whichever runs first, and so is the error when both parts fail (the torque
/// rows'). The energy model reuses the torque rows' linearization at the linearization grid's
/// nodes.
#[allow(clippy::too_many_arguments)]
fn subproblem<T: JointTrajectory + Clone>(
    ctx: &Ctx<'_, T>,
    data: &mut Data,
    data2: &mut Data,
    path: &mut PathSensitivity,
    c: &[f64],
    cur: &Eval,
    radius: f64,
    memory: std::collections::BTreeSet<Key>,
) -> Result<(Rows, DMatrix<f64>, DVector<f64>), PlannerError> {
    let traj = ctx.trajectory(c);
    let mut rows = Rows::new(memory.clone());
    let mut path_rows = Rows::new(memory);
    let (first, second) = rayon::join(
        || -> Result<_, PlannerError> {
            let lin_grid = torque_rows(ctx, data, &traj, cur, radius, &mut rows)?;
            Ok(energy_model(ctx, &lin_grid))
        },
        || end_effector_rows(ctx, data2, path, &traj, radius, &mut path_rows),
    );
    let (pmat, qvec) = first?;
    second?;
    rows.lin.extend(path_rows.lin);
    rows.lin_pool.extend(path_rows.lin_pool);
    rows.soc = path_rows.soc;
    rows.soc_pool = path_rows.soc_pool;
    Ok((rows, pmat, qvec))
}

/// The reduced inverse dynamics and its derivatives at one sample: `τ*`, `∂τ*/∂q`, `∂τ*/∂q̇`,
/// `H*` and the joint rates `q̇` there.
struct Linearized {
    tau: Vec<f64>,
    dq: DMatrix<f64>,
    dqd: DMatrix<f64>,
    h_star: DMatrix<f64>,
    qd: Vec<f64>,
}

/// A row `Σ coef·x ≤ rhs` over `x` of `nx` entries from its nonzero coefficients.
fn dense_row(nx: usize, coef: &[(usize, f64)], rhs: f64) -> Lin {
    let mut a = vec![0.0; nx];
    for (i, v) in coef {
        a[*i] += v;
    }
    (a, rhs)
}

/// The torque (peak epigraph and limits), joint-rate and joint-position rows of the subproblem
/// into `rows`; returns the linearization at every node of the linearization grid (for the
/// energy model).
fn torque_rows<T: JointTrajectory + Clone>(
    ctx: &Ctx<'_, T>,
    data: &mut Data,
    traj: &CorrectedTrajectory<T>,
    cur: &Eval,
    radius: f64,
    rows: &mut Rows,
) -> Result<Vec<Linearized>, PlannerError> {
    let (n, m) = (ctx.n, ctx.m);
    let nx = m + 2;
    let (it, is) = (m, m + 1);
    let spec = ctx.spec;
    let lim = ctx.limits;
    let row = |coef: &[(usize, f64)], rhs: f64| dense_row(nx, coef, rhs);
    let dyn_err = |what| PlannerError::dynamics(what, None);
    let (mut q, mut qd, mut qdd) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
    let want_peak = !matches!(spec.objective, ReplanObjective::Energy);
    // Torque and joint-rate samples: the linearization grid and the check grid's local maxima
    // of |τ_j| and |q̇_j| near activity.
    let mut times: Vec<f64> = ctx.reference_lin.t[..=ctx.reference_lin.k_final].to_vec();
    let cm = &cur.motion;
    let kc = cm.k_final;
    for j in 0..n {
        for k in 1..kc {
            let (a, b, d) = (
                cm.tau[k - 1][j].abs(),
                cm.tau[k][j].abs(),
                cm.tau[k + 1][j].abs(),
            );
            let near_peak = want_peak && b >= 0.6 * cur.peak;
            let near_limit = b >= 0.8 * lim.u_max[j].abs().min(lim.u_min[j].abs());
            if b >= a && b >= d && (near_peak || near_limit) {
                times.push(cm.t[k]);
            }
            let (a, b, d) = (
                cm.qd[k - 1][j].abs(),
                cm.qd[k][j].abs(),
                cm.qd[k + 1][j].abs(),
            );
            if b >= a && b >= d && b >= 0.8 * lim.joint_rate_max[j] {
                times.push(cm.t[k]);
            }
        }
    }
    times.extend_from_slice(&ctx.extra_times);
    times.sort_by(f64::total_cmp);
    times.dedup();
    let tau_scale = ctx.peak_ref;
    let kl = ctx.reference_lin.k_final;
    let mut lin_grid = Vec::with_capacity(kl + 1);
    for &t in &times {
        traj.sample(t, &mut q, &mut qd, &mut qdd);
        reduced_inverse_derivatives(ctx.pb.model, data, &Transform::identity(), &q, &qd, &qdd)
            .map_err(dyn_err("linearizing the reduced inverse dynamics"))?;
        let phi = ctx.basis_at(t);
        let d = &data.deriv;
        let hs = &data.ff.h_star;
        // the linearization grid's nodes (k·dt, the energy model's samples) are kept
        if lin_grid.len() <= kl
            && t.to_bits() == (lin_grid.len() as f64 * spec.dt_linearize).to_bits()
        {
            lin_grid.push(Linearized {
                tau: data.tau.as_slice().to_vec(),
                dq: d.dtau_star_dq.clone(),
                dqd: d.dtau_star_dqd.clone(),
                h_star: hs.clone(),
                qd: qd.clone(),
            });
        }
        for r in 0..n {
            let tau = data.tau[r];
            // g = ∂τ_r/∂c
            let mut g = Vec::with_capacity(m);
            for i in 0..n {
                for (f, f1, f2) in &phi {
                    g.push(
                        d.dtau_star_dq[(r, i)] * f + d.dtau_star_dqd[(r, i)] * f1 + hs[(r, i)] * f2,
                    );
                }
            }
            let coef = |sign: f64, extra: &[(usize, f64)]| -> Vec<(usize, f64)> {
                let mut v: Vec<(usize, f64)> =
                    g.iter().enumerate().map(|(i, x)| (i, sign * x)).collect();
                v.extend_from_slice(extra);
                v
            };
            // within the trust region |δc| ≤ Δ the row moves by at most Δ‖g‖₁: screen out the
            // samples that cannot come near the peak (2Δ‖g‖₁ before kept a third more rows on
            // the paper case for the same plan)
            let reach = radius * g.iter().map(|v| v.abs()).sum::<f64>();
            // ±(τ + gδc) ≤ t  (scaled by the reference peak), each sign where it can come near
            for sign in [1.0, -1.0] {
                let v = sign * tau;
                if want_peak && v + reach >= 0.9 * cur.peak {
                    rows.add_lin(
                        row(&coef(sign / tau_scale, &[(it, -1.0)]), -v / tau_scale),
                        (0, t.to_bits(), 2 * r + usize::from(sign < 0.0)),
                        v >= PEAK_ACTIVE * cur.peak,
                    );
                }
            }
            let (hi, lo) = (
                lim.u_max[r] * ctx.limit_scale,
                lim.u_min[r] * ctx.limit_scale,
            );
            // τ + gδc ≤ u_max (1 + σ), −(τ + gδc) ≤ −u_min (1 + σ), each near its limit
            if tau + reach >= 0.9 * hi {
                rows.add_lin(
                    row(&coef(1.0 / hi.abs(), &[(is, -1.0)]), (hi - tau) / hi.abs()),
                    (1, t.to_bits(), 2 * r),
                    tau >= 0.9 * hi,
                );
            }
            if tau - reach <= 0.9 * lo {
                rows.add_lin(
                    row(&coef(-1.0 / lo.abs(), &[(is, -1.0)]), (tau - lo) / lo.abs()),
                    (1, t.to_bits(), 2 * r + 1),
                    tau <= 0.9 * lo,
                );
            }
            // joint rates: exact in c
            let rmax = lim.joint_rate_max[r] * ctx.limit_scale;
            let gv: Vec<(usize, f64)> = phi
                .iter()
                .enumerate()
                .map(|(b, (_, f1, _))| (r * spec.basis + b, *f1 / rmax))
                .collect();
            let reach_v = radius * gv.iter().map(|(_, v)| v.abs()).sum::<f64>();
            if qd[r] / rmax + reach_v >= 0.9 {
                let mut a = gv.clone();
                a.push((is, -1.0));
                rows.add_lin(
                    row(&a, 1.0 - qd[r] / rmax),
                    (2, t.to_bits(), 2 * r),
                    qd[r] >= 0.9 * rmax,
                );
            }
            if -qd[r] / rmax + reach_v >= 0.9 {
                let mut a: Vec<(usize, f64)> = gv.iter().map(|(i, v)| (*i, -v)).collect();
                a.push((is, -1.0));
                rows.add_lin(
                    row(&a, 1.0 + qd[r] / rmax),
                    (2, t.to_bits(), 2 * r + 1),
                    qd[r] <= -0.9 * rmax,
                );
            }
            if let Some((lo, hi)) = lim.joint_position[r] {
                let span = (hi - lo).abs().max(1e-12);
                let shrink = 0.5 * span * (1.0 - ctx.limit_scale);
                let (lo, hi) = (lo + shrink, hi - shrink);
                let gv: Vec<(usize, f64)> = phi
                    .iter()
                    .enumerate()
                    .map(|(b, (f, _, _))| (r * spec.basis + b, *f / span))
                    .collect();
                if q[r] >= hi - 0.2 * span {
                    let mut a = gv.clone();
                    a.push((is, -1.0));
                    rows.add_lin(row(&a, (hi - q[r]) / span), (3, t.to_bits(), 2 * r), true);
                }
                if q[r] <= lo + 0.2 * span {
                    let mut a: Vec<(usize, f64)> = gv.iter().map(|(i, v)| (*i, -v)).collect();
                    a.push((is, -1.0));
                    rows.add_lin(
                        row(&a, (q[r] - lo) / span),
                        (3, t.to_bits(), 2 * r + 1),
                        true,
                    );
                }
            }
        }
    }
    // every node of the linearization grid is among the sorted times
    if lin_grid.len() != kl + 1 {
        return Err(PlannerError::InvalidArgument {
            name: "linearization grid",
            reason: format!(
                "{} of its {} nodes found among the torque samples",
                lin_grid.len(),
                kl + 1
            ),
        });
    }
    Ok(lin_grid)
}

/// The end-effector position and orientation cones and the base angular-rate rows of the
/// subproblem into `rows` (the path's sensitivities on the check grid, on `data` and `path`).
fn end_effector_rows<T: JointTrajectory + Clone>(
    ctx: &Ctx<'_, T>,
    data: &mut Data,
    path: &mut PathSensitivity,
    traj: &CorrectedTrajectory<T>,
    radius: f64,
    rows: &mut Rows,
) -> Result<(), PlannerError> {
    let (n, m) = (ctx.n, ctx.m);
    let nx = m + 2;
    let is = m + 1;
    let spec = ctx.spec;
    let lim = ctx.limits;
    let row = |coef: &[(usize, f64)], rhs: f64| dense_row(nx, coef, rhs);
    let dyn_err = |what| PlannerError::dynamics(what, None);
    let (mut q, mut qd, mut qdd) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
    // The end-effector path and the base rate on the check grid (the deviation between coarser
    // samples would escape), the cones screened to the nodes near the tolerance.
    let h = spec.dt_check;
    let k_steps = path.steps();
    let nodes = 2 * k_steps + 1;
    let (mut qn, mut qdn) = (DMatrix::zeros(n, nodes), DMatrix::zeros(n, nodes));
    // per node, (φ_b, φ_b') of every basis function: the directions δc_jb move joint j alone
    let mut phi_nodes = Vec::with_capacity(2 * spec.basis * nodes);
    for i in 0..nodes {
        let t = i as f64 * 0.5 * h;
        traj.sample(t, &mut q, &mut qd, &mut qdd);
        qn.column_mut(i).copy_from_slice(&q);
        qdn.column_mut(i).copy_from_slice(&qd);
        for (f, f1, _) in ctx.basis_at(t) {
            phi_nodes.push(f);
            phi_nodes.push(f1);
        }
    }
    path.compute(
        ctx.pb.model,
        data,
        &ctx.pb.base_pose0,
        h,
        &qn,
        &qdn,
        ctx.pb.ee_frame,
    )
    .map_err(dyn_err("linearizing the end-effector path"))?;
    let mut dx = vec![DMatrix::zeros(6, m); k_steps + 1];
    path.propagate_joint_basis(&phi_nodes, spec.basis, &mut dx)
        .map_err(dyn_err("propagating the end-effector sensitivities"))?;
    let f = ctx.fraction;
    let (tp, to) = (f * ctx.pb.tolerances.0, f * ctx.pb.tolerances.1);
    // Per check node: the position and orientation cones (the deviations and their
    // sensitivities through the orientation's tangent map), the deviation relative to the
    // tolerance and the most each can reach within the trust region (per component
    // |e_a| + Δ‖J_a‖₁, relative to the tolerance); which of them enter is decided below.
    let kn = k_steps.min(ctx.reference_check.k_final) + 1;
    let mut cones = Vec::with_capacity(kn);
    for (k, dxk) in dx.iter().enumerate().take(kn) {
        let actual = &path.ee_poses[k];
        let (ep, eo) = ee_error(&ctx.reference_check.ee_pose[k], actual);
        // δe_p = −δp_e, δe_o = J_r⁻¹(e_o) Rᵀ δθ_e
        let jr = so3::right_jacobian_inv(&eo) * actual.rot.transpose();
        let mut cone_p: [(Vec<f64>, f64); 4] = std::array::from_fn(|_| (vec![0.0; nx], 0.0));
        let mut cone_o: [(Vec<f64>, f64); 4] = std::array::from_fn(|_| (vec![0.0; nx], 0.0));
        // s0 = 1 + σ = b0 − A0 x with A0 = −e_σ (the cone is scaled by the tolerance)
        cone_p[0].0[is] = -1.0;
        cone_p[0].1 = 1.0;
        cone_o[0].0[is] = -1.0;
        cone_o[0].1 = 1.0;
        // per component, the most it can reach within the trust region: |e_a| + Δ‖J_a‖₁
        let (mut reach_p, mut reach_o) = ([0.0f64; 3], [0.0f64; 3]);
        for a in 0..3 {
            // s_a = (e + J δc)/tol = b − A x with A = −J/tol, b = e/tol
            for col in 0..m {
                cone_p[1 + a].0[col] = dxk[(a, col)] / tp;
                let mut v = 0.0;
                for bb in 0..3 {
                    v += jr[(a, bb)] * dxk[(3 + bb, col)];
                }
                cone_o[1 + a].0[col] = -v / to;
                reach_p[a] += cone_p[1 + a].0[col].abs();
                reach_o[a] += cone_o[1 + a].0[col].abs();
            }
            cone_p[1 + a].1 = ep[a] / tp;
            cone_o[1 + a].1 = eo[a] / to;
            reach_p[a] = cone_p[1 + a].1.abs() + radius * reach_p[a];
            reach_o[a] = cone_o[1 + a].1.abs() + radius * reach_o[a];
        }
        let norm = |v: [f64; 3]| (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
        cones.push((
            (cone_p, ep.norm() / tp, norm(reach_p)),
            (cone_o, eo.norm() / to, norm(reach_o)),
        ));
    }
    // A cone enters the pool where the deviation can reach the tolerance within the trust
    // region (‖(|e_a| + Δ‖J_a‖₁)_a‖ ≥ tol, exact); it is active from the start at the local
    // maxima in time of the deviation above CONE_ACTIVE of the tolerance.
    let dev = |k: usize, which: usize| {
        if which == 0 {
            cones[k].0.1
        } else {
            cones[k].1.1
        }
    };
    for which in 0..2 {
        for (k, pair) in cones.iter().enumerate() {
            let d = dev(k, which);
            let left = k == 0 || d >= dev(k - 1, which);
            let right = k + 1 == kn || d >= dev(k + 1, which);
            let active = left && right && d >= CONE_ACTIVE;
            let (cone, _, bound) = if which == 0 { &pair.0 } else { &pair.1 };
            if *bound >= 1.0 {
                rows.add_soc(cone.clone(), (4, k as u64, which), active);
            }
        }
    }
    for k in 0..=k_steps {
        let t = k as f64 * h;
        let i = 2 * k;
        let (qk, qdk) = (qn.column(i), qdn.column(i));
        let pose = path.base_poses[k];
        zero_momentum_twist_derivatives(ctx.pb.model, data, &pose, qk.as_slice(), qdk.as_slice())
            .map_err(dyn_err("linearizing the base rate"))?;
        let rt = pose.rot.transpose();
        let wb = rt * data.ff.base_twist.ang;
        let phi = ctx.basis_at(t);
        for a in 0..3 {
            let wmax = lim.base_rate_max[a] * ctx.limit_scale;
            // ∂ω_b/∂c = Rᵀ (∂ω/∂q Φ + J_bm,ω Φ')
            let mut g = vec![0.0; m];
            for j in 0..n {
                let dwq = Vec3::new(
                    data.deriv.dbase_twist_dq[(3, j)],
                    data.deriv.dbase_twist_dq[(4, j)],
                    data.deriv.dbase_twist_dq[(5, j)],
                );
                let dwv = Vec3::new(
                    data.ff.j_bm[(3, j)],
                    data.ff.j_bm[(4, j)],
                    data.ff.j_bm[(5, j)],
                );
                let (bq, bv) = (rt * dwq, rt * dwv);
                for (b, (fv, f1, _)) in phi.iter().enumerate() {
                    g[j * spec.basis + b] = (bq[a] * fv + bv[a] * f1) / wmax;
                }
            }
            let reach = radius * g.iter().map(|v| v.abs()).sum::<f64>();
            let rel = wb[a] / wmax;
            if rel + reach >= 0.9 {
                let mut up: Vec<(usize, f64)> =
                    g.iter().enumerate().map(|(i, v)| (i, *v)).collect();
                up.push((is, -1.0));
                rows.add_lin(row(&up, 1.0 - rel), (5, k as u64, 2 * a), rel >= 0.8);
            }
            if -rel + reach >= 0.9 {
                let mut dn: Vec<(usize, f64)> =
                    g.iter().enumerate().map(|(i, v)| (i, -v)).collect();
                dn.push((is, -1.0));
                rows.add_lin(row(&dn, 1.0 + rel), (5, k as u64, 2 * a + 1), rel <= -0.8);
            }
        }
    }
    Ok(())
}

/// The energy model (module documentation) over `x = [δc; t; σ]` from the linearization at the
/// linearization grid's nodes: `P` and the linear part (zero for the peak objective).
fn energy_model<T: JointTrajectory + Clone>(
    ctx: &Ctx<'_, T>,
    lin_grid: &[Linearized],
) -> (DMatrix<f64>, DVector<f64>) {
    let (n, m) = (ctx.n, ctx.m);
    let nx = m + 2;
    let spec = ctx.spec;
    let want_energy = !matches!(spec.objective, ReplanObjective::Peak);
    // The energy model (Gauss–Newton on w = q̇ τ, trapezoid on the linearization grid, relative
    // to the reference energy), P and q over x.
    let mut pmat = DMatrix::zeros(nx, nx);
    let mut qvec = DVector::zeros(nx);
    if want_energy {
        let weight = match spec.objective {
            ReplanObjective::Mix { energy_weight } => energy_weight,
            _ => 1.0,
        };
        let kl = ctx.reference_lin.k_final;
        let h = spec.dt_linearize;
        for (k, l) in lin_grid.iter().enumerate().take(kl + 1) {
            let t = k as f64 * h;
            let qd = &l.qd;
            let phi = ctx.basis_at(t);
            let wtrap = if k == 0 || k == kl { 0.5 * h } else { h };
            let scale = weight * wtrap / ctx.energy_ref;
            for r in 0..n {
                let tau = l.tau[r];
                let w0 = qd[r] * tau;
                let mut g = vec![0.0; m];
                for i in 0..n {
                    for (b, (fv, f1, f2)) in phi.iter().enumerate() {
                        let dtau = l.dq[(r, i)] * fv + l.dqd[(r, i)] * f1 + l.h_star[(r, i)] * f2;
                        g[i * spec.basis + b] = qd[r] * dtau;
                    }
                }
                for (b, (_, f1, _)) in phi.iter().enumerate() {
                    g[r * spec.basis + b] += f1 * tau;
                }
                // (w0 + g δc)² → δcᵀ (2 g gᵀ) δc / 2 + 2 w0 g·δc
                for a in 0..m {
                    if g[a] == 0.0 {
                        continue;
                    }
                    qvec[a] += scale * 2.0 * w0 * g[a];
                    for b in 0..m {
                        pmat[(a, b)] += scale * 2.0 * g[a] * g[b];
                    }
                }
            }
        }
    }
    (pmat, qvec)
}

/// Solves the subproblem with the trust region `|δc| ≤ radius` added; `None` if the solver found
/// no solution.
fn solve<T: JointTrajectory + Clone>(
    ctx: &Ctx<'_, T>,
    rows: &mut Rows,
    pmat: &DMatrix<f64>,
    qvec: &DVector<f64>,
    radius: f64,
) -> Result<Option<Step>, PlannerError> {
    let mut solves = 0;
    loop {
        solves += 1;
        let Some(step) = solve_active(ctx, rows, pmat, qvec, radius)? else {
            return Ok(None);
        };
        if solves >= MAX_SOLVES || !rows.generate(&step.x) {
            return Ok(Some(step));
        }
    }
}

/// The most solves of one subproblem (each after moving the violated pool rows in).
const MAX_SOLVES: usize = 8;

/// [`solve`] with the active rows only.
fn solve_active<T: JointTrajectory + Clone>(
    ctx: &Ctx<'_, T>,
    rows: &Rows,
    pmat: &DMatrix<f64>,
    qvec: &DVector<f64>,
    radius: f64,
) -> Result<Option<Step>, PlannerError> {
    let m = ctx.m;
    let nx = m + 2;
    let (it, is) = (m, m + 1);
    let spec = ctx.spec;
    let mut lin: Vec<(Vec<f64>, f64)> = Vec::new();
    for i in 0..m {
        let mut a = vec![0.0; nx];
        a[i] = 1.0;
        lin.push((a.clone(), radius));
        a[i] = -1.0;
        lin.push((a, radius));
    }
    let mut a = vec![0.0; nx];
    a[is] = -1.0;
    lin.push((a, 0.0));
    let mut a = vec![0.0; nx];
    a[it] = -1.0;
    lin.push((a, 0.0));
    let mut all: Vec<&(Vec<f64>, f64)> =
        lin.iter().chain(rows.lin.iter().map(|(r, _)| r)).collect();
    let n_lin = all.len();
    for (cone, _) in &rows.soc {
        for r in cone {
            all.push(r);
        }
    }
    let amat = csc_from_rows(&all, nx);
    let b: Vec<f64> = all.iter().map(|(_, b)| *b).collect();
    let mut cones = vec![SupportedConeT::NonnegativeConeT(n_lin)];
    cones.extend(rows.soc.iter().map(|_| SupportedConeT::SecondOrderConeT(4)));
    let mut q = qvec.clone();
    if !matches!(spec.objective, ReplanObjective::Energy) {
        q[it] = 1.0;
    }
    q[is] = ctx.penalty;
    let p = csc_upper(pmat);
    // Without iterative refinement: the subproblem's KKT system has ~900 rows dense in the
    // coefficients, and refinement's extra solves and products with it took 40 % of Clarabel's
    // time on the paper case (62.7 against 29.2 ms per subproblem, the same plan to every printed
    // digit). A subproblem that fails to converge without it only shrinks the trust region.
    let settings = DefaultSettingsBuilder::default()
        .verbose(false)
        .max_iter(200)
        .iterative_refinement_enable(false)
        .tol_gap_abs(SOLVER_TOL)
        .tol_gap_rel(SOLVER_TOL)
        .tol_feas(SOLVER_TOL)
        .build()
        .map_err(|e| PlannerError::Solver {
            context: "the SCP solver settings",
            reason: e.to_string(),
        })?;
    let mut solver =
        DefaultSolver::new(&p, q.as_slice(), &amat, &b, &cones, settings).map_err(|e| {
            PlannerError::Solver {
                context: "setting up an SCP subproblem",
                reason: format!("{e:?}"),
            }
        })?;
    solver.solve();
    match solver.solution.status {
        SolverStatus::Solved | SolverStatus::AlmostSolved => {}
        _ => return Ok(None),
    }
    let x = &solver.solution.x;
    let xv = DVector::from_column_slice(x);
    // the energy model's change from δc = 0 (its constant cancels in the predicted decrease)
    let quad = 0.5 * (xv.transpose() * pmat * &xv)[(0, 0)] + qvec.dot(&xv);
    let peak = if matches!(spec.objective, ReplanObjective::Energy) {
        0.0
    } else {
        x[it]
    };
    Ok(Some(Step {
        dc: x[..m].to_vec(),
        peak,
        energy_change: quad,
        slack: x[is].max(0.0),
        x: x.clone(),
    }))
}

/// A subproblem's solution: the step, the model's peak ratio and energy-ratio change at it, and
/// the slack.
struct Step {
    dc: Vec<f64>,
    peak: f64,
    energy_change: f64,
    slack: f64,
    x: Vec<f64>,
}
