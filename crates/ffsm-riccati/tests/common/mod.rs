//! Shared test helpers: a seeded generator, random matrices, the FFSM-like SDRE problem and its
//! closed-form solution.
#![allow(dead_code)]

use faer::linalg::solvers::DenseSolveCore;
use faer::{Mat, MatRef};

/// SplitMix64: small deterministic generator for test matrices.
pub struct Rng(pub u64);

impl Rng {
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    /// Uniform in [-1, 1).
    pub fn uniform(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
    }
    pub fn mat(&mut self, r: usize, c: usize) -> Mat<f64> {
        Mat::from_fn(r, c, |_, _| self.uniform())
    }
}

pub fn from_rows(rows: &[&[f64]]) -> Mat<f64> {
    Mat::from_fn(rows.len(), rows[0].len(), |i, j| rows[i][j])
}

pub fn eye(n: usize) -> Mat<f64> {
    Mat::from_fn(n, n, |i, j| if i == j { 1.0 } else { 0.0 })
}

pub fn diag(d: &[f64]) -> Mat<f64> {
    Mat::from_fn(d.len(), d.len(), |i, j| if i == j { d[i] } else { 0.0 })
}

/// Random orthogonal matrix: Q factor of a seeded random matrix (modified Gram–Schmidt, twice).
pub fn random_orthogonal(n: usize, rng: &mut Rng) -> Mat<f64> {
    let mut q = rng.mat(n, n);
    for _pass in 0..2 {
        for j in 0..n {
            for k in 0..j {
                let d: f64 = (0..n).map(|i| q[(i, j)] * q[(i, k)]).sum();
                for i in 0..n {
                    q[(i, j)] -= d * q[(i, k)];
                }
            }
            let nrm: f64 = (0..n).map(|i| q[(i, j)] * q[(i, j)]).sum::<f64>().sqrt();
            for i in 0..n {
                q[(i, j)] /= nrm;
            }
        }
    }
    q
}

/// Max-abs-entry relative difference `max|x − y| / max|y|`.
pub fn rel_diff(x: MatRef<'_, f64>, y: MatRef<'_, f64>) -> f64 {
    let mut num = 0.0f64;
    let mut den = 0.0f64;
    for j in 0..x.ncols() {
        for i in 0..x.nrows() {
            num = num.max((x[(i, j)] - y[(i, j)]).abs());
            den = den.max(y[(i, j)].abs());
        }
    }
    num / den
}

pub fn is_exactly_symmetric(x: MatRef<'_, f64>) -> bool {
    (0..x.nrows()).all(|i| (0..x.ncols()).all(|j| x[(i, j)] == x[(j, i)]))
}

/// Synthetic H* (7×7, SPD): `V·diag(λ)·Vᵀ`, eigenvalues log-spaced 6.7e2 … 1.15e6 (the spread
/// of the paper arm's H* at q_ini, see tests/ffsm7_care.rs), `V` a fixed seeded random orthogonal matrix.
pub fn synthetic_hstar() -> Mat<f64> {
    let mut rng = Rng(0x5EED_F00D);
    let v = random_orthogonal(7, &mut rng);
    let (lo, hi) = (6.7e2f64, 1.15e6f64);
    let lam: Vec<f64> = (0..7)
        .map(|k| lo * (hi / lo).powf(k as f64 / 6.0))
        .collect();
    &v * diag(&lam) * v.transpose()
}

/// The SDRE problem of the FFSM at one state: A0 = [[0, I],[0, 0]] (2k×2k), B = [0; H*⁻¹],
/// Q = diag(qp·I, qv·I), R = I. Returns (A, B, Q, R).
pub fn ffsm_problem(
    hstar: MatRef<'_, f64>,
    qp: f64,
    qv: f64,
) -> (Mat<f64>, Mat<f64>, Mat<f64>, Mat<f64>) {
    let k = hstar.nrows();
    let n = 2 * k;
    let a = Mat::from_fn(n, n, |i, j| if i < k && j == i + k { 1.0 } else { 0.0 });
    let hinv = hstar.to_owned().partial_piv_lu().inverse();
    let b = Mat::from_fn(n, k, |i, j| if i >= k { hinv[(i - k, j)] } else { 0.0 });
    let q = Mat::from_fn(n, n, |i, j| {
        if i != j {
            0.0
        } else if i < k {
            qp
        } else {
            qv
        }
    });
    (a, b, q, eye(k))
}

/// Closed-form stabilizing solution of [`ffsm_problem`]: with `H* = V·diag(λ)·Vᵀ` the problem
/// decouples into k scalar double integrators `ẍ = u/λ` with cost `qp x² + qv ẋ² + u²`, whose
/// solution is `x12 = λ√qp`, `x22 = λ√(2·x12 + qv)`, `x11 = x12·x22/λ²`.
pub fn ffsm_closed_form(hstar: MatRef<'_, f64>, qp: f64, qv: f64) -> Mat<f64> {
    let k = hstar.nrows();
    let evd = hstar
        .self_adjoint_eigen(faer::Side::Lower)
        .expect("eigendecomposition");
    let v = evd.U();
    let lam: Vec<f64> = (0..k).map(|i| evd.S().column_vector()[i]).collect();
    let mut xt = Mat::<f64>::zeros(2 * k, 2 * k);
    for (i, &l) in lam.iter().enumerate() {
        let x12 = l * qp.sqrt();
        let x22 = l * (2.0 * x12 + qv).sqrt();
        let x11 = x12 * x22 / (l * l);
        xt[(i, i)] = x11;
        xt[(i, i + k)] = x12;
        xt[(i + k, i)] = x12;
        xt[(i + k, i + k)] = x22;
    }
    let mut w = Mat::<f64>::zeros(2 * k, 2 * k);
    for i in 0..k {
        for j in 0..k {
            w[(i, j)] = v[(i, j)];
            w[(i + k, j + k)] = v[(i, j)];
        }
    }
    &w * xt * w.transpose()
}

/// The CARE's relative residual computed independently of the solver: `R⁻¹` from faer's LU,
/// then `Res = AᵀX + XA − (XB)R⁻¹(XB)ᵀ + Q` by plain triple loops, and
/// `‖Res‖₁ / (‖Q‖₁ + ‖AᵀX + XA‖₁ + ‖XGX‖₁)` (the definition of docs/conventions.md; the solver
/// evaluates it through the Cholesky factor of `R`, with symmetric products and scaling).
pub fn independent_care_residual(
    a: MatRef<'_, f64>,
    b: MatRef<'_, f64>,
    q: MatRef<'_, f64>,
    r: MatRef<'_, f64>,
    x: MatRef<'_, f64>,
) -> f64 {
    let (n, m) = (a.nrows(), b.ncols());
    let rinv = r.to_owned().partial_piv_lu().inverse();
    // C = op(P)·op(S) by the textbook triple loop, `p(i, l)` and `s(l, j)` reading the factors
    fn prod(
        p: impl Fn(usize, usize) -> f64,
        s: impl Fn(usize, usize) -> f64,
        k: usize,
        rows: usize,
        cols: usize,
    ) -> Mat<f64> {
        let mut c = Mat::zeros(rows, cols);
        for j in 0..cols {
            for i in 0..rows {
                let mut acc = 0.0;
                for l in 0..k {
                    acc += p(i, l) * s(l, j);
                }
                c[(i, j)] = acc;
            }
        }
        c
    }
    // XGX = (XB)·R⁻¹·(XB)ᵀ: on the FFSM problem (G = H*⁻² spanning 1e-12..1e-6, X large)
    // X·(G·X) loses about three digits to cancellation, the outer products do not
    let xb = prod(|i, l| x[(i, l)], |l, j| b[(l, j)], n, n, m);
    let xbr = prod(|i, l| xb[(i, l)], |l, j| rinv[(l, j)], m, n, m);
    let xgx = prod(|i, l| xbr[(i, l)], |l, j| xb[(j, l)], m, n, n);
    let xa = prod(|i, l| x[(i, l)], |l, j| a[(l, j)], n, n, n);
    let atx = prod(|i, l| a[(l, i)], |l, j| x[(l, j)], n, n, n);
    let lin = Mat::from_fn(n, n, |i, j| atx[(i, j)] + xa[(i, j)]);
    let res = Mat::from_fn(n, n, |i, j| lin[(i, j)] - xgx[(i, j)] + q[(i, j)]);
    let norm1 = |m: MatRef<'_, f64>| {
        (0..m.ncols())
            .map(|j| (0..m.nrows()).map(|i| m[(i, j)].abs()).sum::<f64>())
            .fold(0.0, f64::max)
    };
    let num = norm1(res.as_ref());
    if num == 0.0 {
        return 0.0;
    }
    num / (norm1(q) + norm1(lin.as_ref()) + norm1(xgx.as_ref()))
}
