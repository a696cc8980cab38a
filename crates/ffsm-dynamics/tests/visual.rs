//! The URDF's `<visual>` geometry as the loader keeps it: shapes, origins, colours, the frame of a merged fixed link, and the typed error of a bad size.

use approx::assert_relative_eq;
use ffsm_dynamics::{Model, ModelError, VisualGeometry};

const URDF: &str = r#"<robot name="vis">
  <material name="blue"><color rgba="0 0 1 1"/></material>
  <link name="base">
    <inertial><mass value="10"/><inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial>
    <visual><origin xyz="0 0 0.5" rpy="0 0 0"/><geometry><box size="1 2 3"/></geometry>
      <material name="blue"/></visual>
  </link>
  <link name="arm">
    <inertial><mass value="1"/><inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial>
    <visual><geometry><cylinder radius="0.1" length="2"/></geometry>
      <material name="red"><color rgba="1 0 0 0.5"/></material></visual>
    <visual><geometry><sphere radius="0.2"/></geometry></visual>
  </link>
  <link name="tool">
    <visual><geometry><mesh filename="tool.stl" scale="2 2 2"/></geometry></visual>
  </link>
  <joint name="elbow" type="revolute">
    <parent link="base"/><child link="arm"/>
    <axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="10" velocity="1"/>
  </joint>
  <joint name="mount" type="fixed">
    <parent link="arm"/><child link="tool"/><origin xyz="0 0 1"/>
  </joint>
</robot>"#;

#[test]
fn visuals_are_kept_per_link_frame() {
    let m = Model::from_urdf_str(URDF, "vis.urdf").unwrap();
    let v = m.visuals();
    assert_eq!(v.len(), 4);
    assert_eq!(m.frames()[v[0].frame].name, "base");
    assert_relative_eq!(v[0].origin.trans[2], 0.5);
    assert_eq!(
        v[0].geometry,
        VisualGeometry::Box {
            size: [1.0, 2.0, 3.0].into()
        }
    );
    // A colour named only by a robot-level material is taken from it.
    assert_eq!(v[0].rgba, Some([0.0, 0.0, 1.0, 1.0]));
    assert_eq!(v[1].rgba, Some([1.0, 0.0, 0.0, 0.5]));
    assert_eq!(
        v[1].geometry,
        VisualGeometry::Cylinder {
            radius: 0.1,
            length: 2.0
        }
    );
    assert_eq!(v[2].rgba, None);
    // The merged fixed link keeps its own frame, on the arm's body, 1 m up.
    let tool = &m.frames()[v[3].frame];
    assert_eq!(tool.name, "tool");
    assert_eq!(tool.body, 1);
    assert_relative_eq!(tool.placement.trans[2], 1.0);
    assert_eq!(
        v[3].geometry,
        VisualGeometry::Mesh {
            filename: "tool.stl".into(),
            scale: [2.0, 2.0, 2.0].into()
        }
    );
}

#[test]
fn visuals_leave_the_dynamics_alone() {
    let with = Model::from_urdf_str(URDF, "vis.urdf").unwrap();
    let stripped: String = URDF
        .split("<visual>")
        .enumerate()
        .map(|(i, s)| {
            if i == 0 {
                s.to_string()
            } else {
                s.split_once("</visual>").unwrap().1.to_string()
            }
        })
        .collect();
    let without = Model::from_urdf_str(&stripped, "novis.urdf").unwrap();
    assert!(without.visuals().is_empty());
    assert_eq!(with.bodies(), without.bodies());
    assert_eq!(with.frames(), without.frames());
}

#[test]
fn bad_visual_size_is_a_typed_error() {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../tests/corpus/urdf/negative_visual_box.urdf"
    );
    let err = Model::from_urdf_file(path).unwrap_err();
    let msg = err.to_string();
    assert!(matches!(err, ModelError::InvalidVisual { .. }), "{err:?}");
    for part in [
        "negative_visual_box.urdf",
        "link `arm` <visual> 1",
        "box size",
        "-0.2",
    ] {
        assert!(msg.contains(part), "message lacks `{part}`: {msg}");
    }
}
