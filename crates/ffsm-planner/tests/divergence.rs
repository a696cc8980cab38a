//! Regression tests of the closed-loop divergences of the SDRE law on the paper scenario without re-planning: the total-torque law with the costate feed-forward at larger control weights runs to the end with bounded joint rates (docs/theory.md §3, "Realizing the planned trajectory"), and gains too fast for the control period are refused before the run with the fix named.

use ffsm_planner::{Problem, plan};
use std::path::Path;

fn paper_with_r(r: f64) -> Problem {
    paper_with(r, 1e10, 1e8)
}

fn paper_with(r: f64, q_position: f64, q_velocity: f64) -> Problem {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../robots/scenarios");
    let text = std::fs::read_to_string(dir.join("paper-7dof.ron")).unwrap();
    let text: String = text
        .lines()
        .filter(|l| !l.trim_start().starts_with("replan:"))
        .map(|l| {
            if l.trim_start().starts_with("r: [1.0],") {
                format!("        r: [{r:e}],")
            } else if l.trim_start().starts_with("q_position:") {
                format!("        q_position: [{q_position:e}],")
            } else if l.trim_start().starts_with("q_velocity:") {
                format!("        q_velocity: [{q_velocity:e}],")
            } else {
                l.to_string()
            }
        })
        .collect::<Vec<_>>()
        .join("\n");
    assert!(
        text.contains(&format!("r: [{r:e}]")),
        "the weight edit did not apply"
    );
    Problem::from_ron_str(&text, Path::new("paper-7dof.ron"), &dir)
        .unwrap()
        .with_max_iterations(1)
        .unwrap()
}

/// Before the fix both diverged (R = 3e2: q̇ at 1e3 rad/s at t = 39.6 s, then the pointwise CARE
/// failed); now each run ends with every joint rate within the 5°/s limit and the end effector
/// within a bounded distance of the path (the Total cost trades accuracy for torque as R grows).
#[test]
fn the_total_law_with_feedforward_stays_bounded_at_larger_r() {
    for r in [3e2, 1e4] {
        let pb = paper_with_r(r);
        let res = plan(&pb, &mut |_| {}).unwrap_or_else(|e| panic!("R = {r}: {e}"));
        let run = &res.best_run;
        let lim = pb.limits();
        let max_qd = run
            .states
            .iter()
            .flat_map(|s| s.qd.iter().copied())
            .fold(0.0f64, |m, v| m.max(v.abs()));
        assert!(
            max_qd <= lim.joint_rate_max[0],
            "R = {r}: max |q̇| {max_qd} rad/s above the limit"
        );
        let m = &res.best_iteration().metrics;
        assert!(m.max_ee_position_error < 1.0, "R = {r}: {m:?}");
        assert!(m.max_torque_actual < m.max_torque_desired, "R = {r}: {m:?}");
    }
}

/// Q = 1e12 at R = 1: the continuous SDRE is stable but the loop with the torque held over
/// dt = 0.01 s is not (it diverged at t = 48 s); the plan is refused before any run, naming the
/// weights, the time, and a grid step that holds it.
#[test]
fn gains_too_fast_for_the_control_period_are_refused_before_the_run() {
    let pb = paper_with(1.0, 1e12, 1e10);
    let err = plan(&pb, &mut |_| {}).expect_err("the sampled loop is unstable");
    let msg = err.to_string();
    for needle in [
        "weights",
        "held over dt = 0.01 s",
        "spectral radius",
        "Lower Q or raise R",
        "dt ≤",
    ] {
        assert!(msg.contains(needle), "lacks {needle:?}: {msg}");
    }
    // the paper's own weights pass the check
    assert!(plan(&paper_with_r(1.0), &mut |_| {}).is_ok());
}
