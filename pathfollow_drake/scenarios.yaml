# Named scenarios.  A field left out keeps its Scenario default, and the defaults are
# the paper's simulation study (Sec. 7): initial state Eq. 53, the line of Eq. 54, the
# profile of Eq. 55 (0.1 m/s), gains Kk = 100 I3, Kd = 200 I5, K = 10 I5,
# Lambda = 0.1 I5, 20 s, the continuous-time law with sgn.

paper: &paper
  name: paper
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

# The paper-ideal study on the contact plant (simulation.plant: multibody): the robot file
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
  # the integrator only carries the path source's state (the plant and the law are
  # discrete): explicit Euler at the plant's step; the reduced twin inherits it
  # (within a few 1e-6 m of a tight run on Eq. 7, see README "Performance")
  simulation: {plant: multibody, integrator: explicit_euler, fixed_step: 0.001}
  contact: {time_step: 0.001, friction: 1.0, contact_model: point, discrete_solver: sap}

# The same run on the reduced model (Eq. 7, perfect rolling): the comparison twin.
paper-contact-reduced:
  <<: *paper-contact
  name: paper-contact-reduced
  simulation: {plant: dynamic, integrator: explicit_euler, fixed_step: 0.001}

# paper-contact with the paper's model errors in the controller (Sec. 7.2).
paper-contact-errors:
  <<: *paper-contact
  name: paper-contact-errors
  nominal: *paper-nominal
