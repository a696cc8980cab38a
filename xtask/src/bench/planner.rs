//! The planner's own per-step controller cost: the SDRE controller that `ffsm plan` runs (exact pointwise and Taylor order 1), timed inside closed-loop runs of the paper scenario, not in isolation.

use super::BenchError;
use super::timing::{Stats, quantile_sorted};
use ffsm_planner::file::{ControllerSpec, SdreGainSpec};
use ffsm_planner::{Problem, plan};
use std::path::Path;

/// Per-step controller time of the planner in closed loop, exact and Taylor.
#[derive(Debug, Clone, Copy)]
pub struct PlannerFigures {
    /// `SdreController` with the exact pointwise SDRE (the paper scenario's controller).
    pub exact: Stats,
    /// The same with the Taylor-series gain of order 1 (re-centred as the planner does).
    pub taylor: Stats,
}

/// Runs the paper scenario's closed loop (desired path tracked, one iteration of the Fig. 2
/// loop, 13 001 steps) `runs` times with each gain and reports the controller's wall time per
/// step of each run (`RunMetrics::controller_time_per_step_s`, which times `Controller::control`
/// in the loop: the gain update, the feed-forward lookup and the law). The statistics are over
/// runs: median, p10, p90 and MAD of the per-run means; `batch` is the number of steps.
pub fn controller_steps(root: &Path, runs: usize) -> Result<PlannerFigures, BenchError> {
    let path = root.join("robots/scenarios/paper-7dof.ron");
    let err = |e: ffsm_planner::PlannerError| BenchError::Model(format!("{}: {e}", path.display()));
    let base = Problem::from_ron_file(&path)
        .map_err(err)?
        .without_replan()
        .with_max_iterations(1)
        .map_err(err)?;
    let with_gain = |gain: SdreGainSpec| -> Result<Problem, BenchError> {
        match *base.controller() {
            ControllerSpec::Sdre {
                feedforward,
                penalty,
                gain_update_period,
                ..
            } => base
                .with_controller(ControllerSpec::Sdre {
                    gain,
                    feedforward,
                    penalty,
                    gain_update_period,
                })
                .map_err(err),
            ControllerSpec::ComputedTorquePd { .. } | ControllerSpec::OpenLoop => Err(
                BenchError::Model("the paper scenario's controller is not the SDRE".into()),
            ),
        }
    };
    let time = |pb: &Problem| -> Result<Stats, BenchError> {
        let mut per_step = Vec::with_capacity(runs);
        let mut steps = 0;
        for _ in 0..runs.max(1) {
            let r = plan(pb, &mut |_| {}).map_err(err)?;
            steps = r.best_run.t.len();
            per_step.push(1e9 * r.best_iteration().metrics.controller_time_per_step_s);
        }
        per_step.sort_by(f64::total_cmp);
        let median = quantile_sorted(&per_step, 0.5);
        let mut dev: Vec<f64> = per_step.iter().map(|x| (x - median).abs()).collect();
        dev.sort_by(f64::total_cmp);
        Ok(Stats {
            median_ns: median,
            p10_ns: quantile_sorted(&per_step, 0.1),
            p90_ns: quantile_sorted(&per_step, 0.9),
            mad_ns: quantile_sorted(&dev, 0.5),
            batch: steps,
            batches: per_step.len(),
        })
    };
    Ok(PlannerFigures {
        exact: time(&with_gain(SdreGainSpec::Exact)?)?,
        taylor: time(&with_gain(SdreGainSpec::Taylor(1))?)?,
    })
}
