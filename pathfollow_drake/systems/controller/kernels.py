"""Compiled kernels of the sliding-mode controller: the sliding surface and the torque of
Eq. 34, one pass before the inverse-dynamics calls of the law and one after
(:func:`~pathfollow_drake.systems.controller.law.sliding_mode_law`).
"""

import numpy as np
from numba import njit

from ...common.numerics import _mv
from ...robot.kernels import polarization, reference_forces

__all__ = [
    "sliding_mode_rows",
    "sliding_mode_tau",
    "sliding_mode_torque",
    "sliding_surface",
]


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
