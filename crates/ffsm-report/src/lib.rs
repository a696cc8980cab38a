//! The report of an ffsm planning run: `report.md` (with a table beside published figures when the caller gives them, as the reproduction does), `summary.json` (conventions.md keys), the trajectory and torque CSVs (`ffsm simulate` layouts), and SVG plots matching the paper's Figs. 4-9; every file is written under a temporary name and renamed only when all are written.
//!
//! The crate used alone: plan a scenario with ffsm-planner, write its report, read summary.json
//! back (keys of docs/conventions.md):
//!
//! ```
//! use ffsm_planner::{Problem, plan};
//! use ffsm_report::{ReportInput, write_report};
//!
//! let file = concat!(env!("CARGO_MANIFEST_DIR"), "/../ffsm-planner/tests/data/planar2.ron");
//! let pb = Problem::from_ron_file(file)?;
//! let res = plan(&pb, &mut |_| {})?;
//! let dir = std::env::temp_dir().join(format!("ffsm-report-doc-{}", std::process::id()));
//! let input = ReportInput::new(&pb, &res);
//! let files = write_report(&dir, &input)?;
//! assert!(files.iter().any(|f| f.ends_with("report.md")));
//! let summary: serde_json::Value =
//!     serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json"))?)?;
//! assert_eq!(summary["constraints_satisfied"], res.feasible);
//! assert_eq!(summary["trajectory_csv"], ffsm_report::TRAJECTORY_CSV);
//! std::fs::remove_dir_all(&dir)?;
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

pub mod animation;
pub mod csv;
pub mod paper_method;
pub mod robustness;
pub mod svg;

pub use paper_method::{PaperMethod, PaperMethodRow};
pub use robustness::{ROBUSTNESS_SVG, Robustness, RobustnessRow};

use ffsm_planner::{ConstraintKind, PlanResult, Problem};
use serde_json::json;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use svg::{LinePlot, Series};

/// Errors of report writing.
#[derive(Debug, thiserror::Error)]
pub enum ReportError {
    /// A file could not be written or renamed.
    #[error("cannot write `{}`: {error}", path.display())]
    Io {
        /// The path.
        path: PathBuf,
        /// The OS error.
        error: std::io::Error,
    },
    /// The animation page could not be made from the run.
    #[error(transparent)]
    Animation(#[from] animation::AnimationError),
}

/// A published result to put beside this run's (the reproduction's "Paper vs this run" table);
/// a plan of a user's own scenario has none. The values are the caller's (`cargo xtask
/// reproduce` passes the paper's Section 5 figures).
#[derive(Debug, Clone, PartialEq)]
pub struct PaperFigures {
    /// Where the figures come from, e.g. "paper (Section 5)".
    pub source: String,
    /// Peak joint torque along the desired path (N·m).
    pub max_torque_desired: f64,
    /// Peak joint torque along the actual optimal path (N·m).
    pub max_torque_actual: f64,
    /// E_actual / E_desired (eq. 31).
    pub energy_ratio: f64,
    /// Max end-effector position error (m).
    pub max_ee_position_error: f64,
    /// Max end-effector orientation error (deg).
    pub max_ee_orientation_error_deg: f64,
    /// Final end-effector error [x, y, z (m), α, β, γ (deg)].
    pub final_ee_error: [f64; 6],
    /// Base angular-rate limit (deg/s), reported as satisfied.
    pub base_rate_limit_deg_s: f64,
    /// max |q̇(t_f)| (deg/s).
    pub final_max_joint_rate_deg_s: f64,
    /// A sentence on how the compared runs differ (shown under the table).
    pub caveat: String,
}

/// One point of a trade-off study (e.g. R scaled), from a real run.
#[derive(Debug, Clone)]
pub struct TradeoffPoint {
    /// What was varied, e.g. "R × 10".
    pub label: String,
    /// Peak torque ratio actual / desired.
    pub torque_ratio: f64,
    /// Energy ratio actual / desired (eq. 31).
    pub energy_ratio: f64,
    /// Max EE position error (m).
    pub max_ee_position_error: f64,
    /// Max EE orientation error (deg).
    pub max_ee_orientation_error_deg: f64,
    /// Max base angular rate (deg/s).
    pub max_base_rate_deg_s: f64,
    /// All constraints satisfied.
    pub feasible: bool,
}

impl TradeoffPoint {
    /// The point of a finished plan: the returned iteration's ratios and worst values.
    pub fn from_plan(label: String, r: &PlanResult) -> TradeoffPoint {
        let m = &r.best_iteration().metrics;
        TradeoffPoint {
            label,
            torque_ratio: m.max_torque_actual / m.max_torque_desired,
            energy_ratio: m.energy_actual / m.energy_desired,
            max_ee_position_error: m.max_ee_position_error,
            max_ee_orientation_error_deg: m.max_ee_orientation_error_deg,
            max_base_rate_deg_s: m.max_base_angular_rate_deg_s,
            feasible: r.feasible,
        }
    }
}

/// One point of the trade-off front ([`ffsm_planner::study::front`]): the re-planned path's
/// ratios (inverse dynamics, before tracking) and its closed-loop run's.
#[derive(Debug, Clone)]
pub struct FrontPoint {
    /// `"peak"` or `"energy"`: what the re-planning minimized.
    pub objective: &'static str,
    /// The fraction of the eq. 28 tolerances the re-planned path was held to.
    pub tolerance_fraction: f64,
    /// Peak |τ| of the re-planned path / the desired path's (before tracking).
    pub planned_torque_ratio: f64,
    /// E of the re-planned path / the desired path's (before tracking).
    pub planned_energy_ratio: f64,
    /// The re-planned path met every constraint within the fraction.
    pub planned_feasible: bool,
    /// The tighter fraction's plan was kept ([`ffsm_planner::study::FrontRun::kept_previous`]).
    pub kept_previous: bool,
    /// Wall time of the re-planning (s).
    pub replan_wall_time_s: f64,
    /// The tracked run (label: objective and fraction).
    pub tracked: TradeoffPoint,
}

/// The trade-off front of a report: its points and the wall time of the whole front.
#[derive(Debug, Clone, Default)]
pub struct Front {
    /// The points, in the order of [`ffsm_planner::study::front`].
    pub points: Vec<FrontPoint>,
    /// Wall time of the front, re-plannings and tracked runs (s).
    pub wall_time_s: f64,
}

impl FrontPoint {
    /// The points of a front's runs, in order, and one line per run that failed (no numbers).
    pub fn from_runs(runs: &[ffsm_planner::study::FrontRun]) -> (Vec<FrontPoint>, Vec<String>) {
        let (mut points, mut failed) = (Vec::new(), Vec::new());
        for r in runs {
            let objective = ffsm_planner::study::front_label(r.objective);
            let label = format!(
                "{objective}-optimal within {} × tolerance",
                r.tolerance_fraction
            );
            match &r.result {
                Ok(plan) => points.push(FrontPoint {
                    objective,
                    tolerance_fraction: r.tolerance_fraction,
                    planned_torque_ratio: r.replan.result.torque_ratio,
                    planned_energy_ratio: r.replan.result.energy_ratio,
                    planned_feasible: r.replan.result.feasible,
                    kept_previous: r.kept_previous,
                    replan_wall_time_s: r.replan.wall_time_s,
                    tracked: TradeoffPoint::from_plan(label, plan),
                }),
                Err(e) => failed.push(format!("front run `{label}` failed (no numbers): {e}")),
            }
        }
        (points, failed)
    }
}

/// The trade-off and ablation tables of a study ([`ffsm_planner::study::run_study`]): one row per
/// finished run, in list order; a run that failed is a note with its error, not a row.
#[derive(Debug, Clone, Default)]
pub struct StudyTables {
    /// Trade-off rows.
    pub tradeoff: Vec<TradeoffPoint>,
    /// Ablation rows.
    pub ablations: Vec<TradeoffPoint>,
    /// One line per failed run.
    pub failed: Vec<String>,
}

impl StudyTables {
    /// Sorts study results into the two tables.
    pub fn from_results(results: Vec<ffsm_planner::study::StudyResult>) -> StudyTables {
        let mut t = StudyTables::default();
        for r in results {
            match r.result {
                Ok(plan) => {
                    let point = TradeoffPoint::from_plan(r.label, &plan);
                    match r.group {
                        ffsm_planner::study::RunGroup::Tradeoff => t.tradeoff.push(point),
                        ffsm_planner::study::RunGroup::Ablation => t.ablations.push(point),
                    }
                }
                Err(e) => t
                    .failed
                    .push(format!("run `{}` failed (no numbers): {e}", r.label)),
            }
        }
        t
    }
}

/// Everything the report needs.
pub struct ReportInput<'a> {
    /// The planning problem.
    pub problem: &'a Problem,
    /// Published figures to compare with (the reproduction's table), or `None`.
    pub paper: Option<&'a PaperFigures>,
    /// The planning result.
    pub plan: &'a PlanResult,
    /// Wall time of the whole run (s).
    pub wall_time_s: f64,
    /// Capabilities not built / not run, stated in the report.
    pub not_built: Vec<String>,
    /// Optional trade-off study.
    pub tradeoff: Vec<TradeoffPoint>,
    /// Ablations (same columns as the trade-off table), each a separate run.
    pub ablations: Vec<TradeoffPoint>,
    /// The trade-off front of the optimal re-planning (no points when not run).
    pub front: Front,
    /// The robustness study under model error (no rows when not run).
    pub robustness: Robustness,
    /// The paper's method measured alone (no rows when not run).
    pub paper_method: PaperMethod,
    /// Extra notes (one line each).
    pub notes: Vec<String>,
}

impl<'a> ReportInput<'a> {
    /// The report of `plan` alone: no published figures, no studies, no notes, wall time 0;
    /// callers set what they have with struct update syntax,
    /// `ReportInput { wall_time_s, notes, ..ReportInput::new(&pb, &res) }`.
    pub fn new(problem: &'a Problem, plan: &'a PlanResult) -> Self {
        ReportInput {
            problem,
            paper: None,
            plan,
            wall_time_s: 0.0,
            not_built: Vec::new(),
            tradeoff: Vec::new(),
            ablations: Vec::new(),
            front: Front::default(),
            robustness: Robustness::default(),
            paper_method: PaperMethod::default(),
            notes: Vec::new(),
        }
    }
}

/// File names inside the output directory.
pub const TRAJECTORY_CSV: &str = "trajectory.csv";
/// Applied torques, `torques.csv` layout.
pub const TORQUES_CSV: &str = "torques.csv";
/// Desired motion.
pub const DESIRED_CSV: &str = "desired.csv";
/// The actual end-effector pose per sample ([`csv::EeLayout`]).
pub const END_EFFECTOR_CSV: &str = "end_effector.csv";
/// Trade-off plot (written when the trade-off has at least two points).
pub const TRADEOFF_SVG: &str = "tradeoff.svg";
/// Trade-off front plot (written when the front has points).
pub const FRONT_SVG: &str = "front.svg";

/// The front plot: the tracked runs' optimized ratio (peak torque for the peak-optimal plans,
/// energy for the energy-optimal ones; the other ratio is in the table) against their max
/// end-effector position error, each point marked and labelled with its tolerance fraction
/// ("0.5×"), with the desired path tracked as it is (`desired`) and the scenario's own plan
/// (`scenario`) as marked pairs of points labelled "…: τ" and "…: E".
pub fn front_svg(
    points: &[FrontPoint],
    desired: Option<&TradeoffPoint>,
    scenario: Option<&TradeoffPoint>,
) -> String {
    let mut series = Vec::new();
    let mut looks = Vec::new();
    for (objective, name) in [
        ("peak", "peak τ, peak-optimal"),
        ("energy", "E, energy-optimal"),
    ] {
        let mut p: Vec<&FrontPoint> = points.iter().filter(|p| p.objective == objective).collect();
        p.sort_by(|a, b| a.tolerance_fraction.total_cmp(&b.tolerance_fraction));
        if p.is_empty() {
            continue;
        }
        let ratio = |q: &FrontPoint| {
            if objective == "peak" {
                q.tracked.torque_ratio
            } else {
                q.tracked.energy_ratio
            }
        };
        series.push(Series {
            name: name.into(),
            x: p.iter().map(|q| q.tracked.max_ee_position_error).collect(),
            y: p.iter().map(|q| ratio(q)).collect(),
            dashed: objective == "energy",
        });
        looks.push(svg::SeriesLook {
            marker: Some(svg::Marker::Dot),
            point_labels: p
                .iter()
                .map(|q| format!("{}×", q.tolerance_fraction))
                .collect(),
            ..svg::SeriesLook::default()
        });
    }
    for (name, p) in [("desired path", desired), ("scenario", scenario)] {
        if let Some(p) = p {
            series.push(Series {
                name: format!("{name} (τ, E)"),
                x: vec![p.max_ee_position_error, p.max_ee_position_error],
                y: vec![p.torque_ratio, p.energy_ratio],
                dashed: true,
            });
            looks.push(svg::SeriesLook {
                marker: Some(svg::Marker::Dot),
                point_labels: vec![format!("{name}: τ"), format!("{name}: E")],
                ..svg::SeriesLook::default()
            });
        }
    }
    LinePlot {
        title: "Trade-off front: least peak torque and energy against accuracy".into(),
        x_label: "max EE position error of the tracked run (m)".into(),
        y_label: "ratio actual / desired path's".into(),
        series,
    }
    .to_svg_decorated(
        &svg::Style {
            markers: true,
            ..svg::Style::default()
        },
        &svg::Decor {
            looks,
            ..svg::Decor::default()
        },
    )
}

/// The trade-off plot: peak-torque and energy ratios against the max EE position error, the
/// points sorted by that error, each marked; the peak-torque points are labelled with their
/// variant (the energy point of a variant is at the same error), an infeasible one with "✗".
pub fn tradeoff_svg(points: &[TradeoffPoint]) -> String {
    let mut p: Vec<&TradeoffPoint> = points.iter().collect();
    p.sort_by(|a, b| a.max_ee_position_error.total_cmp(&b.max_ee_position_error));
    let x: Vec<f64> = p.iter().map(|q| q.max_ee_position_error).collect();
    LinePlot {
        title: "Trade-off: ratios actual/desired against tracking".into(),
        x_label: "max EE position error (m)".into(),
        y_label: "ratio actual / desired".into(),
        series: vec![
            Series {
                name: "peak torque".into(),
                x: x.clone(),
                y: p.iter().map(|q| q.torque_ratio).collect(),
                dashed: false,
            },
            Series {
                name: "energy (eq. 31)".into(),
                x,
                y: p.iter().map(|q| q.energy_ratio).collect(),
                dashed: true,
            },
        ],
    }
    .to_svg_decorated(
        &svg::Style {
            markers: true,
            ..svg::Style::default()
        },
        &svg::Decor {
            looks: vec![svg::SeriesLook {
                point_labels: p
                    .iter()
                    .map(|q| {
                        if q.feasible {
                            q.label.clone()
                        } else {
                            format!("{} ✗", q.label)
                        }
                    })
                    .collect(),
                ..svg::SeriesLook::default()
            }],
            ..svg::Decor::default()
        },
    )
}

fn join(v: &[f64], prec: usize) -> String {
    v.iter()
        .map(|x| format!("{x:.prec$}"))
        .collect::<Vec<_>>()
        .join(", ")
}

/// Row `k` of the actual trajectory of `plan`'s returned run.
fn trajectory_row(rec: &ffsm_planner::RunRecord, k: usize) -> csv::TrajRow<'_> {
    csv::TrajRow::of_state(rec.t[k], &rec.states[k], &rec.momentum[k])
}

/// The torques applied by `plan`'s returned run, `(t, τ)` per step, each held from its `t` to
/// the next (the record's last torque, at the final time, is never applied).
fn applied_torques(plan: &PlanResult) -> impl Iterator<Item = (f64, &[f64])> {
    let rec = &plan.best_run;
    let applied = rec.tau.len().saturating_sub(1);
    (0..applied).map(move |k| (rec.t[k], rec.tau[k].as_slice()))
}

/// The actual trajectory in the `traj.csv` layout ([`csv::TrajLayout`], 13 significant digits).
pub fn trajectory_csv(plan: &PlanResult) -> String {
    let rec = &plan.best_run;
    let layout = csv::TrajLayout::new(rec.states.first().map_or(0, |s| s.q.len()));
    let mut o = layout.header() + "\n";
    for k in 0..rec.states.len() {
        layout.push_row(&mut o, &trajectory_row(rec, k), csv::Precision::Digits(12));
    }
    o
}

/// The rows of [`trajectory_csv`] as numbers at full precision (the `traj.csv` columns).
pub fn trajectory_rows(plan: &PlanResult) -> Vec<Vec<f64>> {
    let rec = &plan.best_run;
    (0..rec.states.len())
        .map(|k| trajectory_row(rec, k).values().collect())
        .collect()
}

/// The applied torques in the `torques.csv` layout ([`csv::TorquesLayout`], the shortest form
/// that reads back to the same `f64`, so a replay applies exactly the torques the closed loop
/// applied): one row per applied step, each held from its t to the next.
pub fn torques_csv(plan: &PlanResult) -> String {
    let layout = csv::TorquesLayout::new(plan.best_run.tau.first().map_or(0, |v| v.len()));
    let mut o = layout.header() + "\n";
    for (t, tau) in applied_torques(plan) {
        layout.push_row(&mut o, t, tau, csv::Precision::Shortest);
    }
    o
}

/// The actual end-effector pose per sample in the [`csv::EeLayout`] layout (13 significant
/// digits), the poses the closed loop recorded.
pub fn end_effector_csv(plan: &PlanResult) -> String {
    let rec = &plan.best_run;
    let layout = csv::EeLayout;
    let mut o = layout.header() + "\n";
    for (t, pose) in rec.t.iter().zip(&rec.ee_pose) {
        layout.push_row(&mut o, *t, pose, csv::Precision::Digits(12));
    }
    o
}

/// What [`ANIMATION_HTML`](animation::ANIMATION_HTML) shows for a plan: the actual run, the
/// desired end-effector path, and the panels applied torques (peaks kept), end-effector position
/// error p_des − p (peaks kept) and base angular rate (base axes, deg/s).
pub fn plan_animation<'a>(
    problem: &'a Problem,
    plan: &'a PlanResult,
) -> animation::AnimationInput<'a> {
    let rec = &plan.best_run;
    let n = problem.model().nq();
    let joints = problem.joints();
    let prismatic = joints.iter().any(|j| j.is_prismatic());
    let torque_unit = if prismatic {
        "N·m; N for prismatic joints"
    } else {
        "N·m"
    };
    animation::AnimationInput {
        title: format!("ffsm plan: {}", problem.name()),
        model: problem.model(),
        mesh_dir: problem.robot_path().parent(),
        ee_frame: problem.ee_frame(),
        t: &rec.t,
        states: &rec.states,
        desired_ee: Some(plan.desired.ee_pose.iter().map(|p| p.trans).collect()),
        panels: vec![
            animation::Panel {
                title: "Joint torques (applied)".into(),
                unit: torque_unit.into(),
                labels: (1..=n).map(|i| format!("τ{i}")).collect(),
                values: rec
                    .tau
                    .iter()
                    .map(|v| v.iter().copied().collect())
                    .collect(),
                keep_peaks: true,
            },
            animation::Panel {
                title: "End-effector position error p_des − p".into(),
                unit: "m".into(),
                labels: ["x", "y", "z"].map(String::from).to_vec(),
                values: rec
                    .ee_position_error
                    .iter()
                    .map(|e| e.iter().copied().collect())
                    .collect(),
                keep_peaks: true,
            },
            animation::Panel {
                title: "Base angular rate (base axes)".into(),
                unit: "deg/s".into(),
                labels: ["ωx", "ωy", "ωz"].map(String::from).to_vec(),
                values: rec
                    .base_rate
                    .iter()
                    .map(|w| w.iter().map(|x| x.to_degrees()).collect())
                    .collect(),
                keep_peaks: false,
            },
        ],
    }
}

/// The rows of [`torques_csv`] as numbers (`t, tau1..taun`).
pub fn torques_rows(plan: &PlanResult) -> Vec<Vec<f64>> {
    applied_torques(plan)
        .map(|(t, tau)| std::iter::once(t).chain(tau.iter().copied()).collect())
        .collect()
}

/// The desired motion: `t, q1..qn, qd1..qdn, qdd1..qddn, ee_px, ee_py, ee_pz, tau1..taun`.
pub fn desired_csv(plan: &PlanResult) -> String {
    let d = &plan.desired;
    let n = d.q.first().map_or(0, |v| v.len());
    let mut o = String::from("t");
    for p in ["q", "qd", "qdd"] {
        for i in 1..=n {
            let _ = write!(o, ",{p}{i}");
        }
    }
    o.push_str(",ee_px,ee_py,ee_pz");
    for i in 1..=n {
        let _ = write!(o, ",tau{i}");
    }
    o.push('\n');
    for k in 0..d.len() {
        let _ = write!(o, "{:.12e}", d.t[k]);
        for v in [&d.q[k], &d.qd[k], &d.qdd[k]] {
            for x in v.iter() {
                let _ = write!(o, ",{x:.12e}");
            }
        }
        for x in d.ee_pose[k].trans.iter() {
            let _ = write!(o, ",{x:.12e}");
        }
        for x in d.tau[k].iter() {
            let _ = write!(o, ",{x:.12e}");
        }
        o.push('\n');
    }
    o
}

/// `summary.json` with the keys of conventions.md (plus a few extra).
pub fn summary_json(input: &ReportInput<'_>) -> serde_json::Value {
    let plan = input.plan;
    let base = BaseMotion::of(plan);
    let it = plan.best_iteration();
    let m = &it.metrics;
    json!({
        "scenario": input.problem.name(),
        "dt": plan.desired.dt,
        "iterations": plan.iterations.len(),
        "best_iteration": plan.best + 1,
        "constraints_satisfied": plan.feasible,
        "max_torque_desired": m.max_torque_desired,
        "max_torque_actual": m.max_torque_actual,
        "energy_desired": m.energy_desired,
        "energy_actual": m.energy_actual,
        "max_ee_position_error": m.max_ee_position_error,
        "max_ee_orientation_error_deg": m.max_ee_orientation_error_deg,
        "final_ee_error": m.final_ee_error,
        "max_base_angular_rate_deg_s": m.max_base_angular_rate_deg_s,
        "max_base_rate_per_axis_deg_s": m.max_base_rate_deg_s,
        "base_rotation_deg": base.map(|b| b.rotation_deg),
        "base_final_rpy_deg": base.map(|b| b.final_rpy_deg),
        "base_drift_m": base.map(|b| b.drift_m),
        "final_max_joint_rate_deg_s": m.final_max_joint_rate_deg_s,
        "cost_J": m.cost_j,
        "controller": {
            "kind": plan.controller.kind,
            "order": plan.controller.order,
            "feedforward": plan.controller.feedforward,
        },
        "controller_time_per_step_s": m.controller_time_per_step_s,
        "wall_time_s": input.wall_time_s,
        "front_wall_time_s": (!input.front.points.is_empty()).then_some(input.front.wall_time_s),
        "front": input.front.points.iter().map(|p| json!({
            "objective": p.objective,
            "tolerance_fraction": p.tolerance_fraction,
            "torque_ratio": p.tracked.torque_ratio,
            "energy_ratio": p.tracked.energy_ratio,
            "max_ee_position_error": p.tracked.max_ee_position_error,
            "max_ee_orientation_error_deg": p.tracked.max_ee_orientation_error_deg,
            "max_base_angular_rate_deg_s": p.tracked.max_base_rate_deg_s,
            "feasible": p.tracked.feasible,
            "planned_torque_ratio": p.planned_torque_ratio,
            "planned_energy_ratio": p.planned_energy_ratio,
            "planned_feasible": p.planned_feasible,
            "kept_previous": p.kept_previous,
            "replan_wall_time_s": p.replan_wall_time_s,
        })).collect::<Vec<_>>(),
        "robustness": (!input.robustness.rows.is_empty()).then(|| input.robustness.json()),
        "paper_method_alone": (!input.paper_method.rows.is_empty()).then(|| input.paper_method.json()),
        "robustness_wall_time_s": (!input.robustness.rows.is_empty()).then_some(input.robustness.wall_time_s),
        "replan": plan.replan.as_ref().map(|r| json!({
            "method": "scp",
            "torque_ratio": r.result.torque_ratio,
            "energy_ratio": r.result.energy_ratio,
            "max_ee_deviation_m": r.result.max_ee_deviation.0,
            "max_ee_deviation_deg": r.result.max_ee_deviation.1.to_degrees(),
            "max_correction_deg": r.max_correction_deg,
            "feasible": r.result.feasible,
            "worst_constraint": r.result.worst_constraint,
            "iterations": r.iterations,
            "accepted_steps": r.accepted,
            "wall_time_s": r.wall_time_s,
        })),
        "trajectory_csv": TRAJECTORY_CSV,
        "torques_csv": TORQUES_CSV,
        "desired_csv": DESIRED_CSV,
        "end_effector_csv": END_EFFECTOR_CSV,
        "animation_html": animation::ANIMATION_HTML,
        "aborted": plan.aborted,
        "not_built": input.not_built,
    })
}

fn pct(x: f64) -> String {
    format!("{:+.1} %", 100.0 * x)
}

/// The display scale and unit of a constraint's values (SI → deg for angles; a joint's own unit
/// for joint efforts, rates and positions).
pub fn constraint_unit(pb: &Problem, kind: ConstraintKind, index: usize) -> (f64, &'static str) {
    let joint = pb.joints().get(index);
    let prismatic = joint.is_some_and(|j| j.is_prismatic());
    match kind {
        ConstraintKind::EePosition => (1.0, "m"),
        ConstraintKind::EeOrientation => (1f64.to_degrees(), "deg"),
        ConstraintKind::BaseRate => (1f64.to_degrees(), "deg/s"),
        ConstraintKind::JointRate if prismatic => (1.0, "m/s"),
        ConstraintKind::JointRate => (1f64.to_degrees(), "deg/s"),
        ConstraintKind::TorqueUpper | ConstraintKind::TorqueLower if prismatic => (1.0, "N"),
        ConstraintKind::TorqueUpper | ConstraintKind::TorqueLower => (1.0, "N·m"),
        ConstraintKind::PositionUpper | ConstraintKind::PositionLower if prismatic => (1.0, "m"),
        ConstraintKind::PositionUpper | ConstraintKind::PositionLower => (1f64.to_degrees(), "deg"),
    }
}

/// What a spacecraft engineer asks of a run first: how far the base turned and drifted.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BaseMotion {
    /// Rotation angle of the final base attitude relative to the initial one, |log(R₀ᵀR_f)| (deg).
    pub rotation_deg: f64,
    /// Its axis in Σ_I (unit; zero when the base did not turn).
    pub axis: [f64; 3],
    /// The final base attitude as URDF roll-pitch-yaw, R = Rz(y)Ry(p)Rx(r) (deg).
    pub final_rpy_deg: [f64; 3],
    /// Distance of the base origin from where it started (m), and the displacement in Σ_I.
    pub drift_m: f64,
    /// The displacement p_f − p₀ (m, Σ_I).
    pub displacement_m: [f64; 3],
}

impl BaseMotion {
    /// The base motion of a plan's returned run (first to last sample).
    pub fn of(plan: &PlanResult) -> Option<BaseMotion> {
        let (a, b) = (plan.best_run.states.first()?, plan.best_run.states.last()?);
        let (p0, pf) = (a.base_pose(), b.base_pose());
        // the relative rotation in Σ_I axes, R_f R₀ᵀ, has the same angle as R₀ᵀR_f
        let phi = ffsm_spatial::so3::log(&(pf.rot * p0.rot.transpose()));
        let angle = phi.norm();
        let axis = if angle > 0.0 {
            [phi.x / angle, phi.y / angle, phi.z / angle]
        } else {
            [0.0; 3]
        };
        let rpy = pf.to_rpy();
        let d = pf.trans - p0.trans;
        Some(BaseMotion {
            rotation_deg: angle.to_degrees(),
            axis,
            final_rpy_deg: [rpy.x.to_degrees(), rpy.y.to_degrees(), rpy.z.to_degrees()],
            drift_m: d.norm(),
            displacement_m: [d.x, d.y, d.z],
        })
    }
}

/// What to do when a plan is infeasible, from the run's own margins: the binding constraint (the
/// largest relative excess) and a concrete next step. Rates scale as 1/T and torques, without
/// gravity, as 1/T² when a move is slowed down uniformly, so a base- or joint-rate violation
/// suggests a duration T·(worst/limit) and a torque violation T·√(worst/limit) (5 % added);
/// an end-effector error suggests tighter tracking; a joint position limit, another goal.
pub fn next_step(pb: &Problem, plan: &PlanResult) -> Option<String> {
    let it = plan.best_iteration();
    let c = it
        .report
        .violations()
        .max_by(|a, b| a.relative_excess().total_cmp(&b.relative_excess()))?;
    let (scale, unit) = constraint_unit(pb, c.kind, c.index);
    let duration = match pb.motion() {
        ffsm_planner::Motion::Joint(mv) => Some(mv.duration),
        ffsm_planner::Motion::TaskSpace { waypoints, .. } => waypoints.last().map(|w| w.t),
    };
    let ratio = (c.worst_value / c.limit).abs();
    let what = format!(
        "{} of {} (worst {:.4} {unit} against {:.4} {unit}, {:.1} % over)",
        c.kind.label(),
        match c.kind {
            ConstraintKind::BaseRate => format!("base axis {}", ["x", "y", "z"][c.index.min(2)]),
            ConstraintKind::EePosition | ConstraintKind::EeOrientation => "the end effector".into(),
            _ => format!("joint {}", c.index + 1),
        },
        c.worst_value * scale,
        c.limit * scale,
        100.0 * c.relative_excess()
    );
    let slower = |power: f64| {
        duration.map_or(String::new(), |t| {
            format!(
                "lengthen the move from {t} s to about {:.1} s",
                1.05 * t * ratio.powf(power)
            )
        })
    };
    let step = match c.kind {
        ConstraintKind::BaseRate | ConstraintKind::JointRate => {
            format!("{} (rates scale as 1/T)", slower(1.0))
        }
        ConstraintKind::TorqueUpper | ConstraintKind::TorqueLower => format!(
            "{} (torques scale as 1/T² without gravity), lighten the payload, or re-plan the path (`replan`) to lower the peak",
            slower(0.5)
        ),
        ConstraintKind::EePosition | ConstraintKind::EeOrientation => {
            "tighten the tracking: raise Q (`weights.q_position`) or lower R, or re-plan with a smaller `replan.tolerance_fraction`".into()
        }
        ConstraintKind::PositionUpper | ConstraintKind::PositionLower => {
            "the path leaves the joint's range: change the goal, or widen `constraints.joint_position_limits`".into()
        }
    };
    Some(format!("the binding constraint is the {what}: {step}"))
}

/// A number in its shortest form that reads back to the same `f64` after rounding to 9
/// significant digits (e.g. 1° converted to rad and back prints `1`, not `1.0000000000000002`).
fn short(x: f64) -> String {
    format!("{:.9e}", x)
        .parse::<f64>()
        .map_or_else(|_| format!("{x}"), |v| format!("{v}"))
}

/// A joint position (rad or m) as "0.1745 rad (10.0000°)" or "0.1000 m".
fn joint_value(j: Option<&ffsm_planner::JointInfo>, x: f64) -> String {
    if j.is_some_and(|j| j.is_prismatic()) {
        format!("{x:.4} m")
    } else {
        format!("{x:.4} rad ({:.4}°)", x.to_degrees())
    }
}

/// The margin of a constraint check in % of its limit: −100 × its relative excess (positive:
/// inside the limit); for a joint position limit in % of the joint's range `hi − lo` (a limit's
/// own magnitude says nothing about how far a joint is from it: −80° under a 270° limit would
/// read 130 %), or of max(|limit|, 1 rad or 1 m) when the range is empty.
pub fn margin_percent(pb: &Problem, c: &ffsm_planner::ConstraintCheck) -> f64 {
    if matches!(
        c.kind,
        ConstraintKind::PositionUpper | ConstraintKind::PositionLower
    ) && let Some(Some((lo, hi))) = pb.limits().joint_position.get(c.index)
        && (hi - lo).abs() > 0.0
    {
        return -100.0 * c.excess() / (hi - lo).abs();
    }
    -100.0 * c.relative_excess()
}

/// The "What was planned" section of report.md: the robot and payload files as written in the
/// scenario, the payload as merged, the initial and final joint configuration, the tolerances,
/// the limits, and every constraint's margin in % of its limit.
fn what_was_planned(o: &mut String, pb: &Problem, plan: &PlanResult) {
    let lim = pb.limits();
    let joints = pb.joints();
    let _ = writeln!(
        o,
        "## What was planned
"
    );
    let _ = writeln!(
        o,
        "- robot: `{}` ({} joints; end effector: frame `{}`)",
        pb.robot_file().display(),
        joints.len(),
        pb.ee_frame_name()
    );
    match (pb.payload(), pb.payload_file()) {
        (None, _) => {
            let _ = writeln!(o, "- payload: none");
        }
        (Some(p), file) => {
            let i = &p.inertia;
            let _ = writeln!(
                o,
                "- payload: {}, attached to `{}`: mass **{} kg**; inertia about its centre of mass (payload axes) I_xx, I_yy, I_zz = {}, {}, {} kg·m², I_xy, I_xz, I_yz = {}, {}, {} kg·m²; centre of mass [{}] m in the `{}` frame (the values planned with, after any change of the mass by the caller, e.g. `--payload-mass`)",
                file.map_or("set by the caller (no file)".to_string(), |f| format!(
                    "`{}`",
                    f.display()
                )),
                p.attach_to,
                short(p.mass),
                short(i.ixx),
                short(i.iyy),
                short(i.izz),
                short(i.ixy),
                short(i.ixz),
                short(i.iyz),
                p.com
                    .iter()
                    .map(|x| short(*x))
                    .collect::<Vec<_>>()
                    .join(", "),
                p.attach_to
            );
        }
    }
    let _ = writeln!(
        o,
        "- file paths as written in the scenario, relative to the scenario file's directory"
    );
    let motion = match pb.motion() {
        ffsm_planner::Motion::Joint(mv) => format!(
            "joint-space polynomial ({:?} profile) from t = {} s over {} s",
            mv.profile, mv.t0, mv.duration
        ),
        ffsm_planner::Motion::TaskSpace { waypoints, .. } => format!(
            "task-space path through {} end-effector waypoint(s) to t = {} s, joint path by IK",
            waypoints.len(),
            pb.motion_end()
        ),
    };
    let _ = writeln!(o, "- motion: {motion}");
    let _ = writeln!(
        o,
        "- tolerances (eq. 28): end-effector position **{} m**, orientation **{}°** ({} rad), {:?} norm; {}",
        short(lim.ee_position_tol),
        short(lim.ee_orientation_tol.to_degrees()),
        short(lim.ee_orientation_tol),
        lim.norm,
        match pb.replan() {
            Some(r) => format!(
                "the re-planned path is held within **{}** × these tolerances of the desired one",
                short(r.tolerance_fraction)
            ),
            None => "no re-planning".to_string(),
        }
    );
    let _ = writeln!(
        o,
        "- base angular-rate limit: [{}] deg/s per base axis (x, y, z)\n",
        lim.base_rate_max
            .iter()
            .map(|x| short(x.to_degrees()))
            .collect::<Vec<_>>()
            .join(", ")
    );
    let _ = writeln!(
        o,
        "| joint | name | initial | final, desired | final, actual | rate limit | torque limits | position limits |"
    );
    let _ = writeln!(o, "|---|---|---|---|---|---|---|---|");
    let q_des = plan.desired.q.last();
    let q_act = plan.best_run.states.last().map(|s| &s.q);
    for (i, j) in joints.iter().enumerate() {
        let at = |v: Option<&nalgebra::DVector<f64>>| {
            v.and_then(|v| v.get(i))
                .map_or("-".to_string(), |x| joint_value(Some(j), *x))
        };
        let _ = writeln!(
            o,
            "| {} | `{}` | {} | {} | {} | {} | [{}, {}] {} | {} |",
            i + 1,
            j.name,
            pb.q0()
                .get(i)
                .map_or("-".to_string(), |x| joint_value(Some(j), *x)),
            at(q_des),
            at(q_act),
            lim.joint_rate_max
                .get(i)
                .map_or("-".to_string(), |x| format!(
                    "{} {}",
                    short(j.display(*x)),
                    j.rate_unit()
                )),
            lim.u_min.get(i).map_or("-".to_string(), |x| short(*x)),
            lim.u_max.get(i).map_or("-".to_string(), |x| short(*x)),
            j.effort_unit(),
            match lim.joint_position.get(i).copied().flatten() {
                Some((a, b)) => format!(
                    "[{}, {}] {}",
                    short(j.display(a)),
                    short(j.display(b)),
                    j.position_unit()
                ),
                None => "none".to_string(),
            }
        );
    }
    let _ = writeln!(o);
    let _ = writeln!(
        o,
        "### Margin of every constraint (returned plan, % of its limit)\n"
    );
    let _ = writeln!(
        o,
        "The margin is how far the worst value stays inside its limit, in % of the limit's magnitude (negative: violated; for a joint position limit, in % of the joint's range).\n"
    );
    let _ = writeln!(
        o,
        "| constraint | joint/axis | worst value | limit | unit | margin (% of limit) |"
    );
    let _ = writeln!(o, "|---|---|---|---|---|---|");
    for c in &plan.best_iteration().report.checks {
        let (scale, unit) = constraint_unit(pb, c.kind, c.index);
        let _ = writeln!(
            o,
            "| {} | {} | {:.5} | {:.5} | {unit} | {:.2} % |",
            c.kind.label(),
            constraint_index(c),
            c.worst_value * scale,
            c.limit * scale,
            margin_percent(pb, c)
        );
    }
    let _ = writeln!(o);
}

/// The joint or axis of a constraint as report.md names it: "-" for the end effector, the base
/// axis x, y or z, else the 1-based joint.
fn constraint_index(c: &ffsm_planner::ConstraintCheck) -> String {
    match c.kind {
        ConstraintKind::EePosition | ConstraintKind::EeOrientation => "-".to_string(),
        ConstraintKind::BaseRate => ["x", "y", "z"][c.index.min(2)].to_string(),
        _ => format!("{}", c.index + 1),
    }
}

/// `report.md`.
pub fn report_md(input: &ReportInput<'_>) -> String {
    let plan = input.plan;
    let pb = input.problem;
    let it = plan.best_iteration();
    let m = &it.metrics;
    let lim = pb.limits();
    let mut o = String::new();
    // one title for every plan: the reproduction adds its "Paper vs this run" section itself
    let _ = writeln!(o, "# Plan report: `{}`\n", pb.name());
    let _ = writeln!(o, "{}\n", pb.description());
    let _ = writeln!(o, "- scenario file: `{}`", pb.file().display());
    let _ = writeln!(
        o,
        "- controller: {} ({})",
        plan.controller.kind, plan.controller.description
    );
    let g = pb.grid();
    let _ = writeln!(
        o,
        "- grid: dt = {} s, t_f = {} s, settling tail {} s; truth = full free-floating simulator (RK4/RKMK, torque held per step)",
        g.dt, g.horizon, g.settle
    );
    let _ = writeln!(
        o,
        "- planning iterations run: {} of budget {}; returned plan: iteration {}; all constraints satisfied: **{}**",
        plan.iterations.len(),
        pb.max_iterations(),
        plan.best + 1,
        plan.feasible
    );
    if let Some(a) = &plan.aborted {
        let _ = writeln!(o, "- the loop stopped early: {a}");
    }
    let _ = writeln!(
        o,
        "- wall time: {:.2} s; controller time per step: {:.1} µs\n",
        input.wall_time_s,
        1e6 * m.controller_time_per_step_s
    );
    what_was_planned(&mut o, pb, plan);

    if let Some(b) = BaseMotion::of(plan) {
        let _ = writeln!(
            o,
            "## Base motion
"
        );
        let _ = writeln!(
            o,
            "- the base turned by **{:.4}°** over the run (about the Σ_I axis [{:.3}, {:.3}, {:.3}]); final attitude roll-pitch-yaw [{:.4}, {:.4}, {:.4}]° (URDF convention, R = Rz(y)Ry(p)Rx(r))",
            b.rotation_deg,
            b.axis[0],
            b.axis[1],
            b.axis[2],
            b.final_rpy_deg[0],
            b.final_rpy_deg[1],
            b.final_rpy_deg[2]
        );
        let _ = writeln!(
            o,
            "- the base origin drifted **{:.4} m** (Σ_I: [{:.4}, {:.4}, {:.4}] m); peak base angular rate {:.4} deg/s against a limit of {:.4} deg/s per base axis\n",
            b.drift_m,
            b.displacement_m[0],
            b.displacement_m[1],
            b.displacement_m[2],
            m.max_base_angular_rate_deg_s,
            lim.base_rate_max
                .iter()
                .fold(0.0f64, |a, x| a.max(x.to_degrees()))
        );
    }

    if let Some(paper) = input.paper {
        let _ = writeln!(o, "## Paper vs this run\n");
        let _ = writeln!(o, "| quantity | {} | this run |", paper.source);
        let _ = writeln!(o, "|---|---|---|");
        let _ = writeln!(
            o,
            "| peak joint torque, desired path (N·m) | {:.2} | {:.2} |",
            paper.max_torque_desired, m.max_torque_desired
        );
        let _ = writeln!(
            o,
            "| peak joint torque, actual path (N·m) | {:.2} | {:.2} |",
            paper.max_torque_actual, m.max_torque_actual
        );
        let _ = writeln!(
            o,
            "| change of peak torque | {} (paper: \"about 15 percent\") | {} |",
            pct(paper.max_torque_actual / paper.max_torque_desired - 1.0),
            pct(m.max_torque_actual / m.max_torque_desired - 1.0)
        );
        let _ = writeln!(
            o,
            "| E_actual / E_desired (eq. 31) | {:.2} % | {:.2} % (E_desired = {:.4e}, E_actual = {:.4e}) |",
            100.0 * paper.energy_ratio,
            100.0 * m.energy_actual / m.energy_desired,
            m.energy_desired,
            m.energy_actual
        );
        let _ = writeln!(
            o,
            "| max EE position error (m, ‖·‖₂) | {} | {:.4} |",
            paper.max_ee_position_error, m.max_ee_position_error
        );
        let _ = writeln!(
            o,
            "| max EE orientation error (deg, rotation angle of R_desᵀR) | {} | {:.4} |",
            paper.max_ee_orientation_error_deg, m.max_ee_orientation_error_deg
        );
        let f = m.final_ee_error;
        let _ = writeln!(
            o,
            "| final EE error [x, y, z (m); rx, ry, rz (deg)] | [{}; {}] | [{}; {}] |",
            join(&paper.final_ee_error[..3], 4),
            join(&paper.final_ee_error[3..], 4),
            join(&f[..3], 4),
            join(&f[3..], 4)
        );
        let _ = writeln!(
            o,
            "| max base angular rate (deg/s, per base axis) | ≤ {} | {:.4} (x {:.4}, y {:.4}, z {:.4}) |",
            paper.base_rate_limit_deg_s,
            m.max_base_angular_rate_deg_s,
            m.max_base_rate_deg_s[0],
            m.max_base_rate_deg_s[1],
            m.max_base_rate_deg_s[2]
        );
        let _ = writeln!(
            o,
            "| max joint rate at the end (deg/s) | {} | {:.4} |",
            paper.final_max_joint_rate_deg_s, m.final_max_joint_rate_deg_s
        );
        let _ = writeln!(
            o,
            "| cost J (eq. 9, trapezoidal, [0, t_f]) | not reported | {:.6e} |\n",
            m.cost_j
        );
        let _ = writeln!(
            o,
            "{} The final EE error is taken at the last sample (t_f + settling tail); the orientation components are those of the rotation vector of R_desᵀR, in the desired EE axes.\n",
            paper.caveat
        );
    }
    let _ = writeln!(o, "## Constraints of the returned plan\n");
    let _ = writeln!(
        o,
        "Tolerances: EE position {} m and orientation {}° under the {:?} norm; base rate {:?} °/s per base axis; joint efforts within [u_min, u_max]; joint rates within the limits; joint positions within the URDF limits ({:?}). The margin is how far the worst value stays inside its limit (negative: violated).\n",
        lim.ee_position_tol,
        lim.ee_orientation_tol.to_degrees(),
        lim.norm,
        lim.base_rate_max.map(f64::to_degrees),
        pb.position_limit_mode()
    );
    let _ = writeln!(
        o,
        "| constraint | joint/axis | worst value | limit | margin | at t (s) | status |"
    );
    let _ = writeln!(o, "|---|---|---|---|---|---|---|");
    for c in &it.report.checks {
        let (scale, unit) = constraint_unit(pb, c.kind, c.index);
        let idx = constraint_index(c);
        let status = match c.first_violation {
            None => "ok".to_string(),
            Some(t0) => format!(
                "**violated** from t = {t0:.2} s, for {:.2} s in all, by {:.4} {unit} at worst",
                c.time_violated,
                c.excess() * scale
            ),
        };
        let _ = writeln!(
            o,
            "| {} | {idx} | {:.5} {unit} | {:.5} {unit} | {:.5} {unit} | {:.2} | {status} |",
            c.kind.label(),
            c.worst_value * scale,
            c.limit * scale,
            -c.excess() * scale,
            c.worst_time
        );
    }
    let _ = writeln!(o);

    let _ = writeln!(o, "## Planning iterations (paper Fig. 2)\n");
    let _ = writeln!(
        o,
        "| iteration | feasible | violation score | max EE pos (m) | max EE ori (deg) | peak τ (N·m) | max base rate (deg/s) | J | R diag | S angular diag | adaptation applied after |"
    );
    let _ = writeln!(o, "|---|---|---|---|---|---|---|---|---|---|---|");
    for s in &plan.iterations {
        let _ = writeln!(
            o,
            "| {} | {} | {:.4} | {:.4} | {:.4} | {:.2} | {:.4} | {:.4e} | [{}] | [{}] | {} |",
            s.index,
            s.report.satisfied(),
            s.report.violation_score(),
            s.metrics.max_ee_position_error,
            s.metrics.max_ee_orientation_error_deg,
            s.metrics.max_torque_actual,
            s.metrics.max_base_angular_rate_deg_s,
            s.metrics.cost_j,
            s.weights
                .r
                .iter()
                .map(|x| format!("{x:.3e}"))
                .collect::<Vec<_>>()
                .join(", "),
            s.weights.s[3..]
                .iter()
                .map(|x| format!("{x:.3e}"))
                .collect::<Vec<_>>()
                .join(", "),
            if s.adaptation.lines.is_empty() {
                "—".to_string()
            } else {
                s.adaptation.lines.join("; ")
            }
        );
    }
    let _ = writeln!(o);
    if !plan.feasible {
        let _ = writeln!(o, "### No feasible plan found\n");
        if let Some(step) = next_step(pb, plan) {
            let _ = writeln!(o, "**What to do:** {step}.\n");
        }
        let _ = writeln!(
            o,
            "Returned: the best plan (iteration {}, smallest violation score). Violated constraints:\n",
            plan.best + 1
        );
        for c in it.report.violations() {
            let (scale, unit) = constraint_unit(pb, c.kind, c.index);
            let _ = writeln!(
                o,
                "- {} (index {}): worst {:.6} {unit} vs limit {:.6} {unit} at t = {:.2} s, first violated at t = {:.2} s, {:.1} % over",
                c.kind.label(),
                c.index + 1,
                c.worst_value * scale,
                c.limit * scale,
                c.worst_time,
                c.first_violation.unwrap_or(f64::NAN),
                100.0 * c.relative_excess()
            );
        }
        let _ = writeln!(o);
    }

    if !input.tradeoff.is_empty() {
        let _ = writeln!(
            o,
            "## Trade-off: torque and energy against tracking (separate runs of the same scenario)\n"
        );
        let _ = writeln!(
            o,
            "| variant | peak τ actual/desired | E actual/desired | max EE pos (m) | max EE ori (deg) | max base rate (deg/s) | all constraints |"
        );
        let _ = writeln!(o, "|---|---|---|---|---|---|---|");
        for p in &input.tradeoff {
            let _ = writeln!(
                o,
                "| {} | {:.4} | {:.4} | {:.4} | {:.4} | {:.4} | {} |",
                p.label,
                p.torque_ratio,
                p.energy_ratio,
                p.max_ee_position_error,
                p.max_ee_orientation_error_deg,
                p.max_base_rate_deg_s,
                p.feasible
            );
        }
        let _ = writeln!(o);
    }
    if !input.front.points.is_empty() {
        let _ = writeln!(
            o,
            "## Trade-off front: the least peak torque and energy at each tolerance\n"
        );
        let _ = writeln!(
            o,
            "For each fraction of the end-effector tolerances (eq. 28), the joint path re-planned for the least peak torque and, separately, for the least energy (eq. 31) by the SCP re-planner (crates/ffsm-planner/src/scp.rs), warm-started from the tighter fraction's plan, then tracked by the scenario's controller in the closed loop (one iteration of the Fig. 2 loop). `planned` columns: the re-planned path (reduced inverse dynamics, before tracking); the others: the tracked run against the desired path. The plot is [{FRONT_SVG}]({FRONT_SVG}).\n"
        );
        let _ = writeln!(
            o,
            "| objective | fraction | planned peak τ | planned E | tracked peak τ actual/desired | tracked E actual/desired | max EE pos (m) | max EE ori (deg) | max base rate (deg/s) | all constraints | re-planning (s) |"
        );
        let _ = writeln!(o, "|---|---|---|---|---|---|---|---|---|---|---|");
        for p in &input.front.points {
            let t = &p.tracked;
            let _ = writeln!(
                o,
                "| {} | {} | {:.4}{} | {:.4} | {:.4} | {:.4} | {:.4} | {:.4} | {:.4} | {} | {:.2} |",
                p.objective,
                p.tolerance_fraction,
                p.planned_torque_ratio,
                match (p.planned_feasible, p.kept_previous) {
                    (false, _) => " (not within the fraction)",
                    (true, true) => " (the tighter plan kept)",
                    _ => "",
                },
                p.planned_energy_ratio,
                t.torque_ratio,
                t.energy_ratio,
                t.max_ee_position_error,
                t.max_ee_orientation_error_deg,
                t.max_base_rate_deg_s,
                t.feasible,
                p.replan_wall_time_s
            );
        }
        let _ = writeln!(o);
    }
    o.push_str(&input.paper_method.markdown());
    o.push_str(&input.robustness.markdown());
    if !input.ablations.is_empty() {
        let _ = writeln!(o, "## Ablations (separate runs)\n");
        let _ = writeln!(
            o,
            "| variant | peak τ actual/desired | E actual/desired | max EE pos (m) | max EE ori (deg) | max base rate (deg/s) | all constraints |"
        );
        let _ = writeln!(o, "|---|---|---|---|---|---|---|");
        for p in &input.ablations {
            let _ = writeln!(
                o,
                "| {} | {:.4} | {:.4} | {:.4} | {:.4} | {:.4} | {} |",
                p.label,
                p.torque_ratio,
                p.energy_ratio,
                p.max_ee_position_error,
                p.max_ee_orientation_error_deg,
                p.max_base_rate_deg_s,
                p.feasible
            );
        }
        let _ = writeln!(o);
    }
    if let Some(rp) = &plan.replan {
        let _ = writeln!(o, "## Re-planned joint path (what is tracked)\n");
        let _ = writeln!(
            o,
            "The **desired path** is the scenario's desired motion (joint trajectories of Fig. 5 and the end-effector path of Fig. 4 they give under free-floating kinematics); every end-effector error, the desired peak torque (Fig. 7) and E_desired are along it. Before tracking, the joint path is re-planned (crates/ffsm-planner/src/scp.rs): a smooth correction optimized by sequential convex programming on the analytical derivatives (each subproblem a second-order cone program solved by Clarabel) for the least peak torque, energy (eq. 31) or their stated mix along the reduced inverse dynamics, while its end-effector path stays within a fraction of the tolerances of the desired one at every sample (it uses the tolerance slack and the 7th joint's redundancy; it does **not** keep the end-effector path exactly). The SDRE then tracks the re-planned joint path; Fig. 8 shows the applied torques.\n"
        );
        let _ = writeln!(
            o,
            "| re-planned path (inverse dynamics, before tracking) | value |\n|---|---|\n| peak τ re-planned/desired | {:.4} |\n| E re-planned/desired | {:.4} |\n| max EE deviation from the desired path | {:.4} m / {:.4}° |\n| within the tolerance fraction | {} |\n| largest joint correction | {:.3}° |\n| objective start → end | {:.5} → {:.5} |\n| convex subproblems / accepted steps | {} / {} |\n| wall time | {:.2} s |\n",
            rp.result.torque_ratio,
            rp.result.energy_ratio,
            rp.result.max_ee_deviation.0,
            rp.result.max_ee_deviation.1.to_degrees(),
            if rp.result.feasible {
                "yes".to_string()
            } else {
                format!(
                    "no: {} exceeded by {:.2} % (the closest plan found)",
                    rp.result.worst_constraint,
                    100.0 * rp.result.max_violation
                )
            },
            rp.max_correction_deg,
            rp.objective.0,
            rp.objective.1,
            rp.iterations,
            rp.accepted,
            rp.wall_time_s
        );
    }
    if let Some(ik) = plan.ik {
        let _ = writeln!(
            o,
            "IK of the task-space path: max deviation {:.5} m / {:.4}°.\n",
            ik.max_position_error,
            ik.max_orientation_error.to_degrees()
        );
        let c = &ik.conditioning;
        let _ = writeln!(
            o,
            "J_float conditioning: smallest singular value {:.3e} at t = {:.3} s (damping λ = {}); {}.\n",
            c.min_singular_value,
            c.min_singular_time,
            c.damping,
            match c.first_damped_time {
                Some(t) => format!(
                    "near-singular (σ_min < λ, damped) on {} samples from t = {t:.3} s",
                    c.damped_samples
                ),
                None => "never below λ".into(),
            }
        );
    }
    if !input.notes.is_empty() {
        let _ = writeln!(o, "## Notes\n");
        for n in &input.notes {
            let _ = writeln!(o, "- {n}");
        }
        let _ = writeln!(o);
    }
    let _ = writeln!(o, "## Not built / not run\n");
    if input.not_built.is_empty() {
        let _ = writeln!(o, "- nothing listed");
    }
    for n in &input.not_built {
        let _ = writeln!(o, "- {n}");
    }
    let _ = writeln!(o, "\n## Files\n");
    let _ = writeln!(
        o,
        "- `{TRAJECTORY_CSV}`: actual trajectory (`ffsm simulate` traj.csv layout); `{TORQUES_CSV}`: applied torques (torques.csv layout, replayable open loop); `{DESIRED_CSV}`: desired motion; `{END_EFFECTOR_CSV}`: actual end-effector pose; `summary.json`."
    );
    let _ = writeln!(
        o,
        "- `{}`: the run in 3-D with its torque, error and base-rate panels; opens offline in a browser.",
        animation::ANIMATION_HTML
    );
    let _ = writeln!(
        o,
        "- Figures: {}",
        FIGURES
            .iter()
            .map(|(f, c)| format!("`{f}` ({c})"))
            .collect::<Vec<_>>()
            .join(", ")
    );
    let _ = writeln!(o, "\n## Figures\n");
    for (f, c) in FIGURES {
        let _ = writeln!(o, "![{c}: {f}]({f})\n");
    }
    if input.tradeoff.len() >= 2 {
        let _ = writeln!(o, "![trade-off]({TRADEOFF_SVG})\n");
    }
    if !input.front.points.is_empty() {
        let _ = writeln!(o, "![trade-off front]({FRONT_SVG})\n");
    }
    if !input.robustness.rows.is_empty() {
        let _ = writeln!(o, "![robustness]({ROBUSTNESS_SVG})\n");
    }
    o
}

/// Values that several joints or axes share, with the (1-based) indices that share each, in
/// first-seen order.
fn grouped(
    values: impl Iterator<Item = (f64, &'static str)>,
) -> Vec<(f64, &'static str, Vec<usize>)> {
    let mut out: Vec<(f64, &'static str, Vec<usize>)> = Vec::new();
    for (i, (v, unit)) in values.enumerate() {
        match out.iter_mut().find(|(w, u, _)| *w == v && *u == unit) {
            Some((_, _, idx)) => idx.push(i + 1),
            None => out.push((v, unit, vec![i + 1])),
        }
    }
    out
}

/// The effort limit lines of the torque figures: u_max and u_min, one line per distinct value
/// (naming its joints when not every joint shares it), in N·m (N for a prismatic joint).
pub fn torque_limit_lines(problem: &Problem) -> Vec<svg::RefLine> {
    let lim = problem.limits();
    let joints = problem.joints();
    let unit = |i: usize| joints.get(i).map_or("N·m", |j| j.effort_unit());
    let mut lines = Vec::new();
    for (name, values) in [("u_max", &lim.u_max), ("u_min", &lim.u_min)] {
        let groups = grouped(values.iter().enumerate().map(|(i, v)| (*v, unit(i))));
        let all = groups.len() == 1;
        for (v, unit, idx) in groups {
            let which = if all {
                String::new()
            } else {
                format!(
                    " (joint {})",
                    idx.iter()
                        .map(|i| i.to_string())
                        .collect::<Vec<_>>()
                        .join(", ")
                )
            };
            lines.push(svg::RefLine {
                y: v,
                label: format!("torque limit {name} = {} {unit}{which}", short(v)),
            });
        }
    }
    lines
}

/// The base angular-rate limit lines of the base-rate figure, ± each distinct per-axis limit
/// (deg/s), naming the axes when they differ.
pub fn base_rate_limit_lines(problem: &Problem) -> Vec<svg::RefLine> {
    let lim = problem.limits();
    let groups = grouped(lim.base_rate_max.iter().map(|v| (v.to_degrees(), "deg/s")));
    let all = groups.len() == 1;
    let mut lines = Vec::new();
    for (v, unit, idx) in groups {
        let which = if all {
            String::new()
        } else {
            format!(
                " (ω{})",
                idx.iter()
                    .map(|i| ["x", "y", "z"][(i - 1).min(2)])
                    .collect::<Vec<_>>()
                    .join(", ω")
            )
        };
        for (sign, y) in [("+", v), ("−", -v)] {
            lines.push(svg::RefLine {
                y,
                label: format!("base-rate limit {sign}{} {unit}{which}", short(v)),
            });
        }
    }
    lines
}

/// The SVG figures written, with the paper figure each matches.
pub const FIGURES: [(&str, &str); 7] = [
    ("fig4_ee_path.svg", "Fig. 4"),
    ("fig5_joints.svg", "Fig. 5"),
    ("fig6a_ee_position_error.svg", "Fig. 6a"),
    ("fig6b_ee_orientation_error.svg", "Fig. 6b"),
    ("fig7_torques_desired.svg", "Fig. 7"),
    ("fig8_torques_actual.svg", "Fig. 8"),
    ("fig9_base_rates.svg", "Fig. 9"),
];

/// The figures as (file name, SVG text). Joint positions are drawn in deg (a prismatic joint's
/// in m) and efforts in N·m (a prismatic joint's in N); the axis label says so.
pub fn figures(problem: &Problem, plan: &PlanResult) -> Vec<(&'static str, String)> {
    let d = &plan.desired;
    let joints_info = problem.joints();
    let prismatic: Vec<usize> = joints_info
        .iter()
        .enumerate()
        .filter(|(_, j)| j.is_prismatic())
        .map(|(i, _)| i + 1)
        .collect();
    let in_own_unit = |quantity: &str, revolute: &str, prismatic_unit: &str| {
        if prismatic.is_empty() {
            format!("{quantity} ({revolute})")
        } else {
            let list: Vec<String> = prismatic.iter().map(|i| format!("{i}")).collect();
            format!(
                "{quantity} ({revolute}; joint {} in {prismatic_unit})",
                list.join(", ")
            )
        }
    };
    let show = |i: usize, x: f64| joints_info.get(i).map_or(x.to_degrees(), |j| j.display(x));
    let r = &plan.best_run;
    let n = d.q.first().map_or(0, |v| v.len());
    let t = d.t.clone();
    let ser = |name: String, y: Vec<f64>, dashed: bool| Series {
        name,
        x: t.clone(),
        y,
        dashed,
    };
    let axes = ["x", "y", "z"];
    let mut ee = Vec::new();
    for (a, ax) in axes.iter().enumerate() {
        ee.push(ser(
            format!("{ax} desired"),
            d.ee_pose.iter().map(|p| p.trans[a]).collect(),
            true,
        ));
        ee.push(ser(
            format!("{ax} actual"),
            r.ee_pose.iter().map(|p| p.trans[a]).collect(),
            false,
        ));
    }
    // Fig. 5: per joint (one colour) the desired path (dashed), the re-planned one the controller
    // tracked (dotted, when re-planned) and the actual one (solid); the legend names the joints
    // and the three styles
    let mut joints = Vec::new();
    let mut joint_looks = Vec::new();
    let kinds: [(&str, svg::Stroke, Option<&ffsm_planner::DesiredMotion>); 2] = [
        ("desired", svg::Stroke::Dashed, Some(d)),
        ("re-planned", svg::Stroke::Dotted, plan.tracked.as_ref()),
    ];
    for i in 0..n {
        let color = svg::COLORS[i % svg::COLORS.len()];
        // drawn desired, actual, then the re-planned path on top (dotted and wider, so that it
        // shows where the actual path tracks it closely)
        let desired_q = || d.q.iter().map(|q| show(i, q[i])).collect();
        let mut paths: Vec<(&str, svg::Stroke, Vec<f64>, Vec<f64>)> = vec![
            ("desired", svg::Stroke::Dashed, d.t.clone(), desired_q()),
            (
                "actual",
                svg::Stroke::Solid,
                r.t.clone(),
                r.states.iter().map(|s| show(i, s.q[i])).collect(),
            ),
        ];
        if let Some(p) = &plan.tracked {
            paths.push((
                "re-planned",
                svg::Stroke::Dotted,
                p.t.clone(),
                p.q.iter().map(|q| show(i, q[i])).collect(),
            ));
        }
        for (kind, stroke, x, y) in paths {
            joints.push(Series {
                name: format!("q{} {kind}", i + 1),
                x,
                y,
                dashed: stroke == svg::Stroke::Dashed,
            });
            joint_looks.push(svg::SeriesLook {
                color: Some(color),
                stroke: Some(stroke),
                hide_in_legend: true,
                ..svg::SeriesLook::default()
            });
        }
    }
    let mut joint_legend: Vec<svg::LegendEntry> = (0..n)
        .map(|i| svg::LegendEntry {
            name: format!(
                "q{}{}",
                i + 1,
                joints_info
                    .get(i)
                    .map_or(String::new(), |j| format!(" ({})", j.name))
            ),
            color: svg::COLORS[i % svg::COLORS.len()],
            stroke: svg::Stroke::Solid,
            marker: svg::Marker::None,
        })
        .collect();
    for (kind, stroke, path) in kinds {
        if path.is_some() {
            joint_legend.push(svg::LegendEntry {
                name: kind.into(),
                color: "#444444",
                stroke,
                marker: svg::Marker::None,
            });
        }
    }
    joint_legend.push(svg::LegendEntry {
        name: "actual".into(),
        color: "#444444",
        stroke: svg::Stroke::Solid,
        marker: svg::Marker::None,
    });
    let joints_title = if plan.tracked.is_some() {
        "Joint paths: desired (dashed), re-planned and tracked (dotted), actual (solid)"
    } else {
        "Joint paths: desired (dashed) and actual (solid); not re-planned"
    };
    let joints_decor = svg::Decor {
        looks: joint_looks,
        legend: joint_legend,
        ..svg::Decor::default()
    };
    // limit and tolerance lines
    let lim = problem.limits();
    let pm = |label: &str, v: f64, unit: &str| {
        vec![
            svg::RefLine {
                y: v,
                label: format!("{label} +{} {unit}", short(v)),
            },
            svg::RefLine {
                y: -v,
                label: format!("{label} −{} {unit}", short(v)),
            },
        ]
    };
    let norm = match lim.norm {
        ffsm_planner::file::ErrorNorm::Euclidean => "on ‖·‖₂",
        ffsm_planner::file::ErrorNorm::MaxAbs => "on max |·|",
    };
    let perr_decor = svg::Decor {
        ref_lines: pm(&format!("tolerance ({norm})"), lim.ee_position_tol, "m"),
        ..svg::Decor::default()
    };
    let oerr_decor = svg::Decor {
        ref_lines: pm(
            &format!("tolerance ({norm})"),
            lim.ee_orientation_tol.to_degrees(),
            "deg",
        ),
        ..svg::Decor::default()
    };
    let torque_decor = svg::Decor {
        ref_lines: torque_limit_lines(problem),
        ..svg::Decor::default()
    };
    let base_decor = svg::Decor {
        ref_lines: base_rate_limit_lines(problem),
        ..svg::Decor::default()
    };
    let perr: Vec<Series> = (0..3)
        .map(|a| {
            ser(
                axes[a].into(),
                r.ee_position_error.iter().map(|e| e[a]).collect(),
                false,
            )
        })
        .collect();
    let oerr: Vec<Series> = (0..3)
        .map(|a| {
            ser(
                format!("r{}", axes[a]),
                r.ee_orientation_error
                    .iter()
                    .map(|e| e[a].to_degrees())
                    .collect(),
                false,
            )
        })
        .collect();
    let tdes: Vec<Series> = (0..n)
        .map(|i| {
            ser(
                format!("τ{}", i + 1),
                d.tau.iter().map(|v| v[i]).collect(),
                false,
            )
        })
        .collect();
    let tact: Vec<Series> = (0..n)
        .map(|i| {
            ser(
                format!("τ{}", i + 1),
                r.tau.iter().map(|v| v[i]).collect(),
                false,
            )
        })
        .collect();
    let base: Vec<Series> = (0..3)
        .map(|a| {
            ser(
                format!("ω{}", axes[a]),
                r.base_rate.iter().map(|w| w[a].to_degrees()).collect(),
                false,
            )
        })
        .collect();
    let plot_decorated = |title: &str, y: &str, series: Vec<Series>, decor: &svg::Decor| {
        LinePlot {
            title: title.into(),
            x_label: "t (s)".into(),
            y_label: y.into(),
            series,
        }
        .to_svg_decorated(&svg::Style::default(), decor)
    };
    let plot = |title: &str, y: &str, series: Vec<Series>| {
        plot_decorated(title, y, series, &svg::Decor::default())
    };
    vec![
        (
            FIGURES[0].0,
            plot(
                "End-effector position, desired (dashed) and actual",
                "position (m)",
                ee,
            ),
        ),
        (
            FIGURES[1].0,
            plot_decorated(
                joints_title,
                &in_own_unit("joint position", "deg", "m"),
                joints,
                &joints_decor,
            ),
        ),
        (
            FIGURES[2].0,
            plot_decorated(
                "End-effector position error p_des − p",
                "error (m)",
                perr,
                &perr_decor,
            ),
        ),
        (
            FIGURES[3].0,
            plot_decorated(
                "End-effector orientation error, rotation vector of R_desᵀR",
                "error (deg)",
                oerr,
                &oerr_decor,
            ),
        ),
        (
            FIGURES[4].0,
            plot_decorated(
                "Joint torques along the desired path (inverse dynamics)",
                &in_own_unit("torque", "N·m", "N"),
                tdes,
                &torque_decor,
            ),
        ),
        (
            FIGURES[5].0,
            plot_decorated(
                "Joint torques along the actual path (applied)",
                &in_own_unit("torque", "N·m", "N"),
                tact,
                &torque_decor,
            ),
        ),
        (
            FIGURES[6].0,
            plot_decorated(
                "Base angular velocity (base axes)",
                "angular rate (deg/s)",
                base,
                &base_decor,
            ),
        ),
    ]
}

fn write_file(path: &Path, text: &str) -> Result<(), ReportError> {
    std::fs::write(path, text).map_err(|error| ReportError::Io {
        path: path.to_path_buf(),
        error,
    })
}

/// Writes the whole report into `out_dir`: every file is first written into a staging
/// directory inside `out_dir`, then renamed into place, so a failure while writing leaves the
/// previous report intact. Returns the paths written.
pub fn write_report(out_dir: &Path, input: &ReportInput<'_>) -> Result<Vec<PathBuf>, ReportError> {
    let mut files: Vec<(String, String)> = vec![
        ("report.md".into(), report_md(input)),
        (
            "summary.json".into(),
            serde_json::to_string_pretty(&summary_json(input)).unwrap_or_default() + "\n",
        ),
        (TRAJECTORY_CSV.into(), trajectory_csv(input.plan)),
        (TORQUES_CSV.into(), torques_csv(input.plan)),
        (DESIRED_CSV.into(), desired_csv(input.plan)),
        (END_EFFECTOR_CSV.into(), end_effector_csv(input.plan)),
        (
            animation::ANIMATION_HTML.into(),
            animation::animation_html(&plan_animation(input.problem, input.plan))?,
        ),
    ];
    for (name, text) in figures(input.problem, input.plan) {
        files.push((name.into(), text));
    }
    if input.tradeoff.len() >= 2 {
        files.push((TRADEOFF_SVG.into(), tradeoff_svg(&input.tradeoff)));
    }
    if !input.front.points.is_empty() {
        let desired = input
            .tradeoff
            .iter()
            .find(|p| p.label.starts_with("no re-planning"));
        files.push((
            FRONT_SVG.into(),
            front_svg(&input.front.points, desired, input.tradeoff.first()),
        ));
    }
    if !input.robustness.rows.is_empty() {
        files.push((ROBUSTNESS_SVG.into(), input.robustness.svg()));
    }
    write_staged(out_dir, &files)
}

/// Writes the files of one closed-loop run into `out_dir`, what `cargo xtask replay` reads:
/// `summary.json` (with `desired_csv` null: the desired motion is the main report's),
/// `trajectory.csv` and `torques.csv`, staged like [`write_report`]. Used for the trade-off
/// front's runs.
pub fn write_run_files(
    out_dir: &Path,
    input: &ReportInput<'_>,
) -> Result<Vec<PathBuf>, ReportError> {
    let mut summary = summary_json(input);
    summary["desired_csv"] = serde_json::Value::Null;
    let files: Vec<(String, String)> = vec![
        (
            "summary.json".into(),
            serde_json::to_string_pretty(&summary).unwrap_or_default() + "\n",
        ),
        (TRAJECTORY_CSV.into(), trajectory_csv(input.plan)),
        (TORQUES_CSV.into(), torques_csv(input.plan)),
    ];
    write_staged(out_dir, &files)
}

/// Writes `files` (name, text) into a staging directory inside `out_dir`, then renames each
/// into place, so a failure while writing leaves the previous files intact.
fn write_staged(out_dir: &Path, files: &[(String, String)]) -> Result<Vec<PathBuf>, ReportError> {
    let io = |path: &Path| {
        let path = path.to_path_buf();
        move |error| ReportError::Io { path, error }
    };
    std::fs::create_dir_all(out_dir).map_err(io(out_dir))?;
    let staging = out_dir.join(format!(".staging-{}", std::process::id()));
    if staging.exists() {
        std::fs::remove_dir_all(&staging).map_err(io(&staging))?;
    }
    std::fs::create_dir_all(&staging).map_err(io(&staging))?;
    for (name, text) in files {
        write_file(&staging.join(name), text)?;
    }
    let mut out = Vec::new();
    for (name, _) in files {
        let dst = out_dir.join(name);
        std::fs::rename(staging.join(name), &dst).map_err(io(&dst))?;
        out.push(dst);
    }
    std::fs::remove_dir_all(&staging).map_err(io(&staging))?;
    Ok(out)
}
