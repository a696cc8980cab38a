//! The derivatives part of `cargo xtask crosscheck`: ffsm-dynamics' `rnea_derivatives` and `aba_derivatives` against Pinocchio's `computeRNEADerivatives` / `computeABADerivatives` (xtask/py/pin_derivatives.py) at seeded random states.
//!
//! For each robot and each of `--states` seeded random states (base pose, base twist `ẋ_b`,
//! base acceleration `ẍ_b`, `q`, `q̇`, `q̈`, `τ`, base wrench `F_b`) it evaluates the two
//! derivative algorithms with ffsm-dynamics in process and hands the states and ffsm's
//! matrices to pin_derivatives.py, which computes Pinocchio's analytical derivatives on the
//! same URDF (free-flyer root, the payload as ffsm applied it, gravity zero), maps them into
//! ffsm's conventions (docs/conventions.md, "Derivatives"; the mapping is derived in
//! docs/crosscheck.md) and measures `max|ffsm − pin| / max|pin|` per matrix and state. A glue
//! self-check differentiates Pinocchio's plain `rnea` / `aba`, written in ffsm's variables,
//! by fourth-order central differences and compares the mapped matrices with them, so that a
//! disagreement is attributable to ffsm or to the mapping.

use super::{
    CrosscheckError, Opts, SplitMix64, load_robot, parse_json, payload_json, random_quat, run_cmd,
};
use ffsm_spatial::{Force, Motion, Transform, Vec3, quat};
use nalgebra::DMatrix;
use serde_json::{Value, json};
use std::path::{Path, PathBuf};
use std::process::Command;

/// Steps of the glue self-check's fourth-order central differences (pin_derivatives.py),
/// along the configuration (short: truncation `O(h⁴)` against rounding `O(ε/h)`, and the ABA
/// of ffsm7 with its payload curves sharply in `q` at some states) and
/// along velocities, accelerations and forces (both functions are polynomials of degree at most
/// two there, so the stencil is exact and a long step only reduces rounding).
const FD_STEP_Q: f64 = 2e-4;
const FD_STEP_V: f64 = 1e-1;

/// Half-widths of the uniform state distributions (docs/crosscheck.md).
const QD_RANGE: f64 = 0.5;
const QDD_RANGE: f64 = 1.0;
const TWIST_RANGE: f64 = 0.5;
const ACC_RANGE: f64 = 1.0;
const FORCE_RANGE: f64 = 20.0;
const POS_RANGE: f64 = 3.0;

/// The quantities compared, in printing order: (key in the JSON, label, a derivative matrix).
const ROWS: [(&str, &str, bool); 8] = [
    ("rnea", "[F_b; tau] (rnea)", false),
    ("drnea_dq", "drnea_dq", true),
    ("drnea_dv", "drnea_dv", true),
    ("mass", "mass (drnea_da)", true),
    ("aba", "[xdd_b; qdd] (aba)", false),
    ("daba_dq", "daba_dq", true),
    ("daba_dv", "daba_dv", true),
    ("daba_dtau", "daba_dtau", true),
];

/// The robots of the derivatives part: the one of `--robot` (with its payload as for the
/// other parts) when given, otherwise ffsm7 (with `--payload` / its own payload RON) and the
/// shipped sat6 and dual6, each with its own `<robot>.payload.ron` unless `--no-payload`.
pub(super) fn robots(o: &Opts, root: &Path) -> Vec<(PathBuf, Option<PathBuf>)> {
    let mut out = vec![(o.robot.clone(), o.payload.clone())];
    if !o.robot_given {
        for name in ["sat6", "dual6"] {
            let urdf = root.join(format!("robots/{name}.urdf"));
            let ron = urdf.with_extension("payload.ron");
            let payload = (!o.no_payload && ron.is_file()).then_some(ron);
            out.push((urdf, payload));
        }
    }
    out
}

/// A matrix as row-major nested arrays.
fn matrix_json(m: &DMatrix<f64>) -> Value {
    Value::Array(
        m.row_iter()
            .map(|r| Value::Array(r.iter().map(|x| json!(x)).collect()))
            .collect(),
    )
}

fn uniform_vec(rng: &mut SplitMix64, k: usize, half: f64) -> Vec<f64> {
    (0..k).map(|_| rng.uniform(-half, half)).collect()
}

fn v3(s: &[f64]) -> Vec3 {
    Vec3::new(s[0], s[1], s[2])
}

/// One seeded random state and ffsm's values and derivatives there, as the request's JSON.
fn state(
    model: &ffsm_dynamics::Model,
    data: &mut ffsm_dynamics::Data,
    rng: &mut SplitMix64,
    k: usize,
) -> Result<Value, CrosscheckError> {
    let n = model.nq();
    let q: Vec<f64> = uniform_vec(rng, n, std::f64::consts::PI);
    let qd = uniform_vec(rng, n, QD_RANGE);
    let qdd = uniform_vec(rng, n, QDD_RANGE);
    let tau = uniform_vec(rng, n, FORCE_RANGE);
    let twist = uniform_vec(rng, 6, TWIST_RANGE);
    let acc = uniform_vec(rng, 6, ACC_RANGE);
    let wrench = uniform_vec(rng, 6, FORCE_RANGE);
    let pos = uniform_vec(rng, 3, POS_RANGE);
    let wxyz = random_quat(rng);
    let err = |e: &dyn std::fmt::Display| CrosscheckError::Output {
        what: format!("ffsm-dynamics at derivatives state {k}"),
        detail: e.to_string(),
    };
    let rq = quat::from_wxyz(&[wxyz[0], wxyz[1], wxyz[2], wxyz[3]]).map_err(|e| err(&e))?;
    let pose = Transform::new(quat::to_matrix(&rq), v3(&pos));
    let xd = Motion::new(v3(&twist[..3]), v3(&twist[3..]));
    let xdd = Motion::new(v3(&acc[..3]), v3(&acc[3..]));
    let fb = Force::new(v3(&wrench[..3]), v3(&wrench[3..]));
    let stack =
        |top: &[f64], rest: &[f64]| -> Vec<f64> { top.iter().chain(rest).copied().collect() };

    ffsm_dynamics::rnea_derivatives(model, data, &pose, &q, &xd, &qd, &xdd, &qdd)
        .map_err(|e| err(&e))?;
    let d = &data.deriv;
    let (drnea_dq, drnea_dv, mass) = (
        matrix_json(&d.drnea_dq),
        matrix_json(&d.drnea_dv),
        matrix_json(&d.mass),
    );
    let rnea = stack(data.base_wrench.to_vector().as_slice(), data.tau.as_slice());
    ffsm_dynamics::aba_derivatives(model, data, &pose, &q, &xd, &qd, &tau, &fb)
        .map_err(|e| err(&e))?;
    let d = &data.deriv;
    let aba = stack(data.base_acc.to_vector().as_slice(), data.qdd.as_slice());
    Ok(json!({
        "base_pose": {"position": pos, "quaternion_wxyz": wxyz},
        "base_twist": twist, "base_acc": acc, "q": q, "qd": qd, "qdd": qdd,
        "tau": tau, "base_wrench": wrench,
        "ffsm": {
            "rnea": rnea, "aba": aba,
            "drnea_dq": drnea_dq, "drnea_dv": drnea_dv, "mass": mass,
            "daba_dq": matrix_json(&d.daba_dq), "daba_dv": matrix_json(&d.daba_dv),
            "daba_dtau": matrix_json(&d.daba_dtau),
        },
    }))
}

fn out_err(detail: String) -> CrosscheckError {
    CrosscheckError::Output {
        what: "pin_derivatives.py".into(),
        detail,
    }
}

fn numbers(v: &Value, key: &str) -> Result<Vec<f64>, CrosscheckError> {
    v.get(key)
        .and_then(Value::as_array)
        .map(|a| a.iter().map(|x| x.as_f64().unwrap_or(f64::NAN)).collect())
        .ok_or_else(|| out_err(format!("no list {key}")))
}

/// The largest entry (NaN counting as the largest) and its index.
fn worst(v: &[f64]) -> (f64, usize) {
    v.iter()
        .enumerate()
        .fold((f64::NEG_INFINITY, 0), |(m, i), (j, &x)| {
            if x.is_nan() || (!m.is_nan() && x > m) {
                (x, j)
            } else {
                (m, i)
            }
        })
}

/// The derivatives part for every robot of [`robots`]: returns the number of quantities
/// beyond `--tol` or whose glue self-check is beyond `--glue-tol`.
pub(super) fn part(o: &Opts, py: &Path, root: &Path, dir: &Path) -> Result<usize, CrosscheckError> {
    let mut failed = 0;
    for (i, (urdf, payload)) in robots(o, root).iter().enumerate() {
        if i > 0 {
            println!();
        }
        failed += robot_part(o, py, root, dir, urdf, payload.as_deref())?;
    }
    Ok(failed)
}

fn robot_part(
    o: &Opts,
    py: &Path,
    root: &Path,
    dir: &Path,
    urdf: &Path,
    payload: Option<&Path>,
) -> Result<usize, CrosscheckError> {
    let model = load_robot(urdf, payload)?;
    let n = model.nq();
    let mut data = ffsm_dynamics::Data::new(&model);
    // One stream per robot, independent of the other parts' streams.
    let mut rng = SplitMix64(o.seed ^ 0xDE21_0000_0000_0002);
    let states = (0..o.states)
        .map(|k| state(&model, &mut data, &mut rng, k))
        .collect::<Result<Vec<_>, _>>()?;
    let stem = urdf
        .file_stem()
        .map_or("robot".into(), |s| s.to_string_lossy().into_owned());
    let req_path = dir.join(format!("derivatives_{stem}.json"));
    let req = json!({
        "urdf": urdf, "ee": o.ee,
        "joint_names": model.joints().map(|j| j.name.clone()).collect::<Vec<_>>(),
        "payload": payload_json(&model), "fd_step_q": FD_STEP_Q, "fd_step_v": FD_STEP_V, "states": states,
    });
    std::fs::write(&req_path, req.to_string())
        .map_err(|e| CrosscheckError::Io(req_path.clone(), e))?;
    let out = run_cmd(
        Command::new(py)
            .arg(root.join("xtask/py/pin_derivatives.py"))
            .arg(&req_path),
        "xtask/py/pin_derivatives.py",
    )?;
    let res = parse_json(&out, "pin_derivatives.py")?;

    println!(
        "crosscheck derivatives: ffsm-dynamics rnea_derivatives / aba_derivatives vs Pinocchio computeRNEADerivatives / computeABADerivatives"
    );
    println!(
        "robot {}, payload {}, n = {n}, {} states (seed {}); request and states in {}",
        urdf.display(),
        payload.map_or("none".into(), |p| p.display().to_string()),
        o.states,
        o.seed,
        req_path.display()
    );
    println!(
        "states uniform: q in [-pi, pi], qd in ±{QD_RANGE}, qdd in ±{QDD_RANGE}, base twist in ±{TWIST_RANGE}, base acc in ±{ACC_RANGE}, tau and F_b in ±{FORCE_RANGE}, base position in ±{POS_RANGE}, random attitude"
    );
    println!(
        "error = max|ffsm - pin| / max|pin| per state, worst state; tol {:e}",
        o.tol
    );
    println!(
        "glue = max|pin mapped - central differences of pin's rnea/aba in ffsm's variables (4th order, steps {FD_STEP_Q:e} in q, {FD_STEP_V:e} in v, a, tau)| / max|pin mapped|, worst state; tol {:e}",
        o.glue_tol
    );
    println!(
        "{:<20} {:>14} {:>12} {:>6} {:>12}  verdict",
        "quantity", "max rel error", "scale there", "state", "glue"
    );
    let mut failed = 0;
    let mut details = Vec::new();
    for (key, label, is_matrix) in ROWS {
        let q = res
            .get("quantities")
            .and_then(|v| v.get(key))
            .ok_or_else(|| out_err(format!("no result for {key}")))?;
        let per = numbers(q, "per_state")?;
        let scale = numbers(q, "scale")?;
        if per.len() != o.states || scale.len() != o.states {
            return Err(out_err(format!(
                "{key}: {} results for {} states",
                per.len(),
                o.states
            )));
        }
        let (e, s) = worst(&per);
        let glue = if is_matrix {
            let g = numbers(q, "glue_per_state")?;
            Some(worst(&g).0)
        } else {
            None
        };
        let ok = e <= o.tol;
        let glue_ok = glue.is_none_or(|g| g <= o.glue_tol);
        let verdict = match (ok, glue_ok) {
            (true, true) => "ok",
            (false, true) => "EXCEEDS",
            (_, false) => "GLUE EXCEEDS",
        };
        if !(ok && glue_ok) {
            failed += 1;
        }
        if !ok {
            let w = &q["worst"];
            let bad: Vec<String> = per
                .iter()
                .enumerate()
                .filter(|(_, x)| x.is_nan() || **x > o.tol)
                .map(|(i, x)| format!("{i} ({x:.3e})"))
                .collect();
            let at = match w["col"].as_u64() {
                Some(c) => format!("row {} col {c}", w["row"]),
                None => format!("entry {}", w["row"]),
            };
            details.push(format!(
                "  {label}: largest difference in state {} at {at}: ffsm {} pin {}; states beyond tol: {}",
                w["state"],
                w["ffsm"],
                w["pin"],
                bad.join(", ")
            ));
        }
        println!(
            "{label:<20} {e:>14.3e} {:>12.3e} {s:>6} {:>12}  {verdict}",
            scale[s],
            glue.map_or("-".into(), |g| format!("{g:.3e}")),
        );
    }
    for d in &details {
        println!("{d}");
    }
    if failed == 0 {
        println!(
            "derivatives: all {} quantities within {:e} (glue self-check within {:e})",
            ROWS.len(),
            o.tol,
            o.glue_tol
        );
    }
    Ok(failed)
}

#[cfg(test)]
mod tests {
    use super::super::{Part, parse_opts};
    use super::*;

    fn root() -> PathBuf {
        PathBuf::from(env!("CARGO_MANIFEST_DIR"))
            .parent()
            .map(Path::to_path_buf)
            .unwrap_or_default()
    }

    fn opts(args: &[&str]) -> Opts {
        let args: Vec<String> = args.iter().map(|s| s.to_string()).collect();
        parse_opts(&root(), &args).unwrap_or_else(|e| panic!("{e}"))
    }

    fn names(o: &Opts) -> Vec<(String, Option<String>)> {
        let name = |p: &Path| p.file_name().map(|s| s.to_string_lossy().into_owned());
        robots(o, &root())
            .iter()
            .map(|(u, p)| (name(u).unwrap_or_default(), p.as_deref().and_then(name)))
            .collect()
    }

    #[test]
    fn default_robots_are_the_three_shipped_with_their_payloads() {
        let o = opts(&["--part", "derivatives", "--glue-tol", "1e-5"]);
        assert!(o.part == Part::Derivatives && o.part.has(Part::Derivatives));
        assert!(!o.part.has(Part::Inspect) && Part::All.has(Part::Derivatives));
        assert_eq!(o.glue_tol, 1e-5);
        let some = |s: &str| Some(s.to_string());
        assert_eq!(
            names(&o),
            vec![
                ("ffsm7.urdf".into(), some("ffsm7.payload.ron")),
                ("sat6.urdf".into(), some("sat6.payload.ron")),
                ("dual6.urdf".into(), some("dual6.payload.ron")),
            ]
        );
        let bare = opts(&["--no-payload"]);
        assert!(names(&bare).iter().all(|(_, p)| p.is_none()));
        assert_eq!(names(&bare).len(), 3);
    }

    #[test]
    fn a_given_robot_is_the_only_one() {
        let urdf = root().join("robots/sat6.urdf");
        let o = opts(&["--robot", &urdf.to_string_lossy()]);
        assert_eq!(
            names(&o),
            vec![("sat6.urdf".into(), Some("sat6.payload.ron".into()))]
        );
    }

    #[test]
    fn worst_takes_the_largest_and_any_nan() {
        assert_eq!(worst(&[1e-12, 3e-10, 2e-11]).1, 1);
        assert_eq!(worst(&[1e-12, f64::NAN, 2e-11]).1, 1);
        assert!(worst(&[0.5, f64::NAN, 2.0]).0.is_nan());
    }

    #[test]
    fn matrices_are_written_row_major() {
        let m = DMatrix::from_row_slice(2, 3, &[1.0, 2.0, 3.0, 4.0, 5.0, 6.0]);
        assert_eq!(matrix_json(&m), json!([[1.0, 2.0, 3.0], [4.0, 5.0, 6.0]]));
    }
}
