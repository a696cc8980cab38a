//! The planning problem built once from a scenario: units by joint kind (a prismatic joint's entries in m, m/s and N), the URDF's position limits as constraints of a plan (on, widened, off), and the validating builders.

use approx::assert_relative_eq;
use ffsm_planner::constraints::ConstraintKind;
use ffsm_planner::file::{ControllerSpec, PositionLimits};
use ffsm_planner::{PlanWeights, PlannerError, Problem, plan};
use std::path::{Path, PathBuf};

fn data_dir() -> PathBuf {
    PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data"))
}

fn slider_text() -> String {
    std::fs::read_to_string(data_dir().join("slider2.ron")).expect("slider2.ron is readable")
}

fn slider(edit: impl Fn(String) -> String) -> Result<Problem, PlannerError> {
    Problem::from_ron_str(&edit(slider_text()), Path::new("slider2.ron"), &data_dir())
}

fn field_of(e: &PlannerError) -> &str {
    match e {
        PlannerError::Field { field, .. } => field,
        other => panic!("expected a field error, got {other:?}"),
    }
}

#[test]
fn prismatic_entries_are_metres_and_revolute_entries_degrees() {
    let pb = slider(|t| t).unwrap();
    let j = pb.joints();
    assert!(!j[0].is_prismatic() && j[1].is_prismatic());
    assert_eq!(
        (j[1].position_unit(), j[1].rate_unit(), j[1].effort_unit()),
        ("m", "m/s", "N")
    );
    assert_eq!(
        (j[0].position_unit(), j[0].rate_unit(), j[0].effort_unit()),
        ("deg", "deg/s", "N·m")
    );
    // q_deg: [10.0, 0.1] → 10° in rad, 0.1 m as written.
    assert_relative_eq!(pb.q0()[0], 10f64.to_radians(), max_relative = 1e-15);
    assert_eq!(pb.q0()[1], 0.1);
    let mv = pb.joint_move().unwrap();
    assert_relative_eq!(
        mv.q1[0],
        10f64.to_radians() + 40f64.to_radians(),
        max_relative = 1e-15
    );
    assert_relative_eq!(mv.q1[1], 0.3, max_relative = 1e-15);
    let l = pb.limits();
    assert_relative_eq!(
        l.joint_rate_max[0],
        60f64.to_radians(),
        max_relative = 1e-15
    );
    assert_eq!(l.joint_rate_max[1], 0.5);
    // URDF position limits: ±160° (given in rad in the URDF) and [0, 0.4] m.
    let (lo, hi) = l.joint_position[0].unwrap();
    assert_relative_eq!(hi, 160f64.to_radians(), max_relative = 1e-12);
    assert_relative_eq!(lo, -160f64.to_radians(), max_relative = 1e-12);
    assert_eq!(l.joint_position[1], Some((0.0, 0.4)));
    assert_eq!(j[1].display(0.25), 0.25);
    assert_relative_eq!(j[0].display(1.0), 1f64.to_degrees());
}

#[test]
fn a_prismatic_robot_needs_the_units_confirmed() {
    let e = slider(|t| t.replace("prismatic_joints_in_metres: true,", "")).unwrap_err();
    assert_eq!(field_of(&e), "prismatic_joints_in_metres");
    let msg = e.to_string();
    assert!(msg.contains("slider2.ron"), "{msg}");
    assert!(msg.contains("`slide_joint` (joint 2)"), "{msg}");
    assert!(msg.contains("m and m/s"), "{msg}");
}

#[test]
fn the_urdf_position_limits_constrain_every_plan() {
    // Within the limits (0.1 → 0.3 m): feasible, the position checks present and satisfied
    // with a positive margin.
    let pb = slider(|t| t).unwrap();
    let r = plan(&pb, &mut |_| {}).unwrap();
    assert!(
        r.feasible,
        "{:?}",
        r.best_iteration().report.violations().collect::<Vec<_>>()
    );
    let report = &r.best_iteration().report;
    let upper = report.get(ConstraintKind::PositionUpper, 1).unwrap();
    assert!(upper.satisfied() && upper.excess() < 0.0);
    assert_eq!(upper.limit, 0.4);
    assert_relative_eq!(upper.worst_value, 0.3, max_relative = 1e-2);

    // A slide to 0.7 m (dq 0.6 m) passes the URDF's 0.4 m: the plan is infeasible and the
    // violated check names joint 2's upper position limit, with the worst position reached.
    let over = slider(|t| t.replace("dq_deg: [40.0, 0.2]", "dq_deg: [40.0, 0.6]")).unwrap();
    let r = plan(&over, &mut |_| {}).unwrap();
    assert!(!r.feasible);
    let c = r
        .best_iteration()
        .report
        .get(ConstraintKind::PositionUpper, 1)
        .unwrap();
    assert!(!c.satisfied());
    assert_relative_eq!(c.worst_value, 0.7, max_relative = 1e-2);
    assert_relative_eq!(c.excess(), 0.3, max_relative = 3e-2);
    let violated: Vec<ConstraintKind> = r
        .best_iteration()
        .report
        .violations()
        .map(|c| c.kind)
        .collect();
    assert!(
        violated.contains(&ConstraintKind::PositionUpper),
        "{violated:?}"
    );

    // Widened by 100 % of the width ([−0.4, 0.8] m) or switched off, the same move is feasible
    // as far as the position limits go.
    let widened = slider(|t| {
        t.replace("dq_deg: [40.0, 0.2]", "dq_deg: [40.0, 0.6]")
            .replace(
                "joint_rate_max_deg_s: [60.0, 0.5],",
                "joint_rate_max_deg_s: [60.0, 0.5],\n        joint_position_limits: Widened(1.0),",
            )
    })
    .unwrap();
    assert_eq!(widened.position_limit_mode(), PositionLimits::Widened(1.0));
    let (lo, hi) = widened.limits().joint_position[1].unwrap();
    assert_relative_eq!(lo, -0.4, max_relative = 1e-12);
    assert_relative_eq!(hi, 0.8, max_relative = 1e-12);
    let r = plan(&widened, &mut |_| {}).unwrap();
    let c = r
        .best_iteration()
        .report
        .get(ConstraintKind::PositionUpper, 1)
        .unwrap();
    assert!(c.satisfied());
    let off = slider(|t| {
        t.replace("dq_deg: [40.0, 0.2]", "dq_deg: [40.0, 0.6]")
            .replace(
                "joint_rate_max_deg_s: [60.0, 0.5],",
                "joint_rate_max_deg_s: [60.0, 0.5],\n        joint_position_limits: Off,",
            )
    })
    .unwrap();
    assert!(off.limits().joint_position.iter().all(Option::is_none));
    let r = plan(&off, &mut |_| {}).unwrap();
    assert!(
        r.best_iteration()
            .report
            .get(ConstraintKind::PositionUpper, 1)
            .is_none()
    );
}

#[test]
fn a_negative_widening_is_refused() {
    let e = slider(|t| {
        t.replace(
            "joint_rate_max_deg_s: [60.0, 0.5],",
            "joint_rate_max_deg_s: [60.0, 0.5],\n        joint_position_limits: Widened(-0.5),",
        )
    })
    .unwrap_err();
    assert_eq!(field_of(&e), "constraints.joint_position_limits");
}

#[test]
fn builders_validate_like_the_loader() {
    let pb = slider(|t| t).unwrap();
    // Effort limits.
    let l = pb.with_torque_limit(50.0).unwrap();
    assert_eq!(l.limits().u_max, vec![50.0, 50.0]);
    assert_eq!(l.limits().u_min, vec![-50.0, -50.0]);
    assert!(pb.with_torque_limit(0.0).is_err());
    assert!(pb.with_torque_limit(f64::NAN).is_err());
    assert!(pb.with_effort_limits(vec![-1.0], vec![1.0, 1.0]).is_err());
    assert!(
        pb.with_effort_limits(vec![1.0, -1.0], vec![2.0, 1.0])
            .is_err()
    );
    // Weights.
    let w = pb.weights().initial.clone();
    assert_eq!(w.q.len(), 4);
    let scaled = pb.with_r_scaled(10.0).unwrap();
    assert_eq!(scaled.weights().initial.r, vec![10.0, 10.0]);
    assert!(pb.with_r_scaled(-1.0).is_err());
    let bad_r = PlanWeights::constant(w.q.clone(), vec![1.0, 0.0], w.s.clone());
    assert_eq!(
        field_of(&pb.with_initial_weights(bad_r).unwrap_err()),
        "weights.r[1]"
    );
    let short_q = PlanWeights::constant(vec![1.0; 3], w.r.clone(), w.s.clone());
    assert!(pb.with_initial_weights(short_q).is_err());
    // Controller and budget.
    let bad = ControllerSpec::ComputedTorquePd {
        natural_frequency: 0.0,
        damping_ratio: 1.0,
    };
    assert_eq!(
        field_of(&pb.with_controller(bad).unwrap_err()),
        "controller.natural_frequency"
    );
    assert!(pb.with_max_iterations(0).is_err());
    assert_eq!(pb.with_max_iterations(3).unwrap().max_iterations(), 3);
    // No payload and no re-planning in this scenario: the builders that need them say so.
    assert_eq!(
        field_of(&pb.with_payload_mass(10.0).unwrap_err()),
        "payload"
    );
    assert_eq!(
        field_of(&pb.with_tolerance_fraction(0.5).unwrap_err()),
        "replan"
    );
    // The original is unchanged by every builder.
    assert_eq!(pb.limits().u_max, vec![100.0, 200.0]);
    assert_eq!(pb.weights().initial, w);
}

#[test]
fn payload_mass_and_tolerance_fraction_builders_on_the_paper_scenario() {
    let file = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../robots/scenarios/paper-7dof.ron"
    );
    let pb = Problem::from_ron_file(file).unwrap();
    let m0 = pb.payload().unwrap().mass;
    let heavier = pb.with_payload_mass(2.0 * m0).unwrap();
    let p = heavier.payload().unwrap();
    let p0 = pb.payload().unwrap();
    assert_relative_eq!(p.mass, 2.0 * m0);
    // Inertia ∝ mass at fixed geometry.
    assert_relative_eq!(p.inertia.ixx, 2.0 * p0.inertia.ixx, max_relative = 1e-15);
    assert_relative_eq!(p.inertia.iyy, 2.0 * p0.inertia.iyy, max_relative = 1e-15);
    assert_eq!(p.com, p0.com);
    assert_relative_eq!(
        heavier.model().total_mass() - pb.model().total_mass(),
        m0,
        max_relative = 1e-12
    );
    assert_eq!(heavier.ee_frame_name(), "ee");
    assert!(pb.with_payload_mass(-1.0).is_err());
    assert!(pb.with_payload_mass(f64::INFINITY).is_err());

    let f = pb.with_tolerance_fraction(0.3).unwrap();
    assert_eq!(f.replan().unwrap().tolerance_fraction, 0.3);
    assert_eq!(
        field_of(&pb.with_tolerance_fraction(1.5).unwrap_err()),
        "replan.tolerance_fraction"
    );
    assert!(pb.without_replan().replan().is_none());
}
