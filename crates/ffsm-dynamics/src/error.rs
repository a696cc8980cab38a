//! The crate's error type: every failure to build a `Model` or apply a payload, naming the file and the element.

use thiserror::Error;

/// Why a model or payload could not be built. Every variant names the source
/// (the file path, or the label given to the `*_str` constructors) and, where
/// there is one, the URDF element or RON field at fault.
#[derive(Debug, Error)]
pub enum ModelError {
    /// The file could not be read.
    #[error("cannot read `{source_label}`: {error}")]
    Io {
        /// The path as given.
        source_label: String,
        /// The operating system's error.
        #[source]
        error: std::io::Error,
    },

    /// The URDF is not well-formed XML or does not match the URDF schema
    /// (the message is urdf-rs's).
    #[error("`{source_label}`: malformed URDF: {message}")]
    UrdfParse {
        /// File or label.
        source_label: String,
        /// The parser's message.
        message: String,
    },

    /// The payload RON does not parse or does not match the payload schema
    /// (the message is ron's, with line:column).
    #[error("`{source_label}`: malformed payload RON: {message}")]
    RonParse {
        /// File or label.
        source_label: String,
        /// The parser's message, with its position.
        message: String,
    },

    /// Two links or two joints share a name.
    #[error("`{source_label}`: duplicate {kind} name `{name}`")]
    DuplicateName {
        /// File or label.
        source_label: String,
        /// `"link"` or `"joint"`.
        kind: &'static str,
        /// The repeated name.
        name: String,
    },

    /// A joint names a link that does not exist.
    #[error("`{source_label}`: {element} names unknown link `{link}`")]
    UnknownLink {
        /// File or label.
        source_label: String,
        /// The referring element, e.g. ``joint `j1` <parent link>``.
        element: String,
        /// The missing link name.
        link: String,
    },

    /// A link or frame name the model does not have (a payload's `attach_to`, a frame lookup).
    #[error("`{source_label}`: {field} names unknown link or frame `{name}` (known: {known})")]
    UnknownFrame {
        /// The payload's file or label, or the model name for lookups.
        source_label: String,
        /// Where the name came from, e.g. ``payload field `attach_to` ``.
        field: String,
        /// The missing name.
        name: String,
        /// The model's frame names, comma separated.
        known: String,
    },

    /// The URDF has no link at all.
    #[error("`{source_label}`: the URDF has no <link>")]
    NoLinks {
        /// File or label.
        source_label: String,
    },

    /// More than one link is never a joint's child: the links form several trees.
    #[error(
        "`{source_label}`: several root links (links that are no joint's child): {roots:?}; a model needs exactly one (the base)"
    )]
    SeveralRoots {
        /// File or label.
        source_label: String,
        /// The root link names, in file order.
        roots: Vec<String>,
    },

    /// Every link is some joint's child: the joints close a loop and there is no base.
    #[error(
        "`{source_label}`: no root link: every link is some joint's child (the joints form a loop)"
    )]
    NoRoot {
        /// File or label.
        source_label: String,
    },

    /// A link is the child of two joints: a kinematic loop, which a tree model cannot represent.
    #[error(
        "`{source_label}`: link `{link}` is the child of two joints, `{first}` and `{second}` (kinematic loop)"
    )]
    MultipleParents {
        /// File or label.
        source_label: String,
        /// The link with two parents.
        link: String,
        /// The first joint naming it as child.
        first: String,
        /// The second joint naming it as child.
        second: String,
    },

    /// Links not reachable from the root (with one parent each, they form a closed loop).
    #[error(
        "`{source_label}`: links {links:?} are not connected to the root link `{root}` (kinematic loop)"
    )]
    KinematicLoop {
        /// File or label.
        source_label: String,
        /// The root link.
        root: String,
        /// The unreachable links.
        links: Vec<String>,
    },

    /// A joint type the model does not support (floating, planar, spherical).
    #[error(
        "`{source_label}`: joint `{joint}` has unsupported type `{kind}` (supported: revolute, continuous, prismatic, fixed)"
    )]
    UnsupportedJoint {
        /// File or label.
        source_label: String,
        /// The joint name.
        joint: String,
        /// The URDF type.
        kind: String,
    },

    /// A number is NaN or infinite where a finite value is required.
    #[error("`{source_label}`: {element}: `{field}` is not finite ({value})")]
    NonFinite {
        /// File or label.
        source_label: String,
        /// The element, e.g. ``link `l1` <inertial>``.
        element: String,
        /// The attribute or field, e.g. `origin xyz`.
        field: String,
        /// The offending value.
        value: f64,
    },

    /// A `<visual>` has a size, scale or colour out of range, or an empty mesh file name.
    #[error("`{source_label}`: {element}: `{field}` {message}")]
    InvalidVisual {
        /// File or label.
        source_label: String,
        /// The element, e.g. ``link `l1` <visual> 1``.
        element: String,
        /// The attribute, e.g. `box size`.
        field: String,
        /// What is wrong.
        message: String,
    },

    /// A mass is negative (links) or not positive (payloads).
    #[error("`{source_label}`: {element}: mass {mass} kg is not allowed ({reason})")]
    NonPositiveMass {
        /// File or label.
        source_label: String,
        /// The element or field.
        element: String,
        /// The mass read.
        mass: f64,
        /// Why it is rejected.
        reason: &'static str,
    },

    /// A moving body with no descendants has zero mass (after merging fixed
    /// children): its joint would have zero inertia and the free-floating
    /// mass matrix would be singular.
    #[error(
        "`{source_label}`: body `{body}` (moved by joint `{joint}`) has zero mass and no moving descendants: its joint would have no inertia; give link `{body}` an <inertial> or make the joint fixed"
    )]
    MasslessLeafBody {
        /// File or label.
        source_label: String,
        /// The body (link) name.
        body: String,
        /// The joint moving it.
        joint: String,
    },

    /// A massless link or payload declares a non-zero rotational inertia.
    #[error("`{source_label}`: {element}: zero mass but non-zero rotational inertia")]
    InertiaWithoutMass {
        /// File or label.
        source_label: String,
        /// The element or field.
        element: String,
    },

    /// A rotational inertia is not symmetric positive definite.
    #[error(
        "`{source_label}`: {element}: rotational inertia is not positive definite (principal moments {moments:?} kg·m²)"
    )]
    InertiaNotPositiveDefinite {
        /// File or label.
        source_label: String,
        /// The element or field.
        element: String,
        /// Principal moments, ascending.
        moments: [f64; 3],
    },

    /// Principal moments violate the triangle inequality `I₁ + I₂ ≥ I₃`
    /// (no real mass distribution has them).
    #[error(
        "`{source_label}`: {element}: principal moments {moments:?} kg·m² violate the triangle inequality I1 + I2 >= I3"
    )]
    InertiaTriangleInequality {
        /// File or label.
        source_label: String,
        /// The element or field.
        element: String,
        /// Principal moments, ascending.
        moments: [f64; 3],
    },

    /// A revolute or prismatic joint's axis is the zero vector.
    #[error("`{source_label}`: joint `{joint}` <axis xyz>: the axis is zero ({axis:?})")]
    ZeroAxis {
        /// File or label.
        source_label: String,
        /// The joint name.
        joint: String,
        /// The axis read.
        axis: [f64; 3],
    },

    /// A joint's position range is empty or inverted.
    #[error(
        "`{source_label}`: joint `{joint}` <limit>: lower {lower} and upper {upper} leave no motion (a missing <limit> reads as 0..0; use type=\"continuous\" for an unlimited revolute joint)"
    )]
    InvalidLimits {
        /// File or label.
        source_label: String,
        /// The joint name.
        joint: String,
        /// Lower limit read.
        lower: f64,
        /// Upper limit read.
        upper: f64,
    },

    /// A negative effort or velocity limit.
    #[error("`{source_label}`: joint `{joint}` <limit {field}>: {value} is negative")]
    NegativeLimit {
        /// File or label.
        source_label: String,
        /// The joint name.
        joint: String,
        /// `effort` or `velocity`.
        field: &'static str,
        /// The value read.
        value: f64,
    },

    /// `with_payload` on a model that already carries one.
    #[error(
        "payload from `{new}` cannot be applied: the model already carries the payload attached to `{existing}`; apply payloads to the payload-free model"
    )]
    PayloadAlreadyApplied {
        /// Where the present payload is attached.
        existing: String,
        /// The new payload's file or label.
        new: String,
    },

    /// A joint-space vector has the wrong length.
    #[error("configuration has {got} entries, the model has {expected} joints")]
    ConfigurationLength {
        /// The model's joint count.
        expected: usize,
        /// The length given.
        got: usize,
    },
}
