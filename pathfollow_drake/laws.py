"""The control laws as pure functions (paper Secs. 4 and 6); the systems wire ports to them.

Notation as in the paper: ``d = S^T (p - r)`` (Eq. 15), ``xi = (s, d2, d3)`` (Eq. 23),
``m = 1 - k1 d2 - k2 d3`` the singularity margin of the orthogonal projection (Eq. 19-20),
``F`` (Eq. 24-25), ``L = F J*`` (Eq. 26).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from . import kernels
from .paths import BishopFrame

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
    "sliding_mode_law",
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
    out = kernels.path_coordinates(_frame_vector(frame), _vec(p))
    return out[:3], float(out[3])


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
    return float(kernels.s_rate(_frame_vector(frame), _vec(p_dot), float(d1), float(margin),
                                float(gamma)))


def projection_matrix(frame: BishopFrame, margin: float) -> np.ndarray:
    """``F = [-T^T / (k1 d2 + k2 d3 - 1); N1^T; N2^T]`` (Eq. 24-25), ``xi' = F p'``."""
    return np.array([frame.T / margin, frame.N1, frame.N2])


def smallest_singular_value(A) -> float:
    """Smallest singular value of ``L`` from the 3 x 3 ``A = L L^T`` (Sec. 4: L must keep
    full rank).

    The smallest eigenvalue of ``A`` in closed form (trigonometric solution of the
    characteristic cubic); LAPACK's ``eigvalsh`` when ``A`` is close to singular, where the
    closed form loses relative accuracy (:func:`~pathfollow_drake.kernels.smallest_singular_value`).
    """
    return float(kernels.smallest_singular_value(np.ascontiguousarray(A, dtype=float)))


class KinematicTerms(NamedTuple):
    """Eq. 27 at one instant, with the intermediate terms its time derivative reuses."""

    z_ref: np.ndarray
    e_xi: np.ndarray
    L: np.ndarray
    F: np.ndarray
    J_star: np.ndarray
    A: np.ndarray  # L L^T
    y: np.ndarray  # (L L^T)^-1 w


_LOST_RANK = "L = F J* lost rank: L L^T is singular (Eq. 27)"


def _frame_vector(frame: BishopFrame) -> np.ndarray:
    return np.concatenate([frame.r, frame.T, frame.N1, frame.N2,
                           [frame.k1, frame.k2, frame.dk1, frame.dk2]])


def _vec(x) -> np.ndarray:
    return np.ascontiguousarray(x, dtype=float)


def kinematic_control(model, q, frame: BishopFrame, xi, margin, desired, Kk) -> KinematicTerms:
    """Kinematic controller, Eq. 27.

    .. math:: z_{ref} = L^T (L L^T)^{-1} (\\dot\\xi_d - K_k (\\xi - \\xi_d))

    ``desired`` stacks ``(xi_d, xi_d', xi_d'')`` (9 numbers).  ``L L^T`` is solved by
    Cholesky (3 x 3), no pseudo-inverse is formed
    (:func:`~pathfollow_drake.kernels.kinematic_terms`).
    """
    Js = model.J_star(q)  # J* (Eq. 26)
    z_ref, e_xi, L, F, A, y, ok = kernels.kinematic_terms(
        Js, _frame_vector(frame), _vec(xi), float(margin), _vec(desired), _vec(Kk))
    if not ok:
        raise ValueError(_LOST_RANK)
    return KinematicTerms(z_ref, e_xi, L, F, Js, A, y)  # Eq. 27


def kinematic_control_rate(model, q, z, frame: BishopFrame, xi, d1, margin, desired, Kk,
                           terms: KinematicTerms, gamma: float = 0.0
                           ) -> tuple[np.ndarray, np.ndarray]:
    """Exact time derivative of ``z_ref`` (Eq. 27) along the motion ``q' = Gbar z``.

    ``z_ref' = L'^T y + L^T y'`` with ``y = (L L^T)^{-1} w``,
    ``y' = (L L^T)^{-1} (w' - L' z_ref - L L'^T y)``, ``L' = F' J* + F J*'``, ``s'`` from
    Eq. 20 (stabilised by ``gamma`` as in :func:`s_rate`, the path source's gain) and
    ``d'`` from Eq. 22.  Returns ``(z_ref_dot, xi_dot)``.
    """
    L_dot, xi_dot = path_jacobian_rate(model, q, z, frame, xi, d1, margin, terms.F,
                                       terms.J_star, gamma)
    z_ref_dot, ok = kernels.kinematic_rate(terms.L, terms.A, terms.y, terms.z_ref, L_dot,
                                           xi_dot, _vec(desired), _vec(Kk))
    if not ok:
        raise ValueError(_LOST_RANK)
    return z_ref_dot, xi_dot


def path_jacobian_rate(model, q, z, frame: BishopFrame, xi, d1, margin, F,
                       Js, gamma: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
    """``L' = F' J* + F J*'`` (Eq. 26) and ``xi'`` along ``q' = Gbar z`` (Eqs. 20, 22;
    ``s'`` stabilised by ``gamma`` as in :func:`s_rate`;
    :func:`~pathfollow_drake.kernels.path_jacobian_rate`)."""
    _, Jw, Jv, Gb = model.kinematics(q)
    return kernels.path_jacobian_rate(Jw, Jv, Gb, _frame_vector(frame), _vec(xi), float(d1),
                                      float(margin), _vec(F), _vec(Js), _vec(z), float(gamma))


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
    return sliding_mode_law(nominal, _vec(q), _vec(z), _vec(z_ref), _vec(z_ref_dot), _vec(e),
                            _vec(Kd), _vec(K), _vec(Lam), float(boundary_layer))


def sliding_mode_law(nominal, q, z, z_ref, z_ref_dot, e, Kd, K, Lam, boundary_layer):
    """:func:`sliding_mode_control` for arguments already in the kernels' form: float64
    contiguous arrays, ``K`` and ``Lam`` as their diagonals, ``boundary_layer`` a float
    (the controller's per-evaluation call)."""
    Gb, Q, D, damping = nominal.reference_terms(q)
    # rows e_z (Eq. 31), sigma (Eq. 35), z_dyn (Eq. 37), z_dyn'; and the arguments of the
    # two inverse-dynamics calls that give C* z_dyn by polarization
    zrows, qrows = kernels.sliding_mode_rows(Gb, z, z_ref, z_ref_dot, e, Lam)
    id_plus, id_minus = nominal.polarized_inverse_dynamics(q, qrows)
    # Eq. 34; B* = I for a differential drive with motors between platform and wheels
    # (G^T B_m = I, see MobileManipulatorModel.B_star), so B*^-1 is not formed
    tau = kernels.sliding_mode_tau(Gb, Q, zrows, qrows, id_plus, id_minus, D, damping, Kd, K,
                                   boundary_layer)
    return tau, zrows[1], zrows[0]
