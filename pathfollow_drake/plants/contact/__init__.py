"""The contact plant: the robot file as Drake's discrete ``MultibodyPlant`` with
wheel-ground contact (SAP), behind the ports of the reduced plant.

- :mod:`.config`: :class:`ContactPlantConfig` (``plant: !ContactPlantConfig``) and
  :func:`add_multibody_robot`;
- :mod:`.robot`: :class:`MultibodyRobot`, the plant, its actuators and its logs;
- :mod:`.geometry`: wheels, casters, supports and the ground;
- :mod:`.adapter` and :mod:`.kernels`: the plant's state in the package's coordinates;
- :mod:`.wheel_loop`: the explicit wheel loop's stability check;
- :mod:`.tipping`: the run's check that the base stays upright on its wheels.
"""

from .config import CONTACT_MODELS, ContactPlantConfig, add_multibody_robot, check_contact_config
from .robot import MultibodyRobot
from .tipping import TippingMonitor, tipping_message
from .wheel_loop import WHEEL_LOOP_BOUND, check_wheel_loop, wheel_spin_inertia

__all__ = [
    "CONTACT_MODELS",
    "ContactPlantConfig",
    "MultibodyRobot",
    "TippingMonitor",
    "WHEEL_LOOP_BOUND",
    "add_multibody_robot",
    "check_contact_config",
    "check_wheel_loop",
    "tipping_message",
    "wheel_spin_inertia",
]
