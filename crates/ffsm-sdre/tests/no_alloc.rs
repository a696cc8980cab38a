//! Proves that the first-order Taylor control step (regulate and the tracking law, dynamics
//! included) and the second-order update (its Lyapunov solves on the prepared Schur form)
//! allocate nothing: a counting global allocator (this test binary only) counts heap
//! allocations made on the test thread during the steps.

use ffsm_dynamics::{Model, Payload};
use ffsm_sdre::{
    ArmFactorization, Expansion, FreeFloatingArm, SdreGain, TaylorOptions, TaylorSdre,
    TorquePenalty, TrackingLaw, Weights,
};
use ffsm_spatial::Transform;
use nalgebra::{DMatrix, DVector};
use std::path::PathBuf;

#[path = "../../../tests/support/counting_alloc.rs"]
mod counting;
use counting::count;

#[test]
fn first_order_taylor_step_does_not_allocate() {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../robots");
    let model = Model::from_urdf_file(root.join("ffsm7.urdf"))
        .unwrap()
        .with_payload(&Payload::from_ron_file(root.join("ffsm7.payload.ron")).unwrap())
        .unwrap();
    let mut arm =
        FreeFloatingArm::new(model, Transform::identity(), ArmFactorization::Coriolis).unwrap();
    let mut q = DMatrix::zeros(14, 14);
    for i in 0..7 {
        q[(i, i)] = 1e10;
        q[(7 + i, 7 + i)] = 1e8;
    }
    let mut s = DMatrix::zeros(6, 6);
    for i in 3..6 {
        s[(i, i)] = 1e12;
    }
    let w = Weights::new(14, 7, 6, q, DMatrix::identity(7, 7), s).unwrap();
    let q_ini = [-20.0f64, 0.0, -10.0, -140.0, 110.0, 155.0, 70.0];
    let x0 = DVector::from_fn(14, |i, _| if i < 7 { q_ini[i].to_radians() } else { 0.0 });
    let states: Vec<DVector<f64>> = (0..8)
        .map(|k| {
            let mut x = x0.clone();
            for i in 0..7 {
                x[i] += 0.01 * (k as f64 + i as f64).sin();
                x[7 + i] = 0.02 * (k as f64 - i as f64).cos();
            }
            x
        })
        .collect();
    {
        use ffsm_sdre::{SdcMatrices, SdcSystem};
        let mut m = SdcMatrices::for_system(&arm);
        arm.evaluate(&states[0], &mut m).unwrap();
        let (r, n) = count(|| arm.evaluate(&states[1], &mut m));
        r.unwrap();
        assert_eq!(n, 0, "{n} allocations in FreeFloatingArm::evaluate");
    }
    let basis = arm.separable_basis();
    for exp in [Expansion::General, Expansion::Separable(basis)] {
        let mut g =
            TaylorSdre::new(&mut arm, w.clone(), &x0, TaylorOptions::default(), exp).unwrap();
        let mut law = TrackingLaw::new(14, 7, TorquePenalty::Deviation);
        let mut u = DVector::zeros(7);
        let u_des = DVector::zeros(7);
        let (r, n) = count(|| {
            for x in &states {
                g.regulate(&mut arm, x, &mut u)?;
                law.control(&mut g, &mut arm, x, &x0, &u_des, None, &mut u)?;
            }
            Ok::<(), ffsm_sdre::SdreError>(())
        });
        r.unwrap();
        assert!(u.norm() > 0.0);
        assert_eq!(n, 0, "{n} allocations in 16 first-order Taylor steps");
    }
    // order 2: L₁ and L₂ by prepared symmetric Lyapunov solves in the original coordinates
    let opts = TaylorOptions {
        order: 2,
        ..TaylorOptions::default()
    };
    let mut g = TaylorSdre::new(&mut arm, w, &x0, opts, Expansion::General).unwrap();
    let (r, n) = count(|| {
        for x in &states {
            g.update(&mut arm, x)?;
        }
        Ok::<(), ffsm_sdre::SdreError>(())
    });
    r.unwrap();
    assert!(g.terms()[2].norm() > 0.0);
    assert_eq!(n, 0, "{n} allocations in 8 second-order Taylor updates");
}
