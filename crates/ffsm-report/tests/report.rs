//! The report writer on a real (small, infeasible) planning run: every file is written, summary.json carries the conventions.md keys with the run's numbers, the markdown states the failure, the CSVs have the documented layouts; on a task-space run, the IK and J_float conditioning lines carry the run's numbers; SVG ticks follow 1-2-5.

use ffsm_planner::{PlanResult, Scenario, plan};
use ffsm_report::{ReportInput, svg, write_report};
use std::path::Path;

/// The report input of a planning run with no trade-off, ablation or note sections.
fn input<'a>(sc: &'a Scenario, res: &'a PlanResult, not_built: Vec<String>) -> ReportInput<'a> {
    ReportInput {
        scenario: sc,
        plan: res,
        wall_time_s: 1.0,
        not_built,
        tradeoff: vec![],
        ablations: vec![],
        notes: vec![],
    }
}

#[test]
fn report_of_an_infeasible_run() {
    let p = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../ffsm-planner/tests/data/planar2-infeasible.ron");
    let sc = Scenario::from_ron_file(&p).unwrap();
    let res = plan(&sc, &mut |_| {}).unwrap();
    let out = std::env::temp_dir().join(format!("ffsm-report-test-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&out);
    let input = input(&sc, &res, vec!["thing X".into()]);
    let files = write_report(&out, &input).unwrap();
    assert_eq!(files.len(), 12);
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
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../ffsm-planner/tests/data");
    let text = std::fs::read_to_string(dir.join("planar2.ron")).unwrap();
    let old =
        "motion: JointPolynomialDelta(profile: Quintic, dq_deg: [60.0, 45.0], duration: 4.0),";
    assert!(text.contains(old));
    // the end effector at q = 10°, 30° with the base at the origin, moved 0.2 m past the reach
    // along the arm's direction at 25° (as crates/ffsm-planner/tests/faults.rs)
    let (r0, a) = (2.0 * 15f64.to_radians().cos(), 25f64.to_radians());
    let (x, y) = (
        0.5 + 10f64.to_radians().cos() + 40f64.to_radians().cos() + (2.2 - r0) * a.cos(),
        10f64.to_radians().sin() + 40f64.to_radians().sin() + (2.2 - r0) * a.sin(),
    );
    let motion = format!(
        "motion: TaskSpace(waypoints: [(t: 3.0, position: ({x}, {y}, 0.0))], scaling: Quintic, \
         ik: (damping: 0.01, error_gain: 2.0, null_space: None, orientation_scale: 0.001)),"
    );
    let sc = Scenario::from_ron_str(&text.replace(old, &motion), Path::new("stretch.ron"), &dir)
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
