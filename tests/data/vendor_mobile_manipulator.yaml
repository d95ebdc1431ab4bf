# The vendor-style test robot end to end: its file as published, loaded from the four
# names of RobotConfig alone (the other joints locked, the planar base joint added).
name: vendor-mobile-manipulator
duration: 3.0
model_file: vendor_mobile_manipulator.urdf
robot:
  base_body: base_link
  wheel_joints: [r_wheel_joint, l_wheel_joint]
  arm_joints: [torso_lift_joint, shoulder_pan_joint, shoulder_lift_joint, upperarm_roll_joint,
               elbow_flex_joint, forearm_roll_joint, wrist_flex_joint, wrist_roll_joint]
  end_effector_frame: gripper_link
# x, y, phi, thetaR, thetaL, then the arm: torso 0.2 m, the arm raised forward
q0: [0, 0, 0, 0, 0, 0.2, 0.0, -0.6, 0.0, 1.2, 0.0, -0.6, 0.0]
path: {type: StraightLine, r0: [1.03, 0.02, 0.99], direction: [1.0, 0.5, -0.1]}
desired: {speed: 0.05}
gains: {Kk: 5, Kd: [12, 12, 1800, 30, 50, 4, 10, 0.4, 2.5, 0.1],
        K: [0.6, 0.6, 90, 1.5, 2.5, 0.2, 0.5, 0.02, 0.125, 0.005], Lambda: 2}
# the controller's model: no joint damping, a heavier gripper
nominal:
  drop_damping: true
  overrides: [{body: gripper_link, mass: 2.0}]
