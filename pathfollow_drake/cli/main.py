"""Command line: ``pathfollow-drake run``, ``study`` and ``scenarios``.

``run`` writes ``summary.json``, ``log.npz``, the four figures (with ``limits.png`` for a
run with limits and ``slip.png`` on the contact plant) and ``replay.html`` into the
output folder at the end, replacing the files of an earlier run there (see
:mod:`pathfollow_drake.run.output_folder`); a failed or interrupted run leaves nothing
behind.  ``run`` and ``study`` say what they do at once, then show progress on stderr.  Exit
status: 0 done, 1 bad input or a failed run, 2 bad arguments, 130 Ctrl-C, 143 SIGTERM
(129 SIGHUP), each interrupt with one line.
"""

import argparse
import json
import logging
import signal
import sys
import warnings
from pathlib import Path

from ..common.errors import one_line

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
    run.add_argument("--overwrite", action="store_true",
                     help="replace --out even if it holds files the package did not write")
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
    study.add_argument("--no-retry", action="store_true",
                       help="keep the rows that ended in an error (default: run them again)")
    return parser


def _fail(message) -> int:
    sys.stderr.write(f"{PROG}: error: {one_line(message)}\n")
    return 1


def _say(text: str) -> None:
    """A status line on stdout, at once (also through a pipe)."""
    sys.stdout.write(text + "\n")
    sys.stdout.flush()


class Terminated(KeyboardInterrupt):
    """SIGTERM or SIGHUP, raised in the main thread like Ctrl-C, so that every ``finally``
    runs (staging removed, a study's table closed)."""

    def __init__(self, signum):
        super().__init__(signum)
        self.signum = signum


def _on_signal(signum, frame):
    raise Terminated(signum)


def _interrupted(err: KeyboardInterrupt, what: str) -> int:
    """One line for Ctrl-C (exit 130) or SIGTERM/SIGHUP (128 + the signal's number)."""
    previous = signal.signal(signal.SIGINT, signal.SIG_IGN)  # a second Ctrl-C: no cut line
    try:
        signum = err.signum if isinstance(err, Terminated) else signal.SIGINT
        name = signal.Signals(signum).name
        sys.stderr.write(f"{PROG}: stopped by {name}; {what}\n")
        sys.stderr.flush()
    finally:
        signal.signal(signal.SIGINT, previous)
    return 128 + signum


def _format_warning(message, category, filename, lineno, line=None):
    """The package's warnings (a robot file's repaired defect, a run's warning, a
    deprecated form) as one line each; other warnings as Python shows them."""
    if category.__module__.split(".")[0] == __package__.split(".")[0]:
        return f"{category.__name__}: {one_line(message)}\n"
    return _PYTHON_FORMAT(message, category, filename, lineno, line)


_PYTHON_FORMAT = warnings.formatwarning


def main(argv=None) -> int:
    args = _parser().parse_args(argv)
    warnings.formatwarning = _format_warning
    import threading

    previous = {}
    if threading.current_thread() is threading.main_thread():  # signals reach it only
        previous = {signum: signal.signal(signum, _on_signal)
                    for signum in (signal.SIGTERM, signal.SIGHUP)}
    try:
        if args.command == "scenarios":
            from .catalog import describe

            print("\n".join(describe()))
            return 0
        # first, at once: what the command does (Drake and the kernels take seconds)
        what = args.scenario if args.command == "run" else args.study
        kind = "scenario" if args.command == "run" else "study"
        _say(f"{PROG} {args.command} {what}: loading Drake and the {kind}")
        import importlib

        from ..common.signals import signals_held, signals_outside_kernels

        # Drake's and the package's imports whole: a Ctrl-C inside a pybind11 module's
        # initialisation would make Python end by SIGINT after this command has handled
        # it; held, it is raised right after them
        with signals_held():
            importlib.import_module(".run.simulation", __package__.rpartition(".")[0])
            if args.command == "study":
                importlib.import_module(".study", __package__.rpartition(".")[0])

        with signals_outside_kernels():  # no interrupt lost inside a compiled kernel
            if args.command == "run":
                return _run(args)
            if args.command == "study":
                return _study(args)
        return _fail(f"unknown command {args.command}")  # pragma: no cover
    except KeyboardInterrupt as err:  # outside a command's own handling
        return _interrupted(err, "nothing written")
    finally:
        for signum, handler in previous.items():
            signal.signal(signum, handler)


def _run(args) -> int:
    import numpy as np

    from ..common.drake_logging import filter_package_messages
    from ..run.output_folder import OutputFolder
    from ..scenario import load_scenario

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
    try:
        folder = OutputFolder(out, overwrite=args.overwrite)  # checked before the run
    except ValueError as err:
        return _fail(err)
    try:
        written = _simulate_and_write(scenario, args, folder.staging, out)
        folder.commit(written)
    except ValueError as err:
        return _fail(err)
    except OSError as err:
        return _fail(f"cannot write to {out}: {err.strerror or err}")
    except KeyboardInterrupt as err:  # a signal held while the folder was swapped comes
        folder.discard()               # after the swap: then the run is written
        return _interrupted(err, f"results in {out}/" if folder.committed
                            else "nothing written")
    finally:
        folder.discard()
    print(f"results in {out}/: {', '.join(written)}")
    if getattr(args, "viewer", None) is not None:
        _keep_viewer_open(args.viewer)
    if getattr(args, "stopped", None) is not None:  # the outputs of the run so far, and why
        return _fail(args.stopped)
    return 0


def _run_progress(duration: float, compiles):
    """Simulated time of ``duration``, the real-time rate and the ETA."""
    from ..common.console import Progress, eta

    def line(t, total, rate, elapsed):
        return (f"  t = {t:.2f} / {total:.2f} s simulated, {rate:.2f}x real time, "
                f"{eta(t, total, rate)}")

    def idle(elapsed):
        if compiles.count:
            return f"  compiling the numeric kernels ({compiles.count} so far), {elapsed:.0f} s"
        return f"  building and starting the simulation, {elapsed:.0f} s"

    return Progress(duration, line, idle=idle, unit="s",
                    bar_format="  t = {n:6.2f} / {total:.2f} s {percentage:3.0f}%|{bar}| "
                               "[{elapsed}<{remaining}]")


def _simulate_and_write(scenario, args, staging: Path, out: Path) -> list:
    import matplotlib
    import numpy as np
    from pydrake.geometry import Meshcat, MeshcatParams

    from ..common.console import KernelCompiles
    from ..common.kernel_cache import kernel_cache_is_cold

    duration = args.duration if args.duration is not None else scenario.duration
    cold = kernel_cache_is_cold()
    _say(f"{scenario.name}: simulating {duration:g} s into {out}/"
         + ("; compiling the numeric kernels first, once, about 20 s" if cold else ""))
    matplotlib.use("Agg")  # files only
    from ..run.figures import save_figures
    from ..run.simulation import simulate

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
    if args.realtime:
        print("Live tuning: sliders for the gains, the desired speed v_d and offsets "
              "d2_d, d3_d, 'push' and 'stop' in the viewer's Controls panel")
    from ..run.monitor import SimulationStalled

    with KernelCompiles() as compiles:
        progress = _run_progress(duration, compiles)
        try:
            result = simulate(scenario, duration=args.duration, meshcat=meshcat,
                              log_rate=args.log_rate,
                              progress=lambda t, wall: progress.update(t),
                              tuning=args.realtime,
                              realtime_rate=1.0 if args.realtime else 0.0)
        except SimulationStalled as err:  # the path cannot be followed: the run so far
            result, args.stopped = err.result, err
        finally:
            progress.close()
    s = result.summary
    if "gains" in s:  # gains: {auto: true}: the computed gains, to paste into a scenario
        print(f"computed {s['gains']}")
    orientation = (f", final e_R = {np.degrees(s['final_e_R']):.3g} deg"
                   if "final_e_R" in s else "")
    print(f"{s['scenario']}: {s['duration_s']:.2f} s simulated in {s['wall_time_s']:.1f} s "
          f"({s['realtime_factor']:.2f}x real time), final |e_xi| = "
          f"{np.linalg.norm(s['final_e_xi']):.3g} m{orientation}")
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
    from ..study import DEFINITION, FIGURE, SUMMARY, TABLE, load_study, run_study

    if args.count is not None and args.count < 1:
        return _fail(f"--count must be a positive integer, got {args.count}")
    if args.duration is not None and not (args.duration > 0 and args.duration < float("inf")):
        return _fail(f"--duration must be positive, got {args.duration}")
    out = None
    try:
        study = load_study(args.study, count=args.count, duration=args.duration)
        out = Path(args.out) if args.out else Path("results") / study.name
        summary = run_study(study, out, client=args.scheduler, progress=True, echo=_say,
                            retry_errors=not args.no_retry)
    except ValueError as err:
        return _fail(err)
    except KeyboardInterrupt as err:
        where = (f"the rows finished are in {out / TABLE}; run again to resume"
                 if out is not None else "nothing written")
        return _interrupted(err, where)
    print(f"{study.name}: {summary['rows']} of {summary['count']} runs in the table "
          f"({summary['reused']} reused, {summary['ran']} run now"
          + (f", {summary['retried']} of them retried after an error" if summary['retried']
             else "")
          + f"), {summary['failed']} failed, convergence rate "
          f"{summary['convergence_rate']:.3f} ({summary['criterion']})")
    print(f"results in {out}/: {TABLE}, {SUMMARY}, {FIGURE}, {DEFINITION}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
