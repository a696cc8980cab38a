//! Integration tests of `ffsm plan` and `ffsm capacity` on tests/data/sat6-short.ron (robots/sat6 with a 300 kg payload, a 3.5 s joint move): outputs exist and parse, JSON keys, the capacity bracket re-checked by independent `ffsm plan` runs, capacity monotone in the torque limit, and user errors (file, line or field, exit code).

use serde_json::Value;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

const BIN: &str = env!("CARGO_BIN_EXE_ffsm");

fn data(name: &str) -> String {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data")
        .join(name)
        .display()
        .to_string()
}

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("ffsm-cli-plan-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn ffsm(args: &[&str]) -> Output {
    Command::new(BIN).args(args).output().expect("run ffsm")
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

fn plan_json(out: &Path, extra: &[&str]) -> (Output, Option<Value>) {
    let sc = data("sat6-short.ron");
    let mut args = vec![
        "plan",
        sc.as_str(),
        "--out",
        out.to_str().unwrap(),
        "--json",
    ];
    args.extend_from_slice(extra);
    let o = ffsm(&args);
    let v = serde_json::from_slice(&o.stdout).ok();
    (o, v)
}

#[test]
fn plan_writes_the_report_and_summary_keys() {
    let out = tmp("report");
    let (o, v) = plan_json(&out, &[]);
    assert!(o.status.success(), "{}", stderr(&o));
    let v = v.expect("stdout is JSON");
    for key in [
        "scenario",
        "dt",
        "iterations",
        "constraints_satisfied",
        "max_torque_desired",
        "max_torque_actual",
        "energy_desired",
        "energy_actual",
        "max_ee_position_error",
        "max_ee_orientation_error_deg",
        "final_ee_error",
        "max_base_angular_rate_deg_s",
        "final_max_joint_rate_deg_s",
        "cost_J",
        "controller",
        "wall_time_s",
        "trajectory_csv",
        "torques_csv",
        "out_dir",
        "files",
        "payload_mass",
    ] {
        assert!(v.get(key).is_some(), "missing key {key} in {v}");
    }
    assert_eq!(v["constraints_satisfied"], true);
    assert_eq!(v["payload_mass"], 300.0);
    assert_eq!(v["final_ee_error"].as_array().unwrap().len(), 6);
    // summary.json on disk holds the same conventions.md keys.
    let s: Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(s["max_torque_actual"], v["max_torque_actual"]);
    let md = std::fs::read_to_string(out.join("report.md")).unwrap();
    assert!(md.contains("sat6-short"));
    // A user's own scenario gets a plan report, not the paper comparison of the reproduction.
    assert!(md.starts_with("# Plan report: `sat6-short`"), "{md}");
    assert!(!md.contains("Paper vs this run") && !md.contains("413.26"));
    assert!(!md.contains("## Trade-off"), "no study without --study");
    // Trajectory: ffsm simulate's traj.csv layout for 6 joints, rows of finite numbers.
    let traj = std::fs::read_to_string(out.join(v["trajectory_csv"].as_str().unwrap())).unwrap();
    let mut lines = traj.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    assert_eq!(header.len(), 1 + 7 + 6 + 6 + 6 + 6);
    assert_eq!(
        &header[..8],
        ["t", "px", "py", "pz", "qw", "qx", "qy", "qz"]
    );
    let rows: Vec<Vec<f64>> = lines
        .map(|l| l.split(',').map(|x| x.parse::<f64>().unwrap()).collect())
        .collect();
    assert!(rows.len() > 300);
    assert!(
        rows.iter()
            .all(|r| r.len() == header.len() && r.iter().all(|x| x.is_finite()))
    );
    let tq = std::fs::read_to_string(out.join(v["torques_csv"].as_str().unwrap())).unwrap();
    assert!(tq.starts_with("t,tau1,tau2,tau3,tau4,tau5,tau6\n"));
    // Every listed file exists; the SVGs are SVG documents.
    let files = v["files"].as_array().unwrap();
    assert!(files.len() >= 10);
    for f in files {
        let p = out.join(f.as_str().unwrap());
        let text = std::fs::read_to_string(&p).unwrap();
        if p.extension().is_some_and(|e| e == "svg") {
            assert!(
                text.contains("<svg") && text.trim_end().ends_with("</svg>"),
                "{p:?}"
            );
        }
    }
    // Nothing half-written is left: no staging directory, no temporary file.
    for e in std::fs::read_dir(&out).unwrap() {
        let name = e.unwrap().file_name().to_string_lossy().into_owned();
        assert!(!name.starts_with('.'), "left over: {name}");
    }
    std::fs::remove_dir_all(&out).unwrap();
}

#[test]
fn plan_with_study_writes_the_tradeoff_and_ablation_tables() {
    let out = tmp("study");
    let (o, v) = plan_json(&out, &["--study"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(v.is_some());
    let md = std::fs::read_to_string(out.join("report.md")).unwrap();
    assert!(md.contains("## Trade-off"), "{md}");
    assert!(md.contains("| scenario as given |"));
    // sat6-short does not re-plan: no tolerance-fraction rows; R scaled and the ablations are run.
    assert!(md.contains("| R × 10 (re-planned path) |"));
    assert!(!md.contains("re-planning within 0.3"));
    assert!(md.contains("## Ablations"));
    assert!(md.contains("| costate feed-forward off |"));
    assert!(md.contains("| baseline computed-torque PD on the desired path |"));
    assert!(out.join("tradeoff.svg").exists());
    std::fs::remove_dir_all(&out).unwrap();
}

#[test]
fn capacity_bracket_is_verified_and_monotone_in_torque_limit() {
    let out = tmp("capacity");
    let sc = data("sat6-short.ron");
    let tol = 40.0;
    let o = ffsm(&[
        "capacity",
        &sc,
        "--mass-range",
        "50..1500",
        "--tol",
        "40",
        "--torque-limits",
        "50,90",
        "--out",
        out.to_str().unwrap(),
        "--json",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let v: Value = serde_json::from_slice(&o.stdout).unwrap();
    for key in ["family", "mass_range", "tol", "points_per_round", "results"] {
        assert!(v.get(key).is_some(), "missing {key}");
    }
    let res = v["results"].as_array().unwrap();
    assert_eq!(res.len(), 2);
    let mut caps = Vec::new();
    for r in res {
        assert_eq!(r["status"], "bracketed", "{r}");
        let cap = r["capacity"].as_f64().unwrap();
        let bad = r["infeasible_at"].as_f64().unwrap();
        assert!(bad > cap && bad - cap <= tol + 1e-9, "{r}");
        caps.push(cap);
    }
    // Capacity against torque limit: a larger limit carries at least as much (to the tolerance).
    assert!(caps[1] >= caps[0] - tol, "{caps:?}");
    assert!(
        caps[1] > caps[0],
        "90 N·m should carry more than 50 N·m: {caps:?}"
    );
    // Independent check with ffsm plan at the 50 N·m limit: the capacity is feasible (exit 0),
    // capacity + tol is not (exit 6, the best plan still written).
    let (o, p) = plan_json(
        &out.join("at-capacity"),
        &[
            "--payload-mass",
            &format!("{}", caps[0]),
            "--torque-limit",
            "50",
        ],
    );
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert_eq!(p.unwrap()["constraints_satisfied"], true);
    let (o, p) = plan_json(
        &out.join("above"),
        &[
            "--payload-mass",
            &format!("{}", caps[0] + tol),
            "--torque-limit",
            "50",
        ],
    );
    assert_eq!(o.status.code(), Some(6), "{}", stderr(&o));
    assert_eq!(p.unwrap()["constraints_satisfied"], false);
    assert!(stderr(&o).contains("no feasible plan"));
    // Table, CSV and SVG on disk.
    let csv = std::fs::read_to_string(out.join("capacity.csv")).unwrap();
    let mut lines = csv.lines();
    assert_eq!(
        lines.next(),
        Some("torque_limit,capacity,infeasible_at,status,evaluations")
    );
    let first: Vec<&str> = lines.next().unwrap().split(',').collect();
    assert_eq!(first[0].parse::<f64>().unwrap(), 50.0);
    assert_eq!(first[1].parse::<f64>().unwrap(), caps[0]);
    // The SVG (issue 20 item 4): both sides of each bracket, marked and labelled in kg; the
    // infeasible side hollow and red, with its legend row.
    let svg = std::fs::read_to_string(out.join("capacity.svg")).unwrap();
    assert!(svg.contains("<svg") && svg.contains("torque limit"));
    assert!(svg.contains(">capacity (feasible)</text>"), "{svg}");
    assert!(svg.contains(">infeasible above</text>"), "{svg}");
    assert_eq!(
        svg.matches(r##"r="2.5" fill="#1f77b4""##).count(),
        2,
        "{svg}"
    );
    // two probes and the legend's sample
    assert_eq!(svg.matches(r##"<circle class="ring""##).count(), 3, "{svg}");
    assert!(svg.contains(r##"fill="white" stroke="#d62728""##), "{svg}");
    for r in res {
        for key in ["capacity", "infeasible_at"] {
            let label = format!(">{:.2} kg</text>", r[key].as_f64().unwrap());
            assert!(svg.contains(&label), "{label} not in {svg}");
        }
    }
    assert_eq!(svg.matches(r#"class="point-label""#).count(), 4, "{svg}");
    let j: Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("capacity.json")).unwrap()).unwrap();
    assert_eq!(j["results"], v["results"]);
    std::fs::remove_dir_all(&out).unwrap();
}

#[test]
fn missing_scenario_names_the_file() {
    let o = ffsm(&["plan", "no/such/scenario.ron", "--out", "/tmp/never"]);
    assert_eq!(o.status.code(), Some(3));
    let e = stderr(&o);
    assert!(
        e.contains("no/such/scenario.ron") && e.contains("cannot read"),
        "{e}"
    );
    let o = ffsm(&["capacity", "no/such/scenario.ron"]);
    assert_eq!(o.status.code(), Some(3));
    assert!(stderr(&o).contains("no/such/scenario.ron"));
}

#[test]
fn bad_field_and_bad_syntax_name_file_and_place() {
    let dir = tmp("bad");
    let text = std::fs::read_to_string(data("sat6-short.ron")).unwrap();
    let robots = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../robots");
    let text = text
        .replace("../../../../robots", robots.to_str().unwrap())
        .replace("ee_position_tol_m: 0.01", "ee_position_tol_m: -0.01");
    let bad = dir.join("bad-field.ron");
    std::fs::write(&bad, &text).unwrap();
    let o = ffsm(&[
        "plan",
        bad.to_str().unwrap(),
        "--out",
        dir.join("o").to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(3));
    let e = stderr(&o);
    assert!(
        e.contains("bad-field.ron") && e.contains("constraints.ee_position_tol_m"),
        "{e}"
    );
    assert!(
        !dir.join("o").exists(),
        "nothing written for a bad scenario"
    );
    // A syntax error: file:line:column.
    let syn = dir.join("bad-syntax.ron");
    std::fs::write(
        &syn,
        text.replace("ee_frame: \"ee\",", "ee_frame: \"ee\" oops,"),
    )
    .unwrap();
    let o = ffsm(&["capacity", syn.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(3));
    let e = stderr(&o);
    let line = text.lines().position(|l| l.contains("ee_frame")).unwrap() + 1;
    assert!(e.contains(&format!("bad-syntax.ron`:{line}:")), "{e}");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn bad_mass_range_and_flags_are_usage_errors() {
    let sc = data("sat6-short.ron");
    for bad in ["800..50", "abc", "10-20", "0..100", "-5..100"] {
        let o = ffsm(&["capacity", &sc, "--mass-range", bad]);
        assert_eq!(o.status.code(), Some(2), "{bad}: {}", stderr(&o));
        let e = stderr(&o);
        assert!(
            e.contains("--mass-range") && e.contains("LO..HI"),
            "{bad}: {e}"
        );
    }
    let o = ffsm(&["capacity", &sc, "--tol", "0"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("--tol"));
    let o = ffsm(&["capacity", &sc, "--torque-limits", "50,x"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("--torque-limits"));
    let o = ffsm(&["plan", &sc, "--out", "/tmp/never", "--payload-mass", "-3"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("--payload-mass"));
}

#[test]
fn help_has_examples_and_exit_codes() {
    for cmd in ["plan", "capacity"] {
        let o = ffsm(&[cmd, "--help"]);
        assert!(o.status.success());
        let h = String::from_utf8_lossy(&o.stdout);
        assert!(h.contains("Example") && h.contains("Exit codes"), "{h}");
        assert!(h.contains(&format!("ffsm {cmd} robots/scenarios/sat6-move.ron")));
    }
}

/// An infeasible plan's message states the iteration budget and how many runs ended (issue 17:
/// it said "within 2 iteration(s)" when the budget was 4), and exits 6.
#[test]
fn an_infeasible_plan_names_the_budget() {
    let out = tmp("infeasible");
    let sc = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../ffsm-planner/tests/data/planar2-infeasible.ron")
        .display()
        .to_string();
    let o = ffsm(&["plan", sc.as_str(), "--out", out.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(6), "{}", stderr(&o));
    let e = stderr(&o);
    assert!(e.contains("within the budget of 6 iteration(s) ("), "{e}");
    assert!(e.contains("ran to the end"), "{e}");
    // the violation lines give the constraint's unit (issue 20 item 5)
    let out = String::from_utf8_lossy(&o.stdout);
    let v: Vec<&str> = out.lines().filter(|l| l.starts_with("violated")).collect();
    assert!(!v.is_empty(), "{out}");
    for l in v {
        assert!(
            [
                "N·m vs limit",
                " m vs limit",
                "deg vs limit",
                "deg/s vs limit"
            ]
            .iter()
            .any(|u| l.contains(u)),
            "no unit: {l}"
        );
    }
}

/// `ffsm capacity` on a scenario without a payload is a scenario error naming the file and the
/// field, not a message behind a placeholder prefix (issue 20: "SCENARIO: scenario … has no
/// `payload` field"); exit code 3.
#[test]
fn capacity_without_a_payload_names_the_scenario_field() {
    let sc = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../ffsm-planner/tests/data/planar2.ron")
        .display()
        .to_string();
    let o = ffsm(&["capacity", sc.as_str()]);
    assert_eq!(o.status.code(), Some(3), "{}", stderr(&o));
    let e = stderr(&o);
    assert!(e.contains("planar2.ron`: field `payload`: missing"), "{e}");
    assert!(!e.contains("SCENARIO:"), "{e}");
}
