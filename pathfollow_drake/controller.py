"""Dynamic level: the sliding-mode controller (Eqs. 31-37, 34) as a system."""

from __future__ import annotations

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import LeafSystem, ValueProducer

from .laws import as_gain_matrix, sliding_mode_control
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
    hold : bool
        With a ``sample_period``: True (default) holds ``control`` between samples;
        False evaluates the law from the current inputs and the sampled ``e`` whenever
        ``control`` is read.  For a discrete plant stepping at the sample period
        (the contact plant) that is one evaluation per step, shared with the update of
        ``e``, and the plant's step uses the law at its own state, not one step late.
    """

    def __init__(self, nominal: MobileManipulatorModel, Kd=200.0, K=10.0, Lambda=0.1,
                 boundary_layer: float = 0.0, sample_period: float | None = None,
                 hold: bool = True):
        LeafSystem.__init__(self)
        self.nominal = nominal
        nz = nominal.nz
        self.Kd = as_gain_matrix(Kd, nz, "Kd")
        self.K = as_gain_matrix(K, nz, "K", diagonal=True, allow_zero=True)
        self.Lambda = as_gain_matrix(Lambda, nz, "Lambda", diagonal=True)
        self._K_diag, self._Lambda_diag = np.diag(self.K).copy(), np.diag(self.Lambda).copy()
        if not (np.isfinite(boundary_layer) and boundary_layer >= 0):
            raise ValueError(f"boundary_layer must be >= 0, got {boundary_layer}")
        self.boundary_layer = float(boundary_layer)
        self._state = self.DeclareVectorInputPort("state", nominal.nq + nominal.nz)
        self._z_ref = self.DeclareVectorInputPort("z_ref", nz)
        self._z_ref_dot = self.DeclareVectorInputPort("z_ref_dot", nz)
        self.sample_period = None if sample_period in (None, 0, 0.0) else float(sample_period)
        if self.sample_period is None:
            self.DeclareContinuousState(nz)
            self._law = self.DeclareCacheEntry(
                "sliding_mode_law",
                ValueProducer(allocate=AbstractValue.Make(object()).Clone, calc=self._calc_law),
                {self.all_input_ports_ticket(), self.xc_ticket()},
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
            # an unrestricted update, as a discrete MultibodyPlant's step is: both run from
            # the same context, and share one evaluation of the law
            self.DeclarePeriodicUnrestrictedUpdateEvent(self.sample_period, 0.0, self._sample_e)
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

    def _evaluate(self, context, e):
        nominal = self.nominal
        x = self._state.Eval(context)
        return sliding_mode_control(
            nominal, x[: nominal.nq], x[nominal.nq:], self._z_ref.Eval(context),
            self._z_ref_dot.Eval(context), e, self.Kd, self._K_diag, self._Lambda_diag,
            self.boundary_layer)

    def _calc_law(self, context, value):
        e = context.get_continuous_state_vector().CopyToVector()
        value.set_value(self._evaluate(context, e))

    def _calc_law_sampled_e(self, context, value):
        value.set_value(self._evaluate(context, context.get_discrete_state(self._e).value()))

    def _sample_e(self, context, state):
        e = context.get_discrete_state(self._e).value()
        e_z = self._law.Eval(context)[2]  # Eq. 36b; the evaluation the plant's step reads
        state.get_mutable_discrete_state(self._e).SetFromVector(e + self.sample_period * e_z)

    def DoCalcTimeDerivatives(self, context, derivatives):
        if self.sample_period is None:
            derivatives.get_mutable_vector().SetFromVector(self._law.Eval(context)[2])  # Eq. 36b

    def _sample(self, context, discrete_state):
        e = context.get_discrete_state(self._e).value()
        tau, sigma, e_z = self._evaluate(context, e)
        discrete_state.get_mutable_vector(self._e).SetFromVector(e + self.sample_period * e_z)
        discrete_state.get_mutable_vector(self._held_tau).SetFromVector(tau)
        discrete_state.get_mutable_vector(self._held_sigma).SetFromVector(sigma)
