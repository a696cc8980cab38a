//! Shared test support: seeded, shrinkable proptest strategies for random kinematic trees with physically valid inertias, and a runner that asserts a minimum case count.
#![allow(dead_code)]

use ffsm_dynamics::{Body, Frame, Joint, JointKind, Model, model_from_bodies};
use ffsm_spatial::{Mat3, Motion, SpatialInertia, Transform, Vec3};
use nalgebra::{Rotation3, UnitQuaternion};
use proptest::prelude::*;
use proptest::test_runner::{Config, RngSeed, TestCaseError, TestRunner};
use std::sync::atomic::{AtomicUsize, Ordering};

/// Number of cases: `FFSM_PROPTEST_CASES` or the default.
pub fn cases(default: u32) -> u32 {
    std::env::var("FFSM_PROPTEST_CASES")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(default)
}

/// Runs `f` on `cases(default)` values of `strategy` with a fixed seed and asserts every case ran.
pub fn run<S: Strategy>(
    name: &str,
    default: u32,
    strategy: S,
    f: impl Fn(S::Value) -> Result<(), TestCaseError>,
) where
    S::Value: std::fmt::Debug,
{
    let n = cases(default);
    let mut seed = 0x5eed_u64;
    for b in name.bytes() {
        seed = seed.wrapping_mul(31).wrapping_add(b as u64);
    }
    let cfg = Config {
        cases: n,
        rng_seed: RngSeed::Fixed(seed),
        failure_persistence: None,
        ..Config::default()
    };
    let count = AtomicUsize::new(0);
    let mut runner = TestRunner::new(cfg);
    let result = runner.run(&strategy, |v| {
        count.fetch_add(1, Ordering::Relaxed);
        f(v)
    });
    if let Err(e) = result {
        panic!("{name}: {e}");
    }
    let ran = count.load(Ordering::Relaxed);
    assert!(ran >= n as usize, "{name}: only {ran} of {n} cases ran");
}

fn vec3(r: f64) -> impl Strategy<Value = Vec3> + Clone {
    (-r..r, -r..r, -r..r).prop_map(|(x, y, z)| Vec3::new(x, y, z))
}

fn rotation() -> impl Strategy<Value = Mat3> + Clone {
    vec3(3.0).prop_map(|v| Rotation3::from_scaled_axis(v).into_inner())
}

fn unit_axis() -> impl Strategy<Value = Vec3> + Clone {
    vec3(1.0)
        .prop_filter("axis away from zero", |v| v.norm() > 0.2)
        .prop_map(|v| v.normalize())
}

/// A physically valid inertia: positive mass, rotational inertia `R diag(σy+σz, σx+σz, σx+σy) Rᵀ`
/// with σ > 0 (positive definite, strict triangle inequality).
pub fn inertia(
    mass: std::ops::Range<f64>,
    size: f64,
) -> impl Strategy<Value = SpatialInertia> + Clone {
    (
        mass,
        vec3(0.5 * size),
        0.05..1.0f64,
        0.05..1.0f64,
        0.05..1.0f64,
        rotation(),
    )
        .prop_map(move |(m, c, sx, sy, sz, r)| {
            let s = m * size * size * 0.2;
            let d = Mat3::from_diagonal(&Vec3::new(s * (sy + sz), s * (sx + sz), s * (sx + sy)));
            SpatialInertia::new(m, c, r * d * r.transpose())
        })
}

fn body_strategy() -> impl Strategy<Value = (u32, bool, Vec3, Mat3, Vec3, SpatialInertia)> + Clone {
    (
        any::<u32>(),
        prop::bool::weighted(0.8),
        unit_axis(),
        rotation(),
        vec3(0.8),
        inertia(0.5..5.0, 1.0),
    )
}

/// A random kinematic tree with `n` joints in `nrange` (parents random, joints
/// revolute (80 %) or prismatic, random unit axes and placements), plus one
/// extra frame `ee` on the last body.
pub fn model(nrange: std::ops::RangeInclusive<usize>) -> impl Strategy<Value = Model> {
    (
        inertia(20.0..60.0, 1.5),
        prop::collection::vec(body_strategy(), nrange),
        vec3(0.5),
        rotation(),
    )
        .prop_map(|(base, bodies, ee_t, ee_r)| build(base, &bodies, ee_t, ee_r, false))
}

/// As [`model`], a serial chain: every body's parent is the one before it (the algorithms'
/// serial-chain paths, which skip clearing the entries of unrelated joints).
pub fn chain(nrange: std::ops::RangeInclusive<usize>) -> impl Strategy<Value = Model> {
    (
        inertia(20.0..60.0, 1.5),
        prop::collection::vec(body_strategy(), nrange),
        vec3(0.5),
        rotation(),
    )
        .prop_map(|(base, bodies, ee_t, ee_r)| build(base, &bodies, ee_t, ee_r, true))
}

/// A random serial chain together with a state for it.
pub fn chain_and_state(
    nrange: std::ops::RangeInclusive<usize>,
) -> impl Strategy<Value = (Model, State)> {
    chain(nrange).prop_flat_map(|m| {
        let n = m.nq();
        (Just(m), state(n))
    })
}

fn build(
    base: SpatialInertia,
    specs: &[(u32, bool, Vec3, Mat3, Vec3, SpatialInertia)],
    ee_t: Vec3,
    ee_r: Mat3,
    serial: bool,
) -> Model {
    let mut bodies = vec![Body {
        name: "base".into(),
        parent: None,
        joint: None,
        placement: Transform::identity(),
        inertia: base,
    }];
    for (k, (p, rev, axis, rot, t, inertia)) in specs.iter().enumerate() {
        let i = k + 1;
        bodies.push(Body {
            name: format!("link{i}"),
            parent: Some(if serial { i - 1 } else { *p as usize % i }),
            joint: Some(Joint {
                name: format!("joint{i}"),
                kind: if *rev {
                    JointKind::Revolute
                } else {
                    JointKind::Prismatic
                },
                axis: *axis,
                limits: None,
            }),
            placement: Transform::new(*rot, *t),
            inertia: *inertia,
        });
    }
    let nb = bodies.len();
    let mut frames: Vec<Frame> = bodies
        .iter()
        .enumerate()
        .map(|(i, b)| Frame {
            name: b.name.clone(),
            body: i,
            placement: Transform::identity(),
        })
        .collect();
    frames.push(Frame {
        name: "ee".into(),
        body: nb - 1,
        placement: Transform::new(ee_r, ee_t),
    });
    model_from_bodies("random", bodies, frames).expect("generator builds valid trees")
}

/// A random state for a model with `n` joints.
#[derive(Debug, Clone)]
pub struct State {
    pub pose: Transform,
    pub twist: Motion,
    pub q: Vec<f64>,
    pub qd: Vec<f64>,
    pub qdd: Vec<f64>,
    pub acc: Motion,
    pub tau: Vec<f64>,
}

pub fn state(n: usize) -> impl Strategy<Value = State> {
    let v = |r: f64| prop::collection::vec(-r..r, n);
    (
        vec3(3.0),
        vec3(5.0),
        vec3(1.0),
        vec3(1.0),
        v(3.0),
        v(2.0),
        v(2.0),
        vec3(1.0),
        vec3(1.0),
        v(5.0),
    )
        .prop_map(|(rv, t, vl, va, q, qd, qdd, al, aa, tau)| State {
            pose: Transform::new(Rotation3::from_scaled_axis(rv).into_inner(), t),
            twist: Motion::new(vl, va),
            q,
            qd,
            qdd,
            acc: Motion::new(al, aa),
            tau,
        })
}

/// A model together with a state for it.
pub fn model_and_state(
    nrange: std::ops::RangeInclusive<usize>,
) -> impl Strategy<Value = (Model, State)> {
    model(nrange).prop_flat_map(|m| {
        let n = m.nq();
        (Just(m), state(n))
    })
}

/// `exp([θ]×) R`.
pub fn rotate(theta: &Vec3, r: &Mat3) -> Mat3 {
    Rotation3::from_scaled_axis(*theta).into_inner() * r
}

/// The rotation vector of `R` (log map).
pub fn log(r: &Mat3) -> Vec3 {
    UnitQuaternion::from_matrix(r).scaled_axis()
}

/// Max-abs norm of a matrix.
pub fn amax(m: &nalgebra::DMatrix<f64>) -> f64 {
    m.amax()
}

/// Sum over bodies of `m_i |ċ_i|` and of `|I_Ci ω_i| + m_i |c_i × ċ_i|`: the scale against
/// which momentum drift is measured (the momentum magnitudes that cancel in the total).
pub fn momentum_scale(
    m: &Model,
    d: &mut ffsm_dynamics::Data,
    s: &ffsm_dynamics::FloatingState,
) -> (f64, f64) {
    ffsm_dynamics::forward_velocity(
        m,
        d,
        &s.base_pose(),
        s.q.as_slice(),
        &s.base_twist,
        s.qd.as_slice(),
    )
    .unwrap();
    let (mut sp, mut sl) = (0.0, 0.0);
    for (i, b) in m.bodies().iter().enumerate() {
        let x = d.body_pose(i).unwrap();
        let t = d.body_twist(i).unwrap();
        let c = x.act_point(&b.inertia.com);
        let cd = t.lin + t.ang.cross(&(c - x.trans));
        let ic = x.rot * b.inertia.inertia_com * x.rot.transpose();
        sp += b.inertia.mass * cd.norm();
        sl += (ic * t.ang).norm() + b.inertia.mass * c.cross(&cd).norm();
    }
    (sp, sl)
}

/// Smooth random torques `τ_j(t) = Σ_k a_jk sin(ω_jk t + φ_jk)` (two harmonics per joint).
#[derive(Debug, Clone)]
pub struct Torques {
    /// Optional mixing `τ = M s(t)` (e.g. `M = H*(q₀)·scale`, turning `s` into accelerations).
    pub mix: Option<nalgebra::DMatrix<f64>>,
    pub a: Vec<[f64; 2]>,
    pub w: Vec<[f64; 2]>,
    pub phi: Vec<[f64; 2]>,
}

impl Torques {
    pub fn eval(&self, t: f64, out: &mut [f64]) {
        let s: Vec<f64> = (0..out.len())
            .map(|j| {
                (0..2)
                    .map(|k| self.a[j][k] * (self.w[j][k] * t + self.phi[j][k]).sin())
                    .sum()
            })
            .collect();
        match &self.mix {
            None => out.copy_from_slice(&s),
            Some(m) => {
                let v = m * nalgebra::DVector::from_vec(s);
                out.copy_from_slice(v.as_slice());
            }
        }
    }
}

pub fn torques(n: usize, amp: f64) -> impl Strategy<Value = Torques> {
    let pair = move |lo: f64, hi: f64| (lo..hi, lo..hi).prop_map(|(a, b)| [a, b]);
    (
        prop::collection::vec(pair(-amp, amp), n),
        prop::collection::vec(pair(0.5, 6.0), n),
        prop::collection::vec(pair(0.0, std::f64::consts::TAU), n),
    )
        .prop_map(|(a, w, phi)| Torques {
            mix: None,
            a,
            w,
            phi,
        })
}

/// The paper's 7-DOF arm with the 25 t payload (robots/ffsm7.urdf + robots/ffsm7.payload.ron).
pub fn ffsm7() -> Model {
    let root = concat!(env!("CARGO_MANIFEST_DIR"), "/../../robots/");
    let m = Model::from_urdf_file(format!("{root}ffsm7.urdf")).expect("ffsm7.urdf loads");
    let p = ffsm_dynamics::Payload::from_ron_file(format!("{root}ffsm7.payload.ron"))
        .expect("payload loads");
    m.with_payload(&p).expect("payload applies")
}
