//! The Rust side of the binding-overhead measurement (`crates/ffsm-py/bench/overhead.py`): the time of the Rust call that `Model.free_floating_terms` wraps, on the model's own workspace.

use crate::arrays::{vector, vector_or_zeros};
use crate::errors::{OrRaise, input};
use crate::model::Model;
use ffsm_dynamics::free_floating_terms;
use ffsm_spatial::Transform;
use pyo3::prelude::*;
use std::hint::black_box;
use std::time::Instant;

/// Seconds per call of `ffsm_dynamics::free_floating_terms` at (q, qd, base at the origin,
/// frame `ee`), the mean of `calls` calls made from Rust with the GIL released.
#[pyfunction]
#[pyo3(name = "_rust_free_floating_terms_time", signature = (model, q, qd=None, ee="ee", calls=10000))]
pub fn rust_free_floating_terms_time(
    py: Python<'_>,
    model: &Model,
    q: &Bound<'_, PyAny>,
    qd: Option<&Bound<'_, PyAny>>,
    ee: &str,
    calls: usize,
) -> PyResult<f64> {
    let n = model.model.nq();
    let (q, qd) = (vector(q, "q", n)?, vector_or_zeros(qd, "qd", n)?);
    let ee = model.frame(ee)?;
    if calls == 0 {
        return Err(input("calls: must be at least 1"));
    }
    let base = Transform::identity();
    let mut guard = model.data();
    let data: &mut ffsm_dynamics::Data = &mut guard;
    py.detach(|| {
        let t0 = Instant::now();
        for _ in 0..calls {
            free_floating_terms(&model.model, data, &base, black_box(&q), &qd, ee)?;
            black_box(&data.ff);
        }
        Ok::<f64, ffsm_dynamics::DynamicsError>(t0.elapsed().as_secs_f64() / calls as f64)
    })
    .or_raise()
}
