//! The re-planning problem of the desired joint path (paper Fig. 2, "select the proper desired trajectory"): the smooth joint correction Δq(t) (polynomial bumps vanishing with their first two derivatives at both ends) that `crate::scp` optimizes, and the one way a corrected path is judged (reduced inverse dynamics, eq. 5, along the zero-momentum base motion, eq. 4).
//!
//! The end-effector path is **not** kept exactly: the re-planner keeps it within
//! `tolerance_fraction` × the scenario's tolerances of eq. 28, measured against the original
//! desired end-effector path; the SDRE then tracks the re-planned joint path and every reported
//! error is against the original path. The correction uses both the slack of eq. 28 and the
//! arm's redundancy (7 joints for a 6-D task: corrections near the null space of J_float cost no
//! end-effector error).

use crate::PlannerError;
use crate::desired::DesiredMotion;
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

/// Shape of a re-planning problem (what [`crate::scp::scp_replan`] optimizes).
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
