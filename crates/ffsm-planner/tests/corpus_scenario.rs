//! Malformed-scenario corpus (tests/corpus/scenario): each file fails with the specific `PlannerError` variant, a message naming the scenario file and the line:column or the field (and, for robot/payload failures, the robot or payload file), and no panic; the two valid files load.

use ffsm_planner::{PlannerError, Problem};
use std::path::PathBuf;

fn corpus(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../tests/corpus/scenario")
        .join(name)
}

/// Loads the corpus file, which must fail; the message must name the file and every `part`.
fn expect_err(name: &str, parts: &[&str]) -> PlannerError {
    let path = corpus(name);
    let err = match Problem::from_ron_file(&path) {
        Ok(_) => panic!("{name} loaded without error"),
        Err(e) => e,
    };
    let msg = err.to_string();
    eprintln!("{name}: {msg}");
    assert!(
        msg.contains(&path.display().to_string()),
        "message does not name the file: {msg}"
    );
    for p in parts {
        assert!(msg.contains(p), "message lacks `{p}`: {msg}");
    }
    err
}

/// A field error for `field`.
fn field(name: &str, want: &str, parts: &[&str]) {
    match expect_err(name, parts) {
        PlannerError::Field { field, .. } => assert_eq!(field, want, "{name}"),
        e => panic!("{name}: expected a field error for `{want}`, got {e:?}"),
    }
}

/// A parse error at `line` (1-based, counting the comment line each corpus file starts with).
fn parse(name: &str, line: usize, parts: &[&str]) {
    match expect_err(name, parts) {
        PlannerError::Parse { line: l, .. } => assert_eq!(l, line, "{name}"),
        e => panic!("{name}: expected a parse error, got {e:?}"),
    }
}

#[test]
fn bad_ron_is_a_parse_error_with_line_and_column() {
    parse("syntax_error.ron", 4, &[":4:"]);
    parse("unknown_field.ron", 19, &["ee_position_tolerance"]);
    parse("wrong_type.ron", 36, &[":36:", "Expected float"]);
    parse("missing_field.ron", 29, &["missing field", "constraints"]);
    parse("empty_file.ron", 1, &[":1:", "Expected opening"]);
}

#[test]
fn invalid_values_name_the_field() {
    field(
        "zero_quaternion.ron",
        "initial.base_orientation_wxyz",
        &["zero quaternion"],
    );
    field("nan_joint_angle.ron", "initial.q_deg", &["entry 1", "NaN"]);
    field(
        "wrong_joint_count.ron",
        "initial.q_deg",
        &["5 entries", "6"],
    );
    field(
        "negative_tolerance.ron",
        "constraints.ee_position_tol_m",
        &["-0.01"],
    );
    field(
        "torque_limits_exclude_zero.ron",
        "constraints.u_min/u_max",
        &["joint 2"],
    );
    field("zero_r.ron", "weights.r[0]", &["> 0"]);
    field("unknown_ee_frame.ron", "ee_frame", &["tool"]);
    field("too_many_steps.ron", "integration.dt", &["4.5e9 steps"]);
    field(
        "too_short_move.ron",
        "motion.duration",
        &["too short", "joint 1"],
    );
    // A still move of subnormal duration: 1/T overflows, 0 · ∞ made the desired rates NaN.
    field(
        "subnormal_duration.ron",
        "motion.duration",
        &["1e-310 s is too short"],
    );
    // 5e-324 deg/s is > 0 but 0 rad/s: the limit would have been zero.
    field(
        "angle_underflow.ron",
        "constraints.base_rate_max_deg_s[0]",
        &["5e-324", "smallest positive angle"],
    );
    field(
        "moving_start_for_polynomial.ron",
        "initial.qd_deg_s",
        &["at rest"],
    );
    field("empty_waypoints.ron", "motion.waypoints", &["empty"]);
    field(
        "horizon_before_motion_end.ron",
        "integration.horizon",
        &["3.5 s"],
    );
}

#[test]
fn missing_or_broken_robot_and_payload_files_are_model_errors_naming_both_files() {
    for (name, inner) in [
        ("missing_robot.ron", "no-such-robot.urdf"),
        ("robot_broken_xml.ron", "malformed_xml.urdf"),
        ("payload_unknown_link.ron", "unknown_link.ron"),
    ] {
        match expect_err(name, &[inner]) {
            PlannerError::Model { source, .. } => {
                let m = source.to_string();
                assert!(m.contains(inner), "{name}: {m}");
                if name == "payload_unknown_link.ron" {
                    assert!(
                        matches!(*source, ffsm_dynamics::ModelError::UnknownFrame { .. }),
                        "{source:?}"
                    );
                    assert!(m.contains("gripper"), "{m}");
                }
            }
            e => panic!("{name}: expected a model error, got {e:?}"),
        }
    }
}

#[test]
fn valid_files_load_and_a_huge_quaternion_is_normalised() {
    let a = Problem::from_ron_file(corpus("valid_sat6.ron")).unwrap();
    assert_eq!(a.n(), 6);
    let b = Problem::from_ron_file(corpus("valid_huge_quaternion.ron")).unwrap();
    // [2e200, 0, 0, 0]: the squares overflow; the attitude must still be the identity.
    let r = b.base_pose0().rot;
    assert!(r.iter().all(|x| x.is_finite()), "{r}");
    assert!((r - nalgebra::Matrix3::identity()).amax() < 1e-15, "{r}");
}
