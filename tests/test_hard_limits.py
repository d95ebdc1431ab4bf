"""Hard limits in the planner (Saturation in the Null Space) on the telescoping-arm test
robot: no joint passes a stop or a rate limit, the path is followed, and the same line
with the stops left to the joint-limit cost alone passes them."""

import warnings
from pathlib import Path

import numpy as np
import pytest

from pathfollow_drake import DynamicPlantConfig, KinematicPlantConfig, load_scenario, simulate
from pathfollow_drake.common.errors import RunWarning
from pathfollow_drake.robot.limits import JointLimitOverride

DATA = Path(__file__).parent / "data"
LINE = str(DATA / "telescoping_mm_line.yaml")
HELIX = str(DATA / "telescoping_mm_helix.yaml")


def run(name, plant, **limits):
    scenario = load_scenario(name)
    scenario.plant = plant
    for key, value in limits.items():
        setattr(scenario.limits, key, value)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RunWarning)
        return simulate(scenario)


def overshoot(r):
    """How far each coordinate went past its stops (m or rad; <= 0 inside)."""
    lim = r.limits
    return np.maximum(r.q - lim.upper, lim.lower - r.q).max(axis=0)


@pytest.mark.parametrize("name", [LINE, HELIX], ids=["line", "helix"])
def test_kinematic_plant_keeps_every_stop_and_rate_exactly(name):
    r = run(name, KinematicPlantConfig())
    lim = r.limits
    assert overshoot(r).max() <= 1e-9
    assert np.all(np.abs(r.z) <= lim.velocity * (1 + 1e-9))
    after = r.t > 1.0  # 1 / Kk = 0.2 s
    assert np.linalg.norm(r.e_xi[after], axis=1).max() < 5e-3
    if name == LINE:  # the segments reached their stops and the plan saturated them
        segments = slice(6, 10)
        assert np.all(lim.upper[segments] - r.q[:, segments].max(axis=0) < 1e-4)
        assert r.progress_scale.min() < 1.0


def test_the_same_line_with_soft_stops_passes_them():
    """Stops left to the joint-limit cost in the null space (hard_stops: false) and a
    plant without stops: the segments run past their stops by about a centimetre."""
    r = run(LINE, KinematicPlantConfig(stops=False), hard_stops=False)
    assert overshoot(r)[6:10].min() > 5e-3


#: The acceleration limit of the four arm segments (m/s^2) and their rates in z, q.
BRAKING, SEGMENT_Z, SEGMENT_Q = 2e-3, slice(3, 7), slice(6, 10)
SEGMENTS = ["arm_l0_joint", "arm_l1_joint", "arm_l2_joint", "arm_l3_joint"]


def braking_bound(r):
    """``sqrt(2 a d)`` of each segment towards its upper stop, ``d`` left (0 past it)."""
    left = np.maximum(r.limits.upper[SEGMENT_Q] - r.q[:, SEGMENT_Q], 0.0)
    return np.sqrt(2.0 * BRAKING * left)


def test_an_acceleration_limit_brakes_the_segments_before_their_stops():
    """With an acceleration limit on the segments (limits.joints), each segment's rate
    towards its stop stays within sqrt(2 a d), the rate it can stop from within the
    distance d left braking at a, at every sample: it slows early and reaches its stop
    decelerating at about a, against the linear ramp's d / T without the limit, which
    breaks that bound; both keep every stop and follow the line.  (Where the logged
    rate rides the curve, it falls at a to 2 % but at a handful of samples, which brake
    more gently.)"""
    plain = run(LINE, KinematicPlantConfig())
    scenario = load_scenario(LINE)
    scenario.plant = KinematicPlantConfig()
    scenario.limits.joints = [*scenario.limits.joints, *(
        JointLimitOverride(name, acceleration=BRAKING) for name in SEGMENTS)]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RunWarning)
        braked = simulate(scenario)
    np.testing.assert_array_equal(braked.limits.acceleration[SEGMENT_Z], BRAKING)
    for r in (plain, braked):
        assert overshoot(r).max() <= 1e-9
        assert np.linalg.norm(r.e_xi[r.t > 1.0], axis=1).max() < 5e-3
    over = braked.z[:, SEGMENT_Z] - braking_bound(braked)
    assert over.max() <= 1e-12
    assert (plain.z[:, SEGMENT_Z] - braking_bound(plain)).max() > 2e-3
    # on the braking curve z = sqrt(2 a d), d' = -z: z' = -a, from the logged rates
    # (central differences of samples all three on the curve)
    on = (np.abs(over) < 1e-9) & (braked.z[:, SEGMENT_Z] > 1e-3)
    riding = on[1:-1] & on[:-2] & on[2:]
    z, t = braked.z[:, SEGMENT_Z], braked.t[:, None]
    rate = (z[2:] - z[:-2]) / (t[2:] - t[:-2])
    assert riding.sum() > 1000
    assert rate[riding].min() >= -1.02 * BRAKING  # never harder than a
    assert np.median(rate[riding]) == pytest.approx(-BRAKING, rel=1e-3)
    assert np.mean(np.abs(rate[riding] + BRAKING) < 0.02 * BRAKING) > 0.99


@pytest.mark.slow
@pytest.mark.parametrize("name", [LINE, HELIX], ids=["line", "helix"])
def test_dynamic_plant_keeps_stops_within_a_millimetre_and_rates_within_one_percent(name):
    r = run(name, DynamicPlantConfig())
    lim = r.limits
    assert overshoot(r).max() <= 1e-3
    assert np.all(np.abs(r.z) <= 1.01 * lim.velocity)
    after = r.t > 1.0
    assert np.linalg.norm(r.e_xi[after], axis=1).max() < 5e-3
