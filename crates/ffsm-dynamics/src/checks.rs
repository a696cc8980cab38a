//! Input validation shared by the URDF and payload loaders: finiteness, physical inertia, and the URDF roll-pitch-yaw rotation.

use crate::ModelError;
use ffsm_spatial::{Mat3, SpatialInertia, Transform, Vec3};

/// Relative tolerance of the triangle-inequality check `I₁ + I₂ ≥ I₃ (1 − TOL)`:
/// lets a thin plate (exact equality) written with rounded decimals pass.
pub(crate) const TRIANGLE_REL_TOL: f64 = 1e-6;

/// Relative tolerance of the positive-definiteness check: the smallest
/// principal moment must exceed `PD_REL_TOL` times the largest.
pub(crate) const PD_REL_TOL: f64 = 1e-12;

/// The URDF `rpy` rotation `R = Rz(yaw) · Ry(pitch) · Rx(roll)` (fixed axes
/// x, y, z in that order; URDF spec, `<origin rpy>`).
pub(crate) fn rpy_to_matrix(rpy: [f64; 3]) -> Mat3 {
    let (sr, cr) = rpy[0].sin_cos();
    let (sp, cp) = rpy[1].sin_cos();
    let (sy, cy) = rpy[2].sin_cos();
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

/// A placement from URDF-style `xyz` and `rpy` (both checked finite by the caller).
pub(crate) fn pose_to_transform(xyz: [f64; 3], rpy: [f64; 3]) -> Transform {
    Transform::new(rpy_to_matrix(rpy), Vec3::new(xyz[0], xyz[1], xyz[2]))
}

/// Every value finite, or [`ModelError::NonFinite`] naming `element` and `field`.
pub(crate) fn check_finite(
    source_label: &str,
    element: &str,
    field: &str,
    values: &[f64],
) -> Result<(), ModelError> {
    match values.iter().find(|v| !v.is_finite()) {
        None => Ok(()),
        Some(&value) => Err(ModelError::NonFinite {
            source_label: source_label.to_owned(),
            element: element.to_owned(),
            field: field.to_owned(),
            value,
        }),
    }
}

/// A joint axis normalized without overflow: `None` when it is (numerically) zero,
/// `‖a‖ ≤ 1e-12`. The axis is divided by its largest |component| before the norm is taken,
/// so finite components near `f64::MAX` (whose plain norm is ∞) still give a unit axis.
pub(crate) fn unit_axis(a: [f64; 3]) -> Option<Vec3> {
    let v = Vec3::new(a[0], a[1], a[2]);
    let s = v.amax();
    if s == 0.0 {
        return None;
    }
    let scaled = v / s;
    let norm = scaled.norm();
    // `norm` ∈ [1, √3]; `s·norm` may be ∞, which is not zero.
    if s * norm <= 1e-12 {
        return None;
    }
    Some(scaled / norm)
}

/// Every number of a body's spatial inertia and placement is finite: finite inputs near
/// `f64::MAX` can overflow when fixed links are merged (parallel-axis terms `m·c²`, summed
/// masses) or when placements are composed. The error names the body.
pub(crate) fn check_body_finite(
    source_label: &str,
    name: &str,
    inertia: &SpatialInertia,
    placement: &Transform,
) -> Result<(), ModelError> {
    let element = format!("body `{name}` (after merging fixed links and payload)");
    check_finite(source_label, &element, "mass (overflow)", &[inertia.mass])?;
    check_finite(
        source_label,
        &element,
        "centre of mass (overflow)",
        inertia.com.as_slice(),
    )?;
    check_finite(
        source_label,
        &element,
        "rotational inertia (overflow)",
        inertia.inertia_com.as_slice(),
    )?;
    check_finite(
        source_label,
        &element,
        "placement (overflow)",
        placement.trans.as_slice(),
    )?;
    check_finite(
        source_label,
        &element,
        "placement rotation (overflow)",
        placement.rot.as_slice(),
    )
}

/// Symmetric rotational inertia from the six URDF entries.
pub(crate) fn inertia_matrix(ixx: f64, ixy: f64, ixz: f64, iyy: f64, iyz: f64, izz: f64) -> Mat3 {
    Mat3::new(ixx, ixy, ixz, ixy, iyy, iyz, ixz, iyz, izz)
}

/// Checks that `(mass, inertia)` (inertia about the centre of mass) can belong
/// to a rigid body: mass ≥ 0 (> 0 when `require_mass`); a massless entry has
/// zero rotational inertia; otherwise the principal moments are positive
/// (relative tolerance [`PD_REL_TOL`]) and satisfy the triangle inequality
/// `I₁ + I₂ ≥ I₃` (relative tolerance [`TRIANGLE_REL_TOL`]).
pub(crate) fn check_mass_inertia(
    source_label: &str,
    element: &str,
    mass: f64,
    inertia: &Mat3,
    require_mass: bool,
) -> Result<(), ModelError> {
    if mass < 0.0 || (require_mass && mass == 0.0) {
        return Err(ModelError::NonPositiveMass {
            source_label: source_label.to_owned(),
            element: element.to_owned(),
            mass,
            reason: if mass < 0.0 {
                "negative mass"
            } else {
                "a payload must have positive mass"
            },
        });
    }
    if mass == 0.0 {
        if inertia.iter().any(|&x| x != 0.0) {
            return Err(ModelError::InertiaWithoutMass {
                source_label: source_label.to_owned(),
                element: element.to_owned(),
            });
        }
        return Ok(());
    }
    // Finite entries near f64::MAX can overflow inside the eigensolver (NaN moments would then
    // pass both tests below): compute the moments of `inertia / s`, s = max |entry|, and scale back.
    let scale = inertia.amax();
    if scale == 0.0 {
        return Err(ModelError::InertiaNotPositiveDefinite {
            source_label: source_label.to_owned(),
            element: element.to_owned(),
            moments: [0.0; 3],
        });
    }
    let mut m = (inertia / scale).symmetric_eigenvalues() * scale;
    if let Some(&value) = m.iter().find(|v| !v.is_finite()) {
        return Err(ModelError::NonFinite {
            source_label: source_label.to_owned(),
            element: element.to_owned(),
            field: "principal moments of inertia (overflow)".to_owned(),
            value,
        });
    }
    m.as_mut_slice().sort_by(f64::total_cmp);
    let moments = [m[0], m[1], m[2]];
    if moments[0] <= PD_REL_TOL * moments[2].abs() {
        return Err(ModelError::InertiaNotPositiveDefinite {
            source_label: source_label.to_owned(),
            element: element.to_owned(),
            moments,
        });
    }
    if moments[0] + moments[1] < moments[2] * (1.0 - TRIANGLE_REL_TOL) {
        return Err(ModelError::InertiaTriangleInequality {
            source_label: source_label.to_owned(),
            element: element.to_owned(),
            moments,
        });
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rx(a: f64) -> Mat3 {
        let (s, c) = a.sin_cos();
        Mat3::new(1.0, 0.0, 0.0, 0.0, c, -s, 0.0, s, c)
    }
    fn ry(a: f64) -> Mat3 {
        let (s, c) = a.sin_cos();
        Mat3::new(c, 0.0, s, 0.0, 1.0, 0.0, -s, 0.0, c)
    }
    fn rz(a: f64) -> Mat3 {
        let (s, c) = a.sin_cos();
        Mat3::new(c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0)
    }

    #[test]
    fn rpy_is_rz_ry_rx() {
        let (r, p, y) = (0.3, -1.1, 2.4);
        let want = rz(y) * ry(p) * rx(r);
        approx::assert_abs_diff_eq!(rpy_to_matrix([r, p, y]), want, epsilon = 1e-15);
        let rot = rpy_to_matrix([r, p, y]);
        approx::assert_abs_diff_eq!(rot.transpose() * rot, Mat3::identity(), epsilon = 1e-15);
        approx::assert_abs_diff_eq!(rot.determinant(), 1.0, epsilon = 1e-15);
    }

    #[test]
    fn thin_plate_passes_rod_fails() {
        // Plate: Izz = Ixx + Iyy exactly.
        let plate = inertia_matrix(1.0, 0.0, 0.0, 2.0, 0.0, 3.0);
        assert!(check_mass_inertia("t", "e", 1.0, &plate, false).is_ok());
        let rod = inertia_matrix(1.0, 0.0, 0.0, 1.0, 0.0, 0.0);
        assert!(matches!(
            check_mass_inertia("t", "e", 1.0, &rod, false),
            Err(ModelError::InertiaNotPositiveDefinite { .. })
        ));
        let bad = inertia_matrix(1.0, 0.0, 0.0, 1.0, 0.0, 2.1);
        assert!(matches!(
            check_mass_inertia("t", "e", 1.0, &bad, false),
            Err(ModelError::InertiaTriangleInequality { .. })
        ));
    }
}
