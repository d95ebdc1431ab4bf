"""Compiled kinematics of the contact plant's adapter: the floating joint's pose, the
end-effector by a walk down the chain of welds and arm joints, the wheels' axles, their
slip and the base's tilt, from the contact plant's state in one pass each.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from ...common.numerics import _cross, _dot, _mv

#: kinds of the joints on the chain from the base to the end-effector
_WELD, _REVOLUTE, _PRISMATIC = 0, 1, 2


@njit(cache=True)
def _base_rotation(x, rpy):
    """R_WB = Rz(yaw) Ry(pitch) Rx(roll), as Drake's ``RollPitchYaw``."""
    cr, sr = math.cos(x[rpy]), math.sin(x[rpy])
    cp, sp = math.cos(x[rpy + 1]), math.sin(x[rpy + 1])
    cy, sy = math.cos(x[rpy + 2]), math.sin(x[rpy + 2])
    R = np.empty((3, 3))
    R[0, 0], R[0, 1], R[0, 2] = cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr
    R[1, 0], R[1, 1], R[1, 2] = sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr
    R[2, 0], R[2, 1], R[2, 2] = -sp, cp * sr, cp * cr
    return R


@njit(cache=True)
def _compose(R, p, X, R_out, p_out):
    """``[R_out | p_out] = [R | p] X`` for a transform ``X`` given as ``[R | p]``."""
    for i in range(3):
        for j in range(3):
            R_out[i, j] = R[i, 0] * X[0, j] + R[i, 1] * X[1, j] + R[i, 2] * X[2, j]
        p_out[i] = p[i] + R[i, 0] * X[0, 3] + R[i, 1] * X[1, 3] + R[i, 2] * X[2, 3]


@njit(cache=True)
def _axis_rotation(a, angle, X):
    """``X[:, :3]``: the rotation by ``angle`` about the unit vector ``a`` (Rodrigues)."""
    c, s = math.cos(angle), math.sin(angle)
    t = 1.0 - c
    X[0, 0], X[0, 1], X[0, 2] = c + t * a[0] * a[0], t * a[0] * a[1] - s * a[2], \
        t * a[0] * a[2] + s * a[1]
    X[1, 0], X[1, 1], X[1, 2] = t * a[0] * a[1] + s * a[2], c + t * a[1] * a[1], \
        t * a[1] * a[2] - s * a[0]
    X[2, 0], X[2, 1], X[2, 2] = t * a[0] * a[2] - s * a[1], t * a[1] * a[2] + s * a[0], \
        c + t * a[2] * a[2]


@njit(cache=True)
def _adapter_kinematics(x, state_idx, state_sign, rpy, w, p_BA, X, axis, kind, iq, iv):
    """``(q, z, p_WE, v_WE)`` at the plant state ``x``, as one vector; ``(q, z)`` is
    ``state_sign * x[state_idx]`` (-1 for a wheel whose joint turns about -y), with
    ``(x, y)`` those of the wheel-axle midpoint A, ``p_BA`` in the base frame (P on the
    floor below it: ``p_BA = P_in_base + (0, 0, R)``).

    The chain joint ``j`` (base side first) has ``X[j, 0]`` = X_PF (its frame on the
    parent body, a weld's X_FM folded in) and ``X[j, 1]`` = X_MC (the child body in its
    frame on the child), each as ``[R | p]``; ``axis[j]`` in F, ``kind[j]``, and its
    position and velocity at ``x[iq[j]]``, ``x[iv[j]]``.  The last entry is a weld to
    the end-effector frame.
    """
    R = _base_rotation(x, rpy)
    p = x[rpy + 3:rpy + 6].copy()
    p_WBo = p.copy()
    # P on the floor below the axle midpoint A = X_WB p_BA
    m = state_idx.shape[0]
    out = np.empty(m + 6)
    out[:m] = state_sign * x[state_idx]
    out[0] = p[0] + R[0, 0] * p_BA[0] + R[0, 1] * p_BA[1] + R[0, 2] * p_BA[2]
    out[1] = p[1] + R[1, 0] * p_BA[0] + R[1, 1] * p_BA[1] + R[1, 2] * p_BA[2]
    n = kind.shape[0]
    a_W = np.empty((n, 3))  # joint axes and the origins of their frames F, in W
    o_W = np.empty((n, 3))
    R_F, p_F = np.empty((3, 3)), np.empty(3)
    X_FM = np.zeros((3, 4))
    for j in range(n):
        _compose(R, p, X[j, 0], R_F, p_F)  # X_WF = X_WP X_PF
        for i in range(3):
            a_W[j, i] = R_F[i, 0] * axis[j, 0] + R_F[i, 1] * axis[j, 1] + R_F[i, 2] * axis[j, 2]
            o_W[j, i] = p_F[i]
        if kind[j] == _REVOLUTE:  # X_WM = X_WF X_FM(q), into (R, p)
            _axis_rotation(axis[j], x[iq[j]], X_FM)
            _compose(R_F, p_F, X_FM, R, p)
        else:
            R[:, :] = R_F
            p[:] = p_F
            if kind[j] == _PRISMATIC:
                p += x[iq[j]] * a_W[j]
        _compose(R, p, X[j, 1], R_F, p_F)  # X_WC = X_WM X_MC
        R, R_F = R_F, R
        p, p_F = p_F, p
    w_WB = x[w:w + 3]
    v = x[w + 3:w + 6] + _cross(w_WB, p - p_WBo)
    for j in range(n):
        if kind[j] == _REVOLUTE:
            rate, d = x[iv[j]], p - o_W[j]
            v[0] += rate * (a_W[j, 1] * d[2] - a_W[j, 2] * d[1])
            v[1] += rate * (a_W[j, 2] * d[0] - a_W[j, 0] * d[2])
            v[2] += rate * (a_W[j, 0] * d[1] - a_W[j, 1] * d[0])
        elif kind[j] == _PRISMATIC:
            v += x[iv[j]] * a_W[j]
    out[m:m + 3] = p
    out[m + 3:] = v
    return out


@njit(cache=True)
def _wheel_slip(x, rpy, w, axles, rates, signs, point_sums, counts, radius):
    """Longitudinal and lateral velocity of each wheel's material point at its contact
    point: the mean of the wheel's ``counts[k]`` contact points (summed in
    ``point_sums[k]``), or the bottom of the tyre when it has none.  ``axles[k]`` holds
    the axle point A and direction (towards +y of the base) in the base frame,
    ``signs[k] * x[rates[k]]`` the wheel's rate about that direction.
    The base's motion at C plus the wheel's spin about its axle:
    ``v_C = v_WBo + w_WB x (p_C - p_WBo) + omega a x (p_C - p_WA)``."""
    R_WB = _base_rotation(x, rpy)
    p_WBo = x[rpy + 3:rpy + 6]
    w_WB, v_WBo = x[w:w + 3], x[w + 3:w + 6]
    e_z = np.array([0.0, 0.0, 1.0])
    slip = np.empty(4)
    for k in range(2):
        a = _mv(R_WB, axles[k, 1])
        p_WA = p_WBo + _mv(R_WB, axles[k, 0])
        if counts[k] > 0:  # where Drake's point contact acts (a tyre edge)
            p_C = point_sums[k] / counts[k]
        else:  # off the floor: the point at the bottom of the tyre
            down = a[2] * a - e_z
            p_C = p_WA + radius * down / math.sqrt(_dot(down, down))
        v_C = v_WBo + _cross(w_WB, p_C - p_WBo) + signs[k] * x[rates[k]] * _cross(
            a, p_C - p_WA)
        forward = _cross(a, e_z)
        forward = forward / math.sqrt(_dot(forward, forward))
        slip[2 * k] = _dot(v_C, forward)
        slip[2 * k + 1] = _dot(v_C, _cross(e_z, forward))
    return slip


@njit(cache=True)
def _tipping(x, rpy, axles, radius):
    """(roll, pitch) of the base's rotation (body-fixed x-y-z angles) and the larger
    height of a wheel's axle point above ``radius``."""
    R = _base_rotation(x, rpy)
    lift = -np.inf
    for k in range(axles.shape[0]):
        lift = max(lift, x[rpy + 5] + _dot(R[2], axles[k, 0]) - radius)
    return np.array([math.atan2(R[2, 1], R[2, 2]),
                     math.asin(max(-1.0, min(1.0, -R[2, 0]))), lift])
