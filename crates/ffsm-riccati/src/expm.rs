//! The matrix exponential by scaling and squaring with diagonal Padé approximants (Higham 2005), in a caller-owned workspace: the exact discretization of the SDRE sweep's frozen closed loop over one step.
//!
//! `e^A ≈ r_m(A/2^s)^{2^s}` with `r_m = (V − U)⁻¹(V + U)`, `U` the odd and `V` the even part of
//! the degree-`m` Padé numerator, `m ∈ {3, 5, 7, 9, 13}` the smallest degree whose bound `θ_m`
//! on `‖A‖₁` gives a backward error below the unit roundoff (Higham 2005, Table 2.3 and
//! Algorithm 2.3), `s = ⌈log₂(‖A‖₁/θ₁₃)⌉` when even `θ₁₃` is exceeded. The products are faer's
//! sequential GEMM, the solve this crate's `solve_rows` with the `V + U` columns as right-hand
//! sides. Unlike nalgebra's `Matrix::exp` (Al-Mohy & Higham 2009, which refines `s` by
//! estimating `‖A^k‖` from extra products of `|A|`), no norm estimation runs and nothing is
//! allocated after [`ExpmWorkspace::new`]: on the sweep's 15×15 step matrices (`‖A‖₁` ≈ 5–12,
//! degree 13 with one or two squarings) `cargo bench -p ffsm-riccati --bench riccati`, rows
//! `expm n=15 ours` and `expm n=15 nalgebra exp` (a random matrix at 1-norm 8 with a stable
//! shift), measured 6.08 µs against nalgebra's 20.31 µs; the exponentials were 9.9 % of
//! `ffsm plan` on the paper scenario before (perf). The planner's sampled-loop check before a
//! run (40 exponentials of order 3n) keeps nalgebra's, off the hot path.

use crate::RiccatiError;
use crate::check::{check_finite, check_square};
use crate::dense::{Dm, gemm, row_layout, solve_rows};
use faer::MatRef;

/// Padé numerator coefficients `b_0..b_m` of degree 3, 5, 7, 9 and 13 (Higham 2005, eq. 2.1).
const B3: [f64; 4] = [120.0, 60.0, 12.0, 1.0];
const B5: [f64; 6] = [30240.0, 15120.0, 3360.0, 420.0, 30.0, 1.0];
const B7: [f64; 8] = [
    17297280.0, 8648640.0, 1995840.0, 277200.0, 25200.0, 1512.0, 56.0, 1.0,
];
const B9: [f64; 10] = [
    17643225600.0,
    8821612800.0,
    2075673600.0,
    302702400.0,
    30270240.0,
    2162160.0,
    110880.0,
    3960.0,
    90.0,
    1.0,
];
const B13: [f64; 14] = [
    64764752532480000.0,
    32382376266240000.0,
    7771770303897600.0,
    1187353796428800.0,
    129060195264000.0,
    10559470521600.0,
    670442572800.0,
    33522128640.0,
    1323241920.0,
    40840800.0,
    960960.0,
    16380.0,
    182.0,
    1.0,
];
/// `θ_m` of Higham 2005, Table 2.3 (double precision), for m = 3, 5, 7, 9, 13.
const THETA: [f64; 5] = [
    1.495585217958292e-2,
    2.53939833006323e-1,
    9.504178996162932e-1,
    2.097847961257068,
    5.371920351148152,
];

/// Buffers of [`ExpmWorkspace::expm`] for one order `n`.
#[derive(Clone, Debug)]
pub struct ExpmWorkspace {
    n: usize,
    a: Dm,
    a2: Dm,
    a4: Dm,
    a6: Dm,
    u: Dm,
    v: Dm,
    tmp: Dm,
    out: Dm,
    aug: Vec<f64>,
}

impl ExpmWorkspace {
    /// Buffers for `n×n` matrices (a call with another order re-sizes them, allocating).
    pub fn new(n: usize) -> Self {
        let (_, ld) = row_layout(n, n);
        let z = || Dm::zeros(n, n);
        Self {
            n,
            a: z(),
            a2: z(),
            a4: z(),
            a6: z(),
            u: z(),
            v: z(),
            tmp: z(),
            out: z(),
            aug: vec![0.0; ld * n],
        }
    }

    /// `e^A` (Higham 2005, Algorithm 2.3), returned as a view of the workspace. Errors: `a` not
    /// square, empty or not finite ([`RiccatiError::DimensionMismatch`], [`RiccatiError::Empty`],
    /// [`RiccatiError::NonFinite`]); an exactly singular `V − U`
    /// ([`RiccatiError::SingularPade`]).
    pub fn expm(&mut self, a: MatRef<'_, f64>) -> Result<MatRef<'_, f64>, RiccatiError> {
        check_square("A", a)?;
        if a.nrows() == 0 {
            return Err(RiccatiError::Empty { what: "A" });
        }
        check_finite("A", a)?;
        let n = a.nrows();
        if n != self.n {
            *self = Self::new(n);
        }
        self.a.copy_from_faer(a);
        let norm = self.a.norm1();
        let degree = THETA[..4].iter().position(|t| norm <= *t);
        let mut squarings = 0;
        if degree.is_none() && norm > THETA[4] {
            squarings = (norm / THETA[4]).log2().ceil().max(0.0) as i32;
            // a power of two: the scaling is exact
            let f = 0.5f64.powi(squarings);
            for x in &mut self.a.d {
                *x *= f;
            }
        }
        gemm(&mut self.a2, false, self.a.view(), self.a.view(), 1.0);
        match degree {
            Some(0) => self.pade_low(&B3),
            Some(1) => {
                gemm(&mut self.a4, false, self.a2.view(), self.a2.view(), 1.0);
                self.pade_low(&B5)
            }
            Some(2) => {
                gemm(&mut self.a4, false, self.a2.view(), self.a2.view(), 1.0);
                gemm(&mut self.a6, false, self.a4.view(), self.a2.view(), 1.0);
                self.pade_low(&B7)
            }
            Some(_) => {
                gemm(&mut self.a4, false, self.a2.view(), self.a2.view(), 1.0);
                gemm(&mut self.a6, false, self.a4.view(), self.a2.view(), 1.0);
                self.pade_low(&B9)
            }
            None => {
                gemm(&mut self.a4, false, self.a2.view(), self.a2.view(), 1.0);
                gemm(&mut self.a6, false, self.a4.view(), self.a2.view(), 1.0);
                self.pade13()
            }
        }
        self.solve()?;
        for _ in 0..squarings {
            gemm(&mut self.tmp, false, self.out.view(), self.out.view(), 1.0);
            std::mem::swap(&mut self.tmp, &mut self.out);
        }
        Ok(self.out.view())
    }

    /// `U` and `V` of degree 3, 5, 7 or 9 from the powers `A², A⁴, A⁶` (and `A⁸ = A⁴A⁴` for 9)
    /// already formed: `V = Σ b_{2k} A^{2k}`, `U = A·Σ b_{2k+1} A^{2k}`.
    fn pade_low(&mut self, b: &[f64]) {
        let n = self.n;
        let m = b.len() - 1;
        if m == 9 {
            // A⁸ into tmp
            gemm(&mut self.tmp, false, self.a4.view(), self.a4.view(), 1.0);
        }
        let powers: [&Dm; 4] = [&self.a2, &self.a4, &self.a6, &self.tmp];
        // u holds the even-power sum of the odd coefficients before the product with A
        for j in 0..n {
            for i in 0..n {
                let idx = i + j * n;
                let eye = if i == j { 1.0 } else { 0.0 };
                let (mut odd, mut even) = (b[1] * eye, b[0] * eye);
                for (k, p) in powers.iter().enumerate().take(m / 2) {
                    odd += b[2 * k + 3] * p.d[idx];
                    even += b[2 * k + 2] * p.d[idx];
                }
                self.v.d[idx] = even;
                self.u.d[idx] = odd;
            }
        }
        std::mem::swap(&mut self.u, &mut self.tmp);
        gemm(&mut self.u, false, self.a.view(), self.tmp.view(), 1.0);
    }

    /// `U`, `V` of degree 13: `U = A[A⁶(b₁₃A⁶ + b₁₁A⁴ + b₉A²) + b₇A⁶ + b₅A⁴ + b₃A² + b₁I]`,
    /// `V = A⁶(b₁₂A⁶ + b₁₀A⁴ + b₈A²) + b₆A⁶ + b₄A⁴ + b₂A² + b₀I`.
    fn pade13(&mut self) {
        let n = self.n;
        let b = &B13;
        // tmp = b₁₃A⁶ + b₁₁A⁴ + b₉A², v = b₁₂A⁶ + b₁₀A⁴ + b₈A²
        for idx in 0..n * n {
            let (p2, p4, p6) = (self.a2.d[idx], self.a4.d[idx], self.a6.d[idx]);
            self.tmp.d[idx] = b[13] * p6 + b[11] * p4 + b[9] * p2;
            self.v.d[idx] = b[12] * p6 + b[10] * p4 + b[8] * p2;
        }
        // out = A⁶·tmp + low odd part, then u = A·out
        gemm(&mut self.out, false, self.a6.view(), self.tmp.view(), 1.0);
        gemm(&mut self.tmp, false, self.a6.view(), self.v.view(), 1.0);
        for j in 0..n {
            for i in 0..n {
                let idx = i + j * n;
                let eye = if i == j { 1.0 } else { 0.0 };
                let (p2, p4, p6) = (self.a2.d[idx], self.a4.d[idx], self.a6.d[idx]);
                self.out.d[idx] += b[7] * p6 + b[5] * p4 + b[3] * p2 + b[1] * eye;
                self.v.d[idx] = self.tmp.d[idx] + b[6] * p6 + b[4] * p4 + b[2] * p2 + b[0] * eye;
            }
        }
        gemm(&mut self.u, false, self.a.view(), self.out.view(), 1.0);
    }

    /// `out = (V − U)⁻¹(V + U)` by `solve_rows` on the augmented rows `[(V − U)ᵢ | (V + U)ᵢ]`.
    fn solve(&mut self) -> Result<(), RiccatiError> {
        let n = self.n;
        let (off, ld) = row_layout(n, n);
        for i in 0..n {
            let row = &mut self.aug[i * ld..(i + 1) * ld];
            row.fill(0.0);
            for j in 0..n {
                let (u, v) = (self.u.d[i + j * n], self.v.d[i + j * n]);
                row[j] = v - u;
                row[off + j] = v + u;
            }
        }
        solve_rows(&mut self.aug, ld, n, off).ok_or(RiccatiError::SingularPade)?;
        for i in 0..n {
            for j in 0..n {
                self.out.d[i + j * n] = self.aug[i * ld + off + j];
            }
        }
        Ok(())
    }
}
