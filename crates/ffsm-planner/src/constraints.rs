//! Constraint checks of a run (paper Section 4.2): end-effector tracking (eq. 28, separate position and orientation tolerances under a stated norm), base angular rate per base axis (eq. 29's limits), joint torques u_min ≤ τ ≤ u_max (eq. 30's limits) and joint rates; for each the worst violation, when and by how much.

use crate::closed_loop::RunRecord;
use crate::file::ErrorNorm;
use crate::problem::Limits;
use ffsm_spatial::Vec3;

/// Which constraint.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ConstraintKind {
    /// End-effector position error ≤ tolerance (m).
    EePosition,
    /// End-effector orientation error ≤ tolerance (rad).
    EeOrientation,
    /// |ω_b| per base axis ≤ limit (rad/s); `index` = axis 0..3.
    BaseRate,
    /// τ_i ≤ u_max,i (N·m); `index` = joint.
    TorqueUpper,
    /// τ_i ≥ u_min,i (N·m); `index` = joint.
    TorqueLower,
    /// |q̇_i| ≤ limit (rad/s); `index` = joint.
    JointRate,
    /// q_i ≤ upper URDF position limit (rad or m); `index` = joint.
    PositionUpper,
    /// q_i ≥ lower URDF position limit (rad or m); `index` = joint.
    PositionLower,
}

impl ConstraintKind {
    /// Human-readable name.
    pub fn label(self) -> &'static str {
        match self {
            ConstraintKind::EePosition => "end-effector position error",
            ConstraintKind::EeOrientation => "end-effector orientation error",
            ConstraintKind::BaseRate => "base angular rate",
            ConstraintKind::TorqueUpper => "joint torque (upper limit)",
            ConstraintKind::TorqueLower => "joint torque (lower limit)",
            ConstraintKind::JointRate => "joint rate",
            ConstraintKind::PositionUpper => "joint position (upper limit)",
            ConstraintKind::PositionLower => "joint position (lower limit)",
        }
    }

    /// True for a lower bound (the value must stay at or above the limit).
    pub fn is_lower(self) -> bool {
        matches!(
            self,
            ConstraintKind::TorqueLower | ConstraintKind::PositionLower
        )
    }
}

/// The worst case of one constraint (one joint or axis where it applies) in a run.
#[derive(Debug, Clone, PartialEq)]
pub struct ConstraintCheck {
    /// Which constraint.
    pub kind: ConstraintKind,
    /// Joint or axis index (0-based); 0 for the end-effector constraints.
    pub index: usize,
    /// The constrained value at its worst (SI units: m, rad, rad/s, N·m).
    pub worst_value: f64,
    /// The limit (same units; for the lower torque limit the value of u_min).
    pub limit: f64,
    /// Time of the worst value (s).
    pub worst_time: f64,
    /// First time the constraint was violated (s), if it was.
    pub first_violation: Option<f64>,
    /// Total time spent in violation (s).
    pub time_violated: f64,
}

impl ConstraintCheck {
    /// Amount by which the limit is exceeded at the worst point (≤ 0 when satisfied), same units.
    pub fn excess(&self) -> f64 {
        if self.kind.is_lower() {
            self.limit - self.worst_value
        } else {
            self.worst_value - self.limit
        }
    }

    /// Excess relative to the limit's magnitude (for a joint position limit, which may be 0,
    /// relative to max(|limit|, 1 rad or 1 m)).
    pub fn relative_excess(&self) -> f64 {
        let scale = match self.kind {
            ConstraintKind::PositionUpper | ConstraintKind::PositionLower => {
                self.limit.abs().max(1.0)
            }
            _ => self.limit.abs().max(f64::MIN_POSITIVE),
        };
        self.excess() / scale
    }

    /// True when never violated.
    pub fn satisfied(&self) -> bool {
        self.first_violation.is_none()
    }
}

/// All constraint checks of one run.
#[derive(Debug, Clone, PartialEq)]
pub struct ConstraintReport {
    /// One entry per constraint (and joint / axis).
    pub checks: Vec<ConstraintCheck>,
}

impl ConstraintReport {
    /// True when every constraint holds over the whole run.
    pub fn satisfied(&self) -> bool {
        self.checks.iter().all(ConstraintCheck::satisfied)
    }

    /// The violated checks.
    pub fn violations(&self) -> impl Iterator<Item = &ConstraintCheck> {
        self.checks.iter().filter(|c| !c.satisfied())
    }

    /// Σ of the positive relative excesses: 0 exactly when feasible; used to rank plans.
    pub fn violation_score(&self) -> f64 {
        self.checks
            .iter()
            .map(|c| c.relative_excess().max(0.0))
            .sum()
    }

    /// The check for `kind` (first index), if present.
    pub fn get(&self, kind: ConstraintKind, index: usize) -> Option<&ConstraintCheck> {
        self.checks
            .iter()
            .find(|c| c.kind == kind && c.index == index)
    }
}

fn scan(
    kind: ConstraintKind,
    index: usize,
    limit: f64,
    t: &[f64],
    dt: f64,
    value: impl Fn(usize) -> f64,
) -> ConstraintCheck {
    let lower = kind.is_lower();
    let mut c = ConstraintCheck {
        kind,
        index,
        worst_value: if lower {
            f64::INFINITY
        } else {
            f64::NEG_INFINITY
        },
        limit,
        worst_time: 0.0,
        first_violation: None,
        time_violated: 0.0,
    };
    for (k, &tk) in t.iter().enumerate() {
        let v = value(k);
        let worse = if lower {
            v < c.worst_value
        } else {
            v > c.worst_value
        };
        if worse {
            c.worst_value = v;
            c.worst_time = tk;
        }
        let violated = if lower { v < limit } else { v > limit };
        if violated {
            c.first_violation.get_or_insert(tk);
            c.time_violated += dt;
        }
    }
    c
}

fn norm_of(v: &Vec3, norm: ErrorNorm) -> f64 {
    match norm {
        ErrorNorm::Euclidean => v.norm(),
        ErrorNorm::MaxAbs => v.amax(),
    }
}

/// Checks every constraint of `limits` over the whole run (the settling tail included). Torques:
/// the applied ones (`tau[0..K−1]`).
pub fn check(rec: &RunRecord, limits: &Limits, dt: f64) -> ConstraintReport {
    let t = &rec.t;
    let mut checks = vec![
        scan(
            ConstraintKind::EePosition,
            0,
            limits.ee_position_tol,
            t,
            dt,
            |k| norm_of(&rec.ee_position_error[k], limits.norm),
        ),
        scan(
            ConstraintKind::EeOrientation,
            0,
            limits.ee_orientation_tol,
            t,
            dt,
            |k| norm_of(&rec.ee_orientation_error[k], limits.norm),
        ),
    ];
    for a in 0..3 {
        checks.push(scan(
            ConstraintKind::BaseRate,
            a,
            limits.base_rate_max[a],
            t,
            dt,
            |k| rec.base_rate[k][a].abs(),
        ));
    }
    let applied = &t[..t.len().saturating_sub(1).max(1).min(t.len())];
    for i in 0..limits.u_max.len() {
        checks.push(scan(
            ConstraintKind::TorqueUpper,
            i,
            limits.u_max[i],
            applied,
            dt,
            |k| rec.tau[k][i],
        ));
        checks.push(scan(
            ConstraintKind::TorqueLower,
            i,
            limits.u_min[i],
            applied,
            dt,
            |k| rec.tau[k][i],
        ));
    }
    for i in 0..limits.joint_rate_max.len() {
        checks.push(scan(
            ConstraintKind::JointRate,
            i,
            limits.joint_rate_max[i],
            t,
            dt,
            |k| rec.states[k].qd[i].abs(),
        ));
    }
    for (i, lim) in limits.joint_position.iter().enumerate() {
        let Some((lo, hi)) = *lim else { continue };
        checks.push(scan(ConstraintKind::PositionUpper, i, hi, t, dt, |k| {
            rec.states[k].q[i]
        }));
        checks.push(scan(ConstraintKind::PositionLower, i, lo, t, dt, |k| {
            rec.states[k].q[i]
        }));
    }
    ConstraintReport { checks }
}
