# Named scenarios.  A field left out keeps its Scenario default, and the defaults are
# the paper's simulation study (Sec. 7): initial state Eq. 53, the line of Eq. 54, the
# profile of Eq. 55 (0.1 m/s), gains Kk = 100 I3, Kd = 200 I5, K = 10 I5,
# Lambda = 0.1 I5, 20 s, the continuous-time law with sgn.

paper: &paper
  name: paper
  z0: [0, 0, 0, 0, 0]                    # Eq. 53
  gains: {Kk: [100, 100, 100], Kd: [200, 200, 200, 200, 200], K: [10, 10, 10, 10, 10],
          Lambda: [0.1, 0.1, 0.1, 0.1, 0.1]}
  # The controller's model errors of Sec. 7.2 (the plant always uses the true model).
  nominal: &paper-nominal
    overrides:
      # rho_hat: total platform yaw inertia Ip_hat = 5.4 kg m^2 (true 7.52), i.e.
      # Iz_hat = 5.4 - 0.5 Mk R^2 - 2 Mk L^2 with the wheel numbers of the model file
      - {body: platform, yaw_inertia: 4.4859375}
      # link 3 mass 33.3 kg (true 20), rotational inertia scaled in proportion
      - {body: link3, mass: 33.3}
    drop_gravity: true                   # Dhat* = 0
    drop_inertia_entries: [[3, 3], [4, 4]]   # Qhat*44 = Qhat*55 = 0 (q2, q3 diagonal)
    drop_coriolis: false

paper-ideal:
  <<: *paper
  name: paper-ideal
  nominal: {}                            # the exact model in the controller

# A line, a quarter arc to the left tangent to it, another line: the classic test path
# of path following, for the package's robot from the paper's start (Eq. 53), with the
# exact model in the controller.  The first line runs along +X at the end-effector's
# height, 6 cm to its right.
line-arc-line:
  name: line-arc-line
  duration: 14.0
  path:
    type: Chain
    start: [0.85, 0.15, 0.45]
    heading: [1.0, 0.0, 0.0]
    pieces:
      - {type: Line, length: 0.2}
      - {type: Arc, radius: 0.3, angle: 1.5707963267948966, turn: left}
      - {type: Line, length: 0.4}

paper-limited:
  <<: *paper
  name: paper-limited
  # The paper's study (its gains) on a robot with the limits of plausible actuators;
  # the model file has none, so they are stated here.
  # The controller has the exact model, as in paper-ideal.  With the paper's model
  # errors it has no gravity model (and Qhat*44 = 0), so it holds the lift q2 only
  # through its feedback: unlimited, the planner covers the sag with rates of several
  # m/s; with q2 limited to 0.5 m/s the lift falls through its lower stop (measured:
  # to -7 m in 20 s with the paper's gains, and 1.36 times its rate limit in the first
  # 0.1 s even with Kd = 2000, Lambda = 2 on q2).
  nominal: {}
  limits:
    joints:
      # wheels: a geared hub motor of a 100 kg platform gives tens of N m; 17.4 rad/s
      # is 1.3 m/s at the 0.075 m wheel radius
      - {joint: wheel_right_joint, effort: 40.0, velocity: 17.4}
      - {joint: wheel_left_joint, effort: 40.0, velocity: 17.4}
      # q1, the arm's vertical yaw joint: a harmonic-drive joint of hundreds of N m
      - {joint: q1, effort: 200.0, velocity: 2.0}
      # q2, the vertical lift: it holds links 2 and 3 against gravity (about 430 N in
      # the paper's run) and has a stroke of 0 to 0.8 m (the column's height)
      - {joint: q2, effort: 800.0, velocity: 0.5, lower: 0.0, upper: 0.8}
      # q3, the horizontal joint: hundreds of N m, stops at +-150 degrees
      - {joint: q3, effort: 200.0, velocity: 2.0, lower: -2.618, upper: 2.618}
    # the joint-limit cost acts within 0.1 (m or rad) of a stop
    cost_gain: 20.0
    cost_margin: 0.1
    # The paper's gains are kept: the 8.7 kN m the unlimited law asks for at t = 0 is
    # clipped at 40 N m for a few tens of ms, and the path error still falls below
    # 0.5 mm within 2 s.

# The paper-ideal study on the contact plant (plant: !ContactPlantConfig): the robot file
# as a Drake MultibodyPlant, floating base on its wheels and casters, SAP point contact
# at a 1 ms step.  While a wheel slips its torque loop feels only the wheel's own spin
# inertia I_wheel = 0.0141 kg m^2 (about 0.33 reflected when rolling), so the law,
# evaluated at every step, needs Kd_wheel h / I_wheel < 2: the paper's Kd = 200 needs
# h < 0.14 ms.  Gains that run at 1 ms:
# - Kd_wheel = 10 (a = 0.71, margin for the slipping wheel); the arm keeps 200 (its
#   loop sees the link inertias, never a lone wheel);
# - K_wheel = 1 and a boundary layer 0.05: the switching term stays below the wheel's
#   friction torque budget, no chattering at the step (sgn would excite slip);
# - Kk = 5: a kinematic level slow enough for the softer wheel loop (1 / Kk = 0.2 s,
#   well above the wheel loop's I_reflected / Kd = 33 ms).
paper-contact: &paper-contact
  <<: *paper
  name: paper-contact
  nominal: {}
  gains:
    Kk: [5.0, 5.0, 5.0]
    Kd: [10.0, 10.0, 200.0, 200.0, 200.0]
    K: [1.0, 1.0, 10.0, 10.0, 10.0]
  # the law sampled at the plant's step and not held: the plant's step reads the law at
  # its own state (held, it would act one step late), one evaluation per step
  controller: {boundary_layer: 0.05, sample_rate: 1000.0, hold: false}
  # the plant, the law and the path source's s all step at the plant's step, so this
  # run has nothing to integrate; the reduced twin inherits the integrator: explicit
  # Euler at the same step (within a few 1e-6 m of a tight run on Eq. 7, see README
  # "Performance")
  plant: !ContactPlantConfig
    plant_config: {time_step: 0.001, contact_model: point, discrete_contact_approximation: sap}
    friction: 1.0
  simulator: {integration_scheme: explicit_euler, max_step_size: 0.001}

# The same run on the reduced model (Eq. 7, perfect rolling): the comparison twin.
paper-contact-reduced:
  <<: *paper-contact
  name: paper-contact-reduced
  plant: !DynamicPlantConfig {}

# paper-contact with the paper's model errors in the controller (Sec. 7.2).
paper-contact-errors:
  <<: *paper-contact
  name: paper-contact-errors
  nominal: *paper-nominal
