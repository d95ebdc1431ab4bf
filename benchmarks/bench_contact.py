"""Speed of the contact plant against its reduced-model twin, measured in the same run.

`paper-contact` (the robot file as a Drake MultibodyPlant with wheel-ground contact) and
`paper-contact-reduced` (the same scenario on Eq. 7) run alternately `--repeat` times
each, so that both see the same machine.  Each run is timed around the whole
``simulate`` call (diagram built, simulated, logs collected) by wall time and by process
CPU time; the fastest run of each scenario is kept for each clock separately (noise on a
shared machine only adds time).  Printed: both times, real-time factor and final
|e_xi| of each, the speed ratio contact / reduced by CPU time (less disturbed by other
processes on a shared machine) and by wall time, which must be at least 0.5, and the
ratio of the final |e_xi|, which must be at most 2.  Written as JSON.

    .venv/bin/python benchmarks/bench_contact.py [--duration 20] [--repeat 3] [--json FILE]
"""

import argparse
import json
import os
import platform
import time

import numpy as np

from pathfollow_drake import simulate

CONTACT, REDUCED = "paper-contact", "paper-contact-reduced"


def _timed(name, duration):
    wall, cpu = time.perf_counter(), time.process_time()
    summary = simulate(name, duration=duration).summary
    return summary, time.perf_counter() - wall, time.process_time() - cpu


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--duration", type=float, default=20.0)
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--json", default="benchmarks/bench_contact.json")
    args = parser.parse_args()
    runs = {CONTACT: [], REDUCED: []}
    for _ in range(max(args.repeat, 1)):
        for name in runs:  # alternate, so both see the same machine
            runs[name].append(_timed(name, args.duration))
    results = {
        "machine": {"python": platform.python_version(),
                    "cpu": platform.processor() or platform.machine(),
                    "cores": len(os.sched_getaffinity(0)),
                    "load_average_1min": os.getloadavg()[0]},
        "duration_s": args.duration,
        "repeat": max(args.repeat, 1),
    }
    for name, timed in runs.items():
        summary = timed[0][0]  # deterministic: every run ends at the same e_xi
        results[name] = {
            "wall_time_s": min(wall for _, wall, _ in timed),
            "cpu_time_s": min(cpu for _, _, cpu in timed),
            "wall_time_all_runs_s": [wall for _, wall, _ in timed],
            "cpu_time_all_runs_s": [cpu for _, _, cpu in timed],
            "realtime_factor_best": max(s["realtime_factor"] for s, _, _ in timed),
            "final_e_xi": summary["final_e_xi"],
            "final_e_xi_norm": float(np.linalg.norm(summary["final_e_xi"])),
        }
        r = results[name]
        print(f"{name:<24} wall {r['wall_time_s']:7.2f} s  cpu {r['cpu_time_s']:7.2f} s  "
              f"{r['realtime_factor_best']:5.2f}x real time  final |e_xi| "
              f"{r['final_e_xi_norm']:.3e} m")
    cpu_speed = results[REDUCED]["cpu_time_s"] / results[CONTACT]["cpu_time_s"]
    speed = results[REDUCED]["wall_time_s"] / results[CONTACT]["wall_time_s"]
    error = results[CONTACT]["final_e_xi_norm"] / results[REDUCED]["final_e_xi_norm"]
    results["cpu_speed_ratio_contact_over_reduced"] = cpu_speed
    results["speed_ratio_contact_over_reduced"] = speed
    results["final_e_xi_ratio_contact_over_reduced"] = error
    print(f"speed of the contact plant / reduced twin: {cpu_speed:.2f} by CPU time, "
          f"{speed:.2f} by wall time (must be >= 0.5); final |e_xi| ratio {error:.2f} "
          "(must be <= 2)")
    with open(args.json, "w") as f:
        json.dump(results, f, indent=2)
        f.write("\n")


if __name__ == "__main__":
    main()
