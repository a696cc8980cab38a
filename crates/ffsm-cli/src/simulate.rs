//! `ffsm simulate`: open-loop full free-floating simulation under a piecewise-constant torque schedule, written as `traj.csv`.

use crate::error::CliError;
use crate::output::write_atomic;
use crate::parse::{parse_base_pose, parse_list, read_torques};
use crate::{SimulateArgs, model_io};
use ffsm_dynamics::{Data, DynamicsError, FloatingState, Simulator};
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
    let schedule = read_torques(&a.torques, n)?;
    let mut data = Data::new(&model);
    let mut state = FloatingState::zero_momentum(&model, &mut data, &base, &q0, &qd0)
        .map_err(|e| numeric(0.0, &e))?;
    let mut sim = Simulator::new(&model);
    let layout = TrajLayout::new(n);
    write_atomic(&a.out, |w| {
        let werr = |source| CliError::Write {
            path: a.out.clone(),
            source,
        };
        writeln!(w, "{}", layout.header()).map_err(werr)?;
        let mut line = String::new();
        sim.run_open_loop(
            &model,
            &mut state,
            dt,
            steps,
            |t| schedule.at(t),
            |t, s, h| {
                let row = TrajRow::of_state(t, s, h);
                line.clear();
                layout.push_row(&mut line, &row, Precision::Shortest);
                w.write_all(line.as_bytes()).map_err(werr)
            },
            |t, e| numeric(t, &e),
        )
    })
}

fn numeric(t: f64, e: &dyn std::fmt::Display) -> CliError {
    CliError::Numeric {
        context: format!(" at t = {t} s"),
        message: e.to_string(),
    }
}
