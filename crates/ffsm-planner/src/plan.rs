//! The motion-planning loop of paper Fig. 2 on a [`Problem`]: desired motion → closed-loop run with the optimal-control law → constraint check (eq. 28-30 limits) → weight adaptation (eq. 29, 30, Q) → repeat until feasible or the iteration budget is spent; returns the first feasible plan, or the best infeasible one with a report of what failed.

use crate::PlannerError;
use crate::adapt::{AdaptationNote, adapt};
use crate::closed_loop::{LoopOptions, RunRecord, metrics_against, run_closed_loop_with_truth};
use crate::constraints::{ConstraintReport, check};
use crate::controller::{Controller, ControllerInfo, from_spec};
use crate::desired::DesiredMotion;
use crate::ik::{TaskPath, solve_ik};
use crate::metrics::RunMetrics;
use crate::problem::{Motion, Problem};
use crate::replan::ReplanProblem;
use crate::scp::{ScpSpec, ScpSummary, scp_replan};
use crate::trajectory::JointTrajectory;
use crate::weights::PlanWeights;
use ffsm_dynamics::{Data, FloatingState, forward_kinematics};

/// Progress events of [`plan`] (for a terminal progress display).
#[derive(Debug, Clone, PartialEq)]
pub enum Progress {
    /// A stage started.
    Stage(String),
    /// Closed-loop run `iteration` (1-based) reached sample `k` of `of`.
    Step {
        /// Iteration.
        iteration: usize,
        /// Sample.
        k: usize,
        /// Last sample index.
        of: usize,
    },
    /// An iteration finished; a one-line summary.
    IterationDone(String),
}

/// How closely the IK of a task-space path follows the path.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IkSummary {
    /// Largest position deviation (m).
    pub max_position_error: f64,
    /// Largest orientation deviation (rad).
    pub max_orientation_error: f64,
    /// Rank loss of J_float along the path (handled by the damping).
    pub conditioning: crate::ik::IkConditioning,
}

/// One planning iteration.
#[derive(Debug, Clone)]
pub struct IterationSummary {
    /// 1-based index.
    pub index: usize,
    /// The weights used.
    pub weights: PlanWeights,
    /// The run's metrics.
    pub metrics: RunMetrics,
    /// The run's constraint checks.
    pub report: ConstraintReport,
    /// The adaptation applied after this run (empty for the last one).
    pub adaptation: AdaptationNote,
}

/// The result of [`plan`].
#[derive(Debug, Clone)]
pub struct PlanResult {
    /// The desired motion (the original desired path: its end-effector path is what eq. 28
    /// measures against, its torques are "along the desired path", Fig. 7).
    pub desired: DesiredMotion,
    /// The re-planned joint path the controller tracked, when the scenario asks for
    /// re-planning (`replan`); its `ee_pose`/`ee_twist` are replaced by the original desired
    /// path's so that every end-effector error is against the original path.
    pub tracked: Option<DesiredMotion>,
    /// What the re-planning reached.
    pub replan: Option<ScpSummary>,
    /// IK accuracy, for task-space scenarios.
    pub ik: Option<IkSummary>,
    /// The controller.
    pub controller: ControllerInfo,
    /// Every iteration, in order.
    pub iterations: Vec<IterationSummary>,
    /// Index into `iterations` of the returned plan.
    pub best: usize,
    /// The returned plan's run.
    pub best_run: RunRecord,
    /// True when the returned plan satisfies every constraint.
    pub feasible: bool,
    /// Why the loop stopped before its budget without a feasible plan (a later run failed).
    pub aborted: Option<String>,
}

impl PlanResult {
    /// The returned plan's iteration.
    pub fn best_iteration(&self) -> &IterationSummary {
        &self.iterations[self.best]
    }
}

/// Builds the desired motion of a problem on its grid (joint polynomial, or task-space path
/// through IK), with the base following from zero momentum.
pub fn desired_motion(pb: &Problem) -> Result<(DesiredMotion, Option<IkSummary>), PlannerError> {
    let g = pb.grid();
    let build = |traj: &dyn crate::trajectory::JointTrajectory| {
        DesiredMotion::build(
            pb.model(),
            traj,
            pb.base_pose0(),
            pb.ee_frame(),
            g.dt,
            g.horizon,
            g.settle,
        )
    };
    let (waypoints, scaling, ik) = match pb.motion() {
        Motion::Joint(mv) => return Ok((build(mv)?, None)),
        Motion::TaskSpace {
            waypoints,
            scaling,
            ik,
        } => (waypoints, scaling, ik),
    };
    let mut data = Data::new(pb.model());
    forward_kinematics(pb.model(), &mut data, pb.base_pose0(), pb.q0()).map_err(
        PlannerError::dynamics("the initial end-effector pose", Some(0.0)),
    )?;
    let start = *data
        .frame_pose(pb.ee_frame())
        .ok_or(PlannerError::InvalidArgument {
            name: "ee_frame",
            reason: "out of range".into(),
        })?;
    let path = TaskPath::new(&start, waypoints, *scaling);
    let res = solve_ik(
        pb.model(),
        &path,
        pb.q0(),
        pb.base_pose0(),
        pb.ee_frame(),
        ik,
        g.dt,
        g.horizon + g.settle,
    )?;
    let summary = IkSummary {
        max_position_error: res.max_position_error,
        max_orientation_error: res.max_orientation_error,
        conditioning: res.conditioning,
    };
    Ok((build(&res.trajectory)?, Some(summary)))
}

/// The re-planned joint path of a scenario with a `replan` section (`crate::replan`), on the
/// scenario's grid, with the original desired end-effector path (`desired.ee_pose`, `ee_twist`)
/// in place of its own so that the closed loop measures eq. 28 against the original path.
/// `None` without a `replan` section. Only joint-polynomial motions can be re-planned.
pub fn replanned_motion(
    pb: &Problem,
    desired: &DesiredMotion,
    progress: &mut dyn FnMut(Progress),
) -> Result<Option<(DesiredMotion, ScpSummary)>, PlannerError> {
    let Some(spec) = pb.replan() else {
        return Ok(None);
    };
    let Some(rp) = ReplanProblem::from_problem(pb) else {
        return Err(PlannerError::InvalidArgument {
            name: "replan",
            reason: "re-planning is built for joint-polynomial motions only".into(),
        });
    };
    progress(Progress::Stage(
        "re-planning the desired joint path (sequential convex programming)".into(),
    ));
    let g = pb.grid();
    let sp = ScpSpec::from_replan(spec);
    let (traj, summary) = scp_replan(&rp, &sp, pb.limits(), g.dt, None, &mut |p| {
        if p.iteration % 10 == 0 {
            progress(Progress::Stage(format!(
                "re-planning: subproblem {}, merit {:.5}, trust radius {:.2e} rad",
                p.iteration, p.merit, p.radius
            )))
        }
    })?;
    let a = &summary.result;
    progress(Progress::Stage(format!(
        "re-planned{}: peak torque ratio {:.4}, energy ratio {:.4}, EE deviation {:.4} m / {:.3}°, {} subproblems, {:.2} s",
        if a.feasible {
            String::new()
        } else {
            format!(
                " (no plan within the tolerance fraction {}: the closest one, {} exceeded by {:.2} %)",
                spec.tolerance_fraction,
                a.worst_constraint,
                100.0 * a.max_violation
            )
        },
        a.torque_ratio,
        a.energy_ratio,
        a.max_ee_deviation.0,
        a.max_ee_deviation.1.to_degrees(),
        summary.iterations,
        summary.wall_time_s
    )));
    Ok(Some((tracked_motion(pb, &traj, desired)?, summary)))
}

/// A re-planned joint path `traj` as the motion the closed loop tracks: sampled on the
/// problem's grid with its zero-momentum base motion, and the original desired end-effector
/// path (`desired.ee_pose`, `ee_twist`) in place of its own, so that eq. 28 is measured against
/// the original path.
pub fn tracked_motion(
    pb: &Problem,
    traj: &dyn JointTrajectory,
    desired: &DesiredMotion,
) -> Result<DesiredMotion, PlannerError> {
    let g = pb.grid();
    let mut tracked = DesiredMotion::build(
        pb.model(),
        traj,
        pb.base_pose0(),
        pb.ee_frame(),
        g.dt,
        g.horizon,
        g.settle,
    )?;
    tracked.ee_pose.clone_from(&desired.ee_pose);
    tracked.ee_twist.clone_from(&desired.ee_twist);
    Ok(tracked)
}

/// Runs the planning loop of paper Fig. 2 for a problem with the controller it names.
pub fn plan(pb: &Problem, progress: &mut dyn FnMut(Progress)) -> Result<PlanResult, PlannerError> {
    let mut controller = from_spec(pb.model(), pb.controller())?;
    plan_with(pb, controller.as_mut(), progress)
}

/// Runs the planning loop of paper Fig. 2 with a given controller.
pub fn plan_with(
    pb: &Problem,
    controller: &mut dyn Controller,
    progress: &mut dyn FnMut(Progress),
) -> Result<PlanResult, PlannerError> {
    let motions = prepare_motions(pb, progress)?;
    plan_prepared(pb, controller, &motions, progress)
}

/// The motions of a problem, computed once and reusable across planning runs that differ only
/// in weights or controller (the re-planning is the expensive part).
#[derive(Debug, Clone)]
pub struct Motions {
    /// The original desired motion.
    pub desired: DesiredMotion,
    /// IK accuracy, for task-space scenarios.
    pub ik: Option<IkSummary>,
    /// The re-planned joint path and its summary, when the scenario asks for it.
    pub replanned: Option<(DesiredMotion, ScpSummary)>,
}

impl Motions {
    /// The same motions without the re-planned path (the desired path is tracked).
    pub fn without_replan(&self) -> Motions {
        Motions {
            desired: self.desired.clone(),
            ik: self.ik,
            replanned: None,
        }
    }
}

/// Builds the desired motion and, when the problem re-plans, the re-planned one.
pub fn prepare_motions(
    pb: &Problem,
    progress: &mut dyn FnMut(Progress),
) -> Result<Motions, PlannerError> {
    progress(Progress::Stage("desired motion".into()));
    let (desired, ik) = desired_motion(pb)?;
    let replanned = replanned_motion(pb, &desired, progress)?;
    Ok(Motions {
        desired,
        ik,
        replanned,
    })
}

/// The planning loop of paper Fig. 2 on prepared motions (the problem's motion and re-planning
/// settings are not looked at again; `motions.replanned`, when present, is tracked).
pub fn plan_prepared(
    pb: &Problem,
    controller: &mut dyn Controller,
    motions: &Motions,
    progress: &mut dyn FnMut(Progress),
) -> Result<PlanResult, PlannerError> {
    let desired = motions.desired.clone();
    let ik = motions.ik;
    let (tracked, replan_summary) = match &motions.replanned {
        Some((t, s)) => (Some(t.clone()), Some(s.clone())),
        None => (None, None),
    };
    let target = tracked.as_ref().unwrap_or(&desired);
    // the truth starts at rest with zero momentum of its own (model error included)
    let truth_model = pb.truth().map_or(pb.model(), |t| t.model());
    let mut data = Data::new(truth_model);
    let initial =
        FloatingState::zero_momentum(truth_model, &mut data, pb.base_pose0(), pb.q0(), pb.qd0())
            .map_err(PlannerError::dynamics("the initial state", Some(0.0)))?;
    let limits = pb.limits();
    let wspec = pb.weights();
    let budget = if controller.uses_weights() {
        pb.max_iterations()
    } else {
        1
    };
    let mut weights = wspec.initial.clone();
    let mut iterations: Vec<IterationSummary> = Vec::new();
    let mut best: Option<(usize, RunRecord, f64)> = None;
    let mut feasible = false;
    let mut aborted = None;
    for it in 1..=budget {
        progress(Progress::Stage(format!("closed-loop run {it}/{budget}")));
        let run = run_closed_loop_with_truth(
            pb.model(),
            &LoopOptions {
                truth: pb.truth(),
                ee_feedback_gain: pb.ee_feedback_gain(),
            },
            pb.ee_frame(),
            target,
            controller,
            &weights,
            &initial,
            &mut |k, of| {
                progress(Progress::Step {
                    iteration: it,
                    k,
                    of,
                })
            },
        );
        let rec = match run {
            Ok(r) => r,
            // A failed later run (divergence, solver failure under the adapted weights) is
            // treated like an infeasible one: the weights back off halfway (geometrically)
            // towards the best run's, and the loop goes on; it ends, returning the best plan so
            // far with the reason, when the budget is spent or the back-off no longer moves the
            // weights. A failed first run is an error: there is no plan at all.
            Err(e) if !iterations.is_empty() => {
                let bi = best.as_ref().map_or(0, |b| b.0);
                let toward = back_off(&iterations[bi].weights, &weights);
                if it == budget || toward == weights {
                    let msg = format!(
                        "iteration {it} aborted (scenario `{}`): {e}",
                        pb.file().display()
                    );
                    progress(Progress::IterationDone(msg.clone()));
                    aborted = Some(msg);
                    break;
                }
                progress(Progress::IterationDone(format!(
                    "iteration {it} failed ({e}); backing the weights off halfway towards iteration {}'s",
                    bi + 1
                )));
                weights = toward;
                continue;
            }
            // A first run that ran away or whose gain failed mid-run: no best run to back off
            // towards, so the weights adapt the way a tracking failure does (Q raised: the loose
            // feedback of a large R or a small Q is what let the run leave the path; gains too
            // fast for dt were refused before the run) while the budget lasts.
            Err(e)
                if it < budget
                    && matches!(
                        e,
                        PlannerError::Diverged { .. }
                            | PlannerError::WeightsTooLoose { .. }
                            | PlannerError::SdreAtState { .. }
                            | PlannerError::NonFinite { .. }
                    ) =>
            {
                let f = wspec.adaptation.q_raise_factor;
                progress(Progress::IterationDone(format!(
                    "iteration {it} failed ({e}); Q raised by ×{f} for the next run"
                )));
                weights.q.iter_mut().for_each(|x| *x *= f);
                continue;
            }
            Err(e) => {
                return Err(PlannerError::InRun {
                    file: pb.file().to_path_buf(),
                    iteration: it,
                    source: Box::new(e),
                });
            }
        };
        let m = metrics_against(&desired, target, &rec, &weights);
        let report = check(&rec, limits, desired.dt);
        let score = report.violation_score();
        progress(Progress::IterationDone(format!(
            "iteration {it}: {} (violation score {score:.4}); max EE error {:.4} m / {:.3}°, peak torque {:.2} N·m, max base rate {:.4}°/s",
            if report.satisfied() {
                "feasible"
            } else {
                "infeasible"
            },
            m.max_ee_position_error,
            m.max_ee_orientation_error_deg,
            m.max_torque_actual,
            m.max_base_angular_rate_deg_s
        )));
        let better = best.as_ref().is_none_or(|(_, _, s)| score < *s);
        let ok = report.satisfied();
        let (next, note) = if ok || it == budget {
            (weights.clone(), AdaptationNote::default())
        } else if let Some((bi, _, _)) = best
            .as_ref()
            .filter(|(_, _, s)| score > BACK_OFF_FACTOR * s + 1e-3)
        {
            // the adaptation made this run much worse than the best one: back off halfway
            // towards the best run's weights instead of adapting further from here (a slightly
            // worse run is part of the eq. 30 adaptation's way to a binding limit)
            let toward = back_off(&iterations[*bi].weights, &weights);
            let changed = toward != weights;
            (
                toward,
                AdaptationNote {
                    lines: vec![format!(
                        "worse than iteration {}: weights backed off halfway towards its (geometric mean)",
                        bi + 1
                    )],
                    changed,
                },
            )
        } else {
            adapt(
                &weights,
                &rec,
                &report,
                limits,
                wspec.xi_s,
                wspec.xi_r,
                &wspec.adaptation,
            )
        };
        iterations.push(IterationSummary {
            index: it,
            weights: weights.clone(),
            metrics: m,
            report,
            adaptation: note.clone(),
        });
        if better {
            best = Some((iterations.len() - 1, rec, score));
        }
        if ok {
            feasible = true;
            break;
        }
        if it == budget {
            break;
        }
        if !note.changed {
            progress(Progress::Stage(
                "weights unchanged by adaptation: stopping".into(),
            ));
            break;
        }
        weights = next;
    }
    let Some((best_index, best_run, _)) = best else {
        // a failed run at the end of the budget returned its error above
        return Err(PlannerError::InvalidArgument {
            name: "planning.max_iterations",
            reason: "no iteration was run".into(),
        });
    };
    Ok(PlanResult {
        desired,
        tracked,
        replan: replan_summary,
        ik,
        controller: controller.info(),
        iterations,
        best: best_index,
        best_run,
        feasible,
        aborted,
    })
}

/// A run whose violation score exceeds this factor times the best run's (plus 1e-3) is "much
/// worse": the Fig. 2 loop backs off towards the best run's weights instead of adapting on.
pub const BACK_OFF_FACTOR: f64 = 2.0;

/// The weights halfway between `best` and `current`, entry by entry in the logarithm
/// (√(best·current)): the Fig. 2 loop's back-off after a run that failed or came out worse than
/// the best one.
fn back_off(best: &PlanWeights, current: &PlanWeights) -> PlanWeights {
    let mid = |a: &[f64], b: &[f64]| -> Vec<f64> {
        a.iter()
            .zip(b)
            .map(|(x, y)| {
                if *x > 0.0 && *y > 0.0 {
                    (x * y).sqrt()
                } else {
                    0.5 * (x + y)
                }
            })
            .collect()
    };
    // a time-varying R backs off sample by sample (towards the best run's constant R where it
    // had none)
    let r_profile = match (&best.r_profile, &current.r_profile) {
        (None, None) => None,
        (b, Some(c)) => Some(
            c.iter()
                .enumerate()
                .map(|(k, rc)| {
                    let rb = b.as_ref().map_or(&best.r, |p| &p[k.min(p.len() - 1)]);
                    mid(rb, rc)
                })
                .collect(),
        ),
        (Some(b), None) => Some(b.iter().map(|rb| mid(rb, &current.r)).collect()),
    };
    PlanWeights {
        q: mid(&best.q, &current.q),
        r: mid(&best.r, &current.r),
        s: mid(&best.s, &current.s),
        r_profile,
    }
}
