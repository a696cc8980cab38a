//! The diagonal cost weights of one planning iteration (paper eq. 9): Q over the joint state, R over the joint efforts, S over the base twist.

/// Diagonal weights of one planning iteration (paper eq. 9): Q over [q; q̇] (2n), R over τ (n),
/// S over the base twist `[v; ω]` in base axes (6).
#[derive(Debug, Clone, PartialEq)]
pub struct PlanWeights {
    /// diag Q.
    pub q: Vec<f64>,
    /// diag R.
    pub r: Vec<f64>,
    /// diag S.
    pub s: Vec<f64>,
}

impl PlanWeights {
    /// Constant diagonal weights.
    pub fn constant(q: Vec<f64>, r: Vec<f64>, s: Vec<f64>) -> PlanWeights {
        PlanWeights { q, r, s }
    }
}
