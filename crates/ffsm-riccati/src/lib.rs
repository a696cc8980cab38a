//! Dense continuous-time algebraic Riccati (CARE), Lyapunov and Sylvester solvers on faer, and the matrix exponential their SDRE users step with.
//!
//! Self-contained: depends on no robotics crate. All kernels are sequential (`faer::Par::Seq`)
//! and written for small dense problems (n ≈ 1..200), where thread hand-off would dominate.
//!
//! * [`care`]: stabilizing solution of `AᵀX + XA − XBR⁻¹BᵀX + Q = 0` by the structure-preserving
//!   doubling algorithm (SDA, Chu, Fan & Lin 2005) on n×n matrices, with the ordered real Schur
//!   method on the Hamiltonian (Laub 1979) as automatic fallback ([`CareAlgorithm`]), after scaling
//!   and symplectic balancing, with optional Newton–Kleinman refinement and Benner–Byers exact
//!   line search.
//! * [`care_warm`]: Newton–Kleinman from a stabilizing initial guess (SDRE steps); each step's
//!   Lyapunov equation by the squared Smith iteration (Smith 1968), no Schur form needed.
//! * Two tiers, in the faer manner: [`care`] and [`care_warm`] allocate their result and
//!   workspace; their cores [`care_in_place`] and [`care_warm_in_place`] write `X` into the
//!   caller's matrix with a caller-owned [`CareWorkspace`] (sized once per `(n, m)`) and return a
//!   [`CareInfo`]. The crate keeps no hidden per-thread state.
//! * [`lyapunov`], [`sylvester`], [`LyapunovFactor`]: Bartels–Stewart on the real Schur form;
//!   [`LyapunovFactor::prepare_column_systems`] prepares the symmetric kernel once per Schur form
//!   for many solves, also in the Schur coordinates ([`LyapunovFactor::solve_schur_symmetric`]),
//!   the Taylor SDRE's step.
//! * [`ExpmWorkspace`]: the matrix exponential by scaling and squaring with Padé approximants
//!   (Higham 2005) in a held workspace, which the SDRE sweep uses to step its frozen closed loop.
//!
//! The real Schur form, its reordering and the quasi-triangular Sylvester kernel are this
//! crate's own (Householder Hessenberg reduction, Francis double-shift QR, Bai–Demmel block
//! swaps), since faer keeps its own private.
//!
//! ```
//! use faer::mat;
//! use ffsm_riccati::{care, lyapunov, CareOptions};
//!
//! // Double integrator, Q = I, R = 1: X = [[√3, 1], [1, √3]].
//! let a = mat![[0.0, 1.0], [0.0, 0.0]];
//! let b = mat![[0.0], [1.0]];
//! let q = mat![[1.0, 0.0], [0.0, 1.0]];
//! let r = mat![[1.0]];
//! let sol = care(a.as_ref(), b.as_ref(), q.as_ref(), r.as_ref(), &CareOptions::default()).unwrap();
//! approx::assert_relative_eq!(sol.x[(0, 0)], 3f64.sqrt(), max_relative = 1e-13);
//! approx::assert_relative_eq!(sol.x[(0, 1)], 1.0, max_relative = 1e-13);
//! assert!(sol.relative_residual < 1e-14);
//! assert!(sol.closed_loop_max_real < 0.0);
//!
//! // Lyapunov AᵀX + XA + Q = 0 with A = −I: X = Q/2.
//! let a = mat![[-1.0, 0.0], [0.0, -1.0]];
//! let x = lyapunov(a.as_ref(), q.as_ref()).unwrap();
//! approx::assert_relative_eq!(x[(0, 0)], 0.5, max_relative = 1e-15);
//! ```

// `!(x > t)` is used on purpose throughout: it is true for NaN, so a NaN refuses instead of
// passing a threshold test.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

mod care;
mod check;
mod dense;
mod expm;
#[doc(hidden)]
pub mod kernel_bench;
mod schur;
mod sda;
mod smith;
mod sylv;
mod symlyap;

pub use care::{
    CareAlgorithm, CareInfo, CareMethod, CareOptions, CareSolution, CareWorkspace, care,
    care_in_place, care_relative_residual, care_warm, care_warm_in_place,
};
pub use expm::ExpmWorkspace;
pub use sylv::{LyapunovFactor, LyapunovWorkspace, lyapunov, sylvester};

/// Errors of the Riccati, Lyapunov and Sylvester solvers.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum RiccatiError {
    /// A matrix has the wrong shape.
    #[error("dimension mismatch for {what}: expected {expected:?}, got {got:?}")]
    DimensionMismatch {
        /// Which argument.
        what: &'static str,
        /// Expected `(rows, cols)`.
        expected: (usize, usize),
        /// Actual `(rows, cols)`.
        got: (usize, usize),
    },
    /// An empty (0×0) problem was given.
    #[error("{what} is empty (order 0)")]
    Empty {
        /// Which argument.
        what: &'static str,
    },
    /// A NaN or infinite entry.
    #[error("{what}[{row}, {col}] is not finite ({value})")]
    NonFinite {
        /// Which argument.
        what: &'static str,
        /// Row of the entry.
        row: usize,
        /// Column of the entry.
        col: usize,
        /// The offending value.
        value: f64,
    },
    /// A matrix that must be symmetric is not (beyond `100·eps·max|entry|`).
    #[error(
        "{what} is not symmetric: |{what}[{row},{col}] − {what}[{col},{row}]| = {difference:e}"
    )]
    NotSymmetric {
        /// Which argument.
        what: &'static str,
        /// Row of the first offending pair.
        row: usize,
        /// Column of the first offending pair.
        col: usize,
        /// Absolute difference of the pair.
        difference: f64,
    },
    /// `R` is not (numerically) symmetric positive definite: its Cholesky factorization failed.
    #[error("R is not symmetric positive definite: Cholesky pivot {index} is {pivot:e}")]
    RNotPositiveDefinite {
        /// Index of the failing pivot.
        index: usize,
        /// Value of the pivot (≤ the threshold `m·eps·max diag R`).
        pivot: f64,
    },
    /// The Hamiltonian has eigenvalues on or too near the imaginary axis, so the splitting into
    /// n stable and n unstable eigenvalues is not numerically defined (an uncontrollable or
    /// unobservable mode on the imaginary axis).
    #[error(
        "Hamiltonian eigenvalues on or near the imaginary axis: min |Re λ| = {min_abs_real:e} \
         (threshold {threshold:e}), {stable} of {n} required stable eigenvalues found"
    )]
    ImaginaryAxisEigenvalues {
        /// Smallest `|Re λ|` over the Hamiltonian's eigenvalues (scaled problem).
        min_abs_real: f64,
        /// The threshold `imag_axis_tol·‖H‖₁`.
        threshold: f64,
        /// Count of eigenvalues with negative real part.
        stable: usize,
        /// Required count (the state dimension).
        n: usize,
    },
    /// No stabilizing solution: the stable invariant subspace has a numerically singular `U11`
    /// (typically `(A, B)` not stabilizable), or the computed X does not stabilize `A − GX`.
    #[error("no stabilizing solution: {reason}")]
    NoStabilizingSolution {
        /// What was observed.
        reason: String,
    },
    /// `U11` of the stable invariant subspace basis is too ill-conditioned.
    #[error("U11 is ill-conditioned: rcond₁ = {rcond:e} < {threshold:e}")]
    IllConditionedU11 {
        /// Reciprocal 1-norm condition number of `U11`.
        rcond: f64,
        /// The threshold `CareOptions::min_rcond`.
        threshold: f64,
    },
    /// The Francis QR iteration did not converge.
    #[error("real Schur QR iteration did not converge (order {size}, at index {index})")]
    SchurNoConvergence {
        /// Matrix order.
        size: usize,
        /// Index of the unconverged eigenvalue.
        index: usize,
    },
    /// A Schur block swap was rejected as numerically unstable (eigenvalues too close).
    #[error("Schur reordering failed at diagonal position {position}: swap rejected as unstable")]
    ReorderFailed {
        /// Diagonal position of the block being moved.
        position: usize,
    },
    /// The Sylvester/Lyapunov operator is (numerically) singular: `λ_i(A) + λ_j(B) ≈ 0`.
    #[error("singular Sylvester/Lyapunov equation: λ_i + λ_j ≈ 0 at Schur block ({row}, {col})")]
    SingularSylvester {
        /// Row-block position in the Schur form.
        row: usize,
        /// Column-block position in the Schur form.
        col: usize,
    },
    /// The initial guess of [`care_warm`] does not stabilize `A − BR⁻¹BᵀX0`.
    #[error("initial guess is not stabilizing: max Re λ(A − BR⁻¹BᵀX0) = {closed_loop_max_real:e}")]
    InitialGuessNotStabilizing {
        /// Spectral abscissa of the closed loop with the guess.
        closed_loop_max_real: f64,
    },
    /// The structure-preserving doubling algorithm failed or its result was not accepted (only
    /// returned for [`CareAlgorithm::Sda`]; [`CareAlgorithm::Auto`] falls back to the Schur method).
    #[error("SDA failed: {reason}")]
    SdaFailed {
        /// What was observed.
        reason: String,
    },
    /// Newton–Kleinman did not reach the acceptance tolerance.
    #[error(
        "Newton–Kleinman did not converge: relative residual {relative_residual:e} after {steps} steps"
    )]
    NewtonNoConvergence {
        /// Steps taken.
        steps: usize,
        /// Final relative residual.
        relative_residual: f64,
    },
    /// The denominator `V − U` of the matrix exponential's Padé approximant is exactly singular
    /// (an exactly zero pivot; not expected for the degrees and bounds of Higham 2005).
    #[error("matrix exponential: the Padé denominator V − U is singular")]
    SingularPade,
}
