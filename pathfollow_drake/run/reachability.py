"""Reachability of a path before a run: can the end-effector reach every point of it with
the arm within its stops and the base anywhere on the floor?

The base is a planar joint: it moves the end-effector in ``x``, ``y`` and turns it about
the vertical, but never changes its height.  So with the base free, a point is reachable
exactly when its height lies in the arm's range of end-effector heights over the box of
its joint stops, ``[z_min, z_max]`` (the image of a box under a continuous map is an
interval).  :func:`height_range` finds that interval by bounded optimisation from many
starts (exact for the package's robot: ``z = h + q2 + l3 sin q3``); :func:`check_path`
samples the path along ``s`` and names the first point outside it, and the stop that
bounds it.
"""

import math
from dataclasses import dataclass, field

import numpy as np
from pydrake.multibody.tree import PrismaticJoint
from scipy.optimize import minimize

__all__ = ["HeightRange", "PathUnreachable", "ReachabilityReport", "check_path",
           "height_range"]

#: A prismatic joint without stops is searched over this stroke, m; a height range that
#: reaches it is unbounded.
_OPEN_STROKE = 1e3
#: Default spacing of the samples along the path, m.
SPACING = 0.01


class PathUnreachable(ValueError):
    """The path leaves the arm's reach over its stops; ``report`` says where and why."""

    def __init__(self, report):
        super().__init__(report.message)
        self.report = report


@dataclass
class HeightRange:
    """The end-effector heights the arm reaches within its stops: ``[low, high]`` (m,
    ``-inf``/``inf`` where a stop-less prismatic joint makes it unbounded) and the arm
    configurations ``q_low``, ``q_high`` (over the arm joints) that reach them."""

    low: float
    high: float
    q_low: np.ndarray
    q_high: np.ndarray


@dataclass
class ReachabilityReport:
    """What :func:`check_path` checked and found (``summary()`` for summary.json)."""

    checked: bool
    spacing: float = SPACING
    s_range: tuple = (0.0, 0.0)
    samples: int = 0
    heights: tuple = (-math.inf, math.inf)
    first_unreachable_s: float | None = None
    point: list = field(default_factory=list)
    joint: str | None = None
    needed: float | None = None
    stop: float | None = None
    message: str | None = None

    @property
    def reachable(self) -> bool:
        """Whether every sample is reachable (True when nothing was checked)."""
        return self.first_unreachable_s is None

    def summary(self) -> dict:
        """The report as plain JSON values."""
        def number(x):
            return float(x) if x is not None and math.isfinite(x) else None

        return {"checked": self.checked, "reachable": self.reachable,
                "spacing_m": self.spacing, "s_range": [float(s) for s in self.s_range],
                "samples": self.samples, "heights_m": [number(h) for h in self.heights],
                "first_unreachable_s": number(self.first_unreachable_s),
                "point": [float(x) for x in self.point], "joint": self.joint,
                "needed": number(self.needed), "stop": number(self.stop),
                "message": self.message}


def _arm(model):
    """Indices in q of the arm joints, their names and whether each is prismatic."""
    names = list(model.config.arm_joints)
    first = 3 + len(model.config.wheel_joints)
    prismatic = [isinstance(model.plant.GetJointByName(n), PrismaticJoint) for n in names]
    return np.arange(first, first + len(names)), names, np.array(prismatic)


def _box(model, lower, upper):
    index, _, prismatic = _arm(model)
    lo, hi = np.array(lower, dtype=float)[index], np.array(upper, dtype=float)[index]
    open_lo, open_hi = ~np.isfinite(lo), ~np.isfinite(hi)
    lo[open_lo] = np.where(prismatic[open_lo], -_OPEN_STROKE, -math.pi)
    hi[open_hi] = np.where(prismatic[open_hi], _OPEN_STROKE, math.pi)
    return index, lo, hi, open_lo & prismatic, open_hi & prismatic


def height_range(model, lower, upper, starts: int = 12, seed: int = 0) -> HeightRange:
    """The range of end-effector heights over the arm's stops ``lower``, ``upper`` (over
    q, ``inf`` where none): the bounded minimum and maximum of ``p_z(q_arm)`` (L-BFGS-B
    with the exact gradient ``dp_z/dq``, from the box's centre, its corners when there are
    few joints, and ``starts`` random points)."""
    index, lo, hi, open_lo, open_hi = _box(model, lower, upper)
    q = np.zeros(model.nq)

    def height(x, sign):
        q[index] = x
        value = model.ee_position(q)[2]
        grad = model.ee_jacobian(q)[2, index]
        return sign * value, sign * grad

    rng = np.random.default_rng(seed)
    points = [0.5 * (lo + hi)]
    if index.size <= 4:
        for k in range(2 ** index.size):
            points.append(np.where([(k >> j) & 1 for j in range(index.size)], hi, lo))
    points += [lo + (hi - lo) * rng.random(index.size) for _ in range(starts)]
    best = {}
    for sign in (1.0, -1.0):
        result = None
        for x0 in points:
            r = minimize(height, x0, args=(sign,), jac=True, method="L-BFGS-B",
                         bounds=list(zip(lo, hi)))
            if result is None or r.fun < result.fun:
                result = r
        best[sign] = (sign * float(result.fun), np.array(result.x))
    (low, q_low), (high, q_high) = best[1.0], best[-1.0]
    # a stop-less prismatic joint at the searched stroke: unbounded that way
    if np.any((open_lo | open_hi) & ((q_low <= lo + 1e-6) | (q_low >= hi - 1e-6))):
        low = -math.inf
    if np.any((open_lo | open_hi) & ((q_high <= lo + 1e-6) | (q_high >= hi - 1e-6))):
        high = math.inf
    return HeightRange(low, high, q_low, q_high)


def _bounding_stop(model, lower, upper, heights: HeightRange, z: float):
    """The stop that bounds the height ``z`` out of range: the joint at a stop whose
    height sensitivity is largest at the extreme configuration, the value it would need
    (to first order; exact for a vertical prismatic joint) and the stop."""
    index, lo, hi, _, _ = _box(model, lower, upper)
    _, names, prismatic = _arm(model)
    above = z > heights.high
    x = heights.q_high if above else heights.q_low
    q = np.zeros(model.nq)
    q[index] = x
    grad = model.ee_jacobian(q)[2, index]
    gap = z - (heights.high if above else heights.low)
    best = None
    for j in range(index.size):
        at_hi, at_lo = x[j] >= hi[j] - 1e-6, x[j] <= lo[j] + 1e-6
        pushes = (grad[j] > 1e-9 and at_hi) or (grad[j] < -1e-9 and at_lo) if above else \
            (grad[j] > 1e-9 and at_lo) or (grad[j] < -1e-9 and at_hi)
        if pushes and (best is None or abs(grad[j]) > abs(grad[best])):
            best = j
    if best is None:
        return None, None, None, None, None
    side = "upper" if x[best] >= hi[best] - 1e-6 else "lower"
    stop = hi[best] if side == "upper" else lo[best]
    unit = "m" if prismatic[best] else "rad"
    return names[best], float(x[best] + gap / grad[best]), float(stop), side, unit


def check_path(model, path, lower, upper, s_range, spacing: float = SPACING,
               offsets=(0.0, 0.0)) -> ReachabilityReport:
    """Sample ``path`` every ``spacing`` metres of arc length over ``s_range`` (both ends
    included) and report the first point whose height is out of the arm's
    :func:`height_range` within the stops ``lower``, ``upper`` (over q), with a one-line
    ``message`` that names the arc length, the point and the bounding stop.  The points
    are ``r + d2 N1 + d3 N2`` with the desired ``offsets = (d2, d3)`` (Eq. 55)."""
    if not (math.isfinite(spacing) and spacing > 0):
        raise ValueError(f"reachability spacing must be positive, got {spacing}")
    a, b = (float(s) for s in s_range)
    count = max(int(math.ceil((b - a) / spacing)) + 1, 2)
    samples = np.linspace(a, b, count)
    heights = height_range(model, lower, upper)
    report = ReachabilityReport(True, spacing, (a, b), count, (heights.low, heights.high))
    tolerance = 1e-9
    d2, d3 = (float(d) for d in offsets)
    for s in samples:
        frame = path.frame(float(s))
        r = frame.r + d2 * frame.N1 + d3 * frame.N2
        if heights.low - tolerance <= r[2] <= heights.high + tolerance:
            continue
        report.first_unreachable_s, report.point = float(s), [float(x) for x in r]
        joint, needed, stop, side, unit = _bounding_stop(model, lower, upper, heights,
                                                         float(r[2]))
        where = "above" if r[2] > heights.high else "below"
        point = ", ".join(f"{x:.3f}" for x in r)
        text = (f"path unreachable from s = {s:.2f} m (point [{point}]): its height is "
                f"{where} the arm's range {heights.low:.3f} to {heights.high:.3f} m")
        if joint is not None:
            report.joint, report.needed, report.stop = joint, needed, stop
            text += f"; needs {joint} = {needed:.3f} {unit}, {side} stop {stop:.3f} {unit}"
        report.message = text
        break
    return report


def check_scenario(scenario, model, path, limits, s0: float) -> ReachabilityReport:
    """The reachability check of a run (``limits.reachability``): over the arc length the
    desired profile covers (``s0`` to the end of a finite path, ``s0 + speed duration``
    on an endless one), against the run's stops (``limits``, a
    :class:`~pathfollow_drake.robot.limits.JointLimits`).  Not checked (``checked`` False)
    with ``off`` or without an arm stop.  Raises :class:`PathUnreachable` for an
    unreachable path with ``refuse``; warns one line
    (:class:`~pathfollow_drake.common.errors.RunWarning`)
    with ``warn``."""
    mode = scenario.limits.reachability  # checked by LimitsConfig.check
    first = 3 + len(model.config.wheel_joints)
    if mode == "off" or limits is None or not (
            np.any(np.isfinite(limits.lower[first:])) or np.any(np.isfinite(limits.upper[first:]))):
        return ReachabilityReport(False)
    d = scenario.desired
    end = path.length if path.is_finite else s0 + d.speed * scenario.duration
    report = check_path(model, path, limits.lower, limits.upper, (s0, max(end, s0)),
                        offsets=(d.d2, d.d3))
    if not report.reachable:
        if mode == "refuse":
            raise PathUnreachable(report)
        import warnings

        from ..common.errors import RunWarning

        warnings.warn(report.message, RunWarning, stacklevel=3)
    return report
