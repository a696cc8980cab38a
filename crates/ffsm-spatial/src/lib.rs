//! 6-D spatial algebra after Featherstone (2008), ch. 2: motion and force vectors, Plücker transforms, spatial inertia, SO(3) exp/log and unit quaternions.
//!
//! Every 6-vector is ordered **linear first**: a motion is `[v; ω]`, a force is
//! `[f; n]` (the project's conventions; Featherstone writes angular first, so
//! his 6×6 matrices appear here with their 3×3 blocks swapped).
//!
//! All types are fixed-size nalgebra values: nothing here allocates.
//!
//! * [`Motion`], [`Force`]: spatial vectors, cross products `crm`/`crf` and the
//!   power pairing (Featherstone 2008, §2.2-2.9).
//! * [`Transform`]: `ᵃMᵦ ∈ SE(3)` as a Plücker transform (§2.8), with
//!   roll-pitch-yaw, axis-angle and quaternion constructors and the SE(3) exp/log.
//! * [`SpatialInertia`]: rigid-body inertia (§2.13).
//! * [`so3`]: exp/log of rotations and their Jacobians; [`quat`]: unit
//!   quaternions `[w, x, y, z]` and attitude integration.
//!
//! # Example
//!
//! A body spinning about its own z axis while its frame b sits 2 m along x of
//! frame a, turned by 90° about z:
//!
//! ```
//! use approx::assert_abs_diff_eq;
//! use ffsm_spatial::{Motion, SpatialInertia, Transform, Mat3, Vec3};
//! use std::f64::consts::FRAC_PI_2;
//!
//! let a_m_b = Transform::new(ffsm_spatial::so3::rot_z(FRAC_PI_2), Vec3::new(2.0, 0.0, 0.0));
//! // Twist in b: 1 m/s along b's x, 0.5 rad/s about b's z.
//! let v_b = Motion::new(Vec3::new(1.0, 0.0, 0.0), Vec3::new(0.0, 0.0, 0.5));
//! let v_a = a_m_b.act_motion(&v_b);
//! // ω_a = R ω_b; the body point at a's origin moves with R v_b + p × ω_a
//! // = (0, 1, 0) + (0, −1, 0) = 0.
//! assert_abs_diff_eq!(v_a.ang, Vec3::new(0.0, 0.0, 0.5), epsilon = 1e-15);
//! assert_abs_diff_eq!(v_a.lin, Vec3::zeros(), epsilon = 1e-15);
//!
//! // A 3 kg body whose centre of mass is b's origin, I_c = diag(0.1, 0.2, 0.3).
//! let i_b = SpatialInertia::new(3.0, Vec3::zeros(), Mat3::from_diagonal(&Vec3::new(0.1, 0.2, 0.3)));
//! let ke_b = i_b.kinetic_energy(&v_b);
//! assert_abs_diff_eq!(ke_b, 0.5 * 3.0 * 1.0 + 0.5 * 0.3 * 0.25, epsilon = 1e-15);
//! // Kinetic energy does not depend on the frame it is computed in.
//! let ke_a = i_b.transformed(&a_m_b).kinetic_energy(&v_a);
//! assert_abs_diff_eq!(ke_a, ke_b, epsilon = 1e-14);
//! ```

mod error;
mod inertia;
mod motion;
pub mod quat;
pub mod so3;
mod transform;

pub use error::SpatialError;
pub use inertia::SpatialInertia;
pub use motion::{Force, Motion};
pub use quat::Quat;
pub use transform::Transform;

/// 3-vector of `f64`.
pub type Vec3 = nalgebra::Vector3<f64>;
/// 3×3 matrix of `f64`.
pub type Mat3 = nalgebra::Matrix3<f64>;
/// 6-vector of `f64` (linear part first).
pub type Vec6 = nalgebra::Vector6<f64>;
/// 6×6 matrix of `f64` (linear blocks first).
pub type Mat6 = nalgebra::Matrix6<f64>;

/// The skew-symmetric matrix `[a]×` with `[a]× b = a × b` (Featherstone 2008, eq. 2.23).
#[inline]
pub fn skew(a: &Vec3) -> Mat3 {
    Mat3::new(0.0, -a.z, a.y, a.z, 0.0, -a.x, -a.y, a.x, 0.0)
}
