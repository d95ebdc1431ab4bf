"""Paths with their Bishop (rotation-minimizing) frames, paper Sec. 3 (Eqs. 9-14).

Every path is a curve ``r(s)`` parametrized by arc length ``s`` on ``[0, length]`` with a
Bishop frame ``S(s) = [T N1 N2]``:

.. math::

    T = dr/ds, \\quad dT/ds = k_1 N_1 + k_2 N_2, \\quad dN_i/ds = -k_i T
    \\quad \\text{(Eqs. 9-11)}, \\qquad k_i = \\langle T', N_i \\rangle \\quad \\text{(Eq. 14)}.

Initial normal: ``N1(0)`` is the component of world +Z orthogonal to ``T(0)``,
normalized (world +X if ``T(0)`` is vertical), then rotated about ``T(0)`` by
``normal_angle``; ``N2 = T x N1``.

Beyond its ends a finite path continues along its end tangents: for ``s < 0`` the frame
is that of ``s = 0`` with ``r = r(0) + s T(0)`` (``k1 = k2 = 0``), and likewise past
``length``.  So :meth:`Path.project` always returns the foot of an orthogonal projection
(``d1 = 0``): a point beyond an end projects to ``s < 0`` or ``s > length``, and the
controller can steer the end-effector onto the path from there.

Line, arc and helix frames are closed forms.  Splines and user curves are reparametrized
by arc length (Gauss-Legendre quadrature and a quintic Hermite inverse, both scipy) and
their normals are parallel-transported with classical RK4 over a table; between table
nodes the frame is one RK4 step from the node to the left, so ``dN_i/ds = -k_i T`` holds
everywhere to the method's 4th order.

Modules: :mod:`.frame` (the frame, the base class and the projection),
:mod:`.closed_form` (line, arc, helix), :mod:`.sampled` (user curves and splines),
:mod:`.composite` (pieces joined end to end, and chains of pieces given by their sizes).
"""

from .closed_form import CircularArc, Helix, StraightLine
from .composite import Chain, CompositePath
from .frame import BishopFrame, Path
from .sampled import ParametricCurve, SplinePath

__all__ = [
    "BishopFrame",
    "Chain",
    "CircularArc",
    "CompositePath",
    "Helix",
    "ParametricCurve",
    "Path",
    "SplinePath",
    "StraightLine",
]
