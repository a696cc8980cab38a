<?xml version="1.0"?>
<!-- Test robot: a revolute joint about z, then a prismatic joint along the link (x), on a free-floating base; the slide is limited to [0, 0.4] m and the elbow-like first joint to ±160°. -->
<robot name="slider2">
  <link name="base">
    <inertial><origin xyz="0 0 0"/><mass value="100"/>
      <inertia ixx="10" ixy="0" ixz="0" iyy="10" iyz="0" izz="10"/></inertial>
  </link>
  <link name="link1">
    <inertial><origin xyz="0.5 0 0"/><mass value="10"/>
      <inertia ixx="0.05" ixy="0" ixz="0" iyy="0.9" iyz="0" izz="0.9"/></inertial>
  </link>
  <link name="slide">
    <inertial><origin xyz="0.25 0 0"/><mass value="5"/>
      <inertia ixx="0.02" ixy="0" ixz="0" iyy="0.1" iyz="0" izz="0.1"/></inertial>
  </link>
  <link name="ee"/>
  <joint name="joint1" type="revolute">
    <parent link="base"/><child link="link1"/><origin xyz="0.5 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/><limit lower="-2.792526803190927" upper="2.792526803190927" effort="100" velocity="1"/>
  </joint>
  <joint name="slide_joint" type="prismatic">
    <parent link="link1"/><child link="slide"/><origin xyz="1 0 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/><limit lower="0" upper="0.4" effort="200" velocity="0.5"/>
  </joint>
  <joint name="ee_joint" type="fixed">
    <parent link="slide"/><child link="ee"/><origin xyz="0.5 0 0" rpy="0 0 0"/>
  </joint>
</robot>
