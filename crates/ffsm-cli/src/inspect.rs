//! `ffsm inspect`: the free-floating quantities of paper eq. 1-5 at one state, and with `--derivatives` the analytical derivatives of the reduced and floating-base dynamics there, as JSON or as aligned tables.

use crate::error::CliError;
use crate::output::{
    json_f64, json_matrix, json_vector, outln, print_stdout, text_matrix, text_matrix_labelled,
    text_vector,
};
use crate::parse::{parse_base_pose, parse_list};
use crate::{InspectArgs, model_io};
use ffsm_dynamics::{
    Data, DynamicsError, FreeFloatingTerms, JointKind, Model, aba_derivatives, free_floating_terms,
    reduced_forward_derivatives, reduced_inverse_derivatives, rnea_derivatives,
};
use ffsm_spatial::{Force, Motion, Transform, Vec3};
use nalgebra::{DMatrix, DVector, Rotation3, UnitQuaternion, Vector6};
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
    let ee = model_io::frame_index(&model, "--ee", &a.ee)?;
    let mut data = Data::new(&model);
    free_floating_terms(&model, &mut data, &base, &q, &qd, ee).map_err(numeric)?;
    let ff = &data.ff;
    check_finite(ff)?;
    let deriv = if a.derivatives {
        let d = derivative_terms(&model, &base, &q, &qd, &qdd, &tau, ff)?;
        d.check_finite()?;
        Some(d)
    } else {
        None
    };
    if a.json {
        let mut v = to_json(&model, &base, ff);
        if let (Some(d), Value::Object(map)) = (&deriv, &mut v) {
            map.extend(d.to_json());
        }
        // serde_json cannot fail on a Value with string keys.
        outln!("{}", serde_json::to_string_pretty(&v).unwrap_or_default())
    } else {
        let mut s = to_text(&model, &a.ee, &q, &qd, &base, ff);
        if let Some(d) = &deriv {
            s.push_str(&d.to_text(&model, &qdd, &tau));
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

/// The derivatives `inspect --derivatives` prints, each computed at the state it is documented
/// for (docs/conventions.md, "Derivatives"): rows are output components, columns input
/// components; the floating-base matrices are `(6+n)×(6+n)` in `ffsm_dynamics::Derivatives`'s
/// layout.
pub struct DerivativeTerms {
    /// `∂τ*/∂q` of the reduced inverse dynamics `τ* = H* q̈ + c*` (paper eq. 5) at `q̈ = --qdd`.
    pub dtau_star_dq: DMatrix<f64>,
    /// `∂τ*/∂q̇` at `q̈ = --qdd`.
    pub dtau_star_dqd: DMatrix<f64>,
    /// `∂q̈*/∂q` of the reduced forward dynamics `q̈* = H*⁻¹(τ − c*)` (paper eq. 5-6) at
    /// `τ = --tau`.
    pub dqdd_star_dq: DMatrix<f64>,
    /// `∂q̈*/∂q̇` at `τ = --tau`.
    pub dqdd_star_dqd: DMatrix<f64>,
    /// `∂q̈*/∂τ = H*⁻¹`.
    pub dqdd_star_dtau: DMatrix<f64>,
    /// `∂(J_bm q̇)/∂q` (6×n, paper eq. 4) at fixed `q̇` and base attitude.
    pub dbase_twist_dq: DMatrix<f64>,
    /// `∂[F_b; τ]/∂[δp; δθ; q]` of the floating-base RNEA (paper eq. 1) at the free-floating
    /// motion `ẋ_b = J_bm q̇`, `q̈ = --qdd`, `ẍ_b = rnea_base_acc`.
    pub drnea_dq: DMatrix<f64>,
    /// `∂[F_b; τ]/∂[ẋ_b; q̇]` at the same motion.
    pub drnea_dv: DMatrix<f64>,
    /// The base acceleration of zero base wrench at `q̈ = --qdd`,
    /// `ẍ_b = −H_b⁻¹(H_bm q̈ + c_b)` (paper eq. 1 with `F_b = 0`), `[a_o; ω̇]` in Σ_I.
    pub rnea_base_acc: Vector6<f64>,
    /// `∂[ẍ_b; q̈]/∂[δp; δθ; q]` of the floating-base ABA (paper eq. 1 solved for the
    /// accelerations) at `τ = --tau`, `F_b = 0`.
    pub daba_dq: DMatrix<f64>,
    /// `∂[ẍ_b; q̈]/∂[ẋ_b; q̇]` at `τ = --tau`, `F_b = 0`.
    pub daba_dv: DMatrix<f64>,
    /// `∂[ẍ_b; q̈]/∂[F_b; τ] = H⁻¹`.
    pub daba_dtau: DMatrix<f64>,
}

/// Runs the four derivative algorithms of `ffsm_dynamics` at the inspect state (base pose, `q`,
/// `q̇`, the zero-momentum base twist `ff.base_twist = J_bm q̇`), in a `Data` of their own so the
/// printed free-floating terms stay those of `free_floating_terms`.
fn derivative_terms(
    model: &Model,
    base: &Transform,
    q: &[f64],
    qd: &[f64],
    qdd: &[f64],
    tau: &[f64],
    ff: &FreeFloatingTerms,
) -> Result<DerivativeTerms, CliError> {
    let mut data = Data::new(model);
    reduced_forward_derivatives(model, &mut data, base, q, qd, tau).map_err(numeric)?;
    let dqdd_star_dq = data.deriv.dqdd_star_dq.clone();
    let dqdd_star_dqd = data.deriv.dqdd_star_dqd.clone();
    let dqdd_star_dtau = data.deriv.dqdd_star_dtau.clone();
    reduced_inverse_derivatives(model, &mut data, base, q, qd, qdd).map_err(numeric)?;
    let dtau_star_dq = data.deriv.dtau_star_dq.clone();
    let dtau_star_dqd = data.deriv.dtau_star_dqd.clone();
    let dbase_twist_dq = data.deriv.dbase_twist_dq.clone();
    // ẍ_b of zero base wrench: H_b ẍ_b + H_bm q̈ + c_b = 0 (paper eq. 1, first block row).
    let rhs = &ff.h_bm * DVector::from_column_slice(qdd);
    let rhs = Vector6::from_fn(|i, _| -(rhs[i] + ff.c_b[i]));
    let rnea_base_acc =
        ff.h_b
            .cholesky()
            .map(|c| c.solve(&rhs))
            .ok_or_else(|| CliError::Numeric {
                context: String::new(),
                message: "H_b (the system's composite inertia) is not positive definite".into(),
            })?;
    let base_acc = Motion {
        lin: Vec3::new(rnea_base_acc[0], rnea_base_acc[1], rnea_base_acc[2]),
        ang: Vec3::new(rnea_base_acc[3], rnea_base_acc[4], rnea_base_acc[5]),
    };
    let twist = ff.base_twist;
    rnea_derivatives(model, &mut data, base, q, &twist, qd, &base_acc, qdd).map_err(numeric)?;
    let drnea_dq = data.deriv.drnea_dq.clone();
    let drnea_dv = data.deriv.drnea_dv.clone();
    aba_derivatives(model, &mut data, base, q, &twist, qd, tau, &Force::zero()).map_err(numeric)?;
    Ok(DerivativeTerms {
        dtau_star_dq,
        dtau_star_dqd,
        dqdd_star_dq,
        dqdd_star_dqd,
        dqdd_star_dtau,
        dbase_twist_dq,
        drnea_dq,
        drnea_dv,
        rnea_base_acc,
        daba_dq: data.deriv.daba_dq.clone(),
        daba_dv: data.deriv.daba_dv.clone(),
        daba_dtau: data.deriv.daba_dtau.clone(),
    })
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

impl DerivativeTerms {
    /// The matrices in print order (reduced, then floating base), with their keys and axes.
    fn matrices(&self) -> [Printed<'_>; 11] {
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
                &self.dtau_star_dq,
                Joints,
                Joints,
            ),
            p(
                "dtau_star_dqd",
                "∂τ*/∂q̇ at q̈ = --qdd",
                &self.dtau_star_dqd,
                Joints,
                Joints,
            ),
            p(
                "dqdd_star_dq",
                "∂q̈*/∂q at τ = --tau",
                &self.dqdd_star_dq,
                Joints,
                Joints,
            ),
            p(
                "dqdd_star_dqd",
                "∂q̈*/∂q̇ at τ = --tau",
                &self.dqdd_star_dqd,
                Joints,
                Joints,
            ),
            p(
                "dqdd_star_dtau",
                "∂q̈*/∂τ = H*⁻¹",
                &self.dqdd_star_dtau,
                Joints,
                Joints,
            ),
            p(
                "dbase_twist_dq",
                "∂(J_bm q̇)/∂q",
                &self.dbase_twist_dq,
                BaseTwist,
                Joints,
            ),
            p(
                "drnea_dq",
                "∂[F_b; τ]/∂[δp; δθ; q] at q̈ = --qdd, ẍ_b = rnea_base_acc",
                &self.drnea_dq,
                Wrench,
                Tangent,
            ),
            p(
                "drnea_dv",
                "∂[F_b; τ]/∂[ẋ_b; q̇] at q̈ = --qdd, ẍ_b = rnea_base_acc",
                &self.drnea_dv,
                Wrench,
                Velocity,
            ),
            p(
                "daba_dq",
                "∂[ẍ_b; q̈]/∂[δp; δθ; q] at τ = --tau, F_b = 0",
                &self.daba_dq,
                Acc,
                Tangent,
            ),
            p(
                "daba_dv",
                "∂[ẍ_b; q̈]/∂[ẋ_b; q̇] at τ = --tau, F_b = 0",
                &self.daba_dv,
                Acc,
                Velocity,
            ),
            p(
                "daba_dtau",
                "∂[ẍ_b; q̈]/∂[F_b; τ] = H⁻¹",
                &self.daba_dtau,
                Acc,
                Wrench,
            ),
        ]
    }

    /// A non-finite derivative is a numerical failure (exit code 4), like the other terms.
    fn check_finite(&self) -> Result<(), CliError> {
        let bad = self
            .matrices()
            .iter()
            .find(|p| !p.m.iter().all(|x| x.is_finite()))
            .map(|p| p.key)
            .or_else(|| {
                (!self.rnea_base_acc.iter().all(|x| x.is_finite())).then_some("rnea_base_acc")
            });
        match bad {
            Some(name) => Err(CliError::Numeric {
                context: String::new(),
                message: format!("{name} is not finite"),
            }),
            None => Ok(()),
        }
    }

    /// The JSON keys of docs/conventions.md, "Derivatives": the matrices row-major and
    /// `rnea_base_acc`.
    fn to_json(&self) -> serde_json::Map<String, Value> {
        let mut map: serde_json::Map<String, Value> = self
            .matrices()
            .iter()
            .map(|p| (p.key.to_string(), json_matrix(p.m)))
            .collect();
        map.insert("rnea_base_acc".into(), json_vector(&self.rnea_base_acc));
        map
    }

    /// The table section: the accelerations and forces the derivatives are taken at, then each
    /// matrix with its row and column labels.
    fn to_text(&self, model: &Model, qdd: &[f64], tau: &[f64]) -> String {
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
            &self.rnea_base_acc.as_slice()[..3],
        );
        row(
            &mut s,
            "rnea_base_acc w_dot [rad/s^2]",
            &self.rnea_base_acc.as_slice()[3..],
        );
        for p in self.matrices() {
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
