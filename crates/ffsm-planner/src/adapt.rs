//! Weight adaptation between planning iterations (paper eq. 29 for S, eq. 30 for R, Q raised where tracking fails), done on whole-run worst cases — or, for eq. 30, along the previous run's torque profile smoothed into a time-varying R(t) — with step limits so that it neither chatters nor overshoots the way a per-step eq. 30 does (docs/reproduction.md, "Design decisions").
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

/// Eq. 30 along the run: the time-varying R(t_k) for the next run from the previous run's torque
/// profile τ(t_k). Per joint i and sample k the margin
/// m_i(k) = min{τ_i(t_k) − u_i^min, u_i^max − τ_i(t_k)}, floored at
/// `min_margin_fraction · (u_max − u_min)`, is smoothed over `window` samples: a running minimum
/// (so a peak's small margin covers the window around it and R is already up when the torque
/// nears the limit, instead of jumping one step late as the per-step eq. 30 does) then a
/// running mean of the same width (no steps in R); R_ii(t_k) = ξ_R / m̃_i(k)², step-limited
/// sample by sample to a factor `r_max_step` of the previous R(t_k) (`previous.r_at(k)`). The
/// last sample (its torque is not applied) repeats the one before. Returns one diag R per
/// sample of `rec`.
pub fn r_profile_update(
    previous: &PlanWeights,
    rec: &RunRecord,
    limits: &Limits,
    xi_r: f64,
    spec: &AdaptationSpec,
    window: usize,
) -> Vec<Vec<f64>> {
    let len = rec.tau.len();
    let n = previous.r.len();
    let mut out = vec![vec![0.0; n]; len];
    if len == 0 {
        return out;
    }
    let half = window / 2;
    let applied = len.saturating_sub(1).max(1);
    let mut margin = vec![0.0; len];
    let mut smooth_min = vec![0.0; len];
    for i in 0..n {
        let (lo, hi) = (limits.u_min[i], limits.u_max[i]);
        let floor = spec.min_margin_fraction * (hi - lo);
        for (k, m) in margin.iter_mut().enumerate() {
            let tau = rec.tau[k.min(applied - 1)][i];
            *m = (tau - lo).min(hi - tau).max(floor);
        }
        // running minimum over [k − half, k + half] (monotone deque, O(len))
        let mut dq: std::collections::VecDeque<usize> = std::collections::VecDeque::new();
        let mut next = 0;
        for k in 0..len {
            let right = (k + half).min(len - 1);
            while next <= right {
                while dq.back().is_some_and(|&j| margin[j] >= margin[next]) {
                    dq.pop_back();
                }
                dq.push_back(next);
                next += 1;
            }
            while dq.front().is_some_and(|&j| j + half < k) {
                dq.pop_front();
            }
            smooth_min[k] = dq.front().map_or(margin[k], |&j| margin[j]);
        }
        // running mean of the same width (prefix sums)
        let mut prefix = vec![0.0; len + 1];
        for k in 0..len {
            prefix[k + 1] = prefix[k] + smooth_min[k];
        }
        for (k, r) in out.iter_mut().enumerate() {
            let (a, b) = (k.saturating_sub(half), (k + half).min(len - 1));
            let m = (prefix[b + 1] - prefix[a]) / (b + 1 - a) as f64;
            let old = previous.r_at(k)[i];
            r[i] = limit_step(old, xi_r / (m * m), spec.r_max_step);
        }
    }
    out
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
    let window = spec
        .time_varying_r_window_s
        .filter(|_| xi_r > 0.0 && rec.t.len() >= 2)
        .map(|w| ((w / (rec.t[1] - rec.t[0])).round() as usize).max(1));
    let (r, r_profile) = match window {
        Some(win) => {
            let p = r_profile_update(w, rec, limits, xi_r, spec, win);
            let mut top = vec![0.0f64; w.r.len()];
            for rk in &p {
                for (t, x) in top.iter_mut().zip(rk) {
                    *t = t.max(*x);
                }
            }
            (top, Some(p))
        }
        None => (r_update(&w.r, rec, limits, xi_r, spec), None),
    };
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
    if let Some(p) = &r_profile {
        let lo: Vec<String> = (0..w.r.len())
            .map(|i| {
                let m = p.iter().map(|rk| rk[i]).fold(f64::INFINITY, f64::min);
                format!("{m:.3e}")
            })
            .collect();
        note.lines.push(format!(
            "R(t) (eq. 30 along the run, window {} s): per joint from [{}] to [{}]",
            spec.time_varying_r_window_s.unwrap_or_default(),
            lo.join(", "),
            r.iter()
                .map(|x| format!("{x:.3e}"))
                .collect::<Vec<_>>()
                .join(", ")
        ));
    } else if r != w.r {
        let fmt = |v: &[f64]| {
            v.iter()
                .map(|x| format!("{x:.3e}"))
                .collect::<Vec<_>>()
                .join(", ")
        };
        note.lines
            .push(format!("R (eq. 30) diag: [{}] → [{}]", fmt(&w.r), fmt(&r)));
    }
    let out = PlanWeights { q, r, s, r_profile };
    note.changed = out != *w;
    (out, note)
}
