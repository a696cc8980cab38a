//! Plans a scenario file and writes its report (report.md, summary.json, CSVs, SVGs) with ffsm-report alone: `cargo run --release -p ffsm-report --example report -- robots/scenarios/sat6-move.ron target/sat6-report`.

use ffsm_planner::{Problem, plan};
use ffsm_report::{ReportInput, write_report};
use std::path::PathBuf;
use std::time::Instant;

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let [scenario, out] = args.as_slice() else {
        eprintln!("usage: report <scenario.ron> <out-dir>");
        std::process::exit(2);
    };
    let t0 = Instant::now();
    let result = Problem::from_ron_file(scenario)
        .map_err(|e| e.to_string())
        .and_then(|sc| {
            let res = plan(&sc, &mut |_| {}).map_err(|e| e.to_string())?;
            let input = ReportInput {
                wall_time_s: t0.elapsed().as_secs_f64(),
                notes: vec![format!(
                    "written by the ffsm-report example from {scenario}"
                )],
                ..ReportInput::new(&sc, &res)
            };
            let files = write_report(&PathBuf::from(out), &input).map_err(|e| e.to_string())?;
            Ok((res.feasible, files))
        });
    match result {
        Ok((feasible, files)) => {
            println!("feasible: {feasible}");
            for f in files {
                println!("wrote {}", f.display());
            }
        }
        Err(e) => {
            eprintln!("error: {e}");
            std::process::exit(1);
        }
    }
}
