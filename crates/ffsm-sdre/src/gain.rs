//! The interface shared by the SDRE gain providers (exact pointwise, Taylor series): K(x) of
//! paper eq. 14-15 and the feedback matrix R⁻¹ B(x)ᵀ K(x) of eq. 12.

use crate::SdreError;
use crate::system::{SdcMatrices, SdcSystem};
use crate::util::check_len;
use crate::weights::Weights;
use nalgebra::{DMatrix, DVector};

/// Diagnostics of one gain update.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct GainInfo {
    /// Relative CARE residual of the solve done in this update (conventions.md definition);
    /// for a Taylor step without a CARE solve: the residual of the last expansion point's L₀.
    pub relative_residual: f64,
    /// Largest real part of the closed-loop eigenvalues of the CARE solved (at the state for the
    /// pointwise SDRE, at the expansion point for the Taylor SDRE).
    pub closed_loop_max_real: f64,
    /// The CARE was solved by the warm-started Newton–Kleinman iteration.
    pub warm: bool,
    /// The Taylor expansion was re-centred at this state.
    pub recentered: bool,
}

/// A provider of the SDRE gain at a state: exact ([`crate::PointwiseSdre`]) or Taylor series
/// ([`crate::TaylorSdre`]).
pub trait SdreGain {
    /// Evaluates the system at `x` and updates K(x) (paper eq. 15) and R⁻¹B(x)ᵀK(x).
    fn update(&mut self, sys: &mut dyn SdcSystem, x: &DVector<f64>) -> Result<GainInfo, SdreError>;
    /// K(x) of the last update (n×n, symmetric): λ = K x (paper eq. 14).
    fn riccati(&self) -> &DMatrix<f64>;
    /// R⁻¹ B(x)ᵀ K(x) of the last update (m×n).
    fn feedback(&self) -> &DMatrix<f64>;
    /// The SDC matrices A(x), B(x), C(x) of the last update.
    fn sdc(&self) -> &SdcMatrices;
    /// Q + Ŝ(x) of the last update (paper eq. 11).
    fn state_weight(&self) -> &DMatrix<f64>;
    /// The weights in use.
    fn weights(&self) -> &Weights;

    /// Replaces the input weight R (m×m, symmetric positive definite; Q and S kept) before the
    /// next update, for a time-varying R(t) (paper eq. 30 along a run). Default: refused — a
    /// provider whose gain is built for constant weights (the Taylor series expands about one
    /// weight set) says so; [`crate::PointwiseSdre`] takes it and keeps its warm start.
    fn set_input_weight(&mut self, r: &DMatrix<f64>) -> Result<(), SdreError> {
        let _ = r;
        Err(SdreError::InvalidParameter {
            name: "R(t)",
            reason: "this gain provider keeps constant weights: a time-varying R needs the exact pointwise SDRE".into(),
        })
    }

    /// Evaluates the system and the gain at `x` and writes `kv = K(x) v` (length n), the only
    /// product of the gain the control laws need (eq. 12 with λ = K x, eq. 24). Default:
    /// [`SdreGain::update`] then K v. A provider may compute K(x)v without forming K(x)
    /// ([`crate::TaylorSdre`] of order 1 does): then `riccati()` and `feedback()` keep the values
    /// of the last `update`; `sdc()` and `state_weight()` are always those of `x`.
    fn update_apply(
        &mut self,
        sys: &mut dyn SdcSystem,
        x: &DVector<f64>,
        v: &DVector<f64>,
        kv: &mut DVector<f64>,
    ) -> Result<GainInfo, SdreError> {
        check_len("v", v, sys.state_dim())?;
        check_len("K v output", kv, sys.state_dim())?;
        let info = self.update(sys, x)?;
        kv.gemv(1.0, self.riccati(), v, 0.0);
        Ok(info)
    }

    /// The SDRE regulator u = −R⁻¹ B(x)ᵀ K(x) x (paper eq. 12 with λ = K x, eq. 14; with a Taylor
    /// gain, eq. 24). Updates the gain at `x` first; writes `u` (length m).
    fn regulate(
        &mut self,
        sys: &mut dyn SdcSystem,
        x: &DVector<f64>,
        u: &mut DVector<f64>,
    ) -> Result<GainInfo, SdreError> {
        check_len("u", u, sys.input_dim())?;
        let info = self.update(sys, x)?;
        u.gemv(-1.0, self.feedback(), x, 0.0);
        Ok(info)
    }
}

/// Checks the weights' dimensions against a system's.
pub(crate) fn check_weights(w: &Weights, n: usize, m: usize, p: usize) -> Result<(), SdreError> {
    let got = (w.state_dim(), w.input_dim(), w.output_dim());
    if got != (n, m, p) {
        return Err(SdreError::Dimension {
            what: "weights (Q order, R order) vs system (n, m)",
            expected: (n, m),
            got: (got.0, got.1),
        }
        .or_output(p, got.2));
    }
    Ok(())
}

impl SdreError {
    fn or_output(self, p: usize, got_p: usize) -> SdreError {
        if let SdreError::Dimension { expected, got, .. } = &self
            && expected == got
        {
            return SdreError::Dimension {
                what: "weight S order vs system output dimension p",
                expected: (p, p),
                got: (got_p, got_p),
            };
        }
        self
    }
}
