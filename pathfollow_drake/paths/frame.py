"""The Bishop frame and the path base class: evaluation, end extensions, projection.

Every path is a curve ``r(s)`` parametrized by arc length ``s`` on ``[0, length]`` with a
Bishop frame ``S(s) = [T N1 N2]`` (paper Sec. 3, Eqs. 9-14).  Initial normal: ``N1(0)``
is the component of world +Z orthogonal to ``T(0)``, normalized (world +X if ``T(0)`` is
vertical), then rotated about ``T(0)`` by ``normal_angle``; ``N2 = T x N1``.  Beyond its
ends a finite path continues along its end tangents, so :meth:`Path.project` always
returns the foot of an orthogonal projection (``d1 = 0``, Eq. 16).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from scipy.optimize import brentq

from . import kernels

__all__ = ["BishopFrame", "Path"]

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

    def frame_vector(self, s: float) -> np.ndarray:
        """The frame at one ``s`` as one vector: r (3), T (3), N1 (3), N2 (3), k1, k2,
        dk1/ds, dk2/ds (the layout of :class:`~pathfollow_drake.BishopPathSource`'s
        ``frame`` port)."""
        f = self.frame(float(s))
        return np.concatenate([f.r, f.T, f.N1, f.N2, [f.k1, f.k2, f.dk1, f.dk2]])

    def source_vector(self, s: float, p) -> np.ndarray:
        """The frame at one ``s`` and the path coordinates of the point ``p`` in one vector
        (21 numbers, the layout of :func:`~pathfollow_drake.paths.kernels.path_state`): the
        frame, then ``d1``, ``s``, ``d2``, ``d3`` with ``d = S^T (p - r)`` (Eq. 15) and the
        margin ``1 - k1 d2 - k2 d3`` (Eq. 20); what :class:`~pathfollow_drake.BishopPathSource`
        computes once per evaluation."""
        return kernels.path_state(self.frame_vector(s), np.asarray(p, dtype=float), float(s))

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
