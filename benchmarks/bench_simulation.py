"""Speed of the `paper` scenario: continuous-time controller and controller sampled at 1 kHz.

For each configuration: wall time, real-time factor, integrator steps and derivative
evaluations, inclusive time per call of each system's callbacks, and the accuracy next to
a tight run (fixed-step RK5 at 0.25 ms, the same controller): the difference of the final
e_xi, and the largest difference of e_xi over the last 10 s (with `sgn` in continuous time
the loop chatters at the step size, so the final value alone is one sample of that noise);
and the chattering itself, the spread of sigma over the last 5 s.  Printed as a table and
written as JSON.

    .venv/bin/python benchmarks/bench_simulation.py [--duration 20] [--json FILE]
        [--no-reference] [--only NAME] [--sweep]

A third configuration, `spline`, is the continuous law on a 5-waypoint spline that
weaves about the paper's line (the same 20 s, the same start), so that the cost of a
sampled path shows as the ratio of its wall time to the line's, measured in the same run.
Each configuration also reports its wall time over its floor (below).

Each configuration runs `--repeat` times (default 3) and keeps the fastest; the time per
call of each system's callbacks comes from one more, instrumented 5 s run (the wrappers
that time them would add their own cost to the timed runs).  Two floors
are measured in the same run (bench_framework_overhead.py): four trivial Python systems
wired the same way, and the multibody calls alone that the loop makes.  Their sum bounds
from below any implementation as four Python systems with MultibodyPlant models.  `make
bench` runs it with the defaults (about ten minutes).  `--sweep` adds the continuous law
under other explicit integrators and steps (explicit Euler, RK3), each against the same
tight run: the evidence behind the scenario's default integrator.
"""

import argparse
import dataclasses
import functools
import importlib.metadata
import json
import os
import platform
import time

import numpy as np
from bench_framework_overhead import floor, model_floor
from pydrake.systems.analysis import Simulator, SimulatorConfig

from pathfollow_drake import load_scenario, simulate, simulate_many
from pathfollow_drake.plants import MobileManipulatorPlant
from pathfollow_drake.run.simulation import _build, _configure_integrator
from pathfollow_drake.systems import (
    BishopPathSource,
    KinematicPlanner,
    SlidingModeController,
    ZeroOrderHoldLaw,
)

CALLBACKS = {
    "plant.derivatives": (MobileManipulatorPlant, "DoCalcTimeDerivatives"),
    "path_source.frame": (BishopPathSource, "_calc_frame"),
    "path_source.derivatives": (BishopPathSource, "DoCalcTimeDerivatives"),
    "planner.plan": (KinematicPlanner, "_calc_plan"),
    "controller.law": (SlidingModeController, "evaluate"),  # also within a sample
    "controller.sample": (ZeroOrderHoldLaw, "_sample"),
}
TIGHT_STEP = 2.5e-4
SWEEP = {  # (integrator, fixed step); the scenario's own RK2 at 1 ms is "continuous"
    "euler_1ms": ("explicit_euler", 1e-3),
    "rk3_1ms": ("runge_kutta3", 1e-3),
    "rk3_1.5ms": ("runge_kutta3", 1.5e-3),
    "rk3_2ms": ("runge_kutta3", 2e-3),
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


def run(scenario, duration, timed=False):
    """One run; ``timed=True`` wraps the callbacks in :class:`CallTimer` (which adds its
    own cost to the wall time: the timed rounds run without it)."""
    timer = CallTimer()
    if timed:
        timer.__enter__()  # before building: the systems bind their callbacks then
    try:
        built = _build(scenario)
        simulator = Simulator(built.diagram)
        context = simulator.get_mutable_context()
        built.plant.set_state(built.plant.GetMyMutableContextFromRoot(context), scenario.q0,
                              scenario.z0)
        integrator = _configure_integrator(simulator, scenario.simulator)
        simulator.Initialize()
        timer.stats = {name: [0, 0.0] for name in CALLBACKS}
        t0 = time.perf_counter()
        simulator.AdvanceTo(duration)
        wall = time.perf_counter() - t0
    finally:
        if timed:
            timer.__exit__()
    log = built.loggers["e_xi"].FindLog(context)
    sigma_log = built.loggers["sigma"].FindLog(context)
    late = sigma_log.sample_times() >= duration - 5.0
    sigma_late = sigma_log.data().T[late]
    e_xi = built.controller.GetOutputPort("e_xi").Eval(built.controller.GetMyContextFromRoot(
        context)).copy()
    result = {
        "integrator": scenario.simulator.integration_scheme,
        "fixed_step_s": (0.0 if scenario.simulator.use_error_control
                         else scenario.simulator.max_step_size),
        "wall_time_s": wall,
        "realtime_factor": duration / wall,
        "steps": integrator.get_num_steps_taken(),
        "derivative_evaluations": integrator.get_num_derivative_evaluations(),
        "us_per_evaluation": 1e6 * wall / max(integrator.get_num_derivative_evaluations(), 1),
        "final_e_xi": e_xi.tolist(),
        # chattering: spread of sigma about its mean over the last 5 s (all components)
        "sigma_chatter_rms_last_5s": float(np.sqrt(np.mean(
            (sigma_late - sigma_late.mean(axis=0)) ** 2))),
        "callbacks_us_per_call": {name: (1e6 * t / n if n else None)
                                  for name, (n, t) in timer.stats.items()},
        "callback_calls": {name: n for name, (n, _) in timer.stats.items()},
    }
    return result, (log.sample_times().copy(), log.data().T.copy())


def with_integrator(scenario, integrator, step):
    return dataclasses.replace(scenario, simulator=SimulatorConfig(
        integration_scheme=integrator, max_step_size=step, use_error_control=False))


def compare(result, trace, reference, duration):
    """Accuracy of a run against the tight run of the same controller."""
    (t, e), (t_ref, e_ref) = trace, reference
    window = t >= duration - 10.0
    ref_on_t = np.column_stack([np.interp(t[window], t_ref, e_ref[:, i]) for i in range(3)])
    result["tight_final_e_xi"] = e_ref[-1].tolist()
    result["final_e_xi_difference"] = float(np.max(np.abs(
        np.subtract(result["final_e_xi"], e_ref[-1]))))
    result["max_e_xi_difference_last_10s"] = float(np.max(np.abs(e[window] - ref_on_t)))


def spline_scenario(base):
    """The continuous law on a spline through 5 waypoints 1 m apart along the paper's
    line (Eq. 54), 10 cm to either side of it: a sampled path of the run's length."""
    r0 = np.asarray(base.path.r0, dtype=float)
    along = np.asarray(base.path.direction, dtype=float)
    along /= np.linalg.norm(along)
    side = np.cross([0.0, 0.0, 1.0], along)
    side /= np.linalg.norm(side)
    waypoints = [r0 + t * along + 0.1 * np.sin(t) * side for t in range(5)]
    return dataclasses.replace(base, name="paper-spline", path=dataclasses.replace(
        base.path, type="SplinePath", waypoints=[w.tolist() for w in waypoints]))


def configurations(base):
    """Both with the scenario's own integrator settings (RK2 at 1 ms).  The sampled law
    then takes one step per sample: the held torque is smooth within it (error control
    would only add steps at every sample event)."""
    sampled = dataclasses.replace(
        base, controller=dataclasses.replace(base.controller, sample_rate=1000.0))
    return {"continuous": base, "sampled_1kHz": sampled, "spline": spline_scenario(base)}


def sweep_throughput(base, runs=4, duration=5.0):
    """Wall time of `runs` short runs of the scenario, one after the other and with
    simulate_many on every core (a sweep over the switching gain K)."""
    items = [dataclasses.replace(base, gains=dataclasses.replace(base.gains, K=[k] * 5))
             for k in np.linspace(5.0, 20.0, runs)]
    t0 = time.perf_counter()
    for item in items:
        simulate(item, duration)
    serial = time.perf_counter() - t0
    processes = len(os.sched_getaffinity(0))
    t0 = time.perf_counter()
    simulate_many(items, duration, processes=processes)
    parallel = time.perf_counter() - t0
    return {"runs": runs, "duration_s": duration, "processes": processes,
            "serial_wall_s": serial, "parallel_wall_s": parallel,
            "speedup": serial / parallel}


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--duration", type=float, default=20.0)
    parser.add_argument("--json", default="benchmarks/bench_simulation.json")
    parser.add_argument("--no-reference", action="store_true", help="skip the tight runs")
    parser.add_argument("--only", choices=["continuous", "sampled_1kHz", "spline"],
                        help="run one configuration (the JSON keeps the others' last results)")
    parser.add_argument("--sweep", action="store_true",
                        help="also run the continuous law under the integrators of SWEEP")
    parser.add_argument("--repeat", type=int, default=3,
                        help="timed runs per configuration; the fastest is kept (noise on a "
                             "shared machine only adds time)")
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
                                "drake": importlib.metadata.version("drake"),
                                "cpu": platform.processor() or platform.machine(),
                                "cores": len(os.sched_getaffinity(0))},
                    "duration_s": args.duration, "tight_run": f"runge_kutta5, {TIGHT_STEP} s"})
    runs = configurations(base)
    if args.only:
        runs = {args.only: runs[args.only]}
    if args.sweep:
        runs.update({f"continuous_{name}": with_integrator(base, *spec)
                     for name, spec in SWEEP.items()})
    # Rounds: in each, the floors and then every configuration once; each keeps its
    # fastest round.  The host's speed drifts, and interleaving keeps the ratios of one
    # run fair.  The floor runs under the scenario's own integrator (all use it); the
    # multibody calls alone per evaluation (continuous), per sample (two plant
    # evaluations and one controller sample), scaled to the evaluations below.
    floor_rounds, model_rounds, all_repeats = [], [], {name: [] for name in runs}
    for _ in range(max(args.repeat, 1)):
        floor_rounds.append((floor(None, base.simulator.integration_scheme)[1],
                             floor(1e-3, base.simulator.integration_scheme)[1]))
        model_rounds.append(model_floor())
        for name, scenario in runs.items():
            all_repeats[name].append(run(scenario, args.duration))
    floors = {"continuous": min(f[0] for f in floor_rounds),
              "sampled_1kHz": min(f[1] for f in floor_rounds)}
    floors["spline"] = floors["continuous"]
    results["framework_floor_s"] = floors
    plant_s = min(m[0] for m in model_rounds)
    controller_s = min(m[1] for m in model_rounds)
    results["model_floor_us"] = {"plant_per_evaluation": 1e6 * plant_s,
                                 "controller_per_evaluation": 1e6 * controller_s}
    tight = {}
    for name, scenario in runs.items():
        repeats = all_repeats[name]
        results[name], trace = min(repeats, key=lambda item: item[0]["wall_time_s"])
        results[name]["wall_time_all_runs_s"] = [r["wall_time_s"] for r, _ in repeats]
        # the callbacks' times from one more run, instrumented (5 s: a profile, not a time)
        profile = run(scenario, min(args.duration, 5.0), timed=True)[0]
        for key in ("callbacks_us_per_call", "callback_calls"):
            results[name][key] = profile[key]
        if name in floors:
            results[name]["framework_floor_s"] = floors[name]
            evals = results[name]["derivative_evaluations"] * 20.0 / args.duration
            law_evals = evals / 2 if name == "sampled_1kHz" else evals  # one law per sample
            model_s = evals * plant_s + law_evals * controller_s
            results[name]["model_floor_s"] = model_s
            results[name]["floor_s"] = floors[name] + model_s
            results[name]["wall_over_floor"] = results[name]["wall_time_s"] * 20.0 / (
                args.duration * results[name]["floor_s"])
        if args.no_reference:
            continue
        key = (scenario.path.type, scenario.controller.sample_rate)
        if key not in tight:
            tight_scenario = with_integrator(scenario, "runge_kutta5", TIGHT_STEP)
            tight[key] = run(tight_scenario, args.duration)[1]
        compare(results[name], trace, tight[key], args.duration)
    if "spline" in runs and "continuous" in runs:
        results["spline_over_line"] = (results["spline"]["wall_time_s"]
                                       / results["continuous"]["wall_time_s"])
    if not args.only:
        results["sweep_throughput"] = sweep_throughput(base)
    print(f"{'configuration':<22} {'integrator':<18} {'wall s':>7} {'x real':>7} "
          f"{'evals':>7} {'us/eval':>8} {'final vs tight':>15} {'last 10 s':>10} "
          f"{'sigma chatter':>13}")
    names = [n for n in results if isinstance(results[n], dict) and "wall_time_s" in results[n]]
    for name in names:
        r = results[name]
        diff, window = r.get("final_e_xi_difference"), r.get("max_e_xi_difference_last_10s")
        print(f"{name:<22} {r['integrator'] + ' ' + format(r['fixed_step_s'], 'g'):<18} "
              f"{r['wall_time_s']:>7.2f} {r['realtime_factor']:>7.2f} "
              f"{r['derivative_evaluations']:>7} {r['us_per_evaluation']:>8.0f} "
              f"{'' if diff is None else f'{diff:.1e}':>15} "
              f"{'' if window is None else f'{window:.1e}':>10} "
              f"{r.get('sigma_chatter_rms_last_5s', float('nan')):>13.1e}")
    print("\nfloors for 20 s simulated (four trivial Python systems; the multibody calls "
          "alone; their sum):")
    for name in floors:
        if name in results and "floor_s" in results[name]:
            r = results[name]
            print(f"  {name:<14} framework {r['framework_floor_s']:.2f} s + model "
                  f"{r['model_floor_s']:.2f} s = {r['floor_s']:.2f} s; wall time "
                  f"{r['wall_over_floor']:.2f}x the floor")
    if "spline_over_line" in results:
        print(f"  spline / line wall time: {results['spline_over_line']:.2f}")
    if "sweep_throughput" in results:
        st = results["sweep_throughput"]
        print(f"\nsweep of {st['runs']} runs of {st['duration_s']:g} s: one after the other "
              f"{st['serial_wall_s']:.1f} s, simulate_many on {st['processes']} processes "
              f"{st['parallel_wall_s']:.1f} s ({st['speedup']:.2f}x)")
    print("\ninclusive time per call (us):")
    for cb in CALLBACKS:
        row = [results[n]["callbacks_us_per_call"].get(cb) for n in names]
        print(f"  {cb:<24} " + " ".join("       -" if v is None else f"{v:8.1f}" for v in row))
    with open(args.json, "w") as f:
        json.dump(results, f, indent=2)
    print(f"\nwritten {args.json}")


if __name__ == "__main__":
    main()
