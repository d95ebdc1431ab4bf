"""Scenarios: everything a closed-loop run needs, as dataclasses loadable from YAML.

The defaults of every field are the paper's simulation study (Sec. 7);
the named scenarios live in ``scenarios.yaml`` beside this module.  A user scenario is a
YAML file with the same fields (any field left out keeps its default)::

    name: my-run
    duration: 10.0
    path: {type: Helix, center: [1.2, 0.0, 0.3], radius: 0.3, pitch: 0.1, turns: 2}
    gains: {Kk: [50, 50, 50]}
    nominal:
      overrides: [{body: link3, mass: 25.0}]
      drop_gravity: true
"""

import copyreg
import dataclasses
import math
import warnings
from dataclasses import dataclass, field
from pathlib import Path as FilePath

import numpy as np
from pydrake.common.yaml import yaml_load, yaml_load_typed
from pydrake.multibody.plant import MultibodyPlantConfig
from pydrake.systems.analysis import SimulatorConfig

from . import paths as _paths
from .errors import one_line
from .path_source import DEFAULT_PROJECTION_GAIN
from .laws import PAPER_K, PAPER_KD, PAPER_KK, PAPER_LAMBDA
from .limits import LimitsConfig
from .orientation import OrientationConfig
from .plants import ContactPlantConfig, DynamicPlantConfig, KinematicPlantConfig, PlantKind
from .robot import BodyOverride, RobotConfig
from .yaml_files import check_name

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
    "list_scenarios",
    "load_scenario",
    "make_path",
]

_NAMED = FilePath(__file__).with_name("scenarios.yaml")


def _drake_config(cls, fields: dict):
    return cls(**fields)


def _reduce_drake_config(config):
    """Pickle a Drake config struct by its fields: Drake's bindings do not pickle
    ``SimulatorConfig`` or ``MultibodyPlantConfig``, and a scenario travels to Dask
    workers by pickle."""
    cls = type(config)
    return _drake_config, (cls, {f.name: getattr(config, f.name) for f in cls.__fields__})


for _cls in (SimulatorConfig, MultibodyPlantConfig):
    copyreg.pickle(_cls, _reduce_drake_config)


@dataclass
class ChainPiece:
    """One piece of a Chain path, in the frame at the end of the previous piece:
    ``{type: Line, length}``, ``{type: Arc, radius, angle, turn}`` or ``{type: Helix,
    radius, pitch, turns, turn}``; ``turn`` is left, right, up, down or an angle about
    the tangent (see :class:`~pathfollow_drake.paths.Chain`)."""

    type: str = "Line"
    length: float | None = None
    radius: float | None = None
    angle: float | None = None
    turn: float | str | None = None
    pitch: float | None = None
    turns: float | None = None


@dataclass
class PathConfig:
    """The desired path.

    ``type`` is one of StraightLine (r0, direction[, length]), CircularArc (center,
    radius, normal, start_angle, sweep), Helix (center, radius, pitch, turns[, axis,
    start_angle]), SplinePath (waypoints[, bc_type]) or Chain (start, heading, pieces: a
    list of :class:`ChainPiece`); ``normal_angle`` rotates the initial Bishop normal.
    Default: the paper's line, Eq. 54.
    """

    type: str = "StraightLine"
    r0: list[float] = field(default_factory=lambda: [1.0, 0.1, 0.15])
    direction: list[float] = field(default_factory=lambda: [1.0, 1.0, 0.05])
    length: float | None = None
    center: list[float] | None = None
    radius: float | None = None
    normal: list[float] | None = None
    start_angle: float | None = None
    sweep: float | None = None
    pitch: float | None = None
    turns: float | None = None
    axis: list[float] | None = None
    waypoints: list[list[float]] | None = None
    bc_type: str | None = None
    normal_angle: float = 0.0
    start: list[float] | None = None
    heading: list[float] | None = None
    pieces: list[ChainPiece] | None = None


@dataclass
class DesiredConfig:
    """Desired profile xi_d(t) = (s0 + speed t, d2, d3) (Eq. 55); on a finite path
    s_d stops smoothly at the end over ``stop_time`` seconds."""

    speed: float = 0.1
    d2: float = 0.0
    d3: float = 0.0
    stop_time: float = 2.0


@dataclass
class GainsConfig:
    """Diagonal gains (paper Sec. 7.2): Kk (3), Kd, K, Lambda (one per velocity).

    Each is a list of diagonal entries or one number for every entry (so the defaults
    fit any robot: Kk = 100 I3, Kd = 200 I, K = 10 I, Lambda = 0.1 I).  ``auto: true``
    computes them for the robot, its plant and step (``bandwidth``, rad/s; 0: 30), those
    given here (other than their defaults) kept (:mod:`pathfollow_drake.gains`).
    """

    Kk: list[float] | float | int = field(default_factory=lambda: [PAPER_KK] * 3)
    Kd: list[float] | float | int = PAPER_KD
    K: list[float] | float | int = PAPER_K
    Lambda: list[float] | float | int = PAPER_LAMBDA
    auto: bool = False
    bandwidth: float = 0.0

    def check(self, nz: int) -> None:
        """ValueError naming the first gain of the wrong size or sign (``nz`` velocities)."""
        from .laws import as_gain_matrix

        if not self.bandwidth >= 0:
            raise ValueError(f"gains.bandwidth must be >= 0, got {self.bandwidth}")
        for name, size in (("Kk", 3), ("Kd", nz), ("K", nz), ("Lambda", nz)):
            value = getattr(self, name)
            if isinstance(value, str) or (isinstance(value, list)
                                          and any(isinstance(v, str) for v in value)):
                raise ValueError(f"gains.{name} must be numbers, got {value!r} (YAML reads "
                                 "a number like 1e7 as text: write 1.0e7)")
            if np.ndim(value) == 1 and len(value) != size:  # or one number for every entry
                raise ValueError(f"gains.{name} must have {size} entries, got {len(value)}")
            as_gain_matrix(value, size, f"gains.{name}", allow_zero=name == "K")


@dataclass
class ControllerConfig:
    """Sliding-mode options: ``boundary_layer`` 0 = the paper's sgn, phi > 0 =
    sat(sigma / phi); ``sample_rate`` 0 = continuous time (the paper), else Hz;
    ``hold`` (with a sample rate): hold the control between samples, or (false)
    evaluate the law whenever the plant reads it, with ``e`` sampled (the contact plant:
    one evaluation per plant step, not one step late).
    ``projection_gain``: ``gamma`` (1/s) of the path source's stabilised Eq. 20,
    ``s' = (T^T p' + gamma d1) / (1 - k1 d2 - k2 d3)``; 0 = Eq. 20 as written."""

    boundary_layer: float = 0.0
    sample_rate: float = 0.0
    hold: bool = True
    projection_gain: float = DEFAULT_PROJECTION_GAIN

    def check(self) -> None:
        """ValueError naming the first bad field."""
        for name in ("boundary_layer", "sample_rate", "projection_gain"):
            if not getattr(self, name) >= 0:
                raise ValueError(f"controller.{name} must be >= 0, got {getattr(self, name)}")

    @property
    def sample_period(self) -> float | None:
        """``1 / sample_rate``, or None for the continuous-time law."""
        return 1.0 / self.sample_rate if self.sample_rate > 0 else None


@dataclass
class NominalConfig:
    """The controller's model of the robot (paper Sec. 7.2); default: exact."""

    overrides: list[BodyOverride] = field(default_factory=list)
    drop_gravity: bool = False
    drop_inertia_entries: list[list[int]] = field(default_factory=list)
    drop_coriolis: bool = False
    drop_damping: bool = False


@dataclass
class SimulationConfig:
    """What the run watches.

    - ``min_singularity_margin``: stop when ``1 - k1 d2 - k2 d3`` falls below it;
      ``min_sigma_L``: stop when the smallest singular value of L falls below it.

    Deprecated fields (still read, with one :class:`ScenarioDeprecationWarning` that
    says what to write instead): ``plant`` ("dynamic", "kinematic", "multibody": now
    the scenario's ``plant:`` kind) and ``integrator``, ``fixed_step``, ``accuracy``,
    ``max_step`` (now the scenario's ``simulator:``, Drake's ``SimulatorConfig``:
    ``integration_scheme``; ``max_step_size`` with ``use_error_control: false`` for a
    fixed step, or ``use_error_control: true``, ``accuracy`` and ``max_step_size``).
    """

    min_singularity_margin: float = 0.05
    min_sigma_L: float = 1e-6
    plant: str | None = None
    integrator: str | None = None
    fixed_step: float | None = None
    accuracy: float | None = None
    max_step: float | None = None

    def check(self) -> None:
        """ValueError naming the first bad field."""
        for name in ("min_singularity_margin", "min_sigma_L"):
            if not getattr(self, name) >= 0:
                raise ValueError(f"simulation.{name} must be >= 0, got {getattr(self, name)}")


def default_simulator_config() -> SimulatorConfig:
    """The loop's integrator: RK2 at a fixed 1 ms step, two derivative evaluations a step.

    The stiff wheel loop (eigenvalues of ``Q*^-1 Kd`` up to about 1200/s with the paper's
    gains) bounds explicit steps: RK2 and explicit Euler are stable below 2 / 1200 s, RK3
    below 2.5 / 1200 s.  ``use_error_control: true`` controls the error to ``accuracy``
    with steps up to ``max_step_size`` (an integrator with an error estimate, e.g.
    runge_kutta3; ``sgn`` makes error control crawl).
    """
    return SimulatorConfig(integration_scheme="runge_kutta2", max_step_size=1e-3,
                           accuracy=1e-6, use_error_control=False)


@dataclass
class ContactConfig:
    """Deprecated: the contact plant's settings of the old ``contact:`` section, read with
    ``simulation: {plant: multibody}``.  Write ``plant: !ContactPlantConfig {...}``
    instead (:class:`~pathfollow_drake.plants.ContactPlantConfig`: ``time_step``,
    ``contact_model`` and ``discrete_solver`` go into its ``plant_config``, Drake's
    ``MultibodyPlantConfig``, as ``time_step``, ``contact_model`` and
    ``discrete_contact_approximation``; the other fields keep their names).

    - ``time_step``: the discrete plant's step, s.  With the law evaluated at every step
      ``Kd_wheel time_step / I_wheel`` must stay below 2 (below 1 for a controller
      sampled at ``controller.sample_rate``): a run checks it first.
    - ``friction``: Coulomb coefficient of the ground (and of wheels made from the
      wheel radius); Drake combines it with the file's wheel friction.
    - ``contact_model``: "point", "hydroelastic_with_fallback" or "hydroelastic";
      ``discrete_solver``: "sap", "similar", "lagged" or "tamsi".
    - ``ground_stiffness``: point-contact stiffness of the floor, N/m (in series with
      the file's ``drake:point_contact_stiffness`` of each tyre); the robot sinks in by
      its weight over the combined stiffness and its wheels roll on a radius smaller by
      about half of that than the model's ``R``.
    - ``casters``: ``[x, y, radius, lift]`` of frictionless caster spheres on the base,
      used only when the model file has no ``<collision>`` geometry (then the wheels
      are cylinders of the model's wheel radius).
    - ``max_tilt``: stop when the base's roll or pitch exceeds it, rad;
      ``max_wheel_lift``: stop when a wheel axle rises that far above its rolling height, m.
    """

    time_step: float = 1e-3
    friction: float = 1.0
    contact_model: str = "point"
    discrete_solver: str = "sap"
    ground_stiffness: float = 1e8
    casters: list[list[float]] = field(default_factory=list)
    max_tilt: float = 0.3
    max_wheel_lift: float = 0.01


@dataclass
class DisturbanceConfig:
    """A bounded sinusoidal disturbance on the plant's generalized forces, one entry per
    velocity (z order): ``amplitude[i] sin(2 pi frequency[i] t + phase[i])`` (N m or N),
    added through the plant's ``disturbance`` input.  Empty ``amplitude``: none."""

    amplitude: list[float] = field(default_factory=list)
    frequency: list[float] = field(default_factory=list)
    phase: list[float] = field(default_factory=list)

    def check(self, nz: int) -> None:
        """ValueError naming the first entry of the wrong size (``nz`` velocities)."""
        if not self.amplitude:
            return
        for name in ("amplitude", "frequency", "phase"):
            value = getattr(self, name)
            if name != "amplitude" and not value:
                continue  # frequency and phase default to zeros
            if len(value) != nz:
                raise ValueError(f"disturbance.{name} must be {nz} numbers, got {list(value)}")


class ScenarioDeprecationWarning(FutureWarning):
    """A scenario written in a deprecated form: it still runs; the message says what to
    write instead."""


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
      (:class:`~pathfollow_drake.orientation.OrientationConfig`; default ``mode: free``,
      the end-effector's position alone).
    - ``limits``: effort, velocity and position limits in the loop
      (:class:`~pathfollow_drake.limits.LimitsConfig`): on by default where the model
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


#: The deprecated integrator fields of ``simulation:`` and their old defaults.
_OLD_INTEGRATOR = {"integrator": "runge_kutta2", "fixed_step": 1e-3, "accuracy": 1e-6,
                   "max_step": 1e-2}
_OLD_PLANTS = {"dynamic": DynamicPlantConfig, "kinematic": KinematicPlantConfig,
               "multibody": ContactPlantConfig}


def _migrate(scenario: Scenario) -> None:
    """Translate the deprecated ``simulation: {plant, integrator, fixed_step, accuracy,
    max_step}`` and ``contact:`` forms into ``plant`` and ``simulator`` (in place), with
    one warning line naming what to write instead.  Idempotent: the deprecated fields are
    cleared."""
    sim, notes = scenario.simulation, []
    cleared = {}  # the deprecated fields, cleared in a copy (the section may be shared)
    if sim.plant is not None:
        kind = _OLD_PLANTS.get(sim.plant)
        if kind is None:
            raise ValueError(f"simulation.plant must be 'dynamic', 'kinematic' or 'multibody'"
                             f" (deprecated; write plant: !DynamicPlantConfig {{}}, ...), "
                             f"got '{sim.plant}'")
        if not isinstance(scenario.plant, kind):
            scenario.plant = kind()
        notes.append(f"'simulation: {{plant: {sim.plant}}}' is now 'plant: !{kind.__name__} {{}}'")
        cleared["plant"] = None
    if scenario.contact is not None:
        if isinstance(scenario.plant, ContactPlantConfig):
            scenario.plant = ContactPlantConfig.from_contact_config(scenario.contact)
        notes.append("'contact: {time_step, contact_model, discrete_solver, ...}' is now "
                     "'plant: !ContactPlantConfig {plant_config: {time_step, contact_model, "
                     "discrete_contact_approximation}, friction, ...}'")
        scenario.contact = None
    given = {name: getattr(sim, name) for name in _OLD_INTEGRATOR if getattr(sim, name) is not None}
    if given:
        old = scenario.simulator  # the fields not given keep what the simulator says
        values = {"integrator": old.integration_scheme, "accuracy": old.accuracy,
                  "fixed_step": 0.0 if old.use_error_control else old.max_step_size,
                  "max_step": old.max_step_size if old.use_error_control
                  else _OLD_INTEGRATOR["max_step"], **given}
        fixed = values["fixed_step"]
        scenario.simulator = SimulatorConfig(
            integration_scheme=values["integrator"], accuracy=values["accuracy"],
            use_error_control=not fixed > 0,
            max_step_size=fixed if fixed > 0 else values["max_step"],
            start_time=old.start_time, target_realtime_rate=old.target_realtime_rate,
            publish_every_time_step=old.publish_every_time_step)
        notes.append(f"'simulation: {{{', '.join(given)}}}' is now 'simulator: "
                     "{integration_scheme, max_step_size, use_error_control, accuracy}' "
                     "(Drake's SimulatorConfig)")
        cleared.update({name: None for name in given})
    if cleared:
        scenario.simulation = dataclasses.replace(sim, **cleared)
    if notes:
        warnings.warn(f"scenario '{scenario.name}' uses a deprecated form: "
                      + "; ".join(notes), ScenarioDeprecationWarning, stacklevel=4)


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


def list_scenarios() -> list[str]:
    """Names of the scenarios shipped with the package."""
    return list(yaml_load(filename=str(_NAMED)).keys())



def load_typed(schema, named_file, text: str, kind: str):
    """An object of dataclass ``schema``: the entry ``text`` of the YAML file
    ``named_file`` (the package's named ones), or the YAML file ``text``.

    Returns ``(object, path)`` with ``path`` the file read (None for a named entry).
    Raises ``ValueError`` with one line, naming the ``kind`` ("scenario", "study") and
    the file, for an unknown name, a missing, malformed, binary or too large file
    (:data:`~pathfollow_drake.yaml_files.MAX_FILE_BYTES`, refused before reading it),
    an unknown field, a value that does not fit its field (the field named), or a
    ``name`` that is a path rather than a name.
    """
    from .yaml_files import check_text_file, locate_field

    names = list(yaml_load(filename=str(named_file)).keys())
    path = None
    try:
        if text in names:
            value = yaml_load_typed(schema=schema, filename=str(named_file), child_name=text)
        else:
            path = FilePath(text)
            if path.suffix.lower() not in (".yaml", ".yml"):
                raise ValueError(f"unknown {kind} '{text}' (named: {', '.join(names)};"
                                 " or give a .yaml file)")
            if not path.is_file():
                raise ValueError(f"{kind} file not found: {text}")
            check_text_file(path, kind)
            try:
                value = yaml_load_typed(schema=schema, filename=str(path))
            except Exception as err:  # noqa: BLE001 - yaml and pydrake raise many kinds
                message = one_line(err)
                where = locate_field(schema, path, message)
                raise ValueError(f"cannot read {kind} file {text}: "
                                 + (f"field '{where}': " if where else "") + message) from None
    except ValueError:
        raise
    except OSError as err:
        raise ValueError(f"cannot read {kind} file {text}: {err.strerror or one_line(err)}"
                         ) from None
    except Exception as err:  # noqa: BLE001 - yaml and pydrake raise many kinds
        raise ValueError(f"cannot read {kind} {text}: {one_line(err)}") from None
    if not isinstance(value, schema):
        raise ValueError(f"{kind} {text} is not a mapping of {kind} fields")
    check_name(getattr(value, "name", None), f"{kind} {text}")
    return value, path


def load_scenario(name_or_path) -> Scenario:
    """A named scenario (``paper``, ``paper-ideal``, ...) or a YAML file of a Scenario.

    Raises ``ValueError`` with a one-line message for an unknown name, a missing or
    malformed file, or an unknown field.
    """
    if isinstance(name_or_path, Scenario):
        _migrate(name_or_path)  # deprecated fields set by assignment
        return name_or_path
    scenario, path = load_typed(Scenario, _NAMED, str(name_or_path), "scenario")
    _migrate(scenario)  # the loader sets the fields after construction
    if path is None:
        return scenario
    if scenario.model_file and not FilePath(scenario.model_file).is_absolute():
        # a model file named in a scenario file is found relative to that file
        scenario.model_file = str((path.parent / scenario.model_file).resolve())
    return scenario


_PATH_FIELDS = {
    "StraightLine": ("r0", "direction", "length"),
    "CircularArc": ("center", "radius", "normal", "start_angle", "sweep"),
    "Helix": ("center", "radius", "pitch", "turns", "axis", "start_angle"),
    "SplinePath": ("waypoints", "bc_type"),
    "Chain": ("start", "heading", "pieces"),
}
_REQUIRED = {
    "StraightLine": ("r0", "direction"),
    "CircularArc": ("center", "radius"),
    "Helix": ("center", "radius", "pitch", "turns"),
    "SplinePath": ("waypoints",),
    "Chain": ("start", "heading", "pieces"),
}


def make_path(config: PathConfig) -> _paths.Path:
    """The path object a PathConfig describes."""
    if config.type not in _PATH_FIELDS:
        raise ValueError(f"path type '{config.type}' unknown (one of {', '.join(_PATH_FIELDS)})")
    kwargs = {}
    for name in _PATH_FIELDS[config.type]:
        value = getattr(config, name)
        if value is not None:
            kwargs[name] = value
    missing = [n for n in _REQUIRED[config.type] if n not in kwargs]
    if missing:
        raise ValueError(f"path {config.type} needs {', '.join(missing)}")
    if config.type == "Chain":  # pieces as dicts of the fields given
        kwargs["pieces"] = [{k: v for k, v in vars(piece).items() if v is not None}
                            for piece in config.pieces]
    return getattr(_paths, config.type)(normal_angle=config.normal_angle, **kwargs)
