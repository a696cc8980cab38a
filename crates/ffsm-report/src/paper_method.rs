//! The paper-method-alone section of a report: the Fig. 2 loop with eq. 29 and the time-varying R(t) of eq. 30 on the desired path without re-planning, over an R sweep (`ffsm_planner::study::paper_method_alone`), as a report.md table and summary.json's `paper_method_alone`.

use ffsm_planner::study::PaperMethodRun;
use serde_json::json;
use std::fmt::Write as _;

/// One R scale of the sweep, as reported.
#[derive(Debug, Clone, PartialEq)]
pub struct PaperMethodRow {
    /// The factor on the scenario's initial R and ξ_R.
    pub r_scale: f64,
    /// The returned plan's metrics as summary.json keys (`None` when the loop stopped).
    pub metrics: Option<serde_json::Value>,
    /// The returned plan met every constraint.
    pub feasible: bool,
    /// Peak |τ| and energy over the desired path's.
    pub ratios: Option<(f64, f64)>,
    /// Max end-effector position (m) and orientation (deg) errors.
    pub ee_errors: Option<(f64, f64)>,
    /// Iterations run and the returned one (1-based).
    pub iterations: (usize, usize),
    /// The smallest and largest R(t) entry of the returned iteration's profile, if it had one.
    pub r_range: Option<(f64, f64)>,
    /// Why the loop stopped, if it did.
    pub failure: Option<String>,
}

/// The section: one row per R scale, and the wall time.
#[derive(Debug, Clone, Default)]
pub struct PaperMethod {
    /// The rows, in sweep order.
    pub rows: Vec<PaperMethodRow>,
    /// Wall time of the sweep (s).
    pub wall_time_s: f64,
}

impl PaperMethod {
    /// The section of a sweep's runs.
    pub fn from_runs(runs: &[PaperMethodRun], wall_time_s: f64) -> Self {
        let rows = runs
            .iter()
            .map(|r| match &r.result {
                Ok(p) => {
                    let it = p.best_iteration();
                    let m = &it.metrics;
                    let r_range = it.weights.r_profile.as_ref().map(|prof| {
                        prof.iter()
                            .flatten()
                            .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &x| {
                                (lo.min(x), hi.max(x))
                            })
                    });
                    PaperMethodRow {
                        r_scale: r.r_scale,
                        metrics: Some(json!({
                            "r_scale": r.r_scale,
                            "constraints_satisfied": p.feasible,
                            "iterations": p.iterations.len(),
                            "best_iteration": p.best + 1,
                            "max_torque_desired": m.max_torque_desired,
                            "max_torque_actual": m.max_torque_actual,
                            "energy_desired": m.energy_desired,
                            "energy_actual": m.energy_actual,
                            "torque_ratio": m.max_torque_actual / m.max_torque_desired,
                            "energy_ratio": m.energy_actual / m.energy_desired,
                            "max_ee_position_error": m.max_ee_position_error,
                            "max_ee_orientation_error_deg": m.max_ee_orientation_error_deg,
                            "max_base_angular_rate_deg_s": m.max_base_angular_rate_deg_s,
                            "final_max_joint_rate_deg_s": m.final_max_joint_rate_deg_s,
                            "cost_J": m.cost_j,
                            "r_profile_range": r_range.map(|(a, b)| [a, b]),
                            "aborted": p.aborted,
                        })),
                        feasible: p.feasible,
                        ratios: Some((
                            m.max_torque_actual / m.max_torque_desired,
                            m.energy_actual / m.energy_desired,
                        )),
                        ee_errors: Some((m.max_ee_position_error, m.max_ee_orientation_error_deg)),
                        iterations: (p.iterations.len(), p.best + 1),
                        r_range,
                        failure: p.aborted.clone(),
                    }
                }
                Err(e) => PaperMethodRow {
                    r_scale: r.r_scale,
                    metrics: None,
                    feasible: false,
                    ratios: None,
                    ee_errors: None,
                    iterations: (0, 0),
                    r_range: None,
                    failure: Some(e.to_string()),
                },
            })
            .collect();
        PaperMethod { rows, wall_time_s }
    }

    /// The feasible row with the least peak-torque ratio, if any.
    pub fn best(&self) -> Option<&PaperMethodRow> {
        self.rows
            .iter()
            .filter(|r| r.feasible && r.ratios.is_some())
            .min_by(|a, b| {
                let (x, y) = (a.ratios.unwrap_or_default(), b.ratios.unwrap_or_default());
                x.0.total_cmp(&y.0)
            })
    }

    /// summary.json's `paper_method_alone`: the best feasible row's metrics (the main run's
    /// metric keys, plus `r_scale`, `torque_ratio`, `energy_ratio`, `r_profile_range`; null when
    /// no R scale gave a feasible plan) and `sweep`, every row's.
    pub fn json(&self) -> serde_json::Value {
        json!({
            "best": self.best().and_then(|r| r.metrics.clone()),
            "sweep": self.rows.iter().map(|r| r.metrics.clone().unwrap_or_else(|| json!({
                "r_scale": r.r_scale,
                "failure": r.failure,
            }))).collect::<Vec<_>>(),
            "wall_time_s": self.wall_time_s,
        })
    }

    /// The report.md section (empty without rows).
    pub fn markdown(&self) -> String {
        let mut o = String::new();
        if self.rows.is_empty() {
            return o;
        }
        let _ = writeln!(o, "## The paper's method alone (no re-planning)\n");
        let _ = writeln!(
            o,
            "The Fig. 2 loop on the desired path as it is: the scenario's SDRE controller, eq. 29 for S, and eq. 30 as a time-varying R(t) along each run, computed from the previous iteration's torque profile and smoothed (running minimum, then running mean, of the margin over a window; docs/reproduction.md \"The paper's method alone\"), for initial R and ξ_R scaled together ({:.1} s in all). The loop stops at its first feasible run, as the paper's Fig. 2 does.\n",
            self.wall_time_s
        );
        let _ = writeln!(
            o,
            "| R, ξ_R × | peak τ actual/desired | E actual/desired | max EE pos (m) | max EE ori (deg) | feasible | iterations (returned) | R(t) range of the returned run |"
        );
        let _ = writeln!(o, "|---|---|---|---|---|---|---|---|");
        for r in &self.rows {
            match (r.ratios, r.ee_errors) {
                (Some((t, e)), Some((p, d))) => {
                    let _ = writeln!(
                        o,
                        "| {} | {t:.4} | {e:.4} | {p:.4} | {d:.3} | {} | {} ({}) | {} |",
                        r.r_scale,
                        r.feasible,
                        r.iterations.0,
                        r.iterations.1,
                        r.r_range
                            .map_or("constant (first run)".into(), |(a, b)| format!(
                                "{a:.3e} … {b:.3e}"
                            ))
                    );
                }
                _ => {
                    let _ = writeln!(
                        o,
                        "| {} | stopped: {} | | | | false | | |",
                        r.r_scale,
                        r.failure.as_deref().unwrap_or_default()
                    );
                }
            }
        }
        let _ = writeln!(o);
        match self.best() {
            Some(b) => {
                let (t, e) = b.ratios.unwrap_or_default();
                let _ = writeln!(
                    o,
                    "Best feasible: R, ξ_R × {}: peak torque {:.4}, energy {:.4} of the desired path's.\n",
                    b.r_scale, t, e
                );
            }
            None => {
                let _ = writeln!(o, "No R scale gave a feasible plan.\n");
            }
        }
        o
    }
}
