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
the run watches on it (:meth:`monitor`).  Adding a kind is one more class here and one
more member of :data:`PlantKind`; nothing else compares plant kinds.
"""


import math
import typing
from dataclasses import dataclass, field

import numpy as np
from pydrake.multibody.plant import MultibodyPlantConfig

__all__ = [
    "ContactPlantConfig",
    "DynamicPlantConfig",
    "KinematicPlantConfig",
    "PlantKind",
]

CONTACT_MODELS = ("point", "hydroelastic_with_fallback", "hydroelastic")
DISCRETE_APPROXIMATIONS = ("sap", "similar", "lagged", "tamsi")


def _positive(name: str, value) -> None:
    if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0):
        raise ValueError(f"{name} must be a positive number, got {value}")


class _ReducedPlant:
    """What the two reduced-model kinds share: the package's own plant systems."""

    def stiffest_rate(self, scenario, model):
        """``(rate, what)``: the fastest decay rate of the loop the scenario's integrator
        must step, 1/s, and what it is."""
        raise NotImplementedError

    def log_ports(self, plant) -> dict:
        """Extra signals to log (none beyond the common ones)."""
        return {}

    def monitor(self, plant, root_context):
        """A per-step check of the plant (none)."""
        return None


@dataclass
class DynamicPlantConfig(_ReducedPlant):
    """The reduced model of Eq. 7 (perfect rolling, no lateral slip: the paper's plant),
    driven by the sliding-mode controller; integrated by the scenario's ``simulator``.

    The actuators saturate at the scenario's effort limits (``limits``).  ``stops``
    (default true): each joint stop of the limits is an end stop of the plant, a
    critically damped unilateral spring-damper on the inertia the joint feels with every
    other joint free, ``m_i = 1 / (Q*(q0)^-1)_ii``, at ``stop_frequency`` rad/s (0: as
    stiff as the simulator's step allows, ``0.5 / max_step_size`` for a joint alone,
    less for joints that press their stops together), so a force ``F`` presses a joint
    ``F / (m_i w^2)`` into its stop (:class:`~pathfollow_drake.plant.JointStops`)."""

    stops: bool = True
    stop_frequency: float = 0.0

    def check(self, scenario, model) -> None:
        """The stop frequency is >= 0."""
        if not self.stop_frequency >= 0:
            raise ValueError(f"plant.stop_frequency must be >= 0, got {self.stop_frequency}")

    def controller_options(self, scenario) -> dict:
        """The loop has the sliding-mode controller."""
        return {"kinematic": False}

    def stiffest_rate(self, scenario, model):
        """The largest eigenvalue of ``Q*(q0)^-1 Kd``: on the sliding surface the velocity
        error obeys ``Q* e_z' = -Kd e_z`` (Eq. 34 with Property 1)."""
        from .laws import as_gain_matrix

        Kd = as_gain_matrix(scenario.gains.Kd, model.nz, "Kd")
        Q = model.Q_star(np.asarray(scenario.q0, dtype=float))
        return float(np.max(np.linalg.eigvals(np.linalg.solve(Q, Kd)).real)), "eig(Q*^-1 Kd)"

    def add_to_builder(self, builder, model, scenario, limits):
        """Add :class:`~pathfollow_drake.plant.MobileManipulatorPlant` named ``plant``."""
        from .plant import JointStops, MobileManipulatorPlant

        effort = limits.effort if limits is not None and limits.has_effort else None
        stops = None
        if self.stops:
            stops = JointStops.from_limits(model, limits, scenario.simulator.max_step_size,
                                           q0=scenario.q0,
                                           frequency=self.stop_frequency or None)
        return builder.AddNamedSystem("plant", MobileManipulatorPlant(
            model, q0=scenario.q0, z0=scenario.z0, effort_limits=effort, stops=stops))

    def connect(self, builder, controller, plant) -> None:
        """The controller's torques drive the plant."""
        builder.Connect(controller.GetOutputPort("control"), plant.GetInputPort("control"))


@dataclass
class KinematicPlantConfig(_ReducedPlant):
    """A velocity-controlled robot, ``z = z_ref`` (the kinematic level alone: Theorem 1);
    the loop has no sliding-mode controller and no torques.  ``stops`` (default true):
    a rate into a joint stop of the limits is clipped to the distance left over the
    simulator's step, so no joint passes its stop
    (:class:`~pathfollow_drake.plant.JointStops`)."""

    stops: bool = True

    def check(self, scenario, model) -> None:
        """A disturbance is a force: this plant has none to add it to."""
        if scenario.disturbance.amplitude:
            raise ValueError("a disturbance needs a dynamic plant (plant: "
                             "!DynamicPlantConfig or !ContactPlantConfig)")

    def controller_options(self, scenario) -> dict:
        """The planner alone, its ``state`` input ``q`` only."""
        return {"kinematic": True}

    def stiffest_rate(self, scenario, model):
        """The largest eigenvalue of ``Kk``: ``e_xi' = -Kk e_xi`` (Eq. 28)."""
        from .laws import as_gain_matrix

        Kk = as_gain_matrix(scenario.gains.Kk, 3, "Kk")
        return float(np.max(np.linalg.eigvals(Kk).real)), "eig(Kk)"

    def add_to_builder(self, builder, model, scenario, limits):
        """Add :class:`~pathfollow_drake.plant.KinematicPlant` named ``plant``."""
        from .plant import JointStops, KinematicPlant

        stops = None
        if self.stops:
            stops = JointStops.from_limits(model, limits, scenario.simulator.max_step_size,
                                           q0=scenario.q0)
        return builder.AddNamedSystem("plant", KinematicPlant(model, q0=scenario.q0,
                                                              stops=stops))

    def connect(self, builder, controller, plant) -> None:
        """The planned velocities drive the plant."""
        builder.Connect(controller.GetOutputPort("z_ref"), plant.GetInputPort("z"))


def _default_multibody_config() -> MultibodyPlantConfig:
    # outputs from the current state (use_sampled_output_ports=False): the plant's step is
    # then a plain discrete update, computed from the same context as a sampled law's
    return MultibodyPlantConfig(time_step=1e-3, contact_model="point",
                                discrete_contact_approximation="sap",
                                use_sampled_output_ports=False)


@dataclass
class ContactPlantConfig:
    """The robot file as a discrete Drake ``MultibodyPlant`` with wheel-ground contact
    (:class:`~pathfollow_drake.multibody_plant.MultibodyRobot`), a plant that is not the
    controller's own model.

    - ``plant_config``: Drake's ``MultibodyPlantConfig``, passed to
      ``AddMultibodyPlant``: ``time_step`` (s; default 1 ms), ``contact_model``
      (point, hydroelastic_with_fallback, hydroelastic), ``discrete_contact_approximation``
      (sap, similar, lagged, tamsi), ``penetration_allowance``, ... .
      ``use_sampled_output_ports`` must stay false: the plant's outputs come from its
      current state, so its step and a sampled law's update share one evaluation.
    - ``implicit_feedback`` (default true): the velocity feedback of Eq. 34,
      ``Kd (z_ref - z)``, runs in the actuators, as PD-controlled joint actuators of
      Drake with damping gains ``diag(Kd)`` and desired velocities ``z_ref``, which
      SAP integrates implicitly (stable for any gain at any step); the rest of the law
      is their feed-forward, and the effort limits bound the total.  It applies where
      the law is evaluated at every step (continuous time, or
      ``controller: {sample_rate, hold: false}``), ``Kd`` is diagonal and the discrete
      approximation is SAP's (``sap``, ``similar``, ``lagged``; ``tamsi`` ignores
      actuator gains); elsewhere, and with ``implicit_feedback: false``, the whole law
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
        (:class:`~pathfollow_drake.scenarios.ContactConfig`): its ``time_step``,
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
        if config.discrete_contact_approximation not in DISCRETE_APPROXIMATIONS:
            raise ValueError(f"plant.plant_config.discrete_contact_approximation must be one "
                             f"of {', '.join(DISCRETE_APPROXIMATIONS)}, got "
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
            from .multibody_plant import check_wheel_loop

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
        from .laws import as_gain_matrix

        if not self.implicit_feedback:
            return "plant.implicit_feedback is false"
        if self.plant_config.discrete_contact_approximation == "tamsi":
            return "tamsi ignores the actuators' gains"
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
        from .laws import as_gain_matrix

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
        """Add :class:`~pathfollow_drake.multibody_plant.MultibodyRobot` named ``plant``."""
        from .multibody_plant import add_multibody_robot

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
        from .multibody_plant import TippingMonitor

        return TippingMonitor(plant, plant.GetMyContextFromRoot(root_context))


#: The plant kinds a scenario's ``plant:`` may hold (the YAML tag is the class name).
PlantKind = typing.Union[DynamicPlantConfig, KinematicPlantConfig, ContactPlantConfig]
