"""The contact plant: the robot file as a discrete MultibodyPlant with wheel-ground contact."""

import dataclasses
import math

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder, LeafSystem
from pydrake.systems.primitives import VectorLogSink

from pathfollow_drake import MobileManipulatorModel, load_scenario, simulate
from pathfollow_drake.plants import add_multibody_robot
from pathfollow_drake.plants.contact import check_wheel_loop, wheel_spin_inertia
from pathfollow_drake.run import SimulationStopped
from pathfollow_drake.scenario import ContactConfig, GainsConfig

MODEL = MobileManipulatorModel()


class _WheelTorquesArmHeld(LeafSystem):
    """Constant wheel torques; the arm held at q_arm0 by its gravity torques (from the
    reduced model) and a stiff PD, so that only the wheels move the base."""

    def __init__(self, wheel_torques, q_arm0):
        LeafSystem.__init__(self)
        self._tau = np.asarray(wheel_torques, dtype=float)
        self._q_arm0 = np.asarray(q_arm0, dtype=float)
        self._state = self.DeclareVectorInputPort("state", MODEL.nq + MODEL.nz)
        self.DeclareVectorOutputPort("control", MODEL.nz, self._calc)

    def _calc(self, context, output):
        x = self._state.Eval(context)
        q, z = x[: MODEL.nq], x[MODEL.nq:]
        arm = MODEL.D_star(q)[2:] - 2000.0 * (q[5:] - self._q_arm0) - 200.0 * z[2:]
        output.SetFromVector(np.concatenate([self._tau, arm]))


def _open_loop(q0, wheel_torques, duration, model=MODEL):
    builder = DiagramBuilder()
    robot = add_multibody_robot(builder, model, ContactConfig(), q0=q0)
    hold = builder.AddSystem(_WheelTorquesArmHeld(wheel_torques, q0[5:]))
    builder.Connect(robot.GetOutputPort("state"), hold.get_input_port())
    builder.Connect(hold.get_output_port(), robot.GetInputPort("control"))
    sink = builder.AddSystem(VectorLogSink(MODEL.nq + MODEL.nz, 0.01))
    builder.Connect(robot.GetOutputPort("state"), sink.get_input_port())
    diagram = builder.Build()
    simulator = Simulator(diagram)
    simulator.AdvanceTo(duration)
    return sink.FindLog(simulator.get_context()).data().T


def test_standing_still_and_driving_straight():
    """Zero wheel torque for 2 s: the base moves < 1 mm and turns < 1e-3 rad.  Equal
    wheel torques on the left-right symmetric robot (arm straight ahead): it drives
    straight, lateral drift < 1 mm over 1 m, heading kept to 1e-3 rad."""
    q0 = np.array([0.5, 0.2, 0.3, 0.0, 0.0, math.pi / 4, 0.5, -math.pi / 2])
    x = _open_loop(q0, [0.0, 0.0], 2.0)
    assert np.linalg.norm(x[:, :2] - q0[:2], axis=1).max() < 1e-3
    assert np.abs(x[:, 2] - q0[2]).max() < 1e-3

    q0 = np.array([0.0, 0.0, 0.3, 0.0, 0.0, 0.0, 0.5, -math.pi / 2])
    x = _open_loop(q0, [2.0, 2.0], 2.5)
    heading = np.array([math.cos(q0[2]), math.sin(q0[2])])
    d = x[:, :2] - q0[:2]
    along = d @ heading
    lateral = d[:, 1] * heading[0] - d[:, 0] * heading[1]
    assert along[-1] > 1.0  # it did drive a metre
    assert np.abs(lateral).max() < 1e-3
    assert np.abs(x[:, 2] - q0[2]).max() < 1e-3
    # perfect rolling, Eq. 3: distance = R (thetaR + thetaL) / 2, to 1 % (the tyres
    # sink in and slip while accelerating at 0.4 m/s^2)
    rolled = 0.5 * MODEL.wheel_radius * (x[-1, 3] + x[-1, 4])
    assert abs(along[-1] - rolled) < 0.01 * along[-1]


def _left_wheel_about_minus_y(tmp_path):
    """The package's robot file with the left wheel's joint turning about -y."""
    text = MODEL.model_file.read_text()
    joint = text.index('<joint name="wheel_left_joint"')
    head, tail = text[:joint], text[joint:]
    assert '<axis xyz="0 1 0"/>' in tail[:300]
    path = tmp_path / "left_wheel_about_minus_y.urdf"
    path.write_text(head + tail.replace('<axis xyz="0 1 0"/>', '<axis xyz="0 -1 0"/>', 1))
    return MobileManipulatorModel(path)


def test_a_wheel_about_minus_y_keeps_the_package_coordinates(tmp_path):
    """A file whose left wheel joint turns about -y: the contact plant's joint angle and
    rate are the negatives of the package's, and the adapter turns them back.  Set to the
    same (q, z), both files give the same state, end-effector position and velocity and
    slip (to 1e-12), their plants the opposite left-wheel coordinates; equal wheel torques
    drive the robot straight ahead (one wheel pushed backwards would turn it in place)."""
    flipped = _left_wheel_about_minus_y(tmp_path)
    q = np.array([0.5, -0.2, 0.4, 0.3, -0.7, 0.3, 0.45, -1.2])
    z = np.array([1.0, -0.5, 0.2, 0.1, 0.3])
    out, left = {}, {}
    for name, model in (("plus_y", MODEL), ("minus_y", flipped)):
        builder = DiagramBuilder()
        robot = add_multibody_robot(builder, model, ContactConfig(), q0=q)
        diagram = builder.Build()
        context = diagram.CreateDefaultContext()
        robot_context = robot.GetMyMutableContextFromRoot(context)
        robot.GetInputPort("control").FixValue(robot_context, np.zeros(5))
        robot.set_state(robot_context, q, z)
        out[name] = {port: robot.GetOutputPort(port).Eval(robot_context).copy()
                     for port in ("state", "ee_position", "ee_velocity", "slip")}
        joint = robot.plant.GetJointByName(model.config.wheel_joints[1])
        plant_context = robot.GetSubsystemContext(robot.plant, robot_context)
        left[name] = (joint.get_angle(plant_context), joint.get_angular_rate(plant_context))
    np.testing.assert_allclose(out["plus_y"]["state"], np.r_[q, z], atol=1e-12)
    for port in out["plus_y"]:
        np.testing.assert_allclose(out["minus_y"][port], out["plus_y"][port], atol=1e-12)
    np.testing.assert_allclose(left["minus_y"], [-q[4], -z[1]], atol=1e-15)
    np.testing.assert_allclose(left["plus_y"], [q[4], z[1]], atol=1e-15)

    q0 = np.array([0.0, 0.0, 0.3, 0.0, 0.0, 0.0, 0.5, -math.pi / 2])
    x = _open_loop(q0, [2.0, 2.0], 1.5, model=flipped)
    heading = np.array([math.cos(q0[2]), math.sin(q0[2])])
    d = x[:, :2] - q0[:2]
    assert d[-1] @ heading > 0.3  # forwards
    assert np.abs(d[:, 1] * heading[0] - d[:, 0] * heading[1]).max() < 1e-3
    assert np.abs(x[:, 2] - q0[2]).max() < 1e-3
    assert x[-1, 3] > 0 and x[-1, 4] > 0  # both wheel angles grow: rolling forwards


def test_wheel_loop_check():
    """The paper's Kd = 200 is refused at 1 ms with one line naming the gain and a step
    that works, accepted at 0.1 ms; a controller sampled one step late has bound 1."""
    inertia = wheel_spin_inertia(MODEL)
    np.testing.assert_allclose(inertia, 5.0 * 0.075 ** 2 / 2, rtol=1e-12)  # disc: M R^2/2
    with pytest.raises(ValueError) as err:
        check_wheel_loop(MODEL, [200.0] * 5, 1e-3)
    message = str(err.value)
    assert "\n" not in message and "Kd_wheel = 200" in message and "h = 1 ms" in message
    assert "0.141 ms" in message  # 2 I_wheel / Kd
    a = check_wheel_loop(MODEL, [200.0] * 5, 1e-4)
    np.testing.assert_allclose(a, 200.0 * 1e-4 / inertia, rtol=1e-12)
    with pytest.raises(ValueError, match="sampled"):
        check_wheel_loop(MODEL, [200.0] * 5, 1e-4, sample_period=1e-4)
    check_wheel_loop(MODEL, [10.0, 10.0, 200.0, 200.0, 200.0], 1e-3, sample_period=1e-3)
    explicit = load_scenario("paper-contact")
    explicit.plant.implicit_feedback = False
    with pytest.raises(ValueError, match="wheel loop unstable"):
        simulate(dataclasses.replace(explicit, gains=GainsConfig()), duration=0.01)
    bad = load_scenario("paper-contact")
    bad.plant.plant_config.time_step = 0.0
    with pytest.raises(ValueError, match="plant.plant_config.time_step must be a positive"):
        simulate(bad, duration=0.01)


def test_tipping_monitor_stops_cleanly():
    """The paper's gains with its model errors at 0.1 ms (the wheel-loop check passes):
    the robot throws a wheel off the floor within a few ms; the monitor stops the run
    with a one-line message instead of a blow-up."""
    s = load_scenario("paper-contact-errors")
    s.plant.plant_config.time_step = 1e-4
    s = dataclasses.replace(s, gains=GainsConfig())
    with pytest.raises(SimulationStopped) as err:
        simulate(s, duration=0.3)
    message = str(err.value)
    assert "\n" not in message and "left the ground" in message
    assert float(message.split("t = ")[1].split()[0]) < 0.1


@pytest.fixture(scope="module")
def both_plants():
    return simulate("paper-contact", duration=5.0), simulate("paper-contact-reduced",
                                                             duration=5.0)


def test_contact_plant_follows_like_the_reduced_model(both_plants):
    """Same gains on both plants: the end-effector paths agree within 1 mm after the 1 s
    transient and within 5e-4 m at 5 s, the
    final e_xi within 2e-4 m, and the contact plant's p(t) is its own (not the
    reduced model's p(q) of the adapter's q)."""
    contact, reduced = both_plants
    np.testing.assert_allclose(contact.t, reduced.t)
    assert contact.scenario.plant.implicit_feedback  # the default: implicit feedback
    after = contact.t > 1.0  # the start transient
    assert np.linalg.norm(contact.p - reduced.p, axis=1)[after].max() < 1e-3
    assert np.linalg.norm(contact.p[-1] - reduced.p[-1]) < 5e-4
    assert np.abs(contact.e_xi[-1] - reduced.e_xi[-1]).max() < 2e-4
    assert np.linalg.norm(contact.e_xi[-1]) < 2 * np.linalg.norm(reduced.e_xi[-1])
    # the floating base sinks into the floor and tilts: p of the plant differs from the
    # reduced model's p(q) by about the sinking, not by nothing and not by centimetres
    p_model = np.array([MODEL.ee_position(q) for q in contact.q[-5:]])
    gap = np.linalg.norm(contact.p[-5:] - p_model, axis=1)
    assert np.all(gap > 1e-6) and np.all(gap < 5e-3)


def test_slip_after_the_transient(both_plants):
    """Wheel slip after the 1 s transient stays below 1 % of the path speed (0.1 m/s),
    while it is well above that during the start; the wheels carry the robot's weight
    with the front caster."""
    contact, _ = both_plants
    speed = contact.scenario.desired.speed
    after = contact.t > 1.0
    assert np.abs(contact.slip[after]).max() < 0.01 * speed
    assert np.abs(contact.slip[~after]).max() > 0.1 * speed  # the monitor sees real slip
    weight = 9.81 * sum(MODEL.body_mass(b) for b in
                        ("platform", "wheel_right", "wheel_left", "link2", "link3"))
    wheels = contact.normal_forces[-1].sum()
    assert 0.5 * weight < wheels < weight  # the front caster takes the rest


def test_cli_writes_slip_figure_and_replay(tmp_path):
    """A short paper-contact run from the command line writes the usual outputs plus
    slip.png; the replay draws the contact plant's own geometry and contact forces."""
    from pathfollow_drake.cli import main

    out = tmp_path / "contact"
    assert main(["run", "--scenario", "paper-contact", "--duration", "0.1",
                 "--out", str(out)]) == 0
    names = {p.name for p in out.iterdir()}
    assert {"summary.json", "log.npz", "path.png", "slip.png", "replay.html"} <= names
    with np.load(out / "log.npz") as log:
        assert log["slip"].shape == (log["t"].size, 4)
        assert log["normal_forces"].shape == (log["t"].size, 2)
    assert (out / "replay.html").stat().st_size > 100_000


def test_meshcat_draws_the_contact_plant():
    """Meshcat: the plant's own SceneGraph (the robot) and ContactVisualizer's forces."""
    from pydrake.geometry import Meshcat, MeshcatParams

    meshcat = Meshcat(MeshcatParams(port=0, host="localhost"))
    simulate("paper-contact", duration=0.1, meshcat=meshcat)
    assert meshcat.HasPath("pathfollow/robot/mobile_manipulator/wheel_right")
    assert meshcat.HasPath("pathfollow/contact_forces/point")  # forces were drawn


def test_heading_is_unwrapped():
    """Turning in place through phi = pi, the state's heading goes on past pi (no jump
    of 2 pi), and a start heading beyond 2 pi is kept as given."""
    q0 = np.array([0.0, 0.0, math.pi - 0.02, 0.0, 0.0, 0.0, 0.5, -math.pi / 2])
    builder = DiagramBuilder()
    robot = add_multibody_robot(builder, MODEL, ContactConfig(), q0=q0)
    spin = builder.AddSystem(_WheelTorquesArmHeld([0.3, -0.3], q0[5:]))
    builder.Connect(robot.GetOutputPort("state"), spin.get_input_port())
    builder.Connect(spin.get_output_port(), robot.GetInputPort("control"))
    sink = builder.AddSystem(VectorLogSink(MODEL.nq + MODEL.nz, 0.01))
    builder.Connect(robot.GetOutputPort("state"), sink.get_input_port())
    simulator = Simulator(builder.Build())
    context = robot.GetMyMutableContextFromRoot(simulator.get_mutable_context())
    robot.set_state(context, q0, [2.0, -2.0, 0.0, 0.0, 0.0])  # 0.5 rad/s yaw, Eq. 3
    simulator.AdvanceTo(0.3)
    phi = sink.FindLog(simulator.get_context()).data()[2]
    assert phi[-1] > math.pi + 0.05
    assert np.abs(np.diff(phi)).max() < 0.02  # continuous, about 0.005 per sample
    robot.set_state(context, [*q0[:2], 2 * math.pi + 0.3, *q0[3:]])
    np.testing.assert_allclose(robot.GetOutputPort("state").Eval(context)[2],
                               2 * math.pi + 0.3, atol=1e-9)


def test_each_context_has_its_own_kinematics():
    """Two contexts of one contact plant, one standing level, one rolled by 0.1 rad and
    turned: evaluated in turn, each reports its own state, end-effector position (the
    reduced model's forward kinematics of its q, for the level one) and tipping."""
    builder = DiagramBuilder()
    robot = add_multibody_robot(builder, MODEL, ContactConfig())
    diagram = builder.Build()
    q_level = np.array([0.5, 0.2, 0.3, 0.1, -0.2, math.pi / 4, 0.5, -math.pi / 2])
    q_rolled = np.array([-1.0, 2.0, 2.5, 0.0, 0.3, 0.0, 0.2, -1.0])
    level, rolled = (robot.GetMyMutableContextFromRoot(diagram.CreateDefaultContext())
                     for _ in range(2))
    robot.set_state(level, q_level)
    robot.set_state(rolled, q_rolled)
    robot.adapter.base_joint.set_angles(
        robot.GetMutableSubsystemContext(robot.plant, rolled), [0.1, 0.0, q_rolled[2]])
    state, ee, tipping = (robot.GetOutputPort(n) for n in ("state", "ee_position", "tipping"))
    for _ in range(2):  # interleaved, so that a shared pose evaluation would mix them
        np.testing.assert_allclose(state.Eval(level)[:MODEL.nq], q_level, atol=1e-12)
        np.testing.assert_allclose(state.Eval(rolled)[2:MODEL.nq], q_rolled[2:], atol=1e-12)
        np.testing.assert_allclose(tipping.Eval(rolled)[:2], [0.1, 0.0], atol=1e-12)
        np.testing.assert_allclose(ee.Eval(level), MODEL.ee_position(q_level), atol=1e-12)
        np.testing.assert_allclose(tipping.Eval(level), [0.0, 0.0, 0.0], atol=1e-12)


def test_adapter_outputs_match_the_plant_kinematics():
    """The adapter's compiled kinematics against the MultibodyPlant's own: a tilted,
    turning, moving state with every arm joint moving (revolute and prismatic), after
    the robot settled on its wheels: state, end-effector position and velocity and
    tipping, to 1e-12; level again (both wheels touch the floor), slip at Drake's contact
    points; and lifted off the floor (no contact results), slip at the bottom of each
    tyre."""
    from pydrake.systems.primitives import ConstantVectorSource

    q0 = np.array([0.5, -0.2, 0.4, 0.0, 0.0, 0.3, 0.45, -1.2])
    builder = DiagramBuilder()
    robot = add_multibody_robot(builder, MODEL, ContactConfig(), q0=q0)
    source = builder.AddSystem(ConstantVectorSource(MODEL.D_star(q0)))
    builder.Connect(source.get_output_port(), robot.GetInputPort("control"))
    simulator = Simulator(builder.Build())
    simulator.AdvanceTo(0.05)
    context = robot.GetMyMutableContextFromRoot(simulator.get_mutable_context())
    plant = robot.plant
    plant_context = robot.GetMutableSubsystemContext(plant, context)
    base = robot.adapter.base_joint
    base.set_angles(plant_context, [0.08, -0.05, 2.0])
    base.set_angular_velocity(plant_context, [0.3, -0.2, 0.7])
    base.set_translational_velocity(plant_context, [0.2, -0.1, 0.05])
    v = plant.GetVelocities(plant_context)
    joints = [plant.GetJointByName(n) for n in [*MODEL.config.wheel_joints,
                                                *MODEL.config.arm_joints]]
    for joint, rate in zip(joints, [1.0, -2.0, 0.5, 0.3, -0.4]):
        v[joint.velocity_start()] = rate
    plant.SetVelocities(plant_context, v)
    out = {n: robot.GetOutputPort(n).Eval(context)
           for n in ("state", "ee_position", "ee_velocity", "tipping", "slip")}

    X_WB = plant.EvalBodyPoseInWorld(plant_context, robot.adapter.base)
    R_WB = X_WB.rotation().matrix()
    x = plant.GetPositionsAndVelocities(plant_context)
    nq = plant.num_positions()
    state = [*(X_WB.translation() + MODEL.wheel_radius * R_WB[:, 2])[:2],
             x[base.position_start() + 2], *[x[j.position_start()] for j in joints],
             *[x[nq + j.velocity_start()] for j in joints]]
    np.testing.assert_allclose(out["state"], state, atol=1e-12)
    ee = plant.GetFrameByName(MODEL.config.end_effector_frame)
    np.testing.assert_allclose(out["ee_position"],
                               ee.CalcPoseInWorld(plant_context).translation(), atol=1e-12)
    np.testing.assert_allclose(out["ee_velocity"],
                               ee.CalcSpatialVelocityInWorld(plant_context).translational(),
                               atol=1e-12)
    wheels = [j.child_body() for j in joints[:2]]
    lift = max(plant.EvalBodyPoseInWorld(plant_context, w).translation()[2] for w in wheels)
    np.testing.assert_allclose(out["tipping"], [0.08, -0.05, lift - MODEL.wheel_radius],
                               atol=1e-12)

    # level, as settled: the contact results (of the step from this state) touch each wheel
    base.set_angles(plant_context, [0.0, 0.0, 2.0])
    out["slip"] = robot.GetOutputPort("slip").Eval(context)
    results = plant.get_contact_results_output_port().Eval(plant_context)
    infos = [results.point_pair_contact_info(i)
             for i in range(results.num_point_pair_contacts())]
    slip, e_z = [], np.array([0.0, 0.0, 1.0])
    for joint, wheel in zip(joints, wheels):
        points = [i.contact_point() for i in infos
                  if wheel.index() in (i.bodyA_index(), i.bodyB_index())]
        assert len(points) == 1
        X_WW = plant.EvalBodyPoseInWorld(plant_context, wheel)
        V_WW = plant.EvalBodySpatialVelocityInWorld(plant_context, wheel)
        v_C = V_WW.Shift(points[0] - X_WW.translation()).translational()
        forward = np.cross(X_WW.rotation().matrix() @ joint.revolute_axis(), e_z)
        forward /= np.linalg.norm(forward)
        slip += [v_C @ forward, v_C @ np.cross(e_z, forward)]
    np.testing.assert_allclose(out["slip"], slip, atol=1e-12)

    # 5 cm above the floor there are no contact results: slip at the bottom of each tyre
    fresh = robot.GetMyMutableContextFromRoot(simulator.get_system().CreateDefaultContext())
    robot.set_state(fresh, q0, [1.0, -0.5, 0.2, 0.1, 0.3])
    plant_context = robot.GetMutableSubsystemContext(plant, fresh)
    base.set_angles(plant_context, [0.05, -0.03, 0.4])
    base.SetTranslation(plant_context, [q0[0], q0[1], 0.05])
    assert plant.get_contact_results_output_port().Eval(
        plant_context).num_point_pair_contacts() == 0
    slip = []
    for joint, wheel in zip(joints, wheels):
        X_WW = plant.EvalBodyPoseInWorld(plant_context, wheel)
        V_WW = plant.EvalBodySpatialVelocityInWorld(plant_context, wheel)
        a = X_WW.rotation().matrix() @ joint.revolute_axis()
        down = (e_z @ a) * a - e_z
        v_C = V_WW.Shift(MODEL.wheel_radius * down / np.linalg.norm(down)).translational()
        forward = np.cross(a, e_z)
        forward /= np.linalg.norm(forward)
        slip += [v_C @ forward, v_C @ np.cross(e_z, forward)]
    np.testing.assert_allclose(robot.GetOutputPort("slip").Eval(fresh), slip, atol=1e-12)


def test_disturbance_is_a_generalized_force_on_the_joints():
    """The disturbance port adds forces in the package's z coordinates: the static
    gravity force on q2 (from the reduced model) given as a disturbance instead of a
    control holds the arm as well, and without it the arm falls."""
    from pydrake.systems.primitives import ConstantVectorSource

    q0 = np.array([0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.5, -math.pi / 2])
    hold = MODEL.D_star(q0)

    def q2_after(control, disturbance):
        builder = DiagramBuilder()
        robot = add_multibody_robot(builder, MODEL, ContactConfig(), q0=q0)
        for port, value in (("control", control), ("disturbance", disturbance)):
            if value is not None:
                source = builder.AddSystem(ConstantVectorSource(value))
                builder.Connect(source.get_output_port(), robot.GetInputPort(port))
        simulator = Simulator(builder.Build())
        simulator.AdvanceTo(0.3)
        context = robot.GetMyContextFromRoot(simulator.get_context())
        return robot.GetOutputPort("state").Eval(context)[6]

    zero = np.zeros(5)
    held_by_control = q2_after(hold, None)
    held_by_disturbance = q2_after(zero, hold)
    fallen = q2_after(zero, None)
    assert abs(held_by_control - 0.5) < 5e-3
    np.testing.assert_allclose(held_by_disturbance, held_by_control, atol=1e-9)
    assert fallen < 0.5 - 0.3  # about g t^2 / 2 = 0.44 m down


# ------------------------------------------------------------ implicit velocity feedback
def _contact_loop(scenario, t):
    """The scenario's loop advanced to ``t``: (robot, its context, the controller's
    context, the plant's context)."""
    from pathfollow_drake import build_diagram

    diagram = build_diagram(scenario)
    robot = diagram.GetSubsystemByName("plant")
    controller = diagram.GetSubsystemByName("path_following_controller")
    simulator = Simulator(diagram)
    context = simulator.get_mutable_context()
    robot.set_state(robot.GetMyMutableContextFromRoot(context), scenario.q0, scenario.z0)
    simulator.AdvanceTo(t)
    robot_context = robot.GetMyContextFromRoot(context)
    return (robot, robot_context, controller.GetMyContextFromRoot(context),
            robot.GetSubsystemContext(robot.plant, robot_context), controller, simulator)


def _with_plant(scenario, **changes):
    return dataclasses.replace(scenario, plant=dataclasses.replace(scenario.plant, **changes))


def test_explicit_loop_is_the_law_on_the_actuation_input():
    """``implicit_feedback: false``: no actuator has a gain, and 0.2 s into
    ``paper-contact`` the plant's actuation input is exactly (bit for bit) the
    controller's ``tau`` mapped onto the actuators."""
    scenario = _with_plant(load_scenario("paper-contact"), implicit_feedback=False)
    robot, _, ctrl_context, plant_context, controller, _ = _contact_loop(scenario, 0.2)
    plant = robot.plant
    assert robot.feedback_gains is None and not robot.HasInputPort("z_ref")
    assert not any(plant.get_joint_actuator(i).has_controller()
                   for i in plant.GetJointActuatorIndices())
    tau = controller.GetOutputPort("control").Eval(ctrl_context)
    u = plant.get_actuation_input_port().Eval(plant_context)
    assert np.array_equal(u, robot.adapter.actuation_matrix @ tau)


def test_implicit_feedback_total_is_the_law():
    """Implicit feedback (the default): 0.2 s into ``paper-contact`` (z far from z_ref
    after the start), read at one context, the actuators' PD part from the plant's own
    gains, desired-state input and velocities, ``d (v_d - v)``, plus the feed-forward on
    the actuation input equals the explicit law's ``tau`` (the controller's output) to
    1e-9 in the package's coordinates; the plant's net actuation is the same sum at the
    velocity after the step (SAP's implicit feedback), to 1e-9 too."""
    scenario = load_scenario("paper-contact")
    robot, robot_context, ctrl_context, plant_context, controller, simulator = \
        _contact_loop(scenario, 0.2)
    plant, A = robot.plant, robot.adapter.actuation_matrix
    np.testing.assert_array_equal(robot.feedback_gains, scenario.gains.Kd)  # diag Kd
    d, vd, v = np.zeros(A.shape[0]), np.zeros(A.shape[0]), np.zeros(A.shape[0])
    velocities = plant.GetVelocities(plant_context)
    instance = plant.get_joint_actuator(plant.GetJointActuatorIndices()[0]).model_instance()
    xd = plant.get_desired_state_input_port(instance).Eval(plant_context)
    actuators = plant.GetJointActuatorIndices(instance)
    assert len(actuators) == A.shape[0]
    for row, index in enumerate(actuators):
        actuator = plant.get_joint_actuator(index)
        k = actuator.input_start()
        assert actuator.get_controller_gains().p == 0.0
        d[k] = actuator.get_controller_gains().d
        vd[k] = xd[len(actuators) + row]
        v[k] = velocities[actuator.joint().velocity_start()]
    u_ff = plant.get_actuation_input_port().Eval(plant_context)
    tau = controller.GetOutputPort("control").Eval(ctrl_context).copy()
    z_ref = controller.GetOutputPort("z_ref").Eval(ctrl_context)
    z = robot.GetOutputPort("state").Eval(robot_context)[MODEL.nq:]
    assert np.abs(z_ref - z).max() > 1e-3  # the feedback is at work
    np.testing.assert_allclose(A.T @ (u_ff + d * (vd - v)), tau, rtol=0, atol=1e-9)
    net = plant.get_net_actuation_output_port().Eval(plant_context).copy()
    t = simulator.get_context().get_time()
    simulator.AdvanceTo(t + scenario.plant.time_step)  # the plant's one step from here
    v_next = np.zeros(A.shape[0])
    velocities = plant.GetVelocities(plant_context)
    for index in actuators:
        actuator = plant.get_joint_actuator(index)
        v_next[actuator.input_start()] = velocities[actuator.joint().velocity_start()]
    np.testing.assert_allclose(net, u_ff + d * (vd - v_next), rtol=0, atol=1e-9)
    assert np.abs(d * (v_next - v)).max() > 1e-6  # implicit and explicit differ here


def test_effort_limits_bound_the_net_actuation():
    """``paper-contact`` with wheel effort limits of 10 N m (the start asks 24 N m):
    the feed-forward reaches the plant unclipped, and the net actuation Drake applies
    (``Result.tau``, the plant's net actuation port) stays within the limits and
    reaches them."""
    from pathfollow_drake.robot.limits import JointLimitOverride, LimitsConfig

    wheels = MODEL.config.wheel_joints
    limits = LimitsConfig(joints=[JointLimitOverride(joint=j, effort=10.0) for j in wheels])
    scenario = dataclasses.replace(load_scenario("paper-contact"), limits=limits)
    effort = np.array([10.0, 10.0, np.inf, np.inf, np.inf])
    result = simulate(scenario, duration=0.1)
    assert np.all(np.abs(result.tau) <= effort * (1 + 1e-12))
    assert np.any(np.abs(result.tau_command) > effort)  # the limits bind
    assert np.isclose(np.abs(result.tau[:, :2]).max(), 10.0, rtol=1e-9)
    # 15 ms in, the law asks more than the limit of both wheels; feed-forward plus
    # D (z_ref - z) is that unclipped law, and Drake clamps the total
    robot, robot_context, ctrl_context, plant_context, controller, _ = \
        _contact_loop(scenario, 0.015)
    A = robot.adapter.actuation_matrix
    u_ff = A.T @ robot.plant.get_actuation_input_port().Eval(plant_context)
    net = A.T @ robot.plant.get_net_actuation_output_port().Eval(plant_context)
    tau = controller.GetOutputPort("control").Eval(ctrl_context)
    z_ref = controller.GetOutputPort("z_ref").Eval(ctrl_context)
    z = robot.GetOutputPort("state").Eval(robot_context)[MODEL.nq:]
    assert np.abs(tau[:2]).min() > 12.0
    np.testing.assert_allclose(u_ff + robot.feedback_gains * (z_ref - z), tau, atol=1e-9)
    assert np.all(np.abs(net) <= effort * (1 + 1e-12))
    np.testing.assert_allclose(np.abs(net[:2]), 10.0, rtol=1e-9)
    np.testing.assert_array_equal(robot.GetOutputPort("actuation").Eval(robot_context), net)


def test_stiff_wheel_gain_is_stable_with_implicit_feedback():
    """Wheel damping 100 times the explicit loop's bound at 1 ms (Kd h / I_wheel = 200):
    refused on the explicit loop, and with implicit feedback 1 s of ``paper-contact``
    runs, its rates stay bounded and the path error falls below its start."""
    scenario = load_scenario("paper-contact")
    bound = 2.0 * wheel_spin_inertia(MODEL) / scenario.plant.time_step
    gains = dataclasses.replace(scenario.gains, Kd=[100 * bound] * 2 + [200.0] * 3)
    stiff = dataclasses.replace(scenario, gains=gains)
    with pytest.raises(ValueError, match="wheel loop unstable.*implicit_feedback is false"):
        simulate(_with_plant(stiff, implicit_feedback=False), duration=0.01)
    result = simulate(stiff, duration=1.0)
    assert np.all(np.isfinite(result.z)) and np.abs(result.z[:, :2]).max() < 20.0
    error = np.linalg.norm(result.e_xi, axis=1)
    assert error[-1] < 0.5 * error[0]

