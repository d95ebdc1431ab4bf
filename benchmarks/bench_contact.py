"""Speed and agreement of the contact plant against its reduced-model twin, measured in
the same run.

Three pairs, each a scenario on the contact plant (the robot file as a Drake
MultibodyPlant with wheel-ground contact, a 1 ms step, implicit velocity feedback) and
its reduced twin (the same scenario on Eq. 7):

- ``current_gains``: ``paper-contact`` against ``paper-contact-reduced``;
- ``paper_gains``: the same with the paper's ``Kd = 200`` on every joint, the wheels
  included (100 times the explicit loop's ``Kd_wheel`` bound at 1 ms would be 2820;
  200 is 7 times it);
- ``light_wheels``: the telescoping-arm test robot (wheel spin inertia 5.1e-5 kg m^2)
  on its helix (``tests/data/vendor_telescoping_arm_helix.yaml``), its gains and its
  reduced-model integrator (Runge-Kutta 2 at 1 ms, the continuous-time law) on the
  reduced twin; on the contact plant, as in ``paper-contact``, the law is evaluated at
  every 1 ms step and the planner's progress state is stepped by explicit Euler at that
  step (Runge-Kutta 2 there would evaluate the planner three times a step for the
  same path, within 1e-12 m: measured 4.7 s against 4.0 s).

``current_gains`` also times ``paper-contact`` without the contact plant's own logs
(slip, normal forces) and tipping monitor (``_WithoutOwnLogs``): how fast the contact
run could be with none of the package's contact-only per-step work.

The runs alternate (contact, twin, contact, twin, ...) ``--repeat`` times, each timed
in-process around the whole ``simulate`` call (diagram built, simulated, logs
collected) by wall time and process CPU time; the fastest of each is kept (noise on a
shared machine only adds time).  Recorded for each pair: the times, real-time factors,
the speed ratio twin time / contact time, the largest distance between the two
end-effector paths after the transient (and after 5 s), the path error after the
transient and, with limits, how close the contact run comes to them; the targets with
the measured number and whether it is met.  Then Drake's options for the contact model
and the solver (:data:`OPTIONS`), each on ``paper-contact`` against the default, kept
only if the end-effector path stays within 1e-4 m and the run is faster.  Written as
JSON, which the README table (``--table``) and the documentation site's contact page
show.

    .venv/bin/python benchmarks/bench_contact.py [--repeat 3] [--json FILE] [--table]
"""

import argparse
import copy
import dataclasses
import importlib.metadata
import json
import os
import platform
import time
import warnings
from pathlib import Path

import numpy as np
from pydrake.systems.analysis import SimulatorConfig

from pathfollow_drake import load_scenario, simulate
from pathfollow_drake.plants import ContactPlantConfig
from pathfollow_drake.run import SimulationStopped

ROOT = Path(__file__).resolve().parents[1]
LIGHT_WHEELS = ROOT / "tests" / "data" / "vendor_telescoping_arm_helix.yaml"


def _pairs(duration):
    """``{key: (label, contact scenario, reduced scenario, duration, transient)}``."""
    contact, reduced = load_scenario("paper-contact"), load_scenario("paper-contact-reduced")
    stiff = dataclasses.replace(contact.gains, Kd=[200.0] * 5)
    helix = load_scenario(str(LIGHT_WHEELS))
    helix_contact = dataclasses.replace(  # as paper-contact: the law at every step
        helix, plant=ContactPlantConfig(),
        controller=dataclasses.replace(helix.controller, sample_rate=1000.0, hold=False),
        simulator=SimulatorConfig(integration_scheme="explicit_euler", max_step_size=1e-3,
                                  use_error_control=False))
    return {
        "current_gains": ("paper-contact, its gains (Kd_wheel = 10)", contact, reduced,
                          duration, 1.0),
        "paper_gains": ("paper-contact, the paper's Kd = 200 on the wheels",
                        dataclasses.replace(contact, gains=stiff),
                        dataclasses.replace(reduced, gains=stiff), duration, 1.0),
        "light_wheels": ("light-wheel robot, helix", helix_contact, helix, helix.duration,
                         0.3),
    }


#: Drake's options for the contact model and the solver, each measured on
#: ``paper-contact`` against its default (``sap``, ``sap_near_rigid_threshold`` 1, the
#: point contact of the file's geometry) and kept only if its end-effector path stays
#: within ``OPTION_TOLERANCE`` of the default's and it is faster.
OPTIONS = {
    "discrete_contact_approximation: similar": {"discrete_contact_approximation": "similar"},
    "discrete_contact_approximation: lagged": {"discrete_contact_approximation": "lagged"},
    "sap_near_rigid_threshold: 0": {"sap_near_rigid_threshold": 0.0},
    "sap_near_rigid_threshold: 10": {"sap_near_rigid_threshold": 10.0},
}
OPTION_TOLERANCE = 1e-4
OPTION_DURATION = 5.0


def _with_plant_config(scenario, **fields):
    config = copy.deepcopy(scenario.plant.plant_config)
    for name, value in fields.items():
        setattr(config, name, value)
    return dataclasses.replace(scenario, plant=dataclasses.replace(scenario.plant,
                                                                   plant_config=config))


def _options(repeat) -> dict:
    """Each of :data:`OPTIONS` on ``paper-contact`` (``OPTION_DURATION`` s) against the
    default, alternating, best of ``repeat``: wall times, the largest distance between
    the end-effector paths, and whether it is kept."""
    default = load_scenario("paper-contact")
    runs = {"default": (default, [])}
    runs.update({name: (_with_plant_config(default, **fields), [])
                 for name, fields in OPTIONS.items()})
    stopped = {}
    for _ in range(repeat):
        for name, (scenario, timed) in runs.items():
            if name in stopped:
                continue
            try:
                timed.append(_timed(scenario, OPTION_DURATION))
            except SimulationStopped as err:  # e.g. a wheel thrown off the floor
                stopped[name] = str(err)
    base = runs["default"][1]
    base_wall = min(w for _, w, _ in base)
    out = {"duration_s": OPTION_DURATION, "tolerance_m": OPTION_TOLERANCE,
           "default_wall_time_s": base_wall}
    for name in OPTIONS:
        if name in stopped:
            out[name] = {"stopped": stopped[name], "kept": False}
            print(f"{name:<42} stopped: {stopped[name]}")
            continue
        timed = runs[name][1]
        wall = min(w for _, w, _ in timed)
        gap = float(np.linalg.norm(timed[0][0].p - base[0][0].p, axis=1).max())
        out[name] = {"wall_time_s": wall, "speed_over_default": base_wall / wall,
                     "max_path_gap_m": gap,
                     "kept": gap <= OPTION_TOLERANCE and wall < base_wall}
        print(f"{name:<42} {wall:6.2f} s against {base_wall:6.2f} s, path gap "
              f"{gap:.2e} m: {'kept' if out[name]['kept'] else 'not kept'}")
    return out


@dataclasses.dataclass
class _WithoutOwnLogs(ContactPlantConfig):
    """The contact plant without what only it adds to a run's step: its logs (slip,
    normal forces) and its tipping monitor.  Not a configuration to run with: it bounds
    what removing the package's contact-only per-step work could give."""

    def log_ports(self, plant) -> dict:
        return {}

    def monitor(self, plant, root_context):
        return None


def _without_own_logs(scenario):
    plant = scenario.plant
    return dataclasses.replace(scenario, plant=_WithoutOwnLogs(
        **{f.name: getattr(plant, f.name) for f in dataclasses.fields(plant)}))


#: Steps of a plant alone (:func:`_plant_alone`).
PLANT_ALONE_STEPS = 2000


def _plant_alone(scenario, repeat) -> float:
    """A step of the scenario's plant alone, us: the contact plant's
    :class:`~pathfollow_drake.plants.MultibodyRobot` or the reduced plant (the
    run's feedback gains, effort limits and stops) standing at ``q0`` with its inputs
    held at zero, without the controller, the logs or the monitor, stepped as in the run
    (the contact plant's discrete step; the reduced plant under the scenario's
    integrator at its fixed step), :data:`PLANT_ALONE_STEPS` steps, best of ``repeat``."""
    from pydrake.systems.analysis import Simulator
    from pydrake.systems.framework import DiagramBuilder
    from pydrake.systems.primitives import ConstantVectorSource

    from pathfollow_drake.robot.limits import resolve_limits
    from pathfollow_drake.run.simulation import _configure_integrator, _models

    model, _ = _models(scenario)
    builder = DiagramBuilder()
    robot = scenario.plant.add_to_builder(builder, model, scenario,
                                          resolve_limits(model, scenario.limits))
    for name in ("control", "z_ref"):
        if robot.HasInputPort(name):
            source = builder.AddSystem(ConstantVectorSource(np.zeros(model.nz)))
            builder.Connect(source.get_output_port(), robot.GetInputPort(name))
    contact = isinstance(scenario.plant, ContactPlantConfig)
    h = scenario.plant.time_step if contact else scenario.simulator.max_step_size
    diagram, best = builder.Build(), np.inf
    for _ in range(repeat):
        simulator = Simulator(diagram)
        context = simulator.get_mutable_context()
        robot.set_state(robot.GetMyMutableContextFromRoot(context), scenario.q0,
                        scenario.z0)
        _configure_integrator(simulator, scenario.simulator)
        simulator.Initialize()
        wall = time.perf_counter()
        simulator.AdvanceTo(PLANT_ALONE_STEPS * h)
        best = min(best, (time.perf_counter() - wall) / PLANT_ALONE_STEPS * 1e6)
    return best


def _timed(scenario, duration):
    wall, cpu = time.perf_counter(), time.process_time()
    with warnings.catch_warnings():  # the light-wheel file as published: parser notes
        warnings.simplefilter("ignore")
        result = simulate(scenario, duration=duration)
    return result, time.perf_counter() - wall, time.process_time() - cpu


def _limits(result) -> dict:
    """How close the run comes to its limits: the largest |z| / velocity limit, the
    largest |tau| / effort limit (Drake's net actuation) and the deepest pass beyond a
    stop (m or rad; 0 when every stop is kept)."""
    lim = result.limits
    if lim is None:
        return {}
    with np.errstate(divide="ignore", invalid="ignore"):
        rate = np.abs(result.z) / lim.velocity
        effort = np.abs(result.tau) / lim.effort
    beyond = np.maximum(result.q - lim.upper, lim.lower - result.q)
    return {"max_rate_over_limit": float(np.nanmax(np.where(np.isfinite(rate), rate, 0))),
            "max_effort_over_limit": float(np.nanmax(np.where(np.isfinite(effort),
                                                              effort, 0))),
            "max_beyond_stop": float(max(0.0, np.max(beyond)))}


def _side(timed) -> dict:
    result = timed[0][0]  # deterministic: every run gives the same logs
    return {"wall_time_s": min(w for _, w, _ in timed),
            "cpu_time_s": min(c for _, _, c in timed),
            "wall_time_all_runs_s": [w for _, w, _ in timed],
            "cpu_time_all_runs_s": [c for _, _, c in timed],
            "realtime_factor_best": max(r.summary["realtime_factor"] for r, _, _ in timed),
            "final_e_xi_norm": float(np.linalg.norm(result.e_xi[-1]))}


def table_rows(record) -> list[list[str]]:
    """The table of the record (README and the documentation site): a header, then one
    row per pair."""
    rows = [["pair", "contact plant", "reduced twin", "speed ratio",
             "path gap after the transient", "path error after the transient"]]
    for entry in record["pairs"].values():
        c, r = entry["contact"], entry["reduced"]
        rows.append([
            f"{entry['label']} ({entry['duration_s']:g} s)",
            f"{c['wall_time_s']:.2f} s ({c['realtime_factor_best']:.2f}x real time)",
            f"{r['wall_time_s']:.2f} s ({r['realtime_factor_best']:.2f}x)",
            f"{entry['speed_ratio']:.2f}",
            f"{entry['max_path_gap_after_transient_m'] * 1e3:.3f} mm "
            f"(after {entry['transient_s']:g} s)",
            f"{entry['max_e_xi_after_transient_m'] * 1e3:.3f} mm"])
    return rows


#: The targets of the record in words, with how their measured number reads.
TARGETS = {
    "paper_gains_within_1mm_after_5s": ("the paper's Kd within 1 mm of its twin after 5 s",
                                        lambda m: f"{m * 1e3:.3f} mm"),
    "current_gains_speed_ratio_at_least_0.8": ("paper-contact at least 0.8x its twin's speed",
                                               lambda m: f"{m:.2f}x"),
    "light_wheels_below_5mm_after_transient": ("light wheels below 5 mm after the transient",
                                               lambda m: f"{m * 1e3:.2f} mm"),
    "light_wheels_keeps_every_limit": (
        "light wheels keep every limit",
        lambda m: f"rates {m['max_rate_over_limit']:.2f}, efforts "
                  f"{m['max_effort_over_limit']:.2f} of their limits, "
                  f"{m['max_beyond_stop']:g} beyond a stop"),
    "light_wheels_at_least_as_fast_as_twin": ("light wheels at least as fast as their twin",
                                              lambda m: f"{m:.2f}x"),
}


def target_lines(record) -> list[str]:
    """Each target of the record: what it asks, met or not, the measured number."""
    lines = []
    for name, target in record["targets"].items():
        words, text = TARGETS[name]
        measured = target.get("measured", target.get("measured_m"))
        lines.append(f"{words}: {'met' if target['met'] else 'not met'} ({text(measured)})")
    return lines


def step_line(record) -> str:
    """Where a step of ``paper-contact`` goes: the whole step on each plant, each plant
    alone (:func:`_plant_alone`), the rest of the step on each, and the contact step
    without the contact plant's own logs and monitor (:class:`_WithoutOwnLogs`)."""
    entry = record["pairs"]["current_gains"]
    line = (f"A 1 ms step of paper-contact takes {entry['contact_step_us']:.0f} µs on the "
            f"contact plant and {entry['reduced_step_us']:.0f} µs on its reduced twin; "
            f"the contact plant alone (Drake's step and the adapter's kinematics that its "
            f"feed-forward reads; standing, its inputs held, no controller) takes "
            f"{entry['plant_alone_step_us']:.0f} µs of it")
    rest_contact = entry["contact_step_us"] - entry["plant_alone_step_us"]
    rest_reduced = entry["reduced_step_us"] - entry["reduced_plant_alone_step_us"]
    line += (f", the reduced plant alone (Eq. 7 under explicit Euler, the same way) "
             f"{entry['reduced_plant_alone_step_us']:.0f} µs; the rest of the step "
             f"(controller, path source, logs, monitor) takes {rest_contact:.0f} µs on the "
             f"contact plant and {rest_reduced:.0f} µs on the twin.")
    return line + (f" Without the contact plant's own logs (slip, normal forces) and its "
                   f"tipping monitor the contact step takes "
                   f"{entry['without_own_logs_step_us']:.0f} µs, "
                   f"{entry['speed_ratio_without_own_logs']:.2f}x the twin's speed.")


def markdown_table(record) -> str:
    """:func:`table_rows` as the README's Markdown table, then the targets and
    :func:`step_line`."""
    rows = table_rows(record)
    lines = ["| " + " | ".join(rows[0]) + " |", "|" + "---|" * len(rows[0])]
    lines += ["| " + " | ".join(row) + " |" for row in rows[1:]]
    lines += ["", "Targets: " + "; ".join(target_lines(record)) + ".", "", step_line(record)]
    return "\n".join(lines)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--duration", type=float, default=20.0,
                        help="simulated seconds of the package robot's pairs")
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--json", default=str(ROOT / "benchmarks" / "bench_contact.json"))
    parser.add_argument("--table", action="store_true",
                        help="print the README table of the record in --json and exit")
    args = parser.parse_args()
    if args.table:
        print(markdown_table(json.loads(Path(args.json).read_text())))
        return
    repeat = max(args.repeat, 1)
    pairs = _pairs(args.duration)
    runs = {key: ([], []) for key in pairs}
    unlogged, unlogged_runs = _without_own_logs(pairs["current_gains"][1]), []
    for _ in range(repeat):
        for key, (_, contact, reduced, duration, _) in pairs.items():
            for side, scenario in zip(runs[key], (contact, reduced)):  # alternate
                side.append(_timed(scenario, duration))
            if key == "current_gains":
                unlogged_runs.append(_timed(unlogged, duration))
    record = {
        "machine": {"python": platform.python_version(),
                    "drake": importlib.metadata.version("drake"),
                    "cpu": platform.processor() or platform.machine(),
                    "cores": len(os.sched_getaffinity(0)),
                    "load_average_1min": os.getloadavg()[0]},
        "repeat": repeat,
        "command": "benchmarks/bench_contact.py " + (
            f"--duration {args.duration:g} --repeat {repeat}"),
        "pairs": {},
    }
    for key, (label, contact, _, duration, transient) in pairs.items():
        c_runs, r_runs = runs[key]
        c, r = c_runs[0][0], r_runs[0][0]
        gap = np.linalg.norm(c.p - r.p, axis=1)
        after = c.t >= transient
        entry = {
            "label": label, "duration_s": duration, "transient_s": transient,
            "time_step_s": contact.plant.time_step,
            "implicit_feedback": contact.plant.implicit_feedback,
            "contact": _side(c_runs), "reduced": _side(r_runs),
            "max_path_gap_after_transient_m": float(gap[after].max()),
            "max_path_gap_after_5s_m": float(gap[c.t >= 5.0].max()) if c.t[-1] >= 5.0
            else None,
            "max_e_xi_after_transient_m": float(np.linalg.norm(c.e_xi[after], axis=1).max()),
            "limits": _limits(c),
        }
        entry["speed_ratio"] = entry["reduced"]["wall_time_s"] / entry["contact"]["wall_time_s"]
        entry["cpu_speed_ratio"] = entry["reduced"]["cpu_time_s"] / entry["contact"]["cpu_time_s"]
        record["pairs"][key] = entry
        print(f"{label:<52} contact {entry['contact']['wall_time_s']:6.2f} s, twin "
              f"{entry['reduced']['wall_time_s']:6.2f} s: speed ratio "
              f"{entry['speed_ratio']:.2f}; path gap after {transient:g} s "
              f"{entry['max_path_gap_after_transient_m'] * 1e3:.3f} mm")
    target = record["pairs"]["current_gains"]
    steps = target["duration_s"] / target["time_step_s"]
    target["contact_step_us"] = target["contact"]["wall_time_s"] / steps * 1e6
    target["reduced_step_us"] = target["reduced"]["wall_time_s"] / steps * 1e6
    unlogged_wall = min(w for _, w, _ in unlogged_runs)
    target["without_own_logs_step_us"] = unlogged_wall / steps * 1e6
    target["speed_ratio_without_own_logs"] = target["reduced"]["wall_time_s"] / unlogged_wall
    target["plant_alone_step_us"] = _plant_alone(pairs["current_gains"][1], repeat)
    target["reduced_plant_alone_step_us"] = _plant_alone(pairs["current_gains"][2], repeat)
    print(step_line(record))
    record["drake_options"] = _options(repeat)
    p = record["pairs"]
    light = p["light_wheels"]
    kept = light["limits"]
    record["targets"] = {
        "paper_gains_within_1mm_after_5s": {
            "measured_m": p["paper_gains"]["max_path_gap_after_5s_m"],
            "met": p["paper_gains"]["max_path_gap_after_5s_m"] < 1e-3},
        "current_gains_speed_ratio_at_least_0.8": {
            "measured": p["current_gains"]["speed_ratio"],
            "met": p["current_gains"]["speed_ratio"] >= 0.8},
        "light_wheels_below_5mm_after_transient": {
            "measured_m": light["max_e_xi_after_transient_m"],
            "met": light["max_e_xi_after_transient_m"] < 5e-3},
        "light_wheels_keeps_every_limit": {
            "measured": kept,
            "met": kept.get("max_beyond_stop", 0.0) == 0.0
            and kept.get("max_effort_over_limit", 0.0) <= 1.0 + 1e-9
            and kept.get("max_rate_over_limit", 0.0) <= 1.0},
        "light_wheels_at_least_as_fast_as_twin": {
            "measured": light["speed_ratio"], "met": light["speed_ratio"] >= 1.0},
    }
    for name, target in record["targets"].items():
        measured = target.get("measured", target.get("measured_m"))
        print(f"target {name}: {'met' if target['met'] else 'NOT met'} ({measured})")
    with open(args.json, "w") as f:
        json.dump(record, f, indent=2)
        f.write("\n")


if __name__ == "__main__":
    main()
