# The vendor-style test robot following its helix (vendor_mobile_manipulator_helix.yaml)
# with the tool held: the gripper frame keeps the rotation it has at q0 relative to the
# path's Bishop frame [T N1 N2], so it turns with the path as a welding torch along a
# seam would.  Otherwise the helix scenario, with Lambda = 20 (see gains).
name: vendor-mobile-manipulator-helix-tool
# the whole helix (0.963 m): s_d at 0.25 m/s, stopping smoothly at its end over the
# last 2 s (4.85 s in all)
duration: 5.0
model_file: vendor_mobile_manipulator.urdf
robot:
  base_body: base_link
  wheel_joints: [r_wheel_joint, l_wheel_joint]
  arm_joints: [torso_lift_joint, shoulder_pan_joint, shoulder_lift_joint, upperarm_roll_joint,
               elbow_flex_joint, forearm_roll_joint, wrist_flex_joint, wrist_roll_joint]
  end_effector_frame: gripper_link
# x, y, phi, thetaR, thetaL, then the arm: the torso parked at its lower stop (0 m), the
# arm raised forward as in the robot's other scenario; the gripper at (1.009, 0, 0.809),
# 9 mm from the helix's start.
q0: [0, 0, 0, 0, 0, 0.0, 0.0, -0.6, 0.0, 1.2, 0.0, -0.6, 0.0]
# about the vertical through (0.86, 0, 0.8): it starts at (1.01, 0, 0.8), 9 mm below the
# gripper, and turns left as it rises
path: {type: Helix, center: [0.86, 0.0, 0.8], radius: 0.15, pitch: 0.2, turns: 1.0}
desired: {speed: 0.25}
# the rotation relative to the Bishop frame that the gripper has at q0 (no initial
# error), held with Ko = 10 (the orientation error decays as exp(-10 t))
orientation: {mode: full, frame: path, from_initial: true, gain: 10.0}
# Kd and K as in the robot's other scenario (scaled to each joint's inertia), Kk = 10.
# Lambda = 20: on the sliding surface e_z decays as exp(-Lambda t) (Eq. 35); with the
# helix scenario's Lambda = 5 the wrist joints lag the orientation rows' plan and the
# orientation error reaches 2.5 degrees after the first second (measured).
gains: {Kk: 10, Kd: [12, 12, 1800, 30, 50, 4, 10, 0.4, 2.5, 0.1],
        K: [0.6, 0.6, 90, 1.5, 2.5, 0.2, 0.5, 0.02, 0.125, 0.005], Lambda: 20}
# the controller's model errors of the robot's other scenario: no joint damping (the
# torso's 100 N s/m), a gripper of 2.0 kg (true 1.5175)
nominal:
  drop_damping: true
  overrides: [{body: gripper_link, mass: 2.0}]
limits:
  # The joint-limit cost acts within 0.1 m (or rad) of a stop; at the stop it asks
  # cost_gain * cost_margin = 0.1 m/s of the parked torso, its whole rate limit, more
  # than velocity_margin (0.95) leaves.  Measured: the planner slows the progress
  # (kappa falls to 0.08 at t = 0.05 s) until the torso is 5 mm up, and kappa is 1
  # again from t = 0.19 s; the torso ends 0.1 m up, at the edge of the margin.  The
  # actuators saturate only in that start: the torso (450 N) for 10 ms and the
  # shoulder pan at t = 0 as the arm starts from rest, the wheels and the shoulder pan
  # for 5 to 20 ms near t = 0.055 s, when the progress speeds up again
  # (kappa_rate 50/s).
  cost_gain: 1.0
  cost_margin: 0.1
  # the plan keeps 0.9 of each velocity limit: the rest absorbs the dynamic plant's
  # tracking error (the forearm roll's rate overshoots its plan by 7 % of its limit at
  # t = 0.085 s, as the progress speeds up from the start; measured)
  velocity_margin: 0.9
