# The telescoping-arm test robot (telescoping_mm.urdf) on a plain straight line at
# 0.1 m/s: forward and slowly away from the base, sideways at the arm's height.  The arm
# points along the base's -y; the line drifts 0.3 m sideways per metre, so the planner
# covers the drift by extending the four 0.13 m segments (and turning the base).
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
gains: {Kk: 5, Kd: [1, 1, 50, 20, 20, 20, 20, 0.5, 0.5, 0.05],
        K: [0.05, 0.05, 5, 1, 1, 1, 1, 0.02, 0.02, 0.002], Lambda: 5}
nominal: {}
