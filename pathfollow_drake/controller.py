"""Dynamic level: the sliding-mode controller (Eqs. 31-37, 34) as a system."""

from __future__ import annotations

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import BasicVector, LeafSystem, ValueProducer

from .laws import as_gain_matrix, sliding_mode_law
from .limits import effort_vector
from .robot import MobileManipulatorModel

__all__ = ["SlidingModeController"]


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
        None (default): continuous time, the integral ``e`` is a continuous state and
        ``control`` follows its inputs.  A period ``T > 0``: the law is evaluated every
        ``T`` seconds and ``control`` held in between (zero-order hold, as on hardware);
        ``e`` is then integrated by the forward Euler rule ``e += T e_z``.
    effort_limits : array, optional
        The actuators' limits (``n_z``, ``inf`` where none).  With them, anti-windup by
        conditional integration (clamping; Astrom & Murray, *Feedback Systems*, 2008,
        Sec. 10.4; Astrom & Hagglund, *Advanced PID Control*, 2006, Sec. 3.5):
        ``e_i' = 0`` while ``|tau_i| >= effort_i`` and ``e_z,i`` has the sign that drives
        ``tau_i`` further into saturation (``tau_i e_z,i < 0``: the integral enters
        Eq. 34 through ``-Kd Lambda e``), else ``e_i' = e_z,i`` (Eq. 36b).  ``control``
        stays the commanded ``tau``; the plant saturates it.

    hold : bool
        With a ``sample_period``: True (default) holds ``control`` between samples;
        False evaluates the law from the current inputs and the sampled ``e`` whenever
        ``control`` is read.  For a discrete plant stepping at the sample period
        whose step is a discrete update (the contact plant: a MultibodyPlant with
        ``use_sampled_output_ports=False``) that is one evaluation per step, shared
        with the update of ``e``, and the plant's step uses the law at its own state,
        not one step late.

    Notes
    -----
    The gains are numeric parameters of the context (the constructor arguments are
    their defaults), so a running simulation may change them between steps:
    ``Kd`` is the whole ``n_z x n_z`` matrix, row-major (``n_z^2`` numbers), ``K`` and
    ``Lambda`` their diagonals (``n_z`` each), ``boundary_layer`` one number.  Use
    :meth:`set_gain` (checked like the constructor) or the indices in
    ``parameter_index``.
    """

    def __init__(self, nominal: MobileManipulatorModel, Kd=200.0, K=10.0, Lambda=0.1,
                 boundary_layer: float = 0.0, sample_period: float | None = None,
                 effort_limits=None, hold: bool = True):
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
        self._gains = self.DeclareCacheEntry(
            "gains", ValueProducer(allocate=AbstractValue.Make(object()).Clone,
                                   calc=self._calc_gains),
            {self.all_parameters_ticket()})
        self._effort = effort_vector(effort_limits, nz)
        self._state = self.DeclareVectorInputPort("state", nominal.nq + nominal.nz)
        self._z_ref = self.DeclareVectorInputPort("z_ref", nz)
        self._z_ref_dot = self.DeclareVectorInputPort("z_ref_dot", nz)
        self.sample_period = None if sample_period in (None, 0, 0.0) else float(sample_period)
        if self.sample_period is None:
            self.DeclareContinuousState(nz)
            self._law = self.DeclareCacheEntry(
                "sliding_mode_law",
                ValueProducer(allocate=AbstractValue.Make(object()).Clone, calc=self._calc_law),
                {self.all_input_ports_ticket(), self.xc_ticket(),
                 self.all_parameters_ticket()},
            )
            self.DeclareVectorOutputPort("control", nz, lambda c, o: o.SetFromVector(
                self._law.Eval(c)[0]), {self._law.ticket()})
            self.DeclareVectorOutputPort("sigma", nz, lambda c, o: o.SetFromVector(
                self._law.Eval(c)[1]), {self._law.ticket()})
        elif not hold:
            if not (np.isfinite(self.sample_period) and self.sample_period > 0):
                raise ValueError(f"sample_period must be positive, got {sample_period}")
            self._e = self.DeclareDiscreteState(nz)
            self._law = self.DeclareCacheEntry(
                "sliding_mode_law",
                ValueProducer(allocate=AbstractValue.Make(object()).Clone,
                              calc=self._calc_law_sampled_e),
                {self.all_input_ports_ticket(), self.xd_ticket()},
            )
            # a discrete update, as the contact plant's step is: both are computed from the
            # same context, and share one evaluation of the law
            self.DeclarePeriodicDiscreteUpdateEvent(self.sample_period, 0.0, self._sample_e)
            self.DeclareVectorOutputPort("control", nz, lambda c, o: o.SetFromVector(
                self._law.Eval(c)[0]), {self._law.ticket()})
            self.DeclareVectorOutputPort("sigma", nz, lambda c, o: o.SetFromVector(
                self._law.Eval(c)[1]), {self._law.ticket()})
        else:
            if not (np.isfinite(self.sample_period) and self.sample_period > 0):
                raise ValueError(f"sample_period must be positive, got {sample_period}")
            # discrete state groups: e, the held tau and the held sigma; the outputs are
            # the held groups themselves (no Python callback between samples)
            self._e = self.DeclareDiscreteState(nz)
            self._held_tau = self.DeclareDiscreteState(nz)
            self._held_sigma = self.DeclareDiscreteState(nz)
            self.DeclarePeriodicDiscreteUpdateEvent(self.sample_period, 0.0, self._sample)
            self.DeclareStateOutputPort("control", self._held_tau)
            self.DeclareStateOutputPort("sigma", self._held_sigma)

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

    def _evaluate(self, context, e):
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

    def _calc_law(self, context, value):
        e = context.get_continuous_state_vector().CopyToVector()
        value.set_value(self._evaluate(context, e))

    def _calc_law_sampled_e(self, context, value):
        value.set_value(self._evaluate(context, context.get_discrete_state(self._e).value()))

    def _sample_e(self, context, discrete_state):
        e = context.get_discrete_state(self._e).value()
        e_z = self._law.Eval(context)[2]  # Eq. 36b; the evaluation the plant's step reads
        discrete_state.set_value(self._e, e + self.sample_period * e_z)

    def DoCalcTimeDerivatives(self, context, derivatives):
        if self.sample_period is None:
            derivatives.SetFromVector(self._law.Eval(context)[2])  # Eq. 36b

    def _sample(self, context, discrete_state):
        e = context.get_discrete_state(self._e).value()
        tau, sigma, e_z = self._evaluate(context, e)
        discrete_state.set_value(self._e, e + self.sample_period * e_z)
        discrete_state.set_value(self._held_tau, tau)
        discrete_state.set_value(self._held_sigma, sigma)
