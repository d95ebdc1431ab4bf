<?xml version="1.0"?>
<!--
  Test robot in the style of a commercial mobile manipulator's exported URDF (a compact
  differential-drive base with a mast, a lift, a telescoping arm to the side and a
  three-joint wrist), as a user gets it with the mesh files missing (visual and mesh
  collision elements removed):
  - base_link is the root: no joint to the world; its origin is on the floor, 3.5 mm
    ahead of the wheel-axle midpoint;
  - the wheel joints turn about the z axis of a frame written rpy="-1.5708 0 0" (the
    exporter's pi/2 rounded: 3.7e-6 rad off the base's y axis); no <limit> on the wheels;
    large viscous damping and a 'friction' attribute (ignored by Drake) on them; light
    wheels (spin inertia 5.1e-5 kg m^2, uniform discs of 39.5 g);
  - a caster sphere touching the floor, its friction given only for Gazebo (<mu1>, <mu2>
    in a <gazebo> block, which Drake does not read);
  - the lift on the mast, then four telescoping segments in series (prismatic, 0.13 m of
    stroke each, which the real robot drives with one motor), then wrist yaw, pitch and
    roll; a head (pan, tilt) and two gripper fingers to lock;
  - no <transmission> elements; <limit effort velocity lower upper> on every other joint.
  Inertias are those of uniform boxes and discs of the links' sizes.  The numbers are
  plausible, not a vendor's.
-->
<robot name="vendor_telescoping_arm">
  <link name="base_link">
    <inertial>
      <origin xyz="-0.11 0 0.09" rpy="0 0 0"/>
      <mass value="16.0"/>
      <inertia ixx="0.1797" ixy="0" ixz="0" iyy="0.1973" iyz="0" izz="0.2907"/>
    </inertial>
  </link>

  <link name="link_right_wheel">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.0395"/>
      <inertia ixx="3.075e-05" ixy="0" ixz="0" iyy="3.075e-05" iyz="0" izz="5.097e-05"/>
    </inertial>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.0508" length="0.04"/></geometry>
    </collision>
  </link>
  <joint name="joint_right_wheel" type="continuous">
    <origin xyz="-0.0035 -0.17 0.0508" rpy="-1.5708 0 0"/>
    <parent link="base_link"/>
    <child link="link_right_wheel"/>
    <axis xyz="0 0 1"/>
    <dynamics damping="21.75" friction="10.48"/>
  </joint>
  <link name="link_left_wheel">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.0395"/>
      <inertia ixx="3.075e-05" ixy="0" ixz="0" iyy="3.075e-05" iyz="0" izz="5.097e-05"/>
    </inertial>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.0508" length="0.04"/></geometry>
    </collision>
  </link>
  <joint name="joint_left_wheel" type="continuous">
    <origin xyz="-0.0035 0.17 0.0508" rpy="-1.5708 0 0"/>
    <parent link="base_link"/>
    <child link="link_left_wheel"/>
    <axis xyz="0 0 1"/>
    <dynamics damping="21.75" friction="10.48"/>
  </joint>

  <link name="caster_link">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.05"/>
      <inertia ixx="2e-05" ixy="0" ixz="0" iyy="2e-05" iyz="0" izz="2e-05"/>
    </inertial>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.032"/></geometry>
    </collision>
  </link>
  <joint name="caster_joint" type="fixed">
    <origin xyz="-0.245 0 0.032" rpy="0 0 0"/>
    <parent link="base_link"/>
    <child link="caster_link"/>
  </joint>
  <gazebo reference="caster_link">
    <mu1>0.0</mu1>
    <mu2>0.0</mu2>
  </gazebo>

  <link name="link_mast">
    <inertial>
      <origin xyz="0 0 0.55" rpy="0 0 0"/>
      <mass value="1.8"/>
      <inertia ixx="0.183" ixy="0" ixz="0" iyy="0.182" iyz="0" izz="0.00204"/>
    </inertial>
  </link>
  <joint name="joint_mast" type="fixed">
    <origin xyz="-0.07 0.1 0.03" rpy="0 0 0"/>
    <parent link="base_link"/>
    <child link="link_mast"/>
  </joint>

  <link name="link_lift">
    <inertial>
      <origin xyz="0.02 -0.03 0" rpy="0 0 0"/>
      <mass value="0.9"/>
      <inertia ixx="0.0015" ixy="0" ixz="0" iyy="0.00183" iyz="0" izz="0.00183"/>
    </inertial>
  </link>
  <joint name="joint_lift" type="prismatic">
    <origin xyz="0 0 0.2" rpy="0 0 0"/>
    <parent link="link_mast"/>
    <child link="link_lift"/>
    <axis xyz="0 0 1"/>
    <limit effort="100" lower="0" upper="0.9" velocity="0.3"/>
    <dynamics damping="5.0" friction="2.0"/>
  </joint>

  <link name="link_arm_l4">
    <inertial>
      <origin xyz="0 0 -0.1" rpy="0 0 0"/>
      <mass value="0.25"/>
      <inertia ixx="0.00145" ixy="0" ixz="0" iyy="0.00147" iyz="0" izz="8.5e-05"/>
    </inertial>
  </link>
  <joint name="joint_arm_l4" type="fixed">
    <origin xyz="0.06 -0.06 0" rpy="1.5708 0 0"/>
    <parent link="link_lift"/>
    <child link="link_arm_l4"/>
  </joint>

  <link name="link_arm_l3">
    <inertial>
      <origin xyz="0 0 -0.1" rpy="0 0 0"/>
      <mass value="0.22"/>
      <inertia ixx="0.001269" ixy="0" ixz="0" iyy="0.001285" iyz="0" izz="7.517e-05"/>
    </inertial>
  </link>
  <joint name="joint_arm_l3" type="prismatic">
    <origin xyz="0 0 0.013" rpy="0 0 0"/>
    <parent link="link_arm_l4"/>
    <child link="link_arm_l3"/>
    <axis xyz="0 0 1"/>
    <limit effort="40" lower="0" upper="0.13" velocity="0.3"/>
    <dynamics damping="1.0" friction="1.0"/>
  </joint>
  <link name="link_arm_l2">
    <inertial>
      <origin xyz="0 0 -0.1" rpy="0 0 0"/>
      <mass value="0.19"/>
      <inertia ixx="0.00109" ixy="0" ixz="0" iyy="0.001102" iyz="0" izz="5.146e-05"/>
    </inertial>
  </link>
  <joint name="joint_arm_l2" type="prismatic">
    <origin xyz="0 0 0.013" rpy="0 0 0"/>
    <parent link="link_arm_l3"/>
    <child link="link_arm_l2"/>
    <axis xyz="0 0 1"/>
    <limit effort="40" lower="0" upper="0.13" velocity="0.3"/>
    <dynamics damping="1.0" friction="1.0"/>
  </joint>
  <link name="link_arm_l1">
    <inertial>
      <origin xyz="0 0 -0.1" rpy="0 0 0"/>
      <mass value="0.16"/>
      <inertia ixx="0.0009133" ixy="0" ixz="0" iyy="0.0009227" iyz="0" izz="3.333e-05"/>
    </inertial>
  </link>
  <joint name="joint_arm_l1" type="prismatic">
    <origin xyz="0 0 0.013" rpy="0 0 0"/>
    <parent link="link_arm_l2"/>
    <child link="link_arm_l1"/>
    <axis xyz="0 0 1"/>
    <limit effort="40" lower="0" upper="0.13" velocity="0.3"/>
    <dynamics damping="1.0" friction="1.0"/>
  </joint>
  <link name="link_arm_l0">
    <inertial>
      <origin xyz="0 0 -0.1" rpy="0 0 0"/>
      <mass value="0.13"/>
      <inertia ixx="0.0007391" ixy="0" ixz="0" iyy="0.0007456" iyz="0" izz="2.004e-05"/>
    </inertial>
  </link>
  <joint name="joint_arm_l0" type="prismatic">
    <origin xyz="0 0 0.013" rpy="0 0 0"/>
    <parent link="link_arm_l1"/>
    <child link="link_arm_l0"/>
    <axis xyz="0 0 1"/>
    <limit effort="40" lower="0" upper="0.13" velocity="0.3"/>
    <dynamics damping="1.0" friction="1.0"/>
  </joint>

  <link name="link_wrist_yaw">
    <inertial>
      <origin xyz="0 0 -0.03" rpy="0 0 0"/>
      <mass value="0.11"/>
      <inertia ixx="4.767e-05" ixy="0" ixz="0" iyy="4.767e-05" iyz="0" izz="2.933e-05"/>
    </inertial>
  </link>
  <joint name="joint_wrist_yaw" type="revolute">
    <origin xyz="0 -0.02 0.08" rpy="-1.5708 0 0"/>
    <parent link="link_arm_l0"/>
    <child link="link_wrist_yaw"/>
    <axis xyz="0 0 1"/>
    <limit effort="5" lower="-1.75" upper="4.0" velocity="2.0"/>
  </joint>
  <link name="link_wrist_pitch">
    <inertial>
      <origin xyz="0 -0.02 0" rpy="0 0 0"/>
      <mass value="0.09"/>
      <inertia ixx="3.075e-05" ixy="0" ixz="0" iyy="3.075e-05" iyz="0" izz="2.4e-05"/>
    </inertial>
  </link>
  <joint name="joint_wrist_pitch" type="revolute">
    <origin xyz="0 -0.03 -0.05" rpy="0 0 0"/>
    <parent link="link_wrist_yaw"/>
    <child link="link_wrist_pitch"/>
    <axis xyz="1 0 0"/>
    <limit effort="5" lower="-1.57" upper="0.56" velocity="2.0"/>
  </joint>
  <link name="link_wrist_roll">
    <inertial>
      <origin xyz="0 -0.02 0" rpy="0 0 0"/>
      <mass value="0.08"/>
      <inertia ixx="3.467e-05" ixy="0" ixz="0" iyy="2.133e-05" iyz="0" izz="3.467e-05"/>
    </inertial>
  </link>
  <joint name="joint_wrist_roll" type="revolute">
    <origin xyz="0 -0.04 0" rpy="0 0 0"/>
    <parent link="link_wrist_pitch"/>
    <child link="link_wrist_roll"/>
    <axis xyz="0 -1 0"/>
    <limit effort="2" lower="-2.9" upper="2.9" velocity="2.0"/>
  </joint>
  <link name="link_gripper">
    <inertial>
      <origin xyz="0 -0.06 0" rpy="0 0 0"/>
      <mass value="0.2"/>
      <inertia ixx="0.0003683" ixy="0" ixz="0" iyy="0.0001483" iyz="0" izz="0.0004333"/>
    </inertial>
  </link>
  <joint name="joint_gripper" type="fixed">
    <origin xyz="0 -0.05 0" rpy="0 0 0"/>
    <parent link="link_wrist_roll"/>
    <child link="link_gripper"/>
  </joint>
  <link name="link_gripper_finger_left">
    <inertial>
      <origin xyz="0 -0.04 0" rpy="0 0 0"/>
      <mass value="0.03"/>
      <inertia ixx="1.7e-05" ixy="0" ixz="0" iyy="1.25e-06" iyz="0" izz="1.625e-05"/>
    </inertial>
  </link>
  <joint name="joint_gripper_finger_left" type="revolute">
    <origin xyz="0.03 -0.08 0" rpy="0 0 0"/>
    <parent link="link_gripper"/>
    <child link="link_gripper_finger_left"/>
    <axis xyz="0 0 1"/>
    <limit effort="3" lower="-0.6" upper="0.6" velocity="1.0"/>
  </joint>
  <link name="link_gripper_finger_right">
    <inertial>
      <origin xyz="0 -0.04 0" rpy="0 0 0"/>
      <mass value="0.03"/>
      <inertia ixx="1.7e-05" ixy="0" ixz="0" iyy="1.25e-06" iyz="0" izz="1.625e-05"/>
    </inertial>
  </link>
  <joint name="joint_gripper_finger_right" type="revolute">
    <origin xyz="-0.03 -0.08 0" rpy="0 0 0"/>
    <parent link="link_gripper"/>
    <child link="link_gripper_finger_right"/>
    <axis xyz="0 0 -1"/>
    <limit effort="3" lower="-0.6" upper="0.6" velocity="1.0"/>
  </joint>
  <link name="link_grasp_center"/>
  <joint name="joint_grasp_center" type="fixed">
    <origin xyz="0 -0.16 -0.01" rpy="0 0 0"/>
    <parent link="link_gripper"/>
    <child link="link_grasp_center"/>
  </joint>

  <link name="link_head_pan">
    <inertial>
      <origin xyz="0.02 0 0.02" rpy="0 0 0"/>
      <mass value="0.25"/>
      <inertia ixx="0.0001271" ixy="0" ixz="0" iyy="0.0001271" iyz="0" izz="0.00015"/>
    </inertial>
  </link>
  <joint name="joint_head_pan" type="revolute">
    <origin xyz="0.02 0 1.15" rpy="0 0 0"/>
    <parent link="link_mast"/>
    <child link="link_head_pan"/>
    <axis xyz="0 0 1"/>
    <limit effort="2" lower="-3.9" upper="1.5" velocity="1.0"/>
    <dynamics damping="0.1" friction="0.2"/>
  </joint>
  <link name="link_head_tilt">
    <inertial>
      <origin xyz="0.03 0 0.02" rpy="0 0 0"/>
      <mass value="0.3"/>
      <inertia ixx="0.00058" ixy="0" ixz="0" iyy="0.00025" iyz="0" izz="0.00065"/>
    </inertial>
  </link>
  <joint name="joint_head_tilt" type="revolute">
    <origin xyz="0.04 0 0.03" rpy="0 0 0"/>
    <parent link="link_head_pan"/>
    <child link="link_head_tilt"/>
    <axis xyz="0 1 0"/>
    <limit effort="2" lower="-1.5" upper="0.8" velocity="1.0"/>
  </joint>
</robot>
