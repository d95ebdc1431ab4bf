"""Scenarios: everything a closed-loop run needs, as dataclasses loadable from YAML.

The defaults of every field are the paper's simulation study (Sec. 7);
the named scenarios live in ``scenarios.yaml`` (:mod:`.loading`).  A user scenario is a
YAML file with the same fields (any field left out keeps its default)::

    name: my-run
    duration: 10.0
    path: {type: Helix, center: [1.2, 0.0, 0.3], radius: 0.3, pitch: 0.1, turns: 2}
    gains: {Kk: [50, 50, 50]}
    nominal:
      overrides: [{body: link3, mass: 25.0}]
      drop_gravity: true
"""

import dataclasses
import math
from dataclasses import dataclass, field

import numpy as np
from pydrake.systems.analysis import SimulatorConfig

from ..common.yaml_files import check_name
from ..plants import DynamicPlantConfig, PlantKind
from ..robot import RobotConfig
from ..robot.limits import LimitsConfig
from ..systems.planner.orientation import OrientationConfig
from .legacy import ContactConfig, SimulationConfig, _migrate
from .sections import (
    ControllerConfig,
    DesiredConfig,
    DisturbanceConfig,
    GainsConfig,
    NominalConfig,
    PathConfig,
    default_simulator_config,
)

__all__ = ["Scenario", "check_finite", "check_simulator_config"]


@dataclass
class Scenario:
    """A closed-loop run.  Defaults: the paper's simulation study (Sec. 7).

    - ``name``; ``duration`` in s (20 s in the paper).
    - ``model_file``: robot model ("" = the package's ``models/`` robot; a relative path
      in a scenario file is relative to that file); ``robot`` names its parts (and may
      give ``wheel_radius`` and ``locked_joints``).
    - ``q0``, ``z0``: initial state (Eq. 53: x = 0.5, q1 = pi/4, q2 = 0.5, q3 = -pi/2);
      ``z0`` left out is zero (of the model's size).
    - ``plant``: the plant kind, a tagged variant (:mod:`pathfollow_drake.plants`):
      ``!DynamicPlantConfig {}`` (Eq. 7, the default), ``!KinematicPlantConfig {}``
      (z = z_ref) or ``!ContactPlantConfig {...}`` (Drake's MultibodyPlant with
      contact).
    - ``simulator``: Drake's ``SimulatorConfig`` (``integration_scheme``,
      ``max_step_size``, ``use_error_control``, ``accuracy``, ...), applied with
      ``ApplySimulatorConfig``; default :func:`default_simulator_config` (RK2 at a
      fixed 1 ms).  A fixed step must not exceed the log period.
    - ``path``, ``desired``, ``gains``, ``controller``, ``nominal``, ``simulation`` (the
      run's stop thresholds), ``disturbance``: see their classes.
    - ``orientation``: the tool's orientation along the path
      (:class:`~pathfollow_drake.systems.planner.orientation.OrientationConfig`; default ``mode:
      free``,
      the end-effector's position alone).
    - ``limits``: effort, velocity and position limits in the loop
      (:class:`~pathfollow_drake.robot.limits.LimitsConfig`): on by default where the model
      file has limits, with per-joint overrides; the package's robot file has none.
    - ``contact``: deprecated (:class:`ContactConfig`), see ``plant``.

    Deprecated forms (``simulation: {plant: multibody, fixed_step: ...}``, ``contact:``)
    are translated into ``plant`` and ``simulator`` when the scenario is loaded or
    constructed, ``dataclasses.replace`` included, with one
    :class:`ScenarioDeprecationWarning` naming the form to write instead.
    """

    name: str = "custom"
    duration: float = 20.0
    model_file: str = ""
    robot: RobotConfig = field(default_factory=RobotConfig)
    q0: list[float] = field(
        default_factory=lambda: [0.5, 0.0, 0.0, 0.0, 0.0, math.pi / 4, 0.5, -math.pi / 2])
    z0: list[float] | None = None
    path: PathConfig = field(default_factory=PathConfig)
    desired: DesiredConfig = field(default_factory=DesiredConfig)
    gains: GainsConfig = field(default_factory=GainsConfig)
    controller: ControllerConfig = field(default_factory=ControllerConfig)
    nominal: NominalConfig = field(default_factory=NominalConfig)
    plant: PlantKind = field(default_factory=DynamicPlantConfig)
    simulator: SimulatorConfig = field(default_factory=default_simulator_config)
    simulation: SimulationConfig = field(default_factory=SimulationConfig)
    limits: LimitsConfig = field(default_factory=LimitsConfig)
    disturbance: DisturbanceConfig = field(default_factory=DisturbanceConfig)
    orientation: OrientationConfig = field(default_factory=OrientationConfig)
    contact: ContactConfig | None = None

    def __post_init__(self):
        _migrate(self)

    def check(self, model) -> None:
        """ValueError naming the first bad field, for a run of this scenario on ``model``
        (:class:`~pathfollow_drake.robot.MobileManipulatorModel`): every number finite
        (NaN nowhere; inf only where a field says it means "none"), then each section's
        own check, then the plant kind's."""
        check_finite(self)
        if not self.duration > 0:
            raise ValueError(f"duration must be positive, got {self.duration}")
        check_name(self.name, "scenario")
        for name, value, size in (("q0", self.q0, model.nq), ("z0", self.z0, model.nz)):
            if value is None:
                continue  # z0: zeros of the model's size
            if np.shape(value) != (size,):
                raise ValueError(f"{name} must be {size} finite numbers, got {list(value)}")
        self.gains.check(model.nz)
        self.controller.check()
        self.simulation.check()
        self.limits.check()
        self.disturbance.check(model.nz)
        self.orientation.check(model.nz)
        check_simulator_config(self.simulator)
        self.plant.check(self, model)


def check_simulator_config(config: SimulatorConfig) -> None:
    """ValueError naming the first bad field of the ``simulator:`` section."""
    for name in ("max_step_size", "accuracy"):
        if not getattr(config, name) > 0:
            raise ValueError(f"simulator.{name} must be positive, got {getattr(config, name)}")
    if config.target_realtime_rate < 0:
        raise ValueError(f"simulator.target_realtime_rate must be >= 0, got "
                         f"{config.target_realtime_rate}")


#: Fields whose ``inf`` means "no limit" (a joint's limit override).
_INF_ALLOWED = {"effort", "velocity", "lower", "upper"}


def check_finite(config, prefix: str = "") -> None:
    """ValueError naming the first number of a config dataclass (recursively: nested
    configs, lists) that is NaN, or inf where inf means nothing (it means "no limit" in
    a joint's limit override)."""

    def walk(value, name, inf_ok):
        if isinstance(value, bool) or value is None or isinstance(value, str):
            return
        if isinstance(value, (int, float)):
            if math.isnan(value) or (math.isinf(value) and not inf_ok):
                raise ValueError(f"{name} must be a finite number, got {value}")
        elif isinstance(value, (list, tuple)):
            for k, item in enumerate(value):
                walk(item, f"{name}[{k}]", inf_ok)
        elif dataclasses.is_dataclass(value):
            for f in dataclasses.fields(value):
                walk(getattr(value, f.name), f"{name}.{f.name}" if name else f.name,
                     inf_ok or (type(value).__name__ == "JointLimitOverride"
                                and f.name in _INF_ALLOWED))
        elif hasattr(type(value), "__fields__"):  # a Drake config struct
            for f in type(value).__fields__:
                walk(getattr(value, f.name), f"{name}.{f.name}", inf_ok)

    walk(config, prefix, False)
