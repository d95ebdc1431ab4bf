"""Plant kinds as typed config parts, Drake's SimulatorConfig, the deprecated forms, and
the checks each config section makes of itself."""

import copy
import dataclasses
import pickle
import warnings

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator

from pathfollow_drake import load_scenario, simulate
from pathfollow_drake.plants import ContactPlantConfig, DynamicPlantConfig, KinematicPlantConfig
from pathfollow_drake.robot.limits import JointLimitOverride, LimitsConfig
from pathfollow_drake.run.simulation import _build, _configure_integrator
from pathfollow_drake.scenario import ScenarioDeprecationWarning

OLD_CONTACT = """
name: old-contact
nominal: {}
simulation: {plant: multibody, integrator: explicit_euler, fixed_step: 0.001}
contact: {time_step: 0.002, friction: 0.8, contact_model: point, discrete_solver: similar,
          casters: [[-0.2, 0.0, 0.03, 0.002]], max_tilt: 0.2}
"""
NEW_CONTACT = """
name: new-contact
nominal: {}
plant: !ContactPlantConfig
  plant_config: {time_step: 0.002, contact_model: point, discrete_contact_approximation: similar}
  friction: 0.8
  casters: [[-0.2, 0.0, 0.03, 0.002]]
  max_tilt: 0.2
simulator: {integration_scheme: explicit_euler, max_step_size: 0.001}
"""


def _fields(config):
    return {f.name: getattr(config, f.name) for f in type(config).__fields__}


def test_yaml_tags_choose_the_plant_kind(tmp_path):
    for tag, kind in (("DynamicPlantConfig", DynamicPlantConfig),
                      ("KinematicPlantConfig", KinematicPlantConfig),
                      ("ContactPlantConfig", ContactPlantConfig)):
        file = tmp_path / f"{tag}.yaml"
        file.write_text(f"plant: !{tag} {{}}\n")
        assert type(load_scenario(str(file)).plant) is kind
    assert type(load_scenario("paper").plant) is DynamicPlantConfig  # the default
    contact = load_scenario("paper-contact").plant
    assert contact.time_step == 1e-3 and contact.plant_config.discrete_contact_approximation == "sap"
    bad = tmp_path / "bad.yaml"
    bad.write_text("plant: !SomethingElse {}\n")
    with pytest.raises(ValueError, match="SomethingElse"):
        load_scenario(str(bad))


def test_old_form_loads_with_one_warning_naming_the_new_form(tmp_path):
    old, new = tmp_path / "old.yaml", tmp_path / "new.yaml"
    old.write_text(OLD_CONTACT)
    new.write_text(NEW_CONTACT)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        a = load_scenario(str(old))
    deprecations = [w for w in caught if issubclass(w.category, ScenarioDeprecationWarning)]
    assert len(deprecations) == 1
    message = str(deprecations[0].message)
    assert "\n" not in message
    for written in ("plant: !ContactPlantConfig", "simulator:", "discrete_contact_approximation"):
        assert written in message
    with warnings.catch_warnings():
        warnings.simplefilter("error", ScenarioDeprecationWarning)
        b = load_scenario(str(new))  # the new form warns of nothing
    assert type(a.plant) is ContactPlantConfig
    assert _fields(a.plant.plant_config) == _fields(b.plant.plant_config)
    assert dataclasses.replace(a.plant, plant_config=None) == \
        dataclasses.replace(b.plant, plant_config=None)
    assert _fields(a.simulator) == _fields(b.simulator)
    assert a.contact is None and a.simulation.plant is None and a.simulation.fixed_step is None


def test_old_integrator_fields_by_replace_give_the_same_run():
    """``dataclasses.replace`` on the deprecated fields keeps working: the run equals the
    run of the new form bit for bit."""
    base = load_scenario("paper-ideal")
    with pytest.warns(ScenarioDeprecationWarning, match="integration_scheme"):
        old = dataclasses.replace(base, simulation=dataclasses.replace(
            base.simulation, integrator="runge_kutta3", fixed_step=5e-4))
    new = copy.deepcopy(base)
    new.simulator.integration_scheme, new.simulator.max_step_size = "runge_kutta3", 5e-4
    assert _fields(old.simulator) == _fields(new.simulator)
    a, b = simulate(old, duration=0.05), simulate(new, duration=0.05)
    np.testing.assert_array_equal(a.q, b.q)
    np.testing.assert_array_equal(a.tau, b.tau)
    # error control: fixed_step 0 takes accuracy and max_step (old default 1e-2)
    with pytest.warns(ScenarioDeprecationWarning):
        ec = dataclasses.replace(base, simulation=dataclasses.replace(
            base.simulation, integrator="runge_kutta3", fixed_step=0.0, accuracy=1e-5))
    assert ec.simulator.use_error_control and ec.simulator.accuracy == 1e-5
    assert ec.simulator.max_step_size == 1e-2
    # a plant kind set on the old field by assignment is still read
    kin = load_scenario("paper-ideal")
    kin.simulation.plant = "kinematic"
    with pytest.warns(ScenarioDeprecationWarning, match="KinematicPlantConfig"):
        run = simulate(kin, duration=0.01)
    np.testing.assert_array_equal(run.tau, 0.0)  # no torques: the kinematic plant


def test_simulator_config_is_applied_as_drake_applies_it():
    scenario = load_scenario("paper-ideal")
    scenario.simulator.integration_scheme = "runge_kutta3"
    scenario.simulator.use_error_control = True
    scenario.simulator.accuracy = 1e-7
    scenario.simulator.max_step_size = 2e-3
    integrator = _configure_integrator(Simulator(_build(scenario).diagram), scenario.simulator)
    assert not integrator.get_fixed_step_mode()
    assert integrator.get_target_accuracy() == 1e-7
    assert integrator.get_maximum_step_size() == 2e-3
    scenario.simulator.integration_scheme = "runge_kutta2"  # no error estimate
    with pytest.raises(ValueError, match="no error estimate"):
        _configure_integrator(Simulator(_build(scenario).diagram), scenario.simulator)
    scenario.simulator.integration_scheme = "no_such_scheme"
    with pytest.raises(ValueError, match="unknown integrator 'no_such_scheme'"):
        _configure_integrator(Simulator(_build(scenario).diagram), scenario.simulator)


def test_a_scenario_with_drake_configs_pickles_for_dask_workers():
    scenario = load_scenario("paper-contact")
    copy_ = pickle.loads(pickle.dumps(scenario))
    assert _fields(copy_.plant.plant_config) == _fields(scenario.plant.plant_config)
    assert _fields(copy_.simulator) == _fields(scenario.simulator)


@pytest.mark.parametrize("field, value, message", [
    ("controller.sample_rate", float("nan"), "controller.sample_rate must be a finite number"),
    ("duration", float("inf"), "duration must be a finite number"),
    ("gains.Kd", [200.0, float("nan"), 200.0, 200.0, 200.0], r"gains.Kd\[1\] must be a finite"),
    ("desired.speed", float("nan"), "desired.speed must be a finite number"),
    ("path.r0", [1.0, float("inf"), 0.15], r"path.r0\[1\] must be a finite number"),
    ("simulator.max_step_size", float("nan"), "simulator.max_step_size must be a finite"),
    ("simulation.min_sigma_L", -1.0, "simulation.min_sigma_L must be >= 0"),
    ("name", "../elsewhere", "must be a name, not a path"),
    ("gains.Kd", ["1", ".", "0", "e", "7"],
     r"got '1.0e7' \(YAML reads a number like 1e7 or 1.0e7 as text: write 1.0e\+7\)"),
    ("simulator.max_step_size", 0.0, "simulator.max_step_size must be positive, got 0.0"),
])
def test_every_numeric_field_is_checked_where_it_is_defined(field, value, message):
    scenario = load_scenario("paper")
    section, _, name = field.rpartition(".")
    setattr(scenario if not section else getattr(scenario, section), name, value)
    with pytest.raises(ValueError, match=message) as err:
        _build(scenario)
    assert "\n" not in str(err.value)


def test_inf_means_no_limit_in_a_joint_override():
    scenario = load_scenario("paper-ideal")
    scenario.limits = LimitsConfig(joints=[JointLimitOverride("q2", effort=float("inf"))])
    _build(scenario)  # accepted: no limit


def test_a_fixed_step_longer_than_the_log_period_is_refused():
    scenario = load_scenario("paper-ideal")
    scenario.simulator.max_step_size = 5e-3
    simulate(scenario, duration=0.01, log_rate=200.0)  # equal to the log period: honoured
    with pytest.raises(ValueError, match=r"longer than the log period 0.0025 s.*"
                                         r"log at 200 Hz or less"):
        simulate(scenario, duration=0.01, log_rate=400.0)
    sampled = load_scenario("paper-ideal")
    sampled.controller.sample_rate = 2000.0
    with pytest.raises(ValueError, match="controller's sample period"):
        simulate(sampled, duration=0.01)


def test_contact_plant_applies_at_most_the_effort_limit():
    """q2 limited to 50 N on the contact plant: Drake's own net actuation of the lift joint
    never exceeds 50 N, while the controller asks for more (it holds ~430 N of links)."""
    scenario = load_scenario("paper-contact")
    scenario.limits = LimitsConfig(joints=[JointLimitOverride("q2", effort=50.0)])
    built = _build(scenario)
    simulator = Simulator(built.diagram)
    context = simulator.get_mutable_context()
    robot = built.plant
    robot.set_state(robot.GetMyMutableContextFromRoot(context), scenario.q0)
    _configure_integrator(simulator, scenario.simulator)
    plant = robot.plant
    plant_context = plant.GetMyContextFromRoot(context)
    lift = [plant.get_joint_actuator(i) for i in plant.GetJointActuatorIndices()
            if plant.get_joint_actuator(i).joint().name() == "q2"][0]
    v_q2 = lift.input_start()  # net actuation is in actuator order
    command = built.controller.GetOutputPort("control")
    applied, asked = [], []
    for t in np.arange(0.01, 0.2, 0.01):
        simulator.AdvanceTo(t)
        applied.append(plant.get_net_actuation_output_port().Eval(plant_context)[v_q2])
        asked.append(command.Eval(built.controller.GetMyContextFromRoot(context))[3])
    assert np.max(np.abs(asked)) > 100.0  # the law asks for more than the lift can give
    assert np.max(np.abs(applied)) <= 50.0 + 1e-9
    # and the run's Result reports what the actuators applied, not what was asked
    result = simulate(scenario, duration=0.1)
    assert np.max(np.abs(result.tau[:, 3])) <= 50.0 + 1e-9
    assert np.max(np.abs(result.tau_command[:, 3])) > 100.0
