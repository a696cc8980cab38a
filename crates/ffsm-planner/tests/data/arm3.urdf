<?xml version="1.0"?>
<!-- Test robot: a light spatial 3R arm (yaw, pitch, pitch; 1 m links of 4 kg) on a 200 kg free-floating base, the kind of small robot a new user writes first (issue 17's divergence cases). -->
<robot name="arm3">
  <link name="base">
    <inertial><origin xyz="0 0 0"/><mass value="200"/>
      <inertia ixx="30" ixy="0" ixz="0" iyy="30" iyz="0" izz="30"/></inertial>
  </link>
  <link name="link1">
    <inertial><origin xyz="0 0 0.1"/><mass value="2"/>
      <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial>
  </link>
  <link name="link2">
    <inertial><origin xyz="0.5 0 0"/><mass value="4"/>
      <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.34" iyz="0" izz="0.34"/></inertial>
  </link>
  <link name="link3">
    <inertial><origin xyz="0.5 0 0"/><mass value="4"/>
      <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.34" iyz="0" izz="0.34"/></inertial>
  </link>
  <link name="ee"/>
  <joint name="j1" type="revolute">
    <parent link="base"/><child link="link1"/><origin xyz="0 0 0.5" rpy="0 0 0"/>
    <axis xyz="0 0 1"/><limit lower="-3.14" upper="3.14" effort="50" velocity="1"/>
  </joint>
  <joint name="j2" type="revolute">
    <parent link="link1"/><child link="link2"/><origin xyz="0 0 0.2" rpy="0 0 0"/>
    <axis xyz="0 1 0"/><limit lower="-3.14" upper="3.14" effort="50" velocity="1"/>
  </joint>
  <joint name="j3" type="revolute">
    <parent link="link2"/><child link="link3"/><origin xyz="1 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/><limit lower="-3.14" upper="3.14" effort="50" velocity="1"/>
  </joint>
  <joint name="ee_joint" type="fixed">
    <parent link="link3"/><child link="ee"/><origin xyz="1 0 0" rpy="0 0 0"/>
  </joint>
</robot>
