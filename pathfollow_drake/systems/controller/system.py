"""Dynamic level: the sliding-mode controller (Eqs. 31-37, 34) as a system, and its
sampling modes (:class:`ContinuousLaw`, :class:`ZeroOrderHoldLaw`,
:class:`SampledIntegralLaw`), each owning its state, caches, events and ports."""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import BasicVector, LeafSystem, ValueProducer

from ...common.errors import one_line
from ...robot import MobileManipulatorModel
from ...robot.limits import effort_vector
from ..gains import PAPER_K, PAPER_KD, PAPER_LAMBDA, as_gain_matrix
from .law import sliding_mode_law

__all__ = ["ContinuousLaw", "LawMode", "SampledIntegralLaw", "SlidingModeController",
           "ZeroOrderHoldLaw", "law_mode"]


def _object_entry(system, name, calc, tickets):
    return system.DeclareCacheEntry(
        name, ValueProducer(allocate=AbstractValue.Make(object()).Clone, calc=calc), tickets)


def _check_period(period) -> float:
    try:
        value = float(period)
    except (TypeError, ValueError):
        value = np.nan
    if not (np.isfinite(value) and value > 0):
        raise ValueError(one_line(f"sample_period must be positive, got {period}"))
    return value


@dataclass
class ContinuousLaw:
    """Continuous time: the integral ``e`` is a continuous state (``e' = e_z``, Eq. 36b)
    and ``control`` follows its inputs, the state and the gains (one cached evaluation
    of the law per context)."""

    _law: object = field(default=None, init=False, repr=False, compare=False)

    def declare(self, system: "SlidingModeController") -> None:
        nz = system.nominal.nz
        system.DeclareContinuousState(nz)
        self._law = _object_entry(
            system, "sliding_mode_law",
            lambda c, v: v.set_value(system.evaluate(
                c, c.get_continuous_state_vector().CopyToVector())),
            {system.all_input_ports_ticket(), system.xc_ticket(),
             system.all_parameters_ticket()})
        _law_ports(system, self._law)

    def integral(self, context) -> np.ndarray:
        return context.get_continuous_state_vector().CopyToVector()

    def time_derivatives(self, context, derivatives) -> None:
        derivatives.SetFromVector(self._law.Eval(context)[2])  # Eq. 36b


@dataclass
class ZeroOrderHoldLaw:
    """Sampled with a zero-order hold, as on hardware: every ``period`` seconds the law
    is evaluated, ``e`` steps by forward Euler, ``e += T e_z``, and ``control`` and
    ``sigma`` are held until the next sample (discrete state groups ``e``, held ``tau``,
    held ``sigma``; the outputs are the held groups, no Python callback between
    samples)."""

    period: float
    _e: object = field(default=None, init=False, repr=False, compare=False)
    _tau: object = field(default=None, init=False, repr=False, compare=False)
    _sigma: object = field(default=None, init=False, repr=False, compare=False)

    def declare(self, system: "SlidingModeController") -> None:
        self.period = _check_period(self.period)
        nz = system.nominal.nz
        self._e = system.DeclareDiscreteState(nz)
        self._tau = system.DeclareDiscreteState(nz)
        self._sigma = system.DeclareDiscreteState(nz)
        system.DeclarePeriodicDiscreteUpdateEvent(
            self.period, 0.0, lambda c, state: self._sample(system, c, state))
        system.DeclareStateOutputPort("control", self._tau)
        system.DeclareStateOutputPort("sigma", self._sigma)

    def integral(self, context) -> np.ndarray:
        return context.get_discrete_state(self._e).value()

    def time_derivatives(self, context, derivatives) -> None:
        pass

    def _sample(self, system, context, discrete_state):
        e = self.integral(context)
        tau, sigma, e_z = system.evaluate(context, e)
        discrete_state.set_value(self._e, e + self.period * e_z)  # Eq. 36b, forward Euler
        discrete_state.set_value(self._tau, tau)
        discrete_state.set_value(self._sigma, sigma)


@dataclass
class SampledIntegralLaw:
    """Sampled integral, law not held: ``e`` is a discrete state stepped every ``period``
    by forward Euler, ``e += T e_z`` (Eq. 36b), and ``control`` is the law at the current
    inputs, gains and sampled ``e`` whenever it is read.  For a discrete plant stepping
    at the sample period whose step is a discrete update (the contact plant: a
    MultibodyPlant with ``use_sampled_output_ports=False``) that is one evaluation per
    step, shared with the update of ``e``, and the plant's step uses the law at its own
    state, not one step late."""

    period: float
    _e: object = field(default=None, init=False, repr=False, compare=False)
    _law: object = field(default=None, init=False, repr=False, compare=False)

    def declare(self, system: "SlidingModeController") -> None:
        self.period = _check_period(self.period)
        self._e = system.DeclareDiscreteState(system.nominal.nz)
        self._law = _object_entry(
            system, "sliding_mode_law",
            lambda c, v: v.set_value(system.evaluate(c, self.integral(c))),
            {system.all_input_ports_ticket(), system.xd_ticket(),
             system.all_parameters_ticket()})
        # a discrete update, as the contact plant's step is: both are computed from the
        # same context, and share one evaluation of the law
        system.DeclarePeriodicDiscreteUpdateEvent(
            self.period, 0.0, lambda c, state: self._sample(system, c, state))
        _law_ports(system, self._law)

    def integral(self, context) -> np.ndarray:
        return context.get_discrete_state(self._e).value()

    def time_derivatives(self, context, derivatives) -> None:
        pass

    def _sample(self, system, context, discrete_state):
        e_z = self._law.Eval(context)[2]  # Eq. 36b; the evaluation the plant's step reads
        discrete_state.set_value(self._e, self.integral(context) + self.period * e_z)


LawMode = ContinuousLaw | ZeroOrderHoldLaw | SampledIntegralLaw


def law_mode(sample_period: float | None = None, hold: bool = True) -> LawMode:
    """The mode of the constructor's keywords: no period (or 0) :class:`ContinuousLaw`,
    a period with ``hold`` :class:`ZeroOrderHoldLaw`, without :class:`SampledIntegralLaw`."""
    if sample_period is None or sample_period == 0:
        return ContinuousLaw()
    return ZeroOrderHoldLaw(sample_period) if hold else SampledIntegralLaw(sample_period)


def _law_ports(system, law) -> None:
    """``control`` and ``sigma`` from a cached evaluation ``(tau, sigma, e')``."""
    nz = system.nominal.nz
    system.DeclareVectorOutputPort("control", nz, lambda c, o: o.SetFromVector(
        law.Eval(c)[0]), {law.ticket()})
    system.DeclareVectorOutputPort("sigma", nz, lambda c, o: o.SetFromVector(
        law.Eval(c)[1]), {law.ticket()})


class SlidingModeController(LeafSystem):
    """Robust tracking of the planned velocities ``z_ref`` (paper Sec. 6.2).

    .. pydrake_system::

        name: SlidingModeController
        input_ports:
        - state
        - z_ref
        - z_ref_dot
        output_ports:
        - control
        - sigma

    ``tau = B*^-1 (Qhat* z_dyn' + Chat*(q, q') z_dyn + Dhat* - Kd sigma - K sgn(sigma))``
    (Eq. 34 with ``C^gamma = 0``: Property 1 holds for the Christoffel form of ``C*``),
    ``sigma = e_z + Lambda e`` (Eq. 35), ``e' = e_z = z - z_ref`` (Eq. 36),
    ``z_dyn = z_ref - Lambda e`` (Eq. 37).  The hat quantities come from ``nominal``, the
    controller's own (possibly wrong) model of the robot.

    Parameters
    ----------
    nominal : MobileManipulatorModel
        The controller's model (overrides and dropped terms allowed).
    Kd : number, vector or matrix
        Symmetric positive-definite damping gain.
    K : number or vector
        Diagonal switching gain (non-negative; 0 removes the switching term).
    Lambda : number or vector
        Diagonal positive-definite sliding-surface gain.
    boundary_layer : float
        0 (default, the paper's law): ``sgn(sigma)``; ``phi > 0``: ``sat(sigma / phi)``,
        which removes chattering at the cost of a band ``|sigma| < phi``.
    sample_period : float, optional
        None (default): continuous time (:class:`ContinuousLaw`).  A period ``T > 0``:
        with ``hold`` (default) :class:`ZeroOrderHoldLaw`, the law evaluated every ``T``
        seconds and ``control`` held in between; with ``hold=False``
        :class:`SampledIntegralLaw`, ``e`` sampled and the law evaluated whenever
        ``control`` is read.  ``e`` is then integrated by the forward Euler rule
        ``e += T e_z``.
    effort_limits : array, optional
        The actuators' limits (``n_z``, ``inf`` where none).  With them, anti-windup by
        conditional integration (clamping; Astrom & Murray, *Feedback Systems*, 2008,
        Sec. 10.4; Astrom & Hagglund, *Advanced PID Control*, 2006, Sec. 3.5):
        ``e_i' = 0`` while ``|tau_i| >= effort_i`` and ``e_z,i`` has the sign that drives
        ``tau_i`` further into saturation (``tau_i e_z,i < 0``: the integral enters
        Eq. 34 through ``-Kd Lambda e``), else ``e_i' = e_z,i`` (Eq. 36b).  ``control``
        stays the commanded ``tau``; the plant saturates it.

    hold : bool
        With a ``sample_period``: hold ``control`` between samples (see above).
    mode : ContinuousLaw, ZeroOrderHoldLaw or SampledIntegralLaw, optional
        The sampling mode as a type, instead of ``sample_period`` and ``hold``
        (:func:`law_mode` maps those onto it); ``mode`` is this system's copy.

    Notes
    -----
    The gains are numeric parameters of the context (the constructor arguments are
    their defaults), so a running simulation may change them between steps:
    ``Kd`` is the whole ``n_z x n_z`` matrix, row-major (``n_z^2`` numbers), ``K`` and
    ``Lambda`` their diagonals (``n_z`` each), ``boundary_layer`` one number.  Use
    :meth:`set_gain` (checked like the constructor) or the indices in
    ``parameter_index``.
    """

    def __init__(self, nominal: MobileManipulatorModel, Kd=PAPER_KD, K=PAPER_K,
                 Lambda=PAPER_LAMBDA, boundary_layer: float = 0.0,
                 sample_period: float | None = None,
                 effort_limits=None, hold: bool = True, mode: LawMode | None = None):
        LeafSystem.__init__(self)
        self.nominal = nominal
        nz = nominal.nz
        self.Kd = self._gain_vector("Kd", Kd).reshape(nz, nz)
        self.K = np.diag(self._gain_vector("K", K))
        self.Lambda = np.diag(self._gain_vector("Lambda", Lambda))
        self.boundary_layer = float(self._gain_vector("boundary_layer", boundary_layer)[0])
        # the defaults of the context's parameters: Kd (row-major), diag K, diag Lambda, phi
        self.parameter_index = {
            name: self.DeclareNumericParameter(BasicVector(self._gain_vector(name, value)))
            for name, value in (("Kd", self.Kd), ("K", self.K), ("Lambda", self.Lambda),
                                ("boundary_layer", self.boundary_layer))}
        # the gains as the law takes them, recomputed only when a parameter changes
        self._gains = _object_entry(self, "gains", self._calc_gains,
                                    {self.all_parameters_ticket()})
        self._effort = effort_vector(effort_limits, nz)
        self._state = self.DeclareVectorInputPort("state", nominal.nq + nominal.nz)
        self._z_ref = self.DeclareVectorInputPort("z_ref", nz)
        self._z_ref_dot = self.DeclareVectorInputPort("z_ref_dot", nz)
        if mode is None:
            mode = law_mode(sample_period, hold)
        elif sample_period is not None or not hold:
            raise ValueError("give the sampling either as mode or as sample_period and "
                             "hold, not both")
        if not isinstance(mode, (ContinuousLaw, ZeroOrderHoldLaw, SampledIntegralLaw)):
            raise ValueError(f"mode must be a ContinuousLaw, ZeroOrderHoldLaw or "
                             f"SampledIntegralLaw, got {type(mode).__name__}")
        self.mode = replace(mode)  # this system's own copy: it holds the declared handles
        self.mode.declare(self)

    @property
    def sample_period(self) -> float | None:
        """The mode's period (None in continuous time)."""
        return getattr(self.mode, "period", None)

    def _gain_vector(self, name, value) -> np.ndarray:
        """A gain as its parameter vector, checked as the constructor checks it."""
        nz = self.nominal.nz
        if name == "Kd":
            return as_gain_matrix(value, nz, "Kd").ravel()
        if name in ("K", "Lambda"):
            return np.diag(as_gain_matrix(value, nz, name, diagonal=True,
                                          allow_zero=name == "K")).copy()
        if name == "boundary_layer":
            if np.ndim(value) != 0:
                raise ValueError(f"boundary_layer must be one number, got {value}")
            if not (np.isfinite(value) and value >= 0):
                raise ValueError(f"boundary_layer must be >= 0, got {value}")
            return np.array([float(value)])
        raise ValueError(f"SlidingModeController has no gain '{name}'")

    def set_gain(self, context, name: str, value):
        """Set gain ``name`` (``Kd``, ``K``, ``Lambda`` or ``boundary_layer``) in this
        system's ``context``, given as the constructor takes it."""
        vector = self._gain_vector(name, value)
        context.get_mutable_numeric_parameter(self.parameter_index[name]).SetFromVector(vector)

    def get_gain(self, context, name: str) -> np.ndarray:
        """Gain ``name`` in ``context``: ``Kd``, ``K``, ``Lambda`` as matrices,
        ``boundary_layer`` as a number."""
        vector = context.get_numeric_parameter(self.parameter_index[name]).value()
        if name == "Kd":
            return vector.reshape(self.nominal.nz, -1).copy()
        if name == "boundary_layer":
            return float(vector[0])
        return np.diag(vector)

    def _calc_gains(self, context, value):
        index, nz = self.parameter_index, self.nominal.nz
        value.set_value((
            context.get_numeric_parameter(index["Kd"]).value().reshape(nz, nz).copy(),
            context.get_numeric_parameter(index["K"]).value().copy(),
            context.get_numeric_parameter(index["Lambda"]).value().copy(),
            float(context.get_numeric_parameter(index["boundary_layer"]).GetAtIndex(0))))

    def evaluate(self, context, e):
        """The law (Eq. 34) at the context's inputs and gains and the integral ``e``:
        ``(tau, sigma, e')``, ``e'`` the integral's rate (Eq. 36b, with anti-windup)."""
        nominal = self.nominal
        x = self._state.Eval(context)
        nq = nominal.nq
        Kd, K, Lam, phi = self._gains.Eval(context)
        out = sliding_mode_law(
            nominal, x[:nq], x[nq:], self._z_ref.Eval(context), self._z_ref_dot.Eval(context),
            e, Kd, K, Lam, phi)
        if self._effort is None:
            return out
        tau, sigma, e_z = out
        # conditional integration: no integration into a saturated actuator
        winding = (np.abs(tau) >= self._effort) & (tau * e_z < 0)
        return tau, sigma, np.where(winding, 0.0, e_z)

    def DoCalcTimeDerivatives(self, context, derivatives):
        self.mode.time_derivatives(context, derivatives)
