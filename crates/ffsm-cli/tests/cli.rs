//! Integration tests of the `ffsm` binary: JSON keys and shapes, physical identities of the output, flag forms, simulate CSV, error exits.

use nalgebra::{DMatrix, DVector};
use serde_json::Value;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

const BIN: &str = env!("CARGO_BIN_EXE_ffsm");

fn data(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data")
        .join(name)
}

fn arm2() -> String {
    data("arm2.urdf").display().to_string()
}

fn ffsm(args: &[&str]) -> Output {
    Command::new(BIN).args(args).output().expect("run ffsm")
}

fn ok_json(args: &[&str]) -> Value {
    let out = ffsm(args);
    assert!(
        out.status.success(),
        "ffsm {args:?} failed: {}",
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
    DMatrix::from_fn(r, c, |i, j| rows[i][j].as_f64().unwrap_or(f64::NAN))
}

fn vecv(v: &Value, key: &str) -> DVector<f64> {
    let a = v[key]
        .as_array()
        .unwrap_or_else(|| panic!("{key} not an array"));
    DVector::from_iterator(a.len(), a.iter().map(|x| x.as_f64().unwrap_or(f64::NAN)))
}

fn max_abs(m: &DMatrix<f64>) -> f64 {
    m.iter().fold(0.0, |a, x| a.max(x.abs()))
}

const KEYS: [&str; 23] = [
    "n",
    "joint_names",
    "total_mass",
    "com",
    "base_pose",
    "ee_pose",
    "base_twist",
    "ee_twist",
    "H_b",
    "H_bm",
    "H_m",
    "c_b",
    "c_m",
    "J_b",
    "J_m",
    "J_bm",
    "J_float",
    "H_star",
    "c_star",
    "momentum",
    "kinetic_energy",
    "payload",
    "base_pose",
];

fn check_inspect(v: &Value, n: usize) {
    for k in KEYS {
        assert!(v.get(k).is_some(), "key {k} missing");
    }
    assert_eq!(v["n"].as_u64(), Some(n as u64));
    assert_eq!(v["joint_names"].as_array().map(Vec::len), Some(n));
    for (k, r, c) in [
        ("H_b", 6, 6),
        ("H_bm", 6, n),
        ("H_m", n, n),
        ("J_b", 6, 6),
        ("J_m", 6, n),
        ("J_bm", 6, n),
        ("J_float", 6, n),
        ("H_star", n, n),
    ] {
        let m = mat(v, k);
        assert_eq!((m.nrows(), m.ncols()), (r, c), "{k} shape");
        assert!(m.iter().all(|x| x.is_finite()), "{k} finite");
    }
    for (k, len) in [
        ("com", 3),
        ("base_twist", 6),
        ("ee_twist", 6),
        ("c_b", 6),
        ("c_m", n),
        ("c_star", n),
        ("momentum", 6),
    ] {
        assert_eq!(vecv(v, k).len(), len, "{k} length");
    }
    for pose in ["base_pose", "ee_pose"] {
        assert_eq!(v[pose]["position"].as_array().map(Vec::len), Some(3));
        let q = v[pose]["quaternion_wxyz"].as_array().expect("quaternion");
        let norm: f64 = q.iter().map(|x| x.as_f64().unwrap_or(0.0).powi(2)).sum();
        assert!((norm - 1.0).abs() < 1e-12, "{pose} quaternion norm² {norm}");
    }
    // H symmetric (each block and the full matrix), positive definite.
    let (hb, hbm, hm) = (mat(v, "H_b"), mat(v, "H_bm"), mat(v, "H_m"));
    let mut h = DMatrix::zeros(6 + n, 6 + n);
    h.view_mut((0, 0), (6, 6)).copy_from(&hb);
    h.view_mut((0, 6), (6, n)).copy_from(&hbm);
    h.view_mut((6, 0), (n, 6)).copy_from(&hbm.transpose());
    h.view_mut((6, 6), (n, n)).copy_from(&hm);
    let scale = max_abs(&h);
    assert!(
        max_abs(&(&hb - hb.transpose())) <= 1e-12 * scale,
        "H_b symmetric"
    );
    assert!(
        max_abs(&(&hm - hm.transpose())) <= 1e-12 * scale,
        "H_m symmetric"
    );
    assert!(h.clone().cholesky().is_some(), "H positive definite");
    let hs = mat(v, "H_star");
    assert!(
        max_abs(&(&hs - hs.transpose())) <= 1e-12 * scale,
        "H* symmetric"
    );
    // Paper eq. 4-5 relations between the printed matrices.
    let hb_inv = hb.clone().try_inverse().expect("H_b invertible");
    let jbm = mat(v, "J_bm");
    assert!(max_abs(&(&jbm + &hb_inv * &hbm)) <= 1e-10 * max_abs(&jbm).max(1.0));
    let jf = mat(v, "J_float");
    let jf2 = mat(v, "J_m") + mat(v, "J_b") * &jbm;
    assert!(max_abs(&(&jf - jf2)) <= 1e-10 * max_abs(&jf).max(1.0));
    let hs2 = &hm - hbm.transpose() * &hb_inv * &hbm;
    assert!(max_abs(&(&hs - hs2)) <= 1e-10 * scale);
    let cs2 = vecv(v, "c_m") - hbm.transpose() * &hb_inv * vecv(v, "c_b");
    let cs = vecv(v, "c_star");
    assert!((cs - cs2).amax() <= 1e-10 * vecv(v, "c_m").amax().max(1.0));
}

/// Identities that hold at zero total momentum for given joint rates qd.
fn check_zero_momentum(v: &Value, qd: &[f64]) {
    let n = qd.len();
    let qd = DVector::from_column_slice(qd);
    let xb = vecv(v, "base_twist");
    // The momentum is zero relative to the momentum the joint motion would have with the base at rest.
    let h0 = (mat(v, "H_bm") * &qd).amax();
    let h = vecv(v, "momentum");
    assert!(
        h.amax() <= 1e-10 * h0.max(1e-300),
        "momentum {h} vs scale {h0}"
    );
    // base twist = J_bm qd; ee twist = J_float qd; KE = ½ qdᵀ H* qd.
    assert!((&xb - mat(v, "J_bm") * &qd).amax() <= 1e-10 * xb.amax().max(1e-12));
    let et = vecv(v, "ee_twist");
    assert!((&et - mat(v, "J_float") * &qd).amax() <= 1e-10 * et.amax().max(1e-12));
    let ke = v["kinetic_energy"].as_f64().unwrap_or(f64::NAN);
    let ke2 = 0.5 * (qd.transpose() * mat(v, "H_star") * &qd)[(0, 0)];
    assert!(
        (ke - ke2).abs() <= 1e-10 * ke.abs().max(1e-300),
        "KE {ke} vs {ke2}"
    );
    assert_eq!(n, v["n"].as_u64().unwrap_or(0) as usize);
}

#[test]
fn inspect_json_keys_shapes_and_identities_arm2() {
    let robot = arm2();
    let v = ok_json(&[
        "inspect",
        "--robot",
        &robot,
        "--q=-0.3,0.7",
        "--qd=0.2,-0.4",
        "--base-pose=1,-2,0.5,0.9238795325112867,0,0.3826834323650898,0",
        "--json",
    ]);
    check_inspect(&v, 2);
    check_zero_momentum(&v, &[0.2, -0.4]);
    assert_eq!(v["joint_names"][0], "shoulder");
    assert_eq!(v["joint_names"][1], "elbow");
    assert!((v["total_mass"].as_f64().unwrap_or(0.0) - 133.0).abs() < 1e-12);
    assert!(v["payload"].is_null());
    assert_eq!(v["base_pose"]["position"][1].as_f64(), Some(-2.0));
}

#[test]
fn inspect_ee_frame_selection() {
    let robot = arm2();
    let ee = ok_json(&["inspect", "--robot", &robot, "--q=0.1,0.2", "--json"]);
    let fore = ok_json(&[
        "inspect",
        "--robot",
        &robot,
        "--q=0.1,0.2",
        "--ee",
        "fore",
        "--json",
    ]);
    // Same dynamics, different frame: H identical, ee pose differs by the fixed 0.9 m offset.
    assert_eq!(ee["H_b"], fore["H_b"]);
    let p = |v: &Value| vecv(&v["ee_pose"], "position");
    assert!(((p(&ee) - p(&fore)).norm() - 0.9).abs() < 1e-12);
}

#[test]
fn negative_number_forms_agree() {
    let robot = arm2();
    let a = ffsm(&[
        "inspect",
        "--robot",
        &robot,
        "--q=-0.3,-0.2",
        "--qd=-0.1,0.1",
        "--json",
    ]);
    let b = ffsm(&[
        "inspect",
        "--robot",
        &robot,
        "--q",
        "-0.3,-0.2",
        "--qd",
        "-0.1,0.1",
        "--json",
    ]);
    assert!(a.status.success() && b.status.success());
    assert_eq!(a.stdout, b.stdout);
    let c = ffsm(&[
        "inspect",
        "--robot",
        &robot,
        "--q",
        "-0.3,-0.2",
        "--qd",
        "-0.1,0.1",
        "--base-pose",
        "-1,0,0,1,0,0,0",
        "--json",
    ]);
    assert!(c.status.success(), "{}", String::from_utf8_lossy(&c.stderr));
}

#[test]
fn inspect_human_output_is_labelled() {
    let robot = arm2();
    let out = ffsm(&["inspect", "--robot", &robot, "--q=0.5,-1"]);
    assert!(out.status.success());
    let s = String::from_utf8_lossy(&out.stdout);
    for label in [
        "q [deg]",
        "shoulder",
        "28.6479",
        "kinetic energy [J]",
        "H_star",
        "base twist w [deg/s]",
    ] {
        assert!(s.contains(label), "missing {label:?} in\n{s}");
    }
}

fn expect_fail(args: &[&str], code: i32, needle: &str) {
    let out = ffsm(args);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(code), "ffsm {args:?}: stderr {err}");
    assert!(
        err.contains(needle),
        "ffsm {args:?}: {err:?} lacks {needle:?}"
    );
    assert!(!err.contains("panicked"), "{err}");
}

#[test]
fn inspect_errors() {
    let robot = arm2();
    expect_fail(
        &["inspect", "--robot", &robot, "--q=0.1"],
        2,
        "--q: expected 2 comma-separated values, got 1",
    );
    expect_fail(
        &["inspect", "--robot", &robot, "--q=0.1,abc"],
        2,
        "value 2 (\"abc\")",
    );
    expect_fail(&["inspect", "--robot", &robot, "--q=0.1,NaN"], 2, "NaN");
    expect_fail(
        &["inspect", "--robot", &robot, "--q=0.1,0", "--qd=inf,0"],
        2,
        "--qd",
    );
    expect_fail(
        &["inspect", "--robot", &robot, "--q=0,0", "--ee", "nope"],
        2,
        "no frame \"nope\"",
    );
    expect_fail(
        &[
            "inspect",
            "--robot",
            &robot,
            "--q=0,0",
            "--base-pose=0,0,0,2,0,0,0",
        ],
        2,
        "unit length",
    );
    expect_fail(
        &["inspect", "--robot", "/nonexistent/r.urdf", "--q=0,0"],
        3,
        "/nonexistent/r.urdf",
    );
    expect_fail(&["inspect", "--q=0,0"], 2, "--robot");
    let bad = data("not_a_robot.urdf");
    expect_fail(
        &["inspect", "--robot", &bad.display().to_string(), "--q=0,0"],
        3,
        "not_a_robot.urdf",
    );
}

#[test]
fn help_has_examples() {
    for args in [
        &["--help"][..],
        &["inspect", "--help"],
        &["simulate", "--help"],
    ] {
        let out = ffsm(args);
        assert!(out.status.success());
        let s = String::from_utf8_lossy(&out.stdout);
        assert!(s.contains("Exit codes"), "{s}");
        if args.len() == 2 {
            assert!(s.contains("Example:"), "{s}");
        }
    }
}

struct TempDir(PathBuf);
impl TempDir {
    fn new(tag: &str) -> Self {
        let p = std::env::temp_dir().join(format!("ffsm-cli-test-{tag}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&p);
        std::fs::create_dir_all(&p).expect("temp dir");
        TempDir(p)
    }
}
impl Drop for TempDir {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

fn read_csv(p: &Path) -> (Vec<String>, Vec<Vec<f64>>) {
    let text = std::fs::read_to_string(p).expect("csv");
    let mut lines = text.lines();
    let header = lines
        .next()
        .unwrap_or("")
        .split(',')
        .map(String::from)
        .collect();
    let rows = lines
        .map(|l| {
            l.split(',')
                .map(|x| x.parse().unwrap_or(f64::NAN))
                .collect()
        })
        .collect();
    (header, rows)
}

fn simulate_arm2(dir: &Path, dt: &str) -> (Vec<String>, Vec<Vec<f64>>) {
    let tau = dir.join("torques.csv");
    std::fs::write(&tau, "t,tau1,tau2\n0,2.0,-1.0\n0.5,-2.0,1.5\n").expect("write");
    let out = dir.join(format!("traj-{dt}.csv"));
    let robot = arm2();
    let r = ffsm(&[
        "simulate",
        "--robot",
        &robot,
        "--q0=-0.3,0.5",
        "--qd0",
        "-0.1,0.2",
        "--torques",
        &tau.display().to_string(),
        "--dt",
        dt,
        "--duration",
        "1",
        "--out",
        &out.display().to_string(),
    ]);
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    read_csv(&out)
}

/// Largest |momentum component| over the run and largest base speed.
fn drift_and_speed(rows: &[Vec<f64>]) -> (f64, f64) {
    let max_mom = rows
        .iter()
        .flat_map(|r| r[18..24].iter())
        .fold(0.0_f64, |a, x| a.max(x.abs()));
    let max_base_speed = rows
        .iter()
        .map(|r| (r[10] * r[10] + r[11] * r[11] + r[12] * r[12]).sqrt())
        .fold(0.0_f64, f64::max);
    (max_mom, max_base_speed)
}

#[test]
fn simulate_writes_trajectory_with_conserved_zero_momentum() {
    let dir = TempDir::new("sim");
    let (header, rows) = simulate_arm2(&dir.0, "0.01");
    assert_eq!(
        header.join(","),
        "t,px,py,pz,qw,qx,qy,qz,q1,q2,vx,vy,vz,wx,wy,wz,qd1,qd2,p_x,p_y,p_z,L_x,L_y,L_z"
    );
    assert_eq!(rows.len(), 101);
    assert!(
        rows.iter()
            .all(|r| r.len() == header.len() && r.iter().all(|x| x.is_finite()))
    );
    let first = &rows[0];
    assert_eq!(&first[0..8], &[0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0]);
    assert_eq!(&first[8..10], &[-0.3, 0.5]);
    assert_eq!(&first[16..18], &[-0.1, 0.2]);
    assert!((rows[100][0] - 1.0).abs() < 1e-12);
    // The arm moved under the torque, and the base reacted.
    assert!((rows[100][8] - rows[0][8]).abs() > 1e-3);
    // Joint torques are internal: the momentum stays zero up to the integrator's error, small
    // against the base's momentum scale (base mass 120 kg times its speed) ...
    let (drift, speed) = drift_and_speed(&rows);
    assert!(speed > 1e-3, "the base must move");
    assert!(drift <= 1e-5 * 120.0 * speed, "momentum drift {drift}");
    // ... and shrinking at fourth order with the step (RK4): halving dt divides it by ~16.
    let (_, rows_half) = simulate_arm2(&dir.0, "0.005");
    assert_eq!(rows_half.len(), 201);
    let (drift_half, _) = drift_and_speed(&rows_half);
    assert!(drift_half < drift / 10.0, "drift {drift} -> {drift_half}");
}

#[test]
fn simulate_writes_the_animation_page_when_asked() {
    let dir = TempDir::new("simanim");
    let tau = dir.0.join("torques.csv");
    std::fs::write(&tau, "t,tau1,tau2\n0,2.0,-1.0\n0.5,-2.0,1.5\n").expect("write");
    let (out, page) = (dir.0.join("traj.csv"), dir.0.join("run.html"));
    let robot = arm2();
    let args = |extra: &[&str]| {
        let mut a: Vec<String> = ["simulate", "--robot", &robot, "--q0=-0.3,0.5", "--torques"]
            .map(String::from)
            .to_vec();
        a.push(tau.display().to_string());
        a.extend(["--dt", "0.01", "--duration", "1", "--out"].map(String::from));
        a.push(out.display().to_string());
        a.extend(extra.iter().map(|s| s.to_string()));
        a
    };
    let run = |a: Vec<String>| Command::new(BIN).args(&a).output().expect("run ffsm");
    let r = run(args(&["--animation", &page.display().to_string()]));
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    let html = std::fs::read_to_string(&page).expect("page written");
    assert!(html.contains("window.ffsmViewer"));
    assert!(
        html.contains(r#""source_samples":101"#),
        "101 samples embedded"
    );
    assert!(html.contains(r#""ee_frame":"ee""#));
    // --ee names a frame of the model, and needs --animation.
    let r = run(args(&[
        "--animation",
        &page.display().to_string(),
        "--ee",
        "nope",
    ]));
    assert_eq!(r.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&r.stderr).contains("--ee"));
    let r = run(args(&["--ee", "ee"]));
    assert_eq!(r.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&r.stderr).contains("only meaningful with --animation"));
    let s = String::from_utf8_lossy(&ffsm(&["simulate", "--help"]).stdout).to_string();
    assert!(s.contains("--animation <HTML>"), "{s}");
}

#[test]
fn simulate_errors_leave_no_output() {
    let dir = TempDir::new("simerr");
    let out = dir.0.join("traj.csv");
    let robot = arm2();
    let tau = dir.0.join("torques.csv");
    let run = |tau_text: &str, dt: &str, duration: &str| {
        std::fs::write(&tau, tau_text).expect("write");
        ffsm(&[
            "simulate",
            "--robot",
            &robot,
            "--q0=0,0",
            "--torques",
            &tau.display().to_string(),
            "--dt",
            dt,
            "--duration",
            duration,
            "--out",
            &out.display().to_string(),
        ])
    };
    let r = run("t,tau1\n0,1\n", "0.01", "1");
    assert_eq!(r.status.code(), Some(3));
    assert!(String::from_utf8_lossy(&r.stderr).contains("torques.csv:1: header"));
    let r = run("t,tau1,tau2\n0,1,2\n0.5,1,x\n", "0.01", "1");
    assert_eq!(r.status.code(), Some(3));
    assert!(String::from_utf8_lossy(&r.stderr).contains("torques.csv:3: tau2"));
    let r = run("t,tau1,tau2\n0,1,2\n", "-0.01", "1");
    assert_eq!(r.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&r.stderr).contains("--dt: must be > 0"));
    let r = run("t,tau1,tau2\n0,1,2\n", "0.3", "1");
    assert_eq!(r.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&r.stderr).contains("whole number of steps"));
    let r = run("t,tau1,tau2\n0,1,2\n", "0.01", "NaN");
    assert_eq!(r.status.code(), Some(2));
    assert!(!out.exists(), "no output file after errors");
    assert_eq!(std::fs::read_dir(&dir.0).map(|d| d.count()).unwrap_or(0), 1);
    let missing = ffsm(&[
        "simulate",
        "--robot",
        &robot,
        "--q0=0,0",
        "--torques",
        "/nonexistent/t.csv",
        "--dt",
        "0.1",
        "--duration",
        "1",
        "--out",
        &out.display().to_string(),
    ]);
    assert_eq!(missing.status.code(), Some(3));
    assert!(String::from_utf8_lossy(&missing.stderr).contains("/nonexistent/t.csv"));
}

fn robots(name: &str) -> String {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../robots")
        .join(name)
        .display()
        .to_string()
}

/// The paper's q_ini (docs/reproduction.md, "Reproduction scenario") in radians.
const Q_INI: &str = "-0.3490658503988659,0,-0.17453292519943295,-2.443460952792061,1.9198621771937625,2.705260340591211,1.2217304763960306";

#[test]
fn inspect_ffsm7_with_payload() {
    let (robot, payload) = (robots("ffsm7.urdf"), robots("ffsm7.payload.ron"));
    let qd = [0.01, -0.02, 0.015, 0.03, -0.01, 0.02, -0.025];
    let qd_s = qd.map(|x| x.to_string()).join(",");
    let q_arg = format!("--q={Q_INI}");
    let qd_arg = format!("--qd={qd_s}");
    let v = ok_json(&[
        "inspect",
        "--robot",
        &robot,
        "--payload",
        &payload,
        &q_arg,
        &qd_arg,
        "--base-pose=0.5,-1,2,0.8,0.2,-0.4,0.4",
        "--json",
    ]);
    check_inspect(&v, 7);
    check_zero_momentum(&v, &qd);
    // The payload as applied: on the body carrying the ee frame, mass as in the RON file.
    let p = &v["payload"];
    assert_eq!(p["link"], "link7");
    assert_eq!(p["mass"].as_f64(), Some(2.5e4));
    assert_eq!(vecv(p, "com").len(), 3);
    assert_eq!(mat(p, "inertia").shape(), (3, 3));
    let without = ok_json(&["inspect", "--robot", &robot, &q_arg, &qd_arg, "--json"]);
    assert!(without["payload"].is_null());
    let dm =
        v["total_mass"].as_f64().unwrap_or(0.0) - without["total_mass"].as_f64().unwrap_or(0.0);
    assert!((dm - 2.5e4).abs() < 1e-6, "payload adds {dm} kg");
    // Both negative-number forms give the same bytes on the real robot too.
    let a = ffsm(&[
        "inspect",
        "--robot",
        &robot,
        "--payload",
        &payload,
        &q_arg,
        "--json",
    ]);
    let b = ffsm(&[
        "inspect",
        "--robot",
        &robot,
        "--payload",
        &payload,
        "--q",
        Q_INI,
        "--json",
    ]);
    assert!(a.status.success() && a.stdout == b.stdout);
}

#[test]
fn inspect_ffsm7_errors() {
    let (robot, payload) = (robots("ffsm7.urdf"), robots("ffsm7.payload.ron"));
    expect_fail(
        &[
            "inspect",
            "--robot",
            &robot,
            "--payload",
            &payload,
            "--q=0,0,0",
        ],
        2,
        "--q: expected 7 comma-separated values, got 3",
    );
    expect_fail(
        &[
            "inspect",
            "--robot",
            &robot,
            "--q=0,0,0,0,0,0,0",
            "--ee",
            "tool0",
        ],
        2,
        "frames: base, link1",
    );
    expect_fail(
        &[
            "inspect",
            "--robot",
            &robot,
            "--payload",
            "/nonexistent/p.ron",
            "--q=0,0,0,0,0,0,0",
        ],
        3,
        "/nonexistent/p.ron",
    );
    let bad =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../../tests/corpus/payload/unknown_link.ron");
    expect_fail(
        &[
            "inspect",
            "--robot",
            &robot,
            "--payload",
            &bad.display().to_string(),
            "--q=0,0,0,0,0,0,0",
        ],
        3,
        "unknown_link.ron",
    );
}

#[test]
fn simulate_ffsm7_with_payload() {
    let dir = TempDir::new("sim7");
    let tau = dir.0.join("torques.csv");
    std::fs::write(
        &tau,
        "t,tau1,tau2,tau3,tau4,tau5,tau6,tau7\n0,50,-20,10,80,-30,5,2\n0.2,-50,20,-10,-80,30,-5,-2\n",
    )
    .expect("write");
    let out = dir.0.join("traj.csv");
    let (robot, payload) = (robots("ffsm7.urdf"), robots("ffsm7.payload.ron"));
    let r = ffsm(&[
        "simulate",
        "--robot",
        &robot,
        "--payload",
        &payload,
        "--q0",
        Q_INI,
        "--torques",
        &tau.display().to_string(),
        "--dt",
        "0.02",
        "--duration",
        "0.4",
        "--out",
        &out.display().to_string(),
    ]);
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    let (header, rows) = read_csv(&out);
    assert_eq!(header.len(), 1 + 3 + 4 + 7 + 6 + 7 + 6);
    assert_eq!(header[8], "q1");
    assert_eq!(header[21], "qd1");
    assert_eq!(rows.len(), 21);
    assert!(
        rows.iter()
            .all(|r| r.len() == header.len() && r.iter().all(|x| x.is_finite()))
    );
    // Base at rest at the origin, zero joint rates initially.
    assert_eq!(&rows[0][1..8], &[0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0]);
    assert!(rows[0][15..28].iter().all(|&x| x == 0.0));
    // Unit quaternion throughout.
    for r in &rows {
        let n2: f64 = r[4..8].iter().map(|x| x * x).sum();
        assert!((n2 - 1.0).abs() < 1e-12);
    }
}

/// Issue 20 item 10: without `--ee` on a robot that has no frame `ee`, `inspect` uses its single
/// leaf link (the same numbers as `--ee tool`), shows a continuous joint as such, and `simulate`
/// ends with a one-line summary.
#[test]
fn inspect_defaults_to_the_single_leaf_and_simulate_summarizes() {
    let urdf = data("noee.urdf").display().to_string();
    let implicit = ok_json(&["inspect", "--robot", &urdf, "--q", "0.3", "--json"]);
    let explicit = ok_json(&[
        "inspect", "--robot", &urdf, "--q", "0.3", "--ee", "tool", "--json",
    ]);
    assert_eq!(implicit, explicit);
    let table = ffsm(&["inspect", "--robot", &urdf, "--q", "0.3"]);
    let text = String::from_utf8_lossy(&table.stdout);
    assert!(text.contains("continuous"), "{text}");
    assert!(text.contains("ee (tool) position"), "{text}");
    // a second branch makes two chain tips: the error names the frames
    let dir = std::env::temp_dir().join(format!("ffsm-cli-noee-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let two = dir.join("two.urdf");
    let xml = std::fs::read_to_string(data("noee.urdf")).unwrap().replace(
        "</robot>",
        "  <link name=\"probe\"><inertial><mass value=\"1\"/><inertia ixx=\"0.1\" ixy=\"0\" ixz=\"0\" iyy=\"0.1\" iyz=\"0\" izz=\"0.1\"/></inertial></link>\n  <joint name=\"j2\" type=\"continuous\"><parent link=\"base\"/><child link=\"probe\"/><axis xyz=\"0 0 1\"/></joint>\n</robot>",
    );
    std::fs::write(&two, xml).unwrap();
    let o = ffsm(&["inspect", "--robot", two.to_str().unwrap(), "--q", "0,0"]);
    assert_eq!(o.status.code(), Some(2));
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(
        e.contains("has no frame \"ee\"") && e.contains("tool") && e.contains("probe"),
        "{e}"
    );
    // simulate's summary line
    let tq = dir.join("tq.csv");
    std::fs::write(&tq, "t,tau1\n0,1\n").unwrap();
    let traj = dir.join("traj.csv");
    let o = ffsm(&[
        "simulate",
        "--robot",
        &urdf,
        "--q0",
        "0",
        "--torques",
        tq.to_str().unwrap(),
        "--dt",
        "0.01",
        "--duration",
        "1",
        "--out",
        traj.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(
        out.starts_with("wrote 101 rows (100 steps of 0.01 s) to "),
        "{out}"
    );
    assert!(
        out.contains("base drift") && out.contains("max |momentum [p; L]|"),
        "{out}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}
