//! The trade-off front (study.rs `front`) on the planar 2-link arm: both objectives at every fraction, each re-planned path within its fraction, its objective non-increasing along the fractions, and a tracked run per point.

use ffsm_planner::Problem;
use ffsm_planner::file::ReplanObjective;
use ffsm_planner::plan::prepare_motions;
use ffsm_planner::study::front;
use std::path::{Path, PathBuf};

fn data_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data")
}

#[test]
fn the_front_is_monotone_and_every_point_is_within_its_fraction() {
    let text = std::fs::read_to_string(data_dir().join("planar2.ron")).unwrap();
    let text = text.replace(
        "planning: (max_iterations: 6),",
        "planning: (max_iterations: 6),\n    replan: Some((basis: 1, dt: 0.2, dt_check: 0.02, max_iterations: 30)),",
    );
    let pb = Problem::from_ron_str(&text, Path::new("planar2.ron"), &data_dir()).unwrap();
    let desired = prepare_motions(&pb.without_replan(), &mut |_| {})
        .unwrap()
        .desired;
    let fractions = [0.2, 0.5, 1.0];
    let runs = front(&pb, &desired, &fractions, &|_, _| {}).unwrap();
    assert_eq!(runs.len(), 6);
    let lim = pb.limits();
    for (k, objective) in [ReplanObjective::Peak, ReplanObjective::Energy]
        .into_iter()
        .enumerate()
    {
        let chain = &runs[3 * k..3 * k + 3];
        for (r, f) in chain.iter().zip(fractions) {
            assert_eq!(r.objective, objective);
            assert_eq!(r.tolerance_fraction, f);
            let a = &r.replan.result;
            assert!(a.feasible, "{objective:?} {f}: {a:?}");
            assert!(a.max_ee_deviation.0 <= f * lim.ee_position_tol, "{a:?}");
            assert!(a.max_ee_deviation.1 <= f * lim.ee_orientation_tol, "{a:?}");
            assert!(r.result.is_ok(), "{:?}", r.result.as_ref().err());
        }
        for w in chain.windows(2) {
            assert!(
                w[1].replan.result.objective <= w[0].replan.result.objective,
                "{objective:?}: {} at {} after {} at {}",
                w[1].replan.result.objective,
                w[1].tolerance_fraction,
                w[0].replan.result.objective,
                w[0].tolerance_fraction
            );
        }
        // a looser tolerance buys a real improvement on this arm
        assert!(chain[2].replan.result.objective < chain[0].replan.result.objective);
    }
    // fractions outside (0, 1] are refused before any work
    assert!(front(&pb, &desired, &[0.0], &|_, _| {}).is_err());
    assert!(front(&pb.without_replan(), &desired, &[0.5], &|_, _| {}).is_err());
}
