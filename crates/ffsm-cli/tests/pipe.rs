//! The `ffsm` binary in a pipe whose reader goes away: for every subcommand, a standard output closed before or while the command prints ends it quietly (exit 0, no panic message or backtrace on stderr).

use std::io::Read;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};

const BIN: &str = env!("CARGO_BIN_EXE_ffsm");

fn data(name: &str) -> String {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data")
        .join(name)
        .display()
        .to_string()
}

fn robot(name: &str) -> String {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../robots")
        .join(name)
        .display()
        .to_string()
}

struct TempDir(PathBuf);
impl TempDir {
    fn new(tag: &str) -> Self {
        let p = std::env::temp_dir().join(format!("ffsm-cli-pipe-{tag}-{}", std::process::id()));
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

/// Runs `ffsm args` with standard output a pipe whose read end is closed after reading
/// `keep` bytes (0: closed right after the start); returns the bytes read, the exit code and
/// stderr.
fn run_closed(args: &[&str], keep: usize) -> (Vec<u8>, Option<i32>, String) {
    let mut child = Command::new(BIN)
        .args(args)
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("spawn ffsm");
    let mut stdout = child.stdout.take().expect("stdout pipe");
    let mut head = vec![0u8; keep];
    stdout.read_exact(&mut head).expect("the first bytes");
    drop(stdout);
    let out = child.wait_with_output().expect("wait for ffsm");
    (
        head,
        out.status.code(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

/// Asserts the quiet end: exit code 0 and nothing on stderr that a panic prints.
fn assert_quiet(what: &str, code: Option<i32>, stderr: &str) {
    for bad in ["panicked", "Broken pipe", "backtrace", "failed printing"] {
        assert!(
            !stderr.contains(bad),
            "{what}: stderr has {bad:?}:\n{stderr}"
        );
    }
    assert_eq!(code, Some(0), "{what}: exit code; stderr:\n{stderr}");
}

/// A serial chain of `n` revolute joints on a free-floating base, as URDF text.
fn chain_urdf(n: usize) -> String {
    let mut s = String::from(
        r#"<?xml version="1.0"?>
<robot name="chain">
  <link name="l0"><inertial><origin xyz="0 0 0" rpy="0 0 0"/><mass value="200"/><inertia ixx="30" ixy="0" ixz="0" iyy="30" iyz="0" izz="30"/></inertial></link>
"#,
    );
    for i in 1..=n {
        let axis = ["1 0 0", "0 1 0", "0 0 1"][i % 3];
        s.push_str(&format!(
            r#"  <joint name="j{i}" type="revolute"><parent link="l{p}"/><child link="l{i}"/><origin xyz="0 0 0.3" rpy="0 0 0"/><axis xyz="{axis}"/><limit lower="-3" upper="3" effort="100" velocity="1"/></joint>
  <link name="l{i}"><inertial><origin xyz="0 0 0.15" rpy="0 0 0"/><mass value="2"/><inertia ixx="0.02" ixy="0" ixz="0" iyy="0.02" iyz="0" izz="0.01"/></inertial></link>
"#,
            p = i - 1
        ));
    }
    s.push_str(&format!(
        r#"  <joint name="ee_fixed" type="fixed"><parent link="l{n}"/><child link="ee"/><origin xyz="0 0 0.3" rpy="0 0 0"/></joint>
  <link name="ee"/>
</robot>
"#
    ));
    s
}

#[test]
fn inspect_ends_quietly_when_stdout_closes_at_once() {
    let (urdf, payload) = (robot("ffsm7.urdf"), robot("ffsm7.payload.ron"));
    let q = "--q=-0.35,0,-0.17,-2.44,1.92,2.71,1.22";
    for json in [true, false] {
        let mut args = vec!["inspect", "--robot", &urdf, "--payload", &payload, q];
        if json {
            args.push("--json");
        }
        let (_, code, err) = run_closed(&args, 0);
        assert_quiet(&format!("inspect json={json}"), code, &err);
    }
}

/// Output larger than a pipe buffer (64 KiB on Linux): `ffsm` is still writing when the reader
/// leaves after 200 bytes, so the write itself meets the closed pipe.
#[test]
fn inspect_ends_quietly_when_stdout_closes_after_200_bytes() {
    let dir = TempDir::new("inspect");
    let n = 60;
    let urdf = dir.0.join("chain.urdf");
    std::fs::write(&urdf, chain_urdf(n)).expect("write urdf");
    let urdf = urdf.display().to_string();
    let q = format!("--q={}", vec!["0.1"; n].join(","));
    for json in [true, false] {
        let mut args = vec!["inspect", "--robot", &urdf, &q];
        if json {
            args.push("--json");
        }
        // the whole output: beyond a pipe buffer
        let full = Command::new(BIN).args(&args).output().expect("run ffsm");
        assert!(
            full.status.success(),
            "{}",
            String::from_utf8_lossy(&full.stderr)
        );
        assert!(full.stdout.len() > 65_536, "{} bytes", full.stdout.len());
        let (head, code, err) = run_closed(&args, 200);
        assert_quiet(&format!("inspect json={json}"), code, &err);
        assert_eq!(head, full.stdout[..200]);
    }
}

#[test]
fn simulate_ends_quietly_with_stdout_closed_and_writes_its_file() {
    let dir = TempDir::new("simulate");
    let tau = dir.0.join("torques.csv");
    std::fs::write(&tau, "t,tau1,tau2\n0,2.0,-1.0\n").expect("write torques");
    let out = dir.0.join("traj.csv");
    let (urdf, tau_s, out_s) = (
        data("arm2.urdf"),
        tau.display().to_string(),
        out.display().to_string(),
    );
    let args = [
        "simulate",
        "--robot",
        &urdf,
        "--q0=-0.3,0.5",
        "--torques",
        &tau_s,
        "--dt",
        "0.01",
        "--duration",
        "0.1",
        "--out",
        &out_s,
    ];
    let (_, code, err) = run_closed(&args, 0);
    assert_quiet("simulate", code, &err);
    assert_eq!(
        std::fs::read_to_string(&out)
            .expect("traj.csv")
            .lines()
            .count(),
        1 + 11
    );
}

#[test]
fn plan_ends_quietly_when_stdout_closes_and_keeps_its_report() {
    let sc = data("sat6-short.ron");
    for json in [true, false] {
        let dir = TempDir::new(if json { "plan-json" } else { "plan-table" });
        let out = dir.0.display().to_string();
        let mut args = vec!["plan", &sc, "--out", &out];
        if json {
            args.push("--json");
        }
        let (_, code, err) = run_closed(&args, 0);
        assert_quiet(&format!("plan json={json}"), code, &err);
        assert!(dir.0.join("summary.json").is_file());
    }
}

#[test]
fn capacity_ends_quietly_when_stdout_closes() {
    let sc = data("sat6-short.ron");
    for json in [true, false] {
        let mut args = vec!["capacity", &sc, "--mass-range", "50..600", "--tol", "200"];
        if json {
            args.push("--json");
        }
        let (_, code, err) = run_closed(&args, 0);
        assert_quiet(&format!("capacity json={json}"), code, &err);
    }
}

#[test]
fn help_ends_quietly_when_stdout_closes() {
    let (_, code, err) = run_closed(&["--help"], 0);
    assert_quiet("--help", code, &err);
}
