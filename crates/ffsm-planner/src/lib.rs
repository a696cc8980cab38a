//! Constrained motion planning for a free-floating space manipulator carrying a heavy payload: scenarios (RON), desired motions (joint polynomials, task-space paths through IK on J_float), the closed loop (truth: full free-floating simulator; controller: SDRE or a computed-torque baseline), constraint checks and weight adaptation (paper eq. 28-30) inside the loop of Fig. 2, and metrics (eq. 9, 31).
//!
//! Layers, each importing only the ones before it: [`file`] (the RON format as written) →
//! [`problem`] (built once, validated, SI units, immutable; builders for variations) → the
//! motion ([`trajectory`], [`ik`], [`desired`], [`replan`], [`scp`]) → the closed loop ([`controller`],
//! [`closed_loop`], [`constraints`], [`adapt`], [`plan`]) → [`study`] (payload capacity,
//! trade-off and ablation runs in parallel).
//!
//! Entry points: [`Problem::from_ron_file`] then [`plan`]; the pieces ([`DesiredMotion`],
//! [`run_closed_loop`], [`check`](constraints::check), [`adapt`](adapt::adapt)) are public for
//! tests and other drivers.
//!
//! The crate used alone: load a scenario (robot and payload paths relative to it), run the
//! loop, read the returned plan; the applied torques respect the scenario's limits when the
//! plan is feasible:
//!
//! ```
//! use ffsm_planner::{Problem, plan};
//!
//! let file = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data/planar2.ron");
//! let pb = Problem::from_ron_file(file)?;
//! let res = plan(&pb, &mut |_progress| {})?;
//! let m = &res.best_iteration().metrics;
//! assert!(res.feasible);
//! assert!(m.max_ee_position_error <= pb.limits().ee_position_tol);
//! let u_max = pb.limits().u_max.iter().cloned().fold(f64::INFINITY, f64::min);
//! assert!(m.max_torque_actual <= u_max);
//! # Ok::<(), ffsm_planner::PlannerError>(())
//! ```

pub mod adapt;
pub mod closed_loop;
pub mod constraints;
pub mod controller;
pub mod desired;
mod error;
pub mod file;
pub mod ik;
pub mod metrics;
pub mod plan;
pub mod problem;
pub mod replan;
pub mod scp;
pub mod study;
pub mod trajectory;
pub mod weights;

pub use closed_loop::{
    LoopOptions, RunRecord, metrics as run_metrics, metrics_against, run_closed_loop,
    run_closed_loop_with_truth,
};
pub use constraints::{ConstraintCheck, ConstraintKind, ConstraintReport};
pub use controller::{
    ComputedTorquePd, Controller, ControllerInfo, OpenLoopFeedForward, PreparedSdreCache,
    SdreController, from_spec, from_spec_shared,
};
pub use desired::DesiredMotion;
pub use error::PlannerError;
pub use file::ScenarioFile;
pub use metrics::RunMetrics;
pub use plan::{
    IkSummary, IterationSummary, Motions, PlanResult, Progress, desired_motion, plan,
    plan_prepared, plan_with, prepare_motions, replanned_motion,
};
pub use problem::{Grid, JointInfo, Limits, Motion, Problem, TruthModel, WeightSettings};
pub use trajectory::{JointTrajectory, PolynomialMove, SampledTrajectory};
pub use weights::PlanWeights;
