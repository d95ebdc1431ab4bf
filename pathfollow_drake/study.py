"""Robustness studies: many closed-loop runs over model errors, disturbances, initial
poses and gains, on Dask distributed, streamed to a Parquet table.

A study is a base scenario, named variations (random with a seed, or a grid) and a
count, declared in YAML (named studies live in ``studies.yaml`` beside this module)::

    name: my-study
    scenario: paper            # a named scenario or a scenario YAML file
    count: 50
    seed: 1
    duration: 5.0              # 0 = the scenario's
    variations:
      - {name: link3_mass, parameter: mass_scale, body: link3, range: [0.5, 1.5]}
      - {name: gravity_dropped, parameter: drop_gravity, values: [0, 1]}
      - {name: K, parameter: gain, gain: K, values: [5, 10, 20]}

Each item is a :class:`~pathfollow_drake.scenarios.Scenario` whose id is a hash of the
item fully resolved (its scenario's content, the robot file's content, the package's
version, the log rate and the convergence criterion): :func:`run_study` runs the ids that
are not in the folder's table yet (and, by default, those whose row is an error), so an
edit of the base scenario or of the robot file means new rows, never stale ones.
"""

import contextlib
import dataclasses
import hashlib
import json
import logging
import math
import os
import signal
import time
from dataclasses import dataclass, field
from pathlib import Path as FilePath

import numpy as np
from pydrake.common.yaml import yaml_load

from .errors import one_line
from .robot import BodyOverride, MobileManipulatorModel
from .scenarios import Scenario, load_scenario, load_typed

__all__ = [
    "ConvergenceConfig",
    "Study",
    "StudyItem",
    "Variation",
    "list_studies",
    "load_study",
    "read_table",
    "run_item",
    "run_study",
    "study_items",
    "summarize",
]

_NAMED = FilePath(__file__).with_name("studies.yaml")
TABLE = "study.parquet"  # a folder of Parquet files, one per row: part-<id>.parquet
SUMMARY = "study_summary.json"
FIGURE = "study.png"
DEFINITION = "study.json"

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


@dataclass
class StudyItem:
    """One run of a study: its ``id``, its ``index``, the varied ``values`` by name and
    the ``scenario`` they make."""

    id: str
    index: int
    values: dict
    scenario: Scenario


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
    from .yaml_files import check_name

    check_name(study.name, "study")
    if isinstance(study.count, bool) or not isinstance(study.count, int) or study.count < 0 \
            or (study.count == 0 and study.sampling != "grid"):
        raise ValueError(f"count must be a positive integer, got {study.count!r}")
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
        axes = [_grid_axis(v) for v in study.variations]
        combos = [[]]
        for axis in axes:
            combos = [c + [x] for c in combos for x in axis]
        if study.count:
            combos = combos[: study.count]
    else:
        combos = []
        for k in range(study.count):
            rng = np.random.default_rng([study.seed, k])
            combos.append([_draw(v, rng) for v in study.variations])
    from .robot import default_model_file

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

    from .simulation import simulate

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


def _schema(study: Study):
    import pyarrow as pa

    fields = [pa.field("id", pa.string()), pa.field("index", pa.int64())]
    fields += [pa.field(v.name, pa.float64()) for v in study.variations]
    fields += [pa.field("converged", pa.bool_()), pa.field("final_e_xi", pa.float64()),
               pa.field("max_e_xi_after_transient", pa.float64()),
               pa.field("max_abs_tau", pa.float64()), pa.field("wall_time_s", pa.float64()),
               pa.field("error", pa.string()), pa.field("warnings", pa.string())]
    return pa.schema(fields)


def read_table(out, study=None):
    """The study's rows in a folder as a pandas DataFrame, by index.

    The table keeps the rows of earlier contents of the study (a base scenario edited
    since); with ``study`` (a :class:`Study`, name or file) only its current items' rows.
    """
    import pandas as pd
    import pyarrow.parquet as pq

    tables = []
    for part in sorted((FilePath(out) / TABLE).glob("part-*.parquet")):
        try:
            tables.append(pq.read_table(part).to_pandas())
        except Exception:  # noqa: BLE001 - not a Parquet file the package finished
            continue
    if not tables:
        return pd.DataFrame()
    frame = pd.concat(tables, ignore_index=True).drop_duplicates("id", keep="last")
    if study is not None:
        frame = frame[frame["id"].isin({item.id for item in study_items(study)})]
    return frame.sort_values("index").reset_index(drop=True)


_ROW_TEMP = ".row-"  # a row being written: out/.row-<id>.parquet, outside the table


def _prepare_folder(study: Study, out: FilePath) -> dict:
    """Check the folder holds nothing or the same study; return its rows by id (the
    error text of each: "" for a finished run)."""
    definition = _definition(study)
    saved = out / DEFINITION
    if saved.is_file():
        try:
            previous = json.loads(saved.read_text())
        except (OSError, ValueError) as err:
            raise ValueError(f"cannot read {saved}: {one_line(err)}") from None
        if previous != json.loads(json.dumps(definition)):
            raise ValueError(f"{out} holds another study (its {DEFINITION} differs); "
                             "use another --out")
    elif out.exists() and (not out.is_dir() or any(out.iterdir())):
        raise ValueError(f"{out} exists and is not an empty folder or a study's folder")
    done = read_table(out)
    return dict(zip(done["id"], done["error"])) if len(done) else {}


def _probe_writable(out: FilePath):
    """Write and remove a file where the study will write: ``out`` or its nearest
    existing parent (a real write, not a permission bit: root ignores those)."""
    import tempfile

    existing = out
    while not existing.exists() and existing != existing.parent:
        existing = existing.parent
    if not existing.is_dir():
        raise ValueError(f"cannot write to {out}: {existing} is not a folder")
    try:
        fd, probe = tempfile.mkstemp(prefix=_ROW_TEMP + "probe-", dir=existing)
        os.close(fd)
        os.unlink(probe)
    except OSError as err:
        raise ValueError(f"cannot write to {out}: {err.strerror or one_line(err)}") from None


def _check_items(base: Scenario, items, study: Study):
    """Every item builds (each scenario's own checks, the base's first): an invalid base
    scenario or variation value is refused before any run, with one line."""
    from .simulation import _check_steps, build_diagram

    try:
        build_diagram(base)
        _check_steps(base, study.log_rate)
    except ValueError as err:
        raise ValueError(f"scenario '{study.scenario}': {one_line(err)}") from None
    for item in items:
        try:
            build_diagram(item.scenario)
        except ValueError as err:
            values = ", ".join(f"{k} = {v:g}" for k, v in item.values.items())
            raise ValueError(f"item {item.index} ({values}): {one_line(err)}") from None


class _RowWriter:
    """Rows to ``out/study.parquet/part-<id>.parquet``, each durable as it comes: written
    to ``out/.row-<id>.parquet`` (outside the table), flushed to disk, then renamed into
    the table, so a reader never sees a partial file and a crash loses only the rows in
    flight.  A row of an id already in the table replaces it (a retried error)."""

    def __init__(self, study: Study, out: FilePath):
        self.study, self.out = study, out
        self.table = out / TABLE
        self.schema = _schema(study)
        self.ready = False

    def _open(self):
        self.table.mkdir(parents=True, exist_ok=True)
        definition = self.out / DEFINITION
        if not definition.is_file():
            temp = self.out / f"{_ROW_TEMP}{DEFINITION}"
            temp.write_text(json.dumps(_definition(self.study), indent=2) + "\n")
            os.replace(temp, definition)
        self.ready = True

    def write(self, row: dict):
        import pyarrow as pa
        import pyarrow.parquet as pq

        if not self.ready:
            self._open()
        temp = self.out / f"{_ROW_TEMP}{row['id']}.parquet"
        try:
            pq.write_table(pa.Table.from_pylist([row], schema=self.schema), temp)
            with open(temp, "rb") as f:
                os.fsync(f.fileno())
            os.replace(temp, self.table / f"part-{row['id']}.parquet")
        except BaseException:
            temp.unlink(missing_ok=True)
            raise
        _fsync_folder(self.table)


def _fsync_folder(folder: FilePath):
    try:
        fd = os.open(folder, os.O_RDONLY)
    except OSError:  # pragma: no cover - a platform without folder handles
        return
    try:
        os.fsync(fd)
    except OSError:  # pragma: no cover
        pass
    finally:
        os.close(fd)


def run_study(study, out, client=None, processes: int | None = None, retries: int = 2,
              progress: bool = False, on_row=None, echo=print, retry_errors: bool = True
              ) -> dict:
    """Run a study into the folder ``out`` and write its report; return the summary.

    ``study`` is a :class:`Study`, a name or a YAML file.  Every item to run and the base
    scenario are checked first (``ValueError``, one line, nothing written).  Only the ids
    not yet in the folder's table run (resume), and the ids whose row is an error unless
    ``retry_errors=False``; an item's id is a hash of its content, so after an edit of the
    base scenario or of the robot file its rows are new ones.  Items run as Dask tasks on
    ``client`` (a ``distributed.Client`` or a scheduler address), or on a temporary
    ``LocalCluster`` of ``processes`` worker processes (default one per core;
    ``processes=1`` without a client runs them here).  A task whose worker dies is
    rescheduled by Dask on another worker, at most
    ``distributed.scheduler.allowed-failures`` times (Dask's setting, default 3), then it
    is a row with the error; ``retries`` reruns a task that raised outside the run itself.

    Each row (see :func:`run_item`) is on disk as soon as it is back: one Parquet file
    ``out/study.parquet/part-<id>.parquet`` per row, renamed into place once complete, so
    ``pandas.read_parquet(out / "study.parquet")`` always reads the table, and a kill
    loses only the rows in flight.  ``on_row(row)`` is called after each row is written;
    ``progress`` shows progress on stderr (a bar on a terminal, else a line every few
    seconds).  On ``KeyboardInterrupt`` the workers are stopped quietly and the interrupt
    propagates.  At the end ``study_summary.json`` and ``study.png`` are written (see
    :func:`summarize`); the summary also has ``reused`` (rows of this study's items
    already in the table), ``ran`` (run now) and ``retried`` (of those, errors rerun).
    The folder also keeps the study's definition, ``study.json`` (a later run into the
    same folder must match it).  When the runs were cut off inside the loop's
    transient, ``echo`` gets one warning line (also the summary's ``note``).
    """
    study = load_study(study)
    out = FilePath(out)
    base = load_scenario(study.scenario)
    if study.duration > 0:
        base = dataclasses.replace(base, duration=float(study.duration))
    items = study_items(study)
    rows = _prepare_folder(study, out)
    for stale in (out / TABLE).glob("part-*.parquet.tmp"):
        stale.unlink()  # an unfinished part of an older version of the package: unreadable
    todo = [item for item in items if item.id not in rows
            or (retry_errors and rows[item.id] != "")]
    retried = sum(1 for item in todo if item.id in rows)
    reused = len(items) - len(todo)
    _check_items(base, todo, study)
    if echo is not None:
        echo(f"{study.name}: {len(items)} runs of {base.duration:g} s: {reused} in the table, "
             f"{len(todo)} to run" + (f" ({retried} retried after an error)" if retried else ""))
    ran = []
    if todo:
        _probe_writable(out)
        for stale in out.glob(_ROW_TEMP + "*") if out.is_dir() else ():
            stale.unlink(missing_ok=True)  # rows a killed run was writing
        writer = _RowWriter(study, out)
        bar = _study_progress(len(items), reused, base.duration) if progress else None

        def write(row):
            ran.append(row["id"])
            if bar is not None:
                bar.update(reused + len(ran))  # a run done: its row follows at once
            writer.write(row)
            if on_row is not None:
                on_row(row)

        try:
            _execute(study, todo, write, client, processes, retries, echo, bar)
        finally:
            if bar is not None:
                bar.close()
    summary = summarize(study, out)
    summary.update(reused=reused, ran=len(ran), retried=retried)
    if summary.get("note") and echo is not None:
        echo(f"warning: {summary['note']}")
    return summary


def _study_progress(total, reused, duration):
    """Runs done of ``total`` (``reused`` of them from the table), the simulated time they
    make (``duration`` each), runs per minute and the ETA."""
    from .console import Progress, eta

    def line(done, total, rate, elapsed):
        return (f"  {done:.0f} of {total:.0f} runs done ({done * duration:g} s simulated), "
                f"{elapsed:.0f} s, {60 * rate:.1f} runs/min, {eta(done, total, rate)}")

    return Progress(total, line, unit="run", initial=reused,
                    bar_format="  {n:.0f} of {total:.0f} runs {percentage:3.0f}%|{bar}| "
                               "[{elapsed}<{remaining}, {rate_fmt}]")


@contextlib.contextmanager
def _sigint_ignored():
    """Ctrl-C ignored while the worker processes start, so they inherit the ignore (an
    ignored signal stays ignored in a child, and Python then installs no handler): Ctrl-C
    at a terminal reaches the whole process group, and only this process should act on
    it (stop the workers, one line), not each worker with its own traceback."""
    import threading

    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, previous)


def _quiet_dask():
    """No log lines or tracebacks from Dask while it shuts down after an interrupt."""
    for name in ("distributed", "tornado", "asyncio"):
        logging.getLogger(name).setLevel(logging.CRITICAL + 1)


def _quiet_workers(dask):
    """No log lines from the worker processes of a cluster this call starts and stops: a
    worker's heartbeat fails with a traceback when the scheduler stops first, as after
    Ctrl-C.  What a run raises comes back as its row, not as a log line."""
    from distributed import WorkerPlugin

    class QuietLogs(WorkerPlugin):
        def setup(self, worker):
            _quiet_dask()

    dask.register_plugin(QuietLogs(), name="pathfollow-drake-quiet-logs")


def _execute(study, todo, write, client, processes, retries, echo, bar=None):
    if processes == 1 and client is None:
        for item in todo:
            write(run_item(item, study.convergence, study.log_rate))
        return
    from distributed import as_completed

    from .console import kernel_cache_is_cold
    from .parallel import available_cores, dask_client, warm_up

    if echo is not None and kernel_cache_is_cold():
        echo("compiling the numeric kernels, once, about 20 s")
    try:  # compile numba's kernels here, once, if their cache is cold
        warm_up(todo[0].scenario, log_rate=study.log_rate)
    except Exception:  # noqa: BLE001 - that item's own run records why
        pass
    workers = min(processes or available_cores(), len(todo))
    with contextlib.ExitStack() as stack:
        try:
            with _sigint_ignored():
                dask = stack.enter_context(
                    dask_client(client, workers=workers, dashboard=client is None))
            if client is None:
                _quiet_workers(dask)
            if echo is not None:
                echo(f"Dask dashboard: {dask.dashboard_link}")
            if bar is not None:
                bar.update(bar.total - len(todo))  # the rate counts from here
            futures = {dask.submit(run_item, item, study.convergence, study.log_rate,
                                   key=f"run-{item.id}-{time.time_ns()}", retries=retries,
                                   pure=False): item for item in todo}
            try:
                for future in as_completed(futures):
                    try:
                        row = future.result()
                    except Exception as err:  # noqa: BLE001 - e.g. KilledWorker
                        row = _error_row(futures[future], err, math.nan)
                    write(row)
            finally:
                dask.cancel(list(futures))
        except BaseException:
            if client is None or isinstance(client, str):  # a client this call closes
                _quiet_dask()
            raise


def summarize(study: Study, out) -> dict:
    """Write ``study_summary.json`` and ``study.png`` from the folder's table.

    Summary: ``count`` (items of the study), ``rows`` (of them, in the table),
    ``failed`` (runs that stopped with an error), ``convergence_rate`` (converged rows /
    rows), the criterion, and percentiles (5, 25, 50, 75, 95) of ``final_e_xi``,
    ``max_e_xi_after_transient`` and ``max_abs_tau`` over the runs that finished;
    ``note``, only when most runs that missed the threshold were still converging at the
    end (the duration is shorter than the loop's transient).
    """
    from .figures import plot_study  # figures on their own canvas: the backend stays

    study = load_study(study)
    out = FilePath(out)
    ids = {item.id for item in study_items(study)}
    table = read_table(out)
    if len(table):
        table = table[table["id"].isin(ids)]
    if not out.is_dir():
        out.mkdir(parents=True)
    finished = table[table["error"] == ""] if len(table) else table
    summary = {
        "study": study.name,
        "scenario": study.scenario,
        "count": len(ids),
        "rows": int(len(table)),
        "failed": int(len(table) - len(finished)),
        "convergence_rate": float(table["converged"].mean()) if len(table) else math.nan,
        "criterion": (f"finished and max |e_xi| over t >= {study.convergence.transient:g} "
                      f"* duration below {study.convergence.threshold:g} m"),
        "percentiles": {},
    }
    for column in ("final_e_xi", "max_e_xi_after_transient", "max_abs_tau"):
        values = finished[column].to_numpy() if len(finished) else np.zeros(0)
        summary["percentiles"][column] = {
            str(p): float(np.percentile(values, p)) if len(values) else math.nan
            for p in (5, 25, 50, 75, 95)}
    note = _transient_note(study, finished)
    if note:
        summary["note"] = note
    (out / SUMMARY).write_text(json.dumps(summary, indent=2) + "\n")
    fig = plot_study(table, [v.name for v in study.variations], study.convergence.threshold)
    fig.savefig(out / FIGURE, dpi=110)
    return summary


def _transient_note(study: Study, finished) -> str:
    """One line when the runs were cut off inside the loop's transient: most finished
    runs that missed the threshold still ended at under half of their largest error
    after ``transient`` (their error was still falling), so the duration, not the
    robustness, decided the rate."""
    if not len(finished):
        return ""
    missed = finished[~finished["converged"].astype(bool)]
    falling = missed["final_e_xi"] < 0.5 * missed["max_e_xi_after_transient"]
    if len(missed) == 0 or falling.sum() * 2 < len(missed):
        return ""
    duration = study.duration or load_scenario(study.scenario).duration
    start = study.convergence.transient * duration
    return (f"{int(falling.sum())} of {len(missed)} runs that missed the threshold were "
            f"still converging at t = {duration:g} s: {duration:g} s is shorter than the "
            f"loop's transient (the criterion reads t >= {start:g} s); use a longer "
            "--duration (the paper's runs take 20 s)")
