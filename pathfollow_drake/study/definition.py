"""A study's definition: its base scenario, named variations (random with a seed, or a
grid) and a count, declared in YAML (named studies live in ``studies.yaml`` beside this
module), and their checks.
"""

import dataclasses
import math
from dataclasses import dataclass, field
from pathlib import Path as FilePath

import numpy as np
from pydrake.common.yaml import yaml_load

from ..robot import MobileManipulatorModel
from ..scenario import load_scenario, load_typed

__all__ = ["ConvergenceConfig", "PARAMETERS", "Study", "Variation", "list_studies", "load_study"]


_NAMED = FilePath(__file__).with_name("studies.yaml")

PARAMETERS = {
    # parameter: what it needs ("body", "index", "gain")
    "mass_scale": "body",
    "inertia_scale": "body",
    "com_scale": "body",
    "drop_gravity": "",
    "drop_coriolis": "",
    "drop_inertia_entry": "",
    "disturbance_amplitude": "index",
    "disturbance_frequency": "index",
    "q0_offset": "index",
    "gain": "gain",
}


@dataclass
class Variation:
    """One varied parameter of the study (a column of the table).

    - ``name``: the column name.
    - ``parameter``: what it changes, one of

      - ``mass_scale``, ``inertia_scale``, ``com_scale`` of ``body`` in the controller's
        model, relative to the model file's values: the mass (the rotational inertia
        follows it, as ``BodyOverride.mass`` does, unless ``inertia_scale`` is varied
        too), the whole rotational inertia about the centre of mass
        (``BodyOverride.inertia_scale``: independent of the mass), the centre of mass in
        the body frame;
      - ``drop_gravity``, ``drop_coriolis`` (a value >= 0.5 drops the term from the
        controller's model), ``drop_inertia_entry`` (a value k >= 0 drops the diagonal
        entry ``Q*_kk``; -1 drops none);
      - ``disturbance_amplitude`` (N m or N), ``disturbance_frequency`` (Hz) of the
        sinusoidal disturbance on velocity ``index`` (-1: every velocity);
      - ``q0_offset``: added to ``q0[index]``;
      - ``gain``: the entry ``index`` (-1: every entry) of gain ``gain`` (Kk, Kd, K,
        Lambda).

    - ``range``: ``[low, high]``, sampled uniformly (random studies) or at ``points``
      equally spaced values (grid studies); or ``values``: a list, drawn at random
      (random studies) or taken in turn (grid studies).
    """

    name: str = ""
    parameter: str = ""
    body: str = ""
    index: int = -1
    gain: str = ""
    range: list[float] = field(default_factory=list)
    values: list[float] = field(default_factory=list)
    points: int = 0


@dataclass
class ConvergenceConfig:
    """The convergence criterion: a run converged when it finished (no stop, no error)
    and ``max |e_xi|`` over the part of the run after ``transient`` (a fraction of the
    duration) is below ``threshold`` (m)."""

    transient: float = 0.5
    threshold: float = 0.02


@dataclass
class Study:
    """A robustness study.

    - ``name``; ``scenario``: the base scenario (a name or a YAML file).
    - ``variations``: see :class:`Variation`.
    - ``sampling``: ``random`` (``count`` items drawn with ``seed``; item k draws from
      its own generator, so the first items do not depend on ``count``) or ``grid``
      (every combination of the variations' values; ``count`` 0 = all of them).
    - ``duration``: simulated time of every run (0 = the scenario's); ``log_rate``:
      log samples per second of each run (the table is computed from them).
    - ``convergence``: see :class:`ConvergenceConfig`.
    """

    name: str = "study"
    scenario: str = "paper"
    variations: list[Variation] = field(default_factory=list)
    sampling: str = "random"
    count: int = 100
    seed: int = 0
    duration: float = 0.0
    log_rate: float = 50.0
    convergence: ConvergenceConfig = field(default_factory=ConvergenceConfig)


def list_studies() -> list[str]:
    """Names of the studies shipped with the package."""
    return list(yaml_load(filename=str(_NAMED)).keys())


def load_study(name_or_path, count: int | None = None, duration: float | None = None) -> Study:
    """A named study (``paper-robustness``) or a YAML file of a :class:`Study`, checked.

    ``count`` and ``duration`` override the study's.  Raises ``ValueError`` with one line
    for an unknown name or file, an unknown field, body, parameter or scenario, a
    reversed range or a non-positive count.
    """
    if isinstance(name_or_path, Study):
        study = dataclasses.replace(name_or_path)
    else:
        study, path = load_typed(Study, _NAMED, str(name_or_path), "study")
        if path is not None and study.scenario.lower().endswith((".yaml", ".yml")) \
                and not FilePath(study.scenario).is_absolute():
            # a scenario file named in a study file is found relative to that file
            study.scenario = str((path.parent / study.scenario).resolve())
    if count is not None:
        study.count = count
    if duration is not None:
        study.duration = duration
    _check(study)
    return study


def _check(study: Study):
    from ..common.yaml_files import check_name

    check_name(study.name, "study")
    if isinstance(study.count, bool) or not isinstance(study.count, int) or study.count < 0 \
            or (study.count == 0 and study.sampling != "grid"):
        raise ValueError(f"count must be a positive integer, got {study.count!r}")
    if study.count > MAX_ITEMS:
        raise ValueError(f"count {study.count:,} is more than the {MAX_ITEMS:,} items a study "
                         "may have (split it into several studies)")
    if not (np.isfinite(study.duration) and study.duration >= 0):
        raise ValueError(f"duration must be positive (or 0 for the scenario's), "
                         f"got {study.duration}")
    if not (np.isfinite(study.log_rate) and study.log_rate > 0):
        raise ValueError(f"log_rate must be positive, got {study.log_rate}")
    if study.sampling not in ("random", "grid"):
        raise ValueError(f"sampling must be 'random' or 'grid', got '{study.sampling}'")
    c = study.convergence
    if not (0 <= c.transient < 1):
        raise ValueError(f"convergence.transient must be in [0, 1), got {c.transient}")
    if not c.threshold > 0:
        raise ValueError(f"convergence.threshold must be positive, got {c.threshold}")
    base = load_scenario(study.scenario)
    model = MobileManipulatorModel(base.model_file or None, config=base.robot)
    names = set()
    for v in study.variations:
        where = f"variation '{v.name}'"
        if not v.name or v.name in names or v.name in _RESERVED:
            raise ValueError(f"{where}: needs a unique name (not one of the table's columns)")
        names.add(v.name)
        if v.parameter not in PARAMETERS:
            raise ValueError(f"{where}: unknown parameter '{v.parameter}' (one of "
                             f"{', '.join(PARAMETERS)})")
        need = PARAMETERS[v.parameter]
        if need == "body":
            if not model.plant.HasBodyNamed(v.body):
                raise ValueError(f"{where}: unknown body '{v.body}'")
            if v.parameter != "com_scale" and model.body_mass(v.body) <= 0:
                raise ValueError(f"{where}: body '{v.body}' is massless")
        size = {"disturbance_amplitude": model.nz, "disturbance_frequency": model.nz,
                "q0_offset": model.nq}.get(v.parameter)
        if need == "gain":
            if v.gain not in ("Kk", "Kd", "K", "Lambda"):
                raise ValueError(f"{where}: unknown gain '{v.gain}' (Kk, Kd, K or Lambda)")
            size = 3 if v.gain == "Kk" else model.nz
        if size is not None and not -1 <= v.index < size:
            raise ValueError(f"{where}: index {v.index} outside -1..{size - 1}")
        if need not in ("index", "gain") and v.index != -1:
            raise ValueError(f"{where}: index applies only to disturbance_amplitude, "
                             "disturbance_frequency, q0_offset and gain")
        if bool(v.range) == bool(v.values):
            raise ValueError(f"{where}: give either range [low, high] or values")
        if v.range:
            if len(v.range) != 2 or not np.all(np.isfinite(v.range)):
                raise ValueError(f"{where}: range must be [low, high], got {v.range}")
            if v.range[0] > v.range[1]:
                raise ValueError(f"{where}: reversed range {v.range}")
            if study.sampling == "grid" and v.points < 1:
                raise ValueError(f"{where}: a grid over a range needs points >= 1")
        elif not np.all(np.isfinite(v.values)):
            raise ValueError(f"{where}: values must be finite numbers")
        _check_values(where, v, v.range or v.values, model)
    if study.sampling == "grid":  # its size from the axes' lengths, before any is built
        size = math.prod(len(v.values) if v.values else v.points for v in study.variations)
        if min(size, study.count or size) > MAX_ITEMS:
            raise ValueError(f"the grid has {size:,} points, more than the {MAX_ITEMS:,} items "
                             "a study may have (fewer points, or count: N for its first N)")


def _check_values(where, v: Variation, values, model):
    """What a parameter's values must be (a range's ends bound every draw)."""
    values = [float(x) for x in values]
    if v.parameter in ("mass_scale", "inertia_scale") and min(values) <= 0:
        raise ValueError(f"{where}: {v.parameter} must be positive, got {min(values):g}")
    if v.parameter == "disturbance_frequency" and min(values) < 0:
        raise ValueError(f"{where}: a frequency must be >= 0, got {min(values):g}")
    if v.parameter == "drop_inertia_entry":
        if v.range:
            raise ValueError(f"{where}: drop_inertia_entry takes values (entries), not a range")
        bad = [x for x in values if x != int(x) or not -1 <= x < model.nz]
        if bad:
            raise ValueError(f"{where}: drop_inertia_entry values must be entries "
                             f"-1..{model.nz - 1}, got {bad[0]:g}")

#: The most items a study may have: checked from ``count`` and the grid's axes before
#: any item is built (200 runs of the paper take about 10 minutes on two cores).
MAX_ITEMS = 100_000

_RESERVED = ("id", "index", "converged", "final_e_xi", "max_e_xi_after_transient",
             "max_abs_tau", "wall_time_s", "error", "warnings")


def _grid_axis(v: Variation) -> list[float]:
    if v.values:
        return [float(x) for x in v.values]
    return np.linspace(v.range[0], v.range[1], v.points).tolist()


def _draw(v: Variation, rng) -> float:
    if v.values:
        return float(v.values[int(rng.integers(len(v.values)))])
    return float(rng.uniform(v.range[0], v.range[1]))
