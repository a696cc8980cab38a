//! Python bindings of ffsm, the module `ffsm`: models from URDF + payload RON, the free-floating terms and their derivatives, CARE / Lyapunov, open-loop simulation, planning and payload capacity, numpy float64 arrays in and out (docs/python.md).
//!
//! A thin layer over the crates' public APIs: every number is computed by ffsm-dynamics,
//! ffsm-riccati, ffsm-planner or ffsm-report exactly as the `ffsm` CLI computes it; this crate
//! only converts arrays, maps each crate's error enum to a Python exception (`errors`) and
//! releases the GIL around the long runs. Built by maturin (`pip install ./crates/ffsm-py`).

mod arrays;
mod bench;
mod errors;
mod model;
mod planning;
mod riccati;
mod simulate;

use pyo3::prelude::*;

/// The module `ffsm`.
#[pymodule]
#[pyo3(name = "ffsm")]
fn ffsm_module(m: &Bound<'_, PyModule>) -> PyResult<()> {
    errors::register(m)?;
    m.add_class::<model::Model>()?;
    m.add_class::<model::FreeFloatingTerms>()?;
    m.add_class::<riccati::CareResult>()?;
    m.add_class::<planning::PlanResult>()?;
    m.add_class::<planning::CapacityResult>()?;
    m.add_function(wrap_pyfunction!(riccati::care, m)?)?;
    m.add_function(wrap_pyfunction!(riccati::lyapunov, m)?)?;
    m.add_function(wrap_pyfunction!(simulate::simulate, m)?)?;
    m.add_function(wrap_pyfunction!(simulate::traj_columns, m)?)?;
    m.add_function(wrap_pyfunction!(planning::plan, m)?)?;
    m.add_function(wrap_pyfunction!(planning::capacity, m)?)?;
    m.add_function(wrap_pyfunction!(bench::rust_free_floating_terms_time, m)?)?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
