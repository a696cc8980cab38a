<?xml version="1.0"?>
<!-- Test robot for the animation page: a planar 2-link arm on a free-floating base, with a box, a cylinder, a sphere and an STL mesh as visuals (link2 has none and is drawn as a capsule). -->
<robot name="visual2">
  <material name="grey"><color rgba="0.6 0.6 0.6 1"/></material>
  <link name="base">
    <inertial><origin xyz="0 0 0"/><mass value="100"/>
      <inertia ixx="10" ixy="0" ixz="0" iyy="10" iyz="0" izz="10"/></inertial>
    <visual><geometry><box size="1 1 1"/></geometry><material name="grey"/></visual>
  </link>
  <link name="link1">
    <inertial><origin xyz="0.5 0 0"/><mass value="10"/>
      <inertia ixx="0.05" ixy="0" ixz="0" iyy="0.9" iyz="0" izz="0.9"/></inertial>
    <visual><origin xyz="0.5 0 0" rpy="0 1.5707963 0"/><geometry><cylinder radius="0.05" length="1"/></geometry></visual>
    <visual><geometry><sphere radius="0.08"/></geometry></visual>
  </link>
  <link name="link2">
    <inertial><origin xyz="0.5 0 0"/><mass value="10"/>
      <inertia ixx="0.05" ixy="0" ixz="0" iyy="0.9" iyz="0" izz="0.9"/></inertial>
  </link>
  <link name="ee">
    <visual><geometry><mesh filename="tool.stl" scale="0.1 0.1 0.1"/></geometry></visual>
  </link>
  <joint name="joint1" type="revolute">
    <parent link="base"/><child link="link1"/><origin xyz="0.5 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/><limit lower="-3.14" upper="3.14" effort="100" velocity="1"/>
  </joint>
  <joint name="joint2" type="revolute">
    <parent link="link1"/><child link="link2"/><origin xyz="1 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/><limit lower="-3.14" upper="3.14" effort="100" velocity="1"/>
  </joint>
  <joint name="ee_joint" type="fixed">
    <parent link="link2"/><child link="ee"/><origin xyz="1 0 0" rpy="0 0 0"/>
  </joint>
</robot>
