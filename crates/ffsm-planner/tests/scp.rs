//! The SCP re-planner (scp.rs) on the planar 2-link arm on a free base: its optimum against a brute-force grid of the correction, constraint satisfaction on the fine grid, an unreachable tolerance reported as infeasible with the closest plan, and determinism.

use ffsm_planner::file::ReplanObjective;
use ffsm_planner::replan::ReplanProblem;
use ffsm_planner::scp::{ScpSpec, assess, scp_replan};
use ffsm_planner::trajectory::PolynomialMove;
use ffsm_planner::{Limits, Problem};

fn planar() -> Problem {
    let f = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data/planar2.ron");
    Problem::from_ron_file(f).unwrap()
}

fn replan_problem(pb: &Problem) -> ReplanProblem<'_, PolynomialMove> {
    ReplanProblem::from_problem(pb).expect("planar2 is a joint polynomial")
}

fn spec(objective: ReplanObjective, fraction: f64) -> ScpSpec {
    ScpSpec {
        basis: 1,
        tolerance_fraction: fraction,
        objective,
        dt_linearize: 0.2,
        dt_check: 0.02,
        max_iterations: 60,
        trust_radius: 0.05,
        ..ScpSpec::default()
    }
}

/// The best feasible objective on a grid of the two coefficients (one bump per joint): a coarse
/// grid over ±`half_width`, then a fine one over two coarse cells around its best point.
fn brute_force(
    rp: &ReplanProblem<'_, PolynomialMove>,
    sp: &ScpSpec,
    lim: &Limits,
    half_width: f64,
    k: usize,
) -> (f64, [f64; 2]) {
    let search = |centre: [f64; 2], hw: f64| {
        let mut best = (f64::INFINITY, centre);
        for i in 0..=k {
            for j in 0..=k {
                let c = [
                    centre[0] - hw + 2.0 * hw * i as f64 / k as f64,
                    centre[1] - hw + 2.0 * hw * j as f64 / k as f64,
                ];
                let a = assess(rp, sp, lim, &c, sp.dt_check).unwrap();
                if a.feasible && a.objective < best.0 {
                    best = (a.objective, c);
                }
            }
        }
        best
    };
    let coarse = search([0.0, 0.0], half_width);
    let cell = 2.0 * half_width / k as f64;
    let fine = search(coarse.1, 2.0 * cell);
    if fine.0 < coarse.0 { fine } else { coarse }
}

/// The SCP optimum of `objective` (one bump per joint) is feasible, improves on the original
/// path, and is at least as good as the best point of a brute-force grid over ±0.3 rad (17°) in
/// both coefficients refined around its best point, up to the fine grid's resolution.
fn matches_brute_force(objective: ReplanObjective) {
    let pb = planar();
    let rp = replan_problem(&pb);
    let sp = spec(objective, 1.0);
    let (_, s) = scp_replan(&rp, &sp, pb.limits(), sp.dt_check, None, &mut |_| {}).unwrap();
    assert!(s.result.feasible, "{s:?}");
    assert!(s.objective.1 < 1.0, "no improvement: {s:?}");
    let (brute, at) = brute_force(&rp, &sp, pb.limits(), 0.3, 40);
    assert!(
        s.objective.1 <= brute * (1.0 + 2e-3),
        "SCP {} vs brute force {brute} at {at:?}",
        s.objective.1
    );
}

#[test]
fn the_peak_optimum_matches_a_brute_force_grid_on_the_planar_arm() {
    matches_brute_force(ReplanObjective::Peak);
}

#[test]
fn the_energy_optimum_matches_a_brute_force_grid_on_the_planar_arm() {
    matches_brute_force(ReplanObjective::Energy);
}

#[test]
fn every_constraint_holds_on_the_fine_grid() {
    let pb = planar();
    let rp = replan_problem(&pb);
    let mut sp = spec(ReplanObjective::Mix { energy_weight: 0.5 }, 0.5);
    sp.basis = 3;
    let dt = pb.grid().dt;
    let (_, s) = scp_replan(&rp, &sp, pb.limits(), dt, None, &mut |_| {}).unwrap();
    assert!(s.result.feasible && s.result.max_violation == 0.0, "{s:?}");
    let f = sp.tolerance_fraction;
    assert!(s.result.max_ee_deviation.0 <= f * pb.limits().ee_position_tol);
    assert!(s.result.max_ee_deviation.1 <= f * pb.limits().ee_orientation_tol);
    // the same coefficients judged independently on the scenario grid
    let a = assess(&rp, &sp, pb.limits(), &s.coeffs, dt).unwrap();
    assert!(a.feasible);
    assert_eq!(a.torque_ratio, s.result.torque_ratio);
}

#[test]
fn an_unreachable_torque_limit_is_reported_infeasible_with_the_closest_plan() {
    let pb = planar()
        .with_torque_limit(1.0)
        .expect("a positive limit is accepted");
    let rp = replan_problem(&pb);
    let sp = spec(ReplanObjective::Peak, 0.5);
    let (_, s) = scp_replan(&rp, &sp, pb.limits(), sp.dt_check, None, &mut |_| {}).unwrap();
    assert!(!s.result.feasible, "{s:?}");
    assert!(s.result.max_violation > 0.0);
    // the closest plan: its violation is no worse than the uncorrected path's
    let zero = assess(&rp, &sp, pb.limits(), &[0.0, 0.0], sp.dt_check).unwrap();
    assert!(
        s.result.max_violation <= zero.max_violation,
        "{s:?} vs {zero:?}"
    );
}

#[test]
fn the_same_input_gives_the_same_plan() {
    let pb = planar();
    let rp = replan_problem(&pb);
    let sp = spec(ReplanObjective::Peak, 1.0);
    let run = || {
        let mut s = scp_replan(&rp, &sp, pb.limits(), sp.dt_check, None, &mut |_| {})
            .unwrap()
            .1;
        // everything but the wall time
        s.wall_time_s = 0.0;
        s
    };
    assert_eq!(run(), run());
}
