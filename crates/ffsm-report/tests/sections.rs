//! The reproduction's study sections of a report — robustness to model error and the paper's method alone — from real planar-arm runs and a stopped one: summary.json rows with the documented keys, the report.md tables, the plot.

use ffsm_planner::study::{PaperMethodRun, RobustnessController, RobustnessRun};
use ffsm_planner::{PlannerError, Problem, plan};
use ffsm_report::{PaperMethod, Robustness};
use std::path::Path;

fn planar2() -> Problem {
    let p = Path::new(env!("CARGO_MANIFEST_DIR")).join("../ffsm-planner/tests/data/planar2.ron");
    Problem::from_ron_file(p).unwrap()
}

fn stopped() -> PlannerError {
    PlannerError::InvalidArgument {
        name: "test",
        reason: "a stopped run".into(),
    }
}

#[test]
fn the_robustness_section_lists_every_run() {
    let pb = planar2();
    let runs = vec![
        RobustnessRun {
            perturbation: "nominal".into(),
            controller: RobustnessController::SdreExact,
            result: plan(&pb, &mut |_| {}),
        },
        RobustnessRun {
            perturbation: "payload mass +10 %".into(),
            controller: RobustnessController::SdreExact,
            result: plan(&pb, &mut |_| {}),
        },
        RobustnessRun {
            perturbation: "payload mass +10 %".into(),
            controller: RobustnessController::OpenLoop,
            result: Err(stopped()),
        },
    ];
    let r = Robustness::from_runs(&runs, (0.01, 1.0), 1.5);
    let js = r.json();
    let rows = js.as_array().unwrap();
    assert_eq!(rows.len(), 3);
    for row in rows {
        for k in [
            "perturbation",
            "controller",
            "max_ee_position_error",
            "max_ee_orientation_error_deg",
            "torque_ratio",
            "within_tolerance",
            "failure",
        ] {
            assert!(row.get(k).is_some(), "{k} missing in {row}");
        }
    }
    assert!(rows[0]["max_ee_position_error"].as_f64().unwrap() < 0.01);
    assert_eq!(rows[0]["within_tolerance"], true);
    assert!(rows[2]["max_ee_position_error"].is_null());
    assert_eq!(rows[2]["within_tolerance"], false);
    assert!(
        rows[2]["failure"]
            .as_str()
            .unwrap()
            .contains("a stopped run")
    );
    let md = r.markdown();
    assert!(md.contains("## Robustness to model error"), "{md}");
    assert!(
        md.contains("| perturbation | sdre-exact | open-loop |"),
        "{md}"
    );
    assert!(
        md.contains("| payload mass +10 % |") && md.contains("stopped ✗"),
        "{md}"
    );
    let svg = r.svg();
    assert!(
        svg.contains("<svg") && svg.contains("tolerance 0.01 m"),
        "{svg}"
    );
    assert!(Robustness::default().markdown().is_empty());
}

#[test]
fn the_paper_method_section_picks_the_best_feasible_scale() {
    let pb = planar2();
    let runs = vec![
        PaperMethodRun {
            r_scale: 1.0,
            result: plan(&pb, &mut |_| {}),
        },
        PaperMethodRun {
            r_scale: 10.0,
            result: plan(&pb.with_r_scaled(10.0).unwrap(), &mut |_| {}),
        },
        PaperMethodRun {
            r_scale: 100.0,
            result: Err(stopped()),
        },
    ];
    let pm = PaperMethod::from_runs(&runs, 2.0);
    let js = pm.json();
    let sweep = js["sweep"].as_array().unwrap();
    assert_eq!(sweep.len(), 3);
    for k in [
        "r_scale",
        "constraints_satisfied",
        "iterations",
        "best_iteration",
        "max_torque_desired",
        "max_torque_actual",
        "energy_desired",
        "energy_actual",
        "torque_ratio",
        "energy_ratio",
        "max_ee_position_error",
        "max_ee_orientation_error_deg",
        "max_base_angular_rate_deg_s",
        "r_profile_range",
    ] {
        assert!(sweep[0].get(k).is_some(), "{k} missing in {}", sweep[0]);
    }
    assert!(
        sweep[2]["failure"]
            .as_str()
            .unwrap()
            .contains("a stopped run")
    );
    // the best is the feasible scale with the least peak-torque ratio
    let best = &js["best"];
    let ratio = |v: &serde_json::Value| v["torque_ratio"].as_f64().unwrap();
    let feasible: Vec<&serde_json::Value> = sweep[..2]
        .iter()
        .filter(|v| v["constraints_satisfied"] == true)
        .collect();
    assert!(!feasible.is_empty());
    let least = feasible
        .iter()
        .map(|v| ratio(v))
        .fold(f64::INFINITY, f64::min);
    assert_eq!(ratio(best), least);
    let md = pm.markdown();
    assert!(md.contains("## The paper's method alone"), "{md}");
    assert!(md.contains("Best feasible: R, ξ_R ×"), "{md}");
    assert!(md.contains("| 100 | stopped: "), "{md}");
}

/// The report states the base's rotation and drift (issue 20 item 1), the same numbers as
/// summary.json, and embeds its figures as Markdown images (item 4).
#[test]
fn the_report_states_the_base_motion_and_embeds_the_figures() {
    let pb = planar2();
    let res = plan(&pb, &mut |_| {}).unwrap();
    let b = ffsm_report::BaseMotion::of(&res).unwrap();
    // the planar arm turns its base about z only, and the base moves in the plane
    assert!(b.rotation_deg > 0.1, "{b:?}");
    assert!((b.axis[2].abs() - 1.0).abs() < 1e-9, "{b:?}");
    assert!(
        b.drift_m > 0.0 && b.displacement_m[2].abs() < 1e-12,
        "{b:?}"
    );
    let input = ffsm_report::ReportInput::new(&pb, &res);
    let js = ffsm_report::summary_json(&input);
    assert_eq!(js["base_rotation_deg"].as_f64().unwrap(), b.rotation_deg);
    assert_eq!(js["base_drift_m"].as_f64().unwrap(), b.drift_m);
    let md = ffsm_report::report_md(&input);
    assert!(md.contains("## Base motion"), "{md}");
    assert!(
        md.contains(&format!("the base turned by **{:.4}°**", b.rotation_deg)),
        "{md}"
    );
    assert!(
        md.contains(&format!("drifted **{:.4} m**", b.drift_m)),
        "{md}"
    );
    for (f, _) in ffsm_report::FIGURES {
        assert!(md.contains(&format!("]({f})")), "{f} not embedded");
    }
}

/// An infeasible plan's report names the binding constraint and a concrete next step (issue 20
/// item 3); on the torque-limited planar arm the duration it suggests makes the plan feasible.
#[test]
fn an_infeasible_report_says_what_to_do_and_the_advice_works() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../ffsm-planner/tests/data");
    let file = dir.join("planar2-infeasible.ron");
    let pb = Problem::from_ron_file(&file).unwrap();
    let res = plan(&pb, &mut |_| {}).unwrap();
    assert!(!res.feasible);
    let md = ffsm_report::report_md(&ffsm_report::ReportInput::new(&pb, &res));
    let line = md
        .lines()
        .find(|l| l.starts_with("**What to do:**"))
        .unwrap_or_else(|| panic!("no advice in {md}"));
    assert!(
        line.contains("the binding constraint is the joint torque"),
        "{line}"
    );
    let t: f64 = line
        .split("to about ")
        .nth(1)
        .and_then(|r| r.split(" s").next())
        .and_then(|x| x.parse().ok())
        .unwrap_or_else(|| panic!("no duration in {line}"));
    assert!(t > 4.0, "{line}");
    let text = std::fs::read_to_string(&file)
        .unwrap()
        .replace("duration: 4.0", &format!("duration: {t}"))
        .replace("horizon: 4.0", &format!("horizon: {t}"));
    let slower = Problem::from_ron_str(&text, &file, &dir).unwrap();
    let res = plan(&slower, &mut |_| {}).unwrap();
    assert!(res.feasible, "{:?}", res.best_iteration().report);
    assert!(ffsm_report::next_step(&slower, &res).is_none());
}
