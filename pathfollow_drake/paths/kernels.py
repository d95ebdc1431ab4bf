"""Compiled kernels of the paths and the path source: the RK4 transport of the normal
(Eq. 11b-c) that builds the table of a spline or user curve and gives its frame between
the nodes (one step from the node to the left, Eq. 14 for ``k1, k2``); the path source's
one vector per evaluation, the frame and the coordinates of Eq. 15, the rate of ``s``
(Eq. 20).

Frame vectors have the layout of the ``frame`` port: r (3), T (3), N1 (3), N2 (3), k1,
k2, dk1/ds, dk2/ds.
"""

import math

import numpy as np
from numba import njit

from ..common.numerics import _axpy, _cross3, _dot, _scale

__all__ = [
    "line_state",
    "path_coordinates",
    "path_state",
    "path_state_rate",
    "s_rate",
    "spline_frame",
    "spline_state",
    "transport_normals",
    "transport_step",
    "transported_frame",
]


@njit(cache=True)
def _interval(x, t):
    """Index i with x[i] <= t < x[i+1], clipped to the first and last interval."""
    i = np.searchsorted(x, t, side="right") - 1
    return min(max(i, 0), len(x) - 2)


@njit(cache=True)
def _quintic(x, c, t):
    """A piecewise quintic in Bernstein form (scipy ``BPoly``, coefficients (6, m))."""
    i = _interval(x, t)
    h = x[i + 1] - x[i]
    a = (t - x[i]) / h
    b = 1.0 - a
    return (c[0, i] * b**5 + 5.0 * c[1, i] * a * b**4 + 10.0 * c[2, i] * a**2 * b**3
            + 10.0 * c[3, i] * a**3 * b**2 + 5.0 * c[4, i] * a**4 * b + c[5, i] * a**5)


@njit(cache=True)
def _cubic(table, u):
    """A piecewise cubic of 3-vectors and its first three derivatives at u, as 3-tuples;
    ``table`` (k + 1, 13): column 0 the knots, columns 1-12 the coefficients of each
    piece, highest power first."""
    i = _interval(table[:, 0], u)
    t = u - table[i, 0]
    c = table[i]
    r = (((c[1] * t + c[4]) * t + c[7]) * t + c[10],
         ((c[2] * t + c[5]) * t + c[8]) * t + c[11],
         ((c[3] * t + c[6]) * t + c[9]) * t + c[12])
    d1 = ((3.0 * c[1] * t + 2.0 * c[4]) * t + c[7],
          (3.0 * c[2] * t + 2.0 * c[5]) * t + c[8],
          (3.0 * c[3] * t + 2.0 * c[6]) * t + c[9])
    d2 = (6.0 * c[1] * t + 2.0 * c[4], 6.0 * c[2] * t + 2.0 * c[5], 6.0 * c[3] * t + 2.0 * c[6])
    d3 = (6.0 * c[1], 6.0 * c[2], 6.0 * c[3])
    return r, d1, d2, d3


@njit(cache=True)
def _tangent(d1, d2):
    """Unit tangent T and dT/ds from the curve's first two derivatives in u."""
    w2 = _dot(d1, d1)
    T = _scale(1.0 / math.sqrt(w2), d1)
    return T, _scale(1.0 / w2, _axpy(-_dot(d2, T), T, d2))


@njit(cache=True)
def _tangent_rate2(d1, d2, d3):
    """d2T/ds2 from the curve's first three derivatives in u."""
    w = math.sqrt(_dot(d1, d1))
    T = _scale(1.0 / w, d1)
    bT = _dot(d2, T)
    normal = _axpy(-bT, T, d2)  # b - <b, T> T
    T_u = _scale(1.0 / w, normal)
    a = _dot(d3, T) + _dot(d2, T_u)
    T_uu = _axpy(-bT / w**2, normal, _scale(1.0 / w, _axpy(-bT, T_u, _axpy(-a, T, d3))))
    # d/ds (T_u / w) = (d/du (T_u / w)) / w
    return _scale(1.0 / w**3, _axpy(-bT, T_u, _scale(w, T_uu)))


@njit(cache=True)
def transport_step(h, T0, Tp0, Tm, Tpm, T1, Tp1, N0):
    """The unit normal at ``s0 + h``: one classical RK4 step of ``N' = -T (T'^T N)``
    (Eq. 11b-c) from ``N0`` at ``s0``, with the tangent and its rate at ``s0``, the
    midpoint and ``s0 + h``; projected on the normal plane of ``T1``, normalized."""
    k1 = _scale(-_dot(Tp0, N0), T0)
    k2 = _scale(-_dot(Tpm, _axpy(0.5 * h, k1, N0)), Tm)
    k3 = _scale(-_dot(Tpm, _axpy(0.5 * h, k2, N0)), Tm)
    k4 = _scale(-_dot(Tp1, _axpy(h, k3, N0)), T1)
    v = _axpy(h / 6.0, _axpy(1.0, _axpy(2.0, k2, k1), _axpy(2.0, k3, k4)), N0)
    v = _axpy(-_dot(T1, v), T1, v)
    return _scale(1.0 / math.sqrt(_dot(v, v)), v)


@njit(cache=True)
def transport_normals(h, T0, Tp0, Tm, Tpm, T1, Tp1, N0, chained):
    """:func:`transport_step` over rows (arrays (n, 3), ``h`` (n,)): each row from its
    own ``N0`` row, or, ``chained``, the table of the parallel-transported normal, row
    ``i`` from the result of row ``i - 1`` (``N0`` (1, 3) the start); (n, 3)."""
    n = h.shape[0]
    out = np.empty((n, 3))
    N = (N0[0, 0], N0[0, 1], N0[0, 2])
    for i in range(n):
        if not chained:
            N = (N0[i, 0], N0[i, 1], N0[i, 2])
        N = transport_step(h[i], T0[i], Tp0[i], Tm[i], Tpm[i], T1[i], Tp1[i], N)
        out[i, 0] = N[0]
        out[i, 1] = N[1]
        out[i, 2] = N[2]
    return out


@njit(cache=True)
def transported_frame(h, T0, Tp0, N0, dm1, dm2, r, d1, d2, d3, cos_beta, sin_beta):
    """The frame vector at ``s = s0 + h``: :func:`transport_step` from the node
    ``(T0, dT0/ds, N0)`` at ``s0``, through the midpoint (curve derivatives
    ``dm1, dm2``) to ``s`` (``r`` and its first three derivatives), turned by ``beta``
    about T; then ``k_i = <dT/ds, N_i>`` (Eq. 14) and ``dk_i/ds = <d2T/ds2, N_i>``."""
    Tm, Tpm = _tangent(dm1, dm2)
    T, Tp = _tangent(d1, d2)
    U1 = transport_step(h, T0, Tp0, Tm, Tpm, T, Tp, N0)
    U2 = _cross3(T, U1)
    N1 = _axpy(cos_beta, U1, _scale(sin_beta, U2))
    N2 = _axpy(-sin_beta, U1, _scale(cos_beta, U2))
    Tpp = _tangent_rate2(d1, d2, d3)
    out = np.empty(16)
    for k in range(3):
        out[k] = r[k]
        out[3 + k] = T[k]
        out[6 + k] = N1[k]
        out[9 + k] = N2[k]
    out[12] = _dot(Tp, N1)
    out[13] = _dot(Tp, N2)
    out[14] = _dot(Tpp, N1)
    out[15] = _dot(Tpp, N2)
    return out


@njit(cache=True)
def spline_frame(s, nodes, u_table, spline_table, beta):
    """Frame vector of a cubic spline at arc length ``s``.

    ``nodes`` (n, 10): the table of arc lengths, T, dT/ds and transported N1;
    ``u_table`` (7, m + 1): row 0 the breakpoints in s of the quintic Hermite ``u(s)``,
    rows 1-6 its Bernstein coefficients; ``spline_table`` (k + 1, 13): column 0 the knots
    in u, columns 1-12 the cubic's coefficients (4 x 3, scipy ``PPoly`` order);
    ``beta``: ``(cos, sin)`` of the initial-normal rotation.  Then
    :func:`transported_frame` from the table node to the left of ``s``.
    """
    s_nodes = nodes[:, 0]
    i = _interval(s_nodes, s)
    s0 = s_nodes[i]
    u = _quintic(u_table[0], u_table[1:, :-1], s)
    um = _quintic(u_table[0], u_table[1:, :-1], s0 + 0.5 * (s - s0))
    _, dm1, dm2, _ = _cubic(spline_table, um)
    r, d1, d2, d3 = _cubic(spline_table, u)
    return transported_frame(s - s0, nodes[i, 1:4], nodes[i, 4:7], nodes[i, 7:10], dm1, dm2,
                             r, d1, d2, d3, beta[0], beta[1])


@njit(cache=True)
def path_coordinates(frame, p):
    """``(d1, d2, d3, margin)``: ``d = S^T (p - r)`` (Eq. 15), ``margin = 1 - k1 d2 - k2 d3``
    (Eq. 20)."""
    out = np.empty(4)
    e = p - frame[0:3]
    out[0] = _dot(frame[3:6], e)
    out[1] = _dot(frame[6:9], e)
    out[2] = _dot(frame[9:12], e)
    out[3] = 1.0 - frame[12] * out[1] - frame[13] * out[2]
    return out


@njit(cache=True)
def path_state(frame, p, s):
    """The path source's one vector at ``s``: the frame (16), then ``d1``, ``s``, ``d2``,
    ``d3`` (so that ``xi = (s, d2, d3)``, Eq. 23, is one slice) and the margin
    (:func:`path_coordinates`), 21 numbers."""
    d = path_coordinates(frame, p)
    out = np.empty(21)
    out[:16] = frame
    out[16] = d[0]
    out[17] = s
    out[18] = d[1]
    out[19] = d[2]
    out[20] = d[3]
    return out


@njit(cache=True)
def line_state(frame0, s, p):
    """:func:`path_state` of a straight line from its frame at ``s = 0``: the frame at
    ``s`` is the same with ``r = r(0) + s T``."""
    frame = frame0.copy()
    for k in range(3):
        frame[k] += s * frame0[3 + k]
    return path_state(frame, p, s)


@njit(cache=True)
def spline_state(s, p, nodes, u_table, spline_table, beta):
    """:func:`path_state` of a spline, its frame from :func:`spline_frame`."""
    return path_state(spline_frame(s, nodes, u_table, spline_table, beta), p, s)


@njit(cache=True)
def path_state_rate(state, p_dot, gamma):
    """``s'`` from the vector of :func:`path_state` (:func:`s_rate`: Eq. 20, stabilised
    by gamma; the vector starts with the frame)."""
    return s_rate(state, p_dot, state[16], state[20], gamma)


@njit(cache=True)
def s_rate(frame, p_dot, d1, margin, gamma):
    """``s' = (T^T p' + gamma d1) / (1 - k1 d2 - k2 d3)``: Eq. 20, stabilised by gamma.

    With ``gamma = 0`` this is Eq. 20.  With ``gamma > 0`` the constraint ``d1 = 0`` of
    the orthogonal projection (Eq. 16) attracts: its rate ``d1' = T^T p' - margin s'``
    (Eq. 17 with Eqs. 11a and 18) becomes ``d1' = -gamma d1``, so the integration error
    of ``s`` decays instead of accumulating, a Baumgarte-type stabilisation of the
    constraint (J. Baumgarte, "Stabilization of constraints and integrals of motion in
    dynamical systems", Comput. Methods Appl. Mech. Eng. 1, 1972); on ``d1 = 0`` the rate
    is exactly Eq. 20.  The path source integrates it (:func:`path_state_rate`) and the
    planner differentiates Eq. 27 with it
    (:func:`~pathfollow_drake.systems.planner.kernels.path_jacobian_rate`).
    """
    return (_dot(frame[3:6], p_dot) + gamma * d1) / margin
