"""The robot model: a differential-drive mobile manipulator read from its file.

- :mod:`.loading`: parsing a URDF/SDFormat file and giving it the package's structure
  (the planar base joint, wheels, arm, locked joints, limits), :class:`RobotConfig`;
- :mod:`.dynamics`: :class:`MobileManipulatorModel`, the kinematics and the reduced
  dynamics of Eq. 7, and the nominal models of a controller (:class:`BodyOverride`).
"""

from .dynamics import BodyOverride, MobileManipulatorModel, solve_spd
from .loading import (
    CoupledJoint,
    LoadedRobot,
    ModelFileWarning,
    RobotConfig,
    default_model_file,
    load_robot,
)

__all__ = [
    "BodyOverride",
    "CoupledJoint",
    "LoadedRobot",
    "MobileManipulatorModel",
    "ModelFileWarning",
    "RobotConfig",
    "default_model_file",
    "load_robot",
    "solve_spd",
]
