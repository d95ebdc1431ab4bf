"""The control laws as pure functions (paper Secs. 4 and 6); the systems wire ports to them.

Notation as in the paper: ``d = S^T (p - r)`` (Eq. 15), ``xi = (s, d2, d3)`` (Eq. 23),
``m = 1 - k1 d2 - k2 d3`` the singularity margin of the orthogonal projection (Eq. 19-20),
``F`` (Eq. 24-25), ``L = F J*`` (Eq. 26).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from .paths import BishopFrame

__all__ = [
    "KinematicTerms",
    "as_gain_matrix",
    "kinematic_control",
    "kinematic_control_rate",
    "path_coordinates",
    "projection_matrix",
    "s_rate",
    "sliding_mode_control",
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
    diff = np.asarray(p) - frame.r
    d = np.array([frame.T @ diff, frame.N1 @ diff, frame.N2 @ diff])
    return d, 1.0 - frame.k1 * d[1] - frame.k2 * d[2]


def s_rate(frame: BishopFrame, margin: float, p_dot) -> float:
    """``s' = -T^T p' / (k1 d2 + k2 d3 - 1)`` (Eq. 20)."""
    return float(frame.T @ p_dot) / margin


def projection_matrix(frame: BishopFrame, margin: float) -> np.ndarray:
    """``F = [-T^T / (k1 d2 + k2 d3 - 1); N1^T; N2^T]`` (Eq. 24-25), ``xi' = F p'``."""
    return np.vstack([frame.T / margin, frame.N1, frame.N2])


class KinematicTerms(NamedTuple):
    """Eq. 27 at one instant, with the intermediate terms its time derivative reuses."""

    z_ref: np.ndarray
    e_xi: np.ndarray
    sigma_min_L: float
    L: np.ndarray
    F: np.ndarray
    J_star: np.ndarray
    Gbar: np.ndarray
    A: np.ndarray  # L L^T
    y: np.ndarray  # (L L^T)^-1 w


def kinematic_control(model, q, frame: BishopFrame, xi, margin, desired, Kk) -> KinematicTerms:
    """Kinematic controller, Eq. 27.

    .. math:: z_{ref} = L^T (L L^T)^{-1} (\\dot\\xi_d - K_k (\\xi - \\xi_d))

    ``desired`` stacks ``(xi_d, xi_d', xi_d'')`` (9 numbers).
    """
    desired = np.asarray(desired, dtype=float)
    Gb = model.Gbar(q)
    Js = model.ee_jacobian(q) @ Gb  # J* (Eq. 26)
    F = projection_matrix(frame, margin)
    L = F @ Js  # Eq. 26
    e_xi = np.asarray(xi) - desired[0:3]
    w = desired[3:6] - Kk @ e_xi
    A = L @ L.T
    y = np.linalg.solve(A, w)
    sigma_min = float(np.sqrt(max(np.linalg.eigvalsh(A)[0], 0.0)))
    return KinematicTerms(L.T @ y, e_xi, sigma_min, L, F, Js, Gb, A, y)  # Eq. 27


def kinematic_control_rate(model, q, z, frame: BishopFrame, xi, d1, margin, desired, Kk,
                           terms: KinematicTerms) -> tuple[np.ndarray, np.ndarray]:
    """Exact time derivative of ``z_ref`` (Eq. 27) along the motion ``q' = Gbar z``.

    ``z_ref' = L'^T y + L^T y'`` with ``y = (L L^T)^{-1} w``,
    ``y' = (L L^T)^{-1} (w' - (L' L^T + L L'^T) y)``, ``L' = F' J* + F J*'``, ``s'`` from
    Eq. 20 and ``d'`` from Eq. 22.  Returns ``(z_ref_dot, xi_dot)``.
    """
    desired = np.asarray(desired, dtype=float)
    xi_d_dot, xi_d_ddot = desired[3:6], desired[6:9]
    L, F, Js, y = terms.L, terms.F, terms.J_star, terms.y
    p_dot = Js @ z
    s_dot = s_rate(frame, margin, p_dot)  # Eq. 20
    T, N1, N2, k1, k2 = frame.T, frame.N1, frame.N2, frame.k1, frame.k2
    d2, d3 = xi[1], xi[2]
    d2_dot = N1 @ p_dot - k1 * s_dot * d1  # Eq. 22b (d1 = 0 up to integration error)
    d3_dot = N2 @ p_dot - k2 * s_dot * d1  # Eq. 22c
    xi_dot = np.array([s_dot, d2_dot, d3_dot])
    T_dot = s_dot * (k1 * N1 + k2 * N2)  # Eq. 13
    margin_dot = -(frame.dk1 * s_dot * d2 + k1 * d2_dot + frame.dk2 * s_dot * d3 + k2 * d3_dot)
    F_dot = np.vstack([T_dot / margin - T * margin_dot / margin**2,
                       -k1 * s_dot * T, -k2 * s_dot * T])
    L_dot = F_dot @ Js + F @ model.J_star_dot(q, terms.Gbar @ z)
    w_dot = xi_d_ddot - Kk @ (xi_dot - xi_d_dot)
    A_dot = L_dot @ L.T + L @ L_dot.T
    y_dot = np.linalg.solve(terms.A, w_dot - A_dot @ y)
    return L_dot.T @ y + L.T @ y_dot, xi_dot


def switching(sigma, boundary_layer: float) -> np.ndarray:
    """``sgn(sigma)`` (paper) or, with a boundary layer ``phi > 0``, ``sat(sigma / phi)``."""
    if boundary_layer > 0:
        return np.clip(sigma / boundary_layer, -1.0, 1.0)
    return np.sign(sigma)


def sliding_mode_control(nominal, q, z, z_ref, z_ref_dot, e, Kd, K, Lam,
                         boundary_layer: float = 0.0):
    """Sliding-mode dynamic controller, Eqs. 31-37 and 34 (with ``C^gamma = 0``).

    .. math::

        e_z = z - z_{ref}, \\quad \\sigma = e_z + \\Lambda e, \\quad
        z_{dyn} = z_{ref} - \\Lambda e, \\quad \\dot z_{dyn} = \\dot z_{ref} - \\Lambda e_z,

        \\tau = B^{*-1} (\\hat Q^* \\dot z_{dyn} + \\hat C^*(q, \\dot q) z_{dyn} + \\hat D^*
                 - K_d \\sigma - K \\operatorname{sgn}(\\sigma))

    ``nominal`` is the controller's model (hat quantities).  Returns ``(tau, sigma, e_z)``;
    ``e' = e_z`` (Eq. 36b).
    """
    e_z = z - z_ref  # Eq. 31
    sigma = e_z + Lam @ e  # Eq. 35
    z_dyn = z_ref - Lam @ e  # Eq. 37
    z_dyn_dot = z_ref_dot - Lam @ e_z
    qdot = nominal.Gbar(q) @ z
    rhs = (nominal.Q_star(q) @ z_dyn_dot + nominal.C_star_times(q, qdot, z_dyn)
           + nominal.D_star(q) - Kd @ sigma - K @ switching(sigma, boundary_layer))
    # Eq. 34; B* = I for a differential drive with motors between platform and wheels
    # (G^T B_m = I, see MobileManipulatorModel.B_star), so B*^-1 is not formed
    return rhs, sigma, e_z
