"""The control laws' Python layer (paper Sec. 6): gains as matrices and the sliding-mode
law as the controller calls it.

The numerics are the compiled kernels of :mod:`.kernels`: the path coordinates and the
rate of ``s`` (Eqs. 15, 20), ``F`` (Eq. 24-25), Eq. 27 and its extensions with the exact
rate (:func:`~pathfollow_drake.kernels.kinematic_plan`, which the planner calls), the
sliding surface and the torque of Eq. 34.
"""

from __future__ import annotations

import numpy as np

from . import kernels

__all__ = ["PAPER_K", "PAPER_KD", "PAPER_KK", "PAPER_LAMBDA", "as_gain_matrix",
           "sliding_mode_law"]

#: The paper's gains (Sec. 7), each times the identity: ``Kk`` of Eq. 27, ``Kd``, ``K``
#: and ``Lambda`` of Eq. 34.  The defaults of the systems, of ``ControllerGains`` and of
#: a scenario's ``gains:``.
PAPER_KK, PAPER_KD, PAPER_K, PAPER_LAMBDA = 100.0, 200.0, 10.0, 0.1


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


def sliding_mode_law(nominal, q, z, z_ref, z_ref_dot, e, Kd, K, Lam, boundary_layer):
    """Sliding-mode dynamic controller, Eqs. 31-37 and 34 (with ``C^gamma = 0``).

    .. math::

        e_z = z - z_{ref}, \\quad \\sigma = e_z + \\Lambda e, \\quad
        z_{dyn} = z_{ref} - \\Lambda e, \\quad \\dot z_{dyn} = \\dot z_{ref} - \\Lambda e_z,

        \\tau = B^{*-1} (\\hat Q^* \\dot z_{dyn} + \\hat C^*(q, \\dot q) z_{dyn} + \\hat D^*
                 - K_d \\sigma - K \\operatorname{sgn}(\\sigma))

    ``nominal`` is the controller's model (hat quantities); the arguments float64
    contiguous arrays, ``Kd`` a matrix, ``K`` and ``Lam`` the diagonals of the diagonal
    gains, ``boundary_layer`` a float (0: ``sgn``, ``phi > 0``: ``sat(sigma / phi)``).
    Returns ``(tau, sigma, e_z)``; ``e' = e_z`` (Eq. 36b).  The controller's
    per-evaluation call: one compiled pass before the two inverse-dynamics calls
    (:func:`~pathfollow_drake.kernels.sliding_mode_rows`), one after
    (:func:`~pathfollow_drake.kernels.sliding_mode_tau`).
    """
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
