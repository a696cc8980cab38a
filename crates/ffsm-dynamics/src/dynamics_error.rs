//! The error type of the dynamics algorithms, the test model builder and the simulators (`DynamicsError`; loading errors are `ModelError`).

use thiserror::Error;

/// Everything that can go wrong when a dynamics algorithm is given bad input.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum DynamicsError {
    /// A slice or vector has the wrong length.
    #[error("{what} has length {got}, expected {expected}")]
    DimensionMismatch {
        /// Which argument (e.g. "q", "qd", "tau").
        what: &'static str,
        /// The length required by the model.
        expected: usize,
        /// The length given.
        got: usize,
    },
    /// A `Data` workspace was used with a model it was not built for.
    #[error("Data was built for a model with {data_bodies} bodies, the model has {model_bodies}")]
    DataModelMismatch {
        /// Bodies of the model `Data::new` saw.
        data_bodies: usize,
        /// Bodies of the model passed now.
        model_bodies: usize,
    },
    /// An input or state contains NaN or infinity.
    #[error("{what} is not finite (entry {index}){}", time.map(|t| format!(" at t = {t} s")).unwrap_or_default())]
    NonFinite {
        /// Which quantity (e.g. "q", "base_pose", "state.qd").
        what: &'static str,
        /// Index of the first bad entry.
        index: usize,
        /// Simulation time, when known.
        time: Option<f64>,
    },
    /// A frame index is out of range.
    #[error("frame index {index} out of range (the model has {count} frames)")]
    FrameOutOfRange {
        /// The index given.
        index: usize,
        /// Number of frames in the model.
        count: usize,
    },
    /// A body index is out of range.
    #[error("body index {index} out of range (the model has {count} bodies)")]
    BodyOutOfRange {
        /// The index given.
        index: usize,
        /// Number of bodies in the model.
        count: usize,
    },
    /// An inertia that must be positive definite is not (massless subtree, zero joint inertia, ...).
    #[error("{what} is not positive definite (body {body})")]
    NotPositiveDefinite {
        /// Which matrix (e.g. "H_b", "articulated inertia of joint", "H*").
        what: &'static str,
        /// The body where it was detected (0 = base / whole system).
        body: usize,
    },
    /// The model given to the builder is not a valid tree.
    #[error("invalid model: body {body} ({name}): {reason}")]
    InvalidModel {
        /// Index of the offending body.
        body: usize,
        /// Its name.
        name: String,
        /// What is wrong.
        reason: String,
    },
    /// A non-positive or non-finite time step.
    #[error("time step {dt} must be positive and finite")]
    BadTimeStep {
        /// The step given.
        dt: f64,
    },
    /// A simulated duration that is negative, not finite, or not a whole number of steps.
    #[error(
        "duration {duration} s must be >= 0 and a whole number of steps of {dt} s (at most 1e9)"
    )]
    BadDuration {
        /// The duration given (s).
        duration: f64,
        /// The step (s).
        dt: f64,
    },
}
