//! Proves that no algorithm allocates after `Data::new`: a counting global allocator (this test binary only) counts heap allocations made on the test thread while every algorithm and both simulators run.

mod common;

use ffsm_dynamics::*;
use ffsm_spatial::{Force, Motion, Transform, Vec3};
use nalgebra::{DMatrix, Matrix6, Rotation3};

#[path = "../../../tests/support/counting_alloc.rs"]
mod counting;
use counting::count;

fn exercise(m: &Model, ee: usize) {
    let n = m.nq();
    let mut d = Data::new(m);
    let q: Vec<f64> = (0..n).map(|i| 0.3 * i as f64 - 0.7).collect();
    let qd: Vec<f64> = (0..n).map(|i| 0.05 * (i as f64 + 1.0)).collect();
    let tau: Vec<f64> = (0..n).map(|i| 10.0 * (i as f64 - 2.0)).collect();
    let pose = Transform::new(
        Rotation3::from_scaled_axis(Vec3::new(0.1, -0.2, 0.3)).into_inner(),
        Vec3::new(1.0, 2.0, -0.5),
    );
    let twist = Motion::new(Vec3::new(0.01, 0.0, -0.02), Vec3::new(0.001, 0.002, 0.0));
    let mut jb = Matrix6::zeros();
    let mut jm = DMatrix::zeros(6, n);
    let mut fstate = FloatingState::zero_momentum(m, &mut d, &pose, &q, &qd).unwrap();
    let mut rstate = ReducedState {
        base_position: fstate.base_position,
        base_orientation: fstate.base_orientation,
        q: fstate.q.clone(),
        qd: fstate.qd.clone(),
    };
    let mut sim = Simulator::new(m);
    let mut rsim = ReducedSimulator::new(m);
    let mut offenders: Vec<(&str, usize)> = Vec::new();
    macro_rules! no_alloc {
        ($e:expr) => {{
            let (_, a) = count(|| {
                $e.unwrap();
            });
            if a > 0 {
                offenders.push((stringify!($e), a));
            }
        }};
    }
    no_alloc!(forward_kinematics(m, &mut d, &pose, &q));
    no_alloc!(body_jacobian(m, &d, n, &mut jb, &mut jm));
    no_alloc!(frame_jacobian(m, &d, ee, &mut jb, &mut jm));
    no_alloc!(forward_velocity(m, &mut d, &pose, &q, &twist, &qd));
    no_alloc!(frame_twist(m, &d, ee));
    no_alloc!(crba(m, &mut d, &pose, &q));
    no_alloc!(nonlinear_effects(m, &mut d, &pose, &q, &twist, &qd));
    no_alloc!(rnea(m, &mut d, &pose, &q, &twist, &qd, &twist, &tau));
    no_alloc!(aba(m, &mut d, &pose, &q, &twist, &qd, &tau, &Force::zero()));
    no_alloc!(free_floating_terms(m, &mut d, &pose, &q, &qd, ee));
    no_alloc!(reduced_forward_dynamics(m, &mut d, &pose, &q, &qd, &tau));
    no_alloc!(coriolis_matrix(m, &mut d, &pose, &q, &twist, &qd));
    no_alloc!(reduced_coriolis_matrix(m, &mut d, &pose, &q, &qd));
    no_alloc!(reduced_coriolis_recursive(m, &mut d, &pose, &q, &qd));
    no_alloc!(reduced_sdc_terms(m, &mut d, &pose, &q, &qd));
    no_alloc!(zero_momentum_base_twist(m, &mut d, &pose, &q, &qd));
    no_alloc!(momentum(m, &mut d, &pose, &q, &twist, &qd));
    no_alloc!(kinetic_energy(m, &mut d, &pose, &q, &twist, &qd));
    no_alloc!(center_of_mass(m, &mut d, &pose, &q));
    no_alloc!(rnea_derivatives(
        m, &mut d, &pose, &q, &twist, &qd, &twist, &tau
    ));
    no_alloc!(aba_derivatives(
        m,
        &mut d,
        &pose,
        &q,
        &twist,
        &qd,
        &tau,
        &Force::zero()
    ));
    no_alloc!(reduced_inverse_derivatives(m, &mut d, &pose, &q, &qd, &tau));
    no_alloc!(reduced_forward_derivatives(m, &mut d, &pose, &q, &qd, &tau));
    let (k, h) = (3usize, 0.05);
    let qp = DMatrix::from_fn(n, 2 * k + 1, |j, i| q[j] + 0.01 * i as f64);
    let qdp = DMatrix::from_fn(n, 2 * k + 1, |j, _| qd[j]);
    let mut path = PathSensitivity::new(m, k);
    no_alloc!(path.compute(m, &mut d, &pose, h, &qp, &qdp, ee));
    let mut jac = StepJacobian::new(m);
    for _ in 0..10 {
        no_alloc!(sim.step(m, &mut fstate, &tau, 0.01));
        no_alloc!(rsim.step(m, &mut rstate, &tau, 0.01));
        no_alloc!(rsim.step_with_jacobian(m, &mut rstate, &tau, 0.01, &mut jac));
    }
    no_alloc!(sim.momentum(m, &fstate));
    assert!(
        offenders.is_empty(),
        "heap allocations after Data::new: {offenders:?}"
    );
}

#[test]
fn no_algorithm_allocates_after_data_new() {
    // the counter itself works
    let (_, a) = count(|| std::hint::black_box(vec![1u8; 16]));
    assert!(a >= 1, "the counting allocator does not count");
    let m = common::ffsm7();
    let ee = m.frame_index("ee").expect("ffsm7 has an ee frame");
    exercise(&m, ee);
}
