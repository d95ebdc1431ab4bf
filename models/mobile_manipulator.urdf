<?xml version="1.0"?>
<!--
  Non-holonomic mobile manipulator of type (nh, h): a differential-drive (2,0)
  platform carrying an RTR arm.  Parameters of Dyba & Mazur (AMCS, Table 1);
  this file is the single source of truth for every robot number.

  Frames and conventions
  - platform: origin on the floor below the wheel-axle midpoint, +x forward,
    +z up.  The planar joint gives its pose (x, y, yaw = phi) in the world.
  - wheel_right_joint / wheel_left_joint: wheel centres at (0, -/+L, R); the
    height of the wheel axle above the floor is the wheel radius R and half the
    distance between the wheel centres is the half track L.  Positive wheel
    angle = rolling forward.
  - arm_base: fixed frame at (l, 0, h) on the platform.
  - q1: revolute about the vertical axis through arm_base (turret, massless).
  - q2: prismatic, vertical; height of link2 above arm_base.
  - q3: revolute at the outer end of link2 about the horizontal axis
    perpendicular to it; q3 > 0 raises the tip of link3.
  - end_effector: tip of link3.
  Inertias: platform yaw Iz = 6.609 about the vertical through its centre of
  mass on the axle midpoint (roll/pitch 3.4, so that the triangle inequality
  holds); wheels are thin uniform discs (spin Mk R^2/2, diametral Mk R^2/4);
  links are uniform slender rods (transverse m l^2/12, axial 0).
  Contact geometry (used only by the contact plant, pathfollow_drake.multibody_plant;
  the reduced model ignores it): each wheel is a collision cylinder of radius R with
  friction, 4 mm wide (a crowned tyre: point contact acts on a tyre edge, and the
  wheel's mid-plane is where Eq. 3 rolls), stiff (0.2 mm static sinking at 1 ms); two passive casters are frictionless collision spheres on the platform
  (no bodies, no mass), the front one touching the floor, the rear one lifted 3 mm
  so that the robot stands on the wheels and the front caster, not on four points.
-->
<robot name="mobile_manipulator" xmlns:drake="http://drake.mit.edu">
  <material name="platform_grey"><color rgba="0.55 0.58 0.62 1"/></material>
  <material name="wheel_black"><color rgba="0.12 0.12 0.12 1"/></material>
  <material name="arm_orange"><color rgba="0.95 0.55 0.15 1"/></material>
  <material name="arm_blue"><color rgba="0.2 0.45 0.85 1"/></material>
  <material name="marker_red"><color rgba="0.9 0.1 0.1 1"/></material>

  <link name="platform">
    <inertial>
      <origin xyz="0 0 0.075" rpy="0 0 0"/>
      <mass value="94"/>
      <inertia ixx="3.4" ixy="0" ixz="0" iyy="3.4" iyz="0" izz="6.609"/>
    </inertial>
    <visual>
      <origin xyz="0.05 0 0.1" rpy="0 0 0"/>
      <geometry><box size="0.7 0.5 0.1"/></geometry>
      <material name="platform_grey"/>
    </visual>
    <collision name="caster_front">
      <origin xyz="0.3 0 0.03" rpy="0 0 0"/>
      <geometry><sphere radius="0.03"/></geometry>
      <drake:proximity_properties>
        <drake:mu_dynamic value="0"/>
        <drake:mu_static value="0"/>
      </drake:proximity_properties>
    </collision>
    <collision name="caster_rear">
      <origin xyz="-0.25 0 0.033" rpy="0 0 0"/>
      <geometry><sphere radius="0.03"/></geometry>
      <drake:proximity_properties>
        <drake:mu_dynamic value="0"/>
        <drake:mu_static value="0"/>
      </drake:proximity_properties>
    </collision>
  </link>

  <joint name="platform_planar" type="planar">
    <parent link="world"/>
    <child link="platform"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
  </joint>

  <link name="wheel_right">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="5"/>
      <inertia ixx="0.00703125" ixy="0" ixz="0" iyy="0.0140625" iyz="0" izz="0.00703125"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.075" length="0.04"/></geometry>
      <material name="wheel_black"/>
    </visual>
    <visual>
      <!-- spoke, so that wheel rotation is visible -->
      <origin xyz="0 -0.021 0.035" rpy="0 0 0"/>
      <geometry><box size="0.012 0.004 0.07"/></geometry>
      <material name="platform_grey"/>
    </visual>
    <collision name="wheel_right_tyre">
      <origin xyz="0 0 0" rpy="1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.075" length="0.004"/></geometry>
      <drake:proximity_properties>
        <drake:mu_dynamic value="1.0"/>
        <drake:mu_static value="1.0"/>
        <drake:point_contact_stiffness value="1e8"/>
      </drake:proximity_properties>
    </collision>
  </link>
  <joint name="wheel_right_joint" type="continuous">
    <parent link="platform"/>
    <child link="wheel_right"/>
    <origin xyz="0 -0.3 0.075" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
  </joint>

  <link name="wheel_left">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="5"/>
      <inertia ixx="0.00703125" ixy="0" ixz="0" iyy="0.0140625" iyz="0" izz="0.00703125"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.075" length="0.04"/></geometry>
      <material name="wheel_black"/>
    </visual>
    <visual>
      <origin xyz="0 0.021 0.035" rpy="0 0 0"/>
      <geometry><box size="0.012 0.004 0.07"/></geometry>
      <material name="platform_grey"/>
    </visual>
    <collision name="wheel_left_tyre">
      <origin xyz="0 0 0" rpy="1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.075" length="0.004"/></geometry>
      <drake:proximity_properties>
        <drake:mu_dynamic value="1.0"/>
        <drake:mu_static value="1.0"/>
        <drake:point_contact_stiffness value="1e8"/>
      </drake:proximity_properties>
    </collision>
  </link>
  <joint name="wheel_left_joint" type="continuous">
    <parent link="platform"/>
    <child link="wheel_left"/>
    <origin xyz="0 0.3 0.075" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
  </joint>

  <link name="arm_base">
    <visual>
      <origin xyz="0 0 0.005" rpy="0 0 0"/>
      <geometry><cylinder radius="0.05" length="0.01"/></geometry>
      <material name="arm_blue"/>
    </visual>
  </link>
  <joint name="arm_base_weld" type="fixed">
    <parent link="platform"/>
    <child link="arm_base"/>
    <origin xyz="0.2 0 0.15" rpy="0 0 0"/>
  </joint>

  <link name="turret">
    <inertial>
      <mass value="0"/>
      <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/>
    </inertial>
    <visual>
      <!-- vertical guide of the prismatic joint -->
      <origin xyz="0 0 0.4" rpy="0 0 0"/>
      <geometry><cylinder radius="0.015" length="0.8"/></geometry>
      <material name="arm_blue"/>
    </visual>
  </link>
  <joint name="q1" type="continuous">
    <parent link="arm_base"/>
    <child link="turret"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
  </joint>

  <link name="link2">
    <inertial>
      <origin xyz="0.15 0 0" rpy="0 0 0"/>
      <mass value="20"/>
      <inertia ixx="0" ixy="0" ixz="0" iyy="0.15" iyz="0" izz="0.15"/>
    </inertial>
    <visual>
      <origin xyz="0.15 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.02" length="0.3"/></geometry>
      <material name="arm_orange"/>
    </visual>
  </link>
  <joint name="q2" type="prismatic">
    <parent link="turret"/>
    <child link="link2"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
  </joint>

  <link name="link3">
    <inertial>
      <origin xyz="0.1 0 0" rpy="0 0 0"/>
      <mass value="20"/>
      <inertia ixx="0" ixy="0" ixz="0" iyy="0.066666666666666666" iyz="0" izz="0.066666666666666666"/>
    </inertial>
    <visual>
      <origin xyz="0.1 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.015" length="0.2"/></geometry>
      <material name="arm_orange"/>
    </visual>
  </link>
  <joint name="q3" type="continuous">
    <parent link="link2"/>
    <child link="link3"/>
    <origin xyz="0.3 0 0" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
  </joint>

  <link name="end_effector">
    <visual>
      <geometry><sphere radius="0.02"/></geometry>
      <material name="marker_red"/>
    </visual>
  </link>
  <joint name="end_effector_weld" type="fixed">
    <parent link="link3"/>
    <child link="end_effector"/>
    <origin xyz="0.2 0 0" rpy="0 0 0"/>
  </joint>
</robot>
