//! The free-floating arm (paper eq. 5-7, 10, 19) as an SDC system on the joint state
//! X = [q; q̇] ∈ R²ⁿ, with two factorizations of f(X): the Coriolis-matrix one (default) and the
//! paper's pseudo-inverse one (eq. 19).

use crate::SdreError;
use crate::system::{SdcMatrices, SdcSystem};
use crate::taylor::SeparableBasis;
use crate::util::check_len;
use ffsm_dynamics::{Data, Model, reduced_coriolis_recursive, reduced_sdc_terms};
use ffsm_spatial::Transform;
use nalgebra::{DMatrix, DVector};

/// How f(X) = [q̇; −H*⁻¹c*] is written as A(X)X.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum ArmFactorization {
    /// A = [[0, I], [0, −H*⁻¹C*]] with the reduced Coriolis matrix C* (c* = C* q̇, Ḣ* − 2C*
    /// skew): smooth, and A(q, 0) = A₀ = [[0, I], [0, 0]] exactly.
    Coriolis,
    /// Paper eq. 19: A = A₀ − [0; H*⁻¹c*] X⁺, X⁺ = Xᵀ/‖X‖². Undefined at X = 0 and not smooth
    /// there; below `min_norm` (‖X‖₂) the Coriolis factorization is used instead.
    PseudoInverse {
        /// ‖X‖₂ below which the Coriolis factorization is used.
        min_norm: f64,
    },
}

/// The free-floating arm of ffsm-dynamics as an SDC system (paper eq. 6-7): n joints, 2n states
/// X = [q; q̇], n torques, and the base twist y = J_bm(q) q̇ = C(X) X with C = [0, J_bm] as the
/// penalised output (paper eq. 10-11). Zero total momentum; the base pose (which only rotates
/// J_bm's rows into Σ_I) is set by [`FreeFloatingArm::set_base_pose`].
#[derive(Clone, Debug)]
pub struct FreeFloatingArm {
    model: Model,
    data: Data,
    base_pose: Transform,
    n: usize,
    factorization: ArmFactorization,
    q: Vec<f64>,
    qd: Vec<f64>,
    hinv: DMatrix<f64>,
    chol: DMatrix<f64>,
    linv: DMatrix<f64>,
    w: DVector<f64>,
}

impl FreeFloatingArm {
    /// The arm of `model` (payload already merged), base at `base_pose`.
    pub fn new(
        model: Model,
        base_pose: Transform,
        factorization: ArmFactorization,
    ) -> Result<Self, SdreError> {
        let n = model.nq();
        if n == 0 {
            return Err(SdreError::InvalidParameter {
                name: "model",
                reason: "the model has no joints".into(),
            });
        }
        if let ArmFactorization::PseudoInverse { min_norm } = factorization
            && !(min_norm.is_finite() && min_norm > 0.0)
        {
            return Err(SdreError::InvalidParameter {
                name: "PseudoInverse.min_norm",
                reason: format!("must be finite and > 0, got {min_norm}"),
            });
        }
        let data = Data::new(&model);
        Ok(Self {
            model,
            data,
            base_pose,
            n,
            factorization,
            q: vec![0.0; n],
            qd: vec![0.0; n],
            hinv: DMatrix::zeros(n, n),
            chol: DMatrix::zeros(n, n),
            linv: DMatrix::zeros(n, n),
            w: DVector::zeros(n),
        })
    }

    /// Number of joints n.
    pub fn joints(&self) -> usize {
        self.n
    }

    /// The model.
    pub fn model(&self) -> &Model {
        &self.model
    }

    /// The dynamics workspace after the last evaluation: `data().ff.h_star`, `data().ff.j_bm`
    /// and `data().c_star_matrix` (H*, J_bm, C*) always; the other fields of `data().ff` (c* among
    /// them) only after an [`inverse_dynamics`](Self::inverse_dynamics) call or an evaluation
    /// that used the eq. 19 factorization (the Coriolis one skips the RNEA bias).
    pub fn data(&self) -> &Data {
        &self.data
    }

    /// Sets the base pose used by the next evaluations.
    pub fn set_base_pose(&mut self, pose: Transform) {
        self.base_pose = pose;
    }

    /// The factorization in use.
    pub fn factorization(&self) -> ArmFactorization {
        self.factorization
    }

    /// The entries of A, B, Ŝ that vary with X under this factorization, for the separable
    /// Taylor form (paper eq. 20-21): Coriolis: A's lower-right n×n block; pseudo-inverse: A's
    /// lower n×2n half; both: B's lower block and Ŝ's lower-right block.
    pub fn separable_basis(&self) -> SeparableBasis {
        let n = self.n;
        let a_cols = match self.factorization {
            ArmFactorization::Coriolis => n..2 * n,
            ArmFactorization::PseudoInverse { .. } => 0..2 * n,
        };
        let a = a_cols
            .flat_map(|j| (n..2 * n).map(move |i| (i, j)))
            .collect();
        let b = (0..n)
            .flat_map(|j| (n..2 * n).map(move |i| (i, j)))
            .collect();
        let s = (n..2 * n)
            .flat_map(|j| (n..=j).map(move |i| (i, j)))
            .collect();
        // Entries are in range by construction.
        SeparableBasis::entrywise(2 * n, n, a, b, s)
            .unwrap_or_else(|_| SeparableBasis::dense(2 * n, n))
    }

    /// u = H*(q) q̈ + c*(q, q̇) (paper eq. 5): the input that produces a desired motion, u_des.
    pub fn inverse_dynamics(
        &mut self,
        q: &[f64],
        qd: &[f64],
        qdd: &[f64],
        u: &mut DVector<f64>,
    ) -> Result<(), SdreError> {
        let n = self.n;
        for (what, v) in [("q", q), ("qd", qd), ("qdd", qdd)] {
            if v.len() != n {
                return Err(SdreError::Dimension {
                    what,
                    expected: (n, 1),
                    got: (v.len(), 1),
                });
            }
        }
        check_len("u", u, n)?;
        reduced_coriolis_recursive(&self.model, &mut self.data, &self.base_pose, q, qd)
            .map_err(|e| SdreError::Dynamics(e.to_string()))?;
        for i in 0..n {
            let mut s = self.data.ff.c_star[i];
            for (j, a) in qdd.iter().enumerate() {
                s += self.data.ff.h_star[(i, j)] * a;
            }
            u[i] = s;
        }
        Ok(())
    }

    /// H*⁻¹ = L⁻ᵀL⁻¹ by Cholesky H* = LLᵀ into `self.hinv` (no allocation, 2n divisions).
    fn invert_h(&mut self) -> Result<(), SdreError> {
        let n = self.n;
        let h = self.data.ff.h_star.as_slice();
        // L (H* = L Lᵀ) row-major in `chol`: row i is l[i n..i n + n], so every inner product
        // below runs over contiguous memory.
        let l = self.chol.as_mut_slice();
        for j in 0..n {
            let rest = &mut l[j * n..];
            let (lj, below) = rest.split_at_mut(n);
            let d = h[j * n + j] - dot(&lj[..j], &lj[..j]);
            if d.is_nan() || d <= 0.0 {
                return Err(SdreError::NotDefinite {
                    what: "H* (reduced inertia)",
                    kind: "definite",
                    min_eigenvalue: d,
                });
            }
            let d = d.sqrt();
            lj[j] = d;
            let inv_d = 1.0 / d;
            for (r, li) in below.chunks_exact_mut(n).enumerate() {
                let i = j + 1 + r;
                li[j] = (h[j * n + i] - dot(&li[..j], &lj[..j])) * inv_d;
            }
        }
        // L⁻¹ (lower) row-major in `linv`, row by row: L⁻¹[i, :] = (e_i − Σ_{k<i} L[i, k] L⁻¹[k, :]) / L[i, i].
        let li = self.linv.as_mut_slice();
        li.fill(0.0);
        for i in 0..n {
            let (prev, rest) = li.split_at_mut(i * n);
            let row = &mut rest[..n];
            row[i] = 1.0;
            for k in 0..i {
                let c = l[i * n + k];
                for (x, &y) in row[..=k].iter_mut().zip(&prev[k * n..k * n + k + 1]) {
                    *x -= c * y;
                }
            }
            let inv_d = 1.0 / l[i * n + i];
            for x in row[..=i].iter_mut() {
                *x *= inv_d;
            }
        }
        // H⁻¹ = L⁻ᵀ L⁻¹ = Σ_k L⁻¹[k, :]ᵀ L⁻¹[k, :] (row k has k + 1 leading entries), column by column.
        let hi = self.hinv.as_mut_slice();
        hi.fill(0.0);
        for k in 0..n {
            let rk = &li[k * n..k * n + k + 1];
            for (c, &v) in rk.iter().enumerate() {
                for (x, &y) in hi[c * n..c * n + k + 1].iter_mut().zip(rk) {
                    *x += v * y;
                }
            }
        }
        Ok(())
    }
}

impl SdcSystem for FreeFloatingArm {
    fn state_dim(&self) -> usize {
        2 * self.n
    }
    fn input_dim(&self) -> usize {
        self.n
    }
    fn output_dim(&self) -> usize {
        6
    }
    fn evaluate(&mut self, x: &DVector<f64>, out: &mut SdcMatrices) -> Result<(), SdreError> {
        let n = self.n;
        for i in 0..n {
            self.q[i] = x[i];
            self.qd[i] = x[n + i];
        }
        let xnorm2 = x.norm_squared();
        let use_pinv = matches!(self.factorization,
            ArmFactorization::PseudoInverse { min_norm } if xnorm2 >= min_norm * min_norm);
        // eq. 19 needs c*; the Coriolis factorization only H*, J_bm and C*
        let terms = if use_pinv {
            reduced_coriolis_recursive
        } else {
            reduced_sdc_terms
        };
        terms(
            &self.model,
            &mut self.data,
            &self.base_pose,
            &self.q,
            &self.qd,
        )
        .map_err(|e| SdreError::Dynamics(e.to_string()))?;
        self.invert_h()?;
        out.a.as_mut_slice().fill(0.0);
        out.b.as_mut_slice().fill(0.0);
        for i in 0..n {
            out.a[(i, n + i)] = 1.0;
        }
        if use_pinv {
            // eq. 19: A = A₀ − [0; H*⁻¹c*] Xᵀ/‖X‖²
            self.w.gemv(1.0, &self.hinv, &self.data.ff.c_star, 0.0);
            for j in 0..2 * n {
                let xj = x[j] / xnorm2;
                for i in 0..n {
                    out.a[(n + i, j)] -= self.w[i] * xj;
                }
            }
        } else {
            // A₂₂ = −H*⁻¹C*
            // (faer's sequential matmul on a sub-view: nalgebra's gemm on a view allocates)
            faer::linalg::matmul::matmul(
                crate::util::fview_mut(&mut out.a).submatrix_mut(n, n, n, n),
                faer::Accum::Replace,
                crate::util::fview(&self.hinv),
                crate::util::fview(&self.data.c_star_matrix),
                -1.0,
                faer::Par::Seq,
            );
        }
        // B = [0; H*⁻¹], C = [0, J_bm] (paper eq. 11), column by column (both column-major)
        let b = out.b.as_mut_slice();
        for (j, hj) in self.hinv.as_slice().chunks_exact(n).enumerate() {
            b[j * 2 * n + n..(j + 1) * 2 * n].copy_from_slice(hj);
        }
        let c = out.c.as_mut_slice();
        c[..6 * n].fill(0.0);
        c[6 * n..12 * n].copy_from_slice(self.data.ff.j_bm.as_slice());
        Ok(())
    }
}

/// Inner product of two equal-length slices.
#[inline]
fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}
