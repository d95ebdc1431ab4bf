"""The plant kinds of a scenario, each a typed config part.

A scenario's ``plant:`` holds one of three dataclasses, chosen in YAML by its tag (as
Drake's ``hardware_sim`` chooses a model driver)::

    plant: !DynamicPlantConfig {}           # Eq. 7, perfect rolling (the default)
    plant: !KinematicPlantConfig {}         # velocity-controlled robot, z = z_ref
    plant: !ContactPlantConfig              # Drake's MultibodyPlant with contact
      plant_config: {time_step: 0.001, contact_model: point,
                     discrete_contact_approximation: sap}
      friction: 1.0

Each kind owns its settings, its checks (:meth:`check`), how it is added to a builder
(:meth:`add_to_builder`), how the controller drives it (:meth:`controller_options`,
:meth:`connect`), what it logs beyond the common signals (:meth:`log_ports`) and what
the run watches on it (:meth:`monitor`).  Adding a kind is one more module here and one
more member of :data:`PlantKind`; nothing else compares plant kinds.
"""

import typing

from .contact import ContactPlantConfig, MultibodyRobot, add_multibody_robot
from .reduced import (
    DynamicPlantConfig,
    JointStops,
    KinematicPlant,
    KinematicPlantConfig,
    MobileManipulatorPlant,
)

__all__ = [
    "ContactPlantConfig",
    "DynamicPlantConfig",
    "JointStops",
    "KinematicPlant",
    "KinematicPlantConfig",
    "MobileManipulatorPlant",
    "MultibodyRobot",
    "PlantKind",
    "add_multibody_robot",
]

#: The plant kinds a scenario's ``plant:`` may hold (the YAML tag is the class name).
PlantKind = typing.Union[DynamicPlantConfig, KinematicPlantConfig, ContactPlantConfig]
