//! The `care` example's JSON → CARE path (`examples/common/care_json.rs`, the same module the example and the `care_json` fuzz target compile) on tests/corpus/care: each bad input gives its specific error and `{"error": ...}` with failure status, each good one a checked solution.

#[path = "../examples/common/care_json.rs"]
#[allow(dead_code)]
mod care_json;

use care_json::CareJsonError;
use ffsm_riccati::RiccatiError;
use std::path::PathBuf;

fn read(name: &str) -> String {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../tests/corpus/care")
        .join(name);
    match std::fs::read_to_string(&path) {
        Ok(s) => s,
        Err(e) => panic!("{}: {e}", path.display()),
    }
}

/// Runs the example logic on `name`, which must fail: the printed object is exactly
/// `{"error": <message>}`, the status is failure, and the error is returned for matching.
fn fails(name: &str) -> CareJsonError {
    let text = read(name);
    let (out, ok) = care_json::run(&text);
    assert!(!ok, "{name} succeeded: {out}");
    let obj = out.as_object().expect("run prints an object");
    assert_eq!(obj.len(), 1, "{name}: {out}");
    let msg = obj["error"].as_str().expect("error is a string");
    eprintln!("{name}: {msg}");
    let err = match care_json::solve(&text) {
        Ok(_) => panic!("{name}: solve succeeded where run failed"),
        Err(e) => e,
    };
    assert_eq!(err.to_string(), msg);
    err
}

#[test]
fn good_inputs_solve_with_small_residual() {
    for name in [
        "ok_scalar.json",
        "ok_double_integrator.json",
        "ok_three_state.json",
    ] {
        let text = read(name);
        let (out, ok) = care_json::run(&text);
        assert!(ok, "{name}: {out}");
        let rel = out["relative_residual"].as_f64().expect("residual");
        let cl = out["closed_loop_max_real"].as_f64().expect("abscissa");
        assert!(rel < 1e-12, "{name}: residual {rel}");
        assert!(cl < 0.0, "{name}: closed loop {cl}");
        let x = out["x"].as_array().expect("x rows");
        let n = x.len();
        for (i, row) in x.iter().enumerate() {
            let row = row.as_array().expect("row");
            assert_eq!(row.len(), n);
            for (j, v) in row.iter().enumerate() {
                assert_eq!(v.as_f64(), x[j][i].as_f64(), "{name}: X not symmetric");
            }
        }
    }
    // Scalar a = b = q = r = 1: 2x − x² + 1 = 0, stabilizing root x = 1 + √2.
    let (out, _) = care_json::run(&read("ok_scalar.json"));
    let x = out["x"][0][0].as_f64().expect("x");
    approx::assert_abs_diff_eq!(x, 1.0 + 2f64.sqrt(), epsilon = 1e-14);
}

#[test]
fn json_level_errors() {
    assert!(
        matches!(fails("syntax_error.json"), CareJsonError::BadJson(m) if m.contains("line 3"))
    );
    assert!(matches!(
        fails("overflow_literal.json"),
        CareJsonError::BadJson(_)
    ));
    assert!(matches!(
        fails("not_object.json"),
        CareJsonError::NotAnObject
    ));
    assert!(matches!(
        fails("missing_r.json"),
        CareJsonError::MissingKey("r")
    ));
    assert!(matches!(fails("unknown_key.json"), CareJsonError::UnknownKey(k) if k == "R"));
    assert!(matches!(
        fails("r_scalar.json"),
        CareJsonError::NotRows {
            key: "r",
            row: None
        }
    ));
    assert!(matches!(
        fails("ragged.json"),
        CareJsonError::Ragged {
            key: "a",
            row: 1,
            len: 1,
            expected: 2
        }
    ));
}

#[test]
fn nan_spellings_are_not_numbers() {
    assert!(matches!(
        fails("nan_string.json"),
        CareJsonError::NotANumber {
            key: "a",
            row: 0,
            col: 1
        }
    ));
    assert!(matches!(
        fails("null_entry.json"),
        CareJsonError::NotANumber {
            key: "b",
            row: 1,
            col: 0
        }
    ));
}

#[test]
fn shape_errors() {
    let e = fails("a_not_square.json");
    assert!(
        matches!(
            &e,
            CareJsonError::Solver(RiccatiError::DimensionMismatch { what: "A", .. })
        ),
        "{e:?}"
    );
    let e = fails("b_rows_mismatch.json");
    assert!(
        matches!(
            &e,
            CareJsonError::Solver(RiccatiError::DimensionMismatch {
                what: "B",
                expected: (2, 1),
                got: (3, 1)
            })
        ),
        "{e:?}"
    );
    let e = fails("q_wrong_shape.json");
    assert!(
        matches!(
            &e,
            CareJsonError::Solver(RiccatiError::DimensionMismatch { what: "Q", .. })
        ),
        "{e:?}"
    );
    let e = fails("r_wrong_shape.json");
    assert!(
        matches!(
            &e,
            CareJsonError::Solver(RiccatiError::DimensionMismatch { what: "R", .. })
        ),
        "{e:?}"
    );
    let e = fails("empty.json");
    assert!(
        matches!(&e, CareJsonError::Solver(RiccatiError::Empty { .. })),
        "{e:?}"
    );
}

#[test]
fn numerical_refusals() {
    let e = fails("q_not_symmetric.json");
    assert!(
        matches!(
            &e,
            CareJsonError::Solver(RiccatiError::NotSymmetric { what: "Q", .. })
        ),
        "{e:?}"
    );
    for name in ["r_negative.json", "r_indefinite.json"] {
        let e = fails(name);
        assert!(
            matches!(
                &e,
                CareJsonError::Solver(RiccatiError::RNotPositiveDefinite { .. })
            ),
            "{name}: {e:?}"
        );
    }
    // (A, B) = (diag(1, −1), [0; 1]): the unstable mode 1 is uncontrollable.
    let e = fails("unstabilizable.json");
    assert!(
        matches!(
            &e,
            CareJsonError::Solver(RiccatiError::NoStabilizingSolution { .. })
        ),
        "{e:?}"
    );
    // Undamped oscillator with B = 0, Q = 0: Hamiltonian eigenvalues ±i, none stable.
    let e = fails("imaginary_axis.json");
    assert!(
        matches!(
            &e,
            CareJsonError::Solver(RiccatiError::ImaginaryAxisEigenvalues {
                stable: 0,
                n: 2,
                ..
            })
        ),
        "{e:?}"
    );
}
