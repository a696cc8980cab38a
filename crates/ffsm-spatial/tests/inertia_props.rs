//! Property tests of spatial inertia: matrix form, frame changes (X* I X⁻¹, kinetic energy, momentum), sums, positive definiteness, and agreement with clouds of point masses.

mod common;

use common::*;
use ffsm_spatial::{Force, Mat3, Mat6, Motion, SpatialInertia, Transform, Vec3, Vec6, skew};
use proptest::prelude::*;
use proptest::test_runner::TestCaseError;

/// Scale of the 6×6 inertia matrix, for relative tolerances.
fn inorm(i: &SpatialInertia) -> f64 {
    i.to_matrix().norm()
}

#[test]
fn strategy_gives_physically_valid_inertias() {
    check("valid_inertia", inertia(), |i| {
        let eig = i.inertia_com.symmetric_eigen().eigenvalues;
        let s = eig.sum();
        for k in 0..3 {
            ensure_le("principal moment ≥ 0", -eig[k], 0.0)?;
            // Triangle inequality: each principal moment ≤ the sum of the other two.
            ensure_le("triangle inequality", 2.0 * eig[k] - s, 0.0)?;
        }
        ensure_le("mass ≥ 0", -i.mass, 0.0)?;
        let m = i.to_matrix();
        ensure_abs!("6×6 symmetric", m, m.transpose(), 1e-15 * m.norm())?;
        if m.cholesky().is_none() {
            return Err(TestCaseError::fail("6×6 inertia not positive definite"));
        }
        Ok(())
    });
}

#[test]
fn mul_motion_is_the_matrix_product() {
    check("mul_motion", (inertia(), motion()), |(i, v)| {
        let h = i.mul_motion(&v);
        let hm = i.to_matrix() * v.to_vector();
        ensure_abs!(
            "I v",
            h.to_vector(),
            hm,
            1e-13 * inorm(&i) * v.to_vector().norm()
        )?;
        let ke = 0.5 * v.to_vector().dot(&hm);
        ensure_abs!(
            "KE = ½ vᵀ I v",
            i.kinetic_energy(&v),
            ke,
            1e-13 * inorm(&i) * v.to_vector().norm_squared()
        )?;
        ensure_le("KE ≥ 0", -i.kinetic_energy(&v), 0.0)?;
        // Rotational inertia about the origin (parallel axis), the lower-right block.
        ensure_abs!(
            "I_o block",
            i.inertia_origin(),
            i.to_matrix().fixed_view::<3, 3>(3, 3).into_owned(),
            0.0
        )
    });
}

#[test]
fn transformed_inertia_is_congruence_and_preserves_energy() {
    check(
        "inertia_transform",
        (inertia(), transform(), motion()),
        |(ib, x, vb)| {
            let ia = ib.transformed(&x);
            let s = 1.0 + x.trans.norm();
            let xinv = x.inverse().to_motion_matrix();
            let congruence: Mat6 = x.to_force_matrix() * ib.to_matrix() * xinv;
            ensure_abs!(
                "mat(X I) = X* I X⁻¹",
                ia.to_matrix(),
                congruence,
                1e-13 * s * s * inorm(&ib)
            )?;
            let va = x.act_motion(&vb);
            let ke = ib.kinetic_energy(&vb);
            ensure_abs!(
                "KE(I_b, v_b) = KE(X I_b, X v_b)",
                ia.kinetic_energy(&va),
                ke,
                1e-13 * s * s * inorm(&ib) * vb.to_vector().norm_squared()
            )?;
            // Momentum is a force vector: X*(I v) = (X I)(X v).
            let h: Force = x.act_force(&ib.mul_motion(&vb));
            ensure_abs!(
                "X*(I v) = (X I)(X v)",
                h.to_vector(),
                ia.mul_motion(&va).to_vector(),
                1e-13 * s * s * inorm(&ib) * vb.to_vector().norm()
            )?;
            let back = ia.inv_transformed(&x);
            ensure_abs!(
                "inv_transformed ∘ transformed = id",
                back.to_matrix(),
                ib.to_matrix(),
                1e-13 * s * s * inorm(&ib)
            )?;
            // Composition: transforming by A then B equals transforming by B·A.
            let twice = ib.transformed(&x).transformed(&x);
            ensure_abs!(
                "transform by X twice = by X·X",
                twice.to_matrix(),
                ib.transformed(&(x * x)).to_matrix(),
                1e-12 * s * s * s * s * inorm(&ib)
            )
        },
    );
}

#[test]
fn sum_of_inertias_is_sum_of_matrices() {
    check(
        "inertia_sum",
        (inertia(), inertia(), transform()),
        |(a, b, x)| {
            // Put b somewhere else first so the centres differ substantially.
            let b = b.transformed(&x);
            let s = a + b;
            let scale = inorm(&a) + inorm(&b);
            ensure_abs!(
                "mat(I₁ + I₂) = mat(I₁) + mat(I₂)",
                s.to_matrix(),
                (a.to_matrix() + b.to_matrix()),
                1e-13 * scale
            )?;
            let mut t = a;
            t += b;
            ensure_abs!("+= agrees with +", t.to_matrix(), s.to_matrix(), 0.0)?;
            ensure_abs!(
                "zero is neutral",
                (a + SpatialInertia::zero()).to_matrix(),
                a.to_matrix(),
                1e-14 * inorm(&a)
            )
        },
    );
}

#[test]
fn sum_of_massless_rotational_inertias() {
    // Massless bodies with rotational inertia (a degenerate but legal URDF
    // input): the matrices are [[0, 0], [0, I]] and must still add.
    let a = SpatialInertia::new(
        0.0,
        Vec3::new(1.0, 2.0, 3.0),
        Mat3::from_diagonal(&Vec3::new(1.0, 2.0, 3.0)),
    );
    let b = SpatialInertia::new(0.0, Vec3::new(-1.0, 0.0, 0.5), Mat3::identity() * 0.5);
    let s = a + b;
    assert_eq!(s.mass, 0.0);
    approx::assert_abs_diff_eq!(
        s.to_matrix(),
        a.to_matrix() + b.to_matrix(),
        epsilon = 1e-15
    );
    assert_eq!(s.to_matrix()[(3, 3)], 1.5);
}

/// Up to four point masses `(m, x)` with `m ∈ [0.1, 10]`, `x ∈ [-3, 3]³`.
fn point_cloud() -> impl Strategy<Value = Vec<(f64, Vec3)>> {
    prop::collection::vec((0.1..=10.0f64, vec3(3.0)), 1..=4)
}

#[test]
fn inertia_of_point_masses_matches_direct_sums() {
    check("point_masses", (point_cloud(), motion()), |(pts, v)| {
        // Build the body from point inertias (m, x, 0) with Add, then compare
        // with sums over the points computed from first principles.
        let body = pts.iter().fold(SpatialInertia::zero(), |acc, (m, x)| {
            acc + SpatialInertia::new(*m, *x, Mat3::zeros())
        });
        let mut mat = Mat6::zeros();
        let mut ke = 0.0;
        let mut p = Vec3::zeros();
        let mut l = Vec3::zeros();
        for (m, x) in &pts {
            let xx = skew(x);
            let mut pm = Mat6::zeros();
            pm.fixed_view_mut::<3, 3>(0, 0)
                .copy_from(&(Mat3::identity() * *m));
            pm.fixed_view_mut::<3, 3>(0, 3).copy_from(&(-xx * *m));
            pm.fixed_view_mut::<3, 3>(3, 0).copy_from(&(xx * *m));
            pm.fixed_view_mut::<3, 3>(3, 3).copy_from(&(-xx * xx * *m));
            mat += pm;
            let vel = v.lin + v.ang.cross(x);
            ke += 0.5 * m * vel.norm_squared();
            p += vel * *m;
            l += x.cross(&(vel * *m));
        }
        let scale = mat.norm();
        ensure_abs!("matrix", body.to_matrix(), mat, 1e-13 * scale)?;
        let vn = v.to_vector().norm();
        ensure_abs!(
            "KE = Σ ½ m |v + ω × x|²",
            body.kinetic_energy(&v),
            ke,
            1e-13 * scale * vn * vn
        )?;
        let h: Vec6 = body.mul_motion(&v).to_vector();
        ensure_abs!(
            "linear momentum",
            h.fixed_rows::<3>(0).into_owned(),
            p,
            1e-13 * scale * vn
        )?;
        ensure_abs!(
            "angular momentum about origin",
            h.fixed_rows::<3>(3).into_owned(),
            l,
            1e-13 * scale * vn
        )?;
        let mtot: f64 = pts.iter().map(|(m, _)| m).sum();
        ensure_abs!("total mass", body.mass, mtot, 1e-14 * mtot)
    });
}

#[test]
fn kinetic_energy_of_pure_translation_and_rotation_about_com() {
    check(
        "ke_cases",
        (inertia(), vec3(10.0), vec3(10.0)),
        |(i, v, w)| {
            // Pure translation: ½ m |v|²; pure rotation about the com: ½ ωᵀ I_c ω.
            let t = Motion::new(v, Vec3::zeros());
            ensure_abs!(
                "translation",
                i.kinetic_energy(&t),
                0.5 * i.mass * v.norm_squared(),
                1e-14 * i.mass * v.norm_squared()
            )?;
            // Twist of a body spinning about its com: v at origin = −ω × c = c × ω.
            let r = Motion::new(i.com.cross(&w), w);
            let expect = 0.5 * w.dot(&(i.inertia_com * w));
            ensure_abs!(
                "rotation about com",
                i.kinetic_energy(&r),
                expect,
                1e-13 * inorm(&i) * (1.0 + i.com.norm()).powi(2) * w.norm_squared()
            )
        },
    );
}

#[test]
fn transform_by_identity_and_finite_checks() {
    check("inertia_misc", inertia(), |i| {
        ensure_abs!(
            "identity",
            i.transformed(&Transform::identity()).to_matrix(),
            i.to_matrix(),
            0.0
        )?;
        if !i.is_finite() {
            return Err(TestCaseError::fail("finite inertia reported non-finite"));
        }
        let mut bad = i;
        bad.com.x = f64::NAN;
        if bad.is_finite() {
            return Err(TestCaseError::fail("NaN com reported finite"));
        }
        Ok(())
    });
}
