"""A study's folder: its table (a folder of Parquet files, one per row), its definition,
its summary and its figure; the rows written whole or not at all.
"""

import json
import math
import os
from pathlib import Path as FilePath

import numpy as np

from ..common.errors import one_line
from ..scenario import load_scenario
from .definition import Study, load_study
from .items import _definition, study_items

__all__ = ["DEFINITION", "FIGURE", "SET_ASIDE", "SUMMARY", "TABLE", "claim_folder",
           "read_table", "summarize", "sync_table"]


TABLE = "study.parquet"  # a folder of Parquet files, one per row: part-<id>.parquet
#: Rows of the folder's earlier items (a base scenario or robot file edited since), kept
#: outside the table for reuse: they come back when their items do.
SET_ASIDE = ".rows-set-aside"

SUMMARY = "study_summary.json"

FIGURE = "study.png"

DEFINITION = "study.json"


def _schema(study: Study):
    import pyarrow as pa

    fields = [pa.field("id", pa.string()), pa.field("index", pa.int64())]
    fields += [pa.field(v.name, pa.float64()) for v in study.variations]
    fields += [pa.field("converged", pa.bool_()), pa.field("final_e_xi", pa.float64()),
               pa.field("max_e_xi_after_transient", pa.float64()),
               pa.field("max_abs_tau", pa.float64()), pa.field("wall_time_s", pa.float64()),
               pa.field("error", pa.string()), pa.field("warnings", pa.string())]
    return pa.schema(fields)


def read_table(out, study=None, folder: str = TABLE):
    """The study's rows in a folder as a pandas DataFrame, by index: the rows of the
    items of its last run (``pandas.read_parquet(out / "study.parquet")`` reads the same).
    With ``study`` (a :class:`Study`, name or file) only its current items' rows (the
    folder's rows until the study runs again after an edit)."""
    import pandas as pd
    import pyarrow.parquet as pq

    tables = []
    for part in sorted((FilePath(out) / folder).glob("part-*.parquet")):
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
    """Check the folder holds nothing or the same study; return its rows by id, in the
    table or set aside (the error text of each: "" for a finished run)."""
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
    rows = {}
    for folder in (SET_ASIDE, TABLE):
        done = read_table(out, folder=folder)
        if len(done):
            rows.update(zip(done["id"], done["error"]))
    return rows


def claim_folder(study: Study, out: FilePath) -> None:
    """Make ``out`` this study's folder before any run: its definition written under a
    temporary name and linked into place, which fails if another study's is there
    already (two studies started together into one new folder: one of them is
    refused)."""
    out.mkdir(parents=True, exist_ok=True)
    saved = out / DEFINITION
    text = json.dumps(_definition(study), indent=2) + "\n"
    temp = out / f"{_ROW_TEMP}{os.getpid()}-{DEFINITION}"
    temp.write_text(text)
    try:
        os.link(temp, saved)
    except FileExistsError:
        try:
            same = json.loads(saved.read_text()) == json.loads(text)
        except (OSError, ValueError):
            same = False
        if not same:
            raise ValueError(f"{out} holds another study (its {DEFINITION} differs); "
                             "use another --out") from None
    finally:
        temp.unlink(missing_ok=True)


def sync_table(out: FilePath, current: set) -> None:
    """The table holds the rows of ``current`` ids only: the others are set aside
    (``SET_ASIDE``), and rows set aside whose ids are current again come back."""
    table, aside = out / TABLE, out / SET_ASIDE
    moves = [(part, aside) for part in table.glob("part-*.parquet")
             if _part_id(part) not in current]
    moves += [(part, table) for part in aside.glob("part-*.parquet")
              if _part_id(part) in current]
    for part, folder in moves:
        folder.mkdir(exist_ok=True)
        os.replace(part, folder / part.name)
    for folder in {folder for _, folder in moves}:
        _fsync_folder(folder)


def _part_id(part: FilePath) -> str:
    return part.name[len("part-"):-len(".parquet")]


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
        self.table.mkdir(parents=True, exist_ok=True)  # the folder: claimed by run_study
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
        except OSError as err:  # a full disk, a folder gone: one line, the rows so far kept
            temp.unlink(missing_ok=True)
            reason = err.strerror or one_line(err)
            raise ValueError(f"cannot write a row of the study into {self.out}: {reason} "
                             "(the rows written so far are kept; run again to resume)"
                             ) from None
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


def summarize(study: Study, out) -> dict:
    """Write ``study_summary.json`` and ``study.png`` from the folder's table.

    Summary: ``count`` (items of the study), ``rows`` (of them, in the table),
    ``failed`` (runs that stopped with an error), ``convergence_rate`` (converged rows /
    rows), the criterion, and percentiles (5, 25, 50, 75, 95) of ``final_e_xi``,
    ``max_e_xi_after_transient`` and ``max_abs_tau`` over the runs that finished;
    ``note``, only when most runs that missed the threshold were still converging at the
    end (the duration is shorter than the loop's transient).
    """
    from .figures import plot_study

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
