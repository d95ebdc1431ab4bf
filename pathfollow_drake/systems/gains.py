"""The gains of both levels (paper Sec. 7): one set of fields for the systems and for a
scenario's ``gains:`` section, and their check as matrices.

:class:`Gains` holds ``Kk`` of Eq. 27 and ``Kd``, ``K``, ``Lambda`` of Eq. 34, each a
number (times the identity), its diagonal entries or a matrix; the defaults are the
paper's. :class:`ControllerGains` (the systems') adds the boundary layer of the
sliding-mode law; the scenario's ``GainsConfig``
(:class:`pathfollow_drake.scenario.GainsConfig`) adds the automatic sizing. Both inherit
these fields, so a gain is named and defaulted once.
"""

from dataclasses import dataclass, field

import numpy as np

__all__ = ["ControllerGains", "Gains", "PAPER_K", "PAPER_KD", "PAPER_KK", "PAPER_LAMBDA",
           "as_gain_matrix"]

#: The paper's gains (Sec. 7), each times the identity: ``Kk`` of Eq. 27, ``Kd``, ``K``
#: and ``Lambda`` of Eq. 34.  The defaults of the systems and of :class:`Gains`.
PAPER_KK, PAPER_KD, PAPER_K, PAPER_LAMBDA = 100.0, 200.0, 10.0, 0.1

#: The gains of :class:`Gains` with the number of entries each has (``nz``: one per
#: velocity of the robot).
GAIN_NAMES = ("Kk", "Kd", "K", "Lambda")


def as_gain_matrix(value, n: int, name: str, diagonal: bool = False,
                   allow_zero: bool = False) -> np.ndarray:
    """A gain given as a number, n diagonal entries or an n x n matrix, checked symmetric
    positive definite (semi-definite with ``allow_zero``; diagonal if required)."""
    arr = np.asarray(value, dtype=float)
    if arr.ndim == 0:
        arr = np.full(n, float(arr))
    if arr.shape == (n,):
        arr = np.diag(arr)
    if arr.shape != (n, n):
        raise ValueError(f"{name} must be a number, {n} numbers or a {n}x{n} matrix, "
                         f"got shape {np.shape(value)}")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} must be finite")
    if diagonal and np.any(arr != np.diag(np.diag(arr))):
        raise ValueError(f"{name} must be diagonal")
    sym = 0.5 * (arr + arr.T)
    smallest = np.linalg.eigvalsh(sym).min()
    if not np.allclose(arr, sym) or smallest < 0 or (smallest == 0 and not allow_zero):
        kind = "non-negative" if allow_zero else "positive"
        raise ValueError(f"{name} must be symmetric with {kind} eigenvalues ({kind} gains)")
    return arr


@dataclass
class Gains:
    """``Kk`` (3 entries, Eq. 27), ``Kd``, ``K``, ``Lambda`` (one entry per velocity,
    Eq. 34): each one number for every entry, a list of diagonal entries, or (in Python)
    a matrix.  Defaults: the paper's ``Kk = 100 I3, Kd = 200 I, K = 10 I,
    Lambda = 0.1 I``, which fit any robot."""

    Kk: list[float] | float | int = field(default_factory=lambda: [PAPER_KK] * 3)
    Kd: list[float] | float | int = PAPER_KD
    K: list[float] | float | int = PAPER_K
    Lambda: list[float] | float | int = PAPER_LAMBDA

    def check(self, nz: int, section: str = "gains") -> None:
        """ValueError naming the first gain of the wrong size or sign (``nz`` velocities)."""
        for name, size in (("Kk", 3), ("Kd", nz), ("K", nz), ("Lambda", nz)):
            value = getattr(self, name)
            if isinstance(value, str) or (isinstance(value, list)
                                          and any(isinstance(v, str) for v in value)):
                if isinstance(value, list) and all(isinstance(v, str) and len(v) == 1
                                                   for v in value):
                    value = "".join(value)  # a text read into a list, one character each
                raise ValueError(f"{section}.{name} must be numbers, got {value!r} (YAML "
                                 "reads a number like 1e7 or 1.0e7 as text: write 1.0e+7)")
            if np.ndim(value) == 1 and len(value) != size:  # or one number for every entry
                raise ValueError(f"{section}.{name} must have {size} entries, got {len(value)}")
            as_gain_matrix(value, size, f"{section}.{name}", allow_zero=name == "K")


@dataclass
class ControllerGains(Gains):
    """The gains of both levels as the systems take them: :class:`Gains` (``Kk`` of
    :class:`KinematicPlanner`, Eq. 27; ``Kd``, ``K``, ``Lambda`` of
    :class:`SlidingModeController`, Eq. 34) and the law's ``boundary_layer`` (0: the
    paper's ``sgn``, ``phi > 0``: ``sat(sigma / phi)``)."""

    boundary_layer: float = 0.0
