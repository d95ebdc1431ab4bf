"""A run that cannot go on says why: unreachable paths before the run, stalls, blow-ups
of the state told apart from a rank loss of L, and what is physically meaningless."""

import warnings
from pathlib import Path

import numpy as np
import pytest

from pathfollow_drake import (
    DynamicPlantConfig,
    KinematicPlantConfig,
    MobileManipulatorModel,
    StraightLine,
    load_scenario,
    simulate,
)
from pathfollow_drake.common.errors import RunWarning
from pathfollow_drake.robot.limits import JointLimitOverride, LimitsConfig
from pathfollow_drake.run import SimulationStalled, SimulationStopped
from pathfollow_drake.run.monitor import StepStability
from pathfollow_drake.run.reachability import PathUnreachable

DATA = Path(__file__).parent / "data"


def unreachable(mode="refuse", plant=None):
    """The package's robot with plausible rate limits (those of paper-limited) and a
    lift stroke of 0 to 0.8 m, a straight line 3 m up; the exact model in the controller
    (with the paper's, which has no gravity, the lift sags onto its lower stop)."""
    scenario = load_scenario("paper-ideal")
    scenario.duration = 3.0
    scenario.plant = plant or KinematicPlantConfig()
    scenario.path.r0 = [1.0, 0.1, 3.0]
    scenario.limits = LimitsConfig(joints=[
        JointLimitOverride("wheel_right_joint", velocity=17.4),
        JointLimitOverride("wheel_left_joint", velocity=17.4),
        JointLimitOverride("q1", velocity=2.0),
        JointLimitOverride("q2", lower=0.0, upper=0.8, velocity=0.5),
        JointLimitOverride("q3", velocity=2.0)], reachability=mode)
    return scenario


def test_an_unreachable_path_is_refused_before_the_run_naming_the_stop():
    with pytest.raises(PathUnreachable) as err:
        simulate(unreachable())
    message = str(err.value)
    assert "\n" not in message
    assert message.startswith("path unreachable from s = ")
    assert "needs q2 = " in message and "upper stop 0.800 m" in message
    # the first sample is the start of the profile: s0, the projection of p(q0)
    assert err.value.report.first_unreachable_s == pytest.approx(
        err.value.report.s_range[0], abs=1e-12)
    off = unreachable("off")
    off.duration = 0.05
    assert simulate(off, duration=0.05).summary["reachability"]["checked"] is False


@pytest.mark.parametrize("plant, past", [(KinematicPlantConfig(), 1e-9),
                                         (DynamicPlantConfig(), 1e-3)])
def test_with_warn_the_run_stops_as_stalled_with_its_partial_result(plant, past):
    """The planner holds the lift at its stop (kinematic plant: exactly; dynamic: within
    1 mm), the progress stops, and after stall_time the run ends, naming why."""
    with pytest.warns(RunWarning, match="path unreachable"):
        with pytest.raises(SimulationStalled) as err:
            simulate(unreachable("warn", plant))
    message = str(err.value)
    assert "\n" not in message and "progress stalled at s = " in message
    assert "q2 at its upper stop 0.800" in message
    result = err.value.result
    assert result is not None and result.summary["stalled"] is True
    assert result.summary["reachability"]["reachable"] is False
    # stalled after stall_time (1 s) of no progress, long before the scenario's 3 s
    assert 1.0 <= result.t[-1] < 1.2
    assert result.q[:, 6].max() <= 0.8 + past
    assert result.q[:, 6].max() > 0.8 - 1e-3  # it went up to the stop
    assert np.linalg.norm(result.e_xi[-1]) > 1.5  # the line is 1.85 m above its reach


def test_a_step_too_long_for_the_wheel_loop_is_named_not_a_rank_loss():
    """paper at a fixed 5 ms (the log period, so not capped): RK2 is stable only while
    h eig(Q*^-1 Kd) < 2; the run stops naming the step and the bound."""
    scenario = load_scenario("paper")
    scenario.simulator.max_step_size = 5e-3
    with pytest.raises(SimulationStopped) as err:
        simulate(scenario, duration=1.0)
    message = str(err.value)
    assert "\n" not in message and "lost rank" not in message
    assert "the state blew up" in message
    assert "simulator.max_step_size = 5 ms" in message and "runge_kutta2" in message
    from pathfollow_drake.run.simulation import _build, _step_stability

    stability = _step_stability(scenario, _build(scenario))
    assert stability.unstable and 2.0 / stability.rate < 5e-3
    assert f"{2.0 / stability.rate * 1e3:.3g} ms" in message
    # the same step with a gain the step allows: the loop's own closed form
    fine = StepStability("runge_kutta2", 1e-3, stability.rate, "eig")
    assert not fine.unstable


def test_a_rank_loss_with_a_sound_state_is_still_called_one():
    """A threshold on sigma_min(L) above what L has: the state is finite and the step
    stable, so the stop is the rank of L, said as such."""
    scenario = load_scenario("paper-ideal")
    scenario.simulation.min_sigma_L = 1e3
    with pytest.raises(SimulationStopped) as err:
        simulate(scenario, duration=0.1)
    message = str(err.value)
    assert message.startswith("L lost rank (a kinematic singularity")
    assert "blew up" not in message and err.value.result is not None


def test_the_end_effector_below_the_floor_is_warned_once_and_counted():
    """The paper's own transient dips the end-effector below z = 0."""
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        result = simulate("paper", duration=1.0)
    below = [w for w in caught if issubclass(w.category, RunWarning)]
    assert len(below) == 1 and "below the floor" in str(below[0].message)
    count = int((result.p[:, 2] < 0).sum())
    assert count > 0 and result.summary["warnings"]["end_effector_below_floor"] == count


def test_joints_beyond_their_stops_without_enforcement_are_warned():
    """The vendor-style robot with its file's stops not enforced, its torso started 1 cm
    below its lower stop (0 m): one warning naming it, the samples counted."""
    scenario = load_scenario(str(DATA / "vendor_mobile_manipulator.yaml"))
    scenario.plant = KinematicPlantConfig()
    scenario.q0[5] = -0.01  # torso_lift_joint
    scenario.limits = LimitsConfig(enforce=False)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        result = simulate(scenario, duration=0.2)
    beyond = [w for w in caught if "beyond their stops" in str(w.message)]
    assert len(beyond) == 1 and "torso_lift_joint" in str(beyond[0].message)
    count = int((result.q[:, 5] < 0.0).sum())
    assert count > 0 and result.summary["warnings"]["beyond_stops"] >= count


def test_a_blow_up_inside_the_stable_step_names_the_start_not_the_step():
    """The paper's robot and gains with the line 70 m away: the loop blows up at once
    with a step well inside RK2's bound (1 ms against 2.09 ms), so the message says the
    step is not the cause and how far the end-effector starts from the path."""
    scenario = load_scenario("paper")
    scenario.path.r0 = [100.0, 0.0, 0.15]
    with pytest.raises(SimulationStopped) as err:
        simulate(scenario, duration=0.1)
    message = str(err.value)
    p0 = MobileManipulatorModel().ee_position(np.asarray(scenario.q0))
    line = StraightLine(scenario.path.r0, scenario.path.direction)
    distance = np.linalg.norm(p0 - line.frame(line.project(p0)).r)
    assert "not the fixed step simulator.max_step_size = 1 ms, well inside" in message
    assert f"the end-effector starts {distance:.3g} m from the path" in message
    assert "use a step below" not in message
