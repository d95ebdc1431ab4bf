"""MobileManipulatorModel against an independent sympy derivation (the paper's robot)."""

from pathlib import Path

import numpy as np
import pytest

from pathfollow_drake.robot import (
    BodyOverride,
    MobileManipulatorModel,
    ModelFileWarning,
    RobotConfig,
    solve_spd,
)

from derivation import ROBOT, four_joint_robot, gbar, paper_robot, reduced

DATA = Path(__file__).parent / "data"
FOUR_JOINT = RobotConfig(
    base_body="base",
    wheel_joints=["right_drive", "left_drive"],
    arm_joints=["yaw", "shoulder", "elbow", "wrist"],
    end_effector_frame="tool",
)
PAPER_PARAMS = (ROBOT["Iz"], ROBOT["m3"])


@pytest.fixture(scope="module")
def model():
    return MobileManipulatorModel()


@pytest.fixture(scope="module")
def paper_lagrangian():
    return paper_robot()


@pytest.fixture(scope="module")
def four():
    return MobileManipulatorModel(DATA / "mm_four_joint_arm.urdf", config=FOUR_JOINT)


@pytest.fixture(scope="module")
def four_lagrangian():
    return four_joint_robot()


def random_states(n_arm, count, seed):
    rng = np.random.default_rng(seed)
    for _ in range(count):
        q = rng.uniform(-2.0, 2.0, 5 + n_arm)
        z = rng.uniform(-3.0, 3.0, 2 + n_arm)
        yield q, z


def central_difference(f, q, direction, h):
    """(f(q + h d) - f(q - h d)) / 2h: the rate of f along the direction d."""
    return (f(q + h * direction) - f(q - h * direction)) / (2 * h)


def rel(a, b):
    return np.max(np.abs(a - b)) / max(np.max(np.abs(b)), 1e-300)


def test_geometry_read_from_model_file(model, four):
    assert model.wheel_radius == pytest.approx(ROBOT["R"], rel=1e-15)
    assert model.half_track == pytest.approx(ROBOT["L"], rel=1e-15)
    assert (model.nq, model.nz) == (8, 5)
    assert four.wheel_radius == pytest.approx(0.1, rel=1e-15)
    assert four.half_track == pytest.approx(0.25, rel=1e-15)
    assert (four.nq, four.nz) == (9, 6)


def test_ee_position_paper_initial_state(model):
    x, y, phi, q1, q2, q3 = 0.5, 0.0, 0.0, np.pi / 4, 0.5, -np.pi / 2
    q = np.array([x, y, phi, 0.0, 0.0, q1, q2, q3])
    l, h, l2, l3 = ROBOT["l"], ROBOT["h"], ROBOT["l2"], ROBOT["l3"]
    expected = [
        x + l * np.cos(phi) + (l2 + l3 * np.cos(q3)) * np.cos(phi + q1),
        y + l * np.sin(phi) + (l2 + l3 * np.cos(q3)) * np.sin(phi + q1),
        h + q2 + l3 * np.sin(q3),
    ]
    np.testing.assert_allclose(model.ee_position(q), expected, rtol=0, atol=1e-15)


def test_ee_jacobian_is_derivative_of_position(model):
    rng = np.random.default_rng(1)
    q = rng.uniform(-1, 1, 8)
    J = model.ee_jacobian(q)
    h = 1e-6
    J_fd = np.column_stack([central_difference(model.ee_position, q, e, h) for e in np.eye(8)])
    np.testing.assert_allclose(J, J_fd, atol=1e-9)
    np.testing.assert_allclose(model.J_star(q), J @ gbar(q[2], ROBOT["R"], ROBOT["L"], 3), atol=1e-15)


def test_reduced_dynamics_match_derivation(model, paper_lagrangian):
    for q, z in random_states(3, 20, seed=2):
        Q, C, D = reduced(paper_lagrangian, q, z, ROBOT["R"], ROBOT["L"], PAPER_PARAMS)
        qdot = model.Gbar(q) @ z
        assert rel(model.Q_star(q), Q) < 1e-9
        assert rel(model.C_star(q, qdot), C) < 1e-9
        assert rel(model.D_star(q), D) < 1e-9
        assert rel(model.ee_position(q), paper_lagrangian.ee(q, PAPER_PARAMS)) < 1e-12
        np.testing.assert_allclose(model.C_star_times(q, qdot, z), C @ z, rtol=1e-9, atol=1e-9)


def test_total_yaw_inertia_of_platform(model):
    """Sec. 7.2: Ip = Iz + 0.5 Mk R^2 + 2 Mk L^2 is the yaw inertia of platform + wheels."""
    q = np.zeros(8)
    M = model.mass_matrix(q)
    arm = model.with_options(overrides=[BodyOverride("link2", mass=1e-12),
                                        BodyOverride("link3", mass=1e-12)])
    Ip = ROBOT["Iz"] + 0.5 * ROBOT["Mk"] * ROBOT["R"] ** 2 + 2 * ROBOT["Mk"] * ROBOT["L"] ** 2
    assert arm.mass_matrix(q)[2, 2] == pytest.approx(Ip, rel=1e-9)
    assert M[2, 2] > Ip  # the arm adds to it


@pytest.mark.parametrize("which", ["paper", "four"])
def test_property1_skew_symmetry(which, model, four):
    """Property 1 (Eq. 8) with C^gamma = 0: dQ*/dt = C* + C*^T."""
    m = model if which == "paper" else four
    for q, z in random_states(m.n_arm, 5, seed=3):
        qdot = m.Gbar(q) @ z
        Q_dot = central_difference(m.Q_star, q, qdot, 1e-5)
        C = m.C_star(q, qdot)
        np.testing.assert_allclose(Q_dot, C + C.T, rtol=0, atol=1e-7 * max(1.0, np.abs(Q_dot).max()))


def test_four_joint_arm_matches_derivation(four, four_lagrangian):
    for q, z in random_states(4, 20, seed=4):
        Q, C, D = reduced(four_lagrangian, q, z, 0.1, 0.25)
        assert rel(four.Q_star(q), Q) < 1e-9
        assert rel(four.D_star(q), D) < 1e-9
        assert rel(four.C_star(q, four.Gbar(q) @ z), C) < 1e-9
        assert rel(four.ee_position(q), four_lagrangian.ee(q)) < 1e-12


def test_mass_override_changes_Q_as_derivation_predicts(paper_lagrangian):
    nominal = MobileManipulatorModel(overrides=[BodyOverride("link3", mass=33.3)])
    true = MobileManipulatorModel()
    for q, z in random_states(3, 5, seed=5):
        Q, _, D = reduced(paper_lagrangian, q, z, ROBOT["R"], ROBOT["L"], (ROBOT["Iz"], 33.3))
        assert rel(nominal.Q_star(q), Q) < 1e-9
        assert rel(nominal.D_star(q), D) < 1e-9
        assert not np.allclose(nominal.Q_star(q), true.Q_star(q))
    assert nominal.body_mass("link3") == pytest.approx(33.3)


def test_yaw_inertia_override(paper_lagrangian):
    Iz_hat = 4.4859375
    nominal = MobileManipulatorModel(overrides=[BodyOverride("platform", yaw_inertia=Iz_hat)])
    for q, z in random_states(3, 3, seed=6):
        Q, _, _ = reduced(paper_lagrangian, q, z, ROBOT["R"], ROBOT["L"], (Iz_hat, ROBOT["m3"]))
        assert rel(nominal.Q_star(q), Q) < 1e-9


def test_inertia_scale_override(paper_lagrangian):
    """inertia_scale scales the file's central inertia, whatever the mass: the platform's
    yaw inertia 0.8 Iz enters Q* as the derivation says; link3 at 33.3 kg keeps the file's
    m3 l3^2 / 12 when its inertia scale is 1."""
    nominal = MobileManipulatorModel(overrides=[BodyOverride("platform", inertia_scale=0.8)])
    for q, z in random_states(3, 3, seed=16):
        Q, _, _ = reduced(paper_lagrangian, q, z, ROBOT["R"], ROBOT["L"],
                          (0.8 * ROBOT["Iz"], ROBOT["m3"]))
        assert rel(nominal.Q_star(q), Q) < 1e-9
    heavy = MobileManipulatorModel(overrides=[BodyOverride("link3", mass=33.3, inertia_scale=1.0)])
    M = heavy.body_spatial_inertia("link3")
    I_cm = M.Shift(M.get_com()).CalcRotationalInertia().CopyToFullMatrix3()
    assert M.get_mass() == pytest.approx(33.3)
    assert I_cm[2, 2] == pytest.approx(ROBOT["m3"] * ROBOT["l3"] ** 2 / 12, rel=1e-12)
    with pytest.raises(ValueError, match="inertia_scale must be positive"):
        MobileManipulatorModel(overrides=[BodyOverride("link3", inertia_scale=0.0)])


def test_com_override_moves_centre_of_mass():
    nominal = MobileManipulatorModel(overrides=[BodyOverride("link2", com=[0.1, 0.0, 0.0])])
    M = nominal.body_spatial_inertia("link2")
    np.testing.assert_allclose(M.get_com(), [0.1, 0.0, 0.0])
    # central inertia is kept: about the new centre, transverse = m2 l2^2 / 12
    I_cm = M.Shift(M.get_com()).CalcRotationalInertia().CopyToFullMatrix3()
    assert I_cm[2, 2] == pytest.approx(ROBOT["m2"] * ROBOT["l2"] ** 2 / 12, rel=1e-12)


def test_structural_omissions(model):
    nominal = MobileManipulatorModel(
        drop_gravity=True, drop_inertia_entries=[[3, 3], ["q3_dot", "q3_dot"]], drop_coriolis=True
    )
    for q, z in random_states(3, 3, seed=7):
        Q_true, Q_nom = model.Q_star(q), nominal.Q_star(q)
        mask = np.ones((5, 5), bool)
        mask[3, 3] = mask[4, 4] = False
        assert Q_nom[3, 3] == 0.0 and Q_nom[4, 4] == 0.0
        assert Q_true[3, 3] != 0.0 and Q_true[4, 4] != 0.0
        np.testing.assert_array_equal(Q_nom[mask], Q_true[mask])
        np.testing.assert_array_equal(nominal.D_star(q), np.zeros(5))
        np.testing.assert_array_equal(nominal.C_star(q, model.Gbar(q) @ z), np.zeros((5, 5)))
    assert not nominal.is_exact and model.is_exact


def test_B_star_is_identity(model):
    np.testing.assert_array_equal(model.B_star(), np.eye(5))


@pytest.mark.parametrize(
    "call, message",
    [
        (lambda m: m.Q_star(np.zeros(7)), "q must have 8"),
        (lambda m: m.forward_dynamics(np.zeros(8), np.zeros(4), np.zeros(5)), "z must have 5"),
        (lambda m: m.forward_dynamics(np.zeros(8), np.zeros(5), np.zeros(6)), "tau must have 5"),
    ],
)
def test_wrong_sizes(model, call, message):
    with pytest.raises(ValueError, match=message):
        call(model)


@pytest.mark.parametrize(
    "kwargs, message",
    [
        (dict(overrides=[BodyOverride("no_such_body", mass=1.0)]), "unknown body 'no_such_body'"),
        (dict(overrides=[BodyOverride("link3", mass=0.0)]), "mass must be positive"),
        (dict(overrides=[BodyOverride("link3", mass=-2.0)]), "mass must be positive"),
        (dict(overrides=[{"body": "turret", "mass": 1.0}]), "massless"),
        (dict(drop_inertia_entries=[[0, 9]]), "index 9"),
        (dict(model_file="/nonexistent/robot.urdf"), "model file not found"),
        (dict(config=RobotConfig(end_effector_frame="hand")), "end-effector frame 'hand'"),
        (dict(config=RobotConfig(arm_joints=["q1", "q2"])), "8 positions"),
        (dict(config=RobotConfig(wheel_joints=["q1", "wheel_left_joint"])), "'q1' must have 'platform' as parent"),
        (dict(config=RobotConfig(arm_joints=["q1", "q3", "q2"])), "must run from base to tip"),
    ],
)
def test_bad_input(kwargs, message):
    with pytest.raises(ValueError, match=message):
        MobileManipulatorModel(**kwargs)


def test_parser_warning_is_an_error(tmp_path):
    """An inertia failing the triangle inequality is refused with strict=True, not silently
    replaced; by default it is one warning naming the file, and the model loads."""
    text = (Path(MobileManipulatorModel().model_file)).read_text()
    bad = tmp_path / "bad.urdf"
    bad.write_text(text.replace('izz="6.609"', 'izz="9.0"'))
    with pytest.raises(ValueError, match="cannot parse model file") as err:
        MobileManipulatorModel(bad, strict=True)
    assert "\n" not in str(err.value)
    with pytest.warns(ModelFileWarning) as record:
        MobileManipulatorModel(bad)
    assert len(record) == 1 and str(bad) in str(record[0].message)
    assert "triangle inequality" in str(record[0].message)


@pytest.mark.parametrize("which", ["paper", "four"])
def test_jacobian_time_derivative(which, model, four):
    m = model if which == "paper" else four
    for q, z in random_states(m.n_arm, 4, seed=8):
        qdot = m.Gbar(q) @ z
        fd = central_difference(m.J_star, q, qdot, 1e-6)
        np.testing.assert_allclose(m.J_star_dot(q, qdot), fd, atol=1e-7 * max(1, np.abs(fd).max()))


@pytest.mark.parametrize("options", [
    dict(),
    dict(overrides=[BodyOverride("link3", mass=33.3)], drop_gravity=True,
         drop_inertia_entries=[[3, 3], [4, 4]]),
    dict(overrides=[BodyOverride("link2", com=[0.1, 0.0, 0.02])], drop_coriolis=True),
])
def test_reference_forces_are_the_matrix_terms(model, options):
    """reference_forces (two inverse-dynamics calls) equals Q* w' + C* w + D* formed from
    the matrices, which test_reduced_dynamics_match_derivation checks against sympy."""
    nominal = model.with_options(**options)
    rng = np.random.default_rng(11)
    for q, z in random_states(3, 5, seed=12):
        w, w_dot = rng.uniform(-2, 2, 5), rng.uniform(-2, 2, 5)
        qdot = nominal.Gbar(q) @ z
        expected = nominal.Q_star(q) @ w_dot + nominal.C_star(q, qdot) @ w + nominal.D_star(q)
        np.testing.assert_allclose(nominal.reference_forces(q, z, w, w_dot), expected,
                                   rtol=1e-10, atol=1e-10 * np.abs(expected).max())


def test_forward_dynamics_inverts_the_matrix_form(model):
    """Q* z' + C* z + D* = tau for the z' the plant integrates (Eq. 7)."""
    rng = np.random.default_rng(13)
    for q, z in random_states(3, 5, seed=14):
        tau = rng.uniform(-50, 50, 5)
        zdot = model.forward_dynamics(q, z, tau)
        lhs = (model.Q_star(q) @ zdot + model.C_star(q, model.Gbar(q) @ z) @ z
               + model.D_star(q))
        np.testing.assert_allclose(lhs, tau, rtol=0, atol=1e-9 * np.abs(tau).max())


def test_nominal_model_keeps_the_kinematics(model, paper_lagrangian):
    """Inertial overrides leave p(q) and J(q) as the derivation has them."""
    nominal = model.with_options(overrides=[BodyOverride("link3", mass=33.3,
                                                         com=[0.05, 0.0, 0.0])])
    for q, _ in random_states(3, 5, seed=15):
        assert rel(nominal.ee_position(q), paper_lagrangian.ee(q, PAPER_PARAMS)) < 1e-12
        np.testing.assert_array_equal(nominal.ee_jacobian(q), model.ee_jacobian(q))


def test_solve_spd():
    A = np.array([[4.0, 1.0, 0.0], [1.0, 3.0, 0.5], [0.0, 0.5, 2.0]])
    b = np.array([1.0, -2.0, 0.5])
    np.testing.assert_allclose(A @ solve_spd(A, b), b, rtol=0, atol=1e-14)
    with pytest.raises(ValueError, match="not positive definite"):
        solve_spd(np.array([[1.0, 2.0], [2.0, 1.0]]), np.ones(2))
