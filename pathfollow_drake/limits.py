"""Limits in the loop: actuator saturation, rate limits and joint stops.

The paper's study has no limits.  This module holds what the loop needs when a robot has
them, as data and pure functions (the systems wire ports to them):

- :class:`LimitsConfig`, the scenario's ``limits:`` section, and :class:`JointLimits`,
  the limits in the package's coordinates (``position`` over q, ``velocity`` and
  ``effort`` over z) after merging the model file's limits with the scenario's
  per-joint overrides (:func:`resolve_limits`);
- :func:`saturate`, the actuator: ``tau = clip(tau_command, -effort, effort)``;
- the planner's generalisation of Eq. 27 (:func:`limited_control`,
  :func:`limited_control_rate`): a weighted minimum-norm solution, a null-space term
  from a joint-limit cost (:func:`joint_limit_push`) and progress scaling
  (:func:`progress_bound`).
"""

from dataclasses import dataclass, field
from typing import NamedTuple

import numpy as np

from .laws import path_jacobian_rate, projection_matrix
from .robot import solve_spd

__all__ = [
    "JointLimitOverride",
    "JointLimits",
    "LimitedTerms",
    "LimitsConfig",
    "joint_limit_push",
    "limited_control",
    "limited_control_rate",
    "progress_bound",
    "resolve_limits",
    "saturate",
    "weighted_solution",
]


@dataclass
class JointLimitOverride:
    """One joint's limits as a scenario states them (``None`` keeps the model file's).

    Fields:
        joint: a wheel or arm joint name of the model file (``RobotConfig``).
        effort: largest ``|tau|`` in N m (revolute) or N (prismatic).
        velocity: largest ``|z|`` in rad/s or m/s.
        lower, upper: the joint's stops in rad or m (arm joints).
    """

    joint: str = ""
    effort: float | None = None
    velocity: float | None = None
    lower: float | None = None
    upper: float | None = None


@dataclass
class LimitsConfig:
    """The scenario's ``limits:`` section.

    - ``enforce``: use the limits (default); ``false`` switches all of it off (the
      loop is then exactly the unlimited one, whatever the model file says).
    - ``joints``: per-joint overrides (:class:`JointLimitOverride`) of the model file.
    - ``weighting``: ``velocity`` (default) weights the minimum-norm solution by the
      velocity limits, ``W = diag(v_max)^-2``; ``identity`` is Eq. 27's ``W = I``.
    - ``cost_gain`` (1/s) and ``cost_margin`` (rad or m): the joint-limit cost acts
      within ``cost_margin`` of a stop (see :func:`joint_limit_push`); gain 0 removes it.
    - ``velocity_margin``: progress scaling keeps the planned rates within this fraction
      of the velocity limits (the rest absorbs the lag of ``kappa``).
    - ``kappa_rate`` (1/s): how fast ``kappa`` follows its bound (:func:`progress_bound`).
    - ``anti_windup``: conditional integration in the sliding-mode controller while an
      actuator saturates.
    - ``reachability``: before the run, check that the path is within the arm's reach
      over its stops (:mod:`pathfollow_drake.reachability`): ``refuse`` (default) an
      unreachable path with one line, ``warn`` and run, or ``off``.
    - ``stall_time`` (s): stop the run (``SimulationStalled``, with the partial result)
      when the progress ``kappa`` stays below 1e-3 this long.
    """

    enforce: bool = True
    joints: list[JointLimitOverride] = field(default_factory=list)
    weighting: str = "velocity"
    cost_gain: float = 5.0
    cost_margin: float = 0.1
    velocity_margin: float = 0.95
    kappa_rate: float = 50.0
    anti_windup: bool = True
    reachability: str = "refuse"
    stall_time: float = 1.0


@dataclass
class JointLimits:
    """Limits in the package's coordinates, ``inf`` where there is none.

    ``lower``, ``upper`` over q; ``velocity``, ``effort`` over z; the options of
    :class:`LimitsConfig`; the names of q and the joint names over z (for figures).
    ``has_*`` say whether any entry is finite.
    """

    lower: np.ndarray
    upper: np.ndarray
    velocity: np.ndarray
    effort: np.ndarray
    weighting: str = "velocity"
    cost_gain: float = 5.0
    cost_margin: float = 0.1
    velocity_margin: float = 0.95
    kappa_rate: float = 50.0
    anti_windup: bool = True
    q_names: list[str] = field(default_factory=list)
    joint_names: list[str] = field(default_factory=list)

    @property
    def has_effort(self) -> bool:
        """Whether any actuator has an effort limit."""
        return bool(np.any(np.isfinite(self.effort)))

    @property
    def has_velocity(self) -> bool:
        """Whether any joint has a velocity limit."""
        return bool(np.any(np.isfinite(self.velocity)))

    @property
    def has_position(self) -> bool:
        """Whether any coordinate has a stop."""
        return bool(np.any(np.isfinite(self.lower)) or np.any(np.isfinite(self.upper)))

    @property
    def plans(self) -> bool:
        """Whether the planner needs the limits (velocity limits or joint stops)."""
        return self.has_velocity or self.has_position

    @property
    def any(self) -> bool:
        """Whether there is any limit at all."""
        return self.has_effort or self.plans

    def W_inverse(self) -> np.ndarray:
        """Diagonal of ``W^-1`` (Eq. 27 weighted): ``v_max^2``; a joint without a limit
        counts as fast as the fastest limited one; ones without any limit or with
        ``weighting: identity``."""
        v = self.velocity
        finite = np.isfinite(v)
        if self.weighting == "identity" or not finite.any():
            return np.ones(v.size)
        return np.where(finite, v, v[finite].max()) ** 2


def _joint_indices(model) -> dict[str, tuple[int, int]]:
    """Joint name -> (index in q, index in z) for the wheels and the arm."""
    cfg = model.config
    names = [*cfg.wheel_joints, *cfg.arm_joints]
    return {name: (3 + k, k) for k, name in enumerate(names)}


def resolve_limits(model, config: LimitsConfig | None) -> JointLimits | None:
    """The model's limits with the scenario's overrides, or ``None`` when there are none
    to enforce (no finite limit, or ``enforce: false``)."""
    config = config if config is not None else LimitsConfig()
    if not config.enforce:
        return None
    if config.weighting not in ("velocity", "identity"):
        raise ValueError(f"limits.weighting must be 'velocity' or 'identity', "
                         f"got '{config.weighting}'")
    for name in ("cost_gain", "cost_margin", "kappa_rate"):
        value = getattr(config, name)
        if not (np.isfinite(value) and value >= 0) or (name != "cost_gain" and value == 0):
            kind = ">= 0" if name == "cost_gain" else "positive"
            raise ValueError(f"limits.{name} must be {kind}, got {value}")
    if not (0 < config.velocity_margin <= 1):
        raise ValueError(f"limits.velocity_margin must be in (0, 1], got {config.velocity_margin}")
    lower, upper = (np.array(a, dtype=float) for a in model.position_limits)
    velocity = np.array(model.velocity_limits, dtype=float)
    effort = np.array(model.effort_limits, dtype=float)
    index = _joint_indices(model)
    for item in config.joints:
        if item.joint not in index:
            raise ValueError(f"limits: unknown joint '{item.joint}' "
                             f"(one of {', '.join(index)})")
        iq, iz = index[item.joint]
        for name, value in (("effort", item.effort), ("velocity", item.velocity)):
            if value is not None and not value > 0:
                raise ValueError(f"limits: {item.joint} {name} must be positive, got {value}")
        if item.effort is not None:
            effort[iz] = item.effort
        if item.velocity is not None:
            velocity[iz] = item.velocity
        if item.lower is not None:
            lower[iq] = item.lower
        if item.upper is not None:
            upper[iq] = item.upper
        if not lower[iq] < upper[iq]:
            raise ValueError(f"limits: {item.joint} lower {lower[iq]} must be below upper "
                             f"{upper[iq]}")
    limits = JointLimits(lower, upper, velocity, effort, config.weighting,
                         float(config.cost_gain), float(config.cost_margin),
                         float(config.velocity_margin), float(config.kappa_rate),
                         bool(config.anti_windup), list(model.q_names),
                         [*model.config.wheel_joints, *model.config.arm_joints])
    return limits if limits.any else None


def effort_vector(effort_limits, nz: int) -> np.ndarray | None:
    """Checked actuator limits (``nz`` positive numbers, ``inf`` for none), or None when
    there are no limits or none is finite."""
    if effort_limits is None:
        return None
    effort = np.asarray(effort_limits, dtype=float)
    if effort.shape != (nz,) or np.any(np.isnan(effort)) or np.any(effort <= 0):
        raise ValueError(f"effort_limits must be {nz} positive numbers (inf for none)")
    return effort if np.any(np.isfinite(effort)) else None


def saturate(tau, effort) -> np.ndarray:
    """The actuator: each ``tau_i`` clipped to ``[-effort_i, effort_i]``."""
    return np.clip(tau, -effort, effort)


def weighted_solution(L, W_inv, w) -> np.ndarray:
    """``z = W^-1 L^T (L W^-1 L^T)^-1 w`` (Eq. 27 with a weight; ``W = I`` is Eq. 27):
    the solution of ``L z = w`` of least ``z^T W z``.  ``W^-1`` symmetric positive
    definite, as a matrix or by its diagonal."""
    W_inv = np.asarray(W_inv, dtype=float)
    WLt = W_inv[:, None] * L.T if W_inv.ndim == 1 else W_inv @ L.T
    return WLt @ solve_spd(L @ WLt, w)


def joint_limit_push(q, limits: JointLimits) -> tuple[np.ndarray, np.ndarray]:
    """``z0 = -k grad H`` over z and its derivative ``dz0/dq`` (diagonal), for the cost

    .. math:: H(q) = \\tfrac12 \\sum_i \\max(0, l_i + m - q_i)^2 + \\max(0, q_i - u_i + m)^2

    which is zero farther than the margin ``m`` from the stops ``l_i``, ``u_i`` and grows
    quadratically inside it (``k`` = ``cost_gain``).  Over the wheel and arm joints
    (``q[3:]``, whose rates are ``z``).
    """
    lo, hi = limits.lower[3:], limits.upper[3:]
    m, k = limits.cost_margin, limits.cost_gain
    qj = np.asarray(q, dtype=float)[3:]
    below = np.maximum(lo + m - qj, 0.0)
    above = np.maximum(qj - hi + m, 0.0)
    active = (below > 0) | (above > 0)
    return k * (below - above), np.where(active, -k, 0.0)


def progress_bound(p, c, v_max, fraction: float) -> tuple[float, bool]:
    """The largest ``kappa`` in ``[0, 1]`` with ``|kappa p_i + c_i| <= fraction v_i``.

    ``z_ref = kappa p + c`` is affine in the progress scale (``p`` the feed-forward part
    per unit ``kappa``, ``c`` the feedback and null-space part).  Returns
    ``(kappa, feasible)``; when no ``kappa`` in ``[0, 1]`` keeps every rate, ``(0, False)``.
    """
    lo, hi = 0.0, 1.0
    bound = fraction * v_max
    for pi, ci, vi in zip(p, c, bound):
        if not np.isfinite(vi):
            continue
        if abs(pi) < 1e-15:
            if abs(ci) > vi:
                return 0.0, False
            continue
        a, b = (-vi - ci) / pi, (vi - ci) / pi
        lo, hi = max(lo, min(a, b)), min(hi, max(a, b))
    if lo > hi:
        return 0.0, False
    return hi, True


class LimitedTerms(NamedTuple):
    """The limited plan at one instant, with what its time derivative reuses."""

    z_ref: np.ndarray
    e_xi: np.ndarray
    L: np.ndarray
    F: np.ndarray
    J_star: np.ndarray
    A: np.ndarray  # L W^-1 L^T
    y: np.ndarray  # A^-1 (w - L z0)
    W_inv: np.ndarray  # diagonal of W^-1
    z0: np.ndarray
    dz0_dq: np.ndarray
    desired: np.ndarray  # (xi_d, xi_d', xi_d'') of the scaled profile (9)
    kappa_dot: float
    scale: float  # 1, or the factor that brings an infeasible plan within the limits


def limited_control(model, q, frame, xi, margin, profile, kappa, Kk,
                    limits: JointLimits) -> LimitedTerms:
    """Eq. 27 generalised to limits; ``profile = (x, x', x'')`` of the desired profile at
    its own time ``tau`` (9), ``kappa = tau'`` the progress scale.

    - Weighted minimum norm with a null-space term (Eq. 27 extended):
      ``z_ref = W^-1 L^T A^-1 (w - L z0) + z0 = L# w + (I - L# L) z0``,
      ``A = L W^-1 L^T``, ``L# = W^-1 L^T A^-1``, ``z0`` from :func:`joint_limit_push`.
      ``L z_ref = w`` whatever ``z0``, so ``e_xi' = -Kk e_xi`` (Theorem 1) still holds.
    - Progress scaling (Eq. 55 extended): ``xi_d = x(tau)``, ``xi_d' = kappa x'(tau)``,
      ``xi_d'' = kappa' x'(tau) + kappa^2 x''(tau)``, so ``w = xi_d' - Kk e_xi =
      kappa p_w + b`` and ``z_ref = kappa p + c``.  ``kappa`` follows
      ``kappa' = r (kappa_max - kappa)`` with ``kappa_max`` of :func:`progress_bound`
      (``r`` = ``kappa_rate``) and so stays in ``(0, 1]``.
    - When even ``kappa = 0`` cannot keep the rates (a large feedback term in the
      transient), ``z_ref`` is scaled down as a whole to its limits (``scale < 1``);
      Theorem 1 is then suspended until the plan is feasible again.
    """
    profile = np.asarray(profile, dtype=float)
    Js = model.J_star(q)  # Eq. 26
    F = projection_matrix(frame, margin)
    L = F @ Js  # Eq. 26
    e_xi = np.asarray(xi) - profile[0:3]
    W_inv = limits.W_inverse()
    WLt = W_inv[:, None] * L.T
    A = L @ WLt
    if limits.has_position and limits.cost_gain > 0:
        z0, dz0_dq = joint_limit_push(q, limits)
    else:
        z0, dz0_dq = np.zeros(model.nz), np.zeros(model.nz)
    try:
        y_p = solve_spd(A, profile[3:6])
        y_c = solve_spd(A, -Kk @ e_xi - L @ z0)
    except ValueError:
        raise ValueError("L = F J* lost rank: L W^-1 L^T is singular (Eq. 27)") from None
    p = WLt @ y_p
    c = WLt @ y_c + z0
    kappa_max, _ = progress_bound(p, c, limits.velocity, limits.velocity_margin)
    kappa_dot = limits.kappa_rate * (kappa_max - kappa)
    z_ref = kappa * p + c
    ratio = np.max(np.abs(z_ref) / limits.velocity)
    scale = 1.0 / ratio if ratio > 1.0 else 1.0
    desired = np.concatenate([profile[0:3], kappa * profile[3:6],
                              kappa_dot * profile[3:6] + kappa**2 * profile[6:9]])
    return LimitedTerms(scale * z_ref, e_xi, L, F, Js, A, kappa * y_p + y_c, W_inv, z0,
                        dz0_dq, desired, float(kappa_dot), float(scale))


def limited_control_rate(model, q, z, frame, xi, d1, margin, Kk,
                         terms: LimitedTerms, gamma: float = 0.0
                         ) -> tuple[np.ndarray, np.ndarray]:
    """Exact time derivative of the unscaled ``z_ref`` of :func:`limited_control` along
    ``q' = Gbar z`` (times ``scale``; the scale's own rate is neglected).

    ``z_ref' = W^-1 (L'^T y + L^T y') + z0'``,
    ``y' = A^-1 (w' - L' z0 - L z0' - L' W^-1 L^T y - L W^-1 L'^T y)``,
    ``z0' = (dz0/dq) z`` over the joints; ``gamma`` as in
    :func:`~pathfollow_drake.laws.kinematic_control_rate`.  Returns ``(z_ref_dot, xi_dot)``.
    """
    L, y, W_inv, desired = terms.L, terms.y, terms.W_inv, terms.desired
    L_dot, xi_dot = path_jacobian_rate(model, q, z, frame, xi, d1, margin, terms.F,
                                       terms.J_star, gamma)
    w_dot = desired[6:9] - Kk @ (xi_dot - desired[3:6])
    z0_dot = terms.dz0_dq * z
    L_dot_T_y = L_dot.T @ y
    rhs = (w_dot - L_dot @ terms.z0 - L @ z0_dot - L_dot @ (W_inv * (L.T @ y))
           - L @ (W_inv * L_dot_T_y))
    y_dot = solve_spd(terms.A, rhs)
    return terms.scale * (W_inv * (L_dot_T_y + L.T @ y_dot) + z0_dot), xi_dot
