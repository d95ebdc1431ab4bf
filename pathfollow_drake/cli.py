"""Command line: ``pathfollow-drake run``, ``study`` and ``scenarios``.

Writes ``summary.json``, ``log.npz``, the four figures (with ``limits.png`` for a run
with limits and ``slip.png`` on the contact plant) and ``replay.html`` into the output
folder, all at once at the end (a failed run leaves nothing behind).
"""

import argparse
import json
import logging
import shutil
import sys
import tempfile
import warnings
from pathlib import Path

from .errors import one_line

__all__ = ["main"]

PROG = "pathfollow-drake"


class _Parser(argparse.ArgumentParser):
    def error(self, message):  # one line, no usage dump
        sys.stderr.write(f"{PROG}: error: {message}\n")
        raise SystemExit(2)


def _parser():
    parser = _Parser(prog=PROG, description="Robust Bishop-frame path following with Drake.")
    sub = parser.add_subparsers(dest="command", required=True)
    run = sub.add_parser("run", help="simulate a scenario and write its results")
    run.add_argument("--scenario", default="paper",
                     help="paper, paper-ideal, paper-contact, ... or a scenario YAML file "
                          "(default: paper)")
    run.add_argument("--duration", type=float, default=None,
                     help="simulated time in s (default: the scenario's)")
    run.add_argument("--out", default=None, help="output folder (default: results/<scenario>)")
    run.add_argument("--meshcat", action="store_true",
                     help="serve a live Meshcat view while running (URL printed); it "
                          "stays open after the run until Enter or Ctrl-C")
    run.add_argument("--log-rate", type=float, default=200.0,
                     help="log samples per second (default: 200)")
    run.add_argument("--realtime", action="store_true",
                     help="with --meshcat: run at real-time rate with live sliders for the "
                          "gains, the desired speed and offsets, and push/stop buttons")
    sub.add_parser("scenarios", help="list the named scenarios and studies, one line each")
    study = sub.add_parser("study", help="run a robustness study on Dask and write its report")
    study.add_argument("study", help="paper-robustness or a study YAML file")
    study.add_argument("--count", type=int, default=None, help="items (default: the study's)")
    study.add_argument("--duration", type=float, default=None,
                       help="simulated time of each run in s (default: the study's)")
    study.add_argument("--scheduler", default=None,
                       help="Dask scheduler address tcp://HOST:PORT (default: a LocalCluster "
                            "with one worker per core)")
    study.add_argument("--out", default=None, help="output folder (default: results/<study>)")
    return parser


def _fail(message) -> int:
    sys.stderr.write(f"{PROG}: error: {one_line(message)}\n")
    return 1


def _progress(total):
    def report(t, wall):
        sys.stdout.write(f"\r  t = {t:6.2f} / {total:.2f} s   wall {wall:6.1f} s")
        sys.stdout.flush()
    return report


def _format_warning(message, category, filename, lineno, line=None):
    """A robot file's repaired defect as one line (the file and the problem); other
    warnings as Python shows them."""
    from .robot import ModelFileWarning

    if issubclass(category, ModelFileWarning):
        return f"{category.__name__}: {message}\n"
    return _PYTHON_FORMAT(message, category, filename, lineno, line)


_PYTHON_FORMAT = warnings.formatwarning


def main(argv=None) -> int:
    args = _parser().parse_args(argv)
    warnings.formatwarning = _format_warning
    if args.command == "run":
        return _run(args)
    if args.command == "study":
        return _study(args)
    if args.command == "scenarios":
        from .catalog import describe

        print("\n".join(describe()))
        return 0
    return _fail(f"unknown command {args.command}")  # pragma: no cover


def _run(args) -> int:
    import numpy as np

    from .drake_logging import filter_package_messages
    from .scenarios import load_scenario

    filter_package_messages()  # the contact plant's ground: see drake_logging

    try:
        scenario = load_scenario(args.scenario)
    except ValueError as err:
        return _fail(err)
    if args.duration is not None and not (np.isfinite(args.duration) and args.duration > 0):
        return _fail(f"--duration must be positive, got {args.duration}")
    if not (np.isfinite(args.log_rate) and args.log_rate > 0):
        return _fail(f"--log-rate must be positive, got {args.log_rate}")
    if args.realtime and not args.meshcat:
        return _fail("--realtime needs --meshcat (the sliders live in the viewer)")
    out = Path(args.out) if args.out else Path("results") / scenario.name
    parent = out.parent
    try:
        parent.mkdir(parents=True, exist_ok=True)
        staging = Path(tempfile.mkdtemp(prefix=f".{out.name}-", dir=parent))
    except OSError as err:
        return _fail(f"cannot write to {out}: {err.strerror or err}")
    if out.exists() and not out.is_dir():
        shutil.rmtree(staging, ignore_errors=True)
        return _fail(f"--out {out} exists and is not a folder")
    try:
        written = _simulate_and_write(scenario, args, staging)
    except ValueError as err:
        shutil.rmtree(staging, ignore_errors=True)
        return _fail(err)
    except BaseException:
        shutil.rmtree(staging, ignore_errors=True)
        raise
    out.mkdir(exist_ok=True)
    for name in written:
        (staging / name).replace(out / name)
    shutil.rmtree(staging, ignore_errors=True)
    print(f"results in {out}/: {', '.join(written)}")
    if getattr(args, "viewer", None) is not None:
        _keep_viewer_open(args.viewer)
    return 0


def _simulate_and_write(scenario, args, staging: Path) -> list:
    import matplotlib
    import numpy as np
    from pydrake.geometry import Meshcat, MeshcatParams

    matplotlib.use("Agg")  # files only
    from .figures import save_figures
    from .simulation import simulate

    params = MeshcatParams()
    params.host = "localhost"
    if args.meshcat:
        meshcat = Meshcat(params)
        print(f"Meshcat: {meshcat.web_url()}"
              + (" (it stays open after the run until you press Enter or Ctrl-C)"
                 if _can_wait() else ""))
    else:
        params.port = 0  # any free port: the viewer is only used for the recording
        drake_log = logging.getLogger("drake")
        level = drake_log.level
        drake_log.setLevel(logging.WARNING)  # no "listening at" line for a hidden viewer
        try:
            meshcat = Meshcat(params)
        finally:
            drake_log.setLevel(level)
    duration = args.duration if args.duration is not None else scenario.duration
    progress = _progress(duration) if sys.stdout.isatty() else None
    if args.realtime:
        print("Live tuning: sliders for the gains, the desired speed v_d and offsets "
              "d2_d, d3_d, 'push' and 'stop' in the viewer's Controls panel")
    result = simulate(scenario, duration=args.duration, meshcat=meshcat,
                      log_rate=args.log_rate, progress=progress, tuning=args.realtime,
                      realtime_rate=1.0 if args.realtime else 0.0)
    if progress is not None:
        sys.stdout.write("\n")
    s = result.summary
    print(f"{s['scenario']}: {s['duration_s']:.2f} s simulated in {s['wall_time_s']:.1f} s "
          f"({s['realtime_factor']:.2f}x real time), final |e_xi| = "
          f"{np.linalg.norm(s['final_e_xi']):.3g} m")
    (staging / "summary.json").write_text(json.dumps(s, indent=2) + "\n")
    np.savez_compressed(staging / "log.npz", **result.arrays())
    figures = [p.name for p in save_figures(result, staging, path=result.path)]
    (staging / "replay.html").write_text(meshcat.StaticHtml())
    if args.meshcat:
        args.viewer = meshcat  # kept alive until _run has moved the results in place
    return ["summary.json", "log.npz", *figures, "replay.html"]


def _can_wait() -> bool:
    """Whether a person can end the wait for the viewer (stdin is a terminal)."""
    return sys.stdin is not None and sys.stdin.isatty()


def _keep_viewer_open(meshcat) -> None:
    """``--meshcat``: serve the viewer until Enter or Ctrl-C; without a terminal on
    stdin (a pipe, CI) there is nobody to press a key, so return at once."""
    if not _can_wait():
        return
    try:
        input(f"Meshcat at {meshcat.web_url()} replays the run; press Enter or Ctrl-C "
              "to exit.")
    except (KeyboardInterrupt, EOFError):
        sys.stdout.write("\n")


def _study(args) -> int:
    from .study import DEFINITION, FIGURE, SUMMARY, TABLE, load_study, run_study

    if args.count is not None and args.count < 1:
        return _fail(f"--count must be a positive integer, got {args.count}")
    if args.duration is not None and not (args.duration > 0 and args.duration < float("inf")):
        return _fail(f"--duration must be positive, got {args.duration}")
    try:
        study = load_study(args.study, count=args.count, duration=args.duration)
        out = Path(args.out) if args.out else Path("results") / study.name
        summary = run_study(study, out, client=args.scheduler, progress=True)
    except ValueError as err:
        return _fail(err)
    except KeyboardInterrupt:
        sys.stderr.write(f"{PROG}: interrupted; the rows so far are in {out / TABLE}; "
                         "run again to resume\n")
        return 130
    print(f"{study.name}: {summary['rows']} of {summary['count']} runs, "
          f"{summary['failed']} failed, convergence rate {summary['convergence_rate']:.3f} "
          f"({summary['criterion']})")
    print(f"results in {out}/: {TABLE}, {SUMMARY}, {FIGURE}, {DEFINITION}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
