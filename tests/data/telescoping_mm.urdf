<?xml version="1.0"?>
<!-- Test robot in the style of a telescoping-arm mobile manipulator: a differential-drive
     base (continuous wheels without limits), a vertical lift, four serial prismatic arm
     segments of 0.13 m stroke each (the arm extends sideways, along the base's -y), and a
     three-joint wrist (yaw, pitch, roll).  Every arm joint has stops, rate and effort
     limits; inertias satisfy the triangle inequality. -->
<robot name="telescoping_mm">
  <link name="base_link">
    <inertial><origin xyz="0 0 0.15" rpy="0 0 0"/><mass value="50.0"/>
      <inertia ixx="1.2" ixy="0" ixz="0" iyy="1.4" iyz="0" izz="1.8"/></inertial>
    <visual><origin xyz="0 0 0.15" rpy="0 0 0"/><geometry><box size="0.4 0.35 0.2"/></geometry></visual>
  </link>
  <link name="right_wheel">
    <inertial><origin xyz="0 0 0" rpy="0 0 0"/><mass value="1.0"/>
      <inertia ixx="0.0008" ixy="0" ixz="0" iyy="0.0013" iyz="0" izz="0.0008"/></inertial>
    <visual><origin xyz="0 0 0" rpy="1.5707963267948966 0 0"/><geometry><cylinder radius="0.05" length="0.03"/></geometry></visual>
  </link>
  <joint name="right_wheel_joint" type="continuous">
    <parent link="base_link"/><child link="right_wheel"/>
    <origin xyz="0 -0.17 0.05" rpy="0 0 0"/><axis xyz="0 1 0"/>
  </joint>
  <link name="left_wheel">
    <inertial><origin xyz="0 0 0" rpy="0 0 0"/><mass value="1.0"/>
      <inertia ixx="0.0008" ixy="0" ixz="0" iyy="0.0013" iyz="0" izz="0.0008"/></inertial>
    <visual><origin xyz="0 0 0" rpy="1.5707963267948966 0 0"/><geometry><cylinder radius="0.05" length="0.03"/></geometry></visual>
  </link>
  <joint name="left_wheel_joint" type="continuous">
    <parent link="base_link"/><child link="left_wheel"/>
    <origin xyz="0 0.17 0.05" rpy="0 0 0"/><axis xyz="0 1 0"/>
  </joint>
  <link name="mast">
    <inertial><origin xyz="0 0 0.5" rpy="0 0 0"/><mass value="4.0"/>
      <inertia ixx="0.14" ixy="0" ixz="0" iyy="0.14" iyz="0" izz="0.004"/></inertial>
    <visual><origin xyz="0 0 0.5" rpy="0 0 0"/><geometry><box size="0.05 0.05 1.0"/></geometry></visual>
  </link>
  <joint name="mast_weld" type="fixed">
    <parent link="base_link"/><child link="mast"/><origin xyz="0.05 0.1 0.25" rpy="0 0 0"/>
  </joint>
  <link name="lift_link">
    <inertial><origin xyz="0 -0.05 0" rpy="0 0 0"/><mass value="3.0"/>
      <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial>
    <visual><origin xyz="0 -0.05 0" rpy="0 0 0"/><geometry><box size="0.1 0.12 0.08"/></geometry></visual>
  </link>
  <joint name="lift_joint" type="prismatic">
    <parent link="mast"/><child link="lift_link"/><origin xyz="0 0 0.2" rpy="0 0 0"/>
    <axis xyz="0 0 1"/><limit lower="0.0" upper="0.7" effort="200" velocity="0.3"/>
  </joint>
  <link name="arm_l0">
    <inertial><origin xyz="0 -0.1 0" rpy="0 0 0"/><mass value="0.4"/>
      <inertia ixx="0.0006" ixy="0" ixz="0" iyy="0.0003" iyz="0" izz="0.0006"/></inertial>
    <visual><origin xyz="0 -0.1 0" rpy="0 0 0"/><geometry><box size="0.04 0.2 0.03"/></geometry></visual>
  </link>
  <joint name="arm_l0_joint" type="prismatic">
    <parent link="lift_link"/><child link="arm_l0"/><origin xyz="0 -0.1 0" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/><limit lower="0.0" upper="0.13" effort="50" velocity="0.15"/>
  </joint>
  <link name="arm_l1">
    <inertial><origin xyz="0 -0.1 0" rpy="0 0 0"/><mass value="0.4"/>
      <inertia ixx="0.0006" ixy="0" ixz="0" iyy="0.0003" iyz="0" izz="0.0006"/></inertial>
    <visual><origin xyz="0 -0.1 0" rpy="0 0 0"/><geometry><box size="0.04 0.2 0.03"/></geometry></visual>
  </link>
  <joint name="arm_l1_joint" type="prismatic">
    <parent link="arm_l0"/><child link="arm_l1"/><origin xyz="0 -0.02 0" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/><limit lower="0.0" upper="0.13" effort="50" velocity="0.15"/>
  </joint>
  <link name="arm_l2">
    <inertial><origin xyz="0 -0.1 0" rpy="0 0 0"/><mass value="0.4"/>
      <inertia ixx="0.0006" ixy="0" ixz="0" iyy="0.0003" iyz="0" izz="0.0006"/></inertial>
    <visual><origin xyz="0 -0.1 0" rpy="0 0 0"/><geometry><box size="0.04 0.2 0.03"/></geometry></visual>
  </link>
  <joint name="arm_l2_joint" type="prismatic">
    <parent link="arm_l1"/><child link="arm_l2"/><origin xyz="0 -0.02 0" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/><limit lower="0.0" upper="0.13" effort="50" velocity="0.15"/>
  </joint>
  <link name="arm_l3">
    <inertial><origin xyz="0 -0.1 0" rpy="0 0 0"/><mass value="0.4"/>
      <inertia ixx="0.0006" ixy="0" ixz="0" iyy="0.0003" iyz="0" izz="0.0006"/></inertial>
    <visual><origin xyz="0 -0.1 0" rpy="0 0 0"/><geometry><box size="0.04 0.2 0.03"/></geometry></visual>
  </link>
  <joint name="arm_l3_joint" type="prismatic">
    <parent link="arm_l2"/><child link="arm_l3"/><origin xyz="0 -0.02 0" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/><limit lower="0.0" upper="0.13" effort="50" velocity="0.15"/>
  </joint>
  <link name="wrist_yaw_link">
    <inertial><origin xyz="0 -0.03 0" rpy="0 0 0"/><mass value="0.2"/>
      <inertia ixx="0.0002" ixy="0" ixz="0" iyy="0.0002" iyz="0" izz="0.0002"/></inertial>
  </link>
  <joint name="wrist_yaw_joint" type="revolute">
    <parent link="arm_l3"/><child link="wrist_yaw_link"/><origin xyz="0 -0.2 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/><limit lower="-1.75" upper="4.0" effort="5" velocity="1.5"/>
  </joint>
  <link name="wrist_pitch_link">
    <inertial><origin xyz="0 -0.03 0" rpy="0 0 0"/><mass value="0.15"/>
      <inertia ixx="0.0001" ixy="0" ixz="0" iyy="0.0001" iyz="0" izz="0.0001"/></inertial>
  </link>
  <joint name="wrist_pitch_joint" type="revolute">
    <parent link="wrist_yaw_link"/><child link="wrist_pitch_link"/><origin xyz="0 -0.06 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/><limit lower="-1.57" upper="0.56" effort="5" velocity="1.5"/>
  </joint>
  <link name="wrist_roll_link">
    <inertial><origin xyz="0 -0.03 0" rpy="0 0 0"/><mass value="0.1"/>
      <inertia ixx="5e-05" ixy="0" ixz="0" iyy="5e-05" iyz="0" izz="5e-05"/></inertial>
  </link>
  <joint name="wrist_roll_joint" type="revolute">
    <parent link="wrist_pitch_link"/><child link="wrist_roll_link"/><origin xyz="0 -0.06 0" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/><limit lower="-2.9" upper="2.9" effort="2" velocity="2.0"/>
  </joint>
  <link name="gripper"/>
  <joint name="gripper_weld" type="fixed">
    <parent link="wrist_roll_link"/><child link="gripper"/><origin xyz="0 -0.08 0" rpy="0 0 0"/>
  </joint>
</robot>
