//! The paper's robot (`robots/ffsm7.urdf` + `robots/ffsm7.payload.ron`): masses, joint-axis layout, booms, limits, and forward kinematics against the DH table and the reference end-effector point.

use ffsm_dynamics::{JointKind, Model, Payload};
use ffsm_spatial::{Mat3, Transform, Vec3};
use std::path::PathBuf;

fn robots(rel: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../robots")
        .join(rel)
}

fn load() -> (Model, Model) {
    let bare = Model::from_urdf_file(robots("ffsm7.urdf")).unwrap();
    let payload = Payload::from_ron_file(robots("ffsm7.payload.ron")).unwrap();
    let loaded = bare.with_payload(&payload).unwrap();
    (bare, loaded)
}

fn deg(v: &[f64]) -> Vec<f64> {
    v.iter().map(|d| d.to_radians()).collect()
}

/// q_ini of the paper (Section 5), degrees.
const Q_INI_DEG: [f64; 7] = [-20.0, 0.0, -10.0, -140.0, 110.0, 155.0, 70.0];

/// Standard DH (paper Table 1 read as T_i = RotZ(θ_i) TransZ(d_i) TransX(a_i) RotX(α_i))
/// with θ_i = q_i + offset_i, frame 0 at [-0.2, 0, 2] m in the base frame. Written
/// independently of the URDF: returns DH frames 0..=7 in the base frame.
fn dh_frames(q: &[f64]) -> Vec<Transform> {
    let d = [1.2, 0.53, 0.0, 0.53 + 0.52 + 0.53, 0.0, 0.53, 1.2];
    let a = [0.0, 0.0, 5.8, 5.8, 0.0, 0.0, 0.0];
    let alpha = deg(&[90.0, -90.0, 0.0, 0.0, 90.0, -90.0, 0.0]);
    let offset = deg(&[0.0, 90.0, 0.0, 0.0, 0.0, -90.0, 0.0]);
    let rz = |t: f64| Mat3::new(t.cos(), -t.sin(), 0.0, t.sin(), t.cos(), 0.0, 0.0, 0.0, 1.0);
    let rx = |t: f64| Mat3::new(1.0, 0.0, 0.0, 0.0, t.cos(), -t.sin(), 0.0, t.sin(), t.cos());
    let mut t = Transform::from_translation(Vec3::new(-0.2, 0.0, 2.0));
    let mut out = vec![t];
    for i in 0..7 {
        let step = Transform::from_rotation(rz(q[i] + offset[i]))
            .compose(&Transform::from_translation(Vec3::new(0.0, 0.0, d[i])))
            .compose(&Transform::from_translation(Vec3::new(a[i], 0.0, 0.0)))
            .compose(&Transform::from_rotation(rx(alpha[i])));
        t = t.compose(&step);
        out.push(t);
    }
    out
}

#[test]
fn masses_and_payload() {
    let (bare, loaded) = load();
    assert_eq!(bare.nq(), 7);
    assert_eq!(
        bare.joint_names(),
        [
            "joint1", "joint2", "joint3", "joint4", "joint5", "joint6", "joint7"
        ]
    );
    // 75 000 + 30 + 30 + 70 + 75 + 30 + 30 + 40 (Table 2) + 25 000 (payload).
    approx::assert_abs_diff_eq!(bare.total_mass(), 75_305.0, epsilon = 1e-9);
    approx::assert_abs_diff_eq!(loaded.total_mass(), 100_305.0, epsilon = 1e-9);
    let base = bare.base_inertia();
    assert_eq!(base.mass, 75_000.0);
    assert_eq!(base.com, Vec3::zeros());
    assert_eq!(base.inertia_com, Mat3::identity() * 7.5e4);
    // The payload sits at the ee origin, i.e. 1.2 m along link 7's z axis, axes along link 7's.
    let p = loaded.payload().unwrap();
    assert_eq!(p.attached_to, "ee");
    assert_eq!(loaded.bodies()[p.body].name, "link7");
    approx::assert_abs_diff_eq!(p.com, Vec3::new(0.0, 0.0, 1.2), epsilon = 1e-15);
    assert_eq!(p.mass, 2.5e4);
    approx::assert_abs_diff_eq!(
        p.inertia,
        Mat3::from_diagonal(&Vec3::new(6.34e5, 6.36e4, 6.34e5)),
        epsilon = 1e-9
    );
    // `ee` is a massless frame merged into link 7.
    assert_eq!(bare.bodies().len(), 8);
    assert_eq!(bare.frame("ee").unwrap().body, 7);
}

#[test]
fn urdf_matches_the_standard_dh_table() {
    let (bare, _) = load();
    let configs = [
        vec![0.0; 7],
        deg(&Q_INI_DEG),
        vec![0.3, -1.1, 2.0, -0.7, 0.4, 2.9, -2.2],
        vec![-3.0, 2.5, -0.1, 1.7, -2.6, 0.9, 4.0],
    ];
    for q in &configs {
        let dh = dh_frames(q);
        let bodies = bare.body_placements(q).unwrap();
        for (i, body) in bodies.iter().enumerate().skip(1) {
            // Body i's frame = DH frame i-1 turned by θ_i: same origin, z = joint axis.
            assert!(
                approx::abs_diff_eq!(body.trans, dh[i - 1].trans, epsilon = 1e-12),
                "joint {i} origin"
            );
            let axis = body.rot * bare.bodies()[i].joint.as_ref().unwrap().axis;
            assert!(
                approx::abs_diff_eq!(axis, dh[i - 1].rot.column(2).into_owned(), epsilon = 1e-12),
                "joint {i} axis"
            );
        }
        let ee = bare.frame_placement(q, "ee").unwrap();
        approx::assert_abs_diff_eq!(ee.trans, dh[7].trans, epsilon = 1e-12);
        approx::assert_abs_diff_eq!(ee.rot, dh[7].rot, epsilon = 1e-12);
    }
}

#[test]
fn end_effector_at_q_ini_matches_the_reference_model() {
    let (bare, loaded) = load();
    let q = deg(&Q_INI_DEG);
    let ee = bare.frame_placement(&q, "ee").unwrap().trans;
    eprintln!("EE at q_ini (base at origin, identity attitude): {ee:?}");
    // docs/robot-model.md, "Reference numbers": (-3.58, -3.18, 2.72) m, given to 1 cm.
    let reference = Vec3::new(-3.58, -3.18, 2.72);
    assert!(
        approx::abs_diff_eq!(ee, reference, epsilon = 0.01),
        "EE {ee:?}"
    );
    // The payload does not move frames.
    let ee2 = loaded.frame_placement(&q, "ee").unwrap().trans;
    assert_eq!(ee, ee2);
}

/// Joint-axis classification at q = 0, base frame. At q = 0 the arm stands
/// straight along the base z axis, so both booms point along +z. Here
/// *roll* = axis along the boom direction, *pitch* = axis perpendicular to the
/// booms and parallel to the elbow axis (joint 4, which swings boom 2 against
/// boom 1 in one plane), *yaw* = axis perpendicular to both.
#[test]
fn joint_layout_is_roll_yaw_pitch_pitch_pitch_yaw_roll() {
    let (bare, _) = load();
    let q0 = [0.0; 7];
    let pl = bare.body_placements(&q0).unwrap();
    let axis = |i: usize| pl[i].rot * bare.bodies()[i].joint.as_ref().unwrap().axis;
    let origin = |i: usize| pl[i].trans;
    let boom1 = (origin(4) - origin(3)).normalize();
    let pitch = axis(4);
    let yaw = boom1.cross(&pitch);
    let classify = |a: Vec3| {
        let c = |d: Vec3| approx::abs_diff_eq!(a.dot(&d).abs(), 1.0, epsilon = 1e-12);
        if c(boom1) {
            "roll"
        } else if c(pitch) {
            "pitch"
        } else if c(yaw) {
            "yaw"
        } else {
            "other"
        }
    };
    let layout: Vec<&str> = (1..=7).map(|i| classify(axis(i))).collect();
    assert_eq!(
        layout,
        ["roll", "yaw", "pitch", "pitch", "pitch", "yaw", "roll"]
    );
    // In base terms: roll = base z, yaw = base y, pitch = base x.
    approx::assert_abs_diff_eq!(boom1, Vec3::z(), epsilon = 1e-12);
    approx::assert_abs_diff_eq!(pitch.abs(), Vec3::x(), epsilon = 1e-12);

    // The two booms: the common normals between the parallel pitch axes 3-4 and
    // 4-5 are 5.8 m long (DH a3 = a4).
    let line_distance = |i: usize, j: usize| {
        let d = origin(j) - origin(i);
        let u = axis(i);
        (d - u * d.dot(&u)).norm()
    };
    approx::assert_abs_diff_eq!(line_distance(3, 4), 5.8, epsilon = 1e-12);
    approx::assert_abs_diff_eq!(line_distance(4, 5), 5.8, epsilon = 1e-12);
    // Link 3's and link 4's centres of mass lie near mid-boom (2.9 m and 2.7 m along it).
    for (i, along) in [(3, 2.9), (4, 2.7)] {
        let com = pl[i].act_point(&bare.bodies()[i].inertia.com);
        approx::assert_abs_diff_eq!((com - origin(i)).dot(&boom1), along, epsilon = 1e-12);
    }
}

#[test]
fn joint_limits_are_the_documented_assumptions() {
    let (bare, _) = load();
    for j in bare.joints() {
        assert_eq!(j.kind, JointKind::Revolute);
        let l = j.limits.unwrap();
        approx::assert_abs_diff_eq!(l.lower, -270f64.to_radians(), epsilon = 1e-14);
        approx::assert_abs_diff_eq!(l.upper, 270f64.to_radians(), epsilon = 1e-14);
        assert_eq!(l.effort, 400.0);
        approx::assert_abs_diff_eq!(l.velocity, 5f64.to_radians(), epsilon = 1e-16);
    }
    // q_ini and the reproduction's goal q_ini + [40, 30, 30, 60, -40, -30, 30]° are inside.
    let goal: Vec<f64> = Q_INI_DEG
        .iter()
        .zip([40.0, 30.0, 30.0, 60.0, -40.0, -30.0, 30.0])
        .map(|(a, b)| a + b)
        .collect();
    for q in [Q_INI_DEG.to_vec(), goal] {
        for (j, qi) in bare.joints().zip(deg(&q)) {
            let l = j.limits.unwrap();
            assert!(l.lower < qi && qi < l.upper);
        }
    }
}
