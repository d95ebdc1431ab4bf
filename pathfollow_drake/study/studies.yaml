# Named robustness studies (Study in study.py).  Scales are relative to the model
# file's values (models/mobile_manipulator.urdf); the controller's model of each item
# replaces the base scenario's estimate of a varied body.

paper-robustness:
  name: paper-robustness
  scenario: paper          # Sec. 7 with the model errors of Sec. 7.2
  count: 200
  seed: 0
  variations:
    # the nominal mass and the nominal rotational inertia of every body with mass, each
    # scaled independently of the others
    - {name: platform_mass, parameter: mass_scale, body: platform, range: [0.5, 1.5]}
    - {name: platform_inertia, parameter: inertia_scale, body: platform, range: [0.5, 1.5]}
    - {name: wheel_right_mass, parameter: mass_scale, body: wheel_right, range: [0.5, 1.5]}
    - {name: wheel_right_inertia, parameter: inertia_scale, body: wheel_right,
       range: [0.5, 1.5]}
    - {name: wheel_left_mass, parameter: mass_scale, body: wheel_left, range: [0.5, 1.5]}
    - {name: wheel_left_inertia, parameter: inertia_scale, body: wheel_left,
       range: [0.5, 1.5]}
    - {name: link2_mass, parameter: mass_scale, body: link2, range: [0.5, 1.5]}
    - {name: link2_inertia, parameter: inertia_scale, body: link2, range: [0.5, 1.5]}
    - {name: link3_mass, parameter: mass_scale, body: link3, range: [0.5, 1.5]}
    - {name: link3_inertia, parameter: inertia_scale, body: link3, range: [0.5, 1.5]}
    # gravity in the controller's model or not, at random
    - {name: gravity_dropped, parameter: drop_gravity, values: [0, 1]}
    # a bounded sinusoidal disturbance on every joint (N m, N), 0.2-2 Hz
    - {name: disturbance_amplitude, parameter: disturbance_amplitude, range: [0.0, 5.0]}
    - {name: disturbance_frequency, parameter: disturbance_frequency, range: [0.2, 2.0]}
