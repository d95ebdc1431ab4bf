"""Sampled paths: user curves and splines reparametrized by arc length, with their normals
parallel-transported over a table.

Arc length by Gauss-Legendre quadrature and a quintic Hermite inverse (both scipy); the
normals by classical RK4 over the table (Eq. 11b-c, the compiled
:func:`~pathfollow_drake.paths.kernels.transport_step`); between table nodes the frame is one
RK4 step from the node to the left, so ``dN_i/ds = -k_i T`` holds everywhere to the
method's 4th order.
"""

from __future__ import annotations

import numpy as np
from scipy.interpolate import BPoly, CubicSpline

from . import kernels
from .frame import BishopFrame, Path, _default_normal, _rows, _scalar

__all__ = ["ParametricCurve", "SplinePath"]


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


def _as_frame(v) -> BishopFrame:
    """A BishopFrame from a frame vector (views of it, curvatures as floats)."""
    k1, k2, dk1, dk2 = v[12:].tolist()
    return _new_tuple(BishopFrame, (v[0:3], v[3:6], v[6:9], v[9:12], k1, k2, dk1, dk2))


_new_tuple = tuple.__new__  # a NamedTuple without its Python-level __new__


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

        # parallel transport of N1 over the table, one RK4 step per interval
        _, Tm, Tpm = self._geometry(0.5 * (s[:-1] + s[1:]))
        N = np.empty_like(T)
        N[0] = _default_normal(T[0])
        N[1:] = kernels.transport_normals(np.diff(s), T[:-1], Tp[:-1], Tm, Tpm, T[1:], Tp[1:],
                                          N[:1], True)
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
        U1 = kernels.transport_normals(s - s0, self._T_nodes[i], self._Tp_nodes[i], Tm, Tpm,
                                       T, Tp, self._N_nodes[i], False)
        return r, T, U1, np.cross(T, U1), Tp

    def frame(self, s) -> BishopFrame:
        if isinstance(s, float) and 0.0 <= s <= self.length:  # the controller's case
            return _as_frame(self.frame_vector(s))
        return super().frame(s)

    def _frame_at(self, s: float) -> BishopFrame:
        return _as_frame(self.frame_vector(s))

    def frame_vector(self, s: float) -> np.ndarray:
        """The frame at one ``s`` in ``[0, length]`` as one vector (layout of the
        ``frame`` port): the user's curve at ``u(s)`` and at the midpoint of the table
        step, the rest in the compiled kernel (one RK4 step of Eq. 11b-c)."""
        s = float(s)
        if not 0.0 <= s <= self.length:
            return super().frame_vector(s)
        i = self._node(s)
        s0 = self._s_nodes[i]
        u = self._u_of_s(np.array([s, s0 + 0.5 * (s - s0)]))
        r, d1, d2 = self._derivs(u)
        d3 = self._third(u[:1])
        return kernels.transported_frame(s - s0, self._T_nodes[i], self._Tp_nodes[i],
                                         self._N_nodes[i], d1[1], d2[1], r[0], d1[0], d2[0],
                                         d3[0], self._cos_beta, self._sin_beta)

    def _node(self, s: float) -> int:
        return min(max(int(np.searchsorted(self._s_nodes, s, side="right")) - 1, 0),
                   len(self._s_nodes) - 2)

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

    def frame_vector(self, s: float) -> np.ndarray:
        """The frame at one ``s`` as one vector (layout of the ``frame`` port), the
        spline and the table evaluated in one compiled kernel."""
        s = float(s)
        if not 0.0 <= s <= self.length:
            return Path.frame_vector(self, s)
        return kernels.spline_frame(s, self._nodes, self._u_table, self._spline_table,
                                    self._beta)

    def source_vector(self, s: float, p) -> np.ndarray:
        s = float(s)
        if not 0.0 <= s <= self.length:
            return Path.source_vector(self, s, p)
        return kernels.spline_state(s, np.asarray(p, dtype=float), self._nodes, self._u_table,
                                    self._spline_table, self._beta)

    def _init_frame(self, normal_angle: float):
        super()._init_frame(normal_angle)
        # the tables of the compiled kernel (layout in kernels.spline_frame)
        self._nodes = np.column_stack([self._s_nodes, self._T_nodes, self._Tp_nodes,
                                       self._N_nodes])
        u_of_s = self._u_of_s
        self._u_table = np.vstack([u_of_s.x, np.pad(u_of_s.c, ((0, 0), (0, 1)))])
        c = self._spline.c  # (4, k, 3)
        self._spline_table = np.column_stack([
            self._spline.x, np.pad(c.transpose(1, 0, 2).reshape(-1, 12), ((0, 1), (0, 0)))])
        self._beta = np.array([self._cos_beta, self._sin_beta])

    def waypoint_arc_lengths(self) -> np.ndarray:
        """Arc length of each waypoint along the path."""
        return self.arc_length(self.knots)
