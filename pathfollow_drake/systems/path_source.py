"""The path as a Drake system: the Bishop frame at the projected arc length s."""

from __future__ import annotations

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import BasicVector, EventStatus, LeafSystem, ValueProducer

from ..paths import BishopFrame, Path
from ..paths import kernels as path_kernels

__all__ = ["BishopPathSource", "DEFAULT_PROJECTION_GAIN", "FRAME_SIZE", "PATH_STATE_D1",
           "PATH_STATE_MARGIN", "PATH_STATE_SIZE", "PATH_STATE_XI", "frame_from_vector",
           "frame_to_vector", "path_state_vector"]

#: Default ``gamma`` (1/s) of the stabilised Eq. 20: ``d1`` decays as ``exp(-gamma t)``.
DEFAULT_PROJECTION_GAIN = 20.0

#: Layout of the ``frame`` port: r (3), T (3), N1 (3), N2 (3), k1, k2, dk1/ds, dk2/ds.
FRAME_SIZE = 16

#: Layout of the ``path_state`` port: the frame (:data:`FRAME_SIZE`), d1, then
#: xi = (s, d2, d3), then the margin 1 - k1 d2 - k2 d3 (as ``path_kernels.path_state``
#: writes it); ``PATH_STATE_D1``, ``PATH_STATE_XI`` and ``PATH_STATE_MARGIN`` index it.
PATH_STATE_SIZE = FRAME_SIZE + 5
PATH_STATE_D1 = FRAME_SIZE
PATH_STATE_XI = slice(FRAME_SIZE + 1, FRAME_SIZE + 4)
PATH_STATE_MARGIN = FRAME_SIZE + 4


def frame_to_vector(f: BishopFrame) -> np.ndarray:
    return np.concatenate([f.r, f.T, f.N1, f.N2, [f.k1, f.k2, f.dk1, f.dk2]])


def frame_from_vector(v) -> BishopFrame:
    v = np.asarray(v)
    return BishopFrame(v[0:3], v[3:6], v[6:9], v[9:12], v[12], v[13], v[14], v[15])


def path_state_vector(frame, d1: float, xi, margin: float) -> np.ndarray:
    """The ``path_state`` port's vector (:data:`PATH_STATE_SIZE`) from its parts; ``frame``
    a :class:`~pathfollow_drake.paths.BishopFrame` or its vector."""
    if isinstance(frame, BishopFrame):
        frame = frame_to_vector(frame)
    return np.concatenate([np.asarray(frame, dtype=float).ravel(), [float(d1)],
                           np.asarray(xi, dtype=float).ravel(), [float(margin)]])


class BishopPathSource(LeafSystem):
    """Orthogonal projection of the end-effector onto a path (paper Sec. 4).

    .. pydrake_system::

        name: BishopPathSource
        input_ports:
        - ee_position
        - ee_velocity
        output_ports:
        - frame
        - xi
        - d1
        - singularity_margin
        - path_state

    State ``s``, integrated with Eq. 20 stabilised (:func:`~.kernels.s_rate`),

    .. math:: \\dot s = (T^T \\dot p + \\gamma d_1) / (1 - k_1 d_2 - k_2 d_3),

    which keeps ``d1 = <T, p - r> = 0``: on ``d1 = 0`` it is Eq. 20 exactly, and off it
    ``d1' = -gamma d1``, a Baumgarte-type stabilisation of the projection constraint
    (Eq. 16), so the integration error of ``s`` decays instead of growing with time.
    ``s(0)``: the given ``s0``, or, when ``s0`` is None, ``path.project(p(0))`` computed
    when the simulator initializes.

    ``s`` is a continuous state; with a ``sample_period`` ``h`` it is a discrete state
    instead, stepped every ``h`` by explicit Euler, ``s += h s'``, from the inputs at
    the step (for a loop of discrete systems stepping together, e.g. the contact plant
    with a law sampled at its step: the step reuses the frame the law was planned with,
    and the loop has no continuous state left to integrate).

    - ``frame``: the Bishop frame at ``s`` (layout in :data:`FRAME_SIZE`);
    - ``xi``: ``(s, d2, d3)`` (Eq. 23) with ``d = S^T (p - r)`` (Eq. 15);
    - ``d1``: the tangential distance, zero up to integration error;
    - ``singularity_margin``: ``1 - k1 d2 - k2 d3``, which must stay away from 0;
    - ``path_state``: all of them in one vector (layout in :data:`PATH_STATE_SIZE`), what
      the :class:`~pathfollow_drake.systems.planner.system.KinematicPlanner` reads (one port read).

    ``projection_gain`` is ``gamma`` in 1/s (default :data:`DEFAULT_PROJECTION_GAIN`,
    20/s, a 50 ms time constant; 0 integrates Eq. 20 as the paper writes it).  Keep
    ``gamma h`` well below 1 for an explicit integrator of step ``h``.  What remains of
    ``d1`` is the integrator's own error, bounded and of its order in the step.
    """

    def __init__(self, path: Path, s0: float | None = None,
                 projection_gain: float = DEFAULT_PROJECTION_GAIN,
                 sample_period: float | None = None):
        LeafSystem.__init__(self)
        if not isinstance(path, Path):
            raise ValueError("BishopPathSource needs a pathfollow_drake.paths.Path")
        try:
            gain = float(projection_gain)
        except (TypeError, ValueError):
            gain = np.nan
        if not (np.isfinite(gain) and gain >= 0):
            raise ValueError(f"projection_gain must be >= 0, got {projection_gain}")
        self.path = path
        self.projection_gain = gain
        self._s0 = s0
        self.sample_period = None if sample_period is None else float(sample_period)
        initial = BasicVector([0.0 if s0 is None else float(s0)])
        if self.sample_period is None:
            self.DeclareContinuousState(initial)
            state_ticket = self.xc_ticket()
        else:
            if not (np.isfinite(self.sample_period) and self.sample_period > 0):
                raise ValueError(f"sample_period must be positive, got {sample_period}")
            self.DeclareDiscreteState(initial)
            state_ticket = self.xd_ticket()
            self.DeclarePeriodicDiscreteUpdateEvent(self.sample_period, 0.0, self._step_s)
        self._p = self.DeclareVectorInputPort("ee_position", 3)
        self._pdot = self.DeclareVectorInputPort("ee_velocity", 3)
        deps = {state_ticket, self._p.ticket()}
        # one entry, one vector (path_kernels.path_state): the frame at s, then d1, s, d2, d3
        # and the margin at p; the ports copy slices of it
        self._frame_cache = self.DeclareCacheEntry(
            "bishop_frame",
            ValueProducer(allocate=AbstractValue.Make(object()).Clone, calc=self._calc_frame),
            deps,
        )
        cache = self._frame_cache
        self.DeclareVectorOutputPort("frame", FRAME_SIZE, lambda c, o: o.SetFromVector(
            cache.Eval(c)[:FRAME_SIZE]), deps)
        self.DeclareVectorOutputPort("xi", 3, lambda c, o: o.SetFromVector(
            cache.Eval(c)[PATH_STATE_XI]), deps)
        self.DeclareVectorOutputPort("d1", 1, lambda c, o: o.SetAtIndex(
            0, cache.Eval(c)[PATH_STATE_D1]), deps)
        self.DeclareVectorOutputPort("singularity_margin", 1, lambda c, o: o.SetAtIndex(
            0, cache.Eval(c)[PATH_STATE_MARGIN]), deps)
        self.DeclareVectorOutputPort("path_state", PATH_STATE_SIZE, lambda c, o: o.SetFromVector(
            cache.Eval(c)), deps)
        if s0 is None:
            self.DeclareInitializationUnrestrictedUpdateEvent(self._initialize_s)

    def _initialize_s(self, context, state):
        s0 = self.path.project(self._p.Eval(context))
        if self.sample_period is None:
            state.get_mutable_continuous_state().SetFromVector([s0])
        else:
            state.get_mutable_discrete_state().set_value(0, [s0])
        return EventStatus.Succeeded()

    def _calc_frame(self, context, value):
        if self.sample_period is None:
            s = context.get_continuous_state_vector()[0]
        else:
            s = context.get_discrete_state(0).GetAtIndex(0)
        # the frame at s; d = S^T (p - r) (Eq. 15) and the margin 1 - k1 d2 - k2 d3 (Eq. 20)
        value.set_value(self.path.source_vector(s, self._p.Eval(context)))

    def _s_rate(self, context) -> float:
        return path_kernels.path_state_rate(self._frame_cache.Eval(context),
                                            self._pdot.Eval(context),
                                       self.projection_gain)  # Eq. 20, stabilised

    def _step_s(self, context, discrete_state):
        s = context.get_discrete_state(0).GetAtIndex(0)
        discrete_state.set_value(0, [s + self.sample_period * self._s_rate(context)])

    def eval_frame(self, context) -> BishopFrame:
        """The Bishop frame at the current s."""
        return frame_from_vector(self._frame_cache.Eval(context)[:FRAME_SIZE])

    def DoCalcTimeDerivatives(self, context, derivatives):
        if self.sample_period is None:
            derivatives.get_mutable_vector().SetAtIndex(0, self._s_rate(context))
