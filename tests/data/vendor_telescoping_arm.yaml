# The telescoping-arm test robot (vendor_telescoping_arm.urdf) following a line, loaded
# from the names of RobotConfig alone: the file as published (rounded wheel angles, joint
# friction attributes, a Gazebo-only caster friction, no wheel limits), the head and the
# fingers locked, the planar base joint added.
name: vendor-telescoping-arm
duration: 3.0
model_file: vendor_telescoping_arm.urdf
robot:
  base_body: base_link
  wheel_joints: [joint_right_wheel, joint_left_wheel]
  arm_joints: [joint_lift, joint_arm_l3, joint_arm_l2, joint_arm_l1, joint_arm_l0,
               joint_wrist_yaw, joint_wrist_pitch, joint_wrist_roll]
  end_effector_frame: link_grasp_center
# x, y, phi, thetaR, thetaL, the lift 0.5 m up, each segment 0.05 m out, the wrist
# straight: the grasp centre at (-0.0065, -0.572, 0.650), beside the base on its right
q0: [0, 0, 0, 0, 0, 0.5, 0.05, 0.05, 0.05, 0.05, 0, 0, 0]
# from 5 mm ahead of the grasp centre, forward and slowly up and out
path: {type: StraightLine, r0: [-0.0015, -0.572, 0.650], direction: [1.0, -0.2, 0.1]}
desired: {speed: 0.05}
# Kd about Q*_ii(q0) times 3 rad/s on the wheels (Q*_wheel = 0.027 kg m^2) and 30 rad/s
# on the arm; the wheels' Kd = 0.08 also keeps Kd h / I_wheel = 1.6 below 2 on the
# contact plant at its 1 ms step (I_wheel = 5.1e-5 kg m^2); K = Kd / 20.
gains: {Kk: 5, Kd: [0.08, 0.08, 70, 37, 31, 25, 20, 0.35, 0.25, 0.007],
        K: [0.004, 0.004, 3.5, 1.85, 1.55, 1.25, 1.0, 0.0175, 0.0125, 0.00035], Lambda: 5}
controller: {boundary_layer: 0.05}
# The file gives the wheels no velocity limit (the planner would weigh them as a 1 m/s
# base, 19.7 rad/s); this base drives at 0.1 m/s at most (2 rad/s on 0.0508 m wheels).
limits:
  joints:
    - {joint: joint_right_wheel, velocity: 2.0}
    - {joint: joint_left_wheel, velocity: 2.0}
