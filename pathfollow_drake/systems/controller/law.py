"""The sliding-mode law (paper Sec. 6, Eqs. 31-37 and 34) as the controller calls it: the
compiled kernels of :mod:`.kernels` around the nominal model's inverse-dynamics calls.
"""

from __future__ import annotations

from . import kernels

__all__ = ["sliding_mode_law"]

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
    (:func:`~pathfollow_drake.systems.controller.kernels.sliding_mode_rows`), one after
    (:func:`~pathfollow_drake.systems.controller.kernels.sliding_mode_tau`).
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
