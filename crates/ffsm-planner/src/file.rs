//! The scenario file format (RON): the serde types exactly as written, in the file's units (degrees where a field name ends in `_deg`), and the parser with line:column errors; no model, no conversion, no validation against a robot (that is [`crate::problem`]).
//!
//! Units: lengths in m, torques in N·m, times in s. **Every angle field is in degrees and its
//! name ends in `_deg`** (`q_deg`, `rpy_deg`, `ee_orientation_tol_deg`, `base_rate_max_deg_s`,
//! `joint_rate_max_deg_s`, ...); there is no unlabelled angle field. A per-joint list holds each
//! joint's value in that joint's own unit: degrees (deg/s) for a revolute joint, metres (m/s)
//! for a prismatic one, and the torque limits in N·m or N; a scenario for a robot with a
//! prismatic joint must confirm that reading with `prismatic_joints_in_metres: true`.
//! [`crate::problem::Problem`] converts everything to SI once, at load. The format is documented
//! with an example in `docs/reproduction.md` and `robots/scenarios/paper-7dof.ron`.

use crate::PlannerError;
use serde::Deserialize;
use std::path::{Path, PathBuf};

/// Initial state: joints at rest or moving, base pose; the base twist is always the one making
/// the total momentum zero (paper eq. 2: free floating, momentum conserved at zero).
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct InitialState {
    /// Joint positions, one per actuated joint in model order (deg; m for a prismatic joint).
    pub q_deg: Vec<f64>,
    /// Joint rates (deg/s; m/s for a prismatic joint); default all zero.
    #[serde(default)]
    pub qd_deg_s: Option<Vec<f64>>,
    /// Base origin in Σ_I (m); default the origin.
    #[serde(default)]
    pub base_position: [f64; 3],
    /// Base attitude as a unit quaternion `[w, x, y, z]` (normalised on load); default identity.
    #[serde(default = "identity_wxyz")]
    pub base_orientation_wxyz: [f64; 4],
}

fn identity_wxyz() -> [f64; 4] {
    [1.0, 0.0, 0.0, 0.0]
}

/// A point-to-point time profile s(τ), τ = (t − t₀)/T ∈ [0, 1].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
pub enum Profile {
    /// s = τ (constant rate; velocity jumps at the ends).
    Linear,
    /// s = 3τ² − 2τ³ (zero boundary velocity).
    Cubic,
    /// s = 10τ³ − 15τ⁴ + 6τ⁵ (zero boundary velocity and acceleration).
    Quintic,
}

/// One end-effector waypoint of a task-space path.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TaskWaypoint {
    /// Arrival time (s), strictly increasing along the list, > 0 (the path starts at t = 0 at the
    /// end-effector pose of the initial state).
    pub t: f64,
    /// End-effector position in Σ_I (m).
    pub position: [f64; 3],
    /// End-effector attitude as URDF roll-pitch-yaw (deg) in Σ_I; omitted: keep the previous
    /// waypoint's (the initial attitude for the first).
    #[serde(default)]
    pub rpy_deg: Option<[f64; 3]>,
}

/// What the null space of the generalized Jacobian is used for (redundancy resolution).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
pub enum NullSpace {
    /// No null-space motion.
    None,
    /// Pull the joints towards the initial configuration (gradient of ½‖q − q₀‖²).
    TowardInitial,
    /// Pull the joints towards the centre of their ranges (gradient of ½‖q − q_mid‖²).
    JointRangeCentre,
}

/// Inverse-kinematics settings for task-space paths (resolved rate through J_float, paper eq. 4).
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct IkSpec {
    /// Damping λ of the damped least-squares inverse Jᵀ(JJᵀ + λ²I)⁻¹ (dimensionless, with the
    /// angular rows scaled by `orientation_scale`); default 0.01.
    #[serde(default = "d_damping")]
    pub damping: f64,
    /// Pose error feedback gain (1/s) of the closed-loop resolved rate; default 1.
    #[serde(default = "d_one")]
    pub error_gain: f64,
    /// Null-space objective.
    #[serde(default = "d_nullspace")]
    pub null_space: NullSpace,
    /// Null-space gain (1/s); default 0.05.
    #[serde(default = "d_ns_gain")]
    pub null_space_gain: f64,
    /// Length (m) that converts the angular rows to the units of the linear ones (weights the
    /// orientation task); default 1 m.
    #[serde(default = "d_one")]
    pub orientation_scale: f64,
}

fn d_damping() -> f64 {
    0.01
}
fn d_one() -> f64 {
    1.0
}
fn d_nullspace() -> NullSpace {
    NullSpace::TowardInitial
}
fn d_ns_gain() -> f64 {
    0.05
}

/// The desired motion.
#[derive(Debug, Clone, PartialEq, Deserialize)]
pub enum MotionSpec {
    /// Joint-space point-to-point polynomial from the initial q to `q_goal_deg`, starting at rest
    /// (the initial joint rates must be zero).
    JointPolynomial {
        /// Quintic or cubic (linear is accepted too).
        profile: Profile,
        /// Goal joint positions (deg; m for a prismatic joint).
        q_goal_deg: Vec<f64>,
        /// Start time (s); default 0.
        #[serde(default)]
        t_start: f64,
        /// Duration (s) of the move.
        duration: f64,
    },
    /// Joint-space polynomial given as an increment: goal = initial q + `dq_deg`.
    JointPolynomialDelta {
        /// Profile.
        profile: Profile,
        /// Increment of each joint (deg; m for a prismatic joint).
        dq_deg: Vec<f64>,
        /// Start time (s); default 0.
        #[serde(default)]
        t_start: f64,
        /// Duration (s).
        duration: f64,
    },
    /// Task-space path: end-effector waypoints, each segment with the time profile `scaling`,
    /// turned into joint motion by IK through J_float (damped least squares, null-space
    /// redundancy resolution), the base following from zero momentum.
    TaskSpace {
        /// Waypoints after the start.
        waypoints: Vec<TaskWaypoint>,
        /// Per-segment time profile.
        scaling: Profile,
        /// IK settings.
        #[serde(default = "d_ik")]
        ik: IkSpec,
    },
}

fn d_ik() -> IkSpec {
    IkSpec {
        damping: d_damping(),
        error_gain: 1.0,
        null_space: d_nullspace(),
        null_space_gain: d_ns_gain(),
        orientation_scale: 1.0,
    }
}

/// Norm of the end-effector error used by the tracking check (paper eq. 28).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
pub enum ErrorNorm {
    /// Position: Euclidean norm ‖[x, y, z]‖₂; orientation: the rotation angle of R_desᵀR (the
    /// Euclidean norm of the rotation vector).
    Euclidean,
    /// Position: max(|x|, |y|, |z|); orientation: the largest |component| of the rotation vector.
    MaxAbs,
}

/// Constraints of the planning problem (paper Section 4.2).
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Constraints {
    /// Allowed end-effector position error (m), paper eq. 28 (position part).
    pub ee_position_tol_m: f64,
    /// Allowed end-effector orientation error (deg), paper eq. 28 (orientation part).
    pub ee_orientation_tol_deg: f64,
    /// The norm of both errors.
    pub ee_error_norm: ErrorNorm,
    /// Base angular-rate limits ω_b^max per base axis (deg/s; the base angular velocity in base
    /// axes, as the runs record and the re-planner constrains it), paper eq. 29.
    pub base_rate_max_deg_s: [f64; 3],
    /// Lower joint effort limits u_min (N·m; N for a prismatic joint), paper eq. 30.
    pub u_min: Vec<f64>,
    /// Upper joint effort limits u_max (N·m; N for a prismatic joint), paper eq. 30.
    pub u_max: Vec<f64>,
    /// Joint rate limits |q̇_i| ≤ this (deg/s; m/s for a prismatic joint).
    pub joint_rate_max_deg_s: Vec<f64>,
    /// The URDF's joint position limits as constraints of the plan; default [`PositionLimits::Urdf`].
    #[serde(default)]
    pub joint_position_limits: PositionLimits,
}

/// How the URDF's joint position limits (`<limit lower upper>`) constrain a plan. Continuous
/// joints have none.
#[derive(Debug, Clone, Copy, PartialEq, Default, Deserialize)]
pub enum PositionLimits {
    /// lower ≤ q_i ≤ upper as in the URDF.
    #[default]
    Urdf,
    /// Each range widened on both sides by this fraction (≥ 0) of its width:
    /// [lower − f·(upper − lower), upper + f·(upper − lower)].
    Widened(f64),
    /// No position constraint.
    Off,
}

/// How the weights are adapted between planning iterations (see `adapt.rs`).
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AdaptationSpec {
    /// Factor by which Q is raised where tracking fails (> 1); default 4.
    #[serde(default = "d_q_raise")]
    pub q_raise_factor: f64,
    /// Largest factor by which an R entry may change from one iteration to the next (> 1);
    /// default 4.
    #[serde(default = "d_r_step")]
    pub r_max_step: f64,
    /// Fraction of the torque range below which the eq. 30 margin is not allowed to fall when
    /// the previous iteration's torque exceeded a limit (0 < f < 0.5); default 0.05.
    #[serde(default = "d_margin")]
    pub min_margin_fraction: f64,
    /// When set, eq. 30 gives a time-varying R(t) for the next run instead of one R per joint:
    /// evaluated at every sample of the previous run's torque, its margin smoothed by a running
    /// minimum then a running mean over this window (s, > 0) so that R neither chatters nor
    /// drops just before a peak (`crate::adapt::r_profile_update`); needs the exact SDRE gain.
    /// Default: none (whole-run R).
    #[serde(default)]
    pub time_varying_r_window_s: Option<f64>,
}

fn d_q_raise() -> f64 {
    4.0
}
fn d_r_step() -> f64 {
    4.0
}
fn d_margin() -> f64 {
    0.05
}

fn d_adapt() -> AdaptationSpec {
    AdaptationSpec {
        q_raise_factor: d_q_raise(),
        r_max_step: d_r_step(),
        min_margin_fraction: d_margin(),
        time_varying_r_window_s: None,
    }
}

/// Cost weights of paper eq. 9 and the adaptation coefficients of eq. 29-30. A per-joint list
/// may have length 1 (the same value for every joint) or n.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WeightSpec {
    /// Initial diagonal of Q for the joint-position errors (N·m²/rad² per s... i.e. cost units
    /// per rad²).
    pub q_position: Vec<f64>,
    /// Initial diagonal of Q for the joint-rate errors (cost units per (rad/s)²).
    pub q_velocity: Vec<f64>,
    /// Initial diagonal of R (cost units per (N·m)²), > 0.
    pub r: Vec<f64>,
    /// Initial diagonal of S for the base twist `[v; ω]` (cost units per (m/s)², (rad/s)²).
    pub s: [f64; 6],
    /// ξ_S of paper eq. 29 (≥ 0; 0 disables the S update).
    pub xi_s: f64,
    /// ξ_R of paper eq. 30 (≥ 0; 0 disables the R update).
    pub xi_r: f64,
    /// Adaptation details.
    #[serde(default = "d_adapt")]
    pub adaptation: AdaptationSpec,
}

/// Which SDRE gain.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
pub enum SdreGainSpec {
    /// The exact pointwise SDRE (a CARE per gain update, paper eq. 15).
    Exact,
    /// The Taylor-series SDRE of the given order N (paper eq. 16-24; N = 1 is eq. 24).
    Taylor(usize),
}

/// Which torque the SDRE cost penalises (see `ffsm_sdre::TorquePenalty`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
pub enum PenaltySpec {
    /// (u − u_des)ᵀR(u − u_des).
    Deviation,
    /// uᵀRu, the paper's eq. 9.
    Total,
}

/// The controller.
#[derive(Debug, Clone, PartialEq, Deserialize)]
pub enum ControllerSpec {
    /// The SDRE tracking law on the reduced model (paper eq. 12-15, 24).
    Sdre {
        /// Exact or Taylor.
        gain: SdreGainSpec,
        /// Costate feed-forward from a backward sweep along the desired path.
        feedforward: bool,
        /// Torque penalty form.
        penalty: PenaltySpec,
        /// The gain is recomputed every this many integration steps (≥ 1) and held in between;
        /// the control law itself is evaluated every step. Default 1.
        #[serde(default = "d_period")]
        gain_update_period: usize,
    },
    /// Baseline (not the paper's method): computed torque along the desired path with PD on the
    /// joint error, τ = H*(q)(q̈_d + K_d ė + K_p e) + c*(q, q̇), K_p = ω², K_d = 2ζω.
    ComputedTorquePd {
        /// ω (rad/s) of the error dynamics.
        natural_frequency: f64,
        /// ζ of the error dynamics.
        damping_ratio: f64,
    },
    /// Reference (not the paper's method): the tracked path's reduced inverse-dynamics torque
    /// τ_des = H*(q_des) q̈_des + c*(q_des, q̇_des) (eq. 5) applied open loop, no feedback; exact
    /// on a perfect model, it shows what feedback adds under model error.
    OpenLoop,
}

fn d_period() -> usize {
    1
}

/// Time grid.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Integration {
    /// Fixed step (s) of the truth simulator (RK4) and of the controller.
    pub dt: f64,
    /// Final time t_f of the desired motion (s); the cost J (eq. 9) integrates over [0, t_f].
    pub horizon: f64,
    /// Settling tail simulated after t_f (s), holding the final desired state; the constraints
    /// are checked over [0, t_f + settle].
    #[serde(default)]
    pub settle: f64,
}

/// Planning loop settings (paper Fig. 2).
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PlanningSpec {
    /// Largest number of closed-loop runs (≥ 1).
    #[serde(default = "d_iters")]
    pub max_iterations: usize,
    /// Gain K (1/s, > 0) of the closed loop's end-effector outer loop: the reference the
    /// controller tracks is shifted by δ, δ̇ = J_float⁺ K e with e the pose error of the actual
    /// end effector against the planned path's own (`closed_loop::LoopOptions`); default
    /// none (joint-space tracking only).
    #[serde(default)]
    pub ee_feedback_gain: Option<f64>,
}

fn d_iters() -> usize {
    6
}

impl Default for PlanningSpec {
    fn default() -> Self {
        PlanningSpec {
            max_iterations: d_iters(),
            ee_feedback_gain: None,
        }
    }
}

/// A scenario as written in the RON file (degrees where the name says so). Load with
/// [`crate::problem::Problem::from_ron_file`], which also checks it against the robot and converts it.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ScenarioFile {
    /// Scenario name (used in reports).
    pub name: String,
    /// Free text.
    #[serde(default)]
    pub description: String,
    /// URDF of the robot, relative to the scenario file.
    pub robot: PathBuf,
    /// Payload RON, relative to the scenario file.
    #[serde(default)]
    pub payload: Option<PathBuf>,
    /// End-effector frame name; default `"ee"`.
    #[serde(default = "d_ee")]
    pub ee_frame: String,
    /// Initial state.
    pub initial: InitialState,
    /// Desired motion.
    pub motion: MotionSpec,
    /// Constraints.
    pub constraints: Constraints,
    /// Weights.
    pub weights: WeightSpec,
    /// Controller.
    pub controller: ControllerSpec,
    /// Time grid.
    pub integration: Integration,
    /// Planning loop.
    #[serde(default)]
    pub planning: PlanningSpec,
    /// Optional re-planning of the desired joint path before tracking (joint-polynomial motions
    /// only; [`ReplanSpec`]).
    #[serde(default)]
    pub replan: Option<ReplanSpec>,
    /// Optional model error of the truth simulator against the controller's model ([`TruthSpec`];
    /// default: the truth is the controller's model, noise-free).
    #[serde(default)]
    pub truth: Option<TruthSpec>,
    /// Confirms that the per-joint entries of a prismatic joint are in m, m/s and N (required
    /// when the robot has a prismatic joint, so that no file written for degrees is read
    /// silently in metres); default false.
    #[serde(default)]
    pub prismatic_joints_in_metres: bool,
}

fn d_ee() -> String {
    "ee".to_owned()
}

/// Largest number of integration steps (horizon + settle)/dt a scenario may ask for. The run
/// keeps every sample in memory; the limit also keeps the step count far from the range where
/// converting it to an index would saturate.
pub const MAX_GRID_STEPS: f64 = 1e7;

/// Parses RON text into a [`ScenarioFile`] (no model checks); errors carry ron's line:column.
pub fn parse_ron(text: &str, file: &Path) -> Result<ScenarioFile, PlannerError> {
    let opts =
        ron::Options::default().with_default_extension(ron::extensions::Extensions::IMPLICIT_SOME);
    opts.from_str(text)
        .map_err(|e: ron::error::SpannedError| PlannerError::Parse {
            file: file.to_path_buf(),
            line: e.span.start.line,
            column: e.span.start.col,
            message: integer_hint(text, e.span.start.line, e.span.start.col)
                .unwrap_or_else(|| e.code.to_string()),
        })
}

/// ron reads `max_iterations: 4.0` as the integer 4 followed by `.0` and reports "Expected
/// comma" at the dot. When the error points just after the digits of a number, this says what
/// was meant: which field wanted an integer, and the literal that is not one.
fn integer_hint(text: &str, line: usize, col: usize) -> Option<String> {
    let l = text.lines().nth(line.checked_sub(1)?)?;
    let chars: Vec<char> = l.chars().collect();
    let at = col.checked_sub(1)?;
    let c = *chars.get(at)?;
    if !(c == '.' || c == 'e' || c == 'E')
        || !at.checked_sub(1).is_some_and(|i| chars[i].is_ascii_digit())
    {
        return None;
    }
    let start = (0..at)
        .rev()
        .take_while(|&i| chars[i].is_ascii_digit() || chars[i] == '-' || chars[i] == '+')
        .last()?;
    let end = (at..chars.len())
        .take_while(|&i| {
            chars[i].is_ascii_alphanumeric() || matches!(chars[i], '.' | '-' | '+' | '_')
        })
        .last()
        .map_or(at, |i| i + 1);
    let literal: String = chars[start..end].iter().collect();
    let before: String = chars[..start].iter().collect();
    let field = before
        .rsplit(':')
        .nth(1)
        .and_then(|f| {
            f.rsplit(|c: char| !(c.is_ascii_alphanumeric() || c == '_'))
                .find(|w| !w.is_empty())
        })
        .map_or(String::new(), |f| format!(" for `{f}`"));
    Some(format!(
        "an integer is expected{field}, found `{literal}` (write it without a decimal point or exponent)"
    ))
}

/// What the re-planning minimizes (scenario field `replan.objective`).
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub enum ReplanObjective {
    /// The peak `max |τ_ij|` over joints and samples, relative to the original path's.
    Peak,
    /// The energy index of paper eq. 31, relative to the original path's.
    Energy,
    /// `peak ratio + energy_weight · energy ratio`.
    Mix {
        /// Weight of the energy ratio (≥ 0).
        energy_weight: f64,
    },
}

/// How the truth simulator differs from the model the controller and the planner use (scenario
/// field `truth`; docs/reproduction.md, "Model error of the truth"): the payload's mass, inertia
/// and centre of mass, viscous joint friction, and seeded Gaussian noise on the applied torque
/// and on the joint measurements the controller reads. Every field is optional; an empty
/// section `truth: Some(())` is the nominal truth.
///
/// ```ron
/// truth: Some((
///     payload_mass_scale: 1.2,            // truth payload mass = 1.2 × the model's
///     payload_inertia_scale: 1.2,         // default: payload_mass_scale (same shape)
///     payload_com_offset_m: (0.1, 0.0, 0.0),  // added to the payload's com (attach frame, m)
///     joint_viscous_friction: [50.0],     // τ_f = −b q̇ (N·m·s/rad or N·s/m), 1 or n entries
///     torque_noise_std: [1.0],            // N·m or N, per step, 1 or n entries
///     joint_position_noise_std_deg: [0.001],  // measurement noise (deg or m)
///     joint_rate_noise_std_deg_s: [0.0001],   // measurement noise (deg/s or m/s)
///     seed: 1,
/// )),
/// ```
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TruthSpec {
    /// Truth payload mass over the model's (> 0; default 1).
    #[serde(default = "d_one")]
    pub payload_mass_scale: f64,
    /// Truth payload rotational inertia over the model's (> 0; default: `payload_mass_scale`).
    #[serde(default)]
    pub payload_inertia_scale: Option<f64>,
    /// Offset added to the payload's centre of mass, in its attach frame (m; default 0).
    #[serde(default)]
    pub payload_com_offset_m: (f64, f64, f64),
    /// Viscous friction coefficients b ≥ 0 of τ_f = −b q̇ (1 or n entries; default none).
    #[serde(default)]
    pub joint_viscous_friction: Vec<f64>,
    /// Standard deviations of the Gaussian noise added to the applied torque, drawn once per
    /// grid step (N·m or N; 1 or n entries; default none).
    #[serde(default)]
    pub torque_noise_std: Vec<f64>,
    /// Standard deviations of the joint position measurement noise (deg, or m for a prismatic
    /// joint; 1 or n entries; default none).
    #[serde(default)]
    pub joint_position_noise_std_deg: Vec<f64>,
    /// Standard deviations of the joint rate measurement noise (deg/s, or m/s; 1 or n entries;
    /// default none).
    #[serde(default)]
    pub joint_rate_noise_std_deg_s: Vec<f64>,
    /// Seed of the noise (the same seed gives the same run).
    #[serde(default)]
    pub seed: u64,
}

impl Default for TruthSpec {
    /// The nominal truth: no model error, no friction, no noise (what `truth: Some(())` reads as).
    fn default() -> TruthSpec {
        TruthSpec {
            payload_mass_scale: 1.0,
            payload_inertia_scale: None,
            payload_com_offset_m: (0.0, 0.0, 0.0),
            joint_viscous_friction: Vec::new(),
            torque_noise_std: Vec::new(),
            joint_position_noise_std_deg: Vec::new(),
            joint_rate_noise_std_deg_s: Vec::new(),
            seed: 0,
        }
    }
}

/// Options of the re-planning (scenario field `replan`): the sequential convex programming
/// re-planner of `crate::scp` (the defaults are its own).
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ReplanSpec {
    /// What is minimized (default `Mix(energy_weight: 0.5)`, the paper scenario's).
    #[serde(default = "d_objective")]
    pub objective: ReplanObjective,
    /// Number of basis functions per joint (1..=12): 64 (s(1−s))³ P_j(2s − 1), P_j Legendre.
    #[serde(default = "d_basis")]
    pub basis: usize,
    /// The end-effector path may deviate by at most this fraction of the tolerances (0, 1]
    /// (the rest is left to the closed-loop tracking error).
    #[serde(default = "d_frac")]
    pub tolerance_fraction: f64,
    /// Step of the linearization grid (s): torque rows, base-rate rows and the energy model.
    #[serde(default = "d_dt")]
    pub dt: f64,
    /// Step of the check grid (s): the end-effector sensitivities and every step's judgement;
    /// the result is then judged on the scenario's grid.
    #[serde(default = "d_dt_check")]
    pub dt_check: f64,
    /// Convex subproblems at most (≥ 1), before up to three tightening rounds of a quarter each.
    #[serde(default = "d_it")]
    pub max_iterations: usize,
}

fn d_objective() -> ReplanObjective {
    ReplanObjective::Mix { energy_weight: 0.5 }
}
fn d_basis() -> usize {
    6
}
fn d_frac() -> f64 {
    0.95
}
fn d_dt() -> f64 {
    2.0
}
fn d_dt_check() -> f64 {
    0.5
}
fn d_it() -> usize {
    60
}

impl Default for ReplanSpec {
    fn default() -> Self {
        Self {
            objective: d_objective(),
            basis: d_basis(),
            tolerance_fraction: d_frac(),
            dt: d_dt(),
            dt_check: d_dt_check(),
            max_iterations: d_it(),
        }
    }
}

impl ReplanSpec {
    /// Checks the ranges; the error names the field.
    pub fn validate(&self) -> Result<(), (&'static str, String)> {
        if !(1..=12).contains(&self.basis) {
            return Err((
                "replan.basis",
                format!("must be 1..=12, got {}", self.basis),
            ));
        }
        if !(self.tolerance_fraction > 0.0 && self.tolerance_fraction <= 1.0) {
            return Err((
                "replan.tolerance_fraction",
                format!("must be in (0, 1], got {}", self.tolerance_fraction),
            ));
        }
        if let ReplanObjective::Mix { energy_weight } = self.objective
            && !(energy_weight >= 0.0 && energy_weight.is_finite())
        {
            return Err((
                "replan.objective.energy_weight",
                format!("must be finite and ≥ 0, got {energy_weight}"),
            ));
        }
        for (name, v) in [("replan.dt", self.dt), ("replan.dt_check", self.dt_check)] {
            if !(v > 0.0 && v.is_finite()) {
                return Err((name, format!("must be finite and > 0, got {v}")));
            }
        }
        if self.dt_check > self.dt {
            return Err((
                "replan.dt_check",
                format!(
                    "must not exceed replan.dt = {} (the check grid is the finer one), got {}",
                    self.dt, self.dt_check
                ),
            ));
        }
        if self.max_iterations == 0 {
            return Err(("replan.max_iterations", "must be ≥ 1".into()));
        }
        Ok(())
    }
}
