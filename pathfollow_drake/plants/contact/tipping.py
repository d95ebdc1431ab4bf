"""What a run watches on the contact plant: a base that tilts beyond ``max_tilt`` or a
wheel that leaves the ground stops the run with one line.
"""

from __future__ import annotations

import math

import numpy as np

from .robot import MultibodyRobot

__all__ = ["TippingMonitor", "tipping_message"]


class TippingMonitor:
    """``monitor(t)``: :func:`tipping_message` at most once per ``period`` of simulated
    time (a robot takes tens of milliseconds to tip; checking every step costs more)."""

    def __init__(self, robot: MultibodyRobot, context, period: float = 5e-3):
        self._contact, self._context, self._period = robot.contact, context, period
        self._tipping = robot.GetOutputPort("tipping")
        self._next = -np.inf

    def __call__(self, t: float) -> str | None:
        if t < self._next:
            return None
        self._next = t + self._period
        return _tipping_why(self._contact, self._tipping.Eval(self._context), t)


def tipping_message(robot: MultibodyRobot, context, t: float) -> str | None:
    """Why the run must stop (the base tilted, a wheel left the ground, the state blew
    up), or None; ``context`` is the robot's."""
    return _tipping_why(robot.contact, robot.GetOutputPort("tipping").Eval(context), t)


def _tipping_why(contact, tipping, t: float) -> str | None:
    roll, pitch, lift = tipping
    if not (math.isfinite(roll) and math.isfinite(pitch) and math.isfinite(lift)):
        return f"the contact plant's state is not finite at t = {t:.3f} s"
    tilt = max(abs(roll), abs(pitch))
    if tilt > contact.max_tilt:
        return (f"the robot tipped over: base roll {roll:.3g} rad, pitch {pitch:.3g} rad "
                f"beyond plant.max_tilt = {contact.max_tilt:g} at t = {t:.3f} s")
    if lift > contact.max_wheel_lift:
        return (f"a wheel left the ground: {lift * 1e3:.3g} mm above rolling height, beyond "
                f"plant.max_wheel_lift = {contact.max_wheel_lift:g} m at t = {t:.3f} s")
    return None
