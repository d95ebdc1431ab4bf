"""Compiled numeric kernels: the small dense numerics of one evaluation of the loop.

Each function is a numba ``@njit(cache=True)`` kernel at module level, so it is compiled
once and loaded from numba's on-disk cache by every later process (the cache sits in
``__pycache__`` beside this file; set ``NUMBA_CACHE_DIR`` for a read-only install).
The kernels take and return plain float64 arrays; the MultibodyPlant calls stay in
:mod:`.robot`; the Drake systems wire ports to these kernels (the controller through
:func:`~pathfollow_drake.laws.sliding_mode_law`, which adds its inverse-dynamics calls).

- Paths: the RK4 transport of the normal (Eq. 11b-c) that builds the table of a spline
  or user curve and gives its frame between the nodes (one step from the node to the
  left, Eq. 14 for ``k1, k2``); the path source's one vector per evaluation, the frame
  and the coordinates of Eq. 15, the rate of ``s`` (Eq. 20).
- Robot: ``d/dt dp/dq`` by the chain walk of the spatial Jacobian, ``J*' `` (Eq. 26),
  ``p' = J* z``, ``Gbar' w``, ``Q* = Gbar^T M Gbar`` and ``D*`` (Eq. 7), Cholesky solves
  of small SPD systems.
- Laws: ``F`` (Eq. 24-25), Eq. 27 with its extensions (weights, a null-space term,
  progress scaling) and its exact time derivative in one kernel
  (:func:`kinematic_plan`; ``W = I``, ``z0 = 0``, ``kappa = 1`` is the paper's case), the
  smallest singular value of ``L``, the sliding surface and the torque of Eq. 34 (one
  pass before the inverse-dynamics calls of the law, one after).

Frame vectors have the layout of the ``frame`` port: r (3), T (3), N1 (3), N2 (3), k1,
k2, dk1/ds, dk2/ds.
"""

import math

import numpy as np
from numba import njit

__all__ = [
    "angular_jacobian_dot",
    "bishop_angular_velocity",
    "bishop_angular_velocity_rate",
    "cholesky_solve",
    "ee_jacobian_dot",
    "drive_rates",
    "ee_velocity",
    "frame_rotation",
    "free_orientation",
    "heading_rate_times",
    "j_star_dot",
    "joint_limit_push",
    "kinematic_plan",
    "line_state",
    "orientation_error",
    "orientation_rate",
    "orientation_rows",
    "path_coordinates",
    "path_jacobian_rate",
    "path_state",
    "path_state_rate",
    "polarization",
    "progress_bound",
    "projection_matrix",
    "rate_bounds",
    "reduced_inertia",
    "reduced_terms",
    "reference_forces",
    "rotation_log",
    "rotation_log_rate",
    "sliding_mode_rows",
    "sliding_mode_tau",
    "sliding_mode_torque",
    "sliding_surface",
    "s_rate",
    "smallest_singular_value",
    "spline_frame",
    "spline_state",
    "state_derivatives",
    "stop_bound",
    "transport_normals",
    "transport_step",
    "transported_frame",
    "unlimited_table",
    "weighted_solution",
    "weighted_solution_rate",
]


# Products of small matrices by plain loops: BLAS calls cost more than the arithmetic
@njit(cache=True)
def _mm(A, B):
    """A B."""
    n, k = A.shape
    m = B.shape[1]
    out = np.zeros((n, m))
    for i in range(n):
        for l in range(k):
            a = A[i, l]
            for j in range(m):
                out[i, j] += a * B[l, j]
    return out


@njit(cache=True)
def _mv(A, x):
    """A x."""
    n, k = A.shape
    out = np.zeros(n)
    for i in range(n):
        v = 0.0
        for l in range(k):
            v += A[i, l] * x[l]
        out[i] = v
    return out


@njit(cache=True)
def _mtv(A, x):
    """A^T x."""
    n, k = A.shape
    out = np.zeros(k)
    for l in range(n):
        a = x[l]
        for j in range(k):
            out[j] += A[l, j] * a
    return out


@njit(cache=True)
def _mtm(A, B):
    """A^T B."""
    n, k = A.shape
    m = B.shape[1]
    out = np.zeros((k, m))
    for l in range(n):
        for i in range(k):
            a = A[l, i]
            for j in range(m):
                out[i, j] += a * B[l, j]
    return out


@njit(cache=True)
def _mmt(A, B):
    """A B^T."""
    n, k = A.shape
    m = B.shape[0]
    out = np.empty((n, m))
    for i in range(n):
        for j in range(m):
            v = 0.0
            for l in range(k):
                v += A[i, l] * B[j, l]
            out[i, j] = v
    return out


# ---------------------------------------------------------------------- linear algebra
@njit(cache=True)
def cholesky(A, relative):
    """The Cholesky factor of a small SPD ``A``, ``(L, ok)``; ``ok`` False when a pivot is
    not above ``relative`` times its diagonal entry (0: not positive definite)."""
    n = A.shape[0]
    Lc = np.zeros((n, n))
    for j in range(n):
        d = A[j, j]
        for k in range(j):
            d -= Lc[j, k] * Lc[j, k]
        if not d > relative * A[j, j]:
            return Lc, False
        Lc[j, j] = math.sqrt(d)
        for i in range(j + 1, n):
            v = A[i, j]
            for k in range(j):
                v -= Lc[i, k] * Lc[j, k]
            Lc[i, j] = v / Lc[j, j]
    return Lc, True


@njit(cache=True)
def cholesky_solve(A, b):
    """``x = A^-1 b`` for a small SPD ``A`` by Cholesky; ``(x, ok)``, ``ok`` False if
    ``A`` is not positive definite."""
    n = A.shape[0]
    x = np.empty(n)
    Lc, ok = cholesky(A, 0.0)
    if not ok:
        return x, False
    for i in range(n):  # L u = b
        v = b[i]
        for k in range(i):
            v -= Lc[i, k] * x[k]
        x[i] = v / Lc[i, i]
    for i in range(n - 1, -1, -1):  # L^T x = u
        v = x[i]
        for k in range(i + 1, n):
            v -= Lc[k, i] * x[k]
        x[i] = v / Lc[i, i]
    return x, True


@njit(cache=True)
def smallest_singular_value(A):
    """Smallest singular value of ``L`` from the 3 x 3 ``A = L L^T``: the smallest
    eigenvalue of ``A`` by the trigonometric solution of its characteristic cubic, LAPACK's
    symmetric eigensolver when ``A`` is close to singular (where the closed form loses
    relative accuracy)."""
    a, b, c, d, e, f = A[0, 0], A[0, 1], A[0, 2], A[1, 1], A[1, 2], A[2, 2]
    mean = (a + d + f) / 3.0
    off = b * b + c * c + e * e
    spread = math.sqrt(((a - mean) ** 2 + (d - mean) ** 2 + (f - mean) ** 2 + 2.0 * off) / 6.0)
    if spread <= 1e-12 * abs(mean):
        smallest = mean  # A is a multiple of the identity
    else:
        a, d, f = (a - mean) / spread, (d - mean) / spread, (f - mean) / spread
        b, c, e = b / spread, c / spread, e / spread
        half_det = 0.5 * (a * (d * f - e * e) - b * (b * f - e * c) + c * (b * e - d * c))
        angle = math.acos(min(1.0, max(-1.0, half_det))) / 3.0
        smallest = mean + 2.0 * spread * math.cos(angle + 2.0 * math.pi / 3.0)
    if smallest < 1e-6 * (3.0 * mean):
        smallest = np.linalg.eigvalsh(np.ascontiguousarray(A))[0]
    return math.sqrt(max(smallest, 0.0))


# ---------------------------------------------------------------------- paths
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


# 3-vectors as tuples inside the path kernels: no array temporaries
@njit(cache=True)
def _dot(a, b):
    """Dot product of two 3-vectors (tuples or arrays)."""
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


@njit(cache=True)
def _axpy(alpha, x, y):
    """alpha x + y for 3-vectors, as a tuple."""
    return (alpha * x[0] + y[0], alpha * x[1] + y[1], alpha * x[2] + y[2])


@njit(cache=True)
def _scale(alpha, x):
    return (alpha * x[0], alpha * x[1], alpha * x[2])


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
def _cross(a, b):
    return np.array([a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2],
                     a[0] * b[1] - a[1] * b[0]])


@njit(cache=True)
def _cross3(a, b):
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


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
    planner differentiates Eq. 27 with it (:func:`path_jacobian_rate`).
    """
    return (_dot(frame[3:6], p_dot) + gamma * d1) / margin


# ---------------------------------------------------------------------- robot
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


# ---------------------------------------------------------------------- laws
#: Rows of the ``limits`` table of :func:`kinematic_plan` (one column per entry of z):
#: the diagonal of ``W^-1``, the lower and upper stops of the joints (``q[3:]``, whose
#: rates are ``z``), the velocity limits, the acceleration limits; ``inf`` where there
#: is none.
LIMIT_W_INV, LIMIT_LOWER, LIMIT_UPPER, LIMIT_VELOCITY, LIMIT_ACCELERATION = 0, 1, 2, 3, 4
LIMIT_ROWS = 5
#: Entries of the ``options`` vector of :func:`kinematic_plan`: the joint-limit cost's
#: margin and gain, the fraction of the velocity limits the progress scaling keeps, the
#: rate of ``kappa``.
OPTION_COST_MARGIN, OPTION_COST_GAIN, OPTION_VELOCITY_MARGIN, OPTION_KAPPA_RATE = 0, 1, 2, 3
#: ... the braking time of the stops (s): a joint's rate towards a stop is at most its
#: distance to the stop over this time, and over an acceleration limit at most the rate
#: it can brake from within that distance (:func:`stop_bound`); and 1 when the stops are
#: hard bounds of the plan, 0 when only the joint-limit cost keeps the joints from them.
OPTION_BRAKE_TIME, OPTION_HARD_STOPS = 4, 5
#: What bounds a saturated joint in :func:`saturate_in_null_space`.
SATURATED_NONE, SATURATED_VELOCITY, SATURATED_STOP = 0, 1, 2
#: Layout of :func:`kinematic_plan`'s vector after ``(z_ref, z_ref')`` (``2 n_z``):
#: ``e_xi`` (3), ``sigma_min(L)``, ``kappa'``, the scale, ``ok``, the progress the plan
#: uses (``min(kappa, kappa_max)``), the number of saturated joints.
PLAN_E_XI, PLAN_SIGMA_MIN, PLAN_KAPPA_DOT, PLAN_SCALE, PLAN_OK = 0, 3, 4, 5, 6
#: ... then the orientation error angle (rad) and the desired end-effector rotation
#: (9, row-major; the identity without an orientation task).
PLAN_PROGRESS, PLAN_SATURATED, PLAN_E_R, PLAN_R_D, PLAN_TAIL = 7, 8, 9, 10, 19
#: Kinds of orientation task (the ``ORIENT_KIND`` entry of :func:`kinematic_plan`'s
#: ``orientation`` vector): none, the whole rotation (3 rows), one tool axis (2 rows).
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
def projection_matrix(frame, margin):
    """``F = [-T^T / (k1 d2 + k2 d3 - 1); N1^T; N2^T]`` (Eq. 24-25), ``xi' = F p'``."""
    F = np.empty((3, 3))
    F[0] = frame[3:6] / margin
    F[1] = frame[6:9]
    F[2] = frame[9:12]
    return F


@njit(cache=True)
def weighted_solution(L, W_inv, w, z0):
    """Eq. 27 weighted, with a null-space term: ``(z, A, y, ok)`` with
    ``z = W^-1 L^T y + z0 = L# w + (I - L# L) z0``, ``y = A^-1 (w - L z0)``,
    ``A = L W^-1 L^T``, ``L# = W^-1 L^T A^-1``: the solution of ``L z = w`` of least
    ``(z - z0)^T W (z - z0)``.  ``W^-1`` is diagonal (``W_inv`` its diagonal); an entry 0
    takes that joint out of the solution (its ``z_i = z0_i``).  ``W = I``, ``z0 = 0`` is
    Eq. 27, ``z = L^T (L L^T)^-1 w``."""
    n, m = L.shape
    A = np.empty((n, n))
    for i in range(n):
        for j in range(n):
            v = 0.0
            for k in range(m):
                v += L[i, k] * W_inv[k] * L[j, k]
            A[i, j] = v
    y, ok = cholesky_solve(A, w - _mv(L, z0))
    return W_inv * _mtv(L, y) + z0, A, y, ok


@njit(cache=True)
def weighted_solution_rate(L, W_inv, A, y, z, L_dot, w_dot, z0_dot):
    """Exact time derivative of :func:`weighted_solution` (``W`` constant):
    ``z' = W^-1 (L'^T y + L^T y') + z0'``,
    ``y' = A^-1 (w' - L' z - L (W^-1 L'^T y + z0'))``; ``(z', ok)``."""
    LdTy = _mtv(L_dot, y)
    y_dot, ok = cholesky_solve(A, w_dot - _mv(L_dot, z) - _mv(L, W_inv * LdTy + z0_dot))
    return W_inv * (LdTy + _mtv(L, y_dot)) + z0_dot, ok


@njit(cache=True)
def joint_limit_push(joints, lower, upper, cost_margin, cost_gain):
    """``z0 = -k grad H`` and its derivative ``dz0/dq`` (diagonal) for the cost
    ``H(q) = 1/2 sum_i max(0, l_i + m - q_i)^2 + max(0, q_i - u_i + m)^2``, zero farther
    than the margin ``m`` from the stops ``l_i``, ``u_i``, quadratic inside it
    (``k = cost_gain``); ``joints`` is ``q[3:]``, whose rates are ``z``."""
    n = joints.shape[0]
    z0 = np.empty(n)
    dz0 = np.empty(n)
    for i in range(n):
        below = max(lower[i] + cost_margin - joints[i], 0.0)
        above = max(joints[i] - upper[i] + cost_margin, 0.0)
        z0[i] = cost_gain * (below - above)
        dz0[i] = -cost_gain if (below > 0.0 or above > 0.0) else 0.0
    return z0, dz0


@njit(cache=True)
def progress_bound(p, c, bound):
    """``(kappa, feasible)``: the largest ``kappa`` in ``[0, 1]`` with
    ``|kappa p_i + c_i| <= bound_i`` for every finite ``bound_i``; ``(0, False)`` when no
    ``kappa`` in ``[0, 1]`` keeps them (``z = kappa p + c`` is affine in the progress
    scale: ``p`` the feed-forward part per unit ``kappa``, ``c`` the rest)."""
    lo, hi = 0.0, 1.0
    for i in range(p.shape[0]):
        vi = bound[i]
        if not math.isfinite(vi):
            continue
        if abs(p[i]) < 1e-15:
            if abs(c[i]) > vi:
                return 0.0, False
            continue
        a, b = (-vi - c[i]) / p[i], (vi - c[i]) / p[i]
        lo, hi = max(lo, min(a, b)), min(hi, max(a, b))
    if lo > hi:
        return 0.0, False
    return hi, True


@njit(cache=True)
def path_jacobian_rate(Jw, Jv, Gbar, frame, xi, d1, margin, F, Js, z, gamma):
    """``L' = F' J* + F J*'`` (Eq. 26) and ``xi'`` (Eqs. 20, 22) along ``q' = Gbar z``;
    ``s'`` by :func:`s_rate` (stabilised by ``gamma``)."""
    k1, k2 = frame[12], frame[13]
    p_dot = _mv(Js, z)
    s_dot = s_rate(frame, p_dot, d1, margin, gamma)  # Eq. 20, stabilised
    d2_dot = _dot(frame[6:9], p_dot) - k1 * s_dot * d1  # Eq. 22b
    d3_dot = _dot(frame[9:12], p_dot) - k2 * s_dot * d1  # Eq. 22c
    xi_dot = np.array([s_dot, d2_dot, d3_dot])
    margin_dot = -(frame[14] * s_dot * xi[1] + k1 * d2_dot + frame[15] * s_dot * xi[2]
                   + k2 * d3_dot)
    # F' in the basis of F's rows: T' = s' (k1 N1 + k2 N2) (Eq. 13), N_i' = -k_i s' T (Eq. 12)
    c = s_dot / margin
    B = np.zeros((3, 3))
    B[0, 0] = -margin_dot / margin
    B[0, 1] = k1 * c
    B[0, 2] = k2 * c
    B[1, 0] = -k1 * s_dot * margin
    B[2, 0] = -k2 * s_dot * margin
    return _mm(_mm(B, F), Js) + _mm(F, j_star_dot(Jw, Jv, Gbar, _mv(Gbar, z))), xi_dot


@njit(cache=True)
def stop_bound(distance, acceleration, brake_time):
    """``(bound, slope)``: the largest rate towards a stop ``distance`` away,
    ``min(d / T, sqrt(2 a d))`` (0 at or past the stop), and its derivative with
    respect to ``d`` (past the stop 0, at it the slope ``1 / T`` on the inner side).
    ``d / T`` alone (``a = inf``) is an exponential approach that never passes the stop;
    with an acceleration limit ``a`` the joint brakes at ``a`` from ``sqrt(2 a d)`` (the
    rate it can stop from within ``d``) until ``d < 2 a T^2``, where the linear bound is
    the lower one."""
    if distance < 0.0:
        return 0.0, 0.0
    if distance == 0.0:
        return 0.0, 1.0 / brake_time
    linear = distance / brake_time
    braking = math.sqrt(2.0 * acceleration * distance)
    if braking < linear:
        return braking, acceleration / braking
    return linear, 1.0 / brake_time


@njit(cache=True)
def rate_bounds(joints, lower, upper, velocity, acceleration, fraction, brake_time):
    """``(lo, hi, kind_lo, kind_hi)``: the hard bounds of each rate ``z_i`` (the joint of
    ``q[3 + i]``), ``max(-f v_i, -b(q_i - l_i)) <= z_i <= min(f v_i, b(u_i - q_i))`` with
    ``f = fraction`` and ``b`` the bound of a stop :func:`stop_bound` (its
    ``acceleration[i]`` and ``brake_time``): the velocity limit, and a position stop as a
    rate bound that falls to zero at the stop (never passing it), and zero for a joint
    past its stop (so that resting is always within the bounds); ``kind_*`` say which
    one bounds (``SATURATED_VELOCITY`` or ``SATURATED_STOP``)."""
    n = joints.shape[0]
    lo, hi = np.empty(n), np.empty(n)
    kind_lo, kind_hi = np.empty(n, np.int64), np.empty(n, np.int64)
    for i in range(n):
        v = fraction * velocity[i]
        # a joint past its stop (a dynamic plant presses into it) may rest, not return
        stop_hi = stop_bound(upper[i] - joints[i], acceleration[i], brake_time)[0]
        stop_lo = -stop_bound(joints[i] - lower[i], acceleration[i], brake_time)[0]
        if stop_hi < v:
            hi[i], kind_hi[i] = stop_hi, SATURATED_STOP
        else:
            hi[i], kind_hi[i] = v, SATURATED_VELOCITY
        if stop_lo > -v:
            lo[i], kind_lo[i] = stop_lo, SATURATED_STOP
        else:
            lo[i], kind_lo[i] = -v, SATURATED_VELOCITY
    return lo, hi, kind_lo, kind_hi


@njit(cache=True)
def _largest_scale(a, b, lo, hi, saturated, cap):
    """The largest ``s`` in ``[0, cap]`` with ``lo_i <= s a_i + b_i <= hi_i`` for every
    joint not ``saturated``, the joint that bounds it and the side (+1 upper, -1 lower);
    ``s = -1`` when a joint is out of its bounds already at ``s = 0`` (then that joint,
    the most violating one)."""
    tol = 1e-12
    worst, j, side = 0.0, -1, 0
    for i in range(a.shape[0]):
        if saturated[i]:
            continue
        if b[i] > hi[i] + tol and b[i] - hi[i] > worst:
            worst, j, side = b[i] - hi[i], i, 1
        elif b[i] < lo[i] - tol and lo[i] - b[i] > worst:
            worst, j, side = lo[i] - b[i], i, -1
    if j >= 0:
        return -1.0, j, side
    s, j, side = cap, -1, 0
    for i in range(a.shape[0]):
        if saturated[i] or abs(a[i]) < 1e-15:
            continue
        if a[i] > 0.0:
            bound, sign = (hi[i] - b[i]) / a[i], 1
        else:
            bound, sign = (lo[i] - b[i]) / a[i], -1
        if bound < s:
            s, j, side = max(bound, 0.0), i, sign
    return s, j, side


@njit(cache=True)
def _full_rank(A):
    """Whether the SPD ``A`` has full rank to working precision: every Cholesky pivot
    above ``1e-12`` of its diagonal entry."""
    return cholesky(A, 1e-12)[1]


@njit(cache=True)
def saturate_in_null_space(L, W_inv, x_rate, feedback, z0, lo, hi, kind_lo, kind_hi, cap):
    """Saturation in the Null Space (Flacco, De Luca, Khatib, IEEE T-RO 31(3), 2015,
    Alg. 1 with the optimal task scale) for ``L z = s x' + f``: the task scale ``s``
    (the progress) multiplies the feed-forward ``x'`` of the task, not its feedback
    ``f``.

    Start with every joint in the weighted minimum-norm solution
    (:func:`weighted_solution`, null-space term ``z0``); on each pass take the largest
    scale ``s <= cap`` that keeps every joint of the solution within ``[lo, hi]``
    (``z = s a + b`` is affine in ``s``); if it is below ``cap``, saturate the joint that
    bounds it at that bound (``W^-1_jj = 0`` takes it out of ``L#``, its rate fixed at
    the bound through ``z0_j``) and solve again, keeping the best scale met; stop when
    ``cap`` is feasible or ``L W^-1 L^T`` loses rank.  A joint out of its bounds at
    ``s = 0`` (the feedback alone exceeds them) is saturated first.

    Returns ``(s, W^-1, z0, kinds, ok)``: the scale (``-1`` when no pass was feasible
    even at ``s = 0``: then the last active set whose ``L W^-1 L^T`` has full rank),
    the weights and null-space term of the active set that reaches it, what bounds each
    joint (``SATURATED_*``), and ``ok`` False only when ``L`` itself has lost rank.
    Away from every bound it is one pass with ``s = cap``: the weighted solution of
    Eq. 27 itself."""
    n = W_inv.shape[0]
    W, zs = W_inv.copy(), z0.copy()
    saturated = np.zeros(n, np.bool_)
    kinds = np.zeros(n, np.int64)
    best_s = -1.0
    best_W, best_zs, best_kinds = W.copy(), zs.copy(), kinds.copy()
    solved = False  # whether some pass had L W^-1 L^T of full rank
    active = n
    for _ in range(n + 1):
        b, A, _, ok = weighted_solution(L, W, feedback, zs)  # z at s = 0
        if not ok or not _full_rank(A):
            break
        solved = True
        last_W, last_zs, last_kinds = W.copy(), zs.copy(), kinds.copy()
        y_a, _ = cholesky_solve(A, x_rate)
        a = W * _mtv(L, y_a)  # dz/ds
        s, j, side = _largest_scale(a, b, lo, hi, saturated, cap)
        if s > best_s:
            best_s, best_W, best_zs, best_kinds = s, W.copy(), zs.copy(), kinds.copy()
        if s >= cap or j < 0 or active - 1 < L.shape[0]:
            break  # feasible, or saturating one more would leave the task rank-deficient
        active -= 1
        saturated[j] = True
        W[j] = 0.0
        if side > 0:
            zs[j], kinds[j] = hi[j], kind_hi[j]
        else:
            zs[j], kinds[j] = lo[j], kind_lo[j]
    if not solved:  # L itself has lost rank
        return -1.0, W, zs, kinds, False
    if best_s < 0.0:  # never feasible: the last solvable active set, at s = 0
        return -1.0, last_W, last_zs, last_kinds, True
    return best_s, best_W, best_zs, best_kinds, True


# ---------------------------------------------------------------------- orientation
@njit(cache=True)
def _skew(w):
    """``[w]x``: the matrix of ``v -> w x v``."""
    out = np.zeros((3, 3))
    out[0, 1], out[0, 2], out[1, 2] = -w[2], w[1], -w[0]
    out[1, 0], out[2, 0], out[2, 1] = w[2], -w[1], w[0]
    return out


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


@njit(cache=True)
def free_orientation():
    """The ``orientation`` vector of :func:`kinematic_plan` without an orientation task."""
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


@njit(cache=True)
def unlimited_table(nz):
    """The ``(limits, options)`` of :func:`kinematic_plan` for the paper's Eq. 27:
    ``W = I``, no stops, no velocity limit, no joint-limit cost, ``kappa`` constant."""
    limits = np.empty((LIMIT_ROWS, nz))
    limits[LIMIT_W_INV] = 1.0
    limits[LIMIT_LOWER] = -np.inf
    limits[LIMIT_UPPER] = np.inf
    limits[LIMIT_VELOCITY] = np.inf
    limits[LIMIT_ACCELERATION] = np.inf
    options = np.array([0.0, 0.0, 1.0, 0.0, 1.0, 1.0])
    return limits, options


@njit(cache=True)
def _task_sigma_min(L):
    """The smallest singular value of the task matrix: :func:`smallest_singular_value`
    for the 3 rows of ``L``, the symmetric eigensolver for a stacked task."""
    A = _mmt(L, L)
    if L.shape[0] == 3:
        return smallest_singular_value(A)
    return math.sqrt(max(np.linalg.eigvalsh(A)[0], 0.0))


@njit(cache=True)
def kinematic_plan(Jw, Jv, Gbar, joints, z, use_z, frame, xi, d1, margin, profile, kappa,
                   Kk, gamma, limits, options, R_E, orientation):
    """Eq. 27 and its extensions, with the exact rate, in one pass; as one vector
    ``(z_ref, z_ref', e_xi, sigma_min(L), kappa', scale, ok, progress, saturated, e_R,
    R_d)``
    (``2 n_z + PLAN_TAIL``, layout in ``PLAN_*``).

    The plan, in this order:

    1. the task: ``L = F J*`` (Eqs. 24-26), ``e_xi = xi - xi_d``,
       ``w = xi_d' - Kk e_xi`` with the profile ``(x, x', x'')`` (9) scaled by the
       progress: ``xi_d = x``, ``xi_d' = kappa x'``, ``xi_d'' = kappa' x' + kappa^2 x''``
       (Eq. 55 extended);
    2. the null-space term ``z0`` of the joint-limit cost (:func:`joint_limit_push`,
       ``options``' gain 0 removes it);
    3. the weighted minimum-norm solution ``z = L# w + (I - L# L) z0``
       (:func:`weighted_solution`, ``W^-1`` the ``LIMIT_W_INV`` row): ``L z = w`` whatever
       ``z0`` and ``W``, so ``e_xi' = -Kk e_xi`` (Theorem 1);
    4. with limits, the hard bounds of every rate (:func:`rate_bounds`: velocity limits,
       and stops as rate bounds that reach zero at the stop, braking time
       ``OPTION_BRAKE_TIME``, acceleration limits ``LIMIT_ACCELERATION``) by Saturation
       in the Null Space (:func:`saturate_in_null_space`, Flacco, De Luca, Khatib 2015):
       a joint whose rate would pass a bound is taken out of the solution at that bound
       and the rest solve the task; the task scale is the progress: ``kappa_max``, the
       largest progress the bounds (at ``velocity_margin`` of the velocity limits) allow,
       drives ``kappa' = r (kappa_max - kappa)``, and the plan uses
       ``min(kappa, kappa_max)`` (``progress``) within the same bounds (the rest of each
       velocity limit absorbs the tracking error of a dynamic plant), so ``L z_ref = w``
       holds whenever the bounds leave a solution; only when even zero progress leaves
       none (the feedback alone exceeds them) is the whole ``z`` scaled into them
       (``scale < 1``, Theorem 1 suspended meanwhile);
    5. the exact rate along ``q' = Gbar z`` (``z`` the robot's velocity, or ``z_ref``
       itself when ``use_z`` is False: a velocity-controlled robot):
       ``L'`` and ``xi'`` (:func:`path_jacobian_rate`), ``w' = xi_d'' - Kk (xi' - xi_d')``,
       ``z0' = (dz0/dq) z`` for the joints in the solution and the rates of their bounds
       for the saturated ones (``-b'(d) z_i`` at a stop's bound ``b(d)``, 0 at a
       velocity limit), then :func:`weighted_solution_rate` with the active set held
       (the rate is one-sided where the set changes), with ``w'`` times the scale.  The
       rates of ``kappa_max`` (while ``progress = kappa_max < kappa``) and of the scale
       are left out (one-sided too).

    ``limits`` (``LIMIT_ROWS`` x n_z, rows ``LIMIT_*``) and ``options`` (6,
    ``OPTION_*``) carry the limits; :func:`unlimited_table` gives ``W = I``, ``z0 = 0``
    and no bound, where with ``kappa = 1`` this is the paper's Eq. 27,
    ``z_ref = L^T (L L^T)^-1 (xi_d' - Kk (xi - xi_d))``, and its rate, operation for
    operation; away from every bound the limited plan is step 3 alone.

    Orientation (``orientation``, layout ``ORIENT_*``; :func:`free_orientation`: none,
    and then ``R_E`` is not read): the rows of the orientation error ``y`` of the
    end-effector rotation ``R_E`` (:func:`orientation_error`) are stacked under ``L``,
    ``[L; G (Jw Gbar - b L_s)] z = [w; G b gamma d1 / margin - Ko y]`` with
    ``b = k1 N2 - k2 N1`` (the Bishop frame turns at ``s' b``, and
    ``s' = L_s z + gamma d1 / margin``, ``L_s`` the first row of ``L``, Eq. 20), so that
    ``G (w_E - w_d) = -Ko y``: ``y' = -Ko y`` (full: ``J_l^-1(y) y = y``), the
    orientation's Theorem 1.  The stacked task goes through steps 3-5 whole (its rows have
    no feed-forward of their own: the frame's rate enters through ``L_s``); the rate adds
    ``(G M)' = G' M + G M'``, ``M' = Jw' Gbar - s' b_s L_s - b L_s'``
    (:func:`angular_jacobian_dot`, :func:`bishop_angular_velocity_rate`,
    :func:`orientation_rate`).  ``sigma_min`` is then that of the stacked task.
    """
    nz = Gbar.shape[1]
    out = np.zeros(2 * nz + PLAN_TAIL)
    Js = _mm(Jv, Gbar)  # J* (Eq. 26)
    F = projection_matrix(frame, margin)  # Eq. 24-25
    L = _mm(F, Js)  # Eq. 26
    e_xi = xi - profile[0:3]
    tail = 2 * nz
    for k in range(3):  # R_d: the identity without an orientation task
        out[tail + PLAN_R_D + 4 * k] = 1.0
    n_o = orientation_rows(orientation)
    x_rate, feedback = profile[3:6], -_mv(Kk, e_xi)
    if n_o > 0:  # the stacked task [L; L_o] z = [w; w_o]
        y, G, R_d, angle = orientation_error(R_E, frame, orientation)
        Jo = _mm(Jw, Gbar)  # w_E = Jw Gbar z
        b = bishop_angular_velocity(frame) if orientation[ORIENT_PATH] > 0.0 else np.zeros(3)
        M = Jo.copy()
        for i in range(3):
            for j in range(nz):
                M[i, j] -= b[i] * L[0, j]
        c = gamma * d1 / margin  # s' = L_s z + c (Eq. 20, stabilised)
        Gb = _mv(G, b)
        w_o = c * Gb - orientation[ORIENT_GAIN] * y
        L_task = np.empty((3 + n_o, nz))
        L_task[:3] = L
        L_task[3:] = _mm(G, M)
        x_rate = np.zeros(3 + n_o)
        x_rate[:3] = profile[3:6]
        fb = np.empty(3 + n_o)
        fb[:3] = feedback
        fb[3:] = w_o
        feedback = fb
        out[tail + PLAN_E_R] = angle
        for i in range(3):
            for j in range(3):
                out[tail + PLAN_R_D + 3 * i + j] = R_d[i, j]
    else:
        L_task = L
    W_inv = limits[LIMIT_W_INV]
    lower, upper, velocity = limits[LIMIT_LOWER], limits[LIMIT_UPPER], limits[LIMIT_VELOCITY]
    acceleration = limits[LIMIT_ACCELERATION]
    if options[OPTION_COST_GAIN] > 0.0:
        z0, dz0 = joint_limit_push(joints, lower, upper, options[OPTION_COST_MARGIN],
                                   options[OPTION_COST_GAIN])
    else:
        z0, dz0 = np.zeros(nz), np.zeros(nz)
    if options[OPTION_HARD_STOPS] == 0.0:  # the stops only through the cost z0
        lower, upper = np.full(nz, -np.inf), np.full(nz, np.inf)
    bounded = False
    for i in range(nz):
        bounded = bounded or math.isfinite(velocity[i]) or math.isfinite(lower[i]) \
            or math.isfinite(upper[i])
    W, zs = W_inv, z0
    kinds = np.zeros(nz, np.int64)
    kappa_max, progress, scale = 1.0, kappa, 1.0
    brake = options[OPTION_BRAKE_TIME]
    if bounded:
        lo, hi, kind_lo, kind_hi = rate_bounds(joints, lower, upper, velocity, acceleration,
                                               options[OPTION_VELOCITY_MARGIN], brake)
        s_max, _, _, _, ok = saturate_in_null_space(L_task, W_inv, x_rate, feedback, z0, lo,
                                                    hi, kind_lo, kind_hi, 1.0)
        if not ok:
            return out
        kappa_max = max(s_max, 0.0)
        progress = min(kappa, kappa_max)
        s, W, zs, kinds, ok = saturate_in_null_space(L_task, W_inv, x_rate, feedback, z0,
                                                     lo, hi, kind_lo, kind_hi, progress)
        if not ok:
            return out
        if s < 0.0:  # even no progress breaks a bound: scale the whole task (SNS again)
            progress = 0.0
            scale, W, zs, kinds, ok = saturate_in_null_space(
                L_task, W_inv, feedback, np.zeros(3 + n_o), z0, lo, hi, kind_lo, kind_hi,
                1.0)
            if not ok:
                return out
            if scale < 0.0:  # no plan keeps the bounds: hold still (the run says why)
                out[tail + PLAN_E_XI:tail + PLAN_E_XI + 3] = e_xi
                out[tail + PLAN_SIGMA_MIN] = _task_sigma_min(L_task)
                out[tail + PLAN_KAPPA_DOT] = options[OPTION_KAPPA_RATE] * (kappa_max - kappa)
                out[tail + PLAN_OK] = 1.0
                out[tail + PLAN_SATURATED] = nz
                return out
        else:
            progress = min(s, progress)
    rate = progress * profile[3:6]  # xi_d'
    w = scale * (rate - _mv(Kk, e_xi))
    if n_o > 0:
        w_task = np.empty(3 + n_o)
        w_task[:3] = w
        w_task[3:] = scale * w_o
        w = w_task
    u, A, y_sol, ok = weighted_solution(L_task, W, w, zs)
    if not ok:
        return out
    kappa_dot = options[OPTION_KAPPA_RATE] * (kappa_max - kappa)
    progress_dot = kappa_dot if progress == kappa else 0.0
    accel = progress_dot * profile[3:6] + progress * progress * profile[6:9]  # xi_d''
    z_ref = u
    zz = z if use_z else z_ref
    L_dot, xi_dot = path_jacobian_rate(Jw, Jv, Gbar, frame, xi, d1, margin, F, Js, zz, gamma)
    w_dot = scale * (accel - _mv(Kk, xi_dot - rate))
    if n_o > 0:  # the orientation rows' rates: (G M)' and w_o'
        s_dot = xi_dot[0]
        y_dot, G_dot = orientation_rate(y, G, R_E, frame, orientation, _mv(Jo, zz), s_dot)
        # (Jw Gbar)' = Jw' Gbar: Gbar' has only x, y rows, whose Jw columns are 0
        M_dot = _mm(angular_jacobian_dot(Jw, _mv(Gbar, zz)), Gbar)
        b_dot = s_dot * bishop_angular_velocity_rate(frame) if orientation[ORIENT_PATH] > 0.0 \
            else np.zeros(3)
        for i in range(3):
            for j in range(nz):
                M_dot[i, j] -= b_dot[i] * L[0, j] + b[i] * L_dot[0, j]
        L_task_dot = np.empty((3 + n_o, nz))
        L_task_dot[:3] = L_dot
        L_task_dot[3:] = _mm(G_dot, M) + _mm(G, M_dot)
        margin_dot = -(frame[14] * s_dot * xi[1] + frame[12] * xi_dot[1]
                       + frame[15] * s_dot * xi[2] + frame[13] * xi_dot[2])
        c_dot = (-gamma * gamma * d1 - c * margin_dot) / margin  # d1' = -gamma d1
        w_o_dot = c_dot * Gb + c * (_mv(G_dot, b) + _mv(G, b_dot)) \
            - orientation[ORIENT_GAIN] * y_dot
        wt_dot = np.empty(3 + n_o)
        wt_dot[:3] = w_dot
        wt_dot[3:] = scale * w_o_dot
        w_dot = wt_dot
        L_dot = L_task_dot
    z0_dot = dz0 * zz
    saturated = 0
    for i in range(nz):
        if kinds[i] == SATURATED_STOP:  # at the bound b(d) of the stop it moves to,
            # or (b = 0) of the stop it is at or past
            above = zs[i] > 0.0 or (zs[i] == 0.0 and upper[i] <= joints[i])
            d = upper[i] - joints[i] if above else joints[i] - lower[i]
            d_dot = -zz[i] if above else zz[i]
            # b stays 0 past the stop and at it moving out: b' = 0 there
            slope = stop_bound(d, acceleration[i], brake)[1] if d > 0.0 or d_dot > 0.0 \
                else 0.0
            z0_dot[i] = -zz[i] * slope  # the bound's rate on either side: -b'(d) z
            saturated += 1
        elif kinds[i] == SATURATED_VELOCITY:
            z0_dot[i] = 0.0
            saturated += 1
    u_dot, ok = weighted_solution_rate(L_task, W, A, y_sol, u, L_dot, w_dot, z0_dot)
    out[0:nz] = z_ref
    out[nz:2 * nz] = u_dot
    out[tail + PLAN_E_XI:tail + PLAN_E_XI + 3] = e_xi
    out[tail + PLAN_SIGMA_MIN] = _task_sigma_min(L_task)
    out[tail + PLAN_KAPPA_DOT] = kappa_dot
    out[tail + PLAN_SCALE] = scale
    out[tail + PLAN_OK] = 1.0 if ok else 0.0
    out[tail + PLAN_PROGRESS] = progress
    out[tail + PLAN_SATURATED] = saturated
    return out


@njit(cache=True)
def sliding_surface(z, z_ref, z_ref_dot, e, Lam):
    """Rows ``(e_z, sigma, z_dyn, z_dyn')``: ``e_z = z - z_ref`` (Eq. 31),
    ``sigma = e_z + Lambda e`` (Eq. 35), ``z_dyn = z_ref - Lambda e`` (Eq. 37),
    ``z_dyn' = z_ref' - Lambda e_z``; ``Lam`` the diagonal of Lambda."""
    out = np.empty((4, z.shape[0]))
    out[0] = z - z_ref
    out[1] = out[0] + Lam * e
    out[2] = z_ref - Lam * e
    out[3] = z_ref_dot - Lam * out[0]
    return out


@njit(cache=True)
def sliding_mode_torque(forces, sigma, Kd, K, boundary_layer):
    """Eq. 34 with ``B* = I``: ``forces - Kd sigma - K sgn(sigma)``, ``sgn`` replaced by
    ``sat(sigma / phi)`` for a boundary layer ``phi > 0``; ``K`` the diagonal."""
    if boundary_layer > 0:
        switch = np.minimum(np.maximum(sigma / boundary_layer, -1.0), 1.0)
    else:
        switch = np.sign(sigma)
    return forces - _mv(Kd, sigma) - K * switch


@njit(cache=True)
def sliding_mode_rows(Gbar, z, z_ref, z_ref_dot, e, Lam):
    """One pass before the inverse dynamics of Eq. 34: the rows of
    :func:`sliding_surface` ``(e_z, sigma, z_dyn, z_dyn')`` (4 x n_z) and, for
    ``w = z_dyn``, the polarization arguments ``(v + u, 2 Gbar' w, v - u, -2 Gbar' w, v)``
    (5 x n_q) with ``v = Gbar z``, ``u = Gbar w`` (:func:`polarization`)."""
    zrows = sliding_surface(z, z_ref, z_ref_dot, e, Lam)
    pol = polarization(Gbar, z, zrows[2])
    qrows = np.empty((5, pol.shape[1]))
    qrows[0] = pol[0]
    qrows[1] = pol[1]
    qrows[2] = pol[2]
    qrows[3] = -pol[1]
    qrows[4] = pol[3]
    return zrows, qrows


@njit(cache=True)
def sliding_mode_tau(Gbar, Q, zrows, qrows, id_plus, id_minus, D, damping, Kd, K,
                     boundary_layer):
    """One pass after the inverse dynamics: Eq. 34 with ``B* = I``,
    ``tau = Q* z_dyn' + C* z_dyn + D* + Gbar^T diag(d) v - Kd sigma - K sgn(sigma)``
    (:func:`reference_forces`, :func:`sliding_mode_torque`) from the rows of
    :func:`sliding_mode_rows` and the two inverse-dynamics results."""
    forces = reference_forces(Gbar, Q, zrows[3], id_plus, id_minus, D, damping, qrows[4])
    return sliding_mode_torque(forces, zrows[1], Kd, K, boundary_layer)
