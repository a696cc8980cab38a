//! Re-planning of the desired joint path before tracking (paper Fig. 2, "select the proper desired trajectory"): a smooth joint correction Δq(t) (polynomial bumps vanishing with their first two derivatives at both ends) is optimized to lower a smooth peak-torque and energy (eq. 31) measure along the reduced inverse dynamics (eq. 5), while the end-effector path under free-floating kinematics (eq. 4, zero momentum) stays within a fraction of the tolerance of eq. 28 from the original desired path. Uses both the slack of eq. 28 and the arm's redundancy (7 joints for a 6-D task: corrections near the null space of J_float cost no end-effector error).
//!
//! The end-effector path is **not** kept exactly: it is kept within `tolerance_fraction` × the
//! scenario's tolerances, measured against the original desired end-effector path; the SDRE then
//! tracks the re-planned joint path and every reported error is against the original path.

use crate::PlannerError;
use crate::desired::DesiredMotion;
use crate::file::ReplanSpec;
use crate::metrics::{ee_error, energy_index};
use crate::trajectory::JointTrajectory;
use ffsm_dynamics::Model;
use ffsm_spatial::Transform;

/// A base trajectory plus a smooth correction on [t₀, t₀ + T]:
/// q(t) = q_b(t) + Σ_j c_ij φ_j(s), s = (t − t₀)/T, φ_j(s) = 64 (s(1−s))³ P_j(2s − 1) (Legendre
/// P_j; φ_j, φ_j′, φ_j″ vanish at s = 0 and 1, so boundary positions, rates and accelerations of
/// the base trajectory are kept). Coefficients in degrees, row-major (joint i, basis j).
#[derive(Debug, Clone)]
pub struct CorrectedTrajectory<T: JointTrajectory> {
    /// The base trajectory.
    pub base: T,
    /// Start of the correction window (s).
    pub t0: f64,
    /// Length of the window T (s), > 0.
    pub duration: f64,
    /// Basis functions per joint.
    pub basis: usize,
    /// Coefficients c_ij (degrees), length dof × basis.
    pub coeffs_deg: Vec<f64>,
}

/// Legendre P_j(u) and its first two derivatives in u (Bonnet recursion).
fn legendre(j: usize, u: f64) -> (f64, f64, f64) {
    let (mut p0, mut d0, mut e0) = (1.0, 0.0, 0.0);
    if j == 0 {
        return (p0, d0, e0);
    }
    let (mut p1, mut d1, mut e1) = (u, 1.0, 0.0);
    for k in 1..j {
        let kf = k as f64;
        // (k+1) P_{k+1} = (2k+1) u P_k − k P_{k−1}, differentiated twice.
        let p2 = ((2.0 * kf + 1.0) * u * p1 - kf * p0) / (kf + 1.0);
        let d2 = ((2.0 * kf + 1.0) * (p1 + u * d1) - kf * d0) / (kf + 1.0);
        let e2 = ((2.0 * kf + 1.0) * (2.0 * d1 + u * e1) - kf * e0) / (kf + 1.0);
        (p0, d0, e0) = (p1, d1, e1);
        (p1, d1, e1) = (p2, d2, e2);
    }
    (p1, d1, e1)
}

/// φ_j(s), dφ/ds, d²φ/ds² for the basis of [`CorrectedTrajectory`]; zero outside (0, 1).
pub fn bump(j: usize, s: f64) -> (f64, f64, f64) {
    if s <= 0.0 || s >= 1.0 {
        return (0.0, 0.0, 0.0);
    }
    let a = s * (1.0 - s);
    let b = 1.0 - 2.0 * s;
    let w = a * a * a;
    let w1 = 3.0 * a * a * b;
    let w2 = 6.0 * a * b * b - 6.0 * a * a;
    let (l, lu, luu) = legendre(j, 2.0 * s - 1.0);
    (
        64.0 * w * l,
        64.0 * (w1 * l + 2.0 * w * lu),
        64.0 * (w2 * l + 4.0 * w1 * lu + 4.0 * w * luu),
    )
}

impl<T: JointTrajectory> JointTrajectory for CorrectedTrajectory<T> {
    fn dof(&self) -> usize {
        self.base.dof()
    }

    fn sample(&self, t: f64, q: &mut [f64], qd: &mut [f64], qdd: &mut [f64]) {
        self.base.sample(t, q, qd, qdd);
        let s = (t - self.t0) / self.duration;
        if s <= 0.0 || s >= 1.0 {
            return;
        }
        let inv = 1.0 / self.duration;
        for j in 0..self.basis {
            let (f, f1, f2) = bump(j, s);
            for i in 0..q.len() {
                let c = self.coeffs_deg[i * self.basis + j].to_radians();
                q[i] += c * f;
                qd[i] += c * f1 * inv;
                qdd[i] += c * f2 * inv * inv;
            }
        }
    }
}

/// What the re-planning reached (on the optimization grid, and on the scenario grid).
#[derive(Debug, Clone, PartialEq)]
pub struct ReplanSummary {
    /// Objective at the start (= 1 + energy_weight: both ratios are 1) and at the end.
    pub objective: (f64, f64),
    /// BFGS iterations and objective evaluations used.
    pub iterations: usize,
    /// Objective evaluations.
    pub evaluations: usize,
    /// Peak |τ| along the re-planned path / along the original path (scenario grid).
    pub torque_ratio: f64,
    /// E (eq. 31) along the re-planned path / along the original path (scenario grid).
    pub energy_ratio: f64,
    /// Largest end-effector deviation of the re-planned path from the original one (m, deg).
    pub max_ee_deviation: (f64, f64),
    /// Largest |Δq| of the correction (deg).
    pub max_correction_deg: f64,
    /// The coefficients (deg), joint-major.
    pub coeffs_deg: Vec<f64>,
}

/// Shape of the problem handed to [`replan`].
pub struct ReplanProblem<'a, T: JointTrajectory + Clone> {
    /// The robot (payload merged).
    pub model: &'a Model,
    /// The original desired joint trajectory.
    pub base: &'a T,
    /// Initial base pose.
    pub base_pose0: Transform,
    /// End-effector frame index.
    pub ee_frame: usize,
    /// Correction window start and length (s).
    pub window: (f64, f64),
    /// Horizon of the scenario (s) (the metrics' [0, t_f]).
    pub horizon: f64,
    /// End-effector tolerances (m, rad) of eq. 28.
    pub tolerances: (f64, f64),
}

impl<'a> ReplanProblem<'a, crate::trajectory::PolynomialMove> {
    /// The re-planning problem of a planning problem's joint move: its robot, base pose,
    /// end-effector frame, the move's window, the grid's horizon and the tolerances of eq. 28.
    /// `None` unless the problem's motion is a joint polynomial.
    pub fn from_problem(pb: &'a crate::problem::Problem) -> Option<Self> {
        let mv = pb.joint_move()?;
        let lim = pb.limits();
        Some(Self {
            model: pb.model(),
            base: mv,
            base_pose0: *pb.base_pose0(),
            ee_frame: pb.ee_frame(),
            window: (mv.t0, mv.duration),
            horizon: pb.grid().horizon,
            tolerances: (lim.ee_position_tol, lim.ee_orientation_tol),
        })
    }
}

impl<T: JointTrajectory + Clone> ReplanProblem<'_, T> {
    /// `traj` sampled on the grid `dt` over the problem's horizon, with the zero-momentum base
    /// motion from its initial pose and the end-effector path ([`DesiredMotion::build`], no
    /// settling tail): the one way the re-planners judge a path.
    pub fn motion_of(
        &self,
        traj: &dyn JointTrajectory,
        dt: f64,
    ) -> Result<DesiredMotion, PlannerError> {
        DesiredMotion::build(
            self.model,
            traj,
            &self.base_pose0,
            self.ee_frame,
            dt,
            self.horizon,
            0.0,
        )
    }

    /// [`ReplanProblem::motion_of`] the original path `base`.
    pub fn original(&self, dt: f64) -> Result<DesiredMotion, PlannerError> {
        self.motion_of(self.base, dt)
    }
}

struct Eval<'a, T: JointTrajectory + Clone> {
    pb: &'a ReplanProblem<'a, T>,
    spec: &'a ReplanSpec,
    reference: DesiredMotion,
    ref_soft_peak: f64,
    ref_energy: f64,
    evaluations: usize,
    /// Exponent of the current stage (peak and end-effector p-norms).
    p: f64,
}

/// ‖v‖_p computed as max|v| · ‖v / max|v|‖_p (no overflow for large p).
fn scaled_pnorm(v: &[f64], p: f64) -> f64 {
    let scale = v.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    if scale == 0.0 {
        return 0.0;
    }
    scale
        * v.iter()
            .map(|x| (x.abs() / scale).powf(p))
            .sum::<f64>()
            .powf(1.0 / p)
}

fn soft_peak(tau: &[nalgebra::DVector<f64>], upto: usize, p: f64) -> f64 {
    let scale = tau[..=upto]
        .iter()
        .flat_map(|v| v.iter())
        .fold(0.0f64, |m, x| m.max(x.abs()))
        .max(1e-300);
    let s: f64 = tau[..=upto]
        .iter()
        .flat_map(|v| v.iter())
        .map(|x| (x.abs() / scale).powf(p))
        .sum();
    scale * s.powf(1.0 / p)
}

impl<T: JointTrajectory + Clone> Eval<'_, T> {
    fn trajectory(&self, c: &[f64]) -> CorrectedTrajectory<T> {
        CorrectedTrajectory {
            base: self.pb.base.clone(),
            t0: self.pb.window.0,
            duration: self.pb.window.1,
            basis: self.spec.basis,
            coeffs_deg: c.to_vec(),
        }
    }

    /// Objective: soft-peak ratio + w_E · energy ratio + 100 Σ max(0, d/(f·tol) − 1)², d the
    /// p-norm (over samples) of the position / orientation deviation.
    fn objective(&mut self, c: &[f64]) -> Result<f64, PlannerError> {
        self.evaluations += 1;
        let pb = self.pb;
        let m = pb.motion_of(&self.trajectory(c), self.spec.dt)?;
        let kf = m.k_final;
        let p = self.p;
        let peak = soft_peak(&m.tau, kf, p) / self.ref_soft_peak;
        let energy = energy_index(&m.qd, &m.tau, m.dt, kf) / self.ref_energy;
        let mut dev = [Vec::with_capacity(kf + 1), Vec::with_capacity(kf + 1)];
        for k in 0..=kf {
            let (ep, eo) = ee_error(&self.reference.ee_pose[k], &m.ee_pose[k]);
            dev[0].push(ep.norm() / (self.spec.tolerance_fraction * pb.tolerances.0));
            dev[1].push(eo.norm() / (self.spec.tolerance_fraction * pb.tolerances.1));
        }
        let (dp, dr) = (scaled_pnorm(&dev[0], p), scaled_pnorm(&dev[1], p));
        let pen = (dp - 1.0).max(0.0).powi(2) + (dr - 1.0).max(0.0).powi(2);
        let f = peak + self.spec.energy_weight * energy + 100.0 * pen;
        if !f.is_finite() {
            return Err(PlannerError::NonFinite {
                quantity: "re-planning objective",
                index: 0,
                value: f,
                time: 0.0,
            });
        }
        Ok(f)
    }

    fn gradient(&mut self, c: &[f64], f0: f64, g: &mut [f64]) -> Result<(), PlannerError> {
        let mut x = c.to_vec();
        let h = 1e-4; // degrees; forward differences
        for i in 0..c.len() {
            x[i] = c[i] + h;
            g[i] = (self.objective(&x)? - f0) / h;
            x[i] = c[i];
        }
        Ok(())
    }
}

/// BFGS (Nocedal & Wright 2006, Alg. 6.1) from `x` with a backtracking Armijo line search and
/// forward-difference gradients; `x` is left at the last accepted point. Returns the objective at
/// the start and at the end and the iterations used.
fn bfgs<T: JointTrajectory + Clone>(
    ev: &mut Eval<'_, T>,
    x: &mut [f64],
    max_iterations: usize,
    offset: usize,
    progress: &mut dyn FnMut(usize, f64),
) -> Result<(f64, f64, usize), PlannerError> {
    let dim = x.len();
    let mut f = ev.objective(x)?;
    let f_start = f;
    let mut g = vec![0.0; dim];
    ev.gradient(x, f, &mut g)?;
    // Inverse Hessian approximation, initially scaled identity.
    let mut hinv = nalgebra::DMatrix::<f64>::identity(dim, dim);
    let gn = g.iter().map(|v| v * v).sum::<f64>().sqrt().max(1e-12);
    hinv *= 0.1 / gn;
    let mut iters = 0;
    let mut xn = vec![0.0; dim];
    let mut gnew = vec![0.0; dim];
    for it in 0..max_iterations {
        iters = it + 1;
        let gv = nalgebra::DVector::from_column_slice(&g);
        let mut d = -(&hinv * &gv);
        let mut slope = d.dot(&gv);
        if slope >= 0.0 {
            // not a descent direction: reset to steepest descent
            hinv.fill_with_identity();
            hinv *= 0.1 / gv.norm().max(1e-12);
            d = -(&hinv * &gv);
            slope = d.dot(&gv);
        }
        let mut step = 1.0;
        let mut accepted = None;
        for _ in 0..20 {
            for i in 0..dim {
                xn[i] = x[i] + step * d[i];
            }
            let fnew = ev.objective(&xn)?;
            if fnew <= f + 1e-4 * step * slope {
                accepted = Some(fnew);
                break;
            }
            step *= 0.5;
        }
        let Some(fnew) = accepted else { break };
        ev.gradient(&xn, fnew, &mut gnew)?;
        let s = nalgebra::DVector::from_iterator(dim, (0..dim).map(|i| xn[i] - x[i]));
        let y = nalgebra::DVector::from_iterator(dim, (0..dim).map(|i| gnew[i] - g[i]));
        let sy = s.dot(&y);
        if sy > 1e-12 {
            let rho = 1.0 / sy;
            let hy = &hinv * &y;
            let yhy = y.dot(&hy);
            // H⁺ = H − ρ(s yᵀH + H y sᵀ) + (ρ² yᵀHy + ρ) s sᵀ
            hinv -= (&s * hy.transpose() + &hy * s.transpose()) * rho;
            hinv += (&s * s.transpose()) * (rho * rho * yhy + rho);
        }
        let done = (f - fnew).abs() < 1e-10 * f.abs();
        x.copy_from_slice(&xn);
        g.copy_from_slice(&gnew);
        f = fnew;
        progress(offset + iters, f);
        if done {
            break;
        }
    }
    Ok((f_start, f, iters))
}

/// Optimizes the correction coefficients by BFGS (Nocedal & Wright 2006, Alg. 6.1, with a
/// backtracking Armijo line search and forward-difference gradients), then, when
/// `spec.p_final > spec.p`, continues with the p-norm exponent raised ×3 per stage up to
/// `p_final` (smoothing continuation of the minimax peak), and returns the corrected trajectory
/// and a summary evaluated on the grid `dt` (the scenario's).
pub fn replan<T: JointTrajectory + Clone>(
    pb: &ReplanProblem<'_, T>,
    spec: &ReplanSpec,
    dt: f64,
    progress: &mut dyn FnMut(usize, f64),
) -> Result<(CorrectedTrajectory<T>, ReplanSummary), PlannerError> {
    spec.validate()
        .map_err(|(name, reason)| PlannerError::InvalidArgument { name, reason })?;
    if pb.window.1.is_nan() || pb.window.1 <= 0.0 {
        return Err(PlannerError::InvalidArgument {
            name: "replan window",
            reason: format!("duration must be > 0, got {}", pb.window.1),
        });
    }
    let reference = pb.original(spec.dt)?;
    let kf = reference.k_final;
    let mut ev = Eval {
        pb,
        spec,
        ref_soft_peak: soft_peak(&reference.tau, kf, spec.p),
        ref_energy: energy_index(&reference.qd, &reference.tau, reference.dt, kf).max(1e-300),
        reference,
        evaluations: 0,
        p: spec.p,
    };
    let dim = pb.base.dof() * spec.basis;
    let mut x = vec![0.0; dim];
    let (f_start, mut f, mut iters) = bfgs(&mut ev, &mut x, spec.max_iterations, 0, progress)?;
    let mut p = spec.p;
    while p < spec.p_final {
        p = (p * 3.0).min(spec.p_final);
        ev.p = p;
        ev.ref_soft_peak = soft_peak(&ev.reference.tau, kf, p);
        let (_, fs, it) = bfgs(&mut ev, &mut x, spec.refine_iterations, iters, progress)?;
        f = fs;
        iters += it;
    }
    let traj = ev.trajectory(&x);
    // Evaluate on the scenario's grid against the original path.
    let fine_ref = pb.original(dt)?;
    let fine = pb.motion_of(&traj, dt)?;
    let kf = fine.k_final;
    let peak = |m: &DesiredMotion| crate::metrics::peak_abs(&m.tau[..=kf]).0;
    let (mut dp, mut dr, mut dq) = (0.0f64, 0.0f64, 0.0f64);
    for k in 0..=kf {
        let (ep, eo) = ee_error(&fine_ref.ee_pose[k], &fine.ee_pose[k]);
        dp = dp.max(ep.norm());
        dr = dr.max(eo.norm());
        for i in 0..fine.q[k].len() {
            dq = dq.max((fine.q[k][i] - fine_ref.q[k][i]).abs());
        }
    }
    let summary = ReplanSummary {
        objective: (f_start, f),
        iterations: iters,
        evaluations: ev.evaluations,
        torque_ratio: peak(&fine) / peak(&fine_ref),
        energy_ratio: energy_index(&fine.qd, &fine.tau, dt, kf)
            / energy_index(&fine_ref.qd, &fine_ref.tau, dt, kf),
        max_ee_deviation: (dp, dr.to_degrees()),
        max_correction_deg: dq.to_degrees(),
        coeffs_deg: x,
    };
    Ok((traj, summary))
}
