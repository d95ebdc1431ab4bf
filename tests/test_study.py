"""Robustness studies: items, Dask execution, resume, faults, bad study files."""

import json
import math
import os
import signal
import subprocess
import sys
import textwrap
import time
import xml.etree.ElementTree as ET

import numpy as np
import pytest

from pathfollow_drake.robot import MobileManipulatorModel, default_model_file
from pathfollow_drake.run.simulation import _build
from pathfollow_drake.study import (
    DEFINITION,
    FIGURE,
    SUMMARY,
    TABLE,
    Study,
    Variation,
    load_study,
    read_table,
    run_study,
    study_items,
)

DURATION = 1.0  # s of simulated time per run


def short_study(count=8, **changes):
    variations = [
        Variation(name="link3_mass", parameter="mass_scale", body="link3", range=[0.5, 1.5]),
        Variation(name="platform_inertia", parameter="inertia_scale", body="platform",
                  range=[0.5, 1.5]),
        Variation(name="gravity_dropped", parameter="drop_gravity", values=[0, 1]),
        Variation(name="amplitude", parameter="disturbance_amplitude", index=2,
                  range=[0.0, 20.0]),
        Variation(name="frequency", parameter="disturbance_frequency", range=[0.5, 2.0]),
        Variation(name="x0", parameter="q0_offset", index=0, range=[-0.05, 0.05]),
        Variation(name="K", parameter="gain", gain="K", values=[5.0, 10.0, 20.0]),
    ]
    fields = dict(name="short", scenario="paper", variations=variations, count=count, seed=3,
                  duration=DURATION, log_rate=50.0)
    fields.update(changes)
    return Study(**fields)


@pytest.fixture(scope="module")
def client():
    import logging

    from distributed import Client, LocalCluster

    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                      dashboard_address=None, silence_logs=logging.ERROR) as cluster, \
            Client(cluster) as c:
        yield c


def _urdf_inertial(body):
    root = ET.parse(default_model_file()).getroot()
    link = root.find(f"link[@name='{body}']")
    mass = float(link.find("inertial/mass").get("value"))
    izz = float(link.find("inertial/inertia").get("izz"))
    return mass, izz


def test_items_apply_the_variations_to_the_model_files_values():
    """Absolute overrides are the scales times the URDF's own numbers; the rest of the
    base scenario (the paper's Sec. 7.2 errors) is kept."""
    items = study_items(short_study(count=3))
    m3, _ = _urdf_inertial("link3")
    mp, izz = _urdf_inertial("platform")
    for item in items:
        v = item.values
        over = {o.body: o for o in item.scenario.nominal.overrides}
        assert over["link3"].mass == pytest.approx(v["link3_mass"] * m3, rel=1e-12)
        # platform: the paper's mass (no mass scale), its whole inertia scaled
        assert over["platform"].mass is None
        nominal = MobileManipulatorModel(overrides=item.scenario.nominal.overrides)
        M = nominal.body_spatial_inertia("platform")
        I_cm = M.Shift(M.get_com()).CalcRotationalInertia().CopyToFullMatrix3()
        assert M.get_mass() == pytest.approx(mp, rel=1e-12)
        assert I_cm[2, 2] == pytest.approx(v["platform_inertia"] * izz, rel=1e-12)
        assert item.scenario.nominal.drop_gravity == (v["gravity_dropped"] == 1.0)
        assert item.scenario.nominal.drop_inertia_entries == [[3, 3], [4, 4]]
        assert item.scenario.disturbance.amplitude == [0, 0, v["amplitude"], 0, 0]
        assert item.scenario.disturbance.frequency == [v["frequency"]] * 5
        assert item.scenario.q0[0] == 0.5 + v["x0"]
        assert item.scenario.gains.K == [v["K"]] * 5
        assert item.scenario.duration == DURATION


def test_ids_are_reproducible_and_keep_the_first_items():
    a = [i.id for i in study_items(short_study(count=5))]
    assert a == [i.id for i in study_items(short_study(count=5))]
    assert [i.id for i in study_items(short_study(count=8))][:5] == a
    assert len(set(a)) == 5
    other = [i.id for i in study_items(short_study(count=5, seed=4))]
    assert not set(other) & set(a)
    grid = Study(scenario="paper", sampling="grid", count=0, variations=[
        Variation(name="a", parameter="gain", gain="Kk", range=[50, 150], points=3),
        Variation(name="b", parameter="drop_coriolis", values=[0, 1])])
    combos = [(i.values["a"], i.values["b"]) for i in study_items(grid)]
    assert combos == [(a, b) for a in (50.0, 100.0, 150.0) for b in (0.0, 1.0)]


def test_disturbance_is_the_stated_sinusoid():
    """The plant's disturbance input is A sin(2 pi f t + phase) on each velocity."""
    import dataclasses

    from pathfollow_drake import load_scenario

    A, f, ph = [0.0, 1.0, 2.0, 3.0, 4.0], [0.5, 1.0, 1.5, 2.0, 0.25], [0, 0.1, 0.2, 0.3, 0.4]
    scenario = load_scenario("paper")
    scenario = dataclasses.replace(scenario, disturbance=dataclasses.replace(
        scenario.disturbance, amplitude=A, frequency=f, phase=ph))
    built = _build(scenario)
    context = built.diagram.CreateDefaultContext()
    for t in (0.0, 0.37, 1.9):
        context.SetTime(t)
        value = built.plant.GetInputPort("disturbance").Eval(
            built.plant.GetMyContextFromRoot(context))
        np.testing.assert_allclose(value, np.array(A) * np.sin(2 * np.pi * np.array(f) * t
                                                               + np.array(ph)), atol=1e-12)
    with pytest.raises(ValueError, match="disturbance.amplitude must be 5"):
        _build(dataclasses.replace(scenario, disturbance=dataclasses.replace(
            scenario.disturbance, amplitude=[1.0])))


def _rows(frame):
    return frame.drop(columns=["wall_time_s"])


def test_local_cluster_rows_equal_in_process_rows(client, tmp_path):
    study = short_study(count=8)
    summary = run_study(study, tmp_path / "dask", client=client)
    run_study(study, tmp_path / "here", processes=1)
    dask, here = read_table(tmp_path / "dask"), read_table(tmp_path / "here")
    assert list(dask["id"]) == [i.id for i in study_items(study)]
    assert (dask["error"] == "").all()
    for column in _rows(here).columns:
        np.testing.assert_array_equal(dask[column].to_numpy(), here[column].to_numpy(),
                                      err_msg=column)
    # the items differ, so the comparison is not of eight copies of one run
    assert len(set(dask["final_e_xi"])) == 8
    assert summary["rows"] == 8 and summary["ran"] == 8
    assert summary["convergence_rate"] == pytest.approx(dask["converged"].mean())
    written = json.loads((tmp_path / "dask" / SUMMARY).read_text())
    assert written["percentiles"]["final_e_xi"]["50"] == pytest.approx(
        float(np.median(dask["final_e_xi"])))
    assert (tmp_path / "dask" / FIGURE).stat().st_size > 10_000


class Stop(KeyboardInterrupt):
    pass


def test_interrupted_study_resumes_with_only_the_missing_ids(client, tmp_path):
    study = short_study(count=6)
    first = []

    def interrupt(row):
        first.append(row["id"])
        if len(first) == 2:
            raise Stop  # as Ctrl-C
    with pytest.raises(Stop):
        run_study(study, tmp_path, client=client, on_row=interrupt)
    table = read_table(tmp_path)  # readable, and holds exactly the rows reported
    assert sorted(table["id"]) == sorted(first)
    second = []
    summary = run_study(study, tmp_path, client=client, on_row=lambda r: second.append(r["id"]))
    ids = [i.id for i in study_items(study)]
    assert sorted(second) == sorted(set(ids) - set(first))
    assert summary["ran"] == 4 and summary["rows"] == 6
    final = read_table(tmp_path)
    assert list(final["id"]) == ids  # every id exactly once, in order
    third = run_study(study, tmp_path, client=client)  # nothing left to run
    assert third["ran"] == 0
    with pytest.raises(ValueError, match="holds another study"):
        run_study(short_study(count=6, seed=9), tmp_path, processes=1)


def test_failing_item_is_a_row_and_the_study_completes(tmp_path):
    """A run that fails while it runs (Kd = 1e7: the state blows up at once) is a row with
    its message; the other items complete."""
    study = Study(name="fails", scenario="paper", sampling="grid", count=0, duration=0.2,
                  variations=[Variation(name="Kd", parameter="gain", gain="Kd",
                                        values=[200.0, 1e7, 300.0])])
    summary = run_study(study, tmp_path, processes=1)
    table = read_table(tmp_path)
    assert list(table["Kd"]) == [200.0, 1e7, 300.0]
    assert list(table["error"] == "") == [True, False, True]
    assert "SimulationStopped: the state blew up" in table["error"][1]
    # what a run warned is in its row, not on a worker's stderr
    assert table["warnings"][0].startswith("RunWarning: the end-effector went below")
    assert not table["converged"][1] and math.isnan(table["final_e_xi"][1])
    assert summary["failed"] == 1 and summary["rows"] == 3


def test_invalid_variation_value_is_refused_before_any_run(tmp_path):
    """Every item is checked before the first run: K = -5 is refused in one line that
    names the item and the field, and nothing is written."""
    study = Study(name="bad", scenario="paper", sampling="grid", count=0, duration=0.2,
                  variations=[Variation(name="K", parameter="gain", gain="K",
                                        values=[10.0, -5.0, 20.0])])
    out = tmp_path / "out"
    with pytest.raises(ValueError, match=r"item 1 \(K = -5\): gains.K must be symmetric "
                       "with non-negative eigenvalues") as err:
        run_study(study, out, processes=1)
    assert "\n" not in str(err.value)
    assert not out.exists()


def test_invalid_base_scenario_is_refused_before_any_run(tmp_path):
    """A base scenario that cannot run (Lambda = -1) is refused, naming it, not turned
    into a table of error rows; fixed, the same folder runs."""
    scenario = tmp_path / "base.yaml"
    scenario.write_text("name: base\ngains: {Lambda: -1}\n")
    study = Study(name="s", scenario=str(scenario), count=1, duration=0.1,
                  variations=[Variation(name="x0", parameter="q0_offset", index=0,
                                        range=[-0.01, 0.01])])
    out = tmp_path / "out"
    with pytest.raises(ValueError, match=f"scenario '{scenario}': gains.Lambda must be"):
        run_study(study, out, processes=1)
    assert not out.exists()
    scenario.write_text("name: base\ngains: {Lambda: 0.1}\n")
    summary = run_study(study, out, processes=1)
    assert summary["ran"] == 1 and summary["failed"] == 0


def test_gain_variation_on_a_gain_given_as_one_number(tmp_path):
    """``K: 10`` (one number for every entry) varied at entry 2 is K = [10, 10, x, 10,
    10]; the items build."""
    from pathfollow_drake.run import build_diagram

    scenario = tmp_path / "base.yaml"
    scenario.write_text("name: base\ngains: {K: 10, Kk: 50}\n")
    study = Study(name="g", scenario=str(scenario), sampling="grid", count=0, duration=0.1,
                  variations=[Variation(name="K2", parameter="gain", gain="K", index=2,
                                        values=[5.0, 20.0]),
                              Variation(name="Kk", parameter="gain", gain="Kk",
                                        values=[70.0])])
    items = study_items(study)
    assert [i.scenario.gains.K for i in items] == [[10.0, 10.0, 5.0, 10.0, 10.0],
                                                  [10.0, 10.0, 20.0, 10.0, 10.0]]
    assert [i.scenario.gains.Kk for i in items] == [[70.0] * 3] * 2
    for item in items:
        build_diagram(item.scenario)


def _sliding_mode_nominal(diagram):
    from pathfollow_drake.systems import SlidingModeController

    systems = list(diagram.GetSystems())
    while systems:
        system = systems.pop()
        if isinstance(system, SlidingModeController):
            return system.nominal
        if hasattr(system, "GetSystems"):
            systems.extend(system.GetSystems())
    raise AssertionError("no SlidingModeController in the diagram")


def test_com_scale_reaches_the_model_the_run_uses():
    """com_scale c of link3: the controller's model in the diagram a run builds has the
    centre of mass c * p_com of the URDF's <inertial><origin> (0.1, 0, 0)."""
    from pathfollow_drake.run import build_diagram

    study = Study(name="c", scenario="paper", sampling="grid", count=0, duration=0.1,
                  variations=[Variation(name="c", parameter="com_scale", body="link3",
                                        values=[0.5, 1.7])])
    root = ET.parse(default_model_file()).getroot()
    origin = root.find("link[@name='link3']/inertial/origin").get("xyz")
    com = np.array([float(x) for x in origin.split()])
    assert np.linalg.norm(com) > 0.05  # the scale acts on a real offset
    m3, _ = _urdf_inertial("link3")
    for item in study_items(study):
        nominal = _sliding_mode_nominal(build_diagram(item.scenario))
        M = nominal.body_spatial_inertia("link3")
        np.testing.assert_allclose(M.get_com(), item.values["c"] * com, rtol=0, atol=1e-15)
        # a varied body's override replaces the base's estimate: the file's mass
        assert M.get_mass() == pytest.approx(m3, rel=1e-12)


def _same_rows(a, b):
    a, b = _rows(a).reset_index(drop=True), _rows(b).reset_index(drop=True)
    assert list(a.columns) == list(b.columns)
    for column in a.columns:
        np.testing.assert_array_equal(a[column].to_numpy(), b[column].to_numpy(),
                                      err_msg=column)


def test_ids_are_a_hash_of_the_resolved_item(tmp_path, monkeypatch):
    """An edit of the base scenario's content, of the robot file's bytes or of the
    package's version gives new ids (same file names, same study definition)."""
    import shutil

    from pathfollow_drake.study import items as study_module

    scenario = tmp_path / "base.yaml"
    scenario.write_text("name: base\ngains: {Kk: 100}\n")
    study = Study(name="h", scenario=str(scenario), count=2, duration=0.1,
                  variations=[Variation(name="x0", parameter="q0_offset", index=0,
                                        range=[-0.01, 0.01])])
    first = [i.id for i in study_items(study)]
    assert first == [i.id for i in study_items(study)]
    scenario.write_text("name: base\ngains: {Kk: 5}\n")
    edited = [i.id for i in study_items(study)]
    scenario.write_text("name: base\ngains: {Kk: 100}\n")
    assert [i.id for i in study_items(study)] == first
    model = tmp_path / "robot.urdf"
    shutil.copy(default_model_file(), model)
    scenario.write_text(f"name: base\ngains: {{Kk: 100}}\nmodel_file: {model}\n")
    copied = [i.id for i in study_items(study)]
    model.write_text(model.read_text() + "\n<!-- an edit -->\n")
    model_edited = [i.id for i in study_items(study)]
    monkeypatch.setattr(study_module, "_package_version", lambda: "99.0")
    version = [i.id for i in study_items(study)]
    ids = [first, edited, copied, model_edited, version]
    assert len({i for group in ids for i in group}) == 2 * len(ids)
    assert [i[:6] for i in edited] == ["00000-", "00001-"]


def test_edited_base_scenario_is_recomputed_like_a_fresh_folder(tmp_path):
    """Run, edit the base scenario (Kk 100 -> 5), run again into the same folder: every
    item runs again, and its rows equal those of a fresh folder; the old rows are set
    aside, and come back when the edit is undone."""
    scenario = tmp_path / "base.yaml"
    scenario.write_text("name: base\ngains: {Kk: 100}\n")
    study = Study(name="e", scenario=str(scenario), count=2, duration=0.3,
                  variations=[Variation(name="x0", parameter="q0_offset", index=0,
                                        range=[-0.02, 0.02])])
    first = run_study(study, tmp_path / "a", processes=1)
    assert first["ran"] == 2 and first["reused"] == 0
    before = read_table(tmp_path / "a")
    scenario.write_text("name: base\ngains: {Kk: 5}\n")
    second = run_study(study, tmp_path / "a", processes=1)
    assert second["ran"] == 2 and second["reused"] == 0 and second["rows"] == 2
    fresh = run_study(study, tmp_path / "b", processes=1)
    assert fresh["ran"] == 2
    _same_rows(read_table(tmp_path / "a", study), read_table(tmp_path / "b"))
    # the edit matters: the rows differ from the first run's
    assert not np.array_equal(before["final_e_xi"], read_table(tmp_path / "b")["final_e_xi"])
    assert len(read_table(tmp_path / "a")) == 2  # the table: the current rows only
    third = run_study(study, tmp_path / "a", processes=1)
    assert third["ran"] == 0 and third["reused"] == 2


def _readers(out):
    """The table as pandas, pyarrow.dataset and the package read it: (rows, ids)."""
    import pandas as pd
    import pyarrow.dataset as ds

    frames = [pd.read_parquet(out / TABLE),
              ds.dataset(out / TABLE, format="parquet").to_table().to_pandas(),
              read_table(out)]
    return [(len(f), set(f["id"])) for f in frames]


def test_every_reader_of_the_table_sees_the_current_rows_only(tmp_path):
    """Run, edit the base scenario, run again with an interrupt after one row, resume,
    revert the edit: after each step pandas.read_parquet, pyarrow.dataset and
    read_table read exactly the rows of the study's last run (no stale row beside them),
    as many as its summary counts; the reverted edit reuses the rows set aside."""
    scenario = tmp_path / "base.yaml"
    scenario.write_text("name: base\ngains: {Kk: 100}\n")
    study = Study(name="e", scenario=str(scenario), count=3, duration=0.2,
                  variations=[Variation(name="x0", parameter="q0_offset", index=0,
                                        range=[-0.02, 0.02])])
    out = tmp_path / "out"
    first = run_study(study, out, processes=1)
    old_ids = {item.id for item in study_items(study)}
    assert _readers(out) == [(3, old_ids)] * 3 and first["rows"] == 3
    scenario.write_text("name: base\ngains: {Kk: 50}\n")
    new_ids = {item.id for item in study_items(study)}
    assert not new_ids & old_ids

    def stop_after_one(row):
        raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        run_study(study, out, processes=1, on_row=stop_after_one)
    ((rows, ids),) = set(map(lambda r: (r[0], frozenset(r[1])), _readers(out)))
    assert rows == 1 and ids <= new_ids
    resumed = run_study(study, out, processes=1)
    assert resumed["ran"] == 2 and resumed["reused"] == 1
    assert _readers(out) == [(3, new_ids)] * 3 and resumed["rows"] == 3
    scenario.write_text("name: base\ngains: {Kk: 100}\n")
    back = run_study(study, out, processes=1)
    assert back["ran"] == 0 and back["reused"] == 3
    assert _readers(out) == [(3, old_ids)] * 3


def test_a_study_claims_its_folder_before_its_first_run(tmp_path, monkeypatch):
    """The folder's definition is written before the first item runs, so a second,
    different study started into the same new folder meanwhile is refused at once
    (before, the first row wrote it and both studies' rows mixed)."""
    from pathfollow_drake.study import items as study_items_module

    out = tmp_path / "new"
    first, second = short_study(count=2), short_study(count=2, seed=99, name="other")
    seen = []
    real = study_items_module.run_item

    def run_item(item, convergence, log_rate):
        seen.append((out / DEFINITION).is_file())
        if len(seen) == 1:  # the second study starts while the first one runs
            with pytest.raises(ValueError, match="holds another study"):
                run_study(second, out, processes=1)
        return real(item, convergence, log_rate)

    from pathfollow_drake.study import study as study_module

    monkeypatch.setattr(study_module, "run_item", run_item)
    run_study(first, out, processes=1)
    assert seen == [True, True]
    assert set(read_table(out)["id"]) == {item.id for item in study_items(first)}


def test_error_row_is_retried_and_replaced(tmp_path, monkeypatch):
    """A row that ended in an error (here a run that raised, as on a lost worker) is run
    again next time and replaced (``retry_errors=False`` keeps it); the table then holds
    each id once, with the values of an undisturbed study."""
    import pandas as pd

    from pathfollow_drake.run import simulation

    study = short_study(count=3, duration=0.1)
    ids = [i.id for i in study_items(study)]
    real = simulation.simulate

    def flaky(scenario, **kwargs):
        if scenario.name.endswith("-00001"):
            raise RuntimeError("the worker's memory ran out")
        return real(scenario, **kwargs)

    monkeypatch.setattr(simulation, "simulate", flaky)
    first = run_study(study, tmp_path / "a", processes=1)
    assert first["failed"] == 1
    monkeypatch.setattr(simulation, "simulate", real)
    kept = run_study(study, tmp_path / "a", processes=1, retry_errors=False)
    assert kept["ran"] == 0 and kept["failed"] == 1
    retried = run_study(study, tmp_path / "a", processes=1)
    assert retried["ran"] == 1 and retried["retried"] == 1 and retried["failed"] == 0
    table = pd.read_parquet(tmp_path / "a" / TABLE)  # the plain reader: each id once
    assert sorted(table["id"]) == sorted(ids)
    run_study(study, tmp_path / "b", processes=1)
    _same_rows(read_table(tmp_path / "a"), read_table(tmp_path / "b"))


def test_killed_worker_is_retried_and_every_row_written(client, tmp_path):
    study = short_study(count=6, duration=2.0)
    killed = []

    def kill_a_busy_worker(row):
        if killed:
            return
        pids = client.run(os.getpid)
        busy = [w for w, keys in client.processing().items() if keys]
        if busy:
            os.kill(pids[busy[0]], signal.SIGKILL)
            killed.append(pids[busy[0]])
    summary = run_study(study, tmp_path, client=client, on_row=kill_a_busy_worker)
    assert killed
    table = read_table(tmp_path)
    assert list(table["id"]) == [i.id for i in study_items(study)]
    assert (table["error"] == "").all() and summary["rows"] == 6
    deadline = time.time() + 60  # the nanny restarts the worker
    while len(client.scheduler_info()["workers"]) < 2 and time.time() < deadline:
        time.sleep(0.5)
    assert killed[0] not in client.run(os.getpid).values()


BAD = {
    "unknown body": ("variations: [{name: a, parameter: mass_scale, body: link9, "
                     "range: [0.5, 1.5]}]", "unknown body 'link9'"),
    "unknown parameter": ("variations: [{name: a, parameter: friction, range: [0, 1]}]",
                          "unknown parameter 'friction'"),
    "reversed range": ("variations: [{name: a, parameter: mass_scale, body: link3, "
                       "range: [1.5, 0.5]}]", r"reversed range \[1.5, 0.5\]"),
    "negative count": ("count: -3", "count must be a positive integer"),
    "unknown scenario": ("scenario: paper-nonesuch", "unknown scenario 'paper-nonesuch'"),
    "unknown field": ("runs: 3", "cannot read study"),
    "negative mass scale": ("variations: [{name: a, parameter: mass_scale, body: link3, "
                            "range: [-0.5, 1.5]}]", "mass_scale must be positive, got -0.5"),
    "zero inertia scale": ("variations: [{name: a, parameter: inertia_scale, body: link3, "
                           "values: [0, 1]}]", "inertia_scale must be positive, got 0"),
    "inertia entry out of range": ("variations: [{name: a, parameter: drop_inertia_entry, "
                                   "values: [-1, 7]}]",
                                   "drop_inertia_entry values must be entries -1..4, got 7"),
    "index on a body parameter": ("variations: [{name: a, parameter: mass_scale, "
                                  "body: link3, index: 2, range: [0.5, 1.5]}]",
                                  "index applies only to"),
    "NaN value": ("variations: [{name: a, parameter: q0_offset, index: 0, values: [.nan]}]",
                  "values must be finite numbers"),
    "infinite range": ("variations: [{name: a, parameter: q0_offset, index: 0, "
                       "range: [0, .inf]}]", "range must be"),
    "NaN duration": ("duration: .nan", "duration must be positive"),
    "infinite log rate": ("log_rate: .inf", "log_rate must be positive"),
    "NaN transient": ("convergence: {transient: .nan}", "convergence.transient must be in"),
    "NaN threshold": ("convergence: {threshold: .nan}", "convergence.threshold must be"),
    "a value that is not a number": ("duration: fast", "field 'duration': could not convert"),
    "a name that is a path": ("name: ../elsewhere", "name '../elsewhere' must be a name"),
}


@pytest.mark.parametrize("case", BAD, ids=list(BAD))
def test_bad_study_file_is_one_line_and_writes_nothing(case, tmp_path):
    text, message = BAD[case]
    file = tmp_path / "bad.yaml"
    file.write_text(textwrap.dedent(text) + "\n")
    out = tmp_path / "out"
    with pytest.raises(ValueError, match=message) as err:
        run_study(str(file), out, processes=1)
    assert "\n" not in str(err.value)
    if "cannot" in str(err.value) or "field" in str(err.value):
        assert str(file) in str(err.value)  # a read error names the file
    assert not out.exists()


def test_study_into_a_folder_it_cannot_write_is_refused_before_any_run(tmp_path):
    """An immutable folder (``chattr +i``: root cannot write it either) is refused with
    one line before the first run."""
    import shutil

    out = tmp_path / "ro"
    out.mkdir()
    if shutil.which("chattr") is None or subprocess.run(
            ["chattr", "+i", str(out)], capture_output=True).returncode != 0:
        pytest.skip("chattr +i is not available on this filesystem")
    ran = []
    try:
        with pytest.raises(ValueError, match=f"cannot write to {out}: Operation not "
                           "permitted"):
            run_study(short_study(count=1, duration=0.1), out, processes=1,
                      on_row=ran.append)
    finally:
        subprocess.run(["chattr", "-i", str(out)], check=True)
    assert not ran and list(out.iterdir()) == []


def test_cli_study_bad_file_and_run_on_a_scheduler(client, tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text(BAD["reversed range"][0] + "\n")
    proc = subprocess.run([sys.executable, "-m", "pathfollow_drake.cli", "study", str(bad),
                           "--out", str(tmp_path / "bad")], capture_output=True, text=True,
                          timeout=300)
    assert proc.returncode != 0 and "Traceback" not in proc.stderr
    assert proc.stderr.strip().count("\n") == 0 and "reversed range" in proc.stderr
    assert not (tmp_path / "bad").exists()
    good = tmp_path / "good.yaml"
    good.write_text("name: tiny\nscenario: paper-ideal\ncount: 2\nduration: 0.3\n"
                    "variations: [{name: m, parameter: mass_scale, body: link2, "
                    "range: [0.8, 1.2]}]\n")
    out = tmp_path / "good"
    proc = subprocess.run([sys.executable, "-m", "pathfollow_drake.cli", "study", str(good),
                           "--count", "3", "--scheduler", client.scheduler.address,
                           "--out", str(out)], capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr
    assert "convergence rate" in proc.stdout and "Dask dashboard" in proc.stdout
    summary = json.loads((out / SUMMARY).read_text())
    assert summary["rows"] == 3 and summary["count"] == 3
    assert sorted(p.name for p in out.iterdir()) == sorted([TABLE, SUMMARY, FIGURE, DEFINITION])
    assert len(read_table(out)) == 3
    assert summary["convergence_rate"] == float(read_table(out)["converged"].mean())


def test_simulate_many_on_a_client_equals_runs_here(client):
    from pathfollow_drake import load_scenario, simulate, simulate_many

    items = study_items(short_study(count=2, duration=0.1))
    theirs = simulate_many([i.scenario for i in items], client=client)
    for item, result in zip(items, theirs):
        mine = simulate(item.scenario)
        np.testing.assert_array_equal(result.tau, mine.tau)
        np.testing.assert_array_equal(result.e_xi, mine.e_xi)
    assert not np.array_equal(theirs[0].tau, theirs[1].tau)
    assert load_scenario("paper").disturbance.amplitude == []  # the paper run is unchanged


def test_named_study_loads():
    study = load_study("paper-robustness")
    assert study.count == 200 and study.scenario == "paper"
    bodies = {v.body for v in study.variations if v.parameter == "mass_scale"}
    assert bodies == {"platform", "wheel_right", "wheel_left", "link2", "link3"}


def test_a_local_cluster_listens_on_loopback_only():
    """The scheduler, the workers and the dashboard of the study's LocalCluster accept
    connections on 127.0.0.1 alone (Dask's dashboard default is every interface)."""
    import psutil

    from pathfollow_drake.study.cluster import dask_client

    with dask_client(workers=1, dashboard=True) as client:
        workers = client.run(os.getpid).values()  # each worker's process, and its nanny's
        pids = {os.getpid(), *workers, *(psutil.Process(pid).ppid() for pid in workers)}
        listening = [c.laddr for pid in pids for c in psutil.Process(pid).net_connections(
            "inet") if c.status == psutil.CONN_LISTEN]
        dashboard = client.dashboard_link
    assert dashboard.startswith("http://127.0.0.1:")
    assert listening and {address.ip for address in listening} == {"127.0.0.1"}, listening


@pytest.mark.parametrize("changes, message", [
    (dict(count=100_000_000), "count 100,000,000 is more than the 100,000 items a study may"),
    (dict(sampling="grid", count=0, variations=[
        Variation(name=f"v{k}", parameter="mass_scale", body="link3", range=[0.5, 1.5],
                  points=100) for k in range(6)]),
     "the grid has 1,000,000,000,000 points, more than the 100,000 items"),
])
def test_a_study_too_large_is_refused_before_its_items_are_built(changes, message):
    """A 6 x 100-point grid (10^12 items) or a count of 10^8 is refused from the
    numbers alone, at once, naming the bound."""
    import time

    start = time.monotonic()
    with pytest.raises(ValueError, match=message):
        load_study(short_study(**changes))
    assert time.monotonic() - start < 5.0


def test_the_first_items_of_a_large_grid_are_built_without_the_rest():
    """count: N takes the grid's first N points in order without building the others."""
    grid = [Variation(name=f"v{k}", parameter="mass_scale", body="link3", range=[0.5, 1.5],
                      points=100) for k in range(6)]
    items = study_items(short_study(sampling="grid", count=3, variations=grid))
    assert [item.values["v5"] for item in items] == [0.5, 0.5 + 1 / 99, 0.5 + 2 / 99]
    assert {item.values["v0"] for item in items} == {0.5}


def test_a_full_disk_during_a_study_is_one_line_and_keeps_the_rows(tmp_path, monkeypatch):
    """The second row's write fails with ENOSPC (as pyarrow raises it): run_study stops
    with one ValueError line naming the folder and the reason, and the first row is in
    the table; the rerun completes the study."""
    import errno

    import pyarrow.parquet as pq

    study = short_study(count=2, duration=0.2)
    real, calls = pq.write_table, []

    def write_table(table, where, **kwargs):
        calls.append(where)
        if len(calls) == 2:
            raise OSError(errno.ENOSPC, "No space left on device")
        return real(table, where, **kwargs)

    monkeypatch.setattr(pq, "write_table", write_table)
    out = tmp_path / "out"
    with pytest.raises(ValueError) as err:
        run_study(study, out, processes=1)
    assert str(err.value) == (f"cannot write a row of the study into {out}: No space left "
                              "on device (the rows written so far are kept; run again to "
                              "resume)")
    assert len(read_table(out)) == 1 and not list(out.glob(".row-*"))
    monkeypatch.setattr(pq, "write_table", real)
    assert run_study(study, out, processes=1)["ran"] == 1
