//! One test per `ModelError` the loaders can raise, on the malformed inputs in `tests/corpus/`: the variant and the message's file/element.

use ffsm_dynamics::{Model, ModelError, Payload};
use std::path::PathBuf;

fn corpus(rel: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../tests/corpus")
        .join(rel)
}

fn robot(rel: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../robots")
        .join(rel)
}

/// Loads a corpus URDF that must fail; returns the error and its message,
/// after checking the message names the file.
fn urdf_err(name: &str) -> (ModelError, String) {
    let path = corpus(&format!("urdf/{name}"));
    let err = match Model::from_urdf_file(&path) {
        Ok(_) => panic!("{name} loaded without error"),
        Err(e) => e,
    };
    let msg = err.to_string();
    eprintln!("{name}: {msg}");
    assert!(
        msg.contains(&path.display().to_string()),
        "message does not name the file: {msg}"
    );
    (err, msg)
}

fn payload_err(name: &str) -> (ModelError, String) {
    let path = corpus(&format!("payload/{name}"));
    let err = match Payload::from_ron_file(&path) {
        Ok(_) => panic!("{name} loaded without error"),
        Err(e) => e,
    };
    let msg = err.to_string();
    eprintln!("{name}: {msg}");
    assert!(
        msg.contains(&path.display().to_string()),
        "message does not name the file: {msg}"
    );
    (err, msg)
}

fn assert_names(msg: &str, parts: &[&str]) {
    for p in parts {
        assert!(msg.contains(p), "message lacks `{p}`: {msg}");
    }
}

#[test]
fn missing_file_is_io_error() {
    let path = corpus("urdf/does_not_exist.urdf");
    let err = Model::from_urdf_file(&path).unwrap_err();
    assert!(matches!(err, ModelError::Io { .. }), "{err:?}");
    assert_names(&err.to_string(), &["does_not_exist.urdf"]);
    let err = Payload::from_ron_file(corpus("payload/does_not_exist.ron")).unwrap_err();
    assert!(matches!(err, ModelError::Io { .. }), "{err:?}");
}

#[test]
fn malformed_xml() {
    let (e, msg) = urdf_err("malformed_xml.urdf");
    assert!(matches!(e, ModelError::UrdfParse { .. }), "{e:?}");
    assert_names(&msg, &["malformed URDF"]);
    // The parser's own message follows the colon.
    let ModelError::UrdfParse { message, .. } = e else {
        unreachable!()
    };
    assert!(!message.is_empty());
}

#[test]
fn no_links() {
    let (e, _) = urdf_err("no_links.urdf");
    assert!(matches!(e, ModelError::NoLinks { .. }), "{e:?}");
}

#[test]
fn unknown_link() {
    let (e, msg) = urdf_err("unknown_link.urdf");
    assert!(
        matches!(&e, ModelError::UnknownLink { link, .. } if link == "forearm"),
        "{e:?}"
    );
    assert_names(&msg, &["joint `shoulder` <child link>", "forearm"]);
}

#[test]
fn several_roots() {
    let (e, msg) = urdf_err("several_roots.urdf");
    assert!(
        matches!(&e, ModelError::SeveralRoots { roots, .. } if roots == &["base", "stray"]),
        "{e:?}"
    );
    assert_names(&msg, &["\"base\"", "\"stray\""]);
}

#[test]
fn no_root() {
    let (e, _) = urdf_err("no_root_loop.urdf");
    assert!(matches!(e, ModelError::NoRoot { .. }), "{e:?}");
}

#[test]
fn two_parents() {
    let (e, msg) = urdf_err("two_parents.urdf");
    assert!(
        matches!(&e, ModelError::MultipleParents { link, .. } if link == "tip"),
        "{e:?}"
    );
    assert_names(&msg, &["`tip`", "`j_tip_left`", "`j_tip_right`"]);
}

#[test]
fn disconnected_loop() {
    let (e, msg) = urdf_err("disconnected_loop.urdf");
    assert!(
        matches!(&e, ModelError::KinematicLoop { links, .. } if links == &["b", "c"]),
        "{e:?}"
    );
    assert_names(&msg, &["`base`", "kinematic loop"]);
}

#[test]
fn floating_and_planar_rejected() {
    let (e, msg) = urdf_err("floating_joint.urdf");
    assert!(
        matches!(&e, ModelError::UnsupportedJoint { kind, .. } if kind == "floating"),
        "{e:?}"
    );
    assert_names(&msg, &["`free_joint`", "floating"]);
    let (e, msg) = urdf_err("planar_joint.urdf");
    assert!(
        matches!(&e, ModelError::UnsupportedJoint { kind, .. } if kind == "planar"),
        "{e:?}"
    );
    assert_names(&msg, &["`plane_joint`"]);
}

#[test]
fn nan_origin() {
    let (e, msg) = urdf_err("nan_origin.urdf");
    assert!(
        matches!(&e, ModelError::NonFinite { field, value, .. } if field == "origin xyz" && value.is_nan()),
        "{e:?}"
    );
    assert_names(&msg, &["joint `elbow`", "origin xyz"]);
}

#[test]
fn infinite_mass() {
    let (e, msg) = urdf_err("inf_mass.urdf");
    assert!(
        matches!(&e, ModelError::NonFinite { field, .. } if field == "mass value"),
        "{e:?}"
    );
    assert_names(&msg, &["link `heavy` <inertial>", "mass value"]);
}

#[test]
fn negative_mass() {
    let (e, msg) = urdf_err("negative_mass.urdf");
    assert!(
        matches!(e, ModelError::NonPositiveMass { mass, .. } if mass == -2.0),
        "{e:?}"
    );
    assert_names(&msg, &["link `antimatter` <inertial>", "negative"]);
}

#[test]
fn massless_leaf_body() {
    // `finger` and its fixed child `finger_tip` have no <inertial>: the moving
    // leaf body `finger` has zero mass.
    let (e, msg) = urdf_err("massless_leaf.urdf");
    assert!(
        matches!(&e, ModelError::MasslessLeafBody { body, joint, .. } if body == "finger" && joint == "finger_joint"),
        "{e:?}"
    );
    assert_names(&msg, &["`finger`", "`finger_joint`"]);
}

#[test]
fn inertia_without_mass() {
    let (e, msg) = urdf_err("inertia_without_mass.urdf");
    assert!(matches!(e, ModelError::InertiaWithoutMass { .. }), "{e:?}");
    assert_names(&msg, &["link `ghost` <inertial>"]);
}

#[test]
fn inertia_not_positive_definite() {
    let (e, msg) = urdf_err("inertia_not_pd.urdf");
    assert!(
        matches!(e, ModelError::InertiaNotPositiveDefinite { moments, .. } if moments[0] < 0.0),
        "{e:?}"
    );
    assert_names(&msg, &["link `rod` <inertial>", "positive definite"]);
}

#[test]
fn inertia_triangle_inequality() {
    let (e, msg) = urdf_err("inertia_triangle.urdf");
    assert!(
        matches!(e, ModelError::InertiaTriangleInequality { .. }),
        "{e:?}"
    );
    assert_names(&msg, &["link `impossible` <inertial>", "triangle"]);
}

#[test]
fn zero_axis() {
    let (e, msg) = urdf_err("zero_axis.urdf");
    assert!(
        matches!(&e, ModelError::ZeroAxis { joint, .. } if joint == "spin"),
        "{e:?}"
    );
    assert_names(&msg, &["joint `spin` <axis xyz>"]);
}

#[test]
fn missing_and_inverted_limits() {
    let (e, msg) = urdf_err("missing_limit.urdf");
    assert!(
        matches!(&e, ModelError::InvalidLimits { joint, lower, upper, .. }
            if joint == "unlimited" && *lower == 0.0 && *upper == 0.0),
        "{e:?}"
    );
    assert_names(&msg, &["joint `unlimited` <limit>"]);
    let (e, msg) = urdf_err("inverted_limits.urdf");
    assert!(
        matches!(&e, ModelError::InvalidLimits { joint, lower, upper, .. }
            if joint == "backwards" && *lower == 0.5 && *upper == -0.5),
        "{e:?}"
    );
    assert_names(&msg, &["joint `backwards` <limit>"]);
}

#[test]
fn negative_effort() {
    let (e, msg) = urdf_err("negative_effort.urdf");
    assert!(
        matches!(&e, ModelError::NegativeLimit { joint, field, .. } if joint == "weak" && *field == "effort"),
        "{e:?}"
    );
    assert_names(&msg, &["joint `weak` <limit effort>"]);
}

#[test]
fn duplicate_names() {
    let (e, msg) = urdf_err("duplicate_link.urdf");
    assert!(
        matches!(&e, ModelError::DuplicateName { kind: "link", name, .. } if name == "arm"),
        "{e:?}"
    );
    assert_names(&msg, &["duplicate link name `arm`"]);
    let (e, msg) = urdf_err("duplicate_joint.urdf");
    assert!(
        matches!(&e, ModelError::DuplicateName { kind: "joint", name, .. } if name == "shoulder"),
        "{e:?}"
    );
    assert_names(&msg, &["duplicate joint name `shoulder`"]);
}

#[test]
fn string_loader_uses_the_label() {
    let err = Model::from_urdf_str("<robot name=\"x\"><link", "my-label").unwrap_err();
    assert!(matches!(err, ModelError::UrdfParse { .. }), "{err:?}");
    assert_names(&err.to_string(), &["`my-label`"]);
}

#[test]
fn payload_malformed_ron() {
    let (e, msg) = payload_err("malformed.ron");
    assert!(matches!(e, ModelError::RonParse { .. }), "{e:?}");
    // ron reports the position as line:column.
    assert_names(&msg, &["malformed payload RON", "5:"]);
}

#[test]
fn payload_unknown_field() {
    let (e, msg) = payload_err("unknown_field.ron");
    assert!(matches!(e, ModelError::RonParse { .. }), "{e:?}");
    assert_names(&msg, &["colour"]);
}

#[test]
fn payload_zero_mass() {
    let (e, msg) = payload_err("zero_mass.ron");
    assert!(
        matches!(e, ModelError::NonPositiveMass { mass, .. } if mass == 0.0),
        "{e:?}"
    );
    assert_names(&msg, &["payload field `mass`"]);
}

#[test]
fn payload_nonfinite_com() {
    let (e, msg) = payload_err("nonfinite_com.ron");
    assert!(
        matches!(&e, ModelError::NonFinite { field, .. } if field == "com"),
        "{e:?}"
    );
    assert_names(&msg, &["payload", "`com`"]);
}

#[test]
fn payload_not_positive_definite() {
    let (e, msg) = payload_err("not_positive_definite.ron");
    assert!(
        matches!(e, ModelError::InertiaNotPositiveDefinite { .. }),
        "{e:?}"
    );
    assert_names(&msg, &["payload field"]);
}

#[test]
fn payload_triangle_inequality() {
    let (e, msg) = payload_err("triangle.ron");
    assert!(
        matches!(e, ModelError::InertiaTriangleInequality { .. }),
        "{e:?}"
    );
    assert_names(&msg, &["payload field"]);
}

#[test]
fn payload_on_unknown_link() {
    let model = Model::from_urdf_file(robot("ffsm7.urdf")).unwrap();
    let path = corpus("payload/unknown_link.ron");
    let payload = Payload::from_ron_file(&path).unwrap();
    let e = model.with_payload(&payload).unwrap_err();
    assert!(
        matches!(&e, ModelError::UnknownFrame { name, .. } if name == "gripper"),
        "{e:?}"
    );
    let msg = e.to_string();
    assert_names(
        &msg,
        &[
            &path.display().to_string(),
            "`attach_to`",
            "`gripper`",
            "ee",
        ],
    );
}

#[test]
fn payload_applied_twice() {
    let model = Model::from_urdf_file(robot("ffsm7.urdf")).unwrap();
    let payload = Payload::from_ron_file(robot("ffsm7.payload.ron")).unwrap();
    let loaded = model.with_payload(&payload).unwrap();
    let e = loaded.with_payload(&payload).unwrap_err();
    assert!(
        matches!(&e, ModelError::PayloadAlreadyApplied { existing, .. } if existing == "ee"),
        "{e:?}"
    );
}

#[test]
fn wrong_configuration_length() {
    let model = Model::from_urdf_file(robot("ffsm7.urdf")).unwrap();
    let e = model.body_placements(&[0.0; 6]).unwrap_err();
    assert!(
        matches!(
            e,
            ModelError::ConfigurationLength {
                expected: 7,
                got: 6
            }
        ),
        "{e:?}"
    );
    let e = model.frame_placement(&[0.0; 7], "nowhere").unwrap_err();
    assert!(matches!(e, ModelError::UnknownFrame { .. }), "{e:?}");
}

/// URDF parse errors say where (issue 20 item 6): the line and the element — which link or
/// joint, which attribute — and carry no parser-internal "custom:" prefix.
#[test]
fn urdf_parse_errors_name_the_line_and_the_element() {
    let base = std::fs::read_to_string(corpus("../../crates/ffsm-planner/tests/data/planar2.urdf"))
        .unwrap();
    let cases = [
        (
            base.replacen("type=\"revolute\"", "type=\"prismatc\"", 1),
            "line 17, <joint name=\"joint1\">: type \"prismatc\" is not a URDF joint type",
        ),
        (
            base.replacen("<mass value=\"10\"/>", "<mass value=\"1O\"/>", 1),
            "line 9, <mass> of link \"link1\": attribute `value` = \"1O\" is not a number",
        ),
        (
            base.replacen("xyz=\"0.5 0 0\"", "xyz=\"0.5 0\"", 1),
            "<origin> of link \"link1\": attribute `xyz` = \"0.5 0\" is not 3 numbers",
        ),
        (
            base.replacen("</link>", "</lnk>", 1),
            "line 7, column 8: Unexpected closing tag",
        ),
        (
            base.replacen("<joint name=\"joint2\" ", "<joint ", 1),
            "<joint>: attribute `name` is missing",
        ),
    ];
    for (xml, needle) in cases {
        let e = Model::from_urdf_str(&xml, "my.urdf").unwrap_err();
        let msg = e.to_string();
        assert!(matches!(e, ModelError::UrdfParse { .. }), "{msg}");
        assert!(msg.contains(needle), "lacks {needle:?}: {msg}");
        assert!(msg.starts_with("`my.urdf`: malformed URDF: "), "{msg}");
        assert!(!msg.contains("custom:"), "{msg}");
    }
}
