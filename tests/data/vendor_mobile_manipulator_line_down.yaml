# The vendor-style test robot carrying its gripper pointing straight down along a line:
# the whole rotation of the gripper frame held at rpy (0, pi/2, 0) in the world (its x
# axis, the gripper's, pointing down, its y axis along the world's y) while the base
# drives along the line and turns towards it.
name: vendor-mobile-manipulator-line-down
duration: 3.0
model_file: vendor_mobile_manipulator.urdf
robot:
  base_body: base_link
  wheel_joints: [r_wheel_joint, l_wheel_joint]
  arm_joints: [torso_lift_joint, shoulder_pan_joint, shoulder_lift_joint, upperarm_roll_joint,
               elbow_flex_joint, forearm_roll_joint, wrist_flex_joint, wrist_roll_joint]
  end_effector_frame: gripper_link
# x, y, phi, thetaR, thetaL, then the arm: torso 0.2 m, the arm raised forward, the wrist
# bent down by 0.87 rad: the gripper at (0.735, 0, 0.706), its x axis 5.8 degrees from
# the vertical (the initial orientation error)
q0: [0, 0, 0, 0, 0, 0.2, 0.0, -0.6, 0.0, 1.2, 0.0, 0.87, 0.0]
path: {type: StraightLine, r0: [0.745, 0.01, 0.70], direction: [1.0, 0.5, -0.1]}
desired: {speed: 0.05}
# the orientation error decays as exp(-gain t): 5.8 degrees fall below 0.1 in 0.8 s
orientation: {mode: full, frame: world, rpy: [0.0, 1.5708, 0.0], gain: 5.0}
# Kd and K as in the robot's other scenarios (scaled to each joint's inertia); Lambda =
# 20: the light wrist joints follow the plan of the orientation rows closely
gains: {Kk: 5, Kd: [12, 12, 1800, 30, 50, 4, 10, 0.4, 2.5, 0.1],
        K: [0.6, 0.6, 90, 1.5, 2.5, 0.2, 0.5, 0.02, 0.125, 0.005], Lambda: 20}
# the controller's model: no joint damping, a heavier gripper
nominal:
  drop_damping: true
  overrides: [{body: gripper_link, mass: 2.0}]
