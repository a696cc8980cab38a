//! `ffsm capacity`: the largest payload mass (inertia ∝ mass at fixed geometry) for which the planning loop of paper Fig. 2 returns a feasible plan, by a parallel k-section of the mass range, and the dynamic load-carrying capacity against a uniform torque limit (table, CSV, JSON, SVG).

use crate::CapacityArgs;
use crate::error::CliError;
use crate::output::{outln, write_atomic};
use crate::scenario_io;
use ffsm_planner::Problem;
use ffsm_planner::study::{CAPACITY_FAMILY as FAMILY, CapacityOptions, CapacitySearch, capacity};
use ffsm_report::svg::{Decor, LinePlot, Marker, Series, SeriesLook, Stroke, Style};
use serde_json::{Value, json};
use std::time::Instant;

/// Parses `LO..HI` (kg, 0 < LO < HI).
pub fn parse_mass_range(text: &str) -> Result<(f64, f64), CliError> {
    let bad = |why: String| CliError::BadValue {
        flag: "--mass-range".into(),
        message: format!(
            "{why}; expected LO..HI in kg with 0 < LO < HI, e.g. --mass-range 50..800"
        ),
    };
    let (a, b) = text
        .split_once("..")
        .ok_or_else(|| bad(format!("{text:?} has no `..`")))?;
    let num = |s: &str| {
        s.trim()
            .parse::<f64>()
            .ok()
            .filter(|x| x.is_finite())
            .ok_or_else(|| bad(format!("{s:?} is not a finite number")))
    };
    let (lo, hi) = (num(a)?, num(b)?);
    if !(lo > 0.0 && hi > lo) {
        return Err(bad(format!(
            "{lo}..{hi} is not an increasing range of positive masses"
        )));
    }
    Ok((lo, hi))
}

fn opt(x: Option<f64>) -> Value {
    x.map_or(Value::Null, |v| json!(v))
}

fn search_json(s: &CapacitySearch) -> Value {
    json!({
        "torque_limit": opt(s.torque_limit),
        "capacity": opt(s.capacity),
        "infeasible_at": opt(s.infeasible_at),
        "status": s.status.label(),
        "evaluations": s.evaluations,
        "rounds": s.rounds,
        "non_monotone_rounds": s.non_monotone_rounds,
        "limiting": s.limiting,
        "failures": s.failures.iter().map(|(m, w)| json!({"mass": m, "error": w})).collect::<Vec<_>>(),
    })
}

fn fmt_opt(x: Option<f64>) -> String {
    x.map_or("-".into(), |v| format!("{v:.2}"))
}

/// Runs the command.
pub fn run(a: &CapacityArgs) -> Result<(), CliError> {
    let t0 = Instant::now();
    let problem = scenario_io::load(&a.scenario)?;
    // the capacity varies the payload mass: a scenario without one is a scenario error
    let m_file = problem.payload().map(|p| p.mass).ok_or_else(|| {
        CliError::Scenario(ffsm_planner::PlannerError::Field {
            file: problem.file().to_path_buf(),
            field: "payload".into(),
            reason: "missing: `ffsm capacity` varies the payload's mass, so the scenario needs a payload RON (e.g. `payload: \"../sat6.payload.ron\"`)".into(),
        })
    })?;
    let range = match &a.mass_range {
        Some(t) => parse_mass_range(t)?,
        None => (0.1 * m_file, 4.0 * m_file),
    };
    let tol = match &a.tol {
        Some(t) => {
            let v = crate::parse::parse_list("--tol", t, 1)?[0];
            if v <= 0.0 {
                return Err(CliError::BadValue {
                    flag: "--tol".into(),
                    message: format!("must be > 0 kg, got {v}"),
                });
            }
            v
        }
        None => (range.1 - range.0) / 100.0,
    };
    let limits: Vec<Option<f64>> = match &a.torque_limits {
        None => vec![None],
        Some(t) => {
            let n = t.split(',').count();
            let v = crate::parse::parse_list("--torque-limits", t, n)?;
            if let Some(bad) = v.iter().find(|x| **x <= 0.0) {
                return Err(CliError::BadValue {
                    flag: "--torque-limits".into(),
                    message: format!("every torque limit must be > 0 N·m, got {bad}"),
                });
            }
            v.into_iter().map(Some).collect()
        }
    };
    let k = a
        .points
        .unwrap_or_else(|| rayon::current_num_threads().max(2));
    if k == 0 {
        return Err(CliError::BadValue {
            flag: "--points".into(),
            message: "must be at least 1".into(),
        });
    }
    let mut display = crate::progress::Progress::new(t0);
    display.line(&format!(
        "{}: payload {m_file} kg in the file; searching {:.3}..{:.3} kg down to a bracket of {tol} kg, {k} points per round on {} threads",
        a.scenario.display(),
        range.0,
        range.1,
        rayon::current_num_threads()
    ));
    let mut results = Vec::new();
    for (i, l) in limits.iter().enumerate() {
        let label = l.map_or("scenario torque limits".to_string(), |v| {
            format!("|u| ≤ {v} N·m")
        });
        let prefix = format!("limit {}/{} ({label})", i + 1, limits.len());
        let mut started = false;
        let opts = CapacityOptions {
            range,
            tol,
            points: k,
            torque_limit: *l,
        };
        let s = capacity(&problem, &opts, &mut |r, of, lo, hi| {
            if !started {
                display.start(&prefix, of as u64, "rounds");
                started = true;
            }
            display.update(r as u64, &format!("bracket {lo:.3}..{hi:.3} kg"));
        })?;
        display.finish();
        display.line(&format!(
            "{prefix}: capacity {} kg ({}), {} planning runs",
            fmt_opt(s.capacity),
            s.status.label(),
            s.evaluations,
        ));
        results.push(s);
    }
    let wall = t0.elapsed().as_secs_f64();
    let doc = json!({
        "scenario": problem.name(),
        "scenario_file": a.scenario.display().to_string(),
        "family": FAMILY,
        "payload_mass_file": m_file,
        "mass_range": [range.0, range.1],
        "tol": tol,
        "points_per_round": k,
        "threads": rayon::current_num_threads(),
        "results": results.iter().map(search_json).collect::<Vec<_>>(),
        "wall_time_s": wall,
    });
    if let Some(dir) = &a.out {
        write_outputs(dir, &doc, &results, &problem)?;
    }
    if a.json {
        outln!("{}", serde_json::to_string_pretty(&doc).unwrap_or_default())?;
    } else {
        outln!("== ffsm capacity: {} ==", problem.name())?;
        outln!("family: {FAMILY}")?;
        outln!(
            "range {:.3}..{:.3} kg, tolerance {tol} kg, {k} points per round",
            range.0,
            range.1
        )?;
        outln!(
            "{:>18}  {:>14}  {:>16}  {:>20}  {:>5}",
            "torque limit N·m",
            "capacity kg",
            "infeasible at kg",
            "status",
            "runs"
        )?;
        for s in &results {
            outln!(
                "{:>18}  {:>14}  {:>16}  {:>20}  {:>5}",
                s.torque_limit.map_or("scenario".into(), |v| format!("{v}")),
                fmt_opt(s.capacity),
                fmt_opt(s.infeasible_at),
                s.status.label(),
                s.evaluations
            )?;
            if !s.limiting.is_empty() {
                outln!(
                    "  {:>16}  limited by (violated at the infeasible mass): {}",
                    "",
                    s.limiting.join(", ")
                )?;
            }
            if s.non_monotone_rounds > 0 {
                outln!(
                    "  note: {} round(s) found a feasible mass above an infeasible one",
                    s.non_monotone_rounds
                )?;
            }
            for (m, w) in &s.failures {
                outln!("  note: planning at {m:.3} kg failed (counted infeasible): {w}")?;
            }
        }
        outln!("wall time {wall:.2} s")?;
        if let Some(dir) = &a.out {
            outln!(
                "wrote capacity.json, capacity.csv{} to {}",
                if results.len() >= 2 {
                    ", capacity.svg"
                } else {
                    ""
                },
                dir.display()
            )?;
        }
    }
    Ok(())
}

fn write_outputs(
    dir: &std::path::Path,
    doc: &Value,
    results: &[CapacitySearch],
    problem: &Problem,
) -> Result<(), CliError> {
    std::fs::create_dir_all(dir).map_err(|source| CliError::Write {
        path: dir.to_path_buf(),
        source,
    })?;
    let io = |p: &std::path::Path| {
        let path = p.to_path_buf();
        move |source| CliError::Write { path, source }
    };
    let p = dir.join("capacity.json");
    write_atomic(&p, |w| {
        writeln!(
            w,
            "{}",
            serde_json::to_string_pretty(doc).unwrap_or_default()
        )
        .map_err(io(&p))
    })?;
    let p = dir.join("capacity.csv");
    write_atomic(&p, |w| {
        writeln!(w, "torque_limit,capacity,infeasible_at,status,evaluations").map_err(io(&p))?;
        for s in results {
            let f = |x: Option<f64>| x.map_or(String::new(), |v| format!("{v}"));
            writeln!(
                w,
                "{},{},{},{},{}",
                f(s.torque_limit),
                f(s.capacity),
                f(s.infeasible_at),
                s.status.label(),
                s.evaluations
            )
            .map_err(io(&p))?;
        }
        Ok(())
    })?;
    if let Some(svg) = capacity_svg(problem.name(), results) {
        let p = dir.join("capacity.svg");
        write_atomic(&p, |w| w.write_all(svg.as_bytes()).map_err(io(&p)))?;
    }
    Ok(())
}

/// The capacity plot, when at least two searches have a torque limit: against the limit, the
/// largest feasible mass of each search ("capacity (feasible)": filled markers, solid line,
/// labels below) and the smallest infeasible one above it (the bracket's infeasible side,
/// "infeasible above": hollow red markers, dashed, labels above), each point labelled with its
/// mass in kg; a search whose end is open (no feasible or no infeasible mass in the
/// range) has no point on that side.
pub fn capacity_svg(name: &str, results: &[CapacitySearch]) -> Option<String> {
    let with_limit: Vec<(f64, &CapacitySearch)> = results
        .iter()
        .filter_map(|s| Some((s.torque_limit?, s)))
        .collect();
    if with_limit.len() < 2 {
        return None;
    }
    let side = |pick: fn(&CapacitySearch) -> Option<f64>| -> (Vec<f64>, Vec<f64>, Vec<String>) {
        let pts: Vec<(f64, f64)> = with_limit
            .iter()
            .filter_map(|(l, s)| Some((*l, pick(s)?)))
            .collect();
        (
            pts.iter().map(|p| p.0).collect(),
            pts.iter().map(|p| p.1).collect(),
            pts.iter().map(|p| format!("{:.2} kg", p.1)).collect(),
        )
    };
    let (fx, fy, fl) = side(|s| s.capacity);
    let (ix, iy, il) = side(|s| s.infeasible_at);
    let plot = LinePlot {
        title: format!("{name}: payload capacity against torque limit"),
        x_label: "torque limit |u| ≤ L (N·m)".into(),
        y_label: "payload mass (kg)".into(),
        series: vec![
            Series {
                name: "capacity (feasible)".into(),
                x: fx,
                y: fy,
                dashed: false,
            },
            Series {
                name: "infeasible above".into(),
                x: ix,
                y: iy,
                dashed: true,
            },
        ],
    };
    let decor = Decor {
        looks: vec![
            SeriesLook {
                marker: Some(Marker::Dot),
                point_labels: fl,
                labels_below: true,
                ..SeriesLook::default()
            },
            SeriesLook {
                color: Some("#d62728"),
                stroke: Some(Stroke::Dashed),
                marker: Some(Marker::Ring),
                point_labels: il,
                ..SeriesLook::default()
            },
        ],
        ..Decor::default()
    };
    Some(plot.to_svg_decorated(&Style::default(), &decor))
}
