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

import math
from dataclasses import dataclass, field
from pathlib import Path as FilePath

from pydrake.common.yaml import yaml_load, yaml_load_typed

from . import paths as _paths
from .errors import one_line
from .path_source import DEFAULT_PROJECTION_GAIN
from .limits import LimitsConfig
from .robot import BodyOverride, RobotConfig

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
    "SimulationConfig",
    "list_scenarios",
    "load_scenario",
    "make_path",
]

_NAMED = FilePath(__file__).with_name("scenarios.yaml")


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
    fit any robot: Kk = 100 I3, Kd = 200 I, K = 10 I, Lambda = 0.1 I).
    """

    Kk: list[float] | float | int = field(default_factory=lambda: [100.0] * 3)
    Kd: list[float] | float | int = 200.0
    K: list[float] | float | int = 10.0
    Lambda: list[float] | float | int = 0.1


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
    """How the loop is integrated and watched.

    - ``plant``: "dynamic" (Eq. 7 with the sliding-mode controller), "kinematic"
      (velocity-controlled robot, z = z_ref: Theorem 1) or "multibody" (the robot file
      as a Drake MultibodyPlant with wheel-ground contact, see :class:`ContactConfig`;
      the integrator then only integrates the controller's own state).
    - ``integrator``: a Drake integrator name (runge_kutta2, runge_kutta3, runge_kutta5,
      bogacki_shampine3, radau3, ...); ``fixed_step`` > 0 runs it at that fixed step,
      0 lets it control the error to ``accuracy`` with steps up to ``max_step`` (an
      integrator with an error estimate, e.g. runge_kutta3; ``sgn`` makes error control
      crawl).  Default: RK2 at 1 ms, two derivative evaluations a step.  The stiff
      wheel loop (eigenvalues of ``Q*^-1 Kd`` up to about 1200/s with the paper's gains)
      bounds explicit steps: RK2 and explicit Euler are stable below 2 / 1200 s, RK3
      below 2.5 / 1200 s.  explicit_euler at 1 ms takes half the evaluations, with more
      chattering; ``benchmarks/bench_simulation.py --sweep`` compares it and RK3 at 1,
      1.5 and 2 ms with the default.
    - ``min_singularity_margin``: stop when ``1 - k1 d2 - k2 d3`` falls below it;
      ``min_sigma_L``: stop when the smallest singular value of L falls below it.
    """

    plant: str = "dynamic"
    integrator: str = "runge_kutta2"
    fixed_step: float = 1e-3
    accuracy: float = 1e-6
    max_step: float = 1e-2
    min_singularity_margin: float = 0.05
    min_sigma_L: float = 1e-6


@dataclass
class ContactConfig:
    """The contact plant of ``simulation.plant: multibody`` (Drake's MultibodyPlant).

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


@dataclass
class Scenario:
    """A closed-loop run.  Defaults: the paper's simulation study (Sec. 7).

    - ``name``; ``duration`` in s (20 s in the paper).
    - ``model_file``: robot model ("" = the package's ``models/`` robot; a relative path
      in a scenario file is relative to that file); ``robot`` names its parts (and may
      give ``wheel_radius`` and ``locked_joints``).
    - ``q0``, ``z0``: initial state (Eq. 53: x = 0.5, q1 = pi/4, q2 = 0.5, q3 = -pi/2);
      ``z0`` left out is zero (of the model's size).
    - ``path``, ``desired``, ``gains``, ``controller``, ``nominal``, ``simulation``,
      ``contact`` (the contact plant of ``simulation.plant: multibody``): see their classes;
      ``disturbance``: see :class:`DisturbanceConfig`.
    - ``limits``: effort, velocity and position limits in the loop
      (:class:`~pathfollow_drake.limits.LimitsConfig`): on by default where the model
      file has limits, with per-joint overrides; the package's robot file has none.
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
    simulation: SimulationConfig = field(default_factory=SimulationConfig)
    limits: LimitsConfig = field(default_factory=LimitsConfig)
    contact: ContactConfig = field(default_factory=ContactConfig)
    disturbance: DisturbanceConfig = field(default_factory=DisturbanceConfig)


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
    name = getattr(value, "name", None)
    if isinstance(name, str) and (not name or name in (".", "..") or "/" in name
                                  or "\\" in name or "\0" in name):
        raise ValueError(f"{kind} {text}: name '{name}' must be a name, not a path "
                         "(it names the output folder)")
    return value, path


def load_scenario(name_or_path) -> Scenario:
    """A named scenario (``paper``, ``paper-ideal``, ...) or a YAML file of a Scenario.

    Raises ``ValueError`` with a one-line message for an unknown name, a missing or
    malformed file, or an unknown field.
    """
    if isinstance(name_or_path, Scenario):
        return name_or_path
    scenario, path = load_typed(Scenario, _NAMED, str(name_or_path), "scenario")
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
