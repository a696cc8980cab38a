//! The `traj.csv`, `torques.csv` and `end_effector.csv` layouts of docs/conventions.md: the one place that knows their columns, writes their rows and reads them back (`ffsm simulate`, `ffsm plan`'s report, `cargo xtask replay` and `crosscheck`).
//!
//! `traj.csv`: `t,px,py,pz,qw,qx,qy,qz,q1..qn,vx,vy,vz,wx,wy,wz,qd1..qdn,p_x,p_y,p_z,L_x,L_y,L_z`
//! (base position, base quaternion `[w, x, y, z]`, joints, base twist linear first, joint
//! rates, momentum `[p; L]` about the Σ_I origin; Σ_I axes). `torques.csv`: `t,tau1..taun`, each
//! row's torque held from its `t` to the next row's, the first row at `t = 0`.
//! `end_effector.csv`: `t,ee_px,ee_py,ee_pz,ee_qw,ee_qx,ee_qy,ee_qz` (the actual end-effector
//! frame's origin in Σ_I and its orientation `[w, x, y, z]`, one row per trajectory sample).

use ffsm_dynamics::FloatingState;
use ffsm_spatial::{Force, Motion};
use nalgebra::{UnitQuaternion, Vector3};
use std::fmt::Write as _;
use std::ops::Range;

/// How the numbers of a row are printed.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Precision {
    /// The shortest form that reads back to the same `f64` (`{:e}`), as `ffsm simulate` writes.
    Shortest,
    /// Scientific notation with this many digits after the point (`{:.N e}`); the report
    /// writes 12 (13 significant digits).
    Digits(usize),
}

impl Precision {
    /// Appends `x` in this precision.
    fn push(self, out: &mut String, x: f64) {
        // Writing into a String cannot fail.
        let _ = match self {
            Precision::Shortest => write!(out, "{x:e}"),
            Precision::Digits(d) => write!(out, "{x:.d$e}"),
        };
    }
}

/// A malformed CSV: the 1-based line, the column (or `header`, `row`) and what is wrong. The
/// caller adds the file name.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("line {line}: {field}: {message}")]
pub struct CsvError {
    /// 1-based line number.
    pub line: usize,
    /// The column name, or `header` / `row`.
    pub field: String,
    /// What is wrong.
    pub message: String,
}

/// One `traj.csv` row: the state of the full free-floating model at time `t` and its momentum.
#[derive(Debug, Clone, Copy)]
pub struct TrajRow<'a> {
    /// Time (s).
    pub t: f64,
    /// Base position in Σ_I (m).
    pub base_position: &'a Vector3<f64>,
    /// Base orientation `ᴵR_b`, written `[w, x, y, z]`.
    pub base_orientation: &'a UnitQuaternion<f64>,
    /// Joint positions.
    pub q: &'a [f64],
    /// Base twist `[v_o; ω]`, Σ_I axes.
    pub base_twist: &'a Motion,
    /// Joint rates.
    pub qd: &'a [f64],
    /// Momentum `[p; L]` about the Σ_I origin, Σ_I axes.
    pub momentum: &'a Force,
}

impl<'a> TrajRow<'a> {
    /// The row of the full simulator's state `s` at time `t` with its momentum.
    pub fn of_state(t: f64, s: &'a FloatingState, momentum: &'a Force) -> TrajRow<'a> {
        TrajRow {
            t,
            base_position: &s.base_position,
            base_orientation: &s.base_orientation,
            q: s.q.as_slice(),
            base_twist: &s.base_twist,
            qd: s.qd.as_slice(),
            momentum,
        }
    }

    /// The row's values in column order.
    pub fn values(&self) -> impl Iterator<Item = f64> + '_ {
        let o = self.base_orientation.quaternion();
        [self.t]
            .into_iter()
            .chain(self.base_position.iter().copied())
            .chain([o.w, o.i, o.j, o.k])
            .chain(self.q.iter().copied())
            .chain(self.base_twist.lin.iter().copied())
            .chain(self.base_twist.ang.iter().copied())
            .chain(self.qd.iter().copied())
            .chain(self.momentum.lin.iter().copied())
            .chain(self.momentum.ang.iter().copied())
    }
}

/// Appends `values` as one comma-separated line (with its newline).
fn push_line(out: &mut String, values: impl Iterator<Item = f64>, precision: Precision) {
    for (i, x) in values.enumerate() {
        if i > 0 {
            out.push(',');
        }
        precision.push(out, x);
    }
    out.push('\n');
}

/// The `traj.csv` layout for a robot with `n` joints: its columns and where each group lies.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct TrajLayout {
    n: usize,
}

impl TrajLayout {
    /// The layout for `n` joints.
    pub fn new(n: usize) -> TrajLayout {
        TrajLayout { n }
    }

    /// Number of joints.
    pub fn n(&self) -> usize {
        self.n
    }

    /// Number of columns, `20 + 2n`.
    pub fn width(&self) -> usize {
        20 + 2 * self.n
    }

    /// The column names.
    pub fn columns(&self) -> Vec<String> {
        let n = self.n;
        let mut c: Vec<String> = ["t", "px", "py", "pz", "qw", "qx", "qy", "qz"]
            .iter()
            .map(|s| s.to_string())
            .collect();
        c.extend((1..=n).map(|i| format!("q{i}")));
        c.extend(["vx", "vy", "vz", "wx", "wy", "wz"].map(String::from));
        c.extend((1..=n).map(|i| format!("qd{i}")));
        c.extend(["p_x", "p_y", "p_z", "L_x", "L_y", "L_z"].map(String::from));
        c
    }

    /// The header line (without its newline).
    pub fn header(&self) -> String {
        self.columns().join(",")
    }

    /// Columns of the base position `px, py, pz`.
    pub fn base_position(&self) -> Range<usize> {
        1..4
    }

    /// Columns of the base quaternion `qw, qx, qy, qz`.
    pub fn base_quaternion(&self) -> Range<usize> {
        4..8
    }

    /// Columns of the joint positions `q1..qn`.
    pub fn q(&self) -> Range<usize> {
        8..8 + self.n
    }

    /// Columns of the base twist `vx, vy, vz, wx, wy, wz` (linear first).
    pub fn base_twist(&self) -> Range<usize> {
        8 + self.n..14 + self.n
    }

    /// Columns of the joint rates `qd1..qdn`.
    pub fn qd(&self) -> Range<usize> {
        14 + self.n..14 + 2 * self.n
    }

    /// Columns of the momentum `p_x, p_y, p_z, L_x, L_y, L_z`.
    pub fn momentum(&self) -> Range<usize> {
        14 + 2 * self.n..20 + 2 * self.n
    }

    /// Appends `row` as one line (with its newline) in `precision`.
    pub fn push_row(&self, out: &mut String, row: &TrajRow<'_>, precision: Precision) {
        push_line(out, row.values(), precision);
    }

    /// Parses a whole `traj.csv`: the header must be this layout's; returns the rows.
    pub fn parse(&self, text: &str) -> Result<Vec<Vec<f64>>, CsvError> {
        parse_table(text, &self.columns(), Some(self.n), |_, _| Ok(()))
    }
}

/// The `torques.csv` layout for a robot with `n` joints.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct TorquesLayout {
    n: usize,
}

/// A torque schedule read from `torques.csv`: `times[k]` (strictly increasing, the first 0) and
/// `taus[k]` (n values) held constant from `times[k]` to `times[k+1]`, the last row to the end.
#[derive(Debug, Clone, PartialEq)]
pub struct TorqueSchedule {
    /// Row times (s), strictly increasing, the first equal to 0.
    pub times: Vec<f64>,
    /// Row torques, `n` values each (N·m or N).
    pub taus: Vec<Vec<f64>>,
}

impl TorqueSchedule {
    /// The torque in force at time `t`: the last row with `times[k] ≤ t` (with a relative
    /// tolerance of 1e-9 on `t`, so that a row at `k·dt` is in force for the step that starts at
    /// `k·dt`); the first row before `times[0]`.
    pub fn at(&self, t: f64) -> &[f64] {
        let tol = 1e-9 * t.abs().max(1.0);
        let k = self.times.partition_point(|&tk| tk <= t + tol);
        self.taus
            .get(k.saturating_sub(1))
            .map_or(&[][..], Vec::as_slice)
    }
}

/// What is wrong with a schedule row at time `t` after a row at `prev` (`None`: the first row).
fn schedule_time_error(prev: Option<f64>, t: f64) -> Option<String> {
    match prev {
        Some(prev) if t <= prev => Some(format!("times must increase strictly ({t} after {prev})")),
        None if t != 0.0 => Some(format!("the first row must be at t = 0 (found {t})")),
        _ => None,
    }
}

impl TorqueSchedule {
    /// A schedule from rows `t, tau1..taun` in the `torques.csv` layout (e.g. an array of the
    /// Python bindings), checked like [`TorquesLayout::parse`]: at least one row, each of
    /// `1 + n` finite values, the first at `t = 0`, the times strictly increasing. The error is
    /// `(0-based row, what is wrong)`.
    pub fn from_rows(rows: &[Vec<f64>], n: usize) -> Result<TorqueSchedule, (usize, String)> {
        if rows.is_empty() {
            return Err((0, "the schedule has no row".into()));
        }
        let mut times: Vec<f64> = Vec::with_capacity(rows.len());
        let mut taus = Vec::with_capacity(rows.len());
        for (k, r) in rows.iter().enumerate() {
            if r.len() != 1 + n {
                return Err((
                    k,
                    format!("has {} values, expected 1 + n = {}", r.len(), 1 + n),
                ));
            }
            if let Some(i) = r.iter().position(|x| !x.is_finite()) {
                return Err((k, format!("value {i} ({}) is not finite", r[i])));
            }
            if let Some(m) = schedule_time_error(times.last().copied(), r[0]) {
                return Err((k, m));
            }
            times.push(r[0]);
            taus.push(r[1..].to_vec());
        }
        Ok(TorqueSchedule { times, taus })
    }
}

impl TorquesLayout {
    /// The layout for `n` joints.
    pub fn new(n: usize) -> TorquesLayout {
        TorquesLayout { n }
    }

    /// The column names `t, tau1..taun`.
    pub fn columns(&self) -> Vec<String> {
        std::iter::once("t".to_string())
            .chain((1..=self.n).map(|i| format!("tau{i}")))
            .collect()
    }

    /// The header line (without its newline).
    pub fn header(&self) -> String {
        self.columns().join(",")
    }

    /// Appends the row `t, tau` (with its newline) in `precision`.
    pub fn push_row(&self, out: &mut String, t: f64, tau: &[f64], precision: Precision) {
        push_line(
            out,
            std::iter::once(t).chain(tau.iter().copied()),
            precision,
        );
    }

    /// Parses a whole `torques.csv`: this layout's header, at least one row, every value finite,
    /// the first row at `t = 0` and the times strictly increasing.
    pub fn parse(&self, text: &str) -> Result<TorqueSchedule, CsvError> {
        let mut times: Vec<f64> = Vec::new();
        let rows = parse_table(text, &self.columns(), Some(self.n), |line, r| {
            let t = r[0];
            match schedule_time_error(times.last().copied(), t) {
                None => {
                    times.push(t);
                    Ok(())
                }
                Some(message) => Err(CsvError {
                    line,
                    field: "t".into(),
                    message,
                }),
            }
        })?;
        let taus = rows.into_iter().map(|mut r| r.split_off(1)).collect();
        Ok(TorqueSchedule { times, taus })
    }
}

/// The `end_effector.csv` layout: the actual end-effector pose per trajectory sample, the
/// frame's origin in Σ_I and its orientation as a unit quaternion `[w, x, y, z]` (`w ≥ 0`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct EeLayout;

impl EeLayout {
    /// The column names `t, ee_px, ee_py, ee_pz, ee_qw, ee_qx, ee_qy, ee_qz`.
    pub fn columns(&self) -> Vec<String> {
        [
            "t", "ee_px", "ee_py", "ee_pz", "ee_qw", "ee_qx", "ee_qy", "ee_qz",
        ]
        .map(String::from)
        .to_vec()
    }

    /// The header line (without its newline).
    pub fn header(&self) -> String {
        self.columns().join(",")
    }

    /// Columns of the end-effector position `ee_px, ee_py, ee_pz`.
    pub fn position(&self) -> Range<usize> {
        1..4
    }

    /// Appends the row of the pose `ᴵM_ee` at `t` (with its newline) in `precision`.
    pub fn push_row(
        &self,
        out: &mut String,
        t: f64,
        pose: &ffsm_spatial::Transform,
        precision: Precision,
    ) {
        let q = pose.quat();
        let q = q.quaternion();
        push_line(
            out,
            [t].into_iter()
                .chain(pose.trans.iter().copied())
                .chain([q.w, q.i, q.j, q.k]),
            precision,
        );
    }

    /// Parses a whole `end_effector.csv`: this layout's header, every value finite; returns the
    /// rows.
    pub fn parse(&self, text: &str) -> Result<Vec<Vec<f64>>, CsvError> {
        parse_table(text, &self.columns(), None, |_, _| Ok(()))
    }
}

/// Parses a CSV of finite numbers under the header `columns` (blank lines skipped, cells
/// trimmed), passing each row with its 1-based line to `check` as it is read; returns the rows.
/// `n` (the joint count, `None` for a layout without joint columns) only words the header error.
fn parse_table(
    text: &str,
    columns: &[String],
    n: Option<usize>,
    mut check: impl FnMut(usize, &[f64]) -> Result<(), CsvError>,
) -> Result<Vec<Vec<f64>>, CsvError> {
    let err = |line: usize, field: &str, message: String| CsvError {
        line,
        field: field.to_string(),
        message,
    };
    let mut lines = text
        .lines()
        .enumerate()
        .map(|(i, l)| (i + 1, l.trim()))
        .filter(|(_, l)| !l.is_empty());
    let Some((hline, header)) = lines.next() else {
        return Err(err(1, "header", "empty file".into()));
    };
    let cols: Vec<&str> = header.split(',').map(str::trim).collect();
    if cols != columns {
        return Err(err(
            hline,
            "header",
            format!(
                "expected `{}`{}, found `{header}`",
                columns.join(","),
                n.map_or(String::new(), |n| format!(" for a robot with {n} joints"))
            ),
        ));
    }
    let mut rows = Vec::new();
    for (ln, l) in lines {
        let cells: Vec<&str> = l.split(',').map(str::trim).collect();
        if cells.len() != columns.len() {
            return Err(err(
                ln,
                "row",
                format!("expected {} values, found {}", columns.len(), cells.len()),
            ));
        }
        let mut vals = Vec::with_capacity(cells.len());
        for (c, name) in cells.iter().zip(columns) {
            let x: f64 = c
                .parse()
                .map_err(|_| err(ln, name, format!("{c:?} is not a number")))?;
            if !x.is_finite() {
                return Err(err(ln, name, format!("{c:?} is not finite")));
            }
            vals.push(x);
        }
        check(ln, &vals)?;
        rows.push(vals);
    }
    if rows.is_empty() {
        return Err(err(hline, "header", "no data rows".into()));
    }
    Ok(rows)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn traj_header_and_groups_match_conventions() {
        let l = TrajLayout::new(2);
        assert_eq!(
            l.header(),
            "t,px,py,pz,qw,qx,qy,qz,q1,q2,vx,vy,vz,wx,wy,wz,qd1,qd2,p_x,p_y,p_z,L_x,L_y,L_z"
        );
        let c = l.columns();
        assert_eq!(c.len(), l.width());
        let names = |r: Range<usize>| c[r].join(",");
        assert_eq!(names(l.base_position()), "px,py,pz");
        assert_eq!(names(l.base_quaternion()), "qw,qx,qy,qz");
        assert_eq!(names(l.q()), "q1,q2");
        assert_eq!(names(l.base_twist()), "vx,vy,vz,wx,wy,wz");
        assert_eq!(names(l.qd()), "qd1,qd2");
        assert_eq!(names(l.momentum()), "p_x,p_y,p_z,L_x,L_y,L_z");
    }

    #[test]
    fn traj_rows_round_trip_in_shortest_form() {
        let l = TrajLayout::new(1);
        let (p, r) = (
            Vector3::new(0.1, -2.0, 3.5e-7),
            UnitQuaternion::from_euler_angles(0.1, 0.2, 0.3),
        );
        let x = Motion::new(
            Vector3::new(1.0, 2.0, 3.0),
            Vector3::new(-1.0, 0.0, 1.0 / 3.0),
        );
        let h = Force::new(Vector3::new(1e-13, 0.0, -0.0), Vector3::new(7.0, 8.0, 9.0));
        let row = TrajRow {
            t: 0.01,
            base_position: &p,
            base_orientation: &r,
            q: &[0.7],
            base_twist: &x,
            qd: &[-0.25],
            momentum: &h,
        };
        let mut text = l.header() + "\n";
        l.push_row(&mut text, &row, Precision::Shortest);
        let rows = l.parse(&text).unwrap();
        let want: Vec<f64> = row.values().collect();
        assert_eq!(rows, vec![want]);
        assert!(text.ends_with(",-0e0,7e0,8e0,9e0\n"), "{text}");
        let mut fixed = String::new();
        l.push_row(&mut fixed, &row, Precision::Digits(12));
        assert!(
            fixed.starts_with("1.000000000000e-2,1.000000000000e-1,"),
            "{fixed}"
        );
    }

    #[test]
    fn torques_parse_names_line_and_column() {
        let l = TorquesLayout::new(2);
        let s = l.parse("t,tau1,tau2\n\n0,1,2\n0.5,-3,4\n").unwrap();
        assert_eq!(s.times, vec![0.0, 0.5]);
        assert_eq!(s.at(0.0), &[1.0, 2.0]);
        assert_eq!(s.at(0.4999999999999), &[-3.0, 4.0]);
        assert_eq!(s.at(7.0), &[-3.0, 4.0]);
        let e = |text: &str| l.parse(text).unwrap_err();
        let msg = |line: usize, field: &str, message: &str| CsvError {
            line,
            field: field.into(),
            message: message.into(),
        };
        assert_eq!(e(""), msg(1, "header", "empty file"));
        assert_eq!(
            e("t,tau1\n0,1\n"),
            msg(
                1,
                "header",
                "expected `t,tau1,tau2` for a robot with 2 joints, found `t,tau1`"
            )
        );
        assert_eq!(e("t,tau1,tau2\n"), msg(1, "header", "no data rows"));
        assert_eq!(
            e("t,tau1,tau2\n0,1\n"),
            msg(2, "row", "expected 3 values, found 2")
        );
        assert_eq!(
            e("t,tau1,tau2\n0,1,x\n"),
            msg(2, "tau2", "\"x\" is not a number")
        );
        assert_eq!(
            e("t,tau1,tau2\n0,1,inf\n"),
            msg(2, "tau2", "\"inf\" is not finite")
        );
        assert_eq!(
            e("t,tau1,tau2\n0.1,1,2\n"),
            msg(2, "t", "the first row must be at t = 0 (found 0.1)")
        );
        assert_eq!(
            e("t,tau1,tau2\n0,1,2\n\n0,1,2\n"),
            msg(4, "t", "times must increase strictly (0 after 0)")
        );
    }

    #[test]
    fn ee_rows_round_trip() {
        let pose = ffsm_spatial::Transform::from_xyz_rpy(
            &Vector3::new(1.0, -2.5, 0.125),
            &Vector3::new(0.1, 0.2, 0.3),
        );
        let l = EeLayout;
        let mut s = l.header() + "\n";
        l.push_row(&mut s, 0.5, &pose, Precision::Shortest);
        assert!(
            s.starts_with("t,ee_px,ee_py,ee_pz,ee_qw,ee_qx,ee_qy,ee_qz\n5e-1,1e0,-2.5e0,1.25e-1,")
        );
        let rows = l.parse(&s).unwrap();
        let q = pose.quat();
        assert_eq!(rows[0][l.position()], [1.0, -2.5, 0.125]);
        assert_eq!(rows[0][4..], [q.w, q.i, q.j, q.k]);
    }

    #[test]
    fn schedule_from_rows_checks_like_the_parser() {
        let ok = TorqueSchedule::from_rows(&[vec![0.0, 1.0], vec![0.5, 2.0]], 1).unwrap();
        assert_eq!(ok.at(0.7), &[2.0]);
        let e = |rows: &[Vec<f64>]| TorqueSchedule::from_rows(rows, 1).unwrap_err();
        assert_eq!(e(&[]).0, 0);
        assert_eq!(e(&[vec![0.0, 1.0, 2.0]]).0, 0);
        assert_eq!(
            e(&[vec![0.1, 1.0]]).1,
            "the first row must be at t = 0 (found 0.1)"
        );
        assert_eq!(
            e(&[vec![0.0, 1.0], vec![0.0, 1.0]]),
            (1, "times must increase strictly (0 after 0)".to_string())
        );
        assert_eq!(e(&[vec![0.0, f64::NAN]]).0, 0);
    }

    #[test]
    fn torques_rows_in_both_precisions() {
        let l = TorquesLayout::new(2);
        let mut s = l.header() + "\n";
        l.push_row(&mut s, 0.0, &[1.5, -2.0], Precision::Shortest);
        l.push_row(&mut s, 0.25, &[3.0, 0.1], Precision::Digits(3));
        assert_eq!(
            s,
            "t,tau1,tau2\n0e0,1.5e0,-2e0\n2.500e-1,3.000e0,1.000e-1\n"
        );
        assert_eq!(l.parse(&s).unwrap().taus[1], vec![3.0, 0.1]);
    }
}
