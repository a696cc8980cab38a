//! `ffsm.simulate`: `ffsm simulate`'s open-loop run of the full free-floating dynamics under a torque schedule, returned as an array in the `traj.csv` layout.

use crate::arrays::{from_rows, rows, vector, vector_or_zeros};
use crate::errors::{OrRaise, input};
use crate::model::{Model, base_pose};
use ffsm_dynamics::{DynamicsError, FloatingState, Simulator};
use ffsm_report::csv::{TorqueSchedule, TrajLayout, TrajRow};
use numpy::PyArray2;
use pyo3::prelude::*;

/// The `traj.csv` columns for `n` joints: t, px..pz, qw..qz, q1..qn, vx..wz, qd1..qdn,
/// p_x..p_z, L_x..L_z.
#[pyfunction]
pub fn traj_columns(n: usize) -> Vec<String> {
    TrajLayout::new(n).columns()
}

/// Simulates the full free-floating dynamics open loop from joint positions `q0`, rates `qd0`
/// (default zero) and base pose `base_pose` (default the origin; the base at rest with zero
/// total momentum), for `duration` seconds (a whole number of steps of `dt`) under `torques`:
/// rows [t, tau1..taun] (the torques.csv layout, the first row at t = 0, times increasing),
/// each held from its t to the next row's. Returns one row per step (the initial state first)
/// in the traj.csv layout (`traj_columns(n)`), the same numbers `ffsm simulate` writes.
#[pyfunction]
#[pyo3(signature = (model, q0, torques, dt, duration, qd0=None, base_pose=None))]
#[allow(clippy::too_many_arguments)]
pub fn simulate<'py>(
    py: Python<'py>,
    model: &Model,
    q0: &Bound<'py, PyAny>,
    torques: &Bound<'py, PyAny>,
    dt: f64,
    duration: f64,
    qd0: Option<&Bound<'py, PyAny>>,
    base_pose: Option<&Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let m = &model.model;
    let n = m.nq();
    let q0 = vector(q0, "q0", n)?;
    let qd0 = vector_or_zeros(qd0, "qd0", n)?;
    let base = self::base_pose(base_pose, "base_pose")?;
    let schedule = TorqueSchedule::from_rows(&rows(torques, "torques", Some(1 + n))?, n)
        .map_err(|(k, why)| input(format!("torques row {k}: {why}")))?;
    let steps = Simulator::step_count(dt, duration).or_raise()?;
    let mut state =
        FloatingState::zero_momentum(m, &mut model.data(), &base, &q0, &qd0).or_raise()?;
    let layout = TrajLayout::new(n);
    let out = py.detach(|| {
        let mut sim = Simulator::new(m);
        let mut out: Vec<Vec<f64>> = Vec::with_capacity(steps + 1);
        sim.run_open_loop(
            m,
            &mut state,
            dt,
            steps,
            |t| schedule.at(t),
            |t, s, h| {
                let row = TrajRow::of_state(t, s, h);
                out.push(row.values().collect());
                Ok::<(), String>(())
            },
            |t, e| match e {
                DynamicsError::NonFinite { .. } => e.to_string(),
                e => format!("{e} at t = {t} s"),
            },
        )
        .map(|()| out)
    });
    let out = out.map_err(crate::errors::DynamicsError::new_err)?;
    Ok(from_rows(py, &out, layout.width()))
}
