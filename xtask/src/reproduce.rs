//! `cargo xtask reproduce [--out DIR]`: the paper's 7-DOF case end to end — loads robots/scenarios/paper-7dof.ron, runs the planning loop of Fig. 2 (SDRE on the reduced model, truth = full free-floating simulator), a trade-off study (R scaled, and the computed-torque baseline), and writes the report (default target/reproduce/).

use ffsm_planner::study::{
    FRONT_FRACTIONS, PAPER_METHOD_R_SCALES, RobustnessController, front, paper_method_alone,
    robustness, run_study, standard_perturbations, tradeoff_and_ablations,
};
use ffsm_planner::{PlanResult, Problem, Progress, from_spec, plan_prepared, prepare_motions};
use ffsm_report::{
    Front, FrontPoint, PaperFigures, PaperMethod, ReportInput, Robustness, StudyTables,
    TradeoffPoint, write_report,
};
use std::path::PathBuf;
use std::time::Instant;

/// Stages of the reproduction that are not built or not run here; printed and written to the
/// report, never faked.
const NOT_BUILT: &[&str] = &[
    "payload capacity is not run here (minutes on a 2-core machine; a measured run is in docs/getting-started.md): `ffsm capacity robots/scenarios/paper-7dof.ron`",
    "the paper's own desired path (Figs. 4-5) is not given numerically: the scenario's joint-space quintic (docs/reproduction.md, \"Reproduction scenario\") is used instead",
];

/// `cargo xtask reproduce --help`.
pub(crate) const USAGE: &str = "cargo xtask reproduce [--out DIR]
The paper's 7-DOF case end to end: the planning loop with the re-planning, the trade-off and
ablation runs, the trade-off front, the paper's method alone and the robustness study; writes the
report (report.md, summary.json, CSVs, SVGs, animation.html) and the front's runs.
  --out DIR  report directory (default target/reproduce; relative to where it is started)";

/// The paper's claims that `reproduce` guards: the peak torque and the energy of the returned
/// plan relative to the desired path's must not exceed these (paper Section 5: about 15 % less
/// peak torque, 82.01 % of the energy), and the plan must be feasible.
pub const CLAIM_TORQUE_RATIO: f64 = 0.85;
/// See [`CLAIM_TORQUE_RATIO`].
pub const CLAIM_ENERGY_RATIO: f64 = 0.82;

/// The paper's reported figures (Section 5), for the report's comparison table.
fn paper_figures() -> PaperFigures {
    PaperFigures {
        source: "paper (Section 5)".into(),
        max_torque_desired: 413.26,
        max_torque_actual: 354.73,
        energy_ratio: 0.8201,
        max_ee_position_error: 0.0167,
        max_ee_orientation_error_deg: 1.078,
        // 0.3926 is the paper's number, not π/8.
        #[allow(clippy::approx_constant)]
        final_ee_error: [0.0039, 0.0040, 0.0170, 0.3926, 0.4061, 0.2086],
        base_rate_limit_deg_s: 1.0,
        final_max_joint_rate_deg_s: 0.0931,
        caveat: "The paper's desired path is not given numerically; this run's desired path is the scenario's (docs/reproduction.md, \"Reproduction scenario\"), so the desired-path peak differs from the paper's.".into(),
    }
}

/// Whether a plan meets the paper's claims ([`CLAIM_TORQUE_RATIO`], [`CLAIM_ENERGY_RATIO`],
/// feasible); the reasons it does not.
pub fn claim_failures(r: &PlanResult) -> Vec<String> {
    let m = &r.best_iteration().metrics;
    let torque = m.max_torque_actual / m.max_torque_desired;
    let energy = m.energy_actual / m.energy_desired;
    let mut out = Vec::new();
    if !r.feasible {
        out.push("the returned plan violates a constraint".to_string());
    }
    if torque.is_nan() || torque > CLAIM_TORQUE_RATIO {
        out.push(format!(
            "peak torque ratio {torque:.4} is above the paper's claim {CLAIM_TORQUE_RATIO}"
        ));
    }
    if energy.is_nan() || energy > CLAIM_ENERGY_RATIO {
        out.push(format!(
            "energy ratio {energy:.4} is above the paper's claim {CLAIM_ENERGY_RATIO}"
        ));
    }
    out
}

fn workspace_root() -> PathBuf {
    // xtask/ lives directly under the workspace root.
    let manifest = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    match manifest.parent() {
        Some(root) => root.to_path_buf(),
        None => manifest.join(".."),
    }
}

/// CPU time (user + system) of this process, all threads including finished ones, in seconds,
/// from /proc/self/stat fields 14-15 (utime, stime; clock ticks, taken as USER_HZ = 100, the
/// Linux value on x86-64); None where that file does not exist.
fn cpu_seconds() -> Option<f64> {
    let s = std::fs::read_to_string("/proc/self/stat").ok()?;
    // The command name (field 2) is in parentheses and may contain spaces: split after it.
    let rest = &s[s.rfind(')')? + 1..];
    let f: Vec<&str> = rest.split_whitespace().collect();
    // rest starts at field 3 (state): utime = field 14 → index 11, stime = field 15 → index 12.
    let utime: f64 = f.get(11)?.parse().ok()?;
    let stime: f64 = f.get(12)?.parse().ok()?;
    Some((utime + stime) / 100.0)
}

/// Progress on stderr: stage lines, and one carriage-return progress line per closed-loop run.
fn progress_printer(label: String, t0: Instant) -> impl FnMut(Progress) {
    move |p| match p {
        Progress::Stage(s) | Progress::IterationDone(s) => {
            eprintln!("\r[{:6.1} s] {label}: {s}", t0.elapsed().as_secs_f64())
        }
        Progress::Step { iteration, k, of } => {
            let frac = if of == 0 { 1.0 } else { k as f64 / of as f64 };
            let filled = (frac * 30.0).round() as usize;
            eprint!(
                "\r[{:6.1} s] {label}: run {iteration} [{}{}] {:5.1} %",
                t0.elapsed().as_secs_f64(),
                "#".repeat(filled),
                "-".repeat(30 - filled.min(30)),
                100.0 * frac
            );
            if k == of {
                eprintln!();
            }
        }
    }
}

/// Runs the task.
pub fn run(args: &[String]) -> Result<(), String> {
    // Paths in messages, the report and summary.json are relative to the workspace root (no
    // machine's absolute path in the output): the task runs from there; a relative --out is
    // taken from the directory it was started in.
    let root = workspace_root();
    let start = std::env::current_dir().map_err(|e| format!("current directory: {e}"))?;
    std::env::set_current_dir(&root).map_err(|e| format!("{}: {e}", root.display()))?;
    let mut out = PathBuf::from("target/reproduce");
    let mut it = args.iter();
    while let Some(a) = it.next() {
        match a.as_str() {
            "--out" => out = start.join(it.next().ok_or("--out needs a directory")?),
            other => {
                return Err(format!("unknown argument `{other}`\nusage: {USAGE}"));
            }
        }
    }
    let t0 = Instant::now();
    let cpu0 = cpu_seconds();
    let path = PathBuf::from("robots/scenarios/paper-7dof.ron");
    let sc = Problem::from_ron_file(&path).map_err(|e| e.to_string())?;
    eprintln!(
        "[{:6.1} s] loaded {}",
        t0.elapsed().as_secs_f64(),
        path.display()
    );
    let motions = prepare_motions(&sc, &mut progress_printer("plan".into(), t0))
        .map_err(|e| e.to_string())?;
    let mut controller = from_spec(sc.model(), sc.controller()).map_err(|e| e.to_string())?;
    let res = plan_prepared(
        &sc,
        controller.as_mut(),
        &motions,
        &mut progress_printer("plan".into(), t0),
    )
    .map_err(|e| e.to_string())?;
    let main_wall = t0.elapsed().as_secs_f64();
    let frac = sc.replan().map_or(0.0, |r| r.tolerance_fraction);

    let no_replan = motions.without_replan();
    let lines = std::sync::Mutex::new(());
    // The trade-off front (ffsm_planner::study::front): both objectives at every fraction, run
    // first and alone, so that its wall time is the front's own.
    let front_t0 = std::time::Instant::now();
    let front_runs = front(&sc, &motions.desired, &FRONT_FRACTIONS, &|label, p| {
        if let Progress::Stage(s) | Progress::IterationDone(s) = p {
            let _guard = lines.lock();
            eprintln!("[{:6.1} s] {label}: {s}", t0.elapsed().as_secs_f64());
        }
    })
    .map_err(|e| e.to_string())?;
    let front_wall = front_t0.elapsed().as_secs_f64();
    let (front_points, front_failed) = FrontPoint::from_runs(&front_runs);

    // The side studies of ffsm_planner::study, side by side (rayon::join over their parallel
    // runs, so that the paper method's long Fig. 2 loops and the many short robustness runs fill
    // both cores): the trade-off and ablation runs; the paper's method alone (the Fig. 2 loop
    // with eq. 29 and the time-varying R(t) of eq. 30 on the desired path, over an R sweep); the
    // robustness of every controller on the re-planned path under each perturbation of the
    // truth. Stage lines only (the workers' progress bars would garble each other). Each
    // section's wall time is its own branch's, while sharing the machine with the others.
    let stage_lines = |label: &str, p: Progress| {
        if let Progress::Stage(s) | Progress::IterationDone(s) = p {
            let _guard = lines.lock();
            eprintln!("[{:6.1} s] {label}: {s}", t0.elapsed().as_secs_f64());
        }
    };
    let runs =
        tradeoff_and_ablations(&sc, &res, &motions, &no_replan).map_err(|e| e.to_string())?;
    let perturbations = standard_perturbations(&sc, &motions.desired);
    let (results, (pm, rob)) = rayon::join(
        || run_study(&runs, &stage_lines),
        || {
            rayon::join(
                || {
                    let t = Instant::now();
                    let r =
                        paper_method_alone(&sc, &no_replan, &PAPER_METHOD_R_SCALES, &stage_lines);
                    (r, t.elapsed().as_secs_f64())
                },
                || {
                    let t = Instant::now();
                    let r = robustness(
                        &sc,
                        &res,
                        &motions,
                        &perturbations,
                        &RobustnessController::ALL,
                        &stage_lines,
                    );
                    (r, t.elapsed().as_secs_f64())
                },
            )
        },
    );
    let study = StudyTables::from_results(results);
    for f in &study.failed {
        eprintln!("[{:6.1} s] {f}", t0.elapsed().as_secs_f64());
    }
    let mut tradeoff = vec![TradeoffPoint::from_plan(
        format!("scenario as given (re-planning within {frac} × tolerance)"),
        &res,
    )];
    tradeoff.extend(study.tradeoff);
    let ablations = study.ablations;
    let mut failed = study.failed;
    failed.extend(front_failed);

    let (pm_runs, pm_wall) = pm;
    let pm_runs = pm_runs.map_err(|e| e.to_string())?;
    let paper_method = PaperMethod::from_runs(&pm_runs, pm_wall);
    let (rob_runs, rob_wall) = rob;
    let rob_runs = rob_runs.map_err(|e| e.to_string())?;
    let lim = sc.limits();
    let robustness = Robustness::from_runs(
        &rob_runs,
        (lim.ee_position_tol, lim.ee_orientation_tol.to_degrees()),
        rob_wall,
    );

    let wall = t0.elapsed().as_secs_f64();
    let cpu = cpu_seconds().map(|c| c - cpu0.unwrap_or(0.0));
    let paper = paper_figures();
    let input = ReportInput {
        problem: &sc,
        paper: Some(&paper),
        plan: &res,
        wall_time_s: main_wall,
        not_built: NOT_BUILT.iter().map(|s| s.to_string()).collect(),
        tradeoff,
        ablations,
        front: Front {
            points: front_points.clone(),
            wall_time_s: front_wall,
        },
        robustness: robustness.clone(),
        paper_method: paper_method.clone(),
        notes: {
            let mut n = vec![format!(
                "wall time of the planning loop (with the re-planning) {main_wall:.2} s; of the trade-off front ({} re-plannings and tracked runs) {front_wall:.2} s; of the whole reproduction (with the trade-off and ablation runs) {wall:.2} s; CPU time {}",
                front_points.len(),
                cpu.map_or("unavailable".to_string(), |c| format!("{c:.2} s"))
            )];
            n.extend(failed);
            n
        },
    };
    let files = write_report(&out, &input).map_err(|e| e.to_string())?;
    let front_dirs = write_front_runs(&out, &sc, &front_runs)?;

    let m = &res.best_iteration().metrics;
    println!("== ffsm reproduce: {} ==", sc.name());
    println!("controller               : {}", res.controller.description);
    println!(
        "iterations               : {} (returned: {}), constraints satisfied: {}",
        res.iterations.len(),
        res.best + 1,
        res.feasible
    );
    println!(
        "peak torque desired/actual: {:.2} / {:.2} N·m ({:+.1} %)   [paper 413.26 / 354.73, -15 %]",
        m.max_torque_desired,
        m.max_torque_actual,
        100.0 * (m.max_torque_actual / m.max_torque_desired - 1.0)
    );
    println!(
        "energy E_actual/E_desired: {:.2} %   [paper 82.01 %]",
        100.0 * m.energy_actual / m.energy_desired
    );
    println!(
        "max EE error             : {:.4} m / {:.4} deg   [paper 0.0167 m / 1.078 deg]",
        m.max_ee_position_error, m.max_ee_orientation_error_deg
    );
    let f = m.final_ee_error;
    println!(
        "final EE error           : [{:.4}, {:.4}, {:.4}] m, [{:.4}, {:.4}, {:.4}] deg   [paper 0.0039, 0.0040, 0.0170 m; 0.3926, 0.4061, 0.2086 deg]",
        f[0], f[1], f[2], f[3], f[4], f[5]
    );
    println!(
        "max base angular rate    : {:.4} deg/s   [paper <= 1]",
        m.max_base_angular_rate_deg_s
    );
    println!(
        "final max joint rate     : {:.4} deg/s   [paper 0.0931]",
        m.final_max_joint_rate_deg_s
    );
    println!("cost J (eq. 9)           : {:.6e}", m.cost_j);
    println!(
        "controller time per step : {:.1} µs",
        1e6 * m.controller_time_per_step_s
    );
    if let Some(rp) = &res.replan {
        println!(
            "re-planned path          : peak τ {:.4}, E {:.4} of the desired path's; EE within {:.4} m / {:.4} deg of it",
            rp.result.torque_ratio,
            rp.result.energy_ratio,
            rp.result.max_ee_deviation.0,
            rp.result.max_ee_deviation.1.to_degrees()
        );
    }
    println!(
        "wall time                : {wall:.2} s (planning loop {main_wall:.2} s), CPU {}",
        cpu.map_or("unavailable".to_string(), |c| format!("{c:.2} s"))
    );
    for (title, rows) in [
        ("trade-off", &input.tradeoff),
        ("ablations", &input.ablations),
    ] {
        println!("{title} (peak τ ratio, E ratio, max EE m / deg, max base deg/s, feasible):");
        for p in rows.iter() {
            println!(
                "  {:<70} {:.4}  {:.4}  {:.4} / {:.4}  {:.4}  {}",
                p.label,
                p.torque_ratio,
                p.energy_ratio,
                p.max_ee_position_error,
                p.max_ee_orientation_error_deg,
                p.max_base_rate_deg_s,
                p.feasible
            );
        }
    }
    println!(
        "trade-off front ({front_wall:.2} s; objective, fraction: planned peak τ / E, tracked peak τ / E, max EE m / deg, max base deg/s, feasible):"
    );
    for p in &front_points {
        let t = &p.tracked;
        println!(
            "  {:<6} {:.1}  planned {:.4} / {:.4}{}  tracked {:.4} / {:.4}  {:.4} / {:.4}  {:.4}  {}",
            p.objective,
            p.tolerance_fraction,
            p.planned_torque_ratio,
            p.planned_energy_ratio,
            if p.kept_previous { " (kept)" } else { "" },
            t.torque_ratio,
            t.energy_ratio,
            t.max_ee_position_error,
            t.max_ee_orientation_error_deg,
            t.max_base_rate_deg_s,
            t.feasible
        );
    }
    for (objective, what) in [("peak", "peak τ"), ("energy", "E")] {
        let ratio = |p: &FrontPoint| {
            if objective == "peak" {
                (p.planned_torque_ratio, p.tracked.torque_ratio)
            } else {
                (p.planned_energy_ratio, p.tracked.energy_ratio)
            }
        };
        let pts: Vec<(f64, f64)> = front_points
            .iter()
            .filter(|p| p.objective == objective)
            .map(ratio)
            .collect();
        let rise = |v: &dyn Fn(&(f64, f64)) -> f64| {
            pts.windows(2)
                .map(|w| v(&w[1]) - v(&w[0]))
                .fold(0.0f64, f64::max)
        };
        println!(
            "front {objective}-optimal {what} non-increasing in the fraction: planned {} (largest rise {:.2e}), tracked {} (largest rise {:.2e})",
            rise(&|p| p.0) <= 0.0,
            rise(&|p| p.0),
            rise(&|p| p.1) <= 0.0,
            rise(&|p| p.1)
        );
    }
    println!(
        "the paper's method alone ({:.2} s; R, ξ_R scale: peak τ ratio, E ratio, max EE m / deg, feasible, iterations):",
        paper_method.wall_time_s
    );
    for r in &paper_method.rows {
        match (r.ratios, r.ee_errors) {
            (Some((t, e)), Some((p, d))) => println!(
                "  × {:<8} {t:.4}  {e:.4}  {p:.4} / {d:.3}  {}  {} (returned {})",
                r.r_scale, r.feasible, r.iterations.0, r.iterations.1
            ),
            _ => println!(
                "  × {:<8} stopped: {}",
                r.r_scale,
                r.failure.as_deref().unwrap_or_default()
            ),
        }
    }
    println!(
        "robustness to model error ({:.2} s; perturbation, controller: max EE m / deg, peak τ ratio, within tolerance):",
        robustness.wall_time_s
    );
    for r in &robustness.rows {
        match (
            r.max_ee_position_error,
            r.max_ee_orientation_error_deg,
            r.torque_ratio,
        ) {
            (Some(e), Some(d), Some(t)) => println!(
                "  {:<72} {:<20} {e:.4} / {d:.3}  {t:.4}  {}",
                r.perturbation, r.controller, r.within_tolerance
            ),
            _ => println!(
                "  {:<72} {:<20} stopped: {}",
                r.perturbation,
                r.controller,
                r.failure
                    .as_deref()
                    .and_then(|m| m.split(": state X").next())
                    .unwrap_or_default()
            ),
        }
    }
    println!("not built / not run:");
    for s in NOT_BUILT {
        println!("  - {s}");
    }
    println!(
        "wrote {} files to {} (and the front's {} tracked runs to {}/front/*/, replayed by `cargo xtask replay --front`)",
        files.len(),
        out.display(),
        front_dirs,
        out.display()
    );
    let page = out.join(ffsm_report::animation::ANIMATION_HTML);
    let page_bytes = std::fs::metadata(&page)
        .map_err(|e| format!("cannot stat {}: {e}", page.display()))?
        .len();
    println!(
        "{}: {:.2} MB ({page_bytes} bytes; open it offline in a browser)",
        ffsm_report::animation::ANIMATION_HTML,
        page_bytes as f64 / 1e6
    );
    let claims = claim_failures(&res);
    if !claims.is_empty() {
        return Err(format!(
            "the reproduction does not meet the paper's claims: {}",
            claims.join("; ")
        ));
    }
    println!(
        "paper's claims met: feasible, peak torque ratio ≤ {CLAIM_TORQUE_RATIO}, energy ratio ≤ {CLAIM_ENERGY_RATIO}"
    );
    Ok(())
}

/// Writes each tracked front run's summary.json, trajectory.csv and torques.csv into
/// `out/front/<objective>-<fraction>/` (the directories `cargo xtask replay --front` replays),
/// after removing the previous reproduction's; two writer threads. Returns the runs written.
fn write_front_runs(
    out: &std::path::Path,
    sc: &ffsm_planner::Problem,
    runs: &[ffsm_planner::study::FrontRun],
) -> Result<usize, String> {
    let dir = out.join("front");
    if dir.exists() {
        std::fs::remove_dir_all(&dir).map_err(|e| format!("{}: {e}", dir.display()))?;
    }
    let jobs: Vec<(std::path::PathBuf, &ffsm_planner::PlanResult)> = runs
        .iter()
        .filter_map(|r| {
            let plan = r.result.as_ref().ok()?;
            let name = format!(
                "{}-{:.1}",
                ffsm_planner::study::front_label(r.objective),
                r.tolerance_fraction
            );
            Some((dir.join(name), plan))
        })
        .collect();
    let write = |(d, plan): &(std::path::PathBuf, &ffsm_planner::PlanResult)| {
        let input = ReportInput::new(sc, plan);
        ffsm_report::write_run_files(d, &input).map_err(|e| e.to_string())
    };
    let half = jobs.len().div_ceil(2);
    std::thread::scope(|s| {
        let (a, b) = jobs.split_at(half);
        let h = s.spawn(|| a.iter().try_for_each(|j| write(j).map(|_| ())));
        let rb = b.iter().try_for_each(|j| write(j).map(|_| ()));
        h.join()
            .map_err(|_| "a front writer thread panicked".to_string())??;
        rb
    })?;
    Ok(jobs.len())
}
