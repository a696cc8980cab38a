//! The planning problem: built once from a scenario file and the robot, validated, converted to SI units (radians, metres by joint kind), immutable; typed, validating builders for the variations that users and studies make.
//!
//! Parse, don't validate: [`crate::file`] holds the file as written; [`Problem::new`] checks it
//! against the robot and converts every field once. Everything downstream (the desired motion,
//! the closed loop, the constraint checks, the weight adaptation, the studies) reads the
//! problem's accessors and never the file. A variation (payload mass, torque limits, weights,
//! tolerance fraction, controller, iteration budget) is a new problem from a builder method,
//! validated like the original: no field can be set to a value the loader would refuse.
//!
//! Joint units: a revolute joint's entries of the per-joint lists are in degrees (deg/s) in the
//! file and radians (rad/s) here; a prismatic joint's are in metres (m/s) in both, and its
//! effort limits in N ([`JointInfo`]).

use crate::PlannerError;
use crate::file::{
    AdaptationSpec, ControllerSpec, ErrorNorm, IkSpec, MAX_GRID_STEPS, MotionSpec, PenaltySpec,
    PositionLimits, Profile, ReplanSpec, ScenarioFile, SdreGainSpec, TruthSpec, parse_ron,
};
use crate::ik::Waypoint;
use crate::trajectory::PolynomialMove;
use crate::weights::PlanWeights;
use ffsm_dynamics::{JointKind, Model, Payload};
use ffsm_spatial::{Transform, Vec3, so3};
use std::path::{Path, PathBuf};

/// One actuated joint of the problem's robot: name, kind and the units of its entries.
#[derive(Debug, Clone, PartialEq)]
pub struct JointInfo {
    /// The URDF joint name.
    pub name: String,
    /// Revolute or prismatic.
    pub kind: JointKind,
}

impl JointInfo {
    /// True for a prismatic joint (positions in m, efforts in N).
    pub fn is_prismatic(&self) -> bool {
        self.kind == JointKind::Prismatic
    }

    /// Unit of a position in reports: "deg" or "m".
    pub fn position_unit(&self) -> &'static str {
        if self.is_prismatic() { "m" } else { "deg" }
    }

    /// Unit of a rate in reports: "deg/s" or "m/s".
    pub fn rate_unit(&self) -> &'static str {
        if self.is_prismatic() { "m/s" } else { "deg/s" }
    }

    /// Unit of an effort: "N·m" or "N".
    pub fn effort_unit(&self) -> &'static str {
        if self.is_prismatic() { "N" } else { "N·m" }
    }

    /// A position or rate in SI (rad, m) as shown in reports (deg, m).
    pub fn display(&self, si: f64) -> f64 {
        if self.is_prismatic() {
            si
        } else {
            si.to_degrees()
        }
    }

    /// A file value (deg, m) in SI (rad, m).
    fn si(&self, file_value: f64) -> f64 {
        if self.is_prismatic() {
            file_value
        } else {
            file_value.to_radians()
        }
    }
}

/// The constraints of a problem in SI units (rad, rad/s, m, m/s, N·m, N).
#[derive(Debug, Clone, PartialEq)]
pub struct Limits {
    /// End-effector position tolerance (m).
    pub ee_position_tol: f64,
    /// End-effector orientation tolerance (rad).
    pub ee_orientation_tol: f64,
    /// Norm of both errors.
    pub norm: ErrorNorm,
    /// Base angular-rate limits per base axis (rad/s; the base angular velocity in base axes).
    pub base_rate_max: [f64; 3],
    /// Lower effort limits (N·m; N for a prismatic joint).
    pub u_min: Vec<f64>,
    /// Upper effort limits (N·m; N for a prismatic joint).
    pub u_max: Vec<f64>,
    /// Joint rate limits (rad/s; m/s for a prismatic joint).
    pub joint_rate_max: Vec<f64>,
    /// Joint position limits `(lower, upper)` (rad; m for a prismatic joint), `None` for a
    /// joint without one (continuous, or limits switched off by the scenario).
    pub joint_position: Vec<Option<(f64, f64)>>,
}

/// The desired motion of a problem, in SI.
#[derive(Debug, Clone, PartialEq)]
pub enum Motion {
    /// A joint-space point-to-point polynomial from the initial joint positions.
    Joint(PolynomialMove),
    /// A task-space path through end-effector waypoints, resolved by IK on J_float.
    TaskSpace {
        /// Waypoints after the start (Σ_I, radians).
        waypoints: Vec<Waypoint>,
        /// Per-segment time profile.
        scaling: Profile,
        /// IK settings (dimensionless or in 1/s and m: no angle).
        ik: IkSpec,
    },
}

/// The time grid of the closed loop.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Grid {
    /// Fixed step (s) of the truth simulator and of the controller.
    pub dt: f64,
    /// Final time t_f of the desired motion (s).
    pub horizon: f64,
    /// Settling tail after t_f (s).
    pub settle: f64,
}

/// The weights of paper eq. 9 and the adaptation coefficients of eq. 29-30, expanded to
/// per-joint diagonals.
#[derive(Debug, Clone, PartialEq)]
pub struct WeightSettings {
    /// The initial diagonal weights Q (2n), R (n), S (6).
    pub initial: PlanWeights,
    /// ξ_S of eq. 29 (0 disables the S update).
    pub xi_s: f64,
    /// ξ_R of eq. 30 (0 disables the R update).
    pub xi_r: f64,
    /// Step limits and floors of the adaptation.
    pub adaptation: AdaptationSpec,
}

/// A validated planning problem: the robot with its payload, the initial state, the desired
/// motion, the limits, the weights, the controller and the grid, all in SI units.
#[derive(Debug, Clone)]
pub struct Problem {
    name: String,
    description: String,
    file: PathBuf,
    robot_path: PathBuf,
    payload_path: Option<PathBuf>,
    robot_file: PathBuf,
    payload_file: Option<PathBuf>,
    bare: Model,
    payload: Option<Payload>,
    model: Model,
    ee_frame: usize,
    ee_frame_name: String,
    joints: Vec<JointInfo>,
    q0: Vec<f64>,
    qd0: Vec<f64>,
    base_pose0: Transform,
    motion: Motion,
    position_limits: PositionLimits,
    limits: Limits,
    weights: WeightSettings,
    controller: ControllerSpec,
    grid: Grid,
    max_iterations: usize,
    ee_feedback_gain: Option<f64>,
    replan: Option<ReplanSpec>,
    truth: Option<TruthModel>,
}

/// The truth simulator of a problem with a `truth` section, in SI units: the model the truth
/// integrates (the payload's mass, inertia and centre of mass changed by the section), the
/// viscous joint friction τ_f = −b q̇ it adds to the applied torque, and the standard deviations
/// of the seeded Gaussian noise on the applied torque and on the joint measurements the
/// controller reads. The controller and the planner keep [`Problem::model`].
#[derive(Debug, Clone)]
pub struct TruthModel {
    spec: TruthSpec,
    model: Model,
    friction: Vec<f64>,
    torque_noise: Vec<f64>,
    position_noise: Vec<f64>,
    rate_noise: Vec<f64>,
}

impl TruthModel {
    /// The section as written (for reports).
    pub fn spec(&self) -> &TruthSpec {
        &self.spec
    }
    /// The model the truth simulator integrates.
    pub fn model(&self) -> &Model {
        &self.model
    }
    /// Viscous friction b per joint (N·m·s/rad or N·s/m).
    pub fn friction(&self) -> &[f64] {
        &self.friction
    }
    /// Torque noise standard deviation per joint (N·m or N).
    pub fn torque_noise(&self) -> &[f64] {
        &self.torque_noise
    }
    /// Joint position measurement noise standard deviation per joint (rad or m).
    pub fn position_noise(&self) -> &[f64] {
        &self.position_noise
    }
    /// Joint rate measurement noise standard deviation per joint (rad/s or m/s).
    pub fn rate_noise(&self) -> &[f64] {
        &self.rate_noise
    }
    /// The noise seed.
    pub fn seed(&self) -> u64 {
        self.spec.seed
    }
    /// True when any noise is set.
    pub fn has_noise(&self) -> bool {
        [&self.torque_noise, &self.position_noise, &self.rate_noise]
            .iter()
            .any(|v| v.iter().any(|&x| x > 0.0))
    }
}

/// Validates a `truth` section against the robot and builds the truth model from the bare
/// robot and the (model's) payload.
fn build_truth(
    f: &Path,
    bare: &Model,
    payload: Option<&Payload>,
    joints: &[JointInfo],
    spec: &TruthSpec,
) -> Result<TruthModel, PlannerError> {
    let n = joints.len();
    positive(f, "truth.payload_mass_scale", spec.payload_mass_scale)?;
    let inertia_scale = spec
        .payload_inertia_scale
        .unwrap_or(spec.payload_mass_scale);
    positive(f, "truth.payload_inertia_scale", inertia_scale)?;
    let off = [
        spec.payload_com_offset_m.0,
        spec.payload_com_offset_m.1,
        spec.payload_com_offset_m.2,
    ];
    finite(f, "truth.payload_com_offset_m", &off)?;
    let changes_payload =
        spec.payload_mass_scale != 1.0 || inertia_scale != 1.0 || off.iter().any(|&x| x != 0.0);
    let model = match payload {
        Some(p0) => {
            let p = p0
                .perturbed(spec.payload_mass_scale, inertia_scale, off)
                .map_err(model_err(f))?;
            bare.with_payload(&p).map_err(model_err(f))?
        }
        None if changes_payload => {
            return Err(field_err(
                f,
                "truth",
                "changes the payload, but the scenario has no `payload`",
            ));
        }
        None => bare.clone(),
    };
    let si = |v: &[f64]| -> Vec<f64> { v.iter().zip(joints).map(|(x, j)| j.si(*x)).collect() };
    let per = |field: &str, v: &[f64]| -> Result<Vec<f64>, PlannerError> {
        if v.is_empty() {
            return Ok(vec![0.0; n]);
        }
        let v = per_joint(f, field, v, n)?;
        nonneg(f, field, &v)?;
        Ok(v)
    };
    Ok(TruthModel {
        spec: spec.clone(),
        model,
        friction: per("truth.joint_viscous_friction", &spec.joint_viscous_friction)?,
        torque_noise: per("truth.torque_noise_std", &spec.torque_noise_std)?,
        position_noise: si(&per(
            "truth.joint_position_noise_std_deg",
            &spec.joint_position_noise_std_deg,
        )?),
        rate_noise: si(&per(
            "truth.joint_rate_noise_std_deg_s",
            &spec.joint_rate_noise_std_deg_s,
        )?),
    })
}

/// A robot or payload failure of the scenario `file`.
fn model_err(file: &Path) -> impl Fn(ffsm_dynamics::ModelError) -> PlannerError + '_ {
    move |source| PlannerError::Model {
        file: file.to_path_buf(),
        source: Box::new(source),
    }
}

pub(crate) fn field_err(file: &Path, field: &str, reason: impl Into<String>) -> PlannerError {
    PlannerError::Field {
        file: file.to_path_buf(),
        field: field.to_owned(),
        reason: reason.into(),
    }
}

/// Expands a per-joint list of length 1 or n to length n.
fn per_joint(file: &Path, field: &str, v: &[f64], n: usize) -> Result<Vec<f64>, PlannerError> {
    match v.len() {
        1 => Ok(vec![v[0]; n]),
        l if l == n => Ok(v.to_vec()),
        l => Err(field_err(
            file,
            field,
            format!("has {l} entries, expected 1 or {n} (the robot's joints)"),
        )),
    }
}

fn exact_len(file: &Path, field: &str, v: &[f64], n: usize) -> Result<(), PlannerError> {
    if v.len() != n {
        return Err(field_err(
            file,
            field,
            format!("has {} entries, expected {n} (the robot's joints)", v.len()),
        ));
    }
    Ok(())
}

fn finite(file: &Path, field: &str, v: &[f64]) -> Result<(), PlannerError> {
    if let Some(i) = v.iter().position(|x| !x.is_finite()) {
        return Err(field_err(
            file,
            field,
            format!("entry {i} is not finite ({})", v[i]),
        ));
    }
    Ok(())
}

fn positive(file: &Path, field: &str, x: f64) -> Result<(), PlannerError> {
    if !(x.is_finite() && x > 0.0) {
        return Err(field_err(
            file,
            field,
            format!("must be finite and > 0, got {x}"),
        ));
    }
    Ok(())
}

/// A positive angle (or angular rate) in degrees that stays positive in radians: 5e-324° is
/// finite and > 0 but converts to 0 rad.
fn positive_deg(file: &Path, field: &str, x: f64) -> Result<(), PlannerError> {
    positive(file, field, x)?;
    if x.to_radians() <= 0.0 {
        return Err(field_err(
            file,
            field,
            format!("{x:e} is below the smallest positive angle representable in radians"),
        ));
    }
    Ok(())
}

fn nonneg(file: &Path, field: &str, v: &[f64]) -> Result<(), PlannerError> {
    finite(file, field, v)?;
    if let Some(i) = v.iter().position(|&x| x < 0.0) {
        return Err(field_err(
            file,
            field,
            format!("entry {i} is negative ({})", v[i]),
        ));
    }
    Ok(())
}

/// Euclidean norm of a quaternion's four components without overflow or underflow in the
/// squares (scaled by the largest magnitude first): `[1e200, 0, 0, 0]` has norm 1e200, not ∞.
fn quat_norm(w: &[f64; 4]) -> f64 {
    let m = w.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    if m == 0.0 || !m.is_finite() {
        return m;
    }
    m * w.iter().map(|x| (x / m) * (x / m)).sum::<f64>().sqrt()
}

/// A bound on |s″(τ)| of every [`Profile`] (linear 0, quintic 10/√3, cubic 6).
const PROFILE_ACCELERATION_BOUND: f64 = 6.0;

/// The effective position limits of the joints under a scenario's switch.
fn position_limits(model: &Model, mode: PositionLimits) -> Vec<Option<(f64, f64)>> {
    model
        .joints()
        .map(|j| {
            let l = j.limits.filter(|l| l.lower < l.upper)?;
            match mode {
                PositionLimits::Urdf => Some((l.lower, l.upper)),
                PositionLimits::Widened(f) => {
                    let w = f * (l.upper - l.lower);
                    Some((l.lower - w, l.upper + w))
                }
                PositionLimits::Off => None,
            }
        })
        .collect()
}

impl Problem {
    /// Reads, parses and validates a scenario file; robot and payload paths are taken relative to
    /// the scenario file's directory.
    pub fn from_ron_file(path: impl AsRef<Path>) -> Result<Problem, PlannerError> {
        let path = path.as_ref();
        let text = std::fs::read_to_string(path).map_err(|error| PlannerError::Io {
            file: path.to_path_buf(),
            error,
        })?;
        let dir = path.parent().unwrap_or_else(|| Path::new("."));
        Problem::from_ron_str(&text, path, dir)
    }

    /// Parses and validates scenario text; `file` names it in errors, `dir` resolves the robot
    /// and payload paths.
    pub fn from_ron_str(text: &str, file: &Path, dir: &Path) -> Result<Problem, PlannerError> {
        let spec = parse_ron(text, file)?;
        let robot_path = dir.join(&spec.robot);
        let payload_path = spec.payload.as_ref().map(|p| dir.join(p));
        let bare = Model::from_urdf_file(&robot_path).map_err(model_err(file))?;
        let payload = match &payload_path {
            Some(p) => Some(Payload::from_ron_file(p).map_err(model_err(file))?),
            None => None,
        };
        Problem::new(spec, file, robot_path, payload_path, bare, payload)
    }

    /// Validates a parsed scenario against a robot that is already loaded (`bare`, without
    /// payload) and its payload, and converts it to SI; reads no file (`robot_path` and
    /// `payload_path` are only recorded). [`Problem::from_ron_str`] is [`parse_ron`], the two
    /// file loads, then this.
    pub fn new(
        spec: ScenarioFile,
        file: &Path,
        robot_path: PathBuf,
        payload_path: Option<PathBuf>,
        bare: Model,
        payload: Option<Payload>,
    ) -> Result<Problem, PlannerError> {
        let model = match &payload {
            Some(p) => bare.with_payload(p).map_err(model_err(file))?,
            None => bare.clone(),
        };
        let f = file;
        let ee_frame = model.frame_index(&spec.ee_frame).ok_or_else(|| {
            field_err(
                f,
                "ee_frame",
                format!(
                    "no frame `{}` in the robot (frames: {})",
                    spec.ee_frame,
                    model.frame_names().join(", ")
                ),
            )
        })?;
        let n = model.nq();
        let joints: Vec<JointInfo> = model
            .joints()
            .map(|j| JointInfo {
                name: j.name.clone(),
                kind: j.kind,
            })
            .collect();
        let prismatic: Vec<String> = joints
            .iter()
            .enumerate()
            .filter(|(_, j)| j.is_prismatic())
            .map(|(i, j)| format!("`{}` (joint {})", j.name, i + 1))
            .collect();
        if !prismatic.is_empty() && !spec.prismatic_joints_in_metres {
            return Err(field_err(
                f,
                "prismatic_joints_in_metres",
                format!(
                    "the robot has prismatic joint(s) {}: their entries in q_deg, qd_deg_s, q_goal_deg, dq_deg and joint_rate_max_deg_s are read in m and m/s (not degrees), and u_min/u_max in N; set `prismatic_joints_in_metres: true` to confirm",
                    prismatic.join(", ")
                ),
            ));
        }
        let si = |v: &[f64]| -> Vec<f64> { v.iter().zip(&joints).map(|(x, j)| j.si(*x)).collect() };

        // Initial state.
        let init = &spec.initial;
        exact_len(f, "initial.q_deg", &init.q_deg, n)?;
        finite(f, "initial.q_deg", &init.q_deg)?;
        let q0 = si(&init.q_deg);
        let qd0 = match &init.qd_deg_s {
            Some(qd) => {
                exact_len(f, "initial.qd_deg_s", qd, n)?;
                finite(f, "initial.qd_deg_s", qd)?;
                si(qd)
            }
            None => vec![0.0; n],
        };
        finite(f, "initial.base_position", &init.base_position)?;
        let w = &init.base_orientation_wxyz;
        finite(f, "initial.base_orientation_wxyz", w)?;
        let norm = quat_norm(w);
        if norm <= 1e-9 {
            return Err(field_err(
                f,
                "initial.base_orientation_wxyz",
                "is the zero quaternion",
            ));
        }
        let uq = nalgebra::UnitQuaternion::new_normalize(nalgebra::Quaternion::new(
            w[0] / norm,
            w[1] / norm,
            w[2] / norm,
            w[3] / norm,
        ));
        let base_pose0 = Transform::new(
            *uq.to_rotation_matrix().matrix(),
            Vec3::from(init.base_position),
        );
        let moving = qd0.iter().any(|&x| x != 0.0);

        // Motion.
        let joint_goal = match &spec.motion {
            MotionSpec::JointPolynomial {
                profile,
                q_goal_deg,
                t_start,
                duration,
            } => Some((
                *profile,
                "motion.q_goal_deg",
                q_goal_deg,
                false,
                *t_start,
                *duration,
            )),
            MotionSpec::JointPolynomialDelta {
                profile,
                dq_deg,
                t_start,
                duration,
            } => Some((*profile, "motion.dq_deg", dq_deg, true, *t_start, *duration)),
            MotionSpec::TaskSpace { .. } => None,
        };
        let motion = match (&spec.motion, joint_goal) {
            (_, Some((profile, field, values, delta, t_start, duration))) => {
                exact_len(f, field, values, n)?;
                finite(f, field, values)?;
                nonneg(f, "motion.t_start", &[t_start])?;
                positive(f, "motion.duration", duration)?;
                let goal = si(values);
                Motion::Joint(PolynomialMove {
                    q0: q0.clone(),
                    q1: if delta {
                        q0.iter().zip(goal).map(|(q, d)| q + d).collect()
                    } else {
                        goal
                    },
                    t0: t_start,
                    duration,
                    profile,
                })
            }
            (
                MotionSpec::TaskSpace {
                    waypoints,
                    scaling,
                    ik,
                },
                None,
            ) => {
                if waypoints.is_empty() {
                    return Err(field_err(f, "motion.waypoints", "is empty"));
                }
                let mut prev = 0.0;
                let mut out = Vec::with_capacity(waypoints.len());
                for (i, wp) in waypoints.iter().enumerate() {
                    let name = format!("motion.waypoints[{i}].t");
                    if !(wp.t.is_finite() && wp.t > prev) {
                        return Err(field_err(
                            f,
                            &name,
                            format!(
                                "must be finite and > {prev} (strictly increasing, after t = 0), got {}",
                                wp.t
                            ),
                        ));
                    }
                    prev = wp.t;
                    finite(f, &format!("motion.waypoints[{i}].position"), &wp.position)?;
                    let rotation = match &wp.rpy_deg {
                        Some(r) => {
                            finite(f, &format!("motion.waypoints[{i}].rpy_deg"), r)?;
                            Some(so3::from_rpy(
                                r[0].to_radians(),
                                r[1].to_radians(),
                                r[2].to_radians(),
                            ))
                        }
                        None => None,
                    };
                    out.push(Waypoint {
                        t: wp.t,
                        position: Vec3::from(wp.position),
                        rotation,
                    });
                }
                positive(f, "motion.ik.damping", ik.damping)?;
                nonneg(f, "motion.ik.error_gain", &[ik.error_gain])?;
                nonneg(f, "motion.ik.null_space_gain", &[ik.null_space_gain])?;
                positive(f, "motion.ik.orientation_scale", ik.orientation_scale)?;
                Motion::TaskSpace {
                    waypoints: out,
                    scaling: *scaling,
                    ik: ik.clone(),
                }
            }
            (_, None) => {
                return Err(field_err(
                    f,
                    "motion",
                    "is neither a joint polynomial nor a task-space path",
                ));
            }
        };
        if let Motion::Joint(mv) = &motion {
            // The desired rates and accelerations are Δq s′/T and Δq s″/T²: finite for every
            // joint, or the move is too short (or too large) to be represented.
            // Evaluated as `PolynomialMove::sample` does (1/T first), so that a finite bound
            // here implies finite samples (rounding is monotone); a subnormal T makes 1/T
            // infinite even for a joint that does not move (0 · ∞ = NaN).
            let inv_t = 1.0 / mv.duration;
            for (i, (a, b)) in mv.q0.iter().zip(&mv.q1).enumerate() {
                let d = (b - a).abs();
                let rate = mv.profile.peak_rate() * d * inv_t;
                let acc = PROFILE_ACCELERATION_BOUND * d * inv_t * inv_t;
                if !(inv_t.is_finite() && d.is_finite() && rate.is_finite() && acc.is_finite()) {
                    return Err(field_err(
                        f,
                        "motion.duration",
                        format!(
                            "{:e} s is too short for joint {}'s move of {} {}: its peak rate or acceleration is not finite",
                            mv.duration,
                            i + 1,
                            joints[i].display(b - a),
                            joints[i].position_unit()
                        ),
                    ));
                }
            }
            if moving {
                return Err(field_err(
                    f,
                    "initial.qd_deg_s",
                    "a joint polynomial starts at rest: the initial joint rates must be zero",
                ));
            }
        }

        // Constraints.
        let c = &spec.constraints;
        positive(f, "constraints.ee_position_tol_m", c.ee_position_tol_m)?;
        positive_deg(
            f,
            "constraints.ee_orientation_tol_deg",
            c.ee_orientation_tol_deg,
        )?;
        for (i, &x) in c.base_rate_max_deg_s.iter().enumerate() {
            positive_deg(f, &format!("constraints.base_rate_max_deg_s[{i}]"), x)?;
        }
        exact_len(f, "constraints.u_min", &c.u_min, n)?;
        exact_len(f, "constraints.u_max", &c.u_max, n)?;
        finite(f, "constraints.u_min", &c.u_min)?;
        finite(f, "constraints.u_max", &c.u_max)?;
        check_effort_limits(f, "constraints.u_min/u_max", &c.u_min, &c.u_max)?;
        exact_len(
            f,
            "constraints.joint_rate_max_deg_s",
            &c.joint_rate_max_deg_s,
            n,
        )?;
        for (i, &x) in c.joint_rate_max_deg_s.iter().enumerate() {
            let field = format!("constraints.joint_rate_max_deg_s[{i}]");
            if joints[i].is_prismatic() {
                positive(f, &field, x)?;
            } else {
                positive_deg(f, &field, x)?;
            }
        }
        if let PositionLimits::Widened(w) = c.joint_position_limits
            && !(w.is_finite() && w >= 0.0)
        {
            return Err(field_err(
                f,
                "constraints.joint_position_limits",
                format!("Widened(f) needs a finite f ≥ 0, got {w}"),
            ));
        }
        let limits = Limits {
            ee_position_tol: c.ee_position_tol_m,
            ee_orientation_tol: c.ee_orientation_tol_deg.to_radians(),
            norm: c.ee_error_norm,
            base_rate_max: c.base_rate_max_deg_s.map(f64::to_radians),
            u_min: c.u_min.clone(),
            u_max: c.u_max.clone(),
            joint_rate_max: si(&c.joint_rate_max_deg_s),
            joint_position: position_limits(&model, c.joint_position_limits),
        };

        // Weights.
        let w = &spec.weights;
        let mut q = per_joint(f, "weights.q_position", &w.q_position, n)?;
        nonneg(f, "weights.q_position", &q)?;
        let qv = per_joint(f, "weights.q_velocity", &w.q_velocity, n)?;
        nonneg(f, "weights.q_velocity", &qv)?;
        q.extend(qv);
        let r = per_joint(f, "weights.r", &w.r, n)?;
        for (i, &x) in r.iter().enumerate() {
            positive(f, &format!("weights.r[{i}]"), x)?;
        }
        nonneg(f, "weights.s", &w.s)?;
        nonneg(f, "weights.xi_s", &[w.xi_s])?;
        nonneg(f, "weights.xi_r", &[w.xi_r])?;
        check_adaptation(f, &w.adaptation)?;
        let weights = WeightSettings {
            initial: PlanWeights::constant(q, r, w.s.to_vec()),
            xi_s: w.xi_s,
            xi_r: w.xi_r,
            adaptation: w.adaptation.clone(),
        };

        check_controller(f, &spec.controller)?;
        check_time_varying_r(f, &w.adaptation, &spec.controller)?;

        // Grid.
        let g = &spec.integration;
        positive(f, "integration.dt", g.dt)?;
        positive(f, "integration.horizon", g.horizon)?;
        nonneg(f, "integration.settle", &[g.settle])?;
        if g.dt > g.horizon {
            return Err(field_err(
                f,
                "integration.dt",
                format!("{} s exceeds the horizon {} s", g.dt, g.horizon),
            ));
        }
        let steps = (g.horizon + g.settle) / g.dt;
        if !steps.is_finite() || steps > MAX_GRID_STEPS {
            return Err(field_err(
                f,
                "integration.dt",
                format!(
                    "(horizon + settle)/dt = ({} + {})/{} = {steps:e} steps, more than the limit {MAX_GRID_STEPS:e}",
                    g.horizon, g.settle, g.dt
                ),
            ));
        }
        let end = match &motion {
            Motion::Joint(mv) => mv.t0 + mv.duration,
            Motion::TaskSpace { waypoints, .. } => waypoints.last().map_or(0.0, |w| w.t),
        };
        if end > g.horizon + 1e-9 {
            return Err(field_err(
                f,
                "integration.horizon",
                format!(
                    "{} s ends before the desired motion does ({end} s)",
                    g.horizon
                ),
            ));
        }
        if let Some(k) = spec.planning.ee_feedback_gain {
            positive(f, "planning.ee_feedback_gain", k)?;
        }
        if spec.planning.max_iterations == 0 {
            return Err(field_err(f, "planning.max_iterations", "must be ≥ 1"));
        }
        if let Some(rp) = &spec.replan {
            check_replan(f, rp, g.horizon)?;
        }
        let truth = match &spec.truth {
            Some(t) => Some(build_truth(f, &bare, payload.as_ref(), &joints, t)?),
            None => None,
        };
        Ok(Problem {
            name: spec.name,
            description: spec.description,
            file: file.to_path_buf(),
            robot_path,
            payload_path,
            robot_file: spec.robot,
            payload_file: spec.payload,
            bare,
            payload,
            model,
            ee_frame,
            ee_frame_name: spec.ee_frame,
            joints,
            q0,
            qd0,
            base_pose0,
            motion,
            position_limits: c.joint_position_limits,
            limits,
            weights,
            controller: spec.controller,
            grid: Grid {
                dt: g.dt,
                horizon: g.horizon,
                settle: g.settle,
            },
            max_iterations: spec.planning.max_iterations,
            ee_feedback_gain: spec.planning.ee_feedback_gain,
            replan: spec.replan,
            truth,
        })
    }

    /// Scenario name (used in reports).
    pub fn name(&self) -> &str {
        &self.name
    }

    /// Free-text description.
    pub fn description(&self) -> &str {
        &self.description
    }

    /// The scenario file (or label) the problem was read from.
    pub fn file(&self) -> &Path {
        &self.file
    }

    /// The robot's URDF path.
    pub fn robot_path(&self) -> &Path {
        &self.robot_path
    }

    /// The payload RON path, if any.
    pub fn payload_path(&self) -> Option<&Path> {
        self.payload_path.as_deref()
    }

    /// The robot's URDF as written in the scenario's `robot` field (relative to the scenario
    /// file's directory), for reports: unlike [`Problem::robot_path`], never joined to a directory.
    pub fn robot_file(&self) -> &Path {
        &self.robot_file
    }

    /// The payload RON as written in the scenario's `payload` field, if any (see
    /// [`Problem::robot_file`]).
    pub fn payload_file(&self) -> Option<&Path> {
        self.payload_file.as_deref()
    }

    /// The payload as merged (its file values, or the builder's), if any.
    pub fn payload(&self) -> Option<&Payload> {
        self.payload.as_ref()
    }

    /// The robot with the payload merged.
    pub fn model(&self) -> &Model {
        &self.model
    }

    /// Index of the end-effector frame in [`Problem::model`].
    pub fn ee_frame(&self) -> usize {
        self.ee_frame
    }

    /// Name of the end-effector frame.
    pub fn ee_frame_name(&self) -> &str {
        &self.ee_frame_name
    }

    /// Number of actuated joints.
    pub fn n(&self) -> usize {
        self.joints.len()
    }

    /// The actuated joints (name, kind, units), in model order.
    pub fn joints(&self) -> &[JointInfo] {
        &self.joints
    }

    /// Initial joint positions (rad; m for prismatic joints).
    pub fn q0(&self) -> &[f64] {
        &self.q0
    }

    /// Initial joint rates (rad/s; m/s).
    pub fn qd0(&self) -> &[f64] {
        &self.qd0
    }

    /// Initial base pose (the base twist is the one that makes the momentum zero).
    pub fn base_pose0(&self) -> &Transform {
        &self.base_pose0
    }

    /// The desired motion.
    pub fn motion(&self) -> &Motion {
        &self.motion
    }

    /// The joint-space move of a joint-polynomial motion, `None` for a task-space path.
    pub fn joint_move(&self) -> Option<&PolynomialMove> {
        match &self.motion {
            Motion::Joint(mv) => Some(mv),
            Motion::TaskSpace { .. } => None,
        }
    }

    /// End time of the desired motion (s).
    pub fn motion_end(&self) -> f64 {
        match &self.motion {
            Motion::Joint(mv) => mv.t0 + mv.duration,
            Motion::TaskSpace { waypoints, .. } => waypoints.last().map_or(0.0, |w| w.t),
        }
    }

    /// The constraints in SI units.
    pub fn limits(&self) -> &Limits {
        &self.limits
    }

    /// How the URDF's position limits were taken (the scenario's switch).
    pub fn position_limit_mode(&self) -> PositionLimits {
        self.position_limits
    }

    /// The weights and adaptation coefficients.
    pub fn weights(&self) -> &WeightSettings {
        &self.weights
    }

    /// The controller.
    pub fn controller(&self) -> &ControllerSpec {
        &self.controller
    }

    /// The time grid.
    pub fn grid(&self) -> Grid {
        self.grid
    }

    /// Largest number of closed-loop runs of the Fig. 2 loop.
    pub fn max_iterations(&self) -> usize {
        self.max_iterations
    }

    /// Gain (1/s) of the closed loop's end-effector outer loop, if on (`planning.ee_feedback_gain`).
    pub fn ee_feedback_gain(&self) -> Option<f64> {
        self.ee_feedback_gain
    }

    /// The same problem with the end-effector outer loop at gain `gain` (1/s, > 0) or off.
    pub fn with_ee_feedback(&self, gain: Option<f64>) -> Result<Problem, PlannerError> {
        if let Some(k) = gain {
            positive(&self.file, "planning.ee_feedback_gain", k)?;
        }
        Ok(Problem {
            ee_feedback_gain: gain,
            ..self.clone()
        })
    }

    /// The re-planning settings, if the scenario asks for re-planning.
    pub fn replan(&self) -> Option<&ReplanSpec> {
        self.replan.as_ref()
    }

    /// The same problem with the payload mass set to `mass` (kg) and its rotational inertia
    /// scaled by the same factor (the family "inertia ∝ mass at fixed geometry": same centre of
    /// mass, same axes, uniform density); the model is rebuilt and validated.
    pub fn with_payload_mass(&self, mass: f64) -> Result<Problem, PlannerError> {
        let p0 = self.payload.as_ref().ok_or_else(|| {
            field_err(
                &self.file,
                "payload",
                "the scenario has no payload whose mass could be varied",
            )
        })?;
        if !(mass.is_finite() && mass > 0.0) {
            return Err(PlannerError::InvalidArgument {
                name: "payload mass",
                reason: format!("must be a finite number > 0 kg, got {mass}"),
            });
        }
        let p = p0.with_mass(mass).map_err(model_err(&self.file))?;
        let model = self.bare.with_payload(&p).map_err(model_err(&self.file))?;
        // Frames are those of the URDF plus the payload's; look the end effector up again.
        let ee_frame = model.frame_index(&self.ee_frame_name).ok_or_else(|| {
            field_err(
                &self.file,
                "ee_frame",
                format!(
                    "frame `{}` lost after re-attaching the payload",
                    self.ee_frame_name
                ),
            )
        })?;
        // the truth's model error applies to the new payload
        let truth = match &self.truth {
            Some(t) => Some(build_truth(
                &self.file,
                &self.bare,
                Some(&p),
                &self.joints,
                &t.spec,
            )?),
            None => None,
        };
        Ok(Problem {
            model,
            ee_frame,
            payload: Some(p),
            truth,
            ..self.clone()
        })
    }

    /// The same problem with every joint's effort limit set to `|u| ≤ limit` (N·m or N).
    pub fn with_torque_limit(&self, limit: f64) -> Result<Problem, PlannerError> {
        if !(limit.is_finite() && limit > 0.0) {
            return Err(PlannerError::InvalidArgument {
                name: "torque limit",
                reason: format!("must be a finite number > 0 N·m, got {limit}"),
            });
        }
        self.with_effort_limits(vec![-limit; self.n()], vec![limit; self.n()])
    }

    /// The same problem with the effort limits `u_min`, `u_max` (each of length n, u_min < 0 <
    /// u_max).
    pub fn with_effort_limits(
        &self,
        u_min: Vec<f64>,
        u_max: Vec<f64>,
    ) -> Result<Problem, PlannerError> {
        let f = &self.file;
        exact_len(f, "constraints.u_min", &u_min, self.n())?;
        exact_len(f, "constraints.u_max", &u_max, self.n())?;
        finite(f, "constraints.u_min", &u_min)?;
        finite(f, "constraints.u_max", &u_max)?;
        check_effort_limits(f, "constraints.u_min/u_max", &u_min, &u_max)?;
        let mut out = self.clone();
        out.limits.u_min = u_min;
        out.limits.u_max = u_max;
        Ok(out)
    }

    /// The same problem with other initial weights (Q of length 2n, R of n, S of 6; Q, S ≥ 0,
    /// R > 0, finite).
    pub fn with_initial_weights(&self, w: PlanWeights) -> Result<Problem, PlannerError> {
        let f = &self.file;
        let n = self.n();
        let len = |field: &str, v: &[f64], k: usize| {
            if v.len() == k {
                Ok(())
            } else {
                Err(field_err(
                    f,
                    field,
                    format!("has {} entries, expected {k}", v.len()),
                ))
            }
        };
        len("weights.q", &w.q, 2 * n)?;
        len("weights.r", &w.r, n)?;
        len("weights.s", &w.s, 6)?;
        nonneg(f, "weights.q", &w.q)?;
        nonneg(f, "weights.s", &w.s)?;
        for (i, &x) in w.r.iter().enumerate() {
            positive(f, &format!("weights.r[{i}]"), x)?;
        }
        let mut out = self.clone();
        out.weights.initial = w;
        Ok(out)
    }

    /// The same problem with R scaled by `factor` (> 0).
    pub fn with_r_scaled(&self, factor: f64) -> Result<Problem, PlannerError> {
        positive(&self.file, "R scale factor", factor)?;
        let mut w = self.weights.initial.clone();
        w.r.iter_mut().for_each(|r| *r *= factor);
        self.with_initial_weights(w)
    }

    /// The same problem with ξ_R of eq. 30 set to `xi_r` (finite, ≥ 0).
    pub fn with_xi_r(&self, xi_r: f64) -> Result<Problem, PlannerError> {
        nonneg(&self.file, "weights.xi_r", &[xi_r])?;
        let mut out = self.clone();
        out.weights.xi_r = xi_r;
        Ok(out)
    }

    /// The same problem with eq. 30 giving a time-varying R(t) smoothed over `window_s` seconds
    /// (`Some`), or one R per joint and run (`None`); validated like the file's
    /// `weights.adaptation.time_varying_r_window_s`.
    pub fn with_time_varying_r(&self, window_s: Option<f64>) -> Result<Problem, PlannerError> {
        let mut a = self.weights.adaptation.clone();
        a.time_varying_r_window_s = window_s;
        check_adaptation(&self.file, &a)?;
        check_time_varying_r(&self.file, &a, &self.controller)?;
        let mut out = self.clone();
        out.weights.adaptation = a;
        Ok(out)
    }

    /// The same problem with the re-planning allowed to use `fraction` ∈ (0, 1] of the
    /// end-effector tolerances (an error when the scenario does not re-plan).
    pub fn with_tolerance_fraction(&self, fraction: f64) -> Result<Problem, PlannerError> {
        let rp = self.replan.as_ref().ok_or_else(|| {
            field_err(
                &self.file,
                "replan",
                "the scenario has no `replan` section whose tolerance fraction could be set",
            )
        })?;
        let rp = ReplanSpec {
            tolerance_fraction: fraction,
            ..rp.clone()
        };
        check_replan(&self.file, &rp, self.grid.horizon)?;
        let mut out = self.clone();
        out.replan = Some(rp);
        Ok(out)
    }

    /// The truth simulator's model error, when the scenario has a `truth` section (`None`: the
    /// truth integrates [`Problem::model`] without friction or noise).
    pub fn truth(&self) -> Option<&TruthModel> {
        self.truth.as_ref()
    }

    /// The same problem with another `truth` section (validated like the file's; `None`: the
    /// nominal truth).
    pub fn with_truth(&self, spec: Option<&TruthSpec>) -> Result<Problem, PlannerError> {
        let truth = match spec {
            Some(t) => Some(build_truth(
                &self.file,
                &self.bare,
                self.payload.as_ref(),
                &self.joints,
                t,
            )?),
            None => None,
        };
        Ok(Problem {
            truth,
            ..self.clone()
        })
    }

    /// The same problem without re-planning (the desired path is tracked as it is).
    pub fn without_replan(&self) -> Problem {
        Problem {
            replan: None,
            ..self.clone()
        }
    }

    /// The same problem with another controller (validated like the file's).
    pub fn with_controller(&self, controller: ControllerSpec) -> Result<Problem, PlannerError> {
        check_controller(&self.file, &controller)?;
        check_time_varying_r(&self.file, &self.weights.adaptation, &controller)?;
        let mut out = self.clone();
        out.controller = controller;
        Ok(out)
    }

    /// The same problem with another iteration budget of the Fig. 2 loop (≥ 1).
    pub fn with_max_iterations(&self, max_iterations: usize) -> Result<Problem, PlannerError> {
        if max_iterations == 0 {
            return Err(field_err(
                &self.file,
                "planning.max_iterations",
                "must be ≥ 1",
            ));
        }
        let mut out = self.clone();
        out.max_iterations = max_iterations;
        Ok(out)
    }
}

fn check_effort_limits(
    f: &Path,
    field: &str,
    u_min: &[f64],
    u_max: &[f64],
) -> Result<(), PlannerError> {
    for i in 0..u_min.len().min(u_max.len()) {
        if !(u_min[i] < 0.0 && u_max[i] > 0.0) {
            return Err(field_err(
                f,
                field,
                format!(
                    "joint {}: need u_min < 0 < u_max (zero torque must be admissible), got [{}, {}]",
                    i + 1,
                    u_min[i],
                    u_max[i]
                ),
            ));
        }
    }
    Ok(())
}

fn check_adaptation(f: &Path, a: &AdaptationSpec) -> Result<(), PlannerError> {
    if !(a.q_raise_factor.is_finite() && a.q_raise_factor > 1.0) {
        return Err(field_err(
            f,
            "weights.adaptation.q_raise_factor",
            format!("must be > 1, got {}", a.q_raise_factor),
        ));
    }
    if !(a.r_max_step.is_finite() && a.r_max_step > 1.0) {
        return Err(field_err(
            f,
            "weights.adaptation.r_max_step",
            format!("must be > 1, got {}", a.r_max_step),
        ));
    }
    if !(a.min_margin_fraction > 0.0 && a.min_margin_fraction < 0.5) {
        return Err(field_err(
            f,
            "weights.adaptation.min_margin_fraction",
            format!("must lie in (0, 0.5), got {}", a.min_margin_fraction),
        ));
    }
    if let Some(w) = a.time_varying_r_window_s
        && !(w.is_finite() && w > 0.0)
    {
        return Err(field_err(
            f,
            "weights.adaptation.time_varying_r_window_s",
            format!("must be finite and > 0 s, got {w}"),
        ));
    }
    Ok(())
}

/// A time-varying R(t) (eq. 30 along the run) needs the exact SDRE gain, and with the costate
/// feed-forward the total-torque penalty (the Taylor series expands about one weight set; the
/// deviation-penalty sweep takes constant weights).
fn check_time_varying_r(
    f: &Path,
    a: &AdaptationSpec,
    c: &ControllerSpec,
) -> Result<(), PlannerError> {
    if a.time_varying_r_window_s.is_none() {
        return Ok(());
    }
    let field = "weights.adaptation.time_varying_r_window_s";
    match c {
        ControllerSpec::Sdre { gain, .. } if *gain != SdreGainSpec::Exact => Err(field_err(
            f,
            field,
            "a time-varying R(t) needs the exact pointwise SDRE (controller gain: Exact); the Taylor series expands about one weight set",
        )),
        ControllerSpec::Sdre {
            feedforward: true,
            penalty: PenaltySpec::Deviation,
            ..
        } => Err(field_err(
            f,
            field,
            "a time-varying R(t) with the costate feed-forward is built for the total-torque penalty (penalty: Total)",
        )),
        _ => Ok(()),
    }
}

fn check_controller(f: &Path, c: &ControllerSpec) -> Result<(), PlannerError> {
    match c {
        ControllerSpec::Sdre {
            gain_update_period, ..
        } => {
            if *gain_update_period == 0 {
                return Err(field_err(f, "controller.gain_update_period", "must be ≥ 1"));
            }
        }
        ControllerSpec::ComputedTorquePd {
            natural_frequency,
            damping_ratio,
        } => {
            positive(f, "controller.natural_frequency", *natural_frequency)?;
            positive(f, "controller.damping_ratio", *damping_ratio)?;
        }
        ControllerSpec::OpenLoop => {}
    }
    Ok(())
}

fn check_replan(f: &Path, r: &ReplanSpec, horizon: f64) -> Result<(), PlannerError> {
    r.validate()
        .map_err(|(name, why)| field_err(f, name, why))?;
    let steps = horizon / r.dt;
    if !steps.is_finite() || steps > MAX_GRID_STEPS {
        return Err(field_err(
            f,
            "replan.dt",
            format!(
                "horizon/dt = {horizon}/{} = {steps:e} steps, more than the limit {MAX_GRID_STEPS:e}",
                r.dt
            ),
        ));
    }
    Ok(())
}
