"""gains: {auto: true}: gains sized from the robot's Q*(q0), the plant kind and the step."""

import dataclasses
import warnings
from pathlib import Path

import numpy as np
import pytest
from pydrake.common.yaml import yaml_load_typed
from pydrake.systems.analysis import SimulatorConfig

from pathfollow_drake import MobileManipulatorModel, load_scenario, simulate
from pathfollow_drake.plants import ContactPlantConfig, DynamicPlantConfig, KinematicPlantConfig
from pathfollow_drake.plants.contact import check_wheel_loop, wheel_spin_inertia
from pathfollow_drake.robot import ModelFileWarning
from pathfollow_drake.run.auto_gains import (
    DEFAULT_BANDWIDTH,
    INTEGRATOR_MARGIN,
    WHEEL_MARGIN,
    auto_gains,
    gains_line,
    resolve_gains,
)
from pathfollow_drake.run.monitor import EXPLICIT_STABILITY, StepStability
from pathfollow_drake.scenario import GainsConfig

DATA = Path(__file__).parent / "data"
FETCH_CASTERS = [[0.2, 0.0, 0.03, 0.0], [-0.2, 0.0, 0.03, 0.003]]


def _scenario(name, **fields):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ModelFileWarning)
        scenario = load_scenario(str(DATA / name) if name.endswith(".yaml") else name)
        model = MobileManipulatorModel(scenario.model_file or None, config=scenario.robot)
    return dataclasses.replace(scenario, gains=GainsConfig(auto=True), **fields), model


def _on_contact(scenario, casters=()):
    return dataclasses.replace(
        scenario, plant=ContactPlantConfig(casters=[list(c) for c in casters]),
        controller=dataclasses.replace(scenario.controller, sample_rate=1000.0, hold=False),
        simulator=SimulatorConfig(integration_scheme="explicit_euler", max_step_size=0.001,
                                  use_error_control=False))


def test_dynamic_plant_gains_within_the_step_bound():
    """Kd_i = bandwidth Q*_ii(q0), K = Kd / 20, Kk = Lambda = bandwidth / 6; where the
    explicit scheme's bound binds (explicit Euler at 20 ms, bandwidth 100 rad/s) every
    Kd_i is scaled so that lambda_max(Q*^-1 Kd) h = 0.5 b exactly, and ten times those
    gains are unstable at that step (StepStability)."""
    scenario, model = _scenario("vendor_telescoping_arm.yaml")
    Q = model.Q_star(np.asarray(scenario.q0, dtype=float))
    gains = auto_gains(scenario, model)
    np.testing.assert_allclose(gains.Kd, DEFAULT_BANDWIDTH * np.diag(Q), rtol=1e-5)
    np.testing.assert_allclose(gains.K, np.asarray(gains.Kd) / 20, rtol=1e-5)
    np.testing.assert_allclose(gains.Kk, DEFAULT_BANDWIDTH / 6, rtol=1e-5)
    np.testing.assert_allclose(gains.Lambda, DEFAULT_BANDWIDTH / 6, rtol=1e-5)
    assert gains.auto is False

    coarse = dataclasses.replace(
        scenario, gains=GainsConfig(auto=True, bandwidth=100.0),
        simulator=SimulatorConfig(integration_scheme="explicit_euler", max_step_size=0.02,
                                  use_error_control=False))
    gains = auto_gains(coarse, model)
    stiffest = np.max(np.linalg.eigvals(np.linalg.solve(Q, np.diag(gains.Kd))).real)
    bound = EXPLICIT_STABILITY["explicit_euler"]
    assert stiffest * 0.02 == pytest.approx(INTEGRATOR_MARGIN * bound, rel=1e-5)
    kinds = DynamicPlantConfig()
    rate, what = kinds.stiffest_rate(dataclasses.replace(coarse, gains=gains), model)
    assert not StepStability("explicit_euler", 0.02, rate, what).unstable
    tenfold = dataclasses.replace(gains, Kd=[10 * k for k in gains.Kd])
    rate, what = kinds.stiffest_rate(dataclasses.replace(coarse, gains=tenfold), model)
    assert StepStability("explicit_euler", 0.02, rate, what).unstable


def test_contact_plant_wheel_gains_within_the_wheel_loop_bound():
    """On the contact plant's explicit loop at 1 ms the light wheels (I_wheel =
    5.1e-5 kg m^2) bound Kd_wheel: Kd h / I_wheel = 0.75 * 2 (check_wheel_loop accepts
    it), ten times that is refused; the arm keeps bandwidth Q*_ii.  With the velocity
    feedback implicit in the actuators (the default) no step bounds them: every joint
    gets bandwidth Q*_ii, the wheels far beyond the explicit bound."""
    scenario, model = _scenario("vendor_telescoping_arm.yaml")
    implicit = _on_contact(scenario)
    Q = model.Q_star(np.asarray(scenario.q0, dtype=float))
    free = auto_gains(implicit, model)
    np.testing.assert_allclose(free.Kd, DEFAULT_BANDWIDTH * np.diag(Q), rtol=1e-5)
    assert np.min(free.Kd[:2]) * 1e-3 / wheel_spin_inertia(model) > 10 * WHEEL_MARGIN * 2.0
    contact = dataclasses.replace(implicit, plant=dataclasses.replace(
        implicit.plant, implicit_feedback=False))
    gains = auto_gains(contact, model)
    a = np.asarray(gains.Kd[:2]) * 1e-3 / wheel_spin_inertia(model)
    np.testing.assert_allclose(a, WHEEL_MARGIN * 2.0, rtol=1e-5)
    assert check_wheel_loop(model, gains.Kd, 1e-3) == pytest.approx(1.5, rel=1e-5)
    np.testing.assert_allclose(gains.Kd[2:], DEFAULT_BANDWIDTH * np.diag(Q)[2:], rtol=1e-5)
    with pytest.raises(ValueError, match="wheel loop unstable"):
        check_wheel_loop(model, [10 * k for k in gains.Kd], 1e-3)
    # held and one step late the bound halves
    held = dataclasses.replace(contact, controller=dataclasses.replace(
        contact.controller, sample_rate=500.0, hold=True))
    a = np.asarray(auto_gains(held, model).Kd[:2]) * 2e-3 / wheel_spin_inertia(model)
    np.testing.assert_allclose(a, WHEEL_MARGIN * 1.0, rtol=1e-5)


def test_kinematic_plant_and_explicit_gains():
    """A gain given with auto is kept, the rest computed; on the kinematic plant Kk is
    within the scheme's bound (explicit Euler at 0.5 s: Kk h = 0.5 * 2, below bandwidth / 6); the
    one line
    of YAML reads back as the same gains."""
    scenario, model = _scenario("vendor_telescoping_arm.yaml")
    given = dataclasses.replace(scenario, gains=GainsConfig(
        auto=True, Kd=[1.0] * model.nz), plant=KinematicPlantConfig(),
        simulator=SimulatorConfig(integration_scheme="explicit_euler", max_step_size=0.5,
                                  use_error_control=False))
    gains = resolve_gains(given, model).gains
    assert gains.Kd == [1.0] * model.nz
    np.testing.assert_allclose(gains.Kk, INTEGRATOR_MARGIN * 2.0 / 0.5, rtol=1e-5)
    line = gains_line(gains)
    assert "\n" not in line and line.startswith("gains: {")
    back = yaml_load_typed(schema=GainsConfig, data=line[len("gains: "):])
    for name in ("Kk", "Kd", "K", "Lambda"):
        np.testing.assert_allclose(getattr(back, name), getattr(gains, name), rtol=1e-5)
    assert resolve_gains(scenario, model) is not scenario
    plain = dataclasses.replace(scenario, gains=GainsConfig())
    assert resolve_gains(plain, model) is plain


@pytest.mark.slow
@pytest.mark.parametrize("name, plant, casters", [
    ("vendor_telescoping_arm.yaml", "dynamic", ()),
    ("vendor_telescoping_arm.yaml", "contact", ()),
    ("vendor_mobile_manipulator.yaml", "contact", FETCH_CASTERS),
    ("paper-ideal", "contact", ()),
])
def test_auto_gains_converge(name, plant, casters):
    """No gain given by hand: the path error below 5 mm after 1 s (1.5 s runs), every
    joint within the file's position limits."""
    scenario, model = _scenario(name)
    if plant == "contact":
        scenario = _on_contact(scenario, casters)
    scenario = resolve_gains(scenario, model)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ModelFileWarning)
        result = simulate(scenario, duration=1.5)
    after = result.t >= 1.0
    assert np.linalg.norm(result.e_xi[after], axis=1).max() < 5e-3
    lower, upper = model.position_limits
    assert np.all(result.q >= lower - 1e-6) and np.all(result.q <= upper + 1e-6)


def test_a_run_with_auto_gains_uses_and_reports_them():
    """``gains: {auto: true}`` in a scenario: the run's controller has the computed gains
    and summary.json has them as one pasteable line."""
    from pathfollow_drake import load_scenario, simulate
    from pathfollow_drake.run.simulation import _build, _models

    scenario = load_scenario("paper-ideal")
    scenario.gains.auto = True
    model, _ = _models(scenario)
    expected = resolve_gains(scenario, model).gains
    built = _build(scenario)
    smc = built.controller.controller
    Kd = smc.get_gain(smc.GetMyContextFromRoot(built.diagram.CreateDefaultContext()), "Kd")
    np.testing.assert_allclose(np.diag(Kd), np.broadcast_to(expected.Kd, (5,)), rtol=1e-12)
    result = simulate(scenario, duration=0.05)
    assert result.summary["gains"] == gains_line(expected)
    assert "\n" not in result.summary["gains"]


VENDOR_RUNS = [(robot, path, plant)
               for robot in ("vendor_mobile_manipulator", "vendor_telescoping_arm")
               for path in ("", "_helix")
               for plant in ("kinematic", "dynamic", "contact")]


@pytest.mark.slow
@pytest.mark.parametrize("robot, path, plant", VENDOR_RUNS)
def test_both_vendor_robots_follow_a_line_and_a_helix_on_every_plant(robot, path, plant):
    """Each vendor-style robot, its file loaded without edit, on its line and its helix,
    on the kinematic, dynamic and contact plants with the computed gains: the path error
    below 5 mm after the first second, every stop kept within 1 mm and every rate
    within 1 % of its limit (2 % on the contact plant, whose wheels slip and shake the
    base), the applied efforts within their limits exactly."""
    scenario, model = _scenario(f"{robot}{path}.yaml")
    if plant == "contact":
        scenario = _on_contact(scenario, FETCH_CASTERS if robot.startswith("vendor_mobile")
                               else ())
    elif plant == "kinematic":
        scenario = dataclasses.replace(scenario, plant=KinematicPlantConfig())
    else:
        scenario = dataclasses.replace(scenario, plant=DynamicPlantConfig())
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        result = simulate(scenario, duration=1.6)
    after = result.t >= 1.0
    assert np.linalg.norm(result.e_xi[after], axis=1).max() < 5e-3
    lim = result.limits
    assert np.all(result.q >= lim.lower - 1e-3) and np.all(result.q <= lim.upper + 1e-3)
    assert np.all(np.abs(result.z) <= (1.02 if plant == "contact" else 1.01) * lim.velocity)
    assert np.all(np.abs(result.tau) <= lim.effort)
