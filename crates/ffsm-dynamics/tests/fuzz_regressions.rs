//! Regression tests for the loader faults found while fuzzing (docs/fuzzing.md): finite inputs near `f64::MAX` that overflowed into a non-finite or zero-axis model; the inputs live in tests/corpus/fuzz-regressions/.

use ffsm_dynamics::{Model, ModelError, Payload};
use std::path::PathBuf;

fn input(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../tests/corpus/fuzz-regressions")
        .join(name)
}

fn ffsm7() -> Model {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../robots/ffsm7.urdf");
    match Model::from_urdf_file(&path) {
        Ok(m) => m,
        Err(e) => panic!("robots/ffsm7.urdf: {e}"),
    }
}

fn urdf_err(name: &str) -> (ModelError, String) {
    let path = input(name);
    let e = match Model::from_urdf_file(&path) {
        Ok(m) => panic!("{name} loaded (total mass {})", m.total_mass()),
        Err(e) => e,
    };
    let msg = e.to_string();
    eprintln!("{name}: {msg}");
    assert!(msg.contains(&path.display().to_string()), "{msg}");
    (e, msg)
}

/// Applies the payload file to ffsm7; it must parse but fail to apply (or to validate).
fn payload_err(name: &str) -> (ModelError, String) {
    let path = input(name);
    let e = match Payload::from_ron_file(&path) {
        Err(e) => e,
        Ok(p) => match ffsm7().with_payload(&p) {
            Ok(m) => panic!("{name} applied (total mass {})", m.total_mass()),
            Err(e) => e,
        },
    };
    let msg = e.to_string();
    eprintln!("{name}: {msg}");
    assert!(msg.contains(&path.display().to_string()), "{msg}");
    (e, msg)
}

#[test]
fn two_masses_of_1e308_overflow_the_total() {
    let (e, msg) = urdf_err("urdf_overflow_total_mass.urdf");
    assert!(
        matches!(&e, ModelError::NonFinite { value, .. } if value.is_infinite()),
        "{e:?}"
    );
    assert!(msg.contains("overflow"), "{msg}");
}

#[test]
fn axis_with_huge_components_is_normalized() {
    // Axis (1e300, 1e300, 0): its plain norm is ∞, and axis/∞ used to give a zero axis.
    let path = input("urdf_overflow_axis.urdf");
    let model = match Model::from_urdf_file(&path) {
        Ok(m) => m,
        Err(e) => panic!("{e}"),
    };
    let joint = model.joints().next().expect("one joint");
    let want = 0.5f64.sqrt();
    assert!(
        approx::abs_diff_eq!(joint.axis.x, want, epsilon = 1e-15),
        "{:?}",
        joint.axis
    );
    assert!(
        approx::abs_diff_eq!(joint.axis.y, want, epsilon = 1e-15),
        "{:?}",
        joint.axis
    );
    assert_eq!(joint.axis.z, 0.0);
}

#[test]
fn huge_inertia_entries_are_checked_not_waved_through() {
    // ixx = ixy = iyy = izz = 1e308: the eigensolver overflowed to NaN moments, which passed
    // both the positive-definiteness and the triangle test. Scaled, the moments are
    // 0, 1e308, 2e308 (the last overflows): not positive definite, or an overflow.
    let (e, _) = urdf_err("urdf_overflow_inertia_eigen.urdf");
    assert!(
        matches!(
            &e,
            ModelError::InertiaNotPositiveDefinite { .. } | ModelError::NonFinite { .. }
        ),
        "{e:?}"
    );
}

#[test]
fn payload_com_overflow() {
    let (e, msg) = payload_err("payload_overflow_com.ron");
    assert!(matches!(&e, ModelError::NonFinite { .. }), "{e:?}");
    assert!(msg.contains("overflow"), "{msg}");
}

#[test]
fn payload_total_mass_overflow() {
    let (e, msg) = payload_err("payload_overflow_total_mass.ron");
    assert!(
        matches!(&e, ModelError::NonFinite { value, .. } if value.is_infinite()),
        "{e:?}"
    );
    assert!(msg.contains("overflow"), "{msg}");
}

#[test]
fn payload_inertia_eigen_overflow() {
    let (e, _) = payload_err("payload_overflow_inertia_eigen.ron");
    assert!(
        matches!(
            &e,
            ModelError::InertiaNotPositiveDefinite { .. } | ModelError::NonFinite { .. }
        ),
        "{e:?}"
    );
}
