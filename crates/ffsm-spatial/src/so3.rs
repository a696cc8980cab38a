//! The rotation group SO(3): exponential and logarithm maps, their Jacobians, elementary rotations and URDF roll-pitch-yaw angles.
//!
//! A rotation vector `φ = θ a` (unit axis `a`, angle `θ`) maps to a rotation
//! matrix by [`exp`]; [`log`] is its inverse with `θ ∈ [0, π]`. The Jacobians
//! follow the convention
//!
//! * right: `exp(φ + δ) ≈ exp(φ) · exp(J_r(φ) δ)`,
//! * left:  `exp(φ + δ) ≈ exp(J_l(φ) δ) · exp(φ)`,
//!
//! with `J_r(φ) = J_l(−φ) = J_l(φ)ᵀ` and `J_l(φ) = exp(φ) J_r(φ)`
//! (Solà, Deray & Atchuthan 2018, "A micro Lie theory for state estimation in
//! robotics", appendix on SO(3); Barfoot 2017, "State Estimation for Robotics",
//! ch. 7). Featherstone (2008) §2.8 uses the same rotation matrices through
//! `E = Rᵀ` in his Plücker transforms.
//!
//! Closed forms are switched to Taylor series below [`SMALL_ANGLE`].

use crate::{Mat3, Vec3, skew};

/// Angle (rad) below which the closed forms are replaced by Taylor series.
///
/// Each series keeps terms through `θ⁶`; at `θ = 1e-2` the first neglected
/// term is below 1e-19 relative to the coefficient (the largest is
/// `127θ⁸/604800` in `θ/sin θ`). Above the threshold the closed forms lose at
/// most about `6ε/θ²` relative in the `[φ]×²` coefficients, whose term is
/// `O(θ²)`, so the absolute error stays at the `ε` level.
pub const SMALL_ANGLE: f64 = 1e-2;

/// `hat(ω) = [ω]×`, the so(3) matrix of a rotation vector (the same as [`skew`];
/// Featherstone 2008, eq. 2.23).
#[inline]
pub fn hat(w: &Vec3) -> Mat3 {
    skew(w)
}

/// `vee(M)`, the inverse of [`hat`] on the skew-symmetric part of `M`:
/// `vee(M) = ½ [M₃₂ − M₂₃, M₁₃ − M₃₁, M₂₁ − M₁₂]`, so `vee(hat(ω)) = ω` exactly.
#[inline]
pub fn vee(m: &Mat3) -> Vec3 {
    Vec3::new(
        0.5 * (m[(2, 1)] - m[(1, 2)]),
        0.5 * (m[(0, 2)] - m[(2, 0)]),
        0.5 * (m[(1, 0)] - m[(0, 1)]),
    )
}

/// The coefficients `(sin θ / θ, (1 − cos θ)/θ²)` of Rodrigues' formula, `θ² = t2`.
#[inline]
fn rodrigues_coeffs(theta: f64, t2: f64) -> (f64, f64) {
    if theta < SMALL_ANGLE {
        (
            1.0 - t2 / 6.0 * (1.0 - t2 / 20.0 * (1.0 - t2 / 42.0)),
            0.5 - t2 / 24.0 * (1.0 - t2 / 30.0 * (1.0 - t2 / 56.0)),
        )
    } else {
        // 1 − cos θ = 2 sin²(θ/2) avoids the cancellation of the direct form.
        let h = (0.5 * theta).sin();
        (theta.sin() / theta, 2.0 * h * h / t2)
    }
}

/// The exponential map `exp([φ]×) = 1 + (sin θ/θ)[φ]× + ((1 − cos θ)/θ²)[φ]×²`,
/// `θ = |φ|` (Rodrigues' formula; Featherstone 2008, §2.8 gives the same
/// rotation about an axis). Taylor series for `θ <` [`SMALL_ANGLE`].
#[inline]
pub fn exp(phi: &Vec3) -> Mat3 {
    let t2 = phi.norm_squared();
    let theta = t2.sqrt();
    let (a, b) = rodrigues_coeffs(theta, t2);
    let w = skew(phi);
    Mat3::identity() + w * a + w * w * b
}

/// The logarithm map, the inverse of [`exp`]: the rotation vector `φ = θ a`
/// with `θ ∈ [0, π]` such that `exp(φ) = R`.
///
/// `θ = atan2(|s|, (tr R − 1)/2)` with `s = vee(R) = sin θ · a`, which is
/// accurate over the whole range. For `cos θ > −½` the axis is `s/|s|` (series
/// for `θ <` [`SMALL_ANGLE`]). Near `π`, where `s` vanishes, the axis is read
/// from the symmetric part `(R + Rᵀ)/2 − cos θ · 1 = (1 − cos θ) a aᵀ` (its
/// column with the largest diagonal entry), with the sign making `a · s ≥ 0`;
/// when `s` is exactly zero (`θ = π`, where `±π a` are both valid) the sign
/// makes the largest-magnitude component of `a` positive.
///
/// `R` must be a rotation matrix; other input gives an unspecified vector.
pub fn log(r: &Mat3) -> Vec3 {
    let s = vee(r);
    let sn = s.norm();
    let c = (0.5 * (r.trace() - 1.0)).clamp(-1.0, 1.0);
    let theta = sn.atan2(c);
    if c > -0.5 {
        // θ < 2π/3: s/|s| is well conditioned (|s| ≥ sin θ, error ~ ε/sin θ).
        let f = if theta < SMALL_ANGLE {
            // θ / sin θ = 1 + θ²/6 + 7θ⁴/360 + 31θ⁶/15120 + …
            let t2 = theta * theta;
            1.0 + t2 / 6.0 * (1.0 + 7.0 * t2 / 60.0 * (1.0 + 31.0 * t2 / 294.0))
        } else {
            theta / sn
        };
        return s * f;
    }
    // θ ≥ 2π/3: 1 − cos θ ≥ 3/2, so the symmetric part is well conditioned.
    let one_minus_c = 1.0 - c;
    let sym = |i: usize, j: usize| 0.5 * (r[(i, j)] + r[(j, i)]) / one_minus_c;
    let d = [
        sym(0, 0) - c / one_minus_c,
        sym(1, 1) - c / one_minus_c,
        sym(2, 2) - c / one_minus_c,
    ];
    let k = if d[0] >= d[1] && d[0] >= d[2] {
        0
    } else if d[1] >= d[2] {
        1
    } else {
        2
    };
    // Column k of a aᵀ is a_k a; d[k] = a_k² ≥ 1/3 up to rounding.
    let mut col = Vec3::zeros();
    for i in 0..3 {
        col[i] = if i == k { d[k] } else { sym(i, k) };
    }
    let mut axis = col / d[k].max(f64::MIN_POSITIVE).sqrt();
    axis /= axis.norm();
    let proj = axis.dot(&s);
    if proj < 0.0 || (proj == 0.0 && axis[axis.iamax()] < 0.0) {
        axis = -axis;
    }
    axis * theta
}

/// Coefficients `(α, β)` of `J_l(φ) = 1 + α[φ]× + β[φ]×²`:
/// `α = (1 − cos θ)/θ²`, `β = (θ − sin θ)/θ³`.
#[inline]
fn jacobian_coeffs(phi: &Vec3) -> (f64, f64) {
    let t2 = phi.norm_squared();
    let theta = t2.sqrt();
    if theta < SMALL_ANGLE {
        (
            0.5 - t2 / 24.0 * (1.0 - t2 / 30.0 * (1.0 - t2 / 56.0)),
            1.0 / 6.0 - t2 / 120.0 * (1.0 - t2 / 42.0 * (1.0 - t2 / 72.0)),
        )
    } else {
        let h = (0.5 * theta).sin();
        (2.0 * h * h / t2, (theta - theta.sin()) / (t2 * theta))
    }
}

/// Coefficient `γ = 1/θ² − (1 + cos θ)/(2θ sin θ) = 1/θ² − cot(θ/2)/(2θ)` of the
/// inverse Jacobians; finite for `θ < 2π`.
#[inline]
fn jacobian_inv_coeff(phi: &Vec3) -> f64 {
    let t2 = phi.norm_squared();
    let theta = t2.sqrt();
    if theta < SMALL_ANGLE {
        1.0 / 12.0 + t2 / 720.0 * (1.0 + t2 / 42.0 * (1.0 + t2 / 40.0))
    } else {
        1.0 / t2 - 1.0 / (2.0 * theta * (0.5 * theta).tan())
    }
}

/// Left Jacobian of SO(3), `J_l(φ) = 1 + ((1 − cos θ)/θ²)[φ]× + ((θ − sin θ)/θ³)[φ]×²`:
/// `exp(φ + δ) ≈ exp(J_l(φ) δ) exp(φ)`. It is also the `V` matrix of the SE(3)
/// exponential ([`Transform::exp`](crate::Transform::exp)).
pub fn left_jacobian(phi: &Vec3) -> Mat3 {
    let (a, b) = jacobian_coeffs(phi);
    let w = skew(phi);
    Mat3::identity() + w * a + w * w * b
}

/// Right Jacobian of SO(3), `J_r(φ) = J_l(−φ)`:
/// `exp(φ + δ) ≈ exp(φ) exp(J_r(φ) δ)`; it maps `φ̇` to the body angular
/// velocity, `ω_body = J_r(φ) φ̇`.
pub fn right_jacobian(phi: &Vec3) -> Mat3 {
    let (a, b) = jacobian_coeffs(phi);
    let w = skew(phi);
    Mat3::identity() - w * a + w * w * b
}

/// Inverse left Jacobian, `J_l⁻¹(φ) = 1 − ½[φ]× + γ[φ]×²` with
/// `γ = 1/θ² − (1 + cos θ)/(2θ sin θ)`; defined for `θ < 2π`.
pub fn left_jacobian_inv(phi: &Vec3) -> Mat3 {
    let g = jacobian_inv_coeff(phi);
    let w = skew(phi);
    Mat3::identity() - w * 0.5 + w * w * g
}

/// `(dγ/dθ)/θ` of the inverse-Jacobian coefficient `γ` of [`left_jacobian_inv`], so that
/// `∂γ/∂φ = ((dγ/dθ)/θ)·φᵀ`: `−2/θ⁴ + 1/(4θ² sin²(θ/2)) + cot(θ/2)/(2θ³)`, and below
/// `θ = 0.1` (where that form cancels) its series `1/360 + θ²/7560 + θ⁴/201600`.
#[inline]
fn jacobian_inv_coeff_slope(phi: &Vec3) -> f64 {
    let t2 = phi.norm_squared();
    let theta = t2.sqrt();
    if theta < 0.1 {
        1.0 / 360.0 + t2 / 7560.0 + t2 * t2 / 201_600.0
    } else {
        let (s, c) = (0.5 * theta).sin_cos();
        -2.0 / (t2 * t2) + 1.0 / (4.0 * t2 * s * s) + c / (s * 2.0 * t2 * theta)
    }
}

/// The derivative of `J_l⁻¹(φ)·x` with respect to `φ` (3×3), for a fixed `x`: with
/// `J_l⁻¹(φ) = 1 − ½[φ]× + γ(θ)[φ]×²`,
/// `∂/∂φ = ½[x]× − γ([φ × x]× + [φ]×[x]×) + ((dγ/dθ)/θ)·(φ × (φ × x))·φᵀ`.
/// It is what a tangent of the RKMK attitude increment `Θ` needs, `Θ̇ = J_l(Θ)⁻¹ ω`
/// (Munthe-Kaas 1998): `δΘ̇ = J_l⁻¹(Θ) δω + (∂/∂Θ)(J_l⁻¹(Θ) ω) δΘ`.
pub fn left_jacobian_inv_derivative(phi: &Vec3, x: &Vec3) -> Mat3 {
    let g = jacobian_inv_coeff(phi);
    let gs = jacobian_inv_coeff_slope(phi);
    let px = phi.cross(x);
    skew(x) * 0.5 - (skew(&px) + skew(phi) * skew(x)) * g + phi.cross(&px) * phi.transpose() * gs
}

/// Inverse right Jacobian, `J_r⁻¹(φ) = 1 + ½[φ]× + γ[φ]×²` (see
/// [`left_jacobian_inv`]); defined for `θ < 2π`.
pub fn right_jacobian_inv(phi: &Vec3) -> Mat3 {
    let g = jacobian_inv_coeff(phi);
    let w = skew(phi);
    Mat3::identity() + w * 0.5 + w * w * g
}

/// Active rotation by `angle` about the x axis, `exp(angle · x̂)`.
/// (Featherstone 2008, §2.8 writes the coordinate transform `rx(θ) = Rᵀ`.)
#[inline]
pub fn rot_x(angle: f64) -> Mat3 {
    let (s, c) = angle.sin_cos();
    Mat3::new(1.0, 0.0, 0.0, 0.0, c, -s, 0.0, s, c)
}

/// Active rotation by `angle` about the y axis, `exp(angle · ŷ)`.
#[inline]
pub fn rot_y(angle: f64) -> Mat3 {
    let (s, c) = angle.sin_cos();
    Mat3::new(c, 0.0, s, 0.0, 1.0, 0.0, -s, 0.0, c)
}

/// Active rotation by `angle` about the z axis, `exp(angle · ẑ)`.
#[inline]
pub fn rot_z(angle: f64) -> Mat3 {
    let (s, c) = angle.sin_cos();
    Mat3::new(c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0)
}

/// URDF roll-pitch-yaw: `R = Rz(yaw) · Ry(pitch) · Rx(roll)` (fixed axes x, y, z).
pub fn from_rpy(roll: f64, pitch: f64, yaw: f64) -> Mat3 {
    let (sr, cr) = roll.sin_cos();
    let (sp, cp) = pitch.sin_cos();
    let (sy, cy) = yaw.sin_cos();
    Mat3::new(
        cy * cp,
        cy * sp * sr - sy * cr,
        cy * sp * cr + sy * sr,
        sy * cp,
        sy * sp * sr + cy * cr,
        sy * sp * cr - cy * sr,
        -sp,
        cp * sr,
        cp * cr,
    )
}

/// The inverse of [`from_rpy`]: `[roll, pitch, yaw]` with roll, yaw in `[−π, π]`
/// and pitch in `[−π/2, π/2]`.
///
/// Yaw is read first, `atan2(R₂₁, R₁₁)`; roll and pitch are then read from
/// `Rz(yaw)ᵀ R = Ry(pitch) Rx(roll)`, so the three angles stay mutually
/// consistent near gimbal lock (`|pitch| = π/2`, where yaw is set to 0 and roll
/// absorbs the whole rotation about x).
pub fn to_rpy(r: &Mat3) -> Vec3 {
    let yaw = r[(1, 0)].atan2(r[(0, 0)]);
    let (sy, cy) = yaw.sin_cos();
    // M = Rz(-yaw) R: M00 = cos p ≥ 0, M20 = −sin p, M11 = cos r, M12 = −sin r.
    let m00 = cy * r[(0, 0)] + sy * r[(1, 0)];
    let m11 = -sy * r[(0, 1)] + cy * r[(1, 1)];
    let m12 = -sy * r[(0, 2)] + cy * r[(1, 2)];
    let pitch = (-r[(2, 0)]).atan2(m00);
    let roll = (-m12).atan2(m11);
    Vec3::new(roll, pitch, yaw)
}
