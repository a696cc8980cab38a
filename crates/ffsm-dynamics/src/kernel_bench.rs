//! Benchmark access to the crate's private dense kernels (not a public API): the Cholesky factor-and-solve of H* that `reduced_forward_dynamics` uses, for the `kernel ...` rows of `cargo bench -p ffsm-dynamics --bench dynamics` beside nalgebra's.

use nalgebra::{DMatrix, DVector};

/// `linalg::cholesky_into` then `linalg::cholesky_solve`: x = A⁻¹ b into `b`, with `l` the
/// preallocated factor (no allocation). Returns false when A is not positive definite.
pub fn cholesky_factor_solve(a: &DMatrix<f64>, l: &mut DMatrix<f64>, b: &mut DVector<f64>) -> bool {
    if !crate::linalg::cholesky_into(a, l) {
        return false;
    }
    crate::linalg::cholesky_solve(l, b);
    true
}
