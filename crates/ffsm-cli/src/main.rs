//! The `ffsm` command line: `inspect` (free-floating quantities at one state), `simulate` (open-loop free-floating simulation), `plan` (the planning loop of paper Fig. 2 on a scenario, with the full report) and `capacity` (largest feasible payload mass, and capacity against torque limit).
//!
//! Exit codes: 0 success, 2 usage error (bad flag or flag value), 3 input file error
//! (robot, payload, torques, scenario), 4 numerical failure, 5 output file error, 6 plan
//! infeasible (`ffsm plan`: outputs written, a constraint violated). Standard output closed by
//! its reader (`ffsm ... | head`) ends the command quietly with 0.

// Standard output goes through `output::print_stdout` / `outln!`, which report a reader that
// closed the pipe instead of panicking as `print!` / `println!` do (`ffsm ... | head`).
#![deny(clippy::print_stdout)]

mod capacity;
mod error;
mod inspect;
mod model_io;
mod output;
mod parse;
mod plan;
mod progress;
mod scenario_io;
mod simulate;

use clap::{Args, Parser, Subcommand};
use std::path::PathBuf;

const EXIT_CODES: &str = "\
Exit codes: 0 success, 2 usage error (bad flag or flag value), 3 input file error
(robot, payload, torques, scenario), 4 numerical failure, 5 output file error,
6 plan infeasible (ffsm plan: outputs written, a constraint violated).
Standard output closed by its reader (ffsm ... | head) ends the command quietly with 0.";

/// Free-floating space manipulator tools.
#[derive(Debug, Parser)]
#[command(name = "ffsm", version, after_help = EXIT_CODES)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Print the free-floating quantities (H, c, J, H*, c*, momentum, ...) at one state.
    ///
    /// The base twist is the one that makes the total momentum zero.
    #[command(after_help = concat!(
        "Example:\n  ffsm inspect --robot robots/ffsm7.urdf --payload robots/ffsm7.payload.ron \\\n",
        "      --q=-0.35,0,-0.17,-2.44,1.92,2.71,1.22 --qd 0.01,0,0,0,0,0,0 --json\n\n",
        "Angles in radians (degrees only in the human-readable table, labelled).\n\n",
        "--derivatives (docs/conventions.md, \"Derivatives\") adds the analytical derivatives at\n",
        "this state (base twist J_bm qd); row = output, column = input:\n",
        "  dtau_star_dq, dtau_star_dqd    reduced inverse dynamics tau* = H* qdd + c*, at qdd = --qdd\n",
        "  dqdd_star_dq, dqdd_star_dqd,   reduced forward dynamics qdd* = H*^-1 (tau - c*), at\n",
        "  dqdd_star_dtau                 tau = --tau\n",
        "  dbase_twist_dq                 d(J_bm qd)/dq (6 x n)\n",
        "  drnea_dq, drnea_dv             floating-base RNEA at qdd = --qdd and the base acceleration\n",
        "                                 of zero base wrench, rnea_base_acc = -H_b^-1 (H_bm qdd + c_b)\n",
        "  daba_dq, daba_dv, daba_dtau    floating-base ABA at tau = --tau and zero base wrench\n",
        "The floating-base ones are (6+n) x (6+n): rows [F_b; tau] (RNEA) or [xdd_b; qdd] (ABA),\n",
        "columns [dp; dtheta; q] (_dq), [v_o; omega; qd] (_dv) or [F_b; tau] (_dtau). Base wrench,\n",
        "twist and acceleration in inertial axes; (dp, dtheta) perturbs the base pose on the left\n",
        "in the inertial frame, p + dp, exp([dtheta]x) R (the dp columns are zero: no gravity).\n",
        "Example:\n  ffsm inspect --robot robots/ffsm7.urdf --q=-0.35,0,-0.17,-2.44,1.92,2.71,1.22 \\\n",
        "      --qd 0.01,0,0,0,0,0,0 --derivatives --qdd 0.1,0,0,0,0,0,0 --tau 5,0,0,0,0,0,0 --json\n\n",
        "Exit codes: 0 success, 2 usage error, 3 input file error, 4 numerical failure."
    ))]
    Inspect(InspectArgs),
    /// Simulate the full free-floating dynamics open loop under a torque schedule.
    ///
    /// Writes one CSV row per step (the initial state first); the base starts at rest
    /// at --base-pose (default: the origin) with zero total momentum.
    #[command(after_help = concat!(
        "Example:\n  ffsm simulate --robot robots/ffsm7.urdf --q0=-0.35,0,-0.17,-2.44,1.92,2.71,1.22 \\\n",
        "      --torques torques.csv --dt 0.01 --duration 10 --out traj.csv\n\n",
        "torques.csv: header t,tau1,...,taun; each row's torque is held from its t to the next row's\n",
        "(the first row at t = 0; the row in force at a step's start time is used for the whole step).\n",
        "traj.csv: t,px,py,pz,qw,qx,qy,qz,q1..qn,vx,vy,vz,wx,wy,wz,qd1..qdn,p_x,p_y,p_z,L_x,L_y,L_z\n",
        "--animation run.html also writes the run as a 3-D page that opens offline in a browser\n",
        "(robot, end-effector path, torque and base-rate panels; docs/getting-started.md).\n",
        "Exit codes: 0 success, 2 usage error, 3 input file error, 4 numerical failure, 5 output error."
    ))]
    Simulate(SimulateArgs),
    /// Plan a motion: the loop of paper Fig. 2 on a scenario file, with the full report.
    ///
    /// Writes report.md, summary.json, trajectory.csv, torques.csv, desired.csv,
    /// end_effector.csv, the SVG plots and animation.html (the run in 3-D, opens offline in a
    /// browser) into --out (staged, then renamed: never half-written). Progress on stderr.
    #[command(after_help = concat!(
        "Examples:\n  ffsm plan robots/scenarios/sat6-move.ron --out target/sat6-move\n",
        "  ffsm plan robots/scenarios/paper-7dof.ron --out target/paper --json\n",
        "  ffsm plan robots/scenarios/sat6-move.ron --out /tmp/heavy --payload-mass 400 --torque-limit 120\n\n",
        "Scenario format: docs/reproduction.md and docs/conventions.md; summary.json keys: docs/conventions.md.\n",
        "Optional sections: `truth: Some((payload_mass_scale, payload_inertia_scale, payload_com_offset_m,\n",
        "joint_viscous_friction, torque_noise_std, joint_position_noise_std_deg, joint_rate_noise_std_deg_s,\n",
        "seed))` makes the truth simulator differ from the controller's model (docs/reproduction.md,\n",
        "\"Model error of the truth\"); `planning: (ee_feedback_gain: K)` adds the end-effector outer loop;\n",
        "`weights.adaptation.time_varying_r_window_s` makes eq. 30 a time-varying R(t).\n",
        "Exit codes: 0 feasible plan, 2 usage error, 3 scenario/robot/payload file error (file and\n",
        "line:column or field named), 4 numerical failure, 5 output error, 6 no feasible plan (best one written)."
    ))]
    Plan(PlanArgs),
    /// Largest payload mass with a feasible plan, and the capacity against torque limit.
    ///
    /// The payload of the scenario is scaled: mass m, rotational inertia × m / m_file (inertia ∝
    /// mass at fixed geometry). Each mass is judged by the whole planning loop (feasible or not);
    /// the range is narrowed by a k-section, k masses per round planned in parallel, until the
    /// bracket [feasible, infeasible] is at most --tol wide.
    #[command(after_help = concat!(
        "Examples:\n  ffsm capacity robots/scenarios/sat6-move.ron --mass-range 50..1500 --tol 10\n",
        "  ffsm capacity robots/scenarios/sat6-move.ron --mass-range 50..1500 --tol 10 \\\n",
        "      --torque-limits 60,90,120,150 --out target/sat6-capacity --json\n\n",
        "Statuses: bracketed (capacity feasible, infeasible_at infeasible, at most tol apart),\n",
        "at_least_range_max (HI itself feasible), below_range_min (LO infeasible).\n",
        "Exit codes: 0 success, 2 usage error, 3 scenario file error, 4 numerical failure, 5 output error."
    ))]
    Capacity(CapacityArgs),
}

/// Flags of `ffsm plan`.
#[derive(Debug, Args)]
pub struct PlanArgs {
    /// Scenario RON file (robot and payload paths relative to it).
    #[arg(value_name = "SCENARIO.ron")]
    pub scenario: PathBuf,
    /// Output directory (created if missing).
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
    /// Print summary.json (plus out_dir, files, payload_mass, u_max) on stdout instead of a table.
    #[arg(long)]
    pub json: bool,
    /// Replace the payload mass (kg), scaling its inertia with it (inertia ∝ mass).
    #[arg(long, value_name = "KG", allow_hyphen_values = true)]
    pub payload_mass: Option<String>,
    /// Replace every joint's torque limits by ±NM (N·m).
    #[arg(long, value_name = "NM", allow_hyphen_values = true)]
    pub torque_limit: Option<String>,
    /// Also run the trade-off and ablation study (R scaled, feed-forward, penalty, Taylor gain,
    /// base term, computed-torque baseline; in parallel) into the report.
    #[arg(long)]
    pub study: bool,
    /// Also run the trade-off front: the joint path re-planned for the least peak torque and,
    /// separately, the least energy (eq. 31) within each tolerance fraction 0.1, 0.2, …, 1.0
    /// (the scenario's `replan` settings otherwise; it needs a `replan` section and a joint
    /// polynomial motion), each tracked in the closed loop, into report.md, front.svg and
    /// summary.json's `front`. Twenty re-plannings and twenty closed-loop runs (their wall time
    /// on the paper scenario: docs/performance.md, `front_wall_s`).
    #[arg(long)]
    pub front: bool,
}

/// Flags of `ffsm capacity`.
#[derive(Debug, Args)]
pub struct CapacityArgs {
    /// Scenario RON file with a payload.
    #[arg(value_name = "SCENARIO.ron")]
    pub scenario: PathBuf,
    /// Mass range LO..HI searched (kg); default 0.1..4 × the file's payload mass.
    #[arg(long, value_name = "LO..HI", allow_hyphen_values = true)]
    pub mass_range: Option<String>,
    /// Width of the final bracket (kg); default 1 % of the range.
    #[arg(long, value_name = "KG", allow_hyphen_values = true)]
    pub tol: Option<String>,
    /// Uniform torque limits |u| ≤ L for every joint (N·m), comma-separated: one search each
    /// (capacity against torque limit); default: the scenario's own limits only.
    #[arg(long, value_name = "L1,L2,...", allow_hyphen_values = true)]
    pub torque_limits: Option<String>,
    /// Masses planned in parallel per round (k of the k-section); default the thread count (≥ 2).
    #[arg(long, value_name = "K")]
    pub points: Option<usize>,
    /// Also write capacity.json, capacity.csv and (two or more limits) capacity.svg here.
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Print the result as JSON on stdout instead of a table.
    #[arg(long)]
    pub json: bool,
}

/// The robot and payload files shared by every command.
#[derive(Debug, Args)]
pub struct RobotArgs {
    /// URDF file of the robot (the root link is the free-floating base).
    #[arg(long, value_name = "URDF")]
    pub robot: PathBuf,
    /// Payload RON file (mass, centre of mass, inertia, attachment frame).
    #[arg(long, value_name = "RON")]
    pub payload: Option<PathBuf>,
}

/// Flags of `ffsm inspect`.
#[derive(Debug, Args)]
pub struct InspectArgs {
    /// The robot and payload files.
    #[command(flatten)]
    pub robot: RobotArgs,
    /// Joint positions, n comma-separated values (rad or m). Negative values: --q=-0.3,... or --q -0.3,...
    #[arg(long, value_name = "Q1,...,QN", allow_hyphen_values = true)]
    pub q: String,
    /// Joint rates, n comma-separated values (rad/s or m/s); default zero.
    #[arg(long, value_name = "QD1,...,QDN", allow_hyphen_values = true)]
    pub qd: Option<String>,
    /// Base pose in Σ_I: position then unit quaternion [w,x,y,z]; default the origin, identity.
    #[arg(long, value_name = "X,Y,Z,QW,QX,QY,QZ", allow_hyphen_values = true)]
    pub base_pose: Option<String>,
    /// The end-effector frame (a link or frame name of the model); default `ee`, or the
    /// robot's single leaf link when it has no frame `ee`.
    #[arg(long, value_name = "FRAME")]
    pub ee: Option<String>,
    /// Print JSON (matrices as row-major nested arrays) instead of tables.
    #[arg(long)]
    pub json: bool,
    /// Also print the analytical derivatives of the reduced and floating-base dynamics at this
    /// state (keys and layout below and in docs/conventions.md, "Derivatives").
    #[arg(long)]
    pub derivatives: bool,
    /// Joint accelerations of the inverse-dynamics derivatives (dtau_star_*, drnea_*), n
    /// comma-separated values (rad/s² or m/s²); default zero. Needs --derivatives.
    #[arg(
        long,
        value_name = "QDD1,...,QDDN",
        allow_hyphen_values = true,
        requires = "derivatives"
    )]
    pub qdd: Option<String>,
    /// Joint forces of the forward-dynamics derivatives (dqdd_star_*, daba_*), n comma-separated
    /// values (N·m or N); default zero. Needs --derivatives.
    #[arg(
        long,
        value_name = "T1,...,TN",
        allow_hyphen_values = true,
        requires = "derivatives"
    )]
    pub tau: Option<String>,
}

/// Flags of `ffsm simulate`.
#[derive(Debug, Args)]
pub struct SimulateArgs {
    /// The robot and payload files.
    #[command(flatten)]
    pub robot: RobotArgs,
    /// Initial joint positions, n comma-separated values (rad or m).
    #[arg(long, value_name = "Q1,...,QN", allow_hyphen_values = true)]
    pub q0: String,
    /// Initial joint rates, n comma-separated values; default zero.
    #[arg(long, value_name = "QD1,...,QDN", allow_hyphen_values = true)]
    pub qd0: Option<String>,
    /// Initial base pose in Σ_I: position then unit quaternion [w,x,y,z]; default the origin, identity.
    #[arg(long, value_name = "X,Y,Z,QW,QX,QY,QZ", allow_hyphen_values = true)]
    pub base_pose: Option<String>,
    /// Torque schedule CSV: header t,tau1,...,taun.
    #[arg(long, value_name = "CSV")]
    pub torques: PathBuf,
    /// Integration step (s), > 0.
    #[arg(long, value_name = "DT", allow_hyphen_values = true)]
    pub dt: String,
    /// Simulated time (s), ≥ 0 and a whole number of steps.
    #[arg(long, value_name = "T", allow_hyphen_values = true)]
    pub duration: String,
    /// Output trajectory CSV (written to a temporary file, then renamed).
    #[arg(long, value_name = "CSV")]
    pub out: PathBuf,
    /// Also write the run as a self-contained 3-D animation page (one HTML file that opens
    /// offline in a browser): the robot, its end-effector path, the applied torques and the base
    /// angular rate over time (docs/getting-started.md).
    #[arg(long, value_name = "HTML")]
    pub animation: Option<PathBuf>,
    /// The end-effector frame traced on the animation page (a link or frame name); only with
    /// --animation.
    #[arg(long, value_name = "FRAME")]
    pub ee: Option<String>,
}

fn main() {
    // `exit()` prints help/version with code 0 and usage errors with code 2.
    let cli = Cli::try_parse().unwrap_or_else(|e| e.exit());
    let result = match cli.command {
        Command::Inspect(a) => inspect::run(&a),
        Command::Simulate(a) => simulate::run(&a),
        Command::Plan(a) => plan::run(&a),
        Command::Capacity(a) => capacity::run(&a),
    };
    match result {
        Ok(()) => {}
        Err(error::CliError::StdoutClosed) => std::process::exit(error::EXIT_STDOUT_CLOSED),
        Err(e) => {
            eprintln!("ffsm: error: {e}");
            std::process::exit(e.exit_code());
        }
    }
}
