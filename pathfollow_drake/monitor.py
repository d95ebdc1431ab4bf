"""What a run watches at every step: the path singularity, the rank of L, the plant."""

import time

import numpy as np
from pydrake.systems.framework import EventStatus

from .path_source import PATH_STATE_MARGIN

__all__ = ["RunMonitor", "SimulationStopped"]


class SimulationStopped(ValueError):
    """The monitor stopped a run (singularity margin or rank of L too small, or the
    contact plant tipped over)."""


class RunMonitor:
    """A ``Simulator`` monitor for a built loop (``simulator.set_monitor(monitor)``).

    After every step it reads the singularity margin ``1 - k1 d2 - k2 d3`` (from the
    path source's ``path_state``, the vector the planner reads) and the smallest
    singular value of ``L``, keeps their minima (``min_margin``, ``min_sigma_L``), and
    ends the run with ``ReachedTermination`` when one falls below its threshold
    (``simulation.min_singularity_margin``, ``simulation.min_sigma_L``) or when the
    plant kind's own check (``plant_check(t)``, e.g. tipping) says why; ``why`` is then
    the one-line reason.  ``progress(t, wall_s)`` is called about once per wall second.
    """

    def __init__(self, diagram, controller, root_context, thresholds, plant_check=None,
                 progress=None):
        self._diagram = diagram
        self._source_context = controller.path_source.GetMyContextFromRoot(root_context)
        self._path_state = controller.path_source.GetOutputPort("path_state")
        self._ctrl_context = controller.GetMyContextFromRoot(root_context)
        self._rank = controller.GetOutputPort("sigma_min_L")
        self._thresholds = thresholds
        self._plant_check = plant_check
        self._progress = progress
        self.min_margin = np.inf
        self.min_sigma_L = np.inf
        self.why = None
        self._t_wall0 = time.perf_counter()
        self._next = self._t_wall0 + 1.0

    def __call__(self, root_context):
        margin = self._path_state.Eval(self._source_context)[PATH_STATE_MARGIN]
        sigma = self._rank.Eval(self._ctrl_context)[0]
        self.min_margin = min(self.min_margin, margin)
        self.min_sigma_L = min(self.min_sigma_L, sigma)
        t = root_context.get_time()
        limits = self._thresholds
        if margin < limits.min_singularity_margin:
            self.why = (f"singularity: 1 - k1 d2 - k2 d3 = {margin:.3g} fell below "
                        f"{limits.min_singularity_margin:g} at t = {t:.3f} s")
        elif sigma < limits.min_sigma_L:
            self.why = (f"L lost rank: smallest singular value {sigma:.3g} fell below "
                        f"{limits.min_sigma_L:g} at t = {t:.3f} s")
        elif self._plant_check is not None:
            self.why = self._plant_check(t)
        if self.why:
            return EventStatus.ReachedTermination(self._diagram, self.why)
        if self._progress is not None and time.perf_counter() >= self._next:
            self._progress(t, time.perf_counter() - self._t_wall0)
            self._next = time.perf_counter() + 1.0
        return EventStatus.Succeeded()

    def wall_time(self) -> float:
        """Wall seconds since the monitor was made (just before the run)."""
        return time.perf_counter() - self._t_wall0
