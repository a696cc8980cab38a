//! Point-to-point time profiles (linear, cubic, quintic) and joint-space trajectories: polynomial moves between configurations and sampled trajectories (from IK) with exact values at the samples.

use crate::file::Profile;

impl Profile {
    /// s(τ), ṡ(τ) = ds/dτ, s̈(τ) = d²s/dτ² for τ clamped to [0, 1].
    ///
    /// Cubic: s = 3τ² − 2τ³ (s(0) = 0, s(1) = 1, s'(0) = s'(1) = 0). Quintic: s = 10τ³ − 15τ⁴ + 6τ⁵
    /// (additionally s''(0) = s''(1) = 0). Outside [0, 1] the profile is at rest at its end value
    /// (zero derivatives; for `Linear` this makes the velocity jump at the ends).
    pub fn eval(self, tau: f64) -> (f64, f64, f64) {
        if tau <= 0.0 {
            return (0.0, 0.0, 0.0);
        }
        if tau >= 1.0 {
            return (1.0, 0.0, 0.0);
        }
        let t = tau;
        match self {
            Profile::Linear => (t, 1.0, 0.0),
            Profile::Cubic => (t * t * (3.0 - 2.0 * t), 6.0 * t * (1.0 - t), 6.0 - 12.0 * t),
            Profile::Quintic => {
                let t2 = t * t;
                let t3 = t2 * t;
                (
                    t3 * (10.0 - 15.0 * t + 6.0 * t2),
                    30.0 * t2 * (1.0 - 2.0 * t + t2),
                    60.0 * t * (1.0 - 3.0 * t + 2.0 * t2),
                )
            }
        }
    }

    /// Largest |ds/dτ| over [0, 1] (1, 1.5, 1.875).
    pub fn peak_rate(self) -> f64 {
        match self {
            Profile::Linear => 1.0,
            Profile::Cubic => 1.5,
            Profile::Quintic => 1.875,
        }
    }
}

/// A joint-space trajectory q(t), q̇(t), q̈(t). `Sync`, so that the re-planning can sample it
/// from two threads at once.
pub trait JointTrajectory: Sync {
    /// Number of joints.
    fn dof(&self) -> usize;
    /// Writes q, q̇, q̈ at time t (each of length `dof()`).
    fn sample(&self, t: f64, q: &mut [f64], qd: &mut [f64], qdd: &mut [f64]);
}

/// A point-to-point joint move q(t) = q₀ + s((t − t₀)/T)(q₁ − q₀), at rest before t₀ and after
/// t₀ + T.
#[derive(Debug, Clone, PartialEq)]
pub struct PolynomialMove {
    /// Start configuration (rad).
    pub q0: Vec<f64>,
    /// Goal configuration (rad).
    pub q1: Vec<f64>,
    /// Start time (s).
    pub t0: f64,
    /// Duration T (s), > 0.
    pub duration: f64,
    /// Time profile.
    pub profile: Profile,
}

impl JointTrajectory for PolynomialMove {
    fn dof(&self) -> usize {
        self.q0.len()
    }

    fn sample(&self, t: f64, q: &mut [f64], qd: &mut [f64], qdd: &mut [f64]) {
        let tau = (t - self.t0) / self.duration;
        let (s, sd, sdd) = self.profile.eval(tau);
        let inv_t = 1.0 / self.duration;
        for i in 0..self.q0.len() {
            let d = self.q1[i] - self.q0[i];
            q[i] = self.q0[i] + s * d;
            qd[i] = sd * d * inv_t;
            qdd[i] = sdd * d * inv_t * inv_t;
        }
    }
}

/// A trajectory given at uniformly spaced samples t_k = t₀ + k h (from IK): q, q̇, q̈ are exact at
/// the samples and linearly interpolated in between; constant (last sample, q̇ and q̈ as stored)
/// outside the range.
#[derive(Debug, Clone, PartialEq)]
pub struct SampledTrajectory {
    /// First sample time.
    pub t0: f64,
    /// Sample spacing h > 0.
    pub h: f64,
    /// q at the samples.
    pub q: Vec<Vec<f64>>,
    /// q̇ at the samples.
    pub qd: Vec<Vec<f64>>,
    /// q̈ at the samples.
    pub qdd: Vec<Vec<f64>>,
}

impl JointTrajectory for SampledTrajectory {
    fn dof(&self) -> usize {
        self.q.first().map_or(0, Vec::len)
    }

    fn sample(&self, t: f64, q: &mut [f64], qd: &mut [f64], qdd: &mut [f64]) {
        let last = self.q.len().saturating_sub(1);
        let x = ((t - self.t0) / self.h).max(0.0);
        let k = (x.floor() as usize).min(last);
        let w = if k >= last { 0.0 } else { x - k as f64 };
        let k1 = (k + 1).min(last);
        for i in 0..self.dof() {
            q[i] = self.q[k][i] * (1.0 - w) + self.q[k1][i] * w;
            qd[i] = self.qd[k][i] * (1.0 - w) + self.qd[k1][i] * w;
            qdd[i] = self.qdd[k][i] * (1.0 - w) + self.qdd[k1][i] * w;
        }
    }
}
