//! Malformed-input corpus beyond `load_errors.rs` (tests/corpus/urdf, tests/corpus/payload): each file must fail with the specific `ModelError` variant, a message naming the file and the element or field, and no panic.

use ffsm_dynamics::{Model, ModelError, Payload};
use std::path::PathBuf;

fn corpus(rel: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../tests/corpus")
        .join(rel)
}

fn ffsm7() -> Model {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../robots/ffsm7.urdf");
    match Model::from_urdf_file(&path) {
        Ok(m) => m,
        Err(e) => panic!("robots/ffsm7.urdf: {e}"),
    }
}

/// Loads `tests/corpus/<rel>` with `load`, which must fail (without panicking);
/// checks the message names the file and contains every `part`.
fn expect_err<T>(
    rel: &str,
    load: fn(PathBuf) -> Result<T, ModelError>,
    parts: &[&str],
) -> ModelError {
    let path = corpus(rel);
    let err = match load(path.clone()) {
        Ok(_) => panic!("{rel} loaded without error"),
        Err(e) => e,
    };
    let msg = err.to_string();
    eprintln!("{rel}: {msg}");
    assert!(
        msg.contains(&path.display().to_string()),
        "message does not name the file: {msg}"
    );
    for p in parts {
        assert!(msg.contains(p), "message lacks `{p}`: {msg}");
    }
    err
}

fn urdf(name: &str, parts: &[&str]) -> ModelError {
    expect_err(&format!("urdf/{name}"), Model::from_urdf_file, parts)
}

fn payload(name: &str, parts: &[&str]) -> ModelError {
    expect_err(&format!("payload/{name}"), Payload::from_ron_file, parts)
}

#[test]
fn spherical_joint_unsupported() {
    let e = urdf("spherical_joint.urdf", &["joint `ball`", "spherical"]);
    assert!(
        matches!(&e, ModelError::UnsupportedJoint { joint, kind, .. } if joint == "ball" && kind == "spherical"),
        "{e:?}"
    );
}

#[test]
fn nan_mass() {
    let e = urdf("nan_mass.urdf", &["link `arm` <inertial>", "mass value"]);
    assert!(
        matches!(&e, ModelError::NonFinite { field, value, .. } if field == "mass value" && value.is_nan()),
        "{e:?}"
    );
}

#[test]
fn nan_inertia() {
    let e = urdf("nan_inertia.urdf", &["link `arm` <inertial>", "`inertia`"]);
    assert!(
        matches!(&e, ModelError::NonFinite { field, value, .. } if field == "inertia" && value.is_nan()),
        "{e:?}"
    );
}

#[test]
fn nan_axis() {
    let e = urdf("nan_axis.urdf", &["joint `spin`", "axis xyz"]);
    assert!(
        matches!(&e, ModelError::NonFinite { field, value, .. } if field == "axis xyz" && value.is_nan()),
        "{e:?}"
    );
}

#[test]
fn nan_limit() {
    let e = urdf("nan_limit.urdf", &["joint `spin`", "limit lower"]);
    assert!(
        matches!(&e, ModelError::NonFinite { field, value, .. } if field == "limit lower" && value.is_nan()),
        "{e:?}"
    );
}

#[test]
fn off_diagonal_inertia_not_positive_definite() {
    // ixx = iyy = izz = 1, ixy = 2: eigenvalues -1, 1, 3.
    let e = urdf(
        "inertia_off_diagonal_not_pd.urdf",
        &["link `arm` <inertial>", "positive definite"],
    );
    let ModelError::InertiaNotPositiveDefinite { moments, .. } = e else {
        panic!("{e:?}")
    };
    for (got, want) in moments.iter().zip([-1.0, 1.0, 3.0]) {
        assert!(
            approx::abs_diff_eq!(*got, want, epsilon = 1e-12),
            "{moments:?}"
        );
    }
}

#[test]
fn unknown_parent_link() {
    let e = urdf(
        "unknown_parent.urdf",
        &["joint `spin` <parent link>", "`torso`"],
    );
    assert!(
        matches!(&e, ModelError::UnknownLink { link, .. } if link == "torso"),
        "{e:?}"
    );
}

#[test]
fn single_massless_link() {
    let e = urdf("zero_mass_only_link.urdf", &["link `base`", "no dynamics"]);
    assert!(
        matches!(e, ModelError::NonPositiveMass { mass, .. } if mass == 0.0),
        "{e:?}"
    );
}

#[test]
fn self_loop_joint() {
    // `arm` is the child of `spin` and of `selfie` (its own parent).
    let e = urdf("self_loop.urdf", &["`arm`", "`spin`", "`selfie`"]);
    assert!(
        matches!(&e, ModelError::MultipleParents { link, .. } if link == "arm"),
        "{e:?}"
    );
}

#[test]
fn xml_level_errors_are_parse_errors() {
    for name in [
        "empty_file.urdf",
        "not_a_robot.urdf",
        "missing_attribute.urdf",
        "bad_number.urdf",
    ] {
        let e = urdf(name, &["malformed URDF"]);
        let ModelError::UrdfParse { message, .. } = &e else {
            panic!("{name}: {e:?}")
        };
        assert!(!message.is_empty(), "{name}: empty parser message");
    }
}

#[test]
fn payload_rpy_nan() {
    let e = payload("rpy_nan.ron", &["payload", "`rpy`"]);
    assert!(
        matches!(&e, ModelError::NonFinite { field, value, .. } if field == "rpy" && value.is_nan()),
        "{e:?}"
    );
}

#[test]
fn payload_inertia_inf() {
    let e = payload("inertia_inf.ron", &["payload", "`inertia`"]);
    assert!(
        matches!(&e, ModelError::NonFinite { field, value, .. } if field == "inertia" && value.is_infinite()),
        "{e:?}"
    );
}

#[test]
fn payload_negative_mass() {
    let e = payload("negative_mass.ron", &["payload field `mass`", "negative"]);
    assert!(
        matches!(e, ModelError::NonPositiveMass { mass, .. } if mass == -1.0),
        "{e:?}"
    );
}

#[test]
fn payload_products_not_positive_definite() {
    let e = payload(
        "products_not_pd.ron",
        &["payload field", "positive definite"],
    );
    assert!(
        matches!(e, ModelError::InertiaNotPositiveDefinite { moments, .. } if moments[0] < 0.0),
        "{e:?}"
    );
}

/// RON-level errors: a `RonParse` whose message carries the position as `line:column`
/// and names what is wrong.
fn ron_err(name: &str, position: &str, what: &str) {
    let e = payload(name, &["malformed payload RON", position, what]);
    assert!(matches!(e, ModelError::RonParse { .. }), "{name}: {e:?}");
}

#[test]
fn payload_syntax_error_reports_line_and_column() {
    // The missing comma after `mass: 1.0` on line 3 is seen at the start of line 4.
    ron_err("syntax_error.ron", "4:5", "Expected comma");
}

#[test]
fn payload_wrong_type() {
    ron_err("wrong_type.ron", "3:10", "Expected float");
}

#[test]
fn payload_com_wrong_arity() {
    ron_err("com_wrong_arity.ron", "5:", "length 3");
}

#[test]
fn payload_missing_fields() {
    ron_err(
        "missing_inertia.ron",
        "4:1",
        "missing field named `inertia`",
    );
    ron_err(
        "missing_attach_to.ron",
        "4:1",
        "missing field named `attach_to`",
    );
}

#[test]
fn payload_unknown_nested_field() {
    // deny_unknown_fields holds inside `inertia` too: a misspelt product is refused.
    ron_err("unknown_inertia_field.ron", "4:", "iyx");
}

#[test]
fn payload_trailing_garbage_and_empty_file() {
    ron_err("trailing_garbage.ron", "5:2", "trailing");
    ron_err("empty_file.ron", "1:1", "Payload");
}

#[test]
fn valid_offset_payload_applies_and_conserves_mass() {
    let path = corpus("payload/valid_offset.ron");
    let p = match Payload::from_ron_file(&path) {
        Ok(p) => p,
        Err(e) => panic!("{e}"),
    };
    let model = ffsm7();
    let loaded = match model.with_payload(&p) {
        Ok(m) => m,
        Err(e) => panic!("{e}"),
    };
    let dm = loaded.total_mass() - model.total_mass();
    assert!(
        approx::abs_diff_eq!(dm, 120.0, epsilon = 1e-9 * loaded.total_mass()),
        "{dm}"
    );
    let applied = loaded.payload().map(|a| a.attached_to.clone());
    assert_eq!(applied.as_deref(), Some("link4"));
}
