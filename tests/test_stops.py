"""End stops of the plants and the reachability of a path before a run."""

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource

from pathfollow_drake import MobileManipulatorModel, StraightLine, load_scenario
from pathfollow_drake.plants import JointStops, KinematicPlant, MobileManipulatorPlant
from pathfollow_drake.robot.limits import JointLimitOverride, LimitsConfig, resolve_limits
from pathfollow_drake.run.reachability import check_path, height_range
from pathfollow_drake.run.simulation import _build

MODEL = MobileManipulatorModel()
Q0 = np.array([0.5, 0.0, 0.0, 0.0, 0.0, np.pi / 4, 0.7, -np.pi / 2])
UPPER = 0.8  # q2's upper stop, m
G = 9.81


def lift_limits():
    config = LimitsConfig(joints=[JointLimitOverride("q2", lower=0.0, upper=UPPER)])
    return resolve_limits(MODEL, config)


def run(plant, port, value, duration):
    builder = DiagramBuilder()
    builder.AddSystem(plant)
    source = builder.AddSystem(ConstantVectorSource(value))
    builder.Connect(source.get_output_port(), plant.GetInputPort(port))
    simulator = Simulator(builder.Build())
    context = simulator.get_mutable_context()
    simulator.get_mutable_integrator().set_fixed_step_mode(True)
    simulator.get_mutable_integrator().set_maximum_step_size(1e-3)
    q2 = []
    for t in np.arange(1e-3, duration + 1e-9, 1e-3):
        simulator.AdvanceTo(t)
        q2.append(plant.GetOutputPort("state").Eval(
            plant.GetMyContextFromRoot(context))[6])
    return np.array(q2)


def test_dynamic_plant_holds_a_lift_pushed_into_its_stop():
    """A constant 800 N up on q2 (links 2 and 3 weigh 40 kg): the lift rises into its
    upper stop and rests there, pressed in by the net force over the stop's stiffness
    (the static closed form), never more than 1 mm past it."""
    stops = JointStops.from_limits(MODEL, lift_limits(), 1e-3, q0=Q0)
    m = 1.0 / np.linalg.inv(MODEL.Q_star(Q0))[3, 3]
    np.testing.assert_allclose(m, 40.0, rtol=1e-9)  # q2 carries links 2 and 3
    np.testing.assert_allclose(stops.stiffness[3], m * 500.0**2, rtol=1e-12)  # w = 0.5 / h
    tau = np.array([0.0, 0.0, 0.0, 800.0, 0.0])
    q2 = run(MobileManipulatorPlant(MODEL, q0=Q0, stops=stops), "control", tau, 1.5)
    assert q2.max() > UPPER  # it reached the stop
    assert q2.max() <= UPPER + 1e-3
    net = 800.0 - 40.0 * G  # what presses the lift into the stop (q3 = -pi/2: no torque)
    np.testing.assert_allclose(q2[-1], UPPER + net / stops.stiffness[3], rtol=0, atol=1e-9)
    free = run(MobileManipulatorPlant(MODEL, q0=Q0), "control", tau, 1.5)
    assert free[-1] > UPPER + 1.0  # without stops the lift runs on


def test_kinematic_plant_never_passes_a_stop():
    stops = JointStops.from_limits(MODEL, lift_limits(), 1e-3, q0=Q0)
    z = np.array([0.0, 0.0, 0.0, 0.5, 0.0])  # q2 up at 0.5 m/s
    q2 = run(KinematicPlant(MODEL, q0=Q0, stops=stops), "z", z, 0.5)
    assert q2.max() <= UPPER + 1e-9
    assert q2[-1] == pytest.approx(UPPER, abs=1e-9)
    np.testing.assert_allclose(q2[:150], 0.7 + 0.5 * np.arange(1, 151) * 1e-3, atol=1e-12)


def test_contact_plant_keeps_a_stop_as_drake_joint_limit():
    """The scenario's q2 stop is a Drake joint limit on the contact plant: the lift,
    pushed up by a constant 800 N, stays within 1 mm of it."""
    scenario = load_scenario("paper-contact")
    scenario.limits = LimitsConfig(joints=[JointLimitOverride("q2", lower=0.0, upper=0.55)])
    built = _build(scenario)
    robot = built.plant
    joint = robot.plant.GetJointByName("q2")
    assert joint.position_upper_limits()[0] == 0.55
    builder = DiagramBuilder()
    from pathfollow_drake.plants import ContactPlantConfig, add_multibody_robot
    plant = add_multibody_robot(builder, MODEL, ContactPlantConfig(), q0=scenario.q0,
                                position_limits=(built.limits.lower, built.limits.upper))
    source = builder.AddSystem(ConstantVectorSource([0.0, 0.0, 0.0, 800.0, 0.0]))
    builder.Connect(source.get_output_port(), plant.GetInputPort("control"))
    simulator = Simulator(builder.Build())
    context = simulator.get_mutable_context()
    plant.set_state(plant.GetMyMutableContextFromRoot(context), scenario.q0)
    heights = []
    for t in np.arange(0.01, 1.0, 0.01):
        simulator.AdvanceTo(t)
        heights.append(plant.GetOutputPort("state").Eval(
            plant.GetMyContextFromRoot(context))[6])
    assert max(heights) > 0.55 - 1e-3  # it reached the stop
    assert max(heights) <= 0.55 + 1e-3


def test_height_range_of_the_package_robot_is_the_closed_form():
    """z = h + q2 + l3 sin q3 (SPEC section 2): with q2 in [0, 0.8] and q3 free the
    end-effector reaches heights h - l3 to h + 0.8 + l3."""
    limits = lift_limits()
    heights = height_range(MODEL, limits.lower, limits.upper)
    np.testing.assert_allclose([heights.low, heights.high], [0.15 - 0.2, 0.15 + 0.8 + 0.2],
                               atol=1e-9)
    open_ = height_range(MODEL, *MODEL.position_limits)  # no stops: the lift is unbounded
    assert open_.low == -np.inf and open_.high == np.inf


def test_reachability_names_the_first_unreachable_point_and_the_stop():
    limits = lift_limits()
    high = StraightLine([1.0, 0.1, 3.0], [1.0, 1.0, 0.05])
    report = check_path(MODEL, high, limits.lower, limits.upper, (0.0, 1.0))
    assert report.first_unreachable_s == 0.0 and report.joint == "q2"
    # the lift needs the height above its reach: 3 - (h + l3) at q3 = pi/2
    np.testing.assert_allclose(report.needed, 3.0 - 0.15 - 0.2, atol=1e-6)
    assert "\n" not in report.message
    assert report.message.startswith("path unreachable from s = 0.00 m (point [1.000, 0.100, "
                                     "3.000])")
    assert "needs q2 = 2.650 m, upper stop 0.800 m" in report.message
    # a line climbing out of reach half way: refused at the right arc length (within the
    # sampling spacing) and accepted up to there
    climb = StraightLine([1.0, 0.1, 0.5], [1.0, 0.0, 1.0])
    s_out = (1.15 - 0.5) * np.sqrt(2.0)  # where it passes the highest reachable height
    report = check_path(MODEL, climb, limits.lower, limits.upper, (0.0, 2.0), spacing=0.01)
    assert s_out <= report.first_unreachable_s <= s_out + 0.01
    inside = check_path(MODEL, climb, limits.lower, limits.upper, (0.0, s_out - 0.01))
    assert inside.reachable and inside.samples >= 90
