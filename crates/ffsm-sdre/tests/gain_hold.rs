//! The tracking law with a gain hold (`TrackingLaw::control_held`): period 1 is the plain law, a longer period updates K(x) and B(x) only at multiples of the period and applies the held ones in between, and a held step before any update is an error.

use approx::assert_relative_eq;
use ffsm_sdre::{
    FnSystem, PointwiseOptions, PointwiseSdre, SdcMatrices, SdcSystem, SdreGain, TorquePenalty,
    TrackingLaw, Weights,
};
use nalgebra::{DMatrix, DVector};

/// A pendulum-like SDC system whose A and B depend on the state.
fn pendulum() -> FnSystem<impl FnMut(&DVector<f64>, &mut SdcMatrices)> {
    FnSystem::new(2, 1, 1, |x: &DVector<f64>, out: &mut SdcMatrices| {
        let s = if x[0].abs() < 1e-8 {
            1.0 - x[0] * x[0] / 6.0
        } else {
            x[0].sin() / x[0]
        };
        out.a[(0, 0)] = 0.0;
        out.a[(0, 1)] = 1.0;
        out.a[(1, 0)] = -2.0 * s;
        out.a[(1, 1)] = 0.2 * x[1];
        out.b[(0, 0)] = 0.0;
        out.b[(1, 0)] = 1.0 + 0.3 * x[0].cos();
        out.c[(0, 0)] = 0.5 * x[0];
        out.c[(0, 1)] = 1.0;
    })
    .unwrap()
}

fn weights() -> Weights {
    Weights::new(
        2,
        1,
        1,
        DMatrix::from_row_slice(2, 2, &[10.0, 0.0, 0.0, 1.0]),
        DMatrix::from_element(1, 1, 0.7),
        DMatrix::zeros(1, 1),
    )
    .unwrap()
}

/// States along a short path, a desired state and input, and a feed-forward costate.
fn path() -> Vec<DVector<f64>> {
    (0..7)
        .map(|k| DVector::from_vec(vec![0.5 - 0.07 * k as f64, -0.2 + 0.05 * k as f64]))
        .collect()
}

#[test]
fn period_one_is_the_plain_law() {
    let x_des = DVector::from_vec(vec![0.1, 0.0]);
    let u_des = DVector::from_vec(vec![0.3]);
    let lam = DVector::from_vec(vec![0.05, -0.02]);
    for pen in [TorquePenalty::Deviation, TorquePenalty::Total] {
        let (mut s1, mut s2) = (pendulum(), pendulum());
        let mut g1 = PointwiseSdre::new(&s1, weights(), PointwiseOptions::default()).unwrap();
        let mut g2 = PointwiseSdre::new(&s2, weights(), PointwiseOptions::default()).unwrap();
        let mut plain = TrackingLaw::new(2, 1, pen);
        let mut held = TrackingLaw::with_gain_hold(2, 1, pen, 1).unwrap();
        assert_eq!(held.gain_update_period(), 1);
        for (k, x) in path().iter().enumerate() {
            let (mut u1, mut u2) = (DVector::zeros(1), DVector::zeros(1));
            plain
                .control(&mut g1, &mut s1, x, &x_des, &u_des, Some(&lam), &mut u1)
                .unwrap();
            held.control_held(k, &mut g2, &mut s2, x, &x_des, &u_des, Some(&lam), &mut u2)
                .unwrap();
            assert_eq!(u1, u2);
        }
    }
}

#[test]
fn a_longer_period_holds_k_and_b_between_updates() {
    let period = 3;
    let mut sys = pendulum();
    let mut gain = PointwiseSdre::new(&sys, weights(), PointwiseOptions::default()).unwrap();
    let mut law = TrackingLaw::with_gain_hold(2, 1, TorquePenalty::Deviation, period).unwrap();
    let x_des = DVector::from_vec(vec![0.1, 0.0]);
    let u_des = DVector::from_vec(vec![0.3]);
    let r_inv = 1.0 / 0.7;
    let mut held: Option<(DMatrix<f64>, DMatrix<f64>)> = None;
    let mut reference = PointwiseSdre::new(&sys, weights(), PointwiseOptions::default()).unwrap();
    let mut ref_sys = pendulum();
    for (k, x) in path().iter().enumerate() {
        if k % period == 0 {
            reference.update(&mut ref_sys, x).unwrap();
            held = Some((reference.riccati().clone(), reference.sdc().b.clone()));
        }
        let (kh, bh) = held.clone().unwrap();
        let mut u = DVector::zeros(1);
        law.control_held(k, &mut gain, &mut sys, x, &x_des, &u_des, None, &mut u)
            .unwrap();
        // u = u_des + R⁻¹ B_holdᵀ K_hold (x_des − x), with K and B of the last multiple of the
        // period.
        let e = &x_des - x;
        let expect = u_des[0] + r_inv * (bh.transpose() * (&kh * &e))[0];
        assert_relative_eq!(u[0], expect, max_relative = 1e-9);
        // The every-step law differs once the state has moved away from the update state.
        if k % period != 0 {
            let mut fresh =
                PointwiseSdre::new(&sys, weights(), PointwiseOptions::default()).unwrap();
            let mut plain = TrackingLaw::new(2, 1, TorquePenalty::Deviation);
            let mut u_plain = DVector::zeros(1);
            let mut s = pendulum();
            plain
                .control(&mut fresh, &mut s, x, &x_des, &u_des, None, &mut u_plain)
                .unwrap();
            assert!(
                (u_plain[0] - u[0]).abs() > 1e-9,
                "step {k}: hold had no effect"
            );
        }
    }
}

#[test]
fn a_held_step_before_any_update_and_a_zero_period_are_errors() {
    assert!(TrackingLaw::with_gain_hold(2, 1, TorquePenalty::Total, 0).is_err());
    let mut sys = pendulum();
    let mut gain = PointwiseSdre::new(&sys, weights(), PointwiseOptions::default()).unwrap();
    let mut law = TrackingLaw::with_gain_hold(2, 1, TorquePenalty::Total, 4).unwrap();
    let mut u = DVector::zeros(1);
    let x = DVector::from_vec(vec![0.2, 0.1]);
    let e = law
        .control_held(
            1,
            &mut gain,
            &mut sys,
            &x,
            &x,
            &DVector::from_vec(vec![0.0]),
            None,
            &mut u,
        )
        .unwrap_err();
    assert!(e.to_string().contains("never updated"), "{e}");
    assert_eq!(sys.state_dim(), 2);
}
