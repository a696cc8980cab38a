//! Re-planning of the desired joint path (replan.rs) on the paper's 7-DOF robot: the objective falls, the end-effector path stays within the allowed fraction of the tolerance of the original path, the boundary states are kept, and the basis derivatives match finite differences.

use ffsm_planner::file::ReplanSpec;
use ffsm_planner::replan::{ReplanProblem, bump, replan};
use ffsm_planner::trajectory::PolynomialMove;
use ffsm_planner::{JointTrajectory, Problem};

fn scenario() -> Problem {
    let root = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../robots/scenarios/paper-7dof.ron"
    );
    Problem::from_ron_file(root).unwrap()
}

fn paper_move(sc: &Problem) -> PolynomialMove {
    sc.joint_move()
        .expect("the paper scenario is a joint polynomial")
        .clone()
}

#[test]
fn bump_derivatives_match_finite_differences() {
    for j in 0..6 {
        for &s in &[0.1, 0.33, 0.5, 0.77, 0.95] {
            let h = 1e-5;
            let (f, f1, f2) = bump(j, s);
            let (fp, f1p, _) = bump(j, s + h);
            let (fm, f1m, _) = bump(j, s - h);
            assert!(
                (f1 - (fp - fm) / (2.0 * h)).abs() < 1e-6 * (1.0 + f1.abs()),
                "j {j} s {s}"
            );
            assert!(
                (f2 - (f1p - f1m) / (2.0 * h)).abs() < 1e-5 * (1.0 + f2.abs()),
                "j {j} s {s}"
            );
            assert!(f.is_finite());
        }
        // value, slope and curvature vanish at both ends
        for &s in &[1e-5, 1.0 - 1e-5] {
            let (f, f1, f2) = bump(j, s);
            assert!(
                f.abs() < 1e-9 && f1.abs() < 1e-6 && f2.abs() < 1e-2,
                "j {j} s {s}"
            );
        }
    }
}

#[test]
fn replanning_lowers_torque_and_energy_within_the_tolerance_on_ffsm7() {
    let sc = scenario();
    let mv = paper_move(&sc);
    let lim = sc.limits();
    let pb = ReplanProblem {
        model: sc.model(),
        base: &mv,
        base_pose0: *sc.base_pose0(),
        ee_frame: sc.ee_frame(),
        window: (mv.t0, mv.duration),
        horizon: sc.grid().horizon,
        tolerances: (lim.ee_position_tol, lim.ee_orientation_tol),
    };
    let spec = ReplanSpec {
        basis: 4,
        tolerance_fraction: 0.8,
        energy_weight: 1.0,
        p: 24.0,
        dt: 2.0,
        max_iterations: 80,
        p_final: 0.0,
        refine_iterations: 0,
    };
    let (traj, s) = replan(&pb, &spec, 0.5, &mut |_, _| {}).unwrap();
    eprintln!("{s:?}");
    assert!(
        s.objective.1 < s.objective.0,
        "objective must fall: {:?}",
        s.objective
    );
    assert!(s.torque_ratio < 1.0 && s.energy_ratio < 1.0, "{s:?}");
    // The penalty is soft: allow 5 % over the allowed fraction, still inside the tolerance.
    assert!(s.max_ee_deviation.0 < 0.85 * lim.ee_position_tol, "{s:?}");
    assert!(
        s.max_ee_deviation.1.to_radians() < 0.85 * lim.ee_orientation_tol,
        "{s:?}"
    );
    // boundary states kept exactly
    let n = traj.dof();
    let (mut q, mut qd, mut qdd) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
    let (mut q2, mut qd2, mut qdd2) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
    for t in [0.0, mv.duration] {
        traj.sample(t, &mut q, &mut qd, &mut qdd);
        mv.sample(t, &mut q2, &mut qd2, &mut qdd2);
        assert_eq!((&q, &qd, &qdd), (&q2, &qd2, &qdd2));
    }
}

/// Exploration aid, not a check: with `FFSM_REPLAN_SPEC` set to a RON `ReplanSpec`, re-plans the
/// paper path with it and prints the summary and the evaluation count. Ignored by default; run
/// with `FFSM_REPLAN_SPEC='(...)' cargo test --release -p ffsm-planner --test replan -- --ignored`.
#[test]
#[ignore = "exploration aid, not a check: needs FFSM_REPLAN_SPEC"]
fn replan_explore_with_env_spec() {
    let text = std::env::var("FFSM_REPLAN_SPEC")
        .expect("set FFSM_REPLAN_SPEC to a RON ReplanSpec to run this exploration aid");
    let spec: ReplanSpec = ron::from_str(&text).unwrap();
    let sc = scenario();
    let mv = paper_move(&sc);
    let lim = sc.limits();
    let pb = ReplanProblem {
        model: sc.model(),
        base: &mv,
        base_pose0: *sc.base_pose0(),
        ee_frame: sc.ee_frame(),
        window: (mv.t0, mv.duration),
        horizon: sc.grid().horizon,
        tolerances: (lim.ee_position_tol, lim.ee_orientation_tol),
    };
    let t = std::time::Instant::now();
    let (_, s) = replan(&pb, &spec, 0.01, &mut |it, f| eprintln!("it {it} f {f:.6}")).unwrap();
    eprintln!(
        "{:.1} s: torque {:.4} energy {:.4} ee {:.5} m {:.4} deg, it {} evals {} obj {:?}",
        t.elapsed().as_secs_f64(),
        s.torque_ratio,
        s.energy_ratio,
        s.max_ee_deviation.0,
        s.max_ee_deviation.1,
        s.iterations,
        s.evaluations,
        s.objective
    );
}

/// The smoothing continuation (p → p_final, towards the minimax of |τ| over time and joints)
/// lowers the true peak of the re-planned path on the paper's robot below that of the smooth
/// objective's optimum it starts from (BFGS at p = 40 run until its line search stalls), and keeps the end-effector path within the allowed fraction of the tolerance (+5 %: the
/// penalty is soft).
#[test]
fn continuation_towards_the_true_peak_lowers_it_within_the_tolerance_on_ffsm7() {
    let sc = scenario();
    let mv = paper_move(&sc);
    let lim = sc.limits();
    let pb = ReplanProblem {
        model: sc.model(),
        base: &mv,
        base_pose0: *sc.base_pose0(),
        ee_frame: sc.ee_frame(),
        window: (mv.t0, mv.duration),
        horizon: sc.grid().horizon,
        tolerances: (lim.ee_position_tol, lim.ee_orientation_tol),
    };
    let smooth = ReplanSpec {
        basis: 4,
        tolerance_fraction: 0.9,
        energy_weight: 0.25,
        p: 40.0,
        dt: 2.0,
        max_iterations: 400,
        p_final: 0.0,
        refine_iterations: 0,
    };
    let minimax = ReplanSpec {
        p_final: 360.0,
        refine_iterations: 40,
        ..smooth.clone()
    };
    let (_, a) = replan(&pb, &smooth, 0.5, &mut |_, _| {}).unwrap();
    let (_, b) = replan(&pb, &minimax, 0.5, &mut |_, _| {}).unwrap();
    eprintln!("smooth {a:?}\nminimax {b:?}");
    assert!(
        a.iterations < 400,
        "the smooth stage stalled before its budget: {a:?}"
    );
    assert!(b.iterations > a.iterations, "the continuation ran");
    assert!(
        b.torque_ratio < a.torque_ratio - 0.002,
        "true peak {} (continued) vs {} (smooth only)",
        b.torque_ratio,
        a.torque_ratio
    );
    assert!(
        b.max_ee_deviation.0 < 1.05 * 0.9 * lim.ee_position_tol,
        "{b:?}"
    );
    assert!(
        b.max_ee_deviation.1.to_radians() < 1.05 * 0.9 * lim.ee_orientation_tol,
        "{b:?}"
    );
}

/// A negative or non-finite `p_final` is rejected with the field's name, before any computation.
#[test]
fn invalid_p_final_is_a_typed_error_naming_the_field() {
    let sc = scenario();
    let mv = paper_move(&sc);
    let lim = sc.limits();
    let pb = ReplanProblem {
        model: sc.model(),
        base: &mv,
        base_pose0: *sc.base_pose0(),
        ee_frame: sc.ee_frame(),
        window: (mv.t0, mv.duration),
        horizon: sc.grid().horizon,
        tolerances: (lim.ee_position_tol, lim.ee_orientation_tol),
    };
    for bad in [-1.0, f64::NAN, f64::INFINITY] {
        let spec = ReplanSpec {
            basis: 2,
            tolerance_fraction: 0.5,
            energy_weight: 0.0,
            p: 8.0,
            dt: 10.0,
            max_iterations: 1,
            p_final: bad,
            refine_iterations: 1,
        };
        let err = replan(&pb, &spec, 10.0, &mut |_, _| {}).unwrap_err();
        assert!(err.to_string().contains("replan.p_final"), "{err}");
    }
}
