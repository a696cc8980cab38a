//! Re-planning of the desired joint path (replan.rs, scp.rs) on the paper's 7-DOF robot: the objective falls, the end-effector path stays within the allowed fraction of the tolerance of the original path on the judged grid, the boundary states are kept, bad settings are typed errors naming the field, and the basis derivatives match finite differences.

use ffsm_planner::file::{ReplanObjective, ReplanSpec};
use ffsm_planner::replan::{ReplanProblem, bump};
use ffsm_planner::scp::{ScpSpec, scp_replan};
use ffsm_planner::{JointTrajectory, Problem};

fn scenario() -> Problem {
    let root = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../robots/scenarios/paper-7dof.ron"
    );
    Problem::from_ron_file(root).unwrap()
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

/// The SCP re-planning of the paper path (4 bumps per joint, 0.8 of the tolerance, the mixed
/// objective) lowers both ratios, holds the end-effector path within the fraction at every
/// sample of the judged grid (a hard constraint, not a penalty), and keeps the boundary states.
#[test]
fn replanning_lowers_torque_and_energy_within_the_tolerance_on_ffsm7() {
    let sc = scenario();
    let rp = ReplanProblem::from_problem(&sc).expect("a joint polynomial");
    let lim = sc.limits();
    let spec = ScpSpec {
        basis: 4,
        tolerance_fraction: 0.8,
        objective: ReplanObjective::Mix { energy_weight: 1.0 },
        dt_linearize: 4.0,
        dt_check: 1.0,
        max_iterations: 20,
        ..ScpSpec::default()
    };
    let (traj, s) = scp_replan(&rp, &spec, lim, 0.5, None, &mut |_| {}).unwrap();
    let a = &s.result;
    assert!(s.objective.1 < s.objective.0, "objective must fall: {s:?}");
    assert!(a.torque_ratio < 1.0 && a.energy_ratio < 1.0, "{s:?}");
    assert!(a.feasible, "{s:?}");
    assert!(a.max_ee_deviation.0 <= 0.8 * lim.ee_position_tol, "{s:?}");
    assert!(
        a.max_ee_deviation.1 <= 0.8 * lim.ee_orientation_tol,
        "{s:?}"
    );
    // boundary states kept exactly
    let mv = sc.joint_move().expect("a joint polynomial");
    let n = traj.dof();
    let (mut q, mut qd, mut qdd) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
    let (mut q2, mut qd2, mut qdd2) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
    for t in [0.0, mv.duration] {
        traj.sample(t, &mut q, &mut qd, &mut qdd);
        mv.sample(t, &mut q2, &mut qd2, &mut qdd2);
        assert_eq!((&q, &qd, &qdd), (&q2, &qd2, &qdd2));
    }
}

/// Exploration aid, not a check: with `FFSM_REPLAN_SPEC` set to a RON `ReplanSpec` (the
/// scenario's `replan` section), re-plans the paper path with it on the scenario's grid and
/// prints the summary. Ignored by default; run with
/// `FFSM_REPLAN_SPEC='(...)' cargo test --release -p ffsm-planner --test replan -- --ignored`.
#[test]
#[ignore = "exploration aid, not a check: needs FFSM_REPLAN_SPEC"]
fn replan_explore_with_env_spec() {
    let text = std::env::var("FFSM_REPLAN_SPEC")
        .expect("set FFSM_REPLAN_SPEC to a RON ReplanSpec to run this exploration aid");
    let spec: ReplanSpec = ron::from_str(&text).unwrap();
    let sc = scenario();
    let rp = ReplanProblem::from_problem(&sc).expect("a joint polynomial");
    let sp = ScpSpec::from_replan(&spec);
    let (_, s) = scp_replan(&rp, &sp, sc.limits(), sc.grid().dt, None, &mut |p| {
        eprintln!(
            "it {} radius {:.2e} merit {:.6} accepted {}",
            p.iteration, p.radius, p.merit, p.accepted
        )
    })
    .unwrap();
    eprintln!("{s:?}");
}

/// Out-of-range `replan` settings in a scenario are typed errors naming the field, before any
/// computation.
#[test]
fn invalid_replan_settings_are_typed_errors_naming_the_field() {
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../robots/scenarios/paper-7dof.ron"
    ))
    .unwrap();
    let line = text
        .lines()
        .find(|l| l.trim_start().starts_with("replan:"))
        .expect("the paper scenario re-plans")
        .to_string();
    for (bad, field) in [
        (
            "    replan: Some((objective: Mix(energy_weight: -1.0))),",
            "replan.objective.energy_weight",
        ),
        (
            "    replan: Some((dt: 1.0, dt_check: 2.0)),",
            "replan.dt_check",
        ),
        (
            "    replan: Some((tolerance_fraction: 1.5)),",
            "replan.tolerance_fraction",
        ),
        (
            "    replan: Some((max_iterations: 0)),",
            "replan.max_iterations",
        ),
        ("    replan: Some((basis: 13)),", "replan.basis"),
    ] {
        let dir = std::path::Path::new(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../../robots/scenarios"
        ));
        let err = Problem::from_ron_str(
            &text.replace(&line, bad),
            std::path::Path::new("bad.ron"),
            dir,
        )
        .unwrap_err();
        assert!(err.to_string().contains(field), "{bad}: {err}");
    }
}
