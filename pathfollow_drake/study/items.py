"""A study's items: each a scenario with its variations applied, whose id is a hash of the
item fully resolved (its scenario's content, the robot file's content, the package's
version, the log rate and the convergence criterion), and the row one item's run
writes.
"""

import dataclasses
import hashlib
import itertools
import json
import math
import time
from dataclasses import dataclass
from pathlib import Path as FilePath

import numpy as np

from ..common.errors import one_line
from ..robot import BodyOverride, MobileManipulatorModel
from ..scenario import Scenario, load_scenario
from .definition import ConvergenceConfig, Study, _draw, _grid_axis, load_study

__all__ = ["StudyItem", "run_item", "study_items"]


@dataclass
class StudyItem:
    """One run of a study: its ``id``, its ``index``, the varied ``values`` by name and
    the ``scenario`` they make."""

    id: str
    index: int
    values: dict
    scenario: Scenario


def _definition(study: Study) -> dict:
    """The fields that make the items (``count`` excluded: more items keep the first)."""
    d = dataclasses.asdict(study)
    d.pop("count")
    d.pop("name")
    return d


def _digest(obj) -> str:
    return hashlib.sha256(json.dumps(obj, sort_keys=True).encode()).hexdigest()


def _package_version() -> str:
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version("pathfollow_drake")
    except PackageNotFoundError:  # pragma: no cover - a source tree not installed
        return "unknown"


def _file_digest(path) -> str:
    return hashlib.sha256(FilePath(path).read_bytes()).hexdigest()


def _item_id(k: int, scenario: Scenario, model_digest: str, study: Study) -> str:
    """``kkkkk-<hash>``: the hash of the resolved item (the scenario's content as YAML,
    the robot file's bytes, the package's version, what makes the row from the run)."""
    from pydrake.common.yaml import yaml_dump_typed

    content = {"scenario": yaml_dump_typed(scenario), "model": model_digest,
               "package": _package_version(), "log_rate": float(study.log_rate),
               "convergence": dataclasses.asdict(study.convergence)}
    return f"{k:05d}-{_digest(content)[:16]}"


def study_items(study: Study) -> list[StudyItem]:
    """The study's items in order, each a scenario with an id that is a hash of its
    content (see the module's text)."""
    study = load_study(study)
    base = load_scenario(study.scenario)
    if study.duration > 0:
        base = dataclasses.replace(base, duration=float(study.duration))
    model = MobileManipulatorModel(base.model_file or None, config=base.robot)
    if study.sampling == "grid":
        axes = [_grid_axis(v) for v in study.variations]  # the first axis outermost
        combos = [list(c) for c in itertools.islice(itertools.product(*axes),
                                                     study.count or None)]
    else:
        combos = []
        for k in range(study.count):
            rng = np.random.default_rng([study.seed, k])
            combos.append([_draw(v, rng) for v in study.variations])
    from ..robot import default_model_file

    model_digest = _file_digest(base.model_file or default_model_file())
    items = []
    for k, combo in enumerate(combos):
        values = {v.name: x for v, x in zip(study.variations, combo)}
        scenario = _apply(base, model, study.variations, combo)
        scenario = dataclasses.replace(scenario, name=f"{base.name}-{k:05d}")
        items.append(StudyItem(_item_id(k, scenario, model_digest, study), k, values,
                               scenario))
    return items


def _set_entries(values, index, x, size):
    """``values`` (a list, or one number for every entry) with entry ``index`` (-1:
    every entry) set to ``x``."""
    values = list(values) if np.ndim(values) == 1 else [float(values)] * size
    for i in range(len(values)) if index < 0 else (index,):
        values[i] = x
    return values


def _apply(base: Scenario, model: MobileManipulatorModel, variations, combo) -> Scenario:
    """The base scenario with the variations' values applied (Sec. 7.2 model errors)."""
    overrides = {o.body: dataclasses.replace(o) for o in base.nominal.overrides}
    nominal = dataclasses.replace(base.nominal, overrides=[],
                                  drop_inertia_entries=list(base.nominal.drop_inertia_entries))
    gains = dataclasses.replace(base.gains)
    dist = dataclasses.replace(base.disturbance)
    q0 = list(base.q0)
    scales = {}
    for v, x in zip(variations, combo):
        p = v.parameter
        if p in ("mass_scale", "inertia_scale", "com_scale"):
            scales.setdefault(v.body, {})[p] = x
        elif p == "drop_gravity":
            nominal.drop_gravity = x >= 0.5
        elif p == "drop_coriolis":
            nominal.drop_coriolis = x >= 0.5
        elif p == "drop_inertia_entry":
            if x >= 0 and [int(x), int(x)] not in nominal.drop_inertia_entries:
                nominal.drop_inertia_entries.append([int(x), int(x)])
        elif p in ("disturbance_amplitude", "disturbance_frequency"):
            nz = model.nz
            dist.amplitude = list(dist.amplitude) or [0.0] * nz
            dist.frequency = list(dist.frequency) or [0.0] * nz
            name = "amplitude" if p == "disturbance_amplitude" else "frequency"
            setattr(dist, name, _set_entries(getattr(dist, name), v.index, x, nz))
        elif p == "q0_offset":
            for i in range(len(q0)) if v.index < 0 else (v.index,):
                q0[i] += x
        elif p == "gain":
            size = 3 if v.gain == "Kk" else model.nz
            setattr(gains, v.gain, _set_entries(getattr(gains, v.gain), v.index, x, size))
    for body, s in scales.items():
        # absolute values from the model file's own body parameters
        mass = model.body_mass(body)
        M = model.body_spatial_inertia(body)
        com = np.asarray(M.get_com())
        o = overrides[body] = BodyOverride(body=body)  # replaces the base estimate
        if "mass_scale" in s:
            o.mass = s["mass_scale"] * mass
        if "inertia_scale" in s:
            o.inertia_scale = float(s["inertia_scale"])
        if "com_scale" in s:
            o.com = (s["com_scale"] * com).tolist()
    nominal.overrides = list(overrides.values())
    return dataclasses.replace(base, nominal=nominal, gains=gains, disturbance=dist, q0=q0)


def run_item(item: StudyItem, convergence: ConvergenceConfig, log_rate: float) -> dict:
    """Run one item and return its row; a run that raises is a row with its message.

    Row: ``id``, ``index``, the varied values, ``converged`` (the run finished and
    ``max |e_xi|`` after the transient is below the threshold), ``final_e_xi`` and
    ``max_e_xi_after_transient`` (norms, m), ``max_abs_tau`` (largest ``|tau_i|`` of the
    run), ``wall_time_s``, ``error`` ("" for a run that finished) and ``warnings`` (what
    the run warned, one message per line; "" for none), so that a worker prints nothing.
    """
    import warnings

    from ..run.simulation import simulate

    row = {"id": item.id, "index": item.index, **item.values}
    t0 = time.perf_counter()
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        try:
            result = simulate(item.scenario, log_rate=log_rate)
        except Exception as err:  # noqa: BLE001 - any failure of one run is a row
            return _error_row(item, err, time.perf_counter() - t0, caught)
    row["warnings"] = _warning_lines(caught)
    norm = np.linalg.norm(result.e_xi, axis=1)
    after = result.t >= convergence.transient * item.scenario.duration
    late = float(np.max(norm[after]))
    finite = bool(np.all(np.isfinite(norm)))
    row.update(converged=finite and late < convergence.threshold,
               final_e_xi=float(norm[-1]), max_e_xi_after_transient=late,
               max_abs_tau=float(np.max(np.abs(result.tau))),
               wall_time_s=time.perf_counter() - t0,
               error="" if finite else "non-finite e_xi")
    return row


def _warning_lines(caught) -> str:
    lines = dict.fromkeys(f"{w.category.__name__}: {one_line(w.message)}" for w in caught)
    return "\n".join(lines)


def _error_row(item: StudyItem, err, wall, caught=()) -> dict:
    return {"id": item.id, "index": item.index, **item.values, "converged": False,
            "final_e_xi": math.nan, "max_e_xi_after_transient": math.nan,
            "max_abs_tau": math.nan, "wall_time_s": wall,
            "error": f"{type(err).__name__}: {one_line(err)}",
            "warnings": _warning_lines(caught)}
