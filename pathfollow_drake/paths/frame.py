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
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from scipy.interpolate import BPoly, CubicSpline
from scipy.optimize import brentq

__all__ = [
    "BishopFrame",
    "CircularArc",
    "CompositePath",
    "Helix",
    "ParametricCurve",
    "Path",
    "SplinePath",
    "StraightLine",
]

_UNIQUE_TOL = 1e-9  # relative distance within which two closest points are "the same"


class BishopFrame(NamedTuple):
    """Bishop frame at one ``s`` (vectors of 3) or at many (arrays of shape (n, 3)).

    ``dk1, dk2`` are the arc-length derivatives of the normal development,
    ``dk_i/ds = <d2T/ds2, N_i>`` (the controller's exact ``z_ref'`` needs them).
    """

    r: np.ndarray
    T: np.ndarray
    N1: np.ndarray
    N2: np.ndarray
    k1: float | np.ndarray
    k2: float | np.ndarray
    dk1: float | np.ndarray = 0.0
    dk2: float | np.ndarray = 0.0

    @property
    def S(self) -> np.ndarray:
        """Rotation matrix ``[T N1 N2]`` (columns), shape (3, 3) or (n, 3, 3)."""
        return np.stack([self.T, self.N1, self.N2], axis=-1)


def _vector(value, name, size=3) -> np.ndarray:
    arr = np.asarray(value, dtype=float)
    if arr.shape != (size,):
        raise ValueError(f"{name} must be {size} numbers, got shape {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} must be finite, got {arr.tolist()}")
    return arr


def _scalar(value, name, positive=False, allow_inf=False) -> float:
    try:
        x = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a number, got {value!r}") from None
    if np.isnan(x) or (np.isinf(x) and not allow_inf):
        raise ValueError(f"{name} must be finite, got {x}")
    if positive and not x > 0:
        raise ValueError(f"{name} must be positive, got {x}")
    return x


def _unit(v, name) -> np.ndarray:
    v = _vector(v, name)
    n = np.linalg.norm(v)
    if n < 1e-12:
        raise ValueError(f"{name} must be non-zero")
    return v / n


def _default_normal(T0) -> np.ndarray:
    """Component of world +Z orthogonal to T0, normalized; world +X if T0 is vertical."""
    for a in (np.array([0.0, 0.0, 1.0]), np.array([1.0, 0.0, 0.0])):
        n = a - (a @ T0) * T0
        norm = np.linalg.norm(n)
        if norm > 1e-9:
            return n / norm
    raise AssertionError("unreachable")


def _plane_basis(n) -> tuple[np.ndarray, np.ndarray]:
    """Orthonormal e1, e2 with e1 x e2 = n; e1 is world +X projected on the plane (or +Y)."""
    for a in (np.array([1.0, 0.0, 0.0]), np.array([0.0, 1.0, 0.0])):
        e1 = a - (a @ n) * n
        if np.linalg.norm(e1) > 1e-6:
            e1 /= np.linalg.norm(e1)
            return e1, np.cross(n, e1)
    raise AssertionError("unreachable")


def _rows(a, b) -> np.ndarray:
    """Row-wise dot product of (n, 3) arrays."""
    return np.einsum("ij,ij->i", a, b)


def _rotate(c, sn, a, b):
    """(c a + s b, -s a + c b): a normal pair (or (k1, k2)) turned about T by the angle
    whose cosine and sine are c, s."""
    return c * a + sn * b, -sn * a + c * b


def _rk4_transport(h, T0, Tp0, Tm, Tpm, T1, Tp1) -> np.ndarray:
    """The classical RK4 step of N' = K N, K = -T T'^T (Eq. 11b-c), as 3x3 matrices.

    The ODE is linear, so a step of size ``h`` (shape (n,)) from s to s + h is
    ``N(s + h) = A N(s)``; ``A`` also projects back onto the normal plane of ``T1``.
    Arguments are (n, 3) rows at s, s + h/2 and s + h.
    """
    h = h[:, None, None]
    eye = np.eye(3)
    K0 = -np.einsum("ni,nj->nij", T0, Tp0)
    Km = -np.einsum("ni,nj->nij", Tm, Tpm)
    K1 = -np.einsum("ni,nj->nij", T1, Tp1)
    B2 = Km @ (eye + 0.5 * h * K0)
    B3 = Km @ (eye + 0.5 * h * B2)
    B4 = K1 @ (eye + h * B3)
    A = eye + h / 6.0 * (K0 + 2 * B2 + 2 * B3 + B4)
    return (eye - np.einsum("ni,nj->nij", T1, T1)) @ A


def _quintic_hermite(x, y, dy, ddy) -> BPoly:
    """Piecewise quintic matching y, y', y'' at the nodes x, as a scipy BPoly
    (the Bernstein control points of a quintic Hermite segment, all intervals at once;
    the same polynomial as ``BPoly.from_derivatives``, without its per-interval loop)."""
    h = np.diff(x)
    c = np.empty((6, len(h)))
    c[0] = y[:-1]
    c[1] = y[:-1] + h * dy[:-1] / 5
    c[2] = y[:-1] + 2 * h * dy[:-1] / 5 + h**2 * ddy[:-1] / 20
    c[3] = y[1:] - 2 * h * dy[1:] / 5 + h**2 * ddy[1:] / 20
    c[4] = y[1:] - h * dy[1:] / 5
    c[5] = y[1:]
    return BPoly(c, x)


class Path:
    """Base class: a C2 curve parametrized by arc length, with its Bishop frame.

    Subclasses implement ``_raw(s)`` for ``s`` in ``[0, length]`` (arrays of shape (n,))
    returning ``r, T, U1, U2, Tp``: positions, unit tangents, *some* parallel-transported
    normals and ``dT/ds``.  The base class rotates ``U1, U2`` by a constant angle so that
    ``N1(0)`` follows the initial-normal rule, extends the path past its ends and
    implements the projection.
    """

    length: float = np.inf

    def _init_frame(self, normal_angle: float):
        angle = _scalar(normal_angle, "normal_angle")
        _, T0, U1, U2, _ = self._raw(np.zeros(1))
        N1 = _default_normal(T0[0])
        beta = np.arctan2(N1 @ U2[0], N1 @ U1[0]) + angle
        self._cos_beta, self._sin_beta = np.cos(beta), np.sin(beta)
        self.normal_angle = angle

    # ---------------------------------------------------------------- evaluation
    def _raw(self, s):  # pragma: no cover - abstract
        raise NotImplementedError

    def _eval(self, s: np.ndarray):
        """r, T, N1, N2, Tp at arc lengths s (shape (n,)), with the end extensions."""
        L = self.length
        inside = np.clip(s, 0.0, L)
        r, T, U1, U2, Tp = self._raw(inside)
        N1, N2 = _rotate(self._cos_beta, self._sin_beta, U1, U2)
        outside = s != inside
        if np.any(outside):
            r = r + (s - inside)[:, None] * T
            Tp = np.where(outside[:, None], 0.0, Tp)
        return r, T, N1, N2, Tp

    def frame(self, s) -> BishopFrame:
        """Bishop frame at arc length ``s`` (a number or an array)."""
        s_arr = np.asarray(s, dtype=float)
        scalar = s_arr.ndim == 0
        if scalar and 0.0 <= s_arr <= self.length:
            fast = self._frame_at(float(s_arr))
            if fast is not None:
                return fast
        s_flat = np.atleast_1d(s_arr).ravel()
        if not np.all(np.isfinite(s_flat)):
            raise ValueError("s must be finite")
        r, T, N1, N2, Tp = self._eval(s_flat)
        k1, k2 = _rows(Tp, N1), _rows(Tp, N2)  # Eq. 14
        inside = (s_flat >= 0.0) & (s_flat <= self.length)
        Tpp = np.zeros_like(T)
        if np.any(inside):
            Tpp[inside] = self._Tpp(s_flat[inside])
        dk1, dk2 = _rows(Tpp, N1), _rows(Tpp, N2)  # dk_i/ds = <T'', N_i>, as <T', N_i'> = 0
        if scalar:
            return BishopFrame(r[0], T[0], N1[0], N2[0], float(k1[0]), float(k2[0]),
                               float(dk1[0]), float(dk2[0]))
        return BishopFrame(r, T, N1, N2, k1, k2, dk1, dk2)

    def _Tpp(self, s) -> np.ndarray:
        """d2T/ds2 at s in [0, length] (shape (n, 3))."""
        return np.zeros((len(s), 3))

    def _frame_at(self, s: float) -> BishopFrame | None:
        """Optional fast path for one s in [0, length] (the controller's case)."""
        return None

    def _rotated(self, r, T, U1, U2, Tp, Tpp) -> BishopFrame:
        """A BishopFrame from the subclass's normals U1, U2 (single s, 3-vectors)."""
        N1, N2 = _rotate(self._cos_beta, self._sin_beta, U1, U2)
        return BishopFrame(r, T, N1, N2, float(Tp @ N1), float(Tp @ N2), float(Tpp @ N1),
                           float(Tpp @ N2))

    def position(self, s) -> np.ndarray:
        """r(s)."""
        return self.frame(s).r

    @property
    def is_finite(self) -> bool:
        return bool(np.isfinite(self.length))

    @property
    def curvature_jumps(self) -> list:
        """Arc lengths and sizes of curvature discontinuities (none for a single piece)."""
        return []

    # ---------------------------------------------------------------- projection
    def _samples(self) -> np.ndarray:
        """Arc lengths on [0, length] fine enough to bracket every local minimum of the
        distance to a point (spacing well below the smallest radius of curvature)."""
        kmax = self._max_curvature()
        h = min(self.length / 64.0, 0.2 / kmax if kmax > 0 else np.inf)
        n = int(np.ceil(self.length / h)) if np.isfinite(h) else 64
        return np.linspace(0.0, self.length, min(max(n, 64), 200_000) + 1)

    def _max_curvature(self) -> float:
        raise NotImplementedError

    def _refine(self, p, a, b):
        """Closest point to p on [a, b] (extended path): root of g(s) = <T, p - r>.

        Newton's method (g' = -(1 - k1 d2 - k2 d3), Eq. 19-20) from the bracket's middle,
        safeguarded by Brent's method when a step leaves the bracket."""

        def g_and_margin(s):
            r, T, N1, N2, Tp = self._eval(np.array([s]))
            d = p - r[0]
            return float(T[0] @ d), 1.0 - float(Tp[0] @ d)

        s = 0.5 * (a + b)
        for _ in range(30):
            g, m = g_and_margin(s)
            if m <= 1e-12:
                break
            step = g / m
            s_new = s + step
            if not a <= s_new <= b:
                break
            s = s_new
            if abs(step) <= 1e-14 * max(1.0, abs(s)):
                return s, self._dist(p, s)
        ga, gb = g_and_margin(a)[0], g_and_margin(b)[0]
        if ga > 0 >= gb:
            s = brentq(lambda x: g_and_margin(x)[0], a, b, xtol=1e-14,
                       rtol=4 * np.finfo(float).eps, maxiter=200)
        else:  # monotone distance on the bracket: the better end
            s = a if self._dist(p, a) <= self._dist(p, b) else b
        return s, self._dist(p, s)

    def _dist(self, p, s) -> float:
        r, *_ = self._eval(np.array([float(s)]))
        return float(np.linalg.norm(p - r[0]))

    def project(self, p, s_hint=None, window=0.25) -> float:
        """Arc length of the point of the path closest to ``p`` (Eq. 15-16).

        Without ``s_hint`` the search is global (dense sampling, then root-finding of
        ``<T, p - r> = 0`` in every bracket that may hold the minimum); two equally close
        points raise ``ValueError``.  With ``s_hint`` the search is local, within
        ``window`` of arc length around the hint, so tracking never jumps to another
        branch of a path that comes close to itself.  Points beyond an end project onto
        the end's tangent extension (``s < 0`` or ``s > length``).  A point at a centre
        of curvature of its closest point (``1 - k1 d2 - k2 d3 = 0``) raises ``ValueError``.
        """
        p = _vector(p, "p")
        if s_hint is None:
            s = self._project_global(p)
        else:
            hint = _scalar(s_hint, "s_hint")
            w = _scalar(window, "window", positive=True)
            s = self._project_local(p, hint, w)
        f = self.frame(s)
        d = p - f.r
        margin = 1.0 - f.k1 * (f.N1 @ d) - f.k2 * (f.N2 @ d)
        if margin < 1e-9:
            raise ValueError(
                f"point {p.tolist()} lies at the centre of curvature of the path at s={s:.6g}"
                " (singular projection)"
            )
        return float(s)

    def _extension_candidates(self, p):
        out = []
        r0, T0, *_ = self._eval(np.array([0.0]))
        s0 = float(T0[0] @ (p - r0[0]))
        if s0 < 0:
            out.append(s0)
        if self.is_finite:
            rL, TL, *_ = self._eval(np.array([self.length]))
            sL = float(TL[0] @ (p - rL[0]))
            if sL > 0:
                out.append(self.length + sL)
        return out

    def _candidates(self, p, grid):
        """Refined local minima of |p - r(s)| over the sampled grid."""
        r, *_ = self._eval(grid)
        dist = np.linalg.norm(r - p, axis=1)
        h = np.max(np.diff(grid)) if len(grid) > 1 else 0.0
        kmax = self._max_curvature()
        dmin = dist.min()
        # a bracket can hold the global minimum only if its sample is within this bound
        bound = h + h * h * kmax + 1e-12
        n = len(grid)
        left = np.r_[np.inf, dist[:-1]]
        right = np.r_[dist[1:], np.inf]
        is_min = (dist <= left) & (dist <= right) & (dist <= dmin + bound)
        idx = np.flatnonzero(is_min)
        runs = np.split(idx, np.flatnonzero(np.diff(idx) > 1) + 1) if len(idx) else []
        for run in runs:
            if len(run) > 2 and np.ptp(dist[run]) <= _UNIQUE_TOL * max(1.0, dmin):
                raise ValueError(
                    f"closest point of {p.tolist()} on the path is not unique"
                    f" (equidistant points around s={grid[run[len(run) // 2]]:.6g})"
                )
        found = []
        for run in runs:
            i = int(run[len(run) // 2])
            a, b = grid[max(i - 1, 0)], grid[min(i + 1, n - 1)]
            found.append(self._refine(p, a, b))
        return found

    def _project_global(self, p) -> float:
        found = self._candidates(p, self._samples())
        found += [(s, self._dist(p, s)) for s in self._extension_candidates(p)]
        found.sort(key=lambda item: item[1])
        s_best, d_best = found[0]
        h = np.max(np.diff(self._samples()))
        for s, d in found[1:]:
            if d - d_best <= _UNIQUE_TOL * max(1.0, d_best) and abs(s - s_best) > 2 * h:
                raise ValueError(
                    f"closest point of {p.tolist()} on the path is not unique"
                    f" (s={s_best:.6g} and s={s:.6g} are equally close)"
                )
        return s_best

    def _local_grid(self, lo, hi) -> np.ndarray:
        """Samples of [lo, hi] dense enough to bracket the local minima of the distance."""
        kmax = self._max_curvature()
        h = min((hi - lo) / 16.0, 0.2 / kmax if kmax > 0 else np.inf)
        return np.linspace(lo, hi, int(np.ceil((hi - lo) / h)) + 1)

    def _project_local(self, p, hint, window) -> float:
        grid = self._local_grid(hint - window, hint + window)
        r, *_ = self._eval(grid)
        dist = np.linalg.norm(r - p, axis=1)
        i = int(np.argmin(dist))
        a, b = grid[max(i - 1, 0)], grid[min(i + 1, len(grid) - 1)]
        return self._refine(p, a, b)[0]


class StraightLine(Path):
    """Straight line ``r(s) = r0 + s d/|d|`` (Eq. 54), for ``s`` in ``[0, length]``.

    ``length`` defaults to infinity; ``s < 0`` continues the line backwards (the
    end-extension rule), so projection is the closed form ``s = <T, p - r0>``.
    """

    def __init__(self, r0, direction, normal_angle=0.0, length=np.inf):
        self.r0 = _vector(r0, "r0")
        self.direction = _unit(direction, "direction")
        self.length = _scalar(length, "length", positive=True, allow_inf=True)
        self._init_frame(normal_angle)
        self._frame0 = super().frame(0.0)

    def _raw(self, s):
        n = len(s)
        T = np.tile(self.direction, (n, 1))
        U1 = np.tile(_default_normal(self.direction), (n, 1))
        U2 = np.cross(T, U1)
        return self.r0 + s[:, None] * self.direction, T, U1, U2, np.zeros((n, 3))

    def _eval(self, s):
        # the line and its extensions are the same line: no clipping needed
        r, T, U1, U2, Tp = self._raw(s)
        return (r, T, *_rotate(self._cos_beta, self._sin_beta, U1, U2), Tp)

    def _max_curvature(self):
        return 0.0

    def frame(self, s) -> BishopFrame:
        if np.ndim(s) == 0:  # constant frame: no array machinery for a single s
            s = float(s)
            if not np.isfinite(s):
                raise ValueError("s must be finite")
            f0 = self._frame0
            return BishopFrame(self.r0 + s * f0.T, f0.T, f0.N1, f0.N2, 0.0, 0.0, 0.0, 0.0)
        return super().frame(s)

    def project(self, p, s_hint=None, window=0.25) -> float:
        p = _vector(p, "p")
        return float(self.direction @ (p - self.r0))


class CircularArc(Path):
    """Arc of the circle of ``radius`` about ``center`` in the plane normal to ``normal``.

    ``r(theta) = center + radius (cos(theta) e1 + sin(theta) e2)`` with ``e1`` the world
    +X axis projected on the plane (world +Y if ``normal`` is along X) and
    ``e2 = normal x e1``; ``theta`` runs from ``start_angle`` through ``sweep`` (radians,
    negative = clockwise about ``normal``).  Bishop frame: constant combinations of the
    plane normal and the inward normal (``k1^2 + k2^2 = 1 / radius^2`` constant).
    """

    def __init__(self, center, radius, normal=(0.0, 0.0, 1.0), start_angle=0.0, sweep=np.pi,
                 normal_angle=0.0):
        self.center = _vector(center, "center")
        self.radius = _scalar(radius, "radius", positive=True)
        self.normal = _unit(normal, "normal")
        self.start_angle = _scalar(start_angle, "start_angle")
        self.sweep = _scalar(sweep, "sweep")
        if self.sweep == 0:
            raise ValueError("sweep must be non-zero")
        self.length = self.radius * abs(self.sweep)
        self._e1, self._e2 = _plane_basis(self.normal)
        self._sign = np.sign(self.sweep)
        self._init_frame(normal_angle)

    def _raw(self, s):
        th = self.start_angle + self._sign * s / self.radius
        c, sn = np.cos(th)[:, None], np.sin(th)[:, None]
        radial = c * self._e1 + sn * self._e2
        T = self._sign * (-sn * self._e1 + c * self._e2)
        U1 = -radial  # inward normal, dU1/ds = -T / radius
        U2 = np.tile(self._sign * self.normal, (len(s), 1))
        return self.center + self.radius * radial, T, U1, U2, U1 / self.radius

    def _Tpp(self, s):
        return -self._raw(s)[1] / self.radius**2

    def _frame_at(self, s):
        th = self.start_angle + self._sign * s / self.radius
        c, sn = math.cos(th), math.sin(th)
        radial = c * self._e1 + sn * self._e2
        T = self._sign * (-sn * self._e1 + c * self._e2)
        return self._rotated(self.center + self.radius * radial, T, -radial,
                             self._sign * self.normal, -radial / self.radius,
                             -T / self.radius**2)

    def _max_curvature(self):
        return 1.0 / self.radius


class Helix(Path):
    """Helix about ``axis`` through ``center``: radius, ``pitch`` (rise per turn, negative
    for a left-handed helix), ``turns`` (> 0), starting at angle ``start_angle``.

    ``r(theta) = center + radius (cos e1 + sin e2) + pitch theta / (2 pi) axis``.
    Bishop frame: the Frenet frame rotated about ``T`` by ``-integral(torsion ds)``.
    """

    def __init__(self, center, radius, pitch, turns, axis=(0.0, 0.0, 1.0), start_angle=0.0,
                 normal_angle=0.0):
        self.center = _vector(center, "center")
        self.radius = _scalar(radius, "radius", positive=True)
        self.pitch = _scalar(pitch, "pitch")
        self.turns = _scalar(turns, "turns", positive=True)
        self.axis = _unit(axis, "axis")
        self.start_angle = _scalar(start_angle, "start_angle")
        self._e1, self._e2 = _plane_basis(self.axis)
        self._c = self.pitch / (2 * np.pi)
        self._w = np.hypot(self.radius, self._c)  # |dr/dtheta|
        self.length = self._w * 2 * np.pi * self.turns
        self.curvature = self.radius / self._w**2
        self.torsion = self._c / self._w**2
        self._init_frame(normal_angle)

    def frenet(self, s):
        """Frenet frame (T, N, B) at arc lengths s (arrays (n, 3)), for tests and plots."""
        s = np.atleast_1d(np.asarray(s, dtype=float))
        th = (self.start_angle + s / self._w)[:, None]
        c, sn = np.cos(th), np.sin(th)
        T = (self.radius * (-sn * self._e1 + c * self._e2) + self._c * self.axis) / self._w
        N = -(c * self._e1 + sn * self._e2)
        return T, N, np.cross(T, N)

    def _raw(self, s):
        th = (self.start_angle + s / self._w)[:, None]
        c, sn = np.cos(th), np.sin(th)
        r = (self.center + self.radius * (c * self._e1 + sn * self._e2)
             + self._c * (th - self.start_angle) * self.axis)
        T, N, B = self.frenet(s)
        alpha = (self.torsion * s)[:, None]  # integral of the torsion
        U1 = np.cos(alpha) * N - np.sin(alpha) * B
        U2 = np.sin(alpha) * N + np.cos(alpha) * B
        return r, T, U1, U2, self.curvature * N

    def _Tpp(self, s):
        T, N, B = self.frenet(s)
        return self.curvature * (-self.curvature * T + self.torsion * B)  # Frenet-Serret

    def _frame_at(self, s):
        th = self.start_angle + s / self._w
        c, sn = math.cos(th), math.sin(th)
        r = (self.center + self.radius * (c * self._e1 + sn * self._e2)
             + self._c * (th - self.start_angle) * self.axis)
        T = (self.radius * (-sn * self._e1 + c * self._e2) + self._c * self.axis) / self._w
        N = -(c * self._e1 + sn * self._e2)
        B = np.cross(T, N)
        ca, sa = math.cos(self.torsion * s), math.sin(self.torsion * s)
        kappa = self.curvature
        return self._rotated(r, T, ca * N - sa * B, sa * N + ca * B, kappa * N,
                             kappa * (-kappa * T + self.torsion * B))

    def _max_curvature(self):
        return self.curvature


class ParametricCurve(Path):
    """A user curve ``r(u)``, ``u`` in ``u_range``, reparametrized by arc length.

    Parameters
    ----------
    r : callable
        ``r(u) -> (3,)``; may also accept an array of u and return shape (n, 3).
    u_range : (u0, u1)
        Parameter interval, ``u0 < u1``.
    dr, ddr, dddr : callable, optional
        Analytic ``dr/du``, ``d2r/du2`` and ``d3r/du3``; otherwise central differences
        are used (then ``r`` must be defined slightly beyond ``u_range``).  The third
        derivative only enters ``dk1/ds, dk2/ds``.
    frame_step : float, optional
        Arc-length spacing of the table of parallel-transported normals (default:
        adaptive, at most 5 cm and 0.02 rad of turning per step, for 1e-9 frames).
    normal_angle : float
        Rotation of the initial normal about ``T(0)``.
    breakpoints : sequence of float, optional
        Parameters where ``r`` is less smooth (e.g. spline knots); they become table
        nodes so that no interpolation straddles them.
    """

    _MAX_NODES = 400_000

    def __init__(self, r, u_range, dr=None, ddr=None, frame_step=None, normal_angle=0.0,
                 breakpoints=(), dddr=None):
        if not callable(r):
            raise ValueError("r must be a callable r(u) -> 3-vector")
        try:
            u0, u1 = (float(v) for v in u_range)
        except (TypeError, ValueError):
            raise ValueError("u_range must be two numbers (u0, u1)") from None
        if not (np.isfinite(u0) and np.isfinite(u1) and u1 > u0):
            raise ValueError(f"u_range must be finite with u0 < u1, got ({u0}, {u1})")
        self.u_range = (u0, u1)
        self._r, self._dr, self._ddr, self._dddr = r, dr, ddr, dddr
        self._layouts = {}
        self._breakpoints = np.asarray(breakpoints, dtype=float).ravel()
        try:
            self._build(frame_step)
        except (ArithmeticError, TypeError, IndexError) as err:
            raise ValueError(f"curve could not be evaluated on u_range: {err}") from None
        self._init_frame(normal_angle)

    # ---------------------------------------------------------------- curve access
    def _call(self, f, u):
        """f at parameters u as an (n, 3) array, whatever layout f uses."""
        u = np.asarray(u, dtype=float)
        layout = self._layouts.get(id(f))
        if layout is None:  # learn once from two points whether f is vectorized
            layout = "scalar"
            probe = np.array(self.u_range)
            try:
                out = np.asarray(f(probe), dtype=float)
                layout = {(2, 3): "rows", (3, 2): "columns"}.get(out.shape, "scalar")
            except Exception:  # noqa: BLE001 - a scalar-only function
                pass
            self._layouts[id(f)] = layout
        if layout == "rows":
            return np.asarray(f(u), dtype=float).reshape(len(u), 3)
        if layout == "columns":
            return np.asarray(f(u), dtype=float).reshape(3, len(u)).T
        return np.array([np.asarray(f(float(x)), dtype=float).reshape(3) for x in u])

    def _derivs(self, u):
        """r, r', r'' at parameters u (arrays (n, 3))."""
        r = self._call(self._r, u)
        if self._dr is not None:
            d1 = self._call(self._dr, u)
        else:
            h = 1e-4
            f = [self._call(self._r, u + k * h) for k in (-2, -1, 1, 2)]
            d1 = (f[0] - 8 * f[1] + 8 * f[2] - f[3]) / (12 * h)
        if self._ddr is not None:
            d2 = self._call(self._ddr, u)
        else:
            h = 1e-3
            f = [self._call(self._r, u + k * h) for k in (-2, -1, 1, 2)]
            d2 = (-f[0] + 16 * f[1] - 30 * r + 16 * f[2] - f[3]) / (12 * h * h)
        return r, d1, d2

    def _third(self, u):
        """d3r/du3 (analytic, or central differences of r'' or of r)."""
        if self._dddr is not None:
            return self._call(self._dddr, u)
        if self._ddr is not None:
            h = 1e-4
            f = [self._call(self._ddr, u + k * h) for k in (-2, -1, 1, 2)]
            return (f[0] - 8 * f[1] + 8 * f[2] - f[3]) / (12 * h)
        h = 1e-2  # 4th-order 6-point stencil
        f = [self._call(self._r, u + k * h) for k in (-3, -2, -1, 1, 2, 3)]
        return (f[0] - 8 * f[1] + 13 * f[2] - 13 * f[3] + 8 * f[4] - f[5]) / (8 * h**3)

    def _Tpp(self, s):
        u = self._u_of_s(s)
        _, a, b = self._derivs(u)
        c = self._third(u)
        w = np.linalg.norm(a, axis=1)[:, None]
        T = a / w
        bT = _rows(b, T)[:, None]
        T_u = (b - bT * T) / w
        T_uu = (c - (_rows(c, T)[:, None] + _rows(b, T_u)[:, None]) * T - bT * T_u) / w \
            - (b - bT * T) * bT / w**2
        return (T_uu * w - T_u * bT) / w**3  # d/ds (T_u / w) = (d/du (T_u / w)) / w

    @staticmethod
    def _tangent_terms(d1, d2):
        speed = np.linalg.norm(d1, axis=1)
        T = d1 / speed[:, None]
        Tp = (d2 - _rows(d2, T)[:, None] * T) / (speed**2)[:, None]  # dT/ds
        return speed, T, Tp

    # ---------------------------------------------------------------- tables
    def _build(self, frame_step):
        u0, u1 = self.u_range
        breaks = np.unique(np.r_[u0, u1, [b for b in self._breakpoints if u0 < b < u1]])
        # coarse look at the curve: 16 samples per smooth piece, at least 4000 in all
        per_piece = max(16, int(np.ceil(4000 / (len(breaks) - 1))))
        coarse = np.unique(np.concatenate(
            [np.linspace(a, b, per_piece + 1) for a, b in zip(breaks[:-1], breaks[1:])]))
        r, d1, d2 = self._derivs(coarse)
        if not (np.all(np.isfinite(r)) and np.all(np.isfinite(d1)) and np.all(np.isfinite(d2))):
            raise ValueError("curve r(u) returned non-finite numbers on u_range")
        speed = np.linalg.norm(d1, axis=1)
        if speed.min() <= 1e-8 * max(speed.max(), 1e-300):
            u_bad = coarse[int(np.argmin(speed))]
            raise ValueError(f"curve has zero speed (a cusp) near u={u_bad:.6g}")
        kappa = np.linalg.norm(np.cross(d1, d2), axis=1) / speed**3
        self._kmax = float(kappa.max())
        # node density 1/h(s) per unit arc length: h = frame_step if given, else the
        # smaller of 5 cm and 0.02 / curvature (RK4 error ~ (h k)^4 per radian of turn)
        if frame_step is None:
            density = np.maximum(1.0 / 0.05, kappa / 0.02)
        else:
            density = np.full_like(kappa, 1.0 / _scalar(frame_step, "frame_step", positive=True))
        count = np.r_[0.0, np.cumsum(0.5 * (density[1:] * speed[1:] + density[:-1] * speed[:-1])
                                     * np.diff(coarse))]
        n = int(min(max(np.ceil(count[-1]), 8), self._MAX_NODES))
        u = np.interp(np.linspace(0.0, count[-1], n + 1), count, coarse)
        u = np.unique(np.r_[u, breaks])

        # arc length at the nodes: 5-point Gauss-Legendre on every interval
        x, w = np.polynomial.legendre.leggauss(5)
        half = 0.5 * np.diff(u)
        mid = 0.5 * (u[:-1] + u[1:])
        ug = (mid[:, None] + half[:, None] * x[None, :]).ravel()
        _, dg, _ = self._derivs(ug)
        sg = np.linalg.norm(dg, axis=1).reshape(-1, 5)
        if sg.min() <= 1e-8 * sg.max():
            raise ValueError("curve has zero speed (a cusp) on u_range")
        s = np.r_[0.0, np.cumsum(half * (sg @ w))]
        self.length = float(s[-1])

        r, d1, d2 = self._derivs(u)
        speed, T, Tp = self._tangent_terms(d1, d2)
        # u(s): quintic Hermite from u, du/ds = 1/|r'|, d2u/ds2 = -<r', r''>/|r'|^4
        du = 1.0 / speed
        ddu = -_rows(d1, d2) / speed**4
        self._u_of_s = _quintic_hermite(s, u, du, ddu)
        self._u_nodes = u
        self._s_nodes = s
        self._T_nodes, self._Tp_nodes = T, Tp

        # parallel transport of N1 over the table, one RK4 matrix per interval
        _, Tm, Tpm = self._geometry(0.5 * (s[:-1] + s[1:]))
        A = _rk4_transport(np.diff(s), T[:-1], Tp[:-1], Tm, Tpm, T[1:], Tp[1:])
        N = np.empty_like(T)
        N[0] = _default_normal(T[0])
        for i in range(len(A)):
            v = A[i] @ N[i]
            N[i + 1] = v / np.sqrt(v @ v)
        self._N_nodes = N

    def _geometry(self, s):
        u = self._u_of_s(s)
        r, d1, d2 = self._derivs(u)
        _, T, Tp = self._tangent_terms(d1, d2)
        return r, T, Tp

    def _raw(self, s):
        i = np.clip(np.searchsorted(self._s_nodes, s, side="right") - 1, 0, len(self._s_nodes) - 2)
        s0 = self._s_nodes[i]
        both = np.r_[s0 + 0.5 * (s - s0), s]
        r_all, T_all, Tp_all = self._geometry(both)
        n = len(s)
        Tm, Tpm = T_all[:n], Tp_all[:n]
        r, T, Tp = r_all[n:], T_all[n:], Tp_all[n:]
        # one RK4 step from the node to the left: the step that built the table
        A = _rk4_transport(s - s0, self._T_nodes[i], self._Tp_nodes[i], Tm, Tpm, T, Tp)
        U1 = np.einsum("nij,nj->ni", A, self._N_nodes[i])
        U1 /= np.linalg.norm(U1, axis=1)[:, None]
        return r, T, U1, np.cross(T, U1), Tp

    def _max_curvature(self):
        return self._kmax

    def _samples(self):
        return self._s_nodes

    def _local_grid(self, lo, hi):
        # the table is already dense where the curve turns
        nodes = self._s_nodes
        inner = nodes[np.searchsorted(nodes, lo, "right"):np.searchsorted(nodes, hi, "left")]
        grid = np.unique(np.r_[lo, inner, hi])
        if len(grid) < 17:
            grid = np.unique(np.r_[grid, np.linspace(lo, hi, 17)])
        return grid

    def parameter(self, s):
        """The curve parameter u at arc length s (clipped to the path)."""
        return self._u_of_s(np.clip(s, 0.0, self.length))

    def arc_length(self, u):
        """Arc length s(u) from the start (Gauss-Legendre from the table node below u)."""
        u = np.clip(np.atleast_1d(np.asarray(u, dtype=float)), *self.u_range)
        i = np.clip(np.searchsorted(self._u_nodes, u, side="right") - 1, 0, len(self._u_nodes) - 2)
        x, w = np.polynomial.legendre.leggauss(8)
        half = 0.5 * (u - self._u_nodes[i])
        mid = 0.5 * (u + self._u_nodes[i])
        _, d1, _ = self._derivs((mid[:, None] + half[:, None] * x[None, :]).ravel())
        speed = np.linalg.norm(d1, axis=1).reshape(-1, len(x))
        return self._s_nodes[i] + half * (speed @ w)


class SplinePath(ParametricCurve):
    """C2 cubic spline through 3D waypoints (chord-length parameter), by arc length.

    ``bc_type`` is scipy's ``CubicSpline`` boundary condition ("not-a-knot" default,
    "natural", "clamped", or derivative pairs).
    """

    def __init__(self, waypoints, bc_type="not-a-knot", frame_step=None, normal_angle=0.0):
        pts = np.asarray(waypoints, dtype=float)
        if pts.ndim != 2 or pts.shape[1] != 3:
            raise ValueError(f"waypoints must be an (n, 3) array, got shape {pts.shape}")
        if not np.all(np.isfinite(pts)):
            raise ValueError("waypoints must be finite")
        chords = np.linalg.norm(np.diff(pts, axis=0), axis=1)
        if len(pts) < 2 or np.all(chords < 1e-12):
            raise ValueError("a spline needs at least 2 distinct waypoints")
        repeated = np.flatnonzero(chords < 1e-12)
        if len(repeated):
            i = int(repeated[0])
            raise ValueError(f"waypoints {i} and {i + 1} coincide")
        self.waypoints = pts
        self.knots = np.r_[0.0, np.cumsum(chords)]
        if len(pts) == 2 and bc_type == "not-a-knot":
            bc_type = "natural"  # a 2-point spline is the segment
        self._spline = CubicSpline(self.knots, pts, bc_type=bc_type, axis=0)
        sp = self._spline
        super().__init__(sp, (0.0, self.knots[-1]), dr=sp.derivative(1), ddr=sp.derivative(2),
                         dddr=sp.derivative(3), frame_step=frame_step, normal_angle=normal_angle,
                         breakpoints=self.knots)

    def waypoint_arc_lengths(self) -> np.ndarray:
        """Arc length of each waypoint along the path."""
        return self.arc_length(self.knots)


class CompositePath(Path):
    """Finite pieces joined end to end with matching position and tangent (C1).

    Each piece is moved along by the lengths before it; its normals are rotated about
    its tangent so that the Bishop frame is continuous through the junctions, and the
    initial normal follows the package rule (rotated by ``normal_angle``); the pieces'
    own initial normals do not matter.  Curvature may jump at a junction:
    :attr:`curvature_jumps` lists them.
    """

    def __init__(self, pieces, tol=1e-8, normal_angle=0.0):
        pieces = list(pieces)
        if not pieces:
            raise ValueError("a composite path needs at least one piece")
        for i, piece in enumerate(pieces):
            if not isinstance(piece, Path):
                raise ValueError(f"piece {i} is not a path")
            if not piece.is_finite:
                raise ValueError(f"piece {i} has infinite length; give it a length")
        self.pieces = pieces
        self.offsets = np.r_[0.0, np.cumsum([p.length for p in pieces])]
        self.length = float(self.offsets[-1])
        rot = [(1.0, 0.0)]
        jumps = []
        for i in range(1, len(pieces)):
            end = pieces[i - 1].frame(pieces[i - 1].length)
            start = pieces[i].frame(0.0)
            gap = np.linalg.norm(end.r - start.r)
            if gap > tol * max(1.0, np.linalg.norm(end.r)):
                raise ValueError(f"junction {i}: positions differ by {gap:.3g} m")
            turn = np.linalg.norm(end.T - start.T)
            if turn > tol:
                raise ValueError(f"junction {i}: tangents differ by {turn:.3g}")
            N1_end, _ = _rotate(*rot[-1], end.N1, end.N2)  # previous piece, as rotated
            k_end = np.array(_rotate(*rot[-1], end.k1, end.k2))
            angle = np.arctan2(N1_end @ start.N2, N1_end @ start.N1)
            rot.append((np.cos(angle), np.sin(angle)))
            k_start = np.array(_rotate(*rot[-1], start.k1, start.k2))
            jump = float(np.linalg.norm(k_start - k_end))
            if jump > 1e-9:
                jumps.append((float(self.offsets[i]), jump))
        self._rot = rot
        self._jumps = jumps
        self._kmax = max(p._max_curvature() for p in pieces)
        self._init_frame(normal_angle)

    @property
    def curvature_jumps(self) -> list:
        """[(s, |(k1, k2) after - before|), ...] at the junctions where curvature jumps."""
        return list(self._jumps)

    def _raw(self, s):
        i = np.clip(np.searchsorted(self.offsets, s, side="right") - 1, 0, len(self.pieces) - 1)
        r = np.empty((len(s), 3))
        T, U1, U2, Tp = (np.empty_like(r) for _ in range(4))
        for k in np.unique(i):
            sel = i == k
            rk, Tk, N1k, N2k, Tpk = self.pieces[k]._eval(s[sel] - self.offsets[k])
            r[sel], T[sel], Tp[sel] = rk, Tk, Tpk
            U1[sel], U2[sel] = _rotate(*self._rot[k], N1k, N2k)
        return r, T, U1, U2, Tp

    def _Tpp(self, s):
        i = np.clip(np.searchsorted(self.offsets, s, side="right") - 1, 0, len(self.pieces) - 1)
        out = np.empty((len(s), 3))
        for k in np.unique(i):
            sel = i == k
            out[sel] = self.pieces[k]._Tpp(np.clip(s[sel] - self.offsets[k], 0,
                                                   self.pieces[k].length))
        return out

    def _max_curvature(self):
        return self._kmax

    def _samples(self):
        grids = [p._samples() + off for p, off in zip(self.pieces, self.offsets[:-1])]
        return np.unique(np.concatenate(grids))
