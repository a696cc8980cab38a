//! A validating constructor that assembles a `Model` from bodies given in tree order (used by tests and loaders).

use crate::{Body, DynamicsError, Frame, Model};

/// Assembles `Model { name, bodies, frames, payload: None }` from bodies in tree
/// order, checking the invariants every algorithm relies on: body 0 is the
/// base (no parent, no joint), every other body `i` has a parent `< i` and a
/// joint with a unit axis, placements are finite rigid transforms, inertias
/// have finite non-negative mass and a symmetric rotational inertia, and every
/// frame is attached to an existing body.
///
/// Not part of the stable API: the URDF loader is the normal way to build a model.
#[doc(hidden)]
pub fn model_from_bodies(
    name: &str,
    bodies: Vec<Body>,
    frames: Vec<Frame>,
) -> Result<Model, DynamicsError> {
    let bad = |i: usize, b: &Body, reason: String| DynamicsError::InvalidModel {
        body: i,
        name: b.name.clone(),
        reason,
    };
    if bodies.is_empty() {
        return Err(DynamicsError::InvalidModel {
            body: 0,
            name: String::new(),
            reason: "the model has no bodies".into(),
        });
    }
    for (i, b) in bodies.iter().enumerate() {
        match (i, b.parent, &b.joint) {
            (0, None, None) => {}
            (0, _, _) => {
                return Err(bad(
                    i,
                    b,
                    "the base must have neither parent nor joint".into(),
                ));
            }
            (_, Some(p), Some(j)) => {
                if p >= i {
                    return Err(bad(i, b, format!("parent {p} is not before the body")));
                }
                let n = j.axis.norm();
                if !n.is_finite() || (n - 1.0).abs() > 1e-9 {
                    return Err(bad(i, b, format!("joint axis has norm {n}, expected 1")));
                }
            }
            _ => {
                return Err(bad(
                    i,
                    b,
                    "a non-base body needs a parent and a joint".into(),
                ));
            }
        }
        if !b.placement.is_finite() {
            return Err(bad(i, b, "placement is not finite".into()));
        }
        let r = &b.placement.rot;
        let orth = (r.transpose() * r - nalgebra::Matrix3::identity()).norm();
        if orth > 1e-9 || r.determinant() < 0.0 {
            return Err(bad(i, b, "placement rotation is not a rotation".into()));
        }
        let inertia = &b.inertia;
        if !inertia.is_finite() || inertia.mass < 0.0 {
            return Err(bad(
                i,
                b,
                "inertia has a negative or non-finite mass".into(),
            ));
        }
        let ic = &inertia.inertia_com;
        if (ic - ic.transpose()).norm() > 1e-9 * (1.0 + ic.norm()) {
            return Err(bad(i, b, "rotational inertia is not symmetric".into()));
        }
    }
    for f in &frames {
        if f.body >= bodies.len() || !f.placement.is_finite() {
            return Err(DynamicsError::InvalidModel {
                body: f.body,
                name: f.name.clone(),
                reason: "frame attached to a missing body or with a non-finite placement".into(),
            });
        }
    }
    Ok(Model {
        name: name.to_string(),
        bodies,
        frames,
        payload: None,
        visuals: Vec::new(),
    })
}
