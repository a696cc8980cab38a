//! `cargo xtask --help` and `cargo xtask <task> --help` print the usage on stdout and succeed (issue 20: they printed "unknown task `--help`" and "error: usage: help"); an unknown task still fails with the list.

use std::process::Command;

fn xtask(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_xtask"))
        .args(args)
        .output()
        .expect("run xtask")
}

#[test]
fn help_prints_the_tasks() {
    for flag in ["--help", "-h", "help"] {
        let o = xtask(&[flag]);
        assert!(o.status.success(), "{flag}");
        let out = String::from_utf8_lossy(&o.stdout);
        for task in ["reproduce", "replay", "crosscheck", "bench"] {
            assert!(out.contains(task), "{flag}: {out}");
        }
    }
}

#[test]
fn every_task_has_its_own_help() {
    for (task, needle) in [
        ("reproduce", "--out DIR"),
        ("replay", "--dir DIR"),
        ("crosscheck", "cargo xtask crosscheck"),
        (
            "bench",
            "target/bench/reproduce (target/reproduce is left alone)",
        ),
    ] {
        let o = xtask(&[task, "--help"]);
        assert!(o.status.success(), "{task}");
        let out = String::from_utf8_lossy(&o.stdout);
        assert!(out.starts_with("usage: cargo xtask"), "{task}: {out}");
        assert!(out.contains(needle), "{task}: {out}");
        assert!(
            o.stderr.is_empty(),
            "{task}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
    }
}

#[test]
fn an_unknown_task_fails_with_the_list() {
    let o = xtask(&["nosuchtask"]);
    assert_eq!(o.status.code(), Some(2));
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(
        e.contains("unknown task `nosuchtask`") && e.contains("known tasks"),
        "{e}"
    );
}
