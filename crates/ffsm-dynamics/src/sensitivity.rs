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

use crate::{Data, Model};
use ffsm_spatial::{Mat3, Motion, Vec3, skew, so3};
use nalgebra::DMatrix;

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
        let jl = so3::left_jacobian(theta);
        let r = so3::exp(theta);
        mat3_times(&jl, &self.dtheta, &mut self.dth_world, 0.0);
        for c in 0..3 {
            for a in 0..3 {
                self.dth_world[(a, 3 + c)] += r[(a, c)];
            }
        }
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
        let (vx, wx) = (skew(&twist.lin), skew(&twist.ang));
        for c in 0..self.dtw.ncols() {
            let t = Vec3::new(
                self.dth_world[(0, c)],
                self.dth_world[(1, c)],
                self.dth_world[(2, c)],
            );
            let (a, b) = (vx * t, wx * t);
            for k in 0..3 {
                self.dtw[(k, c)] -= a[k];
                self.dtw[(k + 3, c)] -= b[k];
            }
        }
        // δk^p, δk^Θ
        for c in 0..self.dtw.ncols() {
            for k in 0..3 {
                self.ddp[s][(k, c)] = self.dtw[(k, c)];
            }
        }
        let jli = so3::left_jacobian_inv(theta);
        let djli = so3::left_jacobian_inv_derivative(theta, &twist.ang);
        let ddth = &mut self.ddth[s];
        for c in 0..ddth.ncols() {
            let dw = Vec3::new(self.dtw[(3, c)], self.dtw[(4, c)], self.dtw[(5, c)]);
            let dt = Vec3::new(
                self.dtheta[(0, c)],
                self.dtheta[(1, c)],
                self.dtheta[(2, c)],
            );
            let v = jli * dw + djli * dt;
            for k in 0..3 {
                ddth[(k, c)] = v[k];
            }
        }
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
        let jl = so3::left_jacobian(theta);
        let r = so3::exp(theta);
        mat3_times(&jl, &self.dtheta, &mut self.dth_world, 0.0);
        for c in 0..3 {
            for a in 0..3 {
                self.dth_world[(a, 3 + c)] += r[(a, c)];
            }
        }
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
