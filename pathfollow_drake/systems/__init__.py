"""The four blocks of the loop, each a Drake system (paper Secs. 3-6):

- :mod:`.path_source`: :class:`BishopPathSource`, the path's Bishop frame at the
  orthogonal projection of the end-effector (Eqs. 9-25);
- :mod:`.planner`: :class:`KinematicPlanner`, Eq. 27 with its limits and orientation
  task (the compiled plan in :mod:`.planner.kernels`);
- :mod:`.controller`: :class:`SlidingModeController`, Eqs. 31-37 and 34 (the compiled
  law in :mod:`.controller.kernels`);
- :mod:`.path_following`: :class:`PathFollowingController`, the three wired in one
  diagram; :mod:`.gains`: the gains of both levels.
"""

from .controller import ContinuousLaw, SampledIntegralLaw, SlidingModeController, ZeroOrderHoldLaw
from .gains import ControllerGains, Gains
from .path_following import PathFollowingController, ProjectionOptions, VelocityCommand
from .path_source import BishopPathSource
from .planner import (
    AxisOrientation,
    FullOrientation,
    KinematicPlanner,
    OrientationConfig,
    OrientationTask,
    desired_profile,
)

__all__ = [
    "AxisOrientation",
    "BishopPathSource",
    "ContinuousLaw",
    "ControllerGains",
    "FullOrientation",
    "Gains",
    "KinematicPlanner",
    "OrientationConfig",
    "OrientationTask",
    "PathFollowingController",
    "ProjectionOptions",
    "SampledIntegralLaw",
    "SlidingModeController",
    "VelocityCommand",
    "ZeroOrderHoldLaw",
    "desired_profile",
]
