"""The sections of a scenario, each a dataclass loadable from YAML: the path (and
:func:`make_path`, the path it describes), the desired profile, the gains, the
controller's options, the controller's model of the robot, the disturbance, and the
default of Drake's ``SimulatorConfig``.
"""

import copyreg
from dataclasses import dataclass, field

from pydrake.multibody.plant import MultibodyPlantConfig
from pydrake.systems.analysis import SimulatorConfig

from .. import paths as _paths
from ..robot import BodyOverride
from ..systems.gains import Gains
from ..systems.path_source import DEFAULT_PROJECTION_GAIN

__all__ = ["ChainPiece", "ControllerConfig", "DesiredConfig", "DisturbanceConfig", "GainsConfig",
           "NominalConfig", "PathConfig", "default_simulator_config", "make_path"]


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
class GainsConfig(Gains):
    """The scenario's ``gains:``: the fields of :class:`~pathfollow_drake.systems.gains.Gains`
    (``Kk`` (3), ``Kd``, ``K``, ``Lambda`` (one per velocity), paper Sec. 7.2), each a list
    of diagonal entries or one number for every entry, and ``auto: true``, which computes
    them for the robot, its plant and step (``bandwidth``, rad/s; 0: 30), those given here
    (other than their defaults) kept (:mod:`pathfollow_drake.run.auto_gains`).
    """

    auto: bool = False
    bandwidth: float = 0.0

    def check(self, nz: int) -> None:
        """ValueError naming the first gain of the wrong size or sign (``nz`` velocities)."""
        if not self.bandwidth >= 0:
            raise ValueError(f"gains.bandwidth must be >= 0, got {self.bandwidth}")
        super().check(nz)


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
