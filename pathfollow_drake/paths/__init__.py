"""Paths with their Bishop (rotation-minimizing) frames, paper Sec. 3 (Eqs. 9-14)."""

from .frame import (
    BishopFrame,
    CircularArc,
    CompositePath,
    Helix,
    ParametricCurve,
    Path,
    SplinePath,
    StraightLine,
)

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
