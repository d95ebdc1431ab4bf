"""Compiled kernels of the planner's orientation task: the Bishop frame's angular velocity
and its rate, rotation logarithms, the orientation error of a full or an axis task and
its rate, and the layout of the task's ``orientation`` vector (``ORIENT_*``).
"""

import math

import numpy as np
from numba import njit

from ...common.numerics import _cross, _dot, _mm, _mtm, _mv, _skew

__all__ = [
    "bishop_angular_velocity",
    "bishop_angular_velocity_rate",
    "frame_rotation",
    "free_orientation",
    "orientation_error",
    "orientation_rate",
    "orientation_rows",
    "rotation_log",
    "rotation_log_rate",
]


#: Kinds of orientation task (the ``ORIENT_KIND`` entry of the ``orientation`` vector of
#: :func:`~pathfollow_drake.systems.planner.kernels.kinematic_plan`): none, the whole
#: rotation (3 rows), one tool axis (2 rows).
ORIENTATION_FREE, ORIENTATION_FULL, ORIENTATION_AXIS = 0, 1, 2


#: Layout of the ``orientation`` vector: the kind, 1 when the reference frame is the
#: path's Bishop frame ``[T N1 N2]`` (0: the world), the gain ``Ko`` (1/s), the desired
#: rotation relative to the reference frame (9, row-major; kind full), the tool axis in
#: the end-effector frame (3), its desired direction in the reference frame (3) and an
#: orthonormal pair ``c1, c2`` normal to that direction with ``c1 x c2 = direction``
#: (6; kind axis).
ORIENT_KIND, ORIENT_PATH, ORIENT_GAIN, ORIENT_ROTATION = 0, 1, 2, 3


ORIENT_AXIS, ORIENT_DIRECTION, ORIENT_BASIS, ORIENT_SIZE = 12, 15, 18, 24


@njit(cache=True)
def bishop_angular_velocity(frame):
    """``k1 N2 - k2 N1``: the angular velocity of the Bishop frame ``[T N1 N2]`` per unit
    ``s'`` (``T' = s' (k1 N1 + k2 N2)``, ``N_i' = -k_i s' T``, Eqs. 12-13: no spin about
    ``T``)."""
    return frame[12] * frame[9:12] - frame[13] * frame[6:9]


@njit(cache=True)
def bishop_angular_velocity_rate(frame):
    """``d/ds (k1 N2 - k2 N1) = k1' N2 - k2' N1`` (the ``k1 k2 T`` terms of
    ``N_i' = -k_i T`` cancel), ``k_i' = dk_i/ds``."""
    return frame[14] * frame[9:12] - frame[15] * frame[6:9]


@njit(cache=True)
def frame_rotation(frame):
    """The rotation matrix ``[T N1 N2]`` (columns) of a frame vector."""
    R = np.empty((3, 3))
    for k in range(3):
        R[k, 0] = frame[3 + k]
        R[k, 1] = frame[6 + k]
        R[k, 2] = frame[9 + k]
    return R


@njit(cache=True)
def rotation_log(R):
    """``log(R)`` as a rotation vector ``theta u`` (``|theta| <= pi``), through the unit
    quaternion of ``R`` (Shepperd's branch on the largest of ``w, x, y, z``): accurate
    at every angle, 0 and pi included."""
    tr = R[0, 0] + R[1, 1] + R[2, 2]
    q = np.empty(4)  # w, x, y, z
    if tr >= R[0, 0] and tr >= R[1, 1] and tr >= R[2, 2]:
        r = math.sqrt(1.0 + tr)
        q[0] = 0.5 * r
        q[1] = (R[2, 1] - R[1, 2]) / (2.0 * r)
        q[2] = (R[0, 2] - R[2, 0]) / (2.0 * r)
        q[3] = (R[1, 0] - R[0, 1]) / (2.0 * r)
    else:
        i = 0
        if R[1, 1] > R[i, i]:
            i = 1
        if R[2, 2] > R[i, i]:
            i = 2
        j, k = (i + 1) % 3, (i + 2) % 3
        r = math.sqrt(max(1.0 + R[i, i] - R[j, j] - R[k, k], 0.0))
        q[1 + i] = 0.5 * r
        q[0] = (R[k, j] - R[j, k]) / (2.0 * r)
        q[1 + j] = (R[j, i] + R[i, j]) / (2.0 * r)
        q[1 + k] = (R[k, i] + R[i, k]) / (2.0 * r)
    if q[0] < 0.0:
        q = -q
    v = math.sqrt(q[1] * q[1] + q[2] * q[2] + q[3] * q[3])
    out = np.zeros(3)
    if v == 0.0:
        return out
    factor = 2.0 * math.atan2(v, q[0]) / v
    for k in range(3):
        out[k] = factor * q[1 + k]
    return out


@njit(cache=True)
def rotation_log_rate(y, u):
    """``y'`` of ``y = log(R)`` when ``R' = [u]x R``: ``J_l^-1(y) u`` with the inverse
    left Jacobian of SO(3), ``I - [y]x / 2 + (1 / theta^2 - (1 + cos theta) /
    (2 theta sin theta)) [y]x^2`` (its series ``1/12 + theta^2 / 720`` near 0)."""
    theta2 = y[0] * y[0] + y[1] * y[1] + y[2] * y[2]
    theta = math.sqrt(theta2)
    if theta < 1e-4:
        c = 1.0 / 12.0 + theta2 / 720.0
    else:
        c = 1.0 / theta2 - (1.0 + math.cos(theta)) / (2.0 * theta * math.sin(theta))
    yu = _cross(y, u)
    return u - 0.5 * yu + c * _cross(y, yu)


@njit(cache=True)
def _rotation_between(a, b):
    """The smallest rotation taking the unit vector ``a`` to the unit vector ``b``
    (Rodrigues; about any axis normal to ``a`` when ``b = -a``)."""
    axis = _cross(a, b)
    sine = math.sqrt(_dot(axis, axis))
    cosine = _dot(a, b)
    if sine < 1e-12:
        if cosine > 0.0:
            return np.eye(3)
        other = np.array([1.0, 0.0, 0.0]) if abs(a[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
        axis = _cross(a, other)
        axis = axis / math.sqrt(_dot(axis, axis))
        K = _skew(axis)
        return np.eye(3) + 2.0 * _mm(K, K)
    K = _skew(axis / sine)
    return np.eye(3) + sine * K + (1.0 - cosine) * _mm(K, K)


@njit(cache=True)
def _reference_rotation(frame, orientation):
    """The reference frame's rotation: ``[T N1 N2]`` (path) or the identity (world)."""
    if orientation[ORIENT_PATH] > 0.0:
        return frame_rotation(frame)
    return np.eye(3)


@njit(cache=True)
def orientation_error(R_E, frame, orientation):
    """``(y, G, R_d, angle)``: the orientation error of the end-effector rotation ``R_E``
    (world) and the map ``G`` of the angular velocity error to its rate.

    - full: ``R_d = R_F R_rel`` (``R_F`` the reference frame, ``R_rel`` the desired
      rotation relative to it), ``y = log(R_d^T R_E)`` (3), ``G = R_d^T``:
      ``(R_d^T R_E)' = [G (w_E - w_d)]x R_d^T R_E``, so ``y' = J_l^-1(y) G (w_E - w_d)``
      (:func:`rotation_log_rate`); ``angle = |y|``.
    - axis: the tool axis ``a = R_E a_E`` and its desired direction ``d = R_F d_F``;
      ``y_i = b_i^T a`` (2) with ``b_i = R_F c_i`` the pair normal to ``d``, the
      components of the cross product ``d x a = y1 b2 - y2 b1``;
      ``y' = G (w_E - w_d)`` with rows ``G_i = (a x b_i)^T``; ``angle`` between ``a`` and
      ``d``; ``R_d`` the end-effector rotation turned by the smallest rotation that takes
      ``a`` to ``d``.
    """
    R_F = _reference_rotation(frame, orientation)
    if int(orientation[ORIENT_KIND]) == ORIENTATION_FULL:
        R_rel = np.ascontiguousarray(orientation[ORIENT_ROTATION:ORIENT_ROTATION + 9])
        R_d = _mm(R_F, R_rel.reshape((3, 3)))
        y = rotation_log(_mtm(R_d, R_E))
        return y, np.ascontiguousarray(R_d.T), R_d, math.sqrt(_dot(y, y))
    a = _mv(R_E, np.ascontiguousarray(orientation[ORIENT_AXIS:ORIENT_AXIS + 3]))
    d = _mv(R_F, np.ascontiguousarray(orientation[ORIENT_DIRECTION:ORIENT_DIRECTION + 3]))
    y = np.empty(2)
    G = np.empty((2, 3))
    for i in range(2):
        c = np.ascontiguousarray(orientation[ORIENT_BASIS + 3 * i:ORIENT_BASIS + 3 * i + 3])
        b = _mv(R_F, c)
        y[i] = _dot(b, a)
        G[i] = _cross(a, b)
    da = _cross(d, a)
    angle = math.atan2(math.sqrt(_dot(da, da)), _dot(d, a))
    return y, G, _mm(_rotation_between(a, d), R_E), angle


@njit(cache=True)
def orientation_rate(y, G, R_E, frame, orientation, w_E, s_dot):
    """``(y', G')`` of :func:`orientation_error` along a motion with end-effector angular
    velocity ``w_E`` and path rate ``s'``: the reference frame turns at
    ``w_F = s' (k1 N2 - k2 N1)`` (path; 0 for the world).  Full: ``y' = J_l^-1(y) G
    (w_E - w_F)``, ``G' = (R_d^T)' = -G [w_F]x``; axis: ``y' = G (w_E - w_F)``,
    ``G_i' = (a' x b_i + a x b_i')^T`` with ``a' = w_E x a``, ``b_i' = w_F x b_i``."""
    if orientation[ORIENT_PATH] > 0.0:
        w_F = s_dot * bishop_angular_velocity(frame)
    else:
        w_F = np.zeros(3)
    u = _mv(G, w_E - w_F)
    if int(orientation[ORIENT_KIND]) == ORIENTATION_FULL:
        return rotation_log_rate(y, u), -_mm(G, _skew(w_F))
    R_F = _reference_rotation(frame, orientation)
    a = _mv(R_E, np.ascontiguousarray(orientation[ORIENT_AXIS:ORIENT_AXIS + 3]))
    a_dot = _cross(w_E, a)
    G_dot = np.empty((2, 3))
    for i in range(2):
        c = np.ascontiguousarray(orientation[ORIENT_BASIS + 3 * i:ORIENT_BASIS + 3 * i + 3])
        b = _mv(R_F, c)
        G_dot[i] = _cross(a_dot, b) + _cross(a, _cross(w_F, b))
    return u, G_dot


@njit(cache=True)
def free_orientation():
    """The ``orientation`` vector of
    :func:`~pathfollow_drake.systems.planner.kernels.kinematic_plan` without an orientation
    task."""
    return np.zeros(ORIENT_SIZE)


@njit(cache=True)
def orientation_rows(orientation):
    """The number of task rows an ``orientation`` vector adds: 0, 3 (full) or 2 (axis)."""
    kind = int(orientation[ORIENT_KIND])
    if kind == ORIENTATION_FULL:
        return 3
    if kind == ORIENTATION_AXIS:
        return 2
    return 0
