"""Scenarios: everything a closed-loop run needs, as dataclasses loadable from YAML.

- :mod:`.scenario`: :class:`Scenario`, its fields and checks;
- :mod:`.sections`: the sections it is made of (path, desired profile, gains,
  controller, nominal model, disturbance) and :func:`make_path`;
- :mod:`.loading`: :func:`load_scenario` (a name from ``scenarios.yaml``, a YAML file or
  YAML text) and :func:`list_scenarios`;
- :mod:`.legacy`: the deprecated forms that still load, with one warning line.
"""

from .legacy import ContactConfig, ScenarioDeprecationWarning, SimulationConfig
from .loading import list_scenarios, load_scenario, load_typed
from .scenario import Scenario, check_finite, check_simulator_config
from .sections import (
    ChainPiece,
    ControllerConfig,
    DesiredConfig,
    DisturbanceConfig,
    GainsConfig,
    NominalConfig,
    PathConfig,
    default_simulator_config,
    make_path,
)

__all__ = [
    "ChainPiece",
    "ContactConfig",
    "ControllerConfig",
    "DesiredConfig",
    "DisturbanceConfig",
    "GainsConfig",
    "NominalConfig",
    "PathConfig",
    "Scenario",
    "ScenarioDeprecationWarning",
    "SimulationConfig",
    "check_finite",
    "check_simulator_config",
    "default_simulator_config",
    "list_scenarios",
    "load_scenario",
    "load_typed",
    "make_path",
]
