//! `ffsm plan`: runs the planning loop of paper Fig. 2 on a scenario file and writes the same report as `cargo xtask reproduce` (report.md, summary.json, CSVs, SVGs) through ffsm-report.

use crate::PlanArgs;
use crate::error::CliError;
use crate::output::outln;
use crate::scenario_io;
use ffsm_planner::study::{FRONT_FRACTIONS, front, run_study, tradeoff_and_ablations};
use ffsm_planner::{
    Motions, PlanResult, Problem, Progress, from_spec, plan_prepared, prepare_motions,
};
use ffsm_report::{
    Front, FrontPoint, ReportInput, StudyTables, TradeoffPoint, summary_json, write_report,
};
use serde_json::json;
use std::time::Instant;

/// Progress on stderr (crate::progress): one line per stage and iteration, a bar per
/// closed-loop run (indicatif on a terminal, a few plain lines otherwise).
pub fn progress_printer(label: String, t0: Instant) -> impl FnMut(Progress) {
    let mut display = crate::progress::Progress::new(t0);
    let mut current: Option<usize> = None;
    move |p| match p {
        Progress::Stage(s) | Progress::IterationDone(s) => {
            display.finish();
            current = None;
            display.line(&format!("{label}: {s}"));
        }
        Progress::Step { iteration, k, of } => {
            if current != Some(iteration) {
                current = Some(iteration);
                display.start(&format!("{label}: run {iteration}"), of as u64, "samples");
            }
            display.update(k as u64, "");
            if k == of {
                display.finish();
                current = None;
            }
        }
    }
}

/// Prepares the motions of `pb` and runs the planning loop on them, with a stderr progress
/// display.
pub fn run_plan(pb: &Problem, t0: Instant) -> Result<(Motions, PlanResult), CliError> {
    let mut pr = progress_printer("plan".into(), t0);
    let motions = prepare_motions(pb, &mut pr)?;
    let mut controller = from_spec(pb.model(), pb.controller())?;
    let res = plan_prepared(pb, controller.as_mut(), &motions, &mut pr)?;
    Ok((motions, res))
}

/// The trade-off and ablation runs of a plan ([`tradeoff_and_ablations`], in parallel), as
/// report tables, with a stage line per run on stderr.
pub fn run_tradeoff_study(
    pb: &Problem,
    res: &PlanResult,
    motions: &Motions,
    t0: Instant,
) -> Result<StudyTables, CliError> {
    let no_replan = motions.without_replan();
    let runs = tradeoff_and_ablations(pb, res, motions, &no_replan)?;
    let lines = std::sync::Mutex::new(());
    let results = run_study(&runs, &|label, p| {
        if let Progress::Stage(s) | Progress::IterationDone(s) = p {
            let _guard = lines.lock();
            eprintln!("[{:6.1} s] {label}: {s}", t0.elapsed().as_secs_f64());
        }
    });
    Ok(StudyTables::from_results(results))
}

/// Runs the command.
pub fn run(a: &PlanArgs) -> Result<(), CliError> {
    let t0 = Instant::now();
    let loaded = scenario_io::load(&a.scenario)?;
    let mass = a
        .payload_mass
        .as_deref()
        .map(|s| crate::parse::parse_list("--payload-mass", s, 1).map(|v| v[0]))
        .transpose()?;
    let limit = a
        .torque_limit
        .as_deref()
        .map(|s| crate::parse::parse_list("--torque-limit", s, 1).map(|v| v[0]))
        .transpose()?;
    let sc = scenario_io::variant(&loaded, mass, limit)?;
    eprintln!(
        "[{:6.1} s] loaded {} ({} joints{})",
        t0.elapsed().as_secs_f64(),
        a.scenario.display(),
        sc.n(),
        sc.model()
            .payload()
            .map_or(String::new(), |p| format!(", payload {} kg", p.mass))
    );
    let (motions, res) = run_plan(&sc, t0)?;
    let wall = t0.elapsed().as_secs_f64();
    let mut study = if a.study {
        run_tradeoff_study(&sc, &res, &motions, t0)?
    } else {
        StudyTables::default()
    };
    if a.study {
        study.tradeoff.insert(
            0,
            TradeoffPoint::from_plan("scenario as given".into(), &res),
        );
    }
    let front_t0 = Instant::now();
    let front_points = if a.front {
        let lines = std::sync::Mutex::new(());
        let runs = front(&sc, &motions.desired, &FRONT_FRACTIONS, &|label, p| {
            if let Progress::Stage(s) | Progress::IterationDone(s) = p {
                let _guard = lines.lock();
                eprintln!("[{:6.1} s] {label}: {s}", t0.elapsed().as_secs_f64());
            }
        })?;
        let (points, failed) = FrontPoint::from_runs(&runs);
        study.failed.extend(failed);
        points
    } else {
        Vec::new()
    };
    let mut notes = vec![format!(
        "written by `ffsm plan {}`; wall time {wall:.2} s",
        a.scenario.display()
    )];
    if let Some(m) = mass {
        notes.push(format!(
            "payload mass set to {m} kg by --payload-mass (inertia scaled with it)"
        ));
    }
    if let Some(l) = limit {
        notes.push(format!("torque limits set to ±{l} N·m by --torque-limit"));
    }
    notes.extend(study.failed);
    let input = ReportInput {
        wall_time_s: wall,
        tradeoff: study.tradeoff,
        ablations: study.ablations,
        front: Front {
            points: front_points,
            wall_time_s: front_t0.elapsed().as_secs_f64(),
        },
        notes,
        ..ReportInput::new(&sc, &res)
    };
    let files = write_report(&a.out, &input)?;
    let m = &res.best_iteration().metrics;
    if a.json {
        let mut v = summary_json(&input);
        if let Some(o) = v.as_object_mut() {
            o.insert("out_dir".into(), json!(a.out.display().to_string()));
            o.insert(
                "files".into(),
                json!(
                    files
                        .iter()
                        .filter_map(|f| f.file_name().map(|n| n.to_string_lossy().into_owned()))
                        .collect::<Vec<_>>()
                ),
            );
            o.insert(
                "payload_mass".into(),
                json!(sc.model().payload().map(|p| p.mass)),
            );
            o.insert("u_max".into(), json!(sc.limits().u_max));
        }
        outln!("{}", serde_json::to_string_pretty(&v).unwrap_or_default())?;
    } else {
        outln!("== ffsm plan: {} ==", sc.name())?;
        outln!("controller               : {}", res.controller.description)?;
        outln!(
            "iterations               : {} (returned: {}), constraints satisfied: {}",
            res.iterations.len(),
            res.best + 1,
            res.feasible
        )?;
        outln!(
            "peak torque desired/actual: {:.3} / {:.3} N·m",
            m.max_torque_desired,
            m.max_torque_actual
        )?;
        outln!(
            "energy E_actual/E_desired: {:.2} %",
            100.0 * m.energy_actual / m.energy_desired
        )?;
        outln!(
            "max EE error             : {:.5} m / {:.4} deg",
            m.max_ee_position_error,
            m.max_ee_orientation_error_deg
        )?;
        outln!(
            "max base angular rate    : {:.4} deg/s",
            m.max_base_angular_rate_deg_s
        )?;
        for c in res.best_iteration().report.violations() {
            // in the constraint's own unit, as the header lines above
            let (scale, unit) = ffsm_report::constraint_unit(&sc, c.kind, c.index);
            outln!(
                "violated                 : {} [{}, 1-based]: worst {:.4} {unit} vs limit {:.4} {unit} at t = {:.2} s",
                c.kind.label(),
                c.index + 1,
                c.worst_value * scale,
                c.limit * scale,
                c.worst_time
            )?;
        }
        if let Some(step) = ffsm_report::next_step(&sc, &res) {
            outln!("what to do               : {step}")?;
        }
        outln!("wall time                : {wall:.2} s")?;
        outln!("wrote {} files to {}", files.len(), a.out.display())?;
    }
    if res.feasible {
        Ok(())
    } else {
        Err(CliError::Infeasible(format!(
            "{}: no feasible plan within the budget of {} iteration(s) ({} ran to the end{}); the best one is written to {}",
            a.scenario.display(),
            sc.max_iterations(),
            res.iterations.len(),
            res.aborted
                .as_ref()
                .map_or(String::new(), |s| format!("; {s}")),
            a.out.display()
        )))
    }
}
