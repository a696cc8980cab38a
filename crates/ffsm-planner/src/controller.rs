//! Controllers of the closed loop: the `Controller` trait, the SDRE tracking controller on the reduced model (paper eq. 8, 12-15, 24, via ffsm-sdre), a computed-torque PD baseline (an ablation, not the paper's method) and open-loop feed-forward (a reference for the robustness study).

use crate::PlannerError;
use crate::desired::DesiredMotion;
use crate::file::{ControllerSpec, PenaltySpec, SdreGainSpec};
use crate::weights::PlanWeights;
use ffsm_dynamics::{Data, FloatingState, Model, free_floating_terms};
use ffsm_sdre::{
    ArmFactorization, CostateSweep, DesiredSample, Expansion, FreeFloatingArm, PointwiseOptions,
    PointwiseSdre, RecenterPolicy, SdcSystem, SdreGain, TaylorOptions, TaylorSdre, TorquePenalty,
    TrackingLaw, Weights,
};
use ffsm_spatial::Transform;
use nalgebra::{DMatrix, DVector};
use std::sync::{Arc, Mutex};

/// Re-centering threshold of the Taylor-series gain along a planned path: a new expansion point
/// (and L₀) when max(‖ΔA‖/‖A_cl‖, ‖ΔB‖/‖B₀‖) exceeds it. On ffsm7 an order-1 expansion kept
/// about one point for a whole 120 s move diverges; 0.01 re-centres about every 0.25° and keeps
/// the order-1 loop as accurate as the exact SDRE (docs/theory.md §6).
pub const TAYLOR_RECENTER_THRESHOLD: f64 = 0.01;

/// What a controller is, for reports (`summary.json` key `controller`).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ControllerInfo {
    /// "sdre-exact", "sdre-taylor" or "computed-torque-pd (baseline)".
    pub kind: String,
    /// Taylor order N, if any.
    pub order: Option<usize>,
    /// Costate feed-forward used.
    pub feedforward: bool,
    /// One-line description.
    pub description: String,
}

/// A joint-torque controller for the closed loop. The truth is the full free-floating
/// simulator; the controller sees the actual state and the desired motion.
pub trait Controller {
    /// Identification for reports.
    fn info(&self) -> ControllerInfo;
    /// True when the controller uses the cost weights (so re-running with adapted weights can
    /// change the result); the planning loop stops after one run otherwise.
    fn uses_weights(&self) -> bool {
        true
    }
    /// Called once before each closed-loop run with that run's weights (default: nothing to
    /// prepare, for controllers that keep no per-run state).
    fn prepare(
        &mut self,
        model: &Model,
        desired: &DesiredMotion,
        weights: &PlanWeights,
    ) -> Result<(), PlannerError> {
        let _ = (model, desired, weights);
        Ok(())
    }
    /// Shifts the reference the controller tracks by (Δq, Δq̇) from the next `control` on: the
    /// closed loop's end-effector outer loop
    /// (`closed_loop::LoopOptions::ee_feedback_gain`). Default: ignored (a controller
    /// without feedback has no reference to shift).
    fn set_reference_offset(&mut self, dq: &[f64], dqd: &[f64]) {
        let _ = (dq, dqd);
    }
    /// Writes the torque for grid sample `k` (time `desired.t[k]`) at the actual `state`.
    fn control(
        &mut self,
        model: &Model,
        desired: &DesiredMotion,
        k: usize,
        state: &FloatingState,
        tau: &mut DVector<f64>,
    ) -> Result<(), PlannerError>;
}

/// Builds the controller a scenario asks for.
pub fn from_spec(
    model: &Model,
    spec: &ControllerSpec,
) -> Result<Box<dyn Controller>, PlannerError> {
    build(model, spec, None)
}

/// [`from_spec`] with an SDRE controller that takes its prepared state from `cache` when an
/// earlier run prepared the same inputs, and leaves its own there otherwise
/// ([`PreparedSdreCache`]); the other controllers keep no prepared state and ignore it.
pub fn from_spec_shared(
    model: &Model,
    spec: &ControllerSpec,
    cache: &Arc<PreparedSdreCache>,
) -> Result<Box<dyn Controller>, PlannerError> {
    build(model, spec, Some(cache))
}

fn build(
    model: &Model,
    spec: &ControllerSpec,
    cache: Option<&Arc<PreparedSdreCache>>,
) -> Result<Box<dyn Controller>, PlannerError> {
    Ok(match spec {
        ControllerSpec::ComputedTorquePd {
            natural_frequency,
            damping_ratio,
        } => Box::new(ComputedTorquePd::new(
            model,
            *natural_frequency,
            *damping_ratio,
        )),
        ControllerSpec::Sdre {
            gain,
            feedforward,
            penalty,
            gain_update_period,
        } => {
            let mut c =
                SdreController::new(model, *gain, *feedforward, *penalty, *gain_update_period)?;
            c.shared = cache.cloned();
            Box::new(c)
        }
        ControllerSpec::OpenLoop => Box::new(OpenLoopFeedForward),
    })
}

/// Reference: the tracked path's reduced inverse-dynamics torque τ_des(t_k) =
/// H*(q_des) q̈_des + c*(q_des, q̇_des) (paper eq. 5, [`DesiredMotion::tau`]) applied open loop.
/// On the model it was computed with it reproduces the path up to the integration error; under
/// model error nothing corrects the drift, which is what the robustness study measures against
/// the feedback laws. It ignores the weights and the state.
#[derive(Debug, Clone, Copy, Default)]
pub struct OpenLoopFeedForward;

impl Controller for OpenLoopFeedForward {
    fn info(&self) -> ControllerInfo {
        ControllerInfo {
            kind: "open-loop feed-forward (reference)".into(),
            order: None,
            feedforward: true,
            description: "the path's inverse-dynamics torque applied open loop, no feedback".into(),
        }
    }

    fn uses_weights(&self) -> bool {
        false
    }

    fn control(
        &mut self,
        _model: &Model,
        desired: &DesiredMotion,
        k: usize,
        _state: &FloatingState,
        tau: &mut DVector<f64>,
    ) -> Result<(), PlannerError> {
        tau.copy_from(&desired.tau[k]);
        Ok(())
    }
}

/// Baseline: computed torque along the desired path with PD on the joint error,
/// τ = H*(q)(q̈_d + K_d(q̇_d − q̇) + K_p(q_d − q)) + c*(q, q̇), K_p = ω², K_d = 2ζω (reduced
/// model, paper eq. 5). It ignores the weights: a reference point for the SDRE planner.
#[derive(Debug, Clone)]
pub struct ComputedTorquePd {
    data: Data,
    kp: f64,
    kd: f64,
    acc: DVector<f64>,
    /// Reference offset (Δq; Δq̇) of the end-effector outer loop.
    offset: DVector<f64>,
}

impl ComputedTorquePd {
    /// With error dynamics ë + 2ζω ė + ω² e = 0.
    pub fn new(model: &Model, natural_frequency: f64, damping_ratio: f64) -> Self {
        ComputedTorquePd {
            data: Data::new(model),
            kp: natural_frequency * natural_frequency,
            kd: 2.0 * damping_ratio * natural_frequency,
            acc: DVector::zeros(model.nq()),
            offset: DVector::zeros(2 * model.nq()),
        }
    }
}

impl Controller for ComputedTorquePd {
    fn info(&self) -> ControllerInfo {
        ControllerInfo {
            kind: "computed-torque-pd (baseline)".into(),
            order: None,
            feedforward: true,
            description: format!(
                "baseline computed torque + PD, K_p = {:.4} 1/s², K_d = {:.4} 1/s",
                self.kp, self.kd
            ),
        }
    }

    fn uses_weights(&self) -> bool {
        false
    }

    fn prepare(
        &mut self,
        _model: &Model,
        _desired: &DesiredMotion,
        _weights: &PlanWeights,
    ) -> Result<(), PlannerError> {
        self.offset.fill(0.0);
        Ok(())
    }

    fn set_reference_offset(&mut self, dq: &[f64], dqd: &[f64]) {
        let n = dq.len().min(self.offset.len() / 2);
        for i in 0..n {
            self.offset[i] = dq[i];
            self.offset[n + i] = dqd[i];
        }
    }

    fn control(
        &mut self,
        model: &Model,
        desired: &DesiredMotion,
        k: usize,
        state: &FloatingState,
        tau: &mut DVector<f64>,
    ) -> Result<(), PlannerError> {
        let t = desired.t[k];
        free_floating_terms(
            model,
            &mut self.data,
            &state.base_pose(),
            state.q.as_slice(),
            state.qd.as_slice(),
            0,
        )
        .map_err(PlannerError::dynamics("computed-torque control", Some(t)))?;
        let n = state.q.len();
        for i in 0..n {
            self.acc[i] = desired.qdd[k][i]
                + self.kd * (desired.qd[k][i] + self.offset[n + i] - state.qd[i])
                + self.kp * (desired.q[k][i] + self.offset[i] - state.q[i]);
        }
        tau.gemv(1.0, &self.data.ff.h_star, &self.acc, 0.0);
        *tau += &self.data.ff.c_star;
        Ok(())
    }
}

#[derive(Clone)]
enum Gain {
    Exact(Box<PointwiseSdre>),
    Taylor(Box<TaylorSdre>),
}

impl Gain {
    fn as_dyn(&mut self) -> &mut dyn SdreGain {
        match self {
            Gain::Exact(g) => g.as_mut(),
            Gain::Taylor(g) => g.as_mut(),
        }
    }
}

/// The SDRE tracking controller on the reduced model, a thin adapter over ffsm-sdre's
/// The planned trajectory of the total-torque law on the sweep's grid (states x*, torques τ*)
/// and the deviation-penalty law that tracks it.
type Planned = (Vec<DVector<f64>>, Vec<DVector<f64>>, TrackingLaw);

/// [`TrackingLaw`] with gain hold: u = u_ref + R⁻¹B(X)ᵀ(K(X) e + λ_ff), e = X_des − X (paper
/// eq. 8, 12, 14), K from the exact pointwise SDRE (eq. 15) or the Taylor series (eq. 16-24),
/// λ_ff from a backward costate sweep along the desired path when `feedforward`
/// (ffsm_sdre::CostateSweep), u_ref = τ_des for the deviation penalty and 0 for the paper's
/// total-torque penalty uᵀRu (eq. 9). With the total-torque penalty and the feed-forward, the
/// trajectory x* the sweep plans on the frozen models is realized on the true system instead:
/// u = τ* + R⁻¹B(X)ᵀK(X)(x* − X), τ* = H*(q*) q̈* + c*(q*, q̇*) (eq. 5), because the frozen
/// model's feed-forward torque applied open loop diverged at larger R (docs/theory.md §3,
/// "Realizing the planned trajectory"). The gain is updated every `gain_update_period` steps and
/// held in between (the law itself runs every step); with period 1 and the Taylor gain of order
/// 1, each step takes the fast Schur-coordinate path that never forms K.
pub struct SdreController {
    gain_spec: SdreGainSpec,
    feedforward: bool,
    sys: FreeFloatingArm,
    gain: Option<Gain>,
    sweep: Option<CostateSweep>,
    law: TrackingLaw,
    /// With the total-torque penalty and the feed-forward: the trajectory the law plans on the
    /// frozen models (state x*, exact reduced inverse-dynamics torque τ* of its ẋ*) and the
    /// deviation-penalty law that tracks it (docs/theory.md §3, "Realizing the planned
    /// trajectory").
    planned: Option<Planned>,
    /// τ* at the current step (interpolated), preallocated.
    tau_ref: DVector<f64>,
    /// The run's time-varying diag R(t_k) (paper eq. 30 along the run), if any.
    r_profile: Option<Vec<Vec<f64>>>,
    /// The diag R last set in the gain, and the matrix buffer.
    r_set: Vec<f64>,
    r_mat: DMatrix<f64>,
    /// Reference offset (Δq; Δq̇) of the end-effector outer loop.
    offset: DVector<f64>,
    x: DVector<f64>,
    x_des: DVector<f64>,
    lam: DVector<f64>,
    /// Prepared states shared with other runs ([`from_spec_shared`]), if any.
    shared: Option<Arc<PreparedSdreCache>>,
}

/// What [`SdreController`]'s `prepare` reads: the controller's model and settings, the run's
/// weights and the tracked path (times, joint positions and rates, torques, grid step). Two
/// runs with equal keys prepare the same state.
#[derive(Clone, PartialEq)]
struct PrepKey {
    model: Model,
    gain: SdreGainSpec,
    feedforward: bool,
    penalty: TorquePenalty,
    period: usize,
    weights: PlanWeights,
    dt: f64,
    t: Vec<f64>,
    q: Vec<DVector<f64>>,
    qd: Vec<DVector<f64>>,
    tau: Vec<DVector<f64>>,
}

/// The state `prepare` leaves in an [`SdreController`]: the gain after the sweep, the sweep or
/// the planned trajectory with its tracking law, and the run's R.
#[derive(Clone)]
struct Prepared {
    gain: Gain,
    sweep: Option<CostateSweep>,
    planned: Option<Planned>,
    r_profile: Option<Vec<Vec<f64>>>,
    r_set: Vec<f64>,
}

/// Most prepared states a [`PreparedSdreCache`] keeps (the oldest goes first).
const PREPARED_CACHE_CAPACITY: usize = 8;

/// Prepared states of the SDRE controller shared between closed-loop runs: the costate sweep
/// along the tracked path, the trajectory it plans and the gain's state after it are a function
/// of the controller's model, its settings, the weights and the path alone, not of the truth
/// the run simulates. Runs that differ only in the truth (the robustness study's perturbations,
/// or an end-effector outer loop on top) prepare once; the others find the state of the first
/// and continue from a copy of it, so that their results are bit for bit those of a fresh
/// preparation. Thread-safe; two runs that miss at the same time both prepare, and one copy is
/// kept. At most [`PREPARED_CACHE_CAPACITY`] states are held.
#[derive(Default)]
pub struct PreparedSdreCache {
    entries: Mutex<Vec<(PrepKey, Arc<Prepared>)>>,
    hits: Mutex<usize>,
}

impl std::fmt::Debug for PreparedSdreCache {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("PreparedSdreCache")
            .field("entries", &self.lock_entries().len())
            .field("hits", &self.hits())
            .finish()
    }
}

impl PreparedSdreCache {
    /// An empty cache.
    pub fn new() -> Self {
        Self::default()
    }

    /// How many preparations were taken from the cache.
    pub fn hits(&self) -> usize {
        *self.hits.lock().unwrap_or_else(|e| e.into_inner())
    }

    fn lock_entries(&self) -> std::sync::MutexGuard<'_, Vec<(PrepKey, Arc<Prepared>)>> {
        self.entries.lock().unwrap_or_else(|e| e.into_inner())
    }

    fn get(&self, key: &PrepKey) -> Option<Arc<Prepared>> {
        let found = self
            .lock_entries()
            .iter()
            .find(|(k, _)| k == key)
            .map(|(_, p)| Arc::clone(p));
        if found.is_some() {
            *self.hits.lock().unwrap_or_else(|e| e.into_inner()) += 1;
        }
        found
    }

    fn insert(&self, key: PrepKey, p: Prepared) {
        let mut e = self.lock_entries();
        if e.iter().any(|(k, _)| *k == key) {
            return;
        }
        if e.len() >= PREPARED_CACHE_CAPACITY {
            e.remove(0);
        }
        e.push((key, Arc::new(p)));
    }
}

impl SdreController {
    /// A controller with the given gain kind and options (weights come with `prepare`).
    ///
    /// The SDC system is `ffsm_sdre::FreeFloatingArm` with the Coriolis factorization and the
    /// base pose fixed at the identity: its output C(X) X = J_bm(q) q̇ is then the base twist in
    /// **base axes**, a function of X = [q; q̇] alone as paper eq. 10 requires (the Σ_I-axes
    /// twist would also depend on the base attitude, which is not part of X). The metrics'
    /// S term (eq. 9) uses the same base-axes twist.
    pub fn new(
        model: &Model,
        gain: SdreGainSpec,
        feedforward: bool,
        penalty: PenaltySpec,
        gain_update_period: usize,
    ) -> Result<Self, PlannerError> {
        let n = model.nq();
        let sys = FreeFloatingArm::new(
            model.clone(),
            Transform::identity(),
            ArmFactorization::Coriolis,
        )
        .map_err(PlannerError::sdre("building the SDC form of the arm", None))?;
        let penalty = match penalty {
            PenaltySpec::Deviation => TorquePenalty::Deviation,
            PenaltySpec::Total => TorquePenalty::Total,
        };
        let law = TrackingLaw::with_gain_hold(2 * n, n, penalty, gain_update_period)
            .map_err(PlannerError::sdre("building the tracking law", None))?;
        Ok(SdreController {
            gain_spec: gain,
            feedforward,
            sys,
            gain: None,
            sweep: None,
            planned: None,
            tau_ref: DVector::zeros(n),
            r_profile: None,
            r_set: vec![0.0; n],
            r_mat: DMatrix::zeros(n, n),
            offset: DVector::zeros(2 * n),
            law,
            x: DVector::zeros(2 * n),
            x_des: DVector::zeros(2 * n),
            lam: DVector::zeros(2 * n),
            shared: None,
        })
    }

    /// The preparation itself: the sampling check of the held loop, the gain, and with the
    /// feed-forward the costate sweep (and, with the total-torque penalty, the trajectory it
    /// plans and its inverse-dynamics torques).
    fn prepare_fresh(
        &mut self,
        desired: &DesiredMotion,
        weights: &PlanWeights,
    ) -> Result<(), PlannerError> {
        let n = self.sys.input_dim();
        let weights_with = |r: &[f64]| {
            Weights::new(
                2 * n,
                n,
                6,
                DMatrix::from_diagonal(&DVector::from_column_slice(&weights.q)),
                DMatrix::from_diagonal(&DVector::from_column_slice(r)),
                DMatrix::from_diagonal(&DVector::from_column_slice(&weights.s)),
            )
            .map_err(PlannerError::sdre("setting the weights", None))
        };
        self.r_profile = weights.r_profile.clone().filter(|p| !p.is_empty());
        if let Some(p) = &self.r_profile {
            if self.gain_spec != SdreGainSpec::Exact {
                return Err(PlannerError::InvalidArgument {
                    name: "weights.adaptation.time_varying_r_window_s",
                    reason: "a time-varying R(t) needs the exact pointwise SDRE (controller gain: Exact); the Taylor series expands about one weight set".into(),
                });
            }
            if self.feedforward && self.law.penalty() != TorquePenalty::Total {
                return Err(PlannerError::InvalidArgument {
                    name: "weights.adaptation.time_varying_r_window_s",
                    reason: "a time-varying R(t) with the costate feed-forward is built for the total-torque penalty (penalty: Total)".into(),
                });
            }
            // the sampling check with the smallest R of the profile per joint: the fastest gains
            let mut lo = p[0].clone();
            for rk in p {
                for (l, x) in lo.iter_mut().zip(rk) {
                    *l = l.min(*x);
                }
            }
            check_held_loop(&mut self.sys, &weights_with(&lo)?, desired)?;
        }
        let w = weights_with(weights.r_at(0))?;
        self.r_set.copy_from_slice(weights.r_at(0));
        if self.r_profile.is_none() {
            check_held_loop(&mut self.sys, &w, desired)?;
        }
        let x0 = desired.state(0);
        let mut gain = match self.gain_spec {
            SdreGainSpec::Exact => Gain::Exact(Box::new(
                PointwiseSdre::new(&self.sys, w, PointwiseOptions::default())
                    .map_err(PlannerError::sdre("building the pointwise SDRE", None))?,
            )),
            SdreGainSpec::Taylor(order) => Gain::Taylor(Box::new(
                TaylorSdre::new(
                    &mut self.sys,
                    w,
                    &x0,
                    TaylorOptions {
                        order,
                        recenter: Some(RecenterPolicy {
                            threshold: TAYLOR_RECENTER_THRESHOLD,
                        }),
                        ..TaylorOptions::default()
                    },
                    Expansion::General,
                )
                .map_err(PlannerError::sdre("building the Taylor-series SDRE", None))?,
            )),
        };
        self.sweep = if self.feedforward {
            // The sweep runs on a subsampled grid (every `period` samples) to match the gain hold.
            let samples: Vec<DesiredSample> = (0..desired.len())
                .step_by(self.law.gain_update_period())
                .map(|k| DesiredSample {
                    t: desired.t[k],
                    x: desired.state(k),
                    u: desired.tau[k].clone(),
                })
                .collect();
            self.planned = None;
            let schedule: Option<Vec<DMatrix<f64>>> = self.r_profile.as_ref().map(|_| {
                (0..desired.len())
                    .step_by(self.law.gain_update_period())
                    .map(|k| DMatrix::from_diagonal(&DVector::from_column_slice(weights.r_at(k))))
                    .collect()
            });
            let sweep = if samples.len() < 2 {
                None
            } else if self.law.penalty() == TorquePenalty::Total {
                let (sweep, pred) = CostateSweep::compute_with_prediction_scheduled(
                    &mut self.sys,
                    gain.as_dyn(),
                    &samples,
                    TorquePenalty::Total,
                    &desired.state(0),
                    schedule.as_deref(),
                )
                .map_err(PlannerError::sdre("the costate sweep", None))?;
                if schedule.is_some() {
                    // the run starts from R(t_0) again
                    gain.as_dyn()
                        .set_input_weight(&DMatrix::from_diagonal(&DVector::from_column_slice(
                            weights.r_at(0),
                        )))
                        .map_err(PlannerError::sdre("setting R(t_0)", None))?;
                }
                // τ* = H*(q*) q̈* + c*(q*, q̇*): the torque that makes the true reduced dynamics
                // follow the planned trajectory (eq. 5)
                let mut data = Data::new(self.sys.model());
                let mut taus = Vec::with_capacity(pred.x.len());
                for (k, (x, xd)) in pred.x.iter().zip(&pred.xdot).enumerate() {
                    let (q, qd) = (x.rows(0, n).clone_owned(), x.rows(n, n).clone_owned());
                    free_floating_terms(
                        self.sys.model(),
                        &mut data,
                        &Transform::identity(),
                        q.as_slice(),
                        qd.as_slice(),
                        0,
                    )
                    .map_err(PlannerError::dynamics(
                        "the inverse dynamics of the planned trajectory",
                        Some(samples[k].t),
                    ))?;
                    let ff = &data.ff;
                    taus.push(&ff.h_star * xd.rows(n, n) + &ff.c_star);
                }
                let track = TrackingLaw::with_gain_hold(
                    2 * n,
                    n,
                    TorquePenalty::Deviation,
                    self.law.gain_update_period(),
                )
                .map_err(PlannerError::sdre("building the tracking law", None))?;
                check_planned(&pred.x, &samples, n)?;
                self.planned = Some((pred.x, taus, track));
                // λ_ff is in the planned trajectory; the law does not read it again
                drop(sweep);
                None
            } else {
                Some(
                    CostateSweep::compute(
                        &mut self.sys,
                        gain.as_dyn(),
                        &samples,
                        self.law.penalty(),
                    )
                    .map_err(PlannerError::sdre("the costate sweep", None))?,
                )
            };
            if let Gain::Exact(g) = &mut gain {
                g.reset_warm_start();
            }
            sweep
        } else {
            None
        };
        self.gain = Some(gain);
        Ok(())
    }

    /// The key of a preparation with these inputs.
    fn prep_key(&self, desired: &DesiredMotion, weights: &PlanWeights) -> PrepKey {
        PrepKey {
            model: self.sys.model().clone(),
            gain: self.gain_spec,
            feedforward: self.feedforward,
            penalty: self.law.penalty(),
            period: self.law.gain_update_period(),
            weights: weights.clone(),
            dt: desired.dt,
            t: desired.t.clone(),
            q: desired.q.clone(),
            qd: desired.qd.clone(),
            tau: desired.tau.clone(),
        }
    }
}

impl Controller for SdreController {
    fn info(&self) -> ControllerInfo {
        let (kind, order) = match self.gain_spec {
            SdreGainSpec::Exact => ("sdre-exact", None),
            SdreGainSpec::Taylor(n) => ("sdre-taylor", Some(n)),
        };
        ControllerInfo {
            kind: kind.into(),
            order,
            feedforward: self.feedforward,
            description: format!(
                "SDRE tracking law ({}), penalty {:?}, costate feed-forward {}, gain update every {} step(s)",
                match order {
                    Some(n) => format!("Taylor series, order {n}"),
                    None => "exact pointwise CARE".into(),
                },
                self.law.penalty(),
                if self.feedforward { "on" } else { "off" },
                self.law.gain_update_period()
            ),
        }
    }

    fn set_reference_offset(&mut self, dq: &[f64], dqd: &[f64]) {
        let n = dq.len().min(self.offset.len() / 2);
        for i in 0..n {
            self.offset[i] = dq[i];
            self.offset[n + i] = dqd[i];
        }
    }

    fn prepare(
        &mut self,
        _model: &Model,
        desired: &DesiredMotion,
        weights: &PlanWeights,
    ) -> Result<(), PlannerError> {
        self.offset.fill(0.0);
        let Some(cache) = self.shared.clone() else {
            return self.prepare_fresh(desired, weights);
        };
        let key = self.prep_key(desired, weights);
        if let Some(p) = cache.get(&key) {
            let p = Prepared::clone(&p);
            self.gain = Some(p.gain);
            self.sweep = p.sweep;
            self.planned = p.planned;
            self.r_profile = p.r_profile;
            self.r_set = p.r_set;
            return Ok(());
        }
        self.prepare_fresh(desired, weights)?;
        if let Some(gain) = &self.gain {
            cache.insert(
                key,
                Prepared {
                    gain: gain.clone(),
                    sweep: self.sweep.clone(),
                    planned: self.planned.clone(),
                    r_profile: self.r_profile.clone(),
                    r_set: self.r_set.clone(),
                },
            );
        }
        Ok(())
    }

    fn control(
        &mut self,
        _model: &Model,
        desired: &DesiredMotion,
        k: usize,
        state: &FloatingState,
        tau: &mut DVector<f64>,
    ) -> Result<(), PlannerError> {
        let t = desired.t[k];
        let n = state.q.len();
        let gain = self.gain.as_mut().ok_or(PlannerError::InvalidArgument {
            name: "SdreController",
            reason: "control() called before prepare()".into(),
        })?;
        let g = gain.as_dyn();
        if let Some(p) = &self.r_profile
            && k.is_multiple_of(self.law.gain_update_period())
        {
            // R(t_k), set when it moved by more than 0.1 % since the last update
            let rk = &p[k.min(p.len() - 1)];
            if rk
                .iter()
                .zip(&self.r_set)
                .any(|(a, b)| (a - b).abs() > 1e-3 * b.abs())
            {
                self.r_set.copy_from_slice(rk);
                self.r_mat.fill(0.0);
                for (i, x) in rk.iter().enumerate() {
                    self.r_mat[(i, i)] = *x;
                }
                g.set_input_weight(&self.r_mat)
                    .map_err(PlannerError::sdre("setting R(t)", Some(t)))?;
            }
        }
        for i in 0..n {
            self.x[i] = state.q[i];
            self.x[n + i] = state.qd[i];
            self.x_des[i] = desired.q[k][i];
            self.x_des[n + i] = desired.qd[k][i];
        }
        if let Some((xs, taus, track)) = &mut self.planned {
            // the planned state and torque at t, interpolated between the sweep's samples
            let p = track.gain_update_period();
            let j = (k / p).min(xs.len() - 1);
            let j1 = (j + 1).min(xs.len() - 1);
            let w = (k % p) as f64 / p as f64;
            self.x_des.copy_from(&xs[j]);
            self.x_des *= 1.0 - w;
            self.x_des.axpy(w, &xs[j1], 1.0);
            self.x_des += &self.offset;
            self.tau_ref.copy_from(&taus[j]);
            self.tau_ref *= 1.0 - w;
            self.tau_ref.axpy(w, &taus[j1], 1.0);
            track
                .control_held(
                    k,
                    g,
                    &mut self.sys,
                    &self.x,
                    &self.x_des,
                    &self.tau_ref,
                    None,
                    tau,
                )
                .map_err(gain_failure(k, t, &self.x))?;
            return Ok(());
        }
        self.x_des += &self.offset;
        let lam = match &self.sweep {
            Some(s) => {
                s.at(t, &mut self.lam).map_err(PlannerError::sdre(
                    "reading the costate feed-forward",
                    Some(t),
                ))?;
                Some(&self.lam)
            }
            None => None,
        };
        self.law
            .control_held(
                k,
                g,
                &mut self.sys,
                &self.x,
                &self.x_des,
                &desired.tau[k],
                lam,
                tau,
            )
            .map_err(gain_failure(k, t, &self.x))?;
        Ok(())
    }
}

/// The divergence guard of `closed_loop::run_closed_loop`: a run stops with
/// [`PlannerError::Diverged`] when a joint's rate error |q̇_i − q̇_des,i| exceeds this factor times
/// the largest desired joint rate of the run (at least [`DIVERGENCE_RATE_FLOOR`]). A tracking
/// controller, however loose, does not move a joint 50 times faster than the whole desired
/// motion; the runaways measured before the fix of the total-torque law reached 1e3 to 1e8 rad/s
/// from desired rates of 0.016 rad/s, and the guard stops them long before a solver fails.
pub const DIVERGENCE_RATE_FACTOR: f64 = 50.0;

/// The smallest desired-rate scale of the divergence guard (rad/s or m/s), for motions that
/// barely move.
pub const DIVERGENCE_RATE_FLOOR: f64 = 1e-3;

/// The smallest joint excursion (rad or m) [`check_planned`] measures a planned trajectory's
/// deviation against, for motions that barely move.
pub const PLANNED_DEVIATION_FLOOR: f64 = 0.1;

/// [`check_planned`] refuses a planned joint deviation above this factor times the desired
/// motion's largest joint excursion. Measured: the paper case at Q/R = 1e3 plans 4.1 × its
/// excursion and diverges, at Q/R = 1e4 0.81 × and runs; a planar arm sent past its reach plans
/// 1.02 × (the deviation the singularity imposes, whatever Q) and runs.
pub const PLANNED_DEVIATION_FACTOR: f64 = 2.0;

/// Refuses a planned trajectory x* (the total-torque law's, on the frozen SDC models at X_des)
/// that departs from the desired path by more than the whole move: a joint deviation
/// |q*_i − q_des,i| above [`PLANNED_DEVIATION_FACTOR`] × the desired motion's largest joint
/// excursion from its start (at least [`PLANNED_DEVIATION_FLOOR`]), or a joint-rate deviation above
/// [`DIVERGENCE_RATE_FACTOR`] × the largest desired joint rate (the
/// divergence guard's bound). The frozen models are linearizations at X_des, and a plan that far
/// from it is not one the true system follows: measured on the paper scenario without
/// re-planning, Q/R = 1e3 plans a 4.3 rad deviation (the move's excursion is 1.05 rad) and the
/// run diverged at t = 63 s; Q/R = 1e4 plans 0.85 rad and runs to the end. The error names the
/// time, the joint and the fix (raise Q or lower R).
fn check_planned(
    xs: &[DVector<f64>],
    samples: &[DesiredSample],
    n: usize,
) -> Result<(), PlannerError> {
    let scale = samples
        .iter()
        .flat_map(|s| (0..n).map(move |i| s.x[n + i].abs()))
        .fold(DIVERGENCE_RATE_FLOOR, f64::max);
    let bound = DIVERGENCE_RATE_FACTOR * scale;
    // the desired motion's own largest joint excursion from its start (at least
    // PLANNED_DEVIATION_FLOOR)
    let excursion = samples
        .iter()
        .flat_map(|s| (0..n).map(move |i| (s.x[i] - samples[0].x[i]).abs()))
        .fold(PLANNED_DEVIATION_FLOOR, f64::max);
    let allowed = PLANNED_DEVIATION_FACTOR * excursion;
    for (x, s) in xs.iter().zip(samples) {
        for i in 0..n {
            let dq = (x[i] - s.x[i]).abs();
            if dq.is_nan() || dq > allowed {
                return Err(PlannerError::WeightsTooLoose {
                    time: s.t,
                    what: format!(
                        "joint {} deviation |q* − q_des| = {dq:.3e} above {PLANNED_DEVIATION_FACTOR} × the desired motion's largest joint excursion ({excursion:.3e})",
                        i + 1
                    ),
                });
            }
            let dev = (x[n + i] - s.x[n + i]).abs();
            if dev.is_nan() || dev > bound {
                return Err(PlannerError::WeightsTooLoose {
                    time: s.t,
                    what: format!(
                        "joint {} rate deviation |q̇* − q̇_des| = {dev:.3e} above {DIVERGENCE_RATE_FACTOR} × the largest desired joint rate ({scale:.3e})",
                        i + 1
                    ),
                });
            }
        }
    }
    Ok(())
}

/// The error of a failed gain update at step `k` (time `t`) and state `x`.
fn gain_failure(
    k: usize,
    t: f64,
    x: &DVector<f64>,
) -> impl FnOnce(ffsm_sdre::SdreError) -> PlannerError + '_ {
    move |source| PlannerError::SdreAtState {
        context: "updating the SDRE gain",
        step: k,
        time: t,
        state: x.as_slice().to_vec(),
        source: Box::new(source),
    }
}

/// Points along the desired path where [`check_held_loop`] tests the sampled closed loop.
pub const HELD_LOOP_CHECK_POINTS: usize = 40;

/// Refuses weights whose SDRE closed loop the torque held over the grid step cannot hold: at
/// [`HELD_LOOP_CHECK_POINTS`] states of the desired path, the exact pointwise gain F = R⁻¹BᵀK and
/// the zero-order-hold discretization (A_d, B_d) of the frozen SDC pair over dt give the sampled
/// loop x⁺ = (A_d − B_d F) x; its spectral radius must stay below 1. A continuous SDRE that is
/// stable but faster than dt allows diverges in the closed loop (measured on the paper scenario at
/// Q = 1e12, R = 1: the radius passes 1 at t ≈ 50 s, the run diverged at 48 s). The error names
/// the time, the radius, the fastest closed-loop eigenvalue and the fixes (lower Q, raise R, or a
/// grid step below 1.5 / |λ|max).
fn check_held_loop(
    sys: &mut FreeFloatingArm,
    w: &Weights,
    desired: &DesiredMotion,
) -> Result<(), PlannerError> {
    let len = desired.len();
    if len < 2 {
        return Ok(());
    }
    let h = desired.dt;
    let n = sys.input_dim();
    let nx = 2 * n;
    let mut g = PointwiseSdre::new(&*sys, w.clone(), PointwiseOptions::default()).map_err(
        PlannerError::sdre("building the pointwise SDRE for the sampling check", None),
    )?;
    let mut aug = DMatrix::zeros(nx + n, nx + n);
    let mut lam_max = 0.0f64;
    let mut worst: Option<(f64, f64)> = None;
    let stride = (len / HELD_LOOP_CHECK_POINTS).max(1);
    for k in (0..len).step_by(stride) {
        let x = desired.state(k);
        g.update(sys, &x).map_err(PlannerError::sdre(
            "the SDRE gain along the desired path (sampling check)",
            Some(desired.t[k]),
        ))?;
        let (a, b) = (&g.sdc().a, &g.sdc().b);
        aug.fill(0.0);
        aug.view_mut((0, 0), (nx, nx)).copy_from(&(a * h));
        aug.view_mut((0, nx), (nx, n)).copy_from(&(b * h));
        let e = aug.exp();
        let m = e.view((0, 0), (nx, nx)) - e.view((0, nx), (nx, n)) * g.feedback();
        let rho = m
            .complex_eigenvalues()
            .iter()
            .map(|c| c.norm())
            .fold(0.0f64, f64::max);
        let acl = a - b * g.feedback();
        let fastest = acl
            .complex_eigenvalues()
            .iter()
            .map(|c| c.norm())
            .fold(0.0f64, f64::max);
        lam_max = lam_max.max(fastest);
        if (rho.is_nan() || rho >= 1.0) && worst.is_none() {
            worst = Some((desired.t[k], rho));
        }
    }
    match worst {
        None => Ok(()),
        Some((t, rho)) => Err(PlannerError::InvalidArgument {
            name: "weights",
            reason: format!(
                "the SDRE closed loop with the torque held over dt = {h} s is unstable at t = {t} s of the desired path (sampled-loop spectral radius {rho:.4} ≥ 1; the fastest continuous closed-loop eigenvalue along the path is {lam_max:.3e} 1/s, dt·|λ| = {:.2}): the gains are too fast for the control period. Lower Q or raise R, or use a grid step dt ≤ {:.2e} s",
                h * lam_max,
                1.5 / lam_max
            ),
        }),
    }
}
