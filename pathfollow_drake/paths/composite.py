"""Composite paths: pieces joined end to end with a continuous Bishop frame."""

from __future__ import annotations

import numpy as np

from .frame import Path, _rotate

__all__ = ["CompositePath"]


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
