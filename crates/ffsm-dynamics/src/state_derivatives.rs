//! The set of analytical derivatives at one state that `ffsm inspect --derivatives` prints and the Python bindings return: reduced inverse and forward dynamics, the base twist's, and the floating-base RNEA and ABA at the free-floating motion.

use crate::{
    Data, DynamicsError, Model, aba_derivatives, free_floating_terms, reduced_forward_derivatives,
    reduced_inverse_derivatives, rnea_derivatives,
};
use ffsm_spatial::{Force, Motion, Transform, Vec3};
use nalgebra::{DMatrix, DVector, Vector6};

/// The analytical derivatives at one state (docs/conventions.md, "Derivatives"), each computed
/// at the state it is documented for: rows are output components, columns input components; the
/// floating-base matrices are `(6+n)×(6+n)` in [`crate::Derivatives`]'s layout.
#[derive(Debug, Clone, PartialEq)]
pub struct StateDerivatives {
    /// `∂τ*/∂q` of the reduced inverse dynamics `τ* = H* q̈ + c*` (paper eq. 5) at the given `q̈`.
    pub dtau_star_dq: DMatrix<f64>,
    /// `∂τ*/∂q̇` at the given `q̈`.
    pub dtau_star_dqd: DMatrix<f64>,
    /// `∂q̈*/∂q` of the reduced forward dynamics `q̈* = H*⁻¹(τ − c*)` (paper eq. 5-6) at the
    /// given `τ`.
    pub dqdd_star_dq: DMatrix<f64>,
    /// `∂q̈*/∂q̇` at the given `τ`.
    pub dqdd_star_dqd: DMatrix<f64>,
    /// `∂q̈*/∂τ = H*⁻¹`.
    pub dqdd_star_dtau: DMatrix<f64>,
    /// `∂(J_bm q̇)/∂q` (6×n, paper eq. 4) at fixed `q̇` and base attitude.
    pub dbase_twist_dq: DMatrix<f64>,
    /// `∂[F_b; τ]/∂[δp; δθ; q]` of the floating-base RNEA (paper eq. 1) at the free-floating
    /// motion `ẋ_b = J_bm q̇`, the given `q̈`, `ẍ_b = rnea_base_acc`.
    pub drnea_dq: DMatrix<f64>,
    /// `∂[F_b; τ]/∂[ẋ_b; q̇]` at the same motion.
    pub drnea_dv: DMatrix<f64>,
    /// The base acceleration of zero base wrench at the given `q̈`,
    /// `ẍ_b = −H_b⁻¹(H_bm q̈ + c_b)` (paper eq. 1 with `F_b = 0`), `[a_o; ω̇]` in Σ_I.
    pub rnea_base_acc: Vector6<f64>,
    /// `∂[ẍ_b; q̈]/∂[δp; δθ; q]` of the floating-base ABA (paper eq. 1 solved for the
    /// accelerations) at the given `τ`, `F_b = 0`.
    pub daba_dq: DMatrix<f64>,
    /// `∂[ẍ_b; q̈]/∂[ẋ_b; q̇]` at the given `τ`, `F_b = 0`.
    pub daba_dv: DMatrix<f64>,
    /// `∂[ẍ_b; q̈]/∂[F_b; τ] = H⁻¹`.
    pub daba_dtau: DMatrix<f64>,
}

impl StateDerivatives {
    /// The matrices with their keys (`ffsm inspect --json`'s), in print order: reduced, then
    /// floating base.
    pub fn matrices(&self) -> [(&'static str, &DMatrix<f64>); 11] {
        [
            ("dtau_star_dq", &self.dtau_star_dq),
            ("dtau_star_dqd", &self.dtau_star_dqd),
            ("dqdd_star_dq", &self.dqdd_star_dq),
            ("dqdd_star_dqd", &self.dqdd_star_dqd),
            ("dqdd_star_dtau", &self.dqdd_star_dtau),
            ("dbase_twist_dq", &self.dbase_twist_dq),
            ("drnea_dq", &self.drnea_dq),
            ("drnea_dv", &self.drnea_dv),
            ("daba_dq", &self.daba_dq),
            ("daba_dv", &self.daba_dv),
            ("daba_dtau", &self.daba_dtau),
        ]
    }

    /// The key of the first quantity with a NaN or infinite entry, if any.
    pub fn first_non_finite(&self) -> Option<&'static str> {
        self.matrices()
            .iter()
            .find(|(_, m)| !m.iter().all(|x| x.is_finite()))
            .map(|(k, _)| *k)
            .or_else(|| {
                (!self.rnea_base_acc.iter().all(|x| x.is_finite())).then_some("rnea_base_acc")
            })
    }
}

/// Runs the four derivative algorithms at the state (base pose, `q`, `q̇`, the zero-momentum
/// base twist `J_bm q̇`): the inverse-dynamics ones (`dtau_star_*`, `drnea_*`) at joint
/// accelerations `qdd`, the forward-dynamics ones (`dqdd_star_*`, `daba_*`) at joint forces
/// `tau`, writing into `data` (its free-floating terms are those of the base frame afterwards).
pub fn state_derivatives(
    model: &Model,
    data: &mut Data,
    base: &Transform,
    q: &[f64],
    qd: &[f64],
    qdd: &[f64],
    tau: &[f64],
) -> Result<StateDerivatives, DynamicsError> {
    // Frame 0 is the base link (every URDF link is a frame): only H_b, H_bm, c_b and the base
    // twist are read below, none of which depends on the frame.
    free_floating_terms(model, data, base, q, qd, 0)?;
    if qdd.len() != model.nq() {
        return Err(DynamicsError::DimensionMismatch {
            what: "qdd",
            expected: model.nq(),
            got: qdd.len(),
        });
    }
    let ff = &data.ff;
    // ẍ_b of zero base wrench: H_b ẍ_b + H_bm q̈ + c_b = 0 (paper eq. 1, first block row).
    let rhs = &ff.h_bm * DVector::from_column_slice(qdd);
    let rhs = Vector6::from_fn(|i, _| -(rhs[i] + ff.c_b[i]));
    let rnea_base_acc =
        ff.h_b
            .cholesky()
            .map(|c| c.solve(&rhs))
            .ok_or(DynamicsError::NotPositiveDefinite {
                what: "H_b (the system's composite inertia)",
                body: 0,
            })?;
    let twist = ff.base_twist;
    reduced_forward_derivatives(model, data, base, q, qd, tau)?;
    let dqdd_star_dq = data.deriv.dqdd_star_dq.clone();
    let dqdd_star_dqd = data.deriv.dqdd_star_dqd.clone();
    let dqdd_star_dtau = data.deriv.dqdd_star_dtau.clone();
    reduced_inverse_derivatives(model, data, base, q, qd, qdd)?;
    let dtau_star_dq = data.deriv.dtau_star_dq.clone();
    let dtau_star_dqd = data.deriv.dtau_star_dqd.clone();
    let dbase_twist_dq = data.deriv.dbase_twist_dq.clone();
    let base_acc = Motion {
        lin: Vec3::new(rnea_base_acc[0], rnea_base_acc[1], rnea_base_acc[2]),
        ang: Vec3::new(rnea_base_acc[3], rnea_base_acc[4], rnea_base_acc[5]),
    };
    rnea_derivatives(model, data, base, q, &twist, qd, &base_acc, qdd)?;
    let drnea_dq = data.deriv.drnea_dq.clone();
    let drnea_dv = data.deriv.drnea_dv.clone();
    aba_derivatives(model, data, base, q, &twist, qd, tau, &Force::zero())?;
    Ok(StateDerivatives {
        dtau_star_dq,
        dtau_star_dqd,
        dqdd_star_dq,
        dqdd_star_dqd,
        dqdd_star_dtau,
        dbase_twist_dq,
        drnea_dq,
        drnea_dv,
        rnea_base_acc,
        daba_dq: data.deriv.daba_dq.clone(),
        daba_dv: data.deriv.daba_dv.clone(),
        daba_dtau: data.deriv.daba_dtau.clone(),
    })
}
