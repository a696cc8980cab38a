//! The time-varying R(t) of paper eq. 30 along a run (issue 17 item 3): the profile built from a run's torque peaks where the torque nears its limit, is smooth, drives the Fig. 2 loop on the planar test arm, and is refused with the Taylor gain.

use ffsm_planner::adapt::r_profile_update;
use ffsm_planner::file::{ControllerSpec, PenaltySpec, SdreGainSpec};
use ffsm_planner::{PlannerError, Problem, plan};

fn planar2_torque() -> Problem {
    let p = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data/planar2-torque.ron");
    Problem::from_ron_file(p).expect("planar2-torque.ron loads")
}

/// On the first run of planar2-torque (its peak torque exceeds the 3.4 N·m limit), R(t) is at its
/// largest at the torque peak, not flat, and changes from sample to sample by at most the
/// margin's range over the window width (the running mean).
#[test]
fn the_profile_peaks_at_the_torque_peak_and_is_smooth() {
    let pb = planar2_torque().with_max_iterations(1).unwrap();
    let res = plan(&pb, &mut |_| {}).unwrap();
    let rec = &res.best_run;
    let w = pb.weights();
    let window = 41;
    let prof = r_profile_update(&w.initial, rec, pb.limits(), w.xi_r, &w.adaptation, window);
    assert_eq!(prof.len(), rec.tau.len());
    for i in 0..2 {
        let applied = &rec.tau[..rec.tau.len() - 1];
        let k_tau = (0..applied.len())
            .max_by(|&a, &b| applied[a][i].abs().total_cmp(&applied[b][i].abs()))
            .unwrap();
        let (lo, hi) = prof
            .iter()
            .map(|r| r[i])
            .fold((f64::INFINITY, 0.0f64), |(a, b), x| (a.min(x), b.max(x)));
        assert!(hi > lo, "joint {i}: R(t) is flat ({lo})");
        // the margin's floor and the step limit make a plateau: R is at its largest at the
        // torque's peak (anywhere on the plateau)
        assert!(
            prof[k_tau][i] >= hi * (1.0 - 1e-9),
            "joint {i}: R at the torque peak (sample {k_tau}) is {}, its largest {hi}",
            prof[k_tau][i]
        );
        // R = ξ/m̃², m̃ a running mean of width `window`: |Δm̃| ≤ (m_max − m_min)/window per
        // sample, so |Δ(1/√R)| is bounded alike
        let inv: Vec<f64> = prof.iter().map(|r| 1.0 / r[i].sqrt()).collect();
        let range = inv.iter().copied().fold(f64::NEG_INFINITY, f64::max)
            - inv.iter().copied().fold(f64::INFINITY, f64::min);
        let step = inv
            .windows(2)
            .map(|p| (p[1] - p[0]).abs())
            .fold(0.0f64, f64::max);
        assert!(
            step <= 2.0 * range / window as f64 + 1e-12,
            "joint {i}: a step of {step} in 1/√R over a range of {range}"
        );
    }
}

/// The Fig. 2 loop with R(t) on: the second run uses a profile on the run's grid and the loop
/// ends without error; each iteration's peak torque is reported.
#[test]
fn the_fig2_loop_runs_with_a_time_varying_r() {
    let pb = planar2_torque().with_time_varying_r(Some(0.5)).unwrap();
    let res = plan(&pb, &mut |_| {}).unwrap();
    assert!(res.iterations.len() >= 2, "the first run is infeasible");
    let p = res.iterations[1]
        .weights
        .r_profile
        .as_ref()
        .expect("the second run's R is a profile");
    assert_eq!(p.len(), res.best_run.t.len());
    assert!(res.aborted.is_none(), "{:?}", res.aborted);
}

/// A window that is not a positive duration, and R(t) with the Taylor gain, are refused naming
/// the field.
#[test]
fn bad_windows_and_the_taylor_gain_are_refused() {
    let pb = planar2_torque();
    for w in [0.0, -1.0, f64::NAN] {
        let e = pb.with_time_varying_r(Some(w)).expect_err("bad window");
        assert!(
            e.to_string()
                .contains("weights.adaptation.time_varying_r_window_s"),
            "{e}"
        );
    }
    let taylor = ControllerSpec::Sdre {
        gain: SdreGainSpec::Taylor(1),
        feedforward: true,
        penalty: PenaltySpec::Total,
        gain_update_period: 1,
    };
    let e = pb
        .with_time_varying_r(Some(0.5))
        .unwrap()
        .with_controller(taylor.clone())
        .expect_err("R(t) with Taylor");
    assert!(
        matches!(&e, PlannerError::Field { field, .. } if field == "weights.adaptation.time_varying_r_window_s"),
        "{e}"
    );
    let e = pb
        .with_controller(taylor)
        .unwrap()
        .with_time_varying_r(Some(0.5))
        .expect_err("Taylor with R(t)");
    assert!(e.to_string().contains("Exact"), "{e}");
}
