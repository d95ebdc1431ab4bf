"""Kinematic level: the desired profile and the kinematic planner (Eq. 27) as a system."""

from __future__ import annotations

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.polynomial import Polynomial
from pydrake.systems.framework import BasicVector, LeafSystem, ValueProducer
from pydrake.trajectories import PiecewisePolynomial

from . import kernels
from .laws import as_gain_matrix, smallest_singular_value
from .limits import JointLimits, limited_control, limited_control_rate
from .path_source import DEFAULT_PROJECTION_GAIN, FRAME_SIZE, frame_from_vector
from .robot import MobileManipulatorModel

__all__ = ["KinematicPlanner", "desired_profile"]


def desired_profile(s0: float, speed: float = 0.1, length: float = np.inf, d2: float = 0.0,
                    d3: float = 0.0, stop_time: float = 2.0) -> PiecewisePolynomial:
    """``xi_d(t) = (s_d(t), d2, d3)`` as a Drake trajectory (Eq. 55 generalized).

    ``s_d`` starts at ``s0`` and moves at ``speed``; on a finite path it stops smoothly at
    the end: ``s_d'`` falls from ``speed`` to 0 along ``v (1 - 3 x^2 + 2 x^3)``,
    ``x = (t - t1) / stop_time``, so ``s_d`` is C2 and never passes ``length``.  Feed it
    to a ``TrajectorySource(..., output_derivative_order=2)`` for the planner's
    ``desired`` port.
    """
    for name, value in (("speed", speed), ("stop_time", stop_time)):
        if not (np.isfinite(value) and value > 0):
            raise ValueError(f"desired profile: {name} must be positive, got {value}")
    for name, value in (("s0", s0), ("d2", d2), ("d3", d3)):
        if not np.isfinite(value):
            raise ValueError(f"desired profile: {name} must be finite, got {value}")

    def piece(s_coeffs):
        return np.array([[Polynomial(np.asarray(s_coeffs, dtype=float))],
                         [Polynomial(np.array([float(d2)]))],
                         [Polynomial(np.array([float(d3)]))]])

    if not np.isfinite(length):
        return PiecewisePolynomial([piece([s0, speed])], [0.0, 1e7])
    s_end = max(float(length), float(s0))
    total = s_end - s0
    brake_time = stop_time
    if speed * brake_time / 2 > total:  # too close to the end: brake over what is left
        brake_time = 2 * total / speed
    cruise = total - speed * brake_time / 2
    pieces, breaks = [], [0.0]
    if cruise > 0:
        pieces.append(piece([s0, speed]))
        breaks.append(cruise / speed)
    if brake_time > 0:
        Tb = brake_time
        pieces.append(piece([s0 + cruise, speed, 0.0, -speed / Tb**2, speed / (2 * Tb**3)]))
        breaks.append(breaks[-1] + Tb)
    pieces.append(piece([s_end]))
    breaks.append(breaks[-1] + 1.0)
    return PiecewisePolynomial(pieces, breaks)


class KinematicPlanner(LeafSystem):
    """Kinematic controller (Eq. 27): the velocity profile ``z_ref`` and its rate.

    .. pydrake_system::

        name: KinematicPlanner
        input_ports:
        - state
        - frame
        - xi
        - d1
        - singularity_margin
        - desired
        output_ports:
        - z_ref
        - z_ref_dot
        - e_xi
        - sigma_min_L
        - progress_scale (with limits)

    - ``state``: the robot's ``(q, z)``; with ``kinematic=True`` only ``q`` (the robot
      is velocity controlled, ``z = z_ref``).
    - ``frame``, ``xi``, ``d1``, ``singularity_margin``: from :class:`BishopPathSource`.
    - ``desired``: ``(xi_d, xi_d', xi_d'')`` (9), e.g. a ``TrajectorySource`` of
      :func:`desired_profile` with ``output_derivative_order=2``.
    - ``z_ref = L^T (L L^T)^-1 (xi_d' - Kk (xi - xi_d))``; ``z_ref_dot`` its exact time
      derivative along the actual motion; ``e_xi = xi - xi_d``; ``sigma_min_L`` the
      smallest singular value of ``L = F J*`` (Eq. 26); ``progress_scale`` (with
      ``limits`` only) is ``kappa``.
    - ``projection_gain``: the ``gamma`` of the :class:`BishopPathSource` that feeds it,
      so that the rate of ``s`` in ``z_ref_dot`` is the source's stabilised Eq. 20.

    With ``limits`` (a :class:`~pathfollow_drake.limits.JointLimits` with velocity
    limits or joint stops) the plan is :func:`~pathfollow_drake.limits.limited_control`,
    Eq. 27 extended: the weighted minimum-norm solution
    ``z_ref = L# w + (I - L# L) z0``, ``L# = W^-1 L^T (L W^-1 L^T)^-1``, with ``z0`` the
    push away from the stops, and progress scaling of the desired profile (Eq. 55
    extended).  The planner then owns the ``profile`` (a trajectory of
    ``(s_d, d2_d, d3_d)``, e.g. :func:`desired_profile`) and has no ``desired`` port:
    its continuous state ``(tau, kappa)`` is the profile's own time and the progress
    scale, ``tau' = kappa``, so ``xi_d = x(tau)``, ``s_d' = kappa v_d``,
    ``xi_d'' = kappa' x'(tau) + kappa^2 x''(tau)`` stay consistent and ``z_ref`` has no
    jump.  The law for ``kappa``: ``kappa' = r (kappa_max - kappa)``, ``kappa(0) = 1``,
    with ``kappa_max`` the largest value in ``[0, 1]`` that keeps every planned rate
    within ``velocity_margin`` of its limit; so ``kappa`` is in ``(0, 1]`` and returns
    to 1 when the limits allow.  Without ``limits`` the planner is exactly Eq. 27.

    ``Kk`` (a number, 3 diagonal entries or a 3x3 matrix) is the default of a numeric
    parameter of the context, the whole 3x3 matrix row-major (9 numbers), so a running
    simulation may change it between steps (:meth:`set_gain`).
    """

    def __init__(self, model: MobileManipulatorModel, Kk=100.0, kinematic: bool = False,
                 limits: JointLimits | None = None, profile: PiecewisePolynomial | None = None,
                 projection_gain: float = DEFAULT_PROJECTION_GAIN):
        LeafSystem.__init__(self)
        self.model = model
        self.Kk = as_gain_matrix(Kk, 3, "Kk")
        self.parameter_index = {"Kk": self.DeclareNumericParameter(BasicVector(self.Kk.ravel()))}
        self.kinematic = bool(kinematic)
        self.projection_gain = float(projection_gain)
        n_state = model.nq if kinematic else model.nq + model.nz
        self._state = self.DeclareVectorInputPort("state", n_state)
        self._frame = self.DeclareVectorInputPort("frame", FRAME_SIZE)
        self._xi = self.DeclareVectorInputPort("xi", 3)
        self._d1 = self.DeclareVectorInputPort("d1", 1)
        self._margin = self.DeclareVectorInputPort("singularity_margin", 1)
        self.limits = limits if limits is not None and limits.plans else None
        if self.limits is None:
            self._desired = self.DeclareVectorInputPort("desired", 9)
            calc, tickets = self._calc_plan, {self.all_input_ports_ticket(),
                                              self.all_parameters_ticket()}
        else:
            if profile is None or profile.rows() != 3 or profile.cols() != 1:
                raise ValueError("a planner with limits needs the desired profile, a "
                                 "3-vector trajectory (s_d, d2_d, d3_d)")
            self.profile = profile
            self.DeclareContinuousState(BasicVector([0.0, 1.0]))  # (tau, kappa)
            calc, tickets = self._calc_limited_plan, {self.all_input_ports_ticket(),
                                                      self.all_parameters_ticket(),
                                                      self.xc_ticket()}
        # Eq. 27 and its rate in one pass: they share L, J*, (L L^T) and the port reads
        self._plan = self.DeclareCacheEntry(
            "kinematic_plan",
            ValueProducer(allocate=AbstractValue.Make(object()).Clone, calc=calc),
            tickets,
        )
        nz = model.nz
        plan = {self._plan.ticket()}
        if self.limits is None:
            # the plan is one vector (z_ref, z_ref', e_xi, sigma_min(L), ok): the ports
            # copy slices of it
            self.DeclareVectorOutputPort("z_ref", nz, lambda c, o: o.SetFromVector(
                self._plan.Eval(c)[:nz]), plan)
            self.DeclareVectorOutputPort("z_ref_dot", nz, lambda c, o: o.SetFromVector(
                self._plan.Eval(c)[nz:2 * nz]), plan)
            self.DeclareVectorOutputPort("e_xi", 3, lambda c, o: o.SetFromVector(
                self._plan.Eval(c)[2 * nz:2 * nz + 3]), plan)
            self.DeclareVectorOutputPort("sigma_min_L", 1, lambda c, o: o.SetAtIndex(
                0, self._plan.Eval(c)[2 * nz + 3]), plan)
        else:
            self.DeclareVectorOutputPort("z_ref", nz, lambda c, o: o.SetFromVector(
                self._plan.Eval(c)[0].z_ref), plan)
            self.DeclareVectorOutputPort("z_ref_dot", nz, lambda c, o: o.SetFromVector(
                self._plan.Eval(c)[1]), plan)
            self.DeclareVectorOutputPort("e_xi", 3, lambda c, o: o.SetFromVector(
                self._plan.Eval(c)[0].e_xi), plan)
            self.DeclareVectorOutputPort("sigma_min_L", 1, self._calc_sigma_min_L, plan)
            self.DeclareVectorOutputPort("progress_scale", 1, lambda c, o: o.SetAtIndex(
                0, c.get_continuous_state_vector()[1]), {self.xc_ticket()})

    def set_gain(self, context, name: str, value):
        """Set gain ``name`` (``Kk``) in this system's ``context``, given as the
        constructor takes it."""
        if name not in self.parameter_index:
            raise ValueError(f"KinematicPlanner has no gain '{name}'")
        context.get_mutable_numeric_parameter(self.parameter_index[name]).SetFromVector(
            as_gain_matrix(value, 3, name).ravel())

    def get_gain(self, context, name: str) -> np.ndarray:
        """Gain ``name`` (``Kk``) in ``context`` as a 3x3 matrix."""
        return context.get_numeric_parameter(self.parameter_index[name]).value().reshape(
            3, 3).copy()

    def _Kk(self, context) -> np.ndarray:
        return context.get_numeric_parameter(self.parameter_index["Kk"]).value().reshape(3, 3)

    def _calc_plan(self, context, value):
        model = self.model
        x = self._state.Eval(context)
        _, Jw, Jv, Gb = model.kinematics(x[: model.nq])  # shared with the plant
        # Eq. 27 and its exact rate (kernels.kinematic_plan)
        out = kernels.kinematic_plan(
            Jw, Jv, Gb, self._frame.Eval(context), self._xi.Eval(context),
            self._d1.Eval(context)[0], self._margin.Eval(context)[0],
            self._desired.Eval(context), self._Kk(context), x[model.nq:], not self.kinematic,
            self.projection_gain)
        if out[-1] == 0.0:
            raise ValueError("L = F J* lost rank: L L^T is singular (Eq. 27)")
        value.set_value(out)

    def _calc_limited_plan(self, context, value):
        model = self.model
        x = self._state.Eval(context)
        q = x[: model.nq]
        tau, kappa = context.get_continuous_state_vector().CopyToVector()
        profile = np.concatenate([self.profile.value(tau)[:, 0],
                                  self.profile.EvalDerivative(tau, 1)[:, 0],
                                  self.profile.EvalDerivative(tau, 2)[:, 0]])
        frame = frame_from_vector(self._frame.Eval(context))
        xi = self._xi.Eval(context)
        margin = self._margin.Eval(context)[0]
        Kk = self._Kk(context)
        terms = limited_control(model, q, frame, xi, margin, profile, kappa, Kk,
                                self.limits)  # Eq. 27 extended
        z = terms.z_ref if self.kinematic else x[model.nq:]
        z_ref_dot, _ = limited_control_rate(model, q, z, frame, xi, self._d1.Eval(context)[0],
                                            margin, Kk, terms, gamma=self.projection_gain)
        value.set_value((terms, z_ref_dot))

    def _calc_sigma_min_L(self, context, output):
        L = self._plan.Eval(context)[0].L
        output.SetAtIndex(0, smallest_singular_value(L @ L.T))

    def DoCalcTimeDerivatives(self, context, derivatives):
        if self.limits is not None:
            kappa = context.get_continuous_state_vector()[1]
            derivatives.get_mutable_vector().SetFromVector(
                [kappa, self._plan.Eval(context)[0].kappa_dot])  # tau' = kappa
