//! `ffsm.care` and `ffsm.lyapunov`: ffsm-riccati's dense solvers on numpy matrices.

use crate::arrays::{faer_matrix, from_faer};
use crate::errors::OrRaise;
use ffsm_riccati::{CareMethod, CareOptions};
use numpy::PyArray2;
use pyo3::prelude::*;

/// A stabilizing CARE solution with its diagnostics.
#[pyclass(frozen, module = "ffsm")]
pub struct CareResult {
    sol: ffsm_riccati::CareSolution,
}

#[pymethods]
impl CareResult {
    /// The stabilizing solution X (n×n, exactly symmetric).
    #[getter]
    fn x<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        from_faer(py, self.sol.x.as_ref())
    }
    /// ‖AᵀX + XA − XGX + Q‖₁ / (‖Q‖₁ + ‖AᵀX + XA‖₁ + ‖XGX‖₁), G = B R⁻¹ Bᵀ.
    #[getter]
    fn relative_residual(&self) -> f64 {
        self.sol.relative_residual
    }
    /// max Re λ(A − B R⁻¹ Bᵀ X), negative for a stabilizing X.
    #[getter]
    fn closed_loop_max_real(&self) -> f64 {
        self.sol.closed_loop_max_real
    }
    /// Reciprocal 1-norm condition number of the stable-subspace basis' U11 block.
    #[getter]
    fn condition_estimate(&self) -> f64 {
        self.sol.condition_estimate
    }
    /// Newton–Kleinman refinement steps taken.
    #[getter]
    fn refinement_steps(&self) -> usize {
        self.sol.refinement_steps
    }
    /// The method that produced X: "sda" (structure-preserving doubling) or "schur" (the
    /// ordered real Schur form of the Hamiltonian, the fallback).
    #[getter]
    fn method(&self) -> &'static str {
        match self.sol.method {
            CareMethod::Sda => "sda",
            CareMethod::Schur => "schur",
            CareMethod::NewtonFromGuess => "newton_from_guess",
        }
    }
    fn __repr__(&self) -> String {
        format!(
            "CareResult(n={}, method={:?}, relative_residual={:e}, closed_loop_max_real={:e})",
            self.sol.x.nrows(),
            self.method(),
            self.sol.relative_residual,
            self.sol.closed_loop_max_real
        )
    }
}

/// The stabilizing solution of the CARE AᵀX + XA − X B R⁻¹ Bᵀ X + Q = 0 (A n×n, B n×m, Q n×n
/// symmetric positive semi-definite, R m×m symmetric positive definite), by ffsm-riccati's
/// default (SDA with the Schur method as the checked fallback). Raises RiccatiError on wrong
/// shapes, non-finite entries or when no stabilizing solution exists.
#[pyfunction]
pub fn care(
    a: &Bound<'_, PyAny>,
    b: &Bound<'_, PyAny>,
    q: &Bound<'_, PyAny>,
    r: &Bound<'_, PyAny>,
) -> PyResult<CareResult> {
    let (a, b) = (faer_matrix(a, "a")?, faer_matrix(b, "b")?);
    let (q, r) = (faer_matrix(q, "q")?, faer_matrix(r, "r")?);
    let sol = ffsm_riccati::care(
        a.as_ref(),
        b.as_ref(),
        q.as_ref(),
        r.as_ref(),
        &CareOptions::default(),
    )
    .or_raise()?;
    Ok(CareResult { sol })
}

/// The solution X of the Lyapunov equation AᵀX + XA + Q = 0 (Bartels–Stewart). Raises
/// RiccatiError on wrong shapes, non-finite entries or a singular equation.
#[pyfunction]
pub fn lyapunov<'py>(
    py: Python<'py>,
    a: &Bound<'py, PyAny>,
    q: &Bound<'py, PyAny>,
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let (a, q) = (faer_matrix(a, "a")?, faer_matrix(q, "q")?);
    let x = ffsm_riccati::lyapunov(a.as_ref(), q.as_ref()).or_raise()?;
    Ok(from_faer(py, x.as_ref()))
}
