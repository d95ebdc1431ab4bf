# The telescoping-arm test robot (telescoping_mm.urdf) on a plain straight line at
# 0.1 m/s: forward and slowly away from the base, sideways at the arm's height.  The arm
# points along the base's -y; the line drifts 0.3 m sideways per metre.  The base is
# slow (wheels 2 rad/s: 0.1 m/s), so the planner covers the drift by extending the four
# 0.13 m segments until their stops, then by turning the base.
name: telescoping-line
duration: 6.0
model_file: telescoping_mm.urdf
robot:
  base_body: base_link
  wheel_joints: [right_wheel_joint, left_wheel_joint]
  arm_joints: [lift_joint, arm_l0_joint, arm_l1_joint, arm_l2_joint, arm_l3_joint,
               wrist_yaw_joint, wrist_pitch_joint, wrist_roll_joint]
  end_effector_frame: gripper
# x, y, phi, thetaR, thetaL, lift 0.3 m, segments 0.05 m each, wrist straight: the
# gripper at (0.05, -0.66, 0.75)
q0: [0, 0, 0, 0, 0, 0.3, 0.05, 0.05, 0.05, 0.05, 0, 0, 0]
path: {type: StraightLine, r0: [0.05, -0.66, 0.75], direction: [1.0, -0.3, 0.0]}
desired: {speed: 0.1}
plant: !KinematicPlantConfig {}
gains: {Kk: 5, Kd: [4.4, 4.3, 250, 100, 80, 60, 40, 0.2, 0.055, 0.0025],
        K: [0.4, 0.4, 25, 10, 8, 6, 4, 0.02, 0.005, 0.0002], Lambda: 5}
nominal: {}
limits:
  joints:
    - {joint: right_wheel_joint, velocity: 2.0}
    - {joint: left_wheel_joint, velocity: 2.0}
