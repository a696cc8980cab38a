//! Loading the robot `Model` from the `--robot` URDF and optional `--payload` RON, and looking up frames by name.

use crate::RobotArgs;
use crate::error::CliError;
use ffsm_dynamics::{Model, Payload};

/// Loads the model named by `--robot` with the payload of `--payload` merged, mapping every loader
/// failure to a [`CliError`] that names the file (exit code 3).
pub fn load(a: &RobotArgs) -> Result<Model, CliError> {
    if !a.robot.is_file() {
        return Err(CliError::Read {
            path: a.robot.clone(),
            source: std::io::Error::new(std::io::ErrorKind::NotFound, "no such file"),
        });
    }
    if let Some(p) = &a.payload
        && !p.is_file()
    {
        return Err(CliError::Read {
            path: p.clone(),
            source: std::io::Error::new(std::io::ErrorKind::NotFound, "no such file"),
        });
    }
    let model = Model::from_urdf_file(&a.robot).map_err(|e| CliError::Model {
        path: a.robot.clone(),
        message: e.to_string(),
    })?;
    match &a.payload {
        None => Ok(model),
        Some(p) => Payload::from_ron_file(p)
            .and_then(|payload| model.with_payload(&payload))
            .map_err(|e| CliError::Model {
                path: p.clone(),
                message: e.to_string(),
            }),
    }
}

/// The end-effector frame when `--ee` is not given: `ee` if the robot has one, otherwise the tip
/// of its single kinematic chain — the last frame (fixed-joint children come after their parent
/// link) on the one body no other body hangs from — with the name used; an error naming the
/// frames when the robot has several chain tips (or none).
pub fn default_ee(model: &Model, flag: &str) -> Result<(usize, String), CliError> {
    if let Some(i) = model.frame_index("ee") {
        return Ok((i, "ee".into()));
    }
    let bodies = model.bodies();
    let leaf_body = |b: usize| !bodies.iter().any(|x| x.parent == Some(b));
    let frames = model.frames();
    let leaves: Vec<usize> = (0..frames.len())
        .filter(|&i| {
            leaf_body(frames[i].body) && !frames[i + 1..].iter().any(|f| f.body == frames[i].body)
        })
        .collect();
    match leaves.as_slice() {
        [i] => Ok((*i, frames[*i].name.clone())),
        _ => Err(CliError::BadValue {
            flag: flag.to_string(),
            message: format!(
                "robot {:?} has no frame \"ee\" and {} leaf links: name the end effector with {flag} (frames: {})",
                model.name(),
                if leaves.is_empty() {
                    "no".to_string()
                } else {
                    format!("{} (not one)", leaves.len())
                },
                frames
                    .iter()
                    .map(|f| f.name.as_str())
                    .collect::<Vec<_>>()
                    .join(", ")
            ),
        }),
    }
}

/// The index of frame `name`, or a usage error for `flag` that lists the available frames.
pub fn frame_index(model: &Model, flag: &str, name: &str) -> Result<usize, CliError> {
    model.frame_index(name).ok_or_else(|| CliError::BadValue {
        flag: flag.to_string(),
        message: format!(
            "no frame {name:?} in robot {:?}; frames: {}",
            model.name(),
            model
                .frames()
                .iter()
                .map(|f| f.name.as_str())
                .collect::<Vec<_>>()
                .join(", ")
        ),
    })
}
