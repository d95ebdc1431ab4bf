"""Composite paths: pieces joined end to end with a continuous Bishop frame, and chains
of lines, arcs and helices given by their own sizes."""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from .closed_form import CircularArc, Helix, StraightLine
from .frame import Path, _default_normal, _plane_basis, _rotate, _scalar, _unit, _vector

__all__ = ["Chain", "CompositePath"]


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
        """``[(s, |(k1, k2) after - before|), ...]`` at the junctions where curvature jumps."""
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


#: Named turns of a chain piece, as angles about the tangent from "up" (see :class:`Chain`).
_NAMED_TURNS = {"up": 0.0, "right": 0.5 * math.pi, "down": math.pi, "left": -0.5 * math.pi}


def _turn_normal(T, turn, where) -> np.ndarray:
    """Unit vector normal to T towards which a piece turns (its centre of curvature)."""
    if isinstance(turn, str):
        name = turn.strip().lower()
        if name not in _NAMED_TURNS:
            raise ValueError(f"{where}: turn must be left, right, up, down or an angle about"
                             f" the tangent, got {turn!r}")
        if math.hypot(T[0], T[1]) < 1e-9:
            raise ValueError(f"{where}: turn '{name}' is undefined where the tangent is"
                             " vertical; give the turn as an angle about the tangent")
        angle = _NAMED_TURNS[name]
    else:
        angle = _scalar(turn, f"{where}: turn")
    up = _default_normal(T)
    return math.cos(angle) * up + math.sin(angle) * np.cross(T, up)


def _start_angle(radial, e1, e2) -> float:
    """Angle of the unit vector ``radial`` in the plane basis (e1, e2)."""
    return math.atan2(float(radial @ e2), float(radial @ e1))


class Chain(CompositePath):
    """Lines, arcs and helices chained end to end from their own sizes (G1 junctions).

    Each piece starts where the previous one ends, along its end tangent (``start`` and
    ``heading`` for the first), and is built exactly as a :class:`StraightLine`,
    :class:`CircularArc` or :class:`Helix`, so position and tangent are continuous at
    every junction; the Bishop frame is transported across the junctions with no jump
    (:class:`CompositePath`) and its initial normal follows the package rule, rotated by
    ``normal_angle``.

    A piece is a ``Chain.Line``, ``Chain.Arc`` or ``Chain.Helix`` or the same as a dict
    with a ``type`` key, e.g. ``{"type": "Arc", "radius": 0.5, "angle": 1.57, "turn":
    "left"}``:

    - ``Line(length)``;
    - ``Arc(radius, angle, turn)``: ``angle`` (> 0, radians) of a circle of ``radius``
      that starts tangent to the chain and bends towards ``turn``;
    - ``Helix(radius, pitch, turns, turn)``: ``turns`` turns of a helix of ``radius`` and
      ``pitch`` (rise per turn, negative for left-handed) that starts tangent to the
      chain, curving towards ``turn``; its axis tilts so that it does (a helix that
      starts level has an axis tilted from the vertical by ``atan(pitch / (2 pi radius))``).

    ``turn`` is ``left`` or ``right`` (about world +Z, seen from above), ``up`` or
    ``down``, or an angle about the tangent: the direction "up" (world +Z made orthogonal
    to the tangent, world +X if the tangent is vertical) rotated by it about the
    tangent, so ``up`` = 0, ``right`` = pi/2, ``down`` = pi, ``left`` = -pi/2.  The named
    turns are undefined where the tangent is vertical.
    """

    @dataclasses.dataclass(frozen=True)
    class Line:
        """A segment of ``length`` along the chain's tangent."""

        length: float

    @dataclasses.dataclass(frozen=True)
    class Arc:
        """``angle`` radians of a circle of ``radius``, bending towards ``turn``."""

        radius: float
        angle: float
        turn: str | float = "left"

    @dataclasses.dataclass(frozen=True)
    class Helix:
        """``turns`` turns of a helix of ``radius`` and ``pitch``, curving towards ``turn``."""

        radius: float
        pitch: float
        turns: float
        turn: str | float = "left"

    def __init__(self, start, heading, pieces, normal_angle=0.0):
        r = _vector(start, "start")
        T = _unit(heading, "heading")
        if isinstance(pieces, (dict, Chain.Line, Chain.Arc, Chain.Helix)) or pieces is None:
            raise ValueError("chain pieces must be a list of pieces")
        specs = [self._piece(i, item) for i, item in enumerate(pieces)]
        if not specs:
            raise ValueError("a chain needs at least one piece")
        built = []
        for i, spec in enumerate(specs):
            where = f"chain piece {i} ({type(spec).__name__})"
            path = self._build(spec, r, T, where)
            end = path.frame(path.length)
            r, T = end.r, end.T
            built.append(path)
        self.start = _vector(start, "start")
        self.heading = _unit(heading, "heading")
        self.specs = specs
        super().__init__(built, normal_angle=normal_angle)

    @classmethod
    def _piece(cls, i, item):
        """A piece dataclass from a piece or a dict with a ``type`` key, checked."""
        kinds = {"Line": cls.Line, "Arc": cls.Arc, "Helix": cls.Helix}
        if isinstance(item, dict):
            fields = dict(item)
            kind = fields.pop("type", None)
            if kind not in kinds:
                raise ValueError(f"chain piece {i}: unknown type {kind!r} (one of Line, Arc,"
                                 " Helix)")
            known = {f.name for f in dataclasses.fields(kinds[kind])}
            unknown = sorted(set(fields) - known)
            if unknown:
                raise ValueError(f"chain piece {i} ({kind}) has no field {', '.join(unknown)}")
            required = [f.name for f in dataclasses.fields(kinds[kind])
                        if f.default is dataclasses.MISSING]
            missing = [name for name in required if fields.get(name) is None]
            if missing:
                raise ValueError(f"chain piece {i} ({kind}) needs {', '.join(missing)}")
            item = kinds[kind](**{k: v for k, v in fields.items() if v is not None})
        if not isinstance(item, tuple(kinds.values())):
            raise ValueError(f"chain piece {i} is not a Chain.Line, Chain.Arc, Chain.Helix"
                             " or a dict with a type")
        where = f"chain piece {i} ({type(item).__name__})"
        for name in ("length", "radius", "angle", "turns"):
            if hasattr(item, name):
                _scalar(getattr(item, name), f"{where}: {name}", positive=True)
        if isinstance(item, cls.Helix):
            _scalar(item.pitch, f"{where}: pitch")
        return item

    @classmethod
    def _build(cls, spec, r, T, where) -> Path:
        """The exact piece that starts at r along T."""
        if isinstance(spec, cls.Line):
            return StraightLine(r, T, length=float(spec.length))
        N = _turn_normal(T, spec.turn, where)  # towards the centre of curvature
        radius = float(spec.radius)
        if isinstance(spec, cls.Arc):
            axis = _unit(np.cross(T, N), "arc axis")  # counterclockwise about it: T = N x axis
            e1, e2 = _plane_basis(axis)
            return CircularArc(r + radius * N, radius, normal=axis,
                               start_angle=_start_angle(-N, e1, e2), sweep=float(spec.angle))
        # helix: T = (radius t + c A) / w with A = (c T + radius B) / w, B = T x N
        c = float(spec.pitch) / (2 * math.pi)
        w = math.hypot(radius, c)
        axis = _unit((c * T + radius * np.cross(T, N)) / w, "helix axis")
        e1, e2 = _plane_basis(axis)
        return Helix(r + radius * N, radius, float(spec.pitch), float(spec.turns), axis=axis,
                     start_angle=_start_angle(-N, e1, e2))
