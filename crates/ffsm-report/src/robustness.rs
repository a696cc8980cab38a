//! The robustness section of a report: each controller's run under each model error of the truth (`ffsm_planner::study::robustness`), as a report.md table, the `robustness` list of summary.json and `robustness.svg`.

use crate::svg::{self, LinePlot, Scale, Series};
use ffsm_planner::study::{RobustnessController, RobustnessRun};
use serde_json::json;
use std::fmt::Write as _;

/// Robustness plot file name (written when the section has rows).
pub const ROBUSTNESS_SVG: &str = "robustness.svg";

/// One (perturbation, controller) run of the robustness study, as reported.
#[derive(Debug, Clone, PartialEq)]
pub struct RobustnessRow {
    /// The perturbation's label.
    pub perturbation: String,
    /// The controller's name ([`RobustnessController::label`]).
    pub controller: &'static str,
    /// Max end-effector position error (m), `None` when the run stopped.
    pub max_ee_position_error: Option<f64>,
    /// Max end-effector orientation error (deg), `None` when the run stopped.
    pub max_ee_orientation_error_deg: Option<f64>,
    /// Peak commanded |τ| over the desired path's, `None` when the run stopped.
    pub torque_ratio: Option<f64>,
    /// Within the eq. 28 tolerances at every sample.
    pub within_tolerance: bool,
    /// Why the run stopped (a divergence, a solver failure), if it did.
    pub failure: Option<String>,
}

/// The robustness section: rows in the study's order, the tolerances and the wall time.
#[derive(Debug, Clone, Default)]
pub struct Robustness {
    /// The rows (perturbation, then controller).
    pub rows: Vec<RobustnessRow>,
    /// The eq. 28 tolerances (m, deg).
    pub tolerances: (f64, f64),
    /// Wall time of the study (s).
    pub wall_time_s: f64,
}

impl Robustness {
    /// The section of a study's runs.
    pub fn from_runs(runs: &[RobustnessRun], tolerances: (f64, f64), wall_time_s: f64) -> Self {
        let rows = runs
            .iter()
            .map(|r| {
                let within_tolerance = r.within_tolerance();
                match &r.result {
                    Ok(p) => {
                        let m = &p.best_iteration().metrics;
                        RobustnessRow {
                            perturbation: r.perturbation.clone(),
                            controller: r.controller.label(),
                            max_ee_position_error: Some(m.max_ee_position_error),
                            max_ee_orientation_error_deg: Some(m.max_ee_orientation_error_deg),
                            torque_ratio: Some(m.max_torque_actual / m.max_torque_desired),
                            within_tolerance,
                            failure: None,
                        }
                    }
                    Err(e) => RobustnessRow {
                        perturbation: r.perturbation.clone(),
                        controller: r.controller.label(),
                        max_ee_position_error: None,
                        max_ee_orientation_error_deg: None,
                        torque_ratio: None,
                        within_tolerance: false,
                        failure: Some(e.to_string()),
                    },
                }
            })
            .collect();
        Robustness {
            rows,
            tolerances,
            wall_time_s,
        }
    }

    /// summary.json's `robustness` list: `{perturbation, controller, max_ee_position_error,
    /// max_ee_orientation_error_deg, torque_ratio, within_tolerance, failure}` (numbers null when
    /// the run stopped).
    pub fn json(&self) -> serde_json::Value {
        json!(
            self.rows
                .iter()
                .map(|r| json!({
                    "perturbation": r.perturbation,
                    "controller": r.controller,
                    "max_ee_position_error": r.max_ee_position_error,
                    "max_ee_orientation_error_deg": r.max_ee_orientation_error_deg,
                    "torque_ratio": r.torque_ratio,
                    "within_tolerance": r.within_tolerance,
                    "failure": r.failure,
                }))
                .collect::<Vec<_>>()
        )
    }

    /// The report.md section (empty without rows): one table row per perturbation, one column
    /// per controller, then the stopped runs with their messages.
    pub fn markdown(&self) -> String {
        let mut o = String::new();
        if self.rows.is_empty() {
            return o;
        }
        let controllers: Vec<&'static str> = RobustnessController::ALL
            .iter()
            .map(|c| c.label())
            .filter(|c| self.rows.iter().any(|r| r.controller == *c))
            .collect();
        let _ = writeln!(o, "## Robustness to model error\n");
        let _ = writeln!(
            o,
            "The truth simulator differs from the model the controller and the planner use (the scenario section `truth`, docs/reproduction.md \"Model error of the truth\"); every controller tracks the same planned path with the main plan's weights, one run each ({:.1} s in all). Each cell: max end-effector position error (m) / orientation error (deg), peak commanded torque over the desired path's, and ✓ when within the tolerances ({} m, {}°) at every sample. The plot is [{ROBUSTNESS_SVG}]({ROBUSTNESS_SVG}).\n",
            self.wall_time_s, self.tolerances.0, self.tolerances.1
        );
        let _ = writeln!(o, "| perturbation | {} |", controllers.join(" | "));
        let _ = writeln!(o, "|---|{}", "---|".repeat(controllers.len()));
        let mut perturbations: Vec<&str> = Vec::new();
        for r in &self.rows {
            if !perturbations.contains(&r.perturbation.as_str()) {
                perturbations.push(&r.perturbation);
            }
        }
        for p in &perturbations {
            let cells: Vec<String> = controllers
                .iter()
                .map(|c| {
                    match self
                        .rows
                        .iter()
                        .find(|r| r.perturbation == *p && r.controller == *c)
                    {
                        Some(RobustnessRow {
                            max_ee_position_error: Some(e),
                            max_ee_orientation_error_deg: Some(d),
                            torque_ratio: Some(t),
                            within_tolerance,
                            ..
                        }) => format!(
                            "{e:.4} / {d:.3}, τ {t:.3} {}",
                            if *within_tolerance { "✓" } else { "✗" }
                        ),
                        Some(_) => "stopped ✗".into(),
                        None => "—".into(),
                    }
                })
                .collect();
            let _ = writeln!(o, "| {p} | {} |", cells.join(" | "));
        }
        let _ = writeln!(o);
        for r in self.rows.iter().filter(|r| r.failure.is_some()) {
            let msg = r.failure.as_deref().unwrap_or_default();
            let short: String = msg.split(": state X").next().unwrap_or(msg).into();
            let _ = writeln!(o, "- {}, {}: {short}", r.perturbation, r.controller);
        }
        let _ = writeln!(o);
        o
    }

    /// The plot: each controller's max end-effector position error against the payload mass
    /// error (the nominal run at 0 %), log y, with the tolerance line; stopped runs are left out.
    pub fn svg(&self) -> String {
        let mass = |label: &str| -> Option<f64> {
            if label == "nominal" {
                return Some(0.0);
            }
            label
                .strip_prefix("payload mass ")?
                .strip_suffix(" %")?
                .parse()
                .ok()
        };
        let mut series = Vec::new();
        let mut xs = Vec::new();
        for c in RobustnessController::ALL {
            let mut pts: Vec<(f64, f64)> = self
                .rows
                .iter()
                .filter(|r| r.controller == c.label())
                .filter_map(|r| Some((mass(&r.perturbation)?, r.max_ee_position_error?)))
                .collect();
            pts.sort_by(|a, b| a.0.total_cmp(&b.0));
            xs.extend(pts.iter().map(|p| p.0));
            if !pts.is_empty() {
                series.push(Series {
                    name: c.label().into(),
                    x: pts.iter().map(|p| p.0).collect(),
                    y: pts.iter().map(|p| p.1).collect(),
                    dashed: c == RobustnessController::OpenLoop,
                });
            }
        }
        let lo = xs.iter().copied().fold(f64::INFINITY, f64::min);
        let hi = xs.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        if lo.is_finite() && hi.is_finite() {
            series.push(Series {
                name: format!("tolerance {} m", self.tolerances.0),
                x: vec![lo, hi],
                y: vec![self.tolerances.0; 2],
                dashed: true,
            });
        }
        LinePlot {
            title: "Robustness: end-effector error under payload mass error".into(),
            x_label: "payload mass error of the truth (%)".into(),
            y_label: "max EE position error (m)".into(),
            series,
        }
        .to_svg_styled(&svg::Style {
            x: Scale::Linear,
            y: Scale::Log10,
            markers: true,
        })
    }
}
