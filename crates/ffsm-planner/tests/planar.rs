//! The planner on a planar 2-link free-floating arm: a binding torque limit met by the Fig. 2 loop (eq. 30 adaptation), an infeasible scenario's failure report, the desired motion checked against the reduced simulator, the baseline controller, NaN detection, and task-space IK.

use ffsm_dynamics::{FloatingState, Model, ReducedSimulator, ReducedState};
use ffsm_planner::controller::{ComputedTorquePd, Controller, ControllerInfo};
use ffsm_planner::file::{IkSpec, NullSpace, Profile};
use ffsm_planner::{
    ConstraintKind, DesiredMotion, PlannerError, Problem, desired_motion, plan, plan_with,
    run_closed_loop,
};
use nalgebra::DVector;

fn load(name: &str) -> Problem {
    Problem::from_ron_file(format!("{}/tests/data/{name}", env!("CARGO_MANIFEST_DIR"))).unwrap()
}

#[test]
fn binding_torque_limit_is_met_by_adapting_r() {
    let sc = load("planar2-torque.ron");
    let res = plan(&sc, &mut |_| {}).unwrap();
    let first = &res.iterations[0];
    // The desired path needs more torque than allowed: the first run violates the limit.
    assert!(first.metrics.max_torque_desired > 3.4);
    assert!(!first.report.satisfied());
    assert!(first.report.violations().any(|c| matches!(
        c.kind,
        ConstraintKind::TorqueLower | ConstraintKind::TorqueUpper
    )));
    assert!(
        res.iterations.len() >= 2,
        "needed {} iterations",
        res.iterations.len()
    );
    assert!(
        res.feasible,
        "no feasible plan in {} iterations",
        res.iterations.len()
    );
    let best = res.best_iteration();
    assert!(best.report.satisfied());
    assert!(best.metrics.max_torque_actual <= 3.4);
    assert!(best.metrics.max_torque_actual < best.metrics.max_torque_desired);
    assert!(best.metrics.max_ee_position_error <= 0.05);
    // R was raised by eq. 30 between iterations.
    assert!(
        best.weights
            .r
            .iter()
            .zip(&first.weights.r)
            .all(|(a, b)| a > b)
    );
}

#[test]
fn infeasible_scenario_reports_the_failed_constraint() {
    let sc = load("planar2-infeasible.ron");
    let res = plan(&sc, &mut |_| {}).unwrap();
    assert!(!res.feasible);
    let it = res.best_iteration();
    let v: Vec<_> = it.report.violations().collect();
    assert!(!v.is_empty());
    let up = it.report.get(ConstraintKind::TorqueUpper, 0).unwrap();
    assert!(!up.satisfied());
    assert!(up.worst_value > 1.0 && up.excess() > 0.0);
    let t0 = up.first_violation.unwrap();
    assert!(t0 >= 0.0 && t0 <= up.worst_time && up.time_violated > 0.0);
    assert!(it.report.violation_score() > 0.0);
}

#[test]
fn desired_motion_matches_the_reduced_simulator_under_the_desired_torques() {
    let sc = load("planar2.ron");
    let (d, _) = desired_motion(&sc).unwrap();
    assert_eq!(d.len(), ((4.0 + 0.5) / 0.005f64).round() as usize + 1);
    // Quintic boundary conditions on the grid.
    let kf = d.k_final;
    for i in 0..2 {
        assert!(d.qd[0][i].abs() < 1e-15 && d.qdd[0][i].abs() < 1e-15);
        assert!(d.qd[kf][i].abs() < 1e-12 && d.qdd[kf][i].abs() < 1e-12);
    }
    // Replay τ_des open loop on the reduced model (paper eq. 5-6): q and the base pose must follow.
    let mut sim = ReducedSimulator::new(sc.model());
    let mut st = ReducedState {
        base_position: d.base_pose[0].trans,
        base_orientation: ffsm_spatial::quat::from_matrix(&d.base_pose[0].rot),
        q: d.q[0].clone(),
        qd: d.qd[0].clone(),
    };
    let steps = 200; // 1 s
    let mut worst_q = 0.0f64;
    let mut worst_p = 0.0f64;
    for k in 0..steps {
        // The torque at the step's midpoint is exact for the zero-order hold to O(h²).
        let tau = (&d.tau[k] + &d.tau[k + 1]) * 0.5;
        sim.step(sc.model(), &mut st, tau.as_slice(), d.dt).unwrap();
        worst_q = worst_q.max((&st.q - &d.q[k + 1]).amax());
        worst_p = worst_p.max((st.base_position - d.base_pose[k + 1].trans).norm());
    }
    assert!(worst_q < 1e-5, "joint drift {worst_q}");
    assert!(worst_p < 1e-6, "base drift {worst_p}");
    // And the base really moves (the check is not vacuous).
    assert!((d.base_pose[steps].trans - d.base_pose[0].trans).norm() > 1e-4);
}

#[test]
fn baseline_computed_torque_tracks_the_desired_path() {
    let sc = load("planar2.ron");
    let mut ctl = ComputedTorquePd::new(sc.model(), 5.0, 1.0);
    let res = plan_with(&sc, &mut ctl, &mut |_| {}).unwrap();
    assert_eq!(res.iterations.len(), 1); // the baseline ignores the weights
    let m = &res.best_iteration().metrics;
    assert!(
        m.max_ee_position_error < 1e-4,
        "{}",
        m.max_ee_position_error
    );
    assert!((m.max_torque_actual / m.max_torque_desired - 1.0).abs() < 0.01);
    // Momentum stays zero in the truth simulator.
    let pmax = res
        .best_run
        .momentum
        .iter()
        .map(|h| h.lin.norm() + h.ang.norm())
        .fold(0.0, f64::max);
    assert!(pmax < 1e-9, "momentum {pmax}");
}

struct NanAfter(usize);

impl Controller for NanAfter {
    fn info(&self) -> ControllerInfo {
        ControllerInfo {
            kind: "test".into(),
            order: None,
            feedforward: false,
            description: String::new(),
        }
    }
    fn control(
        &mut self,
        _: &Model,
        d: &DesiredMotion,
        k: usize,
        _: &FloatingState,
        tau: &mut DVector<f64>,
    ) -> Result<(), PlannerError> {
        tau.copy_from(&d.tau[k]);
        if k >= self.0 {
            tau[1] = f64::NAN;
        }
        Ok(())
    }
}

#[test]
fn non_finite_torque_stops_the_run_naming_quantity_and_time() {
    let sc = load("planar2.ron");
    let (d, _) = desired_motion(&sc).unwrap();
    let mut data = ffsm_dynamics::Data::new(sc.model());
    let x0 =
        FloatingState::zero_momentum(sc.model(), &mut data, sc.base_pose0(), sc.q0(), sc.qd0())
            .unwrap();
    let err = run_closed_loop(
        sc.model(),
        sc.ee_frame(),
        &d,
        &mut NanAfter(10),
        &sc.weights().initial,
        &x0,
        &mut |_, _| {},
    )
    .unwrap_err();
    match &err {
        PlannerError::NonFinite {
            quantity,
            index,
            time,
            ..
        } => {
            assert_eq!(*quantity, "control torque");
            assert_eq!(*index, 1);
            assert!((time - 10.0 * d.dt).abs() < 1e-12);
        }
        other => panic!("unexpected error {other}"),
    }
    assert!(err.to_string().contains("control torque"));
}

#[test]
fn task_space_ik_follows_a_straight_line() {
    let sc = load("planar2.ron");
    let mut data = ffsm_dynamics::Data::new(sc.model());
    ffsm_dynamics::forward_kinematics(sc.model(), &mut data, sc.base_pose0(), sc.q0()).unwrap();
    let start = *data.frame_pose(sc.ee_frame()).unwrap();
    let goal = start.trans + nalgebra::Vector3::new(-0.3, 0.2, 0.0);
    let path = ffsm_planner::ik::TaskPath::new(
        &start,
        &[ffsm_planner::ik::Waypoint {
            t: 3.0,
            position: goal,
            rotation: None,
        }],
        Profile::Quintic,
    );
    let spec = IkSpec {
        damping: 0.01,
        error_gain: 2.0,
        null_space: NullSpace::None,
        null_space_gain: 0.0,
        orientation_scale: 1e-3,
    };
    let res = ffsm_planner::ik::solve_ik(
        sc.model(),
        &path,
        sc.q0(),
        sc.base_pose0(),
        sc.ee_frame(),
        &spec,
        0.005,
        3.0,
    )
    .unwrap();
    assert!(
        res.max_position_error < 2e-3,
        "IK deviation {}",
        res.max_position_error
    );
    // The joints moved, and the final sample sits at the goal under free-floating kinematics.
    let d = DesiredMotion::build(
        sc.model(),
        &res.trajectory,
        sc.base_pose0(),
        sc.ee_frame(),
        0.005,
        3.0,
        0.0,
    )
    .unwrap();
    let end = d.ee_pose[d.len() - 1].trans;
    assert!((end - goal).norm() < 5e-3, "end {end:?} goal {goal:?}");
}
