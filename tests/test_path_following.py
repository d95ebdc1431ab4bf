"""PathFollowingController: its typed parts, the keyword form, and what each part builds."""

import numpy as np
import pytest

from pathfollow_drake import MobileManipulatorModel, StraightLine, desired_profile
from pathfollow_drake.systems import (
    ContinuousLaw,
    ControllerGains,
    PathFollowingController,
    ProjectionOptions,
    SampledIntegralLaw,
    VelocityCommand,
    ZeroOrderHoldLaw,
)

MODEL = MobileManipulatorModel()
LINE = StraightLine([1.0, 0.1, 0.45], [1.0, 0.5, 0.0])
Q = np.array([0.4, 0.1, 0.3, 0.0, 0.0, 0.6, 0.45, -1.0])
Z = np.array([0.1, -0.2, 0.3, 0.05, -0.1])


def outputs(diagram):
    return [diagram.get_output_port(i).get_name() for i in range(diagram.num_output_ports())]


def control_at(diagram, kinematic=False):
    """The diagram's first output (control, or z_ref for a velocity command) at Q, Z."""
    context = diagram.CreateDefaultContext()
    diagram.GetInputPort("state").FixValue(context, Q if kinematic else np.r_[Q, Z])
    diagram.GetInputPort("ee_position").FixValue(context, MODEL.ee_position(Q))
    diagram.GetInputPort("ee_velocity").FixValue(context, MODEL.J_star(Q) @ Z)
    return diagram.get_output_port(0).Eval(context).copy()


@pytest.mark.parametrize("keywords, parts", [
    (dict(), dict()),
    (dict(Kk=20.0, Kd=150.0, K=3.0, Lambda=0.5, boundary_layer=0.01),
     dict(gains=ControllerGains(Kk=20.0, Kd=150.0, K=3.0, Lambda=0.5, boundary_layer=0.01))),
    (dict(sample_period=0.01), dict(law=ZeroOrderHoldLaw(0.01))),
    (dict(sample_period=0.001, hold=False, path_sample_period=0.001, projection_gain=5.0),
     dict(law=SampledIntegralLaw(0.001), projection=ProjectionOptions(5.0, 0.001))),
    (dict(kinematic=True), dict(law=VelocityCommand())),
], ids=["defaults", "gains", "hold", "no_hold", "kinematic"])
def test_keyword_form_builds_the_typed_form(keywords, parts):
    """Each keyword of the keyword form lands in its typed part: the same systems with the
    same settings, the same outputs and the same control at a state."""
    s0 = LINE.project(MODEL.ee_position(Q))
    by_keywords = PathFollowingController(MODEL, LINE, s0, **keywords)
    by_parts = PathFollowingController(MODEL, LINE, s0, **parts)
    assert (by_keywords.gains, by_keywords.law, by_keywords.projection) == (
        by_parts.gains, by_parts.law, by_parts.projection)
    assert outputs(by_keywords) == outputs(by_parts)
    kinematic = isinstance(by_parts.law, VelocityCommand)
    assert ("control" in outputs(by_parts)) is not kinematic
    if kinematic:
        assert by_parts.controller is None
    else:
        assert type(by_parts.controller.mode) is type(by_parts.law)
        assert by_parts.controller.sample_period == getattr(by_parts.law, "period", None)
    assert by_parts.path_source.sample_period == by_parts.projection.sample_period
    assert by_parts.planner.projection_gain == by_parts.projection.gain
    np.testing.assert_array_equal(control_at(by_keywords, kinematic),
                                  control_at(by_parts, kinematic))


def test_gains_reach_the_systems():
    gains = ControllerGains(Kk=[10.0, 20.0, 30.0], Kd=120.0, K=2.0, Lambda=0.4,
                            boundary_layer=0.02)
    ctrl = PathFollowingController(MODEL, LINE, 0.0, gains=gains, law=ContinuousLaw(),
                                   desired=desired_profile(0.0, speed=0.05))
    np.testing.assert_array_equal(ctrl.planner.Kk, np.diag([10.0, 20.0, 30.0]))
    smc = ctrl.controller
    np.testing.assert_array_equal(smc.Kd, 120.0 * np.eye(5))
    np.testing.assert_array_equal(smc.K, 2.0 * np.eye(5))
    np.testing.assert_array_equal(smc.Lambda, 0.4 * np.eye(5))
    assert smc.boundary_layer == 0.02


def test_one_form_per_part_and_bad_arguments():
    with pytest.raises(ValueError, match="gains either as gains=ControllerGains"):
        PathFollowingController(MODEL, LINE, 0.0, gains=ControllerGains(), Kk=3.0)
    with pytest.raises(ValueError, match="law either as law="):
        PathFollowingController(MODEL, LINE, 0.0, law=ContinuousLaw(), sample_period=0.01)
    with pytest.raises(ValueError, match="projection=ProjectionOptions"):
        PathFollowingController(MODEL, LINE, 0.0, projection=ProjectionOptions(),
                                projection_gain=3.0)
    with pytest.raises(TypeError, match="unexpected keyword argument.*Kp"):
        PathFollowingController(MODEL, LINE, 0.0, Kp=3.0)
    with pytest.raises(ValueError, match="law must be a ContinuousLaw"):
        PathFollowingController(MODEL, LINE, 0.0, law="continuous")


def test_old_import_paths():
    import pathfollow_drake
    from pathfollow_drake.run import simulation

    assert simulation.PathFollowingController is PathFollowingController
    assert pathfollow_drake.PathFollowingController is PathFollowingController
