//! Studies over many planning runs, built from a problem's validated builders and run in parallel with rayon: the payload capacity (k-section of the payload mass), the trade-off and ablation runs of a plan, the trade-off front of the optimal re-planning, and the robustness of the controllers to model error.
//!
//! Every run of a study is an independent [`plan_prepared`] on a variant of one [`Problem`];
//! the runs go to rayon's global pool (its size follows `RAYON_NUM_THREADS`, default the
//! number of cores) and come back in the order they were listed, so a study's result does not
//! depend on the number of threads.

use crate::PlannerError;
use crate::adapt::s_update;
use crate::constraints::ConstraintKind;
use crate::controller::{PreparedSdreCache, from_spec, from_spec_shared};
use crate::desired::DesiredMotion;
use crate::file::{ControllerSpec, PenaltySpec, ReplanObjective, SdreGainSpec, TruthSpec};
use crate::plan::{
    Motions, PlanResult, Progress, plan, plan_prepared, prepare_motions, tracked_motion,
};
use crate::problem::Problem;
use crate::replan::{CorrectedTrajectory, ReplanProblem};
use crate::scp::{ScpSpec, ScpSummary, assess, scp_replan};
use crate::trajectory::PolynomialMove;
use rayon::prelude::*;

/// How a capacity search ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CapacityStatus {
    /// `capacity` feasible, `infeasible_at` infeasible, `infeasible_at − capacity ≤ tol`.
    Bracketed,
    /// The range maximum itself is feasible: the capacity is at least that.
    AtLeastRangeMax,
    /// The range minimum is infeasible: no capacity within the range.
    BelowRangeMin,
}

impl CapacityStatus {
    /// The label written to capacity.json / capacity.csv.
    pub fn label(self) -> &'static str {
        match self {
            CapacityStatus::Bracketed => "bracketed",
            CapacityStatus::AtLeastRangeMax => "at_least_range_max",
            CapacityStatus::BelowRangeMin => "below_range_min",
        }
    }
}

/// The mass family a capacity search varies, as printed and stored.
pub const CAPACITY_FAMILY: &str = "payload mass m with its rotational inertia scaled by m / m_file (inertia ∝ mass at fixed geometry: same centre of mass, same axes, uniform density)";

/// Settings of one capacity search.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CapacityOptions {
    /// Mass range `(lo, hi)` (kg, 0 < lo < hi).
    pub range: (f64, f64),
    /// Stop when the bracket is at most this wide (kg, > 0).
    pub tol: f64,
    /// Interior points evaluated per round (≥ 1), in parallel.
    pub points: usize,
    /// A uniform effort limit |u| ≤ L for every joint, or `None` for the problem's own limits.
    pub torque_limit: Option<f64>,
}

/// The result of one capacity search.
#[derive(Debug, Clone, PartialEq)]
pub struct CapacitySearch {
    /// The uniform torque limit (N·m), or `None` for the problem's own limits.
    pub torque_limit: Option<f64>,
    /// The largest mass evaluated feasible (kg), `None` when the range minimum is infeasible.
    pub capacity: Option<f64>,
    /// The smallest mass evaluated infeasible above `capacity` (kg), `None` when the range
    /// maximum is feasible.
    pub infeasible_at: Option<f64>,
    /// How the search ended.
    pub status: CapacityStatus,
    /// Number of planning runs.
    pub evaluations: usize,
    /// Number of k-section rounds.
    pub rounds: usize,
    /// How many rounds saw a feasible mass above an infeasible one (feasibility not monotone in
    /// mass there; the bracket is then the lowest infeasible point's).
    pub non_monotone_rounds: usize,
    /// Planning runs that failed outright (counted infeasible), with the mass and the reason.
    pub failures: Vec<(f64, String)>,
    /// The constraints violated by the returned plan at `infeasible_at` (what limits the
    /// capacity), e.g. `joint torque (upper limit) [4]`.
    pub limiting: Vec<String>,
}

/// One planning run's verdict.
#[derive(Debug, Clone)]
struct Verdict {
    feasible: bool,
    failure: Option<String>,
    violated: Vec<String>,
}

/// Feasibility of `pb` with payload mass `m` (and the uniform limit, if any); a planning run
/// that fails outright (e.g. divergence on the first run) counts as infeasible, with its
/// reason. A mass or limit the builders refuse is an error of the search.
fn verdict(pb: &Problem, m: f64, limit: Option<f64>) -> Result<Verdict, PlannerError> {
    let mut v = pb.with_payload_mass(m)?;
    if let Some(l) = limit {
        v = v.with_torque_limit(l)?;
    }
    Ok(match plan(&v, &mut |_| {}) {
        Ok(r) => Verdict {
            feasible: r.feasible,
            failure: None,
            violated: r
                .best_iteration()
                .report
                .violations()
                .map(|c| format!("{} [{}]", c.kind.label(), c.index + 1))
                .collect(),
        },
        Err(e) => Verdict {
            feasible: false,
            failure: Some(e.to_string()),
            violated: Vec::new(),
        },
    })
}

/// The largest payload mass (inertia ∝ mass, [`CAPACITY_FAMILY`]) for which the planning loop of
/// paper Fig. 2 returns a feasible plan, by k-section: the range ends first, then `points`
/// interior points per round evaluated in parallel; the bracket becomes [last feasible point
/// before the first infeasible one, that infeasible point] until it is at most `tol` wide
/// (assumes feasibility is monotone in mass; rounds where it is not are counted).
/// `progress(round, rounds_needed, lo, hi)` is called before each round and once at the end.
pub fn capacity(
    pb: &Problem,
    opts: &CapacityOptions,
    progress: &mut dyn FnMut(usize, usize, f64, f64),
) -> Result<CapacitySearch, PlannerError> {
    let (mut lo, mut hi) = opts.range;
    let k = opts.points;
    if !(lo.is_finite() && hi.is_finite() && lo > 0.0 && hi > lo) {
        return Err(PlannerError::InvalidArgument {
            name: "capacity mass range",
            reason: format!("{lo}..{hi} is not an increasing range of positive masses"),
        });
    }
    if !(opts.tol.is_finite() && opts.tol > 0.0) {
        return Err(PlannerError::InvalidArgument {
            name: "capacity tolerance",
            reason: format!("must be a finite number > 0 kg, got {}", opts.tol),
        });
    }
    if k == 0 {
        return Err(PlannerError::InvalidArgument {
            name: "capacity points per round",
            reason: "must be at least 1".into(),
        });
    }
    let limit = opts.torque_limit;
    let eval = |ms: &[f64]| -> Result<Vec<Verdict>, PlannerError> {
        ms.par_iter().map(|&m| verdict(pb, m, limit)).collect()
    };
    let mut s = CapacitySearch {
        torque_limit: limit,
        capacity: None,
        infeasible_at: None,
        status: CapacityStatus::Bracketed,
        evaluations: 2,
        rounds: 0,
        non_monotone_rounds: 0,
        failures: Vec::new(),
        limiting: Vec::new(),
    };
    let ends = eval(&[lo, hi])?;
    for (m, v) in [lo, hi].iter().zip(&ends) {
        if let Some(w) = &v.failure {
            s.failures.push((*m, w.clone()));
        }
    }
    let mut limiting = ends[1].violated.clone();
    if !ends[0].feasible {
        s.status = CapacityStatus::BelowRangeMin;
        s.infeasible_at = Some(lo);
        s.limiting = ends[0].violated.clone();
        return Ok(s);
    }
    if ends[1].feasible {
        s.status = CapacityStatus::AtLeastRangeMax;
        s.capacity = Some(hi);
        return Ok(s);
    }
    let rounds_needed = (((hi - lo) / opts.tol).ln() / ((k + 1) as f64).ln())
        .ceil()
        .max(0.0) as usize;
    while hi - lo > opts.tol {
        s.rounds += 1;
        progress(s.rounds, rounds_needed, lo, hi);
        let pts: Vec<f64> = (1..=k)
            .map(|i| lo + (hi - lo) * i as f64 / (k + 1) as f64)
            .collect();
        let res = eval(&pts)?;
        s.evaluations += k;
        for (m, v) in pts.iter().zip(&res) {
            if let Some(w) = &v.failure {
                s.failures.push((*m, w.clone()));
            }
        }
        match res.iter().position(|v| !v.feasible) {
            None => lo = pts[k - 1],
            Some(j) => {
                if res[j..].iter().any(|v| v.feasible) {
                    s.non_monotone_rounds += 1;
                }
                hi = pts[j];
                limiting.clone_from(&res[j].violated);
                if j > 0 {
                    lo = pts[j - 1];
                }
            }
        }
    }
    progress(s.rounds, s.rounds, lo, hi);
    s.capacity = Some(lo);
    s.infeasible_at = Some(hi);
    s.limiting = limiting;
    Ok(s)
}

/// Which table a study run belongs to.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RunGroup {
    /// The trade-off between torque/energy and tracking (tolerance fraction, R scaled).
    Tradeoff,
    /// One element of the method switched off or replaced.
    Ablation,
}

/// One run of a study: a variant of the problem and the motions it tracks.
#[derive(Debug, Clone)]
pub struct StudyRun<'a> {
    /// What the run varies (report label).
    pub label: String,
    /// Trade-off or ablation.
    pub group: RunGroup,
    /// The variant.
    pub problem: Problem,
    /// Prepared motions to track, or `None` to prepare them (the re-planning) inside the run.
    pub motions: Option<&'a Motions>,
}

/// A study run's outcome.
#[derive(Debug)]
pub struct StudyResult {
    /// The run's label.
    pub label: String,
    /// Its group.
    pub group: RunGroup,
    /// The plan, or the error that stopped it.
    pub result: Result<PlanResult, PlannerError>,
}

/// The trade-off and ablation runs of a plan of `pb` (`main` is its result, on `motions`),
/// each run with one iteration of the Fig. 2 loop:
/// - trade-off: no re-planning (the desired path tracked); R × 10 and R × 100 on the re-planned
///   path (the tolerance is varied by [`front`]);
/// - ablations on the re-planned path: costate feed-forward off; the deviation penalty
///   (u − u_des)ᵀR(u − u_des) instead of uᵀRu; the Taylor SDRE of order 1 (eq. 24) instead of
///   the exact one (SDRE controllers only); the base term S on by eq. 29 from the main plan's
///   base-rate margins ([`s_update`]); the computed-torque PD baseline on the re-planned and on
///   the desired path.
pub fn tradeoff_and_ablations<'a>(
    pb: &Problem,
    main: &PlanResult,
    motions: &'a Motions,
    no_replan: &'a Motions,
) -> Result<Vec<StudyRun<'a>>, PlannerError> {
    let one = pb.with_max_iterations(1)?;
    let mut runs = Vec::new();
    let mut push = |label: String, group, problem, motions| {
        runs.push(StudyRun {
            label,
            group,
            problem,
            motions,
        })
    };
    push(
        "no re-planning (desired path tracked)".into(),
        RunGroup::Tradeoff,
        one.without_replan(),
        Some(no_replan),
    );
    for scale in [10.0, 100.0] {
        push(
            format!("R × {scale} (re-planned path)"),
            RunGroup::Tradeoff,
            one.with_r_scaled(scale)?,
            Some(motions),
        );
    }
    if let ControllerSpec::Sdre {
        gain,
        feedforward,
        penalty,
        gain_update_period,
    } = *pb.controller()
    {
        let sdre = |gain, feedforward, penalty| ControllerSpec::Sdre {
            gain,
            feedforward,
            penalty,
            gain_update_period,
        };
        push(
            "costate feed-forward off".into(),
            RunGroup::Ablation,
            one.with_controller(sdre(gain, false, penalty))?,
            Some(motions),
        );
        push(
            "penalty Deviation (u − u_des)ᵀR(u − u_des) instead of uᵀRu".into(),
            RunGroup::Ablation,
            one.with_controller(sdre(gain, feedforward, PenaltySpec::Deviation))?,
            Some(motions),
        );
        push(
            "Taylor SDRE order 1 (eq. 24) instead of exact".into(),
            RunGroup::Ablation,
            one.with_controller(sdre(SdreGainSpec::Taylor(1), feedforward, penalty))?,
            Some(motions),
        );
    }
    let w = pb.weights();
    let s = s_update(
        &w.initial.s,
        &main.best_run,
        pb.limits(),
        w.xi_s,
        &w.adaptation,
    );
    let mut with_s = w.initial.clone();
    with_s.s.clone_from(&s);
    push(
        format!(
            "base term S on (eq. 29 from the main plan's margins: S = {:.2e}, {:.2e}, {:.2e}; the scenario has S = {:.2e}, {:.2e}, {:.2e})",
            s[3], s[4], s[5], w.initial.s[3], w.initial.s[4], w.initial.s[5]
        ),
        RunGroup::Ablation,
        one.with_initial_weights(with_s)?,
        Some(motions),
    );
    let baseline = one.with_controller(ControllerSpec::ComputedTorquePd {
        natural_frequency: 1.0,
        damping_ratio: 1.0,
    })?;
    push(
        "baseline computed-torque PD (ω = 1 rad/s, ζ = 1) on the re-planned path, not the paper's method".into(),
        RunGroup::Ablation,
        baseline.clone(),
        Some(motions),
    );
    push(
        "baseline computed-torque PD on the desired path".into(),
        RunGroup::Ablation,
        baseline.without_replan(),
        Some(no_replan),
    );
    Ok(runs)
}

/// Runs every study run in parallel (rayon) and returns the outcomes in list order.
/// `progress(label, event)` receives each run's stage and iteration events (the per-sample
/// `Progress::Step` events are not forwarded: several runs share the terminal). The runs share
/// one [`PreparedSdreCache`]: runs whose SDRE controller prepares the same inputs (model,
/// settings, weights, path — e.g. the robustness study's perturbations of the truth) do the
/// costate sweep once, with results identical to separate preparations.
pub fn run_study(
    runs: &[StudyRun<'_>],
    progress: &(dyn Fn(&str, Progress) + Sync),
) -> Vec<StudyResult> {
    let cache = std::sync::Arc::new(PreparedSdreCache::new());
    runs.par_iter()
        .map(|r| {
            let mut pr = |p: Progress| {
                if !matches!(p, Progress::Step { .. }) {
                    progress(&r.label, p)
                }
            };
            let result = (|| {
                let prepared;
                let m = match r.motions {
                    Some(m) => m,
                    None => {
                        prepared = prepare_motions(&r.problem, &mut pr)?;
                        &prepared
                    }
                };
                let mut c = from_spec_shared(r.problem.model(), r.problem.controller(), &cache)?;
                plan_prepared(&r.problem, c.as_mut(), m, &mut pr)
            })();
            StudyResult {
                label: r.label.clone(),
                group: r.group,
                result,
            }
        })
        .collect()
}

/// The tolerance fractions of the trade-off front ([`front`]): 0.1, 0.2, …, 1.0.
pub const FRONT_FRACTIONS: [f64; 10] = [0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9, 1.0];

/// One point of the trade-off front: the plan optimal for `objective` within
/// `tolerance_fraction` of the end-effector tolerances, and its closed-loop run.
#[derive(Debug)]
pub struct FrontRun {
    /// What the re-planning minimized.
    pub objective: ReplanObjective,
    /// The fraction of the eq. 28 tolerances the re-planned path was held to.
    pub tolerance_fraction: f64,
    /// The re-planning that gave the point's path (for a kept point, the one it was kept from).
    pub replan: ScpSummary,
    /// The SCP from the previous point's plan ended with a worse objective than that plan (which
    /// is feasible here too, its tolerance being tighter), so that plan was kept.
    pub kept_previous: bool,
    /// The path tracked by the scenario's controller (one iteration of the Fig. 2 loop), or the
    /// error that stopped it.
    pub result: Result<PlanResult, PlannerError>,
}

/// The trade-off front of a re-planning problem: for each objective (least peak torque, least
/// energy of eq. 31) and each fraction of `fractions` (sorted ascending), the SCP re-planning
/// (`crate::scp`, the scenario's `replan` settings otherwise) warm-started from the previous,
/// tighter fraction's plan, which is feasible for the looser one too: the re-planned path's
/// objective is non-increasing along the front (an SCP that ends worse than its start keeps the
/// start, marked [`FrontRun::kept_previous`]). Each plan is then tracked by the scenario's
/// controller in the closed loop (one iteration of the Fig. 2 loop, like the trade-off runs).
/// The two objectives' chains run in parallel, and each plan's tracking run is spawned as soon
/// as the plan is there (a rayon scope: a core whose chain is done goes on with tracking runs);
/// the result is in the order peak then energy, each by ascending fraction, whatever the number
/// of threads.
/// Errors: a problem without a `replan` section or not a joint polynomial, invalid fractions,
/// and the re-planning's errors; a tracking run's error is kept in its point.
pub fn front(
    pb: &Problem,
    desired: &DesiredMotion,
    fractions: &[f64],
    progress: &(dyn Fn(&str, Progress) + Sync),
) -> Result<Vec<FrontRun>, PlannerError> {
    let spec = pb.replan().ok_or_else(|| PlannerError::InvalidArgument {
        name: "front",
        reason: "the scenario has no `replan` section to take the re-planning settings from: \
                 add one, e.g. `replan: Some((dt: 0.5, dt_check: 0.05))` with grid steps suited \
                 to the move's duration (docs/reproduction.md, \"Re-planning\")"
            .into(),
    })?;
    let rp = ReplanProblem::from_problem(pb).ok_or_else(|| PlannerError::InvalidArgument {
        name: "front",
        reason: "re-planning is built for joint-polynomial motions only".into(),
    })?;
    let mut fr = fractions.to_vec();
    if fr.iter().any(|f| !(*f > 0.0 && *f <= 1.0)) || fr.is_empty() {
        return Err(PlannerError::InvalidArgument {
            name: "front fractions",
            reason: format!("must be a non-empty list in (0, 1], got {fractions:?}"),
        });
    }
    fr.sort_by(f64::total_cmp);
    fr.dedup();
    let dt = pb.grid().dt;
    let objectives = [ReplanObjective::Peak, ReplanObjective::Energy];
    let one = pb.with_max_iterations(1)?;
    let nf = fr.len();
    // one slot per (objective, fraction), in that order; a chain's error in its own slot
    let slots: Vec<std::sync::Mutex<Option<FrontRun>>> = (0..objectives.len() * nf)
        .map(|_| std::sync::Mutex::new(None))
        .collect();
    let chain_errors: Vec<std::sync::Mutex<Option<PlannerError>>> = objectives
        .iter()
        .map(|_| std::sync::Mutex::new(None))
        .collect();
    // The chains (one per objective, warm-started along the fractions) run side by side; each
    // plan's tracked run is spawned as soon as the plan is there, so that a core that finishes
    // its chain first goes on with the tracked runs.
    rayon::scope(|scope| {
        for (oi, &objective) in objectives.iter().enumerate() {
            let (slots, chain_errors, fr, rp, one) = (&slots, &chain_errors, &fr, &rp, &one);
            scope.spawn(move |scope| {
                let name = front_label(objective);
                let mut last: Option<(CorrectedTrajectory<PolynomialMove>, ScpSummary)> = None;
                for (fi, &f) in fr.iter().enumerate() {
                    let planned = (|| {
                        let start = last.as_ref().map(|p| p.1.coeffs.clone());
                        let sp = ScpSpec {
                            objective,
                            tolerance_fraction: f,
                            ..ScpSpec::from_replan(spec)
                        };
                        let (traj, s) =
                            scp_replan(rp, &sp, pb.limits(), dt, start.as_deref(), &mut |_| {})?;
                        // judged at this (looser) fraction, the previous plan may be better still
                        let previous = match &last {
                            Some(prev) if s.result.objective > prev.1.result.objective => {
                                let a = assess(rp, &sp, pb.limits(), &prev.1.coeffs, dt)?;
                                (a.feasible && a.objective <= s.result.objective).then(|| {
                                    let mut kept = prev.1.clone();
                                    kept.result = a;
                                    (prev.0.clone(), kept)
                                })
                            }
                            _ => None,
                        };
                        let kept = previous.is_some();
                        let (traj, s) = previous.unwrap_or((traj, s));
                        Ok::<_, PlannerError>((traj, s, kept))
                    })();
                    let (traj, s, kept) = match planned {
                        Ok(p) => p,
                        Err(e) => {
                            *lock(&chain_errors[oi]) = Some(e);
                            return;
                        }
                    };
                    progress(
                        &format!("front {name} {f}"),
                        Progress::Stage(format!(
                            "re-planned: peak ratio {:.4}, energy ratio {:.4}, feasible {}{}, {:.2} s",
                            s.result.torque_ratio,
                            s.result.energy_ratio,
                            s.result.feasible,
                            if kept { " (the tighter plan kept)" } else { "" },
                            s.wall_time_s
                        )),
                    );
                    last = Some((traj.clone(), s.clone()));
                    let slot = &slots[oi * nf + fi];
                    scope.spawn(move |_| {
                        let label = format!("front {name} {f}");
                        let mut pr = |p: Progress| {
                            if !matches!(p, Progress::Step { .. }) {
                                progress(&label, p)
                            }
                        };
                        let result = (|| {
                            let motions = Motions {
                                desired: desired.clone(),
                                ik: None,
                                replanned: Some((tracked_motion(pb, &traj, desired)?, s.clone())),
                            };
                            let mut c = from_spec(one.model(), one.controller())?;
                            plan_prepared(one, c.as_mut(), &motions, &mut pr)
                        })();
                        *lock(slot) = Some(FrontRun {
                            objective,
                            tolerance_fraction: f,
                            replan: s,
                            kept_previous: kept,
                            result,
                        });
                    });
                }
            });
        }
    });
    for e in chain_errors {
        if let Some(e) = e.into_inner().unwrap_or_else(|p| p.into_inner()) {
            return Err(e);
        }
    }
    Ok(slots
        .into_iter()
        .filter_map(|s| s.into_inner().unwrap_or_else(|p| p.into_inner()))
        .collect())
}

/// A mutex's guard, also after a panic in another holder (the data are whole values written
/// in one assignment).
fn lock<T>(m: &std::sync::Mutex<T>) -> std::sync::MutexGuard<'_, T> {
    m.lock().unwrap_or_else(|p| p.into_inner())
}

/// `"peak"`, `"energy"` or `"mix"`: the objective's name in the front's tables and JSON.
pub fn front_label(o: ReplanObjective) -> &'static str {
    match o {
        ReplanObjective::Peak => "peak",
        ReplanObjective::Energy => "energy",
        ReplanObjective::Mix { .. } => "mix",
    }
}

/// One model error of the robustness study ([`robustness`]): a label and the truth section.
#[derive(Debug, Clone, PartialEq)]
pub struct Perturbation {
    /// Report label, e.g. "payload mass +20 %".
    pub label: String,
    /// How the truth differs from the controller's model.
    pub truth: TruthSpec,
}

/// The controllers the robustness study compares on the same path.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RobustnessController {
    /// The scenario's SDRE law with the exact pointwise gain (eq. 15).
    SdreExact,
    /// The same law with the Taylor-series gain of order 1 (eq. 24).
    SdreTaylor1,
    /// The computed-torque PD baseline, ω = 1 rad/s, ζ = 1.
    ComputedTorquePd,
    /// The path's inverse-dynamics torque open loop.
    OpenLoop,
    /// [`RobustnessController::SdreExact`] with the end-effector outer loop
    /// (`crate::closed_loop::LoopOptions::ee_feedback_gain` = [`ROBUSTNESS_EE_FEEDBACK_GAIN`]).
    SdreExactEeFeedback,
    /// [`RobustnessController::ComputedTorquePd`] with the same outer loop.
    ComputedTorquePdEeFeedback,
}

/// Gain (1/s) of the end-effector outer loop in the robustness study's "+ EE feedback" runs.
/// Measured on the paper case (SDRE exact, re-planned path): K = 1 left 0.0209 / 0.0189 m at
/// payload mass −20 / +20 %, K = 3 left 0.0197 / 0.0167 m.
pub const ROBUSTNESS_EE_FEEDBACK_GAIN: f64 = 3.0;

impl RobustnessController {
    /// Every controller, in report order.
    pub const ALL: [RobustnessController; 6] = [
        RobustnessController::SdreExact,
        RobustnessController::SdreTaylor1,
        RobustnessController::ComputedTorquePd,
        RobustnessController::OpenLoop,
        RobustnessController::SdreExactEeFeedback,
        RobustnessController::ComputedTorquePdEeFeedback,
    ];

    /// The end-effector outer loop's gain of this variant (`None`: joint-space tracking only).
    pub fn ee_feedback_gain(self) -> Option<f64> {
        match self {
            RobustnessController::SdreExactEeFeedback
            | RobustnessController::ComputedTorquePdEeFeedback => Some(ROBUSTNESS_EE_FEEDBACK_GAIN),
            _ => None,
        }
    }

    /// The name in tables and JSON.
    pub fn label(self) -> &'static str {
        match self {
            RobustnessController::SdreExact => "sdre-exact",
            RobustnessController::SdreTaylor1 => "sdre-taylor-1",
            RobustnessController::ComputedTorquePd => "computed-torque-pd",
            RobustnessController::OpenLoop => "open-loop",
            RobustnessController::SdreExactEeFeedback => "sdre-exact+ee-feedback",
            RobustnessController::ComputedTorquePdEeFeedback => "computed-torque-pd+ee-feedback",
        }
    }

    /// The controller as a scenario would write it: the SDRE ones keep the scenario's SDRE
    /// options (feed-forward, penalty, gain hold; the paper's — on, uᵀRu, 1 — when the scenario's
    /// controller is not an SDRE).
    pub fn spec(self, scenario: &ControllerSpec) -> ControllerSpec {
        let (feedforward, penalty, gain_update_period) = match *scenario {
            ControllerSpec::Sdre {
                feedforward,
                penalty,
                gain_update_period,
                ..
            } => (feedforward, penalty, gain_update_period),
            _ => (true, PenaltySpec::Total, 1),
        };
        let sdre = |gain| ControllerSpec::Sdre {
            gain,
            feedforward,
            penalty,
            gain_update_period,
        };
        match self {
            RobustnessController::SdreExact | RobustnessController::SdreExactEeFeedback => {
                sdre(SdreGainSpec::Exact)
            }
            RobustnessController::SdreTaylor1 => sdre(SdreGainSpec::Taylor(1)),
            RobustnessController::ComputedTorquePd
            | RobustnessController::ComputedTorquePdEeFeedback => {
                ControllerSpec::ComputedTorquePd {
                    natural_frequency: 1.0,
                    damping_ratio: 1.0,
                }
            }
            RobustnessController::OpenLoop => ControllerSpec::OpenLoop,
        }
    }
}

/// Relative payload mass errors of [`standard_perturbations`] (the inertia scales with the mass).
pub const ROBUSTNESS_MASS_ERRORS: [f64; 6] = [-0.3, -0.2, -0.1, 0.1, 0.2, 0.3];
/// Payload centre-of-mass offsets of [`standard_perturbations`] (m, along the attach frame's x).
pub const ROBUSTNESS_COM_OFFSETS: [f64; 2] = [0.1, 0.3];

/// The model errors the reproduction's robustness study runs, sized from the problem so that
/// they mean the same on any robot:
/// - nominal (the truth is the model);
/// - payload mass errors [`ROBUSTNESS_MASS_ERRORS`], inertia scaled alike (same shape);
/// - payload centre-of-mass offsets [`ROBUSTNESS_COM_OFFSETS`] along the attach frame's x axis;
/// - viscous joint friction b_i = 0.1 · u_max,i / max_t |q̇_des,i(t)|: 10 % of the torque limit
///   at the joint's peak desired rate;
/// - seeded noise: torque σ = 1 % of the torque limit per step, joint position σ = 0.001° and
///   rate σ = 0.001°/s (m and m/s for a prismatic joint).
///
/// The payload rows are left out when the scenario has no payload.
pub fn standard_perturbations(pb: &Problem, desired: &DesiredMotion) -> Vec<Perturbation> {
    let mut out = vec![Perturbation {
        label: "nominal".into(),
        truth: TruthSpec::default(),
    }];
    if pb.payload().is_some() {
        for e in ROBUSTNESS_MASS_ERRORS {
            out.push(Perturbation {
                label: format!("payload mass {:+.0} %", 100.0 * e),
                truth: TruthSpec {
                    payload_mass_scale: 1.0 + e,
                    ..TruthSpec::default()
                },
            });
        }
        for d in ROBUSTNESS_COM_OFFSETS {
            out.push(Perturbation {
                label: format!("payload CoM offset {d} m"),
                truth: TruthSpec {
                    payload_com_offset_m: (d, 0.0, 0.0),
                    ..TruthSpec::default()
                },
            });
        }
    }
    let lim = pb.limits();
    let n = pb.model().nq();
    let friction = (0..n)
        .map(|i| {
            let peak = desired
                .qd
                .iter()
                .fold(0.0f64, |m, v| m.max(v[i].abs()))
                .max(1e-6);
            0.1 * lim.u_max[i].abs().max(lim.u_min[i].abs()) / peak
        })
        .collect();
    out.push(Perturbation {
        label: "viscous joint friction (10 % of the torque limit at peak rate)".into(),
        truth: TruthSpec {
            joint_viscous_friction: friction,
            ..TruthSpec::default()
        },
    });
    out.push(Perturbation {
        label: "torque noise 1 % of the limit, joint sensor noise 0.001° and 0.001°/s".into(),
        truth: TruthSpec {
            torque_noise_std: (0..n)
                .map(|i| 0.01 * lim.u_max[i].abs().max(lim.u_min[i].abs()))
                .collect(),
            joint_position_noise_std_deg: vec![1e-3],
            joint_rate_noise_std_deg_s: vec![1e-3],
            seed: 1,
            ..TruthSpec::default()
        },
    });
    out
}

/// One run of the robustness study.
#[derive(Debug)]
pub struct RobustnessRun {
    /// The perturbation's label.
    pub perturbation: String,
    /// The controller.
    pub controller: RobustnessController,
    /// The run (one iteration, the main plan's weights), or the error that stopped it.
    pub result: Result<PlanResult, PlannerError>,
}

impl RobustnessRun {
    /// True when the run ended and its end-effector errors stayed within the eq. 28 tolerances
    /// at every sample.
    pub fn within_tolerance(&self) -> bool {
        self.result.as_ref().is_ok_and(|r| {
            [ConstraintKind::EePosition, ConstraintKind::EeOrientation]
                .iter()
                .all(|&k| {
                    r.best_iteration()
                        .report
                        .get(k, 0)
                        .is_some_and(|c| c.satisfied())
                })
        })
    }
}

/// Robustness to model error: every controller of `controllers` tracks the same path (the
/// re-planned one of `motions` when present) with the main plan's weights (`main`'s returned
/// iteration), once per perturbation, the truth simulator carrying the perturbation
/// ([`Problem::with_truth`]); one iteration each, in parallel (rayon), results in the order
/// perturbation then controller.
pub fn robustness(
    pb: &Problem,
    main: &PlanResult,
    motions: &Motions,
    perturbations: &[Perturbation],
    controllers: &[RobustnessController],
    progress: &(dyn Fn(&str, Progress) + Sync),
) -> Result<Vec<RobustnessRun>, PlannerError> {
    let one = pb
        .with_max_iterations(1)?
        .with_initial_weights(main.best_iteration().weights.clone())?;
    let mut runs = Vec::new();
    let mut meta = Vec::new();
    for p in perturbations {
        let truth = one.with_truth(Some(&p.truth))?;
        for &c in controllers {
            runs.push(StudyRun {
                label: format!("robustness: {}, {}", p.label, c.label()),
                group: RunGroup::Ablation,
                problem: truth
                    .with_controller(c.spec(pb.controller()))?
                    .with_ee_feedback(c.ee_feedback_gain())?,
                motions: Some(motions),
            });
            meta.push((p.label.clone(), c));
        }
    }
    Ok(run_study(&runs, progress)
        .into_iter()
        .zip(meta)
        .map(|(r, (perturbation, controller))| RobustnessRun {
            perturbation,
            controller,
            result: r.result,
        })
        .collect())
}

/// The R scale factors of the paper-method-alone sweep ([`paper_method_alone`]): the scenario's
/// initial R and ξ_R times each.
pub const PAPER_METHOD_R_SCALES: [f64; 5] = [1.0, 10.0, 100.0, 1e3, 1e4];

/// The smoothing window of eq. 30's R(t) in the paper-method-alone runs, as a fraction of the
/// motion's horizon (30 s of the paper's 120 s). Measured on the paper case at R, ξ_R × 1000:
/// windows of 5 s and 12 s let the torque peak move to where the previous run's R was low, and
/// the iterations' peak torque swung between 0.79 and 1.73 of the desired path's without a
/// feasible run in six; with 30 s the peak rose steadily (0.76, 0.76, 0.86, 0.88, 0.94) and the
/// fifth run was feasible.
pub const PAPER_METHOD_WINDOW_FRACTION: f64 = 0.25;

/// The Fig. 2 loop's iteration budget in the paper-method-alone runs (at least; the scenario's
/// when larger).
pub const PAPER_METHOD_MIN_ITERATIONS: usize = 6;

/// One run of the paper's method alone: the initial R scale and the Fig. 2 loop's result.
#[derive(Debug)]
pub struct PaperMethodRun {
    /// The factor on the scenario's initial R.
    pub r_scale: f64,
    /// The planning loop's result, or the error that stopped it.
    pub result: Result<PlanResult, PlannerError>,
}

/// The paper's own method measured alone: the Fig. 2 loop with eq. 29 (S) and eq. 30 (R) on the
/// desired path as it is (no re-planning; `no_replan` are its motions), eq. 30 giving a
/// time-varying R(t) from the previous iteration's torque profile
/// ([`crate::adapt::r_profile_update`], window [`PAPER_METHOD_WINDOW_FRACTION`] of the horizon),
/// with the scenario's controller, at each initial R and ξ_R of `r_scales` × the scenario's
/// (both scaled, so that eq. 30's R stays on the scale the run starts from), with at least [`PAPER_METHOD_MIN_ITERATIONS`] iterations. In parallel (rayon), results in list order.
pub fn paper_method_alone(
    pb: &Problem,
    no_replan: &Motions,
    r_scales: &[f64],
    progress: &(dyn Fn(&str, Progress) + Sync),
) -> Result<Vec<PaperMethodRun>, PlannerError> {
    let base = pb
        .without_replan()
        .with_max_iterations(pb.max_iterations().max(PAPER_METHOD_MIN_ITERATIONS))?
        .with_time_varying_r(Some(PAPER_METHOD_WINDOW_FRACTION * pb.grid().horizon))?;
    let mut runs = Vec::new();
    for &scale in r_scales {
        runs.push(StudyRun {
            label: format!("paper method alone, R × {scale}"),
            group: RunGroup::Tradeoff,
            problem: base
                .with_r_scaled(scale)?
                .with_xi_r(scale * pb.weights().xi_r)?,
            motions: Some(no_replan),
        });
    }
    Ok(run_study(&runs, progress)
        .into_iter()
        .zip(r_scales)
        .map(|(r, &r_scale)| PaperMethodRun {
            r_scale,
            result: r.result,
        })
        .collect())
}
