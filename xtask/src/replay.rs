//! `cargo xtask replay [--dir target/reproduce]`: replays the applied torques of a `cargo xtask reproduce` run open loop — (A) through `ffsm simulate`, (B) through Pinocchio's ABA (xtask/py/pin_replay.py) with ffsm's scheme and with a fine-step RK4 reference — and compares every row with the reported closed-loop trajectory.
//!
//! The acceptance of the planner: the replayed torques reproduce the reported trajectory in an
//! independent simulator. `trajectory.csv` is the closed loop's truth-model trajectory
//! (`ffsm_dynamics::Simulator`, RK4 + RKMK on SO(3)) and `torques.csv` the torque it applied,
//! held over each step; replaying them open loop must give the same rows. See
//! docs/reproduction.md, "Replaying the result".

use crate::crosscheck::python;
use crate::proc::join;
use ffsm_report::csv::{CsvError, TorqueSchedule, TorquesLayout, TrajLayout};
use serde_json::{Value, json};
use std::path::{Path, PathBuf};
use std::process::Command;
use thiserror::Error;

/// What can go wrong in the replay.
#[derive(Debug, Error)]
pub enum ReplayError {
    /// A flag of `cargo xtask replay` is wrong.
    #[error("usage: {0}\n{USAGE}")]
    Usage(String),
    /// A file could not be read or written.
    #[error("{0}: {1}")]
    Io(PathBuf, std::io::Error),
    /// A file's content is malformed: which file, which line (1-based), what.
    #[error("{file}:{line}: {detail}")]
    Malformed {
        /// The file.
        file: PathBuf,
        /// The line (1-based; 0 when the whole file is concerned).
        line: usize,
        /// What is wrong.
        detail: String,
    },
    /// A child process could not be started, failed, or printed something unexpected.
    #[error("{what} failed: {detail}")]
    Process {
        /// The command.
        what: String,
        /// Its stderr, the OS error, or what was wrong with its output.
        detail: String,
    },
    /// At least one difference exceeded its tolerance.
    #[error("{0} comparisons exceed their tolerance (see the table above)")]
    Exceeded(usize),
}

pub(crate) const USAGE: &str = "cargo xtask replay [--dir DIR] [--front] [--tol TOL] [--ref-tol TOL] [--ref-substeps M]
  --front: also replay every tracked run of the trade-off front, DIR/front/*/ (about 80 s each)
  defaults: --dir target/reproduce (a `cargo xtask reproduce` output),
            --tol 1e-9 (relative, replay A and B(a)), --ref-tol 1e-7 (relative, B(b): RK4 error at dt 0.01 measured 1.5e-9),
            --ref-substeps 4 (the reference step is dt / M)";

struct Opts {
    dir: PathBuf,
    tol: f64,
    ref_tol: f64,
    ref_substeps: usize,
    front: bool,
}

fn parse_opts(root: &Path, args: &[String]) -> Result<Opts, ReplayError> {
    let mut o = Opts {
        dir: root.join("target/reproduce"),
        tol: 1e-9,
        ref_tol: 1e-7,
        ref_substeps: 4,
        front: false,
    };
    let mut it = args.iter();
    while let Some(a) = it.next() {
        let mut val = || {
            it.next()
                .cloned()
                .ok_or_else(|| ReplayError::Usage(format!("{a} needs a value")))
        };
        let bad = |v: &str| ReplayError::Usage(format!("{a}: bad value {v:?}"));
        match a.as_str() {
            "--dir" => o.dir = PathBuf::from(val()?),
            "--front" => o.front = true,
            "--tol" | "--ref-tol" => {
                let v = val()?;
                let x: f64 = v.parse().map_err(|_| bad(&v))?;
                if !(x > 0.0 && x.is_finite()) {
                    return Err(bad(&v));
                }
                if a == "--tol" {
                    o.tol = x;
                } else {
                    o.ref_tol = x;
                }
            }
            "--ref-substeps" => {
                let v = val()?;
                o.ref_substeps = v.parse().map_err(|_| bad(&v))?;
                if o.ref_substeps == 0 {
                    return Err(bad(&v));
                }
            }
            other => return Err(ReplayError::Usage(format!("unknown flag {other}"))),
        }
    }
    Ok(o)
}

/// `ReplayError::Malformed` for a CSV error of `path`.
fn malformed(path: &Path) -> impl Fn(CsvError) -> ReplayError + '_ {
    move |e| ReplayError::Malformed {
        file: path.into(),
        line: e.line,
        detail: format!("{}: {}", e.field, e.message),
    }
}

/// Reads a `traj.csv` for `n` joints (`ffsm_report::csv::TrajLayout`): its rows.
fn read_traj(path: &Path, n: usize) -> Result<Vec<Vec<f64>>, ReplayError> {
    let text = std::fs::read_to_string(path).map_err(|e| ReplayError::Io(path.into(), e))?;
    TrajLayout::new(n).parse(&text).map_err(malformed(path))
}

/// Reads a `torques.csv` for `n` joints (`ffsm_report::csv::TorquesLayout`).
fn read_torques(path: &Path, n: usize) -> Result<TorqueSchedule, ReplayError> {
    let text = std::fs::read_to_string(path).map_err(|e| ReplayError::Io(path.into(), e))?;
    TorquesLayout::new(n).parse(&text).map_err(malformed(path))
}

/// The column groups of a `traj.csv` row (ranges of columns), in printing order.
fn groups(n: usize) -> [(&'static str, std::ops::Range<usize>); 6] {
    let l = TrajLayout::new(n);
    [
        ("base position", l.base_position()),
        ("base quaternion", l.base_quaternion()),
        ("q", l.q()),
        ("base twist", l.base_twist()),
        ("qd", l.qd()),
        ("momentum", l.momentum()),
    ]
}

/// The keys of the same groups in pin_replay.py's output (momentum apart).
const PY_GROUPS: [&str; 5] = ["base_position", "base_quaternion", "q", "base_twist", "qd"];

/// Per group: (max over rows of max|a − b|, max over rows of max|b|); quaternions sign-aligned.
fn group_diffs(n: usize, a: &[Vec<f64>], b: &[Vec<f64>]) -> Vec<(f64, f64)> {
    groups(n)
        .iter()
        .map(|(name, r)| {
            let (mut err, mut scale) = (0.0_f64, 0.0_f64);
            for (ra, rb) in a.iter().zip(b) {
                let sign = if *name == "base quaternion"
                    && r.clone().map(|c| ra[c] * rb[c]).sum::<f64>() < 0.0
                {
                    -1.0
                } else {
                    1.0
                };
                for c in r.clone() {
                    err = err.max((sign * ra[c] - rb[c]).abs());
                    scale = scale.max(rb[c].abs());
                }
            }
            (err, scale)
        })
        .collect()
}

fn run_cmd(cmd: &mut Command, what: &str) -> Result<String, ReplayError> {
    Ok(crate::proc::run_cmd(cmd, what)?)
}

impl From<crate::proc::ProcessFailure> for ReplayError {
    fn from(f: crate::proc::ProcessFailure) -> Self {
        ReplayError::Process {
            what: f.what,
            detail: f.detail,
        }
    }
}

fn num(v: &Value, path: &str, what: &str) -> Result<f64, ReplayError> {
    path.split('.')
        .try_fold(v, |v, k| v.get(k))
        .and_then(Value::as_f64)
        .ok_or_else(|| ReplayError::Process {
            what: what.into(),
            detail: format!("no number at {path}"),
        })
}

/// The `cargo xtask replay` entry point for the task table.
pub fn task(args: &[String]) -> Result<(), String> {
    run(args).map_err(|e| e.to_string())
}

/// Runs the replay with command-line `args` (after `replay`).
pub fn run(args: &[String]) -> Result<(), ReplayError> {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .map(Path::to_path_buf)
        .unwrap_or_default();
    let o = parse_opts(&root, args)?;
    replay_dir(&root, &o)?;
    if !o.front {
        return Ok(());
    }
    let front = o.dir.join("front");
    let mut dirs: Vec<PathBuf> = std::fs::read_dir(&front)
        .map_err(|e| ReplayError::Io(front.clone(), e))?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.join("summary.json").is_file())
        .collect();
    dirs.sort();
    if dirs.is_empty() {
        return Err(ReplayError::Malformed {
            file: front,
            line: 0,
            detail: "no front runs (summary.json in a subdirectory) to replay".into(),
        });
    }
    let mut failed = Vec::new();
    for d in &dirs {
        println!("\n== front run {} ==", d.display());
        let sub = Opts {
            dir: d.clone(),
            front: false,
            ..o
        };
        if let Err(e) = replay_dir(&root, &sub) {
            println!("replay of {} failed: {e}", d.display());
            failed.push(d.display().to_string());
        }
    }
    if !failed.is_empty() {
        return Err(ReplayError::Exceeded(failed.len()));
    }
    println!(
        "replay: all {} front runs reproduce their reported trajectories within tolerance",
        dirs.len()
    );
    Ok(())
}

/// Replays the run in `o.dir` (module documentation).
fn replay_dir(root: &Path, o: &Opts) -> Result<(), ReplayError> {
    let root = root.to_path_buf();

    // --- the report -------------------------------------------------------------------
    let sum_path = o.dir.join("summary.json");
    let text =
        std::fs::read_to_string(&sum_path).map_err(|e| ReplayError::Io(sum_path.clone(), e))?;
    let summary: Value = serde_json::from_str(&text).map_err(|e| ReplayError::Malformed {
        file: sum_path.clone(),
        line: e.line(),
        detail: e.to_string(),
    })?;
    let key_err = |k: &str, what: &str| ReplayError::Malformed {
        file: sum_path.clone(),
        line: 0,
        detail: format!("key {k:?}: {what}"),
    };
    let str_key = |k: &str| {
        summary
            .get(k)
            .and_then(Value::as_str)
            .ok_or_else(|| key_err(k, "missing or not a string"))
    };
    let dt = summary
        .get("dt")
        .and_then(Value::as_f64)
        .filter(|d| *d > 0.0 && d.is_finite())
        .ok_or_else(|| key_err("dt", "missing or not a positive number"))?;
    let scenario_name = str_key("scenario")?;
    let traj_path = o.dir.join(str_key("trajectory_csv")?);
    let torques_path = o.dir.join(str_key("torques_csv")?);
    let desired_path = summary
        .get("desired_csv")
        .and_then(Value::as_str)
        .map(|f| o.dir.join(f));

    let sc_path = root.join(format!("robots/scenarios/{scenario_name}.ron"));
    let sc =
        ffsm_planner::Problem::from_ron_file(&sc_path).map_err(|e| ReplayError::Malformed {
            file: sc_path.clone(),
            line: 0,
            detail: e.to_string(),
        })?;
    let n = sc.n();

    let traj = read_traj(&traj_path, n)?;
    let tq = read_torques(&torques_path, n)?;
    // Row k of trajectory.csv at t = k dt; the torque rows on the same grid, one per step.
    let time_err = |file: &Path, line: usize, got: f64, want: f64| ReplayError::Malformed {
        file: file.into(),
        line,
        detail: format!("t = {got}, expected {want} (row index × dt = {dt})"),
    };
    for (k, r) in traj.iter().enumerate() {
        let want = k as f64 * dt;
        if (r[0] - want).abs() > 1e-9 * want.max(1.0) {
            return Err(time_err(&traj_path, k + 2, r[0], want));
        }
    }
    for (k, &t) in tq.times.iter().enumerate() {
        let want = k as f64 * dt;
        if (t - want).abs() > 1e-9 * want.max(1.0) {
            return Err(time_err(&torques_path, k + 2, t, want));
        }
    }
    let steps = traj.len() - 1;
    if tq.times.len() != steps {
        return Err(ReplayError::Malformed {
            file: torques_path,
            line: 0,
            detail: format!(
                "{} torque rows for {} trajectory steps ({})",
                tq.times.len(),
                steps,
                traj_path.display()
            ),
        });
    }
    let duration = steps as f64 * dt;
    // The initial state: the scenario's at full precision when trajectory.csv's row 0 is it
    // (up to the CSV's 13 significant digits: the open loop amplifies that rounding of q0,
    // ~2e-13 rad, to ~3e-9 rad over the paper's 130 s), else row 0 as written.
    let r0 = &traj[0];
    let pose0 = sc.base_pose0();
    let rot = nalgebra::Rotation3::from_matrix_unchecked(pose0.rot);
    let quat = nalgebra::UnitQuaternion::from_rotation_matrix(&rot);
    let sc_pose: Vec<f64> = pose0
        .trans
        .iter()
        .copied()
        .chain([quat.w, quat.i, quat.j, quat.k])
        .collect();
    let (sc_q0, sc_qd0) = (sc.q0().to_vec(), sc.qd0().to_vec());
    let l = TrajLayout::new(n);
    let pose_cols = l.base_position().start..l.base_quaternion().end;
    let row0: Vec<f64> = r0[pose_cols.clone()]
        .iter()
        .chain(&r0[l.q()])
        .chain(&r0[l.qd()])
        .copied()
        .collect();
    let sc0: Vec<f64> = sc_pose
        .iter()
        .chain(&sc_q0)
        .chain(&sc_qd0)
        .copied()
        .collect();
    let dev0 = row0
        .iter()
        .zip(&sc0)
        .map(|(a, b)| (a - b).abs() / b.abs().max(1.0))
        .fold(0.0, f64::max);
    let twist0 = r0[l.base_twist()]
        .iter()
        .fold(0.0_f64, |m, x| m.max(x.abs()));
    let from_scenario = dev0 <= 1e-12;
    let (pose0, q0, qd0): (Vec<f64>, Vec<f64>, Vec<f64>) = if from_scenario {
        (sc_pose.clone(), sc_q0, sc_qd0)
    } else {
        (
            r0[pose_cols].to_vec(),
            r0[l.q()].to_vec(),
            r0[l.qd()].to_vec(),
        )
    };
    let (q0, qd0) = (q0.as_slice(), qd0.as_slice());

    // --- replay A: ffsm simulate --------------------------------------------------------
    let ffsm = crate::proc::build_ffsm(&root, "replay")?;
    let out_dir = root.join("target/replay");
    std::fs::create_dir_all(&out_dir).map_err(|e| ReplayError::Io(out_dir.clone(), e))?;
    let a_path = out_dir.join("ffsm_simulate_traj.csv");
    let mut c = Command::new(&ffsm);
    c.arg("simulate").arg("--robot").arg(sc.robot_path());
    if let Some(p) = sc.payload_path() {
        c.arg("--payload").arg(p);
    }
    c.arg(format!("--q0={}", join(q0)))
        .arg(format!("--qd0={}", join(qd0)))
        .arg(format!("--base-pose={}", join(&pose0)))
        .arg("--torques")
        .arg(&torques_path)
        .arg(format!("--dt={dt:e}"))
        .arg(format!("--duration={duration:e}"))
        .arg("--out")
        .arg(&a_path);
    eprintln!("replay: A: ffsm simulate, {steps} steps of {dt} s");
    run_cmd(&mut c, "ffsm simulate")?;
    let a = read_traj(&a_path, n)?;
    if a.len() != traj.len() {
        return Err(ReplayError::Process {
            what: "ffsm simulate".into(),
            detail: format!(
                "{} rows in {}, expected {} in the traj.csv layout",
                a.len(),
                a_path.display(),
                traj.len()
            ),
        });
    }
    let diff_a = group_diffs(n, &a, &traj);

    // --- replay B: Pinocchio -------------------------------------------------------------
    let probe_out = {
        let mut c = Command::new(&ffsm);
        c.arg("inspect").arg("--robot").arg(sc.robot_path());
        if let Some(p) = sc.payload_path() {
            c.arg("--payload").arg(p);
        }
        c.arg("--ee")
            .arg(sc.ee_frame_name())
            .arg(format!("--q={}", join(q0)))
            .arg("--json");
        run_cmd(&mut c, "ffsm inspect")?
    };
    let probe: Value = serde_json::from_str(&probe_out).map_err(|e| ReplayError::Process {
        what: "ffsm inspect".into(),
        detail: e.to_string(),
    })?;
    let py = python(&root).map_err(|e| ReplayError::Process {
        what: "python venv".into(),
        detail: e.to_string(),
    })?;
    let req_path = out_dir.join("pin_replay_request.json");
    let req = json!({
        "urdf": sc.robot_path(), "ee": sc.ee_frame_name(), "joint_names": probe["joint_names"],
        "payload": probe["payload"], "trajectory_csv": traj_path, "torques_csv": torques_path,
        "desired_csv": desired_path.as_ref().filter(|p| p.is_file()),
        "q0": q0, "qd0": qd0,
        "base_pose": {"position": &pose0[..3], "quaternion_wxyz": &pose0[3..]},
        "dt": dt, "ref_substeps": o.ref_substeps,
    });
    std::fs::write(&req_path, req.to_string()).map_err(|e| ReplayError::Io(req_path.clone(), e))?;
    eprintln!(
        "replay: B: Pinocchio ABA, RKMK4 at dt and RK4 at dt/{} (xtask/py/pin_replay.py)",
        o.ref_substeps
    );
    let what = "xtask/py/pin_replay.py";
    let out = run_cmd(
        Command::new(&py)
            .arg(root.join("xtask/py/pin_replay.py"))
            .arg(&req_path),
        what,
    )?;
    let res: Value = serde_json::from_str(&out).map_err(|e| ReplayError::Process {
        what: what.into(),
        detail: e.to_string(),
    })?;
    let h_scale = num(&res, "momentum.report.scale", what)?;
    let h_scale = if h_scale > 0.0 { h_scale } else { 1.0 };

    // --- the table -------------------------------------------------------------------------
    println!(
        "replay of {} (scenario {scenario_name}, n = {n}): {} rows, dt = {dt} s, {duration} s",
        o.dir.display(),
        traj.len()
    );
    println!(
        "initial state: {} (row 0 vs scenario {scenario_name}: max rel deviation {dev0:.1e} over base pose, q, qd; row 0 max|base twist| {twist0:.1e});",
        if from_scenario {
            "the scenario's at full precision"
        } else {
            "trajectory.csv row 0 as written (it is not the scenario's)"
        }
    );
    println!(
        "  base pose [{}], zero momentum (the base twist from it)",
        fmt(&pose0)
    );
    println!(
        "A    = ffsm simulate (release CLI) with torques.csv: the same truth model and integrator"
    );
    println!(
        "B(a) = Pinocchio ABA, the RKMK4 scheme of ffsm_dynamics::Simulator, step dt = {dt} s"
    );
    println!(
        "B(b) = Pinocchio ABA, classical RK4 on (p, quaternion in R^4, base velocity, q, qd), step {:e} s ({} steps)",
        num(&res, "ref_dt", what)?,
        num(&res, "ref_steps", what)?
    );
    println!(
        "rel = max over rows |replay - report| / max over rows |report| per group (momentum: / {h_scale:.3e}, the largest"
    );
    println!(
        "      momentum of the joint motion with the base at rest); abs in the group's SI units; tol {:e} (A, B(a)), {:e} (B(b))",
        o.tol, o.ref_tol
    );
    println!(
        "{:<16} {:>10} {:>10} | {:>10} {:>10} | {:>10} {:>10}",
        "group", "A abs", "A rel", "B(a) abs", "B(a) rel", "B(b) abs", "B(b) rel"
    );
    let mut failed = 0;
    let mut worst = [0.0_f64; 3];
    for (gi, (name, _)) in groups(n).iter().enumerate() {
        let (ea, sa) = diff_a[gi];
        let ra = if gi == 5 {
            ea / h_scale
        } else {
            ea / if sa > 0.0 { sa } else { 1.0 }
        };
        let (ba, bra, bb, brb) = if gi < 5 {
            let g = PY_GROUPS[gi];
            (
                num(&res, &format!("same_scheme.{g}.abs"), what)?,
                num(&res, &format!("same_scheme.{g}.rel"), what)?,
                num(&res, &format!("reference.{g}.abs"), what)?,
                num(&res, &format!("reference.{g}.rel"), what)?,
            )
        } else {
            // Pinocchio's momentum at the replayed states (zero in exact arithmetic).
            let (x, y) = (
                num(&res, "momentum.a.abs", what)?,
                num(&res, "momentum.b.abs", what)?,
            );
            (x, x / h_scale, y, y / h_scale)
        };
        worst[0] = worst[0].max(ra);
        worst[1] = worst[1].max(bra);
        worst[2] = worst[2].max(brb);
        println!(
            "{name:<16} {ea:>10.2e} {ra:>10.2e} | {ba:>10.2e} {bra:>10.2e} | {bb:>10.2e} {brb:>10.2e}"
        );
    }
    let verdict = |e: f64, tol: f64| if e <= tol { "ok" } else { "EXCEEDS" };
    failed += usize::from(worst[0] > o.tol)
        + usize::from(worst[1] > o.tol)
        + usize::from(worst[2] > o.ref_tol);
    println!(
        "{:<16} {:>21} | {:>21} | {:>21}",
        "verdict",
        verdict(worst[0], o.tol),
        verdict(worst[1], o.tol),
        verdict(worst[2], o.ref_tol)
    );
    println!(
        "B(a) vs B(b) (ffsm's scheme at dt against the reference, both Pinocchio): max rel {:.2e}",
        PY_GROUPS
            .iter()
            .map(|g| num(&res, &format!("same_scheme_vs_reference.{g}.rel"), what))
            .collect::<Result<Vec<_>, _>>()?
            .into_iter()
            .fold(0.0, f64::max)
    );
    println!(
        "momentum column of trajectory.csv: max abs {:.2e}; Pinocchio's momentum at the reported states: max abs {:.2e}",
        diff_a[5].1,
        num(&res, "momentum.report.abs", what)?
    );
    println!(
        "end effector (Pinocchio forward kinematics, frame {:?}; travel {:.4} m): max ||ee_replay - ee_report||: B(a) {:.2e} m, B(b) {:.2e} m",
        sc.ee_frame_name(),
        num(&res, "ee.travel", what)?,
        num(&res, "ee.a_vs_report", what)?,
        num(&res, "ee.b_vs_report", what)?
    );
    if res["ee"].get("report_vs_desired_max").is_some() {
        println!(
            "  vs desired.csv's ee path: max ||ee - ee_desired||: report {:.6} m, B(b) {:.6} m (summary.json max_ee_position_error {:.6} m)",
            num(&res, "ee.report_vs_desired_max", what)?,
            num(&res, "ee.b_vs_desired_max", what)?,
            summary
                .get("max_ee_position_error")
                .and_then(Value::as_f64)
                .unwrap_or(f64::NAN)
        );
    }
    if failed > 0 {
        return Err(ReplayError::Exceeded(failed));
    }
    println!("replay: the replayed torques reproduce the reported trajectory within tolerance");
    Ok(())
}

fn fmt(v: &[f64]) -> String {
    v.iter()
        .map(|x| format!("{x:.3}"))
        .collect::<Vec<_>>()
        .join(", ")
}
