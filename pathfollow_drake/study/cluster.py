"""Runs in parallel: sweeps of scenarios on Dask distributed."""

import contextlib
import logging
import os

import numpy as np

from ..common.errors import one_line
from ..paths import Path
from ..run.simulation import simulate
from ..scenario import Scenario, load_scenario

__all__ = ["LOOPBACK", "available_cores", "dask_client", "simulate_many", "warm_up"]

#: The address a local cluster's scheduler, workers and dashboard listen on.
LOOPBACK = "127.0.0.1"


def available_cores() -> int:
    """The CPUs this process may use."""
    if hasattr(os, "sched_getaffinity"):
        return len(os.sched_getaffinity(0))
    return os.cpu_count() or 1


def warm_up(scenario, log_rate: float = 200.0, path: Path | None = None) -> None:
    """A 2 ms run of ``scenario`` in this process: it compiles numba's kernels if their
    cache is cold, so that worker processes on this machine load them from the cache
    instead of each compiling them (about 15 s)."""
    simulate(scenario, 2e-3, log_rate=log_rate, path=path)


@contextlib.contextmanager
def dask_client(client=None, workers: int | None = None, dashboard: bool = False):
    """A Dask ``distributed.Client``: the one given, or a temporary ``LocalCluster``.

    ``client`` may be a ``Client`` (used as is, left open), a scheduler address
    (``tcp://HOST:PORT``: connected for the block) or None: a ``LocalCluster`` of
    ``workers`` worker processes (default: one per core), one thread each, closed at the
    end of the block, all listening on loopback only; its dashboard is served only with
    ``dashboard=True``.
    """
    from distributed import Client, LocalCluster

    if isinstance(client, Client):
        yield client
        return
    if client is not None:
        if not isinstance(client, str):
            raise ValueError(f"client must be a distributed.Client or a scheduler address, "
                             f"got {client!r}")
        try:
            connected = Client(client, timeout="10s")
        except Exception as err:  # noqa: BLE001 - OSError, TimeoutError, ValueError
            raise ValueError(f"cannot connect to the Dask scheduler {client}: "
                             f"{one_line(err)}") from None
        with connected:
            yield connected
        return
    workers = workers or available_cores()
    # everything on loopback: the scheduler, the workers and the dashboard (Dask's own
    # default for a dashboard address ":0" is every interface)
    cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                           host=LOOPBACK,
                           dashboard_address=f"{LOOPBACK}:0" if dashboard else None,
                           silence_logs=logging.ERROR)
    with cluster, Client(cluster) as local:
        yield local


def simulate_many(scenarios, duration: float | None = None, processes: int | None = None,
                  log_rate: float = 200.0, path: Path | None = None,
                  client=None) -> list:
    """Run several scenarios in parallel on Dask distributed (a sweep over gains or model
    errors).

    Each item is what :func:`simulate` takes: a name, a YAML file or a :class:`Scenario`
    (e.g. ``dataclasses.replace`` of a loaded one).  Every item runs as
    ``simulate(item, duration, log_rate=log_rate, path=path)`` as one Dask task, and the
    results come back in the order of the items, equal bit for bit to runs in this
    process.  ``client`` is a ``distributed.Client`` (or a scheduler address) of a cluster
    whose workers have the package installed; when None, a temporary ``LocalCluster``
    runs ``processes`` worker processes (default: one per core, at most one per item),
    one thread each.  ``processes=1`` without a client runs the items here, one after the
    other.  A ``path`` goes to the workers by cloudpickle (a ``ParametricCurve`` of a
    lambda does too).  Drake's ``MonteCarloSimulation`` runs serially from Python, hence
    Dask.

    All items are loaded and checked before any run starts.  A run that fails raises its
    ``ValueError`` (e.g. :class:`SimulationStopped`) with the item's index and name; the
    runs not yet finished are cancelled.  Local workers are started by ``spawn``: from a
    script, call this under ``if __name__ == "__main__":``.
    """
    if isinstance(scenarios, (str, os.PathLike, Scenario)):
        scenarios = [scenarios]
    loaded = [load_scenario(item) for item in scenarios]
    if duration is not None and not (np.isfinite(duration) and duration > 0):
        raise ValueError(f"duration must be positive, got {duration}")
    if not (np.isfinite(log_rate) and log_rate > 0):
        raise ValueError(f"log rate must be positive, got {log_rate}")
    if processes is None:
        processes = available_cores()
    if isinstance(processes, bool) or not isinstance(processes, int) or processes < 1:
        raise ValueError(f"processes must be a positive integer, got {processes!r}")
    processes = min(processes, max(len(loaded), 1))
    if path is not None and not isinstance(path, Path):
        raise ValueError("path must be a pathfollow_drake.paths.Path")
    in_process = processes == 1 and client is None
    if path is not None and not in_process:
        import cloudpickle

        try:
            cloudpickle.dumps(path)
        except Exception as err:  # noqa: BLE001 - pickle raises several kinds
            raise ValueError(f"the path cannot be sent to worker processes ({err}); "
                             "use processes=1") from None

    def failed(k, err):
        message = f"scenario {k} ('{loaded[k].name}'): {err}"
        try:
            return type(err)(message)
        except Exception:  # noqa: BLE001 - a subclass with another signature
            return ValueError(message)

    if in_process:
        results = []
        for k, scenario in enumerate(loaded):
            try:
                results.append(simulate(scenario, duration, log_rate=log_rate, path=path))
            except ValueError as err:
                raise failed(k, err) from None
        return results
    try:  # compile numba's kernels here, once, if their cache is cold
        warm_up(loaded[0], log_rate=log_rate, path=path)
    except ValueError as err:
        raise failed(0, err) from None
    with dask_client(client, workers=processes) as dask:
        futures = [dask.submit(simulate, scenario, duration, log_rate=log_rate, path=path,
                               pure=False) for scenario in loaded]
        results = []
        try:
            for k, future in enumerate(futures):
                try:
                    results.append(future.result())
                except ValueError as err:
                    raise failed(k, err) from None
        finally:
            dask.cancel(futures)
    return results
