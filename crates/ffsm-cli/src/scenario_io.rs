//! Loading a planning problem for `ffsm plan` / `ffsm capacity`, and the command-line variants of it (payload mass, uniform torque limit) through the problem's validating builders.

use crate::error::CliError;
use ffsm_planner::{PlannerError, Problem};

/// Reads and validates the scenario (errors name the file and the line:column or the field).
pub fn load(path: &std::path::Path) -> Result<Problem, CliError> {
    Ok(Problem::from_ron_file(path)?)
}

/// A builder's refusal of a flag's value as a usage error naming the flag.
fn flag_error(flag: &str) -> impl Fn(PlannerError) -> CliError + '_ {
    move |e| match e {
        PlannerError::InvalidArgument { name, reason } => CliError::BadValue {
            flag: flag.into(),
            message: format!("{name} {reason}"),
        },
        PlannerError::Field { reason, .. } => CliError::BadValue {
            flag: flag.into(),
            message: reason,
        },
        other => CliError::Scenario(other),
    }
}

/// The payload mass of the scenario file (kg), or a usage error for `flag` when the
/// scenario has no payload.
pub fn payload_mass(pb: &Problem, flag: &str) -> Result<f64, CliError> {
    pb.payload()
        .map(|p| p.mass)
        .ok_or_else(|| CliError::BadValue {
            flag: flag.into(),
            message: format!(
                "scenario {} has no `payload` field; a payload RON is needed to vary its mass",
                pb.file().display()
            ),
        })
}

/// The problem with the payload mass set to `mass` (kg, inertia scaled with it:
/// [`Problem::with_payload_mass`]) and/or every joint's effort limit set to `|u| ≤ limit`
/// ([`Problem::with_torque_limit`]).
pub fn variant(
    pb: &Problem,
    mass: Option<f64>,
    torque_limit: Option<f64>,
) -> Result<Problem, CliError> {
    let mut out = pb.clone();
    if let Some(m) = mass {
        payload_mass(pb, "--payload-mass")?;
        out = out
            .with_payload_mass(m)
            .map_err(flag_error("--payload-mass"))?;
    }
    if let Some(l) = torque_limit {
        out = out
            .with_torque_limit(l)
            .map_err(flag_error("--torque-limit"))?;
    }
    Ok(out)
}
