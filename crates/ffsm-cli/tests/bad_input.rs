//! Bad input through the `ffsm` binary (issue 8 §1, §3, §4): wrong argument counts, non-numbers, zero quaternions, missing files and the malformed-scenario corpus give the documented exit code and a message naming the flag or the file and field, never a panic; a run that fails mid-way stops with a numeric error naming time and quantity and leaves the previous report intact.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

const BIN: &str = env!("CARGO_BIN_EXE_ffsm");

fn ffsm(args: &[&str]) -> Output {
    Command::new(BIN).args(args).output().expect("run ffsm")
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

fn repo(rel: &str) -> String {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../..")
        .join(rel)
        .display()
        .to_string()
}

fn arm2() -> String {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data/arm2.urdf")
        .display()
        .to_string()
}

/// A fresh temporary directory, removed on drop.
struct TempDir(PathBuf);

impl TempDir {
    fn new(name: &str) -> TempDir {
        let d = std::env::temp_dir().join(format!("ffsm-bad-input-{}-{name}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        std::fs::create_dir_all(&d).expect("create temp dir");
        TempDir(d)
    }
}

impl Drop for TempDir {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

/// Runs ffsm, which must exit with `code`, print every `needle` on stderr, and not panic.
fn expect_fail(args: &[&str], code: i32, needles: &[&str]) -> String {
    let o = ffsm(args);
    let e = stderr(&o);
    assert_eq!(o.status.code(), Some(code), "ffsm {args:?}: stderr {e}");
    for n in needles {
        assert!(e.contains(n), "ffsm {args:?}: stderr lacks {n:?}: {e}");
    }
    assert!(!e.contains("panicked"), "{e}");
    e
}

#[test]
fn wrong_argument_counts_are_usage_errors() {
    let robot = arm2();
    expect_fail(
        &[
            "inspect",
            "--robot",
            &robot,
            "--q=0,0",
            "--base-pose=0,0,0,1,0,0",
        ],
        2,
        &["--base-pose", "expected 7 comma-separated values, got 6"],
    );
    expect_fail(
        &["inspect", "--robot", &robot, "--q=0,0,0"],
        2,
        &["--q: expected 2 comma-separated values, got 3"],
    );
    expect_fail(
        &["inspect", "--robot", &robot, "--q=0,0", "--qd=1"],
        2,
        &["--qd: expected 2 comma-separated values, got 1"],
    );
    // Missing required argument, extra positional argument, unknown subcommand (clap).
    expect_fail(&["plan"], 2, &["SCENARIO"]);
    let sc = repo("robots/scenarios/sat6-move.ron");
    expect_fail(
        &["plan", &sc, &sc, "--out", "/tmp/never"],
        2,
        &["unexpected argument"],
    );
    expect_fail(&["frobnicate"], 2, &["frobnicate"]);
    assert!(!Path::new("/tmp/never").exists());
}

#[test]
fn non_numbers_are_usage_errors_naming_the_flag() {
    let robot = arm2();
    expect_fail(
        &["inspect", "--robot", &robot, "--q=0,zero"],
        2,
        &["--q", "\"zero\""],
    );
    expect_fail(
        &[
            "inspect",
            "--robot",
            &robot,
            "--q=0,0",
            "--base-pose=0,0,0,1,0,0,x",
        ],
        2,
        &["--base-pose", "\"x\""],
    );
    let dir = TempDir::new("nonnum");
    let tau = dir.0.join("tau.csv");
    std::fs::write(&tau, "t,tau1,tau2\n0,1,2\n").unwrap();
    let out = dir.0.join("traj.csv");
    for (flag, dt, dur) in [("--dt", "fast", "1"), ("--duration", "0.01", "long")] {
        expect_fail(
            &[
                "simulate",
                "--robot",
                &robot,
                "--q0=0,0",
                "--torques",
                tau.to_str().unwrap(),
                "--dt",
                dt,
                "--duration",
                dur,
                "--out",
                out.to_str().unwrap(),
            ],
            2,
            &[flag],
        );
    }
    assert!(!out.exists());
    let sc = repo("robots/scenarios/sat6-move.ron");
    let o = dir.0.join("report");
    for (flag, v) in [("--payload-mass", "heavy"), ("--torque-limit", "1e")] {
        expect_fail(
            &["plan", &sc, "--out", o.to_str().unwrap(), flag, v],
            2,
            &[flag],
        );
    }
    assert!(!o.exists(), "nothing written after a usage error");
}

#[test]
fn zero_quaternions_are_rejected_on_the_cli_and_in_scenarios() {
    let robot = arm2();
    expect_fail(
        &[
            "inspect",
            "--robot",
            &robot,
            "--q=0,0",
            "--base-pose=0,0,0,0,0,0,0",
        ],
        2,
        &["--base-pose", "unit length", "norm is 0"],
    );
    let sc = repo("tests/corpus/scenario/zero_quaternion.ron");
    expect_fail(
        &["plan", &sc, "--out", "/tmp/never"],
        3,
        &[
            "zero_quaternion.ron",
            "initial.base_orientation_wxyz",
            "zero quaternion",
        ],
    );
}

#[test]
fn missing_files_name_the_file() {
    expect_fail(
        &["inspect", "--robot", "/nonexistent/robot.urdf", "--q=0,0"],
        3,
        &["/nonexistent/robot.urdf"],
    );
    expect_fail(
        &[
            "inspect",
            "--robot",
            &arm2(),
            "--payload",
            "/nonexistent/p.ron",
            "--q=0,0",
        ],
        3,
        &["/nonexistent/p.ron"],
    );
    expect_fail(
        &["plan", "/nonexistent/s.ron", "--out", "/tmp/never"],
        3,
        &["/nonexistent/s.ron", "cannot read"],
    );
    // A scenario whose robot file is missing names both files.
    let sc = repo("tests/corpus/scenario/missing_robot.ron");
    expect_fail(
        &["plan", &sc, "--out", "/tmp/never"],
        3,
        &["missing_robot.ron", "no-such-robot.urdf"],
    );
}

#[test]
fn the_malformed_scenario_corpus_gives_input_errors_naming_file_and_place() {
    let dir = TempDir::new("corpus");
    let out = dir.0.join("report");
    for (file, place) in [
        ("syntax_error.ron", ":4:"),
        ("unknown_field.ron", "ee_position_tolerance"),
        ("wrong_type.ron", ":36:"),
        ("missing_field.ron", "constraints"),
        ("empty_file.ron", ":1:"),
        ("nan_joint_angle.ron", "initial.q_deg"),
        ("wrong_joint_count.ron", "initial.q_deg"),
        ("negative_tolerance.ron", "constraints.ee_position_tol_m"),
        ("torque_limits_exclude_zero.ron", "constraints.u_min/u_max"),
        ("zero_r.ron", "weights.r[0]"),
        ("unknown_ee_frame.ron", "ee_frame"),
        ("too_many_steps.ron", "integration.dt"),
        ("too_short_move.ron", "motion.duration"),
        ("moving_start_for_polynomial.ron", "initial.qd_deg_s"),
        ("empty_waypoints.ron", "motion.waypoints"),
        ("horizon_before_motion_end.ron", "integration.horizon"),
        ("robot_broken_xml.ron", "malformed_xml.urdf"),
        ("payload_unknown_link.ron", "gripper"),
    ] {
        let sc = repo(&format!("tests/corpus/scenario/{file}"));
        expect_fail(
            &["plan", &sc, "--out", out.to_str().unwrap()],
            3,
            &[file, place],
        );
        expect_fail(&["capacity", &sc], 3, &[file, place]);
    }
    assert!(!out.exists(), "nothing written for a bad scenario");
}

/// planar2 (crates/ffsm-planner/tests/data) with the computed-torque baseline of natural
/// frequency `omega` rad/s (one closed-loop run, no weight adaptation).
fn pd_scenario(dir: &Path, omega: f64) -> PathBuf {
    let data = Path::new(env!("CARGO_MANIFEST_DIR")).join("../ffsm-planner/tests/data");
    let text = std::fs::read_to_string(data.join("planar2.ron")).unwrap();
    let urdf = data.join("planar2.urdf");
    let text = text
        .replace(
            "\"planar2.urdf\"",
            &format!("{:?}", urdf.display().to_string()),
        )
        .replace(
            "controller: Sdre(gain: Exact, feedforward: true, penalty: Total),",
            &format!(
                "controller: ComputedTorquePd(natural_frequency: {omega:?}, damping_ratio: 1.0),"
            ),
        );
    assert!(text.contains("ComputedTorquePd"));
    let p = dir.join(format!("pd-{omega}.ron"));
    std::fs::write(&p, text).unwrap();
    p
}

fn snapshot(dir: &Path) -> Vec<(String, Vec<u8>)> {
    let mut v: Vec<(String, Vec<u8>)> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| {
            let e = e.unwrap();
            (
                e.file_name().to_string_lossy().into_owned(),
                std::fs::read(e.path()).unwrap(),
            )
        })
        .collect();
    v.sort();
    v
}

#[test]
fn a_run_that_diverges_stops_naming_time_and_quantity_and_keeps_the_previous_report() {
    let dir = TempDir::new("keep");
    let out = dir.0.join("report");
    // A good run writes the report (feasible or not: exit 0 or 6, files written either way).
    let good = pd_scenario(&dir.0, 5.0);
    let o = ffsm(&[
        "plan",
        good.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(
        matches!(o.status.code(), Some(0) | Some(6)),
        "first run: {}",
        stderr(&o)
    );
    let before = snapshot(&out);
    assert!(before.iter().any(|(n, _)| n == "report.md"), "{before:?}");
    assert!(before.iter().any(|(n, _)| n == "trajectory.csv"));
    // ω = 1e4 rad/s with dt = 5 ms: the explicit RK4 closed loop is unstable and blows up; the
    // divergence guard stops it steps before anything turns NaN.
    let bad = pd_scenario(&dir.0, 1e4);
    let e = expect_fail(
        &[
            "plan",
            bad.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ],
        4,
        &["diverged at step", "t = ", "state X = [q; q̇] = ["],
    );
    assert!(e.contains("rate error"), "no quantity named: {e}");
    assert!(!e.contains("not finite"), "a NaN reached: {e}");
    assert_eq!(snapshot(&out), before, "the previous report changed");
}

#[test]
fn an_overflow_in_simulate_exits_4_naming_time_and_quantity_and_keeps_the_old_output() {
    let dir = TempDir::new("simoverflow");
    let tau = dir.0.join("tau.csv");
    // Finite torques so large that the first RK4 stage overflows.
    std::fs::write(&tau, "t,tau1,tau2\n0,1e300,1e300\n").unwrap();
    let out = dir.0.join("traj.csv");
    std::fs::write(&out, "previous output\n").unwrap();
    let e = expect_fail(
        &[
            "simulate",
            "--robot",
            &arm2(),
            "--q0=0,0",
            "--torques",
            tau.to_str().unwrap(),
            "--dt",
            "0.01",
            "--duration",
            "1",
            "--out",
            out.to_str().unwrap(),
        ],
        4,
        &["t = 0 s", "state.qd (RK4 stage)", "not finite"],
    );
    assert!(e.contains("at t = 0.005 s"), "{e}");
    assert_eq!(std::fs::read_to_string(&out).unwrap(), "previous output\n");
    assert_eq!(
        std::fs::read_dir(&dir.0).unwrap().count(),
        2,
        "a temporary file was left"
    );
}
