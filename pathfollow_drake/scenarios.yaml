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
  nominal:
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
