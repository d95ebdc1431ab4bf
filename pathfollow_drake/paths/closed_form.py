"""Paths with closed-form Bishop frames: the line (Eq. 54), the circular arc, the helix."""

from __future__ import annotations

import math

import numpy as np

from . import kernels
from .frame import (
    BishopFrame,
    Path,
    _default_normal,
    _plane_basis,
    _rotate,
    _scalar,
    _unit,
    _vector,
)

__all__ = ["CircularArc", "Helix", "StraightLine"]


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
        self._vector0 = super().frame_vector(0.0)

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

    def frame_vector(self, s: float) -> np.ndarray:
        s = float(s)
        if not math.isfinite(s):
            raise ValueError("s must be finite")
        out = self._vector0.copy()
        out[0:3] += s * self._frame0.T
        return out

    def source_vector(self, s: float, p) -> np.ndarray:
        s = float(s)
        if not math.isfinite(s):
            raise ValueError("s must be finite")
        return kernels.line_state(self._vector0, s, np.asarray(p, dtype=float))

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
