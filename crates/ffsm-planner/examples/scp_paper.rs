//! Runs the SCP re-planner (`ffsm_planner::scp`) on the paper's 7-DOF scenario and prints what it reaches on the scenario's grid.
//!
//! `cargo run --release -p ffsm-planner --example scp_paper -- [peak|energy|mix:W] [FRACTION]`
//! (defaults: peak, 0.95; the other settings are the scenario's `replan` section's). The ratios are against the original desired path (reduced inverse
//! dynamics along it); the plan is not tracked by the SDRE here.

use ffsm_planner::Problem;
use ffsm_planner::file::ReplanObjective;
use ffsm_planner::replan::ReplanProblem;
use ffsm_planner::scp::{ScpSpec, scp_replan};
use std::process::ExitCode;

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let objective = match args.first().map(String::as_str) {
        None | Some("peak") => ReplanObjective::Peak,
        Some("energy") => ReplanObjective::Energy,
        Some(other) => match other.strip_prefix("mix:").map(str::parse::<f64>) {
            Some(Ok(w)) if w >= 0.0 && w.is_finite() => ReplanObjective::Mix { energy_weight: w },
            _ => {
                eprintln!("objective must be `peak`, `energy` or `mix:W` (W ≥ 0), got `{other}`");
                return ExitCode::from(2);
            }
        },
    };
    let fraction = match args.get(1).map(|s| s.parse::<f64>()) {
        None => 0.95,
        Some(Ok(f)) if f > 0.0 && f.is_finite() => f,
        Some(_) => {
            eprintln!("FRACTION must be a positive number");
            return ExitCode::from(2);
        }
    };
    let file = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../robots/scenarios/paper-7dof.ron"
    );
    let pb = match Problem::from_ron_file(file) {
        Ok(p) => p,
        Err(e) => {
            eprintln!("{e}");
            return ExitCode::from(3);
        }
    };
    let Some(rp) = ReplanProblem::from_problem(&pb) else {
        eprintln!("the paper scenario is a joint polynomial");
        return ExitCode::from(3);
    };
    let lim = pb.limits();
    // the scenario's own settings (its `replan` section), objective and fraction from the
    // command line
    let spec = ScpSpec {
        objective,
        tolerance_fraction: fraction,
        ..pb.replan().map(ScpSpec::from_replan).unwrap_or_default()
    };
    let t = std::time::Instant::now();
    let verbose = std::env::var_os("SCP_TRACE").is_some();
    let mut trace = |p: &ffsm_planner::scp::ScpProgress| {
        if verbose {
            eprintln!(
                "{:3} r={:.3e} merit={:.6} pred={:.3e} act={:.3e} {}",
                p.iteration, p.radius, p.merit, p.predicted, p.actual, p.accepted
            );
        }
    };
    match scp_replan(&rp, &spec, lim, pb.grid().dt, None, &mut trace) {
        Ok((_, summary)) => {
            let s = &summary.result;
            println!(
                "objective {objective:?}, tolerance fraction {fraction}: peak ratio {:.4}, energy ratio {:.4}, \
                 max EE deviation {:.5} m / {:.4}°, feasible {} (worst: {}), {} subproblems ({} accepted), {:.2} s",
                s.torque_ratio,
                s.energy_ratio,
                s.max_ee_deviation.0,
                s.max_ee_deviation.1.to_degrees(),
                s.feasible,
                s.worst_constraint,
                summary.iterations,
                summary.accepted,
                t.elapsed().as_secs_f64()
            );
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("{e}");
            ExitCode::from(4)
        }
    }
}
