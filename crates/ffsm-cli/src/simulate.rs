//! `ffsm simulate`: open-loop full free-floating simulation under a piecewise-constant torque schedule, written as `traj.csv` (and, with `--animation`, as ffsm-report's animation page).

use crate::error::CliError;
use crate::output::write_atomic;
use crate::parse::{parse_base_pose, parse_list, read_torques};
use crate::{SimulateArgs, model_io};
use ffsm_dynamics::{Data, DynamicsError, FloatingState, Model, Simulator};
use ffsm_report::animation::{AnimationInput, Panel, animation_html};
use ffsm_report::csv::{Precision, TrajLayout, TrajRow};
use ffsm_spatial::Transform;

fn parse_scalar(flag: &str, text: &str) -> Result<f64, CliError> {
    Ok(parse_list(flag, text, 1)?[0])
}

/// Runs `ffsm simulate`: integrates from the initial state and writes every step to `--out`.
pub fn run(a: &SimulateArgs) -> Result<(), CliError> {
    let model = model_io::load(&a.robot)?;
    let n = model.nq();
    let q0 = parse_list("--q0", &a.q0, n)?;
    let qd0 = match &a.qd0 {
        Some(s) => parse_list("--qd0", s, n)?,
        None => vec![0.0; n],
    };
    let base = match &a.base_pose {
        Some(s) => parse_base_pose("--base-pose", s)?,
        None => Transform::identity(),
    };
    let dt = parse_scalar("--dt", &a.dt)?;
    let duration = parse_scalar("--duration", &a.duration)?;
    let steps = Simulator::step_count(dt, duration).map_err(|e| match e {
        DynamicsError::BadTimeStep { dt } => CliError::BadValue {
            flag: "--dt".into(),
            message: format!("must be > 0, got {dt}"),
        },
        e => CliError::BadValue {
            flag: "--duration".into(),
            message: e.to_string(),
        },
    })?;
    let ee = match (&a.animation, &a.ee) {
        (None, Some(_)) => {
            return Err(CliError::BadValue {
                flag: "--ee".into(),
                message: "only meaningful with --animation".into(),
            });
        }
        (None, None) => None,
        (Some(_), Some(name)) => Some(model_io::frame_index(&model, "--ee", name)?),
        (Some(_), None) => Some(model_io::default_ee(&model, "--ee")?.0),
    };
    let schedule = read_torques(&a.torques, n)?;
    // Kept for the animation page only.
    let mut run = ee.map(|_| Run::default());
    let mut data = Data::new(&model);
    let mut state = FloatingState::zero_momentum(&model, &mut data, &base, &q0, &qd0)
        .map_err(|e| numeric(0.0, &e))?;
    let mut sim = Simulator::new(&model);
    let layout = TrajLayout::new(n);
    let start = state.base_pose();
    let (mut rows, mut momentum_max) = (0usize, 0.0f64);
    write_atomic(&a.out, |w| {
        let werr = |source| CliError::Write {
            path: a.out.clone(),
            source,
        };
        writeln!(w, "{}", layout.header()).map_err(werr)?;
        let mut line = String::new();
        rows = 0;
        sim.run_open_loop(
            &model,
            &mut state,
            dt,
            steps,
            |t| schedule.at(t),
            |t, s, h| {
                rows += 1;
                momentum_max = momentum_max.max(h.to_vector().norm());
                if let Some(r) = run.as_mut() {
                    r.push(t, s, schedule.at(t));
                }
                let row = TrajRow::of_state(t, s, h);
                line.clear();
                layout.push_row(&mut line, &row, Precision::Shortest);
                w.write_all(line.as_bytes()).map_err(werr)
            },
            |t, e| numeric(t, &e),
        )
    })?;
    if let (Some(path), Some(ee), Some(run)) = (&a.animation, ee, run) {
        write_animation(path, a, &model, ee, &run)?;
    }
    // one line of what happened: rows, how far the base went, how well momentum was kept
    let end = state.base_pose();
    let turn = ffsm_spatial::so3::log(&(end.rot * start.rot.transpose())).norm();
    crate::output::outln!(
        "wrote {rows} rows ({steps} steps of {dt} s) to {}; base drift {:.6e} m, base rotation {:.6e} deg; max |momentum [p; L]| {:.3e} (zero-momentum start)",
        a.out.display(),
        (end.trans - start.trans).norm(),
        turn.to_degrees(),
        momentum_max
    )?;
    Ok(())
}

/// The samples of a simulation the animation page shows.
#[derive(Default)]
struct Run {
    t: Vec<f64>,
    states: Vec<FloatingState>,
    tau: Vec<Vec<f64>>,
    base_rate_deg_s: Vec<Vec<f64>>,
}

impl Run {
    fn push(&mut self, t: f64, s: &FloatingState, tau: &[f64]) {
        self.t.push(t);
        self.states.push(s.clone());
        self.tau.push(tau.to_vec());
        // The base angular velocity in base axes, as the plan report's panel.
        let w = s
            .base_orientation
            .inverse_transform_vector(&s.base_twist.ang);
        self.base_rate_deg_s
            .push(w.iter().map(|x| x.to_degrees()).collect());
    }
}

/// Writes the animation page of `run` to `path` (a temporary name, then renamed).
fn write_animation(
    path: &std::path::Path,
    a: &SimulateArgs,
    model: &Model,
    ee: usize,
    run: &Run,
) -> Result<(), CliError> {
    let n = model.nq();
    let input = AnimationInput {
        title: format!("ffsm simulate: {}", model.name()),
        model,
        mesh_dir: a.robot.robot.parent(),
        ee_frame: ee,
        t: &run.t,
        states: &run.states,
        desired_ee: None,
        panels: vec![
            Panel {
                title: "Joint torques (applied)".into(),
                unit: if model
                    .joints()
                    .any(|j| j.kind == ffsm_dynamics::JointKind::Prismatic)
                {
                    "N·m; N for prismatic joints".into()
                } else {
                    "N·m".into()
                },
                labels: (1..=n).map(|i| format!("τ{i}")).collect(),
                values: run.tau.clone(),
                keep_peaks: true,
            },
            Panel {
                title: "Base angular rate (base axes)".into(),
                unit: "deg/s".into(),
                labels: ["ωx", "ωy", "ωz"].map(String::from).to_vec(),
                values: run.base_rate_deg_s.clone(),
                keep_peaks: false,
            },
        ],
    };
    let html = animation_html(&input).map_err(ffsm_report::ReportError::from)?;
    write_atomic(path, |w| {
        w.write_all(html.as_bytes())
            .map_err(|source| CliError::Write {
                path: path.to_path_buf(),
                source,
            })
    })
}

fn numeric(t: f64, e: &dyn std::fmt::Display) -> CliError {
    CliError::Numeric {
        context: format!(" at t = {t} s"),
        message: e.to_string(),
    }
}
