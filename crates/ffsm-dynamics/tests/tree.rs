//! Tree building from URDF: depth-first body order in a branched tree, joint kinds and limits, fixed-joint merging and payload merging checked by hand and against unmerged equivalents.

use ffsm_dynamics::{JointKind, Model, Payload};
use ffsm_spatial::{Mat3, SpatialInertia, Transform, Vec3};

const INERTIAL: &str = r#"<inertial><mass value="1"/><inertia ixx="0.1" ixy="0" ixz="0" iyy="0.1" iyz="0" izz="0.1"/></inertial>"#;

/// URDF `rpy` rotation written out independently of the crate: `Rz(y) Ry(p) Rx(r)`.
fn rpy(r: f64, p: f64, y: f64) -> Mat3 {
    let rx = Mat3::new(1.0, 0.0, 0.0, 0.0, r.cos(), -r.sin(), 0.0, r.sin(), r.cos());
    let ry = Mat3::new(p.cos(), 0.0, p.sin(), 0.0, 1.0, 0.0, -p.sin(), 0.0, p.cos());
    let rz = Mat3::new(y.cos(), -y.sin(), 0.0, y.sin(), y.cos(), 0.0, 0.0, 0.0, 1.0);
    rz * ry * rx
}

/// Rotation and translation agree entry by entry within `tol` (`approx::abs_diff_eq!`).
fn close(a: &Transform, b: &Transform, tol: f64) -> bool {
    approx::abs_diff_eq!(a.rot, b.rot, epsilon = tol)
        && approx::abs_diff_eq!(a.trans, b.trans, epsilon = tol)
}

#[test]
fn branched_tree_is_numbered_depth_first_in_file_order() {
    // Joints in the file: j_b (base→b), j_a2 (a→a2), j_a (base→a), j_b2 (b→b2), j_a3 (a→a3).
    // Children of base in file order: b, a. Depth first: base, b, b2, a, a2, a3.
    let l = |n: &str| format!(r#"<link name="{n}">{INERTIAL}</link>"#);
    let lim = r#"<limit lower="-1" upper="2" effort="5" velocity="3"/>"#;
    let xml = format!(
        r#"<robot name="branched">
        {} {} {} {} {} {}
        <joint name="j_b" type="revolute"><parent link="base"/><child link="b"/>
          <origin xyz="0 1 0"/><axis xyz="0 0 2"/>{lim}</joint>
        <joint name="j_a2" type="continuous"><parent link="a"/><child link="a2"/>
          <origin xyz="1 0 0"/><axis xyz="1 0 0"/></joint>
        <joint name="j_a" type="revolute"><parent link="base"/><child link="a"/>
          <origin xyz="0 -1 0" rpy="0 0 1.5707963267948966"/><axis xyz="0 0 1"/>{lim}</joint>
        <joint name="j_b2" type="prismatic"><parent link="b"/><child link="b2"/>
          <origin xyz="0 0 1"/><axis xyz="0 3 4"/>{lim}</joint>
        <joint name="j_a3" type="revolute"><parent link="a"/><child link="a3"/>
          <origin xyz="0 0 1"/><axis xyz="0 1 0"/>{lim}</joint>
        </robot>"#,
        l("base"),
        l("a"),
        l("a2"),
        l("a3"),
        l("b"),
        l("b2")
    );
    let m = Model::from_urdf_str(&xml, "branched").unwrap();
    let names: Vec<&str> = m.bodies().iter().map(|b| b.name.as_str()).collect();
    assert_eq!(names, ["base", "b", "b2", "a", "a2", "a3"]);
    let parents: Vec<Option<usize>> = m.bodies().iter().map(|b| b.parent).collect();
    assert_eq!(parents, [None, Some(0), Some(1), Some(0), Some(3), Some(3)]);
    assert_eq!(m.joint_names(), ["j_b", "j_b2", "j_a", "j_a2", "j_a3"]);
    assert_eq!(m.nq(), 5);
    for (i, b) in m.bodies().iter().enumerate().skip(1) {
        assert!(b.parent.unwrap() < i);
    }
    let joints: Vec<_> = m.joints().collect();
    assert_eq!(joints[0].kind, JointKind::Revolute);
    assert_eq!(joints[1].kind, JointKind::Prismatic);
    assert_eq!(joints[3].kind, JointKind::Revolute); // continuous
    assert!(joints[3].limits.is_none());
    let lim0 = joints[0].limits.unwrap();
    assert_eq!(
        (lim0.lower, lim0.upper, lim0.effort, lim0.velocity),
        (-1.0, 2.0, 5.0, 3.0)
    );
    // Axes are normalized.
    approx::assert_abs_diff_eq!(joints[0].axis, Vec3::new(0.0, 0.0, 1.0), epsilon = 1e-15);
    approx::assert_abs_diff_eq!(joints[1].axis, Vec3::new(0.0, 0.6, 0.8), epsilon = 1e-15);
    // Every link is a frame on its own body at the identity.
    assert_eq!(m.frames().len(), 6);
    for f in m.frames() {
        assert_eq!(m.bodies()[f.body].name, f.name);
        assert!(close(&f.placement, &Transform::identity(), 0.0));
    }
    assert_eq!(m.total_mass(), 6.0);

    // Placements by hand at q = [0.3, 0.5, -0.4, 0.2, 0.7]:
    // a3 = T(0,-1,0) Rz(π/2) Rz(-0.4) · T(0,0,1) Ry(0.7).
    let q = [0.3, 0.5, -0.4, 0.2, 0.7];
    let p = m.body_placements(&q).unwrap();
    let want_a3 = Transform::new(
        rpy(0.0, 0.0, std::f64::consts::FRAC_PI_2 - 0.4),
        Vec3::new(0.0, -1.0, 0.0),
    )
    .compose(&Transform::new(
        rpy(0.0, 0.7, 0.0),
        Vec3::new(0.0, 0.0, 1.0),
    ));
    assert!(close(&p[5], &want_a3, 1e-14));
    // b2 = T(0,1,0) Rz(0.3) · T(0,0,1) · T(0.5·(0,0.6,0.8)).
    let want_b2 = Transform::new(rpy(0.0, 0.0, 0.3), Vec3::new(0.0, 1.0, 0.0))
        .compose(&Transform::from_translation(Vec3::new(0.0, 0.3, 1.4)));
    assert!(close(&p[2], &want_b2, 1e-14));
}

/// A 3-link chain: base —(revolute j1)→ arm —(fixed or revolute `jf`)→ tool —(fixed `jt`)→ tip,
/// and tool —(revolute j2)→ hand. `tool` and `tip` carry mass with rotated inertial frames.
fn merge_urdf(jf_type: &str) -> String {
    format!(
        r#"<robot name="merge">
      <link name="base"><inertial><mass value="10"/><inertia ixx="3" ixy="0" ixz="0" iyy="4" iyz="0" izz="5"/></inertial></link>
      <link name="arm"><inertial><origin xyz="0.1 0 0"/><mass value="2"/>
        <inertia ixx="0.1" ixy="0" ixz="0" iyy="0.2" iyz="0" izz="0.3"/></inertial></link>
      <link name="tool"><inertial><origin xyz="0 0.1 0" rpy="0.1 0.2 0.3"/><mass value="3"/>
        <inertia ixx="0.4" ixy="0.01" ixz="-0.02" iyy="0.5" iyz="0.03" izz="0.6"/></inertial></link>
      <link name="tip"><inertial><origin xyz="0.05 0 0.02" rpy="-0.4 0.1 0.9"/><mass value="0.5"/>
        <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.02" iyz="0" izz="0.025"/></inertial></link>
      <link name="hand"><inertial><mass value="1"/><inertia ixx="0.05" ixy="0" ixz="0" iyy="0.05" iyz="0" izz="0.05"/></inertial></link>
      <joint name="j1" type="revolute"><parent link="base"/><child link="arm"/>
        <origin xyz="0 0 1"/><axis xyz="0 0 1"/><limit lower="-3" upper="3" effort="10" velocity="1"/></joint>
      <joint name="jf" type="{jf_type}"><parent link="arm"/><child link="tool"/>
        <origin xyz="0.5 0.2 -0.1" rpy="0.3 -0.2 0.7"/><axis xyz="1 0 0"/><limit lower="-3" upper="3" effort="10" velocity="1"/></joint>
      <joint name="jt" type="fixed"><parent link="tool"/><child link="tip"/>
        <origin xyz="0.2 0 0" rpy="0 0.5 0"/></joint>
      <joint name="j2" type="revolute"><parent link="tool"/><child link="hand"/>
        <origin xyz="0 0 0.3" rpy="0.2 0 0"/><axis xyz="0 1 0"/><limit lower="-3" upper="3" effort="10" velocity="1"/></joint>
    </robot>"#
    )
}

/// Composite inertia about the common centre of mass, by the parallel-axis
/// theorem in the form `Σ R I Rᵀ + m (|d|² 1 − d dᵀ)` (independent of `SpatialInertia::add`).
fn combine(parts: &[(f64, Vec3, Mat3)]) -> (f64, Vec3, Mat3) {
    let m: f64 = parts.iter().map(|p| p.0).sum();
    let c = parts.iter().fold(Vec3::zeros(), |acc, p| acc + p.1 * p.0) / m;
    let i = parts.iter().fold(Mat3::zeros(), |acc, (mk, ck, ik)| {
        let d = ck - c;
        acc + ik + (Mat3::identity() * d.norm_squared() - d * d.transpose()) * *mk
    });
    (m, c, i)
}

#[test]
fn fixed_joints_merge_into_the_parent_body() {
    let merged = Model::from_urdf_str(&merge_urdf("fixed"), "merged").unwrap();
    let names: Vec<&str> = merged.bodies().iter().map(|b| b.name.as_str()).collect();
    assert_eq!(names, ["base", "arm", "hand"]);
    assert_eq!(merged.joint_names(), ["j1", "j2"]);
    assert_eq!(merged.frame_names(), ["base", "arm", "tool", "tip", "hand"]);

    // By hand, in the arm frame.
    let arm_m_tool = Transform::new(rpy(0.3, -0.2, 0.7), Vec3::new(0.5, 0.2, -0.1));
    let tool_m_tip = Transform::new(rpy(0.0, 0.5, 0.0), Vec3::new(0.2, 0.0, 0.0));
    let arm_m_tip = arm_m_tool.compose(&tool_m_tip);
    let tool_i = Mat3::new(0.4, 0.01, -0.02, 0.01, 0.5, 0.03, -0.02, 0.03, 0.6);
    let r_tool = arm_m_tool.rot * rpy(0.1, 0.2, 0.3);
    let r_tip = arm_m_tip.rot * rpy(-0.4, 0.1, 0.9);
    let (m, c, i) = combine(&[
        (
            2.0,
            Vec3::new(0.1, 0.0, 0.0),
            Mat3::from_diagonal(&Vec3::new(0.1, 0.2, 0.3)),
        ),
        (
            3.0,
            arm_m_tool.act_point(&Vec3::new(0.0, 0.1, 0.0)),
            r_tool * tool_i * r_tool.transpose(),
        ),
        (
            0.5,
            arm_m_tip.act_point(&Vec3::new(0.05, 0.0, 0.02)),
            r_tip * Mat3::from_diagonal(&Vec3::new(0.01, 0.02, 0.025)) * r_tip.transpose(),
        ),
    ]);
    let arm = &merged.bodies()[1].inertia;
    assert_eq!(arm.mass, m);
    assert!(
        approx::abs_diff_eq!(arm.com, c, epsilon = 1e-15),
        "{} vs {}",
        arm.com,
        c
    );
    approx::assert_abs_diff_eq!(arm.inertia_com, i, epsilon = 1e-14);

    // Frames of merged links sit on the arm body.
    let tip = merged.frame("tip").unwrap();
    assert_eq!(tip.body, 1);
    assert!(close(&tip.placement, &arm_m_tip, 1e-15));
    // The hand's joint frame is placed through the merged tool link.
    let hand_place = arm_m_tool.compose(&Transform::new(
        rpy(0.2, 0.0, 0.0),
        Vec3::new(0.0, 0.0, 0.3),
    ));
    assert!(close(&merged.bodies()[2].placement, &hand_place, 1e-15));

    // Unmerged equivalent: `jf` revolute held at 0 gives the same mass
    // distribution: arm + tool composite, frames and system inertia.
    let unmerged = Model::from_urdf_str(&merge_urdf("revolute"), "unmerged").unwrap();
    assert_eq!(unmerged.joint_names(), ["j1", "jf", "j2"]);
    let ub = unmerged.bodies();
    let composite = ub[1].inertia + ub[2].inertia.transformed(&ub[2].placement);
    approx::assert_abs_diff_eq!(composite.to_matrix(), arm.to_matrix(), epsilon = 1e-13);
    assert_eq!(unmerged.total_mass(), merged.total_mass());
    for (q1, q2) in [(0.0, 0.0), (0.7, -1.2), (-2.0, 2.5)] {
        let qm = [q1, q2];
        let qu = [q1, 0.0, q2];
        let sm = merged.system_inertia(&qm).unwrap();
        let su = unmerged.system_inertia(&qu).unwrap();
        approx::assert_abs_diff_eq!(sm.to_matrix(), su.to_matrix(), epsilon = 1e-12);
        for name in ["base", "arm", "tool", "tip", "hand"] {
            let a = merged.frame_placement(&qm, name).unwrap();
            let b = unmerged.frame_placement(&qu, name).unwrap();
            assert!(close(&a, &b, 1e-14), "frame {name}");
        }
    }
}

#[test]
fn payload_merge_equals_a_fixed_payload_link() {
    // The same payload given as RON on frame `tip` and as a URDF link fixed to `tip`.
    let model = Model::from_urdf_str(&merge_urdf("fixed"), "merged").unwrap();
    let ron = r#"(attach_to: "tip", mass: 7.0,
        inertia: (ixx: 2.0, iyy: 3.0, izz: 4.0, ixy: 0.1),
        com: (0.1, -0.2, 0.3), rpy: (0.5, -0.6, 0.7))"#;
    let payload = Payload::from_ron_str(ron, "inline").unwrap();
    let with = model.with_payload(&payload).unwrap();
    let link = r#"<link name="load"><inertial><origin xyz="0.1 -0.2 0.3" rpy="0.5 -0.6 0.7"/>
        <mass value="7"/><inertia ixx="2" ixy="0.1" ixz="0" iyy="3" iyz="0" izz="4"/></inertial></link>
        <joint name="jl" type="fixed"><parent link="tip"/><child link="load"/></joint></robot>"#;
    let xml = merge_urdf("fixed").replace("</robot>", link);
    let as_link = Model::from_urdf_str(&xml, "as-link").unwrap();
    for (a, b) in with.bodies().iter().zip(as_link.bodies()) {
        approx::assert_abs_diff_eq!(
            a.inertia.to_matrix(),
            b.inertia.to_matrix(),
            epsilon = 1e-13
        );
    }
    assert_eq!(with.total_mass(), model.total_mass() + 7.0);
    // The link's own inertia is kept: body inertia = before + payload.
    let applied = with.payload().unwrap();
    assert_eq!(applied.attached_to, "tip");
    assert_eq!(applied.body, 1);
    let p = SpatialInertia::new(applied.mass, applied.com, applied.inertia);
    let sum = model.bodies()[1].inertia + p;
    approx::assert_abs_diff_eq!(
        sum.to_matrix(),
        with.bodies()[1].inertia.to_matrix(),
        epsilon = 1e-13
    );
    // Applied com: tip frame ∘ (0.1, -0.2, 0.3), in the arm body frame.
    let tip = model.frame("tip").unwrap();
    approx::assert_abs_diff_eq!(
        applied.com,
        tip.placement.act_point(&Vec3::new(0.1, -0.2, 0.3)),
        epsilon = 1e-15
    );
    // The original model is untouched.
    assert!(model.payload().is_none());
}
