//! The Python exceptions: one class per crate error enum under the common base `ffsm.FfsmError`, each carrying the Rust error's message.

use pyo3::create_exception;
use pyo3::exceptions::PyException;
use pyo3::prelude::*;

create_exception!(
    ffsm,
    FfsmError,
    PyException,
    "Base class of every error the ffsm module raises; str(e) is the Rust error's message."
);
create_exception!(
    ffsm,
    InputError,
    FfsmError,
    "An argument refused by the bindings before any computation: not an array of numbers, a \
     wrong shape, an unknown frame, a base pose whose quaternion is not unit length."
);
create_exception!(
    ffsm,
    ModelError,
    FfsmError,
    "ffsm_dynamics::ModelError: a URDF or payload RON that cannot be read or is invalid \
     (the message names the file and the element)."
);
create_exception!(
    ffsm,
    DynamicsError,
    FfsmError,
    "ffsm_dynamics::DynamicsError: an algorithm refused its input (NaN or infinite entries, a \
     bad time step) or met a non-positive-definite inertia."
);
create_exception!(
    ffsm,
    RiccatiError,
    FfsmError,
    "ffsm_riccati::RiccatiError: a CARE, Lyapunov or Sylvester solve failed (shapes, \
     non-finite entries, no stabilizing solution, ...)."
);
create_exception!(
    ffsm,
    PlanError,
    FfsmError,
    "ffsm_planner::PlannerError: a scenario that cannot be read or validated, or a planning \
     or capacity run that failed."
);
create_exception!(
    ffsm,
    ReportError,
    FfsmError,
    "ffsm_report::ReportError: the report directory could not be written."
);

/// Adds the exception classes to the module.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add("FfsmError", py.get_type::<FfsmError>())?;
    m.add("InputError", py.get_type::<InputError>())?;
    m.add("ModelError", py.get_type::<ModelError>())?;
    m.add("DynamicsError", py.get_type::<DynamicsError>())?;
    m.add("RiccatiError", py.get_type::<RiccatiError>())?;
    m.add("PlanError", py.get_type::<PlanError>())?;
    m.add("ReportError", py.get_type::<ReportError>())?;
    Ok(())
}

/// A Rust error turned into its Python exception.
pub trait Raise {
    /// The exception carrying this error's message.
    fn raise(self) -> PyErr;
}

impl Raise for ffsm_dynamics::ModelError {
    fn raise(self) -> PyErr {
        ModelError::new_err(self.to_string())
    }
}

impl Raise for ffsm_dynamics::DynamicsError {
    fn raise(self) -> PyErr {
        DynamicsError::new_err(self.to_string())
    }
}

impl Raise for ffsm_riccati::RiccatiError {
    fn raise(self) -> PyErr {
        RiccatiError::new_err(self.to_string())
    }
}

impl Raise for ffsm_planner::PlannerError {
    fn raise(self) -> PyErr {
        PlanError::new_err(self.to_string())
    }
}

impl Raise for ffsm_report::ReportError {
    fn raise(self) -> PyErr {
        ReportError::new_err(self.to_string())
    }
}

/// `?` for the crates' results: their error as its Python exception.
pub trait OrRaise<T> {
    /// The value, or the error as its Python exception.
    fn or_raise(self) -> PyResult<T>;
}

impl<T, E: Raise> OrRaise<T> for Result<T, E> {
    fn or_raise(self) -> PyResult<T> {
        self.map_err(Raise::raise)
    }
}

/// An [`InputError`] with `message`.
pub fn input(message: impl Into<String>) -> PyErr {
    InputError::new_err(message.into())
}
