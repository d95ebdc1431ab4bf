"""The contact plant's config part, ``plant: !ContactPlantConfig {...}``: its settings, its
checks, and how it is added to a builder, driven and watched (the plant kinds' interface,
:mod:`pathfollow_drake.plants`)."""

import math
from dataclasses import dataclass, field

import numpy as np
from pydrake.multibody.plant import MultibodyPlantConfig

from ...common.drake_version import DISCRETE_CONTACT_APPROXIMATIONS
from ...robot import MobileManipulatorModel
from ...systems.gains import as_gain_matrix
from ..reduced import _positive
from .robot import MultibodyRobot
from .tipping import TippingMonitor
from .wheel_loop import check_wheel_loop

__all__ = ["CONTACT_MODELS", "ContactPlantConfig", "add_multibody_robot", "check_contact_config"]

CONTACT_MODELS = ("point", "hydroelastic_with_fallback", "hydroelastic")


def _default_multibody_config() -> MultibodyPlantConfig:
    # outputs from the current state (use_sampled_output_ports=False): the plant's step is
    # then a plain discrete update, computed from the same context as a sampled law's
    return MultibodyPlantConfig(time_step=1e-3, contact_model="point",
                                discrete_contact_approximation="sap",
                                use_sampled_output_ports=False)


@dataclass
class ContactPlantConfig:
    """The robot file as a discrete Drake ``MultibodyPlant`` with wheel-ground contact
    (:class:`~.robot.MultibodyRobot`), a plant that is not the
    controller's own model.

    - ``plant_config``: Drake's ``MultibodyPlantConfig``, passed to
      ``AddMultibodyPlant``: ``time_step`` (s; default 1 ms), ``contact_model``
      (point, hydroelastic_with_fallback, hydroelastic), ``discrete_contact_approximation``
      (sap, similar, lagged), ``penetration_allowance``, ... .
      ``use_sampled_output_ports`` must stay false: the plant's outputs come from its
      current state, so its step and a sampled law's update share one evaluation.
    - ``implicit_feedback`` (default true): the velocity feedback of Eq. 34,
      ``Kd (z_ref - z)``, runs in the actuators, as PD-controlled joint actuators of
      Drake with damping gains ``diag(Kd)`` and desired velocities ``z_ref``, which
      SAP integrates implicitly (stable for any gain at any step); the rest of the law
      is their feed-forward, and the effort limits bound the total.  It applies where
      the law is evaluated at every step (continuous time, or
      ``controller: {sample_rate, hold: false}``), ``Kd`` is diagonal and the discrete
      approximation is SAP's (``sap``, ``similar``, ``lagged``: every one the package
      takes); elsewhere, and with ``implicit_feedback: false``, the whole law
      is the actuation input (the explicit loop).  The explicit loop is stable only while
      ``Kd_wheel time_step / I_wheel`` stays below 2 (below 1 for a law sampled and held
      at ``controller.sample_rate``): a run checks it first.
    - ``friction``: Coulomb coefficient of the ground (and of wheels made from the
      wheel radius); Drake combines it with the file's wheel friction.
    - ``ground_stiffness``: point-contact stiffness of the floor, N/m (in series with
      the file's ``drake:point_contact_stiffness`` of each tyre); the robot sinks in by
      its weight over the combined stiffness and its wheels roll on a radius smaller by
      about half of that than the model's ``R``.
    - contact geometry: the wheels are the file's collision geometry of the wheel
      bodies, or, for a wheel without any, a cylinder of the model's wheel radius with
      ``friction``.  A collision geometry of any other body whose lowest point is within
      1 mm of the floor at ``q0`` (``multibody_plant.CASTER_CONTACT``) is one of the
      file's casters: frictionless unless the file gives it Drake proximity properties
      (``<drake:proximity_properties>``; Drake does not read Gazebo's ``<mu1>``,
      ``<mu2>``), which are then used as they are.  Other collision geometry is used as
      the file has it.
    - ``casters``: ``[x, y, radius, lift]`` of frictionless caster spheres on the base,
      ``x, y`` from P (the floor point below the axle midpoint) along the base's axes,
      the sphere's bottom ``lift`` above the floor; added only when the file has no
      caster of its own (otherwise ignored, with a warning), or instead of the file's
      casters with ``replace_casters: true`` (the file's casters then do not touch the
      ground).  A base with nothing besides its wheels to lean on (no collision
      geometry on the base below the wheel axles, no ``casters``) is refused: it would
      pitch over on its two wheels.
    - ``max_tilt``: stop when the base's roll or pitch exceeds it, rad;
      ``max_wheel_lift``: stop when a wheel axle rises that far above its rolling
      height, m.

    The actuators saturate at the scenario's effort limits (``limits``), as on the
    reduced plant; its joint stops are Drake's joint position limits.  The path
    source's ``s`` steps with the plant, so the whole loop is discrete.
    """

    plant_config: MultibodyPlantConfig = field(default_factory=_default_multibody_config)
    friction: float = 1.0
    ground_stiffness: float = 1e8
    casters: list[list[float]] = field(default_factory=list)
    replace_casters: bool = False
    max_tilt: float = 0.3
    max_wheel_lift: float = 0.01
    implicit_feedback: bool = True

    @classmethod
    def from_contact_config(cls, contact) -> "ContactPlantConfig":
        """The same plant from the deprecated ``contact:`` section
        (:class:`~pathfollow_drake.scenario.ContactConfig`): its ``time_step``,
        ``contact_model`` and ``discrete_solver`` go into ``plant_config``."""
        config = _default_multibody_config()
        config.time_step = contact.time_step
        config.contact_model = contact.contact_model
        config.discrete_contact_approximation = contact.discrete_solver
        return cls(plant_config=config, friction=contact.friction,
                   ground_stiffness=contact.ground_stiffness,
                   casters=[list(c) for c in contact.casters], max_tilt=contact.max_tilt,
                   max_wheel_lift=contact.max_wheel_lift)

    @property
    def time_step(self) -> float:
        """The plant's step, s (``plant_config.time_step``)."""
        return self.plant_config.time_step

    def check(self, scenario=None, model=None) -> None:
        """ValueError naming the first bad field; with the ``scenario`` and its ``model``
        also the stability of the explicit wheel loop at this step."""
        config = self.plant_config
        _positive("plant.plant_config.time_step", config.time_step)
        if config.contact_model not in CONTACT_MODELS:
            raise ValueError(f"plant.plant_config.contact_model must be one of "
                             f"{', '.join(CONTACT_MODELS)}, got '{config.contact_model}'")
        if config.discrete_contact_approximation == "tamsi":
            raise ValueError("plant.plant_config.discrete_contact_approximation 'tamsi' is not "
                             "supported (deprecated in Drake 1.51, removed in 1.57): use sap")
        if config.discrete_contact_approximation not in DISCRETE_CONTACT_APPROXIMATIONS:
            raise ValueError(f"plant.plant_config.discrete_contact_approximation must be one "
                             f"of {', '.join(DISCRETE_CONTACT_APPROXIMATIONS)}, got "
                             f"'{config.discrete_contact_approximation}'")
        if config.use_sampled_output_ports:
            raise ValueError("plant.plant_config.use_sampled_output_ports must be false "
                             "(the loop reads the plant's outputs at its current state)")
        if not (math.isfinite(self.friction) and self.friction >= 0):
            raise ValueError(f"plant.friction must be >= 0, got {self.friction}")
        for caster in self.casters:
            if len(caster) != 4 or not np.all(np.isfinite(caster)) or caster[2] <= 0 \
                    or caster[3] < 0:
                raise ValueError(f"plant.casters entries are [x, y, radius > 0, lift >= 0],"
                                 f" got {list(caster)}")
        for name in ("ground_stiffness", "max_tilt", "max_wheel_lift"):
            _positive(f"plant.{name}", getattr(self, name))
        if not isinstance(self.implicit_feedback, bool):
            raise ValueError(f"plant.implicit_feedback must be true or false, got "
                             f"{self.implicit_feedback!r}")
        if scenario is not None and model is not None:
            why = self.explicit_reason(scenario, model)
            if why is not None:  # the explicit loop: its wheel loop must be stable
                rate = scenario.controller.sample_rate
                held = rate > 0 and scenario.controller.hold
                check_wheel_loop(model, scenario.gains.Kd, self.time_step,
                                 1.0 / rate if held else None, why)

    def explicit_reason(self, scenario, model, Kd=None) -> str | None:
        """Why the scenario's loop is the explicit one (the whole law on the actuation
        input), or None: the velocity feedback is implicit in the actuators
        (``implicit_feedback``).  ``Kd`` replaces the scenario's gain."""
        if not self.implicit_feedback:
            return "plant.implicit_feedback is false"
        if scenario.controller.sample_rate > 0 and scenario.controller.hold:
            return "the law is sampled and held"
        Kd = as_gain_matrix(scenario.gains.Kd if Kd is None else Kd, model.nz, "Kd")
        if np.any(Kd != np.diag(np.diag(Kd))):
            return "Kd is not diagonal"
        return None

    def feedback_gains(self, scenario, model) -> np.ndarray | None:
        """The actuators' damping gains ``diag(Kd)`` (n_z, the package's order) of the
        implicit velocity feedback, or None for the explicit loop
        (:meth:`explicit_reason`)."""
        if self.explicit_reason(scenario, model) is not None:
            return None
        return np.diag(as_gain_matrix(scenario.gains.Kd, model.nz, "Kd")).copy()

    def stiffest_rate(self, scenario, model):
        """None: the plant is discrete (its wheel loop is checked by :meth:`check`)."""
        return None, ""

    def controller_options(self, scenario) -> dict:
        """The sliding-mode controller, and ``s`` stepped at the plant's step (``p`` only
        moves at the plant's steps)."""
        return {"kinematic": False, "path_sample_period": self.time_step}

    def add_to_builder(self, builder, model, scenario, limits):
        """Add :class:`~.robot.MultibodyRobot` named ``plant``."""
        effort = limits.effort if limits is not None and limits.has_effort else None
        stops = (limits.lower, limits.upper) if limits is not None and limits.has_position \
            else None
        return add_multibody_robot(builder, model, self, q0=scenario.q0,
                                   effort_limits=effort, position_limits=stops,
                                   feedback_gains=self.feedback_gains(scenario, model))

    def connect(self, builder, controller, plant) -> None:
        """The controller's torques drive the plant's actuators, and with implicit
        feedback its ``z_ref`` is their desired velocity."""
        builder.Connect(controller.GetOutputPort("control"), plant.GetInputPort("control"))
        if plant.HasInputPort("z_ref"):
            builder.Connect(controller.GetOutputPort("z_ref"), plant.GetInputPort("z_ref"))

    def log_ports(self, plant) -> dict:
        """Wheel slip and normal forces."""
        return {"slip": plant.GetOutputPort("slip"),
                "normal_forces": plant.GetOutputPort("normal_forces")}

    def monitor(self, plant, root_context):
        """Stop a run whose base tips over or whose wheel leaves the ground."""
        return TippingMonitor(plant, plant.GetMyContextFromRoot(root_context))


def check_contact_config(contact) -> None:
    """ValueError naming the first bad field of a contact plant's config
    (:class:`ContactPlantConfig`, or the deprecated ``ContactConfig``)."""
    (contact if isinstance(contact, ContactPlantConfig)
     else ContactPlantConfig.from_contact_config(contact)).check()


def add_multibody_robot(builder, model: MobileManipulatorModel, contact, q0=None,
                        name: str = "plant", effort_limits=None,
                        position_limits=None, strict: bool | None = None,
                        feedback_gains=None) -> MultibodyRobot:
    """Add the robot of ``model``'s file as a contact plant to ``builder``.

    Parameters
    ----------
    builder : DiagramBuilder
        The caller's builder; the :class:`MultibodyRobot` is added to it under ``name``.
    model : MobileManipulatorModel
        Its ``model_file`` and ``config`` are parsed again into a discrete MultibodyPlant
        (the base joint removed: the platform floats); its wheel radius and half track
        define the package's coordinates.
    contact : ContactPlantConfig
        Drake's ``MultibodyPlantConfig`` (step, contact model, discrete approximation),
        friction, casters and tipping thresholds
        (:class:`pathfollow_drake.plants.ContactPlantConfig`; the deprecated
        :class:`pathfollow_drake.scenario.ContactConfig` is converted).
    q0 : array, optional
        Default configuration in the package's coordinates (the base on the floor, at
        rest); ``set_state`` sets ``(q, z)`` in a context.
    effort_limits : array, optional
        The actuators' limits (``n_z``, ``inf`` where none): on the explicit loop
        ``control`` is clipped to them (a ``Saturation``) before it reaches the plant,
        and ``actuation`` is what the plant gets; with ``feedback_gains`` they are the
        actuators' effort limits, which bound feedback plus feed-forward.
    feedback_gains : array, optional
        ``n_z`` damping gains (the diagonal of the law's ``Kd``): the velocity feedback
        in the actuators, implicit in SAP, with the input ``z_ref`` as the desired
        velocity (see :class:`MultibodyRobot`); None (default): the explicit loop.
    position_limits : (lower, upper), optional
        Stops over ``q`` (``inf`` where none): the arm joints' stops become Drake's joint
        position limits (SAP enforces them as constraints); the file's own limits stay
        where none is given.

    strict : bool, optional
        Refuse the file on any parser warning; default: as ``model`` was loaded (lenient
        unless ``strict=True``), with the same warnings (``parser_warnings``).

    Notes
    -----
    The file is rebuilt as the reduced model has it: its locked joints welded at their
    positions, wheel axes within the loader's tolerance of y made parallel to it, the
    base origin anywhere on the base (P in the adapter's kinematics and in
    ``set_state``), the file's joint limits kept.  Contact geometry as the rules of
    :class:`~pathfollow_drake.plants.ContactPlantConfig` say; actuators are added in the
    package's order if the file has none; the ground is a half-space with friction
    ``contact.friction``.
    """
    if not isinstance(contact, ContactPlantConfig):  # the deprecated contact: section
        contact = ContactPlantConfig.from_contact_config(contact)
    robot = MultibodyRobot(model, contact, q0=q0, effort_limits=effort_limits,
                           position_limits=position_limits, strict=strict,
                           feedback_gains=feedback_gains)
    return builder.AddNamedSystem(name, robot)
