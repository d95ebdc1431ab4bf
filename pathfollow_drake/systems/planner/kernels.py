"""Compiled kernels of the kinematic planner: ``F`` (Eq. 24-25), Eq. 27 with its
extensions (weights, a null-space term, rate bounds from the limits, saturation in the
null space, progress scaling) and its exact time derivative in one kernel
(:func:`kinematic_plan`; ``W = I``, ``z0 = 0``, ``kappa = 1`` is the paper's case), the
smallest singular value of ``L``, and the layouts of the plan's tables and output
(``LIMIT_*``, ``OPTION_*``, ``PLAN_*``).
"""

import math

import numpy as np
from numba import njit

from ...common.numerics import (
    _dot,
    _mm,
    _mmt,
    _mtv,
    _mv,
    cholesky,
    cholesky_solve,
    smallest_singular_value,
)
from ...paths.kernels import s_rate
from ...robot.kernels import angular_jacobian_dot, j_star_dot
from .orientation_kernels import (
    ORIENT_GAIN,
    ORIENT_PATH,
    bishop_angular_velocity,
    bishop_angular_velocity_rate,
    orientation_error,
    orientation_rate,
    orientation_rows,
)

__all__ = [
    "joint_limit_push",
    "kinematic_plan",
    "path_jacobian_rate",
    "progress_bound",
    "projection_matrix",
    "rate_bounds",
    "saturate_in_null_space",
    "stop_bound",
    "unlimited_table",
    "weighted_solution",
    "weighted_solution_rate",
]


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
