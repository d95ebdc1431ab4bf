"""Compiled kernels of the robot model: ``d/dt dp/dq`` by the chain walk of the spatial
Jacobian, ``J*'`` (Eq. 26), ``p' = J* z``, ``Gbar' w``, ``Q* = Gbar^T M Gbar`` and ``D*``
(Eq. 7), the reduced state derivatives and the polarized Coriolis terms; the
MultibodyPlant calls that feed them stay in :mod:`pathfollow_drake.robot.dynamics`.
"""

import numpy as np
from numba import njit

from ..common.numerics import _mm, _mtm, _mtv, _mv, cholesky_solve

__all__ = [
    "angular_jacobian_dot",
    "drive_rates",
    "ee_jacobian_dot",
    "ee_velocity",
    "heading_rate_times",
    "j_star_dot",
    "polarization",
    "reduced_inertia",
    "reduced_terms",
    "reference_forces",
    "state_derivatives",
]


@njit(cache=True)
def heading_rate_times(Gbar, qdot, w):
    """``Gbar'(q, q') w``: only the x, y rows of both wheel columns of Gbar depend on the
    heading, ``d/dt (R/2)(cos phi, sin phi) = phi' (-Gbar[1, 0], Gbar[0, 0])``."""
    out = np.zeros(Gbar.shape[0])
    both = w[0] + w[1]
    out[0] = -qdot[2] * Gbar[1, 0] * both
    out[1] = qdot[2] * Gbar[0, 0] * both
    return out


@njit(cache=True)
def ee_jacobian_dot(Jw, Jv, qdot):
    """``d/dt (dp/dq)`` along ``qdot``, walking the chain base -> tip: column j is
    ``w_j x Jv_j + Jw_j x sum_{k >= j} Jv_k qdot_k`` with ``w_j = sum_{k < j} Jw_k qdot_k``
    the angular velocity of joint j's parent (scalar loops: no temporaries per column)."""
    n = Jv.shape[1]
    out = np.empty((3, n))
    outward = np.empty((3, n))
    a0 = a1 = a2 = 0.0
    for j in range(n - 1, -1, -1):
        a0 += Jv[0, j] * qdot[j]
        a1 += Jv[1, j] * qdot[j]
        a2 += Jv[2, j] * qdot[j]
        outward[0, j] = a0
        outward[1, j] = a1
        outward[2, j] = a2
    w0 = w1 = w2 = 0.0
    for j in range(n):
        v0, v1, v2 = Jv[0, j], Jv[1, j], Jv[2, j]
        u0, u1, u2 = Jw[0, j], Jw[1, j], Jw[2, j]
        o0, o1, o2 = outward[0, j], outward[1, j], outward[2, j]
        out[0, j] = (w1 * v2 - w2 * v1) + (u1 * o2 - u2 * o1)
        out[1, j] = (w2 * v0 - w0 * v2) + (u2 * o0 - u0 * o2)
        out[2, j] = (w0 * v1 - w1 * v0) + (u0 * o1 - u1 * o0)
        w0 += u0 * qdot[j]
        w1 += u1 * qdot[j]
        w2 += u2 * qdot[j]
    return out


@njit(cache=True)
def j_star_dot(Jw, Jv, Gbar, qdot):
    """``J*' = (d/dt dp/dq) Gbar + dp/dq Gbar'`` (Eq. 26) along ``qdot``."""
    out = _mm(ee_jacobian_dot(Jw, Jv, qdot), Gbar)
    col = -qdot[2] * Gbar[1, 0] * Jv[:, 0] + qdot[2] * Gbar[0, 0] * Jv[:, 1]
    out[:, 0] += col
    out[:, 1] += col
    return out


@njit(cache=True)
def reduced_inertia(Gbar, M, dropped):
    """``Q* = Gbar^T M Gbar`` (Eq. 7) with the entries ``dropped`` (k x 2) zeroed."""
    Q = _mtm(Gbar, _mm(M, Gbar))
    for k in range(dropped.shape[0]):
        i, j = dropped[k, 0], dropped[k, 1]
        Q[i, j] = 0.0
        Q[j, i] = 0.0
    return Q


@njit(cache=True)
def ee_velocity(Jv, Gbar, z):
    """``p' = J* z = (dp/dq) (Gbar z)`` (Eq. 5, 26)."""
    return _mv(Jv, _mv(Gbar, z))


@njit(cache=True)
def reduced_terms(Gbar, M, dropped, tau_g):
    """``(Q*, D*)``: :func:`reduced_inertia` and ``D* = -Gbar^T tau_g`` (Eq. 7)."""
    return reduced_inertia(Gbar, M, dropped), -_mtv(Gbar, tau_g)


@njit(cache=True)
def drive_rates(Gbar, z):
    """Rows ``v = Gbar z`` (Eq. 3) and ``Gbar'(q, v) z``."""
    out = np.empty((2, Gbar.shape[0]))
    out[0] = _mv(Gbar, z)
    out[1] = heading_rate_times(Gbar, out[0], z)
    return out


@njit(cache=True)
def state_derivatives(Gbar, Q, tau, inverse_dynamics, tau_g, damping, v):
    """``(q', z')``: ``q' = v = Gbar z`` (Eq. 3) and
    ``z' = Q*^-1 (tau - Gbar^T (M Gbar' z + C v - tau_g + diag(d) v))`` (Eq. 7), the
    bracket from ``inverse_dynamics = M Gbar' z + C v``; ``(x', ok)``."""
    nq = v.shape[0]
    zdot, ok = cholesky_solve(Q, tau - _mtv(Gbar, inverse_dynamics - tau_g + damping * v))
    out = np.empty(nq + zdot.shape[0])
    out[:nq] = v
    out[nq:] = zdot
    return out, ok


@njit(cache=True)
def polarization(Gbar, z, w):
    """Rows ``v + u``, ``2 Gbar'(q, v) w``, ``v - u``, ``v`` with ``v = Gbar z``,
    ``u = Gbar w``: the arguments of the two inverse-dynamics calls that give
    ``M Gbar' w + C(q, v) u`` by polarization."""
    v = _mv(Gbar, z)
    u = _mv(Gbar, w)
    out = np.empty((4, v.shape[0]))
    out[0] = v + u
    out[1] = 2.0 * heading_rate_times(Gbar, v, w)
    out[2] = v - u
    out[3] = v
    return out


@njit(cache=True)
def reference_forces(Gbar, Q, w_dot, id_plus, id_minus, D, damping, v):
    """``Q* w' + Gbar^T (C w by polarization) + D* + Gbar^T diag(d) v`` (Eq. 34's model
    part): ``C* w = Gbar^T (ID(v + u, 2a) - ID(v - u, -2a)) / 4``."""
    return _mv(Q, w_dot) + _mtv(Gbar, 0.25 * (id_plus - id_minus) + damping * v) + D


@njit(cache=True)
def angular_jacobian_dot(Jw, qdot):
    """``d/dt Jw`` along ``qdot``, walking the chain base -> tip: column j (a joint's
    axis in the world, 0 for a prismatic joint) turns with joint j's parent,
    ``w_j x Jw_j``, ``w_j = sum_{k < j} Jw_k qdot_k``."""
    n = Jw.shape[1]
    out = np.empty((3, n))
    w0 = w1 = w2 = 0.0
    for j in range(n):
        u0, u1, u2 = Jw[0, j], Jw[1, j], Jw[2, j]
        out[0, j] = w1 * u2 - w2 * u1
        out[1, j] = w2 * u0 - w0 * u2
        out[2, j] = w0 * u1 - w1 * u0
        w0 += u0 * qdot[j]
        w1 += u1 * qdot[j]
        w2 += u2 * qdot[j]
    return out
