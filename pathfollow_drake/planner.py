"""Kinematic level: the desired profile and the kinematic planner (Eq. 27) as a system."""

from __future__ import annotations

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.polynomial import Polynomial
from pydrake.systems.framework import LeafSystem, ValueProducer
from pydrake.trajectories import PiecewisePolynomial

from .laws import as_gain_matrix, kinematic_control, kinematic_control_rate
from .path_source import FRAME_SIZE, frame_from_vector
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

    - ``state``: the robot's ``(q, z)``; with ``kinematic=True`` only ``q`` (the robot
      is velocity controlled, ``z = z_ref``).
    - ``frame``, ``xi``, ``d1``, ``singularity_margin``: from :class:`BishopPathSource`.
    - ``desired``: ``(xi_d, xi_d', xi_d'')`` (9), e.g. a ``TrajectorySource`` of
      :func:`desired_profile` with ``output_derivative_order=2``.
    - ``z_ref = L^T (L L^T)^-1 (xi_d' - Kk (xi - xi_d))``; ``z_ref_dot`` its exact time
      derivative along the actual motion; ``e_xi = xi - xi_d``; ``sigma_min_L`` the
      smallest singular value of ``L = F J*`` (Eq. 26).
    """

    def __init__(self, model: MobileManipulatorModel, Kk=100.0, kinematic: bool = False):
        LeafSystem.__init__(self)
        self.model = model
        self.Kk = as_gain_matrix(Kk, 3, "Kk")
        self.kinematic = bool(kinematic)
        n_state = model.nq if kinematic else model.nq + model.nz
        self._state = self.DeclareVectorInputPort("state", n_state)
        self._frame = self.DeclareVectorInputPort("frame", FRAME_SIZE)
        self._xi = self.DeclareVectorInputPort("xi", 3)
        self._d1 = self.DeclareVectorInputPort("d1", 1)
        self._margin = self.DeclareVectorInputPort("singularity_margin", 1)
        self._desired = self.DeclareVectorInputPort("desired", 9)
        reference_inputs = {self._state.ticket(), self._frame.ticket(), self._xi.ticket(),
                            self._margin.ticket(), self._desired.ticket()}
        self._terms = self.DeclareCacheEntry(
            "kinematic_terms",
            ValueProducer(allocate=AbstractValue.Make(object()).Clone, calc=self._calc_terms),
            reference_inputs,
        )
        self._rate = self.DeclareCacheEntry(
            "z_ref_rate",
            ValueProducer(allocate=AbstractValue.Make(object()).Clone, calc=self._calc_rate),
            {self.all_input_ports_ticket()},
        )
        nz = model.nz
        terms = {self._terms.ticket()}
        self.DeclareVectorOutputPort("z_ref", nz, lambda c, o: o.SetFromVector(
            self._terms.Eval(c).z_ref), terms)
        self.DeclareVectorOutputPort("z_ref_dot", nz, lambda c, o: o.SetFromVector(
            self._rate.Eval(c)[0]), {self._rate.ticket()})
        self.DeclareVectorOutputPort("e_xi", 3, lambda c, o: o.SetFromVector(
            self._terms.Eval(c).e_xi), terms)
        self.DeclareVectorOutputPort("sigma_min_L", 1, lambda c, o: o.SetAtIndex(
            0, self._terms.Eval(c).sigma_min_L), terms)

    def _calc_terms(self, context, value):
        q = self._state.Eval(context)[: self.model.nq]
        value.set_value(kinematic_control(
            self.model, q, frame_from_vector(self._frame.Eval(context)),
            self._xi.Eval(context), self._margin.Eval(context)[0],
            self._desired.Eval(context), self.Kk))

    def _calc_rate(self, context, value):
        model = self.model
        terms = self._terms.Eval(context)
        x = self._state.Eval(context)
        z = terms.z_ref if self.kinematic else x[model.nq:]
        value.set_value(kinematic_control_rate(
            model, x[: model.nq], z, frame_from_vector(self._frame.Eval(context)),
            self._xi.Eval(context), self._d1.Eval(context)[0], self._margin.Eval(context)[0],
            self._desired.Eval(context), self.Kk, terms))
