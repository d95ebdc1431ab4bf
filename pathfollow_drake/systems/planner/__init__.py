"""The kinematic planner (paper Sec. 5, Eq. 27): :class:`KinematicPlanner` (:mod:`.system`),
its orientation task (:mod:`.orientation`) and its compiled plan (:mod:`.kernels`,
:mod:`.orientation_kernels`)."""

from .orientation import AxisOrientation, FullOrientation, OrientationConfig, OrientationTask
from .system import KinematicPlanner, desired_profile, plan_table

__all__ = ["AxisOrientation", "FullOrientation", "KinematicPlanner", "OrientationConfig",
           "OrientationTask", "desired_profile", "plan_table"]
