<?xml version="1.0"?>
<!-- Test robot without an `ee` frame: one continuous joint, the single leaf link `tool` on a fixed joint (ffsm inspect picks it as the end effector). -->
<robot name="noee">
  <link name="base"><inertial><mass value="100"/><inertia ixx="10" ixy="0" ixz="0" iyy="10" iyz="0" izz="10"/></inertial></link>
  <link name="arm"><inertial><origin xyz="0.5 0 0"/><mass value="5"/><inertia ixx="0.1" ixy="0" ixz="0" iyy="0.5" iyz="0" izz="0.5"/></inertial></link>
  <link name="tool"/>
  <joint name="j1" type="continuous"><parent link="base"/><child link="arm"/><axis xyz="0 0 1"/></joint>
  <joint name="tool_joint" type="fixed"><parent link="arm"/><child link="tool"/><origin xyz="1 0 0"/></joint>
</robot>
