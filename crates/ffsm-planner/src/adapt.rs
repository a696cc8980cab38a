//! Weight adaptation between planning iterations (paper eq. 29 for S, eq. 30 for R, Q raised where tracking fails), done on whole-run worst cases with step limits so that it neither chatters nor overshoots the way a per-step eq. 30 does (docs/reproduction.md, "Design decisions").
//!
//! Why not per step: eq. 30 evaluated with the previous step's torque makes R jump whenever the
//! torque nears a limit, the gain collapses, the torque swings back, and R drops again: the
//! torque chatters and overshoots the limit (docs/reproduction.md, "Design decisions"). Here eq. 29 and eq. 30
//! are evaluated once per iteration on the run's worst margins, the margin is floored at a
//! fraction of the admissible range (so a violated limit gives a large but finite weight instead
//! of a negative or infinite one), and each weight may change by at most a factor `r_max_step`
//! per iteration.

use crate::closed_loop::RunRecord;
use crate::constraints::{ConstraintKind, ConstraintReport};
use crate::file::AdaptationSpec;
use crate::problem::Limits;
use crate::weights::PlanWeights;

/// What one adaptation step changed, for the report.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct AdaptationNote {
    /// Human-readable lines.
    pub lines: Vec<String>,
    /// True when any weight changed.
    pub changed: bool,
}

fn limit_step(old: f64, new: f64, step: f64) -> f64 {
    if old > 0.0 {
        new.clamp(old / step, old * step)
    } else {
        new
    }
}

/// Eq. 29: S_{3+a} = ξ_S / (ω_a^max − max_t |ω_a(t)|), the margin floored at
/// `min_margin_fraction · ω_a^max`, step-limited.
pub fn s_update(
    s_old: &[f64],
    rec: &RunRecord,
    limits: &Limits,
    xi_s: f64,
    spec: &AdaptationSpec,
) -> Vec<f64> {
    let mut s = s_old.to_vec();
    if xi_s <= 0.0 {
        return s;
    }
    for a in 0..3 {
        let peak = rec.base_rate.iter().fold(0.0f64, |m, w| m.max(w[a].abs()));
        let wmax = limits.base_rate_max[a];
        let margin = (wmax - peak).max(spec.min_margin_fraction * wmax);
        s[3 + a] = limit_step(s_old[3 + a], xi_s / margin, spec.r_max_step);
    }
    s
}

/// Eq. 30 per joint on the run's worst margin:
/// R_ii = ξ_R / min_t min{(τ_i(t) − u_i^min)², (u_i^max − τ_i(t))²}, the margin floored at
/// `min_margin_fraction · (u_max − u_min)`, step-limited.
pub fn r_update(
    r_old: &[f64],
    rec: &RunRecord,
    limits: &Limits,
    xi_r: f64,
    spec: &AdaptationSpec,
) -> Vec<f64> {
    let mut r = r_old.to_vec();
    if xi_r <= 0.0 {
        return r;
    }
    let applied = rec.tau.len().saturating_sub(1).max(1).min(rec.tau.len());
    for i in 0..r.len() {
        let (lo, hi) = (limits.u_min[i], limits.u_max[i]);
        let mut margin = f64::INFINITY;
        for tau in &rec.tau[..applied] {
            margin = margin.min((tau[i] - lo).min(hi - tau[i]));
        }
        let margin = margin.max(spec.min_margin_fraction * (hi - lo));
        r[i] = limit_step(r_old[i], xi_r / (margin * margin), spec.r_max_step);
    }
    r
}

/// One adaptation step of the Fig. 2 loop from a run and its constraint report.
#[allow(clippy::too_many_arguments)]
pub fn adapt(
    w: &PlanWeights,
    rec: &RunRecord,
    report: &ConstraintReport,
    limits: &Limits,
    xi_s: f64,
    xi_r: f64,
    spec: &AdaptationSpec,
) -> (PlanWeights, AdaptationNote) {
    let mut note = AdaptationNote::default();
    let s = s_update(&w.s, rec, limits, xi_s, spec);
    let r = r_update(&w.r, rec, limits, xi_r, spec);
    let tracking_failed = [ConstraintKind::EePosition, ConstraintKind::EeOrientation]
        .iter()
        .any(|&k| report.get(k, 0).is_some_and(|c| !c.satisfied()));
    let q = if tracking_failed {
        note.lines.push(format!(
            "tracking failed: Q raised by ×{}",
            spec.q_raise_factor
        ));
        w.q.iter().map(|x| x * spec.q_raise_factor).collect()
    } else {
        w.q.clone()
    };
    if s != w.s {
        note.lines.push(format!(
            "S (eq. 29) angular diag: [{:.3e}, {:.3e}, {:.3e}] → [{:.3e}, {:.3e}, {:.3e}]",
            w.s[3], w.s[4], w.s[5], s[3], s[4], s[5]
        ));
    }
    if r != w.r {
        let fmt = |v: &[f64]| {
            v.iter()
                .map(|x| format!("{x:.3e}"))
                .collect::<Vec<_>>()
                .join(", ")
        };
        note.lines
            .push(format!("R (eq. 30) diag: [{}] → [{}]", fmt(&w.r), fmt(&r)));
    }
    let out = PlanWeights { q, r, s };
    note.changed = out != *w;
    (out, note)
}
