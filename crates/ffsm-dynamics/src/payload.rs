//! Payload overrides (RON): a rigid body merged onto a named link or frame of a `Model` by the parallel-axis theorem.

use crate::checks::{
    check_body_finite, check_finite, check_mass_inertia, inertia_matrix, pose_to_transform,
};
use crate::{AppliedPayload, Model, ModelError};
use ffsm_spatial::{Mat3, SpatialInertia};
use serde::{Deserialize, Serialize};
use std::path::Path;

/// Rotational inertia about the payload's centre of mass, in the payload's
/// own axes (kg·m²); products of inertia default to 0 (principal axes).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PayloadInertia {
    /// `I_xx`.
    pub ixx: f64,
    /// `I_yy`.
    pub iyy: f64,
    /// `I_zz`.
    pub izz: f64,
    /// `I_xy` (0 if omitted).
    #[serde(default)]
    pub ixy: f64,
    /// `I_xz` (0 if omitted).
    #[serde(default)]
    pub ixz: f64,
    /// `I_yz` (0 if omitted).
    #[serde(default)]
    pub iyz: f64,
}

impl PayloadInertia {
    /// The symmetric 3×3 matrix.
    pub fn matrix(&self) -> Mat3 {
        inertia_matrix(self.ixx, self.ixy, self.ixz, self.iyy, self.iyz, self.izz)
    }
}

/// A rigid payload to merge onto a model, as written in a `.payload.ron` file:
///
/// ```ron
/// (
///     attach_to: "ee",              // any link or frame name of the model
///     mass: 2.5e4,                  // kg, > 0
///     inertia: (ixx: 6.34e5, iyy: 6.36e4, izz: 6.34e5),   // about the CoM, payload axes
///     com: (0.0, 0.0, 0.0),         // optional: CoM in the attach frame (m)
///     rpy: (0.0, 0.0, 0.0),         // optional: payload axes relative to the attach frame (URDF rpy, rad)
/// )
/// ```
///
/// The payload frame has its origin at `com` and axes `R = Rz(y)Ry(p)Rx(r)`
/// relative to the attach frame; `inertia` is given in those axes.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Payload {
    /// Name of the link or frame the payload is rigidly attached to.
    pub attach_to: String,
    /// Mass (kg).
    pub mass: f64,
    /// Rotational inertia about the centre of mass, payload axes.
    pub inertia: PayloadInertia,
    /// Centre of mass in the attach frame (m); default: its origin.
    #[serde(default)]
    pub com: [f64; 3],
    /// Orientation of the payload axes relative to the attach frame (URDF
    /// roll-pitch-yaw, rad); default: aligned.
    #[serde(default)]
    pub rpy: [f64; 3],
    /// Where the payload was read from (file path or label), for error messages.
    #[serde(skip)]
    pub source_label: String,
}

impl Payload {
    /// Reads and validates a payload RON file; errors name the file.
    pub fn from_ron_file(path: impl AsRef<Path>) -> Result<Payload, ModelError> {
        let path = path.as_ref();
        let label = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|error| ModelError::Io {
            source_label: label.clone(),
            error,
        })?;
        Payload::from_ron_str(&text, &label)
    }

    /// Parses and validates payload RON text; `source_label` names it in errors.
    pub fn from_ron_str(text: &str, source_label: &str) -> Result<Payload, ModelError> {
        let mut p: Payload = ron::from_str(text).map_err(|e| ModelError::RonParse {
            source_label: source_label.to_owned(),
            message: e.to_string(),
        })?;
        p.source_label = source_label.to_owned();
        p.validate()?;
        Ok(p)
    }

    /// The same payload with mass `mass` (kg) and its rotational inertia scaled by
    /// `mass / self.mass` (the family "inertia ∝ mass at fixed geometry": same centre of mass,
    /// same axes, uniform density), validated like a file's.
    pub fn with_mass(&self, mass: f64) -> Result<Payload, ModelError> {
        let s = mass / self.mass;
        let mut p = self.perturbed(s, s, [0.0; 3])?;
        // exactly the mass asked for (m₀ · (m / m₀) may differ from m in the last bit)
        p.mass = mass;
        p.validate()?;
        Ok(p)
    }

    /// The same payload with its mass scaled by `mass_scale`, its rotational inertia (about the
    /// centre of mass, payload axes) by `inertia_scale`, and `com_offset` (m, attach frame) added
    /// to its centre of mass; validated like a file's. A truth model's payload error
    /// (ffsm-planner's `truth` section) and [`Payload::with_mass`] are made this way.
    pub fn perturbed(
        &self,
        mass_scale: f64,
        inertia_scale: f64,
        com_offset: [f64; 3],
    ) -> Result<Payload, ModelError> {
        let mut p = self.clone();
        p.mass *= mass_scale;
        for v in [
            &mut p.inertia.ixx,
            &mut p.inertia.iyy,
            &mut p.inertia.izz,
            &mut p.inertia.ixy,
            &mut p.inertia.ixz,
            &mut p.inertia.iyz,
        ] {
            *v *= inertia_scale;
        }
        for (c, d) in p.com.iter_mut().zip(com_offset) {
            *c += d;
        }
        p.validate()?;
        Ok(p)
    }

    /// Checks the numbers: all finite, mass > 0, rotational inertia positive
    /// definite and obeying the triangle inequality.
    pub fn validate(&self) -> Result<(), ModelError> {
        let l = &self.source_label;
        check_finite(l, "payload", "mass", &[self.mass])?;
        let i = &self.inertia;
        check_finite(
            l,
            "payload",
            "inertia",
            &[i.ixx, i.iyy, i.izz, i.ixy, i.ixz, i.iyz],
        )?;
        check_finite(l, "payload", "com", &self.com)?;
        check_finite(l, "payload", "rpy", &self.rpy)?;
        check_mass_inertia(
            l,
            "payload field `mass`/`inertia`",
            self.mass,
            &i.matrix(),
            true,
        )
    }
}

impl Model {
    /// A new model with `payload` rigidly merged onto the body carrying its
    /// `attach_to` link or frame: the payload's spatial inertia is expressed in
    /// that body's frame and added to the body's (Featherstone 2008, eq. 2.65:
    /// the parallel-axis theorem; the link's own inertia is kept). The result
    /// records the payload, in the body frame, in [`Model::payload`].
    ///
    /// Errors: the payload's numbers are invalid, `attach_to` is unknown, or
    /// this model already carries a payload.
    pub fn with_payload(&self, payload: &Payload) -> Result<Model, ModelError> {
        payload.validate()?;
        if let Some(existing) = &self.payload {
            return Err(ModelError::PayloadAlreadyApplied {
                existing: existing.attached_to.clone(),
                new: payload.source_label.clone(),
            });
        }
        let frame = self
            .frame(&payload.attach_to)
            .ok_or_else(|| ModelError::UnknownFrame {
                source_label: payload.source_label.clone(),
                field: "payload field `attach_to`".to_owned(),
                name: payload.attach_to.clone(),
                known: self.frame_names().join(", "),
            })?;
        let frame_m_payload = pose_to_transform(payload.com, payload.rpy);
        let body_m_payload = frame.placement.compose(&frame_m_payload);
        let inertia = SpatialInertia::new(
            payload.mass,
            ffsm_spatial::Vec3::zeros(),
            payload.inertia.matrix(),
        )
        .transformed(&body_m_payload);
        let body = frame.body;
        let mut model = self.clone();
        model.bodies[body].inertia += inertia;
        let merged = &model.bodies[body];
        check_body_finite(
            &payload.source_label,
            &merged.name,
            &merged.inertia,
            &merged.placement,
        )?;
        check_finite(
            &payload.source_label,
            "the model with the payload",
            "total mass (overflow)",
            &[model.total_mass()],
        )?;
        model.payload = Some(AppliedPayload {
            attached_to: payload.attach_to.clone(),
            body,
            mass: inertia.mass,
            com: inertia.com,
            inertia: inertia.inertia_com,
        });
        Ok(model)
    }
}
