"""Speed of the `paper` scenario: continuous-time controller and controller sampled at 1 kHz.

For each configuration: wall time, real-time factor, integrator steps and derivative
evaluations, inclusive time per call of each system's callbacks, and the final e_xi next
to that of a tight reference run (fixed-step RK5 at a quarter of the step).  Printed as a
table and written as JSON.

Run: .venv/bin/python benchmarks/bench_simulation.py [--duration 20] [--json FILE]
(`make bench` runs it with the defaults; the reference run takes several minutes.)
"""

import argparse
import dataclasses
import functools
import json
import platform
import time

import numpy as np
from pydrake.systems.analysis import Simulator

from pathfollow_drake import load_scenario
from pathfollow_drake.controller import SlidingModeController
from pathfollow_drake.path_source import BishopPathSource
from pathfollow_drake.planner import KinematicPlanner
from pathfollow_drake.plant import MobileManipulatorPlant
from pathfollow_drake.simulation import _build, _configure_integrator

CALLBACKS = {
    "plant.derivatives": (MobileManipulatorPlant, "DoCalcTimeDerivatives"),
    "path_source.frame": (BishopPathSource, "_calc_frame"),
    "path_source.derivatives": (BishopPathSource, "DoCalcTimeDerivatives"),
    "planner.z_ref": (KinematicPlanner, "_calc_terms"),
    "planner.z_ref_dot": (KinematicPlanner, "_calc_rate"),
    "controller.law": (SlidingModeController, "_calc_law"),
    "controller.sample": (SlidingModeController, "_sample"),
}


class CallTimer:
    """Wraps the callbacks above, counting calls and inclusive time."""

    def __init__(self):
        self.stats = {name: [0, 0.0] for name in CALLBACKS}
        self._saved = {}

    def __enter__(self):
        for name, (cls, attr) in CALLBACKS.items():
            original = getattr(cls, attr)
            self._saved[name] = original

            @functools.wraps(original)
            def timed(*args, _original=original, _name=name, **kwargs):
                t0 = time.perf_counter()
                try:
                    return _original(*args, **kwargs)
                finally:
                    entry = self.stats[_name]
                    entry[0] += 1
                    entry[1] += time.perf_counter() - t0

            setattr(cls, attr, timed)
        return self

    def __exit__(self, *exc):
        for name, (cls, attr) in CALLBACKS.items():
            setattr(cls, attr, self._saved[name])


def run(scenario, duration, timed=True):
    timer = CallTimer()
    if timed:
        timer.__enter__()  # before building: the systems bind their callbacks then
    try:
        built = _build(scenario)
        simulator = Simulator(built.diagram)
        context = simulator.get_mutable_context()
        built.plant.set_state(built.plant.GetMyMutableContextFromRoot(context), scenario.q0,
                              scenario.z0)
        integrator = _configure_integrator(simulator, scenario.simulation)
        simulator.Initialize()
        timer.stats = {name: [0, 0.0] for name in CALLBACKS}
        t0 = time.perf_counter()
        simulator.AdvanceTo(duration)
        wall = time.perf_counter() - t0
    finally:
        if timed:
            timer.__exit__()
    e_xi = built.controller.GetOutputPort("e_xi").Eval(built.controller.GetMyContextFromRoot(
        context)).copy()
    return {
        "wall_time_s": wall,
        "realtime_factor": duration / wall,
        "steps": integrator.get_num_steps_taken(),
        "derivative_evaluations": integrator.get_num_derivative_evaluations(),
        "final_e_xi": e_xi.tolist(),
        "callbacks_us_per_call": {name: (1e6 * t / n if n else None)
                                  for name, (n, t) in timer.stats.items()},
        "callback_calls": {name: n for name, (n, _) in timer.stats.items()},
    }


def configurations(base):
    """Both run the scenario's integrator, fixed-step RK3 at 1 ms: for the sampled law
    the step then coincides with the sample period (the held torque is smooth within a
    step; error control would only add steps at every sample event)."""
    continuous = base
    sampled = dataclasses.replace(
        base, controller=dataclasses.replace(base.controller, sample_rate=1000.0))
    return {"continuous": continuous, "sampled_1kHz": sampled}


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--duration", type=float, default=20.0)
    parser.add_argument("--json", default="benchmarks/bench_simulation.json")
    parser.add_argument("--no-reference", action="store_true", help="skip the tight run")
    parser.add_argument("--only", choices=["continuous", "sampled_1kHz"],
                        help="run one configuration (the JSON keeps the other's last result)")
    args = parser.parse_args()
    base = load_scenario("paper")
    results = {}
    if args.only:
        try:
            with open(args.json) as f:
                results = json.load(f)
        except (OSError, ValueError):
            results = {}
    results.update({"machine": {"python": platform.python_version(),
                                "cpu": platform.processor() or platform.machine()},
                    "duration_s": args.duration})
    for name, scenario in configurations(base).items():
        if args.only and name != args.only:
            continue
        previous = results.get(name, {})
        results[name] = run(scenario, args.duration)
        if args.no_reference and "reference_final_e_xi" in previous:  # reuse the last one
            ref_e = previous["reference_final_e_xi"]
            results[name]["reference_final_e_xi"] = ref_e
            results[name]["final_e_xi_difference"] = float(np.max(np.abs(
                np.subtract(results[name]["final_e_xi"], ref_e))))
        if not args.no_reference:
            sim = scenario.simulation
            step = (sim.fixed_step or sim.max_step) / 4
            tight = dataclasses.replace(scenario, simulation=dataclasses.replace(
                sim, integrator="runge_kutta5", fixed_step=step))
            ref = run(tight, args.duration, timed=False)
            results[name]["reference_final_e_xi"] = ref["final_e_xi"]
            results[name]["final_e_xi_difference"] = float(np.max(np.abs(
                np.subtract(results[name]["final_e_xi"], ref["final_e_xi"]))))
    print(f"{'configuration':<14} {'wall s':>8} {'x real':>7} {'steps':>7} {'evals':>8} "
          f"{'|e_xi| end':>11} {'vs tight':>9}")
    names = [n for n in ("continuous", "sampled_1kHz") if n in results]
    for name in names:
        r = results[name]
        diff = r.get("final_e_xi_difference")
        print(f"{name:<14} {r['wall_time_s']:>8.2f} {r['realtime_factor']:>7.2f} "
              f"{r['steps']:>7} {r['derivative_evaluations']:>8} "
              f"{np.linalg.norm(r['final_e_xi']):>11.3e} "
              f"{'' if diff is None else f'{diff:.1e}':>9}")
    print("\ninclusive time per call (us):")
    for cb in CALLBACKS:
        row = [results[n]["callbacks_us_per_call"][cb] for n in names]
        print(f"  {cb:<24} " + " ".join("       -" if v is None else f"{v:8.1f}" for v in row))
    with open(args.json, "w") as f:
        json.dump(results, f, indent=2)
    print(f"\nwritten {args.json}")


if __name__ == "__main__":
    main()
