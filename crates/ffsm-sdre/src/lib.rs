//! State-dependent Riccati equation (SDRE) control for the free-floating space manipulator:
//! SDC systems, the exact pointwise SDRE, the Taylor-series SDRE of any order (paper eq. 16-24),
//! and the tracking law with an optional costate feed-forward. Theory: docs/theory.md.
//!
//! ```
//! use ffsm_sdre::{LinearSystem, PointwiseOptions, PointwiseSdre, SdreGain, Weights};
//! use nalgebra::{DMatrix, DVector};
//!
//! // Double integrator, Q = I, R = 1: the SDRE is the LQR, K = [[√3, 1], [1, √3]].
//! let a = DMatrix::from_row_slice(2, 2, &[0.0, 1.0, 0.0, 0.0]);
//! let b = DMatrix::from_row_slice(2, 1, &[0.0, 1.0]);
//! let mut sys = LinearSystem::new(a, b, DMatrix::zeros(0, 2)).unwrap();
//! let w = Weights::new(2, 1, 0, DMatrix::identity(2, 2), DMatrix::identity(1, 1),
//!                      DMatrix::zeros(0, 0)).unwrap();
//! let mut ctl = PointwiseSdre::new(&sys, w, PointwiseOptions::default()).unwrap();
//! let mut u = DVector::zeros(1);
//! ctl.regulate(&mut sys, &DVector::from_vec(vec![1.0, 0.0]), &mut u).unwrap();
//! approx::assert_relative_eq!(ctl.riccati()[(0, 0)], 3f64.sqrt(), max_relative = 1e-12);
//! approx::assert_relative_eq!(u[0], -1.0, max_relative = 1e-12); // u = −R⁻¹BᵀK x = −K₂₁
//! ```

mod arm;
mod error;
mod gain;
mod pointwise;
mod system;
mod taylor;
mod tracking;
mod util;
mod weights;

pub use arm::{ArmFactorization, FreeFloatingArm};
pub use error::SdreError;
pub use ffsm_riccati::CareOptions;
pub use gain::{GainInfo, SdreGain};
pub use pointwise::{PointwiseOptions, PointwiseSdre, PointwiseStats};
pub use system::{FnSystem, LinearSystem, SdcMatrices, SdcSystem, evaluate_checked};
pub use taylor::{
    Expansion, RECENTER_CORRECTION_FACTOR, RecenterPolicy, SeparableBasis, TaylorOptions,
    TaylorSdre,
};
pub use tracking::{CostateSweep, DesiredSample, PredictedTrajectory, TorquePenalty, TrackingLaw};
pub use weights::Weights;
