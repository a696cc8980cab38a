//! Sensitivities of a motion: the Jacobians of one reduced RKMK4 step with respect to the state and the held torque, and the end-effector pose's derivative along a joint path with the base attitude's path dependence.
//!
//! Tangents of poses are left perturbations in Σ_I (docs/conventions.md, "Derivatives"):
//! `p ← p + δp`, `R ← exp([δθ]×) R`. The step Jacobians are the forward-mode derivative of the
//! very step [`crate::ReducedSimulator::step`] takes (the same stepper runs with a tangent
//! attached); the stage derivative's own derivatives come from
//! [`crate::reduced_forward_derivatives`] (`∂q̈*/∂q`, `∂q̈*/∂q̇`, `∂q̈*/∂τ`, `∂(J_bm q̇)/∂q`)
//! and the base twist's attitude dependence `∂ẋ_b/∂δθ = −[[v_o]×; [ω]×]` (the zero-momentum
//! twist is fixed in base axes). The RKMK attitude increment `Θ` (`R = exp([Θ]×) R₀`,
//! `Θ̇ = J_l(Θ)⁻¹ ω`) carries its tangent through `δθ = J_l(Θ) δΘ + exp([Θ]×) δθ₀` and
//! `δΘ̇ = J_l(Θ)⁻¹ δω + ∂(J_l(Θ)⁻¹ ω)/∂Θ · δΘ` ([`ffsm_spatial::so3::left_jacobian_inv_derivative`]).

use crate::derivatives::zero_momentum_twist_derivatives_unchecked;
use crate::kinematics::{check_data, check_pose};
use crate::{Data, DynamicsError, Model};
use ffsm_spatial::{Mat3, Motion, Transform, Vec3, skew, so3};
use nalgebra::{DMatrix, Matrix6};

/// The Jacobians of one step of [`crate::ReducedSimulator`] (filled by
/// [`crate::ReducedSimulator::step_with_jacobian`]), for a model with `n` joints. State tangent
/// order (rows and columns of [`StepJacobian::dstate`]): `[δp (3); δθ (3); δq (n); δq̇ (n)]`,
/// the base pose's left tangent in Σ_I, then joints and joint rates.
#[derive(Debug, Clone)]
pub struct StepJacobian {
    /// `∂x₁/∂x₀`, `(6+2n)×(6+2n)`.
    pub dstate: DMatrix<f64>,
    /// `∂x₁/∂τ`, `(6+2n)×n` (the torque held over the step).
    pub dtau: DMatrix<f64>,
    pub(crate) t: StepTangent,
}

impl StepJacobian {
    /// Buffers for `model` (allocated once).
    pub fn new(model: &Model) -> Self {
        let n = model.nq();
        Self {
            dstate: DMatrix::zeros(6 + 2 * n, 6 + 2 * n),
            dtau: DMatrix::zeros(6 + 2 * n, n),
            t: StepTangent::new(n),
        }
    }
}

/// The tangent carried through the RKMK4 stages. Columns: the inputs `[δp₀; δθ₀; δq₀; δq̇₀; δτ]`
/// (`N = 6 + 3n`).
#[derive(Debug, Clone)]
pub(crate) struct StepTangent {
    n: usize,
    /// Stage joint state tangents (n×N).
    dq: DMatrix<f64>,
    dqd: DMatrix<f64>,
    /// Stage attitude increment tangent `δΘ_s` and the stage attitude's left tangent `δθ_s`.
    dtheta: DMatrix<f64>,
    dth_world: DMatrix<f64>,
    /// Stage base twist tangent (6×N).
    dtw: DMatrix<f64>,
    /// Stage slopes' tangents.
    dkq: [DMatrix<f64>; 4],
    dkqd: [DMatrix<f64>; 4],
    ddp: [DMatrix<f64>; 4],
    ddth: [DMatrix<f64>; 4],
}

impl StepTangent {
    fn new(n: usize) -> Self {
        let nc = 6 + 3 * n;
        let m = |r: usize| DMatrix::zeros(r, nc);
        Self {
            n,
            dq: m(n),
            dqd: m(n),
            dtheta: m(3),
            dth_world: m(3),
            dtw: m(6),
            dkq: [m(n), m(n), m(n), m(n)],
            dkqd: [m(n), m(n), m(n), m(n)],
            ddp: [m(3), m(3), m(3), m(3)],
            ddth: [m(3), m(3), m(3), m(3)],
        }
    }

    /// The stage inputs' tangents: `δq_s = δq₀ + h δk^q_{s−1}`, likewise `δq̇_s`,
    /// `δΘ_s = h δk^Θ_{s−1}` (zero at the first stage), and the stage attitude's left tangent
    /// `δθ_s = J_l(Θ_s) δΘ_s + exp([Θ_s]×) δθ₀`.
    pub(crate) fn stage_inputs(&mut self, s: usize, h: f64, theta: &Vec3) {
        let n = self.n;
        self.dq.fill(0.0);
        self.dqd.fill(0.0);
        for i in 0..n {
            self.dq[(i, 6 + i)] = 1.0;
            self.dqd[(i, 6 + n + i)] = 1.0;
        }
        if s == 0 {
            self.dtheta.fill(0.0);
        } else {
            add_scaled(&mut self.dq, h, &self.dkq[s - 1]);
            add_scaled(&mut self.dqd, h, &self.dkqd[s - 1]);
            self.dtheta.copy_from(&self.ddth[s - 1]);
            self.dtheta.scale_mut(h);
        }
        attitude_tangent(theta, &self.dtheta, &mut self.dth_world);
    }

    /// The stage slopes' tangents after the stage's derivatives are in `data` (from
    /// `reduced_forward_derivatives`): the base twist `δẋ_b = ∂(J_bm q̇)/∂q δq_s + J_bm δq̇_s −
    /// [[v_o]×; [ω]×] δθ_s`, then `δk^p = δv_o`, `δk^Θ = J_l(Θ_s)⁻¹ δω + ∂(J_l⁻¹ω)/∂Θ δΘ_s`,
    /// `δk^q = δq̇_s`, `δk^{q̇} = ∂q̈*/∂q δq_s + ∂q̈*/∂q̇ δq̇_s + ∂q̈*/∂τ δτ`.
    pub(crate) fn stage_slopes(&mut self, s: usize, theta: &Vec3, twist: &Motion, data: &Data) {
        let n = self.n;
        let d = &data.deriv;
        // δẋ_b
        mat_times(&d.dbase_twist_dq, &self.dq, &mut self.dtw, 0.0);
        mat_times(&data.ff.j_bm, &self.dqd, &mut self.dtw, 1.0);
        twist_attitude_terms(twist, &self.dth_world, &mut self.dtw);
        // δk^p, δk^Θ
        for c in 0..self.dtw.ncols() {
            for k in 0..3 {
                self.ddp[s][(k, c)] = self.dtw[(k, c)];
            }
        }
        increment_rate(theta, twist, &self.dtw, &self.dtheta, &mut self.ddth[s]);
        // δk^q, δk^q̇
        self.dkq[s].copy_from(&self.dqd);
        let dkqd = &mut self.dkqd[s];
        mat_times(&d.dqdd_star_dq, &self.dq, dkqd, 0.0);
        mat_times(&d.dqdd_star_dqd, &self.dqd, dkqd, 1.0);
        for j in 0..n {
            for i in 0..n {
                dkqd[(i, 6 + 2 * n + j)] += d.dqdd_star_dtau[(i, j)];
            }
        }
    }

    /// The step's Jacobians from the stage slopes' tangents (weights `w·[1, 2, 2, 1]`,
    /// `w = dt/6`) and the final attitude increment `Θ`: `δθ₁ = J_l(Θ) δΘ + exp([Θ]×) δθ₀`.
    pub(crate) fn finish(
        &mut self,
        w: f64,
        theta: &Vec3,
        dstate: &mut DMatrix<f64>,
        dtau: &mut DMatrix<f64>,
    ) {
        let n = self.n;
        let weights = [w, 2.0 * w, 2.0 * w, w];
        // rows: δp₁ (0..3), δθ₁ (3..6), δq₁, δq̇₁; columns 0..6+2n state, then τ
        let mut full = std::mem::take(&mut self.dtw);
        let nc = 6 + 3 * n;
        // δΘ into dtheta, δp₁ − δp₀ into the first rows of `full` (3×N reused below)
        self.dtheta.fill(0.0);
        full.fill(0.0);
        for (s, ws) in weights.iter().enumerate() {
            add_scaled(&mut self.dtheta, *ws, &self.ddth[s]);
            for c in 0..nc {
                for k in 0..3 {
                    full[(k, c)] += ws * self.ddp[s][(k, c)];
                }
            }
        }
        attitude_tangent(theta, &self.dtheta, &mut self.dth_world);
        // joints
        self.dq.fill(0.0);
        self.dqd.fill(0.0);
        for i in 0..n {
            self.dq[(i, 6 + i)] = 1.0;
            self.dqd[(i, 6 + n + i)] = 1.0;
        }
        for (s, ws) in weights.iter().enumerate() {
            add_scaled(&mut self.dq, *ws, &self.dkq[s]);
            add_scaled(&mut self.dqd, *ws, &self.dkqd[s]);
        }
        for c in 0..nc {
            let (dst, col) = if c < 6 + 2 * n {
                (&mut *dstate, c)
            } else {
                (&mut *dtau, c - 6 - 2 * n)
            };
            for k in 0..3 {
                dst[(k, col)] = full[(k, c)] + if c == k { 1.0 } else { 0.0 };
                dst[(3 + k, col)] = self.dth_world[(k, c)];
            }
            for i in 0..n {
                dst[(6 + i, col)] = self.dq[(i, c)];
                dst[(6 + n + i, col)] = self.dqd[(i, c)];
            }
        }
        self.dtw = full;
    }
}

/// `out = β·out + a·b` (column by column; no allocation).
pub(crate) fn mat_times(a: &DMatrix<f64>, b: &DMatrix<f64>, out: &mut DMatrix<f64>, beta: f64) {
    for j in 0..b.ncols() {
        let mut oj = out.column_mut(j);
        if beta == 0.0 {
            oj.fill(0.0);
        } else if beta != 1.0 {
            oj.scale_mut(beta);
        }
        let bj = b.column(j);
        for k in 0..a.ncols() {
            let f = bj[k];
            if f != 0.0 {
                for (o, x) in oj.iter_mut().zip(a.column(k).iter()) {
                    *o += f * x;
                }
            }
        }
    }
}

/// `out = β·out + m·b` for a 3×3 `m` and 3×N `b`.
pub(crate) fn mat3_times(m: &Mat3, b: &DMatrix<f64>, out: &mut DMatrix<f64>, beta: f64) {
    for c in 0..b.ncols() {
        let v = m * Vec3::new(b[(0, c)], b[(1, c)], b[(2, c)]);
        for k in 0..3 {
            out[(k, c)] = if beta == 0.0 {
                v[k]
            } else {
                beta * out[(k, c)] + v[k]
            };
        }
    }
}

/// `y += a·x` for matrices of one shape.
fn add_scaled(y: &mut DMatrix<f64>, a: f64, x: &DMatrix<f64>) {
    for (yi, xi) in y.iter_mut().zip(x.iter()) {
        *yi += a * xi;
    }
}

/// The base motion a joint path induces at zero momentum and the end-effector poses along it,
/// with their derivatives with respect to the path (filled by [`PathSensitivity::compute`]).
///
/// The path is given at the nodes `t_i = t₀ + i·h/2`, `i = 0..=2K` (joint positions and rates,
/// columns of `n×(2K+1)` matrices): the nodes are the stage times of `K` RKMK4 steps of `h`,
/// each step `k` reading nodes `2k, 2k+1, 2k+1, 2k+2`, the base twist at a stage
/// `ẋ_b = J_bm(q_i) q̇_i` at the stage's base pose (the scheme of the reduced simulator with
/// the joint motion prescribed). Outputs at the step nodes `k = 0..=K` (times `t₀ + k h`).
///
/// The derivatives are kept in their sparse, exact form: per step the 6×(6+6n) Jacobian
/// `∂P_{k+1}/∂[P_k; z_{2k}; z_{2k+1}; z_{2k+2}]` of the base pose's left tangent (`P = [δp; δθ]`,
/// Σ_I) with `z_i = [q_i; q̇_i]`, and per step node the end-effector pose's Jacobians
/// `δX_e = J_b δP + J_m δq` (`J_b = [[1, −[r]×], [0, 1]]`, `r` the base-to-end-effector vector;
/// `J_m` the frame Jacobian in Σ_I, paper eq. 3). A joint change at one node thus moves the
/// end effector at every later node through the base attitude; [`PathSensitivity::propagate`]
/// chains them for given path directions.
#[derive(Debug, Clone)]
pub struct PathSensitivity {
    /// Base poses `ᴵM_b` at the step nodes (K+1).
    pub base_poses: Vec<Transform>,
    /// End-effector poses `ᴵM_e` at the step nodes (K+1).
    pub ee_poses: Vec<Transform>,
    /// Per step, `∂P_{k+1}/∂[P_k; z_{2k}; z_{2k+1}; z_{2k+2}]` (6×(6+6n)).
    pub step: Vec<DMatrix<f64>>,
    /// Per step node, `J_b` (6×6) of the end-effector pose (paper eq. 3).
    pub ee_base: Vec<Matrix6<f64>>,
    /// Per step node, `J_m` (6×n) of the end-effector pose (paper eq. 3).
    pub ee_joint: Vec<DMatrix<f64>>,
    n: usize,
    /// Stage scratch: `δΘ_s`, `δθ_s` (3×(6+6n)), slopes' tangents `δk^p`, `δk^Θ`, twist tangent.
    dtheta: DMatrix<f64>,
    dth_world: DMatrix<f64>,
    ddp: [DMatrix<f64>; 4],
    ddth: [DMatrix<f64>; 4],
    dtw: DMatrix<f64>,
}

impl PathSensitivity {
    /// Buffers for `model` and `steps` RKMK4 steps (allocated once; [`PathSensitivity::compute`]
    /// reuses them for any path of that many steps).
    pub fn new(model: &Model, steps: usize) -> Self {
        let n = model.nq();
        let nc = 6 + 6 * n;
        let m = |r: usize| DMatrix::zeros(r, nc);
        Self {
            base_poses: vec![Transform::identity(); steps + 1],
            ee_poses: vec![Transform::identity(); steps + 1],
            step: vec![DMatrix::zeros(6, nc); steps],
            ee_base: vec![Matrix6::identity(); steps + 1],
            ee_joint: vec![DMatrix::zeros(6, n); steps + 1],
            n,
            dtheta: m(3),
            dth_world: m(3),
            ddp: [m(3), m(3), m(3), m(3)],
            ddth: [m(3), m(3), m(3), m(3)],
            dtw: m(6),
        }
    }

    /// Number of RKMK4 steps `K` these buffers hold.
    pub fn steps(&self) -> usize {
        self.step.len()
    }

    /// Integrates the base from `base_pose0` along the path (`q`, `qd`: n×(2K+1) node values,
    /// node spacing `h/2`), the end-effector frame `ee_frame` at the step nodes, and every
    /// Jacobian of the type documentation. Errors: a path of another size or a non-finite
    /// entry ([`DynamicsError::DimensionMismatch`], [`DynamicsError::NonFinite`] naming the
    /// node), a bad step ([`DynamicsError::BadTimeStep`]), a frame out of range, and the
    /// dynamics' own errors.
    #[allow(clippy::too_many_arguments)]
    pub fn compute(
        &mut self,
        model: &Model,
        data: &mut Data,
        base_pose0: &Transform,
        h: f64,
        q: &DMatrix<f64>,
        qd: &DMatrix<f64>,
        ee_frame: usize,
    ) -> Result<(), DynamicsError> {
        let (n, k_steps) = (self.n, self.steps());
        check_data(model, data)?;
        if n != model.nq() {
            return Err(DynamicsError::DataModelMismatch {
                data_bodies: n + 1,
                model_bodies: model.nq() + 1,
            });
        }
        if h.is_nan() || h <= 0.0 || !h.is_finite() {
            return Err(DynamicsError::BadTimeStep { dt: h });
        }
        for (what, m) in [("path q", q), ("path qd", qd)] {
            if m.nrows() != n || m.ncols() != 2 * k_steps + 1 {
                return Err(DynamicsError::DimensionMismatch {
                    what,
                    expected: n * (2 * k_steps + 1),
                    got: m.nrows() * m.ncols(),
                });
            }
            if let Some(index) = m.iter().position(|v| !v.is_finite()) {
                return Err(DynamicsError::NonFinite {
                    what,
                    index,
                    time: Some((index / n.max(1)) as f64 * 0.5 * h),
                });
            }
        }
        let mut pose = *base_pose0;
        check_pose(&pose)?;
        let c = [0.0, 0.5, 0.5, 1.0];
        let node_of = [0usize, 1, 1, 2];
        for k in 0..=k_steps {
            self.base_poses[k] = pose;
            // end effector at the step node 2k
            let i = 2 * k;
            crate::free_floating_terms(
                model,
                data,
                &pose,
                q.column(i).as_slice(),
                qd.column(i).as_slice(),
                ee_frame,
            )?;
            self.ee_poses[k] = data.ff.ee_pose;
            self.ee_base[k] = data.ff.j_b;
            self.ee_joint[k].copy_from(&data.ff.j_m);
            if k == k_steps {
                break;
            }
            let r0 = pose.rot;
            let p0 = pose.trans;
            let mut dp = [Vec3::zeros(); 4];
            let mut dth = [Vec3::zeros(); 4];
            for s in 0..4 {
                let hs = c[s] * h;
                let theta = if s == 0 {
                    Vec3::zeros()
                } else {
                    dth[s - 1] * hs
                };
                let p = if s == 0 { p0 } else { p0 + dp[s - 1] * hs };
                let ps = Transform::new(so3::exp(&theta) * r0, p);
                let node = i + node_of[s];
                zero_momentum_twist_derivatives_unchecked(
                    data,
                    &ps,
                    q.column(node).as_slice(),
                    qd.column(node).as_slice(),
                )?;
                let tw = data.ff.base_twist;
                dp[s] = tw.lin;
                dth[s] = so3::left_jacobian_inv(&theta) * tw.ang;
                self.stage_tangent(s, hs, &theta, &tw, data, node_of[s]);
            }
            let w = h / 6.0;
            let comb = |v: &[Vec3; 4]| (v[0] + v[1] * 2.0 + v[2] * 2.0 + v[3]) * w;
            let theta = comb(&dth);
            self.finish_step(k, w, &theta);
            pose = Transform::new(so3::exp(&theta) * r0, p0 + comb(&dp));
            check_pose(&pose).map_err(|e| match e {
                DynamicsError::NonFinite { what, index, .. } => DynamicsError::NonFinite {
                    what,
                    index,
                    time: Some((k + 1) as f64 * h),
                },
                other => other,
            })?;
        }
        Ok(())
    }

    /// One stage's slope tangents (columns `[δP_k (6); δz_{2k} (2n); δz_{2k+1}; δz_{2k+2}]`):
    /// `δΘ_s = h_s δk^Θ_{s−1}`, `δθ_s = J_l(Θ_s) δΘ_s + exp([Θ_s]×) δθ_k`,
    /// `δẋ_b = [∂(J_bm q̇)/∂q | J_bm] δz_node − [[v_o]×; [ω]×] δθ_s`, `δk^p = δv_o`,
    /// `δk^Θ = J_l(Θ_s)⁻¹ δω + ∂(J_l⁻¹ω)/∂Θ δΘ_s`.
    fn stage_tangent(
        &mut self,
        s: usize,
        hs: f64,
        theta: &Vec3,
        tw: &Motion,
        data: &Data,
        node: usize,
    ) {
        let n = self.n;
        let nc = 6 + 6 * n;
        if s == 0 {
            self.dtheta.fill(0.0);
        } else {
            self.dtheta.copy_from(&self.ddth[s - 1]);
            self.dtheta.scale_mut(hs);
        }
        attitude_tangent(theta, &self.dtheta, &mut self.dth_world);
        self.dtw.fill(0.0);
        let off = 6 + 2 * n * node;
        for j in 0..n {
            for k in 0..6 {
                self.dtw[(k, off + j)] = data.deriv.dbase_twist_dq[(k, j)];
                self.dtw[(k, off + n + j)] = data.ff.j_bm[(k, j)];
            }
        }
        twist_attitude_terms(tw, &self.dth_world, &mut self.dtw);
        increment_rate(theta, tw, &self.dtw, &self.dtheta, &mut self.ddth[s]);
        for cc in 0..nc {
            for k in 0..3 {
                self.ddp[s][(k, cc)] = self.dtw[(k, cc)];
            }
        }
    }

    /// The step's Jacobian: `δp_{k+1} = δp_k + w Σ b_s δk^p_s`, `δΘ = w Σ b_s δk^Θ_s`,
    /// `δθ_{k+1} = J_l(Θ) δΘ + exp([Θ]×) δθ_k`.
    fn finish_step(&mut self, k: usize, w: f64, theta: &Vec3) {
        let weights = [w, 2.0 * w, 2.0 * w, w];
        self.dtheta.fill(0.0);
        let out = &mut self.step[k];
        out.fill(0.0);
        for (s, ws) in weights.iter().enumerate() {
            add_scaled(&mut self.dtheta, *ws, &self.ddth[s]);
            for cc in 0..out.ncols() {
                for a in 0..3 {
                    out[(a, cc)] += ws * self.ddp[s][(a, cc)];
                }
            }
        }
        for a in 0..3 {
            out[(a, a)] += 1.0;
        }
        let jl = so3::left_jacobian(theta);
        let r = so3::exp(theta);
        mat3_times(&jl, &self.dtheta, &mut self.dth_world, 0.0);
        for cc in 0..out.ncols() {
            for a in 0..3 {
                out[(3 + a, cc)] = self.dth_world[(a, cc)]
                    + if (3..6).contains(&cc) {
                        r[(a, cc - 3)]
                    } else {
                        0.0
                    };
            }
        }
    }

    /// The end-effector pose tangents `δX_e` (6×m, left tangent in Σ_I: `[δp_e; δθ_e]`) at every
    /// step node for `m` path directions: `dz[i]` (2n×m) is the direction's `[δq_i; δq̇_i]` at
    /// node `i` (2K+1 of them) and `dp0` (6×m) the base pose's initial tangent (zero for a
    /// fixed start). Chains the step Jacobians forward; `out` holds K+1 matrices of 6×m.
    /// Errors: [`DynamicsError::DimensionMismatch`] when a size does not fit.
    pub fn propagate(
        &self,
        dz: &[DMatrix<f64>],
        dp0: &DMatrix<f64>,
        out: &mut [DMatrix<f64>],
    ) -> Result<(), DynamicsError> {
        let (n, k_steps) = (self.n, self.steps());
        let m = dp0.ncols();
        let bad = |what, expected: usize, got: usize| DynamicsError::DimensionMismatch {
            what,
            expected,
            got,
        };
        if dz.len() != 2 * k_steps + 1 {
            return Err(bad("path directions (nodes)", 2 * k_steps + 1, dz.len()));
        }
        if let Some(z) = dz.iter().find(|z| z.nrows() != 2 * n || z.ncols() != m) {
            return Err(bad(
                "path direction (2n × m)",
                2 * n * m,
                z.nrows() * z.ncols(),
            ));
        }
        if dp0.nrows() != 6 {
            return Err(bad("initial base tangent rows", 6, dp0.nrows()));
        }
        if out.len() != k_steps + 1 || out.iter().any(|o| o.nrows() != 6 || o.ncols() != m) {
            return Err(bad(
                "output tangents (K+1 of 6 × m)",
                k_steps + 1,
                out.len(),
            ));
        }
        let mut p = dp0.clone();
        let mut next = DMatrix::zeros(6, m);
        for k in 0..=k_steps {
            // δX_e = J_b δP + J_m δq
            let jb = &self.ee_base[k];
            let jm = &self.ee_joint[k];
            let o = &mut out[k];
            for c in 0..m {
                for a in 0..6 {
                    let mut v = 0.0;
                    for b in 0..6 {
                        v += jb[(a, b)] * p[(b, c)];
                    }
                    for j in 0..n {
                        v += jm[(a, j)] * dz[2 * k][(j, c)];
                    }
                    o[(a, c)] = v;
                }
            }
            if k == k_steps {
                break;
            }
            let st = &self.step[k];
            for c in 0..m {
                for a in 0..6 {
                    let mut v = 0.0;
                    for b in 0..6 {
                        v += st[(a, b)] * p[(b, c)];
                    }
                    for (slot, node) in [(0usize, 2 * k), (1, 2 * k + 1), (2, 2 * k + 2)] {
                        let off = 6 + 2 * n * slot;
                        for j in 0..2 * n {
                            v += st[(a, off + j)] * dz[node][(j, c)];
                        }
                    }
                    next[(a, c)] = v;
                }
            }
            std::mem::swap(&mut p, &mut next);
        }
        Ok(())
    }

    /// [`PathSensitivity::propagate`] for joint-wise basis directions from a fixed start
    /// (`δP₀ = 0`): direction `c = j·B + b` moves joint `j` alone by `δq_j = φ_b`, `δq̇_j = φ_b'`,
    /// given at node `i` as `phi[2(i·B + b)]` and `phi[2(i·B + b) + 1]` (`B = basis`, 2K+1 nodes).
    /// The dense directions' `2n × nB` matrices have two nonzero rows per column; this skips
    /// their zeros (`J_m δq = J_m[:, j] φ_b`, the step's `z` columns `j` and `n + j`), in the
    /// dense version's order of summation, so `out` is the same to the bit. `out` holds K+1
    /// matrices of 6 × nB. Errors: [`DynamicsError::DimensionMismatch`] when a size does not fit.
    pub fn propagate_joint_basis(
        &self,
        phi: &[f64],
        basis: usize,
        out: &mut [DMatrix<f64>],
    ) -> Result<(), DynamicsError> {
        let (n, k_steps) = (self.n, self.steps());
        let m = n * basis;
        let nodes = 2 * k_steps + 1;
        let bad = |what, expected: usize, got: usize| DynamicsError::DimensionMismatch {
            what,
            expected,
            got,
        };
        if phi.len() != 2 * basis * nodes {
            return Err(bad(
                "basis values (2 × basis × nodes)",
                2 * basis * nodes,
                phi.len(),
            ));
        }
        if out.len() != k_steps + 1 || out.iter().any(|o| o.nrows() != 6 || o.ncols() != m) {
            return Err(bad(
                "output tangents (K+1 of 6 × n·basis)",
                k_steps + 1,
                out.len(),
            ));
        }
        let at =
            |node: usize, b: usize| (phi[2 * (node * basis + b)], phi[2 * (node * basis + b) + 1]);
        let mut p = DMatrix::zeros(6, m);
        let mut next = DMatrix::zeros(6, m);
        for (k, o) in out.iter_mut().enumerate() {
            let jb = &self.ee_base[k];
            let jm = &self.ee_joint[k];
            for c in 0..m {
                let (j, b) = (c / basis, c % basis);
                let (f, _) = at(2 * k, b);
                for a in 0..6 {
                    let mut v = 0.0;
                    for r in 0..6 {
                        v += jb[(a, r)] * p[(r, c)];
                    }
                    v += jm[(a, j)] * f;
                    o[(a, c)] = v;
                }
            }
            if k == k_steps {
                break;
            }
            let st = &self.step[k];
            for c in 0..m {
                let (j, b) = (c / basis, c % basis);
                let slots = [at(2 * k, b), at(2 * k + 1, b), at(2 * k + 2, b)];
                for a in 0..6 {
                    let mut v = 0.0;
                    for r in 0..6 {
                        v += st[(a, r)] * p[(r, c)];
                    }
                    for (slot, (f, f1)) in slots.iter().enumerate() {
                        let off = 6 + 2 * n * slot;
                        v += st[(a, off + j)] * f;
                        v += st[(a, off + n + j)] * f1;
                    }
                    next[(a, c)] = v;
                }
            }
            std::mem::swap(&mut p, &mut next);
        }
        Ok(())
    }
}

/// The attitude's left tangent from the RKMK increment's: `δθ = J_l(Θ) δΘ + exp([Θ]×) δθ₀`, the
/// `δθ₀` columns being 3..6 (`exp(Θ + δΘ) ≈ exp(J_l(Θ) δΘ) exp(Θ)`,
/// `exp(Θ) exp(δθ₀) = exp(exp(Θ) δθ₀) exp(Θ)`).
fn attitude_tangent(theta: &Vec3, dtheta: &DMatrix<f64>, out: &mut DMatrix<f64>) {
    let jl = so3::left_jacobian(theta);
    let r = so3::exp(theta);
    mat3_times(&jl, dtheta, out, 0.0);
    for c in 0..3 {
        for a in 0..3 {
            out[(a, 3 + c)] += r[(a, c)];
        }
    }
}

/// The zero-momentum base twist's attitude term: it is fixed in base axes, so turning the base by
/// `δθ` turns it in Σ_I, `δẋ_b −= [[v_o]×; [ω]×] δθ`.
fn twist_attitude_terms(twist: &Motion, dth_world: &DMatrix<f64>, dtw: &mut DMatrix<f64>) {
    let (vx, wx) = (skew(&twist.lin), skew(&twist.ang));
    for c in 0..dtw.ncols() {
        let t = Vec3::new(dth_world[(0, c)], dth_world[(1, c)], dth_world[(2, c)]);
        let (a, b) = (vx * t, wx * t);
        for k in 0..3 {
            dtw[(k, c)] -= a[k];
            dtw[(k + 3, c)] -= b[k];
        }
    }
}

/// The RKMK increment's rate tangent `δΘ̇ = J_l(Θ)⁻¹ δω + ∂(J_l⁻¹(Θ) ω)/∂Θ δΘ`, `δω` the angular
/// rows of `dtw`.
fn increment_rate(
    theta: &Vec3,
    twist: &Motion,
    dtw: &DMatrix<f64>,
    dtheta: &DMatrix<f64>,
    out: &mut DMatrix<f64>,
) {
    let jli = so3::left_jacobian_inv(theta);
    let djli = so3::left_jacobian_inv_derivative(theta, &twist.ang);
    for c in 0..out.ncols() {
        let dw = Vec3::new(dtw[(3, c)], dtw[(4, c)], dtw[(5, c)]);
        let dt = Vec3::new(dtheta[(0, c)], dtheta[(1, c)], dtheta[(2, c)]);
        let v = jli * dw + djli * dt;
        for k in 0..3 {
            out[(k, c)] = v[k];
        }
    }
}
