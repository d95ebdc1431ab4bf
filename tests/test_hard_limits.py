"""Hard limits in the planner (Saturation in the Null Space) on the telescoping-arm test
robot: no joint passes a stop or a rate limit, the path is followed, and the same line
with the stops left to the joint-limit cost alone passes them."""

import copy
import warnings
from pathlib import Path

import numpy as np
import pytest

from pathfollow_drake import DynamicPlantConfig, KinematicPlantConfig, load_scenario, simulate
from pathfollow_drake.results import RunWarning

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


@pytest.mark.slow
@pytest.mark.parametrize("name", [LINE, HELIX], ids=["line", "helix"])
def test_dynamic_plant_keeps_stops_within_a_millimetre_and_rates_within_one_percent(name):
    r = run(name, DynamicPlantConfig())
    lim = r.limits
    assert overshoot(r).max() <= 1e-3
    assert np.all(np.abs(r.z) <= 1.01 * lim.velocity)
    after = r.t > 1.0
    assert np.linalg.norm(r.e_xi[after], axis=1).max() < 5e-3
