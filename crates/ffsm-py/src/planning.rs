//! `ffsm.plan` and `ffsm.capacity`: ffsm-planner's loop of paper Fig. 2 and its payload-capacity search on a scenario file, with the GIL released and an optional progress callback; `plan(..., out=DIR)` writes `ffsm plan`'s report through ffsm-report.

use crate::arrays::from_rows;
use crate::errors::{OrRaise, input};
use ffsm_planner::study::{CapacityOptions, CapacitySearch};
use ffsm_planner::{Problem, Progress};
use ffsm_report::csv::{TorquesLayout, TrajLayout};
use ffsm_report::{ReportInput, summary_json, torques_rows, trajectory_rows, write_report};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use std::path::PathBuf;
use std::time::Instant;

/// The caller's progress callback, called with one dict per event; the first exception it
/// raises is kept (and the callback not called again) and re-raised when the run has ended.
struct Callback {
    f: Option<Py<PyAny>>,
    error: Option<PyErr>,
}

impl Callback {
    fn new(f: Option<Py<PyAny>>) -> Callback {
        Callback { f, error: None }
    }

    /// Calls the callback (re-acquiring the GIL) with the dict `fill` writes.
    fn call(&mut self, fill: impl FnOnce(&Bound<'_, PyDict>) -> PyResult<()>) {
        let (Some(f), None) = (&self.f, &self.error) else {
            return;
        };
        if let Err(e) = Python::attach(|py| {
            let d = PyDict::new(py);
            fill(&d)?;
            f.call1(py, (d,)).map(|_| ())
        }) {
            self.error = Some(e);
        }
    }

    /// A planner progress event: `{"kind": "stage" | "iteration_done", "message": str}` or,
    /// about a hundred times per closed-loop run, `{"kind": "step", "iteration": i, "k": k,
    /// "of": n}`.
    fn plan_event(&mut self, p: Progress) {
        match p {
            Progress::Stage(s) => self.call(|d| {
                d.set_item("kind", "stage")?;
                d.set_item("message", s)
            }),
            Progress::IterationDone(s) => self.call(|d| {
                d.set_item("kind", "iteration_done")?;
                d.set_item("message", s)
            }),
            Progress::Step { iteration, k, of } => {
                if k == 0 || k == of || k % (of / 100).max(1) == 0 {
                    self.call(|d| {
                        d.set_item("kind", "step")?;
                        d.set_item("iteration", iteration)?;
                        d.set_item("k", k)?;
                        d.set_item("of", of)
                    })
                }
            }
        }
    }

    /// The callback's exception, if it raised one.
    fn finish(self) -> PyResult<()> {
        self.error.map_or(Ok(()), Err)
    }
}

/// Loads the scenario with the optional payload mass and uniform torque limit, through the
/// problem's validating builders.
fn problem(
    scenario: &PathBuf,
    payload_mass: Option<f64>,
    torque_limit: Option<f64>,
) -> PyResult<Problem> {
    let mut pb = Problem::from_ron_file(scenario).or_raise()?;
    if let Some(m) = payload_mass {
        pb = pb.with_payload_mass(m).or_raise()?;
    }
    if let Some(l) = torque_limit {
        pb = pb.with_torque_limit(l).or_raise()?;
    }
    Ok(pb)
}

/// The result of `ffsm.plan`.
#[pyclass(frozen, module = "ffsm")]
pub struct PlanResult {
    /// summary.json as a dict.
    #[pyo3(get)]
    summary: Py<PyAny>,
    /// The actual trajectory, the traj.csv layout (`trajectory_columns`).
    #[pyo3(get)]
    trajectory: Py<PyAny>,
    /// The applied torques, the torques.csv layout (`torques_columns`), replayable with
    /// `ffsm.simulate`.
    #[pyo3(get)]
    torques: Py<PyAny>,
    /// The trajectory's column names.
    #[pyo3(get)]
    trajectory_columns: Vec<String>,
    /// The torques' column names.
    #[pyo3(get)]
    torques_columns: Vec<String>,
    /// Whether the returned plan satisfies every constraint.
    #[pyo3(get)]
    feasible: bool,
    /// The report directory when `out` was given, else None.
    #[pyo3(get)]
    report_dir: Option<PathBuf>,
    /// The files written there (names), empty without `out`.
    #[pyo3(get)]
    files: Vec<String>,
}

#[pymethods]
impl PlanResult {
    fn __repr__(&self) -> String {
        format!(
            "PlanResult(feasible={}, report_dir={:?})",
            if self.feasible { "True" } else { "False" },
            self.report_dir
        )
    }
}

/// Runs the planning loop of paper Fig. 2 on the scenario RON file `scenario` (robot and
/// payload paths relative to it), optionally with the payload mass set to `payload_mass` kg
/// (inertia scaled with it) and every joint's torque limit to ±`torque_limit`, like `ffsm
/// plan`. With `out`, writes `ffsm plan`'s report directory there (report.md, summary.json,
/// CSVs, SVGs; staged, then renamed). `progress`, if given, is called with one dict per event
/// (`kind`: "stage", "iteration_done" with `message`; "step" with `iteration`, `k`, `of`). An
/// infeasible plan is returned (`feasible` False), not raised; a scenario that cannot be read or
/// a run that fails raises PlanError.
#[pyfunction]
#[pyo3(signature = (scenario, out=None, payload_mass=None, torque_limit=None, progress=None))]
pub fn plan(
    py: Python<'_>,
    scenario: PathBuf,
    out: Option<PathBuf>,
    payload_mass: Option<f64>,
    torque_limit: Option<f64>,
    progress: Option<Py<PyAny>>,
) -> PyResult<PlanResult> {
    let pb = problem(&scenario, payload_mass, torque_limit)?;
    let mut cb = Callback::new(progress);
    let run = py.detach(|| {
        let t0 = Instant::now();
        let res = ffsm_planner::plan(&pb, &mut |p| cb.plan_event(p)).or_raise()?;
        let mut notes = vec![format!(
            "written by ffsm.plan (Python) on {}; wall time {:.2} s",
            scenario.display(),
            t0.elapsed().as_secs_f64()
        )];
        if let Some(m) = payload_mass {
            notes.push(format!(
                "payload mass set to {m} kg by payload_mass (inertia scaled with it)"
            ));
        }
        if let Some(l) = torque_limit {
            notes.push(format!("torque limits set to ±{l} N·m by torque_limit"));
        }
        let input = ReportInput {
            wall_time_s: t0.elapsed().as_secs_f64(),
            notes,
            ..ReportInput::new(&pb, &res)
        };
        let files = match &out {
            Some(dir) => write_report(dir, &input).or_raise()?,
            None => Vec::new(),
        };
        let summary = summary_json(&input).to_string();
        PyResult::Ok((
            summary,
            trajectory_rows(&res),
            torques_rows(&res),
            res.feasible,
            files,
        ))
    });
    cb.finish()?;
    let (summary, traj, tau, feasible, files) = run?;
    let n = pb.n();
    let (tl, ul) = (TrajLayout::new(n), TorquesLayout::new(n));
    let summary = py.import("json")?.call_method1("loads", (summary,))?;
    Ok(PlanResult {
        summary: summary.unbind(),
        trajectory: from_rows(py, &traj, tl.width()).into_any().unbind(),
        torques: from_rows(py, &tau, 1 + n).into_any().unbind(),
        trajectory_columns: tl.columns(),
        torques_columns: ul.columns(),
        feasible,
        report_dir: out,
        files: files
            .iter()
            .filter_map(|f| f.file_name().map(|s| s.to_string_lossy().into_owned()))
            .collect(),
    })
}

/// The result of `ffsm.capacity`: one search's bracket and how it ended.
#[pyclass(frozen, module = "ffsm")]
pub struct CapacityResult {
    s: CapacitySearch,
}

#[pymethods]
impl CapacityResult {
    /// The uniform torque limit searched with (N·m), or None for the scenario's own limits.
    #[getter]
    fn torque_limit(&self) -> Option<f64> {
        self.s.torque_limit
    }
    /// The largest mass evaluated feasible (kg), None when the range minimum is infeasible.
    #[getter]
    fn capacity(&self) -> Option<f64> {
        self.s.capacity
    }
    /// The smallest mass evaluated infeasible above `capacity` (kg), None when the range
    /// maximum is feasible.
    #[getter]
    fn infeasible_at(&self) -> Option<f64> {
        self.s.infeasible_at
    }
    /// "bracketed", "at_least_range_max" or "below_range_min" (as `ffsm capacity` prints).
    #[getter]
    fn status(&self) -> &'static str {
        self.s.status.label()
    }
    /// Number of planning runs.
    #[getter]
    fn evaluations(&self) -> usize {
        self.s.evaluations
    }
    /// Number of k-section rounds.
    #[getter]
    fn rounds(&self) -> usize {
        self.s.rounds
    }
    /// Rounds that saw a feasible mass above an infeasible one.
    #[getter]
    fn non_monotone_rounds(&self) -> usize {
        self.s.non_monotone_rounds
    }
    /// The constraints violated at `infeasible_at`, e.g. "joint torque (upper limit) [4]".
    #[getter]
    fn limiting(&self) -> Vec<String> {
        self.s.limiting.clone()
    }
    /// Planning runs that failed outright (counted infeasible): (mass, reason).
    #[getter]
    fn failures(&self) -> Vec<(f64, String)> {
        self.s.failures.clone()
    }
    fn __repr__(&self) -> String {
        format!(
            "CapacityResult(capacity={:?}, infeasible_at={:?}, status={:?}, evaluations={})",
            self.s.capacity,
            self.s.infeasible_at,
            self.s.status.label(),
            self.s.evaluations
        )
    }
}

/// The largest payload mass (inertia ∝ mass at fixed geometry) in `mass_range` = (lo, hi) kg
/// for which the planning loop returns a feasible plan, by `ffsm capacity`'s k-section:
/// `points` masses per round planned in parallel (default: the available cores, at least 2)
/// until the bracket is at most `tol` kg wide (default 1 % of the range); with `torque_limit`,
/// every joint limited to ±that. `progress`, if given, is called with
/// `{"kind": "round", "round": r, "of": n, "lo": kg, "hi": kg}` before each round and at the end.
#[pyfunction]
#[pyo3(signature = (scenario, mass_range, tol=None, points=None, torque_limit=None, progress=None))]
pub fn capacity(
    py: Python<'_>,
    scenario: PathBuf,
    mass_range: (f64, f64),
    tol: Option<f64>,
    points: Option<usize>,
    torque_limit: Option<f64>,
    progress: Option<Py<PyAny>>,
) -> PyResult<CapacityResult> {
    let pb = problem(&scenario, None, None)?;
    let points = points
        .unwrap_or_else(|| std::thread::available_parallelism().map_or(2, |n| n.get().max(2)));
    if points == 0 {
        return Err(input("points: must be at least 1"));
    }
    let opts = CapacityOptions {
        range: mass_range,
        tol: tol.unwrap_or((mass_range.1 - mass_range.0) / 100.0),
        points,
        torque_limit,
    };
    let mut cb = Callback::new(progress);
    let s = py.detach(|| {
        ffsm_planner::study::capacity(&pb, &opts, &mut |round, of, lo, hi| {
            cb.call(|d| {
                d.set_item("kind", "round")?;
                d.set_item("round", round)?;
                d.set_item("of", of)?;
                d.set_item("lo", lo)?;
                d.set_item("hi", hi)
            })
        })
    });
    cb.finish()?;
    Ok(CapacityResult { s: s.or_raise()? })
}
