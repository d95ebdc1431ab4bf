<?xml version="1.0"?>
<!--
  Test robot in the style of a commercial mobile manipulator's published URDF, as a user
  gets it with the mesh files missing (visual and mesh collision elements removed):
  - base_link is the root: no joint to the world;
  - differential drive: the wheel axle is 1.3 mm ahead of base_link's origin, the wheels
    carry collision cylinders (radius 0.0613 m, larger than the axle height 0.0553 m:
    base_link's origin is not on the floor);
  - no <transmission> elements; <limit effort velocity lower upper> on every joint;
  - joints that are neither wheels nor arm: head pan/tilt, a prismatic bellows, two
    prismatic gripper fingers (the right finger's inertia fails the triangle inequality);
  - a redundant arm of eight joints: the prismatic torso lift and seven revolute joints,
    with fixed joints between arm links; joint damping on the torso lift.
  The numbers are plausible, not a vendor's.
-->
<robot name="vendor_mobile_manipulator">
  <link name="base_link">
    <inertial>
      <origin xyz="-0.0036 0 0.098" rpy="0 0 0"/>
      <mass value="70.1294"/>
      <inertia ixx="1.225" ixy="0.0099" ixz="0.0062" iyy="1.2853" iyz="-0.0034" izz="0.987"/>
    </inertial>
  </link>

  <link name="r_wheel_link">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="4.3542"/>
      <inertia ixx="0.0045" ixy="0" ixz="0" iyy="0.0085" iyz="0" izz="0.0045"/>
    </inertial>
    <collision>
      <origin xyz="0 0 0" rpy="1.57079632679 0 0"/>
      <geometry><cylinder radius="0.0613" length="0.0523"/></geometry>
    </collision>
  </link>
  <joint name="r_wheel_joint" type="continuous">
    <origin xyz="0.0012914 -0.18738 0.055325" rpy="0 0 0"/>
    <parent link="base_link"/>
    <child link="r_wheel_link"/>
    <axis xyz="0 1 0"/>
    <limit effort="8.85" velocity="17.4"/>
  </joint>
  <link name="l_wheel_link">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="4.3542"/>
      <inertia ixx="0.0045" ixy="0" ixz="0" iyy="0.0085" iyz="0" izz="0.0045"/>
    </inertial>
    <collision>
      <origin xyz="0 0 0" rpy="1.57079632679 0 0"/>
      <geometry><cylinder radius="0.0613" length="0.0523"/></geometry>
    </collision>
  </link>
  <joint name="l_wheel_joint" type="continuous">
    <origin xyz="0.0012914 0.18738 0.055325" rpy="0 0 0"/>
    <parent link="base_link"/>
    <child link="l_wheel_link"/>
    <axis xyz="0 1 0"/>
    <limit effort="8.85" velocity="17.4"/>
  </joint>

  <link name="torso_lift_link">
    <inertial>
      <origin xyz="-0.0013 -0.0009 0.2935" rpy="0 0 0"/>
      <mass value="10.7796"/>
      <inertia ixx="0.3354" ixy="0" ixz="-0.0162" iyy="0.3354" iyz="-0.0006" izz="0.0954"/>
    </inertial>
  </link>
  <joint name="torso_lift_joint" type="prismatic">
    <origin xyz="-0.086875 0 0.37743" rpy="0 0 0"/>
    <parent link="base_link"/>
    <child link="torso_lift_link"/>
    <axis xyz="0 0 1"/>
    <limit effort="450.0" lower="0" upper="0.38615" velocity="0.1"/>
    <dynamics damping="100.0"/>
  </joint>

  <link name="head_pan_link">
    <inertial>
      <origin xyz="0.0321 0.0161 0.039" rpy="0 0 0"/>
      <mass value="2.2556"/>
      <inertia ixx="0.0129" ixy="0.0002" ixz="0.0007" iyy="0.0095" iyz="-0.0" izz="0.0184"/>
    </inertial>
  </link>
  <joint name="head_pan_joint" type="revolute">
    <origin xyz="0.053125 0 0.603001417713939" rpy="0 0 0"/>
    <parent link="torso_lift_link"/>
    <child link="head_pan_link"/>
    <axis xyz="0 0 1"/>
    <limit effort="0.32" lower="-1.57" upper="1.57" velocity="1.57"/>
  </joint>
  <link name="head_tilt_link">
    <inertial>
      <origin xyz="0.0081 0.0025 0.0113" rpy="0 0 0"/>
      <mass value="0.9087"/>
      <inertia ixx="0.0061" ixy="-0.0" ixz="0.0002" iyy="0.0014" iyz="-0.0001" izz="0.0061"/>
    </inertial>
  </link>
  <joint name="head_tilt_joint" type="revolute">
    <origin xyz="0.14253 0 0.057999" rpy="0 0 0"/>
    <parent link="head_pan_link"/>
    <child link="head_tilt_link"/>
    <axis xyz="0 1 0"/>
    <limit effort="0.68" lower="-0.76" upper="1.45" velocity="1.57"/>
  </joint>

  <link name="bellows_link">
    <inertial>
      <origin xyz="0.0191320000286228 -1.67219873481315E-16 -0.134861625443387" rpy="0 0 0"/>
      <mass value="0.169374038216602"/>
      <inertia ixx="0.00331198657635" ixy="0" ixz="0" iyy="0.00174154977166512" iyz="0" izz="0.00169389865816645"/>
    </inertial>
  </link>
  <joint name="bellows_joint" type="prismatic">
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <parent link="torso_lift_link"/>
    <child link="bellows_link"/>
    <axis xyz="0 0 -1"/>
    <limit effort="5.0" lower="0" upper="0.4" velocity="0.1"/>
  </joint>

  <link name="shoulder_pan_link">
    <inertial>
      <origin xyz="0.0927 -0.0056 0.0564" rpy="0 0 0"/>
      <mass value="2.5587"/>
      <inertia ixx="0.0043" ixy="-0.0001" ixz="0.001" iyy="0.0087" iyz="-0.0001" izz="0.0087"/>
    </inertial>
  </link>
  <joint name="shoulder_pan_joint" type="revolute">
    <origin xyz="0.119525 0 0.34858" rpy="0 0 0"/>
    <parent link="torso_lift_link"/>
    <child link="shoulder_pan_link"/>
    <axis xyz="0 0 1"/>
    <limit effort="33.82" lower="-1.6056" upper="1.6056" velocity="1.256"/>
  </joint>
  <link name="shoulder_lift_link">
    <inertial>
      <origin xyz="0.1432 0.0072 -0.0001" rpy="0 0 0"/>
      <mass value="2.6615"/>
      <inertia ixx="0.0028" ixy="-0.0021" ixz="-0.0" iyy="0.0111" iyz="-0.0" izz="0.0112"/>
    </inertial>
  </link>
  <joint name="shoulder_lift_joint" type="revolute">
    <origin xyz="0.117 0 0.0599999999999999" rpy="0 0 0"/>
    <parent link="shoulder_pan_link"/>
    <child link="shoulder_lift_link"/>
    <axis xyz="0 1 0"/>
    <limit effort="131.76" lower="-1.221" upper="1.518" velocity="1.454"/>
  </joint>
  <link name="upperarm_mount_link"/>
  <joint name="upperarm_mount_joint" type="fixed">
    <origin xyz="0.119 0 0" rpy="0 0 0"/>
    <parent link="shoulder_lift_link"/>
    <child link="upperarm_mount_link"/>
  </joint>
  <link name="upperarm_roll_link">
    <inertial>
      <origin xyz="0.1165 0.0014 0" rpy="0 0 0"/>
      <mass value="2.3311"/>
      <inertia ixx="0.0019" ixy="-0.0001" ixz="0.0" iyy="0.0045" iyz="0.0" izz="0.0047"/>
    </inertial>
  </link>
  <joint name="upperarm_roll_joint" type="continuous">
    <origin xyz="0.1 0 0" rpy="0 0 0"/>
    <parent link="upperarm_mount_link"/>
    <child link="upperarm_roll_link"/>
    <axis xyz="1 0 0"/>
    <limit effort="76.94" velocity="1.571"/>
  </joint>
  <link name="elbow_flex_link">
    <inertial>
      <origin xyz="0.1279 0.0073 0" rpy="0 0 0"/>
      <mass value="2.1299"/>
      <inertia ixx="0.0024" ixy="-0.0016" ixz="0.0" iyy="0.0082" iyz="-0.0" izz="0.0084"/>
    </inertial>
  </link>
  <joint name="elbow_flex_joint" type="revolute">
    <origin xyz="0.133 0 0" rpy="0 0 0"/>
    <parent link="upperarm_roll_link"/>
    <child link="elbow_flex_link"/>
    <axis xyz="0 1 0"/>
    <limit effort="66.18" lower="-2.251" upper="2.251" velocity="1.521"/>
  </joint>
  <link name="forearm_roll_link">
    <inertial>
      <origin xyz="0.1097 -0.0266 0" rpy="0 0 0"/>
      <mass value="1.6563"/>
      <inertia ixx="0.0016" ixy="-0.0003" ixz="0.0" iyy="0.003" iyz="-0.0" izz="0.0035"/>
    </inertial>
  </link>
  <joint name="forearm_roll_joint" type="continuous">
    <origin xyz="0.197 0 0" rpy="0 0 0"/>
    <parent link="elbow_flex_link"/>
    <child link="forearm_roll_link"/>
    <axis xyz="1 0 0"/>
    <limit effort="29.35" velocity="1.571"/>
  </joint>
  <link name="wrist_flex_link">
    <inertial>
      <origin xyz="0.0882 0.0009 -0.0001" rpy="0 0 0"/>
      <mass value="1.725"/>
      <inertia ixx="0.0018" ixy="-0.0001" ixz="-0.0" iyy="0.0042" iyz="0.0" izz="0.0042"/>
    </inertial>
  </link>
  <joint name="wrist_flex_joint" type="revolute">
    <origin xyz="0.1245 0 0" rpy="0 0 0"/>
    <parent link="forearm_roll_link"/>
    <child link="wrist_flex_link"/>
    <axis xyz="0 1 0"/>
    <limit effort="25.7" lower="-2.16" upper="2.16" velocity="2.268"/>
  </joint>
  <link name="wrist_roll_link">
    <inertial>
      <origin xyz="0.0095 0.0004 -0.0002" rpy="0 0 0"/>
      <mass value="0.1354"/>
      <inertia ixx="0.0001" ixy="0" ixz="0" iyy="0.0001" iyz="0" izz="0.0001"/>
    </inertial>
  </link>
  <joint name="wrist_roll_joint" type="continuous">
    <origin xyz="0.1385 0 0" rpy="0 0 0"/>
    <parent link="wrist_flex_link"/>
    <child link="wrist_roll_link"/>
    <axis xyz="1 0 0"/>
    <limit effort="7.36" velocity="2.268"/>
  </joint>

  <link name="gripper_link">
    <inertial>
      <origin xyz="-0.09 -0.0001 -0.0017" rpy="0 0 0"/>
      <mass value="1.5175"/>
      <inertia ixx="0.0013" ixy="-0.0" ixz="0.0" iyy="0.0019" iyz="-0.0" izz="0.0024"/>
    </inertial>
  </link>
  <joint name="gripper_axis" type="fixed">
    <origin xyz="0.16645 0 0" rpy="0 0 0"/>
    <parent link="wrist_roll_link"/>
    <child link="gripper_link"/>
  </joint>
  <link name="r_gripper_finger_link">
    <inertial>
      <origin xyz="-0.01 0 0" rpy="0 0 0"/>
      <mass value="0.0798"/>
      <inertia ixx="0.000028" ixy="0" ixz="0" iyy="0.000011" iyz="0" izz="0.000015"/>
    </inertial>
  </link>
  <joint name="r_gripper_finger_joint" type="prismatic">
    <origin xyz="0 0.015425 0" rpy="0 0 0"/>
    <parent link="gripper_link"/>
    <child link="r_gripper_finger_link"/>
    <axis xyz="0 1 0"/>
    <limit effort="60" lower="0.0" upper="0.05" velocity="0.05"/>
    <dynamics damping="100.0"/>
  </joint>
  <link name="l_gripper_finger_link">
    <inertial>
      <origin xyz="-0.01 0 0" rpy="0 0 0"/>
      <mass value="0.0798"/>
      <inertia ixx="0.000028" ixy="0" ixz="0" iyy="0.000015" iyz="0" izz="0.000015"/>
    </inertial>
  </link>
  <joint name="l_gripper_finger_joint" type="prismatic">
    <origin xyz="0 -0.015425 0" rpy="0 0 0"/>
    <parent link="gripper_link"/>
    <child link="l_gripper_finger_link"/>
    <axis xyz="0 -1 0"/>
    <limit effort="60" lower="0.0" upper="0.05" velocity="0.05"/>
    <dynamics damping="100.0"/>
  </joint>
</robot>
