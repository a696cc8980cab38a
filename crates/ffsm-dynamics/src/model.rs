//! The immutable robot `Model`: a kinematic tree of rigid bodies joined by one-DOF joints, plus named frames.

use ffsm_spatial::{Mat3, Motion, SpatialInertia, Transform, Vec3, skew};

/// The kind of a one-degree-of-freedom joint (Featherstone 2008, §4.4, Table 4.1).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum JointKind {
    /// Rotation about `axis`; URDF `revolute` and `continuous`.
    Revolute,
    /// Translation along `axis`; URDF `prismatic`.
    Prismatic,
}

/// Joint limits as read from the URDF `<limit>` element (absent for `continuous`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JointLimits {
    /// Lower position limit (rad or m).
    pub lower: f64,
    /// Upper position limit (rad or m).
    pub upper: f64,
    /// Effort limit (N·m or N); `f64::INFINITY` when not given.
    pub effort: f64,
    /// Velocity limit (rad/s or m/s); `f64::INFINITY` when not given.
    pub velocity: f64,
}

/// The actuated joint that connects a body to its parent.
#[derive(Debug, Clone, PartialEq)]
pub struct Joint {
    /// The URDF joint name.
    pub name: String,
    /// Revolute or prismatic.
    pub kind: JointKind,
    /// Unit axis in the child body's frame (the joint frame).
    pub axis: Vec3,
    /// Position/effort/velocity limits; `None` for a continuous joint.
    pub limits: Option<JointLimits>,
}

impl Joint {
    /// The joint transform `X_J(q)`: the child body frame at joint position
    /// `q` in the joint frame (the child frame at `q = 0`), Featherstone 2008
    /// §4.4 Table 4.1. Revolute: rotation by `q` about `axis` (Rodrigues,
    /// `R = 1 + sin q [a]× + (1 − cos q)[a]×²`); prismatic: translation `q·axis`.
    /// `axis` is assumed unit (the loader normalizes it).
    pub fn transform(&self, q: f64) -> Transform {
        match self.kind {
            JointKind::Revolute => {
                let k = skew(&self.axis);
                let (s, c) = q.sin_cos();
                Transform::from_rotation(Mat3::identity() + k * s + k * k * (1.0 - c))
            }
            JointKind::Prismatic => Transform::from_translation(self.axis * q),
        }
    }

    /// The motion subspace `S` (linear first) in the child body frame:
    /// `[0; a]` for revolute, `[a; 0]` for prismatic (Featherstone 2008, Table 4.1).
    pub fn motion_subspace(&self) -> Motion {
        match self.kind {
            JointKind::Revolute => Motion::new(Vec3::zeros(), self.axis),
            JointKind::Prismatic => Motion::new(self.axis, Vec3::zeros()),
        }
    }
}

/// One rigid body of the tree. Body 0 is the base (the URDF root link) and has
/// neither parent nor joint; every other body `i` has `parent < i` and the
/// actuated joint with index `i − 1` in `q`.
#[derive(Debug, Clone, PartialEq)]
pub struct Body {
    /// The URDF link name.
    pub name: String,
    /// Index of the parent body (`None` only for the base).
    pub parent: Option<usize>,
    /// The joint to the parent (`None` only for the base).
    pub joint: Option<Joint>,
    /// `ᵖᵃʳᵉⁿᵗMᵢ` at `q = 0`: the joint frame (= this body's frame) in the
    /// parent body's frame, including any fixed joints merged on the way.
    pub placement: Transform,
    /// The body's spatial inertia in its own frame, including merged fixed
    /// children and any payload attached to it.
    pub inertia: SpatialInertia,
}

/// A named frame rigidly attached to a body: every URDF link (merged or not)
/// gives one, and so may extra frames such as `ee`.
#[derive(Debug, Clone, PartialEq)]
pub struct Frame {
    /// The frame name (the URDF link name for link frames).
    pub name: String,
    /// The body the frame is fixed to.
    pub body: usize,
    /// `ᵇᵒᵈʸM_frame`: the frame's placement in the body frame.
    pub placement: Transform,
}

/// A payload as it was merged onto the model (all quantities in `link`'s body frame).
#[derive(Debug, Clone, PartialEq)]
pub struct AppliedPayload {
    /// The link or frame name the payload was attached to.
    pub attached_to: String,
    /// The body that received the payload.
    pub body: usize,
    /// Payload mass (kg).
    pub mass: f64,
    /// Payload centre of mass in the body frame (m).
    pub com: Vec3,
    /// Payload rotational inertia about its centre of mass, body-frame axes (kg·m²).
    pub inertia: nalgebra::Matrix3<f64>,
}

/// The robot model: never changed after construction (Pinocchio's Model/Data
/// split). Algorithms take `&Model` and write into a separate `Data`.
#[derive(Debug, Clone, PartialEq)]
pub struct Model {
    pub(crate) name: String,
    pub(crate) bodies: Vec<Body>,
    pub(crate) frames: Vec<Frame>,
    pub(crate) payload: Option<AppliedPayload>,
    /// Drawing only: no algorithm reads it.
    pub(crate) visuals: Vec<crate::Visual>,
}

impl Model {
    /// The robot name (URDF `<robot name>`).
    pub fn name(&self) -> &str {
        &self.name
    }
    /// All bodies, base first, in depth-first order (children in file order).
    pub fn bodies(&self) -> &[Body] {
        &self.bodies
    }
    /// All named frames.
    pub fn frames(&self) -> &[Frame] {
        &self.frames
    }
    /// Number of actuated joints `n` (= bodies − 1).
    pub fn nq(&self) -> usize {
        self.bodies.len() - 1
    }
    /// The joints in `q` order.
    pub fn joints(&self) -> impl Iterator<Item = &Joint> {
        self.bodies.iter().filter_map(|b| b.joint.as_ref())
    }
    /// Index of a frame by name.
    pub fn frame_index(&self, name: &str) -> Option<usize> {
        self.frames.iter().position(|f| f.name == name)
    }
    /// The URDF's `<visual>` elements, in link file order then visual order (empty for a model
    /// built from bodies). For drawing only: no algorithm reads them.
    pub fn visuals(&self) -> &[crate::Visual] {
        &self.visuals
    }
    /// The payload merged onto the model, if any.
    pub fn payload(&self) -> Option<&AppliedPayload> {
        self.payload.as_ref()
    }
    /// Total mass of all bodies (kg).
    pub fn total_mass(&self) -> f64 {
        self.bodies.iter().map(|b| b.inertia.mass).sum()
    }
    /// A frame by name (every URDF link, merged or not, is one).
    pub fn frame(&self, name: &str) -> Option<&Frame> {
        self.frames.iter().find(|f| f.name == name)
    }
    /// All frame names, in depth-first order.
    pub fn frame_names(&self) -> Vec<&str> {
        self.frames.iter().map(|f| f.name.as_str()).collect()
    }
    /// Index of a body by its (URDF link) name.
    pub fn body_index(&self, name: &str) -> Option<usize> {
        self.bodies.iter().position(|b| b.name == name)
    }
    /// The actuated joints' names in `q` order.
    pub fn joint_names(&self) -> Vec<&str> {
        self.joints().map(|j| j.name.as_str()).collect()
    }
    /// The base's spatial inertia in the base frame (body 0, including merged fixed links).
    pub fn base_inertia(&self) -> &SpatialInertia {
        // Invariant: the loader always creates body 0 (a URDF without links is rejected).
        &self.bodies[0].inertia
    }
}
