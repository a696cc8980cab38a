//! Project automation entry point: `cargo xtask <task>` dispatches to one module per task.
//!
//! To add a task: one `mod` line and one arm in `TASKS`.

mod bench;
mod crosscheck;
mod proc;
mod replay;
mod reproduce;

use std::process::ExitCode;

/// A task: its name, a one-line description, its `--help` text, and its entry point (receives
/// the remaining arguments).
type Task = (
    &'static str,
    &'static str,
    &'static str,
    fn(&[String]) -> Result<(), String>,
);

const TASKS: &[Task] = &[
    (
        "reproduce",
        "the paper's 7-DOF case end to end, report in target/reproduce/",
        reproduce::USAGE,
        reproduce::run,
    ),
    (
        "replay",
        "replays target/reproduce's torques in ffsm simulate and Pinocchio, vs its trajectory",
        replay::USAGE,
        replay::task,
    ),
    (
        "crosscheck",
        "ffsm inspect and ffsm simulate against Pinocchio at seeded random states",
        crosscheck::USAGE,
        crosscheck::task,
    ),
    (
        "bench",
        "timings of ffsm beside Pinocchio C++ and SciPy (--peers), target/bench/ (runs its own reproduction)",
        bench::USAGE,
        bench::task,
    ),
];

fn usage() -> String {
    let mut s = String::from("usage: cargo xtask <task> [args]\nknown tasks:\n");
    for (name, about, _, _) in TASKS {
        s.push_str(&format!("  {name:<12} {about}\n"));
    }
    s
}

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let Some(name) = args.first() else {
        eprint!("{}", usage());
        return ExitCode::from(2);
    };
    if matches!(name.as_str(), "-h" | "--help" | "help") {
        print!("{}", usage());
        return ExitCode::SUCCESS;
    }
    match TASKS.iter().find(|(n, _, _, _)| n == name) {
        Some((_, _, help, _)) if args[1..].iter().any(|a| a == "-h" || a == "--help") => {
            println!("usage: {help}");
            ExitCode::SUCCESS
        }
        Some((_, _, _, run)) => match run(&args[1..]) {
            Ok(()) => ExitCode::SUCCESS,
            Err(e) => {
                eprintln!("xtask {name}: error: {e}");
                ExitCode::FAILURE
            }
        },
        None => {
            eprint!("xtask: unknown task `{name}`\n{}", usage());
            ExitCode::from(2)
        }
    }
}
