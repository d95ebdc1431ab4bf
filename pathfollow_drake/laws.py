"""The control laws as pure functions (paper Secs. 4 and 6); the systems wire ports to them.

Notation as in the paper: ``d = S^T (p - r)`` (Eq. 15), ``xi = (s, d2, d3)`` (Eq. 23),
``m = 1 - k1 d2 - k2 d3`` the singularity margin of the orthogonal projection (Eq. 19-20),
``F`` (Eq. 24-25), ``L = F J*`` (Eq. 26).
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from .paths import BishopFrame
from .robot import solve_spd

__all__ = [
    "KinematicTerms",
    "as_gain_matrix",
    "kinematic_control",
    "kinematic_control_rate",
    "path_jacobian_rate",
    "path_coordinates",
    "projection_matrix",
    "s_rate",
    "sliding_mode_control",
    "smallest_singular_value",
]


def as_gain_matrix(value, n: int, name: str, diagonal: bool = False,
                   allow_zero: bool = False) -> np.ndarray:
    """A gain given as a number, n diagonal entries or an n x n matrix, checked symmetric
    positive definite (semi-definite with ``allow_zero``; diagonal if required)."""
    arr = np.asarray(value, dtype=float)
    if arr.ndim == 0:
        arr = np.full(n, float(arr))
    if arr.shape == (n,):
        arr = np.diag(arr)
    if arr.shape != (n, n):
        raise ValueError(f"{name} must be a number, {n} numbers or a {n}x{n} matrix, "
                         f"got shape {np.shape(value)}")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} must be finite")
    if diagonal and np.any(arr != np.diag(np.diag(arr))):
        raise ValueError(f"{name} must be diagonal")
    sym = 0.5 * (arr + arr.T)
    smallest = np.linalg.eigvalsh(sym).min()
    if not np.allclose(arr, sym) or smallest < 0 or (smallest == 0 and not allow_zero):
        kind = "non-negative" if allow_zero else "positive"
        raise ValueError(f"{name} must be symmetric with {kind} eigenvalues ({kind} gains)")
    return arr


def path_coordinates(frame: BishopFrame, p) -> tuple[np.ndarray, float]:
    """``d = S^T (p - r)`` (Eq. 15) and the margin ``1 - k1 d2 - k2 d3`` (Eq. 20)."""
    d = np.array([frame.T, frame.N1, frame.N2]) @ (np.asarray(p) - frame.r)
    return d, 1.0 - float(frame.k1) * float(d[1]) - float(frame.k2) * float(d[2])


def s_rate(frame: BishopFrame, margin: float, p_dot, d1: float = 0.0,
           gamma: float = 0.0) -> float:
    """``s' = -T^T p' / (k1 d2 + k2 d3 - 1)`` (Eq. 20), stabilised by ``gamma``.

    .. math:: \\dot s = (T^T \\dot p + \\gamma d_1) / (1 - k_1 d_2 - k_2 d_3)

    With ``gamma = 0`` this is Eq. 20.  With ``gamma > 0`` the constraint ``d1 = 0`` of
    the orthogonal projection (Eq. 16) attracts: its rate ``d1' = T^T p' - margin s'``
    (Eq. 17 with Eqs. 11a and 18) becomes ``d1' = -gamma d1``, so the integration error
    of ``s`` decays instead of accumulating.  This is a Baumgarte-type stabilisation of
    the constraint (J. Baumgarte, "Stabilization of constraints and integrals of motion
    in dynamical systems", Comput. Methods Appl. Mech. Eng. 1, 1972); on ``d1 = 0`` the
    rate is exactly Eq. 20, and ``s`` stays a continuous state.
    """
    return (float(frame.T @ p_dot) + gamma * d1) / margin


def projection_matrix(frame: BishopFrame, margin: float) -> np.ndarray:
    """``F = [-T^T / (k1 d2 + k2 d3 - 1); N1^T; N2^T]`` (Eq. 24-25), ``xi' = F p'``."""
    return np.array([frame.T / margin, frame.N1, frame.N2])


def smallest_singular_value(A) -> float:
    """Smallest singular value of ``L`` from the 3 x 3 ``A = L L^T`` (Sec. 4: L must keep
    full rank).

    The smallest eigenvalue of ``A`` in closed form (trigonometric solution of the
    characteristic cubic); LAPACK's ``eigvalsh`` when ``A`` is close to singular, where the
    closed form loses relative accuracy.
    """
    (a, b, c), (_, d, e), (_, _, f) = np.asarray(A, dtype=float).tolist()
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
        smallest = float(np.linalg.eigvalsh(A)[0])
    return math.sqrt(max(smallest, 0.0))


class KinematicTerms(NamedTuple):
    """Eq. 27 at one instant, with the intermediate terms its time derivative reuses."""

    z_ref: np.ndarray
    e_xi: np.ndarray
    L: np.ndarray
    F: np.ndarray
    J_star: np.ndarray
    A: np.ndarray  # L L^T
    y: np.ndarray  # (L L^T)^-1 w


def _solve_LLt(A, b) -> np.ndarray:
    try:
        return solve_spd(A, b)
    except ValueError:
        raise ValueError("L = F J* lost rank: L L^T is singular (Eq. 27)") from None


def kinematic_control(model, q, frame: BishopFrame, xi, margin, desired, Kk) -> KinematicTerms:
    """Kinematic controller, Eq. 27.

    .. math:: z_{ref} = L^T (L L^T)^{-1} (\\dot\\xi_d - K_k (\\xi - \\xi_d))

    ``desired`` stacks ``(xi_d, xi_d', xi_d'')`` (9 numbers).  ``L L^T`` is solved by
    Cholesky (3 x 3), no pseudo-inverse is formed.
    """
    desired = np.asarray(desired, dtype=float)
    Js = model.J_star(q)  # J* (Eq. 26)
    F = projection_matrix(frame, margin)
    L = F @ Js  # Eq. 26
    e_xi = np.asarray(xi) - desired[0:3]
    A = L @ L.T
    y = _solve_LLt(A, desired[3:6] - Kk @ e_xi)
    return KinematicTerms(L.T @ y, e_xi, L, F, Js, A, y)  # Eq. 27


def kinematic_control_rate(model, q, z, frame: BishopFrame, xi, d1, margin, desired, Kk,
                           terms: KinematicTerms, gamma: float = 0.0
                           ) -> tuple[np.ndarray, np.ndarray]:
    """Exact time derivative of ``z_ref`` (Eq. 27) along the motion ``q' = Gbar z``.

    ``z_ref' = L'^T y + L^T y'`` with ``y = (L L^T)^{-1} w``,
    ``y' = (L L^T)^{-1} (w' - L' z_ref - L L'^T y)``, ``L' = F' J* + F J*'``, ``s'`` from
    Eq. 20 (stabilised by ``gamma`` as in :func:`s_rate`, the path source's gain) and
    ``d'`` from Eq. 22.  Returns ``(z_ref_dot, xi_dot)``.
    """
    desired = np.asarray(desired, dtype=float)
    L, y = terms.L, terms.y
    L_dot, xi_dot = path_jacobian_rate(model, q, z, frame, xi, d1, margin, terms.F,
                                       terms.J_star, gamma)
    w_dot = desired[6:9] - Kk @ (xi_dot - desired[3:6])
    L_dot_T_y = L_dot.T @ y
    y_dot = _solve_LLt(terms.A, w_dot - L_dot @ terms.z_ref - L @ L_dot_T_y)
    return L_dot_T_y + L.T @ y_dot, xi_dot


def path_jacobian_rate(model, q, z, frame: BishopFrame, xi, d1, margin, F,
                       Js, gamma: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
    """``L' = F' J* + F J*'`` (Eq. 26) and ``xi'`` along ``q' = Gbar z`` (Eqs. 20, 22;
    ``s'`` stabilised by ``gamma`` as in :func:`s_rate`)."""
    k1, k2 = float(frame.k1), float(frame.k2)
    # (T, N1, N2) . p' in one product: the rows of F are T / margin, N1, N2
    s_dot, n1_dot, n2_dot = (F @ (Js @ z)).tolist()  # s' from Eq. 20
    if gamma:
        s_dot += gamma * d1 / margin  # the source's stabilising term (s_rate)
    d2, d3 = float(xi[1]), float(xi[2])
    d2_dot = n1_dot - k1 * s_dot * d1  # Eq. 22b (d1 = 0 up to integration error)
    d3_dot = n2_dot - k2 * s_dot * d1  # Eq. 22c
    xi_dot = np.array([s_dot, d2_dot, d3_dot])
    margin_dot = -(float(frame.dk1) * s_dot * d2 + k1 * d2_dot
                   + float(frame.dk2) * s_dot * d3 + k2 * d3_dot)
    # F' row by row in the basis (T/margin, N1, N2): T' = s' (k1 N1 + k2 N2) (Eq. 13),
    # N1' = -k1 s' T, N2' = -k2 s' T (Eq. 12)
    c = s_dot / margin
    F_dot = np.array([[-margin_dot / margin, k1 * c, k2 * c],
                      [-k1 * s_dot * margin, 0.0, 0.0],
                      [-k2 * s_dot * margin, 0.0, 0.0]]) @ F
    return F_dot @ Js + F @ model.J_star_dot(q, model.Gbar(q) @ z), xi_dot


def switching(sigma, boundary_layer: float) -> np.ndarray:
    """``sgn(sigma)`` (paper) or, with a boundary layer ``phi > 0``, ``sat(sigma / phi)``."""
    if boundary_layer > 0:
        return np.minimum(np.maximum(sigma / boundary_layer, -1.0), 1.0)
    return np.sign(sigma)


def sliding_mode_control(nominal, q, z, z_ref, z_ref_dot, e, Kd, K, Lam,
                         boundary_layer: float = 0.0):
    """Sliding-mode dynamic controller, Eqs. 31-37 and 34 (with ``C^gamma = 0``).

    .. math::

        e_z = z - z_{ref}, \\quad \\sigma = e_z + \\Lambda e, \\quad
        z_{dyn} = z_{ref} - \\Lambda e, \\quad \\dot z_{dyn} = \\dot z_{ref} - \\Lambda e_z,

        \\tau = B^{*-1} (\\hat Q^* \\dot z_{dyn} + \\hat C^*(q, \\dot q) z_{dyn} + \\hat D^*
                 - K_d \\sigma - K \\operatorname{sgn}(\\sigma))

    ``nominal`` is the controller's model (hat quantities); ``Kd`` a matrix, ``K`` and
    ``Lam`` diagonal gains, as matrices or as their diagonals.  Returns
    ``(tau, sigma, e_z)``; ``e' = e_z`` (Eq. 36b).
    """
    if np.ndim(K) == 2:
        K = np.diag(K)
    if np.ndim(Lam) == 2:
        Lam = np.diag(Lam)
    e_z = z - z_ref  # Eq. 31
    sigma = e_z + Lam * e  # Eq. 35
    z_dyn = z_ref - Lam * e  # Eq. 37
    z_dyn_dot = z_ref_dot - Lam * e_z
    rhs = (nominal.reference_forces(q, z, z_dyn, z_dyn_dot)
           - Kd @ sigma - K * switching(sigma, boundary_layer))
    # Eq. 34; B* = I for a differential drive with motors between platform and wheels
    # (G^T B_m = I, see MobileManipulatorModel.B_star), so B*^-1 is not formed
    return rhs, sigma, e_z
