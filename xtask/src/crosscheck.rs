//! `cargo xtask crosscheck`: compares `ffsm inspect --json` (xtask/py/pin_inspect.py), `ffsm simulate` (xtask/py/pin_simulate.py) and ffsm-dynamics' RNEA / ABA derivatives (xtask/py/pin_derivatives.py) with Pinocchio.
//!
//! **Inspect part.**
//! For each of N states (random joint angles, joint rates and base pose, from a seeded
//! SplitMix64 generator) it runs the release `ffsm inspect --json`, hands the same states to
//! Pinocchio (free-flyer root, same URDF, the payload as ffsm reports it applied, gravity
//! zero) and prints, per quantity, the largest relative error over the states:
//! `max|ffsm − pin| / max|pin|` over the entries of that quantity in that state. The
//! momentum is zero in both by construction, so its error is taken relative to the
//! momentum of the joint motion with the base held at rest (what the base twist cancels).
//! Exits non-zero when any quantity exceeds the tolerance (default 1e-9).
//!
//! **Simulate part.** From a seeded random initial state and a seeded random
//! piecewise-constant torque schedule it runs the release `ffsm simulate` at several
//! steps `dt`, evaluates ffsm's own accelerations at every `traj.csv` row with
//! ffsm-dynamics (floating-base ABA, and `H⁻¹([0; τ] − c)` from CRBA and RNEA), and hands
//! everything to pin_simulate.py, which (i) compares them with Pinocchio's ABA at the
//! same states, (ii) re-integrates the schedule with the scheme of
//! `ffsm_dynamics::Simulator` (RK4 / RKMK on SO(3)) with Pinocchio's ABA in every stage
//! and compares row by row, (iii) integrates a scheme-independent fine-step RK4 reference
//! and measures ffsm's error and its observed order in `dt`.
//!
//! **Derivatives part** (module [`derivatives`]). `rnea_derivatives` and `aba_derivatives`
//! at seeded random states of ffsm7, sat6 and dual6 (or of `--robot`) against Pinocchio's
//! analytical derivatives mapped into ffsm's conventions, with a finite-difference self-check
//! of the mapping. See docs/crosscheck.md.

mod derivatives;

use crate::proc::join;
use ffsm_report::csv::{Precision, TorqueSchedule, TorquesLayout, TrajLayout};
use serde_json::{Value, json};
use std::path::{Path, PathBuf};
use std::process::Command;
use thiserror::Error;

/// What can go wrong in the cross-check.
#[derive(Debug, Error)]
pub enum CrosscheckError {
    /// A flag of `cargo xtask crosscheck` is wrong.
    #[error("usage: {0}\n{USAGE}")]
    Usage(String),
    /// A child process could not be started or failed.
    #[error("{what} failed: {detail}")]
    Process {
        /// The command.
        what: String,
        /// Its stderr or the OS error.
        detail: String,
    },
    /// A child printed something that is not the JSON expected.
    #[error("{what}: unexpected output: {detail}")]
    Output {
        /// The command.
        what: String,
        /// What was wrong.
        detail: String,
    },
    /// A file could not be written.
    #[error("{0}: {1}")]
    Io(PathBuf, std::io::Error),
    /// At least one quantity or check exceeded its tolerance.
    #[error("{0} quantities or checks exceed their tolerance (see the tables above)")]
    Exceeded(usize),
}

pub(crate) const USAGE: &str =
    "cargo xtask crosscheck [--robot URDF] [--payload RON | --no-payload] [--ee FRAME]
                        [--part inspect|simulate|derivatives|all] [--states N] [--seed S]
                        [--tol TOL] [--glue-tol TOL]
                        [--dts DT1,DT2,...] [--duration T] [--segment S] [--torque LO,HI]
                        [--sim-tol TOL] [--ref-substeps M]
  defaults: --robot robots/ffsm7.urdf, --payload <robot>.payload.ron if it exists, --ee ee,
            --part all, --states 20, --seed 1,
            --tol 1e-9 (inspect, simulate (i) and derivatives),
            --glue-tol 1e-6 (derivatives: the mapping's finite-difference self-check),
            --dts 0.2,0.1,0.05,0.01,0.005, --duration 4, --segment 0.8 (torque held per segment),
            --torque 5,20 (N·m, magnitude range, random sign, capped at the URDF effort),
            --sim-tol 1e-9 (simulate (ii)), --ref-substeps 8 (reference step = min dt / M)
  derivatives without --robot: ffsm7 (with --payload or its own), then robots/sat6.urdf and
            robots/dual6.urdf with their own payload RON (none with --no-payload)";

/// The quantities compared, in printing order (every inspect key Pinocchio can give).
const KEYS: [&str; 20] = [
    "total_mass",
    "com",
    "base_twist",
    "ee_pose.position",
    "ee_pose.quaternion_wxyz",
    "ee_twist",
    "H_b",
    "H_bm",
    "H_m",
    "c_b",
    "c_m",
    "J_b",
    "J_m",
    "J_bm",
    "J_float",
    "H_star",
    "c_star",
    "momentum",
    "kinetic_energy",
    "base_pose.quaternion_wxyz",
];

struct Opts {
    robot: PathBuf,
    /// `--robot` was given (the derivatives part then runs on that robot only).
    robot_given: bool,
    payload: Option<PathBuf>,
    /// `--no-payload` was given.
    no_payload: bool,
    ee: String,
    part: Part,
    states: usize,
    seed: u64,
    tol: f64,
    glue_tol: f64,
    dts: Vec<f64>,
    duration: f64,
    segment: f64,
    torque: (f64, f64),
    sim_tol: f64,
    ref_substeps: usize,
}

#[derive(Clone, Copy, PartialEq, Eq)]
enum Part {
    Inspect,
    Simulate,
    Derivatives,
    All,
}

impl Part {
    /// Whether this selection includes part `p`.
    fn has(self, p: Part) -> bool {
        self == Part::All || self == p
    }
}

fn parse_opts(root: &Path, args: &[String]) -> Result<Opts, CrosscheckError> {
    let mut o = Opts {
        robot: root.join("robots/ffsm7.urdf"),
        robot_given: false,
        payload: None,
        no_payload: false,
        ee: "ee".into(),
        part: Part::All,
        states: 20,
        seed: 1,
        tol: 1e-9,
        glue_tol: 1e-6,
        dts: vec![0.2, 0.1, 0.05, 0.01, 0.005],
        duration: 4.0,
        segment: 0.8,
        torque: (5.0, 20.0),
        sim_tol: 1e-9,
        ref_substeps: 8,
    };
    let mut payload_given = false;
    let mut it = args.iter();
    while let Some(a) = it.next() {
        let mut val = || {
            it.next()
                .cloned()
                .ok_or_else(|| CrosscheckError::Usage(format!("{a} needs a value")))
        };
        let bad = |a: &str, v: &str| CrosscheckError::Usage(format!("{a}: bad value {v:?}"));
        match a.as_str() {
            "--robot" => {
                o.robot = PathBuf::from(val()?);
                o.robot_given = true;
            }
            "--payload" => {
                o.payload = Some(PathBuf::from(val()?));
                payload_given = true;
            }
            "--no-payload" => {
                payload_given = true;
                o.no_payload = true;
            }
            "--ee" => o.ee = val()?,
            "--states" => {
                let v = val()?;
                o.states = v.parse().map_err(|_| bad(a, &v))?;
                if o.states == 0 {
                    return Err(bad(a, &v));
                }
            }
            "--seed" => {
                let v = val()?;
                o.seed = v.parse().map_err(|_| bad(a, &v))?;
            }
            "--tol" => {
                let v = val()?;
                o.tol = v.parse().map_err(|_| bad(a, &v))?;
            }
            "--glue-tol" => {
                let v = val()?;
                o.glue_tol = v.parse().map_err(|_| bad(a, &v))?;
            }
            "--sim-tol" => {
                let v = val()?;
                o.sim_tol = v.parse().map_err(|_| bad(a, &v))?;
            }
            "--part" => {
                let v = val()?;
                o.part = match v.as_str() {
                    "inspect" => Part::Inspect,
                    "simulate" => Part::Simulate,
                    "derivatives" => Part::Derivatives,
                    "all" => Part::All,
                    _ => return Err(bad(a, &v)),
                };
            }
            "--dts" => {
                let v = val()?;
                let d: Result<Vec<f64>, _> =
                    v.split(',').map(|x| x.trim().parse::<f64>()).collect();
                o.dts = d.map_err(|_| bad(a, &v))?;
                if o.dts.is_empty() || o.dts.iter().any(|x| !(*x > 0.0 && x.is_finite())) {
                    return Err(bad(a, &v));
                }
            }
            "--duration" | "--segment" => {
                let v = val()?;
                let x: f64 = v.parse().map_err(|_| bad(a, &v))?;
                if !(x > 0.0 && x.is_finite()) {
                    return Err(bad(a, &v));
                }
                if a == "--duration" {
                    o.duration = x;
                } else {
                    o.segment = x;
                }
            }
            "--torque" => {
                let v = val()?;
                let d: Result<Vec<f64>, _> =
                    v.split(',').map(|x| x.trim().parse::<f64>()).collect();
                match d.as_deref() {
                    Ok([lo, hi]) if 0.0 <= *lo && lo <= hi && hi.is_finite() => {
                        o.torque = (*lo, *hi)
                    }
                    _ => return Err(bad(a, &v)),
                }
            }
            "--ref-substeps" => {
                let v = val()?;
                o.ref_substeps = v.parse().map_err(|_| bad(a, &v))?;
                if o.ref_substeps == 0 {
                    return Err(bad(a, &v));
                }
            }
            other => return Err(CrosscheckError::Usage(format!("unknown flag {other}"))),
        }
    }
    // The simulate part needs whole numbers of steps: check before anything runs.
    let usage = |m: String| CrosscheckError::Usage(m);
    let h_ref = o.dts.iter().copied().fold(f64::INFINITY, f64::min) / o.ref_substeps as f64;
    for &dt in &o.dts {
        if whole_steps(o.duration, dt).is_none() || whole_steps(dt, h_ref).is_none() {
            return Err(usage(format!(
                "--duration {} must be a whole number of every --dts step, and every step a multiple of min(dt)/{}",
                o.duration, o.ref_substeps
            )));
        }
        if whole_steps(o.segment, dt).is_none() {
            return Err(usage(format!(
                "--segment {} must be a whole number of every --dts step (torque switches on step boundaries), {dt} is not",
                o.segment
            )));
        }
    }
    if !payload_given {
        let p = o.robot.with_extension("payload.ron");
        if p.is_file() {
            o.payload = Some(p);
        }
    }
    Ok(o)
}

/// SplitMix64 (Steele, Lea, Flood 2014): a tiny seeded generator, enough for test states.
struct SplitMix64(u64);
impl SplitMix64 {
    fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    /// Uniform in [lo, hi).
    fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * ((self.next_u64() >> 11) as f64 / (1u64 << 53) as f64)
    }
}

fn run_cmd(cmd: &mut Command, what: &str) -> Result<String, CrosscheckError> {
    Ok(crate::proc::run_cmd(cmd, what)?)
}

impl From<crate::proc::ProcessFailure> for CrosscheckError {
    fn from(f: crate::proc::ProcessFailure) -> Self {
        CrosscheckError::Process {
            what: f.what,
            detail: f.detail,
        }
    }
}

fn parse_json(text: &str, what: &str) -> Result<Value, CrosscheckError> {
    serde_json::from_str(text).map_err(|e| CrosscheckError::Output {
        what: what.into(),
        detail: e.to_string(),
    })
}

/// The venv's python, creating `target/pyenv` with pinocchio and numpy when missing.
pub(crate) fn python(root: &Path) -> Result<PathBuf, CrosscheckError> {
    let env = root.join("target/pyenv");
    let py = env.join("bin/python");
    let ok = py.is_file()
        && Command::new(&py)
            .args(["-c", "import pinocchio, numpy"])
            .output()
            .map(|o| o.status.success())
            .unwrap_or(false);
    if !ok {
        eprintln!(
            "crosscheck: creating {} (pip install pin numpy)",
            env.display()
        );
        run_cmd(
            Command::new("python3").arg("-m").arg("venv").arg(&env),
            "python3 -m venv target/pyenv",
        )?;
        run_cmd(
            Command::new(env.join("bin/pip")).args(["install", "--quiet", "pin", "numpy"]),
            "pip install pin numpy",
        )?;
    }
    Ok(py)
}

/// Flattens a JSON number / (nested) array into numbers.
fn flatten(v: &Value, out: &mut Vec<f64>) -> bool {
    match v {
        Value::Number(n) => {
            out.push(n.as_f64().unwrap_or(f64::NAN));
            true
        }
        Value::Array(a) => a.iter().all(|x| flatten(x, out)),
        _ => false,
    }
}

fn get<'a>(v: &'a Value, key: &str) -> Option<&'a Value> {
    key.split('.').try_fold(v, |v, k| v.get(k))
}

/// Relative error of one quantity in one state: `(err, scale)` with `err = max|a − b| / scale`.
fn rel_error(key: &str, ours: &Value, pin: &Value) -> Result<(f64, f64), String> {
    let (mut a, mut b) = (Vec::new(), Vec::new());
    let oa = get(ours, key).ok_or_else(|| format!("ffsm output lacks {key}"))?;
    let pb = get(pin, key).ok_or_else(|| format!("pinocchio output lacks {key}"))?;
    if !flatten(oa, &mut a) || !flatten(pb, &mut b) {
        return Err(format!("{key}: not numeric"));
    }
    if a.len() != b.len() {
        return Err(format!(
            "{key}: ffsm has {} entries, pinocchio {}",
            a.len(),
            b.len()
        ));
    }
    if key.ends_with("quaternion_wxyz") {
        // q and −q are the same rotation: align the sign.
        let d: f64 = a.iter().zip(&b).map(|(x, y)| x * y).sum();
        if d < 0.0 {
            a.iter_mut().for_each(|x| *x = -*x);
        }
    }
    let diff = a
        .iter()
        .zip(&b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max);
    let scale = if key == "momentum" {
        pin.get("momentum_scale")
            .and_then(Value::as_f64)
            .unwrap_or(0.0)
    } else {
        b.iter().map(|x| x.abs()).fold(0.0, f64::max)
    };
    let scale = if scale > 0.0 { scale } else { 1.0 };
    Ok((diff / scale, scale))
}

/// The `cargo xtask crosscheck` entry point for the task table.
pub fn task(args: &[String]) -> Result<(), String> {
    run(args).map_err(|e| e.to_string())
}

/// Runs the cross-check with command-line `args` (after `crosscheck`).
pub fn run(args: &[String]) -> Result<(), CrosscheckError> {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .map(Path::to_path_buf)
        .unwrap_or_default();
    let o = parse_opts(&root, args)?;
    let mut failed = 0;
    // The inspect and simulate parts drive the `ffsm` binary; the derivatives part calls
    // ffsm-dynamics in process.
    if o.part.has(Part::Inspect) || o.part.has(Part::Simulate) {
        let ffsm = crate::proc::build_ffsm(&root, "crosscheck")?;
        let py = python(&root)?;
        let dir = crosscheck_dir(&root)?;
        let model = load_robot(&o.robot, o.payload.as_deref())?;
        // A first call at q = 0 tells the joint names and the payload as ffsm applied it.
        let probe = parse_json(
            &run_cmd(
                &mut inspect_cmd(
                    &ffsm,
                    &o,
                    &[format!("--q={}", join(&vec![0.0; model.nq()]))],
                ),
                "ffsm inspect",
            )?,
            "ffsm inspect",
        )?;
        if o.part.has(Part::Inspect) {
            failed += inspect_part(&o, &ffsm, &py, &root, &dir, &probe, model.nq())?;
        }
        if o.part.has(Part::Simulate) {
            if o.part == Part::All {
                println!();
            }
            failed += simulate_part(&o, &ffsm, &py, &root, &dir, &probe, &model)?;
        }
    }
    if o.part.has(Part::Derivatives) {
        if o.part == Part::All {
            println!();
        }
        let py = python(&root)?;
        let dir = crosscheck_dir(&root)?;
        failed += derivatives::part(&o, &py, &root, &dir)?;
    }
    if failed > 0 {
        return Err(CrosscheckError::Exceeded(failed));
    }
    Ok(())
}

/// `target/crosscheck/`, created if missing: the requests and intermediate files.
fn crosscheck_dir(root: &Path) -> Result<PathBuf, CrosscheckError> {
    let dir = root.join("target/crosscheck");
    std::fs::create_dir_all(&dir).map_err(|e| CrosscheckError::Io(dir.clone(), e))?;
    Ok(dir)
}

/// The robot model of `robot` with the payload merged, as `ffsm` loads it.
fn load_robot(
    robot: &Path,
    payload: Option<&Path>,
) -> Result<ffsm_dynamics::Model, CrosscheckError> {
    let err = |p: &Path, e: &dyn std::fmt::Display| CrosscheckError::Output {
        what: format!("loading {}", p.display()),
        detail: e.to_string(),
    };
    let model = ffsm_dynamics::Model::from_urdf_file(robot).map_err(|e| err(robot, &e))?;
    match payload {
        None => Ok(model),
        Some(p) => ffsm_dynamics::Payload::from_ron_file(p)
            .and_then(|pl| model.with_payload(&pl))
            .map_err(|e| err(p, &e)),
    }
}

/// The payload as `model` applied it, in the form of `ffsm inspect --json`'s `payload` key
/// (docs/conventions.md): the receiving body's link name, mass, centre of mass and inertia
/// about it in that body's frame; `null` without a payload.
fn payload_json(model: &ffsm_dynamics::Model) -> Value {
    model.payload().map_or(Value::Null, |p| {
        let i = &p.inertia;
        json!({
            "link": model.bodies()[p.body].name,
            "mass": p.mass,
            "com": [p.com.x, p.com.y, p.com.z],
            "inertia": (0..3).map(|r| [i[(r, 0)], i[(r, 1)], i[(r, 2)]]).collect::<Vec<_>>(),
        })
    })
}

fn inspect_cmd(ffsm: &Path, o: &Opts, extra: &[String]) -> Command {
    let mut c = Command::new(ffsm);
    c.arg("inspect").arg("--robot").arg(&o.robot);
    if let Some(p) = &o.payload {
        c.arg("--payload").arg(p);
    }
    c.arg("--ee").arg(&o.ee).arg("--json").args(extra);
    c
}

fn payload_label(o: &Opts) -> String {
    o.payload
        .as_ref()
        .map_or("none".into(), |p| p.display().to_string())
}

/// The inspect part: returns the number of quantities beyond `--tol`.
fn inspect_part(
    o: &Opts,
    ffsm: &Path,
    py: &Path,
    root: &Path,
    dir: &Path,
    probe: &Value,
    n: usize,
) -> Result<usize, CrosscheckError> {
    let mut rng = SplitMix64(o.seed);
    let mut states = Vec::with_capacity(o.states);
    let mut ours = Vec::with_capacity(o.states);
    for _ in 0..o.states {
        let q: Vec<f64> = (0..n)
            .map(|_| rng.uniform(-std::f64::consts::PI, std::f64::consts::PI))
            .collect();
        let qd: Vec<f64> = (0..n).map(|_| rng.uniform(-0.5, 0.5)).collect();
        let pos: Vec<f64> = (0..3).map(|_| rng.uniform(-3.0, 3.0)).collect();
        let quat = random_quat(&mut rng);
        let pose: Vec<f64> = pos.iter().chain(&quat).copied().collect();
        let out = run_cmd(
            &mut inspect_cmd(
                ffsm,
                o,
                &[
                    format!("--q={}", join(&q)),
                    format!("--qd={}", join(&qd)),
                    format!("--base-pose={}", join(&pose)),
                ],
            ),
            "ffsm inspect",
        )?;
        ours.push(parse_json(&out, "ffsm inspect")?);
        states.push(json!({
            "q": q, "qd": qd,
            "base_pose": {"position": pos, "quaternion_wxyz": quat},
        }));
    }

    let req_path = dir.join("request.json");
    let req = json!({
        "urdf": o.robot, "ee": o.ee, "joint_names": probe["joint_names"],
        "payload": probe["payload"], "states": states,
    });
    std::fs::write(&req_path, req.to_string())
        .map_err(|e| CrosscheckError::Io(req_path.clone(), e))?;
    let script = root.join("xtask/py/pin_inspect.py");
    let pin_out = run_cmd(
        Command::new(py).arg(&script).arg(&req_path),
        "xtask/py/pin_inspect.py",
    )?;
    let pins = parse_json(&pin_out, "pin_inspect.py")?;
    let pins = pins.as_array().cloned().unwrap_or_default();
    if pins.len() != ours.len() {
        return Err(CrosscheckError::Output {
            what: "pin_inspect.py".into(),
            detail: format!("{} results for {} states", pins.len(), ours.len()),
        });
    }

    println!(
        "crosscheck inspect: ffsm inspect vs Pinocchio, robot {}, payload {}, ee {:?}, {} states (seed {}), n = {n}",
        o.robot.display(),
        payload_label(o),
        o.ee,
        o.states,
        o.seed
    );
    println!(
        "payload as applied by ffsm (added in Pinocchio to that link's joint): {}",
        probe["payload"]
    );
    println!(
        "relative error = max|ffsm - pin| / max|pin| per state (momentum: / max|momentum of the joint motion, base at rest|)"
    );
    println!(
        "{:<26} {:>14} {:>14} {:>7}  verdict",
        "quantity", "max rel error", "scale there", "state"
    );
    let mut failed = 0;
    for key in KEYS {
        let mut worst: Option<(f64, f64, usize)> = None;
        for (i, (a, b)) in ours.iter().zip(&pins).enumerate() {
            let (e, s) = rel_error(key, a, b).map_err(|detail| CrosscheckError::Output {
                what: "comparison".into(),
                detail,
            })?;
            if worst.is_none_or(|w| e.is_nan() || e > w.0) {
                worst = Some((e, s, i));
            }
        }
        // With no state there is nothing to compare: report zero.
        let worst = worst.unwrap_or((0.0, 0.0, 0));
        let ok = worst.0 <= o.tol;
        if !ok {
            failed += 1;
        }
        println!(
            "{key:<26} {:>14.3e} {:>14.3e} {:>7}  {}",
            worst.0,
            worst.1,
            worst.2,
            if ok { "ok" } else { "EXCEEDS" }
        );
    }
    if failed == 0 {
        println!("inspect: all {} quantities within {:e}", KEYS.len(), o.tol);
    }
    Ok(failed)
}

/// A uniformly random unit quaternion `[w, x, y, z]` (rejection sampling in the 4-ball shell).
fn random_quat(rng: &mut SplitMix64) -> Vec<f64> {
    loop {
        let v: Vec<f64> = (0..4).map(|_| rng.uniform(-1.0, 1.0)).collect();
        let nn = v.iter().map(|x| x * x).sum::<f64>().sqrt();
        if (0.2..=1.0).contains(&nn) {
            break v.iter().map(|x| x / nn).collect();
        }
    }
}

/// A whole number of `step`s in `t`, or `None`.
fn whole_steps(t: f64, step: f64) -> Option<usize> {
    let k = (t / step).round();
    // k is a non-negative integer below 1e9 here, so the cast is exact.
    ((k * step - t).abs() <= 1e-9 * t.max(step) && (0.0..1e9).contains(&k)).then_some(k as usize)
}

/// Reads a `traj.csv` for `n` joints written by `ffsm simulate`
/// (`ffsm_report::csv::TrajLayout`): its rows.
fn read_traj(path: &Path, n: usize) -> Result<Vec<Vec<f64>>, CrosscheckError> {
    let text = std::fs::read_to_string(path).map_err(|e| CrosscheckError::Io(path.into(), e))?;
    TrajLayout::new(n)
        .parse(&text)
        .map_err(|e| CrosscheckError::Output {
            what: format!("{} line {}", path.display(), e.line),
            detail: format!("{}: {}", e.field, e.message),
        })
}

/// ffsm's accelerations `[ẍ_b; q̈]` at every trajectory row, at the row's own state
/// (its base twist, not the zero-momentum one): by the floating-base ABA
/// (Featherstone 2008 §7.3, §9.3; what `Simulator` integrates) and by
/// `H⁻¹([0; τ] − c)` with `H` from CRBA (Table 6.2) and `c` from RNEA (Table 5.1),
/// paper eq. 1 with `F_b = 0`, `F_e = 0`.
fn ffsm_accelerations(
    model: &ffsm_dynamics::Model,
    rows: &[Vec<f64>],
    schedule: &TorqueSchedule,
    dt: f64,
) -> Result<Value, CrosscheckError> {
    use ffsm_spatial::{Force, Motion, Transform, quat};
    use nalgebra::{DVector, Quaternion, UnitQuaternion, Vector3};
    let n = model.nq();
    let mut data = ffsm_dynamics::Data::new(model);
    let err = |k: usize, e: &dyn std::fmt::Display| CrosscheckError::Output {
        what: format!("ffsm-dynamics at traj row {k} (dt {dt})"),
        detail: e.to_string(),
    };
    let (mut aba, mut hc) = (Vec::new(), Vec::new());
    let l = TrajLayout::new(n);
    for (k, r) in rows.iter().enumerate() {
        let v3 = |i: usize| Vector3::new(r[i], r[i + 1], r[i + 2]);
        let w = l.base_quaternion().start;
        let rq = UnitQuaternion::new_normalize(Quaternion::new(r[w], r[w + 1], r[w + 2], r[w + 3]));
        let pose = Transform::new(quat::to_matrix(&rq), v3(l.base_position().start));
        let q = &r[l.q()];
        let x = Motion::new(v3(l.base_twist().start), v3(l.base_twist().start + 3));
        let qd = &r[l.qd()];
        let tau = schedule.at(k as f64 * dt);
        ffsm_dynamics::aba(model, &mut data, &pose, q, &x, qd, tau, &Force::zero())
            .map_err(|e| err(k, &e))?;
        let mut a: Vec<f64> = data.base_acc.to_vector().iter().copied().collect();
        a.extend(data.qdd.iter());
        aba.push(a);
        ffsm_dynamics::crba(model, &mut data, &pose, q).map_err(|e| err(k, &e))?;
        let h = data.ff.mass_matrix();
        ffsm_dynamics::nonlinear_effects(model, &mut data, &pose, q, &x, qd)
            .map_err(|e| err(k, &e))?;
        let mut rhs = DVector::<f64>::zeros(6 + n);
        for i in 0..6 {
            rhs[i] = -data.ff.c_b[i];
        }
        for i in 0..n {
            rhs[6 + i] = tau[i] - data.ff.c_m[i];
        }
        let chol = h
            .cholesky()
            .ok_or_else(|| err(k, &"H is not positive definite"))?;
        hc.push(chol.solve(&rhs).iter().copied().collect::<Vec<f64>>());
    }
    Ok(json!({"aba": aba, "hc": hc}))
}

fn run_f64(v: &Value, path: &str) -> Result<f64, CrosscheckError> {
    get(v, path)
        .and_then(Value::as_f64)
        .ok_or_else(|| CrosscheckError::Output {
            what: "pin_simulate.py".into(),
            detail: format!("no number at {path}"),
        })
}

/// The simulate part: returns the number of checks beyond their tolerance.
fn simulate_part(
    o: &Opts,
    ffsm: &Path,
    py: &Path,
    root: &Path,
    dir: &Path,
    probe: &Value,
    model: &ffsm_dynamics::Model,
) -> Result<usize, CrosscheckError> {
    let n = model.nq();
    // Seeded random initial state and torque schedule (a different stream from the inspect part).
    let mut rng = SplitMix64(o.seed ^ 0x5151_0000_0000_0001);
    let joints: Vec<_> = model.joints().collect();
    let q0: Vec<f64> = joints
        .iter()
        .map(|j| {
            let (lo, hi) = j
                .limits
                .map_or((-std::f64::consts::PI, std::f64::consts::PI), |l| {
                    (
                        l.lower.max(-std::f64::consts::PI),
                        l.upper.min(std::f64::consts::PI),
                    )
                });
            let (c, r) = (0.5 * (lo + hi), 0.45 * (hi - lo));
            rng.uniform(c - r, c + r)
        })
        .collect();
    let qd0: Vec<f64> = joints
        .iter()
        .map(|j| {
            let v = j.limits.map_or(1.0, |l| l.velocity.min(1.0));
            rng.uniform(-0.5 * v, 0.5 * v)
        })
        .collect();
    let pos: Vec<f64> = (0..3).map(|_| rng.uniform(-1.0, 1.0)).collect();
    let quat = random_quat(&mut rng);
    let segments = o.duration / o.segment;
    let nseg = segments.ceil().max(1.0) as usize;
    let times: Vec<f64> = (0..nseg).map(|k| k as f64 * o.segment).collect();
    let taus: Vec<Vec<f64>> = (0..nseg)
        .map(|_| {
            joints
                .iter()
                .map(|j| {
                    let cap = j.limits.map_or(f64::INFINITY, |l| l.effort);
                    let m = rng.uniform(o.torque.0, o.torque.1).min(cap);
                    if rng.uniform(0.0, 1.0) < 0.5 { -m } else { m }
                })
                .collect()
        })
        .collect();
    let torques_path = dir.join("torques.csv");
    let layout = TorquesLayout::new(n);
    let mut csv = layout.header() + "\n";
    for (t, tau) in times.iter().zip(&taus) {
        layout.push_row(&mut csv, *t, tau, Precision::Shortest);
    }
    std::fs::write(&torques_path, csv).map_err(|e| CrosscheckError::Io(torques_path.clone(), e))?;
    let schedule = TorqueSchedule {
        times: times.clone(),
        taus: taus.clone(),
    };

    let mut runs = Vec::new();
    for &dt in &o.dts {
        let traj = dir.join(format!("traj_dt{dt}.csv"));
        let mut c = Command::new(ffsm);
        c.arg("simulate").arg("--robot").arg(&o.robot);
        if let Some(p) = &o.payload {
            c.arg("--payload").arg(p);
        }
        c.arg(format!("--q0={}", join(&q0)))
            .arg(format!("--qd0={}", join(&qd0)))
            .arg(format!(
                "--base-pose={}",
                join(&pos.iter().chain(&quat).copied().collect::<Vec<_>>())
            ))
            .arg("--torques")
            .arg(&torques_path)
            .arg(format!("--dt={dt:e}"))
            .arg(format!("--duration={:e}", o.duration))
            .arg("--out")
            .arg(&traj);
        run_cmd(&mut c, "ffsm simulate")?;
        let rows = read_traj(&traj, n)?;
        let acc = ffsm_accelerations(model, &rows, &schedule, dt)?;
        let acc_path = dir.join(format!("ffsm_acc_dt{dt}.json"));
        std::fs::write(&acc_path, acc.to_string())
            .map_err(|e| CrosscheckError::Io(acc_path.clone(), e))?;
        runs.push(json!({"dt": dt, "traj_csv": traj, "acc_json": acc_path}));
    }
    let req_path = dir.join("simulate_request.json");
    let req = json!({
        "urdf": o.robot, "ee": o.ee, "joint_names": probe["joint_names"],
        "payload": probe["payload"], "q0": q0, "qd0": qd0,
        "base_pose": {"position": pos, "quaternion_wxyz": quat},
        "torques": {"times": times, "taus": taus},
        "duration": o.duration, "ref_substeps": o.ref_substeps, "runs": runs,
    });
    std::fs::write(&req_path, req.to_string())
        .map_err(|e| CrosscheckError::Io(req_path.clone(), e))?;
    let out = run_cmd(
        Command::new(py)
            .arg(root.join("xtask/py/pin_simulate.py"))
            .arg(&req_path),
        "xtask/py/pin_simulate.py",
    )?;
    let res = parse_json(&out, "pin_simulate.py")?;
    let rres = res["runs"].as_array().cloned().unwrap_or_default();
    if rres.len() != o.dts.len() {
        return Err(CrosscheckError::Output {
            what: "pin_simulate.py".into(),
            detail: format!("{} results for {} runs", rres.len(), o.dts.len()),
        });
    }

    println!(
        "crosscheck simulate: ffsm simulate vs Pinocchio, robot {}, payload {}, n = {n}, duration {} s, seed {}",
        o.robot.display(),
        payload_label(o),
        o.duration,
        o.seed
    );
    println!(
        "initial state: q0 = [{}] rad, qd0 = [{}] rad/s, base pose = [{}] (zero momentum)",
        fmt_list(&q0),
        fmt_list(&qd0),
        fmt_list(&pos.iter().chain(&quat).copied().collect::<Vec<_>>())
    );
    println!(
        "torques: {nseg} segments of {} s, |tau| uniform in [{}, {}] N·m (capped at the URDF effort), random sign; {}",
        o.segment,
        o.torque.0,
        o.torque.1,
        torques_path.display()
    );
    let mut failed = 0;
    let verdict = |ok: bool| if ok { "ok" } else { "EXCEEDS" };

    println!(
        "\n(i) accelerations at every traj.csv row (the row's own state and base twist): Pinocchio ABA vs ffsm"
    );
    println!(
        "    relative error = max over rows |ffsm - pin| / max over rows |pin|; xdd_b = d/dt[v_o; w] (Σ_I); tol {:e}",
        o.tol
    );
    println!(
        "{:>8} {:>6} {:>12} {:>12} {:>12} {:>12} {:>10} {:>12}  verdict",
        "dt", "rows", "xdd_b ABA", "qdd ABA", "xdd_b H\\c", "qdd H\\c", "cond(H)", "mom. drift"
    );
    for r in &rres {
        let e: Vec<f64> = [
            "acc.base_acc_aba",
            "acc.qdd_aba",
            "acc.base_acc_hc",
            "acc.qdd_hc",
        ]
        .iter()
        .map(|k| run_f64(r, k))
        .collect::<Result<_, _>>()?;
        let ok = e.iter().all(|x| *x <= o.tol);
        failed += usize::from(!ok);
        println!(
            "{:>8} {:>6} {:>12.3e} {:>12.3e} {:>12.3e} {:>12.3e} {:>10.2e} {:>12.3e}  {}",
            run_f64(r, "dt")?,
            run_f64(r, "rows")?,
            e[0],
            e[1],
            e[2],
            e[3],
            run_f64(r, "cond_H")?,
            run_f64(r, "momentum_drift")?,
            verdict(ok)
        );
    }
    println!(
        "    cond(H) = largest condition number of the mass matrix along the run (round-off ~ cond(H) x 1e-16);"
    );
    println!(
        "    mom. drift = max|momentum column of traj.csv| / max|momentum of the joint motion with the base at rest| (informative)"
    );

    println!(
        "\n(ii) same scheme (RK4 + RKMK on SO(3), as ffsm_dynamics::Simulator) with Pinocchio's ABA in every stage,"
    );
    println!(
        "     from Pinocchio's own zero-momentum initial state; relative error per column group over the run; tol {:e}",
        o.sim_tol
    );
    println!(
        "{:>8} {:>12} {:>12} {:>12} {:>12} {:>12}  verdict",
        "dt", "base pos", "base quat", "q", "base twist", "qd"
    );
    let groups = ["base_position", "base_quaternion", "q", "base_twist", "qd"];
    for r in &rres {
        let e: Vec<f64> = groups
            .iter()
            .map(|g| run_f64(r, &format!("same_scheme.{g}.error")))
            .collect::<Result<_, _>>()?;
        let ok = e.iter().all(|x| *x <= o.sim_tol);
        failed += usize::from(!ok);
        println!(
            "{:>8} {:>12.3e} {:>12.3e} {:>12.3e} {:>12.3e} {:>12.3e}  {}",
            run_f64(r, "dt")?,
            e[0],
            e[1],
            e[2],
            e[3],
            e[4],
            verdict(ok)
        );
    }

    println!(
        "\n(iii) ffsm's error against a scheme-independent reference: classical RK4 on (p, quaternion in R^4,"
    );
    println!(
        "      Pinocchio base velocity, q, qd), step {:e} s ({} steps); error = max over column groups of (ii)'s measure",
        run_f64(&res, "ref_dt")?,
        run_f64(&res, "ref_steps")?
    );
    println!(
        "      observed order p = log(e_prev/e)/log(dt_prev/dt); required 3.5 <= p <= 4.5 where e > 100 x (ii)'s difference (round-off floor)"
    );
    println!(
        "{:>8} {:>12} {:>12} {:>10} {:>8}  verdict",
        "dt", "error", "(ii) floor", "e_prev/e", "order"
    );
    let mut prev: Option<(f64, f64)> = None;
    for r in &rres {
        let dt = run_f64(r, "dt")?;
        let e = run_f64(r, "vs_ref_max")?;
        let floor = run_f64(r, "same_scheme_max")?;
        let (ratio, order, v) = match prev {
            None => (String::from("-"), String::from("-"), "-"),
            Some((dp, ep)) => {
                let p = (ep / e).ln() / (dp / dt).ln();
                let resolved = e > 100.0 * floor;
                let ok = !resolved || (3.5..=4.5).contains(&p);
                failed += usize::from(!ok);
                (
                    format!("{:.2}", ep / e),
                    format!("{p:.2}"),
                    if !resolved {
                        "at round-off floor"
                    } else if ok {
                        "ok"
                    } else {
                        "EXCEEDS"
                    },
                )
            }
        };
        println!("{dt:>8} {e:>12.3e} {floor:>12.3e} {ratio:>10} {order:>8}  {v}");
        prev = Some((dt, e));
    }
    if failed == 0 {
        println!("simulate: all checks within tolerance");
    }
    Ok(failed)
}

fn fmt_list(v: &[f64]) -> String {
    v.iter()
        .map(|x| format!("{x:.4}"))
        .collect::<Vec<_>>()
        .join(", ")
}
