<?xml version="1.0"?>
<!-- Test robot: a differential-drive base with other wheels and a 4-joint arm
     (yaw, shoulder pitch, elbow pitch, wrist roll), with names of its own. -->
<robot name="four_joint_mm">
  <link name="base">
    <inertial>
      <origin xyz="0.02 0.01 0.1" rpy="0 0 0"/>
      <mass value="60"/>
      <inertia ixx="2.0" ixy="0" ixz="0" iyy="2.5" iyz="0" izz="4.0"/>
    </inertial>
  </link>
  <joint name="base_planar" type="planar">
    <parent link="world"/><child link="base"/>
    <origin xyz="0 0 0" rpy="0 0 0"/><axis xyz="0 0 1"/>
  </joint>
  <link name="rw">
    <inertial><mass value="3"/><inertia ixx="0.0075" ixy="0" ixz="0" iyy="0.015" iyz="0" izz="0.0075"/></inertial>
  </link>
  <joint name="right_drive" type="continuous">
    <parent link="base"/><child link="rw"/>
    <origin xyz="0 -0.25 0.1" rpy="0 0 0"/><axis xyz="0 1 0"/>
  </joint>
  <link name="lw">
    <inertial><mass value="3"/><inertia ixx="0.0075" ixy="0" ixz="0" iyy="0.015" iyz="0" izz="0.0075"/></inertial>
  </link>
  <joint name="left_drive" type="continuous">
    <parent link="base"/><child link="lw"/>
    <origin xyz="0 0.25 0.1" rpy="0 0 0"/><axis xyz="0 1 0"/>
  </joint>
  <link name="a1">
    <inertial><origin xyz="0 0 0.05" rpy="0 0 0"/><mass value="4"/>
      <inertia ixx="0.02" ixy="0" ixz="0" iyy="0.02" iyz="0" izz="0.01"/></inertial>
  </link>
  <joint name="yaw" type="continuous">
    <parent link="base"/><child link="a1"/>
    <origin xyz="0.15 0 0.3" rpy="0 0 0"/><axis xyz="0 0 1"/>
  </joint>
  <link name="a2">
    <inertial><origin xyz="0.2 0 0" rpy="0 0 0"/><mass value="6"/>
      <inertia ixx="0.004" ixy="0" ixz="0" iyy="0.08" iyz="0" izz="0.08"/></inertial>
  </link>
  <joint name="shoulder" type="continuous">
    <parent link="a1"/><child link="a2"/>
    <origin xyz="0 0 0.1" rpy="0 0 0"/><axis xyz="0 -1 0"/>
  </joint>
  <link name="a3">
    <inertial><origin xyz="0.15 0 0" rpy="0 0 0"/><mass value="3"/>
      <inertia ixx="0.002" ixy="0" ixz="0" iyy="0.0225" iyz="0" izz="0.0225"/></inertial>
  </link>
  <joint name="elbow" type="continuous">
    <parent link="a2"/><child link="a3"/>
    <origin xyz="0.4 0 0" rpy="0 0 0"/><axis xyz="0 -1 0"/>
  </joint>
  <link name="a4">
    <inertial><origin xyz="0.03 0.01 0" rpy="0 0 0"/><mass value="1"/>
      <inertia ixx="0.003" ixy="0" ixz="0" iyy="0.002" iyz="0" izz="0.002"/></inertial>
  </link>
  <joint name="wrist" type="continuous">
    <parent link="a3"/><child link="a4"/>
    <origin xyz="0.3 0 0" rpy="0 0 0"/><axis xyz="1 0 0"/>
  </joint>
  <link name="tool"/>
  <joint name="tool_weld" type="fixed">
    <parent link="a4"/><child link="tool"/>
    <origin xyz="0.08 0 0.05" rpy="0 0 0"/>
  </joint>
</robot>
