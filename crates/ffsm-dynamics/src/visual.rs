//! The URDF's visual geometry (`<link><visual>`), kept beside the dynamics for drawing: read at load time, validated, never used by any algorithm.
//!
//! Each `<visual>` of a link becomes one [`Visual`], attached to that link's [`crate::Frame`] (so
//! it follows merged fixed links), with its `<origin>` as a placement in the link frame. Boxes,
//! cylinders, capsules, spheres and meshes are kept as written; a mesh's file name is kept as a
//! string (resolving and reading it is the drawing side's job, relative to the URDF's folder).

use crate::ModelError;
use crate::checks::{check_finite, pose_to_transform};
use ffsm_spatial::{Transform, Vec3};

/// The shape of one visual, in its own frame (URDF conventions: a cylinder or capsule along its
/// z axis, centred at the origin).
#[derive(Debug, Clone, PartialEq)]
pub enum VisualGeometry {
    /// A box with these full side lengths (m).
    Box {
        /// Side lengths along x, y, z (m), each > 0.
        size: Vec3,
    },
    /// A cylinder along z.
    Cylinder {
        /// Radius (m), > 0.
        radius: f64,
        /// Length (m), > 0.
        length: f64,
    },
    /// A capsule along z (cylinder of `length` with hemispherical caps).
    Capsule {
        /// Radius (m), > 0.
        radius: f64,
        /// Length of the cylindrical part (m), ≥ 0.
        length: f64,
    },
    /// A sphere.
    Sphere {
        /// Radius (m), > 0.
        radius: f64,
    },
    /// A mesh file named by the URDF.
    Mesh {
        /// The file name exactly as written (`file://` or a path relative to the URDF).
        filename: String,
        /// Scale per axis (1, 1, 1 when not given), each > 0.
        scale: Vec3,
    },
}

/// One `<visual>` of a link.
#[derive(Debug, Clone, PartialEq)]
pub struct Visual {
    /// The link it belongs to: an index into [`crate::Model::frames`].
    pub frame: usize,
    /// `ˡⁱⁿᵏM_visual`: the `<origin>` of the visual in the link frame.
    pub origin: Transform,
    /// The shape.
    pub geometry: VisualGeometry,
    /// `<material><color rgba>` when given, each in [0, 1].
    pub rgba: Option<[f64; 4]>,
}

/// The visuals of `link` (frame index `frame`), validated: finite numbers, positive sizes, colours
/// in [0, 1]; errors name the link and the field.
/// A `<material>` without a colour takes the colour of the robot-level `<material>` of its name.
pub(crate) fn link_visuals(
    link: &urdf_rs::Link,
    frame: usize,
    materials: &[urdf_rs::Material],
    label: &str,
) -> Result<Vec<Visual>, ModelError> {
    let mut out = Vec::with_capacity(link.visual.len());
    for (k, v) in link.visual.iter().enumerate() {
        let el = format!("link `{}` <visual> {}", link.name, k + 1);
        check_finite(label, &el, "origin xyz", &v.origin.xyz.0)?;
        check_finite(label, &el, "origin rpy", &v.origin.rpy.0)?;
        let bad = |field: &str, message: String| ModelError::InvalidVisual {
            source_label: label.to_owned(),
            element: el.clone(),
            field: field.to_owned(),
            message,
        };
        let positive = |field: &str, x: f64| {
            check_finite(label, &el, field, &[x])?;
            if x > 0.0 {
                Ok(x)
            } else {
                Err(bad(field, format!("must be > 0, got {x}")))
            }
        };
        let geometry = match &v.geometry {
            urdf_rs::Geometry::Box { size } => {
                for x in size.0 {
                    positive("box size", x)?;
                }
                VisualGeometry::Box {
                    size: Vec3::from(size.0),
                }
            }
            urdf_rs::Geometry::Cylinder { radius, length } => VisualGeometry::Cylinder {
                radius: positive("cylinder radius", *radius)?,
                length: positive("cylinder length", *length)?,
            },
            urdf_rs::Geometry::Capsule { radius, length } => {
                check_finite(label, &el, "capsule length", &[*length])?;
                if *length < 0.0 {
                    return Err(bad("capsule length", format!("must be >= 0, got {length}")));
                }
                VisualGeometry::Capsule {
                    radius: positive("capsule radius", *radius)?,
                    length: *length,
                }
            }
            urdf_rs::Geometry::Sphere { radius } => VisualGeometry::Sphere {
                radius: positive("sphere radius", *radius)?,
            },
            urdf_rs::Geometry::Mesh { filename, scale } => {
                let s = scale.map_or([1.0; 3], |s| s.0);
                for x in s {
                    positive("mesh scale", x)?;
                }
                if filename.trim().is_empty() {
                    return Err(bad("mesh filename", "is empty".into()));
                }
                VisualGeometry::Mesh {
                    filename: filename.clone(),
                    scale: Vec3::from(s),
                }
            }
        };
        let color = v.material.as_ref().and_then(|m| {
            m.color.as_ref().or_else(|| {
                materials
                    .iter()
                    .find(|g| g.name == m.name)
                    .and_then(|g| g.color.as_ref())
            })
        });
        let rgba = match color {
            None => None,
            Some(c) => {
                let c = c.rgba.0;
                check_finite(label, &el, "material color rgba", &c)?;
                if c.iter().any(|x| !(0.0..=1.0).contains(x)) {
                    return Err(bad(
                        "material color rgba",
                        format!("each entry must be in [0, 1], got {c:?}"),
                    ));
                }
                Some(c)
            }
        };
        out.push(Visual {
            frame,
            origin: pose_to_transform(v.origin.xyz.0, v.origin.rpy.0),
            geometry,
            rgba,
        });
    }
    Ok(out)
}
