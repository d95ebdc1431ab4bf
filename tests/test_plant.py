"""MobileManipulatorPlant and KinematicPlant as Drake systems."""

import numpy as np
import pytest
from pydrake.systems.analysis import ResetIntegratorFromFlags, Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource, VectorLogSink

from pathfollow_drake.plants import KinematicPlant, MobileManipulatorPlant
from pathfollow_drake.robot import BodyOverride, MobileManipulatorModel

from derivation import ROBOT

G_ACC = 9.81


@pytest.fixture(scope="module")
def plant():
    return MobileManipulatorPlant()


def port_table(system):
    ins = [(system.get_input_port(i).get_name(), system.get_input_port(i).size())
           for i in range(system.num_input_ports())]
    outs = [(system.get_output_port(i).get_name(), system.get_output_port(i).size())
            for i in range(system.num_output_ports())]
    return ins, outs


def test_ports_and_state_size(plant):
    ins, outs = port_table(plant)
    assert ins == [("control", 5), ("disturbance", 5)]
    assert outs == [("state", 13), ("ee_position", 3), ("ee_velocity", 3), ("positions", 8),
                    ("actuation", 5)]
    assert plant.CreateDefaultContext().num_continuous_states() == 13
    ins, outs = port_table(KinematicPlant())
    assert ins == [("z", 5)]
    assert outs == [("state", 8), ("ee_position", 3), ("ee_velocity", 3), ("positions", 8)]


def test_derivatives_hand_values(plant):
    """q' from Eq. 3 by hand; z' for a state where q2 decouples (q3 = pi/2, z = 0)."""
    R, L = ROBOT["R"], ROBOT["L"]
    context = plant.CreateDefaultContext()
    phi = np.pi / 6
    q = np.array([0.3, -0.2, phi, 0.0, 0.0, 0.4, 0.5, np.pi / 2])
    plant.set_state(context, q, np.zeros(5))
    # gravity on q2 is (m2 + m3) g; 40 N more accelerates the 40 kg arm at 1 m/s^2.
    tau = np.array([0.0, 0.0, 0.0, (ROBOT["m2"] + ROBOT["m3"]) * G_ACC + 40.0, 0.0])
    plant.get_input_port(0).FixValue(context, tau)
    xdot = plant.EvalTimeDerivatives(context).CopyToVector()
    np.testing.assert_allclose(xdot, np.r_[np.zeros(8), 0, 0, 0, 1.0, 0], atol=1e-12)

    z = np.array([2.0, 1.0, 0.3, -0.1, 0.2])
    plant.set_state(context, q, z)
    qdot = plant.EvalTimeDerivatives(context).CopyToVector()[:8]
    expected = [R / 2 * 3 * np.cos(phi), R / 2 * 3 * np.sin(phi), R / (2 * L) * 1.0,
                2.0, 1.0, 0.3, -0.1, 0.2]
    np.testing.assert_allclose(qdot, expected, rtol=1e-14)


def test_disturbance_adds_to_control(plant):
    context = plant.CreateDefaultContext()
    q = np.array([0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.5, np.pi / 2])
    plant.set_state(context, q)
    tau = np.array([0.0, 0.0, 0.0, (ROBOT["m2"] + ROBOT["m3"]) * G_ACC, 0.0])
    plant.get_input_port(0).FixValue(context, tau)
    plant.GetInputPort("disturbance").FixValue(context, [0, 0, 0, -20.0, 0])
    zdot = plant.EvalTimeDerivatives(context).CopyToVector()[8:]
    assert zdot[3] == pytest.approx(-0.5, abs=1e-12)


def test_outputs(plant):
    model = plant.model
    context = plant.CreateDefaultContext()
    q = np.array([0.5, 0, 0, 0, 0, np.pi / 4, 0.5, -np.pi / 2])
    z = np.array([1.0, 0.5, 0.2, 0.1, -0.3])
    plant.set_state(context, q, z)
    np.testing.assert_array_equal(plant.GetOutputPort("state").Eval(context), np.r_[q, z])
    np.testing.assert_allclose(plant.GetOutputPort("ee_position").Eval(context),
                               model.ee_position(q), atol=0)
    # ee velocity equals a finite difference of p along q' = Gbar z
    h = 1e-6
    qd = model.Gbar(q) @ z
    fd = (model.ee_position(q + h * qd) - model.ee_position(q - h * qd)) / (2 * h)
    np.testing.assert_allclose(plant.GetOutputPort("ee_velocity").Eval(context), fd, atol=1e-9)
    positions = plant.GetOutputPort("positions").Eval(context)
    assert sorted(positions) == sorted(q)


def test_unforced_plant_conserves_energy():
    plant = MobileManipulatorPlant()
    builder = DiagramBuilder()
    builder.AddSystem(plant)
    zero = builder.AddSystem(ConstantVectorSource(np.zeros(5)))
    builder.Connect(zero.get_output_port(), plant.get_input_port(0))
    logger = builder.AddSystem(VectorLogSink(13))
    builder.Connect(plant.GetOutputPort("state"), logger.get_input_port())
    diagram = builder.Build()
    simulator = Simulator(diagram)
    integrator = ResetIntegratorFromFlags(simulator, "runge_kutta5", 0.01)
    integrator.set_target_accuracy(1e-10)
    context = simulator.get_mutable_context()
    q0 = np.array([0.5, 0.0, 0.3, 0.0, 0.0, np.pi / 4, 0.5, -np.pi / 3])
    z0 = np.array([4.0, -2.0, 1.5, 0.3, 2.0])
    plant.set_state(plant.GetMyContextFromRoot(context), q0, z0)
    simulator.AdvanceTo(10.0)
    log = logger.FindLog(context)
    model = plant.model
    x = log.data().T
    energies = np.array([model.energy(s[:8], s[8:]) for s in x])
    kinetic0 = model.kinetic_energy(q0, z0)
    assert kinetic0 > 1.0 and len(x) > 100
    assert np.max(np.abs(energies - energies[0])) / abs(energies[0]) < 1e-6
    # no lateral slip of the axle midpoint: -x' sin(phi) + y' cos(phi) = 0 along the motion
    plant_context = plant.GetMyContextFromRoot(context)
    worst = 0.0
    for s in x[:: max(1, len(x) // 200)]:
        plant_context.SetContinuousState(s)
        qdot = plant.EvalTimeDerivatives(plant_context).CopyToVector()[:8]
        worst = max(worst, abs(-qdot[0] * np.sin(s[2]) + qdot[1] * np.cos(s[2])))
    assert worst < 1e-12
    # and the heading really changed, so the check is not trivial
    assert np.ptp(x[:, 2]) > 0.5


def test_kinematic_plant_follows_velocity_input():
    plant = KinematicPlant()
    context = plant.CreateDefaultContext()
    q = np.zeros(8)
    plant.set_state(context, q)
    plant.get_input_port(0).FixValue(context, [1.0, 1.0, 0.0, 0.0, 0.0])
    qdot = plant.EvalTimeDerivatives(context).CopyToVector()
    np.testing.assert_allclose(qdot, [ROBOT["R"], 0, 0, 1, 1, 0, 0, 0], rtol=1e-14)


def test_plant_refuses_nominal_model_and_bad_state(plant):
    with pytest.raises(ValueError, match="without dropped terms"):
        MobileManipulatorPlant(MobileManipulatorModel(drop_gravity=True))
    # parameter overrides are a different (true) robot and are accepted
    MobileManipulatorPlant(MobileManipulatorModel(overrides=[BodyOverride("link3", mass=25.0)]))
    context = plant.CreateDefaultContext()
    with pytest.raises(ValueError, match="q of 8 and z of 5"):
        plant.set_state(context, np.zeros(7))
    with pytest.raises(ValueError, match="q must have 8"):
        KinematicPlant().set_state(context, np.zeros(9))
