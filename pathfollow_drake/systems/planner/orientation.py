"""The tool's orientation along the path: the orientation task of the planner.

A scenario's ``orientation:`` section (:class:`OrientationConfig`) names what the
end-effector frame must do besides following the path with its point:

- ``mode: free`` (the default): nothing, the method of the paper;
- ``mode: full``: the whole rotation ``R_E`` follows ``R_d = R_F R_rel`` (3 rows);
- ``mode: axis``: one tool axis ``a`` (in the end-effector frame) points along a
  direction ``d`` given in the reference frame (2 rows; the spin about the axis is free).

The reference frame ``R_F`` is the world (``frame: world``) or the path's Bishop frame
``[T N1 N2]`` at the projected arc length (``frame: path``), which turns at
``s' (k1 N2 - k2 N1)``.  The task is a typed part, :class:`FullOrientation` or
:class:`AxisOrientation`, built once from the section (:meth:`OrientationConfig.task`);
the planner stacks its rows under the position rows of Eq. 27 and the error decays as
``exp(-Ko t)`` while no limit is active
(:func:`~pathfollow_drake.systems.planner.kernels.kinematic_plan`).
"""

from dataclasses import dataclass, field

import numpy as np
from pydrake.math import RollPitchYaw

from . import orientation_kernels

__all__ = ["AxisOrientation", "FullOrientation", "OrientationConfig", "OrientationTask"]

_MODES = ("free", "full", "axis")
_FRAMES = ("world", "path")


@dataclass
class OrientationConfig:
    """The ``orientation:`` section of a scenario.

    - ``mode``: ``free`` (no orientation task, the default), ``full`` (the whole rotation,
      3 rows: the robot needs at least 6 rates after the non-holonomic map) or ``axis``
      (one tool axis, 2 rows: at least 5 rates).
    - ``frame``: the reference frame, ``world`` or ``path`` (the Bishop frame
      ``[T N1 N2]`` at the projected arc length).
    - ``rpy``: full: the desired end-effector rotation relative to ``frame``, roll, pitch,
      yaw in rad (Drake's ``RollPitchYaw``).
    - ``from_initial``: true: the relative rotation (full) or the axis's direction
      (axis) the robot has at ``q0`` in ``frame`` (zero initial error); ``rpy`` and
      ``direction`` are then not read.
    - ``axis``: axis: the tool axis in the end-effector frame; ``direction``: where it
      should point, in ``frame`` (both normalized).
    - ``gain``: ``Ko``, 1/s: the orientation error decays as ``exp(-Ko t)``.
    """

    mode: str = "free"
    frame: str = "world"
    rpy: list[float] = field(default_factory=lambda: [0.0, 0.0, 0.0])
    from_initial: bool = False
    axis: list[float] = field(default_factory=lambda: [0.0, 0.0, 1.0])
    direction: list[float] = field(default_factory=lambda: [0.0, 0.0, 1.0])
    gain: float = 5.0

    def check(self, nz: int | None = None) -> None:
        """ValueError naming the first bad field; with ``nz`` (the robot's rates after the
        non-holonomic map) also a task with more rows than the robot has rates."""
        if self.mode not in _MODES:
            raise ValueError(f"orientation.mode must be one of {', '.join(_MODES)}, "
                             f"got '{self.mode}'")
        if self.frame not in _FRAMES:
            raise ValueError(f"orientation.frame must be world or path, got '{self.frame}'")
        for name in ("rpy", "axis", "direction"):
            if np.shape(getattr(self, name)) != (3,):
                raise ValueError(f"orientation.{name} must be 3 numbers, got "
                                 f"{getattr(self, name)}")
        for name in ("axis", "direction"):
            if self.mode == "axis" and not np.linalg.norm(getattr(self, name)) > 0:
                raise ValueError(f"orientation.{name} must not be zero")
        if not self.gain > 0:
            raise ValueError(f"orientation.gain must be positive, got {self.gain}")
        if nz is not None and self.mode != "free":
            check_rates(self.mode, 3 + _TASKS[self.mode].rows, nz)

    def task(self, model, path, q0, s0: float) -> "OrientationTask | None":
        """The typed task of this section (None for ``free``): the reference frame at
        ``s0`` and the end-effector's rotation at ``q0`` give ``from_initial``'s
        rotation or direction."""
        self.check(model.nz)
        if self.mode == "free":
            return None
        on_path = self.frame == "path"
        R_F = orientation_kernels.frame_rotation(path.frame_vector(s0)) if on_path else np.eye(3)
        R_E = model.ee_rotation(np.asarray(q0, dtype=float))
        if self.mode == "full":
            if self.from_initial:
                relative = R_F.T @ R_E
            else:
                relative = RollPitchYaw(np.asarray(self.rpy, dtype=float)).ToRotationMatrix(
                ).matrix()
            return FullOrientation(gain=float(self.gain), on_path=on_path,
                                   relative=relative)
        axis = np.asarray(self.axis, dtype=float) / np.linalg.norm(self.axis)
        if self.from_initial:
            direction = R_F.T @ (R_E @ axis)
        else:
            direction = np.asarray(self.direction, dtype=float)
        return AxisOrientation(gain=float(self.gain), on_path=on_path, axis=axis,
                               direction=direction / np.linalg.norm(direction))


def check_rates(mode: str, rows: int, nz: int) -> None:
    """The one-line refusal of a task with more rows than the robot has rates."""
    if nz < rows:
        raise ValueError(f"orientation mode {mode} needs {rows} rates (3 for the position, "
                         f"{rows - 3} for the orientation) but the robot has {nz} after the "
                         "non-holonomic map")


@dataclass(frozen=True)
class OrientationTask:
    """An orientation task of the planner: its gain ``Ko`` (1/s) and whether its
    reference frame is the path's Bishop frame (else the world).  Subclasses give the
    kernel's vector (:meth:`vector`, layout ``orientation_kernels.ORIENT_*``)."""

    gain: float
    on_path: bool

    #: task rows it adds under the 3 of the position
    rows = 0
    mode = ""

    def vector(self) -> np.ndarray:
        """The ``orientation`` vector of
        :func:`~pathfollow_drake.systems.planner.kernels.kinematic_plan`."""
        v = np.zeros(orientation_kernels.ORIENT_SIZE)
        v[orientation_kernels.ORIENT_PATH] = 1.0 if self.on_path else 0.0
        v[orientation_kernels.ORIENT_GAIN] = self.gain
        return v

    def check(self, nz: int) -> None:
        """The refusal of a robot with fewer rates than the stacked task has rows."""
        check_rates(self.mode, 3 + self.rows, nz)


@dataclass(frozen=True)
class FullOrientation(OrientationTask):
    """The whole end-effector rotation: ``R_E -> R_d = R_F relative`` (3 rows), error
    ``log(R_d^T R_E)``."""

    relative: np.ndarray = field(default_factory=lambda: np.eye(3))
    rows = 3
    mode = "full"

    def vector(self) -> np.ndarray:
        v = super().vector()
        v[orientation_kernels.ORIENT_KIND] = orientation_kernels.ORIENTATION_FULL
        v[orientation_kernels.ORIENT_ROTATION:orientation_kernels.ORIENT_ROTATION + 9] = np.asarray(
            self.relative, dtype=float).ravel()
        return v


@dataclass(frozen=True)
class AxisOrientation(OrientationTask):
    """One tool axis: ``R_E axis -> R_F direction`` (2 rows, the components of their
    cross product); the spin about the axis is left to the null space."""

    axis: np.ndarray = field(default_factory=lambda: np.array([0.0, 0.0, 1.0]))
    direction: np.ndarray = field(default_factory=lambda: np.array([0.0, 0.0, 1.0]))
    rows = 2
    mode = "axis"

    def vector(self) -> np.ndarray:
        v = super().vector()
        d = np.asarray(self.direction, dtype=float)
        d = d / np.linalg.norm(d)
        # c1, c2: an orthonormal pair normal to d with c1 x c2 = d
        other = np.array([1.0, 0.0, 0.0]) if abs(d[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
        c1 = np.cross(d, other)
        c1 /= np.linalg.norm(c1)
        c2 = np.cross(d, c1)
        v[orientation_kernels.ORIENT_KIND] = orientation_kernels.ORIENTATION_AXIS
        a = np.asarray(self.axis, dtype=float)
        axis = orientation_kernels.ORIENT_AXIS
        v[axis:axis + 3] = a / np.linalg.norm(a)
        v[orientation_kernels.ORIENT_DIRECTION:orientation_kernels.ORIENT_DIRECTION + 3] = d
        v[orientation_kernels.ORIENT_BASIS:orientation_kernels.ORIENT_BASIS + 3] = c1
        v[orientation_kernels.ORIENT_BASIS + 3:orientation_kernels.ORIENT_BASIS + 6] = c2
        return v


#: The task type of each ``mode`` but ``free``.
_TASKS = {"full": FullOrientation, "axis": AxisOrientation}
