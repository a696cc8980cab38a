//! The null-space term of the task-space IK on the redundant 7-DOF arm: pulling towards the initial configuration (or the range centres) moves the joints less far from it (them) than no null-space motion, without spoiling the end-effector path.

use ffsm_planner::Problem;
use ffsm_planner::file::{IkSpec, NullSpace, Profile};
use ffsm_planner::ik::{IkResult, TaskPath, Waypoint, solve_ik};

fn paper() -> Problem {
    Problem::from_ron_file(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../robots/scenarios/paper-7dof.ron"
    ))
    .unwrap()
}

fn run(pb: &Problem, null_space: NullSpace, gain: f64) -> IkResult {
    let mut data = ffsm_dynamics::Data::new(pb.model());
    ffsm_dynamics::forward_kinematics(pb.model(), &mut data, pb.base_pose0(), pb.q0()).unwrap();
    let start = *data.frame_pose(pb.ee_frame()).unwrap();
    let path = TaskPath::new(
        &start,
        &[Waypoint {
            t: 20.0,
            position: start.trans + nalgebra::Vector3::new(0.3, -0.2, 0.1),
            rotation: None,
        }],
        Profile::Quintic,
    );
    let spec = IkSpec {
        damping: 0.01,
        error_gain: 1.0,
        null_space,
        null_space_gain: gain,
        orientation_scale: 1.0,
    };
    solve_ik(
        pb.model(),
        &path,
        pb.q0(),
        pb.base_pose0(),
        pb.ee_frame(),
        &spec,
        0.05,
        20.0,
    )
    .unwrap()
}

fn final_q(r: &IkResult) -> Vec<f64> {
    r.trajectory.q.last().unwrap().clone()
}

fn dist(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y) * (x - y))
        .sum::<f64>()
        .sqrt()
}

#[test]
fn the_null_space_term_pulls_towards_its_target_and_keeps_the_task() {
    let pb = paper();
    let q0 = pb.q0().to_vec();
    let none = run(&pb, NullSpace::None, 0.0);
    let toward = run(&pb, NullSpace::TowardInitial, 5.0);
    let d_none = dist(&final_q(&none), &q0);
    let d_toward = dist(&final_q(&toward), &q0);
    println!("drift from q0: {d_toward} rad with the term, {d_none} rad without");
    assert!(
        d_toward < 0.95 * d_none,
        "toward-initial drift {d_toward} rad not below no-null-space drift {d_none} rad"
    );
    // The task is kept: both follow the path to within a few millimetres.
    for r in [&none, &toward] {
        assert!(r.max_position_error < 5e-3, "{}", r.max_position_error);
    }

    // Towards the range centres (0 for ffsm7's symmetric ±270° limits).
    let centre: Vec<f64> = pb
        .model()
        .joints()
        .map(|j| j.limits.map_or(0.0, |l| 0.5 * (l.lower + l.upper)))
        .collect();
    let mid = run(&pb, NullSpace::JointRangeCentre, 5.0);
    assert!(
        dist(&final_q(&mid), &centre) < dist(&final_q(&none), &centre),
        "range-centre term did not move the joints towards the centres"
    );
    assert!(mid.max_position_error < 5e-3);
}
