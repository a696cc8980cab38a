//! URDF → `Model`: tree building in depth-first file order, fixed-joint merging, and validation of every number read.

use crate::checks::{
    check_body_finite, check_finite, check_mass_inertia, inertia_matrix, pose_to_transform,
    unit_axis,
};
use crate::visual::link_visuals;
use crate::{Body, Frame, Joint, JointKind, JointLimits, Model, ModelError};
use ffsm_spatial::{SpatialInertia, Transform, Vec3};
use std::collections::HashMap;
use std::path::Path;

impl Model {
    /// Loads a model from a URDF file; errors name the file.
    ///
    /// See [`Model::from_urdf_str`] for what is read and checked.
    pub fn from_urdf_file(path: impl AsRef<Path>) -> Result<Model, ModelError> {
        let path = path.as_ref();
        let label = path.display().to_string();
        let xml = std::fs::read_to_string(path).map_err(|error| ModelError::Io {
            source_label: label.clone(),
            error,
        })?;
        Model::from_urdf_str(&xml, &label)
    }

    /// Builds a model from URDF text; `source_label` names the source in errors.
    ///
    /// - The root link (the one link that is no joint's child) is the base, body 0.
    /// - Bodies are numbered depth-first from the root, children in the file
    ///   order of their joints; body `i ≥ 1` is moved by joint `i − 1` of `q`.
    /// - `revolute`/`continuous` joints become [`JointKind::Revolute`],
    ///   `prismatic` [`JointKind::Prismatic`]; `fixed` joints are merged: the
    ///   child link's spatial inertia is expressed in the parent body's frame
    ///   and added (Featherstone 2008, eq. 2.65-2.66), and the child stays
    ///   available as a [`Frame`]. `floating`, `planar` and `spherical` are
    ///   rejected.
    /// - Every link becomes a frame of the same name.
    /// - Joint axes are normalized; a zero axis is an error.
    /// - Limits: `continuous` joints get `None`. A revolute/prismatic joint
    ///   needs `lower < upper` (URDF ≤ 1.1 reads a missing `<limit>` as 0..0,
    ///   which is rejected). An effort or velocity limit of 0 is read as "not
    ///   given" (`f64::INFINITY`): urdf-rs fills absent attributes with 0 before
    ///   URDF 1.2, and a zero limit would forbid all motion.
    /// - Masses must be ≥ 0 and finite; a link with mass has a positive
    ///   definite rotational inertia obeying the triangle inequality; a
    ///   massless link (no `<inertial>`) has zero inertia. A moving body with
    ///   no moving descendants must have positive mass after merging
    ///   ([`ModelError::MasslessLeafBody`]), as its joint would have no inertia.
    pub fn from_urdf_str(xml: &str, source_label: &str) -> Result<Model, ModelError> {
        // urdf-rs accepts any root element name (an SDF `<model>` would load): insist on `<robot>`.
        if let Some(root) = root_element_name(xml)
            && root != "robot"
        {
            return Err(ModelError::UrdfParse {
                source_label: source_label.to_owned(),
                message: format!("the root element is <{root}>, a URDF's is <robot>"),
            });
        }
        let robot = urdf_rs::read_from_string(xml).map_err(|e| ModelError::UrdfParse {
            source_label: source_label.to_owned(),
            // the parser's messages name no line or element: find them
            message: locate_urdf_error(xml).unwrap_or_else(|| {
                let m = e.to_string();
                m.strip_prefix("custom: ").map_or(m.clone(), str::to_owned)
            }),
        })?;
        build(&robot, source_label)
    }
}

/// URDF joint types (`<joint type>`).
const JOINT_TYPES: [&str; 7] = [
    "revolute",
    "continuous",
    "prismatic",
    "fixed",
    "floating",
    "planar",
    "spherical",
];

/// Attributes a URDF element cannot do without.
const REQUIRED_ATTRIBUTES: [(&str, &str); 6] = [
    ("link", "name"),
    ("joint", "name"),
    ("joint", "type"),
    ("parent", "link"),
    ("child", "link"),
    ("mass", "value"),
];

/// Numeric attributes of URDF elements and how many numbers each holds.
const NUMERIC_ATTRIBUTES: [(&str, &str, usize); 20] = [
    ("origin", "xyz", 3),
    ("origin", "rpy", 3),
    ("axis", "xyz", 3),
    ("mass", "value", 1),
    ("inertia", "ixx", 1),
    ("inertia", "ixy", 1),
    ("inertia", "ixz", 1),
    ("inertia", "iyy", 1),
    ("inertia", "iyz", 1),
    ("inertia", "izz", 1),
    ("limit", "lower", 1),
    ("limit", "upper", 1),
    ("limit", "effort", 1),
    ("limit", "velocity", 1),
    ("box", "size", 3),
    ("cylinder", "radius", 1),
    ("cylinder", "length", 1),
    ("sphere", "radius", 1),
    ("mesh", "scale", 3),
    ("color", "rgba", 4),
];

/// Where URDF text the parser refused goes wrong, as `line L, <element> of <link|joint "name">: …`:
/// an XML syntax error with its line and column, a required attribute missing, a joint type that
/// is not one, or a numeric attribute that is not the right count of numbers. `None` when none of these is found (the
/// parser's own message is used then). Reads the text with xml-rs, the reader urdf-rs uses.
fn locate_urdf_error(xml: &str) -> Option<String> {
    use xml::common::Position;
    use xml::reader::{EventReader, XmlEvent};
    let mut reader = EventReader::from_str(xml);
    // the innermost enclosing <link> or <joint> and its name
    let mut owners: Vec<(String, String)> = Vec::new();
    let mut depth_of_owner: Vec<usize> = Vec::new();
    let mut depth = 0usize;
    loop {
        let ev = match reader.next() {
            Ok(ev) => ev,
            Err(e) => {
                let p = e.position();
                return Some(format!(
                    "line {}, column {}: {}",
                    p.row + 1,
                    p.column + 1,
                    e.msg()
                ));
            }
        };
        let line = reader.position().row + 1;
        match ev {
            XmlEvent::StartElement {
                name, attributes, ..
            } => {
                depth += 1;
                let el = name.local_name;
                let attr = |k: &str| {
                    attributes
                        .iter()
                        .find(|a| a.name.local_name == k)
                        .map(|a| a.value.clone())
                };
                // the enclosing link or joint (for a <link> or <joint> itself: none)
                let whose = owners
                    .last()
                    .map_or(String::new(), |(k, n)| format!(" of {k} \"{n}\""));
                if el == "link" || el == "joint" {
                    owners.push((el.clone(), attr("name").unwrap_or_default()));
                    depth_of_owner.push(depth);
                }
                for (e, a) in REQUIRED_ATTRIBUTES {
                    if el == e && attr(a).is_none() {
                        return Some(format!(
                            "line {line}, <{el}>{whose}: attribute `{a}` is missing"
                        ));
                    }
                }
                if el == "joint"
                    && let Some(t) = attr("type")
                    && !JOINT_TYPES.contains(&t.as_str())
                {
                    return Some(format!(
                        "line {line}, <joint name=\"{}\">: type \"{t}\" is not a URDF joint type ({})",
                        attr("name").unwrap_or_default(),
                        JOINT_TYPES.join(", ")
                    ));
                }
                for (e, a, count) in NUMERIC_ATTRIBUTES {
                    if el != e {
                        continue;
                    }
                    let Some(v) = attr(a) else { continue };
                    let parts: Vec<&str> = v.split_whitespace().collect();
                    let numbers = parts.iter().all(|x| x.parse::<f64>().is_ok());
                    if !numbers || parts.len() != count {
                        return Some(format!(
                            "line {line}, <{el}>{whose}: attribute `{a}` = \"{v}\" is not {}",
                            if count == 1 {
                                "a number".to_string()
                            } else {
                                format!("{count} numbers")
                            }
                        ));
                    }
                }
            }
            XmlEvent::EndElement { .. } => {
                if depth_of_owner.last() == Some(&depth) {
                    depth_of_owner.pop();
                    owners.pop();
                }
                depth = depth.saturating_sub(1);
            }
            XmlEvent::EndDocument => return None,
            _ => {}
        }
    }
}

/// The name of the document's root element: the first tag after the XML declaration,
/// processing instructions, comments and the DOCTYPE. `None` when the text has no such tag
/// (urdf-rs then reports the parse error itself).
fn root_element_name(xml: &str) -> Option<&str> {
    let mut rest = xml.trim_start_matches('\u{feff}');
    loop {
        rest = rest.trim_start();
        if let Some(r) = rest.strip_prefix("<?") {
            rest = &r[r.find("?>")? + 2..];
        } else if let Some(r) = rest.strip_prefix("<!--") {
            rest = &r[r.find("-->")? + 3..];
        } else if let Some(r) = rest.strip_prefix("<!") {
            rest = &r[r.find('>')? + 1..];
        } else {
            let r = rest.strip_prefix('<')?;
            let end = r
                .find(|c: char| c.is_whitespace() || c == '>' || c == '/')
                .unwrap_or(r.len());
            return Some(&r[..end]);
        }
    }
}

/// One URDF joint after validation.
struct LinkEdge {
    /// Joint name.
    name: String,
    /// Child link index.
    child: usize,
    /// Joint origin `ᵖᵃʳᵉⁿᵗ ˡⁱⁿᵏM_joint`.
    origin: Transform,
    /// `None` for a fixed joint.
    moving: Option<(JointKind, Vec3, Option<JointLimits>)>,
}

/// One pending visit of the depth-first traversal.
struct Visit {
    link: usize,
    /// The joint leading here, as an index into the edges (`None` for the root).
    via: Option<usize>,
    /// The body the parent link belongs to.
    parent_body: usize,
    /// `ᵇᵒᵈʸM_parentlink` of the parent link.
    body_m_parent_link: Transform,
}

fn link_inertia(link: &urdf_rs::Link, label: &str) -> Result<SpatialInertia, ModelError> {
    let el = format!("link `{}` <inertial>", link.name);
    let inertial = &link.inertial;
    check_finite(label, &el, "origin xyz", &inertial.origin.xyz.0)?;
    check_finite(label, &el, "origin rpy", &inertial.origin.rpy.0)?;
    check_finite(label, &el, "mass value", &[inertial.mass.value])?;
    let i = &inertial.inertia;
    check_finite(
        label,
        &el,
        "inertia",
        &[i.ixx, i.ixy, i.ixz, i.iyy, i.iyz, i.izz],
    )?;
    let rot_inertia = inertia_matrix(i.ixx, i.ixy, i.ixz, i.iyy, i.iyz, i.izz);
    check_mass_inertia(label, &el, inertial.mass.value, &rot_inertia, false)?;
    // The inertia is given in the <inertial><origin> frame; express it in the link frame.
    let link_m_inertial = pose_to_transform(inertial.origin.xyz.0, inertial.origin.rpy.0);
    Ok(
        SpatialInertia::new(inertial.mass.value, Vec3::zeros(), rot_inertia)
            .transformed(&link_m_inertial),
    )
}

fn joint_edge(joint: &urdf_rs::Joint, child: usize, label: &str) -> Result<LinkEdge, ModelError> {
    let el = format!("joint `{}`", joint.name);
    check_finite(label, &el, "origin xyz", &joint.origin.xyz.0)?;
    check_finite(label, &el, "origin rpy", &joint.origin.rpy.0)?;
    let origin = pose_to_transform(joint.origin.xyz.0, joint.origin.rpy.0);
    let kind = match joint.joint_type {
        urdf_rs::JointType::Fixed => None,
        urdf_rs::JointType::Revolute | urdf_rs::JointType::Continuous => Some(JointKind::Revolute),
        urdf_rs::JointType::Prismatic => Some(JointKind::Prismatic),
        ref other => {
            return Err(ModelError::UnsupportedJoint {
                source_label: label.to_owned(),
                joint: joint.name.clone(),
                kind: format!("{other:?}").to_lowercase(),
            });
        }
    };
    let moving = match kind {
        None => None,
        Some(kind) => {
            let a = joint.axis.xyz.0;
            check_finite(label, &el, "axis xyz", &a)?;
            let Some(axis) = unit_axis(a) else {
                return Err(ModelError::ZeroAxis {
                    source_label: label.to_owned(),
                    joint: joint.name.clone(),
                    axis: a,
                });
            };
            let limits = if joint.joint_type == urdf_rs::JointType::Continuous {
                None
            } else {
                let l = &joint.limit;
                for (field, v) in [
                    ("limit lower", l.lower),
                    ("limit upper", l.upper),
                    ("limit effort", l.effort),
                    ("limit velocity", l.velocity),
                ] {
                    // ±∞ means "no limit" (URDF 1.2 writes omitted limits so); NaN is an error.
                    if v.is_nan() {
                        return Err(ModelError::NonFinite {
                            source_label: label.to_owned(),
                            element: el.clone(),
                            field: field.to_owned(),
                            value: v,
                        });
                    }
                }
                // NaN was rejected above.
                if l.lower >= l.upper {
                    return Err(ModelError::InvalidLimits {
                        source_label: label.to_owned(),
                        joint: joint.name.clone(),
                        lower: l.lower,
                        upper: l.upper,
                    });
                }
                for (field, v) in [("effort", l.effort), ("velocity", l.velocity)] {
                    if v < 0.0 {
                        return Err(ModelError::NegativeLimit {
                            source_label: label.to_owned(),
                            joint: joint.name.clone(),
                            field,
                            value: v,
                        });
                    }
                }
                let given = |v: f64| if v == 0.0 { f64::INFINITY } else { v };
                Some(JointLimits {
                    lower: l.lower,
                    upper: l.upper,
                    effort: given(l.effort),
                    velocity: given(l.velocity),
                })
            };
            Some((kind, axis, limits))
        }
    };
    Ok(LinkEdge {
        name: joint.name.clone(),
        child,
        origin,
        moving,
    })
}

fn build(robot: &urdf_rs::Robot, label: &str) -> Result<Model, ModelError> {
    if robot.links.is_empty() {
        return Err(ModelError::NoLinks {
            source_label: label.to_owned(),
        });
    }
    let mut link_index: HashMap<&str, usize> = HashMap::new();
    for (i, link) in robot.links.iter().enumerate() {
        if link_index.insert(link.name.as_str(), i).is_some() {
            return Err(ModelError::DuplicateName {
                source_label: label.to_owned(),
                kind: "link",
                name: link.name.clone(),
            });
        }
    }
    let inertias = robot
        .links
        .iter()
        .map(|l| link_inertia(l, label))
        .collect::<Result<Vec<_>, _>>()?;

    let mut joint_names: HashMap<&str, ()> = HashMap::new();
    // parent_of[child link] = joint index; children[parent link] = edge indices in file order.
    let mut parent_of: Vec<Option<usize>> = vec![None; robot.links.len()];
    let mut children: Vec<Vec<usize>> = vec![Vec::new(); robot.links.len()];
    let mut edges: Vec<LinkEdge> = Vec::with_capacity(robot.joints.len());
    for (j, joint) in robot.joints.iter().enumerate() {
        if joint_names.insert(joint.name.as_str(), ()).is_some() {
            return Err(ModelError::DuplicateName {
                source_label: label.to_owned(),
                kind: "joint",
                name: joint.name.clone(),
            });
        }
        let lookup = |name: &str, what: &str| {
            link_index
                .get(name)
                .copied()
                .ok_or_else(|| ModelError::UnknownLink {
                    source_label: label.to_owned(),
                    element: format!("joint `{}` <{what} link>", joint.name),
                    link: name.to_owned(),
                })
        };
        let parent = lookup(&joint.parent.link, "parent")?;
        let child = lookup(&joint.child.link, "child")?;
        if let Some(first) = parent_of[child] {
            return Err(ModelError::MultipleParents {
                source_label: label.to_owned(),
                link: joint.child.link.clone(),
                first: robot.joints[first].name.clone(),
                second: joint.name.clone(),
            });
        }
        parent_of[child] = Some(j);
        children[parent].push(j);
        edges.push(joint_edge(joint, child, label)?);
    }

    let roots: Vec<usize> = (0..robot.links.len())
        .filter(|&i| parent_of[i].is_none())
        .collect();
    let root = match roots.as_slice() {
        [] => {
            return Err(ModelError::NoRoot {
                source_label: label.to_owned(),
            });
        }
        [r] => *r,
        _ => {
            return Err(ModelError::SeveralRoots {
                source_label: label.to_owned(),
                roots: roots.iter().map(|&i| robot.links[i].name.clone()).collect(),
            });
        }
    };

    let mut bodies: Vec<Body> = Vec::new();
    let mut frames: Vec<Frame> = Vec::with_capacity(robot.links.len());
    let mut visited = vec![false; robot.links.len()];
    let mut stack = vec![Visit {
        link: root,
        via: None,
        parent_body: 0,
        body_m_parent_link: Transform::identity(),
    }];
    while let Some(v) = stack.pop() {
        visited[v.link] = true;
        let (body, body_m_link) = match v.via {
            None => {
                bodies.push(Body {
                    name: robot.links[v.link].name.clone(),
                    parent: None,
                    joint: None,
                    placement: Transform::identity(),
                    inertia: SpatialInertia::zero(),
                });
                (0, Transform::identity())
            }
            Some(e) => {
                let edge = &edges[e];
                let parent_m_joint = v.body_m_parent_link.compose(&edge.origin);
                match &edge.moving {
                    None => (v.parent_body, parent_m_joint),
                    Some((kind, axis, limits)) => {
                        bodies.push(Body {
                            name: robot.links[v.link].name.clone(),
                            parent: Some(v.parent_body),
                            joint: Some(Joint {
                                name: edge.name.clone(),
                                kind: *kind,
                                axis: *axis,
                                limits: *limits,
                            }),
                            placement: parent_m_joint,
                            inertia: SpatialInertia::zero(),
                        });
                        (bodies.len() - 1, Transform::identity())
                    }
                }
            }
        };
        bodies[body].inertia += inertias[v.link].transformed(&body_m_link);
        frames.push(Frame {
            name: robot.links[v.link].name.clone(),
            body,
            placement: body_m_link,
        });
        for &e in children[v.link].iter().rev() {
            stack.push(Visit {
                link: edges[e].child,
                via: Some(e),
                parent_body: body,
                body_m_parent_link: body_m_link,
            });
        }
    }

    let unreachable: Vec<String> = (0..robot.links.len())
        .filter(|&i| !visited[i])
        .map(|i| robot.links[i].name.clone())
        .collect();
    if !unreachable.is_empty() {
        return Err(ModelError::KinematicLoop {
            source_label: label.to_owned(),
            root: robot.links[root].name.clone(),
            links: unreachable,
        });
    }

    for b in &bodies {
        check_body_finite(label, &b.name, &b.inertia, &b.placement)?;
    }
    for f in &frames {
        check_finite(
            label,
            &format!("frame `{}` (after merging fixed links)", f.name),
            "placement (overflow)",
            f.placement.trans.as_slice(),
        )?;
    }
    let total: f64 = bodies.iter().map(|b| b.inertia.mass).sum();
    check_finite(label, "the model", "total mass (overflow)", &[total])?;

    let mut has_child = vec![false; bodies.len()];
    for b in &bodies {
        if let Some(p) = b.parent {
            has_child[p] = true;
        }
    }
    for (i, b) in bodies.iter().enumerate() {
        if has_child[i] || b.inertia.mass > 0.0 {
            continue;
        }
        match &b.joint {
            Some(j) => {
                return Err(ModelError::MasslessLeafBody {
                    source_label: label.to_owned(),
                    body: b.name.clone(),
                    joint: j.name.clone(),
                });
            }
            None => {
                return Err(ModelError::NonPositiveMass {
                    source_label: label.to_owned(),
                    element: format!("link `{}` (the only body)", b.name),
                    mass: b.inertia.mass,
                    reason: "a model made of one massless body has no dynamics",
                });
            }
        }
    }

    let mut visuals = Vec::new();
    for link in &robot.links {
        // Every link was visited above, so every link has its frame.
        if let Some(f) = frames.iter().position(|f| f.name == link.name) {
            visuals.extend(link_visuals(link, f, &robot.materials, label)?);
        }
    }

    Ok(Model {
        name: robot.name.clone(),
        bodies,
        frames,
        payload: None,
        visuals,
    })
}
