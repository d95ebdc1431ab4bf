"""Limits in the loop: actuator saturation, rate limits and joint stops.

The paper's study has no limits.  This module holds what the loop needs when a robot has
them, as data (the systems read it):

- :class:`LimitsConfig`, the scenario's ``limits:`` section (:class:`LimitOptions`, how
  the loop uses the limits, and per-joint :class:`JointLimitOverride` entries), and
  :class:`JointLimits`, the limits in the package's coordinates (``position`` over q,
  ``velocity`` and ``effort`` over z) after merging the model file's limits with the
  scenario's overrides (:func:`resolve_limits`), with the same :class:`LimitOptions`;
- :func:`saturate`, the actuator: ``tau = clip(tau_command, -effort, effort)``;
- the limits as the compiled planner takes them are the planner's
  (:func:`pathfollow_drake.systems.planner.plan_table`).
"""

from dataclasses import dataclass, field

import numpy as np

from ..common.errors import one_line

__all__ = [
    "JointLimitOverride",
    "JointLimits",
    "LimitOptions",
    "LimitsConfig",
    "resolve_limits",
    "saturate",
]


#: The base speed (m/s) that weights wheels without a velocity limit: ``BASE_SPEED / R``.
BASE_SPEED = 1.0


def _invalid(message: str) -> ValueError:
    return ValueError(one_line(message))


@dataclass
class JointLimitOverride:
    """One joint's limits as a scenario states them (``None`` keeps the model file's).

    Fields:
        joint: a wheel or arm joint name of the model file (``RobotConfig``).
        effort: largest ``|tau|`` in N m (revolute) or N (prismatic).
        velocity: largest ``|z|`` in rad/s or m/s.
        acceleration: largest deceleration in rad/s^2 or m/s^2 the planner brakes at
            towards a stop (``LimitOptions.brake_time``).
        lower, upper: the joint's stops in rad or m (arm joints).
    """

    joint: str = ""
    effort: float | None = None
    velocity: float | None = None
    acceleration: float | None = None
    lower: float | None = None
    upper: float | None = None

    def check(self) -> None:
        """``ValueError`` (one line) unless the given effort, velocity and acceleration
        are positive and the given stops are numbers with ``lower < upper``."""
        for name in ("effort", "velocity", "acceleration"):
            value = getattr(self, name)
            if value is not None and not value > 0:
                raise _invalid(f"limits: {self.joint} {name} must be positive, got {value}")
        for name in ("lower", "upper"):
            value = getattr(self, name)
            if value is not None and np.isnan(value):
                raise _invalid(f"limits: {self.joint} {name} must be a number, got {value}")
        if self.lower is not None and self.upper is not None and not self.lower < self.upper:
            raise _invalid(f"limits: {self.joint} lower {self.lower} must be below upper "
                           f"{self.upper}")


@dataclass
class LimitOptions:
    """How the loop uses the limits (the options of the ``limits:`` section).

    - ``weighting``: ``velocity`` (default) weights the minimum-norm solution by the
      velocity limits, ``W = diag(v_max)^-2``; ``identity`` is Eq. 27's ``W = I``.
    - ``cost_gain`` (1/s) and ``cost_margin`` (rad or m): the joint-limit cost acts
      within ``cost_margin`` of a stop
      (:func:`~pathfollow_drake.systems.planner.kernels.joint_limit_push`); gain 0 removes it.
    - ``velocity_margin``: progress scaling keeps the planned rates within this fraction
      of the velocity limits (the rest absorbs the lag of ``kappa``).
    - ``kappa_rate`` (1/s): how fast ``kappa`` follows its bound
      (:func:`~pathfollow_drake.systems.planner.kernels.progress_bound`).
    - ``anti_windup``: conditional integration in the sliding-mode controller while an
      actuator saturates.
    - ``reachability``: before the run, check that the path is within the arm's reach
      over its stops (:mod:`pathfollow_drake.run.reachability`): ``refuse`` (default) an
      unreachable path with one line, ``warn`` and run, or ``off``.
    - ``stall_time`` (s): stop the run (``SimulationStalled``, with the partial result)
      when the progress ``kappa`` stays below 1e-3 this long.
    - ``brake_time`` (s): the planner's hard bound on a joint's rate towards a stop is
      its distance to the stop over this time (it brakes over the last
      ``v_max brake_time`` before the stop and never passes it), and for a joint with an
      acceleration limit ``a`` (the model file's ``drake:acceleration`` or the
      override's ``acceleration``) also ``sqrt(2 a d)``, the rate it can stop from
      within the distance ``d`` braking at ``a``
      (:func:`~pathfollow_drake.systems.planner.kernels.stop_bound`); ``hard_stops: false``
      leaves the stops to the joint-limit cost alone (soft: a joint can pass them).
    """

    weighting: str = "velocity"
    cost_gain: float = 5.0
    cost_margin: float = 0.1
    velocity_margin: float = 0.95
    kappa_rate: float = 50.0
    anti_windup: bool = True
    reachability: str = "refuse"
    stall_time: float = 1.0
    brake_time: float = 0.1
    hard_stops: bool = True

    def check(self) -> None:
        """``ValueError`` (one line) naming the first option out of its range."""
        if self.weighting not in ("velocity", "identity"):
            raise _invalid(f"limits.weighting must be 'velocity' or 'identity', "
                           f"got '{self.weighting}'")
        for name in ("cost_gain", "cost_margin", "kappa_rate"):
            value = getattr(self, name)
            if not (np.isfinite(value) and value >= 0) or (name != "cost_gain" and value == 0):
                kind = ">= 0" if name == "cost_gain" else "positive"
                raise _invalid(f"limits.{name} must be {kind}, got {value}")
        if not (0 < self.velocity_margin <= 1):
            raise _invalid(f"limits.velocity_margin must be in (0, 1], got "
                           f"{self.velocity_margin}")
        if self.reachability not in ("refuse", "warn", "off"):
            raise _invalid(f"limits.reachability must be 'refuse', 'warn' or 'off', got "
                           f"'{self.reachability}'")
        if not self.stall_time > 0:
            raise _invalid(f"limits.stall_time must be positive, got {self.stall_time}")
        if not self.brake_time > 0:
            raise _invalid(f"limits.brake_time must be positive, got {self.brake_time}")

    def limit_options(self) -> "LimitOptions":
        """These options alone, as a :class:`LimitOptions` (numbers as floats)."""
        return LimitOptions(self.weighting, float(self.cost_gain), float(self.cost_margin),
                            float(self.velocity_margin), float(self.kappa_rate),
                            bool(self.anti_windup), self.reachability, float(self.stall_time),
                            float(self.brake_time), bool(self.hard_stops))


@dataclass
class LimitsConfig(LimitOptions):
    """The scenario's ``limits:`` section: the :class:`LimitOptions` fields and

    - ``enforce``: use the limits (default); ``false`` switches all of it off (the
      loop is then exactly the unlimited one, whatever the model file says).
    - ``joints``: per-joint overrides (:class:`JointLimitOverride`) of the model file.

    :meth:`check` checks the section (the options and every override).
    """

    enforce: bool = True
    joints: list[JointLimitOverride] = field(default_factory=list)

    def check(self) -> None:
        """``ValueError`` (one line) naming the first bad option or override."""
        super().check()
        for item in self.joints:
            item.check()


def _option(name: str):
    return property(lambda self: getattr(self.options, name),
                    doc=f"``options.{name}`` (:class:`LimitOptions`).")


@dataclass
class JointLimits:
    """Limits in the package's coordinates, ``inf`` where there is none.

    ``lower``, ``upper`` over q; ``velocity``, ``effort`` over z; ``options`` how the loop
    uses them (:class:`LimitOptions`, whose fields are also read-only attributes here);
    the names of q and the joint names over z (for figures).  ``has_*`` say whether any
    entry is finite.
    """

    lower: np.ndarray
    upper: np.ndarray
    velocity: np.ndarray
    effort: np.ndarray
    options: LimitOptions = field(default_factory=LimitOptions)
    #: the largest deceleration towards a stop over z (``inf``: none; not given: none)
    acceleration: np.ndarray | None = None
    q_names: list[str] = field(default_factory=list)
    joint_names: list[str] = field(default_factory=list)
    #: the rates that weight joints without a velocity limit (``n_z``, ``nan`` where a
    #: joint has one or none is derived): see :meth:`W_inverse`
    weight_rates: np.ndarray | None = None

    def __post_init__(self):
        self.acceleration = (np.full(np.shape(self.velocity), np.inf)
                             if self.acceleration is None
                             else np.asarray(self.acceleration, dtype=float))

    weighting = _option("weighting")
    cost_gain = _option("cost_gain")
    cost_margin = _option("cost_margin")
    velocity_margin = _option("velocity_margin")
    kappa_rate = _option("kappa_rate")
    anti_windup = _option("anti_windup")
    reachability = _option("reachability")
    stall_time = _option("stall_time")
    brake_time = _option("brake_time")
    hard_stops = _option("hard_stops")

    @property
    def has_effort(self) -> bool:
        """Whether any actuator has an effort limit."""
        return bool(np.any(np.isfinite(self.effort)))

    @property
    def has_velocity(self) -> bool:
        """Whether any joint has a velocity limit."""
        return bool(np.any(np.isfinite(self.velocity)))

    @property
    def has_position(self) -> bool:
        """Whether any coordinate has a stop."""
        return bool(np.any(np.isfinite(self.lower)) or np.any(np.isfinite(self.upper)))

    @property
    def plans(self) -> bool:
        """Whether the planner needs the limits (velocity limits or joint stops)."""
        return self.has_velocity or self.has_position

    @property
    def any(self) -> bool:
        """Whether there is any limit at all."""
        return self.has_effort or self.plans

    def W_inverse(self) -> np.ndarray:
        """Diagonal of ``W^-1`` (Eq. 27 weighted): ``v_max^2``.  A joint without a limit
        is weighted by its rate in ``weight_rates`` (the wheels: a base speed of
        :data:`BASE_SPEED` over the wheel radius, see :func:`resolve_limits`), else as
        fast as the fastest limited joint; ones without any limit or with ``weighting:
        identity``."""
        v = self.velocity
        finite = np.isfinite(v)
        if self.weighting == "identity" or not finite.any():
            return np.ones(v.size)
        rates = np.where(finite, v, v[finite].max())
        if self.weight_rates is not None:
            derived = ~finite & np.isfinite(self.weight_rates)
            rates = np.where(derived, self.weight_rates, rates)
        return rates ** 2


def _joint_indices(model) -> dict[str, tuple[int, int]]:
    """Joint name -> (index in q, index in z) for the wheels and the arm."""
    cfg = model.config
    names = [*cfg.wheel_joints, *cfg.arm_joints]
    return {name: (3 + k, k) for k, name in enumerate(names)}


def resolve_limits(model, config: LimitsConfig | None) -> JointLimits | None:
    """The model's limits with the scenario's overrides, or ``None`` when there are none
    to enforce (no finite limit, or ``enforce: false``); ``config`` checked first
    (:meth:`LimitsConfig.check`)."""
    config = config if config is not None else LimitsConfig()
    if not config.enforce:
        return None
    config.check()
    lower, upper = (np.array(a, dtype=float) for a in model.position_limits)
    velocity = np.array(model.velocity_limits, dtype=float)
    acceleration = np.array(model.acceleration_limits, dtype=float)
    effort = np.array(model.effort_limits, dtype=float)
    index = _joint_indices(model)
    for item in config.joints:
        if item.joint not in index:
            raise _invalid(f"limits: unknown joint '{item.joint}' (one of {', '.join(index)})")
        iq, iz = index[item.joint]
        if item.effort is not None:
            effort[iz] = item.effort
        if item.velocity is not None:
            velocity[iz] = item.velocity
        if item.acceleration is not None:
            acceleration[iz] = item.acceleration
        if item.lower is not None:
            lower[iq] = item.lower
        if item.upper is not None:
            upper[iq] = item.upper
        if not lower[iq] < upper[iq]:
            raise _invalid(f"limits: {item.joint} lower {lower[iq]} must be below upper "
                           f"{upper[iq]}")
    names = [*model.config.wheel_joints, *model.config.arm_joints]
    # wheels without a rate limit weigh as the rate of a base driving at BASE_SPEED
    weight_rates = np.full(velocity.size, np.nan)
    wheels = [k for k in range(len(model.config.wheel_joints)) if not np.isfinite(velocity[k])]
    weight_rates[wheels] = BASE_SPEED / model.wheel_radius
    limits = JointLimits(lower, upper, velocity, effort, options=config.limit_options(),
                         acceleration=acceleration, q_names=list(model.q_names),
                         joint_names=names, weight_rates=weight_rates)
    if not limits.any:
        return None
    if wheels and limits.has_velocity and limits.weighting == "velocity":
        import warnings

        from ..common.errors import RunWarning

        warnings.warn(f"no velocity limit for {', '.join(names[k] for k in wheels)}: weighted "
                      f"as {BASE_SPEED / model.wheel_radius:.3g} rad/s, a base speed of "
                      f"{BASE_SPEED:g} m/s (give limits.joints a velocity to change it)",
                      RunWarning, stacklevel=3)
    return limits


def effort_vector(effort_limits, nz: int) -> np.ndarray | None:
    """Checked actuator limits (``nz`` positive numbers, ``inf`` for none), or None when
    there are no limits or none is finite."""
    if effort_limits is None:
        return None
    effort = np.asarray(effort_limits, dtype=float)
    if effort.shape != (nz,) or np.any(np.isnan(effort)) or np.any(effort <= 0):
        raise ValueError(f"effort_limits must be {nz} positive numbers (inf for none)")
    return effort if np.any(np.isfinite(effort)) else None


def saturate(tau, effort) -> np.ndarray:
    """The actuator: each ``tau_i`` clipped to ``[-effort_i, effort_i]``."""
    return np.clip(tau, -effort, effort)
