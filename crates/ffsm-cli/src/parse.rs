//! Parsing of flag values (comma-separated numbers, base pose) and of the `torques.csv` input file.

use crate::error::CliError;
use ffsm_spatial::{Transform, Vec3};
use nalgebra::{Quaternion, UnitQuaternion};
use std::path::Path;

/// Parses a comma-separated list of finite numbers given to `flag`, requiring `expected` entries.
///
/// Accepts `-0.3,0.2`, spaces around entries, and scientific notation; rejects empty entries,
/// non-numbers, `NaN` and infinities with the 1-based position of the offending entry.
pub fn parse_list(flag: &str, text: &str, expected: usize) -> Result<Vec<f64>, CliError> {
    let trimmed = text.trim();
    let parts: Vec<&str> = if trimmed.is_empty() {
        Vec::new()
    } else {
        trimmed.split(',').collect()
    };
    let mut out = Vec::with_capacity(parts.len());
    for (i, p) in parts.iter().enumerate() {
        out.push(parse_number(flag, i + 1, p)?);
    }
    if out.len() != expected {
        return Err(CliError::WrongCount {
            flag: flag.to_string(),
            expected,
            got: out.len(),
        });
    }
    Ok(out)
}

fn parse_number(flag: &str, index: usize, raw: &str) -> Result<f64, CliError> {
    let p = raw.trim();
    let bad = |reason: &str| CliError::BadNumber {
        flag: flag.to_string(),
        index,
        value: p.to_string(),
        reason: reason.to_string(),
    };
    if p.is_empty() {
        return Err(bad(": empty entry"));
    }
    let x: f64 = p.parse().map_err(|_| bad(""))?;
    if !x.is_finite() {
        return Err(bad(": NaN and infinities are not allowed"));
    }
    Ok(x)
}

/// Parses `--base-pose X,Y,Z,QW,QX,QY,QZ` into the placement `ᴵM_b` of the base frame in Σ_I.
///
/// The quaternion `[w, x, y, z]` must have norm within 1e-3 of 1 and is then normalised.
pub fn parse_base_pose(flag: &str, text: &str) -> Result<Transform, CliError> {
    let v = parse_list(flag, text, 7)?;
    let q = Quaternion::new(v[3], v[4], v[5], v[6]);
    let norm = q.norm();
    if (norm - 1.0).abs() > 1e-3 {
        return Err(CliError::BadValue {
            flag: flag.to_string(),
            message: format!("quaternion [w,x,y,z] must be unit length, its norm is {norm}"),
        });
    }
    let uq = UnitQuaternion::from_quaternion(q);
    Ok(Transform::new(
        uq.to_rotation_matrix().into_inner(),
        Vec3::new(v[0], v[1], v[2]),
    ))
}

pub use ffsm_report::csv::TorqueSchedule;

/// Reads `torques.csv` with header `t,tau1,...,taun` for a robot with `n` joints.
///
/// Every error names the file, the 1-based line and the column.
pub fn read_torques(path: &Path, n: usize) -> Result<TorqueSchedule, CliError> {
    let text = std::fs::read_to_string(path).map_err(|source| CliError::Read {
        path: path.to_path_buf(),
        source,
    })?;
    parse_torques(path, &text, n)
}

/// Parses the text of a `torques.csv` (see [`read_torques`]; the layout and its checks are
/// `ffsm_report::csv::TorquesLayout`'s).
pub fn parse_torques(path: &Path, text: &str, n: usize) -> Result<TorqueSchedule, CliError> {
    ffsm_report::csv::TorquesLayout::new(n)
        .parse(text)
        .map_err(|e| CliError::Csv {
            path: path.to_path_buf(),
            line: e.line,
            field: e.field,
            message: e.message,
        })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn list_accepts_negative_spaces_and_exponents() {
        let v = parse_list("--q", " -0.3, 2e-1 ,+1", 3).unwrap();
        assert_eq!(v, vec![-0.3, 0.2, 1.0]);
    }

    #[test]
    fn list_rejects_nan_inf_text_and_empty() {
        for bad in ["nan,1", "1,inf", "1,abc", "1,,2"] {
            let e = parse_list("--q", bad, 2).unwrap_err();
            assert!(matches!(e, CliError::BadNumber { .. }), "{bad}: {e}");
            assert_eq!(e.exit_code(), 2);
        }
        let e = parse_list("--q", "1,abc", 2).unwrap_err();
        assert!(e.to_string().contains("value 2"), "{e}");
    }

    #[test]
    fn list_counts() {
        let e = parse_list("--qd", "1,2", 3).unwrap_err();
        assert_eq!(
            e.to_string(),
            "--qd: expected 3 comma-separated values, got 2"
        );
        assert!(parse_list("--q", "", 0).unwrap().is_empty());
    }

    #[test]
    fn base_pose_rotation_matches_quaternion() {
        // 90° about z: x axis goes to y.
        let s = std::f64::consts::FRAC_1_SQRT_2;
        let m = parse_base_pose("--base-pose", &format!("1,2,3,{s},0,0,{s}")).unwrap();
        let x = m.rot * Vec3::x();
        assert!((x - Vec3::y()).norm() < 1e-12);
        assert_eq!(m.trans, Vec3::new(1.0, 2.0, 3.0));
        assert!(parse_base_pose("--base-pose", "0,0,0,2,0,0,0").is_err());
    }

    #[test]
    fn torques_parse_and_lookup() {
        let p = Path::new("tau.csv");
        let s = parse_torques(p, "t,tau1,tau2\n0,1,2\n0.5,-3,4\n", 2).unwrap();
        assert_eq!(s.at(0.0), &[1.0, 2.0]);
        assert_eq!(s.at(0.49), &[1.0, 2.0]);
        assert_eq!(s.at(0.5), &[-3.0, 4.0]);
        assert_eq!(s.at(0.1 * 5.0), &[-3.0, 4.0]);
        assert_eq!(s.at(9.0), &[-3.0, 4.0]);
    }

    #[test]
    fn torques_errors_name_line_and_field() {
        let p = Path::new("tau.csv");
        let e = parse_torques(p, "t,tau1\n0,1\n1,x\n", 1).unwrap_err();
        assert_eq!(e.to_string(), "tau.csv:3: tau1: \"x\" is not a number");
        assert_eq!(e.exit_code(), 3);
        let e = parse_torques(p, "t,tau1,tau2\n0,1\n", 1).unwrap_err();
        assert!(e.to_string().starts_with("tau.csv:1: header"), "{e}");
        let e = parse_torques(p, "t,tau1\n0,1\n0,2\n", 1).unwrap_err();
        assert!(e.to_string().contains("tau.csv:3: t:"), "{e}");
        let e = parse_torques(p, "t,tau1\n0.1,1\n", 1).unwrap_err();
        assert!(e.to_string().contains("first row"), "{e}");
        let e = parse_torques(p, "t,tau1\n0,NaN\n", 1).unwrap_err();
        assert!(e.to_string().contains("not finite"), "{e}");
        let e = parse_torques(p, "t,tau1\n0,1,2\n", 1).unwrap_err();
        assert!(e.to_string().contains("tau.csv:2: row"), "{e}");
    }
}
