//! What the Fig. 2 loop claims, each asserted on a real run of the planar arm: the constraint checks (base rate, joint rate) against the recorded samples, the S update (eq. 29) and the R update (eq. 30) against their formulas, the Q raise, the loop with the Taylor gain and with a held gain, and re-planning end to end.

use approx::assert_relative_eq;
use ffsm_planner::adapt::{adapt, r_update, s_update};
use ffsm_planner::constraints::{ConstraintKind, check};
use ffsm_planner::file::{ControllerSpec, PenaltySpec, SdreGainSpec};
use ffsm_planner::{PlanResult, Problem, RunRecord, plan};
use std::path::{Path, PathBuf};

fn data_dir() -> PathBuf {
    PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data"))
}

fn planar2(edit: impl Fn(String) -> String) -> Problem {
    let text = std::fs::read_to_string(data_dir().join("planar2.ron")).unwrap();
    Problem::from_ron_str(&edit(text), Path::new("planar2.ron"), &data_dir()).unwrap()
}

fn one_run(pb: &Problem) -> (PlanResult, RunRecord) {
    let r = plan(&pb.with_max_iterations(1).unwrap(), &mut |_| {}).unwrap();
    let rec = r.best_run.clone();
    (r, rec)
}

#[test]
fn base_rate_and_joint_rate_checks_read_the_recorded_samples() {
    let pb = planar2(|t| t);
    let (_, rec) = one_run(&pb);
    // The largest |ω_b| per base axis and |q̇_i| per joint, read off the record directly.
    let peak_w: Vec<f64> = (0..3)
        .map(|a| rec.base_rate.iter().fold(0.0f64, |m, w| m.max(w[a].abs())))
        .collect();
    let peak_qd: Vec<f64> = (0..2)
        .map(|i| rec.states.iter().fold(0.0f64, |m, s| m.max(s.qd[i].abs())))
        .collect();
    assert!(peak_w[2] > 0.0 && peak_qd[0] > 0.0 && peak_qd[1] > 0.0);
    // Limits set just below and just above the observed peaks.
    let mut lim = pb.limits().clone();
    lim.base_rate_max = [peak_w[0] + 1.0, peak_w[1] + 1.0, 0.9 * peak_w[2]];
    lim.joint_rate_max = vec![1.1 * peak_qd[0], 0.5 * peak_qd[1]];
    let dt = pb.grid().dt;
    let report = check(&rec, &lim, dt);
    let z = report.get(ConstraintKind::BaseRate, 2).unwrap();
    assert!(!z.satisfied());
    assert_relative_eq!(z.worst_value, peak_w[2], max_relative = 1e-15);
    assert_relative_eq!(z.excess(), 0.1 * peak_w[2], max_relative = 1e-12);
    // Time in violation: the samples above the limit, dt each.
    let above = rec
        .base_rate
        .iter()
        .filter(|w| w[2].abs() > lim.base_rate_max[2])
        .count();
    assert_relative_eq!(z.time_violated, above as f64 * dt, max_relative = 1e-9);
    assert!(report.get(ConstraintKind::BaseRate, 0).unwrap().satisfied());
    let j0 = report.get(ConstraintKind::JointRate, 0).unwrap();
    let j1 = report.get(ConstraintKind::JointRate, 1).unwrap();
    assert!(j0.satisfied() && !j1.satisfied());
    assert_relative_eq!(j1.worst_value, peak_qd[1], max_relative = 1e-15);
    assert!(!report.satisfied());
    let violated: Vec<_> = report.violations().map(|c| (c.kind, c.index)).collect();
    assert_eq!(
        violated,
        vec![
            (ConstraintKind::BaseRate, 2),
            (ConstraintKind::JointRate, 1)
        ]
    );
}

#[test]
fn s_update_is_eq_29_on_the_worst_margin() {
    let pb = planar2(|t| t.replace("xi_s: 0.0", "xi_s: 2.0"));
    let (_, rec) = one_run(&pb);
    let spec = &pb.weights().adaptation;
    let mut lim = pb.limits().clone();
    let peak: Vec<f64> = (0..3)
        .map(|a| rec.base_rate.iter().fold(0.0f64, |m, w| m.max(w[a].abs())))
        .collect();
    // Axis z turns (the planar arm): once with a margin of 3× its peak, once with a limit below
    // the peak, where the floor f·ω_max applies; axes x and y do not turn (peak 0).
    assert!(peak[2] > 0.0);
    lim.base_rate_max = [1.0, 0.25, 4.0 * peak[2]];
    let s0 = vec![0.0; 6];
    let s = s_update(&s0, &rec, &lim, 2.0, spec);
    assert_eq!(&s[..3], &[0.0; 3]);
    assert_relative_eq!(s[3], 2.0 / (1.0 - peak[0]), max_relative = 1e-12);
    assert_relative_eq!(s[4], 2.0 / (0.25 - peak[1]), max_relative = 1e-12);
    assert_relative_eq!(s[5], 2.0 / (3.0 * peak[2]), max_relative = 1e-12);
    lim.base_rate_max[2] = 0.5 * peak[2];
    let floored = s_update(&s0, &rec, &lim, 2.0, spec);
    let floor = spec.min_margin_fraction * lim.base_rate_max[2];
    assert_relative_eq!(floored[5], 2.0 / floor, max_relative = 1e-12);
    let s = floored;
    // Step limit: from a previous S, each entry moves by at most r_max_step.
    let prev = vec![1.0; 6];
    let stepped = s_update(&prev, &rec, &lim, 2.0, spec);
    for a in 3..6 {
        let target = s[a];
        let expect = target.clamp(1.0 / spec.r_max_step, spec.r_max_step);
        assert_relative_eq!(stepped[a], expect, max_relative = 1e-12);
    }
    // ξ_S = 0 disables it.
    assert_eq!(s_update(&prev, &rec, &lim, 0.0, spec), prev);
}

#[test]
fn r_update_is_eq_30_on_the_worst_margin() {
    let pb = planar2(|t| t);
    let (_, rec) = one_run(&pb);
    let spec = &pb.weights().adaptation;
    let lim = pb.limits();
    let xi = 100.0;
    let r = r_update(&[0.0, 0.0], &rec, lim, xi, spec);
    // The applied torques are tau[0..K−1] (the last one is computed and not applied).
    let applied = &rec.tau[..rec.tau.len() - 1];
    for i in 0..2 {
        let (lo, hi) = (lim.u_min[i], lim.u_max[i]);
        let margin = applied
            .iter()
            .map(|t| (t[i] - lo).min(hi - t[i]))
            .fold(f64::INFINITY, f64::min)
            .max(spec.min_margin_fraction * (hi - lo));
        assert_relative_eq!(r[i], xi / (margin * margin), max_relative = 1e-12);
    }
    // With limits the run exceeds, the margin is floored: R = ξ_R / (f·(u_max − u_min))².
    let peak = applied.iter().fold(0.0f64, |m, t| m.max(t[0].abs()));
    let mut tight = lim.clone();
    tight.u_min[0] = -0.5 * peak;
    tight.u_max[0] = 0.5 * peak;
    let r = r_update(&[0.0, 0.0], &rec, &tight, xi, spec);
    let floor = spec.min_margin_fraction * peak;
    assert_relative_eq!(r[0], xi / (floor * floor), max_relative = 1e-12);
}

#[test]
fn adapt_raises_q_exactly_when_tracking_fails() {
    let pb = planar2(|t| t);
    let (_, rec) = one_run(&pb);
    let w = pb.weights();
    let spec = &w.adaptation;
    let mut lim = pb.limits().clone();
    let report = check(&rec, &lim, pb.grid().dt);
    assert!(
        report
            .get(ConstraintKind::EePosition, 0)
            .unwrap()
            .satisfied()
    );
    let (next, note) = adapt(&w.initial, &rec, &report, &lim, 0.0, 0.0, spec);
    assert_eq!(next.q, w.initial.q, "tracking held: Q unchanged");
    assert!(!note.changed);
    // A tolerance the run cannot meet: Q × q_raise_factor, every entry.
    lim.ee_position_tol = 1e-9;
    let report = check(&rec, &lim, pb.grid().dt);
    assert!(
        !report
            .get(ConstraintKind::EePosition, 0)
            .unwrap()
            .satisfied()
    );
    let (next, note) = adapt(&w.initial, &rec, &report, &lim, 0.0, 0.0, spec);
    for (a, b) in next.q.iter().zip(&w.initial.q) {
        assert_relative_eq!(*a, b * spec.q_raise_factor, max_relative = 1e-15);
    }
    assert!(note.changed && note.lines.iter().any(|l| l.contains("Q raised")));
    assert_eq!(next.r, w.initial.r);
}

#[test]
fn the_loop_runs_with_the_taylor_gain_and_with_a_held_gain() {
    let exact = planar2(|t| t);
    let taylor = exact
        .with_controller(ControllerSpec::Sdre {
            gain: SdreGainSpec::Taylor(1),
            feedforward: true,
            penalty: PenaltySpec::Total,
            gain_update_period: 1,
        })
        .unwrap();
    let held = exact
        .with_controller(ControllerSpec::Sdre {
            gain: SdreGainSpec::Exact,
            feedforward: true,
            penalty: PenaltySpec::Total,
            gain_update_period: 4,
        })
        .unwrap();
    let (re, _) = one_run(&exact);
    let (rt, _) = one_run(&taylor);
    let (rh, _) = one_run(&held);
    assert_eq!(rt.controller.kind, "sdre-taylor");
    assert_eq!(rt.controller.order, Some(1));
    assert!(rh.controller.description.contains("every 4 step(s)"));
    let me = &re.best_iteration().metrics;
    for r in [&rt, &rh] {
        let m = &r.best_iteration().metrics;
        assert!(m.max_ee_position_error.is_finite() && m.max_torque_actual.is_finite());
        // Same tracking quality as the exact, every-step gain, to within a few per cent of
        // the peak torque (the same desired path and weights).
        assert_relative_eq!(
            m.max_torque_actual,
            me.max_torque_actual,
            max_relative = 0.05
        );
        assert!(m.max_ee_position_error < 10.0 * me.max_ee_position_error.max(1e-4));
    }
    // The held gain's torque differs from the every-step gain's: the hold is real.
    assert_ne!(rh.best_run.tau[5], re.best_run.tau[5]);
}

#[test]
fn plan_with_replanning_end_to_end_on_the_planar_arm() {
    let pb = planar2(|t| {
        t.replace(
            "planning: (max_iterations: 6),",
            "planning: (max_iterations: 3),\n    replan: Some((objective: Mix(energy_weight: 0.5), basis: 3, tolerance_fraction: 0.5, dt: 0.2, dt_check: 0.05, max_iterations: 15)),",
        )
    });
    let r = plan(&pb, &mut |_| {}).unwrap();
    let rp = r.replan.as_ref().expect("re-planned");
    let tracked = r.tracked.as_ref().expect("a tracked path");
    assert!(rp.objective.1 <= rp.objective.0, "{:?}", rp.objective);
    // The re-planned path stays within the allowed fraction of the tolerances (m, deg).
    let lim = pb.limits();
    assert!(rp.result.feasible, "{rp:?}");
    assert!(rp.result.max_ee_deviation.0 <= 0.5 * lim.ee_position_tol);
    assert!(rp.result.max_ee_deviation.1 <= 0.5 * lim.ee_orientation_tol);
    // Its end-effector targets are the original desired path's, and its joints differ.
    assert_eq!(tracked.ee_pose.len(), r.desired.ee_pose.len());
    assert_eq!(tracked.ee_pose[40].trans, r.desired.ee_pose[40].trans);
    let k = r.desired.len() / 2;
    assert!(
        (0..2).any(|i| tracked.q[k][i] != r.desired.q[k][i]),
        "the correction moved no joint"
    );
    // The loop ran on it and reports against the original path.
    assert!(r.best_iteration().metrics.max_torque_desired > 0.0);
    assert!(r.best_run.t.len() == r.desired.len());
}
