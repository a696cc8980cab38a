//! Bad input to the algorithms, the builder and the simulators gets a typed `DynamicsError` naming the quantity (never a panic).

mod common;

use ffsm_dynamics::*;
use ffsm_spatial::{Force, Motion, Transform};

#[test]
fn algorithms_reject_bad_input_with_typed_errors() {
    let m = common::ffsm7();
    let mut d = Data::new(&m);
    let id = Transform::identity();
    let q = [0.0; 7];
    let e = crba(&m, &mut d, &id, &q[..6]).unwrap_err();
    assert_eq!(
        e,
        DynamicsError::DimensionMismatch {
            what: "q",
            expected: 7,
            got: 6
        }
    );
    let mut bad = q;
    bad[3] = f64::NAN;
    let e = free_floating_terms(&m, &mut d, &id, &q, &bad, 0).unwrap_err();
    assert_eq!(
        e,
        DynamicsError::NonFinite {
            what: "qd",
            index: 3,
            time: None
        }
    );
    let e = free_floating_terms(&m, &mut d, &id, &q, &q, 999).unwrap_err();
    assert!(matches!(
        e,
        DynamicsError::FrameOutOfRange { index: 999, .. }
    ));
    let mut p = id;
    p.trans.x = f64::INFINITY;
    let e = aba(&m, &mut d, &p, &q, &Motion::zero(), &q, &q, &Force::zero()).unwrap_err();
    assert!(matches!(
        e,
        DynamicsError::NonFinite {
            what: "base_pose",
            ..
        }
    ));
    // a Data built for another model
    let other = common::ffsm7();
    let mut small =
        Data::new(&model_from_bodies("one", vec![other.bodies()[0].clone()], vec![]).unwrap());
    let e = crba(&m, &mut small, &id, &q).unwrap_err();
    assert!(matches!(e, DynamicsError::DataModelMismatch { .. }));
    // simulator: bad time step and NaN torque
    let mut sim = Simulator::new(&m);
    let mut s = FloatingState::zero_momentum(&m, &mut d, &id, &q, &q).unwrap();
    assert_eq!(
        sim.step(&m, &mut s, &q, 0.0).unwrap_err(),
        DynamicsError::BadTimeStep { dt: 0.0 }
    );
    let e = sim.step(&m, &mut s, &bad, 0.01).unwrap_err();
    assert_eq!(
        e,
        DynamicsError::NonFinite {
            what: "tau",
            index: 3,
            time: Some(0.0)
        }
    );
    assert!(e.to_string().contains("tau") && e.to_string().contains("t = 0"));
}

#[test]
fn builder_rejects_invalid_trees() {
    let m = common::ffsm7();
    let mut bodies = m.bodies().to_vec();
    bodies[2].parent = Some(5);
    let e = model_from_bodies("bad", bodies, vec![]).unwrap_err();
    assert!(
        matches!(e, DynamicsError::InvalidModel { body: 2, .. }),
        "{e}"
    );
    let mut bodies = m.bodies().to_vec();
    if let Some(j) = bodies[1].joint.as_mut() {
        j.axis *= 2.0;
    }
    let e = model_from_bodies("bad", bodies, vec![]).unwrap_err();
    assert!(e.to_string().contains("axis"), "{e}");
}

#[test]
fn an_overflow_inside_a_step_is_named_with_the_stage_time() {
    // Finite but enormous torques: the state is finite at the start of the step, the first
    // RK4 stage overflows. Both simulators must name the stage quantity and its time, not fail
    // later in the algorithm on the non-finite values (the ABA used to report a
    // non-positive-definite articulated inertia).
    let m = common::ffsm7();
    let mut d = Data::new(&m);
    let id = Transform::identity();
    let q = [0.0; 7];
    let tau = [1e300; 7];
    let mut sim = Simulator::new(&m);
    sim.set_time(2.0);
    let mut s = FloatingState::zero_momentum(&m, &mut d, &id, &q, &q).unwrap();
    let e = sim.step(&m, &mut s, &tau, 0.01).unwrap_err();
    match &e {
        DynamicsError::NonFinite {
            what,
            time: Some(t),
            ..
        } => {
            assert!(what.ends_with("(RK4 stage)"), "{e}");
            assert!(*t > 2.0 && *t <= 2.01 + 1e-12, "{e}");
        }
        other => panic!("expected a non-finite stage value, got {other:?}"),
    }
    let mut r = ReducedState {
        base_position: s.base_position,
        base_orientation: s.base_orientation,
        q: nalgebra::DVector::zeros(7),
        qd: nalgebra::DVector::zeros(7),
    };
    let mut rsim = ReducedSimulator::new(&m);
    let e = rsim.step(&m, &mut r, &tau, 0.01).unwrap_err();
    match &e {
        DynamicsError::NonFinite {
            what,
            time: Some(t),
            ..
        } => {
            assert!(what.ends_with("(RK4 stage)"), "{e}");
            assert!(*t > 0.0 && *t <= 0.01 + 1e-12, "{e}");
        }
        other => panic!("expected a non-finite stage value, got {other:?}"),
    }
}

#[test]
fn step_count_refuses_bad_steps_and_durations() {
    assert_eq!(Simulator::step_count(0.01, 1.0), Ok(100));
    assert_eq!(Simulator::step_count(0.01, 0.0), Ok(0));
    assert_eq!(
        Simulator::step_count(-0.01, 1.0),
        Err(DynamicsError::BadTimeStep { dt: -0.01 })
    );
    for duration in [0.995, -1.0, f64::NAN, f64::INFINITY] {
        assert!(matches!(
            Simulator::step_count(0.01, duration),
            Err(DynamicsError::BadDuration { .. })
        ));
    }
}

#[test]
fn open_loop_run_visits_every_step_and_payload_mass_scales_inertia() {
    let m = common::ffsm7();
    let mut d = Data::new(&m);
    let id = Transform::identity();
    let q = [0.1; 7];
    let mut s = FloatingState::zero_momentum(&m, &mut d, &id, &q, &[0.0; 7]).unwrap();
    let mut sim = Simulator::new(&m);
    let tau = [1.0; 7];
    let mut times = Vec::new();
    sim.run_open_loop(
        &m,
        &mut s,
        0.01,
        3,
        |_| &tau[..],
        |t, _, h| {
            times.push(t);
            // Zero momentum is kept by internal torques.
            approx::assert_abs_diff_eq!(h.lin.norm(), 0.0, epsilon = 1e-6);
            Ok::<(), DynamicsError>(())
        },
        |_, e| e,
    )
    .unwrap();
    assert_eq!(times, vec![0.0, 0.01, 0.02, 0.03]);
    let p = Payload::from_ron_str(
        "(attach_to: \"ee\", mass: 10.0, inertia: (ixx: 2.0, iyy: 3.0, izz: 4.0, ixy: 0.5))",
        "test",
    )
    .unwrap();
    let h = p.with_mass(30.0).unwrap();
    assert_eq!(h.mass, 30.0);
    approx::assert_relative_eq!(h.inertia.ixx, 6.0);
    approx::assert_relative_eq!(h.inertia.ixy, 1.5);
    assert!(p.with_mass(-1.0).is_err());
    assert!(p.with_mass(f64::NAN).is_err());
}
