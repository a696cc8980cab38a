//! The CLI's error type: what went wrong, where (flag, file, line, field), and the process exit code for it.

use std::path::PathBuf;
use thiserror::Error;

/// Exit code for a command-line usage error (bad flag, bad flag value, wrong count).
pub const EXIT_USAGE: i32 = 2;
/// Exit code for an unreadable or malformed input file (robot, payload, torques).
pub const EXIT_INPUT: i32 = 3;
/// Exit code for a numerical failure (non-finite result, singular matrix, dynamics error).
pub const EXIT_NUMERIC: i32 = 4;
/// Exit code for a failure writing an output file.
pub const EXIT_OUTPUT: i32 = 5;
/// Exit code when standard output is closed by its reader before the command has printed
/// everything (e.g. `ffsm inspect ... | head -c 200`): the reader chose to stop, so this is
/// success; files written before stay in place.
pub const EXIT_STDOUT_CLOSED: i32 = 0;
/// Exit code of `ffsm plan` when planning finished (outputs written) but the returned plan
/// violates a constraint.
pub const EXIT_INFEASIBLE: i32 = 6;

/// Every error the `ffsm` binary reports; [`CliError::exit_code`] maps it to the documented exit code.
#[derive(Debug, Error)]
pub enum CliError {
    /// A comma-separated flag value has an entry that is not a finite number.
    #[error("{flag}: value {index} ({value:?}) is not a finite number{reason}")]
    BadNumber {
        /// The flag, e.g. `--q`.
        flag: String,
        /// 1-based position in the list.
        index: usize,
        /// The offending text.
        value: String,
        /// Extra detail (empty or starting with `: `).
        reason: String,
    },
    /// A comma-separated flag value has the wrong number of entries.
    #[error("{flag}: expected {expected} comma-separated values, got {got}")]
    WrongCount {
        /// The flag, e.g. `--q`.
        flag: String,
        /// The number required (for `--q`: the robot's joint count).
        expected: usize,
        /// The number given.
        got: usize,
    },
    /// A flag value is well formed but not acceptable (unknown frame, bad quaternion, non-positive dt, ...).
    #[error("{flag}: {message}")]
    BadValue {
        /// The flag, e.g. `--ee`.
        flag: String,
        /// What is wrong with it.
        message: String,
    },
    /// An input file could not be read.
    #[error("{path}: cannot read: {source}")]
    Read {
        /// The file.
        path: PathBuf,
        /// The OS error.
        source: std::io::Error,
    },
    /// The robot model (URDF and payload) could not be loaded; the loader's message names the file.
    #[error("{message}")]
    Model {
        /// The robot or payload file.
        path: PathBuf,
        /// The loader's message.
        message: String,
    },
    /// A CSV input file is malformed.
    #[error("{path}:{line}: {field}: {message}")]
    Csv {
        /// The file.
        path: PathBuf,
        /// 1-based line number.
        line: usize,
        /// The column name (or `header`).
        field: String,
        /// What is wrong.
        message: String,
    },
    /// The dynamics library reported a failure, or a computed value was not finite.
    #[error("numerical failure{context}: {message}")]
    Numeric {
        /// Where (e.g. ` at t = 1.25 s`), possibly empty.
        context: String,
        /// The library's message.
        message: String,
    },
    /// A scenario file failed to load (read, RON syntax with line:column, a field's value with
    /// the field's dotted name, robot/payload), or planning failed numerically.
    #[error("{0}")]
    Scenario(#[from] ffsm_planner::PlannerError),
    /// The report could not be written.
    #[error("{0}")]
    Report(#[from] ffsm_report::ReportError),
    /// Planning finished and its outputs were written, but the plan violates a constraint.
    #[error("{0}")]
    Infeasible(String),
    /// An output file could not be written.
    #[error("{path}: cannot write: {source}")]
    Write {
        /// The file.
        path: PathBuf,
        /// The OS error.
        source: std::io::Error,
    },
    /// Standard output was closed by its reader (`EPIPE`, e.g. `ffsm ... | head`): not a
    /// failure; the command stops and `ffsm` exits quietly with [`EXIT_STDOUT_CLOSED`].
    #[error("standard output closed by its reader")]
    StdoutClosed,
}

impl CliError {
    /// The documented process exit code: 2 usage, 3 input file, 4 numerical, 5 output,
    /// 6 infeasible plan, 0 for a standard output closed by its reader.
    pub fn exit_code(&self) -> i32 {
        use ffsm_planner::PlannerError as P;
        match self {
            CliError::Scenario(
                P::Io { .. } | P::Parse { .. } | P::Field { .. } | P::Model { .. },
            ) => EXIT_INPUT,
            CliError::Scenario(_) => EXIT_NUMERIC,
            CliError::Report(ffsm_report::ReportError::Animation(
                ffsm_report::animation::AnimationError::Mesh { .. },
            )) => EXIT_INPUT,
            CliError::Report(_) => EXIT_OUTPUT,
            CliError::Infeasible(_) => EXIT_INFEASIBLE,
            CliError::BadNumber { .. }
            | CliError::WrongCount { .. }
            | CliError::BadValue { .. } => EXIT_USAGE,
            CliError::Read { .. } | CliError::Model { .. } | CliError::Csv { .. } => EXIT_INPUT,
            CliError::Numeric { .. } => EXIT_NUMERIC,
            CliError::Write { .. } => EXIT_OUTPUT,
            CliError::StdoutClosed => EXIT_STDOUT_CLOSED,
        }
    }
}
