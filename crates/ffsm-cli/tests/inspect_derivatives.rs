//! `ffsm inspect --derivatives` on ffsm7 with its payload: the JSON keys and shapes, identities between the printed matrices (inverses of H and H*, reduced through full via J_bm, ABA from RNEA at the ABA's own motion), the labelled table, usage and numerical errors, and the unchanged output without the flag.

use approx::assert_abs_diff_eq;
use nalgebra::{DMatrix, DVector};
use serde_json::Value;
use std::path::Path;
use std::process::{Command, Output};

const BIN: &str = env!("CARGO_BIN_EXE_ffsm");

/// The paper's q_ini (docs/reproduction.md, "Reproduction scenario") in radians.
const Q_INI: &str = "-0.3490658503988659,0,-0.17453292519943295,-2.443460952792061,1.9198621771937625,2.705260340591211,1.2217304763960306";
const QD: &str = "0.01,-0.02,0.015,0.03,-0.01,0.02,-0.025";
const QDD: &str = "0.02,-0.01,0.03,0.015,-0.02,0.01,0.025";
const TAU: &str = "40,-25,10,60,-30,5,-8";
const BASE_POSE: &str = "0.5,-1,2,0.8,0.2,-0.4,0.4";
const N: usize = 7;

/// The keys `--derivatives` adds, with their shapes for n = 7.
const NEW_KEYS: [(&str, usize, usize); 12] = [
    ("dtau_star_dq", N, N),
    ("dtau_star_dqd", N, N),
    ("dqdd_star_dq", N, N),
    ("dqdd_star_dqd", N, N),
    ("dqdd_star_dtau", N, N),
    ("dbase_twist_dq", 6, N),
    ("drnea_dq", 6 + N, 6 + N),
    ("drnea_dv", 6 + N, 6 + N),
    ("daba_dq", 6 + N, 6 + N),
    ("daba_dv", 6 + N, 6 + N),
    ("daba_dtau", 6 + N, 6 + N),
    ("rnea_base_acc", 6, 1),
];

fn robots(name: &str) -> String {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../robots")
        .join(name)
        .display()
        .to_string()
}

fn ffsm(args: &[&str]) -> Output {
    Command::new(BIN).args(args).output().expect("run ffsm")
}

/// `ffsm inspect` on ffsm7 + payload at the test state, with `extra` flags appended.
fn inspect(extra: &[&str]) -> Output {
    let (robot, payload) = (robots("ffsm7.urdf"), robots("ffsm7.payload.ron"));
    let (q, qd, pose) = (
        format!("--q={Q_INI}"),
        format!("--qd={QD}"),
        format!("--base-pose={BASE_POSE}"),
    );
    let mut args = vec![
        "inspect",
        "--robot",
        &robot,
        "--payload",
        &payload,
        &q,
        &qd,
        &pose,
    ];
    args.extend_from_slice(extra);
    ffsm(&args)
}

fn ok_json(extra: &[&str]) -> Value {
    let out = inspect(extra);
    assert!(
        out.status.success(),
        "ffsm inspect {extra:?} failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).expect("valid JSON")
}

fn mat(v: &Value, key: &str) -> DMatrix<f64> {
    let rows = v[key]
        .as_array()
        .unwrap_or_else(|| panic!("{key} not an array"));
    let r = rows.len();
    let c = rows.first().and_then(|x| x.as_array()).map_or(0, Vec::len);
    for (i, row) in rows.iter().enumerate() {
        assert_eq!(
            row.as_array().map(Vec::len),
            Some(c),
            "{key} row {i} ragged"
        );
    }
    DMatrix::from_fn(r, c, |i, j| rows[i][j].as_f64().unwrap_or(f64::NAN))
}

fn vecv(v: &Value, key: &str) -> DVector<f64> {
    let a = v[key]
        .as_array()
        .unwrap_or_else(|| panic!("{key} not an array"));
    DVector::from_iterator(a.len(), a.iter().map(|x| x.as_f64().unwrap_or(f64::NAN)))
}

fn list(s: &str) -> DVector<f64> {
    DVector::from_iterator(N, s.split(',').map(|x| x.parse().unwrap_or(f64::NAN)))
}

fn max_abs(m: &DMatrix<f64>) -> f64 {
    m.iter().fold(0.0, |a, x| a.max(x.abs()))
}

/// `a ≈ b` entry by entry within `rel` of the larger matrix's largest entry.
fn assert_close(what: &str, a: &DMatrix<f64>, b: &DMatrix<f64>, rel: f64) {
    assert_eq!(a.shape(), b.shape(), "{what}: shapes");
    let scale = max_abs(a).max(max_abs(b));
    assert!(scale > 0.0, "{what}: both zero");
    assert_abs_diff_eq!(a, b, epsilon = rel * scale);
}

/// The mass matrix `H = [[H_b, H_bm], [H_bmᵀ, H_m]]` of paper eq. 1 from the printed blocks.
fn mass(v: &Value) -> DMatrix<f64> {
    let (hb, hbm, hm) = (mat(v, "H_b"), mat(v, "H_bm"), mat(v, "H_m"));
    let mut h = DMatrix::zeros(6 + N, 6 + N);
    h.view_mut((0, 0), (6, 6)).copy_from(&hb);
    h.view_mut((0, 6), (6, N)).copy_from(&hbm);
    h.view_mut((6, 0), (N, 6)).copy_from(&hbm.transpose());
    h.view_mut((6, 6), (N, N)).copy_from(&hm);
    h
}

/// `G = [J_bmᵀ, 1]` (n×(6+n)), which maps `[F_b; τ]` to the reduced force `J_bmᵀ F_b + τ`
/// and annihilates the base-acceleration columns of `H` (`G H = [0, H*]`).
fn reducer(v: &Value) -> DMatrix<f64> {
    let mut g = DMatrix::zeros(N, 6 + N);
    g.view_mut((0, 0), (N, 6))
        .copy_from(&mat(v, "J_bm").transpose());
    g.view_mut((0, 6), (N, N)).fill_with_identity();
    g
}

#[test]
fn every_key_is_present_with_its_shape_and_the_base_translation_columns_are_zero() {
    let v = ok_json(&["--derivatives", "--qdd", QDD, "--tau", TAU, "--json"]);
    for (key, r, c) in NEW_KEYS {
        let m = if c == 1 {
            let x = vecv(&v, key);
            DMatrix::from_column_slice(x.len(), 1, x.as_slice())
        } else {
            mat(&v, key)
        };
        assert_eq!(m.shape(), (r, c), "{key} shape");
        assert!(m.iter().all(|x| x.is_finite()), "{key} finite");
        assert!(max_abs(&m) > 0.0, "{key} is all zero");
    }
    // No gravity: translating the base changes nothing, so the δp columns vanish.
    for key in ["drnea_dq", "daba_dq"] {
        let m = mat(&v, key);
        let scale = max_abs(&m);
        assert_abs_diff_eq!(
            m.columns(0, 3).into_owned(),
            DMatrix::zeros(6 + N, 3),
            epsilon = 1e-14 * scale
        );
        assert!(max_abs(&m.columns(3, 3).into_owned()) > 0.0, "{key} δθ");
    }
}

#[test]
fn inverse_and_reduced_identities_hold_between_the_printed_matrices() {
    let v = ok_json(&["--derivatives", "--qdd", QDD, "--tau", TAU, "--json"]);
    let h = mass(&v);
    let hs = mat(&v, "H_star");
    // ∂q̈*/∂τ = H*⁻¹ and ∂[ẍ_b; q̈]/∂[F_b; τ] = H⁻¹, whose joint block is H*⁻¹ (Schur complement).
    let eye = |k| DMatrix::<f64>::identity(k, k);
    assert_close(
        "dqdd_star_dtau H*",
        &(mat(&v, "dqdd_star_dtau") * &hs),
        &eye(N),
        1e-10,
    );
    let daba_dtau = mat(&v, "daba_dtau");
    assert_close("daba_dtau H", &(&daba_dtau * &h), &eye(6 + N), 1e-10);
    assert_close(
        "daba_dtau joint block",
        &daba_dtau.view((6, 6), (N, N)).into_owned(),
        &mat(&v, "dqdd_star_dtau"),
        1e-10,
    );
    // rnea_base_acc is the base acceleration of zero base wrench: H_b ẍ_b + H_bm q̈ + c_b = 0.
    let acc = vecv(&v, "rnea_base_acc");
    let wrench = mat(&v, "H_b") * &acc + mat(&v, "H_bm") * list(QDD) + vecv(&v, "c_b");
    let wscale = (mat(&v, "H_b") * &acc).amax().max(vecv(&v, "c_b").amax());
    assert!(wrench.amax() <= 1e-10 * wscale, "base wrench {wrench}");
    // Reduced through full: with F_b = 0 at the printed RNEA state, τ* = G(q) rnea(q, J_bm q̇, …)
    // differentiates to G (∂rnea/∂q + ∂rnea/∂ẋ_b ∂(J_bm q̇)/∂q) and G (∂rnea/∂q̇ + ∂rnea/∂ẋ_b J_bm).
    let g = reducer(&v);
    let (dq, dv) = (mat(&v, "drnea_dq"), mat(&v, "drnea_dv"));
    let dv_base = dv.columns(0, 6).into_owned();
    let via_full_q = &g * (dq.columns(6, N) + &dv_base * mat(&v, "dbase_twist_dq"));
    let via_full_qd = &g * (dv.columns(6, N) + &dv_base * mat(&v, "J_bm"));
    assert_close(
        "dtau_star_dq via drnea",
        &mat(&v, "dtau_star_dq"),
        &via_full_q,
        1e-10,
    );
    assert_close(
        "dtau_star_dqd via drnea",
        &mat(&v, "dtau_star_dqd"),
        &via_full_qd,
        1e-10,
    );
}

#[test]
fn at_the_forward_dynamics_acceleration_the_forward_derivatives_follow_from_the_inverse_ones() {
    // q̈* = H*⁻¹(τ − c*) from a first run; with --qdd = q̈* the printed RNEA state is the ABA's
    // solution at τ with zero base wrench, and the reduced inverse state the reduced forward one.
    let first = ok_json(&["--derivatives", "--tau", TAU, "--json"]);
    let hs = mat(&first, "H_star");
    let qdd = hs
        .cholesky()
        .expect("H* positive definite")
        .solve(&(list(TAU) - vecv(&first, "c_star")));
    let qdd_arg = qdd.iter().map(f64::to_string).collect::<Vec<_>>().join(",");
    let v = ok_json(&["--derivatives", "--qdd", &qdd_arg, "--tau", TAU, "--json"]);
    let daba_dtau = mat(&v, "daba_dtau");
    assert_close(
        "daba_dq = −H⁻¹ drnea_dq",
        &mat(&v, "daba_dq"),
        &(-&daba_dtau * mat(&v, "drnea_dq")),
        1e-10,
    );
    assert_close(
        "daba_dv = −H⁻¹ drnea_dv",
        &mat(&v, "daba_dv"),
        &(-&daba_dtau * mat(&v, "drnea_dv")),
        1e-10,
    );
    let hs_inv = mat(&v, "dqdd_star_dtau");
    assert_close(
        "dqdd_star_dq = −H*⁻¹ dtau_star_dq",
        &mat(&v, "dqdd_star_dq"),
        &(-&hs_inv * mat(&v, "dtau_star_dq")),
        1e-10,
    );
    assert_close(
        "dqdd_star_dqd = −H*⁻¹ dtau_star_dqd",
        &mat(&v, "dqdd_star_dqd"),
        &(-&hs_inv * mat(&v, "dtau_star_dqd")),
        1e-10,
    );
    // The forward derivatives do not depend on --qdd, the inverse ones do.
    assert_eq!(first["daba_dq"], v["daba_dq"]);
    assert_eq!(first["dqdd_star_dq"], v["dqdd_star_dq"]);
    assert_ne!(first["drnea_dq"], v["drnea_dq"]);
}

#[test]
fn without_the_flag_the_output_is_unchanged() {
    let plain = ok_json(&["--json"]);
    for (key, _, _) in NEW_KEYS {
        assert!(
            plain.get(key).is_none(),
            "{key} printed without --derivatives"
        );
    }
    // With the flag, the old keys keep their values exactly.
    let mut with = ok_json(&["--derivatives", "--qdd", QDD, "--tau", TAU, "--json"]);
    if let Value::Object(map) = &mut with {
        for (key, _, _) in NEW_KEYS {
            assert!(map.remove(key).is_some(), "{key} missing");
        }
    }
    assert_eq!(with, plain);
    // The table: the derivatives section is appended after today's output.
    let text = inspect(&[]);
    let text_d = inspect(&["--derivatives"]);
    assert!(text.status.success() && text_d.status.success());
    let (t, td) = (
        String::from_utf8_lossy(&text.stdout),
        String::from_utf8_lossy(&text_d.stdout),
    );
    assert!(!t.contains("dtau_star_dq"), "{t}");
    assert!(td.starts_with(t.as_ref()), "{td}");
}

/// The numbers of the table line starting with `label` inside the block titled `key (`.
fn table_row(text: &str, key: &str, label: &str) -> Vec<f64> {
    let block = text
        .split("\n\n")
        .find(|b| b.starts_with(&format!("{key} (")))
        .unwrap_or_else(|| panic!("no block {key} in\n{text}"));
    let line = block
        .lines()
        .find(|l| l.trim_start().starts_with(&format!("{label} ")))
        .unwrap_or_else(|| panic!("no row {label} in\n{block}"));
    line.split_whitespace()
        .skip(1)
        .map(|x| x.parse().unwrap_or(f64::NAN))
        .collect()
}

#[test]
fn the_table_labels_rows_and_columns_and_shows_the_json_values() {
    let out = inspect(&["--derivatives", "--qdd", QDD, "--tau", TAU]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = String::from_utf8_lossy(&out.stdout).into_owned();
    for (key, _, _) in NEW_KEYS {
        assert!(text.contains(key), "{key} missing in\n{text}");
    }
    let v = ok_json(&["--derivatives", "--qdd", QDD, "--tau", TAU, "--json"]);
    let names: Vec<String> = v["joint_names"]
        .as_array()
        .expect("joint_names")
        .iter()
        .map(|x| x.as_str().unwrap_or("").to_string())
        .collect();
    // Column headers of the floating-base blocks: base components then the joints.
    let header = |key: &str| -> Vec<String> {
        let block = text
            .split("\n\n")
            .find(|b| b.starts_with(&format!("{key} (")))
            .unwrap_or_else(|| panic!("no block {key}"));
        block
            .lines()
            .nth(1)
            .unwrap_or("")
            .split_whitespace()
            .map(String::from)
            .collect()
    };
    let with_joints = |base: &[&str]| -> Vec<String> {
        base.iter()
            .map(|s| (*s).to_string())
            .chain(names.iter().cloned())
            .collect()
    };
    assert_eq!(
        header("drnea_dq"),
        with_joints(&["δp_x", "δp_y", "δp_z", "δθ_x", "δθ_y", "δθ_z"])
    );
    assert_eq!(
        header("daba_dv"),
        with_joints(&["v_x", "v_y", "v_z", "ω_x", "ω_y", "ω_z"])
    );
    assert_eq!(
        header("daba_dtau"),
        with_joints(&["F_x", "F_y", "F_z", "M_x", "M_y", "M_z"])
    );
    assert_eq!(header("dtau_star_dq"), names);
    // Rows are outputs: the table's "M_y" row of drnea_dq and the third joint's row of
    // dqdd_star_dq are the JSON's rows 4 and 8 resp. 2 (4 significant digits printed).
    for (key, label, r) in [
        ("drnea_dq", "M_y", 4),
        ("drnea_dq", names[2].as_str(), 8),
        ("daba_dq", "α_z", 5),
        ("dbase_twist_dq", "ω_x", 3),
        ("dqdd_star_dq", names[2].as_str(), 2),
    ] {
        let shown = table_row(&text, key, label);
        let m = mat(&v, key);
        assert_eq!(shown.len(), m.ncols(), "{key} {label}");
        for (c, x) in shown.iter().enumerate() {
            let y = m[(r, c)];
            assert!(
                (x - y).abs() <= 6e-5 * y.abs(),
                "{key}[{label}][{c}]: table {x}, JSON {y}"
            );
        }
    }
}

/// The backticked keys of docs/conventions.md's paragraph "JSON keys of `ffsm inspect
/// --derivatives`" (up to its end, a blank line).
fn documented_keys() -> Vec<String> {
    let doc = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../../docs/conventions.md"),
    )
    .expect("docs/conventions.md");
    let head = "JSON keys of `ffsm inspect --derivatives`";
    let start = doc.find(head).expect("the derivatives keys paragraph") + head.len();
    let rest = &doc[start..];
    let end = rest.find("\n\n").unwrap_or(rest.len());
    rest[..end]
        .split('`')
        .skip(1)
        .step_by(2)
        .filter(|t| t.chars().all(|c| c.is_ascii_lowercase() || c == '_'))
        .map(str::to_string)
        .collect()
}

#[test]
fn the_documented_keys_are_the_printed_ones() {
    let mut documented = documented_keys();
    documented.sort();
    let mut printed: Vec<String> = NEW_KEYS.iter().map(|(k, _, _)| (*k).to_string()).collect();
    printed.sort();
    assert_eq!(documented, printed);
}

#[test]
fn the_reduced_derivatives_ignore_the_base_pose_and_the_base_twist_rows_rotate_with_it() {
    let (robot, payload) = (robots("ffsm7.urdf"), robots("ffsm7.payload.ron"));
    let (q, qd) = (format!("--q={Q_INI}"), format!("--qd={QD}"));
    let at = |pose: &str| {
        let out = ffsm(&[
            "inspect",
            "--robot",
            &robot,
            "--payload",
            &payload,
            &q,
            &qd,
            pose,
            "--derivatives",
            "--qdd",
            QDD,
            "--tau",
            TAU,
            "--json",
        ]);
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        serde_json::from_slice::<Value>(&out.stdout).expect("valid JSON")
    };
    let home = at("--base-pose=0,0,0,1,0,0,0");
    let moved = at(&format!("--base-pose={BASE_POSE}"));
    for key in [
        "dtau_star_dq",
        "dtau_star_dqd",
        "dqdd_star_dq",
        "dqdd_star_dqd",
        "dqdd_star_dtau",
    ] {
        assert_close(key, &mat(&moved, key), &mat(&home, key), 1e-12);
    }
    // ∂(J_bm q̇)/∂q in Σ_I: the base-frame columns rotated by blockdiag(R, R).
    let w: Vec<f64> = BASE_POSE
        .split(',')
        .map(|x| x.parse().unwrap_or(f64::NAN))
        .collect();
    let r = nalgebra::UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(
        w[3], w[4], w[5], w[6],
    ))
    .to_rotation_matrix()
    .into_inner();
    let mut rr = DMatrix::zeros(6, 6);
    rr.view_mut((0, 0), (3, 3)).copy_from(&r);
    rr.view_mut((3, 3), (3, 3)).copy_from(&r);
    assert_close(
        "dbase_twist_dq rotated",
        &mat(&moved, "dbase_twist_dq"),
        &(rr * mat(&home, "dbase_twist_dq")),
        1e-12,
    );
}

fn expect_fail(extra: &[&str], code: i32, needles: &[&str]) {
    let out = inspect(extra);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(code), "{extra:?}: stderr {err}");
    for needle in needles {
        assert!(err.contains(needle), "{extra:?}: {err:?} lacks {needle:?}");
    }
    assert!(!err.contains("panicked"), "{err}");
}

#[test]
fn bad_accelerations_and_torques_are_usage_errors_naming_the_flag() {
    expect_fail(
        &["--derivatives", "--qdd", "1,2"],
        2,
        &["--qdd: expected 7 comma-separated values, got 2"],
    );
    expect_fail(
        &["--derivatives", "--tau", "0,0,0,0,0,0,0,0"],
        2,
        &["--tau: expected 7 comma-separated values, got 8"],
    );
    expect_fail(
        &["--derivatives", "--qdd=0,0,NaN,0,0,0,0"],
        2,
        &["--qdd: value 3 (\"NaN\")", "NaN and infinities"],
    );
    expect_fail(
        &["--derivatives", "--tau=0,-inf,0,0,0,0,0"],
        2,
        &["--tau: value 2 (\"-inf\")"],
    );
    expect_fail(
        &["--derivatives", "--tau=0,x,0,0,0,0,0"],
        2,
        &["--tau: value 2 (\"x\")"],
    );
    // --qdd and --tau mean something only with --derivatives.
    expect_fail(&["--qdd", QDD], 2, &["--derivatives"]);
    expect_fail(&["--tau", TAU, "--json"], 2, &["--derivatives"]);
}

#[test]
fn an_overflowing_derivative_is_a_numerical_failure() {
    expect_fail(
        &["--derivatives", "--qdd=1e308,1e308,0,0,0,0,0", "--json"],
        4,
        &["numerical failure"],
    );
    expect_fail(
        &[
            "--derivatives",
            "--tau=1e308,-1e308,1e308,0,0,0,0",
            "--json",
        ],
        4,
        &["numerical failure", "not finite"],
    );
}
