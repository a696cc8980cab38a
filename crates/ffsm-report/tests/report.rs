//! The report writer on a real (small, infeasible) planning run: every file is written, summary.json carries the conventions.md keys with the run's numbers, the markdown states the failure, the CSVs have the documented layouts; on a task-space run, the IK and J_float conditioning lines carry the run's numbers; SVG ticks follow 1-2-5.

use ffsm_planner::{PlanResult, Problem, plan};
use ffsm_report::{ReportInput, svg, write_report};
use std::path::Path;

/// The report input of a planning run with no trade-off, ablation or note sections.
fn input<'a>(sc: &'a Problem, res: &'a PlanResult, not_built: Vec<String>) -> ReportInput<'a> {
    ReportInput {
        wall_time_s: 1.0,
        not_built,
        ..ReportInput::new(sc, res)
    }
}

#[test]
fn report_of_an_infeasible_run() {
    let p = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../ffsm-planner/tests/data/planar2-infeasible.ron");
    let sc = Problem::from_ron_file(&p).unwrap();
    let res = plan(&sc, &mut |_| {}).unwrap();
    let out = std::env::temp_dir().join(format!("ffsm-report-test-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&out);
    let input = input(&sc, &res, vec!["thing X".into()]);
    let files = write_report(&out, &input).unwrap();
    assert_eq!(files.len(), 14);
    for f in &files {
        assert!(f.exists(), "{}", f.display());
    }
    // No staging directory is left behind.
    assert!(std::fs::read_dir(&out).unwrap().all(|e| {
        !e.unwrap()
            .file_name()
            .to_string_lossy()
            .starts_with(".staging")
    }));
    let js: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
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
    ] {
        assert!(js.get(key).is_some(), "missing key {key}");
    }
    assert_eq!(js["constraints_satisfied"], false);
    let m = &res.best_iteration().metrics;
    assert_eq!(
        js["max_torque_actual"].as_f64().unwrap(),
        m.max_torque_actual
    );
    assert_eq!(js["final_ee_error"].as_array().unwrap().len(), 6);
    let md = std::fs::read_to_string(out.join("report.md")).unwrap();
    assert!(md.contains("No feasible plan found"));
    assert!(md.contains("thing X"));
    // every violation line states its unit, the same as the constraint table's (issue 20 item 5)
    let violations: Vec<&str> = md
        .lines()
        .skip_while(|l| !l.starts_with("### No feasible plan found"))
        .filter(|l| l.starts_with("- ") && l.contains(" vs limit "))
        .collect();
    assert!(!violations.is_empty(), "{md}");
    for l in &violations {
        assert!(!l.contains("SI units"), "{l}");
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
    assert!(md.contains(&format!("{:.2}", m.max_torque_actual)));
    let traj = std::fs::read_to_string(out.join("trajectory.csv")).unwrap();
    let header = traj.lines().next().unwrap();
    assert_eq!(
        header,
        "t,px,py,pz,qw,qx,qy,qz,q1,q2,vx,vy,vz,wx,wy,wz,qd1,qd2,p_x,p_y,p_z,L_x,L_y,L_z"
    );
    assert_eq!(traj.lines().count(), res.best_run.t.len() + 1);
    assert!(traj.lines().skip(1).all(|l| l.split(',').count() == 24));
    let tq = std::fs::read_to_string(out.join("torques.csv")).unwrap();
    assert_eq!(tq.lines().next().unwrap(), "t,tau1,tau2");
    assert_eq!(tq.lines().count(), res.best_run.t.len()); // header + K applied steps
    let fig = std::fs::read_to_string(out.join("fig8_torques_actual.svg")).unwrap();
    assert!(fig.starts_with("<svg") && fig.contains("polyline") && fig.contains("τ2"));
    let _ = std::fs::remove_dir_all(&out);
}

#[test]
fn ticks_are_one_two_five() {
    assert_eq!(
        svg::ticks(0.0, 10.0, 5),
        vec![0.0, 2.0, 4.0, 6.0, 8.0, 10.0]
    );
    // raw step 0.034/6 = 0.0057 → the next 1-2-5 step is 0.01: ticks −0.01, 0, 0.01, 0.02.
    let t = svg::ticks(-0.013, 0.021, 6);
    assert_eq!(t.len(), 4);
    assert!((t[1] - t[0] - 0.01).abs() < 1e-15 && (t[0] + 0.01).abs() < 1e-15);
}

/// A task-space run's report states the IK accuracy and the J_float conditioning with the
/// run's own numbers: the end effector is sent 0.2 m beyond the reach of the planar arm, so
/// J_float loses rank on the way and the damped samples are reported.
#[test]
fn report_states_the_j_float_conditioning_of_a_task_space_run() {
    // tests/data/planar2-stretch.ron: the end effector sent 0.2 m past the reach of the planar
    // arm. Tracked by the computed-torque baseline: the SDRE's total-torque law plans a deviation
    // of twice the move beyond the reach and is refused (crates/ffsm-planner/tests/divergence.rs);
    // this test is about the IK's report
    let file = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../ffsm-planner/tests/data/planar2-stretch.ron");
    let sc = Problem::from_ron_file(&file)
        .unwrap()
        .with_controller(ffsm_planner::file::ControllerSpec::ComputedTorquePd {
            natural_frequency: 2.0,
            damping_ratio: 1.0,
        })
        .unwrap();
    let res = plan(&sc, &mut |_| {}).unwrap();
    let ik = res.ik.as_ref().expect("a task-space run has an IK summary");
    let c = &ik.conditioning;
    let damped_from = c.first_damped_time.expect("the stretch is damped");
    let out = std::env::temp_dir().join(format!("ffsm-report-ik-test-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&out);
    let input = input(&sc, &res, vec![]);
    write_report(&out, &input).unwrap();
    let md = std::fs::read_to_string(out.join("report.md")).unwrap();
    let line = md
        .lines()
        .find(|l| l.starts_with("J_float conditioning:"))
        .expect("the report has the J_float conditioning line");
    assert!(
        line.contains(&format!(
            "smallest singular value {:.3e} at t = {:.3} s (damping λ = {})",
            c.min_singular_value, c.min_singular_time, c.damping
        )),
        "{line}"
    );
    assert!(
        line.contains(&format!(
            "near-singular (σ_min < λ, damped) on {} samples from t = {damped_from:.3} s",
            c.damped_samples
        )),
        "{line}"
    );
    assert!(md.contains(&format!(
        "IK of the task-space path: max deviation {:.5} m",
        ik.max_position_error
    )));
    let _ = std::fs::remove_dir_all(&out);
}

/// The published figures of a comparison, invented for the test (not the paper's).
fn figures() -> ffsm_report::PaperFigures {
    ffsm_report::PaperFigures {
        source: "published run X".into(),
        max_torque_desired: 11.0,
        max_torque_actual: 9.0,
        energy_ratio: 0.5,
        max_ee_position_error: 0.02,
        max_ee_orientation_error_deg: 1.5,
        final_ee_error: [0.1, 0.2, 0.3, 0.4, 0.5, 0.6],
        base_rate_limit_deg_s: 2.0,
        final_max_joint_rate_deg_s: 0.25,
        caveat: "Caveat sentence Y.".into(),
    }
}

#[test]
fn the_comparison_table_is_written_only_when_figures_are_given() {
    let p = Path::new(env!("CARGO_MANIFEST_DIR")).join("../ffsm-planner/tests/data/planar2.ron");
    let sc = Problem::from_ron_file(&p).unwrap();
    let res = plan(&sc, &mut |_| {}).unwrap();
    let plain = ffsm_report::report_md(&input(&sc, &res, vec![]));
    assert!(plain.starts_with("# Plan report: `planar2`"), "{plain}");
    assert!(!plain.contains("Paper vs this run"));
    assert!(!plain.contains("paper ("));
    let fig = figures();
    let mut with = input(&sc, &res, vec![]);
    with.paper = Some(&fig);
    let md = ffsm_report::report_md(&with);
    // the same scenario-agnostic title; the paper section comes with the figures (issue 20 item 3)
    assert!(md.starts_with("# Plan report: `planar2`"), "{md}");
    assert!(md.contains("## Paper vs this run"));
    assert!(md.contains("| quantity | published run X | this run |"));
    assert!(md.contains("| peak joint torque, desired path (N·m) | 11.00 |"));
    assert!(md.contains("| E_actual / E_desired (eq. 31) | 50.00 % |"));
    assert!(md.contains("Caveat sentence Y."));
}

/// The keys that docs/conventions.md lists for summary.json (the backticked names of its
/// "`summary.json` keys:" paragraph, before the `ffsm plan --json` extras).
fn documented_summary_keys() -> Vec<String> {
    let doc = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../../docs/conventions.md"),
    )
    .unwrap();
    let start = doc
        .find("`summary.json` keys:")
        .expect("the summary.json paragraph");
    let rest = &doc[start + "`summary.json` keys:".len()..];
    let end = rest
        .find("`ffsm plan --json`")
        .expect("the paragraph's end");
    rest[..end]
        .split('`')
        .skip(1)
        .step_by(2)
        .filter(|t| !t.is_empty() && t.chars().all(|c| c.is_ascii_alphanumeric() || c == '_'))
        .filter(|t| *t != "null")
        .map(str::to_string)
        .collect()
}

#[test]
fn every_documented_summary_key_is_present_and_typed() {
    use serde_json::Value;
    let p = Path::new(env!("CARGO_MANIFEST_DIR")).join("../ffsm-planner/tests/data/planar2.ron");
    let sc = Problem::from_ron_file(&p).unwrap();
    let res = plan(&sc, &mut |_| {}).unwrap();
    let js = ffsm_report::summary_json(&input(&sc, &res, vec!["x".into()]));
    let keys = documented_summary_keys();
    assert!(keys.len() >= 20, "read {keys:?}");
    let number = |v: &Value| v.as_f64().is_some_and(f64::is_finite);
    let numbers = |v: &Value, n: usize| {
        v.as_array()
            .is_some_and(|a| a.len() == n && a.iter().all(number))
    };
    for k in &keys {
        let v = js
            .get(k)
            .unwrap_or_else(|| panic!("summary.json lacks documented key `{k}`"));
        let ok = match k.as_str() {
            "scenario" | "trajectory_csv" | "torques_csv" | "desired_csv" => v.is_string(),
            "end_effector_csv" => v == ffsm_report::END_EFFECTOR_CSV,
            "animation_html" => v == ffsm_report::animation::ANIMATION_HTML,
            "constraints_satisfied" => v.is_boolean(),
            "iterations" | "best_iteration" => v.as_u64().is_some_and(|n| n >= 1),
            "final_ee_error" => numbers(v, 6),
            "max_base_rate_per_axis_deg_s" | "base_final_rpy_deg" => numbers(v, 3),
            "base_rotation_deg" | "base_drift_m" => number(v) && v.as_f64().unwrap_or(-1.0) >= 0.0,
            "controller" => {
                v["kind"].is_string() && v["feedforward"].is_boolean() && v.get("order").is_some()
            }
            "replan" => v.is_null() || v.is_object(),
            "front" => v.as_array().is_some_and(|a| {
                a.iter().all(|p| {
                    p["objective"].is_string()
                        && number(&p["tolerance_fraction"])
                        && number(&p["torque_ratio"])
                        && number(&p["energy_ratio"])
                        && number(&p["max_ee_position_error"])
                        && number(&p["max_ee_orientation_error_deg"])
                        && number(&p["max_base_angular_rate_deg_s"])
                        && p["feasible"].is_boolean()
                })
            }),
            "front_wall_time_s" | "robustness_wall_time_s" => v.is_null() || number(v),
            // null without the studies of `cargo xtask reproduce` (their rows: tests/sections.rs)
            "robustness" => v.is_null() || v.is_array(),
            "paper_method_alone" => {
                v.is_null() || (v["sweep"].is_array() && v.get("best").is_some())
            }
            "aborted" => v.is_null() || v.is_string(),
            "not_built" => v.as_array().is_some_and(|a| a.iter().all(Value::is_string)),
            "dt"
            | "max_torque_desired"
            | "max_torque_actual"
            | "energy_desired"
            | "energy_actual"
            | "max_ee_position_error"
            | "max_ee_orientation_error_deg"
            | "max_base_angular_rate_deg_s"
            | "final_max_joint_rate_deg_s"
            | "cost_J"
            | "controller_time_per_step_s"
            | "wall_time_s" => number(v),
            other => panic!("documented key `{other}` has no type check here: add one"),
        };
        assert!(ok, "summary.json key `{k}` has the wrong type: {v}");
    }
}

#[test]
fn prismatic_joints_are_labelled_in_their_own_units() {
    let p = Path::new(env!("CARGO_MANIFEST_DIR")).join("../ffsm-planner/tests/data/slider2.ron");
    let sc = Problem::from_ron_file(&p).unwrap();
    let res = plan(&sc, &mut |_| {}).unwrap();
    let md = ffsm_report::report_md(&input(&sc, &res, vec![]));
    // Joint 2 is prismatic: its effort row in N, its rate in m/s, its position limit in m (the
    // constraint table; the margin table of "What was planned" has the unit in its own column).
    let row_in = |section: &str, label: &str, idx: &str| {
        let at = md.find(section).unwrap_or_else(|| panic!("no {section}"));
        md[at..]
            .lines()
            .find(|l| l.starts_with(&format!("| {label} | {idx} |")))
            .unwrap_or_else(|| panic!("no row `{label}` [{idx}] in\n{md}"))
            .to_string()
    };
    let row = |label: &str, idx: &str| row_in("## Constraints of the returned plan", label, idx);
    let margin = row_in(
        "### Margin of every constraint",
        "joint position (upper limit)",
        "2",
    );
    assert!(margin.contains("| 0.30000 | 0.40000 | m |"), "{margin}");
    assert!(row("joint torque (upper limit)", "2").contains(" N |"));
    assert!(row("joint torque (upper limit)", "1").contains(" N·m |"));
    assert!(row("joint rate", "2").contains(" m/s |"));
    assert!(row("joint rate", "1").contains(" deg/s |"));
    let pos = row("joint position (upper limit)", "2");
    assert!(pos.contains("0.40000 m"), "{pos}");
    assert!(row("joint position (upper limit)", "1").contains("160.00000 deg"));
    let figs = ffsm_report::figures(&sc, &res);
    let joints = &figs
        .iter()
        .find(|(n, _)| *n == "fig5_joints.svg")
        .unwrap()
        .1;
    assert!(joints.contains("joint position (deg; joint 2 in m)"));
    let torques = &figs
        .iter()
        .find(|(n, _)| *n == "fig8_torques_actual.svg")
        .unwrap()
        .1;
    assert!(torques.contains("torque (N·m; joint 2 in N)"));
}
