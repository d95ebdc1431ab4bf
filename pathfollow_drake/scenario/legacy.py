"""The deprecated forms of a scenario, still read: ``simulation: {plant, integrator,
fixed_step, accuracy, max_step}`` and ``contact:``, translated into ``plant:`` and
``simulator:`` with one warning line naming what to write instead.
"""

import copy
import dataclasses
import warnings
from dataclasses import dataclass, field

from ..plants import ContactPlantConfig, DynamicPlantConfig, KinematicPlantConfig

__all__ = ["ContactConfig", "ScenarioDeprecationWarning", "SimulationConfig"]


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
      ``discrete_solver``: "sap", "similar" or "lagged".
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


class ScenarioDeprecationWarning(FutureWarning):
    """A scenario written in a deprecated form: it still runs; the message says what to
    write instead."""


#: The deprecated integrator fields of ``simulation:`` and their old defaults.
_OLD_INTEGRATOR = {"integrator": "runge_kutta2", "fixed_step": 1e-3, "accuracy": 1e-6,
                   "max_step": 1e-2}

_OLD_PLANTS = {"dynamic": DynamicPlantConfig, "kinematic": KinematicPlantConfig,
               "multibody": ContactPlantConfig}


def _migrate(scenario) -> None:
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
        simulator = copy.copy(old)  # the fields not translated as they are, on any release
        simulator.integration_scheme = values["integrator"]
        simulator.accuracy = values["accuracy"]
        simulator.use_error_control = not fixed > 0
        simulator.max_step_size = fixed if fixed > 0 else values["max_step"]
        scenario.simulator = simulator
        notes.append(f"'simulation: {{{', '.join(given)}}}' is now 'simulator: "
                     "{integration_scheme, max_step_size, use_error_control, accuracy}' "
                     "(Drake's SimulatorConfig)")
        cleared.update({name: None for name in given})
    if cleared:
        scenario.simulation = dataclasses.replace(sim, **cleared)
    if notes:
        warnings.warn(f"scenario '{scenario.name}' uses a deprecated form: "
                      + "; ".join(notes), ScenarioDeprecationWarning, stacklevel=4)
