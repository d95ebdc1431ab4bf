"""The command line under interrupts and kills, and what it says while it works: the
first line at once, progress lines through a pipe, one line on Ctrl-C and SIGTERM,
nothing half-written, and a study's finished rows kept through SIGKILL."""

import os
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from pathfollow_drake.study import TABLE, load_study, read_table, run_item, study_items

PROGRESS_PREFIX = "  "  # progress lines on stderr start with two spaces


class Command:
    """``pathfollow-drake ARGS`` in its own session (as a terminal's job), stdout and
    stderr to pipes, each line kept with the wall time it arrived (s after start)."""

    def __init__(self, *args, cwd=None):
        self.start = time.monotonic()
        self.proc = subprocess.Popen(
            [sys.executable, "-m", "pathfollow_drake.cli", *args], cwd=cwd, text=True,
            stdout=subprocess.PIPE, stderr=subprocess.PIPE, stdin=subprocess.DEVNULL,
            start_new_session=True)
        self.lines = []  # (t, "out" or "err", text)
        self._lock = threading.Lock()
        self._readers = [threading.Thread(target=self._read, args=(s, n), daemon=True)
                         for s, n in ((self.proc.stdout, "out"), (self.proc.stderr, "err"))]
        for reader in self._readers:
            reader.start()

    def _read(self, stream, name):
        for line in stream:
            with self._lock:
                self.lines.append((time.monotonic() - self.start, name, line.rstrip("\n")))

    def wait_for(self, predicate, timeout):
        """The first line (t, stream, text) for which ``predicate`` holds."""
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            with self._lock:
                for line in self.lines:
                    if predicate(line):
                        return line
            if self.proc.poll() is not None and not any(r.is_alive() for r in self._readers):
                break
            time.sleep(0.05)
        raise AssertionError(f"no such line in {timeout} s: {self.lines}")

    def finish(self, timeout=300):
        try:
            self.proc.wait(timeout=timeout)
        finally:
            self.kill()
        for reader in self._readers:
            reader.join(timeout=10)
        return self.proc.returncode

    def kill(self, sig=signal.SIGKILL):
        try:
            os.killpg(self.proc.pid, sig)  # the workers of a study too
        except ProcessLookupError:
            pass

    def interrupt(self, signame, group):
        """``signame`` to the whole process group (as a terminal's Ctrl-C) or, not
        ``group``, to the process alone."""
        sig = getattr(signal, signame)
        if group:
            os.killpg(self.proc.pid, sig)
        else:
            self.proc.send_signal(sig)

    def text(self, name):
        return [text for _, stream, text in self.lines if stream == name]


def _assert_one_line_ending(cmd, signame, rc):
    assert cmd.finish() == rc, cmd.lines
    err = cmd.text("err")
    assert not any("Traceback" in line for line in err), "\n".join(err)
    ends = [line for line in err if not line.startswith(PROGRESS_PREFIX)]
    assert len(ends) == 1, "\n".join(err)  # everything else is progress
    assert ends[0].startswith(f"pathfollow-drake: stopped by {signame}; "), ends[0]


def _no_staging(*folders):
    for folder in folders:
        for path in Path(folder).rglob(".*"):
            assert not path.name.startswith((".pathfollow-drake-staging", ".row-")), path


@pytest.mark.slow
def test_a_piped_run_talks_at_once_and_at_least_every_10_s(tmp_path):
    """stdout and stderr to pipes: a first line within 2 s of the start, then progress
    lines (simulated time, rate, ETA) with no gap longer than 10 s until the end."""
    # long enough for progress lines on a fast machine (the paper runs at several times
    # real time), which come every 5 s off a terminal
    cmd = Command("run", "--scenario", "paper", "--duration", "60", "--out",
                  str(tmp_path / "o"), "--log-rate", "50")
    first = cmd.wait_for(lambda line: True, timeout=60)
    assert cmd.finish() == 0, cmd.lines
    assert first[0] < 2.0, cmd.lines
    assert "loading Drake" in first[2]
    progress = [t for t, stream, text in cmd.lines
                if stream == "err" and text.startswith(PROGRESS_PREFIX)]
    ends = [t for t, _, text in cmd.lines if text.startswith("results in")]
    assert ends, cmd.lines
    marks = [first[0], *progress, ends[0]]
    assert len(progress) >= int((ends[0] - first[0]) // 10), cmd.lines
    assert max(np.diff(marks)) <= 10.0, cmd.lines
    simulated = [text for _, s, text in cmd.lines if s == "err" and "s simulated" in text]
    assert simulated and all("/ 60.00 s simulated" in text and "x real time" in text
                             and "ETA" in text for text in simulated), cmd.lines


@pytest.mark.parametrize("signame, rc, group", [("SIGINT", 130, True), ("SIGTERM", 143, False)])
def test_interrupted_run_prints_one_line_and_leaves_nothing(tmp_path, signame, rc, group):
    """Ctrl-C (SIGINT to the whole process group, as a terminal sends it) and SIGTERM
    (to the process) while simulating: exit 130 / 143, one line, no traceback, no
    staging folder, no output folder and none of its missing parents."""
    out = tmp_path / "new" / "deeper" / "o"
    cmd = Command("run", "--scenario", "paper", "--duration", "60", "--out", str(out))
    # the first progress line: the loop steps (its kernels loaded, which a signal could
    # otherwise reach inside numba's unpickling of a compiled kernel, where Python cannot
    # raise it)
    cmd.wait_for(lambda line: "s simulated" in line[2], timeout=120)
    cmd.interrupt(signame, group)
    _assert_one_line_ending(cmd, signame, rc)
    assert "nothing written" in cmd.text("err")[-1]
    assert os.listdir(tmp_path) == []
    _no_staging(tmp_path)


STUDY = """\
name: tiny
scenario: paper-ideal
count: {count}
seed: 5
duration: {duration}
variations:
  - {{name: m, parameter: mass_scale, body: link2, range: [0.8, 1.2]}}
  - {{name: x0, parameter: q0_offset, index: 0, range: [-0.02, 0.02]}}
"""


@pytest.mark.slow
@pytest.mark.parametrize("signame, rc, group", [("SIGINT", 130, True), ("SIGTERM", 143, False)])
def test_interrupted_study_prints_one_line_and_keeps_its_rows(tmp_path, signame, rc, group):
    """Ctrl-C to the process group (the Dask workers get it too) and SIGTERM to the
    study process: exit 130 / 143, one line, no Dask traceback or log, the table readable
    by pandas with the rows finished so far, no row file left half-written."""
    study = tmp_path / "tiny.yaml"
    # runs of about a second each on a fast machine: still running at the first progress
    # line, which comes 5 s after the start off a terminal
    study.write_text(STUDY.format(count=40, duration=6.0))
    out = tmp_path / "out"
    cmd = Command("study", str(study), "--out", str(out))
    cmd.wait_for(lambda line: "Dask dashboard" in line[2], timeout=180)
    cmd.wait_for(lambda line: line[1] == "err" and " 0 of 40" not in line[2]
                 and "runs done" in line[2], timeout=120)
    cmd.interrupt(signame, group)
    _assert_one_line_ending(cmd, signame, rc)
    assert "run again to resume" in cmd.text("err")[-1]
    table = pd.read_parquet(out / TABLE)
    assert 0 < len(table) < 40 and table["id"].is_unique
    _no_staging(out)


@pytest.mark.slow
def test_sigkill_of_a_study_keeps_the_finished_rows_and_a_rerun_completes_it(tmp_path):
    """SIGKILL of the study (and its workers) after some rows: the rows it reported done
    3 s before the kill are on disk and pandas.read_parquet reads the table; a rerun
    completes it with every id once, and rows written before the kill and by the rerun
    (three of each) are bit-identical to the same items run here, one by one."""
    study_file = tmp_path / "tiny.yaml"
    # long enough that the rows finished in the 3 s after a progress line (one every 5 s
    # without a terminal) leave most of the study to run on an idle machine
    study_file.write_text(STUDY.format(count=48, duration=6.0))
    out = tmp_path / "out"
    cmd = Command("study", str(study_file), "--out", str(out))

    def done(line):
        if line[1] != "err" or "runs done" not in line[2]:
            return 0
        return int(line[2].split()[0])

    t, _, text = cmd.wait_for(lambda line: done(line) >= 2, timeout=240)
    reported = done((t, "err", text))
    time.sleep(max(0.0, t + 3.0 - (time.monotonic() - cmd.start)))
    cmd.kill(signal.SIGKILL)
    cmd.finish()
    table = pd.read_parquet(out / TABLE)
    assert len(table) >= reported, (reported, cmd.lines)
    assert len(table) < 48, "the study finished before the kill: make its runs longer"
    before_kill = set(table["id"])
    rerun = Command("study", str(study_file), "--out", str(out))
    assert rerun.finish() == 0, rerun.lines
    assert any(f"{len(table)} in the table" in line for line in rerun.text("out")), rerun.lines
    resumed = pd.read_parquet(out / TABLE)
    study = load_study(str(study_file))
    items = study_items(study)
    assert sorted(resumed["id"]) == sorted(item.id for item in items)  # every id once
    mine = read_table(out).set_index("id")
    assert list(mine["index"]) == [item.index for item in items]
    checked = [item for item in items if item.id in before_kill][:3] + \
        [item for item in items if item.id not in before_kill][:3]
    for item in checked:
        fresh = run_item(item, study.convergence, study.log_rate)
        for column, value in fresh.items():
            if column not in ("id", "wall_time_s"):
                assert mine.loc[item.id, column] == value, (item.index, column)
    _no_staging(out)


def test_the_kernel_cache_is_read_as_numba_reads_it(tmp_path):
    """``kernel_cache_is_cold`` is True for an empty numba cache folder (then a run says
    it compiles) and False once a run has filled the cache."""
    from pathfollow_drake.common.kernel_cache import kernel_cache_is_cold
    from pathfollow_drake.run import simulate

    code = "from pathfollow_drake.common.kernel_cache import kernel_cache_is_cold as c; print(c())"
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          timeout=300, env={**os.environ, "NUMBA_CACHE_DIR": str(tmp_path)})
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.split() == ["True"]
    simulate("paper-ideal", 2e-3)  # compiles into (or loads from) the package's cache
    assert not kernel_cache_is_cold()



@pytest.mark.slow
@pytest.mark.parametrize("after, delay", [
    ("loading Drake", 0.0),      # while Drake and the package import (one inside a
    ("loading Drake", 0.15),     # pybind11 module's initialisation made Python end by
    ("loading Drake", 0.2),      # SIGINT, exit -2, after the one line)
    ("loading Drake", 0.3),
    ("runs of", 0.0),            # the study's plan said: the kernels' warm-up, the cluster
    ("runs of", 0.5),
    ("runs of", 1.0),
])
def test_ctrl_c_at_any_phase_of_a_study_start_is_one_line_and_130(tmp_path, after, delay):
    """Ctrl-C to the process group right after the first line, or after the line that
    says what the study will run (then the kernels' warm-up and the Dask cluster's start,
    about a second): exit 130, one line, no traceback from the study or its workers, not
    every row (a Ctrl-C ignored while the workers started let the study run to its
    end)."""
    study = tmp_path / "tiny.yaml"
    study.write_text(STUDY.format(count=40, duration=6.0))
    out = tmp_path / "out"
    cmd = Command("study", str(study), "--out", str(out))
    t, _, _ = cmd.wait_for(lambda line: after in line[2], timeout=180)
    time.sleep(max(0.0, t + delay - (time.monotonic() - cmd.start)))
    cmd.interrupt("SIGINT", True)
    _assert_one_line_ending(cmd, "SIGINT", 130)
    assert not (out / TABLE).exists() or len(read_table(out)) < 40
