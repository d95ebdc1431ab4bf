"""Kinematic level: the desired profile and the kinematic planner (Eq. 27) as a system."""

from __future__ import annotations

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.polynomial import Polynomial
from pydrake.systems.framework import BasicVector, LeafSystem, ValueProducer
from pydrake.trajectories import PiecewisePolynomial

from ...robot import MobileManipulatorModel
from ...robot.limits import JointLimits
from ..gains import PAPER_KK, as_gain_matrix
from ..path_source import (
    DEFAULT_PROJECTION_GAIN,
    FRAME_SIZE,
    PATH_STATE_D1,
    PATH_STATE_MARGIN,
    PATH_STATE_SIZE,
    PATH_STATE_XI,
)
from . import kernels, orientation_kernels
from .orientation import OrientationTask

_IDENTITY = np.eye(3)

__all__ = ["KinematicPlanner", "desired_profile", "plan_table"]


def plan_table(limits: JointLimits) -> tuple[np.ndarray, np.ndarray]:
    """``(limits, options)`` as :func:`~.kernels.kinematic_plan` takes them: rows
    ``W^-1``, the joints' stops (``q[3:]``), the velocity and the acceleration limits
    (``kernels.LIMIT_*``); the cost's margin and gain (0 without stops), the velocity
    margin, the rate of ``kappa``, the braking time and whether the stops are hard
    (``kernels.OPTION_*``)."""
    table = np.empty((kernels.LIMIT_ROWS, limits.velocity.size))
    table[kernels.LIMIT_W_INV] = limits.W_inverse()
    table[kernels.LIMIT_LOWER] = limits.lower[3:]
    table[kernels.LIMIT_UPPER] = limits.upper[3:]
    table[kernels.LIMIT_VELOCITY] = limits.velocity
    table[kernels.LIMIT_ACCELERATION] = limits.acceleration
    options = np.empty(6)
    options[kernels.OPTION_BRAKE_TIME] = limits.brake_time
    options[kernels.OPTION_HARD_STOPS] = 1.0 if limits.hard_stops else 0.0
    options[kernels.OPTION_COST_MARGIN] = limits.cost_margin
    options[kernels.OPTION_COST_GAIN] = limits.cost_gain if limits.has_position else 0.0
    options[kernels.OPTION_VELOCITY_MARGIN] = limits.velocity_margin
    options[kernels.OPTION_KAPPA_RATE] = limits.kappa_rate
    return table, options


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
        - path_state
        - desired (without an owned profile)
        output_ports:
        - z_ref
        - z_ref_dot
        - e_xi
        - sigma_min_L
        - progress_scale (with limits)
        - e_R (with an orientation task)
        - R_d (with an orientation task)

    - ``state``: the robot's ``(q, z)``; with ``kinematic=True`` only ``q`` (the robot
      is velocity controlled, ``z = z_ref``).
    - ``path_state``: the frame, ``d1``, ``xi`` and the singularity margin in one vector,
      the ``path_state`` port of :class:`BishopPathSource` (layout in
      :data:`~pathfollow_drake.systems.path_source.PATH_STATE_SIZE`).
    - ``desired``: ``(xi_d, xi_d', xi_d'')`` (9), e.g. a ``TrajectorySource`` of
      :func:`desired_profile` with ``output_derivative_order=2``.
    - ``z_ref = L^T (L L^T)^-1 (xi_d' - Kk (xi - xi_d))``; ``z_ref_dot`` its exact time
      derivative along the actual motion; ``e_xi = xi - xi_d``; ``sigma_min_L`` the
      smallest singular value of ``L = F J*`` (Eq. 26); ``progress_scale`` (with
      ``limits`` only) is the progress the plan uses, ``min(kappa, kappa_max)``.
    - ``orientation`` (an :class:`~pathfollow_drake.systems.planner.orientation.OrientationTask`,
      optional): the end-effector's rotation or one tool axis as well; its rows are
      stacked under those of ``L``
      (:func:`~pathfollow_drake.systems.planner.kernels.kinematic_plan`),
      ``e_R`` is the orientation error angle (rad) and ``R_d`` the desired end-effector
      rotation in the world (9, row-major).  A robot with fewer rates than the stacked
      task has rows is refused.  Its gain ``Ko`` is a numeric parameter, as ``Kk``.
    - ``projection_gain``: the ``gamma`` of the :class:`BishopPathSource` that feeds it,
      so that the rate of ``s`` in ``z_ref_dot`` is the source's stabilised Eq. 20.

    One compiled kernel computes the plan in every mode,
    :func:`~pathfollow_drake.systems.planner.kernels.kinematic_plan` (Eq. 27 with ``W = I``, ``z0 =
    0``,
    ``kappa = 1`` without limits).  With ``limits`` (a
    :class:`~pathfollow_drake.robot.limits.JointLimits` with velocity limits or joint stops)
    the plan is Eq. 27 extended: the weighted minimum-norm solution
    ``z_ref = L# w + (I - L# L) z0``, ``L# = W^-1 L^T (L W^-1 L^T)^-1``, with ``z0`` the
    push away from the stops, the velocity limits and stops as hard bounds of every rate
    (Saturation in the Null Space,
    :func:`~pathfollow_drake.systems.planner.kernels.saturate_in_null_space`)
    and the progress of the desired profile as the task scale (Eq. 55 extended).  The
    planner then owns the ``profile`` (a trajectory of ``(s_d, d2_d, d3_d)``, e.g.
    :func:`desired_profile`) and has no ``desired`` port: its continuous state
    ``(tau, kappa)`` is the profile's own time and the progress scale; the plan uses the
    progress ``p = min(kappa, kappa_max)``, ``tau' = p``, so ``xi_d = x(tau)``,
    ``s_d' = p v_d``, ``xi_d'' = p' x'(tau) + p^2 x''(tau)`` stay consistent.  The law
    for ``kappa``: ``kappa' = r (kappa_max - kappa)``, ``kappa(0) = 1``, with
    ``kappa_max`` the largest progress in ``[0, 1]`` that keeps every planned rate within
    its bounds (``velocity_margin`` of the velocity limits); it returns to 1 when the
    limits allow.  Without ``limits`` the planner is exactly Eq. 27.

    ``Kk`` (a number, 3 diagonal entries or a 3x3 matrix) is the default of a numeric
    parameter of the context, the whole 3x3 matrix row-major (9 numbers), so a running
    simulation may change it between steps (:meth:`set_gain`).

    Live profile: given a ``profile`` without ``limits``, the planner owns it too (no
    ``desired`` port), with the profile's own time ``tau`` as its continuous state.  In
    both profile-owning modes the desired speed and offsets are numeric parameters
    ``v_d``, ``d2_d``, ``d3_d`` (one number each; defaults: ``speed``, or the profile's
    ``s_d'`` at its start, and its ``d2``, ``d3`` there).  The profile is time-warped
    and shifted: with the rate ``r = v_d / v_d0`` (``v_d0`` the default) and the offsets
    ``o = (0, d2_d - d2_0, d3_d - d3_0)``,

    ``tau' = r`` (``tau' = p r`` with limits), ``xi_d = x(tau) + o``,
    ``xi_d' = tau' x'(tau)``, ``xi_d'' = tau'' x'(tau) + tau'^2 x''(tau)``

    (Eq. 55 generalised).  ``s_d`` is the integral of ``tau'``, so a change of ``v_d``
    keeps it continuous (only its rate steps) and ``v_d = 0`` stops it; a change of an
    offset is a step of ``xi_d``, which the loop removes as ``exp(-Kk t)`` (Theorem 1).
    ``tau`` never decreases (``r >= 0``) and ``x`` is only evaluated at ``tau``, so
    ``s_d`` takes only values the profile takes: on a finite path it never passes the
    end, and the profile's smooth stop is kept, traversed at the rate ``r`` (a brake of
    ``stop_time / r`` seconds, still C2 while ``r`` holds).  With the defaults
    (``r = 1``, ``o = 0``) the warp is the identity, bit for bit.
    """

    def __init__(self, model: MobileManipulatorModel, Kk=PAPER_KK, kinematic: bool = False,
                 limits: JointLimits | None = None, profile: PiecewisePolynomial | None = None,
                 projection_gain: float = DEFAULT_PROJECTION_GAIN, speed: float | None = None,
                 orientation: OrientationTask | None = None):
        LeafSystem.__init__(self)
        self.model = model
        if orientation is not None:
            orientation.check(model.nz)
        self.orientation = orientation
        self._orientation = (orientation.vector() if orientation is not None
                             else orientation_kernels.free_orientation())
        self.Kk = as_gain_matrix(Kk, 3, "Kk")
        self.parameter_index = {"Kk": self.DeclareNumericParameter(BasicVector(self.Kk.ravel()))}
        if orientation is not None:  # the orientation gain, live as Kk is
            self.parameter_index["Ko"] = self.DeclareNumericParameter(
                BasicVector([orientation.gain]))
        self.kinematic = bool(kinematic)
        self.projection_gain = float(projection_gain)
        n_state = model.nq if kinematic else model.nq + model.nz
        self._state = self.DeclareVectorInputPort("state", n_state)
        self._path_state = self.DeclareVectorInputPort("path_state", PATH_STATE_SIZE)
        self.limits = limits if limits is not None and limits.plans else None
        self.owns_profile = self.limits is not None or profile is not None
        if self.limits is not None:  # the kernel's tables (kernels.kinematic_plan)
            self._table = plan_table(self.limits)
        else:
            self._table = kernels.unlimited_table(model.nz)
        if not self.owns_profile:
            self._desired = self.DeclareVectorInputPort("desired", 9)
            tickets = {self.all_input_ports_ticket(), self.all_parameters_ticket()}
        else:
            if profile is None or profile.rows() != 3 or profile.cols() != 1:
                needs = "with limits needs" if profile is None else "needs"
                raise ValueError(f"a planner {needs} the desired profile as a 3-vector "
                                 "trajectory (s_d, d2_d, d3_d)")
            self.profile = profile
            self._declare_profile_parameters(profile, speed)
            if self.limits is None:
                self.DeclareContinuousState(BasicVector([0.0]))  # tau
            else:
                self.DeclareContinuousState(BasicVector([0.0, 1.0]))  # (tau, kappa)
            tickets = {self.all_input_ports_ticket(), self.all_parameters_ticket(),
                       self.xc_ticket()}
        # Eq. 27 and its rate in one pass: they share L, J*, (L W^-1 L^T) and the port reads
        self._plan = self.DeclareCacheEntry(
            "kinematic_plan",
            ValueProducer(allocate=AbstractValue.Make(object()).Clone, calc=self._calc_plan),
            tickets,
        )
        nz = model.nz
        tail = 2 * nz
        plan = {self._plan.ticket()}
        # the plan is one vector (z_ref, z_ref', e_xi, sigma_min(L), kappa', scale, ok):
        # the ports copy slices of it
        self.DeclareVectorOutputPort("z_ref", nz, lambda c, o: o.SetFromVector(
            self._plan.Eval(c)[:nz]), plan)
        self.DeclareVectorOutputPort("z_ref_dot", nz, lambda c, o: o.SetFromVector(
            self._plan.Eval(c)[nz:tail]), plan)
        e_xi = slice(tail + kernels.PLAN_E_XI, tail + kernels.PLAN_E_XI + 3)
        self.DeclareVectorOutputPort("e_xi", 3, lambda c, o: o.SetFromVector(
            self._plan.Eval(c)[e_xi]), plan)
        self.DeclareVectorOutputPort("sigma_min_L", 1, lambda c, o: o.SetAtIndex(
            0, self._plan.Eval(c)[tail + kernels.PLAN_SIGMA_MIN]), plan)
        if orientation is not None:  # the orientation error angle and the desired rotation
            self.DeclareVectorOutputPort("e_R", 1, lambda c, o: o.SetAtIndex(
                0, self._plan.Eval(c)[tail + kernels.PLAN_E_R]), plan)
            R_d = slice(tail + kernels.PLAN_R_D, tail + kernels.PLAN_R_D + 9)
            self.DeclareVectorOutputPort("R_d", 9, lambda c, o: o.SetFromVector(
                self._plan.Eval(c)[R_d]), plan)
        if self.limits is not None:  # the progress the plan uses: min(kappa, kappa_max)
            self.DeclareVectorOutputPort("progress_scale", 1, lambda c, o: o.SetAtIndex(
                0, self._plan.Eval(c)[tail + kernels.PLAN_PROGRESS]), plan)

    def _declare_profile_parameters(self, profile, speed):
        """The live profile's parameters ``v_d``, ``d2_d``, ``d3_d`` and their defaults."""
        t0 = profile.start_time()
        if speed is None:
            speed = float(profile.EvalDerivative(t0, 1)[0, 0])  # s_d' at the start
            if not (np.isfinite(speed) and speed > 0):
                raise ValueError(f"the desired profile starts with s_d' = {speed}: give "
                                 "the planner its speed (a positive number)")
        elif not (np.isfinite(speed) and speed > 0):
            raise ValueError(f"desired speed must be positive, got {speed}")
        self.speed = float(speed)
        self._offsets0 = profile.value(t0)[1:3, 0].astype(float)
        for name, value in (("v_d", self.speed), ("d2_d", self._offsets0[0]),
                            ("d3_d", self._offsets0[1])):
            self.parameter_index[name] = self.DeclareNumericParameter(BasicVector([value]))

    def set_gain(self, context, name: str, value):
        """Set gain ``name`` in this system's ``context``: ``Kk`` as the constructor
        takes it; with an owned profile also ``v_d`` (m/s, >= 0), ``d2_d``, ``d3_d`` (m);
        with an orientation task ``Ko`` (1/s, > 0)."""
        if name not in self.parameter_index:
            raise ValueError(f"KinematicPlanner has no gain '{name}'")
        if name == "Kk":
            vector = as_gain_matrix(value, 3, name).ravel()
        else:
            if np.ndim(value) != 0 or not np.isfinite(value):
                raise ValueError(f"{name} must be one finite number, got {value}")
            if name == "v_d" and value < 0:
                raise ValueError(f"v_d must be >= 0, got {value}")
            if name == "Ko" and not value > 0:
                raise ValueError(f"Ko must be positive, got {value}")
            vector = [float(value)]
        context.get_mutable_numeric_parameter(self.parameter_index[name]).SetFromVector(vector)

    def get_gain(self, context, name: str):
        """Gain ``name`` in ``context``: ``Kk`` as a 3x3 matrix, ``v_d``, ``d2_d``,
        ``d3_d`` and ``Ko`` as numbers."""
        if name not in self.parameter_index:
            raise ValueError(f"KinematicPlanner has no gain '{name}'")
        value = context.get_numeric_parameter(self.parameter_index[name]).value()
        return value.reshape(3, 3).copy() if name == "Kk" else float(value[0])

    def _Kk(self, context) -> np.ndarray:
        return context.get_numeric_parameter(self.parameter_index["Kk"]).value().reshape(3, 3)

    def _warp(self, context):
        """The live profile's rate ``r = v_d / v_d0`` and offsets ``o`` (3)."""
        index = self.parameter_index
        rate = context.get_numeric_parameter(index["v_d"]).GetAtIndex(0) / self.speed
        offsets = np.array([0.0, context.get_numeric_parameter(index["d2_d"]).GetAtIndex(0)
                            - self._offsets0[0],
                            context.get_numeric_parameter(index["d3_d"]).GetAtIndex(0)
                            - self._offsets0[1]])
        return rate, offsets

    def _owned_profile(self, context) -> np.ndarray:
        """``(x(tau) + o, r x'(tau), r^2 x''(tau))`` (9): the warped profile per unit
        ``kappa`` (Eq. 55 generalised, see the class docstring)."""
        tau = context.get_continuous_state_vector()[0]
        rate, offsets = self._warp(context)
        return np.concatenate([self.profile.value(tau)[:, 0] + offsets,
                               rate * self.profile.EvalDerivative(tau, 1)[:, 0],
                               rate**2 * self.profile.EvalDerivative(tau, 2)[:, 0]])

    def _calc_plan(self, context, value):
        model = self.model
        x = self._state.Eval(context)
        _, Jw, Jv, Gb = model.kinematics(x[: model.nq])  # shared with the plant
        if self.owns_profile:
            profile = self._owned_profile(context)
            kappa = context.get_continuous_state_vector()[1] if self.limits is not None else 1.0
        else:
            profile, kappa = self._desired.Eval(context), 1.0
        v = self._path_state.Eval(context)  # frame, d1, xi, margin
        limits, options = self._table
        R_E, orientation = _IDENTITY, self._orientation
        if self.orientation is not None:
            R_E = model.ee_rotation(x[: model.nq])
            orientation = orientation.copy()
            orientation[orientation_kernels.ORIENT_GAIN] = context.get_numeric_parameter(
                self.parameter_index["Ko"]).GetAtIndex(0)
        # Eq. 27 (extended with limits and the orientation rows) and its exact rate
        out = kernels.kinematic_plan(
            Jw, Jv, Gb, x[3:model.nq], x[model.nq:], not self.kinematic, v[:FRAME_SIZE],
            v[PATH_STATE_XI], v[PATH_STATE_D1], v[PATH_STATE_MARGIN], profile, kappa,
            self._Kk(context), self.projection_gain, limits, options, R_E, orientation)
        if out[2 * model.nz + kernels.PLAN_OK] == 0.0:
            if self.orientation is not None:
                raise ValueError("the stacked task [L; L_o] (position and orientation) lost "
                                 "rank: its L W^-1 L^T is singular (Eq. 27)")
            raise ValueError("L = F J* lost rank: L W^-1 L^T is singular (Eq. 27)")
        value.set_value(out)

    def DoCalcTimeDerivatives(self, context, derivatives):
        if self.limits is not None:
            rate, _ = self._warp(context)
            plan = self._plan.Eval(context)
            tail = 2 * self.model.nz
            # tau' = progress r: the profile's own time advances with the progress used
            derivatives.SetFromVector([plan[tail + kernels.PLAN_PROGRESS] * rate,
                                       plan[tail + kernels.PLAN_KAPPA_DOT]])
        elif self.owns_profile:
            derivatives.get_mutable_vector().SetAtIndex(0, self._warp(context)[0])  # tau' = r
