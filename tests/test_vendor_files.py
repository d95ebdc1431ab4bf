"""Published-style robot files as they are: rounded angles, joint friction attributes,
Gazebo-only friction, unlimited damped wheels, a telescoping arm (tests/data)."""

import math
import re
import warnings
from pathlib import Path

import numpy as np
import pytest

from pathfollow_drake.robot import MobileManipulatorModel, ModelFileWarning, RobotConfig
from pathfollow_drake.robot.loading import ANGLE_TOLERANCE, LENGTH_TOLERANCE, default_model_file

DATA = Path(__file__).parent / "data"
TELESCOPING = DATA / "vendor_telescoping_arm.urdf"
SEGMENTS = ["joint_arm_l3", "joint_arm_l2", "joint_arm_l1", "joint_arm_l0"]
TELESCOPING_ARM = ["joint_lift", *SEGMENTS, "joint_wrist_yaw", "joint_wrist_pitch",
                   "joint_wrist_roll"]
TELESCOPING_CONFIG = RobotConfig(
    base_body="base_link", wheel_joints=["joint_right_wheel", "joint_left_wheel"],
    arm_joints=TELESCOPING_ARM, end_effector_frame="link_grasp_center")
#: the tilt of a wheel axis written rpy="-1.5708 0 0" about z: |pi/2 - 1.5708|
ROUNDING = abs(math.pi / 2 - 1.5708)


def load_quietly(path, config=TELESCOPING_CONFIG, **options):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ModelFileWarning)
        return MobileManipulatorModel(path, config=config, **options)


def loading_warnings(path, config=TELESCOPING_CONFIG):
    with warnings.catch_warnings(record=True) as record:
        warnings.simplefilter("always")
        model = MobileManipulatorModel(path, config=config)
    return model, [str(w.message) for w in record if issubclass(w.category, ModelFileWarning)]


def telescoping_variant(tmp_path, old, new, count=None, source=TELESCOPING):
    text = Path(source).read_text()
    if count is not None:
        assert text.count(old) == count, old
    else:
        assert old in text, old
    path = tmp_path / Path(source).name
    path.write_text(text.replace(old, new))
    return path


# ------------------------------------------------------------------ near-parallel wheel axes
def test_rounded_wheel_angle_is_taken_as_parallel(tmp_path):
    """rpy="-1.5708 0 0" tilts the wheel axis by |pi/2 - 1.5708| = 3.67e-6 rad: the file
    loads with one warning per wheel naming the joint and that angle, the wheel joint turns
    exactly about the base's y axis, and Q* and p equal those of the file written with pi/2
    to 17 digits (which gives no wheel warning) to the size of the rounding."""
    model, messages = loading_warnings(TELESCOPING)
    for wheel in ("joint_right_wheel", "joint_left_wheel"):
        lines = [m for m in messages if f"wheel joint '{wheel}'" in m]
        assert len(lines) == 1, messages
        angle = float(re.search(r"turns ([0-9.e+-]+) rad off", lines[0]).group(1))
        assert angle == pytest.approx(ROUNDING, rel=1e-3)
        joint = model.plant.GetJointByName(wheel)
        axis_B = joint.frame_on_parent().GetFixedPoseInBodyFrame().rotation().multiply(
            joint.revolute_axis())
        np.testing.assert_allclose(axis_B, [0.0, 1.0, 0.0], atol=1e-15)
    exact = telescoping_variant(tmp_path, 'rpy="-1.5708 0 0"/>\n    <parent link="base_link"/>',
                                'rpy="-1.5707963267948966 0 0"/>\n    <parent link="base_link"/>',
                                count=2)
    reference, reference_messages = loading_warnings(exact)
    assert not [m for m in reference_messages if "wheel joint" in m]
    q = np.r_[0.2, -0.1, 0.4, 0.3, -0.2, 0.5, 0.05, 0.06, 0.07, 0.08, 0.3, -0.4, 0.5]
    np.testing.assert_allclose(model.Q_star(q), reference.Q_star(q), atol=10 * ROUNDING * 1e-3)
    np.testing.assert_allclose(model.ee_position(q), reference.ee_position(q), atol=1e-12)


@pytest.mark.parametrize("tilt, accepted", [(0.5 * ANGLE_TOLERANCE, True),
                                            (2.0 * ANGLE_TOLERANCE, False), (1e-2, False)])
def test_wheel_tilt_tolerance(tmp_path, tilt, accepted):
    """A wheel axis within ANGLE_TOLERANCE of y loads with the warning; beyond it (and a
    1e-2 rad tilt) the one-line error naming the joint."""
    path = telescoping_variant(
        tmp_path, '<origin xyz="-0.0035 0.17 0.0508" rpy="-1.5708 0 0"/>',
        f'<origin xyz="-0.0035 0.17 0.0508" rpy="{-(math.pi / 2 - tilt)!r} 0 0"/>', count=1)
    if accepted:
        _, messages = loading_warnings(path)
        line, = [m for m in messages if "wheel joint 'joint_left_wheel'" in m]
        assert float(re.search(r"turns ([0-9.e+-]+) rad", line).group(1)) == pytest.approx(
            tilt, rel=1e-3)
    else:
        with pytest.raises(ValueError, match="wheel joint 'joint_left_wheel' must turn about "
                                             "an axis parallel to the y axis") as err:
            load_quietly(path)
        assert "\n" not in str(err.value)
        assert f"{tilt:.3g} rad off" in str(err.value)


@pytest.mark.parametrize("offset, accepted", [(0.5 * LENGTH_TOLERANCE, True),
                                              (2.0 * LENGTH_TOLERANCE, False)])
def test_axle_line_tolerance(tmp_path, offset, accepted):
    """Wheel centres LENGTH_TOLERANCE apart along x are on one axle line (one warning with
    the offset), beyond it the one-line error."""
    path = telescoping_variant(tmp_path, '<origin xyz="-0.0035 0.17 0.0508"',
                               f'<origin xyz="{-0.0035 + offset!r} 0.17 0.0508"', count=1)
    if accepted:
        model, messages = loading_warnings(path)
        line, = [m for m in messages if "off one axle line" in m]
        assert float(re.search(r"are ([0-9.e+-]+) m off", line).group(1)) == pytest.approx(
            offset, rel=1e-3)
        assert model.P_in_base[0] == pytest.approx(-0.0035 + 0.5 * offset, abs=1e-12)
    else:
        with pytest.raises(ValueError, match="must lie on one axle line") as err:
            load_quietly(path)
        assert "\n" not in str(err.value)


@pytest.mark.parametrize("offset, accepted", [(0.5 * LENGTH_TOLERANCE, True),
                                              (2.0 * LENGTH_TOLERANCE, False)])
def test_planar_joint_origin_tolerance(tmp_path, offset, accepted):
    """The package robot's axle midpoint moved along x off its planar joint's origin:
    within LENGTH_TOLERANCE one warning, beyond it the one-line error."""
    path = telescoping_variant(tmp_path, 'xyz="0 -0.3 0.075"', f'xyz="{offset!r} -0.3 0.075"',
                               count=1, source=default_model_file())
    path = telescoping_variant(tmp_path, 'xyz="0 0.3 0.075"', f'xyz="{offset!r} 0.3 0.075"',
                               count=1, source=path)
    if accepted:
        _, messages = loading_warnings(path, RobotConfig())
        line, = [m for m in messages if "planar joint 'platform_planar'" in m]
        assert float(re.search(r"is ([0-9.e+-]+) m off", line).group(1)) == pytest.approx(
            offset, rel=1e-3)
    else:
        with pytest.raises(ValueError, match="must lie above the origin of the planar joint"):
            load_quietly(path, RobotConfig())


# ------------------------------------------------------------------ the telescoping-arm robot
def test_telescoping_robot_loads_as_published():
    """The file as written: one warning per joint with a non-zero 'friction' attribute
    (counted in the XML) and one per rounded wheel, nothing else (its inertias are
    physical); the head and the fingers locked; wheels without limits; the wheel's spin
    inertia that of a uniform disc, m R^2 / 2; the base origin 3.5 mm ahead of the axle."""
    import xml.etree.ElementTree as ET

    model, messages = loading_warnings(TELESCOPING)
    root = ET.parse(TELESCOPING).getroot()
    with_friction = [j for j in root.findall("joint") if j.find("dynamics") is not None
                     and float(j.find("dynamics").get("friction", 0)) != 0]
    assert len(with_friction) == 8
    assert sum("'friction' attribute" in m for m in messages) == len(with_friction)
    assert sum("wheel joint" in m for m in messages) == 2
    assert len(messages) == len(with_friction) + 2, messages
    assert sorted(model.locked_joints) == sorted(
        ["joint_head_pan", "joint_head_tilt", "joint_gripper_finger_left",
         "joint_gripper_finger_right"])
    assert np.all(np.isinf(model.velocity_limits[:2])) and np.all(
        np.isinf(model.effort_limits[:2]))
    np.testing.assert_allclose(model.damping[3:5], 21.75)
    from pathfollow_drake.plants.contact import wheel_spin_inertia

    assert wheel_spin_inertia(model) == pytest.approx(0.5 * 0.0395 * 0.0508 ** 2, rel=1e-3)
    np.testing.assert_allclose(model.P_in_base, [-0.0035, 0.0, 0.0], atol=1e-12)
    assert model.wheel_radius == 0.0508 and model.half_track == pytest.approx(0.17)


def test_telescoping_line_on_the_reduced_model():
    """Its line scenario, loaded without edit, on Eq. 7 for 1.5 s: the path error falls
    below 0.5 mm after the first second, every joint within its file limits."""
    from pathfollow_drake import load_scenario, simulate

    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ModelFileWarning)
        scenario = load_scenario(str(DATA / "vendor_telescoping_arm.yaml"))
        result = simulate(scenario, duration=1.5)
    model = load_quietly(TELESCOPING)
    lower, upper = model.position_limits
    assert np.all(result.q >= lower - 1e-9) and np.all(result.q <= upper + 1e-9)
    after = result.t >= 1.0
    assert np.linalg.norm(result.e_xi[after], axis=1).max() < 5e-4
    # it starts off the line by the distance of p(q0) from it
    d = np.asarray(scenario.path.direction) / np.linalg.norm(scenario.path.direction)
    offset = model.ee_position(scenario.q0) - np.asarray(scenario.path.r0)
    assert np.linalg.norm(result.e_xi[0]) == pytest.approx(np.linalg.norm(np.cross(offset, d)),
                                                           rel=1e-6)


# ------------------------------------------------------------------ on the contact plant
FETCH_STYLE = DATA / "vendor_mobile_manipulator.yaml"
#: the Fetch-style file has no caster: a front one touching the floor and a rear one
#: lifted 3 mm (as on the package robot)
FETCH_CASTERS = [[0.2, 0.0, 0.03, 0.0], [-0.2, 0.0, 0.03, 0.003]]


def _quiet_scenario(path):
    from pathfollow_drake import load_scenario

    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ModelFileWarning)
        return load_scenario(str(path))


def _state_feedback(model, law):
    """A LeafSystem from the plant's ``state`` to ``control = law(q, z)`` (the package's
    coordinates)."""
    from pydrake.systems.framework import LeafSystem

    class StateFeedback(LeafSystem):
        def __init__(self):
            LeafSystem.__init__(self)
            self._state = self.DeclareVectorInputPort("state", model.nq + model.nz)
            self.DeclareVectorOutputPort("control", model.nz, self._calc)

        def _calc(self, context, output):
            x = self._state.Eval(context)
            output.SetFromVector(law(x[:model.nq], x[model.nq:]))

    return StateFeedback()


def _standing_normal_forces(model, contact, q0, duration=0.3):
    """The wheels' normal forces after ``duration`` s of zero wheel torque, the arm held
    at q0 by its gravity torques and a stiff PD (a robot standing still)."""
    from pydrake.systems.analysis import Simulator
    from pydrake.systems.framework import DiagramBuilder

    from pathfollow_drake.plants import add_multibody_robot

    inertia = np.diag(model.Q_star(q0))[2:]  # a 30 rad/s critically damped PD per joint

    def hold_arm(q, z):
        return np.r_[0.0, 0.0, model.D_star(q)[2:]
                     - inertia * (900.0 * (q[5:] - q0[5:]) + 60.0 * z[2:])]

    builder = DiagramBuilder()
    robot = add_multibody_robot(builder, model, contact, q0=q0)
    hold = builder.AddSystem(_state_feedback(model, hold_arm))
    builder.Connect(robot.GetOutputPort("state"), hold.get_input_port())
    builder.Connect(hold.get_output_port(), robot.GetInputPort("control"))
    diagram = builder.Build()
    simulator = Simulator(diagram)
    simulator.AdvanceTo(duration)
    context = robot.GetMyContextFromRoot(simulator.get_context())
    return robot, robot.GetOutputPort("normal_forces").Eval(context)


def _static_wheel_load(model, q0, x_caster):
    """m g (x_c - x_G) / (x_c - x_A): the wheels' share of the weight of a robot standing
    on its axle (at x_A) and a caster at x_c, x along the heading (here phi = 0)."""
    context = model.plant.CreateDefaultContext()
    model.plant.SetPositions(context, model.plant_positions(q0))
    x_G = model.plant.CalcCenterOfMassPositionInWorld(context)[0]
    mass = model.plant.CalcTotalMass(context)
    x_A = model.body_pose(q0, model.config.base_body).multiply(
        np.asarray(model.P_in_base))[0]
    return 9.81 * mass * (x_caster - x_G) / (x_caster - x_A)


def test_contact_plant_takes_the_telescoping_file():
    """The file as the reduced model takes it: parsed leniently with the same parser
    warnings (strict=True refuses it), its locked joints welded, the wheels realigned;
    its caster (Gazebo-only friction) is frictionless and carries the robot with the
    wheels as statics says: wheel load m g (x_c - x_G) / (x_c - x_A) within 2 %."""
    from pydrake.systems.framework import DiagramBuilder

    from pathfollow_drake.plants import ContactPlantConfig, add_multibody_robot

    scenario = _quiet_scenario(DATA / "vendor_telescoping_arm.yaml")
    model = load_quietly(TELESCOPING)
    q0 = np.asarray(scenario.q0, dtype=float)
    robot, forces = _standing_normal_forces(model, ContactPlantConfig(), q0)
    drake_lines = [m for m in model.parser_warnings if "warning:" in m]
    assert robot.parser_warnings == drake_lines and len(drake_lines) == 8
    plant = robot.plant
    for name in model.locked_joints:
        assert not plant.HasJointNamed(name) or plant.GetJointByName(name).num_velocities() == 0
    assert plant.num_velocities() == 6 + model.nz  # floating base, wheels, arm
    inspector = robot.scene_graph.model_inspector()
    caster, = plant.GetCollisionGeometriesForBody(plant.GetBodyByName("caster_link"))
    mu = inspector.GetProximityProperties(caster).GetProperty("material", "coulomb_friction")
    assert mu.dynamic_friction() == 0.0 and mu.static_friction() == 0.0
    x_caster = model.body_pose(q0, "caster_link").translation()[0]
    assert forces.sum() == pytest.approx(_static_wheel_load(model, q0, x_caster), rel=0.02)
    with pytest.raises(ValueError, match="'friction' attribute") as err:
        add_multibody_robot(DiagramBuilder(), model, ContactPlantConfig(), q0=q0, strict=True)
    assert "\n" not in str(err.value)


def test_a_base_on_its_two_wheels_alone_is_refused():
    """A contact plant whose base has nothing besides its wheels to lean on is refused
    in one line naming ``plant.casters``: the Fetch-style file (no collision geometry on
    the base) as published, and the telescoping file's caster taken off the ground by
    ``replace_casters`` with no caster instead; a caster lifted off the floor but below
    the axles counts.  Why: the Fetch-style robot with a caster that never reaches the
    floor (20 cm up) pitches over within the first second."""
    import dataclasses

    from pydrake.systems.framework import DiagramBuilder

    from pathfollow_drake import simulate
    from pathfollow_drake.plants import ContactPlantConfig, add_multibody_robot
    from pathfollow_drake.run import SimulationStopped

    scenario = _quiet_scenario(FETCH_STYLE)
    model = load_quietly(scenario.model_file, scenario.robot)
    with pytest.raises(ValueError, match=r"only its two wheels to stand on.*"
                       r"vendor_mobile_manipulator.urdf has no collision geometry on the "
                       r"base below its wheel axles.*give plant.casters") as err:
        add_multibody_robot(DiagramBuilder(), model, ContactPlantConfig(), q0=scenario.q0)
    assert "\n" not in str(err.value)
    telescoping = load_quietly(TELESCOPING)
    q0 = _quiet_scenario(DATA / "vendor_telescoping_arm.yaml").q0
    with pytest.raises(ValueError, match="replace_casters takes the file's casters off"):
        add_multibody_robot(DiagramBuilder(), telescoping,
                            ContactPlantConfig(replace_casters=True), q0=q0)
    # the package's robot keeps its rear caster (3 mm above the floor, below the axles)
    # when replace_casters takes its front one off the ground: accepted
    package = MobileManipulatorModel()
    add_multibody_robot(DiagramBuilder(), package, ContactPlantConfig(replace_casters=True))
    aloft = dataclasses.replace(scenario, plant=ContactPlantConfig(casters=[[0.2, 0.0, 0.03,
                                                                             0.2]]))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ModelFileWarning)
        with pytest.raises(SimulationStopped, match="tipped over"):
            simulate(aloft, duration=1.0)


def test_casters_replace_the_files_when_asked():
    """plant.casters beside the file's caster are ignored with a warning; with
    replace_casters the file's caster leaves the ground and a caster 0.1 m further back
    carries the robot with the wheels as statics says (within 2 %)."""
    from pathfollow_drake.plants import ContactPlantConfig

    model = load_quietly(TELESCOPING)
    q0 = np.asarray(_quiet_scenario(DATA / "vendor_telescoping_arm.yaml").q0, dtype=float)
    x_file = model.body_pose(q0, "caster_link").translation()[0]
    x_P = model.body_pose(q0, "base_link").multiply(np.asarray(model.P_in_base))[0]
    further = [x_file - x_P - 0.1, 0.0, 0.032, 0.0]  # [x, y] from P
    with pytest.warns(UserWarning, match="plant.casters ignored"):
        _, kept = _standing_normal_forces(model, ContactPlantConfig(casters=[further]), q0,
                                          duration=0.05)
    _, moved = _standing_normal_forces(
        model, ContactPlantConfig(casters=[further], replace_casters=True), q0)
    reference = _static_wheel_load(model, q0, x_file - 0.1)
    assert moved.sum() == pytest.approx(reference, rel=0.02)
    assert abs(reference - _static_wheel_load(model, q0, x_file)) > 0.1 * reference


@pytest.mark.slow
@pytest.mark.parametrize("scenario_file, casters", [
    (FETCH_STYLE, FETCH_CASTERS), (DATA / "vendor_telescoping_arm.yaml", [])])
def test_contact_and_reduced_paths_agree(scenario_file, casters):
    """Both vendor-style robots (the Fetch-style one with its base origin off the axle
    midpoint) on the contact plant and on Eq. 7 with the same gains and the law at the
    plant's 1 ms step: the end-effector paths within 1 mm of each other after 0.25 s,
    and the contact plant's wheels carry the robot (no lift-off)."""
    import dataclasses

    from pydrake.systems.analysis import SimulatorConfig

    from pathfollow_drake import simulate
    from pathfollow_drake.plants import ContactPlantConfig, DynamicPlantConfig

    scenario = _quiet_scenario(scenario_file)
    contact = dataclasses.replace(
        scenario, plant=ContactPlantConfig(casters=casters),
        controller=dataclasses.replace(scenario.controller, sample_rate=1000.0, hold=False),
        simulator=SimulatorConfig(integration_scheme="explicit_euler", max_step_size=0.001,
                                  use_error_control=False))
    reduced = dataclasses.replace(contact, plant=DynamicPlantConfig())
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ModelFileWarning)
        on_contact, on_reduced = simulate(contact, duration=1.0), simulate(reduced, duration=1.0)
    np.testing.assert_allclose(on_contact.t, on_reduced.t)
    model = load_quietly(scenario.model_file, scenario.robot)
    # the velocity loops implicit in the actuators (the default where it applies)
    np.testing.assert_array_equal(contact.plant.feedback_gains(contact, model),
                                  np.asarray(scenario.gains.Kd, dtype=float))
    after = on_contact.t >= 0.25
    gap = np.linalg.norm(on_contact.p[after] - on_reduced.p[after], axis=1)
    assert gap.max() < 1e-3
    assert np.all(on_contact.normal_forces[after] > 10.0)
    if scenario_file == FETCH_STYLE:
        assert np.linalg.norm(model.P_in_base[:2]) > 1e-3  # the offset base origin


# ------------------------------------------------------------------ coupled joints
COUPLED_ARM = ["joint_lift", "joint_arm_l0", "joint_wrist_yaw", "joint_wrist_pitch",
               "joint_wrist_roll"]
FOLLOWERS = ["joint_arm_l1", "joint_arm_l2", "joint_arm_l3"]


def coupled_config(followers=tuple(FOLLOWERS)):
    return RobotConfig(base_body="base_link",
                       wheel_joints=["joint_right_wheel", "joint_left_wheel"],
                       arm_joints=COUPLED_ARM, end_effector_frame="link_grasp_center",
                       coupled_joints={"joint_arm_l0": list(followers)})


def _plain_plant(path):
    """The file in a plain MultibodyPlant: head and fingers welded at 0, a planar joint
    at the floor under the axle midpoint (numbers of the file), nothing coupled."""
    import logging

    from pydrake.math import RigidTransform
    from pydrake.multibody.parsing import Parser
    from pydrake.multibody.plant import MultibodyPlant
    from pydrake.multibody.tree import FixedOffsetFrame, PlanarJoint

    plant = MultibodyPlant(time_step=0.0)
    drake_log = logging.getLogger("drake")
    level = drake_log.level
    drake_log.setLevel(logging.ERROR)  # the friction attributes, reported elsewhere
    try:
        Parser(plant).AddModels(str(path))
    finally:
        drake_log.setLevel(level)
    for constraint in list(plant.GetConstraintIds()):
        plant.RemoveConstraint(constraint)
    for name in ("joint_head_pan", "joint_head_tilt", "joint_gripper_finger_left",
                 "joint_gripper_finger_right"):
        joint = plant.GetJointByName(name)
        F, M = joint.frame_on_parent(), joint.frame_on_child()
        plant.RemoveJoint(joint)
        plant.WeldFrames(F, M, RigidTransform())
    P = plant.AddFrame(FixedOffsetFrame("P", plant.GetFrameByName("base_link"),
                                        RigidTransform([-0.0035, 0.0, 0.0])))
    plant.AddJoint(PlanarJoint("planar", plant.world_frame(), P, np.zeros(3)))
    plant.Finalize()
    return plant


@pytest.mark.parametrize("followers, mapped", [
    (FOLLOWERS, None),
    # l3 = 2 l0 - 0.01: its stroke [0, 0.13] allows l0 in [0.005, 0.07] only
    (["joint_arm_l1", "joint_arm_l2",
      {"joint": "joint_arm_l3", "multiplier": 2.0, "offset": -0.01}], (2.0, -0.01))])
def test_coupled_Q_star_is_the_constrained_mass_matrix(followers, mapped):
    """The telescoping segments as one coordinate: Q* equals Gbar^T S^T M S Gbar of a
    plain plant of the file (S: members = S leader + offset, built here), J* equals
    J S Gbar and p the plain plant's p at the members' positions; the group's limits
    are the tightest of its members', mapped through multiplier and offset."""
    from pydrake.multibody.tree import JacobianWrtVariable

    from derivation import gbar

    model = load_quietly(TELESCOPING, coupled_config(followers))
    assert model.nz == 7 and model.q_names[6] == "joint_arm_l0"
    plant = _plain_plant(TELESCOPING)
    context = plant.CreateDefaultContext()
    m, o = mapped or (1.0, 0.0)
    names = ["joint_right_wheel", "joint_left_wheel", *COUPLED_ARM]
    # S over the plant's velocities from the package's (x, y, phi, wheels, arm)
    S = np.zeros((plant.num_velocities(), model.nq))
    offset = np.zeros(plant.num_velocities())
    for i in range(3):
        S[plant.GetJointByName("planar").velocity_start() + i, i] = 1.0
    for k, name in enumerate(names):
        S[plant.GetJointByName(name).velocity_start(), 3 + k] = 1.0
    for name in FOLLOWERS:
        row = plant.GetJointByName(name).velocity_start()
        S[row, 6] = m if name == "joint_arm_l3" else 1.0
        offset[row] = o if name == "joint_arm_l3" else 0.0
    rng = np.random.default_rng(24)
    for _ in range(3):
        q = np.r_[rng.uniform(-1, 1, 5), 0.4, rng.uniform(0.01, 0.06), rng.uniform(-1, 1, 3)]
        plant.SetPositions(context, S @ q + offset)
        Gb = gbar(q[2], 0.0508, 0.17, 5)
        expected = Gb.T @ S.T @ plant.CalcMassMatrix(context) @ S @ Gb
        np.testing.assert_allclose(model.Q_star(q), expected, rtol=1e-9,
                                   atol=1e-9 * np.abs(expected).max())
        frame = plant.GetFrameByName("link_grasp_center")
        J = plant.CalcJacobianTranslationalVelocity(
            context, JacobianWrtVariable.kV, frame, np.zeros(3), plant.world_frame(),
            plant.world_frame())
        np.testing.assert_allclose(model.J_star(q), J @ S @ Gb, atol=1e-9)
        np.testing.assert_allclose(model.ee_position(q),
                                   frame.CalcPoseInWorld(context).translation(), atol=1e-9)
    lower, upper = model.position_limits
    if mapped is None:
        assert (lower[6], upper[6]) == (0.0, 0.13)
        assert model.velocity_limits[3] == 0.3 and model.effort_limits[3] == 40.0
    else:
        assert (lower[6], upper[6]) == pytest.approx((0.005, 0.07), abs=1e-15)
        assert model.velocity_limits[3] == 0.15 and model.effort_limits[3] == 20.0
    # the group's damping: S^T diag(d) S, the members' 1 N s/m each
    assert model.damping[6] == pytest.approx(3.0 + m * m)


def test_mimic_joints_of_the_file_are_coupled(tmp_path):
    """<mimic joint="joint_arm_l0"/> on the three inner segments: the same model as
    coupled_joints gives (Q* equal to the last bit), no parser warning for them."""
    text = TELESCOPING.read_text()
    for name in FOLLOWERS:
        old = f'<child link="link_arm_{name[-2:]}"/>'
        assert text.count(old) == 1
        text = text.replace(old, old + '\n    <mimic joint="joint_arm_l0"/>')
    path = tmp_path / "mimic.urdf"
    path.write_text(text)
    config = coupled_config(())
    mimic, messages = loading_warnings(path, config)
    assert len(messages) == 8 + 2  # the friction attributes and the rounded wheels only
    assert sorted(mimic.coupled_joints) == sorted(FOLLOWERS)
    reference = load_quietly(TELESCOPING, coupled_config())
    q = np.r_[0.1, 0.2, 0.3, 0.4, 0.5, 0.45, 0.05, 0.2, -0.3, 0.4]
    np.testing.assert_array_equal(mimic.Q_star(q), reference.Q_star(q))
    np.testing.assert_array_equal(mimic.ee_position(q), reference.ee_position(q))
    with pytest.raises(ValueError, match="'joint_arm_l3' moves with 'joint_arm_l0': list only"):
        load_quietly(path, RobotConfig(
            base_body="base_link", wheel_joints=["joint_right_wheel", "joint_left_wheel"],
            arm_joints=TELESCOPING_ARM, end_effector_frame="link_grasp_center"))


COUPLED_SCENARIO = """
name: telescoping-coupled
duration: 0.3
model_file: {model_file}
robot:
  base_body: base_link
  wheel_joints: [joint_right_wheel, joint_left_wheel]
  arm_joints: [joint_lift, joint_arm_l0, joint_wrist_yaw, joint_wrist_pitch, joint_wrist_roll]
  end_effector_frame: link_grasp_center
  coupled_joints: {{joint_arm_l0: [joint_arm_l1, joint_arm_l2,
                                  !CoupledJoint {{joint: joint_arm_l3, multiplier: 1.0}}]}}
q0: [0, 0, 0, 0, 0, 0.5, 0.05, 0, 0, 0]
path: {{type: StraightLine, r0: [-0.0015, -0.60, 0.650], direction: [1.0, -0.2, 0.1]}}
desired: {{speed: 0.05}}
gains: {{Kk: 5, Kd: [0.08, 0.08, 70, 400, 0.35, 0.25, 0.007],
        K: [0.004, 0.004, 3.5, 20, 0.0175, 0.0125, 0.00035], Lambda: 5}}
controller: {{boundary_layer: 0.05}}
plant: {plant}
"""


@pytest.mark.parametrize("plant", ["!DynamicPlantConfig {}", "!KinematicPlantConfig {}"])
def test_coupled_group_moves_together_on_the_reduced_plants(tmp_path, plant):
    """robot.coupled_joints in a scenario file (a !CoupledJoint among plain names): the
    group moves out on a path 3 cm further out, and the members' positions in the
    plant's order equal the leader's exactly all along."""
    from pathfollow_drake import load_scenario, simulate

    path = tmp_path / "coupled.yaml"
    path.write_text(COUPLED_SCENARIO.format(model_file=TELESCOPING, plant=plant))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ModelFileWarning)
        scenario = load_scenario(str(path))
        result = simulate(scenario)
    model = load_quietly(TELESCOPING, scenario.robot)
    rows = [model.plant.GetJointByName(n).position_start()
            for n in ["joint_arm_l0", *FOLLOWERS]]
    members = np.array([model.plant_positions(q)[rows] for q in result.q])
    assert members[-1, 0] - members[0, 0] > 2e-3  # the group moved out
    assert np.all(members[:, 1:] == members[:, :1])


def test_coupled_group_moves_together_on_the_contact_plant():
    """Drake's coupler constraints on the contact plant: a 10 N push on the group's one
    coordinate moves it out by centimetres in 0.3 s, every member within 1e-6 m of the
    leader."""
    from pydrake.systems.analysis import Simulator
    from pydrake.systems.framework import DiagramBuilder
    from pydrake.systems.primitives import VectorLogSink

    from pathfollow_drake.plants import ContactPlantConfig, add_multibody_robot

    model = load_quietly(TELESCOPING, coupled_config())
    q0 = np.r_[0.0, 0.0, 0.0, 0.0, 0.0, 0.5, 0.05, 0.0, 0.0, 0.0]

    # the contact plant: the group pushed out by 2 N on its one actuated coordinate
    builder = DiagramBuilder()
    robot = add_multibody_robot(builder, model, ContactPlantConfig(), q0=q0)
    from pydrake.systems.primitives import ConstantVectorSource

    tau = np.r_[0.0, 0.0, model.D_star(q0)[2:]]
    tau[3] += 10.0
    source = builder.AddSystem(ConstantVectorSource(tau))
    builder.Connect(source.get_output_port(), robot.GetInputPort("control"))
    sink = builder.AddSystem(VectorLogSink(robot.plant.num_multibody_states(), 0.01))
    builder.Connect(robot.GetOutputPort("multibody_state"), sink.get_input_port())
    simulator = Simulator(builder.Build())
    simulator.AdvanceTo(0.3)
    x = sink.FindLog(simulator.get_context()).data()
    members = [robot.plant.GetJointByName(n).position_start() for n in ["joint_arm_l0", *FOLLOWERS]]
    travel = x[members[0], -1] - x[members[0], 0]
    assert travel > 0.01
    assert np.abs(x[members[1:]] - x[members[0]]).max() < 1e-6


def test_coupled_group_follows_its_desired_rate_with_implicit_feedback():
    """Implicit feedback on a coupled group: a law ``tau = D* + Kd (z_ref - z)`` with
    ``Kd = 1e5`` N s/m on the group's coordinate (``Kd h / Q*_group`` about 10 at 1 ms:
    the explicit loop diverges) towards 0.05 m/s.  The leader's actuator alone carries
    the group's feedback; after 0.2 s the leader moves at that rate to 1e-3 m/s, every
    member with it (1e-6 m), and no follower's actuator has a gain."""
    from pydrake.systems.analysis import Simulator
    from pydrake.systems.framework import DiagramBuilder
    from pydrake.systems.primitives import ConstantVectorSource

    from pathfollow_drake.plants import ContactPlantConfig, add_multibody_robot

    model = load_quietly(TELESCOPING, coupled_config())
    q0 = np.r_[0.0, 0.0, 0.0, 0.0, 0.0, 0.5, 0.05, 0.0, 0.0, 0.0]
    Kd = np.r_[0.08, 0.08, 70.0, 1e5, 0.35, 0.25, 0.007]
    z_ref = np.zeros(model.nz)
    z_ref[3] = 0.05
    assert Kd[3] * 1e-3 / model.Q_star(q0)[3, 3] > 5.0

    def towards_z_ref(q, z):  # D* of the arm, and the damping towards z_ref
        return np.r_[0.0, 0.0, model.D_star(q)[2:]] + Kd * (z_ref - z)

    builder = DiagramBuilder()
    robot = add_multibody_robot(builder, model, ContactPlantConfig(), q0=q0,
                                feedback_gains=Kd)
    law = builder.AddSystem(_state_feedback(model, towards_z_ref))
    builder.Connect(robot.GetOutputPort("state"), law.get_input_port())
    builder.Connect(law.get_output_port(), robot.GetInputPort("control"))
    source = builder.AddSystem(ConstantVectorSource(z_ref))
    builder.Connect(source.get_output_port(), robot.GetInputPort("z_ref"))
    simulator = Simulator(builder.Build())
    simulator.AdvanceTo(0.2)
    plant = robot.plant
    context = plant.GetMyContextFromRoot(simulator.get_context())
    joints = [plant.GetJointByName(n) for n in ["joint_arm_l0", *FOLLOWERS]]
    assert abs(joints[0].get_translation_rate(context) - 0.05) < 1e-3
    positions = [j.get_translation(context) for j in joints]
    assert np.abs(np.subtract(positions[1:], positions[0])).max() < 1e-6
    for index in plant.GetJointActuatorIndices():
        actuator = plant.get_joint_actuator(index)
        if actuator.joint().name() in FOLLOWERS:
            assert not actuator.has_controller()


def test_coupled_prismatic_jacobian_rate():
    """d/dt J* of the coupled model along a motion equals the central difference of J*
    along that motion (the group's column moves with the turning base)."""
    model = load_quietly(TELESCOPING, coupled_config())
    q = np.r_[0.1, 0.2, 0.3, 0.4, 0.5, 0.45, 0.05, 0.2, -0.3, 0.4]
    z = np.array([1.5, -0.5, 0.05, 0.1, 0.3, -0.2, 0.4])
    qdot = model.Gbar(q) @ z
    h = 1e-6
    numeric = (model.J_star(q + h * qdot) - model.J_star(q - h * qdot)) / (2 * h)
    np.testing.assert_allclose(model.J_star_dot(q, qdot), numeric, atol=1e-7)


def test_describe_names_the_coupling():
    """describe() lists each follower with its leader, multiplier and offset."""
    model = load_quietly(TELESCOPING, coupled_config(
        ["joint_arm_l1", "joint_arm_l2",
         {"joint": "joint_arm_l3", "multiplier": 2.0, "offset": -0.01}]))
    line, = [x for x in model.describe().splitlines() if x.strip().startswith("coupled:")]
    assert "joint_arm_l3 = 2 joint_arm_l0 + -0.01" in line and "joint_arm_l1 = 1" in line
