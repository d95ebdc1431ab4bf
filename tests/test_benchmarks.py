"""The benchmark scripts stay in step with the package: ``bench_simulation.py`` times the
callbacks it names by wrapping them, so each must still exist and be the one the loop
calls.  Its counts are checked against Drake's own: the plant's derivative callback once
per derivative evaluation of the integrator, the held law once per sample."""

import sys
from pathlib import Path

import pytest

from pathfollow_drake import load_scenario

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "benchmarks"))
import bench_simulation as bench  # noqa: E402 - the scripts' folder is not a package

DURATION = 0.05  # 50 steps of 1 ms


@pytest.fixture(scope="module")
def timed_runs():
    configurations = bench.configurations(load_scenario("paper"))
    return {name: bench.run(configurations[name], DURATION, timed=True)[0]
            for name in ("continuous", "sampled_1kHz")}


def test_every_timed_callback_is_a_method_of_the_package():
    for name, (cls, attr) in bench.CALLBACKS.items():
        assert callable(getattr(cls, attr, None)), f"{name}: {cls.__name__}.{attr} is gone"


def test_the_timed_callbacks_are_the_ones_the_loop_calls(timed_runs):
    continuous, sampled = timed_runs["continuous"], timed_runs["sampled_1kHz"]
    calls = continuous["callback_calls"]
    # RK2 at 1 ms: two derivative evaluations a step, each one plant callback and one law
    assert continuous["derivative_evaluations"] == 2 * round(DURATION / 1e-3)
    assert calls["plant.derivatives"] == continuous["derivative_evaluations"]
    assert calls["controller.law"] == continuous["derivative_evaluations"]
    assert calls["planner.plan"] == continuous["derivative_evaluations"]
    assert calls["controller.sample"] == 0
    held = bench.configurations(load_scenario("paper"))["sampled_1kHz"].controller
    assert held.sample_rate == 1000.0 and held.hold
    # held at 1 kHz: one sample (and one law evaluation) at each of t = 0, 1, ..., 49 ms
    samples = round(DURATION / 1e-3)
    assert sampled["callback_calls"]["controller.sample"] == samples
    assert sampled["callback_calls"]["controller.law"] == samples
    assert sampled["callback_calls"]["plant.derivatives"] == sampled["derivative_evaluations"]
    for run in (continuous, sampled):
        assert all(v is None or v > 0 for v in run["callbacks_us_per_call"].values())

