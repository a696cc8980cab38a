//! Cost weights of the SDRE problem: Q (state error), R (input), S (penalised output, the base
//! twist in paper eq. 9-11), and the state-dependent state weight Q + Ŝ(x), Ŝ(x) = C(x)ᵀ S C(x).

use crate::SdreError;
use crate::util::{check_finite, check_shape, check_symmetric, fview, fview_mut, mm};
use nalgebra::DMatrix;

/// Validated weights of the cost ∫ eᵀQe + uᵀRu + yᵀSy dt with y = C(x)x (paper eq. 9-11).
///
/// Q is n×n symmetric positive semidefinite, R m×m symmetric positive definite, S p×p symmetric
/// positive semidefinite (p = 0: no output term). R⁻¹ is kept (computed by Cholesky).
#[derive(Clone, Debug)]
pub struct Weights {
    q: DMatrix<f64>,
    r: DMatrix<f64>,
    r_inv: DMatrix<f64>,
    s: DMatrix<f64>,
}

fn min_eig(m: &DMatrix<f64>) -> f64 {
    if m.nrows() == 0 {
        return 0.0;
    }
    m.clone()
        .symmetric_eigenvalues()
        .iter()
        .copied()
        .fold(f64::INFINITY, f64::min)
}

fn check_psd(what: &'static str, m: &DMatrix<f64>) -> Result<(), SdreError> {
    check_finite(what, m)?;
    check_symmetric(what, m)?;
    let e = min_eig(m);
    let scale = m.amax().max(f64::MIN_POSITIVE);
    if e < -1e-12 * scale * (m.nrows() as f64) {
        return Err(SdreError::NotDefinite {
            what,
            kind: "semidefinite",
            min_eigenvalue: e,
        });
    }
    Ok(())
}

impl Weights {
    /// Validates and stores the weights for n states, m inputs and p penalised outputs.
    /// `s` must be p×p (pass a 0×0 matrix when the system has no penalised output).
    pub fn new(
        n: usize,
        m: usize,
        p: usize,
        q: DMatrix<f64>,
        r: DMatrix<f64>,
        s: DMatrix<f64>,
    ) -> Result<Self, SdreError> {
        check_shape("Q", &q, n, n)?;
        check_shape("R", &r, m, m)?;
        check_shape("S", &s, p, p)?;
        check_psd("Q", &q)?;
        check_psd("S", &s)?;
        let r_inv = Self::invert_r(&r)?;
        Ok(Self { q, r, r_inv, s })
    }

    fn invert_r(r: &DMatrix<f64>) -> Result<DMatrix<f64>, SdreError> {
        check_finite("R", r)?;
        check_symmetric("R", r)?;
        let chol = r.clone().cholesky().ok_or_else(|| SdreError::NotDefinite {
            what: "R",
            kind: "definite",
            min_eigenvalue: min_eig(r),
        })?;
        let mut inv = chol.inverse();
        crate::util::symmetrize(&mut inv);
        Ok(inv)
    }

    /// Replaces R (paper eq. 30 adapts it between planning iterations). Same checks as `new`.
    pub fn set_r(&mut self, r: DMatrix<f64>) -> Result<(), SdreError> {
        check_shape("R", &r, self.r.nrows(), self.r.ncols())?;
        self.r_inv = Self::invert_r(&r)?;
        self.r = r;
        Ok(())
    }

    /// Replaces Q. Same checks as `new`.
    pub fn set_q(&mut self, q: DMatrix<f64>) -> Result<(), SdreError> {
        check_shape("Q", &q, self.q.nrows(), self.q.ncols())?;
        check_psd("Q", &q)?;
        self.q = q;
        Ok(())
    }

    /// Replaces S (paper eq. 29 adapts it). Same checks as `new`.
    pub fn set_s(&mut self, s: DMatrix<f64>) -> Result<(), SdreError> {
        check_shape("S", &s, self.s.nrows(), self.s.ncols())?;
        check_psd("S", &s)?;
        self.s = s;
        Ok(())
    }

    /// Q.
    pub fn q(&self) -> &DMatrix<f64> {
        &self.q
    }
    /// R.
    pub fn r(&self) -> &DMatrix<f64> {
        &self.r
    }
    /// R⁻¹.
    pub fn r_inv(&self) -> &DMatrix<f64> {
        &self.r_inv
    }
    /// S.
    pub fn s(&self) -> &DMatrix<f64> {
        &self.s
    }
    /// Number of states.
    pub fn state_dim(&self) -> usize {
        self.q.nrows()
    }
    /// Number of inputs.
    pub fn input_dim(&self) -> usize {
        self.r.nrows()
    }
    /// Number of penalised outputs.
    pub fn output_dim(&self) -> usize {
        self.s.nrows()
    }

    /// Ŝ(x) = C(x)ᵀ S C(x) (paper eq. 11; for the arm C = [0, J_bm] gives
    /// blockdiag(0, J_bmᵀ S J_bm)) into `out` (n×n), using `tmp` (p×n) as scratch. No allocation.
    ///
    /// The products run over C's columns from its first to its last non-zero one (exactly zero
    /// columns give zero rows and columns of Ŝ): the arm's C = [0, J_bm] costs a quarter.
    pub fn output_weight_into(
        &self,
        c: &DMatrix<f64>,
        out: &mut DMatrix<f64>,
        tmp: &mut DMatrix<f64>,
    ) {
        out.as_mut_slice().fill(0.0);
        let p = c.nrows();
        if self.s.nrows() == 0 || p == 0 {
            return;
        }
        let cs = c.as_slice();
        let nonzero = |j: &usize| cs[j * p..(j + 1) * p].iter().any(|&v| v != 0.0);
        let Some(lo) = (0..c.ncols()).find(nonzero) else {
            return;
        };
        let hi = (lo..c.ncols()).rev().find(nonzero).unwrap_or(lo) + 1;
        let w = hi - lo;
        let cv = fview(c).subcols(lo, w);
        faer::linalg::matmul::matmul(
            fview_mut(tmp).subcols_mut(lo, w),
            faer::Accum::Replace,
            fview(&self.s),
            cv,
            1.0,
            faer::Par::Seq,
        );
        faer::linalg::matmul::matmul(
            fview_mut(out).submatrix_mut(lo, lo, w, w),
            faer::Accum::Replace,
            cv.transpose(),
            fview(tmp).subcols(lo, w),
            1.0,
            faer::Par::Seq,
        );
        crate::util::symmetrize(out);
    }
}

/// Scratch for the state weight Q + Ŝ(x) and the input coupling G = B R⁻¹ Bᵀ.
#[derive(Clone, Debug)]
pub(crate) struct WeightScratch {
    pub(crate) s_hat: DMatrix<f64>,
    pub(crate) sc: DMatrix<f64>,
    pub(crate) rb: DMatrix<f64>,
}

impl WeightScratch {
    pub(crate) fn new(n: usize, m: usize, p: usize) -> Self {
        Self {
            s_hat: DMatrix::zeros(n, n),
            sc: DMatrix::zeros(p, n),
            rb: DMatrix::zeros(m, n),
        }
    }
}

/// `g = B R⁻¹ Bᵀ` (symmetrised), with `rb` (m×n) as scratch.
pub(crate) fn coupling_into(
    b: &DMatrix<f64>,
    r_inv: &DMatrix<f64>,
    g: &mut DMatrix<f64>,
    rb: &mut DMatrix<f64>,
) {
    mm(rb, 1.0, r_inv, false, b, true, false); // R⁻¹ Bᵀ
    mm(g, 1.0, b, false, rb, false, false);
    crate::util::symmetrize(g);
}

/// `h = B₁ R⁻¹ B₂ᵀ + B₂ R⁻¹ B₁ᵀ`, with `rb` (m×n) as scratch.
pub(crate) fn cross_coupling_into(
    b1: &DMatrix<f64>,
    b2: &DMatrix<f64>,
    r_inv: &DMatrix<f64>,
    h: &mut DMatrix<f64>,
    rb: &mut DMatrix<f64>,
) {
    mm(rb, 1.0, r_inv, false, b2, true, false); // R⁻¹ B₂ᵀ
    mm(h, 1.0, b1, false, rb, false, false);
    let n = h.nrows();
    for j in 0..n {
        for i in 0..=j {
            let v = h[(i, j)] + h[(j, i)];
            h[(i, j)] = v;
            h[(j, i)] = v;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::Weights;
    use nalgebra::DMatrix;

    #[test]
    fn output_weight_equals_the_dense_product_with_zero_columns() {
        let (n, p) = (9, 4);
        let s = DMatrix::from_fn(p, p, |i, j| {
            (if i == j { 3.0 } else { 0.0 }) + 0.2 * ((i + j) as f64).cos()
        });
        let w = Weights::new(
            n,
            1,
            p,
            DMatrix::identity(n, n),
            DMatrix::identity(1, 1),
            s.clone(),
        )
        .unwrap();
        let (mut out, mut tmp) = (DMatrix::from_element(n, n, 7.0), DMatrix::zeros(p, n));
        // zero columns before, inside and after the support, and none at all
        for zero in [vec![0, 1, 4, 8], vec![3], vec![], (0..n).collect()] {
            let c = DMatrix::from_fn(p, n, |i, j| {
                if zero.contains(&j) {
                    0.0
                } else {
                    ((i * n + j) as f64 * 0.7).sin()
                }
            });
            w.output_weight_into(&c, &mut out, &mut tmp);
            let dense = c.transpose() * &s * &c;
            assert!(
                (&out - &dense).amax() <= 1e-14 * dense.amax().max(1.0),
                "{zero:?}"
            );
        }
    }
}
