//! Shared property-test machinery: a seeded proptest runner that counts cases, and strategies for rotations, transforms, spatial vectors and physically valid inertias.
#![allow(dead_code)]

use ffsm_spatial::{Force, Mat3, Motion, SpatialInertia, Transform, Vec3};
use nalgebra::{Quaternion, UnitQuaternion, Vector4};
use proptest::prelude::*;
use proptest::test_runner::{Config, RngAlgorithm, TestCaseError, TestRng, TestRunner};
use std::cell::Cell;
use std::f64::consts::PI;

/// Number of cases per property: `FFSM_PROPTEST_CASES` or 256.
pub fn cases() -> u32 {
    std::env::var("FFSM_PROPTEST_CASES")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(256)
}

/// A deterministic 32-byte seed derived from the property's name (FNV-1a, expanded).
fn seed_for(name: &str) -> [u8; 32] {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for b in name.bytes() {
        h ^= u64::from(b);
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    let mut seed = [0u8; 32];
    for (i, chunk) in seed.chunks_mut(8).enumerate() {
        let v = h.wrapping_add(0x9e37_79b9_7f4a_7c15_u64.wrapping_mul(i as u64 + 1));
        let v = (v ^ (v >> 31)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        chunk.copy_from_slice(&v.to_le_bytes());
    }
    seed
}

/// Runs `test` on [`cases`] values of `strategy` with a ChaCha RNG seeded from
/// `name` (reproducible in CI, shrinking on failure), and asserts that at
/// least that many cases were run.
pub fn check<S: Strategy>(
    name: &str,
    strategy: S,
    test: impl Fn(S::Value) -> Result<(), TestCaseError>,
) where
    S::Value: std::fmt::Debug,
{
    let n = cases();
    let config = Config {
        cases: n,
        rng_algorithm: RngAlgorithm::ChaCha,
        failure_persistence: None,
        ..Config::default()
    };
    let rng = TestRng::from_seed(RngAlgorithm::ChaCha, &seed_for(name));
    let mut runner = TestRunner::new_with_rng(config, rng);
    let seen = Cell::new(0u32);
    let result = runner.run(&strategy, |v| {
        seen.set(seen.get() + 1);
        test(v)
    });
    if let Err(e) = result {
        panic!("property `{name}` failed: {e}");
    }
    assert!(
        seen.get() >= n,
        "property `{name}` ran {} cases, expected at least {n}",
        seen.get()
    );
}

/// Fails the case unless `value ≤ bound` (an inequality the property asserts, such as a sign or a
/// range; equalities go through [`ensure_abs!`]), naming the quantity.
pub fn ensure_le(what: &str, value: f64, bound: f64) -> Result<(), TestCaseError> {
    if value <= bound {
        Ok(())
    } else {
        Err(TestCaseError::fail(format!(
            "{what}: {value:e} exceeds {bound:e}"
        )))
    }
}

/// `Ok(())` if `a` and `b` agree entry by entry within the absolute tolerance `tol`
/// (`approx::abs_diff_eq!`), otherwise a failed case naming the quantity and showing both sides.
#[allow(unused_macros)]
macro_rules! ensure_abs {
    ($what:expr, $a:expr, $b:expr, $tol:expr $(,)?) => {{
        let (a, b, tol) = (&$a, &$b, $tol);
        if approx::abs_diff_eq!(*a, *b, epsilon = tol) {
            Ok::<(), proptest::test_runner::TestCaseError>(())
        } else {
            Err(proptest::test_runner::TestCaseError::fail(format!(
                "{}: {:?} and {:?} differ by more than {:e}",
                $what, a, b, tol
            )))
        }
    }};
}
#[allow(unused_imports)]
pub(crate) use ensure_abs;

/// [`ensure_abs!`] for two unit quaternions as rotations: `b` is compared with the sign that agrees
/// with `a` (q and −q are the same rotation).
#[allow(unused_macros)]
macro_rules! ensure_quat {
    ($what:expr, $a:expr, $b:expr, $tol:expr $(,)?) => {{
        let (a, b) = $crate::common::aligned_wxyz(&$a, &$b);
        $crate::common::ensure_abs!($what, a, b, $tol)
    }};
}
#[allow(unused_imports)]
pub(crate) use ensure_quat;

/// The `[w, x, y, z]` components of `a` and of `b`, `b`'s sign chosen to agree with `a`'s.
pub fn aligned_wxyz(
    a: &UnitQuaternion<f64>,
    b: &UnitQuaternion<f64>,
) -> (Vector4<f64>, Vector4<f64>) {
    let (a, b) = (a.into_inner().coords, b.into_inner().coords);
    if a.dot(&b) >= 0.0 { (a, b) } else { (a, -b) }
}

/// A 3-vector with components in `[-r, r]`.
pub fn vec3(r: f64) -> impl Strategy<Value = Vec3> {
    (-r..=r, -r..=r, -r..=r).prop_map(|(x, y, z)| Vec3::new(x, y, z))
}

/// A unit 3-vector.
pub fn unit_vec3() -> impl Strategy<Value = Vec3> {
    vec3(1.0)
        .prop_filter("axis too short to normalise", |v| v.norm() > 0.1)
        .prop_map(|v| v.normalize())
}

/// A uniformly distributed rotation matrix, built through nalgebra (independent of the crate).
pub fn rotation() -> impl Strategy<Value = Mat3> {
    (-1.0..=1.0f64, -1.0..=1.0f64, -1.0..=1.0f64, -1.0..=1.0f64)
        .prop_filter("quaternion too short", |(w, x, y, z)| {
            w * w + x * x + y * y + z * z > 0.01
        })
        .prop_map(|(w, x, y, z)| {
            UnitQuaternion::from_quaternion(Quaternion::new(w, x, y, z))
                .to_rotation_matrix()
                .into_inner()
        })
}

/// A rotation vector with angle in `[0, max_angle]`.
pub fn rot_vec(max_angle: f64) -> impl Strategy<Value = Vec3> {
    (unit_vec3(), 0.0..=max_angle).prop_map(|(a, t)| a * t)
}

/// A rotation vector with angle 0 or `10^e`, `e ∈ [-20, -9]` (within 1e-9 of 0).
pub fn rot_vec_near_zero() -> impl Strategy<Value = Vec3> {
    (
        unit_vec3(),
        prop_oneof![1 => Just(0.0), 9 => (-20.0..=-9.0f64).prop_map(|e| 10f64.powf(e))],
    )
        .prop_map(|(a, t)| a * t)
}

/// A rotation vector with angle `π − δ`, `δ = 10^e`, `e ∈ [lo, hi]`.
pub fn rot_vec_near_pi(lo: f64, hi: f64) -> impl Strategy<Value = Vec3> {
    (unit_vec3(), lo..=hi).prop_map(|(a, e)| a * (PI - 10f64.powf(e)))
}

/// A rotation vector with angle exactly `π` (one case in ten) or within
/// `1e-9` of it (`π − 10^e`, `e ∈ [-16, -9]`).
pub fn rot_vec_at_or_near_pi() -> impl Strategy<Value = Vec3> {
    prop_oneof![
        1 => unit_vec3().prop_map(|a| a * PI),
        9 => rot_vec_near_pi(-16.0, -9.0),
    ]
}

/// A rigid transform: uniform rotation, translation in `[-5, 5]³`.
pub fn transform() -> impl Strategy<Value = Transform> {
    (rotation(), vec3(5.0)).prop_map(|(r, p)| Transform::new(r, p))
}

/// A motion vector with components in `[-10, 10]`.
pub fn motion() -> impl Strategy<Value = Motion> {
    (vec3(10.0), vec3(10.0)).prop_map(|(l, a)| Motion::new(l, a))
}

/// A force vector with components in `[-10, 10]`.
pub fn force() -> impl Strategy<Value = Force> {
    (vec3(10.0), vec3(10.0)).prop_map(|(l, a)| Force::new(l, a))
}

/// A physically valid inertia: mass in `[0.1, 100]`, com in `[-2, 2]³`, and
/// `I_c = m Q diag(Jy+Jz, Jx+Jz, Jx+Jy) Qᵀ` from positive second moments
/// `J ∈ [0.01, 4]³` of the mass distribution and a uniform rotation `Q`, so
/// `I_c` is positive definite and its principal moments satisfy the triangle
/// inequality strictly.
pub fn inertia() -> impl Strategy<Value = SpatialInertia> {
    (
        0.1..=100.0f64,
        vec3(2.0),
        (0.01..=4.0f64, 0.01..=4.0f64, 0.01..=4.0f64),
        rotation(),
    )
        .prop_map(|(m, c, (jx, jy, jz), q)| {
            let d = Mat3::from_diagonal(&Vec3::new(jy + jz, jx + jz, jx + jy)) * m;
            SpatialInertia::new(m, c, q * d * q.transpose())
        })
}

/// The 6×6 permutation that swaps the linear and angular 3-blocks
/// (Featherstone's angular-first order ↔ the crate's linear-first order).
pub fn swap_blocks() -> nalgebra::Matrix6<f64> {
    let mut p = nalgebra::Matrix6::zeros();
    for i in 0..3 {
        p[(i, i + 3)] = 1.0;
        p[(i + 3, i)] = 1.0;
    }
    p
}
