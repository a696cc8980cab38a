//! Free-floating multibody dynamics: the robot `Model` loaded from URDF plus payload overrides, the `Data` workspace, and the algorithms of Featherstone (2008) over a floating base.
//!
//! Load a model with [`Model::from_urdf_file`], add a payload with
//! [`Payload::from_ron_file`] and [`Model::with_payload`]. Every loading
//! failure is a [`ModelError`] naming the file and the element; every
//! algorithm failure is a [`DynamicsError`].
//!
//! Conventions (docs/conventions.md, "Frames and ordering"): twists `[v; ω]` in Σ_I
//! coordinates with `v` the velocity of the frame's own origin; the base
//! generalized velocity is `ẋ_b = [v_o; ω]` and `ẍ_b` its time derivative;
//! wrenches and momenta linear first; joint order = body order.
//!
//! The crate used alone: a two-link arm on a free-floating base, its reduced (zero-momentum)
//! quantities of paper eq. 4-5, checked by their identities (H* symmetric, H* = H_m + H_bmᵀ J_bm,
//! zero total momentum at the base twist J_bm q̇):
//!
//! ```
//! use approx::assert_abs_diff_eq;
//! use ffsm_dynamics::{Data, Model, free_floating_terms, momentum};
//! use ffsm_spatial::Transform;
//!
//! let urdf = r#"<robot name="two">
//!   <link name="base"><inertial><origin xyz="0 0 0"/><mass value="100"/>
//!     <inertia ixx="10" ixy="0" ixz="0" iyy="10" iyz="0" izz="10"/></inertial></link>
//!   <link name="l1"><inertial><origin xyz="0.5 0 0"/><mass value="10"/>
//!     <inertia ixx="0.1" ixy="0" ixz="0" iyy="0.9" iyz="0" izz="0.9"/></inertial></link>
//!   <link name="l2"><inertial><origin xyz="0.5 0 0"/><mass value="10"/>
//!     <inertia ixx="0.1" ixy="0" ixz="0" iyy="0.9" iyz="0" izz="0.9"/></inertial></link>
//!   <link name="ee"/>
//!   <joint name="j1" type="revolute"><parent link="base"/><child link="l1"/>
//!     <origin xyz="0.5 0 0"/><axis xyz="0 0 1"/><limit lower="-3" upper="3" effort="100" velocity="1"/></joint>
//!   <joint name="j2" type="revolute"><parent link="l1"/><child link="l2"/>
//!     <origin xyz="1 0 0"/><axis xyz="0 1 0"/><limit lower="-3" upper="3" effort="100" velocity="1"/></joint>
//!   <joint name="je" type="fixed"><parent link="l2"/><child link="ee"/><origin xyz="1 0 0"/></joint>
//! </robot>"#;
//! let model = Model::from_urdf_str(urdf, "two.urdf")?;
//! let ee = model.frame_index("ee").unwrap();
//! let mut data = Data::new(&model);
//! let (pose, q, qd) = (Transform::identity(), [0.3, -0.7], [0.2, 0.1]);
//! free_floating_terms(&model, &mut data, &pose, &q, &qd, ee)?;
//! let ff = data.ff.clone();
//! assert_eq!(model.nq(), 2);
//! assert_abs_diff_eq!(ff.h_star, ff.h_star.transpose(), epsilon = 1e-9);
//! assert_abs_diff_eq!(ff.h_star, &ff.h_m + ff.h_bm.transpose() * &ff.j_bm, epsilon = 1e-9);
//! let p = momentum(&model, &mut data, &pose, &q, &ff.base_twist, &qd)?;
//! assert_abs_diff_eq!(p.to_vector(), nalgebra::Vector6::zeros(), epsilon = 1e-9);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

mod aba;
mod builder;
mod checks;
mod coriolis;
mod crba;
mod data;
mod derivatives;
mod dynamics_error;
mod error;
mod free_floating;
#[doc(hidden)]
pub mod kernel_bench;
mod kinematics;
mod linalg;
mod model;
mod payload;
mod placements;
mod rnea;
mod sensitivity;
mod simulate;
mod state_derivatives;
mod urdf;
mod visual;

pub use aba::aba;
#[doc(hidden)]
pub use builder::model_from_bodies;
pub use coriolis::{
    coriolis_matrix, reduced_coriolis_matrix, reduced_coriolis_recursive, reduced_sdc_terms,
};
pub use crba::crba;
pub use data::{Data, Derivatives, FreeFloatingTerms};
pub use derivatives::{
    aba_derivatives, reduced_forward_derivatives, reduced_inverse_derivatives, rnea_derivatives,
    zero_momentum_twist_derivatives,
};
pub use dynamics_error::DynamicsError;
pub use error::ModelError;
pub use free_floating::{
    base_twist_for_momentum, center_of_mass, free_floating_terms, kinetic_energy, momentum,
    reduced_forward_dynamics, zero_momentum_base_twist,
};
pub use kinematics::{
    body_jacobian, forward_kinematics, forward_velocity, frame_jacobian, frame_twist,
};
pub use model::{AppliedPayload, Body, Frame, Joint, JointKind, JointLimits, Model};
pub use payload::{Payload, PayloadInertia};
pub use rnea::{nonlinear_effects, rnea};
pub use sensitivity::{PathSensitivity, StepJacobian};
pub use simulate::{FloatingState, ReducedSimulator, ReducedState, Simulator};
pub use state_derivatives::{StateDerivatives, state_derivatives};
pub use visual::{Visual, VisualGeometry};
