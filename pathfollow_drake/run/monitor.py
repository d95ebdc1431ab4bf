"""What a run watches at every step: the path singularity, the rank of L, the plant."""

import math
import time
from dataclasses import dataclass

import numpy as np
from pydrake.systems.framework import EventStatus

from ..systems.path_source import PATH_STATE_MARGIN, PATH_STATE_XI

__all__ = ["RunMonitor", "SimulationStalled", "SimulationStopped", "StepStability"]

#: Where explicit Runge-Kutta schemes are stable on the negative real axis: a mode
#: ``x' = -r x`` stepped at ``h`` stays bounded while ``r h`` is below this.
EXPLICIT_STABILITY = {"explicit_euler": 2.0, "runge_kutta2": 2.0, "runge_kutta3": 2.51,
                      "bogacki_shampine3": 2.51, "runge_kutta5": 3.31}
#: Rates above this (rad/s or m/s) mean the state blew up, whatever the robot.
BLOW_UP_RATE = 1e3


class SimulationStopped(ValueError):
    """The monitor stopped a run (singularity margin or rank of L too small, the state
    blew up, or the contact plant tipped over).  ``result``: the
    :class:`~pathfollow_drake.run.results.Result` of the run up to the stop (None when the
    run failed before it had one)."""

    def __init__(self, message, result=None):
        super().__init__(message)
        self.result = result


class SimulationStalled(SimulationStopped):
    """The progress stalled: ``kappa`` stayed below :data:`STALLED_KAPPA` for
    ``limits.stall_time`` (the path cannot be followed within the limits)."""


#: Progress below this counts as stalled.
STALLED_KAPPA = 1e-3
#: A fixed step whose ``rate * step`` is below this fraction of the scheme's bound is
#: well inside the stable range: a blow-up then is not the step's.
CLOSE_TO_BOUND = 0.7

#: A path error above this (m) that does not fall while a joint sits at a stop counts
#: as stalled.
STALLED_ERROR = 0.01


@dataclass
class StepStability:
    """Whether the simulator's fixed step is stable for the loop's stiffest mode.

    ``rate`` (1/s) is the fastest decay rate of the closed loop, ``what`` names it (the
    largest eigenvalue of ``Q*(q0)^-1 Kd`` for the dynamic plant: on the sliding surface
    the velocity error obeys ``Q* e_z' = -Kd e_z``; ``Kk`` for the kinematic plant,
    Eq. 28); an explicit ``scheme`` at the fixed ``step`` is stable while
    ``rate * step`` stays below :data:`EXPLICIT_STABILITY` of it.  ``rate`` None (a
    discrete plant, error control, an implicit scheme): nothing to say."""

    scheme: str
    step: float
    rate: float | None
    what: str = ""
    #: how far the end-effector starts from the path, m (None: not known)
    start_distance: float | None = None

    @property
    def bound(self) -> float | None:
        """The largest stable ``rate * step`` of the scheme (None: not an explicit one)."""
        return EXPLICIT_STABILITY.get(self.scheme)

    @property
    def unstable(self) -> bool:
        """Whether the step is too long for the stiffest mode."""
        return self.rate is not None and self.bound is not None and \
            self.rate * self.step >= self.bound

    def message(self, t: float, seen: str) -> str:
        """The one-line reason of a blow-up at ``t`` (``seen``: what showed it)."""
        text = f"the state blew up at t = {t:.3f} s ({seen})"
        if self.rate is None or self.bound is None:
            return text + ": use a smaller simulator.max_step_size or lower gains"
        limit = self.bound / self.rate
        mode = (f"the loop's stiffest mode ({self.what} = {self.rate:.4g}/s; {self.scheme} is "
                f"stable below {self.bound:g} / {self.rate:.4g} = {limit * 1e3:.3g} ms)")
        if self.rate * self.step < CLOSE_TO_BOUND * self.bound:  # the step is not the cause
            start = "" if self.start_distance is None else (
                f"; the end-effector starts {self.start_distance:.3g} m from the path: place "
                "the path near it (MobileManipulatorModel.ee_position(q0)) or lower Kk")
            return (f"{text}: not the fixed step simulator.max_step_size = "
                    f"{self.step * 1e3:g} ms, well inside {mode}{start}")
        verdict = "too long" if self.unstable else "close to the limit"
        return (f"{text}: the fixed step simulator.max_step_size = {self.step * 1e3:g} ms is "
                f"{verdict} for {mode}: use a step below {limit * 1e3:.3g} ms or lower gains")


class RunMonitor:
    """A ``Simulator`` monitor for a built loop (``simulator.set_monitor(monitor)``).

    After every step it reads the singularity margin ``1 - k1 d2 - k2 d3`` (from the
    path source's ``path_state``, the vector the planner reads) and the smallest
    singular value of ``L``, keeps their minima (``min_margin``, ``min_sigma_L``), and
    ends the run with ``ReachedTermination`` when one falls below its threshold
    (``simulation.min_singularity_margin``, ``simulation.min_sigma_L``) or when the
    plant kind's own check (``plant_check(t)``, e.g. tipping) says why; ``why`` is then
    the one-line reason.  ``progress(t, wall_s)`` is called about once per wall second.
    A singularity, a rank loss or an error inside the run is reported as a blow-up of
    the state (:meth:`blow_up`) when the plant's ``state_port`` (its last ``rates``
    entries the rates) is not finite or moves faster than :data:`BLOW_UP_RATE`, or when
    the step is unstable for the loop (``stability``).  With the planner's
    ``progress_scale`` (a loop with limits), a progress below :data:`STALLED_KAPPA`, or
    a path error above :data:`STALLED_ERROR` with a joint at a stop of ``limits``, for
    ``stall_time`` seconds while the path error does not even halve stops the run too
    (``stalled`` is then True), naming the arc length reached and the joints at their
    stops.
    """

    def __init__(self, diagram, controller, root_context, thresholds, plant_check=None,
                 progress=None, stability: StepStability | None = None, state_port=None,
                 rates: int = 0, limits=None, stall_time: float = math.inf):
        self._diagram = diagram
        self._limits = limits
        self._stall_time = stall_time
        self._kappa = (controller.GetOutputPort("progress_scale")
                       if controller.HasOutputPort("progress_scale") else None)
        self._e_xi = controller.GetOutputPort("e_xi")
        self._z_ref = controller.GetOutputPort("z_ref")
        self._watch_stall = math.isfinite(stall_time) and (
            self._kappa is not None or (limits is not None and limits.has_position))
        self._stalled_since, self._errors = None, []
        self.stalled = False
        self._root = root_context
        self.stability = stability
        self._state_port = state_port
        self._source_context = controller.path_source.GetMyContextFromRoot(root_context)
        self._path_state = controller.path_source.GetOutputPort("path_state")
        self._ctrl_context = controller.GetMyContextFromRoot(root_context)
        self._rank = controller.GetOutputPort("sigma_min_L")
        self._task = ("the stacked task [L; L_o] (position and orientation)"
                      if controller.HasOutputPort("e_R") else "L")
        self._thresholds = thresholds
        self._plant_check = plant_check
        self._nz = rates  # the trailing entries of the plant's state that are rates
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
        if not margin >= limits.min_singularity_margin:  # NaN included
            self.why = self.blow_up(t) or (
                f"singularity: 1 - k1 d2 - k2 d3 = {margin:.3g} fell below "
                f"{limits.min_singularity_margin:g} at t = {t:.3f} s")
        elif not sigma >= limits.min_sigma_L:
            self.why = self.blow_up(t) or (
                f"{self._task} lost rank (a kinematic singularity of the arm along the "
                f"path): smallest singular value {sigma:.3g} fell below "
                f"{limits.min_sigma_L:g} at t = {t:.3f} s")
        elif self._plant_check is not None:
            self.why = self._plant_check(t)
        if not self.why and self._watch_stall:
            self.why = self._plan_blow_up(t) or self._stall(t)
        if self.why:
            return EventStatus.ReachedTermination(self._diagram, self.why)
        if self._progress is not None and time.perf_counter() >= self._next:
            self._progress(t, time.perf_counter() - self._t_wall0)
            self._next = time.perf_counter() + 1.0
        return EventStatus.Succeeded()

    def _plan_blow_up(self, t: float) -> str | None:
        """With limits, the joints the bounds leave free can be driven ever faster near a
        singular pose: planned rates beyond :data:`BLOW_UP_RATE` end the run."""
        rate = float(np.max(np.abs(self._z_ref.Eval(self._ctrl_context))))
        if rate <= BLOW_UP_RATE:
            return None
        if self.stability is not None and self.stability.unstable:
            return self.stability.message(t, f"a planned rate of {rate:.3g}")
        return (f"the planned rates blew up at t = {t:.3f} s (|z_ref| = {rate:.3g}): the "
                f"joints the limits leave free cannot follow the path there ({self.at_stops()}); "
                "give them velocity limits (limits.joints) or a path within reach")

    def _stall(self, t: float) -> str | None:
        """Stalled: for ``stall_time`` the progress stayed below :data:`STALLED_KAPPA`, or
        the path error stayed above :data:`STALLED_ERROR` with a joint at a stop, and the
        path error did not even halve over that time (a pause of the progress while the
        robot closes a large error, as at a start far from the path, is no stall)."""
        error = float(np.linalg.norm(self._e_xi.Eval(self._ctrl_context)))
        slow = self._kappa is not None and \
            self._kappa.Eval(self._ctrl_context)[0] < STALLED_KAPPA
        blocked = not slow and error > STALLED_ERROR and bool(self._stopped_joints())
        if not (slow or blocked):
            self._stalled_since, self._errors = None, []
            return None
        if self._stalled_since is None:
            self._stalled_since = t
        self._errors.append((t, error))
        window = t - self._stall_time
        while len(self._errors) > 1 and self._errors[1][0] <= window:
            self._errors.pop(0)  # keep the sample at or before t - stall_time first
        if t - self._stalled_since < self._stall_time or error < 0.5 * self._errors[0][1]:
            return None
        self.stalled = True
        s = self._path_state.Eval(self._source_context)[PATH_STATE_XI][0]
        why = (f"kappa below {STALLED_KAPPA:g}" if slow else
               f"the path error above {STALLED_ERROR:g} m")
        return (f"progress stalled at s = {s:.3f} m: {why} since t = "
                f"{self._stalled_since:.2f} s and the path error {error:.3g} m not falling; "
                f"{self.at_stops()}")

    def _stopped_joints(self) -> list:
        """``(name, side, stop)`` of the joints at (within 1 mm or 1 mrad of) or beyond a
        stop now."""
        limits = self._limits
        if limits is None or self._state_port is None or not limits.has_position:
            return []
        q = self._state_port.Eval(self._state_port.get_system().GetMyContextFromRoot(
            self._root))[:limits.lower.size]
        names = list(limits.q_names) or [f"q[{i}]" for i in range(q.size)]
        return [(names[i], side, stop)
                for i in range(q.size)
                for side, stop in (("lower", limits.lower[i]), ("upper", limits.upper[i]))
                if np.isfinite(stop) and (q[i] - stop if side == "upper" else stop - q[i])
                > -1e-3]

    def at_stops(self) -> str:
        """The joints at or beyond a stop now, in words."""
        found = [f"{name} at its {side} stop {stop:.3f}"
                 for name, side, stop in self._stopped_joints()]
        return ", ".join(found) if found else "no joint at a stop"

    def blow_up(self, t: float) -> str | None:
        """Why the run failed if the state blew up (non-finite, rates beyond
        :data:`BLOW_UP_RATE`, or a step too long for the loop's stiffest mode), or None
        (then the failure is what it says: a singularity or a rank loss)."""
        seen = None
        if self._state_port is not None:
            x = self._state_port.Eval(self._state_port.get_system().GetMyContextFromRoot(
                self._root))
            if not np.all(np.isfinite(x)):
                seen = "the state is not finite"
            else:
                z = x[-self._nz:] if self._nz else x[:0]
                if z.size and np.max(np.abs(z)) > BLOW_UP_RATE:
                    seen = f"a rate of {np.max(np.abs(z)):.3g}"
        if seen is None and self.stability is not None and self.stability.unstable:
            seen = "the loop's stiffest mode diverges at this step"
        if seen is None:
            return None
        stability = self.stability or StepStability("", math.nan, None)
        return stability.message(t, seen)

    def explain(self, err: Exception, t: float) -> str:
        """The one-line reason of an error raised inside the run (e.g. the planner's
        rank loss): a blow-up named as such, else the error's own text."""
        from ..common.errors import one_line

        return self.blow_up(t) or f"{one_line(err)} at t = {t:.3f} s"

    def wall_time(self) -> float:
        """Wall seconds since the monitor was made (just before the run)."""
        return time.perf_counter() - self._t_wall0
