//! `ffsm inspect`: the free-floating quantities of paper eq. 1-5 at one state, and with `--derivatives` the analytical derivatives of the reduced and floating-base dynamics there, as JSON or as aligned tables.

use crate::error::CliError;
use crate::output::{
    json_f64, json_matrix, json_vector, outln, print_stdout, text_matrix, text_matrix_labelled,
    text_vector,
};
use crate::parse::{parse_base_pose, parse_list};
use crate::{InspectArgs, model_io};
use ffsm_dynamics::{
    Data, DynamicsError, FreeFloatingTerms, JointKind, Model, StateDerivatives,
    free_floating_terms, state_derivatives,
};
use ffsm_spatial::Transform;
use nalgebra::{DMatrix, Rotation3, UnitQuaternion};
use serde_json::{Value, json};
use std::fmt::Write as _;

/// Runs `ffsm inspect` and prints the result on stdout.
pub fn run(a: &InspectArgs) -> Result<(), CliError> {
    let model = model_io::load(&a.robot)?;
    let n = model.nq();
    let q = parse_list("--q", &a.q, n)?;
    let qd = match &a.qd {
        Some(s) => parse_list("--qd", s, n)?,
        None => vec![0.0; n],
    };
    let base = match &a.base_pose {
        Some(s) => parse_base_pose("--base-pose", s)?,
        None => Transform::identity(),
    };
    let qdd = match &a.qdd {
        Some(s) => parse_list("--qdd", s, n)?,
        None => vec![0.0; n],
    };
    let tau = match &a.tau {
        Some(s) => parse_list("--tau", s, n)?,
        None => vec![0.0; n],
    };
    let (ee, ee_name) = match &a.ee {
        Some(name) => (model_io::frame_index(&model, "--ee", name)?, name.clone()),
        None => model_io::default_ee(&model, "--ee")?,
    };
    let mut data = Data::new(&model);
    free_floating_terms(&model, &mut data, &base, &q, &qd, ee).map_err(numeric)?;
    let ff = &data.ff;
    check_finite(ff)?;
    let deriv = if a.derivatives {
        // In a `Data` of its own, so the printed free-floating terms stay those at --ee.
        let d = state_derivatives(&model, &mut Data::new(&model), &base, &q, &qd, &qdd, &tau)
            .map_err(numeric)?;
        if let Some(name) = d.first_non_finite() {
            return Err(CliError::Numeric {
                context: String::new(),
                message: format!("{name} is not finite"),
            });
        }
        Some(d)
    } else {
        None
    };
    if a.json {
        let mut v = to_json(&model, &base, ff);
        if let (Some(d), Value::Object(map)) = (&deriv, &mut v) {
            map.extend(derivatives_json(d));
        }
        // serde_json cannot fail on a Value with string keys.
        outln!("{}", serde_json::to_string_pretty(&v).unwrap_or_default())
    } else {
        let mut s = to_text(&model, &ee_name, &q, &qd, &base, ff);
        if let Some(d) = &deriv {
            s.push_str(&derivatives_text(d, &model, &qdd, &tau));
        }
        print_stdout(&s)
    }
}

fn numeric(e: DynamicsError) -> CliError {
    CliError::Numeric {
        context: String::new(),
        message: e.to_string(),
    }
}

/// What a row or column of a printed derivative stands for.
#[derive(Clone, Copy)]
enum Axis {
    /// The joints (n).
    Joints,
    /// The base twist `[v_o; ω]` only (6).
    BaseTwist,
    /// `[F_b; τ]`: base wrench then joint forces (6+n).
    Wrench,
    /// `[δp; δθ; q]`: the base pose's left tangent then the joints (6+n).
    Tangent,
    /// `[ẋ_b; q̇]`: the base twist then the joint rates (6+n).
    Velocity,
    /// `[ẍ_b; q̈]`: the base acceleration `[a_o; α = ω̇]` then the joint accelerations (6+n).
    Acc,
}

impl Axis {
    /// The table labels: base components (Σ_I) then the joints by name.
    fn labels(self, joints: &[String]) -> Vec<String> {
        let base: &[&str] = match self {
            Axis::Joints => &[],
            Axis::BaseTwist | Axis::Velocity => &["v_x", "v_y", "v_z", "ω_x", "ω_y", "ω_z"],
            Axis::Wrench => &["F_x", "F_y", "F_z", "M_x", "M_y", "M_z"],
            Axis::Tangent => &["δp_x", "δp_y", "δp_z", "δθ_x", "δθ_y", "δθ_z"],
            Axis::Acc => &["a_x", "a_y", "a_z", "α_x", "α_y", "α_z"],
        };
        let mut v: Vec<String> = base.iter().map(|s| (*s).to_string()).collect();
        if !matches!(self, Axis::BaseTwist) {
            v.extend(joints.iter().cloned());
        }
        v
    }
}

/// One printed matrix: JSON key, what it is (for the table), rows, columns.
struct Printed<'a> {
    key: &'static str,
    what: &'static str,
    m: &'a DMatrix<f64>,
    rows: Axis,
    cols: Axis,
}

/// The matrices in print order (reduced, then floating base), with their keys and axes.
fn printed(d: &StateDerivatives) -> [Printed<'_>; 11] {
    let p = |key, what, m, rows, cols| Printed {
        key,
        what,
        m,
        rows,
        cols,
    };
    use Axis::*;
    [
        p(
            "dtau_star_dq",
            "∂τ*/∂q at q̈ = --qdd",
            &d.dtau_star_dq,
            Joints,
            Joints,
        ),
        p(
            "dtau_star_dqd",
            "∂τ*/∂q̇ at q̈ = --qdd",
            &d.dtau_star_dqd,
            Joints,
            Joints,
        ),
        p(
            "dqdd_star_dq",
            "∂q̈*/∂q at τ = --tau",
            &d.dqdd_star_dq,
            Joints,
            Joints,
        ),
        p(
            "dqdd_star_dqd",
            "∂q̈*/∂q̇ at τ = --tau",
            &d.dqdd_star_dqd,
            Joints,
            Joints,
        ),
        p(
            "dqdd_star_dtau",
            "∂q̈*/∂τ = H*⁻¹",
            &d.dqdd_star_dtau,
            Joints,
            Joints,
        ),
        p(
            "dbase_twist_dq",
            "∂(J_bm q̇)/∂q",
            &d.dbase_twist_dq,
            BaseTwist,
            Joints,
        ),
        p(
            "drnea_dq",
            "∂[F_b; τ]/∂[δp; δθ; q] at q̈ = --qdd, ẍ_b = rnea_base_acc",
            &d.drnea_dq,
            Wrench,
            Tangent,
        ),
        p(
            "drnea_dv",
            "∂[F_b; τ]/∂[ẋ_b; q̇] at q̈ = --qdd, ẍ_b = rnea_base_acc",
            &d.drnea_dv,
            Wrench,
            Velocity,
        ),
        p(
            "daba_dq",
            "∂[ẍ_b; q̈]/∂[δp; δθ; q] at τ = --tau, F_b = 0",
            &d.daba_dq,
            Acc,
            Tangent,
        ),
        p(
            "daba_dv",
            "∂[ẍ_b; q̈]/∂[ẋ_b; q̇] at τ = --tau, F_b = 0",
            &d.daba_dv,
            Acc,
            Velocity,
        ),
        p(
            "daba_dtau",
            "∂[ẍ_b; q̈]/∂[F_b; τ] = H⁻¹",
            &d.daba_dtau,
            Acc,
            Wrench,
        ),
    ]
}

/// The JSON keys of docs/conventions.md, "Derivatives": the matrices row-major and
/// `rnea_base_acc`.
fn derivatives_json(d: &StateDerivatives) -> serde_json::Map<String, Value> {
    let mut map: serde_json::Map<String, Value> = printed(d)
        .iter()
        .map(|p| (p.key.to_string(), json_matrix(p.m)))
        .collect();
    map.insert("rnea_base_acc".into(), json_vector(&d.rnea_base_acc));
    map
}

/// The table section: the accelerations and forces the derivatives are taken at, then each
/// matrix with its row and column labels.
fn derivatives_text(d: &StateDerivatives, model: &Model, qdd: &[f64], tau: &[f64]) -> String {
    let names: Vec<String> = model.joints().map(|j| j.name.clone()).collect();
    let n = names.len();
    let mut s = String::from(
        "\nderivatives (rows = outputs, columns = inputs; base components in Σ_I, \
             the base pose perturbed on the left: p + δp, exp([δθ]×) R)\n",
    );
    let row = |s: &mut String, label: &str, v: &[f64]| {
        let _ = writeln!(s, "{label:<34}{}", text_vector(v));
    };
    row(&mut s, "--qdd [rad|m/s^2]", qdd);
    row(&mut s, "--tau [N m|N]", tau);
    row(
        &mut s,
        "rnea_base_acc a_o [m/s^2]",
        &d.rnea_base_acc.as_slice()[..3],
    );
    row(
        &mut s,
        "rnea_base_acc w_dot [rad/s^2]",
        &d.rnea_base_acc.as_slice()[3..],
    );
    for p in printed(d) {
        let shape = |a: Axis| match a {
            Axis::Joints => "n".to_string(),
            Axis::BaseTwist => "6".to_string(),
            _ => "(6+n)".to_string(),
        };
        let _ = write!(
            s,
            "\n{} ({}x{}, n = {n}): {}\n{}",
            p.key,
            shape(p.rows),
            shape(p.cols),
            p.what,
            text_matrix_labelled(p.m, &p.rows.labels(&names), &p.cols.labels(&names), "  ")
        );
    }
    s
}

/// Position and `[w, x, y, z]` quaternion (sign chosen with w ≥ 0) of a placement.
pub fn pose_parts(m: &Transform) -> ([f64; 3], [f64; 4]) {
    let uq = UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(m.rot));
    let s = if uq.w < 0.0 { -1.0 } else { 1.0 };
    (
        [m.trans.x, m.trans.y, m.trans.z],
        [s * uq.w, s * uq.i, s * uq.j, s * uq.k],
    )
}

fn pose_json(m: &Transform) -> Value {
    let (p, q) = pose_parts(m);
    json!({ "position": p, "quaternion_wxyz": q })
}

fn check_finite(ff: &FreeFloatingTerms) -> Result<(), CliError> {
    let all = [
        ("H_b", ff.h_b.iter().all(|x| x.is_finite())),
        ("H_bm", ff.h_bm.iter().all(|x| x.is_finite())),
        ("H_m", ff.h_m.iter().all(|x| x.is_finite())),
        ("c_b", ff.c_b.iter().all(|x| x.is_finite())),
        ("c_m", ff.c_m.iter().all(|x| x.is_finite())),
        ("J_b", ff.j_b.iter().all(|x| x.is_finite())),
        ("J_m", ff.j_m.iter().all(|x| x.is_finite())),
        ("J_bm", ff.j_bm.iter().all(|x| x.is_finite())),
        ("J_float", ff.j_float.iter().all(|x| x.is_finite())),
        ("H_star", ff.h_star.iter().all(|x| x.is_finite())),
        ("c_star", ff.c_star.iter().all(|x| x.is_finite())),
        ("ee_pose", ff.ee_pose.is_finite()),
        ("ee_twist", ff.ee_twist.is_finite()),
        ("base_twist", ff.base_twist.is_finite()),
        ("com", ff.com.iter().all(|x| x.is_finite())),
        ("momentum", ff.momentum.is_finite()),
        ("kinetic_energy", ff.kinetic_energy.is_finite()),
    ];
    match all.iter().find(|(_, ok)| !ok) {
        Some((name, _)) => Err(CliError::Numeric {
            context: String::new(),
            message: format!("{name} is not finite"),
        }),
        None => Ok(()),
    }
}

/// The `inspect --json` object with the keys fixed in conventions.md.
pub fn to_json(model: &Model, base: &Transform, ff: &FreeFloatingTerms) -> Value {
    let payload = match model.payload() {
        None => Value::Null,
        Some(p) => json!({
            "link": model.bodies()[p.body].name,
            "mass": json_f64(p.mass),
            "com": json_vector(&p.com),
            "inertia": json_matrix(&p.inertia),
        }),
    };
    json!({
        "n": model.nq(),
        "joint_names": model.joints().map(|j| j.name.clone()).collect::<Vec<_>>(),
        "total_mass": json_f64(model.total_mass()),
        "com": json_vector(&ff.com),
        "base_pose": pose_json(base),
        "ee_pose": pose_json(&ff.ee_pose),
        "base_twist": json_vector(&ff.base_twist.to_vector()),
        "ee_twist": json_vector(&ff.ee_twist.to_vector()),
        "H_b": json_matrix(&ff.h_b),
        "H_bm": json_matrix(&ff.h_bm),
        "H_m": json_matrix(&ff.h_m),
        "c_b": json_vector(&ff.c_b),
        "c_m": json_vector(&ff.c_m),
        "J_b": json_matrix(&ff.j_b),
        "J_m": json_matrix(&ff.j_m),
        "J_bm": json_matrix(&ff.j_bm),
        "J_float": json_matrix(&ff.j_float),
        "H_star": json_matrix(&ff.h_star),
        "c_star": json_vector(&ff.c_star),
        "momentum": json_vector(&ff.momentum.to_vector()),
        "kinetic_energy": json_f64(ff.kinetic_energy),
        "payload": payload,
    })
}

fn to_text(
    model: &Model,
    ee_name: &str,
    q: &[f64],
    qd: &[f64],
    base: &Transform,
    ff: &FreeFloatingTerms,
) -> String {
    let mut s = String::new();
    let deg = 180.0 / std::f64::consts::PI;
    // Writing into a String cannot fail.
    let _ = writeln!(
        s,
        "robot {:?}: n = {} joints, total mass {:.6} kg",
        model.name(),
        model.nq(),
        model.total_mass()
    );
    let _ = writeln!(
        s,
        "\n{:<4} {:<24} {:>9} {:>14} {:>14} {:>14}",
        "#", "joint", "kind", "q [deg]", "q [rad|m]", "qd [rad|m/s]"
    );
    for (i, j) in model.joints().enumerate() {
        let (kind, qdeg) = match j.kind {
            JointKind::Revolute if j.limits.is_none() => {
                ("continuous", format!("{:>14.4}", q[i] * deg))
            }
            JointKind::Revolute => ("revolute", format!("{:>14.4}", q[i] * deg)),
            JointKind::Prismatic => ("prismatic", format!("{:>14}", "-")),
        };
        let _ = writeln!(
            s,
            "{:<4} {:<24} {:>9} {} {:>14.6} {:>14.6}",
            i + 1,
            j.name,
            kind,
            qdeg,
            q[i],
            qd[i]
        );
    }
    let (bp, bq) = pose_parts(base);
    let (ep, eq) = pose_parts(&ff.ee_pose);
    let bt = ff.base_twist;
    let et = ff.ee_twist;
    let row = |s: &mut String, label: &str, v: &[f64]| {
        let _ = writeln!(s, "{label:<34}{}", text_vector(v));
    };
    s.push('\n');
    row(&mut s, "base position [m]", &bp);
    row(&mut s, "base quaternion [w x y z]", &bq);
    row(&mut s, &format!("ee ({ee_name}) position [m]"), &ep);
    row(&mut s, &format!("ee ({ee_name}) quaternion [w x y z]"), &eq);
    row(&mut s, "base twist v [m/s]", bt.lin.as_slice());
    row(&mut s, "base twist w [deg/s]", (bt.ang * deg).as_slice());
    row(&mut s, "ee twist v [m/s]", et.lin.as_slice());
    row(&mut s, "ee twist w [deg/s]", (et.ang * deg).as_slice());
    row(&mut s, "centre of mass [m]", ff.com.as_slice());
    row(&mut s, "momentum p [kg m/s]", ff.momentum.lin.as_slice());
    row(
        &mut s,
        "momentum L about O [kg m^2/s]",
        ff.momentum.ang.as_slice(),
    );
    let _ = writeln!(
        s,
        "{:<34}{:>12.6e}",
        "kinetic energy [J]", ff.kinetic_energy
    );
    match model.payload() {
        None => {
            let _ = writeln!(s, "{:<34}{:>12}", "payload", "none");
        }
        Some(p) => {
            let _ = writeln!(
                s,
                "{:<34}{:>12.6e} kg on link {:?} (attached to {:?})",
                "payload",
                p.mass,
                model.bodies()[p.body].name,
                p.attached_to
            );
            row(&mut s, "payload com in link frame [m]", p.com.as_slice());
            let _ = write!(
                s,
                "payload inertia about com [kg m^2]\n{}",
                text_matrix(&p.inertia, "  ")
            );
        }
    }
    let mats: [(&str, String); 11] = [
        ("H_b (6x6)", text_matrix(&ff.h_b, "  ")),
        ("H_bm (6xn)", text_matrix(&ff.h_bm, "  ")),
        ("H_m (nxn)", text_matrix(&ff.h_m, "  ")),
        ("c_b (6)", format!("  {}\n", text_vector(ff.c_b.as_slice()))),
        ("c_m (n)", format!("  {}\n", text_vector(ff.c_m.as_slice()))),
        ("J_b (6x6)", text_matrix(&ff.j_b, "  ")),
        ("J_m (6xn)", text_matrix(&ff.j_m, "  ")),
        ("J_bm (6xn)", text_matrix(&ff.j_bm, "  ")),
        ("J_float (6xn)", text_matrix(&ff.j_float, "  ")),
        ("H_star (nxn)", text_matrix(&ff.h_star, "  ")),
        (
            "c_star (n)",
            format!("  {}\n", text_vector(ff.c_star.as_slice())),
        ),
    ];
    for (name, body) in mats {
        let _ = write!(s, "\n{name}\n{body}");
    }
    s
}
