//! The crate's one error type, [`PlannerError`]: scenario files (with file, line/column or field), model loading, dynamics, controllers, and non-finite values met during a run.

use std::path::PathBuf;
use thiserror::Error;

/// Everything that can go wrong in scenario loading, desired-motion generation, the closed loop
/// and the planning loop.
#[derive(Debug, Error)]
pub enum PlannerError {
    /// A scenario file could not be read.
    #[error("scenario `{}`: cannot read: {error}", file.display())]
    Io {
        /// The file.
        file: PathBuf,
        /// The OS error.
        error: std::io::Error,
    },
    /// The RON text does not parse or does not fit the schema (unknown field, wrong type, ...).
    #[error("scenario `{}`:{line}:{column}: {message}", file.display())]
    Parse {
        /// The file (or label).
        file: PathBuf,
        /// 1-based line of the error (ron's span start).
        line: usize,
        /// 1-based column.
        column: usize,
        /// ron's message.
        message: String,
    },
    /// A field parses but its value is invalid (wrong length, negative tolerance, ...).
    #[error("scenario `{}`: field `{field}`: {reason}", file.display())]
    Field {
        /// The file (or label).
        file: PathBuf,
        /// Dotted path of the field, e.g. `constraints.u_max`.
        field: String,
        /// What is wrong.
        reason: String,
    },
    /// The robot or payload referenced by a scenario failed to load.
    #[error("scenario `{}`: {source}", file.display())]
    Model {
        /// The scenario file.
        file: PathBuf,
        /// The loader's error (names the URDF / payload file).
        #[source]
        source: Box<ffsm_dynamics::ModelError>,
    },
    /// A dynamics algorithm failed.
    #[error("dynamics failed{} while {context}: {source}", time_suffix(*time))]
    Dynamics {
        /// What was being computed.
        context: &'static str,
        /// Simulation time, when known.
        time: Option<f64>,
        /// The error.
        #[source]
        source: ffsm_dynamics::DynamicsError,
    },
    /// The SDRE controller failed.
    #[error("SDRE controller failed{} while {context}: {source}", time_suffix(*time))]
    Sdre {
        /// What was being computed.
        context: &'static str,
        /// Simulation time, when known.
        time: Option<f64>,
        /// The error.
        #[source]
        source: Box<ffsm_sdre::SdreError>,
    },
    /// The closed loop ran away ([`crate::closed_loop::DIVERGENCE_RATE_FACTOR`]): stopped at
    /// step `step` before any solver failed, with the state and what grew.
    #[error(
        "the closed loop diverged at step {step} (t = {time} s): {what}; state X = [q; q̇] = [{}]. Likely causes: a gain too fast for the control period dt (lower Q or raise R, or a smaller dt), or weights so loose that the run leaves the desired path (raise Q / lower R)",
        fmt_state(state)
    )]
    Diverged {
        /// Grid step k of the run.
        step: usize,
        /// Simulation time t_k (s).
        time: f64,
        /// What exceeded its bound, with the values.
        what: String,
        /// The actual state X = [q; q̇] (rad, rad/s).
        state: Vec<f64>,
    },
    /// The trajectory the total-torque SDRE law plans on its frozen models departs so far from
    /// the desired path that no run could realize it (checked before the run).
    #[error(
        "the SDRE weights are too loose for the planned trajectory: at t = {time} s of the plan, {what}. The total-torque law trades tracking for torque on models linearized at the desired path, and this far from it the plan is not one the true system follows: raise Q or lower R (the paper's weights have Q/R = 1e10)"
    )]
    WeightsTooLoose {
        /// Time along the plan (s).
        time: f64,
        /// What exceeded its bound, with the values.
        what: String,
    },
    /// The SDRE gain (a CARE at the current state, or its Taylor series) failed during a
    /// closed-loop run: names the step, the time and the state at which it happened.
    #[error(
        "SDRE controller failed at step {step} (t = {time} s) while {context}, at the state X = [q; q̇] = [{}]: {source}",
        fmt_state(state)
    )]
    SdreAtState {
        /// What was being computed.
        context: &'static str,
        /// Grid step k of the run.
        step: usize,
        /// Simulation time t_k (s).
        time: f64,
        /// The actual state X = [q; q̇] (rad, rad/s) the gain was evaluated at.
        state: Vec<f64>,
        /// The error.
        #[source]
        source: Box<ffsm_sdre::SdreError>,
    },
    /// A NaN or infinity appeared in a quantity of the run.
    #[error("{quantity}[{index}] is not finite ({value}) at t = {time} s")]
    NonFinite {
        /// Which quantity (e.g. "control torque", "actual state q").
        quantity: &'static str,
        /// Index of the first bad entry.
        index: usize,
        /// Its value.
        value: f64,
        /// Simulation time (s).
        time: f64,
    },
    /// Inverse kinematics of a task-space path did not converge.
    #[error("inverse kinematics failed at t = {time} s: {reason}")]
    Ik {
        /// Time along the path (s).
        time: f64,
        /// What went wrong.
        reason: String,
    },
    /// The conic solver of the optimal re-planner refused a subproblem (its data or settings).
    #[error("conic solver failed while {context}: {reason}")]
    Solver {
        /// What was being solved.
        context: &'static str,
        /// The solver's message.
        reason: String,
    },
    /// A closed-loop run of the planning loop failed: names the scenario and the iteration
    /// around the run's own error (which names the time, the state and the likely cause).
    #[error("scenario `{}`, planning iteration {iteration}: {source}", file.display())]
    InRun {
        /// The scenario file (or label).
        file: PathBuf,
        /// 1-based iteration of the Fig. 2 loop.
        iteration: usize,
        /// The run's error.
        #[source]
        source: Box<PlannerError>,
    },
    /// An argument given to a library function is invalid (dimensions, empty series, ...).
    #[error("invalid argument `{name}`: {reason}")]
    InvalidArgument {
        /// The argument.
        name: &'static str,
        /// Why.
        reason: String,
    },
}

fn fmt_state(x: &[f64]) -> String {
    x.iter()
        .map(|v| format!("{v:.6e}"))
        .collect::<Vec<_>>()
        .join(", ")
}

fn time_suffix(t: Option<f64>) -> String {
    t.map(|t| format!(" at t = {t} s")).unwrap_or_default()
}

impl PlannerError {
    /// The error itself, or the run's error inside [`PlannerError::InRun`].
    pub fn innermost(&self) -> &PlannerError {
        match self {
            PlannerError::InRun { source, .. } => source.innermost(),
            e => e,
        }
    }

    /// Wraps a dynamics error with context and time.
    pub(crate) fn dynamics(
        context: &'static str,
        time: Option<f64>,
    ) -> impl FnOnce(ffsm_dynamics::DynamicsError) -> PlannerError {
        move |source| PlannerError::Dynamics {
            context,
            time,
            source,
        }
    }

    /// Wraps an SDRE error with context and time.
    pub(crate) fn sdre(
        context: &'static str,
        time: Option<f64>,
    ) -> impl FnOnce(ffsm_sdre::SdreError) -> PlannerError {
        move |source| PlannerError::Sdre {
            context,
            time,
            source: Box::new(source),
        }
    }
}

/// Returns a [`PlannerError::NonFinite`] for the first non-finite entry of `v`, if any.
pub(crate) fn check_finite(
    quantity: &'static str,
    v: &[f64],
    time: f64,
) -> Result<(), PlannerError> {
    match v.iter().position(|x| !x.is_finite()) {
        Some(index) => Err(PlannerError::NonFinite {
            quantity,
            index,
            value: v[index],
            time,
        }),
        None => Ok(()),
    }
}
