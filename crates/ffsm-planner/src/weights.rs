//! The diagonal cost weights of one planning iteration (paper eq. 9): Q over the joint state, R over the joint efforts (constant, or a time-varying R(t) of eq. 30), S over the base twist.

/// Diagonal weights of one planning iteration (paper eq. 9): Q over [q; q̇] (2n), R over τ (n),
/// S over the base twist `[v; ω]` in base axes (6).
#[derive(Debug, Clone, PartialEq)]
pub struct PlanWeights {
    /// diag Q.
    pub q: Vec<f64>,
    /// diag R (with `r_profile`: the profile's largest entry per joint, for reports).
    pub r: Vec<f64>,
    /// diag S.
    pub s: Vec<f64>,
    /// A time-varying diag R(t_k), one entry per grid sample of the run (paper eq. 30 evaluated
    /// along the previous run's torque, `crate::adapt::r_profile_update`); `None`: R is `r`
    /// throughout.
    pub r_profile: Option<Vec<Vec<f64>>>,
}

impl PlanWeights {
    /// Constant diagonal weights.
    pub fn constant(q: Vec<f64>, r: Vec<f64>, s: Vec<f64>) -> PlanWeights {
        PlanWeights {
            q,
            r,
            s,
            r_profile: None,
        }
    }

    /// diag R at grid sample `k` (the profile's entry, the last one past its end, or `r`).
    pub fn r_at(&self, k: usize) -> &[f64] {
        match &self.r_profile {
            Some(p) if !p.is_empty() => &p[k.min(p.len() - 1)],
            _ => &self.r,
        }
    }
}
