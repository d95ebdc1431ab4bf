"""Speed of the contact plant against its reduced-model twin, measured in the same run.

`paper-contact` (the robot file as a Drake MultibodyPlant with wheel-ground contact) and
`paper-contact-reduced` (the same scenario on Eq. 7) run alternately `--repeat` times
each; the fastest run of each is kept (noise on a shared machine only adds time).
Printed: wall time, process CPU time, real-time factor and final |e_xi| of each, the
speed ratio (contact / reduced, which must be at least 0.5; by wall time and, less
disturbed by other processes on a shared machine, by CPU time) and the ratio of the
final |e_xi| (which must be at most 2).  Written as JSON.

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


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--duration", type=float, default=20.0)
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--json", default="benchmarks/bench_contact.json")
    args = parser.parse_args()
    runs = {CONTACT: [], REDUCED: []}
    for _ in range(max(args.repeat, 1)):
        for name in runs:  # alternate, so both see the same machine
            cpu = time.process_time()
            summary = simulate(name, duration=args.duration).summary
            summary["cpu_time_s"] = time.process_time() - cpu
            runs[name].append(summary)
    best = {name: min(summaries, key=lambda s: s["wall_time_s"])
            for name, summaries in runs.items()}
    results = {
        "machine": {"python": platform.python_version(),
                    "cpu": platform.processor() or platform.machine(),
                    "cores": len(os.sched_getaffinity(0))},
        "duration_s": args.duration,
    }
    for name, s in best.items():
        results[name] = {
            "wall_time_s": s["wall_time_s"],
            "wall_time_all_runs_s": [r["wall_time_s"] for r in runs[name]],
            "cpu_time_s": min(r["cpu_time_s"] for r in runs[name]),
            "realtime_factor": s["realtime_factor"],
            "final_e_xi": s["final_e_xi"],
            "final_e_xi_norm": float(np.linalg.norm(s["final_e_xi"])),
        }
        print(f"{name:<24} wall {s['wall_time_s']:7.2f} s  cpu {results[name]['cpu_time_s']:7.2f}"
              f" s  {s['realtime_factor']:5.2f}x real time  final |e_xi| "
              f"{results[name]['final_e_xi_norm']:.3e} m")
    speed = best[REDUCED]["wall_time_s"] / best[CONTACT]["wall_time_s"]
    cpu_speed = results[REDUCED]["cpu_time_s"] / results[CONTACT]["cpu_time_s"]
    results["cpu_speed_ratio_contact_over_reduced"] = cpu_speed
    error = results[CONTACT]["final_e_xi_norm"] / results[REDUCED]["final_e_xi_norm"]
    results["speed_ratio_contact_over_reduced"] = speed
    results["final_e_xi_ratio_contact_over_reduced"] = error
    print(f"speed of the contact plant / reduced twin: {speed:.2f} by wall time, "
          f"{cpu_speed:.2f} by CPU time (must be >= 0.5); final |e_xi| ratio {error:.2f} "
          "(must be <= 2)")
    with open(args.json, "w") as f:
        json.dump(results, f, indent=2)
        f.write("\n")


if __name__ == "__main__":
    main()
