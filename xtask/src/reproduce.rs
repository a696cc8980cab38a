//! `cargo xtask reproduce [--out DIR]`: the paper's 7-DOF case end to end — loads robots/scenarios/paper-7dof.ron, runs the planning loop of Fig. 2 (SDRE on the reduced model, truth = full free-floating simulator), a trade-off study (R scaled, and the computed-torque baseline), and writes the report (default target/reproduce/).

use ffsm_planner::controller::from_spec;
use ffsm_planner::scenario::{ControllerSpec, PenaltySpec, SdreGainSpec};
use ffsm_planner::{Motions, PlanResult, Progress, Scenario, plan_prepared, prepare_motions};
use ffsm_report::{ReportInput, TradeoffPoint, write_report};
use std::path::PathBuf;
use std::time::Instant;

/// Stages of the reproduction that are not built or not run here; printed and written to the
/// report, never faked.
const NOT_BUILT: &[&str] = &[
    "payload capacity is not run here (about 2 min on ffsm7): `ffsm capacity robots/scenarios/paper-7dof.ron` (docs/getting-started.md)",
    "the paper's own desired path (Figs. 4-5) is not given numerically: the scenario's joint-space quintic (docs/reproduction.md, \"Reproduction scenario\") is used instead",
    "time-varying R(t) within a run (eq. 30 on the previous iteration's torque profile) not built: the costate sweep takes constant weights per run",
];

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

/// Stage and iteration lines only (for runs on worker threads).
fn quiet_printer(label: String, t0: Instant) -> impl FnMut(Progress) {
    move |p| match p {
        Progress::Stage(s) | Progress::IterationDone(s) => {
            eprintln!("[{:6.1} s] {label}: {s}", t0.elapsed().as_secs_f64())
        }
        Progress::Step { .. } => {}
    }
}

fn point(label: String, r: &PlanResult) -> TradeoffPoint {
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

/// Runs the task.
pub fn run(args: &[String]) -> Result<(), String> {
    let root = workspace_root();
    let mut out = root.join("target/reproduce");
    let mut it = args.iter();
    while let Some(a) = it.next() {
        match a.as_str() {
            "--out" => out = PathBuf::from(it.next().ok_or("--out needs a directory")?),
            other => {
                return Err(format!(
                    "unknown argument `{other}` (usage: reproduce [--out DIR])"
                ));
            }
        }
    }
    let t0 = Instant::now();
    let cpu0 = cpu_seconds();
    let path = root.join("robots/scenarios/paper-7dof.ron");
    let sc = Scenario::from_ron_file(&path).map_err(|e| e.to_string())?;
    eprintln!(
        "[{:6.1} s] loaded {}",
        t0.elapsed().as_secs_f64(),
        path.display()
    );
    let motions = prepare_motions(&sc, &mut progress_printer("plan".into(), t0))
        .map_err(|e| e.to_string())?;
    let run = |v: &Scenario, m: &Motions, label: &str| -> Result<PlanResult, String> {
        let mut c = from_spec(&v.model, &v.spec.controller).map_err(|e| e.to_string())?;
        plan_prepared(v, c.as_mut(), m, &mut progress_printer(label.into(), t0))
            .map_err(|e| e.to_string())
    };
    let res = run(&sc, &motions, "plan")?;
    let main_wall = t0.elapsed().as_secs_f64();
    let mut failed: Vec<String> = Vec::new();
    let mut record =
        |label: String, r: Result<PlanResult, String>, into: &mut Vec<TradeoffPoint>| match r {
            Ok(r) => into.push(point(label, &r)),
            Err(e) => {
                eprintln!(
                    "\n[{:6.1} s] {label}: failed: {e}",
                    t0.elapsed().as_secs_f64()
                );
                failed.push(format!("run `{label}` failed (no numbers): {e}"));
            }
        };
    let one = |mut v: Scenario| {
        v.spec.planning.max_iterations = 1;
        v
    };
    let frac = sc
        .spec
        .replan
        .as_ref()
        .map_or(0.0, |r| r.tolerance_fraction);

    // The side runs (trade-off and ablations) are independent: they are listed as jobs and run
    // on two worker threads (the machine has 2 cores), then recorded in list order.
    struct Job<'a> {
        label: String,
        scenario: Scenario,
        /// Prepared motions, or None to prepare them (re-planning) inside the job.
        motions: Option<&'a Motions>,
        ablation: bool,
    }
    let no_replan = Motions {
        replanned: None,
        ..motions.clone()
    };
    let mut jobs: Vec<Job<'_>> = Vec::new();
    // Trade-off: how much of the EE tolerance the re-planning may use, and R scaled.
    jobs.push(Job {
        label: "no re-planning (desired path tracked)".into(),
        scenario: one(sc.clone()),
        motions: Some(&no_replan),
        ablation: false,
    });
    if let Some(rp) = &sc.spec.replan {
        for f in [0.3, 0.6] {
            let mut v = one(sc.clone());
            v.spec.replan = Some(ffsm_planner::replan::ReplanSpec {
                tolerance_fraction: f,
                ..rp.clone()
            });
            jobs.push(Job {
                label: format!("re-planning within {f} × tolerance"),
                scenario: v,
                motions: None,
                ablation: false,
            });
        }
    }
    for scale in [10.0, 100.0] {
        let mut v = one(sc.clone());
        v.spec.weights.r = v.spec.weights.r.iter().map(|r| r * scale).collect();
        jobs.push(Job {
            label: format!("R × {scale} (re-planned path)"),
            scenario: v,
            motions: Some(&motions),
            ablation: false,
        });
    }

    // Ablations on the re-planned path (one run each).
    let sdre = |v: &mut Scenario, f: &dyn Fn(&mut SdreGainSpec, &mut bool, &mut PenaltySpec)| {
        if let ControllerSpec::Sdre {
            gain,
            feedforward,
            penalty,
            ..
        } = &mut v.spec.controller
        {
            f(gain, feedforward, penalty);
        }
    };
    fn ablation<'a>(label: &str, v: Scenario, m: &'a Motions) -> Job<'a> {
        Job {
            label: label.into(),
            scenario: v,
            motions: Some(m),
            ablation: true,
        }
    }
    let mut v = one(sc.clone());
    sdre(&mut v, &|_, ff, _| *ff = false);
    jobs.push(ablation("costate feed-forward off", v, &motions));
    let mut v = one(sc.clone());
    sdre(&mut v, &|_, _, p| *p = PenaltySpec::Deviation);
    jobs.push(ablation(
        "penalty Deviation (u − u_des)ᵀR(u − u_des) instead of uᵀRu",
        v,
        &motions,
    ));
    let mut v = one(sc.clone());
    sdre(&mut v, &|g, _, _| *g = SdreGainSpec::Taylor(1));
    jobs.push(ablation(
        "Taylor SDRE order 1 (eq. 24) instead of exact",
        v,
        &motions,
    ));
    // S by paper eq. 29 from the main plan's base-rate margins: S_ii = ξ_S / (ω_max − max|ω|)
    // (rad/s), floored at 1 % of ω_max so that a limit already reached gives a large finite S.
    let worst = res.iterations[res.best].metrics.max_base_rate_deg_s;
    let mut s_eq29 = [0.0; 6];
    for a in 0..3 {
        let wmax = sc.spec.constraints.base_rate_max_deg_s[a].to_radians();
        let margin = (wmax - worst[a].to_radians()).max(0.01 * wmax);
        s_eq29[3 + a] = sc.spec.weights.xi_s / margin;
    }
    let mut v = one(sc.clone());
    v.spec.weights.s = s_eq29;
    jobs.push(ablation(
        &format!(
            "base term S on (eq. 29 from the main plan's margins: S = {:.2e}, {:.2e}, {:.2e}; the scenario has S = 0)",
            s_eq29[3], s_eq29[4], s_eq29[5]
        ),
        v,
        &motions,
    ));
    let mut base = one(sc.clone());
    base.spec.controller = ControllerSpec::ComputedTorquePd {
        natural_frequency: 1.0,
        damping_ratio: 1.0,
    };
    jobs.push(ablation(
        "baseline computed-torque PD (ω = 1 rad/s, ζ = 1) on the re-planned path, not the paper's method",
        base.clone(),
        &motions,
    ));
    jobs.push(ablation(
        "baseline computed-torque PD on the desired path",
        base,
        &no_replan,
    ));

    let run_job = |j: &Job<'_>| -> Result<PlanResult, String> {
        // Stage lines only: two workers' carriage-return progress bars would garble each other.
        let mut pr = quiet_printer(j.label.clone(), t0);
        let prepared;
        let m = match j.motions {
            Some(m) => m,
            None => {
                prepared = prepare_motions(&j.scenario, &mut pr).map_err(|e| e.to_string())?;
                &prepared
            }
        };
        let mut c =
            from_spec(&j.scenario.model, &j.scenario.spec.controller).map_err(|e| e.to_string())?;
        plan_prepared(&j.scenario, c.as_mut(), m, &mut pr).map_err(|e| e.to_string())
    };
    let next = std::sync::atomic::AtomicUsize::new(0);
    let results: Vec<std::sync::Mutex<Option<Result<PlanResult, String>>>> =
        jobs.iter().map(|_| std::sync::Mutex::new(None)).collect();
    std::thread::scope(|scope| {
        for _ in 0..2 {
            scope.spawn(|| {
                loop {
                    let i = next.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
                    let Some(j) = jobs.get(i) else { break };
                    let r = run_job(j);
                    // A poisoned slot only means another worker panicked; keep the result.
                    let mut slot = results[i].lock().unwrap_or_else(|e| e.into_inner());
                    *slot = Some(r);
                }
            });
        }
    });
    let mut tradeoff = vec![point(
        format!("scenario as given (re-planning within {frac} × tolerance)"),
        &res,
    )];
    let mut ablations = Vec::new();
    for (j, r) in jobs.iter().zip(results) {
        let r = r
            .into_inner()
            .unwrap_or_else(|e| e.into_inner())
            .unwrap_or_else(|| Err("the job did not run (worker thread panicked)".into()));
        let into = if j.ablation {
            &mut ablations
        } else {
            &mut tradeoff
        };
        record(j.label.clone(), r, into);
    }

    let wall = t0.elapsed().as_secs_f64();
    let cpu = cpu_seconds().map(|c| c - cpu0.unwrap_or(0.0));
    let input = ReportInput {
        scenario: &sc,
        plan: &res,
        wall_time_s: main_wall,
        not_built: NOT_BUILT.iter().map(|s| s.to_string()).collect(),
        tradeoff,
        ablations,
        notes: {
            let mut n = vec![format!(
                "wall time of the planning loop (with the re-planning) {main_wall:.2} s; of the whole reproduction (with the trade-off and ablation runs) {wall:.2} s; CPU time {}",
                cpu.map_or("unavailable".to_string(), |c| format!("{c:.2} s"))
            )];
            n.extend(failed);
            n
        },
    };
    let files = write_report(&out, &input).map_err(|e| e.to_string())?;

    let m = &res.best_iteration().metrics;
    println!("== ffsm reproduce: {} ==", sc.spec.name);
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
            rp.torque_ratio, rp.energy_ratio, rp.max_ee_deviation.0, rp.max_ee_deviation.1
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
    println!("not built / not run:");
    for s in NOT_BUILT {
        println!("  - {s}");
    }
    println!("wrote {} files to {}", files.len(), out.display());
    Ok(())
}
