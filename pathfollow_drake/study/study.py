"""Running a study: its items that are not in the folder's table yet (and, by default,
those whose row is an error) on Dask distributed, each row streamed to the table as it
finishes, with progress, retries and a clean stop on a signal.
"""

import contextlib
import dataclasses
import logging
import math
import signal
import time
from pathlib import Path as FilePath

from ..common.errors import one_line
from ..common.signals import signals_held
from ..scenario import Scenario, load_scenario
from .definition import Study, load_study
from .items import _error_row, run_item, study_items
from .table import (
    _ROW_TEMP,
    TABLE,
    _prepare_folder,
    _probe_writable,
    _RowWriter,
    claim_folder,
    summarize,
    sync_table,
)

__all__ = ["run_study"]


def _check_items(base: Scenario, items, study: Study):
    """Every item builds (each scenario's own checks, the base's first): an invalid base
    scenario or variation value is refused before any run, with one line."""
    from ..run.simulation import _check_steps, build_diagram

    try:
        build_diagram(base)
        _check_steps(base, study.log_rate)
    except ValueError as err:
        raise ValueError(f"scenario '{study.scenario}': {one_line(err)}") from None
    for item in items:
        try:
            build_diagram(item.scenario)
        except ValueError as err:
            values = ", ".join(f"{k} = {v:g}" for k, v in item.values.items())
            raise ValueError(f"item {item.index} ({values}): {one_line(err)}") from None


def run_study(study, out, client=None, processes: int | None = None, retries: int = 2,
              progress: bool = False, on_row=None, echo=print, retry_errors: bool = True
              ) -> dict:
    """Run a study into the folder ``out`` and write its report; return the summary.

    ``study`` is a :class:`Study`, a name or a YAML file.  Every item to run and the base
    scenario are checked first (``ValueError``, one line, nothing written).  Only the ids
    not yet in the folder's table run (resume), and the ids whose row is an error unless
    ``retry_errors=False``; an item's id is a hash of its content, so after an edit of the
    base scenario or of the robot file its rows are new ones.  Items run as Dask tasks on
    ``client`` (a ``distributed.Client`` or a scheduler address), or on a temporary
    ``LocalCluster`` of ``processes`` worker processes (default one per core;
    ``processes=1`` without a client runs them here).  A task whose worker dies is
    rescheduled by Dask on another worker, at most
    ``distributed.scheduler.allowed-failures`` times (Dask's setting, default 3), then it
    is a row with the error; ``retries`` reruns a task that raised outside the run itself.

    Each row (see :func:`run_item`) is on disk as soon as it is back: one Parquet file
    ``out/study.parquet/part-<id>.parquet`` per row, renamed into place once complete, so
    ``pandas.read_parquet(out / "study.parquet")`` always reads the table, and a kill
    loses only the rows in flight.  ``on_row(row)`` is called after each row is written;
    ``progress`` shows progress on stderr (a bar on a terminal, else a line every few
    seconds).  On ``KeyboardInterrupt`` the workers are stopped quietly and the interrupt
    propagates.  At the end ``study_summary.json`` and ``study.png`` are written (see
    :func:`summarize`); the summary also has ``reused`` (rows of this study's items
    already in the table), ``ran`` (run now) and ``retried`` (of those, errors rerun).
    The folder also keeps the study's definition, ``study.json`` (a later run into the
    same folder must match it).  When the runs were cut off inside the loop's
    transient, ``echo`` gets one warning line (also the summary's ``note``).
    """
    study = load_study(study)
    out = FilePath(out)
    base = load_scenario(study.scenario)
    if study.duration > 0:
        base = dataclasses.replace(base, duration=float(study.duration))
    items = study_items(study)
    current = {item.id for item in items}
    rows = {i: e for i, e in _prepare_folder(study, out).items() if i in current}
    todo = [item for item in items if item.id not in rows
            or (retry_errors and rows[item.id] != "")]
    retried = sum(1 for item in todo if item.id in rows)
    reused = len(items) - len(todo)
    _check_items(base, todo, study)
    if echo is not None:
        echo(f"{study.name}: {len(items)} runs of {base.duration:g} s: {reused} in the table, "
             f"{len(todo)} to run" + (f" ({retried} retried after an error)" if retried else ""))
    ran = []
    _probe_writable(out)
    claim_folder(study, out)  # before any run: a second study into the folder is refused
    for stale in (out / TABLE).glob("part-*.parquet.tmp"):
        stale.unlink()  # an unfinished part of an older version of the package: unreadable
    sync_table(out, current)  # the table: this study's current rows only
    if todo:
        for stale in out.glob(_ROW_TEMP + "*"):
            stale.unlink(missing_ok=True)  # rows a killed run was writing
        writer = _RowWriter(study, out)
        bar = _study_progress(len(items), reused, base.duration) if progress else None

        def write(row):
            ran.append(row["id"])
            if bar is not None:
                bar.update(reused + len(ran))  # a run done: its row follows at once
            writer.write(row)
            if on_row is not None:
                on_row(row)

        try:
            _execute(study, todo, write, client, processes, retries, echo, bar)
        finally:
            if bar is not None:
                bar.close()
    summary = summarize(study, out)
    summary.update(reused=reused, ran=len(ran), retried=retried)
    if summary.get("note") and echo is not None:
        echo(f"warning: {summary['note']}")
    return summary


def _study_progress(total, reused, duration):
    """Runs done of ``total`` (``reused`` of them from the table), the simulated time they
    make (``duration`` each), runs per minute and the ETA."""
    from ..common.console import Progress, eta

    def line(done, total, rate, elapsed):
        return (f"  {done:.0f} of {total:.0f} runs done ({done * duration:g} s simulated), "
                f"{elapsed:.0f} s, {60 * rate:.1f} runs/min, {eta(done, total, rate)}")

    return Progress(total, line, unit="run", initial=reused,
                    bar_format="  {n:.0f} of {total:.0f} runs {percentage:3.0f}%|{bar}| "
                               "[{elapsed}<{remaining}, {rate_fmt}]")


def _workers_ignore_sigint() -> contextlib.AbstractContextManager:
    """Worker processes that never see Ctrl-C, while this process does at every phase.

    Ctrl-C at a terminal reaches the whole process group; only this process should act
    on it (stop the workers, one line), not each worker with its own traceback.  The
    workers are forked by multiprocessing's fork server, started here with SIGINT
    ignored for the few milliseconds its exec takes: an ignored signal stays ignored
    across exec, the fork server keeps it so, and its children (Dask's worker
    processes, ``distributed.worker.multiprocessing-method: forkserver`` for the
    cluster's life) inherit it.  This process keeps its own handler throughout, so a
    Ctrl-C while the cluster starts stops the study."""
    import threading
    from multiprocessing import forkserver

    import dask

    if threading.current_thread() is threading.main_thread():
        previous = signal.signal(signal.SIGINT, signal.SIG_IGN)
        try:
            forkserver.ensure_running()
        finally:
            signal.signal(signal.SIGINT, previous)
    return dask.config.set({"distributed.worker.multiprocessing-method": "forkserver"})


def _quiet_dask():
    """No log lines or tracebacks from Dask while it shuts down after an interrupt."""
    for name in ("distributed", "tornado", "asyncio"):
        logging.getLogger(name).setLevel(logging.CRITICAL + 1)


def _quiet_workers(dask):
    """No log lines from the worker processes of a cluster this call starts and stops: a
    worker's heartbeat fails with a traceback when the scheduler stops first, as after
    Ctrl-C.  What a run raises comes back as its row, not as a log line."""
    from distributed import WorkerPlugin

    class QuietLogs(WorkerPlugin):
        def setup(self, worker):
            _quiet_dask()

    dask.register_plugin(QuietLogs(), name="pathfollow-drake-quiet-logs")


def _execute(study, todo, write, client, processes, retries, echo, bar=None):
    if processes == 1 and client is None:
        for item in todo:
            write(run_item(item, study.convergence, study.log_rate))
        return
    from distributed import as_completed

    from ..common.kernel_cache import kernel_cache_is_cold
    from .cluster import available_cores, dask_client, warm_up

    if echo is not None and kernel_cache_is_cold():
        echo("compiling the numeric kernels, once, about 20 s")
    try:  # compile numba's kernels here, once, if their cache is cold
        warm_up(todo[0].scenario, log_rate=study.log_rate)
    except Exception:  # noqa: BLE001 - that item's own run records why
        pass
    workers = min(processes or available_cores(), len(todo))
    with contextlib.ExitStack() as stack:
        try:
            if client is None:
                stack.enter_context(_workers_ignore_sigint())
            with signals_held():  # the cluster starts whole (a signal: raised after it)
                dask = stack.enter_context(
                    dask_client(client, workers=workers, dashboard=client is None))
            if client is None:
                _quiet_workers(dask)
            if echo is not None:
                echo(f"Dask dashboard: {dask.dashboard_link}")
            if bar is not None:
                bar.update(bar.total - len(todo))  # the rate counts from here
            futures = {dask.submit(run_item, item, study.convergence, study.log_rate,
                                   key=f"run-{item.id}-{time.time_ns()}", retries=retries,
                                   pure=False): item for item in todo}
            try:
                for future in as_completed(futures):
                    try:
                        row = future.result()
                    except Exception as err:  # noqa: BLE001 - e.g. KilledWorker
                        row = _error_row(futures[future], err, math.nan)
                    write(row)
            finally:
                dask.cancel(list(futures))
        except BaseException:
            if client is None or isinstance(client, str):  # a client this call closes
                _quiet_dask()
            raise
