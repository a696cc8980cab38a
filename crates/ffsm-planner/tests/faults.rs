//! Numerical faults during a run (issue 8 §3): a Riccati failure mid-run names the step, time and state; an overflow in the truth simulation stops the run naming time and quantity; rank loss of J_float in the IK is damped and reported; a runaway loop is stopped by the divergence guard.

use ffsm_dynamics::FloatingState;
use ffsm_dynamics::{DynamicsError, Model};
use ffsm_planner::file::{IkSpec, NullSpace, PenaltySpec, Profile, SdreGainSpec};
use ffsm_planner::ik::{TaskPath, solve_ik};
use ffsm_planner::{
    Controller, ControllerInfo, DesiredMotion, PlanWeights, PlannerError, Problem, SdreController,
    desired_motion, run_closed_loop,
};
use ffsm_sdre::SdreError;
use nalgebra::DVector;

fn planar2() -> Problem {
    let p = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data/planar2.ron");
    Problem::from_ron_file(p).expect("planar2.ron loads")
}

/// One closed-loop run of `controller` along `d` from the scenario's initial state and weights.
fn run_from_initial(
    sc: &Problem,
    d: &DesiredMotion,
    controller: &mut dyn Controller,
) -> Result<ffsm_planner::RunRecord, PlannerError> {
    run_closed_loop(
        sc.model(),
        sc.ee_frame(),
        d,
        controller,
        &sc.weights().initial,
        &initial_state(sc),
        &mut |_, _| {},
    )
}

fn initial_state(sc: &Problem) -> FloatingState {
    let mut data = ffsm_dynamics::Data::new(sc.model());
    FloatingState::zero_momentum(sc.model(), &mut data, sc.base_pose0(), sc.q0(), sc.qd0())
        .expect("zero-momentum initial state")
}

/// The exact SDRE, but from step `from` on it is handed the actual state with 1e6 rad/s added
/// to every joint rate (a corrupted measurement): the pointwise CARE at that state has
/// Hamiltonian eigenvalues on the imaginary axis.
struct Glitch {
    inner: SdreController,
    from: usize,
    seen: Option<Vec<f64>>,
}

impl Controller for Glitch {
    fn info(&self) -> ControllerInfo {
        self.inner.info()
    }
    fn prepare(
        &mut self,
        model: &Model,
        desired: &DesiredMotion,
        weights: &PlanWeights,
    ) -> Result<(), PlannerError> {
        self.inner.prepare(model, desired, weights)
    }
    fn control(
        &mut self,
        model: &Model,
        desired: &DesiredMotion,
        k: usize,
        state: &FloatingState,
        tau: &mut DVector<f64>,
    ) -> Result<(), PlannerError> {
        let mut s = state.clone();
        if k >= self.from {
            s.qd.add_scalar_mut(1e10);
            let mut x = s.q.as_slice().to_vec();
            x.extend_from_slice(s.qd.as_slice());
            self.seen = Some(x);
        }
        self.inner.control(model, desired, k, &s, tau)
    }
}

#[test]
fn riccati_failure_mid_run_names_step_time_and_state() {
    let sc = planar2();
    let (d, _) = desired_motion(&sc).unwrap();
    let inner = SdreController::new(
        sc.model(),
        SdreGainSpec::Exact,
        false,
        PenaltySpec::Total,
        1,
    )
    .unwrap();
    let mut c = Glitch {
        inner,
        from: 20,
        seen: None,
    };
    let err = run_from_initial(&sc, &d, &mut c).unwrap_err();
    let seen = c.seen.clone().expect("the glitch was applied");
    match &err {
        PlannerError::SdreAtState {
            step,
            time,
            state,
            source,
            ..
        } => {
            // The first corrupted step or a later one (the corrupted torques move the state).
            assert!(*step >= 20, "step {step}");
            assert!((time - *step as f64 * d.dt).abs() < 1e-12, "t = {time}");
            assert_eq!(state, &seen);
            assert!(
                matches!(**source, SdreError::Riccati { .. }),
                "not a Riccati failure: {source}"
            );
        }
        other => panic!("expected SdreAtState, got {other}"),
    }
    let msg = err.to_string();
    let PlannerError::SdreAtState { step, time, .. } = &err else {
        unreachable!()
    };
    assert!(
        msg.contains(&format!("step {step} (t = {time} s)")),
        "{msg}"
    );
    assert!(msg.contains(&format!("{:.6e}", seen[2])), "{msg}");
}

fn ik_to(sc: &Problem, goal_offset: [f64; 3], damping: f64) -> ffsm_planner::ik::IkResult {
    let mut data = ffsm_dynamics::Data::new(sc.model());
    ffsm_dynamics::forward_kinematics(sc.model(), &mut data, sc.base_pose0(), sc.q0()).unwrap();
    let start = *data.frame_pose(sc.ee_frame()).unwrap();
    let goal = start.trans + nalgebra::Vector3::from(goal_offset);
    let path = TaskPath::new(
        &start,
        &[ffsm_planner::ik::Waypoint {
            t: 3.0,
            position: goal,
            rotation: None,
        }],
        Profile::Quintic,
    );
    let spec = IkSpec {
        damping,
        error_gain: 2.0,
        null_space: NullSpace::None,
        null_space_gain: 0.0,
        orientation_scale: 1e-3,
    };
    solve_ik(
        sc.model(),
        &path,
        sc.q0(),
        sc.base_pose0(),
        sc.ee_frame(),
        &spec,
        0.005,
        4.0,
    )
    .unwrap()
}

/// Applies the desired torques, then from step `from` on `level` N·m on every joint.
struct Blowup {
    from: usize,
    level: f64,
}

impl Controller for Blowup {
    fn info(&self) -> ControllerInfo {
        ControllerInfo {
            kind: "test".into(),
            order: None,
            feedforward: false,
            description: "desired torques, then a huge constant torque".into(),
        }
    }
    fn control(
        &mut self,
        _: &Model,
        d: &DesiredMotion,
        k: usize,
        _: &FloatingState,
        tau: &mut DVector<f64>,
    ) -> Result<(), PlannerError> {
        tau.copy_from(&d.tau[k]);
        if k >= self.from {
            tau.fill(self.level);
        }
        Ok(())
    }
}

#[test]
fn overflow_in_the_truth_simulation_stops_the_run_naming_time_and_quantity() {
    let sc = planar2();
    let (d, _) = desired_motion(&sc).unwrap();
    for level in [1e100, 1e200, 1e300] {
        let err = run_closed_loop(
            sc.model(),
            sc.ee_frame(),
            &d,
            &mut Blowup { from: 10, level },
            &sc.weights().initial,
            &initial_state(&sc),
            &mut |_, _| {},
        )
        .unwrap_err();
        match &err {
            PlannerError::Dynamics {
                context,
                time: Some(t),
                source:
                    DynamicsError::NonFinite {
                        what,
                        time: Some(ts),
                        ..
                    },
            } => {
                assert_eq!(*context, "the truth simulation step");
                // The step from t_10 overflows; the bad value is met inside that step.
                assert!((t - 10.0 * d.dt).abs() < 1e-12, "{err}");
                assert!(*ts > *t && *ts <= t + d.dt + 1e-12, "{err}");
                assert!(what.starts_with("state."), "{err}");
            }
            other => panic!("{level:e}: expected a non-finite state in the step, got {other:?}"),
        }
        let msg = err.to_string();
        assert!(
            msg.contains("t = 0.05 s") && msg.contains("state."),
            "{msg}"
        );
    }
}

/// Offset that moves the end effector of planar2 (from its initial pose, base at rest at the
/// origin: joint 1 at x = 0.5 m, links of 1 m, q = 10°, 30°) radially to 2 m + `ext` from joint 1.
fn radial_offset(ext: f64) -> [f64; 3] {
    let r0 = 2.0 * 15f64.to_radians().cos();
    let a = 25f64.to_radians();
    [(2.0 + ext - r0) * a.cos(), (2.0 + ext - r0) * a.sin(), 0.0]
}

#[test]
fn rank_loss_of_j_float_in_ik_is_damped_and_reported() {
    let sc = planar2();
    let lambda = 0.01;
    // A short move well inside the workspace: J_float keeps full rank, no damping needed.
    let easy = ik_to(&sc, [-0.3, 0.2, 0.0], lambda);
    assert!(
        easy.conditioning.min_singular_value > 5.0 * lambda,
        "{:?}",
        easy.conditioning
    );
    assert_eq!(easy.conditioning.damped_samples, 0);
    assert_eq!(easy.conditioning.first_damped_time, None);
    // A goal 0.2 m beyond the reach: the arm stretches out and J_float loses rank on the way.
    let goal = radial_offset(0.2);
    let v_peak = 1.875 * nalgebra::Vector3::from(goal).norm() / 3.0;
    let hard = ik_to(&sc, goal, lambda);
    let c = &hard.conditioning;
    assert!(c.min_singular_value < 0.1 * lambda, "{c:?}");
    assert!(c.damped_samples > 0, "{c:?}");
    let t1 = c.first_damped_time.expect("a damped sample");
    assert!(t1 > 0.0 && t1 < 3.0 && c.min_singular_time >= t1, "{c:?}");
    assert_eq!(c.damping, lambda);
    // Damping bounds the rates: ‖J⁺_λ‖ ≤ 1/(2λ), and the commanded task rate is at most the
    // path speed plus k_e times the position error plus the (scaled) orientation term.
    let bound = (v_peak + 2.0 * hard.max_position_error + 1e-3 * 2.0 * std::f64::consts::PI)
        / (2.0 * lambda);
    for (k, qd) in hard.trajectory.qd.iter().enumerate() {
        let norm = qd.iter().map(|x| x * x).sum::<f64>().sqrt();
        assert!(
            norm.is_finite() && norm <= bound,
            "sample {k}: ‖q̇‖ = {norm} > {bound}"
        );
    }
}

#[test]
fn a_task_space_scenario_reports_the_rank_loss_in_its_ik_summary() {
    let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data");
    let text = std::fs::read_to_string(format!("{dir}/planar2.ron")).unwrap();
    let old =
        "motion: JointPolynomialDelta(profile: Quintic, dq_deg: [60.0, 45.0], duration: 4.0),";
    assert!(text.contains(old));
    // End effector at q = 10°, 30° with the base at the origin, moved 0.2 m beyond the reach.
    let off = radial_offset(0.2);
    let (x, y) = (
        0.5 + 10f64.to_radians().cos() + 40f64.to_radians().cos() + off[0],
        10f64.to_radians().sin() + 40f64.to_radians().sin() + off[1],
    );
    let motion = format!(
        "motion: TaskSpace(waypoints: [(t: 3.0, position: ({x}, {y}, 0.0))], scaling: Quintic, \
         ik: (damping: 0.01, error_gain: 2.0, null_space: None, orientation_scale: 0.001)),"
    );
    let sc = Problem::from_ron_str(
        &text.replace(old, &motion),
        std::path::Path::new("stretch.ron"),
        std::path::Path::new(dir),
    )
    .unwrap();
    let (d, ik) = desired_motion(&sc).unwrap();
    let ik = ik.expect("a task-space motion has an IK summary");
    let c = ik.conditioning;
    assert!(
        c.damped_samples > 0 && c.min_singular_value < c.damping,
        "{c:?}"
    );
    assert!(d.qd.iter().all(|v| v.iter().all(|x| x.is_finite())));
}

/// The divergence guard: a deliberately unstable loop (the computed-torque baseline with a
/// negative damping ratio, error dynamics ë − 10 ė + 25 e = 0) is stopped early and reported as a
/// divergence with the step, the time and the state, not as a solver failure or NaN.
#[test]
fn an_unstable_loop_is_stopped_and_reported_as_a_divergence() {
    let sc = planar2();
    let (d, _) = desired_motion(&sc).unwrap();
    let mut c = ffsm_planner::ComputedTorquePd::new(sc.model(), 5.0, -1.0);
    let err = run_from_initial(&sc, &d, &mut c).unwrap_err();
    match &err {
        PlannerError::Diverged {
            step, time, state, ..
        } => {
            assert!(*step > 0 && *step < d.len() - 1, "step {step}");
            assert!((time - *step as f64 * d.dt).abs() < 1e-12, "t = {time}");
            assert_eq!(state.len(), 2 * sc.n());
            assert!(state.iter().all(|v| v.is_finite()));
        }
        other => panic!("expected a divergence, got {other}"),
    }
    assert!(err.to_string().contains("diverged at step"), "{err}");
}
