//! The truth model of a scenario (issue 17 item 4): the `truth` section's parsing and validation, its effect on a small arm (payload error, friction, seeded noise), and the robustness study's runs.

use approx::assert_relative_eq;
use ffsm_planner::file::{ControllerSpec, TruthSpec};
use ffsm_planner::plan::prepare_motions;
use ffsm_planner::study::{RobustnessController, robustness, standard_perturbations};
use ffsm_planner::{
    PlanResult, PlannerError, PreparedSdreCache, Problem, from_spec, from_spec_shared, plan,
    plan_prepared,
};
use std::path::Path;
use std::sync::Arc;

fn data(name: &str) -> std::path::PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data")
        .join(name)
}

/// planar2.ron with `extra` inserted as a top-level field.
fn planar2_with(extra: &str) -> Result<Problem, PlannerError> {
    let text = std::fs::read_to_string(data("planar2.ron")).unwrap();
    let text = text.replacen("    planning:", &format!("    {extra}\n    planning:"), 1);
    assert!(text.contains(extra));
    Problem::from_ron_str(&text, Path::new("planar2.ron"), &data(""))
}

fn sat6() -> Problem {
    let p = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../robots/scenarios/sat6-move.ron");
    Problem::from_ron_file(p)
        .unwrap()
        .with_max_iterations(1)
        .unwrap()
}

fn open_loop(pb: &Problem) -> Problem {
    pb.with_controller(ControllerSpec::OpenLoop).unwrap()
}

fn max_ee(r: &PlanResult) -> f64 {
    r.best_iteration().metrics.max_ee_position_error
}

#[test]
fn the_section_parses_and_bad_values_name_the_field() {
    let nominal = planar2_with("truth: Some(()),").unwrap();
    assert!(nominal.truth().is_some());
    let full = planar2_with(
        "truth: Some((joint_viscous_friction: [0.5, 0.2], torque_noise_std: [0.1], joint_position_noise_std_deg: [0.01], joint_rate_noise_std_deg_s: [0.01], seed: 7)),",
    )
    .unwrap();
    let t = full.truth().unwrap();
    assert_eq!(t.friction(), &[0.5, 0.2]);
    assert_eq!(t.torque_noise(), &[0.1, 0.1]);
    assert_relative_eq!(t.position_noise()[1], 0.01f64.to_radians());
    assert_eq!(t.seed(), 7);
    for (extra, field) in [
        (
            "truth: Some((joint_viscous_friction: [-1.0])),",
            "truth.joint_viscous_friction",
        ),
        (
            "truth: Some((torque_noise_std: [1.0, 2.0, 3.0])),",
            "truth.torque_noise_std",
        ),
        (
            "truth: Some((payload_mass_scale: 0.0)),",
            "truth.payload_mass_scale",
        ),
        ("truth: Some((payload_mass_scale: 1.2)),", "truth"),
        (
            "truth: Some((payload_com_offset_m: (NaN, 0.0, 0.0))),",
            "truth.payload_com_offset_m",
        ),
    ] {
        let e = planar2_with(extra).expect_err(extra);
        assert!(
            matches!(&e, PlannerError::Field { field: f, .. } if f == field),
            "{extra}: {e}"
        );
    }
    // planar2 has no payload: the payload rows say so
    let e = planar2_with("truth: Some((payload_mass_scale: 1.2)),").unwrap_err();
    assert!(e.to_string().contains("no `payload`"), "{e}");
    let e = planar2_with("truth: Some((friction: [1.0])),").unwrap_err();
    assert!(matches!(e, PlannerError::Parse { .. }), "{e}");
}

/// The nominal truth section changes nothing; the controller's model never changes.
#[test]
fn a_nominal_truth_is_the_model() {
    let a = plan(&planar2_with("truth: Some(()),").unwrap(), &mut |_| {}).unwrap();
    let b = plan(&planar2_with("").unwrap(), &mut |_| {}).unwrap();
    assert_eq!(a.best_run.tau, b.best_run.tau);
}

/// A heavier payload in the truth: the truth model carries it, the controller's does not, and
/// the open-loop torques of the nominal path no longer reproduce it; the SDRE keeps the end
/// effector closer.
#[test]
fn a_payload_mass_error_moves_the_open_loop_end_effector() {
    let pb = sat6();
    let heavy = pb
        .with_truth(Some(&TruthSpec {
            payload_mass_scale: 1.2,
            ..TruthSpec::default()
        }))
        .unwrap();
    let payload = pb.payload().unwrap().mass;
    assert_relative_eq!(
        heavy.truth().unwrap().model().total_mass() - pb.model().total_mass(),
        0.2 * payload,
        max_relative = 1e-12
    );
    assert_eq!(heavy.model().total_mass(), pb.model().total_mass());
    let nominal_ol = plan(&open_loop(&pb), &mut |_| {}).unwrap();
    let heavy_ol = plan(&open_loop(&heavy), &mut |_| {}).unwrap();
    let heavy_sdre = plan(&heavy, &mut |_| {}).unwrap();
    assert!(
        max_ee(&heavy_ol) > 10.0 * max_ee(&nominal_ol),
        "{} vs {}",
        max_ee(&heavy_ol),
        max_ee(&nominal_ol)
    );
    assert!(max_ee(&heavy_sdre) < max_ee(&heavy_ol));
}

/// Viscous friction slows the open-loop arm; the same seed gives the same noisy run, another
/// seed another one.
#[test]
fn friction_and_seeded_noise_act_on_the_truth() {
    let friction = planar2_with("truth: Some((joint_viscous_friction: [2.0])),").unwrap();
    let nominal = planar2_with("").unwrap();
    let f = plan(&open_loop(&friction), &mut |_| {}).unwrap();
    let n = plan(&open_loop(&nominal), &mut |_| {}).unwrap();
    assert!(
        max_ee(&f) > 10.0 * max_ee(&n),
        "{} vs {}",
        max_ee(&f),
        max_ee(&n)
    );
    let noisy = |seed: u64| {
        let pb = planar2_with(&format!(
            "truth: Some((torque_noise_std: [0.05], joint_position_noise_std_deg: [0.01], seed: {seed})),"
        ))
        .unwrap();
        plan(&pb, &mut |_| {}).unwrap().best_run
    };
    let (a, b, c) = (noisy(1), noisy(1), noisy(2));
    assert_eq!(a.tau, b.tau);
    assert_eq!(a.states.last().unwrap().q, b.states.last().unwrap().q);
    assert_ne!(a.tau, c.tau);
}

/// The robustness study on sat6: every controller under every standard perturbation, in order;
/// the nominal open-loop run is within the tolerances and the feedback laws stay within them
/// under friction where open loop does not.
#[test]
fn the_robustness_study_runs_every_pair_in_order() {
    let pb = sat6();
    let main = plan(&pb, &mut |_| {}).unwrap();
    let motions = prepare_motions(&pb, &mut |_| {}).unwrap();
    let per = standard_perturbations(&pb, &motions.desired);
    assert_eq!(per.len(), 11, "nominal, 6 mass, 2 CoM, friction, noise");
    let runs = robustness(
        &pb,
        &main,
        &motions,
        &per,
        &RobustnessController::ALL,
        &|_, _| {},
    )
    .unwrap();
    let nc = RobustnessController::ALL.len();
    assert_eq!(runs.len(), per.len() * nc);
    for (k, r) in runs.iter().enumerate() {
        assert_eq!(r.perturbation, per[k / nc].label);
        assert_eq!(r.controller, RobustnessController::ALL[k % nc]);
    }
    let find = |p: &str, c| {
        runs.iter()
            .find(|r| r.perturbation.starts_with(p) && r.controller == c)
            .unwrap()
    };
    assert!(find("nominal", RobustnessController::OpenLoop).within_tolerance());
    assert!(find("nominal", RobustnessController::SdreExact).within_tolerance());
    assert!(!find("viscous", RobustnessController::OpenLoop).within_tolerance());
    assert!(find("viscous", RobustnessController::SdreExact).within_tolerance());
}

/// Runs that differ only in the truth share the SDRE controller's preparation (the costate
/// sweep and the trajectory it plans): the second run takes it from the cache, and its torques
/// and states are bit for bit those of a run prepared afresh; a run with other weights does
/// not hit.
#[test]
fn a_shared_preparation_gives_the_fresh_run_bit_for_bit() {
    let pb = sat6();
    let motions = prepare_motions(&pb, &mut |_| {}).unwrap();
    let heavy = pb
        .with_truth(Some(&TruthSpec {
            payload_mass_scale: 1.3,
            ..TruthSpec::default()
        }))
        .unwrap();
    let cache = Arc::new(PreparedSdreCache::new());
    let run = |p: &Problem, shared: bool| {
        let mut c = if shared {
            from_spec_shared(p.model(), p.controller(), &cache).unwrap()
        } else {
            from_spec(p.model(), p.controller()).unwrap()
        };
        plan_prepared(p, c.as_mut(), &motions, &mut |_| {}).unwrap()
    };
    let nominal = run(&pb, true);
    assert_eq!(cache.hits(), 0);
    let shared = run(&heavy, true);
    assert_eq!(
        cache.hits(),
        1,
        "the heavy truth's run takes the nominal run's preparation"
    );
    let fresh = run(&heavy, false);
    assert_eq!(shared.best_run.tau, fresh.best_run.tau);
    assert_eq!(
        shared.best_run.ee_position_error,
        fresh.best_run.ee_position_error
    );
    assert_ne!(
        shared.best_run.tau, nominal.best_run.tau,
        "the truth differs, so the runs do"
    );
    let heavier_r = heavy.with_r_scaled(2.0).unwrap();
    let _ = run(&heavier_r, true);
    assert_eq!(cache.hits(), 1, "other weights prepare afresh");
}

/// Under a payload mass error the base drifts from the plan and joint tracking cannot see it:
/// the end-effector outer loop (planning.ee_feedback_gain) brings the end effector back
/// (measured on sat6 at +30 %: 0.0313 m → 0.0160 m); on the nominal truth it changes little.
#[test]
fn the_end_effector_outer_loop_corrects_the_base_drift() {
    let pb = sat6();
    let heavy = pb
        .with_truth(Some(&TruthSpec {
            payload_mass_scale: 1.3,
            ..TruthSpec::default()
        }))
        .unwrap();
    let without = plan(&heavy, &mut |_| {}).unwrap();
    let with = plan(&heavy.with_ee_feedback(Some(3.0)).unwrap(), &mut |_| {}).unwrap();
    assert!(
        max_ee(&with) < 0.6 * max_ee(&without),
        "{} vs {}",
        max_ee(&with),
        max_ee(&without)
    );
    let nominal = plan(&pb, &mut |_| {}).unwrap();
    let nominal_with = plan(&pb.with_ee_feedback(Some(3.0)).unwrap(), &mut |_| {}).unwrap();
    // on the nominal truth the loop also answers the base's response to the SDRE's own planned
    // deviation (measured: 0.12 mm → 0.79 mm): it stays within a tenth of the tolerance
    let tol = pb.limits().ee_position_tol;
    assert!(
        max_ee(&nominal_with) < 0.1 * tol,
        "{} vs {} (tolerance {tol})",
        max_ee(&nominal_with),
        max_ee(&nominal)
    );
    let e = pb.with_ee_feedback(Some(-1.0)).unwrap_err();
    assert!(e.to_string().contains("planning.ee_feedback_gain"), "{e}");
}
