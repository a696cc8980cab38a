//! Regression tests of the closed-loop divergences of the SDRE law (issue 17) on the paper scenario without re-planning, on sat6 and on a light 3-joint arm: the total-torque law with the costate feed-forward at larger control weights runs to the end with bounded joint rates (docs/theory.md §3, "Realizing the planned trajectory"), a sweep of R and Q with and without the feed-forward never diverges, and gains too fast for the control period are refused before the run with the fix named.

use ffsm_planner::file::ControllerSpec;
use ffsm_planner::{PlannerError, Problem, plan};
use rayon::prelude::*;
use std::path::Path;

fn paper_with_r(r: f64) -> Problem {
    paper_with(r, 1e10, 1e8)
}

fn paper_with(r: f64, q_position: f64, q_velocity: f64) -> Problem {
    scenario_with("paper-7dof.ron", r, q_position, q_velocity)
}

/// A shipped scenario without re-planning, with the weights replaced, one iteration.
fn scenario_with(name: &str, r: f64, q_position: f64, q_velocity: f64) -> Problem {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../robots/scenarios");
    let text = std::fs::read_to_string(dir.join(name)).unwrap();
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
    Problem::from_ron_str(&text, Path::new(name), &dir)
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

/// The same problem with the costate feed-forward switched on or off.
fn with_feedforward(pb: &Problem, on: bool) -> Problem {
    let ControllerSpec::Sdre {
        gain,
        penalty,
        gain_update_period,
        ..
    } = *pb.controller()
    else {
        panic!("the shipped scenarios use the SDRE");
    };
    pb.with_controller(ControllerSpec::Sdre {
        gain,
        feedforward: on,
        penalty,
        gain_update_period,
    })
    .unwrap()
}

/// Every run of the sweep either ends with bounded joint rates (within 50 × the limit: the
/// guard's own scale) or is refused before it starts with a fix (the sampled-loop check's grid
/// step, or weights too loose for the planned trajectory); no run diverges or fails in a solver. `FFSM_LONG=1` runs the whole grid of the issue (R 1…1e6 by
/// decades, Q 1e6…1e12 by decades); the default is its corners and middle.
fn sweep_stays_bounded(name: &str, q_velocity_ratio: f64) {
    let long = std::env::var_os("FFSM_LONG").is_some();
    let rs: Vec<f64> = if long {
        (0..=6).map(|e| 10f64.powi(e)).collect()
    } else {
        vec![1.0, 1e3, 1e6]
    };
    let qs: Vec<f64> = if long {
        (6..=12).map(|e| 10f64.powi(e)).collect()
    } else {
        vec![1e6, 1e9, 1e12]
    };
    let cases: Vec<(f64, f64, bool)> = rs
        .iter()
        .flat_map(|&r| qs.iter().flat_map(move |&q| [(r, q, true), (r, q, false)]))
        .collect();
    let outcomes: Vec<String> = cases
        .par_iter()
        .map(|&(r, q, ff)| {
            let pb = with_feedforward(&scenario_with(name, r, q, q * q_velocity_ratio), ff);
            match plan(&pb, &mut |_| {}) {
                Ok(res) => {
                    let lim = pb.limits().joint_rate_max[0];
                    let max_qd = res
                        .best_run
                        .states
                        .iter()
                        .flat_map(|s| s.qd.iter().copied())
                        .fold(0.0f64, |m, v| m.max(v.abs()));
                    if max_qd <= 50.0 * lim {
                        String::new()
                    } else {
                        format!("R {r:e}, Q {q:e}, ff {ff}: max |q̇| {max_qd}")
                    }
                }
                Err(e) => match e.innermost() {
                    PlannerError::InvalidArgument {
                        name: "weights",
                        reason,
                    } if reason.contains("dt ≤") => String::new(),
                    PlannerError::WeightsTooLoose { .. } => String::new(),
                    _ => format!("R {r:e}, Q {q:e}, ff {ff}: {e}"),
                },
            }
        })
        .collect();
    let bad: Vec<&String> = outcomes.iter().filter(|s| !s.is_empty()).collect();
    assert!(bad.is_empty(), "{name}: {bad:#?}");
}

#[test]
fn the_paper_weight_sweep_never_diverges() {
    sweep_stays_bounded("paper-7dof.ron", 1e-2);
}

#[test]
fn the_sat6_weight_sweep_never_diverges() {
    sweep_stays_bounded("sat6-move.ron", 1e-3);
}

/// A light 3-joint arm, nearly straight at the start, with sat6's weights at dt = 0.01 s (before
/// the fix: peak torques of hundreds of N·m against a desired few, or "H* not positive
/// definite"): refused before the run, naming the scenario, the iteration and a grid step that
/// holds it; at that step the plan runs and is feasible.
#[test]
fn a_light_arm_with_sat6_weights_is_refused_with_the_fix_and_runs_with_it() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data");
    let file = dir.join("arm3-sat6-weights.ron");
    let pb = Problem::from_ron_file(&file).unwrap();
    let err = plan(&pb, &mut |_| {}).expect_err("gains too fast for dt = 0.01 s");
    let msg = err.to_string();
    for needle in ["arm3-sat6-weights.ron", "planning iteration 1", "dt ≤"] {
        assert!(msg.contains(needle), "lacks {needle:?}: {msg}");
    }
    let bound: f64 = msg
        .rsplit("dt ≤ ")
        .next()
        .and_then(|t| t.split_whitespace().next())
        .and_then(|t| t.parse().ok())
        .unwrap_or_else(|| panic!("no bound in {msg}"));
    let text = std::fs::read_to_string(&file)
        .unwrap()
        .replace("dt: 0.01,", &format!("dt: {bound:e},"));
    let fixed = Problem::from_ron_str(&text, &file, &dir).unwrap();
    let res = plan(&fixed, &mut |_| {}).unwrap_or_else(|e| panic!("at dt = {bound}: {e}"));
    assert!(res.feasible, "{:?}", res.best_iteration().report);
    let m = &res.best_iteration().metrics;
    assert!(m.max_torque_actual < 2.0 * m.max_torque_desired, "{m:?}");
}

/// The planar arm sent 0.2 m past its reach (tests/data/planar2-stretch.ron): the
/// total-torque law plans a joint deviation of twice the move on models linearized at an
/// unreachable path (before the check this ran to end-effector errors of 4.9 m and 4394 N·m
/// torques); the run is refused before it starts with the fix named, and the Fig. 2 loop's
/// Q raises do not make it plannable.
#[test]
fn a_plan_far_off_the_desired_path_is_refused_as_too_loose() {
    let file = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/planar2-stretch.ron");
    let sc = Problem::from_ron_file(&file)
        .unwrap()
        .with_max_iterations(1)
        .unwrap();
    let err = plan(&sc, &mut |_| {}).expect_err("refused");
    assert!(
        matches!(err.innermost(), PlannerError::WeightsTooLoose { .. }),
        "{err}"
    );
    for needle in [
        "planar2-stretch.ron",
        "planning iteration 1",
        "raise Q or lower R",
    ] {
        assert!(err.to_string().contains(needle), "lacks {needle:?}: {err}");
    }
}

/// A failed first run is adapted past, not aborted on: the Fig. 2 loop raises Q and runs again
/// while the budget lasts, and the error of the last attempt names its iteration.
#[test]
fn a_failed_first_run_raises_q_and_tries_again() {
    let file = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/planar2-stretch.ron");
    let sc = Problem::from_ron_file(&file)
        .unwrap()
        .with_max_iterations(3)
        .unwrap();
    let mut lines = Vec::new();
    let err = plan(&sc, &mut |p| {
        if let ffsm_planner::Progress::IterationDone(s) = p {
            lines.push(s)
        }
    })
    .expect_err("the stretch stays too loose for three Q raises");
    assert_eq!(
        lines
            .iter()
            .filter(|l| l.contains("Q raised by ×4"))
            .count(),
        2,
        "{lines:#?}"
    );
    assert!(
        matches!(err, PlannerError::InRun { iteration: 3, .. }),
        "{err}"
    );
}
