//! Regression tests of the closed-loop divergence of the total-torque SDRE law with the costate feed-forward at larger control weights (docs/theory.md §3, "Realizing the planned trajectory"): the paper scenario without re-planning, R = 3e2 and 1e4, runs to the end with bounded joint rates.

use ffsm_planner::{Problem, plan};
use std::path::Path;

fn paper_with_r(r: f64) -> Problem {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../robots/scenarios");
    let text = std::fs::read_to_string(dir.join("paper-7dof.ron")).unwrap();
    let text: String = text
        .lines()
        .filter(|l| !l.trim_start().starts_with("replan:"))
        .map(|l| {
            if l.trim_start().starts_with("r: [1.0],") {
                format!("        r: [{r:e}],")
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
