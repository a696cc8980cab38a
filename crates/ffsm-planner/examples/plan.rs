//! Runs the planning loop on a scenario file and prints each iteration and the returned plan's metrics: `cargo run --release -p ffsm-planner --example plan -- robots/scenarios/paper-7dof.ron`.

use ffsm_planner::{Problem, Progress, plan};
use std::time::Instant;

fn main() {
    let Some(path) = std::env::args().nth(1) else {
        eprintln!("usage: plan <scenario.ron>");
        std::process::exit(2);
    };
    let sc = match Problem::from_ron_file(&path) {
        Ok(s) => s,
        Err(e) => {
            eprintln!("error: {e}");
            std::process::exit(1);
        }
    };
    let t0 = Instant::now();
    let res = plan(&sc, &mut |p| match p {
        Progress::Stage(s) => eprintln!("[{:6.1} s] {s}", t0.elapsed().as_secs_f64()),
        Progress::IterationDone(s) => eprintln!("[{:6.1} s] {s}", t0.elapsed().as_secs_f64()),
        Progress::Step { .. } => {}
    });
    match res {
        Ok(r) => {
            println!("controller: {}", r.controller.description);
            println!("feasible: {}, best iteration {}", r.feasible, r.best + 1);
            println!("{:#?}", r.best_iteration().metrics);
            for c in r.best_iteration().report.violations() {
                println!(
                    "violated: {} [{}] worst {:.5} vs limit {:.5} at t = {:.2} s",
                    c.kind.label(),
                    c.index,
                    c.worst_value,
                    c.limit,
                    c.worst_time
                );
            }
            println!("wall {:.2} s", t0.elapsed().as_secs_f64());
        }
        Err(e) => {
            eprintln!("error: {e}");
            std::process::exit(1);
        }
    }
}
