//! Problem parsing and validation errors name the file and the line/column or the field; the paper scenario loads with the documented values.

use ffsm_planner::{PlannerError, Problem};
use std::path::Path;

fn data_dir() -> std::path::PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data")
}

fn text() -> String {
    std::fs::read_to_string(data_dir().join("planar2.ron")).unwrap()
}

fn parse(t: &str) -> Result<Problem, PlannerError> {
    Problem::from_ron_str(t, Path::new("my-scenario.ron"), &data_dir())
}

#[test]
fn syntax_error_reports_file_line_and_column() {
    // Drop the comma after the `name` line (line 3 of the file).
    let t = text().replacen("\"planar2\",", "\"planar2\"", 1);
    match parse(&t).unwrap_err() {
        e @ PlannerError::Parse { .. } => {
            let PlannerError::Parse {
                file, line, column, ..
            } = &e
            else {
                unreachable!()
            };
            assert_eq!(file, Path::new("my-scenario.ron"));
            assert_eq!(*line, 4, "{e}");
            assert!(*column >= 1);
            assert!(
                e.to_string().starts_with("scenario `my-scenario.ron`:4:"),
                "{e}"
            );
        }
        e => panic!("expected a parse error, got {e}"),
    }
}

#[test]
fn unknown_field_is_rejected_with_its_name() {
    let t = text().replacen("ee_position_tol_m", "ee_position_tolerance", 1);
    let e = parse(&t).unwrap_err();
    assert!(matches!(e, PlannerError::Parse { .. }), "{e}");
    assert!(e.to_string().contains("ee_position_tolerance"), "{e}");
}

#[test]
fn wrong_length_names_the_field() {
    let t = text().replacen("u_max: [100.0, 100.0]", "u_max: [100.0, 100.0, 100.0]", 1);
    match parse(&t).unwrap_err() {
        PlannerError::Field {
            file,
            field,
            reason,
        } => {
            assert_eq!(file, Path::new("my-scenario.ron"));
            assert_eq!(field, "constraints.u_max");
            assert!(reason.contains("3 entries"), "{reason}");
        }
        e => panic!("expected a field error, got {e}"),
    }
}

#[test]
fn invalid_values_name_the_field() {
    let cases = [
        (
            "ee_position_tol_m: 0.01",
            "ee_position_tol_m: -0.01",
            "constraints.ee_position_tol_m",
        ),
        ("dt: 0.005", "dt: 0.0", "integration.dt"),
        ("horizon: 4.0", "horizon: 3.0", "integration.horizon"),
        (
            "u_min: [-100.0, -100.0]",
            "u_min: [-100.0, 5.0]",
            "constraints.u_min/u_max",
        ),
        ("r: [1.0]", "r: [1.0, 0.0]", "weights.r[1]"),
        (
            "max_iterations: 6",
            "max_iterations: 0",
            "planning.max_iterations",
        ),
        ("q_deg: [10.0, 30.0]", "q_deg: [10.0]", "initial.q_deg"),
    ];
    for (from, to, want) in cases {
        let t = text().replacen(from, to, 1);
        assert_ne!(t, text(), "replacement `{from}` not found");
        match parse(&t).unwrap_err() {
            PlannerError::Field { field, .. } => assert_eq!(field, want, "for `{to}`"),
            e => panic!("`{to}`: expected a field error, got {e}"),
        }
    }
}

#[test]
fn missing_robot_file_is_a_model_error_naming_both_files() {
    let t = text().replacen("planar2.urdf", "nope.urdf", 1);
    let e = parse(&t).unwrap_err();
    assert!(matches!(e, PlannerError::Model { .. }), "{e}");
    let s = e.to_string();
    assert!(
        s.contains("my-scenario.ron") && s.contains("nope.urdf"),
        "{s}"
    );
}

#[test]
fn unknown_ee_frame_names_the_field() {
    let t = text().replacen(
        "robot: \"planar2.urdf\",",
        "robot: \"planar2.urdf\", ee_frame: \"tool\",",
        1,
    );
    match parse(&t).unwrap_err() {
        PlannerError::Field { field, reason, .. } => {
            assert_eq!(field, "ee_frame");
            assert!(reason.contains("tool"));
        }
        e => panic!("expected a field error, got {e}"),
    }
}

#[test]
fn paper_scenario_loads_with_the_documented_values() {
    let p = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../robots/scenarios/paper-7dof.ron");
    let sc = Problem::from_ron_file(&p).unwrap();
    assert_eq!(sc.n(), 7);
    let q0 = sc.q0();
    let want = [-20.0f64, 0.0, -10.0, -140.0, 110.0, 155.0, 70.0];
    for i in 0..7 {
        assert!((q0[i] - want[i].to_radians()).abs() < 1e-15);
    }
    let l = sc.limits();
    assert!((l.ee_position_tol - 0.0167).abs() < 1e-15);
    assert!((l.ee_orientation_tol - 1.078f64.to_radians()).abs() < 1e-15);
    assert!(
        l.base_rate_max
            .iter()
            .all(|w| (w - 1f64.to_radians()).abs() < 1e-15)
    );
    assert!((sc.motion_end() - 120.0).abs() < 1e-12);
    assert!(sc.model().payload().is_some());
}

/// A float where an integer belongs (issue 20: `max_iterations: 4.0` gave "Expected comma") says
/// that an integer was expected, for which field, and the literal found, at the line and column.
#[test]
fn a_float_for_an_integer_field_says_an_integer_was_expected() {
    let t = text().replacen("max_iterations: 6", "max_iterations: 6.0", 1);
    assert!(t.contains("max_iterations: 6.0"));
    let e = parse(&t).unwrap_err();
    assert!(matches!(e, PlannerError::Parse { .. }), "{e}");
    assert!(
        e.to_string()
            .contains("an integer is expected for `max_iterations`, found `6.0`"),
        "{e}"
    );
    // a real missing comma keeps ron's message
    let t = text().replacen("ee_position_tol_m: 0.01,", "ee_position_tol_m: 0.01", 1);
    let e = parse(&t).unwrap_err();
    assert!(!e.to_string().contains("an integer is expected"), "{e}");
}
